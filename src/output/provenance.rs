//! What produced an output, recorded in it: the seed, sampler, backend, samples per point and
//! the job's own parameters.
//!
//! Every value is held escaped ([`escape`]), so that any file name, whatever its bytes, is one
//! line of printable text in every format (EXR, PNG, PLY, OBJ and GLB text, shard headers)
//! and reads back exactly ([`unescape`]).

use std::borrow::Cow;
use std::ffi::OsStr;
use std::os::unix::ffi::OsStrExt;
use std::path::{Path, PathBuf};

use crate::backend::BackendInfo;
use crate::estimator::EstimatorConfig;
use crate::sampling::{CpMode, SamplerConfig, SamplerKind};

/// (key, value) pairs, in the order they are written; values escaped ([`escape`]).
pub type Provenance = Vec<(String, String)>;

/// The provenance every estimating job records: version, scene, sampler, samples, seed, ρ,
/// dmax, the direction options that are not their defaults, backend, then Halton's offset
/// mode, Embree's robust flag and the ignored backfaces where they apply.
pub fn provenance(
    scene: &Path,
    sampler: &SamplerConfig,
    estimator: &EstimatorConfig,
    backend: &BackendInfo,
) -> Provenance {
    let mut p = Provenance::new();
    push(&mut p, "version", env!("CARGO_PKG_VERSION"));
    push_path(&mut p, "scene", scene);
    push(&mut p, "sampler", sampler.kind.name());
    push(&mut p, "samples", sampler.count);
    push(&mut p, "seed", sampler.seed);
    push(&mut p, "rho", estimator.rho);
    push(&mut p, "dmax", estimator.max_distance);
    for (key, value) in estimator.direction_options() {
        push(&mut p, key, value);
    }
    push(&mut p, "backend", backend.name);
    if sampler.kind == SamplerKind::Halton {
        let cp = match sampler.cp {
            CpMode::Point => "point",
            CpMode::Global => "global",
            CpMode::None => "none",
        };
        push(&mut p, "cp", cp);
    }
    if backend.robust {
        push(&mut p, "robust", "true");
    }
    if backend.ignore_backfaces {
        push(&mut p, "ignore_backfaces", "true");
    }
    p
}

/// Appends `key=value`, the value escaped ([`escape`]).
pub fn push(provenance: &mut Provenance, key: &str, value: impl std::fmt::Display) {
    provenance.push((key.to_owned(), escape(value.to_string().as_bytes())));
}

/// Appends `key=path`, the path's bytes escaped ([`escape`]): any path, UTF-8 or not.
pub fn push_path(provenance: &mut Provenance, key: &str, path: &Path) {
    provenance.push((key.to_owned(), escape(path.as_os_str().as_bytes())));
}

/// `bytes` as one line of printable text, the rule every provenance value and shard
/// parameter is written by: a backslash is `\\`, a newline `\n`, a carriage return `\r` and
/// a tab `\t`; any other control character (C0, DEL and C1), the line and paragraph separators
/// (U+2028, U+2029) and the bidirectional-text controls are the bytes of their UTF-8
/// encoding, each `\xNN` (two lower-case hex digits), and so is every byte that is not part
/// of valid UTF-8. Everything else, printable ASCII and printable Unicode, is kept as it is,
/// so an ordinary UTF-8 name reads the same escaped.
pub fn escape(bytes: &[u8]) -> String {
    let mut out = String::with_capacity(bytes.len());
    let hex = |out: &mut String, bytes: &[u8]| {
        for b in bytes {
            out.push_str(&format!("\\x{b:02x}"));
        }
    };
    for chunk in bytes.utf8_chunks() {
        for c in chunk.valid().chars() {
            match c {
                '\\' => out.push_str("\\\\"),
                '\n' => out.push_str("\\n"),
                '\r' => out.push_str("\\r"),
                '\t' => out.push_str("\\t"),
                c if is_unsafe(c) => hex(&mut out, c.encode_utf8(&mut [0; 4]).as_bytes()),
                c => out.push(c),
            }
        }
        hex(&mut out, chunk.invalid());
    }
    out
}

/// Characters [`escape`] writes as bytes: controls, and those that end a line or reorder the
/// text around them in some readers.
fn is_unsafe(c: char) -> bool {
    c.is_control()
        || matches!(
            c,
            '\u{2028}'
                | '\u{2029}'
                | '\u{061c}'
                | '\u{200e}'
                | '\u{200f}'
                | '\u{202a}'..='\u{202e}'
                | '\u{2066}'..='\u{2069}'
        )
}

/// The bytes [`escape`] wrote as `text`, or `None` where `text` is not something it writes
/// (an unknown escape, a character it would have escaped, upper-case hex): decoding is
/// strict, so every escaped text has one meaning.
pub fn unescape(text: &str) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(text.len());
    let mut rest = text.as_bytes();
    while let Some((&b, tail)) = rest.split_first() {
        rest = tail;
        if b != b'\\' {
            out.push(b);
            continue;
        }
        let (&e, tail) = rest.split_first()?;
        rest = tail;
        match e {
            b'\\' => out.push(b'\\'),
            b'n' => out.push(b'\n'),
            b'r' => out.push(b'\r'),
            b't' => out.push(b'\t'),
            b'x' => {
                let digits = rest.get(..2)?;
                rest = &rest[2..];
                let digits = std::str::from_utf8(digits).ok()?;
                out.push(u8::from_str_radix(digits, 16).ok()?);
            }
            _ => return None,
        }
    }
    (escape(&out) == text).then_some(out)
}

/// Whether `text` is what [`escape`] writes for some bytes.
pub fn is_escaped(text: &str) -> bool {
    unescape(text).is_some()
}

/// The path [`push_path`] recorded as `text`, or `None` where `text` is not escaped text.
pub fn unescape_path(text: &str) -> Option<PathBuf> {
    unescape(text).map(|bytes| PathBuf::from(OsStr::from_bytes(&bytes)))
}

/// `text` as an output writes it: itself where it is escaped text (every value [`push`] and
/// [`push_path`] make), else escaped, so a pair a caller built by hand is one line too.
pub(crate) fn written(text: &str) -> Cow<'_, str> {
    if is_escaped(text) {
        Cow::Borrowed(text)
    } else {
        Cow::Owned(escape(text.as_bytes()))
    }
}

/// The pairs as an output writes them ([`written`]).
pub(crate) fn entries(
    provenance: &Provenance,
) -> impl Iterator<Item = (Cow<'_, str>, Cow<'_, str>)> {
    provenance.iter().map(|(k, v)| (written(k), written(v)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_escape_to_one_printable_line_and_back() {
        for (raw, escaped) in [
            (&b"scenes/box.obj"[..], "scenes/box.obj"),
            (b"caf\xc3\xa9 \xe6\x97\xa5.obj", "caf\u{e9} \u{65e5}.obj"),
            (b"x\nseed=99\n.obj", "x\\nseed=99\\n.obj"),
            (b"a\\b\r\t", "a\\\\b\\r\\t"),
            (b"caf\xe9.obj", "caf\\xe9.obj"),
            (b"\x1b[31m\x7f", "\\x1b[31m\\x7f"),
            (
                b"\xc2\x9b\xe2\x80\xa8\xe2\x80\xae",
                "\\xc2\\x9b\\xe2\\x80\\xa8\\xe2\\x80\\xae",
            ),
            (b"\xff\xfe", "\\xff\\xfe"),
        ] {
            assert_eq!(escape(raw), escaped);
            assert_eq!(unescape(escaped).as_deref(), Some(raw));
            assert!(escaped.chars().all(|c| !is_unsafe(c)), "{escaped:?}");
        }
        // Strict: one spelling per name.
        for bad in [
            "a\\", "\\q", "\\x4", "\\x41", "\\xE9", "\\xzz", "a\nb", "\u{1b}", "\u{2028}",
        ] {
            assert_eq!(unescape(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn values_pushed_or_built_by_hand_are_written_escaped_once() {
        let mut p = Provenance::new();
        push(&mut p, "seed", 7);
        push_path(&mut p, "scene", Path::new(OsStr::from_bytes(b"a\\b\n\xff")));
        p.push(("raw".into(), "x\ny".into()));
        let written: Vec<(String, String)> = entries(&p)
            .map(|(k, v)| (k.into_owned(), v.into_owned()))
            .collect();
        assert_eq!(
            written,
            [
                ("seed".into(), "7".into()),
                ("scene".into(), "a\\\\b\\n\\xff".into()),
                ("raw".into(), "x\\ny".into()),
            ]
        );
        let scene = unescape_path(&p[1].1).expect("escaped");
        assert_eq!(scene.as_os_str().as_bytes(), b"a\\b\n\xff");
    }
}
