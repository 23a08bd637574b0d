//! Semantic checks of a parsed scene: values (finite, positive, physical inertia, axes, limits,
//! motions) and structure (names, parents, cycles, the root). Each check returns the converted
//! value (SI, radians, unit axes) or an [`Issue`] naming the key path it concerns.

use std::collections::HashMap;

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use super::error::Issue;
use super::schema::{
    ActuationType, AxisName, JointType, LinkSpec, MotionSpec, MotionType, NumberOrRow, SceneFile,
    ShapeSpec, ShapeType,
};
use crate::model::inertia::check_inertia;
use crate::model::{Motion, Shape};

type Check<T> = Result<T, Issue>;

/// Formats a list of numbers as written in a file: `[1, 0, -0.5]`.
fn list(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
    format!("[{}]", parts.join(", "))
}

pub(crate) fn finite(path: &str, what: &str, x: f64) -> Check<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Issue::new(path, format!("{what} must be finite, got {x}")))
    }
}

pub(crate) fn finite3(path: &str, what: &str, v: [f64; 3]) -> Check<Vector3<f64>> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vector3::from(v))
    } else {
        Err(Issue::new(
            path,
            format!("{what} must be finite, got {}", list(&v)),
        ))
    }
}

pub(crate) fn positive(path: &str, what: &str, x: f64) -> Check<f64> {
    finite(path, what, x)?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(Issue::new(
            path,
            format!("{what} must be positive, got {x}"),
        ))
    }
}

pub(crate) fn non_negative(path: &str, what: &str, x: f64) -> Check<f64> {
    finite(path, what, x)?;
    if x >= 0.0 {
        Ok(x)
    } else {
        Err(Issue::new(
            path,
            format!("{what} must be zero or positive, got {x}"),
        ))
    }
}

/// A non-zero finite vector, normalised.
pub(crate) fn unit_axis(path: &str, what: &str, v: [f64; 3]) -> Check<Vector3<f64>> {
    let a = finite3(path, what, v)?;
    let n = a.norm();
    if !n.is_finite() {
        return Err(Issue::new(
            path,
            format!("{what} is too large, got {}", list(&v)),
        ));
    }
    if n > 1e-12 {
        Ok(a / n)
    } else {
        Err(Issue::new(
            path,
            format!("{what} must be non-zero, got {}", list(&v)),
        ))
    }
}

/// The link orientation from `rpy` (degrees) or `quat` ([w, x, y, z], normalised).
pub(crate) fn orientation(path: &str, link: &LinkSpec) -> Check<UnitQuaternion<f64>> {
    match (link.rpy, link.quat) {
        (Some(_), Some(_)) => Err(Issue::new(
            format!("{path}.quat"),
            "give the orientation as either rpy or quat, not both",
        )),
        (Some(rpy), None) => {
            let r = finite3(&format!("{path}.rpy"), "rpy", rpy)?;
            let r = r.map(f64::to_radians);
            Ok(UnitQuaternion::from_euler_angles(r.x, r.y, r.z))
        }
        (None, Some(q)) => {
            let p = format!("{path}.quat");
            if !q.iter().all(|x| x.is_finite()) {
                return Err(Issue::new(
                    p,
                    format!("quat must be finite, got {}", list(&q)),
                ));
            }
            let quat = Quaternion::new(q[0], q[1], q[2], q[3]);
            if !quat.norm().is_finite() {
                return Err(Issue::new(
                    p,
                    format!("quat is too large, got {}", list(&q)),
                ));
            }
            if quat.norm() <= 1e-12 {
                return Err(Issue::new(
                    p,
                    format!("quat must be non-zero, got {}", list(&q)),
                ));
            }
            Ok(UnitQuaternion::from_quaternion(quat))
        }
        (None, None) => Ok(UnitQuaternion::identity()),
    }
}

/// Explicit inertia: 6 numbers [ixx, iyy, izz, ixy, ixz, iyz] or 3 rows of 3; must be physical.
pub(crate) fn inertia(path: &str, spec: &[NumberOrRow]) -> Check<Matrix3<f64>> {
    let form = "inertia must be 6 numbers [ixx, iyy, izz, ixy, ixz, iyz] or 3 rows of 3 numbers";
    let numbers: Option<Vec<f64>> = spec
        .iter()
        .map(|e| match e {
            NumberOrRow::Number(x) => Some(*x),
            NumberOrRow::Row(_) => None,
        })
        .collect();
    let rows: Option<Vec<&Vec<f64>>> = spec
        .iter()
        .map(|e| match e {
            NumberOrRow::Row(r) if r.len() == 3 => Some(r),
            _ => None,
        })
        .collect();
    let m = match (numbers, rows) {
        (Some(n), _) if n.len() == 6 => {
            let [ixx, iyy, izz, ixy, ixz, iyz] = [n[0], n[1], n[2], n[3], n[4], n[5]];
            Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz)
        }
        (_, Some(r)) if r.len() == 3 => Matrix3::from_fn(|i, j| r[i][j]),
        _ => return Err(Issue::new(path, form)),
    };
    if let Err(problem) = check_inertia(&m) {
        return Err(Issue::new(path, problem.to_string()));
    }
    Ok(m)
}

pub(crate) fn shape(path: &str, s: &ShapeSpec) -> Check<Shape> {
    // Keys that belong to other shape types are errors, so a typo'd type is not silently ignored.
    let allowed: &[&str] = match s.kind {
        ShapeType::Ellipsoid => &["radii"],
        ShapeType::Capsule => &["radius", "length", "axis"],
        ShapeType::Box => &["size"],
    };
    let present = [
        ("radii", s.radii.is_some()),
        ("radius", s.radius.is_some()),
        ("length", s.length.is_some()),
        ("axis", s.axis.is_some()),
        ("size", s.size.is_some()),
    ];
    let type_name = match s.kind {
        ShapeType::Ellipsoid => "ellipsoid",
        ShapeType::Capsule => "capsule",
        ShapeType::Box => "box",
    };
    for (key, is) in present {
        if is && !allowed.contains(&key) {
            return Err(Issue::new(
                format!("{path}.{key}"),
                format!(
                    "`{key}` does not apply to a {type_name} shape (its keys: {})",
                    allowed.join(", ")
                ),
            ));
        }
    }
    let need = |key: &str| {
        Issue::new(
            format!("{path}.{key}"),
            format!("a {type_name} shape needs `{key}`"),
        )
    };
    let positive3 = |key: &str, v: [f64; 3]| -> Check<Vector3<f64>> {
        let p = format!("{path}.{key}");
        let v3 = finite3(&p, key, v)?;
        if v3.iter().all(|&x| x > 0.0) {
            Ok(v3)
        } else {
            Err(Issue::new(
                p,
                format!("{key} must be positive, got {}", list(&v)),
            ))
        }
    };
    Ok(match s.kind {
        ShapeType::Ellipsoid => Shape::Ellipsoid {
            radii: positive3("radii", s.radii.ok_or_else(|| need("radii"))?)?,
        },
        ShapeType::Box => Shape::Box {
            size: positive3("size", s.size.ok_or_else(|| need("size"))?)?,
        },
        ShapeType::Capsule => Shape::Capsule {
            radius: positive(
                &format!("{path}.radius"),
                "radius",
                s.radius.ok_or_else(|| need("radius"))?,
            )?,
            length: non_negative(
                &format!("{path}.length"),
                "length",
                s.length.ok_or_else(|| need("length"))?,
            )?,
            axis: match s.axis.ok_or_else(|| need("axis"))? {
                AxisName::X => 0,
                AxisName::Y => 1,
                AxisName::Z => 2,
            },
        },
    })
}

/// A prescribed motion; `scale` converts amplitude/offset/value to SI (π/180 for revolute joints).
pub(crate) fn motion(path: &str, m: &MotionSpec, scale: f64) -> Check<Motion> {
    let type_name = match m.kind {
        MotionType::Sine => "sine",
        MotionType::HalfSine => "half_sine",
        MotionType::Constant => "constant",
    };
    let present = [
        ("amplitude", m.amplitude.is_some()),
        ("frequency", m.frequency.is_some()),
        ("phase", m.phase.is_some()),
        ("offset", m.offset.is_some()),
        ("value", m.value.is_some()),
    ];
    let allowed: &[&str] = match m.kind {
        MotionType::Constant => &["value"],
        _ => &["amplitude", "frequency", "phase", "offset"],
    };
    for (key, is) in present {
        if is && !allowed.contains(&key) {
            return Err(Issue::new(
                format!("{path}.{key}"),
                format!(
                    "`{key}` does not apply to a {type_name} motion (its keys: {})",
                    allowed.join(", ")
                ),
            ));
        }
    }
    let need = |key: &str| {
        Issue::new(
            format!("{path}.{key}"),
            format!("a {type_name} motion needs `{key}`"),
        )
    };
    let get = |key: &str, v: Option<f64>| -> Check<f64> {
        finite(&format!("{path}.{key}"), key, v.ok_or_else(|| need(key))?)
    };
    use super::schema::defaults;
    if m.kind == MotionType::Constant {
        return Ok(Motion::Constant {
            value: get("value", m.value)? * scale,
        });
    }
    let amplitude = get("amplitude", m.amplitude)? * scale;
    let frequency = non_negative(
        &format!("{path}.frequency"),
        "frequency",
        m.frequency.ok_or_else(|| need("frequency"))?,
    )?;
    let phase = get("phase", Some(m.phase.unwrap_or(defaults::MOTION_PHASE)))?.to_radians();
    let offset = get("offset", Some(m.offset.unwrap_or(defaults::MOTION_OFFSET)))? * scale;
    Ok(match m.kind {
        MotionType::Sine => Motion::Sine {
            amplitude,
            frequency,
            phase,
            offset,
        },
        _ => Motion::HalfSine {
            amplitude,
            frequency,
            phase,
            offset,
        },
    })
}

pub(crate) fn joint_type_name(t: JointType) -> &'static str {
    match t {
        JointType::Free => "free",
        JointType::Planar => "planar",
        JointType::Revolute => "revolute",
        JointType::Prismatic => "prismatic",
        JointType::Fixed => "fixed",
    }
}

pub(crate) fn actuation_name(a: ActuationType) -> &'static str {
    match a {
        ActuationType::Pd => "pd",
        ActuationType::Prescribed => "prescribed",
        ActuationType::Passive => "passive",
    }
}

/// Key path of link `i`.
pub(crate) fn link_path(i: usize) -> String {
    format!("link[{i}]")
}

/// Structure: unique link names, known parents, no cycles, exactly one root.
/// Returns the stable topological order (file order wherever parents already precede children).
pub(crate) fn structure(scene: &SceneFile) -> Check<Vec<usize>> {
    let links = &scene.link;
    if links.is_empty() {
        return Err(Issue::new("link", "a scene needs at least one [[link]]"));
    }
    let mut by_name: HashMap<&str, usize> = HashMap::new();
    for (i, l) in links.iter().enumerate() {
        let p = format!("{}.name", link_path(i));
        if l.name.is_empty() {
            return Err(Issue::new(p, "link name must not be empty"));
        }
        if l.name.contains('/') {
            return Err(Issue::new(
                p,
                format!("link name must not contain '/', got \"{}\"", l.name),
            ));
        }
        if let Some(&first) = by_name.get(l.name.as_str()) {
            return Err(Issue::new(
                p,
                format!(
                    "duplicate link name \"{}\" (first used by link[{first}])",
                    l.name
                ),
            ));
        }
        by_name.insert(&l.name, i);
    }
    // parent[i]: index of the parent link.
    let mut parent: Vec<Option<usize>> = Vec::with_capacity(links.len());
    for (i, l) in links.iter().enumerate() {
        parent.push(match &l.parent {
            None => None,
            Some(name) => Some(*by_name.get(name.as_str()).ok_or_else(|| {
                Issue::new(
                    format!("{}.parent", link_path(i)),
                    format!("unknown parent \"{name}\": no link has that name"),
                )
            })?),
        });
    }
    for i in 0..links.len() {
        // Walk up at most n steps; coming back to i means i is on a cycle.
        let mut chain = vec![i];
        let mut j = i;
        while let Some(p) = parent[j] {
            if p == i {
                let names: Vec<&str> = chain
                    .iter()
                    .chain(std::iter::once(&i))
                    .map(|&k| links[k].name.as_str())
                    .collect();
                return Err(Issue::new(
                    format!("{}.parent", link_path(i)),
                    format!("cyclic parents: {}", names.join(" -> ")),
                ));
            }
            if chain.len() > links.len() {
                break; // i leads into a cycle it is not part of; that cycle is reported at its own link
            }
            chain.push(p);
            j = p;
        }
    }
    let roots: Vec<usize> = (0..links.len()).filter(|&i| parent[i].is_none()).collect();
    if roots.len() > 1 {
        return Err(Issue::new(
            link_path(roots[1]),
            format!(
                "more than one root link: \"{}\" and \"{}\" have no parent (exactly one link may omit `parent`)",
                links[roots[0]].name, links[roots[1]].name
            ),
        ));
    }
    // Stable topological order: repeatedly take the first link (in file order) whose parent is placed.
    let mut placed = vec![false; links.len()];
    let mut order = Vec::with_capacity(links.len());
    while order.len() < links.len() {
        let next = (0..links.len())
            .find(|&i| !placed[i] && parent[i].is_none_or(|p| placed[p]))
            .ok_or_else(|| Issue::new("link", "links do not form a tree"))?;
        placed[next] = true;
        order.push(next);
    }
    Ok(order)
}
