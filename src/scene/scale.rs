//! Flyer variants for sweeps: every body's mass × a factor, or the wings' span × a factor.
//!
//! **Mass scale m**: every body's mass and inertia × m; geometry, aerodynamics and controller
//! unchanged (the wing loading × m).
//!
//! **Span scale s**: the wings are made geometrically similar at s times their size, their mass
//! kept (so the total mass is unchanged: combine with a mass scale to change both). The wings
//! are the subtrees hanging from the root that carry primary or secondary feathers (for a bird:
//! humerus, forearm and hand of each side; the tail and trunk are not scaled). Within them every
//! length × s: joint placements (except the shoulder's, on the trunk), centres of mass, display
//! shapes, feather roots, lengths and vane widths, rigid surfaces; inertias × s² (the same mass
//! at s times the distances); feather bend and twist stiffnesses × s³ (a geometrically similar
//! shaft of the same material: a root moment ∝ pressure · area · length ∝ s³ bends it by the same
//! angle, so in the same airflow the scaled wing takes the same shape and carries s² times the
//! force — tests/span_scale.rs). The controller (PD gains, torque limits, joint ranges) is
//! unchanged, as are the muscles, whose attachment points are not rescaled.

use crate::aero::{FeatherKind, ShapeSpec};
use crate::model::{JointKind, Shape};

use super::Flyer;

/// Why a flyer cannot be span-scaled.
#[derive(Debug, thiserror::Error)]
pub enum ScaleError {
    #[error("{flyer}: a span scale needs primary or secondary feathers (the wings) on the flyer")]
    NoWings { flyer: String },
    #[error("{flyer}: a span scale needs revolute or fixed wing joints; '{joint}' is not")]
    WingJoint { flyer: String, joint: String },
    #[error("{flyer}: feather group on '{body}': no such body")]
    UnknownBody { flyer: String, body: String },
}

/// `flyer` with every body's mass and inertia × `m` (named apart for the GPU's kernel cache).
pub fn mass_scaled(flyer: &Flyer, m: f64) -> Flyer {
    let mut f = flyer.clone();
    if m != 1.0 {
        for b in &mut f.model.bodies {
            b.mass *= m;
            b.inertia *= m;
        }
        f.model.name = format!("{} (mass × {m})", f.model.name);
    }
    f
}

/// Which bodies belong to the wings (see the module docs), by body index.
pub fn wing_bodies(flyer: &Flyer) -> Result<Vec<bool>, ScaleError> {
    let model = &flyer.model;
    let name = || model.name.clone();
    let mut wing_links: Vec<&str> = Vec::new();
    for g in flyer.aero.iter().flat_map(|a| &a.feathers) {
        if !matches!(g.kind, FeatherKind::Primary | FeatherKind::Secondary) {
            continue;
        }
        let mut i = model
            .body_index(&g.body)
            .ok_or_else(|| ScaleError::UnknownBody {
                flyer: name(),
                body: g.body.clone(),
            })?;
        // Up to the body whose parent is on the root's link: the wing's first body.
        while let Some(p) = model.bodies[i].parent
            && model.bodies[p].link != model.bodies[0].link
        {
            i = p;
        }
        if model.bodies[i].link != model.bodies[0].link {
            wing_links.push(&model.bodies[i].link);
        }
    }
    if wing_links.is_empty() {
        return Err(ScaleError::NoWings { flyer: name() });
    }
    let mut wing = vec![false; model.bodies.len()];
    for (i, b) in model.bodies.iter().enumerate() {
        wing[i] = wing_links.contains(&b.link.as_str()) || b.parent.is_some_and(|p| wing[p]);
        if wing[i] && !matches!(b.joint.kind, JointKind::Revolute { .. } | JointKind::Fixed) {
            return Err(ScaleError::WingJoint {
                flyer: name(),
                joint: b.joint.name.clone(),
            });
        }
    }
    Ok(wing)
}

/// `flyer` with its wings scaled to `s` times their span (see the module docs; named apart for
/// the GPU's kernel cache).
pub fn span_scaled(flyer: &Flyer, s: f64) -> Result<Flyer, ScaleError> {
    let wing = wing_bodies(flyer)?;
    let mut f = flyer.clone();
    if s == 1.0 {
        return Ok(f);
    }
    let scale3 = |v: &mut [f64; 3]| v.iter_mut().for_each(|x| *x *= s);
    let bodies = f.model.bodies.clone();
    for (i, b) in f.model.bodies.iter_mut().enumerate() {
        if !wing[i] {
            continue;
        }
        // The shoulder (a wing body's placement on the trunk) stays where it is.
        if b.parent.is_some_and(|p| wing[p]) {
            b.origin_pos *= s;
        }
        b.com *= s;
        b.inertia *= s * s;
        b.shape = b.shape.take().map(|shape| match shape {
            Shape::Ellipsoid { radii } => Shape::Ellipsoid { radii: radii * s },
            Shape::Capsule {
                radius,
                length,
                axis,
            } => Shape::Capsule {
                radius: radius * s,
                length: length * s,
                axis,
            },
            Shape::Box { size } => Shape::Box { size: size * s },
        });
    }
    let is_wing = |body: &str| {
        bodies
            .iter()
            .position(|b| b.name == body)
            .is_some_and(|i| wing[i])
    };
    if let Some(aero) = &mut f.aero {
        for g in aero.feathers.iter_mut().filter(|g| is_wing(&g.body)) {
            scale3(&mut g.root_first);
            scale3(&mut g.root_last);
            g.length = g.length.map(|x| x * s);
            g.width = g.width.map(|x| x * s);
            g.stiffness = g.stiffness.map(|k| k * s.powi(3));
            g.twist_stiffness = g.twist_stiffness.map(|k| k * s.powi(3));
        }
        for surface in aero.surfaces.iter_mut().filter(|a| is_wing(&a.body)) {
            match &mut surface.shape {
                ShapeSpec::Trapezoid(t) => {
                    scale3(&mut t.root);
                    t.length *= s;
                    t.root_chord *= s;
                    t.tip_chord *= s;
                    t.slice_width *= s;
                }
                ShapeSpec::Rectangle(r) => {
                    scale3(&mut r.centre);
                    r.span_length *= s;
                    r.chord_length *= s;
                }
                ShapeSpec::Segments { segments } => {
                    for g in segments {
                        scale3(&mut g.centre);
                        g.area *= s * s;
                    }
                }
            }
            if let Some(pm) = &mut surface.pitching_moment {
                pm.chord *= s;
            }
        }
    }
    f.model.name = format!("{} (span × {s})", f.model.name);
    Ok(f)
}
