//! `crepuscular bench --pareto`: our methods and the field's peers (`raymarch`, Bevy's fog;
//! `froxel`, the engines' grid after Wronski 2014 and Hillaire 2015) on one error-against-time
//! chart per scene, in the same harness, scenes, adapter and size.
//!
//! - Reference: `naive` at the scene's march step / 16 (no sample bound in the way), frame by
//!   frame; its convergence is stated: `naive` at step / 8 against it on the first frame.
//! - Error per frame: the mean relative L1 of `Lsctr` (Σ|L − L_ref| / Σ L_ref over pixels and
//!   channels) and FLIP (`nv-flip`, mean over pixels) of the tone-mapped image; over the frames
//!   the mean and the worst.
//! - Flicker: mean |ΔLsctr| between consecutive frames over the pixels whose reference is
//!   bit-for-bit unchanged, relative to their mean reference `Lsctr` (0 for a method that is a
//!   deterministic function of the scene state). Ghosting: the relative L1 error over the pixels
//!   whose reference changed, during motion (history blending shows here).
//! - Cost: median frame time (wall, GPU finished) and median GPU time per pass.
//! - The sweep: each method's quality knob (march step for naive, hybrid and adaptive; steps for
//!   raymarch; tile and slices for froxel, Unreal's and Godot's defaults named, and its history
//!   at steady state; scatter scale for every marching method and for analytic, which has no
//!   step).
//!
//! Writes `pareto.json`, `pareto.md` (a table per scene, the Pareto-optimal configurations
//! marked, the closing comparison, and analytic against the cheapest hybrid configuration at
//! equal or lower error) and `pareto-<scene>.png` ([`super::pareto_chart`]).
//!
//! This module sweeps and measures; [`report`] writes `pareto.md`.

mod report;

use std::time::Instant;

use anyhow::Context;
use crepuscular::gpu::GpuContext;
use crepuscular::renderer::{Method, RenderOptions, Renderer};
use crepuscular::scene::Scene;
use crepuscular::{Base, FroxelOptions, MaskKind, Reuse, ScatterScale, ShadowFilter};
use indicatif::ProgressBar;
use serde::Serialize;

use crate::render::median_p95;

pub(super) use report::markdown;

/// Whose a configuration is: ours (this project's) or a peer's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub(super) enum Side {
    Ours,
    Peer,
}

/// One point of the sweep.
#[derive(Clone, Debug)]
pub(super) struct Config {
    /// The family drawn as one line (`naive`, `hybrid ×2`, `froxel 16 px history 0.9`, …).
    pub(super) family: String,
    /// The knob's value, as the table shows it.
    pub(super) knob: String,
    pub(super) side: Side,
    pub(super) options: RenderOptions,
}

/// A configuration of the sweep that the scene's light or medium rules out, and why.
#[derive(Clone, Debug, Serialize)]
pub(super) struct Skipped {
    pub(super) scene: String,
    pub(super) family: String,
    pub(super) knob: String,
    pub(super) reason: String,
}

/// The sweep for `scene` at `size` (step = the scene's march step); `temporal_only`: the
/// temporal configurations and their twins alone. A method (or adaptive base) that refuses the
/// scene's light or medium (froxel: sunlight, fog boxes) is left out, and listed as skipped
/// (its rows used to vanish without a word).
pub(super) fn sweep(scene: &Scene, size: [u32; 2], temporal_only: bool) -> (Vec<Config>, Vec<Skipped>) {
    let mut all = full_sweep(scene, size);
    if temporal_only {
        let step = format!("step {:.3} m", scene.render.march_step);
        let twins: Vec<(String, String)> =
            all.iter().filter_map(|c| Some((twin(&c.family)?.to_string(), c.knob.clone()))).collect();
        all.retain(|c| match c.family.as_str() {
            "hybrid" | "adaptive-exact-inf hybrid" => c.knob == step,
            "adaptive-exact-inf" => c.knob == "scale 1",
            f if f.starts_with("froxel") => twin(f).is_some() || twins.iter().any(|(tf, tk)| tf == f && *tk == c.knob),
            // No history: their frame-to-frame artefacts are the shadow map's (aliasing of the
            // hard comparison at moving shaft edges against the box filter's).
            "analytic" | "analytic box" => c.knob == "scale 1",
            _ => false,
        });
    }
    let mut skipped = Vec::new();
    all.retain(|c| match Renderer::supports(scene, c.options.scattering_method()) {
        Ok(()) => true,
        Err(e) => {
            skipped.push(Skipped {
                scene: scene.name.clone(),
                family: c.family.clone(),
                knob: c.knob.clone(),
                reason: e.to_string(),
            });
            false
        }
    });
    (all, skipped)
}

/// The skipped configurations of `scene`, one line per family: `family (knobs): reason`.
pub(super) fn skipped_lines(skipped: &[Skipped], scene: &str) -> Vec<String> {
    let mut lines: Vec<(String, Vec<&str>, &str)> = Vec::new();
    for s in skipped.iter().filter(|s| s.scene == scene) {
        match lines.iter_mut().find(|(f, _, r)| *f == s.family && *r == s.reason) {
            Some((_, knobs, _)) => knobs.push(&s.knob),
            None => lines.push((s.family.clone(), vec![&s.knob], &s.reason)),
        }
    }
    lines.into_iter().map(|(family, knobs, reason)| format!("{family} ({}): {reason}", knobs.join("; "))).collect()
}

/// The configuration that differs from a temporal one only by its reuse of last frame: the
/// adaptive method's base (whose full recompute it is: analytic, or hybrid), froxel without
/// history for froxel with history (the same grid).
pub(super) fn twin(family: &str) -> Option<&str> {
    match family {
        "adaptive-exact-inf" => Some("analytic"),
        "adaptive-exact-inf hybrid" => Some("hybrid"),
        f => f.strip_suffix(HISTORY_SUFFIX).filter(|f| f.starts_with("froxel")),
    }
}

/// Unreal's default froxel grid: r.VolumetricFog.GridPixelSize 16, r.VolumetricFog.GridSizeZ 64.
pub(super) const UNREAL_DEFAULT: (u32, u32) = (16, 64);
/// Godot 4's default grid (volumetric_fog/volume_size 64, volume_depth 64) in square tiles:
/// Godot sizes its grid by count, 64·r × 64/r columns with r = w / ((w + h) / 2), which at
/// 640×360 is 81×50 (7.9 × 7.2 px); 8 px tiles make 80×45.
pub(super) const GODOT_DEFAULT: (u32, u32) = (8, 64);
/// The history weight of the temporal froxel configurations (both engines' default).
const FROXEL_HISTORY: f32 = 0.9;
/// What a temporal froxel family's name adds to its twin's (`froxel 16 px history 0.9`).
const HISTORY_SUFFIX: &str = " history 0.9";
/// The froxel grids of the sweep: tiles of 16, 8 and 4 px, each at 32 to 256 slices (512 too
/// at 4 px, the finest).
const FROXEL_GRIDS: [(u32, u32); 13] = [
    (16, 32),
    (16, 64),
    (16, 128),
    (16, 256),
    (8, 32),
    (8, 64),
    (8, 128),
    (8, 256),
    (4, 32),
    (4, 64),
    (4, 128),
    (4, 256),
    (4, 512),
];
/// Frames a temporal froxel configuration renders of its first frame before it is measured, so
/// that its history is at steady state: at weight h = 0.9 an exponential history tends to
/// (1 + h) / (1 − h) = 19 effective samples, and after 20 frames (the first of four points)
/// holds 18.0 of them; no reset before measuring.
pub(super) const HISTORY_WARMUP: u32 = 20;

/// The knob of a froxel configuration: its slices, and the engine whose default it is.
fn froxel_knob(tile: u32, slices: u32) -> String {
    match (tile, slices) {
        UNREAL_DEFAULT => format!("{slices} slices (Unreal's default)"),
        GODOT_DEFAULT => format!("{slices} slices (≈ Godot's default)"),
        _ => format!("{slices} slices"),
    }
}

fn full_sweep(scene: &Scene, size: [u32; 2]) -> Vec<Config> {
    let step = scene.render.march_step;
    let mut out = Vec::new();
    let mut push = |family: &str, knob: String, side: Side, options: RenderOptions| {
        out.push(Config { family: family.to_string(), knob, side, options })
    };
    let stepped = |method: Method, m: f32| RenderOptions {
        march_step: Some(step * m),
        max_samples: Some(65536),
        ..RenderOptions::new(size, method)
    };
    for m in [0.5, 1.0, 2.0] {
        push("naive", format!("step {:.3} m", step * m), Side::Ours, stepped(Method::Naive, m));
    }
    // Every ray-marching method gets the scatter scales hybrid and analytic get (the same
    // depth-aware upsampler), so that a coarser grid is no advantage of ours alone.
    for (scale, label) in [(ScatterScale::Half, "×2"), (ScatterScale::Quarter, "×4")] {
        for m in [1.0, 2.0] {
            let options = RenderOptions { scatter_scale: scale, ..stepped(Method::Naive, m) };
            push(
                &format!("naive {label}"),
                format!("step {:.3} m, scale {}", step * m, scale.divisor()),
                Side::Ours,
                options,
            );
        }
    }
    for m in [0.5, 1.0, 2.0] {
        push("hybrid", format!("step {:.3} m", step * m), Side::Ours, stepped(Method::Hybrid, m));
    }
    for m in [1.0, 2.0, 4.0] {
        let options = RenderOptions { scatter_scale: ScatterScale::Half, ..stepped(Method::Hybrid, m) };
        push("hybrid ×2", format!("step {:.3} m, scale 2", step * m), Side::Ours, options);
    }
    for m in [1.0, 2.0] {
        let options = RenderOptions { scatter_scale: ScatterScale::Quarter, ..stepped(Method::Hybrid, m) };
        push("hybrid ×4", format!("step {:.3} m, scale 4", step * m), Side::Ours, options);
    }
    for scale in ScatterScale::ALL {
        // No march step: exact over the shadow map (hard comparison); the scale is its knob.
        let options = RenderOptions { scatter_scale: scale, ..RenderOptions::new(size, Method::Analytic) };
        push("analytic", format!("scale {}", scale.divisor()), Side::Ours, options);
    }
    for scale in ScatterScale::ALL {
        // Exact over the box-filtered (even 2×2 PCF) shadow map: four walks.
        let options = RenderOptions {
            scatter_scale: scale,
            shadow_filter: Some(ShadowFilter::Box),
            ..RenderOptions::new(size, Method::Analytic)
        };
        push("analytic box", format!("scale {}", scale.divisor()), Side::Ours, options);
    }
    for scale in ScatterScale::ALL {
        // The exact mask, never a forced full frame: bit-exact reuse of analytic (the default
        // base), at each of its scales.
        let options = RenderOptions {
            mask: MaskKind::Exact,
            reuse: Reuse::Never,
            base: Base::Analytic,
            scatter_scale: scale,
            ..RenderOptions::new(size, Method::Adaptive)
        };
        push("adaptive-exact-inf", format!("scale {}", scale.divisor()), Side::Ours, options);
    }
    // The thesis's pairing: bit-exact reuse of hybrid, at the scene's step.
    let options = RenderOptions {
        mask: MaskKind::Exact,
        reuse: Reuse::Never,
        base: Base::Hybrid,
        ..stepped(Method::Adaptive, 1.0)
    };
    push("adaptive-exact-inf hybrid", format!("step {step:.3} m"), Side::Ours, options);
    for steps in [32, 64, 128, 256] {
        let options = RenderOptions { raymarch_steps: steps, ..RenderOptions::new(size, Method::Raymarch) };
        push("raymarch", format!("{steps} steps"), Side::Peer, options);
    }
    for (scale, label) in [(ScatterScale::Half, "×2"), (ScatterScale::Quarter, "×4")] {
        for steps in [64, 128, 256] {
            let options = RenderOptions {
                raymarch_steps: steps,
                scatter_scale: scale,
                ..RenderOptions::new(size, Method::Raymarch)
            };
            push(
                &format!("raymarch {label}"),
                format!("{steps} steps, scale {}", scale.divisor()),
                Side::Peer,
                options,
            );
        }
    }
    // The grid in two dimensions: a family per froxel size, slices as its knob (the error is
    // depth-limited at small tiles, so one knob for both hid the better corners).
    for (tile, slices) in FROXEL_GRIDS {
        let froxel = FroxelOptions { tile, slices, ..FroxelOptions::default() };
        let options = RenderOptions { froxel, ..RenderOptions::new(size, Method::Froxel) };
        push(&format!("froxel {tile} px"), froxel_knob(tile, slices), Side::Peer, options);
    }
    // The engines' temporal configurations at their defaults: history weight 0.9 (Unreal's
    // r.VolumetricFog.HistoryWeight, Godot's temporal_reprojection_amount).
    for (tile, slices) in [UNREAL_DEFAULT, GODOT_DEFAULT] {
        let froxel = FroxelOptions { tile, slices, history: FROXEL_HISTORY, ..FroxelOptions::default() };
        let options = RenderOptions { froxel, ..RenderOptions::new(size, Method::Froxel) };
        push(&format!("froxel {tile} px{HISTORY_SUFFIX}"), froxel_knob(tile, slices), Side::Peer, options);
    }
    out
}

/// The reference's frames: `Lsctr` and the tone-mapped image.
struct Reference {
    lsctr: Vec<Vec<[f32; 3]>>,
    ldr: Vec<Vec<[u8; 4]>>,
}

/// Σ|a − r| / Σ|r| over the pixels `keep` selects (all: `None`) and the three channels.
pub(super) fn relative_l1(a: &[[f32; 3]], r: &[[f32; 3]], keep: Option<&[bool]>) -> f64 {
    let (mut err, mut sum) = (0.0, 0.0);
    for (i, (a, r)) in a.iter().zip(r).enumerate() {
        if keep.is_none_or(|k| k[i]) {
            for c in 0..3 {
                err += (a[c] as f64 - r[c] as f64).abs();
                sum += (r[c] as f64).abs();
            }
        }
    }
    if sum > 0.0 {
        err / sum
    } else {
        0.0
    }
}

/// Mean FLIP error of `test` against `reference` (sRGB, RGBA8) at the default viewing distance.
fn flip_mean(size: [u32; 2], reference: &[[u8; 4]], test: &[[u8; 4]]) -> f64 {
    let rgb = |px: &[[u8; 4]]| -> Vec<u8> { px.iter().flat_map(|p| [p[0], p[1], p[2]]).collect() };
    let r = nv_flip::FlipImageRgb8::with_data(size[0], size[1], &rgb(reference));
    let t = nv_flip::FlipImageRgb8::with_data(size[0], size[1], &rgb(test));
    let error = nv_flip::flip(r, t, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    nv_flip::FlipPool::from_image(&error).mean() as f64
}

/// Bit-wise change of the reference between two frames, per pixel.
fn changed(a: &[[f32; 3]], b: &[[f32; 3]]) -> Vec<bool> {
    a.iter().zip(b).map(|(a, b)| a.map(f32::to_bits) != b.map(f32::to_bits)).collect()
}

/// One measured configuration.
#[derive(Serialize, Clone)]
pub(super) struct ParetoRow {
    pub(super) scene: String,
    pub(super) family: String,
    pub(super) knob: String,
    pub(super) side: Side,
    pub(super) method: &'static str,
    pub(super) frame_ms_median: f64,
    /// Median GPU time per pass (ms), in frame order.
    pub(super) passes_ms: Vec<(String, f64)>,
    pub(super) lsctr_error_mean: f64,
    pub(super) lsctr_error_worst: f64,
    pub(super) flip_mean: f64,
    pub(super) flip_worst: f64,
    /// `None` with fewer than two frames or no unchanged pixel.
    pub(super) flicker: Option<f64>,
    /// `None` with fewer than two frames or no changed pixel.
    pub(super) ghosting: Option<f64>,
    /// No other configuration of the scene is both faster and more accurate (`Lsctr` error).
    pub(super) pareto: bool,
}

/// A scene's reference and its convergence figure.
#[derive(Serialize, Clone)]
pub(super) struct SceneReference {
    pub(super) scene: String,
    pub(super) step_m: f32,
    /// `naive` at step / 8 against step / 16 on the first frame (relative L1 of `Lsctr`).
    pub(super) convergence: f64,
    pub(super) frame_ms_median: f64,
}

fn render_reference(
    ctx: &GpuContext,
    scene: &Scene,
    size: [u32; 2],
    frames: u32,
    bar: &ProgressBar,
) -> anyhow::Result<(Reference, SceneReference)> {
    let step = scene.render.march_step;
    let at = |divisor: f32| RenderOptions {
        march_step: Some(step / divisor),
        max_samples: Some(65536),
        ..RenderOptions::new(size, Method::Naive)
    };
    let mut r = Renderer::new(ctx, scene, at(16.0))?;
    let (mut lsctr, mut ldr, mut times) = (Vec::new(), Vec::new(), Vec::new());
    for index in 0..frames {
        bar.set_message(format!("{} reference frame {index}", scene.name));
        times.push(r.render(ctx, scene, index)?.frame_ms);
        lsctr.push(r.read_lsctr(ctx)?);
        ldr.push(r.read_ldr(ctx)?);
        bar.inc(1);
    }
    let mut eighth = Renderer::new(ctx, scene, at(8.0))?;
    eighth.render(ctx, scene, 0)?;
    let convergence = relative_l1(&eighth.read_lsctr(ctx)?, &lsctr[0], None);
    bar.inc(1);
    let summary = SceneReference {
        scene: scene.name.clone(),
        step_m: step / 16.0,
        convergence,
        frame_ms_median: median_p95(&times).0,
    };
    Ok((Reference { lsctr, ldr }, summary))
}

/// Renders `config` (warm-up frames, history reset, then frames `0..frames`; a temporal froxel
/// configuration renders frame 0 [`HISTORY_WARMUP`] times instead, keeping its history) and
/// measures it against `reference`.
#[allow(clippy::too_many_arguments)]
fn measure(
    ctx: &GpuContext,
    scene: &Scene,
    config: &Config,
    reference: &Reference,
    size: [u32; 2],
    warmup: u32,
    frames: u32,
    bar: &ProgressBar,
) -> anyhow::Result<ParetoRow> {
    let mut r = Renderer::new(ctx, scene, config.options)
        .with_context(|| format!("{} {} {}", scene.name, config.family, config.knob))?;
    if config.options.method == Method::Froxel && config.options.froxel.history > 0.0 {
        // The engines' history at steady state: the first frame over and over, no reset.
        for _ in 0..warmup.max(HISTORY_WARMUP) {
            r.render(ctx, scene, 0)?;
        }
        bar.inc(warmup as u64);
    } else {
        for index in 0..warmup {
            r.render(ctx, scene, index)?;
            bar.inc(1);
        }
        r.reset_history();
    }
    let (mut times, mut passes, mut errors, mut flips) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut flicker, mut flicker_sum) = (0.0, 0.0);
    let (mut ghost_err, mut ghost_sum) = (0.0, 0.0);
    let mut previous: Option<Vec<[f32; 3]>> = None;
    for index in 0..frames as usize {
        let t = r.render(ctx, scene, index as u32)?;
        times.push(t.frame_ms);
        passes.push(t.passes_ms);
        let lsctr = r.read_lsctr(ctx)?;
        let ldr = r.read_ldr(ctx)?;
        let truth = &reference.lsctr[index];
        errors.push(relative_l1(&lsctr, truth, None));
        flips.push(flip_mean(size, &reference.ldr[index], &ldr));
        if let Some(prev) = &previous {
            let moved = changed(&reference.lsctr[index - 1], truth);
            for (i, m) in moved.iter().enumerate() {
                for c in 0..3 {
                    if *m {
                        ghost_err += (lsctr[i][c] as f64 - truth[i][c] as f64).abs();
                        ghost_sum += truth[i][c] as f64;
                    } else {
                        flicker += (lsctr[i][c] as f64 - prev[i][c] as f64).abs();
                        flicker_sum += truth[i][c] as f64;
                    }
                }
            }
        }
        previous = Some(lsctr);
        bar.inc(1);
    }
    let names: Vec<&'static str> = passes.iter().flatten().map(|(n, _)| *n).fold(Vec::new(), |mut v, n| {
        if !v.contains(&n) {
            v.push(n);
        }
        v
    });
    let passes_ms = names
        .iter()
        .map(|n| {
            let v: Vec<f64> = passes.iter().filter_map(|p| p.iter().find(|(m, _)| m == n).map(|(_, t)| *t)).collect();
            (n.to_string(), median_p95(&v).0)
        })
        .collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let worst = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    Ok(ParetoRow {
        scene: scene.name.clone(),
        family: config.family.clone(),
        knob: config.knob.clone(),
        side: config.side,
        method: config.options.method.name(),
        frame_ms_median: median_p95(&times).0,
        passes_ms,
        lsctr_error_mean: mean(&errors),
        lsctr_error_worst: worst(&errors),
        flip_mean: mean(&flips),
        flip_worst: worst(&flips),
        flicker: (flicker_sum > 0.0).then(|| flicker / flicker_sum),
        ghosting: (ghost_sum > 0.0).then(|| ghost_err / ghost_sum),
        pareto: false,
    })
}

/// Marks the rows no other row beats on both frame time and `Lsctr` error (ties kept).
pub(super) fn mark_pareto(rows: &mut [ParetoRow]) {
    let points: Vec<(f64, f64)> = rows.iter().map(|r| (r.frame_ms_median, r.lsctr_error_mean)).collect();
    for (i, row) in rows.iter_mut().enumerate() {
        let (t, e) = points[i];
        row.pareto =
            !points.iter().enumerate().any(|(j, &(tj, ej))| j != i && tj <= t && ej <= e && (tj < t || ej < e));
    }
}

/// Frames rendered per scene (for the progress bar).
pub(super) fn frames_per_scene(configs: usize, warmup: u32, frames: u32) -> u64 {
    frames as u64 + 1 + configs as u64 * (warmup + frames) as u64
}

/// What the whole run measured.
#[derive(Serialize)]
pub(super) struct ParetoRun {
    pub(super) adapter: crepuscular::gpu::AdapterSummary,
    pub(super) size: [u32; 2],
    pub(super) frames: u32,
    pub(super) warmup: u32,
    pub(super) wall_s: f64,
    pub(super) references: Vec<SceneReference>,
    pub(super) results: Vec<ParetoRow>,
    /// The configurations left out because the scene's light or medium rules them out.
    pub(super) skipped: Vec<Skipped>,
}

/// Measures every scene: reference, then the sweep; `after_scene` gets the rows so far.
#[allow(clippy::too_many_arguments)]
pub(super) fn run(
    ctx: &GpuContext,
    scenes: &[Scene],
    size: [u32; 2],
    temporal_only: bool,
    warmup: u32,
    frames: u32,
    bar: &ProgressBar,
    mut after_scene: impl FnMut(&[SceneReference], &[ParetoRow]) -> anyhow::Result<()>,
) -> anyhow::Result<ParetoRun> {
    let started = Instant::now();
    let (mut references, mut results, mut all_skipped) = (Vec::new(), Vec::new(), Vec::new());
    for scene in scenes {
        let (configs, skipped) = sweep(scene, size, temporal_only);
        for line in skipped_lines(&skipped, &scene.name) {
            note!("{}: skipped {line}", scene.name);
        }
        all_skipped.extend(skipped);
        let frames = frames.min(scene.timeline.frames).max(1);
        let t = Instant::now();
        let (reference, summary) = render_reference(ctx, scene, size, frames, bar)?;
        note!(
            "{}: reference (naive, step {:.4} m) {:.1} s; step/8 against it {:.4} %",
            scene.name,
            summary.step_m,
            t.elapsed().as_secs_f64(),
            summary.convergence * 100.0
        );
        references.push(summary);
        let mut rows = Vec::new();
        for config in configs {
            bar.set_message(format!("{} {} {}", scene.name, config.family, config.knob));
            let row = measure(ctx, scene, &config, &reference, size, warmup, frames, bar)?;
            note!(
                "{} {} {}: {:.1} ms, Lsctr error {:.3} % (worst {:.3} %), FLIP {:.4}",
                row.scene,
                row.family,
                row.knob,
                row.frame_ms_median,
                row.lsctr_error_mean * 100.0,
                row.lsctr_error_worst * 100.0,
                row.flip_mean
            );
            rows.push(row);
        }
        mark_pareto(&mut rows);
        results.extend(rows);
        after_scene(&references, &results)?;
    }
    Ok(ParetoRun {
        adapter: ctx.adapter.clone(),
        size,
        frames,
        warmup,
        wall_s: started.elapsed().as_secs_f64(),
        references,
        results,
        skipped: all_skipped,
    })
}

#[cfg(test)]
mod tests;
