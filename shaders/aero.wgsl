// Stage `aero`: per vane segment relative wind, angle of attack, lift and drag (quasi-steady,
// Wu & Popovic 2003 section 4.4), summed into the body forces, and the feathers' bend and twist
// equilibria. Mirrors src/aero/polar.rs (`Curve::eval_with_slope`), src/aero/segment.rs
// (`segment_lift_drag`) and `AeroForces::apply` in src/aero/mod.rs.

const PI: f32 = 3.14159265358979;
const TAU: f32 = 6.28318530717959;

var<private> wind_now: vec3<f32>;  // wind at the current evaluation time, m/s, world

// Piecewise cubic Hermite curve at word offset o: header (n segments, G cells, 1/cell width, 0),
// knots x (n + 1), values y (n + 1), end slopes m0 (n) and m1 (n) per segment, then a lookup of
// G uniform cells over [-pi, pi] giving the segment at each cell's start. Cells are at most half
// the smallest knot spacing, so the segment of alpha is the cell's or a neighbour: no search loop
// (llvmpipe budgets loop iterations per invocation). Angles outside [-pi, pi] are wrapped.
fn curve_eval(o: u32, alpha: f32) -> f32 {
    var a = alpha;
    if (abs(alpha) > PI) { a = alpha - TAU * round(alpha / TAU); }
    a = clamp(a, -PI, PI);
    let n = u32(aero_words[o]);
    let cells = u32(aero_words[o + 1u]);
    let xs = o + 4u;
    let ys = xs + n + 1u;
    let m0s = ys + n + 1u;
    let m1s = m0s + n;
    let cell = min(u32(max((a + PI) * aero_words[o + 2u], 0.0)), cells - 1u);
    // k = number of interior knots x[1..n-1] <= a.
    var k = u32(aero_words[m1s + n + cell]);
    if (k > 0u && aero_words[xs + k] > a) { k -= 1u; }
    if (k + 1u < n && aero_words[xs + k + 1u] <= a) { k += 1u; }
    let x0 = aero_words[xs + k];
    let h = aero_words[xs + k + 1u] - x0;
    let y0 = aero_words[ys + k];
    let y1 = aero_words[ys + k + 1u];
    let m0 = aero_words[m0s + k];
    let m1 = aero_words[m1s + k];
    let t = (a - x0) / h;
    let t2 = t * t;
    let t3 = t2 * t;
    // Hermite basis h00 = 2t^3 - 3t^2 + 1, h10 = t^3 - 2t^2 + t, h01 = 3t^2 - 2t^3, h11 = t^3 - t^2.
    return (2.0 * t3 - 3.0 * t2 + 1.0) * y0 + (t3 - 2.0 * t2 + t) * h * m0
        + (3.0 * t2 - 2.0 * t3) * y1 + (t3 - t2) * h * m1;
}

// Lift + drag (N, world) on a flat segment: v = air velocity relative to the segment, n its upper
// normal, c its chord; f = 1/2 rho s a |v| (c_l |v| l + c_d v) (tangent mode: alpha = atan(v_n/|v_t|))
// or with v projected on the (n, c) plane (chord mode). `half_rho_sa` = 1/2 rho s a.
fn segment_lift_drag(v: vec3<f32>, n: vec3<f32>, c: vec3<f32>, chord_mode: bool, half_rho_sa: f32, polar: vec4<u32>) -> vec3<f32> {
    let vn = dot(v, n);
    if (chord_mode) {
        let vc = dot(v, c);
        let speed = sqrt(vn * vn + vc * vc);
        let alpha = atan2(vn, vc);
        let cl = curve_eval(polar.x, alpha);
        let cd = curve_eval(polar.y, alpha);
        let q = half_rho_sa * speed;
        return (n * vc - c * vn) * (q * cl) + (n * vn + c * vc) * (q * cd);
    }
    let vt = v - n * vn;
    let ut = length(vt);
    let speed = length(v);
    let alpha = atan2(vn, ut);
    let cl = curve_eval(polar.x, alpha);
    let cd = curve_eval(polar.y, alpha);
    let t_hat = vt / max(max(ut, speed * NORMAL_INCIDENCE_EPS), 1e-30);
    // |v| l = |v_t| n - v_n t_hat
    let q = half_rho_sa * speed;
    return (n * ut - t_hat * vn) * (q * cl) + v * (q * cd);
}

// One group's vane segments: theta_i = sum_{k<=i} bend_k, e_i = cos theta_i e + sin theta_i n,
// n_i = cos theta_i n - sin theta_i e, C_i = P_i + l/2 e_i + delta b_t, P_{i+1} = P_i + l e_i.
// Forces and torques about the body's centre of mass are added to fext; the equilibria are
// theta_eq,i = (1/k_i) h . sum_{k>=i} (C_k - P_i) x f_k with h = e x n, and
// phi_eq = c_open/closed . (a . sum_k (C_k - P_0) x f_k), a = -side e.
fn feather_aero_group(body: u32, oset: u32, group: u32, first: u32, last: u32, nseg: u32) {
    let rot = kin_rot[body];
    let com = BODIES[body].com;
    let sigma = spread[group];
    let s_over = overlap[oset];
    var f_sum = vec3<f32>(0.0);
    var t_sum = vec3<f32>(0.0);
    for (var j = first; j < last; j++) {
        let f = feathers[j];
        let fr = feather_frame(f, sigma, twist_of(j));
        let chord = rot * fr.trailing;
        let q_area = HALF_RHO * s_over * f.seg_area;
        let ell = f.length / f32(nseg);
        let offset = fr.trailing * f.vane_offset;
        let chord_mode = f.ids.z == 1u;
        var fk: array<vec3<f32>, MAX_FEATHER_SEGMENTS>;  // body frame
        var ck: array<vec3<f32>, MAX_FEATHER_SEGMENTS>;
        var pk: array<vec3<f32>, MAX_FEATHER_SEGMENTS>;
        var theta = 0.0;
        var p = f.root;
        for (var i = 0u; i < nseg; i++) {
            theta += bend_of(f.ids.x + i);
            let cs = cos(theta);
            let sn = sin(theta);
            let e = fr.shaft * cs + fr.normal * sn;
            let n = fr.normal * cs - fr.shaft * sn;
            let c = p + e * (ell * 0.5) + offset;
            let u = point_velocity_world(body, c);
            let force = segment_lift_drag(wind_now - u, rot * n, chord, chord_mode, q_area, f.polar);
            f_sum += force;
            t_sum += cross(rot * (c - com), force);
            fk[i] = transpose(rot) * force;
            ck[i] = c;
            pk[i] = p;
            p += e * ell;
        }
        let h = cross(fr.shaft, fr.normal);
        var f_acc = vec3<f32>(0.0);
        var m_acc = vec3<f32>(0.0);
        for (var ii = 0u; ii < nseg; ii++) {
            let i = nseg - 1u - ii;
            f_acc += fk[i];
            m_acc += cross(ck[i], fk[i]);
            let tau_i = dot(h, m_acc - cross(pk[i], f_acc));
            set_bend_eq(f.ids.x + i, tau_i * feathers[j].seg_compliance[i]);
        }
        let tau_open = dot(fr.shaft * (-f.side), m_acc - cross(f.root, f_acc));
        set_twist_eq(j, max(tau_open, 0.0) * f.twist_open + min(tau_open, 0.0) * f.twist_closed);
    }
    fext_force[body] += f_sum;
    fext_torque[body] += t_sum;
}
