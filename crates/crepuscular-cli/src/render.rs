//! `crepuscular render`: renders a scene's animation headless into a directory of frames and a
//! `stats.json` (keys of README.md, "Command line": a `frames` array with `index`, `full`, `coverage`,
//! `frame_ms`, plus `true_change`, the fraction of pixels whose `Lsctr` changed since the
//! previous frame).
//!
//! No paper: command-line plumbing.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use clap::Args;
use crepuscular::compare::compare_bits;
use crepuscular::gpu::context::ContextOptions;
use crepuscular::gpu::GpuContext;
use crepuscular::image::{write_atomic, write_png};
use crepuscular::renderer::{Method, RenderOptions, Renderer};
use crepuscular::scene::builtin::DEFAULT_SCENE;
use crepuscular::{MaskTile, TILE};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

use crate::console::{shown, shown_path};
use crate::hdr::{write_frame, HdrFormat, HdrFrame};
use crate::output::{numbered, OutputDir};
use crate::render_options::{MethodArg, RenderOptionArgs};

/// Default image size: keeps the default run (dragon, all frames) under a minute on lavapipe
/// with two cores.
pub const DEFAULT_SIZE: [u32; 2] = [480, 270];

#[derive(Args)]
pub struct RenderArgs {
    /// Built-in scene name (see `crepuscular scenes`) or path to a scene TOML file.
    #[arg(long, default_value = DEFAULT_SCENE)]
    pub scene: String,
    /// How in-scattering is computed: naive (ray march every pixel over [0, ds]), hybrid (shadow
    /// volumes bound the march, analytic airlight elsewhere; Wyman & Ramsey 2008), adaptive (its
    /// --base method on the pixels a temporal mask selects, last frame's scattering elsewhere;
    /// the thesis), raymarch (Bevy's: --raymarch-steps samples per ray), froxel (the engines'
    /// grid), analytic (exact over the shadow map, no march step). Default: adaptive over
    /// analytic, the library's.
    #[arg(long, default_value = "adaptive", value_parser = MethodArg::parser())]
    pub method: MethodArg,
    /// Number of frames (default: the scene's timeline from --start on).
    // Numeric flags take negative values (`allow_negative_numbers`) and `--size` any value
    // (`allow_hyphen_values`), so that `--start -1` meets the check `--start=-1` does rather
    // than "unexpected argument '-1'" (issue 24).
    #[arg(long, allow_negative_numbers = true)]
    pub frames: Option<u32>,
    /// First frame index to render (default 0).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub start: u32,
    /// Image size WIDTHxHEIGHT (default 480x270; the scene's own size with --size scene).
    #[arg(long, allow_hyphen_values = true)]
    pub size: Option<String>,
    /// Output directory (default ./out/<scene name>, the name made safe as a directory name).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub options: RenderOptionArgs,
    /// Distance between ray-march samples in metres (default: the scene's `[render] march_step`).
    #[arg(long, allow_negative_numbers = true)]
    pub march_step: Option<f32>,
    /// Upper bound on samples per ray, 1 to 65536 (default: the scene's `[render] max_samples`).
    #[arg(long, allow_negative_numbers = true)]
    pub max_samples: Option<u32>,
    /// Also render the full recompute of every frame (the same path, all tiles) and record the
    /// differences in stats.json (`differing_pixels`, `max_abs_diff`, `true_change`); writes the
    /// mask overlays too.
    #[arg(long)]
    pub check: bool,
    /// Write mask overlays mask_NNNN.png: the recomputed tiles in red (the thesis's Fig. 4.5).
    #[arg(long)]
    pub overlay: bool,
    /// Also write linear float images. `--hdr` or `--hdr pfm`: frame_NNNN.pfm (radiance) and
    /// lsctr_NNNN.pfm (in-scattering alone). `--hdr exr` (f32) or `--hdr exr-half` (f16): one
    /// OpenEXR file per frame, frame_NNNN.exr, with the radiance (R, G, B), the in-scattering
    /// (lsctr.R, lsctr.G, lsctr.B), the view-ray length ds (m; infinity where no surface is met)
    /// and, for adaptive, the mask (1 recomputed, 0 reused).
    #[arg(long, value_enum, num_args = 0..=1, default_missing_value = "pfm", value_name = "FORMAT")]
    pub hdr: Option<HdrFormat>,
    /// Anti-aliasing: K×K surface samples per pixel (1 to 8; 1: one at the pixel centre), and
    /// at depth edges the in-scattering averaged over the pixel's area. The final image
    /// (frame_NNNN.png, the radiance of --hdr) is the area's mean; lsctr stays the centre's.
    #[arg(long, default_value_t = 1, value_name = "K", allow_negative_numbers = true)]
    pub aa: u32,
}

#[derive(Serialize)]
struct FrameStats {
    index: u32,
    full: bool,
    /// How the frame was rendered: full, thesis, or the exact mask's precision.
    arm: &'static str,
    coverage: f64,
    tile_coverage: f64,
    frame_ms: f64,
    passes_ms: serde_json::Map<String, serde_json::Value>,
    true_change: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    differing_pixels: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_abs_diff: Option<f64>,
}

/// The parts of `stats.json` that do not depend on the frames.
#[derive(Serialize)]
struct Head<'a> {
    scene: &'a str,
    method: &'static str,
    /// Adaptive only, as `reuse` (a number or `inf`).
    #[serde(skip_serializing_if = "Option::is_none")]
    mask: Option<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    reuse: Option<String>,
    scatter_scale: u32,
    /// Surface samples per pixel side (`--aa`).
    antialias: u32,
    /// The in-scattering's shadow-map filter in effect (bilinear, hard or box).
    shadow_filter: &'static str,
    size: [u32; 2],
    adapter: &'a crepuscular::gpu::AdapterSummary,
    triangles: usize,
    /// First frame index and frames asked for (`frames` holds those written so far).
    start: u32,
    frames_requested: u32,
}

#[derive(Serialize)]
struct Stats<'a> {
    /// `false` until every requested frame is written (an interrupted or failed run).
    complete: bool,
    /// Why a failed run stopped.
    #[serde(skip_serializing_if = "Option::is_none")]
    error: Option<&'a str>,
    #[serde(flatten)]
    head: &'a Head<'a>,
    frame_ms_median: f64,
    frame_ms_p95: f64,
    /// `null` while no frame is written.
    coverage_mean: Option<f64>,
    tile_coverage_mean: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    differing_pixels_max: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_abs_diff: Option<f64>,
    /// Median GPU time per pass over the frames (ms).
    passes_ms: serde_json::Map<String, serde_json::Value>,
    true_change_mean: Option<f64>,
    frames: &'a [FrameStats],
}

fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (n, sum) = values.fold((0usize, 0.0), |(n, sum), v| (n + 1, sum + v));
    (n > 0).then(|| sum / n as f64)
}

/// `stats.json` for the frames written so far.
fn stats_json(
    head: &Head<'_>,
    stats: &[FrameStats],
    complete: bool,
    error: Option<&str>,
) -> serde_json::Result<String> {
    let times: Vec<f64> = stats.iter().map(|f| f.frame_ms).collect();
    let (frame_ms_median, frame_ms_p95) = median_p95(&times);
    let mut passes_ms = serde_json::Map::new();
    // Median over the frames that ran the pass (a reused frame runs the mask, a full one not).
    let names: std::collections::BTreeSet<&String> = stats.iter().flat_map(|f| f.passes_ms.keys()).collect();
    for name in names {
        let v: Vec<f64> = stats.iter().filter_map(|f| f.passes_ms.get(name).and_then(|x| x.as_f64())).collect();
        passes_ms.insert(name.clone(), serde_json::json!(median_p95(&v).0));
    }
    let summary = Stats {
        complete,
        error,
        head,
        coverage_mean: mean(stats.iter().map(|f| f.coverage)),
        tile_coverage_mean: mean(stats.iter().map(|f| f.tile_coverage)),
        differing_pixels_max: stats.iter().filter_map(|f| f.differing_pixels).max(),
        max_abs_diff: stats.iter().filter_map(|f| f.max_abs_diff).reduce(f64::max),
        frame_ms_median,
        frame_ms_p95,
        passes_ms,
        true_change_mean: mean(stats.iter().filter_map(|f| f.true_change)),
        frames: stats,
    };
    serde_json::to_string_pretty(&summary)
}

/// How often an unfinished run rewrites `stats.json` with the frames so far.
const STATS_EVERY: Duration = Duration::from_secs(2);

/// The names `render` writes, and so removes at start as an earlier run's.
pub fn owns(name: &str) -> bool {
    name == "stats.json"
        || numbered(name, "frame_", &[".png", ".pfm"])
        || numbered(name, "lsctr_", &[".pfm"])
        || numbered(name, "mask_", &[".png"])
}

/// The frame indices `start..start + frames`; a last index past `u32::MAX` is an error.
/// (Frames past the scene's timeline are rendered: frame k is at time k / fps.)
pub fn frame_range(start: u32, frames: u32) -> anyhow::Result<std::ops::RangeInclusive<u32>> {
    if frames == 0 {
        bail!("--frames must be at least 1");
    }
    match start.checked_add(frames - 1) {
        Some(last) => Ok(start..=last),
        None => bail!(
            "--start {start} --frames {frames}: the last frame index would be {}, past the largest frame index {}",
            start as u64 + frames as u64 - 1,
            u32::MAX
        ),
    }
}

/// Parses `WxH`.
pub fn parse_size(s: &str) -> anyhow::Result<[u32; 2]> {
    let (w, h) = s.split_once(['x', 'X']).with_context(|| format!("--size must look like 640x360, got `{s}`"))?;
    let w: u32 = w.trim().parse().with_context(|| format!("--size width `{w}` is not a number"))?;
    let h: u32 = h.trim().parse().with_context(|| format!("--size height `{h}` is not a number"))?;
    if !(1..=16384).contains(&w) || !(1..=16384).contains(&h) {
        bail!("--size {w}x{h}: each side must be in 1..=16384");
    }
    Ok([w, h])
}

/// Median and 95th percentile (nearest rank).
pub fn median_p95(values: &[f64]) -> (f64, f64) {
    if values.is_empty() {
        return (0.0, 0.0);
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = |q: f64| v[((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
    (rank(0.5), rank(0.95))
}

pub fn run(args: RenderArgs) -> anyhow::Result<()> {
    // SIGINT/SIGTERM from here on stop the run between frames (see `crate::interrupt`).
    crate::interrupt::install()?;
    let scene = crate::scene_arg::resolve(&args.scene)?;
    let size = match args.size.as_deref() {
        None => DEFAULT_SIZE,
        Some("scene") => scene.camera.size,
        Some(s) => parse_size(s)?,
    };
    let frames = args.frames.unwrap_or(scene.timeline.frames.saturating_sub(args.start));
    if frames == 0 {
        bail!("--frames must be at least 1 (the scene has {} frames; --start {})", scene.timeline.frames, args.start);
    }
    let indices = frame_range(args.start, frames)?;
    let method = args.method.method();
    let ctx = GpuContext::new(ContextOptions::default())?;
    Renderer::check_size(&ctx, size)?;
    let options = RenderOptions {
        march_step: args.march_step,
        max_samples: args.max_samples,
        ..args.options.to_options(size, method)
    };
    let scatter_scale = options.scatter_scale.divisor();
    let out_path =
        args.out.clone().unwrap_or_else(|| PathBuf::from("out").join(crate::scene_arg::dir_name(&scene.name)));
    // An interruption before the first frame: nothing is kept.
    let in_set_up = || crate::interrupt::check().context("render stopped during set-up, before its first frame");
    in_set_up()?;
    // Locked from here on; removed again (if created) when the run fails before its first
    // frame, an interruption in set-up included (it is looked at after each step).
    let mut out = OutputDir::open(&out_path, owns)?;
    let mut renderer =
        Renderer::new(&ctx, &scene, options)?.with_antialias(&ctx.device, &ctx.queue, &scene, args.aa)?;
    in_set_up()?;
    // The reference of --check: the same method and path with every tile recomputed every frame.
    let mut reference = if args.check {
        let full = RenderOptions { reuse: crepuscular::Reuse::ALWAYS, ..options };
        Some(Renderer::new(&ctx, &scene, full)?.with_antialias(&ctx.device, &ctx.queue, &scene, args.aa)?)
    } else {
        None
    };
    in_set_up()?;
    out.clean()?;
    let dir = out.path().to_path_buf();
    let adaptive = method == Method::Adaptive;
    let head = Head {
        scene: &scene.name,
        method: method.name(),
        mask: adaptive.then_some(options.mask.name()),
        reuse: adaptive.then(|| options.reuse.frames().map_or("inf".into(), |n| n.to_string())),
        scatter_scale,
        antialias: args.aa,
        shadow_filter: options.shadow_filter().name(),
        size,
        adapter: &ctx.adapter,
        triangles: scene.triangle_count(),
        start: args.start,
        frames_requested: frames,
    };
    let stats_path = dir.join("stats.json");
    write_atomic(&stats_path, stats_json(&head, &[], false, None)?.as_bytes())?;

    note!(
        "rendering {} ({} triangles) {}x{}, {} frames, method {} on {} ({})",
        shown(&scene.name),
        scene.triangle_count(),
        size[0],
        size[1],
        frames,
        method.name(),
        ctx.adapter.name,
        ctx.adapter.backend
    );
    let bar = ProgressBar::new(frames as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40.cyan/blue} {pos}/{len} frames  {elapsed_precise} (eta {eta})  {msg}")
            .expect("static progress template"),
    );
    // Grows with the frames written (never sized from --frames).
    let mut stats: Vec<FrameStats> = Vec::new();
    let mut previous: Option<Vec<[f32; 3]>> = None;
    let mut written_at = Instant::now();
    let mut frame = |index: u32, stats: &mut Vec<FrameStats>| -> anyhow::Result<()> {
        let timing = renderer.render(&ctx, &scene, index)?;
        let lsctr = renderer.read_lsctr(&ctx)?;
        let mut differing_pixels = None;
        let mut max_abs_diff = None;
        // True change: pixels whose fully recomputed Lsctr differs bit-wise from last frame's.
        let full_lsctr = match &mut reference {
            Some(r) => {
                r.render(&ctx, &scene, index)?;
                let diff = compare_bits(&renderer.read_scatter(&ctx)?, &r.read_scatter(&ctx)?);
                differing_pixels = Some(diff.differing);
                max_abs_diff = Some(diff.max_abs);
                r.read_lsctr(&ctx)?
            }
            None => lsctr.clone(),
        };
        let true_change =
            previous.as_ref().map(|p| compare_bits(p, &full_lsctr).differing as f64 / full_lsctr.len() as f64);
        let ldr = renderer.read_ldr(&ctx)?;
        write_png(&dir.join(format!("frame_{index:04}.png")), size[0], size[1], &ldr)?;
        if method == Method::Adaptive && (args.check || args.overlay) {
            let overlay = mask_overlay(&ldr, size, scatter_scale, &timing.tiles, timing.full);
            write_png(&dir.join(format!("mask_{index:04}.png")), size[0], size[1], &overlay)?;
        }
        if let Some(format) = args.hdr {
            let radiance = renderer.read_radiance(&ctx)?;
            let ds: Vec<f32> = match format {
                HdrFormat::Pfm => Vec::new(),
                // A ray that meets no surface (the pass's 3e38) is written as infinity.
                _ => renderer
                    .read_surface(&ctx)?
                    .iter()
                    .map(|p| if p[3] >= 1.0e38 { f32::INFINITY } else { p[3] })
                    .collect(),
            };
            let mask = (method == Method::Adaptive && format != HdrFormat::Pfm)
                .then(|| recomputed(size, scatter_scale, &timing.tiles, timing.full));
            let frame = HdrFrame { size, radiance: &radiance, lsctr: &lsctr, ds: &ds, mask: mask.as_deref() };
            write_frame(&dir, index, format, &frame)?;
        }
        previous = Some(full_lsctr);
        bar.set_message(format!("{:.1} ms/frame", timing.frame_ms));
        bar.inc(1);
        let passes_ms = timing.passes_ms.iter().map(|(k, v)| (k.to_string(), serde_json::json!(v))).collect();
        stats.push(FrameStats {
            index,
            full: timing.full,
            arm: timing.arm.name(),
            coverage: timing.coverage,
            tile_coverage: timing.tile_coverage,
            frame_ms: timing.frame_ms,
            passes_ms,
            true_change,
            differing_pixels,
            max_abs_diff,
        });
        Ok(())
    };
    for index in indices {
        // A signal stops the run here, after the frame in flight: stats.json lists the frames
        // written, the run marked incomplete; the lock goes with `out`.
        if let Err(interrupted) = crate::interrupt::check() {
            bar.abandon();
            let why = interrupted.to_string();
            write_atomic(&stats_path, stats_json(&head, &stats, false, Some(&why))?.as_bytes())?;
            return Err(anyhow::Error::new(interrupted).context(format!(
                "render stopped after {} of {frames} frames ({} lists them, marked incomplete)",
                stats.len(),
                shown_path(&stats_path)
            )));
        }
        if let Err(e) = frame(index, &mut stats) {
            bar.abandon();
            if !stats.is_empty() {
                // The frames written stay, described as an incomplete run that failed.
                let message = crate::console::error_message(&e);
                let _ = write_atomic(&stats_path, stats_json(&head, &stats, false, Some(&message))?.as_bytes());
            }
            return Err(e);
        }
        out.keep();
        if written_at.elapsed() >= STATS_EVERY {
            write_atomic(&stats_path, stats_json(&head, &stats, false, None)?.as_bytes())?;
            written_at = Instant::now();
        }
    }
    bar.finish();
    write_atomic(&stats_path, stats_json(&head, &stats, true, None)?.as_bytes())?;
    let (frame_ms_median, _) = median_p95(&stats.iter().map(|f| f.frame_ms).collect::<Vec<_>>());
    note!(
        "wrote {} frames to {} (median {:.1} ms/frame{}{}{})",
        stats.len(),
        shown_path(&dir),
        frame_ms_median,
        mean(stats.iter().filter_map(|f| f.true_change))
            .map(|c| format!(", mean true change {:.1} %", c * 100.0))
            .unwrap_or_default(),
        match mean(stats.iter().map(|f| f.coverage)) {
            Some(c) if adaptive => format!(", mean coverage {:.1} %", c * 100.0),
            _ => String::new(),
        },
        stats
            .iter()
            .filter_map(|f| f.differing_pixels)
            .max()
            .map(|d| format!(", differing pixels (max over frames) {d}"))
            .unwrap_or_default()
    );
    Ok(())
}

/// The frame with its recomputed pixels tinted red (the whole frame when it was a full
/// recompute; at scatter scale s each scattering pixel is an s×s block).
pub fn mask_overlay(ldr: &[[u8; 4]], size: [u32; 2], scale: u32, tiles: &[MaskTile], full: bool) -> Vec<[u8; 4]> {
    let hit = recomputed_pixels(size, scale, tiles, full);
    ldr.iter()
        .zip(&hit)
        .map(|(p, h)| if *h { [((p[0] as u16 + 255) / 2) as u8, p[1] / 2, p[2] / 2, 255] } else { *p })
        .collect()
}

/// The pixels an adaptive frame recomputed, 1.0 or 0.0 (the EXR's `mask` channel).
fn recomputed(size: [u32; 2], scale: u32, tiles: &[MaskTile], full: bool) -> Vec<f32> {
    recomputed_pixels(size, scale, tiles, full).into_iter().map(|h| if h { 1.0 } else { 0.0 }).collect()
}

/// Whether each pixel lies in a recomputed scattering texel of the dispatched tiles.
fn recomputed_pixels(size: [u32; 2], scale: u32, tiles: &[MaskTile], full: bool) -> Vec<bool> {
    let mut hit = vec![full; (size[0] * size[1]) as usize];
    if !full {
        for t in tiles {
            for y in (t.position[1] * TILE * scale)..((t.position[1] + 1) * TILE * scale).min(size[1]) {
                for x in (t.position[0] * TILE * scale)..((t.position[0] + 1) * TILE * scale).min(size[0]) {
                    if t.has(x / scale % TILE, y / scale % TILE) {
                        hit[(y * size[0] + x) as usize] = true;
                    }
                }
            }
        }
    }
    hit
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_reject() {
        assert_eq!(parse_size("640x360").unwrap(), [640, 360]);
        assert!(parse_size("640").is_err());
        assert!(parse_size("0x10").is_err());
        assert!(parse_size("axb").is_err());
    }

    #[test]
    fn median_and_p95_by_nearest_rank() {
        let v: Vec<f64> = (1..=20).map(f64::from).collect();
        // Nearest rank: ceil(0.5·20) = 10th value, ceil(0.95·20) = 19th value.
        assert_eq!(median_p95(&v), (10.0, 19.0));
    }
}
