//! Shard files: one machine's part of a bake, and their merge.
//!
//! A shard holds the (index, value) pairs of a contiguous part of a bake's work items
//! ([`super::shard_range`]) and a header with every parameter that shapes the result — the
//! bake kind, the scene's path and a hash of its bytes, sampler, samples, seed, ρ, dmax,
//! backend, lightmap size, padding and supersampling — so that a merge refuses parts from
//! another mesh or other settings, a missing part, or a part given twice.
//!
//! Layout (all integers and floats little-endian):
//!
//! ```text
//! OBSCURANCE-SHARD 1\n
//! shard=K\n shards=N\n items=M\n count=C\n     (K of N; M items in all shards; C here)
//! key=value\n ...                             (the parameters, in a fixed order)
//! \n                                          (an empty line ends the header)
//! C × (u32 index, f32 value)
//! u64 FNV-1a hash of every byte before it     (detects truncation and corruption)
//! ```
//!
//! A bake with more than one value per item (a lightmap with bent normals: the obscurance,
//! then the bent normal's x, y, z) records `values_per_item=V` among its parameters and
//! stores C × (u32 index, V × f32 value); without the parameter V is 1. An adaptive bake
//! stores 3: the value, the samples and the half-width.
//!
//! Keys are ASCII letters, digits, `_`, `.` and `-`; values are escaped text
//! ([`crate::output::escape`]), the provenance's own, so the scene's path is one line whatever
//! its bytes and reads back exactly ([`crate::output::unescape_path`]); a UTF-8 path without
//! backslashes or control characters is stored as it is.

use std::collections::BTreeMap;
use std::fmt;
use std::io::Write;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use crate::error::{Error, Result};
use crate::film::AdaptiveMaps;
use crate::hash::Fnv64;
use crate::output::{PendingFile, escape, is_escaped, write_error};

/// The first line of every shard file.
const MAGIC: &str = "OBSCURANCE-SHARD 1\n";

/// Which part of a split bake one run bakes: shard `k` of `n` (0-based), written `K/N`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShardSpec {
    k: u32,
    n: u32,
}

impl ShardSpec {
    /// Shard `k` of `n`, or `None` unless `k < n`.
    pub fn new(k: u32, n: u32) -> Option<Self> {
        (k < n).then_some(ShardSpec { k, n })
    }

    /// This shard's number, 0-based.
    pub fn k(self) -> u32 {
        self.k
    }

    /// How many shards the bake is split into.
    pub fn n(self) -> u32 {
        self.n
    }

    /// The part of `len` work items this shard bakes ([`super::shard_range`]).
    pub fn range(self, len: usize) -> Range<usize> {
        super::shard_range(self.k, self.n, len)
    }
}

impl fmt::Display for ShardSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl FromStr for ShardSpec {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let bad = || format!("`{s}` is not K/N with 0 <= K < N (e.g. 0/4)");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let number = |t: &str| t.trim().parse::<u32>().map_err(|_| bad());
        ShardSpec::new(number(k)?, number(n)?).ok_or_else(bad)
    }
}

/// One shard: which part of how many, the parameters, and its pairs.
#[derive(Clone, Debug, PartialEq)]
pub struct Shard {
    /// This shard's number, 0-based.
    pub shard: u32,
    /// How many shards the bake was split into.
    pub shards: u32,
    /// Work items in the whole bake.
    pub items: u64,
    /// Every parameter that shapes the result, as (key, value), in a fixed order.
    pub params: Vec<(String, String)>,
    /// The items' indices (vertex or texel), ascending.
    pub indices: Vec<u32>,
    /// The items' values, [`Shard::values_per_item`] per item.
    pub values: Vec<f32>,
}

/// The parameter that records more than one value per item.
pub const VALUES_PER_ITEM: &str = "values_per_item";

/// Values per item of an adaptive bake's shard: the value, the samples, the half-width.
pub const ADAPTIVE_VALUES_PER_ITEM: usize = 3;

/// Interleaves values with their samples (exact as f32 below 2^24) and half-widths, as an
/// adaptive bake's shard stores them.
pub fn pack_adaptive(values: &[f32], maps: &AdaptiveMaps) -> Vec<f32> {
    let per_item = values.iter().zip(&maps.samples).zip(&maps.half_width);
    per_item
        .flat_map(|((&v, &n), &h)| [v, n as f32, h])
        .collect()
}

/// The values and adaptive maps of a shard's packed values ([`pack_adaptive`]).
pub fn unpack_adaptive(packed: &[f32]) -> (Vec<f32>, AdaptiveMaps) {
    let items = packed.chunks_exact(ADAPTIVE_VALUES_PER_ITEM);
    let mut maps = AdaptiveMaps {
        samples: Vec::with_capacity(items.len()),
        half_width: Vec::with_capacity(items.len()),
    };
    let mut values = Vec::with_capacity(items.len());
    for c in items {
        values.push(c[0]);
        maps.samples.push(c[1] as u32);
        maps.half_width.push(c[2]);
    }
    (values, maps)
}

impl Shard {
    /// The file's bytes.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let mut out = String::from(MAGIC);
        out.push_str(&format!(
            "shard={}\nshards={}\nitems={}\ncount={}\n",
            self.shard,
            self.shards,
            self.items,
            self.indices.len()
        ));
        for (k, v) in &self.params {
            if !is_key(k) || !is_escaped(v) {
                return Err(Error::InvalidConfig(format!(
                    "shard parameter `{}` cannot be stored (keys are letters, digits, `_`, `.` \
                     and `-`; values are escaped text)",
                    escape(k.as_bytes())
                )));
            }
            out.push_str(&format!("{k}={v}\n"));
        }
        out.push('\n');
        let mut bytes = out.into_bytes();
        let stride = self.values_per_item().map_err(Error::InvalidConfig)?;
        if self.values.len() != self.indices.len() * stride {
            return Err(Error::InvalidConfig(format!(
                "a shard of {} items holds {} values, not {stride} per item",
                self.indices.len(),
                self.values.len()
            )));
        }
        bytes.reserve(self.indices.len() * (4 + 4 * stride) + 8);
        for (&i, v) in self.indices.iter().zip(self.values.chunks_exact(stride)) {
            bytes.extend_from_slice(&i.to_le_bytes());
            for v in v {
                bytes.extend_from_slice(&v.to_le_bytes());
            }
        }
        let mut hash = Fnv64::default();
        hash.update(&bytes);
        bytes.extend_from_slice(&hash.finish().to_le_bytes());
        Ok(bytes)
    }

    /// Writes the shard to a temporary file beside `path`, for the caller to commit.
    pub fn write(&self, path: &Path) -> Result<PendingFile> {
        let bytes = self.to_bytes()?;
        PendingFile::write(path, |w| w.write_all(&bytes).map_err(write_error(path)))
    }

    /// Reads and checks a shard file.
    pub fn read(path: &Path) -> Result<Shard> {
        // Only a regular file: a FIFO or a device named as a shard is refused, not read.
        let (file, len) = crate::files::open_input(path)?;
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut std::io::Read::take(file, len), &mut bytes)
            .map_err(|e| Error::io(path, e))?;
        Shard::from_bytes(&bytes).map_err(|message| Error::Shard {
            path: path.to_owned(),
            message,
        })
    }

    fn from_bytes(bytes: &[u8]) -> std::result::Result<Shard, String> {
        let bad = || "not a complete obscurance shard file (truncated or corrupt)".to_owned();
        if !bytes.starts_with(MAGIC.as_bytes()) {
            return Err("not an obscurance shard file".into());
        }
        let (body, tail) = bytes.split_at(bytes.len().checked_sub(8).ok_or_else(bad)?);
        let mut hash = Fnv64::default();
        hash.update(body);
        if tail != hash.finish().to_le_bytes() {
            return Err(bad());
        }
        let end = body.windows(2).position(|w| w == b"\n\n").ok_or_else(bad)?;
        let header = std::str::from_utf8(&body[MAGIC.len()..=end]).map_err(|_| bad())?;
        let mut fields = Vec::new();
        // Split at `\n` only, as written: `lines()` would also eat a value's trailing `\r`.
        for line in header.split_terminator('\n') {
            // The rules `to_bytes` writes by: a key of [`is_key`]'s characters, an escaped value.
            let (k, v) = line
                .split_once('=')
                .filter(|&(k, v)| is_key(k) && is_escaped(v))
                .ok_or_else(bad)?;
            fields.push((k.to_owned(), v.to_owned()));
        }
        let number = |key: &str, at: usize| -> std::result::Result<u64, String> {
            match fields.get(at) {
                Some((k, v)) if k == key => v.parse().map_err(|_| bad()),
                _ => Err(bad()),
            }
        };
        let small = |n: u64| u32::try_from(n).map_err(|_| bad());
        let shard = small(number("shard", 0)?)?;
        let shards = small(number("shards", 1)?)?;
        let items = number("items", 2)?;
        let count = number("count", 3)?;
        let pairs = &body[end + 2..];
        let mut shard = Shard {
            shard,
            shards,
            items,
            params: fields.split_off(4),
            indices: Vec::new(),
            values: Vec::new(),
        };
        let stride = shard.values_per_item()?;
        let record = 4 + 4 * stride as u64;
        if Some(pairs.len() as u64) != count.checked_mul(record) || shard.shard >= shards {
            return Err(bad());
        }
        let word = |c: &[u8]| [c[0], c[1], c[2], c[3]];
        // Sized by the bytes present, which the check above ties to the count.
        shard.indices.reserve(count as usize);
        shard.values.reserve(count as usize * stride);
        for c in pairs.chunks_exact(record as usize) {
            shard.indices.push(u32::from_le_bytes(word(&c[..4])));
            for v in c[4..].chunks_exact(4) {
                shard.values.push(f32::from_le_bytes(word(v)));
            }
        }
        Ok(shard)
    }

    /// Values per item: the `values_per_item` parameter (1 to 16), 1 without it.
    pub fn values_per_item(&self) -> std::result::Result<usize, String> {
        match self.param(VALUES_PER_ITEM) {
            None => Ok(1),
            Some(v) => v
                .parse::<usize>()
                .ok()
                .filter(|n| (1..=16).contains(n))
                .ok_or_else(|| format!("bad `{VALUES_PER_ITEM}` `{v}` (1 to 16)")),
        }
    }

    /// The value of parameter `key`.
    pub fn param(&self, key: &str) -> Option<&str> {
        self.params
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
}

/// Whether `key` can be a parameter's key: not empty, of ASCII letters, digits, `_`, `.` and
/// `-` (every key a bake records), so that `=` ends it and no key needs escaping.
fn is_key(key: &str) -> bool {
    !key.is_empty()
        && key
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'.' | b'-'))
}

/// The file shard `k` of `n` of a bake into `out` writes: `OUT.shard-K-of-N`.
pub fn shard_path(out: &Path, k: u32, n: u32) -> PathBuf {
    let mut name = out.as_os_str().to_owned();
    name.push(format!(".shard-{k}-of-{n}"));
    PathBuf::from(name)
}

/// The first parameter, by key, whose value differs between `a` and `b` or that only one has:
/// (key, `b`'s value, `a`'s value). The scene's path is not compared: the mesh hash is, and
/// [`super::run_merge`] checks that the paths name one file.
fn differing_param<'a>(
    a: &'a Shard,
    b: &'a Shard,
) -> Option<(&'a str, Option<&'a str>, Option<&'a str>)> {
    a.params
        .iter()
        .chain(&b.params)
        .map(|(k, _)| k.as_str())
        .filter(|&k| k != "scene")
        .find(|&k| a.param(k) != b.param(k))
        .map(|k| (k, b.param(k), a.param(k)))
}

/// Merges shards read from the given files into one bake's parameters (shard 0's), indices
/// and values, in item order. Every shard must carry the same parameters (the scene's path
/// aside, see [`super::run_merge`]) and split, and each part `0..N` must be given exactly
/// once.
pub fn merge(parts: Vec<(PathBuf, Shard)>) -> Result<Shard> {
    let fail = |m: String| Err(Error::InvalidConfig(m));
    let Some((first_path, first)) = parts.first() else {
        return fail("merge: no shard files given".into());
    };
    let n = first.shards;
    // By part number; a map, not a table of N slots: N comes from the file.
    let mut slots: BTreeMap<u32, &(PathBuf, Shard)> = BTreeMap::new();
    for part @ (path, shard) in &parts {
        if shard.shard >= shard.shards {
            return fail(format!(
                "{}: part {} of a split into {} shards",
                path.display(),
                shard.shard,
                shard.shards
            ));
        }
        if shard.shards != n || shard.items != first.items {
            return fail(format!(
                "{}: part of a split into {} shards of {} items, but {} is part of {} shards of {} items",
                path.display(),
                shard.shards,
                shard.items,
                first_path.display(),
                n,
                first.items
            ));
        }
        if let Some((k, theirs, ours)) = differing_param(first, shard) {
            let unset = "not set";
            return fail(format!(
                "{}: {k} differs from {}'s ({} vs {})",
                path.display(),
                first_path.display(),
                theirs.unwrap_or(unset),
                ours.unwrap_or(unset),
            ));
        }
        if shard.params.len() != first.params.len() {
            return fail(format!(
                "{}: parameters differ from {}'s",
                path.display(),
                first_path.display()
            ));
        }
        if let Some((other, _)) = slots.insert(shard.shard, part) {
            return fail(format!(
                "shard {} of {n} given twice: {} and {}",
                shard.shard,
                other.display(),
                path.display()
            ));
        }
    }
    // The first part number absent: where the sorted keys first skip one, else past the last.
    let missing = (0..n)
        .zip(slots.keys())
        .find(|&(k, &got)| k != got)
        .map(|(k, _)| k)
        .or_else(|| (slots.len() < n as usize).then_some(slots.len() as u32));
    if let Some(k) = missing {
        return fail(format!("shard {k} of {n} is missing"));
    }
    // Shard 0's parameters: the same as every part's but for how the scene's path is spelled.
    let params = slots
        .get(&0)
        .map_or_else(Vec::new, |(_, s)| s.params.clone());
    // Sized by what the parts hold, not by the header's item count.
    let held = slots.values().map(|(_, s)| s.indices.len()).sum();
    let mut merged = Shard {
        shard: 0,
        shards: 1,
        items: first.items,
        params,
        indices: Vec::with_capacity(held),
        values: Vec::with_capacity(held),
    };
    for (path, shard) in slots.into_values() {
        let ascending = shard
            .indices
            .first()
            .is_none_or(|&i| merged.indices.last().is_none_or(|&last| i > last))
            && shard.indices.windows(2).all(|w| w[0] < w[1]);
        if !ascending {
            return fail(format!("{}: items out of order", path.display()));
        }
        merged.indices.extend_from_slice(&shard.indices);
        merged.values.extend_from_slice(&shard.values);
    }
    if merged.indices.len() as u64 != first.items {
        return fail(format!(
            "the shards hold {} items, the bake has {}",
            merged.indices.len(),
            first.items
        ));
    }
    Ok(merged)
}

#[cfg(test)]
mod tests;
