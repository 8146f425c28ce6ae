//! The study's reference image, cached on disk under a key made of every parameter that
//! changes it.
//!
//! A cache file `reference-<hash>.bin` holds a magic line, the key's text (checked on reading,
//! so a hash collision or an edited key is a miss, never a wrong reference), the size, the
//! `Y` and `A` channels as little-endian f32, and the FNV-1a hash of everything before it, so
//! a damaged file is found and rendered again, never used. It is written atomically.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::film::Film;
use crate::hash::fnv1a64;
use crate::output::write_atomically;

const MAGIC: &[u8] = b"obscurance-reference-v2\n";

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

/// What the cache holds for a key.
#[derive(Clone, Debug, PartialEq)]
pub enum Cached {
    /// The reference, intact.
    Hit(Film),
    /// No reference for this key (no file, another key, or an older format).
    Miss,
    /// The file for this key is damaged (truncated, or its checksum does not match).
    Damaged(PathBuf),
}

/// The cached reference for `key` in `dir`.
pub fn load(dir: &Path, key: &ReferenceKey) -> Cached {
    let path = key.path_in(dir);
    let Ok(bytes) = std::fs::read(&path) else {
        return Cached::Miss;
    };
    if !bytes.starts_with(MAGIC) {
        return Cached::Miss;
    }
    let Some((body, sum)) = bytes.split_last_chunk::<8>() else {
        return Cached::Damaged(path);
    };
    if fnv1a64(body) != u64::from_le_bytes(*sum) {
        return Cached::Damaged(path);
    }
    match parse(&body[MAGIC.len()..], key) {
        Some(Some(film)) => Cached::Hit(film),
        Some(None) => Cached::Miss,
        None => Cached::Damaged(path),
    }
}

/// The film in a checked file's body after the magic line: `Some(None)` where the body holds
/// another key, `None` where it is malformed.
fn parse(rest: &[u8], key: &ReferenceKey) -> Option<Option<Film>> {
    let text = key.text();
    let Some(rest) = rest.strip_prefix(text.as_bytes()) else {
        return Some(None);
    };
    let rest = rest.strip_prefix(b"\0")?;
    let u32_at = |b: &[u8], i: usize| -> Option<u32> {
        Some(u32::from_le_bytes(b.get(i..i + 4)?.try_into().ok()?))
    };
    let (width, height) = (u32_at(rest, 0)?, u32_at(rest, 4)?);
    // A size whose pixels could not fit in the file is damage, found before any allocation.
    let n = (width as usize).checked_mul(height as usize)?;
    let data = rest.get(8..)?;
    if Some(data.len()) != n.checked_mul(8) {
        return None;
    }
    let floats: Vec<f32> = data
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    let mut film = Film::new(width, height);
    film.y.copy_from_slice(&floats[..n]);
    film.a.copy_from_slice(&floats[n..]);
    Some(Some(film))
}

/// Stores `film` as the reference for `key` in `dir` (created if missing).
pub fn store(dir: &Path, key: &ReferenceKey, film: &Film) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let path = key.path_in(dir);
    let mut bytes = Vec::with_capacity(MAGIC.len() + 8 * film.y.len() + 64);
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(key.text().as_bytes());
    bytes.push(0);
    bytes.extend_from_slice(&film.width.to_le_bytes());
    bytes.extend_from_slice(&film.height.to_le_bytes());
    for v in film.y.iter().chain(&film.a) {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    let sum = fnv1a64(&bytes);
    bytes.extend_from_slice(&sum.to_le_bytes());
    write_atomically(&path, |w| {
        let io = |e| Error::io(&path, e);
        w.write_all(&bytes).map_err(io)?;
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
        assert_eq!(load(dir.path(), &key), Cached::Miss);
        store(dir.path(), &key, &film).expect("store");
        assert_eq!(load(dir.path(), &key), Cached::Hit(film));
        let other = ReferenceKey::default().with("a", 2).with("b", "x");
        assert_ne!(key.path_in(dir.path()), other.path_in(dir.path()));
        assert_eq!(load(dir.path(), &other), Cached::Miss);
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
    }

    #[test]
    fn any_flipped_byte_or_truncation_is_damage_never_a_wrong_reference() {
        let dir = tempfile::tempdir().expect("tempdir");
        let key = ReferenceKey::default().with("scene", "box");
        let mut film = Film::new(4, 3);
        film.y = (0..12).map(|i| i as f32 / 12.0).collect();
        film.a = vec![1.0; 12];
        store(dir.path(), &key, &film).expect("store");
        let path = key.path_in(dir.path());
        let good = std::fs::read(&path).expect("read");
        // Every byte after the magic line, flipped in turn (a flipped magic is an unknown
        // format: a miss, rendered again like any miss).
        for i in MAGIC.len()..good.len() {
            let mut bad = good.clone();
            bad[i] ^= 0x10;
            std::fs::write(&path, &bad).expect("write");
            assert_eq!(
                load(dir.path(), &key),
                Cached::Damaged(path.clone()),
                "byte {i}"
            );
        }
        for len in [MAGIC.len(), MAGIC.len() + 5, good.len() - 1] {
            std::fs::write(&path, &good[..len]).expect("write");
            assert_eq!(
                load(dir.path(), &key),
                Cached::Damaged(path.clone()),
                "{len}"
            );
        }
        std::fs::write(&path, &good).expect("write");
        assert_eq!(load(dir.path(), &key), Cached::Hit(film));
    }

    /// A checksummed file whose size overflows (width × height × 8 bytes past `usize`) is
    /// damage, not a panic or a huge allocation: found by `fuzz/` (target `reference`).
    #[test]
    fn a_size_past_usize_is_damage() {
        let dir = tempfile::tempdir().expect("tempdir");
        let key = ReferenceKey::default().with("scene", "box");
        let path = key.path_in(dir.path());
        // 2^31 × 2^30 pixels: 8 bytes each wrap to 0, the empty pixel data that follows; the
        // fuzzer's find: a key's text read as the size ("scen" × "e=bo").
        let text = |b: &[u8; 4]| u32::from_le_bytes(*b);
        let sizes = [
            (1u32 << 31, 1u32 << 30),
            (u32::MAX, u32::MAX),
            (text(b"scen"), text(b"e=bo")),
        ];
        for (width, height) in sizes {
            let mut bytes = MAGIC.to_vec();
            bytes.extend_from_slice(key.text().as_bytes());
            bytes.push(0);
            bytes.extend_from_slice(&width.to_le_bytes());
            bytes.extend_from_slice(&height.to_le_bytes());
            let sum = fnv1a64(&bytes);
            bytes.extend_from_slice(&sum.to_le_bytes());
            std::fs::write(&path, &bytes).expect("write");
            assert_eq!(
                load(dir.path(), &key),
                Cached::Damaged(path.clone()),
                "{width}x{height}"
            );
        }
    }
}
