//! Growing a database along the flights it flies (data aggregation, "DAgger": Ross, Gordon &
//! Bagnell 2011; Ju et al. 2013 drew their entries from flights rather than from a box).
//!
//! Each round flies every training flight with the database's controller ([`DbController`], no
//! optimizer), takes the situations its wingbeats start in — after the first, the settling
//! wingbeat — that lie farther than `spacing` from every entry and from every situation already
//! taken this round (Euclidean in normalised features, [`super::index`]), at most `per_flight`
//! per flight in flight order, and optimizes them as one wave of new entries with
//! [`super::build`]'s machinery: one mixed batch per generation, warm start from the
//! interpolation, every winner verified on the f64 reference. The next round flies with them.
//!
//! A grown entry's situation is the visited start itself ([`Builder::situation_at`]: the whole
//! state — wings, feathers, the previous wingbeat, t_i — not only the trunk's features on the
//! settled state), against the local path of the visited demands; the start is stored with the
//! entry (table `starts`), so `db holdout` re-creates it. The controller finds grown entries
//! by their features like built ones. A grown entry's index is [`FIRST`] or above (a build's
//! are its Sobol' indices, below it), so `--db-entries N` keeps the built entries only. Each
//! round is recorded in meta `grown`.
//!
//! A round's entries are stored as they finish (one transaction per mixed batch): a killed round
//! keeps its finished entries, and the next run flies with them. So an interrupted growth is
//! not bit for bit the uninterrupted one; every entry it holds is complete.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::build::{BuildSummary, Builder, Situation, run_wave};
use super::features::Features;
use super::index::Interpolation;
use super::table::{self, EntryRow};
use super::{Database, DbController, DbError, FORMAT};
use crate::farm::BatchEvaluator;
use crate::farm::evaluator::Precision;
use crate::reference::State;
use crate::scene::Flight;
use crate::store::Store;
use crate::synth::{
    Accepted, BeatStart, Controller, Decision, FlightEnd, FlightObserver, FlightProgress, Synth,
    SynthError,
};
use crate::wingbeat::WingbeatParams;

/// The first index of a grown entry.
pub const FIRST: usize = 1 << 31;

/// How a database grows.
#[derive(Clone, Debug)]
pub struct GrowOptions {
    /// New situations per flight and round, at most.
    pub per_flight: usize,
    /// The smallest normalised distance of a new situation to any entry.
    pub spacing: f64,
    /// The controller's neighbours and interpolation.
    pub k: usize,
    pub interpolation: Interpolation,
    /// Wingbeats per training flight, at most.
    pub max_wingbeats: Option<usize>,
    /// Evaluations per new entry (default: the database's).
    pub budget: Option<usize>,
    /// What a new entry's situation is made of.
    pub situations: Situations,
}

/// What a grown entry's situation is made of.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Situations {
    /// The visited start itself (wings, feathers, previous wingbeat; stored in `starts`).
    Starts,
    /// The visited features only, set on the settled state as a built entry's (for comparison:
    /// docs/validation.md section 9).
    Features,
}

/// One training flight of a round.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Flown {
    pub scene: String,
    pub wingbeats: usize,
    /// `complete`, `cannot follow`, `max wingbeats` or `interrupted`.
    pub end: String,
    /// Wingbeats whose query lay outside the entries' bounds.
    pub extrapolated: usize,
    /// New situations taken from it.
    pub taken: usize,
}

/// One round, as recorded in meta `grown`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Round {
    /// Entries with a wingbeat before the round.
    pub entries_before: usize,
    pub flights: Vec<Flown>,
    /// Evaluations per new entry, and what its situation is made of.
    pub budget: usize,
    pub situations: Situations,
    /// Entries written, and of them diverged.
    pub written: usize,
    pub diverged: usize,
    pub evaluations: u64,
    pub farm_s: f64,
    pub wall_s: f64,
    pub stopped: bool,
}

/// [`DbController`] that keeps every wingbeat start after the first, with its features.
struct Recorder<'a> {
    inner: DbController<'a>,
    seen: Vec<(Features, BeatStart)>,
}

impl Controller for Recorder<'_> {
    fn decide(
        &mut self,
        flight: &Flight,
        start: &BeatStart,
        state: &State<f64>,
        s: f64,
    ) -> Result<Decision, SynthError> {
        if start.prev.is_some() {
            self.seen
                .push((self.inner.features(flight, state, s).0, start.clone()));
        }
        self.inner.decide(flight, start, state, s)
    }
}

/// Sees nothing (a controlled flight has no generations; its wingbeats are read at the end).
struct Quiet;

impl FlightObserver for Quiet {
    fn wingbeat_started(&mut self, _: usize) {}
    fn generation(&mut self, _: usize, _: &crate::optimize::GenerationReport) {}
    fn wingbeat_accepted(&mut self, _: &FlightProgress, _: &Accepted) -> Result<(), SynthError> {
        Ok(())
    }
}

/// Flies `flight` with `db`'s controller: the start of each wingbeat after the first, with its
/// features, in order, and how the flight went.
pub fn visit(
    db: &Database,
    flight: &Flight,
    opts: &GrowOptions,
    stop: Option<&AtomicBool>,
) -> Result<(Vec<(Features, BeatStart)>, Flown), DbError> {
    let settings = flight.optimize.clone();
    let mut ev = BatchEvaluator::cpu(Precision::F64);
    let mut recorder = Recorder {
        inner: DbController::new(db, flight, opts.k, opts.interpolation),
        seen: Vec::new(),
    };
    let mut progress = FlightProgress::start(flight);
    let end = {
        let mut synth = Synth::new(flight, &settings, &mut ev, stop);
        synth.controller = Some(&mut recorder);
        synth.fly(&mut progress, opts.max_wingbeats, &mut Quiet)?
    };
    let end = match end {
        FlightEnd::Complete => "complete",
        FlightEnd::CannotFollow { .. } => "cannot follow",
        FlightEnd::MaxWingbeats => "max wingbeats",
        FlightEnd::Interrupted => "interrupted",
    };
    let flown = Flown {
        scene: flight.file.display().to_string(),
        wingbeats: progress.wingbeats.len(),
        end: end.to_string(),
        extrapolated: recorder.inner.extrapolated,
        taken: 0,
    };
    Ok((recorder.seen, flown))
}

/// One round of growth of the database at `path` along `flights` (module docs); the new entries
/// are scored on `ev`. Returns the round as recorded in meta `grown`.
pub fn grow_round(
    path: &Path,
    flights: &[Flight],
    ev: &mut BatchEvaluator,
    opts: &GrowOptions,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Round, DbError> {
    let clock = Instant::now();
    let db = Database::open(path)?;
    let mut builder = Builder::of_database(&db)?;
    if let Some(n) = opts.budget {
        builder.settings.population.max_evaluations = n;
    }
    let visits = flights
        .par_iter()
        .map(|f| visit(&db, f, opts, Some(stop)))
        .collect::<Result<Vec<_>, _>>()?;
    let norm = db.index.normalizer();
    let mut taken: Vec<(Features, BeatStart)> = Vec::new();
    let mut flown = Vec::new();
    for (seen, mut f) in visits {
        for (x, start) in seen {
            if f.taken == opts.per_flight {
                break;
            }
            let u = norm.unit(&x);
            let near_taken = taken.iter().any(|(t, _)| {
                let v = norm.unit(t);
                u.iter().zip(&v).map(|(a, b)| (a - b).powi(2)).sum::<f64>() <= opts.spacing.powi(2)
            });
            if !near_taken && db.index.distance(&x) > opts.spacing {
                taken.push((x, start));
                f.taken += 1;
            }
        }
        flown.push(f);
    }
    let first = db
        .rows
        .iter()
        .filter(|r| !super::mirror::is_mirrored(r.idx))
        .map(|r| r.idx + 1)
        .max()
        .unwrap_or(0)
        .max(FIRST);
    let todo: Vec<usize> = (first..first + taken.len()).collect();
    let situations: Vec<Situation> = taken
        .iter()
        .map(|(f, start)| match opts.situations {
            Situations::Starts => builder.situation_at(f, start),
            Situations::Features => builder.situation(f),
        })
        .collect::<Result<_, _>>()?;
    let guesses: Vec<(WingbeatParams, String)> = situations
        .iter()
        .map(|s| builder.start_guess(Some(&db.index), &s.features))
        .collect();
    let entries_before = db.index.len();
    drop(db);
    let mut store = Store::open(path, FORMAT, true)?;
    let mut summary = BuildSummary::default();
    let mut done = 0;
    if !todo.is_empty() {
        run_wave(
            &builder,
            ev,
            &todo,
            &situations,
            &guesses,
            stop,
            &mut summary,
            &mut |rows: &[EntryRow], _batch: usize| {
                table::insert(&mut store, rows)?;
                done += rows.len();
                progress(done, todo.len());
                Ok(())
            },
        )?;
    }
    let round = Round {
        entries_before,
        budget: builder.settings.population.max_evaluations,
        situations: opts.situations,
        flights: flown,
        written: summary.written,
        diverged: summary.diverged,
        evaluations: summary.evaluations,
        farm_s: summary.farm_s,
        wall_s: clock.elapsed().as_secs_f64(),
        // Raised while the flights flew (their wingbeats interrupted) or during the wave.
        stopped: summary.stopped || stop.load(Ordering::SeqCst),
    };
    let mut rounds: Vec<Round> = match store.meta("grown")? {
        Some(text) => serde_json::from_str(&text).map_err(|_| {
            DbError::Input(format!("{}: meta `grown` is malformed", path.display()))
        })?,
        None => Vec::new(),
    };
    rounds.push(round.clone());
    store.set_meta(
        "grown",
        &serde_json::to_string(&rounds).expect("finite rounds"),
    )?;
    Ok(round)
}
