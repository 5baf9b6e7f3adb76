//! Silhouette edges of the shadow casters, for the shadow volumes (Wyman & Ramsey 2008, after
//! Crow 1977), profiler scope "silhouettes".
//!
//! Edge adjacency is built once per mesh on the CPU ([`build_edges`]) from the welded indices,
//! on the mesh's first caster, and shared by every caster of that mesh; a caster's list is
//! made when its object slot is filled and dropped when it is emptied (no pipeline is rebuilt);
//! each frame a compute pass (`shadow_volumes.wgsl` with `CLASSIFY`, which shares the edge and
//! vertex declarations with the extrusion) classifies every edge against the light and appends
//! the silhouettes to the caster's list, with every edge it cannot classify (boundary edges,
//! edges of three or more faces, inconsistently wound pairs — so open and non-manifold meshes
//! such as the Stanford dragon stay conservative: extra polygons only widen the marched
//! interval), and counts them into the indirect draw of the caster's quads
//! ([`super::shadow_volumes`]).

use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

use wgpu::util::DeviceExt;

use super::frame::FrameResources;
use super::geometry::{GpuObject, SceneGeometry, UNIFORM_STRIDE};
use super::shader::{Shader, PRELUDE};
use crate::gpu::pipeline::{self, Slot};
use crate::gpu::profiling::PassTimer;
use crate::scene::Mesh;

/// The per-frame classification of the edges (compute `classify`).
const CLASSIFY: Shader = Shader {
    label: "shadow volume classify",
    prelude: PRELUDE,
    wgsl: include_str!("../shaders/shadow_volumes.wgsl"),
    defines: &["CLASSIFY"],
};
/// The pass's shaders.
#[cfg(test)]
pub const SHADERS: &[Shader] = &[CLASSIFY];

/// Marks an edge that is extruded whatever the light position.
pub const ALWAYS: u32 = u32::MAX;

/// One edge for the GPU: `(v0, v1, a, b)`; `a`, `b` the third vertices of the faces that hold
/// the directed edges `v0→v1` and `v1→v0`; `b == ALWAYS` for edges that are always extruded.
pub type EdgeRecord = [u32; 4];

/// What [`build_edges`] found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EdgeCounts {
    /// Edges with exactly two consistently wound faces (classified per frame).
    pub manifold: usize,
    /// Edges of one face.
    pub boundary: usize,
    /// Edges of three or more faces, or of two faces with the same direction.
    pub non_manifold: usize,
}

/// Builds the edge list of a welded mesh.
pub fn build_edges(mesh: &Mesh) -> (Vec<EdgeRecord>, EdgeCounts) {
    // Undirected edge → (directed uses as (from, to, third vertex)), in first-seen order.
    let mut index: HashMap<(u32, u32), usize> = HashMap::with_capacity(mesh.triangles.len() * 3 / 2);
    let mut uses: Vec<Vec<(u32, u32, u32)>> = Vec::with_capacity(mesh.triangles.len() * 3 / 2);
    for t in &mesh.triangles {
        for k in 0..3 {
            let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            let key = (a.min(b), a.max(b));
            let i = *index.entry(key).or_insert_with(|| {
                uses.push(Vec::with_capacity(2));
                uses.len() - 1
            });
            uses[i].push((a, b, c));
        }
    }
    let mut counts = EdgeCounts::default();
    let edges = uses
        .iter()
        .map(|u| match u.as_slice() {
            [(a0, b0, c0), (a1, b1, c1)] if a0 == b1 && b0 == a1 => {
                counts.manifold += 1;
                [*a0, *b0, *c0, *c1]
            }
            [(a0, b0, c0)] => {
                counts.boundary += 1;
                [*a0, *b0, *c0, ALWAYS]
            }
            more => {
                counts.non_manifold += 1;
                let (a0, b0, c0) = more[0];
                [a0, b0, c0, ALWAYS]
            }
        })
        .collect();
    (edges, counts)
}

/// One list of silhouette edges of one caster, filled by the classify pass each frame, and the
/// indirect draw of its quads.
pub struct SilhouetteSet {
    /// The object it belongs to.
    pub object: usize,
    edge_count: u32,
    classify_group: wgpu::BindGroup,
    draw_group: wgpu::BindGroup,
    /// `DrawIndirectArgs`, the vertex count filled in by the classify pass.
    draw_args: wgpu::Buffer,
}

impl SilhouetteSet {
    /// Records the quads of the set (classified before) into `pass`, whose pipeline uses the
    /// shadow volumes' vertex stage ([`super::shadow_volumes::ShadowVolumePass::vertex_stage`]),
    /// with object uniforms `objects` (group 1).
    pub fn draw<'a>(&'a self, pass: &mut wgpu::RenderPass<'a>, objects: &'a wgpu::BindGroup) {
        pass.set_bind_group(1, objects, &[(self.object as u64 * UNIFORM_STRIDE) as u32]);
        pass.set_bind_group(2, &self.draw_group, &[]);
        pass.draw_indirect(&self.draw_args, 0);
    }
}

/// Every caster's silhouette list, by object slot, and the classification pass.
pub struct Silhouettes {
    classify: wgpu::ComputePipeline,
    casters: BTreeMap<usize, SilhouetteSet>,
    classify_layout: wgpu::BindGroupLayout,
    draw_layout: wgpu::BindGroupLayout,
}

/// The edge list of `object`'s mesh, built and uploaded on its mesh's first need.
fn mesh_edges(device: &wgpu::Device, object: &GpuObject) -> (Arc<wgpu::Buffer>, u32) {
    let (buffer, n) = object.mesh.edges.get_or_init(|| {
        let (edges, _) = build_edges(&object.desc.mesh);
        let b = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("shadow volume edges"),
            contents: bytemuck::cast_slice(&edges),
            usage: wgpu::BufferUsages::STORAGE,
        });
        (Arc::new(b), edges.len() as u32)
    });
    (buffer.clone(), *n)
}

impl Silhouettes {
    /// Builds the silhouette lists of every shadow caster in `geometry`'s slots.
    pub fn new(device: &wgpu::Device, frame: &FrameResources, geometry: &SceneGeometry) -> Self {
        let (read, write) = (Slot::Buffer { read_only: true }, Slot::Buffer { read_only: false });
        let classify_layout = pipeline::layout(
            device,
            "shadow volume classify layout",
            wgpu::ShaderStages::COMPUTE,
            &[read, read, write, write],
        );
        let draw_layout =
            pipeline::layout(device, "shadow volume draw layout", wgpu::ShaderStages::VERTEX, &[read, read, read]);
        let classify = pipeline::compute(
            device,
            CLASSIFY.label,
            &CLASSIFY.module(device),
            Some(&[&frame.layout, &geometry.object_layout, &classify_layout]),
            "classify",
        );
        let mut s = Self { classify, casters: BTreeMap::new(), classify_layout, draw_layout };
        for (slot, _) in geometry.iter() {
            s.insert(device, geometry, slot);
        }
        s
    }

    /// Makes the silhouette list of the object in `slot` (replacing any earlier one), if it
    /// casts shadows; removes the slot's list otherwise. No pipeline is made.
    pub fn insert(&mut self, device: &wgpu::Device, geometry: &SceneGeometry, slot: usize) {
        self.casters.remove(&slot);
        if let Some(set) = self.new_set(device, geometry, slot) {
            self.casters.insert(slot, set);
        }
    }

    /// Drops the silhouette list of `slot`.
    pub fn remove(&mut self, slot: usize) {
        self.casters.remove(&slot);
    }

    /// Group 2 of the extrusion's vertex stage: a silhouette list and its caster's edges and
    /// vertices ([`SilhouetteSet`]'s draw group).
    pub fn draw_layout(&self) -> &wgpu::BindGroupLayout {
        &self.draw_layout
    }

    /// Every caster's silhouette list, in slot order.
    pub fn sets(&self) -> Vec<&SilhouetteSet> {
        self.casters.values().collect()
    }

    /// A new silhouette list of the object in `slot` (None if it is empty or casts no
    /// shadow), for drawing its shadow volume at another pose (the thesis mask) or at this
    /// frame's ([`Self::insert`]).
    pub fn new_set(&self, device: &wgpu::Device, geometry: &SceneGeometry, slot: usize) -> Option<SilhouetteSet> {
        let object = geometry.get(slot).filter(|o| o.desc.casts_shadows)?;
        let (edges, n) = mesh_edges(device, object);
        Some(silhouette_set(
            device,
            &self.classify_layout,
            &self.draw_layout,
            &object.mesh.vertices,
            &edges,
            n,
            slot,
            "caster",
        ))
    }

    /// Records the classification of every caster at this frame's poses.
    pub fn record(
        &self,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        geometry: &SceneGeometry,
        timer: &mut PassTimer,
    ) {
        let timestamps = timer.compute("silhouettes");
        let objects = &geometry.object_bind_group;
        self.classify(queue, encoder, "shadow volume classify", timestamps, frame, objects, &self.sets());
    }

    /// Records the classification of the casters of `sets` with object uniforms `objects`
    /// (group 1) at another pose (the thesis mask's), untimed.
    pub fn record_at(
        &self,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        objects: &wgpu::BindGroup,
        sets: &[&SilhouetteSet],
    ) {
        self.classify(queue, encoder, "thesis silhouettes", None, frame, objects, sets);
    }

    /// Records the classification of `sets`: resets each one's indirect draw (0 vertices,
    /// 1 instance), then appends its silhouette edges.
    #[allow(clippy::too_many_arguments)]
    fn classify(
        &self,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        label: &str,
        timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
        frame: &FrameResources,
        objects: &wgpu::BindGroup,
        sets: &[&SilhouetteSet],
    ) {
        for set in sets {
            queue.write_buffer(&set.draw_args, 0, bytemuck::cast_slice(&[0u32, 1, 0, 0]));
        }
        let mut pass = encoder
            .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(label), timestamp_writes: timestamps });
        pass.set_pipeline(&self.classify);
        pass.set_bind_group(0, frame.bind_group(), &[]);
        for set in sets {
            pass.set_bind_group(1, objects, &[(set.object as u64 * UNIFORM_STRIDE) as u32]);
            pass.set_bind_group(2, &set.classify_group, &[]);
            let [x, y] = classify_groups(set.edge_count, ROW_GROUPS.load(std::sync::atomic::Ordering::Relaxed));
            pass.dispatch_workgroups(x, y, 1);
        }
    }
}

/// Most workgroups along one dispatch dimension (WebGPU's `maxComputeWorkgroupsPerDimension`
/// default, which every adapter offers).
const MAX_GROUPS_PER_DIMENSION: u32 = 65_535;

/// The row width the classify dispatch uses: [`MAX_GROUPS_PER_DIMENSION`], lowered by a unit
/// test to run the many-row path on an ordinary mesh.
static ROW_GROUPS: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(MAX_GROUPS_PER_DIMENSION);

/// The classify dispatch of `edges` edges (64 a workgroup): rows of at most `row` (at most
/// [`MAX_GROUPS_PER_DIMENSION`]) workgroups, as many rows as needed (the shader's edge index is
/// `x + y · 64 · row width`; the last row's extra invocations find no edge). A 1.5M-triangle
/// soup has 4.5M edges: 70,313 workgroups, over one dimension's limit.
fn classify_groups(edges: u32, row: u32) -> [u32; 2] {
    let groups = edges.div_ceil(64).max(1);
    let x = groups.min(row);
    [x, groups.div_ceil(x)]
}

/// Buffers and bind groups of one silhouette list of a caster (`n` edges in `buffer`).
#[allow(clippy::too_many_arguments)]
fn silhouette_set(
    device: &wgpu::Device,
    classify_layout: &wgpu::BindGroupLayout,
    draw_layout: &wgpu::BindGroupLayout,
    vertices: &wgpu::Buffer,
    buffer: &wgpu::Buffer,
    n: u32,
    object: usize,
    name: &str,
) -> SilhouetteSet {
    let silhouettes = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(&format!("shadow volume silhouettes ({})", name)),
        size: 4 * n.max(1) as u64,
        usage: wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    let draw_args = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(&format!("shadow volume draw ({})", name)),
        size: 16,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::INDIRECT | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    fn entry(binding: u32, b: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
        wgpu::BindGroupEntry { binding, resource: b.as_entire_binding() }
    }
    let classify_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("shadow volume classify"),
        layout: classify_layout,
        entries: &[entry(0, vertices), entry(1, buffer), entry(2, &silhouettes), entry(3, &draw_args)],
    });
    let draw_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("shadow volume draw"),
        layout: draw_layout,
        entries: &[entry(0, vertices), entry(1, buffer), entry(2, &silhouettes)],
    });
    SilhouetteSet { object, edge_count: n, classify_group, draw_group, draw_args }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::shapes::Shape;

    #[test]
    fn the_classify_dispatch_stays_within_the_per_dimension_limit() {
        // Every edge gets an invocation (x·y·64 ≥ edges) and no dimension passes the limit,
        // from one edge to the 4.5M edges of a 1.5M-triangle soup and the u32 maximum.
        for edges in [1u32, 64, 65, 4_194_240, 4_194_241, 4_500_000, 100_000_000, u32::MAX] {
            let [x, y] = classify_groups(edges, MAX_GROUPS_PER_DIMENSION);
            assert!(x <= MAX_GROUPS_PER_DIMENSION && y <= MAX_GROUPS_PER_DIMENSION, "{edges}: {x}x{y}");
            assert!(x as u64 * y as u64 * 64 >= edges as u64, "{edges}: {x}x{y} too few");
            // No whole row is empty: the rows are as few as the limit allows.
            assert!((x as u64 * (y as u64 - 1)) * 64 < edges as u64, "{edges}: {x}x{y} a row too many");
        }
        assert_eq!(classify_groups(4_500_000, MAX_GROUPS_PER_DIMENSION), [65_535, 2]);
    }

    #[test]
    fn many_rows_of_workgroups_classify_the_same_edges_as_one() {
        // The shader's edge index over several rows (`x + y · 64 · row width`): the dragon's
        // 72k edges in rows of 7 workgroups (161 rows) give the shadow distances of one row,
        // bit for bit. (Other tests running meanwhile take the same rows: same results.)
        use crate::gpu::context::ContextOptions;
        use crate::options::{Method, RenderOptions};
        use crate::renderer::Renderer;
        use std::sync::atomic::Ordering;
        let ctx = crate::gpu::GpuContext::new(ContextOptions { validation: true })
            .expect("GPU tests need an adapter and do not skip (CI installs lavapipe)");
        let scene = crate::scene::builtin::resolve_scene("dragon").unwrap();
        let distances = || {
            let mut r = Renderer::new(&ctx, &scene, RenderOptions::new([64, 36], Method::Hybrid)).unwrap();
            r.render(&ctx, &scene, 40).unwrap();
            r.read_shadow_distances(&ctx).unwrap().unwrap()
        };
        let one_row = distances();
        ROW_GROUPS.store(7, Ordering::Relaxed);
        let rows = distances();
        ROW_GROUPS.store(MAX_GROUPS_PER_DIMENSION, Ordering::Relaxed);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&one_row.0), bits(&rows.0), "d_front");
        assert_eq!(bits(&one_row.1), bits(&rows.1), "d_back");
        // Not vacuous: the dragon's shadow covers some pixels.
        assert!(one_row.0.iter().any(|&d| d < crate::passes::shadow_volumes::NONE_FRONT));
    }

    #[test]
    fn closed_meshes_have_only_manifold_edges() {
        // A closed 2-manifold has E = 3F/2 edges, each with two opposite directed uses.
        let m = Shape::Torus { major_radius: 1.0, minor_radius: 0.3, segments: 24, sides: 12 }.mesh();
        let (edges, c) = build_edges(&m);
        assert_eq!(c, EdgeCounts { manifold: m.triangles.len() * 3 / 2, boundary: 0, non_manifold: 0 });
        assert_eq!(edges.len(), c.manifold);
        assert!(edges.iter().all(|e| e[3] != ALWAYS));
    }

    #[test]
    fn open_and_non_manifold_edges_are_always_extruded() {
        // Two triangles sharing an edge: 1 manifold edge and 4 boundary edges.
        let mut m = Mesh {
            positions: vec![glam::Vec3::ZERO, glam::Vec3::X, glam::Vec3::Y, glam::Vec3::new(1.0, 1.0, 0.0)],
            triangles: vec![[0, 1, 2], [2, 1, 3]],
        };
        let (_, c) = build_edges(&m);
        assert_eq!(c, EdgeCounts { manifold: 1, boundary: 4, non_manifold: 0 });
        // A third face on the shared edge makes it non-manifold; a flipped face makes its
        // shared edge inconsistently wound (both uses in the same direction).
        m.positions.push(glam::Vec3::Z);
        m.triangles.push([1, 2, 4]);
        let (edges, c) = build_edges(&m);
        assert_eq!(c.non_manifold, 1);
        assert_eq!(edges.iter().filter(|e| e[3] == ALWAYS).count(), c.boundary + c.non_manifold);
    }

    #[test]
    fn the_stanford_dragon_has_its_documented_defects() {
        let path = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/meshes/dragon_vrip_res3.ply.gz"));
        let m = crate::scene::loaders::load_mesh(path).unwrap();
        let (_, c) = build_edges(&m);
        // assets/CREDITS.md (this crate): 2,094 edges on three or more faces. Inconsistent pairs add to ours.
        assert!(c.non_manifold >= 2094, "{c:?}");
        assert_eq!(c.manifold + c.boundary + c.non_manifold, build_edges(&m).0.len());
    }
}
