//! Surface pass: rasterises the scene from the camera; per pixel `(Ls.rgb, ds)` in one
//! `Rgba32Float` target — the direct light of the visible surface (Lambertian, two-sided,
//! shadowed through the shadow map) and its distance from the eye along the ray
//! ([`NO_SURFACE_DS`] where the ray hits nothing: open scenes have a sky).
//!
//! Follows the thesis (Lin): the surface term `Ls` of its Eq. 1 with shadow-map visibility.

use super::frame::{FrameResources, PingPong};
use super::geometry::{SceneGeometry, VERTEX_LAYOUT};
use super::shader::{Shader, PRELUDE};
use crate::gpu::pipeline;
use crate::gpu::profiling::PassTimer;
use crate::gpu::targets;

const SHADER: Shader =
    Shader { label: "surface", prelude: PRELUDE, wgsl: include_str!("../shaders/surface.wgsl"), defines: &[] };
/// The pass's shaders.
#[cfg(test)]
pub const SHADERS: &[Shader] = &[SHADER];

/// `ds` of a pixel whose ray hits no geometry (`NO_SURFACE_DS` in `common.wgsl`; any `ds` of
/// 1e38 or more is read as "no surface"): the ray is integrated through the medium to the fog
/// box's far side, or to infinity when the medium fills all space.
pub const NO_SURFACE_DS: f32 = 3.0e38;

/// Format of the `(Ls, ds)` target.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
/// Format of the surface depth buffer (shared with the shadow-volume pass).
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The surface pass and its targets.
pub struct SurfacePass {
    pipeline: wgpu::RenderPipeline,
    /// `(Ls.rgb, ds)` per pixel (this frame's and last frame's with history).
    pub texture: PingPong<wgpu::Texture>,
    /// Views of [`Self::texture`].
    pub view: PingPong<wgpu::TextureView>,
    /// The depth buffer (read by the shadow-volume pass).
    pub depth_view: wgpu::TextureView,
}

impl SurfacePass {
    /// Creates the pass for images of `size`, with last frame's target kept (`history`) or not.
    pub fn new(
        device: &wgpu::Device,
        frame: &FrameResources,
        geometry: &SceneGeometry,
        size: [u32; 2],
        history: bool,
    ) -> Self {
        let texture = PingPong::new(history, |_| targets::render_target(device, "surface (Ls, ds)", size, FORMAT));
        // Sampled too: a host of the library may read it as its depth buffer (the tests do).
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
        let depth = targets::texture(device, "surface depth", targets::extent(size), 1, DEPTH_FORMAT, usage);
        let pipeline = pipeline::render(
            device,
            &pipeline::RenderSpec {
                label: "surface",
                module: &SHADER.module(device),
                groups: &[&frame.layout, &geometry.object_layout],
                vertex: "vs_main",
                buffers: &[Some(VERTEX_LAYOUT)],
                depth_stencil: Some(pipeline::depth_test(DEPTH_FORMAT, true, wgpu::CompareFunction::Greater)),
                fragment: Some(("fs_main", &[pipeline::color_target(FORMAT, wgpu::ColorWrites::ALL)])),
            },
        );
        let view = texture.map(|t| t.create_view(&Default::default()));
        let depth_view = depth.create_view(&Default::default());
        Self { pipeline, texture, view, depth_view }
    }

    /// Records the pass.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        geometry: &SceneGeometry,
        timer: &mut PassTimer,
    ) {
        // No surface: no light, and ds = NO_SURFACE_DS: the ray goes on through the medium.
        let clear = wgpu::Color { r: 0.0, g: 0.0, b: 0.0, a: NO_SURFACE_DS as f64 };
        let color = targets::color(self.view.current(frame), wgpu::LoadOp::Clear(clear));
        let depth = targets::depth(&self.depth_view, wgpu::LoadOp::Clear(0.0));
        let mut pass = targets::render_pass(encoder, "surface pass", &[color], depth, timer.render("surface"));
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, frame.bind_group(), &[]);
        geometry.draw(&mut pass, 1, false);
    }
}
