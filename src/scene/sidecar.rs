//! A scene: its mesh plus the optional `SCENE.toml` sidecar with what a scene needs beyond
//! geometry (default camera, dmax and image size).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Vec3;
use serde::Deserialize;

use super::{TriangleMesh, load_obj};
use crate::error::{Error, Result};

/// Without a sidecar, dmax defaults to this fraction of the bounding-box diagonal.
pub const DEFAULT_DMAX_FRACTION: f32 = 0.25;

/// Vertical field of view of the default camera, in degrees.
const DEFAULT_FOV_DEG: f32 = 40.0;

/// A pinhole camera: where it is, what it looks at, which way is up, vertical field of view.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    /// Eye position.
    pub eye: Vec3,
    /// Point looked at.
    pub look_at: Vec3,
    /// Up direction.
    #[serde(default = "default_up")]
    pub up: Vec3,
    /// Vertical field of view in degrees.
    #[serde(default = "default_fov")]
    pub fov: f32,
}

fn default_up() -> Vec3 {
    Vec3::Y
}

fn default_fov() -> f32 {
    DEFAULT_FOV_DEG
}

/// The sidecar's contents; every field optional.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDefaults {
    /// Default dmax.
    pub dmax: Option<f32>,
    /// Default camera.
    pub camera: Option<CameraSpec>,
    /// Default image size.
    pub image: Option<ImageSize>,
}

/// An image size.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImageSize {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

/// A loaded scene.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The OBJ's path.
    pub path: PathBuf,
    /// The geometry.
    pub mesh: Arc<TriangleMesh>,
    /// The sidecar's defaults (all `None` without one).
    pub defaults: SceneDefaults,
}

/// The sidecar of the mesh at `mesh`: the same name with `.toml`.
pub fn sidecar_path(mesh: &Path) -> PathBuf {
    mesh.with_extension("toml")
}

impl Scene {
    /// Loads `SCENE.obj` and, when present, `SCENE.toml` beside it.
    pub fn load(path: &Path) -> Result<Scene> {
        let mesh = Arc::new(load_obj(path)?);
        let sidecar = sidecar_path(path);
        let defaults = if sidecar.is_file() {
            load_sidecar(&sidecar)?
        } else {
            SceneDefaults::default()
        };
        Ok(Scene {
            path: path.to_owned(),
            mesh,
            defaults,
        })
    }

    /// The sidecar's dmax, else [`DEFAULT_DMAX_FRACTION`] of the bounding-box diagonal.
    pub fn default_max_distance(&self) -> f32 {
        self.defaults
            .dmax
            .unwrap_or_else(|| DEFAULT_DMAX_FRACTION * self.mesh.bounds().diagonal())
    }

    /// The sidecar's camera, else one outside the bounding box looking at its centre from the
    /// front (+z), a little above and to the right, with the whole bounding sphere in view.
    pub fn default_camera(&self) -> CameraSpec {
        if let Some(camera) = self.defaults.camera {
            return camera;
        }
        let b = self.mesh.bounds();
        let radius = 0.5 * b.diagonal();
        let half_fov = (0.5 * DEFAULT_FOV_DEG).to_radians();
        let distance = 1.05 * radius / half_fov.sin();
        let dir = Vec3::new(0.35, 0.3, 1.0).normalize();
        CameraSpec {
            eye: b.center() + dir * distance,
            look_at: b.center(),
            up: Vec3::Y,
            fov: DEFAULT_FOV_DEG,
        }
    }
}

fn load_sidecar(path: &Path) -> Result<SceneDefaults> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let defaults: SceneDefaults = toml::from_str(&text).map_err(|e| {
        let line = e.span().map_or(0, |s| {
            text[..s.start.min(text.len())].matches('\n').count() + 1
        });
        Error::Parse {
            path: path.to_owned(),
            line,
            message: e.message().to_owned(),
        }
    })?;
    let invalid = |message: String| Error::Parse {
        path: path.to_owned(),
        line: 0,
        message,
    };
    if let Some(d) = defaults.dmax
        && !(d.is_finite() && d > 0.0)
    {
        return Err(invalid(format!(
            "dmax = {d}: must be finite and greater than 0"
        )));
    }
    if let Some(c) = defaults.camera {
        if !(c.fov > 0.0 && c.fov < 180.0) {
            return Err(invalid(format!(
                "camera.fov = {}: must be in (0, 180)",
                c.fov
            )));
        }
        if !(c.eye.is_finite() && c.look_at.is_finite() && c.up.is_finite()) {
            return Err(invalid("camera: coordinates must be finite".into()));
        }
    }
    Ok(defaults)
}
