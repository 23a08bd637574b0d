//! Flight scenes (`scenes/flights/*.toml`, documented in `docs/scene-format.md` § "Flight
//! scenes"): a bird file plus what one flight needs — the initial state, the desired path with
//! its speeds, wind and gusts, the time step and integrator, optionally a wingbeat parameter file.
//!
//! Paths in a flight file (`bird`, `params`) are relative to the flight file's folder. Errors in
//! the flight file are located in it; errors in the bird file or the parameter file are located
//! in those files.

use std::collections::BTreeMap;
use std::path::{Path as FsPath, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};
use serde::Deserialize;

use super::SynthSettings;
use super::error::Issue;
use super::locate::{line_col, path_at, span_of_path};
use super::{Flyer, SceneError, load_flyer, load_params};
use crate::aero::WindSpec;
use crate::model::{Actuation, JointKind, Model, Motion};
use crate::objective::Path;
use crate::reference::{Integrator, State};
use crate::wingbeat::WingbeatParams;

/// A flight file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlightFile {
    /// Bird file, relative to the flight file.
    pub bird: String,
    /// Time step, s (> 0).
    pub dt: f64,
    /// `"rk4"` (default) or `"euler"`.
    #[serde(default)]
    pub integrator: IntegratorName,
    /// Aerodynamic forces and feather equilibria evaluated once per step and held over its RK4
    /// stages (default false: evaluated at every stage, as the paper integrates).
    #[serde(default)]
    pub aero_held: bool,
    /// Wingbeat parameter file, relative to the flight file (optional).
    pub params: Option<String>,
    /// Length of the evaluated interval of a flyer without `[wingbeat]` (prescribed kinematics),
    /// s; default: one period of its slowest prescribed motion.
    pub beat_duration: Option<f64>,
    /// The initial state.
    pub initial: InitialSpec,
    /// The desired path.
    pub path: PathSpec,
    /// Wind and gusts; replaces the bird file's `[aero.wind]` when given.
    pub wind: Option<WindSpec>,
    /// Flight synthesis settings (`wingfarm fly`, `wingfarm optimize`); default: all defaults.
    pub optimize: Option<SynthSettings>,
}

/// `integrator = …`.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorName {
    Euler,
    /// The explicit midpoint rule (Rashid 1995's second-order Runge–Kutta); reference only.
    Rk2,
    #[default]
    Rk4,
}

/// `[initial]`: the state at t = 0.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// Position of the root body's origin (the trunk), m, world frame.
    pub position: [f64; 3],
    /// Velocity of the root body's origin, m/s, world frame (default 0).
    pub velocity: Option<[f64; 3]>,
    /// Trunk orientation as roll, pitch, yaw, degrees, R = Rz(yaw)·Ry(pitch)·Rx(roll) (free root
    /// only; default identity). Exclusive with `quat`.
    pub rpy: Option<[f64; 3]>,
    /// Trunk orientation as a quaternion [w, x, y, z], normalised (free root only).
    pub quat: Option<[f64; 4]>,
    /// Trunk angular velocity, deg/s, BODY frame (free root only; default 0).
    pub angular_velocity: Option<[f64; 3]>,
    /// Joint positions by name: degrees (revolute) or m (prismatic); the others stay at 0.
    #[serde(default)]
    pub joints: BTreeMap<String, f64>,
    /// Joint velocities by name: deg/s or m/s (default 0).
    #[serde(default)]
    pub joint_velocities: BTreeMap<String, f64>,
}

/// `[path]`: control points of a natural cubic spline and the desired speed at each.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathSpec {
    /// Control points, m, world frame (≥ 2, consecutive points distinct).
    pub points: Vec<[f64; 3]>,
    /// Desired speed at each point, m/s (≥ 0; as many as points).
    pub speeds: Vec<f64>,
}

/// A compiled flight scene.
#[derive(Clone, Debug)]
pub struct Flight {
    /// The flight file as given.
    pub file: PathBuf,
    /// The bird file (resolved against the flight file's folder).
    pub bird_file: PathBuf,
    pub flyer: Flyer,
    /// Time step, s.
    pub dt: f64,
    pub integrator: Integrator,
    /// Aerodynamics held over each step (`aero_held = true`; [`crate::reference::Scheme`]).
    pub aero_held: bool,
    /// State at t = 0 (model conventions: radians, free root v = [ω_body, v_body]); prescribed
    /// joints are on their motion.
    pub initial: State<f64>,
    /// The desired path p(s), v(s).
    pub path: Path,
    /// Effective wind: the flight's `[wind]`, else the bird's `[aero.wind]`, else still air.
    pub wind: WindSpec,
    /// The parameter file named by `params`, resolved, and its parameters.
    pub params_file: Option<PathBuf>,
    pub params: Option<WingbeatParams>,
    /// `beat_duration`, s, if given.
    pub beat_duration: Option<f64>,
    /// `[optimize]`, validated (defaults where absent).
    pub optimize: SynthSettings,
}

impl Flight {
    /// Length of one evaluated wingbeat of a prescribed-kinematics flyer: `beat_duration`, else
    /// one period 1/f of its slowest periodic prescribed motion, else 1 s.
    pub fn prescribed_beat_duration(&self) -> f64 {
        if let Some(d) = self.beat_duration {
            return d;
        }
        let f_min = self
            .flyer
            .model
            .bodies
            .iter()
            .filter_map(|b| match &b.joint.actuation {
                Actuation::Prescribed(
                    Motion::Sine { frequency, .. } | Motion::HalfSine { frequency, .. },
                ) if *frequency > 0.0 => Some(*frequency),
                _ => None,
            })
            .fold(f64::INFINITY, f64::min);
        if f_min.is_finite() { 1.0 / f_min } else { 1.0 }
    }
}

/// Reads a flight file. Errors name `path` as given (or the bird / params file they are in).
pub fn load_flight(path: &FsPath) -> Result<Flight, SceneError> {
    let source = std::fs::read_to_string(path).map_err(|e| SceneError {
        file: path.display().to_string(),
        line: 0,
        column: 0,
        key: String::new(),
        message: format!("cannot read flight file: {e}"),
    })?;
    load_flight_str(&source, path)
}

/// Parses flight-file text as if read from `path` (which anchors `bird` and `params`).
pub fn load_flight_str(source: &str, path: &FsPath) -> Result<Flight, SceneError> {
    let file_name = path.display().to_string();
    let at = |offset: usize, key: String, message: String| {
        let (line, column) = line_col(source, offset);
        SceneError {
            file: file_name.clone(),
            line,
            column,
            key,
            message,
        }
    };
    let doc = toml_edit::Document::parse(source).map_err(|e| {
        let offset = e.span().map_or(0, |s| s.start);
        at(offset, String::new(), e.message().trim().to_string())
    })?;
    let spec: FlightFile = toml::from_str(source).map_err(|e| {
        let offset = e.span().map_or(0, |s| s.start);
        at(
            offset,
            path_at(&doc, offset),
            e.message().trim().to_string(),
        )
    })?;
    let locate = |issue: Issue| {
        let span = span_of_path(&doc, &issue.path);
        at(span.start, issue.path, issue.message)
    };
    let dir = path.parent().unwrap_or(FsPath::new(""));
    let bird_file = dir.join(&spec.bird);
    if !bird_file.is_file() {
        return Err(locate(Issue::new(
            "bird",
            format!("cannot read bird file {}", bird_file.display()),
        )));
    }
    let flyer = load_flyer(&bird_file)?;
    if !(spec.dt.is_finite() && spec.dt > 0.0 && spec.dt <= 0.1) {
        return Err(locate(Issue::new(
            "dt",
            format!("dt must be in (0, 0.1] s, got {}", spec.dt),
        )));
    }
    if let Some(d) = spec.beat_duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(locate(Issue::new(
                "beat_duration",
                format!("beat_duration must be > 0 s, got {d}"),
            )));
        }
        if flyer.wingbeat.is_some() {
            return Err(locate(Issue::new(
                "beat_duration",
                "beat_duration is for flyers without [wingbeat]; this bird's wingbeat duration \
                 comes from its parameters",
            )));
        }
    }
    let initial = initial_state(&spec.initial, &flyer.model).map_err(locate)?;
    let optimize = spec.optimize.clone().unwrap_or_default();
    optimize
        .validate()
        .map_err(|(key, message)| locate(Issue::new(format!("optimize.{key}"), message)))?;
    let path_spline = desired_path(&spec.path).map_err(locate)?;
    let wind = match &spec.wind {
        Some(w) => {
            check_wind(w, "wind").map_err(locate)?;
            w.clone()
        }
        None => flyer
            .aero
            .as_ref()
            .map(|a| a.wind.clone())
            .unwrap_or_default(),
    };
    let (params_file, params) = match &spec.params {
        None => (None, None),
        Some(p) => {
            if flyer.wingbeat.is_none() {
                return Err(locate(Issue::new(
                    "params",
                    "this bird has no [wingbeat] section (prescribed kinematics): it takes no \
                     wingbeat parameters",
                )));
            }
            let f = dir.join(p);
            if !f.is_file() {
                return Err(locate(Issue::new(
                    "params",
                    format!("cannot read parameter file {}", f.display()),
                )));
            }
            let u = load_params(&f)?;
            (Some(f), Some(u))
        }
    };
    Ok(Flight {
        file: path.to_path_buf(),
        bird_file,
        dt: spec.dt,
        integrator: match spec.integrator {
            IntegratorName::Euler => Integrator::Euler,
            IntegratorName::Rk2 => Integrator::Rk2,
            IntegratorName::Rk4 => Integrator::Rk4,
        },
        aero_held: spec.aero_held,
        initial,
        path: path_spline,
        wind,
        params_file,
        params,
        beat_duration: spec.beat_duration,
        optimize,
        flyer,
    })
}

fn finite_all(path: &str, v: &[f64]) -> Result<(), Issue> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Issue::new(
            path,
            format!("values must be finite, got {v:?}"),
        ))
    }
}

fn check_wind(w: &WindSpec, path: &str) -> Result<(), Issue> {
    finite_all(&format!("{path}.uniform"), &w.uniform)?;
    for (i, g) in w.gusts.iter().enumerate() {
        let one = WindSpec {
            uniform: [0.0; 3],
            gusts: vec![g.clone()],
        };
        one.compile::<f64>().map_err(|e| {
            Issue::new(
                format!("{path}.gusts[{i}]"),
                e.to_string()
                    .replace("invalid wind: ", "")
                    .replace("gust 0: ", ""),
            )
        })?;
    }
    Ok(())
}

fn desired_path(p: &PathSpec) -> Result<Path, Issue> {
    if p.points.len() < 2 {
        return Err(Issue::new(
            "path.points",
            format!("a path needs at least 2 points, got {}", p.points.len()),
        ));
    }
    for (i, x) in p.points.iter().enumerate() {
        finite_all(&format!("path.points[{i}]"), x)?;
        if i > 0 && (Vector3::from(*x) - Vector3::from(p.points[i - 1])).norm() < 1e-9 {
            return Err(Issue::new(
                format!("path.points[{i}]"),
                "consecutive path points must be distinct",
            ));
        }
    }
    if p.speeds.len() != p.points.len() {
        return Err(Issue::new(
            "path.speeds",
            format!(
                "give one speed per point: {} points, {} speeds",
                p.points.len(),
                p.speeds.len()
            ),
        ));
    }
    for (i, &s) in p.speeds.iter().enumerate() {
        if !(s.is_finite() && s >= 0.0) {
            return Err(Issue::new(
                format!("path.speeds[{i}]"),
                format!("speeds must be finite and ≥ 0 m/s, got {s}"),
            ));
        }
    }
    let pts: Vec<Vector3<f64>> = p.points.iter().map(|x| Vector3::from(*x)).collect();
    Path::natural_spline(&pts, &p.speeds).map_err(|e| Issue::new("path", e.to_string()))
}

/// The initial state of `model` from `[initial]` (see [`InitialSpec`]).
fn initial_state(s: &InitialSpec, model: &Model) -> Result<State<f64>, Issue> {
    let mut q = model.neutral_q();
    let mut v = vec![0.0; model.nv];
    let position = Vector3::from(s.position);
    finite_all("initial.position", &s.position)?;
    let velocity = Vector3::from(s.velocity.unwrap_or([0.0; 3]));
    finite_all("initial.velocity", velocity.as_slice())?;
    let root = &model.bodies[0];
    let j = &root.joint;
    match &j.kind {
        JointKind::Free => {
            let rot = match (s.rpy, s.quat) {
                (Some(_), Some(_)) => {
                    return Err(Issue::new(
                        "initial.quat",
                        "give the orientation as either rpy or quat, not both",
                    ));
                }
                (Some(r), None) => {
                    finite_all("initial.rpy", &r)?;
                    let r = r.map(f64::to_radians);
                    UnitQuaternion::from_euler_angles(r[0], r[1], r[2])
                }
                (None, Some(x)) => {
                    finite_all("initial.quat", &x)?;
                    let quat = nalgebra::Quaternion::new(x[0], x[1], x[2], x[3]);
                    if !(quat.norm() > 1e-9 && quat.norm().is_finite()) {
                        return Err(Issue::new("initial.quat", "quat must be non-zero"));
                    }
                    UnitQuaternion::from_quaternion(quat)
                }
                (None, None) => UnitQuaternion::identity(),
            };
            // The free root's parent is the world; its origin placement is part of its pose.
            let qi = j.q_index;
            q[qi..qi + 3].copy_from_slice(position.as_slice());
            q[qi + 3..qi + 7].copy_from_slice(&[rot.w, rot.i, rot.j, rot.k]);
            let w = s.angular_velocity.unwrap_or([0.0; 3]);
            finite_all("initial.angular_velocity", &w)?;
            let vi = j.v_index;
            for k in 0..3 {
                v[vi + k] = w[k].to_radians();
            }
            let vb = rot.inverse() * velocity;
            v[vi + 3..vi + 6].copy_from_slice(vb.as_slice());
        }
        JointKind::Planar { axes } => {
            for (key, given) in [
                ("rpy", s.rpy.is_some()),
                ("quat", s.quat.is_some()),
                ("angular_velocity", s.angular_velocity.is_some()),
            ] {
                if given {
                    return Err(Issue::new(
                        format!("initial.{key}"),
                        format!(
                            "the root joint `{}` is planar: the trunk cannot rotate",
                            j.name
                        ),
                    ));
                }
            }
            let rot = root.origin_rot;
            let a = [rot * axes[0], rot * axes[1]];
            let rel = position - root.origin_pos;
            for (key, x) in [("position", rel), ("velocity", velocity)] {
                let s0 = a[0].dot(&x);
                let s1 = a[1].dot(&x);
                let off = (x - a[0] * s0 - a[1] * s1).norm();
                if off > 1e-9 * (1.0 + x.norm()) {
                    return Err(Issue::new(
                        format!("initial.{key}"),
                        format!(
                            "the root joint `{}` is planar: {key} must lie in its plane (off by {off:.3e} m)",
                            j.name
                        ),
                    ));
                }
                let (qs, vs) = (j.q_index, j.v_index);
                if key == "position" {
                    q[qs] = s0;
                    q[qs + 1] = s1;
                } else {
                    v[vs] = s0;
                    v[vs + 1] = s1;
                }
            }
        }
        _ => {
            return Err(Issue::new(
                "initial",
                format!(
                    "the root joint `{}` is {}: a flight needs a free or planar root",
                    j.name,
                    j.kind.type_name()
                ),
            ));
        }
    }
    for (table, values, is_pos) in [
        ("joints", &s.joints, true),
        ("joint_velocities", &s.joint_velocities, false),
    ] {
        for (name, &x) in values {
            let path = format!("initial.{table}.{name}");
            let b = model
                .bodies
                .iter()
                .find(|b| b.joint.name == *name)
                .ok_or_else(|| {
                    let known: Vec<&str> = model
                        .bodies
                        .iter()
                        .filter(|b| b.joint.kind.nv() == 1)
                        .map(|b| b.joint.name.as_str())
                        .collect();
                    Issue::new(
                        &path,
                        format!("unknown joint `{name}` (known: {})", known.join(", ")),
                    )
                })?;
            let scale = match b.joint.kind {
                JointKind::Revolute { .. } => std::f64::consts::PI / 180.0,
                JointKind::Prismatic { .. } => 1.0,
                _ => {
                    return Err(Issue::new(
                        &path,
                        format!("`{name}` is not a 1-DOF joint: set the root in [initial]"),
                    ));
                }
            };
            if matches!(b.joint.actuation, Actuation::Prescribed(_)) {
                return Err(Issue::new(
                    &path,
                    format!("joint `{name}` is prescribed: its state follows its motion"),
                ));
            }
            if !x.is_finite() {
                return Err(Issue::new(&path, format!("must be finite, got {x}")));
            }
            if is_pos {
                q[b.joint.q_index] = x * scale;
            } else {
                v[b.joint.v_index] = x * scale;
            }
        }
    }
    let mut state = State { t: 0.0, q, v };
    let mech = crate::reference::Mechanism::<f64>::new(model);
    crate::reference::integrate::set_prescribed(&mech, 0.0, &mut state.q, &mut state.v, None);
    Ok(state)
}
