//! Writing results: EXR and PNG images, PLY, OBJ and glTF (GLB) meshes, CSV tables, always through a temporary
//! file renamed into place, so a failed or interrupted write never leaves a partial output.
//! An [`OutputSet`] writes several files as one: every temporary first, then every rename.
//! [`PathCheck`] refuses, before a job computes anything, outputs that cannot be written or
//! that are the job's inputs; [`atomic`] and [`paths`] give the rules for symlinks, devices
//! and FIFOs.

pub mod atomic;
mod csv;
mod exr;
mod glb;
mod gltf;
mod gltf_bake;
mod gltf_keep;
mod io;
mod obj;
pub mod paths;
mod ply;
mod png;
mod provenance;

pub use self::atomic::{OutputSet, PendingFile, TEMP_PREFIX, remove_temporaries, write_atomically};
pub use self::csv::{
    PointRow, parse_points, point_lines, read_points, write_points, write_points_with,
};
pub use self::exr::{
    MapPreview, write_exr, write_exr_adaptive, write_exr_rgba, write_map_preview, write_png_preview,
};
pub use self::gltf::{GltfBake, gltf_replaced, write_gltf};
pub(crate) use self::io::write_error;
pub use self::obj::write_obj;
pub(crate) use self::paths::is_glb;
pub use self::paths::{PathCheck, check_folder};
pub use self::ply::{
    PLY_COLOUR_COMMENT, to_srgb_u8, write_ply, write_ply_with, write_vertex_csv,
    write_vertex_csv_with,
};
pub use self::png::{PngColor, to_u8, to_u16_be, write_png};
pub use self::provenance::{
    Provenance, escape, is_escaped, provenance, push, push_path, unescape, unescape_path,
};

#[cfg(test)]
mod tests {
    use std::io::Write;

    use super::*;
    use crate::error::Error;

    #[test]
    fn failed_writes_leave_nothing_and_commits_replace() {
        let dir = tempfile::tempdir().expect("tempdir");
        let dest = dir.path().join("out.txt");
        std::fs::write(&dest, "old").expect("write");
        let err = write_atomically(&dest, |w| {
            w.write_all(b"partial").map_err(write_error(&dest))?;
            Err(Error::InvalidConfig("boom".into()))
        });
        assert!(err.is_err());
        assert_eq!(std::fs::read_to_string(&dest).expect("read"), "old");
        assert_eq!(std::fs::read_dir(dir.path()).expect("ls").count(), 1);
        write_atomically(&dest, |w| w.write_all(b"new").map_err(write_error(&dest))).expect("ok");
        assert_eq!(std::fs::read_to_string(&dest).expect("read"), "new");
        assert!(write_atomically(&dir.path().join("no/such/dir.txt"), |_| Ok(())).is_err());
    }
}
