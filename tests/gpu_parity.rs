//! GPU kernels against the f32 and f64 reference on the software adapter (lavapipe in CI).
//!
//! Without an adapter these tests print a notice and pass, except under CI (the `CI` environment
//! variable), where a missing adapter fails them.

mod common;

use common::ConstantTau;

use wingfarm::farm::gpu::GpuBatch;
use wingfarm::model::{Actuation, Model, Motion};
use wingfarm::reference::{
    Integrator, Kinematics, Mechanism, Simulator, State, Workspace, hybrid_dynamics, kinematics,
    random_state,
};

/// The kernel is f32 like the f32 reference but orders its operations differently: its error
/// against f64 must stay within 10 x the f32 reference's own error (plus 1e-6 for quantities that
/// the f32 reference happens to get almost exact).
fn within_f32_yardstick(what: &str, err_ref: f64, err_gpu: f64) {
    eprintln!("{what} error vs f64: f32 reference {err_ref:.1e}, GPU {err_gpu:.1e}");
    assert!(
        err_gpu <= 10.0 * err_ref + 1e-6,
        "{what}: GPU error {err_gpu:e} exceeds 10 x the f32 reference's {err_ref:e}"
    );
}

/// Every preset, plus the eagle with two prescribed wing joints (hybrid dynamics on the GPU).
fn parity_models() -> Vec<Model> {
    let mut models = common::presets();
    let mut hybrid = models
        .iter()
        .find(|m| m.name == "eagle")
        .expect("eagle preset")
        .clone();
    hybrid.name = "eagle_hybrid".into();
    for b in &mut hybrid.bodies {
        if b.joint.name == "shoulder_l_dihedral" || b.joint.name == "elbow_r_bend" {
            b.joint.actuation = Actuation::Prescribed(Motion::Sine {
                amplitude: 0.5,
                frequency: 3.0,
                phase: 0.2,
                offset: 0.1,
            });
        }
    }
    models.push(hybrid);
    models.push(common::random_model(
        77,
        wingfarm::model::JointKind::Prismatic {
            axis: nalgebra::Vector3::z(),
        },
        12,
    ));
    models
}

fn random_taus(model: &Model, n: usize) -> Vec<Vec<f64>> {
    (0..n)
        .map(|c| {
            let m = wingfarm::reference::crba(model, &model.neutral_q());
            (0..model.nv)
                .map(|i| ((c * 31 + i * 7) as f64).sin() * m[(i, i)] * 2.0)
                .collect()
        })
        .collect()
}

/// Stages `kinematics` and `dynamics` (hybrid ABA) on random states: world poses and q̈ against the
/// f32 reference. Batch of 67 (not a multiple of the workgroup size 64).
#[test]
fn kinematics_and_dynamics_stages_match_f32_reference() {
    let Some(ctx) = common::gpu::context() else {
        return;
    };
    for model in parity_models() {
        let n = 67;
        let batch = GpuBatch::new(&ctx, &model, n).unwrap();
        let states: Vec<State<f64>> = (0..n)
            .map(|c| random_state(&model, 1000 + c as u64))
            .collect();
        let taus = random_taus(&model, n);
        let s32: Vec<State<f32>> = states.iter().map(|s| s.cast()).collect();
        let t32: Vec<Vec<f32>> = taus
            .iter()
            .map(|t| t.iter().map(|&x| x as f32).collect())
            .collect();
        batch.upload(&s32, Some(&t32));
        let probes = batch.probe(n, 0.0).unwrap();
        let mech = Mechanism::<f32>::new(&model);
        let mut ws = Workspace::new(&mech);
        let mech64 = Mechanism::<f64>::new(&model);
        let mut ws64 = Workspace::new(&mech64);
        let (mut err_ref, mut err_gpu) = (0f64, 0f64);
        for c in 0..n {
            let mut s = s32[c].clone();
            let mut qdd = vec![0f32; model.nv];
            wingfarm::reference::integrate::set_prescribed(
                &mech,
                0.0,
                &mut s.q,
                &mut s.v,
                Some(&mut qdd),
            );
            // The kernel subtracts damping from the given joint forces, as the simulator does.
            let tau: Vec<f32> = t32[c]
                .iter()
                .enumerate()
                .map(|(i, t)| {
                    let b = mech
                        .bodies
                        .iter()
                        .find(|b| b.v_index <= i && i < b.v_index + b.nv)
                        .unwrap();
                    t - b.damping * s.v[i]
                })
                .collect();
            let mut tau_out = tau.clone();
            hybrid_dynamics(
                &mech,
                &mut ws,
                &s.q,
                &s.v,
                &tau,
                &[],
                &mut qdd,
                &mut tau_out,
            );
            // The same stage in f64 from the same (f32-rounded) inputs.
            let s64: State<f64> = s.cast();
            let tau64: Vec<f64> = tau.iter().map(|&x| x as f64).collect();
            let mut qdd64: Vec<f64> = qdd.iter().map(|&x| x as f64).collect();
            let mut tau64_out = tau64.clone();
            hybrid_dynamics(
                &mech64,
                &mut ws64,
                &s64.q,
                &s64.v,
                &tau64,
                &[],
                &mut qdd64,
                &mut tau64_out,
            );
            let mut kin = Kinematics::new(model.bodies.len());
            kinematics(&mech, &mut kin, &s.q, &s.v);
            let p = &probes[c];
            for i in 0..model.bodies.len() {
                let dp = (nalgebra::Vector3::from(p.world_pos[i]) - kin.world_pos[i]).norm();
                assert!(
                    dp < 1e-5,
                    "{} candidate {c} body {i}: world position off by {dp:e} m",
                    model.name
                );
                let r = nalgebra::Matrix3::from_column_slice(&p.world_rot[i]);
                let dr = (r - kin.world_rot[i]).amax();
                assert!(
                    dr < 1e-5,
                    "{} candidate {c} body {i}: world rotation off by {dr:e}",
                    model.name
                );
            }
            let scale = qdd64.iter().fold(1f64, |m, x| m.max(x.abs()));
            for i in 0..model.nv {
                err_ref = err_ref.max((qdd[i] as f64 - qdd64[i]).abs() / scale);
                err_gpu = err_gpu.max((p.qdd[i] as f64 - qdd64[i]).abs() / scale);
            }
        }
        within_f32_yardstick(
            &format!("{}: q̈ (relative to max |q̈|)", model.name),
            err_ref,
            err_gpu,
        );
    }
}

/// Whole runs (0.1 s of Euler, and of RK4) against the f64 reference: end positions and velocities,
/// with the f32 reference's own error as the yardstick.
#[test]
fn whole_runs_match_f64_reference() {
    let Some(ctx) = common::gpu::context() else {
        return;
    };
    // Models with prescribed joints are left out: the reference applies the impulse of a prescribed
    // velocity change to the free DOFs after each step (Simulator::prescribe_with_impulse) and the
    // kernel does not yet, so they part at the motion's kinks. The hybrid stage itself is checked
    // against the reference in the stage test above.
    let models = parity_models()
        .into_iter()
        .filter(|m| !Mechanism::<f64>::new(m).has_prescribed());
    for model in models {
        for integrator in [Integrator::Euler, Integrator::Rk4] {
            let n = 70;
            let dt = 1e-3;
            let steps = 100;
            let batch = GpuBatch::new(&ctx, &model, n).unwrap();
            let states: Vec<State<f64>> = (0..n)
                .map(|c| random_state(&model, 2000 + c as u64))
                .collect();
            let taus = random_taus(&model, n);
            let s32: Vec<State<f32>> = states.iter().map(|s| s.cast()).collect();
            let t32: Vec<Vec<f32>> = taus
                .iter()
                .map(|t| t.iter().map(|&x| x as f32).collect())
                .collect();
            batch.upload(&s32, Some(&t32));
            batch.run(n, steps, dt as f32, 0.0, integrator, 32).unwrap();
            let (out, status) = batch.download(n, (steps as f64 * dt) as f32).unwrap();
            let (mut err_ref, mut err_gpu) = (0f64, 0f64);
            for c in 0..n {
                let mut sim = Simulator::<f64>::new(&model, integrator, dt);
                let mut s = states[c].clone();
                let mut forces = ConstantTau(taus[c].clone());
                let mut sim32 = Simulator::<f32>::new(&model, integrator, dt);
                let mut s32r = s32[c].clone();
                let mut forces32 = ConstantTau(t32[c].clone());
                for _ in 0..steps {
                    sim.step_with(&mut s, &mut forces);
                    sim32.step_with(&mut s32r, &mut forces32);
                }
                assert_eq!(status[c], 0, "{} candidate {c} marked diverged", model.name);
                let g: State<f64> = out[c].cast();
                let r: State<f64> = s32r.cast();
                let vs = s.v.iter().fold(1f64, |m, x| m.max(x.abs()));
                err_gpu = err_gpu
                    .max(common::max_rel_diff(&g.v, &s.v, vs))
                    .max(common::max_rel_diff(&g.q, &s.q, 1.0));
                err_ref = err_ref
                    .max(common::max_rel_diff(&r.v, &s.v, vs))
                    .max(common::max_rel_diff(&r.q, &s.q, 1.0));
            }
            within_f32_yardstick(
                &format!("{} {integrator:?} {steps} steps: state", model.name),
                err_ref,
                err_gpu,
            );
        }
    }
}

/// The same batch twice gives bit-identical states.
#[test]
fn runs_are_deterministic() {
    let Some(ctx) = common::gpu::context() else {
        return;
    };
    let model = common::presets()
        .into_iter()
        .find(|m| m.name == "eagle")
        .unwrap();
    let n = 100;
    let batch = GpuBatch::new(&ctx, &model, n).unwrap();
    let s32: Vec<State<f32>> = (0..n)
        .map(|c| random_state(&model, c as u64).cast())
        .collect();
    let mut results = vec![];
    for _ in 0..2 {
        batch.upload(&s32, None);
        batch.run(n, 50, 1e-3, 0.0, Integrator::Euler, 16).unwrap();
        results.push(batch.download(n, 0.05).unwrap());
    }
    for c in 0..n {
        let (a, b) = (&results[0].0[c], &results[1].0[c]);
        assert!(
            a.q.iter()
                .zip(&b.q)
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "candidate {c}: q differs between runs"
        );
        assert!(
            a.v.iter()
                .zip(&b.v)
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "candidate {c}: v differs between runs"
        );
    }
}

/// Wild candidates (NaN or absurd velocities) are marked diverged and do not change their
/// neighbours: the normal candidates of a mixed batch equal those of a batch run alone.
#[test]
fn diverging_candidates_are_contained() {
    let Some(ctx) = common::gpu::context() else {
        return;
    };
    let model = common::presets()
        .into_iter()
        .find(|m| m.name == "raven")
        .unwrap();
    let n = 65;
    let normal: Vec<State<f32>> = (0..n)
        .map(|c| random_state(&model, 500 + c as u64).cast())
        .collect();
    let mut mixed = normal.clone();
    for c in (0..n).step_by(4) {
        if c % 8 == 0 {
            mixed[c].v[7] = f32::NAN;
        } else {
            mixed[c].v[7] = 1e7;
        }
    }
    let batch = GpuBatch::new(&ctx, &model, n).unwrap();
    let run = |states: &[State<f32>]| {
        batch.upload(states, None);
        batch.run(n, 40, 1e-3, 0.0, Integrator::Euler, 10).unwrap();
        batch.download(n, 0.04).unwrap()
    };
    let (alone, st_alone) = run(&normal);
    let (with_wild, st_mixed) = run(&mixed);
    for c in 0..n {
        if c % 4 == 0 {
            assert_eq!(st_mixed[c], 1, "wild candidate {c} not marked diverged");
        } else {
            assert_eq!(
                st_mixed[c], st_alone[c],
                "candidate {c}: status changed by its neighbours"
            );
            assert!(
                with_wild[c]
                    .q
                    .iter()
                    .zip(&alone[c].q)
                    .all(|(x, y)| x.to_bits() == y.to_bits()),
                "candidate {c}: state changed by wild neighbours"
            );
        }
    }
}
