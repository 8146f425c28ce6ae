//! Shard files: any bytes give a shard that writes and reads back unchanged and merges (as
//! the only part, or twice) without a panic or an allocation beyond its size, or an error.
//! Mode byte odd: the rest gets its correct checksum appended, so the fuzzer reaches the
//! header parser and the merge behind it.
#![no_main]

use std::path::PathBuf;

use libfuzzer_sys::fuzz_target;
use obscurance::hash::fnv1a64;
use obscurance::jobs::bake::shard::{Shard, merge};
use obscurance_fuzz::{mode, scratch_file};

fuzz_target!(|data: &[u8]| {
    let (m, rest) = mode(data);
    let mut bytes = rest.to_vec();
    if m & 1 == 1 {
        bytes.extend_from_slice(&fnv1a64(rest).to_le_bytes());
    }
    let path = scratch_file("x.shard-0-of-1", &bytes);
    let Ok(shard) = Shard::read(&path) else {
        return;
    };
    assert!(shard.shard < shard.shards);
    assert_eq!(shard.indices.len(), shard.values.len());
    let again = scratch_file(
        "y.shard-0-of-1",
        &shard.to_bytes().expect("read, so storable"),
    );
    let back = Shard::read(&again).expect("written, so readable");
    assert_eq!(
        (
            back.shard,
            back.shards,
            back.items,
            &back.params,
            &back.indices
        ),
        (
            shard.shard,
            shard.shards,
            shard.items,
            &shard.params,
            &shard.indices
        )
    );
    let bits = |s: &Shard| s.values.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&back), bits(&shard));
    if let Ok(merged) = merge(vec![(path.clone(), shard.clone())]) {
        assert_eq!(merged.indices.len() as u64, merged.items);
    }
    let _ = merge(vec![(path, shard.clone()), (PathBuf::from("twice"), shard)]);
});
