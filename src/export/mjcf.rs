//! MJCF export: the compiled [`Model`] as a MuJoCo model file.
//!
//! One MJCF `<body>` per scene link, nested as the kinematic tree. The elementary joints of a link
//! (a chain of bodies in the [`Model`], all massless but the last) become several `<joint>`s in that
//! body, in order; MuJoCo composes the joints of a body in sequence, each expressed in the frame left by
//! the previous ones, which is what our chain does. Where the chain has fixed offsets between its joints,
//! they are moved past the joints by conjugation (a joint about axis `a` behind a fixed transform
//! `D = (t, R)` is the joint about axis `R·a` through the point `t`), and the accumulated offset is applied
//! to the link's inertia, geometry and children.
//!
//! Units: SI, angles in radians (`<compiler angle="radian"/>`). Joint ranges are exported as MuJoCo
//! limits (MuJoCo enforces them, the wingfarm reference does not). PD gains, torque limits and
//! prescribed motions are not exported (no actuators). Geometry is visual only (`contype=0
//! conaffinity=0`); masses and inertias come from the explicit `<inertial>` elements. The air
//! density is written to `<option density>`, which switches on MuJoCo's own (inertia-box) fluid
//! model — set it to 0 in the file for a vacuum comparison.

use std::fmt::Write as _;

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use quick_xml::Writer;
use quick_xml::events::{BytesEnd, BytesStart, BytesText, Event};

use crate::model::{Body, JointKind, Model, Shape};

/// Why a model cannot be written as MJCF.
#[derive(Debug, thiserror::Error)]
pub enum MjcfError {
    /// The model has a structure MJCF cannot express with one body per link.
    #[error("body `{body}`: {message}")]
    Unsupported { body: String, message: String },
    /// Writing the XML failed.
    #[error("writing XML: {0}")]
    Io(#[from] std::io::Error),
}

/// A rigid transform: x ↦ t + R·x.
#[derive(Clone, Copy, Debug)]
struct Pose {
    t: Vector3<f64>,
    r: UnitQuaternion<f64>,
}

impl Pose {
    fn identity() -> Self {
        Pose {
            t: Vector3::zeros(),
            r: UnitQuaternion::identity(),
        }
    }
    fn of_origin(b: &Body) -> Self {
        Pose {
            t: b.origin_pos,
            r: b.origin_rot,
        }
    }
    fn then(&self, o: &Pose) -> Pose {
        Pose {
            t: self.t + self.r * o.t,
            r: self.r * o.r,
        }
    }
}

/// One MJCF body: the chain of model bodies of one scene link.
struct Group {
    /// Model body indices in chain order; the last carries the link's mass and shape.
    members: Vec<usize>,
    /// Index of the parent group, `None` under `<worldbody>`.
    parent: Option<usize>,
    /// Child groups in model order.
    children: Vec<usize>,
}

/// Splits the model's bodies into one group per scene link.
fn groups(model: &Model) -> Result<(Vec<Group>, Vec<usize>), MjcfError> {
    let n = model.bodies.len();
    let mut group_of = vec![usize::MAX; n];
    let mut groups: Vec<Group> = Vec::new();
    for (i, b) in model.bodies.iter().enumerate() {
        let continues = b
            .parent
            .filter(|&p| model.bodies[p].link == b.link)
            .map(|p| group_of[p]);
        match continues {
            Some(g) => {
                let last = *groups[g].members.last().expect("group has a member");
                if b.parent != Some(last) {
                    return Err(unsupported(b, "the joint sequence of its link branches"));
                }
                groups[g].members.push(i);
                group_of[i] = g;
            }
            None => {
                let parent = b.parent.map(|p| group_of[p]);
                if let Some(p) = b.parent {
                    let pg = &groups[group_of[p]];
                    if pg.members.last() != Some(&p) {
                        return Err(unsupported(
                            b,
                            "attached to an intermediate body of a joint sequence",
                        ));
                    }
                }
                groups.push(Group {
                    members: vec![i],
                    parent,
                    children: Vec::new(),
                });
                group_of[i] = groups.len() - 1;
                if let Some(pg) = parent {
                    let g = groups.len() - 1;
                    groups[pg].children.push(g);
                }
            }
        }
    }
    for g in &groups {
        for &m in &g.members[..g.members.len() - 1] {
            let b = &model.bodies[m];
            if b.mass != 0.0 || b.shape.is_some() {
                return Err(unsupported(
                    b,
                    "an intermediate body of a joint sequence has mass or a shape",
                ));
            }
        }
    }
    Ok((groups, group_of))
}

fn unsupported(b: &Body, message: &str) -> MjcfError {
    MjcfError::Unsupported {
        body: b.name.clone(),
        message: message.to_string(),
    }
}

fn fmt_vec(v: &[f64]) -> String {
    let mut s = String::new();
    for (i, x) in v.iter().enumerate() {
        if i > 0 {
            s.push(' ');
        }
        let _ = write!(s, "{}", fmt_f64(*x));
    }
    s
}

/// Shortest round-trip formatting (the file holds the exact f64 values), in exponent notation for
/// very small or large magnitudes.
fn fmt_f64(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-4..1e7).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

fn fmt_v3(v: &Vector3<f64>) -> String {
    fmt_vec(v.as_slice())
}

fn fmt_quat(q: &UnitQuaternion<f64>) -> String {
    fmt_vec(&[q.w, q.i, q.j, q.k])
}

type Attrs = Vec<(&'static str, String)>;

fn empty(w: &mut Writer<Vec<u8>>, name: &str, attrs: Attrs) -> std::io::Result<()> {
    let mut e = BytesStart::new(name);
    for (k, v) in &attrs {
        e.push_attribute((*k, v.as_str()));
    }
    w.write_event(Event::Empty(e))
}

fn start(w: &mut Writer<Vec<u8>>, name: &str, attrs: Attrs) -> std::io::Result<()> {
    let mut e = BytesStart::new(name);
    for (k, v) in &attrs {
        e.push_attribute((*k, v.as_str()));
    }
    w.write_event(Event::Start(e))
}

fn end(w: &mut Writer<Vec<u8>>, name: &str) -> std::io::Result<()> {
    w.write_event(Event::End(BytesEnd::new(name)))
}

/// The MJCF text of `model`.
pub fn to_mjcf(model: &Model) -> Result<String, MjcfError> {
    let (groups, _) = groups(model)?;
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.write_event(Event::Comment(BytesText::new(&format!(
        " generated by wingfarm {} from the compiled model `{}`; SI units, radians ",
        env!("CARGO_PKG_VERSION"),
        model.name
    ))))?;
    start(&mut w, "mujoco", vec![("model", model.name.clone())])?;
    empty(
        &mut w,
        "compiler",
        vec![
            ("angle", "radian".into()),
            ("autolimits", "true".into()),
            ("inertiafromgeom", "false".into()),
        ],
    )?;
    empty(
        &mut w,
        "option",
        vec![
            ("gravity", fmt_v3(&model.gravity)),
            ("density", fmt_f64(model.air_density)),
        ],
    )?;
    start(&mut w, "worldbody", vec![])?;
    for (g, group) in groups.iter().enumerate() {
        if group.parent.is_none() {
            write_group(&mut w, model, &groups, g, &Pose::identity())?;
        }
    }
    end(&mut w, "worldbody")?;
    end(&mut w, "mujoco")?;
    let mut s = String::from_utf8(w.into_inner()).expect("quick-xml writes UTF-8");
    s.push('\n');
    Ok(s)
}

/// Writes group `g`; `parent_offset` is the parent link's mass-carrying body frame relative to the
/// parent MJCF body frame.
fn write_group(
    w: &mut Writer<Vec<u8>>,
    model: &Model,
    groups: &[Group],
    g: usize,
    parent_offset: &Pose,
) -> Result<(), MjcfError> {
    let group = &groups[g];
    let first = &model.bodies[group.members[0]];
    let last = &model.bodies[*group.members.last().expect("non-empty")];
    // MJCF body frame = parent frame · parent offset · origin of the first body.
    let frame = parent_offset.then(&Pose::of_origin(first));
    start(
        w,
        "body",
        vec![
            ("name", last.link.clone()),
            ("pos", fmt_v3(&frame.t)),
            ("quat", fmt_quat(&frame.r)),
        ],
    )?;
    // D_k: fixed offsets C_2 ⋯ C_k between the joints, relative to the MJCF body frame.
    let mut offset = Pose::identity();
    for (k, &m) in group.members.iter().enumerate() {
        let b = &model.bodies[m];
        if k > 0 {
            offset = offset.then(&Pose::of_origin(b));
        }
        write_joint(
            w,
            b,
            &offset,
            group.parent.is_none() && group.members.len() == 1,
        )?;
    }
    if last.mass > 0.0 {
        let r = offset.r.to_rotation_matrix();
        let inertia: Matrix3<f64> = r.matrix() * last.inertia * r.matrix().transpose();
        empty(
            w,
            "inertial",
            vec![
                ("pos", fmt_v3(&(offset.t + offset.r * last.com))),
                ("mass", fmt_f64(last.mass)),
                (
                    "fullinertia",
                    fmt_vec(&[
                        inertia[(0, 0)],
                        inertia[(1, 1)],
                        inertia[(2, 2)],
                        inertia[(0, 1)],
                        inertia[(0, 2)],
                        inertia[(1, 2)],
                    ]),
                ),
            ],
        )?;
    }
    if let Some(shape) = &last.shape {
        write_geom(w, last, shape, &offset)?;
    }
    for &c in &group.children {
        write_group(w, model, groups, c, &offset)?;
    }
    end(w, "body")?;
    Ok(())
}

fn write_joint(
    w: &mut Writer<Vec<u8>>,
    b: &Body,
    offset: &Pose,
    may_be_free: bool,
) -> Result<(), MjcfError> {
    let j = &b.joint;
    let damping = || ("damping", fmt_f64(j.damping));
    let range = |attrs: &mut Attrs| {
        if let Some((lo, hi)) = j.limit {
            attrs.push(("limited", "true".into()));
            attrs.push(("range", fmt_vec(&[lo, hi])));
        }
    };
    match &j.kind {
        JointKind::Free => {
            if !may_be_free {
                return Err(unsupported(
                    b,
                    "MJCF allows a free joint only alone in a top-level body",
                ));
            }
            if j.damping == 0.0 {
                empty(w, "freejoint", vec![("name", j.name.clone())])?;
            } else {
                empty(
                    w,
                    "joint",
                    vec![("name", j.name.clone()), ("type", "free".into()), damping()],
                )?;
            }
        }
        JointKind::Planar { axes } => {
            for (s, a) in ["s0", "s1"].iter().zip(axes) {
                empty(
                    w,
                    "joint",
                    vec![
                        ("name", format!("{}.{s}", j.name)),
                        ("type", "slide".into()),
                        ("pos", fmt_v3(&offset.t)),
                        ("axis", fmt_v3(&(offset.r * a))),
                        damping(),
                    ],
                )?;
            }
        }
        JointKind::Revolute { axis } | JointKind::Prismatic { axis } => {
            let ty = if matches!(j.kind, JointKind::Revolute { .. }) {
                "hinge"
            } else {
                "slide"
            };
            let mut attrs = vec![
                ("name", j.name.clone()),
                ("type", ty.into()),
                ("pos", fmt_v3(&offset.t)),
                ("axis", fmt_v3(&(offset.r * axis))),
            ];
            range(&mut attrs);
            attrs.push(damping());
            empty(w, "joint", attrs)?;
        }
        JointKind::Fixed => {}
    }
    Ok(())
}

fn write_geom(
    w: &mut Writer<Vec<u8>>,
    b: &Body,
    shape: &Shape,
    offset: &Pose,
) -> Result<(), MjcfError> {
    // Shapes are centred on the centre of mass with their axes along the body axes.
    let pos = offset.t + offset.r * b.com;
    let (ty, size, quat) = match shape {
        Shape::Ellipsoid { radii } => ("ellipsoid", fmt_v3(radii), offset.r),
        Shape::Box { size } => ("box", fmt_v3(&(size / 2.0)), offset.r),
        Shape::Capsule {
            radius,
            length,
            axis,
        } => {
            // MJCF capsules lie along their local z: turn z onto the shape's axis.
            let turn = match axis {
                0 => {
                    UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2)
                }
                1 => UnitQuaternion::from_axis_angle(
                    &Vector3::x_axis(),
                    -std::f64::consts::FRAC_PI_2,
                ),
                _ => UnitQuaternion::identity(),
            };
            (
                "capsule",
                fmt_vec(&[*radius, length / 2.0]),
                offset.r * turn,
            )
        }
    };
    empty(
        w,
        "geom",
        vec![
            ("name", format!("{}_geom", b.link)),
            ("type", ty.into()),
            ("size", size),
            ("pos", fmt_v3(&pos)),
            ("quat", fmt_quat(&quat)),
            ("contype", "0".into()),
            ("conaffinity", "0".into()),
            ("rgba", "0.8 0.7 0.5 1".into()),
        ],
    )?;
    Ok(())
}
