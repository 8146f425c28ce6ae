//! The points CSV reader: any bytes give rows with finite positions and unit normals, or an
//! error.
#![no_main]

use libfuzzer_sys::fuzz_target;
use obscurance::output::read_points;
use obscurance_fuzz::scratch_file;

fuzz_target!(|data: &[u8]| {
    let path = scratch_file("p.csv", data);
    if let Ok(rows) = read_points(&path) {
        for row in rows {
            assert!(row.p.is_finite());
            assert!(row.n.is_finite());
            assert!((row.n.length() - 1.0).abs() < 1e-3, "{:?}", row.n);
        }
    }
});
