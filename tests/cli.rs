//! The `wingfarm` binary end to end: help, check on every preset, simulate's CSV, MJCF export,
//! adapters, and every bad-input case (exit status 2 with FILE:LINE:COLUMN: KEY: MESSAGE).

mod binary;

use binary::{repo, stderr, stdout, tmp, wingfarm};
use std::path::{Path, PathBuf};

use wingfarm::model::JointKind;

#[test]
fn help_works_for_every_command() {
    for args in [
        vec!["--help"],
        vec!["check", "--help"],
        vec!["simulate", "--help"],
        vec!["export", "--help"],
        vec!["export", "mjcf", "--help"],
        vec!["adapters", "--help"],
        vec!["help", "simulate"],
    ] {
        let o = wingfarm(&args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        assert!(stdout(&o).contains("Usage:"), "{args:?}: {}", stdout(&o));
    }
    let o = wingfarm(&["simulate", "--help"]);
    for flag in [
        "--duration",
        "--dt",
        "--integrator",
        "--init",
        "--random-init",
        "--out",
    ] {
        assert!(stdout(&o).contains(flag), "simulate --help lacks {flag}");
    }
}

#[test]
fn unknown_command_is_a_usage_error() {
    let o = wingfarm(&["fly-to-the-moon"]);
    assert_eq!(o.status.code(), Some(2));
}

/// DOFs and mass read straight from the TOML text, independently of the scene compiler.
fn raw_dofs_and_mass(path: &Path) -> (usize, f64) {
    let v: toml::Value = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let (mut nv, mut mass) = (0, 0.0);
    for link in v["link"].as_array().unwrap() {
        mass += link["mass"]
            .as_float()
            .or_else(|| link["mass"].as_integer().map(|i| i as f64))
            .unwrap();
        let joints = match link.get("joint") {
            None => vec![],
            Some(toml::Value::Array(a)) => a.clone(),
            Some(t) => vec![t.clone()],
        };
        for j in joints {
            nv += match j["type"].as_str().unwrap() {
                "free" => 6,
                "planar" => 2,
                "revolute" | "prismatic" => 1,
                _ => 0,
            };
        }
    }
    (nv, mass)
}

fn presets() -> Vec<PathBuf> {
    let Ok(rd) = std::fs::read_dir(repo().join("scenes/birds")) else {
        if std::env::var_os("CI").is_some() {
            panic!("CI is set but scenes/birds/ is missing");
        }
        eprintln!("note: no scenes/birds/ yet; only the fixtures are checked");
        return vec![];
    };
    let mut v: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

/// (DOFs, mass in kg) of the birds of Wu & Popović 2003 and Wavre 2018 (design/PHYSICS.md).
fn paper_values(stem: &str) -> Option<(usize, f64)> {
    match stem {
        "eagle" => Some((21, 3.7)),
        "raven" => Some((21, 0.5)),
        "sparrow" => Some((21, 0.025)),
        "bald_ibis" => Some((16, 1.2)),
        _ => None,
    }
}

#[test]
fn check_every_preset_reports_dofs_and_mass() {
    let mut scenes = presets();
    scenes.push(repo().join("tests/fixtures/bird.toml"));
    scenes.push(repo().join("tests/fixtures/planar.toml"));
    for scene in scenes {
        let rel = scene
            .strip_prefix(repo())
            .unwrap()
            .to_str()
            .unwrap()
            .to_string();
        let o = wingfarm(&["check", &rel, "--json"]);
        assert!(o.status.success(), "check {rel}: {}", stderr(&o));
        let j: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
        let (nv, mass) = raw_dofs_and_mass(&scene);
        assert_eq!(j["nv"].as_u64().unwrap() as usize, nv, "{rel}: nv");
        let m = j["total_mass"].as_f64().unwrap();
        assert!(
            (m - mass).abs() <= 1e-12 * mass,
            "{rel}: mass {m} vs {mass}"
        );
        let d = &j["dofs_by_type"];
        let sum: u64 = ["free", "planar", "revolute", "prismatic"]
            .iter()
            .map(|k| d[k].as_u64().unwrap())
            .sum();
        assert_eq!(sum as usize, nv, "{rel}: DOFs by type add up");
        assert!(j["wingspan"].as_f64().unwrap() > 0.0, "{rel}: wingspan");
        let stem = scene.file_stem().unwrap().to_str().unwrap();
        if let Some((dofs, kg)) = paper_values(stem) {
            assert_eq!(nv, dofs, "{rel}: DOFs of the paper's {stem}");
            assert!(
                (m - kg).abs() <= 0.01 * kg,
                "{rel}: mass {m} vs the paper's {kg} kg"
            );
        }
        // The text form works too.
        let o = wingfarm(&["check", &rel]);
        assert!(o.status.success() && stdout(&o).contains("ok"), "{rel}");
    }
}

#[test]
fn check_json_of_the_fixture() {
    let o = wingfarm(&["check", "tests/fixtures/bird.toml", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(j["nv"], 17);
    assert_eq!(j["nq"], 18);
    assert_eq!(j["dofs_by_type"]["revolute"], 11);
    assert_eq!(j["dofs_by_type"]["fixed_joints"], 1);
    // Mirror-symmetric wings: the centre of mass is on the x-z plane.
    assert!(j["com"][1].as_f64().unwrap().abs() < 1e-12);
    let joints = j["joints"].as_array().unwrap();
    let elbow = joints.iter().find(|x| x["name"] == "elbow_l").unwrap();
    assert_eq!(elbow["type"], "revolute");
    assert_eq!(elbow["limit_unit"], "deg");
    let lim = elbow["limits"].as_array().unwrap();
    assert!((lim[0].as_f64().unwrap() + 90.0).abs() < 1e-9);
    assert!((lim[1].as_f64().unwrap() - 10.0).abs() < 1e-9);
    assert_eq!(elbow["kp"], 50.0);
    let wrist = joints.iter().find(|x| x["name"] == "wrist_l").unwrap();
    assert_eq!(wrist["actuation"], "prescribed");
}

#[test]
fn check_reports_the_hovering_estimate_of_a_bird_with_a_wingbeat() {
    // The stroke is the left dihedral's range at the bird file's shortest wingbeat; the moment is
    // below Σ A c_l,max (the whole lifting area, tail included) times the half span squared, since
    // no segment is farther than that from a shoulder axis; the fraction is ½ ρ ⟨Ω²⟩ moment / W.
    for bird in ["eagle", "raven", "sparrow"] {
        let rel = format!("scenes/birds/{bird}.toml");
        let o = wingfarm(&["check", &rel, "--json"]);
        assert!(o.status.success(), "{rel}: {}", stderr(&o));
        let j: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        let p = &j["planform"];
        let f = &p["flapping"];
        let dihedral = j["joints"]
            .as_array()
            .unwrap()
            .iter()
            .find(|x| x["name"] == "shoulder_l_dihedral")
            .unwrap();
        let lim: Vec<f64> = dihedral["limits"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let num = |v: &serde_json::Value| v.as_f64().unwrap();
        assert!(
            (num(&f["amplitude"]) - (lim[1] - lim[0])).abs() < 1e-9,
            "{rel}"
        );
        let file: toml::Table = std::fs::read_to_string(repo().join(&rel))
            .unwrap()
            .parse()
            .unwrap();
        let t_min = file["wingbeat"]["duration_min"].as_float().unwrap();
        assert_eq!(num(&f["period"]), t_min, "{rel}");
        let phi = num(&f["amplitude"]).to_radians();
        let msr = 0.5 * (std::f64::consts::PI * phi / t_min).powi(2);
        assert!(
            (num(&f["mean_square_rate"]) - msr).abs() < 1e-9 * msr,
            "{rel}"
        );
        let lifting: f64 = p["sets"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| num(&s["lifting"]))
            .sum();
        let half_span = num(&j["wingspan"]) / 2.0;
        let moment = num(&f["moment"]);
        assert!(
            moment > 0.0 && moment < lifting * half_span * half_span,
            "{rel}: {moment}"
        );
        let weight = num(&j["total_mass"]) * 9.81;
        let frac = 0.5 * num(&j["air_density"]) * msr * moment / weight;
        assert!(
            (num(&f["weight_fraction"]) - frac).abs() < 1e-9 * frac,
            "{rel}"
        );
    }
    // The ibis has no wingbeat controller: no estimate.
    let o = wingfarm(&["check", "scenes/birds/bald_ibis.toml", "--json"]);
    let j: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert!(j["planform"]["flapping"].is_null());
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(|x| x.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn simulate_writes_the_documented_columns_and_the_initial_state() {
    let out = tmp("bird.csv");
    let o = wingfarm(&[
        "simulate",
        "tests/fixtures/bird.toml",
        "--duration",
        "0.05",
        "--dt",
        "0.001",
        "--integrator",
        "rk4",
        "--init",
        "tests/fixtures/state.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).is_empty(), "progress goes to stderr only");
    let (header, rows) = read_csv(&out);
    let joints = [
        "shoulder_l_dihedral",
        "shoulder_l_sweep",
        "shoulder_l_twist",
        "elbow_l",
        "wrist_l",
        "shoulder_r_dihedral",
        "shoulder_r_sweep",
        "shoulder_r_twist",
        "elbow_r",
        "wrist_r",
        "tail_bend",
    ];
    let mut expected: Vec<String> = [
        "time", "base_x", "base_y", "base_z", "base_qw", "base_qx", "base_qy", "base_qz",
    ]
    .map(String::from)
    .to_vec();
    expected.extend(joints.map(String::from));
    expected.extend(
        [
            "base_vx", "base_vy", "base_vz", "base_wx", "base_wy", "base_wz",
        ]
        .map(String::from),
    );
    expected.extend(joints.map(|j| format!("{j}_dot")));
    assert_eq!(header, expected);
    assert_eq!(rows.len(), 51, "50 steps + the initial row");
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let r0 = &rows[0];
    let close = |name: &str, want: f64| {
        let got = r0[col(name)];
        assert!((got - want).abs() < 1e-12, "{name}: {got} vs {want}");
    };
    close("time", 0.0);
    close("base_x", 1.0);
    close("base_y", -2.0);
    close("base_z", 10.0);
    close("base_qw", 0.0);
    close("base_qz", 1.0);
    // World-frame linear velocity comes back as given; angular velocity stays in the body frame.
    close("base_vx", 8.0);
    close("base_vy", 0.5);
    close("base_vz", -1.0);
    close("base_wx", 0.1);
    close("base_wy", -0.2);
    close("base_wz", 0.3);
    close("shoulder_l_dihedral", 30f64.to_radians());
    close("elbow_l", -45f64.to_radians());
    close("shoulder_r_dihedral", 0.0);
    close("shoulder_l_dihedral_dot", 90f64.to_radians());
    close("tail_bend_dot", -180f64.to_radians());
    // Prescribed wrist on its motion at t = 0: 10° sin(90°) + 5°, q̇ = 10°·2π·3 Hz·cos(90°) ≈ 0.
    close("wrist_l", 15f64.to_radians());
    assert!(r0[col("wrist_l_dot")].abs() < 1e-12);
    // Later rows advance by dt.
    assert!((rows[50][0] - 0.05).abs() < 1e-12);
    assert!(rows.iter().all(|r| r.iter().all(|x| x.is_finite())));
}

#[test]
fn simulate_random_init_starts_from_the_reference_random_state() {
    let out = tmp("planar.csv");
    let o = wingfarm(&[
        "simulate",
        "tests/fixtures/planar.toml",
        "--duration",
        "0.01",
        "--dt",
        "0.001",
        "--integrator",
        "euler",
        "--random-init",
        "7",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (header, rows) = read_csv(&out);
    assert_eq!(
        header,
        [
            "time",
            "body_plane.s0",
            "body_plane.s1",
            "beat",
            "slide",
            "body_plane.s0_dot",
            "body_plane.s1_dot",
            "beat_dot",
            "slide_dot"
        ]
    );
    let model = wingfarm::scene::load(&repo().join("tests/fixtures/planar.toml")).unwrap();
    let s = wingfarm::reference::random_state(&model, 7);
    let want: Vec<f64> = std::iter::once(0.0).chain(s.q).chain(s.v).collect();
    assert_eq!(rows[0], want, "first row = the random state, exactly");
    assert_eq!(rows.len(), 11);
}

#[test]
fn simulate_random_init_free_root_uses_world_linear_velocity() {
    let out = tmp("bird_random.csv");
    let o = wingfarm(&[
        "simulate",
        "tests/fixtures/bird.toml",
        "--duration",
        "0",
        "--dt",
        "0.001",
        "--random-init",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (header, rows) = read_csv(&out);
    assert_eq!(rows.len(), 1);
    let model = wingfarm::scene::load(&repo().join("tests/fixtures/bird.toml")).unwrap();
    let s = wingfarm::reference::random_state(&model, 3);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let quat = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        s.q[3], s.q[4], s.q[5], s.q[6],
    ));
    let v_world = quat * nalgebra::Vector3::new(s.v[3], s.v[4], s.v[5]);
    for (k, name) in ["base_vx", "base_vy", "base_vz"].iter().enumerate() {
        assert!((rows[0][col(name)] - v_world[k]).abs() < 1e-12, "{name}");
    }
    for (k, name) in ["base_wx", "base_wy", "base_wz"].iter().enumerate() {
        assert_eq!(rows[0][col(name)], s.v[k], "{name}");
    }
    for b in &model.bodies {
        if matches!(b.joint.kind, JointKind::Revolute { .. })
            && !matches!(b.joint.actuation, wingfarm::model::Actuation::Prescribed(_))
        {
            assert_eq!(rows[0][col(&b.joint.name)], s.q[b.joint.q_index]);
        }
    }
}

#[test]
fn export_mjcf_writes_a_mujoco_file() {
    let out = tmp("bird.xml");
    let o = wingfarm(&[
        "export",
        "mjcf",
        "tests/fixtures/bird.toml",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let xml = std::fs::read_to_string(&out).unwrap();
    assert!(xml.contains(r#"<mujoco model="testbird">"#));
    assert!(xml.contains(r#"<compiler angle="radian""#));
    assert!(xml.contains(r#"<freejoint name="root"/>"#));
    assert_eq!(xml.matches("<body ").count(), 9, "one body per link");
    assert_eq!(
        xml.matches(r#"contype="0" conaffinity="0""#).count(),
        8,
        "no contacts"
    );
}

#[test]
fn adapters_exits_zero() {
    let o = wingfarm(&["adapters"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stdout(&o).trim().is_empty());
    let o = wingfarm(&["adapters", "--json"]);
    assert!(o.status.success());
    let j: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert!(j.is_array());
}

/// Each bad scene: (fixture, line, column, key).
const BAD_SCENES: &[(&str, usize, usize, &str)] = &[
    ("unknown_key", 14, 1, "link[1].colour"),
    ("wrong_type", 12, 8, "link[1].mass"),
    ("negative_mass", 12, 8, "link[1].mass"),
    ("zero_mass", 12, 8, "link[1].mass"),
    ("inertia_not_positive_definite", 13, 11, "link[1].inertia"),
    ("triangle_inequality", 13, 11, "link[1].inertia"),
    ("unknown_parent", 11, 10, "link[1].parent"),
    ("cyclic_parent", 11, 10, "link[1].parent"),
    ("zero_axis", 14, 56, "link[1].joint.axis"),
    ("limits_lo_above_hi", 14, 76, "link[1].joint.limits"),
    ("prescribed_without_motion", 14, 9, "link[1].joint.motion"),
];

#[test]
fn bad_scenes_exit_2_with_file_line_column_key() {
    for &(name, line, col, key) in BAD_SCENES {
        let file = format!("tests/fixtures/bad/{name}.toml");
        for args in [
            vec!["check", file.as_str()],
            vec!["check", file.as_str(), "--json"],
        ] {
            let o = wingfarm(&args);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
            let want = format!("error: {file}:{line}:{col}: {key}: ");
            assert!(
                stderr(&o).starts_with(&want),
                "{name}: expected `{want}…`, got `{}`",
                stderr(&o)
            );
            assert!(stdout(&o).is_empty(), "{name}: nothing on stdout");
        }
    }
    // The other commands report scene errors the same way, and write nothing.
    let out = tmp("never.csv");
    let o = wingfarm(&[
        "simulate",
        "tests/fixtures/bad/zero_axis.toml",
        "--duration",
        "0.1",
        "--dt",
        "0.01",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!out.exists());
    let xml = tmp("never.xml");
    let o = wingfarm(&[
        "export",
        "mjcf",
        "tests/fixtures/bad/cyclic_parent.toml",
        "-o",
        xml.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).starts_with("error: tests/fixtures/bad/cyclic_parent.toml:11:10: "));
    assert!(!xml.exists());
}

#[test]
fn bad_state_files_exit_2_and_write_nothing() {
    for (state, line, col, key, words) in [
        ("bad_state", 7, 1, "joints.knee_l", "unknown joint `knee_l`"),
        (
            "bad_state_type",
            2,
            15,
            "base.orientation",
            "expected 4 numbers",
        ),
    ] {
        let out = tmp(&format!("{state}.csv"));
        let file = format!("tests/fixtures/bad/{state}.toml");
        let o = wingfarm(&[
            "simulate",
            "tests/fixtures/bird.toml",
            "--duration",
            "0.01",
            "--dt",
            "0.001",
            "--init",
            &file,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        let want = format!("error: {file}:{line}:{col}: {key}: ");
        assert!(stderr(&o).starts_with(&want), "got `{}`", stderr(&o));
        assert!(stderr(&o).contains(words), "got `{}`", stderr(&o));
        assert!(!out.exists(), "no output file after an error");
        let dir = out.parent().unwrap();
        let leftovers: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
            .collect();
        assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    }
}

#[test]
fn io_failures_exit_1_and_bad_arguments_2() {
    let o = wingfarm(&["check", "tests/fixtures/no_such_scene.toml"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).starts_with("error: "));
    let o = wingfarm(&[
        "simulate",
        "tests/fixtures/bird.toml",
        "--duration",
        "0.01",
        "--dt",
        "0.001",
        "--out",
        "/nonexistent-dir/x.csv",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let o = wingfarm(&[
        "simulate",
        "tests/fixtures/bird.toml",
        "--duration",
        "0.01",
        "--dt",
        "0",
        "--out",
        tmp("dt0.csv").to_str().unwrap(),
    ]);
    // A bad argument value is a usage error, like any other malformed command line.
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--dt"), "{}", stderr(&o));
    // More steps than one run takes: refused before anything is written.
    let long = tmp("long.csv");
    let o = wingfarm(&[
        "simulate",
        "tests/fixtures/bird.toml",
        "--duration",
        "1e30",
        "--dt",
        "1e-30",
        "--out",
        long.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("at most 10000000"), "{}", stderr(&o));
    assert!(!long.exists());
    // Counts below 1 are refused before anything runs (`bench --repeat 0` timed no batch).
    let cruise = "scenes/flights/sparrow_cruise.toml";
    for (option, value) in [("--population", "16,0"), ("--repeat", "0")] {
        let o = wingfarm(&[
            "bench",
            "--scene",
            cruise,
            "--backend",
            "cpu",
            option,
            value,
        ]);
        assert_eq!(o.status.code(), Some(2), "{option} {value}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(option) && stderr(&o).contains("must be at least 1"),
            "{}",
            stderr(&o)
        );
    }
}
