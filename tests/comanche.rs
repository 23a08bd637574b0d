//! The Piper Comanche (`scenes/flyers/comanche.toml`, Rashid 1995's fixed-wing check): its
//! linearised modes about the steady glide against the textbook approximations, and the phugoid
//! against the simulated response.
//!
//! Approximations (Etkin & Reid, *Dynamics of Flight: Stability and Control*, ch. 6; Nelson, *Flight Stability and
//! Automatic Control*, ch. 4–5), all written on the model's own Jacobian A = ∂f/∂x so that they
//! do not depend on the sign conventions of the axes:
//! - phugoid: Lanchester T ≈ π √2 V / g (speed change at constant α, drag neglected);
//! - short period: the (q, w) block of A (constant speed, pitch attitude not fed back);
//! - Dutch roll: the (v, r) block (no roll);
//! - roll subsidence: λ ≈ L_p = A[p, p] (pure roll);
//! - spiral: λ ≈ −E/D, the last two coefficients of the lateral quartic det(λI − A_lat).

use nalgebra::{Complex, DMatrix};
use wingfarm::analysis::{self, Mode, TrimProblem};
use wingfarm::flight::{RunOptions, Runner};
use wingfarm::reference::{Integrator, State};

const G: f64 = 9.81;

fn comanche_trim() -> analysis::Trim {
    let flyer =
        wingfarm::scene::load_flyer(std::path::Path::new("scenes/flyers/comanche.toml")).unwrap();
    let mut q = flyer.model.neutral_q();
    q[2] = 1000.0;
    q[3] = 1.0;
    let mut v = vec![0.0; 6];
    v[3] = 55.0; // the trim is at 60 m/s
    let problem = TrimProblem::new(
        flyer,
        RunOptions {
            dt: 0.01,
            integrator: Integrator::Rk4,
            aero_held: false,
            aero: true,
            wind: Default::default(),
        },
        State { t: 0.0, q, v },
    );
    analysis::trim(&problem).unwrap()
}

fn named<'a>(modes: &'a [Mode], name: &str) -> &'a Mode {
    modes
        .iter()
        .find(|m| m.name == name)
        .unwrap_or_else(|| panic!("no {name} among {modes:#?}"))
}

fn lambda(m: &Mode) -> Complex<f64> {
    Complex::new(m.eigenvalue[0], m.eigenvalue[1])
}

/// Eigenvalues of the sub-block of `a` on `idx`.
fn block_eigenvalues(a: &DMatrix<f64>, idx: &[usize]) -> Vec<Complex<f64>> {
    let b = DMatrix::from_fn(idx.len(), idx.len(), |i, j| a[(idx[i], idx[j])]);
    b.complex_eigenvalues().iter().copied().collect()
}

#[test]
fn comanche_modes_match_the_textbook_approximations() {
    let trim = comanche_trim();
    let v = trim.summary.speed;
    let idx = |n: &str| trim.coords.names.iter().position(|x| x == n).unwrap();
    let a = analysis::linearization(&trim, 1e-6).unwrap();
    let modes = analysis::modes_of(&a, &trim.coords, v, None);
    eprintln!("trim {:?}", trim.summary);
    for m in &modes {
        eprintln!("{m:?}");
    }
    // Every mode named, the longitudinal ones longitudinal and the lateral ones lateral: the
    // airframe is symmetric, so the two sets decouple.
    for n in [
        "phugoid",
        "short_period",
        "dutch_roll",
        "roll_subsidence",
        "spiral",
    ] {
        let m = named(&modes, n);
        let lat = m.lateral_fraction.unwrap();
        let want_lateral = !matches!(n, "phugoid" | "short_period");
        assert!(
            if want_lateral {
                lat > 0.999
            } else {
                lat < 1e-3
            },
            "{n}: lateral fraction {lat}"
        );
    }

    // Phugoid against Lanchester.
    let ph = named(&modes, "phugoid");
    let lanchester = std::f64::consts::PI * 2f64.sqrt() * v / G;
    let rel = ph.period_s.unwrap() / lanchester - 1.0;
    eprintln!(
        "phugoid {} s, Lanchester {lanchester} s ({rel:+.4})",
        ph.period_s.unwrap()
    );
    // Lanchester neglects the tail's pitch damping, which lengthens the period: measured
    // +15.0 % (+9.0 % while the downwash was folded into the stabilator's slope, which scaled
    // its pitch damping by 1 − dε/dα too). Asserted here: longer; how much longer is checked
    // against the pitch-damped estimate below (the bound that carries the comparison).
    assert!(rel > 0.0, "phugoid period off Lanchester by {rel}");
    // With pitch damping M_q (tests/glider.rs): the body pitches at the path's rate, the moment
    // M_q γ̇ is balanced by an α change whose lift opposes the phugoid's: T ≈ T_L √(1 + k),
    // k = ½ρ A B / (C m), A = Σ S a_α, B = Σ S a x², C = −Σ S a_α x over the lifting surfaces
    // (force points at body-frame x; the fin does not act in pitch), a_α = a (1 − dε/dα) for a
    // surface in the wing's downwash (an α change moves the wing's α, hence ε) and a for the
    // pitch rate (which the wing's α, hence the downwash, does not see).
    let flyer = &trim.flyer;
    let spec = flyer.aero.as_ref().unwrap();
    let aero = wingfarm::aero::AeroForces::<f64>::new(&flyer.model, spec).unwrap();
    let (mut sa, mut sax, mut sax2) = (0.0, 0.0, 0.0);
    for (i, seg) in aero.model.segments.iter().enumerate() {
        if seg.normal.z.abs() < 0.5 {
            continue; // the fin
        }
        let downwash: f64 = aero
            .model
            .downwash
            .iter()
            .filter(|d| d.segments.contains(&i))
            .map(|d| d.gradient)
            .sum();
        let name = &aero.model.polar_names[seg.polar];
        let slope = match &spec.polars[name] {
            wingfarm::aero::PolarSpec::Linear { lift_slope, .. } => *lift_slope,
            _ => unreachable!(),
        };
        let x = seg.centre.x;
        let slope_alpha = slope * (1.0 - downwash);
        sa += seg.area * slope_alpha;
        sax += seg.area * slope_alpha * x;
        sax2 += seg.area * slope * x * x;
    }
    let k = 0.5 * flyer.model.air_density * sa * sax2 / (-sax * flyer.model.total_mass());
    let t_k = lanchester * (1.0 + k).sqrt();
    let rel_k = ph.period_s.unwrap() / t_k - 1.0;
    eprintln!("pitch-damped Lanchester {t_k} s (k = {k}), linearised off by {rel_k:+.4}");
    // Measured k = 0.19, T_L √(1 + k) 0.24 % from the linearised period; asserted 2 %.
    assert!(
        rel_k.abs() < 0.02,
        "phugoid {:?} vs pitch-damped estimate {t_k}",
        ph.period_s
    );

    // Short period against the (q, w) block.
    let sp = lambda(named(&modes, "short_period"));
    let approx = block_eigenvalues(&a, &[idx("q"), idx("w")])
        .into_iter()
        .find(|l| l.im >= 0.0)
        .unwrap();
    let rel = (sp - approx).norm() / sp.norm();
    eprintln!("short period {sp}, approximation {approx} ({rel:.4})");
    // Measured 0.13 % (the speed and attitude it leaves out are slow); asserted 2 %.
    assert!(rel < 0.02, "short period {sp} vs approximation {approx}");

    // Dutch roll against the (v, r) block.
    let dr = lambda(named(&modes, "dutch_roll"));
    let approx = block_eigenvalues(&a, &[idx("v"), idx("r")])
        .into_iter()
        .find(|l| l.im >= 0.0)
        .unwrap();
    let rel = (dr - approx).norm() / dr.norm();
    eprintln!("dutch roll {dr}, approximation {approx} ({rel:.4})");
    // Measured 2.0 % (the roll it leaves out couples through the dihedral); asserted 10 %.
    assert!(rel < 0.1, "Dutch roll {dr} vs approximation {approx}");

    // Roll subsidence against L_p.
    let rs = lambda(named(&modes, "roll_subsidence"));
    let lp = a[(idx("p"), idx("p"))];
    let rel = (rs.re - lp).abs() / lp.abs();
    eprintln!("roll subsidence {rs}, L_p {lp} ({rel:.4})");
    // Measured 0.23 %; asserted 2 %.
    assert!(rel < 0.02, "roll subsidence {rs} vs L_p {lp}");

    // Spiral against −E/D of the lateral quartic: E = e4, D = −e3 of its roots.
    let lat = block_eigenvalues(&a, &[idx("roll"), idx("p"), idx("r"), idx("v")]);
    let e4: Complex<f64> = lat.iter().product();
    let e3: Complex<f64> = (0..4)
        .map(|i| {
            lat.iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, l)| *l)
                .product::<Complex<f64>>()
        })
        .sum();
    let approx = (e4 / e3).re;
    let sl = lambda(named(&modes, "spiral")).re;
    let rel = (sl - approx).abs() / sl.abs();
    eprintln!("spiral {sl}, −E/D {approx} ({rel:.4})");
    // Measured 0.32 %; asserted 2 %.
    assert!(rel < 0.02, "spiral {sl} vs −E/D {approx}");
}

#[test]
fn comanche_phugoid_period_matches_the_simulated_response() {
    let trim = comanche_trim();
    let modes = analysis::modes(&trim, 1e-6).unwrap();
    let ph = named(&modes, "phugoid");
    // Start 1 % fast on the trim attitude and path; speed error zero crossings give the period.
    let mut x = trim.x.clone();
    let iu = trim.coords.names.iter().position(|n| n == "u").unwrap();
    let iw = trim.coords.names.iter().position(|n| n == "w").unwrap();
    x[iu] *= 1.01;
    x[iw] *= 1.01;
    let mut state = trim.coords.state(&x, 0.0);
    let mut runner = Runner::<f64>::new(&trim.flyer, &trim.opts, None).unwrap();
    let v0 = trim.summary.speed;
    let dt = trim.opts.dt;
    let mut crossings = Vec::new();
    let mut prev = runner.trunk(&state).vel.norm() - v0;
    for _ in 0..(4.5 * ph.period_s.unwrap() / dt) as usize {
        assert!(runner.step(&mut state), "diverged at t = {}", state.t);
        let e = wingfarm::flight::trunk_of(&runner.sim.mech, &runner.kin)
            .vel
            .norm()
            - v0;
        if prev < 0.0 && e >= 0.0 {
            crossings.push(state.t - dt * e / (e - prev));
        }
        prev = e;
    }
    assert!(crossings.len() >= 3, "crossings {crossings:?}");
    let n = crossings.len() - 1;
    let t_sim = (crossings[n] - crossings[0]) / n as f64;
    let rel = t_sim / ph.period_s.unwrap() - 1.0;
    eprintln!(
        "phugoid simulated {t_sim} s, linearised {} s ({rel:+.2e})",
        ph.period_s.unwrap()
    );
    // Measured +5.7e-5 (a 1 % start is nearly linear; the crossings are interpolated);
    // asserted 1e-3.
    assert!(
        rel.abs() < 1e-3,
        "simulated phugoid {t_sim} s vs linearised {:?}",
        ph.period_s
    );
}

#[test]
fn comanche_dutch_roll_from_the_simulated_response_matches_the_linearised_mode() {
    // A yaw-rate kick from the trim excites mostly the Dutch roll; `flight_report` measures the
    // roll angle's swings (period, decay) and must find the linearised mode's period and time to
    // half amplitude.
    let trim = comanche_trim();
    let modes = analysis::modes(&trim, 1e-6).unwrap();
    let dr = named(&modes, "dutch_roll");
    let mut x = trim.x.clone();
    let ir = trim.coords.names.iter().position(|n| n == "r").unwrap();
    x[ir] = 0.05;
    let mut state = trim.coords.state(&x, 0.0);
    let mut runner = Runner::<f64>::new(&trim.flyer, &trim.opts, None).unwrap();
    let sample = |s: &State<f64>| {
        let rot = analysis::coords::quat_of(&s.q[3..7]);
        analysis::RootSample {
            t: s.t,
            pos: nalgebra::Vector3::new(s.q[0], s.q[1], s.q[2]),
            rot,
            vel: rot * nalgebra::Vector3::new(s.v[3], s.v[4], s.v[5]),
            omega: nalgebra::Vector3::new(s.v[0], s.v[1], s.v[2]),
        }
    };
    let mut samples = vec![sample(&state)];
    for _ in 0..(8.0 / trim.opts.dt) as usize {
        assert!(runner.step(&mut state));
        samples.push(sample(&state));
    }
    let r = analysis::flight_report(&samples, 0.0).unwrap();
    let osc = r.roll_oscillation.expect("no roll oscillation found");
    let (tp, th) = (dr.period_s.unwrap(), dr.time_to_half_s.unwrap());
    eprintln!(
        "Dutch roll simulated {} s / {:?} s, linearised {tp} s / {th} s",
        osc.period_s, osc.time_to_half_s
    );
    let rel_p = osc.period_s / tp - 1.0;
    let rel_h = osc.time_to_half_s.unwrap() / th - 1.0;
    // Measured +0.26 % (the extrema fall on 10 ms steps) and +2.6 % (the spiral and roll
    // subsidence in the roll angle, four swings); asserted 2 % and 10 %.
    assert!(rel_p.abs() < 0.02, "period {} vs {tp}", osc.period_s);
    assert!(
        rel_h.abs() < 0.10,
        "time to half {:?} vs {th}",
        osc.time_to_half_s
    );
}

/// Decay of the pitch rate over the first half cycle of the short period after a pitch-rate kick
/// from the trim: |q| at its second extremum over |q| at its first (interpolated extrema of q
/// sampled every step of 2 ms, 2 s).
fn short_period_decay(trim: &analysis::Trim, lag: Option<f64>) -> f64 {
    let mut flyer = trim.flyer.clone();
    for s in &mut flyer.aero.as_mut().unwrap().surfaces {
        if let (Some(d), Some(l)) = (&mut s.downwash, lag) {
            d.lag = wingfarm::aero::DownwashLag::Seconds(l);
        }
    }
    let opts = RunOptions {
        dt: 0.002,
        ..trim.opts.clone()
    };
    let mut x = trim.x.clone();
    let iq = trim.coords.names.iter().position(|n| n == "q").unwrap();
    x[iq] += 0.1;
    let mut state = trim.coords.state(&x, 0.0);
    let mut runner = Runner::<f64>::new(&flyer, &opts, None).unwrap();
    let mut q = vec![state.v[1]];
    for _ in 0..1000 {
        assert!(runner.step(&mut state));
        q.push(state.v[1]);
    }
    let extrema: Vec<f64> = (1..q.len() - 1)
        .filter(|&i| (q[i] - q[i - 1]) * (q[i + 1] - q[i]) < 0.0)
        .map(|i| q[i].abs())
        .collect();
    extrema[1] / extrema[0]
}

#[test]
fn the_downwash_lag_damps_the_short_period() {
    // The lag makes the stabilator meet the downwash of the wing's α of τ = l_t/V ago: when α
    // rises, ε lags behind, the tail's α is higher than the quasi-static one and its lift pitches
    // the nose back down (C_m,α̇ < 0, Etkin & Reid §5.4): more short-period damping. The
    // linearisation about the glide sees the quasi-static downwash only (its −3.49 ± 5.57i);
    // a simulation sees the lag.
    let trim = comanche_trim();
    let quasi_static = short_period_decay(&trim, Some(0.0));
    let lagged = short_period_decay(&trim, None);
    eprintln!(
        "short period, |q| second / first extremum: lag 0 {quasi_static:.4}, l/V {lagged:.4}"
    );
    // Measured 0.124 and 0.025 (σ ≈ 3.7 and 5.8 /s from these two extrema); the quasi-static
    // decay is the linearised mode's e^{σ T/2} = e^{−3.49·0.564} = 0.14 to the extrema's
    // resolution. Asserted: the lag damps, by more than a factor 2 per half cycle.
    assert!(
        lagged < 0.5 * quasi_static,
        "lagged decay {lagged} vs quasi-static {quasi_static}"
    );
}
