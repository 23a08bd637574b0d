//! Trajectory CSV: one row per state, one column per coordinate, written with the `csv` crate.
//!
//! Columns, in this order (see README § "Trajectory CSV"):
//! - `time` (s);
//! - positions, joint by joint in model order: a free root writes `base_x, base_y, base_z` (m, world)
//!   and `base_qw, base_qx, base_qy, base_qz` (unit quaternion, body → world); a planar joint writes
//!   `<joint>.s0, <joint>.s1` (m); a 1-DOF joint writes `<joint>` (rad or m); a fixed joint writes nothing;
//! - velocities, joint by joint in model order: a free root writes `base_vx, base_vy, base_vz`
//!   (linear velocity of the body origin, WORLD frame, m/s) then `base_wx, base_wy, base_wz` (angular
//!   velocity, BODY frame, rad/s) — MuJoCo's free-joint `qvel` convention, so another simulator can
//!   start from a row; a planar joint writes `<joint>.s0_dot, <joint>.s1_dot` (m/s); a 1-DOF joint
//!   writes `<joint>_dot` (rad/s or m/s).
//!
//! A free joint that is not the root (not produced by any scene today) uses `<joint>.` instead of
//! `base_` as its prefix.

use std::io::Write;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::model::{JointKind, Model};

/// The column names of a trajectory of `model`, in order.
pub fn columns(model: &Model) -> Vec<String> {
    let mut pos = vec!["time".to_string()];
    let mut vel = Vec::new();
    for (i, body) in model.bodies.iter().enumerate() {
        let j = &body.joint;
        match j.kind {
            JointKind::Free => {
                let p = free_prefix(model, i);
                for s in ["x", "y", "z", "qw", "qx", "qy", "qz"] {
                    pos.push(format!("{p}{s}"));
                }
                for s in ["vx", "vy", "vz", "wx", "wy", "wz"] {
                    vel.push(format!("{p}{s}"));
                }
            }
            JointKind::Planar { .. } => {
                for s in ["s0", "s1"] {
                    pos.push(format!("{}.{s}", j.name));
                    vel.push(format!("{}.{s}_dot", j.name));
                }
            }
            JointKind::Revolute { .. } | JointKind::Prismatic { .. } => {
                pos.push(j.name.clone());
                vel.push(format!("{}_dot", j.name));
            }
            JointKind::Fixed => {}
        }
    }
    pos.extend(vel);
    pos
}

fn free_prefix(model: &Model, body: usize) -> String {
    if body == 0 {
        "base_".to_string()
    } else {
        format!("{}.", model.bodies[body].joint.name)
    }
}

/// The values of one row for the state (t, q, v) in the model's conventions
/// (free joint v = [ω_body, v_body]); the order matches [`columns`].
pub fn row(model: &Model, t: f64, q: &[f64], v: &[f64]) -> Vec<f64> {
    let mut pos = vec![t];
    let mut vel = Vec::new();
    for body in &model.bodies {
        let j = &body.joint;
        let (qi, vi) = (j.q_index, j.v_index);
        match j.kind {
            JointKind::Free => {
                pos.extend_from_slice(&q[qi..qi + 7]);
                // v_world = R(q) · v_body; MuJoCo orders [v_world, ω_body].
                let rot = UnitQuaternion::from_quaternion(Quaternion::new(
                    q[qi + 3],
                    q[qi + 4],
                    q[qi + 5],
                    q[qi + 6],
                ));
                let v_body = Vector3::new(v[vi + 3], v[vi + 4], v[vi + 5]);
                let v_world = rot * v_body;
                vel.extend(v_world.iter().copied());
                vel.extend_from_slice(&v[vi..vi + 3]);
            }
            JointKind::Planar { .. } => {
                pos.extend_from_slice(&q[qi..qi + 2]);
                vel.extend_from_slice(&v[vi..vi + 2]);
            }
            JointKind::Revolute { .. } | JointKind::Prismatic { .. } => {
                pos.push(q[qi]);
                vel.push(v[vi]);
            }
            JointKind::Fixed => {}
        }
    }
    pos.extend(vel);
    pos
}

/// Writes a trajectory of one model as CSV, row by row.
///
/// Numbers are written with Rust's shortest round-trip formatting, so reading a row back gives
/// the exact f64 values.
pub struct TrajectoryWriter<W: Write> {
    writer: csv::Writer<W>,
    model: Model,
    buf: Vec<String>,
}

impl<W: Write> TrajectoryWriter<W> {
    /// Starts a trajectory: writes the header.
    pub fn new(model: &Model, out: W) -> csv::Result<Self> {
        let mut writer = csv::Writer::from_writer(out);
        writer.write_record(columns(model))?;
        Ok(Self {
            writer,
            model: model.clone(),
            buf: Vec::new(),
        })
    }

    /// Appends the state (t, q, v) (model conventions) as one row.
    pub fn write_state(&mut self, t: f64, q: &[f64], v: &[f64]) -> csv::Result<()> {
        self.buf.clear();
        self.buf
            .extend(row(&self.model, t, q, v).into_iter().map(|x| x.to_string()));
        self.writer.write_record(&self.buf)
    }

    /// Flushes and returns the underlying writer.
    pub fn finish(self) -> std::io::Result<W> {
        self.writer
            .into_inner()
            .map_err(|e| std::io::Error::other(e.to_string()))
    }
}
