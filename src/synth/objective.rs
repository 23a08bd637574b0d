//! The optimizer's view of one wingbeat: x ∈ [0, 1]^27 → E, a whole generation per call, scored by
//! the [`BatchEvaluator`] against the wingbeat's shared [`BeatSetup`].

use crate::farm::{BatchEvaluator, BeatSetup};
use crate::optimize::{BatchObjective, OptimizeError};
use crate::wingbeat::{N_PARAMS, WingbeatParams};

/// E of candidate wingbeats from `setup` on `evaluator`'s backend (+∞ for a diverged or invalid
/// candidate).
pub struct WingbeatObjective<'e, 'a> {
    pub evaluator: &'e mut BatchEvaluator,
    pub setup: BeatSetup<'a>,
}

/// The parameters of row `x` as given (a row outside [0, 1] is scored invalid, E = +∞, by the
/// evaluator rather than clamped here).
pub fn params_of(x: &[f64]) -> WingbeatParams {
    let mut p = WingbeatParams::neutral();
    for (k, v) in p.values.iter_mut().enumerate() {
        *v = x.get(k).copied().unwrap_or(f64::NAN);
    }
    p
}

impl BatchObjective for WingbeatObjective<'_, '_> {
    fn dim(&self) -> usize {
        N_PARAMS
    }

    fn evaluate(&mut self, xs: &[Vec<f64>]) -> Result<Vec<f64>, OptimizeError> {
        let params: Vec<WingbeatParams> = xs.iter().map(|x| params_of(x)).collect();
        let scores = self
            .evaluator
            .evaluate(&self.setup, &params)
            .map_err(|e| OptimizeError::Objective(e.to_string()))?;
        Ok(scores.iter().map(|s| s.energy).collect())
    }
}
