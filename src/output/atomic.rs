//! Atomic outputs: every file is written to a temporary and renamed into place, and the files
//! of one [`OutputSet`] are committed together.
//!
//! - A regular file (or a missing one, or the regular file a symlink points to) is written to
//!   a temporary with an unpredictable name, created with `O_EXCL` in the destination's
//!   folder (so no planted link is followed and no two writers ever share one, whatever
//!   their process ids), synced, and renamed over the destination at commit, with the
//!   replaced file's permission bits and, where allowed, owner.
//! - A character device, a FIFO or a path through `/proc` (`/dev/null`, a named pipe,
//!   `/dev/stdout`) is never replaced: its bytes are staged in an unnamed temporary file and
//!   appended to it at commit, before any file of the set is renamed.
//! - Every temporary of the process is registered, so [`remove_temporaries`] (what a signal
//!   handler calls) removes them all; it waits for a commit in progress, so a set is renamed
//!   whole or not at all. A commit also removes, from each folder it renames into, the
//!   temporaries whose writers died (each writer holds a lock on its own).

pub(super) mod temp;

use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use self::temp::{COMMIT, REGISTRY, Temp, lock, sweep};
use super::paths::{Destination, destination};
use crate::error::{Error, Result};

pub use self::temp::{TEMP_PREFIX, remove_temporaries};

#[derive(Debug)]
enum Staged {
    /// A temporary beside `target`, renamed over it at commit.
    File { temp: Temp, target: PathBuf },
    /// Bytes staged in an unnamed temporary file, copied into the stream at commit.
    Stream { staged: File },
}

/// A file written to a temporary; [`PendingFile::commit`] puts it into place, dropping it
/// uncommitted removes the temporary.
#[derive(Debug)]
pub struct PendingFile {
    dest: PathBuf,
    staged: Staged,
}

impl PendingFile {
    /// Writes `dest`'s future contents with `write` into a temporary (see the module docs for
    /// where). A folder, a block device, a socket, a symlink to nothing or a missing folder
    /// is an error naming `dest`.
    pub fn write(
        dest: &Path,
        write: impl FnOnce(&mut BufWriter<File>) -> Result<()>,
    ) -> Result<PendingFile> {
        let io = |e| Error::io(dest, e);
        let to = destination(dest)
            .map_err(|reason| Error::InvalidConfig(format!("{}: {reason}", dest.display())))?;
        let (file, staged) = match to {
            Destination::File { target } => {
                let dir = super::paths::folder_of(&target);
                let temp = Temp::create(dir, Some(&target)).map_err(|e| interrupted_or(e, dest))?;
                let file = temp.file.as_ref().map(|f| f.as_file().try_clone());
                let file = file.ok_or(Error::Interrupted)?.map_err(io)?;
                (file, Staged::File { temp, target })
            }
            Destination::Stream => {
                let staged = tempfile::tempfile().map_err(io)?;
                let file = staged.try_clone().map_err(io)?;
                (file, Staged::Stream { staged })
            }
        };
        let mut writer = BufWriter::new(file);
        write(&mut writer)?;
        let file = writer.into_inner().map_err(|e| io(e.into_error()))?;
        if let Staged::File { .. } = staged {
            file.sync_all().map_err(io)?;
        }
        Ok(PendingFile {
            dest: dest.to_owned(),
            staged,
        })
    }

    /// Puts the file into place on its own.
    pub fn commit(self) -> Result<()> {
        let mut set = OutputSet::new();
        set.push(self);
        set.commit(&AtomicBool::new(false)).map(drop)
    }

    /// Copies staged bytes into a character device or FIFO (opened only now: a FIFO waits
    /// here for its reader).
    fn write_stream(&mut self) -> Result<()> {
        let Staged::Stream { staged } = &mut self.staged else {
            return Ok(());
        };
        let io = |e| Error::io(&self.dest, e);
        staged.rewind().map_err(io)?;
        let mut out: Box<dyn Write> = match super::paths::own_descriptor(&self.dest) {
            Some(1) => Box::new(std::io::stdout().lock()),
            Some(2) => Box::new(std::io::stderr().lock()),
            _ => Box::new(
                std::fs::OpenOptions::new()
                    .append(true)
                    .open(&self.dest)
                    .map_err(io)?,
            ),
        };
        std::io::copy(staged, &mut out).map_err(io)?;
        out.flush().map_err(io)
    }
}

/// Files written to temporaries and put into place together by [`OutputSet::commit`];
/// dropping the set uncommitted removes every temporary.
#[derive(Debug, Default)]
pub struct OutputSet {
    files: Vec<PendingFile>,
}

impl OutputSet {
    /// An empty set.
    pub fn new() -> Self {
        OutputSet::default()
    }

    /// Adds a written file.
    pub fn push(&mut self, file: PendingFile) {
        self.files.push(file);
    }

    /// The destinations, in the order the files were added.
    pub fn paths(&self) -> Vec<PathBuf> {
        self.files.iter().map(|f| f.dest.clone()).collect()
    }

    /// Puts every file into place, unless `cancel` is set: then nothing is written, every
    /// temporary is removed and the result is [`Error::Interrupted`]. Streams get their bytes
    /// first; then, once every destination is checked again, the temporaries are renamed one
    /// after the other while this process's commit lock and an advisory lock (`flock`) on each
    /// folder are held, so [`remove_temporaries`] and another commit into the same folder wait
    /// for the whole set. On any failure the temporaries left are removed.
    pub fn commit(mut self, cancel: &AtomicBool) -> Result<Vec<PathBuf>> {
        if cancel.load(Ordering::Relaxed) {
            return Err(Error::Interrupted);
        }
        let paths = self.paths();
        for f in &mut self.files {
            f.write_stream()?;
        }
        let _commit = lock(&COMMIT);
        if lock(&REGISTRY).closed {
            return Err(Error::Interrupted);
        }
        let mut folders: Vec<PathBuf> = self
            .files
            .iter()
            .filter_map(|f| match &f.staged {
                Staged::File { target, .. } => Some(super::paths::folder_of(target).to_owned()),
                Staged::Stream { .. } => None,
            })
            .collect();
        folders.sort();
        folders.dedup();
        // Best effort: a file system without flock on folders only loses the serialisation
        // (and the sweep, which needs the folder's lock).
        let mut _locks: Vec<File> = Vec::with_capacity(folders.len());
        for dir in &folders {
            if let Ok(f) = File::open(dir)
                && f.lock().is_ok()
            {
                _locks.push(f);
                sweep(dir);
            }
        }
        // A destination that has become a folder (or worse) since its file was written would
        // fail its rename after others were done: refuse the set before any rename.
        for f in &self.files {
            if let Staged::File { target, .. } = &f.staged
                && let Err(reason) = destination(target)
            {
                let message = format!("{}: {reason}", f.dest.display());
                return Err(Error::InvalidConfig(message));
            }
        }
        for f in self.files {
            if let Staged::File { temp, target } = f.staged {
                temp.persist(&target).map_err(|e| Error::io(&f.dest, e))?;
            }
        }
        Ok(paths)
    }
}

/// An error creating a temporary: [`Error::Interrupted`] after [`remove_temporaries`], else
/// the I/O error for `dest`.
fn interrupted_or(e: std::io::Error, dest: &Path) -> Error {
    if lock(&REGISTRY).closed {
        Error::Interrupted
    } else {
        Error::io(dest, e)
    }
}

/// Writes `dest` atomically.
pub fn write_atomically(
    dest: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<()>,
) -> Result<()> {
    PendingFile::write(dest, write)?.commit()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::io::write_error;

    /// Writes `text` through `w`.
    fn put(w: &mut BufWriter<File>, dest: &Path, text: &str) -> Result<()> {
        w.write_all(text.as_bytes()).map_err(write_error(dest))
    }

    #[test]
    fn a_planted_link_at_a_predictable_name_is_not_followed() {
        let dir = tempfile::tempdir().expect("tempdir");
        let dest = dir.path().join("out.txt");
        let victim = dir.path().join("victim.txt");
        std::fs::write(&victim, "safe").expect("write");
        let pid = std::process::id();
        for name in [
            format!(".out.txt.tmp{pid}"),
            format!("{TEMP_PREFIX}out.txt"),
        ] {
            std::os::unix::fs::symlink(&victim, dir.path().join(name)).expect("plant");
        }
        write_atomically(&dest, |w| put(w, &dest, "new")).expect("writes");
        assert_eq!(std::fs::read_to_string(&victim).expect("victim"), "safe");
        assert_eq!(std::fs::read_to_string(&dest).expect("dest"), "new");
    }

    #[test]
    fn two_writers_of_one_file_in_one_process_never_share_a_temporary() {
        // One process id, like two pods' PID 1: each writer still has its own temporary.
        let dir = tempfile::tempdir().expect("tempdir");
        let dest = dir.path().join("out.txt");
        let first = PendingFile::write(&dest, |w| {
            put(w, &dest, "first, ")?;
            let inner = PendingFile::write(&dest, |w| put(w, &dest, "second"))?;
            inner.commit()?;
            put(w, &dest, "whole")
        })
        .expect("writes");
        assert_eq!(std::fs::read_to_string(&dest).expect("dest"), "second");
        first.commit().expect("commits");
        assert_eq!(
            std::fs::read_to_string(&dest).expect("dest"),
            "first, whole"
        );
        assert_eq!(std::fs::read_dir(dir.path()).expect("ls").count(), 1);
    }

    #[test]
    fn a_set_whose_second_file_fails_leaves_the_first_untouched() {
        let dir = tempfile::tempdir().expect("tempdir");
        let (a, b) = (dir.path().join("a.exr"), dir.path().join("a.png"));
        std::fs::write(&a, "old").expect("write");
        let result = (|| -> Result<Vec<PathBuf>> {
            let mut set = OutputSet::new();
            set.push(PendingFile::write(&a, |w| put(w, &a, "new"))?);
            set.push(PendingFile::write(&b, |_| {
                Err(Error::InvalidConfig("disk full".into()))
            })?);
            set.commit(&AtomicBool::new(false))
        })();
        assert!(result.is_err());
        assert_eq!(std::fs::read_to_string(&a).expect("a"), "old");
        assert_eq!(std::fs::read_dir(dir.path()).expect("ls").count(), 1);
        // The second destination turns into a folder after its file was written: the commit
        // finds out before renaming the first.
        let mut set = OutputSet::new();
        set.push(PendingFile::write(&a, |w| put(w, &a, "new")).expect("a"));
        set.push(PendingFile::write(&b, |w| put(w, &b, "png")).expect("b"));
        std::fs::create_dir(&b).expect("mkdir");
        assert!(set.commit(&AtomicBool::new(false)).is_err());
        assert_eq!(std::fs::read_to_string(&a).expect("a"), "old");
        assert_eq!(std::fs::read_dir(dir.path()).expect("ls").count(), 2);
    }

    #[test]
    fn new_files_get_the_usual_permissions() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().expect("tempdir");
        let dest = dir.path().join("out.txt");
        write_atomically(&dest, |w| put(w, &dest, "x")).expect("writes");
        let mode = std::fs::metadata(&dest).expect("stat").permissions().mode();
        let plain = dir.path().join("plain.txt");
        std::fs::write(&plain, "x").expect("write");
        let usual = std::fs::metadata(&plain)
            .expect("stat")
            .permissions()
            .mode();
        assert_eq!(mode, usual);
    }
}
