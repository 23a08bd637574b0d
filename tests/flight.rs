//! Flight on the reference (`wingfarm::flight`): one wingbeat of the bundled flight scenes with
//! aerodynamics, feathers and PD control — symmetry, aero on/off, determinism, divergence — and
//! the located errors of bird flight sections and flight files.

use std::path::PathBuf;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use wingfarm::flight::{RunOptions, Status, WingbeatJob, default_params, evaluate_wingbeat};
use wingfarm::reference::State;
use wingfarm::scene::{self, Flight, load_flight, load_flight_str, load_flyer_str};
use wingfarm::wingbeat::WingbeatParams;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn flight(name: &str) -> Flight {
    load_flight(&repo().join("scenes/flights").join(format!("{name}.toml")))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Root position (world), world velocity, roll, pitch, yaw of a free-root state.
fn trunk(s: &State<f64>) -> (Vector3<f64>, Vector3<f64>, [f64; 3]) {
    let rot = UnitQuaternion::from_quaternion(Quaternion::new(s.q[3], s.q[4], s.q[5], s.q[6]));
    let v = rot * Vector3::new(s.v[3], s.v[4], s.v[5]);
    let (r, p, y) = rot.euler_angles();
    (Vector3::new(s.q[0], s.q[1], s.q[2]), v, [r, p, y])
}

#[test]
fn every_bundled_flight_evaluates_to_six_finite_terms() {
    for name in [
        "eagle_cruise",
        "raven_cruise",
        "sparrow_cruise",
        "bald_ibis_level",
        "eagle_flight",
        "raven_flight",
        "sparrow_flight",
        "eagle_gust",
        "eagle_quick",
        "raven_quick",
        "sparrow_quick",
    ] {
        let f = flight(name);
        let opts = RunOptions::of_flight(&f);
        let p = default_params(&f.flyer);
        let params = f.flyer.wingbeat.as_ref().map(|_| &p);
        let job = WingbeatJob::first_of_flight(&f, &opts, params);
        let mut steps = 0;
        let o = evaluate_wingbeat::<f64>(&job, &mut |_, _| steps += 1).unwrap();
        assert_eq!(o.status, Status::Ok, "{name}");
        assert_eq!(steps, o.steps, "{name}: observer called once per step");
        assert!(
            o.terms
                .as_array()
                .iter()
                .all(|x| x.is_finite() && *x >= 0.0),
            "{name}: {:?}",
            o.terms
        );
        assert!(
            o.energy.is_finite() && o.energy > 0.0,
            "{name}: E = {}",
            o.energy
        );
        // The wingbeat moves the bird forward roughly at its cruise speed.
        let dx = o.end_trunk.pos.x - o.start_trunk.pos.x;
        let v0 = o.start_trunk.vel.x;
        let t = o.t1 - o.t0;
        assert!(
            dx > 0.8 * v0 * t && dx < 1.2 * v0 * t,
            "{name}: moved {dx} m in {t} s from {v0} m/s"
        );
    }
}

#[test]
fn the_ibis_is_prescribed_and_scored_over_one_period() {
    let f = flight("bald_ibis_level");
    assert!(f.flyer.wingbeat.is_none());
    let freq = 1.0 / f.prescribed_beat_duration();
    assert!(
        (freq - wingfarm::presets::IBIS_LEVEL_FREQUENCY_1_2KG).abs() < 1e-9,
        "the level-flight frequency of the bird file, got {freq}"
    );
    let opts = RunOptions::of_flight(&f);
    let job = WingbeatJob::first_of_flight(&f, &opts, None);
    let o = evaluate_wingbeat::<f64>(&job, &mut |_, _| {}).unwrap();
    // The body cannot rotate and has no forearm-twist actuators or feathers.
    assert_eq!(
        (o.terms.q, o.terms.omega, o.terms.u, o.terms.b),
        (0.0, 0.0, 0.0, 0.0)
    );
    assert!(o.terms.p.is_finite() && o.terms.v.is_finite());
}

/// The maxima over a wingbeat of |y|, |v_y|, |roll|, |yaw| of the trunk, and the outcome.
fn symmetry_run(f: &Flight, p: &WingbeatParams) -> ([f64; 4], f64) {
    let opts = RunOptions::of_flight(f);
    let job = WingbeatJob::first_of_flight(f, &opts, Some(p));
    let mut worst = [0.0f64; 4];
    let o = evaluate_wingbeat::<f64>(&job, &mut |s, _| {
        let (x, v, rpy) = trunk(s);
        for (w, now) in worst.iter_mut().zip([x.y, v.y, rpy[0], rpy[2]]) {
            *w = w.max(now.abs());
        }
    })
    .unwrap();
    assert_eq!(o.status, Status::Ok);
    (worst, o.energy)
}

#[test]
fn a_symmetric_wingbeat_makes_no_side_force_roll_or_yaw() {
    for name in ["eagle_cruise", "raven_cruise", "sparrow_cruise"] {
        let f = flight(name);
        // Left = right (the default is symmetric; make every side value differ from 0.5 too).
        let mut p = default_params(&f.flyer);
        for i in 0..10 {
            let x = 0.3 + 0.04 * i as f64;
            p[i] = x;
            p[i + 10] = x;
        }
        let ([y, vy, roll, yaw], _) = symmetry_run(&f, &p);
        assert!(
            y < 1e-9 && vy < 1e-9 && roll < 1e-9 && yaw < 1e-9,
            "{name}: |y| {y:e} m, |v_y| {vy:e} m/s, |roll| {roll:e} rad, |yaw| {yaw:e} rad"
        );
        // Not vacuous: a left wing beating deeper than the right rolls the bird.
        let mut q = p;
        q[wingfarm::wingbeat::params::DIHEDRAL_L_DOWN] = 0.1;
        let ([_, _, roll, _], _) = symmetry_run(&f, &q);
        assert!(
            roll > 1e-3,
            "{name}: asymmetric beat rolls only {roll:e} rad"
        );
    }
}

#[test]
fn aerodynamics_on_and_off_differ() {
    let f = flight("eagle_cruise");
    let p = default_params(&f.flyer);
    let on = RunOptions::of_flight(&f);
    let off = RunOptions {
        aero: false,
        ..on.clone()
    };
    let run = |o: &RunOptions| {
        evaluate_wingbeat::<f64>(
            &WingbeatJob::first_of_flight(&f, o, Some(&p)),
            &mut |_, _| {},
        )
        .unwrap()
    };
    let (a, b) = (run(&on), run(&off));
    // Without air the eagle falls ballistically: Δz ≈ −g t²/2 over the wingbeat.
    let t = a.t1 - a.t0;
    let fall = b.start_trunk.pos.z - b.end_trunk.pos.z;
    assert!(
        (fall - 0.5 * 9.81 * t * t).abs() < 0.05 * fall,
        "no-aero fall {fall} m in {t} s"
    );
    assert!(
        (a.end_trunk.pos - b.end_trunk.pos).norm() > 0.1,
        "aero on {:?} vs off {:?}",
        a.end_trunk.pos,
        b.end_trunk.pos
    );
    assert_eq!(b.terms.b, 0.0, "no feathers without aerodynamics");
    assert!(a.terms.b > 0.0);
}

#[test]
fn an_evaluation_is_deterministic() {
    let f = flight("sparrow_cruise");
    let opts = RunOptions::of_flight(&f);
    let p = default_params(&f.flyer);
    let job = WingbeatJob::first_of_flight(&f, &opts, Some(&p));
    let a = evaluate_wingbeat::<f64>(&job, &mut |_, _| {}).unwrap();
    let b = evaluate_wingbeat::<f64>(&job, &mut |_, _| {}).unwrap();
    assert_eq!(a.terms, b.terms);
    assert_eq!(a.energy.to_bits(), b.energy.to_bits());
    assert_eq!(a.end, b.end);
}

#[test]
fn a_diverging_candidate_is_reported_with_infinite_energy() {
    // Parameters are clamped to [0, 1], so make the start absurd instead: 10 km/s.
    let mut f = flight("raven_cruise");
    let vi = f.flyer.model.bodies[0].joint.v_index;
    f.initial.v[vi + 3] = 1e4;
    let opts = RunOptions::of_flight(&f);
    let p = default_params(&f.flyer);
    let job = WingbeatJob::first_of_flight(&f, &opts, Some(&p));
    let o = evaluate_wingbeat::<f64>(&job, &mut |_, _| {}).unwrap();
    assert!(
        matches!(o.status, Status::Diverged { .. }),
        "{:?}",
        o.status
    );
    assert_eq!(o.energy, f64::INFINITY);
    assert!(o.terms.as_array().iter().all(|x| *x == f64::INFINITY));
    // The same in f32 (the GPU's precision): diverged, not a panic.
    let o = evaluate_wingbeat::<f32>(&job, &mut |_, _| {}).unwrap();
    assert!(matches!(o.status, Status::Diverged { .. }));
}

#[test]
fn f32_follows_f64_over_a_wingbeat() {
    let f = flight("raven_cruise");
    let opts = RunOptions::of_flight(&f);
    let p = default_params(&f.flyer);
    let job = WingbeatJob::first_of_flight(&f, &opts, Some(&p));
    let a = evaluate_wingbeat::<f64>(&job, &mut |_, _| {}).unwrap();
    let b = evaluate_wingbeat::<f32>(&job, &mut |_, _| {}).unwrap();
    assert_eq!(b.status, Status::Ok);
    let d = (a.end_trunk.pos - b.end_trunk.pos).norm();
    assert!(d < 1e-2, "f32 end position differs by {d} m");
}

/// The raven file with one substitution (the first occurrence), loaded as a bird.
fn raven_with(from: &str, to: &str) -> Result<scene::Flyer, scene::SceneError> {
    let text = std::fs::read_to_string(repo().join("scenes/birds/raven.toml")).unwrap();
    assert!(text.contains(from), "{from}");
    load_flyer_str(&text.replacen(from, to, 1), "raven.toml")
}

fn line_of(from: &str) -> usize {
    let text = std::fs::read_to_string(repo().join("scenes/birds/raven.toml")).unwrap();
    text[..text.find(from).unwrap()].matches('\n').count() + 1
}

#[test]
fn bird_flight_sections_report_located_errors() {
    let f = raven_with("polar = \"raven\"", "polar = \"hawk\"").unwrap_err();
    assert_eq!(f.key, "aero.feathers[0].polar", "{f}");
    assert_eq!(f.line, line_of("polar = \"raven\""));
    assert!(f.message.contains("unknown polar \"hawk\""), "{f}");
    let f = raven_with("body = \"hand_l\"", "body = \"hand_x\"").unwrap_err();
    assert_eq!(f.key, "aero.feathers[0].body", "{f}");
    let f = raven_with("joint = \"wrist_l_bend\"", "joint = \"wrist\"").unwrap_err();
    assert_eq!(f.key, "aero.feathers[0].spread[0].joint", "{f}");
    let f = raven_with("count = 10", "count = 0").unwrap_err();
    assert_eq!(f.key, "aero.feathers[0]", "{f}");
    assert!(f.message.contains("count"), "{f}");
    let f = raven_with("duration_min = 0.15", "duration_min = 0.5").unwrap_err();
    assert_eq!(f.key, "wingbeat.duration_min", "{f}");
    assert_eq!(f.line, line_of("duration_min = 0.15"));
    let f = raven_with("g_u = 0.1", "g_u = 2").unwrap_err();
    assert_eq!(f.key, "weights.g_u", "{f}");
    let f = raven_with("g_u = 0.1", "g_u = 0.1\nv_sample = \"middle\"").unwrap_err();
    assert_eq!(f.key, "weights.v_sample", "{f}");
    assert_eq!(f.line, line_of("g_u = 0.1") + 1);
    assert!(f.message.contains("expected `end` or `mean`"), "{f}");
    let w = raven_with("g_u = 0.1", "g_u = 0.1\nv_sample = \"mean\"")
        .unwrap()
        .weights;
    assert_eq!(w.v_sample, wingfarm::objective::SpeedSample::Mean);
    let f = raven_with("time_constant = 0.01", "time_constant = \"fast\"").unwrap_err();
    assert!(f.key.starts_with("aero.feathers[0]"), "{f}");
    let f = raven_with("[wingbeat]", "[wingbeat]\nwingspan = 1").unwrap_err();
    assert_eq!(f.key, "wingbeat.wingspan", "{f}");
    // A [wingbeat] section needs the wingbeat joints.
    let ibis = std::fs::read_to_string(repo().join("scenes/birds/bald_ibis.toml")).unwrap();
    let e = load_flyer_str(&format!("{ibis}\n[wingbeat]\n"), "ibis.toml").unwrap_err();
    assert_eq!(e.key, "wingbeat", "{e}");
    // scene::load still returns the bare model of a bird with flight sections.
    let m = scene::load(&repo().join("scenes/birds/raven.toml")).unwrap();
    assert_eq!(m.nv, 21);
}

#[test]
fn presets_carry_their_flight_sections() {
    for (bird, feathers) in [("eagle", 58), ("raven", 54), ("sparrow", 48)] {
        let f = scene::load_flyer(&repo().join(format!("scenes/birds/{bird}.toml"))).unwrap();
        let aero = f.aero.as_ref().unwrap().compile::<f64>(&f.model).unwrap();
        assert_eq!(aero.feathers.feathers.len(), feathers, "{bird}");
        assert_eq!(aero.segments.len(), 0, "{bird}: feathers only");
        assert!(f.wingbeat.is_some(), "{bird}");
    }
    // The paper's weights with w_v × SPEED_WEIGHT_FACTOR (presets.rs says why).
    let w = scene::load_flyer(&repo().join("scenes/birds/sparrow.toml"))
        .unwrap()
        .weights;
    let paper = wingfarm::objective::Weights::sparrow();
    assert_eq!(
        w,
        wingfarm::objective::Weights {
            v: paper.v * wingfarm::presets::SPEED_WEIGHT_FACTOR,
            ..paper
        }
    );
    let c = scene::load_flyer(&repo().join("scenes/birds/sparrow.toml"))
        .unwrap()
        .wingbeat
        .unwrap();
    assert!(c.duration_max <= 0.12, "the sparrow beats fast");
    let ibis = scene::load_flyer(&repo().join("scenes/birds/bald_ibis.toml")).unwrap();
    let aero = ibis.aero.unwrap().compile::<f64>(&ibis.model).unwrap();
    assert_eq!(aero.feathers.feathers.len(), 0);
    assert!(ibis.wingbeat.is_none());
    // Six plates, 2.5 cm slices: each wing ≈ (0.134 + 0.162 + 0.349) / 0.025 slices.
    let n = aero.segments.len();
    assert!((50..=56).contains(&n), "{n} ibis slices");
}

fn flight_err(text: &str) -> scene::SceneError {
    let at = repo().join("tests/fixtures/flights/inline.toml");
    load_flight_str(text, &at).unwrap_err()
}

#[test]
fn flight_files_report_located_errors() {
    let base = std::fs::read_to_string(repo().join("tests/fixtures/flights/base.toml")).unwrap();
    load_flight_str(&base, &repo().join("tests/fixtures/flights/base.toml")).unwrap();
    let e = flight_err(&base.replace(
        "[initial]",
        "[initial]\nrpy = [0, 5, 0]\nquat = [1, 0, 0, 0]",
    ));
    assert_eq!(e.key, "initial.quat", "{e}");
    let e = flight_err(&base.replace("[initial]", "[initial]\njoints = { tail_bend = \"up\" }"));
    assert!(e.key.starts_with("initial.joints"), "{e}");
    let e = flight_err(&base.replace("[[0.0, 0.0, 20.0], [50.0", "[[0.0, 0.0, 20.0], [0.0"));
    assert_eq!(e.key, "path.points[1]", "{e}");
    let e = flight_err(&format!(
        "{base}\n[wind]\ngusts = [{{ start = 0, duration = 0.1, velocity = [0, 1, 0], ramp = 1 }}]\n"
    ));
    assert_eq!(e.key, "wind.gusts[0]", "{e}");
    let e = flight_err(&format!("params = \"nope.toml\"\n{base}"));
    assert_eq!((e.key.as_str(), e.line), ("params", 1), "{e}");
    let e = flight_err(&format!("aero_held = \"yes\"\n{base}"));
    assert_eq!((e.key.as_str(), e.line), ("aero_held", 1), "{e}");
    let at = repo().join("tests/fixtures/flights/base.toml");
    let held = load_flight_str(&format!("aero_held = true\n{base}"), &at).unwrap();
    assert!(held.aero_held && RunOptions::of_flight(&held).scheme().aero_held);
    assert!(!load_flight_str(&base, &at).unwrap().aero_held);
    // A planar root (the ibis) cannot start rotated or off its plane.
    let ibis = std::fs::read_to_string(repo().join("scenes/flights/bald_ibis_level.toml"))
        .unwrap()
        .replace("../birds/", "../../../scenes/birds/");
    let e = flight_err(&ibis.replace(
        "velocity = [16.635, 0.0, -0.3145]",
        "velocity = [16.635, 1.0, -0.3145]",
    ));
    assert_eq!(e.key, "initial.velocity", "{e}");
    let e = flight_err(&ibis.replace("[initial]", "[initial]\nrpy = [0, 5, 0]"));
    assert_eq!(e.key, "initial.rpy", "{e}");
}

/// The held-aerodynamics scheme (`rk4:DT:held`, issue 12 item 2) against the paper's RK4 on the
/// eagle's cruise wingbeat. Holding the aerodynamic forces and feather equilibria over a step
/// makes a zero-order hold of them over Δt, an O(Δt) error per unit time: the gap to RK4 at the
/// same Δt must shrink at first order, log₂(gap(Δt) / gap(Δt/2)) ≈ 1 (a held scheme with a bug
/// would not converge to RK4 at all). Euler has one stage, so its held variant is the same
/// computation, bit for bit.
#[test]
fn held_aerodynamics_converge_to_rk4_at_first_order() {
    use wingfarm::reference::Integrator;
    let f = flight("eagle_cruise");
    let p = default_params(&f.flyer);
    let run = |integrator: Integrator, dt: f64, aero_held: bool| {
        let o = RunOptions {
            dt,
            integrator,
            aero_held,
            ..RunOptions::of_flight(&f)
        };
        let r = evaluate_wingbeat::<f64>(
            &WingbeatJob::first_of_flight(&f, &o, Some(&p)),
            &mut |_, _| {},
        )
        .unwrap();
        assert_eq!(r.status, Status::Ok);
        r
    };
    let (a, b) = (
        run(Integrator::Euler, 2.5e-4, false),
        run(Integrator::Euler, 2.5e-4, true),
    );
    assert_eq!(a.end, b.end, "Euler: held and not held differ");
    assert_eq!(a.energy.to_bits(), b.energy.to_bits());

    let gap = |dt: f64| {
        let (r, h) = (
            run(Integrator::Rk4, dt, false),
            run(Integrator::Rk4, dt, true),
        );
        (r.end_trunk.pos - h.end_trunk.pos).norm() + (r.end_trunk.vel - h.end_trunk.vel).norm()
    };
    let g: Vec<f64> = [1e-3, 5e-4, 2.5e-4].iter().map(|&dt| gap(dt)).collect();
    let orders: Vec<f64> = g.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    eprintln!("held vs RK4 end-trunk gap {g:.3?} at Δt = 1, 0.5, 0.25 ms; orders {orders:.3?}");
    assert!(g[0] > 0.0, "holding the aerodynamics changed nothing");
    for o in orders {
        assert!((o - 1.0).abs() < 0.3, "observed order {o}, expected 1");
    }
}
