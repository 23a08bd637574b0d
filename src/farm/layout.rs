//! The one definition of the GPU batch layout: maximum counts, strides and the `#[repr(C)]`
//! structs shared with the WGSL kernels. The kernels receive the constants through
//! [`wgsl_prelude`], and `tests/gpu_layout.rs` checks every struct's size and field offsets
//! against the WGSL declarations in `shaders/layout.wgsl` with naga.
//!
//! WGSL alignment: `vec3<f32>` and `mat3x3<f32>` columns align to 16 bytes, so every vec3 is
//! paired with a scalar in the same 16 bytes, and a mat3x3 is three padded columns.

use bytemuck::{Pod, Zeroable};

use crate::aero::segment::NORMAL_INCIDENCE_EPS;
use crate::flight::{RUNAWAY_POSITION, RUNAWAY_VELOCITY};
use crate::model::{Actuation, JointKind, Model, Motion};
use crate::wingbeat::N_ROLES;
use crate::wingbeat::shape::{DOWNSTROKE_FRACTION_MAX, DOWNSTROKE_FRACTION_MIN};

/// Most bodies (links and the massless bodies of joint sequences) a flyer may have on the GPU.
pub const MAX_BODIES: usize = 24;
/// Most generalized position coordinates.
pub const MAX_NQ: usize = 40;
/// Most degrees of freedom.
pub const MAX_NV: usize = 32;
/// Invocations per workgroup of the batch kernels on a GPU.
pub const WORKGROUP_SIZE: u32 = 64;
/// Invocations per workgroup on a software adapter: llvmpipe runs a workgroup on one thread, 8
/// invocations per SIMD pass, so workgroups of 8 spread a population over every core.
pub const WORKGROUP_SIZE_CPU: u32 = 8;
/// Most feathers of a flyer on the GPU (the feather table is a uniform buffer).
pub const MAX_FEATHERS: usize = 64;
/// Most words of polar curves (a uniform buffer of MAX_AERO_WORDS / 4 vec4).
pub const MAX_AERO_WORDS: usize = 8192;
/// Most vane segments of one feather.
pub const MAX_FEATHER_SEGMENTS: usize = 8;
/// Most feather groups (spread rules) and overlap sets.
pub const MAX_GROUPS: usize = 16;
pub const MAX_SETS: usize = 16;
/// Floats per entry of a timeline (values per half step shared by the candidates that share the
/// timeline): wind (3), the previous wingbeat's upstroke flag (1), 4 padding, its normalised
/// targets n (15) and rates ṅ (15), 2 padding.
pub const TIMELINE_STRIDE: usize = 40;
/// Steps one dispatch of a flight batch spans: the device holds the window of each timeline over
/// those steps (2·TIMELINE_WINDOW_STEPS + 1 entries), written before each dispatch.
pub const TIMELINE_WINDOW_STEPS: usize = 64;
/// Entries of one timeline's window.
pub const TIMELINE_WINDOW_ENTRIES: usize = 2 * TIMELINE_WINDOW_STEPS + 1;
/// Floats of one timeline's window.
pub const TIMELINE_WINDOW_WORDS: usize = TIMELINE_WINDOW_ENTRIES * TIMELINE_STRIDE;
/// Most distinct timelines one dispatch holds (each candidate names its own,
/// [`BEAT_TIMELINE`]); a batch with more is split.
pub const MAX_TIMELINES: usize = 64;
pub const TIMELINE_WIND: usize = 0;
pub const TIMELINE_PREV_UP: usize = 3;
pub const TIMELINE_PREV_N: usize = 8;
pub const TIMELINE_PREV_ND: usize = 8 + N_ROLES;
/// Floats per candidate of the decoded wingbeat and its own setup: duration T (s), d1, d2, t_b
/// (s), steps (as f32), the candidate's own wind w_c (3, m/s, world: the kernel's wind is its
/// timeline's plus w_c, see [`crate::farm::gpu::GpuFlight`]), u^u (15), u^d (15), its clock at
/// step 0 (τ₀ = t₀ − t_i, s), its timeline's index, whether a previous wingbeat is blended in
/// (0/1), its integrator (0 = semi-implicit Euler, 1 = RK4), whether its aerodynamics are held
/// over each step (0/1, [`crate::reference::Scheme::aero_held`]), 1 padding; the integers as f32.
pub const BEAT_STRIDE: usize = 44;
pub const BEAT_DURATION: usize = 0;
pub const BEAT_D1: usize = 1;
pub const BEAT_D2: usize = 2;
pub const BEAT_BLEND: usize = 3;
pub const BEAT_STEPS: usize = 4;
pub const BEAT_WIND: usize = 5;
pub const BEAT_UP: usize = 8;
pub const BEAT_DOWN: usize = 8 + N_ROLES;
pub const BEAT_CLOCK0: usize = 8 + 2 * N_ROLES;
pub const BEAT_TIMELINE: usize = BEAT_CLOCK0 + 1;
pub const BEAT_HAS_PREV: usize = BEAT_CLOCK0 + 2;
pub const BEAT_INTEGRATOR: usize = BEAT_CLOCK0 + 3;
pub const BEAT_AERO_HELD: usize = BEAT_CLOCK0 + 4;
/// Floats per candidate of the objective accumulator: ∫|ω|dt, max|ω|, ∫τ²u dt (left, right),
/// max τ²u (left, right), Σ_j ∫b_j² dt, 1 padding (src/objective/terms.rs).
pub const OBJECTIVE_STRIDE: usize = 8;

/// Joint type codes (`BodyGpu::ids[1]`).
pub const JOINT_FIXED: u32 = 0;
pub const JOINT_FREE: u32 = 1;
pub const JOINT_PLANAR: u32 = 2;
pub const JOINT_REVOLUTE: u32 = 3;
pub const JOINT_PRISMATIC: u32 = 4;

/// Motion codes (`BodyGpu::drive[0]`).
pub const MOTION_NONE: u32 = 0;
pub const MOTION_SINE: u32 = 1;
pub const MOTION_HALF_SINE: u32 = 2;
pub const MOTION_CONSTANT: u32 = 3;

/// Candidate status codes.
pub const STATUS_OK: u32 = 0;
pub const STATUS_DIVERGED: u32 = 1;
pub const STATUS_INVALID: u32 = 2;
/// The invocation ran out of the adapter's loop budget (llvmpipe's; found by the probe of
/// [`LOOP_PROBE`] iterations), so a loop of it was cut short and its results are not to be used.
pub const STATUS_LOOP_BUDGET: u32 = 3;

/// Iterations of the loop-budget probe that ends every step kernel (`loop_budget_spent` in
/// shaders/step.wgsl). llvmpipe gives each invocation one budget of 65 535 loop iterations,
/// shared by all its loops (gallivm's `LP_MAX_TGSI_LOOP_ITERATIONS`); once spent, every loop
/// ends after its current iteration without a sign. A probe loop whose trip count comes from
/// the dispatch's parameters (so no compiler can unroll it) runs all its iterations only if the
/// budget was not spent by then.
pub const LOOP_PROBE: u32 = 2;

/// A mat3x3<f32> as WGSL stores it: three columns padded to vec4.
pub type Mat3Gpu = [[f32; 4]; 3];

/// One body of the model, as the kernels read it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct BodyGpu {
    /// Orientation of the joint frame in the parent frame (joint → parent vectors), columns.
    pub origin_rot: Mat3Gpu,
    /// Position of the joint frame origin in the parent frame, m.
    pub origin_pos: [f32; 3],
    /// Mass, kg.
    pub mass: f32,
    /// Joint axis (revolute, prismatic) or first planar axis, joint frame.
    pub axis0: [f32; 3],
    /// Viscous damping per DOF.
    pub damping: f32,
    /// Second planar axis, joint frame.
    pub axis1: [f32; 3],
    /// Proportional PD gain.
    pub kp: f32,
    /// Centre of mass, body frame, m.
    pub com: [f32; 3],
    /// Derivative PD gain.
    pub kd: f32,
    /// Rotational inertia about the body origin, body axes, kg·m² (columns).
    pub inertia_o: Mat3Gpu,
    /// h = m·c, kg·m.
    pub h: [f32; 3],
    /// Torque bound (a very large number when unbounded).
    pub torque_limit: f32,
    /// (parent + 1 (0 = world), joint type code, q_index, v_index).
    pub ids: [u32; 4],
    /// (motion code, number of DOFs, 0, 0).
    pub drive: [u32; 4],
    /// Motion parameters (amplitude, frequency, phase, offset) in rad, Hz, rad, rad (or m).
    pub motion: [f32; 4],
}

impl BodyGpu {
    /// This body as a WGSL `Body(...)` constructor of literals, for the generated schedule (the
    /// shader compiler then folds the model's constants, e.g. unit axes, into the arithmetic).
    pub fn wgsl_literal(&self) -> String {
        fn f(x: f32) -> String {
            format!("{x:?}")
        }
        fn v3(a: [f32; 3]) -> String {
            format!("vec3<f32>({}, {}, {})", f(a[0]), f(a[1]), f(a[2]))
        }
        fn m3(m: &Mat3Gpu) -> String {
            let col = |c: &[f32; 4]| v3([c[0], c[1], c[2]]);
            format!(
                "mat3x3<f32>({}, {}, {})",
                col(&m[0]),
                col(&m[1]),
                col(&m[2])
            )
        }
        let u4 = |a: [u32; 4]| format!("vec4<u32>({}u, {}u, {}u, {}u)", a[0], a[1], a[2], a[3]);
        let f4 = |a: [f32; 4]| {
            format!(
                "vec4<f32>({}, {}, {}, {})",
                f(a[0]),
                f(a[1]),
                f(a[2]),
                f(a[3])
            )
        };
        format!(
            "Body({}, {}, {}, {}, {}, {}, {}, {}, {}, {}, {}, {}, {}, {}, {})",
            m3(&self.origin_rot),
            v3(self.origin_pos),
            f(self.mass),
            v3(self.axis0),
            f(self.damping),
            v3(self.axis1),
            f(self.kp),
            v3(self.com),
            f(self.kd),
            m3(&self.inertia_o),
            v3(self.h),
            f(self.torque_limit),
            u4(self.ids),
            u4(self.drive),
            f4(self.motion),
        )
    }
}

/// Model header.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct ModelHeader {
    /// Gravitational acceleration, world frame, m/s².
    pub gravity: [f32; 3],
    pub n_bodies: u32,
    pub nq: u32,
    pub nv: u32,
    pub _pad: [u32; 2],
}

/// Per-dispatch parameters.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct StepParams {
    /// Candidates in this batch.
    pub n_candidates: u32,
    /// Steps each invocation advances in this dispatch.
    pub steps: u32,
    /// Index of the first step of this dispatch since the start of the batch.
    pub step0: u32,
    /// 0 = semi-implicit Euler, 1 = RK4 (flight batches: each candidate's own,
    /// [`BEAT_INTEGRATOR`]).
    pub integrator: u32,
    /// Time step, s.
    pub dt: f32,
    /// Time at step 0, s (flight batches: each candidate's own clock, [`BEAT_CLOCK0`]).
    pub t0: f32,
    /// Candidates the buffers hold (stride of the feature-major feather state).
    pub capacity: u32,
    /// Iterations of the loop-budget probe: [`LOOP_PROBE`].
    pub loop_probe: u32,
}

/// One feather of a flight batch (src/aero/feathers.rs `Feather`), body frame of its link.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct FeatherGpu {
    /// Root P_0, m.
    pub root: [f32; 3],
    /// Shaft length L, m.
    pub length: f32,
    /// Feather-plane normal p.
    pub plane_normal: [f32; 3],
    /// Area of one vane segment w·L/n, m².
    pub seg_area: f32,
    /// Shaft direction e0 at fan 0.
    pub dir0: [f32; 3],
    /// δ = (½ − κ)·w, m.
    pub vane_offset: f32,
    /// p × e0.
    pub perp0: [f32; 3],
    /// ±1: b_t = side·(n × e).
    pub side: f32,
    /// Fan angle folded, (spread − folded), kinematic twist folded, (spread − folded), rad.
    pub fan_folded: f32,
    pub fan_delta: f32,
    pub twist_folded: f32,
    pub twist_delta: f32,
    /// exp(−Δt/T_c): the first-order decay of bend and twist over one step.
    pub decay: f32,
    /// Twist compliances 1/k opening and closing, rad/(N·m).
    pub twist_open: f32,
    pub twist_closed: f32,
    pub _pad: f32,
    /// Bend compliance 1/k_i per segment, rad/(N·m).
    pub seg_compliance: [f32; MAX_FEATHER_SEGMENTS],
    /// Polar: (lift curve offset, drag curve offset, 0, 0) in the aero words (the curve block of
    /// `shaders/aero.wgsl` `curve_eval`, written by `pack_flight::curve_words`).
    pub polar: [u32; 4],
    /// (first segment index, segments, α mode (0 tangent, 1 chord), 0). The kernels read only the
    /// α mode: they compute a feather's segments from its group (`FeatherGroupPack::seg_first`,
    /// `segments`), which indices the kernel build can bound (src/farm/gpu/checks.rs).
    pub ids: [u32; 4],
}

/// The WGSL constants that mirror this module, prepended to every shader, with the kernels'
/// workgroup size.
pub fn wgsl_prelude(workgroup_size: u32) -> String {
    format!(
        "// Generated by src/farm/layout.rs: do not edit.\n\
         const MAX_BODIES: u32 = {MAX_BODIES}u;\n\
         const MAX_NQ: u32 = {MAX_NQ}u;\n\
         const MAX_NV: u32 = {MAX_NV}u;\n\
         const WORKGROUP_SIZE: u32 = {workgroup_size}u;\n\
         const JOINT_FIXED: u32 = {JOINT_FIXED}u;\n\
         const JOINT_FREE: u32 = {JOINT_FREE}u;\n\
         const JOINT_PLANAR: u32 = {JOINT_PLANAR}u;\n\
         const JOINT_REVOLUTE: u32 = {JOINT_REVOLUTE}u;\n\
         const JOINT_PRISMATIC: u32 = {JOINT_PRISMATIC}u;\n\
         const MOTION_NONE: u32 = {MOTION_NONE}u;\n\
         const MOTION_SINE: u32 = {MOTION_SINE}u;\n\
         const MOTION_HALF_SINE: u32 = {MOTION_HALF_SINE}u;\n\
         const MOTION_CONSTANT: u32 = {MOTION_CONSTANT}u;\n\
         const STATUS_OK: u32 = {STATUS_OK}u;\n\
         const STATUS_DIVERGED: u32 = {STATUS_DIVERGED}u;\n\
         const STATUS_INVALID: u32 = {STATUS_INVALID}u;\n\
         const STATUS_LOOP_BUDGET: u32 = {STATUS_LOOP_BUDGET}u;\n\
         const RUNAWAY_POSITION: f32 = {RUNAWAY_POSITION:?};\n\
         const RUNAWAY_VELOCITY: f32 = {RUNAWAY_VELOCITY:?};\n\
         const MAX_FEATHER_SEGMENTS: u32 = {MAX_FEATHER_SEGMENTS}u;\n\
         const MAX_FEATHERS: u32 = {MAX_FEATHERS}u;\n\
         const MAX_AERO_VEC4: u32 = {}u;\n\
         const TIMELINE_WINDOW_ENTRIES: u32 = {TIMELINE_WINDOW_ENTRIES}u;\n\
         const MAX_GROUPS: u32 = {MAX_GROUPS}u;\n\
         const MAX_SETS: u32 = {MAX_SETS}u;\n\
         const N_ROLES: u32 = {N_ROLES}u;\n\
         const TIMELINE_STRIDE: u32 = {TIMELINE_STRIDE}u;\n\
         const TIMELINE_WIND: u32 = {TIMELINE_WIND}u;\n\
         const TIMELINE_PREV_UP: u32 = {TIMELINE_PREV_UP}u;\n\
         const TIMELINE_PREV_N: u32 = {TIMELINE_PREV_N}u;\n\
         const TIMELINE_PREV_ND: u32 = {TIMELINE_PREV_ND}u;\n\
         const BEAT_STRIDE: u32 = {BEAT_STRIDE}u;\n\
         const OBJECTIVE_STRIDE: u32 = {OBJECTIVE_STRIDE}u;\n\
         const DOWNSTROKE_FRACTION_MIN: f32 = {DOWNSTROKE_FRACTION_MIN:?};\n\
         const DOWNSTROKE_FRACTION_MAX: f32 = {DOWNSTROKE_FRACTION_MAX:?};\n\
         const NORMAL_INCIDENCE_EPS: f32 = {NORMAL_INCIDENCE_EPS:?};\n",
        MAX_AERO_WORDS / 4,
    )
}

fn mat3(m: &nalgebra::Matrix3<f64>) -> Mat3Gpu {
    let mut out = [[0.0; 4]; 3];
    for c in 0..3 {
        for r in 0..3 {
            out[c][r] = m[(r, c)] as f32;
        }
    }
    out
}

fn v3(v: &nalgebra::Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// Why a model cannot go to the GPU.
#[derive(Debug, thiserror::Error)]
pub enum LayoutError {
    #[error("model '{name}' has {count} {what}; the GPU layout holds at most {max}")]
    TooLarge {
        name: String,
        what: &'static str,
        count: usize,
        max: usize,
    },
}

/// Packs a model for the kernels. The inertia about the body origin is
/// I_o = I_c + m([c]×)ᵀ[c]×, as in the reference.
pub fn pack_model(model: &Model) -> Result<(ModelHeader, Vec<BodyGpu>), LayoutError> {
    let check = |what, count, max| {
        if count > max {
            Err(LayoutError::TooLarge {
                name: model.name.clone(),
                what,
                count,
                max,
            })
        } else {
            Ok(())
        }
    };
    check("bodies", model.bodies.len(), MAX_BODIES)?;
    check("position coordinates", model.nq, MAX_NQ)?;
    check("degrees of freedom", model.nv, MAX_NV)?;
    let bodies = model
        .bodies
        .iter()
        .map(|b| {
            let ri = crate::reference::spatial::RigidInertia::from_com(b.mass, b.com, b.inertia);
            let (code, a0, a1) = match &b.joint.kind {
                JointKind::Fixed => (JOINT_FIXED, [0.0; 3], [0.0; 3]),
                JointKind::Free => (JOINT_FREE, [0.0; 3], [0.0; 3]),
                JointKind::Planar { axes } => (JOINT_PLANAR, v3(&axes[0]), v3(&axes[1])),
                JointKind::Revolute { axis } => (JOINT_REVOLUTE, v3(axis), [0.0; 3]),
                JointKind::Prismatic { axis } => (JOINT_PRISMATIC, v3(axis), [0.0; 3]),
            };
            let (mcode, mp) = match &b.joint.actuation {
                Actuation::Prescribed(Motion::Sine {
                    amplitude,
                    frequency,
                    phase,
                    offset,
                }) => (
                    MOTION_SINE,
                    [
                        *amplitude as f32,
                        *frequency as f32,
                        *phase as f32,
                        *offset as f32,
                    ],
                ),
                Actuation::Prescribed(Motion::HalfSine {
                    amplitude,
                    frequency,
                    phase,
                    offset,
                }) => (
                    MOTION_HALF_SINE,
                    [
                        *amplitude as f32,
                        *frequency as f32,
                        *phase as f32,
                        *offset as f32,
                    ],
                ),
                Actuation::Prescribed(Motion::Constant { value }) => {
                    (MOTION_CONSTANT, [0.0, 0.0, 0.0, *value as f32])
                }
                _ => (MOTION_NONE, [0.0; 4]),
            };
            BodyGpu {
                origin_rot: mat3(b.origin_rot.to_rotation_matrix().matrix()),
                origin_pos: v3(&b.origin_pos),
                mass: b.mass as f32,
                axis0: a0,
                damping: b.joint.damping as f32,
                axis1: a1,
                kp: b.joint.kp as f32,
                com: v3(&b.com),
                kd: b.joint.kd as f32,
                inertia_o: mat3(&ri.rot_inertia),
                h: v3(&ri.h),
                torque_limit: b.joint.torque_limit.map_or(f32::MAX, |x| x as f32),
                ids: [
                    b.parent.map_or(0, |p| p as u32 + 1),
                    code,
                    b.joint.q_index as u32,
                    b.joint.v_index as u32,
                ],
                drive: [mcode, b.joint.kind.nv() as u32, 0, 0],
                motion: mp,
            }
        })
        .collect();
    let header = ModelHeader {
        gravity: v3(&model.gravity),
        n_bodies: model.bodies.len() as u32,
        nq: model.nq as u32,
        nv: model.nv as u32,
        _pad: [0; 2],
    };
    Ok((header, bodies))
}
