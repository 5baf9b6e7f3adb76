//! The passes' textures, built from their few shapes instead of spelled out per pass: every
//! target is 2D (array), single-sampled, without view formats; what differs is its size, format
//! and what it is used as (the usage sets below).
//!
//! No paper: plumbing, after rend3's layout builders.

/// Usage of a render target that later passes sample and tests read back.
pub const RENDER: wgpu::TextureUsages = wgpu::TextureUsages::RENDER_ATTACHMENT
    .union(wgpu::TextureUsages::TEXTURE_BINDING)
    .union(wgpu::TextureUsages::COPY_SRC);

/// Usage of a compute pass's storage target that later passes sample and tests read back.
pub const STORAGE: wgpu::TextureUsages = wgpu::TextureUsages::STORAGE_BINDING
    .union(wgpu::TextureUsages::TEXTURE_BINDING)
    .union(wgpu::TextureUsages::COPY_SRC);

/// One layer of `size`.
pub fn extent(size: [u32; 2]) -> wgpu::Extent3d {
    wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 }
}

/// A 2D texture of `size` (its layers an array) with `mips` mip levels.
pub fn texture(
    device: &wgpu::Device,
    label: &str,
    size: wgpu::Extent3d,
    mips: u32,
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size,
        mip_level_count: mips,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

/// A render target of `size` ([`RENDER`]).
pub fn render_target(device: &wgpu::Device, label: &str, size: [u32; 2], format: wgpu::TextureFormat) -> wgpu::Texture {
    texture(device, label, extent(size), 1, format, RENDER)
}

/// A storage target of `size` ([`STORAGE`]).
pub fn storage_texture(
    device: &wgpu::Device,
    label: &str,
    size: [u32; 2],
    format: wgpu::TextureFormat,
) -> wgpu::Texture {
    texture(device, label, extent(size), 1, format, STORAGE)
}

/// A depth or stencil attachment of `size`, used by render passes alone.
pub fn depth_target(device: &wgpu::Device, label: &str, size: [u32; 2], format: wgpu::TextureFormat) -> wgpu::Texture {
    texture(device, label, extent(size), 1, format, wgpu::TextureUsages::RENDER_ATTACHMENT)
}

/// Begins a render pass drawing into `colors` and `depth_stencil`, timed by `timestamps`.
pub fn render_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    label: &str,
    colors: &[Option<wgpu::RenderPassColorAttachment<'_>>],
    depth_stencil: Option<wgpu::RenderPassDepthStencilAttachment<'_>>,
    timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: colors,
        depth_stencil_attachment: depth_stencil,
        timestamp_writes: timestamps,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// A colour attachment of `view`, cleared or loaded by `load`, stored.
pub fn color(view: &wgpu::TextureView, load: wgpu::LoadOp<wgpu::Color>) -> Option<wgpu::RenderPassColorAttachment<'_>> {
    let ops = wgpu::Operations { load, store: wgpu::StoreOp::Store };
    Some(wgpu::RenderPassColorAttachment { view, depth_slice: None, resolve_target: None, ops })
}

/// A depth attachment of `view` (no stencil), cleared or loaded by `load`, stored.
pub fn depth(view: &wgpu::TextureView, load: wgpu::LoadOp<f32>) -> Option<wgpu::RenderPassDepthStencilAttachment<'_>> {
    let depth_ops = Some(wgpu::Operations { load, store: wgpu::StoreOp::Store });
    Some(wgpu::RenderPassDepthStencilAttachment { view, depth_ops, stencil_ops: None })
}

/// A stencil attachment of `view` (no depth), cleared or loaded by `load`, stored.
pub fn stencil(
    view: &wgpu::TextureView,
    load: wgpu::LoadOp<u32>,
) -> Option<wgpu::RenderPassDepthStencilAttachment<'_>> {
    let stencil_ops = Some(wgpu::Operations { load, store: wgpu::StoreOp::Store });
    Some(wgpu::RenderPassDepthStencilAttachment { view, depth_ops: None, stencil_ops })
}

/// A 2D-array view of `texture`'s mip levels from `base` on (`count` of them, or all).
pub fn array_view(texture: &wgpu::Texture, base: u32, count: Option<u32>) -> wgpu::TextureView {
    texture.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::D2Array),
        base_mip_level: base,
        mip_level_count: count,
        ..Default::default()
    })
}
