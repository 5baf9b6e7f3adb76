//! The changed decisions of the min/max depth hierarchy (ours; for the exact temporal mask over
//! the analytic method), profiler scope "hierarchy changes" (`hierarchy_changes.wgsl`): per cell
//! of [`super::depth_bounds`]'s pyramid, the depths whose comparison with the cell's nearest or
//! farthest depth gives another result than last frame, hulled with those of every ancestor.
//!
//! Why it is needed: the analytic walk reads the bounds of coarse cells that cover texels far
//! from the ray's footprint, and takes another descent when one of those changed (a different
//! sequence of steps, so possibly different bits). The changed-texel pyramid
//! ([`super::changed_texels`]) bounds what the cells at and below a given level can do; this
//! pyramid adds the cells above it, one read for all of them. The argument is in
//! docs/ALGORITHM.md (*The exact mask over analytic*).
//!
//! Built top-down, one dispatch per level, from this frame's and last frame's hierarchy (the
//! two slots of [`super::depth_bounds::DepthBounds::pyramid`]); same sizes as the hierarchy.

use super::frame::{FrameResources, PingPong};
use super::shader::Shader;
use crate::gpu::profiling::PassTimer;
use crate::gpu::{pipeline, targets};

/// Entries `top` and `descend` (no prelude: no frame uniform).
const SHADER: Shader = Shader {
    label: "hierarchy changes",
    prelude: &[],
    wgsl: include_str!("../shaders/hierarchy_changes.wgsl"),
    defines: &[],
};
/// The pass's shaders.
#[cfg(test)]
pub const SHADERS: &[Shader] = &[SHADER];

// Group 0: this frame's and last frame's bounds at one level, the level written, its parent.
const CURRENT: (u32, &str) = (0, "current");
const PREVIOUS: (u32, &str) = (1, "previous");
const CHANGES: (u32, &str) = (2, "changes");
const PARENT: (u32, &str) = (3, "parent");

/// The pyramid and the passes that build it.
pub struct HierarchyChanges {
    top: wgpu::ComputePipeline,
    descend: wgpu::ComputePipeline,
    /// Per slot of the hierarchy's pair (this frame's against the other), per level from the
    /// top down: its group and its size.
    groups: PingPong<Vec<(wgpu::BindGroup, u32)>>,
    view: wgpu::TextureView,
    layers: u32,
}

impl HierarchyChanges {
    /// The pyramid of the changes between the slots of `bounds` (a pair: the hierarchy with
    /// history).
    pub fn new(device: &wgpu::Device, bounds: &PingPong<wgpu::Texture>) -> Self {
        assert!(bounds.has_history(), "the hierarchy's changes need last frame's hierarchy");
        let (size, layers, levels) = {
            let t = bounds.slot(0);
            (t.width(), t.depth_or_array_layers(), t.mip_level_count())
        };
        let pyramid = targets::texture(
            device,
            "temporal::hierarchy changes",
            wgpu::Extent3d { width: size, height: size, depth_or_array_layers: layers },
            levels,
            wgpu::TextureFormat::Rg32Uint,
            wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING,
        );
        let module = SHADER.module(device);
        let top = pipeline::compute(device, "hierarchy changes top", &module, None, "top");
        let descend = pipeline::compute(device, "hierarchy changes", &module, None, "descend");
        let (top_layout, descend_layout) = (top.get_bind_group_layout(0), descend.get_bind_group_layout(0));
        let groups = PingPong::like(bounds, |k| {
            (0..levels)
                .rev()
                .map(|level| {
                    let current = targets::array_view(bounds.slot(k), level, Some(1));
                    let previous = targets::array_view(bounds.slot(k + 1), level, Some(1));
                    let changes = targets::array_view(&pyramid, level, Some(1));
                    let mut views = vec![(CURRENT.0, &current), (PREVIOUS.0, &previous), (CHANGES.0, &changes)];
                    let parent = (level + 1 < levels).then(|| targets::array_view(&pyramid, level + 1, Some(1)));
                    let layout = match &parent {
                        Some(p) => {
                            views.push((PARENT.0, p));
                            &descend_layout
                        }
                        None => &top_layout,
                    };
                    (pipeline::bind_views_at(device, "hierarchy changes", layout, &views), (size >> level).max(1))
                })
                .collect()
        });
        let view = targets::array_view(&pyramid, 0, None);
        Self { top, descend, groups, view, layers }
    }

    /// The whole pyramid (`texture_2d_array<u32>`, every level).
    pub fn view(&self) -> &wgpu::TextureView {
        &self.view
    }

    /// Records the pyramid of this frame's hierarchy against last frame's (both recorded
    /// before).
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameResources, timer: &mut PassTimer) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("hierarchy changes"),
            timestamp_writes: timer.compute("hierarchy changes"),
        });
        for (i, (group, size)) in self.groups.current(frame).iter().enumerate() {
            pass.set_pipeline(if i == 0 { &self.top } else { &self.descend });
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups(size.div_ceil(8), size.div_ceil(8), self.layers);
        }
    }

    /// [`Self::record`]'s pipelines, each dispatched over `idle` (no workgroups): see
    /// `TemporalMask::record_warm_up`.
    pub fn record_warm_up(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameResources, idle: &wgpu::Buffer) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("hierarchy changes warm-up"),
            timestamp_writes: None,
        });
        for (i, (group, _)) in self.groups.current(frame).iter().enumerate().take(2) {
            pass.set_pipeline(if i == 0 { &self.top } else { &self.descend });
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups_indirect(idle, 0);
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn bindings_match_the_wgsl() {
        let bindings = [super::CURRENT, super::PREVIOUS, super::CHANGES, super::PARENT];
        crate::gpu::pipeline::assert_bindings(&super::SHADER.source(), 0, &bindings);
    }
}
