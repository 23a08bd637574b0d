//! The arguments `fly` and `optimize` share: the flight, overrides of its `[optimize]` table, and
//! the scoring backend.

use std::path::PathBuf;
use std::sync::Once;
use std::sync::atomic::{AtomicBool, Ordering};

use wingfarm::farm::{BackendChoice, BatchEvaluator};
use wingfarm::optimize::Method;
use wingfarm::reference::Scheme;
use wingfarm::scene::Flight;
use wingfarm::synth::SynthSettings;

use super::CliError;

#[derive(clap::Args, Debug)]
pub struct SynthArgs {
    /// Flight scene (TOML, `scenes/flights/`); its `[optimize]` table holds the settings.
    pub flight: PathBuf,
    /// Run seed (overrides `optimize.seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Optimizer (overrides `optimize.method`).
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// Population size of the population method (overrides `optimize.population.population`).
    #[arg(long, value_name = "N")]
    pub population: Option<usize>,
    /// Evaluations per wingbeat optimization: `optimize.population.max_evaluations` (population
    /// method) or `optimize.paper.iterations` (paper method).
    #[arg(long, value_name = "N")]
    pub budget: Option<usize>,
    /// Score candidates with this cheaper scheme, `INTEGRATOR:DT` (e.g. rk4:0.002; overrides
    /// `optimize.screen`); winners are verified at the scene's own. `wingfarm screen` measures
    /// whether a scheme ranks candidates as the scene's does.
    #[arg(long, value_name = "INTEGRATOR:DT")]
    pub screen: Option<Scheme>,
    /// Where candidate wingbeats are scored: `auto` takes the GPU when there is one, else the CPU.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: BackendChoice,
    /// GPU adapter (index or part of the name, see `wingfarm adapters`).
    #[arg(long)]
    pub adapter: Option<String>,
}

/// `--method`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum MethodArg {
    Population,
    Paper,
}

impl SynthArgs {
    /// `settings` with the command line's overrides applied, validated again (an override out of
    /// range is an input error naming the flag).
    pub fn apply(&self, settings: &SynthSettings) -> Result<SynthSettings, CliError> {
        let mut s = settings.clone();
        if let Some(seed) = self.seed {
            s.seed = seed;
        }
        if let Some(m) = self.method {
            s.method = match m {
                MethodArg::Population => Method::Population,
                MethodArg::Paper => Method::Paper,
            };
        }
        if let Some(n) = self.population {
            s.population.population = n;
        }
        if let Some(scheme) = self.screen {
            s.screen = Some(scheme);
        }
        if let Some(n) = self.budget {
            match s.method {
                Method::Population => s.population.max_evaluations = n,
                Method::Paper => s.paper.iterations = n,
            }
        }
        s.validate().map_err(|(key, message)| {
            CliError::Input(format!(
                "command line: optimize.{key} (from --seed/--method/--population/--budget): {message}"
            ))
        })?;
        Ok(s)
    }

    /// The flight scene.
    pub fn load(&self) -> Result<Flight, CliError> {
        let flight = super::evaluate::load(&self.flight)?;
        if flight.flyer.wingbeat.is_none() {
            return Err(CliError::Input(format!(
                "{}: the bird {} has no [wingbeat] section (prescribed kinematics): there are no \
                 wingbeat parameters to optimize",
                self.flight.display(),
                flight.bird_file.display()
            )));
        }
        Ok(flight)
    }

    /// The evaluator asked for; the `auto` fallback notice goes to stderr.
    pub fn evaluator(&self) -> Result<BatchEvaluator, CliError> {
        evaluator_for(self.backend, self.adapter.as_deref())
    }
}

/// The evaluator of `--backend` and `--adapter`; the `auto` fallback notice goes to stderr.
pub fn evaluator_for(
    backend: BackendChoice,
    adapter: Option<&str>,
) -> Result<BatchEvaluator, CliError> {
    let e = BatchEvaluator::new(backend, adapter).map_err(|e| CliError::Other(e.into()))?;
    if let Some(n) = &e.notice {
        eprintln!("note: {n}");
    }
    Ok(e)
}

/// The flag Ctrl-C raises (the current optimization stops, finished wingbeats are kept); a second
/// Ctrl-C exits at once with status 130.
pub fn interrupt_flag() -> &'static AtomicBool {
    interrupt_flag_for("the current generation")
}

/// [`interrupt_flag`] whose message says the run stops after `what` (e.g. "the current batch").
pub fn interrupt_flag_for(what: &'static str) -> &'static AtomicBool {
    static STOP: AtomicBool = AtomicBool::new(false);
    static INSTALL: Once = Once::new();
    INSTALL.call_once(|| {
        let installed = ctrlc::set_handler(move || {
            if STOP.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
            eprintln!("\ninterrupt: stopping after {what} (Ctrl-C again to quit now)");
        });
        if let Err(e) = installed {
            eprintln!("note: Ctrl-C will not stop the run cleanly: {e}");
        }
    });
    &STOP
}
