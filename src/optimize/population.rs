//! Population annealing: the main optimizer, stepped by [`PopulationAnnealing::ask`] and
//! [`PopulationAnnealing::tell`] (one batch per generation); [`population_annealing`] is the loop
//! over them that scores each batch on a [`BatchObjective`].
//!
//! A population of N members (x_i, E_i) at temperature T (β = 1/T); failed candidates have
//! E = ∞ and Boltzmann weight 0. Each generation is one batch of N evaluations, and each
//! generation's population is drawn from the scored candidates by **Boltzmann resampling**:
//!
//! - **Weights.** w_k = exp(−(E_k − E_min)/T) / Σ_j exp(−(E_j − E_min)/T) ([`boltzmann_weights`];
//!   T = 0: uniform over the candidates at E_min), with effective sample size
//!   ESS = 1/Σ w_k² ([`effective_sample_size`]).
//! - **Temperature.** Adaptive (default): T is the temperature at which the weights keep
//!   ESS = `ess_fraction` · N_finite ([`ess_temperature`], bisection on β; the annealing schedule
//!   set by the population, as in adaptive population annealing). As the population contracts,
//!   its spread of E and so T fall toward 0. Geometric: T_g = `cooling` · T_{g−1}, T₀ =
//!   `initial_temperature` or the standard deviation of the first batch's finite E.
//! - **Resampling.** Systematic ([`systematic_resample`]): N members, candidate k chosen
//!   n_k ∈ {⌊N w_k⌋, ⌈N w_k⌉} times.
//!
//! The move between generations is the `proposal`:
//!
//! **`proposal = "cma"` (default): a Gaussian fitted to the resampled population, adapted as in
//! CMA-ES** (Hansen 2016, "The CMA Evolution Strategy: A Tutorial", with the resampling counts as
//! recombination weights ŵ_k = n_k/N and μ_eff = 1/Σ ŵ_k²). Candidates
//! x_k = fold(m + σ A z_k), z_k ~ N(0, I), A Aᵀ = C (eigen-decomposition, `nalgebra`); in the first
//! generation of a run m = x₀ and x₁ = x₀. With y_k = (x_k − m)/σ (the folded candidate, so the
//! bounds shorten steps rather than distort them), n = d:
//! - m′ = Σ ŵ_k x_k, the mean of the resampled population; ȳ = (m′ − m)/σ;
//! - p_σ ← (1 − c_σ) p_σ + √(c_σ(2 − c_σ)μ_eff) C^{−½} ȳ;
//!   σ ← σ exp((c_σ/d_σ)(‖p_σ‖/E‖N(0, I)‖ − 1)) (cumulative step-size adaptation);
//! - p_c ← (1 − c_c) p_c + h_σ √(c_c(2 − c_c)μ_eff) ȳ, h_σ = [‖p_σ‖/√(1 − (1 − c_σ)^{2(g+1)}) <
//!   (1.4 + 2/(n + 1)) E‖N(0, I)‖];
//! - C ← (1 − c₁ − c_μ(1 − α)) C + c₁ (p_c p_cᵀ + (1 − h_σ) c_c(2 − c_c) C) + c_μ Σ ŵ_k y_k y_kᵀ
//!   − c_μ α Σ w⁻_k y°_k y°_kᵀ (rank-one, rank-μ and, with `active`, the active update of
//!   Jastrebski & Arnold 2006: the hot end of the population, w⁻ = the Boltzmann weights of −E at
//!   their own ESS temperature, y°_k = y_k √n/‖C^{−½} y_k‖, α as in Hansen 2016 eq. 53; α = 0
//!   without `active`);
//! - c_σ = (μ_eff + 2)/(n + μ_eff + 5), d_σ = 1 + 2 max(0, √((μ_eff − 1)/(n + 1)) − 1) + c_σ,
//!   c_c = (4 + μ_eff/n)/(n + 4 + 2μ_eff/n), c₁ = r · 2/((n + 1.3)² + μ_eff),
//!   c_μ = min(1 − c₁, r · 2(μ_eff − 2 + 1/μ_eff)/((n + 2)² + μ_eff)), r = `covariance_rate`.
//!
//! Boltzmann weights at the ESS temperature take the place of CMA-ES's rank weights: the
//! selection pressure is the same every generation (μ_eff ≈ `ess_fraction` · N), and the members
//! that survive resampling are those a population at temperature T keeps.
//!
//! **`proposal = "walk"`: a Metropolis random walk per member** (the previous default). Member i
//! proposes y_i = fold(x_i + σ A z_i) and keeps it with probability min(1, exp(−(E(y_i) −
//! E(x_i))/T)); σ ← σ exp(η (a − a*)) steers the acceptance rate a toward a* =
//! `target_acceptance` (η = `step_adaptation`); C ← (1 − c) C + (c/μ) Σ_accepted ỹ ỹᵀ (ỹ = A z
//! unfolded, c = min(1/2, r · 2μ/((d + 2)² + μ)), then C ← d C/tr C). The first generation is x₀
//! and x₀ + σ₀ z; later ones cool by Δβ with incremental weights exp(−Δβ (E_i − E_min)): adaptive
//! takes the largest Δβ keeping ESS ≥ `ess_fraction` · N_finite with T′ ≥ `fastest_cooling` · T,
//! geometric T′ = `cooling` · T; then systematic resampling and elitism (the run's best replaces
//! the worst member if it was lost).
//!
//! `fold` reflects at 0 and 1 (v ↦ v mod 2, then 2 − v above 1), keeping every candidate in
//! [0, 1]^d. σ₀ = `init_spread`, C₀ = I, unless the run starts from a [`Carry`] (the previous
//! run's σ, C and population, re-centred at the new x₀; see [`PopulationAnnealing::with_carry`]).
//!
//! **Stopping** (checked after every generation, in this order): best ≤ `target`,
//! `max_evaluations` spent (the last batch is cut to fit), `max_generations`, and a stall: no
//! relative improvement beyond `stall_tolerance` of this run's best for `stall_generations`
//! generations, a step σ·√(tr C/d) below `min_step`, or convergence: the range
//! of E over the generation's candidates at most `converge_tolerance` · |best E|. A stall starts an **IPOP restart** while
//! `restarts` remain and the budget holds a new initial population: the population grows by
//! `restart_growth` and the run starts afresh around x₀ (as in IPOP-CMA-ES); the top list and
//! the best value carry over. The caller may end the run at any time
//! ([`PopulationAnnealing::interrupt`]). Deterministic in `seed`.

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

/// The move between generations (see the module docs).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum Proposal {
    /// A Gaussian around the resampled population's mean, adapted as in CMA-ES.
    #[default]
    Cma,
    /// A Metropolis random walk per member with a learned covariance.
    Walk,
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
    /// The move: "cma" (default) or "walk".
    pub proposal: Proposal,
    /// Cooling schedule: "adaptive" (default) or "geometric".
    pub schedule: Schedule,
    /// Adaptive schedule: effective sample size to keep after reweighting, as a fraction of the
    /// finite members, in (0, 1). Default 0.3 (CMA-ES's μ_eff ≈ 0.3 λ).
    pub ess_fraction: f64,
    /// Adaptive schedule of the walk: smallest allowed T′/T per generation, in (0, 1]. Default 0.5.
    pub fastest_cooling: f64,
    /// Geometric schedule: T′/T per generation, in (0, 1]. Default 0.9.
    pub cooling: f64,
    /// Walk: acceptance rate a* the step size σ steers toward, in (0, 1). Default 0.234.
    pub target_acceptance: f64,
    /// Walk: learning rate η of σ ← σ · exp(η (a − a*)) (≥ 0; 0 freezes σ). Default 1.
    pub step_adaptation: f64,
    /// Multiplier r of the CMA-ES learning rates c₁, c_μ of the proposal shape C (≥ 0; 0 keeps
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
    /// CMA: also learn away from the worst candidates (active CMA, the hot end of the
    /// population; module docs). Default true.
    pub active: bool,
    /// A run has converged (and stops as stalled) when the range of E over a generation's
    /// finite candidates is at most this times |best E| (≥ 0; 0: never). Default 0.
    pub converge_tolerance: f64,
    /// IPOP restarts allowed after a stall (0: none). Default 0: the bird's budget fits one run.
    pub restarts: usize,
    /// Population growth factor per restart (≥ 1). Default 2.
    pub restart_growth: f64,
    /// Stop as soon as the best value is ≤ target (objective units). Unset: no target.
    pub target: Option<f64>,
    /// How many best distinct candidates the result keeps (≥ 1). Default 4.
    pub keep: usize,
    /// Flights: start each wingbeat's run from the previous wingbeat's adapted proposal (σ, C)
    /// and population ([`Carry`]) instead of σ₀ = `init_spread`, C = I. Default true.
    pub carry: bool,
    /// Flights: the carried σ is raised to at least this (parameter units, ≥ 0), so that a
    /// wingbeat that converged tightly does not pin the next one. Default 0.01.
    pub carry_min_spread: f64,
}

impl Default for AnnealSettings {
    fn default() -> Self {
        AnnealSettings {
            population: 64,
            max_evaluations: 4000,
            max_generations: 1000,
            init_spread: 0.1,
            initial_temperature: None,
            proposal: Proposal::Cma,
            schedule: Schedule::Adaptive,
            ess_fraction: 0.3,
            fastest_cooling: 0.5,
            cooling: 0.9,
            target_acceptance: 0.234,
            step_adaptation: 1.0,
            covariance_rate: 1.0,
            stall_generations: 30,
            stall_tolerance: 1e-9,
            min_step: 1e-12,
            active: true,
            converge_tolerance: 0.0,
            restarts: 0,
            restart_growth: 2.0,
            target: None,
            keep: 4,
            carry: true,
            carry_min_spread: 0.01,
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
        if self.stall_generations == 0 {
            return Err("stall_generations must be at least 1".into());
        }
        // The fields that only need to be finite and ≥ 0.
        for (name, v) in [
            ("step_adaptation", self.step_adaptation),
            ("covariance_rate", self.covariance_rate),
            ("stall_tolerance", self.stall_tolerance),
            ("min_step", self.min_step),
            ("converge_tolerance", self.converge_tolerance),
        ] {
            in_range(name, v, 0.0, f64::MAX, false, false)?;
        }
        in_range(
            "carry_min_spread",
            self.carry_min_spread,
            0.0,
            1.0,
            false,
            false,
        )?;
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

/// Runs population annealing from `x0` (see the module docs): [`PopulationAnnealing`] stepped
/// until it stops, each batch scored on `obj`. `stop` is checked between generations;
/// `on_generation` sees every generation's report. Deterministic in `seed`.
pub fn population_annealing(
    obj: &mut dyn BatchObjective,
    x0: &[f64],
    settings: &AnnealSettings,
    seed: u64,
    stop: Option<&AtomicBool>,
    on_generation: &mut dyn FnMut(&GenerationReport),
) -> Result<OptimizeResult, OptimizeError> {
    population_annealing_carried(obj, x0, settings, None, seed, stop, on_generation).map(|r| r.0)
}

/// [`population_annealing`] starting from `carry` when given
/// ([`PopulationAnnealing::with_carry`]); also returns the final [`Carry`].
pub fn population_annealing_carried(
    obj: &mut dyn BatchObjective,
    x0: &[f64],
    settings: &AnnealSettings,
    carry: Option<&Carry>,
    seed: u64,
    stop: Option<&AtomicBool>,
    on_generation: &mut dyn FnMut(&GenerationReport),
) -> Result<(OptimizeResult, Option<Carry>), OptimizeError> {
    settings.validate().map_err(OptimizeError::Settings)?;
    check_start(obj.dim(), x0)?;
    let mut pa = PopulationAnnealing::with_carry(settings, x0, seed, carry)?;
    pa.drive(obj, stop, on_generation)?;
    let carried = pa.carry();
    Ok((pa.result(), carried))
}

/// A run's adapted proposal and population, to start another run from (the next wingbeat of a
/// flight): σ, C and the members' positions. Serialised into flight checkpoints.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Carry {
    /// The proposal scale σ (parameter units).
    pub sigma: f64,
    /// The proposal shape C, d rows of d values.
    pub cov: Vec<Vec<f64>>,
    /// The population's members (points in [0, 1]^d).
    pub members: Vec<Vec<f64>>,
}

impl Carry {
    /// Whether σ, C and the members are all finite: a run whose adaptation broke down (e.g. C
    /// became NaN) has nothing to hand on, and a run started from it would stall at once.
    pub fn is_finite(&self) -> bool {
        self.sigma.is_finite()
            && self.cov.iter().flatten().all(|x| x.is_finite())
            && self.members.iter().flatten().all(|x| x.is_finite())
    }
}

/// A population member: its point and value.
#[derive(Clone, Debug)]
struct Member {
    x: Vec<f64>,
    e: f64,
}

/// The batch handed out by the last [`PopulationAnnealing::ask`], awaiting its values.
struct Pending {
    xs: Vec<Vec<f64>>,
    /// Walk: the unfolded steps A z of each proposal.
    steps: Vec<DVector<f64>>,
}

/// One run (between restarts): the population and its adapted proposal.
struct Run {
    /// Empty until the first generation is told.
    members: Vec<Member>,
    /// N, the members per generation.
    size: usize,
    temperature: f64,
    /// σ, the global proposal scale (parameter units).
    sigma: f64,
    /// C, the proposal shape (walk: normalised to tr C = d).
    cov: DMatrix<f64>,
    /// A with A Aᵀ = C, and C^{−½}.
    factor: DMatrix<f64>,
    inv_sqrt: DMatrix<f64>,
    /// CMA: the mean m and the evolution paths p_σ, p_c.
    mean: DVector<f64>,
    p_sigma: DVector<f64>,
    p_c: DVector<f64>,
    /// Generations told in this run.
    generation: usize,
    /// The first generation's offsets from x₀ (a carried population), if any.
    seeded: Vec<Vec<f64>>,
    /// The best member of this run (for elitism and the stall test).
    best: Member,
    since_improvement: usize,
    /// The range of the last generation's finite E (for the convergence test).
    range: f64,
}

impl Run {
    fn new(x0: &[f64], size: usize, s: &AnnealSettings, carry: Option<&Carry>) -> Self {
        let d = x0.len();
        let (sigma, cov, seeded) = match carry {
            Some(c) => {
                let cov = DMatrix::from_fn(d, d, |i, j| c.cov[i][j]);
                let n = c.members.len() as f64;
                let centre: Vec<f64> = (0..d)
                    .map(|k| c.members.iter().map(|m| m[k]).sum::<f64>() / n)
                    .collect();
                let offsets = (c.members.iter())
                    .map(|m| (0..d).map(|k| m[k] - centre[k]).collect())
                    .collect();
                (c.sigma.max(s.carry_min_spread), cov, offsets)
            }
            None => (s.init_spread, DMatrix::identity(d, d), Vec::new()),
        };
        let (factor, inv_sqrt) = factorize(&cov);
        Run {
            members: Vec::new(),
            size,
            temperature: s.initial_temperature.unwrap_or(f64::INFINITY),
            sigma,
            cov,
            factor,
            inv_sqrt,
            mean: DVector::from_column_slice(x0),
            p_sigma: DVector::zeros(d),
            p_c: DVector::zeros(d),
            generation: 0,
            seeded,
            best: Member {
                x: x0.to_vec(),
                e: f64::INFINITY,
            },
            since_improvement: 0,
            range: f64::INFINITY,
        }
    }

    /// The mean proposal standard deviation per parameter, σ √(tr C / d).
    fn step_scale(&self) -> f64 {
        self.sigma * (self.cov.trace() / self.cov.nrows() as f64).sqrt()
    }

    /// Updates the run's best from `candidates` and counts generations without an improvement
    /// beyond `tolerance` (relative).
    fn note_best<'a>(&mut self, candidates: impl Iterator<Item = (&'a Vec<f64>, f64)>, tol: f64) {
        let top = candidates.min_by(|a, b| a.1.total_cmp(&b.1));
        let old = self.best.e;
        let improved = match top {
            Some((x, e)) if e < old => {
                self.best = Member { x: x.clone(), e };
                !old.is_finite() || old - e > tol * old.abs()
            }
            _ => false,
        };
        self.since_improvement = if improved {
            0
        } else {
            self.since_improvement + 1
        };
    }

    /// The range of this generation's finite E (its distinct candidates, not the resampled
    /// copies), for the convergence test.
    fn note_range(&mut self, es: &[f64]) {
        let finite = es.iter().copied().filter(|e| e.is_finite());
        let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), e| {
            (lo.min(e), hi.max(e))
        });
        self.range = if lo.is_finite() {
            hi - lo
        } else {
            f64::INFINITY
        };
    }
}

/// Population annealing stepped one generation at a time: [`ask`](Self::ask) for a batch,
/// score it, [`tell`](Self::tell) its values, until [`stopped`](Self::stopped) says why it ended;
/// [`population_annealing`] is exactly this loop.
pub struct PopulationAnnealing {
    settings: AnnealSettings,
    x0: Vec<f64>,
    rng: StdRng,
    record: Record,
    restart: usize,
    run: Run,
    pending: Option<Pending>,
    stopped: Option<StopReason>,
}

impl PopulationAnnealing {
    /// A run from `x0` (in [0, 1]^d; d = `x0.len()`), σ₀ = `init_spread`, C = I.
    pub fn new(settings: &AnnealSettings, x0: &[f64], seed: u64) -> Result<Self, OptimizeError> {
        Self::with_carry(settings, x0, seed, None)
    }

    /// A run from `x0` that starts, when `carry` is given, from its σ (at least
    /// `carry_min_spread`) and C, with its population re-centred at x₀ as the first generation
    /// (x₀ itself first). IPOP restarts start afresh (σ₀, C = I), and so does a carry that is not
    /// finite ([`Carry::is_finite`], e.g. from a checkpoint written before [`Self::carry`]
    /// refused to hand one on).
    pub fn with_carry(
        settings: &AnnealSettings,
        x0: &[f64],
        seed: u64,
        carry: Option<&Carry>,
    ) -> Result<Self, OptimizeError> {
        settings.validate().map_err(OptimizeError::Settings)?;
        check_start(x0.len(), x0)?;
        if let Some(c) = carry {
            let d = x0.len();
            let square = c.cov.len() == d && c.cov.iter().all(|r| r.len() == d);
            let members = c.members.iter().all(|m| m.len() == d);
            if !(square && members && c.sigma > 0.0) {
                return Err(OptimizeError::Start(format!(
                    "the carried proposal does not fit dimension {d} (or σ = {} is not positive)",
                    c.sigma
                )));
            }
        }
        Ok(PopulationAnnealing {
            run: Run::new(
                x0,
                settings.population,
                settings,
                carry.filter(|c| c.is_finite()),
            ),
            settings: settings.clone(),
            x0: x0.to_vec(),
            rng: StdRng::seed_from_u64(seed),
            record: Record::new(settings.keep),
            restart: 0,
            pending: None,
            stopped: None,
        })
    }

    /// The next generation's candidates, each in [0, 1]^d (fewer than the population when the
    /// budget is nearly spent; empty once stopped). Asking again before [`tell`](Self::tell)
    /// returns the same batch.
    pub fn ask(&mut self) -> Vec<Vec<f64>> {
        if self.stopped.is_some() {
            return Vec::new();
        }
        if let Some(p) = &self.pending {
            return p.xs.clone();
        }
        let run = &self.run;
        let s = &self.settings;
        let d = self.x0.len();
        let left = s.max_evaluations - self.record.evaluations;
        let first = run.members.is_empty();
        let m = if first { run.size } else { run.size.min(left) };
        let rng = &mut self.rng;
        let mut steps = Vec::with_capacity(m);
        let xs: Vec<Vec<f64>> = (0..m)
            .map(|k| {
                // The centre: x₀ in a first generation, else m (CMA) or member k (walk).
                let centre: &[f64] = match (first, s.proposal) {
                    (true, _) | (false, Proposal::Cma) => run.mean.as_slice(),
                    (false, Proposal::Walk) => &run.members[k].x,
                };
                if first && k == 0 {
                    steps.push(DVector::zeros(d));
                    return centre.to_vec();
                }
                if first && k <= run.seeded.len() {
                    let offset = &run.seeded[k - 1];
                    steps.push(DVector::from_fn(d, |i, _| offset[i] / run.sigma));
                    return (0..d).map(|i| fold(centre[i] + offset[i])).collect();
                }
                let step = &run.factor * DVector::from_fn(d, |_, _| normal(rng));
                let x = (0..d)
                    .map(|i| fold(centre[i] + run.sigma * step[i]))
                    .collect();
                steps.push(step);
                x
            })
            .collect();
        self.pending = Some(Pending {
            xs: xs.clone(),
            steps,
        });
        xs
    }

    /// Takes the values of the last [`ask`](Self::ask)'s batch, in its order (NaN is read as
    /// INFINITY), and moves on one generation: weights, temperature, resampling, the proposal's
    /// adaptation, then the stopping tests (and an IPOP restart when one is due).
    pub fn tell(&mut self, values: &[f64]) -> Result<(), OptimizeError> {
        let Some(pending) = self.pending.take() else {
            return Err(OptimizeError::Objective(
                "tell without a batch asked for".into(),
            ));
        };
        let es = self.record.absorb(&pending.xs, values.to_vec())?;
        let generation_best = es.iter().copied().fold(f64::INFINITY, f64::min);
        let first = self.run.members.is_empty();
        let rate = match (first, self.settings.proposal) {
            (_, Proposal::Cma) => self.tell_cma(pending.xs, &es),
            (true, Proposal::Walk) => self.start_walk(pending.xs, &es),
            (false, Proposal::Walk) => self.tell_walk(pending, &es),
        };
        self.run.generation += 1;
        self.run.note_range(&es);
        let run = &self.run;
        self.record.report(GenerationReport {
            generation: self.record.history.len(),
            restart: self.restart,
            evaluations: self.record.evaluations,
            best_value: self.record.best_value(),
            generation_best,
            temperature: run.temperature,
            acceptance_rate: rate,
            step_scale: run.step_scale(),
        });
        self.check_stop();
        Ok(())
    }

    /// CMA move (module docs): Boltzmann weights at the ESS (or geometric) temperature,
    /// systematic resampling, then m, p_σ, σ, p_c, C from the resampled population. Returns the
    /// fraction of candidates that survived resampling.
    fn tell_cma(&mut self, xs: Vec<Vec<f64>>, es: &[f64]) -> f64 {
        let s = &self.settings;
        let run = &mut self.run;
        run.note_best(xs.iter().zip(es.iter().copied()), s.stall_tolerance);
        run.temperature = match s.schedule {
            Schedule::Adaptive => ess_temperature(es, s.ess_fraction),
            Schedule::Geometric if run.generation == 0 => {
                s.initial_temperature.unwrap_or_else(|| spread(es))
            }
            Schedule::Geometric => run.temperature * s.cooling,
        };
        let Some(w) = boltzmann_weights(es, run.temperature) else {
            // Nothing finite: keep the proposal; the stall test ends the run.
            run.members = (xs.into_iter().zip(es))
                .map(|(x, &e)| Member { x, e })
                .collect();
            return 0.0;
        };
        let picks = systematic_resample(&w, run.size, self.rng.random());
        let mut counts = vec![0usize; xs.len()];
        for &k in &picks {
            counts[k] += 1;
        }
        let n = run.size as f64;
        let what: Vec<f64> = counts.iter().map(|&c| c as f64 / n).collect();
        let mu_eff = 1.0 / what.iter().map(|v| v * v).sum::<f64>();
        let d = self.x0.len();
        let dn = d as f64;
        let old_mean = run.mean.clone();
        let ys: Vec<DVector<f64>> = (xs.iter())
            .map(|x| (DVector::from_column_slice(x) - &old_mean) / run.sigma)
            .collect();
        let y_mean: DVector<f64> = (ys.iter().zip(&what))
            .filter(|(_, w)| **w > 0.0)
            .fold(DVector::zeros(d), |acc, (y, w)| acc + y * *w);
        run.mean = &old_mean + &y_mean * run.sigma;

        let r = s.covariance_rate;
        let c_sigma = (mu_eff + 2.0) / (dn + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (dn + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / dn) / (dn + 4.0 + 2.0 * mu_eff / dn);
        let c_1 = r * 2.0 / ((dn + 1.3).powi(2) + mu_eff);
        let c_mu = (r * 2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((dn + 2.0).powi(2) + mu_eff))
            .clamp(0.0, 1.0 - c_1);
        let chi_n = dn.sqrt() * (1.0 - 1.0 / (4.0 * dn) + 1.0 / (21.0 * dn * dn));

        run.p_sigma = &run.p_sigma * (1.0 - c_sigma)
            + &run.inv_sqrt * &y_mean * (c_sigma * (2.0 - c_sigma) * mu_eff).sqrt();
        let norm = run.p_sigma.norm();
        let g = run.generation as f64 + 1.0;
        let h_sigma =
            norm / (1.0 - (1.0 - c_sigma).powf(2.0 * g)).sqrt() < (1.4 + 2.0 / (dn + 1.0)) * chi_n;
        let h = if h_sigma { 1.0 } else { 0.0 };
        run.p_c = &run.p_c * (1.0 - c_c) + &y_mean * (h * (c_c * (2.0 - c_c) * mu_eff).sqrt());
        let rank_mu = (ys.iter().zip(&what))
            .filter(|(_, w)| **w > 0.0)
            .fold(DMatrix::zeros(d, d), |acc, (y, w)| {
                acc + y * y.transpose() * *w
            });
        let rank_one = &run.p_c * run.p_c.transpose() + &run.cov * ((1.0 - h) * c_c * (2.0 - c_c));
        // Active update: the hot end, the Boltzmann weights of −E at their own ESS temperature.
        let (alpha, active) = match s.active {
            true => hot_end(es, &ys, &run.inv_sqrt, s.ess_fraction, mu_eff, c_1, c_mu),
            false => (0.0, DMatrix::zeros(d, d)),
        };
        run.cov = &run.cov * (1.0 - c_1 - c_mu * (1.0 - alpha)) + rank_one * c_1 + rank_mu * c_mu
            - active * (c_mu * alpha);
        run.cov = (&run.cov + run.cov.transpose()) * 0.5;
        // The exponent is capped at 1 (σ at most × e per generation), as pycma does.
        run.sigma *= ((c_sigma / d_sigma) * (norm / chi_n - 1.0)).min(1.0).exp();
        (run.factor, run.inv_sqrt) = factorize(&run.cov);

        run.members = picks
            .iter()
            .map(|&k| Member {
                x: xs[k].clone(),
                e: es[k],
            })
            .collect();
        counts.iter().filter(|&&c| c > 0).count() as f64 / xs.len() as f64
    }

    /// Walk, first generation: the batch is the population; T₀ from the settings or the spread.
    fn start_walk(&mut self, xs: Vec<Vec<f64>>, es: &[f64]) -> f64 {
        let s = &self.settings;
        let run = &mut self.run;
        run.temperature = s.initial_temperature.unwrap_or_else(|| spread(es));
        run.members = (xs.into_iter().zip(es))
            .map(|(x, &e)| Member { x, e })
            .collect();
        let members = run.members.clone();
        run.note_best(members.iter().map(|m| (&m.x, m.e)), s.stall_tolerance);
        1.0
    }

    /// Walk, later generations: Metropolis per member, σ and C adapted, cooled, resampled.
    /// Returns the acceptance rate.
    fn tell_walk(&mut self, pending: Pending, es: &[f64]) -> f64 {
        let s = &self.settings;
        let run = &mut self.run;
        let rng = &mut self.rng;
        let m = pending.xs.len();
        let mut accepted = Vec::new();
        for (i, (y, e)) in pending.xs.into_iter().zip(es.iter().copied()).enumerate() {
            let member = &mut run.members[i];
            if metropolis(member.e, e, run.temperature, rng) {
                member.x = y;
                member.e = e;
                accepted.push(i);
            }
        }
        let rate = accepted.len() as f64 / m as f64;
        run.sigma *= (s.step_adaptation * (rate - s.target_acceptance)).exp();
        learn_walk_covariance(&mut run.cov, &accepted, &pending.steps, s.covariance_rate);
        (run.factor, run.inv_sqrt) = factorize(&run.cov);
        let members = run.members.clone();
        run.note_best(members.iter().map(|m| (&m.x, m.e)), s.stall_tolerance);

        let next = match s.schedule {
            Schedule::Adaptive => walk_temperature(&run.members, run.temperature, s),
            Schedule::Geometric => run.temperature * s.cooling,
        };
        let es: Vec<f64> = run.members.iter().map(|p| p.e).collect();
        let dbeta = 1.0 / next - 1.0 / run.temperature;
        run.temperature = next;
        if let Some(w) = boltzmann_weights(&es, 1.0 / dbeta) {
            let picks = systematic_resample(&w, run.members.len(), rng.random());
            run.members = picks.iter().map(|&k| run.members[k].clone()).collect();
            // Elitism: the run's best replaces the worst member when no member holds it.
            if run.best.e.is_finite() && !run.members.iter().any(|p| p.x == run.best.x) {
                let worst = (0..run.members.len())
                    .max_by(|&a, &b| run.members[a].e.total_cmp(&run.members[b].e))
                    .expect("population is not empty");
                run.members[worst] = run.best.clone();
            }
        }
        rate
    }

    /// Sets `stopped` (module docs: stopping), or restarts when a stall allows it.
    fn check_stop(&mut self) {
        let s = &self.settings;
        let run = &self.run;
        let evaluations = self.record.evaluations;
        let reason = if s.target.is_some_and(|t| self.record.best_value() <= t) {
            StopReason::Target
        } else if evaluations >= s.max_evaluations {
            StopReason::Budget
        } else if self.record.history.len() >= s.max_generations {
            StopReason::Generations
        } else if run.since_improvement >= s.stall_generations
            || run.step_scale() < s.min_step
            || !run.step_scale().is_finite()
            || (s.converge_tolerance > 0.0
                && run.best.e.is_finite()
                && run.range <= s.converge_tolerance * run.best.e.abs())
        {
            StopReason::Stalled
        } else {
            return;
        };
        let next = (run.size as f64 * s.restart_growth).ceil() as usize;
        let room = s.max_evaluations - evaluations >= next;
        if reason == StopReason::Stalled && self.restart < s.restarts && room {
            self.restart += 1;
            self.run = Run::new(&self.x0, next, s, None);
        } else {
            self.stopped = Some(reason);
        }
    }

    /// Ends the run now (e.g. on Ctrl-C): [`stopped`](Self::stopped) becomes Interrupted unless it
    /// had already stopped; a pending batch is dropped.
    pub fn interrupt(&mut self) {
        self.pending = None;
        self.stopped.get_or_insert(StopReason::Interrupted);
    }

    /// Why the run ended; None while it goes on.
    pub fn stopped(&self) -> Option<StopReason> {
        self.stopped
    }

    /// Whether the run has ended (for any [`StopReason`]): [`ask`](Self::ask) returns nothing.
    pub fn converged(&self) -> bool {
        self.stopped.is_some()
    }

    /// The best candidate ever evaluated and its value (x₀ and INFINITY while none is finite).
    pub fn best(&self) -> (&[f64], f64) {
        self.record
            .top
            .first()
            .map_or((&self.x0, f64::INFINITY), |(x, e)| (x.as_slice(), *e))
    }

    /// Candidates scored so far (told values).
    pub fn evaluations(&self) -> usize {
        self.record.evaluations
    }

    /// One report per generation told so far.
    pub fn history(&self) -> &[GenerationReport] {
        &self.record.history
    }

    /// The current run's σ, C and population, to start another run from
    /// ([`with_carry`](Self::with_carry)); None before the first generation is told, and None
    /// when the adaptation broke down (not [`Carry::is_finite`]).
    pub fn carry(&self) -> Option<Carry> {
        let run = &self.run;
        if run.members.is_empty() {
            return None;
        }
        let carry = Carry {
            sigma: run.sigma,
            cov: run
                .cov
                .row_iter()
                .map(|r| r.iter().copied().collect())
                .collect(),
            // Distinct members only: resampled copies would be scored twice.
            members: run
                .members
                .iter()
                .enumerate()
                .filter(|(i, m)| !run.members[..*i].iter().any(|o| o.x == m.x))
                .map(|(_, m)| m.x.clone())
                .collect(),
        };
        carry.is_finite().then_some(carry)
    }

    /// The result so far (the stop reason Interrupted if the run has not stopped).
    pub fn result(self) -> OptimizeResult {
        let reason = self.stopped.unwrap_or(StopReason::Interrupted);
        self.record.finish(&self.x0, reason)
    }

    /// Asks, scores on `obj`, tells until stopped (`stop` raised: [`interrupt`](Self::interrupt));
    /// `on_generation` sees each report.
    pub fn drive(
        &mut self,
        obj: &mut dyn BatchObjective,
        stop: Option<&AtomicBool>,
        on_generation: &mut dyn FnMut(&GenerationReport),
    ) -> Result<(), OptimizeError> {
        while self.stopped.is_none() {
            if interrupted(stop) {
                self.interrupt();
                break;
            }
            let xs = self.ask();
            let es = obj.evaluate(&xs)?;
            self.tell(&es)?;
            on_generation(self.history().last().expect("a generation was told"));
        }
        Ok(())
    }
}

/// Normalised Boltzmann weights w_k = exp(−(E_k − E_min)/T) / Σ_j exp(−(E_j − E_min)/T) of
/// `energies` at temperature `temperature` (objective units; 0 or less: uniform over the
/// candidates at E_min; ∞: uniform over the finite ones). Infinite and NaN E weigh 0; None when
/// no E is finite.
pub fn boltzmann_weights(energies: &[f64], temperature: f64) -> Option<Vec<f64>> {
    let emin = energies
        .iter()
        .copied()
        .filter(|e| e.is_finite())
        .fold(f64::INFINITY, f64::min);
    if !emin.is_finite() {
        return None;
    }
    let w: Vec<f64> = (energies.iter())
        .map(|&e| match e.is_finite() {
            false => 0.0,
            true if temperature > 0.0 => (-(e - emin) / temperature).exp(),
            true => f64::from(u8::from(e == emin)),
        })
        .collect();
    let total: f64 = w.iter().sum();
    Some(w.into_iter().map(|v| v / total).collect())
}

/// The effective sample size 1/Σ w_k² of normalised weights.
pub fn effective_sample_size(weights: &[f64]) -> f64 {
    1.0 / weights.iter().map(|w| w * w).sum::<f64>()
}

/// The temperature at which the Boltzmann weights of `energies` keep an effective sample size of
/// `fraction` · N_finite (N_finite: the finite E): the largest β = 1/T with ESS(β) ≥ that target,
/// by bisection on β (ESS falls monotonically with β). 0 when even T → 0 keeps it (ties at
/// E_min), ∞ when no E is finite or all finite E are equal.
pub fn ess_temperature(energies: &[f64], fraction: f64) -> f64 {
    let finite: Vec<f64> = energies.iter().copied().filter(|e| e.is_finite()).collect();
    let target = fraction * finite.len() as f64;
    let ess = |t: f64| boltzmann_weights(&finite, t).map_or(0.0, |w| effective_sample_size(&w));
    let (lo, hi) = finite
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &e| {
            (lo.min(e), hi.max(e))
        });
    if finite.is_empty() || hi == lo {
        return f64::INFINITY;
    }
    if ess(0.0) >= target {
        return 0.0;
    }
    // β ∈ [β_lo, β_hi] with ESS(1/β_lo) ≥ target > ESS(1/β_hi); β = 0 is ESS = N_finite.
    let (mut b_lo, mut b_hi) = (0.0, 1.0 / (hi - lo));
    while ess(1.0 / b_hi) >= target {
        b_lo = b_hi;
        b_hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (b_lo + b_hi);
        if mid <= b_lo || mid >= b_hi {
            break;
        }
        if ess(1.0 / mid) >= target {
            b_lo = mid
        } else {
            b_hi = mid
        }
    }
    if b_lo > 0.0 {
        1.0 / b_lo
    } else {
        f64::INFINITY
    }
}

/// Systematic resampling of `n` indices by the normalised `weights`: index k is drawn for each
/// j = 0…n−1 whose point (u + j)/n falls in k's cumulative interval [Σ_{i<k} w_i, Σ_{i≤k} w_i),
/// so k is drawn ⌊n w_k⌋ or ⌈n w_k⌉ times; `u` ∈ [0, 1) is the one uniform draw. A zero weight
/// is never drawn.
pub fn systematic_resample(weights: &[f64], n: usize, u: f64) -> Vec<usize> {
    let total: f64 = weights.iter().sum();
    // (u + j)/n may round to 1: the last point then belongs to the last positive weight.
    let last = weights.iter().rposition(|&w| w > 0.0).unwrap_or(0);
    let mut picks = Vec::with_capacity(n);
    let (mut k, mut cumulative) = (0, weights[0]);
    for j in 0..n {
        let point = (u + j as f64) / n as f64 * total;
        while (cumulative <= point || weights[k] == 0.0) && k < last {
            k += 1;
            cumulative += weights[k];
        }
        picks.push(k);
    }
    picks
}

/// The active (negative) part of the CMA shape update (Hansen 2016, eq. 46–53): the weights
/// w⁻_k = boltzmann_weights(−E, T⁻)_k at the ESS temperature T⁻ of −E (the candidates a population
/// at negative temperature keeps: the worst), each step normalised to y°_k = y_k √n/‖C^{−½} y_k‖,
/// and their total α = min(1 + c₁/c_μ, 1 + 2μ⁻_eff/(μ_eff + 2), (1 − c₁ − c_μ)/(n c_μ)).
/// Returns (α, Σ w⁻_k y°_k y°_kᵀ); (0, 0) when c_μ = 0 or nothing is finite.
fn hot_end(
    es: &[f64],
    ys: &[DVector<f64>],
    inv_sqrt: &DMatrix<f64>,
    fraction: f64,
    mu_eff: f64,
    c_1: f64,
    c_mu: f64,
) -> (f64, DMatrix<f64>) {
    let d = inv_sqrt.nrows();
    let negated: Vec<f64> = es.iter().map(|e| -e).collect();
    let weights = boltzmann_weights(&negated, ess_temperature(&negated, fraction));
    let Some(w) = weights.filter(|_| c_mu > 0.0) else {
        return (0.0, DMatrix::zeros(d, d));
    };
    let mu_minus = effective_sample_size(&w);
    let n = d as f64;
    let alpha = (1.0 + c_1 / c_mu)
        .min(1.0 + 2.0 * mu_minus / (mu_eff + 2.0))
        .min((1.0 - c_1 - c_mu) / (n * c_mu))
        .max(0.0);
    let sum =
        (ys.iter().zip(&w))
            .filter(|(_, w)| **w > 0.0)
            .fold(DMatrix::zeros(d, d), |acc, (y, w)| {
                // A zero step (x₀ itself, in a run's first generation) has no direction: y° = 0.
                // (Flooring ‖C^{−½} y‖² at MIN_POSITIVE instead made w n/‖·‖² infinite and
                // 0 · ∞ a NaN covariance whenever x₀ was among the worst of its generation.)
                let norm2 = (inv_sqrt * y).norm_squared();
                match norm2 > 0.0 {
                    true => acc + y * y.transpose() * (*w * n / norm2),
                    false => acc,
                }
            });
    (alpha, sum)
}

/// Walk: the next temperature of the adaptive schedule, the largest Δβ whose incremental weights
/// keep ESS ≥ `ess_fraction` · N_finite with T′ ≥ `fastest_cooling` · T (bisection on Δβ).
fn walk_temperature(members: &[Member], temperature: f64, s: &AnnealSettings) -> f64 {
    let es: Vec<f64> = members.iter().map(|p| p.e).collect();
    let finite = es.iter().filter(|e| e.is_finite()).count();
    let beta = 1.0 / temperature;
    let ess_ok = |dbeta: f64| match boltzmann_weights(&es, 1.0 / dbeta) {
        Some(w) => effective_sample_size(&w) >= s.ess_fraction * finite as f64,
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

/// Walk: rank-μ update from the μ accepted unfolded steps z̃ = A z (the proposal before σ):
/// C ← (1 − c) C + c/μ Σ z̃ z̃ᵀ with c = min(1/2, r · 2μ/((d + 2)² + μ)) (r =
/// `covariance_rate`; r = 1 is the CMA-ES rank-μ rate), then C ← d C / tr C.
fn learn_walk_covariance(
    cov: &mut DMatrix<f64>,
    accepted: &[usize],
    steps: &[DVector<f64>],
    rate: f64,
) {
    if accepted.is_empty() {
        return;
    }
    let (d, mu) = (cov.nrows() as f64, accepted.len() as f64);
    let c = (rate * 2.0 * mu / ((d + 2.0).powi(2) + mu)).min(0.5);
    let mut outer = DMatrix::zeros(cov.nrows(), cov.ncols());
    for &i in accepted {
        outer += &steps[i] * steps[i].transpose();
    }
    *cov = &*cov * (1.0 - c) + outer * (c / mu);
    *cov *= d / cov.trace();
}

/// A with A Aᵀ = C (Q Λ^½) and C^{−½} (Q Λ^{−½} Qᵀ) from the symmetric eigen-decomposition,
/// eigenvalues floored at 1e-14 · λ_max (and above 0) so a flat direction cannot make either
/// non-finite.
fn factorize(cov: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let eig = SymmetricEigen::new(cov.clone());
    let floor = (eig.eigenvalues.max() * 1e-14).max(f64::MIN_POSITIVE);
    let roots = eig.eigenvalues.map(|l| l.max(floor).sqrt());
    let q = &eig.eigenvectors;
    let factor = q * DMatrix::from_diagonal(&roots);
    let inv_sqrt = q * DMatrix::from_diagonal(&roots.map(|r| 1.0 / r)) * q.transpose();
    (factor, inv_sqrt)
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
