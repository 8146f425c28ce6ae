//! Per-vertex outputs: a binary PLY (positions, normals, float `obscurance`, 8-bit grey vertex
//! colours, faces) that MeshLab and Blender open, and a CSV of the same values.

use std::io::Write;
use std::path::Path;

use glam::Vec3;

use super::png::to_u8;
use super::{PendingFile, Provenance, write_error};
use crate::error::{Error, Result};
use crate::scene::TriangleMesh;

/// Writes `mesh` with one `normals` entry and one `values` entry per vertex to `path` as a
/// binary little-endian PLY: vertex properties `x y z nx ny nz obscurance` (float) and
/// `red green blue` (uchar, the value mapped linearly to 0..255 as grey), faces as
/// `vertex_indices` lists, and the provenance as `comment obscurance key=value` lines. Returns
/// the pending file for the caller to commit.
pub fn write_ply(
    path: &Path,
    mesh: &TriangleMesh,
    normals: &[Vec3],
    values: &[f32],
    provenance: &Provenance,
) -> Result<PendingFile> {
    let nv = mesh.num_vertices();
    if normals.len() != nv || values.len() != nv {
        return Err(Error::InvalidConfig(format!(
            "{}: {} normals and {} values for {nv} vertices",
            path.display(),
            normals.len(),
            values.len()
        )));
    }
    let mut header = String::from("ply\nformat binary_little_endian 1.0\n");
    for (k, v) in provenance {
        header.push_str(&format!(
            "comment obscurance {k}={}\n",
            v.replace('\n', " ")
        ));
    }
    header.push_str(&format!("element vertex {nv}\n"));
    for p in ["x", "y", "z", "nx", "ny", "nz", "obscurance"] {
        header.push_str(&format!("property float {p}\n"));
    }
    for p in ["red", "green", "blue"] {
        header.push_str(&format!("property uchar {p}\n"));
    }
    header.push_str(&format!(
        "element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        mesh.num_triangles()
    ));
    PendingFile::write(path, |w| {
        let err = write_error(path);
        w.write_all(header.as_bytes()).map_err(&err)?;
        let mut record = Vec::with_capacity(31);
        for (i, (n, &v)) in normals.iter().zip(values).enumerate() {
            record.clear();
            let p = mesh.vertex(i as u32);
            for f in [p.x, p.y, p.z, n.x, n.y, n.z, v] {
                record.extend_from_slice(&f.to_le_bytes());
            }
            let grey = to_u8(v);
            record.extend_from_slice(&[grey, grey, grey]);
            w.write_all(&record).map_err(&err)?;
        }
        for tri in mesh.indices() {
            record.clear();
            record.push(3);
            for &i in tri {
                record.extend_from_slice(&i.to_le_bytes());
            }
            w.write_all(&record).map_err(&err)?;
        }
        Ok(())
    })
}

/// Writes one row per vertex, `vertex,x,y,z,nx,ny,nz,obscurance` after a header row, numbers
/// in shortest round-trip form.
pub fn write_vertex_csv(
    path: &Path,
    mesh: &TriangleMesh,
    normals: &[Vec3],
    values: &[f32],
) -> Result<PendingFile> {
    PendingFile::write(path, |w| {
        let err = write_error(path);
        writeln!(w, "vertex,x,y,z,nx,ny,nz,obscurance").map_err(&err)?;
        for (i, (n, v)) in normals.iter().zip(values).enumerate() {
            let p = mesh.vertex(i as u32);
            writeln!(w, "{i},{},{},{},{},{},{},{v}", p.x, p.y, p.z, n.x, n.y, n.z).map_err(&err)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ply_layout_matches_its_header() {
        let mesh = TriangleMesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]], None);
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("t.ply");
        let prov = vec![("seed".to_owned(), "3".to_owned())];
        write_ply(&path, &mesh, &[Vec3::Z; 3], &[0.0, 0.5, 1.0], &prov)
            .expect("writes")
            .commit()
            .expect("commits");
        let bytes = std::fs::read(&path).expect("read");
        let end = b"end_header\n";
        let at = bytes
            .windows(end.len())
            .position(|w| w == end)
            .expect("header")
            + end.len();
        let header = std::str::from_utf8(&bytes[..at]).expect("ascii");
        assert!(header.contains("comment obscurance seed=3\nelement vertex 3\n"));
        assert_eq!(bytes.len() - at, 3 * 31 + 13);
        let v1 = &bytes[at + 31..at + 62];
        assert_eq!(f32::from_le_bytes([v1[24], v1[25], v1[26], v1[27]]), 0.5);
        assert_eq!(&v1[28..], &[128, 128, 128]);
    }
}
