//! `wingfarm fly` and `wingfarm optimize` through the binary, on the sparrow cruise with a tiny
//! population and budget on the CPU backend: the outputs, determinism (same seed → the same
//! flight bit for bit, another seed → another flight), resume equal to an uninterrupted flight,
//! located errors of `[optimize]`, the failure of an unflyable path, and `optimize --params-out`
//! agreeing with `evaluate`.

mod binary;

use std::path::{Path, PathBuf};

use binary::{repo, stderr, stdout, tmp, wingfarm};
use serde_json::Value;

const CRUISE: &str = "scenes/flights/sparrow_cruise.toml";
/// A tiny optimization: 8 candidates per generation, 16 evaluations per wingbeat.
const TINY: [&str; 6] = ["--backend", "cpu", "--population", "8", "--budget", "16"];

/// A fresh (missing) output folder.
fn out_dir(name: &str) -> PathBuf {
    let d = tmp(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `fly FLIGHT --out DIR` (or `--resume DIR`) with the tiny settings and `extra` arguments.
fn fly(flight: &str, dir_flag: &str, dir: &Path, extra: &[&str]) -> std::process::Output {
    let d = dir.to_str().unwrap();
    let mut args = vec!["fly", flight, dir_flag, d];
    args.extend(TINY);
    args.extend(extra);
    wingfarm(&args)
}

fn wingbeats(dir: &Path) -> Value {
    let text = std::fs::read_to_string(dir.join("wingbeats.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// wingbeats.json without its wall times.
fn without_timing(dir: &Path) -> Value {
    let mut j = wingbeats(dir);
    let o = j.as_object_mut().unwrap();
    o.remove("timing").expect("a timing field");
    o.remove("timing_total").expect("a timing_total field");
    j
}

#[test]
fn fly_writes_wingbeats_checkpoint_and_flight_outputs() {
    let dir = out_dir("fly-outputs");
    let o = fly(CRUISE, "--out", &dir, &["--max-wingbeats", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("stopped at --max-wingbeats: 2 wingbeats"),
        "{}",
        stdout(&o)
    );
    for f in [
        "wingbeats.json",
        "checkpoint.json",
        "flight.csv",
        "flight.glb",
        "trajectory.png",
        "speed_altitude.png",
        "terms.png",
    ] {
        let len = std::fs::metadata(dir.join(f)).map_or(0, |m| m.len());
        assert!(len > 0, "{f} missing or empty");
    }
    let j = wingbeats(&dir);
    assert_eq!(j["end"]["status"], "max_wingbeats");
    let w = j["wingbeats"].as_array().unwrap();
    assert_eq!(w.len(), 2);
    assert_eq!(j["timing"].as_array().unwrap().len(), 2);
    // The summary of the verified flight: its distance from the path, E and evaluations.
    let sum = &j["summary"];
    assert_eq!(sum["wingbeats"], 2);
    let (mean, max) = (
        sum["path_deviation"]["mean_m"].as_f64().unwrap(),
        sum["path_deviation"]["max_m"].as_f64().unwrap(),
    );
    assert!(0.0 < mean && mean <= max && max < 5.0, "{sum}");
    let evaluations: u64 = w.iter().map(|e| e["evaluations"].as_u64().unwrap()).sum();
    assert_eq!(sum["evaluations"], evaluations);
    assert!(j["timing_total"]["run_wall_s"].as_f64().unwrap() > 0.0);
    assert!(stdout(&o).contains("off the path: mean"), "{}", stdout(&o));
    // Wingbeat 1 starts where wingbeat 0 ends, and its evaluation starts before that (t_i − t_b).
    assert_eq!(w[1]["t_start"], w[0]["t_end"]);
    let (t_sim, t_i) = (
        w[1]["t_sim_start"].as_f64().unwrap(),
        w[1]["t_start"].as_f64().unwrap(),
    );
    assert!(
        t_sim < t_i && t_sim > w[0]["t_start"].as_f64().unwrap(),
        "{t_sim} vs {t_i}"
    );
    for (i, e) in w.iter().enumerate() {
        assert_eq!(e["index"], i);
        assert_eq!(e["params"].as_object().unwrap().len(), 27);
        let ev = e["verified"]["energy"].as_f64().unwrap();
        let eo = e["optimized"]["energy"].as_f64().unwrap();
        assert!(ev.is_finite() && ev > 0.0 && eo > 0.0, "{e}");
        let gap = e["gap"]["energy_relative"].as_f64().unwrap();
        assert!(
            (gap - (eo - ev).abs() / ev).abs() <= 1e-12 * (1.0 + gap),
            "{e}"
        );
        assert_eq!(e["verified"]["terms"].as_object().unwrap().len(), 6);
        assert!(e["gap"]["end_position"].as_f64().unwrap() >= 0.0);
    }
    // The flight's CSV runs from t = 0 to the last wingbeat's end, one row per recorded sample.
    let csv = std::fs::read_to_string(dir.join("flight.csv")).unwrap();
    let times: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(times[0], 0.0);
    assert!(times.windows(2).all(|p| p[1] > p[0]), "times increase");
    let t_end = w[1]["t_end"].as_f64().unwrap();
    assert!(
        (times.last().unwrap() - t_end).abs() < 1e-3,
        "{:?} vs {t_end}",
        times.last()
    );
    // A folder that holds a flight is not overwritten.
    let o = fly(CRUISE, "--out", &dir, &["--max-wingbeats", "1"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("already holds a flight"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn same_seed_same_flight_and_resume_continues_it_bit_for_bit() {
    let (a, b, c, d) = (
        out_dir("fly-det-a"),
        out_dir("fly-det-b"),
        out_dir("fly-det-c"),
        out_dir("fly-det-seed"),
    );
    for dir in [&a, &b] {
        let o = fly(
            CRUISE,
            "--out",
            dir,
            &["--max-wingbeats", "2", "--seed", "7"],
        );
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_eq!(without_timing(&a), without_timing(&b));
    let csv = |d: &Path| std::fs::read(d.join("flight.csv")).unwrap();
    assert_eq!(csv(&a), csv(&b), "flight.csv differs");

    // Stopped after one wingbeat, resumed to two: the uninterrupted flight.
    let o = fly(
        CRUISE,
        "--out",
        &c,
        &["--max-wingbeats", "1", "--seed", "7"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(wingbeats(&c)["wingbeats"].as_array().unwrap().len(), 1);
    let o = fly(CRUISE, "--resume", &c, &["--max-wingbeats", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(without_timing(&a), without_timing(&c));
    assert_eq!(csv(&a), csv(&c), "resumed flight.csv differs");

    // Resuming with other settings is refused.
    let o = fly(
        CRUISE,
        "--resume",
        &c,
        &["--max-wingbeats", "3", "--seed", "8"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("differ from the stopped flight's settings"),
        "{}",
        stderr(&o)
    );

    // Another seed flies another flight (with this tiny budget the first wingbeat may keep the
    // initial guess; the second improves on its guess).
    let o = fly(
        CRUISE,
        "--out",
        &d,
        &["--max-wingbeats", "2", "--seed", "8"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let p = |d: &Path| wingbeats(d)["wingbeats"][1]["params"].clone();
    assert_ne!(p(&a), p(&d));
}

#[test]
fn resume_refuses_a_changed_scene_and_a_missing_checkpoint() {
    let scene = tmp("fly-changed.toml");
    let text = std::fs::read_to_string(repo().join(CRUISE))
        .unwrap()
        .replace("../birds/", &format!("{}/scenes/birds/", repo().display()));
    std::fs::write(&scene, &text).unwrap();
    let s = scene.to_str().unwrap();
    let dir = out_dir("fly-changed");
    let o = fly(s, "--out", &dir, &["--max-wingbeats", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(
        &scene,
        text.replace("speeds = [8.0, 8.0, 8.0]", "speeds = [8.0, 8.5, 8.0]"),
    )
    .unwrap();
    let o = fly(s, "--resume", &dir, &["--max-wingbeats", "2"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("another version of the scene"),
        "{}",
        stderr(&o)
    );
    let o = fly(CRUISE, "--resume", &out_dir("fly-nothing"), &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("checkpoint.json"), "{}", stderr(&o));
}

/// A copy of the sparrow cruise with `extra` appended, bird path absolute.
fn scene_with(name: &str, extra: &str) -> (PathBuf, String) {
    let text = std::fs::read_to_string(repo().join(CRUISE))
        .unwrap()
        .replace("../birds/", &format!("{}/scenes/birds/", repo().display()));
    let text = format!("{text}\n{extra}");
    let p = tmp(name);
    std::fs::write(&p, &text).unwrap();
    (p, text)
}

/// 1-based line of the first line of `text` containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn bad_optimize_values_are_located_errors() {
    for (case, extra, needle, key, message) in [
        (
            "tolerance",
            "[optimize.verify]\ntolerance = -1.0\n",
            "tolerance",
            "optimize.verify.tolerance",
            "tolerance must be finite and > 0, got -1",
        ),
        (
            "population",
            "[optimize.population]\npopulation = 1\n",
            "population = 1",
            "optimize.population.population",
            "",
        ),
        (
            "unknown",
            "[optimize]\nseeds = 3\n",
            "seeds",
            "optimize.seeds",
            "unknown field `seeds`",
        ),
        (
            "method",
            "[optimize]\nmethod = \"annealing\"\n",
            "method",
            "optimize.method",
            "unknown variant `annealing`",
        ),
        (
            "screen",
            "[optimize]\nscreen = \"rk3:0.001\"\n",
            "screen",
            "optimize.screen",
            "'rk3': the integrator is euler, rk2 or rk4",
        ),
        (
            "failure",
            "[optimize.failure]\nmax_below_path = 0.0\n",
            "max_below_path",
            "optimize.failure.max_below_path",
            "must be > 0, got 0",
        ),
    ] {
        let (path, text) = scene_with(&format!("fly-bad-{case}.toml"), extra);
        let p = path.to_str().unwrap();
        for cmd in ["fly", "optimize"] {
            let mut args = vec![cmd, p];
            if cmd == "fly" {
                args.extend(["--out", "/nonexistent/never-written"]);
            }
            let o = wingfarm(&args);
            assert_eq!(o.status.code(), Some(2), "{case} {cmd}: {}", stderr(&o));
            let err = stderr(&o);
            let prefix = format!("error: {p}:{}:", line_of(&text, needle));
            assert!(
                err.starts_with(&prefix),
                "{case}: {err} (expected {prefix})"
            );
            assert!(err.contains(&format!(" {key}: ")), "{case}: {err}");
            assert!(err.contains(message), "{case}: {err}");
        }
    }
    // An override out of range names the flag.
    let o = wingfarm(&["optimize", CRUISE, "--population", "1"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("optimize.population.population"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn an_unflyable_path_fails_clearly_with_the_partial_flight_written() {
    // A vertical climb at 30 m/s from rest: no wingbeat comes near E_v = |v − 30 ẑ|² · w_v.
    let text = format!(
        "bird = \"{}/scenes/birds/sparrow.toml\"\ndt = 0.00025\n\
         [initial]\nposition = [0.0, 0.0, 10.0]\n\
         [path]\npoints = [[0.0, 0.0, 10.0], [0.0, 0.0, 70.0]]\nspeeds = [30.0, 30.0]\n\
         [optimize.failure]\nmax_energy = 5e4\n",
        repo().display()
    );
    let scene = tmp("fly-climb.toml");
    std::fs::write(&scene, text).unwrap();
    let dir = out_dir("fly-climb");
    let o = fly(
        scene.to_str().unwrap(),
        "--out",
        &dir,
        &["--max-wingbeats", "5"],
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("error: the bird cannot follow: at t = ")
            && err.contains(" m of 60.00 m, E = ")
            && err.contains("because E exceeds optimize.failure.max_energy = 50000"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    let j = wingbeats(&dir);
    assert_eq!(j["end"]["status"], "cannot_follow");
    assert!(
        j["end"]["message"]
            .as_str()
            .unwrap()
            .starts_with("the bird cannot follow")
    );
    assert_eq!(j["wingbeats"].as_array().unwrap().len(), 1);
    assert!(dir.join("flight.csv").is_file() && dir.join("flight.glb").is_file());
}

#[test]
fn optimize_prints_the_first_wingbeat_and_its_params_evaluate_to_the_same_energy() {
    let params = tmp("fly-optimized.params.toml");
    let p = params.to_str().unwrap();
    let mut args = vec![
        "optimize",
        CRUISE,
        "--json",
        "--params-out",
        p,
        "--seed",
        "3",
    ];
    args.extend(TINY);
    let o = wingfarm(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(j["params"].as_object().unwrap().len(), 27);
    let optimized = j["optimized"]["energy"].as_f64().unwrap();
    let verified = j["verified"]["energy"].as_f64().unwrap();
    assert!(optimized > 0.0 && verified > 0.0, "{j}");
    // `evaluate` runs the scene's dt and integrator on the f64 reference: the CPU backend's score.
    let o = wingfarm(&["evaluate", CRUISE, "--params", p, "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let evaluated = e["energy"].as_f64().unwrap();
    assert!(
        (evaluated - optimized).abs() <= 1e-12 * optimized,
        "evaluate {evaluated} vs optimize {optimized}"
    );
    // Text output names the terms and prints a parameter file.
    let mut args = vec!["optimize", CRUISE, "--seed", "3"];
    args.extend(TINY);
    let o = wingfarm(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for needle in ["E verified", "E_omega", "end gap", "duration = "] {
        assert!(text.contains(needle), "{needle}: {text}");
    }
}

/// `wingfarm ARGS` started in the repository, stdout and stderr piped.
fn spawn(args: &[&str]) -> std::process::Child {
    use std::process::{Command, Stdio};
    Command::new(env!("CARGO_BIN_EXE_wingfarm"))
        .args(args)
        .current_dir(repo())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Ctrl-C: SIGINT to `child`.
fn interrupt(child: &std::process::Child) {
    let kill = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
}

#[test]
fn ctrl_c_stops_with_complete_outputs_and_the_flight_resumes() {
    let dir = out_dir("fly-interrupt");
    let mut args = vec!["fly", CRUISE, "--out", dir.to_str().unwrap()];
    args.extend(TINY);
    let mut child = spawn(&args);
    // Interrupt once the first wingbeat is accepted (its log is written).
    let log = dir.join("wingbeats.json");
    let t = std::time::Instant::now();
    while !log.exists() {
        assert!(t.elapsed().as_secs() < 120, "no wingbeat accepted in 120 s");
        assert!(
            child.try_wait().unwrap().is_none(),
            "fly ended before it was interrupted"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    interrupt(&child);
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(stderr(&o).contains("interrupted: "), "{}", stderr(&o));
    let j = wingbeats(&dir);
    assert_eq!(j["end"]["status"], "interrupted");
    let done = j["wingbeats"].as_array().unwrap().len();
    assert!(done >= 1);
    assert!(dir.join("flight.csv").is_file() && dir.join("flight.glb").is_file());
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "half-written files: {leftovers:?}");
    // The stopped flight continues from its last accepted wingbeat.
    let o = fly(
        CRUISE,
        "--resume",
        &dir,
        &["--max-wingbeats", &(done + 1).to_string()],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        wingbeats(&dir)["wingbeats"].as_array().unwrap().len(),
        done + 1
    );
}

#[test]
fn ctrl_c_in_the_first_wingbeat_writes_the_start_and_resumes_to_the_uninterrupted_flight() {
    use std::io::{BufRead, BufReader};
    let (dir, whole) = (out_dir("fly-interrupt-first"), out_dir("fly-uninterrupted"));
    // 160 evaluations: 20 generations of 8, so the first wingbeat is still being optimized when
    // the signal comes after its first generation.
    let settings = ["--backend", "cpu", "--population", "8", "--budget", "160"];
    let mut args = vec!["fly", CRUISE, "--out", dir.to_str().unwrap()];
    args.extend(settings);
    let mut child = spawn(&args);
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut seen = String::new();
    loop {
        let mut line = String::new();
        assert!(
            err.read_line(&mut line).unwrap() > 0,
            "fly ended before its first generation: {seen}"
        );
        seen.push_str(&line);
        if line.contains("wingbeat 0: generation 0") {
            break;
        }
    }
    interrupt(&child);
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut err, &mut rest).unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{seen}{rest}");
    assert!(rest.contains("interrupted: 0 wingbeats"), "{rest}");
    assert_eq!(wingbeats(&dir)["end"]["status"], "interrupted");
    assert_eq!(wingbeats(&dir)["wingbeats"].as_array().unwrap().len(), 0);
    // No wingbeat, no E per wingbeat (null, not a mean of nothing).
    let summary = &wingbeats(&dir)["summary"];
    assert!(summary["verified_energy_mean"].is_null() && summary["verified_energy_max"].is_null());
    // The outputs hold the start: flight.csv its header and the initial state.
    let csv = |d: &Path| std::fs::read_to_string(d.join("flight.csv")).unwrap();
    assert_eq!(csv(&dir).lines().count(), 2, "{}", csv(&dir));
    assert!(dir.join("flight.glb").is_file() && dir.join("checkpoint.json").is_file());

    // Resumed from its start, it is the flight flown without the interrupt.
    let mut resume = vec!["fly", CRUISE, "--resume", dir.to_str().unwrap()];
    resume.extend(settings);
    resume.extend(["--max-wingbeats", "1"]);
    let o = wingfarm(&resume);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut once = vec!["fly", CRUISE, "--out", whole.to_str().unwrap()];
    once.extend(settings);
    once.extend(["--max-wingbeats", "1"]);
    let o = wingfarm(&once);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(without_timing(&dir), without_timing(&whole));
    assert_eq!(csv(&dir), csv(&whole), "resumed flight.csv differs");
}

#[test]
fn max_wingbeats_zero_is_a_malformed_command_line() {
    let dir = out_dir("fly-max-zero");
    let o = fly(CRUISE, "--out", &dir, &["--max-wingbeats", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--max-wingbeats") && stderr(&o).contains("must be at least 1"),
        "{}",
        stderr(&o)
    );
    assert!(
        !dir.exists(),
        "nothing is written for a malformed command line"
    );
}

#[test]
fn the_documented_optimize_table_states_the_defaults() {
    // docs/scene-format.md § `[optimize]` shows the table with its default values: parsed, it
    // must give the defaults (a stated value that differs from the code fails here).
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Doc {
        optimize: wingfarm::synth::SynthSettings,
    }
    let doc = std::fs::read_to_string(repo().join("docs/scene-format.md")).unwrap();
    let section = &doc[doc
        .find("### `[optimize]`")
        .expect("the [optimize] section")..];
    let start = section.find("```toml\n").unwrap() + "```toml\n".len();
    let block = &section[start..start + section[start..].find("```").unwrap()];
    let parsed: Doc = toml::from_str(block).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(parsed.optimize, wingfarm::synth::SynthSettings::default());
    assert!(block.contains("tolerance = 0.25") && block.contains("substeps = 2"));
}
