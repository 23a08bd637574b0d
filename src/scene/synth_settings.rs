//! The `[optimize]` table of a flight scene (parsed here with the rest of the file; used by
//! `synth`): how each wingbeat is optimized (the optimizer's own
//! settings, [`crate::optimize`]), how its winners are verified, and when the bird is said not to
//! follow the path. Every field has a default ([`Default`] impls here and in `optimize`), so a
//! scene without `[optimize]` flies with all defaults; `docs/scene-format.md` lists them.

use serde::{Deserialize, Serialize};

use crate::optimize::{AnnealSettings, Method, OptimizeSettings, PaperSettings};
use crate::reference::Scheme;

/// `[optimize]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SynthSettings {
    /// Run seed (default 1). Wingbeat i is optimized with `wingfarm::synth::wingbeat_seed``(seed, i, attempt)`.
    pub seed: u64,
    /// `"population"` (default) or `"paper"`.
    pub method: Method,
    /// `[optimize.population]`: population annealing.
    pub population: AnnealSettings,
    /// `[optimize.paper]`: the paper's sequential simulated annealing.
    pub paper: PaperSettings,
    /// `[optimize.verify]`: the f64 re-simulation of the winners.
    pub verify: VerifySettings,
    /// `[optimize.failure]`: when the bird cannot follow the path.
    pub failure: FailureSettings,
    /// `screen = "INTEGRATOR:DT"`: the optimizer scores candidates with this cheaper scheme
    /// instead of the scene's `dt` and `integrator`; winners are still verified at the scene's
    /// (`verify`: RK4 at dt / substeps). Default: none (the scene's scheme). Measure a scheme's
    /// ranking first (`wingfarm screen`; README, Benchmarks).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub screen: Option<Scheme>,
}

impl Default for SynthSettings {
    fn default() -> Self {
        Self {
            seed: 1,
            method: Method::default(),
            population: AnnealSettings::default(),
            paper: PaperSettings::default(),
            verify: VerifySettings::default(),
            failure: FailureSettings::default(),
            screen: None,
        }
    }
}

/// `[optimize.verify]`: every one of the optimizer's best distinct candidates (its `keep`) is
/// re-simulated by the f64 reference with RK4 and the step dt / `substeps`; the wingbeat accepted
/// is the best verified one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VerifySettings {
    /// Verification steps per scene step (≥ 1; default 2: Δt_verify = dt/2).
    pub substeps: usize,
    /// Largest relative gap |E_opt − E_f64| / E_f64 between the optimizer's E and the verified
    /// one (default 0.25). When every candidate exceeds it, the wingbeat is optimized once more
    /// with another seed; if that fails too, the best verified candidate is accepted with status
    /// `gap_exceeded`, and the run says so.
    pub tolerance: f64,
}

impl Default for VerifySettings {
    fn default() -> Self {
        Self {
            substeps: 2,
            tolerance: 0.25,
        }
    }
}

/// `[optimize.failure]`: the flight stops with "the bird cannot follow" when the accepted
/// (verified) wingbeat ends with any of these, or when every candidate diverged.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FailureSettings {
    /// Largest verified E of a wingbeat (default 1e6).
    pub max_energy: f64,
    /// Largest drop of the trunk's centre of mass below the closest path point, m (default 5).
    pub max_below_path: f64,
    /// Largest distance of the trunk's centre of mass from the closest path point, m (default 20).
    pub max_off_path: f64,
}

impl Default for FailureSettings {
    fn default() -> Self {
        Self {
            max_energy: 1e6,
            max_below_path: 5.0,
            max_off_path: 20.0,
        }
    }
}

impl SynthSettings {
    /// The optimizer's settings.
    pub fn optimizer(&self) -> OptimizeSettings {
        OptimizeSettings {
            method: self.method,
            population: self.population.clone(),
            paper: self.paper.clone(),
        }
    }

    /// How many best distinct candidates the selected method keeps (and verification re-simulates).
    pub fn keep(&self) -> usize {
        match self.method {
            Method::Population => self.population.keep,
            Method::Paper => self.paper.keep,
        }
    }

    /// Checks every range; `Err((key, message))` names the key below `optimize`, e.g.
    /// `("verify.tolerance", "…")`.
    pub fn validate(&self) -> Result<(), (String, String)> {
        self.optimizer().validate().map_err(|m| {
            // The optimizer's messages start with the field path, e.g.
            // "population.budget must be at least 1" or "paper.step = 2 must be in (0, 1]".
            let key: String = m
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == '.')
                .collect();
            let table = match self.method {
                Method::Population => "population",
                Method::Paper => "paper",
            };
            match key.strip_prefix(table).and_then(|k| k.strip_prefix('.')) {
                Some(field) if !field.is_empty() => {
                    let message = m[table.len() + 1..].to_string();
                    (format!("{table}.{field}"), message)
                }
                _ => (table.to_string(), m),
            }
        })?;
        let v = &self.verify;
        if v.substeps == 0 {
            return Err((
                "verify.substeps".into(),
                "substeps must be at least 1".into(),
            ));
        }
        if !(v.tolerance.is_finite() && v.tolerance > 0.0) {
            return Err((
                "verify.tolerance".into(),
                format!("tolerance must be finite and > 0, got {}", v.tolerance),
            ));
        }
        let f = &self.failure;
        for (key, x) in [
            ("failure.max_energy", f.max_energy),
            ("failure.max_below_path", f.max_below_path),
            ("failure.max_off_path", f.max_off_path),
        ] {
            // NaN fails too; +∞ switches the limit off.
            if x.is_nan() || x <= 0.0 {
                return Err((key.into(), format!("must be > 0, got {x}")));
            }
        }
        Ok(())
    }
}
