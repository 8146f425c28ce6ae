//! `obscurance bake`'s options for what is traced besides the baked mesh: transfer bakes
//! (`--from`, `--cage`), occluders and self-occlusion by object.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use clap::{Args, ValueEnum};

use obscurance::jobs::bake::transfer::DEFAULT_RAY_FRACTION;
use obscurance::jobs::bake::{BakeGeometry, GeometrySource, SelfOcclusion, Transfer};
use obscurance::scene::{LoadOptions, TriangleMesh, load_mesh};

/// `--self-occlusion` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SelfOcclusionKind {
    /// Every triangle of the mesh occludes every point.
    All,
    /// Each object (OBJ `o`/`g`, glTF node; PLY and STL are one) occludes only itself.
    Object,
}

/// Transfer and occlusion options of `bake`.
#[derive(Debug, Args)]
pub struct GeometryArgs {
    /// Transfer bake: bake the obscurance of this high-poly mesh's surface (any supported
    /// format; repeat for several, traced as one) onto the mesh's vertices or lightmap. Each
    /// point is projected by a ray from the point pushed out along its normal by
    /// --extrusion, back along the normal, up to --max-ray-distance past the surface (or from
    /// --cage); the first high-poly hit is where the obscurance is computed, with the high
    /// mesh's normal, occluded by the high meshes (and --occluders). Points whose ray misses
    /// get value 0 and alpha 0 and are counted.
    #[arg(long, value_name = "HIGH")]
    pub from: Vec<PathBuf>,
    /// With --from: projection rays start at this mesh's points (the same vertex, or the same
    /// barycentrics of the same triangle) and go towards the mesh's, up to --max-ray-distance
    /// past them. The cage must have the mesh's vertex and triangle counts.
    #[arg(long, value_name = "CAGE", conflicts_with = "extrusion")]
    pub cage: Option<PathBuf>,
    /// With --from: how far projection rays start above the surface, along its normal
    /// [default: 1% of the mesh's bounding-box diagonal].
    #[arg(long, value_name = "E")]
    pub extrusion: Option<f32>,
    /// With --from: how far past the mesh's surface projection rays reach [default: 1% of the
    /// mesh's bounding-box diagonal].
    #[arg(long, value_name = "D")]
    pub max_ray_distance: Option<f32>,
    /// With --from: the mesh occludes too (besides the high meshes).
    #[arg(long)]
    pub occlude_with_low: bool,
    /// With --from and --lightmap: write a PNG of the lightmap's size marking the texels whose
    /// projection missed (red) among the baked ones (grey) and the rest (black).
    #[arg(long, value_name = "OUT.png")]
    pub miss_map: Option<PathBuf>,
    /// Geometry that occludes every point but is not baked (any supported format; repeat for
    /// several), traced after the mesh; it takes part in contacts (a vertex resting on an
    /// occluder floor is one).
    #[arg(long, value_name = "FILE")]
    pub occluders: Vec<PathBuf>,
    /// Which of the mesh's triangles occlude a point: all, or only those of the point's own
    /// object (OBJ `o`/`g` object, glTF node; PLY and STL are one object). --occluders
    /// occlude every point either way. Not with --from.
    #[arg(long, value_name = "MODE", default_value = "all")]
    pub self_occlusion: SelfOcclusionKind,
}

/// The flags behind the geometry plan's fields, for [`super::flag_error`].
pub const GEOMETRY_FLAGS: [(&str, &str); 7] = [
    ("from", "--from"),
    ("cage", "--cage"),
    ("extrusion", "--extrusion"),
    ("max_ray_distance", "--max-ray-distance"),
    ("miss_map", "--miss-map"),
    ("occluders", "--occluders"),
    ("self_occlusion", "--self-occlusion"),
];

impl GeometryArgs {
    /// Refuses, in one line naming the flag, a transfer option without --from.
    pub fn check_flags(&self) -> Result<()> {
        if self.from.is_empty() {
            let transfer_only = [
                ("--cage", self.cage.is_some()),
                ("--extrusion", self.extrusion.is_some()),
                ("--max-ray-distance", self.max_ray_distance.is_some()),
                ("--occlude-with-low", self.occlude_with_low),
                ("--miss-map", self.miss_map.is_some()),
            ];
            if let Some((flag, _)) = transfer_only.iter().find(|(_, given)| *given) {
                bail!(
                    "{flag} is a transfer-bake option (with --from HIGH); a bake without --from does not use it"
                );
            }
        }
        Ok(())
    }

    /// The geometry plan: every extra mesh loaded with `options` (each within the memory
    /// limit; the bake's own estimate then counts them all), the transfer's distances
    /// defaulted from `low`'s size.
    pub fn geometry(&self, low: &TriangleMesh, options: &LoadOptions) -> Result<BakeGeometry> {
        let load = |flag: &'static str| {
            move |p: &PathBuf| -> Result<GeometrySource> {
                options
                    .files
                    .check_read("extra", p)
                    .map_err(|e| super::flag_error(e, &[("extra", flag)]))?;
                load_source(p, options)
            }
        };
        let occluders = self
            .occluders
            .iter()
            .map(load("--occluders"))
            .collect::<Result<_>>()?;
        let transfer = if self.from.is_empty() {
            None
        } else {
            let default = DEFAULT_RAY_FRACTION * low.bounds().diagonal();
            Some(Transfer {
                from: self
                    .from
                    .iter()
                    .map(load("--from"))
                    .collect::<Result<_>>()?,
                cage: self.cage.as_ref().map(load("--cage")).transpose()?,
                extrusion: self.extrusion.unwrap_or(default),
                max_ray_distance: self.max_ray_distance.unwrap_or(default),
                occlude_with_low: self.occlude_with_low,
                miss_map: self.miss_map.clone(),
            })
        };
        Ok(BakeGeometry {
            transfer,
            occluders,
            self_occlusion: match self.self_occlusion {
                SelfOcclusionKind::All => SelfOcclusion::All,
                SelfOcclusionKind::Object => SelfOcclusion::Object,
            },
        })
    }
}

/// Loads a mesh a bake reads besides its own, printing the loader's warnings.
fn load_source(path: &Path, options: &LoadOptions) -> Result<GeometrySource> {
    let loaded = load_mesh(path, options).map_err(|e| super::flag_error(e, &[]))?;
    for w in &loaded.info.warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    if loaded.mesh.num_triangles() == 0 {
        bail!("{}: no triangles to trace", path.display());
    }
    Ok(GeometrySource::from_loaded(path, loaded))
}
