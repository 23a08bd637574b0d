//! The objective of one wingbeat (Wu & Popović 2003, §5.1, §6, appendix B): the desired path by
//! arclength ([`path`]), the merging path back onto it ([`merge`]), the desired orientation
//! ([`orientation`]) and the six terms with their per-step accumulator ([`terms`]).
//!
//! Dataflow per wingbeat: `(path, trunk at t0) → merging_path → p′`; every step
//! `ObjectiveAccumulator::update(dt, ω, τ_forearm, u(t), b)`; at t1
//! `finalize(p′, trunk at t0, trunk at t1) → ObjectiveTerms → weighted(&Weights)`.

pub mod merge;
pub mod orientation;
pub mod path;
pub mod terms;

pub use merge::{Merge, MergeConfig, merging_path};
pub use orientation::{desired_acceleration, desired_orientation, rotation_angle};
pub use path::{Cubic, Path, PathError};
pub use terms::{
    Evaluation, FinalizeContext, ObjectiveAccumulator, ObjectiveTerms, SpeedSample, TrunkState,
    Weights,
};
