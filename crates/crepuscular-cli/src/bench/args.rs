//! `crepuscular bench`'s command line and what it asks for: [`BenchArgs`], the `--methods` and
//! `--scales` grammars, the scenes, and the [`Plan`] of cells they make, all checked before the
//! GPU is touched.
//!
//! No paper: command-line plumbing.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use clap::Args;
use crepuscular::renderer::{Base, Method, Renderer};
use crepuscular::scene::builtin::{resolve_scene, BUILTIN_SCENES, THESIS_SCENES};
use crepuscular::scene::Scene;
use crepuscular::{MaskKind, Precision, ShadowFilter};

use crate::render::parse_size;

/// Methods benchmarked when `--methods` is not given.
pub const DEFAULT_METHODS: &str = "naive,hybrid,adaptive-thesis,adaptive-exact,adaptive-exact-inf";
/// Default image size (issue 5: the full bench at this size on two CPU cores with lavapipe).
pub const DEFAULT_SIZE: &str = "640x360";
/// The reused frame number of an adaptive method named without one (the thesis's default).
pub(super) const DEFAULT_REUSE: u32 = 3;

/// Mask names `bench` knows, in the order tables list them.
const MASK_NAMES: [&str; 2] = ["thesis", "exact"];

/// The mask kind of a mask name; `None` where this build of the library lacks it.
pub(super) fn mask_kind(name: &str) -> Option<MaskKind> {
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
    /// Comma-separated methods: naive, hybrid, analytic, adaptive-<mask>[-N|-inf] with mask thesis or exact
    /// and N the reused frame number (default 3); `adaptive` alone is adaptive-exact. A suffix
    /// `+hard`, `+box` or `+bilinear` sets the shadow filter (e.g. `analytic+box`).
    #[arg(long, default_value = DEFAULT_METHODS)]
    pub methods: String,
    /// Comma-separated scattering resolution divisors (1, 2 or 4).
    #[arg(long, default_value = "1,2", allow_hyphen_values = true)]
    pub scales: String,
    /// Timed frames per cell: frames 0..N of each scene (capped by the scene's timeline). The
    /// default keeps the whole default bench at 640x360 within 20 minutes on a 2-core lavapipe
    /// machine (docs/BENCHMARKS.md).
    #[arg(long, default_value_t = 20, allow_negative_numbers = true)]
    pub frames: u32,
    /// Frames rendered and discarded by each cell's renderer before timing (they also let an
    /// adaptive cell's schedule try its ways of rendering: full, then each precision, twice).
    #[arg(long, default_value_t = 6, allow_negative_numbers = true)]
    pub warmup: u32,
    /// The adaptive cells' fallback: predicted coverage above which they recompute everything,
    /// as in `render --fallback` (above 1 disables it, the measured-cost rule included).
    /// Figure 5.2 always runs without it, as the thesis did. A fraction in [0, 2].
    #[arg(long, default_value_t = crepuscular::renderer::DEFAULT_FALLBACK_COVERAGE,
          value_parser = crate::render_options::parse_fallback, allow_negative_numbers = true)]
    pub fallback: f64,
    /// Precision of the exact mask in the adaptive-exact cells, as in `render --precision`.
    #[arg(long, default_value = "auto", value_parser = crate::render_options::PrecisionArg::parser())]
    pub precision: crate::render_options::PrecisionArg,
    /// Image size WIDTHxHEIGHT.
    #[arg(long, default_value = DEFAULT_SIZE, allow_hyphen_values = true)]
    pub size: String,
    /// Output directory (locked while the bench runs; an earlier bench's outputs in it are
    /// replaced).
    #[arg(long, default_value = "out/bench")]
    pub out: PathBuf,
    /// Also measure the thesis's Figure 5.2: frame rate against the reused frame number N in
    /// 1..8 and inf, on dragon at scale 1, for both masks (figure52.png, tables).
    #[arg(long)]
    pub figure52: bool,
    /// Skip the full-recompute reference: no differing pixels, no true change.
    #[arg(long)]
    pub no_check: bool,
    /// Render the cells of one scene and scale frame by frame in turn (frame i of every
    /// method, then frame i + 1), each with its own renderer, so that a change in the
    /// machine's load hits them alike; without it each cell runs whole, one after another.
    #[arg(long)]
    pub interleave: bool,
    /// Instead of the matrix: error against frame time of our methods and the field's peers
    /// (raymarch, froxel), each method's quality knob swept, against naive at the scene's
    /// march step / 16 (pareto.json, pareto.md, pareto-<scene>.png); uses --scenes, --size,
    /// --frames, --warmup and --out only.
    #[arg(long)]
    pub pareto: bool,
    /// With --pareto: only the temporal configurations and their twins (adaptive-exact-inf over
    /// analytic at scale 1 and over hybrid at the scene's step, beside analytic and hybrid;
    /// froxel at Unreal's and Godot's defaults with and without history), for long animations.
    #[arg(long)]
    pub temporal_only: bool,
    /// Instead of the matrix: frame and per-pass time against the number of lights, at each of
    /// these comma-separated counts (1..=16), in a street of lamps each lighting a small part of
    /// the view (lights.json, lights.md, lights.png); uses --size, --frames, --warmup and --out
    /// only.
    #[arg(long, value_name = "COUNTS")]
    pub lights: Option<String>,
    /// Instead of the matrix: what anti-aliased edges cost at each of these comma-separated
    /// samples per pixel side (1..=8; `render --aa`), per scene of --scenes, analytic: frame and
    /// per-pass time (antialias.json, antialias.md); uses --scenes, --size, --frames, --warmup
    /// and --out only.
    #[arg(long, value_name = "FACTORS")]
    pub antialias: Option<String>,
}

/// One benchmarked method: a [`Method`] and, for `adaptive`, its base method, mask and reused
/// frame number.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct MethodSpec {
    pub(super) method: Method,
    /// The adaptive method's base (`hybrid` for the other methods; unused there).
    pub(super) base: Base,
    /// Mask name (adaptive only).
    pub(super) mask: Option<&'static str>,
    /// Reused frame number (adaptive only; `None` = inf).
    pub(super) reuse: Option<u32>,
    /// The shadow-map filter asked for with a `+hard`, `+box` or `+bilinear` suffix; `None`: the
    /// method's own.
    pub(super) filter: Option<ShadowFilter>,
}

impl MethodSpec {
    /// The name `--methods` takes and the tables show.
    pub(super) fn label(&self) -> String {
        // Over analytic: `adaptive-analytic-exact…` (over hybrid, the thesis's, no base named).
        let base = match self.base {
            Base::Hybrid => "",
            Base::Analytic => "analytic-",
        };
        let name = match self.mask {
            None => self.method.name().to_string(),
            Some(mask) => match self.reuse {
                Some(DEFAULT_REUSE) => format!("adaptive-{base}{mask}"),
                Some(n) => format!("adaptive-{base}{mask}-{n}"),
                None => format!("adaptive-{base}{mask}-inf"),
            },
        };
        match self.filter {
            None => name,
            Some(f) => format!("{name}+{}", f.name()),
        }
    }

    pub(super) fn is_adaptive(&self) -> bool {
        self.method == Method::Adaptive
    }

    /// The method that computes the in-scattering (an adaptive method's base).
    pub(super) fn scattering_method(&self) -> Method {
        if self.is_adaptive() {
            self.base.method()
        } else {
            self.method
        }
    }

    pub(super) fn reuse_json(&self) -> serde_json::Value {
        match (self.is_adaptive(), self.reuse) {
            (false, _) => serde_json::Value::Null,
            (true, Some(n)) => n.into(),
            (true, None) => "inf".into(),
        }
    }
}

fn valid_methods() -> String {
    format!(
        "naive, hybrid, raymarch, froxel, analytic, adaptive, {}, adaptive-analytic, adaptive-analytic-exact (over analytic) (each adaptive one optionally with -N or -inf, the reused frame number, default {DEFAULT_REUSE}; e.g. adaptive-exact-inf, adaptive-analytic-exact-inf)",
        MASK_NAMES.map(|m| format!("adaptive-{m}")).join(", ")
    )
}

/// Parses one `--methods` entry: a method, optionally with a shadow filter (`analytic+box`).
fn parse_method(s: &str) -> anyhow::Result<MethodSpec> {
    let Some((name, filter)) = s.split_once('+') else { return parse_plain_method(s) };
    let filter = match filter {
        "bilinear" => ShadowFilter::Bilinear,
        "hard" => ShadowFilter::Hard,
        "box" => ShadowFilter::Box,
        _ => bail!("method `{s}`: unknown shadow filter `{filter}`; valid filters: bilinear, hard, box"),
    };
    Ok(MethodSpec { filter: Some(filter), ..parse_plain_method(name)? })
}

/// Parses a `--methods` entry without a filter suffix.
fn parse_plain_method(s: &str) -> anyhow::Result<MethodSpec> {
    let unknown = || anyhow::anyhow!("unknown method `{s}`; valid methods: {}", valid_methods());
    let plain = |method| Ok(MethodSpec { method, base: Base::Hybrid, mask: None, reuse: None, filter: None });
    match s {
        "naive" => return plain(Method::Naive),
        "hybrid" => return plain(Method::Hybrid),
        "raymarch" => return plain(Method::Raymarch),
        "froxel" => return plain(Method::Froxel),
        "analytic" => return plain(Method::Analytic),
        "adaptive" | "adaptive-analytic" => {
            let base = if s == "adaptive" { Base::Hybrid } else { Base::Analytic };
            let reuse = Some(DEFAULT_REUSE);
            return Ok(MethodSpec { method: Method::Adaptive, base, mask: Some("exact"), reuse, filter: None });
        }
        _ => {}
    }
    let rest = s.strip_prefix("adaptive-").ok_or_else(unknown)?;
    let (base, rest) = match rest.strip_prefix("analytic-") {
        Some(rest) => (Base::Analytic, rest),
        None => (Base::Hybrid, rest),
    };
    let (mask, reuse) = match rest.split_once('-') {
        None => (rest, Some(DEFAULT_REUSE)),
        Some((mask, "inf")) => (mask, None),
        Some((mask, n)) => match n.parse::<u32>() {
            Ok(n) if n >= 1 => (mask, Some(n)),
            _ => bail!("method `{s}`: the reused frame number must be a whole number ≥ 1 or `inf`, got `{n}`"),
        },
    };
    let mask = MASK_NAMES.iter().copied().find(|m| *m == mask).ok_or_else(unknown)?;
    if base == Base::Analytic && mask != "exact" {
        bail!("method `{s}`: adaptive over analytic takes the exact mask only (the thesis mask draws shadow volumes)");
    }
    Ok(MethodSpec { method: Method::Adaptive, base, mask: Some(mask), reuse, filter: None })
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
pub(super) fn resolve_scenes(arg: Option<&str>) -> anyhow::Result<Vec<Scene>> {
    let names: Vec<String> = match arg {
        None => BUILTIN_SCENES[..THESIS_SCENES].iter().map(|(n, _)| n.to_string()).collect(),
        Some(s) => s.split(',').map(str::trim).filter(|p| !p.is_empty()).map(String::from).collect(),
    };
    if names.is_empty() {
        bail!("--scenes is empty; built-in scenes: {}", builtin_names());
    }
    let mut scenes: Vec<Scene> = Vec::new();
    for name in &names {
        let is_builtin = BUILTIN_SCENES.iter().any(|(n, _)| n == name);
        if !is_builtin && !Path::new(name).exists() {
            bail!("unknown scene `{name}`: neither a built-in scene ({}) nor a scene file", builtin_names());
        }
        // The same resolution as `render`: a path that is a directory or not a regular file
        // says so.
        let scene = crate::scene_arg::resolve(name).with_context(|| format!("loading scene `{name}`"))?;
        if !scenes.iter().any(|s| s.name == scene.name) {
            scenes.push(scene);
        }
    }
    Ok(scenes)
}

fn builtin_names() -> String {
    BUILTIN_SCENES.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
}

/// One cell of the matrix.
pub(super) struct Cell {
    /// Index into [`Plan::scenes`].
    pub(super) scene: usize,
    pub(super) spec: MethodSpec,
    pub(super) scale: u32,
}

/// The reused frame numbers of Figure 5.2: 1 to 8, then inf.
pub(super) const FIGURE52_REUSE: [Option<u32>; 9] =
    [Some(1), Some(2), Some(3), Some(4), Some(5), Some(6), Some(7), Some(8), None];

/// Everything a bench run will do, resolved from [`BenchArgs`].
pub(super) struct Plan {
    pub(super) size: [u32; 2],
    /// The scenes asked for, then dragon when `--figure52` needs it and it was not among them.
    pub(super) scenes: Vec<Scene>,
    /// The matrix runs over `scenes[..matrix_scenes]`.
    pub(super) matrix_scenes: usize,
    /// The methods measured (those whose mask this build lacks left out).
    pub(super) methods: Vec<MethodSpec>,
    pub(super) scales: Vec<u32>,
    /// Scene × scale × method, in that nesting.
    pub(super) cells: Vec<Cell>,
    /// `--figure52` was given.
    pub(super) figure52: bool,
    /// Dragon's index in `scenes` when `--figure52` was given.
    pub(super) figure_scene: Option<usize>,
    /// The masks Figure 5.2 measures (none without `--figure52`).
    pub(super) figure_masks: Vec<&'static str>,
    /// `--frames`: frames `0..frames` of each scene, capped by its timeline.
    pub(super) frames: u32,
    pub(super) warmup: u32,
    pub(super) fallback: f64,
    pub(super) precision: Option<Precision>,
    /// Adaptive cells are checked against a full recompute (not `--no-check`).
    pub(super) check: bool,
    /// `--interleave`: the cells of one scene and scale take their frames in turn.
    pub(super) interleave: bool,
    /// What was asked for but is not in this build.
    pub(super) notes: Vec<String>,
}

impl Plan {
    /// Parses and checks `args`, and loads the scenes.
    pub(super) fn new(args: &BenchArgs) -> anyhow::Result<Plan> {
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

        let mut notes = Vec::new();
        let unavailable: Vec<&str> = MASK_NAMES.iter().copied().filter(|m| mask_kind(m).is_none()).collect();
        let asked_unavailable: Vec<&str> = unavailable
            .iter()
            .copied()
            .filter(|m| methods.iter().any(|s| s.mask == Some(m)) || args.figure52)
            .collect();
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
        if cells.is_empty() && figure_masks.is_empty() {
            bail!("nothing to measure: {}", notes.join(" "));
        }
        // Every (scene, method) pair the run would measure is checked before any cell runs (a
        // pair the scene's light or medium rules out used to fail only when its turn came,
        // after the earlier cells).
        let mut pairs: Vec<(usize, String, Method)> = Vec::new();
        for c in &cells {
            let pair = (c.scene, c.spec.label(), c.spec.scattering_method());
            if !pairs.contains(&pair) {
                pairs.push(pair);
            }
        }
        if let Some(i) = figure_scene.filter(|_| !figure_masks.is_empty()) {
            // Figure 5.2: adaptive over hybrid.
            pairs.push((i, "adaptive (--figure52)".into(), Method::Hybrid));
        }
        let unsupported: Vec<String> = pairs
            .iter()
            .filter_map(|(scene, label, method)| {
                let why = Renderer::supports(&scenes[*scene], *method).err()?;
                Some(format!("{} × {label}: {why}", crate::console::shown(&scenes[*scene].name)))
            })
            .collect();
        if !unsupported.is_empty() {
            bail!(
                "{} (scene, method) pair{} cannot be measured, so nothing was run: {} (leave the method out of \
                 --methods or the scene out of --scenes)",
                unsupported.len(),
                if unsupported.len() == 1 { "" } else { "s" },
                unsupported.join("; ")
            );
        }
        Ok(Plan {
            size,
            scenes,
            matrix_scenes,
            methods,
            scales,
            cells,
            figure52: args.figure52,
            figure_scene,
            figure_masks,
            frames: args.frames,
            warmup: args.warmup,
            fallback: args.fallback,
            precision: args.precision.precision(),
            check: !args.no_check,
            interleave: args.interleave,
            notes,
        })
    }

    /// Timed frames of `scene`: `--frames`, capped by its timeline, at least 1.
    pub(super) fn frames_of(&self, scene: &Scene) -> u32 {
        self.frames.min(scene.timeline.frames).max(1)
    }

    /// Figure 5.2's scene, when it has masks to measure.
    pub(super) fn figure(&self) -> Option<&Scene> {
        self.figure_scene.filter(|_| !self.figure_masks.is_empty()).map(|i| &self.scenes[i])
    }

    /// Whether `name` at `scale` is the reference Figure 5.2 reuses (dragon at scale 1).
    pub(super) fn is_figure_reference(&self, name: &str, scale: u32, base: Base) -> bool {
        self.figure_scene.is_some_and(|i| self.scenes[i].name == name) && scale == 1 && base == Base::Hybrid
    }

    /// Every frame the run renders (warm-up and references included), for the progress bar.
    pub(super) fn total_frames(&self) -> u64 {
        let mut total: u64 = 0;
        // One reference per scene, scale and base method of the adaptive cells checked.
        let mut references_needed: Vec<(usize, u32, Base)> = Vec::new();
        for c in &self.cells {
            total += self.warmup as u64 + self.frames_of(&self.scenes[c.scene]) as u64;
            let key = (c.scene, c.scale, c.spec.base);
            if self.check && c.spec.is_adaptive() && !references_needed.contains(&key) {
                references_needed.push(key);
            }
        }
        if let Some(fs) = self.figure_scene.filter(|_| !self.figure_masks.is_empty()) {
            let n = self.frames_of(&self.scenes[fs]) as u64;
            total += (self.figure_masks.len() * FIGURE52_REUSE.len()) as u64 * (self.warmup as u64 + n);
            if self.check && !references_needed.contains(&(fs, 1, Base::Hybrid)) {
                total += n;
            }
        }
        total + references_needed.iter().map(|&(s, _, _)| self.frames_of(&self.scenes[s]) as u64).sum::<u64>()
    }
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
}
