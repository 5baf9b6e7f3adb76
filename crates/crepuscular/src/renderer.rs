//! The frame, in order: animate → shadow map → surface → scattering → composite/tone map.
//!
//! [`Renderer`] owns every pass and target for one scene at one image size. Each call to
//! [`Renderer::render`] renders one frame index from scratch (all state is a function of the
//! frame index) and waits for the GPU, so its wall time is the frame's time.

use std::time::Instant;

use crate::error::Result;
use crate::gpu::{readback, GpuContext};
use crate::passes::composite::CompositePass;
use crate::passes::frame::{light_faces, FrameResources, FrameUniform};
use crate::passes::geometry::SceneGeometry;
use crate::passes::scatter_naive::NaiveScatterPass;
use crate::passes::shadow_map::ShadowMapPass;
use crate::passes::surface::SurfacePass;
use crate::scene::{LightKind, Scene};

/// How in-scattering is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Ray march every pixel over `[0, ds]` (thesis Eq. 1 by quadrature).
    Naive,
}

impl Method {
    /// The method's command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Naive => "naive",
        }
    }
}

/// What one frame cost.
#[derive(Clone, Copy, Debug)]
pub struct FrameTiming {
    /// Wall time from recording to the GPU finishing (ms).
    pub frame_ms: f64,
}

/// Renders frames of one scene.
pub struct Renderer {
    size: [u32; 2],
    geometry: SceneGeometry,
    shadow_map: ShadowMapPass,
    frame: FrameResources,
    surface: SurfacePass,
    scatter: NaiveScatterPass,
    composite: CompositePass,
}

impl Renderer {
    /// Builds the passes for `scene` at image `size` (which may differ from the scene's camera size).
    pub fn new(ctx: &GpuContext, scene: &Scene, size: [u32; 2]) -> Result<Self> {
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
            let scatter = NaiveScatterPass::new(device, &frame, &surface.view, size);
            let composite = CompositePass::new(device, &frame, &surface.view, &scatter.view, size);
            Self { size, geometry, shadow_map, frame, surface, scatter, composite }
        })
    }

    /// Image size.
    pub fn size(&self) -> [u32; 2] {
        self.size
    }

    /// Renders frame `index` of `scene` and waits for it.
    pub fn render(&mut self, ctx: &GpuContext, scene: &Scene, index: u32) -> Result<FrameTiming> {
        let start = Instant::now();
        ctx.scoped("frame", || -> Result<()> {
            let uniform = FrameUniform::new(scene, index, self.size);
            self.frame.update(&ctx.queue, &uniform);
            self.geometry.update(&ctx.queue, scene, index);
            let (faces, _) = light_faces(scene, index);
            let mut encoder =
                ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
            self.shadow_map.record(&ctx.queue, &mut encoder, &self.geometry, &faces);
            self.surface.record(&mut encoder, &self.frame, &self.geometry);
            self.scatter.record(&mut encoder, &self.frame);
            self.composite.record(&mut encoder, &self.frame);
            ctx.queue.submit([encoder.finish()]);
            ctx.wait_idle()
        })??;
        Ok(FrameTiming { frame_ms: start.elapsed().as_secs_f64() * 1e3 })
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
        Ok(readback::read_rgba32f(ctx, &self.scatter.texture)?.into_iter().map(|p| [p[0], p[1], p[2]]).collect())
    }

    /// `(Ls.rgb, ds)` of the last frame.
    pub fn read_surface(&self, ctx: &GpuContext) -> Result<Vec<[f32; 4]>> {
        readback::read_rgba32f(ctx, &self.surface.texture)
    }
}
