//! Running a sweep: each point's setup from its axis values, batches of points scored as one
//! mixed batch of the [`BatchEvaluator`], one row per point in the `points` table of the results
//! store, one transaction per batch.

use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::{UnitQuaternion, Vector3};
use rusqlite::types::Value;

use super::sampler::Sampler;
use super::spec::{AxisKey, Spec};
use crate::farm::{BatchEvaluator, BeatSetup, Candidate, EvalError, Score, ScoreStatus};
use crate::flight::{RunOptions, default_params};
use crate::model::JointKind;
use crate::reference::State;
use crate::scene::{Flight, Flyer, SceneError, load_flight, scale};
use crate::store::{ColumnType, Store, StoreError, Table};
use crate::wingbeat::WingbeatParams;

/// `format` of a sweep's results store.
pub const FORMAT: &str = "wingfarm-sweep 1";
/// The results table.
pub const TABLE: &str = "points";
/// The result columns after the axes: status, E, the six unweighted terms, the trunk's end
/// speed (m/s) and altitude (m, along −gravity) and the steps simulated.
pub const RESULT_COLUMNS: [(&str, ColumnType); 11] = [
    ("status", ColumnType::Text),
    ("energy", ColumnType::Real),
    ("e_p", ColumnType::Real),
    ("e_v", ColumnType::Real),
    ("e_q", ColumnType::Real),
    ("e_omega", ColumnType::Real),
    ("e_u", ColumnType::Real),
    ("e_b", ColumnType::Real),
    ("end_speed", ColumnType::Real),
    ("end_altitude", ColumnType::Real),
    ("steps", ColumnType::Integer),
];

/// Why a sweep cannot run.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// An invalid spec or scene (exit 2).
    #[error("{0}")]
    Input(String),
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error(transparent)]
    Eval(#[from] EvalError),
}

impl From<SceneError> for SweepError {
    fn from(e: SceneError) -> Self {
        SweepError::Input(e.to_string())
    }
}

/// Which points this process runs: those with index ≡ k (mod n).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub k: usize,
    pub n: usize,
}

impl Shard {
    pub const ALL: Shard = Shard { k: 0, n: 1 };

    pub fn contains(&self, i: usize) -> bool {
        i % self.n == self.k
    }
}

/// A loaded sweep: the spec, its flight, the flyers of its levels and the base parameters.
pub struct Sweep {
    pub spec: Spec,
    pub flight: Flight,
    /// The flyer of each combination of the distinct mass and span scales (their bits), by
    /// [`Self::flyer_of`].
    flyers: Vec<((u64, u64), Flyer)>,
    /// Parameters of the axes' unset entries: the flight's `params`, else the default.
    pub base: WingbeatParams,
    up: Vector3<f64>,
}

/// One point's own setup (what [`BeatSetup`] borrows).
pub struct PointSetup {
    flyer: usize,
    start: State<f64>,
    opts: RunOptions,
    params: WingbeatParams,
}

impl Sweep {
    /// Loads the spec's flight scene and builds the flyers of its levels.
    pub fn new(spec: Spec) -> Result<Self, SweepError> {
        let flight = load_flight(&spec.scene)?;
        let root_free = matches!(
            flight.flyer.model.bodies.first().map(|b| &b.joint.kind),
            Some(JointKind::Free)
        );
        for a in &spec.axes {
            if a.name.starts_with("initial.") && !root_free {
                return Err(SweepError::Input(format!(
                    "{}: axis {}: the flyer's root is not free (initial.* axes set a free trunk)",
                    spec.file.display(),
                    a.name
                )));
            }
        }
        if flight.flyer.wingbeat.is_none() {
            return Err(SweepError::Input(format!(
                "{}: {} has no [wingbeat]: a sweep scores wingbeats",
                spec.file.display(),
                flight.flyer.model.name
            )));
        }
        // One flyer per combination of the flyer axes' levels (mass scale, span scale).
        let levels = |key: AxisKey| {
            spec.axes
                .iter()
                .find(|a| a.key == key)
                .map_or(vec![1.0], |a| a.flyer_levels())
        };
        let mut flyers = Vec::new();
        for &m in &levels(AxisKey::MassScale) {
            for &s in &levels(AxisKey::SpanScale) {
                let spanned = scale::span_scaled(&flight.flyer, s).map_err(|e| {
                    SweepError::Input(format!(
                        "{}: axis flyer.span_scale: {e}",
                        spec.file.display()
                    ))
                })?;
                flyers.push(((m.to_bits(), s.to_bits()), scale::mass_scaled(&spanned, m)));
            }
        }
        let base = flight
            .params
            .unwrap_or_else(|| default_params(&flight.flyer));
        let g = flight.flyer.model.gravity;
        let up = if g.norm() > 0.0 {
            -g.normalize()
        } else {
            Vector3::z()
        };
        Ok(Self {
            spec,
            flight,
            flyers,
            base,
            up,
        })
    }

    /// The store's table of results: one column per axis, then [`RESULT_COLUMNS`].
    pub fn table(&self) -> Table {
        Table {
            name: TABLE.into(),
            columns: self
                .spec
                .axes
                .iter()
                .map(|a| (a.name.clone(), ColumnType::Real))
                .chain(RESULT_COLUMNS.iter().map(|(n, t)| (n.to_string(), *t)))
                .collect(),
        }
    }

    /// Column names after `idx`.
    pub fn column_names(&self) -> Vec<String> {
        self.table().columns.into_iter().map(|c| c.0).collect()
    }

    fn flyer_of(&self, mass: f64, span: f64) -> usize {
        self.flyers
            .iter()
            .position(|(k, _)| *k == (mass.to_bits(), span.to_bits()))
            .expect("levels of the spec")
    }

    /// The setup of a point with axis values `values`.
    pub fn setup(&self, values: &[f64]) -> PointSetup {
        let mut params = self.base;
        let mut opts = RunOptions::of_flight(&self.flight);
        let (mut mass, mut span) = (1.0, 1.0); // the only flyer without flyer axes
        let (mut speed, mut climb, mut pitch, mut roll) = (None, None, None, None);
        for (a, &x) in self.spec.axes.iter().zip(values) {
            match a.key {
                AxisKey::Param(i) => params.values[i] = x,
                AxisKey::InitialSpeed => speed = Some(x),
                AxisKey::InitialClimb => climb = Some(x.to_radians()),
                AxisKey::InitialPitch => pitch = Some(x.to_radians()),
                AxisKey::InitialRoll => roll = Some(x.to_radians()),
                AxisKey::WindUniform(k) => opts.wind.uniform[k] = x,
                AxisKey::MassScale => mass = x,
                AxisKey::SpanScale => span = x,
            }
        }
        let flyer = self.flyer_of(mass, span);
        let mut start = self.flight.initial.clone();
        if speed.is_some() || climb.is_some() || pitch.is_some() || roll.is_some() {
            set_initial(&mut start, self.up, speed, climb, pitch, roll);
        }
        PointSetup {
            flyer,
            start,
            opts,
            params,
        }
    }

    /// Scores the points `indices` (one mixed batch) and returns their rows.
    pub fn score(
        &self,
        sampler: &Sampler<'_>,
        ev: &mut BatchEvaluator,
        indices: &[usize],
    ) -> Result<Vec<(i64, Vec<Value>)>, SweepError> {
        let values: Vec<Vec<f64>> = indices.iter().map(|&i| sampler.point(i)).collect();
        let setups: Vec<PointSetup> = values.iter().map(|v| self.setup(v)).collect();
        let f = &self.flight;
        let cands: Vec<Candidate<'_>> = setups
            .iter()
            .map(|s| {
                let flyer = &self.flyers[s.flyer].1;
                Candidate {
                    setup: BeatSetup {
                        flyer,
                        opts: &s.opts,
                        start: &s.start,
                        start_feathers: None,
                        prev: None,
                        t_start: s.start.t,
                        path: &f.path,
                        weights: &flyer.weights,
                    },
                    params: &s.params,
                }
            })
            .collect();
        let scores = ev.evaluate_mixed(&cands)?;
        Ok(indices
            .iter()
            .zip(values)
            .zip(&scores)
            .map(|((&i, v), s)| (i as i64, self.row(v, s)))
            .collect())
    }

    fn row(&self, values: Vec<f64>, s: &Score) -> Vec<Value> {
        let ok = s.is_ok();
        let real = |x: f64| {
            if ok && x.is_finite() {
                Value::Real(x)
            } else {
                Value::Null
            }
        };
        let status = match s.status {
            ScoreStatus::Ok => "ok",
            ScoreStatus::Diverged { .. } => "diverged",
            ScoreStatus::Invalid { .. } => "invalid",
        };
        let t = &s.terms;
        values
            .into_iter()
            .map(Value::Real)
            .chain([
                Value::Text(status.into()),
                real(s.energy),
                real(t.p),
                real(t.v),
                real(t.q),
                real(t.omega),
                real(t.u),
                real(t.b),
                real(s.end_trunk.vel.norm()),
                real(s.end_trunk.pos.dot(&self.up)),
                Value::Integer(s.steps as i64),
            ])
            .collect()
    }

    /// Builds the GPU kernels of every flyer of the sweep for batches of `n` points (nothing on
    /// the CPU), so that the build is not counted in the throughput; returns its wall time, s.
    pub fn prepare(&self, ev: &mut BatchEvaluator, n: usize) -> Result<f64, SweepError> {
        let clock = std::time::Instant::now();
        let opts = RunOptions::of_flight(&self.flight);
        for (_, flyer) in &self.flyers {
            let setup = BeatSetup {
                flyer,
                opts: &opts,
                start: &self.flight.initial,
                start_feathers: None,
                prev: None,
                t_start: self.flight.initial.t,
                path: &self.flight.path,
                weights: &flyer.weights,
            };
            ev.prepare(&setup, n)?;
        }
        Ok(clock.elapsed().as_secs_f64())
    }

    /// Meta entries of a new store (besides `format`).
    pub fn meta(&self, backend: &str, adapter: &str, shard: Shard) -> Vec<(String, String)> {
        [
            ("spec_sha256", self.spec.sha256()),
            ("spec", self.spec.text.clone()),
            ("spec_file", self.spec.file.display().to_string()),
            ("wingfarm_version", env!("CARGO_PKG_VERSION").to_string()),
            ("backend", backend.to_string()),
            ("adapter", adapter.to_string()),
            ("points", self.spec.total().to_string()),
            ("sampler", format!("{:?}", self.spec.sampler).to_lowercase()),
            ("shard", format!("{}/{}", shard.k, shard.n)),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect()
    }
}

/// Sets a free root's initial orientation (roll, pitch replaced, yaw kept: R = Rz·Ry·Rx) and
/// velocity (speed along the direction of motion, climb angle above the horizontal with the
/// heading kept; otherwise the world velocity kept), angles in radians.
fn set_initial(
    s: &mut State<f64>,
    up: Vector3<f64>,
    speed: Option<f64>,
    climb: Option<f64>,
    pitch: Option<f64>,
    roll: Option<f64>,
) {
    let q = &s.q;
    let rot = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[3], q[4], q[5], q[6]));
    let vel = rot * Vector3::new(s.v[3], s.v[4], s.v[5]);
    let (r0, p0, y0) = rot.euler_angles();
    let rot = UnitQuaternion::from_euler_angles(roll.unwrap_or(r0), pitch.unwrap_or(p0), y0);
    let mut dir = if vel.norm() > 1e-12 {
        vel.normalize()
    } else {
        rot * Vector3::x()
    };
    if let Some(gamma) = climb {
        let horizontal = dir - up * dir.dot(&up);
        let h = if horizontal.norm() > 1e-12 {
            horizontal.normalize()
        } else {
            let fwd = rot * Vector3::x();
            (fwd - up * fwd.dot(&up)).normalize()
        };
        dir = h * gamma.cos() + up * gamma.sin();
    }
    let vel = dir * speed.unwrap_or(vel.norm());
    let vb = rot.inverse() * vel;
    s.q[3..7].copy_from_slice(&[rot.w, rot.i, rot.j, rot.k]);
    s.v[3..6].copy_from_slice(vb.as_slice());
}

/// What a run did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RunSummary {
    /// Points of this shard written by this run.
    pub written: usize,
    /// Points of this shard already in the store before it.
    pub before: usize,
    /// Points of this shard.
    pub shard_total: usize,
    /// Simulation steps of the points written (bird-steps).
    pub steps: u64,
    /// Stopped by the interrupt flag at a batch boundary.
    pub interrupted: bool,
}

/// Runs the points of `shard` not yet in `store`, `batch` at a time, one transaction per
/// batch; `progress(done, total, points_per_s)` after each; stops at a batch boundary once
/// `stop` is raised.
pub fn run(
    sweep: &Sweep,
    store: &mut Store,
    ev: &mut BatchEvaluator,
    shard: Shard,
    batch: usize,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<RunSummary, SweepError> {
    let done: std::collections::HashSet<i64> = store.indices(TABLE)?.into_iter().collect();
    let mine: Vec<usize> = (0..sweep.spec.total())
        .filter(|&i| shard.contains(i))
        .collect();
    let todo: Vec<usize> = mine
        .iter()
        .copied()
        .filter(|&i| !done.contains(&(i as i64)))
        .collect();
    let mut summary = RunSummary {
        before: mine.len() - todo.len(),
        shard_total: mine.len(),
        ..Default::default()
    };
    let sampler = Sampler::new(&sweep.spec);
    let columns = sweep.column_names();
    progress(summary.before, mine.len());
    for chunk in todo.chunks(batch.max(1)) {
        if stop.load(Ordering::SeqCst) {
            summary.interrupted = true;
            break;
        }
        let rows = sweep.score(&sampler, ev, chunk)?;
        store.insert(TABLE, &columns, &rows)?;
        summary.steps += rows
            .iter()
            .map(|(_, r)| match r.last() {
                Some(Value::Integer(n)) => *n as u64,
                _ => 0,
            })
            .sum::<u64>();
        summary.written += rows.len();
        progress(summary.before + summary.written, mine.len());
    }
    Ok(summary)
}
