//! The harness over the core (the CLI's, the tests' and the viewer's renderer): TOML scenes
//! and their animations, its own surface shading and tone map, headless rendering, read-backs
//! and `--check`. [`Renderer`] owns a `Core` (every volumetric pass, `core.rs`) and the two
//! passes the core has none of: the surface pass (`passes/surface.rs`: `(Ls, ds)` by
//! rasterising the scene, recorded into the core's targets after its shadow map) and the tone
//! map (`passes/composite.rs`: `L = Ls·e^{−σt·ds} + Lsctr` into its HDR and LDR targets,
//! recorded after the core's scattering).
//!
//! The frame: animate → the core's shadow map → our surface pass → the core's shadow volumes,
//! mask, scattering and upsample → our tone map. [`Renderer::render`] is the CLI's path:
//! [`Renderer::record`] into one encoder, submit, wait, collect at once, so its wall time is
//! the frame's time. [`Renderer::record_with_depth`] and [`Renderer::record_view`] take `ds`
//! from a host's depth buffer instead (the core's host path, driven by a scene file).
//!
//! Follows the thesis (H.-Y. Lin): its Eq. 1, `L = Ls·e^{−σt·ds} + Lsctr`, with the surface
//! term shaded here.

use std::time::Instant;

use crate::core::{Core, DsSource, Harness, Output, Poses};
use crate::error::Result;
use crate::gpu::profiling::PassTimer;
use crate::gpu::{readback, GpuContext};
use crate::passes::antialias::AntialiasPass;
use crate::passes::composite::CompositePass;
use crate::passes::frame::FrameResources;
use crate::passes::geometry::SceneGeometry;
use crate::passes::surface::SurfacePass;
use crate::passes::surface_targets::SurfaceTargets;
use crate::scene::Scene;

pub use crate::core::{HostDepth, HostView, CAMERA_NEAR};
/// The largest [`Renderer::with_antialias`] factor (samples per pixel side).
pub const MAX_ANTIALIAS: u32 = crate::passes::antialias::MAX_FACTOR;
pub use crate::options::{
    Arm, Base, FrameStats, FrameTicket, FroxelOptions, MaskTile, MaskedPass, Method, RenderOptions, Reuse,
    ScatterScale, ShadowFilter, ARM_PASSES, DEFAULT_FALLBACK_COVERAGE, DEFAULT_MEMORY_BUDGET, DEFAULT_RAYMARCH_STEPS,
    MASK_PASSES,
};

/// What one frame cost and did.
#[derive(Clone, Debug)]
pub struct FrameTiming {
    /// Wall time from recording to the GPU finishing (ms).
    pub frame_ms: f64,
    /// GPU time per pass (ms) from timestamp queries, in frame order; empty when the adapter
    /// has no timestamp queries.
    pub passes_ms: Vec<(&'static str, f64)>,
    /// Whether every pixel was recomputed.
    pub full: bool,
    /// How the frame was rendered (`Full` for naive and hybrid).
    pub arm: Arm,
    /// Fraction of scattering pixels recomputed.
    pub coverage: f64,
    /// Fraction of scattering pixels inside the dispatched 8×8 tiles (≥ `coverage`).
    pub tile_coverage: f64,
    /// Per volumetric light, in slot order: the fraction of its scattering pixels recomputed.
    pub light_coverage: Vec<f64>,
    /// Volumetric lights that recomputed nothing, no mask either (see [`FrameStats::skipped_lights`]).
    pub skipped_lights: usize,
    /// The dispatched 8×8 tiles of scattering pixels and their recomputed pixels (masked
    /// adaptive frames only; empty for full ones).
    pub tiles: Vec<MaskTile>,
}

/// The harness's own passes, over the core's targets.
struct OwnPasses {
    surface: SurfacePass,
    tone_map: CompositePass,
    /// The supersampled surfaces and the edges' in-scattering (factor ≥ 2 only).
    antialias: Option<AntialiasPass>,
}

impl OwnPasses {
    /// The passes over `core`'s frame uniform, mesh buffers, `(Ls, ds)` target and `Lsctr`, at
    /// `antialias` samples per pixel side (1: the pixel centres alone).
    fn new(device: &wgpu::Device, queue: &wgpu::Queue, core: &Core, antialias: u32) -> Self {
        let (frame, targets) = (core.frame(), core.targets());
        let surface = SurfacePass::new(device, frame, core.geometry());
        if antialias < 2 {
            let tone_map = CompositePass::new(device, frame, &targets.view, core.lsctr_view(), core.size());
            return Self { surface, tone_map, antialias: None };
        }
        let filter = core.options().shadow_filter();
        let aa =
            AntialiasPass::new(device, queue, frame, &targets.view, core.lsctr_view(), core.size(), antialias, filter);
        let tone_map = CompositePass::antialiased(device, frame, &aa, core.lsctr_view(), core.size());
        Self { surface, tone_map, antialias: Some(aa) }
    }

    /// Samples per pixel side.
    fn factor(&self) -> u32 {
        self.antialias.as_ref().map_or(1, |a| a.factor)
    }
}

impl Harness for OwnPasses {
    fn record_surface(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        camera: &FrameResources,
        lights: &[&FrameResources],
        geometry: &SceneGeometry,
        targets: &SurfaceTargets,
        timer: &mut PassTimer,
    ) {
        self.surface.record(encoder, "surface", camera, lights, geometry, targets, timer);
        if let Some(aa) = &self.antialias {
            aa.record_samples(encoder, &self.surface, camera, lights, geometry, timer);
        }
    }

    fn record_output(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        camera: &FrameResources,
        volumetric: &[&FrameResources],
        timer: &mut PassTimer,
    ) {
        if let Some(aa) = &self.antialias {
            aa.record_edges(encoder, camera, volumetric, timer);
        }
        self.tone_map.record(encoder, camera, timer);
    }
}

/// Renders frames of one scene: the core (`core.rs`) and the harness's surface shading and
/// tone map (see the [module documentation](self)).
pub struct Renderer {
    core: Core,
    own: OwnPasses,
}

impl Renderer {
    /// Builds the passes for `scene`.
    pub fn new(ctx: &GpuContext, scene: &Scene, options: RenderOptions) -> Result<Self> {
        Self::check_memory(&ctx.device, scene, &options, 1)?;
        let core = Core::new(ctx, scene, options)?;
        let own = ctx.scoped("renderer creation", || OwnPasses::new(&ctx.device, &ctx.queue, &core, 1))?;
        Ok(Self { core, own })
    }

    /// The device features the `method` needs (hybrid and adaptive: blendable 32-bit float
    /// targets, `FLOAT32_BLENDABLE`, for the shadow volumes' MIN/MAX distances). A host
    /// requests them, and what its adapter has of [`Self::optional_features`], when it creates
    /// its device.
    pub fn required_features(method: Method) -> wgpu::Features {
        Core::required_features(method)
    }

    /// Whether `method` can render `scene`'s light and medium: a directional light needs a fog
    /// box (scene files are checked on load; scenes built in code here); the froxel method
    /// takes neither a directional light nor a fog box yet, the analytic method no point or spot
    /// light outside a fog box, and they say so (`Core::supports`). Every other method
    /// supports every light and medium.
    pub fn supports(scene: &Scene, method: Method) -> Result<()> {
        Core::supports(scene, method)
    }

    /// Features used when present: timestamp queries (per-pass GPU times in the statistics).
    pub fn optional_features() -> wgpu::Features {
        Core::optional_features()
    }

    /// Builds the passes for `scene` on the host's `device` and `queue`: no instance, adapter,
    /// error scope or error handler of ours, and nothing waits. Errors of wgpu go to the
    /// host's handlers.
    pub fn from_device(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        options: RenderOptions,
    ) -> Result<Self> {
        Self::check_memory(device, scene, &options, 1)?;
        let core = Core::from_device(device, queue, scene, &Core::scene_lights(scene, 0), options)?;
        let own = OwnPasses::new(device, queue, &core, 1);
        Ok(Self { core, own })
    }

    /// This renderer with new `options`, rebuilding only what they change: a change of the
    /// reuse, fallback coverage, precision, march step or sample bound is made in place (the
    /// history stays valid but for a march step or sample bound change, which the next frame
    /// notices); a new image size, method, mask, masked pass or scatter scale rebuilds the
    /// passes that depend on them (with the surface pass and tone map over the new targets)
    /// and keeps the mesh buffers, the silhouette edges, the shadow map (when the method keeps
    /// the same history), the F table and the timer. `scene` must have the objects `self` was
    /// built with. Statistics of frames still in flight are lost on a rebuild.
    pub fn reconfigured(
        self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        options: RenderOptions,
    ) -> Result<Self> {
        let factor = self.own.factor();
        Self::check_memory(device, scene, &options, factor)?;
        let (core, rebuilt) = self.core.reconfigured(device, queue, scene, options)?;
        let own = if rebuilt { OwnPasses::new(device, queue, &core, factor) } else { self.own };
        Ok(Self { core, own })
    }

    /// This renderer with its surfaces supersampled at `factor`×`factor` samples per pixel
    /// (1: one sample at the pixel centre, as built; at most [`MAX_ANTIALIAS`]) and the
    /// in-scattering at depth edges averaged over the pixel's area (`passes/antialias.rs`,
    /// docs/ALGORITHM.md "Anti-aliased edges"): the final image (`read_radiance`, `read_ldr`)
    /// is the pixel's area mean; `Lsctr` and every other read-back stay the centre's. Kept
    /// through [`Self::reconfigured`]. `scene` is the one it was built for (the memory check).
    pub fn with_antialias(
        self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        factor: u32,
    ) -> Result<Self> {
        if !(1..=MAX_ANTIALIAS).contains(&factor) {
            return Err(crate::Error::InvalidOption(format!(
                "antialias must be in [1, {MAX_ANTIALIAS}] samples per pixel side, got {factor}"
            )));
        }
        Self::check_memory(device, scene, &self.core.options(), factor)?;
        let own = OwnPasses::new(device, queue, &self.core, factor);
        Ok(Self { own, ..self })
    }

    /// Samples per pixel side of the surfaces (see [`Self::with_antialias`]).
    pub fn antialias(&self) -> u32 {
        self.own.factor()
    }

    /// The memory check of the core and this harness's own targets together (see
    /// [`RenderOptions::memory_budget`]), before anything is made. Options out of range are
    /// left to the core's checks, which name them.
    fn check_memory(device: &wgpu::Device, scene: &Scene, options: &RenderOptions, antialias: u32) -> Result<()> {
        if options.validate().is_err() || Core::supports(scene, options.scattering_method()).is_err() {
            return Ok(());
        }
        let geometry = Core::scene_geometry(scene);
        crate::core::budget::check(&device.limits(), scene, options, geometry, Some((options.size, antialias)))
    }

    /// Checks that a `size` image fits `ctx`'s device, before anything is created: each side
    /// within `max_texture_dimension_2d`, and the largest target (RGBA32F) with its read-back
    /// buffer (rows padded to 256 bytes) within `max_buffer_size`. Past those, creating the
    /// targets or mapping the read-back fails later with a less telling GPU error.
    pub fn check_size(ctx: &GpuContext, size: [u32; 2]) -> Result<()> {
        Core::check_size(ctx, size)
    }

    /// Image size.
    pub fn size(&self) -> [u32; 2] {
        self.core.size()
    }

    /// Size of the scattering grid (the image size divided by the scatter scale).
    pub fn scatter_size(&self) -> [u32; 2] {
        self.core.scatter_size()
    }

    /// Per volumetric light of the last frame, in slot order: the fraction of the scattering
    /// grid inside its cull rectangle (what its full recompute dispatches).
    pub fn light_cull_coverage(&self) -> Vec<f64> {
        self.core.light_cull_coverage()
    }

    /// The options it was built with.
    pub fn options(&self) -> RenderOptions {
        self.core.options()
    }

    /// Forgets the temporal history: the next adaptive frame is a full recompute.
    pub fn reset_history(&mut self) {
        self.core.reset_history();
    }

    /// Renders frame `index` of `scene` and waits for it: [`Self::record`] into one encoder
    /// (inside the context's error scopes), submit, wait, then take the frame's statistics
    /// at once (so that the schedule learns from each frame before the next, with the frame's
    /// wall time less its fixed passes as its cost). The CLI's path.
    ///
    /// Any object may move between frames, by its motion or by the caller changing its
    /// `transform` (a [`Scene`] is plain data): the adaptive method keeps its history, and the
    /// exact mask stays bit-exact. The objects themselves (their number, meshes, shadow
    /// casting) are those `self` was built with.
    pub fn render(&mut self, ctx: &GpuContext, scene: &Scene, index: u32) -> Result<FrameTiming> {
        let start = Instant::now();
        let ticket = ctx.scoped("frame", || -> Result<FrameTicket> {
            let mut encoder =
                ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
            let ticket = self.record(&ctx.device, &ctx.queue, &mut encoder, scene, index)?;
            ctx.queue.submit([encoder.finish()]);
            ctx.wait_idle()?;
            Ok(ticket)
        })??;
        let frame_ms = start.elapsed().as_secs_f64() * 1e3;
        let stats = self.core.collect_with(&ctx.device, Some((ticket.frame, frame_ms)))?;
        let stats = stats.into_iter().find(|s| s.ticket.frame == ticket.frame);
        let FrameStats { passes_ms, coverage, tile_coverage, light_coverage, skipped_lights, tiles, .. } = stats
            .unwrap_or_else(|| FrameStats {
                // No read-back slot was free (frames recorded by `record` and not collected).
                ticket,
                passes_ms: Vec::new(),
                coverage: if ticket.full { 1.0 } else { f64::NAN },
                tile_coverage: if ticket.full { 1.0 } else { f64::NAN },
                light_coverage: Vec::new(),
                skipped_lights: 0,
                tiles: Vec::new(),
            });
        Ok(FrameTiming {
            frame_ms,
            passes_ms,
            full: ticket.full,
            arm: ticket.arm,
            coverage,
            tile_coverage,
            light_coverage,
            skipped_lights,
            tiles,
        })
    }

    /// Records frame `index` of `scene` into the host's `encoder`: the core's passes with our
    /// surface pass and tone map. It neither submits nor waits: the host submits `encoder`
    /// when it likes, then calls [`Self::collect`], which hands back the statistics of earlier
    /// frames as they arrive. The history (what the adaptive method reuses) is booked here, so
    /// frames may be recorded back to back.
    ///
    /// Any object may move between frames (see [`Self::render`]).
    pub fn record(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        index: u32,
    ) -> Result<FrameTicket> {
        let own = &self.own;
        self.core.record(
            device,
            queue,
            encoder,
            scene,
            &Core::scene_lights(scene, index),
            Poses::At(index),
            DsSource::Harness(own),
            Output::Harness(own),
        )
    }

    /// [`Self::record`] with `ds` reconstructed from the host's depth buffer instead of our
    /// surface pass (whose `Ls` is then 0: the host has its colour, see
    /// [`Self::composite_into`]). The exact mask stays bit-exact on this path. Refused on an
    /// antialiased renderer ([`Self::with_antialias`]): its samples are of our surface pass,
    /// which the host's depth replaces.
    pub fn record_with_depth(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        index: u32,
        depth: &HostDepth<'_>,
    ) -> Result<FrameTicket> {
        if self.own.antialias.is_some() {
            return Err(crate::Error::InvalidOption(
                "record_with_depth takes the host's depth in place of our surface pass, whose samples an \
                 antialiased renderer averages: build it with antialias 1"
                    .into(),
            ));
        }
        let ds = DsSource::Host { depth: depth.view, clip_from_view: depth.clip_from_view, view_from_world: None };
        self.core.record(
            device,
            queue,
            encoder,
            scene,
            &Core::scene_lights(scene, index),
            Poses::At(index),
            ds,
            Output::Harness(&self.own),
        )
    }

    /// Records frame `index` of `scene` seen from the host's `view` into the host's `encoder`
    /// ([`Self::record`]'s contract: no submit, no wait) and composites it into the host's
    /// target (`view.target`, of `format`): `ds` from the host's depth buffer, the rays from
    /// its matrices (not the scene camera), `L = colour·e^{−σt·ds} + Lsctr` blended into its
    /// colour. Our surface pass and tone map are not recorded. `view.size` must be the image
    /// size (see [`Self::reconfigured`] to resize). The exact mask stays bit-exact on this path.
    #[allow(clippy::too_many_arguments)]
    pub fn record_view(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        index: u32,
        view: &HostView<'_>,
        format: wgpu::TextureFormat,
    ) -> Result<FrameTicket> {
        self.core.check_viewport(view.size)?;
        let ds = DsSource::Host {
            depth: view.depth,
            clip_from_view: view.clip_from_view,
            view_from_world: Some(view.view_from_world),
        };
        let output = Output::Host { target: view.target, format };
        self.core.record(device, queue, encoder, scene, &Core::scene_lights(scene, index), Poses::At(index), ds, output)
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
        self.core.composite_into(device, encoder, target, format);
    }

    /// In-scattered radiance `Lsctr` (`Rgba32Float`, rgb) of the frame last recorded at full
    /// resolution, for hosts that composite themselves.
    pub fn lsctr_view(&self) -> &wgpu::TextureView {
        self.core.lsctr_view()
    }

    /// The texture behind [`Self::lsctr_view`] (`COPY_SRC`).
    pub fn lsctr_texture(&self) -> &wgpu::Texture {
        self.core.lsctr_texture()
    }

    /// The depth buffer our surface pass draws (`Depth32Float`, reversed Z, the camera's
    /// `clip_from_view(NEAR)`), sampled-capable: what a host with no depth of its own (or a
    /// test) may feed to [`Self::record_with_depth`].
    pub fn depth_view(&self) -> &wgpu::TextureView {
        &self.core.targets().depth_view
    }

    /// The statistics of the frames recorded so far that have arrived, oldest first, without
    /// waiting: starts the read-back of the frames recorded since the last call (call it after
    /// submitting them), polls the device without blocking, and takes what is ready (usually a
    /// frame or more late). The schedule learns from them: a frame's cost is the GPU time of
    /// its [`ARM_PASSES`] or, without timestamp queries, the fraction of the scattering grid
    /// dispatched.
    pub fn collect(&mut self, device: &wgpu::Device) -> Result<Vec<FrameStats>> {
        self.core.collect(device)
    }

    /// [`Self::collect`] after waiting for the GPU to finish everything submitted: every
    /// submitted frame's statistics. For the end of a run or a test, not for the per-frame path.
    pub fn collect_all(&mut self, device: &wgpu::Device) -> Result<Vec<FrameStats>> {
        self.core.collect_all(device)
    }

    /// The in-scattered radiance `Lsctr` (`Rgba32Float`, rgb) of the last frame recorded, on
    /// the scattering grid (what the adaptive method reuses; [`Self::scatter_size`]), for
    /// hosts that composite it themselves or copy it (`COPY_SRC`). Valid once the frame's
    /// encoder was submitted, until the next frame is recorded.
    pub fn scatter_texture(&self) -> &wgpu::Texture {
        self.core.scatter_texture()
    }

    /// The tone-mapped sRGB image of the last frame.
    pub fn read_ldr(&self, ctx: &GpuContext) -> Result<Vec<[u8; 4]>> {
        readback::read_rgba8(ctx, &self.own.tone_map.ldr)
    }

    /// Linear radiance of the last frame.
    pub fn read_radiance(&self, ctx: &GpuContext) -> Result<Vec<[f32; 3]>> {
        Ok(readback::read_rgba32f(ctx, &self.own.tone_map.hdr)?.into_iter().map(|p| [p[0], p[1], p[2]]).collect())
    }

    /// In-scattered radiance `Lsctr` of the last frame at full resolution (upsampled if the
    /// scattering runs at reduced resolution).
    pub fn read_lsctr(&self, ctx: &GpuContext) -> Result<Vec<[f32; 3]>> {
        self.core.read_lsctr(ctx)
    }

    /// `Lsctr` on the scattering grid itself (what temporal reuse keeps), rgb.
    pub fn read_scatter(&self, ctx: &GpuContext) -> Result<Vec<[f32; 3]>> {
        self.core.read_scatter(ctx)
    }

    /// `(d_front, d_back)` per pixel of the last frame (hybrid and adaptive only); `d_front` is
    /// infinite where no shadow polygon covers the pixel (`d_back` 0 there).
    pub fn read_shadow_distances(&self, ctx: &GpuContext) -> Result<Option<(Vec<f32>, Vec<f32>)>> {
        self.core.read_shadow_distances(ctx)
    }

    /// The first face of the light's shadow map of the last frame (depth per texel in [0, 1],
    /// 1 where no caster is; row-major) and its side in texels. A spot light has one face; a
    /// point light's cube has six.
    pub fn read_shadow_map(&self, ctx: &GpuContext) -> Result<(u32, Vec<f32>)> {
        self.core.read_shadow_map(ctx)
    }

    /// Every face of the first light's shadow map of the last frame with the matrices it was
    /// drawn with: the CPU reference's shadow-map visibility
    /// ([`crate::physics::reference::ReferenceWorld::with_shadow_map`]).
    pub fn read_shadow_map_visibility(
        &self,
        ctx: &GpuContext,
    ) -> Result<crate::physics::reference::ShadowMapVisibility> {
        self.core.read_shadow_map_visibility(ctx, None)
    }

    /// [`Self::read_shadow_map_visibility`] of the scene's light `light`.
    pub fn read_light_shadow_map_visibility(
        &self,
        ctx: &GpuContext,
        light: usize,
    ) -> Result<crate::physics::reference::ShadowMapVisibility> {
        self.core.read_shadow_map_visibility(ctx, Some(light))
    }

    /// The tone-mapped sRGB target (`Rgba8Unorm`, copyable) of the last frame, so that a viewer
    /// can copy it into its own frame on the GPU instead of reading it back.
    pub fn ldr_texture(&self) -> &wgpu::Texture {
        &self.own.tone_map.ldr
    }

    /// `(Ls.rgb, ds)` of the last frame.
    pub fn read_surface(&self, ctx: &GpuContext) -> Result<Vec<[f32; 4]>> {
        self.core.read_surface(ctx)
    }
}
