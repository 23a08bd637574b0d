//! `wingfarm muscles FLIGHT [--duration T] --out DIR [--json]`: the flight's joint torques by
//! inverse dynamics, shared among the bird's muscles (`[muscles]`) by linear programming, and the
//! Hill model's activations (`docs/muscles.md`). Writes `muscles.csv`, `torques.png`,
//! `forces.png`, `activations.png` and `summary.json` into DIR; `--json` also prints the summary.

use std::path::PathBuf;

use wingfarm::export::muscles::write_muscle_outputs;
use wingfarm::muscles::{MuscleError, analyse_flight};

use super::values::positive_seconds;
use super::{CliError, emit};

/// Arguments of `muscles`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Flight scene (TOML) whose bird file has a [muscles] section.
    pub flight: PathBuf,
    /// Simulated time, s (> 0) [default: two periods of the prescribed motion].
    #[arg(long, value_parser = positive_seconds)]
    pub duration: Option<f64>,
    /// Output folder (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Print the JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `muscles`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let flight = super::evaluate::load(&args.flight)?;
    let duration = args
        .duration
        .unwrap_or(2.0 * flight.prescribed_beat_duration());
    let analysis = analyse_flight(&flight, duration).map_err(|e| match e {
        MuscleError::NoMuscles(_) => CliError::Input(format!(
            "{}: {e}: nothing to analyse (docs/muscles.md describes the section)",
            flight.bird_file.display()
        )),
        other => CliError::Other(other.into()),
    })?;
    let summary = analysis.summary();
    let written = write_muscle_outputs(&analysis, &summary, &args.out)
        .map_err(|e| CliError::Other(e.into()))?;
    if args.json {
        let text = serde_json::to_string_pretty(&summary).map_err(|e| CliError::Other(e.into()))?;
        emit(&format!("{text}\n"))?;
    }
    eprintln!(
        "{} samples, t = {} … {} s; infeasible samples: {:.1} %; largest |tau - R F| = {:.3e} N m \
         ({} at t = {} s)",
        summary.samples,
        summary.t_start,
        summary.t_end,
        100.0 * summary.infeasible_fraction,
        summary.max_residual,
        if summary.max_residual_dof.is_empty() {
            "-"
        } else {
            &summary.max_residual_dof
        },
        summary.max_residual_time
    );
    for p in written {
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}
