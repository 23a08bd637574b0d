//! The optimizer on cheap CPU objectives: convergence, elitism, bounds, determinism, containment
//! of failed candidates, budget, interrupt, settings validation and the paper baseline's schedule.

use std::sync::atomic::{AtomicBool, Ordering};

use wingfarm::optimize::population::{
    boltzmann_weights, effective_sample_size, ess_temperature, systematic_resample,
};
use wingfarm::optimize::test_functions::{TestFunction, TestObjective};
use wingfarm::optimize::{
    AnnealSettings, BatchObjective, Carry, GenerationReport, Method, OptimizeError, OptimizeResult,
    OptimizeSettings, PaperSettings, PopulationAnnealing, Proposal, StopReason, paper_annealing,
    population_annealing, population_annealing_carried, run,
};

fn anneal(
    obj: &mut dyn BatchObjective,
    x0: &[f64],
    settings: &AnnealSettings,
    seed: u64,
) -> OptimizeResult {
    population_annealing(obj, x0, settings, seed, None, &mut |_| {}).expect("run")
}

fn small(max_evaluations: usize) -> AnnealSettings {
    AnnealSettings {
        population: 16,
        max_evaluations,
        init_spread: 0.2,
        ..Default::default()
    }
}

/// Wraps an objective and records every row it is asked to evaluate.
struct Logged<O> {
    inner: O,
    seen: Vec<Vec<f64>>,
}

impl<O: BatchObjective> BatchObjective for Logged<O> {
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    fn evaluate(&mut self, xs: &[Vec<f64>]) -> Result<Vec<f64>, OptimizeError> {
        self.seen.extend_from_slice(xs);
        self.inner.evaluate(xs)
    }
}

/// A sphere centred at 0.3 (unit coordinates) that fails (INFINITY) wherever x₀ > 0.5.
struct HalfFailing;

impl BatchObjective for HalfFailing {
    fn dim(&self) -> usize {
        5
    }
    fn evaluate(&mut self, xs: &[Vec<f64>]) -> Result<Vec<f64>, OptimizeError> {
        Ok(xs
            .iter()
            .map(|x| match x[0] > 0.5 {
                true => f64::INFINITY,
                false => x.iter().map(|v| (v - 0.3).powi(2)).sum(),
            })
            .collect())
    }
}

fn no_nan(r: &OptimizeResult) {
    assert!(!r.best_value.is_nan() && r.best.iter().all(|v| v.is_finite()));
    for g in &r.history {
        let values = [
            g.best_value,
            g.generation_best,
            g.temperature,
            g.acceptance_rate,
            g.step_scale,
        ];
        assert!(values.iter().all(|v| !v.is_nan()), "NaN in {g:?}");
    }
}

#[test]
fn converges_on_a_5d_sphere() {
    let mut obj = TestObjective {
        function: TestFunction::Sphere,
        dim: 5,
    };
    let r = anneal(&mut obj, &[0.9; 5], &small(3000), 1);
    assert!(
        r.best_value < 1e-8,
        "best {:e} after {}",
        r.best_value,
        r.evaluations
    );
    assert!(r.best.iter().all(|v| (v - 0.5).abs() < 1e-4));
}

#[test]
fn converges_on_a_5d_rosenbrock() {
    let mut obj = TestObjective {
        function: TestFunction::Rosenbrock,
        dim: 5,
    };
    let settings = AnnealSettings {
        target: Some(1e-8),
        ..small(30_000)
    };
    let r = anneal(&mut obj, &[0.9; 5], &settings, 1);
    assert_eq!(
        r.stopped,
        StopReason::Target,
        "best {:e} after {}",
        r.best_value,
        r.evaluations
    );
    assert!(
        r.best.iter().all(|v| (v - 0.4).abs() < 1e-3),
        "{:?}",
        r.best
    );
}

#[test]
fn the_best_value_never_increases_and_matches_the_batches() {
    let mut obj = TestObjective {
        function: TestFunction::Rastrigin,
        dim: 5,
    };
    let r = anneal(&mut obj, &[0.8; 5], &small(2000), 3);
    let mut lowest = f64::INFINITY;
    for g in &r.history {
        lowest = lowest.min(g.generation_best);
        assert_eq!(g.best_value, lowest, "generation {}", g.generation);
    }
    assert_eq!(r.best_value, lowest);
    assert_eq!(r.top.len(), 4);
    assert!(
        r.top
            .windows(2)
            .all(|p| p[0].1 <= p[1].1 && p[0].0 != p[1].0)
    );
    assert_eq!((&r.top[0].0, r.top[0].1), (&r.best, r.best_value));
}

#[test]
fn every_evaluated_point_lies_in_the_unit_box() {
    // A start in a corner and a wide spread make many proposals cross the bounds.
    let x0 = [0.99, 0.01, 0.99, 0.01, 0.5];
    let settings = AnnealSettings {
        init_spread: 0.8,
        ..small(1500)
    };
    let mut obj = Logged {
        inner: TestObjective {
            function: TestFunction::Sphere,
            dim: 5,
        },
        seen: vec![],
    };
    let r = anneal(&mut obj, &x0, &settings, 5);
    assert_eq!(obj.seen.len(), r.evaluations);
    assert!(obj.seen.iter().flatten().all(|v| (0.0..=1.0).contains(v)));

    let paper = PaperSettings {
        iterations: 500,
        step: 0.5,
        ..Default::default()
    };
    let mut obj = Logged {
        inner: TestObjective {
            function: TestFunction::Sphere,
            dim: 5,
        },
        seen: vec![],
    };
    paper_annealing(&mut obj, &x0, &paper, 5, None, &mut |_| {}).unwrap();
    assert_eq!(obj.seen.len(), 501);
    assert!(obj.seen.iter().flatten().all(|v| (0.0..=1.0).contains(v)));
}

#[test]
fn the_same_seed_gives_the_same_result() {
    let mut obj = TestObjective {
        function: TestFunction::Rosenbrock,
        dim: 6,
    };
    let a = anneal(&mut obj, &[0.7; 6], &small(2000), 11);
    let b = anneal(&mut obj, &[0.7; 6], &small(2000), 11);
    let c = anneal(&mut obj, &[0.7; 6], &small(2000), 12);
    assert_eq!(a, b);
    assert_ne!(a.history, c.history);
    let paper = PaperSettings::default();
    let p = |seed| paper_annealing(&mut obj.clone(), &[0.7; 6], &paper, seed, None, &mut |_| {});
    assert_eq!(p(11).unwrap(), p(11).unwrap());
}

#[test]
fn failed_candidates_never_enter_the_population_or_the_result() {
    let r = anneal(&mut HalfFailing, &[0.45; 5], &small(3000), 2);
    no_nan(&r);
    assert!(r.best_value < 1e-8, "best {:e}", r.best_value);
    assert!(r.top.iter().all(|(x, e)| e.is_finite() && x[0] <= 0.5));
    // Some proposals did fail, and no generation was all-failed.
    assert!(r.history.iter().any(|g| g.acceptance_rate < 1.0));
    assert!(r.history.iter().all(|g| g.generation_best.is_finite()));

    let paper = PaperSettings {
        iterations: 2000,
        step: 0.2,
        ..Default::default()
    };
    let r = paper_annealing(&mut HalfFailing, &[0.45; 5], &paper, 2, None, &mut |_| {}).unwrap();
    no_nan(&r);
    assert!(r.best_value < 0.05 && r.best[0] <= 0.5);
}

#[test]
fn a_run_where_every_candidate_fails_ends_stalled_with_the_start_point() {
    struct Fails;
    impl BatchObjective for Fails {
        fn dim(&self) -> usize {
            3
        }
        fn evaluate(&mut self, xs: &[Vec<f64>]) -> Result<Vec<f64>, OptimizeError> {
            Ok(vec![f64::NAN; xs.len()])
        }
    }
    let r = anneal(&mut Fails, &[0.5; 3], &small(5000), 1);
    no_nan(&r);
    assert_eq!(r.stopped, StopReason::Stalled);
    assert_eq!(
        (r.best.as_slice(), r.best_value),
        ([0.5; 3].as_slice(), f64::INFINITY)
    );
    assert!(r.top.is_empty());
    assert!(r.evaluations < 5000);
}

#[test]
fn the_budget_is_never_exceeded() {
    let mut obj = TestObjective {
        function: TestFunction::Rastrigin,
        dim: 8,
    };
    // 1000 is not a multiple of 64: the last batch is cut.
    let settings = AnnealSettings {
        population: 64,
        max_evaluations: 1000,
        ..Default::default()
    };
    let r = anneal(&mut obj, &[0.3; 8], &settings, 4);
    assert_eq!(r.stopped, StopReason::Budget);
    assert_eq!(r.evaluations, 1000);
    assert_eq!(r.history.last().unwrap().evaluations, 1000);
    assert_eq!(r.generations, r.history.len());
}

#[test]
fn restarts_grow_the_population() {
    let mut obj = TestObjective {
        function: TestFunction::Rastrigin,
        dim: 4,
    };
    let settings = AnnealSettings {
        population: 8,
        max_evaluations: 20_000,
        stall_generations: 10,
        restarts: 2,
        ..Default::default()
    };
    let r = anneal(&mut obj, &[0.9; 4], &settings, 1);
    let firsts: Vec<&GenerationReport> = (0..=2)
        .filter_map(|k| r.history.iter().find(|g| g.restart == k))
        .collect();
    assert_eq!(firsts.len(), 3, "three runs");
    for (k, g) in firsts.iter().enumerate() {
        let before = r
            .history
            .get(g.generation.wrapping_sub(1))
            .map_or(0, |p| p.evaluations);
        assert_eq!(
            g.evaluations - before,
            8 << k,
            "initial population of restart {k}"
        );
    }
    assert_eq!(r.stopped, StopReason::Stalled);
}

#[test]
fn the_interrupt_flag_ends_the_run_with_the_best_so_far() {
    let stop = AtomicBool::new(false);
    let mut obj = TestObjective {
        function: TestFunction::Sphere,
        dim: 5,
    };
    let mut on_generation = |g: &GenerationReport| {
        if g.generation == 3 {
            stop.store(true, Ordering::Relaxed);
        }
    };
    let r = population_annealing(
        &mut obj,
        &[0.9; 5],
        &small(3000),
        1,
        Some(&stop),
        &mut on_generation,
    )
    .unwrap();
    assert_eq!(r.stopped, StopReason::Interrupted);
    assert_eq!(r.history.len(), 4);
    assert_eq!(r.evaluations, 4 * 16);
    assert!(r.best_value.is_finite());
}

#[test]
fn settings_errors_name_the_field() {
    let bad = |s: AnnealSettings| s.validate().unwrap_err();
    assert!(
        bad(AnnealSettings {
            population: 1,
            ..Default::default()
        })
        .contains("population")
    );
    assert!(
        bad(AnnealSettings {
            ess_fraction: 1.5,
            ..Default::default()
        })
        .contains("ess_fraction")
    );
    assert!(
        bad(AnnealSettings {
            max_evaluations: 10,
            ..Default::default()
        })
        .contains("max_evaluations")
    );
    assert!(
        bad(AnnealSettings {
            init_spread: f64::NAN,
            ..Default::default()
        })
        .contains("init_spread")
    );
    assert!(
        bad(AnnealSettings {
            restart_growth: 0.5,
            ..Default::default()
        })
        .contains("restart_growth")
    );
    let bad = |s: PaperSettings| s.validate().unwrap_err();
    assert!(
        bad(PaperSettings {
            cooling_interval: 0,
            ..Default::default()
        })
        .contains("cooling_interval")
    );
    assert!(
        bad(PaperSettings {
            step: 0.0,
            ..Default::default()
        })
        .contains("step")
    );
    assert!(
        AnnealSettings::default().validate().is_ok() && PaperSettings::default().validate().is_ok()
    );

    let mut obj = TestObjective {
        function: TestFunction::Sphere,
        dim: 3,
    };
    let settings = AnnealSettings {
        cooling: 0.0,
        ..Default::default()
    };
    match population_annealing(&mut obj, &[0.5; 3], &settings, 1, None, &mut |_| {}) {
        Err(OptimizeError::Settings(m)) => assert!(m.contains("cooling"), "{m}"),
        other => panic!("expected a settings error, got {other:?}"),
    }
    match population_annealing(
        &mut obj,
        &[0.5; 4],
        &AnnealSettings::default(),
        1,
        None,
        &mut |_| {},
    ) {
        Err(OptimizeError::Start(m)) => assert!(m.contains("4 values"), "{m}"),
        other => panic!("expected a start error, got {other:?}"),
    }
}

#[test]
fn settings_read_from_an_optimize_table() {
    let s: OptimizeSettings = toml::from_str(
        "method = \"paper\"\n[paper]\niterations = 10\n[population]\npopulation = 128\nschedule = \"geometric\"\n",
    )
    .unwrap();
    assert_eq!(s.method, Method::Paper);
    assert_eq!(s.paper.iterations, 10);
    assert_eq!(s.paper.cooling, PaperSettings::default().cooling);
    assert_eq!(s.population.population, 128);
    assert!(toml::from_str::<OptimizeSettings>("[population]\npopulaton = 3\n").is_err());
    let s = OptimizeSettings {
        paper: PaperSettings {
            keep: 0,
            ..Default::default()
        },
        ..s
    };
    assert!(s.validate().unwrap_err().contains("paper.keep"));

    // The dispatcher runs the selected method: the paper's run costs iterations + 1 evaluations.
    let s = OptimizeSettings {
        paper: PaperSettings {
            iterations: 10,
            ..Default::default()
        },
        ..s
    };
    let mut obj = TestObjective {
        function: TestFunction::Sphere,
        dim: 3,
    };
    assert_eq!(
        run(&mut obj, &[0.5; 3], &s, 1, None, &mut |_| {})
            .unwrap()
            .evaluations,
        11
    );
}

#[test]
fn the_paper_baseline_runs_its_iterations_and_cools_every_interval() {
    let settings = PaperSettings {
        iterations: 350,
        initial_temperature: Some(2.0),
        cooling: 0.9,
        final_temperature_ratio: 0.0,
        cooling_interval: 100,
        ..Default::default()
    };
    let mut obj = Logged {
        inner: TestObjective {
            function: TestFunction::Rosenbrock,
            dim: 4,
        },
        seen: vec![],
    };
    let r = paper_annealing(&mut obj, &[0.2; 4], &settings, 9, None, &mut |_| {}).unwrap();
    assert_eq!(
        (r.evaluations, r.generations, r.history.len()),
        (351, 350, 350)
    );
    assert_eq!(r.stopped, StopReason::Generations);
    for (k, g) in (1..).zip(&r.history) {
        assert_eq!(g.generation, k);
        let want = 2.0 * 0.9f64.powi(((k - 1) / 100) as i32);
        assert!(
            (g.temperature - want).abs() < 1e-12,
            "iteration {k}: T = {}",
            g.temperature
        );
    }
    // Each proposal differs from the point it came from in at most one parameter.
    let differing = |a: &[f64], b: &[f64]| a.iter().zip(b).filter(|(u, v)| u != v).count();
    let mut current = obj.seen[0].clone();
    for (y, g) in obj.seen[1..].iter().zip(&r.history) {
        assert!(differing(&current, y) <= 1);
        if g.acceptance_rate == 1.0 {
            current = y.clone();
        }
    }
    assert!(r.best_value < TestFunction::Rosenbrock.at_unit(&[0.2; 4]));
}

#[test]
fn the_cold_paper_schedule_ends_at_its_final_ratio() {
    let settings = PaperSettings {
        iterations: 1000,
        initial_temperature: Some(5.0),
        ..Default::default()
    };
    let mut obj = TestObjective {
        function: TestFunction::Sphere,
        dim: 3,
    };
    let r = paper_annealing(&mut obj, &[0.2; 3], &settings, 1, None, &mut |_| {}).unwrap();
    let (first, last) = (&r.history[0], r.history.last().unwrap());
    assert_eq!(first.temperature, 5.0);
    // The last interval runs at T₀ · final_temperature_ratio (1e-3 by default).
    assert!(
        (last.temperature / 5.0 - 1e-3).abs() < 1e-12,
        "T_final = {}",
        last.temperature
    );
}

/// Energies with ties, a wide range and failed candidates.
fn energies() -> Vec<f64> {
    let mut es: Vec<f64> = (0..40)
        .map(|k| ((k * 37 % 101) as f64 * 0.173).powi(2))
        .collect();
    es[3] = f64::INFINITY;
    es[11] = es[7];
    es[20] = f64::INFINITY;
    es
}

#[test]
fn the_ess_temperature_keeps_the_ess_it_promises() {
    let es = energies();
    let finite = es.iter().filter(|e| e.is_finite()).count() as f64;
    for fraction in [0.05, 0.25, 0.5, 0.9] {
        let t = ess_temperature(&es, fraction);
        let ess = |t: f64| effective_sample_size(&boltzmann_weights(&es, t).unwrap());
        let promised = fraction * finite;
        assert!(t > 0.0 && t.is_finite(), "fraction {fraction}: T = {t}");
        assert!(
            ess(t) >= promised && ess(t) < promised * (1.0 + 1e-9) + 1e-9,
            "fraction {fraction}: ESS {} for {promised}",
            ess(t)
        );
        // The coldest such T: a little colder and the ESS falls below the promise.
        assert!(ess(t * (1.0 - 1e-6)) < promised, "fraction {fraction}");
    }
    // Every finite E equal: any T keeps all of them (T = ∞); nothing finite: no weights.
    assert_eq!(
        ess_temperature(&[2.0, 2.0, f64::INFINITY], 0.5),
        f64::INFINITY
    );
    assert!(boltzmann_weights(&[f64::INFINITY; 3], 1.0).is_none());
}

#[test]
fn resampling_draws_by_the_boltzmann_weights() {
    let es = energies();
    let t = 3.0;
    let w = boltzmann_weights(&es, t).unwrap();
    assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    // w_k ∝ exp(−E_k/T); failed candidates weigh nothing.
    for (k, (&e, &wk)) in es.iter().zip(&w).enumerate() {
        if e.is_finite() {
            let want = (-(e - es[0]) / t).exp() * w[0];
            assert!((wk - want).abs() < 1e-12 * want.max(1e-300), "w[{k}]");
        } else {
            assert_eq!(wk, 0.0, "w[{k}] of a failed candidate");
        }
    }
    for n in [7, 40, 64, 1000] {
        for u in [0.0, 0.3, 0.999_999_999_999] {
            let picks = systematic_resample(&w, n, u);
            assert_eq!(picks.len(), n);
            for (k, &wk) in w.iter().enumerate() {
                let count = picks.iter().filter(|&&p| p == k).count() as f64;
                let expected = n as f64 * wk;
                assert!(
                    count >= expected.floor() - 1e-9 && count <= expected.ceil() + 1e-9,
                    "n {n}, u {u}: candidate {k} drawn {count} times for n w = {expected}"
                );
                if wk == 0.0 {
                    assert_eq!(count, 0.0);
                }
            }
        }
    }
}

/// f(x) = ½ (x − c)ᵀ H (x − c), H = Q diag(λ) Qᵀ with λ from 1 to 1e4 and Q a rotation: the
/// Boltzmann density exp(−f/T) is a Gaussian of covariance T H⁻¹.
struct Ellipsoid {
    h: nalgebra::DMatrix<f64>,
}

impl Ellipsoid {
    fn new(d: usize) -> Self {
        let v = nalgebra::DVector::from_fn(d, |i, _| 1.0 + i as f64);
        let q = nalgebra::DMatrix::identity(d, d) - &v * v.transpose() * (2.0 / v.norm_squared());
        let l = nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_fn(d, |i, _| {
            1e4f64.powf(i as f64 / (d - 1) as f64)
        }));
        Ellipsoid {
            h: &q * l * q.transpose(),
        }
    }
}

impl BatchObjective for Ellipsoid {
    fn dim(&self) -> usize {
        self.h.nrows()
    }
    fn evaluate(&mut self, xs: &[Vec<f64>]) -> Result<Vec<f64>, OptimizeError> {
        Ok(xs
            .iter()
            .map(|x| {
                let y = nalgebra::DVector::from_fn(x.len(), |i, _| x[i] - 0.45);
                0.5 * (y.transpose() * &self.h * &y)[(0, 0)]
            })
            .collect())
    }
}

#[test]
fn the_covariance_learns_an_ill_conditioned_gaussian() {
    let d = 5;
    let mut obj = Ellipsoid::new(d);
    let settings = AnnealSettings {
        population: 16,
        max_evaluations: 6000,
        init_spread: 0.1,
        ..Default::default()
    };
    let (r, carry) =
        population_annealing_carried(&mut obj, &[0.6; 5], &settings, None, 3, None, &mut |_| {})
            .unwrap();
    let c = nalgebra::DMatrix::from_fn(d, d, |i, j| carry.as_ref().unwrap().cov[i][j]);
    // C ∝ H⁻¹: the eigenvalues of C H are all equal; H alone spans a factor 1e4.
    let ch = nalgebra::SymmetricEigen::new(
        c.clone().cholesky().unwrap().l().transpose() * &obj.h * c.cholesky().unwrap().l(),
    );
    let (lo, hi) = (ch.eigenvalues.min(), ch.eigenvalues.max());
    assert!(
        hi / lo < 5.0,
        "condition of C H: {} (eigenvalues {:?}), best {:e} after {}",
        hi / lo,
        ch.eigenvalues.as_slice(),
        r.best_value,
        r.evaluations
    );
}

#[test]
fn ask_and_tell_step_the_same_run_as_the_batch_loop() {
    let obj = TestObjective {
        function: TestFunction::Rastrigin,
        dim: 6,
    };
    for proposal in [Proposal::Cma, Proposal::Walk] {
        let settings = AnnealSettings {
            proposal,
            restarts: 1,
            stall_generations: 15,
            ..small(3000)
        };
        let batch = anneal(&mut obj.clone(), &[0.8; 6], &settings, 11);
        let mut pa = PopulationAnnealing::new(&settings, &[0.8; 6], 11).unwrap();
        let mut scorer = obj;
        while !pa.converged() {
            let xs = pa.ask();
            assert_eq!(pa.ask(), xs, "asking twice gives the same batch");
            let es = scorer.evaluate(&xs).unwrap();
            pa.tell(&es).unwrap();
        }
        assert_eq!(pa.stopped(), Some(batch.stopped));
        assert_eq!(pa.evaluations(), batch.evaluations);
        assert_eq!(pa.best(), (batch.best.as_slice(), batch.best_value));
        assert_eq!(pa.result(), batch, "{proposal:?}");
    }
}

#[test]
fn a_carried_run_starts_from_the_carried_proposal() {
    let mut obj = TestObjective {
        function: TestFunction::Sphere,
        dim: 4,
    };
    let settings = small(800);
    let (first, carry) =
        population_annealing_carried(&mut obj, &[0.9; 4], &settings, None, 1, None, &mut |_| {})
            .unwrap();
    let carry = carry.unwrap();
    // Distinct members only (resampling copies some).
    let n = carry.members.len();
    assert!((1..=16).contains(&n));
    assert!((0..n).all(|i| (0..i).all(|j| carry.members[i] != carry.members[j])));
    let mut log = Logged {
        inner: obj,
        seen: vec![],
    };
    let x0 = first.best.clone();
    let (second, _) =
        population_annealing_carried(&mut log, &x0, &settings, Some(&carry), 2, None, &mut |_| {})
            .unwrap();
    // The first batch: x₀, then the carried members re-centred at x₀.
    assert_eq!(log.seen[0], x0);
    let mean = |k: usize| carry.members.iter().map(|m| m[k]).sum::<f64>() / n as f64;
    for (seen, m) in log.seen[1..=n].iter().zip(&carry.members) {
        for k in 0..4 {
            assert!((seen[k] - (x0[k] + m[k] - mean(k))).abs() < 1e-12);
        }
    }
    // x₀ (the first run's best) is scored first: the carried run can only improve on it.
    assert!(second.best_value <= first.best_value);
}

/// A carry whose adaptation broke down (C with NaN, as a flight checkpoint once held) starts the
/// next run afresh — exactly as no carry — instead of a run that stalls after one generation.
#[test]
fn a_non_finite_carry_starts_afresh() {
    let obj = TestObjective {
        function: TestFunction::Sphere,
        dim: 4,
    };
    let settings = small(400);
    let broken = Carry {
        sigma: 539.0,
        cov: vec![vec![f64::NAN; 4]; 4],
        members: vec![vec![0.5; 4]; 3],
    };
    assert!(!broken.is_finite());
    let run = |carry: Option<&Carry>| {
        let mut scorer = obj;
        population_annealing_carried(
            &mut scorer,
            &[0.9; 4],
            &settings,
            carry,
            5,
            None,
            &mut |_| {},
        )
        .unwrap()
    };
    let (fresh, _) = run(None);
    let (from_broken, carry) = run(Some(&broken));
    assert_eq!(from_broken, fresh);
    assert!(
        from_broken.evaluations > 16,
        "ran past its first generation"
    );
    assert!(carry.is_some_and(|c| c.is_finite()));
}

/// E = −Σ (x_i − ½)²: x₀ = ½ is the maximum, so x₀ (the zero step of the first generation) is
/// the worst candidate and leads the active update's hot end. The shape update must stay finite
/// and the run go on (it once made C NaN, σ grow by e per generation and the run stall after its
/// first generation; two raven wingbeats ended that way).
#[test]
fn a_start_at_the_worst_point_keeps_the_proposal_finite() {
    struct Dome;
    impl BatchObjective for Dome {
        fn dim(&self) -> usize {
            27
        }
        fn evaluate(&mut self, xs: &[Vec<f64>]) -> Result<Vec<f64>, OptimizeError> {
            Ok(xs
                .iter()
                .map(|x| -x.iter().map(|v| (v - 0.5) * (v - 0.5)).sum::<f64>())
                .collect())
        }
    }
    let settings = small(800);
    let mut pa = PopulationAnnealing::new(&settings, &[0.5; 27], 1).unwrap();
    let xs = pa.ask();
    let es = Dome.evaluate(&xs).unwrap();
    assert!(es[1..].iter().all(|&e| e < es[0]), "x₀ is the worst");
    pa.tell(&es).unwrap();
    let carry = pa
        .carry()
        .expect("a finite proposal after the first generation");
    assert!(carry.sigma < 1.0, "σ = {}", carry.sigma);
    let scale = pa.history()[0].step_scale;
    assert!(scale.is_finite() && scale > 0.0, "step scale {scale}");
    let (result, _) =
        population_annealing_carried(&mut Dome, &[0.5; 27], &settings, None, 1, None, &mut |_| {})
            .unwrap();
    assert!(result.generations > 1, "stopped {:?}", result.stopped);
    // The run climbs off the dome toward a corner, where E = −27/4.
    assert!(result.best_value < es[1..].iter().copied().fold(f64::INFINITY, f64::min));
}
