//! Soak test (issue 9): thousands of frames of `adaptive`, exact mask, reuse `inf`, fallback off
//! (every frame after the first is a masked frame), each checked bit for bit against the full
//! recompute of the same frame, while the process's resident memory and wgpu's live GPU objects
//! are sampled. Reuse must stay exact and memory flat: a leak of one buffer a frame, or history
//! drifting from the truth, shows up here long before a user notices.
//!
//! `cargo run --release --example soak -- [--frames N] [--size WxH] [--scene NAME] [--every K]`
//! (defaults: 10000 frames, 64×36, the soak scene below, sampled every 500 frames; `--scene`
//! takes a built-in scene name or a scene file, e.g. `buddha`, whose model spins forever). Prints a table and exits non-zero on any differing pixel or on growth beyond the
//! bounds stated at the end of `main`.

use crepuscular::gpu::context::ContextOptions;
use crepuscular::gpu::GpuContext;
use crepuscular::passes::temporal_mask::MaskKind;
use crepuscular::renderer::{Method, RenderOptions, Renderer};
use crepuscular::scene::builtin::resolve_scene;
use crepuscular::scene::file::parse_scene;

/// A room lit by a spot light through a pillar, a torus knot spinning about a tilted axis and a
/// ball orbiting through the cone forever (periodic motions: every frame of any run moves
/// something, in and out of shadow), small enough that 10,000 checked frames take minutes on
/// lavapipe.
const SOAK_SCENE: &str = r#"
name = "soak"
[camera]
position = [0.0, 1.8, 5.0]
target = [0.0, 1.4, 0.0]
fov_y_deg = 60.0
size = [64, 36]
[light]
kind = "spot"
position = [-4.5, 2.5, -1.0]
target = [1.0, 1.2, -0.5]
cutoff_deg = 35.0
intensity = [60.0, 60.0, 60.0]
shadow_map_size = 256
[medium]
sigma_a = [0.02, 0.02, 0.02]
sigma_s = [0.2, 0.2, 0.2]
[timeline]
fps = 30
frames = 10000
[render]
march_step = 0.1
[[object]]
name = "room"
mesh = { builtin = "box", size = [10.0, 5.0, 12.0] }
transform = { translate = [0.0, 2.5, 0.0] }
casts_shadows = false
[[object]]
name = "pillar"
mesh = { builtin = "box", size = [0.3, 5.0, 0.3] }
transform = { translate = [-2.5, 2.5, -1.0] }
[[object]]
name = "knot"
mesh = { builtin = "torus-knot", radius = 0.8, tube_radius = 0.2, segments = 96, sides = 8 }
transform = { translate = [-0.5, 1.5, -0.5] }
motion = { spin = { axis = [0.3, 1.0, 0.2], deg_per_s = 90.0, pivot = [-0.5, 1.5, -0.5] } }
[[object]]
name = "ball"
mesh = { builtin = "sphere", radius = 0.3, segments = 16, rings = 8 }
transform = { translate = [-3.0, 1.2, -0.5] }
motion = { orbit = { axis = [0.0, 1.0, 0.0], deg_per_s = 50.0, center = [-2.0, 1.2, -0.5] } }
"#;

/// Resident set size of this process (KiB), from /proc/self/status.
fn rss_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmRSS:"))
                .and_then(|l| l.split_whitespace().nth(1).and_then(|v| v.parse().ok()))
        })
        .unwrap_or(0)
}

struct Sample {
    frame: u32,
    rss_kib: u64,
    buffers: isize,
    bind_groups: isize,
    buffer_bytes: isize,
    texture_bytes: isize,
}

fn sample(ctx: &GpuContext, frame: u32) -> Sample {
    let c = ctx.device.get_internal_counters();
    Sample {
        frame,
        rss_kib: rss_kib(),
        buffers: c.hal.buffers.read(),
        bind_groups: c.hal.bind_groups.read(),
        // wgpu-hal 30's Vulkan backend counts texture memory but not texture objects.
        buffer_bytes: c.hal.buffer_memory.read(),
        texture_bytes: c.hal.texture_memory.read(),
    }
}

fn main() -> anyhow::Result<()> {
    let mut frames = 10_000u32;
    let mut size = [64u32, 36];
    let mut scene_name = String::from("soak");
    let mut every = 500u32;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or_else(|| anyhow::anyhow!("{a} needs a value"));
        match a.as_str() {
            "--frames" => frames = value()?.parse()?,
            "--every" => every = value()?.parse::<u32>()?.max(1),
            "--scene" => scene_name = value()?,
            "--size" => {
                let v = value()?;
                let (w, h) = v.split_once('x').ok_or_else(|| anyhow::anyhow!("--size WxH"))?;
                size = [w.parse()?, h.parse()?];
            }
            other => anyhow::bail!("unknown argument {other}"),
        }
    }
    let ctx = GpuContext::new(ContextOptions { validation: false })?;
    let scene = if scene_name == "soak" {
        parse_scene(SOAK_SCENE, std::path::Path::new("soak.toml"))?
    } else {
        resolve_scene(&scene_name)?
    };
    let options = RenderOptions {
        mask: MaskKind::Exact,
        reuse: None,
        fallback_coverage: 2.0,
        ..RenderOptions::new(size, Method::Adaptive)
    };
    let mut adaptive = Renderer::new(&ctx, &scene, options)?;
    let mut full = Renderer::new(&ctx, &scene, RenderOptions { reuse: Some(1), ..options })?;
    println!(
        "soak: {scene_name}, {}x{}, {frames} frames, adaptive exact reuse inf fallback off, on {}",
        size[0], size[1], ctx.adapter.name
    );
    println!(
        "{:>7} {:>10} {:>8} {:>9} {:>11} {:>12} {:>10} {:>9}",
        "frame", "rss_kib", "buffers", "textures", "bind_groups", "gpu_bytes", "differing", "coverage"
    );
    let started = std::time::Instant::now();
    let (mut differing, mut masked, mut coverage_sum) = (0usize, 0u32, 0.0);
    let mut samples = Vec::new();
    let mut window_coverage = (0.0, 0u32);
    for k in 0..frames {
        let t = adaptive.render(&ctx, &scene, k)?;
        full.render(&ctx, &scene, k)?;
        if !t.full {
            masked += 1;
            coverage_sum += t.coverage;
            window_coverage.0 += t.coverage;
            window_coverage.1 += 1;
        }
        let (a, b) = (adaptive.read_scatter(&ctx)?, full.read_scatter(&ctx)?);
        differing += a.iter().zip(&b).filter(|(x, y)| x.map(f32::to_bits) != y.map(f32::to_bits)).count();
        if k % every == 0 || k + 1 == frames {
            let s = sample(&ctx, k);
            println!(
                "{:>7} {:>10} {:>8} {:>11} {:>12} {:>13} {:>10} {:>8.1}%",
                s.frame,
                s.rss_kib,
                s.buffers,
                s.bind_groups,
                s.buffer_bytes,
                s.texture_bytes,
                differing,
                100.0 * window_coverage.0 / window_coverage.1.max(1) as f64
            );
            window_coverage = (0.0, 0);
            samples.push(s);
        }
    }
    let seconds = started.elapsed().as_secs_f64();
    println!(
        "{frames} frames in {seconds:.0} s; {masked} masked frames, mean coverage {:.1} %, differing pixels {differing}",
        100.0 * coverage_sum / masked.max(1) as f64
    );
    // Flatness is judged from the second sample on: the first frames allocate lazily (pipeline
    // caches, the schedule's arms, staging belts) and settle within the first sampling window.
    let settled = &samples[1.min(samples.len() - 1)..];
    let (first, last) = (&settled[0], &settled[settled.len() - 1]);
    let rss_growth = last.rss_kib as i64 - first.rss_kib as i64;
    let objects_growth = (last.buffers - first.buffers, last.bind_groups - first.bind_groups);
    let gpu_growth = (last.buffer_bytes - first.buffer_bytes) + (last.texture_bytes - first.texture_bytes);
    println!(
        "growth after frame {}: rss {rss_growth} KiB, buffers {}, bind groups {}, gpu bytes {gpu_growth}",
        first.frame, objects_growth.0, objects_growth.1
    );
    let mut failed = false;
    if differing != 0 {
        eprintln!("FAIL: reuse differs from the full recompute in {differing} pixels");
        failed = true;
    }
    if masked == 0 {
        eprintln!("FAIL: no masked frame: the soak would prove nothing");
        failed = true;
    }
    // Bounds: live GPU objects and GPU bytes must not grow at all (every per-frame object is
    // created once); resident memory may drift by allocator fragmentation, bounded at 16 MiB
    // over the run (a leak of one 64×36 readback a frame would be ~90 MiB over 10,000 frames).
    if objects_growth != (0, 0) || gpu_growth != 0 {
        eprintln!("FAIL: live GPU objects or GPU memory grew");
        failed = true;
    }
    if rss_growth > 16 * 1024 {
        eprintln!("FAIL: resident memory grew by {rss_growth} KiB");
        failed = true;
    }
    if failed {
        std::process::exit(1);
    }
    println!("soak passed");
    Ok(())
}
