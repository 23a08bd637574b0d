// Stage `aero`: per vane segment relative wind, angle of attack, lift and drag (quasi-steady,
// Wu & Popovic 2003 section 4.4), summed into the body forces, and the feathers' bend and twist
// equilibria. Mirrors src/aero/polar.rs (`Curve::eval_with_slope`), src/aero/segment.rs
// (`segment_lift_drag`) and `AeroForces::apply` in src/aero/mod.rs.

const PI: f32 = 3.14159265358979;
const TAU: f32 = 6.28318530717959;

var<private> wind_now: vec3<f32>;  // wind at the current evaluation time, m/s, world

// The held-aerodynamics scheme (src/aero/mod.rs `HeldAero`): the step's first evaluation records
// what stage aero added to each feathered body in the body's frame, f_body = R^T f, tau_body =
// R^T tau; its later evaluations add R f_body, R tau_body at their own orientation R.
var<private> aero_held: bool;
var<private> held_force: array<vec3<f32>, N_BODIES>;
var<private> held_torque: array<vec3<f32>, N_BODIES>;

fn hold_aero(body: u32) {
    let rt = transpose(kin_rot[body]);
    held_force[body] = rt * fext_force[body];
    held_torque[body] = rt * fext_torque[body];
}

fn apply_held_aero(body: u32) {
    fext_force[body] += kin_rot[body] * held_force[body];
    fext_torque[body] += kin_rot[body] * held_torque[body];
}

fn aero_word(i: u32) -> f32 { return aero_vec4[i / 4u][i % 4u]; }

// Piecewise cubic Hermite curve at word offset o: header (n segments, G cells, 1/cell width, 0),
// knots x (n + 1), values y (n + 1), end slopes m0 (n) and m1 (n) per segment, then a lookup of
// G uniform cells over [-pi, pi] giving the segment at each cell's start. Cells are at most half
// the smallest knot spacing, so the segment of alpha is the cell's or a neighbour: no search loop
// (llvmpipe budgets loop iterations per invocation). Angles outside [-pi, pi] are wrapped.
fn curve_eval(o: u32, alpha: f32) -> f32 {
    var a = alpha;
    if (abs(alpha) > PI) { a = alpha - TAU * round(alpha / TAU); }
    a = clamp(a, -PI, PI);
    let n = u32(aero_word(o));
    let cells = u32(aero_word(o + 1u));
    let xs = o + 4u;
    let ys = xs + n + 1u;
    let m0s = ys + n + 1u;
    let m1s = m0s + n;
    let cell = min(u32(max((a + PI) * aero_word(o + 2u), 0.0)), cells - 1u);
    // k = number of interior knots x[1..n-1] <= a.
    var k = u32(aero_word(m1s + n + cell));
    if (k > 0u && aero_word(xs + k) > a) { k -= 1u; }
    if (k + 1u < n && aero_word(xs + k + 1u) <= a) { k += 1u; }
    let x0 = aero_word(xs + k);
    let h = aero_word(xs + k + 1u) - x0;
    let y0 = aero_word(ys + k);
    let y1 = aero_word(ys + k + 1u);
    let m0 = aero_word(m0s + k);
    let m1 = aero_word(m1s + k);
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

// One feather's vane: theta_i = sum_{k<=i} bend_k, e_i = cos theta_i e + sin theta_i n,
// n_i = cos theta_i n - sin theta_i e, C_i = P_i + l/2 e_i + delta b_t, P_{i+1} = P_i + l e_i.
// Forces and torques about the body's centre of mass are added to fext; the equilibria are
// theta_eq,i = (1/k_i) h . sum_{k>=i} (C_k - P_i) x f_k with h = e x n, and
// phi_eq = c_open/closed . (a . sum_k (C_k - P_0) x f_k), a = -side e.
// The generated schedule writes each group's loop over its feathers with the segments unrolled
// (`feather_aero_group_<n>`), so no per-segment array is indexed at run time.

// What the segments of one feather share.
struct Vane {
    frame: FeatherFrame,
    chord: vec3<f32>,      // world
    q_area: f32,           // 1/2 rho s a per segment
    ell: f32,              // segment length, m
    offset: vec3<f32>,     // delta b_t, body frame
    chord_mode: bool,
}

// One vane segment's result.
struct VaneSegment {
    theta: f32,            // accumulated bend Theta_i
    root: vec3<f32>,       // P_i, body frame
    next: vec3<f32>,       // P_{i+1}
    centre: vec3<f32>,     // C_i, body frame
    force: vec3<f32>,      // world, N
    torque: vec3<f32>,     // about the body's centre of mass, world, N m
    body_force: vec3<f32>, // body frame, N
}

fn vane_of(f: Feather, sigma: f32, phi: f32, s_over: f32, rot: mat3x3<f32>, nseg: u32) -> Vane {
    let fr = feather_frame(f, sigma, phi);
    return Vane(fr, rot * fr.trailing, HALF_RHO * s_over * f.seg_area, f.length / f32(nseg),
        fr.trailing * f.vane_offset, f.ids.z == 1u);
}

fn vane_segment(body: BodyFrame, v: Vane, f: Feather, theta: f32, root: vec3<f32>) -> VaneSegment {
    let rot = body.rot;
    let cs = cos(theta);
    let sn = sin(theta);
    let e = v.frame.shaft * cs + v.frame.normal * sn;
    let n = v.frame.normal * cs - v.frame.shaft * sn;
    let c = root + e * (v.ell * 0.5) + v.offset;
    let u = point_velocity_world(body, c);
    let force = segment_lift_drag(wind_now - u, rot * n, v.chord, v.chord_mode, v.q_area, f.polar);
    return VaneSegment(theta, root, root + e * v.ell, c, force, cross(rot * (c - body.com), force),
        transpose(rot) * force);
}

// Walking tip to root: adds segment s to the running sums (body frame) and returns its bend torque
// h . (M - P_i x F) times its compliance.
fn vane_bend_eq(v: Vane, s: VaneSegment, compliance: f32, f_acc: ptr<function, vec3<f32>>, m_acc: ptr<function, vec3<f32>>) -> f32 {
    *f_acc += s.body_force;
    *m_acc += cross(s.centre, s.body_force);
    return dot(cross(v.frame.shaft, v.frame.normal), *m_acc - cross(s.root, *f_acc)) * compliance;
}

fn vane_twist_eq(j: u32, f: Feather, v: Vane, f_acc: vec3<f32>, m_acc: vec3<f32>) {
    let tau_open = dot(v.frame.shaft * (-f.side), m_acc - cross(f.root, f_acc));
    fs_twist_eq[j] = max(tau_open, 0.0) * f.twist_open + min(tau_open, 0.0) * f.twist_closed;
}
