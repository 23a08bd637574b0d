//! What a plain simulation (`wingfarm simulate`, Python's `wingfarm.simulate`) runs: a bird file
//! alone, or a flight scene, which supplies the time step, integrator, initial state, wind and
//! wingbeat parameters that the caller does not override.

use std::path::Path;

use crate::aero::WindSpec;
use crate::reference::{Integrator, State};
use crate::wingbeat::WingbeatParams;

use super::{Flight, Flyer, SceneError, load_flight, load_flyer};

/// A bird file or a flight scene, loaded for a plain simulation.
#[derive(Clone, Debug)]
pub struct SimScene {
    /// The flyer (the flight scene's bird for a flight scene).
    pub flyer: Flyer,
    /// The flight scene, when the file is one.
    pub flight: Option<Flight>,
}

/// Whether `path` is a flight scene (a TOML document with a `bird` key).
pub fn is_flight(path: &Path) -> bool {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| {
            toml_edit::Document::parse(t.as_str())
                .ok()
                .map(|d| d.contains_key("bird"))
        })
        .unwrap_or(false)
}

impl SimScene {
    /// Loads `path` as a flight scene when it has a `bird` key, else as a bird file.
    pub fn load(path: &Path) -> Result<Self, SceneError> {
        Ok(if is_flight(path) {
            Self::of_flight(load_flight(path)?)
        } else {
            Self {
                flyer: load_flyer(path)?,
                flight: None,
            }
        })
    }

    /// A loaded flight scene.
    pub fn of_flight(flight: Flight) -> Self {
        Self {
            flyer: flight.flyer.clone(),
            flight: Some(flight),
        }
    }

    /// The time step, s: `given`, else the flight scene's; `None` for a bird file without one.
    pub fn dt(&self, given: Option<f64>) -> Option<f64> {
        given.or(self.flight.as_ref().map(|f| f.dt))
    }

    /// The integrator: `given`, else the flight scene's, else RK4.
    pub fn integrator(&self, given: Option<Integrator>) -> Integrator {
        given
            .or(self.flight.as_ref().map(|f| f.integrator))
            .unwrap_or(Integrator::Rk4)
    }

    /// Whether the aerodynamics are held over each step: the flight scene's `aero_held`, else
    /// false.
    pub fn aero_held(&self) -> bool {
        self.flight.as_ref().is_some_and(|f| f.aero_held)
    }

    /// The flight scene's wingbeat parameters (its `params` file), if any.
    pub fn params(&self) -> Option<WingbeatParams> {
        self.flight.as_ref().and_then(|f| f.params)
    }

    /// The wind: the flight scene's, else the bird's `[aero.wind]`, else still air.
    pub fn wind(&self) -> WindSpec {
        match &self.flight {
            Some(f) => f.wind.clone(),
            None => self
                .flyer
                .aero
                .as_ref()
                .map(|a| a.wind.clone())
                .unwrap_or_default(),
        }
    }

    /// The state at t = 0: the flight scene's `[initial]`, else the neutral pose at rest.
    pub fn initial(&self) -> State<f64> {
        match &self.flight {
            Some(f) => f.initial.clone(),
            None => {
                let model = &self.flyer.model;
                State {
                    t: 0.0,
                    q: model.neutral_q(),
                    v: vec![0.0; model.nv],
                }
            }
        }
    }
}
