// Stage `feathers`: spread fractions, shaft frames, overlap scales, the first-order bend/twist
// update and the backward speeds b_j. Mirrors src/aero/feathers.rs (`feather_frames`,
// `FeatherState::update`) and `AeroForces::backward_speeds` in src/aero/mod.rs.
//
// The generated schedule calls the per-group functions in loops over the feather groups, with
// the group's body frame, overlap set, spread group, feather range and first segment read from
// its group table and the segment count as a literal (feathers of a group share all of them).

struct FeatherFrame {
    shaft: vec3<f32>,     // e
    normal: vec3<f32>,    // n (before bending)
    trailing: vec3<f32>,  // b_t
}

var<private> spread: array<f32, MAX_GROUPS>;          // sigma per group
var<private> overlap: array<f32, MAX_SETS>;           // s per overlap set
var<private> set_area: array<vec3<f32>, MAX_SETS>;    // vector area of the set's polygon, m^2
var<private> set_prev_root: array<vec3<f32>, MAX_SETS>;
var<private> set_prev_tip: array<vec3<f32>, MAX_SETS>;
var<private> set_started: array<bool, MAX_SETS>;

// The candidate's feather state (src/aero/feathers.rs FeatherState): bend theta per vane segment and
// opening twist phi per feather, rad, with their equilibria from the latest force evaluation.
var<private> fs_bend: array<f32, N_SEGMENTS>;
var<private> fs_twist: array<f32, N_FEATHERS>;
var<private> fs_bend_eq: array<f32, N_SEGMENTS>;
var<private> fs_twist_eq: array<f32, N_FEATHERS>;

fn fstate(k: u32) -> u32 { return k * params.capacity + cand; }

fn load_feathers() {
    for (var k = 0u; k < N_SEGMENTS; k++) { fs_bend[k] = feather_state[fstate(k)]; }
    for (var j = 0u; j < N_FEATHERS; j++) { fs_twist[j] = feather_state[fstate(N_SEGMENTS + j)]; }
}

// Stores bend and twist (and, for the probe, the equilibria).
fn store_feathers(with_eq: bool) {
    for (var k = 0u; k < N_SEGMENTS; k++) { feather_state[fstate(k)] = fs_bend[k]; }
    for (var j = 0u; j < N_FEATHERS; j++) { feather_state[fstate(N_SEGMENTS + j)] = fs_twist[j]; }
    if (with_eq) {
        for (var k = 0u; k < N_SEGMENTS; k++) { feather_state[fstate(N_SEGMENTS + N_FEATHERS + k)] = fs_bend_eq[k]; }
        for (var j = 0u; j < N_FEATHERS; j++) { feather_state[fstate(2u * N_SEGMENTS + N_FEATHERS + j)] = fs_twist_eq[j]; }
    }
}

// A feather group's body, copied out of the kinematics by the generated `body_frame(i)` with a
// literal index per body: the groups are looped over, but the kinematics arrays are never
// indexed at run time (which would take them out of registers on llvmpipe).
struct BodyFrame {
    rot: mat3x3<f32>,  // body -> world
    pos: vec3<f32>,    // body origin, world, m
    vel: Motion,       // spatial velocity, body coords
    com: vec3<f32>,    // centre of mass, body frame, m
}

fn point_world(b: BodyFrame, p: vec3<f32>) -> vec3<f32> { return b.pos + b.rot * p; }
fn point_velocity_world(b: BodyFrame, p: vec3<f32>) -> vec3<f32> {
    return b.rot * (b.vel.lin + cross(b.vel.ang, p));
}

// psi = psi_fold + dpsi sigma; chi = chi_fold + dchi sigma - side phi;
// e = cos psi e0 + sin psi perp0, n = cos chi p + sin chi (e x p), b_t = side (n x e).
fn feather_frame(f: Feather, sigma: f32, phi: f32) -> FeatherFrame {
    let psi = f.fan_folded + f.fan_delta * sigma;
    let chi = f.twist_folded + f.twist_delta * sigma - f.side * phi;
    let e = f.dir0 * cos(psi) + f.perp0 * sin(psi);
    let p = f.plane_normal;
    let n = p * cos(chi) + cross(e, p) * sin(chi);
    return FeatherFrame(e, n, cross(n, e) * f.side);
}

// The overlap sets' polygon areas: quad (r_prev, r_j, t_j, t_prev) of consecutive feathers of a
// set has the vector area 1/2 (t_j - r_prev) x (t_prev - r_j) (world frame).
fn feather_frames_group(body: BodyFrame, oset: u32, group: u32, first: u32, last: u32) {
    let sigma = spread[group];
    for (var j = first; j < last; j++) {
        let f = feather_table[j];
        let fr = feather_frame(f, sigma, fs_twist[j]);
        let root_w = point_world(body, f.root);
        let tip_w = point_world(body, f.root + fr.shaft * f.length);
        if (set_started[oset]) {
            set_area[oset] += cross(tip_w - set_prev_root[oset], set_prev_tip[oset] - root_w) * 0.5;
        }
        set_prev_root[oset] = root_w;
        set_prev_tip[oset] = tip_w;
        set_started[oset] = true;
    }
}

// s = min(1, |a_set| / sum a_i) for a set of several feathers, else 1.
fn set_overlap(oset: u32, inv_area: f32, several: bool) {
    overlap[oset] = select(1.0, min(length(set_area[oset]) * inv_area, 1.0), several);
    set_area[oset] = vec3<f32>(0.0);
    set_started[oset] = false;
}

// theta <- theta_eq + (theta - theta_eq) exp(-dt/T_c), per segment and for the twist, for the
// feathers [first, last) of a group of `nseg` segments each from segment `seg_first` on (the
// generated `feathers_update` calls it per group, in feather order).
fn feathers_update_group(first: u32, last: u32, seg_first: u32, nseg: u32) {
    for (var j = first; j < last; j++) {
        let f = feather_table[j];
        let k0 = seg_first + (j - first) * nseg;
        for (var i = 0u; i < nseg; i++) {
            let k = k0 + i;
            fs_bend[k] = fs_bend_eq[k] + (fs_bend[k] - fs_bend_eq[k]) * f.decay;
        }
        fs_twist[j] = fs_twist_eq[j] + (fs_twist[j] - fs_twist_eq[j]) * f.decay;
    }
}

// Sum of b_j^2 over a group, b_j = max(0, (u - wind) . e_end): the speed at which the tip segment's
// centre moves backward along its own shaft through the air.
fn backward_speeds_group(body: BodyFrame, group: u32, first: u32, last: u32, nseg: u32, seg_first: u32) -> f32 {
    let sigma = spread[group];
    let rot = body.rot;
    var sum = 0.0;
    for (var j = first; j < last; j++) {
        let f = feather_table[j];
        let fr = feather_frame(f, sigma, fs_twist[j]);
        let ell = f.length / f32(nseg);
        var theta = 0.0;
        var p = f.root;
        var e = fr.shaft;
        let k0 = seg_first + (j - first) * nseg;
        for (var i = 0u; i < nseg; i++) {
            theta += fs_bend[k0 + i];
            e = fr.shaft * cos(theta) + fr.normal * sin(theta);
            if (i + 1u < nseg) { p += e * ell; }
        }
        let c = p + e * (ell * 0.5) + fr.trailing * f.vane_offset;
        let u = point_velocity_world(body, c) - wind_now;
        let b = max(dot(u, rot * e), 0.0);
        sum += b * b;
    }
    return sum;
}
