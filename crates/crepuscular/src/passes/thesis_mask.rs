//! The thesis's temporal mask (Lin, §4.1–4.2 and §5.1–5.2): the moving objects (those with a
//! motion and those whose transform changed since the previous frame) and their shadow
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
use super::shader::{Shader, OBJECT_PRELUDE};
use super::shadow_volumes::ShadowVolumePass;
use super::silhouettes::SilhouetteList;
use crate::gpu::{pipeline, targets};

const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R8Unorm;

/// The moving objects themselves, as coverage (their volumes use the shadow-volume pass's).
const OBJECTS: Shader = Shader {
    label: "thesis mask objects",
    prelude: OBJECT_PRELUDE,
    wgsl: include_str!("../shaders/thesis_mask.wgsl"),
    defines: &[],
};
/// The pass's shaders.
#[cfg(test)]
pub const SHADERS: &[Shader] = &[OBJECTS];

/// The thesis mask's rasterisation.
pub struct ThesisMaskPass {
    objects: wgpu::RenderPipeline,
    volumes: wgpu::RenderPipeline,
    /// This frame's moving objects, ascending (see [`Self::set_moving`]).
    moving: Vec<usize>,
    /// The moving casters' silhouettes at the previous and at the current pose.
    lists: [SilhouetteList; 2],
    /// Coverage target, full resolution (owned here; the mask reads it through `view`).
    _texture: wgpu::Texture,
    view: wgpu::TextureView,
}

impl ThesisMaskPass {
    /// Creates the pass at image `size`.
    pub fn new(
        device: &wgpu::Device,
        frame: &FrameResources,
        geometry: &SceneGeometry,
        volumes: &ShadowVolumePass,
        size: [u32; 2],
    ) -> Self {
        let texture = targets::render_target(device, "temporal::thesis mask", size, FORMAT);
        let view = texture.create_view(&Default::default());
        let target = [pipeline::color_target(FORMAT, wgpu::ColorWrites::RED)];
        let objects = pipeline::render(
            device,
            &pipeline::RenderSpec {
                label: "thesis mask objects",
                module: &OBJECTS.module(device),
                groups: &[&frame.layout, &geometry.object_layout],
                vertex: "vs_main",
                buffers: &[VERTEX_LAYOUT],
                depth_stencil: None,
                fragment: Some(("fs_main", &target)),
            },
        );
        let (volume_shader, draw_layout) = volumes.vertex_stage();
        let volumes_pipeline = pipeline::render(
            device,
            &pipeline::RenderSpec {
                label: "thesis mask volumes",
                module: volume_shader,
                groups: &[&frame.layout, &geometry.object_array_layout, draw_layout],
                vertex: "vs_main",
                buffers: &[],
                depth_stencil: None,
                fragment: Some(("fs_mask", &target)),
            },
        );
        let mut pass = Self {
            objects,
            volumes: volumes_pipeline,
            moving: Vec::new(),
            lists: ["thesis silhouettes (previous poses)", "thesis silhouettes"]
                .map(|label| volumes.silhouettes.new_list(device, geometry, label)),
            _texture: texture,
            view,
        };
        // The objects with a motion move in (almost) every frame: their lists are made now.
        let moving: Vec<usize> = geometry.iter().filter(|(_, o)| o.desc.animated).map(|(i, _)| i).collect();
        pass.set_moving(device, geometry, volumes, moving);
        pass
    }

    /// Sets the objects drawn at their previous and current poses by the next
    /// [`Self::record`] (`moving` ascending): the objects with a motion and every object whose
    /// `world_from_object` changed since the previous frame.
    pub fn set_moving(
        &mut self,
        device: &wgpu::Device,
        geometry: &SceneGeometry,
        volumes: &ShadowVolumePass,
        moving: Vec<usize>,
    ) {
        let edges = moving.iter().filter_map(|&i| geometry.get(i)).map(|o| o.caster_edges() as u64).sum();
        for list in &mut self.lists {
            volumes.silhouettes.fit(device, geometry, list, edges);
        }
        self.moving = moving;
    }

    /// Forgets `slot` (its object was removed or replaced).
    pub fn forget(&mut self, slot: usize) {
        self.moving.retain(|&i| i != slot);
    }

    /// Records the mask: `geometry.previous` must hold the previous frame's poses.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        geometry: &SceneGeometry,
        volumes: &ShadowVolumePass,
    ) {
        let poses = [&geometry.previous_bind_group, &geometry.object_bind_group];
        for (objects, list) in poses.iter().zip(&self.lists) {
            volumes.silhouettes.record_at(encoder, frame, geometry, objects, list, &self.moving);
        }
        let color = targets::color(&self.view, wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT));
        let mut pass = targets::render_pass(encoder, "thesis mask pass", &[color], None, None);
        pass.set_bind_group(0, frame.bind_group(), &[]);
        pass.set_pipeline(&self.objects);
        for objects in poses {
            for i in &self.moving {
                let Some(object) = geometry.get(*i) else { continue };
                let mesh = &object.mesh;
                pass.set_bind_group(1, objects, &[(*i as u64 * UNIFORM_STRIDE) as u32]);
                pass.set_vertex_buffer(0, mesh.vertices.slice(..));
                pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..mesh.index_count, 0, 0..1);
            }
        }
        pass.set_pipeline(&self.volumes);
        // The lists are at the previous, then the current poses: the arrays are [current, previous].
        let [current, previous] = &geometry.object_arrays;
        for (objects, list) in [previous, current].into_iter().zip(&self.lists) {
            list.draw(&mut pass, objects);
        }
    }

    /// View of the coverage target.
    pub fn view(&self) -> &wgpu::TextureView {
        &self.view
    }
}
