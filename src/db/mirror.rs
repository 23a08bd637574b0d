//! Mirror-image entries (`wingfarm db mirror`): every entry's situation and wingbeat reflected
//! through the bird's plane of symmetry ([`crate::flight::mirror`]), simulated on the f64
//! reference and stored as an entry of its own.
//!
//! The birds are left–right symmetric, so an entry's mirror image — its start state, feathers
//! and previous wingbeat reflected, its features with roll, roll rate, yaw rate and demanded
//! turn negated, its wingbeat with the wings swapped and the tail twist reversed — is a
//! situation with a wingbeat that does as well there, at no optimization cost. The one part of
//! the Wu & Popović birds without a mirror image is the tail fan (its feathers fan with the
//! tail-spread joint's angle while the joint yaws the fan link; `tests/mirror.rs`), so the
//! image is not exact, and each mirrored entry's E is its own: the f64 simulation of its
//! wingbeat in its situation (status `mirrored`, no optimization: evaluations 0, the optimized E
//! and gap empty, `warm_start` naming the entry it mirrors).
//!
//! A mirrored entry's index is its entry's with bit [`MIRRORED`] set, so the pair is found from
//! either (`db holdout` holds both out together; `--db-entries N`, which keeps indices below N,
//! keeps neither). Its situation is stored as a visited start (table `starts`), as a grown
//! entry's. Meta `mirrored` records the run.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::build::Builder;
use super::features::{Feature, Features};
use super::table::{self, EntryRow};
use super::{Database, DbError, FORMAT};
use crate::flight::mirror::Mirror;
use crate::store::Store;
use crate::synth::BeatStart;
use crate::synth::saved::SavedState;
use crate::synth::verify::resimulate;

/// The index bit of a mirrored entry.
pub const MIRRORED: usize = 1 << 30;

/// The features whose sign the mirror reverses (the others are kept).
pub const REVERSED: [Feature; 4] = [
    Feature::Roll,
    Feature::RollRate,
    Feature::YawRate,
    Feature::DemandTurn,
];

/// The mirror image of features `f`.
pub fn mirror_features(f: &Features) -> Features {
    let mut m = *f;
    for r in REVERSED {
        m[r.index()] = -m[r.index()];
    }
    m
}

/// Whether entry index `idx` is a mirrored entry's.
pub fn is_mirrored(idx: usize) -> bool {
    idx & MIRRORED != 0
}

/// What a mirror run did, as recorded in meta `mirrored`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MirrorReport {
    /// Entries mirrored (of them diverged on the f64 reference).
    pub written: usize,
    pub diverged: usize,
    /// Joints whose wingbeat parameter was kept as it is (its target has no mirror image within
    /// the joint's limits; their coordinates are reflected), [`Mirror::kept`].
    pub kept: Vec<String>,
    /// Median and 10th / 90th percentile of the mirrored entries' E over their entries' E
    /// (`None` when no image has a wingbeat).
    pub ratio_median: Option<f64>,
    pub ratio_p10: Option<f64>,
    pub ratio_p90: Option<f64>,
    pub wall_s: f64,
}

/// Adds the mirror image of every entry of the database at `path` that has a wingbeat and no
/// mirror image yet (module docs); nothing is written before every image is simulated, and
/// then all in one transaction (nothing at all when there is nothing to mirror).
pub fn mirror(path: &std::path::Path) -> Result<MirrorReport, DbError> {
    let clock = std::time::Instant::now();
    let db = Database::open(path)?;
    let builder = Builder::of_database(&db)?;
    let wind = &builder.verify.wind;
    let asymmetric_wind = wind.uniform[1] != 0.0 || wind.gusts.iter().any(|g| g.velocity[1] != 0.0);
    if asymmetric_wind {
        return Err(DbError::Input(format!(
            "{}: its scene's wind has a side component: the mirror image of its situations \
             is not one of them",
            path.display()
        )));
    }
    let model = &builder.flight.flyer.model;
    let feathers = match &builder.flight.flyer.aero {
        Some(a) => {
            a.compile::<f64>(model)
                .map_err(|e| DbError::Input(e.to_string()))?
                .feathers
        }
        None => crate::aero::Feathers::default(),
    };
    let m = Mirror::new(model, &feathers).map_err(|e| DbError::Input(e.to_string()))?;
    let present: std::collections::HashSet<usize> = db.rows.iter().map(|r| r.idx).collect();
    let todo: Vec<&EntryRow> = db
        .rows
        .iter()
        .filter(|r| {
            r.params.is_some() && !is_mirrored(r.idx) && !present.contains(&(r.idx | MIRRORED))
        })
        .collect();
    let rows: Vec<EntryRow> = todo
        .par_iter()
        .map(|r| -> Result<EntryRow, DbError> {
            let s = builder.situation_of(r)?;
            let start = BeatStart {
                t_start: s.t_start,
                prev: Some(m.params(&s.prev)),
                state: SavedState::new(
                    &m.state(&s.state),
                    s.feathers.as_ref().map(|f| m.feathers(f)).as_ref(),
                ),
            };
            let features = mirror_features(&r.features);
            let image = builder.situation_at(&features, &start)?;
            let params = m.params(&r.params.expect("filtered"));
            let resim = resimulate(&builder.setup(&image), &builder.verify, &params, false)?;
            let mut row = EntryRow::diverged(
                r.idx | MIRRORED,
                &features,
                &format!("mirror {}", r.idx),
                0.0,
            );
            row.seed = r.seed;
            row.start = Some(Box::new(start));
            if let Some(resim) = resim {
                row.status = "mirrored".into();
                row.params = Some(params);
                row.energy = resim.outcome.energy;
                row.terms = resim.outcome.terms.as_array();
            }
            Ok(row)
        })
        .collect::<Result<_, _>>()?;
    let ratios: Vec<f64> = rows
        .iter()
        .zip(&todo)
        .filter(|(m, _)| m.params.is_some())
        .map(|(m, r)| m.energy / r.energy)
        .collect();
    let q = |p: f64| (!ratios.is_empty()).then(|| super::holdout::quantile(&ratios, p));
    let report = MirrorReport {
        written: rows.len(),
        diverged: rows.iter().filter(|r| r.params.is_none()).count(),
        kept: m.kept.clone(),
        ratio_median: q(0.5),
        ratio_p10: q(0.1),
        ratio_p90: q(0.9),
        wall_s: clock.elapsed().as_secs_f64(),
    };
    drop(db);
    if rows.is_empty() {
        return Ok(report);
    }
    let mut store = Store::open(path, FORMAT, true)?;
    table::insert(&mut store, &rows)?;
    let mut runs: Vec<MirrorReport> = match store.meta("mirrored")? {
        Some(text) => serde_json::from_str(&text).map_err(|_| {
            DbError::Input(format!("{}: meta `mirrored` is malformed", path.display()))
        })?,
        None => Vec::new(),
    };
    runs.push(report.clone());
    store.set_meta(
        "mirrored",
        &serde_json::to_string(&runs).expect("finite report"),
    )?;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirrored_features_reverse_the_lateral_ones_only() {
        let f: Features = std::array::from_fn(|k| k as f64 + 1.0);
        let m = mirror_features(&f);
        for feature in Feature::ALL {
            let k = feature.index();
            let want = if REVERSED.contains(&feature) {
                -f[k]
            } else {
                f[k]
            };
            assert_eq!(m[k], want, "{}", feature.name());
        }
        assert_eq!(mirror_features(&m), f);
        assert!(is_mirrored(7 | MIRRORED) && !is_mirrored(7));
        assert!(!is_mirrored(super::super::grow::FIRST + 3));
    }
}
