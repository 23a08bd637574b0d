//! Scene files (TOML): schema, parsing, validation with file:line:column errors, compilation to a Model.
