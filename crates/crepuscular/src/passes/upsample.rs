//! Depth-aware upsampling of reduced-resolution scattering (`--scatter-scale 2|4`) to full
//! resolution: bilinear weights times a depth-similarity weight, nearest-depth fallback.

use super::compute::{self, Slot};
use super::frame::FrameResources;
use crate::gpu::profiling::PassTimer;

/// The upsampling pass and its full-resolution `Lsctr` target.
pub struct UpsamplePass {
    pipeline: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    size: [u32; 2],
    /// Full-resolution `Lsctr`.
    pub texture: wgpu::Texture,
    /// View of [`Self::texture`].
    pub view: wgpu::TextureView,
}

impl UpsamplePass {
    /// Upsamples `low` (rgb: `Lsctr`, a: `ds` of its ray) to `size`, guided by `surface`'s `ds`.
    pub fn new(
        device: &wgpu::Device,
        frame: &FrameResources,
        surface: &wgpu::TextureView,
        low: &wgpu::TextureView,
        size: [u32; 2],
    ) -> Self {
        let format = wgpu::TextureFormat::Rgba32Float;
        let texture = compute::storage_texture(device, "scatter::lsctr full", size, format);
        let view = texture.create_view(&Default::default());
        let layout = compute::layout(device, "upsample layout", &[Slot::Texture, Slot::Texture, Slot::Storage(format)]);
        let bind_group = compute::bind_views(device, "upsample", &layout, &[surface, low, &view]);
        let source = super::shader_source(include_str!("../shaders/upsample.wgsl"));
        let pipeline = compute::pipeline(device, "upsample", &source, &frame.layout, &layout);
        Self { pipeline, bind_group, size, texture, view }
    }

    /// Records the pass.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameResources, timer: &mut PassTimer) {
        compute::dispatch(encoder, "upsample", &self.pipeline, [&frame.bind_group, &self.bind_group], self.size, timer);
    }
}
