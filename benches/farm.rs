//! Batch throughput of the GPU kernels on the default adapter: bird-steps per second (one step of
//! one candidate) by population size, eagle skeleton dynamics (kinematics, hybrid ABA, semi-implicit
//! Euler; the aerodynamics stages are not on the GPU yet).
//!
//! `cargo bench --bench farm`. Without an adapter it prints a notice and measures nothing.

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

criterion_group!(benches, farm);
criterion_main!(benches);
