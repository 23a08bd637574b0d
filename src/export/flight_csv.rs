//! `flight.csv`: one row per sample of a [`FlightRecord`], for people and spreadsheets.
//!
//! Columns, in this order (the unit is in the name where it is not SI-obvious):
//! - `t` (s);
//! - the trunk (root body): `x, y, z` its centre of mass (m, world, z up), `vx, vy, vz` the
//!   velocity of that point (m/s, world), `qw, qx, qy, qz` its orientation (unit quaternion,
//!   body → world; sign kept continuous from row to row, the first row with qw ≥ 0), and
//!   `roll_deg, pitch_deg, yaw_deg`, the z-y-x Euler angles of the same rotation,
//!   R = R_z(yaw)·R_y(pitch)·R_x(roll) (body x forward, y left, z up: roll > 0 lowers the right
//!   wing, pitch > 0 lowers the nose, yaw > 0 turns left);
//! - every joint's coordinates in model order, except a free root's (the trunk columns say it): a
//!   revolute joint `<joint>_rad`, a prismatic one `<joint>_m`, a planar one `<joint>.s0_m,
//!   <joint>.s1_m`, a free one `<joint>.x_m, .y_m, .z_m, .qw, .qx, .qy, .qz`; fixed joints none;
//! - every feather in [`feather_names`] order: `<feather>_bend<i>_rad` for each vane segment
//!   i (the bend θ_i at its root, relative to segment i − 1), then `<feather>_twist_rad` (the
//!   opening twist φ).
//!
//! Numbers use Rust's shortest round-trip formatting, as the trajectory CSV ([`super::csv`]).

use std::io::Write;

use nalgebra::UnitQuaternion;

use crate::aero::Feathers;
use crate::model::{JointKind, Model};

use super::ExportError;
use super::record::{FlightRecord, feather_names, same_hemisphere};

/// The column names of `flight.csv` for `model` with `feathers`, in order.
pub fn columns(model: &Model, feathers: &Feathers<f64>) -> Vec<String> {
    let mut out: Vec<String> = [
        "t",
        "x",
        "y",
        "z",
        "vx",
        "vy",
        "vz",
        "qw",
        "qx",
        "qy",
        "qz",
        "roll_deg",
        "pitch_deg",
        "yaw_deg",
    ]
    .map(String::from)
    .into();
    out.extend(joint_columns(model).into_iter().map(|(name, _)| name));
    for (f, name) in feathers.feathers.iter().zip(feather_names(model, feathers)) {
        out.extend((0..f.seg_count).map(|i| format!("{name}_bend{i}_rad")));
        out.push(format!("{name}_twist_rad"));
    }
    out
}

/// (column name, index in q) of every joint coordinate written, in model order.
fn joint_columns(model: &Model) -> Vec<(String, usize)> {
    let mut out = Vec::new();
    for (i, body) in model.bodies.iter().enumerate() {
        let j = &body.joint;
        let suffixes: &[&str] = match j.kind {
            JointKind::Free if i == 0 => &[],
            JointKind::Free => &[".x_m", ".y_m", ".z_m", ".qw", ".qx", ".qy", ".qz"],
            JointKind::Planar { .. } => &[".s0_m", ".s1_m"],
            JointKind::Revolute { .. } => &["_rad"],
            JointKind::Prismatic { .. } => &["_m"],
            JointKind::Fixed => &[],
        };
        for (k, s) in suffixes.iter().enumerate() {
            out.push((format!("{}{s}", j.name), j.q_index + k));
        }
    }
    out
}

/// Writes `record` (checked against `model` and `feathers`) as `flight.csv` to `out`.
pub fn write_flight_csv<W: Write>(
    out: W,
    model: &Model,
    feathers: &Feathers<f64>,
    record: &FlightRecord,
) -> Result<(), ExportError> {
    record.check(model, feathers)?;
    let mut w = csv::Writer::from_writer(out);
    w.write_record(columns(model, feathers))?;
    let joints = joint_columns(model);
    let mut prev = UnitQuaternion::identity();
    let mut row: Vec<String> = Vec::new();
    for (s, trunk) in record.samples.iter().zip(record.trunk_track(model)) {
        let rot = same_hemisphere(trunk.rot, &prev);
        prev = rot;
        let (roll, pitch, yaw) = rot.euler_angles();
        let q = rot.quaternion();
        row.clear();
        row.extend(
            [s.t]
                .iter()
                .chain(trunk.pos.iter())
                .chain(trunk.vel.iter())
                .chain(&[q.w, q.i, q.j, q.k])
                .chain(&[roll.to_degrees(), pitch.to_degrees(), yaw.to_degrees()])
                .chain(joints.iter().map(|(_, k)| &s.q[*k]))
                .map(|x| x.to_string()),
        );
        for (j, f) in feathers.feathers.iter().enumerate() {
            let bend = &s.bend[f.seg_start..f.seg_start + f.seg_count];
            row.extend(bend.iter().chain([&s.twist[j]]).map(|x| x.to_string()));
        }
        w.write_record(&row)?;
    }
    w.flush()?;
    Ok(())
}
