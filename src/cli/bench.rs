//! `wingfarm bench --backend gpu|cpu [--adapter A] [--kernel invocations|lanes] --scene FLIGHT
//! --population 1,64,1024 [--scheme INTEGRATOR:DT[:held]] [--json]`: throughput of the batch
//! evaluator on a flight scene's first wingbeat, at the scene's scheme or the one given.
//!
//! Candidates are the scene's starting parameters (its params file, else the default) with every
//! value perturbed uniformly by ±`spread` (what an optimizer's population looks like). A bird-step
//! is one simulation step of one candidate with aerodynamics, feathers and control; steps of
//! diverged candidates count as far as they ran. The first batch also builds the kernels: that
//! setup time is reported apart and not counted in the throughput.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::anyhow;
use rand::{RngExt, SeedableRng};
use serde::Serialize;
use wingfarm::farm::gpu::{BatchTimes, BuildTimes, Kernel};
use wingfarm::farm::{BackendChoice, BatchEvaluator, BeatSetup};
use wingfarm::flight::{RunOptions, default_params};
use wingfarm::wingbeat::WingbeatParams;

use super::{CliError, emit};

/// Arguments of `bench`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Flight scene whose first wingbeat is scored.
    #[arg(long)]
    pub scene: PathBuf,
    /// Backend: gpu (an adapter is required), cpu (rayon over the f64 reference), auto.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    /// Adapter index or part of its name (`wingfarm adapters` lists them).
    #[arg(long)]
    pub adapter: Option<String>,
    /// GPU kernel: invocations (one candidate per invocation) or lanes (one per workgroup, the
    /// feathers over its lanes); without it, the adapter's own (lanes on hardware, invocations on
    /// a software adapter).
    #[arg(long, value_enum)]
    pub kernel: Option<Kernel>,
    /// Population sizes (each ≥ 1), comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,64,1024", value_parser = super::values::at_least_one)]
    pub population: Vec<usize>,
    /// Batches timed per population size (≥ 1; the fastest is reported).
    #[arg(long, default_value_t = 1, value_parser = super::values::at_least_one)]
    pub repeat: usize,
    /// Half-width of the uniform perturbation of the starting parameters.
    #[arg(long, default_value_t = 0.05)]
    pub spread: f64,
    /// Score with this scheme instead of the scene's, `INTEGRATOR:DT[:held]` (e.g.
    /// `rk4:0.001:held`: aerodynamics held over each step).
    #[arg(long)]
    pub scheme: Option<wingfarm::reference::Scheme>,
    /// Print the results as JSON.
    #[arg(long)]
    pub json: bool,
}

/// One population size's measurement.
#[derive(Debug, Serialize)]
struct Row {
    population: usize,
    /// Wall time of the fastest batch, s.
    seconds: f64,
    bird_steps: usize,
    bird_steps_per_second: f64,
    wingbeats_per_second: f64,
    /// Candidates that ended ok.
    ok: usize,
    /// Time split of that batch, s.
    times: BatchTimes,
}

#[derive(Debug, Serialize)]
struct Report {
    scene: String,
    backend: String,
    /// The GPU kernel (none on the CPU).
    kernel: Option<Kernel>,
    /// Opening the device (adapter enumeration, device creation), s.
    device_seconds: f64,
    /// Kernel build (shader compilation, buffers) and the first one-candidate batch, s; 0 for
    /// the CPU.
    setup_seconds: f64,
    /// Where the kernel build went (GPU only).
    build: Option<BuildTimes>,
    dt: f64,
    integrator: String,
    /// The scheme scored with, `INTEGRATOR:DT[:held]`.
    scheme: String,
    rows: Vec<Row>,
}

/// `n` candidates: `start` with every value perturbed uniformly by ±`spread`, clamped to [0, 1].
pub(super) fn population(
    start: &WingbeatParams,
    n: usize,
    spread: f64,
    seed: u64,
) -> Vec<WingbeatParams> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let mut p = *start;
            for x in p.values.iter_mut() {
                *x = (*x + spread * (2.0 * rng.random::<f64>() - 1.0)).clamp(0.0, 1.0);
            }
            p
        })
        .collect()
}

fn diff(a: &BatchTimes, b: &BatchTimes) -> BatchTimes {
    BatchTimes {
        upload: a.upload - b.upload,
        dispatch: a.dispatch - b.dispatch,
        readback: a.readback - b.readback,
        host: a.host - b.host,
        dispatches: a.dispatches - b.dispatches,
        batches: a.batches - b.batches,
        loop_budget_reruns: a.loop_budget_reruns - b.loop_budget_reruns,
    }
}

/// Runs `bench`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let flight = super::evaluate::load(&args.scene)?;
    if flight.flyer.wingbeat.is_none() {
        return Err(anyhow!(
            "{}: the bird has no [wingbeat] section, so there are no candidate wingbeats to score",
            args.scene.display()
        )
        .into());
    }
    let clock = Instant::now();
    let mut ev = BatchEvaluator::new(args.backend, args.adapter.as_deref())
        .map_err(|e| CliError::Other(e.into()))?;
    let device_seconds = clock.elapsed().as_secs_f64();
    let kernel = match &mut ev.backend {
        wingfarm::farm::evaluator::Backend::Gpu { ctx, .. } => {
            if let Some(k) = args.kernel {
                ctx.kernel = k;
            }
            Some(ctx.kernel)
        }
        _ => None,
    };
    if args.kernel.is_some() && kernel.is_none() {
        return Err(CliError::Input(
            "--kernel: the CPU backend has no GPU kernel (use --backend gpu)".into(),
        ));
    }
    if let Some(n) = &ev.notice {
        eprintln!("notice: {n}");
    }
    let mut opts = RunOptions::of_flight(&flight);
    if let Some(s) = args.scheme {
        opts = opts.with_scheme(s);
    }
    let setup = BeatSetup::first_of_flight(&flight, &opts);
    let start = flight
        .params
        .unwrap_or_else(|| default_params(&flight.flyer));
    let largest = *args.population.iter().max().expect("non-empty");
    // Build the kernels (GPU) with a tiny batch sized for the largest population.
    let clock = Instant::now();
    let warm = population(&start, largest.min(1), args.spread, 0);
    if matches!(ev.backend, wingfarm::farm::evaluator::Backend::Gpu { .. }) {
        ev.prepare(&setup, largest)
            .map_err(|e| CliError::Other(e.into()))?;
        ev.evaluate(&setup, &warm)
            .map_err(|e| CliError::Other(e.into()))?;
    }
    let setup_seconds = clock.elapsed().as_secs_f64();
    let build = match &ev.backend {
        // The kernels just built are the latest.
        wingfarm::farm::evaluator::Backend::Gpu { flights, .. } => {
            flights.last().map(|f| f.build_times())
        }
        _ => None,
    };
    let mut rows = Vec::new();
    for &n in &args.population {
        let params = population(&start, n, args.spread, n as u64);
        let mut best: Option<Row> = None;
        for _ in 0..args.repeat.max(1) {
            let before = ev.times;
            let clock = Instant::now();
            let scores = ev
                .evaluate(&setup, &params)
                .map_err(|e| CliError::Other(e.into()))?;
            let seconds = clock.elapsed().as_secs_f64();
            let bird_steps: usize = scores.iter().map(|s| s.steps).sum();
            let row = Row {
                population: n,
                seconds,
                bird_steps,
                bird_steps_per_second: bird_steps as f64 / seconds,
                wingbeats_per_second: n as f64 / seconds,
                ok: scores.iter().filter(|s| s.is_ok()).count(),
                times: diff(&ev.times, &before),
            };
            if best.as_ref().is_none_or(|b| row.seconds < b.seconds) {
                best = Some(row);
            }
        }
        let row = best.expect("one batch");
        if !args.json {
            eprintln!(
                "population {:>6}: {:>10.0} bird-steps/s, {:>8.2} wingbeats/s ({} ok)",
                n, row.bird_steps_per_second, row.wingbeats_per_second, row.ok
            );
        }
        rows.push(row);
    }
    let report = Report {
        scene: args.scene.display().to_string(),
        backend: ev.describe(),
        kernel,
        device_seconds,
        setup_seconds,
        build,
        dt: opts.dt,
        integrator: format!("{:?}", opts.integrator),
        scheme: opts.scheme().to_string(),
        rows,
    };
    if args.json {
        let json = serde_json::to_string_pretty(&report).map_err(|e| CliError::Other(e.into()))?;
        return emit(&format!("{json}\n"));
    }
    let kernel = report
        .kernel
        .map_or(String::new(), |k| format!(", {k:?} kernel").to_lowercase());
    let mut o = format!(
        "scene {}\nbackend {}{kernel}\ndevice {:.2} s, setup {:.2} s (kernel build), scheme {}\n",
        report.scene, report.backend, report.device_seconds, report.setup_seconds, report.scheme
    );
    if let Some(b) = &report.build {
        o.push_str(&format!(
            "kernel build: source {:.2} s, proof {:.2} s, module {:.2} s, pipeline {:.2} s, buffers + calibration {:.2} s; pipeline cache {} B loaded, {} B from the driver; naga's run-time checks {}\n",
            b.source,
            b.proof,
            b.module,
            b.pipeline,
            b.buffers_and_calibration,
            b.cache_loaded,
            b.cache_saved,
            match (b.checks_proven, b.loops_proven) {
                (true, true) => "proven unneeded, off (loop bounding too)",
                (true, false) => "proven unneeded, off (loop bounding kept)",
                _ => "on",
            }
        ));
    }
    o.push('\n');
    o.push_str(
        "population  bird-steps/s  wingbeats/s    ok   upload s  dispatch s  readback s    host s  dispatches\n",
    );
    for r in &report.rows {
        o.push_str(&format!(
            "{:>10}  {:>12.0}  {:>11.2}  {:>4}  {:>9.4}  {:>10.4}  {:>10.4}  {:>8.4}  {:>10}\n",
            r.population,
            r.bird_steps_per_second,
            r.wingbeats_per_second,
            r.ok,
            r.times.upload,
            r.times.dispatch,
            r.times.readback,
            r.times.host,
            r.times.dispatches
        ));
    }
    let reruns: u64 = report.rows.iter().map(|r| r.times.loop_budget_reruns).sum();
    if reruns > 0 {
        o.push_str(&format!(
            "{reruns} batches run again in shorter dispatches: their candidates ran out of the adapter's loop budget\n"
        ));
    }
    emit(&o)
}
