//! The farm: many candidates simulated at once. [`gpu`] runs the WGSL kernels through wgpu on any
//! adapter (a discrete GPU or the lavapipe software adapter); [`layout`] is the one definition of
//! what the host and the kernels share.

pub mod evaluator;
pub mod gpu;
pub mod layout;
pub mod pack_flight;
pub mod screen;

pub use evaluator::{
    BackendChoice, BatchEvaluator, BeatSetup, Candidate, EvalError, MAX_FLYERS, Precision, Score,
    ScoreStatus,
};
