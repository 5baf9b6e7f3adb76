//! Shadow map: depth of the shadow casters seen from the light.
//!
//! Spot lights use one perspective map whose frustum (field of view = twice the cone half-angle)
//! holds the whole cone; point lights use six 90° faces (+X −X +Y −Y +Z −Z) stored as the layers
//! of one 2D-array texture rather than a cube map, so the lookup in `common.wgsl` projects with
//! exactly the matrices used here and no cube-face orientation convention is involved.
//! Depth is biased by the rasteriser (constant + slope-scaled) against acne.

use glam::Mat4;

use super::frame::{FrameResources, PingPong};
use super::geometry::{SceneGeometry, UNIFORM_STRIDE, VERTEX_LAYOUT};
use super::shader::{Shader, OBJECT_WGSL};
use crate::gpu::pipeline;
use crate::gpu::profiling::PassTimer;
use crate::gpu::targets;

/// The depth-only shader (its prelude is the object slot alone: it reads no frame uniform).
const SHADER: Shader = Shader {
    label: "shadow map",
    prelude: &[OBJECT_WGSL],
    wgsl: include_str!("../shaders/shadow_map.wgsl"),
    defines: &[],
};
/// The pass's shaders.
#[cfg(test)]
pub const SHADERS: &[Shader] = &[SHADER];

/// Depth format of the shadow map.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The shadow-map pass and its texture.
pub struct ShadowMapPass {
    pipeline: wgpu::RenderPipeline,
    faces: wgpu::Buffer,
    face_bind_group: wgpu::BindGroup,
    layer_views: PingPong<Vec<wgpu::TextureView>>,
    /// The depth texture, one layer per face (this frame's and last frame's with history).
    pub texture: PingPong<wgpu::Texture>,
    /// A view of all layers (`texture_depth_2d_array` in WGSL).
    pub array_view: PingPong<wgpu::TextureView>,
}

impl ShadowMapPass {
    /// Creates the pass for `face_count` (1 or 6) faces of `size`² texels, with last frame's
    /// map kept (`history`) or not.
    pub fn new(device: &wgpu::Device, geometry: &SceneGeometry, face_count: u32, size: u32, history: bool) -> Self {
        let extent = wgpu::Extent3d { width: size, height: size, depth_or_array_layers: face_count };
        let texture =
            PingPong::new(history, |_| targets::texture(device, "shadow map", extent, 1, FORMAT, targets::RENDER));
        let array_view = texture.map(|t| {
            t.create_view(&wgpu::TextureViewDescriptor {
                label: Some("shadow map array"),
                dimension: Some(wgpu::TextureViewDimension::D2Array),
                ..Default::default()
            })
        });
        let layer_views = texture.map(|t| {
            (0..face_count)
                .map(|k| {
                    t.create_view(&wgpu::TextureViewDescriptor {
                        label: Some("shadow map face"),
                        dimension: Some(wgpu::TextureViewDimension::D2),
                        base_array_layer: k,
                        array_layer_count: Some(1),
                        ..Default::default()
                    })
                })
                .collect()
        });
        let faces = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("shadow map faces"),
            size: UNIFORM_STRIDE * 6,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let face_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow map face layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(64),
                },
                count: None,
            }],
        });
        let face_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow map faces"),
            layout: &face_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &faces,
                    offset: 0,
                    size: wgpu::BufferSize::new(64),
                }),
            }],
        });
        let pipeline = pipeline::render(
            device,
            &pipeline::RenderSpec {
                label: "shadow map",
                module: &SHADER.module(device),
                groups: &[&face_layout, &geometry.object_layout],
                vertex: "vs_main",
                buffers: &[VERTEX_LAYOUT],
                depth_stencil: Some(wgpu::DepthStencilState {
                    bias: wgpu::DepthBiasState { constant: 4, slope_scale: 2.0, clamp: 0.0 },
                    ..pipeline::depth_test(FORMAT, true, wgpu::CompareFunction::Less)
                }),
                fragment: None,
            },
        );
        Self { pipeline, faces, face_bind_group, layer_views, texture, array_view }
    }

    /// Records the depth render of every face into this frame's map.
    pub fn record(
        &self,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        geometry: &SceneGeometry,
        faces: &[Mat4],
        timer: &mut PassTimer,
    ) {
        let mut bytes = vec![0u8; UNIFORM_STRIDE as usize * 6];
        for (k, m) in faces.iter().enumerate() {
            let at = k * UNIFORM_STRIDE as usize;
            bytes[at..at + 64].copy_from_slice(bytemuck::bytes_of(&m.to_cols_array()));
        }
        queue.write_buffer(&self.faces, 0, &bytes);
        for (k, view) in self.layer_views.current(frame).iter().enumerate() {
            let depth = targets::depth(view, wgpu::LoadOp::Clear(1.0));
            let mut pass = targets::render_pass(encoder, "shadow map pass", &[], depth, timer.render("shadow map"));
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.face_bind_group, &[(k as u64 * UNIFORM_STRIDE) as u32]);
            geometry.draw(&mut pass, 1, true);
        }
    }
}
