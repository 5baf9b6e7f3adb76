//! The min/max depth hierarchy of the shadow map, profiler scope "depth bounds"
//! (`depth_bounds.wgsl`), built every frame for the analytic method ([`super::analytic`]): level
//! `l` (mip `l`) holds, per block of `2^(l+1)` × `2^(l+1)` shadow-map texels, the nearest and the
//! farthest stored depth. A view ray whose light-space depth stays at or in front of a block's
//! nearest depth over the block is lit there, one behind its farthest depth is shadowed there,
//! whatever the texels inside: the analytic walk skips such runs of texels in one step. This is
//! Chen, Baran, Durand and Jarosz's (2011) 1D min/max tree of an epipolar line, made a 2D mip
//! pyramid of the whole map (as in hierarchical depth-buffer traversal), since our rays are not
//! rectified to epipolar lines.
//!
//! Mip 0 is half the shadow map's size rounded up to a power of two, so that every level is
//! exactly half the one below and block `i` of a level covers blocks `2i` and `2i + 1` of the one
//! below at every map size; blocks past the shadow map's edge hold the empty interval.
//!
//! With a shadow map that keeps last frame's (adaptive over analytic), the hierarchy is a pair
//! too, one per slot, so that the exact temporal mask can compare this frame's bounds with last
//! frame's ([`super::hierarchy_changes`]).

use super::frame::PingPong;
use super::shader::Shader;
use crate::gpu::profiling::PassTimer;
use crate::gpu::{pipeline, targets};

/// Entries `first` and `reduce` (no prelude: no frame uniform).
const SHADER: Shader =
    Shader { label: "depth bounds", prelude: &[], wgsl: include_str!("../shaders/depth_bounds.wgsl"), defines: &[] };
/// The pass's shaders.
#[cfg(test)]
pub const SHADERS: &[Shader] = &[SHADER];

// Group 0 of `first`: the shadow map (read) and mip 0 (written).
const SHADOW_DEPTH: (u32, &str) = (0, "shadow_depth");
const LEVEL0: (u32, &str) = (1, "level0");
// Group 0 of `reduce`: a mip (read) and the next coarser one (written).
const FINER: (u32, &str) = (2, "finer");
const COARSER: (u32, &str) = (3, "coarser");

/// The hierarchy and the passes that build it.
pub struct DepthBounds {
    first: wgpu::ComputePipeline,
    /// Per slot of the shadow map's pair.
    first_group: PingPong<wgpu::BindGroup>,
    reduce: wgpu::ComputePipeline,
    /// Per slot, per mip above 0: its group and its size.
    reduce_groups: PingPong<Vec<(wgpu::BindGroup, u32)>>,
    /// Per slot of the shadow map's pair: the pyramid.
    pyramid: PingPong<wgpu::Texture>,
    view: PingPong<wgpu::TextureView>,
    size: u32,
    layers: u32,
}

impl DepthBounds {
    /// The hierarchy of `shadow_map` (one per slot of its pair).
    pub fn new(device: &wgpu::Device, shadow_map: &PingPong<wgpu::Texture>) -> Self {
        let layers = shadow_map.slot(0).depth_or_array_layers();
        let size = (shadow_map.slot(0).width().next_power_of_two() / 2).max(1);
        let levels = size.ilog2() + 1;
        let pyramid = PingPong::like(shadow_map, |_| {
            targets::texture(
                device,
                "analytic::depth bounds",
                wgpu::Extent3d { width: size, height: size, depth_or_array_layers: layers },
                levels,
                wgpu::TextureFormat::Rg32Uint,
                wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING,
            )
        });
        let module = SHADER.module(device);
        let first = pipeline::compute(device, "depth bounds", &module, None, "first");
        let reduce = pipeline::compute(device, "depth bounds reduce", &module, None, "reduce");
        let first_layout = first.get_bind_group_layout(0);
        let first_group = PingPong::like(shadow_map, |k| {
            let depth = targets::array_view(shadow_map.slot(k), 0, None);
            let level0 = targets::array_view(pyramid.slot(k), 0, Some(1));
            pipeline::bind_views_at(
                device,
                "depth bounds",
                &first_layout,
                &[(SHADOW_DEPTH.0, &depth), (LEVEL0.0, &level0)],
            )
        });
        let reduce_layout = reduce.get_bind_group_layout(0);
        let reduce_groups = pyramid.map(|pyramid| {
            (1..levels)
                .map(|level| {
                    let finer = targets::array_view(pyramid, level - 1, Some(1));
                    let coarser = targets::array_view(pyramid, level, Some(1));
                    (
                        pipeline::bind_views_at(
                            device,
                            "depth bounds",
                            &reduce_layout,
                            &[(FINER.0, &finer), (COARSER.0, &coarser)],
                        ),
                        size >> level,
                    )
                })
                .collect()
        });
        let view = pyramid.map(|p| targets::array_view(p, 0, None));
        Self { first, first_group, reduce, reduce_groups, pyramid, view, size, layers }
    }

    /// The whole hierarchy of each slot (`texture_2d_array<u32>`, every mip).
    pub fn view(&self) -> &PingPong<wgpu::TextureView> {
        &self.view
    }

    /// The pyramid of each slot (this frame's and, with history, last frame's).
    pub fn pyramid(&self) -> &PingPong<wgpu::Texture> {
        &self.pyramid
    }

    /// Records the hierarchy of this frame's shadow map (slot `parity` of its pair).
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        parity: &super::frame::FrameResources,
        timer: &mut PassTimer,
    ) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("depth bounds"),
            timestamp_writes: timer.compute("depth bounds"),
        });
        pass.set_pipeline(&self.first);
        pass.set_bind_group(0, self.first_group.current(parity), &[]);
        pass.dispatch_workgroups(self.size.div_ceil(8), self.size.div_ceil(8), self.layers);
        pass.set_pipeline(&self.reduce);
        for (group, size) in self.reduce_groups.current(parity) {
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups(size.div_ceil(8), size.div_ceil(8), self.layers);
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn bindings_match_the_wgsl() {
        let bindings = [super::SHADOW_DEPTH, super::LEVEL0, super::FINER, super::COARSER];
        crate::gpu::pipeline::assert_bindings(&super::SHADER.source(), 0, &bindings);
    }
}
