//! Where outputs go, decided before anything is computed: each output's kind by an explicit
//! rule (which the atomic output sets follow), its folder's writability, and no output that
//! is one of the job's inputs or another of its outputs ([`PathCheck`]).
//!
//! Files are compared as the file system sees them: two existing paths are the same file when
//! they have the same device and inode (whatever their spelling, through symlinks and hard
//! links); a path that does not exist yet is its canonical folder and its name.

use std::ffi::OsStr;
use std::os::unix::fs::{FileTypeExt, MetadataExt};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::files::FilePolicy;
use crate::scene::Scene;

/// What an output path is, by the rule the README documents.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum Destination {
    /// A regular file, or a path that does not exist yet in an existing folder: written to a
    /// temporary in `target`'s folder and renamed onto `target`. For a symlink `target` is the
    /// file it points to, which is replaced while the link stays.
    File {
        /// The path the temporary is renamed onto.
        target: PathBuf,
    },
    /// A character device, a FIFO, or a path through `/proc` (`/dev/stdout`, `/dev/fd/N`):
    /// written into directly (appending), never replaced.
    Stream,
}

/// The folder a file lives in (`.` for a bare name).
pub(crate) fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Decides where `path`'s bytes go, or why they cannot go there (a reason without the path).
pub(crate) fn destination(path: &Path) -> std::result::Result<Destination, String> {
    if path.file_name().is_none() {
        return Err("not a file name".into());
    }
    let link = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) => return missing_destination(path, e),
    };
    let is_link = link.file_type().is_symlink();
    let meta = if is_link {
        std::fs::metadata(path).map_err(|_| "a symlink to nothing (it is not followed)")?
    } else {
        link
    };
    let kind = meta.file_type();
    if !kind.is_dir() && is_link && proc_link(path).is_some() {
        return Ok(Destination::Stream);
    }
    if kind.is_file() {
        let target = if is_link {
            std::fs::canonicalize(path).map_err(|e| format!("cannot resolve the symlink: {e}"))?
        } else {
            path.to_owned()
        };
        Ok(Destination::File { target })
    } else if kind.is_char_device() || kind.is_fifo() {
        Ok(Destination::Stream)
    } else if kind.is_dir() {
        Err("is a folder".into())
    } else if kind.is_block_device() {
        Err("is a block device (refused)".into())
    } else {
        Err("is a socket or other special file (refused)".into())
    }
}

/// The first path under `/proc` on the symlink chain from `path`, as `/proc/PID/fd/1` is for
/// `/dev/stdout`: such a path names an open file of this process, which is written into, not
/// replaced (replacing it would swap the file a shell redirected to under it).
fn proc_link(path: &Path) -> Option<PathBuf> {
    let mut p = path.to_owned();
    for _ in 0..40 {
        let folder = std::fs::canonicalize(folder_of(&p)).ok()?;
        let full = folder.join(p.file_name()?);
        if full.starts_with("/proc") {
            return Some(full);
        }
        p = folder.join(std::fs::read_link(&full).ok()?);
    }
    None
}

/// The descriptor of this process that `path` names through `/proc/PID/fd/N` (so that
/// `/dev/stdout` is written at the shell's offset, through the descriptor itself).
pub(crate) fn own_descriptor(path: &Path) -> Option<u32> {
    let link = proc_link(path)?;
    let parts: Vec<&str> = link.iter().filter_map(|c| c.to_str()).collect();
    match parts[..] {
        ["/", "proc", pid, "fd", fd] if pid == std::process::id().to_string() => fd.parse().ok(),
        _ => None,
    }
}

/// A path that `symlink_metadata` could not read: a new file in an existing folder, or the
/// reason it cannot be one.
fn missing_destination(path: &Path, e: std::io::Error) -> std::result::Result<Destination, String> {
    let folder = folder_of(path);
    match e.kind() {
        std::io::ErrorKind::NotFound => match std::fs::metadata(folder) {
            Ok(m) if m.is_dir() => Ok(Destination::File {
                target: path.to_owned(),
            }),
            Ok(_) => Err(format!("{} is not a folder", folder.display())),
            Err(_) => Err(format!("the folder {} does not exist", folder.display())),
        },
        std::io::ErrorKind::NotADirectory => Err(format!(
            "{} is not a folder (a file is on the way)",
            folder.display()
        )),
        _ => Err(e.to_string()),
    }
}

/// What identifies a file: its device and inode, or (not existing yet) its canonical folder
/// and name.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Identity {
    Inode(u64, u64),
    Path(PathBuf),
}

/// `path`'s identity; `None` for a character device (a stream several outputs or an input
/// and an output may share, such as `/dev/null` or a terminal) and for what cannot be named.
fn identity(path: &Path) -> Option<Identity> {
    match std::fs::metadata(path) {
        Ok(m) if m.file_type().is_char_device() => None,
        Ok(m) => Some(Identity::Inode(m.dev(), m.ino())),
        Err(_) => {
            let folder = std::fs::canonicalize(folder_of(path)).ok()?;
            Some(Identity::Path(folder.join(path.file_name()?)))
        }
    }
}

/// The files of a job: inputs it reads and outputs it writes, each under the name of the
/// plan field (or flag) that gave it, and the [`FilePolicy`] they are held to.
/// [`PathCheck::check`] refuses, before the job computes anything, an input or output the
/// policy's confinement does not allow, an output that cannot be written where it is (a
/// folder, a missing or unwritable folder, a block device, a symlink to nothing), one that is
/// one of the inputs, two outputs that are one file, and an implicit output that would
/// replace a file obscurance did not write.
#[derive(Clone, Debug, Default)]
pub struct PathCheck {
    inputs: Vec<(&'static str, PathBuf)>,
    outputs: Vec<(&'static str, PathBuf, bool)>,
    policy: FilePolicy,
}

impl PathCheck {
    /// No files yet, under the default policy.
    pub fn new() -> Self {
        PathCheck::default()
    }

    /// The files are held to `policy`.
    pub fn policy(mut self, policy: &FilePolicy) -> Self {
        self.policy = policy.clone();
        self
    }

    /// Adds an input read from `path` (one that does not exist is left to its reader).
    pub fn input(mut self, field: &'static str, path: &Path) -> Self {
        self.inputs.push((field, path.to_owned()));
        self
    }

    /// Adds a scene's mesh (`field`) and the sidecar beside it (`sidecar`).
    pub fn scene(self, field: &'static str, mesh: &Path) -> Self {
        self.input(field, mesh)
            .input("sidecar", &crate::scene::sidecar_path(mesh))
    }

    /// Adds a loaded scene: its mesh (`field`), its sidecar and every file its loader read
    /// besides them (`references`: a glTF's buffers and images).
    pub fn loaded(self, field: &'static str, scene: &Scene) -> Self {
        scene
            .references
            .iter()
            .fold(self.scene(field, &scene.path), |c, r| {
                c.input("reference", r)
            })
    }

    /// Adds an output written to `path`, which the user named.
    pub fn output(mut self, field: &'static str, path: &Path) -> Self {
        self.outputs.push((field, path.to_owned(), false));
        self
    }

    /// Adds an output written to `path` that the user did not name (a PNG preview beside an
    /// EXR, an unwrapped OBJ, a shard file): it replaces an existing file only where
    /// obscurance wrote it ([`written_by_obscurance`]) or the policy says
    /// [`force`](FilePolicy::force).
    pub fn implicit(mut self, field: &'static str, path: &Path) -> Self {
        self.outputs.push((field, path.to_owned(), true));
        self
    }

    /// Checks every input against the policy, and every output: the policy, where it goes
    /// ([`Error::InvalidField`] with the reason), that it is none of the inputs and no earlier
    /// output ([`Error::SameFile`]), and that an implicit one replaces nothing it may not
    /// ([`Error::NotWrittenByUs`]).
    pub fn check(&self) -> Result<()> {
        for (field, path) in &self.inputs {
            self.policy.check_read(field, path)?;
        }
        let inputs: Vec<_> = self
            .inputs
            .iter()
            .filter_map(|(f, p)| Some((*f, std::fs::metadata(p).ok().and(identity(p))?)))
            .collect();
        let mut seen: Vec<(&'static str, Identity)> = Vec::new();
        for (field, path, implicit) in &self.outputs {
            self.policy.check_write(field, path)?;
            check_location(field, path)?;
            let Some(id) = identity(path) else {
                continue;
            };
            if let Some((other, _)) = inputs.iter().chain(&seen).find(|(_, i)| *i == id) {
                return Err(Error::SameFile {
                    output: field,
                    other,
                    path: path.clone(),
                });
            }
            if *implicit
                && !self.policy.force
                && std::fs::metadata(path).is_ok_and(|m| m.is_file())
                && !written_by_obscurance(path)
            {
                return Err(Error::NotWrittenByUs {
                    output: field,
                    path: path.clone(),
                });
            }
            seen.push((field, id));
        }
        Ok(())
    }
}

/// Whether the regular file `path` was written by obscurance, as its provenance says in the
/// first 64 KiB: a PNG's `obscurance:version` text chunk, an OBJ's `# obscurance version=`
/// or a PLY's `comment obscurance version=` line, an EXR's `obscurance` attribute, a GLB's
/// `asset.extras.obscurance`, a shard's first line. What cannot be read is not.
pub fn written_by_obscurance(path: &Path) -> bool {
    use std::io::Read;
    let Ok((file, _)) = crate::files::open_input(path) else {
        return false;
    };
    let mut head = Vec::new();
    if file.take(64 << 10).read_to_end(&mut head).is_err() {
        return false;
    }
    let has = |s: &[u8]| head.windows(s.len()).any(|w| w == s);
    if head.starts_with(b"\x89PNG\r\n\x1a\n") {
        has(b"obscurance:version")
    } else if head.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
        has(b"obscurance\0string\0")
    } else if head.starts_with(b"glTF") {
        has(b"\"obscurance\":{")
    } else if head.starts_with(b"OBSCURANCE-SHARD ") {
        true
    } else {
        head.starts_with(b"# obscurance version=") || has(b"\ncomment obscurance version=")
    }
}

/// Refuses an output that cannot be written where it is.
fn check_location(field: &'static str, path: &Path) -> Result<()> {
    let invalid = |reason: String| Error::invalid_field(field, path.display(), reason);
    match destination(path).map_err(invalid)? {
        Destination::File { target } => {
            let folder = folder_of(&target);
            super::atomic::temp::probe_folder(folder).map_err(|e| {
                invalid(format!(
                    "cannot write in the folder {}: {e}",
                    folder.display()
                ))
            })
        }
        Destination::Stream => Ok(()),
    }
}

/// Checks the folder `dir` a job writes its files `names` into: where it exists, as a
/// [`PathCheck`] of those files against `inputs`; where it does not, that the nearest
/// existing folder above it can be written (the job creates it).
pub fn check_folder(
    field: &'static str,
    dir: &Path,
    names: &[String],
    inputs: PathCheck,
) -> Result<()> {
    inputs.policy.check_write(field, dir)?;
    let invalid = |reason: String| Error::invalid_field(field, dir.display(), reason);
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => return Err(invalid("is not a folder".into())),
        Err(_) => {
            let mut up = dir;
            loop {
                up = match up.parent() {
                    Some(p) if !p.as_os_str().is_empty() => p,
                    _ => Path::new("."),
                };
                match std::fs::metadata(up) {
                    Ok(m) if m.is_dir() => break,
                    Ok(_) => return Err(invalid(format!("{} is not a folder", up.display()))),
                    Err(_) if up == Path::new(".") || up == Path::new("/") => {
                        return Err(invalid("no existing folder above it".into()));
                    }
                    Err(_) => {}
                }
            }
            return super::atomic::temp::probe_folder(up)
                .map_err(|e| invalid(format!("cannot create it in {}: {e}", up.display())));
        }
    }
    let check = names.iter().fold(inputs, |c, name| {
        c.output(field, &dir.join(OsStr::new(name)))
    });
    check.check()
}

/// Whether `path` names a GLB (binary glTF) output.
pub(crate) fn is_glb(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "glb")
}
