//! The interpolating controller of `fly --controller`: at each wingbeat's start, the features of
//! the trunk's state and of the path ahead ([`super::features`]) → the k nearest entries →
//! their interpolated parameters. No optimizer runs; the flight loop simulates the wingbeat once
//! on the f64 reference ([`crate::synth::controlled_wingbeat`]).
//!
//! With [`Select::Best`] the controller offers the interpolated wingbeat and each neighbour's
//! own, and the flight flies the one whose f64 simulation from the actual start scores the lowest
//! E: k + 1 simulations per wingbeat, a choice among the database's wingbeats rather than a
//! search (nothing new is proposed from the scores).
//!
//! The first wingbeat of a flight starts from its initial state with no previous wingbeat to
//! blend in — not a situation of the database, whose entries all start at a branch time with the
//! settling wingbeat blended in. It is the database's settling wingbeat (the one optimized for
//! its scene's initial state; the same state for flights that start as that scene does).

use nalgebra::Vector3;
use serde_json::json;

use super::Database;
use super::features::{Feature, Features, N_FEATURES, demands, state_features, up_of};
use super::index::Interpolation;
use crate::objective::TrunkState;
use crate::reference::State;
use crate::scene::Flight;
use crate::synth::{BeatStart, Controller, Decision, SynthError};

/// Which of the database's wingbeats a controlled wingbeat flies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Select {
    /// The interpolated wingbeat, simulated once.
    Interpolated,
    /// The lowest verified E of the interpolated wingbeat and the k neighbours' own, each
    /// simulated from the start.
    Best,
}

/// Decides wingbeats from a database.
pub struct DbController<'a> {
    pub db: &'a Database,
    /// Neighbours per query (≥ 1).
    pub k: usize,
    pub interpolation: Interpolation,
    pub select: Select,
    /// Wingbeats whose query lay outside the database's box.
    pub extrapolated: usize,
    up: Vector3<f64>,
    com: Vector3<f64>,
}

impl<'a> DbController<'a> {
    pub fn new(db: &'a Database, flight: &Flight, k: usize, interpolation: Interpolation) -> Self {
        let model = &flight.flyer.model;
        Self {
            db,
            k,
            interpolation,
            select: Select::Interpolated,
            extrapolated: 0,
            up: up_of(&model.gravity),
            com: crate::reference::Mechanism::<f64>::new(model).bodies[0].com,
        }
    }

    /// The features of a free-root `state` against `flight`'s path, `s` (m) a hint for the
    /// trunk's closest point; with that point's arclength.
    pub fn features(&self, flight: &Flight, state: &State<f64>, s: f64) -> (Features, f64) {
        let trunk = TrunkState::from_root(&state.q, &state.v, &self.com);
        let s = flight.path.closest_s(&trunk.pos, Some(s));
        let mut f = state_features(state, &trunk, &self.up);
        let travel = trunk.vel.norm() * self.db.period;
        let d = demands(&flight.path, s, &trunk, &self.up, travel, self.db.lookahead);
        f[Feature::DemandClimb.index()] = d[0];
        f[Feature::DemandTurn.index()] = d[1];
        f[Feature::DemandSpeed.index()] = d[2];
        (f, s)
    }
}

impl Controller for DbController<'_> {
    fn decide(
        &mut self,
        flight: &Flight,
        start: &BeatStart,
        state: &State<f64>,
        s: f64,
    ) -> Result<Decision, SynthError> {
        let (f, _) = self.features(flight, state, s);
        let features: serde_json::Map<String, serde_json::Value> = (0..N_FEATURES)
            .map(|k| (Feature::ALL[k].name().to_string(), json!(f[k])))
            .collect();
        let database = self.db.path.display().to_string();
        if start.prev.is_none() {
            let record = json!({
                "database": database,
                "settle": true,
                "features": features,
                "neighbours": [],
                "extrapolated": [],
            });
            return Ok(Decision {
                params: self.db.settle.params,
                alternatives: Vec::new(),
                record,
            });
        }
        let p = self.db.index.interpolate(&f, self.k, self.interpolation);
        if !p.extrapolated.is_empty() {
            self.extrapolated += 1;
        }
        let record = json!({
            "database": database,
            "k": self.k,
            "interpolation": p.interpolation,
            "features": features,
            "neighbours": p.neighbours,
            "extrapolated": p.extrapolated,
        });
        let alternatives = match self.select {
            Select::Interpolated => Vec::new(),
            Select::Best => p.neighbour_params,
        };
        Ok(Decision {
            params: p.params,
            alternatives,
            record,
        })
    }
}
