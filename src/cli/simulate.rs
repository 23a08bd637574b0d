//! `wingfarm simulate SCENE …`: step the f64 reference and write the trajectory as CSV.
//!
//! SCENE is a bird file or a flight scene (recognised by its `bird` key). Forces: gravity,
//! damping, prescribed motion; aerodynamics when the bird has `[aero]` (unless `--no-aero`), with
//! the flight's wind; PD control toward a repeated wingbeat when parameters are given
//! (`--params`, or the flight's `params`), zero joint torques otherwise. A flight scene supplies
//! the time step, integrator and initial state unless the command line overrides them.
//!
//! The output is written to a temporary file beside `--out` and renamed at the end, so a file under
//! the `--out` name is always complete; a failure (including divergence) leaves none.

use std::path::PathBuf;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use wingfarm::export::atomic::AtomicFile;
use wingfarm::export::csv::TrajectoryWriter;
use wingfarm::flight::{MAX_STEPS, RunOptions, Runner, SimulateError, simulate};
use wingfarm::model::Model;
use wingfarm::reference::{Integrator, State, random_state};
use wingfarm::scene::{SimScene, is_flight, load_params};

use super::state_file;
use super::values::{non_negative_seconds, positive_seconds};
use super::{CliError, load_flyer};

/// Time integrator of the reference.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq)]
pub enum IntegratorArg {
    /// Semi-implicit (symplectic) Euler, first order.
    Euler,
    /// The explicit midpoint rule, 2nd order (Rashid 1995's RK2; reference only, not the GPU).
    Rk2,
    /// Classical 4th-order Runge–Kutta.
    Rk4,
}

impl IntegratorArg {
    /// The reference's integrator of this name.
    pub fn integrator(self) -> Integrator {
        match self {
            IntegratorArg::Euler => Integrator::Euler,
            IntegratorArg::Rk2 => Integrator::Rk2,
            IntegratorArg::Rk4 => Integrator::Rk4,
        }
    }
}

/// Arguments of `simulate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Bird file or flight scene (TOML).
    pub scene: PathBuf,
    /// Simulated time, s (≥ 0). The run takes round(duration / dt) steps, at most 10 000 000.
    #[arg(long, value_parser = non_negative_seconds)]
    pub duration: f64,
    /// Time step, s (> 0); required for a bird file, default the flight scene's `dt`.
    #[arg(long, value_parser = positive_seconds)]
    pub dt: Option<f64>,
    /// Integrator [default: the flight scene's, else rk4].
    #[arg(long, value_enum)]
    pub integrator: Option<IntegratorArg>,
    /// Wingbeat parameter file: PD control toward this wingbeat, repeated (default: the flight
    /// scene's `params`; none: zero joint torques).
    #[arg(long, value_name = "U.toml")]
    pub params: Option<PathBuf>,
    /// Switch the aerodynamics off (on by default when the bird has an [aero] section).
    #[arg(long)]
    pub no_aero: bool,
    /// Initial state file (STATE.toml: [base], [joints] in degrees, [joint_velocities] in deg/s);
    /// default: the flight scene's [initial], else the neutral pose at rest.
    #[arg(long, value_name = "STATE.toml", conflicts_with = "random_init")]
    pub init: Option<PathBuf>,
    /// Start from the reference's random state for this seed.
    #[arg(long, value_name = "SEED")]
    pub random_init: Option<u64>,
    /// Output CSV (header names every column; angles in radians; first row = initial state).
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `simulate`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let scene = if is_flight(&args.scene) {
        SimScene::of_flight(super::evaluate::load(&args.scene)?)
    } else {
        SimScene {
            flyer: load_flyer(&args.scene)?,
            flight: None,
        }
    };
    let flyer = &scene.flyer;
    let model = &flyer.model;
    let dt = scene.dt(args.dt).ok_or_else(|| {
        CliError::Input(format!(
            "{}: a bird file needs --dt (a flight scene gives its own)",
            args.scene.display()
        ))
    })?;
    let steps = (args.duration / dt).round();
    if steps > MAX_STEPS as f64 {
        return Err(CliError::Input(format!(
            "--duration {} s / dt {dt} s = {steps:.3e} steps: simulate writes one CSV row per step \
             and takes at most {MAX_STEPS} (a larger --dt, or a shorter run)",
            args.duration
        )));
    }
    let steps = steps as u64;
    let integrator = scene.integrator(args.integrator.map(IntegratorArg::integrator));
    let params = match &args.params {
        Some(p) => {
            if flyer.wingbeat.is_none() {
                return Err(CliError::Input(format!(
                    "{}: the bird {} has no [wingbeat] section: it takes no wingbeat parameters",
                    p.display(),
                    model.name
                )));
            }
            if let Err(e) = std::fs::metadata(p) {
                return Err(CliError::Other(anyhow::anyhow!(
                    "cannot read parameter file {}: {e}",
                    p.display()
                )));
            }
            Some(load_params(p)?)
        }
        None => scene.params(),
    };
    let opts = RunOptions {
        dt,
        integrator,
        aero_held: scene.aero_held(),
        aero: !args.no_aero,
        wind: scene.wind(),
    };
    let mut runner =
        Runner::repeating(flyer, &opts, params.as_ref()).map_err(|e| CliError::Other(e.into()))?;
    let state = initial_state(model, args, &scene)?;
    if let Some(a) = &runner.aero {
        eprintln!(
            "aerodynamics on ({} feathers, {} rigid-surface segments); --no-aero switches them off",
            a.model.feathers.feathers.len(),
            a.model.segments.len()
        );
    }

    let mut file = AtomicFile::create(&args.out)?;
    let ctx = || format!("cannot write {}", args.out.display());
    let mut csv = TrajectoryWriter::new(model, file.writer()).with_context(ctx)?;
    let bar = ProgressBar::new(steps);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} steps ({eta} left)")
            .expect("valid template")
            .progress_chars("=> "),
    );
    let mut rows = 0u64;
    let end = simulate(&mut runner, state, steps, &mut |s| {
        csv.write_state(s.t, &s.q, &s.v)?;
        // The first row is the start state, not a step.
        if rows > 0 {
            bar.inc(1);
        }
        rows += 1;
        Ok::<(), csv::Error>(())
    });
    match end {
        Ok(_) => bar.finish_and_clear(),
        Err(SimulateError::Observer(e)) => {
            bar.abandon();
            return Err(anyhow::Error::from(e).context(ctx()).into());
        }
        Err(e) => {
            bar.abandon();
            return Err(anyhow::anyhow!("{e}; no output written").into());
        }
    }
    csv.finish().with_context(ctx)?;
    file.commit()?;
    eprintln!(
        "wrote {} ({} rows, t = 0 … {} s)",
        args.out.display(),
        steps + 1,
        steps as f64 * dt
    );
    Ok(())
}

/// The state at t = 0: from `--init`, `--random-init`, the flight scene, or the neutral pose at
/// rest.
fn initial_state(model: &Model, args: &Args, scene: &SimScene) -> Result<State, CliError> {
    if let Some(path) = &args.init {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read state file {}", path.display()))?;
        let (q, v) = state_file::parse(path, &text, model)?;
        return Ok(State { t: 0.0, q, v });
    }
    if let Some(seed) = args.random_init {
        return Ok(random_state(model, seed));
    }
    Ok(scene.initial())
}
