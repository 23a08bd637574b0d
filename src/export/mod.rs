//! Exporters: trajectory CSV, MJCF.
