//! Composite and tone map: `L = Ls·e^{−σt·ds} + Lsctr` (thesis Eq. 1) into a linear HDR target,
//! then exposure, the ACES filmic fit (Narkowicz 2015) and sRGB encoding into an 8-bit target.

use super::compute::{self, Over};
use super::frame::{FrameResources, PingPong};
use super::shader::{Shader, PRELUDE};
use crate::gpu::pipeline;
use crate::gpu::profiling::PassTimer;
use crate::gpu::targets;

const SHADER: Shader =
    Shader { label: "composite", prelude: PRELUDE, wgsl: include_str!("../shaders/composite.wgsl"), defines: &[] };
/// The pass's shaders.
#[cfg(test)]
pub const SHADERS: &[Shader] = &[SHADER];

/// The composite pass and its two outputs.
pub struct CompositePass {
    pipeline: wgpu::ComputePipeline,
    bind_group: PingPong<wgpu::BindGroup>,
    size: [u32; 2],
    /// Linear radiance (rgb), `Rgba32Float`.
    pub hdr: wgpu::Texture,
    /// Tone-mapped sRGB-encoded colour, `Rgba8Unorm`.
    pub ldr: wgpu::Texture,
}

impl CompositePass {
    /// Creates the pass combining `surface` (`(Ls, ds)`) and `lsctr`, at `size`.
    pub fn new(
        device: &wgpu::Device,
        frame: &FrameResources,
        surface: &PingPong<wgpu::TextureView>,
        lsctr: &wgpu::TextureView,
        size: [u32; 2],
    ) -> Self {
        let (hdr_format, ldr_format) = (wgpu::TextureFormat::Rgba32Float, wgpu::TextureFormat::Rgba8Unorm);
        let hdr = targets::storage_texture(device, "composite::hdr", size, hdr_format);
        let ldr = targets::storage_texture(device, "composite::ldr", size, ldr_format);
        let (hdr_view, ldr_view) = (hdr.create_view(&Default::default()), ldr.create_view(&Default::default()));
        let outputs = [(&hdr_view, hdr_format), (&ldr_view, ldr_format)];
        let (layout, bind_group) =
            compute::texture_groups(device, "composite", surface, |k| vec![surface.slot(k), lsctr], &outputs);
        let groups: &[_] = &[&frame.layout, &layout];
        let pipeline = pipeline::compute(device, "composite", &SHADER.module(device), Some(groups), "main");
        Self { pipeline, bind_group, size, hdr, ldr }
    }

    /// Records the pass.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameResources, timer: &mut PassTimer) {
        let groups = [frame.bind_group(), self.bind_group.current(frame)];
        compute::dispatch(encoder, "composite", &self.pipeline, groups, Over::Pixels(self.size), timer);
    }
}
