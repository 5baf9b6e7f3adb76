//! [`parse_scene`]: a scene file's TOML deserialised, every field checked against its bounds
//! (each refusal placed in the file by [`Check`]), and the result turned into a [`Scene`], its
//! meshes loaded relative to the file.
//!
//! No paper: the scene format is ours (README, "Scene format").

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Vec3;

use super::check::{describe, Check};
use super::objects::{builtin_shape, check_reach, scale};
use super::{MotionFile, PhaseFile, SceneFile, WHY_DEG_PER_S, WHY_EXPOSURE, WHY_FPS, WHY_SPEED, WHY_TIME};
use crate::error::Result;
use crate::scene::motion::Keyframe;
use crate::scene::{
    Camera, FogBox, Light, LightKind, Medium, Mesh, Motion, Object, Phase, RenderSettings, Scene, Timeline, Transform,
    MAX_DEG_PER_S, MAX_EXPOSURE, MAX_FPS, MAX_FRAMES, MAX_SPEED, MAX_TIME_S, MIN_EXPOSURE, MIN_FPS,
};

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
    let light = Light { kind, position, intensity, shadow_map_size: file.light.shadow_map_size, volumetric: true };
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
    let ceiling = crate::scene::loaders::MAX_TRIANGLES_CEILING as u64;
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
                        let limits = crate::scene::loaders::MeshLimits::with_max_triangles(left);
                        let m = Arc::new(crate::scene::loaders::load_mesh_with_limits(&full, &limits)?);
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
    Ok(Scene { name, camera, lights: vec![light.into()], medium, timeline, render, objects })
}
