//! What an atlas achieves: charts, the share of the map it covers, and its stretch.

use glam::DVec3;

use crate::scene::TriangleMesh;

/// Measures of an atlas.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnwrapStats {
    /// Charts in the atlas.
    pub charts: usize,
    /// UV area covered by the triangles, as a fraction of the unit square.
    pub uv_area: f64,
    /// Area-weighted L2 stretch of Sander et al. (2001), normalised so that a map that is an
    /// isometry up to one global scale gives 1.
    pub stretch_l2: f64,
    /// The greatest UV-to-surface area ratio of a triangle over the area-weighted mean one
    /// (1 where every triangle has the same texel density).
    pub max_area_ratio: f64,
    /// Seconds the unwrap took.
    pub unwrap_secs: f64,
}

/// Measures `unwrapped` (the same triangles as `mesh`, with UVs) made of `charts` charts.
pub(crate) fn measure(
    mesh: &TriangleMesh,
    unwrapped: &TriangleMesh,
    charts: usize,
    unwrap_secs: f64,
) -> UnwrapStats {
    let Some(uvs) = unwrapped.uvs() else {
        return UnwrapStats {
            charts,
            uv_area: 0.0,
            stretch_l2: f64::INFINITY,
            max_area_ratio: f64::INFINITY,
            unwrap_secs,
        };
    };
    let (mut area_3d, mut area_uv, mut l2_sum, mut max_ratio) = (0.0, 0.0, 0.0, 0.0f64);
    for (t, tri) in unwrapped.indices().iter().enumerate() {
        let q = mesh.triangle(t as u32).map(|p| p.as_dvec3());
        let [s, u, v] = tri.map(|i| uvs[i as usize].as_dvec2());
        let a3 = 0.5 * (q[1] - q[0]).cross(q[2] - q[0]).length();
        let auv2 = (u.x - s.x) * (v.y - s.y) - (v.x - s.x) * (u.y - s.y);
        if auv2 <= 0.0 || a3 <= 0.0 {
            continue;
        }
        let ss: DVec3 = (q[0] * (u.y - v.y) + q[1] * (v.y - s.y) + q[2] * (s.y - u.y)) / auv2;
        let st: DVec3 = (q[0] * (v.x - u.x) + q[1] * (s.x - v.x) + q[2] * (u.x - s.x)) / auv2;
        l2_sum += 0.5 * (ss.length_squared() + st.length_squared()) * a3;
        area_3d += a3;
        area_uv += 0.5 * auv2;
        max_ratio = max_ratio.max(0.5 * auv2 / a3);
    }
    let stretch_l2 = match area_3d > 0.0 {
        true => (l2_sum / area_3d).sqrt() * (area_uv / area_3d).sqrt(),
        false => f64::INFINITY,
    };
    let mean_ratio = area_uv / area_3d;
    UnwrapStats {
        charts,
        uv_area: area_uv,
        stretch_l2,
        max_area_ratio: max_ratio / mean_ratio,
        unwrap_secs,
    }
}
