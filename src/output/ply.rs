//! Per-vertex outputs: a binary PLY (positions, normals, float `obscurance`, 8-bit grey vertex
//! colours, texture coordinates where the mesh has them, faces) that MeshLab and Blender open,
//! and a CSV of the same values.
//!
//! The colours are the obscurance **sRGB-encoded**, as 8-bit vertex colours are displayed:
//! MeshLab shows the bytes as they are and Blender's importer decodes them from sRGB to linear,
//! so both show the computed value (a linear byte would look darker). The float `obscurance`
//! is the value itself. The header says so in a comment.

use std::io::Write;
use std::path::Path;

use glam::Vec3;

use super::atomic::PendingFile;
use super::io::write_error;
use super::provenance::Provenance;
use crate::error::{Error, Result};
use crate::film::AdaptiveMaps;
use crate::scene::TriangleMesh;

/// The header comment that says what the colours hold.
pub const PLY_COLOUR_COMMENT: &str = "comment colours: red green blue are the obscurance sRGB-encoded for display; the float obscurance is the linear value";

/// A linear value in [0, 1] sRGB-encoded to 8 bits, rounded; values outside are clamped.
pub fn to_srgb_u8(v: f32) -> u8 {
    let v = v.clamp(0.0, 1.0);
    let e = if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (e * 255.0 + 0.5).clamp(0.0, 255.0) as u8
}

/// Writes `mesh` with one `normals` entry and one `values` entry per vertex to `path` as a
/// binary little-endian PLY: vertex properties `x y z nx ny nz obscurance` (float), `red green
/// blue` (uchar, the value sRGB-encoded as grey: [`to_srgb_u8`]) and, where the mesh has UVs,
/// `s t` (float, OBJ's convention: v up, as Blender's importer reads them); faces as
/// `vertex_indices` lists; [`PLY_COLOUR_COMMENT`] and the provenance as
/// `comment obscurance key=value` lines. Returns the pending file for the caller to commit.
pub fn write_ply(
    path: &Path,
    mesh: &TriangleMesh,
    normals: &[Vec3],
    values: &[f32],
    provenance: &Provenance,
) -> Result<PendingFile> {
    write_ply_with(path, mesh, normals, (values, None), provenance)
}

/// [`write_ply`], with the properties `uint samples` and `float half_width` last in each
/// vertex where the bake was adaptive (`adaptive`, one entry per vertex).
pub fn write_ply_with(
    path: &Path,
    mesh: &TriangleMesh,
    normals: &[Vec3],
    (values, adaptive): (&[f32], Option<&AdaptiveMaps>),
    provenance: &Provenance,
) -> Result<PendingFile> {
    let nv = mesh.num_vertices();
    let maps_len = adaptive.map_or(nv, |m| m.samples.len().min(m.half_width.len()));
    if normals.len() != nv || values.len() != nv || maps_len != nv {
        return Err(Error::InvalidConfig(format!(
            "{}: {} normals and {} values for {nv} vertices",
            path.display(),
            normals.len(),
            values.len()
        )));
    }
    let mut header = String::from("ply\nformat binary_little_endian 1.0\n");
    header.push_str(PLY_COLOUR_COMMENT);
    header.push('\n');
    for (k, v) in super::provenance::entries(provenance) {
        header.push_str(&format!("comment obscurance {k}={v}\n"));
    }
    header.push_str(&format!("element vertex {nv}\n"));
    for p in ["x", "y", "z", "nx", "ny", "nz", "obscurance"] {
        header.push_str(&format!("property float {p}\n"));
    }
    // A transfer bake's misses (NaN) are written as value 0 with colour alpha 0.
    let missed = values.iter().any(|v| v.is_nan());
    for p in ["red", "green", "blue"] {
        header.push_str(&format!("property uchar {p}\n"));
    }
    if missed {
        header.push_str("property uchar alpha\n");
    }
    let uvs = mesh.uvs();
    if uvs.is_some() {
        header.push_str("property float s\nproperty float t\n");
    }
    if adaptive.is_some() {
        header.push_str("property uint samples\nproperty float half_width\n");
    }
    header.push_str(&format!(
        "element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        mesh.num_triangles()
    ));
    PendingFile::write(path, |w| {
        let err = write_error(path);
        w.write_all(header.as_bytes()).map_err(&err)?;
        let mut record = Vec::with_capacity(39);
        for (i, (n, &v)) in normals.iter().zip(values).enumerate() {
            record.clear();
            let p = mesh.vertex(i as u32);
            let hit = !v.is_nan();
            let v = if hit { v } else { 0.0 };
            for f in [p.x, p.y, p.z, n.x, n.y, n.z, v] {
                record.extend_from_slice(&f.to_le_bytes());
            }
            let grey = to_srgb_u8(v);
            record.extend_from_slice(&[grey, grey, grey]);
            if missed {
                record.push(if hit { 255 } else { 0 });
            }
            if let Some(uv) = uvs.map(|t| t[i]) {
                record.extend_from_slice(&uv.x.to_le_bytes());
                record.extend_from_slice(&uv.y.to_le_bytes());
            }
            if let Some(m) = adaptive {
                record.extend_from_slice(&m.samples[i].to_le_bytes());
                record.extend_from_slice(&m.half_width[i].to_le_bytes());
            }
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
    write_vertex_csv_with(path, mesh, normals, (values, None))
}

/// [`write_vertex_csv`], with the columns `samples` and `half_width` after `obscurance` where
/// the bake was adaptive (`adaptive`, one entry per vertex).
pub fn write_vertex_csv_with(
    path: &Path,
    mesh: &TriangleMesh,
    normals: &[Vec3],
    (values, adaptive): (&[f32], Option<&AdaptiveMaps>),
) -> Result<PendingFile> {
    PendingFile::write(path, |w| {
        let err = write_error(path);
        let extra = if adaptive.is_some() {
            ",samples,half_width"
        } else {
            ""
        };
        writeln!(w, "vertex,x,y,z,nx,ny,nz,obscurance{extra}").map_err(&err)?;
        for (i, (n, v)) in normals.iter().zip(values).enumerate() {
            let p = mesh.vertex(i as u32);
            write!(w, "{i},{},{},{},{},{},{},{v}", p.x, p.y, p.z, n.x, n.y, n.z).map_err(&err)?;
            match adaptive {
                Some(m) => writeln!(w, ",{},{}", m.samples[i], m.half_width[i]),
                None => writeln!(w),
            }
            .map_err(&err)?;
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
        assert_eq!(&v1[28..], &[188, 188, 188]);
        assert!(header.starts_with(&format!(
            "ply\nformat binary_little_endian 1.0\n{PLY_COLOUR_COMMENT}\n"
        )));
    }

    #[test]
    fn srgb_bytes_follow_the_standard_curve() {
        assert_eq!(
            [0.0, 0.0031308, 0.5, 1.0, 2.0].map(to_srgb_u8),
            [0, 10, 188, 255, 255]
        );
        assert_eq!(to_srgb_u8(0.2158605), 128);
    }

    #[test]
    fn uvs_follow_the_colours() {
        let mesh =
            TriangleMesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]], None).with_uvs(
                vec![glam::Vec2::ZERO, glam::Vec2::X, glam::Vec2::new(0.25, 0.75)],
            );
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("t.ply");
        write_ply(&path, &mesh, &[Vec3::Z; 3], &[0.0; 3], &Vec::new())
            .expect("writes")
            .commit()
            .expect("commits");
        let bytes = std::fs::read(&path).expect("read");
        let text = String::from_utf8_lossy(&bytes);
        assert!(
            text.contains("property uchar blue\nproperty float s\nproperty float t\nelement face")
        );
        let at = text.find("end_header\n").expect("header") + 11;
        let v2 = &bytes[at + 2 * 39..at + 3 * 39];
        assert_eq!(f32::from_le_bytes([v2[31], v2[32], v2[33], v2[34]]), 0.25);
        assert_eq!(f32::from_le_bytes([v2[35], v2[36], v2[37], v2[38]]), 0.75);
    }
}
