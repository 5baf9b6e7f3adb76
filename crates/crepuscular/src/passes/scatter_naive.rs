//! Naive single scattering: every pixel's camera ray is marched over `[0, ds]` (thesis Eq. 1)
//! at the scene's sample spacing, one shadow-map lookup per sample, with a fixed per-pixel jitter
//! (the same every frame, so reuse can be bit-exact later). This is the reference method that
//! the hybrid and adaptive methods are measured against.

use super::compute::{self, Slot};
use super::frame::FrameResources;
use crate::gpu::profiling::PassTimer;

/// Format of `Lsctr`.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

/// The naive scattering pass and its `Lsctr` target.
pub struct NaiveScatterPass {
    pipeline: wgpu::ComputePipeline,
    tiled: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    size: [u32; 2],
    /// In-scattered radiance per pixel (rgb).
    pub texture: wgpu::Texture,
    /// View of [`Self::texture`].
    pub view: wgpu::TextureView,
}

impl NaiveScatterPass {
    /// Creates the pass reading the surface target `surface` (`(Ls, ds)`), at `size`.
    pub fn new(
        device: &wgpu::Device,
        frame: &FrameResources,
        surface: &wgpu::TextureView,
        tiles_layout: &wgpu::BindGroupLayout,
        size: [u32; 2],
    ) -> Self {
        let texture = compute::storage_texture(device, "scatter::lsctr", size, FORMAT);
        let view = texture.create_view(&Default::default());
        let layout = compute::layout(device, "scatter naive layout", &[Slot::Texture, Slot::Storage(FORMAT)]);
        let bind_group = compute::bind_views(device, "scatter naive", &layout, &[surface, &view]);
        let source = super::shader_source(&super::scatter_variant(include_str!("../shaders/scatter_naive.wgsl"), &[]));
        let pipeline = compute::pipeline(device, "scatter naive", &source, &frame.layout, &layout);
        let tiled_source =
            super::shader_source(&super::scatter_variant(include_str!("../shaders/scatter_naive.wgsl"), &["TILED"]));
        let tiled = compute::pipeline_with(
            device,
            "scatter naive tiled",
            &tiled_source,
            &[&frame.layout, &layout, tiles_layout],
        );
        Self { pipeline, tiled, bind_group, size, texture, view }
    }

    /// Records the pass.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameResources, timer: &mut PassTimer) {
        compute::dispatch(encoder, "scatter", &self.pipeline, [&frame.bind_group, &self.bind_group], self.size, timer);
    }

    /// Records the pass over the listed tiles only; the other pixels keep their value.
    pub fn record_tiles(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        tiles: &compute::TileList<'_>,
        timer: &mut PassTimer,
    ) {
        compute::dispatch_tiles(encoder, "scatter", &self.tiled, [&frame.bind_group, &self.bind_group], tiles, timer);
    }
}
