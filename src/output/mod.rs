//! Writing results: EXR and PNG images, PLY meshes, CSV tables, always through a temporary
//! file renamed into place, so a failed or interrupted write never leaves a partial output.
//! An [`OutputSet`] writes several files as one: every temporary first, then every rename.

mod csv;
mod exr;
mod ply;
mod png;
mod provenance;

pub use self::csv::{PointRow, parse_points, point_lines, read_points, write_points};
pub use self::exr::{write_exr, write_png_preview};
pub use self::ply::{write_ply, write_vertex_csv};
pub use self::png::{PngColor, to_u8, write_png};
pub use self::provenance::{Provenance, provenance, push};

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// A file written to a temporary name beside its destination; [`PendingFile::commit`] renames
/// it into place, dropping it uncommitted removes it.
#[derive(Debug)]
pub struct PendingFile {
    tmp: PathBuf,
    dest: PathBuf,
    committed: bool,
}

impl PendingFile {
    /// Writes `dest`'s future contents with `write` into a temporary file in `dest`'s folder.
    pub fn write(
        dest: &Path,
        write: impl FnOnce(&mut BufWriter<File>) -> Result<()>,
    ) -> Result<PendingFile> {
        let name = dest
            .file_name()
            .ok_or_else(|| Error::InvalidConfig(format!("{}: not a file name", dest.display())))?;
        let mut tmp_name = std::ffi::OsString::from(".");
        tmp_name.push(name);
        tmp_name.push(format!(".tmp{}", std::process::id()));
        let tmp = dest.with_file_name(tmp_name);
        let file = File::create(&tmp).map_err(|e| Error::io(dest, e))?;
        let pending = PendingFile {
            tmp,
            dest: dest.to_owned(),
            committed: false,
        };
        let mut writer = BufWriter::new(file);
        write(&mut writer)?;
        let file = writer
            .into_inner()
            .map_err(|e| Error::io(dest, e.into_error()))?;
        file.sync_all().map_err(|e| Error::io(dest, e))?;
        Ok(pending)
    }

    /// Renames the temporary file to its destination.
    pub fn commit(mut self) -> Result<()> {
        std::fs::rename(&self.tmp, &self.dest).map_err(|e| Error::io(&self.dest, e))?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for PendingFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Files written to temporaries, renamed into place together by [`OutputSet::commit`];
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

    /// Renames every temporary into place, unless `cancel` is set: then nothing is renamed,
    /// every temporary is removed and the result is [`Error::Interrupted`].
    pub fn commit(self, cancel: &std::sync::atomic::AtomicBool) -> Result<Vec<PathBuf>> {
        if cancel.load(std::sync::atomic::Ordering::Relaxed) {
            return Err(Error::Interrupted);
        }
        let paths = self.paths();
        for f in self.files {
            f.commit()?;
        }
        Ok(paths)
    }
}

/// Writes `dest` atomically.
pub fn write_atomically(
    dest: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<()>,
) -> Result<()> {
    PendingFile::write(dest, write)?.commit()
}

/// An I/O error while writing `path`, for use inside write closures.
pub(crate) fn write_error(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |e| Error::io(path, e)
}

/// Flushes a writer, naming `path` on error.
pub(crate) fn flush(w: &mut impl Write, path: &Path) -> Result<()> {
    w.flush().map_err(write_error(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_writes_leave_nothing_and_commits_replace() {
        let dir = tempfile::tempdir().expect("tempdir");
        let dest = dir.path().join("out.txt");
        std::fs::write(&dest, "old").expect("write");
        let err = write_atomically(&dest, |w| {
            w.write_all(b"partial").map_err(write_error(&dest))?;
            Err(Error::InvalidConfig("boom".into()))
        });
        assert!(err.is_err());
        assert_eq!(std::fs::read_to_string(&dest).expect("read"), "old");
        assert_eq!(std::fs::read_dir(dir.path()).expect("ls").count(), 1);
        write_atomically(&dest, |w| w.write_all(b"new").map_err(write_error(&dest))).expect("ok");
        assert_eq!(std::fs::read_to_string(&dest).expect("read"), "new");
        assert!(write_atomically(&dir.path().join("no/such/dir.txt"), |_| Ok(())).is_err());
    }
}
