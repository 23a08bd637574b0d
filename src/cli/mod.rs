//! Command-line interface: one module per command, clap derive.
//!
//! Exit status: 0 on success; 2 when a scene or state file is invalid (the message is
//! `error: FILE:LINE:COLUMN: KEY: MESSAGE`) or the command line is malformed (clap); 1 on any other
//! failure (I/O, no output written).

mod adapters;
mod analyze;
mod bench;
mod check;
mod db;
mod evaluate;
mod export;
mod flight_outputs;
mod fly;
mod modes;
mod muscles;
mod optimize;
mod params;
mod progress;
mod screen;
mod simulate;
mod state_file;
mod sweep;
mod synth_args;
#[cfg(test)]
pub(crate) mod testing;
mod trim;
mod values;

use std::path::Path;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use wingfarm::model::Model;
use wingfarm::scene::SceneError;

/// Physically simulated bird flight: articulated birds, reference dynamics, exporters.
#[derive(Parser, Debug)]
#[command(name = "wingfarm", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Validate a scene file and summarize the compiled flyer (DOFs, mass, inertia, wingspan, joints).
    Check(check::Args),
    /// Simulate a bird or flight scene with the f64 reference (aerodynamics, prescribed motion, optional wingbeat control) and write the trajectory as CSV.
    Simulate(simulate::Args),
    /// Simulate the first wingbeat of a flight scene and print its objective E and six terms.
    Evaluate(evaluate::Args),
    /// Synthesize a flight along the scene's path, wingbeat after wingbeat (optimize, verify on the f64 reference, accept), writing wingbeats.json, a checkpoint and the flight outputs into DIR.
    Fly(fly::Args),
    /// Optimize the first wingbeat of a flight scene and print its verified result (terms, E, parameters).
    Optimize(optimize::Args),
    /// Print a wingbeat parameter file for a flight scene (`--default`: a starting point).
    Params(params::Args),
    /// Export a scene to another simulator's format.
    #[command(subcommand)]
    Export(export::Format),
    /// List the GPU adapters wgpu can use (name, backend, device type, driver).
    Adapters(adapters::Args),
    /// Joint torques of a flight by inverse dynamics, shared among the bird's muscles (LP), and their Hill activations: muscles.csv, plots and summary.json in DIR.
    Muscles(muscles::Args),
    /// Measure the batch evaluator's throughput (bird-steps/s, wingbeats/s, time split) on a flight scene.
    Bench(bench::Args),
    /// Rank the first wingbeat's candidates with cheaper schemes (time step, integrator) against the scene's own: Spearman's ρ of E, top-k overlap, time ratio.
    Screen(screen::Args),
    /// Find the steady state of a flyer: a steady glide or level flight (equilibrium), or the periodic orbit of a flapper, optionally varying named scene quantities to reach targets.
    Trim(trim::Args),
    /// Stability modes about the trim: Jacobian eigenvalues or Floquet multipliers, named (phugoid, short period, Dutch roll, spiral, roll subsidence) with period, damping ratio and time to half or double.
    Modes(modes::Args),
    /// Report a simulated flight's figures from its trajectory CSV: speed ± oscillation, plunging acceleration, vertical peak-to-peak, pitch rate, lateral drift, roll oscillation period and time to half.
    Analyze(analyze::Args),
    /// Sweep a flight's first wingbeat over axes (parameters, initial state, wind, flyer levels) into an SQLite database; `merge`, `export` and `report` work on the results.
    Sweep(sweep::Args),
    /// Wingbeat databases: `build` one from a spec (entries optimized together on the farm), `info`, `query` the interpolated wingbeat of a situation; `fly --controller DB` flies with one.
    #[command(subcommand)]
    Db(db::Action),
}

/// A [`SceneError`] at byte `offset` of `text` (also used for STATE.toml errors).
pub fn located(file: &Path, text: &str, offset: usize, key: &str, message: String) -> SceneError {
    let (line, column) = line_column(text, offset);
    SceneError {
        file: file.display().to_string(),
        line,
        column,
        key: key.to_string(),
        message,
    }
}

/// 1-based (line, column) of byte `offset` in `text`; the column counts characters.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..text.floor_char_boundary(offset)];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

/// Why a command failed, which decides the exit status.
#[derive(Debug)]
pub enum CliError {
    /// Invalid scene or state file: exit 2, message `FILE:LINE:COLUMN: KEY: MESSAGE`.
    Input(String),
    /// Anything else: exit 1.
    Other(anyhow::Error),
    /// Stopped by Ctrl-C after writing what was done: exit 130.
    Interrupted(String),
}

impl From<SceneError> for CliError {
    fn from(e: SceneError) -> Self {
        CliError::Input(e.to_string())
    }
}

impl From<anyhow::Error> for CliError {
    fn from(e: anyhow::Error) -> Self {
        CliError::Other(e)
    }
}

impl From<std::io::Error> for CliError {
    fn from(e: std::io::Error) -> Self {
        CliError::Other(e.into())
    }
}

/// Writes command output to stdout; a closed pipe (`wingfarm check … | head`) is not an error.
pub fn emit(text: &str) -> Result<(), CliError> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(CliError::Other(
            anyhow::anyhow!("cannot write to stdout: {e}"),
        )),
        _ => Ok(()),
    }
}

/// Loads a bird file with its flight sections; any scene error is an input error (exit 2).
pub fn load_flyer(path: &Path) -> Result<wingfarm::scene::Flyer, CliError> {
    if let Err(e) = std::fs::metadata(path) {
        return Err(CliError::Other(anyhow::anyhow!(
            "cannot read scene {}: {e}",
            path.display()
        )));
    }
    wingfarm::scene::load_flyer(path).map_err(CliError::from)
}

/// Loads and compiles a scene; any scene error is an input error (exit 2).
pub fn load_scene(path: &Path) -> Result<Model, CliError> {
    if let Err(e) = std::fs::metadata(path) {
        return Err(CliError::Other(anyhow::anyhow!(
            "cannot read scene {}: {e}",
            path.display()
        )));
    }
    wingfarm::scene::load(path).map_err(CliError::from)
}

/// Parses the command line, runs the command, maps failures to exit statuses.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Check(a) => check::run(&a),
        Command::Simulate(a) => simulate::run(&a),
        Command::Evaluate(a) => evaluate::run(&a),
        Command::Fly(a) => fly::run(&a),
        Command::Optimize(a) => optimize::run(&a),
        Command::Params(a) => params::run(&a),
        Command::Export(f) => export::run(&f),
        Command::Adapters(a) => adapters::run(&a),
        Command::Bench(a) => bench::run(&a),
        Command::Muscles(a) => muscles::run(&a),
        Command::Screen(a) => screen::run(&a),
        Command::Trim(a) => trim::run(&a),
        Command::Modes(a) => modes::run(&a),
        Command::Analyze(a) => analyze::run(&a),
        Command::Sweep(a) => sweep::run(&a),
        Command::Db(a) => db::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(CliError::Input(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
        Err(CliError::Other(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
        Err(CliError::Interrupted(msg)) => {
            eprintln!("{msg}");
            ExitCode::from(130)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_column_counts_from_one() {
        let t = "a = 1\nbé = 2\n";
        assert_eq!(line_column(t, 0), (1, 1));
        assert_eq!(line_column(t, 6), (2, 1));
        // 'é' is two bytes but one column.
        assert_eq!(line_column(t, 9), (2, 3));
    }

    #[test]
    fn command_line_is_consistent() {
        use clap::CommandFactory;
        Cli::command().debug_assert();
    }
}
