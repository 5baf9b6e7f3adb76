//! Shared by the integration tests that drive the embed example's host
//! (`examples/embed/host.rs`, its own device-side passes and HDR target) through the handle API:
//! one frame read back, a refusal checked by its words, and two hosts' frames compared.

#![allow(dead_code)]

#[path = "../../examples/embed/host.rs"]
pub mod host;

use crepuscular::compare::compare_bits;
use crepuscular::{FrameTicket, GpuContext, Result};
use host::{copy_out, read_copy, Host};

/// Frame `k` of `host` (HDR target `Rgba32Float`), submitted and waited for: its `Lsctr`, its
/// composite's bytes and its ticket.
pub fn frame(ctx: &GpuContext, host: &mut Host, k: u32) -> (Vec<[f32; 3]>, Vec<u8>, FrameTicket) {
    let device = &ctx.device;
    let mut encoder = device.create_command_encoder(&Default::default());
    let ticket = host.frame(&mut encoder, k).unwrap();
    let (lsctr, lp) = copy_out(device, &mut encoder, host.volumetrics.lsctr_texture().unwrap(), 16);
    let (out, op) = copy_out(device, &mut encoder, &host.hdr, 16);
    ctx.queue.submit([encoder.finish()]);
    let [w, _] = host.size();
    let rgba: Vec<[f32; 4]> = bytemuck::cast_slice(&read_copy(device, &lsctr, lp, w * 16)).to_vec();
    (rgba.iter().map(|p| [p[0], p[1], p[2]]).collect(), read_copy(device, &out, op, w * 16), ticket)
}

/// `result` is a refusal whose message names every one of `needles` (the field, the range).
pub fn refused<T: std::fmt::Debug>(what: &str, result: Result<T>, needles: &[&str]) {
    let message = match result {
        Ok(v) => panic!("{what}: accepted ({v:?}), should be refused"),
        Err(e) => e.to_string(),
    };
    for needle in needles {
        assert!(message.contains(needle), "{what}: the error «{message}» does not say «{needle}»");
    }
}

/// Frames `from..from + 2` of `a` (which made refused calls) and of its twin `b` (which did
/// not): the same `Lsctr` bits, the same composite when `composite`, and the same reuse of the
/// history when `arms`.
pub fn same_frames(ctx: &GpuContext, a: &mut Host, b: &mut Host, from: u32, composite: bool, arms: bool) {
    for k in from..from + 2 {
        let (lsctr_a, out_a, ticket_a) = frame(ctx, a, k);
        let (lsctr_b, out_b, ticket_b) = frame(ctx, b, k);
        assert!(lsctr_b.iter().flatten().any(|&v| v > 0.0), "frame {k}: no in-scattering at all");
        assert_eq!(compare_bits(&lsctr_a, &lsctr_b).differing, 0, "frame {k}: Lsctr differs from the twin's");
        if composite {
            assert_eq!(out_a, out_b, "frame {k}: the composite differs");
        }
        if arms {
            assert_eq!((ticket_a.full, ticket_a.arm), (ticket_b.full, ticket_b.arm), "frame {k}");
        }
    }
    a.volumetrics.collect_all().unwrap();
    b.volumetrics.collect_all().unwrap();
    ctx.take_uncaptured().unwrap();
}
