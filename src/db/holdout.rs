//! Leave-out validation of a database: every `every`-th entry is held out of the tree, its
//! wingbeat interpolated from the others and simulated on the f64 reference in the entry's own
//! situation; the verified E against the entry's own (optimized and verified) E. An entry and
//! its mirror image ([`super::mirror`]) are held out together.

use rayon::prelude::*;
use serde::Serialize;

use super::build::Builder;
use super::index::{Index, Interpolation, Normalizer};
use super::mirror::MIRRORED;
use super::{Database, DbError};
use crate::synth::verify::resimulate;

/// One held-out entry.
#[derive(Clone, Debug, Serialize)]
pub struct HeldOut {
    pub entry: usize,
    /// Its own verified E, and the interpolated wingbeat's (+∞ when it diverged).
    pub energy: f64,
    pub interpolated_energy: f64,
    /// interpolated / own.
    pub ratio: f64,
}

/// What the leave-out study found.
#[derive(Clone, Debug, Serialize)]
pub struct HoldoutReport {
    /// Neighbours per interpolation (1 for nearest).
    pub k: usize,
    pub interpolation: Interpolation,
    pub held_out: usize,
    /// Entries left in the tree.
    pub tree: usize,
    pub ratio_median: f64,
    pub ratio_p90: f64,
    /// Held-out entries whose interpolated wingbeat diverged.
    pub diverged: usize,
    pub entries: Vec<HeldOut>,
}

/// The q-quantile (0 ≤ q ≤ 1) of `v` by linear interpolation between order statistics (NaN for
/// an empty `v`).
pub fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let x = q * (s.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x.fract());
    if i + 1 < s.len() {
        s[i] * (1.0 - f) + s[i + 1] * f
    } else {
        s[i]
    }
}

/// Holds out entries with idx ≡ 0 (mod `every`) — a mirrored entry by its entry's idx — and
/// interpolates them from the rest (see the module docs). The database's spec and scene files
/// must be where it was built.
pub fn holdout(
    db: &Database,
    every: usize,
    k: usize,
    interpolation: Interpolation,
) -> Result<HoldoutReport, DbError> {
    let builder = Builder::of_database(db)?;
    let every = every.max(2);
    let with_wingbeat = db.rows.iter().filter(|r| r.params.is_some());
    let (out, keep): (Vec<_>, Vec<_>) =
        with_wingbeat.partition(|r| (r.idx & !MIRRORED).is_multiple_of(every));
    if keep.is_empty() || out.is_empty() {
        return Err(DbError::Input(format!(
            "{}: too few entries to hold every {every}th out",
            db.path.display()
        )));
    }
    let index = Index::new(
        Normalizer::new(db.index.normalizer().ranges()).covering(keep.iter().map(|r| &r.features)),
        keep.iter()
            .map(|r| (r.idx, r.features, r.params.expect("filtered")))
            .collect(),
    );
    let entries: Vec<HeldOut> = out
        .par_iter()
        .map(|r| -> Result<HeldOut, DbError> {
            let p = index.interpolate(&r.features, k, interpolation);
            let situation = builder.situation_of(r)?;
            let setup = builder.setup(&situation);
            let e = resimulate(&setup, &builder.verify, &p.params, false)?
                .map_or(f64::INFINITY, |s| s.outcome.energy);
            Ok(HeldOut {
                entry: r.idx,
                energy: r.energy,
                interpolated_energy: e,
                ratio: e / r.energy,
            })
        })
        .collect::<Result<_, _>>()?;
    let ratios: Vec<f64> = entries.iter().map(|h| h.ratio).collect();
    Ok(HoldoutReport {
        // Nearest uses one neighbour whatever k is asked.
        k: if interpolation == Interpolation::Nearest {
            1
        } else {
            k
        },
        interpolation,
        held_out: entries.len(),
        tree: keep.len(),
        ratio_median: quantile(&ratios, 0.5),
        ratio_p90: quantile(&ratios, 0.9),
        diverged: entries
            .iter()
            .filter(|h| !h.interpolated_energy.is_finite())
            .count(),
        entries,
    })
}
