//! Helpers shared by the full-screen compute passes: storage-texture creation, bind-group
//! layouts from a list of binding kinds, dispatch sizes.

use crate::gpu::profiling::PassTimer;

/// What a binding of a compute pass's group 1 is.
#[derive(Clone, Copy)]
pub enum Slot {
    /// A sampled (`textureLoad`) unfilterable float texture.
    Texture,
    /// A write-only storage texture of this format.
    Storage(wgpu::TextureFormat),
}

/// A 2D texture usable as a storage target, a sampled input and a copy source.
pub fn storage_texture(
    device: &wgpu::Device,
    label: &str,
    size: [u32; 2],
    format: wgpu::TextureFormat,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::STORAGE_BINDING
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    })
}

/// A bind-group layout with bindings `0..slots.len()` of the given kinds, compute-visible.
pub fn layout(device: &wgpu::Device, label: &str, slots: &[Slot]) -> wgpu::BindGroupLayout {
    let entries: Vec<_> = slots
        .iter()
        .enumerate()
        .map(|(i, s)| wgpu::BindGroupLayoutEntry {
            binding: i as u32,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: match s {
                Slot::Texture => wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                Slot::Storage(format) => wgpu::BindingType::StorageTexture {
                    access: wgpu::StorageTextureAccess::WriteOnly,
                    format: *format,
                    view_dimension: wgpu::TextureViewDimension::D2,
                },
            },
            count: None,
        })
        .collect();
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries: &entries })
}

/// A bind group of texture views in binding order.
pub fn bind_views(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    views: &[&wgpu::TextureView],
) -> wgpu::BindGroup {
    let entries: Vec<_> = views
        .iter()
        .enumerate()
        .map(|(i, v)| wgpu::BindGroupEntry { binding: i as u32, resource: wgpu::BindingResource::TextureView(v) })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(label), layout, entries: &entries })
}

/// A compute pipeline with group 0 = frame, group 1 = `group1`, entry point `main`.
pub fn pipeline(
    device: &wgpu::Device,
    label: &str,
    source: &str,
    frame: &wgpu::BindGroupLayout,
    group1: &wgpu::BindGroupLayout,
) -> wgpu::ComputePipeline {
    pipeline_with(device, label, source, &[frame, group1])
}

/// A compute pipeline with the given bind-group layouts (group 0 first), entry point `main`.
pub fn pipeline_with(
    device: &wgpu::Device,
    label: &str,
    source: &str,
    groups: &[&wgpu::BindGroupLayout],
) -> wgpu::ComputePipeline {
    pipeline_entry(device, label, source, groups, "main")
}

/// A compute pipeline with the given bind-group layouts (group 0 first) and entry point.
pub fn pipeline_entry(
    device: &wgpu::Device,
    label: &str,
    source: &str,
    groups: &[&wgpu::BindGroupLayout],
    entry: &str,
) -> wgpu::ComputePipeline {
    let module = super::shader_module(device, label, source);
    let groups: Vec<Option<&wgpu::BindGroupLayout>> = groups.iter().map(|g| Some(*g)).collect();
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &groups,
        immediate_size: 0,
    });
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: Some(&layout),
        module: &module,
        entry_point: Some(entry),
        compilation_options: Default::default(),
        cache: None,
    })
}

/// Records one dispatch of 8×8 workgroups covering `size`.
pub fn dispatch(
    encoder: &mut wgpu::CommandEncoder,
    label: &'static str,
    pipeline: &wgpu::ComputePipeline,
    groups: [&wgpu::BindGroup; 2],
    size: [u32; 2],
    timer: &mut PassTimer,
) {
    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
        label: Some(label),
        timestamp_writes: timer.compute(label),
    });
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, groups[0], &[]);
    pass.set_bind_group(1, groups[1], &[]);
    pass.dispatch_workgroups(size[0].div_ceil(8), size[1].div_ceil(8), 1);
}

/// Layout of a tiled pass's group 2: the tile list (`array<u32>`, three words per tile: x | y << 16
/// and the tile's 64-bit pixel mask), read-only.
pub fn tiles_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("tile list layout"),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only: true },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }],
    })
}

/// The tile list a tiled pass runs over: its bind group (group 2) and its indirect dispatch.
pub struct TileList<'a> {
    /// Group 2 of the tiled pipeline.
    pub group: &'a wgpu::BindGroup,
    /// `DispatchIndirectArgs` (tile count, 1, 1).
    pub dispatch: &'a wgpu::Buffer,
}

/// Records one indirect dispatch of a tiled pipeline over `tiles`.
pub fn dispatch_tiles(
    encoder: &mut wgpu::CommandEncoder,
    label: &'static str,
    pipeline: &wgpu::ComputePipeline,
    groups: [&wgpu::BindGroup; 2],
    tiles: &TileList<'_>,
    timer: &mut PassTimer,
) {
    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
        label: Some(label),
        timestamp_writes: timer.compute(label),
    });
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, groups[0], &[]);
    pass.set_bind_group(1, groups[1], &[]);
    pass.set_bind_group(2, tiles.group, &[]);
    pass.dispatch_workgroups_indirect(tiles.dispatch, 0);
}
