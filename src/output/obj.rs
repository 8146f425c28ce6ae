//! Mesh output as Wavefront OBJ: positions, texture coordinates where the mesh has them, one
//! normal per vertex, and triangles, every list indexed alike (`f a/a/a`), so the file's
//! vertices are the mesh's one for one. The provenance goes in `# obscurance key=value`
//! comments. Numbers are written in shortest round-trip form, so reading the file back gives
//! the same floats.

use std::io::Write;
use std::path::Path;

use glam::Vec3;

use super::atomic::PendingFile;
use super::io::write_error;
use super::provenance::Provenance;
use crate::error::{Error, Result};
use crate::scene::TriangleMesh;

/// Writes `mesh` with one entry of `normals` per vertex to `path` as OBJ (see the module
/// docs). Returns the pending file for the caller to commit.
pub fn write_obj(
    path: &Path,
    mesh: &TriangleMesh,
    normals: &[Vec3],
    provenance: &Provenance,
) -> Result<PendingFile> {
    let nv = mesh.num_vertices();
    if normals.len() != nv {
        return Err(Error::InvalidConfig(format!(
            "{}: {} normals for {nv} vertices",
            path.display(),
            normals.len()
        )));
    }
    PendingFile::write(path, |w| {
        let err = write_error(path);
        for (k, v) in super::provenance::entries(provenance) {
            writeln!(w, "# obscurance {k}={v}").map_err(&err)?;
        }
        for i in 0..nv as u32 {
            let p = mesh.vertex(i);
            writeln!(w, "v {} {} {}", p.x, p.y, p.z).map_err(&err)?;
        }
        let uvs = mesh.uvs();
        for q in uvs.into_iter().flatten() {
            writeln!(w, "vt {} {}", q.x, q.y).map_err(&err)?;
        }
        for n in normals {
            writeln!(w, "vn {} {} {}", n.x, n.y, n.z).map_err(&err)?;
        }
        for tri in mesh.indices() {
            let [a, b, c] = tri.map(|i| i + 1);
            match uvs {
                Some(_) => writeln!(w, "f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}"),
                None => writeln!(w, "f {a}//{a} {b}//{b} {c}//{c}"),
            }
            .map_err(&err)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    #[test]
    fn an_obj_reads_back_as_the_same_mesh() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("t.obj");
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::new(0.1, 0.7, 1e-7)];
        let uv = vec![Vec2::ZERO, Vec2::new(0.3, 0.1), Vec2::new(0.25, 1.0 / 3.0)];
        let mesh = TriangleMesh::new(p, vec![[0, 1, 2]], None).with_uvs(uv);
        let normals = vec![Vec3::Z; 3];
        let prov = vec![("seed".to_owned(), "7".to_owned())];
        write_obj(&path, &mesh, &normals, &prov)
            .expect("write")
            .commit()
            .expect("commit");
        let text = std::fs::read_to_string(&path).expect("read");
        assert!(text.starts_with("# obscurance seed=7\n"), "{text}");
        let back = crate::scene::load_mesh(&path, &Default::default()).expect("load");
        assert_eq!(back.mesh.indices(), mesh.indices());
        assert_eq!(back.mesh.triangle(0), mesh.triangle(0));
        assert_eq!(back.mesh.uvs(), mesh.uvs());
        assert_eq!(back.mesh.vertex_normals(), Some(&normals[..]));
    }
}
