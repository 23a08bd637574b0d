//! Flight synthesis (Wu & Popović 2003, §6): a bird flies a desired path wingbeat after
//! wingbeat, each wingbeat's 27 parameters optimized with the previous wingbeat blended in,
//! the optimizer's best candidates verified on the f64 reference, the best verified one
//! accepted and its verified state starting the next wingbeat.
//!
//! - [`settings`]: the `[optimize]` table of a flight scene.
//! - [`objective`]: one wingbeat as the optimizer's [`crate::optimize::BatchObjective`].
//! - [`verify`]: f64 re-simulation of the winners (RK4, finer step) and the backend-vs-f64 gap.
//! - [`wingbeat`]: optimize, verify and accept one wingbeat ([`Synth::wingbeat`]).
//! - [`run`]: the loop along the path ([`Synth::fly`]) and the flight's progress.
//! - [`checkpoint`]: what a stopped flight resumes from.
//! - [`saved`]: states, feathers and samples that round-trip through JSON exactly.
//!
//! Determinism: the same scene, settings and backend give the same flight bit for bit; wingbeat
//! i's optimization attempt a uses the seed [`wingbeat_seed`]`(seed, i, a)`.

pub mod checkpoint;
pub mod objective;
pub mod run;
pub mod saved;
pub mod verify;
pub mod wingbeat;

pub use crate::scene::{FailureSettings, SynthSettings, VerifySettings};
pub use checkpoint::{CHECKPOINT_FILE, Checkpoint, CheckpointError, backend_kind, scene_digest};
pub use objective::Scorer;
pub use run::{FlightEnd, FlightObserver, FlightProgress};
pub use saved::SavedState;
pub use wingbeat::{
    Accepted, BeatResult, BeatStart, Controller, Decision, Optimization, Push, Synth, SynthError,
    Timing, Verdict, WingbeatEntry, controlled_wingbeat, optimize_wingbeat,
};

/// The optimizer's seed for wingbeat `index`, attempt `attempt` of a run seeded `run`: SplitMix64
/// of the three mixed, so that neighbouring wingbeats get unrelated streams.
pub fn wingbeat_seed(run: u64, index: usize, attempt: u32) -> u64 {
    let mut z = run
        ^ (index as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
        ^ u64::from(attempt).wrapping_mul(0xd1b5_4a32_d192_ed03);
    // SplitMix64 finalizer.
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::wingbeat_seed;

    #[test]
    fn wingbeat_seeds_differ_by_index_attempt_and_run() {
        let s = wingbeat_seed(1, 0, 0);
        assert_eq!(s, wingbeat_seed(1, 0, 0));
        assert_ne!(s, wingbeat_seed(1, 1, 0));
        assert_ne!(s, wingbeat_seed(1, 0, 1));
        assert_ne!(s, wingbeat_seed(2, 0, 0));
    }
}
