//! The study's reference image, cached on disk under a key made of every parameter that
//! changes it.
//!
//! A cache file `reference-<hash>.bin` holds a magic line, the key's text (checked on reading,
//! so a hash collision or an edited key is a miss, never a wrong reference), the size, then the
//! `Y` and `A` channels as little-endian f32. It is written atomically.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::film::Film;
use crate::hash::fnv1a64;
use crate::output::write_atomically;

const MAGIC: &[u8] = b"obscurance-reference-v1\n";

/// The cache key: `key=value` lines, one per parameter.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ReferenceKey {
    lines: Vec<(String, String)>,
}

impl ReferenceKey {
    /// Adds a parameter.
    pub fn with(mut self, key: &str, value: impl ToString) -> Self {
        self.lines.push((key.to_owned(), value.to_string()));
        self
    }

    /// The key as text.
    pub fn text(&self) -> String {
        self.lines
            .iter()
            .map(|(k, v)| format!("{k}={v}\n"))
            .collect()
    }

    /// The cache file for this key in `dir`.
    pub fn path_in(&self, dir: &Path) -> PathBuf {
        dir.join(format!(
            "reference-{:016x}.bin",
            fnv1a64(self.text().as_bytes())
        ))
    }
}

/// The cached reference for `key` in `dir`, if there is one with exactly this key.
pub fn load(dir: &Path, key: &ReferenceKey) -> Option<Film> {
    let bytes = std::fs::read(key.path_in(dir)).ok()?;
    let rest = bytes.strip_prefix(MAGIC)?;
    let text = key.text();
    let rest = rest.strip_prefix(text.as_bytes())?.strip_prefix(b"\0")?;
    let u32_at = |b: &[u8], i: usize| -> Option<u32> {
        Some(u32::from_le_bytes(b.get(i..i + 4)?.try_into().ok()?))
    };
    let (width, height) = (u32_at(rest, 0)?, u32_at(rest, 4)?);
    let n = width as usize * height as usize;
    let data = rest.get(8..)?;
    if data.len() != 8 * n {
        return None;
    }
    let floats: Vec<f32> = data
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    let mut film = Film::new(width, height);
    film.y.copy_from_slice(&floats[..n]);
    film.a.copy_from_slice(&floats[n..]);
    Some(film)
}

/// Stores `film` as the reference for `key` in `dir` (created if missing).
pub fn store(dir: &Path, key: &ReferenceKey, film: &Film) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let path = key.path_in(dir);
    write_atomically(&path, |w| {
        let io = |e| Error::io(&path, e);
        w.write_all(MAGIC).map_err(io)?;
        w.write_all(key.text().as_bytes()).map_err(io)?;
        w.write_all(b"\0").map_err(io)?;
        w.write_all(&film.width.to_le_bytes()).map_err(io)?;
        w.write_all(&film.height.to_le_bytes()).map_err(io)?;
        for v in film.y.iter().chain(&film.a) {
            w.write_all(&v.to_le_bytes()).map_err(io)?;
        }
        w.flush().map_err(io)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_key_mismatch_is_a_miss() {
        let dir = tempfile::tempdir().expect("tempdir");
        let key = ReferenceKey::default().with("a", 1).with("b", "x");
        let mut film = Film::new(3, 2);
        film.y = vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6];
        film.a = vec![1.0, 1.0, 0.0, 1.0, 0.0, 1.0];
        assert!(load(dir.path(), &key).is_none());
        store(dir.path(), &key, &film).expect("store");
        assert_eq!(load(dir.path(), &key), Some(film));
        let other = ReferenceKey::default().with("a", 2).with("b", "x");
        assert_ne!(key.path_in(dir.path()), other.path_in(dir.path()));
        assert!(load(dir.path(), &other).is_none());
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
    }
}
