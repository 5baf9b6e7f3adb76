//! Copying GPU results back to the CPU: [`map_read`], the one map-and-wait every blocking
//! read-back goes through (whole textures here, with the 256-byte row alignment wgpu
//! requires), and [`map_on_submit`], the mapping without a wait that the per-frame statistics
//! use (timestamps, the temporal mask's tile list: see `Renderer::collect`), made only once the
//! frame's command buffer has run ([`on_work_done`] for a frame with nothing to map).
//!
//! No paper: wgpu's `map_async` read-back, as in gfx-rs/wgpu `tests/src/image.rs`.

use crate::error::{Error, Result};
use crate::gpu::GpuContext;

/// Maps `slice` (of a `MAP_READ` buffer whose copies were submitted) for reading, waits for the
/// device, and returns what `read` makes of its bytes; the buffer is unmapped again. `what`
/// names the data in errors.
pub fn map_read<T>(
    ctx: &GpuContext,
    slice: wgpu::BufferSlice<'_>,
    what: &str,
    read: impl FnOnce(&[u8]) -> T,
) -> Result<T> {
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    ctx.wait_idle()?;
    rx.recv()
        .map_err(|e| Error::Device(format!("reading {what}: {e}")))?
        .map_err(|e| Error::Device(format!("mapping {what}: {e}")))?;
    let out = read(&slice.get_mapped_range());
    slice.buffer().unmap();
    Ok(out)
}

/// Reads a whole 2D `Rgba32Float` texture (layer 0, mip 0) as RGBA `f32`, row-major, no padding.
pub fn read_rgba32f(ctx: &GpuContext, texture: &wgpu::Texture) -> Result<Vec<[f32; 4]>> {
    let bytes = read_texture(ctx, texture, 16)?;
    Ok(bytemuck::cast_slice::<u8, [f32; 4]>(&bytes).to_vec())
}

/// Reads a whole 2D `Rgba8Unorm` texture as RGBA bytes.
pub fn read_rgba8(ctx: &GpuContext, texture: &wgpu::Texture) -> Result<Vec<[u8; 4]>> {
    let bytes = read_texture(ctx, texture, 4)?;
    Ok(bytemuck::cast_slice::<u8, [u8; 4]>(&bytes).to_vec())
}

/// Reads layer 0, mip 0 of `texture` whose texels are `texel_bytes` wide; returns tightly packed rows.
pub fn read_texture(ctx: &GpuContext, texture: &wgpu::Texture, texel_bytes: u32) -> Result<Vec<u8>> {
    read_texture_layer(ctx, texture, 0, texel_bytes)
}

/// Reads layer `layer`, mip 0 of `texture` whose texels are `texel_bytes` wide; returns tightly
/// packed rows.
pub fn read_texture_layer(ctx: &GpuContext, texture: &wgpu::Texture, layer: u32, texel_bytes: u32) -> Result<Vec<u8>> {
    let (w, h) = (texture.width(), texture.height());
    let row = w * texel_bytes;
    let padded = row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: padded as u64 * h as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("readback") });
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo { origin: wgpu::Origin3d { x: 0, y: 0, z: layer }, ..texture.as_image_copy() },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(padded), rows_per_image: Some(h) },
        },
        wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
    );
    ctx.queue.submit([encoder.finish()]);
    map_read(ctx, buffer.slice(..), "the read-back buffer", |data| {
        let mut out = Vec::with_capacity((row * h) as usize);
        for y in 0..h as usize {
            let start = y * padded as usize;
            out.extend_from_slice(&data[start..start + row as usize]);
        }
        out
    })
}

/// A mapping for reading started by [`map_on_submit`] or [`start_map`] (or [`on_work_done`]'s
/// signal), finished by the device's polls (which the
/// caller makes, blocking or not): [`PendingMap::result`] tells whether it is done.
pub struct PendingMap {
    done: std::sync::Arc<std::sync::Mutex<Option<std::result::Result<(), wgpu::BufferAsyncError>>>>,
}

impl PendingMap {
    /// `None` while the mapping is pending, then its outcome.
    pub fn result(&self) -> Option<std::result::Result<(), wgpu::BufferAsyncError>> {
        self.done.lock().unwrap_or_else(|p| p.into_inner()).clone()
    }
}

/// Maps `buffer`'s first `n` bytes (`MAP_READ`) for reading once the command buffer recorded by
/// `encoder` has finished on the GPU: never if it is dropped unsubmitted.
pub fn map_on_submit(encoder: &wgpu::CommandEncoder, buffer: &wgpu::Buffer, n: u64) -> PendingMap {
    let done = std::sync::Arc::new(std::sync::Mutex::new(None));
    let sink = done.clone();
    encoder.map_buffer_on_submit(buffer, wgpu::MapMode::Read, ..n, move |r| {
        *sink.lock().unwrap_or_else(|p| p.into_inner()) = Some(r);
    });
    PendingMap { done }
}

/// Done once the command buffer recorded by `encoder` has finished on the GPU (never if it is
/// dropped unsubmitted).
pub fn on_work_done(encoder: &wgpu::CommandEncoder) -> PendingMap {
    let done = std::sync::Arc::new(std::sync::Mutex::new(None));
    let sink = done.clone();
    encoder.on_submitted_work_done(move || {
        *sink.lock().unwrap_or_else(|p| p.into_inner()) = Some(Ok(()));
    });
    PendingMap { done }
}

/// Starts mapping `slice` (of a `MAP_READ` buffer whose copies were submitted) for reading,
/// without waiting.
pub fn start_map(slice: wgpu::BufferSlice<'_>) -> PendingMap {
    let done = std::sync::Arc::new(std::sync::Mutex::new(None));
    let sink = done.clone();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        *sink.lock().unwrap_or_else(|p| p.into_inner()) = Some(r);
    });
    PendingMap { done }
}
