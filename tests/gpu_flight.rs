//! Whole wingbeats on the GPU flight kernels (feathers, aerodynamics, wingbeat control, objective)
//! against the f64 reference, on the software adapter (lavapipe in CI).
//!
//! Without an adapter these tests print a notice and pass, except under CI (the `CI` environment
//! variable), where a missing adapter fails them.

mod common;

use rand::{RngExt, SeedableRng};
use wingfarm::farm::gpu::{BatchTimes, GpuContext, GpuFlight, Kernel};
use wingfarm::farm::layout::TIMELINE_WINDOW_STEPS;
use wingfarm::farm::{BatchEvaluator, BeatSetup, Precision, Score, ScoreStatus};
use wingfarm::flight::RunOptions;
use wingfarm::reference::Integrator;
use wingfarm::scene::{Flight, load_flight};
use wingfarm::wingbeat::{N_PARAMS, WingbeatParams};

/// A context whose flight batches run `kernel` (the adapter's own choice is `Kernel::for_adapter`).
fn context_with(kernel: Kernel) -> Option<GpuContext> {
    let mut ctx = common::gpu::context()?;
    ctx.kernel = kernel;
    Some(ctx)
}

fn flight(name: &str) -> Flight {
    load_flight(std::path::Path::new(&format!(
        "{}/scenes/flights/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    )))
    .unwrap()
}

fn random_params(seed: u64, n: usize) -> Vec<WingbeatParams> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let mut p = WingbeatParams::neutral();
            for i in 0..N_PARAMS {
                p.values[i] = rng.random::<f64>();
            }
            p
        })
        .collect()
}

/// Relative error |a − b| / max(|b|, floor).
fn rel(a: f64, b: f64, floor: f64) -> f64 {
    (a - b).abs() / b.abs().max(floor)
}

/// Per-candidate errors: end position (m), end velocity (m/s), then the six terms (relative).
const QUANTITIES: [&str; 8] = [
    "end position (m)",
    "end velocity (m/s)",
    "E_p",
    "E_v",
    "E_q",
    "E_omega",
    "E_u",
    "E_b",
];

/// Errors of `a` against `b`, per quantity, over the candidates ok in `a`, `b` and `both`, sorted.
fn errors(a: &[Score], b: &[Score], both: &[Score]) -> Vec<Vec<f64>> {
    let mut e = vec![Vec::new(); QUANTITIES.len()];
    for ((x, y), z) in a.iter().zip(b).zip(both) {
        if !(x.is_ok() && y.is_ok() && z.is_ok()) {
            continue;
        }
        e[0].push((x.end_trunk.pos - y.end_trunk.pos).norm());
        e[1].push((x.end_trunk.vel - y.end_trunk.vel).norm());
        let (tx, ty) = (x.terms.as_array(), y.terms.as_array());
        for k in 0..6 {
            e[2 + k].push(rel(tx[k], ty[k], 1e-3));
        }
    }
    for q in &mut e {
        q.sort_by(f64::total_cmp);
    }
    e
}

/// The q-quantile of sorted values (nearest rank).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

/// 257 random candidates (not a multiple of the workgroup size) of the first wingbeat of every
/// bundled Wu & Popović flight: the GPU's end position, velocity and every objective term against
/// the f64 reference, on the candidates that end ok in all three. Tolerance: the f32 reference's own
/// error on the same candidates is the yardstick. An f32 wingbeat of a flapping bird departs from f64
/// by an amount that depends on the candidate: most stay within micrometres, but random candidates
/// near divergence are chaotic and differ by metres in f32 whatever the operation order. So the
/// comparison is of the error distributions: the median and the 90th percentile of the GPU's errors
/// must each stay within 10 × the same quantile of the f32 reference's, plus a floor of 1 mm or
/// 1 mm/s for the end state and 1e-3 relative for the terms (the largest errors are printed).
#[test]
fn whole_wingbeats_match_the_f64_reference() {
    whole_wingbeats_match(Kernel::Invocations, 257);
}

/// The same for the workgroup kernel (one candidate per workgroup, feathers over lanes): 21
/// candidates, as the software adapter runs every lane's copy of the articulated body in turn
/// (`bench`: about 0.9 s per eagle wingbeat on llvmpipe, against 0.02 s for the invocations kernel).
#[test]
fn whole_wingbeats_of_the_lanes_kernel_match_the_f64_reference() {
    whole_wingbeats_match(Kernel::Lanes, 21);
}

/// `n` candidates (`WINGFARM_PARITY_CANDIDATES` overrides) of each case on `kernel`.
fn whole_wingbeats_match(kernel: Kernel, n: usize) {
    let Some(ctx) = context_with(kernel) else {
        return;
    };
    let n: usize = std::env::var("WINGFARM_PARITY_CANDIDATES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(n);
    let mut gpu = BatchEvaluator::gpu(ctx);
    // Each bird at its scene's scheme, and the eagle with its aerodynamics held over the steps.
    for (i, (name, aero_held)) in [
        ("eagle_cruise", false),
        ("raven_cruise", false),
        ("sparrow_cruise", false),
        ("eagle_cruise", true),
    ]
    .into_iter()
    .enumerate()
    {
        let f = flight(name);
        let opts = RunOptions {
            aero_held,
            ..RunOptions::of_flight(&f)
        };
        let name = format!(
            "{name}{} ({kernel:?} kernel)",
            if aero_held { " (aero held)" } else { "" }
        );
        let setup = BeatSetup::first_of_flight(&f, &opts);
        let params = random_params(100 + i as u64, n);
        let t = std::time::Instant::now();
        let g = gpu.evaluate(&setup, &params).unwrap();
        let t_gpu = t.elapsed().as_secs_f64();
        let r64 = BatchEvaluator::cpu(Precision::F64)
            .evaluate(&setup, &params)
            .unwrap();
        let r32 = BatchEvaluator::cpu(Precision::F32)
            .evaluate(&setup, &params)
            .unwrap();
        let eg = errors(&g, &r64, &r32);
        let er = errors(&r32, &r64, &g);
        let compared = eg[0].len();
        eprintln!(
            "{name}: {n} candidates, GPU {t_gpu:.1} s; ok: f64 {}, f32 {}, GPU {}; compared {compared}",
            r64.iter().filter(|s| s.is_ok()).count(),
            r32.iter().filter(|s| s.is_ok()).count(),
            g.iter().filter(|s| s.is_ok()).count(),
        );
        assert!(
            compared >= n / 4,
            "{name}: only {compared} candidates to compare"
        );
        // Status (ok or diverged) as the f64 reference: candidates at the edge of divergence may
        // go either way in f32 (the f32 reference itself disagrees with f64 on some), so the GPU
        // may disagree on at most twice as many as the f32 reference, plus 1 % of the batch.
        let disagree = |a: &[Score]| {
            a.iter()
                .zip(&r64)
                .enumerate()
                .filter(|(_, (x, y))| x.is_ok() != y.is_ok())
                .map(|(c, _)| c)
                .collect::<Vec<_>>()
        };
        let (dg, dr) = (disagree(&g), disagree(&r32));
        eprintln!("  status differs from f64: GPU {dg:?}, f32 reference {dr:?}");
        assert!(
            dg.len() <= 2 * dr.len() + n / 100,
            "{name}: GPU status differs from f64 on {} candidates {dg:?}, the f32 reference on {}",
            dg.len(),
            dr.len()
        );
        for (k, what) in QUANTITIES.iter().enumerate() {
            let floor = 1e-3;
            let (g50, r50) = (quantile(&eg[k], 0.5), quantile(&er[k], 0.5));
            let (g90, r90) = (quantile(&eg[k], 0.9), quantile(&er[k], 0.9));
            eprintln!(
                "  {what}: median GPU {g50:.2e} / f32 {r50:.2e}, 90 % GPU {g90:.2e} / f32 {r90:.2e}, max GPU {:.2e} / f32 {:.2e}",
                quantile(&eg[k], 1.0),
                quantile(&er[k], 1.0)
            );
            for (q, gq, rq) in [("median", g50, r50), ("90th percentile", g90, r90)] {
                assert!(
                    gq <= 10.0 * rq + floor,
                    "{name} {what}: GPU {q} error {gq:e} exceeds 10 x the f32 reference's {rq:e} + {floor:e}"
                );
            }
        }
    }
}

/// Determinism: the same batch twice gives bit-identical scores; invalid candidates (NaN, out of
/// [0, 1]) mixed into the batch are marked and leave their neighbours' scores unchanged.
#[test]
fn batches_are_deterministic_and_contain_bad_candidates() {
    deterministic_and_contained(Kernel::Invocations, 70);
}

/// llvmpipe's loop budget (65 535 iterations of all an invocation's loops, after which each
/// loop ends silently): a batch asked for dispatches longer than the budget holds is caught by
/// the kernel's probe (`loop_budget_spent`) and run again in shorter dispatches, scoring bit for
/// bit as in the calibrated dispatches; never what the cut loops left.
#[test]
fn a_batch_cut_by_the_loop_budget_is_run_again_and_scores_the_same() {
    let Some(ctx) = context_with(Kernel::Invocations) else {
        return;
    };
    let f = flight("eagle_cruise");
    let opts = RunOptions::of_flight(&f);
    let setup = BeatSetup::first_of_flight(&f, &opts);
    let params = random_params(11, 8);
    let mut gpu = GpuFlight::new(&ctx, &setup, params.len()).unwrap();
    let calibrated = gpu.steps_per_dispatch(Integrator::Rk4);
    let mut t = BatchTimes::default();
    let a = gpu.evaluate(&setup, &params, &mut t).unwrap();
    assert_eq!(t.loop_budget_reruns, 0, "the calibrated dispatches fit");
    // The whole timeline window per dispatch. Where the calibration found it over budget (its
    // one candidate at rest runs the same loops as these, or fewer), the guard must fire.
    gpu.set_steps_per_dispatch(Integrator::Rk4, TIMELINE_WINDOW_STEPS as u32);
    let mut t = BatchTimes::default();
    let b = gpu.evaluate(&setup, &params, &mut t).unwrap();
    eprintln!(
        "calibrated {calibrated} steps per dispatch; asked {TIMELINE_WINDOW_STEPS}: {} reruns, then {}",
        t.loop_budget_reruns,
        gpu.steps_per_dispatch(Integrator::Rk4)
    );
    if calibrated < TIMELINE_WINDOW_STEPS as u32 {
        assert!(t.loop_budget_reruns >= 1, "the overrun went unnoticed");
    }
    for (c, (x, y)) in a.iter().zip(&b).enumerate() {
        assert!(x.is_ok(), "{c}: {:?}", x.status);
        assert_eq!(x.energy.to_bits(), y.energy.to_bits(), "candidate {c}");
        assert_eq!(x.end.q, y.end.q, "candidate {c}");
        assert_eq!(x.end.v, y.end.v, "candidate {c}");
    }
}

#[test]
fn lanes_kernel_batches_are_deterministic_and_contain_bad_candidates() {
    deterministic_and_contained(Kernel::Lanes, 20);
}

/// `n` candidates; candidates 3 and min(n, 45) - 5 are made invalid.
fn deterministic_and_contained(kernel: Kernel, n: usize) {
    let Some(ctx) = context_with(kernel) else {
        return;
    };
    let f = flight("sparrow_cruise");
    let opts = RunOptions::of_flight(&f);
    let setup = BeatSetup::first_of_flight(&f, &opts);
    let mut ev = BatchEvaluator::gpu(ctx);
    let clean = random_params(7, n);
    let bad = [3, n.min(45) - 5];
    let a = ev.evaluate(&setup, &clean).unwrap();
    let b = ev.evaluate(&setup, &clean).unwrap();
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.energy.to_bits(), y.energy.to_bits());
        assert_eq!(x.end.q, y.end.q);
    }
    let mut mixed = clean.clone();
    mixed[bad[0]].values[5] = f64::NAN;
    mixed[bad[1]].values[0] = 1.5;
    let m = ev.evaluate(&setup, &mixed).unwrap();
    for (c, (x, y)) in m.iter().zip(&a).enumerate() {
        if bad.contains(&c) {
            assert!(
                matches!(x.status, ScoreStatus::Invalid { .. }),
                "{c}: {:?}",
                x.status
            );
            assert_eq!(x.energy, f64::INFINITY);
        } else {
            assert_eq!(
                x.energy.to_bits(),
                y.energy.to_bits(),
                "candidate {c} changed"
            );
        }
    }
}

/// One force evaluation of the reference in scalar type `T` at `state`: joint forces (PD toward the
/// wingbeat's targets at t = 0, minus damping), body forces of the aerodynamics (world, about each
/// centre of mass, 6 per body), and the feathers' bend and twist equilibria, all as f64.
fn reference_forces<T: wingfarm::reference::Real>(
    flyer: &wingfarm::scene::Flyer,
    params: &WingbeatParams,
    state: &wingfarm::reference::State<f64>,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    use wingfarm::aero::AeroForces;
    use wingfarm::control::WingbeatController;
    use wingfarm::reference::{Mechanism, forces_at};
    let model = &flyer.model;
    let f = |x: T| nalgebra::try_convert::<T, f64>(x).unwrap();
    let s: wingfarm::reference::State<T> = state.cast();
    let mech = Mechanism::<T>::new(model);
    let mut aero = AeroForces::<T>::new(model, flyer.aero.as_ref().unwrap()).unwrap();
    let config = flyer.wingbeat.as_ref().unwrap();
    let mut control = WingbeatController::<T>::new(model, config, None, params, 0.0).unwrap();
    // The flight's force side: aero, then control.
    let (mut tau, fext, _) =
        forces_at(&mut (&mut aero, &mut control), &mech, T::zero(), &s.q, &s.v);
    for b in &mech.bodies {
        for i in b.v_index..b.v_index + b.nv {
            tau[i] -= b.damping * s.v[i];
        }
    }
    let body: Vec<f64> = fext
        .iter()
        .flat_map(|b| {
            b.force
                .iter()
                .chain(b.torque.iter())
                .map(|&x| f(x))
                .collect::<Vec<_>>()
        })
        .collect();
    let eq: Vec<f64> = aero
        .feather_state
        .bend_eq
        .iter()
        .chain(&aero.feather_state.twist_eq)
        .map(|&x| f(x))
        .collect();
    (tau.into_iter().map(f).collect(), body, eq)
}

/// Stages `feathers` → `aero` → `control` of the flight kernel on random states of the eagle (joint
/// angles and rates random, the trunk moving forward at about 12 m/s, feathers unbent) and random
/// wingbeats, batch of 37: joint forces, body forces and feather equilibria against the f64
/// reference, within 10 × the f32 reference's own error (plus 1e-6 of the quantity's scale).
#[test]
fn force_stages_match_the_f32_reference() {
    force_stages_match(Kernel::Invocations);
}

#[test]
fn force_stages_of_the_lanes_kernel_match_the_f32_reference() {
    force_stages_match(Kernel::Lanes);
}

fn force_stages_match(kernel: Kernel) {
    use wingfarm::farm::gpu::GpuBatch;
    use wingfarm::farm::layout::BEAT_STRIDE;
    use wingfarm::farm::pack_flight::{beat_steps, beat_words, pack_flyer, timeline_words};
    let Some(ctx) = context_with(kernel) else {
        return;
    };
    let f = flight("eagle_cruise");
    let flyer = &f.flyer;
    let model = &flyer.model;
    let config = flyer.wingbeat.as_ref().unwrap();
    let mut pack = pack_flyer(flyer).unwrap();
    pack.set_dt(f.dt);
    let n = 37;
    let batch = GpuBatch::new_flight(&ctx, model, &pack, n, 4).unwrap();
    assert_eq!(batch.kernel(), kernel);
    let params = random_params(11, n);
    let states: Vec<_> = (0..n)
        .map(|c| {
            let mut s = wingfarm::reference::random_state(model, 500 + c as u64);
            s.v[3] += 12.0; // forward speed of the trunk, body frame
            s
        })
        .collect();
    let s32: Vec<_> = states.iter().map(|s| s.cast::<f32>()).collect();
    batch.upload(&s32, None);
    let mut words = vec![0f32; n * BEAT_STRIDE];
    for (c, p) in params.iter().enumerate() {
        let (steps, t_b) = beat_steps(config, None, p, 0.0, 0.0, f.dt);
        let beat = wingfarm::wingbeat::Beat::new(p, config);
        beat_words(
            &beat,
            t_b,
            steps,
            &mut words[c * BEAT_STRIDE..(c + 1) * BEAT_STRIDE],
        );
    }
    let still = wingfarm::aero::Wind::still();
    batch.upload_flight(
        &words,
        vec![timeline_words(&still, None, 0.0, 0.0, f.dt, 1)],
    );
    batch.reset_flight(n, None);
    let probes = batch.probe(n, 0.0).unwrap();
    let eqs = batch.feather_equilibria(n).unwrap();
    // Largest error per quantity, relative to the largest magnitude of that quantity in the batch.
    let names = ["joint forces", "body forces", "feather equilibria"];
    let (mut scale, mut err_gpu, mut err_ref) = ([0f64; 3], [0f64; 3], [0f64; 3]);
    for c in 0..n {
        let r64 = reference_forces::<f64>(flyer, &params[c], &states[c]);
        let r32 = reference_forces::<f32>(flyer, &params[c], &states[c]);
        let p = &probes[c];
        let gpu_body: Vec<f64> = p.fext.iter().flatten().map(|&x| x as f64).collect();
        let (bend, twist) = &eqs[c];
        let gpu_eq: Vec<f64> = bend.iter().chain(twist).map(|&x| x as f64).collect();
        let gpu_tau: Vec<f64> = p.tau.iter().map(|&x| x as f64).collect();
        let sets = [
            (&gpu_tau, &r32.0, &r64.0),
            (&gpu_body, &r32.1, &r64.1),
            (&gpu_eq, &r32.2, &r64.2),
        ];
        for (k, (g, r, e)) in sets.into_iter().enumerate() {
            assert_eq!(g.len(), e.len(), "{}", names[k]);
            for i in 0..e.len() {
                scale[k] = scale[k].max(e[i].abs());
                err_gpu[k] = err_gpu[k].max((g[i] - e[i]).abs());
                err_ref[k] = err_ref[k].max((r[i] - e[i]).abs());
            }
        }
    }
    for k in 0..3 {
        let (g, r) = (err_gpu[k] / scale[k], err_ref[k] / scale[k]);
        eprintln!(
            "{}: GPU {g:.2e}, f32 reference {r:.2e} (of scale {:.3e})",
            names[k], scale[k]
        );
        assert!(scale[k] > 0.0, "{}: all zero", names[k]);
        assert!(
            g <= 10.0 * r + 1e-6,
            "{}: GPU error {g:e} exceeds 10 x the f32 reference's {r:e} (relative to {:e})",
            names[k],
            scale[k]
        );
    }
}
