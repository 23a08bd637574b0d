//! Output files that appear only when complete: written to a temporary file in the same folder and
//! renamed over the destination at the end. A failed or interrupted write leaves no file under the
//! destination name (an interrupted one may leave `.NAME.tmp-PID` behind).
//!
//! Errors are [`std::io::Error`]s whose message names the file and the failed action
//! ("cannot create …: cause"), keeping the original error kind.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// `e` with "`action` `path`: " in front of its message.
fn with_path(e: io::Error, action: &str, path: &Path) -> io::Error {
    io::Error::new(e.kind(), format!("{action} {}: {e}", path.display()))
}

/// A file being written; [`AtomicFile::commit`] moves it into place, dropping it deletes it.
pub struct AtomicFile {
    tmp: PathBuf,
    dest: PathBuf,
    file: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Opens a temporary file beside `dest`.
    pub fn create(dest: &Path) -> io::Result<Self> {
        let name = dest.file_name().ok_or_else(|| {
            io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("output path {} has no file name", dest.display()),
            )
        })?;
        let tmp = dest.with_file_name(format!(
            ".{}.tmp-{}",
            name.to_string_lossy(),
            std::process::id()
        ));
        let file = File::create(&tmp).map_err(|e| with_path(e, "cannot create", &tmp))?;
        Ok(AtomicFile {
            tmp,
            dest: dest.to_path_buf(),
            file: Some(BufWriter::new(file)),
        })
    }

    /// The writer.
    pub fn writer(&mut self) -> &mut BufWriter<File> {
        self.file.as_mut().expect("open until commit")
    }

    /// Flushes, syncs and renames the file to its destination.
    pub fn commit(mut self) -> io::Result<()> {
        let file = self.file.take().expect("open until commit");
        let cannot_write = |e| with_path(e, "cannot write", &self.tmp);
        let file = file
            .into_inner()
            .map_err(|e| cannot_write(e.into_error()))?;
        file.sync_all().map_err(cannot_write)?;
        drop(file);
        std::fs::rename(&self.tmp, &self.dest)
            .map_err(|e| with_path(e, "cannot move output to", &self.dest))
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Writes `bytes` to `dest` atomically.
pub fn write_atomic(dest: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut f = AtomicFile::create(dest)?;
    f.writer()
        .write_all(bytes)
        .map_err(|e| with_path(e, "cannot write", dest))?;
    f.commit()
}
