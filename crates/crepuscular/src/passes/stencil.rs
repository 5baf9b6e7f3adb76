//! The stencil of the masked scattering as the thesis does it (thesis §5.1–5.2), profiler scope
//! "stencil": a full-screen pass writes stencil 1 on the pixels the temporal mask set, from the
//! same per-tile pixel masks the compact tile list is made of, so the stencil-tested fragment form
//! of the scattering ([`super::scatter::ScatterPass::record_stencilled`]) recomputes the same
//! pixels as the compute form over the tile list and gives the same bits; which form is the
//! default is decided by measurement (docs/BENCHMARKS.md).

use super::frame::FrameResources;
use super::shader::{Shader, PRELUDE};
use crate::gpu::pipeline::{self, Slot};
use crate::gpu::profiling::PassTimer;
use crate::gpu::targets;

/// Format of the stencil.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Stencil8;

const SHADER: Shader = Shader {
    label: "stencil mask",
    prelude: PRELUDE,
    wgsl: include_str!("../shaders/stencil_mask.wgsl"),
    defines: &[],
};
/// The pass's shaders.
#[cfg(test)]
pub const SHADERS: &[Shader] = &[SHADER];

/// A stencil test against the reference with `compare`, `pass_op` where it passes (both faces),
/// no depth.
pub fn stencil_test(compare: wgpu::CompareFunction, pass_op: wgpu::StencilOperation) -> wgpu::DepthStencilState {
    let keep = wgpu::StencilOperation::Keep;
    let face = wgpu::StencilFaceState { compare, fail_op: keep, depth_fail_op: keep, pass_op };
    wgpu::DepthStencilState {
        stencil: wgpu::StencilState { front: face, back: face, read_mask: 0xff, write_mask: 0xff },
        ..pipeline::depth_test(FORMAT, false, wgpu::CompareFunction::Always)
    }
}

/// The stencil and its write.
pub struct StencilPass {
    view: wgpu::TextureView,
    write: wgpu::RenderPipeline,
    write_group: wgpu::BindGroup,
}

impl StencilPass {
    /// Creates the stencil at scattering size `size`, written from the mask's `tile_flags`.
    pub fn new(device: &wgpu::Device, frame: &FrameResources, tile_flags: &wgpu::Buffer, size: [u32; 2]) -> Self {
        let stencil = targets::depth_target(device, "temporal::stencil", size, FORMAT);
        let flags_layout = pipeline::layout(
            device,
            "stencil mask layout",
            wgpu::ShaderStages::FRAGMENT,
            &[Slot::Buffer { read_only: true }],
        );
        let write_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("stencil mask"),
            layout: &flags_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: tile_flags.as_entire_binding() }],
        });
        let write = pipeline::render(
            device,
            &pipeline::RenderSpec {
                label: "stencil mask",
                module: &SHADER.module(device),
                groups: &[&frame.layout, &flags_layout],
                vertex: "vs_main",
                buffers: &[],
                depth_stencil: Some(stencil_test(wgpu::CompareFunction::Always, wgpu::StencilOperation::Replace)),
                fragment: Some(("fs_main", &[])),
            },
        );
        Self { view: stencil.create_view(&Default::default()), write, write_group }
    }

    /// The stencil (1: recompute).
    pub fn view(&self) -> &wgpu::TextureView {
        &self.view
    }

    /// Records the stencil write (`all`: every pixel).
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameResources, all: bool, timer: &mut PassTimer) {
        let stencil = targets::stencil(&self.view, wgpu::LoadOp::Clear(u32::from(all)));
        let mut pass = targets::render_pass(encoder, "stencil mask pass", &[], stencil, timer.render("stencil"));
        if !all {
            pass.set_pipeline(&self.write);
            pass.set_stencil_reference(1);
            pass.set_bind_group(0, frame.bind_group(), &[]);
            pass.set_bind_group(1, &self.write_group, &[]);
            pass.draw(0..3, 0..1);
        }
    }
}
