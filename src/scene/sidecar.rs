//! A scene: its mesh plus the optional `SCENE.toml` sidecar with what a scene needs beyond
//! geometry (default camera, dmax and image size).

use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Vec3;
use serde::Deserialize;
use toml::Spanned;

use super::gltf::GltfSource;
use super::{AssetInfo, LoadOptions, TriangleMesh, load_mesh};
use crate::error::{Error, Result};
use crate::files::{FilePolicy, open_input};
use crate::film::MAX_IMAGE_EDGE;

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

/// The sidecar's contents; every key optional.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneDefaults {
    /// Default dmax.
    pub dmax: Option<f32>,
    /// Default camera: the keys given, the rest from [`Scene::default_camera`]'s own.
    pub camera: CameraDefaults,
    /// Default image size.
    pub image: ImageDefaults,
}

/// The sidecar's `[camera]`: each key the sidecar gives.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CameraDefaults {
    /// Eye position.
    pub eye: Option<Vec3>,
    /// Point looked at.
    pub look_at: Option<Vec3>,
    /// Up direction.
    pub up: Option<Vec3>,
    /// Vertical field of view in degrees.
    pub fov: Option<f32>,
}

/// The sidecar's `[image]`: each key the sidecar gives.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ImageDefaults {
    /// Width in pixels.
    pub width: Option<u32>,
    /// Height in pixels.
    pub height: Option<u32>,
}

/// A loaded scene.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The mesh file's path.
    pub path: PathBuf,
    /// The geometry.
    pub mesh: Arc<TriangleMesh>,
    /// What the loader learnt about the file (format, objects, ignored elements, warnings).
    pub asset: AssetInfo,
    /// The glTF document, when the mesh was glTF (outputs that keep the asset use it).
    pub gltf: Option<Arc<GltfSource>>,
    /// The sidecar's defaults (all `None` without one).
    pub defaults: SceneDefaults,
    /// The files the loader read besides the mesh and its sidecar (a glTF's buffers and
    /// images).
    pub references: Vec<PathBuf>,
    /// The hash of every byte the geometry was read from
    /// ([`content_hash`](super::content_hash)): what a shard records as its mesh's identity.
    pub content_hash: u64,
}

/// The sidecar of the mesh at `mesh`: the same name with `.toml`.
pub fn sidecar_path(mesh: &Path) -> PathBuf {
    mesh.with_extension("toml")
}

impl Scene {
    /// Loads the mesh file `path` (any format [`load_mesh`] reads) and, when present,
    /// `SCENE.toml` beside it.
    pub fn load(path: &Path) -> Result<Scene> {
        Scene::load_with(path, &LoadOptions::default())
    }

    /// [`Scene::load`] with load options (which texture-coordinate set to read, whether
    /// images are read, the memory limit, where files may be). The sidecar is a file the
    /// user did not name: it is read only where it resolves inside the mesh's folder (or the
    /// policy's asset root) and is a regular file.
    pub fn load_with(path: &Path, options: &LoadOptions) -> Result<Scene> {
        let loaded = load_mesh(path, options)?;
        let defaults = read_sidecar(path, &options.files)?.unwrap_or_default();
        Ok(Scene {
            path: path.to_owned(),
            mesh: Arc::new(loaded.mesh),
            asset: loaded.info,
            gltf: loaded.gltf,
            defaults,
            references: loaded.references,
            content_hash: loaded.content_hash,
        })
    }

    /// The sidecar's dmax, else [`DEFAULT_DMAX_FRACTION`] of the bounding-box diagonal.
    pub fn default_max_distance(&self) -> f32 {
        self.defaults
            .dmax
            .unwrap_or_else(|| DEFAULT_DMAX_FRACTION * self.mesh.bounds().diagonal())
    }

    /// The sidecar's camera, each key it lacks from the default one: outside the bounding box
    /// looking at its centre from the front (+z), a little above and to the right, with the
    /// whole bounding sphere in view at 40° (the sidecar's `fov` narrows or widens the view
    /// from there, as `--fov` does).
    pub fn default_camera(&self) -> CameraSpec {
        let b = self.mesh.bounds();
        let radius = 0.5 * b.diagonal();
        let half_fov = (0.5 * DEFAULT_FOV_DEG).to_radians();
        let distance = 1.05 * radius / half_fov.sin();
        let dir = Vec3::new(0.35, 0.3, 1.0).normalize();
        let given = self.defaults.camera;
        CameraSpec {
            eye: given.eye.unwrap_or(b.center() + dir * distance),
            look_at: given.look_at.unwrap_or(b.center()),
            up: given.up.unwrap_or(Vec3::Y),
            fov: given.fov.unwrap_or(DEFAULT_FOV_DEG),
        }
    }
}

impl CameraSpec {
    /// The unit view direction and the unit right vector, or why the spec has none. Coordinates
    /// of any finite size are accepted: vectors whose squared length leaves f32's range are
    /// divided by their largest component first.
    pub fn basis(&self) -> std::result::Result<(Vec3, Vec3), String> {
        if !(self.eye.is_finite() && self.look_at.is_finite() && self.up.is_finite()) {
            return Err("eye, look_at and up must be finite".into());
        }
        let d = self.look_at - self.eye;
        if !d.is_finite() {
            return Err(format!(
                "look_at {} is too far from eye {}: their difference overflows",
                self.look_at, self.eye
            ));
        }
        if d == Vec3::ZERO {
            return Err("eye and look_at must differ".into());
        }
        if self.up == Vec3::ZERO {
            return Err("up must not be zero".into());
        }
        let unit = |v: Vec3| {
            let n = v.normalize_or_zero();
            if n != Vec3::ZERO {
                return n;
            }
            let m = v / v.abs().max_element();
            m.normalize_or_zero()
        };
        let forward = unit(d);
        let right = forward.cross(self.up).normalize_or_zero();
        let right = if right == Vec3::ZERO {
            forward.cross(unit(self.up)).normalize_or_zero()
        } else {
            right
        };
        if right == Vec3::ZERO || !right.is_finite() {
            return Err("up must not be parallel to the view direction".into());
        }
        Ok((forward, right))
    }
}

/// The sidecar as written, with where each value is, for errors that name their line.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDefaults {
    dmax: Option<Spanned<f32>>,
    camera: Option<RawCamera>,
    image: Option<RawImage>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCamera {
    eye: Option<Spanned<Vec3>>,
    look_at: Option<Spanned<Vec3>>,
    up: Option<Spanned<Vec3>>,
    fov: Option<Spanned<f32>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawImage {
    width: Option<Spanned<u32>>,
    height: Option<Spanned<u32>>,
}

/// The largest sidecar read: a few keys need a few hundred bytes.
const MAX_SIDECAR_BYTES: u64 = 1 << 20;

/// Reads the sidecar of the mesh `mesh` when it exists: it must resolve inside the mesh's
/// folder ([`FilePolicy::reference`]) and be a regular file of at most 1 MiB.
fn read_sidecar(mesh: &Path, policy: &FilePolicy) -> Result<Option<SceneDefaults>> {
    let path = sidecar_path(mesh);
    let refuse = |message: String| Error::Parse {
        path: path.clone(),
        line: 0,
        message,
    };
    match std::fs::symlink_metadata(&path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(Error::io(&path, e)),
        Ok(m) if m.is_dir() => {
            return Err(refuse(
                "a directory where the scene's TOML sidecar is looked for".into(),
            ));
        }
        Ok(_) => {}
    }
    let name = path.file_name().map(Path::new).unwrap_or(Path::new(""));
    policy
        .reference(mesh, name)
        .map_err(|e| refuse(format!("the scene's sidecar {e}")))?;
    policy.check_read("sidecar", &path)?;
    let (file, len) = open_input(&path)?;
    if len > MAX_SIDECAR_BYTES {
        return Err(refuse(format!(
            "{len} bytes is too large for a sidecar (at most {MAX_SIDECAR_BYTES})"
        )));
    }
    let mut text = Vec::new();
    file.take(MAX_SIDECAR_BYTES + 1)
        .read_to_end(&mut text)
        .map_err(|e| Error::io(&path, e))?;
    let text = String::from_utf8(text).map_err(|e| {
        refuse(format!(
            "not UTF-8 text (byte {})",
            e.utf8_error().valid_up_to()
        ))
    })?;
    load_sidecar(&path, &text).map(Some)
}

/// Reads and checks the sidecar at `path`. Its errors name the line and, in the sidecar's own
/// words, the key and the problem, never the file's text: the sidecar is found by name beside
/// the mesh, not given by the user, and may be a link to any file (the toml crate's messages
/// quote keys and values, and its `Display` the whole line, so neither is shown).
fn load_sidecar(path: &Path, text: &str) -> Result<SceneDefaults> {
    let line_of =
        |span: std::ops::Range<usize>| text[..span.start.min(text.len())].matches('\n').count() + 1;
    let column_of = |at: usize| {
        let at = at.min(text.len());
        text[..at].rfind('\n').map_or(at, |n| at - n - 1) + 1
    };
    let table = toml::de::DeTable::parse(text).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        Error::Parse {
            path: path.to_owned(),
            line: line_of(span.clone()),
            message: format!("not valid TOML (column {})", column_of(span.start)),
        }
    })?;
    if let Some((span, message)) = shape_error(table.get_ref(), SIDECAR_KEYS, "") {
        return Err(Error::Parse {
            path: path.to_owned(),
            line: line_of(span),
            message,
        });
    }
    // The shape is checked: what is left to fail here has no words of its own.
    let raw: RawDefaults = toml::from_str(text).map_err(|e| Error::Parse {
        path: path.to_owned(),
        line: e.span().map_or(0, line_of),
        message: "a value the sidecar cannot hold".into(),
    })?;
    let invalid = |span: std::ops::Range<usize>, message: String| Error::Parse {
        path: path.to_owned(),
        line: line_of(span),
        message,
    };
    let v = |p: Vec3| format!("[{}, {}, {}]", p.x, p.y, p.z);
    if let Some(d) = &raw.dmax
        && !(d.get_ref().is_finite() && *d.get_ref() > 0.0)
    {
        let message = format!("dmax = {}: must be finite and greater than 0", d.get_ref());
        return Err(invalid(d.span(), message));
    }
    let mut camera = CameraDefaults::default();
    if let Some(c) = &raw.camera {
        for (key, value) in [("eye", &c.eye), ("look_at", &c.look_at), ("up", &c.up)] {
            if let Some(p) = value
                && !p.get_ref().is_finite()
            {
                let message = format!("camera.{key} = {}: must be finite", v(*p.get_ref()));
                return Err(invalid(p.span(), message));
            }
        }
        if let Some(up) = &c.up
            && *up.get_ref() == Vec3::ZERO
        {
            return Err(invalid(up.span(), "camera.up: must not be zero".into()));
        }
        if let Some(fov) = &c.fov
            && !(*fov.get_ref() > 0.0 && *fov.get_ref() < 180.0)
        {
            let message = format!(
                "camera.fov = {}: must be in (0, 180) degrees",
                fov.get_ref()
            );
            return Err(invalid(fov.span(), message));
        }
        if let (Some(eye), Some(look_at)) = (&c.eye, &c.look_at) {
            // Without `up` here the command line may give one: only an up the sidecar
            // gives can be parallel to the view.
            let ups =
                c.up.as_ref()
                    .map_or(vec![Vec3::Y, Vec3::X], |u| vec![*u.get_ref()]);
            let spec = |up| CameraSpec {
                eye: *eye.get_ref(),
                look_at: *look_at.get_ref(),
                up,
                fov: DEFAULT_FOV_DEG,
            };
            if let Some(reason) = ups
                .into_iter()
                .map(|up| spec(up).basis())
                .reduce(|a, b| a.or(b))
                .and_then(Result::err)
            {
                let message = format!("camera: {reason}");
                return Err(invalid(look_at.span(), message));
            }
        }
        let get = |s: &Option<Spanned<Vec3>>| s.as_ref().map(|s| *s.get_ref());
        camera = CameraDefaults {
            eye: get(&c.eye),
            look_at: get(&c.look_at),
            up: get(&c.up),
            fov: c.fov.as_ref().map(|f| *f.get_ref()),
        };
    }
    let mut image = ImageDefaults::default();
    if let Some(i) = &raw.image {
        // Their range is part of the shape (`shape_error`).
        image = ImageDefaults {
            width: i.width.as_ref().map(|w| *w.get_ref()),
            height: i.height.as_ref().map(|h| *h.get_ref()),
        };
    }
    Ok(SceneDefaults {
        dmax: raw.dmax.map(Spanned::into_inner),
        camera,
        image,
    })
}

/// What a sidecar key holds.
#[derive(Clone, Copy)]
enum Kind {
    /// An integer or a float.
    Number,
    /// An array of 3 numbers.
    Vec3,
    /// An integer from 1 to [`MAX_IMAGE_EDGE`].
    Edge,
    /// A table of these keys.
    Table(&'static [(&'static str, Kind)]),
}

const CAMERA_KEYS: &[(&str, Kind)] = &[
    ("eye", Kind::Vec3),
    ("look_at", Kind::Vec3),
    ("up", Kind::Vec3),
    ("fov", Kind::Number),
];

const IMAGE_KEYS: &[(&str, Kind)] = &[("width", Kind::Edge), ("height", Kind::Edge)];

/// Every key a sidecar may hold.
const SIDECAR_KEYS: &[(&str, Kind)] = &[
    ("dmax", Kind::Number),
    ("camera", Kind::Table(CAMERA_KEYS)),
    ("image", Kind::Table(IMAGE_KEYS)),
];

/// The first key or value of `table` (the keys under `prefix`) in file order that does not fit
/// `keys`: where it is and what is wrong, in the words of the sidecar's own keys. A key that
/// is not one of them is not named, nor is any value but an image edge's number.
fn shape_error(
    table: &toml::de::DeTable<'_>,
    keys: &[(&'static str, Kind)],
    prefix: &str,
) -> Option<(std::ops::Range<usize>, String)> {
    let is_number = |v: &toml::de::DeValue<'_>| v.is_integer() || v.is_float();
    let mut errors = Vec::new();
    for (key, value) in table {
        let Some(&(name, kind)) = keys.iter().find(|(k, _)| *k == key.get_ref().as_ref()) else {
            let names: Vec<&str> = keys.iter().map(|(k, _)| *k).collect();
            let within = match prefix {
                "" => "the sidecar's keys are".to_owned(),
                table => format!("in [{table}] the keys are"),
            };
            let message = format!("unknown key ({within} {})", names.join(", "));
            errors.push((key.span(), message));
            continue;
        };
        let path = match prefix {
            "" => name.to_owned(),
            table => format!("{table}.{name}"),
        };
        let found = match (kind, value.get_ref()) {
            (Kind::Number, v) if is_number(v) => None,
            (Kind::Number, _) => Some((value.span(), format!("{path}: must be a number"))),
            (Kind::Vec3, toml::de::DeValue::Array(a))
                if a.len() == 3 && a.iter().all(|c| is_number(c.get_ref())) =>
            {
                None
            }
            (Kind::Vec3, _) => Some((
                value.span(),
                format!("{path}: must be an array of 3 numbers"),
            )),
            (Kind::Edge, toml::de::DeValue::Integer(n)) => {
                let n = i128::from_str_radix(n.as_str(), n.radix());
                match n {
                    Ok(n) if (1..=i128::from(MAX_IMAGE_EDGE)).contains(&n) => None,
                    Ok(n) => Some((
                        value.span(),
                        format!("{path} = {n}: must be between 1 and {MAX_IMAGE_EDGE}"),
                    )),
                    Err(_) => Some((
                        value.span(),
                        format!("{path}: must be between 1 and {MAX_IMAGE_EDGE}"),
                    )),
                }
            }
            (Kind::Edge, _) => Some((
                value.span(),
                format!("{path}: must be a whole number between 1 and {MAX_IMAGE_EDGE}"),
            )),
            (Kind::Table(inner), toml::de::DeValue::Table(t)) => shape_error(t, inner, &path),
            (Kind::Table(_), _) => Some((value.span(), format!("{path}: must be a table"))),
        };
        errors.extend(found);
    }
    errors.into_iter().min_by_key(|(span, _)| span.start)
}
