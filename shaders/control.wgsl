// Stage `control`: the wingbeat's desired joint values, blended with the previous wingbeat, and
// PD actuation toward them (Wu & Popovic 2003 sections 3 and 4.1-4.3). Mirrors
// src/wingbeat/{shape,blend,targets}.rs and src/control/mod.rs.
//
// Times are relative to the current wingbeat's start t_i (tau = t - t_i). The previous wingbeat's
// normalised targets come from the candidate's timeline (shared by the candidates with the same
// previous wingbeat and clock); the current one is each candidate's (`beats`). Role indices follow src/wingbeat/targets.rs: per wing (left 0,
// right 6) dihedral, sweep, arm twist, elbow, forearm twist, wrist; then tail bend, twist, spread.

var<private> beat_duration: f32;   // T, s
var<private> beat_d1: f32;         // g1 downstroke fraction
var<private> beat_d2: f32;         // g2 downstroke fraction
var<private> beat_blend: f32;      // t_b, s (0 without a previous wingbeat)
var<private> beat_steps: u32;      // steps of this candidate's wingbeat
var<private> beat_wind: vec3<f32>; // the candidate's own wind, m/s, world (added to the timeline's)
var<private> beat_has_prev: bool;  // a previous wingbeat is blended in
var<private> beat_up: array<f32, N_ROLES>;
var<private> beat_down: array<f32, N_ROLES>;
var<private> tgt_n: array<f32, N_ROLES>;   // normalised targets
var<private> tgt_nd: array<f32, N_ROLES>;  // their rates, 1/s
var<private> last_tau: array<f32, N_ROLES>; // PD torque per role of the latest evaluation

fn wrap_phase(phi: f32) -> f32 { return phi - TAU * floor(phi / TAU); }

// s^2 (3 - 2s) and its slope 6 s (1 - s), s clamped to [0, 1].
fn smoothstep_d(x: f32) -> vec2<f32> {
    let s = clamp(x, 0.0, 1.0);
    return vec2<f32>(s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s));
}

// h(phi; d) and dh/dphi: the C1 phase transform that maps the downstroke [0, 2 pi d) onto [0, pi).
fn phase_transform(phi: f32, d_raw: f32) -> vec2<f32> {
    let d = clamp(d_raw, DOWNSTROKE_FRACTION_MIN, DOWNSTROKE_FRACTION_MAX);
    let a = TAU * d;
    let down = phi < a;
    let x0 = select(a, 0.0, down);
    let len = select(TAU - a, a, down);
    let s = smoothstep_d((phi - x0) / len);
    let amp = PI - a;
    if (down) { return vec2<f32>(phi + amp * s.x, 1.0 + amp * s.y / len); }
    return vec2<f32>(phi + amp * (1.0 - s.x), 1.0 - amp * s.y / len);
}

// g1 = u_d + (u_u - u_d)(1 + cos psi)/2 and dg1/dpsi.
fn g1(uu: f32, ud: f32, psi: f32) -> vec2<f32> {
    let a = uu - ud;
    return vec2<f32>(ud + a * (1.0 + cos(psi)) * 0.5, -a * sin(psi) * 0.5);
}

// g2 = u_d + (u_u - u_d)(1 - cos 2 psi)/2 in the upstroke (psi >= pi), u_d in the downstroke.
fn g2(uu: f32, ud: f32, psi: f32) -> vec2<f32> {
    let a = (uu - ud) * select(0.0, 1.0, psi >= PI);
    return vec2<f32>(ud + a * (1.0 - cos(2.0 * psi)) * 0.5, a * sin(2.0 * psi));
}

// g1 phase phi = pi (1 + d1) + 2 pi tau / T (mod 2 pi): each wingbeat starts at mid-upstroke.
fn beat_phase(tau: f32) -> f32 { return wrap_phase(PI * (1.0 + beat_d1) + TAU * tau / beat_duration); }

fn beat_is_upstroke(tau: f32) -> bool { return beat_phase(tau) >= TAU * beat_d1; }

// One wing's targets (o = 0 left, 6 right) from psi1, psi2 and their rates.
fn wing_targets(o: u32, psi1: f32, dpsi1: f32, psi2: f32, dpsi2: f32) {
    let dih = g1(beat_up[o], beat_down[o], psi1);
    tgt_n[o] = dih.x; tgt_nd[o] = dih.y * dpsi1;
    let sw = g2(beat_up[o + 1u], beat_down[o + 1u], psi2);
    tgt_n[o + 1u] = sw.x; tgt_nd[o + 1u] = sw.y * dpsi2;
    let ft = g2(beat_up[o + 4u], beat_down[o + 4u], psi2);
    tgt_n[o + 4u] = ft.x; tgt_nd[o + 4u] = ft.y * dpsi2;
    // Spread (1 = fully spread) drives elbow and wrist (flipped where extended = lower limit).
    let sp = g2(beat_up[o + 3u], beat_down[o + 3u], psi2);
    let dsp = sp.y * dpsi2;
    tgt_n[o + 3u] = select(sp.x, 1.0 - sp.x, ELBOW_FLIP); tgt_nd[o + 3u] = select(dsp, -dsp, ELBOW_FLIP);
    tgt_n[o + 5u] = select(sp.x, 1.0 - sp.x, WRIST_FLIP); tgt_nd[o + 5u] = select(dsp, -dsp, WRIST_FLIP);
    // Arm twist pulled toward c by k f, f = 1 - spread: n = g + f k (c - g).
    let g = g2(beat_up[o + 2u], beat_down[o + 2u], psi2);
    let dg = g.y * dpsi2;
    let fk = (1.0 - sp.x) * FOLD_K;
    let dfk = -dsp * FOLD_K;
    tgt_n[o + 2u] = g.x + fk * (FOLD_TOWARD - g.x);
    tgt_nd[o + 2u] = dg * (1.0 - fk) + dfk * (FOLD_TOWARD - g.x);
}

// The current wingbeat's normalised targets at tau (curves extended cyclically).
fn current_targets(tau: f32) {
    let omega = TAU / beat_duration;
    let phi = beat_phase(tau);
    let h1 = phase_transform(phi, beat_d1);
    let h2 = phase_transform(wrap_phase(phi - PI * (beat_d1 - beat_d2)), beat_d2);
    wing_targets(0u, h1.x, h1.y * omega, h2.x, h2.y * omega);
    wing_targets(6u, h1.x, h1.y * omega, h2.x, h2.y * omega);
    let tb = g1(beat_up[12], beat_down[12], h1.x);
    tgt_n[12] = tb.x; tgt_nd[12] = tb.y * h1.y * omega;
    tgt_n[13] = beat_up[13]; tgt_nd[13] = 0.0;
    tgt_n[14] = beat_up[14]; tgt_nd[14] = 0.0;
}

// Blend with the previous wingbeat's targets at timeline entry h: w = smoothstep((tau + t_b)/(2 t_b)),
// n = (1 - w) n_a + w n_b, n_dot = (1 - w) nd_a + w nd_b + w_dot (n_b - n_a).
fn blend_role(r: u32, w: f32, dw: f32, h: u32) {
    let na = timeline_word(h, TIMELINE_PREV_N + r);
    let nda = timeline_word(h, TIMELINE_PREV_ND + r);
    let nb = tgt_n[r];
    tgt_n[r] = (1.0 - w) * na + w * nb;
    tgt_nd[r] = (1.0 - w) * nda + w * tgt_nd[r] + dw * (nb - na);
}

fn blend_weight(tau: f32) -> vec2<f32> {
    if (beat_blend > 0.0) {
        let inv = 1.0 / (2.0 * beat_blend);
        let s = smoothstep_d((tau + beat_blend) * inv);
        return vec2<f32>(s.x, s.y * inv);
    }
    return vec2<f32>(select(0.0, 1.0, tau >= 0.0), 0.0);
}

// u(t) of E_u: the previous wingbeat's upstroke before t_i, the current one's after.
fn is_upstroke(tau: f32, h: u32) -> bool {
    if (beat_has_prev && tau < 0.0) { return timeline_word(h, TIMELINE_PREV_UP) > 0.5; }
    return beat_is_upstroke(tau);
}

// tau_r = clamp(k_s (q_hat - q) + k_d (q_hat_dot - q_dot), -limit, limit),
// q_hat = lo + (hi - lo) n, q_hat_dot = (hi - lo) n_dot.
fn pd_role(r: u32, qi: u32, vi: u32, kp: f32, kd: f32, lo: f32, hi: f32, limit: f32) -> f32 {
    let span = hi - lo;
    let t = kp * (lo + span * tgt_n[r] - q[qi]) + kd * (span * tgt_nd[r] - v[vi]);
    last_tau[r] = clamp(t, -limit, limit);
    return last_tau[r];
}
