//! `crepuscular bench`: the thesis's Table 6.1 and more. Renders a matrix of scenes × methods ×
//! scatter scales, times every frame, checks adaptive results against a full recompute of the
//! same frames, and writes `bench.json` (keys of DESIGN §6), `bench.md` (tables laid out like
//! Table 6.1) and `bench.png` (a bar chart); with `--figure52` also the thesis's Figure 5.2
//! (frame rate against the reused frame number `N`) as rows in `bench.json` and `figure52.png`.
//!
//! Timing: each cell (scene, method, scale) gets its own [`Renderer`]; it renders `--warmup`
//! frames that are discarded, its temporal history is reset, and then frames `0..frames` are
//! timed (wall time per frame, GPU finished). The full-recompute reference of the adaptive cells
//! (the same adaptive path with every tile recomputed every frame, `reuse` 1) is rendered once
//! per scene and scale, before the cells, and never timed.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context};
use clap::Args;
use crepuscular::compare::compare_bits;
use crepuscular::gpu::context::ContextOptions;
use crepuscular::gpu::{AdapterSummary, GpuContext};
use crepuscular::image::{write_atomic, write_png};
use crepuscular::passes::temporal_mask::MaskKind;
use crepuscular::renderer::{Method, RenderOptions, Renderer};
use crepuscular::scene::builtin::{resolve_scene, BUILTIN_SCENES};
use crepuscular::scene::Scene;
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

use crate::render::{median_p95, parse_size};

/// Methods benchmarked when `--methods` is not given.
pub const DEFAULT_METHODS: &str = "naive,hybrid,adaptive-thesis,adaptive-exact,adaptive-exact-inf";
/// Default image size (issue 5: the full bench at this size on two CPU cores with lavapipe).
pub const DEFAULT_SIZE: &str = "640x360";
/// The reused frame number of an adaptive method named without one (the thesis's default).
const DEFAULT_REUSE: u32 = 3;
/// Passes that are not part of an adaptive frame's fixed cost (the limit of DESIGN §8); "stencil"
/// is the mask's stencil of the fragment form of the masked scattering, when that runs.
const VARIABLE_PASSES: [&str; 4] = ["scatter", "mask", "changed texels", "stencil"];
/// Table 6.1 of the thesis: adaptive/hybrid frame-rate ratio per scene, on its GPU.
const THESIS_RATIO: [(&str, f64); 6] = [
    ("dragon", 1.31),
    ("bunny", 1.34),
    ("buddha", 1.41),
    ("donuts-dragon", 0.95),
    ("big-scene", 1.10),
    ("yeah-right", 1.10),
];

/// Rows measured so far, while the bench runs.
const PARTIAL: &str = "bench.partial.json";

/// Mask names `bench` knows, in the order tables list them.
const MASK_NAMES: [&str; 2] = ["thesis", "exact"];

/// The mask kind of a mask name; `None` where this build of the library lacks it.
fn mask_kind(name: &str) -> Option<MaskKind> {
    match name {
        "exact" => Some(MaskKind::Exact),
        "thesis" => Some(MaskKind::Thesis),
        _ => None,
    }
}

#[derive(Args)]
pub struct BenchArgs {
    /// Comma-separated built-in scene names or scene files (default: all six built-in scenes).
    #[arg(long)]
    pub scenes: Option<String>,
    /// Comma-separated methods: naive, hybrid, adaptive-<mask>[-N|-inf] with mask thesis or exact
    /// and N the reused frame number (default 3); `adaptive` alone is adaptive-exact.
    #[arg(long, default_value = DEFAULT_METHODS)]
    pub methods: String,
    /// Comma-separated scattering resolution divisors (1, 2 or 4).
    #[arg(long, default_value = "1,2")]
    pub scales: String,
    /// Timed frames per cell: frames 0..N of each scene (capped by the scene's timeline). The
    /// default keeps the whole default bench at 640x360 within 20 minutes on a 2-core lavapipe
    /// machine (docs/BENCHMARKS.md).
    #[arg(long, default_value_t = 20)]
    pub frames: u32,
    /// Frames rendered and discarded by each cell's renderer before timing (they also let an
    /// adaptive cell's schedule try its ways of rendering: full, then each precision, twice).
    #[arg(long, default_value_t = 6)]
    pub warmup: u32,
    /// The adaptive cells' fallback: predicted coverage above which they recompute everything,
    /// as in `render --fallback` (above 1 disables it, the measured-cost rule included).
    /// Figure 5.2 always runs without it, as the thesis did.
    #[arg(long, default_value_t = crepuscular::renderer::DEFAULT_FALLBACK_COVERAGE)]
    pub fallback: f64,
    /// Precision of the exact mask in the adaptive-exact cells, as in `render --precision`.
    #[arg(long, value_enum, default_value = "auto")]
    pub precision: crate::render::PrecisionArg,
    /// Image size WIDTHxHEIGHT.
    #[arg(long, default_value = DEFAULT_SIZE)]
    pub size: String,
    /// Output directory.
    #[arg(long, default_value = "out/bench")]
    pub out: PathBuf,
    /// Also measure the thesis's Figure 5.2: frame rate against the reused frame number N in
    /// 1..8 and inf, on dragon at scale 1, for both masks (figure52.png, tables).
    #[arg(long)]
    pub figure52: bool,
    /// Skip the full-recompute reference: no differing pixels, no true change.
    #[arg(long)]
    pub no_check: bool,
}

/// One benchmarked method: a [`Method`] and, for `adaptive`, its mask and reused frame number.
#[derive(Clone, Debug, PartialEq)]
struct MethodSpec {
    method: Method,
    /// Mask name (adaptive only).
    mask: Option<&'static str>,
    /// Reused frame number (adaptive only; `None` = inf).
    reuse: Option<u32>,
}

impl MethodSpec {
    /// The name `--methods` takes and the tables show.
    fn label(&self) -> String {
        match self.mask {
            None => self.method.name().to_string(),
            Some(mask) => match self.reuse {
                Some(DEFAULT_REUSE) => format!("adaptive-{mask}"),
                Some(n) => format!("adaptive-{mask}-{n}"),
                None => format!("adaptive-{mask}-inf"),
            },
        }
    }

    fn is_adaptive(&self) -> bool {
        self.method == Method::Adaptive
    }

    fn reuse_json(&self) -> serde_json::Value {
        match (self.is_adaptive(), self.reuse) {
            (false, _) => serde_json::Value::Null,
            (true, Some(n)) => n.into(),
            (true, None) => "inf".into(),
        }
    }
}

fn valid_methods() -> String {
    format!(
        "naive, hybrid, adaptive, {} (each adaptive one optionally with -N or -inf, the reused frame number, default {DEFAULT_REUSE}; e.g. adaptive-exact-inf)",
        MASK_NAMES.map(|m| format!("adaptive-{m}")).join(", ")
    )
}

/// Parses one `--methods` entry.
fn parse_method(s: &str) -> anyhow::Result<MethodSpec> {
    let unknown = || anyhow::anyhow!("unknown method `{s}`; valid methods: {}", valid_methods());
    match s {
        "naive" => return Ok(MethodSpec { method: Method::Naive, mask: None, reuse: None }),
        "hybrid" => return Ok(MethodSpec { method: Method::Hybrid, mask: None, reuse: None }),
        "adaptive" => {
            return Ok(MethodSpec { method: Method::Adaptive, mask: Some("exact"), reuse: Some(DEFAULT_REUSE) })
        }
        _ => {}
    }
    let rest = s.strip_prefix("adaptive-").ok_or_else(unknown)?;
    let (mask, reuse) = match rest.split_once('-') {
        None => (rest, Some(DEFAULT_REUSE)),
        Some((mask, "inf")) => (mask, None),
        Some((mask, n)) => match n.parse::<u32>() {
            Ok(n) if n >= 1 => (mask, Some(n)),
            _ => bail!("method `{s}`: the reused frame number must be a whole number ≥ 1 or `inf`, got `{n}`"),
        },
    };
    let mask = MASK_NAMES.iter().copied().find(|m| *m == mask).ok_or_else(unknown)?;
    Ok(MethodSpec { method: Method::Adaptive, mask: Some(mask), reuse })
}

fn parse_methods(s: &str) -> anyhow::Result<Vec<MethodSpec>> {
    let mut out: Vec<MethodSpec> = Vec::new();
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let spec = parse_method(part)?;
        if !out.contains(&spec) {
            out.push(spec);
        }
    }
    if out.is_empty() {
        bail!("--methods is empty; valid methods: {}", valid_methods());
    }
    Ok(out)
}

fn parse_scales(s: &str) -> anyhow::Result<Vec<u32>> {
    let mut out = Vec::new();
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let scale = match part {
            "1" => 1,
            "2" => 2,
            "4" => 4,
            _ => bail!("unknown scatter scale `{part}` in --scales; valid scales: 1, 2, 4"),
        };
        if !out.contains(&scale) {
            out.push(scale);
        }
    }
    if out.is_empty() {
        bail!("--scales is empty; valid scales: 1, 2, 4");
    }
    Ok(out)
}

/// Resolves `--scenes` (all built-in scenes by default), before anything is rendered or written.
fn resolve_scenes(arg: Option<&str>) -> anyhow::Result<Vec<Scene>> {
    let names: Vec<String> = match arg {
        None => BUILTIN_SCENES.iter().map(|(n, _)| n.to_string()).collect(),
        Some(s) => s.split(',').map(str::trim).filter(|p| !p.is_empty()).map(String::from).collect(),
    };
    if names.is_empty() {
        bail!("--scenes is empty; built-in scenes: {}", builtin_names());
    }
    let mut scenes: Vec<Scene> = Vec::new();
    for name in &names {
        let is_builtin = BUILTIN_SCENES.iter().any(|(n, _)| n == name);
        if !is_builtin && !Path::new(name).is_file() {
            bail!("unknown scene `{name}`: neither a built-in scene ({}) nor a scene file", builtin_names());
        }
        let scene = resolve_scene(name).with_context(|| format!("loading scene `{name}`"))?;
        if !scenes.iter().any(|s| s.name == scene.name) {
            scenes.push(scene);
        }
    }
    Ok(scenes)
}

fn builtin_names() -> String {
    BUILTIN_SCENES.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
}

/// What one timed frame cost and did.
struct FrameRecord {
    frame_ms: f64,
    passes_ms: Vec<(&'static str, f64)>,
    coverage: f64,
    tile_coverage: f64,
    full: bool,
    arm: &'static str,
    differing_pixels: Option<usize>,
    max_abs_diff: Option<f64>,
}

/// The full recompute of frames `0..frames` of one scene at one scale: `Lsctr` on the
/// scattering grid per frame, and the true change per frame (`None` for the first).
struct Reference {
    scene: String,
    scale: u32,
    scatter: Vec<Vec<[f32; 3]>>,
    true_change: Vec<Option<f64>>,
}

impl Reference {
    fn true_change_mean(&self) -> Option<f64> {
        let v: Vec<f64> = self.true_change.iter().flatten().copied().collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    }
}

/// Renders the reference of `scene` at `scale` (adaptive path, every tile every frame).
fn render_reference(
    ctx: &GpuContext,
    scene: &Scene,
    size: [u32; 2],
    scale: u32,
    frames: u32,
    bar: &ProgressBar,
) -> anyhow::Result<Reference> {
    bar.set_message(format!("{} / reference (full recompute) / scale {scale}", scene.name));
    let options = RenderOptions { scatter_scale: scale, reuse: Some(1), ..RenderOptions::new(size, Method::Adaptive) };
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
    Ok(Reference { scene: scene.name.clone(), scale, scatter, true_change })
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
    let mut renderer = Renderer::new(ctx, scene, options)?;
    for index in 0..warmup {
        renderer.render(ctx, scene, index)?;
        bar.inc(1);
    }
    renderer.reset_history();
    let mut records = Vec::with_capacity(frames as usize);
    for index in 0..frames {
        let t = renderer.render(ctx, scene, index)?;
        let (differing_pixels, max_abs_diff) = match reference {
            Some(r) => {
                let diff = compare_bits(&renderer.read_scatter(ctx)?, &r.scatter[index as usize]);
                (Some(diff.differing), Some(diff.max_abs))
            }
            None => (None, None),
        };
        records.push(FrameRecord {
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
    Ok(records)
}

/// A JSON object whose keys keep their insertion order (pass names in frame order).
struct OrderedMap(Vec<(String, f64)>);

impl Serialize for OrderedMap {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl OrderedMap {
    fn get(&self, key: &str) -> Option<f64> {
        self.0.iter().find(|(k, _)| k == key).map(|(_, v)| *v)
    }
}

/// One row of `bench.json`'s `results`.
#[derive(Serialize)]
struct Row {
    scene: String,
    /// `naive`, `hybrid` or `adaptive`.
    method: &'static str,
    /// The `--methods` name, e.g. `adaptive-exact-inf`.
    variant: String,
    mask: Option<&'static str>,
    reuse: serde_json::Value,
    scatter_scale: u32,
    frames: usize,
    frame_ms_median: f64,
    frame_ms_p95: f64,
    fps: f64,
    coverage_mean: f64,
    /// Mean fraction of pixels inside the dispatched 8×8 tiles.
    tile_coverage_mean: f64,
    /// Mean coverage over the frames the mask chose (the full recomputes left out).
    masked_coverage_mean: Option<f64>,
    true_change_mean: Option<f64>,
    passes_ms: OrderedMap,
    differing_pixels_max: Option<usize>,
    max_abs_diff: Option<f64>,
    full_frames: usize,
    /// Timed frames per way of rendering (full, thesis, or the exact mask's precision).
    arms: std::collections::BTreeMap<&'static str, usize>,
    ideal_ms: Option<f64>,
    actual_over_ideal: Option<f64>,
    /// Wall time of the cell (renderer creation, warm-up, timed frames, checks), seconds.
    wall_s: f64,
}

/// Median per pass over the frames, in first-seen order.
fn median_passes(records: &[FrameRecord]) -> OrderedMap {
    let mut names: Vec<&'static str> = Vec::new();
    for r in records {
        for (name, _) in &r.passes_ms {
            if !names.contains(name) {
                names.push(name);
            }
        }
    }
    OrderedMap(
        names
            .into_iter()
            .map(|name| {
                let v: Vec<f64> =
                    records.iter().filter_map(|r| r.passes_ms.iter().find(|(n, _)| *n == name).map(|p| p.1)).collect();
                (name.to_string(), median_p95(&v).0)
            })
            .collect(),
    )
}

fn summarize(
    scene: &str,
    spec: &MethodSpec,
    scale: u32,
    records: &[FrameRecord],
    reference: Option<&Reference>,
    wall_s: f64,
) -> Row {
    let times: Vec<f64> = records.iter().map(|r| r.frame_ms).collect();
    let (median, p95) = median_p95(&times);
    let n = records.len().max(1) as f64;
    Row {
        scene: scene.to_string(),
        method: spec.method.name(),
        variant: spec.label(),
        mask: spec.mask,
        reuse: spec.reuse_json(),
        scatter_scale: scale,
        frames: records.len(),
        frame_ms_median: median,
        frame_ms_p95: p95,
        fps: if median > 0.0 { 1000.0 / median } else { 0.0 },
        coverage_mean: records.iter().map(|r| r.coverage).sum::<f64>() / n,
        tile_coverage_mean: records.iter().map(|r| r.tile_coverage).sum::<f64>() / n,
        masked_coverage_mean: {
            let masked: Vec<f64> = records.iter().filter(|r| !r.full).map(|r| r.coverage).collect();
            (!masked.is_empty()).then(|| masked.iter().sum::<f64>() / masked.len() as f64)
        },
        true_change_mean: reference.and_then(Reference::true_change_mean),
        passes_ms: median_passes(records),
        differing_pixels_max: records.iter().filter_map(|r| r.differing_pixels).max(),
        max_abs_diff: records.iter().filter_map(|r| r.max_abs_diff).reduce(f64::max),
        full_frames: records.iter().filter(|r| r.full).count(),
        arms: records.iter().fold(Default::default(), |mut m, r| {
            *m.entry(r.arm).or_insert(0) += 1;
            m
        }),
        ideal_ms: None,
        actual_over_ideal: None,
        wall_s,
    }
}

/// The limit of DESIGN §8 for every adaptive row: its fixed passes plus its mean coverage times
/// the hybrid row's scattering time (same scene and scale).
fn fill_ideal(rows: &mut [Row]) {
    let hybrid_scatter: Vec<(String, u32, Option<f64>)> = rows
        .iter()
        .filter(|r| r.method == "hybrid")
        .map(|r| (r.scene.clone(), r.scatter_scale, r.passes_ms.get("scatter")))
        .collect();
    for row in rows.iter_mut().filter(|r| r.method == "adaptive") {
        let Some(scatter) =
            hybrid_scatter.iter().find(|h| h.0 == row.scene && h.1 == row.scatter_scale).and_then(|h| h.2)
        else {
            continue;
        };
        if row.passes_ms.0.is_empty() {
            continue;
        }
        let fixed: f64 =
            row.passes_ms.0.iter().filter(|(k, _)| !VARIABLE_PASSES.contains(&k.as_str())).map(|(_, v)| v).sum();
        let ideal = fixed + row.coverage_mean * scatter;
        if ideal > 0.0 {
            row.ideal_ms = Some(ideal);
            row.actual_over_ideal = Some(row.frame_ms_median / ideal);
        }
    }
}

/// One point of Figure 5.2.
#[derive(Serialize)]
struct Figure52Row {
    mask: &'static str,
    reuse: serde_json::Value,
    fps: f64,
    frame_ms_median: f64,
    coverage_mean: f64,
    differing_pixels_max: Option<usize>,
}

#[derive(Serialize)]
struct BenchJson<'a> {
    #[serde(flatten)]
    info: &'a RunInfo<'a>,
    results: &'a [Row],
    #[serde(skip_serializing_if = "Option::is_none")]
    figure52: Option<&'a [Figure52Row]>,
}

/// A progress line above the bar, or on stderr when the bar is hidden (not a terminal).
fn say(bar: &ProgressBar, line: String) {
    if bar.is_hidden() {
        eprintln!("{line}");
    } else {
        bar.println(line);
    }
}

/// One cell of the matrix.
struct Cell {
    scene: usize,
    spec: MethodSpec,
    scale: u32,
}

pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    let size = parse_size(&args.size)?;
    let methods = parse_methods(&args.methods)?;
    let scales = parse_scales(&args.scales)?;
    if args.frames == 0 {
        bail!("--frames must be at least 1");
    }
    let mut scenes = resolve_scenes(args.scenes.as_deref())?;
    // The matrix runs over the scenes asked for; Figure 5.2 needs dragon, loaded if not among them.
    let matrix_scenes = scenes.len();
    let figure_scene = if args.figure52 {
        match scenes.iter().position(|s| s.name == "dragon") {
            Some(i) => Some(i),
            None => {
                scenes.push(resolve_scene("dragon").context("loading scene `dragon` for --figure52")?);
                Some(scenes.len() - 1)
            }
        }
    } else {
        None
    };
    let frames_of = |s: &Scene| args.frames.min(s.timeline.frames).max(1);
    let check = !args.no_check;

    let mut notes = Vec::new();
    let unavailable: Vec<&str> = MASK_NAMES.iter().copied().filter(|m| mask_kind(m).is_none()).collect();
    let asked_unavailable: Vec<&str> =
        unavailable.iter().copied().filter(|m| methods.iter().any(|s| s.mask == Some(m)) || args.figure52).collect();
    for m in &asked_unavailable {
        notes.push(format!("The {m} mask is not available in this build of the library: its rows are left out."));
    }
    let methods: Vec<MethodSpec> =
        methods.into_iter().filter(|s| s.mask.is_none_or(|m| mask_kind(m).is_some())).collect();
    let mut cells = Vec::new();
    for scene in 0..matrix_scenes {
        for &scale in &scales {
            for spec in &methods {
                cells.push(Cell { scene, spec: spec.clone(), scale });
            }
        }
    }
    let figure_masks: Vec<&'static str> =
        MASK_NAMES.iter().copied().filter(|m| args.figure52 && mask_kind(m).is_some()).collect();
    let figure_reuse: Vec<Option<u32>> = (1..=8).map(Some).chain([None]).collect();
    if cells.is_empty() && figure_masks.is_empty() {
        bail!("nothing to measure: {}", notes.join(" "));
    }

    let ctx = GpuContext::new(ContextOptions::default())?;
    // Progress: every frame rendered, warm-up and references included.
    let mut total: u64 = 0;
    let mut references_needed: Vec<(usize, u32)> = Vec::new();
    for c in &cells {
        total += (args.warmup + frames_of(&scenes[c.scene])) as u64;
        if check && c.spec.is_adaptive() && !references_needed.contains(&(c.scene, c.scale)) {
            references_needed.push((c.scene, c.scale));
        }
    }
    if let Some(fs) = figure_scene.filter(|_| !figure_masks.is_empty()) {
        let n = frames_of(&scenes[fs]) as u64;
        total += (figure_masks.len() * figure_reuse.len()) as u64 * (args.warmup as u64 + n);
        if check && !references_needed.contains(&(fs, 1)) {
            total += n;
        }
    }
    total += references_needed.iter().map(|&(s, _)| frames_of(&scenes[s]) as u64).sum::<u64>();

    eprintln!(
        "bench: {} scenes × {} methods × {} scales at {}x{}, {} warm-up frames, on {} ({})",
        matrix_scenes,
        methods.len(),
        scales.len(),
        size[0],
        size[1],
        args.warmup,
        ctx.adapter.name,
        ctx.adapter.backend
    );
    for n in &notes {
        eprintln!("note: {n}");
    }
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{bar:40.cyan/blue} {pos}/{len} frames  {elapsed_precise} (eta {eta})  {msg}")
            .expect("static progress template"),
    );
    let started = Instant::now();
    let mut rows: Vec<Row> = Vec::new();
    let mut kept_reference: Option<Reference> = None;
    let mut reference: Option<Reference> = None;
    for cell in &cells {
        let scene = &scenes[cell.scene];
        let frames = frames_of(scene);
        let needs_ref = check && cell.spec.is_adaptive();
        let have_ref = reference.as_ref().is_some_and(|r| r.scene == scene.name && r.scale == cell.scale);
        if needs_ref && !have_ref {
            let t = Instant::now();
            let r = render_reference(&ctx, scene, size, cell.scale, frames, &bar)?;
            say(
                &bar,
                format!(
                    "{} reference scale {}: {} frames in {:.1} s",
                    scene.name,
                    cell.scale,
                    frames,
                    t.elapsed().as_secs_f64()
                ),
            );
            // Figure 5.2 reuses dragon's reference at scale 1.
            if let Some(old) = reference.replace(r) {
                if Some(&old.scene) == figure_scene.map(|i| &scenes[i].name) && old.scale == 1 {
                    kept_reference = Some(old);
                }
            }
        }
        let label = cell.spec.label();
        bar.set_message(format!("{} / {} / scale {}", scene.name, label, cell.scale));
        let t = Instant::now();
        let options = RenderOptions {
            scatter_scale: cell.scale,
            mask: cell.spec.mask.and_then(mask_kind).unwrap_or(MaskKind::Exact),
            reuse: if cell.spec.is_adaptive() { cell.spec.reuse } else { Some(DEFAULT_REUSE) },
            fallback_coverage: args.fallback,
            precision: args.precision.precision(),
            ..RenderOptions::new(size, cell.spec.method)
        };
        let used_ref = if needs_ref { reference.as_ref() } else { None };
        let records = run_cell(&ctx, scene, options, args.warmup, frames, used_ref, &bar)?;
        let row = summarize(&scene.name, &cell.spec, cell.scale, &records, used_ref, t.elapsed().as_secs_f64());
        say(
            &bar,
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
        // A long run that is interrupted keeps what it measured: the rows so far, rewritten
        // atomically after every cell and removed once the final outputs are written.
        let partial = serde_json::json!({
            "adapter": &ctx.adapter, "size": size, "warmup": args.warmup, "complete": false, "results": &rows,
        });
        std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
        write_atomic(&args.out.join(PARTIAL), serde_json::to_string_pretty(&partial)?.as_bytes())?;
    }
    if let Some(r) = reference.take() {
        if Some(&r.scene) == figure_scene.map(|i| &scenes[i].name) && r.scale == 1 {
            kept_reference = Some(r);
        }
    }
    fill_ideal(&mut rows);

    // Figure 5.2: frame rate against N on dragon at scale 1.
    let mut figure = Vec::new();
    if let Some(fs) = figure_scene.filter(|_| !figure_masks.is_empty()) {
        let scene = &scenes[fs];
        let frames = frames_of(scene);
        let reference = match (check, kept_reference) {
            (false, _) => None,
            (true, Some(r)) => Some(r),
            (true, None) => Some(render_reference(&ctx, scene, size, 1, frames, &bar)?),
        };
        for &mask in &figure_masks {
            for &reuse in &figure_reuse {
                let spec = MethodSpec { method: Method::Adaptive, mask: Some(mask), reuse };
                bar.set_message(format!("figure 5.2: {} / {} / scale 1", scene.name, spec.label()));
                let options = RenderOptions {
                    mask: mask_kind(mask).unwrap_or(MaskKind::Exact),
                    reuse,
                    fallback_coverage: 2.0,
                    ..RenderOptions::new(size, Method::Adaptive)
                };
                let records = run_cell(&ctx, scene, options, args.warmup, frames, reference.as_ref(), &bar)?;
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
    }
    bar.finish_and_clear();
    let wall_s = started.elapsed().as_secs_f64();

    let frames_top = scenes.iter().map(frames_of).max().unwrap_or(0);
    let info = RunInfo {
        adapter: &ctx.adapter,
        size,
        frames: frames_top,
        warmup: args.warmup,
        checked: check,
        notes: &notes,
        wall_s,
    };
    let json = BenchJson { info: &info, results: &rows, figure52: args.figure52.then_some(&figure[..]) };
    let hybrid_fps_dragon = rows.iter().find(|r| r.scene == "dragon" && r.method == "hybrid" && r.scatter_scale == 1);
    let markdown = bench_markdown(&info, &rows, args.figure52.then_some(&figure[..]));
    let chart = bar_chart(&info, &rows);
    let fig_chart = args.figure52.then(|| figure52_chart(&info, &figure, hybrid_fps_dragon.map(|r| r.fps)));

    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    write_atomic(&args.out.join("bench.json"), serde_json::to_string_pretty(&json)?.as_bytes())?;
    write_atomic(&args.out.join("bench.md"), markdown.as_bytes())?;
    write_png(&args.out.join("bench.png"), chart.w, chart.h, &chart.px)?;
    if let Some(c) = fig_chart {
        write_png(&args.out.join("figure52.png"), c.w, c.h, &c.px)?;
    }
    let _ = std::fs::remove_file(args.out.join(PARTIAL));
    eprintln!(
        "bench: {} cells in {:.1} s; wrote bench.json, bench.md, bench.png to {}",
        rows.len(),
        wall_s,
        args.out.display()
    );
    Ok(())
}

/// What every output states at its top (and bench.json's first keys).
#[derive(Serialize)]
struct RunInfo<'a> {
    adapter: &'a AdapterSummary,
    size: [u32; 2],
    frames: u32,
    warmup: u32,
    /// Whether adaptive cells were checked against the full recompute.
    checked: bool,
    /// What was asked for but is not in this build, and similar remarks.
    notes: &'a [String],
    /// Wall time of the whole bench, seconds.
    wall_s: f64,
}

// ---------------------------------------------------------------------------------------------
// bench.md

fn fmt_opt(v: Option<f64>, f: impl Fn(f64) -> String) -> String {
    v.map(f).unwrap_or_else(|| "—".into())
}

fn percent(v: f64) -> String {
    format!("{:.1} %", v * 100.0)
}

fn thesis_ratio(scene: &str) -> Option<f64> {
    THESIS_RATIO.iter().find(|(n, _)| *n == scene).map(|(_, r)| *r)
}

fn bench_markdown(info: &RunInfo<'_>, rows: &[Row], figure: Option<&[Figure52Row]>) -> String {
    use std::fmt::Write as _;
    let a = info.adapter;
    let mut md = String::new();
    let _ = writeln!(md, "# crepuscular bench\n");
    let _ = writeln!(md, "- adapter: {} ({}, {}, {} {})", a.name, a.backend, a.device_type, a.driver, a.driver_info);
    let _ = writeln!(md, "- size: {}x{}", info.size[0], info.size[1]);
    let _ = writeln!(
        md,
        "- frames: {} timed per cell (frames 0–{} of each scene)",
        info.frames,
        info.frames.saturating_sub(1)
    );
    let _ = writeln!(
        md,
        "- warm-up: {} frames per cell, rendered by the cell's own renderer and discarded; then its temporal \
         history is reset, so an adaptive cell's first timed frame is a full recompute, as at the start of an animation; \
         its schedule keeps what it measured in the warm-up (each way of rendering is tried twice before it is trusted)",
        info.warmup
    );
    let _ = writeln!(
        md,
        "- frame time: wall time per frame, GPU finished (median over the timed frames); fps = 1000 / median"
    );
    if info.checked {
        let _ = writeln!(
            md,
            "- check: every adaptive cell is compared bit-wise with a full recompute of the same frames (the same \
             adaptive path with every tile recomputed every frame), rendered separately and not timed; true change \
             = fraction of scattering pixels whose full recompute differs from the previous frame's"
        );
    } else {
        let _ = writeln!(md, "- check: skipped (--no-check): no differing pixels, no true change");
    }
    let _ = writeln!(md, "- bench wall time: {:.1} s", info.wall_s);
    for n in info.notes {
        let _ = writeln!(md, "- note: {n}");
    }
    let _ = writeln!(md);

    let mut keys: Vec<(String, u32)> = Vec::new();
    for r in rows {
        if !keys.contains(&(r.scene.clone(), r.scatter_scale)) {
            keys.push((r.scene.clone(), r.scatter_scale));
        }
    }
    let find = |scene: &str, scale: u32, method: &str| {
        rows.iter().find(|r| r.scene == scene && r.scatter_scale == scale && r.method == method)
    };

    let _ = writeln!(md, "## Adaptive against hybrid (the thesis's Table 6.1)\n");
    let _ = writeln!(
        md,
        "Speedup = hybrid median frame time / adaptive median frame time: a frame-time ratio in one run on one \
         adapter. \"thesis\" is Table 6.1's adaptive/hybrid frame-rate ratio, measured on the thesis's GPU. \
         Ideal = the adaptive cell's own fixed passes (median GPU time of every pass but scatter, mask, changed texels \
         and stencil) + mean coverage × the hybrid cell's median scatter pass (DESIGN §8); actual/ideal = median frame \
         time / ideal. Per-pass times come from timestamp queries, which on lavapipe (a CPU rasteriser) are \
         approximate, and frame times are wall times, so actual/ideal above 1 also holds CPU overhead. \
         \"frames\" counts the timed frames by how they were rendered: full recomputes (forced: the first frame, \
         every N; or chosen: the fallback) and masked frames by mask (the exact mask's precision: coarse, runs, fine, \
         chosen by measured cost unless --precision says).\n"
    );
    let _ = writeln!(
        md,
        "| scene | scale | hybrid fps | method | adaptive fps | speedup | thesis | coverage | true change | frames | differing px (max) | max abs diff | adaptive ms | ideal ms | actual/ideal |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut any = false;
    for (scene, scale) in &keys {
        let hybrid = find(scene, *scale, "hybrid");
        for r in rows.iter().filter(|r| &r.scene == scene && r.scatter_scale == *scale && r.method == "adaptive") {
            any = true;
            let speedup = hybrid.map(|h| h.frame_ms_median / r.frame_ms_median);
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {:.2} | {} | {} | {} | {} | {} | {} | {} | {:.1} | {} | {} |",
                scene,
                scale,
                fmt_opt(hybrid.map(|h| h.fps), |v| format!("{v:.2}")),
                r.variant,
                r.fps,
                fmt_opt(speedup, |v| format!("{v:.2}×")),
                fmt_opt(thesis_ratio(scene), |v| format!("{v:.2}×")),
                percent(r.coverage_mean),
                fmt_opt(r.true_change_mean, percent),
                r.arms.iter().map(|(k, v)| format!("{k} {v}")).collect::<Vec<_>>().join(", "),
                r.differing_pixels_max.map(|d| d.to_string()).unwrap_or_else(|| "—".into()),
                fmt_opt(r.max_abs_diff, |v| if v == 0.0 { "0".into() } else { format!("{v:.3e}") }),
                r.frame_ms_median,
                fmt_opt(r.ideal_ms, |v| format!("{v:.1}")),
                fmt_opt(r.actual_over_ideal, |v| format!("{v:.2}")),
            );
        }
    }
    if !any {
        let _ = writeln!(md, "| (no adaptive method measured) |||||||||||||| ");
    }
    let _ = writeln!(md);

    let _ = writeln!(md, "## Hybrid against naive\n");
    let _ = writeln!(
        md,
        "Speedup = naive median frame time / hybrid median frame time: a frame-time ratio in one run on one adapter, \
         at the scene's sample spacing for both.\n"
    );
    let _ = writeln!(md, "| scene | scale | naive fps | hybrid fps | naive ms | hybrid ms | speedup |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|");
    for (scene, scale) in &keys {
        let (n, h) = (find(scene, *scale, "naive"), find(scene, *scale, "hybrid"));
        if n.is_none() && h.is_none() {
            continue;
        }
        let speedup = n.zip(h).map(|(n, h)| n.frame_ms_median / h.frame_ms_median);
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} |",
            scene,
            scale,
            fmt_opt(n.map(|r| r.fps), |v| format!("{v:.2}")),
            fmt_opt(h.map(|r| r.fps), |v| format!("{v:.2}")),
            fmt_opt(n.map(|r| r.frame_ms_median), |v| format!("{v:.1}")),
            fmt_opt(h.map(|r| r.frame_ms_median), |v| format!("{v:.1}")),
            fmt_opt(speedup, |v| format!("{v:.2}×")),
        );
    }
    let _ = writeln!(md);

    let mut pass_names: Vec<&str> = Vec::new();
    for r in rows {
        for (k, _) in &r.passes_ms.0 {
            if !pass_names.contains(&k.as_str()) {
                pass_names.push(k);
            }
        }
    }
    if !pass_names.is_empty() {
        let _ = writeln!(md, "## GPU time per pass\n");
        let _ = writeln!(
            md,
            "Median over the timed frames, ms, from timestamp queries (approximate on lavapipe); \"frame\" is the \
             median wall time per frame.\n"
        );
        let _ = writeln!(md, "| scene | scale | method | {} | frame |", pass_names.join(" | "));
        let _ = writeln!(md, "|---|---|---|{}---|", "---|".repeat(pass_names.len()));
        for r in rows {
            let cells: Vec<String> =
                pass_names.iter().map(|p| fmt_opt(r.passes_ms.get(p), |v| format!("{v:.1}"))).collect();
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {:.1} |",
                r.scene,
                r.scatter_scale,
                r.variant,
                cells.join(" | "),
                r.frame_ms_median
            );
        }
        let _ = writeln!(md);
    }

    if let Some(figure) = figure {
        let _ = writeln!(md, "## Frame rate against the reused frame number N (the thesis's Figure 5.2)\n");
        let _ = writeln!(
            md,
            "dragon, scale 1, adaptive method; a full recompute every N frames (N = 1: every frame). fps in one \
             run on one adapter.\n"
        );
        let _ = writeln!(md, "| mask | N | fps | ms | coverage | differing px (max) |");
        let _ = writeln!(md, "|---|---|---|---|---|---|");
        for f in figure {
            let n = match &f.reuse {
                serde_json::Value::Number(n) => n.to_string(),
                _ => "inf".into(),
            };
            let _ = writeln!(
                md,
                "| {} | {} | {:.2} | {:.1} | {} | {} |",
                f.mask,
                n,
                f.fps,
                f.frame_ms_median,
                percent(f.coverage_mean),
                f.differing_pixels_max.map(|d| d.to_string()).unwrap_or_else(|| "—".into())
            );
        }
        let _ = writeln!(md);
    }
    md
}

// ---------------------------------------------------------------------------------------------
// Charts: drawn into an RGBA buffer with a built-in 5×7 bitmap font.

/// An RGBA8 image to draw on.
struct Canvas {
    w: u32,
    h: u32,
    px: Vec<[u8; 4]>,
}

type Rgb = [u8; 3];

const WHITE: Rgb = [255, 255, 255];
const BLACK: Rgb = [20, 20, 20];
const GREY: Rgb = [110, 110, 110];
const LIGHT: Rgb = [225, 225, 225];
/// Method colours, in the default list's order, then cycled for others.
const PALETTE: [Rgb; 8] = [
    [150, 150, 150],
    [52, 101, 164],
    [230, 140, 30],
    [60, 160, 80],
    [140, 80, 170],
    [200, 60, 60],
    [40, 170, 190],
    [170, 130, 80],
];

fn method_colour(label: &str, index: usize) -> Rgb {
    match label {
        "naive" => PALETTE[0],
        "hybrid" => PALETTE[1],
        "adaptive-thesis" => PALETTE[2],
        "adaptive-exact" => PALETTE[3],
        "adaptive-exact-inf" => PALETTE[4],
        _ => PALETTE[5 + index % 3],
    }
}

/// Glyph rows: 7 above the baseline, 2 for descenders.
const GLYPH_ROWS: i64 = 9;

/// 5×7 glyphs (g, j, p, q, y and the comma reach 2 rows below), one row per byte, bit 4 the
/// leftmost column.
fn glyph(c: char) -> [u8; GLYPH_ROWS as usize] {
    let c = c.to_ascii_lowercase();
    let descender = match c {
        'g' => Some([0x00, 0x00, 0x0f, 0x11, 0x11, 0x11, 0x0f, 0x01, 0x0e]),
        'j' => Some([0x02, 0x00, 0x06, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0c]),
        'p' => Some([0x00, 0x00, 0x1e, 0x11, 0x11, 0x11, 0x1e, 0x10, 0x10]),
        'q' => Some([0x00, 0x00, 0x0f, 0x11, 0x11, 0x11, 0x0f, 0x01, 0x01]),
        'y' => Some([0x00, 0x00, 0x11, 0x11, 0x11, 0x11, 0x0f, 0x01, 0x0e]),
        ',' => Some([0x00, 0x00, 0x00, 0x00, 0x00, 0x0c, 0x0c, 0x04, 0x08]),
        _ => None,
    };
    if let Some(g) = descender {
        return g;
    }
    let g: [u8; 7] = match c {
        '0' => [0x0e, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0e],
        '1' => [0x04, 0x0c, 0x04, 0x04, 0x04, 0x04, 0x0e],
        '2' => [0x0e, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1f],
        '3' => [0x1f, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0e],
        '4' => [0x02, 0x06, 0x0a, 0x12, 0x1f, 0x02, 0x02],
        '5' => [0x1f, 0x10, 0x1e, 0x01, 0x01, 0x11, 0x0e],
        '6' => [0x06, 0x08, 0x10, 0x1e, 0x11, 0x11, 0x0e],
        '7' => [0x1f, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0e, 0x11, 0x11, 0x0e, 0x11, 0x11, 0x0e],
        '9' => [0x0e, 0x11, 0x11, 0x0f, 0x01, 0x02, 0x0c],
        'a' => [0x00, 0x00, 0x0e, 0x01, 0x0f, 0x11, 0x0f],
        'b' => [0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x1e],
        'c' => [0x00, 0x00, 0x0e, 0x10, 0x10, 0x11, 0x0e],
        'd' => [0x01, 0x01, 0x0d, 0x13, 0x11, 0x11, 0x0f],
        'e' => [0x00, 0x00, 0x0e, 0x11, 0x1f, 0x10, 0x0e],
        'f' => [0x06, 0x09, 0x08, 0x1c, 0x08, 0x08, 0x08],
        'h' => [0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x11],
        'i' => [0x04, 0x00, 0x0c, 0x04, 0x04, 0x04, 0x0e],
        'k' => [0x10, 0x10, 0x12, 0x14, 0x18, 0x14, 0x12],
        'l' => [0x0c, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0e],
        'm' => [0x00, 0x00, 0x1a, 0x15, 0x15, 0x11, 0x11],
        'n' => [0x00, 0x00, 0x16, 0x19, 0x11, 0x11, 0x11],
        'o' => [0x00, 0x00, 0x0e, 0x11, 0x11, 0x11, 0x0e],
        'r' => [0x00, 0x00, 0x16, 0x19, 0x10, 0x10, 0x10],
        's' => [0x00, 0x00, 0x0e, 0x10, 0x0e, 0x01, 0x1e],
        't' => [0x08, 0x08, 0x1c, 0x08, 0x08, 0x09, 0x06],
        'u' => [0x00, 0x00, 0x11, 0x11, 0x11, 0x13, 0x0d],
        'v' => [0x00, 0x00, 0x11, 0x11, 0x11, 0x0a, 0x04],
        'w' => [0x00, 0x00, 0x11, 0x11, 0x15, 0x15, 0x0a],
        'x' => [0x00, 0x00, 0x11, 0x0a, 0x04, 0x0a, 0x11],
        'z' => [0x00, 0x00, 0x1f, 0x02, 0x04, 0x08, 0x1f],
        '-' => [0x00, 0x00, 0x00, 0x1f, 0x00, 0x00, 0x00],
        '.' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x0c, 0x0c],
        '×' => [0x00, 0x11, 0x0a, 0x04, 0x0a, 0x11, 0x00],
        ' ' => [0x00; 7],
        ':' => [0x00, 0x0c, 0x0c, 0x00, 0x0c, 0x0c, 0x00],
        '/' => [0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00],
        '(' => [0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02],
        ')' => [0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08],
        '%' => [0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03],
        '=' => [0x00, 0x00, 0x1f, 0x00, 0x1f, 0x00, 0x00],
        '+' => [0x00, 0x04, 0x04, 0x1f, 0x04, 0x04, 0x00],
        '_' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1f],
        _ => [0x0e, 0x11, 0x01, 0x02, 0x04, 0x00, 0x04],
    };
    let mut rows = [0; GLYPH_ROWS as usize];
    rows[..7].copy_from_slice(&g);
    rows
}

impl Canvas {
    fn new(w: u32, h: u32) -> Self {
        Self { w, h, px: vec![[WHITE[0], WHITE[1], WHITE[2], 255]; (w * h) as usize] }
    }

    fn set(&mut self, x: i64, y: i64, c: Rgb) {
        if x >= 0 && y >= 0 && (x as u32) < self.w && (y as u32) < self.h {
            self.px[(y as u32 * self.w + x as u32) as usize] = [c[0], c[1], c[2], 255];
        }
    }

    fn rect(&mut self, x: i64, y: i64, w: i64, h: i64, c: Rgb) {
        for yy in y..y + h {
            for xx in x..x + w {
                self.set(xx, yy, c);
            }
        }
    }

    /// A line `thick` pixels wide (a square brush along Bresenham's line); `dash` > 0 draws
    /// dashes of that length.
    fn line(&mut self, (x0, y0): (i64, i64), (x1, y1): (i64, i64), thick: i64, dash: i64, c: Rgb) {
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
        let (mut x, mut y, mut err) = (x0, y0, dx + dy);
        let mut step = 0;
        loop {
            if dash == 0 || (step / dash) % 2 == 0 {
                self.rect(x - thick / 2, y - thick / 2, thick, thick, c);
            }
            step += 1;
            if x == x1 && y == y1 {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }

    /// Width of `s` in pixels at `scale`.
    fn text_width(s: &str, scale: i64) -> i64 {
        let n = s.chars().count() as i64;
        if n == 0 {
            0
        } else {
            (n * 6 - 1) * scale
        }
    }

    /// Draws `s` with its top-left corner at `(x, y)`; glyphs are 5×7 cells scaled by `scale`.
    fn text(&mut self, x: i64, y: i64, s: &str, scale: i64, c: Rgb) {
        for (i, ch) in s.chars().enumerate() {
            let g = glyph(ch);
            let gx = x + i as i64 * 6 * scale;
            for (row, bits) in g.iter().enumerate() {
                for col in 0..5 {
                    if bits & (0x10 >> col) != 0 {
                        self.rect(gx + col * scale, y + row as i64 * scale, scale, scale, c);
                    }
                }
            }
        }
    }

    fn text_centered(&mut self, cx: i64, y: i64, s: &str, scale: i64, c: Rgb) {
        self.text(cx - Self::text_width(s, scale) / 2, y, s, scale, c);
    }

    /// `s` cut to fit `max_w` pixels.
    fn fit(s: &str, scale: i64, max_w: i64) -> String {
        let max_chars = ((max_w / scale + 1) / 6).max(1) as usize;
        if s.chars().count() <= max_chars {
            s.to_string()
        } else {
            s.chars().take(max_chars.saturating_sub(2)).chain("..".chars()).collect()
        }
    }
}

/// A round tick step giving about `ticks` intervals up to `max`, and the axis top.
fn nice_axis(max: f64, ticks: f64) -> (f64, f64) {
    let max = if max.is_finite() && max > 0.0 { max } else { 1.0 };
    let raw = max / ticks;
    let mag = 10f64.powf(raw.log10().floor());
    let norm = raw / mag;
    let step = mag
        * if norm <= 1.0 {
            1.0
        } else if norm <= 2.0 {
            2.0
        } else if norm <= 5.0 {
            5.0
        } else {
            10.0
        };
    (step, (max / step).ceil() * step)
}

fn tick_label(v: f64, step: f64) -> String {
    let decimals = if step >= 1.0 { 0 } else { (-step.log10().floor()) as usize };
    format!("{v:.decimals$}")
}

/// Plot area and a y axis from 0 to `top` with gridlines and labels.
struct Plot {
    left: i64,
    top_px: i64,
    right: i64,
    bottom: i64,
    top: f64,
}

impl Plot {
    fn y(&self, v: f64) -> i64 {
        self.bottom - ((v / self.top).clamp(0.0, 1.0) * (self.bottom - self.top_px) as f64).round() as i64
    }

    fn draw_axes(&self, c: &mut Canvas, max: f64, label: &str) {
        let (step, top) = nice_axis(max, 5.0);
        debug_assert!((top - self.top).abs() < 1e-9);
        let mut v = 0.0;
        while v <= top + step * 1e-6 {
            let y = self.y(v);
            c.line((self.left, y), (self.right, y), 1, 0, LIGHT);
            let t = tick_label(v, step);
            c.text(self.left - 8 - Canvas::text_width(&t, 2), y - 7, &t, 2, BLACK);
            v += step;
        }
        c.line((self.left, self.top_px), (self.left, self.bottom), 2, 0, BLACK);
        c.line((self.left, self.bottom), (self.right, self.bottom), 2, 0, BLACK);
        c.text(self.left - 8 - Canvas::text_width(label, 2), self.top_px - 26, label, 2, GREY);
    }
}

/// A legend row (wrapping) of colour swatches and labels, starting at `(x, y)`; returns its height.
fn legend(c: &mut Canvas, x: i64, y: i64, max_x: i64, items: &[(String, Rgb)]) -> i64 {
    let (mut cx, mut cy) = (x, y);
    for (label, colour) in items {
        let w = 16 + 8 + Canvas::text_width(label, 2) + 24;
        if cx + w > max_x && cx > x {
            cx = x;
            cy += 24;
        }
        c.rect(cx, cy, 16, 14, *colour);
        c.text(cx + 24, cy, label, 2, BLACK);
        cx += w;
    }
    cy - y + 24
}

fn chart_title(info: &RunInfo<'_>, what: &str) -> String {
    format!("{what}, {}x{}, {} frames, on {}", info.size[0], info.size[1], info.frames, info.adapter.name)
}

/// Grouped bars: per scene, fps of each method at scale 1 (the smallest scale measured if 1 was not).
fn bar_chart(info: &RunInfo<'_>, rows: &[Row]) -> Canvas {
    let scale = rows.iter().map(|r| r.scatter_scale).min().unwrap_or(1);
    let rows: Vec<&Row> = rows.iter().filter(|r| r.scatter_scale == scale).collect();
    let mut scenes: Vec<&str> = Vec::new();
    let mut methods: Vec<&str> = Vec::new();
    for r in &rows {
        if !scenes.contains(&r.scene.as_str()) {
            scenes.push(&r.scene);
        }
        if !methods.contains(&r.variant.as_str()) {
            methods.push(&r.variant);
        }
    }
    let (w, h) = (1200u32, 640u32);
    let mut c = Canvas::new(w, h);
    let title = chart_title(info, &format!("fps per method (scatter scale {scale})"));
    c.text(20, 16, &Canvas::fit(&title, 2, w as i64 - 40), 2, BLACK);
    let items: Vec<(String, Rgb)> =
        methods.iter().enumerate().map(|(i, m)| (m.to_string(), method_colour(m, i))).collect();
    let legend_h = legend(&mut c, 110, 46, w as i64 - 20, &items);
    let max = rows.iter().map(|r| r.fps).fold(0.0, f64::max);
    let (_, top) = nice_axis(max, 5.0);
    let plot = Plot { left: 110, top_px: 46 + legend_h + 40, right: w as i64 - 20, bottom: h as i64 - 60, top };
    plot.draw_axes(&mut c, max, "fps");
    if scenes.is_empty() {
        return c;
    }
    let group_w = (plot.right - plot.left) / scenes.len() as i64;
    let bar_w = ((group_w - 24) / methods.len().max(1) as i64).max(2);
    for (si, scene) in scenes.iter().enumerate() {
        let gx = plot.left + si as i64 * group_w + 12;
        for (mi, method) in methods.iter().enumerate() {
            let Some(r) = rows.iter().find(|r| r.scene == *scene && r.variant == *method) else { continue };
            let x = gx + mi as i64 * bar_w;
            let y = plot.y(r.fps);
            c.rect(x + 1, y, bar_w - 2, plot.bottom - y, method_colour(method, mi));
            let v = format!("{:.2}", r.fps);
            if Canvas::text_width(&v, 1) <= bar_w {
                c.text_centered(x + bar_w / 2, y - 10, &v, 1, BLACK);
            }
        }
        let label = Canvas::fit(scene, 2, group_w - 8);
        c.text_centered(plot.left + si as i64 * group_w + group_w / 2, plot.bottom + 14, &label, 2, BLACK);
    }
    c
}

/// Figure 5.2: fps against N ∈ {1,…,8, inf}, one line per mask, hybrid as a dashed line.
fn figure52_chart(info: &RunInfo<'_>, figure: &[Figure52Row], hybrid_fps: Option<f64>) -> Canvas {
    let (w, h) = (960u32, 560u32);
    let mut c = Canvas::new(w, h);
    let title = chart_title(info, "dragon: fps against reused frame number n");
    c.text(20, 16, &Canvas::fit(&title, 2, w as i64 - 40), 2, BLACK);
    let mut masks: Vec<&str> = Vec::new();
    for f in figure {
        if !masks.contains(&f.mask) {
            masks.push(f.mask);
        }
    }
    let colour = |m: &str| method_colour(&format!("adaptive-{m}"), 0);
    let mut items: Vec<(String, Rgb)> = masks.iter().map(|m| (format!("adaptive-{m}"), colour(m))).collect();
    if hybrid_fps.is_some() {
        items.push(("hybrid".into(), method_colour("hybrid", 0)));
    }
    let legend_h = legend(&mut c, 110, 46, w as i64 - 20, &items);
    let max = figure.iter().map(|f| f.fps).chain(hybrid_fps).fold(0.0, f64::max);
    let (_, top) = nice_axis(max, 5.0);
    let plot = Plot { left: 110, top_px: 46 + legend_h + 40, right: w as i64 - 40, bottom: h as i64 - 70, top };
    plot.draw_axes(&mut c, max, "fps");
    let labels: Vec<String> = (1..=8).map(|n: u32| n.to_string()).chain(["inf".to_string()]).collect();
    let x_of = |i: usize| plot.left + 30 + (i as i64) * (plot.right - plot.left - 60) / (labels.len() as i64 - 1);
    for (i, l) in labels.iter().enumerate() {
        c.line((x_of(i), plot.bottom), (x_of(i), plot.bottom + 6), 2, 0, BLACK);
        c.text_centered(x_of(i), plot.bottom + 14, l, 2, BLACK);
    }
    c.text_centered((plot.left + plot.right) / 2, plot.bottom + 40, "reused frame number n", 2, GREY);
    if let Some(hf) = hybrid_fps {
        let y = plot.y(hf);
        c.line((plot.left, y), (plot.right, y), 2, 8, method_colour("hybrid", 0));
    }
    for m in &masks {
        let points: Vec<(i64, i64)> = figure
            .iter()
            .filter(|f| f.mask == *m)
            .filter_map(|f| {
                let label = match &f.reuse {
                    serde_json::Value::Number(n) => n.to_string(),
                    _ => "inf".into(),
                };
                labels.iter().position(|l| *l == label).map(|i| (x_of(i), plot.y(f.fps)))
            })
            .collect();
        for pair in points.windows(2) {
            c.line(pair[0], pair[1], 3, 0, colour(m));
        }
        for p in &points {
            c.rect(p.0 - 4, p.1 - 4, 9, 9, colour(m));
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn methods_parse_with_masks_and_reuse() {
        let m = parse_methods("naive,hybrid,adaptive,adaptive-exact-inf,adaptive-thesis-5").unwrap();
        let labels: Vec<String> = m.iter().map(MethodSpec::label).collect();
        // `adaptive` is adaptive-exact at the default N, so four distinct methods.
        assert_eq!(labels, ["naive", "hybrid", "adaptive-exact", "adaptive-exact-inf", "adaptive-thesis-5"]);
        assert_eq!(m[3].reuse, None);
        assert_eq!(m[4].reuse_json(), serde_json::json!(5));
        assert_eq!(m[3].reuse_json(), serde_json::json!("inf"));
        assert!(m[0].reuse_json().is_null());
        for bad in ["fast", "adaptive-magic", "adaptive-", ""] {
            let e = parse_methods(bad).unwrap_err().to_string();
            assert!(e.contains("valid methods"), "{bad}: {e}");
        }
        for bad in ["adaptive-exact-0", "adaptive-exact-x"] {
            let e = parse_methods(bad).unwrap_err().to_string();
            assert!(e.contains(bad) && e.contains("reused frame number"), "{bad}: {e}");
        }
        assert!(parse_methods("fast").unwrap_err().to_string().contains("`fast`"));
    }

    #[test]
    fn scales_parse_and_reject() {
        assert_eq!(parse_scales("1, 2,2").unwrap(), [1, 2]);
        assert!(parse_scales("3").is_err());
    }

    #[test]
    fn nice_axes_are_round() {
        assert_eq!(nice_axis(2.3, 5.0), (0.5, 2.5));
        assert_eq!(nice_axis(47.0, 5.0), (10.0, 50.0));
        assert_eq!(tick_label(1.5, 0.5), "1.5");
        assert_eq!(tick_label(20.0, 10.0), "20");
    }

    #[test]
    fn every_label_character_has_a_glyph() {
        let unknown = glyph('\u{1}');
        for ch in "0123456789abcdefghijklmnopqrstuvwxyz-.× :/()%,=+_".chars() {
            assert!(glyph(ch) != unknown, "{ch}");
        }
    }

    #[test]
    fn ideal_is_fixed_passes_plus_coverage_times_hybrid_scatter() {
        let records = |passes: Vec<(&'static str, f64)>, coverage: f64| {
            vec![FrameRecord {
                frame_ms: 100.0,
                passes_ms: passes,
                coverage,
                tile_coverage: coverage,
                full: false,
                arm: "fine",
                differing_pixels: None,
                max_abs_diff: None,
            }]
        };
        let hybrid = MethodSpec { method: Method::Hybrid, mask: None, reuse: None };
        let adaptive = MethodSpec { method: Method::Adaptive, mask: Some("exact"), reuse: Some(3) };
        let mut rows = vec![
            summarize("dragon", &hybrid, 1, &records(vec![("surface", 10.0), ("scatter", 80.0)], 1.0), None, 0.0),
            summarize(
                "dragon",
                &adaptive,
                1,
                &records(vec![("surface", 10.0), ("mask", 5.0), ("changed texels", 2.0), ("scatter", 30.0)], 0.25),
                None,
                0.0,
            ),
        ];
        fill_ideal(&mut rows);
        assert!(rows[0].ideal_ms.is_none());
        assert_eq!(rows[1].ideal_ms, Some(10.0 + 0.25 * 80.0));
        assert_eq!(rows[1].actual_over_ideal, Some(100.0 / 30.0));
    }
}
