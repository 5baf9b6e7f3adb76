//! Shadow volumes (Wyman & Ramsey 2008, after Crow 1977): per pixel the front-most and
//! back-most shadow-polygon distance in front of the visible surface.
//!
//! Edge adjacency is built once per mesh on the CPU ([`build_edges`]) from the welded indices;
//! each frame the vertex shader classifies every edge against the light and extrudes the
//! silhouettes (plus every edge it cannot classify: boundary edges, edges of three or more faces,
//! inconsistently wound pairs — so open and non-manifold meshes such as the Stanford dragon stay
//! conservative: extra polygons only widen the marched interval). The quads are rasterised with
//! the surface pass's depth buffer (test on, write off), and two `R32Float` targets blend the
//! eye distance with MIN (`d_front`) and MAX (`d_back`). A pixel no polygon reaches keeps
//! `d_front = NONE_FRONT`, `d_back = 0`.

use std::collections::HashMap;

use wgpu::util::DeviceExt;

use super::frame::{FrameResources, PingPong};
use super::geometry::{SceneGeometry, UNIFORM_STRIDE};
use super::shader::{Shader, PRELUDE};
use crate::gpu::pipeline::{self, Slot};
use crate::gpu::profiling::PassTimer;
use crate::gpu::targets;
use crate::scene::Mesh;

const WGSL: &str = include_str!("../shaders/shadow_volumes.wgsl");
/// Extrusion and rasterisation of the quads (vertex `vs_main`, fragments `fs_main` and, for the
/// thesis mask, `fs_mask`).
const DRAW: Shader = Shader { label: "shadow volumes", prelude: PRELUDE, wgsl: WGSL, defines: &[] };
/// The per-frame classification of the edges (compute `classify`).
const CLASSIFY: Shader =
    Shader { label: "shadow volume classify", prelude: PRELUDE, wgsl: WGSL, defines: &["CLASSIFY"] };
/// The pass's shaders.
pub const SHADERS: &[Shader] = &[DRAW, CLASSIFY];

/// Format of the two distance targets.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;
/// `d_front` where no shadow polygon covers the pixel.
pub const NONE_FRONT: f32 = 3.0e38;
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

struct CasterEdges {
    set: SilhouetteSet,
    edges: std::sync::Arc<wgpu::Buffer>,
}

/// The shadow-volume pass and its `d_front`, `d_back` targets.
pub struct ShadowVolumePass {
    pipeline: wgpu::RenderPipeline,
    classify: wgpu::ComputePipeline,
    casters: Vec<CasterEdges>,
    classify_layout: wgpu::BindGroupLayout,
    draw_layout: wgpu::BindGroupLayout,
    shader: wgpu::ShaderModule,
    /// Nearest shadow-polygon distance per pixel ([`NONE_FRONT`] where none); this frame's and
    /// last frame's with history, like `back`.
    pub front: PingPong<wgpu::Texture>,
    /// Farthest shadow-polygon distance per pixel in front of the surface (0 where none).
    pub back: PingPong<wgpu::Texture>,
    front_view: PingPong<wgpu::TextureView>,
    back_view: PingPong<wgpu::TextureView>,
    /// Edge counts over all casters.
    pub counts: EdgeCounts,
}

impl ShadowVolumePass {
    /// Builds edge lists of every shadow caster and the pass at `size`, with last frame's
    /// targets kept (`history`) or not.
    pub fn new(
        device: &wgpu::Device,
        frame: &FrameResources,
        geometry: &SceneGeometry,
        scene: &crate::scene::Scene,
        size: [u32; 2],
        history: bool,
    ) -> Self {
        let (read, write) = (Slot::Buffer { read_only: true }, Slot::Buffer { read_only: false });
        let classify_layout = pipeline::layout(
            device,
            "shadow volume classify layout",
            wgpu::ShaderStages::COMPUTE,
            &[read, read, write, write],
        );
        let draw_layout =
            pipeline::layout(device, "shadow volume draw layout", wgpu::ShaderStages::VERTEX, &[read, read, read]);
        let mut counts = EdgeCounts::default();
        let mut built: Vec<(*const Mesh, std::sync::Arc<wgpu::Buffer>, u32)> = Vec::new();
        let mut casters = Vec::new();
        for (i, o) in scene.objects.iter().enumerate() {
            if !o.casts_shadows {
                continue;
            }
            let key = std::sync::Arc::as_ptr(&o.mesh);
            let (buffer, n) = match built.iter().find(|(k, _, _)| *k == key) {
                Some((_, b, n)) => (b.clone(), *n),
                None => {
                    let (edges, c) = build_edges(&o.mesh);
                    counts.manifold += c.manifold;
                    counts.boundary += c.boundary;
                    counts.non_manifold += c.non_manifold;
                    let b = std::sync::Arc::new(device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some(&format!("shadow volume edges ({})", o.name)),
                        contents: bytemuck::cast_slice(&edges),
                        usage: wgpu::BufferUsages::STORAGE,
                    }));
                    built.push((key, b.clone(), edges.len() as u32));
                    (b, edges.len() as u32)
                }
            };
            let set = silhouette_set(
                device,
                &classify_layout,
                &draw_layout,
                &geometry.meshes[i].vertices,
                &buffer,
                n,
                i,
                &o.name,
            );
            casters.push(CasterEdges { set, edges: buffer.clone() });
        }
        let front = PingPong::new(history, |_| targets::render_target(device, "shadow volumes::front", size, FORMAT));
        let back = PingPong::new(history, |_| targets::render_target(device, "shadow volumes::back", size, FORMAT));
        let shader = DRAW.module(device);
        let classify = pipeline::compute(
            device,
            CLASSIFY.label,
            &CLASSIFY.module(device),
            Some(&[&frame.layout, &geometry.object_layout, &classify_layout]),
            "classify",
        );
        // MIN (d_front) or MAX (d_back) of the eye distances.
        let target = |operation| {
            let c = wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::One,
                dst_factor: wgpu::BlendFactor::One,
                operation,
            };
            let blend = Some(wgpu::BlendState { color: c, alpha: c });
            Some(wgpu::ColorTargetState { format: FORMAT, blend, write_mask: wgpu::ColorWrites::RED })
        };
        let pipeline = pipeline::render(
            device,
            &pipeline::RenderSpec {
                label: "shadow volumes",
                module: &shader,
                groups: &[&frame.layout, &geometry.object_layout, &draw_layout],
                vertex: "vs_main",
                buffers: &[],
                depth_stencil: Some(pipeline::depth_test(
                    super::surface::DEPTH_FORMAT,
                    false,
                    wgpu::CompareFunction::Greater,
                )),
                fragment: Some(("fs_main", &[target(wgpu::BlendOperation::Min), target(wgpu::BlendOperation::Max)])),
            },
        );
        let front_view = front.map(|t| t.create_view(&Default::default()));
        let back_view = back.map(|t| t.create_view(&Default::default()));
        Self {
            pipeline,
            classify,
            casters,
            classify_layout,
            draw_layout,
            shader,
            front,
            back,
            front_view,
            back_view,
            counts,
        }
    }

    /// A new silhouette list of caster `object` (None if it casts no shadow), for drawing its
    /// shadow volume at another pose (the thesis mask).
    pub fn silhouette_set(
        &self,
        device: &wgpu::Device,
        geometry: &SceneGeometry,
        object: usize,
    ) -> Option<SilhouetteSet> {
        let c = self.casters.iter().find(|c| c.set.object == object)?;
        Some(silhouette_set(
            device,
            &self.classify_layout,
            &self.draw_layout,
            &geometry.meshes[object].vertices,
            &c.edges,
            c.set.edge_count,
            object,
            "thesis mask",
        ))
    }

    /// Records the classification of the casters of `sets` with object uniforms `objects`
    /// (group 1) at another pose (the thesis mask's), untimed.
    pub fn record_classify(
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
            pass.dispatch_workgroups(set.edge_count.div_ceil(64), 1, 1);
        }
    }

    /// Records the quads of `set` (classified before) into `pass`, whose pipeline uses this
    /// pass's vertex stage ([`Self::vertex_stage`]).
    pub fn draw_set<'a>(&self, pass: &mut wgpu::RenderPass<'a>, objects: &'a wgpu::BindGroup, set: &'a SilhouetteSet) {
        pass.set_bind_group(1, objects, &[(set.object as u64 * UNIFORM_STRIDE) as u32]);
        pass.set_bind_group(2, &set.draw_group, &[]);
        pass.draw_indirect(&set.draw_args, 0);
    }

    /// The shadow-volume shader module (vertex entry `vs_main`, fragment entry `fs_mask`) and
    /// the group-2 layout its vertex stage needs, for other pipelines drawing the quads.
    pub fn vertex_stage(&self) -> (&wgpu::ShaderModule, &wgpu::BindGroupLayout) {
        (&self.shader, &self.draw_layout)
    }

    /// Views of `d_front`.
    pub fn front_view(&self) -> &PingPong<wgpu::TextureView> {
        &self.front_view
    }
    /// Views of `d_back`.
    pub fn back_view(&self) -> &PingPong<wgpu::TextureView> {
        &self.back_view
    }

    /// Records the pass; `depth` is the surface pass's depth buffer.
    pub fn record(
        &self,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        geometry: &SceneGeometry,
        depth: &wgpu::TextureView,
        timer: &mut PassTimer,
    ) {
        let sets: Vec<&SilhouetteSet> = self.casters.iter().map(|c| &c.set).collect();
        let objects = &geometry.object_bind_group;
        let timestamps = timer.compute("silhouettes");
        self.classify(queue, encoder, "shadow volume classify", timestamps, frame, objects, &sets);
        let clear = |v: f64| wgpu::LoadOp::Clear(wgpu::Color { r: v, g: 0.0, b: 0.0, a: 0.0 });
        let colors = [
            targets::color(self.front_view.current(frame), clear(NONE_FRONT as f64)),
            targets::color(self.back_view.current(frame), clear(0.0)),
        ];
        let depth = targets::depth(depth, wgpu::LoadOp::Load);
        let mut pass =
            targets::render_pass(encoder, "shadow volumes pass", &colors, depth, timer.render("shadow volumes"));
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, frame.bind_group(), &[]);
        for set in sets {
            self.draw_set(&mut pass, objects, set);
        }
    }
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
        let path =
            std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/meshes/dragon_vrip_res3.ply.gz"));
        let m = crate::scene::loaders::load_mesh(path).unwrap();
        let (_, c) = build_edges(&m);
        // assets/CREDITS.md: 2,094 edges on three or more faces. Inconsistent pairs add to ours.
        assert!(c.non_manifold >= 2094, "{c:?}");
        assert_eq!(c.manifold + c.boundary + c.non_manifold, build_edges(&m).0.len());
    }
}
