//! The study's reference cache: any file under a key's name is a hit with a film of the
//! stored size, a miss, or damage; never a panic or an allocation beyond the file's size.
//! Mode byte 1: the rest gets the magic line and its checksum; 2: also the key's text, so the
//! fuzzer reaches the size and pixel parser behind them.
#![no_main]

use libfuzzer_sys::fuzz_target;
use obscurance::hash::fnv1a64;
use obscurance::jobs::study::reference::{Cached, ReferenceKey, load};
use obscurance_fuzz::{mode, scratch_dir};

/// The magic line of the current format.
const MAGIC: &[u8] = b"obscurance-reference-v2\n";

fuzz_target!(|data: &[u8]| {
    let key = ReferenceKey::default().with("scene", "box").with("seed", 7);
    let (m, rest) = mode(data);
    let bytes = match m % 3 {
        0 => rest.to_vec(),
        framed => {
            let mut b = MAGIC.to_vec();
            if framed == 2 {
                b.extend_from_slice(key.text().as_bytes());
                b.push(0);
            }
            b.extend_from_slice(rest);
            let sum = fnv1a64(&b);
            b.extend_from_slice(&sum.to_le_bytes());
            b
        }
    };
    std::fs::write(key.path_in(scratch_dir()), &bytes).expect("scratch file");
    if let Cached::Hit(film) = load(scratch_dir(), &key) {
        let n = film.width as usize * film.height as usize;
        assert_eq!((film.y.len(), film.a.len()), (n, n));
        assert!(8 * n <= bytes.len());
    }
});
