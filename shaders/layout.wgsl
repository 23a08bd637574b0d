// Shared structs and bindings of the batch kernels. The Rust twins are in src/farm/layout.rs;
// tests/gpu_layout.rs checks sizes and offsets with naga. Constants come from the generated prelude.

struct Body {
    origin_rot: mat3x3<f32>,  // joint frame -> parent frame
    origin_pos: vec3<f32>,    // m, parent frame
    mass: f32,                // kg
    axis0: vec3<f32>,         // joint axis / first planar axis, joint frame
    damping: f32,
    axis1: vec3<f32>,         // second planar axis
    kp: f32,
    com: vec3<f32>,           // m, body frame
    kd: f32,
    inertia_o: mat3x3<f32>,   // rotational inertia about the body origin, kg m^2
    h: vec3<f32>,             // m c, kg m
    torque_limit: f32,
    ids: vec4<u32>,           // parent + 1 (0 = world), joint type, q_index, v_index
    drive: vec4<u32>,         // motion code, nv, 0, 0
    motion: vec4<f32>,        // amplitude, frequency (Hz), phase (rad), offset
}

struct ModelHeader {
    gravity: vec3<f32>,       // m/s^2, world frame
    n_bodies: u32,
    nq: u32,
    nv: u32,
    _pad: vec2<u32>,
}

struct StepParams {
    n_candidates: u32,
    steps: u32,
    step0: u32,
    integrator: u32,          // 0 = semi-implicit Euler, 1 = RK4 (flight batches: each candidate's own)
    dt: f32,
    t0: f32,                  // s (flight batches: each candidate's own clock, beat_clock0)
    capacity: u32,
    loop_probe: u32,          // LOOP_PROBE (src/farm/layout.rs): loop_budget_spent's trip count
}

@group(0) @binding(0) var<uniform> model: ModelHeader;
@group(0) @binding(1) var<storage, read> bodies: array<Body>;
@group(0) @binding(2) var<uniform> params: StepParams;
// Candidate-major state: q[c * MAX_NQ + i], v[c * MAX_NV + i].
@group(0) @binding(3) var<storage, read_write> state_q: array<f32>;
@group(0) @binding(4) var<storage, read_write> state_v: array<f32>;
@group(0) @binding(5) var<storage, read_write> status: array<u32>;
// Per-candidate joint forces from outside the kernel (tests, constant actuation), N m or N.
@group(0) @binding(6) var<storage, read> tau_in: array<f32>;

// ---- Flight batches (src/farm/layout.rs FeatherGpu and the *_STRIDE constants) ----

struct Feather {
    root: vec3<f32>,          // P_0, m, body frame
    length: f32,              // m
    plane_normal: vec3<f32>,  // p
    seg_area: f32,            // w L / n, m^2
    dir0: vec3<f32>,          // e0: shaft at fan 0
    vane_offset: f32,         // delta, m
    perp0: vec3<f32>,         // p x e0
    side: f32,                // +-1
    fan_folded: f32,          // rad
    fan_delta: f32,
    twist_folded: f32,
    twist_delta: f32,
    decay: f32,               // exp(-dt / T_c)
    twist_open: f32,          // 1/k, rad/(N m)
    twist_closed: f32,
    _pad: f32,
    seg_compliance: array<vec4<f32>, 2>,  // 1/k_i per segment (MAX_FEATHER_SEGMENTS), rad/(N m)
    polar: vec4<u32>,         // word offsets of the lift and drag curves, 0, 0
    ids: vec4<u32>,           // first segment, segments, alpha mode (0 tangent, 1 chord), 0; only
                              // the alpha mode is read (segments: from the feather's group)
}

// The flyer's constants are uniform buffers: llvmpipe loads a uniform buffer with a SIMD gather (a
// scalar load at a constant offset) but a storage buffer lane by lane.
@group(0) @binding(9) var<uniform> feather_table: array<Feather, MAX_FEATHERS>;
// Polar curves (see Feather.polar), four words per element.
@group(0) @binding(10) var<uniform> aero_vec4: array<vec4<f32>, MAX_AERO_VEC4>;
// The timelines' windows: values per half step h (time t0 + h dt/2) shared by the candidates of
// one timeline, TIMELINE_STRIDE floats each; timeline k's window of this dispatch's steps (from
// entry 2 step0 on) at k * TIMELINE_WINDOW_ENTRIES. Each candidate reads its own (beat_timeline).
@group(0) @binding(11) var<storage, read> timelines: array<f32>;

var<private> beat_timeline: u32; // the candidate's timeline

// Word k of the candidate's timeline entry h.
fn timeline_word(h: u32, k: u32) -> f32 {
    return timelines[(beat_timeline * TIMELINE_WINDOW_ENTRIES + h - 2u * params.step0) * TIMELINE_STRIDE + k];
}
// Each candidate's decoded wingbeat and own setup: BEAT_STRIDE floats each (src/farm/layout.rs).
@group(0) @binding(12) var<storage, read> beats: array<f32>;
// Feature-major feather state between dispatches: value k of candidate c at k * capacity + c; k
// runs over bend (N_SEGMENTS), twist (N_FEATHERS), bend_eq (N_SEGMENTS), twist_eq (N_FEATHERS).
// Within a dispatch the kernel keeps it in private arrays (stages feathers and aero).
@group(0) @binding(13) var<storage, read_write> feather_state: array<f32>;
// Each candidate's objective accumulator: OBJECTIVE_STRIDE floats each.
@group(0) @binding(14) var<storage, read_write> objective_acc: array<f32>;
