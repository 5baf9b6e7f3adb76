//! The thesis's temporal mask (Lin, §4.1–4.2 and §5.1–5.2): the moving objects and their shadow
//! volumes, at the previous and at the current pose, rasterised with the depth test off; a pixel
//! they cover is recomputed, every other pixel keeps last frame's scattering.
//!
//! The thesis writes the stencil; we write a coverage target that the tile compaction reads
//! (`temporal_mask.wgsl`, THESIS), so both masks feed the same tile list and scattering pass.
//! Exactly as written, including its known misses: rotation changes a shadow volume's shape
//! between the two poses drawn only approximately by their union (§4.2, Fig. 5.3), and a
//! pixel's scattering also changes where a moved object's shadow-map texels are read by rays
//! that never meet the drawn volumes (the depth test being off covers much of that). The
//! reused frame number `N` repairs what it misses; the exact mask does not need it.

use super::frame::FrameResources;
use super::geometry::{SceneGeometry, UNIFORM_STRIDE, VERTEX_LAYOUT};
use super::shadow_volumes::{ShadowVolumePass, SilhouetteSet};
use crate::scene::Scene;

const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R8Unorm;

/// The thesis mask's rasterisation.
pub struct ThesisMaskPass {
    objects: wgpu::RenderPipeline,
    volumes: wgpu::RenderPipeline,
    /// Moving objects: index, and its silhouette lists at the previous and current poses
    /// (`None` for objects that cast no shadow).
    moving: Vec<(usize, Option<[SilhouetteSet; 2]>)>,
    /// Coverage target, full resolution.
    pub texture: wgpu::Texture,
    view: wgpu::TextureView,
}

impl ThesisMaskPass {
    /// Creates the pass at image `size`.
    pub fn new(
        device: &wgpu::Device,
        frame: &FrameResources,
        geometry: &SceneGeometry,
        volumes: &ShadowVolumePass,
        scene: &Scene,
        size: [u32; 2],
    ) -> Self {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("temporal::thesis mask"),
            size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        let target = [Some(wgpu::ColorTargetState { format: FORMAT, blend: None, write_mask: wgpu::ColorWrites::RED })];
        let object_shader = super::shader_module(device, "thesis mask objects", &super::shader_source(OBJECT_WGSL));
        let object_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("thesis mask objects"),
            bind_group_layouts: &[Some(&frame.layout), Some(&geometry.object_layout)],
            immediate_size: 0,
        });
        let objects = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("thesis mask objects"),
            layout: Some(&object_layout),
            vertex: wgpu::VertexState {
                module: &object_shader,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(VERTEX_LAYOUT)],
            },
            primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &object_shader,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &target,
            }),
            multiview_mask: None,
            cache: None,
        });
        let (volume_shader, draw_layout) = volumes.vertex_stage();
        let volume_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("thesis mask volumes"),
            bind_group_layouts: &[Some(&frame.layout), Some(&geometry.object_layout), Some(draw_layout)],
            immediate_size: 0,
        });
        let volumes_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("thesis mask volumes"),
            layout: Some(&volume_layout),
            vertex: wgpu::VertexState {
                module: volume_shader,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: volume_shader,
                entry_point: Some("fs_mask"),
                compilation_options: Default::default(),
                targets: &target,
            }),
            multiview_mask: None,
            cache: None,
        });
        let moving = scene
            .objects
            .iter()
            .enumerate()
            .filter(|(_, o)| o.motion.is_some())
            .map(|(i, _)| {
                let sets = volumes
                    .silhouette_set(device, geometry, i)
                    .and_then(|a| volumes.silhouette_set(device, geometry, i).map(|b| [a, b]));
                (i, sets)
            })
            .collect();
        Self { objects, volumes: volumes_pipeline, moving, texture, view }
    }

    /// Records the mask: `geometry.previous` must hold the previous frame's poses.
    pub fn record(
        &self,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        geometry: &SceneGeometry,
        volumes: &ShadowVolumePass,
    ) {
        let poses = [&geometry.previous_bind_group, &geometry.object_bind_group];
        for (k, objects) in poses.iter().enumerate() {
            let sets: Vec<&SilhouetteSet> = self.moving.iter().filter_map(|(_, s)| s.as_ref().map(|s| &s[k])).collect();
            volumes.record_classify(queue, encoder, frame, objects, &sets);
        }
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("thesis mask pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &self.view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &frame.bind_group, &[]);
        pass.set_pipeline(&self.objects);
        for objects in poses {
            for (i, _) in &self.moving {
                let mesh = &geometry.meshes[*i];
                pass.set_bind_group(1, objects, &[(*i as u64 * UNIFORM_STRIDE) as u32]);
                pass.set_vertex_buffer(0, mesh.vertices.slice(..));
                pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..mesh.index_count, 0, 0..1);
            }
        }
        pass.set_pipeline(&self.volumes);
        for (k, objects) in poses.iter().enumerate() {
            for (_, sets) in &self.moving {
                if let Some(sets) = sets {
                    volumes.draw_set(&mut pass, objects, &sets[k]);
                }
            }
        }
    }

    /// View of the coverage target.
    pub fn view(&self) -> &wgpu::TextureView {
        &self.view
    }
}

/// The moving objects themselves, as coverage.
pub const OBJECT_WGSL: &str = r#"
struct ObjectUniform {
    world_from_object: mat4x4<f32>,
    albedo: vec4<f32>,
};
@group(1) @binding(0) var<uniform> object: ObjectUniform;

@vertex
fn vs_main(@location(0) position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return frame.clip_from_world * (object.world_from_object * vec4<f32>(position, 1.0));
}

@fragment
fn fs_main() -> @location(0) vec4<f32> {
    return vec4<f32>(1.0, 0.0, 0.0, 0.0);
}
"#;
