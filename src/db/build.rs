//! Building a database: each entry is one situation (point `i` of a scrambled Sobol' sequence
//! over the spec's box) with its wingbeat optimized as `fly` optimizes one
//! ([`optimize_wingbeat`]: population annealing, the best candidates verified on the f64
//! reference, the best verified one kept).
//!
//! **Entries are optimized together**, `wave` at a time: each entry's optimization runs on a
//! thread of its own whose [`Scorer`] hands its generation to this thread and waits; once every
//! entry of the wave has handed in its generation (or finished), the generations go to the farm
//! as one mixed batch ([`BatchEvaluator::evaluate_mixed`]) and the scores go back. A candidate
//! scores the same alone or in a mixed batch (bit for bit), so an entry's result does not depend
//! on the wave it is in or on the threads' timing.
//!
//! **Warm start**: an entry of wave w starts from the inverse-distance interpolation of the
//! `warm_start` nearest entries of waves before w (the controller's own prediction there), the
//! first wave from the scene's start guess. Entries of earlier waves are all finished before a
//! wave starts, so every entry is a pure function of (spec, seed, index) and a resumed build
//! gives the entries an uninterrupted one would have.
//!
//! **Situations**: the scene's first wingbeat, optimized and verified as `fly` does it (the
//! settling wingbeat, [`Settle`]), gives the wing joints and feathers at the next wingbeat's
//! branch time; each entry sets the trunk's attitude, velocity and rates to its state features
//! ([`set_state`]) and flies against the local path of its demands ([`local_path`]), with the
//! settling wingbeat blended in as the previous one. The settling wingbeat is stored in the
//! database (meta `settle`), so a resumed build and a leave-out study use the same one.

use std::panic::AssertUnwindSafe;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;

use nalgebra::Vector3;

use super::DbError;
use super::features::{
    Feature, Features, N_FEATURES, local_path, set_state, state_features, up_of,
};
use super::index::{Index, Interpolation};
use super::spec::DbSpec;
use super::table::{self, EntryRow};
use crate::aero::FeatherState;
use crate::farm::{BatchEvaluator, BeatSetup, Candidate, EvalError, Score};
use crate::flight::{FlightError, PHYSICS_VERSION, RunOptions, default_params};
use crate::objective::{Path, TrunkState};
use crate::reference::State;
use crate::scene::{Flight, SynthSettings, load_flight};
use crate::store::{Store, sha256_hex};
use crate::synth::verify::verify_options;
use crate::synth::{
    BeatResult, BeatStart, Optimization, SavedState, Scorer, SynthError, optimize_wingbeat,
};
use crate::wingbeat::WingbeatParams;

/// Wingbeats of travel of an entry's local path (the wingbeat, its merging path and margin).
const PATH_WINGBEATS: usize = 4;

/// The settling wingbeat: the scene's first wingbeat optimized and verified (see the module docs).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Settle {
    pub params: WingbeatParams,
    /// Its verified state at the branch time (where the next wingbeat's evaluation starts).
    pub branch: SavedState,
    /// The next wingbeat's start t_i, s.
    pub t_start: f64,
}

/// Where the settling wingbeat comes from.
pub enum SettleFrom<'a> {
    /// Optimize it on this evaluator (a new database).
    Optimize(&'a mut BatchEvaluator),
    /// As stored in the database.
    Stored(Box<Settle>),
}

/// A loaded database spec: its flight scene, settings and the settled start every entry shares.
pub struct Builder {
    pub spec: DbSpec,
    pub flight: Flight,
    /// The scene's `[optimize]` with the spec's overrides and seed.
    pub settings: SynthSettings,
    /// The entries' optimization: the scene's dt, integrator and wind, or the `screen` scheme.
    pub opts: RunOptions,
    /// The verification's (RK4 at the scene's dt / substeps).
    pub verify: RunOptions,
    /// The settling wingbeat: every entry's previous one, and the first wave's start guess.
    pub settle: Settle,
    /// Its branch state restored.
    settled: (State<f64>, Option<FeatherState<f64>>),
    /// The settled state's features (the values of the features the spec does not vary).
    pub settled_features: Features,
    /// The box: each varied feature's absolute [lo, hi] (the spec's offsets added to the
    /// settled state's value for state features).
    pub ranges: Vec<(Feature, f64, f64)>,
    /// The settling wingbeat's period, s.
    pub period: f64,
    up: Vector3<f64>,
    com: Vector3<f64>,
}

/// One entry's own setup (what its [`BeatSetup`] borrows).
pub struct Situation {
    pub features: Features,
    pub state: State<f64>,
    pub feathers: Option<FeatherState<f64>>,
    /// The previous wingbeat (blended into this one's start) and this one's t_i, s.
    pub prev: WingbeatParams,
    pub t_start: f64,
    pub path: Path,
    /// The visited start it was made from ([`Builder::situation_at`]), stored with the entry.
    pub visited: Option<Box<BeatStart>>,
}

impl Builder {
    /// Loads the spec's flight scene and gets the settling wingbeat.
    pub fn new(spec: DbSpec, seed: Option<u64>, from: SettleFrom<'_>) -> Result<Self, DbError> {
        let flight = load_flight(&spec.scene).map_err(|e| DbError::Input(e.to_string()))?;
        let model = &flight.flyer.model;
        if !matches!(
            model.bodies.first().map(|b| &b.joint.kind),
            Some(crate::model::JointKind::Free)
        ) {
            return Err(DbError::Input(format!(
                "{}: {}'s root is not free: a database indexes free flight",
                spec.file.display(),
                model.name
            )));
        }
        let Some(config) = flight.flyer.wingbeat.as_ref() else {
            return Err(DbError::Input(format!(
                "{}: {} has no [wingbeat]: a database holds wingbeats",
                spec.file.display(),
                model.name
            )));
        };
        let mut settings = flight.optimize.clone();
        settings.seed = seed.unwrap_or(spec.seed);
        // The settling wingbeat is optimized as `fly` optimizes the scene's first one.
        let scene_settings = settings.clone();
        if let Some(n) = spec.population {
            settings.population.population = n;
        }
        if let Some(n) = spec.budget {
            settings.population.max_evaluations = n;
        }
        if spec.screen.is_some() {
            settings.screen = spec.screen;
        }
        settings.validate().map_err(|(key, message)| {
            DbError::Input(format!(
                "{}: optimize.{key}: {message}",
                spec.file.display()
            ))
        })?;
        let own = RunOptions::of_flight(&flight);
        // Winners are verified at the scene's own scheme, whatever scheme screened them.
        let verify = verify_options(&own, settings.verify.substeps);
        let screened = |s: &SynthSettings| match s.screen {
            Some(scheme) => own.clone().with_scheme(scheme),
            None => own.clone(),
        };
        let opts = screened(&settings);
        let settle = match from {
            SettleFrom::Stored(s) => *s,
            SettleFrom::Optimize(ev) => {
                let guess = flight
                    .params
                    .unwrap_or_else(|| default_params(&flight.flyer));
                let settle_opts = screened(&scene_settings);
                let first = BeatSetup::first_of_flight(&flight, &settle_opts);
                let run = Optimization {
                    settings: &scene_settings,
                    verify: &verify,
                    // Seeds apart from every entry's (entries use their index).
                    index: usize::MAX,
                };
                let optimizer = scene_settings.optimizer();
                let mut attempt = |obj: &mut dyn crate::optimize::BatchObjective,
                                   x0: &[f64],
                                   seed| {
                    crate::optimize::run_carried(obj, x0, &optimizer, None, seed, None, &mut |_| {})
                };
                match optimize_wingbeat(ev, &first, &run, &guess, &mut attempt)? {
                    BeatResult::Accepted(a) => Settle {
                        params: a.winner.params,
                        branch: a.winner.resim.branch.clone(),
                        t_start: a.winner.resim.outcome.t1,
                    },
                    _ => {
                        return Err(DbError::Input(format!(
                            "{}: the settling wingbeat (the scene's first, optimized) diverged",
                            spec.file.display()
                        )));
                    }
                }
            }
        };
        let period = config.duration(settle.params[crate::wingbeat::params::DURATION]);
        let settled = (settle.branch.state(), settle.branch.feather_state());
        let up = up_of(&model.gravity);
        let com = crate::reference::Mechanism::<f64>::new(model).bodies[0].com;
        let trunk = TrunkState::from_root(&settled.0.q, &settled.0.v, &com);
        let settled_features = state_features(&settled.0, &trunk, &up);
        // State features' ranges are offsets from the settled state unless the spec says
        // `about = "zero"`; demands' are absolute.
        let ranges = spec
            .ranges
            .iter()
            .map(|&(f, lo, hi)| {
                let at = if f.is_demand() || spec.absolute.contains(&f) {
                    0.0
                } else {
                    settled_features[f.index()]
                };
                (f, at + lo, at + hi)
            })
            .collect::<Vec<_>>();
        if let Some((_, lo, _)) = ranges.iter().find(|r| r.0 == Feature::Speed && r.1 <= 0.0) {
            return Err(DbError::Input(format!(
                "{}: speed range reaches {lo:.2} m/s (the settled {:.2} m/s plus the offset): keep it above 0",
                spec.file.display(),
                settled_features[Feature::Speed.index()]
            )));
        }
        Ok(Self {
            ranges,
            spec,
            flight,
            settings,
            opts,
            verify,
            settle,
            settled,
            settled_features,
            period,
            up,
            com,
        })
    }

    /// The builder of an existing database (its stored spec, seed and settling wingbeat). The
    /// stored spec's `scene` is resolved from the first of [`spec_anchors`] where it is found, so
    /// the database works from any folder.
    pub fn of_database(db: &super::Database) -> Result<Self, DbError> {
        let anchors = spec_anchors(db);
        if anchors.is_empty() {
            return Err(DbError::Input(format!(
                "{}: meta `spec_file` is missing",
                db.path.display()
            )));
        }
        let spec = anchors
            .iter()
            .find_map(|a| DbSpec::parse(db.meta("spec"), a).ok())
            .ok_or_else(|| {
                // The first anchor's error names the scene and the line of the spec.
                let first = DbSpec::parse(db.meta("spec"), &anchors[0])
                    .err()
                    .map_or_else(String::new, |e| e.to_string());
                let tried: Vec<String> = anchors.iter().map(|a| a.display().to_string()).collect();
                DbError::Input(format!(
                    "{}: its spec's scene is not found from the spec at any of {} ({first})",
                    db.path.display(),
                    tried.join(", ")
                ))
            })?;
        let seed: u64 = db.meta("seed").parse().map_err(|_| {
            DbError::Input(format!("{}: meta `seed` is malformed", db.path.display()))
        })?;
        let settle = serde_json::from_str(db.meta("settle")).map_err(|_| {
            DbError::Input(format!("{}: meta `settle` is malformed", db.path.display()))
        })?;
        Self::new(spec, Some(seed), SettleFrom::Stored(Box::new(settle)))
    }

    /// The features of entry `i`: the spec's ranges at point i of the scrambled Sobol' sequence,
    /// the others the settled state's (state features) or 0 (demands).
    pub fn features(&self, i: usize) -> Features {
        let mut f = self.settled_features;
        for k in 7..N_FEATURES {
            f[k] = 0.0;
        }
        let seed = (super::splitmix64(self.settings.seed) >> 32) as u32;
        for (d, (feature, lo, hi)) in self.ranges.iter().enumerate() {
            let u = sobol_burley::sample(i as u32, d as u32, seed) as f64;
            f[feature.index()] = lo + (hi - lo) * u;
        }
        f
    }

    /// The start state and local path of a situation with features `f`: the settled state with
    /// the trunk's features set, after the settling wingbeat.
    pub fn situation(&self, f: &Features) -> Result<Situation, DbError> {
        let mut state = self.settled.0.clone();
        set_state(&mut state, f, &self.up, &self.com);
        let path = self.local_path(&state, f)?;
        Ok(Situation {
            features: *f,
            state,
            feathers: self.settled.1.clone(),
            prev: self.settle.params,
            t_start: self.settle.t_start,
            path,
            visited: None,
        })
    }

    /// The situation of a visited `start` (a wingbeat start of a controller flight, with
    /// features `f`): its whole state — wings, feathers, previous wingbeat, t_i — against the
    /// local path of its demands.
    pub fn situation_at(&self, f: &Features, start: &BeatStart) -> Result<Situation, DbError> {
        let state = start.state.state();
        let path = self.local_path(&state, f)?;
        Ok(Situation {
            features: *f,
            feathers: start.state.feather_state(),
            prev: start.prev.unwrap_or(self.settle.params),
            t_start: start.t_start,
            path,
            state,
            visited: Some(Box::new(start.clone())),
        })
    }

    /// The situation of a stored entry: at its start if it has one, else from its features.
    pub fn situation_of(&self, row: &EntryRow) -> Result<Situation, DbError> {
        match &row.start {
            Some(start) => self.situation_at(&row.features, start),
            None => self.situation(&row.features),
        }
    }

    /// The local path of demands `f` from the trunk of `state`.
    fn local_path(&self, state: &State<f64>, f: &Features) -> Result<Path, DbError> {
        let trunk = TrunkState::from_root(&state.q, &state.v, &self.com);
        let travel = f[Feature::Speed.index()] * self.period;
        local_path(&trunk, f, &self.up, travel, PATH_WINGBEATS)
            .map_err(|e| DbError::Input(format!("{}: local path: {e}", self.spec.file.display())))
    }

    /// The farm's setup of a situation.
    pub fn setup<'a>(&'a self, s: &'a Situation) -> BeatSetup<'a> {
        BeatSetup {
            flyer: &self.flight.flyer,
            opts: &self.opts,
            start: &s.state,
            start_feathers: s.feathers.as_ref(),
            prev: Some(&s.prev),
            t_start: s.t_start,
            path: &s.path,
            weights: &self.flight.flyer.weights,
        }
    }

    /// Where the optimization of an entry with features `f` starts, and the entries it is
    /// interpolated from (space-separated): the IDW interpolation of the `warm_start` nearest
    /// entries of `index`, or the settling wingbeat without an index or with `warm_start = 0`.
    pub fn start_guess(&self, index: Option<&Index>, f: &Features) -> (WingbeatParams, String) {
        match index {
            Some(ix) if self.spec.warm_start > 0 => {
                let p = ix.interpolate(f, self.spec.warm_start, Interpolation::Idw);
                let from = p.neighbours.iter().map(|n| n.entry.to_string());
                (p.params, from.collect::<Vec<_>>().join(" "))
            }
            _ => (self.settle.params, String::new()),
        }
    }

    /// The optimizer's settings as stored in meta `optimizer` (a resumed build must run the same).
    pub fn optimizer_meta(&self) -> String {
        serde_json::to_string(&self.settings).expect("serializable settings")
    }

    /// Meta entries of a new database (besides `format`).
    pub fn meta(&self, backend: &str, adapter: &str) -> Result<Vec<(String, String)>, DbError> {
        let bird = std::fs::read(&self.flight.bird_file)
            .map_err(|e| DbError::Input(format!("{}: {e}", self.flight.bird_file.display())))?;
        let ranges: Vec<serde_json::Value> = self
            .ranges
            .iter()
            .map(|(f, lo, hi)| {
                serde_json::json!({ "name": f.name(), "unit": f.unit(), "range": [lo, hi] })
            })
            .collect();
        Ok([
            ("spec_sha256", self.spec.sha256()),
            ("spec", self.spec.text.clone()),
            ("spec_file", self.spec.file.display().to_string()),
            (
                "spec_file_abs",
                absolute(&self.spec.file).display().to_string(),
            ),
            ("scene", self.flight.file.display().to_string()),
            ("bird", self.flight.flyer.model.name.clone()),
            ("bird_sha256", sha256_hex(&bird)),
            ("dt", self.flight.dt.to_string()),
            ("seed", self.settings.seed.to_string()),
            ("wingfarm_version", env!("CARGO_PKG_VERSION").to_string()),
            ("physics_version", PHYSICS_VERSION.to_string()),
            ("backend", backend.to_string()),
            ("adapter", adapter.to_string()),
            ("features", serde_json::Value::from(ranges).to_string()),
            (
                "settled_features",
                serde_json::to_string(&self.settled_features.to_vec()).expect("finite"),
            ),
            ("period_s", self.period.to_string()),
            ("lookahead", self.spec.lookahead.to_string()),
            (
                "settle",
                serde_json::to_string(&self.settle).expect("finite"),
            ),
            ("optimizer", self.optimizer_meta()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect())
    }
}

/// A message from an entry's thread.
enum Msg {
    /// One generation of entry `entry` to score; the scores go back on `reply`.
    Score {
        entry: usize,
        params: Vec<WingbeatParams>,
        reply: mpsc::Sender<Result<Vec<Score>, EvalError>>,
    },
    /// Entry `entry` is finished.
    Done {
        entry: usize,
        result: Result<BeatResult, SynthError>,
        wall_s: f64,
    },
}

/// Where a database's stored spec may have been read from, in the order they are tried: its
/// absolute path at build time (meta `spec_file_abs`; absent in databases built before it was
/// kept), the path as given to `db build` (meta `spec_file`, relative to the folder it was run
/// from), and a spec of that name beside the database (as the bundled ones are shipped). Only the
/// folder matters: it anchors the spec's `scene`; the spec's text is the stored one.
fn spec_anchors(db: &super::Database) -> Vec<std::path::PathBuf> {
    let given = std::path::PathBuf::from(db.meta("spec_file"));
    let beside = given.file_name().map(|name| {
        db.path
            .parent()
            .unwrap_or(std::path::Path::new(""))
            .join(name)
    });
    let abs = std::path::PathBuf::from(db.meta("spec_file_abs"));
    let mut anchors: Vec<std::path::PathBuf> = Vec::new();
    for a in [Some(abs), Some(given), beside].into_iter().flatten() {
        if !a.as_os_str().is_empty() && !anchors.contains(&a) {
            anchors.push(a);
        }
    }
    anchors
}

/// `path` made absolute against the current folder (canonical where it exists).
fn absolute(path: &std::path::Path) -> std::path::PathBuf {
    std::fs::canonicalize(path)
        .or_else(|_| std::path::absolute(path))
        .unwrap_or_else(|_| path.to_path_buf())
}

/// An entry's [`Scorer`]: its generations are scored in the wave's mixed batches, in its own
/// setup (the one its optimization was given).
struct Share {
    entry: usize,
    tx: mpsc::Sender<Msg>,
}

impl Scorer for Share {
    fn score(
        &mut self,
        _setup: &BeatSetup<'_>,
        params: &[WingbeatParams],
    ) -> Result<Vec<Score>, EvalError> {
        let (reply, rx) = mpsc::channel();
        let lost = || EvalError::Flight(FlightError::Invalid("the database build stopped".into()));
        self.tx
            .send(Msg::Score {
                entry: self.entry,
                params: params.to_vec(),
                reply,
            })
            .map_err(|_| lost())?;
        rx.recv().map_err(|_| lost())?
    }
}

/// How a build went.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BuildSummary {
    /// Entries written by this run, and those already in the database before it.
    pub written: usize,
    pub before: usize,
    /// Entries whose every candidate diverged (written, with no wingbeat).
    pub diverged: usize,
    /// Candidates scored by the farm, mixed batches sent, and the largest one.
    pub evaluations: u64,
    pub batches: u64,
    pub largest_batch: usize,
    /// Wall time in the farm, in verification and waiting (the rest), s.
    pub farm_s: f64,
    pub stopped: bool,
}

/// Progress after each mixed batch: entries done (of `total`), candidates in the batch.
pub struct Progress {
    pub done: usize,
    pub total: usize,
    pub batch: usize,
}

/// Builds entries 0..`entries` of `builder` into `store` (those not there yet), `wave` at a time
/// (see the module docs); stops at the next generation once `stop` is raised (the unfinished
/// entries of the wave are lost, the finished ones are kept).
pub fn build(
    builder: &Builder,
    store: &mut Store,
    ev: &mut BatchEvaluator,
    entries: usize,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(&Progress),
) -> Result<BuildSummary, DbError> {
    let mut finished: Vec<EntryRow> = table::read_rows(store)?;
    let done: std::collections::HashSet<usize> = finished.iter().map(|r| r.idx).collect();
    let mut summary = BuildSummary {
        before: done.iter().filter(|&&i| i < entries).count(),
        ..Default::default()
    };
    let wave = builder.spec.wave;
    for first in (0..entries).step_by(wave) {
        if stop.load(Ordering::SeqCst) {
            summary.stopped = true;
            break;
        }
        let todo: Vec<usize> = (first..(first + wave).min(entries))
            .filter(|i| !done.contains(i))
            .collect();
        if todo.is_empty() {
            continue;
        }
        let earlier: Vec<&EntryRow> = finished
            .iter()
            .filter(|r| r.idx < first && r.params.is_some())
            .collect();
        let index = (builder.spec.warm_start > 0 && !earlier.is_empty()).then(|| {
            Index::new(
                super::index::Normalizer::new(&builder.ranges),
                earlier
                    .iter()
                    .map(|r| (r.idx, r.features, r.params.expect("filtered")))
                    .collect(),
            )
        });
        let situations: Vec<Situation> = todo
            .iter()
            .map(|&i| builder.situation(&builder.features(i)))
            .collect::<Result<_, _>>()?;
        let guesses: Vec<(WingbeatParams, String)> = situations
            .iter()
            .map(|s| builder.start_guess(index.as_ref(), &s.features))
            .collect();
        let mut done_now = summary.before + summary.written;
        let rows = run_wave(
            builder,
            ev,
            &todo,
            &situations,
            &guesses,
            stop,
            &mut summary,
            &mut |rows: &[EntryRow], batch: usize| {
                table::insert(store, rows)?;
                done_now += rows.len();
                progress(&Progress {
                    done: done_now,
                    total: entries,
                    batch,
                });
                Ok(())
            },
        )?;
        finished.extend(rows);
        if summary.stopped {
            break;
        }
    }
    Ok(summary)
}

/// Stores the entries finished since the previous mixed batch (and sees that batch's size).
pub(super) type Commit<'c> = dyn FnMut(&[EntryRow], usize) -> Result<(), DbError> + 'c;

/// Optimizes the entries `todo` (with their situations and start guesses) together; after each
/// mixed batch, `commit` gets the entries finished since the previous one (and the batch size).
/// Returns every finished entry of the wave.
#[allow(clippy::too_many_arguments)]
pub(super) fn run_wave(
    builder: &Builder,
    ev: &mut BatchEvaluator,
    todo: &[usize],
    situations: &[Situation],
    guesses: &[(WingbeatParams, String)],
    stop: &AtomicBool,
    summary: &mut BuildSummary,
    commit: &mut Commit<'_>,
) -> Result<Vec<EntryRow>, DbError> {
    let setups: Vec<BeatSetup<'_>> = situations.iter().map(|s| builder.setup(s)).collect();
    let mut rows = Vec::new();
    let mut failure: Option<DbError> = None;
    std::thread::scope(|scope| {
        let (tx, rx) = mpsc::channel::<Msg>();
        for (k, &idx) in todo.iter().enumerate() {
            let tx = tx.clone();
            let setup = setups[k];
            let guess = guesses[k].0;
            let run = Optimization {
                settings: &builder.settings,
                verify: &builder.verify,
                index: idx,
            };
            let optimizer = builder.settings.optimizer();
            scope.spawn(move || {
                let clock = std::time::Instant::now();
                let mut share = Share {
                    entry: k,
                    tx: tx.clone(),
                };
                let mut attempt =
                    |obj: &mut dyn crate::optimize::BatchObjective, x0: &[f64], seed| {
                        crate::optimize::run_carried(
                            obj,
                            x0,
                            &optimizer,
                            None,
                            seed,
                            Some(stop),
                            &mut |_| {},
                        )
                    };
                let result = std::panic::catch_unwind(AssertUnwindSafe(|| {
                    optimize_wingbeat(&mut share, &setup, &run, &guess, &mut attempt)
                }))
                .unwrap_or_else(|_| {
                    Err(SynthError::Output(format!(
                        "entry {idx}: its optimization panicked"
                    )))
                });
                let _ = tx.send(Msg::Done {
                    entry: k,
                    result,
                    wall_s: clock.elapsed().as_secs_f64(),
                });
            });
        }
        drop(tx);
        // Every active entry sends one message per round: a generation to score, or Done.
        let mut active = todo.len();
        while active > 0 {
            let mut batch: Vec<(usize, Vec<WingbeatParams>, mpsc::Sender<_>)> = Vec::new();
            let mut ended: Vec<EntryRow> = Vec::new();
            while batch.len() < active {
                let Ok(msg) = rx.recv() else {
                    // Every thread is gone: cannot happen while `active` > 0 (each sends Done).
                    active = 0;
                    break;
                };
                match msg {
                    Msg::Score {
                        entry,
                        params,
                        reply,
                    } => batch.push((entry, params, reply)),
                    Msg::Done {
                        entry,
                        result,
                        wall_s,
                    } => {
                        active -= 1;
                        match result {
                            Ok(BeatResult::Interrupted) => summary.stopped = true,
                            Ok(r) => {
                                let mut row = EntryRow::of(
                                    todo[entry],
                                    &situations[entry].features,
                                    &guesses[entry].1,
                                    &r,
                                    wall_s,
                                );
                                row.start = situations[entry].visited.clone();
                                if row.params.is_none() {
                                    summary.diverged += 1;
                                }
                                ended.push(row);
                            }
                            Err(e) => {
                                failure.get_or_insert(DbError::Synth(e));
                            }
                        }
                    }
                }
            }
            let size: usize = batch.iter().map(|b| b.1.len()).sum();
            if !batch.is_empty() {
                let cands: Vec<Candidate<'_>> = batch
                    .iter()
                    .flat_map(|(entry, params, _)| {
                        params.iter().map(|p| Candidate {
                            setup: setups[*entry],
                            params: p,
                        })
                    })
                    .collect();
                let clock = std::time::Instant::now();
                let scored = ev.evaluate_mixed(&cands);
                summary.farm_s += clock.elapsed().as_secs_f64();
                summary.evaluations += size as u64;
                summary.batches += 1;
                summary.largest_batch = summary.largest_batch.max(size);
                match scored {
                    Ok(scores) => {
                        let mut scores = scores.into_iter();
                        for (_, params, reply) in batch {
                            let mine: Vec<Score> = scores.by_ref().take(params.len()).collect();
                            let _ = reply.send(Ok(mine));
                        }
                    }
                    Err(e) => {
                        let message = e.to_string();
                        for (_, _, reply) in batch {
                            let _ = reply.send(Err(EvalError::Flight(FlightError::Invalid(
                                message.clone(),
                            ))));
                        }
                        failure.get_or_insert(DbError::Eval(e));
                    }
                }
            }
            summary.written += ended.len();
            if failure.is_none()
                && let Err(e) = commit(&ended, size)
            {
                failure = Some(e);
                // Stop the others at their next generation; their work is lost, not stored.
                stop.store(true, Ordering::SeqCst);
            }
            rows.extend(ended);
        }
    });
    match failure {
        Some(e) => Err(e),
        None => Ok(rows),
    }
}
