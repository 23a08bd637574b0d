//! Exporters: trajectory CSV, MJCF; files written atomically.

pub mod atomic;
pub mod csv;
pub mod mjcf;
