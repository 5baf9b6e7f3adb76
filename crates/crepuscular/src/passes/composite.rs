//! Composite and tone map: `L = Ls·e^{−σt·ds} + Lsctr` (thesis Eq. 1) into a linear HDR target,
//! then exposure, the ACES filmic fit (Narkowicz 2015) and sRGB encoding into an 8-bit target.

use super::compute::{self, Slot};
use super::frame::FrameResources;
use crate::gpu::profiling::PassTimer;

/// The composite pass and its two outputs.
pub struct CompositePass {
    pipeline: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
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
        surface: &wgpu::TextureView,
        lsctr: &wgpu::TextureView,
        size: [u32; 2],
    ) -> Self {
        let hdr = compute::storage_texture(device, "composite::hdr", size, wgpu::TextureFormat::Rgba32Float);
        let ldr = compute::storage_texture(device, "composite::ldr", size, wgpu::TextureFormat::Rgba8Unorm);
        let layout = compute::layout(
            device,
            "composite layout",
            &[
                Slot::Texture,
                Slot::Texture,
                Slot::Storage(wgpu::TextureFormat::Rgba32Float),
                Slot::Storage(wgpu::TextureFormat::Rgba8Unorm),
            ],
        );
        let bind_group = compute::bind_views(
            device,
            "composite",
            &layout,
            &[surface, lsctr, &hdr.create_view(&Default::default()), &ldr.create_view(&Default::default())],
        );
        let source = super::shader_source(include_str!("../shaders/composite.wgsl"));
        let pipeline = compute::pipeline(device, "composite", &source, &frame.layout, &layout);
        Self { pipeline, bind_group, size, hdr, ldr }
    }

    /// Records the pass.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameResources, timer: &mut PassTimer) {
        compute::dispatch(
            encoder,
            "composite",
            &self.pipeline,
            [&frame.bind_group, &self.bind_group],
            self.size,
            timer,
        );
    }
}
