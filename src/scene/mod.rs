//! Scene files (TOML): schema, parsing, validation with file:line:column errors, compilation to a
//! [`Model`].
//!
//! The format is documented in `docs/scene-format.md`. Pipeline:
//! source → `toml_edit` document (spans) + serde [`schema::SceneFile`] → checks and
//! compilation ([`compile`]) → [`Model`]. Every error is a [`SceneError`] located at the offending
//! value (or, for a missing key, at its table).
//!
//! A bird file may carry flight sections (`[aero]`, `[wingbeat]`, `[weights]`, `[muscles]`): [`load_flyer`]
//! returns them with the model as a [`Flyer`]; [`load`] returns the model alone. Flight scenes
//! (`scenes/flights/`, a bird file plus initial state, path, wind and time step) are read by
//! [`flight::load_flight`]; wingbeat parameter files by [`params_file::load_params`].

mod compile;
mod error;
pub mod flight;
mod locate;
pub mod muscles;
pub mod params_file;
pub mod scale;
pub mod schema;
mod sections;
pub mod sim_scene;
pub mod synth_settings;
mod validate;

use std::path::Path;

pub use error::SceneError;
pub use flight::{Flight, load_flight, load_flight_str};
pub use locate::{LocatedToml, read_located};
pub use muscles::MuscleSet;
pub use params_file::{load_params, load_params_str};
pub use sim_scene::{SimScene, is_flight};
pub use synth_settings::{FailureSettings, SynthSettings, VerifySettings};

use crate::aero::AeroSpec;
use crate::model::Model;
use crate::objective::Weights;
use crate::wingbeat::WingbeatConfig;

/// A compiled bird with its flight sections: what a flight is simulated and scored with.
#[derive(Clone, Debug)]
pub struct Flyer {
    /// The compiled skeleton.
    pub model: Model,
    /// `[aero]`, validated against `model` (compile it with [`AeroSpec::compile`]); `None`: no
    /// aerodynamics.
    pub aero: Option<AeroSpec>,
    /// `[wingbeat]`, validated; `None`: no wingbeat controller (e.g. prescribed kinematics).
    pub wingbeat: Option<WingbeatConfig>,
    /// `[weights]`, or the default ([`Weights::default`], the eagle's) when absent.
    pub weights: Weights,
    /// `[muscles]`, validated and compiled; `None`: the flyer has no muscles.
    pub muscles: Option<MuscleSet>,
}

/// Reads, validates and compiles the scene file at `path`. Errors name `path` as given.
pub fn load(path: &Path) -> Result<Model, SceneError> {
    load_flyer(path).map(|f| f.model)
}

/// Validates and compiles scene text; `file_name` is used only in error messages.
pub fn load_str(source: &str, file_name: &str) -> Result<Model, SceneError> {
    load_flyer_str(source, file_name).map(|f| f.model)
}

/// Reads a bird file with its flight sections. Errors name `path` as given.
pub fn load_flyer(path: &Path) -> Result<Flyer, SceneError> {
    let file = path.display().to_string();
    let source = std::fs::read_to_string(path).map_err(|e| SceneError {
        file: file.clone(),
        line: 0,
        column: 0,
        key: String::new(),
        message: format!("cannot read scene file: {e}"),
    })?;
    load_flyer_str(&source, &file)
}

/// Validates and compiles bird-file text with its flight sections.
pub fn load_flyer_str(source: &str, file_name: &str) -> Result<Flyer, SceneError> {
    let at = |offset: usize, key: String, message: String| {
        let (line, column) = locate::line_col(source, offset);
        SceneError {
            file: file_name.to_string(),
            line,
            column,
            key,
            message,
        }
    };
    // Syntax first, with the span-preserving document used to locate every later error.
    let doc = toml_edit::Document::parse(source).map_err(|e| {
        let offset = e.span().map_or(0, |s| s.start);
        at(offset, String::new(), e.message().trim().to_string())
    })?;
    let scene: schema::SceneFile = toml::from_str(source).map_err(|e| {
        let offset = e.span().map_or(0, |s| s.start);
        at(
            offset,
            locate::path_at(&doc, offset),
            e.message().trim().to_string(),
        )
    })?;
    let locate_issue = |issue: error::Issue| {
        let span = locate::span_of_path(&doc, &issue.path);
        at(span.start, issue.path, issue.message)
    };
    let model = compile::compile(&scene).map_err(locate_issue)?;
    if let Some(a) = &scene.aero {
        sections::aero(a, &model).map_err(locate_issue)?;
    }
    if let Some(w) = &scene.wingbeat {
        sections::wingbeat(w, &model).map_err(locate_issue)?;
    }
    let weights = scene.weights.clone().unwrap_or_default();
    sections::weights(&weights).map_err(locate_issue)?;
    let muscles = match &scene.muscles {
        Some(m) => Some(muscles::compile(m, &model).map_err(locate_issue)?),
        None => None,
    };
    Ok(Flyer {
        model,
        aero: scene.aero,
        wingbeat: scene.wingbeat,
        weights,
        muscles,
    })
}
