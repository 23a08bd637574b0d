//! Wingbeat parameter files (`U.toml`): a flat table of the 27 normalised parameters of
//! [`WingbeatParams`], each a number in [0, 1], e.g. `dihedral_l_up = 0.8`. Every problem is a
//! located [`SceneError`] (unknown, duplicate or missing names, non-numbers, values outside
//! [0, 1]; a missing name is reported at line 1).

use std::path::Path;

use toml_edit::{Document, Item, Value};

use super::SceneError;
use super::locate::line_col;
use crate::wingbeat::{N_PARAMS, WingbeatParams};

/// Reads a parameter file. Errors name `path` as given.
pub fn load_params(path: &Path) -> Result<WingbeatParams, SceneError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| SceneError {
        file: file.clone(),
        line: 0,
        column: 0,
        key: String::new(),
        message: format!("cannot read parameter file: {e}"),
    })?;
    load_params_str(&text, &file)
}

/// Parses parameter-file text; `file_name` is used only in error messages.
pub fn load_params_str(text: &str, file_name: &str) -> Result<WingbeatParams, SceneError> {
    let at = |offset: usize, key: &str, message: String| {
        let (line, column) = line_col(text, offset);
        SceneError {
            file: file_name.to_string(),
            line,
            column,
            key: key.to_string(),
            message,
        }
    };
    let doc = Document::parse(text).map_err(|e| {
        let offset = e.span().map_or(0, |s| s.start);
        at(offset, "", e.message().trim().to_string())
    })?;
    let mut values = [f64::NAN; N_PARAMS];
    for (key, item) in doc.as_table().iter() {
        let key_span = doc
            .as_table()
            .key(key)
            .and_then(|k| k.span())
            .map_or(0, |s| s.start);
        let Some(i) = WingbeatParams::index_of(key) else {
            return Err(at(
                key_span,
                key,
                format!(
                    "unknown wingbeat parameter (expected one of: {})",
                    WingbeatParams::names().join(", ")
                ),
            ));
        };
        let (x, span) = match item {
            Item::Value(Value::Float(f)) => (*f.value(), f.span()),
            Item::Value(Value::Integer(n)) => (*n.value() as f64, n.span()),
            Item::Value(v) => {
                return Err(at(
                    v.span().map_or(key_span, |s| s.start),
                    key,
                    format!("expected a number in [0, 1], found {}", v.type_name()),
                ));
            }
            _ => {
                return Err(at(key_span, key, "expected a number in [0, 1]".into()));
            }
        };
        let offset = span.map_or(key_span, |s| s.start);
        if !(0.0..=1.0).contains(&x) {
            return Err(at(
                offset,
                key,
                format!("wingbeat parameters are normalised to [0, 1], got {x}"),
            ));
        }
        values[i] = x;
    }
    if let Some(i) = values.iter().position(|x| x.is_nan()) {
        return Err(at(
            0,
            WingbeatParams::names()[i],
            format!(
                "wingbeat parameter `{}` is missing (a parameter file gives all {N_PARAMS}; \
                 `wingfarm params FLIGHT --default` prints a complete one)",
                WingbeatParams::names()[i]
            ),
        ));
    }
    Ok(WingbeatParams { values })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_and_locates() {
        let text = WingbeatParams::neutral().to_toml_string();
        assert_eq!(
            load_params_str(&text, "u.toml").unwrap(),
            WingbeatParams::neutral()
        );
        let bad = text.replace("duration = 0.5", "duration = 1.5");
        let line = bad.lines().position(|l| l.starts_with("duration")).unwrap() + 1;
        let e = load_params_str(&bad, "u.toml").unwrap_err();
        assert_eq!((e.line, e.column, e.key.as_str()), (line, 12, "duration"));
        let e = load_params_str(&format!("{text}wingspan = 1\n"), "u.toml").unwrap_err();
        assert_eq!((e.key.as_str(), e.column), ("wingspan", 1));
        let e = load_params_str("duration = \"x\"\n", "u.toml").unwrap_err();
        assert_eq!((e.line, e.column), (1, 12));
        let e = load_params_str("duration = 0.5\n", "u.toml").unwrap_err();
        assert!(e.message.contains("missing"), "{e}");
        // A NaN is outside [0, 1] too.
        let e =
            load_params_str(&text.replace("duration = 0.5", "duration = nan"), "u").unwrap_err();
        assert_eq!(e.key, "duration");
    }
}
