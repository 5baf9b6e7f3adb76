//! TOML scene files: parsing, validation, mesh loading.
//!
//! Every field is documented in README.md ("Scene format"). Unknown fields are errors (a typo
//! must not be silently ignored), every number must be finite, and impossible values (negative
//! σ, a cone wider than a shadow map can hold, zero scale) are rejected. Numbers whose magnitude
//! `f32` rendering cannot represent are rejected too, against the bounds documented in
//! [`super`] ("Representable ranges"). Every error names the file, the line, the field's path
//! (and the object's name), the value and what is accepted. Mesh paths are relative to the
//! scene file.
//!
//! No paper: the scene format is ours (README, "Scene format").

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DVec3, Vec3};
use serde::Deserialize;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

use super::motion::Keyframe;
use super::rules::{self, num, num64, Checked, WHY_COORDINATE};
use super::shapes::{Shape, MAX_COUNT};
use super::{
    Camera, FogBox, Light, LightKind, Medium, Mesh, Motion, Object, Phase, RenderSettings, Scene, Timeline, Transform,
    MAX_ANGLE_DEG, MAX_COORDINATE, MAX_DEG_PER_S, MAX_EXPOSURE, MAX_FPS, MAX_FRAMES, MAX_SCALE, MAX_SPEED, MAX_TIME_S,
    MIN_EXPOSURE, MIN_FPS, MIN_SCALE,
};
use crate::error::{Error, Result};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    name: Option<String>,
    camera: CameraFile,
    light: LightFile,
    medium: MediumFile,
    #[serde(default)]
    timeline: TimelineFile,
    #[serde(default)]
    render: RenderFile,
    #[serde(rename = "object", default)]
    objects: Vec<ObjectFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraFile {
    position: [f32; 3],
    target: [f32; 3],
    fov_y_deg: f32,
    size: [u32; 2],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LightFile {
    kind: String,
    position: Option<[f32; 3]>,
    target: Option<[f32; 3]>,
    cutoff_deg: Option<f32>,
    intensity: Option<[f32; 3]>,
    direction: Option<[f32; 3]>,
    irradiance: Option<[f32; 3]>,
    #[serde(default = "default_shadow_map_size")]
    shadow_map_size: u32,
}
fn default_shadow_map_size() -> u32 {
    super::DEFAULT_SHADOW_MAP_SIZE
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MediumFile {
    sigma_a: [f32; 3],
    sigma_s: [f32; 3],
    #[serde(default)]
    phase: PhaseFile,
    bounds: Option<BoundsFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BoundsFile {
    min: [f32; 3],
    max: [f32; 3],
}

#[derive(Deserialize, Default)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
enum PhaseFile {
    #[default]
    Isotropic,
    HenyeyGreenstein(f32),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TimelineFile {
    #[serde(default = "default_fps")]
    fps: f32,
    #[serde(default = "default_frames")]
    frames: u32,
}
fn default_fps() -> f32 {
    Timeline::default().fps
}
fn default_frames() -> u32 {
    Timeline::default().frames
}
impl Default for TimelineFile {
    fn default() -> Self {
        Self { fps: default_fps(), frames: default_frames() }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RenderFile {
    #[serde(default = "default_march_step")]
    march_step: f32,
    #[serde(default = "default_max_samples")]
    max_samples: u32,
    #[serde(default = "default_exposure")]
    exposure: f32,
    /// Triangle budget of the whole scene (every object's mesh, instances included).
    #[serde(default = "default_max_triangles")]
    max_triangles: u64,
}
fn default_max_triangles() -> u64 {
    super::loaders::DEFAULT_MAX_TRIANGLES as u64
}
fn default_march_step() -> f32 {
    RenderSettings::default().march_step
}
fn default_max_samples() -> u32 {
    RenderSettings::default().max_samples
}
fn default_exposure() -> f32 {
    RenderSettings::default().exposure
}
impl Default for RenderFile {
    fn default() -> Self {
        Self {
            march_step: default_march_step(),
            max_samples: default_max_samples(),
            exposure: default_exposure(),
            max_triangles: default_max_triangles(),
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectFile {
    name: String,
    /// A path string or a builtin table; converted by hand for precise messages.
    mesh: toml::Value,
    #[serde(default = "default_albedo")]
    albedo: [f32; 3],
    #[serde(default)]
    transform: TransformFile,
    motion: Option<MotionFile>,
    #[serde(default = "default_true")]
    casts_shadows: bool,
}
fn default_albedo() -> [f32; 3] {
    super::DEFAULT_ALBEDO.to_array()
}
fn default_true() -> bool {
    true
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct TransformFile {
    translate: Option<[f32; 3]>,
    rotate_deg: Option<[f32; 3]>,
    /// A number or an array of 3 numbers; converted by hand for precise messages.
    scale: Option<toml::Value>,
}

#[derive(Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
enum MotionFile {
    Linear { velocity: [f32; 3], duration_s: f32 },
    Spin { axis: [f32; 3], deg_per_s: f32, pivot: [f32; 3] },
    Orbit { axis: [f32; 3], deg_per_s: f32, center: [f32; 3] },
    Keyframes(Vec<KeyframeFile>),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct KeyframeFile {
    time_s: f32,
    translate: [f32; 3],
    #[serde(default)]
    rotate_deg: [f32; 3],
}

/// Why each bound exists, in the messages (the constants' docs say more).
const WHY_FPS: &str = "scene::MIN_FPS..MAX_FPS: frame times k / fps must stay representable";
const WHY_TIME: &str = "scene::MAX_TIME_S: no timeline is longer";
const WHY_SPEED: &str = "scene::MAX_SPEED";
const WHY_DEG_PER_S: &str = "scene::MAX_DEG_PER_S: one turn per frame at the highest frame rate";
const WHY_ANGLE: &str = "scene::MAX_ANGLE_DEG: f32 resolves 0.06° there";
const WHY_SCALE: &str = "scene::MIN_SCALE..MAX_SCALE";
const WHY_EXPOSURE: &str = "scene::MIN_EXPOSURE..MAX_EXPOSURE: about ±20 stops";
const WHY_SIZE: &str = "object-space size, scene::MAX_COORDINATE";

/// What a TOML value is, for "got …" in messages.
fn describe(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("a string ({s:?})"),
        toml::Value::Integer(i) => format!("an integer ({i})"),
        toml::Value::Float(x) => format!("a float ({x})"),
        toml::Value::Boolean(b) => format!("a boolean ({b})"),
        toml::Value::Datetime(d) => format!("a date-time ({d})"),
        toml::Value::Array(a) => format!("an array of {} elements", a.len()),
        toml::Value::Table(_) => "a table".to_string(),
    }
}

/// A TOML number (integer or float) as `f32`.
fn number(v: &toml::Value) -> Option<f32> {
    match v {
        toml::Value::Float(x) => Some(*x as f32),
        toml::Value::Integer(i) => Some(*i as f32),
        _ => None,
    }
}

/// One step of a field path such as `object[2].transform.scale[1]`.
enum Seg<'s> {
    Key(&'s str),
    Index(usize),
}

fn segments(field: &str) -> Vec<Seg<'_>> {
    let mut out = Vec::new();
    for part in field.split('.') {
        let (key, mut rest) = part.split_at(part.find('[').unwrap_or(part.len()));
        if !key.is_empty() {
            out.push(Seg::Key(key));
        }
        while let Some((n, tail)) = rest.strip_prefix('[').and_then(|r| r.split_once(']')) {
            match n.parse() {
                Ok(n) => out.push(Seg::Index(n)),
                Err(_) => break,
            }
            rest = tail;
        }
    }
    out
}

/// Validation context: the file and its text parsed with spans, so that every error, including
/// those found after deserialisation, gives the line of the field at fault.
struct Check<'a> {
    path: &'a Path,
    text: &'a str,
    /// The document as a spanned tree; `None` only if it does not parse (then serde's error,
    /// which has its own span, is reported first).
    tree: Option<Spanned<DeValue<'a>>>,
}

impl<'a> Check<'a> {
    fn new(path: &'a Path, text: &'a str) -> Self {
        let tree = DeTable::parse(text).ok().map(|t| {
            let span = t.span();
            Spanned::new(span, DeValue::Table(t.into_inner()))
        });
        Check { path, text, tree }
    }

    /// 1-based line of byte `offset`.
    fn line(&self, offset: usize) -> usize {
        self.text.as_bytes()[..offset.min(self.text.len())].iter().filter(|&&b| b == b'\n').count() + 1
    }

    /// The spanned node of `field`, or of its deepest ancestor present in the file (a missing
    /// field is reported at its table).
    fn node(&self, field: &str) -> Option<&Spanned<DeValue<'a>>> {
        let mut node = self.tree.as_ref()?;
        for seg in segments(field) {
            let next = match seg {
                Seg::Key(k) => node.get_ref().get(k),
                Seg::Index(i) => node.get_ref().get(i),
            };
            match next {
                Some(n) => node = n,
                None => break,
            }
        }
        Some(node)
    }

    /// The name of the object a field path `object[i]…` belongs to.
    fn object_name(&self, field: &str) -> Option<&str> {
        let segs = segments(field);
        let (Some(Seg::Key("object")), Some(Seg::Index(i))) = (segs.first(), segs.get(1)) else { return None };
        self.tree.as_ref()?.get_ref().get("object")?.get_ref().get(*i)?.get_ref().get("name")?.get_ref().as_str()
    }

    /// `line N, field `path`` (with the object's name for object fields).
    fn location(&self, field: &str, offset: Option<usize>) -> String {
        let mut l = String::new();
        if let Some(o) = offset.or_else(|| self.node(field).map(|n| n.span().start)) {
            l = format!("line {}, ", self.line(o));
        }
        l += &format!("field `{field}`");
        if let Some(name) = self.object_name(field) {
            l += &format!(" of object \"{name}\"");
        }
        l
    }

    /// The path of the deepest key or value whose span holds byte `offset`.
    fn path_at(&self, offset: usize) -> Option<String> {
        fn walk(v: &DeValue, offset: usize, path: &mut String, best: &mut Option<String>) {
            let mut visit = |path: &mut String, key_span: Option<std::ops::Range<usize>>, x: &Spanned<DeValue>| {
                if key_span.is_some_and(|s| s.contains(&offset)) || x.span().contains(&offset) {
                    *best = Some(path.clone());
                }
                walk(x.get_ref(), offset, path, best);
            };
            match v {
                DeValue::Table(t) => {
                    for (k, x) in t.iter() {
                        let len = path.len();
                        if !path.is_empty() {
                            path.push('.');
                        }
                        path.push_str(k.get_ref());
                        visit(path, Some(k.span()), x);
                        path.truncate(len);
                    }
                }
                DeValue::Array(a) => {
                    for (i, x) in a.iter().enumerate() {
                        let len = path.len();
                        path.push_str(&format!("[{i}]"));
                        visit(path, None, x);
                        path.truncate(len);
                    }
                }
                _ => {}
            }
        }
        let mut best = None;
        walk(self.tree.as_ref()?.get_ref(), offset, &mut String::new(), &mut best);
        best
    }

    /// A deserialisation error from `toml`, with its line and, where the document parses, the
    /// field it is about.
    fn toml_error(&self, e: &toml::de::Error) -> Error {
        let location = e.span().map(|s| {
            let at = s.start.min(self.text.len());
            match self.path_at(at) {
                Some(field) => self.location(&field, Some(at)),
                None => format!("line {}", self.line(at)),
            }
        });
        Error::input(self.path, location, e.message().to_string())
    }

    fn fail<T>(&self, field: &str, message: impl Into<String>) -> Result<T> {
        Err(Error::input(self.path, Some(self.location(field, None)), message))
    }
    /// A rule's verdict ([`super::rules`]), its refusal placed in the file.
    fn at<T>(&self, checked: Checked<T>) -> Result<T> {
        checked.or_else(|e| self.fail(&e.field, e.message))
    }
    fn finite(&self, field: &str, v: f32) -> Result<f32> {
        self.at(rules::finite(field, v))
    }
    fn range(&self, field: &str, v: f32, lo: f32, hi: f32, unit: &str, why: &str) -> Result<f32> {
        self.at(rules::range(field, v, lo, hi, unit, why))
    }
    fn range_above(&self, field: &str, v: f32, lo: f32, hi: f32, unit: &str, why: &str) -> Result<f32> {
        self.at(rules::range_above(field, v, lo, hi, unit, why))
    }
    fn range3(&self, field: &str, v: [f32; 3], lo: f32, hi: f32, unit: &str, why: &str) -> Result<Vec3> {
        self.at(rules::range3(field, v, lo, hi, unit, why))
    }
    fn point(&self, field: &str, v: [f32; 3]) -> Result<Vec3> {
        self.at(rules::point(field, v))
    }
    fn angles(&self, field: &str, v: [f32; 3]) -> Result<Vec3> {
        self.range3(field, v, -MAX_ANGLE_DEG, MAX_ANGLE_DEG, "°", WHY_ANGLE)
    }
    fn positive(&self, field: &str, v: f32) -> Result<f32> {
        self.at(rules::positive(field, v))
    }
    fn range_u32(&self, field: &str, v: u32, lo: u32, hi: u32) -> Result<u32> {
        self.at(rules::range_u32(field, v, lo, hi))
    }
    fn axis(&self, field: &str, v: [f32; 3]) -> Result<Vec3> {
        self.at(rules::axis(field, v))
    }
}

/// Decodes a scene file's bytes; an invalid UTF-8 sequence is reported by line and byte.
fn decode_utf8<'b>(path: &Path, bytes: &'b [u8]) -> Result<&'b str> {
    std::str::from_utf8(bytes).map_err(|e| {
        let at = e.valid_up_to();
        let before = &bytes[..at];
        let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
        let column = at - before.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1) + 1;
        let len = e.error_len().unwrap_or(bytes.len() - at);
        let seq: Vec<String> = bytes[at..at + len].iter().map(|b| format!("0x{b:02X}")).collect();
        Error::input(
            path,
            Some(format!("line {line}, byte {column}")),
            format!(
                "not valid UTF-8: invalid byte sequence {} at byte offset {at} of the file (scene files are \
                 UTF-8 text)",
                seq.join(" ")
            ),
        )
    })
}

/// Reads, validates and loads a scene file and its meshes.
pub fn load_scene(path: &Path) -> Result<Scene> {
    let bytes = std::fs::read(path).map_err(|e| Error::input(path, None, format!("cannot read scene file: {e}")))?;
    parse_scene(decode_utf8(path, &bytes)?, path)
}

/// Parses scene TOML `text`; `path` names the file in errors and anchors relative mesh paths.
pub fn parse_scene(text: &str, path: &Path) -> Result<Scene> {
    let c = Check::new(path, text);
    let file: SceneFile = toml::from_str(text).map_err(|e| c.toml_error(&e))?;
    let base = path.parent().unwrap_or(Path::new("."));

    let camera = Camera {
        position: c.point("camera.position", file.camera.position)?,
        target: c.point("camera.target", file.camera.target)?,
        fov_y_deg: c.finite("camera.fov_y_deg", file.camera.fov_y_deg)?,
        size: file.camera.size,
    };
    if !(1.0..=170.0).contains(&camera.fov_y_deg) {
        return c.fail("camera.fov_y_deg", format!("must be in [1, 170] degrees, got {}", camera.fov_y_deg));
    }
    for (i, s) in camera.size.iter().enumerate() {
        c.range_u32(&format!("camera.size[{i}]"), *s, 1, 16384)?;
    }
    if camera.position.distance(camera.target) < 1e-6 {
        return c.fail("camera.target", "must differ from camera.position");
    }
    if (camera.target - camera.position).normalize().cross(Vec3::Y).length() < 1e-4 {
        return c.fail("camera.target", "the view direction must not be vertical (+Y is up)");
    }

    let l = &file.light;
    let kind_name = l.kind.as_str();
    // The kind first: what is missing or misplaced depends on it.
    if !matches!(kind_name, "spot" | "point" | "directional") {
        return c.fail("light.kind", format!("must be \"spot\", \"point\" or \"directional\", got \"{kind_name}\""));
    }
    if kind_name == "directional" {
        for (given, name) in [
            (l.position.is_some(), "position"),
            (l.target.is_some(), "target"),
            (l.cutoff_deg.is_some(), "cutoff_deg"),
            (l.intensity.is_some(), "intensity"),
        ] {
            if given {
                return c.fail(
                    &format!("light.{name}"),
                    "is not for a directional light (it has `direction` and `irradiance`)",
                );
            }
        }
    } else if matches!(kind_name, "point" | "spot") {
        for (given, name) in [(l.direction.is_some(), "direction"), (l.irradiance.is_some(), "irradiance")] {
            if given {
                return c.fail(
                    &format!("light.{name}"),
                    format!("is for directional lights only; this light is `{kind_name}`"),
                );
            }
        }
    }
    // The values are checked by the model's rules (`Light::check`, `Medium::check`), shared
    // with the host's handle API; here only what is missing or misplaced.
    let position = match (kind_name, l.position) {
        ("directional", _) => Vec3::ZERO,
        (_, Some(p)) => Vec3::from(p),
        (_, None) => return c.fail("light", format!("missing field `position` (a {kind_name} light needs one)")),
    };
    let kind = match file.light.kind.as_str() {
        "point" => {
            if file.light.target.is_some() || file.light.cutoff_deg.is_some() {
                return c
                    .fail("light.kind", "`target` and `cutoff_deg` are for spot lights only; this light is `point`");
            }
            LightKind::Point
        }
        "spot" => {
            let Some(target) = file.light.target else { return c.fail("light.target", "a spot light needs a target") };
            let Some(cutoff) = file.light.cutoff_deg else {
                return c.fail("light.cutoff_deg", "a spot light needs a cone half-angle");
            };
            LightKind::Spot { target: Vec3::from(target), cutoff_deg: cutoff }
        }
        "directional" => {
            let Some(direction) = l.direction else {
                return c.fail("light", "missing field `direction` (where a directional light travels)");
            };
            // Any non-zero direction: normalised here (the model takes a unit vector).
            LightKind::Directional { direction: c.axis("light.direction", direction)? }
        }
        other => {
            return c.fail("light.kind", format!("must be \"spot\", \"point\" or \"directional\", got \"{other}\""))
        }
    };
    let intensity = match (&kind, l.intensity, l.irradiance) {
        (LightKind::Directional { .. }, _, Some(e)) => Vec3::from(e),
        (LightKind::Directional { .. }, _, None) => {
            return c.fail("light", "missing field `irradiance` (W/m², RGB, of a directional light)")
        }
        (_, Some(i), _) => Vec3::from(i),
        (_, None, _) => return c.fail("light", "missing field `intensity`"),
    };
    let light = Light { kind, position, intensity, shadow_map_size: file.light.shadow_map_size };
    c.at(light.check())?;

    let medium = Medium {
        sigma_a: Vec3::from(file.medium.sigma_a),
        sigma_s: Vec3::from(file.medium.sigma_s),
        phase: match file.medium.phase {
            PhaseFile::Isotropic => Phase::Isotropic,
            PhaseFile::HenyeyGreenstein(g) => Phase::HenyeyGreenstein(g),
        },
        bounds: file.medium.bounds.as_ref().map(|b| FogBox { min: Vec3::from(b.min), max: Vec3::from(b.max) }),
    };
    c.at(medium.check())?;
    if matches!(light.kind, LightKind::Directional { .. }) && medium.bounds.is_none() {
        return c.fail(
            "light.kind",
            "a directional light needs a bounded medium: give `[medium] bounds = { min = [..], max = [..] }` \
             (sunlight through a medium filling all space would cross infinitely much of it)",
        );
    }

    let timeline = Timeline {
        fps: c.range("timeline.fps", file.timeline.fps, MIN_FPS, MAX_FPS, " frames/s", WHY_FPS)?,
        frames: c.range_u32("timeline.frames", file.timeline.frames, 1, MAX_FRAMES)?,
    };
    let render = RenderSettings {
        march_step: c.positive("render.march_step", file.render.march_step)?,
        max_samples: c.range_u32("render.max_samples", file.render.max_samples, 1, 65536)?,
        exposure: c.positive("render.exposure", file.render.exposure)?,
    };
    c.range("render.exposure", render.exposure, MIN_EXPOSURE, MAX_EXPOSURE, "", WHY_EXPOSURE)?;
    // Time of the last frame: how far a linear motion gets.
    let last_time = (timeline.frames - 1) as f64 / timeline.fps as f64;
    let ceiling = super::loaders::MAX_TRIANGLES_CEILING as u64;
    if !(1..=ceiling).contains(&file.render.max_triangles) {
        return c.fail("render.max_triangles", format!("must be in 1..={ceiling}, got {}", file.render.max_triangles));
    }
    // Fits: at most 2^28.
    let max_triangles = file.render.max_triangles as usize;
    let mut scene_triangles = 0usize;

    if file.objects.is_empty() {
        return c.fail("object", "a scene needs at least one [[object]]");
    }
    let mut meshes: HashMap<String, Arc<Mesh>> = HashMap::new();
    let mut objects = Vec::with_capacity(file.objects.len());
    for (i, o) in file.objects.into_iter().enumerate() {
        let f = |name: &str| format!("object[{i}].{name}");
        if objects.iter().any(|p: &Object| p.name == o.name) {
            return c.fail(&f("name"), format!("duplicate object name \"{}\"", o.name));
        }
        let albedo = c.range3(&f("albedo"), o.albedo, 0.0, 1.0, "", "energy conservation")?;
        // What is left of the scene's triangle budget is this mesh's budget.
        let left = max_triangles - scene_triangles;
        let over_budget = |n: u64| {
            c.fail::<()>(
                &f("mesh"),
                format!(
                    "{n} triangles, which with the {scene_triangles} of the objects before it exceed the scene's \
                     triangle budget of {max_triangles} (raise `max_triangles` in [render], up to {ceiling})"
                ),
            )
        };
        let mesh = match &o.mesh {
            toml::Value::String(p) if p.is_empty() => {
                return c.fail(
                    &f("mesh"),
                    "the mesh path is empty (give a mesh file, or a table like { builtin = \"box\" })",
                )
            }
            toml::Value::String(p) => {
                let full: PathBuf = base.join(p);
                let key = full.to_string_lossy().into_owned();
                match meshes.get(&key) {
                    Some(m) => m.clone(),
                    None => {
                        let limits = super::loaders::MeshLimits::with_max_triangles(left);
                        let m = Arc::new(super::loaders::load_mesh_with_limits(&full, &limits)?);
                        meshes.insert(key, m.clone());
                        m
                    }
                }
            }
            toml::Value::Table(t) => {
                let shape = builtin_shape(&c, &f("mesh"), t)?;
                // Counted before it is built: a 4096 x 4096 torus is 33M triangles.
                if shape.triangle_count() > left as u64 {
                    over_budget(shape.triangle_count())?;
                }
                Arc::new(shape.mesh())
            }
            other => {
                return c.fail(
                    &f("mesh"),
                    format!(
                        "must be a mesh file path string or a builtin table like \
                         {{ builtin = \"sphere\", radius = 1.0 }}, got {}",
                        describe(other)
                    ),
                )
            }
        };
        // Instances count too: every object has its own vertex and index buffers.
        if mesh.triangles.len() > left {
            over_budget(mesh.triangles.len() as u64)?;
        }
        scene_triangles += mesh.triangles.len();
        let transform = Transform {
            translate: c.point(&f("transform.translate"), o.transform.translate.unwrap_or([0.0; 3]))?,
            rotate_deg: c.angles(&f("transform.rotate_deg"), o.transform.rotate_deg.unwrap_or([0.0; 3]))?,
            scale: scale(&c, &f("transform.scale"), o.transform.scale.as_ref())?,
        };
        // A spin's or an orbit's axis, angular speed and point on the axis.
        let turning = |kind: &str, point_name: &str, axis, deg_per_s, point| -> Result<(Vec3, f32, Vec3)> {
            let g = |n: &str| f(&format!("motion.{kind}.{n}"));
            let axis = c.axis(&g("axis"), axis)?;
            let speed = c.range(&g("deg_per_s"), deg_per_s, -MAX_DEG_PER_S, MAX_DEG_PER_S, "°/s", WHY_DEG_PER_S)?;
            Ok((axis, speed, c.point(&g(point_name), point)?))
        };
        let motion = match o.motion {
            None => None,
            Some(MotionFile::Linear { velocity, duration_s }) => Some(Motion::Linear {
                velocity: c.range3(&f("motion.linear.velocity"), velocity, -MAX_SPEED, MAX_SPEED, " m/s", WHY_SPEED)?,
                duration_s: c.range_above(
                    &f("motion.linear.duration_s"),
                    duration_s,
                    0.0,
                    MAX_TIME_S,
                    " s",
                    WHY_TIME,
                )?,
            }),
            Some(MotionFile::Spin { axis, deg_per_s, pivot }) => {
                let (axis, deg_per_s, pivot) = turning("spin", "pivot", axis, deg_per_s, pivot)?;
                Some(Motion::Spin { axis, deg_per_s, pivot })
            }
            Some(MotionFile::Orbit { axis, deg_per_s, center }) => {
                let (axis, deg_per_s, center) = turning("orbit", "center", axis, deg_per_s, center)?;
                Some(Motion::Orbit { axis, deg_per_s, center })
            }
            Some(MotionFile::Keyframes(keys)) => {
                if keys.is_empty() {
                    return c.fail(&f("motion.keyframes"), "needs at least one keyframe");
                }
                let mut out: Vec<Keyframe> = Vec::with_capacity(keys.len());
                for (k, key) in keys.iter().enumerate() {
                    let g = |n: &str| f(&format!("motion.keyframes[{k}].{n}"));
                    let time_s = c.range(&g("time_s"), key.time_s, -MAX_TIME_S, MAX_TIME_S, " s", WHY_TIME)?;
                    if let Some(prev) = out.last() {
                        if time_s <= prev.time_s {
                            return c.fail(
                                &g("time_s"),
                                format!("keyframe times must increase, {time_s} ≤ {}", prev.time_s),
                            );
                        }
                    }
                    out.push(Keyframe {
                        time_s,
                        translate: c.point(&g("translate"), key.translate)?,
                        rotate_deg: c.angles(&g("rotate_deg"), key.rotate_deg)?,
                    });
                }
                Some(Motion::Keyframes(out))
            }
        };
        let object = Object { name: o.name, mesh, albedo, transform, motion, casts_shadows: o.casts_shadows };
        check_reach(&c, &f, &object, last_time)?;
        objects.push(object);
    }

    let name = file.name.unwrap_or_else(|| {
        path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "scene".into())
    });
    Ok(Scene { name, camera, light, medium, timeline, render, objects })
}

/// A transform's scale: a number (uniform) or an array of 3 numbers, each in
/// `[MIN_SCALE, MAX_SCALE]`.
fn scale(c: &Check, field: &str, v: Option<&toml::Value>) -> Result<Vec3> {
    let factor = |field: &str, v: &toml::Value| match number(v) {
        Some(x) => c.range(field, x, MIN_SCALE, MAX_SCALE, "", WHY_SCALE),
        None => c.fail(field, format!("must be a number, got {}", describe(v))),
    };
    match v {
        None => Ok(Vec3::ONE),
        Some(toml::Value::Array(a)) if a.len() == 3 => {
            let mut s = [0.0; 3];
            for (k, x) in a.iter().enumerate() {
                s[k] = factor(&format!("{field}[{k}]"), x)?;
            }
            Ok(Vec3::from(s))
        }
        Some(v @ (toml::Value::Integer(_) | toml::Value::Float(_))) => Ok(Vec3::splat(factor(field, v)?)),
        Some(other) => c.fail(
            field,
            format!("must be a number (uniform scale) or an array of 3 numbers (per axis), got {}", describe(other)),
        ),
    }
}

/// The built-in shapes and the parameters each takes.
const BUILTINS: [(&str, &[&str]); 5] = [
    ("plane", &["size"]),
    ("box", &["size"]),
    ("sphere", &["radius", "segments", "rings"]),
    ("torus", &["major_radius", "minor_radius", "segments", "sides"]),
    ("torus-knot", &["p", "q", "radius", "tube_radius", "segments", "sides"]),
];

fn builtin_shape(c: &Check, field: &str, t: &toml::Table) -> Result<Shape> {
    let fx = |n: &str| format!("{field}.{n}");
    let names = || BUILTINS.map(|(n, _)| format!("\"{n}\"")).join(", ");
    let kind = match t.get("builtin") {
        Some(toml::Value::String(k)) => k.as_str(),
        Some(other) => {
            return c.fail(&fx("builtin"), format!("must be a shape name ({}), got {}", names(), describe(other)))
        }
        None => {
            return c
                .fail(field, format!("a builtin mesh table needs `builtin = <shape>` with a shape among {}", names()))
        }
    };
    let Some((_, allowed)) = BUILTINS.iter().find(|(n, _)| *n == kind) else {
        return c.fail(&fx("builtin"), format!("unknown shape \"{kind}\" ({})", names()));
    };
    if let Some(k) = t.keys().find(|k| *k != "builtin" && !allowed.contains(&k.as_str())) {
        let message = if BUILTINS.iter().any(|(_, p)| p.contains(&k.as_str())) {
            format!("not a parameter of builtin \"{kind}\" (it takes: {})", allowed.join(", "))
        } else {
            format!("unknown field `{k}` in builtin mesh \"{kind}\", expected one of: builtin, {}", allowed.join(", "))
        };
        return c.fail(&fx(k), message);
    }
    // A length in (0, MAX_COORDINATE] m.
    let length = |n: &str, v: &toml::Value| match number(v) {
        Some(x) => c.range_above(&fx(n), x, 0.0, MAX_COORDINATE, " m", WHY_SIZE),
        None => c.fail(&fx(n), format!("must be a number (m), got {}", describe(v))),
    };
    let f32_or = |n: &str, d: f32| t.get(n).map_or(Ok(d), |v| length(n, v));
    // A count; its range per shape is checked by `Shape::validate`.
    let u32_or = |n: &str, d: u32| match t.get(n) {
        None => Ok(d),
        Some(toml::Value::Integer(i)) => u32::try_from(*i)
            .or_else(|_| c.fail(&fx(n), format!("must be a non-negative integer (at most {MAX_COUNT}), got {i}"))),
        Some(v) => c.fail(&fx(n), format!("must be an integer, got {}", describe(v))),
    };
    let size = |dims: usize, d: &[f32]| -> Result<Vec<f32>> {
        match t.get("size") {
            None => Ok(d.to_vec()),
            Some(toml::Value::Array(a)) if a.len() == dims => {
                a.iter().enumerate().map(|(k, v)| length(&format!("size[{k}]"), v)).collect()
            }
            Some(v) => c.fail(&fx("size"), format!("must be an array of {dims} numbers (m), got {}", describe(v))),
        }
    };
    let shape = match kind {
        "plane" => {
            let s = size(2, &[1.0, 1.0])?;
            Shape::Plane { size: [s[0], s[1]] }
        }
        "box" => {
            let s = size(3, &[1.0, 1.0, 1.0])?;
            Shape::Box { size: Vec3::new(s[0], s[1], s[2]) }
        }
        "sphere" => Shape::Sphere {
            radius: f32_or("radius", 0.5)?,
            segments: u32_or("segments", 48)?,
            rings: u32_or("rings", 24)?,
        },
        "torus" => Shape::Torus {
            major_radius: f32_or("major_radius", 0.5)?,
            minor_radius: f32_or("minor_radius", 0.2)?,
            segments: u32_or("segments", 48)?,
            sides: u32_or("sides", 24)?,
        },
        _ => Shape::TorusKnot {
            p: u32_or("p", 2)?,
            q: u32_or("q", 3)?,
            radius: f32_or("radius", 0.5)?,
            tube_radius: f32_or("tube_radius", 0.1)?,
            segments: u32_or("segments", 256)?,
            sides: u32_or("sides", 24)?,
        },
    };
    if let Err(e) = shape.validate() {
        return c.fail(field, e);
    }
    Ok(shape)
}

/// Checks that every vertex of `o` stays within ±[`MAX_COORDINATE`] on every axis at every frame
/// up to `last_time` (s). Each pose is bounded by a box around a centre: the mesh's bounds,
/// scaled and rotated, around the translation for a static object and both ends of a linear
/// motion (its extreme positions); the mesh's bounding sphere swept around the pivot or centre
/// for a spin or an orbit, and around each keyframe (whose rotations vary).
fn check_reach(c: &Check, f: &dyn Fn(&str) -> String, o: &Object, last_time: f64) -> Result<()> {
    if let Some(p) = o.mesh.positions.iter().find(|p| !p.is_finite()) {
        return c.fail(&f("mesh"), format!("has a vertex at {p}: positions must be finite"));
    }
    let scale = o.transform.scale.as_dvec3();
    // Object-space radius of the mesh's bounding sphere about its origin, scaled.
    let radius = o.mesh.positions.iter().map(|p| p.as_dvec3().length()).fold(0.0, f64::max) * scale.max_element();
    let sphere = DVec3::splat(radius);
    // Half-extent of the rest pose's world bounding box about the object origin.
    let (lo, hi) = o.mesh.bounds();
    let rotation = o.transform.rotation().as_dquat();
    let mut rest_box = DVec3::ZERO;
    for k in 0..8 {
        let corner = DVec3::new(
            if k & 1 == 0 { lo.x } else { hi.x } as f64,
            if k & 2 == 0 { lo.y } else { hi.y } as f64,
            if k & 4 == 0 { lo.z } else { hi.z } as f64,
        );
        rest_box = rest_box.max((rotation * (corner * scale)).abs());
    }
    let rest = o.transform.translate.as_dvec3();
    // (field at fault, which pose, centre, half-extent about it)
    let poses: Vec<(String, String, DVec3, DVec3)> = match &o.motion {
        None => vec![(f("transform"), "at rest".into(), rest, rest_box)],
        Some(Motion::Linear { velocity, duration_s }) => {
            let s = (*duration_s as f64).min(last_time);
            vec![
                (f("transform"), "at rest".into(), rest, rest_box),
                (
                    f("motion.linear"),
                    format!(
                        "at the far end of its motion (translate + velocity × {} s, the shorter of duration_s and \
                         the last frame's time)",
                        num64(s)
                    ),
                    rest + velocity.as_dvec3() * s,
                    rest_box,
                ),
            ]
        }
        Some(Motion::Spin { pivot, .. }) => {
            let p = pivot.as_dvec3();
            vec![(f("motion.spin"), "spinning about its pivot".into(), p, sphere + (rest - p).length())]
        }
        Some(Motion::Orbit { center, .. }) => {
            let p = center.as_dvec3();
            vec![(f("motion.orbit"), "orbiting its center".into(), p, sphere + (rest - p).length())]
        }
        Some(Motion::Keyframes(keys)) => keys
            .iter()
            .enumerate()
            .map(|(k, key)| {
                (
                    f(&format!("motion.keyframes[{k}].translate")),
                    "at this keyframe".into(),
                    key.translate.as_dvec3(),
                    sphere,
                )
            })
            .collect(),
    };
    for (field, pose, centre, extent) in poses {
        for (axis, name) in ["x", "y", "z"].iter().enumerate() {
            let reach = centre[axis].abs() + extent[axis];
            if reach.is_nan() || reach > MAX_COORDINATE as f64 {
                return c.fail(
                    &field,
                    format!(
                        "{pose}, the object's mesh reaches |{name}| = {} m (centre {name} = {} m, mesh extent {} m); \
                         every point of the scene must stay in [{}, {}] m at every frame ({WHY_COORDINATE})",
                        num64(reach),
                        num64(centre[axis]),
                        num64(extent[axis]),
                        num(-MAX_COORDINATE),
                        num(MAX_COORDINATE)
                    ),
                );
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = concat!(
        include_str!("../../tests/data/scene-head.toml"),
        r#"
[[object]]
name = "ball"
mesh = { builtin = "sphere", radius = 0.5 }
motion = { spin = { axis = [0.0, 2.0, 0.0], deg_per_s = 10.0, pivot = [0.0, 0.0, 0.0] } }
"#
    );

    fn err(text: &str) -> String {
        match parse_scene(text, Path::new("scenes/test.toml")) {
            Ok(_) => panic!("expected an error"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn a_good_scene_parses_with_defaults() {
        let s = parse_scene(GOOD, Path::new("scenes/test.toml")).unwrap();
        assert_eq!(s.name, "test");
        assert_eq!(s.timeline.frames, 90);
        assert_eq!(s.light.shadow_map_size, 1024);
        assert_eq!(s.objects[0].mesh.triangles.len(), 2 * 48 * 23);
        // Axes are normalised on load.
        assert!(matches!(s.objects[0].motion, Some(Motion::Spin { axis, .. }) if (axis.length() - 1.0).abs() < 1e-6));
    }

    #[test]
    fn bad_values_name_the_file_and_the_field() {
        let e = err(&GOOD.replace("sigma_s = [0.1, 0.1, 0.1]", "sigma_s = [0.1, -0.1, 0.1]"));
        assert!(e.contains("scenes/test.toml") && e.contains("medium.sigma_s[1]") && e.contains("[0, 1e4]"), "{e}");
        let e = err(&GOOD.replace("fov_y_deg = 50.0", "fov_y_deg = nan"));
        assert!(e.contains("camera.fov_y_deg") && e.contains("finite"), "{e}");
        let e = err(&GOOD.replace("cutoff_deg = 30.0", "cutoff_deg = 89.0"));
        assert!(e.contains("light.cutoff_deg"), "{e}");
        let e = err(&GOOD.replace("radius = 0.5 }", "radius = 0.5, rings = 1 }"));
        assert!(e.contains("object[0].mesh"), "{e}");
        let e = err(&GOOD.replace("radius = 0.5 }", "radius = 0.5, sides = 4 }"));
        assert!(e.contains("object[0].mesh.sides") && e.contains("not a parameter"), "{e}");
        let e = err(&GOOD.replace("axis = [0.0, 2.0, 0.0]", "axis = [0.0, 0.0, 0.0]"));
        assert!(e.contains("object[0].motion.spin.axis"), "{e}");
        let e = err(&GOOD.replace("kind = \"spot\"", "kind = \"area\""));
        assert!(e.contains("light.kind") && e.contains("area"), "{e}");
    }

    #[test]
    fn fog_box_bounds_parse_and_are_checked() {
        let with =
            |b: &str| GOOD.replace("sigma_s = [0.1, 0.1, 0.1]", &format!("sigma_s = [0.1, 0.1, 0.1]\nbounds = {b}"));
        let s = parse_scene(&with("{ min = [-1.0, 0.0, -2.0], max = [1.0, 3.0, 2.0] }"), Path::new("t.toml")).unwrap();
        assert_eq!(s.medium.bounds, Some(FogBox { min: Vec3::new(-1.0, 0.0, -2.0), max: Vec3::new(1.0, 3.0, 2.0) }));
        assert_eq!(parse_scene(GOOD, Path::new("t.toml")).unwrap().medium.bounds, None);
        let e = err(&with("{ min = [-1.0, 0.0, -2.0], max = [1.0, 0.0, 2.0] }"));
        assert!(e.contains("medium.bounds.max[1]") && e.contains("greater than") && e.contains("line 18"), "{e}");
        let e = err(&with("{ min = [-1.0, 0.0, -2e7], max = [1.0, 3.0, 2.0] }"));
        assert!(e.contains("medium.bounds.min[2]") && e.contains("[-1e6, 1e6]"), "{e}");
        let e = err(&with("{ min = [-1.0, nan, -2.0], max = [1.0, 3.0, 2.0] }"));
        assert!(e.contains("medium.bounds.min[1]") && e.contains("finite"), "{e}");
        let e = err(&with("{ min = [-1.0, 0.0, -2.0] }"));
        assert!(e.contains("max"), "{e}");
        let e = err(&with("{ min = [-1.0, 0.0, -2.0], max = [1.0, 3.0, 2.0], centre = [0.0, 0.0, 0.0] }"));
        assert!(e.contains("centre"), "{e}");
    }

    #[test]
    fn directional_lights_parse_and_need_a_fog_box() {
        let sun = GOOD.replace(
            "kind = \"spot\"\nposition = [-2.0, 3.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\ncutoff_deg = 30.0\nintensity = [10.0, 10.0, 10.0]",
            "kind = \"directional\"\ndirection = [2.0, -1.0, 0.0]\nirradiance = [3.0, 2.0, 1.0]",
        );
        assert_ne!(sun, GOOD);
        let boxed = sun.replace(
            "sigma_s = [0.1, 0.1, 0.1]",
            "sigma_s = [0.1, 0.1, 0.1]\nbounds = { min = [-1.0, 0.0, -2.0], max = [1.0, 3.0, 2.0] }",
        );
        let s = parse_scene(&boxed, Path::new("t.toml")).unwrap();
        let d = Vec3::new(2.0, -1.0, 0.0).normalize();
        assert!(matches!(s.light.kind, LightKind::Directional { direction } if (direction - d).length() < 1e-6));
        assert_eq!(s.light.intensity, Vec3::new(3.0, 2.0, 1.0));
        let e = err(&sun);
        assert!(e.contains("light.kind") && e.contains("bounded medium"), "{e}");
        let e =
            err(&boxed
                .replace("irradiance = [3.0, 2.0, 1.0]", "irradiance = [3.0, 2.0, 1.0]\nposition = [0.0, 1.0, 0.0]"));
        assert!(e.contains("light.position") && e.contains("not for a directional light"), "{e}");
        let e = err(&boxed.replace("irradiance = [3.0, 2.0, 1.0]", "intensity = [3.0, 2.0, 1.0]"));
        assert!(e.contains("light.intensity") && e.contains("not for a directional light"), "{e}");
        let e = err(&boxed.replace("direction = [2.0, -1.0, 0.0]", "direction = [0.0, 0.0, 0.0]"));
        assert!(e.contains("light.direction") && e.contains("non-zero"), "{e}");
        let e = err(&boxed.replace("irradiance = [3.0, 2.0, 1.0]", "irradiance = [3.0, -2.0, 1.0]"));
        assert!(e.contains("light.irradiance[1]") && e.contains("W/m²"), "{e}");
        let e = err(&boxed.replace("direction = [2.0, -1.0, 0.0]\n", ""));
        assert!(e.contains("missing field `direction`"), "{e}");
        let e = err(&GOOD
            .replace("intensity = [10.0, 10.0, 10.0]", "intensity = [10.0, 10.0, 10.0]\ndirection = [0.0, -1.0, 0.0]"));
        assert!(e.contains("light.direction") && e.contains("directional lights only"), "{e}");
    }

    #[test]
    fn an_unknown_light_kind_is_named_before_missing_fields() {
        // Issue 24: without a position, `kind = "sun"` said "missing field `position` (a sun
        // light needs one)", as if "sun" were a kind. The kind is checked first now.
        let head = "kind = \"spot\"\nposition = [-2.0, 3.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\ncutoff_deg = 30.0\n";
        for rest in ["", "direction = [0.0, -1.0, 0.0]\n", "position = [0.0, 1.0, 0.0]\n"] {
            let e = err(&GOOD.replace(head, &format!("kind = \"sun\"\n{rest}")));
            assert!(e.contains("light.kind") && e.contains("\"sun\""), "{e}");
            assert!(e.contains("\"spot\", \"point\" or \"directional\""), "{e}");
            assert!(!e.contains("missing field"), "{e}");
        }
    }

    #[test]
    fn a_leading_byte_order_mark_is_skipped() {
        // Issue 24: a scene file saved with a UTF-8 byte order mark (as some Windows editors do).
        let plain = parse_scene(GOOD, Path::new("scenes/test.toml")).unwrap();
        let marked = format!("\u{feff}{GOOD}");
        let s = parse_scene(&marked, Path::new("scenes/test.toml")).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((s.name.as_str(), s.objects.len(), s.camera.size), (plain.name.as_str(), 1, plain.camera.size));
        // Read from a file, too; and errors still give the file's own line numbers: the unknown
        // key is on line 6, as without the mark.
        let dir = crate::scene::loaders::test_util::temp_dir("bom-scene");
        let path = dir.join("bom.toml");
        std::fs::write(&path, &marked).unwrap();
        assert_eq!(load_scene(&path).unwrap_or_else(|e| panic!("{e}")).objects.len(), 1);
        let e = err(&marked.replace("fov_y_deg = 50.0", "fov_y_deg = 50.0\nfov_x_deg = 20.0"));
        assert!(e.contains("line 6") && e.contains("fov_x_deg"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn unknown_fields_and_syntax_errors_give_the_line() {
        // GOOD starts with a newline: `fov_y_deg` is on line 5, the unknown key on line 6.
        let e = err(&GOOD.replace("fov_y_deg = 50.0", "fov_y_deg = 50.0\nfov_x_deg = 20.0"));
        assert!(e.contains("scenes/test.toml") && e.contains("line 6") && e.contains("fov_x_deg"), "{e}");
        let e = err(&GOOD.replace("size = [64, 36]", "size = [64, 36"));
        assert!(e.contains("line "), "{e}");
    }

    #[test]
    fn an_empty_mesh_path_says_so() {
        let e = err(&GOOD.replace("{ builtin = \"sphere\", radius = 0.5 }", "\"\""));
        // Was "scenes/: unsupported mesh file extension".
        assert!(e.contains("object[0].mesh") && e.contains("the mesh path is empty"), "{e}");
    }

    #[test]
    fn the_triangle_budget_is_scene_wide_and_set_in_render() {
        // The sphere has 2 x 48 x 23 = 2208 triangles.
        let e = err(&GOOD.replace("[[object]]", "[render]\nmax_triangles = 2207\n\n[[object]]"));
        assert!(e.contains("object[0].mesh") && e.contains("2208 triangles") && e.contains("budget of 2207"), "{e}");
        assert!(e.contains("max_triangles"), "{e}");
        let fits = GOOD.replace("[[object]]", "[render]\nmax_triangles = 2208\n\n[[object]]");
        parse_scene(&fits, Path::new("scenes/test.toml")).unwrap();
        // A second object with the same sphere: 4416 in the scene, over 4415.
        let second = "\n[[object]]\nname = \"ball2\"\nmesh = { builtin = \"sphere\", radius = 0.5 }\n";
        let two = format!("{}{second}", GOOD.replace("[[object]]", "[render]\nmax_triangles = 4415\n\n[[object]]"));
        let e = err(&two);
        assert!(e.contains("object[1].mesh") && e.contains("with the 2208 of the objects before it"), "{e}");
        // A builtin is counted before it is built: 4096 x 4096 x 2 = 33.5M triangles.
        let big = GOOD.replace("radius = 0.5 }", "radius = 0.5, segments = 4096, rings = 4096 }");
        let e = err(&big);
        assert!(e.contains(&format!("budget of {}", crate::scene::loaders::DEFAULT_MAX_TRIANGLES)), "{e}");
        let e = err(&GOOD.replace("[[object]]", "[render]\nmax_triangles = 0\n\n[[object]]"));
        assert!(e.contains("render.max_triangles") && e.contains("1..=268435456"), "{e}");
    }

    #[test]
    fn a_missing_mesh_file_names_it() {
        let e = err(&GOOD.replace("{ builtin = \"sphere\", radius = 0.5 }", "\"meshes/nope.obj\""));
        assert!(e.contains("nope.obj"), "{e}");
    }
}
