//! `crepuscular bench`: the thesis's Table 6.1 and more. Renders a matrix of scenes × methods ×
//! scatter scales, times every frame, checks adaptive results against a full recompute of the
//! same frames, and writes `bench.json` (keys of README.md, "Command line"), `bench.md` (tables laid out like
//! Table 6.1) and `bench.png` (a bar chart); with `--figure52` also the thesis's Figure 5.2
//! (frame rate against the reused frame number `N`) as rows in `bench.json` and `figure52.png`.
//!
//! Timing: each cell (scene, method, scale) gets its own [`Renderer`]; it renders `--warmup`
//! frames that are discarded, its temporal history is reset, and then frames `0..frames` are
//! timed (wall time per frame, GPU finished); with `--interleave` the cells of one scene and scale
//! take those frames in turn (frame i of each, then frame i + 1), so that a shared machine's
//! load hits them alike. The full-recompute reference of the adaptive cells
//! (the same adaptive path with every tile recomputed every frame, `reuse` 1) is rendered once
//! per scene and scale, before the cells, and never timed.
//!
//! Modules: [`args`] (the command line, the method grammar, the [`args::Plan`] of cells),
//! [`measure`] (references and timed cells), [`rows`] (the rows of `bench.json`), [`report`]
//! (`bench.md`) and [`chart`] (`bench.png`, `figure52.png`).
//!
//! [`Renderer`]: crepuscular::renderer::Renderer

mod antialias;
mod args;
mod chart;
mod lights;
mod measure;
mod pareto;
mod pareto_chart;
mod report;
mod rows;

use std::time::Instant;

pub use args::BenchArgs;
use crepuscular::gpu::context::ContextOptions;
use crepuscular::gpu::GpuContext;
use crepuscular::image::{write_atomic, write_png};
use crepuscular::renderer::Renderer;
use indicatif::{ProgressBar, ProgressStyle};

use crate::console::shown_path;
use crate::output::OutputDir;

use args::Plan;
use rows::{fill_ideal, BenchJson, RunInfo};

/// Table 6.1 of the thesis: adaptive/hybrid frame-rate ratio per scene, on its GPU.
const THESIS_RATIO: [(&str, f64); 6] = [
    ("dragon", 1.31),
    ("bunny", 1.34),
    ("buddha", 1.41),
    ("donuts-dragon", 0.95),
    ("big-scene", 1.10),
    ("yeah-right", 1.10),
];

/// The thesis's Table 6.1 ratio of a scene, where it measured one.
fn thesis_ratio(scene: &str) -> Option<f64> {
    THESIS_RATIO.iter().find(|(n, _)| *n == scene).map(|(_, r)| *r)
}

/// Rows measured so far, while the bench runs.
const PARTIAL: &str = "bench.partial.json";

/// The progress bar of a run of `len` frames.
fn frames_bar(len: u64) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template("{bar:40.cyan/blue} {pos}/{len} frames  {elapsed_precise} (eta {eta})  {msg}")
            .expect("static progress template"),
    );
    bar
}

/// The names `bench` writes, and so removes at start as an earlier bench's.
fn owns(name: &str) -> bool {
    matches!(name, "bench.json" | "bench.md" | "bench.png" | "figure52.png" | PARTIAL)
}

/// The names `bench --pareto` writes.
fn pareto_owns(name: &str) -> bool {
    matches!(name, "pareto.json" | "pareto.md" | PARETO_PARTIAL)
        || name.strip_prefix("pareto-").is_some_and(|n| n.ends_with(".png"))
}

/// Rows measured so far by `bench --pareto`.
const PARETO_PARTIAL: &str = "pareto.partial.json";

/// `bench --pareto` (see [`pareto`]).
fn run_pareto(args: BenchArgs) -> anyhow::Result<()> {
    let size = crate::render::parse_size(&args.size)?;
    let scenes = args::resolve_scenes(args.scenes.as_deref())?;
    if args.frames == 0 {
        anyhow::bail!("--frames must be at least 1");
    }
    let ctx = GpuContext::new(ContextOptions::default())?;
    Renderer::check_size(&ctx, size)?;
    let mut out = OutputDir::open(&args.out, pareto_owns)?;
    out.clean()?;
    let configs = scenes.first().map(|s| pareto::sweep(s, size, args.temporal_only).0.len()).unwrap_or(0);
    note!(
        "bench --pareto: {} scenes × {} configurations at {}x{}, {} frames each after {} warm-up, on {} ({})",
        scenes.len(),
        configs,
        size[0],
        size[1],
        args.frames,
        args.warmup,
        ctx.adapter.name,
        ctx.adapter.backend
    );
    let per_scene = pareto::frames_per_scene(configs, args.warmup, args.frames);
    let bar = frames_bar(per_scene * scenes.len() as u64);
    let dir = out.path().to_path_buf();
    let run =
        pareto::run(&ctx, &scenes, size, args.temporal_only, args.warmup, args.frames, &bar, |references, rows| {
            let partial = serde_json::json!({ "complete": false, "references": references, "results": rows });
            write_atomic(&dir.join(PARETO_PARTIAL), serde_json::to_string_pretty(&partial)?.as_bytes())?;
            Ok(())
        })?;
    out.keep();
    bar.finish_and_clear();
    write_atomic(&dir.join("pareto.json"), serde_json::to_string_pretty(&run)?.as_bytes())?;
    write_atomic(&dir.join("pareto.md"), pareto::markdown(&run).as_bytes())?;
    for r in &run.references {
        let image = pareto_chart::pareto_chart(&run, &r.scene)?;
        let name = format!("pareto-{}.png", crate::scene_arg::dir_name(&r.scene));
        write_png(&dir.join(name), image.w, image.h, &image.px)?;
    }
    let _ = std::fs::remove_file(dir.join(PARETO_PARTIAL));
    note!("bench --pareto: {:.1} s; wrote pareto.json, pareto.md, pareto-*.png to {}", run.wall_s, shown_path(&dir));
    Ok(())
}

/// The comma-separated numbers of `flag`'s `list`, each in `range` (`what` they count, for the
/// error).
fn numbers<T>(flag: &str, list: &str, range: std::ops::RangeInclusive<T>, what: &str) -> anyhow::Result<Vec<T>>
where
    T: std::str::FromStr + PartialOrd + std::fmt::Display,
{
    list.split(',')
        .map(|c| {
            let n: T =
                c.trim().parse().map_err(|_| anyhow::anyhow!("{flag}: «{c}» is not a whole number of {what}"))?;
            if !range.contains(&n) {
                anyhow::bail!("{flag}: {n} {what}; {} to {} are allowed", range.start(), range.end());
            }
            Ok(n)
        })
        .collect()
}

/// A side run's set-up (`--lights`, `--antialias`): `--frames` checked, the context, `size`
/// checked against it, the output directory locked and cleared of the names `owns` takes.
fn side_run(args: &BenchArgs, size: [u32; 2], owns: fn(&str) -> bool) -> anyhow::Result<(GpuContext, OutputDir)> {
    if args.frames == 0 {
        anyhow::bail!("--frames must be at least 1");
    }
    let ctx = GpuContext::new(ContextOptions::default())?;
    Renderer::check_size(&ctx, size)?;
    let mut out = OutputDir::open(&args.out, owns)?;
    out.clean()?;
    Ok((ctx, out))
}

/// A side run's end: its bar cleared, its directory kept, `write` into it, and a line naming
/// the `files` written.
fn finish(
    bar: indicatif::ProgressBar,
    mut out: OutputDir,
    started: Instant,
    flag: &str,
    files: &str,
    write: impl FnOnce(&std::path::Path) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    bar.finish_and_clear();
    out.keep();
    let dir = out.path().to_path_buf();
    write(&dir)?;
    note!("bench {flag}: {:.1} s; wrote {files} to {}", started.elapsed().as_secs_f64(), shown_path(&dir));
    Ok(())
}

/// The names `bench --lights` writes.
fn lights_owns(name: &str) -> bool {
    matches!(name, "lights.json" | "lights.md" | "lights.png")
        || name.strip_prefix("lights-").is_some_and(|n| n.ends_with(".png"))
}

/// `bench --lights` (see [`lights`]).
fn run_lights(args: BenchArgs, counts: &str) -> anyhow::Result<()> {
    let size = crate::render::parse_size(&args.size)?;
    let counts: Vec<usize> = numbers("--lights", counts, 1..=lights::MAX_LAMPS, "lights (the lamp street's)")?;
    let (ctx, out) = side_run(&args, size, lights_owns)?;
    note!(
        "bench --lights: {:?} lights at {}x{}, {} frames each after {} warm-up, on {} ({})",
        counts,
        size[0],
        size[1],
        args.frames,
        args.warmup,
        ctx.adapter.name,
        ctx.adapter.backend
    );
    let bar = frames_bar(lights::total_frames(&counts, args.warmup, args.frames));
    let started = Instant::now();
    let run = lights::run(&ctx, &counts, size, args.warmup, args.frames, &bar)?;
    finish(bar, out, started, "--lights", "lights.json, lights.md, lights.png", |dir| lights::write(dir, &run))
}

/// The names `bench --antialias` writes.
fn antialias_owns(name: &str) -> bool {
    matches!(name, "antialias.json" | "antialias.md")
}

/// `bench --antialias` (see [`antialias`]).
fn run_antialias(args: BenchArgs, factors: &str) -> anyhow::Result<()> {
    let size = crate::render::parse_size(&args.size)?;
    let factors: Vec<u32> =
        numbers("--antialias", factors, 1..=crepuscular::renderer::MAX_ANTIALIAS, "samples per pixel side")?;
    let scenes = args::resolve_scenes(args.scenes.as_deref())?;
    let (ctx, out) = side_run(&args, size, antialias_owns)?;
    note!(
        "bench --antialias: {:?} samples per side, {} scenes at {}x{}, {} frames each after {} warm-up, on {} ({})",
        factors,
        scenes.len(),
        size[0],
        size[1],
        args.frames,
        args.warmup,
        ctx.adapter.name,
        ctx.adapter.backend
    );
    let bar = frames_bar(antialias::total_frames(scenes.len(), &factors, args.warmup, args.frames));
    let started = Instant::now();
    let run = antialias::run(&ctx, &scenes, &factors, size, args.warmup, args.frames, &bar)?;
    finish(bar, out, started, "--antialias", "antialias.json, antialias.md", |dir| antialias::write(dir, &run))
}

pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    if args.pareto {
        return run_pareto(args);
    }
    if let Some(factors) = args.antialias.clone() {
        return run_antialias(args, &factors);
    }
    if let Some(counts) = args.lights.clone() {
        return run_lights(args, &counts);
    }
    let plan = Plan::new(&args)?;
    let ctx = GpuContext::new(ContextOptions::default())?;
    Renderer::check_size(&ctx, plan.size)?;
    // Locked from here on; removed again (if created) when the bench fails before its first cell.
    let mut out = OutputDir::open(&args.out, owns)?;
    out.clean()?;
    note!(
        "bench: {} scenes × {} methods × {} scales at {}x{}, {} warm-up frames, on {} ({})",
        plan.matrix_scenes,
        plan.methods.len(),
        plan.scales.len(),
        plan.size[0],
        plan.size[1],
        plan.warmup,
        ctx.adapter.name,
        ctx.adapter.backend
    );
    for n in &plan.notes {
        note!("note: {n}");
    }
    // Progress: every frame rendered, warm-up and references included.
    let bar = frames_bar(plan.total_frames());
    let started = Instant::now();
    // A long run that is interrupted keeps what it measured: the rows so far, rewritten
    // atomically after every cell and removed once the final outputs are written.
    let write_partial = |rows: &[rows::Row]| -> anyhow::Result<()> {
        let partial = serde_json::json!({
            "adapter": &ctx.adapter, "size": plan.size, "warmup": plan.warmup, "complete": false, "results": rows,
        });
        write_atomic(&out.path().join(PARTIAL), serde_json::to_string_pretty(&partial)?.as_bytes())?;
        out.keep();
        Ok(())
    };
    let (mut rows, kept_reference) = measure::matrix(&ctx, &plan, &bar, write_partial)?;
    fill_ideal(&mut rows);
    let figure = measure::figure52(&ctx, &plan, kept_reference, &bar)?;
    bar.finish_and_clear();
    let wall_s = started.elapsed().as_secs_f64();

    let info = RunInfo {
        adapter: &ctx.adapter,
        size: plan.size,
        frames: plan.scenes.iter().map(|s| plan.frames_of(s)).max().unwrap_or(0),
        warmup: plan.warmup,
        checked: plan.check,
        notes: &plan.notes,
        wall_s,
    };
    let figure = plan.figure52.then_some(&figure[..]);
    let json = BenchJson { info: &info, results: &rows, figure52: figure };
    let markdown = report::bench_markdown(&info, &rows, figure);
    let chart = chart::bench_chart(&info, &rows)?;
    let hybrid_fps_dragon = rows.iter().find(|r| r.scene == "dragon" && r.method == "hybrid" && r.scatter_scale == 1);
    let fig_chart = figure.map(|f| chart::figure52_chart(&info, f, hybrid_fps_dragon.map(|r| r.fps))).transpose()?;

    let dir = out.path().to_path_buf();
    write_atomic(&dir.join("bench.json"), serde_json::to_string_pretty(&json)?.as_bytes())?;
    write_atomic(&dir.join("bench.md"), markdown.as_bytes())?;
    write_png(&dir.join("bench.png"), chart.w, chart.h, &chart.px)?;
    if let Some(c) = fig_chart {
        write_png(&dir.join("figure52.png"), c.w, c.h, &c.px)?;
    }
    out.keep();
    let _ = std::fs::remove_file(dir.join(PARTIAL));
    note!(
        "bench: {} cells in {:.1} s; wrote bench.json, bench.md, bench.png to {}",
        rows.len(),
        wall_s,
        shown_path(&dir)
    );
    Ok(())
}
