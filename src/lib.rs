//! wingfarm: physically simulated bird flight, synthesized by optimizing wingbeats.
//!
//! Data flow: `scenes/*.toml` → [`scene`] (parse + validate) → [`model::Model`] (compiled, flat,
//! SI units) → [`reference`] (the f64 definition of the dynamics, also runnable in f32) and the
//! [`export`]ers.

pub mod aero;
pub mod export;
pub mod model;
pub mod reference;
pub mod scene;
