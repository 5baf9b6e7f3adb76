//! Reading a camera's in-scattering back to the CPU, for tests and tools: it waits for the GPU,
//! so never call it in a frame you care about.

use bevy::ecs::prelude::*;
use bevy::render::renderer::{RenderDevice, RenderQueue};

use crate::CrepuscularViews;

/// The last frame's `Lsctr` of `camera` (its main-world entity): RGBA `f32` per pixel, row by
/// row, at the scattering grid's size `[width, height]`. `None` when the camera has no
/// crepuscular state or has drawn no frame yet. Call it on the render world
/// (`app.sub_app(RenderApp).world()`) after `app.update()`, with pipelined rendering off.
pub fn read_lsctr(render_world: &World, camera: Entity) -> Option<(Vec<[f32; 4]>, [u32; 2])> {
    let texture = render_world.resource::<CrepuscularViews>().volumetrics(camera)?.lsctr_texture()?;
    let device = render_world.resource::<RenderDevice>().wgpu_device();
    let queue: &wgpu::Queue = &render_world.resource::<RenderQueue>().0;
    read_rgba32f(device, queue, texture)
}

/// A 2D `Rgba32Float` texture with `COPY_SRC` (mip 0, layer 0) as RGBA `f32` texels row by row,
/// and its size; waits for the GPU. `None` if the device was lost.
pub fn read_rgba32f(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
) -> Option<(Vec<[f32; 4]>, [u32; 2])> {
    let (width, height) = (texture.width(), texture.height());
    // Rows padded to wgpu's copy alignment (256 bytes); 16 bytes a texel.
    let row = (width * 16).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("bevy_crepuscular lsctr read-back"),
        size: row as u64 * height as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: Some(height) },
        },
        texture.size(),
    );
    queue.submit([encoder.finish()]);
    let slice = buffer.slice(..);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    device.poll(wgpu::PollType::wait_indefinitely()).ok()?;
    let data = slice.get_mapped_range();
    let mut out = Vec::with_capacity((width * height) as usize);
    for y in 0..height as usize {
        let start = y * row as usize;
        out.extend_from_slice(bytemuck::cast_slice::<u8, [f32; 4]>(&data[start..start + width as usize * 16]));
    }
    drop(data);
    buffer.unmap();
    Some((out, [width, height]))
}
