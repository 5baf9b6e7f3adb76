//! The objects' geometry on the GPU, as a world of object slots: one vertex and index buffer
//! per distinct mesh (object space, uploaded once however many objects use it and for as long
//! as its CPU mesh lives), and one uniform slot per object (`world_from_object`, albedo).
//!
//! Objects come and go without rebuilding any pass: a slot is filled ([`SceneGeometry::insert`])
//! or emptied ([`SceneGeometry::remove`]) in place; the uniform buffers grow geometrically (one
//! reallocation per doubling of the slot count, and a new bind group, never a new pipeline);
//! a slot's uniform is written only when its pose or albedo changed, through a CPU mirror of
//! the buffer flushed once per frame as one contiguous range. The passes that draw the objects
//! walk the filled slots in slot order.
//!
//! No paper: the layout follows rend3's and Bevy's object stores (slots, dynamic offsets).

use std::collections::HashMap;
use std::ops::Range;
use std::sync::{Arc, OnceLock, Weak};

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use wgpu::util::DeviceExt;

use crate::scene::Mesh;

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

/// Slots of the first allocation (buffers then double: 16, 32, 64, …).
const FIRST_CAPACITY: usize = 16;

/// One GPU mesh.
pub struct GpuMesh {
    /// Object-space positions, `Float32x3`.
    pub vertices: wgpu::Buffer,
    /// Triangle indices, `Uint32`.
    pub indices: wgpu::Buffer,
    /// Number of indices.
    pub index_count: u32,
    /// The shadow volumes' edge list and its length, built on first need
    /// ([`super::silhouettes`]) and shared by every caster of this mesh.
    pub edges: OnceLock<(Arc<wgpu::Buffer>, u32)>,
}

/// What fills an object slot (its pose is set apart: [`SceneGeometry::set_pose`]).
#[derive(Clone)]
pub struct ObjectDesc {
    /// Its mesh (object space, welded).
    pub mesh: Arc<Mesh>,
    /// Lambertian albedo (the harness's surface pass).
    pub albedo: Vec3,
    /// Whether it occludes the light.
    pub casts_shadows: bool,
    /// Whether it moves by a scene file's motion (the thesis mask redraws it every frame; the
    /// light's far plane encloses it over the whole timeline).
    pub animated: bool,
}

/// A filled slot.
pub struct GpuObject {
    /// What it holds.
    pub desc: ObjectDesc,
    /// Its mesh's buffers.
    pub mesh: Arc<GpuMesh>,
    /// Object-space bounds of its mesh.
    pub bounds: (Vec3, Vec3),
    /// `world_from_object` (what the uniform holds once flushed).
    pub pose: Mat4,
}

/// Every object slot and its uniforms: see the [module documentation](self).
pub struct SceneGeometry {
    slots: Vec<Option<GpuObject>>,
    /// Uploaded meshes by their CPU mesh's address, kept while that mesh lives (the weak
    /// pointer tells a live mesh from a new one at a reused address).
    uploaded: HashMap<usize, (Weak<Mesh>, Arc<GpuMesh>)>,
    /// Entries of `uploaded` at the last pruning of dead meshes.
    pruned_at: usize,
    /// Slots the uniform buffers hold.
    capacity: usize,
    /// Object uniforms, one slot of [`UNIFORM_STRIDE`] bytes per object slot.
    pub objects: wgpu::Buffer,
    /// Layout of group 1 in the geometry passes: the object uniform with a dynamic offset.
    pub object_layout: wgpu::BindGroupLayout,
    /// Bind group of [`Self::objects`].
    pub object_bind_group: wgpu::BindGroup,
    /// Object uniforms at another frame's poses (the thesis mask draws previous poses).
    pub previous: wgpu::Buffer,
    /// Bind group of [`Self::previous`].
    pub previous_bind_group: wgpu::BindGroup,
    /// The CPU copy of [`Self::objects`], and the byte range written since the last flush.
    mirror: Vec<u8>,
    dirty: Option<Range<usize>>,
    /// Reallocations of the uniform buffers so far (the first allocation not counted).
    pub reallocations: u32,
}

/// Vertex layout of every geometry pass: one `vec3<f32>` position.
pub const VERTEX_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: 12,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &[wgpu::VertexAttribute { format: wgpu::VertexFormat::Float32x3, offset: 0, shader_location: 0 }],
};

fn uniform_buffers(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    capacity: usize,
) -> [(wgpu::Buffer, wgpu::BindGroup); 2] {
    ["object uniforms", "object uniforms (previous poses)"].map(|label| {
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: UNIFORM_STRIDE * capacity as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &buffer,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<ObjectUniform>() as u64),
                }),
            }],
        });
        (buffer, group)
    })
}

impl SceneGeometry {
    /// An empty world of [`FIRST_CAPACITY`] slots.
    pub fn new(device: &wgpu::Device) -> Self {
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
        let capacity = FIRST_CAPACITY;
        let [(objects, object_bind_group), (previous, previous_bind_group)] =
            uniform_buffers(device, &object_layout, capacity);
        Self {
            slots: Vec::new(),
            uploaded: HashMap::new(),
            pruned_at: 0,
            capacity,
            objects,
            object_layout,
            object_bind_group,
            previous,
            previous_bind_group,
            mirror: vec![0; UNIFORM_STRIDE as usize * capacity],
            dirty: None,
            reallocations: 0,
        }
    }

    /// Number of slots (filled or not): every slot index is below it.
    pub fn slot_count(&self) -> usize {
        self.slots.len()
    }

    /// Slots the uniform buffers hold now.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// The object in `slot`, if any.
    pub fn get(&self, slot: usize) -> Option<&GpuObject> {
        self.slots.get(slot).and_then(Option::as_ref)
    }

    /// The filled slots, ascending.
    pub fn iter(&self) -> impl Iterator<Item = (usize, &GpuObject)> {
        self.slots.iter().enumerate().filter_map(|(i, s)| s.as_ref().map(|o| (i, o)))
    }

    /// The GPU buffers of `mesh`, uploaded on its first use.
    fn upload(&mut self, device: &wgpu::Device, mesh: &Arc<Mesh>) -> Arc<GpuMesh> {
        let key = Arc::as_ptr(mesh) as usize;
        if let Some((weak, gpu)) = self.uploaded.get(&key) {
            if weak.upgrade().is_some_and(|m| Arc::ptr_eq(&m, mesh)) {
                return gpu.clone();
            }
        }
        // Forget the meshes nobody holds any more, when the table has doubled since last time.
        if self.uploaded.len() >= 2 * self.pruned_at.max(8) {
            self.uploaded.retain(|_, (weak, _)| weak.strong_count() > 0);
            self.pruned_at = self.uploaded.len();
        }
        let gpu = Arc::new(GpuMesh {
            vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("mesh vertices"),
                contents: bytemuck::cast_slice(&mesh.positions),
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE,
            }),
            indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("mesh indices"),
                contents: bytemuck::cast_slice(&mesh.triangles),
                usage: wgpu::BufferUsages::INDEX | wgpu::BufferUsages::STORAGE,
            }),
            index_count: (mesh.triangles.len() * 3) as u32,
            edges: OnceLock::new(),
        });
        self.uploaded.insert(key, (Arc::downgrade(mesh), gpu.clone()));
        gpu
    }

    /// Fills `slot` (emptied first if filled) with `desc` placed at `pose`; grows the uniform
    /// buffers (doubling) when `slot` is past them. The mesh must not be empty (the callers
    /// refuse empty meshes by name).
    pub fn insert(&mut self, device: &wgpu::Device, slot: usize, desc: ObjectDesc, pose: Mat4) {
        assert!(!desc.mesh.triangles.is_empty(), "an empty mesh reached the object slots");
        if slot >= self.capacity {
            let capacity = (slot + 1).max(2 * self.capacity);
            let [(objects, object_bind_group), (previous, previous_bind_group)] =
                uniform_buffers(device, &self.object_layout, capacity);
            (self.objects, self.object_bind_group, self.previous, self.previous_bind_group) =
                (objects, object_bind_group, previous, previous_bind_group);
            self.mirror.resize(UNIFORM_STRIDE as usize * capacity, 0);
            self.capacity = capacity;
            self.reallocations += 1;
            // The new buffer holds nothing yet: the whole mirror goes up at the next flush.
            self.dirty = Some(0..self.mirror.len());
        }
        if self.slots.len() <= slot {
            self.slots.resize_with(slot + 1, || None);
        }
        let mesh = self.upload(device, &desc.mesh);
        let bounds = desc.mesh.bounds();
        let albedo = desc.albedo;
        self.slots[slot] = Some(GpuObject { desc, mesh, bounds, pose });
        self.write_slot(slot, pose, albedo);
    }

    /// Empties `slot` (nothing if it is empty). Its mesh stays uploaded while its CPU mesh lives.
    pub fn remove(&mut self, slot: usize) -> Option<GpuObject> {
        let object = self.slots.get_mut(slot).and_then(Option::take);
        while self.slots.last().is_some_and(Option::is_none) {
            self.slots.pop();
        }
        object
    }

    /// Places the object of `slot` (no write when its pose is bit-identical).
    pub fn set_pose(&mut self, slot: usize, pose: Mat4) {
        let Some(o) = self.slots.get_mut(slot).and_then(Option::as_mut) else { return };
        if o.pose.to_cols_array().map(f32::to_bits) == pose.to_cols_array().map(f32::to_bits) {
            return;
        }
        o.pose = pose;
        let albedo = o.desc.albedo;
        self.write_slot(slot, pose, albedo);
    }

    /// Sets the albedo of the object of `slot` (no write when unchanged).
    pub fn set_albedo(&mut self, slot: usize, albedo: Vec3) {
        let Some(o) = self.slots.get_mut(slot).and_then(Option::as_mut) else { return };
        if o.desc.albedo.to_array().map(f32::to_bits) == albedo.to_array().map(f32::to_bits) {
            return;
        }
        o.desc.albedo = albedo;
        let pose = o.pose;
        self.write_slot(slot, pose, albedo);
    }

    fn write_slot(&mut self, slot: usize, pose: Mat4, albedo: Vec3) {
        let u = ObjectUniform { world_from_object: pose.to_cols_array_2d(), albedo: albedo.extend(0.0).to_array() };
        let at = slot * UNIFORM_STRIDE as usize;
        let end = at + std::mem::size_of::<ObjectUniform>();
        self.mirror[at..end].copy_from_slice(bytemuck::bytes_of(&u));
        self.dirty = Some(match self.dirty.take() {
            Some(r) => r.start.min(at)..r.end.max(end),
            None => at..end,
        });
    }

    /// Uploads the uniforms written since the last flush (one contiguous range); returns the
    /// bytes written.
    pub fn flush(&mut self, queue: &wgpu::Queue) -> usize {
        match self.dirty.take() {
            Some(r) => {
                queue.write_buffer(&self.objects, r.start as u64, &self.mirror[r.clone()]);
                r.len()
            }
            None => 0,
        }
    }

    /// Writes the placements `poses` (per slot; `None`: the slot's current pose) into
    /// [`Self::previous`] (the thesis mask's previous frame).
    pub fn update_previous(&self, queue: &wgpu::Queue, poses: &[Option<Mat4>]) {
        let mut bytes = vec![0u8; UNIFORM_STRIDE as usize * self.slots.len()];
        for (i, o) in self.iter() {
            let pose = poses.get(i).copied().flatten().unwrap_or(o.pose);
            let u = ObjectUniform {
                world_from_object: pose.to_cols_array_2d(),
                albedo: o.desc.albedo.extend(0.0).to_array(),
            };
            let at = i * UNIFORM_STRIDE as usize;
            bytes[at..at + std::mem::size_of::<ObjectUniform>()].copy_from_slice(bytemuck::bytes_of(&u));
        }
        if !bytes.is_empty() {
            queue.write_buffer(&self.previous, 0, &bytes);
        }
    }

    /// Records draws of all objects (or only shadow casters) into `pass`, object uniform at group `group`.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, group: u32, casters_only: bool) {
        for (i, o) in self.iter() {
            if casters_only && !o.desc.casts_shadows {
                continue;
            }
            pass.set_bind_group(group, &self.object_bind_group, &[(i as u64 * UNIFORM_STRIDE) as u32]);
            pass.set_vertex_buffer(0, o.mesh.vertices.slice(..));
            pass.set_index_buffer(o.mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..o.mesh.index_count, 0, 0..1);
        }
    }
}
