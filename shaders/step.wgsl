// The batch step: one candidate per invocation, `params.steps` steps per dispatch. The step is the
// ordered list of stages: set_prescribed -> kinematics -> forces -> dynamics -> integrate, where
// the generated `forces` of a flight batch runs feathers -> aero -> control; after each step a
// flight batch updates the feathers and samples the objective (the generated `after_step`). A
// candidate with its aerodynamics held (`aero_held`) runs feathers -> aero at stage 0 only.

@group(0) @binding(7) var<storage, read_write> probe_out: array<f32>;
// Steps each candidate has completed since its upload (diverged candidates stop counting). Some adapters cut long invocations short:
// llvmpipe ends every loop of an invocation after a budget of loop iterations (65 535, shared by
// all its loops), so the host sizes its dispatches by calibration, and every entry point that
// steps ends with `loop_budget_spent`, which marks a candidate whose loops were cut.
@group(0) @binding(8) var<storage, read_write> progress: array<u32>;

var<private> q0: array<f32, MAX_NQ>;
var<private> v0: array<f32, MAX_NV>;
var<private> acc_q: array<f32, MAX_NQ>;
var<private> acc_v: array<f32, MAX_NV>;
var<private> cand: u32;
// The candidate's clock at step 0 (s) and integrator (0 = semi-implicit Euler, 1 = RK4): the
// dispatch's, which a flight batch's `load_flight` replaces by the candidate's own.
var<private> clock0: f32;
var<private> scheme: u32;
// The derivative evaluation's index within its step (0 = the step's first; RK4 0..3).
var<private> stage: u32;

// Stage `forces`, per body: joint forces from outside (tau_in) minus viscous damping, external
// forces cleared (a flight batch then adds aerodynamics and PD torques).
fn forces_body(i: u32, vi: u32, nv: u32) {
    let b = BODIES[i];
    for (var k = 0u; k < nv; k++) {
        tau[vi + k] = tau_in[cand * MAX_NV + vi + k] - b.damping * v[vi + k];
    }
    fext_force[i] = vec3<f32>(0.0);
    fext_torque[i] = vec3<f32>(0.0);
}

// (q_dot, q_ddot) at time t, timeline entry h (half steps since t0); the stage functions are the
// generated schedule's (one call per body).
fn derivative(t: f32, h: u32) {
    set_prescribed(t, true);
    kinematics();
    forces(t, h);
    dynamics();
    position_derivative();
}

// Non-finite (exponent all ones) or beyond `bound` (RUNAWAY_POSITION for q, RUNAWAY_VELOCITY for
// v: the reference's divergence bounds, src/flight).
fn is_bad(x: f32, bound: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) == 0x7f800000u || abs(x) > bound;
}

// One step of dt from t. Euler has one stage, RK4 four; both go through the single call site of
// `derivative` (one inlined copy keeps the kernel small for drivers that compile it, e.g. llvmpipe).
// h0 is the timeline entry at t (stage times t, t + dt/2, t + dt are entries h0, h0 + 1, h0 + 2).
fn advance(t: f32, dt: f32, h0: u32) {
    let rk4 = scheme == 1u;
    if (rk4) { rk4_begin(); }
    let n_stages = select(1u, 4u, rk4);
    for (var k = 0u; k < n_stages; k++) {
        // RK4 stage k at t + c_k dt with weight w_k; the next stage starts at x0 + h_k k_k.
        let c = select(0.5, select(0.0, 1.0, k == 3u), k == 0u || k == 3u);
        let hk = h0 + select(1u, select(0u, 2u, k == 3u), k == 0u || k == 3u);
        stage = k;
        derivative(t + c * dt, hk);
        if (rk4) {
            let w = select(2.0, 1.0, k == 0u || k == 3u);
            let h = select(select(dt, 0.0, k == 3u), 0.5 * dt, k < 2u);
            rk4_stage(w, h);
        } else {
            // Semi-implicit Euler: v += dt q_ddot, then positions with the new v.
            euler_velocity(dt);
            integrate_positions(dt);
        }
    }
    // x <- x0 + dt/6 (k1 + 2 k2 + 2 k3 + k4), quaternions renormalized.
    if (rk4) { rk4_finish(dt); }
}

// This dispatch's steps of candidate `cand` (state and flight already loaded): (steps done,
// whether it diverged). Writes nothing to the buffers, so that a workgroup kernel's lanes, which
// all run it on the same candidate (shaders/lanes.wgsl), leave the stores to one of them.
fn run_steps() -> vec2<u32> {
    var done = 0u;
    var diverged = 0u;
    for (var s = 0u; s < params.steps; s++) {
        let step = params.step0 + s;
        if (candidate_finished(step)) { break; }
        let t = clock0 + f32(step) * params.dt;
        advance(t, params.dt, 2u * step);
        set_prescribed(t + params.dt, false);
        done = s + 1u;
        if (state_is_bad()) {
            // Contained: the candidate stops here, marked; its neighbours are unaffected.
            diverged = 1u;
            break;
        }
        after_step(t + params.dt, 2u * step + 2u, params.dt);
    }
    return vec2<u32>(done, diverged);
}

// Whether this invocation has spent its loop budget (llvmpipe: 65 535 iterations of all its loops
// together, after which every loop ends after its current iteration, silently): a loop of
// params.loop_probe (2) iterations, a trip count no compiler can unroll, completes only if the
// budget was not spent before it. Called after the invocation's last loop, it tells whether any
// of its loops may have been cut short (or, with one iteration left, none was: then the candidate
// is run again needlessly, never kept wrongly).
fn loop_budget_spent() -> bool {
    var ran = 0u;
    for (var i = 0u; i < params.loop_probe; i++) { ran++; }
    return ran != params.loop_probe;
}

// Loads candidate `cand` at the dispatch's clock and scheme (a flight batch: the candidate's own).
fn load_candidate() {
    clock0 = params.t0;
    scheme = params.integrator;
    load_state();
    load_flight();
}

// Stores what `run_steps` returned and left in the private state.
fn store_candidate(r: vec2<u32>) {
    if (r.y == 1u) { status[cand] = STATUS_DIVERGED; }
    store_state();
    store_flight(false);
    progress[cand] += r.x;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn step_batch(@builtin(global_invocation_id) gid: vec3<u32>) {
    cand = gid.x;
    if (cand >= params.n_candidates) { return; }
    if (status[cand] != STATUS_OK) { return; }
    load_candidate();
    store_candidate(run_steps());
    if (loop_budget_spent()) { status[cand] = STATUS_LOOP_BUDGET; }
}

// Probe of the kinematics, force and dynamics stages at the stored state (parity tests): writes,
// per candidate, qdd (MAX_NV), tau after the force stage (MAX_NV), then per body world position
// (3), world rotation (9, column-major), external force (3) and torque (3); `writes` as for
// `run_steps`.
fn probe_candidate(writes: bool) {
    load_state();
    load_flight();
    stage = 0u;
    set_prescribed(params.t0, true);
    kinematics();
    forces(params.t0, 0u);
    if (!writes) { return; }
    store_flight(true);
    let stride = 2u * MAX_NV + MAX_BODIES * 18u;
    let base = cand * stride;
    for (var i = 0u; i < MAX_NV; i++) { probe_out[base + MAX_NV + i] = select(0.0, tau[i], i < model.nv); }
    dynamics();
    for (var i = 0u; i < MAX_NV; i++) { probe_out[base + i] = select(0.0, qdd[i], i < model.nv); }
    for (var i = 0u; i < N_BODIES; i++) {
        let o = base + 2u * MAX_NV + i * 18u;
        probe_out[o] = kin_pos[i].x; probe_out[o + 1u] = kin_pos[i].y; probe_out[o + 2u] = kin_pos[i].z;
        for (var c = 0u; c < 3u; c++) {
            for (var r = 0u; r < 3u; r++) { probe_out[o + 3u + c * 3u + r] = kin_rot[i][c][r]; }
        }
        for (var k = 0u; k < 3u; k++) {
            probe_out[o + 12u + k] = fext_force[i][k];
            probe_out[o + 15u + k] = fext_torque[i][k];
        }
    }
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn probe_dynamics(@builtin(global_invocation_id) gid: vec3<u32>) {
    cand = gid.x;
    if (cand >= params.n_candidates) { return; }
    probe_candidate(true);
}
