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
//! The shadow casters' meshes are also kept in two shared arrays, the *caster arrays*: object-space
//! positions and edge adjacency ([`crate::scene::edges`]) of every caster mesh, each at an offset
//! its object's uniform names (`ObjectUniform::mesh`). With them the shadow volumes of every
//! caster are one classification list and one indirect draw ([`super::silhouettes`]), whatever
//! the number of casters. The arrays grow by doubling, like the slots; a mesh's ranges are freed
//! once no live CPU mesh holds it, and reused first fit.
//!
//! No paper: the layout follows rend3's and Bevy's object stores (slots, dynamic offsets) and
//! GPU-driven renderers' shared vertex arrays.

use std::collections::HashMap;
use std::ops::Range;
use std::sync::{Arc, OnceLock, Weak};

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use wgpu::util::DeviceExt;

use crate::error::{Error, Result};
use crate::scene::edges::build_edges;
use crate::scene::Mesh;

/// Per-object uniform, mirrored in WGSL as `ObjectUniform`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct ObjectUniform {
    /// Object to world, at the current frame.
    pub world_from_object: [[f32; 4]; 4],
    /// Lambertian albedo (rgb), w unused.
    pub albedo: [f32; 4],
    /// Where a caster's mesh lies in the caster arrays: first vertex, first edge, edge count,
    /// and the slot itself; zero for an object that casts no shadow.
    pub mesh: [u32; 4],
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
    /// Its ranges in the caster arrays, placed at its first caster and shared by all of them.
    pub caster: OnceLock<CasterRanges>,
}

/// A caster mesh's place in the caster arrays.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CasterRanges {
    /// First vertex in the positions array, and the mesh's vertex count.
    pub vertices: (u32, u32),
    /// First edge in the edges array, and the mesh's edge count.
    pub edges: (u32, u32),
}

/// Free ranges of an array, ascending and coalesced; taken first fit.
#[derive(Debug, PartialEq, Eq)]
struct FreeRanges(Vec<Range<u32>>);

impl FreeRanges {
    /// The start of the first free range of `n` elements, taken; None if none is long enough.
    fn take(&mut self, n: u32) -> Option<u32> {
        let k = self.0.iter().position(|r| r.len() as u64 >= n as u64)?;
        let at = self.0[k].start;
        self.0[k].start += n;
        if self.0[k].is_empty() {
            self.0.remove(k);
        }
        Some(at)
    }

    /// Gives back `range` (taken before), coalescing it with its neighbours.
    fn give_back(&mut self, range: Range<u32>) {
        if range.is_empty() {
            return;
        }
        let k = self.0.partition_point(|r| r.start < range.start);
        self.0.insert(k, range);
        if k + 1 < self.0.len() && self.0[k].end == self.0[k + 1].start {
            self.0[k].end = self.0.remove(k + 1).end;
        }
        if k > 0 && self.0[k - 1].end == self.0[k].start {
            self.0[k - 1].end = self.0.remove(k).end;
        }
    }
}

/// A storage array on the GPU with a CPU mirror, handing out ranges first fit and growing by
/// doubling (up to the adapter's largest storage binding).
struct Arena {
    label: &'static str,
    /// Bytes per element.
    element: usize,
    capacity: u32,
    /// Free ranges, in elements.
    free: FreeRanges,
    mirror: Vec<u8>,
    dirty: Option<Range<usize>>,
    buffer: wgpu::Buffer,
    /// Largest capacity the adapter can bind.
    limit: u32,
}

impl Arena {
    fn new(device: &wgpu::Device, label: &'static str, element: usize, capacity: u32) -> Self {
        let limit = (device.limits().max_storage_buffer_binding_size / element as u64).min(u32::MAX as u64) as u32;
        let capacity = capacity.min(limit);
        Self {
            label,
            element,
            capacity,
            free: FreeRanges(std::iter::once(0..capacity).collect()),
            mirror: vec![0; element * capacity as usize],
            dirty: None,
            buffer: Self::buffer(device, label, element, capacity),
            limit,
        }
    }

    fn buffer(device: &wgpu::Device, label: &str, element: usize, capacity: u32) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: (element as u64 * capacity as u64).max(16),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    fn take(&mut self, n: u32) -> Option<u32> {
        self.free.take(n)
    }

    fn give_back(&mut self, range: Range<u32>) {
        self.free.give_back(range)
    }

    /// Doubles the capacity (or more) so that `n` more elements fit at the end: a new buffer,
    /// the whole mirror uploaded at the next flush. Err if the adapter cannot bind that much.
    fn grow(&mut self, device: &wgpu::Device, n: u32) -> Result<()> {
        let tail = self.free.0.last().filter(|r| r.end == self.capacity).map_or(0, |r| r.len() as u32);
        let needed = self.capacity as u64 + (n - n.min(tail)) as u64;
        let capacity = needed.max(2 * self.capacity as u64).min(self.limit as u64);
        if capacity < needed {
            return Err(Error::OverBudget(format!(
                "the shadow casters' {} need {needed} elements of {} bytes; the adapter binds at most {} \
                 (max_storage_buffer_binding_size): fewer or smaller casters",
                self.label, self.element, self.limit
            )));
        }
        let capacity = capacity as u32;
        let old = self.capacity;
        self.buffer = Self::buffer(device, self.label, self.element, capacity);
        self.mirror.resize(self.element * capacity as usize, 0);
        self.capacity = capacity;
        self.give_back(old..capacity);
        self.dirty = Some(0..self.mirror.len());
        Ok(())
    }

    fn write(&mut self, at: u32, bytes: &[u8]) {
        let start = at as usize * self.element;
        let end = start + bytes.len();
        self.mirror[start..end].copy_from_slice(bytes);
        self.dirty = Some(match self.dirty.take() {
            Some(r) => r.start.min(start)..r.end.max(end),
            None => start..end,
        });
    }

    fn flush(&mut self, queue: &wgpu::Queue) {
        if let Some(r) = self.dirty.take() {
            queue.write_buffer(&self.buffer, r.start as u64, &self.mirror[r]);
        }
    }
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

impl GpuObject {
    /// Its uniform in `slot`, placed at `pose`.
    fn uniform(&self, slot: usize, pose: Mat4) -> ObjectUniform {
        let mesh = self.caster().map_or([0; 4], |r| [r.vertices.0, r.edges.0, r.edges.1, slot as u32]);
        ObjectUniform {
            world_from_object: pose.to_cols_array_2d(),
            albedo: self.desc.albedo.extend(0.0).to_array(),
            mesh,
        }
    }

    /// The number of edges classified for its shadow volume (0 if it casts no shadow).
    pub fn caster_edges(&self) -> u32 {
        self.caster().map_or(0, |r| r.edges.1)
    }

    /// Its mesh's place in the caster arrays, if it casts shadows and the mesh is placed.
    fn caster(&self) -> Option<CasterRanges> {
        self.mesh.caster.get().copied().filter(|_| self.desc.casts_shadows)
    }
}

/// Which caster array.
#[derive(Clone, Copy)]
enum Which {
    Positions,
    Edges,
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
    /// Layout of the object uniforms bound whole, as a read-only storage array (the shadow
    /// volumes' vertex stage reads the object of each quad).
    pub object_array_layout: wgpu::BindGroupLayout,
    /// `[objects, previous]`: [`Self::objects`] and [`Self::previous`] bound by
    /// [`Self::object_array_layout`].
    pub object_arrays: [wgpu::BindGroup; 2],
    /// The caster arrays: positions (`vec3<f32>`, tightly packed) and edges (`vec4<u32>`).
    positions: Arena,
    edges: Arena,
    /// Bumped whenever a caster array is reallocated (bind groups naming them are remade).
    pub arrays_generation: u64,
    /// Whether casters are placed in the caster arrays (once shadow volumes need them:
    /// [`Self::use_caster_arrays`]; the other methods never build edge adjacency).
    casters_placed: bool,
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
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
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

/// The object uniform buffers bound whole by `layout` (see [`SceneGeometry::object_arrays`]).
fn object_arrays(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    buffers: [&wgpu::Buffer; 2],
) -> [wgpu::BindGroup; 2] {
    buffers.map(|buffer| {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("object uniform array"),
            layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() }],
        })
    })
}

/// Caster array elements of the first allocation (then doubling).
const FIRST_ARRAY_CAPACITY: u32 = 4096;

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
        let object_array_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("object uniform array layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Storage { read_only: true },
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(UNIFORM_STRIDE),
                },
                count: None,
            }],
        });
        let capacity = FIRST_CAPACITY;
        let [(objects, object_bind_group), (previous, previous_bind_group)] =
            uniform_buffers(device, &object_layout, capacity);
        let object_arrays = object_arrays(device, &object_array_layout, [&objects, &previous]);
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
            object_array_layout,
            object_arrays,
            positions: Arena::new(device, "caster positions", 12, FIRST_ARRAY_CAPACITY),
            edges: Arena::new(device, "caster edges", 16, FIRST_ARRAY_CAPACITY),
            arrays_generation: 0,
            casters_placed: false,
        }
    }

    /// Places every caster in the caster arrays now and every new one from now on (the
    /// shadow volumes' need; a no-op once done). Refused as [`Self::insert`] refuses, with the
    /// casters placed so far kept.
    pub fn use_caster_arrays(&mut self, device: &wgpu::Device) -> Result<()> {
        if self.casters_placed {
            return Ok(());
        }
        let casters: Vec<usize> = self.iter().filter(|(_, o)| o.desc.casts_shadows).map(|(i, _)| i).collect();
        for i in casters {
            let (mesh, gpu) = {
                let o = self.slots[i].as_ref().expect("listed above");
                (o.desc.mesh.clone(), o.mesh.clone())
            };
            self.place_caster(device, &mesh, &gpu)?;
            self.write_slot(i);
        }
        self.casters_placed = true;
        Ok(())
    }

    /// Growths of the caster arrays so far (each a doubling or more).
    pub fn array_growths(&self) -> u32 {
        self.arrays_generation as u32
    }

    /// The caster arrays: positions (`array<f32>`, three per vertex) and edges
    /// (`array<vec4<u32>>`), for the shadow volumes' bind groups (remade when
    /// [`Self::arrays_generation`] moves).
    pub fn caster_arrays(&self) -> [&wgpu::Buffer; 2] {
        [&self.positions.buffer, &self.edges.buffer]
    }

    /// Places `mesh` (uploaded as `gpu`) in the caster arrays, at its first caster: its
    /// positions and edge adjacency, built now.
    fn place_caster(&mut self, device: &wgpu::Device, mesh: &Mesh, gpu: &GpuMesh) -> Result<CasterRanges> {
        if let Some(r) = gpu.caster.get() {
            return Ok(*r);
        }
        let (edges, _) = build_edges(mesh);
        let (nv, ne) = (mesh.positions.len() as u32, edges.len() as u32);
        let v = self.take(device, Which::Positions, nv)?;
        let e = match self.take(device, Which::Edges, ne) {
            Ok(e) => e,
            Err(err) => {
                self.positions.give_back(v..v + nv);
                return Err(err);
            }
        };
        self.positions.write(v, bytemuck::cast_slice(&mesh.positions));
        self.edges.write(e, bytemuck::cast_slice(&edges));
        let r = CasterRanges { vertices: (v, nv), edges: (e, ne) };
        let _ = gpu.caster.set(r);
        Ok(r)
    }

    /// `n` elements of caster array `which`: first fit, then after freeing the dead meshes'
    /// ranges, then after growing the array.
    fn take(&mut self, device: &wgpu::Device, which: Which, n: u32) -> Result<u32> {
        if let Some(at) = self.arena(which).take(n) {
            return Ok(at);
        }
        self.prune();
        if let Some(at) = self.arena(which).take(n) {
            return Ok(at);
        }
        self.arena(which).grow(device, n)?;
        self.arrays_generation += 1;
        Ok(self.arena(which).take(n).expect("a grown caster array holds the new range"))
    }

    fn arena(&mut self, which: Which) -> &mut Arena {
        match which {
            Which::Positions => &mut self.positions,
            Which::Edges => &mut self.edges,
        }
    }

    /// Forgets the uploaded meshes no live CPU mesh holds, giving back their caster ranges.
    fn prune(&mut self) {
        let dead: Vec<usize> = self
            .uploaded
            .iter()
            .filter(|(_, (weak, gpu))| weak.strong_count() == 0 && Arc::strong_count(gpu) == 1)
            .map(|(k, _)| *k)
            .collect();
        for k in dead {
            let (_, gpu) = self.uploaded.remove(&k).expect("listed above");
            if let Some(r) = gpu.caster.get() {
                self.positions.give_back(r.vertices.0..r.vertices.0 + r.vertices.1);
                self.edges.give_back(r.edges.0..r.edges.0 + r.edges.1);
            }
        }
        self.pruned_at = self.uploaded.len();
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
            self.prune();
        }
        let gpu = Arc::new(GpuMesh {
            vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("mesh vertices"),
                contents: bytemuck::cast_slice(&mesh.positions),
                usage: wgpu::BufferUsages::VERTEX,
            }),
            indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("mesh indices"),
                contents: bytemuck::cast_slice(&mesh.triangles),
                usage: wgpu::BufferUsages::INDEX,
            }),
            index_count: (mesh.triangles.len() * 3) as u32,
            caster: OnceLock::new(),
        });
        self.uploaded.insert(key, (Arc::downgrade(mesh), gpu.clone()));
        gpu
    }

    /// Fills `slot` (emptied first if filled) with `desc` placed at `pose`; grows the uniform
    /// buffers (doubling) when `slot` is past them, and places a caster's mesh in the caster
    /// arrays at its first caster once they are in use ([`Self::use_caster_arrays`]). The mesh must not be empty (the callers refuse empty meshes
    /// by name). Refused, with the slot left as it was, when the caster arrays would pass the
    /// adapter's largest storage binding.
    pub fn insert(&mut self, device: &wgpu::Device, slot: usize, desc: ObjectDesc, pose: Mat4) -> Result<()> {
        assert!(!desc.mesh.triangles.is_empty(), "an empty mesh reached the object slots");
        let mesh = self.upload(device, &desc.mesh);
        if desc.casts_shadows && self.casters_placed {
            self.place_caster(device, &desc.mesh, &mesh)?;
        }
        if slot >= self.capacity {
            let capacity = (slot + 1).max(2 * self.capacity);
            let [(objects, object_bind_group), (previous, previous_bind_group)] =
                uniform_buffers(device, &self.object_layout, capacity);
            self.object_arrays = object_arrays(device, &self.object_array_layout, [&objects, &previous]);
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
        let bounds = desc.mesh.bounds();
        self.slots[slot] = Some(GpuObject { desc, mesh, bounds, pose });
        self.write_slot(slot);
        Ok(())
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
        self.write_slot(slot);
    }

    /// Sets the albedo of the object of `slot` (no write when unchanged).
    pub fn set_albedo(&mut self, slot: usize, albedo: Vec3) {
        let Some(o) = self.slots.get_mut(slot).and_then(Option::as_mut) else { return };
        if o.desc.albedo.to_array().map(f32::to_bits) == albedo.to_array().map(f32::to_bits) {
            return;
        }
        o.desc.albedo = albedo;
        self.write_slot(slot);
    }

    /// Writes the uniform of the filled `slot` into the mirror.
    fn write_slot(&mut self, slot: usize) {
        let o = self.slots[slot].as_ref().expect("a filled slot");
        let u = o.uniform(slot, o.pose);
        let at = slot * UNIFORM_STRIDE as usize;
        let end = at + std::mem::size_of::<ObjectUniform>();
        self.mirror[at..end].copy_from_slice(bytemuck::bytes_of(&u));
        self.dirty = Some(match self.dirty.take() {
            Some(r) => r.start.min(at)..r.end.max(end),
            None => at..end,
        });
    }

    /// Uploads the uniforms written since the last flush (one contiguous range) and the caster
    /// arrays' new ranges; returns the uniform bytes written.
    pub fn flush(&mut self, queue: &wgpu::Queue) -> usize {
        self.positions.flush(queue);
        self.edges.flush(queue);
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
            let u = o.uniform(i, poses.get(i).copied().flatten().unwrap_or(o.pose));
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

#[cfg(test)]
// A free list of one range is what these tests spell.
#[allow(clippy::single_range_in_vec_init)]
mod tests {
    use super::FreeRanges;

    #[test]
    fn free_ranges_are_taken_first_fit_and_coalesce_when_given_back() {
        let mut f = FreeRanges(vec![0..100]);
        let (a, b, c) = (f.take(10).unwrap(), f.take(20).unwrap(), f.take(30).unwrap());
        assert_eq!((a, b, c), (0, 10, 30));
        assert_eq!(f, FreeRanges(vec![60..100]));
        assert_eq!(f.take(41), None, "no range of 41 is free");
        // A hole reused first fit: 15 fits where the 20 were.
        f.give_back(10..30);
        assert_eq!(f.take(15), Some(10));
        // Giving back every piece, in any order, leaves one range again.
        f.give_back(0..10);
        f.give_back(30..60);
        f.give_back(10..25);
        assert_eq!(f, FreeRanges(vec![0..100]));
        f.give_back(5..5);
        assert_eq!(f, FreeRanges(vec![0..100]), "an empty range changes nothing");
    }
}
