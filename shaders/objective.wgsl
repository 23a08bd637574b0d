// Stage `objective`: the per-step accumulation of the wingbeat's objective (src/objective/terms.rs
// `ObjectiveAccumulator::update`); the host finalizes the six terms against the merging path.
// Sampled once per step at the state after it: trunk |omega|, the forearm-twist PD torques in the
// upstroke, and the feathers' backward speeds.

var<private> acc_omega_int: f32;    // integral |omega| dt, rad
var<private> acc_omega_max: f32;    // max |omega|, rad/s
var<private> acc_tau2_int: vec2<f32>;  // integral tau^2 u dt per forearm twist (left, right), N^2 m^2 s
var<private> acc_tau2_max: vec2<f32>;  // max tau^2 u, N^2 m^2
var<private> acc_b2_int: f32;       // sum_j integral b_j^2 dt, m^2/s

fn load_objective() {
    let o = cand * OBJECTIVE_STRIDE;
    acc_omega_int = objective_acc[o];
    acc_omega_max = objective_acc[o + 1u];
    acc_tau2_int = vec2<f32>(objective_acc[o + 2u], objective_acc[o + 3u]);
    acc_tau2_max = vec2<f32>(objective_acc[o + 4u], objective_acc[o + 5u]);
    acc_b2_int = objective_acc[o + 6u];
}

fn store_objective() {
    let o = cand * OBJECTIVE_STRIDE;
    objective_acc[o] = acc_omega_int;
    objective_acc[o + 1u] = acc_omega_max;
    objective_acc[o + 2u] = acc_tau2_int.x;
    objective_acc[o + 3u] = acc_tau2_int.y;
    objective_acc[o + 4u] = acc_tau2_max.x;
    objective_acc[o + 5u] = acc_tau2_max.y;
    objective_acc[o + 6u] = acc_b2_int;
}

// One sample: omega of the trunk (body 0), forearm torques (left, right), upstroke flag, sum b^2.
fn objective_update(dt: f32, forearm_tau: vec2<f32>, upstroke: bool, b2: f32) {
    let w = length(kin_vel[0].ang);
    acc_omega_int += w * dt;
    acc_omega_max = max(acc_omega_max, w);
    let t2 = forearm_tau * forearm_tau * select(0.0, 1.0, upstroke);
    acc_tau2_int += t2 * dt;
    acc_tau2_max = max(acc_tau2_max, t2);
    acc_b2_int += b2 * dt;
}
