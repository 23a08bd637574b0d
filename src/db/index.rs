//! Nearest entries and interpolated wingbeats: a k-d tree (the `kiddo` crate) over the entries'
//! normalised features, and three interpolations of their parameters.
//!
//! **Normalisation**: a varied feature with range [lo, hi] maps to u = (x − lo) / (hi − lo), so
//! the database's box is the unit cube; a feature the database does not vary maps to 0 (it adds
//! nothing to distances). Distances are Euclidean in u. A query outside the entries' bounds — the
//! box, widened to hold any entry outside it (a grown database's, [`super::grow`]) — is clamped
//! onto them (and reported as extrapolated, per feature).
//!
//! **Interpolations** of the k nearest entries' parameters (each then clamped to [0, 1]):
//! - `nearest`: the nearest entry's (weight 1).
//! - `idw`: inverse-distance weights w_i = d_i⁻² / Σ d_j⁻² (Shepard 1968); an entry at distance 0
//!   takes weight 1.
//! - `lwr`: locally weighted linear regression (Cleveland & Devlin 1988): per parameter the affine
//!   fit y ≈ a + bᵀ(u − u_q) minimising Σ w_i (y_i − a − bᵀ(u_i − u_q))² with Gaussian weights
//!   w_i = exp(−(d_i / d_k)²), d_k the k-th distance; the prediction a = Σ ℓ_i y_i with the
//!   smoother weights ℓ = W X (XᵀWX)⁻¹ e₁, which sum to 1 (the fit reproduces constants) and
//!   may be negative. Needs k ≥ m + 2 for m varied features; falls back to `idw` where XᵀWX is
//!   singular (recorded).

use kiddo::{KdTree, SquaredEuclidean};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::features::{Feature, Features, N_FEATURES};
use crate::wingbeat::WingbeatParams;

/// Maps features to the unit cube of a database's box.
#[derive(Clone, Debug, PartialEq)]
pub struct Normalizer {
    ranges: Vec<(Feature, f64, f64)>,
    /// Per varied feature, the [lo, hi] queries are clamped to: the box, or wider (see
    /// [`Normalizer::covering`]).
    bounds: Vec<(f64, f64)>,
}

impl Normalizer {
    pub fn new(ranges: &[(Feature, f64, f64)]) -> Self {
        Self {
            ranges: ranges.to_vec(),
            bounds: ranges.iter().map(|r| (r.1, r.2)).collect(),
        }
    }

    /// The same normalisation, with the bounds widened to hold every one of `features`.
    pub fn covering<'f>(mut self, features: impl IntoIterator<Item = &'f Features>) -> Self {
        for f in features {
            for ((feature, _, _), (lo, hi)) in self.ranges.iter().zip(self.bounds.iter_mut()) {
                let x = f[feature.index()];
                *lo = lo.min(x);
                *hi = hi.max(x);
            }
        }
        self
    }

    /// The varied features with their ranges (the box).
    pub fn ranges(&self) -> &[(Feature, f64, f64)] {
        &self.ranges
    }

    /// The varied features with the bounds queries are clamped to.
    pub fn bounds(&self) -> impl Iterator<Item = (Feature, f64, f64)> + '_ {
        self.ranges
            .iter()
            .zip(&self.bounds)
            .map(|(r, b)| (r.0, b.0, b.1))
    }

    /// u of `f` clamped onto the bounds.
    pub fn unit_clamped(&self, f: &Features) -> [f64; N_FEATURES] {
        let mut u = self.unit(f);
        for ((feature, lo, hi), (blo, bhi)) in self.ranges.iter().zip(&self.bounds) {
            let k = feature.index();
            u[k] = u[k].clamp((blo - lo) / (hi - lo), (bhi - lo) / (hi - lo));
        }
        u
    }

    /// u of `f` (unclamped).
    pub fn unit(&self, f: &Features) -> [f64; N_FEATURES] {
        let mut u = [0.0; N_FEATURES];
        for (feature, lo, hi) in &self.ranges {
            let k = feature.index();
            u[k] = (f[k] - lo) / (hi - lo);
        }
        u
    }

    /// The names of the varied features of `f` outside the bounds.
    pub fn outside(&self, f: &Features) -> Vec<&'static str> {
        self.bounds()
            .filter(|(feature, lo, hi)| {
                let x = f[feature.index()];
                !(*lo..=*hi).contains(&x)
            })
            .map(|(feature, _, _)| feature.name())
            .collect()
    }
}

/// How the neighbours' parameters are combined.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Interpolation {
    Nearest,
    Idw,
    Lwr,
}

/// One neighbour used by a prediction.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Neighbour {
    /// Its entry index.
    pub entry: usize,
    /// Euclidean distance in normalised features.
    pub distance: f64,
    /// Its weight in the prediction.
    pub weight: f64,
}

/// An interpolated wingbeat.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Prediction {
    pub params: WingbeatParams,
    pub neighbours: Vec<Neighbour>,
    /// The interpolation used (`idw` where `lwr` fell back).
    pub interpolation: Interpolation,
    /// Varied features of the query outside the database's box (clamped onto it).
    pub extrapolated: Vec<&'static str>,
    /// The neighbours' own parameters, in the order of `neighbours`.
    #[serde(skip)]
    pub neighbour_params: Vec<WingbeatParams>,
}

/// The entries of a database in a k-d tree.
pub struct Index {
    norm: Normalizer,
    tree: KdTree<f64, N_FEATURES>,
    /// Per tree item: entry index, normalised features, parameters.
    entries: Vec<(usize, [f64; N_FEATURES], WingbeatParams)>,
}

impl Index {
    /// The index of `entries` (entry index, features, parameters).
    pub fn new(norm: Normalizer, entries: Vec<(usize, Features, WingbeatParams)>) -> Self {
        let mut tree: KdTree<f64, N_FEATURES> = KdTree::with_capacity(entries.len().max(1));
        let entries: Vec<_> = entries
            .into_iter()
            .map(|(i, f, p)| (i, norm.unit(&f), p))
            .collect();
        for (item, (_, u, _)) in entries.iter().enumerate() {
            tree.add(u, item as u64);
        }
        Self {
            norm,
            tree,
            entries,
        }
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    pub fn normalizer(&self) -> &Normalizer {
        &self.norm
    }

    /// The `k` nearest entries to `f` (clamped onto the bounds): (item, distance), nearest first.
    pub fn nearest(&self, f: &Features, k: usize) -> Vec<(usize, f64)> {
        self.nearest_unit(&self.norm.unit_clamped(f), k)
    }

    /// The distance from `f` itself (not clamped) to its nearest entry (∞ when empty).
    pub fn distance(&self, f: &Features) -> f64 {
        self.nearest_unit(&self.norm.unit(f), 1)
            .first()
            .map_or(f64::INFINITY, |n| n.1)
    }

    fn nearest_unit(&self, u: &[f64; N_FEATURES], k: usize) -> Vec<(usize, f64)> {
        self.tree
            .nearest_n::<SquaredEuclidean>(u, k.min(self.entries.len()))
            .into_iter()
            .map(|n| (n.item as usize, n.distance.sqrt()))
            .collect()
    }

    /// The entry index of tree item `item`.
    pub fn entry(&self, item: usize) -> usize {
        self.entries[item].0
    }

    /// The wingbeat for features `f` from its `k` nearest entries (k ≥ 1; the index not empty).
    pub fn interpolate(&self, f: &Features, k: usize, method: Interpolation) -> Prediction {
        let k = if method == Interpolation::Nearest {
            1
        } else {
            k.max(1)
        };
        let near = self.nearest(f, k);
        let (weights, used) = match method {
            Interpolation::Nearest => (vec![1.0], Interpolation::Nearest),
            Interpolation::Idw => (idw_weights(&near), Interpolation::Idw),
            Interpolation::Lwr => match self.lwr_weights(f, &near) {
                Some(w) => (w, Interpolation::Lwr),
                None => (idw_weights(&near), Interpolation::Idw),
            },
        };
        let mut params = WingbeatParams {
            values: [0.0; crate::wingbeat::N_PARAMS],
        };
        for ((item, _), w) in near.iter().zip(&weights) {
            for (v, y) in params
                .values
                .iter_mut()
                .zip(self.entries[*item].2.as_slice())
            {
                *v += w * y;
            }
        }
        for v in params.values.iter_mut() {
            *v = v.clamp(0.0, 1.0);
        }
        Prediction {
            params,
            neighbours: near
                .iter()
                .zip(&weights)
                .map(|((item, d), w)| Neighbour {
                    entry: self.entries[*item].0,
                    distance: *d,
                    weight: *w,
                })
                .collect(),
            interpolation: used,
            extrapolated: self.norm.outside(f),
            neighbour_params: near.iter().map(|(item, _)| self.entries[*item].2).collect(),
        }
    }

    /// The smoother weights ℓ of local linear regression at `f` over `near` (module docs);
    /// `None` when there are too few neighbours or XᵀWX is singular.
    fn lwr_weights(&self, f: &Features, near: &[(usize, f64)]) -> Option<Vec<f64>> {
        let dims: Vec<usize> = self.norm.ranges().iter().map(|r| r.0.index()).collect();
        let m = dims.len();
        if near.len() < m + 2 {
            return None;
        }
        let uq = self.norm.unit_clamped(f);
        let h = near.last().map_or(1.0, |n| n.1).max(1e-12);
        let n = near.len();
        let x = DMatrix::from_fn(n, m + 1, |i, c| {
            if c == 0 {
                1.0
            } else {
                let j = dims[c - 1];
                self.entries[near[i].0].1[j] - uq[j]
            }
        });
        let w = DVector::from_iterator(n, near.iter().map(|(_, d)| (-(d / h).powi(2)).exp()));
        let wx = DMatrix::from_fn(n, m + 1, |i, c| w[i] * x[(i, c)]);
        let xtwx = x.transpose() * &wx;
        let inv = xtwx.cholesky()?.inverse();
        // ℓ = W X (XᵀWX)⁻¹ e₁: the first column of W X (XᵀWX)⁻¹.
        let l = wx * inv.column(0);
        l.iter()
            .all(|v| v.is_finite())
            .then(|| l.iter().copied().collect())
    }
}

/// Inverse-distance weights d⁻², normalised; an exact hit takes weight 1.
fn idw_weights(near: &[(usize, f64)]) -> Vec<f64> {
    if let Some(hit) = near.iter().position(|n| n.1 < 1e-12) {
        return (0..near.len()).map(|i| f64::from(i == hit)).collect();
    }
    let raw: Vec<f64> = near.iter().map(|n| n.1.powi(-2)).collect();
    let sum: f64 = raw.iter().sum();
    raw.into_iter().map(|w| w / sum).collect()
}
