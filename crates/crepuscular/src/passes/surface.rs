//! Surface pass (the harness's own surface shading, not the core's): rasterises the scene from
//! the camera into the core's [`SurfaceTargets`]; per pixel `(Ls.rgb, ds)` — the direct light
//! of the visible surface (Lambertian, two-sided, shadowed through the shadow map) and its
//! distance from the eye along the ray ([`NO_SURFACE_DS`] where the ray hits nothing: open
//! scenes have a sky) — and the depth buffer. A host of the library shades its own surfaces
//! and never builds this pass.
//!
//! Follows the thesis (Lin): the surface term `Ls` of its Eq. 1 with shadow-map visibility.

use super::frame::FrameResources;
use super::geometry::{SceneGeometry, VERTEX_LAYOUT};
use super::shader::{Shader, OBJECT_PRELUDE};
use super::surface_targets::{SurfaceTargets, DEPTH_FORMAT, FORMAT, NO_SURFACE_DS};
use crate::gpu::pipeline;
use crate::gpu::profiling::PassTimer;
use crate::gpu::targets;

const SHADER: Shader =
    Shader { label: "surface", prelude: OBJECT_PRELUDE, wgsl: include_str!("../shaders/surface.wgsl"), defines: &[] };
/// The pass's shaders.
#[cfg(test)]
pub const SHADERS: &[Shader] = &[SHADER];

/// The surface pass (its pipeline; the targets are the core's).
pub struct SurfacePass {
    pipeline: wgpu::RenderPipeline,
}

impl SurfacePass {
    /// Creates the pass for the frame uniform and mesh buffers of `frame` and `geometry`.
    pub fn new(device: &wgpu::Device, frame: &FrameResources, geometry: &SceneGeometry) -> Self {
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
        Self { pipeline }
    }

    /// Records the pass into `into`.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        geometry: &SceneGeometry,
        into: &SurfaceTargets,
        timer: &mut PassTimer,
    ) {
        // No surface: no light, and ds = NO_SURFACE_DS: the ray goes on through the medium.
        let clear = wgpu::Color { r: 0.0, g: 0.0, b: 0.0, a: NO_SURFACE_DS as f64 };
        let color = targets::color(into.view.current(frame), wgpu::LoadOp::Clear(clear));
        let depth = targets::depth(&into.depth_view, wgpu::LoadOp::Clear(0.0));
        let mut pass = targets::render_pass(encoder, "surface pass", &[color], depth, timer.render("surface"));
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, frame.bind_group(), &[]);
        geometry.draw(&mut pass, 1, false);
    }
}
