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
    integrator: u32,          // 0 = semi-implicit Euler, 1 = RK4
    dt: f32,
    t0: f32,
    _pad: vec2<f32>,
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
