//! The vocabulary: every type a caller sets or reads, with no GPU and no scene dependency (the
//! ground floor of the layers: vocabulary → scene → gpu → passes → core → host API → harness).
//! The methods and their options ([`Method`], [`Base`], [`ShadowFilter`], [`ScatterScale`],
//! [`Reuse`], [`MaskedPass`], [`MaskKind`], [`Precision`], [`FroxelOptions`], gathered in
//! [`RenderOptions`]), how an adaptive frame was rendered ([`Arm`]) and the frame statistics
//! ([`FrameTicket`], [`FrameStats`], [`MaskTile`]). The enums parse and print the names the
//! command line and the scene files use (`FromStr`, `Display`); validation errors name fields,
//! not command-line flags.
//!
//! No paper: the options of the thesis (H.-Y. Lin: the reused frame number, the mask) and of
//! the methods, each documented where it is defined.

use std::num::NonZeroU32;

use crate::error::{Error, Result};

/// How in-scattering is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
#[non_exhaustive]
pub enum Method {
    /// Ray march every pixel over `[0, ds]` (thesis Eq. 1 by quadrature).
    Naive,
    /// Shadow volumes bound the marched interval; analytic airlight elsewhere (Wyman & Ramsey 2008).
    Hybrid,
    /// Its base method ([`RenderOptions::base`]: `hybrid`, the thesis's, or `analytic`) on the
    /// pixels a temporal mask selects; last frame's `Lsctr` elsewhere (the thesis).
    Adaptive,
    /// Bevy's volumetric fog: a fixed number of samples per ray
    /// ([`RenderOptions::raymarch_steps`]) over `[0, ds]`, per-pixel jitter, no shadow volumes,
    /// no airlight (the naive pass's `RAYMARCH` variant).
    Raymarch,
    /// The engines' frustum-aligned voxel grid (Wronski 2014; Hillaire 2015): in-scattering
    /// injected per froxel, integrated front to back, looked up at each pixel's depth
    /// (`passes/froxel.rs`, [`FroxelOptions`]).
    Froxel,
    /// Exact over the shadow map's hard visibility, no march step: the view ray's texels walked
    /// (2D DDA, skipped by a min/max depth hierarchy), each transition solved inside its texel,
    /// each lit run by the analytic airlight (`passes/analytic.rs`).
    Analytic,
}

/// The value of `all` whose `name` is `s`, or an error naming `what` and every accepted name
/// (the `FromStr` of the option enums: the names the command line and scene files use).
pub(crate) fn parse_named<T: Copy>(what: &str, all: &[T], name: impl Fn(T) -> &'static str, s: &str) -> Result<T> {
    all.iter().copied().find(|&v| name(v) == s).ok_or_else(|| {
        let names: Vec<&str> = all.iter().map(|&v| name(v)).collect();
        Error::InvalidOption(format!("unknown {what} `{s}`: expected one of {}", names.join(", ")))
    })
}

/// `FromStr` and `Display` through the enum's `ALL` and `name`.
macro_rules! named_option {
    ($t:ty, $what:literal) => {
        impl std::str::FromStr for $t {
            type Err = $crate::error::Error;
            fn from_str(s: &str) -> $crate::error::Result<Self> {
                $crate::options::parse_named($what, &<$t>::ALL, <$t>::name, s)
            }
        }
        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}

named_option!(Method, "method");
named_option!(Base, "base method");
named_option!(ShadowFilter, "shadow filter");

impl Method {
    /// Every method.
    pub const ALL: [Method; 6] =
        [Method::Naive, Method::Hybrid, Method::Adaptive, Method::Raymarch, Method::Froxel, Method::Analytic];

    /// The method's command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Naive => "naive",
            Method::Hybrid => "hybrid",
            Method::Adaptive => "adaptive",
            Method::Raymarch => "raymarch",
            Method::Froxel => "froxel",
            Method::Analytic => "analytic",
        }
    }
}

/// What the adaptive method recomputes its masked pixels with ([`RenderOptions::base`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Base {
    /// [`Method::Hybrid`] (the thesis's; shadow volumes bound the march).
    Hybrid,
    /// [`Method::Analytic`] (exact over the shadow map), with the exact mask made for its walk;
    /// the default ([`DEFAULT_BASE`]).
    Analytic,
}

impl Default for Base {
    /// [`DEFAULT_BASE`].
    fn default() -> Self {
        DEFAULT_BASE
    }
}

impl Base {
    /// Every base method.
    pub const ALL: [Base; 2] = [Base::Hybrid, Base::Analytic];

    /// Command-line name.
    pub fn name(self) -> &'static str {
        self.method().name()
    }

    /// The method it recomputes with.
    pub fn method(self) -> Method {
        match self {
            Base::Hybrid => Method::Hybrid,
            Base::Analytic => Method::Analytic,
        }
    }
}

/// How the in-scattering's visibility reads the shadow map ([`RenderOptions::shadow_filter`]):
/// the lookup `common.wgsl`'s `visibility_in` makes for every method, and what the analytic
/// method integrates. Texel `(i, j)` covers `[i, i + 1)` in texel units (`uv·size`); indices
/// are clamped to the map, as the comparison sampler clamps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ShadowFilter {
    /// 2×2 PCF weighted bilinearly: the hardware comparison sampler (the marching methods'
    /// default). Not integrable in closed form along a ray (its weights are rational in the ray
    /// parameter), so [`Method::Analytic`] refuses it.
    Bilinear,
    /// One comparison against the texel holding the point (analytic's default: exact at the
    /// cost of one walk).
    Hard,
    /// 2×2 PCF weighted evenly: the mean of the four comparisons the bilinear filter weighs
    /// (texels `floor(x ± ½)`, `floor(y ± ½)`). Piecewise constant along a ray, so analytic
    /// integrates it exactly: four walks, one per texel offset (±½, ±½), each weighted ¼ (its
    /// exact mask's one texel of margin around the footprint holds the offsets' texels).
    Box,
}

impl ShadowFilter {
    /// Every filter.
    pub const ALL: [ShadowFilter; 3] = [ShadowFilter::Bilinear, ShadowFilter::Hard, ShadowFilter::Box];

    /// Command-line name.
    pub fn name(self) -> &'static str {
        match self {
            ShadowFilter::Bilinear => "bilinear",
            ShadowFilter::Hard => "hard",
            ShadowFilter::Box => "box",
        }
    }

    /// The value of `common.wgsl`'s pipeline constant `SHADOW_FILTER`.
    pub(crate) fn constant(self) -> f64 {
        match self {
            ShadowFilter::Bilinear => 0.0,
            ShadowFilter::Hard => 1.0,
            ShadowFilter::Box => 2.0,
        }
    }
}

/// Resolution of the scattering grid against the image's (Wyman & Ramsey and every engine
/// compute in-scattering at reduced resolution and upsample it depth-aware).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(into = "u32")]
pub enum ScatterScale {
    /// Every pixel.
    #[default]
    Full,
    /// One ray per 2×2 pixels.
    Half,
    /// One ray per 4×4 pixels.
    Quarter,
}

impl ScatterScale {
    /// Every scale, finest first.
    pub const ALL: [ScatterScale; 3] = [ScatterScale::Full, ScatterScale::Half, ScatterScale::Quarter];

    /// Pixels per scattering cell along each axis: 1, 2 or 4.
    pub fn divisor(self) -> u32 {
        match self {
            ScatterScale::Full => 1,
            ScatterScale::Half => 2,
            ScatterScale::Quarter => 4,
        }
    }

    /// The scale with divisor `n` (1, 2 or 4), or an [`Error::InvalidOption`].
    pub fn from_divisor(n: u32) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|s| s.divisor() == n)
            .ok_or_else(|| Error::InvalidOption(format!("scatter scale must be 1, 2 or 4, got {n}")))
    }
}

impl From<ScatterScale> for u32 {
    fn from(s: ScatterScale) -> u32 {
        s.divisor()
    }
}

/// The adaptive method's reused frame number `N` (the thesis's §4.3): how often it recomputes
/// everything whatever its mask says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reuse {
    /// A full recompute every `N` frames (`N = 1`: every frame).
    Every(NonZeroU32),
    /// Never again after the first frame (the exact mask needs no refresh).
    Never,
}

impl Reuse {
    /// The thesis's default, `N = 3`.
    pub const THESIS: Reuse = Reuse::Every(NonZeroU32::new(3).expect("3 is not 0"));
    /// A full recompute every frame: the reference path of `--check`.
    pub const ALWAYS: Reuse = Reuse::Every(NonZeroU32::MIN);

    /// `Every(n)`, or an [`Error::InvalidOption`] for 0.
    pub fn every(n: u32) -> Result<Self> {
        NonZeroU32::new(n)
            .map(Reuse::Every)
            .ok_or_else(|| Error::InvalidOption("the reused frame number must be at least 1".into()))
    }

    /// `N`, or `None` for never.
    pub fn frames(self) -> Option<u32> {
        match self {
            Reuse::Every(n) => Some(n.get()),
            Reuse::Never => None,
        }
    }
}

/// A frame recorded by [`crate::Renderer::record`]: what was decided when it was recorded; its
/// statistics come later from [`crate::Renderer::collect`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameTicket {
    /// Sequence number of the recording (0 for the renderer's first frame).
    pub frame: u64,
    /// The frame index it rendered.
    pub index: u32,
    /// How the frame was rendered (`Full` for naive and hybrid).
    pub arm: Arm,
    /// Whether every pixel was recomputed.
    pub full: bool,
    /// Whether its statistics will be read back (`false` when every read-back slot was in
    /// flight: the host collects too rarely or the GPU is several frames behind).
    pub stats: bool,
}

/// A recorded frame's statistics, read back without stalling (see [`crate::Renderer::collect`]).
#[derive(Clone, Debug)]
pub struct FrameStats {
    /// The frame.
    pub ticket: FrameTicket,
    /// GPU time per pass (ms), in frame order; empty without timestamp queries.
    pub passes_ms: Vec<(&'static str, f64)>,
    /// Fraction of scattering pixels recomputed.
    pub coverage: f64,
    /// Fraction of scattering pixels inside the dispatched 8×8 tiles (≥ `coverage`).
    pub tile_coverage: f64,
    /// Per volumetric light, in slot order: the fraction of its scattering pixels recomputed
    /// (1 for a light recomputed in full: a new, moved or changed light, or a full frame).
    pub light_coverage: Vec<f64>,
    /// Volumetric lights that recomputed nothing at all, no mask either: no object that moved
    /// reached their shadow map or their part of the screen (adaptive over analytic).
    pub skipped_lights: usize,
    /// The dispatched tiles (masked adaptive frames only).
    pub tiles: Vec<MaskTile>,
}

/// The passes whose work depends on how an adaptive frame is rendered (its [`Arm`]), by their
/// labels in [`FrameStats::passes_ms`]: the scattering and the mask's passes (a new pass of
/// the mask's belongs here). Every other pass runs alike in every arm; the schedule takes a
/// frame's cost as its wall time less those.
pub const ARM_PASSES: [&str; 5] = ["scatter", "mask", "changed texels", "hierarchy changes", "stencil"];
/// The mask's passes among [`ARM_PASSES`] (what a masked arm pays before it scatters).
pub const MASK_PASSES: [&str; 4] = ["mask", "changed texels", "hierarchy changes", "stencil"];

/// How to render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    /// Image size (may differ from the scene's camera size).
    pub size: [u32; 2],
    /// Scattering method.
    pub method: Method,
    /// The adaptive method's base method (ignored by the others).
    pub base: Base,
    /// Resolution of the scattering grid.
    pub scatter_scale: ScatterScale,
    /// Mask of the adaptive method.
    pub mask: MaskKind,
    /// Reused frame number `N` of the adaptive method.
    pub reuse: Reuse,
    /// Coverage above which the adaptive method skips its mask and recomputes everything
    /// (judged on the last masked frame's coverage); `> 1` disables the fallback, the
    /// measured-cost one included (see the schedule).
    pub fallback_coverage: f64,
    /// Precision of the exact mask; `None`: the cheapest, measured (see the schedule).
    pub precision: Option<Precision>,
    /// How the adaptive method runs its masked scattering.
    pub masked_pass: MaskedPass,
    /// Distance between ray-march samples (m); `None`: the scene's `[render] march_step`.
    pub march_step: Option<f32>,
    /// Upper bound on samples per ray; `None`: the scene's `[render] max_samples`.
    pub max_samples: Option<u32>,
    /// Samples per ray of [`Method::Raymarch`], whatever the ray's length (1–65536; default
    /// [`DEFAULT_RAYMARCH_STEPS`], Bevy's).
    pub raymarch_steps: u32,
    /// The grid of [`Method::Froxel`].
    pub froxel: FroxelOptions,
    /// The in-scattering's shadow-map filter; `None`: the method's own ([`Self::shadow_filter`]).
    pub shadow_filter: Option<ShadowFilter>,
    /// The GPU memory the passes may allocate (bytes; default [`DEFAULT_MEMORY_BUDGET`]):
    /// computed from the light, the options and the image size before anything is made (an
    /// upper-bound estimate of every texture and buffer), and a configuration over it refused
    /// with [`Error::OverBudget`], which says what to change (the largest `shadow_map_size`
    /// that fits). Each texture is also checked against the device's limits (side, layers,
    /// largest allocation) whatever the budget.
    pub memory_budget: u64,
    /// Per-light culling of the scattering grid (on by default): each light's scattering is
    /// dispatched only over the screen rectangle where its rays can meet the light's lit
    /// region (a spot's cone inside the fog box; a point or directional light's fog box),
    /// the rest of its target zero. Exact by construction: a ray outside that rectangle misses
    /// the region, where the light's integrand is exactly zero (docs/ALGORITHM.md, "Many
    /// lights"). Off: every light over the whole grid (the comparison of the tests).
    pub cull_lights: bool,
}

/// Default [`RenderOptions::memory_budget`] (bytes): 640 MiB of GPU memory. On a software
/// adapter (lavapipe) GPU memory is the process's own, and the process needs 115–160 MB
/// besides (the Vulkan driver, LLVM, the compiled shaders; up to 80 MB more from run to run),
/// so this keeps every accepted input under 1 GB resident with a margin (docs/RELIABILITY.md,
/// item 13; measured at the largest accepted shadow maps: 0.78–0.86 GB). Raise it for larger
/// shadow maps or images on a device that has the memory.
pub const DEFAULT_MEMORY_BUDGET: u64 = 640 << 20;

/// Default [`RenderOptions::raymarch_steps`]: Bevy's `VolumetricFog::step_count`.
pub const DEFAULT_RAYMARCH_STEPS: u32 = 64;

/// The two forms of the masked scattering (docs/ALGORITHM.md, "Temporal reuse").
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MaskedPass {
    /// A compute pass over the compacted list of 8×8 tiles, indirect dispatch (the default:
    /// measured faster on lavapipe, docs/BENCHMARKS.md).
    Tiles,
    /// A stencil-tested full-screen fragment pass (the thesis's form).
    Stencil,
}

named_option!(MaskedPass, "masked pass");

impl MaskedPass {
    /// Both forms.
    pub const ALL: [MaskedPass; 2] = [MaskedPass::Tiles, MaskedPass::Stencil];

    /// Command-line name.
    pub fn name(self) -> &'static str {
        match self {
            MaskedPass::Tiles => "tiles",
            MaskedPass::Stencil => "stencil",
        }
    }
}

/// Default [`RenderOptions::fallback_coverage`]: above it a masked frame is predicted to cost
/// as much as a full one (mask work plus tile overhead; see docs/BENCHMARKS.md).
pub const DEFAULT_FALLBACK_COVERAGE: f64 = 0.85;

/// The method of every default (`crepuscular render`, `view`, [`RenderOptions::new`]'s base,
/// the host API's settings): [`Method::Adaptive`] over [`DEFAULT_BASE`] with the exact mask.
/// Chosen by measurement (docs/BENCHMARKS.md: "Analytic against hybrid and naive", "The
/// adaptive method never loses"): `analytic` is the most accurate method per unit time on our
/// charts (exact over the shadow map, no march step; faster than `hybrid` and `naive` at their
/// default step on all six thesis scenes), and adaptive over it gives the same bits, within a
/// few per cent of its frame time when everything moves and only the changed pixels' cost when
/// little does.
pub const DEFAULT_METHOD: Method = Method::Adaptive;

/// The adaptive method's default base: [`Base::Analytic`] (see [`DEFAULT_METHOD`]). The
/// thesis mask needs [`Base::Hybrid`] (it draws shadow volumes).
pub const DEFAULT_BASE: Base = Base::Analytic;

impl RenderOptions {
    /// Full-resolution `method` at `size` (adaptive over [`DEFAULT_BASE`]), exact mask,
    /// `reuse` 3 (the thesis's default), the scene's march step and sample bound.
    pub fn new(size: [u32; 2], method: Method) -> Self {
        Self {
            size,
            method,
            base: DEFAULT_BASE,
            scatter_scale: ScatterScale::Full,
            mask: MaskKind::Exact,
            reuse: Reuse::THESIS,
            fallback_coverage: DEFAULT_FALLBACK_COVERAGE,
            precision: None,
            masked_pass: MaskedPass::Tiles,
            march_step: None,
            max_samples: None,
            raymarch_steps: DEFAULT_RAYMARCH_STEPS,
            froxel: FroxelOptions::default(),
            shadow_filter: None,
            memory_budget: DEFAULT_MEMORY_BUDGET,
            cull_lights: true,
        }
    }

    /// The shadow-map filter in effect: the one asked for, or the scattering method's own
    /// (analytic: hard, exact in one walk; the marching methods: the bilinear sampler).
    pub fn shadow_filter(&self) -> ShadowFilter {
        self.shadow_filter.unwrap_or(match self.scattering_method() {
            Method::Analytic => ShadowFilter::Hard,
            _ => ShadowFilter::Bilinear,
        })
    }

    /// The method that computes the scattering of a recomputed pixel: the adaptive method's
    /// base, or the method itself.
    pub fn scattering_method(&self) -> Method {
        match self.method {
            Method::Adaptive => self.base.method(),
            m => m,
        }
    }

    /// Checks what the types cannot: the quality overrides' ranges and the fallback.
    pub(crate) fn validate(&self) -> Result<()> {
        // The thesis mask rasterises shadow volumes and the stencil form is hybrid's fragment
        // program: over analytic neither exists.
        if self.method == Method::Adaptive && self.base == Base::Analytic {
            if self.mask == MaskKind::Thesis {
                return Err(Error::InvalidOption(
                    "the thesis mask draws hybrid's shadow volumes: set the base to hybrid (the default base, \
                     analytic, takes the exact mask)"
                        .into(),
                ));
            }
            if self.masked_pass == MaskedPass::Stencil {
                return Err(Error::InvalidOption(
                    "the stencil-tested masked pass is hybrid's fragment program: set the base to hybrid, or \
                     the masked pass to tiles (adaptive over analytic takes tiles only)"
                        .into(),
                ));
            }
        }
        let filter = self.shadow_filter();
        let method = self.scattering_method();
        if method == Method::Analytic && filter == ShadowFilter::Bilinear {
            return Err(Error::InvalidOption(
                "the analytic method integrates the hard or the box-filtered shadow map exactly; the bilinear \
                 filter's weights are not integrable along a ray: set shadow_filter to hard or box"
                    .into(),
            ));
        }
        if filter != ShadowFilter::Bilinear {
            let refused = if method == Method::Froxel {
                Some("the froxel method reads the shadow map with the bilinear filter only")
            } else if self.method == Method::Adaptive && self.masked_pass == MaskedPass::Stencil {
                Some("the stencil-tested masked pass reads the shadow map with the bilinear filter only")
            } else {
                None
            };
            if let Some(why) = refused {
                return Err(Error::InvalidOption(format!("shadow_filter {}: {why}", filter.name())));
            }
        }
        // The scene file's ranges (scene/file/): a positive step (the sample bound caps the
        // work of a tiny one) and 1..=65536 samples.
        if let Some(step) = self.march_step {
            if !(step.is_finite() && step > 0.0) {
                return Err(Error::InvalidOption(format!(
                    "march step must be a positive number of metres, got {step}"
                )));
            }
        }
        if let Some(n) = self.max_samples {
            if !(1..=65536).contains(&n) {
                return Err(Error::InvalidOption(format!("max samples must be in [1, 65536], got {n}")));
            }
        }
        if !(1..=65536).contains(&self.raymarch_steps) {
            return Err(Error::InvalidOption(format!(
                "raymarch steps must be in [1, 65536], got {}",
                self.raymarch_steps
            )));
        }
        self.froxel.validate()?;
        if self.fallback_coverage.is_nan() {
            return Err(Error::InvalidOption("the fallback coverage must be a number".into()));
        }
        if self.memory_budget == 0 {
            return Err(Error::InvalidOption("the memory budget must be at least 1 byte, got 0".into()));
        }
        Ok(())
    }
}

/// Which mask selects the recomputed tiles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MaskKind {
    /// Every tile.
    All,
    /// Exactly the pixels whose inputs changed.
    Exact,
    /// The thesis's: moving objects and their shadow volumes at both poses, depth test off.
    Thesis,
}

named_option!(MaskKind, "mask");
named_option!(Precision, "precision");

impl MaskKind {
    /// Every mask.
    pub const ALL: [MaskKind; 3] = [MaskKind::All, MaskKind::Exact, MaskKind::Thesis];

    /// Command-line name.
    pub fn name(self) -> &'static str {
        match self {
            MaskKind::All => "all",
            MaskKind::Exact => "exact",
            MaskKind::Thesis => "thesis",
        }
    }
}

/// How tightly the exact mask tests a pixel. Every precision selects a superset of the pixels
/// whose value changes (so each reuses bit-exactly); a tighter one recomputes fewer pixels but
/// costs more to test. Which is cheaper overall depends on the adapter and the motion, so by
/// default the renderer measures and picks (see `renderer`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// `ds`, `d_front`, `d_back` and the whole ray's light-space footprint.
    Coarse,
    /// And the planning lookups and 8 runs of marched samples' footprints.
    Runs,
    /// And each sample of a flagged run, looked up in both maps.
    Fine,
}

impl Precision {
    /// Every precision, coarsest first.
    pub const ALL: [Precision; 3] = [Precision::Coarse, Precision::Runs, Precision::Fine];

    /// Command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Precision::Coarse => "coarse",
            Precision::Runs => "runs",
            Precision::Fine => "fine",
        }
    }
}

/// Tile edge in scattering pixels.
pub const TILE: u32 = 8;

/// A listed tile: its position in the tile grid and the pixels of it that were recomputed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MaskTile {
    /// `[column, row]` in the grid of 8×8 tiles.
    pub position: [u32; 2],
    /// Bit `i` set: pixel `(i % 8, i / 8)` of the tile was recomputed.
    pub pixels: u64,
}

impl MaskTile {
    /// Whether pixel `(x, y)` of the tile (each in `0..8`) was recomputed.
    pub fn has(&self, x: u32, y: u32) -> bool {
        self.pixels >> (y * TILE + x) & 1 == 1
    }
}

/// One way of rendering an adaptive frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arm {
    /// Recompute every pixel.
    Full,
    /// Recompute the pixels the exact mask at this precision selects.
    Exact(Precision),
    /// Recompute the pixels the thesis's mask selects.
    Thesis,
}

impl Arm {
    /// Name in statistics: `full`, `thesis` or the exact mask's precision.
    pub fn name(self) -> &'static str {
        match self {
            Arm::Full => "full",
            Arm::Exact(p) => p.name(),
            Arm::Thesis => "thesis",
        }
    }
}

/// The froxel grid (Wronski 2014's defaults: 1/8 of the screen in x and y, 64 slices).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FroxelOptions {
    /// Image pixels per froxel along x and y (1–64; default 8).
    pub tile: u32,
    /// Depth slices (1–1024; default 64).
    pub slices: u32,
    /// View depth `c` (m) of the slice distribution `w(z) = ln(1 + z/c) / ln(1 + far/c)`: even
    /// spacing well below `c`, exponential well beyond; `None`: far / 16, far being the
    /// grid's far end, the deepest visible point of the objects over the animation
    /// (docs/ALGORITHM.md, "Scattering, froxel").
    pub depth_scale: Option<f32>,
    /// Weight of last frame's grid in each froxel, in [0, 1) (0: no history, every froxel
    /// sampled at its centre; the engines use 0.9, with one Halton point a frame, the same in
    /// every froxel, and four where the history is missing).
    pub history: f32,
}

impl Default for FroxelOptions {
    fn default() -> Self {
        Self { tile: 8, slices: 64, depth_scale: None, history: 0.0 }
    }
}

/// Smallest [`FroxelOptions::depth_scale`] (m): the camera's near plane (`light::NEAR`).
/// Slices ending in front of it hold nothing: at `c` = 0.02 m and the smallest grid (`far` =
/// 2.05 m) they are ln 2 / ln(1 + far/c) = 15 % of the slices, a share that grows without
/// bound as `c` shrinks (50 % at `c` = 0.2 mm).
pub const MIN_DEPTH_SCALE: f32 = 0.02;

/// Largest [`FroxelOptions::depth_scale`] times [`FroxelOptions::slices`] (m·slices).
///
/// A view depth z lies at slice coordinate s = N ln(1 + z/c) / ln(1 + far/c) (`froxel.wgsl`,
/// `slice_of`; the CPU passes 1 / ln(1 + far/c)). For `c` ≫ `far` both logarithms are near 0:
/// WGSL's `log` is accurate to 2^-21 absolute on [0.5, 2], and each f32 sum 1 + z/c and
/// 1 + far/c rounds by up to 2^-24, so s is off by up to about N (c/far) 1.25·2^-21. The
/// slices stay distinct (every depth off by under half a slice) while that is at most 1/2:
/// c N ≤ 0.4·2^21 far. The grid's `far` is at least 2.05 m (`light::visible_far`'s least,
/// `light::far_plane` of the 1 m least reach), giving 1.72e6 m; rounded down to 1.6e6 m: `c` up to 25 km at the default 64
/// slices, 1.5625 km at 1024. Past c ≈ 100 far the slices are already even to 1 %, so a
/// larger `c` would buy nothing; at 1e8 m, 1 + far/c rounds to 1 and the grid was all zeros.
pub const MAX_DEPTH_SCALE_TIMES_SLICES: f32 = 1.6e6;

impl FroxelOptions {
    /// The largest [`FroxelOptions::depth_scale`] for `slices` slices (see
    /// [`MAX_DEPTH_SCALE_TIMES_SLICES`]).
    pub fn max_depth_scale(slices: u32) -> f32 {
        MAX_DEPTH_SCALE_TIMES_SLICES / slices.max(1) as f32
    }

    /// Checks the ranges.
    pub fn validate(&self) -> Result<()> {
        if !(1..=64).contains(&self.tile) {
            return Err(Error::InvalidOption(format!("froxel tile must be in [1, 64] pixels, got {}", self.tile)));
        }
        if !(1..=1024).contains(&self.slices) {
            return Err(Error::InvalidOption(format!("froxel slices must be in [1, 1024], got {}", self.slices)));
        }
        if let Some(c) = self.depth_scale {
            let max = Self::max_depth_scale(self.slices);
            if !(MIN_DEPTH_SCALE..=max).contains(&c) {
                return Err(Error::InvalidOption(format!(
                    "froxel depth_scale must be in [{MIN_DEPTH_SCALE}, {max}] m for {} slices (from the near plane \
                     to where the slices would no longer be distinct in f32: depth_scale × slices ≤ \
                     {MAX_DEPTH_SCALE_TIMES_SLICES} m), got {c}",
                    self.slices
                )));
            }
        }
        if !(0.0..1.0).contains(&self.history) {
            return Err(Error::InvalidOption(format!("froxel history must be in [0, 1), got {}", self.history)));
        }
        Ok(())
    }
}
