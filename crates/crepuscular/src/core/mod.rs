//! The engine-facing core: every pass of the volumetric shadows and nothing of the surface
//! shading. [`Core`] owns, for one set of objects at one image size, the shadow map and its
//! min/max depth hierarchy (analytic), the casters' silhouettes and shadow volumes (hybrid,
//! adaptive), the scattering pass of each method (naive, raymarch, hybrid, analytic, froxel),
//! the temporal state and mask (adaptive) with its schedule (`schedule.rs`), the upsample, the
//! composite into a host's target, the pass timer and the statistics read-backs; and the
//! `(Ls, ds)` target and depth buffer they read (`passes/surface_targets.rs`).
//!
//! Per frame it takes where `ds` comes from ([`DsSource`]: the host's depth buffer,
//! reconstructed by `passes/host.rs`, or a harness's surface pass recorded into its targets)
//! and where `L` goes ([`Output`]: the host's HDR target, or a harness's pass reading the
//! targets). The frame, in order: shadow map → (its min/max depth hierarchy, analytic) → `ds`
//! (the host's depth, or the harness's surface pass) → (shadow volumes) → (temporal mask) →
//! scattering → (upsample) → the harness's output pass (its tone map) → read-back copies → the
//! composite into the host's target. [`Core::record`] plans the frame, uploads what it reads
//! and records its passes into the caller's encoder, with no submit and no wait;
//! [`Core::collect`] hands the frames' statistics back a frame or more late, without stalling.
//! It never builds the surface-shading pipeline nor the tone map and its LDR target: those are
//! the harness's ([`crate::renderer`]); [`crate::Volumetrics`] is the handle API over it.
//!
//! `naive`, `hybrid` and `analytic` recompute everything every frame; `adaptive` (the thesis's
//! method, on top of `hybrid`, or of `analytic`: [`RenderOptions::base`]) keeps last frame's
//! `Lsctr` and recomputes only the tiles its mask selects (see [`MaskKind`]), with a full
//! recompute on the first frame, when the camera, light, medium or render settings changed (not
//! when an object moved: any object may move in any frame), and every `reuse` frames; otherwise
//! the schedule (`schedule.rs`) picks the frame's way by measured cost: a full recompute (the
//! automatic fallback) or the exact mask at one of its precisions.
//!
//! Follows the thesis (H.-Y. Lin, temporally adaptive sampling), over Wyman & Ramsey 2008
//! (hybrid) and Sun et al. 2005 (airlight); the peers as in their passes' modules.

pub(crate) mod budget;
mod build;
mod debug;
mod frame;
mod keys;
mod lights;

use keys::{render_settings, ConstantsKey, FrameConstants, HistoryKey, ReachKey, ViewKey};
use lights::{KeptLight, LightPasses, Scattering, Shared, Temporal};

use crate::error::{Error, Result};
use crate::gpu::profiling::PassTimer;
use crate::gpu::{readback, GpuContext};
use crate::light::{animated_reach, far_plane, fog_reach, light_faces_to, reach_origin, static_reach};
use crate::options::{
    Arm, FrameStats, FrameTicket, MaskKind, MaskTile, MaskedPass, Method, Precision, RenderOptions, ARM_PASSES,
    MASK_PASSES,
};
use crate::passes::analytic::AnalyticInputs;
use crate::passes::compute;
use crate::passes::depth_bounds::DepthBounds;
use crate::passes::frame::{FrameResources, FrameUniform};
use crate::passes::froxel::{FroxelPass, GridFrame};
use crate::passes::geometry::{ObjectDesc, SceneGeometry};
use crate::passes::host::{HostCompositePass, HostDepthPass};
use crate::passes::light_sum::LightSum;
use crate::passes::scatter::{f_table_texture, HybridInputs, ScatterInputs, ScatterPass};
use crate::passes::shadow_map::ShadowMapPass;
use crate::passes::shadow_volumes::ShadowVolumePass;
use crate::passes::silhouettes::Silhouettes;
use crate::passes::stencil::StencilPass;
use crate::passes::surface_targets::SurfaceTargets;
use crate::passes::temporal_mask::{coverage, parse_tiles, tile_coverage, MaskInputs, TemporalMask};
use crate::passes::thesis_mask::ThesisMaskPass;
use crate::passes::upsample::UpsamplePass;
use crate::readbacks::{Readbacks, Recorded};
use crate::scene::{Light, LightKind, RenderSettings, Scene};
use crate::schedule::Schedule;
use crate::view::View;

/// Near plane of the camera's projection (m): [`crate::Renderer::depth_view`] holds the depths of
/// `Camera::clip_from_view(CAMERA_NEAR)`.
pub const CAMERA_NEAR: f32 = crate::light::NEAR;

/// The host's depth buffer for [`crate::Renderer::record_with_depth`]: `ds` is reconstructed from it
/// instead of rasterising the scene.
#[derive(Clone, Copy, Debug)]
pub struct HostDepth<'a> {
    /// A depth view (`texture_depth_2d`, e.g. `Depth32Float`) of the image's size, written by
    /// the host's draws of the frame.
    pub view: &'a wgpu::TextureView,
    /// The projection the host drew it with (standard or reversed Z, finite or infinite far
    /// plane: told apart from the matrix). Its view must be the scene camera's (same eye and
    /// orientation); a host with view matrices of its own gives a [`HostView`].
    pub clip_from_view: glam::Mat4,
}

/// A host's frame for [`crate::Renderer::record_view`] (and [`crate::Volumetrics::record`]): its
/// view matrices, its depth buffer and its HDR colour target, all of the image's size.
#[derive(Clone, Copy, Debug)]
pub struct HostView<'a> {
    /// World to the host's view space (right-handed, looking down −Z; any up vector).
    pub view_from_world: glam::Mat4,
    /// The host's perspective projection to wgpu clip space: standard or reversed Z, finite or
    /// infinite far plane, symmetric or off-centre (told apart from the matrix). Orthographic
    /// projections are refused.
    pub clip_from_view: glam::Mat4,
    /// Viewport size in pixels `[width, height]`: the size of `depth` and `target`.
    pub size: [u32; 2],
    /// The host's depth buffer of the frame (e.g. `Depth32Float`, with `TEXTURE_BINDING`),
    /// drawn with `clip_from_view · view_from_world`: `ds` is reconstructed from it, one depth
    /// per pixel. A multisampled buffer (MSAA) is read at its sample 0, copied into a
    /// single-sampled depth each frame by [`crate::Volumetrics::record`]
    /// (`Renderer::record_view` takes single-sampled buffers only): at a silhouette pixel `ds`
    /// is then sample 0's surface, not the mean of the pixel's samples.
    pub depth: &'a wgpu::TextureView,
    /// The host's HDR colour target (blendable, `RENDER_ATTACHMENT`, single-sampled: with MSAA
    /// the resolved colour), holding its shaded surfaces: `L = colour·e^{−σt·ds} + Lsctr` is
    /// blended into it.
    pub target: &'a wgpu::TextureView,
}

/// The masked arms `options` allow: the exact mask at its precision (all three, coarsest
/// first, when it is left to measurement) or the thesis mask.
fn masked_arms(options: &RenderOptions) -> Vec<Arm> {
    match options.mask {
        MaskKind::Exact => match options.precision {
            Some(p) => vec![Arm::Exact(p)],
            None => Precision::ALL.map(Arm::Exact).to_vec(),
        },
        MaskKind::Thesis => vec![Arm::Thesis],
        MaskKind::All => Vec::new(),
    }
}

/// Where a frame's objects are.
#[derive(Clone, Copy)]
pub(crate) enum Poses {
    /// At frame `index` of the scene's timeline (their transforms and motions): the scene's
    /// object `i` is slot `i`.
    At(u32),
    /// Where [`Core::set_pose`] last put each slot's object (a host's placements).
    Current,
}

/// What a harness records into the core's frame: its surface shading, which writes `ds`, and
/// its use of the frame's result (the CLI's tone map). The core records them at their place in
/// the frame, inside its timer's scopes.
pub(crate) trait Harness {
    /// Its surface pass, after the lights' shadow maps (which it may sample, through each
    /// light's frame in `lights`, in slot order): `(Ls, ds)` and the depth buffer into `targets`,
    /// whose pair slot `camera` selects.
    fn record_surface(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        camera: &FrameResources,
        lights: &[&FrameResources],
        geometry: &SceneGeometry,
        targets: &SurfaceTargets,
        timer: &mut PassTimer,
    );

    /// Its output pass, after the scattering and the upsample (reading the `(Ls, ds)` target and
    /// `Lsctr` it was built with); `volumetric`: the frames of the lights that scatter, in slot
    /// order.
    fn record_output(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        camera: &FrameResources,
        volumetric: &[&FrameResources],
        timer: &mut PassTimer,
    );
}

/// Where a frame's `ds` comes from.
#[derive(Clone, Copy)]
pub(crate) enum DsSource<'a> {
    /// The harness's surface pass ([`Harness::record_surface`]), seen from the scene camera.
    Harness(&'a dyn Harness),
    /// The host's depth buffer, drawn with `clip_from_view`: `ds` reconstructed from it (`Ls`
    /// = 0: the host has its colour).
    Host {
        /// Its depth buffer.
        depth: &'a wgpu::TextureView,
        /// Its projection.
        clip_from_view: glam::Mat4,
        /// Its view matrix (`None`: the scene camera's).
        view_from_world: Option<glam::Mat4>,
    },
}

/// Where a frame's `L = colour·e^{−σt·ds} + Lsctr` goes.
#[derive(Clone, Copy)]
pub(crate) enum Output<'a> {
    /// The harness's output pass ([`Harness::record_output`]).
    Harness(&'a dyn Harness),
    /// The host's HDR `target` of `format`: blended into it after the frame's passes.
    Host {
        /// The host's target, holding its shaded surfaces.
        target: &'a wgpu::TextureView,
        /// Its format (blendable).
        format: wgpu::TextureFormat,
    },
}

/// The volumetric shadows of one set of objects and lights at one image size: see the
/// [module documentation](self).
pub(crate) struct Core {
    options: RenderOptions,
    /// The camera's frame: its uniform (the view, the medium, the settings; the first light's
    /// terms, unused) bound by the passes every light shares.
    camera: FrameResources,
    /// The view of the frame last prepared.
    view: Option<View>,
    /// Each light slot's passes (`None`: an empty slot).
    lights: Vec<Option<LightPasses>>,
    /// Light passes built so far (their ids).
    lights_built: u64,
    /// Every slot's `world_from_object` at the last frame prepared, and at the one before
    /// (`None`: the slot was empty).
    poses: [Vec<Option<glam::Mat4>>; 2],
    /// Whether an object was removed since the last frame prepared (the thesis mask cannot
    /// draw it at its previous pose any more: its next frame is a full recompute).
    despawned: bool,
    scatter_size: [u32; 2],
    geometry: SceneGeometry,
    /// `(Ls, ds)` and the depth buffer, written by the harness's surface pass or from the
    /// host's depth.
    targets: SurfaceTargets,
    /// The lights' `Lsctr` summed (the frame's, at full scale; the upsample's input otherwise
    /// when the lights are not exactly one).
    sum: LightSum,
    /// The adaptive method's schedule (one arm a frame, for every light with history).
    schedule: Option<Schedule>,
    upsample: Option<UpsamplePass>,
    /// The light whose target the upsample reads (`None`: the sum), by its passes' id.
    upsampled: Option<Option<u64>>,
    timer: PassTimer,
    /// The ring of statistics read-backs.
    readbacks: Readbacks<RecordedFrame>,
    /// Frames recorded so far.
    frames: u64,
    /// The host's depth reconstruction (made on first use).
    host_depth: Option<HostDepthPass>,
    /// The composite into the host's target (made on first use, again when its format changes).
    host_composite: Option<HostCompositePass>,
    /// The airlight F table (hybrid and analytic), built once and kept by [`Self::reconfigured`].
    f_table: Option<wgpu::Texture>,
    /// The world boxes of the objects that moved into the frame prepared (each at its previous
    /// and its current pose), for the lights that skip their mask when none of them reaches what
    /// the light reads ([`Self::quiet`]); `None` when that cannot be told (an object removed, `ds`
    /// from a host's depth, which may hold what we never saw).
    moved: Option<Vec<(glam::Vec3, glam::Vec3)>>,
}

/// A frame in the read-back ring: its ticket and, per volumetric light in slot order, how it
/// was computed (a masked light's tile list copied, in that order).
pub(crate) struct RecordedFrame {
    ticket: FrameTicket,
    runs: Vec<LightRun>,
}

/// How one volumetric light's scattering was computed in a frame.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum LightRun {
    /// Every pixel (of its cull rectangle).
    Full,
    /// The tiles its mask selected.
    Masked,
    /// Nothing: no input it reads changed (see [`Core::quiet`]).
    Skipped,
}

/// What [`Core::build`] may take from an earlier core instead of creating it: what does
/// not depend on the image size or the method.
#[derive(Default)]
struct Kept {
    /// The object slots, their mesh buffers and uniforms.
    geometry: Option<SceneGeometry>,
    /// Per light slot, its shadow map, frame and silhouettes (same faces, map size, history).
    lights: Vec<Option<KeptLight>>,
    f_table: Option<wgpu::Texture>,
    timer: Option<PassTimer>,
    /// Frames recorded so far (tickets keep counting).
    frames: u64,
}

impl Core {
    /// Builds the passes for `scene`.
    pub fn new(ctx: &GpuContext, scene: &Scene, options: RenderOptions) -> Result<Self> {
        options.validate()?;
        Self::supports(scene, options.scattering_method())?;
        if options.method == Method::Froxel {
            options.froxel.check_fits(options.size, &ctx.device.limits())?;
        }
        budget::check(&ctx.device.limits(), scene, &options, Self::scene_geometry(scene), None)?;
        let blendable = wgpu::Features::FLOAT32_BLENDABLE;
        if Self::required_features(options.scattering_method()).contains(blendable)
            && !ctx.device.features().contains(blendable)
        {
            return Err(Error::Device(format!(
                "the {} method needs blendable 32-bit float targets (FLOAT32_BLENDABLE), which {} lacks",
                options.method.name(),
                ctx.adapter.name
            )));
        }
        let lights = Self::scene_lights(scene, 0);
        ctx.scoped("renderer creation", || {
            Self::build(&ctx.device, &ctx.queue, scene, &lights, options, Kept::default())
        })?
    }

    /// The device features the `method` needs (hybrid and adaptive over it: blendable 32-bit float
    /// targets, `FLOAT32_BLENDABLE`, for the shadow volumes' MIN/MAX distances). A host
    /// requests them, and what its adapter has of [`Self::optional_features`], when it creates
    /// its device.
    pub fn required_features(method: Method) -> wgpu::Features {
        match method {
            Method::Naive | Method::Raymarch | Method::Froxel | Method::Analytic => wgpu::Features::empty(),
            Method::Hybrid | Method::Adaptive => wgpu::Features::FLOAT32_BLENDABLE,
        }
    }

    /// Whether `method` can render `scene`'s lights and medium ([`Self::supports_lights`]).
    pub fn supports(scene: &Scene, method: Method) -> Result<()> {
        Self::supports_lights(scene, scene.lights.iter().map(|l| &l.light), method)
    }

    /// Whether `method` can render `lights` in `scene`'s medium: a directional light needs a fog
    /// box (scene files are checked on load; scenes built in code here); the froxel method
    /// (its own grid and light falloff, `froxel.wgsl`) takes neither a directional light nor a
    /// fog box yet, and says so; the analytic method takes a fog box only with a directional
    /// light or a point or spot light inside it (its lit runs' closed form needs the light's
    /// whole path in the medium), and says so otherwise. Every other method supports every
    /// light and medium. The error names the light (`light[i]`, slot order) when there are
    /// several.
    pub fn supports_lights<'a>(
        scene: &Scene,
        lights: impl IntoIterator<Item = &'a Light>,
        method: Method,
    ) -> Result<()> {
        let lights: Vec<&Light> = lights.into_iter().collect();
        let several = lights.len() > 1;
        for (i, light) in lights.into_iter().enumerate() {
            Self::supports_light(scene, light, method).map_err(|e| match (e, several) {
                (Error::InvalidOption(m), true) => Error::InvalidOption(format!("light[{i}]: {m}")),
                (e, _) => e,
            })?;
        }
        Ok(())
    }

    fn supports_light(scene: &Scene, light: &Light, method: Method) -> Result<()> {
        let directional = matches!(light.kind, LightKind::Directional { .. });
        if directional && scene.medium.bounds.is_none() {
            return Err(Error::InvalidOption(
                "a directional light needs a bounded medium (medium.bounds): through a medium filling all \
                 space its path would be infinitely long"
                    .into(),
            ));
        }
        // froxel has its own light falloff: it takes neither the fog box nor the orthographic map.
        if method == Method::Froxel && (directional || scene.medium.bounds.is_some()) {
            return Err(Error::InvalidOption(format!(
                "the {} method does not support directional lights or fog boxes (medium.bounds) yet; \
                 naive, raymarch, hybrid, adaptive and analytic do",
                method.name()
            )));
        }
        if let (Method::Analytic, Some(bounds), false, true) =
            (method, scene.medium.bounds, directional, light.volumetric)
        {
            if !bounds.contains(light.position) {
                return Err(Error::InvalidOption(
                    "the analytic method needs a point or spot light inside the fog box (medium.bounds): \
                     outside it, the light's path in the medium has no closed-form airlight; naive, \
                     raymarch, hybrid and adaptive take it"
                        .into(),
                ));
            }
        }
        Ok(())
    }

    /// Features used when present: timestamp queries (per-pass GPU times in the statistics).
    pub fn optional_features() -> wgpu::Features {
        wgpu::Features::TIMESTAMP_QUERY
    }

    /// Builds the passes for `scene` on the host's `device` and `queue`: no instance, adapter,
    /// error scope or error handler of ours, and nothing waits. Errors of wgpu go to the
    /// host's handlers. `lights`: the light slots (see [`Self::record`]).
    pub fn from_device(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        lights: &[Option<Light>],
        options: RenderOptions,
    ) -> Result<Self> {
        Self::check_options(device, scene, &options)?;
        Self::build(device, queue, scene, lights, options, Kept::default())
    }

    /// `scene`'s lights at frame `index` as light slots (light `i` in slot `i`).
    pub(crate) fn scene_lights(scene: &Scene, index: u32) -> Vec<Option<Light>> {
        scene.lights_at(index).into_iter().map(Some).collect()
    }

    /// This core with new `options`, rebuilding only what they change: a change of the
    /// reuse, fallback coverage, precision, march step or sample bound is made in place (the
    /// history stays valid but for a march step or sample bound change, which the next frame
    /// notices); a new image size, method, mask, masked pass or scatter scale rebuilds the
    /// passes that depend on them and keeps the mesh buffers, the silhouette edges, the shadow
    /// maps (when the method keeps the same history), the F table and the timer. The object
    /// slots are kept as they are (a harness's `scene` must have the objects it was built
    /// with). Statistics of frames still in flight are lost on a rebuild. Also says whether it
    /// rebuilt (a harness then rebuilds its passes over the new targets).
    pub fn reconfigured(
        mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        options: RenderOptions,
    ) -> Result<(Self, bool)> {
        self.check_reconfigure(device, scene, &options)?;
        let old = self.options;
        let tuning = |o: RenderOptions| RenderOptions {
            reuse: old.reuse,
            fallback_coverage: old.fallback_coverage,
            precision: old.precision,
            march_step: old.march_step,
            max_samples: old.max_samples,
            ..o
        };
        if tuning(options) == old {
            self.options = options;
            if (options.fallback_coverage, options.precision) != (old.fallback_coverage, old.precision) {
                if let Some(s) = &mut self.schedule {
                    *s = Schedule::new(&masked_arms(&options), options.fallback_coverage);
                }
            }
            return Ok((self, false));
        }
        let history = options.method == Method::Adaptive;
        let slots: Vec<Option<Light>> = self.lights.iter().map(|l| l.as_ref().map(|l| l.light.clone())).collect();
        let lights = std::mem::take(&mut self.lights)
            .into_iter()
            .map(|l| l.filter(|l| lights::map_fits(&l.shadow_map, &l.light, Some(history))).map(LightPasses::into_kept))
            .collect();
        let kept = Kept {
            geometry: Some(self.geometry),
            lights,
            f_table: self.f_table,
            timer: Some(self.timer),
            frames: self.frames,
        };
        Ok((Self::build(device, queue, scene, &slots, options, kept)?, true))
    }

    /// Every reason [`Self::reconfigured`] can refuse `scene` and `options`, checked without
    /// consuming `self`: options out of range, a scene the method does not support
    /// ([`Self::supports`]), a froxel grid over the device's limits, missing device features
    /// (the object slots are kept as they are, so they give no reason). When it passes,
    /// `reconfigured` cannot fail, so a caller that checks first keeps its working core on a
    /// refusal.
    pub fn check_reconfigure(&self, device: &wgpu::Device, scene: &Scene, options: &RenderOptions) -> Result<()> {
        Self::check_options(device, scene, options)
    }

    /// Every reason [`Self::from_device`] can refuse `scene` and `options` on `device`: those
    /// of [`Self::check_options_with`] for `scene`'s objects.
    pub fn check_options(device: &wgpu::Device, scene: &Scene, options: &RenderOptions) -> Result<()> {
        Self::check_options_with(device, scene, options, Self::scene_geometry(scene))
    }

    /// The objects' GPU buffers of `scene` for the memory estimate ([`budget::geometry_bytes`]).
    pub(crate) fn scene_geometry(scene: &Scene) -> u64 {
        budget::geometry_bytes(scene.objects.iter().map(|o| (&o.mesh, o.casts_shadows)))
    }

    /// Every reason to refuse `scene`'s lights and medium with `options` on `device`, the
    /// objects' buffers being `geometry` bytes ([`budget::geometry_bytes`]): options out of
    /// range, a scene the method does not support ([`Self::supports`]), a froxel grid over the
    /// device's limits, missing device features, and a texture over the device's limits or the
    /// whole over [`RenderOptions::memory_budget`] ([`Error::OverBudget`], see `budget.rs`).
    pub(crate) fn check_options_with(
        device: &wgpu::Device,
        scene: &Scene,
        options: &RenderOptions,
        geometry: u64,
    ) -> Result<()> {
        options.validate()?;
        Self::supports(scene, options.scattering_method())?;
        if options.method == Method::Froxel {
            options.froxel.check_fits(options.size, &device.limits())?;
        }
        let missing = Self::required_features(options.scattering_method()) - device.features();
        if !missing.is_empty() {
            return Err(Error::Device(format!(
                "the {} method needs the device features {missing:?}, which the device lacks",
                options.method.name()
            )));
        }
        budget::check(&device.limits(), scene, options, geometry, None)
    }

    /// Fills object slot `slot` (emptied first if filled) with `desc` at `pose`, in place: the
    /// mesh is uploaded on its first use, the uniform buffers double when `slot` is past them,
    /// and every light's shadow volumes get the caster's silhouette list; no pass is rebuilt
    /// and the history stays (the exact mask sees the new object in every pixel it changes).
    /// The mesh must not be empty (checked by the callers).
    ///
    /// Refused, with the slot emptied, when a new caster mesh does not fit the caster arrays
    /// ([`Error::OverBudget`]).
    pub(crate) fn set_object(
        &mut self,
        device: &wgpu::Device,
        slot: usize,
        desc: ObjectDesc,
        pose: glam::Mat4,
    ) -> Result<()> {
        if self.geometry.get(slot).is_some() {
            self.remove_object(slot);
        }
        self.geometry.insert(device, slot, desc, pose)
    }

    /// Empties object slot `slot`, in place (see [`Self::set_object`]).
    pub(crate) fn remove_object(&mut self, slot: usize) {
        if self.geometry.remove(slot).is_none() {
            return;
        }
        self.despawned = true;
        for t in self.temporals_mut() {
            if let Some(thesis) = &mut t.thesis {
                thesis.forget(slot);
            }
        }
    }

    /// Every volumetric light's temporal state.
    fn temporals_mut(&mut self) -> impl Iterator<Item = &mut Temporal> {
        self.lights.iter_mut().flatten().filter_map(|l| l.scattering.as_mut()).filter_map(|s| s.temporal.as_mut())
    }

    /// Every volumetric light's scattering passes, in slot order.
    fn scatterings(&self) -> impl Iterator<Item = &Scattering> {
        self.lights.iter().flatten().filter_map(|l| l.scattering.as_ref())
    }

    /// Places the object of slot `slot` for the next [`Poses::Current`] frame (its uniform is
    /// written only if the pose changed).
    pub(crate) fn set_pose(&mut self, slot: usize, pose: glam::Mat4) {
        self.geometry.set_pose(slot, pose);
    }

    /// The object slots (tests and benchmarks read their capacity and reallocations).
    pub(crate) fn slots(&self) -> &SceneGeometry {
        &self.geometry
    }

    /// Continues `from`'s frame numbering (tickets, the froxel jitter's sequence): for a core
    /// built ahead and swapped in for `from` (`Volumetrics::prepare`), as a rebuilt one would.
    pub(crate) fn continue_numbering(&mut self, from: &Core) {
        self.frames = from.frames;
    }

    /// How many times the object store's buffers grew: the slots' uniforms, the caster arrays
    /// and the silhouette lists of every light (each growth a doubling or more).
    pub(crate) fn store_growths(&self) -> u32 {
        let lists: u32 = self.scatterings().filter_map(|s| s.volumes.as_ref()).map(|v| v.silhouettes.growths()).sum();
        self.geometry.reallocations + self.geometry.array_growths() + lists
    }

    /// Image size.
    pub fn size(&self) -> [u32; 2] {
        self.options.size
    }

    /// Size of the scattering grid (the image size divided by the scatter scale).
    pub fn scatter_size(&self) -> [u32; 2] {
        self.scatter_size
    }

    /// Per volumetric light, in slot order: the fraction of the scattering grid inside its
    /// cull rectangle.
    pub fn light_cull_coverage(&self) -> Vec<f64> {
        let area = (self.scatter_size[0] as f64) * (self.scatter_size[1] as f64);
        let lights = self.lights.iter().flatten().filter(|l| l.scattering.is_some());
        lights.map(|l| ((l.cull[2] - l.cull[0]) as f64) * ((l.cull[3] - l.cull[1]) as f64) / area).collect()
    }

    /// The options it was built with.
    pub fn options(&self) -> RenderOptions {
        self.options
    }

    /// Forgets the temporal history: the next adaptive frame is a full recompute.
    pub fn reset_history(&mut self) {
        for l in self.lights.iter_mut().flatten() {
            l.reset_history();
        }
    }

    /// Refuses a host viewport of another size than the image's.
    pub fn check_viewport(&self, size: [u32; 2]) -> Result<()> {
        if size != self.options.size {
            return Err(Error::InvalidOption(format!(
                "the host's viewport is {}x{}, the renderer's image {}x{} (resize it first)",
                size[0], size[1], self.options.size[0], self.options.size[1]
            )));
        }
        Ok(())
    }

    /// Composites the frame last recorded into the host's HDR `target` (of the image's size
    /// and `format`, blendable): `L = colour·e^{−σt·ds} + Lsctr`, two blended full-screen
    /// draws, after the host drew its colour into `target`.
    pub fn composite_into(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        format: wgpu::TextureFormat,
    ) {
        if self.host_composite.as_ref().is_none_or(|c| c.format() != format) {
            let lsctr = self.lsctr_view();
            self.host_composite = Some(HostCompositePass::new(device, &self.camera, format, &self.targets.view, lsctr));
        }
        let composite = self.host_composite.as_ref().expect("made above");
        composite.record(encoder, &self.camera, target);
    }

    /// In-scattered radiance `Lsctr` (`Rgba32Float`, rgb) of the frame last recorded at full
    /// resolution, every light's summed, for hosts that composite themselves. The same texture
    /// every frame, whatever the lights.
    pub fn lsctr_view(&self) -> &wgpu::TextureView {
        self.upsample.as_ref().map(|u| &u.view).unwrap_or(&self.sum.view)
    }

    /// The texture behind [`Self::lsctr_view`] (`COPY_SRC`).
    pub fn lsctr_texture(&self) -> &wgpu::Texture {
        self.upsample.as_ref().map(|u| &u.texture).unwrap_or(&self.sum.texture)
    }

    /// The `(Ls, ds)` target and the depth buffer (`Depth32Float`, reversed Z, the camera's
    /// `clip_from_view(NEAR)`, sampled-capable) that the frame's `ds` source writes.
    pub fn targets(&self) -> &SurfaceTargets {
        &self.targets
    }

    /// The camera's frame uniform and its bind group (what a harness's passes bind; its layout
    /// is every light's).
    pub fn frame(&self) -> &FrameResources {
        &self.camera
    }

    /// The scene's mesh buffers and per-object uniforms.
    pub fn geometry(&self) -> &SceneGeometry {
        &self.geometry
    }
}
