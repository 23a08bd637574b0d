//! `wingfarm screen FLIGHT [--scheme INTEGRATOR:DT]... [--candidates N] [--spread S] [--seed S]
//! [--top K] [--backend auto|gpu|cpu] [--adapter A] [--json]`: does a cheaper scheme rank the
//! flight's first-wingbeat candidates as the flight's own scheme does (issue 12 item 2)?
//!
//! Candidates are drawn as `bench` draws them: the scene's starting parameters with every value
//! perturbed uniformly by ±`spread` (clamped to [0, 1]). They are scored with the scene's scheme
//! and with each `--scheme`; per scheme the report gives Spearman's ρ of E, the overlap of the best
//! `top`, the reference rank of the cheaper scheme's best, the candidates ok, and the wall time of
//! the batch against the reference's (kernels are built before the timed batches).

use std::path::PathBuf;

use anyhow::anyhow;
use serde::Serialize;
use wingfarm::farm::screen::{Agreement, SchemeRun, prepare_scheme, run_scheme};
use wingfarm::farm::{BackendChoice, BeatSetup};
use wingfarm::flight::{RunOptions, default_params};
use wingfarm::reference::Scheme;

use super::{CliError, emit};

/// Arguments of `screen`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Flight scene whose first wingbeat's candidates are ranked.
    pub flight: PathBuf,
    /// A cheaper scheme, `INTEGRATOR:DT` (euler, rk4; rk2 on the CPU backend only; DT in s);
    /// repeatable. Default: rk4 at twice the scene's Δt and euler at half of it.
    #[arg(long = "scheme")]
    pub schemes: Vec<Scheme>,
    /// Candidates scored by every scheme.
    #[arg(long, default_value_t = 1000)]
    pub candidates: usize,
    /// Half-width of the uniform perturbation of the starting parameters.
    #[arg(long, default_value_t = 0.1)]
    pub spread: f64,
    /// Seed of the candidates.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// k of the top-k overlap.
    #[arg(long, default_value_t = 16)]
    pub top: usize,
    /// Backend: gpu (an adapter is required), cpu (rayon over the f64 reference), auto.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    /// Adapter index or part of its name (`wingfarm adapters` lists them).
    #[arg(long)]
    pub adapter: Option<String>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

/// One scheme's line of the report.
#[derive(Debug, Serialize)]
struct Line {
    /// `INTEGRATOR:DT`.
    scheme: String,
    ok: usize,
    bird_steps: usize,
    /// Wall time of the batch, s.
    seconds: f64,
    /// This batch's time over the reference's.
    time_ratio: f64,
    /// Lowest E (JSON null: no candidate ended ok).
    best_energy: f64,
    /// Against the reference; null for the reference itself (and ρ null where it is undefined:
    /// no spread of E, e.g. every candidate diverged).
    spearman: Option<f64>,
    top_overlap: Option<usize>,
    best_reference_rank: Option<usize>,
    /// ρ ≥ 0.98 and ≥ 3/4 of the top shared.
    screens: Option<bool>,
}

#[derive(Debug, Serialize)]
struct Report {
    flight: String,
    backend: String,
    candidates: usize,
    spread: f64,
    seed: u64,
    top: usize,
    /// The scene's own scheme first, then each `--scheme`.
    schemes: Vec<Line>,
}

/// `run`'s line; `against`: the reference's run and k, `None` for the reference itself.
fn line(run: &SchemeRun, reference: &SchemeRun, against: Option<usize>) -> Line {
    let agree = against.map(|top| Agreement::of(&reference.energy, &run.energy, top));
    Line {
        scheme: run.scheme.to_string(),
        ok: run.ok,
        bird_steps: run.bird_steps,
        seconds: run.seconds,
        time_ratio: run.seconds / reference.seconds,
        best_energy: run.energy.iter().copied().fold(f64::INFINITY, f64::min),
        spearman: agree.as_ref().map(|a| a.spearman),
        top_overlap: agree.as_ref().map(|a| a.overlap),
        best_reference_rank: agree.as_ref().and_then(|a| a.best_rank),
        screens: agree.as_ref().map(|a| a.screens()),
    }
}

/// Runs `screen`.
pub fn run(args: &Args) -> Result<(), CliError> {
    // A malformed command line (exit 2), as clap's own refusals.
    if args.candidates < 2 {
        return Err(CliError::Input("--candidates: at least 2 to rank".into()));
    }
    if args.top == 0 || args.top > args.candidates {
        return Err(CliError::Input(format!(
            "--top: between 1 and --candidates ({})",
            args.candidates
        )));
    }
    if !(args.spread.is_finite() && args.spread >= 0.0) {
        return Err(CliError::Input("--spread: a half-width ≥ 0".into()));
    }
    let flight = super::evaluate::load(&args.flight)?;
    if flight.flyer.wingbeat.is_none() {
        return Err(anyhow!(
            "{}: the bird has no [wingbeat] section, so there are no candidate wingbeats to rank",
            args.flight.display()
        )
        .into());
    }
    let opts = RunOptions::of_flight(&flight);
    let own = opts.scheme();
    let schemes = if args.schemes.is_empty() {
        vec![
            Scheme {
                dt: 2.0 * own.dt,
                ..own
            },
            Scheme {
                integrator: wingfarm::reference::Integrator::Euler,
                dt: own.dt / 2.0,
                aero_held: false,
            },
            Scheme {
                aero_held: true,
                ..own
            },
        ]
    } else {
        args.schemes.clone()
    };
    let mut ev = super::synth_args::evaluator_for(args.backend, args.adapter.as_deref())?;
    let setup = BeatSetup::first_of_flight(&flight, &opts);
    let start = flight
        .params
        .unwrap_or_else(|| default_params(&flight.flyer));
    let params = super::bench::population(&start, args.candidates, args.spread, args.seed);
    let mut runs = Vec::new();
    for scheme in std::iter::once(own).chain(schemes) {
        // Kernels for this time step (GPU) outside the timed batch.
        prepare_scheme(&mut ev, &setup, scheme, &params).map_err(|e| CliError::Other(e.into()))?;
        eprintln!("screen: {} candidates with {scheme}", params.len());
        runs.push(
            run_scheme(&mut ev, &setup, scheme, &params).map_err(|e| CliError::Other(e.into()))?,
        );
    }
    let report = Report {
        flight: args.flight.display().to_string(),
        backend: ev.describe(),
        candidates: args.candidates,
        spread: args.spread,
        seed: args.seed,
        top: args.top,
        schemes: runs
            .iter()
            .enumerate()
            .map(|(i, r)| line(r, &runs[0], (i > 0).then_some(args.top)))
            .collect(),
    };
    if args.json {
        let json = serde_json::to_string_pretty(&report).map_err(|e| CliError::Other(e.into()))?;
        return emit(&format!("{json}\n"));
    }
    let mut o = format!(
        "flight {}\nbackend {}\n{} candidates (±{} around the start, seed {}), top {}\n\n",
        report.flight, report.backend, report.candidates, report.spread, report.seed, report.top
    );
    o.push_str(
        "scheme               ok   best E   spearman  top overlap  best's rank  time ratio  screens\n",
    );
    for l in &report.schemes {
        let or_dash = |v: Option<String>| v.unwrap_or_else(|| "—".into());
        o.push_str(&format!(
            "{:<17} {:>5} {:>8.2} {:>10} {:>12} {:>12} {:>11.3} {:>8}\n",
            l.scheme,
            l.ok,
            l.best_energy,
            or_dash(l.spearman.map(|r| format!("{r:.4}"))),
            or_dash(l.top_overlap.map(|k| format!("{k}/{}", report.top))),
            or_dash(l.best_reference_rank.map(|r| r.to_string())),
            l.time_ratio,
            or_dash(l.screens.map(|s| if s { "yes" } else { "no" }.to_string())),
        ));
    }
    emit(&o)
}
