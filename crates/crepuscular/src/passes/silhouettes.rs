//! Silhouette edges of the shadow casters, for the shadow volumes (Wyman & Ramsey 2008, after
//! Crow 1977), profiler scope "silhouettes".
//!
//! Every caster's edges and positions lie in the object store's caster arrays
//! ([`super::geometry`]; the edge adjacency is [`crate::scene::edges`], built once per mesh at
//! its first caster). Each frame a compute pass (`shadow_volumes.wgsl` with `CLASSIFY`, which
//! shares the edge and vertex declarations with the extrusion) classifies every edge of every
//! caster against the light, one dispatch per caster, and appends the silhouettes — with every
//! edge it cannot classify (boundary edges, edges of three or more faces, inconsistently wound
//! pairs — so open and non-manifold meshes such as the Stanford dragon stay conservative: extra
//! polygons only widen the marched interval) — to one [`SilhouetteList`] shared by all casters,
//! counting them into the list's one indirect draw ([`super::shadow_volumes`]). So the quads of
//! any number of casters are one draw, and objects come and go with no list made or dropped:
//! a list only grows (doubling) when the casters' edges outgrow it.

use super::frame::FrameResources;
use super::geometry::{SceneGeometry, UNIFORM_STRIDE};
use super::shader::{Shader, OBJECT_PRELUDE};
use crate::gpu::pipeline::{self, Slot};
use crate::gpu::profiling::PassTimer;

/// The per-frame classification of the edges (compute `classify`).
const CLASSIFY: Shader = Shader {
    label: "shadow volume classify",
    prelude: OBJECT_PRELUDE,
    wgsl: include_str!("../shaders/shadow_volumes.wgsl"),
    defines: &["CLASSIFY"],
};
/// The pass's shaders.
#[cfg(test)]
pub const SHADERS: &[Shader] = &[CLASSIFY];

/// Bytes of one silhouette entry, `(slot, edge)`.
const ENTRY: u64 = 8;
/// Entries of a list's first allocation (then doubling).
const FIRST_ENTRIES: u32 = 1024;

/// One list of silhouette edges of any number of casters, filled by the classify pass, and the
/// indirect draw of its quads.
pub struct SilhouetteList {
    label: &'static str,
    /// Entries it holds.
    capacity: u32,
    /// The caster arrays' generation its bind groups name.
    generation: u64,
    /// Kept alive for the bind groups.
    _silhouettes: wgpu::Buffer,
    /// `DrawIndirectArgs`, the vertex count filled in by the classify pass.
    draw_args: wgpu::Buffer,
    classify_group: wgpu::BindGroup,
    draw_group: wgpu::BindGroup,
}

impl SilhouetteList {
    /// Records the quads of the list (classified before) into `pass`, whose pipeline uses the
    /// shadow volumes' vertex stage ([`super::shadow_volumes::ShadowVolumePass::vertex_stage`]),
    /// with the object uniforms bound whole as `objects` (group 1, one of
    /// [`SceneGeometry::object_arrays`]): one indirect draw.
    pub fn draw<'a>(&'a self, pass: &mut wgpu::RenderPass<'a>, objects: &'a wgpu::BindGroup) {
        pass.set_bind_group(1, objects, &[]);
        pass.set_bind_group(2, &self.draw_group, &[]);
        pass.draw_indirect(&self.draw_args, 0);
    }
}

/// Layouts of a list's bind groups: classification (group 2 of `classify`) and drawing (group 2
/// of the extrusion's vertex stage), and how many times a list grew.
struct ListLayouts {
    classify: wgpu::BindGroupLayout,
    draw: wgpu::BindGroupLayout,
    growths: std::sync::atomic::AtomicU32,
}

/// The classification pass and the list of every caster at this frame's poses.
pub struct Silhouettes {
    classify: wgpu::ComputePipeline,
    layouts: ListLayouts,
    /// Every caster's silhouettes at this frame's poses.
    list: SilhouetteList,
}

impl Silhouettes {
    /// The classification pipeline and the list of `geometry`'s casters.
    pub fn new(device: &wgpu::Device, frame: &FrameResources, geometry: &SceneGeometry) -> Self {
        let (read, write) = (Slot::Buffer { read_only: true }, Slot::Buffer { read_only: false });
        let layouts = ListLayouts {
            classify: pipeline::layout(
                device,
                "shadow volume classify layout",
                wgpu::ShaderStages::COMPUTE,
                &[read, read, write, write],
            ),
            draw: pipeline::layout(
                device,
                "shadow volume draw layout",
                wgpu::ShaderStages::VERTEX,
                &[read, read, read],
            ),
            growths: Default::default(),
        };
        let classify = pipeline::compute(
            device,
            CLASSIFY.label,
            &CLASSIFY.module(device),
            Some(&[&frame.layout, &geometry.object_layout, &layouts.classify]),
            "classify",
        );
        let list = layouts.list(device, geometry, "caster silhouettes", FIRST_ENTRIES);
        let mut s = Self { classify, layouts, list };
        s.sync(device, geometry);
        s
    }

    /// Fits the list to the casters in `geometry`'s slots now (call after the slots changed and
    /// before recording).
    pub fn sync(&mut self, device: &wgpu::Device, geometry: &SceneGeometry) {
        let edges = geometry.iter().map(|(_, o)| o.caster_edges() as u64).sum();
        self.layouts.fit(device, geometry, &mut self.list, edges);
    }

    /// A new empty list, for casters classified at other poses (the thesis mask's).
    pub fn new_list(&self, device: &wgpu::Device, geometry: &SceneGeometry, label: &'static str) -> SilhouetteList {
        self.layouts.list(device, geometry, label, FIRST_ENTRIES)
    }

    /// Makes `list` hold `edges` entries (growing by doubling) and name the caster arrays of now.
    pub fn fit(&self, device: &wgpu::Device, geometry: &SceneGeometry, list: &mut SilhouetteList, edges: u64) {
        self.layouts.fit(device, geometry, list, edges);
    }

    /// Group 2 of the extrusion's vertex stage: the caster arrays and a silhouette list
    /// ([`SilhouetteList`]'s draw group).
    pub fn draw_layout(&self) -> &wgpu::BindGroupLayout {
        &self.layouts.draw
    }

    /// How many times a silhouette list (this one or another made by [`Self::new_list`]) grew.
    pub fn growths(&self) -> u32 {
        self.layouts.growths.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// The list of every caster at this frame's poses.
    pub fn list(&self) -> &SilhouetteList {
        &self.list
    }

    /// Records the classification of every caster at this frame's poses.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        geometry: &SceneGeometry,
        timer: &mut PassTimer,
    ) {
        let timestamps = timer.compute("silhouettes");
        let objects = &geometry.object_bind_group;
        let casters = geometry.iter().map(|(i, _)| i);
        self.classify(encoder, "shadow volume classify", timestamps, frame, geometry, objects, &self.list, casters);
    }

    /// Records the classification of the casters among `slots` into `list` with object
    /// uniforms `objects` (group 1, at another pose: the thesis mask's), untimed.
    pub fn record_at(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        geometry: &SceneGeometry,
        objects: &wgpu::BindGroup,
        list: &SilhouetteList,
        slots: &[usize],
    ) {
        self.classify(encoder, "thesis silhouettes", None, frame, geometry, objects, list, slots.iter().copied());
    }

    /// Records the classification of the casters among `slots` into `list`: clears its
    /// indirect draw (the shader sets the one instance), then appends their silhouette edges,
    /// one dispatch per caster.
    #[allow(clippy::too_many_arguments)]
    fn classify(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        label: &str,
        timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
        frame: &FrameResources,
        geometry: &SceneGeometry,
        objects: &wgpu::BindGroup,
        list: &SilhouetteList,
        slots: impl Iterator<Item = usize>,
    ) {
        encoder.clear_buffer(&list.draw_args, 0, None);
        let mut pass = encoder
            .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(label), timestamp_writes: timestamps });
        pass.set_pipeline(&self.classify);
        pass.set_bind_group(0, frame.bind_group(), &[]);
        pass.set_bind_group(2, &list.classify_group, &[]);
        let row = ROW_GROUPS.load(std::sync::atomic::Ordering::Relaxed);
        for slot in slots {
            let Some(edges) = geometry.get(slot).map(|o| o.caster_edges()).filter(|&n| n > 0) else { continue };
            pass.set_bind_group(1, objects, &[(slot as u64 * UNIFORM_STRIDE) as u32]);
            let [x, y] = classify_groups(edges, row);
            pass.dispatch_workgroups(x, y, 1);
        }
    }
}

impl ListLayouts {
    /// Makes `list` hold `edges` entries (doubling) and name `geometry`'s caster arrays of now.
    fn fit(&self, device: &wgpu::Device, geometry: &SceneGeometry, list: &mut SilhouetteList, edges: u64) {
        if edges > list.capacity as u64 || list.generation != geometry.arrays_generation {
            if edges > list.capacity as u64 {
                self.growths.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            }
            let mut capacity = list.capacity.max(1) as u64;
            while capacity < edges {
                capacity *= 2;
            }
            // The caster arrays hold at most u32::MAX edges.
            *list = self.list(device, geometry, list.label, capacity.min(u32::MAX as u64) as u32);
        }
    }

    /// A list of `capacity` entries over `geometry`'s caster arrays.
    fn list(
        &self,
        device: &wgpu::Device,
        geometry: &SceneGeometry,
        label: &'static str,
        capacity: u32,
    ) -> SilhouetteList {
        let silhouettes = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: ENTRY * capacity.max(1) as u64,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let draw_args = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("shadow volume draw"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::INDIRECT | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        fn entry(binding: u32, b: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry { binding, resource: b.as_entire_binding() }
        }
        let [positions, edges] = geometry.caster_arrays();
        let classify_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow volume classify"),
            layout: &self.classify,
            entries: &[entry(0, positions), entry(1, edges), entry(2, &silhouettes), entry(3, &draw_args)],
        });
        let draw_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow volume draw"),
            layout: &self.draw,
            entries: &[entry(0, positions), entry(1, edges), entry(2, &silhouettes)],
        });
        SilhouetteList {
            label,
            capacity,
            generation: geometry.arrays_generation,
            _silhouettes: silhouettes,
            draw_args,
            classify_group,
            draw_group,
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

#[cfg(test)]
mod tests {
    use super::*;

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
        assert!(one_row.0.iter().any(|d| d.is_finite()));
    }
}
