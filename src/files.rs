//! Which files a job may touch besides the ones it is given.
//!
//! - **An asset's references** (a glTF's buffer and image URIs, a mesh's sidecar) are files
//!   the user did not name: they must resolve, after every symlink is followed, inside the
//!   asset's own folder, or inside [`FilePolicy::asset_root`] where the caller widened it.
//!   Absolute paths, `..` that leave the folder and symlinks that point out of it are refused.
//! - **Confinement** ([`FilePolicy::confine`], what a service sets): every path the job reads
//!   or writes, inputs, references, sidecars, outputs and their temporaries, must resolve
//!   inside one folder, and no output is written through a symlink. Anything else is refused
//!   before the job starts work.
//! - **Implicit outputs** (a PNG preview beside an EXR, an unwrapped OBJ, a shard file) replace
//!   an existing file only where obscurance wrote it, unless [`FilePolicy::force`] is set.
//!
//! Imports only the error type, so every layer can ask it.

use std::path::{Component, Path, PathBuf};

use crate::error::{Error, Result};

/// The rules of [`crate::files`] a job runs under.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FilePolicy {
    confine: Option<PathBuf>,
    asset_root: Option<PathBuf>,
    /// Implicit outputs (previews, unwrapped OBJs, shard files) may replace files obscurance
    /// did not write.
    pub force: bool,
}

impl FilePolicy {
    /// The default policy: references stay inside their asset's folder, nothing is confined.
    pub fn new() -> FilePolicy {
        FilePolicy::default()
    }

    /// Confines every path read or written to the folder `dir` (which must exist).
    pub fn confine(mut self, dir: &Path) -> Result<FilePolicy> {
        let root = canonical_folder("confine", dir)?;
        if let Some(asset_root) = &self.asset_root
            && !asset_root.starts_with(&root)
        {
            let reason = format!("the asset root {} lies outside it", asset_root.display());
            return Err(Error::invalid_field("confine", dir.display(), reason));
        }
        self.confine = Some(root);
        Ok(self)
    }

    /// Lets an asset's references resolve anywhere inside the folder `dir` (which must exist,
    /// and lie inside the confinement where there is one) instead of only inside the asset's
    /// own folder.
    pub fn asset_root(mut self, dir: &Path) -> Result<FilePolicy> {
        let root = canonical_folder("asset_root", dir)?;
        if let Some(confine) = &self.confine
            && !root.starts_with(confine)
        {
            let reason = format!("it lies outside the confinement {}", confine.display());
            return Err(Error::invalid_field("asset_root", dir.display(), reason));
        }
        self.asset_root = Some(root);
        Ok(self)
    }

    /// Sets [`FilePolicy::force`].
    pub fn with_force(mut self, force: bool) -> FilePolicy {
        self.force = force;
        self
    }

    /// The confinement folder (canonical), where one is set.
    pub fn confinement(&self) -> Option<&Path> {
        self.confine.as_deref()
    }

    /// Whether `path` may be read: without confinement always; with it, where `path`
    /// resolves inside the folder (a missing file by its folder). `field` names the input in
    /// the error.
    pub fn check_read(&self, field: &'static str, path: &Path) -> Result<()> {
        let Some(root) = &self.confine else {
            return Ok(());
        };
        let resolved = resolve(path);
        if !resolved.starts_with(root) {
            return Err(outside(field, path, &resolved, root));
        }
        Ok(())
    }

    /// Whether `path` may be written: without confinement always (the output rules decide);
    /// with it, where `path` is not a symlink and its folder resolves inside the confinement.
    pub fn check_write(&self, field: &'static str, path: &Path) -> Result<()> {
        let Some(root) = &self.confine else {
            return Ok(());
        };
        if std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink()) {
            let reason = format!(
                "is a symlink; under confinement to {} no output is written through one",
                root.display()
            );
            return Err(Error::invalid_field(field, path.display(), reason));
        }
        let resolved = resolve(path);
        if !resolved.starts_with(root) {
            return Err(outside(field, path, &resolved, root));
        }
        Ok(())
    }

    /// The file a reference `reference` of the asset `asset` names (a percent-decoded glTF
    /// URI, a sidecar's name), or why it may not be read: an absolute path, a `..` that leaves
    /// the allowed folder, or a path whose symlinks resolve outside it (the asset's folder, or
    /// [`FilePolicy::asset_root`], and the confinement). A reference that does not exist is
    /// returned as joined, for its reader to report.
    pub fn reference(
        &self,
        asset: &Path,
        reference: &Path,
    ) -> std::result::Result<PathBuf, String> {
        if reference.is_absolute() || reference.has_root() {
            return Err(
                "an absolute path is not read (references must be relative to the asset)".into(),
            );
        }
        if reference
            .components()
            .any(|c| matches!(c, Component::Prefix(_) | Component::RootDir))
        {
            return Err("an absolute path is not read".into());
        }
        let folder = match asset.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        let joined = folder.join(reference);
        let base = match &self.asset_root {
            Some(root) => root.clone(),
            None => std::fs::canonicalize(folder)
                .map_err(|e| format!("cannot resolve the asset's folder: {e}"))?,
        };
        // The path as written must stay inside the asset's folder before any link is followed
        // (`a/../../x` leaves it even where `a` is a link that would bring it back) ...
        let mut depth: usize = 0;
        for c in reference.components() {
            match c {
                Component::ParentDir if depth == 0 && self.asset_root.is_none() => {
                    return Err("`..` leaves the asset's folder".into());
                }
                Component::ParentDir => depth = depth.saturating_sub(1),
                Component::Normal(_) => depth += 1,
                _ => {}
            }
        }
        // ... and after every link is followed.
        let resolved = resolve(&joined);
        if !resolved.starts_with(&base) {
            return Err(match &self.asset_root {
                Some(root) => format!("resolves outside the asset root {}", root.display()),
                None => "resolves outside the asset's folder (through `..` or a symlink)".into(),
            });
        }
        if let Some(root) = &self.confine
            && !resolved.starts_with(root)
        {
            return Err(format!(
                "resolves outside the confinement {}",
                root.display()
            ));
        }
        Ok(joined)
    }
}

/// Opens the input `path` for reading, refusing before any byte is read anything but a regular
/// file (a FIFO would block, `/dev/zero` never ends): opened without blocking, then checked
/// by its descriptor, so what is checked is what is read. Returns the file and its size.
pub fn open_input(path: &Path) -> Result<(std::fs::File, u64)> {
    use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
        .map_err(|e| Error::io(path, e))?;
    let meta = file.metadata().map_err(|e| Error::io(path, e))?;
    let kind = meta.file_type();
    let what = if kind.is_file() {
        return Ok((file, meta.len()));
    } else if kind.is_dir() {
        "a folder"
    } else if kind.is_fifo() {
        "a FIFO (named pipe)"
    } else if kind.is_char_device() {
        "a character device"
    } else if kind.is_block_device() {
        "a block device"
    } else {
        "a socket or other special file"
    };
    Err(Error::Parse {
        path: path.to_owned(),
        line: 0,
        message: format!("is {what}, not a regular file: inputs are read only from regular files"),
    })
}

/// The canonical form of the folder `dir`, or an error naming `field`.
fn canonical_folder(field: &'static str, dir: &Path) -> Result<PathBuf> {
    let root = std::fs::canonicalize(dir).map_err(|e| {
        Error::invalid_field(field, dir.display(), format!("cannot resolve it: {e}"))
    })?;
    if !root.is_dir() {
        return Err(Error::invalid_field(
            field,
            dir.display(),
            "is not a folder",
        ));
    }
    Ok(root)
}

/// `path` with every symlink followed: the canonical path where it exists, else the
/// canonical form of its nearest existing ancestor with the rest appended (`..` in the rest
/// taken lexically).
pub(crate) fn resolve(path: &Path) -> PathBuf {
    if let Ok(p) = std::fs::canonicalize(path) {
        return p;
    }
    let absolute = if path.is_absolute() {
        path.to_owned()
    } else {
        std::env::current_dir().unwrap_or_default().join(path)
    };
    let mut rest = Vec::new();
    let mut up = absolute.as_path();
    loop {
        match std::fs::canonicalize(up) {
            Ok(mut base) => {
                for c in rest.iter().rev() {
                    match c {
                        Component::ParentDir => {
                            base.pop();
                        }
                        Component::Normal(n) => base.push(n),
                        _ => {}
                    }
                }
                return base;
            }
            Err(_) => {
                let Some(parent) = up.parent() else {
                    return absolute;
                };
                if let Some(last) = up.components().next_back() {
                    rest.push(last);
                }
                up = parent;
            }
        }
    }
}

/// The refusal of a path that resolves outside the confinement.
fn outside(field: &'static str, path: &Path, resolved: &Path, root: &Path) -> Error {
    let how = if resolved == path {
        String::new()
    } else {
        format!(" (it resolves to {})", resolved.display())
    };
    let reason = format!("lies outside the confinement {}{how}", root.display());
    Error::invalid_field(field, path.display(), reason)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn references_stay_in_the_asset_folder() {
        let dir = tempfile::tempdir().expect("tempdir");
        let asset_dir = dir.path().join("asset");
        std::fs::create_dir_all(asset_dir.join("sub")).expect("mkdir");
        std::fs::write(dir.path().join("secret"), "x").expect("write");
        std::fs::write(asset_dir.join("sub/b.bin"), "x").expect("write");
        std::os::unix::fs::symlink(dir.path().join("secret"), asset_dir.join("link"))
            .expect("link");
        std::os::unix::fs::symlink(asset_dir.join("sub/b.bin"), asset_dir.join("inner"))
            .expect("link");
        let asset = asset_dir.join("m.gltf");
        let policy = FilePolicy::new();
        let ok = |r: &str| policy.reference(&asset, Path::new(r));
        assert_eq!(ok("sub/b.bin"), Ok(asset_dir.join("sub/b.bin")));
        assert_eq!(
            ok("sub/../sub/b.bin"),
            Ok(asset_dir.join("sub/../sub/b.bin"))
        );
        assert!(ok("inner").is_ok());
        assert!(ok("missing.bin").is_ok());
        for bad in ["../secret", "/etc/passwd", "link", "sub/../../secret"] {
            assert!(ok(bad).is_err(), "{bad}");
        }
        // A wider root lets `..` reach its files, and no further.
        let wide = FilePolicy::new().asset_root(dir.path()).expect("root");
        assert!(wide.reference(&asset, Path::new("../secret")).is_ok());
        assert!(wide.reference(&asset, Path::new("link")).is_ok());
        assert!(wide.reference(&asset, Path::new("../../x")).is_err());
    }

    #[test]
    fn confinement_covers_reads_and_writes() {
        let dir = tempfile::tempdir().expect("tempdir");
        let jail = dir.path().join("jail");
        std::fs::create_dir(&jail).expect("mkdir");
        std::os::unix::fs::symlink(dir.path(), jail.join("up")).expect("link");
        std::os::unix::fs::symlink(jail.join("x"), jail.join("to_x")).expect("link");
        let policy = FilePolicy::new().confine(&jail).expect("confine");
        assert!(policy.check_read("mesh", &jail.join("m.obj")).is_ok());
        assert!(
            policy
                .check_read("mesh", &dir.path().join("m.obj"))
                .is_err()
        );
        assert!(policy.check_read("mesh", &jail.join("up/m.obj")).is_err());
        assert!(policy.check_write("out", &jail.join("o.exr")).is_ok());
        assert!(policy.check_write("out", &jail.join("up/o.exr")).is_err());
        assert!(policy.check_write("out", &jail.join("to_x")).is_err());
        assert!(policy.check_write("out", Path::new("/dev/null")).is_err());
        assert!(FilePolicy::new().confine(&jail.join("nope")).is_err());
        assert!(
            FilePolicy::new()
                .confine(&jail)
                .and_then(|p| p.asset_root(dir.path()))
                .is_err()
        );
    }
}
