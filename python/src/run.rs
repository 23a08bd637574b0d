//! `simulate` (the plain f64 simulation of `wingfarm simulate`) and `verify` (a wingbeat
//! re-simulated by the f64 reference, as `wingfarm optimize` verifies its winners).

use std::path::PathBuf;
use std::sync::Arc;

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use wingfarm::farm::BeatSetup;
use wingfarm::flight::{RunOptions, Runner, SimulateError};
use wingfarm::reference::State;
use wingfarm::scene::SimScene;
use wingfarm::synth::verify::{resimulate, verify_options};
use wingfarm::wingbeat::WingbeatParams;

use crate::scene::{Flight, Flyer, as_vector, parse_integrator, valid_params};
use crate::{runtime_error, scene_error};

/// A scene argument: a `Flight`, a `Flyer`, or a path to a flight scene or bird file.
fn sim_scene(py: Python<'_>, scene: &Bound<'_, PyAny>) -> PyResult<SimScene> {
    if let Ok(f) = scene.cast::<Flight>() {
        return Ok(SimScene::of_flight(f.get().inner.as_ref().clone()));
    }
    if let Ok(f) = scene.cast::<Flyer>() {
        return Ok(SimScene {
            flyer: f.get().inner.as_ref().clone(),
            flight: None,
        });
    }
    let path: PathBuf = scene.extract()?;
    SimScene::load(&path).map_err(|e| scene_error(py, e))
}

/// A parameters argument: a path to a parameter file (U.toml) or 27 values in [0, 1].
fn params_arg(py: Python<'_>, p: &Bound<'_, PyAny>) -> PyResult<WingbeatParams> {
    if let Ok(path) = p.extract::<PathBuf>() {
        return wingfarm::scene::load_params(&path).map_err(|e| scene_error(py, e));
    }
    valid_params(&as_vector(p)?)
}

/// One of `q`, `v` of an `init=(q, v)` argument, of length `n`.
fn init_vector(x: &Bound<'_, PyAny>, n: usize, what: &str) -> PyResult<Vec<f64>> {
    let a = as_vector(x)?;
    let v = a.as_array().to_vec();
    if v.len() != n {
        return Err(PyValueError::new_err(format!(
            "init: {what} must have length {n}, got {}",
            v.len()
        )));
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "init: {what} must be finite"
        )));
    }
    Ok(v)
}

/// Simulates a bird or flight scene on the f64 reference, as `wingfarm simulate` does, and
/// returns a dictionary of arrays (see `wingfarm.Trajectory`): `time` (T,), `q` (T, nq), `v`
/// (T, nv) in model conventions, `columns` and `table` (T, columns) as in the CSV. T =
/// round(duration / dt) + 1 (the first row is the start state).
///
/// `dt` (s) and `integrator` ("euler", "rk2" or "rk4") default to the flight scene's (a bird file needs
/// `dt`; its integrator defaults to rk4); `params` (a parameter file path or 27 values) to the
/// flight scene's `params` (none: zero joint torques); `init` = (q, v) in model conventions to
/// the flight scene's `[initial]`, else the neutral pose at rest; `aero=False` switches the
/// aerodynamics off.
#[pyfunction]
#[pyo3(signature = (scene, duration, dt = None, integrator = None, params = None, init = None, aero = true))]
pub fn simulate<'py>(
    py: Python<'py>,
    scene: &Bound<'py, PyAny>,
    duration: f64,
    dt: Option<f64>,
    integrator: Option<&str>,
    params: Option<&Bound<'py, PyAny>>,
    init: Option<(Bound<'py, PyAny>, Bound<'py, PyAny>)>,
    aero: bool,
) -> PyResult<Bound<'py, PyDict>> {
    if !(duration.is_finite() && duration >= 0.0) {
        return Err(PyValueError::new_err(format!(
            "duration must be finite and ≥ 0 s, got {duration}"
        )));
    }
    let scene = sim_scene(py, scene)?;
    let dt = scene.dt(dt).ok_or_else(|| {
        PyValueError::new_err("a bird file needs dt (a flight scene gives its own)")
    })?;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(PyValueError::new_err(format!(
            "dt must be finite and > 0 s, got {dt}"
        )));
    }
    let integrator = scene.integrator(integrator.map(parse_integrator).transpose()?);
    let params = match params {
        Some(p) => Some(params_arg(py, p)?),
        None => scene.params(),
    };
    let model = &scene.flyer.model;
    let start = match init {
        Some((q, v)) => State {
            t: 0.0,
            q: init_vector(&q, model.nq, "q")?,
            v: init_vector(&v, model.nv, "v")?,
        },
        None => scene.initial(),
    };
    let opts = RunOptions {
        dt,
        integrator,
        aero_held: scene.aero_held(),
        aero,
        wind: scene.wind(),
    };
    let steps = (duration / dt).round();
    if steps > wingfarm::flight::MAX_STEPS as f64 {
        return Err(PyValueError::new_err(format!(
            "duration {duration} s / dt {dt} s = {steps:.3e} steps: at most {} in one simulation",
            wingfarm::flight::MAX_STEPS
        )));
    }
    let steps = steps as u64;
    let mut runner =
        Runner::repeating(&scene.flyer, &opts, params.as_ref()).map_err(runtime_error)?;
    let rows = steps as usize + 1;
    let (mut time, mut q, mut v, mut table) = (
        Vec::with_capacity(rows),
        Vec::with_capacity(rows * model.nq),
        Vec::with_capacity(rows * model.nv),
        Vec::new(),
    );
    let columns = wingfarm::export::csv::columns(model);
    let end = py.detach(|| {
        wingfarm::flight::simulate(&mut runner, start, steps, &mut |s| {
            time.push(s.t);
            q.extend_from_slice(&s.q);
            v.extend_from_slice(&s.v);
            table.extend(wingfarm::export::csv::row(model, s.t, &s.q, &s.v));
            Ok::<(), std::convert::Infallible>(())
        })
    });
    if let Err(e) = end {
        return Err(match e {
            SimulateError::Diverged { .. } => runtime_error(e),
            SimulateError::Observer(never) => match never {},
        });
    }
    let n = time.len();
    let shape_err = |e: numpy::ndarray::ShapeError| PyValueError::new_err(e.to_string());
    let d = PyDict::new(py);
    d.set_item("time", PyArray1::from_vec(py, time))?;
    d.set_item(
        "q",
        Array2::from_shape_vec((n, model.nq), q)
            .map_err(shape_err)?
            .into_pyarray(py),
    )?;
    d.set_item(
        "v",
        Array2::from_shape_vec((n, model.nv), v)
            .map_err(shape_err)?
            .into_pyarray(py),
    )?;
    d.set_item(
        "table",
        Array2::from_shape_vec((n, columns.len()), table)
            .map_err(shape_err)?
            .into_pyarray(py),
    )?;
    d.set_item("columns", columns)?;
    d.set_item("dt", dt)?;
    d.set_item("integrator", crate::scene::integrator_name(integrator))?;
    Ok(d)
}

/// The f64 reference's verdict on wingbeat `x` (27 values in [0, 1]) as the flight's first
/// wingbeat: re-simulated with RK4 and the step dt / `substeps` (default the flight's
/// `[optimize.verify] substeps`), as `wingfarm optimize` verifies its winners. Returns a
/// dictionary: `status` ("ok" or "diverged"), `energy`, `terms` (6,), `end_position` and
/// `end_velocity` (3,) of the trunk's centre of mass (m, m/s, world), `t0`, `t1` (s), `steps`,
/// `dt` (s).
#[pyfunction]
#[pyo3(signature = (flight, x, substeps = None))]
pub fn verify<'py>(
    py: Python<'py>,
    flight: &Bound<'py, PyAny>,
    x: &Bound<'py, PyAny>,
    substeps: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let flight: Arc<wingfarm::scene::Flight> = match flight.cast::<Flight>() {
        Ok(f) => f.get().inner.clone(),
        Err(_) => {
            let path: PathBuf = flight.extract()?;
            Arc::new(wingfarm::scene::load_flight(&path).map_err(|e| scene_error(py, e))?)
        }
    };
    let params = valid_params(&as_vector(x)?)?;
    let substeps = substeps.unwrap_or(flight.optimize.verify.substeps);
    if substeps == 0 {
        return Err(PyValueError::new_err("substeps must be at least 1"));
    }
    let opts = RunOptions::of_flight(&flight);
    let vopts = verify_options(&opts, substeps);
    let setup = BeatSetup::first_of_flight(&flight, &opts);
    let resim = py
        .detach(|| resimulate(&setup, &vopts, &params, false))
        .map_err(runtime_error)?;
    let d = PyDict::new(py);
    d.set_item("dt", vopts.dt)?;
    match resim {
        Some(r) => {
            let o = &r.outcome;
            d.set_item("status", "ok")?;
            d.set_item("energy", o.energy)?;
            d.set_item("terms", PyArray1::from_slice(py, &o.terms.as_array()))?;
            d.set_item(
                "end_position",
                PyArray1::from_slice(py, o.end_trunk.pos.as_slice()),
            )?;
            d.set_item(
                "end_velocity",
                PyArray1::from_slice(py, o.end_trunk.vel.as_slice()),
            )?;
            d.set_item("t0", o.t0)?;
            d.set_item("t1", o.t1)?;
            d.set_item("steps", o.steps)?;
        }
        None => {
            let inf = f64::INFINITY;
            let nan3 = [f64::NAN; 3];
            d.set_item("status", "diverged")?;
            d.set_item("energy", inf)?;
            d.set_item("terms", PyArray1::from_slice(py, &[inf; 6]))?;
            d.set_item("end_position", PyArray1::from_slice(py, &nan3))?;
            d.set_item("end_velocity", PyArray1::from_slice(py, &nan3))?;
            d.set_item("t0", flight.initial.t)?;
            d.set_item("t1", f64::NAN)?;
            d.set_item("steps", 0)?;
        }
    }
    Ok(d)
}
