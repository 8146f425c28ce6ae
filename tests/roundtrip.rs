//! Round trips of the text and binary formats the crate writes and reads, on generated inputs:
//! the points CSV (read, written, and the written file parsed back), the per-vertex PLY and
//! CSV parsed back by an independent reader. (The shard file's round trip is a property test
//! beside its code, `jobs::bake::shard`.)

use std::path::Path;

use glam::Vec3;
use obscurance::output::{
    PLY_COLOUR_COMMENT, PointRow, Provenance, read_points, to_srgb_u8, write_ply, write_points,
    write_vertex_csv,
};
use obscurance::scene::TriangleMesh;
use proptest::prelude::*;

/// A finite f32 of any magnitude (subnormals and negative zero included).
fn finite() -> impl Strategy<Value = f32> {
    any::<u32>()
        .prop_map(f32::from_bits)
        .prop_filter("finite", |x| x.is_finite())
}

/// A mesh coordinate: mostly of modest size (so that most triangles are not degenerate),
/// sometimes any finite f32.
fn coordinate() -> impl Strategy<Value = f32> {
    prop_oneof![3 => -100f32..100.0, 1 => finite()]
}

/// A normal the reader accepts: finite, with a finite non-zero length.
fn normal() -> impl Strategy<Value = [f32; 3]> {
    [-1e3f32..1e3, -1e3f32..1e3, -1e3f32..1e3]
        .prop_filter("non-zero", |n| Vec3::from(*n).length() > 1e-3)
}

fn bits(v: Vec3) -> [u32; 3] {
    v.to_array().map(f32::to_bits)
}

fn f32_le(b: &[u8]) -> f32 {
    f32::from_le_bytes([b[0], b[1], b[2], b[3]])
}

/// Splits a PLY at `end_header\n`: the header's lines and the binary body.
fn ply_parts(bytes: &[u8]) -> (Vec<String>, &[u8]) {
    let end = b"end_header\n";
    let at = bytes
        .windows(end.len())
        .position(|w| w == end)
        .expect("end_header")
        + end.len();
    let header = std::str::from_utf8(&bytes[..at]).expect("ascii header");
    (header.lines().map(str::to_owned).collect(), &bytes[at..])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Rows written as `x,y,z,nx,ny,nz` in shortest round-trip form read back bit for bit,
    /// with the normal normalised; `write_points` echoes the fields and writes each value so
    /// that it parses back to the same bits.
    #[test]
    fn points_csv_reads_what_it_writes(
        rows in prop::collection::vec(([finite(), finite(), finite()], normal(), 0f32..=1.0), 1..20),
        header: bool,
    ) {
        let dir = tempfile::tempdir().expect("tempdir");
        let input = dir.path().join("in.csv");
        let mut text = if header { "x,y,z,nx,ny,nz\n".to_owned() } else { String::new() };
        for (p, n, _) in &rows {
            text.push_str(&format!("{},{},{},{},{},{}\n", p[0], p[1], p[2], n[0], n[1], n[2]));
        }
        std::fs::write(&input, &text).expect("write");
        let read: Vec<PointRow> = read_points(&input).expect("reads");
        prop_assert_eq!(read.len(), rows.len());
        for (row, (p, n, _)) in read.iter().zip(&rows) {
            prop_assert_eq!(bits(row.p), bits(Vec3::from(*p)));
            let n = Vec3::from(*n);
            prop_assert!((row.n - n / n.length()).length() < 1e-6, "{:?} vs {:?}", row.n, n);
        }

        let output = dir.path().join("out.csv");
        let values: Vec<f32> = rows.iter().map(|r| r.2).collect();
        write_points(&output, &read, &values).expect("writes");
        let written = std::fs::read_to_string(&output).expect("read");
        let mut lines = written.lines();
        prop_assert_eq!(lines.next(), Some("x,y,z,nx,ny,nz,obscurance"));
        for ((line, row), v) in lines.by_ref().zip(&read).zip(&values) {
            let (fields, value) = line.rsplit_once(',').expect("7 fields");
            prop_assert_eq!(fields, row.fields.join(","));
            prop_assert_eq!(value.parse::<f32>().map(f32::to_bits), Ok(v.to_bits()));
        }
        prop_assert_eq!(written.lines().count(), rows.len() + 1);
    }

    /// A per-vertex PLY parsed by an independent reader: the header's counts and properties,
    /// every vertex's position, normal and value bit for bit with its grey colour, every face,
    /// the provenance comments (one line each), and nothing after the last face. The CSV beside it holds the
    /// same numbers.
    #[test]
    fn per_vertex_ply_and_csv_parse_back(
        corners in prop::collection::vec([coordinate(), coordinate(), coordinate()], 3..24),
        picks in prop::collection::vec(any::<[prop::sample::Index; 3]>(), 1..24),
        values_seed in prop::collection::vec(0f32..=1.0, 24),
        provenance in prop::collection::vec(("[a-z_]{1,8}", prop::collection::vec(any::<u8>(), 0..12)), 0..4),
    ) {
        let nv = corners.len();
        let positions: Vec<Vec3> = corners.iter().map(|c| Vec3::from(*c)).collect();
        let triangles: Vec<[u32; 3]> =
            picks.iter().map(|t| t.map(|i| i.index(nv) as u32)).collect();
        let mesh = TriangleMesh::new(positions.clone(), triangles, None);
        let normals: Vec<Vec3> = (0..nv).map(|i| Vec3::new(i as f32, -1.0, 0.5)).collect();
        let values = &values_seed[..nv];
        // Values of any bytes, escaped as every job's are.
        let provenance: Provenance = provenance
            .iter()
            .map(|(k, v)| (k.clone(), obscurance::output::escape(v)))
            .collect();
        let dir = tempfile::tempdir().expect("tempdir");
        let ply = dir.path().join("m.ply");
        write_ply(&ply, &mesh, &normals, values, &provenance)
            .expect("writes")
            .commit()
            .expect("commits");
        let bytes = std::fs::read(&ply).expect("read");
        let (header, body) = ply_parts(&bytes);
        prop_assert_eq!(&header[..2], &["ply".to_owned(), "format binary_little_endian 1.0".to_owned()]);
        let comments: Vec<&String> = header.iter().filter(|l| l.starts_with("comment obscurance ")).collect();
        prop_assert_eq!(&header[2], PLY_COLOUR_COMMENT);
        prop_assert_eq!(comments.len(), provenance.len());
        for (line, (k, v)) in comments.iter().zip(&provenance) {
            prop_assert_eq!(line.as_str(), format!("comment obscurance {k}={v}"));
        }
        let count = |element: &str| {
            header
                .iter()
                .find_map(|l| l.strip_prefix(&format!("element {element} ")))
                .and_then(|n| n.parse::<usize>().ok())
        };
        let nf = mesh.num_triangles();
        prop_assert_eq!((count("vertex"), count("face")), (Some(nv), Some(nf)));
        prop_assert_eq!(body.len(), nv * 31 + nf * 13);
        for (i, record) in body[..nv * 31].chunks_exact(31).enumerate() {
            let f = |k: usize| f32_le(&record[4 * k..]);
            prop_assert_eq!(bits(Vec3::new(f(0), f(1), f(2))), bits(positions[i]));
            prop_assert_eq!(bits(Vec3::new(f(3), f(4), f(5))), bits(normals[i]));
            prop_assert_eq!(f(6).to_bits(), values[i].to_bits());
            let grey = to_srgb_u8(values[i]);
            prop_assert_eq!(&record[28..], &[grey, grey, grey]);
        }
        for (face, want) in body[nv * 31..].chunks_exact(13).zip(mesh.indices()) {
            prop_assert_eq!(face[0], 3);
            let index = |k: usize| u32::from_le_bytes(face[1 + 4 * k..5 + 4 * k].try_into().expect("4"));
            prop_assert_eq!([index(0), index(1), index(2)], *want);
        }

        let csv = dir.path().join("m.csv");
        write_vertex_csv(&csv, &mesh, &normals, values)
            .expect("writes")
            .commit()
            .expect("commits");
        check_vertex_csv(&csv, &positions, &normals, values)?;
    }
}

/// The per-vertex CSV: a header, then `vertex,x,y,z,nx,ny,nz,obscurance` per vertex, each
/// number parsing back to the bits written.
fn check_vertex_csv(
    path: &Path,
    positions: &[Vec3],
    normals: &[Vec3],
    values: &[f32],
) -> Result<(), TestCaseError> {
    let text = std::fs::read_to_string(path).expect("read");
    let mut lines = text.lines();
    prop_assert_eq!(lines.next(), Some("vertex,x,y,z,nx,ny,nz,obscurance"));
    let mut rows = 0;
    for (i, line) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        prop_assert_eq!(fields.len(), 8);
        prop_assert_eq!(fields[0].parse::<usize>(), Ok(i));
        let f = |k: usize| fields[k].parse::<f32>().expect("a number");
        prop_assert_eq!(bits(Vec3::new(f(1), f(2), f(3))), bits(positions[i]));
        prop_assert_eq!(bits(Vec3::new(f(4), f(5), f(6))), bits(normals[i]));
        prop_assert_eq!(f(7).to_bits(), values[i].to_bits());
        rows += 1;
    }
    prop_assert_eq!(rows, positions.len());
    Ok(())
}
