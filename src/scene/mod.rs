//! Scene files (TOML): schema, parsing, validation with file:line:column errors, compilation to a
//! [`Model`].
//!
//! The format is documented in `docs/scene-format.md`. Pipeline:
//! source → `toml_edit` document (spans) + serde [`schema::SceneFile`] → checks and
//! compilation ([`compile`]) → [`Model`]. Every error is a [`SceneError`] located at the offending
//! value (or, for a missing key, at its table).

mod compile;
mod error;
mod locate;
pub mod schema;
mod validate;

use std::path::Path;

pub use error::SceneError;

use crate::model::Model;

/// Reads, validates and compiles the scene file at `path`. Errors name `path` as given.
pub fn load(path: &Path) -> Result<Model, SceneError> {
    let file = path.display().to_string();
    let source = std::fs::read_to_string(path).map_err(|e| SceneError {
        file: file.clone(),
        line: 0,
        column: 0,
        key: String::new(),
        message: format!("cannot read scene file: {e}"),
    })?;
    load_str(&source, &file)
}

/// Validates and compiles scene text; `file_name` is used only in error messages.
pub fn load_str(source: &str, file_name: &str) -> Result<Model, SceneError> {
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
    compile::compile(&scene).map_err(|issue| {
        let span = locate::span_of_path(&doc, &issue.path);
        at(span.start, issue.path, issue.message)
    })
}
