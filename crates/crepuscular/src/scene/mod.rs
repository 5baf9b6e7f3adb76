//! The scene model: camera, any number of lights (each possibly moving), a homogeneous medium,
//! objects with rigid motions.
//!
//! A [`Scene`] is what a TOML scene file (see [`mod@file`]) or a built-in scene ([`builtin`])
//! describes, already validated and with meshes loaded. Everything time-dependent is a pure
//! function of the frame index ([`Scene::world_from_object`]), so any frame can be rendered
//! alone and every run is deterministic.
//!
//! # Representable ranges
//!
//! The GPU works in `f32` (24-bit significand, largest value about 3.4e38). A scene file is
//! rejected, with the field, the value, the accepted range and the line, when a number is
//! outside the range below, because outside it the renderer's products and sums stop being
//! representable (NaN or infinity in the output) or lose all precision:
//!
//! - every world-space point of the scene: the camera, each light (its position and a spot's
//!   target), every object's vertices, at every frame of the timeline (motions included): `|x|, |y|, |z| ≤` [`MAX_COORDINATE`]. The
//!   renderer may rely on this bound (near/far planes, shadow-volume extrusion, light range).
//! - `σa`, `σs`: `[0,` [`MAX_SIGMA`]`]`; intensity: `[0,` [`MAX_INTENSITY`]`]`;
//! - `fps`: `[`[`MIN_FPS`]`,` [`MAX_FPS`]`]`, `frames`: `[1,` [`MAX_FRAMES`]`]`, hence every frame
//!   time is at most [`MAX_TIME_S`];
//! - keyframe times and `linear.duration_s`: at most [`MAX_TIME_S`] in magnitude; speeds at most
//!   [`MAX_SPEED`], angular speeds at most [`MAX_DEG_PER_S`], Euler angles at most
//!   [`MAX_ANGLE_DEG`]; scale factors in `[`[`MIN_SCALE`]`,` [`MAX_SCALE`]`]`; exposure in
//!   `[`[`MIN_EXPOSURE`]`,` [`MAX_EXPOSURE`]`]`.
//!
//! Scenes built in code (not from a file) are not checked; they should respect the same ranges.

pub mod builder;
pub mod builtin;
pub mod edges;
pub mod file;
pub mod loaders;
pub mod mesh;
pub mod motion;
pub mod rules;
pub mod shapes;

use std::sync::Arc;

use glam::{Mat4, Vec3};

pub use builder::{DEFAULT_ALBEDO, DEFAULT_SHADOW_MAP_SIZE};
pub use mesh::Mesh;
pub use motion::Motion;
pub use rules::{Checked, FieldError};

/// Largest `|x|`, `|y|`, `|z|` (m) of any world-space point of a scene loaded from a file: the
/// camera position and target, each light's position and target, and every vertex of every
/// object, at every frame of the timeline (checked conservatively: with the mesh's scaled and
/// rotated bounding box for static objects and linear motions, with its bounding sphere swept
/// around the pivot, centre or keyframes otherwise; a moving light as a body of its target's
/// distance about its position). `f32` has a 24-bit significand: at 1e6 m
/// adjacent values are 0.0625 m apart, so geometry there is resolved to about 0.1 m, which is
/// as coarse as a scene of human-sized objects tolerates; the squared distances the renderer
/// forms (up to `3·(2e6)² ≈ 1.2e13`) stay far below `f32::MAX`.
pub const MAX_COORDINATE: f32 = 1e6;

/// Largest absorption or scattering coefficient (1/m). At 1e4/m the mean free path is 0.1 mm
/// and one default march step (0.05 m) at `σt = 1e4` has a transmittance of `e^{-500}`, which
/// is already 0 in `f32` (it underflows below `e^{-104}`): a denser medium looks the same. The bound keeps
/// `σt = σa + σs ≤ 2e4`, the optical depth `σt·d` across the whole coordinate range
/// (`d ≤ 2√3·MAX_COORDINATE ≈ 3.5e6` m) below 7e10, and `σs·I0 ≤ 1e4·MAX_INTENSITY = 1e12`:
/// 26 decades of `f32` range are left for the phase function's peak (≤ 1.6e3 for |g| < 0.99)
/// and the `1/d²` falloff (`σs = 3e38` used to overflow `σt` and write NaN into the image).
pub const MAX_SIGMA: f32 = 1e4;

/// Largest radiant intensity (W/sr) per channel: 1e8 W/sr is about 1.3e9 W emitted in all
/// directions, far brighter than any light inside a scene of [`MAX_COORDINATE`] extent (the
/// sun's 3e25 W/sr matters only from its 1.5e11 m, outside that range). With [`MAX_SIGMA`] it
/// bounds `σs·I0` by 1e12.
pub const MAX_INTENSITY: f32 = 1e8;

/// Lowest frame rate (frames/s): one frame every 1000 s (a time-lapse). Frame `k` is at time
/// `k / fps`; `fps = 1e-40` made that infinite and every moving object vanished (NaN matrices).
pub const MIN_FPS: f32 = 1e-3;

/// Highest frame rate (frames/s), a high-speed camera. Together with [`MAX_FRAMES`] (< 2^24)
/// consecutive frame times stay distinct in `f32`.
pub const MAX_FPS: f32 = 1e4;

/// Most frames in a timeline.
pub const MAX_FRAMES: u32 = 1_000_000;

/// Longest time (s) a scene can reach: [`MAX_FRAMES`] frames at [`MIN_FPS`], 1e9 s. Keyframe
/// times and a linear motion's leg duration beyond it can never be reached, so larger
/// magnitudes are rejected as mistakes.
pub const MAX_TIME_S: f32 = 1e9;

/// Largest speed (m/s) per component of a linear motion: an object this fast crosses the whole
/// coordinate range (`2·MAX_COORDINATE`) between two frames at [`MAX_FPS`]; its reach over the
/// timeline is bounded separately by [`MAX_COORDINATE`].
pub const MAX_SPEED: f32 = 2e10;

/// Largest angular speed (degrees/s) of a spin or an orbit: one full turn per frame at
/// [`MAX_FPS`]; anything faster aliases to a slower motion. The angle `deg_per_s · t` then
/// stays below 3.6e15 degrees, finite in `f32`.
pub const MAX_DEG_PER_S: f32 = 3.6e6;

/// Largest Euler angle (degrees) of a transform or keyframe: `f32` spacing at 1e6 is 0.0625°;
/// beyond about 1.7e7 it exceeds 1° and the angle means nothing.
pub const MAX_ANGLE_DEG: f32 = 1e6;

/// Smallest scale factor of a transform. Surface normals are `normalize(cross(dpdx, dpdy))` of
/// the world position: for a mesh scaled by 1e-30 that cross product underflows `f32` to 0 and
/// the normal is NaN. At 1e-6 a 1 m mesh is 1 µm and the product of its per-pixel derivatives
/// (about 1e-18 m²) is still far above `f32`'s smallest normal number (1.2e-38).
pub const MIN_SCALE: f32 = 1e-6;

/// Largest scale factor of a transform (the scaled mesh must also fit in [`MAX_COORDINATE`]).
pub const MAX_SCALE: f32 = 1e6;

/// Smallest exposure multiplier: about twenty stops down.
pub const MIN_EXPOSURE: f32 = 1e-6;

/// Largest exposure multiplier: about twenty stops up. The tone mapper's `x·(2.51x + 0.03)`
/// overflows `f32` for `x > 1.2e19` (and `∞/∞` is NaN), which an exposure of 1e30 reached with
/// ordinary radiances. Per-field bounds cannot exclude it for every combination: in a 1e4/m
/// forward-scattering medium (Henyey–Greenstein peak 1.6e3) a 1e8 W/sr light gives a radiance of
/// about 5e15/h for a ray passing h m from it, so at this exposure the tone mapper's input must
/// be clamped by the renderer for such extreme scenes.
pub const MAX_EXPOSURE: f32 = 1e6;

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
    /// Parallel light, the sun (one orthographic shadow map fitted to the fog box, which it
    /// requires: its path through a medium filling all space would be infinitely long).
    /// [`Light::intensity`] is then its irradiance `E` (W/m², on a surface facing it) and
    /// [`Light::position`] is not used.
    Directional {
        /// Unit direction the light travels in (from the sun towards the scene).
        direction: Vec3,
    },
}

/// A light: its kind, placement, power and shadow map.
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    /// Point, spot or directional.
    pub kind: LightKind,
    /// Position (m); not used by a directional light.
    pub position: Vec3,
    /// Radiant intensity `I0` (W/sr), RGB; for a directional light its irradiance `E` (W/m²).
    pub intensity: Vec3,
    /// Shadow-map resolution per face (texels).
    pub shadow_map_size: u32,
    /// Whether it scatters in the medium (adds in-scattering `Lsctr`); a light that does not
    /// only lights the surfaces (the harness's surface shading; a host shades its own).
    pub volumetric: bool,
}

impl Light {
    /// This light moved by the rigid motion `world_from_rest`: its position and a spot's target
    /// transformed as points, a directional light's direction as a vector (renormalised).
    pub fn moved(&self, world_from_rest: Mat4) -> Light {
        let kind = match self.kind {
            LightKind::Point => LightKind::Point,
            LightKind::Spot { target, cutoff_deg } => {
                LightKind::Spot { target: world_from_rest.transform_point3(target), cutoff_deg }
            }
            LightKind::Directional { direction } => {
                LightKind::Directional { direction: world_from_rest.transform_vector3(direction).normalize() }
            }
        };
        let position = match self.kind {
            LightKind::Directional { .. } => self.position,
            _ => world_from_rest.transform_point3(self.position),
        };
        Light { kind, position, ..self.clone() }
    }

    /// Unit cone axis of a spot light.
    pub fn spot_axis(&self) -> Option<Vec3> {
        match &self.kind {
            LightKind::Spot { target, .. } => Some((*target - self.position).normalize()),
            LightKind::Point | LightKind::Directional { .. } => None,
        }
    }

    /// Unit direction of a directional light's travel.
    pub fn direction(&self) -> Option<Vec3> {
        match &self.kind {
            LightKind::Directional { direction } => Some(*direction),
            LightKind::Point | LightKind::Spot { .. } => None,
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

/// An axis-aligned box (world space, m) that bounds the medium: a fog volume.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FogBox {
    /// Lowest corner.
    pub min: Vec3,
    /// Highest corner (every component greater than `min`'s).
    pub max: Vec3,
}

impl FogBox {
    /// The interval `[t0, t1]` of ray parameters where `origin + t·dir` is inside the box (slab
    /// test; `t0 > t1` when the line misses it). `f64`, for the CPU reference.
    pub fn span(&self, origin: glam::DVec3, dir: glam::DVec3) -> (f64, f64) {
        let (lo, hi) = (self.min.as_dvec3(), self.max.as_dvec3());
        let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
        for k in 0..3 {
            if dir[k] == 0.0 {
                if origin[k] < lo[k] || origin[k] > hi[k] {
                    return (f64::INFINITY, f64::NEG_INFINITY);
                }
                continue;
            }
            let a = (lo[k] - origin[k]) / dir[k];
            let b = (hi[k] - origin[k]) / dir[k];
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        (t0, t1)
    }

    /// Length of the part of the segment `origin + t·dir`, `t ∈ [a, b]` (`|dir| = 1`), inside
    /// the box.
    pub fn overlap(&self, origin: glam::DVec3, dir: glam::DVec3, a: f64, b: f64) -> f64 {
        let (t0, t1) = self.span(origin, dir);
        (b.min(t1) - a.max(t0)).max(0.0)
    }

    /// Whether `p` is inside the box (boundary included).
    pub fn contains(&self, p: Vec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }
}

/// A homogeneous participating medium, filling all space or a [`FogBox`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Medium {
    /// Absorption coefficient `σa` (1/m), RGB.
    pub sigma_a: Vec3,
    /// Scattering coefficient `σs` (1/m), RGB.
    pub sigma_s: Vec3,
    /// Phase function.
    pub phase: Phase,
    /// Where the medium is: `None` fills all space; a box confines scattering and extinction
    /// (of the light's path and the eye's) to its inside.
    pub bounds: Option<FogBox>,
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

/// One light of a scene: its rest state and an optional motion (a swinging lamp, a flashlight
/// carried along), which moves it as a rigid body, placed at the light's position with no
/// rotation, moves an object whose rest transform is that placement ([`Light::moved`],
/// [`SceneLight::world_from_rest`]). A motion so means for a light what it means for an object
/// whose `translate` is the light's position: an orbit circles the position about the centre, a
/// keyframe's `translate` is where the light is then and its rotation turns a spot's target about
/// the light; a spin and a linear motion are the same for any rest placement.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneLight {
    /// The light at rest.
    pub light: Light,
    /// Motion over time; `None` for a light that stays.
    pub motion: Option<Motion>,
}

impl SceneLight {
    /// The rigid motion from the light's rest state to time `t` (s): `Light::moved` of it is
    /// the light then (the identity without a motion).
    pub fn world_from_rest(&self, t: f32) -> Mat4 {
        match &self.motion {
            None => Mat4::IDENTITY,
            Some(m) => {
                // A directional light's position is not used (and not checked): it rests at
                // the origin.
                let at = match self.light.kind {
                    LightKind::Directional { .. } => Vec3::ZERO,
                    _ => self.light.position,
                };
                let rest = Transform { translate: at, ..Transform::default() };
                m.world_from_object(&rest, t) * Mat4::from_translation(-at)
            }
        }
    }
}

impl From<Light> for SceneLight {
    fn from(light: Light) -> Self {
        SceneLight { light, motion: None }
    }
}

/// A complete, validated scene.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Scene name (file stem or built-in name).
    pub name: String,
    /// The camera.
    pub camera: Camera,
    /// The lights (at least one; the CLI's harness shades surfaces with all of them, and the
    /// volumetric ones add in-scattering).
    pub lights: Vec<SceneLight>,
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

    /// Light `index` at frame `frame` (its motion applied).
    pub fn light_at(&self, index: usize, frame: u32) -> Light {
        let l = &self.lights[index];
        match &l.motion {
            None => l.light.clone(),
            Some(_) => l.light.moved(l.world_from_rest(self.time(frame))),
        }
    }

    /// Every light at frame `frame`.
    pub fn lights_at(&self, frame: u32) -> Vec<Light> {
        (0..self.lights.len()).map(|i| self.light_at(i, frame)).collect()
    }

    /// Whether any light moves.
    pub fn has_light_motion(&self) -> bool {
        self.lights.iter().any(|l| l.motion.is_some())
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
