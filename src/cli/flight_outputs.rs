//! The flight outputs of `fly`: the verified f64 flight ([`wingfarm::synth::Synth::record`])
//! written by [`wingfarm::export::write_flight_outputs`] (flight.csv, flight.glb, PNG plots).

use std::path::Path;

use wingfarm::export::{FlightRecord, write_flight_outputs};
use wingfarm::scene::Flight;

use super::CliError;

/// Writes the flight outputs into `dir`; returns the file names written.
pub fn write(dir: &Path, flight: &Flight, record: &FlightRecord) -> Result<Vec<String>, CliError> {
    let written = write_flight_outputs(dir, &flight.flyer, &flight.path, record)
        .map_err(|e| CliError::Other(anyhow::anyhow!("cannot write the flight outputs: {e}")))?;
    Ok(written
        .iter()
        .map(|p| {
            p.file_name().map_or_else(
                || p.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            )
        })
        .collect())
}
