//! Population annealing with a CMA-ES-style proposal: the main optimizer.
//!
//! A population of N members (x_i, E_i) anneals from temperature T₀ toward 0; β = 1/T.
//! Generation 0 evaluates x₀ and N − 1 points x₀ + s₀·z (z ~ N(0, I), s₀ = `init_spread`), folded
//! into [0, 1]. Every later generation is one batch of N evaluations:
//!
//! 1. **Proposal.** With the shape C = Q Λ Qᵀ (eigen-decomposition, `nalgebra`), A = Q Λ^½ and
//!    the global scale σ: y_i = fold(x_i + σ z̃_i), z̃_i = A z_i, z_i ~ N(0, I). `fold` reflects
//!    at 0 and 1 (v ↦ v mod 2, then 2 − v above 1), which keeps the proposal symmetric, so the
//!    Metropolis test stays exact; C learns from the unfolded z̃, so the bounds never distort it.
//! 2. **Metropolis.** y_i replaces x_i with probability min(1, exp(−(E(y_i) − E(x_i))/T));
//!    an infinite E(y_i) is never accepted, a finite one always replaces an infinite E(x_i).
//! 3. **Step size.** With a the acceptance rate and a* = `target_acceptance` (0.234, optimal for
//!    random-walk Metropolis; near T = 0 this is the 1/5 success rule of evolution strategies):
//!    σ ← σ · exp(η (a − a*)), η = `step_adaptation`; σ₀ = `init_spread`.
//! 4. **Shape (CMA-ES rank-μ update).** From the μ accepted steps:
//!    C ← (1 − c) C + (c/μ) Σ_accepted z̃ z̃ᵀ, c = min(1/2, r · 2μ/((d + 2)² + μ)) with
//!    r = `covariance_rate` (r = 1: the CMA-ES rank-μ rate), then C ← d · C / tr C so σ alone
//!    carries the scale; C₀ = I. Accepted steps are longer along valleys than across them, so C
//!    learns scales and correlations of the landscape.
//! 5. **Cooling.** Adaptive (default): the next β′ = β + Δβ takes the largest Δβ whose
//!    incremental weights w_i = exp(−Δβ (E_i − E_min)) keep the effective sample size
//!    ESS = (Σw)²/Σw² ≥ `ess_fraction` · N_finite, with T′ ≥ `fastest_cooling` · T (bisection on
//!    Δβ). Geometric: T′ = `cooling` · T. Infinite E_i get w_i = 0.
//! 6. **Resampling.** Systematic resampling of N members by the normalised w̄ of step 5 (the
//!    population-annealing step),
//!    then **elitism**: the best point of this run replaces the worst member if it was lost.
//!
//! **Stopping** (checked between generations, in this order): the interrupt flag, best ≤
//! `target`, `max_evaluations` spent (the last batch is cut to fit), `max_generations`, and a
//! stall: no relative improvement beyond `stall_tolerance` of this run's best for
//! `stall_generations` generations, or a mean proposal step below `min_step`. A stall starts an
//! **IPOP restart** while `restarts` remain and the budget holds a new initial population: the
//! population grows by `restart_growth` and is re-initialised around x₀ (as in IPOP-CMA-ES); the
//! top list and best value carry over. Deterministic in `seed`.

use std::sync::atomic::AtomicBool;

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

use super::paper::metropolis;
use super::{
    BatchObjective, GenerationReport, OptimizeError, OptimizeResult, Record, StopReason,
    check_start, check_target_keep, interrupted,
};

/// How the temperature falls between generations.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum Schedule {
    /// The largest drop that keeps the effective sample size ≥ `ess_fraction` · N.
    #[default]
    Adaptive,
    /// T ← `cooling` · T every generation.
    Geometric,
}

/// Settings of [`population_annealing`]. Defaults fit the bird: 27 parameters, a few thousand
/// expensive evaluations per wingbeat.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct AnnealSettings {
    /// Members N of the population = candidates per batch (≥ 2). Default 64.
    pub population: usize,
    /// Evaluation budget of the whole run, restarts included (≥ `population`). Default 4000.
    pub max_evaluations: usize,
    /// Generation limit, initial populations included (≥ 1). Default 1000.
    pub max_generations: usize,
    /// Standard deviation of the initial population around x₀, and the initial proposal scale σ₀
    /// (parameter units, [0, 1] scale; in (0, 1]). Default 0.1.
    pub init_spread: f64,
    /// Initial temperature T₀ (objective units). Unset: the standard deviation of the finite
    /// initial values (1 when fewer than two differ).
    pub initial_temperature: Option<f64>,
    /// Cooling schedule: "adaptive" (default) or "geometric".
    pub schedule: Schedule,
    /// Adaptive schedule: effective sample size to keep after reweighting, as a fraction of the
    /// finite members, in (0, 1). Default 0.5.
    pub ess_fraction: f64,
    /// Adaptive schedule: smallest allowed T′/T per generation, in (0, 1]. Default 0.5.
    pub fastest_cooling: f64,
    /// Geometric schedule: T′/T per generation, in (0, 1]. Default 0.9.
    pub cooling: f64,
    /// Acceptance rate a* the step size σ steers toward, in (0, 1). Default 0.234.
    pub target_acceptance: f64,
    /// Learning rate η of σ ← σ · exp(η (a − a*)) (≥ 0; 0 freezes σ). Default 1.
    pub step_adaptation: f64,
    /// Multiplier r of the CMA-ES rank-μ learning rate of the proposal shape C (≥ 0; 0 keeps
    /// C = I). Default 1.
    pub covariance_rate: f64,
    /// Generations without improvement that count as a stall (≥ 1). Default 30.
    pub stall_generations: usize,
    /// Relative improvement of the run's best below which a generation does not count as
    /// improving (≥ 0). Default 1e-9.
    pub stall_tolerance: f64,
    /// Proposal scale σ (the mean standard deviation per parameter, parameter units) below which
    /// the run counts as stalled (≥ 0). Default 1e-12.
    pub min_step: f64,
    /// IPOP restarts allowed after a stall (0: none). Default 0: the bird's budget fits one run.
    pub restarts: usize,
    /// Population growth factor per restart (≥ 1). Default 2.
    pub restart_growth: f64,
    /// Stop as soon as the best value is ≤ target (objective units). Unset: no target.
    pub target: Option<f64>,
    /// How many best distinct candidates the result keeps (≥ 1). Default 4.
    pub keep: usize,
}

impl Default for AnnealSettings {
    fn default() -> Self {
        AnnealSettings {
            population: 64,
            max_evaluations: 4000,
            max_generations: 1000,
            init_spread: 0.1,
            initial_temperature: None,
            schedule: Schedule::Adaptive,
            ess_fraction: 0.5,
            fastest_cooling: 0.5,
            cooling: 0.9,
            target_acceptance: 0.234,
            step_adaptation: 1.0,
            covariance_rate: 1.0,
            stall_generations: 30,
            stall_tolerance: 1e-9,
            min_step: 1e-12,
            restarts: 0,
            restart_growth: 2.0,
            target: None,
            keep: 4,
        }
    }
}

/// Checks `lo < v < hi` (open) or `lo ≤ v ≤ hi` (closed) and names the field otherwise.
fn in_range(
    name: &str,
    v: f64,
    lo: f64,
    hi: f64,
    open_lo: bool,
    open_hi: bool,
) -> Result<(), String> {
    let ok_lo = if open_lo { v > lo } else { v >= lo };
    let ok_hi = if open_hi { v < hi } else { v <= hi };
    if ok_lo && ok_hi && v.is_finite() {
        Ok(())
    } else {
        let (l, r) = (
            if open_lo { '(' } else { '[' },
            if open_hi { ')' } else { ']' },
        );
        Err(format!("{name} = {v} must be in {l}{lo}, {hi}{r}"))
    }
}

impl AnnealSettings {
    /// Checks every field's range; the error names the field.
    pub fn validate(&self) -> Result<(), String> {
        if self.population < 2 {
            return Err(format!(
                "population = {} must be at least 2",
                self.population
            ));
        }
        if self.max_evaluations < self.population {
            return Err(format!(
                "max_evaluations = {} must be at least population = {}",
                self.max_evaluations, self.population
            ));
        }
        if self.max_generations == 0 {
            return Err("max_generations must be at least 1".into());
        }
        in_range("init_spread", self.init_spread, 0.0, 1.0, true, false)?;
        if let Some(t) = self.initial_temperature {
            in_range("initial_temperature", t, 0.0, f64::MAX, true, false)?;
        }
        in_range("ess_fraction", self.ess_fraction, 0.0, 1.0, true, true)?;
        in_range(
            "fastest_cooling",
            self.fastest_cooling,
            0.0,
            1.0,
            true,
            false,
        )?;
        in_range("cooling", self.cooling, 0.0, 1.0, true, false)?;
        in_range(
            "target_acceptance",
            self.target_acceptance,
            0.0,
            1.0,
            true,
            true,
        )?;
        in_range(
            "step_adaptation",
            self.step_adaptation,
            0.0,
            f64::MAX,
            false,
            false,
        )?;
        in_range(
            "covariance_rate",
            self.covariance_rate,
            0.0,
            f64::MAX,
            false,
            false,
        )?;
        if self.stall_generations == 0 {
            return Err("stall_generations must be at least 1".into());
        }
        in_range(
            "stall_tolerance",
            self.stall_tolerance,
            0.0,
            f64::MAX,
            false,
            false,
        )?;
        in_range("min_step", self.min_step, 0.0, f64::MAX, false, false)?;
        in_range(
            "restart_growth",
            self.restart_growth,
            1.0,
            f64::MAX,
            false,
            false,
        )?;
        check_target_keep(self.target, self.keep)
    }
}

/// Runs population annealing from `x0` (see the module docs). `stop` is checked between
/// generations; `on_generation` sees every generation's report. Deterministic in `seed`.
pub fn population_annealing(
    obj: &mut dyn BatchObjective,
    x0: &[f64],
    settings: &AnnealSettings,
    seed: u64,
    stop: Option<&AtomicBool>,
    on_generation: &mut dyn FnMut(&GenerationReport),
) -> Result<OptimizeResult, OptimizeError> {
    settings.validate().map_err(OptimizeError::Settings)?;
    check_start(obj.dim(), x0)?;
    let mut rng = StdRng::seed_from_u64(seed);
    let mut record = Record::new(settings.keep, on_generation);
    let mut size = settings.population;
    let mut restart = 0;
    loop {
        let mut pop = Population::start(obj, x0, size, settings, &mut rng, &mut record, restart)?;
        let reason = loop {
            if let Some(reason) = pop.stop_reason(settings, &record, stop) {
                break reason;
            }
            pop.generation(obj, settings, &mut rng, &mut record, restart)?;
        };
        let next = (size as f64 * settings.restart_growth).ceil() as usize;
        let room = settings.max_evaluations - record.evaluations >= next
            && record.history.len() < settings.max_generations;
        if reason != StopReason::Stalled || restart == settings.restarts || !room {
            return Ok(record.finish(x0, reason));
        }
        restart += 1;
        size = next;
    }
}

/// A population member: its point and value.
#[derive(Clone)]
struct Member {
    x: Vec<f64>,
    e: f64,
}

/// One run's population and its adapted proposal.
struct Population {
    members: Vec<Member>,
    temperature: f64,
    /// σ, the global proposal scale (parameter units).
    sigma: f64,
    /// C, the proposal shape, normalised to tr C = d.
    cov: DMatrix<f64>,
    /// The best member of this run (for elitism and the stall test).
    best: Member,
    since_improvement: usize,
}

impl Population {
    /// Generation 0: x₀ and `size − 1` points around it, evaluated and reported.
    fn start(
        obj: &mut dyn BatchObjective,
        x0: &[f64],
        size: usize,
        s: &AnnealSettings,
        rng: &mut StdRng,
        record: &mut Record,
        restart: usize,
    ) -> Result<Self, OptimizeError> {
        let d = x0.len();
        let xs: Vec<Vec<f64>> = (0..size)
            .map(|i| match i {
                0 => x0.to_vec(),
                _ => x0
                    .iter()
                    .map(|v| fold(v + s.init_spread * normal(rng)))
                    .collect(),
            })
            .collect();
        let es = record.evaluate(obj, &xs)?;
        let temperature = s.initial_temperature.unwrap_or_else(|| spread(&es));
        let generation_best = es.iter().copied().fold(f64::INFINITY, f64::min);
        let members: Vec<Member> = (xs.into_iter().zip(es))
            .map(|(x, e)| Member { x, e })
            .collect();
        let mut pop = Population {
            best: members[0].clone(),
            members,
            temperature,
            sigma: s.init_spread,
            cov: DMatrix::identity(d, d),
            since_improvement: 0,
        };
        pop.best.e = f64::INFINITY;
        pop.note_best(s.stall_tolerance);
        pop.report(record, restart, generation_best, 1.0);
        Ok(pop)
    }

    fn stop_reason(
        &self,
        s: &AnnealSettings,
        record: &Record,
        stop: Option<&AtomicBool>,
    ) -> Option<StopReason> {
        if interrupted(stop) {
            Some(StopReason::Interrupted)
        } else if s.target.is_some_and(|t| record.best_value() <= t) {
            Some(StopReason::Target)
        } else if record.evaluations >= s.max_evaluations {
            Some(StopReason::Budget)
        } else if record.history.len() >= s.max_generations {
            Some(StopReason::Generations)
        } else if self.since_improvement >= s.stall_generations || self.sigma < s.min_step {
            Some(StopReason::Stalled)
        } else {
            None
        }
    }

    /// One generation: propose, evaluate (one batch), accept, adapt σ and C, cool, resample.
    fn generation(
        &mut self,
        obj: &mut dyn BatchObjective,
        s: &AnnealSettings,
        rng: &mut StdRng,
        record: &mut Record,
        restart: usize,
    ) -> Result<(), OptimizeError> {
        let d = self.cov.nrows();
        let m = self
            .members
            .len()
            .min(s.max_evaluations - record.evaluations);
        let a = sqrt_factor(&self.cov);
        let steps: Vec<DVector<f64>> = (0..m)
            .map(|_| &a * DVector::from_fn(d, |_, _| normal(rng)))
            .collect();
        let proposals: Vec<Vec<f64>> = (self.members.iter().zip(&steps))
            .map(|(p, step)| {
                (0..d)
                    .map(|k| fold(p.x[k] + self.sigma * step[k]))
                    .collect()
            })
            .collect();
        let ey = record.evaluate(obj, &proposals)?;

        let mut accepted = Vec::new();
        for (i, (y, e)) in proposals.into_iter().zip(ey.iter().copied()).enumerate() {
            let member = &mut self.members[i];
            if metropolis(member.e, e, self.temperature, rng) {
                member.x = y;
                member.e = e;
                accepted.push(i);
            }
        }
        let rate = accepted.len() as f64 / m as f64;
        self.sigma *= (s.step_adaptation * (rate - s.target_acceptance)).exp();
        self.learn_covariance(&accepted, &steps, s.covariance_rate);
        self.note_best(s.stall_tolerance);
        self.report(
            record,
            restart,
            ey.iter().copied().fold(f64::INFINITY, f64::min),
            rate,
        );

        let next = match s.schedule {
            Schedule::Adaptive => self.adaptive_temperature(s),
            Schedule::Geometric => self.temperature * s.cooling,
        };
        let weights = self.weights(1.0 / next - 1.0 / self.temperature);
        self.temperature = next;
        if let Some(w) = weights {
            self.resample(&w, rng);
            self.keep_elite();
        }
        Ok(())
    }

    /// Normalised incremental weights w̄_i ∝ exp(−Δβ (E_i − E_min)); None when no E_i is finite.
    fn weights(&self, dbeta: f64) -> Option<Vec<f64>> {
        let emin = self
            .members
            .iter()
            .map(|p| p.e)
            .fold(f64::INFINITY, f64::min);
        if !emin.is_finite() {
            return None;
        }
        let w: Vec<f64> = self
            .members
            .iter()
            .map(|p| (-dbeta * (p.e - emin)).exp())
            .collect();
        let total: f64 = w.iter().sum();
        Some(w.into_iter().map(|v| v / total).collect())
    }

    /// The next temperature of the adaptive schedule (see step 4 of the module docs).
    fn adaptive_temperature(&self, s: &AnnealSettings) -> f64 {
        let finite = self.members.iter().filter(|p| p.e.is_finite()).count();
        let beta = 1.0 / self.temperature;
        let ess_ok = |dbeta: f64| match self.weights(dbeta) {
            Some(w) => 1.0 / w.iter().map(|v| v * v).sum::<f64>() >= s.ess_fraction * finite as f64,
            None => true,
        };
        let max_dbeta = beta / s.fastest_cooling - beta;
        if ess_ok(max_dbeta) {
            return 1.0 / (beta + max_dbeta);
        }
        let (mut lo, mut hi) = (0.0, max_dbeta);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if ess_ok(mid) { lo = mid } else { hi = mid }
        }
        1.0 / (beta + lo)
    }

    /// Rank-μ update from the μ accepted unfolded steps z̃ = A z (the proposal before σ):
    /// C ← (1 − c) C + c/μ Σ z̃ z̃ᵀ with c = min(1/2, r · 2μ/((d + 2)² + μ)) (r =
    /// `covariance_rate`; r = 1 is the CMA-ES rank-μ rate), then C ← d C / tr C.
    fn learn_covariance(&mut self, accepted: &[usize], steps: &[DVector<f64>], rate: f64) {
        if accepted.is_empty() {
            return;
        }
        let (d, mu) = (self.cov.nrows() as f64, accepted.len() as f64);
        let c = (rate * 2.0 * mu / ((d + 2.0).powi(2) + mu)).min(0.5);
        let mut outer = DMatrix::zeros(self.cov.nrows(), self.cov.ncols());
        for &i in accepted {
            outer += &steps[i] * steps[i].transpose();
        }
        self.cov = &self.cov * (1.0 - c) + outer * (c / mu);
        self.cov *= d / self.cov.trace();
    }

    /// Systematic resampling: member j is the one whose cumulative weight interval holds
    /// (u + j)/N · Σw, u uniform in [0, 1) (a zero weight holds no interval).
    fn resample(&mut self, w: &[f64], rng: &mut StdRng) {
        let n = self.members.len();
        let total: f64 = w.iter().sum();
        let u: f64 = rng.random();
        let mut members = Vec::with_capacity(n);
        let (mut i, mut cumulative) = (0, w[0]);
        for j in 0..n {
            let point = (u + j as f64) / n as f64 * total;
            while cumulative <= point && i + 1 < n {
                i += 1;
                cumulative += w[i];
            }
            members.push(self.members[i].clone());
        }
        self.members = members;
    }

    /// Elitism: the run's best replaces the worst member when no member holds it.
    fn keep_elite(&mut self) {
        if !self.best.e.is_finite() || self.members.iter().any(|p| p.x == self.best.x) {
            return;
        }
        let worst = (0..self.members.len())
            .max_by(|&a, &b| self.members[a].e.total_cmp(&self.members[b].e))
            .expect("population is not empty");
        self.members[worst] = self.best.clone();
    }

    /// Updates the run's best from the members and counts generations without an improvement
    /// beyond `tolerance` (relative).
    fn note_best(&mut self, tolerance: f64) {
        let top = (self.members.iter())
            .min_by(|a, b| a.e.total_cmp(&b.e))
            .expect("population is not empty");
        let (e, old) = (top.e, self.best.e);
        let improved = e < old && (!old.is_finite() || old - e > tolerance * old.abs());
        if e < old {
            self.best = top.clone();
        }
        self.since_improvement = if improved {
            0
        } else {
            self.since_improvement + 1
        };
    }

    fn report(&self, record: &mut Record, restart: usize, generation_best: f64, rate: f64) {
        let best_value = record.best_value();
        record.report(GenerationReport {
            generation: record.history.len(),
            restart,
            evaluations: record.evaluations,
            best_value,
            generation_best,
            temperature: self.temperature,
            acceptance_rate: rate,
            step_scale: self.sigma,
        });
    }
}

/// A with A Aᵀ = C: Q Λ^½ from the symmetric eigen-decomposition, eigenvalues floored at
/// 1e-14 · λ_max (and 0) so a flat direction cannot make the factor non-finite.
fn sqrt_factor(cov: &DMatrix<f64>) -> DMatrix<f64> {
    let eig = SymmetricEigen::new(cov.clone());
    let floor = eig.eigenvalues.max().max(0.0) * 1e-14;
    let roots = eig.eigenvalues.map(|l| l.max(floor).sqrt());
    eig.eigenvectors * DMatrix::from_diagonal(&roots)
}

/// The standard deviation of the finite values; 1 when fewer than two differ.
fn spread(es: &[f64]) -> f64 {
    let finite: Vec<f64> = es.iter().copied().filter(|e| e.is_finite()).collect();
    let n = finite.len() as f64;
    let mean = finite.iter().sum::<f64>() / n;
    let sd = (finite.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n).sqrt();
    if sd > 0.0 && sd.is_finite() { sd } else { 1.0 }
}

/// Folds v into [0, 1] by reflection at both bounds.
fn fold(v: f64) -> f64 {
    let r = v.rem_euclid(2.0);
    if r > 1.0 { 2.0 - r } else { r }
}

/// A standard normal sample (Box–Muller).
fn normal(rng: &mut StdRng) -> f64 {
    let u1 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::fold;

    #[test]
    fn fold_reflects_into_the_unit_interval() {
        for (v, want) in [
            (-0.2, 0.2),
            (1.3, 0.7),
            (2.5, 0.5),
            (-1.25, 0.75),
            (0.4, 0.4),
        ] {
            assert!((fold(v) - want).abs() < 1e-12, "fold({v}) = {}", fold(v));
        }
    }
}
