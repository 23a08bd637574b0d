//! Batch throughput on the default adapter, by population size:
//! - `farm/eagle`: the skeleton-only kernel (kinematics, hybrid ABA, semi-implicit Euler), bird-steps
//!   per second;
//! - `wingbeats/eagle_cruise`: whole candidate wingbeats of the eagle cruise (feathers, aerodynamics,
//!   control, objective; RK4, Δt = 1 ms, 375 steps) through the `BatchEvaluator`, on the GPU backend
//!   and, for comparison, the CPU backend (rayon over the f64 reference); elements = wingbeats.
//!
//! `cargo bench --bench farm`. Without an adapter the GPU parts print a notice and measure nothing.
//! `wingfarm bench` measures the same with the upload/dispatch/readback split.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use wingfarm::farm::gpu::{GpuBatch, GpuContext};
use wingfarm::reference::{Integrator, State, random_state};

const STEPS: u32 = 32;

fn farm(c: &mut Criterion) {
    let ctx = match GpuContext::new(None) {
        Ok(ctx) => ctx,
        Err(e) => {
            eprintln!("no GPU benchmark: {e}");
            return;
        }
    };
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/birds/eagle.toml");
    let model = wingfarm::scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let max = 16384;
    let batch = GpuBatch::new(&ctx, &model, max).expect("batch");
    let mut group = c.benchmark_group(format!("farm/eagle/{}", ctx.adapter.name));
    group.sample_size(10);
    for n in [64usize, 1024, 4096, 16384] {
        let states: Vec<State<f32>> = (0..n)
            .map(|i| random_state(&model, i as u64).cast())
            .collect();
        group.throughput(Throughput::Elements(n as u64 * STEPS as u64));
        group.bench_function(format!("euler_{STEPS}_steps/population_{n}"), |b| {
            b.iter(|| {
                batch.upload(&states, None);
                batch
                    .run(n, STEPS, 1e-3, 0.0, Integrator::Euler, STEPS)
                    .expect("run");
            })
        });
    }
    group.finish();
}

fn wingbeats(c: &mut Criterion) {
    use wingfarm::farm::{BatchEvaluator, BeatSetup, Precision};
    use wingfarm::flight::{RunOptions, default_params};
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/flights/eagle_cruise.toml");
    let flight = wingfarm::scene::load_flight(&path).unwrap_or_else(|e| panic!("{e}"));
    let opts = RunOptions::of_flight(&flight);
    let setup = BeatSetup::first_of_flight(&flight, &opts);
    let start = default_params(&flight.flyer);
    let population = |n: usize| {
        (0..n)
            .map(|i| {
                let mut p = start;
                for (k, x) in p.values.iter_mut().enumerate() {
                    *x = (*x + 0.05 * ((i * 31 + k * 7) as f64).sin()).clamp(0.0, 1.0);
                }
                p
            })
            .collect::<Vec<_>>()
    };
    let mut group = c.benchmark_group("wingbeats/eagle_cruise");
    group.sample_size(10);
    match GpuContext::new(None) {
        Ok(ctx) => {
            let name = ctx.adapter.name.clone();
            let mut gpu = BatchEvaluator::gpu(ctx);
            gpu.prepare(&setup, 1024).expect("kernels");
            for n in [64usize, 256, 1024] {
                let params = population(n);
                group.throughput(Throughput::Elements(n as u64));
                group.bench_function(format!("gpu {name}/population_{n}"), |b| {
                    b.iter(|| gpu.evaluate(&setup, &params).expect("batch"))
                });
            }
        }
        Err(e) => eprintln!("no GPU wingbeat benchmark: {e}"),
    }
    let mut cpu = BatchEvaluator::cpu(Precision::F64);
    let params = population(64);
    group.throughput(Throughput::Elements(64));
    group.bench_function("cpu f64/population_64", |b| {
        b.iter(|| cpu.evaluate(&setup, &params).expect("batch"))
    });
    group.finish();
}

criterion_group!(benches, farm, wingbeats);
criterion_main!(benches);
