//! The plain simulation loop behind `wingfarm simulate` (and Python's `wingfarm.simulate`):
//! `steps` steps of [`Runner::step`] from a start state, with PD control toward a repeated
//! wingbeat when parameters are given.

use crate::reference::State;
use crate::reference::integrate::set_prescribed;
use crate::scene::Flyer;
use crate::wingbeat::WingbeatParams;

use super::{Beats, FlightError, RunOptions, Runner};

impl Runner<f64> {
    /// The runner of a plain simulation: PD control toward wingbeat `params` repeated from
    /// t_i = 0 when given (else zero joint torques on the PD joints).
    pub fn repeating(
        flyer: &Flyer,
        opts: &RunOptions,
        params: Option<&WingbeatParams>,
    ) -> Result<Self, FlightError> {
        let beats = params.map(|p| Beats {
            prev: None,
            cur: p,
            t_start: 0.0,
        });
        Runner::new(flyer, opts, beats)
    }
}

/// The most steps one plain simulation takes (`wingfarm simulate`, Python's `wingfarm.simulate`):
/// 10 000 s at Δt = 1 ms. Each step is a CSV row or a row of arrays (≈ 1 kB for a bird), so a
/// mistyped duration or step is refused rather than filling the disk or the memory.
pub const MAX_STEPS: u64 = 10_000_000;

/// Why a plain simulation stopped early.
#[derive(Debug, thiserror::Error)]
pub enum SimulateError<E> {
    /// The state became non-finite or ran away at step `step` (1-based), time `t` (s).
    #[error("the state diverged (non-finite or runaway) at step {step} (t = {t} s)")]
    Diverged { step: u64, t: f64 },
    /// The observer failed (e.g. writing a row).
    #[error("{0}")]
    Observer(E),
}

/// Runs `runner` (e.g. [`Runner::repeating`]) for `steps` steps from `start` on the f64
/// reference; prescribed joints are first put on their motion at `start.t`, as the simulator
/// keeps them. `on_state` sees that start state, then the state after every step; its error
/// stops the run. Returns the last state.
pub fn simulate<E>(
    runner: &mut Runner<f64>,
    start: State<f64>,
    steps: u64,
    on_state: &mut dyn FnMut(&State<f64>) -> Result<(), E>,
) -> Result<State<f64>, SimulateError<E>> {
    let mut state = start;
    set_prescribed(&runner.sim.mech, state.t, &mut state.q, &mut state.v, None);
    on_state(&state).map_err(SimulateError::Observer)?;
    for k in 0..steps {
        if !runner.step(&mut state) {
            return Err(SimulateError::Diverged {
                step: k + 1,
                t: state.t,
            });
        }
        on_state(&state).map_err(SimulateError::Observer)?;
    }
    Ok(state)
}
