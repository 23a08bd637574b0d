//! The scene format: what loads, what it compiles to, and where each bad input is reported.

use std::f64::consts::PI;

use wingfarm::model::{Actuation, JointKind, Motion};
use wingfarm::scene::{SceneError, load, load_str};

/// A small valid scene: a free trunk and an arm with a two-joint shoulder.
const BASE: &str = r#"name = "test"

[[link]]
name = "trunk"
mass = 1.0
shape = { type = "ellipsoid", radii = [0.1, 0.05, 0.05] }
joint = { name = "root", type = "free" }

[[link]]
name = "arm"
parent = "trunk"
pos = [0, 0.1, 0]
mass = 0.2
inertia = [1e-3, 1e-3, 1e-3, 0, 0, 0]

[[link.joint]]
name = "shoulder_x"
type = "revolute"
axis = [1, 0, 0]
limits = [-30, 30]
kp = 2.0
kd = 0.1

[[link.joint]]
name = "shoulder_y"
type = "revolute"
axis = [0, 2, 0]
"#;

/// 1-based (line, column) of the `nth` occurrence of `needle` in `src`, plus `delta` characters.
fn at(src: &str, needle: &str, delta: usize) -> (usize, usize) {
    let i = src
        .find(needle)
        .unwrap_or_else(|| panic!("`{needle}` not in source"));
    let before = &src[..i];
    let line = before.matches('\n').count() + 1;
    let col = before.len() - before.rfind('\n').map_or(0, |j| j + 1) + 1 + delta;
    (line, col)
}

fn replaced(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "`{from}` not in BASE");
    BASE.replacen(from, to, 1)
}

fn error(src: &str) -> SceneError {
    match load_str(src, "scenes/test.toml") {
        Ok(_) => panic!("scene loaded but should have failed:\n{src}"),
        Err(e) => e,
    }
}

/// Asserts an error's position, key and message (a substring).
fn assert_error(src: &str, pos: (usize, usize), key: &str, message: &str) {
    let e = error(src);
    assert_eq!(
        (e.line, e.column),
        pos,
        "position of error `{e}` (expected key {key})"
    );
    assert_eq!(e.key, key, "key of error `{e}`");
    assert!(
        e.message.contains(message),
        "message of `{e}` should contain `{message}`"
    );
    assert_eq!(e.file, "scenes/test.toml");
}

#[test]
fn base_scene_compiles() {
    let m = load_str(BASE, "base.toml").unwrap();
    assert_eq!(m.name, "test");
    // trunk (free: 7/6), arm/shoulder_x and arm (1/1 each).
    assert_eq!((m.nq, m.nv), (9, 8));
    let names: Vec<&str> = m.bodies.iter().map(|b| b.name.as_str()).collect();
    assert_eq!(names, ["trunk", "arm/shoulder_x", "arm"]);
    assert_eq!(m.bodies[1].link, "arm");
    assert_eq!(
        m.bodies[1].mass, 0.0,
        "intermediate body of a joint sequence is massless"
    );
    assert_eq!(m.bodies[1].parent, Some(0));
    assert_eq!(m.bodies[2].parent, Some(1));
    assert_eq!(m.bodies[2].mass, 0.2);
    // The link origin sits on the first body of the sequence; later ones are at the same point.
    assert_eq!(m.bodies[1].origin_pos.y, 0.1);
    assert_eq!(m.bodies[2].origin_pos.norm(), 0.0);
    let sx = &m.bodies[1].joint;
    assert_eq!((sx.q_index, sx.v_index), (7, 6));
    assert_eq!(
        (m.bodies[2].joint.q_index, m.bodies[2].joint.v_index),
        (8, 7)
    );
    // Degrees → radians.
    let (lo, hi) = sx.limit.unwrap();
    assert!((lo + PI / 6.0).abs() < 1e-15 && (hi - PI / 6.0).abs() < 1e-15);
    assert_eq!(sx.actuation, Actuation::Pd, "revolute joints default to PD");
    assert_eq!(m.bodies[0].joint.actuation, Actuation::Passive);
    // Axis normalised.
    assert_eq!(
        m.bodies[2].joint.kind,
        JointKind::Revolute {
            axis: nalgebra::Vector3::y()
        }
    );
    // Shape → inertia: ellipsoid Ixx = m (b² + c²) / 5.
    assert!((m.bodies[0].inertia[(0, 0)] - 1.0 * (0.0025 + 0.0025) / 5.0).abs() < 1e-15);
    assert_eq!(m.dof_names()[6..], ["shoulder_x", "shoulder_y"]);
}

#[test]
fn documented_defaults() {
    let m = load_str(BASE, "base.toml").unwrap();
    assert_eq!(m.gravity, nalgebra::Vector3::new(0.0, 0.0, -9.81));
    assert_eq!(m.air_density, 1.225);
    assert_eq!(m.bodies[0].origin_pos.norm(), 0.0);
    assert_eq!(m.bodies[0].origin_rot, nalgebra::UnitQuaternion::identity());
    assert_eq!(m.bodies[0].com.norm(), 0.0);
    assert_eq!(m.bodies[2].joint.damping, 0.0);
    assert_eq!((m.bodies[2].joint.kp, m.bodies[2].joint.kd), (0.0, 0.0));
    assert_eq!(m.bodies[2].joint.limit, None);
    assert_eq!(m.bodies[2].joint.torque_limit, None);
    // A planar joint defaults to translations along x and z.
    let planar = BASE.replace(r#"type = "free""#, r#"type = "planar""#);
    let m = load_str(&planar, "p.toml").unwrap();
    assert_eq!(
        m.bodies[0].joint.kind,
        JointKind::Planar {
            axes: [nalgebra::Vector3::x(), nalgebra::Vector3::z()]
        }
    );
    assert_eq!((m.nq, m.nv), (4, 4));
    // Motion phase and offset default to 0.
    let src = replaced(
        "kd = 0.1",
        "kd = 0.1\nactuation = \"prescribed\"\nmotion = { type = \"sine\", amplitude = 10, frequency = 2 }",
    );
    let m = load_str(&src, "m.toml").unwrap();
    assert_eq!(
        m.bodies[1].joint.actuation,
        Actuation::Prescribed(Motion::Sine {
            amplitude: 10f64.to_radians(),
            frequency: 2.0,
            phase: 0.0,
            offset: 0.0
        })
    );
    // A link without `joint` is welded to its parent by a fixed joint named after it.
    let src = format!(
        "{BASE}\n[[link]]\nname = \"head\"\nparent = \"trunk\"\nmass = 0.1\nshape = {{ type = \"box\", size = [0.1, 0.1, 0.1] }}\n"
    );
    let m = load_str(&src, "h.toml").unwrap();
    let head = &m.bodies[m.body_index("head").unwrap()];
    assert_eq!(head.joint.kind, JointKind::Fixed);
    assert_eq!(head.joint.name, "head");
}

#[test]
fn prescribed_motion_units() {
    let src = replaced(
        "kd = 0.1",
        "kd = 0.1\nactuation = \"prescribed\"\nmotion = { type = \"half_sine\", amplitude = 72, frequency = 3.73, phase = 90, offset = -5 }",
    );
    let m = load_str(&src, "m.toml").unwrap();
    let Actuation::Prescribed(Motion::HalfSine {
        amplitude,
        frequency,
        phase,
        offset,
    }) = m.bodies[1].joint.actuation
    else {
        panic!("expected a half sine");
    };
    assert!((amplitude - 72f64.to_radians()).abs() < 1e-15);
    assert_eq!(frequency, 3.73);
    assert!((phase - PI / 2.0).abs() < 1e-15);
    assert!((offset + 5f64.to_radians()).abs() < 1e-15);
    let src = replaced(
        "kd = 0.1",
        "kd = 0.1\nactuation = \"prescribed\"\nmotion = { type = \"constant\", value = -2.378 }",
    );
    let m = load_str(&src, "m.toml").unwrap();
    assert_eq!(
        m.bodies[1].joint.actuation,
        Actuation::Prescribed(Motion::Constant {
            value: (-2.378f64).to_radians()
        })
    );
}

#[test]
fn orientation_as_rpy_or_quat() {
    let rpy = replaced("pos = [0, 0.1, 0]", "pos = [0, 0.1, 0]\nrpy = [0, 0, 90]");
    let quat = replaced(
        "pos = [0, 0.1, 0]",
        "pos = [0, 0.1, 0]\nquat = [0.7071067811865476, 0, 0, 0.7071067811865476]",
    );
    for src in [rpy, quat] {
        let m = load_str(&src, "o.toml").unwrap();
        let x = m.bodies[1].origin_rot * nalgebra::Vector3::x();
        assert!(
            (x - nalgebra::Vector3::y()).norm() < 1e-12,
            "yaw 90° turns x into y"
        );
    }
    // Roll, then pitch, then yaw (R = Rz Ry Rx), all in the parent frame.
    let src = replaced("pos = [0, 0.1, 0]", "rpy = [90, 0, 90]");
    let m = load_str(&src, "o.toml").unwrap();
    let z = m.bodies[1].origin_rot * nalgebra::Vector3::z();
    // Rx(90) z = −y; Rz(90) (−y) = x.
    assert!((z - nalgebra::Vector3::x()).norm() < 1e-12);
    let both = replaced("pos = [0, 0.1, 0]", "rpy = [0, 0, 1]\nquat = [1, 0, 0, 0]");
    assert_error(
        &both,
        at(&both, "[1, 0, 0, 0]", 0),
        "link[1].quat",
        "either rpy or quat",
    );
}

#[test]
fn links_in_any_order_compile_parents_first() {
    let src = r#"name = "order"
[[link]]
name = "b"
parent = "a"
mass = 1
inertia = [1, 1, 1, 0, 0, 0]
joint = { name = "jb", type = "revolute", axis = [0, 0, 1] }
[[link]]
name = "c"
parent = "root"
mass = 1
inertia = [1, 1, 1, 0, 0, 0]
joint = { name = "jc", type = "revolute", axis = [0, 0, 1] }
[[link]]
name = "a"
parent = "root"
mass = 1
inertia = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
joint = { name = "ja", type = "revolute", axis = [0, 0, 1] }
[[link]]
name = "root"
mass = 1
inertia = [1, 1, 1, 0, 0, 0]
joint = { name = "r", type = "free" }
"#;
    let m = load_str(src, "order.toml").unwrap();
    let names: Vec<&str> = m.bodies.iter().map(|b| b.name.as_str()).collect();
    assert_eq!(names, ["root", "c", "a", "b"]);
    for (i, b) in m.bodies.iter().enumerate() {
        if let Some(p) = b.parent {
            assert!(p < i);
        }
    }
    assert_eq!(m.bodies[3].parent, Some(2));
    assert_eq!(m.bodies[3].joint.v_index, 8);
}

// ---- each bad input: line, column, key, message -------------------------------------------------

#[test]
fn unknown_key() {
    let src = replaced("mass = 0.2", "mass = 0.2\nmasss = 3");
    assert_error(
        &src,
        at(&src, "masss", 0),
        "link[1].masss",
        "unknown field `masss`",
    );
}

#[test]
fn unknown_key_in_inline_table() {
    let src = replaced(r#"type = "free" }"#, r#"type = "free", spin = 1 }"#);
    assert_error(
        &src,
        at(&src, "spin", 0),
        "link[0].joint.spin",
        "unknown field `spin`",
    );
}

#[test]
fn unknown_top_level_key() {
    let src = BASE.replacen(
        "name = \"test\"",
        "name = \"test\"\ngravty = [0, 0, -9.81]",
        1,
    );
    assert_error(
        &src,
        at(&src, "gravty", 0),
        "gravty",
        "unknown field `gravty`",
    );
}

#[test]
fn wrong_type() {
    let src = replaced("mass = 0.2", "mass = \"heavy\"");
    assert_error(
        &src,
        at(&src, "\"heavy\"", 0),
        "link[1].mass",
        "invalid type: string",
    );
    let src = replaced("limits = [-30, 30]", "limits = 30");
    assert_error(
        &src,
        at(&src, "limits = 30", 9),
        "link[1].joint[0].limits",
        "invalid type",
    );
}

#[test]
fn unknown_joint_type() {
    let src = replaced(
        "type = \"revolute\"\naxis = [1",
        "type = \"hinge\"\naxis = [1",
    );
    assert_error(
        &src,
        at(&src, "\"hinge\"", 0),
        "link[1].joint[0].type",
        "unknown variant `hinge`",
    );
}

#[test]
fn zero_mass() {
    let src = replaced("mass = 0.2", "mass = 0");
    assert_error(
        &src,
        at(&src, "mass = 0\n", 7),
        "link[1].mass",
        "mass must be positive, got 0",
    );
}

#[test]
fn negative_mass() {
    let src = replaced("mass = 0.2", "mass = -1");
    assert_error(
        &src,
        at(&src, "-1", 0),
        "link[1].mass",
        "mass must be positive, got -1",
    );
    // The documented display form.
    assert_eq!(
        error(&src).to_string(),
        format!(
            "scenes/test.toml:{}:8: link[1].mass: mass must be positive, got -1",
            at(&src, "-1", 0).0
        )
    );
}

#[test]
fn missing_mass_points_at_link_table() {
    let src = replaced("mass = 0.2\n", "");
    let e = error(&src);
    assert_eq!((e.line, e.column), at(&src, "[[link]]\nname = \"arm\"", 0));
    assert_eq!(e.key, "link[1]");
    assert!(e.message.contains("missing field `mass`"), "{e}");
}

#[test]
fn non_finite_number() {
    let src = replaced("mass = 0.2", "mass = nan");
    assert_error(
        &src,
        at(&src, "nan", 0),
        "link[1].mass",
        "mass must be finite, got NaN",
    );
    let src = replaced("pos = [0, 0.1, 0]", "pos = [0, inf, 0]");
    assert_error(
        &src,
        at(&src, "[0, inf", 0),
        "link[1].pos",
        "pos must be finite",
    );
}

#[test]
fn inertia_not_positive_definite() {
    let src = replaced(
        "[1e-3, 1e-3, 1e-3, 0, 0, 0]",
        "[1e-3, 1e-3, 1e-3, 2e-3, 0, 0]",
    );
    assert_error(
        &src,
        at(&src, "[1e-3, 1e-3, 1e-3, 2e-3", 0),
        "link[1].inertia",
        "not positive definite",
    );
}

#[test]
fn inertia_triangle_inequality() {
    let src = replaced("[1e-3, 1e-3, 1e-3, 0, 0, 0]", "[1e-3, 1e-3, 3e-3, 0, 0, 0]");
    assert_error(
        &src,
        at(&src, "[1e-3, 1e-3, 3e-3", 0),
        "link[1].inertia",
        "triangle inequality",
    );
}

#[test]
fn inertia_not_symmetric_or_malformed() {
    let src = replaced(
        "[1e-3, 1e-3, 1e-3, 0, 0, 0]",
        "[[1e-3, 1e-4, 0], [0, 1e-3, 0], [0, 0, 1e-3]]",
    );
    assert_error(
        &src,
        at(&src, "[[1e-3", 0),
        "link[1].inertia",
        "not symmetric",
    );
    let src = replaced("[1e-3, 1e-3, 1e-3, 0, 0, 0]", "[1e-3, 1e-3, 1e-3]");
    assert_error(
        &src,
        at(&src, "[1e-3, 1e-3, 1e-3]", 0),
        "link[1].inertia",
        "6 numbers",
    );
}

#[test]
fn neither_inertia_nor_shape() {
    let src = replaced("inertia = [1e-3, 1e-3, 1e-3, 0, 0, 0]\n", "");
    assert_error(
        &src,
        at(&src, "[[link]]\nname = \"arm\"", 0),
        "link[1].inertia",
        "needs `inertia`",
    );
}

#[test]
fn bad_shape() {
    let src = replaced("radii = [0.1, 0.05, 0.05]", "radii = [0.1, 0, 0.05]");
    assert_error(
        &src,
        at(&src, "[0.1, 0, 0.05]", 0),
        "link[0].shape.radii",
        "radii must be positive",
    );
    let src = replaced(
        "type = \"ellipsoid\", radii = [0.1, 0.05, 0.05]",
        "type = \"capsule\", radius = 0.05, length = 0.1",
    );
    assert_error(
        &src,
        at(&src, "{ type = \"capsule\"", 0),
        "link[0].shape.axis",
        "capsule shape needs `axis`",
    );
}

#[test]
fn unknown_parent() {
    let src = replaced("parent = \"trunk\"", "parent = \"trnk\"");
    assert_error(
        &src,
        at(&src, "\"trnk\"", 0),
        "link[1].parent",
        "unknown parent \"trnk\"",
    );
}

#[test]
fn cyclic_parents() {
    let src = format!(
        "{BASE}
[[link]]
name = \"a\"
parent = \"b\"
mass = 1
inertia = [1, 1, 1, 0, 0, 0]

[[link]]
name = \"b\"
parent = \"a\"
mass = 1
inertia = [1, 1, 1, 0, 0, 0]
"
    );
    assert_error(
        &src,
        at(&src, "\"b\"\nmass", 0),
        "link[2].parent",
        "cyclic parents: a -> b -> a",
    );
    let own = replaced("parent = \"trunk\"", "parent = \"arm\"");
    // trunk is still a root, arm is its own parent.
    assert_error(
        &own,
        at(&own, "\"arm\"\npos", 0),
        "link[1].parent",
        "cyclic parents: arm -> arm",
    );
}

#[test]
fn two_roots() {
    let src = replaced("parent = \"trunk\"\n", "");
    assert_error(
        &src,
        at(&src, "[[link]]\nname = \"arm\"", 0),
        "link[1]",
        "more than one root",
    );
}

#[test]
fn duplicate_names() {
    let src = replaced("name = \"arm\"", "name = \"trunk\"");
    assert_error(
        &src,
        at(&src, "\"trunk\"\nparent", 0),
        "link[1].name",
        "duplicate link name \"trunk\"",
    );
    let src = replaced("name = \"shoulder_y\"", "name = \"shoulder_x\"");
    assert_error(
        &src,
        at(&src, "\"shoulder_x\"\ntype = \"revolute\"\naxis = [0", 0),
        "link[1].joint[1].name",
        "duplicate joint name \"shoulder_x\"",
    );
}

#[test]
fn zero_axis() {
    let src = replaced("axis = [0, 2, 0]", "axis = [0, 0, 0]");
    assert_error(
        &src,
        at(&src, "[0, 0, 0]", 0),
        "link[1].joint[1].axis",
        "axis must be non-zero",
    );
}

#[test]
fn missing_axis() {
    let src = replaced("axis = [0, 2, 0]\n", "");
    assert_error(
        &src,
        at(&src, "[[link.joint]]\nname = \"shoulder_y\"", 0),
        "link[1].joint[1].axis",
        "needs `axis`",
    );
}

#[test]
fn planar_axes_not_orthogonal() {
    let src = replaced(
        r#"type = "free" }"#,
        r#"type = "planar", axes = [[1, 0, 0], [1, 0, 1]] }"#,
    );
    assert_error(
        &src,
        at(&src, "[[1, 0, 0], [1", 0),
        "link[0].joint.axes",
        "orthogonal",
    );
}

#[test]
fn free_joint_off_the_root() {
    let src = replaced("type = \"revolute\"\naxis = [1, 0, 0]", "type = \"free\"");
    let src = src.replacen("limits = [-30, 30]\nkp = 2.0\nkd = 0.1\n", "", 1);
    assert_error(
        &src,
        at(&src, "\"free\"\n", 0),
        "link[1].joint[0].type",
        "only as the first joint of the root",
    );
}

#[test]
fn limits_lo_above_hi() {
    let src = replaced("limits = [-30, 30]", "limits = [30, -30]");
    assert_error(
        &src,
        at(&src, "[30, -30]", 0),
        "link[1].joint[0].limits",
        "lower limit exceeds upper limit: [30, -30]",
    );
}

#[test]
fn negative_gain() {
    let src = replaced("kp = 2.0", "kp = -2.0");
    assert_error(
        &src,
        at(&src, "-2.0", 0),
        "link[1].joint[0].kp",
        "kp must be zero or positive",
    );
}

#[test]
fn prescribed_joint_without_motion() {
    let src = replaced("kd = 0.1", "kd = 0.1\nactuation = \"prescribed\"");
    // No `motion` key: the error points at the joint's table header.
    assert_error(
        &src,
        at(&src, "[[link.joint]]\nname = \"shoulder_x\"", 0),
        "link[1].joint[0].motion",
        "prescribed joint needs a `motion`",
    );
}

#[test]
fn motion_on_a_pd_joint() {
    let src = replaced(
        "kd = 0.1",
        "kd = 0.1\nmotion = { type = \"constant\", value = 3 }",
    );
    assert_error(
        &src,
        at(&src, "{ type = \"constant\"", 0),
        "link[1].joint[0].motion",
        "only for prescribed joints",
    );
}

#[test]
fn motion_missing_frequency() {
    let src = replaced(
        "kd = 0.1",
        "kd = 0.1\nactuation = \"prescribed\"\nmotion = { type = \"sine\", amplitude = 3 }",
    );
    assert_error(
        &src,
        at(&src, "{ type = \"sine\"", 0),
        "link[1].joint[0].motion.frequency",
        "needs `frequency`",
    );
}

#[test]
fn actuated_free_joint() {
    let src = replaced(r#"type = "free" }"#, r#"type = "free", actuation = "pd" }"#);
    assert_error(
        &src,
        at(&src, "\"pd\"", 0),
        "link[0].joint.actuation",
        "no actuator",
    );
}

#[test]
fn syntax_error_has_no_key() {
    let src = replaced("mass = 0.2", "mass = = 0.2");
    let e = error(&src);
    assert_eq!(e.line, at(&src, "mass = =", 0).0);
    assert_eq!(e.key, "");
    assert!(
        e.to_string()
            .starts_with(&format!("scenes/test.toml:{}:", e.line))
    );
}

#[test]
fn empty_scene() {
    let e = error("name = \"empty\"\n");
    assert_eq!((e.line, e.column, e.key.as_str()), (1, 1, "link"));
    assert!(e.message.contains("at least one"));
}

#[test]
fn unreadable_file() {
    let e = load(std::path::Path::new("/nonexistent/bird.toml")).unwrap_err();
    assert_eq!(e.file, "/nonexistent/bird.toml");
    assert_eq!((e.line, e.column), (0, 0));
    assert!(
        e.to_string()
            .starts_with("/nonexistent/bird.toml: cannot read")
    );
}

#[test]
fn never_panics_on_mangled_input() {
    // Every prefix of the base scene, and every line removed in turn: errors or models, no panic.
    for cut in (0..BASE.len()).filter(|&i| BASE.is_char_boundary(i)) {
        let _ = load_str(&BASE[..cut], "cut.toml");
    }
    let lines: Vec<&str> = BASE.lines().collect();
    for skip in 0..lines.len() {
        let src: Vec<&str> = lines
            .iter()
            .enumerate()
            .filter(|&(i, _)| i != skip)
            .map(|(_, l)| *l)
            .collect();
        if let Err(e) = load_str(&src.join("\n"), "skip.toml") {
            assert!(e.line >= 1 && e.column >= 1, "{e}");
        }
    }
}

#[test]
fn example_in_the_format_doc_loads() {
    let doc = include_str!("../docs/scene-format.md");
    let start = doc
        .find("```toml\n")
        .expect("docs/scene-format.md has a ```toml example")
        + "```toml\n".len();
    let end = start + doc[start..].find("```").unwrap();
    let m = load_str(&doc[start..end], "docs/scene-format.md").unwrap_or_else(|e| panic!("{e}"));
    assert!(m.nv > 0);
}

#[test]
fn every_value_of_a_preset_replaced_by_junk_is_reported_inside_the_file() {
    let src = include_str!("../scenes/birds/bald_ibis.toml");
    let lines: Vec<&str> = src.lines().collect();
    for (i, line) in lines.iter().enumerate() {
        let Some(eq) = line.find(" = ") else { continue };
        if line.starts_with('#') {
            continue;
        }
        for junk in [
            "-1",
            "0",
            "nan",
            "\"x\"",
            "[]",
            "[0, 0, 0]",
            "{ a = 1 }",
            "1e400",
        ] {
            let mut mutated = lines.clone();
            let replaced = format!("{} = {junk}", &line[..eq]);
            mutated[i] = &replaced;
            let text = mutated.join("\n");
            if let Err(e) = load_str(&text, "junk.toml") {
                assert!(
                    e.line >= 1 && e.line <= lines.len() && e.column >= 1,
                    "{e} (line {} set to `{replaced}`)",
                    i + 1
                );
                assert!(!e.message.is_empty());
            }
        }
    }
}
