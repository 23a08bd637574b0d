//! The output files of a synthesized flight, written into one folder: `flight.csv`
//! ([`super::flight_csv`]), `flight.glb` ([`super::gltf`]) and the plots `trajectory.png`,
//! `speed_altitude.png`, `terms.png` ([`super::plots`]). Each appears only when complete
//! ([`super::atomic`]).

use std::path::{Path, PathBuf};

use crate::aero::{AeroError, Feathers};
use crate::objective;
use crate::scene::Flyer;

use super::atomic::{AtomicFile, write_atomic};
use super::flight_csv::write_flight_csv;
use super::gltf::{GltfOptions, flight_glb};
use super::plots::{speed_altitude_png, terms_png, trajectory_png};
use super::record::{FlightRecord, sample_path};

/// Errors of writing flight outputs.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// Creating, writing or moving a file (the message names it).
    #[error(transparent)]
    Io(#[from] std::io::Error),
    #[error("cannot write CSV: {0}")]
    Csv(#[from] csv::Error),
    #[error("cannot encode PNG: {0}")]
    Png(#[from] png::EncodingError),
    #[error("cannot encode glTF JSON: {0}")]
    Json(#[from] serde_json::Error),
    #[error("cannot draw {file}: {message}")]
    Plot { file: &'static str, message: String },
    #[error("cannot compile the flyer's feathers: {0}")]
    Aero(#[from] AeroError),
    /// The record does not fit the flyer (or a setting is out of range).
    #[error("invalid flight record: {0}")]
    Record(String),
}

/// Settings of [`write_flight_outputs_with`].
#[derive(Clone, Debug, PartialEq)]
pub struct OutputOptions {
    pub gltf: GltfOptions,
    /// Points of the desired path drawn in `trajectory.png` (default 500).
    pub path_points: usize,
}

impl Default for OutputOptions {
    fn default() -> Self {
        Self {
            gltf: GltfOptions::default(),
            path_points: 500,
        }
    }
}

/// [`write_flight_outputs_with`] with the default settings.
pub fn write_flight_outputs(
    dir: &Path,
    flyer: &Flyer,
    path: &objective::Path,
    record: &FlightRecord,
) -> Result<Vec<PathBuf>, ExportError> {
    write_flight_outputs_with(dir, flyer, path, record, &OutputOptions::default())
}

/// Writes `flight.csv`, `flight.glb`, `trajectory.png`, `speed_altitude.png` and `terms.png`
/// of `record` (a flight of `flyer` along the desired `path`) into `dir`, creating it if needed;
/// returns the paths written, in that order. The record is checked first: an invalid one
/// writes nothing.
pub fn write_flight_outputs_with(
    dir: &Path,
    flyer: &Flyer,
    path: &objective::Path,
    record: &FlightRecord,
    opts: &OutputOptions,
) -> Result<Vec<PathBuf>, ExportError> {
    let model = &flyer.model;
    let feathers = match &flyer.aero {
        Some(spec) => spec.compile::<f64>(model)?.feathers,
        None => Feathers::default(),
    };
    record.check(model, &feathers)?;
    std::fs::create_dir_all(dir).map_err(|e| {
        std::io::Error::new(
            e.kind(),
            format!("cannot create output folder {}: {e}", dir.display()),
        )
    })?;
    let trunk = record.trunk_track(model);
    let times: Vec<f64> = record.samples.iter().map(|s| s.t).collect();
    let mut written = Vec::new();

    let csv_path = dir.join("flight.csv");
    let mut file = AtomicFile::create(&csv_path)?;
    write_flight_csv(file.writer(), model, &feathers, record)?;
    file.commit()?;
    written.push(csv_path);

    let files = [
        (
            "flight.glb",
            flight_glb(model, &feathers, record, &opts.gltf)?,
        ),
        (
            "trajectory.png",
            trajectory_png(&sample_path(path, opts.path_points), &trunk)?,
        ),
        ("speed_altitude.png", speed_altitude_png(&times, &trunk)?),
        ("terms.png", terms_png(&record.wingbeats)?),
    ];
    for (name, bytes) in files {
        let dest = dir.join(name);
        write_atomic(&dest, &bytes)?;
        written.push(dest);
    }
    Ok(written)
}
