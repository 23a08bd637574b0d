//! Whole candidate wingbeats on the device: the `gpu` backend of the batch evaluator.
//!
//! Host side of one batch: decode each candidate's parameters (its duration, downstroke
//! fractions, blend half-width and step count), build the timeline (wind that varies in time, the
//! previous wingbeat's targets), upload each candidate's start state, feathers and own wind, run
//! the flight kernel K steps per dispatch, read back states, feathers and objective accumulators,
//! and finalize the six terms against each candidate's merging path in f64 exactly as the
//! reference does.
//!
//! Mixed batches: candidates of one flyer and time step carry their own setup — parameters, start
//! state, feathers, steady wind, path, clock, integrator — in their beat words, and what varies in
//! time in a timeline: the gusts and the previous wingbeat's targets per half step. Candidates
//! whose timelines are equal ([`same_timeline`]: the same gusts read at the same times, the same
//! previous wingbeat on the same clock) share one; a dispatch holds up to [`MAX_TIMELINES`] of
//! them, so a batch of points that differ in everything runs in one dispatch sequence per
//! [`MAX_TIMELINES`] distinct timelines. The kernel's wind is the timeline's gusts (−0.0, the
//! identity of f32 addition, without gusts) plus the candidate's own steady wind `w_c`: a
//! candidate sees exactly the f32 wind it would see alone, so its score does not depend on its
//! neighbours.
//!
//! Precision: the kernels are f32. Each start state is uploaded with the trunk moved to the
//! origin (the dynamics are invariant to a translation: uniform gravity and wind, no ground), so
//! the positions the device works with stay small; the offset is added back in f64.

use nalgebra::Vector3;

use super::batch::{BuildTimes, GpuBatch};
use super::context::{GpuContext, GpuError};
use crate::farm::evaluator::{BeatSetup, Candidate, Score, ScoreStatus, invalid_reason};
use crate::farm::layout::{
    BEAT_AERO_HELD, BEAT_CLOCK0, BEAT_HAS_PREV, BEAT_INTEGRATOR, BEAT_STRIDE, BEAT_TIMELINE,
    BEAT_WIND, MAX_TIMELINES, OBJECTIVE_STRIDE, STATUS_OK,
};
use crate::farm::pack_flight::{
    FlightPack, beat_steps, beat_words, pack_flyer, timeline_words_with,
};
use crate::flight::{score_accumulated, trunk_of};
use crate::model::JointKind;
use crate::objective::{MergeConfig, ObjectiveAccumulator, Path, TrunkState, merging_path};
use crate::reference::{Integrator, Kinematics, Mechanism, State, kinematics};
use crate::wingbeat::{Beat, WingbeatParams};

/// Most candidates one device batch holds; larger populations are split.
pub const MAX_BATCH: usize = 16384;

/// Steps per dispatch asked of the device (fewer where the adapter cuts invocations short).
pub const STEPS_PER_DISPATCH: u32 = 64;

/// The flight kernels of one flyer and time step, built once and reused for every batch.
pub struct GpuFlight {
    batch: GpuBatch,
    pack: FlightPack,
    /// What the batch was built for: model name, time step bits, capacity, timeline steps.
    key: (String, u64),
    capacity: usize,
    max_steps: usize,
    mech: Mechanism<f64>,
    kin: Kinematics<f64>,
}

/// Time spent in one batch, s.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct BatchTimes {
    pub upload: f64,
    pub dispatch: f64,
    pub readback: f64,
    /// Host-side finalization (merging path, terms) and decoding.
    pub host: f64,
    /// Kernel dispatches.
    pub dispatches: u64,
    /// Device batches (each a sequence of dispatches over the same candidates).
    pub batches: u64,
    /// Batches run again with fewer steps per dispatch because a candidate ran out of the
    /// adapter's loop budget ([`GpuError::LoopBudget`]).
    pub loop_budget_reruns: u64,
}

/// The kernels integrate with semi-implicit Euler or RK4 only (the integrator codes of
/// [`Integrator`]): any other scheme is refused rather than run as something else.
fn gpu_integrator(setup: &BeatSetup<'_>) -> Result<(), GpuError> {
    match setup.opts.integrator {
        Integrator::Euler | Integrator::Rk4 => Ok(()),
        other => Err(GpuError::Unsupported(format!(
            "{}: integrator {other:?}: the GPU flight kernels have euler and rk4 only (use the cpu \
             backend)",
            setup.flyer.model.name
        ))),
    }
}

impl GpuFlight {
    /// Builds the kernels for `setup`'s flyer and time step with room for `n` candidates.
    pub fn new(ctx: &GpuContext, setup: &BeatSetup<'_>, n: usize) -> Result<Self, GpuError> {
        gpu_integrator(setup)?;
        let mut pack = pack_flyer(setup.flyer).map_err(|e| GpuError::Unsupported(e.to_string()))?;
        pack.set_dt(setup.opts.dt);
        let capacity = n.clamp(64, MAX_BATCH).next_power_of_two().min(MAX_BATCH);
        let max_steps = Self::steps_to_allocate(setup);
        let model = &setup.flyer.model;
        let batch = GpuBatch::new_flight(ctx, model, &pack, capacity, max_steps)?;
        Ok(Self {
            batch,
            pack,
            key: Self::key_of(setup),
            capacity,
            max_steps,
            mech: Mechanism::new(model),
            kin: Kinematics::new(model.bodies.len()),
        })
    }

    /// Most steps per dispatch for `integrator` ([`GpuBatch::max_steps_per_dispatch`]).
    pub fn steps_per_dispatch(&self, integrator: Integrator) -> u32 {
        self.batch.max_steps_per_dispatch(integrator)
    }

    /// Overrides the calibrated steps per dispatch ([`GpuBatch::set_max_steps_per_dispatch`]):
    /// for tests of the loop-budget guard, which then runs a cut batch again in dispatches of
    /// half as many steps.
    pub fn set_steps_per_dispatch(&mut self, integrator: Integrator, steps: u32) {
        self.batch.set_max_steps_per_dispatch(integrator, steps);
    }

    /// Where the build of these kernels went.
    pub fn build_times(&self) -> BuildTimes {
        self.batch.build_times
    }

    /// The flyer and time step these kernels were built for: candidates of another flyer or
    /// time step need other kernels. (A flyer is known by its model's name: variants of one
    /// flyer must be named apart.)
    pub fn key_of(setup: &BeatSetup<'_>) -> (String, u64) {
        (setup.flyer.model.name.clone(), setup.opts.dt.to_bits())
    }

    /// What these kernels were built for ([`Self::key_of`]).
    pub fn key(&self) -> &(String, u64) {
        &self.key
    }

    /// Steps of the longest wingbeat `setup` can ask for (the slowest beat from the start).
    pub fn steps_needed(setup: &BeatSetup<'_>) -> usize {
        let c = setup
            .flyer
            .wingbeat
            .as_ref()
            .map_or(1.0, |c| c.duration_max);
        ((setup.t_start + c - setup.start.t) / setup.opts.dt).ceil() as usize + 2
    }

    /// The timeline to allocate: enough for `setup` and for any later wingbeat of the flight,
    /// which starts at most a blend half-width t_b ≤ blend_fraction·T_max before its t_i (so that
    /// the kernels are not rebuilt from the second wingbeat on).
    fn steps_to_allocate(setup: &BeatSetup<'_>) -> usize {
        let later = setup.flyer.wingbeat.as_ref().map_or(0, |c| {
            (c.duration_max * (1.0 + c.blend_fraction) / setup.opts.dt).ceil() as usize + 2
        });
        Self::steps_needed(setup).max(later)
    }

    /// Whether these kernels serve `setup` with `n` candidates per device batch.
    pub fn fits(&self, setup: &BeatSetup<'_>, n: usize) -> bool {
        self.key == Self::key_of(setup)
            && Self::steps_needed(setup) <= self.max_steps
            && (n <= self.capacity || self.capacity == MAX_BATCH)
    }

    /// Scores `params` (any number: split into device batches) against the one `setup`, adding
    /// the time split to `times`.
    pub fn evaluate(
        &mut self,
        setup: &BeatSetup<'_>,
        params: &[WingbeatParams],
        times: &mut BatchTimes,
    ) -> Result<Vec<Score>, GpuError> {
        let cands: Vec<Candidate<'_>> = params
            .iter()
            .map(|p| Candidate {
                setup: *setup,
                params: p,
            })
            .collect();
        self.evaluate_mixed(&cands, times)
    }

    /// Scores candidates that each carry their own setup (all of this flyer and time step: see
    /// [`Self::fits`]), in order: in device batches of up to the capacity and [`MAX_TIMELINES`]
    /// distinct timelines; see the module docs.
    pub fn evaluate_mixed(
        &mut self,
        cands: &[Candidate<'_>],
        times: &mut BatchTimes,
    ) -> Result<Vec<Score>, GpuError> {
        let (_, timeline) = timelines_of(cands);
        // Candidates of one timeline next to each other (stable), then cut into device batches.
        let mut order: Vec<usize> = (0..cands.len()).collect();
        order.sort_by_key(|&i| timeline[i]);
        let mut out: Vec<Option<Score>> = vec![None; cands.len()];
        let mut start = 0;
        while start < order.len() {
            let mut end = start;
            let mut distinct = 0;
            while end < order.len() && end - start < self.capacity {
                let new = end == start || timeline[order[end]] != timeline[order[end - 1]];
                if new && distinct == MAX_TIMELINES {
                    break;
                }
                distinct += usize::from(new);
                end += 1;
            }
            let chunk = &order[start..end];
            let batch: Vec<Candidate<'_>> = chunk.iter().map(|&i| cands[i]).collect();
            let scores = self.evaluate_chunk(&batch, times)?;
            for (&i, s) in chunk.iter().zip(scores) {
                out[i] = Some(s);
            }
            start = end;
        }
        Ok(out
            .into_iter()
            .map(|s| s.expect("every candidate scored"))
            .collect())
    }

    /// One device batch: at most the capacity and [`MAX_TIMELINES`] distinct timelines.
    fn evaluate_chunk(
        &mut self,
        cands: &[Candidate<'_>],
        times: &mut BatchTimes,
    ) -> Result<Vec<Score>, GpuError> {
        let clock = std::time::Instant::now();
        times.batches += 1;
        let shared = &cands[0].setup;
        let model = &shared.flyer.model;
        let config = shared.flyer.wingbeat.as_ref().ok_or_else(|| {
            GpuError::Unsupported(format!("{}: no [wingbeat] section", model.name))
        })?;
        let dt = shared.opts.dt;
        for cand in cands {
            gpu_integrator(&cand.setup)?;
        }
        let (reps, slot) = timelines_of(cands);
        // Invalid candidates are not simulated: a neutral stand-in keeps the batch dense.
        let neutral = WingbeatParams::neutral();
        let mut words = vec![0f32; cands.len() * BEAT_STRIDE];
        let mut steps = Vec::with_capacity(cands.len());
        for (c, cand) in cands.iter().enumerate() {
            let setup = &cand.setup;
            let p = if invalid_reason(cand.params).is_none() {
                cand.params
            } else {
                &neutral
            };
            let (n, t_b) = beat_steps(config, setup.prev, p, setup.start.t, setup.t_start, dt);
            let w = &mut words[c * BEAT_STRIDE..(c + 1) * BEAT_STRIDE];
            beat_words(&Beat::new(p, config), t_b, n, w);
            w[BEAT_WIND..BEAT_WIND + 3].copy_from_slice(&setup.opts.wind.uniform.map(|x| x as f32));
            w[BEAT_CLOCK0] = (setup.start.t - setup.t_start) as f32;
            w[BEAT_TIMELINE] = slot[c] as f32;
            w[BEAT_HAS_PREV] = if setup.prev.is_some() { 1.0 } else { 0.0 };
            w[BEAT_INTEGRATOR] = setup.opts.integrator as u32 as f32;
            w[BEAT_AERO_HELD] = if setup.opts.aero_held { 1.0 } else { 0.0 };
            steps.push(n);
        }
        let max_steps = *steps.iter().max().unwrap_or(&1);
        let mut timelines = Vec::with_capacity(reps.len());
        for (k, &r) in reps.iter().enumerate() {
            let setup = &cands[r].setup;
            let longest = (0..cands.len())
                .filter(|&c| slot[c] == k)
                .map(|c| steps[c])
                .max()
                .unwrap_or(1);
            timelines.push(timeline_of(setup, config, longest)?);
        }
        // Dispatches sized for the costliest scheme of the chunk.
        let integrator = if cands
            .iter()
            .any(|c| c.setup.opts.integrator == Integrator::Rk4)
        {
            Integrator::Rk4
        } else {
            Integrator::Euler
        };

        // Each start state with its free root moved to the origin.
        let offsets: Vec<Vector3<f64>> = cands.iter().map(|c| root_offset(&c.setup)).collect();
        let starts: Vec<State<f32>> = cands
            .iter()
            .zip(&offsets)
            .map(|(c, offset)| {
                let mut start: State<f32> = c.setup.start.cast();
                for k in 0..3 {
                    start.q[k] = (c.setup.start.q[k] - offset[k]) as f32;
                }
                start
            })
            .collect();
        let n = cands.len();
        let c32 = |v: &Vec<f64>| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
        let feathers: Vec<Option<(Vec<f32>, Vec<f32>)>> = cands
            .iter()
            .map(|c| {
                c.setup
                    .start_feathers
                    .map(|f| (c32(&f.bend), c32(&f.twist)))
            })
            .collect();
        self.batch.upload_flight(&words, timelines);
        times.upload += clock.elapsed().as_secs_f64();
        loop {
            let clock = std::time::Instant::now();
            self.batch.upload(&starts, None);
            self.batch
                .reset_flight_each(n, &|c| feathers[c].as_ref().map(|(b, t)| (&b[..], &t[..])));
            times.upload += clock.elapsed().as_secs_f64();

            let clock = std::time::Instant::now();
            let run = self.batch.run_until(
                n,
                max_steps as u32,
                dt as f32,
                0.0, // each candidate's clock is its own (BEAT_CLOCK0)
                integrator,
                STEPS_PER_DISPATCH,
                &|c| steps[c] as u32,
            );
            times.dispatch += clock.elapsed().as_secs_f64();
            match run {
                // Cut short by the loop budget: the whole batch again from its start, in shorter
                // dispatches (the calibration's candidate at rest took fewer loop iterations).
                Err(GpuError::LoopBudget { .. })
                    if self.batch.halve_steps_per_dispatch(integrator) =>
                {
                    times.loop_budget_reruns += 1;
                }
                run => {
                    times.dispatches += run? as u64;
                    break;
                }
            }
        }

        let clock = std::time::Instant::now();
        let back = self.batch.download_flight(n, 0.0)?;
        times.readback += clock.elapsed().as_secs_f64();

        let clock = std::time::Instant::now();
        // The start trunk and merging path of the latest start and path (one for a shared setup).
        let mut merge_of: Option<(*const State<f64>, *const Path, TrunkState, Path)> = None;
        let mut scores = Vec::with_capacity(n);
        for (c, b) in back.into_iter().enumerate() {
            let setup = &cands[c].setup;
            if let Some(reason) = invalid_reason(cands[c].params) {
                scores.push(Score::invalid(setup, reason));
                continue;
            }
            let t1 = setup.start.t + b.steps as f64 * dt;
            let mut end: State<f64> = b.state.cast();
            end.t = t1;
            for k in 0..3 {
                end.q[k] += offsets[c][k];
            }
            if b.status != STATUS_OK {
                scores.push(Score::diverged(end, b.steps as usize, t1));
                continue;
            }
            let key = (setup.start as *const State<f64>, setup.path as *const Path);
            if merge_of.as_ref().is_none_or(|m| (m.0, m.1) != key) {
                let start_trunk = self.trunk(setup.start);
                let merge = merging_path(
                    setup.path,
                    &start_trunk.pos,
                    &start_trunk.vel,
                    None,
                    &MergeConfig::default(),
                );
                merge_of = Some((key.0, key.1, start_trunk, merge.path));
            }
            let (_, _, start_trunk, merge_path) = merge_of.as_ref().expect("set above");
            let start_trunk = *start_trunk;
            let job = setup.job(&neutral);
            let end_trunk = self.trunk(&end);
            let acc = accumulator(&b.objective, b.steps as f64 * dt, self.pack.n_feathers());
            let (eval, energy) =
                score_accumulated(&job, merge_path, &acc, &start_trunk, &end_trunk, t1);
            let f64s = |v: &[f32]| v.iter().map(|&x| x as f64).collect::<Vec<f64>>();
            scores.push(Score {
                status: ScoreStatus::Ok,
                terms: eval.terms,
                energy,
                end,
                end_trunk,
                end_feathers: Some(crate::aero::FeatherState {
                    bend: f64s(&b.bend),
                    twist: f64s(&b.twist),
                    bend_eq: vec![0.0; b.bend.len()],
                    twist_eq: vec![0.0; b.twist.len()],
                }),
                steps: b.steps as usize,
            });
        }
        times.host += clock.elapsed().as_secs_f64();
        Ok(scores)
    }

    fn trunk(&mut self, s: &State<f64>) -> TrunkState {
        kinematics(&self.mech, &mut self.kin, &s.q, &s.v);
        trunk_of(&self.mech, &self.kin)
    }
}

/// Whether candidates of `a` and `b` (one flyer and time step) have equal timelines
/// ([`timeline_of`]): their gusts are the same and read at the same times (the same start time),
/// or neither has gusts; and neither has a previous wingbeat, or both the same one on the same
/// clock (start time and t_i). Their steady winds, integrators and everything else are their own.
pub fn same_timeline(a: &BeatSetup<'_>, b: &BeatSetup<'_>) -> bool {
    let same_t = |x: f64, y: f64| x.to_bits() == y.to_bits();
    let (ga, gb) = (&a.opts.wind.gusts, &b.opts.wind.gusts);
    let gusts = (ga.is_empty() && gb.is_empty()) || (ga == gb && same_t(a.start.t, b.start.t));
    let prev = match (a.prev, b.prev) {
        (None, None) => true,
        (Some(p), Some(q)) => {
            p.values.map(f64::to_bits) == q.values.map(f64::to_bits)
                && same_t(a.start.t, b.start.t)
                && same_t(a.t_start, b.t_start)
        }
        _ => false,
    };
    gusts && prev
}

/// The distinct timelines of `cands` (the index of the first candidate with each, in order of
/// appearance) and each candidate's (an index into the first list).
fn timelines_of(cands: &[Candidate<'_>]) -> (Vec<usize>, Vec<usize>) {
    let mut reps: Vec<usize> = Vec::new();
    let mut of = Vec::with_capacity(cands.len());
    for (i, c) in cands.iter().enumerate() {
        match reps
            .iter()
            .position(|&r| same_timeline(&cands[r].setup, &c.setup))
        {
            Some(k) => of.push(k),
            None => {
                of.push(reps.len());
                reps.push(i);
            }
        }
    }
    (reps, of)
}

/// The timeline of `setup` over `steps` steps from its start: its gusts (the wind less its steady
/// part, which is each candidate's own) and its previous wingbeat's targets.
fn timeline_of(
    setup: &BeatSetup<'_>,
    config: &crate::wingbeat::WingbeatConfig,
    steps: usize,
) -> Result<Vec<f32>, GpuError> {
    let w = &setup.opts.wind;
    let gusts = if w.gusts.is_empty() {
        None
    } else {
        let only = crate::aero::WindSpec {
            uniform: [0.0; 3],
            gusts: w.gusts.clone(),
        };
        Some(
            only.compile::<f64>()
                .map_err(|e| GpuError::Unsupported(e.to_string()))?,
        )
    };
    let prev = setup.prev.map(|p| Beat::<f64>::new(p, config));
    Ok(timeline_words_with(
        gusts.as_ref(),
        prev.as_ref(),
        setup.start.t,
        setup.t_start,
        setup.opts.dt,
        steps,
    ))
}

/// The translation coordinates of a free root (zero for other roots): the device runs the
/// candidates from the start state shifted by −offset.
fn root_offset(setup: &BeatSetup<'_>) -> Vector3<f64> {
    match setup.flyer.model.bodies.first().map(|b| &b.joint.kind) {
        Some(JointKind::Free) => Vector3::new(setup.start.q[0], setup.start.q[1], setup.start.q[2]),
        _ => Vector3::zeros(),
    }
}

/// The reference's accumulator from the device's words (src/farm/layout.rs OBJECTIVE_STRIDE).
fn accumulator(
    w: &[f32; OBJECTIVE_STRIDE],
    elapsed: f64,
    feathers: usize,
) -> ObjectiveAccumulator<f64> {
    let f = |i: usize| w[i] as f64;
    ObjectiveAccumulator {
        omega_integral: f(0),
        omega_max: f(1),
        tau2_integral: [f(2), f(3)],
        tau2_max: [f(4), f(5)],
        backward2_integral: f(6),
        feathers,
        elapsed,
    }
}
