//! TOML scene files: parsing, validation, mesh loading.
//!
//! Every field is documented in README.md ("Scene format"). Unknown fields are errors (a typo
//! must not be silently ignored), every number must be finite, and impossible values (negative
//! σ, a cone wider than a shadow map can hold, zero scale) are rejected with the field's path.
//! Mesh paths are relative to the scene file.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Vec3;
use serde::Deserialize;

use super::motion::Keyframe;
use super::shapes::Shape;
use super::{
    Camera, Light, LightKind, Medium, Mesh, Motion, Object, Phase, RenderSettings, Scene, Timeline, Transform,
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
    position: [f32; 3],
    target: Option<[f32; 3]>,
    cutoff_deg: Option<f32>,
    intensity: [f32; 3],
    #[serde(default = "default_shadow_map_size")]
    shadow_map_size: u32,
}
fn default_shadow_map_size() -> u32 {
    1024
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MediumFile {
    sigma_a: [f32; 3],
    sigma_s: [f32; 3],
    #[serde(default)]
    phase: PhaseFile,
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
    30.0
}
fn default_frames() -> u32 {
    90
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
    0.05
}
fn default_max_samples() -> u32 {
    1024
}
fn default_exposure() -> f32 {
    1.0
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
    mesh: MeshFile,
    #[serde(default = "default_albedo")]
    albedo: [f32; 3],
    #[serde(default)]
    transform: TransformFile,
    motion: Option<MotionFile>,
    #[serde(default = "default_true")]
    casts_shadows: bool,
}
fn default_albedo() -> [f32; 3] {
    [0.8, 0.8, 0.8]
}
fn default_true() -> bool {
    true
}

#[derive(Deserialize)]
#[serde(untagged)]
enum MeshFile {
    Path(String),
    Builtin(BuiltinFile),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BuiltinFile {
    builtin: String,
    size: Option<toml::Value>,
    radius: Option<f32>,
    segments: Option<u32>,
    rings: Option<u32>,
    sides: Option<u32>,
    major_radius: Option<f32>,
    minor_radius: Option<f32>,
    tube_radius: Option<f32>,
    p: Option<u32>,
    q: Option<u32>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct TransformFile {
    translate: Option<[f32; 3]>,
    rotate_deg: Option<[f32; 3]>,
    scale: Option<ScaleFile>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum ScaleFile {
    Uniform(f32),
    PerAxis([f32; 3]),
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

/// Validation context: the file, for error messages.
struct Check<'a> {
    path: &'a Path,
}

impl Check<'_> {
    fn fail<T>(&self, field: &str, message: impl Into<String>) -> Result<T> {
        Err(Error::input(self.path, Some(format!("field `{field}`")), message))
    }
    fn finite(&self, field: &str, v: f32) -> Result<f32> {
        if v.is_finite() {
            Ok(v)
        } else {
            self.fail(field, format!("must be a finite number, got {v}"))
        }
    }
    fn vec3(&self, field: &str, v: [f32; 3]) -> Result<Vec3> {
        for (i, c) in v.iter().enumerate() {
            self.finite(&format!("{field}[{i}]"), *c)?;
        }
        Ok(Vec3::from(v))
    }
    fn non_negative3(&self, field: &str, v: [f32; 3]) -> Result<Vec3> {
        let v = self.vec3(field, v)?;
        for i in 0..3 {
            if v[i] < 0.0 {
                return self.fail(&format!("{field}[{i}]"), format!("must be ≥ 0, got {}", v[i]));
            }
        }
        Ok(v)
    }
    fn positive(&self, field: &str, v: f32) -> Result<f32> {
        if self.finite(field, v)? > 0.0 {
            Ok(v)
        } else {
            self.fail(field, format!("must be > 0, got {v}"))
        }
    }
    fn range_u32(&self, field: &str, v: u32, lo: u32, hi: u32) -> Result<u32> {
        if (lo..=hi).contains(&v) {
            Ok(v)
        } else {
            self.fail(field, format!("must be in {lo}..={hi}, got {v}"))
        }
    }
    fn axis(&self, field: &str, v: [f32; 3]) -> Result<Vec3> {
        let a = self.vec3(field, v)?;
        if a.length() < 1e-6 {
            return self.fail(field, "must be a non-zero vector");
        }
        Ok(a.normalize())
    }
}

/// Reads, validates and loads a scene file and its meshes.
pub fn load_scene(path: &Path) -> Result<Scene> {
    let text =
        std::fs::read_to_string(path).map_err(|e| Error::input(path, None, format!("cannot read scene file: {e}")))?;
    parse_scene(&text, path)
}

/// Parses scene TOML `text`; `path` names the file in errors and anchors relative mesh paths.
pub fn parse_scene(text: &str, path: &Path) -> Result<Scene> {
    let file: SceneFile = toml::from_str(text).map_err(|e| {
        let location = e.span().map(|s| {
            let line = text[..s.start.min(text.len())].matches('\n').count() + 1;
            format!("line {line}")
        });
        Error::input(path, location, e.message().to_string())
    })?;
    let c = Check { path };
    let base = path.parent().unwrap_or(Path::new("."));

    let camera = Camera {
        position: c.vec3("camera.position", file.camera.position)?,
        target: c.vec3("camera.target", file.camera.target)?,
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

    let position = c.vec3("light.position", file.light.position)?;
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
            let target = c.vec3("light.target", target)?;
            let cutoff = c.finite("light.cutoff_deg", cutoff)?;
            if !(1.0..=80.0).contains(&cutoff) {
                return c.fail(
                    "light.cutoff_deg",
                    format!("must be in [1, 80] degrees (one perspective shadow map), got {cutoff}"),
                );
            }
            if target.distance(position) < 1e-6 {
                return c.fail("light.target", "must differ from light.position");
            }
            LightKind::Spot { target, cutoff_deg: cutoff }
        }
        other => return c.fail("light.kind", format!("must be \"spot\" or \"point\", got \"{other}\"")),
    };
    let light = Light {
        kind,
        position,
        intensity: c.non_negative3("light.intensity", file.light.intensity)?,
        shadow_map_size: c.range_u32("light.shadow_map_size", file.light.shadow_map_size, 16, 8192)?,
    };

    let phase = match file.medium.phase {
        PhaseFile::Isotropic => Phase::Isotropic,
        PhaseFile::HenyeyGreenstein(g) => {
            let g = c.finite("medium.phase.henyey_greenstein", g)?;
            if g.abs() >= 0.99 {
                return c.fail("medium.phase.henyey_greenstein", format!("g must be in (-0.99, 0.99), got {g}"));
            }
            Phase::HenyeyGreenstein(g)
        }
    };
    let medium = Medium {
        sigma_a: c.non_negative3("medium.sigma_a", file.medium.sigma_a)?,
        sigma_s: c.non_negative3("medium.sigma_s", file.medium.sigma_s)?,
        phase,
    };

    let timeline = Timeline {
        fps: c.positive("timeline.fps", file.timeline.fps)?,
        frames: c.range_u32("timeline.frames", file.timeline.frames, 1, 1_000_000)?,
    };
    let render = RenderSettings {
        march_step: c.positive("render.march_step", file.render.march_step)?,
        max_samples: c.range_u32("render.max_samples", file.render.max_samples, 1, 65536)?,
        exposure: c.positive("render.exposure", file.render.exposure)?,
    };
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
        let albedo = c.non_negative3(&f("albedo"), o.albedo)?;
        if albedo.max_element() > 1.0 {
            return c.fail(&f("albedo"), format!("must be in [0, 1] (energy conservation), got {albedo}"));
        }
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
        let mesh = match o.mesh {
            MeshFile::Path(p) if p.is_empty() => {
                return c.fail(
                    &f("mesh"),
                    "the mesh path is empty (give a mesh file, or a table like { builtin = \"box\" })",
                )
            }
            MeshFile::Path(p) => {
                let full: PathBuf = base.join(&p);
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
            MeshFile::Builtin(b) => {
                let shape = builtin_shape(&c, &f("mesh"), &b)?;
                // Counted before it is built: a 4096 x 4096 torus is 33M triangles.
                if shape.triangle_count() > left as u64 {
                    over_budget(shape.triangle_count())?;
                }
                Arc::new(shape.mesh())
            }
        };
        // Instances count too: every object has its own vertex and index buffers.
        if mesh.triangles.len() > left {
            over_budget(mesh.triangles.len() as u64)?;
        }
        scene_triangles += mesh.triangles.len();
        let transform = Transform {
            translate: c.vec3(&f("transform.translate"), o.transform.translate.unwrap_or([0.0; 3]))?,
            rotate_deg: c.vec3(&f("transform.rotate_deg"), o.transform.rotate_deg.unwrap_or([0.0; 3]))?,
            scale: match o.transform.scale {
                None => Vec3::ONE,
                Some(ScaleFile::Uniform(s)) => Vec3::splat(c.positive(&f("transform.scale"), s)?),
                Some(ScaleFile::PerAxis(s)) => {
                    for (k, v) in s.iter().enumerate() {
                        c.positive(&f(&format!("transform.scale[{k}]")), *v)?;
                    }
                    Vec3::from(s)
                }
            },
        };
        let motion = match o.motion {
            None => None,
            Some(MotionFile::Linear { velocity, duration_s }) => Some(Motion::Linear {
                velocity: c.vec3(&f("motion.linear.velocity"), velocity)?,
                duration_s: c.positive(&f("motion.linear.duration_s"), duration_s)?,
            }),
            Some(MotionFile::Spin { axis, deg_per_s, pivot }) => Some(Motion::Spin {
                axis: c.axis(&f("motion.spin.axis"), axis)?,
                deg_per_s: c.finite(&f("motion.spin.deg_per_s"), deg_per_s)?,
                pivot: c.vec3(&f("motion.spin.pivot"), pivot)?,
            }),
            Some(MotionFile::Orbit { axis, deg_per_s, center }) => Some(Motion::Orbit {
                axis: c.axis(&f("motion.orbit.axis"), axis)?,
                deg_per_s: c.finite(&f("motion.orbit.deg_per_s"), deg_per_s)?,
                center: c.vec3(&f("motion.orbit.center"), center)?,
            }),
            Some(MotionFile::Keyframes(keys)) => {
                if keys.is_empty() {
                    return c.fail(&f("motion.keyframes"), "needs at least one keyframe");
                }
                let mut out: Vec<Keyframe> = Vec::with_capacity(keys.len());
                for (k, key) in keys.iter().enumerate() {
                    let g = |n: &str| f(&format!("motion.keyframes[{k}].{n}"));
                    let time_s = c.finite(&g("time_s"), key.time_s)?;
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
                        translate: c.vec3(&g("translate"), key.translate)?,
                        rotate_deg: c.vec3(&g("rotate_deg"), key.rotate_deg)?,
                    });
                }
                Some(Motion::Keyframes(out))
            }
        };
        objects.push(Object { name: o.name, mesh, albedo, transform, motion, casts_shadows: o.casts_shadows });
    }

    let name = file.name.unwrap_or_else(|| {
        path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "scene".into())
    });
    Ok(Scene { name, camera, light, medium, timeline, render, objects })
}

fn builtin_shape(c: &Check, field: &str, b: &BuiltinFile) -> Result<Shape> {
    let fx = |n: &str| format!("{field}.{n}");
    let f32_or = |n: &str, v: Option<f32>, d: f32| c.finite(&fx(n), v.unwrap_or(d));
    let unused = |allowed: &[&str]| -> Result<()> {
        let given = [
            ("size", b.size.is_some()),
            ("radius", b.radius.is_some()),
            ("segments", b.segments.is_some()),
            ("rings", b.rings.is_some()),
            ("sides", b.sides.is_some()),
            ("major_radius", b.major_radius.is_some()),
            ("minor_radius", b.minor_radius.is_some()),
            ("tube_radius", b.tube_radius.is_some()),
            ("p", b.p.is_some()),
            ("q", b.q.is_some()),
        ];
        for (n, g) in given {
            if g && !allowed.contains(&n) {
                return c.fail(
                    &fx(n),
                    format!("not a parameter of builtin \"{}\" (it takes: {})", b.builtin, allowed.join(", ")),
                );
            }
        }
        Ok(())
    };
    let size = |dims: usize, d: &[f32]| -> Result<Vec<f32>> {
        match &b.size {
            None => Ok(d.to_vec()),
            Some(toml::Value::Array(a)) if a.len() == dims => a
                .iter()
                .enumerate()
                .map(|(k, v)| match v {
                    toml::Value::Float(x) => c.finite(&fx(&format!("size[{k}]")), *x as f32),
                    toml::Value::Integer(x) => Ok(*x as f32),
                    _ => c.fail(&fx(&format!("size[{k}]")), "must be a number"),
                })
                .collect(),
            Some(_) => c.fail(&fx("size"), format!("must be an array of {dims} numbers")),
        }
    };
    let shape = match b.builtin.as_str() {
        "plane" => {
            unused(&["size"])?;
            let s = size(2, &[1.0, 1.0])?;
            Shape::Plane { size: [s[0], s[1]] }
        }
        "box" => {
            unused(&["size"])?;
            let s = size(3, &[1.0, 1.0, 1.0])?;
            Shape::Box { size: Vec3::new(s[0], s[1], s[2]) }
        }
        "sphere" => {
            unused(&["radius", "segments", "rings"])?;
            Shape::Sphere {
                radius: f32_or("radius", b.radius, 0.5)?,
                segments: b.segments.unwrap_or(48),
                rings: b.rings.unwrap_or(24),
            }
        }
        "torus" => {
            unused(&["major_radius", "minor_radius", "segments", "sides"])?;
            Shape::Torus {
                major_radius: f32_or("major_radius", b.major_radius, 0.5)?,
                minor_radius: f32_or("minor_radius", b.minor_radius, 0.2)?,
                segments: b.segments.unwrap_or(48),
                sides: b.sides.unwrap_or(24),
            }
        }
        "torus-knot" => {
            unused(&["p", "q", "radius", "tube_radius", "segments", "sides"])?;
            Shape::TorusKnot {
                p: b.p.unwrap_or(2),
                q: b.q.unwrap_or(3),
                radius: f32_or("radius", b.radius, 0.5)?,
                tube_radius: f32_or("tube_radius", b.tube_radius, 0.1)?,
                segments: b.segments.unwrap_or(256),
                sides: b.sides.unwrap_or(24),
            }
        }
        other => {
            return c.fail(&fx("builtin"), format!("unknown shape \"{other}\" (plane, box, sphere, torus, torus-knot)"))
        }
    };
    if let Err(e) = shape.validate() {
        return c.fail(field, e);
    }
    Ok(shape)
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
[camera]
position = [0.0, 1.0, 5.0]
target = [0.0, 1.0, 0.0]
fov_y_deg = 50.0
size = [64, 36]

[light]
kind = "spot"
position = [-2.0, 3.0, 0.0]
target = [0.0, 0.0, 0.0]
cutoff_deg = 30.0
intensity = [10.0, 10.0, 10.0]

[medium]
sigma_a = [0.01, 0.01, 0.01]
sigma_s = [0.1, 0.1, 0.1]

[[object]]
name = "ball"
mesh = { builtin = "sphere", radius = 0.5 }
motion = { spin = { axis = [0.0, 2.0, 0.0], deg_per_s = 10.0, pivot = [0.0, 0.0, 0.0] } }
"#;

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
        assert!(e.contains("scenes/test.toml") && e.contains("medium.sigma_s[1]") && e.contains("≥ 0"), "{e}");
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
