//! Verification of the optimizer's winners: each candidate is re-simulated by the f64 reference
//! with RK4 and the step dt / `substeps` from the same start, and compared with what the
//! optimization backend (f32 GPU, or the f64 CPU with the scene's dt) said about it.

use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::farm::{BeatSetup, Score};
use crate::flight::{FlightError, RunOptions, Status, WingbeatOutcome, evaluate_wingbeat};
use crate::objective::ObjectiveTerms;
use crate::reference::Integrator;
use crate::wingbeat::WingbeatParams;
use crate::wingbeat::params::DURATION;

use super::saved::SavedState;

/// Interval between recorded trajectory samples, s (the step closest to every multiple of it, the
/// branch step and the last step are kept).
pub const SAMPLE_INTERVAL: f64 = 0.002;

/// What one side (optimization backend or verification) says about a candidate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scored {
    /// The six unweighted terms.
    pub terms: ObjectiveTerms,
    /// E = Σ w·E_term.
    pub energy: f64,
    /// Trunk centre of mass at the wingbeat's end, m, world.
    pub end_position: [f64; 3],
    /// Its velocity, m/s, world.
    pub end_velocity: [f64; 3],
}

/// The optimization backend against the f64 verification, for one candidate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gap {
    /// |E_opt − E_f64| / E_f64.
    pub energy_relative: f64,
    /// |term_opt − term_f64| / max(term_f64, 1e-12), per term.
    pub terms_relative: ObjectiveTerms,
    /// |x_opt − x_f64| of the trunk's end position, m.
    pub end_position: f64,
    /// |v_opt − v_f64| of the trunk's end velocity, m/s.
    pub end_velocity: f64,
}

/// One verified candidate.
#[derive(Clone, Debug)]
pub struct Verification {
    pub params: WingbeatParams,
    /// The backend's score (ok).
    pub backend: Scored,
    /// The f64 re-simulation's (ok; a diverged re-simulation is never a [`Verification`]).
    pub verified: Scored,
    pub gap: Gap,
    pub resim: Resimulation,
}

/// A wingbeat re-simulated on the f64 reference.
#[derive(Clone, Debug)]
pub struct Resimulation {
    pub outcome: WingbeatOutcome,
    /// When recorded: samples after the start, every [`SAMPLE_INTERVAL`] (see there); else empty.
    pub samples: Vec<SavedState>,
    /// How many of `samples` lie at or before the branch time.
    pub head: usize,
    /// The state at the branch time t_i + T − t_b,max (t_b,max = blend_fraction·T): where the next
    /// wingbeat's evaluation starts, whatever its duration (its blend begins no earlier).
    pub branch: SavedState,
}

fn scored_of(terms: ObjectiveTerms, energy: f64, pos: Vector3<f64>, vel: Vector3<f64>) -> Scored {
    Scored {
        terms,
        energy,
        end_position: pos.into(),
        end_velocity: vel.into(),
    }
}

/// |a − b| / max(|b|, 1e-12).
fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-12)
}

fn gap_of(backend: &Scored, verified: &Scored) -> Gap {
    let (a, b) = (backend.terms.as_array(), verified.terms.as_array());
    let r: Vec<f64> = (0..6).map(|k| relative(a[k], b[k])).collect();
    let d = |x: [f64; 3], y: [f64; 3]| (Vector3::from(x) - Vector3::from(y)).norm();
    Gap {
        energy_relative: relative(backend.energy, verified.energy),
        terms_relative: ObjectiveTerms {
            p: r[0],
            v: r[1],
            q: r[2],
            omega: r[3],
            u: r[4],
            b: r[5],
        },
        end_position: d(backend.end_position, verified.end_position),
        end_velocity: d(backend.end_velocity, verified.end_velocity),
    }
}

/// The verification's run options: the setup's wind and aerodynamics, RK4 with the aerodynamics
/// evaluated at every stage (the paper's scheme, whatever the scene's), dt / `substeps`.
pub fn verify_options(opts: &RunOptions, substeps: usize) -> RunOptions {
    RunOptions {
        dt: opts.dt / substeps as f64,
        integrator: Integrator::Rk4,
        aero_held: false,
        ..opts.clone()
    }
}

/// Re-simulates wingbeat `params` from `setup` with `verify` options on the f64 reference,
/// recording samples when `record`. `None` when it diverges.
pub fn resimulate(
    setup: &BeatSetup<'_>,
    verify: &RunOptions,
    params: &WingbeatParams,
    record: bool,
) -> Result<Option<Resimulation>, FlightError> {
    let config = setup.flyer.wingbeat.as_ref().ok_or_else(|| {
        FlightError::Invalid(format!(
            "{} has no [wingbeat] section: it takes no wingbeat parameters",
            setup.flyer.model.name
        ))
    })?;
    let vsetup = BeatSetup {
        opts: verify,
        ..*setup
    };
    let job = vsetup.job(params);
    let t0 = setup.start.t;
    let dt = verify.dt;
    let period = config.duration(params[DURATION]);
    let t_end = setup.t_start + period;
    let t_branch = t_end - config.blend_fraction * period;
    // The same step count as evaluate_wingbeat: round((t1 − t0)/Δt), at least 1.
    let steps = ((t_end - t0) / dt).round().max(1.0) as usize;
    let k_branch = (((t_branch - t0) / dt).round() as usize).clamp(1, steps);
    let every = ((SAMPLE_INTERVAL / dt).round() as usize).max(1);
    let mut samples = Vec::new();
    let mut head = 0;
    let mut branch = None;
    let mut k = 0;
    let outcome = evaluate_wingbeat::<f64>(&job, &mut |s, f| {
        k += 1;
        if k == k_branch {
            branch = Some(SavedState::new(s, f));
        }
        if record && (k.is_multiple_of(every) || k == k_branch || k == steps) {
            samples.push(SavedState::new(s, f));
            if k <= k_branch {
                head = samples.len();
            }
        }
    })?;
    let (Status::Ok, Some(branch)) = (outcome.status, branch) else {
        return Ok(None);
    };
    Ok(Some(Resimulation {
        outcome,
        samples,
        head,
        branch,
    }))
}

/// Verifies candidate `params`, scored `backend` by the optimization backend: its f64
/// re-simulation and the gap. `None` when the backend's score or the re-simulation is not ok.
pub fn verify_candidate(
    setup: &BeatSetup<'_>,
    verify: &RunOptions,
    params: &WingbeatParams,
    backend: &Score,
) -> Result<Option<Verification>, FlightError> {
    if !backend.is_ok() {
        return Ok(None);
    }
    let Some(resim) = resimulate(setup, verify, params, false)? else {
        return Ok(None);
    };
    let b = &backend.end_trunk;
    let backend = scored_of(backend.terms, backend.energy, b.pos, b.vel);
    let o = &resim.outcome;
    let verified = scored_of(o.terms, o.energy, o.end_trunk.pos, o.end_trunk.vel);
    Ok(Some(Verification {
        params: *params,
        gap: gap_of(&backend, &verified),
        backend,
        verified,
        resim,
    }))
}

/// Wingbeat `params` simulated once by the f64 reference with the `verify` options, as a
/// [`Verification`] whose backend side is the same simulation (gap 0): a wingbeat no backend
/// scored (a controller's). `None` when it diverges.
pub fn simulated(
    setup: &BeatSetup<'_>,
    verify: &RunOptions,
    params: &WingbeatParams,
) -> Result<Option<Verification>, FlightError> {
    let Some(resim) = resimulate(setup, verify, params, false)? else {
        return Ok(None);
    };
    let o = &resim.outcome;
    let verified = scored_of(o.terms, o.energy, o.end_trunk.pos, o.end_trunk.vel);
    Ok(Some(Verification {
        params: *params,
        gap: gap_of(&verified, &verified),
        backend: verified.clone(),
        verified,
        resim,
    }))
}

/// [`verify_candidate`] for every candidate, in parallel, in order.
pub fn verify_all(
    setup: &BeatSetup<'_>,
    verify: &RunOptions,
    candidates: &[(WingbeatParams, Score)],
) -> Result<Vec<Option<Verification>>, FlightError> {
    candidates
        .par_iter()
        .map(|(p, s)| verify_candidate(setup, verify, p, s))
        .collect()
}
