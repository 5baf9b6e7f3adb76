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

use super::frame::FrameResources;
use super::geometry::{SceneGeometry, UNIFORM_STRIDE};
use crate::gpu::profiling::PassTimer;
use crate::scene::Mesh;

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
    /// Nearest shadow-polygon distance per pixel ([`NONE_FRONT`] where none).
    pub front: wgpu::Texture,
    /// Farthest shadow-polygon distance per pixel in front of the surface (0 where none).
    pub back: wgpu::Texture,
    front_view: wgpu::TextureView,
    back_view: wgpu::TextureView,
    /// Edge counts over all casters.
    pub counts: EdgeCounts,
}

impl ShadowVolumePass {
    /// Builds edge lists of every shadow caster and the pass at `size`.
    pub fn new(
        device: &wgpu::Device,
        frame: &FrameResources,
        geometry: &SceneGeometry,
        scene: &crate::scene::Scene,
        size: [u32; 2],
    ) -> Self {
        let storage = |binding, visibility, read_only| wgpu::BindGroupLayoutEntry {
            binding,
            visibility,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let (c, v) = (wgpu::ShaderStages::COMPUTE, wgpu::ShaderStages::VERTEX);
        let classify_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow volume classify layout"),
            entries: &[storage(0, c, true), storage(1, c, true), storage(2, c, false), storage(3, c, false)],
        });
        let draw_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow volume draw layout"),
            entries: &[storage(0, v, true), storage(1, v, true), storage(2, v, true)],
        });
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
        let target = |label| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            })
        };
        let front = target("shadow volumes::front");
        let back = target("shadow volumes::back");
        let wgsl = include_str!("../shaders/shadow_volumes.wgsl");
        let shader =
            super::shader_module(device, "shadow volumes", &super::shader_source(&super::shader_variant(wgsl, &[])));
        let classify_shader = super::shader_module(
            device,
            "shadow volume classify",
            &super::shader_source(&super::shader_variant(wgsl, &["CLASSIFY"])),
        );
        let classify_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow volume classify"),
            bind_group_layouts: &[Some(&frame.layout), Some(&geometry.object_layout), Some(&classify_layout)],
            immediate_size: 0,
        });
        let classify = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("shadow volume classify"),
            layout: Some(&classify_pipeline_layout),
            module: &classify_shader,
            entry_point: Some("classify"),
            compilation_options: Default::default(),
            cache: None,
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow volumes"),
            bind_group_layouts: &[Some(&frame.layout), Some(&geometry.object_layout), Some(&draw_layout)],
            immediate_size: 0,
        });
        let blend = |operation| wgpu::BlendState {
            color: wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::One,
                dst_factor: wgpu::BlendFactor::One,
                operation,
            },
            alpha: wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::One,
                dst_factor: wgpu::BlendFactor::One,
                operation,
            },
        };
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shadow volumes"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: super::surface::DEPTH_FORMAT,
                depth_write_enabled: Some(false),
                depth_compare: Some(wgpu::CompareFunction::Greater),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &shader,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[
                    Some(wgpu::ColorTargetState {
                        format: FORMAT,
                        blend: Some(blend(wgpu::BlendOperation::Min)),
                        write_mask: wgpu::ColorWrites::RED,
                    }),
                    Some(wgpu::ColorTargetState {
                        format: FORMAT,
                        blend: Some(blend(wgpu::BlendOperation::Max)),
                        write_mask: wgpu::ColorWrites::RED,
                    }),
                ],
            }),
            multiview_mask: None,
            cache: None,
        });
        let front_view = front.create_view(&Default::default());
        let back_view = back.create_view(&Default::default());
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

    /// Records the classification of `set`'s caster with object uniforms `objects` (group 1).
    pub fn record_classify(
        &self,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        objects: &wgpu::BindGroup,
        sets: &[&SilhouetteSet],
    ) {
        for set in sets {
            queue.write_buffer(&set.draw_args, 0, bytemuck::cast_slice(&[0u32, 1, 0, 0]));
        }
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("thesis silhouettes"),
            timestamp_writes: None,
        });
        pass.set_pipeline(&self.classify);
        pass.set_bind_group(0, &frame.bind_group, &[]);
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

    /// View of `d_front`.
    pub fn front_view(&self) -> &wgpu::TextureView {
        &self.front_view
    }
    /// View of `d_back`.
    pub fn back_view(&self) -> &wgpu::TextureView {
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
        // Classify: reset each caster's indirect draw (0 vertices, 1 instance), then append.
        for c in &self.casters {
            queue.write_buffer(&c.set.draw_args, 0, bytemuck::cast_slice(&[0u32, 1, 0, 0]));
        }
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("shadow volume classify"),
                timestamp_writes: timer.compute("silhouettes"),
            });
            pass.set_pipeline(&self.classify);
            pass.set_bind_group(0, &frame.bind_group, &[]);
            for c in &self.casters {
                let c = &c.set;
                pass.set_bind_group(1, &geometry.object_bind_group, &[(c.object as u64 * UNIFORM_STRIDE) as u32]);
                pass.set_bind_group(2, &c.classify_group, &[]);
                pass.dispatch_workgroups(c.edge_count.div_ceil(64), 1, 1);
            }
        }
        let clear = |v: f64| wgpu::Operations {
            load: wgpu::LoadOp::Clear(wgpu::Color { r: v, g: 0.0, b: 0.0, a: 0.0 }),
            store: wgpu::StoreOp::Store,
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("shadow volumes pass"),
            color_attachments: &[
                Some(wgpu::RenderPassColorAttachment {
                    view: &self.front_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: clear(NONE_FRONT as f64),
                }),
                Some(wgpu::RenderPassColorAttachment {
                    view: &self.back_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: clear(0.0),
                }),
            ],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: depth,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            timestamp_writes: timer.render("shadow volumes"),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &frame.bind_group, &[]);
        for c in &self.casters {
            let c = &c.set;
            pass.set_bind_group(1, &geometry.object_bind_group, &[(c.object as u64 * UNIFORM_STRIDE) as u32]);
            pass.set_bind_group(2, &c.draw_group, &[]);
            pass.draw_indirect(&c.draw_args, 0);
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
