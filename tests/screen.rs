//! Cheaper schemes (issue 12 item 2). `wingfarm screen` end to end on the CPU backend (the f64
//! reference, so every scheme is the reference's own): the scene's scheme screens itself
//! perfectly, a scheme's time step really changes the steps taken, and bad arguments fail
//! clearly. `[optimize] screen` / `fly --screen`: the optimizer scores with the cheaper scheme and
//! the winners are verified at the scene's.

mod binary;

use binary::{repo, stderr, stdout, tmp, wingfarm};
use serde_json::Value;
use wingfarm::farm::{BackendChoice, BatchEvaluator};
use wingfarm::reference::{Integrator, Scheme};
use wingfarm::scene::load_flight;
use wingfarm::synth::Synth;

/// `screen` of the sparrow cruise (Δt = 0.25 ms, RK4) on 12 candidates with these schemes.
fn screen(schemes: &[&str]) -> Value {
    let mut args = vec![
        "screen",
        "scenes/flights/sparrow_cruise.toml",
        "--backend",
        "cpu",
        "--candidates",
        "12",
        "--top",
        "4",
        "--json",
    ];
    for s in schemes {
        args.extend(["--scheme", s]);
    }
    let o = wingfarm(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_str(&stdout(&o)).expect("JSON report")
}

#[test]
fn the_scenes_own_scheme_ranks_as_itself_and_a_time_step_changes_the_steps() {
    let r = screen(&["rk4:0.00025", "rk4:0.0005"]);
    let lines = r["schemes"].as_array().unwrap();
    assert_eq!(lines.len(), 3, "the reference and two schemes: {r}");
    let (reference, same, coarse) = (&lines[0], &lines[1], &lines[2]);
    assert_eq!(reference["scheme"], "rk4:0.00025");
    assert!(
        reference["spearman"].is_null(),
        "the reference is not compared with itself"
    );
    // The same scheme again: the reference is deterministic, so the same E and the same order.
    assert_eq!(same["best_energy"], reference["best_energy"]);
    assert_eq!(same["spearman"].as_f64(), Some(1.0));
    assert_eq!(same["top_overlap"], 4);
    assert_eq!(same["best_reference_rank"], 1);
    assert_eq!(same["screens"], true);
    assert_eq!(same["bird_steps"], reference["bird_steps"]);
    // Twice the time step: about half the steps (each wingbeat rounds up to whole steps).
    let ratio = coarse["bird_steps"].as_f64().unwrap() / reference["bird_steps"].as_f64().unwrap();
    assert!((0.49..=0.52).contains(&ratio), "steps ratio {ratio}: {r}");
    assert_ne!(coarse["best_energy"], reference["best_energy"], "{r}");
    let rho = coarse["spearman"].as_f64().unwrap();
    assert!((-1.0..=1.0).contains(&rho), "{r}");
}

#[test]
fn bad_arguments_fail_clearly() {
    let cruise = "scenes/flights/sparrow_cruise.toml";
    for (args, code, message) in [
        (
            vec![cruise, "--scheme", "rk3:0.001"],
            2,
            "the integrator is euler, rk2 or rk4",
        ),
        (
            vec![cruise, "--scheme", "rk4:-0.001"],
            2,
            "must be positive",
        ),
        (
            vec![cruise, "--candidates", "8", "--top", "9"],
            2,
            "--top: between 1 and --candidates (8)",
        ),
        (
            vec!["scenes/flights/bald_ibis_level.toml", "--backend", "cpu"],
            1,
            "no [wingbeat] section",
        ),
    ] {
        let o = wingfarm(&[&["screen"], &args[..]].concat());
        assert_eq!(o.status.code(), Some(code), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(message), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn a_screened_synthesis_scores_with_the_scheme_and_verifies_with_the_scenes() {
    let flight = load_flight(&repo().join("scenes/flights/sparrow_cruise.toml")).unwrap();
    let mut settings = flight.optimize.clone();
    settings.screen = Some(Scheme {
        integrator: Integrator::Euler,
        dt: 0.0001,
        aero_held: false,
    });
    let mut ev = BatchEvaluator::new(BackendChoice::Cpu, None).unwrap();
    let synth = Synth::new(&flight, &settings, &mut ev, None);
    assert_eq!(
        (synth.opts.integrator, synth.opts.dt),
        (Integrator::Euler, 0.0001)
    );
    // verify: RK4 at the scene's dt / substeps (0.25 ms / 2), not the screen's.
    assert_eq!(synth.verify.integrator, Integrator::Rk4);
    assert_eq!(synth.verify.dt, flight.dt / settings.verify.substeps as f64);
}

/// `fly --screen`: the start guess's E on the backend is its E at the screened scheme (what
/// `screen` reports for a population of that guess alone), and the scheme is recorded.
#[test]
fn fly_screen_scores_the_start_with_the_scheme() {
    let o = wingfarm(&[
        "screen",
        "scenes/flights/sparrow_cruise.toml",
        "--backend",
        "cpu",
        "--candidates",
        "2",
        "--spread",
        "0",
        "--top",
        "1",
        "--scheme",
        "rk4:0.0005",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let (own, coarse) = (
        &r["schemes"][0]["best_energy"],
        &r["schemes"][1]["best_energy"],
    );
    assert_ne!(own, coarse);
    let fly = |dir: &str, screen: &[&str]| -> Value {
        let d = tmp(dir);
        let _ = std::fs::remove_dir_all(&d);
        let mut args = vec![
            "fly",
            "scenes/flights/sparrow_cruise.toml",
            "--backend",
            "cpu",
            "--max-wingbeats",
            "1",
            "--population",
            "8",
            "--budget",
            "16",
            "--out",
            d.to_str().unwrap(),
        ];
        args.extend_from_slice(screen);
        let o = wingfarm(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_str(&std::fs::read_to_string(d.join("wingbeats.json")).unwrap()).unwrap()
    };
    let screened = fly("screened", &["--screen", "rk4:0.0005"]);
    assert_eq!(screened["settings"]["screen"], "rk4:0.0005");
    assert_eq!(
        &screened["wingbeats"][0]["start_energy"], coarse,
        "{screened}"
    );
    let plain = fly("plain", &[]);
    assert!(plain["settings"]["screen"].is_null());
    assert_eq!(&plain["wingbeats"][0]["start_energy"], own, "{plain}");
}
