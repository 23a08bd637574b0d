//! Standard test functions behind [`BatchObjective`], on the CPU: x ∈ [0, 1]^d is mapped to the
//! function's usual domain [lo, hi]^d by y = lo + (hi − lo) x. All have minimum value 0.
//!
//! - Sphere, y ∈ [−5, 5]^d: f(y) = Σ y_k², optimum y = 0.
//! - Rosenbrock, y ∈ [−5, 10]^d: f(y) = Σ_{k<d−1} 100 (y_{k+1} − y_k²)² + (1 − y_k)², optimum
//!   y = 1 (x = 0.4).
//! - Rastrigin, y ∈ [−5.12, 5.12]^d: f(y) = 10 d + Σ (y_k² − 10 cos 2π y_k), optimum y = 0.

use super::{BatchObjective, OptimizeError};

/// Which test function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TestFunction {
    Sphere,
    Rosenbrock,
    Rastrigin,
}

impl TestFunction {
    /// The usual domain [lo, hi] of every coordinate.
    pub fn domain(self) -> (f64, f64) {
        match self {
            TestFunction::Sphere => (-5.0, 5.0),
            TestFunction::Rosenbrock => (-5.0, 10.0),
            TestFunction::Rastrigin => (-5.12, 5.12),
        }
    }

    /// f(y) in the function's own coordinates.
    pub fn value(self, y: &[f64]) -> f64 {
        match self {
            TestFunction::Sphere => y.iter().map(|v| v * v).sum(),
            TestFunction::Rosenbrock => y
                .windows(2)
                .map(|p| 100.0 * (p[1] - p[0] * p[0]).powi(2) + (1.0 - p[0]).powi(2))
                .sum(),
            TestFunction::Rastrigin => y
                .iter()
                .map(|v| v * v - 10.0 * (std::f64::consts::TAU * v).cos() + 10.0)
                .sum(),
        }
    }

    /// f at x ∈ [0, 1]^d (mapped to the domain).
    pub fn at_unit(self, x: &[f64]) -> f64 {
        let (lo, hi) = self.domain();
        let y: Vec<f64> = x.iter().map(|v| lo + (hi - lo) * v).collect();
        self.value(&y)
    }
}

/// A test function of dimension `dim` as a [`BatchObjective`] (sequential, deterministic).
#[derive(Clone, Copy, Debug)]
pub struct TestObjective {
    pub function: TestFunction,
    pub dim: usize,
}

impl BatchObjective for TestObjective {
    fn dim(&self) -> usize {
        self.dim
    }

    fn evaluate(&mut self, xs: &[Vec<f64>]) -> Result<Vec<f64>, OptimizeError> {
        Ok(xs.iter().map(|x| self.function.at_unit(x)).collect())
    }
}
