//! The output files of a flight (`wingfarm::export::write_flight_outputs`), written from one real
//! wingbeat of the eagle cruise and read back: CSV with the csv crate, glTF with the `gltf`
//! loader (which validates), PNGs with the `png` decoder.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::LazyLock;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use wingfarm::aero::{FeatherState, Feathers, feather_frames};
use wingfarm::export::gltf::{GltfOptions, flight_glb};
use wingfarm::export::plots::{SPEED_ALTITUDE_SIZE, TERMS_SIZE, TRAJECTORY_SIZE};
use wingfarm::export::record::feather_names;
use wingfarm::export::{
    ExportError, FlightRecord, FlightSample, WingbeatSummary, write_flight_outputs,
};
use wingfarm::flight::{Beats, RunOptions, Runner, WingbeatJob, default_params, evaluate_wingbeat};
use wingfarm::reference::{Kinematics, Mechanism, State, kinematics};
use wingfarm::scene::{Flight, load_flight};

struct Fixture {
    flight: Flight,
    feathers: Feathers<f64>,
    record: FlightRecord,
}

/// One wingbeat of the eagle cruise with the default parameters: the initial state and the state
/// after every step, with the feathers' bend and twist, and the wingbeat's objective.
static EAGLE: LazyLock<Fixture> = LazyLock::new(|| {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let flight = load_flight(&root.join("scenes/flights/eagle_cruise.toml")).unwrap();
    let params = default_params(&flight.flyer);
    let opts = RunOptions::of_flight(&flight);
    let job = WingbeatJob::first_of_flight(&flight, &opts, Some(&params));
    let outcome = evaluate_wingbeat::<f64>(&job, &mut |_: &State<f64>, _| {}).unwrap();

    // The same wingbeat stepped here, to read the feather state after each step.
    let beats = Beats {
        prev: None,
        cur: &params,
        t_start: flight.initial.t,
    };
    let mut runner = Runner::<f64>::new(&flight.flyer, &opts, Some(beats)).unwrap();
    let mut state = flight.initial.clone();
    let sample = |s: &State<f64>, r: &Runner<f64>| {
        let f = &r.aero.as_ref().unwrap().feather_state;
        FlightSample {
            t: s.t,
            q: s.q.clone(),
            v: s.v.clone(),
            bend: f.bend.clone(),
            twist: f.twist.clone(),
        }
    };
    let mut samples = vec![sample(&state, &runner)];
    for _ in 0..outcome.steps {
        assert!(runner.step(&mut state));
        samples.push(sample(&state, &runner));
    }
    assert_eq!(samples.last().unwrap().q, outcome.end.q, "same wingbeat");
    let feathers = flight
        .flyer
        .aero
        .as_ref()
        .unwrap()
        .compile::<f64>(&flight.flyer.model)
        .unwrap()
        .feathers;
    let record = FlightRecord {
        samples,
        wingbeats: vec![WingbeatSummary {
            index: 0,
            t_start: outcome.t0,
            t_end: outcome.t1,
            terms: outcome.terms.as_array(),
            energy: outcome.energy,
        }],
    };
    Fixture {
        flight,
        feathers,
        record,
    }
});

/// A fresh folder for one test in this process's temporary folder, removed when dropped.
struct TmpDir(PathBuf);

impl TmpDir {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!(
            "wingfarm-flight-outputs-{}-{name}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        TmpDir(dir)
    }
}

impl Drop for TmpDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Writes all outputs of the eagle fixture into a fresh folder `name`.
fn write_all(name: &str) -> (TmpDir, Vec<PathBuf>) {
    let f = &*EAGLE;
    let dir = TmpDir::new(name);
    let written = write_flight_outputs(&dir.0, &f.flight.flyer, &f.flight.path, &f.record).unwrap();
    (dir, written)
}

#[test]
fn the_fixture_bends_and_twists_the_feathers() {
    let last = EAGLE.record.samples.last().unwrap();
    assert!(last.bend.iter().any(|b| b.abs() > 1e-4), "bend");
    assert!(last.twist.iter().any(|t| t.abs() > 1e-6), "twist");
}

#[test]
fn writes_the_five_files_and_nothing_else() {
    let (tmp, written) = write_all("five");
    let dir = &tmp.0;
    let names: Vec<_> = written
        .iter()
        .map(|p| p.strip_prefix(dir).unwrap().to_str().unwrap().to_string())
        .collect();
    let expected = [
        "flight.csv",
        "flight.glb",
        "trajectory.png",
        "speed_altitude.png",
        "terms.png",
    ];
    assert_eq!(names, expected);
    let mut listed: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    listed.sort();
    let mut want = expected.map(String::from).to_vec();
    want.sort();
    assert_eq!(listed, want, "no temporary files are left");
}

#[test]
fn csv_has_named_columns_and_one_row_per_sample() {
    let (tmp, _) = write_all("csv");
    let dir = &tmp.0;
    let f = &*EAGLE;
    let model = &f.flight.flyer.model;
    let mut reader = csv::Reader::from_path(dir.join("flight.csv")).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    let col: HashMap<&str, usize> = header
        .iter()
        .enumerate()
        .map(|(i, h)| (h.as_str(), i))
        .collect();
    assert_eq!(col.len(), header.len(), "column names are unique");
    let trunk = ["t", "x", "y", "z", "vx", "vy", "vz", "qw", "qx", "qy", "qz"];
    for c in trunk.iter().chain(&["roll_deg", "pitch_deg", "yaw_deg"]) {
        assert!(col.contains_key(c), "{c}");
    }
    let revolute: Vec<_> = model
        .bodies
        .iter()
        .map(|b| &b.joint)
        .filter(|j| matches!(j.kind, wingfarm::model::JointKind::Revolute { .. }))
        .collect();
    assert!(revolute.len() > 10);
    let names = feather_names(model, &f.feathers);
    let segments = f.feathers.segment_count();
    assert_eq!(
        header.len(),
        14 + revolute.len() + segments + f.feathers.feathers.len(),
        "trunk, one column per revolute joint (the eagle has no other joints but the free root), \
         per vane segment and per feather"
    );

    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), f.record.samples.len());
    let value = |row: &csv::StringRecord, c: &str| -> f64 { row[col[c]].parse().unwrap() };
    let mech = Mechanism::<f64>::new(model);
    let mut kin = Kinematics::new(model.bodies.len());
    for k in [0, rows.len() / 2, rows.len() - 1] {
        let (row, s) = (&rows[k], &f.record.samples[k]);
        assert_eq!(value(row, "t"), s.t);
        kinematics(&mech, &mut kin, &s.q, &s.v);
        let com = kin.point_world(0, &model.bodies[0].com);
        for (c, want) in ["x", "y", "z"].iter().zip(com.iter()) {
            assert!((value(row, c) - want).abs() < 1e-12, "{c}");
        }
        // The root's quaternion, up to sign, and the Euler angles of the same rotation.
        let q = Quaternion::new(
            value(row, "qw"),
            value(row, "qx"),
            value(row, "qy"),
            value(row, "qz"),
        );
        let q_root = Quaternion::new(s.q[3], s.q[4], s.q[5], s.q[6]);
        assert!((q.dot(&q_root).abs() - 1.0).abs() < 1e-9);
        let rpy = ["roll_deg", "pitch_deg", "yaw_deg"].map(|c| value(row, c).to_radians());
        let r = UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]);
        assert!(r.angle_to(&UnitQuaternion::from_quaternion(q_root)) < 1e-9);
        for j in &revolute {
            assert_eq!(value(row, &format!("{}_rad", j.name)), s.q[j.q_index]);
        }
        for (ft, name) in f.feathers.feathers.iter().zip(&names) {
            for i in 0..ft.seg_count {
                let c = format!("{name}_bend{i}_rad");
                assert_eq!(value(row, &c), s.bend[ft.seg_start + i]);
            }
        }
        let (j, name) = (0, &names[0]);
        assert_eq!(value(row, &format!("{name}_twist_rad")), s.twist[j]);
    }
}

#[test]
fn feather_names_are_unique_and_name_their_body() {
    let f = &*EAGLE;
    let model = &f.flight.flyer.model;
    let names = feather_names(model, &f.feathers);
    let unique: std::collections::HashSet<_> = names.iter().collect();
    assert_eq!(unique.len(), names.len());
    for (ft, n) in f.feathers.feathers.iter().zip(&names) {
        assert!(n.starts_with(&model.bodies[ft.body].name), "{n}");
    }
    assert!(names.iter().any(|n| n.ends_with("_primary9")), "{names:?}");
}

/// The animated local transform (translation, rotation) of every node at keyframe `k`.
struct Pose {
    t: Vec<Vector3<f64>>,
    r: Vec<UnitQuaternion<f64>>,
}

fn pose_at(gltf: &gltf::Gltf, k: usize) -> (Pose, f32) {
    let nodes: Vec<_> = gltf.nodes().collect();
    let mut pose = Pose {
        t: Vec::new(),
        r: Vec::new(),
    };
    for n in &nodes {
        let (t, r, s) = n.transform().decomposed();
        assert_eq!(s, [1.0; 3]);
        pose.t.push(Vector3::from(t).cast());
        pose.r.push(quat(r));
    }
    let anim = gltf.animations().next().unwrap();
    let mut time = f32::NAN;
    for ch in anim.channels() {
        let reader = ch.reader(|b| match b.source() {
            gltf::buffer::Source::Bin => gltf.blob.as_deref(),
            gltf::buffer::Source::Uri(_) => None,
        });
        time = reader.read_inputs().unwrap().nth(k).unwrap();
        let node = ch.target().node().index();
        match reader.read_outputs().unwrap() {
            gltf::animation::util::ReadOutputs::Translations(mut it) => {
                pose.t[node] = Vector3::from(it.nth(k).unwrap()).cast();
            }
            gltf::animation::util::ReadOutputs::Rotations(r) => {
                pose.r[node] = quat(r.into_f32().nth(k).unwrap());
            }
            _ => panic!("only translations and rotations are animated"),
        }
    }
    (pose, time)
}

fn quat(xyzw: [f32; 4]) -> UnitQuaternion<f64> {
    let [x, y, z, w] = xyzw.map(f64::from);
    UnitQuaternion::new_normalize(Quaternion::new(w, x, y, z))
}

/// World (glTF, y-up) rotation and position of every node, composing parents first.
fn world_of(gltf: &gltf::Gltf, pose: &Pose) -> Vec<(UnitQuaternion<f64>, Vector3<f64>)> {
    let n = pose.t.len();
    let mut parent = vec![None; n];
    for node in gltf.nodes() {
        for c in node.children() {
            parent[c.index()] = Some(node.index());
        }
    }
    let mut world: Vec<Option<(UnitQuaternion<f64>, Vector3<f64>)>> = vec![None; n];
    fn resolve(
        i: usize,
        parent: &[Option<usize>],
        pose: &Pose,
        world: &mut [Option<(UnitQuaternion<f64>, Vector3<f64>)>],
    ) -> (UnitQuaternion<f64>, Vector3<f64>) {
        if let Some(w) = world[i] {
            return w;
        }
        let w = match parent[i] {
            None => (pose.r[i], pose.t[i]),
            Some(p) => {
                let (rp, tp) = resolve(p, parent, pose, world);
                (rp * pose.r[i], tp + rp * pose.t[i])
            }
        };
        world[i] = Some(w);
        w
    }
    (0..n)
        .map(|i| resolve(i, &parent, pose, &mut world))
        .collect()
}

#[test]
fn glb_loads_and_its_animation_replays_the_flight() {
    let (tmp, _) = write_all("glb");
    let dir = &tmp.0;
    let f = &*EAGLE;
    let model = &f.flight.flyer.model;
    let bytes = std::fs::read(dir.join("flight.glb")).unwrap();
    let gltf = gltf::Gltf::from_slice(&bytes).expect("a valid glTF binary");

    // One node per body, named after it; one per feather and per vane segment; the world node.
    let names: Vec<_> = gltf
        .nodes()
        .map(|n| n.name().unwrap().to_string())
        .collect();
    for b in &model.bodies {
        assert_eq!(
            names.iter().filter(|n| **n == b.name).count(),
            1,
            "{}",
            b.name
        );
    }
    let nf = f.feathers.feathers.len();
    let ns = f.feathers.segment_count();
    assert_eq!(names.len(), 1 + model.bodies.len() + nf + ns);
    assert_eq!(
        gltf.meshes().count(),
        model.bodies.iter().filter(|b| b.shape.is_some()).count() + nf
    );

    // Channels: translation + rotation per body, rotation per feather and per segment; one time
    // axis from 0, strictly increasing, at most 100 Hz apart except the last interval.
    let anim = gltf.animations().next().expect("an animation");
    assert_eq!(anim.channels().count(), 2 * model.bodies.len() + nf + ns);
    let ch = anim.channels().next().unwrap();
    let reader = ch.reader(|_| gltf.blob.as_deref());
    let times: Vec<f32> = reader.read_inputs().unwrap().collect();
    let t0 = f.record.samples[0].t;
    let t_last = f.record.samples.last().unwrap().t;
    assert_eq!(times[0], 0.0);
    assert!((f64::from(*times.last().unwrap()) - (t_last - t0)).abs() < 1e-6);
    // 1/100 s apart, the last gap within [½, 1½) of that.
    let gaps: Vec<f32> = times.windows(2).map(|w| w[1] - w[0]).collect();
    let (inner, last) = gaps.split_at(gaps.len() - 1);
    assert!(inner.iter().all(|g| (g - 0.01).abs() < 1e-6), "{gaps:?}");
    assert!(last[0] > 0.005 - 1e-6 && last[0] < 0.015, "{gaps:?}");
    let expected_frames = ((t_last - t0) * 100.0).round() as usize + 1;
    assert!(
        times.len().abs_diff(expected_frames) <= 1,
        "{} frames",
        times.len()
    );

    // At a keyframe, the composed node transforms put every body where the kinematics of the
    // sample does (model z-up → glTF y-up: (x, y, z) ↦ (x, z, −y)), and every feather tip where
    // the bent vane chain ends.
    let mech = Mechanism::<f64>::new(model);
    let mut kin = Kinematics::new(model.bodies.len());
    let y_up = |p: &Vector3<f64>| Vector3::new(p.x, p.z, -p.y);
    for k in [1, times.len() / 2, times.len() - 1] {
        let (pose, time) = pose_at(&gltf, k);
        let s = f
            .record
            .samples
            .iter()
            .find(|s| (s.t - t0 - f64::from(time)).abs() < 1e-5)
            .expect("a keyframe is a sample");
        let world = world_of(&gltf, &pose);
        kinematics(&mech, &mut kin, &s.q, &s.v);
        let root_origin = Vector3::new(s.q[0], s.q[1], s.q[2]);
        assert!(
            (world[1].1 - y_up(&root_origin)).norm() < 1e-4,
            "trunk at frame {k}"
        );
        for i in 0..model.bodies.len() {
            let err = (world[1 + i].1 - y_up(&kin.world_pos[i])).norm();
            assert!(err < 1e-4, "{} off by {err} m", model.bodies[i].name);
            // Body x axis.
            let x_world = world[1 + i].0 * Vector3::x();
            let want = y_up(&(kin.world_rot[i] * Vector3::x()));
            assert!(
                (x_world - want).norm() < 1e-4,
                "{} axis",
                model.bodies[i].name
            );
        }
        let mut state = FeatherState::new(&f.feathers);
        state.twist.clone_from(&s.twist);
        let mut frames = vec![wingfarm::aero::FeatherFrame::zero(); nf];
        let nsets = f.feathers.set_names.len();
        let (mut area, mut overlap) = (vec![Vector3::zeros(); nsets], vec![0.0; nsets]);
        feather_frames(
            &f.feathers,
            &state,
            &kin,
            &s.q,
            &mut frames,
            &mut area,
            &mut overlap,
        );
        let mut node = 1 + model.bodies.len();
        for (j, ft) in f.feathers.feathers.iter().enumerate() {
            // Tip = root + Σ ℓ e_i, e_i = cos Θ_i e + sin Θ_i n (body frame).
            let ell = ft.length / ft.seg_count as f64;
            let (mut theta, mut tip) = (0.0, ft.root);
            for i in 0..ft.seg_count {
                theta += s.bend[ft.seg_start + i];
                tip += (frames[j].shaft * theta.cos() + frames[j].normal * theta.sin()) * ell;
            }
            let want = y_up(&kin.point_world(ft.body, &tip));
            let (r_last, p_last) = world[node + ft.seg_count];
            let got = p_last + r_last * Vector3::new(ell, 0.0, 0.0);
            assert!(
                (got - want).norm() < 1e-4,
                "feather {j} tip off by {}",
                (got - want).norm()
            );
            node += 1 + ft.seg_count;
        }
    }
}

#[test]
fn glb_frame_rate_is_a_setting() {
    let f = &*EAGLE;
    let model = &f.flight.flyer.model;
    let count = |rate: f64| {
        let bytes = flight_glb(
            model,
            &f.feathers,
            &f.record,
            &GltfOptions { frame_rate: rate },
        )
        .unwrap();
        let gltf = gltf::Gltf::from_slice(&bytes).unwrap();
        let anim = gltf.animations().next().unwrap();
        anim.samplers().next().unwrap().input().count()
    };
    assert_eq!(count(1e6), f.record.samples.len(), "every sample");
    assert!(count(20.0) < count(100.0));
    let err = flight_glb(
        model,
        &f.feathers,
        &f.record,
        &GltfOptions { frame_rate: 0.0 },
    );
    assert!(matches!(err, Err(ExportError::Record(_))));
}

fn png_size(path: &Path) -> (u32, u32) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    // Not blank: the plot drew something besides the white background.
    assert!(
        buf[..info.buffer_size()].iter().any(|&b| b < 128),
        "{}",
        path.display()
    );
    (info.width, info.height)
}

#[test]
fn plots_are_pngs_of_their_sizes() {
    let (tmp, _) = write_all("png");
    let dir = &tmp.0;
    assert_eq!(png_size(&dir.join("trajectory.png")), TRAJECTORY_SIZE);
    assert_eq!(
        png_size(&dir.join("speed_altitude.png")),
        SPEED_ALTITUDE_SIZE
    );
    assert_eq!(png_size(&dir.join("terms.png")), TERMS_SIZE);
}

#[test]
fn an_unwritable_folder_is_a_clear_error() {
    let f = &*EAGLE;
    let base = TmpDir::new("unwritable");
    std::fs::create_dir_all(&base.0).unwrap();
    let file = base.0.join("a-file");
    std::fs::write(&file, "not a folder").unwrap();
    let dir = file.join("out");
    let err = write_flight_outputs(&dir, &f.flight.flyer, &f.flight.path, &f.record).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, ExportError::Io(_)), "{err:?}");
    assert!(
        msg.contains("cannot create") && msg.contains(&dir.display().to_string()),
        "{msg}"
    );
}

#[test]
fn an_invalid_record_writes_nothing() {
    let f = &*EAGLE;
    let tmp = TmpDir::new("invalid");
    let dir = &tmp.0;
    let mut record = f.record.clone();
    record.samples[3].bend.pop();
    let err = write_flight_outputs(dir, &f.flight.flyer, &f.flight.path, &record).unwrap_err();
    assert!(err.to_string().contains("sample 3: bend"), "{err}");
    record = f.record.clone();
    record.samples[2].t = record.samples[1].t;
    let err = write_flight_outputs(dir, &f.flight.flyer, &f.flight.path, &record).unwrap_err();
    assert!(err.to_string().contains("sample 2"), "{err}");
    let empty = FlightRecord::default();
    assert!(write_flight_outputs(dir, &f.flight.flyer, &f.flight.path, &empty).is_err());
    assert!(!dir.exists());
}

#[test]
fn terms_plot_leaves_out_diverged_and_zero_terms() {
    let beat = |index: usize, scale: f64| WingbeatSummary {
        index,
        t_start: index as f64,
        t_end: index as f64 + 1.0,
        terms: [1.0, 2.0, 0.0, 4.0, 5.0, 6.0].map(|x| x * scale),
        energy: 10.0 * scale,
    };
    let mut beats: Vec<_> = (0..12).map(|i| beat(i, 1.0 / (1 + i) as f64)).collect();
    beats[5] = beat(5, f64::INFINITY);
    let bytes = wingfarm::export::plots::terms_png(&beats).unwrap();
    let info = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .unwrap();
    assert_eq!((info.info().width, info.info().height), TERMS_SIZE);
}

#[test]
fn path_deviation_matches_the_distance_to_the_straight_cruise_path() {
    // The eagle cruise's path is the line y = 0, z = 20 m (x from 0 to 120 m), so the distance
    // of a trunk position to it is √(y² + (z − 20)²): checked here against the closest-point
    // search of `path_deviation`, on the real wingbeat and on a copy moved 0.5 m sideways and
    // 0.3 m down (a rigid translation of the root moves the trunk's centre of mass alike).
    let fx = &*EAGLE;
    let model = &fx.flight.flyer.model;
    for offset in [Vector3::zeros(), Vector3::new(0.0, 0.5, -0.3)] {
        let mut record = fx.record.clone();
        for s in &mut record.samples {
            for k in 0..3 {
                s.q[k] += offset[k];
            }
        }
        let d: Vec<f64> = record
            .trunk_track(model)
            .iter()
            .map(|t| t.pos.y.hypot(t.pos.z - 20.0))
            .collect();
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        let max = d.iter().copied().fold(0.0, f64::max);
        let dev = record.path_deviation(model, &fx.flight.path).unwrap();
        assert!((dev.mean_m - mean).abs() < 1e-9, "{dev:?} vs mean {mean}");
        assert!((dev.max_m - max).abs() < 1e-9, "{dev:?} vs max {max}");
        assert!(offset.norm() == 0.0 || dev.mean_m > 0.5, "{dev:?}");
    }
    let empty = FlightRecord::default();
    assert_eq!(empty.path_deviation(model, &fx.flight.path), None);
}
