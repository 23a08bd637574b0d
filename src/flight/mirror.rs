//! Mirror images of a bird's states and wingbeats through its plane of symmetry.
//!
//! The Wu & Popović presets are left–right symmetric: the right wing is the left reflected
//! through the body's xz-plane (positions (x, −y, z), rotation axes (−x, y, −z)), so equal joint
//! angles give mirror-image poses, and the right wing's feather groups are the left's reflected.
//! With S = diag(1, −1, 1) the reflection of the world through its xz-plane, the mirror image of
//! a state is:
//! - the free root: position S p; orientation S R S, i.e. the quaternion (w, x, y, z) →
//!   (w, −x, y, −z); body-frame angular velocity ω → −S ω = (−ω_x, ω_y, −ω_z) (a pseudovector);
//!   body-frame origin velocity v → S v;
//! - a joint with a partner (the same name with `_l` and `_r` swapped) takes its partner's
//!   coordinate with sign +1 when the partner's axis is −S a (revolute) or S a (prismatic) in the
//!   root frame at q = 0, with sign −1 when it is the opposite; a joint without a partner (on
//!   the plane: the tail) is its own partner, with the same rule (a revolute joint about y keeps
//!   its angle, one about x or z negates it);
//! - feather j's bend and twist state goes to the feather on the partner body whose root is S r
//!   (the tail's rectrices on the same link map first ↔ last). Bend θ > 0 bends toward the vane's
//!   dorsal normal n, mirrored with it, so θ is kept; the opening twist φ turns n about the shaft
//!   by −side·φ, and the mirror of a rotation about e by χ is a rotation about S e by −χ, so
//!   φ' = −side·side'·φ (kept across the wings, whose `side`s are opposite).
//!
//! A wingbeat's parameters mirror by swapping the wings' ten values and mapping the tail twist
//! n → 1 − n (its target q̂ = lo + (hi − lo)·n negated, for symmetric limits lo = −hi). A
//! negated joint whose limits are not symmetric has no mirror-image *target*: the Wu & Popović
//! tail spread, limits [0°, 60°], whose joint yaws the rigid fan link. Its coordinate and rate
//! are reflected like any other's (the dynamics do not enforce limits), its parameter is kept
//! unchanged, and it is listed in [`Mirror::kept`]. The tail's feathers fan with that joint's
//! angle, σ = q / 60°, so the image of a yawed fan link (−q) folds the fan where the original
//! spreads it: the Wu & Popović birds have no exact mirror image once the tail-spread joint
//! moves, and it moves in every asymmetric wingbeat (`tests/mirror.rs` measures both).
//!
//! The path and the wind mirror by S. Everything else here is exact up to rounding (checked
//! against the f64 reference in `tests/mirror.rs` with the tail fan's coupling removed).

use nalgebra::{UnitQuaternion, Vector3};

use crate::aero::{FeatherState, Feathers};
use crate::model::{JointKind, Model};
use crate::wingbeat::WingbeatParams;
use crate::wingbeat::params::{N_PER_SIDE, TAIL_SPREAD, TAIL_TWIST};

/// Maps states, feathers and wingbeats of one model onto their mirror images.
#[derive(Clone, Debug, PartialEq)]
pub struct Mirror {
    /// Per coordinate of q resp. v: the source coordinate and its sign.
    q: Vec<(usize, f64)>,
    v: Vec<(usize, f64)>,
    /// Per feather: the partner feather and the sign of its opening twist.
    feather: Vec<(usize, f64)>,
    /// Per vane segment: the partner segment.
    segment: Vec<usize>,
    /// Whether the tail twist parameter maps n → 1 − n (else it is kept).
    flip_tail_twist: bool,
    /// The tail spread likewise.
    flip_tail_spread: bool,
    /// Joints whose wingbeat parameter is kept as it is (its target has no mirror image within
    /// the joint's limits); their coordinates are reflected.
    pub kept: Vec<String>,
}

/// Why a model has no mirror image.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("model `{model}` is not mirror-symmetric: {why}")]
pub struct MirrorError {
    pub model: String,
    pub why: String,
}

/// `name` with the side tokens `_l` and `_r` swapped (a token ends at `_`, `/` or the end).
fn swap_side(name: &str) -> String {
    let b = name.as_bytes();
    let mut out = String::with_capacity(name.len());
    let mut i = 0;
    while i < b.len() {
        let token_end = |k: usize| k >= b.len() || b[k] == b'_' || b[k] == b'/';
        if b[i] == b'_'
            && i + 1 < b.len()
            && (b[i + 1] == b'l' || b[i + 1] == b'r')
            && token_end(i + 2)
        {
            out.push('_');
            out.push(if b[i + 1] == b'l' { 'r' } else { 'l' });
            i += 2;
        } else {
            out.push(b[i] as char);
            i += 1;
        }
    }
    out
}

/// S v: the reflection through the xz-plane.
fn reflect(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.x, -v.y, v.z)
}

const TOL: f64 = 1e-9;

impl Mirror {
    /// The mirror map of `model` and its feathers (empty without feathered aerodynamics).
    pub fn new(model: &Model, feathers: &Feathers<f64>) -> Result<Self, MirrorError> {
        let err = |why: String| MirrorError {
            model: model.name.clone(),
            why,
        };
        let n = model.bodies.len();
        // Root-frame placement of every body's joint frame at q = 0.
        let mut rot = vec![UnitQuaternion::identity(); n];
        let mut pos = vec![Vector3::zeros(); n];
        for (i, b) in model.bodies.iter().enumerate() {
            if let Some(p) = b.parent {
                rot[i] = rot[p] * b.origin_rot;
                pos[i] = pos[p] + rot[p] * b.origin_pos;
            }
        }
        let partner_of = |i: usize| -> Result<usize, MirrorError> {
            let name = swap_side(&model.bodies[i].name);
            model
                .bodies
                .iter()
                .position(|b| b.name == name)
                .ok_or_else(|| {
                    err(format!(
                        "body `{}` has no partner `{name}`",
                        model.bodies[i].name
                    ))
                })
        };
        let mut q: Vec<(usize, f64)> = (0..model.nq).map(|k| (k, 1.0)).collect();
        let mut v: Vec<(usize, f64)> = (0..model.nv).map(|k| (k, 1.0)).collect();
        let mut kept = Vec::new();
        for (i, b) in model.bodies.iter().enumerate() {
            let j = partner_of(i)?;
            let pb = &model.bodies[j];
            if (pos[j] - reflect(&pos[i])).norm() > TOL {
                return Err(err(format!(
                    "joint `{}` is not at the mirror image of `{}`'s",
                    pb.joint.name, b.joint.name
                )));
            }
            let (qi, vi, qj, vj) = (
                b.joint.q_index,
                b.joint.v_index,
                pb.joint.q_index,
                pb.joint.v_index,
            );
            match (&b.joint.kind, &pb.joint.kind) {
                (JointKind::Free, JointKind::Free) if b.parent.is_none() => {
                    for (k, s) in [1.0, -1.0, 1.0, 1.0, -1.0, 1.0, -1.0]
                        .into_iter()
                        .enumerate()
                    {
                        q[qi + k] = (qj + k, s);
                    }
                    for (k, s) in [-1.0, 1.0, -1.0, 1.0, -1.0, 1.0].into_iter().enumerate() {
                        v[vi + k] = (vj + k, s);
                    }
                }
                (JointKind::Fixed, JointKind::Fixed) => {}
                (JointKind::Revolute { axis: a }, JointKind::Revolute { axis: a2 })
                | (JointKind::Prismatic { axis: a }, JointKind::Prismatic { axis: a2 }) => {
                    let revolute = matches!(b.joint.kind, JointKind::Revolute { .. });
                    // The image of the axis: −S a for a rotation (a pseudovector), S a for a
                    // translation.
                    let image = reflect(&(rot[i] * a)) * if revolute { -1.0 } else { 1.0 };
                    let other = rot[j] * a2;
                    let sign = if (other - image).norm() < TOL {
                        1.0
                    } else if (other + image).norm() < TOL {
                        -1.0
                    } else {
                        return Err(err(format!(
                            "joint `{}`'s axis is not the mirror image of `{}`'s",
                            pb.joint.name, b.joint.name
                        )));
                    };
                    let symmetric_limits = match (b.joint.limit, pb.joint.limit) {
                        (None, None) => true,
                        (Some((lo, hi)), Some((lo2, hi2))) => {
                            if sign > 0.0 {
                                (lo - lo2).abs() < TOL && (hi - hi2).abs() < TOL
                            } else {
                                (lo + hi2).abs() < TOL && (hi + lo2).abs() < TOL
                            }
                        }
                        _ => false,
                    };
                    // The dynamics do not enforce limits: the coordinate always mirrors. Only
                    // a target (a wingbeat parameter) needs the image within the limits.
                    q[qi] = (qj, sign);
                    v[vi] = (vj, sign);
                    if !symmetric_limits && i == j {
                        kept.push(b.joint.name.clone());
                    } else if !symmetric_limits {
                        return Err(err(format!(
                            "joints `{}` and `{}` have limits that are not mirror images",
                            b.joint.name, pb.joint.name
                        )));
                    }
                }
                _ => {
                    return Err(err(format!(
                        "joint `{}` (its kind) has no mirror image here",
                        b.joint.name
                    )));
                }
            }
        }
        let mut feather = Vec::with_capacity(feathers.feathers.len());
        let mut segment = vec![0; feathers.seg_compliance.len()];
        for ft in &feathers.feathers {
            let body = partner_of(ft.body)?;
            let root = reflect(&ft.root);
            let k = feathers
                .feathers
                .iter()
                .position(|o| o.body == body && (o.root - root).norm() < TOL)
                .ok_or_else(|| {
                    err(format!(
                        "a feather of `{}` has no mirror image on `{}`",
                        model.bodies[ft.body].name, model.bodies[body].name
                    ))
                })?;
            let other = &feathers.feathers[k];
            if other.seg_count != ft.seg_count {
                return Err(err(format!(
                    "feathers of `{}` and `{}` have different segment counts",
                    model.bodies[ft.body].name, model.bodies[body].name
                )));
            }
            feather.push((k, -ft.side * other.side));
            for s in 0..ft.seg_count {
                segment[ft.seg_start + s] = other.seg_start + s;
            }
        }
        let kept_param = |joint: &str| kept.iter().any(|k| k == joint);
        let flip = |joint: &str| {
            model
                .bodies
                .iter()
                .find(|b| b.joint.name == joint)
                .is_some_and(|b| q[b.joint.q_index].1 < 0.0 && !kept_param(joint))
        };
        Ok(Self {
            flip_tail_twist: flip("tail_twist"),
            flip_tail_spread: flip("tail_spread"),
            q,
            v,
            feather,
            segment,
            kept,
        })
    }

    /// The mirror image of generalized positions and velocities (time unchanged).
    pub fn state(&self, s: &crate::reference::State<f64>) -> crate::reference::State<f64> {
        crate::reference::State {
            t: s.t,
            q: self.q.iter().map(|&(k, sign)| sign * s.q[k]).collect(),
            v: self.v.iter().map(|&(k, sign)| sign * s.v[k]).collect(),
        }
    }

    /// The mirror image of a feather state (equilibria included).
    pub fn feathers(&self, f: &FeatherState<f64>) -> FeatherState<f64> {
        // Feather j of the image is the partner's, so image[j] = sign·state[partner(j)]; the map
        // is an involution, so partner(partner(j)) = j and the sign is the same both ways.
        let bend = |x: &[f64]| self.segment.iter().map(|&k| x[k]).collect();
        let twist = |x: &[f64]| self.feather.iter().map(|&(k, s)| s * x[k]).collect();
        FeatherState {
            bend: bend(&f.bend),
            bend_eq: bend(&f.bend_eq),
            twist: twist(&f.twist),
            twist_eq: twist(&f.twist_eq),
        }
    }

    /// The mirror image of a wingbeat: the wings' values swapped, the tail twist (and a
    /// symmetric tail spread) n → 1 − n.
    pub fn params(&self, p: &WingbeatParams) -> WingbeatParams {
        let mut m = *p;
        for i in 0..N_PER_SIDE {
            m[i] = p[N_PER_SIDE + i];
            m[N_PER_SIDE + i] = p[i];
        }
        if self.flip_tail_twist {
            m[TAIL_TWIST] = 1.0 - p[TAIL_TWIST];
        }
        if self.flip_tail_spread {
            m[TAIL_SPREAD] = 1.0 - p[TAIL_SPREAD];
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn side_tokens_swap() {
        assert_eq!(swap_side("shoulder_l_dihedral"), "shoulder_r_dihedral");
        assert_eq!(swap_side("hand_r"), "hand_l");
        assert_eq!(
            swap_side("humerus_l/shoulder_l_sweep"),
            "humerus_r/shoulder_r_sweep"
        );
        assert_eq!(swap_side("tail_bend"), "tail_bend");
        assert_eq!(swap_side("trunk"), "trunk");
        assert_eq!(swap_side("wing_left"), "wing_left");
    }
}
