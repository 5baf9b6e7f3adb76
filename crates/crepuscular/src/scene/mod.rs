//! The scene model: camera, one light, a homogeneous medium, objects with rigid motions.
//!
//! A [`Scene`] is what a TOML scene file (see [`file`]) or a built-in scene ([`builtin`])
//! describes, already validated and with meshes loaded. Everything time-dependent is a pure
//! function of the frame index ([`Scene::world_from_object`]), so any frame can be rendered
//! alone and every run is deterministic.

pub mod builtin;
pub mod file;
pub mod loaders;
pub mod mesh;
pub mod motion;
pub mod shapes;

use std::sync::Arc;

use glam::{Mat4, Vec3};

pub use mesh::Mesh;
pub use motion::Motion;

/// A pinhole camera.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// Eye position (m).
    pub position: Vec3,
    /// Point looked at (m).
    pub target: Vec3,
    /// Vertical field of view (degrees).
    pub fov_y_deg: f32,
    /// Image size in pixels `[width, height]`.
    pub size: [u32; 2],
}

impl Camera {
    /// `view_from_world`: right-handed look-at with +Y up.
    pub fn view_from_world(&self) -> Mat4 {
        Mat4::look_at_rh(self.position, self.target, Vec3::Y)
    }
    /// Perspective projection to wgpu clip space with reversed Z and an infinite far plane:
    /// depth 1 at the near plane `near`, falling as `near / z` towards 0 at infinity. A float
    /// depth buffer then keeps about the same relative precision at every distance, so no far
    /// plane has to enclose the scene (one far-away object used to stretch it until depth
    /// precision collapsed).
    pub fn clip_from_view(&self, near: f32) -> Mat4 {
        let aspect = self.size[0] as f32 / self.size[1] as f32;
        Mat4::perspective_infinite_reverse_rh(self.fov_y_deg.to_radians(), aspect, near)
    }

    /// World-space vectors `(right·tan·aspect, up·tan, forward)` (`tan` of half the vertical
    /// field of view): the ray through normalised device coordinates `(x, y)` points along
    /// `x·right' + y·up' + forward`. Independent of any depth range, unlike an inverse
    /// projection.
    pub fn ray_basis(&self) -> [Vec3; 3] {
        let aspect = self.size[0] as f32 / self.size[1] as f32;
        let tan = (0.5 * self.fov_y_deg.to_radians()).tan();
        let forward = (self.target - self.position).normalize();
        let right = forward.cross(Vec3::Y).normalize();
        let up = right.cross(forward);
        [right * (tan * aspect), up * tan, forward]
    }
}

/// The light's emission geometry.
#[derive(Clone, Debug, PartialEq)]
pub enum LightKind {
    /// Omnidirectional point light (cube shadow map).
    Point,
    /// Point light emitting only inside a hard cone (one perspective shadow map).
    Spot {
        /// Point the cone axis goes through.
        target: Vec3,
        /// Cone half-angle (degrees), in (0, 90).
        cutoff_deg: f32,
    },
}

/// The single light of a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    /// Point or spot.
    pub kind: LightKind,
    /// Position (m).
    pub position: Vec3,
    /// Radiant intensity `I0` (W/sr), RGB.
    pub intensity: Vec3,
    /// Shadow-map resolution per face (texels).
    pub shadow_map_size: u32,
}

impl Light {
    /// Unit cone axis of a spot light.
    pub fn spot_axis(&self) -> Option<Vec3> {
        match &self.kind {
            LightKind::Spot { target, .. } => Some((*target - self.position).normalize()),
            LightKind::Point => None,
        }
    }
}

/// Phase function of the medium.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Phase {
    /// `1/(4π)`.
    Isotropic,
    /// Henyey–Greenstein with asymmetry `g` in (-1, 1).
    HenyeyGreenstein(f32),
}

/// A homogeneous participating medium filling all space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Medium {
    /// Absorption coefficient `σa` (1/m), RGB.
    pub sigma_a: Vec3,
    /// Scattering coefficient `σs` (1/m), RGB.
    pub sigma_s: Vec3,
    /// Phase function.
    pub phase: Phase,
}

impl Medium {
    /// Extinction `σt = σa + σs`.
    pub fn sigma_t(&self) -> Vec3 {
        self.sigma_a + self.sigma_s
    }
}

/// Ray-marching and output settings that belong to the scene (the renderer may override them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Distance between ray-march samples (m); the same spacing for every method.
    pub march_step: f32,
    /// Upper bound on samples per ray (guards very long rays).
    pub max_samples: u32,
    /// Exposure multiplier applied before tone mapping.
    pub exposure: f32,
}

/// Animation timing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timeline {
    /// Frames per second (time of frame k is k / fps).
    pub fps: f32,
    /// Number of frames.
    pub frames: u32,
}

/// Object-to-world placement: scale, then rotate (X, then Y, then Z, degrees), then translate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Translation (m).
    pub translate: Vec3,
    /// Euler angles (degrees), applied X, then Y, then Z.
    pub rotate_deg: Vec3,
    /// Per-axis scale.
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self { translate: Vec3::ZERO, rotate_deg: Vec3::ZERO, scale: Vec3::ONE }
    }
}

impl Transform {
    /// The rotation part.
    pub fn rotation(&self) -> glam::Quat {
        let r = self.rotate_deg * (std::f32::consts::PI / 180.0);
        glam::Quat::from_euler(glam::EulerRot::ZYX, r.z, r.y, r.x)
    }
    /// `world_from_object`.
    pub fn matrix(&self) -> Mat4 {
        Mat4::from_scale_rotation_translation(self.scale, self.rotation(), self.translate)
    }
}

/// One object: a mesh, a material, a placement and an optional motion.
#[derive(Clone, Debug)]
pub struct Object {
    /// Name (unique within the scene).
    pub name: String,
    /// The mesh (shared between objects that use the same file).
    pub mesh: Arc<Mesh>,
    /// Lambertian albedo, RGB in [0, 1].
    pub albedo: Vec3,
    /// Rest placement.
    pub transform: Transform,
    /// Motion over time; `None` for static objects.
    pub motion: Option<Motion>,
    /// Whether it occludes the light (casts shadows and shadow volumes).
    pub casts_shadows: bool,
}

/// A complete, validated scene.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Scene name (file stem or built-in name).
    pub name: String,
    /// The camera.
    pub camera: Camera,
    /// The light.
    pub light: Light,
    /// The medium.
    pub medium: Medium,
    /// Timing.
    pub timeline: Timeline,
    /// Sampling and exposure.
    pub render: RenderSettings,
    /// Objects, static and moving.
    pub objects: Vec<Object>,
}

impl Scene {
    /// Time of frame `frame` (s).
    pub fn time(&self, frame: u32) -> f32 {
        frame as f32 / self.timeline.fps
    }

    /// `world_from_object` of object `index` at frame `frame`.
    pub fn world_from_object(&self, index: usize, frame: u32) -> Mat4 {
        let object = &self.objects[index];
        match &object.motion {
            None => object.transform.matrix(),
            Some(m) => m.world_from_object(&object.transform, self.time(frame)),
        }
    }

    /// Total triangle count.
    pub fn triangle_count(&self) -> usize {
        self.objects.iter().map(|o| o.mesh.triangles.len()).sum()
    }

    /// Whether any object moves.
    pub fn has_motion(&self) -> bool {
        self.objects.iter().any(|o| o.motion.is_some())
    }
}
