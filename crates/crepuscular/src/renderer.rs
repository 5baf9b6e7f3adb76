//! The frame, in order: animate → shadow map → surface → (shadow volumes) → (temporal mask) →
//! scattering → (upsample) → composite/tone map.
//!
//! [`Renderer`] owns every pass and target for one scene at one image size. Each call to
//! [`Renderer::render`] renders one frame index and waits for the GPU, so its wall time is the
//! frame's time. `naive` and `hybrid` recompute everything every frame; `adaptive` (the
//! thesis's method, on top of `hybrid`) keeps last frame's `Lsctr` and recomputes only the tiles
//! its mask selects (see [`crate::passes::temporal_mask`]), with a full recompute on the first
//! frame, when the camera, light, medium or a static object changed, and every `reuse` frames;
//! otherwise the [`Schedule`] picks the frame's way by measured cost: a full recompute (the
//! automatic fallback) or the exact mask at one of its precisions.

use std::time::Instant;

use crate::error::Result;
use crate::gpu::profiling::PassTimer;
use crate::gpu::{readback, GpuContext};
use crate::passes::composite::CompositePass;
use crate::passes::compute;
use crate::passes::frame::{light_faces, FrameResources, FrameUniform};
use crate::passes::geometry::SceneGeometry;
use crate::passes::masked_fragment::MaskedFragmentPass;
use crate::passes::scatter_hybrid::{f_table_texture, HybridInputs, HybridScatterPass};
use crate::passes::scatter_naive::NaiveScatterPass;
use crate::passes::shadow_map::ShadowMapPass;
use crate::passes::shadow_volumes::ShadowVolumePass;
use crate::passes::surface::SurfacePass;
use crate::passes::temporal_mask::{coverage, tile_coverage, MaskInputs, MaskKind, MaskTile, Precision, TemporalMask};
use crate::passes::thesis_mask::ThesisMaskPass;
use crate::passes::upsample::UpsamplePass;
use crate::scene::{LightKind, Scene};
use crate::schedule::{Arm, Schedule};

/// How in-scattering is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Ray march every pixel over `[0, ds]` (thesis Eq. 1 by quadrature).
    Naive,
    /// Shadow volumes bound the marched interval; analytic airlight elsewhere (Wyman & Ramsey 2008).
    Hybrid,
    /// `hybrid` on the pixels a temporal mask selects; last frame's `Lsctr` elsewhere (the thesis).
    Adaptive,
}

impl Method {
    /// The method's command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Naive => "naive",
            Method::Hybrid => "hybrid",
            Method::Adaptive => "adaptive",
        }
    }
}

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
    /// The dispatched 8×8 tiles of scattering pixels and their recomputed pixels (masked
    /// adaptive frames only; empty for full ones).
    pub tiles: Vec<MaskTile>,
}

/// How to render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    /// Image size (may differ from the scene's camera size).
    pub size: [u32; 2],
    /// Scattering method.
    pub method: Method,
    /// Scattering resolution divisor: 1, 2 or 4.
    pub scatter_scale: u32,
    /// Mask of the adaptive method.
    pub mask: MaskKind,
    /// Reused frame number `N` of the adaptive method: a full recompute every `N` frames
    /// (`None`: never, after the first).
    pub reuse: Option<u32>,
    /// Coverage above which the adaptive method skips its mask and recomputes everything
    /// (judged on the last masked frame's coverage); `> 1` disables the fallback, the
    /// measured-cost one included (see [`Schedule`]).
    pub fallback_coverage: f64,
    /// Precision of the exact mask; `None`: the cheapest, measured (see [`Schedule`]).
    pub precision: Option<Precision>,
    /// How the adaptive method runs its masked scattering.
    pub masked_pass: MaskedPass,
}

/// The two forms of the masked scattering (DESIGN §4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MaskedPass {
    /// A compute pass over the compacted list of 8×8 tiles, indirect dispatch (the default:
    /// measured faster on lavapipe, docs/BENCHMARKS.md).
    Tiles,
    /// A stencil-tested full-screen fragment pass (the thesis's form).
    Stencil,
}

/// Default [`RenderOptions::fallback_coverage`]: above it a masked frame is predicted to cost
/// as much as a full one (mask work plus tile overhead; see docs/BENCHMARKS.md).
pub const DEFAULT_FALLBACK_COVERAGE: f64 = 0.85;

impl RenderOptions {
    /// Full-resolution `method` at `size`, exact mask, `reuse` 3 (the thesis's default).
    pub fn new(size: [u32; 2], method: Method) -> Self {
        Self {
            size,
            method,
            scatter_scale: 1,
            mask: MaskKind::Exact,
            reuse: Some(3),
            fallback_coverage: DEFAULT_FALLBACK_COVERAGE,
            precision: None,
            masked_pass: MaskedPass::Tiles,
        }
    }
}

enum Scatter {
    Naive(NaiveScatterPass),
    Hybrid { volumes: Box<ShadowVolumePass>, pass: HybridScatterPass, f_table: wgpu::Texture },
}

impl Scatter {
    fn lsctr(&self) -> (&wgpu::Texture, &wgpu::TextureView) {
        match self {
            Scatter::Naive(p) => (&p.texture, &p.view),
            Scatter::Hybrid { pass, .. } => (&pass.texture, &pass.view),
        }
    }
}

/// What decides whether history may be reused at all: everything but the moving objects.
#[derive(Clone, Debug, PartialEq)]
struct StaticSignature {
    camera: crate::scene::Camera,
    light: crate::scene::Light,
    medium: crate::scene::Medium,
    statics: Vec<(usize, [f32; 16])>,
}

impl StaticSignature {
    fn of(scene: &Scene) -> Self {
        Self {
            camera: scene.camera.clone(),
            light: scene.light.clone(),
            medium: scene.medium,
            statics: scene
                .objects
                .iter()
                .enumerate()
                .filter(|(_, o)| o.motion.is_none())
                .map(|(i, o)| (i, o.transform.matrix().to_cols_array()))
                .collect(),
        }
    }
}

struct Temporal {
    mask: TemporalMask,
    fragment: Option<MaskedFragmentPass>,
    thesis: Option<ThesisMaskPass>,
    /// Frame index of the history (the thesis mask draws that frame's poses).
    last_index: u32,
    /// Signature of the scene the history belongs to (`None`: no history yet).
    history: Option<StaticSignature>,
    frames_since_full: u32,
    schedule: Schedule,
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

/// What the frame uniform (written to its buffer) and the shadow-map faces were computed for:
/// they do not depend on the frame index, and their far planes walk the whole animation, so
/// they are computed once and again only when the camera, light, medium, render settings or a
/// static object change.
struct FrameConstants {
    key: (StaticSignature, crate::scene::RenderSettings, crate::scene::Timeline),
    faces: Vec<glam::Mat4>,
}

/// Renders frames of one scene.
pub struct Renderer {
    options: RenderOptions,
    constants: Option<FrameConstants>,
    scatter_size: [u32; 2],
    geometry: SceneGeometry,
    shadow_map: ShadowMapPass,
    frame: FrameResources,
    surface: SurfacePass,
    scatter: Scatter,
    temporal: Option<Temporal>,
    upsample: Option<UpsamplePass>,
    composite: CompositePass,
    timer: PassTimer,
}

impl Renderer {
    /// Builds the passes for `scene`.
    pub fn new(ctx: &GpuContext, scene: &Scene, options: RenderOptions) -> Result<Self> {
        if ![1, 2, 4].contains(&options.scatter_scale) {
            return Err(crate::Error::Device(format!(
                "scatter scale must be 1, 2 or 4, got {}",
                options.scatter_scale
            )));
        }
        if options.reuse == Some(0) {
            return Err(crate::Error::Device("the reused frame number must be at least 1".into()));
        }
        if options.method != Method::Naive && !ctx.device.features().contains(wgpu::Features::FLOAT32_BLENDABLE) {
            return Err(crate::Error::Device(format!(
                "the {} method needs blendable 32-bit float targets (FLOAT32_BLENDABLE), which {} lacks",
                options.method.name(),
                ctx.adapter.name
            )));
        }
        let size = options.size;
        let s = options.scatter_scale;
        let scatter_size = [size[0].div_ceil(s), size[1].div_ceil(s)];
        ctx.scoped("renderer creation", || {
            let device = &ctx.device;
            let geometry = SceneGeometry::new(device, scene);
            let faces = match scene.light.kind {
                LightKind::Spot { .. } => 1,
                LightKind::Point => 6,
            };
            let shadow_map = ShadowMapPass::new(device, &geometry, faces, scene.light.shadow_map_size);
            let frame = FrameResources::new(device, &shadow_map.array_view);
            let surface = SurfacePass::new(device, &frame, &geometry, size);
            let tiles_layout = compute::tiles_layout(device);
            let scatter = match options.method {
                Method::Naive => {
                    Scatter::Naive(NaiveScatterPass::new(device, &frame, &surface.view, &tiles_layout, scatter_size))
                }
                Method::Hybrid | Method::Adaptive => {
                    let volumes = ShadowVolumePass::new(device, &frame, &geometry, scene, size);
                    let f_table = f_table_texture(device, &ctx.queue);
                    let inputs = HybridInputs {
                        surface: &surface.view,
                        front: volumes.front_view(),
                        back: volumes.back_view(),
                        f_table: &f_table.create_view(&Default::default()),
                    };
                    let pass = HybridScatterPass::new(device, &frame, inputs, &tiles_layout, scatter_size);
                    Scatter::Hybrid { volumes: Box::new(volumes), pass, f_table }
                }
            };
            let temporal = (options.method == Method::Adaptive).then(|| {
                let Scatter::Hybrid { volumes, f_table, .. } = &scatter else {
                    unreachable!("adaptive builds hybrid passes")
                };
                let thesis = (options.mask == MaskKind::Thesis)
                    .then(|| ThesisMaskPass::new(device, &frame, &geometry, volumes, scene, size));
                let inputs = MaskInputs {
                    surface: &surface.texture,
                    distances: Some((&volumes.front, &volumes.back)),
                    shadow_map: &shadow_map.texture,
                    thesis: thesis.as_ref().map(|t| t.view()),
                };
                let mask = TemporalMask::new(device, &frame, &tiles_layout, &inputs, scatter_size);
                let fragment = (options.masked_pass == MaskedPass::Stencil).then(|| {
                    let inputs = HybridInputs {
                        surface: &surface.view,
                        front: volumes.front_view(),
                        back: volumes.back_view(),
                        f_table: &f_table.create_view(&Default::default()),
                    };
                    MaskedFragmentPass::new(device, &frame, inputs, mask.tile_flags(), scatter_size)
                });
                Temporal {
                    mask,
                    fragment,
                    thesis,
                    last_index: 0,
                    history: None,
                    frames_since_full: 0,
                    schedule: Schedule::new(&masked_arms(&options), options.fallback_coverage),
                }
            });
            let upsample = (s > 1).then(|| UpsamplePass::new(device, &frame, &surface.view, scatter.lsctr().1, size));
            let lsctr = upsample.as_ref().map(|u| &u.view).unwrap_or(scatter.lsctr().1);
            let composite = CompositePass::new(device, &frame, &surface.view, lsctr, size);
            let timer = PassTimer::new(ctx);
            Self {
                options,
                constants: None,
                scatter_size,
                geometry,
                shadow_map,
                frame,
                surface,
                scatter,
                temporal,
                upsample,
                composite,
                timer,
            }
        })
    }

    /// Checks that a `size` image fits `ctx`'s device, before anything is created: each side
    /// within `max_texture_dimension_2d`, and the largest target (RGBA32F) with its read-back
    /// buffer (rows padded to 256 bytes) within `max_buffer_size`. Past those, creating the
    /// targets or mapping the read-back fails later with a less telling GPU error.
    pub fn check_size(ctx: &GpuContext, size: [u32; 2]) -> Result<()> {
        let limits = ctx.device.limits();
        let [w, h] = size;
        let too_big = |why: String| {
            Err(crate::Error::Device(format!(
                "a {w}x{h} image is too big for this adapter ({}): {why}",
                ctx.adapter.name
            )))
        };
        let max_side = limits.max_texture_dimension_2d;
        if w.max(h) > max_side {
            return too_big(format!("a texture side may be at most {max_side} pixels (max_texture_dimension_2d)"));
        }
        let bytes = |[w, h]: [u32; 2]| {
            (w as u64 * 16).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as u64)
                * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as u64
                * h as u64
        };
        if bytes(size) > limits.max_buffer_size {
            // The largest square that fits, for the message.
            let (mut lo, mut hi) = (0u32, max_side);
            while lo < hi {
                let mid = lo + (hi - lo).div_ceil(2);
                if bytes([mid, mid]) <= limits.max_buffer_size {
                    lo = mid
                } else {
                    hi = mid - 1
                }
            }
            return too_big(format!(
                "reading back one RGBA32F target takes {} bytes, over max_buffer_size {} (the largest square image is {lo}x{lo})",
                bytes(size),
                limits.max_buffer_size
            ));
        }
        Ok(())
    }

    /// Image size.
    pub fn size(&self) -> [u32; 2] {
        self.options.size
    }

    /// Size of the scattering grid (the image size divided by the scatter scale).
    pub fn scatter_size(&self) -> [u32; 2] {
        self.scatter_size
    }

    /// The options it was built with.
    pub fn options(&self) -> RenderOptions {
        self.options
    }

    /// Forgets the temporal history: the next adaptive frame is a full recompute.
    pub fn reset_history(&mut self) {
        if let Some(t) = &mut self.temporal {
            t.history = None;
        }
    }

    /// Renders frame `index` of `scene` and waits for it.
    pub fn render(&mut self, ctx: &GpuContext, scene: &Scene, index: u32) -> Result<FrameTiming> {
        let start = Instant::now();
        // Adaptive: full or masked, decided before recording.
        let signature = StaticSignature::of(scene);
        let plan = self.temporal.as_ref().map(|t| {
            let signature = signature.clone();
            let valid = t.history.as_ref() == Some(&signature);
            let reuse_reached = self.options.reuse.is_some_and(|n| t.frames_since_full + 1 >= n);
            let arm = if !valid || reuse_reached { Arm::Full } else { t.schedule.next() };
            (signature, arm, t.schedule.needs_history(arm))
        });
        let key = (signature, scene.render, scene.timeline);
        if self.constants.as_ref().is_none_or(|c| c.key != key) {
            let uniform = FrameUniform::new(scene, self.options.size, self.options.scatter_scale);
            self.frame.update(&ctx.queue, &uniform);
            self.constants = Some(FrameConstants { key, faces: light_faces(scene).0 });
        }
        let constants = self.constants.as_ref().expect("set above");
        ctx.scoped("frame", || -> Result<()> {
            let faces = &constants.faces;
            self.geometry.update(&ctx.queue, scene, index);
            let timer = &mut self.timer;
            timer.begin_frame();
            let mut encoder =
                ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
            self.shadow_map.record(&ctx.queue, &mut encoder, &self.geometry, faces, timer);
            self.surface.record(&mut encoder, &self.frame, &self.geometry, timer);
            match &self.scatter {
                Scatter::Naive(pass) => pass.record(&mut encoder, &self.frame, timer),
                Scatter::Hybrid { volumes, pass, .. } => {
                    volumes.record(
                        &ctx.queue,
                        &mut encoder,
                        &self.frame,
                        &self.geometry,
                        &self.surface.depth_view,
                        timer,
                    );
                    match (&self.temporal, &plan) {
                        (Some(t), Some((_, arm, keep_history))) => {
                            let (kind, precision) = match *arm {
                                Arm::Full => (MaskKind::All, Precision::Coarse),
                                Arm::Exact(p) => (MaskKind::Exact, p),
                                Arm::Thesis => (MaskKind::Thesis, Precision::Coarse),
                            };
                            if let (Some(thesis), MaskKind::Thesis) = (&t.thesis, kind) {
                                self.geometry.update_previous(&ctx.queue, scene, t.last_index);
                                thesis.record(&ctx.queue, &mut encoder, &self.frame, &self.geometry, volumes);
                            }
                            match (&t.fragment, *arm) {
                                // A full frame of the compute form is the plain full-screen
                                // dispatch: the same per-pixel function, so the same bits, with
                                // no mask or tile list to pay for.
                                (None, Arm::Full) => pass.record(&mut encoder, &self.frame, timer),
                                (None, _) => {
                                    t.mask.record(&ctx.queue, &mut encoder, &self.frame, kind, precision, timer);
                                    pass.record_tiles(&mut encoder, &self.frame, &t.mask.tile_list(), timer)
                                }
                                (Some(f), _) => {
                                    t.mask.record(&ctx.queue, &mut encoder, &self.frame, kind, precision, timer);
                                    f.record(&mut encoder, &self.frame, &pass.view, kind == MaskKind::All, timer)
                                }
                            }
                            let inputs = MaskInputs {
                                surface: &self.surface.texture,
                                distances: Some((&volumes.front, &volumes.back)),
                                shadow_map: &self.shadow_map.texture,
                                thesis: None,
                            };
                            if *keep_history {
                                t.mask.record_history(&mut encoder, &inputs);
                            }
                            if *arm != Arm::Full {
                                t.mask.record_tile_readback(&mut encoder);
                            }
                        }
                        _ => pass.record(&mut encoder, &self.frame, timer),
                    }
                }
            }
            if let Some(u) = &self.upsample {
                u.record(&mut encoder, &self.frame, timer);
            }
            self.composite.record(&mut encoder, &self.frame, timer);
            timer.resolve(&mut encoder);
            ctx.queue.submit([encoder.finish()]);
            ctx.wait_idle()
        })??;
        let frame_ms = start.elapsed().as_secs_f64() * 1e3;
        let passes_ms = self.timer.read(ctx)?;
        let (arm, tiles, coverage_now) = match (&mut self.temporal, plan) {
            (Some(t), Some((signature, arm, keep_history))) => {
                let full = arm == Arm::Full;
                let tiles = if full { Vec::new() } else { t.mask.read_tiles(ctx)? };
                let covered = if full { 1.0 } else { coverage(&tiles, self.scatter_size) };
                t.schedule.record(arm, frame_ms, covered);
                t.history = keep_history.then_some(signature);
                t.last_index = index;
                t.frames_since_full = if full { 0 } else { t.frames_since_full + 1 };
                (arm, tiles, covered)
            }
            _ => (Arm::Full, Vec::new(), 1.0),
        };
        let tiles_now = if arm == Arm::Full { 1.0 } else { tile_coverage(&tiles, self.scatter_size) };
        Ok(FrameTiming {
            frame_ms,
            passes_ms,
            full: arm == Arm::Full,
            arm,
            coverage: coverage_now,
            tile_coverage: tiles_now,
            tiles,
        })
    }

    /// The tone-mapped sRGB image of the last frame.
    pub fn read_ldr(&self, ctx: &GpuContext) -> Result<Vec<[u8; 4]>> {
        readback::read_rgba8(ctx, &self.composite.ldr)
    }

    /// Linear radiance of the last frame.
    pub fn read_radiance(&self, ctx: &GpuContext) -> Result<Vec<[f32; 3]>> {
        Ok(readback::read_rgba32f(ctx, &self.composite.hdr)?.into_iter().map(|p| [p[0], p[1], p[2]]).collect())
    }

    /// In-scattered radiance `Lsctr` of the last frame at full resolution (upsampled if the
    /// scattering runs at reduced resolution).
    pub fn read_lsctr(&self, ctx: &GpuContext) -> Result<Vec<[f32; 3]>> {
        let texture = self.upsample.as_ref().map(|u| &u.texture).unwrap_or(self.scatter.lsctr().0);
        Ok(readback::read_rgba32f(ctx, texture)?.into_iter().map(|p| [p[0], p[1], p[2]]).collect())
    }

    /// `Lsctr` on the scattering grid itself (what temporal reuse keeps), rgb.
    pub fn read_scatter(&self, ctx: &GpuContext) -> Result<Vec<[f32; 3]>> {
        Ok(readback::read_rgba32f(ctx, self.scatter.lsctr().0)?.into_iter().map(|p| [p[0], p[1], p[2]]).collect())
    }

    /// `(d_front, d_back)` per pixel of the last frame (hybrid and adaptive only).
    pub fn read_shadow_distances(&self, ctx: &GpuContext) -> Result<Option<(Vec<f32>, Vec<f32>)>> {
        match &self.scatter {
            Scatter::Hybrid { volumes, .. } => {
                let f = readback::read_texture(ctx, &volumes.front, 4)?;
                let b = readback::read_texture(ctx, &volumes.back, 4)?;
                Ok(Some((bytemuck::cast_slice(&f).to_vec(), bytemuck::cast_slice(&b).to_vec())))
            }
            Scatter::Naive(_) => Ok(None),
        }
    }

    /// The first face of the light's shadow map of the last frame (depth per texel in [0, 1],
    /// 1 where no caster is; row-major) and its side in texels. A spot light has one face; a
    /// point light's cube has six.
    pub fn read_shadow_map(&self, ctx: &GpuContext) -> Result<(u32, Vec<f32>)> {
        let bytes = readback::read_texture(ctx, &self.shadow_map.texture, 4)?;
        Ok((self.shadow_map.texture.width(), bytemuck::cast_slice(&bytes).to_vec()))
    }

    /// The tone-mapped sRGB target (`Rgba8Unorm`, copyable) of the last frame, so that a viewer
    /// can copy it into its own frame on the GPU instead of reading it back.
    pub fn ldr_texture(&self) -> &wgpu::Texture {
        &self.composite.ldr
    }

    /// `(Ls.rgb, ds)` of the last frame.
    pub fn read_surface(&self, ctx: &GpuContext) -> Result<Vec<[f32; 4]>> {
        readback::read_rgba32f(ctx, &self.surface.texture)
    }
}
