//! The host's frame (a wgpu application drawing its own scene): `ds` per pixel reconstructed
//! from the host's depth buffer with its `clip_from_view` (standard or reversed Z, told apart
//! from the matrix), written where the surface pass writes it (the `(Ls, ds)` target, `Ls` = 0,
//! and our depth buffer, which the shadow volumes test against); and the composite
//! `L = colour·e^{−σt·ds} + Lsctr` into the host's HDR target by two blended full-screen draws
//! (multiply by the transmittance, `dst_factor = Src`; then add `Lsctr`), so the host's target
//! is read by the blender only, never copied.
//!
//! No paper: the embedding conventions of bevy's volumetric fog (the host's depth read, the host's
//! target drawn onto with `LoadOp::Load`).

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec4};

use super::frame::{FrameResources, PingPong};
use super::shader::{Shader, PRELUDE};
use super::surface_targets::{DEPTH_FORMAT, FORMAT};
use crate::gpu::pipeline::{self, Slot};
use crate::gpu::profiling::PassTimer;
use crate::gpu::targets;

const DEPTH: Shader =
    Shader { label: "host depth", prelude: PRELUDE, wgsl: include_str!("../shaders/host.wgsl"), defines: &["DEPTH"] };
const COMPOSITE: Shader =
    Shader { label: "host composite", prelude: PRELUDE, wgsl: include_str!("../shaders/host.wgsl"), defines: &[] };
/// The pass's shaders.
#[cfg(test)]
pub const SHADERS: &[Shader] = &[DEPTH, COMPOSITE];

/// Mirrored in `host.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct HostDepthUniform {
    view_from_clip: [[f32; 4]; 4],
    our_clip_from_view: [[f32; 4]; 4],
    background: [f32; 4],
}

/// Whether `clip_from_view` maps far points to smaller depths (reversed Z): the depth of a
/// point at 1 m against one at 2 m in front of the eye.
pub fn reversed_z(clip_from_view: Mat4) -> bool {
    let depth = |z: f32| {
        let c = clip_from_view * Vec4::new(0.0, 0.0, -z, 1.0);
        c.z / c.w
    };
    depth(2.0) < depth(1.0)
}

/// The depth reconstruction.
pub struct HostDepthPass {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    uniform: wgpu::Buffer,
}

impl HostDepthPass {
    /// Creates the pass.
    pub fn new(device: &wgpu::Device, frame: &FrameResources) -> Self {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("host depth"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
            ],
        });
        let pipeline = pipeline::render(
            device,
            &pipeline::RenderSpec {
                label: "host depth",
                module: &DEPTH.module(device),
                groups: &[&frame.layout, &layout],
                vertex: "vs_main",
                buffers: &[],
                depth_stencil: Some(pipeline::depth_test(DEPTH_FORMAT, true, wgpu::CompareFunction::Always)),
                fragment: Some(("fs_depth", &[pipeline::color_target(FORMAT, wgpu::ColorWrites::ALL)])),
            },
        );
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("host depth uniform"),
            size: std::mem::size_of::<HostDepthUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self { pipeline, layout, uniform }
    }

    /// Records the reconstruction from the host's `depth` (a depth texture view of the image's
    /// size) drawn with `clip_from_view`, into `surface` (the `(Ls, ds)` target) and
    /// `depth_target`; `our_clip_from_view` is the camera's projection of our depth buffer.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        depth: &wgpu::TextureView,
        clip_from_view: Mat4,
        our_clip_from_view: Mat4,
        surface: &wgpu::TextureView,
        depth_target: &wgpu::TextureView,
        timer: &mut PassTimer,
    ) {
        let u = HostDepthUniform {
            view_from_clip: clip_from_view.inverse().to_cols_array_2d(),
            our_clip_from_view: our_clip_from_view.to_cols_array_2d(),
            background: [if reversed_z(clip_from_view) { 0.0 } else { 1.0 }, 0.0, 0.0, 0.0],
        };
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&u));
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("host depth"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(depth) },
                wgpu::BindGroupEntry { binding: 1, resource: self.uniform.as_entire_binding() },
            ],
        });
        let color = targets::color(surface, wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT));
        let depth = targets::depth(depth_target, wgpu::LoadOp::Clear(0.0));
        let mut pass = targets::render_pass(encoder, "host depth pass", &[color], depth, timer.render("host depth"));
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, frame.bind_group(), &[]);
        pass.set_bind_group(1, &group, &[]);
        pass.draw(0..3, 0..1);
    }
}

/// The composite into a host target of one format.
pub struct HostCompositePass {
    format: wgpu::TextureFormat,
    transmittance: wgpu::RenderPipeline,
    inscatter: wgpu::RenderPipeline,
    groups: PingPong<wgpu::BindGroup>,
}

impl HostCompositePass {
    /// Creates the pass for targets of `format` (blendable), reading `surface` (`(Ls, ds)`)
    /// and `lsctr` (full resolution).
    pub fn new(
        device: &wgpu::Device,
        frame: &FrameResources,
        format: wgpu::TextureFormat,
        surface: &PingPong<wgpu::TextureView>,
        lsctr: &wgpu::TextureView,
    ) -> Self {
        let layout = pipeline::layout(device, "host composite", wgpu::ShaderStages::FRAGMENT, &[Slot::Texture; 2]);
        let groups = surface.map(|s| pipeline::bind_views(device, "host composite", &layout, &[s, lsctr]));
        let module = COMPOSITE.module(device);
        let keep_alpha = wgpu::BlendComponent {
            src_factor: wgpu::BlendFactor::Zero,
            dst_factor: wgpu::BlendFactor::One,
            operation: wgpu::BlendOperation::Add,
        };
        let make = |entry: &str, color: wgpu::BlendComponent| {
            let target = [Some(wgpu::ColorTargetState {
                format,
                blend: Some(wgpu::BlendState { color, alpha: keep_alpha }),
                write_mask: wgpu::ColorWrites::ALL,
            })];
            pipeline::render(
                device,
                &pipeline::RenderSpec {
                    label: "host composite",
                    module: &module,
                    groups: &[&frame.layout, &layout],
                    vertex: "vs_main",
                    buffers: &[],
                    depth_stencil: None,
                    fragment: Some((entry, &target)),
                },
            )
        };
        let multiply = wgpu::BlendComponent {
            src_factor: wgpu::BlendFactor::Zero,
            dst_factor: wgpu::BlendFactor::Src,
            operation: wgpu::BlendOperation::Add,
        };
        let add = wgpu::BlendComponent {
            src_factor: wgpu::BlendFactor::One,
            dst_factor: wgpu::BlendFactor::One,
            operation: wgpu::BlendOperation::Add,
        };
        Self { format, transmittance: make("fs_transmittance", multiply), inscatter: make("fs_inscatter", add), groups }
    }

    /// The target format.
    pub fn format(&self) -> wgpu::TextureFormat {
        self.format
    }

    /// Records the two draws into `target`.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameResources, target: &wgpu::TextureView) {
        let color = targets::color(target, wgpu::LoadOp::Load);
        let mut pass = targets::render_pass(encoder, "host composite pass", &[color], None, None);
        pass.set_bind_group(0, frame.bind_group(), &[]);
        pass.set_bind_group(1, self.groups.current(frame), &[]);
        for pipeline in [&self.transmittance, &self.inscatter] {
            pass.set_pipeline(pipeline);
            pass.draw(0..3, 0..1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reversed_z_is_told_from_the_matrix() {
        let fov = 1.0;
        assert!(!reversed_z(Mat4::perspective_rh(fov, 1.5, 0.1, 100.0)));
        assert!(!reversed_z(Mat4::perspective_infinite_rh(fov, 1.5, 0.1)));
        assert!(reversed_z(Mat4::perspective_infinite_reverse_rh(fov, 1.5, 0.1)));
        // A finite reversed projection: near and far swapped.
        assert!(reversed_z(Mat4::perspective_rh(fov, 1.5, 100.0, 0.1)));
    }
}
