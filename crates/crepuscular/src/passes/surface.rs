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

/// The surface pass (its pipelines; the targets are the core's).
pub struct SurfacePass {
    /// The first light's draw: writes `(Ls, ds)` and the depth.
    pipeline: wgpu::RenderPipeline,
    /// Every further light's: adds its `Ls` (rgb blended one + one, `ds` kept) where the depth
    /// is the first draw's.
    additive: wgpu::RenderPipeline,
}

impl SurfacePass {
    /// Creates the pass for the frame layout and mesh buffers of `frame` and `geometry` (every
    /// light's frame shares the layout).
    pub fn new(device: &wgpu::Device, frame: &FrameResources, geometry: &SceneGeometry) -> Self {
        let module = SHADER.module(device);
        let add = wgpu::BlendComponent {
            src_factor: wgpu::BlendFactor::One,
            dst_factor: wgpu::BlendFactor::One,
            operation: wgpu::BlendOperation::Add,
        };
        let keep = wgpu::BlendComponent {
            src_factor: wgpu::BlendFactor::Zero,
            dst_factor: wgpu::BlendFactor::One,
            operation: wgpu::BlendOperation::Add,
        };
        let blended = [Some(wgpu::ColorTargetState {
            format: FORMAT,
            blend: Some(wgpu::BlendState { color: add, alpha: keep }),
            write_mask: wgpu::ColorWrites::ALL,
        })];
        let make = |label, depth_stencil, targets: &[Option<wgpu::ColorTargetState>]| {
            pipeline::render(
                device,
                &pipeline::RenderSpec {
                    label,
                    module: &module,
                    groups: &[&frame.layout, &geometry.object_layout],
                    vertex: "vs_main",
                    buffers: &[VERTEX_LAYOUT],
                    depth_stencil: Some(depth_stencil),
                    fragment: Some(("fs_main", targets)),
                },
            )
        };
        let pipeline = make(
            "surface",
            pipeline::depth_test(DEPTH_FORMAT, true, wgpu::CompareFunction::Greater),
            &[pipeline::color_target(FORMAT, wgpu::ColorWrites::ALL)],
        );
        // The same vertices through the same shader: the same depths, so GreaterEqual passes
        // exactly the visible surface.
        let additive = make(
            "surface additive",
            pipeline::depth_test(DEPTH_FORMAT, false, wgpu::CompareFunction::GreaterEqual),
            &blended,
        );
        Self { pipeline, additive }
    }

    /// Records the pass into `into` (the pair slot of `camera`'s parity), lit by each of
    /// `lights` (their frames; none: black surfaces, `ds` still written), timed as `label`.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        label: &'static str,
        camera: &FrameResources,
        lights: &[&FrameResources],
        geometry: &SceneGeometry,
        into: &SurfaceTargets,
        timer: &mut PassTimer,
    ) {
        // No surface: no light, and ds = NO_SURFACE_DS: the ray goes on through the medium.
        let clear = wgpu::Color { r: 0.0, g: 0.0, b: 0.0, a: NO_SURFACE_DS as f64 };
        let color = targets::color(into.view.current(camera), wgpu::LoadOp::Clear(clear));
        let depth = targets::depth(&into.depth_view, wgpu::LoadOp::Clear(0.0));
        let mut pass = targets::render_pass(encoder, label, &[color], depth, timer.render(label));
        // Without a light the camera's uniform (zero intensity) shades the surfaces black.
        let first = lights.first().copied().unwrap_or(camera);
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, first.bind_group(), &[]);
        geometry.draw(&mut pass, 1, false);
        if lights.len() > 1 {
            pass.set_pipeline(&self.additive);
            for light in &lights[1..] {
                pass.set_bind_group(0, light.bind_group(), &[]);
                geometry.draw(&mut pass, 1, false);
            }
        }
    }
}
