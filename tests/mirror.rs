//! Mirror symmetry of the birds (`wingfarm::flight::mirror`): a wingbeat and its mirror image,
//! simulated on the f64 reference from mirror-image starts, stay mirror images — exactly (to
//! rounding) for the skeleton and for the aerodynamics of wings and tail; the one break is the
//! Wu & Popović tail fan, whose feathers fan with the tail-spread joint's angle while the joint
//! yaws the fan link, so that its mirror image (the joint at −q) folds the fan instead.

use std::path::PathBuf;

use wingfarm::aero::{FeatherKind, FeatherState};
use wingfarm::flight::mirror::Mirror;
use wingfarm::flight::{RunOptions, Status, WingbeatJob, default_params, evaluate_wingbeat};
use wingfarm::reference::State;
use wingfarm::scene::{Flight, load_flight};
use wingfarm::wingbeat::WingbeatParams;
use wingfarm::wingbeat::params::{TAIL_SPREAD, TAIL_TWIST};

fn flight(name: &str) -> Flight {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("scenes/flights/{name}.toml"));
    load_flight(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn mirror_of(f: &Flight) -> Mirror {
    let aero = f.flyer.aero.as_ref().expect("aero");
    let feathers = aero
        .compile::<f64>(&f.flyer.model)
        .expect("compiles")
        .feathers;
    Mirror::new(&f.flyer.model, &feathers).unwrap_or_else(|e| panic!("{e}"))
}

/// The flight with its tail's feathers held at their spread fan (no spread DOF: σ = 1), so that
/// the tail-spread joint no longer sets the fan.
fn without_tail_fan_coupling(mut f: Flight) -> Flight {
    let aero = f.flyer.aero.as_mut().expect("aero");
    for g in aero
        .feathers
        .iter_mut()
        .filter(|g| g.kind == FeatherKind::Tail)
    {
        g.spread.clear();
    }
    f
}

/// An asymmetric wingbeat: the default with every left wing value moved and the tail twisted.
fn asymmetric(f: &Flight) -> WingbeatParams {
    let mut p = default_params(&f.flyer);
    for i in 0..10 {
        p[i] = 0.25 + 0.05 * i as f64;
    }
    p[TAIL_TWIST] = 0.6;
    p
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The state and the feathers after every step of a wingbeat.
type Steps = Vec<(State<f64>, Option<FeatherState<f64>>)>;

/// The state and feathers after every step of wingbeat `p` from `start`, and E.
fn run(f: &Flight, aero: bool, start: &State<f64>, p: &WingbeatParams) -> (Steps, f64) {
    let mut opts = RunOptions::of_flight(f);
    opts.aero = aero;
    let mut job = WingbeatJob::first_of_flight(f, &opts, Some(p));
    job.start = start;
    let mut out = Vec::new();
    let o =
        evaluate_wingbeat::<f64>(&job, &mut |s, fs| out.push((s.clone(), fs.cloned()))).unwrap();
    assert_eq!(o.status, Status::Ok);
    (out, o.energy)
}

/// The largest difference over the wingbeat between the mirror image of the run of `p` and the
/// run of the mirror image of `p` from the mirrored start: (q, v, feather bend and twist), and
/// the relative difference of E.
fn mirror_error(f: &Flight, aero: bool, p: &WingbeatParams) -> ([f64; 4], f64) {
    let m = mirror_of(f);
    let start = f.initial.clone();
    let (a, ea) = run(f, aero, &start, p);
    let (b, eb) = run(f, aero, &m.state(&start), &m.params(p));
    assert_eq!(a.len(), b.len());
    let mut worst = [0.0f64; 4];
    for ((sa, fa), (sb, fb)) in a.iter().zip(&b) {
        let img = m.state(sa);
        let mut d = [max_diff(&img.q, &sb.q), max_diff(&img.v, &sb.v), 0.0, 0.0];
        if let (Some(fa), Some(fb)) = (fa, fb) {
            let fi = m.feathers(fa);
            d[2] = max_diff(&fi.bend, &fb.bend).max(max_diff(&fi.bend_eq, &fb.bend_eq));
            d[3] = max_diff(&fi.twist, &fb.twist).max(max_diff(&fi.twist_eq, &fb.twist_eq));
        }
        for (w, x) in worst.iter_mut().zip(d) {
            *w = w.max(x);
        }
    }
    (worst, (ea - eb).abs() / ea)
}

#[test]
fn a_wingbeat_and_its_mirror_image_stay_mirror_images() {
    for name in ["eagle_cruise", "raven_cruise", "sparrow_cruise"] {
        let f = without_tail_fan_coupling(flight(name));
        let p = asymmetric(&f);
        // Measured: |Δ| ≤ 4e-13 in q, v and the feathers and 1e-15 in E over a whole wingbeat of
        // each bird (the two runs sum the same terms in different orders); 1e-9 leaves room
        // for other compilers and no room for a sign or a partner gone wrong (the next check).
        for aero in [false, true] {
            let (d, de) = mirror_error(&f, aero, &p);
            eprintln!(
                "{name} (aero {aero}): q {:e}, v {:e}, bend {:e}, twist {:e}, E {de:e}",
                d[0], d[1], d[2], d[3]
            );
            assert!(
                d.iter().all(|x| *x < 1e-9) && de < 1e-9,
                "{name} (aero {aero}): {d:?}, E {de:e}"
            );
        }
        // Not vacuous: the run of p itself is far from symmetric.
        let (a, _) = run(&f, true, &f.initial, &p);
        let m = mirror_of(&f);
        let (end, _) = a.last().expect("steps");
        assert!(
            max_diff(&m.state(end).q, &end.q) > 1e-2,
            "{name}: the wingbeat stays symmetric"
        );
    }
}

#[test]
fn the_features_of_a_mirrored_state_are_the_mirrored_features() {
    use nalgebra::Vector3;
    use wingfarm::db::features::{demands, state_features, up_of};
    use wingfarm::db::mirror::mirror_features;
    use wingfarm::objective::{Path, TrunkState};
    let f = flight("eagle_cruise");
    let m = mirror_of(&f);
    let (a, _) = run(&f, true, &f.initial, &asymmetric(&f));
    let com = wingfarm::reference::Mechanism::<f64>::new(&f.flyer.model).bodies[0].com;
    let up = up_of(&f.flyer.model.gravity);
    // A path that turns left and climbs, and its mirror image.
    let points = [
        [0.0, 0.0, 20.0],
        [4.0, 0.5, 20.3],
        [8.0, 2.0, 20.8],
        [11.0, 4.5, 21.5],
    ];
    let speeds = [12.0, 12.0, 11.5, 11.0];
    let path = |sign: f64| {
        let p: Vec<Vector3<f64>> = points
            .iter()
            .map(|p| Vector3::new(p[0], sign * p[1], p[2]))
            .collect();
        Path::natural_spline(&p, &speeds).unwrap()
    };
    let (left, right) = (path(1.0), path(-1.0));
    let features = |s: &State<f64>, path: &Path| {
        let trunk = TrunkState::from_root(&s.q, &s.v, &com);
        let mut x = state_features(s, &trunk, &up);
        let along = path.closest_s(&trunk.pos, None);
        let d = demands(path, along, &trunk, &up, 3.0, 2.0);
        x[7..].copy_from_slice(&d);
        x
    };
    for (s, _) in a.iter().step_by(60) {
        let want = mirror_features(&features(s, &left));
        let got = features(&m.state(s), &right);
        assert!(max_diff(&want, &got) < 1e-9, "{want:?} against {got:?}");
        assert!(
            want[3].abs() > 1e-3 || want[4].abs() > 1e-3,
            "the states are not symmetric"
        );
    }
}

#[test]
fn the_tail_fan_breaks_the_mirror() {
    // With the fan set by the tail-spread joint, a joint yawed by +q fans the tail by +q and its
    // mirror image, yawed by −q, folds it: the images part although the spread target is 0
    // (the joint is moved by the rest of the motion).
    let f = flight("eagle_cruise");
    let mut p = asymmetric(&f);
    p[TAIL_SPREAD] = 0.0;
    let (d, de) = mirror_error(&f, true, &p);
    eprintln!(
        "eagle_cruise with the tail fan: q {:e}, v {:e}, bend {:e}, E {de:e}",
        d[0], d[1], d[2]
    );
    assert!(d[2] > 1e-4 && de > 1e-4, "{d:?}, E {de:e}");
    // The tail spread is the one joint whose target (limits [0°, 60°]) has no image.
    let m = mirror_of(&f);
    assert_eq!(m.kept, vec!["tail_spread".to_string()]);
}
