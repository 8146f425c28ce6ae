//! A prepared bake's outputs: the shard file, or the per-vertex or lightmap output set.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use super::super::atlas::unwrapped_obj_path;
use super::super::bent::{BENT_VALUES_PER_ITEM, pack, write_bent};
use super::super::plan::BakeTarget;
use super::super::shard::{
    ADAPTIVE_VALUES_PER_ITEM, Shard, VALUES_PER_ITEM, pack_adaptive, shard_path,
};
use super::super::vertex::{scatter, vertex_maps};
use super::super::write::{write_lightmap, write_vertex};
use super::{PreparedBake, Written};
use crate::error::{Error, Result};
use crate::output::{OutputSet, Provenance};

impl PreparedBake<'_> {
    /// Writes `out` (or the shard for it) from the baked values, all or none.
    pub(super) fn write(
        &self,
        out: &Path,
        (values, bent, adaptive): Written,
        prov: &Provenance,
        cancel: &AtomicBool,
    ) -> Result<Vec<PathBuf>> {
        let mesh = &self.plan.scene.mesh;
        let indices = &self.part.indices;
        if let Some(spec) = self.plan.shard {
            let (k, n) = (spec.k(), spec.n());
            let mut params = vec![("mesh_hash".to_owned(), format!("{:016x}", self.mesh_hash))];
            // A bake with bent normals stores them beside each value, an adaptive one each
            // item's samples and half-width.
            let values = match (&bent, &adaptive) {
                (Some(bent), _) => {
                    let stride = BENT_VALUES_PER_ITEM.to_string();
                    params.push((VALUES_PER_ITEM.to_owned(), stride));
                    pack(&values, bent)
                }
                (None, Some((maps, _))) => {
                    let stride = ADAPTIVE_VALUES_PER_ITEM.to_string();
                    params.push((VALUES_PER_ITEM.to_owned(), stride));
                    pack_adaptive(&values, maps)
                }
                (None, None) => values,
            };
            // The UV set a lightmap GLB's occlusion texture names (the merge reloads the mesh
            // with it); set 0 goes unrecorded, as the merge's default.
            let uv_set = self.plan.scene.asset.uv_set.unwrap_or(0);
            if matches!(self.plan.target, BakeTarget::Lightmap { .. }) && uv_set != 0 {
                params.push(("uv_set".to_owned(), uv_set.to_string()));
            }
            params.extend(prov.iter().cloned());
            let path = shard_path(out, k, n);
            let shard = Shard {
                shard: k,
                shards: n,
                items: self.total as u64,
                params,
                indices: indices.clone(),
                values,
            };
            let mut set = OutputSet::new();
            set.push(shard.write(&path)?);
            return set.commit(cancel);
        }
        match (&self.plan.target, &self.normals) {
            (BakeTarget::Vertex { ply, csv, .. }, Some(normals)) => {
                let nv = mesh.num_vertices();
                let mut all = scatter(nv, indices, &values);
                normals.copy_values(&mut all);
                let per_vertex = adaptive.map(|(m, _)| vertex_maps(nv, indices, &m, normals));
                let paths = (ply.as_path(), csv.as_deref());
                let mesh = (&**mesh, self.plan.scene.gltf.as_deref());
                let values = (all.as_slice(), per_vertex.as_ref());
                write_vertex(paths, mesh, &normals.n, values, prov, cancel)
            }
            (
                BakeTarget::Lightmap {
                    size,
                    padding,
                    preview,
                    ..
                },
                _,
            ) => {
                let extra = match (&self.plan.bent_normals, &bent) {
                    (Some(b), Some(bent)) => Some(write_bent(
                        &b.out,
                        (*size, *padding),
                        (indices, bent),
                        prov,
                    )?),
                    _ => None,
                };
                // An unwrapped mesh is written alone, over its one UV set.
                let mesh = match &self.unwrapped {
                    Some(u) => (&u.mesh, None, 0),
                    None => {
                        let uv_set = self.plan.scene.asset.uv_set.unwrap_or(0);
                        (&**mesh, self.plan.scene.gltf.as_deref(), uv_set)
                    }
                };
                let transfer = self.plan.geometry.transfer.as_ref();
                let miss_map = transfer.and_then(|t| t.miss_map.as_deref());
                let obj = self.unwrapped.as_ref().and(unwrapped_obj_path(out));
                write_lightmap(
                    (out, *preview, obj.as_deref(), miss_map),
                    (*size, *padding),
                    (indices, &values, adaptive.as_ref()),
                    Some(mesh),
                    prov,
                    extra,
                    cancel,
                )
            }
            (BakeTarget::Vertex { .. }, None) => Err(Error::InvalidConfig(
                "a vertex bake prepared without normals".into(),
            )),
        }
    }
}
