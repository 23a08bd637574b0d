//! Mixed batches: candidates that each carry their own setup (parameters, start state and
//! feathers, wind with and without gusts, path, start time, t_i and previous wingbeat,
//! integrator) are scored in one call of the batch evaluator — on the GPU in one device batch —
//! and each point's score is bit-identical to the point scored alone (same backend), on the CPU
//! and on the GPU backend. The optimizer's shared-setup call is the special case: it scores
//! exactly as the same candidates in a mixed batch.
//!
//! The eagle at Δt = 2 ms (half the steps of the bundled 1 ms, to keep the test fast; whatever a
//! point does, diverging included, must not depend on its neighbours). On the CPU every point is
//! also scored alone; on the GPU every point is also scored in two other batches (reversed, and
//! with its kind only) and 16 points alone (see the test).
//!
//! Without an adapter the GPU test prints a notice and passes, except under CI.

use nalgebra::UnitQuaternion;
use rand::{RngExt, SeedableRng};
use wingfarm::aero::{FeatherState, GustSpec, RampShape, WindSpec};
use wingfarm::farm::gpu::GpuContext;
use wingfarm::farm::{BatchEvaluator, BeatSetup, Candidate, Precision, Score};
use wingfarm::flight::RunOptions;
use wingfarm::objective::Path;
use wingfarm::reference::State;
use wingfarm::scene::{Flight, load_flight};
use wingfarm::wingbeat::{N_PARAMS, WingbeatParams};

/// Points of the mixed batch: more than 256 (past one workgroup multiple and not a power of two).
const N: usize = 264;
/// Time step of every point, s.
const DT: f64 = 0.002;

fn load(name: &str) -> Flight {
    load_flight(std::path::Path::new(&format!(
        "{}/scenes/flights/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    )))
    .unwrap()
}

/// What each point owns; [`Points::candidates`] borrows it.
struct Points {
    flight: Flight,
    other_path: Path,
    params: Vec<WingbeatParams>,
    prev: WingbeatParams,
    starts: Vec<State<f64>>,
    opts: Vec<RunOptions>,
    feathers: Vec<Option<FeatherState<f64>>>,
    /// Per point: kind (see [`Points::new`]).
    kinds: Vec<usize>,
}

/// Kinds of points, cycling: 0 the flight as it is; 1 another start (speed, pitch) in a steady
/// wind; 2 a gust; 3 the same gust on a steady wind; 4 bent feathers at the start; 5 a previous
/// wingbeat blended in (t_i after the start) on another path; 6 another gust; 7 invalid
/// parameters; 8 semi-implicit Euler (unstable at this Δt with the eagle's PD gains: these
/// points diverge, and must do so at the same step in the same state alone); 9 a later start time (the gust of kind 2 read later, and a
/// previous wingbeat on that clock).
const KINDS: usize = 10;
const INVALID: usize = 7;
const EULER: usize = 8;

impl Points {
    fn new() -> Self {
        let flight = load("eagle_cruise");
        let other_path = load("eagle_gust").path;
        let mut rng = rand::rngs::StdRng::seed_from_u64(10);
        let mut u = move || rng.random::<f64>();
        let n_feathers = {
            let aero = flight.flyer.aero.as_ref().unwrap();
            aero.compile::<f64>(&flight.flyer.model).unwrap().feathers
        };
        let (ns, nf) = (n_feathers.segment_count(), n_feathers.feathers.len());
        let base = RunOptions {
            dt: DT,
            ..RunOptions::of_flight(&flight)
        };
        let gust = |start: f64, v: [f64; 3]| GustSpec {
            start,
            duration: 0.2,
            velocity: v,
            ramp: 0.05,
            shape: RampShape::Smooth,
        };
        let mut p = Points {
            params: Vec::new(),
            prev: WingbeatParams::neutral(),
            starts: Vec::new(),
            opts: Vec::new(),
            feathers: Vec::new(),
            kinds: Vec::new(),
            flight,
            other_path,
        };
        for c in 0..N {
            let kind = c % KINDS;
            let mut params = WingbeatParams::neutral();
            for i in 0..N_PARAMS {
                params.values[i] = u();
            }
            if kind == INVALID {
                params.values[c % N_PARAMS] = 1.0 + u();
            }
            let mut start = p.flight.initial.clone();
            let mut opts = base.clone();
            let mut feathers = None;
            match kind {
                1 => {
                    let rot = UnitQuaternion::from_euler_angles(
                        0.0,
                        (10.0 * u() - 5.0).to_radians(),
                        0.0,
                    );
                    start.q[3..7].copy_from_slice(&[rot.w, rot.i, rot.j, rot.k]);
                    start.v[3] *= 0.8 + 0.4 * u();
                    start.q[2] += 5.0 * u();
                    opts.wind.uniform = [4.0 * u() - 2.0, 2.0 * u() - 1.0, u() - 0.5];
                }
                2 => opts.wind.gusts = vec![gust(0.05, [0.0, 4.0, 0.0])],
                3 => {
                    opts.wind.gusts = vec![gust(0.05, [0.0, 4.0, 0.0])];
                    opts.wind.uniform = [-1.0, 0.0, 0.5];
                }
                4 => {
                    feathers = Some(FeatherState {
                        bend: (0..ns).map(|_| 0.05 * (u() - 0.5)).collect(),
                        twist: (0..nf).map(|_| 0.05 * (u() - 0.5)).collect(),
                        bend_eq: vec![0.0; ns],
                        twist_eq: vec![0.0; nf],
                    });
                    opts.wind.uniform = [0.0, 0.0, 2.0 * u() - 1.0];
                }
                6 => {
                    opts.wind = WindSpec {
                        uniform: [0.0; 3],
                        gusts: vec![gust(0.0, [0.0, 0.0, -3.0])],
                    }
                }
                8 => opts.integrator = wingfarm::reference::Integrator::Euler,
                9 => opts.wind.gusts = vec![gust(0.05, [0.0, 4.0, 0.0])],
                _ => {}
            }
            match kind {
                // Starts 0.03 s before its t_i, the previous wingbeat blended in.
                5 => start.t = 0.0,
                9 => start.t = 0.11,
                _ => {}
            }
            p.params.push(params);
            p.starts.push(start);
            p.opts.push(opts);
            p.feathers.push(feathers);
            p.kinds.push(kind);
        }
        for i in 0..N_PARAMS {
            p.prev.values[i] = 0.3 + 0.4 * (i as f64 / N_PARAMS as f64);
        }
        p
    }

    fn candidate(&self, c: usize) -> Candidate<'_> {
        let f = &self.flight;
        let blended = matches!(self.kinds[c], 5 | 9);
        Candidate {
            setup: BeatSetup {
                flyer: &f.flyer,
                opts: &self.opts[c],
                start: &self.starts[c],
                start_feathers: self.feathers[c].as_ref(),
                prev: blended.then_some(&self.prev),
                t_start: self.starts[c].t + if blended { 0.03 } else { 0.0 },
                path: if blended { &self.other_path } else { &f.path },
                weights: &f.flyer.weights,
            },
            params: &self.params[c],
        }
    }

    fn candidates(&self) -> Vec<Candidate<'_>> {
        (0..N).map(|c| self.candidate(c)).collect()
    }
}

/// Every bit of a score: status, E, terms, end state, end feathers, steps.
fn same(a: &Score, b: &Score) -> Result<(), String> {
    let bits = |s: &Score| {
        let mut v: Vec<u64> = vec![s.energy.to_bits(), s.steps as u64];
        v.extend(s.terms.as_array().iter().map(|x| x.to_bits()));
        v.extend(s.end.q.iter().chain(&s.end.v).map(|x| x.to_bits()));
        v.push(s.end.t.to_bits());
        if let Some(f) = &s.end_feathers {
            v.extend(f.bend.iter().chain(&f.twist).map(|x| x.to_bits()));
        }
        v
    };
    if a.status != b.status {
        return Err(format!("status {:?} vs {:?}", a.status, b.status));
    }
    if bits(a) != bits(b) {
        return Err(format!(
            "E {} vs {} (or the end state differs)",
            a.energy, b.energy
        ));
    }
    Ok(())
}

fn check_alone(ev: &mut BatchEvaluator, p: &Points, mixed: &[Score], which: &[usize]) {
    for &c in which {
        let alone = ev.evaluate_mixed(&[p.candidate(c)]).unwrap();
        if let Err(e) = same(&mixed[c], &alone[0]) {
            panic!("point {c} (kind {}): mixed vs alone: {e}", p.kinds[c]);
        }
    }
}

/// The kinds scored ok at least once, so the comparison covers real wingbeats of every kind.
fn assert_kinds_scored(p: &Points, scores: &[Score]) {
    let ok: Vec<usize> = (0..KINDS)
        .map(|k| {
            (0..N)
                .filter(|&c| p.kinds[c] == k && scores[c].is_ok())
                .count()
        })
        .collect();
    eprintln!("ok points per kind: {ok:?}");
    for kind in (0..KINDS).filter(|&k| k != INVALID && k != EULER) {
        assert!(
            (0..N).any(|c| p.kinds[c] == kind && scores[c].is_ok()),
            "no point of kind {kind} ended ok"
        );
    }
    assert!(
        (0..N).all(|c| (p.kinds[c] == INVALID)
            == matches!(
                scores[c].status,
                wingfarm::farm::ScoreStatus::Invalid { .. }
            )),
        "exactly the points of kind {INVALID} are invalid"
    );
    assert!(
        (0..N).filter(|&c| p.kinds[c] == EULER).all(|c| matches!(
            scores[c].status,
            wingfarm::farm::ScoreStatus::Diverged { step, .. } if step > 1
        )),
        "the Euler points run (and diverge) as Euler"
    );
}

#[test]
fn cpu_mixed_points_score_as_alone() {
    let p = Points::new();
    let mut ev = BatchEvaluator::cpu(Precision::F64);
    let mixed = ev.evaluate_mixed(&p.candidates()).unwrap();
    assert_eq!(mixed.len(), N);
    assert_kinds_scored(&p, &mixed);
    check_alone(&mut ev, &p, &mixed, &(0..N).collect::<Vec<_>>());
    // The shared-setup call is the special case.
    let c0 = p.candidate(0);
    let shared: Vec<WingbeatParams> = (0..N).step_by(KINDS).map(|c| p.params[c]).collect();
    let scores = ev.evaluate(&c0.setup, &shared).unwrap();
    for (k, c) in (0..N).step_by(KINDS).enumerate() {
        same(&mixed[c], &scores[k]).unwrap_or_else(|e| panic!("point {c}: shared vs mixed: {e}"));
    }
}

#[test]
fn gpu_mixed_points_score_as_alone() {
    let ctx = match GpuContext::new(None) {
        Ok(ctx) => ctx,
        Err(e) if std::env::var_os("CI").is_some() => panic!("CI requires a wgpu adapter: {e}"),
        Err(e) => {
            eprintln!("skipping GPU test: {e}");
            return;
        }
    };
    eprintln!("adapter: {} ({})", ctx.adapter.name, ctx.adapter.backend);
    let p = Points::new();
    let mut ev = BatchEvaluator::gpu(ctx);
    ev.prepare(&p.candidate(0).setup, N).unwrap();
    let before = ev.times.batches;
    let mixed = ev.evaluate_mixed(&p.candidates()).unwrap();
    assert_eq!(mixed.len(), N);
    assert_eq!(
        ev.times.batches - before,
        1,
        "every kind in one device batch"
    );
    assert_kinds_scored(&p, &mixed);
    // Every point in two other batches: the batch reversed (another lane, workgroup and
    // neighbours) and the batch of its kind only (another batch size, step count and timeline
    // grouping); and two points of each kind alone (a lone candidate costs about as much as a
    // workgroup on the software adapter: all 264 alone would take minutes).
    let rev: Vec<Candidate<'_>> = p.candidates().into_iter().rev().collect();
    let reversed = ev.evaluate_mixed(&rev).unwrap();
    for c in 0..N {
        same(&mixed[c], &reversed[N - 1 - c])
            .unwrap_or_else(|e| panic!("point {c} (kind {}): mixed vs reversed: {e}", p.kinds[c]));
    }
    for kind in 0..KINDS {
        let idx: Vec<usize> = (0..N).filter(|&c| p.kinds[c] == kind).collect();
        let batch: Vec<Candidate<'_>> = idx.iter().map(|&c| p.candidate(c)).collect();
        let scores = ev.evaluate_mixed(&batch).unwrap();
        for (k, &c) in idx.iter().enumerate() {
            same(&mixed[c], &scores[k])
                .unwrap_or_else(|e| panic!("point {c} (kind {kind}): mixed vs its kind: {e}"));
        }
        check_alone(&mut ev, &p, &mixed, &idx[..2]);
    }
    // The shared-setup call (the optimizer's) is the special case.
    let c0 = p.candidate(0);
    let shared: Vec<WingbeatParams> = (0..N).step_by(KINDS).map(|c| p.params[c]).collect();
    let scores = ev.evaluate(&c0.setup, &shared).unwrap();
    for (k, c) in (0..N).step_by(KINDS).enumerate() {
        same(&mixed[c], &scores[k]).unwrap_or_else(|e| panic!("point {c}: shared vs mixed: {e}"));
    }
}
