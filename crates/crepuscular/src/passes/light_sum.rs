//! The sum of the lights' in-scattering: single scattering is linear in its source term, so a
//! frame's `Lsctr` over many lights is the sum of each light's (each computed, and reused by the
//! adaptive method, on its own target). One light: its target is the frame's, no pass. Two or
//! more: pairwise compute passes `total = a + b` in light order (rgb summed, alpha — the ray's
//! `ds`, the same for every light — from the first), through two scratch targets, the last one
//! into [`LightSum::view`]. No light: the total is cleared to zero.
//!
//! No paper: the sum over light sources of the thesis's Eq. 1 (its single light, each term as
//! its own methods compute it).

use super::compute::{self, Over};
use super::frame::FrameResources;
use super::shader::{Shader, PRELUDE};
use crate::gpu::pipeline::{self, Slot};
use crate::gpu::profiling::PassTimer;
use crate::gpu::targets;

const SHADER: Shader =
    Shader { label: "light_sum", prelude: PRELUDE, wgsl: include_str!("../shaders/light_sum.wgsl"), defines: &[] };
/// The pass's shaders.
#[cfg(test)]
pub const SHADERS: &[Shader] = &[SHADER];

const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

/// The sum pass and the frame's total `Lsctr` target (on the scattering grid).
pub struct LightSum {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    size: [u32; 2],
    /// The total of the lights' `Lsctr` (rgb; a: `ds`), when there are none or two and more.
    pub texture: wgpu::Texture,
    /// View of [`Self::texture`].
    pub view: wgpu::TextureView,
    /// Intermediate sums (made when three or more lights are summed).
    scratch: Vec<wgpu::TextureView>,
}

fn target(device: &wgpu::Device, label: &str, size: [u32; 2]) -> wgpu::Texture {
    let usage = targets::STORAGE | wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_DST;
    targets::texture(device, label, targets::extent(size), 1, FORMAT, usage)
}

impl LightSum {
    /// The pass over `frame`'s layout, summing `size` targets.
    pub fn new(device: &wgpu::Device, frame: &FrameResources, size: [u32; 2]) -> Self {
        let layout = pipeline::layout(
            device,
            "light_sum layout",
            wgpu::ShaderStages::COMPUTE,
            &[Slot::Texture, Slot::Texture, Slot::Storage(FORMAT)],
        );
        let groups: &[_] = &[&frame.layout, &layout];
        let pipeline = pipeline::compute(device, "light_sum", &SHADER.module(device), Some(groups), "main");
        let texture = target(device, "light_sum::total", size);
        let view = texture.create_view(&Default::default());
        Self { pipeline, layout, size, texture, view, scratch: Vec::new() }
    }

    /// Records `total = Σ inputs`, in their order (none: zero). One input is the total itself:
    /// the caller uses it as it is and never records this.
    pub fn record(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        inputs: &[&wgpu::TextureView],
        timer: &mut PassTimer,
    ) {
        debug_assert!(inputs.len() != 1, "one light's target is the total itself");
        if inputs.is_empty() {
            let color = targets::color(&self.view, wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT));
            drop(targets::render_pass(encoder, "light_sum clear", &[color], None, None));
            return;
        }
        if inputs.len() > 2 && self.scratch.is_empty() {
            self.scratch = (0..2)
                .map(|k| target(device, &format!("light_sum::scratch {k}"), self.size).create_view(&Default::default()))
                .collect();
        }
        let steps = inputs.len() - 1;
        for step in 0..steps {
            let first = if step == 0 { inputs[0] } else { &self.scratch[(step - 1) % 2] };
            let out = if step + 1 == steps { &self.view } else { &self.scratch[step % 2] };
            let group = pipeline::bind_views(device, "light_sum", &self.layout, &[first, inputs[step + 1], out]);
            let groups = [frame.bind_group(), &group];
            compute::dispatch(encoder, "light_sum", &self.pipeline, groups, Over::Pixels(self.size), timer);
        }
    }
}
