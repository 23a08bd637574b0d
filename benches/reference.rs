//! Reference step costs: one ABA evaluation and one RK4 step for each bird preset, f64 and f32.
//!
//! Run with `cargo bench --bench reference`. The aim for the 21-DOF eagle is under 3 µs per f64
//! ABA on one core of the development machine.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use wingfarm::model::Model;
use wingfarm::reference::{
    Integrator, Mechanism, Real, Simulator, State, Workspace, forward_dynamics, random_state,
};

fn presets() -> Vec<Model> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/birds");
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .expect("scenes/birds")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    paths.sort();
    paths
        .iter()
        .map(|p| wingfarm::scene::load(p).unwrap_or_else(|e| panic!("{e}")))
        .collect()
}

fn bench_precision<T: Real>(c: &mut Criterion, model: &Model, label: &str) {
    let mech = Mechanism::<T>::new(model);
    let mut ws = Workspace::new(&mech);
    let s: State<T> = random_state(model, 1).cast();
    let tau = vec![T::zero(); model.nv];
    let mut qdd = vec![T::zero(); model.nv];
    c.bench_function(&format!("aba/{}/{label}", model.name), |b| {
        b.iter(|| {
            forward_dynamics(
                &mech,
                &mut ws,
                black_box(&s.q),
                black_box(&s.v),
                &tau,
                &[],
                &mut qdd,
            );
            black_box(&qdd);
        })
    });
    let mut sim =
        Simulator::<T>::from_mechanism(mech.clone(), Integrator::Rk4, nalgebra::convert(1e-4));
    let mut state = s.clone();
    c.bench_function(&format!("rk4_step/{}/{label}", model.name), |b| {
        b.iter(|| {
            sim.step(&mut state);
            if !state.is_finite() {
                state = s.clone();
            }
            black_box(&state);
        })
    });
}

fn reference(c: &mut Criterion) {
    for model in presets() {
        bench_precision::<f64>(c, &model, "f64");
        bench_precision::<f32>(c, &model, "f32");
    }
}

criterion_group!(benches, reference);
criterion_main!(benches);
