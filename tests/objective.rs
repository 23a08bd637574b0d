//! Objective: path arclength and closest points, merging path, desired orientation, and the six
//! terms on analytic trajectories.

mod common;

use std::f64::consts::PI;

use nalgebra::{UnitQuaternion, Vector3};
use wingfarm::objective::orientation::desired_orientation_on_path;
use wingfarm::objective::{
    FinalizeContext, MergeConfig, ObjectiveAccumulator, ObjectiveTerms, Path, PathError,
    TrunkState, Weights, desired_acceleration, desired_orientation, merging_path, rotation_angle,
};

const G: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);

fn circle_points(r: f64, a0: f64, a1: f64, n: usize) -> Vec<Vector3<f64>> {
    (0..n)
        .map(|k| {
            let a = a0 + (a1 - a0) * k as f64 / (n - 1) as f64;
            Vector3::new(r * a.cos(), r * a.sin(), 2.0)
        })
        .collect()
}

#[test]
fn straight_line_arclength_and_queries() {
    let pts = [
        Vector3::new(1.0, 2.0, 3.0),
        Vector3::new(2.0, 4.0, 5.0),
        Vector3::new(4.0, 8.0, 9.0),
        Vector3::new(4.5, 9.0, 10.0),
    ];
    let path = Path::natural_spline(&pts, &[1.0, 2.0, 4.0, 4.0]).unwrap();
    let len = (pts[3] - pts[0]).norm();
    assert!(
        (path.length() - len).abs() < 1e-12 * len,
        "line length {}",
        path.length()
    );
    let dir = (pts[3] - pts[0]) / len;
    for k in 0..=20 {
        let s = len * k as f64 / 20.0;
        let p = path.position(s);
        assert!((p - (pts[0] + dir * s)).norm() < 1e-10, "p({s}) = {p}");
        assert!((path.tangent(s) - dir).norm() < 1e-10);
        assert!(path.curvature(s).0 < 1e-9);
    }
    // speed is linear in s between control points
    let s1 = (pts[1] - pts[0]).norm();
    let s2 = (pts[2] - pts[0]).norm();
    assert!((path.speed(s1) - 2.0).abs() < 1e-9);
    assert!((path.speed(0.5 * (s1 + s2)) - 3.0).abs() < 1e-9);
    assert!((path.velocity(s2) - dir * 4.0).norm() < 1e-9);
    // closest point of an off-line point
    let x = pts[0] + dir * 1.7 + dir.cross(&Vector3::z()).normalize() * 0.4;
    assert!((path.closest_s(&x, None) - 1.7).abs() < 1e-9);
    assert!((path.closest_s(&x, Some(1.0)) - 1.7).abs() < 1e-9);
}

#[test]
fn circle_arc_length_and_curvature() {
    let r = 10.0;
    for (n, tol) in [(17, 1e-3), (65, 1e-4)] {
        let pts = circle_points(r, 0.0, PI, n);
        let path = Path::natural_spline(&pts, &vec![5.0; n]).unwrap();
        let expect = r * PI;
        let rel = (path.length() - expect).abs() / expect;
        assert!(
            rel < tol,
            "half circle with {n} points: length {} vs {expect}",
            path.length()
        );
        // curvature away from the natural ends: 1/r, normal toward the centre
        let s = 0.5 * path.length();
        let (k, nrm) = path.curvature(s);
        assert!((k * r - 1.0).abs() < 10.0 * tol, "κ r = {}", k * r);
        let p = path.position(s);
        let to_centre = (Vector3::new(0.0, 0.0, 2.0) - p).normalize();
        assert!((nrm - to_centre).norm() < 10.0 * tol);
        // position(s) consistent with arclength: s of a point at angle a ≈ r a
        for a in [0.7, 1.3, 2.2] {
            let s = r * a;
            let p = path.position(s);
            let ang = p.y.atan2(p.x);
            assert!(
                (ang - a).abs() < 10.0 * tol,
                "angle at s = {s}: {ang} vs {a}"
            );
        }
    }
}

#[test]
fn closest_point_on_a_circle() {
    let r = 5.0;
    let pts = circle_points(r, 0.0, 1.5 * PI, 97);
    let path = Path::natural_spline(&pts, &vec![3.0; 97]).unwrap();
    for (a, rho, z) in [(0.4, 6.5, 2.0), (2.0, 3.0, 2.5), (3.9, 5.0, 1.0)] {
        let x = Vector3::new(rho * f64::cos(a), rho * f64::sin(a), z);
        let s = path.closest_s(&x, None);
        let p = path.position(s);
        let ang = p.y.atan2(p.x).rem_euclid(2.0 * PI);
        assert!((ang - a).abs() < 1e-4, "closest angle {ang} vs {a}");
        assert!((s - r * a).abs() < 1e-3 * r, "closest s {s} vs {}", r * a);
        // with a hint nearby, the same answer; the residual is normal to the path
        assert!((path.closest_s(&x, Some(s + 0.3)) - s).abs() < 1e-9);
        assert!((x - p).dot(&path.tangent(s)).abs() < 1e-8);
    }
    // a hint far away along the path restricts the search to its neighbourhood
    let x = Vector3::new(0.0, 5.2, 2.0); // near a = π/2
    let s_local = path.closest_s(&x, Some(r * PI / 2.0 + 0.1));
    assert!((s_local - r * PI / 2.0).abs() < 1e-2);
}

#[test]
fn path_errors() {
    let p = Vector3::zeros();
    assert_eq!(
        Path::natural_spline(&[p], &[1.0]).unwrap_err(),
        PathError::TooFewPoints(1)
    );
    assert_eq!(
        Path::natural_spline(&[p, p], &[1.0, 1.0]).unwrap_err(),
        PathError::Coincident(0, 1)
    );
    assert!(matches!(
        Path::natural_spline(&[p, Vector3::x()], &[1.0]),
        Err(PathError::SpeedCount { .. })
    ));
}

#[test]
fn merging_path_rejoins_the_path() {
    let r = 20.0;
    let pts = circle_points(r, 0.0, PI, 33);
    let speeds: Vec<f64> = (0..33).map(|k| 8.0 + k as f64 * 0.1).collect();
    let path = Path::natural_spline(&pts, &speeds).unwrap();
    // a bird 1.5 m outside the path at a = 0.5, flying 20° off the tangent
    let a: f64 = 0.5;
    let pos = Vector3::new((r + 1.5) * a.cos(), (r + 1.5) * a.sin(), 2.3);
    let t = Vector3::new(-a.sin(), a.cos(), 0.0);
    let vel = UnitQuaternion::from_scaled_axis(Vector3::z() * 0.35) * t * 9.0;
    let cfg = MergeConfig::default();
    let m = merging_path(&path, &pos, &vel, None, &cfg);
    assert!(
        (m.path.position(0.0) - pos).norm() < 1e-12,
        "p′ starts at the bird"
    );
    assert!(
        (m.path.tangent(0.0) - vel.normalize()).norm() < 1e-9,
        "p′ leaves along v0"
    );
    assert!((m.s_start - r * a).abs() < 0.01);
    let d = (pos - path.position(m.s_start)).norm();
    assert!(
        (d - (1.5f64 * 1.5 + 0.3 * 0.3).sqrt()).abs() < 1e-4,
        "distance to the path {d}"
    );
    let look = (cfg.distance_factor * d).max(cfg.min_length);
    assert!((m.s_join - (m.s_start + look)).abs() < 1e-9);
    // at the join p′ is at p(s_j), tangent to p; beyond, it is p shifted in arclength
    let pj = path.position(m.s_join);
    assert!((m.path.position(m.join) - pj).norm() < 1e-9);
    assert!((m.path.tangent(m.join) - path.tangent(m.s_join)).norm() < 1e-6);
    for ds in [0.5, 3.0, 10.0] {
        let p1 = m.path.position(m.join + ds);
        let p2 = path.position(m.s_join + ds);
        assert!(
            (p1 - p2).norm() < 1e-8,
            "p′ beyond the join at +{ds}: {p1} vs {p2}"
        );
        let v1 = m.path.velocity(m.join + ds);
        assert!((v1 - path.velocity(m.s_join + ds)).norm() < 1e-6);
    }
    assert!((m.path.length() - (m.join + path.length() - m.s_join)).abs() < 1e-8);
    // speeds keep the path's magnitudes, directions along p′
    assert!((m.path.speed(0.0) - path.speed(m.s_start)).abs() < 1e-12);
    assert!((m.path.speed(m.join) - path.speed(m.s_join)).abs() < 1e-9);
    let mid = 0.5 * m.join;
    let s_orig = m.s_start + 0.5 * (m.s_join - m.s_start);
    assert!((m.path.speed(mid) - path.speed(s_orig)).abs() < 1e-9);
    assert!((m.path.velocity(mid).normalize() - m.path.tangent(mid)).norm() < 1e-12);
    // p′ approaches p monotonically enough: its distance to p at the middle is below the start's
    let dmid =
        (m.path.position(mid) - path.position(path.closest_s(&m.path.position(mid), None))).norm();
    assert!(dmid < 1.5, "merging path half-way is {dmid} m from p");
}

#[test]
fn desired_orientation_cases() {
    let up = Vector3::z();
    // level straight flight: upright, facing the velocity
    let q = desired_orientation(&(-G), &Vector3::new(0.0, 7.0, 0.0), &Vector3::x(), &G);
    assert!((q * Vector3::z() - up).norm() < 1e-12);
    assert!((q * Vector3::x() - Vector3::y()).norm() < 1e-12);
    // a level left turn (centripetal toward +y while flying +x): banked left, facing +x
    let a = Vector3::new(0.0, 9.81, 9.81);
    let q = desired_orientation(&a, &Vector3::x(), &Vector3::x(), &G);
    let z = q * Vector3::z();
    assert!((z - a.normalize()).norm() < 1e-12);
    let x = q * Vector3::x();
    assert!((x - Vector3::x()).norm() < 1e-12, "forward {x}");
    assert!((q * Vector3::y()).z < 0.0, "left wing down in a left turn");
    // a climbing path: the forward axis' horizontal part follows the velocity's
    let q = desired_orientation(&(-G), &Vector3::new(3.0, 0.0, 4.0), &Vector3::y(), &G);
    let x = q * Vector3::x();
    assert!(x.y.abs() < 1e-12 && x.x > 0.0);
    // vertical velocity: facing falls back on the given forward axis
    let q = desired_orientation(
        &(-G),
        &Vector3::new(0.0, 0.01, 5.0),
        &Vector3::new(-1.0, 0.0, 0.3),
        &G,
    );
    let x = q * Vector3::x();
    assert!(
        (x - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-12,
        "fallback facing {x}"
    );
    // deceleration pitches back: up axis tilted against the motion
    let pts = [Vector3::zeros(), Vector3::new(10.0, 0.0, 0.0)];
    let path = Path::natural_spline(&pts, &[5.0, 5.0]).unwrap();
    let acc = desired_acceleration(&path, 5.0, 8.0, 6.0, 0.5, &G);
    assert!((acc - Vector3::new(-4.0, 0.0, 9.81)).norm() < 1e-12);
    let acc = desired_acceleration(&path, 5.0, 6.0, 8.0, 0.5, &G);
    assert!(
        (acc - Vector3::new(0.0, 0.0, 9.81)).norm() < 1e-12,
        "no forward term"
    );
    // γ
    let r = UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -0.2, 0.5));
    let s = r * UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.7, 0.0));
    assert!((rotation_angle(&r, &s) - 0.7).abs() < 1e-12);
    let flipped = UnitQuaternion::new_unchecked(-s.into_inner());
    assert!(
        (rotation_angle(&r, &flipped) - 0.7).abs() < 1e-12,
        "q and −q are the same"
    );
}

/// A rigid trunk carried along `path` from `s0` at constant speed `v` for `n` steps of `dt`,
/// with the desired orientation at every instant; returns the accumulator and both ends.
fn follow(
    path: &Path,
    s0: f64,
    v: f64,
    dt: f64,
    n: usize,
    wobble: f64,
) -> (ObjectiveAccumulator<f64>, TrunkState, TrunkState) {
    let rot_at = |s: f64, t: f64| {
        let q =
            desired_orientation_on_path(path, s, v, v, 1.0, &G, &Vector3::zeros(), &Vector3::x());
        // optional back-and-forth roll that returns to zero at both ends
        q * UnitQuaternion::from_scaled_axis(
            Vector3::x() * wobble * (2.0 * PI * t / (n as f64 * dt)).sin(),
        )
    };
    let state = |k: usize| {
        let s = s0 + v * dt * k as f64;
        TrunkState {
            pos: path.position(s),
            vel: path.velocity(s),
            rot: rot_at(s, dt * k as f64),
        }
    };
    let mut acc = ObjectiveAccumulator::new();
    for k in 0..n {
        let (a, b) = (state(k), state(k + 1));
        let omega = (a.rot.inverse() * b.rot).scaled_axis() / dt;
        acc.update(dt, &omega, [0.0, 0.0], k % 2 == 0, &[-0.5, 0.0, -1.0]);
    }
    (acc, state(0), state(n))
}

fn terms_of(
    path: &Path,
    acc: &ObjectiveAccumulator<f64>,
    a: &TrunkState,
    b: &TrunkState,
    hint: f64,
) -> ObjectiveTerms {
    let w = Weights::eagle();
    let ctx = FinalizeContext {
        path,
        hint: Some(hint),
        mass: 3.7,
        gravity: G,
        wind: Vector3::zeros(),
        weights: &w,
    };
    acc.finalize(&ctx, a, b).terms
}

fn assert_all_small(t: &ObjectiveTerms, tol: f64, what: &str) {
    for (name, x) in ["p", "v", "q", "ω", "u", "b"].iter().zip(t.as_array()) {
        assert!(x.abs() <= tol, "{what}: E_{name} = {x} should be 0");
    }
}

#[test]
fn terms_vanish_on_an_exactly_followed_path() {
    // straight climb at 8 m/s
    let pts = [Vector3::new(0.0, 0.0, 1.0), Vector3::new(30.0, 10.0, 6.0)];
    let path = Path::natural_spline(&pts, &[8.0, 8.0]).unwrap();
    let (acc, a, b) = follow(&path, 2.0, 8.0, 0.001, 400, 0.0);
    let t = terms_of(&path, &acc, &a, &b, 5.2);
    assert_all_small(&t, 1e-16, "straight climb");
    assert!(t.weighted(&Weights::eagle()) < 1e-12);
    // level turn of radius 15 m at 9 m/s: banked, yawing at a constant rate
    let pts = circle_points(15.0, 0.0, 1.5 * PI, 121);
    let path = Path::natural_spline(&pts, &vec![9.0; 121]).unwrap();
    let s0 = 15.0 * 1.5;
    let (acc, a, b) = follow(&path, s0, 9.0, 0.001, 500, 0.0);
    let t = terms_of(&path, &acc, &a, &b, s0 + 4.5);
    // E_ω: ∫|ω| = max|ω|Δt = Δγ up to the spline's curvature ripple (a natural spline through
    // points 0.6 m apart on a 15 m circle: κ within about 2e-4 of 1/r, so max|ω| is that much
    // above the mean rate)
    assert!(
        acc.omega_integral > 0.25,
        "the trunk turns: ∫|ω| = {}",
        acc.omega_integral
    );
    assert!(
        t.omega < 2e-4 * acc.omega_integral,
        "level turn: E_ω = {}",
        t.omega
    );
    assert_all_small(&ObjectiveTerms { omega: 0.0, ..t }, 1e-10, "level turn");
}

#[test]
fn each_term_grows_with_its_own_deviation() {
    let pts = [Vector3::new(0.0, 0.0, 1.0), Vector3::new(30.0, 10.0, 6.0)];
    let path = Path::natural_spline(&pts, &[8.0, 8.0]).unwrap();
    let dir = (pts[1] - pts[0]).normalize();
    let side = Vector3::z().cross(&dir).normalize();
    let (acc, a, b) = follow(&path, 2.0, 8.0, 0.001, 400, 0.0);
    let base = terms_of(&path, &acc, &a, &b, 5.2);
    assert_all_small(&base, 1e-16, "base");

    // E_p: end 0.3 m to the side
    let mut b2 = b;
    b2.pos += side * 0.3;
    let t = terms_of(&path, &acc, &a, &b2, 5.2);
    assert!((t.p - 0.09).abs() < 1e-9, "E_p = {}", t.p);
    assert!(t.v < 1e-16 && t.q < 1e-16, "only E_p changes: {t:?}");

    // E_v: end velocity off by 0.5 m/s sideways (faster, so no deceleration term)
    let mut b2 = b;
    b2.vel += side * 0.5;
    let t = terms_of(&path, &acc, &a, &b2, 5.2);
    assert!(
        (t.v - 0.25).abs() < 1e-9 && t.p < 1e-16 && t.q < 1e-16,
        "{t:?}"
    );

    // E_q: end orientation rolled by 0.2 rad
    let mut b2 = b;
    b2.rot *= UnitQuaternion::from_scaled_axis(Vector3::x() * 0.2);
    let t = terms_of(&path, &acc, &a, &b2, 5.2);
    assert!(
        (t.q - 0.04).abs() < 1e-9 && t.p < 1e-16 && t.v < 1e-16,
        "{t:?}"
    );

    // E_ω: a roll wobble out and back (net rotation 0) is rotation beyond what is needed
    let (acc_w, a_w, b_w) = follow(&path, 2.0, 8.0, 0.001, 400, 0.3);
    let t = terms_of(&path, &acc_w, &a_w, &b_w, 5.2);
    assert!(t.omega > 0.3, "E_ω = {}", t.omega);
    assert!(t.q < 1e-12 && t.p < 1e-16, "{t:?}");

    // E_u: forearm torque in the upstroke counts, in the downstroke not
    let mut acc_u = acc;
    acc_u.update(0.001, &Vector3::zeros(), [2.0, -1.0], false, &[]);
    let t = terms_of(&path, &acc_u, &a, &b, 5.2);
    assert!(t.u == 0.0, "downstroke torque is free: {}", t.u);
    acc_u.update(0.001, &Vector3::zeros(), [2.0, -1.0], true, &[]);
    let t = terms_of(&path, &acc_u, &a, &b, 5.2);
    let expect = (0.1 * (4.0 + 1.0) * 0.001 + 0.9 * (4.0 + 1.0)) / (3.7 * 3.7);
    assert!((t.u - expect).abs() < 1e-12, "E_u = {} vs {expect}", t.u);

    // E_b: a feather moving backward at 2 m/s for one step, among 4
    let mut acc_b = acc;
    acc_b.update(
        0.001,
        &Vector3::zeros(),
        [0.0; 2],
        true,
        &[2.0, -3.0, 0.0, 0.0],
    );
    let t = terms_of(&path, &acc_b, &a, &b, 5.2);
    assert!((t.b - 4.0 * 0.001 / 4.0).abs() < 1e-15, "E_b = {}", t.b);
}

#[test]
fn diverged_terms_weigh_infinite() {
    let t = ObjectiveTerms {
        p: f64::NAN,
        v: 0.0,
        q: 0.0,
        omega: 0.0,
        u: 0.0,
        b: 0.0,
    };
    assert_eq!(t.weighted(&Weights::sparrow()), f64::INFINITY);
    let w = Weights::sparrow();
    assert_eq!(
        (w.p, w.v, w.q, w.omega, w.u, w.b),
        (10000.0, 100.0, 300.0, 2.0, 1.0, 100.0)
    );
    let e = Weights::default();
    assert_eq!(
        (e.p, e.v, e.q, e.omega, e.u, e.b),
        (1000.0, 10.0, 300.0, 2.0, 1.0, 100.0)
    );
    assert_eq!(Weights::raven(), e);
    let m = MergeConfig::default();
    assert_eq!((m.distance_factor, m.min_length), (4.0, 1.0));
    let w: Weights = toml::from_str("p = 5.0").unwrap();
    assert_eq!(w.p, 5.0);
    assert_eq!(w.v, Weights::eagle().v);
    assert_eq!((w.g_omega, w.g_u), (0.5, 0.1));
    assert!(toml::from_str::<Weights>("w_p = 5.0").is_err());
}

#[test]
fn trunk_state_from_root_coordinates() {
    let rot = UnitQuaternion::from_scaled_axis(Vector3::new(0.1, 0.5, -0.3));
    let qv = rot.into_inner();
    let q = [1.0, 2.0, 3.0, qv.w, qv.i, qv.j, qv.k];
    let v = [0.0, 0.0, 2.0, 1.0, 0.0, 0.0];
    let com = Vector3::new(0.1, 0.0, 0.0);
    let s = TrunkState::from_root(&q, &v, &com);
    assert!((s.pos - (Vector3::new(1.0, 2.0, 3.0) + rot * com)).norm() < 1e-12);
    // v_com = R (v_body + ω × com) = R (1, 0.2, 0)
    assert!((s.vel - rot * Vector3::new(1.0, 0.2, 0.0)).norm() < 1e-12);
    assert!(rotation_angle(&s.rot, &rot) < 1e-12);
}

/// The per-step plumbing of one wingbeat: controller + simulator + accumulator + merging path,
/// in f64 and f32, on the hand-built test bird falling without aerodynamics.
#[test]
fn one_wingbeat_end_to_end() {
    use common::testbird::test_bird;
    use wingfarm::control::WingbeatController;
    use wingfarm::reference::{Integrator, Simulator, State};
    use wingfarm::wingbeat::{WingbeatConfig, WingbeatParams};

    fn run<T: wingfarm::reference::Real>() -> ObjectiveTerms {
        let model = test_bird();
        let cfg = WingbeatConfig::default();
        let (a, b) = (
            WingbeatParams::neutral(),
            WingbeatParams { values: [0.7; 27] },
        );
        let mut ctl = WingbeatController::<T>::new(&model, &cfg, Some(&a), &b, 0.2).unwrap();
        let dt = 5e-4;
        let mut sim = Simulator::<T>::new(&model, Integrator::Rk4, dt);
        let cast = |x: f64| -> T { nalgebra::convert(x) };
        let mut q: Vec<T> = model.neutral_q().into_iter().map(cast).collect();
        q[2] = cast(10.0);
        let mut v = vec![T::zero(); model.nv];
        v[3] = cast(6.0); // flying +x at 6 m/s
        let mut state = State {
            t: ctl.targets.sim_start(),
            q,
            v,
        };
        let com = model.bodies[0].com;
        let pts = [Vector3::new(-5.0, 0.0, 10.0), Vector3::new(40.0, 0.0, 10.0)];
        let path = Path::natural_spline(&pts, &[6.0, 6.0]).unwrap();
        let start = TrunkState::from_root(&state.q, &state.v, &com);
        let merge = merging_path(&path, &start.pos, &start.vel, None, &MergeConfig::default());
        let mut acc = ObjectiveAccumulator::<T>::new();
        let t_end = ctl.targets.t_end();
        while state.t < t_end - cast(0.5 * dt) {
            sim.step_with(&mut state, &mut ctl);
            let omega = Vector3::new(state.v[0], state.v[1], state.v[2]);
            let tau = ctl.forearm_torques(state.t, &state.q, &state.v);
            let up = ctl.targets.is_upstroke(state.t);
            acc.update(cast(dt), &omega, tau, up, &[]);
        }
        assert!(state.is_finite());
        let end = TrunkState::from_root(&state.q, &state.v, &com);
        let w = Weights::eagle();
        let ctx = FinalizeContext {
            path: &merge.path,
            hint: None,
            mass: model.total_mass(),
            gravity: G,
            wind: Vector3::zeros(),
            weights: &w,
        };
        acc.finalize(&ctx, &start, &end).terms
    }
    let t64 = run::<f64>();
    let t32 = run::<f32>();
    for (name, (a, b)) in ["p", "v", "q", "ω", "u"]
        .iter()
        .zip(t64.as_array().iter().zip(t32.as_array()))
    {
        assert!(a.is_finite() && *a >= 0.0, "E_{name} = {a}");
        assert!(
            (a - b).abs() <= 1e-3 * (1.0 + a.abs()),
            "E_{name}: f64 {a} vs f32 {b}"
        );
    }
    // it fell for a wingbeat: position and velocity errors are clearly non-zero
    assert!(t64.p > 0.05 && t64.v > 1.0, "{t64:?}");
    assert!(t64.u > 0.0, "forearm torques in the upstroke");
    assert_eq!(t64.b, 0.0);
}

/// E_v with [`SpeedSample::Mean`] against the paper's end sample: a trunk on a straight path whose
/// speed swings, s(t) = s0 + (V − d) t + (A T / 2π) sin(2π t / T) over one wingbeat of T, so its
/// speed is V − d + A cos(2π t / T) and its mean over the wingbeat V − d. With A = d it ends at
/// exactly the desired V: the end sample sees no error, the mean sees d². On the exactly
/// followed level turn both vanish.
#[test]
fn the_mean_speed_sample_sees_through_the_wingbeat_swing() {
    use wingfarm::objective::SpeedSample;
    let pts = [Vector3::new(0.0, 0.0, 1.0), Vector3::new(60.0, 20.0, 11.0)];
    let (v, d, period, s0) = (12.0, 0.4, 0.3, 3.0);
    let path = Path::natural_spline(&pts, &[v, v]).unwrap();
    let state = |t: f64| {
        let w = 2.0 * PI / period;
        let s = s0 + (v - d) * t + d / w * (w * t).sin();
        TrunkState {
            pos: path.position(s),
            vel: path.tangent(s) * (v - d + d * (w * t).cos()),
            rot: UnitQuaternion::identity(),
        }
    };
    let n = 300;
    let mut acc = ObjectiveAccumulator::new();
    for _ in 0..n {
        acc.update(period / n as f64, &Vector3::zeros(), [0.0, 0.0], false, &[]);
    }
    let (a, b) = (state(0.0), state(period));
    let e_v = |sample: SpeedSample| {
        let w = Weights {
            v_sample: sample,
            ..Weights::eagle()
        };
        let ctx = FinalizeContext {
            path: &path,
            hint: Some(s0 + v * period),
            mass: 3.7,
            gravity: G,
            wind: Vector3::zeros(),
            weights: &w,
        };
        acc.finalize(&ctx, &a, &b).terms.v
    };
    assert!(
        e_v(SpeedSample::End) < 1e-20,
        "end sample: {}",
        e_v(SpeedSample::End)
    );
    let mean = e_v(SpeedSample::Mean);
    assert!(
        (mean - d * d).abs() < 1e-9,
        "mean sample: {mean}, expected {}",
        d * d
    );

    // The level turn of `terms_vanish_on_an_exactly_followed_path`, flown exactly: the mean
    // velocity is the arc's chord over its time, which is the desired mean.
    let pts = circle_points(15.0, 0.0, 1.5 * PI, 121);
    let path = Path::natural_spline(&pts, &vec![9.0; 121]).unwrap();
    let s0 = 15.0 * 1.5;
    let (acc, a, b) = follow(&path, s0, 9.0, 0.001, 500, 0.0);
    let w = Weights {
        v_sample: SpeedSample::Mean,
        ..Weights::eagle()
    };
    let ctx = FinalizeContext {
        path: &path,
        hint: Some(s0 + 4.5),
        mass: 3.7,
        gravity: G,
        wind: Vector3::zeros(),
        weights: &w,
    };
    let t = acc.finalize(&ctx, &a, &b).terms;
    assert!(t.v < 1e-12, "level turn, mean sample: E_v = {}", t.v);
}
