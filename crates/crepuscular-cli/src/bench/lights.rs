//! `bench --lights 1,2,4,8,16`: frame time and per-pass time against the number of lights, in
//! a street of lamps where each lamp lights a small part of the view (narrow spots and a few
//! point lamps in a fog box, boxes and balls moving through the cones, the second lamp
//! swinging), the first `n` of its 16 lamps for each count. Writes `lights.json`, `lights.md`,
//! `lights.png` (frame time against lights, one line per method, both axes log scale) and
//! `lights-<n>.png` (the last timed frame of `analytic` at each count).
//!
//! Timing as the matrix's (`mod.rs`): each cell its own [`Renderer`], `--warmup` frames
//! discarded, then frames `0..frames` timed by wall time with the GPU finished; the median.

use std::path::Path;

use crepuscular::gpu::GpuContext;
use crepuscular::image::{write_atomic, write_png};
use crepuscular::renderer::{Base, Method, RenderOptions, Renderer, Reuse};
use crepuscular::scene::shapes::Shape;
use crepuscular::scene::{Camera, Light, Medium, Motion, Object, Scene, SceneLight};
use crepuscular::MaskKind;
use glam::Vec3;
use indicatif::ProgressBar;
use plotters::prelude::*;
use serde::Serialize;

use super::chart::{draw, font, legend, titled, Entry, Image, BLACK_TEXT, GRID, PALETTE};

/// The most lamps the street has.
pub(super) const MAX_LAMPS: usize = 16;

/// The street with its first `n` lamps (`n ≤ MAX_LAMPS`), seen at `size`.
pub(super) fn lamp_street(n: usize, size: [u32; 2]) -> Scene {
    let camera = Camera::look_at(Vec3::new(0.0, 2.2, 6.0), Vec3::new(0.0, 1.6, -10.0), 60.0, size);
    let medium = Medium::isotropic(Vec3::splat(0.02), Vec3::splat(0.12))
        .in_box(Vec3::new(-8.0, 0.0, -30.0), Vec3::new(8.0, 7.0, 8.0));
    let lamp = |i: usize| -> Light {
        // Two rows, 3 m apart along the street, alternating sides, every fourth a point lamp.
        let side = if i.is_multiple_of(2) { -3.0 } else { 3.0 };
        let z = 2.0 - 3.0 * (i / 2) as f32;
        let warm = Vec3::new(1.0, 0.75, 0.45);
        let cold = Vec3::new(0.5, 0.7, 1.0);
        let colour = if (i / 2).is_multiple_of(2) { warm } else { cold };
        let position = Vec3::new(side, 5.0, z);
        if i % 4 == 3 {
            Light::point(position, colour * 6.0).with_shadow_map_size(256)
        } else {
            Light::spot(position, Vec3::new(side * 0.7, 0.0, z), 18.0, colour * 40.0).with_shadow_map_size(512)
        }
    };
    let mut scene = Scene::new(format!("lamp-street-{n}"), camera, lamp(0), medium).with_march_step(0.1);
    scene.lights = (0..n).map(|i| SceneLight::from(lamp(i))).collect();
    // The second lamp swings about a point above it, 20°/s (one lamp alone stays still).
    if let Some(l) = scene.lights.get_mut(1) {
        l.motion = Some(Motion::Spin { axis: Vec3::Z, deg_per_s: 20.0, pivot: l.light.position + Vec3::Y });
    }
    scene = scene.with_object(
        Object::new("ground", Shape::Box { size: Vec3::new(16.0, 0.2, 38.0) }).at(Vec3::new(0.0, -0.1, -11.0)),
    );
    for k in 0..8 {
        let z = 1.0 - 3.0 * k as f32;
        let x = if k % 2 == 0 { -1.6 } else { 1.6 };
        scene = scene
            .with_object(Object::new("post", Shape::Box { size: Vec3::new(0.3, 3.0, 0.3) }).at(Vec3::new(x, 1.5, z)));
        scene = scene.with_object(
            Object::new("ball", Shape::Sphere { radius: 0.35, segments: 20, rings: 10 })
                .at(Vec3::new(-x, 1.2, z - 1.5))
                .moving(Motion::Linear { velocity: Vec3::new(x * 0.8, 0.0, 0.0), duration_s: 1.5 }),
        );
    }
    scene
}

/// The methods timed: the exact methods and adaptive (exact mask, reuse never) over each, and
/// analytic without the per-light culling (the same bits) for its gain.
fn methods(size: [u32; 2]) -> Vec<(&'static str, RenderOptions)> {
    let adaptive = |base| RenderOptions {
        base,
        mask: MaskKind::Exact,
        reuse: Reuse::Never,
        ..RenderOptions::new(size, Method::Adaptive)
    };
    vec![
        ("hybrid", RenderOptions::new(size, Method::Hybrid)),
        ("adaptive over hybrid", adaptive(Base::Hybrid)),
        ("analytic", RenderOptions::new(size, Method::Analytic)),
        ("adaptive over analytic", adaptive(Base::Analytic)),
        ("analytic, no culling", RenderOptions { cull_lights: false, ..RenderOptions::new(size, Method::Analytic) }),
    ]
}

/// One cell: a method at a light count.
#[derive(Serialize)]
pub(super) struct LightsRow {
    pub(super) method: String,
    pub(super) lights: usize,
    pub(super) frame_ms_median: f64,
    /// The median against the same method's at one light.
    pub(super) vs_one_light: f64,
    /// Mean fraction of the scattering pixels recomputed (1 for the exact methods).
    pub(super) coverage_mean: f64,
    /// Median GPU time per pass label (timestamp queries; empty without them).
    pub(super) passes_ms: Vec<(String, f64)>,
}

/// The run.
#[derive(Serialize)]
pub(super) struct LightsRun {
    pub(super) adapter: crepuscular::AdapterSummary,
    pub(super) size: [u32; 2],
    pub(super) frames: u32,
    pub(super) warmup: u32,
    pub(super) results: Vec<LightsRow>,
    /// `analytic`'s last timed frame at each light count (sRGB).
    #[serde(skip)]
    pub(super) images: Vec<(usize, Vec<[u8; 4]>)>,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    v[v.len() / 2]
}

/// Frames rendered by [`run`] (for the progress bar).
pub(super) fn total_frames(counts: &[usize], warmup: u32, frames: u32) -> u64 {
    (counts.len() * methods([1, 1]).len()) as u64 * (warmup + frames) as u64
}

/// Times every method at every light count of `counts`.
pub(super) fn run(
    ctx: &GpuContext,
    counts: &[usize],
    size: [u32; 2],
    warmup: u32,
    frames: u32,
    bar: &ProgressBar,
) -> anyhow::Result<LightsRun> {
    let mut results: Vec<LightsRow> = Vec::new();
    let mut images = Vec::new();
    for &n in counts {
        let scene = lamp_street(n, size);
        for (name, options) in methods(size) {
            bar.set_message(format!("{name}, {n} lights"));
            let mut renderer = Renderer::new(ctx, &scene, options)?;
            for k in 0..warmup {
                renderer.render(ctx, &scene, k)?;
                bar.inc(1);
            }
            renderer.reset_history();
            let (mut wall, mut coverage) = (Vec::new(), Vec::new());
            let mut passes: Vec<(String, Vec<f64>)> = Vec::new();
            for k in 0..frames {
                let t = renderer.render(ctx, &scene, warmup + k)?;
                bar.inc(1);
                wall.push(t.frame_ms);
                coverage.push(t.coverage);
                let mut summed: Vec<(&str, f64)> = Vec::new();
                for (label, ms) in &t.passes_ms {
                    match summed.iter_mut().find(|(l, _)| l == label) {
                        Some(e) => e.1 += ms,
                        None => summed.push((label, *ms)),
                    }
                }
                for (label, ms) in summed {
                    match passes.iter_mut().find(|(l, _)| l == label) {
                        Some(e) => e.1.push(ms),
                        None => passes.push((label.to_string(), vec![ms])),
                    }
                }
            }
            if name == "analytic" {
                let ldr = renderer.read_ldr(ctx)?;
                images.push((n, ldr));
            }
            let frame_ms_median = median(wall);
            let one = results.iter().find(|r| r.method == name && r.lights == counts[0]).map(|r| r.frame_ms_median);
            results.push(LightsRow {
                method: name.to_string(),
                lights: n,
                frame_ms_median,
                vs_one_light: frame_ms_median / one.unwrap_or(frame_ms_median),
                coverage_mean: coverage.iter().sum::<f64>() / coverage.len().max(1) as f64,
                passes_ms: passes.into_iter().map(|(l, v)| (l, median(v))).collect(),
            });
        }
    }
    Ok(LightsRun { adapter: ctx.adapter.clone(), size, frames, warmup, results, images })
}

/// `lights.md`: per method, the median frame time at each light count, its ratio to one light,
/// and adaptive's against its base.
pub(super) fn markdown(run: &LightsRun) -> String {
    let mut s = format!(
        "# Frame time against the number of lights\n\n{}x{}, lamp street (each lamp lights a small part of the \
         view; the first swings, balls move), {} timed frames after {} warm-up per cell, on {} ({}).\n\n",
        run.size[0], run.size[1], run.frames, run.warmup, run.adapter.name, run.adapter.backend
    );
    s += "| method | lights | median frame (ms) | × its 1-light frame | × its base | coverage |\n|---|---:|---:|---:|---:|---:|\n";
    for r in &run.results {
        let base = r.method.strip_prefix("adaptive over ").and_then(|b| {
            run.results
                .iter()
                .find(|q| q.method == b && q.lights == r.lights)
                .map(|q| q.frame_ms_median / r.frame_ms_median)
        });
        s += &format!(
            "| {} | {} | {:.1} | {:.2} | {} | {:.1} % |\n",
            r.method,
            r.lights,
            r.frame_ms_median,
            r.vs_one_light,
            base.map_or("—".to_string(), |b| format!("{b:.2} (speed-up)")),
            100.0 * r.coverage_mean
        );
    }
    s += "\nPer-pass median GPU time (ms), summed over the lights:\n\n";
    for r in &run.results {
        let passes: Vec<String> = r.passes_ms.iter().map(|(l, ms)| format!("{l} {ms:.2}")).collect();
        s += &format!("- {} at {} lights: {}\n", r.method, r.lights, passes.join(", "));
    }
    s
}

/// `lights.png`.
pub(super) fn chart(run: &LightsRun) -> anyhow::Result<Image> {
    let mut methods: Vec<&str> = Vec::new();
    for r in &run.results {
        if !methods.contains(&r.method.as_str()) {
            methods.push(&r.method);
        }
    }
    draw(1000, 700, |root| {
        let sub = format!(
            "{}×{}, lamp street, median of {} frames, on {} ({})",
            run.size[0], run.size[1], run.frames, run.adapter.name, run.adapter.backend
        );
        let area = titled(root, "Frame time against the number of lights", &sub)?;
        let entries: Vec<Entry> = methods
            .iter()
            .enumerate()
            .map(|(i, m)| Entry { label: m.to_string(), colour: PALETTE[i % PALETTE.len()], dashed: false })
            .collect();
        let area = legend(&area, 90, &entries)?;
        let max_lights = run.results.iter().map(|r| r.lights).max().unwrap_or(1) as f64;
        let (lo, hi) = run
            .results
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), r| (a.min(r.frame_ms_median), b.max(r.frame_ms_median)));
        let mut chart = ChartBuilder::on(&area)
            .margin_left(10)
            .margin_right(30)
            .margin_bottom(8)
            .x_label_area_size(56)
            .y_label_area_size(80)
            .build_cartesian_2d((0.8..max_lights * 1.25).log_scale(), (lo / 1.5..hi * 1.5).log_scale())?;
        chart
            .configure_mesh()
            .bold_line_style(GRID)
            .light_line_style(TRANSPARENT)
            .axis_style(BLACK_TEXT)
            .label_style(font(16))
            .axis_desc_style(font(17))
            .x_desc("lights (log scale)")
            .y_desc("median frame time (ms, log scale)")
            // Powers of two only (the counts benchmarked; 9 and 10 ran into one another).
            .x_label_formatter(&|v| {
                let n = v.round() as u32;
                if (v - n as f64).abs() < 1e-6 && n.is_power_of_two() {
                    format!("{n}")
                } else {
                    String::new()
                }
            })
            .y_label_formatter(&|v| format!("{v:.0}"))
            .draw()?;
        for (i, m) in methods.iter().enumerate() {
            let c = PALETTE[i % PALETTE.len()];
            let points: Vec<(f64, f64)> =
                run.results.iter().filter(|r| r.method == *m).map(|r| (r.lights as f64, r.frame_ms_median)).collect();
            chart.draw_series(LineSeries::new(points.clone(), c.stroke_width(2)))?;
            chart.draw_series(points.iter().map(|p| Circle::new(*p, 5, c.filled())))?;
        }
        Ok(())
    })
}

/// Writes the run's three files into `dir`.
pub(super) fn write(dir: &Path, run: &LightsRun) -> anyhow::Result<()> {
    write_atomic(&dir.join("lights.json"), serde_json::to_string_pretty(run)?.as_bytes())?;
    write_atomic(&dir.join("lights.md"), markdown(run).as_bytes())?;
    let image = chart(run)?;
    write_png(&dir.join("lights.png"), image.w, image.h, &image.px)?;
    for (n, px) in &run.images {
        write_png(&dir.join(format!("lights-{n}.png")), run.size[0], run.size[1], px)?;
    }
    Ok(())
}
