//! The shard file format, its reader and the merge.

use super::*;

fn shard(k: u32, indices: Vec<u32>) -> Shard {
    let values = indices.iter().map(|&i| i as f32 * 0.5).collect();
    Shard {
        shard: k,
        shards: 2,
        items: 4,
        params: vec![
            ("kind".into(), "vertex".into()),
            ("seed".into(), "7".into()),
        ],
        indices,
        values,
    }
}

#[test]
fn merge_needs_every_part_once_with_the_same_parameters() {
    let part = |k, i| (PathBuf::from(format!("p{k}")), shard(k, i));
    let merged = merge(vec![part(1, vec![5, 6]), part(0, vec![0, 2])]).expect("merges");
    assert_eq!(merged.indices, vec![0, 2, 5, 6]);
    let err = merge(vec![part(0, vec![0, 2])]).unwrap_err().to_string();
    assert_eq!(err, "shard 1 of 2 is missing");
    let err = merge(vec![part(0, vec![0, 2]), part(0, vec![0, 2])]).unwrap_err();
    assert!(err.to_string().contains("given twice"), "{err}");
    let mut other = part(1, vec![5, 6]);
    other.1.params[1].1 = "8".into();
    let err = merge(vec![part(0, vec![0, 2]), other])
        .unwrap_err()
        .to_string();
    assert_eq!(err, "p1: seed differs from p0's (8 vs 7)");
    // A parameter only one part has is named, whichever part has it.
    let mut robust = part(1, vec![5, 6]);
    robust.1.params.push(("robust".into(), "true".into()));
    let err = merge(vec![part(0, vec![0, 2]), robust.clone()])
        .unwrap_err()
        .to_string();
    assert_eq!(err, "p1: robust differs from p0's (true vs not set)");
    let mut fast = part(0, vec![0, 2]);
    fast.1.params.insert(1, ("robust".into(), "true".into()));
    robust.1.params.remove(2);
    let err = merge(vec![fast, robust]).unwrap_err().to_string();
    assert_eq!(err, "p1: robust differs from p0's (not set vs true)");
}

#[test]
fn shard_specs_parse_k_of_n() {
    assert_eq!("2/5".parse(), Ok(ShardSpec { k: 2, n: 5 }));
    assert_eq!(" 0 / 1 ".parse(), Ok(ShardSpec { k: 0, n: 1 }));
    for bad in ["3/3", "0/0", "1", "1/2/3", "-1/2", "a/2", ""] {
        let err = bad.parse::<ShardSpec>().unwrap_err();
        assert_eq!(
            err,
            format!("`{bad}` is not K/N with 0 <= K < N (e.g. 0/4)")
        );
    }
}

/// `header` and `pairs` framed as a shard file, with its checksum.
fn file(header: &str, pairs: &[u8]) -> Vec<u8> {
    let mut bytes = format!("{MAGIC}{header}\n").into_bytes();
    bytes.extend_from_slice(pairs);
    let mut hash = Fnv64::default();
    hash.update(&bytes);
    bytes.extend_from_slice(&hash.finish().to_le_bytes());
    bytes
}

/// Headers with a correct checksum that the reader took: a line with an empty key, read
/// but refused by the writer (found by `fuzz/`, target `shard`); part numbers past u32,
/// read truncated; a count whose bytes overflow, a panic with overflow checks and else a
/// shard of no pairs.
#[test]
fn headers_the_writer_would_refuse_or_that_overflow_are_refused() {
    let pair = [2, 0, 0, 0, 0, 0, 0x80, 0x3f];
    let good = file("shard=1\nshards=2\nitems=4\ncount=1\nbake=vertex\n", &pair);
    assert!(Shard::from_bytes(&good).is_ok());
    for (header, pairs) in [
        ("shard=1\nshards=2\nitems=4\ncount=1\n=0.4nt\n", &pair[..]),
        ("shard=1\nshards=4294967298\nitems=4\ncount=1\n", &pair[..]),
        ("shard=4294967296\nshards=2\nitems=4\ncount=1\n", &pair[..]),
        (
            "shard=0\nshards=1\nitems=4\ncount=2305843009213693952\n",
            &[][..],
        ),
    ] {
        let err = Shard::from_bytes(&file(header, pairs)).unwrap_err();
        assert!(err.contains("truncated or corrupt"), "{header:?}: {err}");
    }
}

/// A path of any bytes (a newline, a `\r` at the end, which `lines()` would drop, found by
/// `fuzz/`, target `shard`; not UTF-8) is stored escaped and reads back exactly; an ordinary
/// UTF-8 one is stored as it is. Raw control characters and keys outside the key alphabet are
/// refused by the writer and the reader alike.
#[test]
fn any_path_round_trips_escaped() {
    use std::os::unix::ffi::OsStrExt;
    for raw in [
        &b"ship.obj\r"[..],
        b"x\nseed=99\n.obj",
        b"caf\xe9.obj",
        b"a\\b.obj",
    ] {
        let mut s = shard(0, vec![0, 1]);
        let scene = std::ffi::OsStr::from_bytes(raw);
        crate::output::push_path(&mut s.params, "scene", Path::new(scene));
        let bytes = s.to_bytes().expect("storable");
        // The magic, 4 counts, 3 parameters and the empty line: one line each.
        let end = bytes.windows(2).position(|w| w == b"\n\n").expect("header") + 2;
        let lines = bytes[..end].iter().filter(|&&b| b == b'\n').count();
        assert_eq!(lines, 9, "{raw:?}");
        let back = Shard::from_bytes(&bytes).expect("reads");
        assert_eq!(back.params, s.params);
        let path = crate::output::unescape_path(back.param("scene").expect("scene"));
        assert_eq!(path.expect("escaped").as_os_str().as_bytes(), raw);
    }
    let mut plain = shard(0, vec![0, 1]);
    plain.params.push(("scene".into(), "scènes/box.obj".into()));
    let bytes = plain.to_bytes().expect("storable");
    let line = "\nscene=scènes/box.obj\n".as_bytes();
    assert!(bytes.windows(line.len()).any(|w| w == line));
    for (k, v) in [
        ("scene", "ship.obj\r"),
        ("scene", "a\\q"),
        ("a=b", "1"),
        ("a\nb", "1"),
    ] {
        let mut s = shard(0, vec![0, 1]);
        s.params.push((k.into(), v.into()));
        assert!(s.to_bytes().is_err(), "{k:?}={v:?}");
        // A reader sees `a=b=1` as key `a`, value `b=1`: the writer's refusal is what counts.
        if k != "a=b" {
            let header = format!("shard=0\nshards=1\nitems=2\ncount=0\n{k}={v}\n");
            assert!(
                Shard::from_bytes(&file(&header, &[])).is_err(),
                "{k:?}={v:?}"
            );
        }
    }
}

/// A merge sizes nothing by the header's numbers: a lone part of 2^32 - 1 shards of
/// 2^64 - 1 items is a missing part, not a table of 2^32 slots or a vector of 2^64 items;
/// a part numbered past its split (only a `Shard` built in code can be) is refused, not an
/// index out of bounds.
#[test]
fn merge_allocates_by_what_the_parts_hold() {
    let err = merge(vec![(PathBuf::from("p0"), shard(5, vec![0]))]).unwrap_err();
    assert_eq!(err.to_string(), "p0: part 5 of a split into 2 shards");
    let mut lone = shard(0, vec![0]);
    (lone.shards, lone.items) = (u32::MAX, u64::MAX);
    let err = merge(vec![(PathBuf::from("p0"), lone.clone())]).unwrap_err();
    assert_eq!(err.to_string(), "shard 1 of 4294967295 is missing");
    (lone.shards, lone.shard) = (1, 0);
    let err = merge(vec![(PathBuf::from("p0"), lone)]).unwrap_err();
    assert_eq!(
        err.to_string(),
        "the shards hold 1 items, the bake has 18446744073709551615"
    );
}

use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// `K/N` prints and parses back exactly when `K < N`.
    #[test]
    fn shard_specs_round_trip(k: u32, n: u32) {
        let spec = ShardSpec::new(k, n);
        prop_assert_eq!(spec.is_some(), k < n);
        prop_assert_eq!(format!("{k}/{n}").parse::<ShardSpec>().ok(), spec);
        if let Some(spec) = spec {
            prop_assert_eq!(spec.to_string().parse(), Ok(spec));
        }
    }

    /// Any parameters (values of any bytes, escaped), indices and values (NaNs included,
    /// compared by bits) survive
    /// writing and reading; a truncated file is refused, and so is one with any bit
    /// flipped: FNV-1a maps a change of one byte to a different hash.
    #[test]
    fn shard_files_round_trip_and_refuse_a_flipped_bit(
        (shards, shard) in (1u32..64).prop_flat_map(|n| (Just(n), 0..n)),
        items: u64,
        params in prop::collection::vec(("[a-z_]{1,8}", prop::collection::vec(any::<u8>(), 0..10)), 0..6),
        pairs in prop::collection::vec((any::<u32>(), any::<u32>()), 0..40),
        flip: (prop::sample::Index, u8),
    ) {
        let s = Shard {
            shard,
            shards,
            items,
            params: params.iter().map(|(k, v)| (k.clone(), crate::output::escape(v))).collect(),
            indices: pairs.iter().map(|p| p.0).collect(),
            values: pairs.iter().map(|p| f32::from_bits(p.1)).collect(),
        };
        let mut bytes = s.to_bytes().expect("storable");
        let back = Shard::from_bytes(&bytes).expect("reads back");
        prop_assert_eq!((back.shard, back.shards, back.items), (shard, shards, items));
        prop_assert_eq!(&back.params, &s.params);
        prop_assert_eq!(&back.indices, &s.indices);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        prop_assert_eq!(bits(&back.values), bits(&s.values));
        prop_assert!(Shard::from_bytes(&bytes[..bytes.len() - 1]).is_err());
        let at = flip.0.index(bytes.len());
        bytes[at] ^= 1 << (flip.1 % 8);
        prop_assert!(Shard::from_bytes(&bytes).is_err(), "byte {} flipped", at);
    }
}
