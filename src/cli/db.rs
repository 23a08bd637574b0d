//! `wingfarm db build|info|query` (src/db/): build a wingbeat database from a spec, describe one,
//! and ask one for the interpolated wingbeat of a situation.
//!
//! Exit status: 0 done; 2 for an invalid spec, scene, state file or command line, an existing
//! `--out` without `--resume`, a foreign, empty or other-physics database; 1 for anything else;
//! 130 when interrupted (Ctrl-C: the finished entries are kept, `--resume` goes on).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::json;
use wingfarm::db::build::SettleFrom;
use wingfarm::db::{
    Builder, Database, DbError, DbSpec, FORMAT, Feature, Features, Interpolation, N_FEATURES,
};
use wingfarm::farm::BackendChoice;
use wingfarm::scene::LocatedToml;
use wingfarm::store::{Store, StoreError};
use wingfarm::wingbeat::WingbeatParams;

use super::synth_args::interrupt_flag_for;
use super::{CliError, emit};

#[derive(clap::Subcommand, Debug)]
pub enum Action {
    /// Build a wingbeat database: each entry a situation (state and demand) with its optimized, f64-verified wingbeat; entries optimized together, one mixed batch per generation.
    Build(BuildArgs),
    /// Describe a database: bird, entries, features and ranges, build time, evaluations.
    Info {
        db: PathBuf,
        #[arg(long)]
        json: bool,
    },
    /// Leave-out validation: every N-th entry held out of the tree, interpolated from the rest and simulated on the f64 reference; its E against the entry's own.
    Holdout {
        db: PathBuf,
        /// Hold out the entries with index ≡ 0 (mod N).
        #[arg(long, default_value_t = 10)]
        every: usize,
        #[command(flatten)]
        interp: InterpArgs,
        #[arg(long)]
        json: bool,
    },
    /// Grow a database along flights: fly each with its controller, optimize new entries in the situations its wingbeats start in (those farther than --spacing from every entry), and repeat for --rounds.
    Grow(GrowArgs),
    /// Add every entry's mirror image through the bird's plane of symmetry (wings swapped, roll, roll and yaw rate and the demanded turn negated), each simulated on the f64 reference in its mirrored situation: twice the entries without optimizing.
    Mirror {
        /// The database to mirror (in place, unless --out).
        db: PathBuf,
        /// Mirror a copy of DB written here (refused if it exists) and leave DB as it is.
        #[arg(long)]
        out: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
    /// The interpolated wingbeat of one situation (STATE.toml: feature = value) and the neighbours used.
    Query {
        db: PathBuf,
        #[arg(long, value_name = "STATE.toml")]
        state: PathBuf,
        #[command(flatten)]
        interp: InterpArgs,
        #[arg(long)]
        json: bool,
    },
}

/// How the controller interpolates (shared with `fly --controller`).
#[derive(clap::Args, Debug, Clone)]
pub struct InterpArgs {
    /// Neighbours per query.
    #[arg(long, default_value_t = 4)]
    pub k: usize,
    /// nearest (k = 1), idw (inverse-distance weights) or lwr (locally weighted linear regression).
    #[arg(long, value_enum, default_value = "idw")]
    pub interpolation: Interpolation,
    /// Use only the database's first N entries (what a build of N entries holds).
    #[arg(long = "db-entries", value_name = "N")]
    pub db_entries: Option<usize>,
}

impl InterpArgs {
    /// The database at `path` with the entries these arguments keep.
    pub fn open(&self, path: &Path) -> Result<Database, CliError> {
        Database::open_prefix(path, self.db_entries).map_err(db_error)
    }

    pub fn check(&self) -> Result<(), CliError> {
        if self.db_entries == Some(0) {
            return Err(CliError::Input("--db-entries must be at least 1".into()));
        }
        check_k(self.k)
    }
}

#[derive(clap::Args, Debug)]
pub struct BuildArgs {
    /// Database spec (TOML, docs/database.md).
    pub spec: PathBuf,
    /// The database (SQLite); refused if it exists, unless --resume.
    #[arg(long)]
    pub out: PathBuf,
    /// Entries to build (default: the spec's `entries`); a resumed build may ask for more.
    #[arg(long)]
    pub entries: Option<usize>,
    /// Evaluations per entry (the spec's `budget`, else the scene's).
    #[arg(long, value_name = "EVALS")]
    pub budget: Option<usize>,
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: BackendChoice,
    /// GPU adapter (index or part of the name, see `wingfarm adapters`).
    #[arg(long)]
    pub adapter: Option<String>,
    /// Seed of the situations and optimizations (default: the spec's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Continue the build in --out (same spec, seed and budget).
    #[arg(long)]
    pub resume: bool,
}

#[derive(clap::Args, Debug)]
pub struct GrowArgs {
    /// The database to grow (in place, unless --out).
    pub db: PathBuf,
    /// A training flight scene of the database's bird (repeatable).
    #[arg(long = "flight", value_name = "FLIGHT.toml", required = true)]
    pub flights: Vec<PathBuf>,
    /// Grow a copy of DB written here (refused if it exists) and leave DB as it is.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Rounds of flying and optimizing.
    #[arg(long, default_value_t = 5)]
    pub rounds: usize,
    /// New situations per flight and round, at most (the first ones along the flight).
    #[arg(long, default_value_t = 8)]
    pub per_flight: usize,
    /// The smallest distance (normalised features) of a new situation to any entry.
    #[arg(long, default_value_t = 0.1)]
    pub spacing: f64,
    /// Wingbeats per training flight, at most (≥ 1).
    #[arg(long, value_parser = super::values::at_least_one)]
    pub max_wingbeats: Option<usize>,
    /// Evaluations per new entry (default: the database's spec's budget).
    #[arg(long, value_name = "EVALS")]
    pub budget: Option<usize>,
    /// A new entry's situation: the visited start itself, or its features set on the settled state as a built entry's.
    #[arg(long, value_enum, default_value = "starts")]
    pub situations: wingfarm::db::grow::Situations,
    /// The controller's neighbours per query.
    #[arg(long, default_value_t = 4)]
    pub k: usize,
    #[arg(long, value_enum, default_value = "idw")]
    pub interpolation: Interpolation,
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: BackendChoice,
    /// GPU adapter (index or part of the name, see `wingfarm adapters`).
    #[arg(long)]
    pub adapter: Option<String>,
}

/// Refuses k = 0 (`fly --controller`, `db query|holdout|grow`).
fn check_k(k: usize) -> Result<(), CliError> {
    if k == 0 {
        return Err(CliError::Input(
            "--k 0: the controller needs at least one neighbour".into(),
        ));
    }
    Ok(())
}

pub fn db_error(e: DbError) -> CliError {
    match e {
        DbError::Input(m) => CliError::Input(m),
        DbError::Store(s) => match s {
            StoreError::Exists(_)
            | StoreError::Foreign { .. }
            | StoreError::Sql { .. }
            | StoreError::Io { .. } => CliError::Input(s.to_string()),
        },
        e => CliError::Other(e.into()),
    }
}

pub fn run(action: &Action) -> Result<(), CliError> {
    match action {
        Action::Build(a) => build(a),
        Action::Info { db, json } => info(db, *json),
        Action::Grow(a) => grow(a),
        Action::Mirror { db, out, json } => mirror(db, out.as_deref(), *json),
        Action::Query {
            db,
            state,
            interp,
            json,
        } => query(db, state, interp, *json),
        Action::Holdout {
            db,
            every,
            interp,
            json,
        } => holdout(db, *every, interp, *json),
    }
}

fn build(args: &BuildArgs) -> Result<(), CliError> {
    let mut spec = DbSpec::load(&args.spec)?;
    if let Some(n) = args.budget {
        if n == 0 {
            return Err(CliError::Input("--budget must be at least 1".into()));
        }
        spec.budget = Some(n);
    }
    let entries = args.entries.unwrap_or(spec.entries);
    if entries == 0 {
        return Err(CliError::Input("--entries must be at least 1".into()));
    }
    let seed = args.seed.unwrap_or(spec.seed);
    let budget_text = spec.budget.map_or("scene".to_string(), |b| b.to_string());
    let existing = if args.resume {
        let store = Store::open(&args.out, FORMAT, true).map_err(|e| db_error(e.into()))?;
        for (key, want) in [
            ("spec_sha256", spec.sha256()),
            ("seed", seed.to_string()),
            ("budget", budget_text.clone()),
        ] {
            let have = store.meta(key).map_err(|e| db_error(e.into()))?;
            if have.as_deref() != Some(want.as_str()) {
                return Err(CliError::Input(format!(
                    "{}: built with another {key} ({}) than this run's ({want}): refused",
                    args.out.display(),
                    have.unwrap_or_default()
                )));
            }
        }
        Some(store)
    } else {
        if args.out.exists() {
            return Err(db_error(StoreError::Exists(args.out.clone()).into()));
        }
        None
    };
    let clock = Instant::now();
    let mut ev = super::synth_args::evaluator_for(args.backend, args.adapter.as_deref())?;
    let from = match &existing {
        Some(store) => {
            let text = store
                .meta("settle")
                .map_err(|e| db_error(e.into()))?
                .unwrap_or_default();
            SettleFrom::Stored(serde_json::from_str(&text).map_err(|_| {
                CliError::Input(format!(
                    "{}: meta `settle` is malformed",
                    args.out.display()
                ))
            })?)
        }
        None => {
            eprintln!("optimizing the settling wingbeat (the scene's first)");
            SettleFrom::Optimize(&mut ev)
        }
    };
    let builder = Builder::new(spec, Some(seed), from).map_err(db_error)?;
    if let Some(store) = &existing {
        let have = store.meta("optimizer").map_err(|e| db_error(e.into()))?;
        if have.as_deref() != Some(builder.optimizer_meta().as_str()) {
            return Err(CliError::Input(format!(
                "{}: built with other optimizer settings (meta `optimizer`; none: built before \
                 they were recorded) than this wingfarm's: its entries would not be those of one \
                 build; build a new database",
                args.out.display()
            )));
        }
    }
    let backend = ev.describe();
    let adapter = ev.adapter_name().to_string();
    let mut store = match existing {
        Some(s) => s,
        None => {
            let mut meta = builder.meta(&backend, &adapter).map_err(db_error)?;
            meta.push(("budget".into(), budget_text));
            Store::create(&args.out, FORMAT, &meta, &[wingfarm::db::table::layout()])
                .map_err(|e| db_error(e.into()))?
        }
    };
    let set = |store: &mut Store, k: &str, v: String| {
        store.set_meta(k, &v).map_err(|e| db_error(e.into()))
    };
    let stored = |store: &Store, key: &str| -> f64 {
        store
            .meta(key)
            .ok()
            .flatten()
            .and_then(|v| v.parse().ok())
            .unwrap_or(0.0)
    };
    let (prior, prior_farm) = (stored(&store, "build_s"), stored(&store, "farm_s"));
    let old_entries: usize = store
        .meta("entries")
        .ok()
        .flatten()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    set(&mut store, "entries", entries.max(old_entries).to_string())?;
    eprintln!(
        "building {} ({} entries, wave {}, {} evaluations each, warm start from {} neighbours) on {backend}",
        args.out.display(),
        entries,
        builder.spec.wave,
        builder.settings.population.max_evaluations,
        builder.spec.warm_start
    );
    let stop =
        interrupt_flag_for("the current generation (unfinished entries of the wave are lost)");
    let terminal = std::io::stderr().is_terminal();
    let started = Instant::now();
    let mut last_print = Instant::now();
    let mut progress = |p: &wingfarm::db::build::Progress| {
        if terminal || last_print.elapsed().as_secs_f64() > 10.0 || p.done == p.total {
            last_print = Instant::now();
            eprint!(
                "{}db build: {}/{} entries, last batch {} candidates, {:.0} s{}",
                if terminal { "\r" } else { "" },
                p.done,
                p.total,
                p.batch,
                started.elapsed().as_secs_f64(),
                if terminal { "   " } else { "\n" }
            );
        }
    };
    let summary = wingfarm::db::build(&builder, &mut store, &mut ev, entries, stop, &mut progress);
    if terminal {
        eprintln!();
    }
    let wall = clock.elapsed().as_secs_f64();
    set(&mut store, "build_s", format!("{:.1}", prior + wall))?;
    let summary = summary.map_err(db_error)?;
    set(
        &mut store,
        "farm_s",
        format!("{:.1}", prior_farm + summary.farm_s),
    )?;
    let done = summary.before + summary.written;
    let what = format!(
        "{} built now ({} diverged) in {wall:.1} s: {} candidates in {} mixed batches (largest {}), farm {:.1} s, {backend}",
        summary.written,
        summary.diverged,
        summary.evaluations,
        summary.batches,
        summary.largest_batch,
        summary.farm_s
    );
    if summary.stopped {
        return Err(CliError::Interrupted(format!(
            "interrupted: {done} of {entries} entries in {} ({what})\ncontinue with: wingfarm db build {} --out {} --resume",
            args.out.display(),
            args.spec.display(),
            args.out.display()
        )));
    }
    emit(&format!(
        "{done} entries in {} ({what})\n",
        args.out.display()
    ))
}

fn grow(args: &GrowArgs) -> Result<(), CliError> {
    check_k(args.k)?;
    if args.per_flight == 0 || args.rounds == 0 || args.budget == Some(0) {
        return Err(CliError::Input(
            "--rounds, --per-flight and --budget must be at least 1".into(),
        ));
    }
    if !(args.spacing.is_finite() && args.spacing >= 0.0) {
        return Err(CliError::Input(format!(
            "--spacing {}: a distance ≥ 0",
            args.spacing
        )));
    }
    // Everything is checked before anything is written.
    let db = Database::open(&args.db).map_err(db_error)?;
    let flights = args
        .flights
        .iter()
        .map(|f| {
            let flight =
                wingfarm::scene::load_flight(f).map_err(|e| CliError::Input(e.to_string()))?;
            db.check_bird(&flight).map_err(db_error)?;
            Ok(flight)
        })
        .collect::<Result<Vec<_>, CliError>>()?;
    wingfarm::db::Builder::of_database(&db).map_err(db_error)?;
    drop(db);
    let path = working_copy(&args.db, args.out.as_deref())?;
    let mut ev = super::synth_args::evaluator_for(args.backend, args.adapter.as_deref())?;
    let options = wingfarm::db::grow::GrowOptions {
        per_flight: args.per_flight,
        spacing: args.spacing,
        k: args.k,
        interpolation: args.interpolation,
        max_wingbeats: args.max_wingbeats,
        budget: args.budget,
        situations: args.situations,
    };
    eprintln!(
        "growing {} along {} flights, {} rounds (at most {} new entries per flight and round, spacing {}), on {}",
        path.display(),
        flights.len(),
        args.rounds,
        args.per_flight,
        args.spacing,
        ev.describe()
    );
    let stop =
        interrupt_flag_for("the current generation (unfinished entries of the round are lost)");
    let terminal = std::io::stderr().is_terminal();
    let mut total = 0;
    for round in 1..=args.rounds {
        let mut progress = |done: usize, of: usize| {
            if terminal {
                eprint!("\rround {round}: {done}/{of} new entries   ");
            }
        };
        let r =
            wingfarm::db::grow::grow_round(&path, &flights, &mut ev, &options, stop, &mut progress)
                .map_err(db_error)?;
        if terminal {
            eprint!("\r");
        }
        let flown: Vec<String> = r
            .flights
            .iter()
            .map(|f| {
                let name = Path::new(&f.scene)
                    .file_stem()
                    .map_or(f.scene.clone(), |s| s.to_string_lossy().into_owned());
                format!("{name} {} wingbeats, {} (+{})", f.wingbeats, f.end, f.taken)
            })
            .collect();
        eprintln!(
            "round {round}: {} entries before; {}; {} new ({} diverged) in {:.0} s, farm {:.0} s",
            r.entries_before,
            flown.join("; "),
            r.written,
            r.diverged,
            r.wall_s,
            r.farm_s
        );
        total += r.written;
        if r.stopped {
            return Err(CliError::Interrupted(format!(
                "interrupted in round {round}: {total} entries added to {} (the finished ones); \
                 grow it further with: wingfarm db grow {} --flight …",
                path.display(),
                path.display()
            )));
        }
        if r.written == 0 {
            eprintln!(
                "no new situations farther than {} from the entries: done",
                args.spacing
            );
            break;
        }
    }
    emit(&format!("{total} entries added to {}\n", path.display()))
}

/// The database a command that adds entries writes to: `db` itself, or its copy at `out`
/// (refused if it exists), `db` then left as it is.
fn working_copy(db: &Path, out: Option<&Path>) -> Result<PathBuf, CliError> {
    let Some(out) = out else {
        return Ok(db.to_path_buf());
    };
    let src = Store::open(db, FORMAT, false).map_err(|e| db_error(e.into()))?;
    src.copy_to(out).map_err(|e| db_error(e.into()))?;
    Ok(out.to_path_buf())
}

fn mirror(db: &Path, out: Option<&Path>, json: bool) -> Result<(), CliError> {
    // Everything is checked before anything is written.
    Database::open(db).map_err(db_error)?;
    let path = working_copy(db, out)?;
    eprintln!("mirroring {} (f64 reference, both sides)", path.display());
    let r = wingfarm::db::mirror::mirror(&path).map_err(db_error)?;
    if json {
        return emit(&(serde_json::to_string_pretty(&r).expect("serializable") + "\n"));
    }
    let kept = if r.kept.is_empty() {
        String::new()
    } else {
        format!(
            "; parameters kept as they are (no mirror-image target within the joint's limits): {}",
            r.kept.join(", ")
        )
    };
    emit(&format!(
        "{} mirrored entries added to {} ({} diverged) in {:.1} s{}{kept}\n",
        r.written,
        path.display(),
        r.diverged,
        r.wall_s,
        match (r.ratio_median, r.ratio_p10, r.ratio_p90) {
            (Some(m), Some(lo), Some(hi)) => format!(
                "; their E over their entries': median {m:.3}, 10th / 90th percentile {lo:.3} / {hi:.3}"
            ),
            _ => String::new(),
        }
    ))
}

/// Median of the finite values (NaN if none).
fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn info(path: &Path, json: bool) -> Result<(), CliError> {
    let db = Database::open(path).map_err(db_error)?;
    let count = |s: &str| db.rows.iter().filter(|r| r.status == s).count();
    let evaluations: usize = db.rows.iter().map(|r| r.evaluations).sum();
    let grown = db
        .rows
        .iter()
        .filter(|r| r.idx >= wingfarm::db::grow::FIRST && !wingfarm::db::mirror::is_mirrored(r.idx))
        .count();
    let rounds =
        serde_json::from_str::<Vec<serde_json::Value>>(db.meta("grown")).map_or(0, |r| r.len());
    let mirrored = count("mirrored");
    let features: Vec<serde_json::Value> = db
        .index
        .normalizer()
        .ranges()
        .iter()
        .map(|(f, lo, hi)| json!({ "name": f.name(), "unit": f.unit(), "range": [lo, hi] }))
        .collect();
    let fixed: Vec<serde_json::Value> = Feature::ALL
        .iter()
        .filter(|f| !db.index.normalizer().ranges().iter().any(|r| r.0 == **f))
        .map(|f| json!({ "name": f.name(), "unit": f.unit(), "value": db.settled_features[f.index()] }))
        .collect();
    let doc = json!({
        "database": path.display().to_string(),
        "bird": db.meta("bird"),
        "scene": db.meta("scene"),
        "entries": db.rows.len(),
        "grown": grown,
        "grow_rounds": rounds,
        "mirrored": mirrored,
        "entries_planned": db.meta("entries").parse::<usize>().ok(),
        "verified": count("verified"),
        "gap_exceeded": count("gap_exceeded"),
        "diverged": count("diverged"),
        "features": features,
        "fixed_features": fixed,
        "evaluations": evaluations,
        "build_s": db.meta("build_s").parse::<f64>().ok(),
        "farm_s": db.meta("farm_s").parse::<f64>().ok(),
        "backend": db.meta("backend"),
        "verified_energy_median": median(db.rows.iter().map(|r| r.energy).collect()),
        "gap_median": median(db.rows.iter().map(|r| r.gap).collect()),
        "physics_version": db.meta("physics_version"),
        "wingfarm_version": db.meta("wingfarm_version"),
        "spec_sha256": db.meta("spec_sha256"),
        "period_s": db.period,
        "lookahead": db.lookahead,
    });
    if json {
        return emit(&(serde_json::to_string_pretty(&doc).expect("serializable") + "\n"));
    }
    let mut s = format!(
        "{}: {} ({}), {} entries ({} verified, {} above the gap tolerance, {} diverged), {} evaluations, built in {} s ({} s in the farm) on {}\n",
        path.display(),
        db.meta("bird"),
        db.meta("scene"),
        db.rows.len(),
        count("verified"),
        count("gap_exceeded"),
        count("diverged"),
        evaluations,
        db.meta("build_s"),
        db.meta("farm_s"),
        db.meta("backend")
    );
    s += &format!(
        "verified E: median {:.4e}; physics version {}, wingfarm {}\nfeatures (varied):\n",
        doc["verified_energy_median"].as_f64().unwrap_or(f64::NAN),
        db.meta("physics_version"),
        db.meta("wingfarm_version")
    );
    for ((f, lo, hi), (_, blo, bhi)) in db
        .index
        .normalizer()
        .ranges()
        .iter()
        .zip(db.index.normalizer().bounds())
    {
        let wider = if (blo, bhi) != (*lo, *hi) {
            format!(" (entries span [{blo:.4}, {bhi:.4}])")
        } else {
            String::new()
        };
        s += &format!("  {:<14} [{lo}, {hi}] {}{wider}\n", f.name(), f.unit());
    }
    if grown > 0 {
        s += &format!("grown: {grown} entries in {rounds} rounds (`db grow`)\n");
    }
    if mirrored > 0 {
        s += &format!("mirrored: {mirrored} entries, the mirror images of others (`db mirror`)\n");
    }
    s += "features (fixed):\n";
    for f in Feature::ALL {
        if !db.index.normalizer().ranges().iter().any(|r| r.0 == f) {
            s += &format!(
                "  {:<14} {:.4} {}\n",
                f.name(),
                db.settled_features[f.index()],
                f.unit()
            );
        }
    }
    emit(&s)
}

/// The features of a STATE.toml for `db`: `name = value` per feature (dotted names as TOML
/// dotted keys: `rate.pitch = 0.0`, `demand.turn = 10.0`); every varied feature must be given,
/// the others default to the database's fixed values.
pub fn read_state(db: &Database, path: &Path) -> Result<Features, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::Other(anyhow::anyhow!("cannot read {}: {e}", path.display())))?;
    let doc = LocatedToml::parse(&text, &path.display().to_string())?;
    let table: toml::Table = doc.deserialize()?;
    let mut f = db.settled_features;
    for k in 7..N_FEATURES {
        f[k] = 0.0;
    }
    let mut seen = Vec::new();
    let mut walk: Vec<(String, &toml::Value)> = table.iter().map(|(k, v)| (k.clone(), v)).collect();
    while let Some((key, value)) = walk.pop() {
        match value {
            toml::Value::Table(t) => {
                walk.extend(t.iter().map(|(k, v)| (format!("{key}.{k}"), v)));
            }
            v => {
                let feature = Feature::parse(&key).ok_or_else(|| {
                    doc.error(
                        &key,
                        format!("unknown feature (expected one of {})", Feature::help()),
                    )
                })?;
                let x = match v {
                    toml::Value::Float(x) => *x,
                    toml::Value::Integer(i) => *i as f64,
                    _ => return Err(doc.error(&key, "expected a number").into()),
                };
                if !x.is_finite() {
                    return Err(doc.error(&key, "must be finite").into());
                }
                f[feature.index()] = x;
                seen.push(feature);
            }
        }
    }
    for (feature, _, _) in db.index.normalizer().ranges() {
        if !seen.contains(feature) {
            return Err(doc
                .error(
                    feature.name(),
                    format!("missing: the database varies {}", feature.name()),
                )
                .into());
        }
    }
    Ok(f)
}

fn query(path: &Path, state: &Path, interp: &InterpArgs, json: bool) -> Result<(), CliError> {
    interp.check()?;
    let db = interp.open(path)?;
    let f = read_state(&db, state)?;
    let p = db.index.interpolate(&f, interp.k, interp.interpolation);
    if !p.extrapolated.is_empty() {
        eprintln!(
            "warning: {} outside the database's box (clamped onto it): {}",
            state.display(),
            p.extrapolated.join(", ")
        );
    }
    let params: serde_json::Map<String, serde_json::Value> = WingbeatParams::names()
        .iter()
        .zip(p.params.as_slice())
        .map(|(n, v)| (n.to_string(), json!(v)))
        .collect();
    let features: serde_json::Map<String, serde_json::Value> = Feature::ALL
        .iter()
        .map(|x| (x.name().to_string(), json!(f[x.index()])))
        .collect();
    if json {
        let doc = json!({
            "features": features,
            "interpolation": p.interpolation,
            "k": interp.k,
            "params": params,
            "neighbours": p.neighbours,
            "extrapolated": p.extrapolated,
        });
        return emit(&(serde_json::to_string_pretty(&doc).expect("serializable") + "\n"));
    }
    let mut s = format!(
        "{:?} of {} neighbours:\n",
        p.interpolation,
        p.neighbours.len()
    )
    .to_lowercase();
    for n in &p.neighbours {
        s += &format!(
            "  entry {:>6}  distance {:.4}  weight {:.4}\n",
            n.entry, n.distance, n.weight
        );
    }
    s += "parameters:\n";
    for (n, v) in WingbeatParams::names().iter().zip(p.params.as_slice()) {
        s += &format!("{n} = {v:.6}\n");
    }
    emit(&s)
}

fn holdout(path: &Path, every: usize, interp: &InterpArgs, json: bool) -> Result<(), CliError> {
    interp.check()?;
    if every < 2 {
        return Err(CliError::Input("--every must be at least 2".into()));
    }
    let db = interp.open(path)?;
    let r = wingfarm::db::holdout::holdout(&db, every, interp.k, interp.interpolation)
        .map_err(db_error)?;
    if json {
        return emit(&(serde_json::to_string_pretty(&r).expect("serializable") + "\n"));
    }
    emit(&format!(
        "{} entries held out ({} in the tree), {:?} k = {}: E interpolated / E optimized: median {:.3}, 90th percentile {:.3}; {} diverged\n",
        r.held_out, r.tree, r.interpolation, r.k, r.ratio_median, r.ratio_p90, r.diverged
    ))
}
