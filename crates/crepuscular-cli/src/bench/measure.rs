//! Measuring: the full-recompute references, and the timed cells of the matrix and of Figure 5.2,
//! each with its own [`Renderer`] (warm-up, history reset, timed frames `0..frames`, every
//! adaptive frame compared bit-wise with the reference, [`compare_bits`]).
//!
//! No paper: command-line plumbing.

use std::time::Instant;

use crepuscular::compare::compare_bits;
use crepuscular::gpu::GpuContext;
use crepuscular::renderer::{Base, Method, RenderOptions, Renderer};
use crepuscular::scene::Scene;
use crepuscular::{MaskKind, Reuse, ScatterScale};
use indicatif::ProgressBar;

use crate::console::shown;

use super::args::{mask_kind, MethodSpec, Plan, DEFAULT_REUSE, FIGURE52_REUSE};
use super::rows::{summarize, Figure52Row, Row};

/// What one timed frame cost and did.
pub(super) struct FrameRecord {
    pub(super) frame_ms: f64,
    pub(super) passes_ms: Vec<(&'static str, f64)>,
    pub(super) coverage: f64,
    pub(super) tile_coverage: f64,
    pub(super) full: bool,
    pub(super) arm: &'static str,
    pub(super) differing_pixels: Option<usize>,
    pub(super) max_abs_diff: Option<f64>,
}

/// The full recompute of frames `0..frames` of one scene at one scale: `Lsctr` on the
/// scattering grid per frame, and the true change per frame (`None` for the first).
pub(super) struct Reference {
    pub(super) scene: String,
    pub(super) scale: u32,
    /// The adaptive cells' base method it is the full recompute of.
    pub(super) base: Base,
    pub(super) scatter: Vec<Vec<[f32; 3]>>,
    pub(super) true_change: Vec<Option<f64>>,
}

impl Reference {
    pub(super) fn true_change_mean(&self) -> Option<f64> {
        let v: Vec<f64> = self.true_change.iter().flatten().copied().collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    }
}

/// Renders the reference of `scene` at `scale` over `base` (adaptive path, every tile every
/// frame).
fn render_reference(
    ctx: &GpuContext,
    scene: &Scene,
    size: [u32; 2],
    (scale, base): (u32, Base),
    frames: u32,
    bar: &ProgressBar,
) -> anyhow::Result<Reference> {
    bar.set_message(format!(
        "{} / reference (full recompute over {}) / scale {scale}",
        shown(&scene.name),
        base.name()
    ));
    let options = RenderOptions {
        scatter_scale: ScatterScale::from_divisor(scale)?,
        reuse: Reuse::ALWAYS,
        base,
        ..RenderOptions::new(size, Method::Adaptive)
    };
    let mut renderer = Renderer::new(ctx, scene, options)?;
    let mut scatter: Vec<Vec<[f32; 3]>> = Vec::with_capacity(frames as usize);
    let mut true_change = Vec::with_capacity(frames as usize);
    for index in 0..frames {
        renderer.render(ctx, scene, index)?;
        let now = renderer.read_scatter(ctx)?;
        true_change
            .push(scatter.last().map(|prev| compare_bits(prev, &now).differing as f64 / now.len().max(1) as f64));
        scatter.push(now);
        bar.inc(1);
    }
    Ok(Reference { scene: scene.name.clone(), scale, base, scatter, true_change })
}

/// Times one cell: warm-up, history reset, frames `0..frames`; compares against `reference`.
fn run_cell(
    ctx: &GpuContext,
    scene: &Scene,
    options: RenderOptions,
    warmup: u32,
    frames: u32,
    reference: Option<&Reference>,
    bar: &ProgressBar,
) -> anyhow::Result<Vec<FrameRecord>> {
    let mut cells = run_cells(ctx, scene, &[(options, reference)], warmup, frames, bar)?;
    Ok(cells.pop().map(|(records, _)| records).unwrap_or_default())
}

/// Times cells of one scene side by side, each with its own renderer and its `reference`:
/// warm-up frame by frame in turn, every history reset, then timed frames `0..frames` in turn
/// (frame i of every cell before frame i + 1). Returns per cell its records and the seconds
/// it took (its own frames and checks).
fn run_cells(
    ctx: &GpuContext,
    scene: &Scene,
    cells: &[(RenderOptions, Option<&Reference>)],
    warmup: u32,
    frames: u32,
    bar: &ProgressBar,
) -> anyhow::Result<Vec<(Vec<FrameRecord>, f64)>> {
    let mut renderers = Vec::with_capacity(cells.len());
    let mut seconds = vec![0.0; cells.len()];
    for (k, (options, _)) in cells.iter().enumerate() {
        let t = Instant::now();
        renderers.push(Renderer::new(ctx, scene, *options)?);
        seconds[k] += t.elapsed().as_secs_f64();
    }
    for index in 0..warmup {
        for (k, renderer) in renderers.iter_mut().enumerate() {
            let t = Instant::now();
            renderer.render(ctx, scene, index)?;
            seconds[k] += t.elapsed().as_secs_f64();
            bar.inc(1);
        }
    }
    renderers.iter_mut().for_each(Renderer::reset_history);
    let mut records: Vec<Vec<FrameRecord>> = cells.iter().map(|_| Vec::with_capacity(frames as usize)).collect();
    for index in 0..frames {
        for (k, renderer) in renderers.iter_mut().enumerate() {
            let started = Instant::now();
            let t = renderer.render(ctx, scene, index)?;
            let (differing_pixels, max_abs_diff) = match cells[k].1 {
                Some(r) => {
                    let diff = compare_bits(&renderer.read_scatter(ctx)?, &r.scatter[index as usize]);
                    (Some(diff.differing), Some(diff.max_abs))
                }
                None => (None, None),
            };
            seconds[k] += started.elapsed().as_secs_f64();
            records[k].push(FrameRecord {
                frame_ms: t.frame_ms,
                passes_ms: t.passes_ms,
                coverage: t.coverage,
                tile_coverage: t.tile_coverage,
                full: t.full,
                arm: t.arm.name(),
                differing_pixels,
                max_abs_diff,
            });
            bar.inc(1);
        }
    }
    Ok(records.into_iter().zip(seconds).collect())
}

/// The bench's reused frame number (`None`: never) as the library's type.
fn reuse_of(n: Option<u32>) -> crepuscular::Result<Reuse> {
    n.map_or(Ok(Reuse::Never), Reuse::every)
}

/// A progress line above the bar, or on stderr when the bar is hidden (not a terminal).
fn say(bar: &ProgressBar, line: String) {
    if bar.is_hidden() {
        note!("{line}");
    } else {
        bar.println(crate::console::escape_keeping_newlines(&line));
    }
}

/// Measures the cells of `plan` in order, rendering each reference before the first cell that
/// needs it; `after_cell` gets the rows so far after every cell. Returns the rows and, when
/// Figure 5.2 can reuse it, dragon's reference at scale 1.
pub(super) fn matrix(
    ctx: &GpuContext,
    plan: &Plan,
    bar: &ProgressBar,
    mut after_cell: impl FnMut(&[Row]) -> anyhow::Result<()>,
) -> anyhow::Result<(Vec<Row>, Option<Reference>)> {
    let mut rows: Vec<Row> = Vec::new();
    let mut kept_reference: Option<Reference> = None;
    // The references of the current scene and scale, one per base method checked.
    let mut references: Vec<Reference> = Vec::new();
    // Cells run one by one, or with --interleave the cells of one scene and scale together
    // (the plan lists them next to each other).
    let groups: Vec<&[super::args::Cell]> = if plan.interleave {
        plan.cells.chunk_by(|a, b| a.scene == b.scene && a.scale == b.scale).collect()
    } else {
        plan.cells.chunks(1).collect()
    };
    for group in groups {
        let (scene_index, scale) = (group[0].scene, group[0].scale);
        let scene = &plan.scenes[scene_index];
        let frames = plan.frames_of(scene);
        if references.first().is_some_and(|r| r.scene != scene.name || r.scale != scale) {
            // Figure 5.2 reuses dragon's reference at scale 1 over hybrid.
            for old in references.drain(..) {
                if plan.is_figure_reference(&old.scene, old.scale, old.base) {
                    kept_reference = Some(old);
                }
            }
        }
        for cell in group.iter().filter(|c| plan.check && c.spec.is_adaptive()) {
            if references.iter().any(|r| r.base == cell.spec.base) {
                continue;
            }
            let t = Instant::now();
            let r = render_reference(ctx, scene, plan.size, (scale, cell.spec.base), frames, bar)?;
            say(
                bar,
                format!(
                    "{} reference scale {} over {}: {} frames in {:.1} s",
                    scene.name,
                    scale,
                    cell.spec.base.name(),
                    frames,
                    t.elapsed().as_secs_f64()
                ),
            );
            references.push(r);
        }
        let labels: Vec<String> = group.iter().map(|c| c.spec.label()).collect();
        bar.set_message(format!("{} / {} / scale {}", shown(&scene.name), labels.join(", "), scale));
        let mut cells = Vec::with_capacity(group.len());
        for cell in group {
            let options = RenderOptions {
                scatter_scale: ScatterScale::from_divisor(cell.scale)?,
                mask: cell.spec.mask.and_then(mask_kind).unwrap_or(MaskKind::Exact),
                reuse: reuse_of(if cell.spec.is_adaptive() { cell.spec.reuse } else { Some(DEFAULT_REUSE) })?,
                fallback_coverage: plan.fallback,
                precision: plan.precision,
                base: cell.spec.base,
                shadow_filter: cell.spec.filter,
                ..RenderOptions::new(plan.size, cell.spec.method)
            };
            let used_ref = if plan.check && cell.spec.is_adaptive() {
                references.iter().find(|r| r.base == cell.spec.base)
            } else {
                None
            };
            cells.push((options, used_ref));
        }
        let measured = run_cells(ctx, scene, &cells, plan.warmup, frames, bar)?;
        for ((cell, (records, wall_s)), (_, used_ref)) in group.iter().zip(measured).zip(&cells) {
            let row = summarize(&scene.name, &cell.spec, cell.scale, &records, *used_ref, wall_s);
            say(
                bar,
                format!(
                    "{} {} scale {}: median {:.1} ms ({:.2} fps), coverage {:.1} %{}, cell {:.1} s",
                    row.scene,
                    row.variant,
                    row.scatter_scale,
                    row.frame_ms_median,
                    row.fps,
                    row.coverage_mean * 100.0,
                    row.differing_pixels_max.map(|d| format!(", differing pixels max {d}")).unwrap_or_default(),
                    row.wall_s
                ),
            );
            rows.push(row);
        }
        after_cell(&rows)?;
    }
    for r in references {
        if plan.is_figure_reference(&r.scene, r.scale, r.base) {
            kept_reference = Some(r);
        }
    }
    Ok((rows, kept_reference))
}

/// Figure 5.2: frame rate against N on dragon at scale 1, per mask, without the fallback (as
/// the thesis ran it); `reference` is dragon's at scale 1 when the matrix rendered it.
pub(super) fn figure52(
    ctx: &GpuContext,
    plan: &Plan,
    reference: Option<Reference>,
    bar: &ProgressBar,
) -> anyhow::Result<Vec<Figure52Row>> {
    let mut figure = Vec::new();
    let Some(scene) = plan.figure() else { return Ok(figure) };
    let frames = plan.frames_of(scene);
    let reference = match (plan.check, reference) {
        (false, _) => None,
        (true, Some(r)) => Some(r),
        (true, None) => Some(render_reference(ctx, scene, plan.size, (1, Base::Hybrid), frames, bar)?),
    };
    for &mask in &plan.figure_masks {
        for &reuse in &FIGURE52_REUSE {
            let spec =
                MethodSpec { method: Method::Adaptive, base: Base::Hybrid, mask: Some(mask), reuse, filter: None };
            bar.set_message(format!("figure 5.2: {} / {} / scale 1", shown(&scene.name), spec.label()));
            let options = RenderOptions {
                base: spec.base,
                mask: mask_kind(mask).unwrap_or(MaskKind::Exact),
                reuse: reuse_of(reuse)?,
                fallback_coverage: 2.0,
                ..RenderOptions::new(plan.size, Method::Adaptive)
            };
            let records = run_cell(ctx, scene, options, plan.warmup, frames, reference.as_ref(), bar)?;
            let row = summarize(&scene.name, &spec, 1, &records, reference.as_ref(), 0.0);
            figure.push(Figure52Row {
                mask,
                reuse: spec.reuse_json(),
                fps: row.fps,
                frame_ms_median: row.frame_ms_median,
                coverage_mean: row.coverage_mean,
                differing_pixels_max: row.differing_pixels_max,
            });
        }
    }
    Ok(figure)
}
