//! Sweep specs (`sweeps/*.toml`, format in docs/sweeps.md): a flight scene, a sampler, the number
//! of points, a seed and the axes. Errors are [`SceneError`]s located in the spec file.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::scene::{LocatedToml, SceneError};
use crate::wingbeat::WingbeatParams;

/// How the points of a sweep are placed in the unit cube of its axes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SamplerKind {
    /// Every combination of the levels: `points` evenly spaced values per `range` axis (ends
    /// included), the given ones per `levels` axis; the last axis varies fastest.
    Grid,
    /// Independent uniform points.
    Random,
    /// Latin hypercube: each axis cut into `points` strata, one point in each.
    Lhs,
    /// Owen-scrambled Sobol' sequence; `points` a power of two.
    Sobol,
    /// Saltelli's design for Sobol' indices: `points` (a power of two) base rows, each giving
    /// d + 2 points (A, B and A with axis i from B).
    Saltelli,
}

/// What an axis sets.
#[derive(Clone, Debug, PartialEq)]
pub enum AxisKey {
    /// Wingbeat parameter (index into [`WingbeatParams`]), in [0, 1].
    Param(usize),
    /// Initial speed along the initial direction of motion, m/s.
    InitialSpeed,
    /// Initial climb angle of the velocity above the horizontal, degrees (heading kept).
    InitialClimb,
    /// Initial trunk pitch, degrees (roll and yaw kept; the world velocity kept).
    InitialPitch,
    /// Initial trunk roll, degrees.
    InitialRoll,
    /// Steady wind component (0 = x, 1 = y, 2 = z), world, m/s.
    WindUniform(usize),
    /// Every body's mass and inertia × this factor (`levels` only: one flyer per level).
    MassScale,
    /// The wings' span × this factor, geometrically similar, mass kept ([`crate::scene::scale`];
    /// `levels` only: one flyer per level).
    SpanScale,
}

impl AxisKey {
    /// The keys an axis may name, for the error message.
    pub const HELP: &'static str = "params.NAME (one of the 27 wingbeat parameters), initial.speed, \
        initial.climb, initial.pitch, initial.roll, wind.uniform.x|y|z, flyer.mass_scale, flyer.span_scale";

    pub fn parse(key: &str) -> Option<Self> {
        if let Some(name) = key.strip_prefix("params.") {
            return WingbeatParams::index_of(name).map(AxisKey::Param);
        }
        Some(match key {
            "initial.speed" => AxisKey::InitialSpeed,
            "initial.climb" => AxisKey::InitialClimb,
            "initial.pitch" => AxisKey::InitialPitch,
            "initial.roll" => AxisKey::InitialRoll,
            "wind.uniform.x" => AxisKey::WindUniform(0),
            "wind.uniform.y" => AxisKey::WindUniform(1),
            "wind.uniform.z" => AxisKey::WindUniform(2),
            "flyer.mass_scale" => AxisKey::MassScale,
            "flyer.span_scale" => AxisKey::SpanScale,
            _ => return None,
        })
    }

    /// Whether the axis changes the flyer (and so its GPU kernels).
    pub fn is_flyer(&self) -> bool {
        matches!(self, AxisKey::MassScale | AxisKey::SpanScale)
    }
}

/// The values an axis takes.
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    /// [lo, hi], lo < hi.
    Range(f64, f64),
    /// Given levels (at least one).
    Levels(Vec<f64>),
}

/// One axis of a sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// As written in the spec; also its column in the results.
    pub name: String,
    pub key: AxisKey,
    pub values: Values,
}

impl Axis {
    /// The value at u ∈ [0, 1): lo + (hi − lo)·u, or level ⌊u·L⌋.
    pub fn at(&self, u: f64) -> f64 {
        match &self.values {
            Values::Range(lo, hi) => lo + (hi - lo) * u,
            Values::Levels(l) => l[((u * l.len() as f64) as usize).min(l.len() - 1)],
        }
    }

    /// Levels of this axis in a grid of `points` values per range.
    pub fn grid_levels(&self, points: usize) -> Vec<f64> {
        match &self.values {
            Values::Levels(l) => l.clone(),
            Values::Range(lo, hi) if points == 1 => vec![0.5 * (lo + hi)],
            Values::Range(lo, hi) => (0..points)
                .map(|k| lo + (hi - lo) * k as f64 / (points - 1) as f64)
                .collect(),
        }
    }

    /// The distinct levels of a flyer axis (each one flyer), in order of first appearance;
    /// empty for a range.
    pub fn flyer_levels(&self) -> Vec<f64> {
        let mut out: Vec<f64> = Vec::new();
        if let Values::Levels(l) = &self.values {
            for &x in l {
                if !out.iter().any(|y| y.to_bits() == x.to_bits()) {
                    out.push(x);
                }
            }
        }
        out
    }
}

/// A validated sweep spec.
#[derive(Clone, Debug)]
pub struct Spec {
    /// The spec file as given.
    pub file: PathBuf,
    /// Its text (stored in the results; its SHA-256 identifies the sweep).
    pub text: String,
    /// The flight scene, resolved against the spec's folder.
    pub scene: PathBuf,
    pub sampler: SamplerKind,
    /// Points (grid: values per range axis; saltelli: base rows).
    pub points: usize,
    pub seed: u64,
    pub axes: Vec<Axis>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecFile {
    scene: String,
    sampler: SamplerKind,
    points: usize,
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    axis: Vec<AxisFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisFile {
    key: String,
    range: Option<[f64; 2]>,
    levels: Option<Vec<f64>>,
}

/// Most points of one sweep (the index is stored as an SQLite integer and Sobol' indices are u32).
pub const MAX_POINTS: usize = 1 << 31;

impl Spec {
    /// Reads and validates the spec at `path`.
    pub fn load(path: &Path) -> Result<Self, SceneError> {
        let text = crate::scene::read_located(path, "sweep spec")?;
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
        if f.axis.is_empty() {
            return Err(doc.error("axis", "give at least one [[axis]]"));
        }
        let mut axes: Vec<Axis> = Vec::new();
        for (i, a) in f.axis.iter().enumerate() {
            let at = |k: &str| format!("axis[{i}].{k}");
            let key = AxisKey::parse(&a.key).ok_or_else(|| {
                doc.error(
                    &at("key"),
                    format!("unknown axis key `{}` (expected {})", a.key, AxisKey::HELP),
                )
            })?;
            if axes.iter().any(|b| b.name == a.key) {
                return Err(doc.error(&at("key"), format!("axis `{}` is given twice", a.key)));
            }
            let values = match (&a.range, &a.levels) {
                (Some(_), Some(_)) => {
                    return Err(doc.error(&at("levels"), "give either range or levels, not both"));
                }
                (None, None) => {
                    return Err(doc.error(
                        &format!("axis[{i}]"),
                        "give range = [lo, hi] or levels = [...]",
                    ));
                }
                (Some([lo, hi]), None) => {
                    if !(lo.is_finite() && hi.is_finite()) {
                        return Err(doc.error(&at("range"), "range must be finite"));
                    }
                    if lo >= hi {
                        return Err(doc.error(
                            &at("range"),
                            format!("empty or reversed range [{lo}, {hi}]: need lo < hi"),
                        ));
                    }
                    if key.is_flyer() {
                        return Err(doc.error(
                            &at("range"),
                            format!(
                                "{} takes levels (each level is one flyer, its kernels built once)",
                                a.key
                            ),
                        ));
                    }
                    Values::Range(*lo, *hi)
                }
                (None, Some(l)) => {
                    if l.is_empty() {
                        return Err(doc.error(&at("levels"), "levels must not be empty"));
                    }
                    if let Some(x) = l.iter().find(|x| !x.is_finite()) {
                        return Err(
                            doc.error(&at("levels"), format!("levels must be finite, got {x}"))
                        );
                    }
                    Values::Levels(l.clone())
                }
            };
            let (lo, hi) = match &values {
                Values::Range(lo, hi) => (*lo, *hi),
                Values::Levels(l) => (
                    l.iter().copied().fold(f64::INFINITY, f64::min),
                    l.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                ),
            };
            let what = if a.range.is_some() { "range" } else { "levels" };
            match key {
                AxisKey::Param(_) if lo < 0.0 || hi > 1.0 => {
                    return Err(doc.error(
                        &at(what),
                        format!(
                            "{} is a wingbeat parameter: its values must lie in [0, 1], got [{lo}, {hi}]",
                            a.key
                        ),
                    ));
                }
                AxisKey::InitialSpeed if lo < 0.0 => {
                    return Err(doc.error(&at(what), "initial.speed must be ≥ 0 m/s"));
                }
                AxisKey::InitialClimb | AxisKey::InitialPitch if lo < -90.0 || hi > 90.0 => {
                    return Err(doc.error(&at(what), format!("{} must lie in [-90, 90]°", a.key)));
                }
                AxisKey::MassScale | AxisKey::SpanScale if lo <= 0.0 => {
                    return Err(doc.error(&at(what), format!("{} must be > 0", a.key)));
                }
                _ => {}
            }
            axes.push(Axis {
                name: a.key.clone(),
                key,
                values,
            });
            let flyers: usize = axes
                .iter()
                .filter(|a| a.key.is_flyer())
                .map(|a| a.flyer_levels().len())
                .product();
            if flyers > crate::farm::MAX_FLYERS {
                return Err(doc.error(
                    &at("levels"),
                    format!(
                        "the flyer axes make {flyers} flyers (the product of their distinct levels): at most {} flyers (each keeps its own GPU kernels built)",
                        crate::farm::MAX_FLYERS
                    ),
                ));
            }
        }
        if f.points == 0 {
            return Err(doc.error("points", "points must be at least 1"));
        }
        let d = axes.len();
        if matches!(f.sampler, SamplerKind::Sobol | SamplerKind::Saltelli)
            && !f.points.is_power_of_two()
        {
            return Err(doc.error(
                "points",
                format!(
                    "the {} sampler takes a power of two points (its balance properties need it), got {}; e.g. {}",
                    if f.sampler == SamplerKind::Sobol { "sobol" } else { "saltelli" },
                    f.points,
                    f.points.next_power_of_two()
                ),
            ));
        }
        // Dimensions of the Sobol' sequence (sobol_burley::NUM_DIMENSIONS).
        let dims = match f.sampler {
            SamplerKind::Saltelli => 2 * d,
            _ => d,
        };
        if matches!(f.sampler, SamplerKind::Sobol | SamplerKind::Saltelli)
            && dims > sobol_burley::NUM_DIMENSIONS as usize
        {
            return Err(doc.error(
                "axis",
                format!(
                    "the Sobol' sequence has {} dimensions: at most that many axes (saltelli: half)",
                    sobol_burley::NUM_DIMENSIONS
                ),
            ));
        }
        let spec = Spec {
            file: path.to_path_buf(),
            text: text.to_string(),
            scene,
            sampler: f.sampler,
            points: f.points,
            seed: f.seed,
            axes,
        };
        match spec.try_total() {
            Some(n) if n <= MAX_POINTS => Ok(spec),
            _ => Err(doc.error(
                "points",
                format!("the sweep would have more than {MAX_POINTS} points"),
            )),
        }
    }

    fn try_total(&self) -> Option<usize> {
        let d = self.axes.len();
        match self.sampler {
            SamplerKind::Grid => self.axes.iter().try_fold(1usize, |n, a| {
                n.checked_mul(a.grid_levels(self.points).len())
            }),
            SamplerKind::Saltelli => self.points.checked_mul(d + 2),
            _ => Some(self.points),
        }
    }

    /// Points of the whole sweep.
    pub fn total(&self) -> usize {
        self.try_total().expect("checked on load")
    }

    /// SHA-256 of the spec text, lower-case hex.
    pub fn sha256(&self) -> String {
        crate::store::sha256_hex(self.text.as_bytes())
    }
}
