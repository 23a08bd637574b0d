//! `STATE.toml`: an initial state for `simulate --init` (README § "STATE.toml").
//!
//! ```toml
//! [base]                                  # free root only; every key optional
//! position = [0.0, 0.0, 10.0]             # m, world frame
//! orientation = [1.0, 0.0, 0.0, 0.0]      # unit quaternion [w, x, y, z], body → world (normalised)
//! linear_velocity = [12.0, 0.0, 0.0]      # m/s, WORLD frame, of the body origin
//! angular_velocity = [0.0, 0.0, 0.0]      # rad/s, BODY frame
//!
//! [joints]                                # revolute: degrees; prismatic and planar: metres
//! l_elbow = -20.0
//! body_slide.s0 = 0.5                     # planar coordinates as `<joint>.s0`, `<joint>.s1`
//!
//! [joint_velocities]                      # revolute: deg/s; prismatic and planar: m/s
//! l_elbow = 90.0
//! ```
//! Coordinates not given stay at the neutral state (zero, identity orientation, at rest). Prescribed
//! joints follow their motion and cannot be set here. Unknown keys, unknown joint names, wrong types and
//! non-finite numbers are errors located at FILE:LINE:COLUMN.

use std::ops::Range;
use std::path::Path;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use toml::Spanned;
use toml::de::{DeTable, DeValue};
use wingfarm::model::{Actuation, JointKind, Model};

use wingfarm::scene::SceneError;

use super::located;

/// A table's entries: (key, value), both with their spans.
type Entries<'t, 'i> = Vec<(
    &'t Spanned<std::borrow::Cow<'i, str>>,
    &'t Spanned<DeValue<'i>>,
)>;

/// Which unit a joint coordinate is written in.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Unit {
    Degrees,
    Metres,
}

/// A named scalar coordinate: (q index, v index, unit).
struct Coord {
    q: usize,
    v: usize,
    unit: Unit,
}

struct Ctx<'a> {
    file: &'a Path,
    text: &'a str,
}

impl Ctx<'_> {
    fn err(&self, span: Range<usize>, key: &str, message: impl Into<String>) -> SceneError {
        located(self.file, self.text, span.start, key, message.into())
    }

    fn number(&self, v: &Spanned<DeValue<'_>>, key: &str) -> Result<f64, SceneError> {
        let x = match v.get_ref() {
            DeValue::Integer(i) => i64::from_str_radix(&i.as_str().replace('_', ""), i.radix())
                .map(|i| i as f64)
                .map_err(|e| self.err(v.span(), key, format!("invalid integer: {e}")))?,
            DeValue::Float(f) => f
                .as_str()
                .replace('_', "")
                .parse::<f64>()
                .map_err(|e| self.err(v.span(), key, format!("invalid float: {e}")))?,
            other => {
                return Err(self.err(
                    v.span(),
                    key,
                    format!("expected a number, found {}", other.type_str()),
                ));
            }
        };
        if !x.is_finite() {
            return Err(self.err(v.span(), key, "expected a finite number"));
        }
        Ok(x)
    }

    fn vector<const N: usize>(
        &self,
        v: &Spanned<DeValue<'_>>,
        key: &str,
    ) -> Result<[f64; N], SceneError> {
        let DeValue::Array(a) = v.get_ref() else {
            return Err(self.err(
                v.span(),
                key,
                format!(
                    "expected an array of {N} numbers, found {}",
                    v.get_ref().type_str()
                ),
            ));
        };
        if a.len() != N {
            return Err(self.err(
                v.span(),
                key,
                format!("expected {N} numbers, found {}", a.len()),
            ));
        }
        let mut out = [0.0; N];
        for (o, x) in out.iter_mut().zip(a.iter()) {
            *o = self.number(x, key)?;
        }
        Ok(out)
    }

    fn table<'t, 'i>(
        &self,
        v: &'t Spanned<DeValue<'i>>,
        key: &str,
    ) -> Result<Entries<'t, 'i>, SceneError> {
        let DeValue::Table(t) = v.get_ref() else {
            return Err(self.err(
                v.span(),
                key,
                format!("expected a table, found {}", v.get_ref().type_str()),
            ));
        };
        Ok(sorted(t))
    }
}

/// Entries of a table in file order.
fn sorted<'t, 'i>(t: &'t DeTable<'i>) -> Entries<'t, 'i> {
    let mut v: Vec<_> = t.iter().collect();
    v.sort_by_key(|(k, _)| k.span().start);
    v
}

/// Reads the initial (q, v) from a STATE.toml text (model conventions: radians, free-joint
/// v = [ω_body, v_body]).
pub fn parse(file: &Path, text: &str, model: &Model) -> Result<(Vec<f64>, Vec<f64>), SceneError> {
    let ctx = Ctx { file, text };
    let root = DeTable::parse(text).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        ctx.err(span, "", e.message().trim().to_string())
    })?;
    let mut q = model.neutral_q();
    let mut v = vec![0.0; model.nv];
    let coords = coordinates(model);
    for (key, value) in sorted(root.get_ref()) {
        let name = key.get_ref().as_ref();
        match name {
            "base" => read_base(&ctx, model, value, &mut q, &mut v)?,
            "joints" | "joint_velocities" => {
                let is_pos = name == "joints";
                for (jk, jv) in ctx.table(value, name)? {
                    let jname = jk.get_ref().as_ref();
                    let path = format!("{name}.{jname}");
                    let c = lookup(&ctx, model, &coords, jname, jk.span(), &path)?;
                    let x = ctx.number(jv, &path)?;
                    let x = if c.unit == Unit::Degrees {
                        x.to_radians()
                    } else {
                        x
                    };
                    if is_pos {
                        q[c.q] = x;
                    } else {
                        v[c.v] = x;
                    }
                }
            }
            other => {
                return Err(ctx.err(
                    key.span(),
                    other,
                    "unknown key (expected `base`, `joints` or `joint_velocities`)",
                ));
            }
        }
    }
    Ok((q, v))
}

fn coordinates(model: &Model) -> Vec<(String, Coord, bool)> {
    let mut out = Vec::new();
    for b in &model.bodies {
        let j = &b.joint;
        let prescribed = matches!(j.actuation, Actuation::Prescribed(_));
        match j.kind {
            JointKind::Revolute { .. } | JointKind::Prismatic { .. } => {
                let unit = if matches!(j.kind, JointKind::Revolute { .. }) {
                    Unit::Degrees
                } else {
                    Unit::Metres
                };
                out.push((
                    j.name.clone(),
                    Coord {
                        q: j.q_index,
                        v: j.v_index,
                        unit,
                    },
                    prescribed,
                ));
            }
            JointKind::Planar { .. } => {
                for k in 0..2 {
                    out.push((
                        format!("{}.s{k}", j.name),
                        Coord {
                            q: j.q_index + k,
                            v: j.v_index + k,
                            unit: Unit::Metres,
                        },
                        prescribed,
                    ));
                }
            }
            JointKind::Free | JointKind::Fixed => {}
        }
    }
    out
}

fn lookup<'c>(
    ctx: &Ctx<'_>,
    model: &Model,
    coords: &'c [(String, Coord, bool)],
    name: &str,
    span: Range<usize>,
    path: &str,
) -> Result<&'c Coord, SceneError> {
    if let Some((_, c, prescribed)) = coords.iter().find(|(n, _, _)| n == name) {
        if *prescribed {
            return Err(ctx.err(
                span,
                path,
                format!("joint `{name}` is prescribed: its state follows its motion"),
            ));
        }
        return Ok(c);
    }
    let msg = match model.bodies.iter().find(|b| b.joint.name == name) {
        Some(b) if b.joint.kind == JointKind::Free => {
            format!("`{name}` is the free root joint: set it in [base]")
        }
        Some(b) if matches!(b.joint.kind, JointKind::Planar { .. }) => {
            format!("`{name}` is planar: write `{name}.s0` and `{name}.s1`")
        }
        Some(_) => format!("joint `{name}` is fixed and has no coordinate"),
        None => {
            let known: Vec<&str> = coords.iter().map(|(n, _, _)| n.as_str()).collect();
            format!("unknown joint `{name}` (known: {})", known.join(", "))
        }
    };
    Err(ctx.err(span, path, msg))
}

fn read_base(
    ctx: &Ctx<'_>,
    model: &Model,
    value: &Spanned<DeValue<'_>>,
    q: &mut [f64],
    v: &mut [f64],
) -> Result<(), SceneError> {
    let entries = ctx.table(value, "base")?;
    let root = &model.bodies[0].joint;
    if root.kind != JointKind::Free {
        let span = entries.first().map_or(value.span(), |(k, _)| k.span());
        return Err(ctx.err(
            span,
            "base",
            format!(
                "the root joint `{}` is {}, not free: set its coordinates in [joints]",
                root.name,
                root.kind.type_name()
            ),
        ));
    }
    let (qi, vi) = (root.q_index, root.v_index);
    // Read everything first: the body-frame linear velocity needs the final orientation.
    let mut v_world = None;
    for (k, x) in entries {
        let name = k.get_ref().as_ref();
        let path = format!("base.{name}");
        match name {
            "position" => q[qi..qi + 3].copy_from_slice(&ctx.vector::<3>(x, &path)?),
            "orientation" => {
                let [w, i, j, kk] = ctx.vector::<4>(x, &path)?;
                let quat = Quaternion::new(w, i, j, kk);
                if quat.norm() < 1e-9 {
                    return Err(ctx.err(x.span(), &path, "orientation quaternion has zero norm"));
                }
                let u = UnitQuaternion::from_quaternion(quat);
                q[qi + 3..qi + 7].copy_from_slice(&[u.w, u.i, u.j, u.k]);
            }
            "linear_velocity" => v_world = Some(Vector3::from(ctx.vector::<3>(x, &path)?)),
            "angular_velocity" => v[vi..vi + 3].copy_from_slice(&ctx.vector::<3>(x, &path)?),
            other => {
                return Err(ctx.err(
                    k.span(),
                    &path,
                    format!(
                        "unknown key `{other}` (expected position, orientation, linear_velocity, angular_velocity)"
                    ),
                ));
            }
        }
    }
    if let Some(vw) = v_world {
        let rot = UnitQuaternion::from_quaternion(Quaternion::new(
            q[qi + 3],
            q[qi + 4],
            q[qi + 5],
            q[qi + 6],
        ));
        let vb = rot.inverse() * vw;
        v[vi + 3..vi + 6].copy_from_slice(vb.as_slice());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::testing::bird;

    fn run(text: &str) -> Result<(Vec<f64>, Vec<f64>), SceneError> {
        parse(Path::new("s.toml"), text, &bird())
    }

    #[test]
    fn reads_base_and_joints() {
        let (q, v) = run("[base]\nposition = [1, 2, 3]\norientation = [0, 0, 0, 2]\n\
             linear_velocity = [1.0, 0, 0]\nangular_velocity = [0.1, 0.2, 0.3]\n\
             [joints]\nl_elbow = 90\n[joint_velocities]\nl_elbow = 180.0\n")
        .unwrap();
        let m = bird();
        assert_eq!(&q[0..3], &[1.0, 2.0, 3.0]);
        assert_eq!(&q[3..7], &[0.0, 0.0, 0.0, 1.0]);
        // 180° about z: world +x is body −x.
        assert!((v[3] + 1.0).abs() < 1e-12 && v[4].abs() < 1e-12);
        assert_eq!(&v[0..3], &[0.1, 0.2, 0.3]);
        let e = m.bodies.iter().find(|b| b.joint.name == "l_elbow").unwrap();
        assert!((q[e.joint.q_index] - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!((v[e.joint.v_index] - std::f64::consts::PI).abs() < 1e-15);
    }

    #[test]
    fn errors_are_located() {
        let e = run("[joints]\nl_elbow = 1\nl_knee = 2\n").unwrap_err();
        assert_eq!((e.line, e.column, e.key.as_str()), (3, 1, "joints.l_knee"));
        assert!(e.message.contains("unknown joint"), "{e}");
        let e = run("[base]\nposition = [1, 2]\n").unwrap_err();
        assert_eq!((e.line, e.column, e.key.as_str()), (2, 12, "base.position"));
        let e = run("[joints]\nl_elbow = \"x\"\n").unwrap_err();
        assert_eq!((e.line, e.column), (2, 11));
        assert!(e.message.contains("expected a number"), "{e}");
        let e = run("[joint]\n").unwrap_err();
        assert_eq!((e.line, e.column, e.key.as_str()), (1, 2, "joint"));
        let e = run("[joints]\nl_wrist = 3\n").unwrap_err();
        assert!(e.message.contains("prescribed"), "{e}");
        let e = run("x = = 1\n").unwrap_err();
        assert_eq!(e.line, 1);
        assert_eq!(e.key, "");
    }
}
