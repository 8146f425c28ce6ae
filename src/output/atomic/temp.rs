//! The temporaries outputs are written to, and what becomes of them.
//!
//! - A temporary is created with `O_EXCL` under a random name `.obscurance-XXXXXX.tmp` in its
//!   destination's folder, registered (so that [`remove_temporaries`] removes it), and held
//!   under an exclusive `flock` for as long as its writer has it open: a writer that dies,
//!   even by SIGKILL, releases the lock with its descriptors.
//! - Before renaming into a folder, a commit holds the folder's lock and [`sweep`]s it: it
//!   removes the temporaries whose lock it can take, that is whose writers are gone.
//!   Creating and locking a temporary are two steps, so a temporary modified in the last
//!   [`SWEEP_MIN_AGE`] is never touched, locked or not: a writer locks its temporary
//!   microseconds after creating it, and the margin also spares writers that hold no lock
//!   (builds without this rule, or a file system whose locks do not reach across hosts)
//!   while they write.
//! - A temporary that replaces a regular file takes its permission bits (`rwx`, not the
//!   set-id and sticky bits) from the start and, at the rename, its owner and group where
//!   this process may give them (root, or the owner keeping its group).

use std::fs::{File, Permissions};
use std::os::unix::ffi::OsStrExt;
use std::os::unix::fs::{MetadataExt, OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, PoisonError};
use std::time::{Duration, SystemTime};

use tempfile::NamedTempFile;

/// How the names of temporary files begin; the rest is random.
pub const TEMP_PREFIX: &str = ".obscurance-";

/// How the names of temporary files end.
const TEMP_SUFFIX: &str = ".tmp";

/// Random ASCII letters and digits between the prefix and the suffix.
const TEMP_RANDOM_LEN: usize = 6;

/// A temporary modified more recently than this is never swept.
pub(crate) const SWEEP_MIN_AGE: Duration = Duration::from_secs(60);

/// The temporaries this process has created and not yet renamed or removed, and whether
/// [`remove_temporaries`] has run (then no temporary is created and nothing is committed).
#[derive(Default)]
pub(super) struct Registry {
    pub closed: bool,
    pub temps: Vec<PathBuf>,
}

pub(super) static REGISTRY: Mutex<Registry> = Mutex::new(Registry {
    closed: false,
    temps: Vec::new(),
});

/// Held while a set's files are renamed and while [`remove_temporaries`] runs; always taken
/// before [`REGISTRY`].
pub(super) static COMMIT: Mutex<()> = Mutex::new(());

pub(super) fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Removes every temporary file this process has open for an output, waiting for a commit in
/// progress to finish; from then on no temporary is created and nothing is committed (writes
/// and commits fail with [`crate::Error::Interrupted`]). For a signal handler, before it exits.
pub fn remove_temporaries() {
    let _commit = lock(&COMMIT);
    let mut registry = lock(&REGISTRY);
    registry.closed = true;
    for path in registry.temps.drain(..) {
        let _ = std::fs::remove_file(path);
    }
}

/// A registered temporary file in an output's folder, locked; dropping it removes it.
#[derive(Debug)]
pub(super) struct Temp {
    pub file: Option<NamedTempFile>,
    pub path: PathBuf,
}

impl Temp {
    /// Creates a temporary in `dir` for `target`: with the permission bits of `target` where
    /// it is a regular file, else 0666, less the umask either way (as `File::create` gives).
    pub fn create(dir: &Path, target: Option<&Path>) -> std::io::Result<Temp> {
        let mode = target.and_then(regular_mode).unwrap_or(0o666);
        let mut registry = lock(&REGISTRY);
        if registry.closed {
            return Err(std::io::Error::other("interrupted"));
        }
        let file = tempfile::Builder::new()
            .prefix(TEMP_PREFIX)
            .suffix(TEMP_SUFFIX)
            .rand_bytes(TEMP_RANDOM_LEN)
            .permissions(Permissions::from_mode(mode))
            .tempfile_in(dir)?;
        // Held until the file is closed: the sign, to a sweep, that its writer lives. A file
        // system without flock keeps the temporary from every sweep instead (a sweep there
        // cannot take the lock either).
        let _ = file.as_file().lock();
        let path = file.path().to_owned();
        registry.temps.push(path.clone());
        Ok(Temp {
            file: Some(file),
            path,
        })
    }

    /// Gives the temporary the owner, group and permission bits of `target` where it is a
    /// regular file, then renames it to `target`; the caller holds [`COMMIT`].
    pub fn persist(mut self, target: &Path) -> std::io::Result<()> {
        let Some(file) = self.file.take() else {
            return Err(std::io::Error::other("temporary already gone"));
        };
        keep_owner_and_mode(file.as_file(), target);
        match file.persist(target) {
            Ok(_) => {
                forget(&self.path);
                Ok(())
            }
            Err(e) => {
                self.file = Some(e.file);
                Err(e.error)
            }
        }
    }
}

/// Checks that a temporary can be created in `dir` (and removes it at once): the honest test
/// of a folder's writability, which permission bits are not (for root, or on a read-only
/// file system).
pub(crate) fn probe_folder(dir: &Path) -> std::io::Result<()> {
    Temp::create(dir, None).map(drop)
}

fn forget(path: &Path) {
    lock(&REGISTRY).temps.retain(|p| p != path);
}

impl Drop for Temp {
    fn drop(&mut self) {
        if let Some(file) = self.file.take() {
            drop(file);
            forget(&self.path);
        }
    }
}

/// The permission bits (`rwx` for owner, group and others) of `path` where it is a regular
/// file (not through a symlink).
fn regular_mode(path: &Path) -> Option<u32> {
    let meta = std::fs::symlink_metadata(path).ok()?;
    meta.file_type().is_file().then_some(meta.mode() & 0o777)
}

/// Where `target` is a regular file, gives `file` its owner and group (or only its group, or
/// neither, as far as this process may: a chown is allowed to root, and to the owner for a
/// group it belongs to) and then its permission bits: the owner first, because a chown by
/// anyone but root clears set-id bits, and because the mode may not let others read what
/// the old file did not. Failures leave the temporary as it was created.
fn keep_owner_and_mode(file: &File, target: &Path) {
    let Ok(meta) = std::fs::symlink_metadata(target) else {
        return;
    };
    if !meta.file_type().is_file() {
        return;
    }
    let (uid, gid) = (meta.uid(), meta.gid());
    let ours = file.metadata().map(|m| (m.uid(), m.gid())).ok();
    if ours != Some((uid, gid)) && std::os::unix::fs::fchown(file, Some(uid), Some(gid)).is_err() {
        let _ = std::os::unix::fs::fchown(file, None, Some(gid));
    }
    let _ = file.set_permissions(Permissions::from_mode(meta.mode() & 0o777));
}

/// Whether `name` is a temporary's: the prefix, [`TEMP_RANDOM_LEN`] ASCII letters and digits
/// (what tempfile draws from), the suffix, and nothing else.
fn is_temp_name(name: &[u8]) -> bool {
    name.strip_prefix(TEMP_PREFIX.as_bytes())
        .and_then(|rest| rest.strip_suffix(TEMP_SUFFIX.as_bytes()))
        .is_some_and(|random| {
            random.len() == TEMP_RANDOM_LEN && random.iter().all(u8::is_ascii_alphanumeric)
        })
}

/// Removes from `dir` the temporaries left by writers that are gone: regular files (never
/// followed through a link) named as [`is_temp_name`] says, not this process's own,
/// unmodified for [`SWEEP_MIN_AGE`], whose lock can be taken at once. The caller holds the
/// folder's lock, so no temporary is renamed into place meanwhile. Best effort: whatever
/// cannot be read or removed is left.
pub(super) fn sweep(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    // This process's own are never opened: under POSIX-style locks (as NFS gives flock) a
    // process could take its own lock again, and closing the file would drop it.
    let own: Vec<PathBuf> = lock(&REGISTRY)
        .temps
        .iter()
        .filter_map(|p| p.file_name().map(PathBuf::from))
        .collect();
    let now = SystemTime::now();
    for entry in entries.flatten() {
        let name = entry.file_name();
        if is_temp_name(name.as_bytes()) && !own.iter().any(|p| p.as_os_str() == name) {
            let _ = remove_if_abandoned(&dir.join(&name), now);
        }
    }
}

/// Removes `path` if it is a regular file unmodified since `now - SWEEP_MIN_AGE` whose lock
/// this process can take at once, and still the file it locked when it removes it.
fn remove_if_abandoned(path: &Path, now: SystemTime) -> std::io::Result<()> {
    let seen = std::fs::symlink_metadata(path)?;
    let old = |m: &std::fs::Metadata| {
        m.modified()
            .ok()
            .and_then(|t| now.duration_since(t).ok())
            .is_some_and(|age| age >= SWEEP_MIN_AGE)
    };
    if !seen.file_type().is_file() || !old(&seen) {
        return Ok(());
    }
    // Not through a link, and never waiting on a FIFO put there meanwhile.
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK | libc::O_NOCTTY)
        .open(path)?;
    let opened = file.metadata()?;
    let same = |m: &std::fs::Metadata| (m.dev(), m.ino()) == (opened.dev(), opened.ino());
    if !opened.file_type().is_file() || !same(&seen) || !old(&opened) {
        return Ok(());
    }
    if file.try_lock().is_err() {
        return Ok(());
    }
    if std::fs::symlink_metadata(path).is_ok_and(|now| same(&now)) {
        std::fs::remove_file(path)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A file at `dir/name` last modified an hour ago.
    fn old_file(dir: &Path, name: &str) -> PathBuf {
        let path = dir.join(name);
        let file = File::create(&path).expect("create");
        let hour_ago = SystemTime::now() - Duration::from_secs(3600);
        file.set_modified(hour_ago).expect("mtime");
        path
    }

    #[test]
    fn names_are_the_exact_pattern_tempfile_draws() {
        let dir = tempfile::tempdir().expect("tempdir");
        let temp = Temp::create(dir.path(), None).expect("temp");
        let name = temp.path.file_name().expect("name").as_bytes().to_vec();
        assert!(is_temp_name(&name), "{:?}", String::from_utf8_lossy(&name));
        for other in [
            ".obscurance-abc12.tmp",
            ".obscurance-abc1234.tmp",
            ".obscurance-abc-12.tmp",
            ".obscurance-abc123.tmp~",
            "x.obscurance-abc123.tmp",
            ".obscurance-abc123.TMP",
            ".obscurance-ab\u{e9}12.tmp",
        ] {
            assert!(!is_temp_name(other.as_bytes()), "{other}");
        }
    }

    /// An old unlocked temporary goes; one locked by another open file (as another process
    /// holds it), a young one, this process's own, a link, a folder and names outside the
    /// pattern stay.
    #[test]
    fn a_sweep_removes_only_old_unlocked_temporaries() {
        let dir = tempfile::tempdir().expect("tempdir");
        let d = dir.path();
        let dead = old_file(d, ".obscurance-Dead01.tmp");
        let live = old_file(d, ".obscurance-Live01.tmp");
        let holder = File::open(&live).expect("open");
        holder.lock().expect("lock");
        let young = d.join(".obscurance-Young1.tmp");
        std::fs::write(&young, "").expect("write");
        let victim = old_file(d, "victim");
        let link = d.join(".obscurance-Link01.tmp");
        std::os::unix::fs::symlink(&victim, &link).expect("link");
        let folder = d.join(".obscurance-Dir001.tmp");
        std::fs::create_dir(&folder).expect("mkdir");
        let unlike = old_file(d, ".obscurance-Dead0001.tmp");
        let own = Temp::create(d, None).expect("temp");
        File::options()
            .write(true)
            .open(&own.path)
            .and_then(|f| f.set_modified(SystemTime::now() - Duration::from_secs(3600)))
            .expect("age");
        sweep(d);
        assert!(!dead.exists());
        for kept in [&live, &young, &victim, &folder, &unlike, &own.path] {
            assert!(kept.exists(), "{}", kept.display());
        }
        assert!(std::fs::symlink_metadata(&link).is_ok());
        drop(holder);
        sweep(d);
        assert!(!live.exists());
    }

    #[test]
    fn a_replaced_file_keeps_its_mode_and_owner() {
        let dir = tempfile::tempdir().expect("tempdir");
        let target = dir.path().join("out.txt");
        std::fs::write(&target, "old").expect("write");
        std::fs::set_permissions(&target, Permissions::from_mode(0o4640)).expect("chmod");
        let root = can_give_files_away(dir.path());
        if root {
            std::os::unix::fs::chown(&target, Some(1234), Some(4321)).expect("chown");
        }
        let temp = Temp::create(dir.path(), Some(&target)).expect("temp");
        // From the start no one may read it whom the old file kept out (the umask may take
        // more away).
        let created = std::fs::metadata(&temp.path).expect("stat").mode();
        assert_eq!(created & 0o7777 & !0o640, 0, "{created:o}");
        temp.persist(&target).expect("persist");
        let meta = std::fs::metadata(&target).expect("stat");
        assert_eq!(meta.mode() & 0o7777, 0o640, "set-id bits dropped, rwx kept");
        if root {
            assert_eq!((meta.uid(), meta.gid()), (1234, 4321));
        }
    }

    /// Whether this process may give files away (root, or CAP_CHOWN): tried on a file in
    /// `dir`.
    fn can_give_files_away(dir: &Path) -> bool {
        let probe = dir.join("probe");
        std::fs::write(&probe, "").expect("write");
        let given = std::os::unix::fs::chown(&probe, Some(1234), None).is_ok();
        std::fs::remove_file(&probe).expect("rm");
        given
    }
}
