//! The frame, in order: animate → shadow map → surface → (shadow volumes) → scattering →
//! (upsample) → composite/tone map.
//!
//! [`Renderer`] owns every pass and target for one scene at one image size. Each call to
//! [`Renderer::render`] renders one frame index from scratch (all state is a function of the
//! frame index) and waits for the GPU, so its wall time is the frame's time.

use std::time::Instant;

use crate::error::Result;
use crate::gpu::profiling::PassTimer;
use crate::gpu::{readback, GpuContext};
use crate::passes::composite::CompositePass;
use crate::passes::frame::{light_faces, FrameResources, FrameUniform};
use crate::passes::geometry::SceneGeometry;
use crate::passes::scatter_hybrid::{f_table_texture, HybridInputs, HybridScatterPass};
use crate::passes::scatter_naive::NaiveScatterPass;
use crate::passes::shadow_map::ShadowMapPass;
use crate::passes::shadow_volumes::ShadowVolumePass;
use crate::passes::surface::SurfacePass;
use crate::passes::upsample::UpsamplePass;
use crate::scene::{LightKind, Scene};

/// How in-scattering is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Ray march every pixel over `[0, ds]` (thesis Eq. 1 by quadrature).
    Naive,
    /// Shadow volumes bound the marched interval; analytic airlight elsewhere (Wyman & Ramsey 2008).
    Hybrid,
}

impl Method {
    /// The method's command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Naive => "naive",
            Method::Hybrid => "hybrid",
        }
    }
}

/// What one frame cost.
#[derive(Clone, Debug)]
pub struct FrameTiming {
    /// Wall time from recording to the GPU finishing (ms).
    pub frame_ms: f64,
    /// GPU time per pass (ms) from timestamp queries, in frame order; empty when the adapter
    /// has no timestamp queries.
    pub passes_ms: Vec<(&'static str, f64)>,
}

/// How to render.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RenderOptions {
    /// Image size (may differ from the scene's camera size).
    pub size: [u32; 2],
    /// Scattering method.
    pub method: Method,
    /// Scattering resolution divisor: 1, 2 or 4.
    pub scatter_scale: u32,
}

impl RenderOptions {
    /// Full-resolution `method` at `size`.
    pub fn new(size: [u32; 2], method: Method) -> Self {
        Self { size, method, scatter_scale: 1 }
    }
}

enum Scatter {
    Naive(NaiveScatterPass),
    Hybrid { volumes: Box<ShadowVolumePass>, pass: HybridScatterPass, _f_table: wgpu::Texture },
}

impl Scatter {
    fn lsctr(&self) -> (&wgpu::Texture, &wgpu::TextureView) {
        match self {
            Scatter::Naive(p) => (&p.texture, &p.view),
            Scatter::Hybrid { pass, .. } => (&pass.texture, &pass.view),
        }
    }
}

/// Renders frames of one scene.
pub struct Renderer {
    options: RenderOptions,
    geometry: SceneGeometry,
    shadow_map: ShadowMapPass,
    frame: FrameResources,
    surface: SurfacePass,
    scatter: Scatter,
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
            let scatter = match options.method {
                Method::Naive => Scatter::Naive(NaiveScatterPass::new(device, &frame, &surface.view, scatter_size)),
                Method::Hybrid => {
                    let volumes = ShadowVolumePass::new(device, &frame, &geometry, scene, size);
                    let f_table = f_table_texture(device, &ctx.queue);
                    let inputs = HybridInputs {
                        surface: &surface.view,
                        front: volumes.front_view(),
                        back: volumes.back_view(),
                        f_table: &f_table.create_view(&Default::default()),
                    };
                    let pass = HybridScatterPass::new(device, &frame, inputs, scatter_size);
                    Scatter::Hybrid { volumes: Box::new(volumes), pass, _f_table: f_table }
                }
            };
            let upsample = (s > 1).then(|| UpsamplePass::new(device, &frame, &surface.view, scatter.lsctr().1, size));
            let lsctr = upsample.as_ref().map(|u| &u.view).unwrap_or(scatter.lsctr().1);
            let composite = CompositePass::new(device, &frame, &surface.view, lsctr, size);
            let timer = PassTimer::new(ctx);
            Self { options, geometry, shadow_map, frame, surface, scatter, upsample, composite, timer }
        })
    }

    /// Image size.
    pub fn size(&self) -> [u32; 2] {
        self.options.size
    }

    /// The options it was built with.
    pub fn options(&self) -> RenderOptions {
        self.options
    }

    /// Renders frame `index` of `scene` and waits for it.
    pub fn render(&mut self, ctx: &GpuContext, scene: &Scene, index: u32) -> Result<FrameTiming> {
        let start = Instant::now();
        ctx.scoped("frame", || -> Result<()> {
            let uniform = FrameUniform::new(scene, self.options.size, self.options.scatter_scale);
            self.frame.update(&ctx.queue, &uniform);
            self.geometry.update(&ctx.queue, scene, index);
            let (faces, _) = light_faces(scene);
            let timer = &mut self.timer;
            timer.begin_frame();
            let mut encoder =
                ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
            self.shadow_map.record(&ctx.queue, &mut encoder, &self.geometry, &faces, timer);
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
                    pass.record(&mut encoder, &self.frame, timer);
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
        Ok(FrameTiming { frame_ms, passes_ms })
    }

    /// The tone-mapped sRGB image of the last frame.
    pub fn read_ldr(&self, ctx: &GpuContext) -> Result<Vec<[u8; 4]>> {
        readback::read_rgba8(ctx, &self.composite.ldr)
    }

    /// Linear radiance of the last frame.
    pub fn read_radiance(&self, ctx: &GpuContext) -> Result<Vec<[f32; 3]>> {
        Ok(readback::read_rgba32f(ctx, &self.composite.hdr)?.into_iter().map(|p| [p[0], p[1], p[2]]).collect())
    }

    /// In-scattered radiance `Lsctr` of the last frame.
    pub fn read_lsctr(&self, ctx: &GpuContext) -> Result<Vec<[f32; 3]>> {
        let texture = self.upsample.as_ref().map(|u| &u.texture).unwrap_or(self.scatter.lsctr().0);
        Ok(readback::read_rgba32f(ctx, texture)?.into_iter().map(|p| [p[0], p[1], p[2]]).collect())
    }

    /// `(d_front, d_back)` per pixel of the last frame (hybrid only).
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

    /// `(Ls.rgb, ds)` of the last frame.
    pub fn read_surface(&self, ctx: &GpuContext) -> Result<Vec<[f32; 4]>> {
        readback::read_rgba32f(ctx, &self.surface.texture)
    }
}
