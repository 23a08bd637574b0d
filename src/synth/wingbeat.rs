//! One wingbeat of a synthesized flight: optimize its parameters from the previous wingbeat's
//! (blended in), verify the optimizer's best candidates on the f64 reference, accept the best
//! verified one.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::aero::FeatherState;
use crate::farm::{BatchEvaluator, BeatSetup, EvalError};
use crate::flight::{FlightError, RunOptions};
use crate::optimize::{
    BatchObjective, Carry, GenerationReport, OptimizeError, OptimizeResult, StopReason,
};
use crate::reference::State;
use crate::scene::Flight;
use crate::wingbeat::WingbeatParams;

use super::objective::{Scorer, WingbeatObjective, params_of};
use super::saved::SavedState;
use super::verify::{Gap, Scored, Verification, verify_all, verify_options};
use super::wingbeat_seed;
use crate::scene::SynthSettings;

/// Why a wingbeat could not be synthesized at all (not "the bird cannot follow", which is a
/// result).
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    #[error(transparent)]
    Eval(#[from] EvalError),
    #[error(transparent)]
    Flight(#[from] FlightError),
    #[error(transparent)]
    Optimize(#[from] OptimizeError),
    /// An observer could not write its output.
    #[error("{0}")]
    Output(String),
}

/// Where a wingbeat starts: t_i, the previous wingbeat, and the state (with feathers) from which
/// its evaluation starts (the previous wingbeat's verified state at its branch time, at or before
/// t_i − t_b; the flight's initial state for the first wingbeat).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeatStart {
    /// t_i, s.
    pub t_start: f64,
    pub prev: Option<WingbeatParams>,
    pub state: SavedState,
}

impl BeatStart {
    /// The batch evaluator's setup of this wingbeat of `flight`, from `state` and `feathers` (this
    /// start's saved state, restored by the caller, who keeps them alive).
    pub fn setup<'a>(
        &'a self,
        flight: &'a Flight,
        opts: &'a RunOptions,
        state: &'a State<f64>,
        feathers: Option<&'a FeatherState<f64>>,
    ) -> BeatSetup<'a> {
        BeatSetup {
            flyer: &flight.flyer,
            opts,
            start: state,
            start_feathers: feathers,
            prev: self.prev.as_ref(),
            t_start: self.t_start,
            path: &flight.path,
            weights: &flight.flyer.weights,
        }
    }
}

/// How the accepted candidate passed verification.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Its relative E gap is within `verify.tolerance`.
    Verified,
    /// Every candidate of both attempts had a gap above the tolerance; the best verified one is
    /// accepted and the run reports it.
    GapExceeded,
    /// No optimizer ran: a [`Controller`] decided the parameters and the f64 reference simulated
    /// them once (`optimized` is that simulation, so the gap is 0).
    Controlled,
}

/// The result of one wingbeat's synthesis.
pub enum BeatResult {
    Accepted(Box<Accepted>),
    /// Every candidate diverged (on the backend or in verification).
    Diverged {
        evaluations: usize,
    },
    /// The stop flag was raised during the optimization; nothing is accepted.
    Interrupted,
}

/// An accepted wingbeat.
pub struct Accepted {
    pub index: usize,
    pub seed: u64,
    /// Optimizations run (1, or 2 when the first attempt's gaps all exceeded the tolerance).
    pub attempts: usize,
    pub evaluations: usize,
    pub generations: usize,
    /// Why the last attempt's optimization ended (`None`: no optimizer ran).
    pub stopped: Option<StopReason>,
    pub verdict: Verdict,
    /// Candidates verified over all attempts.
    pub verified_candidates: usize,
    /// E of the initial guess on the backend.
    pub start_energy: f64,
    /// Wall-clock time of optimization and verification, s.
    pub wall_s: f64,
    pub winner: Verification,
    /// What a [`Controller`] recorded of its decision (`None` for an optimized wingbeat).
    pub controller: Option<serde_json::Value>,
    /// The last attempt's final proposal and population (population method), for the next
    /// wingbeat when `[optimize.population] carry` is on.
    pub carry: Option<Carry>,
}

/// One optimization attempt of [`Synth::wingbeat_with`]: `(objective, x0, seed)` → the result
/// (its `top` is verified) and the proposal to carry on.
pub type AttemptFn<'f> = dyn FnMut(
        &mut dyn BatchObjective,
        &[f64],
        u64,
    ) -> Result<(OptimizeResult, Option<Carry>), OptimizeError>
    + 'f;

/// What stays fixed over a flight's wingbeats.
pub struct Synth<'a> {
    pub flight: &'a Flight,
    pub settings: &'a SynthSettings,
    pub evaluator: &'a mut BatchEvaluator,
    /// Raised (e.g. by Ctrl-C) to stop the current optimization.
    pub stop: Option<&'a AtomicBool>,
    /// The optimization's run options (the scene's dt, integrator and wind; `[optimize] screen`'s
    /// scheme when set).
    pub opts: RunOptions,
    /// The verification's (RK4, dt / substeps).
    pub verify: RunOptions,
    /// When set, it decides every wingbeat and no optimizer runs (the evaluator is unused),
    /// unless `refine` is on.
    pub controller: Option<&'a mut dyn Controller>,
    /// With a `controller`: each wingbeat is optimized (the settings' budget, on the evaluator)
    /// starting from the controller's decision instead of the previous wingbeat's parameters
    /// (a carried proposal, `[optimize.population] carry`, re-centred there); the decision's
    /// record is kept.
    pub refine: bool,
    /// Velocity impulses on the trunk, each applied at the start of the first wingbeat that
    /// starts at or after its time.
    pub pushes: Vec<Push>,
}

/// A velocity impulse on the trunk: at the start of the first wingbeat with t_i ≥ `t`, the root's
/// velocity changes by `dv`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Push {
    /// s.
    pub t: f64,
    /// m/s, world.
    pub dv: [f64; 3],
}

impl Push {
    /// Adds the impulse to a free root's velocity (body frame: v_body += Rᵀ·dv).
    pub fn apply(&self, state: &mut SavedState) {
        let q = &state.q;
        let rot = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q[3], q[4], q[5], q[6],
        ));
        let dv = rot.inverse() * nalgebra::Vector3::from(self.dv);
        for k in 0..3 {
            state.v[3 + k] += dv[k];
        }
    }
}

impl<'a> Synth<'a> {
    pub fn new(
        flight: &'a Flight,
        settings: &'a SynthSettings,
        evaluator: &'a mut BatchEvaluator,
        stop: Option<&'a AtomicBool>,
    ) -> Self {
        let own = RunOptions::of_flight(flight);
        // Winners are verified at the scene's own scheme, whatever scheme screened them.
        let verify = verify_options(&own, settings.verify.substeps);
        let opts = match settings.screen {
            Some(scheme) => own.with_scheme(scheme),
            None => own,
        };
        Self {
            flight,
            settings,
            evaluator,
            stop,
            opts,
            verify,
            controller: None,
            refine: false,
            pushes: Vec::new(),
        }
    }

    /// Optimizes wingbeat `index` from `start`, beginning at `guess`, and verifies the winners
    /// (see the module docs). `on_generation` sees every generation's report.
    pub fn wingbeat(
        &mut self,
        index: usize,
        start: &BeatStart,
        guess: &WingbeatParams,
        on_generation: &mut dyn FnMut(&GenerationReport),
    ) -> Result<BeatResult, SynthError> {
        self.wingbeat_carried(index, start, guess, None, on_generation)
    }

    /// [`Synth::wingbeat`] with the population method starting from `carry` (the previous
    /// wingbeat's [`Accepted::carry`]) when given; both attempts start from it.
    pub fn wingbeat_carried(
        &mut self,
        index: usize,
        start: &BeatStart,
        guess: &WingbeatParams,
        carry: Option<&Carry>,
        on_generation: &mut dyn FnMut(&GenerationReport),
    ) -> Result<BeatResult, SynthError> {
        let optimizer = self.settings.optimizer();
        let stop = self.stop;
        self.wingbeat_with(index, start, guess, &mut |objective, x0, seed| {
            crate::optimize::run_carried(
                objective,
                x0,
                &optimizer,
                carry,
                seed,
                stop,
                on_generation,
            )
        })
    }

    /// [`Synth::wingbeat`] with the optimization of each attempt done by `optimize(objective,
    /// x0, seed)` (e.g. an optimizer in another program), which returns its result (the `top`
    /// candidates are verified) and the proposal to carry on.
    pub fn wingbeat_with(
        &mut self,
        index: usize,
        start: &BeatStart,
        guess: &WingbeatParams,
        optimize: &mut AttemptFn<'_>,
    ) -> Result<BeatResult, SynthError> {
        let flight = self.flight;
        let state = start.state.state();
        let feathers = start.state.feather_state();
        let setup = start.setup(flight, &self.opts, &state, feathers.as_ref());
        optimize_wingbeat(
            &mut *self.evaluator,
            &setup,
            &Optimization {
                settings: self.settings,
                verify: &self.verify,
                index,
            },
            guess,
            optimize,
        )
    }
}

/// A [`Controller`]'s decision for one wingbeat.
pub struct Decision {
    /// Its own choice.
    pub params: WingbeatParams,
    /// Other wingbeats to simulate from the same start; with any, the flight flies whichever of
    /// all scores the lowest verified E (a selection, not a search: nothing is proposed from the
    /// scores).
    pub alternatives: Vec<WingbeatParams>,
    /// What it recorded of the decision (written to `wingbeats.json`).
    pub record: serde_json::Value,
}

/// Decides wingbeats without the optimizer (a wingbeat database's interpolating controller).
pub trait Controller: Sync {
    /// The wingbeat of `flight` from `start` (its saved state restored as `state`), `s` the
    /// trunk's arclength on the desired path (m).
    fn decide(
        &mut self,
        flight: &Flight,
        start: &BeatStart,
        state: &State<f64>,
        s: f64,
    ) -> Result<Decision, SynthError>;
}

/// Wingbeat `index` from `start` as `controller` decides it: each candidate simulated once by the
/// f64 reference with the `verify` options (in parallel), the lowest verified E flown (what the
/// flight is made of); no optimizer, no backend. With several candidates the record gains
/// `selection`: each candidate's verified E (null where it diverged) and the one `chosen`.
pub fn controlled_wingbeat(
    controller: &mut dyn Controller,
    flight: &Flight,
    opts: &RunOptions,
    verify: &RunOptions,
    index: usize,
    start: &BeatStart,
    s: f64,
) -> Result<BeatResult, SynthError> {
    use rayon::prelude::*;
    let clock = Instant::now();
    let state = start.state.state();
    let feathers = start.state.feather_state();
    let setup = start.setup(flight, opts, &state, feathers.as_ref());
    let Decision {
        params,
        alternatives,
        mut record,
    } = controller.decide(flight, start, &state, s)?;
    let candidates: Vec<WingbeatParams> = std::iter::once(params).chain(alternatives).collect();
    let simulated = candidates
        .par_iter()
        .map(|p| super::verify::simulated(&setup, verify, p))
        .collect::<Result<Vec<_>, _>>()?;
    let n = simulated.len();
    let energies: Vec<Option<f64>> = simulated
        .iter()
        .map(|v| v.as_ref().map(|v| v.verified.energy))
        .collect();
    // The controller's own choice wins a tie.
    let best = lowest_energy(
        simulated
            .into_iter()
            .enumerate()
            .filter_map(|(i, v)| v.map(|v| (i, v))),
    );
    if n > 1
        && let Some(o) = record.as_object_mut()
    {
        o.insert(
            "selection".into(),
            serde_json::json!({ "energies": energies, "chosen": best.as_ref().map(|b| b.0) }),
        );
    }
    let Some((_, winner)) = best else {
        return Ok(BeatResult::Diverged { evaluations: 0 });
    };
    Ok(BeatResult::Accepted(Box::new(Accepted {
        index,
        seed: 0,
        attempts: 0,
        evaluations: 0,
        generations: 0,
        stopped: None,
        verdict: Verdict::Controlled,
        verified_candidates: n,
        start_energy: winner.verified.energy,
        wall_s: clock.elapsed().as_secs_f64(),
        winner,
        controller: Some(record),
        carry: None,
    })))
}

/// What a wingbeat's optimization is run with, besides its setup and scorer.
pub struct Optimization<'a> {
    pub settings: &'a SynthSettings,
    /// The verification's run options.
    pub verify: &'a RunOptions,
    /// The wingbeat's number: its attempts' seeds are [`super::wingbeat_seed`]`(seed, index, a)`.
    pub index: usize,
}

/// Optimizes the wingbeat of `setup` from `guess` with scores from `scorer` — each attempt's
/// optimization done by `optimize(objective, x0, seed)` —, verifies the best candidates on the
/// f64 reference and accepts the best verified one (a second attempt, seeded apart, when every
/// gap of the first exceeds `verify.tolerance`).
pub fn optimize_wingbeat(
    scorer: &mut dyn Scorer,
    setup: &BeatSetup<'_>,
    run: &Optimization<'_>,
    guess: &WingbeatParams,
    optimize: &mut AttemptFn<'_>,
) -> Result<BeatResult, SynthError> {
    let clock = Instant::now();
    let (settings, index) = (run.settings, run.index);
    let start_energy = scorer.score(setup, &[*guess])?[0].energy;
    let tolerance = settings.verify.tolerance;
    let mut pool: Vec<Verification> = Vec::new();
    let (mut evaluations, mut generations, mut attempts) = (1, 0, 0);
    let mut stopped = StopReason::Budget;
    let mut seed = wingbeat_seed(settings.seed, index, 0);
    let mut carried = None;
    for attempt in 0..2 {
        attempts = attempt + 1;
        let attempt_seed = wingbeat_seed(settings.seed, index, attempt as u32);
        let (result, next_carry) = {
            let mut objective = WingbeatObjective {
                scorer: &mut *scorer,
                setup: *setup,
            };
            optimize(&mut objective, guess.as_slice(), attempt_seed)?
        };
        carried = next_carry;
        evaluations += result.evaluations;
        generations += result.generations;
        stopped = result.stopped;
        if result.stopped == StopReason::Interrupted {
            return Ok(BeatResult::Interrupted);
        }
        let params: Vec<WingbeatParams> = result.top.iter().map(|(x, _)| params_of(x)).collect();
        // The backend's full scores (terms, end state) of the winners: one more small batch.
        let scores = scorer.score(setup, &params)?;
        evaluations += params.len();
        let candidates: Vec<_> = params.into_iter().zip(scores).collect();
        let verified = verify_all(setup, run.verify, &candidates)?;
        pool.extend(verified.into_iter().flatten());
        seed = attempt_seed;
        if pool.iter().any(|v| v.gap.energy_relative <= tolerance) {
            break;
        }
    }
    let verified_candidates = pool.len();
    let within = |v: &Verification| v.gap.energy_relative <= tolerance;
    let verdict = if pool.iter().any(within) {
        pool.retain(within);
        Verdict::Verified
    } else {
        Verdict::GapExceeded
    };
    // Best verified E; ties (identical E) keep the optimizer's order.
    let Some(((), best)) = lowest_energy(pool.into_iter().map(|v| ((), v))) else {
        return Ok(BeatResult::Diverged { evaluations });
    };
    Ok(BeatResult::Accepted(Box::new(Accepted {
        index,
        seed,
        attempts,
        evaluations,
        generations,
        stopped: Some(stopped),
        verdict,
        verified_candidates,
        start_energy,
        wall_s: clock.elapsed().as_secs_f64(),
        winner: best,
        controller: None,
        carry: carried,
    })))
}

/// The item whose verification scores the lowest verified E; the first of equals.
fn lowest_energy<T>(
    items: impl IntoIterator<Item = (T, Verification)>,
) -> Option<(T, Verification)> {
    items.into_iter().reduce(|a, b| {
        if b.1.verified.energy < a.1.verified.energy {
            b
        } else {
            a
        }
    })
}

/// The parts of an accepted wingbeat written to `wingbeats.json` (timing apart, in [`Timing`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WingbeatEntry {
    /// Wingbeat number, from 0.
    pub index: usize,
    /// The optimizer's seed of the accepted attempt.
    pub seed: u64,
    pub attempts: usize,
    /// Where the evaluation started (the previous wingbeat's branch time), s.
    pub t_sim_start: f64,
    /// t_i and t_i + T, s.
    pub t_start: f64,
    pub t_end: f64,
    /// The accepted parameters, by name.
    pub params: WingbeatParams,
    /// Arclength of the closest point of the desired path to the trunk at the start, m.
    pub s_start: f64,
    /// E of the initial guess on the optimization backend.
    pub start_energy: f64,
    /// The optimization backend's score of the accepted parameters.
    pub optimized: Scored,
    /// The f64 verification's (RK4, dt / substeps): what the flight is made of.
    pub verified: Scored,
    /// Backend against verification.
    pub gap: Gap,
    /// Arclength of the closest point of the desired path to the trunk at t_end, m.
    pub s_end: f64,
    /// Distance of the trunk from that point at t_end, m, and how far below it.
    pub off_path: f64,
    pub below_path: f64,
    pub evaluations: usize,
    pub generations: usize,
    /// Why the optimization ended (`null` when no optimizer ran).
    pub stopped: Option<StopReason>,
    pub verified_candidates: usize,
    pub verdict: Verdict,
    /// A controller's record of its decision (e.g. the database neighbours and their weights);
    /// absent for an optimized wingbeat.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<serde_json::Value>,
}

/// Timing of one wingbeat (apart from [`WingbeatEntry`] so that runs compare without it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Timing {
    pub index: usize,
    /// Optimization and verification, s.
    pub wall_s: f64,
    /// Backend evaluations per second of wall time.
    pub evaluations_per_s: f64,
}
