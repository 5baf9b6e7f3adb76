//! Depth-aware upsampling of reduced-resolution scattering (`--scatter-scale 2|4`) to full
//! resolution: bilinear weights times a depth-similarity weight, nearest-depth fallback.
//!
//! Follows Wyman & Ramsey 2008 (scattering at reduced resolution, upsampled depth-aware), the
//! weights those of joint bilateral upsampling (Kopf, Cohen, Lischinski, Uyttendaele, SIGGRAPH
//! 2007) with depth as the guide.

use super::compute::{self, Over};
use super::frame::{FrameResources, PingPong};
use super::shader::{Shader, PRELUDE};
use crate::gpu::pipeline;
use crate::gpu::profiling::PassTimer;
use crate::gpu::targets;

const SHADER: Shader =
    Shader { label: "upsample", prelude: PRELUDE, wgsl: include_str!("../shaders/upsample.wgsl"), defines: &[] };
/// The pass's shaders.
#[cfg(test)]
pub const SHADERS: &[Shader] = &[SHADER];

/// The upsampling pass and its full-resolution `Lsctr` target.
pub struct UpsamplePass {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    bind_group: PingPong<wgpu::BindGroup>,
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
        surface: &PingPong<wgpu::TextureView>,
        low: &wgpu::TextureView,
        size: [u32; 2],
    ) -> Self {
        let format = wgpu::TextureFormat::Rgba32Float;
        let texture = targets::storage_texture(device, "scatter::lsctr full", size, format);
        let view = texture.create_view(&Default::default());
        let (layout, bind_group) =
            compute::texture_groups(device, "upsample", surface, |k| vec![surface.slot(k), low], &[(&view, format)]);
        let groups: &[_] = &[&frame.layout, &layout];
        let pipeline = pipeline::compute(device, "upsample", &SHADER.module(device), Some(groups), "main");
        Self { pipeline, layout, bind_group, size, texture, view }
    }

    /// Reads `low` from now on (another light's target, or the lights' sum), into the same
    /// full-resolution target.
    pub fn rebind(&mut self, device: &wgpu::Device, surface: &PingPong<wgpu::TextureView>, low: &wgpu::TextureView) {
        self.bind_group = PingPong::like(surface, |k| {
            pipeline::bind_views(device, "upsample", &self.layout, &[surface.slot(k), low, &self.view])
        });
    }

    /// Records the pass.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameResources, timer: &mut PassTimer) {
        let groups = [frame.bind_group(), self.bind_group.current(frame)];
        compute::dispatch(encoder, "upsample", &self.pipeline, groups, Over::Pixels(self.size), timer);
    }
}
