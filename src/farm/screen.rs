//! Screening with a cheaper scheme (issue 12 item 2): does a cheaper time step or integrator rank
//! candidate wingbeats as the flight's own scheme does?
//!
//! The same candidates are scored once with the flight's scheme (the reference: RK4 at the paper's
//! Δt in the bundled scenes) and once per cheaper [`Scheme`]; [`Agreement`] compares the two
//! orderings of E by Spearman's rank correlation and by the overlap of the best k. A scheme may
//! screen candidates for the optimizer only where these are measured high (the issue asks
//! ρ ≥ 0.98 and a top-16 overlap ≥ 12 on ≥ 1 000 candidates); winners are verified at the flight's
//! scheme whatever screened them.
//!
//! Candidates that do not end ok (diverged, invalid) have E = +∞: they tie for the last ranks.

use std::time::Instant;

use crate::flight::RunOptions;
use crate::reference::Scheme;
use crate::wingbeat::WingbeatParams;

use super::evaluator::Backend;
use super::{BatchEvaluator, BeatSetup, EvalError};

/// One scheme's scores of the candidates.
#[derive(Clone, Debug)]
pub struct SchemeRun {
    pub scheme: Scheme,
    /// E of each candidate, in order; +∞ where it did not end ok.
    pub energy: Vec<f64>,
    /// Candidates that ended ok.
    pub ok: usize,
    /// Simulation steps of all candidates.
    pub bird_steps: usize,
    /// Wall time of the batch, s (the first call on a GPU also builds kernels: warm it first).
    pub seconds: f64,
}

/// Builds (GPU) the kernels for `n` candidates of `setup` with `scheme`, and scores one, so that
/// the next [`run_scheme`] of up to `n` times only the batch. Nothing to do on the CPU backend.
pub fn prepare_scheme(
    ev: &mut BatchEvaluator,
    setup: &BeatSetup<'_>,
    scheme: Scheme,
    params: &[WingbeatParams],
) -> Result<(), EvalError> {
    if matches!(ev.backend, Backend::Gpu { .. }) {
        let opts = setup.opts.with_scheme(scheme);
        let setup = with_opts(setup, &opts);
        ev.prepare(&setup, params.len())?;
        ev.evaluate(&setup, &params[..params.len().min(1)])?;
    }
    Ok(())
}

/// `setup` with other run options (the scheme's).
fn with_opts<'a>(setup: &BeatSetup<'a>, opts: &'a RunOptions) -> BeatSetup<'a> {
    BeatSetup { opts, ..*setup }
}

/// Scores `params` from `setup` with `scheme` in place of the setup's own.
pub fn run_scheme(
    ev: &mut BatchEvaluator,
    setup: &BeatSetup<'_>,
    scheme: Scheme,
    params: &[WingbeatParams],
) -> Result<SchemeRun, EvalError> {
    let opts = setup.opts.with_scheme(scheme);
    let setup = with_opts(setup, &opts);
    let clock = Instant::now();
    let scores = ev.evaluate(&setup, params)?;
    let seconds = clock.elapsed().as_secs_f64();
    Ok(SchemeRun {
        scheme,
        energy: scores
            .iter()
            .map(|s| if s.is_ok() { s.energy } else { f64::INFINITY })
            .collect(),
        ok: scores.iter().filter(|s| s.is_ok()).count(),
        bird_steps: scores.iter().map(|s| s.steps).sum(),
        seconds,
    })
}

/// How a cheaper scheme's ordering of E agrees with the reference's.
#[derive(Clone, Debug, PartialEq)]
pub struct Agreement {
    /// Spearman's ρ of the two E vectors (ties at average ranks); NaN if either is constant.
    pub spearman: f64,
    /// k of the top-k overlap.
    pub top: usize,
    /// Candidates among the best `top` of both.
    pub overlap: usize,
    /// 1-based rank under the reference of the cheaper scheme's best candidate (`None`: no
    /// candidate ended ok under the cheaper scheme).
    pub best_rank: Option<usize>,
}

impl Agreement {
    /// Compares `cheap` with `reference` (E per candidate, same order and length, n ≥ 1).
    pub fn of(reference: &[f64], cheap: &[f64], top: usize) -> Self {
        assert_eq!(reference.len(), cheap.len(), "one E per candidate in both");
        Self {
            spearman: spearman(reference, cheap),
            top: top.min(reference.len()),
            overlap: top_overlap(reference, cheap, top),
            // The ordinal rank: 1 + candidates strictly better under the reference.
            best_rank: best_k(cheap, 1)
                .first()
                .map(|&b| 1 + reference.iter().filter(|&&e| e < reference[b]).count()),
        }
    }

    /// The screening test: ρ ≥ 0.98 and at least 12 of the best 16 shared (for another
    /// k, the same three quarters).
    pub fn screens(&self) -> bool {
        self.spearman >= 0.98 && 4 * self.overlap >= 3 * self.top
    }
}

/// Ranks 1..=n of `x` in increasing order, tied values at the mean of their ranks (the ranks
/// Spearman's ρ uses). +∞ sorts last; NaN is not allowed.
pub fn ranks(x: &[f64]) -> Vec<f64> {
    assert!(x.iter().all(|v| !v.is_nan()), "ranks of NaN");
    let mut order: Vec<usize> = (0..x.len()).collect();
    order.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut out = vec![0.0; x.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && x[order[j + 1]] == x[order[i]] {
            j += 1;
        }
        // Positions i..=j (0-based) hold ranks i+1..=j+1: their mean is (i + j)/2 + 1.
        let r = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            out[k] = r;
        }
        i = j + 1;
    }
    out
}

/// Spearman's rank correlation: Pearson's r of the [`ranks`]. NaN when either has no spread
/// (e.g. every candidate diverged).
pub fn spearman(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "spearman of unequal lengths");
    let (ra, rb) = (ranks(a), ranks(b));
    let n = a.len() as f64;
    let (ma, mb) = (ra.iter().sum::<f64>() / n, rb.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in ra.iter().zip(&rb) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

/// Indices of the `k` smallest finite values (fewer if fewer are finite), ties broken by index.
fn best_k(x: &[f64], k: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..x.len()).filter(|&i| x[i].is_finite()).collect();
    order.sort_by(|&a, &b| x[a].total_cmp(&x[b]).then(a.cmp(&b)));
    order.truncate(k);
    order
}

/// How many of the `k` smallest finite values of `a` are among the `k` smallest finite values of
/// `b` (ties by index): candidates that did not end ok are never among the best.
pub fn top_overlap(a: &[f64], b: &[f64], k: usize) -> usize {
    let best_b = best_k(b, k);
    best_k(a, k).iter().filter(|i| best_b.contains(i)).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ties_share_their_mean_rank() {
        assert_eq!(
            ranks(&[3.0, 1.0, 3.0, f64::INFINITY, 2.0, f64::INFINITY]),
            vec![3.5, 1.0, 3.5, 5.5, 2.0, 5.5]
        );
    }

    #[test]
    fn spearman_without_ties_is_the_d_squared_formula() {
        // ρ = 1 − 6 Σ d² / (n (n² − 1)) when no values tie: an identity with Pearson of ranks.
        let a = [0.3, 1.7, -2.0, 5.5, 4.0, 0.9, 2.2, -0.1];
        let b = [1.0, 0.2, -1.0, 9.0, 3.0, 2.5, 0.5, 0.1];
        let (ra, rb) = (ranks(&a), ranks(&b));
        let n = a.len() as f64;
        let d2: f64 = ra.iter().zip(&rb).map(|(x, y)| (x - y) * (x - y)).sum();
        let formula = 1.0 - 6.0 * d2 / (n * (n * n - 1.0));
        assert!((spearman(&a, &b) - formula).abs() < 1e-12);
        // A monotone map keeps every rank; reversing the order negates ρ.
        let cubed: Vec<f64> = a.iter().map(|x| x * x * x + 7.0).collect();
        assert!((spearman(&a, &cubed) - 1.0).abs() < 1e-12);
        let negated: Vec<f64> = a.iter().map(|x| -x).collect();
        assert!((spearman(&a, &negated) + 1.0).abs() < 1e-12);
    }

    #[test]
    fn overlap_and_best_rank() {
        let reference = [5.0, 1.0, 4.0, 2.0, 3.0, f64::INFINITY];
        let cheap = [5.0, 2.0, 1.0, 3.0, 4.0, f64::INFINITY];
        // Best 2: reference {1, 3}, cheap {2, 1}: one shared.
        assert_eq!(top_overlap(&reference, &cheap, 2), 1);
        let a = Agreement::of(&reference, &cheap, 2);
        // The cheap scheme's best (index 2) is the reference's 4th.
        assert_eq!((a.overlap, a.best_rank, a.top), (1, Some(4), 2));
        assert!(!a.screens());
        let same = Agreement::of(&reference, &reference, 3);
        assert_eq!((same.overlap, same.best_rank), (3, Some(1)));
        assert!((same.spearman - 1.0).abs() < 1e-12 && same.screens());
        // A scheme under which every candidate diverges selects none: no overlap, no best, and
        // ρ is undefined (its E has no spread).
        let diverged = [f64::INFINITY; 6];
        let d = Agreement::of(&reference, &diverged, 2);
        assert_eq!((d.overlap, d.best_rank), (0, None));
        assert!(d.spearman.is_nan() && !d.screens());
    }
}
