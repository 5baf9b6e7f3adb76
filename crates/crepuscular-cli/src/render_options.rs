//! The render options `render` and `view` share: one clap group ([`RenderOptionArgs`], flattened
//! into both commands so that their flags, defaults, help and messages are written once), the
//! value enums and parsers behind them (`bench` uses the parsers too), and how they become the
//! library's [`RenderOptions`].
//!
//! No paper: command-line plumbing.

use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::Args;
use crepuscular::{Base, MaskKind, MaskedPass, Method, Precision, RenderOptions, Reuse, ScatterScale, ShadowFilter};

/// The clap parser of one of the library's named options: `names` (from the library's `ALL` and
/// `name`) are the possible values help and errors list, and the library's `FromStr` parses
/// them, so the command line declares no vocabulary of its own.
fn named<T>(all: &[T], name: fn(T) -> &'static str) -> impl TypedValueParser<Value = T>
where
    T: Copy + std::str::FromStr<Err = crepuscular::Error> + Send + Sync + 'static,
{
    PossibleValuesParser::new(all.iter().map(|&t| name(t)).collect::<Vec<_>>()).try_map(|s| s.parse::<T>())
}

/// `--method`: the library's [`Method`] by its name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MethodArg(pub Method);

impl MethodArg {
    /// The renderer's method.
    pub fn method(self) -> Method {
        self.0
    }

    /// The clap parser: every method's name.
    pub fn parser() -> impl TypedValueParser<Value = MethodArg> {
        named(&Method::ALL, Method::name).map(MethodArg)
    }
}

/// `--precision`: `auto` (measured) or one of the library's [`Precision`]s by its name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PrecisionArg(pub Option<Precision>);

impl PrecisionArg {
    /// The renderer's option (`None`: measured).
    pub fn precision(self) -> Option<Precision> {
        self.0
    }

    /// The clap parser: `auto` and every precision's name.
    pub fn parser() -> impl TypedValueParser<Value = PrecisionArg> {
        let names: Vec<&'static str> = std::iter::once("auto").chain(Precision::ALL.map(Precision::name)).collect();
        PossibleValuesParser::new(names).try_map(|s| match s.as_str() {
            "auto" => Ok(PrecisionArg(None)),
            name => name.parse::<Precision>().map(|p| PrecisionArg(Some(p))),
        })
    }
}

/// The masks the command line offers (`all` is the library's full recompute, not a choice).
const MASKS: [MaskKind; 2] = [MaskKind::Exact, MaskKind::Thesis];

/// The render options of `render` and `view` (`--method` is each command's own, with the
/// same default: the library's `DEFAULT_METHOD`).
#[derive(Args, Clone, Copy)]
pub struct RenderOptionArgs {
    /// Method the adaptive method recomputes its masked pixels with.
    #[arg(long, default_value = "analytic", value_parser = named(&Base::ALL, Base::name))]
    pub base: Base,
    /// Scattering resolution divisor (1, 2 or 4), with depth-aware upsampling.
    #[arg(long, default_value = "1", value_parser = parse_scatter_scale, allow_negative_numbers = true)]
    pub scatter_scale: ScatterScale,
    /// Temporal mask of the adaptive method.
    #[arg(long, default_value = "exact", value_parser = named(&MASKS, MaskKind::name))]
    pub mask: MaskKind,
    /// Reused frame number N of the adaptive method: a full recompute every N frames, or `inf`.
    #[arg(long, default_value = "3", value_parser = parse_reuse, allow_negative_numbers = true)]
    pub reuse: Reuse,
    /// Form of the adaptive method's masked scattering.
    #[arg(long, default_value = "tiles", value_parser = named(&MaskedPass::ALL, MaskedPass::name))]
    pub masked_pass: MaskedPass,
    /// Coverage above which the adaptive method recomputes everything instead (judged on the
    /// last masked frame; above 1 disables the fallback, the measured-cost rule included).
    /// A fraction in [0, 2].
    #[arg(long, default_value_t = crepuscular::DEFAULT_FALLBACK_COVERAGE,
          value_parser = parse_fallback, allow_negative_numbers = true)]
    pub fallback: f64,
    /// Precision of the exact mask: each reuses bit-exactly, a tighter one recomputes fewer
    /// pixels but costs more to test.
    #[arg(long, default_value = "auto", value_parser = PrecisionArg::parser())]
    pub precision: PrecisionArg,
    /// Samples per ray of the raymarch method, whatever the ray's length (1 to 65536).
    #[arg(long, default_value_t = crepuscular::DEFAULT_RAYMARCH_STEPS, allow_negative_numbers = true)]
    pub raymarch_steps: u32,
    /// Image pixels per froxel along x and y (froxel method, 1 to 64).
    #[arg(long, default_value_t = 8, allow_negative_numbers = true)]
    pub froxel_tile: u32,
    /// Depth slices of the froxel grid (1 to 1024).
    #[arg(long, default_value_t = 64, allow_negative_numbers = true)]
    pub froxel_slices: u32,
    /// View depth c (m) of the froxel slices' distribution ln(1 + z/c): even below, exponential
    /// beyond (default: the grid's far end, the objects' deepest visible point, / 16). In [0.02, 1.6e6 /
    /// slices] m: from the near plane to where the slices stop being distinct in f32.
    #[arg(long, allow_negative_numbers = true)]
    pub froxel_depth_scale: Option<f32>,
    /// Weight of last frame's froxel grid, in [0, 1) (0: none, each froxel sampled at its
    /// centre; engines use 0.9); with history one Halton point a frame, the same in every froxel
    /// (four where there is no history yet).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub froxel_history: f32,
    /// Shadow-map filter of the in-scattering: bilinear 2×2 PCF (the marching methods'
    /// default), hard (one comparison; analytic's default) or box (even 2×2 PCF, which analytic
    /// integrates exactly with four walks). Default: the method's own.
    #[arg(long, value_parser = named(&ShadowFilter::ALL, ShadowFilter::name))]
    pub shadow_filter: Option<ShadowFilter>,
    /// GPU memory the passes may allocate, in MiB (1 to 1048576; default 640, which keeps any
    /// accepted input under 1 GB resident on lavapipe). Computed before anything is made: a
    /// shadow map or image over it is refused, with the largest shadow_map_size that fits.
    #[arg(long, default_value_t = crepuscular::DEFAULT_MEMORY_BUDGET >> 20,
          value_parser = clap::value_parser!(u64).range(1..=1 << 20), allow_negative_numbers = true)]
    pub memory_budget: u64,
    /// Scatter every light over the whole grid instead of over its cull rectangle (the screen
    /// part where its rays can meet its cone or fog box): the same bits, slower; for comparison.
    #[arg(long)]
    pub no_light_culling: bool,
}

impl RenderOptionArgs {
    /// The renderer's options for an image of `size` (the scene's quality settings kept:
    /// `render` sets `march_step` and `max_samples` from its own flags).
    pub fn to_options(self, size: [u32; 2], method: Method) -> RenderOptions {
        RenderOptions {
            size,
            method,
            base: self.base,
            scatter_scale: self.scatter_scale,
            mask: self.mask,
            reuse: self.reuse,
            fallback_coverage: self.fallback,
            precision: self.precision.precision(),
            masked_pass: self.masked_pass,
            march_step: None,
            max_samples: None,
            raymarch_steps: self.raymarch_steps,
            froxel: crepuscular::FroxelOptions {
                tile: self.froxel_tile,
                slices: self.froxel_slices,
                depth_scale: self.froxel_depth_scale,
                history: self.froxel_history,
            },
            shadow_filter: self.shadow_filter,
            memory_budget: self.memory_budget << 20,
            cull_lights: !self.no_light_culling,
        }
    }
}

/// `--fallback`: a coverage fraction in [0, 2] (above 1 turns the fallback off; anything
/// larger is most likely a percentage typed by mistake).
pub fn parse_fallback(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && (0.0..=2.0).contains(&v) => Ok(v),
        _ => Err(format!(
            "must be a coverage fraction in [0, 2] (0.85 means 85 %; above 1 turns the fallback off), got `{s}`"
        )),
    }
}

/// `--reuse`: a frame count in [1, `u32::MAX`], or `inf`.
pub fn parse_reuse(s: &str) -> Result<Reuse, String> {
    match s {
        "inf" => Ok(Reuse::Never),
        _ => match s.parse::<u32>() {
            Ok(n) if n >= 1 => Ok(Reuse::every(n).map_err(|e| e.to_string())?),
            _ => Err(format!("must be a whole number in [1, {}] or `inf`, got `{s}`", u32::MAX)),
        },
    }
}

/// `--scatter-scale`: 1, 2 or 4.
pub fn parse_scatter_scale(s: &str) -> Result<ScatterScale, String> {
    match s {
        "1" => Ok(ScatterScale::Full),
        "2" => Ok(ScatterScale::Half),
        "4" => Ok(ScatterScale::Quarter),
        _ => Err(format!("must be 1, 2 or 4, got `{s}`")),
    }
}
