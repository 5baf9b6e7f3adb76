//! Shadow map: depth of the shadow casters seen from the light.
//!
//! Spot lights use one perspective map whose frustum (field of view = twice the cone half-angle)
//! holds the whole cone; point lights use six 90° faces (+X −X +Y −Y +Z −Z) stored as the layers
//! of one 2D-array texture rather than a cube map, so the lookup in `common.wgsl` projects with
//! exactly the matrices used here and no cube-face orientation convention is involved.
//! Depth is biased by the rasteriser (constant + slope-scaled) against acne.

use glam::Mat4;

use crate::gpu::profiling::PassTimer;

use super::geometry::{SceneGeometry, UNIFORM_STRIDE, VERTEX_LAYOUT};

/// Depth format of the shadow map.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The shadow-map pass and its texture.
pub struct ShadowMapPass {
    pipeline: wgpu::RenderPipeline,
    faces: wgpu::Buffer,
    face_bind_group: wgpu::BindGroup,
    layer_views: Vec<wgpu::TextureView>,
    /// The depth texture, one layer per face.
    pub texture: wgpu::Texture,
    /// A view of all layers (`texture_depth_2d_array` in WGSL).
    pub array_view: wgpu::TextureView,
}

impl ShadowMapPass {
    /// Creates the pass for `face_count` (1 or 6) faces of `size`² texels.
    pub fn new(device: &wgpu::Device, geometry: &SceneGeometry, face_count: u32, size: u32) -> Self {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow map"),
            size: wgpu::Extent3d { width: size, height: size, depth_or_array_layers: face_count },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let array_view = texture.create_view(&wgpu::TextureViewDescriptor {
            label: Some("shadow map array"),
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        let layer_views = (0..face_count)
            .map(|k| {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    label: Some("shadow map face"),
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_array_layer: k,
                    array_layer_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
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
        let shader = super::shader_module(device, "shadow map", include_str!("../shaders/shadow_map.wgsl"));
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow map"),
            bind_group_layouts: &[Some(&face_layout), Some(&geometry.object_layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shadow map"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(VERTEX_LAYOUT)],
            },
            primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: wgpu::DepthBiasState { constant: 4, slope_scale: 2.0, clamp: 0.0 },
            }),
            multisample: Default::default(),
            fragment: None,
            multiview_mask: None,
            cache: None,
        });
        Self { pipeline, faces, face_bind_group, layer_views, texture, array_view }
    }

    /// Records the depth render of every face.
    pub fn record(
        &self,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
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
        for (k, view) in self.layer_views.iter().enumerate() {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shadow map pass"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                    stencil_ops: None,
                }),
                timestamp_writes: timer.render("shadow map"),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.face_bind_group, &[(k as u64 * UNIFORM_STRIDE) as u32]);
            geometry.draw(&mut pass, 1, true);
        }
    }
}
