//! Writing output files safely.
//!
//! - Every file is written to a temporary file with a unique name, created exclusively in the
//!   target folder (`O_CREAT | O_EXCL`: an existing file or symbolic link under that name is
//!   never opened, so nothing outside the folder can be overwritten through a planted link),
//!   synced, and renamed over the real name when complete. A failed or killed run never
//!   leaves half a file under the real name, and an existing file is replaced only by a
//!   complete one (a rename replaces a link itself, never its target).
//! - A folder being written is locked ([`FolderLock`]: an advisory lock on `.herd.lock`
//!   that the operating system releases when the process ends, however it ends). A second
//!   writer fails at once with a message naming the folder and the process that holds it.
//! - [`clear_run_outputs`] removes a previous run's outputs from a folder before a new run
//!   writes there: `summary.json` first, so a folder is either one complete run or has no
//!   `summary.json`.

use std::fs;
use std::io::{self, Read, Seek, Write};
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

/// A new temporary file beside `path`: `.<name>.<random>.partial`, created exclusively.
fn temp_beside(path: &Path) -> io::Result<tempfile::NamedTempFile> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let prefix = format!(".{name}.");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".partial");
    #[cfg(unix)]
    {
        // As `File::create` would: 0o666 less the umask (tempfile's default is 0o600).
        use std::os::unix::fs::PermissionsExt as _;
        builder.permissions(fs::Permissions::from_mode(0o666));
    }
    builder.tempfile_in(dir)
}

/// Syncs `file` and renames it over `path`.
fn persist(file: tempfile::NamedTempFile, path: &Path) -> io::Result<()> {
    file.as_file().sync_all()?;
    file.persist(path).map(drop).map_err(|e| e.error)
}

/// Writes `bytes` to `path` atomically (exclusive temporary file, sync, rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Streams into `path` atomically: `fill` writes through a buffered writer to a temporary
/// file, which is synced and renamed over `path` only if `fill` succeeds (else removed).
pub fn write_atomic_with(path: &Path, fill: impl FnOnce(&mut dyn Write) -> io::Result<()>) -> Result<(), OutputError> {
    let err = |source| OutputError { path: path.to_owned(), source };
    let tmp = temp_beside(path).map_err(err)?;
    let mut w = io::BufWriter::with_capacity(1 << 16, tmp);
    fill(&mut w).map_err(err)?;
    let tmp = w.into_inner().map_err(|e| err(e.into_error()))?;
    persist(tmp, path).map_err(err)
}

/// A file being streamed under a temporary name; [`AtomicFile::commit`] renames it into
/// place. Dropped without commit, the temporary file is removed and any earlier file under
/// the real name is left untouched.
#[derive(Debug)]
pub struct AtomicFile {
    final_path: PathBuf,
    writer: Option<io::BufWriter<tempfile::NamedTempFile>>,
}

impl AtomicFile {
    /// Starts writing `path` (as `.<name>.<random>.partial` beside it).
    pub fn create(path: &Path) -> Result<Self, OutputError> {
        let tmp = temp_beside(path).map_err(|source| OutputError { path: path.to_owned(), source })?;
        Ok(Self { final_path: path.to_owned(), writer: Some(io::BufWriter::with_capacity(1 << 17, tmp)) })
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
        let result = w.into_inner().map_err(|e| e.into_error()).and_then(|tmp| persist(tmp, &self.final_path));
        match result {
            Ok(()) => Ok(self.final_path.clone()),
            Err(source) => Err(OutputError { path: self.final_path.clone(), source }),
        }
    }
}

/// The lock file in a folder being written.
pub const LOCK_FILE: &str = ".herd.lock";

/// An advisory lock on a folder being written, held until dropped. The operating system
/// releases it when the process ends, even when it is killed.
#[derive(Debug)]
pub struct FolderLock {
    _file: fs::File,
}

impl FolderLock {
    /// Locks `dir` (which must exist) for this process, or fails at once when another
    /// process holds it; the message names the folder and that process.
    pub fn acquire(dir: &Path) -> Result<Self, OutputError> {
        Self::acquire_named(dir, LOCK_FILE)
    }

    /// [`FolderLock::acquire`] with another lock file in `dir` (e.g. one per batch shard,
    /// so that the shards of one batch can write at once but one shard cannot run twice).
    pub fn acquire_named(dir: &Path, lock_file: &str) -> Result<Self, OutputError> {
        let path = dir.join(lock_file);
        let err = |source| OutputError { path: dir.to_owned(), source };
        let mut options = fs::OpenOptions::new();
        options.read(true).write(true).create(true).truncate(false);
        #[cfg(unix)]
        {
            // Never through a planted link.
            use std::os::unix::fs::OpenOptionsExt as _;
            options.custom_flags(libc::O_NOFOLLOW);
        }
        let mut file = options.open(&path).map_err(err)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(fs::TryLockError::WouldBlock) => {
                let mut holder = String::new();
                let _ = file.read_to_string(&mut holder);
                let holder = holder.trim();
                let who = if holder.is_empty() { "another process".to_owned() } else { holder.to_owned() };
                return Err(err(io::Error::new(
                    io::ErrorKind::WouldBlock,
                    format!("this folder is being written by {who}; wait for it to finish or write elsewhere"),
                )));
            }
            Err(fs::TryLockError::Error(e)) => return Err(err(e)),
        }
        let me = format!("herd (pid {})\n", std::process::id());
        let written = file.set_len(0).and_then(|()| file.rewind()).and_then(|()| file.write_all(me.as_bytes()));
        written.map_err(err)?;
        Ok(Self { _file: file })
    }
}

/// Removes what a previous run wrote into `dir`: `summary.json` first (so the folder stops
/// looking complete), then every other file this program writes there (`names`) and their
/// temporary files (`.<name>.*.partial`). Other files stay.
pub fn clear_run_outputs(dir: &Path, summary: &str, names: &[&str]) -> Result<(), OutputError> {
    let remove = |p: PathBuf| match fs::remove_file(&p) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(()),
        Err(source) => Err(OutputError { path: p, source }),
    };
    remove(dir.join(summary))?;
    for name in names {
        remove(dir.join(name))?;
    }
    let entries = fs::read_dir(dir).map_err(|source| OutputError { path: dir.to_owned(), source })?;
    for entry in entries.flatten() {
        let file = entry.file_name();
        let file = file.to_string_lossy();
        let ours = std::iter::once(&summary).chain(names).any(|n| {
            file.strip_prefix('.')
                .and_then(|f| f.strip_prefix(*n))
                .is_some_and(|rest| rest == ".partial" || (rest.starts_with('.') && rest.ends_with(".partial")))
        });
        if ours {
            remove(entry.path())?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn partials(dir: &Path) -> Vec<String> {
        fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".partial"))
            .collect()
    }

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
        assert!(partials(dir.path()).is_empty());
        write_atomic(&p, b"second").unwrap();
        {
            let mut f = AtomicFile::create(&p).unwrap();
            f.writer().write_all(b"dropped").unwrap();
        }
        assert_eq!(fs::read(&p).unwrap(), b"second");
        assert!(partials(dir.path()).is_empty());
        let mut f = AtomicFile::create(&p).unwrap();
        f.writer().write_all(b"third").unwrap();
        f.commit().unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"third");
    }

    #[cfg(unix)]
    #[test]
    fn a_planted_link_is_never_written_through() {
        let dir = tempfile::tempdir().unwrap();
        let victim = dir.path().join("victim");
        fs::write(&victim, b"precious").unwrap();
        let out = dir.path().join("out");
        fs::create_dir(&out).unwrap();
        // The old fixed temporary name and the final name both point at the victim.
        std::os::unix::fs::symlink(&victim, out.join(".summary.json.partial")).unwrap();
        std::os::unix::fs::symlink(&victim, out.join("summary.json")).unwrap();
        write_atomic(&out.join("summary.json"), b"{}").unwrap();
        assert_eq!(fs::read(&victim).unwrap(), b"precious");
        let meta = fs::symlink_metadata(out.join("summary.json")).unwrap();
        assert!(meta.file_type().is_file(), "summary.json is a regular file now");
        // A planted lock-file link is refused, not followed.
        std::os::unix::fs::symlink(&victim, out.join(LOCK_FILE)).unwrap();
        assert!(FolderLock::acquire(&out).is_err());
        assert_eq!(fs::read(&victim).unwrap(), b"precious");
    }

    #[test]
    fn a_second_lock_on_a_folder_fails_and_names_the_holder() {
        let dir = tempfile::tempdir().unwrap();
        let first = FolderLock::acquire(dir.path()).unwrap();
        let err = FolderLock::acquire(dir.path()).unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains(&dir.path().display().to_string()), "{msg}");
        assert!(msg.contains(&format!("pid {}", std::process::id())), "{msg}");
        drop(first);
        FolderLock::acquire(dir.path()).unwrap();
    }

    #[test]
    fn clearing_removes_our_files_summary_first_and_keeps_others() {
        let dir = tempfile::tempdir().unwrap();
        for f in ["summary.json", "leaders.csv", ".leaders.csv.partial", ".metrics.csv.AbC123.partial", "notes.txt"] {
            fs::write(dir.path().join(f), b"x").unwrap();
        }
        clear_run_outputs(dir.path(), "summary.json", &["leaders.csv", "metrics.csv", "replay.html"]).unwrap();
        let mut left: Vec<String> =
            fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        left.sort();
        assert_eq!(left, ["notes.txt"]);
    }
}
