//! `wingfarm trim SCENE|FLIGHT [--vary NAME[=START] …] [--target T …] [--json]`: the steady
//! state of a flyer on the f64 reference ([`wingfarm::analysis::trim`]).
//!
//! A flight scene gives the guess (its initial state), the time step, integrator and wind; a
//! flyer file is trimmed from level flight at `--speed` (default: the speed at which its rigid
//! surfaces carry its weight at c_l = 0.5), with `--dt` (default 1 ms) for a periodic orbit.
//! A trim that does not converge prints its last residual and exits 1: no non-trim is printed.

use std::path::PathBuf;

use nalgebra::UnitQuaternion;
use serde_json::json;
use wingfarm::aero::AeroForces;
use wingfarm::analysis::{
    NewtonSettings, Quantity, Target, Trim, TrimError, TrimKind, TrimProblem, trim,
};
use wingfarm::flight::RunOptions;
use wingfarm::model::JointKind;
use wingfarm::reference::{Integrator, State};

use super::{CliError, emit, load_flyer};
use wingfarm::scene::is_flight;

/// What `trim` and `modes` share: the scene, the guess, the varied quantities and targets.
#[derive(clap::Args, Debug)]
pub struct TrimArgs {
    /// Flyer file or flight scene (TOML).
    pub scene: PathBuf,
    /// A scene quantity to vary, NAME or NAME=START (file units): motion.JOINTS.offset,
    /// motion.JOINTS.amplitude (JOINTS may use * and ?), frequency, surface.INDEX.incidence.
    /// Each needs a --target.
    #[arg(long, value_name = "NAME[=START]")]
    pub vary: Vec<String>,
    /// What the varied quantities must reach: level, climb=M_PER_S, speed=M_PER_S (one per --vary).
    #[arg(long, value_name = "TARGET")]
    pub target: Vec<String>,
    /// Speed of the level-flight guess of a flyer file, m/s (a flight scene starts from its
    /// initial state).
    #[arg(long, value_name = "M_PER_S")]
    pub speed: Option<f64>,
    /// Time step of a flyer file's periodic orbit, s [default: 0.001; a flight scene: its dt].
    #[arg(long, value_name = "S")]
    pub dt: Option<f64>,
    /// Integrator of a periodic orbit [default: the flight scene's, else rk4].
    #[arg(long, value_enum)]
    pub integrator: Option<super::simulate::IntegratorArg>,
    /// Newton tolerance on the residual's largest entry (m/s², rad/s² at an equilibrium; m/s,
    /// rad over an orbit).
    #[arg(long, default_value_t = 1e-9)]
    pub tolerance: f64,
    /// Most Newton iterations.
    #[arg(long, default_value_t = 40)]
    pub max_iterations: usize,
}

/// Arguments of `trim`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub trim: TrimArgs,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

fn input(msg: String) -> CliError {
    CliError::Input(msg)
}

/// Builds the problem from the command line and solves it.
pub fn solve(args: &TrimArgs) -> Result<Trim, CliError> {
    if !(args.tolerance.is_finite() && args.tolerance > 0.0) {
        return Err(input(format!(
            "--tolerance must be > 0, got {}",
            args.tolerance
        )));
    }
    let (flyer, opts, guess) = if is_flight(&args.scene) {
        let f = super::evaluate::load(&args.scene)?;
        let mut opts = RunOptions::of_flight(&f);
        if let Some(dt) = args.dt {
            opts.dt = dt;
        }
        (f.flyer.clone(), opts, f.initial.clone())
    } else {
        let flyer = load_flyer(&args.scene)?;
        let opts = RunOptions {
            dt: args.dt.unwrap_or(1e-3),
            integrator: Integrator::Rk4,
            aero_held: false,
            aero: true,
            wind: flyer
                .aero
                .as_ref()
                .map(|a| a.wind.clone())
                .unwrap_or_default(),
        };
        let speed = match args.speed {
            Some(v) => v,
            None => carrying_speed(&flyer)?,
        };
        let guess = level_guess(&flyer.model, speed);
        (flyer, opts, guess)
    };
    let mut opts = opts;
    if let Some(a) = args.integrator {
        opts.integrator = a.integrator();
    }
    if !(opts.dt.is_finite() && opts.dt > 0.0) {
        return Err(input(format!("--dt must be > 0, got {}", opts.dt)));
    }
    if let Some(v) = args.speed
        && !(v.is_finite() && v > 0.0)
    {
        return Err(input(format!("--speed must be > 0, got {v}")));
    }
    let mut vary = Vec::new();
    for v in &args.vary {
        let (name, start) = match v.split_once('=') {
            Some((n, s)) => (n, Some(s)),
            None => (v.as_str(), None),
        };
        let q = Quantity::parse(name, &flyer).map_err(|e| input(format!("--vary {e}")))?;
        let start = match start {
            Some(s) => s
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| input(format!("--vary {v}: {s:?} is not a finite number")))?,
            None => q.get(&flyer),
        };
        vary.push((q, start));
    }
    let targets = args
        .target
        .iter()
        .map(|t| Target::parse(t).map_err(|e| input(format!("--target {e}"))))
        .collect::<Result<Vec<_>, _>>()?;
    if targets.len() != vary.len() {
        return Err(input(format!(
            "{} --vary need as many --target, got {}",
            vary.len(),
            targets.len()
        )));
    }
    let problem = TrimProblem {
        flyer,
        opts,
        guess,
        vary,
        targets,
        newton: NewtonSettings {
            tolerance: args.tolerance,
            max_iterations: args.max_iterations,
            ..NewtonSettings::default()
        },
    };
    trim(&problem).map_err(|e| match e {
        TrimError::Flight(e) => CliError::Other(e.into()),
        e => CliError::Other(anyhow::anyhow!("{}: {e}", args.scene.display())),
    })
}

/// √(2 m g / (ρ S c_l)) at c_l = 0.5, S the rigid surfaces' area.
fn carrying_speed(flyer: &wingfarm::scene::Flyer) -> Result<f64, CliError> {
    let model = &flyer.model;
    let area: f64 = match &flyer.aero {
        Some(spec) => AeroForces::<f64>::new(model, spec)
            .map_err(|e| CliError::Other(e.into()))?
            .model
            .segments
            .iter()
            .map(|s| s.area)
            .sum(),
        None => 0.0,
    };
    if area <= 0.0 {
        return Err(CliError::Other(anyhow::anyhow!(
            "{} has no rigid aerodynamic surfaces: give --speed for the guess",
            model.name
        )));
    }
    let g = model.gravity.norm();
    Ok((2.0 * model.total_mass() * g / (model.air_density * area * 0.5)).sqrt())
}

/// Level flight along +x at `speed`, identity attitude, joints at their neutral pose.
fn level_guess(model: &wingfarm::model::Model, speed: f64) -> State<f64> {
    let mut s = State {
        t: 0.0,
        q: model.neutral_q(),
        v: vec![0.0; model.nv],
    };
    match model.bodies[0].joint.kind {
        JointKind::Free => {
            let r = UnitQuaternion::<f64>::identity().into_inner();
            s.q[3..7].copy_from_slice(&[r.w, r.i, r.j, r.k]);
            s.v[3] = speed;
        }
        JointKind::Planar { .. } => s.v[0] = speed,
        _ => {}
    }
    s
}

/// The trim as JSON (also the `trim` member of `modes --json`).
pub fn trim_json(t: &Trim) -> serde_json::Value {
    let state: serde_json::Map<String, serde_json::Value> = t
        .coords
        .names
        .iter()
        .zip(t.x.iter())
        .map(|(n, x)| (n.clone(), json!(x)))
        .collect();
    json!({
        "orbit": t.kind,
        "residual": t.residual,
        "iterations": t.iterations,
        "flight": t.summary,
        "state": state,
        "varied": t.varied.iter().map(|(n, v, u)| json!({"name": n, "value": v, "unit": u})).collect::<Vec<_>>(),
        "targets": t.targets.iter().map(|x| x.describe()).collect::<Vec<_>>(),
    })
}

/// The trim as text lines.
pub fn trim_text(t: &Trim) -> String {
    let s = &t.summary;
    let mut out = String::new();
    let kind = match t.kind {
        TrimKind::Equilibrium => "steady flight (equilibrium)".to_string(),
        TrimKind::Periodic { period, steps, dt } => {
            format!("periodic orbit, period {period} s ({steps} steps of {dt} s)")
        }
    };
    out += &format!(
        "trim: {kind}; residual {:.3e} after {} Newton iterations\n",
        t.residual, t.iterations
    );
    out += &format!(
        "speed {:.4} m/s ({:.4} … {:.4}), climb rate {:.4} m/s, flight path {:.4}°, pitch (nose up) {:.4}°, \
         roll {:.4}°, alpha {:.4}°, sideslip {:.4}°\n",
        s.speed,
        s.speed_range[0],
        s.speed_range[1],
        s.climb_rate,
        s.flight_path_deg,
        s.pitch_up_deg,
        s.roll_deg,
        s.alpha_deg,
        s.sideslip_deg
    );
    for (n, v, u) in &t.varied {
        out += &format!("varied {n} = {v:.6} {u}\n");
    }
    out += "state at t0:";
    for (n, x) in t.coords.names.iter().zip(t.x.iter()) {
        out += &format!(" {n}={x:.6}");
    }
    out += "\n";
    out
}

/// Runs `trim`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let t = solve(&args.trim)?;
    if args.json {
        let text = serde_json::to_string_pretty(&json!({ "trim": trim_json(&t) }))
            .map_err(|e| CliError::Other(e.into()))?;
        emit(&(text + "\n"))
    } else {
        emit(&trim_text(&t))
    }
}
