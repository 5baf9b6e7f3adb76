//! Composite and tone map: `L = Ls·e^{−σt·ds} + Lsctr` (thesis Eq. 1) into a linear HDR target,
//! then exposure, the ACES filmic fit (Narkowicz 2015) and sRGB encoding into an 8-bit target.

use super::antialias::AntialiasPass;
use super::compute::{self, Over};
use super::frame::{FrameResources, PingPong};
use super::shader::{Shader, PRELUDE};
use crate::gpu::pipeline::{self, Slot};
use crate::gpu::profiling::PassTimer;
use crate::gpu::targets;

const SHADER: Shader =
    Shader { label: "composite", prelude: PRELUDE, wgsl: include_str!("../shaders/composite.wgsl"), defines: &[] };
/// Its antialiased form: the mean over the pixel's samples (`antialias.rs`).
const ANTIALIASED: Shader = Shader { defines: &["ANTIALIAS"], ..SHADER };
/// The pass's shaders.
#[cfg(test)]
pub const SHADERS: &[Shader] = &[SHADER, ANTIALIASED];

/// Formats of the two outputs.
const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
const LDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// The two outputs at `size` and their views.
fn outputs(
    device: &wgpu::Device,
    size: [u32; 2],
) -> (wgpu::Texture, wgpu::Texture, wgpu::TextureView, wgpu::TextureView) {
    let hdr = targets::storage_texture(device, "composite::hdr", size, HDR_FORMAT);
    let ldr = targets::storage_texture(device, "composite::ldr", size, LDR_FORMAT);
    let (hdr_view, ldr_view) = (hdr.create_view(&Default::default()), ldr.create_view(&Default::default()));
    (hdr, ldr, hdr_view, ldr_view)
}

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
        let (hdr, ldr, hdr_view, ldr_view) = outputs(device, size);
        let outputs = [(&hdr_view, HDR_FORMAT), (&ldr_view, LDR_FORMAT)];
        let (layout, bind_group) =
            compute::texture_groups(device, "composite", surface, |k| vec![surface.slot(k), lsctr], &outputs);
        let groups: &[_] = &[&frame.layout, &layout];
        let pipeline = pipeline::compute(device, "composite", &SHADER.module(device), Some(groups), "main");
        Self { pipeline, bind_group, size, hdr, ldr }
    }

    /// The antialiased form: `antialias`'s samples (their mean of `Ls·e^{−σt·ds}`) and its
    /// corrections to `lsctr` at the pixel's area, at `size`.
    pub fn antialiased(
        device: &wgpu::Device,
        frame: &FrameResources,
        antialias: &AntialiasPass,
        lsctr: &wgpu::TextureView,
        size: [u32; 2],
    ) -> Self {
        let (hdr, ldr, hdr_view, ldr_view) = outputs(device, size);
        let slots = [
            Slot::Texture,
            Slot::Texture,
            Slot::Storage(HDR_FORMAT),
            Slot::Storage(LDR_FORMAT),
            Slot::Buffer { read_only: true },
        ];
        let layout = pipeline::layout(device, "composite antialiased layout", wgpu::ShaderStages::COMPUTE, &slots);
        let view = |binding, view| wgpu::BindGroupEntry { binding, resource: wgpu::BindingResource::TextureView(view) };
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("composite antialiased"),
            layout: &layout,
            entries: &[
                view(0, antialias.samples.view.slot(0)),
                view(1, lsctr),
                view(2, &hdr_view),
                view(3, &ldr_view),
                wgpu::BindGroupEntry { binding: 4, resource: antialias.delta.as_entire_binding() },
            ],
        });
        let groups: &[_] = &[&frame.layout, &layout];
        let pipeline =
            pipeline::compute(device, "composite antialiased", &ANTIALIASED.module(device), Some(groups), "main");
        Self { pipeline, bind_group: PingPong::new(false, |_| group.clone()), size, hdr, ldr }
    }

    /// Records the pass.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameResources, timer: &mut PassTimer) {
        let groups = [frame.bind_group(), self.bind_group.current(frame)];
        compute::dispatch(encoder, "composite", &self.pipeline, groups, Over::Pixels(self.size), timer);
    }
}
