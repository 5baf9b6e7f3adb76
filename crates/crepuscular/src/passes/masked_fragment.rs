//! The masked scattering as the thesis does it: a stencil-tested full-screen fragment pass
//! (thesis §5.1–5.2), beside the compute pass over a compacted tile list. The stencil is written
//! from the same per-tile flags the mask set, so both forms recompute the same pixels and give the
//! same bits; which one is the default is decided by measurement (docs/BENCHMARKS.md).

use super::frame::{FrameResources, PingPong};
use super::scatter::{HybridInputs, FORMAT, FRAGMENT};
use super::shader::{Shader, PRELUDE};
use crate::gpu::pipeline::{self, Slot};
use crate::gpu::profiling::PassTimer;
use crate::gpu::targets;

const STENCIL: wgpu::TextureFormat = wgpu::TextureFormat::Stencil8;

/// The stencil write (the stencil-tested scattering is [`FRAGMENT`], declared with the other
/// scattering variants).
const STENCIL_MASK: Shader = Shader {
    label: "stencil mask",
    prelude: PRELUDE,
    wgsl: include_str!("../shaders/stencil_mask.wgsl"),
    defines: &[],
};
/// The pass's own shaders.
pub const SHADERS: &[Shader] = &[STENCIL_MASK];

/// The stencil write and the stencil-tested scattering pass.
pub struct MaskedFragmentPass {
    stencil_view: wgpu::TextureView,
    write: wgpu::RenderPipeline,
    write_group: wgpu::BindGroup,
    scatter: wgpu::RenderPipeline,
    scatter_group: PingPong<wgpu::BindGroup>,
}

impl MaskedFragmentPass {
    /// Creates the passes at scattering size `size`, reading the mask's `tile_flags`.
    pub fn new(
        device: &wgpu::Device,
        frame: &FrameResources,
        inputs: HybridInputs<'_>,
        tile_flags: &wgpu::Buffer,
        size: [u32; 2],
    ) -> Self {
        let stencil = targets::depth_target(device, "temporal::stencil", size, STENCIL);
        let fragment = wgpu::ShaderStages::FRAGMENT;
        let flags_layout =
            pipeline::layout(device, "stencil mask layout", fragment, &[Slot::Buffer { read_only: true }]);
        let write_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("stencil mask"),
            layout: &flags_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: tile_flags.as_entire_binding() }],
        });
        let inputs_layout = pipeline::layout(device, "masked scatter layout", fragment, &[Slot::Texture; 4]);
        let scatter_group = PingPong::like(inputs.surface, |k| {
            pipeline::bind_views(device, "masked scatter", &inputs_layout, &inputs.views(k))
        });
        let stencil_state = |compare, pass_op| {
            let keep = wgpu::StencilOperation::Keep;
            let face = wgpu::StencilFaceState { compare, fail_op: keep, depth_fail_op: keep, pass_op };
            wgpu::DepthStencilState {
                stencil: wgpu::StencilState { front: face, back: face, read_mask: 0xff, write_mask: 0xff },
                ..pipeline::depth_test(STENCIL, false, wgpu::CompareFunction::Always)
            }
        };
        let write = pipeline::render(
            device,
            &pipeline::RenderSpec {
                label: "stencil mask",
                module: &STENCIL_MASK.module(device),
                groups: &[&frame.layout, &flags_layout],
                vertex: "vs_main",
                buffers: &[],
                depth_stencil: Some(stencil_state(wgpu::CompareFunction::Always, wgpu::StencilOperation::Replace)),
                fragment: Some(("fs_main", &[])),
            },
        );
        let scatter = pipeline::render(
            device,
            &pipeline::RenderSpec {
                label: "masked scatter",
                module: &FRAGMENT.module(device),
                groups: &[&frame.layout, &inputs_layout],
                vertex: "vs_fullscreen",
                buffers: &[],
                depth_stencil: Some(stencil_state(wgpu::CompareFunction::Equal, wgpu::StencilOperation::Keep)),
                fragment: Some(("fs_main", &[pipeline::color_target(FORMAT, wgpu::ColorWrites::ALL)])),
            },
        );
        Self { stencil_view: stencil.create_view(&Default::default()), write, write_group, scatter, scatter_group }
    }

    /// Records the stencil write (`all`: every pixel) and the stencil-tested scattering into
    /// `lsctr`, which keeps its values where the stencil is 0.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        lsctr: &wgpu::TextureView,
        all: bool,
        timer: &mut PassTimer,
    ) {
        {
            let stencil = targets::stencil(&self.stencil_view, wgpu::LoadOp::Clear(u32::from(all)));
            let mut pass = targets::render_pass(encoder, "stencil mask pass", &[], stencil, timer.render("stencil"));
            if !all {
                pass.set_pipeline(&self.write);
                pass.set_stencil_reference(1);
                pass.set_bind_group(0, frame.bind_group(), &[]);
                pass.set_bind_group(1, &self.write_group, &[]);
                pass.draw(0..3, 0..1);
            }
        }
        let color = targets::color(lsctr, wgpu::LoadOp::Load);
        let stencil = targets::stencil(&self.stencil_view, wgpu::LoadOp::Load);
        let mut pass = targets::render_pass(encoder, "masked scatter pass", &[color], stencil, timer.render("scatter"));
        pass.set_pipeline(&self.scatter);
        pass.set_stencil_reference(1);
        pass.set_bind_group(0, frame.bind_group(), &[]);
        pass.set_bind_group(1, self.scatter_group.current(frame), &[]);
        pass.draw(0..3, 0..1);
    }
}
