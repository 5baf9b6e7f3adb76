//! Spawn/despawn benchmark (issue 21, "a living world"): a host that spawns and despawns
//! objects every frame while others move, against a static world with the same number of
//! objects, through the handle API ([`crepuscular::Volumetrics`]) on the embed example's host
//! (`embed/host.rs`: its own device, shader, depth buffer and HDR target).
//!
//! `cargo run --release --example spawn -- [--frames N] [--alive N] [--churn N] [--size WxH] [--method M]
//! [--base B]` (defaults: 1000 frames, 500 objects alive, 5 spawned and 5 despawned a frame,
//! 320×180, the library's default method: `adaptive` over `analytic`). The churning run ramps up to `--alive` objects over its first tenth (spawning
//! only), then spawns and despawns `--churn` a frame; one spawned object in four spins (its
//! shadow moves). The static run starts with `--alive` objects, the same share of them
//! spinning, and adds or removes none. Both wait for the GPU after each frame, so a frame's
//! time is its whole cost.
//!
//! Prints, per run: the CPU time of `Volumetrics::record` (median, 99th percentile, maximum),
//! the CPU time of the frame's `add_object`/`remove_object` calls, the frame's wall time
//! (median, and the frames after the ramp over 3× the median), the exact mask's coverage, the
//! object store's capacity and reallocations, and the GPU memory wgpu counts (buffers and
//! textures) after the last reallocation (its spread must be 0: no growth per frame), and the
//! process's resident size after the ramp and at the end (lavapipe's memory is the process's). The
//! spawned objects share four meshes (uploaded once, by the host and by crepuscular), as a
//! game's projectiles and debris do.
//! Exits non-zero if the churning run's median `record` time is over 2× the static run's, if a
//! frame after the ramp takes over 3× the median frame time, if GPU memory moves after the
//! last reallocation, or if the resident size grows by over 10 % after the ramp.

#[path = "embed/host.rs"]
mod host;

use std::time::Instant;

use crepuscular::gpu::context::ContextOptions;
use crepuscular::gpu::GpuContext;
use crepuscular::renderer::Method;
use crepuscular::scene::shapes::Shape;
use crepuscular::scene::{Motion, Object, Transform};
use crepuscular::Base;
use glam::Vec3;
use host::Host;

const HDR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// The four meshes spawned objects share (a game spawns many objects of few meshes): unit
/// sizes, scaled by each object's transform.
fn meshes() -> [std::sync::Arc<crepuscular::scene::Mesh>; 4] {
    [
        Shape::Sphere { radius: 1.0, segments: 10, rings: 5 },
        Shape::Box { size: Vec3::splat(1.5) },
        Shape::Torus { major_radius: 1.0, minor_radius: 0.35, segments: 10, sides: 6 },
        Shape::Box { size: Vec3::new(3.0, 0.5, 1.0) },
    ]
    .map(|s| std::sync::Arc::new(s.mesh()))
}

/// The `n`-th spawned object: one of the four `meshes`, 6–14 cm, in the beam; one in four spins.
fn spawned(n: u32, meshes: &[std::sync::Arc<crepuscular::scene::Mesh>; 4]) -> Object {
    let mut h = n.wrapping_mul(2_654_435_761).wrapping_add(0x9e37_79b9);
    let mut next = || {
        h ^= h << 13;
        h ^= h >> 17;
        h ^= h << 5;
        (h % 10_000) as f32 / 10_000.0
    };
    let (x, y, z, r) = (-3.0 + 5.0 * next(), 0.3 + 2.6 * next(), -1.5 + 3.0 * next(), 0.06 + 0.08 * next());
    let at = Vec3::new(x, y, z);
    let motion =
        (n % 4 == 3).then(|| Motion::Spin { axis: Vec3::new(0.2, 1.0, 0.4).normalize(), deg_per_s: 120.0, pivot: at });
    Object {
        name: format!("spawned {n}"),
        mesh: meshes[(n % 4) as usize].clone(),
        albedo: Vec3::splat(0.8),
        transform: Transform { translate: at, scale: Vec3::splat(r), ..Transform::default() },
        motion,
        casts_shadows: true,
    }
}

/// What one run measured.
struct Run {
    record_ms: Vec<f64>,
    churn_ms: Vec<f64>,
    frame_ms: Vec<f64>,
    coverage: Vec<f64>,
    /// GPU bytes (buffers + textures) after each frame from the last reallocation on.
    memory_after_growth: Vec<isize>,
    /// The process's resident size (bytes) at the first frame after the ramp and at the last.
    resident: (u64, u64),
    capacity: (usize, u32),
}

/// The process's resident set size in bytes (`/proc/self/statm`; 0 where there is none). On a
/// software adapter (lavapipe) the GPU's memory is the process's, so this is where a leak of
/// the driver's shows.
fn resident_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1).and_then(|p| p.parse::<u64>().ok()))
        .map_or(0, |pages| pages * 4096)
}

fn gpu_bytes(ctx: &GpuContext) -> isize {
    let c = ctx.device.get_internal_counters();
    c.hal.buffer_memory.read() + c.hal.texture_memory.read()
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    if s.is_empty() {
        return f64::NAN;
    }
    s[s.len() / 2]
}

fn percentile(v: &[f64], p: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    if s.is_empty() {
        return f64::NAN;
    }
    s[((s.len() - 1) as f64 * p).round() as usize]
}

#[allow(clippy::too_many_arguments)]
fn run(
    ctx: &GpuContext,
    size: [u32; 2],
    (method, base): (Method, Base),
    frames: u32,
    alive: u32,
    churn: u32,
    churning: bool,
) -> anyhow::Result<Run> {
    let mut scene = host::scene(size);
    scene.timeline.frames = frames.max(1);
    let fixed = scene.objects.len();
    let meshes = meshes();
    let mut spawns = 0u32;
    if !churning {
        for _ in 0..alive {
            scene.objects.push(spawned(spawns, &meshes));
            spawns += 1;
        }
    }
    let settings = crepuscular::Settings { base, ..host::settings(&scene, method) };
    let mut h = Host::new(&ctx.device, &ctx.queue, scene, size, HDR, settings)?;
    let ramp = frames / 10;
    let per_ramp_frame = alive.div_ceil(ramp.max(1));
    let mut out = Run {
        record_ms: Vec::new(),
        churn_ms: Vec::new(),
        frame_ms: Vec::new(),
        coverage: Vec::new(),
        memory_after_growth: Vec::new(),
        resident: (0, 0),
        capacity: (0, 0),
    };
    let mut reallocations = None;
    let mut live = if churning { 0 } else { alive };
    for k in 0..frames {
        let started = Instant::now();
        if churning {
            let (add, remove) = if k < ramp { (per_ramp_frame.min(alive - live), 0) } else { (churn, churn) };
            for _ in 0..remove {
                h.remove_object(fixed)?;
                live -= 1;
            }
            for _ in 0..add {
                h.add_object(spawned(spawns, &meshes))?;
                spawns += 1;
                live += 1;
            }
        }
        let churned = started.elapsed().as_secs_f64() * 1e3;
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        h.draw(&mut encoder, k)?;
        let t = Instant::now();
        h.add_shafts(&mut encoder)?;
        let record = t.elapsed().as_secs_f64() * 1e3;
        ctx.queue.submit([encoder.finish()]);
        let stats = h.volumetrics.collect_all()?;
        let frame = started.elapsed().as_secs_f64() * 1e3;
        if k == ramp {
            out.resident.0 = resident_bytes();
        }
        out.resident.1 = resident_bytes();
        if k >= ramp {
            out.record_ms.push(record);
            out.churn_ms.push(churned);
            out.frame_ms.push(frame);
            out.coverage.extend(stats.iter().map(|s| s.coverage));
        }
        let capacity = h.volumetrics.object_capacity().expect("built at the first frame");
        if reallocations != Some(capacity.1) {
            reallocations = Some(capacity.1);
            out.memory_after_growth.clear();
        }
        out.memory_after_growth.push(gpu_bytes(ctx));
        out.capacity = capacity;
    }
    ctx.take_uncaptured()?;
    Ok(out)
}

fn main() -> anyhow::Result<()> {
    let (mut frames, mut alive, mut churn, mut size, mut method) =
        (1000u32, 500u32, 5u32, [320u32, 180], Method::Adaptive);
    let mut base = crepuscular::DEFAULT_BASE;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or_else(|| anyhow::anyhow!("{a} needs a value"));
        match a.as_str() {
            "--frames" => frames = value()?.parse()?,
            "--alive" => alive = value()?.parse()?,
            "--churn" => churn = value()?.parse()?,
            "--method" => method = value()?.parse().map_err(|e: crepuscular::Error| anyhow::anyhow!("{e}"))?,
            "--base" => base = value()?.parse().map_err(|e: crepuscular::Error| anyhow::anyhow!("{e}"))?,
            "--size" => {
                let v = value()?;
                let (w, h) = v.split_once('x').ok_or_else(|| anyhow::anyhow!("--size WxH"))?;
                size = [w.parse()?, h.parse()?];
            }
            other => anyhow::bail!("unknown argument {other}"),
        }
    }
    anyhow::ensure!(frames >= 20, "--frames must be at least 20 (a tenth ramps up)");
    anyhow::ensure!(
        alive as u64 + 6 <= host::MAX_OBJECTS && churn <= alive,
        "--alive at most {} (the host's draws), --churn at most --alive",
        host::MAX_OBJECTS - 6
    );
    let ctx = GpuContext::new(ContextOptions { validation: false })?;
    println!(
        "spawn: {}x{}, {frames} frames, {alive} objects alive, {churn} spawned and {churn} despawned a frame, {}, on {}",
        size[0],
        size[1],
        if method == Method::Adaptive { format!("adaptive over {}", base.name()) } else { method.name().to_string() },
        ctx.adapter.name
    );
    let still = run(&ctx, size, (method, base), frames, alive, churn, false)?;
    let churning = run(&ctx, size, (method, base), frames, alive, churn, true)?;
    println!(
        "{:>9} {:>10} {:>10} {:>10} {:>10} {:>10} {:>8} {:>9} {:>12} {:>10} {:>16}",
        "run",
        "record_md",
        "record_p99",
        "record_max",
        "churn_md",
        "frame_md",
        "over_3x",
        "coverage",
        "capacity",
        "gpu_spread",
        "resident MB"
    );
    let mut failed = Vec::new();
    for (name, r) in [("static", &still), ("churning", &churning)] {
        let frame_md = median(&r.frame_ms);
        let over = r.frame_ms.iter().filter(|&&f| f > 3.0 * frame_md).count();
        let spread =
            r.memory_after_growth.iter().max().unwrap_or(&0) - r.memory_after_growth.iter().min().unwrap_or(&0);
        println!(
            "{name:>9} {:>8.3}ms {:>8.3}ms {:>8.3}ms {:>8.3}ms {:>8.1}ms {:>8} {:>8.1}% {:>6} ({}x2) {:>10} {:>7.1} → {:>6.1}",
            median(&r.record_ms),
            percentile(&r.record_ms, 0.99),
            r.record_ms.iter().cloned().fold(0.0, f64::max),
            median(&r.churn_ms),
            frame_md,
            over,
            100.0 * r.coverage.iter().sum::<f64>() / r.coverage.len().max(1) as f64,
            r.capacity.0,
            r.capacity.1,
            spread,
            r.resident.0 as f64 / 1e6,
            r.resident.1 as f64 / 1e6
        );
        // Resident size after the ramp: flat but for the allocator's and the driver's caches
        // settling (measured +2.7 % over 40 more frames at 200 objects); the per-draw leak this
        // guards against grew it 25 MB a frame (docs/BENCHMARKS.md, "Spawn and despawn").
        if r.resident.1 as f64 > 1.1 * r.resident.0 as f64 {
            failed.push(format!(
                "{name}: resident size grew from {:.1} MB to {:.1} MB after the ramp",
                r.resident.0 as f64 / 1e6,
                r.resident.1 as f64 / 1e6
            ));
        }
        if over > 0 {
            let slow: Vec<String> = (r.frame_ms.iter().enumerate())
                .filter(|&(_, &f)| f > 3.0 * frame_md)
                .map(|(k, f)| format!("{} ({f:.0} ms)", k as u32 + frames / 10))
                .collect();
            failed.push(format!("{name}: {over} frames over 3x the median frame time: {}", slow.join(", ")));
        }
        if spread != 0 {
            failed.push(format!("{name}: GPU memory moved by {spread} bytes after the last reallocation"));
        }
    }
    let ratio = median(&churning.record_ms) / median(&still.record_ms);
    println!("record, churning / static (medians): {ratio:.2}x");
    if ratio > 2.0 {
        failed.push(format!("the churning run's median record time is {ratio:.2}x the static run's"));
    }
    anyhow::ensure!(failed.is_empty(), "{}", failed.join("; "));
    Ok(())
}
