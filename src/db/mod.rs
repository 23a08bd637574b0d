//! Wingbeat databases (Wu & Popović's future work; Ju et al. 2013, "Data-driven control of
//! flapping flight"): entries of situations — the bird's state at a wingbeat's start and the
//! demand of the path ahead ([`features`]) — each with its optimized, f64-verified wingbeat, in
//! an SQLite file ([`crate::store`]); and a controller that flies a path with no optimizer in the
//! loop by interpolating the nearest entries' wingbeats ([`index`], [`controller`]).
//!
//! - [`spec`]: the database spec (`scenes/databases/*.toml`, docs/database.md).
//! - [`build`]: entries optimized together, one mixed batch per generation of all of them.
//! - [`table`]: the `entries` table.
//! - [`index`]: k-d tree, normalisation, nearest / idw / lwr.
//! - [`controller`]: the [`crate::synth::Controller`] of `fly --controller`.
//! - [`holdout`]: leave-out validation.
//! - [`grow`]: new entries in the situations the controller's flights pass through.
//! - [`mirror`]: the entries' mirror images through the bird's plane of symmetry.

pub mod build;
pub mod controller;
pub mod features;
pub mod grow;
pub mod holdout;
pub mod index;
pub mod mirror;
pub mod spec;
pub mod table;

use std::path::{Path, PathBuf};

pub use build::{BuildSummary, Builder, build};
pub use controller::DbController;
pub use features::{Feature, Features, N_FEATURES};
pub use index::{Index, Interpolation, Normalizer, Prediction};
pub use spec::DbSpec;
pub use table::EntryRow;

use crate::farm::EvalError;
use crate::flight::{FlightError, PHYSICS_VERSION};
use crate::store::{Store, StoreError};
use crate::synth::SynthError;

/// `format` of a database file.
pub const FORMAT: &str = "wingfarm-db 1";

/// Why a database cannot be built, opened or used.
#[derive(Debug, thiserror::Error)]
pub enum DbError {
    /// An invalid spec, scene, state file or database (exit 2).
    #[error("{0}")]
    Input(String),
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error(transparent)]
    Eval(#[from] EvalError),
    #[error(transparent)]
    Synth(#[from] SynthError),
}

impl From<FlightError> for DbError {
    fn from(e: FlightError) -> Self {
        DbError::Synth(SynthError::Flight(e))
    }
}

/// splitmix64 (Steele, Lea & Flood 2014), for the Sobol' scrambling seed.
fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// An opened database: its meta data, entries and index, read-only.
pub struct Database {
    pub path: PathBuf,
    pub meta: Vec<(String, String)>,
    /// Every stored entry (diverged ones included), by index.
    pub rows: Vec<EntryRow>,
    /// The entries with a wingbeat.
    pub index: Index,
    /// The settled state's features (the values of the features not varied).
    pub settled_features: Features,
    /// The settling wingbeat's period, s; the pure-pursuit lookahead, wingbeats.
    pub period: f64,
    pub lookahead: f64,
    /// The settling wingbeat: its scene's first wingbeat, optimized from the scene's initial state.
    pub settle: build::Settle,
}

impl Database {
    /// Opens the database at `path` read-only; refuses a file of another format or physics
    /// version, and one without entries.
    pub fn open(path: &Path) -> Result<Self, DbError> {
        Self::open_prefix(path, None)
    }

    /// [`Self::open`] keeping only the entries with index < `entries` (when given): the database
    /// a build of that many entries makes (entries are prefix-stable).
    pub fn open_prefix(path: &Path, entries: Option<usize>) -> Result<Self, DbError> {
        let store = Store::open(path, FORMAT, false)?;
        let meta = store.meta_all()?;
        let get = |key: &str| -> Result<&str, DbError> {
            meta.iter()
                .find(|(k, _)| k == key)
                .map(|(_, v)| v.as_str())
                .ok_or_else(|| DbError::Input(format!("{}: no meta `{key}`", path.display())))
        };
        let physics = get("physics_version")?;
        if physics != PHYSICS_VERSION.to_string() {
            return Err(DbError::Input(format!(
                "{}: built with physics version {physics}, this wingfarm simulates version \
                 {PHYSICS_VERSION}: its wingbeats would not fly the same; rebuild it",
                path.display()
            )));
        }
        let bad =
            |what: &str| DbError::Input(format!("{}: meta `{what}` is malformed", path.display()));
        let ranges: Vec<serde_json::Value> =
            serde_json::from_str(get("features")?).map_err(|_| bad("features"))?;
        let ranges = ranges
            .iter()
            .map(|r| {
                let f = r["name"]
                    .as_str()
                    .and_then(Feature::parse)
                    .ok_or_else(|| bad("features"))?;
                let lo = r["range"][0].as_f64().ok_or_else(|| bad("features"))?;
                let hi = r["range"][1].as_f64().ok_or_else(|| bad("features"))?;
                Ok((f, lo, hi))
            })
            .collect::<Result<Vec<_>, DbError>>()?;
        let settled: Vec<f64> =
            serde_json::from_str(get("settled_features")?).map_err(|_| bad("settled_features"))?;
        let settled_features: Features = settled.try_into().map_err(|_| bad("settled_features"))?;
        let period: f64 = get("period_s")?.parse().map_err(|_| bad("period_s"))?;
        let lookahead: f64 = get("lookahead")?.parse().map_err(|_| bad("lookahead"))?;
        let settle: build::Settle =
            serde_json::from_str(get("settle")?).map_err(|_| bad("settle"))?;
        let mut rows = table::read_rows(&store)?;
        if let Some(n) = entries {
            rows.retain(|r| r.idx < n);
        }
        let entries: Vec<_> = rows
            .iter()
            .filter_map(|r| r.params.map(|p| (r.idx, r.features, p)))
            .collect();
        if entries.is_empty() {
            return Err(DbError::Input(format!(
                "{}: the database has no entries with a wingbeat (build it with `wingfarm db build`)",
                path.display()
            )));
        }
        Ok(Self {
            path: path.to_path_buf(),
            index: Index::new(
                Normalizer::new(&ranges).covering(entries.iter().map(|e| &e.1)),
                entries,
            ),
            meta,
            rows,
            settled_features,
            period,
            lookahead,
            settle,
        })
    }

    /// Meta value `key` ("" when absent).
    pub fn meta(&self, key: &str) -> &str {
        self.meta
            .iter()
            .find(|(k, _)| k == key)
            .map_or("", |(_, v)| v.as_str())
    }

    /// Refuses a flight of another bird (by the bird file's SHA-256) than the database's.
    pub fn check_bird(&self, flight: &crate::scene::Flight) -> Result<(), DbError> {
        let bird = std::fs::read(&flight.bird_file)
            .map_err(|e| DbError::Input(format!("{}: {e}", flight.bird_file.display())))?;
        if crate::store::sha256_hex(&bird) != self.meta("bird_sha256") {
            return Err(DbError::Input(format!(
                "{}: built for the bird {} ({}), not for {} ({}, another file or version): \
                 use a database of this bird",
                self.path.display(),
                self.meta("bird"),
                self.meta("scene"),
                flight.flyer.model.name,
                flight.bird_file.display()
            )));
        }
        Ok(())
    }
}
