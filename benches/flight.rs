//! Flight step costs on the reference: one step of the full pipeline (kinematics → feathers →
//! aero → control → dynamics → integrate, plus the objective's kinematics) for each bundled
//! flight scene at its own time step and integrator (RK4), aerodynamics on and off, f64.
//!
//! Run with `cargo bench --bench flight`. The states advance along a real wingbeat (the default
//! parameters), restarted from the flight's initial state every wingbeat.

use criterion::{Criterion, criterion_group, criterion_main};
use wingfarm::flight::{Beats, RunOptions, Runner, default_params};
use wingfarm::objective::ObjectiveAccumulator;
use wingfarm::scene::load_flight;

fn bench_flights(c: &mut Criterion) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/flights");
    for name in [
        "eagle_cruise",
        "raven_cruise",
        "sparrow_cruise",
        "bald_ibis_level",
    ] {
        let flight =
            load_flight(&dir.join(format!("{name}.toml"))).unwrap_or_else(|e| panic!("{e}"));
        let p = default_params(&flight.flyer);
        for aero in [true, false] {
            let mut opts = RunOptions::of_flight(&flight);
            opts.aero = aero;
            let beats = flight.flyer.wingbeat.as_ref().map(|_| Beats {
                prev: None,
                cur: &p,
                t_start: 0.0,
            });
            let mut runner = Runner::<f64>::new(&flight.flyer, &opts, beats).unwrap();
            let mut state = flight.initial.clone();
            let mut acc = ObjectiveAccumulator::new();
            let restart = (0.1 / flight.dt) as usize;
            let mut k = 0;
            let label = format!(
                "flight_step/{name}/{}",
                if aero { "aero" } else { "no_aero" }
            );
            c.bench_function(&label, |b| {
                b.iter(|| {
                    if k == restart {
                        state = flight.initial.clone();
                        k = 0;
                    }
                    k += 1;
                    assert!(runner.step(&mut state));
                    runner.observe(&state, &mut acc);
                })
            });
        }
    }
}

criterion_group!(benches, bench_flights);
criterion_main!(benches);
