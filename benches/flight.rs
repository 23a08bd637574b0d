//! Flight step costs on the reference: one step of the full pipeline (kinematics → feathers →
//! aero → control → dynamics → integrate, plus the objective's kinematics) for each bundled
//! flight scene at its own time step and integrator (RK4), aerodynamics on, off, and held over
//! each step (`rk4:DT:held`), f64.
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
        for (aero, aero_held, what) in [
            (true, false, "aero"),
            (false, false, "no_aero"),
            (true, true, "aero_held"),
        ] {
            let mut opts = RunOptions::of_flight(&flight);
            opts.aero = aero;
            opts.aero_held = aero_held;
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
            let label = format!("flight_step/{name}/{what}");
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
