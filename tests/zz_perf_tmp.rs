mod common;
use wingfarm::model::JointKind;
use wingfarm::reference::*;
#[test]
fn perf() {
    let model = common::random_model(5, JointKind::Free, 17);
    let mech = Mechanism::<f64>::new(&model);
    let mut ws = Workspace::new(&mech);
    let s = random_state(&model, 1);
    let tau = vec![0.0; model.nv];
    let mut qdd = vec![0.0; model.nv];
    let n = 200000;
    let t0 = std::time::Instant::now();
    for _ in 0..n {
        forward_dynamics(
            &mech,
            &mut ws,
            std::hint::black_box(&s.q),
            &s.v,
            &tau,
            &[],
            &mut qdd,
        );
    }
    eprintln!(
        "ABA nv={} : {:.3} us",
        model.nv,
        t0.elapsed().as_secs_f64() / n as f64 * 1e6
    );
}
