//! The scene's geometry on the GPU: one vertex and index buffer per distinct mesh (object space),
//! and one uniform slot per object (`world_from_object`, albedo) rewritten every frame.

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};
use glam::Mat4;
use wgpu::util::DeviceExt;

use crate::scene::{Mesh, Scene};

/// Per-object uniform, mirrored in WGSL as `ObjectUniform`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct ObjectUniform {
    /// Object to world, at the current frame.
    pub world_from_object: [[f32; 4]; 4],
    /// Lambertian albedo (rgb), w unused.
    pub albedo: [f32; 4],
}

/// Stride between object uniform slots (the dynamic-offset alignment every adapter accepts).
pub const UNIFORM_STRIDE: u64 = 256;

/// One GPU mesh.
pub struct GpuMesh {
    /// Object-space positions, `Float32x3`.
    pub vertices: wgpu::Buffer,
    /// Triangle indices, `Uint32`.
    pub indices: wgpu::Buffer,
    /// Number of indices.
    pub index_count: u32,
}

/// All meshes and object uniforms of a scene.
pub struct SceneGeometry {
    /// Mesh of each object (objects sharing a mesh share the buffers).
    pub meshes: Vec<Arc<GpuMesh>>,
    /// Whether each object casts shadows.
    pub casts_shadows: Vec<bool>,
    /// Object uniforms, one slot of [`UNIFORM_STRIDE`] bytes per object.
    pub objects: wgpu::Buffer,
    /// Layout of group 1 in the geometry passes: the object uniform with a dynamic offset.
    pub object_layout: wgpu::BindGroupLayout,
    /// Bind group of [`Self::objects`].
    pub object_bind_group: wgpu::BindGroup,
    /// Object uniforms at another frame's poses (the thesis mask draws previous poses).
    pub previous: wgpu::Buffer,
    /// Bind group of [`Self::previous`].
    pub previous_bind_group: wgpu::BindGroup,
}

/// Vertex layout of every geometry pass: one `vec3<f32>` position.
pub const VERTEX_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: 12,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &[wgpu::VertexAttribute { format: wgpu::VertexFormat::Float32x3, offset: 0, shader_location: 0 }],
};

impl SceneGeometry {
    /// Uploads the meshes of `scene`.
    pub fn new(device: &wgpu::Device, scene: &Scene) -> Self {
        let mut uploaded: Vec<(*const Mesh, Arc<GpuMesh>)> = Vec::new();
        let meshes = scene
            .objects
            .iter()
            .map(|o| {
                let key = Arc::as_ptr(&o.mesh);
                if let Some((_, m)) = uploaded.iter().find(|(k, _)| *k == key) {
                    return m.clone();
                }
                let m = Arc::new(GpuMesh {
                    vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some(&format!("mesh vertices ({})", o.name)),
                        contents: bytemuck::cast_slice(&o.mesh.positions),
                        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE,
                    }),
                    indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some(&format!("mesh indices ({})", o.name)),
                        contents: bytemuck::cast_slice(&o.mesh.triangles),
                        usage: wgpu::BufferUsages::INDEX | wgpu::BufferUsages::STORAGE,
                    }),
                    index_count: (o.mesh.triangles.len() * 3) as u32,
                });
                uploaded.push((key, m.clone()));
                m
            })
            .collect();
        let uniforms = |label| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: UNIFORM_STRIDE * scene.objects.len().max(1) as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let objects = uniforms("object uniforms");
        let previous = uniforms("object uniforms (previous poses)");
        let object_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("object uniform layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT | wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<ObjectUniform>() as u64),
                },
                count: None,
            }],
        });
        let bind = |buffer: &wgpu::Buffer| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("object uniforms"),
                layout: &object_layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer,
                        offset: 0,
                        size: wgpu::BufferSize::new(std::mem::size_of::<ObjectUniform>() as u64),
                    }),
                }],
            })
        };
        let object_bind_group = bind(&objects);
        let previous_bind_group = bind(&previous);
        Self {
            meshes,
            casts_shadows: scene.objects.iter().map(|o| o.casts_shadows).collect(),
            objects,
            object_layout,
            object_bind_group,
            previous,
            previous_bind_group,
        }
    }

    /// Writes every object's placement, `poses[i]` its `world_from_object`.
    pub fn update(&self, queue: &wgpu::Queue, scene: &Scene, poses: &[Mat4]) {
        self.write(queue, &self.objects, scene, poses);
    }

    /// Writes every object's placement `poses` into [`Self::previous`].
    pub fn update_previous(&self, queue: &wgpu::Queue, scene: &Scene, poses: &[Mat4]) {
        self.write(queue, &self.previous, scene, poses);
    }

    fn write(&self, queue: &wgpu::Queue, buffer: &wgpu::Buffer, scene: &Scene, poses: &[Mat4]) {
        let mut bytes = vec![0u8; (UNIFORM_STRIDE as usize) * scene.objects.len()];
        for ((i, o), pose) in scene.objects.iter().enumerate().zip(poses) {
            let u =
                ObjectUniform { world_from_object: pose.to_cols_array_2d(), albedo: o.albedo.extend(0.0).to_array() };
            let at = i * UNIFORM_STRIDE as usize;
            bytes[at..at + std::mem::size_of::<ObjectUniform>()].copy_from_slice(bytemuck::bytes_of(&u));
        }
        queue.write_buffer(buffer, 0, &bytes);
    }

    /// Records draws of all objects (or only shadow casters) into `pass`, object uniform at group `group`.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, group: u32, casters_only: bool) {
        for (i, mesh) in self.meshes.iter().enumerate() {
            if casters_only && !self.casts_shadows[i] {
                continue;
            }
            pass.set_bind_group(group, &self.object_bind_group, &[(i as u64 * UNIFORM_STRIDE) as u32]);
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..mesh.index_count, 0, 0..1);
        }
    }
}
