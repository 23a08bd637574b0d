//! `wingfarm db` and `fly --controller` end to end on the CPU backend, on a tiny database of the
//! eagle (6 entries, a few evaluations each): resume after a real `kill -9` gives the
//! uninterrupted build's entries, a controller flight of a few wingbeats, `info` and `query`,
//! and each bad input (another bird, another physics version, an empty database, k = 0, a state
//! outside the box, a bad spec) — with nothing in a database changed by `fly` or `query`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn wingfarm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wingfarm"))
        .args(args)
        .output()
        .expect("run wingfarm")
}

fn run_ok(args: &[&str]) -> Output {
    let out = wingfarm(args);
    assert!(
        out.status.success(),
        "wingfarm {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Exit status 2 with `needle` in the one-line error.
fn refused(args: &[&str], needle: &str) {
    let out = wingfarm(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "wingfarm {args:?}: {err}");
    assert!(err.contains(needle), "wingfarm {args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// `wingfarm fly ARGS --out DIR` (which must succeed) and the flight's `wingbeats.json`.
fn fly_log(args: &[&str], dir: &Path) -> serde_json::Value {
    let mut all = vec!["fly"];
    all.extend_from_slice(args);
    all.extend(["--out", s(dir)]);
    run_ok(&all);
    serde_json::from_slice(&std::fs::read(dir.join("wingbeats.json")).unwrap()).unwrap()
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wingfarm-db-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The eagle's cruise with a tiny optimization (the settling wingbeat's) and a tiny spec over it.
fn write_spec(dir: &Path) -> PathBuf {
    let cruise = std::fs::read_to_string(repo().join("scenes/flights/eagle_cruise.toml")).unwrap();
    let bird = repo().join("scenes/birds/eagle.toml");
    let scene = cruise.replace(
        "bird = \"../birds/eagle.toml\"",
        &format!("bird = {:?}", bird.display().to_string()),
    ) + "\n[optimize]\nseed = 1\n\n[optimize.population]\npopulation = 4\nmax_evaluations = 8\nkeep = 1\n";
    std::fs::write(dir.join("cruise.toml"), scene).unwrap();
    let spec = dir.join("tiny.toml");
    std::fs::write(
        &spec,
        r#"scene = "cruise.toml"
entries = 6
seed = 2
wave = 3
warm_start = 2
population = 4
budget = 8

[[feature]]
key = "speed"
range = [-1.0, 1.0]

[[feature]]
key = "demand.turn"
range = [-20.0, 20.0]
"#,
    )
    .unwrap();
    spec
}

/// Every entry with its columns, wall time left out (it is the only column runs may differ in).
fn entries(db: &Path) -> Vec<Vec<String>> {
    let c = rusqlite::Connection::open_with_flags(db, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY)
        .unwrap();
    let mut st = c.prepare("SELECT * FROM entries ORDER BY idx").unwrap();
    let names: Vec<String> = st.column_names().map(|n| n.to_string()).collect();
    st.query_map([], |r| {
        Ok(names
            .iter()
            .enumerate()
            .filter(|(_, n)| *n != "wall_s")
            .map(|(k, _)| format!("{:?}", r.get::<_, rusqlite::types::Value>(k).unwrap()))
            .collect())
    })
    .unwrap()
    .collect::<Result<_, _>>()
    .unwrap()
}

fn count(db: &Path) -> i64 {
    rusqlite::Connection::open_with_flags(db, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY)
        .and_then(|c| c.query_row("SELECT COUNT(*) FROM entries", [], |r| r.get(0)))
        .unwrap_or(0)
}

fn digest(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap()
}

#[test]
fn a_database_builds_resumes_after_kill_and_flies_a_path() {
    let dir = temp("main");
    let spec = write_spec(&dir);
    let full = dir.join("full.sqlite");
    let build = |out: &Path, extra: &[&str]| {
        let mut a = vec!["db", "build", s(&spec), "--out", s(out), "--backend", "cpu"];
        a.extend_from_slice(extra);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let args = build(&full, &[]);
    let out = run_ok(&args.iter().map(String::as_str).collect::<Vec<_>>());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("6 entries in"), "{text}");
    // Entries are optimized together: a generation of all three entries of a wave is one batch.
    assert!(text.contains("(largest 12)"), "{text}");
    let all = entries(&full);
    assert_eq!(all.len(), 6);

    // An existing --out is refused, unchanged.
    let before = digest(&full);
    refused(
        &args.iter().map(String::as_str).collect::<Vec<_>>(),
        "already exists",
    );
    assert_eq!(digest(&full), before);

    // kill -9 once the first wave is committed; the resumed build gives the same entries.
    let killed = dir.join("killed.sqlite");
    let args = build(&killed, &[]);
    let mut child = Command::new(env!("CARGO_BIN_EXE_wingfarm"))
        .args(&args)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while count(&killed) < 3 {
        assert!(t0.elapsed().as_secs() < 300, "the build wrote nothing");
        assert!(
            child.try_wait().unwrap().is_none(),
            "the build ended before it was killed"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    assert!(!child.wait().unwrap().success());
    let after_kill = entries(&killed);
    assert!(
        after_kill.len() < 6,
        "killed after {} entries",
        after_kill.len()
    );
    assert_eq!(after_kill[..], all[..after_kill.len()]);
    let resumed = build(&killed, &["--resume"]);
    run_ok(&resumed.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(entries(&killed), all);
    // Resuming with another seed is refused.
    let other = build(&killed, &["--resume", "--seed", "9"]);
    refused(
        &other.iter().map(String::as_str).collect::<Vec<_>>(),
        "another seed",
    );

    // info and query.
    let info = run_ok(&["db", "info", s(&full), "--json"]);
    let info: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    assert_eq!(info["entries"], 6);
    assert_eq!(info["bird"], "eagle");
    assert_eq!(info["features"].as_array().unwrap().len(), 2);
    let state = dir.join("state.toml");
    let speed = info["features"][0]["range"][0].as_f64().unwrap() + 0.5;
    std::fs::write(&state, format!("speed = {speed}\ndemand.turn = 5.0\n")).unwrap();
    let before = digest(&full);
    let q = run_ok(&[
        "db",
        "query",
        s(&full),
        "--state",
        s(&state),
        "--json",
        "--k",
        "3",
    ]);
    let q: serde_json::Value = serde_json::from_slice(&q.stdout).unwrap();
    let w: f64 = q["neighbours"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n["weight"].as_f64().unwrap())
        .sum();
    assert!((w - 1.0).abs() < 1e-12, "weights sum to {w}");
    assert_eq!(q["params"].as_object().unwrap().len(), 27);
    // Outside the box: a warning, still an answer.
    std::fs::write(&state, "speed = 40.0\ndemand.turn = 5.0\n").unwrap();
    let q = run_ok(&["db", "query", s(&full), "--state", s(&state)]);
    assert!(String::from_utf8_lossy(&q.stderr).contains("outside the database's box"));
    // A missing varied feature, an unknown one: located errors.
    std::fs::write(&state, "speed = 12.0\n").unwrap();
    refused(&["db", "query", s(&full), "--state", s(&state)], "missing");
    std::fs::write(&state, "speed = 12.0\ndemand.turn = 1.0\nwingspan = 2.0\n").unwrap();
    refused(
        &["db", "query", s(&full), "--state", s(&state)],
        ":3:12: wingspan: unknown feature",
    );

    // A controller flight of a few wingbeats: no optimizer evaluations, neighbours recorded.
    let fly = dir.join("fly");
    let quick = repo().join("scenes/flights/eagle_quick.toml");
    run_ok(&[
        "fly",
        s(&quick),
        "--controller",
        s(&full),
        "--max-wingbeats",
        "3",
        "--push",
        "0.5:0,1.5,0",
        "--out",
        s(&fly),
    ]);
    let log: serde_json::Value =
        serde_json::from_slice(&std::fs::read(fly.join("wingbeats.json")).unwrap()).unwrap();
    let beats = log["wingbeats"].as_array().unwrap();
    assert_eq!(beats.len(), 3);
    assert_eq!(log["summary"]["evaluations"], 0);
    assert_eq!(log["pushes"][0]["dv"][1], 1.5);
    // The first wingbeat (from the initial state, nothing to blend) is the settling one.
    assert_eq!(beats[0]["controller"]["settle"], true);
    for b in beats {
        assert_eq!(b["verdict"], "controlled");
        assert!(b["stopped"].is_null());
    }
    for b in &beats[1..] {
        let n = b["controller"]["neighbours"].as_array().unwrap();
        assert_eq!(n.len(), 4);
        let w: f64 = n.iter().map(|x| x["weight"].as_f64().unwrap()).sum();
        assert!((w - 1.0).abs() < 1e-12);
    }
    // The push (1.5 m/s along +y at the first wingbeat starting after 0.5 s, wingbeat 2) against
    // the same flight without it: the same until then, then moving sideways.
    let plain = fly_log(
        &[s(&quick), "--controller", s(&full), "--max-wingbeats", "3"],
        &dir.join("plain"),
    );
    let vy = |log: &serde_json::Value, i: usize| {
        log["wingbeats"][i]["verified"]["end_velocity"][1]
            .as_f64()
            .unwrap()
    };
    assert!(
        beats[2]["t_start"].as_f64().unwrap() >= 0.5 && beats[1]["t_start"].as_f64().unwrap() < 0.5
    );
    assert_eq!(vy(&log, 1), vy(&plain, 1));
    let dvy = vy(&log, 2) - vy(&plain, 2);
    assert!(dvy > 0.5 && dvy < 2.0, "pushed {dvy} m/s sideways");
    assert!(fly.join("flight.csv").is_file());
    // Refined (`--refine`): each wingbeat optimized from the controller's decision, which its
    // record keeps.
    let refined = fly_log(
        &[
            s(&quick),
            "--controller",
            s(&full),
            "--refine",
            "--backend",
            "cpu",
            "--budget",
            "16",
            "--max-wingbeats",
            "2",
        ],
        &dir.join("refined"),
    );
    let beats = refined["wingbeats"].as_array().unwrap();
    assert_eq!(beats.len(), 2);
    let mut evaluations = 0;
    for b in beats {
        assert_eq!(b["controller"]["refined"], true);
        assert!(b["verdict"] == "verified" || b["verdict"] == "gap_exceeded");
        let n = b["evaluations"].as_u64().unwrap();
        assert!(
            n > 16,
            "{n} evaluations: the budget, the start and the re-scored best"
        );
        evaluations += n;
    }
    assert_eq!(beats[0]["controller"]["settle"], true);
    assert_eq!(
        beats[1]["controller"]["neighbours"]
            .as_array()
            .unwrap()
            .len(),
        4
    );
    assert_eq!(refined["summary"]["evaluations"], evaluations);
    refused(
        &["fly", s(&quick), "--refine", "--out", s(&dir.join("x"))],
        "--controller",
    );
    // Selected (`--select best`): from the same start as the plain flight's second wingbeat,
    // the interpolated wingbeat (scored as that wingbeat was, bit for bit) and the 4 neighbours'
    // own are simulated, and the lowest verified E is flown.
    let selected = fly_log(
        &[
            s(&quick),
            "--controller",
            s(&full),
            "--select",
            "best",
            "--max-wingbeats",
            "2",
        ],
        &dir.join("selected"),
    );
    let energy = |log: &serde_json::Value, i: usize| {
        log["wingbeats"][i]["verified"]["energy"].as_f64().unwrap()
    };
    assert_eq!(selected["summary"]["evaluations"], 0);
    assert_eq!(
        energy(&selected, 0),
        energy(&plain, 0),
        "the settling wingbeat"
    );
    assert!(selected["wingbeats"][0]["controller"]["selection"].is_null());
    let beat = &selected["wingbeats"][1];
    let energies: Vec<f64> = beat["controller"]["selection"]["energies"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e.as_f64().unwrap())
        .collect();
    assert_eq!(energies.len(), 5);
    assert_eq!(beat["verified_candidates"], 5);
    assert_eq!(energies[0], energy(&plain, 1), "the interpolated candidate");
    let (best, lowest) =
        energies.iter().enumerate().fold(
            (0, f64::INFINITY),
            |b, (i, &e)| if e < b.1 { (i, e) } else { b },
        );
    assert_eq!(beat["controller"]["selection"]["chosen"], best);
    assert_eq!(energy(&selected, 1), lowest);
    assert!(lowest <= energy(&plain, 1));
    refused(
        &[
            "fly",
            s(&quick),
            "--controller",
            s(&full),
            "--select",
            "best",
            "--refine",
            "--out",
            s(&dir.join("x")),
        ],
        "cannot be used with",
    );
    refused(
        &[
            "fly",
            s(&quick),
            "--select",
            "best",
            "--out",
            s(&dir.join("x")),
        ],
        "--controller",
    );
    assert_eq!(
        digest(&full),
        before,
        "fly and query leave the database unchanged"
    );

    // Bad inputs.
    let raven = repo().join("scenes/flights/raven_quick.toml");
    refused(
        &[
            "fly",
            s(&raven),
            "--controller",
            s(&full),
            "--out",
            s(&dir.join("r")),
        ],
        "built for the bird eagle",
    );
    refused(
        &[
            "fly",
            s(&quick),
            "--controller",
            s(&full),
            "--k",
            "0",
            "--out",
            s(&dir.join("k")),
        ],
        "--k 0",
    );
    let edited = |name: &str, sql: &str| {
        let p = dir.join(name);
        std::fs::copy(&full, &p).unwrap();
        rusqlite::Connection::open(&p)
            .unwrap()
            .execute_batch(sql)
            .unwrap();
        p
    };
    let physics = edited(
        "physics.sqlite",
        "UPDATE meta SET value = '0' WHERE key = 'physics_version'",
    );
    refused(&["db", "info", s(&physics)], "physics version 0");
    let empty = edited("empty.sqlite", "DELETE FROM entries");
    refused(
        &[
            "fly",
            s(&quick),
            "--controller",
            s(&empty),
            "--out",
            s(&dir.join("e")),
        ],
        "no entries",
    );
    let sweep = repo().join("sweeps/eagle_lhs.toml");
    refused(&["db", "info", s(&sweep)], "not a wingfarm-db 1 database");

    // The mirror images: one per entry, its lateral features reversed, its wings swapped and
    // its tail twist reversed, simulated on the f64 reference in the mirrored situation.
    let before = digest(&full);
    let mirrored = dir.join("mirrored.sqlite");
    let out = run_ok(&["db", "mirror", s(&full), "--out", s(&mirrored), "--json"]);
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["written"], 6, "{report}");
    assert_eq!(
        report["kept"],
        serde_json::json!(["tail_spread"]),
        "{report}"
    );
    assert_eq!(digest(&full), before, "--out leaves the database as it is");
    let c = rusqlite::Connection::open_with_flags(
        &mirrored,
        rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY,
    )
    .unwrap();
    let row =
        |idx: i64| -> (String, [f64; 6]) {
            c.query_row(
            "SELECT status, \"feature.speed\", \"feature.demand.turn\", \"param.dihedral_l_up\", \
             \"param.dihedral_r_up\", \"param.tail_twist\", energy FROM entries WHERE idx = ?1",
            [idx],
            |r| {
                Ok((
                    r.get(0)?,
                    [r.get(1)?, r.get(2)?, r.get(3)?, r.get(4)?, r.get(5)?, r.get(6)?],
                ))
            },
        )
        .unwrap()
        };
    for i in 0..6 {
        let (status, a) = row(i);
        let (image_status, b) = row(i | 1 << 30);
        assert_eq!(
            (status.as_str(), image_status.as_str()),
            ("verified", "mirrored")
        );
        assert_eq!(
            [b[0], b[1]],
            [a[0], -a[1]],
            "entry {i}: speed kept, turn reversed"
        );
        assert_eq!(
            [b[2], b[3], b[4]],
            [a[3], a[2], 1.0 - a[4]],
            "entry {i}: the wingbeat"
        );
        // Not the same E (the tail fan has no mirror image) but close: 0.986–1.020 × over the
        // shipped eagle database's 512 entries, 0.994–1.007 × here; a sign or a partner gone
        // wrong in the state's image makes another wingbeat altogether.
        let ratio = b[5] / a[5];
        assert!(
            (0.97..1.03).contains(&ratio),
            "entry {i}: E {} against {}",
            b[5],
            a[5]
        );
    }
    drop(c);
    // A second run finds nothing left to mirror; holdout holds an entry and its image out together.
    let again: serde_json::Value =
        serde_json::from_slice(&run_ok(&["db", "mirror", s(&mirrored), "--json"]).stdout).unwrap();
    assert_eq!(again["written"], 0, "{again}");
    let held: serde_json::Value = serde_json::from_slice(
        &run_ok(&["db", "holdout", s(&mirrored), "--every", "3", "--json"]).stdout,
    )
    .unwrap();
    assert_eq!(
        (held["held_out"].as_u64(), held["tree"].as_u64()),
        (Some(4), Some(8)),
        "{held}"
    );
    // A scene with a side wind has no mirror image: refused, the database as it was.
    let scene = dir.join("cruise.toml");
    let text = std::fs::read_to_string(&scene).unwrap();
    let windy = text.replace("uniform = [0.0, 0.0, 0.0]", "uniform = [0.0, 1.0, 0.0]");
    assert_ne!(windy, text);
    std::fs::write(&scene, windy).unwrap();
    let before = digest(&mirrored);
    refused(&["db", "mirror", s(&mirrored)], "side component");
    assert_eq!(digest(&mirrored), before);
}

#[test]
fn bad_specs_are_located() {
    let dir = temp("spec");
    let spec = write_spec(&dir);
    let text = std::fs::read_to_string(&spec).unwrap();
    let cases = [
        (
            "key = \"speed\"",
            "key = \"sped\"",
            "feature[0].key: unknown feature `sped`",
        ),
        (
            "range = [-1.0, 1.0]",
            "range = [1.0, -1.0]",
            "feature[0].range: need finite lo < hi",
        ),
        (
            "range = [-1.0, 1.0]",
            "range = [-1.0, 1.0]\nabout = \"sideways\"",
            "feature[0].about: unknown about = \"sideways\"",
        ),
        (
            "range = [-20.0, 20.0]",
            "range = [-20.0, 20.0]\nabout = \"settled\"",
            "feature[1].about: a demand's range is absolute",
        ),
        ("entries = 6", "entries = 0", "entries: entries must lie in"),
        ("wave = 3", "wave = 0", "wave: wave must be at least 1"),
        (
            "budget = 8",
            "budget = 8\nscreen = \"rk4:0\"",
            "the time step must be positive",
        ),
        (
            "scene = \"cruise.toml\"",
            "scene = \"nowhere.toml\"",
            "scene: cannot read flight scene",
        ),
    ];
    for (from, to, needle) in cases {
        let bad = dir.join("bad.toml");
        std::fs::write(&bad, text.replace(from, to)).unwrap();
        refused(
            &[
                "db",
                "build",
                s(&bad),
                "--out",
                s(&dir.join("x.sqlite")),
                "--backend",
                "cpu",
            ],
            needle,
        );
        assert!(
            !dir.join("x.sqlite").exists(),
            "nothing written for a bad spec"
        );
    }
}

/// `about = "zero"` makes a state feature's range absolute; without it the range is an offset
/// from the settled state (the settling wingbeat ends at some speed, not at 0 m/s).
#[test]
fn about_zero_makes_a_state_range_absolute() {
    let dir = temp("about");
    let spec = write_spec(&dir);
    let text = std::fs::read_to_string(&spec)
        .unwrap()
        .replace("entries = 6", "entries = 2")
        + "\n[[feature]]\nkey = \"rate.roll\"\nrange = [-30.0, 30.0]\nabout = \"zero\"\n";
    std::fs::write(&spec, text).unwrap();
    let out = dir.join("about.sqlite");
    run_ok(&[
        "db",
        "build",
        s(&spec),
        "--out",
        s(&out),
        "--backend",
        "cpu",
    ]);
    let info = run_ok(&["db", "info", s(&out), "--json"]);
    let info: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    let range = |name: &str| -> (f64, f64) {
        let f = info["features"]
            .as_array()
            .unwrap()
            .iter()
            .find(|f| f["name"] == name)
            .unwrap_or_else(|| panic!("no feature {name} in {info}"));
        (
            f["range"][0].as_f64().unwrap(),
            f["range"][1].as_f64().unwrap(),
        )
    };
    assert_eq!(range("rate.roll"), (-30.0, 30.0), "absolute, as written");
    let (lo, hi) = range("speed");
    assert!(
        (hi - lo - 2.0).abs() < 1e-9,
        "speed keeps its width: [{lo}, {hi}]"
    );
    assert!(
        lo > 1.0,
        "speed's range is about the settled speed: [{lo}, {hi}]"
    );
}

/// Every database shipped in scenes/databases/ opens with this build's physics version and flies
/// its bird's quick path with the controller for two wingbeats, unchanged by it.
#[test]
fn bundled_databases_open_and_fly() {
    let dir = temp("bundled");
    let mut shipped: Vec<PathBuf> = std::fs::read_dir(repo().join("scenes/databases"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "sqlite"))
        .collect();
    shipped.sort();
    assert!(!shipped.is_empty());
    for db in &shipped {
        let before = digest(db);
        let info = run_ok(&["db", "info", s(db), "--json"]);
        let info: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
        let bird = info["bird"].as_str().unwrap();
        assert_eq!(db.file_stem().unwrap(), bird, "{}", db.display());
        assert_eq!(
            info["entries"],
            info["entries_planned"],
            "{}: a partial build",
            db.display()
        );
        let quick = repo().join(format!("scenes/flights/{bird}_quick.toml"));
        let out = dir.join(bird);
        let o = wingfarm(&[
            "fly",
            s(&quick),
            "--controller",
            s(db),
            "--max-wingbeats",
            "2",
            "--out",
            s(&out),
        ]);
        assert!(
            o.status.success(),
            "{}: {}",
            db.display(),
            String::from_utf8_lossy(&o.stderr)
        );
        let log: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("wingbeats.json")).unwrap()).unwrap();
        assert_eq!(log["summary"]["wingbeats"], 2, "{}", db.display());
        assert_eq!(log["summary"]["evaluations"], 0, "{}", db.display());
        assert_eq!(digest(db), before, "{} changed by fly", db.display());
        // Shipped in rollback-journal mode: reading it leaves no WAL files in the repository.
        for ext in ["sqlite-wal", "sqlite-shm"] {
            assert!(
                !db.with_extension(ext).exists(),
                "{} beside it",
                db.with_extension(ext).display()
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A database built from a spec given relative to the folder `db build` ran in is used from any
/// folder: through the spec's absolute path at build time, and once that is gone (the folder
/// moved), through a spec of that name beside the database, as the bundled databases are shipped.
#[test]
fn a_database_is_used_from_any_folder() {
    let dir = temp("anywhere");
    write_spec(&dir);
    let built = Command::new(env!("CARGO_BIN_EXE_wingfarm"))
        .current_dir(&dir)
        .args([
            "db",
            "build",
            "tiny.toml",
            "--out",
            "db.sqlite",
            "--backend",
            "cpu",
        ])
        .output()
        .expect("run wingfarm");
    assert!(
        built.status.success(),
        "{}",
        String::from_utf8_lossy(&built.stderr)
    );
    assert_eq!(meta(&dir.join("db.sqlite"), "spec_file"), "tiny.toml");
    let holdout = |db: &Path| {
        let out = run_ok(&["db", "holdout", s(db), "--every", "3", "--json"]);
        let h: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        h["held_out"].as_u64().unwrap() + h["tree"].as_u64().unwrap()
    };
    // From the tests' folder, where no tiny.toml or cruise.toml lies.
    assert_eq!(holdout(&dir.join("db.sqlite")), 6);
    let moved = dir.with_file_name(format!(
        "{}-moved",
        dir.file_name().unwrap().to_str().unwrap()
    ));
    let _ = std::fs::remove_dir_all(&moved);
    std::fs::rename(&dir, &moved).unwrap();
    assert_eq!(holdout(&moved.join("db.sqlite")), 6);
    // Without the spec's scene anywhere: a located error naming where it looked.
    std::fs::remove_file(moved.join("cruise.toml")).unwrap();
    refused(
        &["db", "holdout", s(&moved.join("db.sqlite")), "--every", "3"],
        "its spec's scene is not found from the spec at any of",
    );
    let _ = std::fs::remove_dir_all(&moved);
}

/// One meta value of a database.
fn meta(db: &Path, key: &str) -> String {
    rusqlite::Connection::open_with_flags(db, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY)
        .and_then(|c| c.query_row("SELECT value FROM meta WHERE key = ?1", [key], |r| r.get(0)))
        .unwrap()
}

/// `screen` in a spec: the entries are scored with the cheaper scheme (their start guess, the same
/// parameters in the same situation, scores otherwise than unscreened), while the settling
/// wingbeat and the recorded dt stay the scene's.
#[test]
fn a_screened_build_scores_with_the_cheaper_scheme() {
    let dir = temp("screen");
    let spec = write_spec(&dir);
    let text = std::fs::read_to_string(&spec).unwrap();
    let screened = dir.join("screened.toml");
    std::fs::write(&screened, text.replace("entries = 6", "entries = 3") + "\n").unwrap();
    let text = std::fs::read_to_string(&screened).unwrap();
    std::fs::write(&spec, &text).unwrap();
    std::fs::write(
        &screened,
        text.replace("budget = 8\n", "budget = 8\nscreen = \"rk4:0.002\"\n"),
    )
    .unwrap();
    let build = |spec: &Path, out: &Path| {
        run_ok(&["db", "build", s(spec), "--out", s(out), "--backend", "cpu"]);
    };
    let (plain_db, screened_db) = (dir.join("plain.sqlite"), dir.join("screened.sqlite"));
    build(&spec, &plain_db);
    build(&screened, &screened_db);
    assert!(meta(&screened_db, "optimizer").contains("\"screen\":\"rk4:0.002\""));
    assert!(!meta(&plain_db, "optimizer").contains("screen"));
    assert_eq!(meta(&screened_db, "dt"), "0.001");
    assert_eq!(meta(&screened_db, "settle"), meta(&plain_db, "settle"));
    let start = |db: &Path| -> Vec<f64> {
        let c =
            rusqlite::Connection::open_with_flags(db, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY)
                .unwrap();
        let mut st = c
            .prepare("SELECT start_energy FROM entries ORDER BY idx")
            .unwrap();
        st.query_map([], |r| r.get(0))
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap()
    };
    let (a, b) = (start(&plain_db), start(&screened_db));
    assert_eq!(a.len(), 3);
    for (x, y) in a.iter().zip(&b) {
        assert!(x.is_finite() && y.is_finite());
        assert!(
            (x - y).abs() > 1e-9 * x.abs(),
            "same start E {x} at 1 ms and 2 ms"
        );
    }
}

/// `db grow`: the new entries are the situations the controller's flight started its wingbeats
/// in (the features `fly --controller` records), indexed from `grow::FIRST`, in a copy (the
/// source unchanged); a second round with nothing farther than the spacing adds nothing; bad
/// input refused before anything is written.
#[test]
fn a_database_grows_along_a_controller_flight() {
    let dir = temp("grow");
    let spec = write_spec(&dir);
    let db = dir.join("db.sqlite");
    run_ok(&["db", "build", s(&spec), "--out", s(&db), "--backend", "cpu"]);
    let before = digest(&db);
    let quick = repo().join("scenes/flights/eagle_quick.toml");
    let fly = dir.join("fly");
    run_ok(&[
        "fly",
        s(&quick),
        "--controller",
        s(&db),
        "--max-wingbeats",
        "3",
        "--out",
        s(&fly),
    ]);
    let log: serde_json::Value =
        serde_json::from_slice(&std::fs::read(fly.join("wingbeats.json")).unwrap()).unwrap();
    let visited: Vec<[f64; 2]> = log["wingbeats"].as_array().unwrap()[1..]
        .iter()
        .map(|b| {
            let f = &b["controller"]["features"];
            [
                f["speed"].as_f64().unwrap(),
                f["demand.turn"].as_f64().unwrap(),
            ]
        })
        .collect();
    assert_eq!(visited.len(), 2);
    let visited_t: Vec<f64> = log["wingbeats"].as_array().unwrap()[1..]
        .iter()
        .map(|b| b["t_start"].as_f64().unwrap())
        .collect();

    let grown = dir.join("grown.sqlite");
    let grow = |out: &Path, extra: &[&str]| {
        let mut a = vec![
            "db",
            "grow",
            s(&db),
            "--flight",
            s(&quick),
            "--max-wingbeats",
            "3",
            "--spacing",
            "0",
            "--backend",
            "cpu",
            "--out",
            s(out),
        ];
        a.extend_from_slice(extra);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let args = grow(&grown, &["--rounds", "1"]);
    let out = run_ok(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("2 entries added"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert_eq!(digest(&db), before, "the source database is unchanged");
    let rows = entries(&grown);
    assert_eq!(rows.len(), 8);
    assert_eq!(rows[..6], entries(&db)[..]);
    let c =
        rusqlite::Connection::open_with_flags(&grown, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY)
            .unwrap();
    let new: Vec<(i64, f64, f64, String)> = c
        .prepare(
            "SELECT idx, \"feature.speed\", \"feature.demand.turn\", status FROM entries \
             WHERE idx >= 2147483648 ORDER BY idx",
        )
        .unwrap()
        .query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?)))
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    assert_eq!(new.len(), 2);
    for (k, (idx, speed, turn, status)) in new.iter().enumerate() {
        assert_eq!(*idx, (1i64 << 31) + k as i64);
        assert_eq!(
            [*speed, *turn],
            visited[k],
            "entry {idx}: the visited situation"
        );
        assert_ne!(status, "diverged");
    }
    // Each grown entry's situation is the visited start itself, stored with it.
    let starts: Vec<(i64, String)> = c
        .prepare("SELECT idx, start FROM starts ORDER BY idx")
        .unwrap()
        .query_map([], |r| Ok((r.get(0)?, r.get(1)?)))
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    assert_eq!(starts.len(), 2);
    for (k, (idx, json)) in starts.iter().enumerate() {
        assert_eq!(*idx, new[k].0);
        let start: serde_json::Value = serde_json::from_str(json).unwrap();
        assert_eq!(start["t_start"].as_f64().unwrap(), visited_t[k]);
        assert!(
            start["prev"].is_object() || start["prev"].is_array(),
            "{start}"
        );
    }
    let rounds: serde_json::Value = serde_json::from_str(&meta(&grown, "grown")).unwrap();
    assert_eq!(rounds[0]["written"], 2);
    assert_eq!(rounds[0]["flights"][0]["taken"], 2);
    assert_eq!(rounds[0]["flights"][0]["wingbeats"], 3);

    // In place, with a spacing nothing is farther than: no new entries, done after one round.
    let out = run_ok(&[
        "db",
        "grow",
        s(&grown),
        "--flight",
        s(&quick),
        "--max-wingbeats",
        "3",
        "--spacing",
        "100",
        "--rounds",
        "3",
        "--backend",
        "cpu",
    ]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("0 entries added"));
    assert_eq!(entries(&grown).len(), 8);
    // --situations features: the same visited features, made into situations as built ones
    // (no starts stored).
    let by_features = dir.join("by_features.sqlite");
    let args = grow(&by_features, &["--rounds", "1", "--situations", "features"]);
    run_ok(&args.iter().map(String::as_str).collect::<Vec<_>>());
    let rows = entries(&by_features);
    assert_eq!(rows.len(), 8);
    let featured = |r: &[String]| r[..3].to_vec();
    assert_eq!(
        rows.iter().map(|r| featured(r)).collect::<Vec<_>>(),
        entries(&grown)
            .iter()
            .map(|r| featured(r))
            .collect::<Vec<_>>(),
        "the same situations' features (idx, speed, climb)"
    );
    let tables: i64 = rusqlite::Connection::open(&by_features)
        .unwrap()
        .query_row(
            "SELECT COUNT(*) FROM sqlite_master WHERE name = 'starts'",
            [],
            |r| r.get(0),
        )
        .unwrap();
    assert_eq!(tables, 0);
    // Leave-out re-creates the grown entries' situations from their stored starts.
    let h = run_ok(&["db", "holdout", s(&grown), "--every", "2", "--json"]);
    let h: serde_json::Value = serde_json::from_slice(&h.stdout).unwrap();
    assert_eq!(
        h["held_out"].as_u64().unwrap() + h["tree"].as_u64().unwrap(),
        8
    );
    // The grown database flies; --db-entries keeps the built entries only.
    let info = run_ok(&["db", "info", s(&grown), "--json"]);
    let info: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    assert_eq!(info["entries"], 8);
    assert_eq!(info["grown"], 2);
    let fly2 = dir.join("fly2");
    run_ok(&[
        "fly",
        s(&quick),
        "--controller",
        s(&grown),
        "--max-wingbeats",
        "2",
        "--db-entries",
        "6",
        "--out",
        s(&fly2),
    ]);

    // Bad input: an existing --out, another bird's flight, k = 0; nothing written.
    let grown_now = digest(&grown);
    refused(
        &grow(&grown, &[])
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
        "already exists",
    );
    let raven = repo().join("scenes/flights/raven_quick.toml");
    let other = dir.join("other.sqlite");
    refused(
        &[
            "db",
            "grow",
            s(&db),
            "--flight",
            s(&raven),
            "--out",
            s(&other),
        ],
        "use a database of this bird",
    );
    refused(
        &[
            "db",
            "grow",
            s(&db),
            "--flight",
            s(&quick),
            "--k",
            "0",
            "--out",
            s(&other),
        ],
        "--k 0",
    );
    assert!(!other.exists());
    assert_eq!(digest(&grown), grown_now);
    assert_eq!(digest(&db), before);
}
