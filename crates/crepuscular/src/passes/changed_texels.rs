//! The changed-texel pyramid of the exact temporal mask (ours, beyond the thesis; docs/ALGORITHM.md, "Temporal reuse"),
//! profiler scope "changed texels" (`shadow_diff.wgsl`): level 0 holds, for each shadow-map
//! texel whose depth differs (bit-wise) from last frame's, the nearer and the farther of its two
//! depths (an empty interval where unchanged); each further level the minimum and maximum of the
//! 2×2 texels below, so the mask tests a ray's light-space footprint at a cost that does not
//! grow with triangle count.
//!
//! Level 0 is the shadow map's size rounded up to a power of two, so that every level is exactly
//! half the one below: texel `i` of a level covers texels `2i` and `2i + 1` of the level below at
//! every size. With mip sizes rounded down (`size >> level`), an odd level's last row and column
//! never reached the level above, and a lookup there read past the level's edge (an empty
//! interval): changed texels went unseen (issue 9). Texels past the shadow map's edge hold the
//! empty interval.

use super::frame::{FrameResources, PingPong};
use super::shader::Shader;
use crate::gpu::profiling::PassTimer;
use crate::gpu::{pipeline, targets};

/// Entries `diff` and `reduce` (no prelude: no frame uniform).
const SHADER: Shader =
    Shader { label: "shadow diff", prelude: &[], wgsl: include_str!("../shaders/shadow_diff.wgsl"), defines: &[] };
/// The pass's shaders.
#[cfg(test)]
pub const SHADERS: &[Shader] = &[SHADER];

// Group 0 of `diff`: this frame's and last frame's shadow map, level 0 (written).
const CURRENT: (u32, &str) = (0, "current");
const PREVIOUS: (u32, &str) = (1, "previous");
const LEVEL0: (u32, &str) = (2, "level0");
// Group 0 of `reduce`: a level (read) and the next coarser one (written).
const FINER: (u32, &str) = (3, "finer");
const COARSER: (u32, &str) = (4, "coarser");

/// The pyramid and the passes that build it.
pub struct ChangedTexels {
    diff: wgpu::ComputePipeline,
    /// Per slot of the shadow map's pair: this frame's against last frame's.
    diff_group: PingPong<wgpu::BindGroup>,
    reduce: wgpu::ComputePipeline,
    /// Per level above 0: its group and its size.
    reduce_groups: Vec<(wgpu::BindGroup, u32)>,
    view: wgpu::TextureView,
    size: u32,
    layers: u32,
}

impl ChangedTexels {
    /// The pyramid of the changes between the slots of `shadow_map`.
    pub fn new(device: &wgpu::Device, shadow_map: &PingPong<wgpu::Texture>) -> Self {
        let layers = shadow_map.slot(0).depth_or_array_layers();
        let size = shadow_map.slot(0).width().next_power_of_two();
        let levels = size.ilog2() + 1;
        let pyramid = targets::texture(
            device,
            "temporal::changed texels",
            wgpu::Extent3d { width: size, height: size, depth_or_array_layers: layers },
            levels,
            wgpu::TextureFormat::Rg32Uint,
            wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING,
        );
        let module = SHADER.module(device);
        let diff = pipeline::compute(device, "shadow diff", &module, None, "diff");
        let reduce = pipeline::compute(device, "shadow diff reduce", &module, None, "reduce");
        let level0 = targets::array_view(&pyramid, 0, Some(1));
        let diff_layout = diff.get_bind_group_layout(0);
        let diff_group = PingPong::like(shadow_map, |k| {
            let (current, previous) = (
                targets::array_view(shadow_map.slot(k), 0, None),
                targets::array_view(shadow_map.slot(k + 1), 0, None),
            );
            pipeline::bind_views_at(
                device,
                "shadow diff",
                &diff_layout,
                &[(CURRENT.0, &current), (PREVIOUS.0, &previous), (LEVEL0.0, &level0)],
            )
        });
        let reduce_layout = reduce.get_bind_group_layout(0);
        let reduce_groups = (1..levels)
            .map(|level| {
                let finer = targets::array_view(&pyramid, level - 1, Some(1));
                let coarser = targets::array_view(&pyramid, level, Some(1));
                let views = [(FINER.0, &finer), (COARSER.0, &coarser)];
                (pipeline::bind_views_at(device, "shadow diff reduce", &reduce_layout, &views), size >> level)
            })
            .collect();
        let view = targets::array_view(&pyramid, 0, None);
        Self { diff, diff_group, reduce, reduce_groups, view, size, layers }
    }

    /// The whole pyramid (`texture_2d_array<u32>`, every level).
    pub fn view(&self) -> &wgpu::TextureView {
        &self.view
    }

    /// Records the pyramid of this frame's shadow map against last frame's.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameResources, timer: &mut PassTimer) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("changed texels"),
            timestamp_writes: timer.compute("changed texels"),
        });
        pass.set_pipeline(&self.diff);
        pass.set_bind_group(0, self.diff_group.current(frame), &[]);
        pass.dispatch_workgroups(self.size.div_ceil(8), self.size.div_ceil(8), self.layers);
        pass.set_pipeline(&self.reduce);
        for (group, size) in &self.reduce_groups {
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups(size.div_ceil(8), size.div_ceil(8), self.layers);
        }
    }

    /// [`Self::record`]'s pipelines, each dispatched over `idle` (no workgroups): see
    /// `TemporalMask::record_warm_up`.
    pub fn record_warm_up(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameResources, idle: &wgpu::Buffer) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("changed texels warm-up"),
            timestamp_writes: None,
        });
        pass.set_pipeline(&self.diff);
        pass.set_bind_group(0, self.diff_group.current(frame), &[]);
        pass.dispatch_workgroups_indirect(idle, 0);
        if let Some((group, _)) = self.reduce_groups.first() {
            pass.set_pipeline(&self.reduce);
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups_indirect(idle, 0);
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn bindings_match_the_wgsl() {
        let bindings = [super::CURRENT, super::PREVIOUS, super::LEVEL0, super::FINER, super::COARSER];
        crate::gpu::pipeline::assert_bindings(&super::SHADER.source(), 0, &bindings);
    }
}
