//! States, feathers and trajectory samples in a form that survives a JSON round trip bit for bit
//! (serde_json with `float_roundtrip`): what checkpoints store and the flight record is built from.

use serde::{Deserialize, Serialize};

use crate::aero::FeatherState;
use crate::reference::State;

/// A mechanism state with its feathers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedState {
    /// Time, s.
    pub t: f64,
    /// Generalized positions and velocities (model conventions, [`State`]).
    pub q: Vec<f64>,
    pub v: Vec<f64>,
    /// The feathers' bend θ per segment and twist φ per feather, rad, with the equilibria of the
    /// latest force evaluation (`None` without feathered aerodynamics).
    pub feathers: Option<SavedFeathers>,
}

/// [`FeatherState`] as stored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedFeathers {
    pub bend: Vec<f64>,
    pub twist: Vec<f64>,
    pub bend_eq: Vec<f64>,
    pub twist_eq: Vec<f64>,
}

impl SavedState {
    pub fn new(state: &State<f64>, feathers: Option<&FeatherState<f64>>) -> Self {
        Self {
            t: state.t,
            q: state.q.clone(),
            v: state.v.clone(),
            feathers: feathers.map(|f| SavedFeathers {
                bend: f.bend.clone(),
                twist: f.twist.clone(),
                bend_eq: f.bend_eq.clone(),
                twist_eq: f.twist_eq.clone(),
            }),
        }
    }

    pub fn state(&self) -> State<f64> {
        State {
            t: self.t,
            q: self.q.clone(),
            v: self.v.clone(),
        }
    }

    pub fn feather_state(&self) -> Option<FeatherState<f64>> {
        self.feathers.as_ref().map(|f| FeatherState {
            bend: f.bend.clone(),
            twist: f.twist.clone(),
            bend_eq: f.bend_eq.clone(),
            twist_eq: f.twist_eq.clone(),
        })
    }
}
