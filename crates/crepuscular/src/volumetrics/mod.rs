//! The engine-facing core (the conventions of rend3 and Bevy): [`Volumetrics`] adds
//! volumetric shadows to a wgpu application's own frame. Meshes and objects by handle, the
//! light and the medium set at any time, settings changed without rebuilding what they do not
//! touch, and per frame the host's view matrices, depth buffer and HDR colour target
//! ([`HostView`]): the passes are recorded into the host's encoder (no submit, no wait) and
//! `L = colour·e^{−σt·ds} + Lsctr` is blended into its target. A thin handle layer over the
//! core (`core.rs`), which it drives with the host's depth as the `ds` source and the host's
//! target as the output: no surface shading and no tone map are built. The CLI's harness,
//! [`crate::Renderer`] (TOML scenes, its own surface pass and tone map, `--check`), is the other
//! driver of the same core.
//!
//! Objects are placed by the host (`world_from_object`, any affine matrix, any frame): the
//! adaptive method keeps its history when they move, and its exact mask stays bit-exact.
//! Objects come and go in any frame without rebuilding any pass: each lives in a slot of the
//! core's object store (`passes/geometry.rs`), whose buffers double when the slots run out; a
//! spawn or despawn is seen by the exact mask like a move (only the pixels it changes are
//! recomputed). Handles are generation-checked and carry their instance: a handle kept past its
//! removal, or one of another `Volumetrics`, is a named error (`slots.rs`).
//!
//! Every call that takes a value checks it first, with the scene file's rules
//! ([`crate::scene::rules`]: the error names the field as a scene file spells it and the
//! allowed range) and then against what the method can render (`Core::supports`); a refused
//! call leaves the handle as it was (its light, medium, settings and GPU state), and a rebuild
//! happens only after everything it could refuse has been checked.
//!
//! No paper: the API follows rend3's and Bevy's conventions (the host's device, handles,
//! recording into the host's encoder); the passes behind it follow the thesis (see
//! `core.rs`).

use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Arc;

use glam::{Mat4, Vec3};

use crate::core::{Core, DsSource, HostView, Output, Poses};
use crate::error::{Error, Result};
use crate::options::{FrameStats, FrameTicket, Method};
use crate::passes::depth_resolve::DepthResolve;
use crate::passes::geometry::ObjectDesc;
use crate::scene::{Camera, Light, Medium, Mesh, RenderSettings, Scene, Timeline};
use crate::slots::{Key, Miss, Slots};

mod checks;
mod settings;
use checks::{check_host_textures, check_mesh, check_placement, check_target_format};
pub use settings::Settings;

/// A mesh added by [`Volumetrics::add_mesh`]: valid in the instance that made it until
/// [`Volumetrics::remove_mesh`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MeshId {
    instance: u32,
    key: Key,
}

/// An object added by [`Volumetrics::add_object`]: valid in the instance that made it until
/// [`Volumetrics::remove_object`] (a removed object's handle stays invalid when its slot is
/// reused: handles carry a generation).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ObjectId {
    instance: u32,
    key: Key,
}

/// A light added by [`Volumetrics::add_light`]: valid in the instance that made it until
/// [`Volumetrics::remove_light`] (generation-checked, as objects are).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct LightId {
    instance: u32,
    key: Key,
}

/// Instances made so far (each handle carries its instance's number).
static INSTANCES: AtomicU32 = AtomicU32::new(0);

/// An object as the host made it.
struct HostObject {
    mesh: Arc<Mesh>,
    flags: ObjectFlags,
    pose: Mat4,
}

/// How an object takes part.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ObjectFlags {
    /// Whether it occludes the light (shadow map and shadow volumes). An object that casts no
    /// shadow still ends the rays that hit it (through the host's depth buffer).
    pub casts_shadows: bool,
}

impl ObjectFlags {
    /// Casts shadows.
    pub const CASTS_SHADOWS: ObjectFlags = ObjectFlags { casts_shadows: true };
    /// Casts none.
    pub const NONE: ObjectFlags = ObjectFlags { casts_shadows: false };
}

impl Default for ObjectFlags {
    fn default() -> Self {
        Self::CASTS_SHADOWS
    }
}

/// Volumetric shadows for a host's frames: see the [module documentation](self) and the
/// crate-level guide.
pub struct Volumetrics {
    device: wgpu::Device,
    queue: wgpu::Queue,
    target_format: wgpu::TextureFormat,
    settings: Settings,
    /// This instance's number (in every handle it makes).
    instance: u32,
    meshes: Slots<Arc<Mesh>>,
    /// The objects; an object's slot index is its slot in the core's object store.
    objects: Slots<HostObject>,
    /// The lights; a light's slot index is its slot in the core.
    lights: Slots<Light>,
    /// The medium, the render settings and the lights (in slot order, for the checks; no
    /// objects: they are `objects`); its camera is never used (the host's view is).
    scene: Scene,
    /// The core, built at the first frame (with every object added so far).
    core: Option<Core>,
    /// A core built ahead for other settings ([`Self::prepare`]), kept in step with the
    /// objects until [`Self::set_settings`] swaps it in.
    prepared: Option<(Settings, Core)>,
    /// Sample 0 of a multisampled host depth (made at the first such frame).
    depth_resolve: Option<DepthResolve>,
}

impl Volumetrics {
    /// The device features `method` needs: request them (and what the adapter has of
    /// [`Self::optional_features`]) when creating the device.
    pub fn required_features(method: Method) -> wgpu::Features {
        Core::required_features(method)
    }

    /// Features used when present (timestamp queries: per-pass GPU times in the statistics).
    pub fn optional_features() -> wgpu::Features {
        Core::optional_features()
    }

    /// The device limits needed: wgpu's defaults (a mesh's vertex and index buffers are bound
    /// as storage buffers, so each must fit `max_storage_buffer_binding_size`, 128 MiB).
    pub fn required_limits() -> wgpu::Limits {
        wgpu::Limits::default()
    }

    /// The core on the host's `device` and `queue` (kept: they are reference-counted handles),
    /// compositing into host targets of `target_format` (blendable, e.g. `Rgba16Float`), with
    /// no object, no light ([`Self::add_light`]) and a light haze. No
    /// instance, adapter or error handler of ours; nothing is created on the GPU before the
    /// first frame. Refused: settings out of range or whose method needs device features the
    /// device lacks (as [`Self::set_settings`] refuses them).
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        target_format: wgpu::TextureFormat,
        settings: Settings,
    ) -> Result<Self> {
        let scene = Scene {
            name: "host".into(),
            camera: Camera { position: Vec3::Z, target: Vec3::ZERO, fov_y_deg: 60.0, size: [1, 1] },
            lights: Vec::new(),
            medium: Medium {
                sigma_a: Vec3::splat(0.01),
                sigma_s: Vec3::splat(0.05),
                phase: crate::scene::Phase::Isotropic,
                bounds: None,
            },
            timeline: Timeline { fps: 1.0, frames: 1 },
            render: RenderSettings {
                march_step: settings.march_step,
                max_samples: settings.max_samples,
                exposure: 1.0,
            },
            objects: Vec::new(),
        };
        check_target_format(device, target_format)?;
        // The settings (ranges, features) against the default light and medium, before
        // anything exists; the image size comes with the first frame.
        Core::check_options(device, &scene, &settings.options([1, 1]))?;
        Ok(Self {
            device: device.clone(),
            queue: queue.clone(),
            target_format,
            settings,
            instance: INSTANCES.fetch_add(1, Ordering::Relaxed),
            meshes: Slots::default(),
            objects: Slots::default(),
            lights: Slots::default(),
            scene,
            core: None,
            prepared: None,
            depth_resolve: None,
        })
    }

    /// Adds a mesh (object space, counter-clockwise triangles seen from outside; welded by
    /// position for the shadow volumes' edge adjacency). Its GPU buffers are made at its first
    /// object's frame and shared by all its objects.
    ///
    /// Refused, with nothing added: a triangle index out of range, a non-finite vertex or one
    /// outside ±[`MAX_COORDINATE`](crate::scene::MAX_COORDINATE) m, more than [`MAX_TRIANGLES_CEILING`](crate::scene::loaders::MAX_TRIANGLES_CEILING) triangles, and a mesh
    /// with no triangle left after welding (empty, or degenerate only). The error names the
    /// triangle or vertex.
    pub fn add_mesh(&mut self, mut mesh: Mesh) -> Result<MeshId> {
        check_mesh(&mesh)?;
        mesh.weld();
        if mesh.triangles.is_empty() {
            return Err(Error::InvalidOption(
                "mesh: no triangles (an empty mesh, or only triangles with repeated corners after welding)".into(),
            ));
        }
        let key = self.meshes.insert(Arc::new(mesh));
        Ok(MeshId { instance: self.instance, key })
    }

    /// Removes a mesh; objects using it keep it until they are removed.
    ///
    /// Refused: a handle removed before or of another instance.
    pub fn remove_mesh(&mut self, mesh: MeshId) -> Result<()> {
        self.check_instance("mesh", mesh.instance, mesh.key)?;
        self.meshes.remove(mesh.key).map(drop).map_err(|m| stale("mesh", mesh.key, m))
    }

    /// Adds an instance of `mesh` placed by `world_from_object`, in place: no pass is rebuilt
    /// (its slot in the object store is filled, the store's buffers doubling when full), the
    /// history stays, and the exact mask recomputes only the pixels the new object changes
    /// (itself and its shadow).
    ///
    /// Refused, with nothing added: an unknown, removed or foreign `mesh`, a
    /// `world_from_object` that [`Self::set_object_transform`] refuses, and (after the first
    /// frame) an object whose buffers would take the passes and objects over
    /// [`Settings::memory_budget`] ([`Error::OverBudget`]; before the first frame the first
    /// [`Self::record`] checks every object added).
    pub fn add_object(&mut self, mesh: MeshId, world_from_object: Mat4, flags: ObjectFlags) -> Result<ObjectId> {
        self.check_instance("mesh", mesh.instance, mesh.key)?;
        let m = self.meshes.get(mesh.key).map_err(|miss| stale("mesh", mesh.key, miss))?.clone();
        check_placement(&world_from_object, m.bounds())?;
        if let Some(size) = self.size() {
            // The objects' buffers grow with it: the memory budget with the new object.
            let geometry = self.geometry(Some((&m, flags.casts_shadows)));
            Core::check_options_with(&self.device, &self.scene, &self.settings.options(size), geometry)?;
        }
        let key = self.objects.insert(HostObject { mesh: m.clone(), flags, pose: world_from_object });
        if let Some(core) = &mut self.core {
            if let Err(e) = core.set_object(&self.device, key.index as usize, desc(&m, flags), world_from_object) {
                self.objects.remove(key).expect("inserted above");
                return Err(e);
            }
        }
        if let Some((_, prepared)) = &mut self.prepared {
            // The prepared passes follow; if they cannot take the object, they are dropped
            // (the object is added: the settings in use took it).
            if prepared.set_object(&self.device, key.index as usize, desc(&m, flags), world_from_object).is_err() {
                self.prepared = None;
            }
        }
        Ok(ObjectId { instance: self.instance, key })
    }

    /// Moves an object: any object, any frame. The adaptive method keeps its history (the
    /// exact mask sees the move in every pixel it affects; the light's far plane grows if the
    /// object leaves it, which is a full recompute). Only this object's uniform is written.
    ///
    /// Refused, with nothing moved: an unknown, removed or foreign object; a
    /// `world_from_object` with a non-finite element, that is not affine (last row
    /// `(0, 0, 0, 1)`), that is singular (`|det|` of its 3×3 part below 1e-18, a scale under
    /// 1e-6 per axis), or that puts a corner of the mesh's bounds outside ±[`MAX_COORDINATE`](crate::scene::MAX_COORDINATE)
    /// m (the scene files' bound). The error names the element or the corner.
    pub fn set_object_transform(&mut self, object: ObjectId, world_from_object: Mat4) -> Result<()> {
        self.check_instance("object", object.instance, object.key)?;
        let o = self.objects.get_mut(object.key).map_err(|m| stale("object", object.key, m))?;
        check_placement(&world_from_object, o.mesh.bounds())?;
        o.pose = world_from_object;
        for core in self.core.iter_mut().chain(self.prepared.iter_mut().map(|(_, c)| c)) {
            core.set_pose(object.key.index as usize, world_from_object);
        }
        Ok(())
    }

    /// Removes an object, in place (see [`Self::add_object`]): the exact mask recomputes only
    /// the pixels where it and its shadow were. (The thesis mask, [`MaskKind::Thesis`](crate::MaskKind::Thesis), cannot
    /// draw a removed object at its previous pose: under it the next frame is a full recompute.)
    ///
    /// Refused: an unknown, removed or foreign object.
    pub fn remove_object(&mut self, object: ObjectId) -> Result<()> {
        self.check_instance("object", object.instance, object.key)?;
        self.objects.remove(object.key).map_err(|m| stale("object", object.key, m))?;
        for core in self.core.iter_mut().chain(self.prepared.iter_mut().map(|(_, c)| c)) {
            core.remove_object(object.key.index as usize);
        }
        Ok(())
    }

    /// Number of objects.
    pub fn object_count(&self) -> usize {
        self.objects.len()
    }

    /// The GPU memory (bytes) the passes at a viewport of `size` and the objects' buffers take
    /// with the current light and settings: the upper-bound estimate that
    /// [`Settings::memory_budget`] is checked against (see [`RenderOptions::memory_budget`](crate::RenderOptions::memory_budget)).
    pub fn memory_estimate(&self, size: [u32; 2]) -> u64 {
        let lights: Vec<_> =
            self.lights.iter().map(|(_, l)| (l.kind.clone(), l.shadow_map_size, l.volumetric)).collect();
        let options = self.settings.options(size);
        crate::core::budget::estimate(&lights, &options, self.geometry(None)).total()
    }

    /// Object slots the core's buffers hold now, and how many times the object store's buffers
    /// grew (doubling) since the first frame: the slots', and with shadow volumes the casters'
    /// meshes and silhouette lists. `None` before the first frame.
    pub fn object_capacity(&self) -> Option<(usize, u32)> {
        self.core.as_ref().map(|c| (c.slots().capacity(), c.store_growths()))
    }

    fn check_instance(&self, what: &str, instance: u32, key: Key) -> Result<()> {
        if instance != self.instance {
            return Err(Error::InvalidOption(format!(
                "{what} handle (slot {}, generation {}) belongs to another Volumetrics instance (#{instance}, this is #{})",
                key.index, key.generation, self.instance
            )));
        }
        Ok(())
    }

    /// Adds a light (of any kind; `volumetric: false` adds no in-scattering and costs only its
    /// shadow map): its passes are built at the next frame, alone — no other light's or
    /// object's pass is rebuilt, and the other lights keep their history.
    ///
    /// Refused, with nothing added: any value outside the scene file's rules ([`Light::check`]:
    /// a spot cone outside [1°, 80°], a non-finite or out-of-range position or target, a
    /// negative or overflowing intensity component, a shadow map outside 16..=8192 texels, a
    /// directional light's direction that is not a unit vector), and a light the method cannot
    /// render with the current medium (`Core::supports`: a directional light in a medium
    /// without bounds; under `analytic`, a point or spot light outside the fog box). The error
    /// names the field and the allowed range. A light whose passes (at the built viewport, or
    /// at any before the first frame) would take the whole over [`Settings::memory_budget`] or
    /// a texture over the device's limits is refused with [`Error::OverBudget`], naming the
    /// largest `shadow_map_size` that fits.
    pub fn add_light(&mut self, light: Light) -> Result<LightId> {
        light.check()?;
        let mut candidate = self.scene.clone();
        candidate.lights.push(light.clone().into());
        self.check(&candidate, &self.settings, self.size())?;
        let key = self.lights.insert(light);
        self.sync_scene_lights();
        Ok(LightId { instance: self.instance, key })
    }

    /// Sets a light (its position, cone, intensity: that light's next frame is a full
    /// recompute, the others keep their history; a new kind, shadow-map size or `volumetric`
    /// rebuilds that light's passes alone).
    ///
    /// Refused, with the handle unchanged (the same lights, the same GPU state, the same next
    /// frame): an unknown, removed or foreign handle, and what [`Self::add_light`] refuses.
    pub fn set_light(&mut self, id: LightId, light: Light) -> Result<()> {
        self.set_light_and_medium(id, light, self.scene.medium)
    }

    /// Removes a light: its passes are dropped at the next frame; the others keep theirs and
    /// their history. Refused for an unknown, removed or foreign handle.
    pub fn remove_light(&mut self, id: LightId) -> Result<()> {
        self.check_instance("light", id.instance, id.key)?;
        self.lights.remove(id.key).map_err(|miss| stale("light", id.key, miss))?;
        self.sync_scene_lights();
        Ok(())
    }

    /// Lights in use.
    pub fn light_count(&self) -> usize {
        self.lights.len()
    }

    /// The scene's lights made the slots' (in slot order).
    fn sync_scene_lights(&mut self) {
        self.scene.lights = self.lights.iter().map(|(_, l)| l.clone().into()).collect();
    }

    /// The light slots for the core (slot `i` is the light of key index `i`).
    fn light_slots(&self) -> Vec<Option<Light>> {
        let mut slots = Vec::new();
        for (i, l) in self.lights.iter() {
            let i = i as usize;
            if slots.len() <= i {
                slots.resize(i + 1, None);
            }
            slots[i] = Some(l.clone());
        }
        slots
    }

    /// Sets the medium (the next frame is a full recompute; nothing is rebuilt).
    ///
    /// Refused, with the handle unchanged: any value outside the scene file's rules
    /// ([`Medium::check`]: a negative, non-finite or overflowing `σa` or `σs` component, a
    /// Henyey–Greenstein `|g| ≥ 0.99`, a fog box with a non-finite or out-of-range corner or
    /// `max ≤ min` on an axis), and a medium the method cannot render with the current light
    /// (`Core::supports`: no bounds for a directional light; under `analytic`, a fog box that
    /// leaves the point or spot light outside; a fog box under `froxel`). The error names the
    /// field and the allowed range.
    pub fn set_medium(&mut self, medium: Medium) -> Result<()> {
        medium.check()?;
        let candidate = Scene { medium, ..self.scene.clone() };
        self.check(&candidate, &self.settings, self.size())?;
        self.scene = candidate;
        Ok(())
    }

    /// Sets a light and the medium together, checked as a pair: for a change that neither
    /// call alone could make (under `analytic`, moving the light and its fog box at once; a
    /// spot light in an open medium becoming sunlight in a fog box). Refused, with the handle
    /// unchanged, for what [`Self::set_light`] or [`Self::set_medium`] refuse.
    pub fn set_light_and_medium(&mut self, id: LightId, light: Light, medium: Medium) -> Result<()> {
        self.check_instance("light", id.instance, id.key)?;
        self.lights.get(id.key).map_err(|miss| stale("light", id.key, miss))?;
        light.check()?;
        medium.check()?;
        let mut candidate = Scene { medium, ..self.scene.clone() };
        candidate.lights =
            self.lights.iter().map(|(i, l)| if i == id.key.index { light.clone() } else { l.clone() }.into()).collect();
        self.check(&candidate, &self.settings, self.size())?;
        *self.lights.get_mut(id.key).expect("checked above") = light;
        self.scene = candidate;
        Ok(())
    }

    /// Changes the settings, rebuilding only what they change: reuse, fallback, precision,
    /// march step and sample bound in place; a new method, mask, masked pass or scatter scale
    /// rebuilds the passes that depend on them, keeping the mesh buffers, silhouette edges,
    /// shadow map (when it can), F table and timer.
    ///
    /// Refused, with the handle unchanged: a method whose device features the device lacks,
    /// values out of range (a march step that is not a positive number of metres, a sample
    /// bound outside 1..=65536, a NaN fallback coverage, the thesis mask or the stencil pass
    /// over `analytic`), a method that cannot render the current light and medium
    /// (`Core::supports`), and settings whose passes would be over their
    /// [`Settings::memory_budget`] or over the device's limits ([`Error::OverBudget`]).
    ///
    /// Settings prepared ahead with [`Self::prepare`] are swapped in: nothing is built.
    pub fn set_settings(&mut self, settings: Settings) -> Result<()> {
        let candidate = self.with_quality(&settings);
        if self.prepared.as_ref().is_some_and(|(p, _)| *p == settings) {
            self.check(&candidate, &settings, self.size())?;
            let (_, mut core) = self.prepared.take().expect("matched above");
            if let Some(old) = &self.core {
                core.continue_numbering(old);
            }
            self.scene = candidate;
            self.core = Some(core);
            self.settings = settings;
            return Ok(());
        }
        self.replace(candidate, settings)?;
        self.settings = settings;
        Ok(())
    }

    /// Builds now what [`Self::set_settings`] with `settings` would build (another method's,
    /// mask's or scale's passes and pipelines: making them is what stalls such a change, 1–2 s
    /// on lavapipe for `analytic`), so that the later `set_settings(settings)` swaps them in
    /// with nothing built. The prepared passes follow the objects meanwhile (added, moved,
    /// removed) and the lights (each light's passes made to fit it at the first frame after the
    /// swap, as a built core's are at its next frame); a resize or other settings drop them; they hold their own GPU
    /// memory (each set checked against its [`Settings::memory_budget`]) until swapped in or
    /// dropped. Before the first frame nothing is built, so there is nothing to prepare (`Ok`).
    /// (lavapipe also compiles each shader variant at its first dispatch: that part of the
    /// stall comes with the first frame after the swap.)
    ///
    /// Refused, with nothing prepared, for what `set_settings(settings)` would refuse.
    pub fn prepare(&mut self, settings: Settings) -> Result<()> {
        self.prepared = None;
        let Some(size) = self.size() else { return Ok(()) };
        let candidate = self.with_quality(&settings);
        self.check(&candidate, &settings, Some(size))?;
        let lights = self.light_slots();
        let mut core = Core::from_device(&self.device, &self.queue, &candidate, &lights, settings.options(size))?;
        for (slot, o) in self.objects.iter() {
            core.set_object(&self.device, slot as usize, desc(&o.mesh, o.flags), o.pose)?;
        }
        self.prepared = Some((settings, core));
        Ok(())
    }

    /// The settings prepared ahead ([`Self::prepare`]) and not yet swapped in or dropped.
    pub fn prepared(&self) -> Option<Settings> {
        self.prepared.as_ref().map(|(s, _)| *s)
    }

    /// The scene with `settings`' march step and sample bound.
    fn with_quality(&self, settings: &Settings) -> Scene {
        let mut candidate = self.scene.clone();
        candidate.render.march_step = settings.march_step;
        candidate.render.max_samples = settings.max_samples;
        candidate
    }

    /// The settings.
    pub fn settings(&self) -> Settings {
        self.settings
    }

    /// Resizes the viewport: the size-dependent targets (and the passes that bind them) are
    /// made again; mesh buffers, object slots, silhouette edges, shadow map, F table and timer
    /// are kept. [`Self::record`] resizes by itself when the host's viewport changed.
    ///
    /// Refused, with the handle unchanged: a side of 0 pixels or over the device's
    /// `max_texture_dimension_2d`, a size the method cannot take (a froxel grid over the
    /// device's limits), and a size whose passes would be over [`Settings::memory_budget`]
    /// ([`Error::OverBudget`]).
    pub fn resize(&mut self, size: [u32; 2]) -> Result<()> {
        self.check_size(size)?;
        if self.size().is_some_and(|built| built != size) {
            self.check(&self.scene, &self.settings, Some(size))?;
            self.prepared = None;
            let c = self.core.take().expect("checked above");
            let options = self.settings.options(size);
            self.core = Some(c.reconfigured(&self.device, &self.queue, &self.scene, options).expect("checked").0);
        }
        Ok(())
    }

    fn check_size(&self, size: [u32; 2]) -> Result<()> {
        let max = self.device.limits().max_texture_dimension_2d;
        if size.iter().any(|&s| s == 0 || s > max) {
            return Err(Error::InvalidOption(format!(
                "viewport size: each side must be in 1..={max} pixels (max_texture_dimension_2d), got {}x{}",
                size[0], size[1]
            )));
        }
        Ok(())
    }

    /// Records the frame seen from the host's `view` into the host's `encoder`: the shadow map,
    /// `ds` from the host's depth buffer, the shadow volumes, the (masked) scattering, and the
    /// composite `L = colour·e^{−σt·ds} + Lsctr` into `view.target`. No submit and no wait:
    /// submit `encoder` when you like, then call [`Self::collect`] for the statistics.
    ///
    /// Refused before anything is recorded (the host's encoder gets nothing): a `view.size`
    /// with a side of 0 or over the device's limit; a `target` of another format than the one
    /// given to [`Self::new`], without `RENDER_ATTACHMENT`, multisampled, or of another size
    /// than `view.size`; a `depth` view whose texture has no depth aspect (e.g. `R32Float`),
    /// no `TEXTURE_BINDING`, is multisampled, or is of another size than `view.size`. A
    /// depth-stencil texture works through any view of it: its depth aspect is read (mip 0,
    /// layer 0 of the texture behind `depth`). The first frame (and one at a new size) is
    /// refused with [`Error::OverBudget`] when the passes at `view.size` with the objects
    /// would be over [`Settings::memory_budget`] (see [`Self::resize`]).
    pub fn record(&mut self, encoder: &mut wgpu::CommandEncoder, view: &HostView<'_>) -> Result<FrameTicket> {
        self.check_size(view.size)?;
        check_host_textures(view, self.target_format)?;
        let depth_only = view.depth.texture().create_view(&wgpu::TextureViewDescriptor {
            label: Some("host depth (depth aspect)"),
            dimension: Some(wgpu::TextureViewDimension::D2),
            aspect: wgpu::TextureAspect::DepthOnly,
            base_mip_level: 0,
            mip_level_count: Some(1),
            base_array_layer: 0,
            array_layer_count: Some(1),
            ..Default::default()
        });
        self.ensure_built(view.size)?;
        self.core.as_ref().expect("built above").check_viewport(view.size)?;
        let lights = self.light_slots();
        // `ds` is reconstructed from one depth per pixel: a multisampled buffer's sample 0.
        let depth = if view.depth.texture().sample_count() > 1 {
            let resolve = self.depth_resolve.get_or_insert_with(|| DepthResolve::new(&self.device));
            resolve.record(&self.device, encoder, &depth_only, view.size)
        } else {
            &depth_only
        };
        let ds =
            DsSource::Host { depth, clip_from_view: view.clip_from_view, view_from_world: Some(view.view_from_world) };
        let output = Output::Host { target: view.target, format: self.target_format };
        let core = self.core.as_mut().expect("built above");
        core.record(&self.device, &self.queue, encoder, &self.scene, &lights, Poses::Current, ds, output)
    }

    /// `Lsctr` (`Rgba32Float`, rgb, full resolution) of the last frame recorded, for hosts
    /// that composite themselves; `None` before the first frame.
    pub fn lsctr_view(&self) -> Option<&wgpu::TextureView> {
        self.core.as_ref().map(Core::lsctr_view)
    }

    /// The texture behind [`Self::lsctr_view`] (`COPY_SRC`).
    pub fn lsctr_texture(&self) -> Option<&wgpu::Texture> {
        self.core.as_ref().map(Core::lsctr_texture)
    }

    /// The statistics of earlier frames that have arrived (per-pass GPU times, coverage, the
    /// dispatched tiles), without waiting: call it after submitting. See [`crate::Renderer::collect`].
    pub fn collect(&mut self) -> Result<Vec<FrameStats>> {
        match &mut self.core {
            Some(r) => r.collect(&self.device),
            None => Ok(Vec::new()),
        }
    }

    /// [`Self::collect`] after waiting for the GPU: for the end of a run or a test.
    pub fn collect_all(&mut self) -> Result<Vec<FrameStats>> {
        match &mut self.core {
            Some(r) => r.collect_all(&self.device),
            None => Ok(Vec::new()),
        }
    }

    /// Forgets the temporal history: the next adaptive frame is a full recompute. Call it after
    /// dropping an encoder [`Self::record`] recorded into (the history is booked at `record`,
    /// and a dropped frame cannot be told from one still in flight without waiting).
    pub fn reset_history(&mut self) {
        if let Some(r) = &mut self.core {
            r.reset_history();
        }
    }

    /// The image size of the passes built, if any.
    fn size(&self) -> Option<[u32; 2]> {
        self.core.as_ref().map(Core::size)
    }

    /// Every reason the core would refuse `scene` with `settings` at `size` (the built size;
    /// before the first frame, any size): checked before anything changes.
    fn check(&self, scene: &Scene, settings: &Settings, size: Option<[u32; 2]>) -> Result<()> {
        let options = settings.options(size.unwrap_or([1, 1]));
        Core::check_options_with(&self.device, scene, &options, self.geometry(None))
    }

    /// The objects' GPU buffers for the memory estimate, with `extra` added.
    fn geometry(&self, extra: Option<(&Arc<Mesh>, bool)>) -> u64 {
        let objects = self.objects.iter().map(|(_, o)| (&o.mesh, o.flags.casts_shadows));
        crate::core::budget::geometry_bytes(objects.chain(extra))
    }

    /// Checks `scene` and `settings` (see [`Self::check`]), then makes them the handle's,
    /// rebuilding what they change. On a refusal nothing has changed: `reconfigured` refuses
    /// only what `check_reconfigure` does, so the core is never lost half-way.
    fn replace(&mut self, scene: Scene, settings: Settings) -> Result<()> {
        self.check(&scene, &settings, self.size())?;
        // Passes prepared for other settings no longer fit.
        self.prepared = None;
        self.scene = scene;
        if let Some(c) = self.core.take() {
            let options = settings.options(c.size());
            let (c, _) = c.reconfigured(&self.device, &self.queue, &self.scene, options).expect("checked above");
            self.core = Some(c);
        }
        Ok(())
    }

    /// Builds the core at the first frame (the size checked before anything is made), with
    /// every object added so far in its slot; later frames only resize.
    fn ensure_built(&mut self, size: [u32; 2]) -> Result<()> {
        self.check_size(size)?;
        if self.core.is_none() {
            // Every refusal (the memory budget with the objects added so far among them)
            // before anything is made.
            self.check(&self.scene, &self.settings, Some(size))?;
            let options = self.settings.options(size);
            let lights = self.light_slots();
            let mut core = Core::from_device(&self.device, &self.queue, &self.scene, &lights, options)?;
            for (slot, o) in self.objects.iter() {
                core.set_object(&self.device, slot as usize, desc(&o.mesh, o.flags), o.pose)?;
            }
            self.core = Some(core);
        }
        self.resize(size)
    }
}

/// The core's description of a host object.
fn desc(mesh: &Arc<Mesh>, flags: ObjectFlags) -> ObjectDesc {
    ObjectDesc { mesh: mesh.clone(), albedo: Vec3::ONE, casts_shadows: flags.casts_shadows, animated: false }
}

/// A handle that found nothing.
fn stale(what: &str, key: Key, miss: Miss) -> Error {
    let why = match miss {
        Miss::Never => "was never made by this instance",
        Miss::Removed => "was removed",
    };
    Error::InvalidOption(format!("{what} handle (slot {}, generation {}) {why}", key.index, key.generation))
}
