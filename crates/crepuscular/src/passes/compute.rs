//! Recording the full-screen compute passes: one invocation per pixel in 8×8 workgroups, or one
//! workgroup per listed 8×8 tile of the temporal mask's tile list (indirect dispatch).
//!
//! No paper: the dispatch plumbing of the thesis's per-pixel passes (its tiles are ours).

use super::frame::PingPong;
use crate::gpu::pipeline::{self, Slot};
use crate::gpu::profiling::PassTimer;

/// Layout of a tiled pass's group 2: the tile list (`array<u32>`, three words per tile: x | y << 16
/// and the tile's 64-bit pixel mask), read-only.
pub fn tiles_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    pipeline::layout(device, "tile list layout", wgpu::ShaderStages::COMPUTE, &[Slot::Buffer { read_only: true }])
}

/// The tile list a tiled pass runs over: its bind group (group 2) and its indirect dispatch.
pub struct TileList<'a> {
    /// Group 2 of the tiled pipeline.
    pub group: &'a wgpu::BindGroup,
    /// `DispatchIndirectArgs` (tile count, 1, 1).
    pub dispatch: &'a wgpu::Buffer,
}

/// What a compute pass is dispatched over.
pub enum Over<'a> {
    /// Every pixel of an image of this size.
    Pixels([u32; 2]),
    /// The listed tiles (the pipeline's group 2).
    Tiles(&'a TileList<'a>),
}

/// Records one compute pass of `pipeline` with groups 0 and 1 (and the tile list's, group 2)
/// over `over`, timed under `label`.
pub fn dispatch(
    encoder: &mut wgpu::CommandEncoder,
    label: &'static str,
    pipeline: &wgpu::ComputePipeline,
    groups: [&wgpu::BindGroup; 2],
    over: Over<'_>,
    timer: &mut PassTimer,
) {
    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
        label: Some(label),
        timestamp_writes: timer.compute(label),
    });
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, groups[0], &[]);
    pass.set_bind_group(1, groups[1], &[]);
    match over {
        Over::Pixels(size) => pass.dispatch_workgroups(size[0].div_ceil(8), size[1].div_ceil(8), 1),
        Over::Tiles(tiles) => {
            pass.set_bind_group(2, tiles.group, &[]);
            pass.dispatch_workgroups_indirect(tiles.dispatch, 0);
        }
    }
}

/// Group 1 of a full-screen compute pass, one per slot `k` of `like`: the sampled `inputs(k)`,
/// then `outputs` written as storage textures of their formats, in binding order; labelled
/// `"{label} layout"` (one layout for all) and `label`.
pub fn texture_groups<'v, T>(
    device: &wgpu::Device,
    label: &str,
    like: &PingPong<T>,
    inputs: impl Fn(usize) -> Vec<&'v wgpu::TextureView>,
    outputs: &[(&'v wgpu::TextureView, wgpu::TextureFormat)],
) -> (wgpu::BindGroupLayout, PingPong<wgpu::BindGroup>) {
    let slots: Vec<Slot> =
        inputs(0).iter().map(|_| Slot::Texture).chain(outputs.iter().map(|(_, f)| Slot::Storage(*f))).collect();
    let layout = pipeline::layout(device, &format!("{label} layout"), wgpu::ShaderStages::COMPUTE, &slots);
    let groups = PingPong::like(like, |k| {
        let views: Vec<&wgpu::TextureView> = inputs(k).into_iter().chain(outputs.iter().map(|(v, _)| *v)).collect();
        pipeline::bind_views(device, label, &layout, &views)
    });
    (layout, groups)
}
