//! Flight on the reference: one wingbeat simulated and scored (what the optimizer calls and the
//! GPU farm mirrors), and the plain aerodynamic simulation loop behind `wingfarm simulate`.
//!
//! One step is the ordered list of stages (same names as the shaders):
//!
//! ```text
//! kinematics → feathers → aero → control → dynamics → integrate      (each derivative evaluation,
//!                                                                      inside Simulator::step_with)
//! feathers (first-order bend/twist, exact over Δt)                    (once per step)
//! kinematics at the new state → objective (ω, forearm τ in the upstroke, feather b_j)
//! ```
//!
//! The force side of a derivative evaluation is the pair (aero, control): aerodynamics (feather
//! frames and overlap, then segment lift and drag, [`AeroForces`]) add body forces, then the PD controller
//! ([`WingbeatController`], toward the blend of the previous and current wingbeat's targets)
//! adds joint torques. [`Runner::step`] is one step; [`evaluate_wingbeat`] runs a wingbeat from
//! a start state to its end time, accumulates the objective ([`ObjectiveAccumulator`]) and
//! finalizes it against the merging path back onto the desired path.
//!
//! With [`RunOptions::aero_held`] (`rk4:DT:held`) only a step's first derivative evaluation runs
//! stages feathers and aero; the later ones reuse its body-frame aerodynamic forces
//! ([`AeroForces::set_held`]), bracketed by [`AeroForces::begin_step`] / [`AeroForces::end_step`]
//! in [`Runner::step`].
//!
//! A step whose state is non-finite or runs away (|v_i| > [`RUNAWAY_VELOCITY`],
//! |q_i| > [`RUNAWAY_POSITION`]) ends the wingbeat as [`Status::Diverged`] with E = +∞.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use serde::Serialize;

use crate::aero::{AeroError, AeroForces, FeatherState, WindSpec};
use crate::control::WingbeatController;
use crate::model::Model;
use crate::objective::{
    FinalizeContext, MergeConfig, ObjectiveAccumulator, ObjectiveTerms, Path, TrunkState, Weights,
    merging_path,
};
use crate::reference::mechanism::real;
use crate::reference::{
    Integrator, Kinematics, Mechanism, Real, Scheme, Simulator, State, kinematics,
};
use crate::scene::{Flight, Flyer};
use crate::wingbeat::{TargetsError, WingbeatParams};

pub mod mirror;
mod simulate;
pub use simulate::{MAX_STEPS, SimulateError, simulate};

/// A generalized velocity above this (rad/s or m/s) counts as diverged.
pub const RUNAWAY_VELOCITY: f64 = 1e6;
/// A generalized position above this (rad or m) counts as diverged.
pub const RUNAWAY_POSITION: f64 = 1e9;

/// A flight that cannot be set up (the scene loader rules these out for loaded scenes).
#[derive(Debug, thiserror::Error)]
pub enum FlightError {
    #[error(transparent)]
    Aero(#[from] AeroError),
    #[error(transparent)]
    Targets(#[from] TargetsError),
    #[error("{0}")]
    Invalid(String),
}

/// Version of the simulated physics (reference dynamics, aerodynamics, control, objective):
/// raised whenever a change alters what a wingbeat simulates to, so that stored results built
/// with another version (a wingbeat database) are refused rather than mixed in.
pub const PHYSICS_VERSION: u32 = 1;

/// How to run a flyer.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Time step, s.
    pub dt: f64,
    pub integrator: Integrator,
    /// Aerodynamic forces and feather equilibria held over each step ([`Scheme::aero_held`]).
    pub aero_held: bool,
    /// Aerodynamics on (when the flyer has `[aero]`).
    pub aero: bool,
    /// Wind (replaces the bird's `[aero.wind]`).
    pub wind: WindSpec,
}

impl RunOptions {
    /// The integrator and time step.
    pub fn scheme(&self) -> Scheme {
        Scheme {
            integrator: self.integrator,
            dt: self.dt,
            aero_held: self.aero_held,
        }
    }

    /// These options with `scheme`'s integrator and time step.
    pub fn with_scheme(&self, scheme: Scheme) -> Self {
        Self {
            integrator: scheme.integrator,
            dt: scheme.dt,
            aero_held: scheme.aero_held,
            ..self.clone()
        }
    }

    /// The flight scene's time step, integrator and wind, aerodynamics on.
    pub fn of_flight(f: &Flight) -> Self {
        Self {
            dt: f.dt,
            integrator: f.integrator,
            aero_held: f.aero_held,
            aero: true,
            wind: f.wind.clone(),
        }
    }
}

/// The wingbeat a controller follows: previous and current parameters and the transition time
/// t_i (s) at which the current wingbeat starts.
#[derive(Clone, Copy, Debug)]
pub struct Beats<'a> {
    pub prev: Option<&'a WingbeatParams>,
    pub cur: &'a WingbeatParams,
    pub t_start: f64,
}

/// The stepping machinery of one flyer, reused across steps (and candidates): simulator,
/// aerodynamics with the feather state, controller, and the kinematics of the latest state.
#[derive(Clone, Debug)]
pub struct Runner<T: Real> {
    pub sim: Simulator<T>,
    pub aero: Option<AeroForces<T>>,
    pub control: Option<WingbeatController<T>>,
    /// Kinematics at the state after the latest step (for the objective).
    pub kin: Kinematics<T>,
}

impl<T: Real> Runner<T> {
    /// Builds the runner; `beats` gives the PD controller its wingbeat (`None`: zero torques on
    /// the PD joints, e.g. prescribed kinematics or a passive glide).
    pub fn new(
        flyer: &Flyer,
        opts: &RunOptions,
        beats: Option<Beats<'_>>,
    ) -> Result<Self, FlightError> {
        let model = &flyer.model;
        let aero = match (&flyer.aero, opts.aero) {
            (Some(spec), true) => {
                let mut spec = spec.clone();
                spec.wind = opts.wind.clone();
                let mut aero = AeroForces::new(model, &spec)?;
                aero.set_held(opts.aero_held);
                Some(aero)
            }
            _ => None,
        };
        let control = match beats {
            None => None,
            Some(b) => {
                let config = flyer.wingbeat.as_ref().ok_or_else(|| {
                    FlightError::Invalid(format!(
                        "{} has no [wingbeat] section: it takes no wingbeat parameters",
                        model.name
                    ))
                })?;
                Some(WingbeatController::new(
                    model, config, b.prev, b.cur, b.t_start,
                )?)
            }
        };
        Ok(Self {
            sim: Simulator::new(model, opts.integrator, opts.dt),
            aero,
            control,
            kin: Kinematics::new(model.bodies.len()),
        })
    }

    /// One step of Δt: (kinematics → feathers → aero → control → dynamics → integrate) per
    /// derivative evaluation, then the feathers' first-order update over Δt, then the kinematics
    /// of the new state. Returns false when the new state diverged.
    #[inline]
    pub fn step(&mut self, state: &mut State<T>) -> bool {
        // The force side of a derivative evaluation: stage feathers + aero (body forces), then
        // stage control (joint torques), both added into the zeroed buffers.
        if let Some(a) = self.aero.as_mut() {
            a.begin_step();
        }
        let mut forces = (self.aero.as_mut(), self.control.as_mut());
        self.sim.step_with(state, &mut forces);
        if let Some(a) = self.aero.as_mut() {
            a.end_step();
            a.update_feathers(self.sim.dt);
        }
        if diverged(state) {
            return false;
        }
        kinematics(&self.sim.mech, &mut self.kin, &state.q, &state.v);
        true
    }

    /// Objective sample at the state after the latest [`Runner::step`]: trunk ω, forearm-twist
    /// torques with the upstroke flag, feather backward speeds.
    #[inline]
    pub fn observe(&mut self, state: &State<T>, acc: &mut ObjectiveAccumulator<T>) {
        let dt = self.sim.dt;
        let omega = self.kin.vel[0].ang;
        let (tau, up) = match &self.control {
            Some(c) => (
                c.forearm_torques(state.t, &state.q, &state.v),
                c.targets.is_upstroke(state.t),
            ),
            None => ([T::zero(); 2], false),
        };
        let b: &[T] = match self.aero.as_mut() {
            Some(a) => a.backward_speeds(&self.kin, state.t, &state.q),
            None => &[],
        };
        acc.update(dt, &omega, tau, up, b);
    }

    /// The trunk (root body: centre of mass, its velocity, orientation) at `state`, in f64.
    pub fn trunk(&mut self, state: &State<T>) -> TrunkState {
        kinematics(&self.sim.mech, &mut self.kin, &state.q, &state.v);
        trunk_of(&self.sim.mech, &self.kin)
    }
}

/// Whether a state is non-finite or has run away.
pub fn diverged<T: Real>(state: &State<T>) -> bool {
    let (lv, lq) = (real::<T>(RUNAWAY_VELOCITY), real::<T>(RUNAWAY_POSITION));
    !state.is_finite()
        || state.v.iter().any(|x| x.abs() > lv)
        || state.q.iter().any(|x| x.abs() > lq)
}

fn f64_of<T: Real>(x: T) -> f64 {
    nalgebra::try_convert::<T, f64>(x).unwrap_or(f64::NAN)
}

/// The root body's centre of mass, its world velocity and the body orientation, from kinematics.
pub fn trunk_of<T: Real>(mech: &Mechanism<T>, kin: &Kinematics<T>) -> TrunkState {
    let com = mech.bodies[0].com;
    let v3 = |v: Vector3<T>| v.map(f64_of);
    let r: Matrix3<f64> = kin.world_rot[0].map(f64_of);
    TrunkState {
        pos: v3(kin.point_world(0, &com)),
        vel: v3(kin.point_velocity_world(0, &com)),
        rot: UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
    }
}

/// How a wingbeat ended.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum Status {
    Ok,
    /// The state became non-finite or ran away after `step` steps, at time `t` (s).
    Diverged {
        step: usize,
        t: f64,
    },
}

/// The result of one wingbeat.
#[derive(Clone, Debug)]
pub struct WingbeatOutcome {
    pub status: Status,
    /// The six unweighted terms (all +∞ when diverged).
    pub terms: ObjectiveTerms,
    /// E = Σ w·E_term (+∞ when diverged).
    pub energy: f64,
    /// Start t0 and end t1 of the simulated interval, s.
    pub t0: f64,
    pub t1: f64,
    /// Steps taken.
    pub steps: usize,
    /// The state at t1 (or at divergence), f64.
    pub end: State<f64>,
    /// The feathers' bend and twist at t1 (`None` without feathered aerodynamics).
    pub end_feathers: Option<FeatherState<f64>>,
    /// The trunk at t0 and at t1.
    pub start_trunk: TrunkState,
    pub end_trunk: TrunkState,
    /// s1 on the merging path (NaN when diverged).
    pub s1: f64,
    /// Arclength on the desired path where the merging path rejoins it, m.
    pub s_join: f64,
}

/// One wingbeat to evaluate.
#[derive(Clone, Debug)]
pub struct WingbeatJob<'a> {
    pub flyer: &'a Flyer,
    pub opts: &'a RunOptions,
    /// Start state (at `t_start − t_b` when a previous wingbeat is blended in).
    pub start: &'a State<f64>,
    /// The feathers' bend and twist at the start (`None`: unbent, as at the start of a flight).
    pub start_feathers: Option<&'a FeatherState<f64>>,
    /// Parameters (previous, current) and t_i; `None` for a prescribed-kinematics flyer.
    pub beats: Option<Beats<'a>>,
    /// Interval length for a flyer without wingbeat parameters, s.
    pub prescribed_duration: f64,
    /// The desired path p(s), v(s) (the merging path is built from the start state).
    pub path: &'a Path,
    pub weights: &'a Weights,
}

impl<'a> WingbeatJob<'a> {
    /// The first wingbeat of a flight scene from its initial state: parameters `params` (for a
    /// flyer with `[wingbeat]`), the flight's path, time step, integrator and wind, the bird's
    /// weights.
    pub fn first_of_flight(
        flight: &'a Flight,
        opts: &'a RunOptions,
        params: Option<&'a WingbeatParams>,
    ) -> Self {
        Self {
            flyer: &flight.flyer,
            opts,
            start: &flight.initial,
            start_feathers: None,
            beats: params.map(|p| Beats {
                prev: None,
                cur: p,
                t_start: flight.initial.t,
            }),
            prescribed_duration: flight.prescribed_beat_duration(),
            path: &flight.path,
            weights: &flight.flyer.weights,
        }
    }
}

/// What [`evaluate_wingbeat`] calls after every step: the state and the feathers (if any).
pub type StepObserver<'o, T> = dyn FnMut(&State<T>, Option<&FeatherState<T>>) + 'o;

/// Simulates one wingbeat in scalar type `T` and scores it (Wu & Popović §5.1): from the start
/// state to the wingbeat's end t1 = t_i + T (or start + `prescribed_duration`), round((t1 − t0)/Δt)
/// steps of [`Runner::step`], the objective sampled after each; then finalized against the
/// merging path from the start trunk. `observe` sees the state and the feathers after every
/// step (e.g. to write a trajectory); it is not called for a diverged state.
pub fn evaluate_wingbeat<T: Real>(
    job: &WingbeatJob<'_>,
    observe: &mut StepObserver<'_, T>,
) -> Result<WingbeatOutcome, FlightError> {
    let model: &Model = &job.flyer.model;
    if job.flyer.wingbeat.is_some() && job.beats.is_none() {
        return Err(FlightError::Invalid(format!(
            "{} has a [wingbeat] section: evaluating it needs wingbeat parameters",
            model.name
        )));
    }
    let mut runner = Runner::<T>::new(job.flyer, job.opts, job.beats)?;
    if let (Some(a), Some(f)) = (runner.aero.as_mut(), job.start_feathers) {
        let f: FeatherState<T> = f.cast();
        if f.bend.len() != a.feather_state.bend.len()
            || f.twist.len() != a.feather_state.twist.len()
        {
            return Err(FlightError::Invalid(format!(
                "start feathers have {} segments and {} feathers; {} has {} and {}",
                f.bend.len(),
                f.twist.len(),
                model.name,
                a.feather_state.bend.len(),
                a.feather_state.twist.len()
            )));
        }
        a.feather_state = f;
    }
    let t0 = job.start.t;
    let t1 = match &runner.control {
        Some(c) => f64_of(c.targets.t_end()),
        None => t0 + job.prescribed_duration,
    };
    let dt = job.opts.dt;
    let steps = ((t1 - t0) / dt).round().max(1.0) as usize;
    let mut state: State<T> = job.start.cast();
    let start_trunk = runner.trunk(&state);
    let merge = merging_path(
        job.path,
        &start_trunk.pos,
        &start_trunk.vel,
        None,
        &MergeConfig::default(),
    );
    let mut acc = ObjectiveAccumulator::<T>::new();
    for k in 0..steps {
        if !runner.step(&mut state) {
            let end: State<f64> = state.cast();
            let inf = f64::INFINITY;
            return Ok(WingbeatOutcome {
                status: Status::Diverged {
                    step: k + 1,
                    t: f64_of(state.t),
                },
                terms: ObjectiveTerms::INFINITE,
                energy: inf,
                t0,
                t1,
                steps: k + 1,
                end,
                end_feathers: None,
                start_trunk,
                end_trunk: TrunkState {
                    pos: Vector3::repeat(f64::NAN),
                    vel: Vector3::repeat(f64::NAN),
                    rot: UnitQuaternion::identity(),
                },
                s1: f64::NAN,
                s_join: merge.s_join,
            });
        }
        runner.observe(&state, &mut acc);
        observe(&state, runner.aero.as_ref().map(|a| &a.feather_state));
    }
    let end_trunk = trunk_of(&runner.sim.mech, &runner.kin);
    let acc: ObjectiveAccumulator<f64> = acc.cast();
    let (eval, energy) = score_accumulated(
        job,
        &merge.path,
        &acc,
        &start_trunk,
        &end_trunk,
        f64_of(state.t),
    );
    Ok(WingbeatOutcome {
        status: Status::Ok,
        terms: eval.terms,
        energy,
        t0,
        t1,
        steps,
        end: state.cast(),
        end_feathers: runner.aero.as_ref().map(|a| a.feather_state.cast()),
        start_trunk,
        end_trunk,
        s1: eval.s1,
        s_join: merge.s_join,
    })
}

/// A starting point for a bird's wingbeat parameters (`wingfarm params FLIGHT --default`):
/// every parameter at the middle of its range (0.5), except the tail, which is held straight and
/// closed: tail bend and tail twist at the value whose target is 0° (u = −lo/(hi − lo) of the
/// joint's limits, clamped to [0, 1]), tail spread at 0 (its lower limit, folded). A spread tail
/// yaws the rigid fan link of the Wu & Popović presets (the feathers fan symmetrically, the link
/// cannot), which would make a symmetric wingbeat asymmetric; a bent tail pitches the bird within
/// one wingbeat. On the bundled cruise flights this lowers E by a factor 1.5 to 8 against all 0.5.
pub fn default_params(flyer: &Flyer) -> WingbeatParams {
    use crate::wingbeat::params::{TAIL_BEND_DOWN, TAIL_BEND_UP, TAIL_SPREAD, TAIL_TWIST};
    let mut p = WingbeatParams::neutral();
    let zero_at = |joint: &str| {
        flyer
            .model
            .bodies
            .iter()
            .find(|b| b.joint.name == joint)
            .and_then(|b| b.joint.limit)
            .filter(|(lo, hi)| hi > lo)
            .map_or(0.5, |(lo, hi)| (-lo / (hi - lo)).clamp(0.0, 1.0))
    };
    let bend = zero_at("tail_bend");
    p[TAIL_BEND_UP] = bend;
    p[TAIL_BEND_DOWN] = bend;
    p[TAIL_TWIST] = zero_at("tail_twist");
    p[TAIL_SPREAD] = 0.0;
    p
}

/// The six terms and E of a simulated wingbeat from its accumulated samples `acc`, the trunk at
/// its start and at its end time `t1` (s), against the merging path `merge_path` (what
/// [`evaluate_wingbeat`] and the GPU farm share).
pub fn score_accumulated(
    job: &WingbeatJob<'_>,
    merge_path: &Path,
    acc: &ObjectiveAccumulator<f64>,
    start_trunk: &TrunkState,
    end_trunk: &TrunkState,
    t1: f64,
) -> (crate::objective::Evaluation, f64) {
    let model = &job.flyer.model;
    let wind = job
        .opts
        .wind
        .compile::<f64>()
        .map_or(Vector3::zeros(), |w| w.velocity(t1));
    let ctx = FinalizeContext {
        path: merge_path,
        hint: None,
        mass: model.total_mass(),
        gravity: model.gravity,
        wind,
        weights: job.weights,
    };
    let eval = acc.finalize(&ctx, start_trunk, end_trunk);
    let energy = eval.terms.weighted(job.weights);
    (eval, energy)
}
