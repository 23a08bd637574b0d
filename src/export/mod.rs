//! Exporters: trajectory CSV, MJCF.

pub mod csv;
pub mod mjcf;
