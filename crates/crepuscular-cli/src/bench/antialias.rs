//! `bench --antialias 1,2,4,8`: what anti-aliased edges (`Renderer::with_antialias`,
//! docs/ALGORITHM.md "Anti-aliased edges") cost, per scene and samples per pixel side: the
//! frame's median time, its ratio to one sample, and the median GPU time of each pass the
//! antialiasing adds (the samples' surface pass, the edge classification, the edges' and the
//! glows' in-scattering, the composite that averages the samples). Writes `antialias.json` and
//! `antialias.md`.
//!
//! Timing as the matrix's (`mod.rs`): each cell its own [`Renderer`] (the scene's method is
//! `analytic`, whose frame is the same work every frame), `--warmup` frames discarded, then
//! frames `0..frames` timed by wall time with the GPU finished; the median.

use std::path::Path;

use crepuscular::gpu::GpuContext;
use crepuscular::image::write_atomic;
use crepuscular::renderer::{Method, RenderOptions, Renderer};
use crepuscular::scene::Scene;
use indicatif::ProgressBar;
use serde::Serialize;

/// The passes that antialiasing adds or changes, by their labels in the frame statistics.
pub(super) const PASSES: [&str; 6] =
    ["surface", "surface samples", "edge classify", "edge scatter", "glow", "composite"];

/// One scene at one factor.
#[derive(Serialize)]
pub(super) struct AntialiasRow {
    scene: String,
    /// Samples per pixel side.
    factor: u32,
    frame_ms_median: f64,
    /// Against the same scene's first factor (1 when the list starts at 1).
    vs_first: f64,
    /// Median GPU time of each of [`PASSES`] (ms; summed over the lights per frame); `None`
    /// for a pass no frame recorded (the antialiasing's own without it).
    passes_ms: Vec<(String, Option<f64>)>,
}

#[derive(Serialize)]
pub(super) struct AntialiasRun {
    adapter: crepuscular::gpu::AdapterSummary,
    size: [u32; 2],
    frames: u32,
    warmup: u32,
    results: Vec<AntialiasRow>,
}

/// Frames the run renders, for the progress bar.
pub(super) fn total_frames(scenes: usize, factors: &[u32], warmup: u32, frames: u32) -> u64 {
    (scenes * factors.len()) as u64 * (warmup + frames) as u64
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

pub(super) fn run(
    ctx: &GpuContext,
    scenes: &[Scene],
    factors: &[u32],
    size: [u32; 2],
    warmup: u32,
    frames: u32,
    bar: &ProgressBar,
) -> anyhow::Result<AntialiasRun> {
    let mut results: Vec<AntialiasRow> = Vec::new();
    for scene in scenes {
        for &factor in factors {
            bar.set_message(format!("{}, {factor}×{factor}", scene.name));
            let options = RenderOptions::new(size, Method::Analytic);
            let mut renderer =
                Renderer::new(ctx, scene, options)?.with_antialias(&ctx.device, &ctx.queue, scene, factor)?;
            let last = scene.timeline.frames.max(1);
            for k in 0..warmup {
                renderer.render(ctx, scene, k % last)?;
                bar.inc(1);
            }
            let mut wall = Vec::new();
            let mut passes: Vec<Vec<f64>> = vec![Vec::new(); PASSES.len()];
            let mut recorded = [false; PASSES.len()];
            for k in 0..frames {
                let t = renderer.render(ctx, scene, (warmup + k) % last)?;
                bar.inc(1);
                wall.push(t.frame_ms);
                for (i, label) in PASSES.iter().enumerate() {
                    let times: Vec<f64> = t.passes_ms.iter().filter(|(l, _)| l == label).map(|(_, ms)| *ms).collect();
                    recorded[i] |= !times.is_empty();
                    passes[i].push(times.iter().sum());
                }
            }
            let frame_ms_median = median(wall);
            let first = results.iter().find(|r| r.scene == scene.name).map_or(frame_ms_median, |r| r.frame_ms_median);
            results.push(AntialiasRow {
                scene: scene.name.clone(),
                factor,
                frame_ms_median,
                vs_first: frame_ms_median / first,
                passes_ms: PASSES
                    .iter()
                    .zip(passes)
                    .zip(recorded)
                    .map(|((l, v), r)| (l.to_string(), r.then(|| median(v))))
                    .collect(),
            });
        }
    }
    Ok(AntialiasRun { adapter: ctx.adapter.clone(), size, frames, warmup, results })
}

pub(super) fn markdown(run: &AntialiasRun) -> String {
    let mut md = format!(
        "# Anti-aliased edges: cost\n\n{} ({}), {}x{}, analytic, {} frames after {} warm-up; medians (ms). \
         Error against a 16×16-supersampled render: tests/antialias.rs.\n\n| scene | k×k | frame | × k = first |",
        run.adapter.name, run.adapter.backend, run.size[0], run.size[1], run.frames, run.warmup
    );
    for p in PASSES {
        md.push_str(&format!(" {p} |"));
    }
    md.push_str(&format!("\n|---|---|---|---|{}\n", "---|".repeat(PASSES.len())));
    for r in &run.results {
        md.push_str(&format!(
            "| {} | {}×{} | {:.1} | {:.2} |",
            r.scene, r.factor, r.factor, r.frame_ms_median, r.vs_first
        ));
        for (_, ms) in &r.passes_ms {
            md.push_str(&ms.map_or(" – |".to_string(), |ms| format!(" {ms:.1} |")));
        }
        md.push('\n');
    }
    md
}

pub(super) fn write(dir: &Path, run: &AntialiasRun) -> anyhow::Result<()> {
    write_atomic(&dir.join("antialias.json"), serde_json::to_string_pretty(run)?.as_bytes())?;
    write_atomic(&dir.join("antialias.md"), markdown(run).as_bytes())?;
    Ok(())
}
