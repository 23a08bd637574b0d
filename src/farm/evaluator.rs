//! [`BatchEvaluator`]: N candidate wingbeats in, N [`Score`]s out — the one interface the
//! optimizer uses, with a `gpu` backend (the WGSL kernels through wgpu) and a `cpu` backend
//! (rayon over the reference, f64 or f32).
//!
//! A [`BeatSetup`] is what a candidate wingbeat is scored in: the flyer, time step and wind, the
//! start state (at t_i − t_b when a previous wingbeat is blended in) with its feathers, the
//! previous wingbeat's parameters, t_i, the desired path and the weights. The optimizer's batches
//! share one setup ([`BatchEvaluator::evaluate`]); a mixed batch ([`BatchEvaluator::evaluate_mixed`],
//! a sweep's) gives each [`Candidate`] its own, flyers included (the GPU builds kernels per
//! flyer and time step and keeps those of the latest [`MAX_FLYERS`]). A candidate's score is the
//! same whether it is scored alone or among others (same backend), bit for bit.
//!
//! A candidate whose parameters are not finite or lie outside [0, 1] is [`ScoreStatus::Invalid`]
//! and is not simulated; one whose state becomes non-finite or runs away is
//! [`ScoreStatus::Diverged`]. Both have E = +∞ and never affect their neighbours.

use rayon::prelude::*;
use serde::Serialize;

use crate::aero::FeatherState;
use crate::flight::{Beats, RunOptions, Status, WingbeatJob, evaluate_wingbeat};
use crate::objective::{ObjectiveTerms, Path, TrunkState, Weights};
use crate::reference::State;
use crate::scene::{Flight, Flyer};
use crate::wingbeat::WingbeatParams;

use super::gpu::{BatchTimes, GpuContext, GpuError, GpuFlight};

/// What every candidate of a batch shares.
#[derive(Clone, Copy, Debug)]
pub struct BeatSetup<'a> {
    pub flyer: &'a Flyer,
    pub opts: &'a RunOptions,
    /// Start state (t = `t_start` − t_b when `prev` is blended in, else `t_start`).
    pub start: &'a State<f64>,
    /// The feathers at the start (`None`: unbent).
    pub start_feathers: Option<&'a FeatherState<f64>>,
    /// The previous wingbeat's parameters (blended in over t_b), if any.
    pub prev: Option<&'a WingbeatParams>,
    /// t_i, s: when the candidate wingbeat starts.
    pub t_start: f64,
    /// Desired path p(s), v(s).
    pub path: &'a Path,
    pub weights: &'a Weights,
}

impl<'a> BeatSetup<'a> {
    /// The first wingbeat of a flight scene, from its initial state.
    pub fn first_of_flight(flight: &'a Flight, opts: &'a RunOptions) -> Self {
        Self {
            flyer: &flight.flyer,
            opts,
            start: &flight.initial,
            start_feathers: None,
            prev: None,
            t_start: flight.initial.t,
            path: &flight.path,
            weights: &flight.flyer.weights,
        }
    }

    /// The reference's job for candidate `cur`.
    pub fn job(&self, cur: &'a WingbeatParams) -> WingbeatJob<'a> {
        WingbeatJob {
            flyer: self.flyer,
            opts: self.opts,
            start: self.start,
            start_feathers: self.start_feathers,
            beats: Some(Beats {
                prev: self.prev,
                cur,
                t_start: self.t_start,
            }),
            prescribed_duration: 0.0,
            path: self.path,
            weights: self.weights,
        }
    }
}

/// One candidate of a mixed batch: its setup and its parameters.
#[derive(Clone, Copy, Debug)]
pub struct Candidate<'a> {
    pub setup: BeatSetup<'a>,
    pub params: &'a WingbeatParams,
}

/// Flyers (with their time steps) whose GPU kernels an evaluator keeps built.
pub const MAX_FLYERS: usize = 8;

/// How one candidate ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum ScoreStatus {
    Ok,
    /// Non-finite or runaway state after `step` steps, at time `t` (s).
    Diverged {
        step: usize,
        t: f64,
    },
    /// Not simulated: the parameters are not finite or outside [0, 1].
    Invalid {
        reason: String,
    },
}

/// One candidate's result.
#[derive(Clone, Debug)]
pub struct Score {
    pub status: ScoreStatus,
    /// The six unweighted terms (+∞ unless ok).
    pub terms: ObjectiveTerms,
    /// E = Σ w·E_term (+∞ unless ok).
    pub energy: f64,
    /// State at the wingbeat's end (at divergence for a diverged one; the start for an invalid
    /// one), f64.
    pub end: State<f64>,
    /// The trunk at the end (NaN unless ok).
    pub end_trunk: TrunkState,
    /// The feathers at the end (ok candidates with feathered aerodynamics).
    pub end_feathers: Option<FeatherState<f64>>,
    /// Simulation steps taken (bird-steps of this candidate).
    pub steps: usize,
}

impl Score {
    pub fn is_ok(&self) -> bool {
        self.status == ScoreStatus::Ok
    }

    /// A diverged candidate's score: `end` the state at divergence after `step` steps at `t` (s).
    pub(crate) fn diverged(end: State<f64>, step: usize, t: f64) -> Self {
        Self {
            status: ScoreStatus::Diverged { step, t },
            terms: ObjectiveTerms::INFINITE,
            energy: f64::INFINITY,
            end,
            end_trunk: nan_trunk(),
            end_feathers: None,
            steps: step,
        }
    }

    pub(crate) fn invalid(setup: &BeatSetup<'_>, reason: String) -> Self {
        Self {
            status: ScoreStatus::Invalid { reason },
            terms: ObjectiveTerms::INFINITE,
            energy: f64::INFINITY,
            end: setup.start.clone(),
            end_trunk: nan_trunk(),
            end_feathers: None,
            steps: 0,
        }
    }
}

fn nan_trunk() -> TrunkState {
    use nalgebra::{UnitQuaternion, Vector3};
    TrunkState {
        pos: Vector3::repeat(f64::NAN),
        vel: Vector3::repeat(f64::NAN),
        rot: UnitQuaternion::identity(),
    }
}

/// Scalar type of the CPU backend.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    F64,
    F32,
}

/// Which backend the user asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum BackendChoice {
    /// The GPU if an adapter exists, else the CPU (with a notice).
    Auto,
    Gpu,
    Cpu,
}

/// Why an evaluator could not be built or a batch not scored.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    #[error("--backend gpu: {0}")]
    Gpu(#[from] GpuError),
    #[error("{0}")]
    Flight(#[from] crate::flight::FlightError),
}

/// The backend in use.
pub enum Backend {
    /// The device and the flight kernels of the latest [`MAX_FLYERS`] flyers and time steps
    /// (built on first use, rebuilt when a batch or timeline outgrows them), latest last.
    Gpu {
        ctx: Box<GpuContext>,
        flights: Vec<GpuFlight>,
    },
    Cpu(Precision),
}

/// Scores batches of candidate wingbeats; see the module docs.
pub struct BatchEvaluator {
    pub backend: Backend,
    /// One line for the user when the choice was not what was asked (e.g. the CPU fallback).
    pub notice: Option<String>,
    /// Time split of the batches scored so far (GPU backend; the CPU backend counts all of its
    /// time as dispatch).
    pub times: BatchTimes,
}

impl BatchEvaluator {
    /// A CPU evaluator (rayon over the reference in `precision`).
    pub fn cpu(precision: Precision) -> Self {
        Self {
            backend: Backend::Cpu(precision),
            notice: None,
            times: BatchTimes::default(),
        }
    }

    /// The evaluator the user asked for: `Gpu` fails clearly without an adapter (or without one
    /// matching `adapter`); `Auto` falls back to the f64 CPU backend with a [`Self::notice`].
    pub fn new(choice: BackendChoice, adapter: Option<&str>) -> Result<Self, EvalError> {
        match choice {
            BackendChoice::Cpu => Ok(Self::cpu(Precision::F64)),
            BackendChoice::Gpu => Ok(Self::gpu(GpuContext::new(adapter)?)),
            BackendChoice::Auto => match GpuContext::new(adapter) {
                Ok(ctx) => Ok(Self::gpu(ctx)),
                Err(GpuError::NoAdapter) => Ok(Self {
                    notice: Some(
                        "no GPU adapter found: scoring on the CPU (rayon, f64 reference)".into(),
                    ),
                    ..Self::cpu(Precision::F64)
                }),
                Err(e) => Err(e.into()),
            },
        }
    }

    /// A GPU evaluator on `ctx`.
    pub fn gpu(ctx: GpuContext) -> Self {
        Self {
            backend: Backend::Gpu {
                ctx: Box::new(ctx),
                flights: Vec::new(),
            },
            notice: None,
            times: BatchTimes::default(),
        }
    }

    /// A short name of the backend, e.g. `cpu (f64, 2 threads)` or `gpu (llvmpipe …, Vulkan)`.
    /// The GPU adapter's name ("" on the CPU).
    pub fn adapter_name(&self) -> &str {
        match &self.backend {
            Backend::Gpu { ctx, .. } => &ctx.adapter.name,
            Backend::Cpu(_) => "",
        }
    }

    pub fn describe(&self) -> String {
        match &self.backend {
            Backend::Cpu(p) => format!(
                "cpu ({}, {} threads)",
                match p {
                    Precision::F64 => "f64",
                    Precision::F32 => "f32",
                },
                rayon::current_num_threads()
            ),
            Backend::Gpu { ctx, .. } => {
                format!("gpu ({}, {})", ctx.adapter.name, ctx.adapter.backend)
            }
        }
    }

    /// Scores every candidate of `params` against `setup`, in order.
    pub fn evaluate(
        &mut self,
        setup: &BeatSetup<'_>,
        params: &[WingbeatParams],
    ) -> Result<Vec<Score>, EvalError> {
        match &mut self.backend {
            Backend::Cpu(p) => {
                let clock = std::time::Instant::now();
                let out = cpu_scores(setup, params, *p);
                self.times.dispatch += clock.elapsed().as_secs_f64();
                out
            }
            Backend::Gpu { .. } => {
                let k = self.prepare(setup, params.len())?;
                let Backend::Gpu { flights, .. } = &mut self.backend else {
                    unreachable!("prepared above")
                };
                Ok(flights[k].evaluate(setup, params, &mut self.times)?)
            }
        }
    }

    /// Scores candidates that each carry their own setup, in order (see the module docs). On the
    /// GPU, candidates of one flyer and time step share kernels and device batches (up to the
    /// kernels' capacity and [`MAX_TIMELINES`](crate::farm::layout::MAX_TIMELINES) distinct
    /// timelines each: see [`GpuFlight`]).
    pub fn evaluate_mixed(&mut self, cands: &[Candidate<'_>]) -> Result<Vec<Score>, EvalError> {
        if let Backend::Cpu(p) = &self.backend {
            let (p, clock) = (*p, std::time::Instant::now());
            let out = cands
                .par_iter()
                .map(|c| cpu_score(&c.setup, c.params, p))
                .collect();
            self.times.dispatch += clock.elapsed().as_secs_f64();
            return out;
        }
        // Per flyer and time step, in order of first appearance.
        let mut groups: Vec<((String, u64), Vec<usize>)> = Vec::new();
        for (i, c) in cands.iter().enumerate() {
            let key = GpuFlight::key_of(&c.setup);
            match groups.iter_mut().find(|g| g.0 == key) {
                Some(g) => g.1.push(i),
                None => groups.push((key, vec![i])),
            }
        }
        let mut out: Vec<Option<Score>> = vec![None; cands.len()];
        for (_, idx) in &groups {
            // The candidate that needs the longest timeline decides the kernels' size.
            let longest = idx
                .iter()
                .copied()
                .max_by(|&a, &b| {
                    GpuFlight::steps_needed(&cands[a].setup)
                        .cmp(&GpuFlight::steps_needed(&cands[b].setup))
                })
                .expect("groups are not empty");
            let k = self.prepare(&cands[longest].setup, idx.len())?;
            let Backend::Gpu { flights, .. } = &mut self.backend else {
                unreachable!("a GPU evaluator")
            };
            let group: Vec<Candidate<'_>> = idx.iter().map(|&i| cands[i]).collect();
            let scores = flights[k].evaluate_mixed(&group, &mut self.times)?;
            for (&i, s) in idx.iter().zip(scores) {
                out[i] = Some(s);
            }
        }
        Ok(out
            .into_iter()
            .map(|s| s.expect("every candidate scored"))
            .collect())
    }

    /// Builds (or rebuilds) the GPU kernels for `setup`'s flyer and time step with room for
    /// batches of `n` candidates and returns their index; the CPU backend needs nothing (0).
    /// Done by the first [`Self::evaluate`] anyway: call it to keep the build out of a timed
    /// batch.
    pub fn prepare(&mut self, setup: &BeatSetup<'_>, n: usize) -> Result<usize, EvalError> {
        let Backend::Gpu { ctx, flights } = &mut self.backend else {
            return Ok(0);
        };
        if let Some(k) = flights.iter().position(|f| f.fits(setup, n)) {
            return Ok(k);
        }
        // Free the old buffers first: the outgrown kernels of this flyer, else the oldest.
        let key = GpuFlight::key_of(setup);
        if let Some(k) = flights.iter().position(|f| f.key() == &key) {
            flights.remove(k);
        } else if flights.len() >= MAX_FLYERS {
            flights.remove(0);
        }
        flights.push(GpuFlight::new(ctx, setup, n)?);
        Ok(flights.len() - 1)
    }
}

/// The reason a parameter vector is not scored, if any.
pub fn invalid_reason(p: &WingbeatParams) -> Option<String> {
    p.values
        .iter()
        .enumerate()
        .find(|(_, x)| !(x.is_finite() && (0.0..=1.0).contains(*x)))
        .map(|(i, x)| {
            format!(
                "parameter {} ({}) = {x} is outside [0, 1]",
                i,
                WingbeatParams::names()[i]
            )
        })
}

/// One candidate on the reference.
pub fn cpu_score(
    setup: &BeatSetup<'_>,
    p: &WingbeatParams,
    precision: Precision,
) -> Result<Score, EvalError> {
    if let Some(reason) = invalid_reason(p) {
        return Ok(Score::invalid(setup, reason));
    }
    let job = setup.job(p);
    let out = match precision {
        Precision::F64 => evaluate_wingbeat::<f64>(&job, &mut |_, _| {})?,
        Precision::F32 => evaluate_wingbeat::<f32>(&job, &mut |_, _| {})?,
    };
    Ok(Score {
        status: match out.status {
            Status::Ok => ScoreStatus::Ok,
            Status::Diverged { step, t } => ScoreStatus::Diverged { step, t },
        },
        terms: out.terms,
        energy: out.energy,
        end: out.end,
        end_trunk: out.end_trunk,
        end_feathers: out.end_feathers,
        steps: out.steps,
    })
}

fn cpu_scores(
    setup: &BeatSetup<'_>,
    params: &[WingbeatParams],
    precision: Precision,
) -> Result<Vec<Score>, EvalError> {
    params
        .par_iter()
        .map(|p| cpu_score(setup, p, precision))
        .collect()
}
