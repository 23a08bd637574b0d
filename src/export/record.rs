//! A recorded flight: the state after every step, the feathers' bend and twist, per-wingbeat
//! objective summaries, and what the writers derive from them (trunk track, feather names,
//! sampled desired path).
//!
//! Conventions are the model's (see [`crate::model`]): world frame z up, SI units, radians; a
//! free root has q = [x, y, z, qw, qx, qy, qz] (body origin, body → world) and v = [ω_body, v_body].

use nalgebra::{UnitQuaternion, Vector3};

use crate::aero::{FeatherKind, Feathers};
use crate::flight::trunk_of;
use crate::model::Model;
use crate::objective::{Path, TrunkState};
use crate::reference::{Kinematics, Mechanism, kinematics};

use super::ExportError;

/// The state of the flyer at one instant.
#[derive(Clone, Debug, PartialEq)]
pub struct FlightSample {
    /// Time, s.
    pub t: f64,
    /// Generalized positions (length `model.nq`).
    pub q: Vec<f64>,
    /// Generalized velocities (length `model.nv`).
    pub v: Vec<f64>,
    /// Bend angle θ of every vane segment, rad (length [`Feathers::segment_count`]; θ > 0 bends
    /// toward the vane's upper normal, see [`crate::aero::feathers`]).
    pub bend: Vec<f64>,
    /// Opening twist φ of every feather, rad (length = number of feathers).
    pub twist: Vec<f64>,
}

/// The objective of one simulated wingbeat.
#[derive(Clone, Debug, PartialEq)]
pub struct WingbeatSummary {
    /// Wingbeat number, from 0.
    pub index: usize,
    /// Start and end of the wingbeat, s.
    pub t_start: f64,
    pub t_end: f64,
    /// The unweighted terms E_p, E_v, E_q, E_ω, E_u, E_b ([`crate::objective::ObjectiveTerms::as_array`]).
    pub terms: [f64; 6],
    /// E = Σ w·E_term.
    pub energy: f64,
}

/// A whole flight: samples in time order and one summary per wingbeat.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FlightRecord {
    pub samples: Vec<FlightSample>,
    pub wingbeats: Vec<WingbeatSummary>,
}

impl FlightRecord {
    /// Checks that the record fits `model` and `feathers`: at least one sample, times finite and
    /// strictly increasing, every vector of the right length.
    pub fn check(&self, model: &Model, feathers: &Feathers<f64>) -> Result<(), ExportError> {
        let bad = |m: String| Err(ExportError::Record(m));
        if self.samples.is_empty() {
            return bad("the flight has no samples".into());
        }
        let (ns, nf) = (feathers.segment_count(), feathers.feathers.len());
        let mut t_prev = f64::NEG_INFINITY;
        for (k, s) in self.samples.iter().enumerate() {
            if !s.t.is_finite() || s.t <= t_prev {
                return bad(format!(
                    "sample {k}: time {} s is not finite or not after the previous one",
                    s.t
                ));
            }
            t_prev = s.t;
            let lens = [
                ("q", s.q.len(), model.nq),
                ("v", s.v.len(), model.nv),
                ("bend", s.bend.len(), ns),
                ("twist", s.twist.len(), nf),
            ];
            for (name, got, want) in lens {
                if got != want {
                    return bad(format!(
                        "sample {k}: {name} has {got} values, expected {want}"
                    ));
                }
            }
        }
        Ok(())
    }

    /// The trunk (root body: centre of mass, its world velocity, orientation) at every sample.
    pub fn trunk_track(&self, model: &Model) -> Vec<TrunkState> {
        let mech = Mechanism::<f64>::new(model);
        let mut kin = Kinematics::new(model.bodies.len());
        self.samples
            .iter()
            .map(|s| {
                kinematics(&mech, &mut kin, &s.q, &s.v);
                trunk_of(&mech, &kin)
            })
            .collect()
    }
}

/// How far a flight's trunk stayed from its desired path ([`FlightRecord::path_deviation`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PathDeviation {
    /// Mean over the samples (evenly spaced in time) of the trunk centre of mass's distance to
    /// the closest point of the path, m.
    pub mean_m: f64,
    /// Largest such distance, m.
    pub max_m: f64,
    /// Time of the largest, s.
    pub t_max: f64,
}

impl FlightRecord {
    /// The trunk's distance to `path` over the samples (`None` without samples). The closest
    /// point is searched near the previous sample's, as the bird moves along the path.
    pub fn path_deviation(&self, model: &Model, path: &Path) -> Option<PathDeviation> {
        let track = self.trunk_track(model);
        let mut hint = None;
        let (mut sum, mut max, mut t_max) = (0.0, f64::NEG_INFINITY, 0.0);
        for (sample, trunk) in self.samples.iter().zip(&track) {
            let s = path.closest_s(&trunk.pos, hint);
            hint = Some(s);
            let d = (trunk.pos - path.position(s)).norm();
            sum += d;
            if d > max {
                (max, t_max) = (d, sample.t);
            }
        }
        (!track.is_empty()).then(|| PathDeviation {
            mean_m: sum / track.len() as f64,
            max_m: max,
            t_max,
        })
    }
}

/// Unique names of the feathers, in [`Feathers::feathers`] order: `<body>_<kind><k>` with k
/// counting from 0 the feathers of that kind on that body (e.g. `hand_l_primary3`,
/// `tail_rectrix11`).
pub fn feather_names(model: &Model, feathers: &Feathers<f64>) -> Vec<String> {
    let mut seen: Vec<(usize, FeatherKind, usize)> = Vec::new();
    feathers
        .feathers
        .iter()
        .map(|f| {
            let k = match seen
                .iter_mut()
                .find(|(b, kd, _)| *b == f.body && *kd == f.kind)
            {
                Some(entry) => {
                    entry.2 += 1;
                    entry.2
                }
                None => {
                    seen.push((f.body, f.kind, 0));
                    0
                }
            };
            let kind = match f.kind {
                FeatherKind::Primary => "primary",
                FeatherKind::Secondary => "secondary",
                FeatherKind::Tail => "rectrix",
            };
            format!("{}_{kind}{k}", model.bodies[f.body].name)
        })
        .collect()
}

/// The desired path sampled for plotting: `count` (≥ 2) points evenly spaced in arclength from
/// s = 0 to its length, world frame, m.
pub fn sample_path(path: &Path, count: usize) -> Vec<Vector3<f64>> {
    let n = count.max(2);
    let len = path.length();
    (0..n)
        .map(|i| path.position(len * i as f64 / (n - 1) as f64))
        .collect()
}

/// `q` or −q (the same rotation), whichever is nearer to `prev`: keeps a sequence of quaternions
/// continuous, so that interpolating between neighbours takes the short way.
pub fn same_hemisphere(q: UnitQuaternion<f64>, prev: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    if q.coords.dot(&prev.coords) < 0.0 {
        UnitQuaternion::new_unchecked(-q.into_inner())
    } else {
        q
    }
}
