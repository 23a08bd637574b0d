//! `wingfarm sweep` end to end on the CPU backend: the bundled example specs, resume after a real
//! `kill -9`, shards and merge, refused outputs and databases, located spec errors, CSV and
//! Parquet export (read back with pyarrow), and the report.
//!
//! The pyarrow read-back skips with a notice when python3 or pyarrow is missing, unless `CI` is
//! set. The interpreter is `$WINGFARM_PYTHON`, else the repository's `.venv/bin/python3`, else
//! `python3`.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use rusqlite::types::Value;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn wingfarm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wingfarm"))
        .args(args)
        .output()
        .expect("run wingfarm")
}

/// A fresh folder for one test.
fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wingfarm-sweep-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A small spec over the eagle's cruise: `body` after the scene line.
fn write_spec(dir: &Path, name: &str, body: &str) -> PathBuf {
    let p = dir.join(name);
    let scene = repo().join("scenes/flights/eagle_cruise.toml");
    std::fs::write(
        &p,
        format!("scene = {:?}\n{body}", scene.display().to_string()),
    )
    .unwrap();
    p
}

/// Short wingbeats (the lower third of the duration range) over three axes.
const SMALL: &str = r#"sampler = "random"
points = 12
seed = 3

[[axis]]
key = "params.duration"
range = [0.0, 0.3]

[[axis]]
key = "initial.speed"
range = [10.0, 14.0]

[[axis]]
key = "wind.uniform.z"
range = [-1.0, 1.0]
"#;

fn rows(db: &Path) -> Vec<(i64, Vec<Value>)> {
    let c = rusqlite::Connection::open(db).unwrap();
    let n = c
        .prepare("SELECT * FROM points LIMIT 0")
        .unwrap()
        .column_count();
    let mut st = c.prepare("SELECT * FROM points ORDER BY idx").unwrap();
    st.query_map([], |r| {
        Ok((
            r.get(0)?,
            (1..n)
                .map(|k| r.get::<_, Value>(k))
                .collect::<Result<Vec<_>, _>>()?,
        ))
    })
    .unwrap()
    .collect::<Result<_, _>>()
    .unwrap()
}

fn meta(db: &Path, key: &str) -> String {
    let c = rusqlite::Connection::open(db).unwrap();
    c.query_row("SELECT value FROM meta WHERE key = ?1", [key], |r| r.get(0))
        .unwrap()
}

fn run_ok(args: &[&str]) -> Output {
    let out = wingfarm(args);
    assert!(
        out.status.success(),
        "wingfarm {args:?}: {}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn bundled_example_specs_run() {
    let dir = temp("examples");
    let mut specs: Vec<PathBuf> = std::fs::read_dir(repo().join("sweeps"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    specs.sort();
    assert!(specs.len() >= 2, "{specs:?}");
    for spec in &specs {
        let db = dir.join(format!(
            "{}.sqlite",
            spec.file_stem().unwrap().to_string_lossy()
        ));
        run_ok(&["sweep", s(spec), "--out", s(&db), "--backend", "cpu"]);
        let total: usize = meta(&db, "points").parse().unwrap();
        let r = rows(&db);
        assert_eq!(r.len(), total, "{}", spec.display());
        assert!(r.iter().enumerate().all(|(i, (idx, _))| *idx == i as i64));
        let text = std::fs::read_to_string(spec).unwrap();
        assert_eq!(meta(&db, "spec"), text);
        assert_eq!(meta(&db, "wingfarm_version"), env!("CARGO_PKG_VERSION"));
        assert!(meta(&db, "backend").starts_with("cpu"));
        assert_eq!(meta(&db, "spec_sha256").len(), 64);
        // Every row: a status, and E (finite) exactly when ok.
        let cols = {
            let c = rusqlite::Connection::open(&db).unwrap();
            let st = c.prepare("SELECT * FROM points LIMIT 0").unwrap();
            st.column_names().map(|s| s.to_string()).collect::<Vec<_>>()
        };
        let status = cols.iter().position(|c| c == "status").unwrap() - 1;
        let mut ok = 0;
        for (_, v) in &r {
            let Value::Text(st) = &v[status] else {
                panic!("status {:?}", v[status])
            };
            assert!(["ok", "diverged", "invalid"].contains(&st.as_str()), "{st}");
            let has_e = matches!(v[status + 1], Value::Real(e) if e.is_finite());
            assert_eq!(has_e, st == "ok", "{}: {v:?}", spec.display());
            ok += usize::from(st == "ok");
        }
        assert!(ok > 0, "{}: no point ended ok", spec.display());
    }
}

#[test]
fn a_killed_sweep_resumes_to_the_uninterrupted_result() {
    let dir = temp("kill");
    let body = SMALL.replace("points = 12", "points = 30");
    let spec = write_spec(&dir, "spec.toml", &body);
    let full = dir.join("full.sqlite");
    run_ok(&[
        "sweep",
        s(&spec),
        "--out",
        s(&full),
        "--backend",
        "cpu",
        "--batch",
        "3",
    ]);
    let killed = dir.join("killed.sqlite");
    let mut child = Command::new(env!("CARGO_BIN_EXE_wingfarm"))
        .args([
            "sweep",
            s(&spec),
            "--out",
            s(&killed),
            "--backend",
            "cpu",
            "--batch",
            "3",
        ])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Kill it (SIGKILL) as soon as two batches are committed.
    // Read-only: opening read-write would create the file before the sweep does.
    let count = |db: &Path| -> i64 {
        rusqlite::Connection::open_with_flags(db, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY)
            .and_then(|c| c.query_row("SELECT COUNT(*) FROM points", [], |r| r.get(0)))
            .unwrap_or(0)
    };
    let t0 = std::time::Instant::now();
    while count(&killed) < 6 {
        assert!(t0.elapsed().as_secs() < 120, "the sweep wrote nothing");
        assert!(
            child.try_wait().unwrap().is_none(),
            "the sweep ended before it was killed"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    assert!(!child.wait().unwrap().success());
    let after_kill = rows(&killed);
    assert!(
        after_kill.len() < 30,
        "killed after {} of 30 points",
        after_kill.len()
    );
    assert_eq!(
        after_kill.len() % 3,
        0,
        "whole batches only: {}",
        after_kill.len()
    );
    let out = run_ok(&[
        "sweep",
        s(&spec),
        "--out",
        s(&killed),
        "--backend",
        "cpu",
        "--resume",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains(&format!("{} scored now", 30 - after_kill.len())),
        "{text}"
    );
    assert_eq!(rows(&killed), rows(&full));
    // A finished sweep resumes to nothing.
    run_ok(&[
        "sweep",
        s(&spec),
        "--out",
        s(&killed),
        "--backend",
        "cpu",
        "--resume",
    ]);
    assert_eq!(rows(&killed), rows(&full));

    // Ctrl-C (SIGINT): stops at a batch boundary, exit 130, says how to go on; resumable.
    let stopped = dir.join("stopped.sqlite");
    let child = Command::new(env!("CARGO_BIN_EXE_wingfarm"))
        .args([
            "sweep",
            s(&spec),
            "--out",
            s(&stopped),
            "--backend",
            "cpu",
            "--batch",
            "3",
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while count(&stopped) < 3 {
        assert!(t0.elapsed().as_secs() < 120, "the sweep wrote nothing");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("--resume"), "{err}");
    let n = rows(&stopped).len();
    assert!(n < 30 && n.is_multiple_of(3), "{n} points after Ctrl-C");
    run_ok(&[
        "sweep",
        s(&spec),
        "--out",
        s(&stopped),
        "--backend",
        "cpu",
        "--resume",
    ]);
    assert_eq!(rows(&stopped), rows(&full));
}

#[test]
fn shards_merge_to_the_one_process_sweep() {
    let dir = temp("shards");
    let spec = write_spec(&dir, "spec.toml", SMALL);
    let one = dir.join("one.sqlite");
    run_ok(&["sweep", s(&spec), "--out", s(&one), "--backend", "cpu"]);
    let shard = |k: usize| dir.join(format!("shard{k}.sqlite"));
    for k in 0..3 {
        // Shard K from the environment, as an HQ, Slurm or Kubernetes task would run it.
        let var = ["HQ_TASK_ID", "SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX"][k];
        let out = Command::new(env!("CARGO_BIN_EXE_wingfarm"))
            .args([
                "sweep",
                s(&spec),
                "--out",
                s(&shard(k)),
                "--backend",
                "cpu",
                "--shard",
                "auto/3",
            ])
            .env_remove("HQ_TASK_ID")
            .env_remove("SLURM_ARRAY_TASK_ID")
            .env_remove("JOB_COMPLETION_INDEX")
            .env(var, k.to_string())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let r = rows(&shard(k));
        assert_eq!(r.len(), 4);
        assert!(r.iter().all(|(i, _)| *i as usize % 3 == k));
    }
    let merged = dir.join("merged.sqlite");
    run_ok(
        &[
            "merge",
            s(&merged),
            s(&shard(0)),
            s(&shard(1)),
            s(&shard(2)),
        ]
        .iter()
        .fold(vec!["sweep"], |mut v, a| {
            v.push(a);
            v
        }),
    );
    assert_eq!(rows(&merged), rows(&one));
    assert_eq!(meta(&merged, "spec_sha256"), meta(&one, "spec_sha256"));
    // A missing shard, a shard twice, an existing output: refused, nothing written.
    let bad = dir.join("bad.sqlite");
    let out = wingfarm(&["sweep", "merge", s(&bad), s(&shard(0)), s(&shard(1))]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing"));
    let out = wingfarm(&[
        "sweep",
        "merge",
        s(&bad),
        s(&shard(0)),
        s(&shard(0)),
        s(&shard(1)),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("is in both"));
    assert!(!bad.exists());
    let out = wingfarm(&["sweep", "merge", s(&merged), s(&shard(0))]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(rows(&merged), rows(&one));
    // Shards of another spec.
    let other = write_spec(&dir, "other.toml", &SMALL.replace("seed = 3", "seed = 4"));
    let foreign = dir.join("foreign.sqlite");
    run_ok(&[
        "sweep",
        s(&other),
        "--out",
        s(&foreign),
        "--backend",
        "cpu",
        "--shard",
        "2/3",
    ]);
    let out = wingfarm(&[
        "sweep",
        "merge",
        s(&bad),
        s(&shard(0)),
        s(&shard(1)),
        s(&foreign),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("another spec"));
    assert!(!bad.exists());
}

#[test]
fn existing_outputs_and_foreign_databases_are_refused_unchanged() {
    let dir = temp("refuse");
    let spec = write_spec(
        &dir,
        "spec.toml",
        &SMALL.replace("points = 12", "points = 2"),
    );
    // An existing --out, whatever it is.
    let existing = dir.join("existing.sqlite");
    std::fs::write(&existing, b"not yours").unwrap();
    let out = wingfarm(&["sweep", s(&spec), "--out", s(&existing), "--backend", "cpu"]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("already exists"));
    assert_eq!(std::fs::read(&existing).unwrap(), b"not yours");
    // --resume of a file that is no database.
    let out = wingfarm(&[
        "sweep",
        s(&spec),
        "--out",
        s(&existing),
        "--backend",
        "cpu",
        "--resume",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(std::fs::read(&existing).unwrap(), b"not yours");
    // --resume of a missing database.
    let out = wingfarm(&[
        "sweep",
        s(&spec),
        "--out",
        s(&dir.join("none.sqlite")),
        "--resume",
    ]);
    assert_eq!(out.status.code(), Some(2));
    // --resume of a sweep of another spec.
    let db = dir.join("db.sqlite");
    run_ok(&["sweep", s(&spec), "--out", s(&db), "--backend", "cpu"]);
    let before = rows(&db);
    let other = write_spec(
        &dir,
        "other.toml",
        &SMALL.replace("points = 12", "points = 3"),
    );
    let out = wingfarm(&[
        "sweep",
        s(&other),
        "--out",
        s(&db),
        "--backend",
        "cpu",
        "--resume",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("another spec"), "{err}");
    assert_eq!(rows(&db), before);
    // --resume with another shard.
    let out = wingfarm(&[
        "sweep",
        s(&spec),
        "--out",
        s(&db),
        "--resume",
        "--shard",
        "1/2",
    ]);
    assert_eq!(out.status.code(), Some(2));
    // An SQLite database that is not a sweep's.
    let plain = dir.join("plain.sqlite");
    rusqlite::Connection::open(&plain)
        .unwrap()
        .execute_batch("CREATE TABLE t (x INTEGER); INSERT INTO t VALUES (7);")
        .unwrap();
    let before = std::fs::read(&plain).unwrap();
    for args in [
        vec![
            "sweep",
            s(&spec),
            "--out",
            s(&plain),
            "--backend",
            "cpu",
            "--resume",
        ],
        vec!["sweep", "report", s(&plain), "--out", s(&dir)],
        vec![
            "sweep",
            "export",
            s(&plain),
            "--format",
            "csv",
            "-o",
            s(&dir.join("x.csv")),
        ],
    ] {
        let out = wingfarm(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(String::from_utf8_lossy(&out.stderr).contains("not a wingfarm-sweep"));
    }
    assert_eq!(std::fs::read(&plain).unwrap(), before);
}

/// The located error of a spec with `body`: `(line, column, key, message part)`.
#[test]
fn bad_specs_fail_with_located_errors() {
    let dir = temp("bad");
    let axis = |key: &str, values: &str| format!("[[axis]]\nkey = \"{key}\"\n{values}\n");
    let cases: Vec<(String, usize, usize, &str, &str)> = vec![
        (
            format!(
                "sampler = \"grid\"\npoints = 2\n{}",
                axis("params.wingspan", "range = [0.0, 1.0]")
            ),
            5,
            7,
            "axis[0].key",
            "unknown axis key `params.wingspan`",
        ),
        (
            format!(
                "sampler = \"grid\"\npoints = 2\n{}",
                axis("initial.speed", "range = [12.0, 12.0]")
            ),
            6,
            9,
            "axis[0].range",
            "empty or reversed range",
        ),
        (
            format!(
                "sampler = \"grid\"\npoints = 2\n{}",
                axis("initial.speed", "range = [14.0, 10.0]")
            ),
            6,
            9,
            "axis[0].range",
            "empty or reversed range",
        ),
        (
            format!(
                "sampler = \"lhs\"\npoints = 2\n{}",
                axis("params.duration", "range = [0.5, 1.5]")
            ),
            6,
            9,
            "axis[0].range",
            "must lie in [0, 1]",
        ),
        (
            format!(
                "sampler = \"sobol\"\npoints = 12\n{}",
                axis("params.duration", "range = [0.0, 1.0]")
            ),
            3,
            10,
            "points",
            "power of two",
        ),
        (
            format!(
                "sampler = \"sobol\"\npoints = 8\n{}",
                axis("flyer.mass_scale", "range = [0.9, 1.1]")
            ),
            6,
            9,
            "axis[0].range",
            "takes levels",
        ),
        (
            format!(
                "sampler = \"grid\"\npoints = 2\n{}",
                axis(
                    "flyer.mass_scale",
                    "levels = [0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6]"
                )
            ),
            6,
            10,
            "axis[0].levels",
            "9 flyers (the product of their distinct levels): at most 8",
        ),
        (
            format!(
                "sampler = \"grid\"\npoints = 2\n{}{}",
                axis("flyer.mass_scale", "levels = [0.8, 1.0, 1.2]"),
                axis("flyer.span_scale", "levels = [0.9, 1.0, 1.1]")
            ),
            9,
            10,
            "axis[1].levels",
            "9 flyers (the product of their distinct levels): at most 8",
        ),
        (
            format!(
                "sampler = \"grid\"\npoints = 2\n{}",
                axis("flyer.span_scale", "levels = [0.0, 1.0]")
            ),
            6,
            10,
            "axis[0].levels",
            "flyer.span_scale must be > 0",
        ),
        (
            "sampler = \"lattice\"\npoints = 8\n".to_string(),
            2,
            11,
            "sampler",
            "unknown variant",
        ),
    ];
    for (k, (body, line, column, key, part)) in cases.iter().enumerate() {
        let spec = write_spec(&dir, &format!("bad{k}.toml"), body);
        let db = dir.join(format!("bad{k}.sqlite"));
        let out = wingfarm(&["sweep", s(&spec), "--out", s(&db), "--backend", "cpu"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "case {k}: {err}");
        let want = format!("error: {}:{line}:{column}: {key}: ", spec.display());
        assert!(err.starts_with(&want), "case {k}: want {want}…, got {err}");
        assert!(err.contains(part), "case {k}: {err}");
        assert!(!db.exists(), "case {k}: a database was written");
    }
}

#[test]
fn exports_and_report() {
    let dir = temp("export");
    let spec = write_spec(&dir, "spec.toml", SMALL);
    let db = dir.join("db.sqlite");
    run_ok(&["sweep", s(&spec), "--out", s(&db), "--backend", "cpu"]);
    let stored = rows(&db);
    // CSV: header, one row per point, reals round-trip.
    let csv_path = dir.join("points.csv");
    run_ok(&[
        "sweep",
        "export",
        s(&db),
        "--format",
        "csv",
        "-o",
        s(&csv_path),
    ]);
    let mut r = csv::Reader::from_path(&csv_path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        &header[..4],
        ["idx", "params.duration", "initial.speed", "wind.uniform.z"]
    );
    assert!(
        header.contains(&"e_omega".to_string()) && header.contains(&"end_altitude".to_string())
    );
    let records: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    assert_eq!(records.len(), stored.len());
    for (rec, (idx, values)) in records.iter().zip(&stored) {
        assert_eq!(rec[0].parse::<i64>().unwrap(), *idx);
        for (field, v) in rec.iter().skip(1).zip(values) {
            match v {
                Value::Real(x) => assert_eq!(field.parse::<f64>().unwrap(), *x),
                Value::Null => assert_eq!(field, ""),
                Value::Integer(i) => assert_eq!(field.parse::<i64>().unwrap(), *i),
                Value::Text(t) => assert_eq!(field, t),
                Value::Blob(_) => panic!("no blobs"),
            }
        }
    }
    // Parquet, read back by pyarrow: the same energies and statuses.
    let pq = dir.join("points.parquet");
    run_ok(&[
        "sweep",
        "export",
        s(&db),
        "--format",
        "parquet",
        "-o",
        s(&pq),
    ]);
    let script = format!(
        "import json, pyarrow.parquet as pq\nt = pq.read_table({:?})\nprint(json.dumps({{'names': t.column_names, 'energy': t.column('energy').to_pylist(), 'status': t.column('status').to_pylist(), 'idx': t.column('idx').to_pylist()}}))",
        pq.display().to_string()
    );
    match Command::new(common::python::python())
        .args(["-c", &script])
        .output()
    {
        Ok(out) if out.status.success() => {
            let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
            let names: Vec<&str> = v["names"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_str().unwrap())
                .collect();
            assert_eq!(names, header.iter().map(String::as_str).collect::<Vec<_>>());
            let status_col = header.iter().position(|h| h == "status").unwrap() - 1;
            for (k, (idx, values)) in stored.iter().enumerate() {
                assert_eq!(v["idx"][k].as_i64(), Some(*idx));
                let Value::Text(st) = &values[status_col] else {
                    panic!()
                };
                assert_eq!(v["status"][k].as_str(), Some(st.as_str()));
                match &values[status_col + 1] {
                    Value::Real(e) => assert_eq!(v["energy"][k].as_f64(), Some(*e)),
                    _ => assert!(v["energy"][k].is_null()),
                }
            }
        }
        other if std::env::var_os("CI").is_some() => {
            panic!("CI requires python3 with pyarrow: {other:?}")
        }
        other => eprintln!("skipping the pyarrow read-back: {other:?}"),
    }
    // The report: a main effect per axis, a heatmap per pair, report.json.
    let rep = dir.join("report");
    let out = run_ok(&["sweep", "report", s(&db), "--out", s(&rep), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["points"].as_u64(), Some(12));
    assert_eq!(v["axes"].as_array().unwrap().len(), 3);
    for f in [
        "main_effect_params_duration.png",
        "main_effect_initial_speed.png",
        "heatmap_params_duration_wind_uniform_z.png",
        "report.json",
    ] {
        let bytes = std::fs::read(rep.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(bytes.len() > 100, "{f}");
    }
    let best = &v["best"][0];
    let best_e = best["energy"].as_f64().unwrap();
    let energies: Vec<f64> = v["axes"][0]["main_effect"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|b| b["median_energy"].as_f64())
        .collect();
    assert!(
        energies.iter().all(|e| *e >= best_e),
        "the best point is the lowest E"
    );
}

/// `flyer.span_scale` levels are flyers: the level 1 scores exactly as the unscaled flyer, another
/// level differently.
#[test]
fn span_scale_levels_are_flyers() {
    let dir = temp("span");
    let duration = "[[axis]]\nkey = \"params.duration\"\nrange = [0.0, 0.2]\n";
    let plain = write_spec(
        &dir,
        "plain.toml",
        &format!("sampler = \"grid\"\npoints = 1\n{duration}"),
    );
    let spanned = write_spec(
        &dir,
        "span.toml",
        &format!(
            "sampler = \"grid\"\npoints = 1\n{duration}[[axis]]\nkey = \"flyer.span_scale\"\nlevels = [1.0, 1.25]\n"
        ),
    );
    let (db_plain, db_span) = (dir.join("plain.sqlite"), dir.join("span.sqlite"));
    run_ok(&[
        "sweep",
        s(&plain),
        "--out",
        s(&db_plain),
        "--backend",
        "cpu",
    ]);
    run_ok(&[
        "sweep",
        s(&spanned),
        "--out",
        s(&db_span),
        "--backend",
        "cpu",
    ]);
    let (p, q) = (rows(&db_plain), rows(&db_span));
    assert_eq!((p.len(), q.len()), (1, 2));
    // Columns: duration, [span_scale,] status, energy, …
    assert_eq!(q[0].1[1], Value::Real(1.0));
    assert_eq!(q[1].1[1], Value::Real(1.25));
    assert_eq!(q[0].1[2], Value::Text("ok".into()));
    assert_eq!(q[0].1[2..], p[0].1[1..], "span × 1 is the flyer itself");
    assert_ne!(q[1].1[3], q[0].1[3], "span × 1.25 scores differently");
}
