//! Database specs (`scenes/databases/*.toml`, format in docs/database.md): a flight scene (bird,
//! dt, integrator, weights, `[optimize]`), the box of situations — a range per varied
//! [`Feature`] —, the number of entries, a seed, how many entries are optimized together and how
//! new entries are started. Errors are [`SceneError`]s located in the spec file.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::features::{Feature, N_FEATURES};
use crate::reference::Scheme;
use crate::scene::{LocatedToml, SceneError};

/// A validated database spec.
#[derive(Clone, Debug)]
pub struct DbSpec {
    /// The spec file as given.
    pub file: PathBuf,
    /// Its text (stored in the database; its SHA-256 identifies the database).
    pub text: String,
    /// The flight scene, resolved against the spec's folder.
    pub scene: PathBuf,
    /// Entries to build (`--entries` overrides).
    pub entries: usize,
    pub seed: u64,
    /// Entries optimized together: each generation of all of them is one mixed batch.
    pub wave: usize,
    /// A new entry starts from the inverse-distance interpolation of this many nearest entries of
    /// earlier waves (0: from the scene's start guess, as `fly`'s first wingbeat).
    pub warm_start: usize,
    /// The pure-pursuit target, in wingbeats of travel ahead (see [`super::features`]).
    pub lookahead: f64,
    /// Optimizer overrides of the scene's `[optimize.population]`.
    pub population: Option<usize>,
    pub budget: Option<usize>,
    /// `screen = "INTEGRATOR:DT"`: the entries' optimizations score with this cheaper scheme
    /// (overrides the scene's `[optimize] screen`); winners are verified at the scene's scheme.
    pub screen: Option<Scheme>,
    /// The varied features with their [lo, hi]: offsets from the settled state's value for state
    /// features, absolute for demands; the others keep the settled state's value (state
    /// features) or 0 (demands).
    pub ranges: Vec<(Feature, f64, f64)>,
    /// The state features whose range is absolute (`about = "zero"` in the file) rather than
    /// an offset from the settled state: e.g. a roll rate box symmetric about 0 where the
    /// settled wingbeat ends rolling.
    pub absolute: Vec<Feature>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecFile {
    scene: String,
    entries: usize,
    #[serde(default)]
    seed: u64,
    #[serde(default = "default_wave")]
    wave: usize,
    #[serde(default = "default_warm_start")]
    warm_start: usize,
    #[serde(default = "default_lookahead")]
    lookahead: f64,
    population: Option<usize>,
    budget: Option<usize>,
    screen: Option<Scheme>,
    #[serde(default)]
    feature: Vec<FeatureFile>,
}

fn default_wave() -> usize {
    64
}
fn default_warm_start() -> usize {
    4
}
fn default_lookahead() -> f64 {
    2.0
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FeatureFile {
    key: String,
    range: [f64; 2],
    /// What a state feature's range is measured from: "settled" (default) or "zero".
    about: Option<String>,
}

/// Most entries of one database (Sobol' indices are u32; the sequence is used far below this).
pub const MAX_ENTRIES: usize = 1 << 20;

impl DbSpec {
    /// Reads and validates the spec at `path`.
    pub fn load(path: &Path) -> Result<Self, SceneError> {
        let text = crate::scene::read_located(path, "database spec")?;
        Self::parse(&text, path)
    }

    /// Validates spec text as if read from `path` (which anchors `scene`).
    pub fn parse(text: &str, path: &Path) -> Result<Self, SceneError> {
        let doc = LocatedToml::parse(text, &path.display().to_string())?;
        let f: SpecFile = doc.deserialize()?;
        let scene = path.parent().unwrap_or(Path::new("")).join(&f.scene);
        if !scene.is_file() {
            return Err(doc.error(
                "scene",
                format!("cannot read flight scene {}", scene.display()),
            ));
        }
        if f.entries == 0 || f.entries > MAX_ENTRIES {
            return Err(doc.error(
                "entries",
                format!("entries must lie in [1, {MAX_ENTRIES}], got {}", f.entries),
            ));
        }
        if f.wave == 0 {
            return Err(doc.error("wave", "wave must be at least 1"));
        }
        if !(f.lookahead.is_finite() && f.lookahead > 0.0) {
            return Err(doc.error(
                "lookahead",
                "lookahead must be a positive number of wingbeats",
            ));
        }
        if f.population == Some(0) {
            return Err(doc.error("population", "population must be at least 1"));
        }
        if f.budget == Some(0) {
            return Err(doc.error("budget", "budget must be at least 1"));
        }
        if f.feature.is_empty() {
            return Err(doc.error(
                "feature",
                format!("give at least one [[feature]] (keys: {})", Feature::help()),
            ));
        }
        let mut ranges: Vec<(Feature, f64, f64)> = Vec::new();
        let mut absolute = Vec::new();
        for (i, a) in f.feature.iter().enumerate() {
            let at = |k: &str| format!("feature[{i}].{k}");
            let key = Feature::parse(&a.key).ok_or_else(|| {
                doc.error(
                    &at("key"),
                    format!(
                        "unknown feature `{}` (expected one of {})",
                        a.key,
                        Feature::help()
                    ),
                )
            })?;
            if ranges.iter().any(|r| r.0 == key) {
                return Err(doc.error(&at("key"), format!("feature `{}` is given twice", a.key)));
            }
            let [lo, hi] = a.range;
            if !(lo.is_finite() && hi.is_finite()) || lo >= hi {
                return Err(doc.error(
                    &at("range"),
                    format!("need finite lo < hi, got [{lo}, {hi}]"),
                ));
            }
            match (a.about.as_deref(), key.is_demand()) {
                (None, _) | (Some("zero"), true) => {}
                (Some("zero"), false) => absolute.push(key),
                (Some("settled"), false) => {}
                (Some("settled"), true) => {
                    return Err(doc.error(
                        &at("about"),
                        "a demand's range is absolute: about = \"settled\" applies to state features only",
                    ));
                }
                (Some(other), _) => {
                    return Err(doc.error(
                        &at("about"),
                        format!("unknown about = \"{other}\" (expected \"settled\" or \"zero\")"),
                    ));
                }
            }
            // State features are offsets from the settled state unless `about = "zero"`.
            let bad = match key {
                Feature::Climb | Feature::Pitch | Feature::DemandClimb
                    if lo < -60.0 || hi > 60.0 =>
                {
                    Some("climb and pitch ranges must lie within ±60°")
                }
                Feature::Roll if lo < -80.0 || hi > 80.0 => {
                    Some("roll ranges must lie within ±80°")
                }
                _ => None,
            };
            if let Some(m) = bad {
                return Err(doc.error(&at("range"), m));
            }
            ranges.push((key, lo, hi));
        }
        ranges.sort_by_key(|r| r.0.index());
        debug_assert!(ranges.len() <= N_FEATURES);
        Ok(DbSpec {
            file: path.to_path_buf(),
            text: text.to_string(),
            scene,
            entries: f.entries,
            seed: f.seed,
            wave: f.wave,
            warm_start: f.warm_start,
            lookahead: f.lookahead,
            population: f.population,
            budget: f.budget,
            screen: f.screen,
            ranges,
            absolute,
        })
    }

    /// SHA-256 of the spec text, lower-case hex.
    pub fn sha256(&self) -> String {
        crate::store::sha256_hex(self.text.as_bytes())
    }
}
