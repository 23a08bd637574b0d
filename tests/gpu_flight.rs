//! Whole wingbeats on the GPU flight kernels (feathers, aerodynamics, wingbeat control, objective)
//! against the f64 reference, on the software adapter (lavapipe in CI).
//!
//! Without an adapter these tests print a notice and pass, except under CI (the `CI` environment
//! variable), where a missing adapter fails them.

use rand::{RngExt, SeedableRng};
use wingfarm::farm::gpu::GpuContext;
use wingfarm::farm::{BatchEvaluator, BeatSetup, Precision, Score, ScoreStatus};
use wingfarm::flight::RunOptions;
use wingfarm::scene::{Flight, load_flight};
use wingfarm::wingbeat::{N_PARAMS, WingbeatParams};

fn gpu() -> Option<GpuContext> {
    match GpuContext::new(None) {
        Ok(ctx) => {
            eprintln!("adapter: {} ({})", ctx.adapter.name, ctx.adapter.backend);
            Some(ctx)
        }
        Err(e) if std::env::var_os("CI").is_some() => panic!("CI requires a wgpu adapter: {e}"),
        Err(e) => {
            eprintln!("skipping GPU test: {e}");
            None
        }
    }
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

struct Errors {
    pos: f64,
    vel: f64,
    terms: [f64; 6],
}

fn errors(a: &[Score], b: &[Score]) -> (Errors, usize) {
    let mut e = Errors {
        pos: 0.0,
        vel: 0.0,
        terms: [0.0; 6],
    };
    let mut ok = 0;
    for (x, y) in a.iter().zip(b) {
        if !(x.is_ok() && y.is_ok()) {
            continue;
        }
        ok += 1;
        e.pos = e.pos.max((x.end_trunk.pos - y.end_trunk.pos).norm());
        e.vel = e.vel.max((x.end_trunk.vel - y.end_trunk.vel).norm());
        let (tx, ty) = (x.terms.as_array(), y.terms.as_array());
        for k in 0..6 {
            e.terms[k] = e.terms[k].max(rel(tx[k], ty[k], 1e-3));
        }
    }
    (e, ok)
}

const TERM_NAMES: [&str; 6] = ["E_p", "E_v", "E_q", "E_omega", "E_u", "E_b"];

/// 257 random candidates (not a multiple of the workgroup size) of the first wingbeat of every
/// bundled Wu & Popović flight: the GPU's end position, velocity and every objective term against
/// the f64 reference. Tolerance: the f32 reference's own error on the same candidates is the
/// yardstick (an f32 wingbeat of a chaotic flapping system diverges from f64 by an amount that
/// depends on the candidate); the GPU, f32 with another operation order, must stay within 10 × it,
/// plus an absolute floor of 1 mm / 1 mm/s for positions and velocities and 1e-3 relative for the
/// terms.
#[test]
fn whole_wingbeats_match_the_f64_reference() {
    let Some(ctx) = gpu() else { return };
    let n: usize = std::env::var("WINGFARM_PARITY_CANDIDATES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(257);
    let mut gpu = BatchEvaluator::gpu(ctx);
    for (i, name) in ["eagle_cruise", "raven_cruise", "sparrow_cruise"]
        .iter()
        .enumerate()
    {
        let f = flight(name);
        let opts = RunOptions::of_flight(&f);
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
        let (eg, ok_g) = errors(&g, &r64);
        let (er, ok_r) = errors(&r32, &r64);
        eprintln!(
            "{name}: {n} candidates, GPU {t_gpu:.1} s; ok: f64 {}, f32 {ok_r}, GPU {ok_g}",
            r64.iter().filter(|s| s.is_ok()).count()
        );
        // Same status as the reference for every candidate (ok or diverged).
        for (c, (x, y)) in g.iter().zip(&r64).enumerate() {
            assert_eq!(
                x.is_ok(),
                y.is_ok(),
                "{name} candidate {c}: GPU {:?}, f64 {:?}",
                x.status,
                y.status
            );
        }
        let check = |what: &str, gpu: f64, yard: f64, floor: f64| {
            eprintln!("  {what}: GPU {gpu:.2e}, f32 reference {yard:.2e}");
            assert!(
                gpu <= 10.0 * yard + floor,
                "{name} {what}: GPU error {gpu:e} exceeds 10 x the f32 reference's {yard:e} + {floor:e}"
            );
        };
        check("end position (m)", eg.pos, er.pos, 1e-3);
        check("end velocity (m/s)", eg.vel, er.vel, 1e-3);
        for k in 0..6 {
            check(TERM_NAMES[k], eg.terms[k], er.terms[k], 1e-3);
        }
    }
}

/// Determinism: the same batch twice gives bit-identical scores; invalid candidates (NaN, out of
/// [0, 1]) mixed into the batch are marked and leave their neighbours' scores unchanged.
#[test]
fn batches_are_deterministic_and_contain_bad_candidates() {
    let Some(ctx) = gpu() else { return };
    let f = flight("sparrow_cruise");
    let opts = RunOptions::of_flight(&f);
    let setup = BeatSetup::first_of_flight(&f, &opts);
    let mut ev = BatchEvaluator::gpu(ctx);
    let clean = random_params(7, 70);
    let a = ev.evaluate(&setup, &clean).unwrap();
    let b = ev.evaluate(&setup, &clean).unwrap();
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.energy.to_bits(), y.energy.to_bits());
        assert_eq!(x.end.q, y.end.q);
    }
    let mut mixed = clean.clone();
    mixed[3].values[5] = f64::NAN;
    mixed[40].values[0] = 1.5;
    let m = ev.evaluate(&setup, &mixed).unwrap();
    for (c, (x, y)) in m.iter().zip(&a).enumerate() {
        if c == 3 || c == 40 {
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
