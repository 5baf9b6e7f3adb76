//! Shadow volumes (Wyman & Ramsey 2008, after Crow 1977): per pixel the front-most and
//! back-most shadow-polygon distance in front of the visible surface.
//!
//! Each frame the casters' silhouette edges are found ([`super::silhouettes`]) and the vertex
//! shader extrudes each into a quad away from the light. The quads are rasterised with
//! the surface pass's depth buffer (test on, write off), and two `R32Float` targets blend the
//! eye distance with MIN (`d_front`) and MAX (`d_back`). A pixel no polygon reaches keeps
//! `d_front = NONE_FRONT`, `d_back = 0`.

use super::frame::{FrameResources, PingPong};
use super::geometry::SceneGeometry;
use super::shader::{Shader, OBJECT_PRELUDE};
use super::silhouettes::Silhouettes;
use crate::gpu::pipeline;
use crate::gpu::profiling::PassTimer;
use crate::gpu::targets;

const WGSL: &str = include_str!("../shaders/shadow_volumes.wgsl");
/// Extrusion and rasterisation of the quads (vertex `vs_main`, fragments `fs_main` and, for the
/// thesis mask, `fs_mask`).
const DRAW: Shader = Shader { label: "shadow volumes", prelude: OBJECT_PRELUDE, wgsl: WGSL, defines: &[] };
/// The pass's shaders.
#[cfg(test)]
pub const SHADERS: &[Shader] = &[DRAW];

/// Format of the two distance targets.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;
/// `d_front` where no shadow polygon covers the pixel.
pub const NONE_FRONT: f32 = 3.0e38;

/// The shadow-volume pass and its `d_front`, `d_back` targets.
pub struct ShadowVolumePass {
    pipeline: wgpu::RenderPipeline,
    /// The casters' silhouette edges.
    pub silhouettes: Silhouettes,
    shader: wgpu::ShaderModule,
    /// Nearest shadow-polygon distance per pixel ([`NONE_FRONT`] where none); this frame's and
    /// last frame's with history, like `back`.
    pub front: PingPong<wgpu::Texture>,
    /// Farthest shadow-polygon distance per pixel in front of the surface (0 where none).
    pub back: PingPong<wgpu::Texture>,
    front_view: PingPong<wgpu::TextureView>,
    back_view: PingPong<wgpu::TextureView>,
}

impl ShadowVolumePass {
    /// Builds edge lists of every shadow caster (or keeps `silhouettes`, built before for the
    /// same object slots, frame layout and geometry: they do not depend on the image size) and the
    /// pass at `size`, with last frame's targets kept (`history`) or not.
    pub fn new(
        device: &wgpu::Device,
        frame: &FrameResources,
        geometry: &SceneGeometry,
        silhouettes: Option<Silhouettes>,
        size: [u32; 2],
        history: bool,
    ) -> Self {
        let silhouettes = silhouettes.unwrap_or_else(|| Silhouettes::new(device, frame, geometry));
        let front = PingPong::new(history, |_| targets::render_target(device, "shadow volumes::front", size, FORMAT));
        let back = PingPong::new(history, |_| targets::render_target(device, "shadow volumes::back", size, FORMAT));
        let shader = DRAW.module(device);
        // MIN (d_front) or MAX (d_back) of the eye distances.
        let target = |operation| {
            let c = wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::One,
                dst_factor: wgpu::BlendFactor::One,
                operation,
            };
            let blend = Some(wgpu::BlendState { color: c, alpha: c });
            Some(wgpu::ColorTargetState { format: FORMAT, blend, write_mask: wgpu::ColorWrites::RED })
        };
        let pipeline = pipeline::render(
            device,
            &pipeline::RenderSpec {
                label: "shadow volumes",
                module: &shader,
                groups: &[&frame.layout, &geometry.object_array_layout, silhouettes.draw_layout()],
                vertex: "vs_main",
                buffers: &[],
                depth_stencil: Some(pipeline::depth_test(
                    super::surface_targets::DEPTH_FORMAT,
                    false,
                    wgpu::CompareFunction::Greater,
                )),
                fragment: Some(("fs_main", &[target(wgpu::BlendOperation::Min), target(wgpu::BlendOperation::Max)])),
            },
        );
        let front_view = front.map(|t| t.create_view(&Default::default()));
        let back_view = back.map(|t| t.create_view(&Default::default()));
        Self { pipeline, silhouettes, shader, front, back, front_view, back_view }
    }

    /// The shadow-volume shader module (vertex entry `vs_main`, fragment entry `fs_mask`) and
    /// the group-2 layout its vertex stage needs, for other pipelines drawing the quads.
    pub fn vertex_stage(&self) -> (&wgpu::ShaderModule, &wgpu::BindGroupLayout) {
        (&self.shader, self.silhouettes.draw_layout())
    }

    /// Views of `d_front`.
    pub fn front_view(&self) -> &PingPong<wgpu::TextureView> {
        &self.front_view
    }
    /// Views of `d_back`.
    pub fn back_view(&self) -> &PingPong<wgpu::TextureView> {
        &self.back_view
    }

    /// Records the pass; `depth` is the surface pass's depth buffer.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        geometry: &SceneGeometry,
        depth: &wgpu::TextureView,
        timer: &mut PassTimer,
    ) {
        self.silhouettes.record(encoder, frame, geometry, timer);
        let clear = |v: f64| wgpu::LoadOp::Clear(wgpu::Color { r: v, g: 0.0, b: 0.0, a: 0.0 });
        let colors = [
            targets::color(self.front_view.current(frame), clear(NONE_FRONT as f64)),
            targets::color(self.back_view.current(frame), clear(0.0)),
        ];
        let depth = targets::depth(depth, wgpu::LoadOp::Load);
        let mut pass =
            targets::render_pass(encoder, "shadow volumes pass", &colors, depth, timer.render("shadow volumes"));
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, frame.bind_group(), &[]);
        self.silhouettes.list().draw(&mut pass, &geometry.object_arrays[0]);
    }
}
