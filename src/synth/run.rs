//! The flight along the path, wingbeat after wingbeat (Wu & Popović 2003, §6): from the current
//! verified f64 state build the setup (the merging path is built from the start trunk inside the
//! evaluation), optimize the wingbeat with the previous one blended in, accept the best verified
//! candidate, start the next wingbeat from its verified state at the branch time — until the
//! bird is within one wingbeat's travel of the path's end, cannot follow, or is stopped.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::export::{FlightRecord, FlightSample, WingbeatSummary};

use crate::flight::default_params;
use crate::optimize::{Carry, GenerationReport, Method};
use crate::scene::Flight;
use crate::wingbeat::WingbeatParams;

use super::saved::SavedState;
use super::verify::resimulate;
use super::wingbeat::{
    Accepted, BeatResult, BeatStart, Synth, SynthError, Timing, WingbeatEntry, controlled_wingbeat,
};

/// Where a flight stands between wingbeats: everything a resumed run needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlightProgress {
    /// The next wingbeat's start.
    pub next: BeatStart,
    /// Arclength of the trunk on the desired path at `next.state` (hint for the closest point), m.
    pub s: f64,
    /// Accepted wingbeats, in order.
    pub wingbeats: Vec<WingbeatEntry>,
    pub timing: Vec<Timing>,
    /// Where each accepted wingbeat started (its verified re-simulation is reproduced from it).
    pub starts: Vec<BeatStart>,
    /// The flight's initial state.
    pub initial: SavedState,
    /// The last accepted wingbeat's final proposal and population, the next wingbeat's start when
    /// `[optimize.population] carry` is on (absent in older checkpoints: the next wingbeat then
    /// starts afresh).
    #[serde(default)]
    pub carry: Option<Carry>,
}

impl FlightProgress {
    /// Before the first wingbeat: the flight's initial state, unbent feathers.
    pub fn start(flight: &Flight) -> Self {
        let state = SavedState::new(&flight.initial, None);
        let trunk = trunk_position(flight, &flight.initial);
        Self {
            next: BeatStart {
                t_start: flight.initial.t,
                prev: None,
                state: state.clone(),
            },
            s: flight.path.closest_s(&trunk, None),
            wingbeats: Vec::new(),
            timing: Vec::new(),
            starts: Vec::new(),
            initial: state,
            carry: None,
        }
    }

    /// The initial guess of the next wingbeat: the previous accepted parameters; for the first,
    /// the flight's `params`, else [`default_params`].
    pub fn guess(&self, flight: &Flight) -> WingbeatParams {
        self.next
            .prev
            .or(flight.params)
            .unwrap_or_else(|| default_params(&flight.flyer))
    }
}

/// The trunk's centre of mass at `state`, m, world.
fn trunk_position(flight: &Flight, state: &crate::reference::State<f64>) -> nalgebra::Vector3<f64> {
    let mech = crate::reference::Mechanism::<f64>::new(&flight.flyer.model);
    let mut kin = crate::reference::Kinematics::new(flight.flyer.model.bodies.len());
    crate::reference::kinematics(&mech, &mut kin, &state.q, &state.v);
    crate::flight::trunk_of(&mech, &kin).pos
}

/// How a flight ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum FlightEnd {
    /// The bird is within one wingbeat's travel of the path's end.
    Complete,
    /// The bird cannot follow the path (the message says where and why).
    CannotFollow { message: String },
    /// Stopped by the interrupt flag; the current wingbeat was not accepted.
    Interrupted,
    /// `max_wingbeats` wingbeats are done.
    MaxWingbeats,
}

/// What happens as a flight runs.
pub trait FlightObserver {
    /// Wingbeat `index` starts.
    fn wingbeat_started(&mut self, index: usize);
    /// A generation of wingbeat `index`'s optimization is scored.
    fn generation(&mut self, index: usize, report: &GenerationReport);
    /// Wingbeat `accepted` is in `progress` (its failure, if any, not yet reported).
    fn wingbeat_accepted(
        &mut self,
        progress: &FlightProgress,
        accepted: &Accepted,
    ) -> Result<(), SynthError>;
}

impl Synth<'_> {
    /// The verified flight in `progress`, every [`super::verify::SAMPLE_INTERVAL`]: the initial
    /// state, each accepted wingbeat's f64 re-simulation (reproduced from its start, in
    /// parallel) up to the next wingbeat's start, and the last one to its end; one summary per
    /// wingbeat with its verified terms. The initial feathers are unbent.
    pub fn record(&self, progress: &FlightProgress) -> Result<FlightRecord, SynthError> {
        let flight = self.flight;
        let n = progress.wingbeats.len();
        let parts: Vec<Vec<SavedState>> = progress
            .wingbeats
            .par_iter()
            .zip(&progress.starts)
            .map(|(w, start)| -> Result<Vec<SavedState>, SynthError> {
                let state = start.state.state();
                let feathers = start.state.feather_state();
                let setup = start.setup(flight, &self.opts, &state, feathers.as_ref());
                let r = resimulate(&setup, &self.verify, &w.params, true)?.ok_or_else(|| {
                    SynthError::Output(format!(
                        "wingbeat {} diverged when re-simulated for the record",
                        w.index
                    ))
                })?;
                let keep = if w.index + 1 == n {
                    r.samples.len()
                } else {
                    r.head
                };
                Ok(r.samples[..keep].to_vec())
            })
            .collect::<Result<_, _>>()?;
        let mut states = vec![progress.initial.clone()];
        states.extend(parts.into_iter().flatten());
        // A state without a feather state (the initial one) has its feathers at rest: as many
        // zeros as the flyer has vane segments and feathers (from the flyer, not from a later
        // sample: a flight stopped in its first wingbeat has no other sample).
        let (segments, feathers) = match &flight.flyer.aero {
            Some(spec) => {
                let aero = spec
                    .compile::<f64>(&flight.flyer.model)
                    .map_err(|e| SynthError::Output(format!("the flyer's feathers: {e}")))?;
                (aero.feathers.segment_count(), aero.feathers.feathers.len())
            }
            None => (0, 0),
        };
        let samples = states
            .into_iter()
            .map(|s| {
                let (bend, twist) = match s.feathers {
                    Some(f) => (f.bend, f.twist),
                    None => (vec![0.0; segments], vec![0.0; feathers]),
                };
                FlightSample {
                    t: s.t,
                    q: s.q,
                    v: s.v,
                    bend,
                    twist,
                }
            })
            .collect();
        let wingbeats = progress
            .wingbeats
            .iter()
            .map(|w| WingbeatSummary {
                index: w.index,
                t_start: w.t_start,
                t_end: w.t_end,
                terms: w.verified.terms.as_array(),
                energy: w.verified.energy,
            })
            .collect();
        Ok(FlightRecord { samples, wingbeats })
    }

    /// Flies from `progress` until the end of the path, a failure, the stop flag, or
    /// `max_wingbeats` accepted wingbeats in all (counting those already in `progress`).
    pub fn fly(
        &mut self,
        progress: &mut FlightProgress,
        max_wingbeats: Option<usize>,
        observer: &mut dyn FlightObserver,
    ) -> Result<FlightEnd, SynthError> {
        let flight = self.flight;
        let length = flight.path.length();
        loop {
            if let Some(last) = progress.wingbeats.last() {
                // Within one wingbeat's travel of the end (or past it).
                let travel = (last.s_end - last.s_start).max(0.0);
                if last.s_end >= length - travel - 1e-9 {
                    return Ok(FlightEnd::Complete);
                }
            }
            let index = progress.wingbeats.len();
            if max_wingbeats.is_some_and(|n| index >= n) {
                return Ok(FlightEnd::MaxWingbeats);
            }
            if self
                .stop
                .is_some_and(|s| s.load(std::sync::atomic::Ordering::Relaxed))
            {
                return Ok(FlightEnd::Interrupted);
            }
            observer.wingbeat_started(index);
            let guess = progress.guess(flight);
            // Pushes due at this wingbeat: after the previous wingbeat's start, by this one's.
            let after = progress
                .wingbeats
                .last()
                .map_or(f64::NEG_INFINITY, |w| w.t_start);
            for p in &self.pushes {
                if after < p.t && p.t <= progress.next.t_start {
                    p.apply(&mut progress.next.state);
                }
            }
            let start = progress.next.clone();
            let carry = match (self.settings.method, self.settings.population.carry) {
                (Method::Population, true) => progress.carry.clone(),
                _ => None,
            };
            let refine = self.refine;
            let result = match self.controller.as_deref_mut() {
                Some(c) if refine => {
                    // The controller's decision as the optimization's start (a carried
                    // proposal is re-centred there).
                    let state = start.state.state();
                    let decision = c.decide(flight, &start, &state, progress.s)?;
                    let (params, mut record) = (decision.params, decision.record);
                    if let Some(o) = record.as_object_mut() {
                        o.insert("refined".into(), serde_json::Value::Bool(true));
                    }
                    let r =
                        self.wingbeat_carried(index, &start, &params, carry.as_ref(), &mut |r| {
                            observer.generation(index, r)
                        })?;
                    match r {
                        BeatResult::Accepted(mut a) => {
                            a.controller = Some(record);
                            BeatResult::Accepted(a)
                        }
                        other => other,
                    }
                }
                Some(c) => controlled_wingbeat(
                    c,
                    flight,
                    &self.opts,
                    &self.verify,
                    index,
                    &start,
                    progress.s,
                )?,
                None => self.wingbeat_carried(index, &start, &guess, carry.as_ref(), &mut |r| {
                    observer.generation(index, r)
                })?,
            };
            let accepted = match result {
                BeatResult::Interrupted => return Ok(FlightEnd::Interrupted),
                BeatResult::Diverged { evaluations } => {
                    return Ok(FlightEnd::CannotFollow {
                        message: format!(
                            "the bird cannot follow: at t = {:.3} s, s = {:.2} m of {:.2} m, \
                             because every candidate wingbeat diverged ({evaluations} evaluated)",
                            start.t_start, progress.s, length
                        ),
                    });
                }
                BeatResult::Accepted(a) => a,
            };
            let failure = self.accept(progress, &start, &accepted);
            observer.wingbeat_accepted(progress, &accepted)?;
            if let Some(message) = failure {
                return Ok(FlightEnd::CannotFollow { message });
            }
        }
    }

    /// Appends `a` to `progress` and moves its start to the next wingbeat; returns the failure
    /// message when the verified wingbeat breaks a `[optimize.failure]` limit.
    fn accept(
        &self,
        progress: &mut FlightProgress,
        start: &BeatStart,
        a: &Accepted,
    ) -> Option<String> {
        let flight = self.flight;
        let w = &a.winner;
        let end = nalgebra::Vector3::from(w.verified.end_position);
        let s_end = flight.path.closest_s(&end, Some(progress.s));
        let p = flight.path.position(s_end);
        let off_path = (end - p).norm();
        let below_path = p.z - end.z;
        let t_end = w.resim.outcome.t1;
        progress.wingbeats.push(WingbeatEntry {
            index: a.index,
            seed: a.seed,
            attempts: a.attempts,
            t_sim_start: start.state.t,
            t_start: start.t_start,
            t_end,
            params: w.params,
            s_start: progress.s,
            start_energy: a.start_energy,
            optimized: w.backend.clone(),
            verified: w.verified.clone(),
            gap: w.gap.clone(),
            s_end,
            off_path,
            below_path,
            evaluations: a.evaluations,
            generations: a.generations,
            stopped: a.stopped,
            verified_candidates: a.verified_candidates,
            verdict: a.verdict,
            controller: a.controller.clone(),
        });
        progress.timing.push(Timing {
            index: a.index,
            wall_s: a.wall_s,
            evaluations_per_s: a.evaluations as f64 / a.wall_s.max(1e-9),
        });
        progress.starts.push(start.clone());
        progress.next = BeatStart {
            t_start: t_end,
            prev: Some(w.params),
            state: w.resim.branch.clone(),
        };
        progress.s = s_end;
        progress.carry = a.carry.clone();
        let f = &self.settings.failure;
        let length = flight.path.length();
        let e = w.verified.energy;
        let because = if e > f.max_energy {
            format!("E exceeds optimize.failure.max_energy = {}", f.max_energy)
        } else if below_path > f.max_below_path {
            format!(
                "the trunk is {below_path:.2} m below the path (optimize.failure.max_below_path = {} m)",
                f.max_below_path
            )
        } else if off_path > f.max_off_path {
            format!(
                "the trunk is {off_path:.2} m from the path (optimize.failure.max_off_path = {} m)",
                f.max_off_path
            )
        } else {
            return None;
        };
        Some(format!(
            "the bird cannot follow: at t = {t_end:.3} s, s = {s_end:.2} m of {length:.2} m, \
             E = {e:.4e}, because {because}"
        ))
    }
}
