//! Writing output files safely: every file is written to a temporary name in the same folder
//! and renamed when complete, so a failed or killed run never leaves half a file under the
//! real name, and an existing file is replaced only by a complete one.

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// An output file could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct OutputError {
    /// The file.
    pub path: PathBuf,
    /// The cause.
    #[source]
    pub source: io::Error,
}

/// Creates `dir` (and parents).
pub fn ensure_dir(dir: &Path) -> Result<(), OutputError> {
    fs::create_dir_all(dir).map_err(|source| OutputError { path: dir.to_owned(), source })
}

/// Temporary name used while `path` is being written.
pub fn temp_name(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.partial"))
}

/// Writes `bytes` to `path` atomically (temporary file, flush, rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Streams into `path` atomically: `fill` writes through a buffered writer to a temporary
/// file, which is synced and renamed over `path` only if `fill` succeeds.
pub fn write_atomic_with(path: &Path, fill: impl FnOnce(&mut dyn Write) -> io::Result<()>) -> Result<(), OutputError> {
    let tmp = temp_name(path);
    let err = |source| OutputError { path: path.to_owned(), source };
    let result = (|| {
        let file = fs::File::create(&tmp)?;
        let mut w = io::BufWriter::with_capacity(1 << 16, file);
        fill(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.map_err(err)
}

/// A file being streamed under a temporary name; [`AtomicFile::commit`] renames it into
/// place. Dropped without commit, the temporary file is removed and any earlier file under
/// the real name is left untouched.
#[derive(Debug)]
pub struct AtomicFile {
    final_path: PathBuf,
    tmp_path: PathBuf,
    writer: Option<io::BufWriter<fs::File>>,
}

impl AtomicFile {
    /// Starts writing `path` (as `.<name>.partial` beside it).
    pub fn create(path: &Path) -> Result<Self, OutputError> {
        let tmp_path = temp_name(path);
        let file = fs::File::create(&tmp_path).map_err(|source| OutputError { path: path.to_owned(), source })?;
        Ok(Self { final_path: path.to_owned(), tmp_path, writer: Some(io::BufWriter::with_capacity(1 << 17, file)) })
    }

    /// The writer.
    pub fn writer(&mut self) -> &mut dyn Write {
        self.writer.as_mut().expect("writer present until commit")
    }

    /// Maps an I/O error to an [`OutputError`] naming this file.
    pub fn error(&self, source: io::Error) -> OutputError {
        OutputError { path: self.final_path.clone(), source }
    }

    /// Flushes, syncs and renames the file into place.
    pub fn commit(mut self) -> Result<PathBuf, OutputError> {
        let w = self.writer.take().expect("writer present until commit");
        let result = (|| {
            let file = w.into_inner().map_err(|e| e.into_error())?;
            file.sync_all()?;
            fs::rename(&self.tmp_path, &self.final_path)
        })();
        match result {
            Ok(()) => Ok(self.final_path.clone()),
            Err(source) => Err(OutputError { path: self.final_path.clone(), source }),
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.writer.take().is_some() {
            let _ = fs::remove_file(&self.tmp_path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_only_when_complete() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.csv");
        write_atomic(&p, b"first").unwrap();
        let failed = write_atomic_with(&p, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("boom"))
        });
        assert!(failed.is_err());
        assert_eq!(fs::read(&p).unwrap(), b"first");
        assert!(!temp_name(&p).exists());
        write_atomic(&p, b"second").unwrap();
        {
            let mut f = AtomicFile::create(&p).unwrap();
            f.writer().write_all(b"dropped").unwrap();
        }
        assert_eq!(fs::read(&p).unwrap(), b"second");
        assert!(!temp_name(&p).exists());
        let mut f = AtomicFile::create(&p).unwrap();
        f.writer().write_all(b"third").unwrap();
        f.commit().unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"third");
    }
}
