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
use super::lights;
use super::motion::motion;
use super::objects::{builtin_shape, check_object_reach, scale};
use super::{PhaseFile, SceneFile, WHY_EXPOSURE, WHY_FPS};
use crate::error::Result;
use crate::scene::{
    Camera, FogBox, Medium, Mesh, Object, Phase, RenderSettings, Scene, Timeline, Transform, MAX_EXPOSURE, MAX_FPS,
    MAX_FRAMES, MIN_EXPOSURE, MIN_FPS,
};

/// Parses scene TOML `text`; `path` names the file in errors and anchors relative mesh paths.
pub fn parse_scene(text: &str, path: &Path) -> Result<Scene> {
    let c = Check::new(path, text);
    let file: SceneFile =
        toml::from_str(text).map_err(|e| lights::mixed_tables(path, text).unwrap_or_else(|| c.toml_error(&e)))?;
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

    // Each light at rest (what is missing or misplaced, then its values); its motion once the
    // timeline is known.
    let mut lights = Vec::new();
    for (name, l) in lights::entries(&c, file.light)? {
        let light = lights::light(&c, &name, &l)?;
        lights.push((name, light, l.motion));
    }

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
    for (name, light, _) in &lights {
        lights::check_medium(&c, name, light, &medium)?;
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
    let lights = lights
        .into_iter()
        .map(|(name, light, m)| lights::with_motion(&c, &name, light, m, last_time))
        .collect::<Result<Vec<_>>>()?;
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
        let motion = o.motion.map(|m| motion(&c, &f, m)).transpose()?;
        let object = Object { name: o.name, mesh, albedo, transform, motion, casts_shadows: o.casts_shadows };
        check_object_reach(&c, &f, &object, last_time)?;
        objects.push(object);
    }

    let name = file.name.unwrap_or_else(|| {
        path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "scene".into())
    });
    Ok(Scene { name, camera, lights, medium, timeline, render, objects })
}
