//! The engine-facing path: frames recorded into the host's encoders by `Renderer::record`,
//! submitted without waiting in between, their statistics read back a frame or more late by
//! the non-blocking `Renderer::collect`, give the same bits as the waiting `render` path.

mod common;

use std::collections::BTreeSet;

use crepuscular::compare::compare_bits;
use crepuscular::renderer::{Method, RenderOptions, Renderer};
use crepuscular::scene::builtin::resolve_scene;
use crepuscular::{FrameStats, MaskKind, Reuse};

const SIZE: [u32; 2] = [128, 72];

/// A buffer that `encoder` fills with `texture` (Rgba32Float, rows padded to 256 bytes).
fn copy_out(device: &wgpu::Device, encoder: &mut wgpu::CommandEncoder, texture: &wgpu::Texture) -> wgpu::Buffer {
    let (w, h) = (texture.width(), texture.height());
    let padded = (w * 16).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("test copy"),
        size: padded as u64 * h as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(padded), rows_per_image: Some(h) },
        },
        wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
    );
    buffer
}

/// The rgb of a [`copy_out`] buffer of a `w`-wide texture (after the GPU finished).
fn rgb(device: &wgpu::Device, buffer: &wgpu::Buffer, w: u32) -> Vec<[f32; 3]> {
    buffer.slice(..).map_async(wgpu::MapMode::Read, |r| r.unwrap());
    device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    let data = buffer.slice(..).get_mapped_range();
    let padded = data.len() / (data.len() / ((w * 16).div_ceil(256) * 256) as usize);
    let mut out = Vec::new();
    for row in data.chunks_exact(padded) {
        let texels: &[[f32; 4]] = bytemuck::cast_slice(&row[..w as usize * 16]);
        out.extend(texels.iter().map(|p| [p[0], p[1], p[2]]));
    }
    out
}

#[test]
fn recorded_frames_submitted_without_waiting_equal_the_render_path_and_stats_arrive_late() {
    let ctx = common::gpu();
    let (device, queue) = (&ctx.device, &ctx.queue);
    for (method, mask) in
        [(Method::Adaptive, MaskKind::Exact), (Method::Adaptive, MaskKind::Thesis), (Method::Hybrid, MaskKind::Exact)]
    {
        let scene = resolve_scene("bunny").unwrap();
        // Reuse 3 with the thesis mask (it is not exact: the refresh is part of its result);
        // never with the exact one. The fallback off: the arms then differ between the paths
        // only where the schedule's measurements do, and every exact arm gives the same bits.
        let reuse = if mask == MaskKind::Thesis { Reuse::THESIS } else { Reuse::Never };
        // The default base (analytic) under the exact mask; the thesis mask needs hybrid's volumes.
        let base = if mask == MaskKind::Thesis { crepuscular::Base::Hybrid } else { crepuscular::DEFAULT_BASE };
        let options = RenderOptions { mask, reuse, base, fallback_coverage: 2.0, ..RenderOptions::new(SIZE, method) };
        let mut waited = Renderer::new(&ctx, &scene, options).unwrap();
        // Built as a host builds it: from its device and queue, no error scope of ours.
        let mut recorded = Renderer::from_device(device, queue, &scene, options).unwrap();
        let frames = 30..40;
        let mut tickets = Vec::new();
        let mut copies = Vec::new();
        let mut stats: Vec<FrameStats> = Vec::new();
        for k in frames.clone() {
            let mut encoder = device.create_command_encoder(&Default::default());
            let ticket = recorded.record(device, queue, &mut encoder, &scene, k).unwrap();
            copies.push(copy_out(device, &mut encoder, recorded.scatter_texture()));
            queue.submit([encoder.finish()]);
            // Non-blocking: whatever has arrived (often nothing yet).
            stats.extend(recorded.collect(device).unwrap());
            tickets.push(ticket);
        }
        let during = stats.len();
        stats.extend(recorded.collect_all(device).unwrap());
        ctx.take_uncaptured().unwrap();
        let w = recorded.scatter_size()[0];
        let mut differing = 0;
        for (k, copy) in frames.clone().zip(&copies) {
            let t = waited.render(&ctx, &scene, k).unwrap();
            let (a, b) = (rgb(device, copy, w), waited.read_scatter(&ctx).unwrap());
            let d = compare_bits(&a, &b).differing;
            eprintln!("{method:?} {mask:?} frame {k}: render path {:?}, {d} differing", t.arm);
            differing += d;
        }
        assert_eq!(differing, 0, "{method:?} {mask:?}: the recorded frames differ from the render path's");
        assert_eq!(
            recorded.read_radiance(&ctx).unwrap(),
            waited.read_radiance(&ctx).unwrap(),
            "{method:?} {mask:?}: last frame's radiance"
        );
        // Every frame that took a read-back slot got its statistics, once, oldest first.
        eprintln!("{method:?} {mask:?}: {during} of {} frames' statistics arrived before the final wait", stats.len());
        let expected: BTreeSet<u64> = tickets.iter().filter(|t| t.stats).map(|t| t.frame).collect();
        let got: Vec<u64> = stats.iter().map(|s| s.ticket.frame).collect();
        assert!(got.windows(2).all(|w| w[0] < w[1]), "{got:?}");
        assert_eq!(got.iter().copied().collect::<BTreeSet<_>>(), expected);
        assert!(!stats.is_empty());
        for s in &stats {
            assert_eq!(Some(&s.ticket), tickets.iter().find(|t| t.frame == s.ticket.frame));
            assert!((0.0..=1.0).contains(&s.coverage) && s.coverage <= s.tile_coverage, "{s:?}");
            if s.ticket.full {
                assert!(s.coverage == 1.0 && s.tiles.is_empty(), "{s:?}");
            } else {
                assert!(!s.tiles.is_empty() || s.coverage == 0.0, "{s:?}");
            }
            if ctx.has_timestamps {
                assert!(!s.passes_ms.is_empty());
            }
        }
        if method == Method::Adaptive {
            assert!(tickets.iter().skip(1).any(|t| !t.full), "no masked frame: the test would prove little");
        }
    }
}
