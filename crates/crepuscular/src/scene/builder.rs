//! Scenes in code: constructors with a scene file's defaults, for tests and programs that build
//! a [`Scene`] without writing TOML.
//!
//! `Scene::new(name, camera, light, medium)` starts with the file format's default timeline and
//! render settings and no objects; [`Scene::with_object`] adds [`Object::new`]s, whose chained
//! setters (`with_albedo`, `at`, `with_transform`, `moving`, `without_shadows`) default to what
//! an `[[object]]` table left out means. The values are the ones `scene::file` fills in for
//! missing fields, from the same constants. No validation is done (see the module docs of
//! [`super`], "Representable ranges"): a scene built here should respect the same bounds.

use std::sync::Arc;

use glam::Vec3;

use super::{
    Camera, FogBox, Light, LightKind, Medium, Mesh, Motion, Object, Phase, RenderSettings, Scene, Timeline, Transform,
};

/// Albedo of an object that does not give one (a file's `[[object]]` without `albedo`).
pub const DEFAULT_ALBEDO: Vec3 = Vec3::splat(0.8);
/// Shadow-map resolution per face of a light that does not give one (texels).
pub const DEFAULT_SHADOW_MAP_SIZE: u32 = 1024;

impl Default for Timeline {
    /// 90 frames at 30 frames/s.
    fn default() -> Self {
        Self { fps: 30.0, frames: 90 }
    }
}

impl Default for RenderSettings {
    /// A 0.05 m march step, at most 1024 samples per ray, exposure 1.
    fn default() -> Self {
        Self { march_step: 0.05, max_samples: 1024, exposure: 1.0 }
    }
}

impl Camera {
    /// A camera at `position` looking at `target` with a vertical field of view of `fov_y_deg`
    /// degrees, for images of `size` pixels.
    pub fn look_at(position: Vec3, target: Vec3, fov_y_deg: f32, size: [u32; 2]) -> Self {
        Self { position, target, fov_y_deg, size }
    }
}

impl Light {
    /// A spot light at `position` whose cone (half-angle `cutoff_deg`) points at `target`.
    pub fn spot(position: Vec3, target: Vec3, cutoff_deg: f32, intensity: Vec3) -> Self {
        Self {
            kind: LightKind::Spot { target, cutoff_deg },
            position,
            intensity,
            shadow_map_size: DEFAULT_SHADOW_MAP_SIZE,
            volumetric: true,
        }
    }

    /// A point light at `position`.
    pub fn point(position: Vec3, intensity: Vec3) -> Self {
        Self { kind: LightKind::Point, position, intensity, shadow_map_size: DEFAULT_SHADOW_MAP_SIZE, volumetric: true }
    }

    /// A directional light (the sun) travelling along `direction` (normalised here) with
    /// irradiance `irradiance` (W/m²); the scene's medium needs a fog box.
    pub fn directional(direction: Vec3, irradiance: Vec3) -> Self {
        Self {
            kind: LightKind::Directional { direction: direction.normalize() },
            position: Vec3::ZERO,
            intensity: irradiance,
            shadow_map_size: DEFAULT_SHADOW_MAP_SIZE,
            volumetric: true,
        }
    }

    /// This light lighting the surfaces only, adding no in-scattering.
    pub fn not_volumetric(self) -> Self {
        Self { volumetric: false, ..self }
    }

    /// This light with `size`² shadow-map texels per face.
    pub fn with_shadow_map_size(self, size: u32) -> Self {
        Self { shadow_map_size: size, ..self }
    }
}

impl Medium {
    /// An isotropically scattering medium.
    pub fn isotropic(sigma_a: Vec3, sigma_s: Vec3) -> Self {
        Self { sigma_a, sigma_s, phase: Phase::Isotropic, bounds: None }
    }

    /// This medium confined to the fog box from `min` to `max`.
    pub fn in_box(self, min: Vec3, max: Vec3) -> Self {
        Self { bounds: Some(FogBox { min, max }), ..self }
    }

    /// This medium with phase function `phase`.
    pub fn with_phase(self, phase: Phase) -> Self {
        Self { phase, ..self }
    }
}

impl Object {
    /// A static, shadow-casting object at the origin with the default albedo.
    pub fn new(name: impl Into<String>, mesh: impl Into<Arc<Mesh>>) -> Self {
        Self {
            name: name.into(),
            mesh: mesh.into(),
            albedo: DEFAULT_ALBEDO,
            transform: Transform::default(),
            motion: None,
            casts_shadows: true,
        }
    }

    /// This object with Lambertian albedo `albedo`.
    pub fn with_albedo(self, albedo: Vec3) -> Self {
        Self { albedo, ..self }
    }

    /// This object translated to `translate` (rotation and scale unchanged).
    pub fn at(self, translate: Vec3) -> Self {
        Self { transform: Transform { translate, ..self.transform }, ..self }
    }

    /// This object with rest placement `transform`.
    pub fn with_transform(self, transform: Transform) -> Self {
        Self { transform, ..self }
    }

    /// This object moving by `motion`.
    pub fn moving(self, motion: Motion) -> Self {
        Self { motion: Some(motion), ..self }
    }

    /// This object not occluding the light (a room's walls around the light, say).
    pub fn without_shadows(self) -> Self {
        Self { casts_shadows: false, ..self }
    }
}

impl Scene {
    /// A scene with no objects yet, the default timeline and render settings.
    pub fn new(name: impl Into<String>, camera: Camera, light: Light, medium: Medium) -> Self {
        Self {
            name: name.into(),
            camera,
            lights: vec![light.into()],
            medium,
            timeline: Timeline::default(),
            render: RenderSettings::default(),
            objects: Vec::new(),
        }
    }

    /// This scene with `light` added last.
    pub fn with_light(mut self, light: Light) -> Self {
        self.lights.push(light.into());
        self
    }

    /// This scene with its last light moving by `motion`.
    pub fn light_moving(mut self, motion: Motion) -> Self {
        if let Some(l) = self.lights.last_mut() {
            l.motion = Some(motion);
        }
        self
    }

    /// This scene with `object` added last.
    pub fn with_object(mut self, object: Object) -> Self {
        self.objects.push(object);
        self
    }

    /// This scene with ray-march samples `march_step` metres apart.
    pub fn with_march_step(mut self, march_step: f32) -> Self {
        self.render.march_step = march_step;
        self
    }

    /// This scene with at most `max_samples` ray-march samples per ray.
    pub fn with_max_samples(mut self, max_samples: u32) -> Self {
        self.render.max_samples = max_samples;
        self
    }
}

impl Transform {
    /// Translation `translate`, Euler angles `rotate_deg` (X, then Y, then Z), uniform scale
    /// `scale`.
    pub fn new(translate: Vec3, rotate_deg: Vec3, scale: f32) -> Self {
        Self { translate, rotate_deg, scale: Vec3::splat(scale) }
    }
}

impl From<super::shapes::Shape> for Arc<Mesh> {
    /// The shape's mesh (`Object::new("ball", Shape::Sphere { … })`).
    fn from(shape: super::shapes::Shape) -> Self {
        Arc::new(shape.mesh())
    }
}
