//! The one error type of scene loading: a message pinned to a file, line, column and key path.

use std::fmt;

/// An error in a scene file, located in the source.
///
/// `Display` writes `FILE:LINE:COLUMN: KEY: MESSAGE`, e.g.
/// `scenes/birds/eagle.toml:42:8: link[3].mass: mass must be positive, got -1`.
/// When no key applies (a TOML syntax error) the `KEY: ` part is left out; when the file could not
/// be read at all, `line` and `column` are 0 and only `FILE: MESSAGE` is written.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneError {
    /// File name as given to [`crate::scene::load`] / [`crate::scene::load_str`].
    pub file: String,
    /// 1-based line of the offending value (or key, or table header); 0 when the file was unreadable.
    pub line: usize,
    /// 1-based column in characters; 0 when the file was unreadable.
    pub column: usize,
    /// Key path in the document, e.g. `link[3].joint[0].limits` (0-based indices, `[[link]]`
    /// tables counted in file order); empty for syntax errors.
    pub key: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            return write!(f, "{}: {}", self.file, self.message);
        }
        write!(f, "{}:{}:{}: ", self.file, self.line, self.column)?;
        if !self.key.is_empty() {
            write!(f, "{}: ", self.key)?;
        }
        f.write_str(&self.message)
    }
}

impl std::error::Error for SceneError {}

/// A semantic problem before it is located: the key path it concerns and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Issue {
    pub path: String,
    pub message: String,
}

impl Issue {
    pub(crate) fn new(path: impl Into<String>, message: impl Into<String>) -> Self {
        Issue {
            path: path.into(),
            message: message.into(),
        }
    }
}
