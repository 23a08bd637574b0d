//! `wingfarm simulate SCENE …`: step the f64 reference under zero joint torques (damping acts,
//! prescribed joints follow their motion) and write the trajectory as CSV.
//!
//! The output is written to a temporary file beside `--out` and renamed at the end, so a file under
//! the `--out` name is always complete; a failure (including divergence) leaves none.

use std::path::PathBuf;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use wingfarm::export::csv::TrajectoryWriter;
use wingfarm::model::Model;
use wingfarm::reference::integrate::set_prescribed;
use wingfarm::reference::{Integrator, Simulator, State, random_state};

use super::output::AtomicFile;
use super::state_file;
use super::{CliError, load_scene};

/// Time integrator of the reference.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq)]
pub enum IntegratorArg {
    /// Semi-implicit (symplectic) Euler, first order.
    Euler,
    /// Classical 4th-order Runge–Kutta.
    Rk4,
}

/// Arguments of `simulate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// Simulated time, s (≥ 0). The run takes round(duration / dt) steps.
    #[arg(long, value_parser = non_negative_seconds)]
    pub duration: f64,
    /// Time step, s (> 0).
    #[arg(long, value_parser = positive_seconds)]
    pub dt: f64,
    /// Integrator.
    #[arg(long, value_enum, default_value_t = IntegratorArg::Rk4)]
    pub integrator: IntegratorArg,
    /// Initial state file (STATE.toml: [base], [joints] in degrees, [joint_velocities] in deg/s).
    #[arg(long, value_name = "STATE.toml", conflicts_with = "random_init")]
    pub init: Option<PathBuf>,
    /// Start from the reference's random state for this seed.
    #[arg(long, value_name = "SEED")]
    pub random_init: Option<u64>,
    /// Output CSV (header names every column; angles in radians; first row = initial state).
    #[arg(long)]
    pub out: PathBuf,
}

fn seconds(s: &str) -> Result<f64, String> {
    let x: f64 = s.parse().map_err(|e| format!("not a number: {e}"))?;
    if !x.is_finite() {
        return Err("must be finite".into());
    }
    Ok(x)
}

fn positive_seconds(s: &str) -> Result<f64, String> {
    let x = seconds(s)?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(format!("must be > 0 s, got {x}"))
    }
}

fn non_negative_seconds(s: &str) -> Result<f64, String> {
    let x = seconds(s)?;
    if x >= 0.0 {
        Ok(x)
    } else {
        Err(format!("must be ≥ 0 s, got {x}"))
    }
}

/// Runs `simulate`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let model = load_scene(&args.scene)?;
    let integrator = match args.integrator {
        IntegratorArg::Euler => Integrator::Euler,
        IntegratorArg::Rk4 => Integrator::Rk4,
    };
    let mut sim = Simulator::new(&model, integrator, args.dt);
    let mut state = initial_state(&model, args)?;
    // Prescribed joints start on their motion, as the simulator keeps them.
    set_prescribed(&sim.mech, state.t, &mut state.q, &mut state.v, None);
    let steps = (args.duration / args.dt).round() as u64;

    let mut file = AtomicFile::create(&args.out)?;
    let mut csv = TrajectoryWriter::new(&model, file.writer())
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    csv.write_state(state.t, &state.q, &state.v)
        .with_context(|| format!("cannot write {}", args.out.display()))?;

    let bar = ProgressBar::new(steps);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} steps ({eta} left)")
            .expect("valid template")
            .progress_chars("=> "),
    );
    for k in 0..steps {
        sim.step(&mut state);
        if !state.is_finite() {
            bar.abandon();
            return Err(anyhow::anyhow!(
                "the state diverged (non-finite) at step {} (t = {} s); no output written",
                k + 1,
                state.t
            )
            .into());
        }
        csv.write_state(state.t, &state.q, &state.v)
            .with_context(|| format!("cannot write {}", args.out.display()))?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    csv.finish()
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    file.commit()?;
    eprintln!(
        "wrote {} ({} rows, t = 0 … {} s)",
        args.out.display(),
        steps + 1,
        steps as f64 * args.dt
    );
    Ok(())
}

/// The state at t = 0: from `--init`, `--random-init`, or the neutral pose at rest.
fn initial_state(model: &Model, args: &Args) -> Result<State, CliError> {
    if let Some(path) = &args.init {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read state file {}", path.display()))?;
        let (q, v) = state_file::parse(path, &text, model)?;
        return Ok(State { t: 0.0, q, v });
    }
    if let Some(seed) = args.random_init {
        return Ok(random_state(model, seed));
    }
    Ok(State {
        t: 0.0,
        q: model.neutral_q(),
        v: vec![0.0; model.nv],
    })
}
