//! Trim and modes (`wingfarm::analysis`) against closed forms.
//!
//! 1. Floquet multipliers of the Markus–Yamabe system (a linear periodic system whose frozen
//!    matrices are all stable but whose monodromy matrix has the closed form
//!    diag(−e^{π/2}, −e^{−π})): through the analysis' finite-difference linearization and
//!    eigen-solver, on a flow integrated by RK4.
//! 2. The periodic orbit and Floquet multipliers of a mechanism on the reference: a damped
//!    passive slider riding on a prescribed sinusoidally translating carriage — closed-form
//!    orbit velocity and multipliers {1, e^{−cT/m}} — through `trim` and `modes`.
//! 3. The steady glide of the free glider of `tests/glider.rs` (wing and tail, pitch free)
//!    against its analytic trim: the pitching moment's root α_b, then γ and V.

use nalgebra::{Complex, DMatrix, DVector};
use wingfarm::analysis::{
    self, Coordinates, NewtonSettings, Target, TrimKind, TrimProblem, newton::jacobian,
};
use wingfarm::flight::RunOptions;
use wingfarm::reference::{Integrator, State};
use wingfarm::scene::load_flyer_str;

// ---------------------------------------------------------------------------------------------
// 1. Markus–Yamabe.

/// ẋ = A(t) x, A(t) = [[−1 + 1.5 cos²t, 1 − 1.5 cos t sin t], [−1 − 1.5 sin t cos t,
/// −1 + 1.5 sin²t]] (period π). Fundamental matrix [[e^{t/2} cos t, e^{−t} sin t],
/// [−e^{t/2} sin t, e^{−t} cos t]], so Φ(π) = diag(−e^{π/2}, −e^{−π}): Floquet exponents
/// 1/2 + i and −1 + i (principal logarithm of a negative multiplier: Im = π/T = 1).
fn markus_yamabe(t: f64, x: &DVector<f64>) -> DVector<f64> {
    let (s, c) = t.sin_cos();
    let a = DMatrix::from_row_slice(
        2,
        2,
        &[
            -1.0 + 1.5 * c * c,
            1.0 - 1.5 * c * s,
            -1.0 - 1.5 * s * c,
            -1.0 + 1.5 * s * s,
        ],
    );
    a * x
}

fn rk4_flow(x0: &DVector<f64>, period: f64, steps: usize) -> DVector<f64> {
    let h = period / steps as f64;
    let mut x = x0.clone();
    for k in 0..steps {
        let t = k as f64 * h;
        let k1 = markus_yamabe(t, &x);
        let k2 = markus_yamabe(t + 0.5 * h, &(&x + &k1 * (0.5 * h)));
        let k3 = markus_yamabe(t + 0.5 * h, &(&x + &k2 * (0.5 * h)));
        let k4 = markus_yamabe(t + h, &(&x + &k3 * h));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    x
}

#[test]
fn floquet_multipliers_of_the_markus_yamabe_system_match_the_closed_form() {
    let period = std::f64::consts::PI;
    let mut flow = |x: &DVector<f64>| -> Result<DVector<f64>, ()> { Ok(rk4_flow(x, period, 2000)) };
    let m = jacobian(&mut flow, &DVector::zeros(2), 1e-3).unwrap();
    let exact = [
        -(std::f64::consts::FRAC_PI_2).exp(),
        -(-std::f64::consts::PI).exp(),
    ];
    // The monodromy matrix itself (the flow is linear: differences are exact but for rounding).
    let m_exact = DMatrix::from_row_slice(2, 2, &[exact[0], 0.0, 0.0, exact[1]]);
    let err = (&m - &m_exact).amax();
    eprintln!("Markus–Yamabe monodromy error {err:e}");
    // RK4 at h = π/2000 (error ~ h⁴ · e^{π/2}): measured 2.4e-12; asserted 1e-10.
    assert!(err < 1e-10, "monodromy {m} vs closed form (error {err:e})");
    let mut mus: Vec<Complex<f64>> = analysis::eigen(&m).into_iter().map(|(l, _)| l).collect();
    mus.sort_by(|a, b| a.re.total_cmp(&b.re));
    for (mu, ex) in mus.iter().zip(exact) {
        assert!(
            (mu - Complex::new(ex, 0.0)).norm() < 1e-10 * ex.abs().max(1.0),
            "multiplier {mu} vs {ex}"
        );
    }
    // Exponents: the growing one is +1/2 although every frozen A(t) has eigenvalues
    // −1/4 ± i √7/4 (Markus & Yamabe 1960).
    let lam: Vec<Complex<f64>> = mus
        .iter()
        .map(|&mu| analysis::floquet_exponent(mu, period))
        .collect();
    assert!((lam[0] - Complex::new(0.5, 1.0)).norm() < 1e-10, "{lam:?}");
    assert!((lam[1] - Complex::new(-1.0, 1.0)).norm() < 1e-9, "{lam:?}");
}

// ---------------------------------------------------------------------------------------------
// 2. A damped slider on a prescribed carriage.

const SLIDER_MASS: f64 = 2.0;
const SLIDER_DAMPING: f64 = 3.0;
const CARRIAGE_AMPLITUDE: f64 = 0.1;
const CARRIAGE_FREQUENCY: f64 = 2.0;

fn slider_scene() -> String {
    format!(
        r#"
name = "slider"
gravity = [0, 0, -9.81]

[[link]]
name = "carriage"
mass = 1.0
inertia = [0.1, 0.1, 0.1, 0, 0, 0]
joint = {{ name = "drive", type = "prismatic", axis = [1, 0, 0], actuation = "prescribed",
          motion = {{ type = "sine", amplitude = {CARRIAGE_AMPLITUDE}, frequency = {CARRIAGE_FREQUENCY} }} }}

[[link]]
name = "slider"
parent = "carriage"
mass = {SLIDER_MASS}
inertia = [0.01, 0.01, 0.01, 0, 0, 0]
joint = {{ name = "slide", type = "prismatic", axis = [1, 0, 0], damping = {SLIDER_DAMPING} }}
"#
    )
}

#[test]
fn periodic_orbit_and_multipliers_of_a_damped_slider_match_the_closed_form() {
    // Slider on the carriage x_p = A sin ωt: m (ÿ + ẍ_p) = −c ẏ, so u = ẏ obeys
    // u̇ + k u = A ω² sin ωt (k = c/m), periodic solution u = A ω² (k sin ωt − ω cos ωt)/(k² + ω²);
    // y is neutral. Monodromy over T = 1/f: [[1, (1 − e^{−kT})/k], [0, e^{−kT}]].
    let flyer = load_flyer_str(&slider_scene(), "slider.toml").unwrap();
    let guess = State {
        t: 0.0,
        q: vec![0.0, 0.0],
        v: vec![0.0, 0.0],
    };
    let problem = TrimProblem::new(
        flyer,
        RunOptions {
            dt: 1e-3,
            integrator: Integrator::Rk4,
            aero_held: false,
            aero: false,
            wind: Default::default(),
        },
        guess,
    );
    let trim = analysis::trim(&problem).unwrap();
    let TrimKind::Periodic { period, steps, .. } = trim.kind else {
        panic!("expected a periodic orbit, got {:?}", trim.kind)
    };
    assert_eq!(steps, 500);
    assert!((period - 1.0 / CARRIAGE_FREQUENCY).abs() < 1e-15);
    let (k, w) = (
        SLIDER_DAMPING / SLIDER_MASS,
        std::f64::consts::TAU * CARRIAGE_FREQUENCY,
    );
    let u0 = -CARRIAGE_AMPLITUDE * w * w * w / (k * k + w * w);
    let names = &trim.coords.names;
    assert_eq!(names, &["slide".to_string(), "slide.rate".to_string()]);
    eprintln!("slider orbit velocity error {:e}", (trim.x[1] - u0).abs());
    // RK4 at Δt = 1 ms on a forcing of 2 Hz: measured error 2.4e-10 m/s; asserted 1e-9.
    assert!(
        (trim.x[1] - u0).abs() < 1e-9,
        "orbit velocity {} vs closed form {u0}",
        trim.x[1]
    );
    let m = analysis::linearization(&trim, 1e-6).unwrap();
    let e = (-k * period).exp();
    let m_exact = DMatrix::from_row_slice(2, 2, &[1.0, (1.0 - e) / k, 0.0, e]);
    let err = (&m - &m_exact).amax();
    eprintln!("slider monodromy error {err:e}");
    // The flow is affine in (y, u): central differences are exact but for rounding, and RK4's
    // own error on e^{−kT} (k Δt = 1.5e-3): measured 1.8e-10; asserted 1e-8.
    assert!(err < 1e-8, "monodromy {m} vs closed form (error {err:e})");
    let modes = analysis::modes(&trim, 1e-6).unwrap();
    let mut lam: Vec<f64> = modes.iter().map(|m| m.eigenvalue[0]).collect();
    lam.sort_by(f64::total_cmp);
    // Exponents −k (the slider's velocity relaxes) and 0 (its position is neutral).
    assert!((lam[0] + k).abs() < 1e-7 && lam[1].abs() < 1e-7, "{lam:?}");
    assert!(modes.iter().all(|m| m.multiplier.is_some()));
}

// ---------------------------------------------------------------------------------------------
// 3. Free glider against its analytic trim (the plates of tests/glider.rs).

const RHO: f64 = 1.225;
const G: f64 = 9.81;

#[derive(Clone, Copy)]
struct Plate {
    x: f64,
    incidence_deg: f64,
    span: f64,
    chord: f64,
    ar: f64,
    alpha0_deg: f64,
    cd0: f64,
}

impl Plate {
    fn slope(&self) -> f64 {
        2.0 * std::f64::consts::PI * self.ar / (self.ar + 2.0)
    }
    fn area(&self) -> f64 {
        self.span * self.chord
    }
    /// (c_l, c_d) at α (rad): c_l = a (α − α0), c_d = c_d0 + c_l²/(π e AR), e = 0.9.
    fn eval(&self, alpha: f64) -> (f64, f64) {
        let cl = self.slope() * (alpha - self.alpha0_deg.to_radians());
        (
            cl,
            self.cd0 + cl * cl / (std::f64::consts::PI * 0.9 * self.ar),
        )
    }
}

/// Wing 1 m × 0.125 m at x = +0.03 m (incidence 2°, AR 8, α0 = −2°); tail 0.3 m × 0.1 m at
/// x = −0.6 m (incidence −1°, AR 3, symmetric); c_d0 = 0.02 both.
const PLATES: [Plate; 2] = [
    Plate {
        x: 0.03,
        incidence_deg: 2.0,
        span: 1.0,
        chord: 0.125,
        ar: 8.0,
        alpha0_deg: -2.0,
        cd0: 0.02,
    },
    Plate {
        x: -0.6,
        incidence_deg: -1.0,
        span: 0.3,
        chord: 0.1,
        ar: 3.0,
        alpha0_deg: 0.0,
        cd0: 0.02,
    },
];

fn glider_scene() -> String {
    glider_scene_with(None)
}

/// The glider, the wing carrying `pitching_moment = { cm0, cm_alpha, chord }` when given.
fn glider_scene_with(wing_moment: Option<(f64, f64)>) -> String {
    let mut s = String::from(
        "name = \"glider\"\n\n[[link]]\nname = \"glider\"\nmass = 1.0\n\
         inertia = [0.08, 0.05, 0.12, 0, 0, 0]\njoint = { name = \"root\", type = \"free\" }\n",
    );
    for (k, p) in PLATES.iter().enumerate() {
        s += &format!(
            "\n[aero.polars.p{k}]\ntype = \"linear\"\nlift_slope = {}\nzero_lift_angle = {}\n\
             stall_angle = 15.0\ncd0 = {}\noswald = 0.9\naspect_ratio = {}\n",
            p.slope(),
            p.alpha0_deg,
            p.cd0,
            p.ar
        );
    }
    for (k, p) in PLATES.iter().enumerate() {
        let (si, ci) = p.incidence_deg.to_radians().sin_cos();
        s += &format!(
            "\n[[aero.surfaces]]\nbody = \"glider\"\npolar = \"p{k}\"\nalpha = \"chord\"\n\
             shape = {{ type = \"rectangle\", centre = [{}, 0, 0], span = [0, 1, 0], \
             chord = [{}, 0, {}], normal = [{}, 0, {}], span_length = {}, chord_length = {}, \
             slices = 4 }}\n",
            p.x, -ci, -si, -si, ci, p.span, p.chord
        );
        if let (0, Some((cm0, cma))) = (k, wing_moment) {
            s += &format!(
                "pitching_moment = {{ cm0 = {cm0}, cm_alpha = {cma}, chord = {} }}\n",
                p.chord
            );
        }
    }
    s
}

/// Root of f on [lo, hi] by bisection.
fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let flo = f(lo);
    assert!(flo * f(hi) < 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (f(mid) > 0.0) == (flo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Analytic trim (V, γ, α_b): every plate's force point is on the body x axis through the centre
/// of mass, so M_y ∝ −Σ x_k S_k (C_L,k cos α_b + C_D,k sin α_b) = 0 gives α_b; then
/// tan γ = −C_D/C_L and V² = 2 m g cos γ / (ρ S C_L) with the summed coefficients.
fn analytic_trim(plates: &[Plate]) -> (f64, f64, f64) {
    analytic_trim_with(plates, None)
}

/// With a wing pitching moment c_m = cm0 + cm_alpha α_wing (nose up for c_m > 0): the nose-up
/// moment over q is Σ x_k S_k (C_L,k cos α_b + C_D,k sin α_b) + S_w c_w c_m.
fn analytic_trim_with(plates: &[Plate], wing_moment: Option<(f64, f64)>) -> (f64, f64, f64) {
    let moment = |ab: f64| {
        let forces: f64 = plates
            .iter()
            .map(|p| {
                let (cl, cd) = p.eval(ab + p.incidence_deg.to_radians());
                p.x * p.area() * (cl * ab.cos() + cd * ab.sin())
            })
            .sum();
        let w = &plates[0];
        let cm = wing_moment.map_or(0.0, |(cm0, cma)| {
            cm0 + cma * (ab + w.incidence_deg.to_radians())
        });
        -(forces + w.area() * w.chord * cm)
    };
    let ab = bisect(moment, -0.1, 0.2);
    let (cl, cd) = plates.iter().fold((0.0, 0.0), |(l, d), p| {
        let (cl, cd) = p.eval(ab + p.incidence_deg.to_radians());
        (l + cl * p.area(), d + cd * p.area())
    });
    let gamma = -(cd / cl).atan();
    let v = (2.0 * G * gamma.cos() / (RHO * cl)).sqrt();
    (v, gamma, ab)
}

fn glider_problem(speed: f64) -> TrimProblem {
    glider_problem_of(&glider_scene(), speed)
}

fn glider_problem_of(scene: &str, speed: f64) -> TrimProblem {
    let flyer = load_flyer_str(scene, "glider.toml").unwrap();
    let mut q = flyer.model.neutral_q();
    q[3] = 1.0;
    let mut v = vec![0.0; 6];
    v[3] = speed;
    TrimProblem::new(
        flyer,
        RunOptions {
            dt: 1e-3,
            integrator: Integrator::Rk4,
            aero_held: false,
            aero: true,
            wind: Default::default(),
        },
        State { t: 0.0, q, v },
    )
}

#[test]
fn trim_of_the_free_glider_matches_its_analytic_glide() {
    let (v, gamma, ab) = analytic_trim(&PLATES);
    // Analytic: α_b = 2.908°, γ = −3.731°, V = 14.18 m/s (tests/glider.rs).
    let trim = analysis::trim(&glider_problem(10.0)).unwrap();
    assert_eq!(trim.kind, TrimKind::Equilibrium);
    let s = trim.summary;
    eprintln!(
        "glider trim errors: speed {:e} m/s, flight path {:e} rad, alpha {:e} rad",
        s.speed - v,
        s.flight_path_deg.to_radians() - gamma,
        s.alpha_deg.to_radians() - ab
    );
    // Newton to ‖f‖∞ ≤ 1e-9 m/s²: measured |ΔV| 1.2e-14 m/s, angles ≤ 4e-17 rad; asserted 1e-8.
    assert!((s.speed - v).abs() < 1e-8, "speed {} vs {v}", s.speed);
    assert!(
        (s.flight_path_deg.to_radians() - gamma).abs() < 1e-8,
        "flight path {}° vs {}°",
        s.flight_path_deg,
        gamma.to_degrees()
    );
    assert!(
        (s.alpha_deg.to_radians() - ab).abs() < 1e-8,
        "angle of attack {}° vs {}°",
        s.alpha_deg,
        ab.to_degrees()
    );
    assert!(s.roll_deg.abs() < 1e-9 && s.sideslip_deg.abs() < 1e-9);
    // A glide: the pitch (nose up) is γ + α_b.
    assert!((s.pitch_up_deg.to_radians() - (gamma + ab)).abs() < 1e-8);
}

#[test]
fn a_wing_pitching_moment_moves_the_glide_as_the_moment_balance_predicts() {
    // A nose-down wing moment (cambered wing, c_m = −0.04 + 0.1 α) must be balanced by more tail
    // download: a smaller α_b and a faster glide. The trim with the `pitching_moment` key must
    // match the analytic moment balance with the moment added.
    let wm = Some((-0.04, 0.1));
    let (v, gamma, ab) = analytic_trim_with(&PLATES, wm);
    let trim = analysis::trim(&glider_problem_of(&glider_scene_with(wm), 12.0)).unwrap();
    let s = trim.summary;
    eprintln!(
        "glider with wing moment: V {} vs {v}, α_b {}° vs {}°",
        s.speed,
        s.alpha_deg,
        ab.to_degrees()
    );
    let (v0, _, ab0) = analytic_trim(&PLATES);
    assert!(
        ab < ab0 && v > v0,
        "the nose-down moment should speed the glide up"
    );
    // Same tolerance as without the moment (1e-8).
    assert!((s.speed - v).abs() < 1e-8, "speed {} vs {v}", s.speed);
    assert!((s.alpha_deg.to_radians() - ab).abs() < 1e-8);
    assert!((s.flight_path_deg.to_radians() - gamma).abs() < 1e-8);
}

#[test]
fn trim_varies_an_incidence_to_reach_a_target_speed() {
    // The tail incidence that makes the same glider glide at 12 m/s: the analytic trim of the
    // glider with that incidence must give 12 m/s back.
    let mut problem = glider_problem(12.0);
    let q = analysis::Quantity::parse("surface.1.incidence", &problem.flyer).unwrap();
    problem.vary = vec![(q, 0.0)];
    problem.targets = vec![Target::Speed(12.0)];
    let trim = analysis::trim(&problem).unwrap();
    assert!((trim.summary.speed - 12.0).abs() < 1e-8);
    let (name, di, unit) = &trim.varied[0];
    assert_eq!(
        (name.as_str(), unit.as_str()),
        ("surface.1.incidence", "deg")
    );
    // A slower glide needs more lift coefficient: the tail's leading edge goes down (nose up).
    assert!(*di < 0.0, "incidence change {di}°");
    // The analytic trim of the glider with that tail incidence glides at 12 m/s.
    let mut plates = PLATES;
    plates[1].incidence_deg += di;
    let (v, _, _) = analytic_trim(&plates);
    assert!(
        (v - 12.0).abs() < 1e-8,
        "analytic speed {v} with the varied incidence"
    );
}

#[test]
fn a_trim_without_solution_is_an_error_with_its_residual() {
    // No glide reaches 1 m/s: C_L would have to be ~200; Newton cannot get there.
    let mut problem = glider_problem(12.0);
    let q = analysis::Quantity::parse("surface.1.incidence", &problem.flyer).unwrap();
    problem.vary = vec![(q, 0.0)];
    problem.targets = vec![Target::Speed(1.0)];
    problem.newton.max_iterations = 8;
    match analysis::trim(&problem) {
        Err(analysis::TrimError::NotConverged { residual, .. }) => {
            assert!(
                residual > 1e-9 && residual.is_finite(),
                "residual {residual}"
            )
        }
        other => panic!("expected NotConverged, got {other:?}"),
    }
}

#[test]
fn reduced_coordinates_round_trip_a_free_state() {
    let flyer = load_flyer_str(&glider_scene(), "glider.toml").unwrap();
    let r = nalgebra::UnitQuaternion::from_euler_angles(0.2, -0.1, 0.7).into_inner();
    let guess = State {
        t: 0.0,
        q: vec![1.0, 2.0, 3.0, r.w, r.i, r.j, r.k],
        v: vec![0.1, 0.2, 0.3, 10.0, -1.0, 0.5],
    };
    let c = Coordinates::new(&flyer.model, &guess);
    let x = c.reduce(&guess);
    assert!((x[0] - 0.2).abs() < 1e-14 && (x[1] + 0.1).abs() < 1e-14);
    let back = c.state(&x, 0.0);
    for (a, b) in back.q.iter().zip(&guess.q) {
        assert!((a - b).abs() < 1e-14);
    }
    assert_eq!(back.v, guess.v);
}

// ---------------------------------------------------------------------------------------------
// 4. The bald ibis (planar root, prescribed wingbeat): level flight by varying both shoulders'
//    orientation offset, then flown for five periods from the trim.

#[test]
fn the_ibis_trimmed_for_level_flight_flies_level_on_its_orbit() {
    let flight =
        wingfarm::scene::load_flight(std::path::Path::new("scenes/flights/bald_ibis_level.toml"))
            .unwrap();
    let q =
        analysis::Quantity::parse("motion.shoulder_?_orientation.offset", &flight.flyer).unwrap();
    let start = q.get(&flight.flyer);
    let problem = TrimProblem {
        flyer: flight.flyer.clone(),
        opts: RunOptions::of_flight(&flight),
        guess: flight.initial.clone(),
        vary: vec![(q, start)],
        targets: vec![Target::Climb(0.0)],
        newton: NewtonSettings::default(),
    };
    let trim = analysis::trim(&problem).unwrap();
    let TrimKind::Periodic { steps, .. } = trim.kind else {
        panic!("not an orbit")
    };
    eprintln!(
        "ibis level trim: {:?}, varied {:?}",
        trim.summary, trim.varied
    );
    // Both shoulders moved together (the flyer stays symmetric).
    let offset = |name: &str| {
        let b = trim
            .flyer
            .model
            .bodies
            .iter()
            .find(|b| b.joint.name == name)
            .unwrap();
        match b.joint.actuation {
            wingfarm::model::Actuation::Prescribed(wingfarm::model::Motion::Constant { value }) => {
                value
            }
            _ => panic!("{name} is not a constant motion"),
        }
    };
    assert_eq!(
        offset("shoulder_l_orientation"),
        offset("shoulder_r_orientation")
    );
    assert!((offset("shoulder_l_orientation").to_degrees() - trim.varied[0].1).abs() < 1e-12);
    // The shipped wingbeat frequency was trimmed for level flight at the thesis' −2.378°, so
    // the orientation trim must land there (measured −2.3774°; the frequency is given to
    // 1e-4 Hz, and dθ/df ≈ −6°/Hz near the trim).
    assert!(
        (trim.varied[0].1 + 2.378).abs() < 0.01,
        "level at {}°, not at the thesis' −2.378°",
        trim.varied[0].1
    );
    // Five periods from the trim: back on the same state and no height lost, independently of
    // the Newton residual (which only saw one period).
    let mut runner = wingfarm::flight::Runner::<f64>::new(&trim.flyer, &trim.opts, None).unwrap();
    let mut s = trim.state.clone();
    let z0 = runner.trunk(&s).pos.z;
    for k in 0..5 * steps {
        assert!(runner.step(&mut s));
        if (k + 1) % steps == 0 {
            let d = (&trim.coords.reduce(&s) - &trim.x).amax();
            eprintln!("period {}: drift {d:e}", (k + 1) / steps);
        }
    }
    let back = trim.coords.reduce(&s);
    let drift = (&back - &trim.x).amax();
    let dz = runner.trunk(&s).pos.z - z0;
    eprintln!("after five periods: state drift {drift:e}, height change {dz:e} m");
    // Measured: drift 2.6e-13 m/s, height 1.4e-13 m; asserted 1e-7. (Before the trim kept the
    // wrist's half-sine kinks off the step boundaries, period 2 was already 1.6e-3 away.)
    assert!(drift < 1e-7, "left the orbit by {drift}");
    assert!(dz.abs() < 1e-7, "height change {dz} m over five periods");
}

/// The ibis' level-flight trim by the wingbeat frequency: the shipped frequency is that trim
/// (re-derived here from the shipped file), and at Pennycuick's 3.73 Hz the bird, with its
/// bird-wing polar and body drag, descends (docs/validation.md, section 2).
#[test]
fn the_ibis_frequency_is_its_level_trim_and_pennycuicks_descends() {
    let flight =
        wingfarm::scene::load_flight(std::path::Path::new("scenes/flights/bald_ibis_level.toml"))
            .unwrap();
    let f = analysis::Quantity::parse("frequency", &flight.flyer).unwrap();
    let shipped = f.get(&flight.flyer);
    let problem = |vary: Vec<(analysis::Quantity, f64)>, targets: Vec<Target>| TrimProblem {
        flyer: flight.flyer.clone(),
        opts: RunOptions::of_flight(&flight),
        guess: flight.initial.clone(),
        vary,
        targets,
        newton: NewtonSettings::default(),
    };
    let level = analysis::trim(&problem(vec![(f.clone(), 4.0)], vec![Target::Climb(0.0)])).unwrap();
    eprintln!(
        "level by frequency from 4.0 Hz: {:?}, shipped {shipped} Hz",
        level.varied
    );
    // Measured 4.681749 Hz: the trim keeps the guess' 500 steps per period (Δt' = 0.427 ms at
    // the trim); the shipped 4.6831 Hz is the trim at the flight's 427 steps (Δt' = 0.500 ms).
    // The wrist flex' half-sine kinks make the flow first order in Δt', hence the 0.0014 Hz
    // between the two; asserted: within 0.003 Hz.
    assert!(
        (level.varied[0].1 - shipped).abs() < 3e-3,
        "level at {} Hz, shipped {shipped} Hz",
        level.varied[0].1
    );
    // At Pennycuick's frequency: the orbit (nothing varied) from the same start descends.
    let mut slow = problem(vec![], vec![]);
    f.apply(&flight.flyer, &mut slow.flyer, allometry_frequency());
    let orbit = analysis::trim(&slow).unwrap();
    eprintln!("at Pennycuick's frequency: {:?}", orbit.summary);
    // Measured −0.666 m/s at 14.44 m/s; asserted: a clear descent.
    assert!(
        orbit.summary.climb_rate < -0.3,
        "climb {}",
        orbit.summary.climb_rate
    );
}

/// Pennycuick's wingbeat frequency of the 1.2 kg ibis, Hz.
fn allometry_frequency() -> f64 {
    wingfarm::model::allometry::IbisDimensions::from_body_mass(1.2)
        .unwrap()
        .frequency
}
