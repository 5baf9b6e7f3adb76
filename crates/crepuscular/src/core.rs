//! The engine-facing core: every pass of the volumetric shadows and nothing of the surface
//! shading. [`Core`] owns, for one set of objects at one image size, the shadow map and its
//! min/max depth hierarchy (analytic), the casters' silhouettes and shadow volumes (hybrid,
//! adaptive), the scattering pass of each method (naive, raymarch, hybrid, analytic, froxel),
//! the temporal state and mask (adaptive) with its schedule (`schedule.rs`), the upsample, the
//! composite into a host's target, the pass timer and the statistics read-backs; and the
//! `(Ls, ds)` target and depth buffer they read (`passes/surface_targets.rs`).
//!
//! Per frame it takes where `ds` comes from ([`DsSource`]: the host's depth buffer,
//! reconstructed by `passes/host.rs`, or a harness's surface pass recorded into its targets)
//! and where `L` goes ([`Output`]: the host's HDR target, or a harness's pass reading the
//! targets). The frame, in order: shadow map → (its min/max depth hierarchy, analytic) → `ds`
//! (the host's depth, or the harness's surface pass) → (shadow volumes) → (temporal mask) →
//! scattering → (upsample) → the harness's output pass (its tone map) → read-back copies → the
//! composite into the host's target. [`Core::record`] plans the frame, uploads what it reads
//! and records its passes into the caller's encoder, with no submit and no wait;
//! [`Core::collect`] hands the frames' statistics back a frame or more late, without stalling.
//! It never builds the surface-shading pipeline nor the tone map and its LDR target: those are
//! the harness's ([`crate::renderer`]); [`crate::Volumetrics`] is the handle API over it.
//!
//! `naive`, `hybrid` and `analytic` recompute everything every frame; `adaptive` (the thesis's
//! method, on top of `hybrid`, or of `analytic`: [`RenderOptions::base`]) keeps last frame's
//! `Lsctr` and recomputes only the tiles its mask selects (see [`MaskKind`]), with a full
//! recompute on the first frame, when the camera, light, medium or render settings changed (not
//! when an object moved: any object may move in any frame), and every `reuse` frames; otherwise
//! the schedule (`schedule.rs`) picks the frame's way by measured cost: a full recompute (the
//! automatic fallback) or the exact mask at one of its precisions.
//!
//! Follows the thesis (H.-Y. Lin, temporally adaptive sampling), over Wyman & Ramsey 2008
//! (hybrid) and Sun et al. 2005 (airlight); the peers as in their passes' modules.

use std::num::NonZeroU32;

use crate::error::{Error, Result};
use crate::gpu::profiling::PassTimer;
use crate::gpu::{readback, GpuContext};
use crate::passes::analytic::AnalyticInputs;
use crate::passes::compute;
use crate::passes::depth_bounds::DepthBounds;
use crate::passes::frame::{
    animated_reach, far_plane, fog_reach, light_faces_to, reach_origin, static_reach, FrameResources, FrameUniform,
};
pub use crate::passes::froxel::FroxelOptions;
use crate::passes::froxel::{FroxelPass, GridFrame};
use crate::passes::geometry::{ObjectDesc, SceneGeometry};
use crate::passes::host::{HostCompositePass, HostDepthPass};
use crate::passes::scatter::{f_table_texture, HybridInputs, ScatterInputs, ScatterPass};
use crate::passes::shadow_map::ShadowMapPass;
use crate::passes::shadow_volumes::ShadowVolumePass;
use crate::passes::silhouettes::Silhouettes;
use crate::passes::stencil::StencilPass;
use crate::passes::surface_targets::SurfaceTargets;
use crate::passes::temporal_mask::{
    coverage, parse_tiles, tile_coverage, MaskInputs, MaskKind, MaskTile, Precision, TemporalMask,
};
use crate::passes::thesis_mask::ThesisMaskPass;
use crate::passes::upsample::UpsamplePass;
use crate::readbacks::{Readbacks, Recorded};
use crate::scene::{LightKind, RenderSettings, Scene};
use crate::schedule::{Arm, Schedule};
use crate::view::View;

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
                $crate::core::parse_named($what, &<$t>::ALL, <$t>::name, s)
            }
        }
        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}
pub(crate) use named_option;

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
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Base {
    /// [`Method::Hybrid`] (the thesis's; shadow volumes bound the march).
    #[default]
    Hybrid,
    /// [`Method::Analytic`] (exact over the shadow map), with the exact mask made for its walk.
    Analytic,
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

/// Near plane of the camera's projection (m): [`crate::Renderer::depth_view`] holds the depths of
/// `Camera::clip_from_view(CAMERA_NEAR)`.
pub const CAMERA_NEAR: f32 = crate::passes::frame::NEAR;

/// The host's depth buffer for [`crate::Renderer::record_with_depth`]: `ds` is reconstructed from it
/// instead of rasterising the scene.
#[derive(Clone, Copy, Debug)]
pub struct HostDepth<'a> {
    /// A depth view (`texture_depth_2d`, e.g. `Depth32Float`) of the image's size, written by
    /// the host's draws of the frame.
    pub view: &'a wgpu::TextureView,
    /// The projection the host drew it with (standard or reversed Z, finite or infinite far
    /// plane: told apart from the matrix). Its view must be the scene camera's (same eye and
    /// orientation); a host with view matrices of its own gives a [`HostView`].
    pub clip_from_view: glam::Mat4,
}

/// A host's frame for [`crate::Renderer::record_view`] (and [`crate::Volumetrics::record`]): its
/// view matrices, its depth buffer and its HDR colour target, all of the image's size.
#[derive(Clone, Copy, Debug)]
pub struct HostView<'a> {
    /// World to the host's view space (right-handed, looking down −Z; any up vector).
    pub view_from_world: glam::Mat4,
    /// The host's perspective projection to wgpu clip space: standard or reversed Z, finite or
    /// infinite far plane, symmetric or off-centre (told apart from the matrix). Orthographic
    /// projections are refused.
    pub clip_from_view: glam::Mat4,
    /// Viewport size in pixels `[width, height]`: the size of `depth` and `target`.
    pub size: [u32; 2],
    /// The host's depth buffer of the frame (`texture_depth_2d`, e.g. `Depth32Float`, with
    /// `TEXTURE_BINDING`), drawn with `clip_from_view · view_from_world`: `ds` is reconstructed
    /// from it.
    pub depth: &'a wgpu::TextureView,
    /// The host's HDR colour target (blendable, `RENDER_ATTACHMENT`), holding its shaded
    /// surfaces: `L = colour·e^{−σt·ds} + Lsctr` is blended into it.
    pub target: &'a wgpu::TextureView,
}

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
}

/// Default [`RenderOptions::raymarch_steps`]: Bevy's `VolumetricFog::step_count`.
pub const DEFAULT_RAYMARCH_STEPS: u32 = 64;

/// The two forms of the masked scattering (DESIGN §4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MaskedPass {
    /// A compute pass over the compacted list of 8×8 tiles, indirect dispatch (the default:
    /// measured faster on lavapipe, docs/BENCHMARKS.md).
    Tiles,
    /// A stencil-tested full-screen fragment pass (the thesis's form).
    Stencil,
}

/// Default [`RenderOptions::fallback_coverage`]: above it a masked frame is predicted to cost
/// as much as a full one (mask work plus tile overhead; see docs/BENCHMARKS.md).
pub const DEFAULT_FALLBACK_COVERAGE: f64 = 0.85;

impl RenderOptions {
    /// Full-resolution `method` at `size` (adaptive over hybrid), exact mask, `reuse` 3 (the
    /// thesis's default), the scene's march step and sample bound.
    pub fn new(size: [u32; 2], method: Method) -> Self {
        Self {
            size,
            method,
            base: Base::Hybrid,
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

    /// The scene's render settings with these options' overrides. For [`Method::Raymarch`]
    /// the sample bound is the fixed step count (its shader marches exactly that many).
    pub fn render_settings(&self, scene: &Scene) -> RenderSettings {
        let max_samples = match self.method {
            Method::Raymarch => self.raymarch_steps,
            _ => self.max_samples.unwrap_or(scene.render.max_samples),
        };
        RenderSettings { march_step: self.march_step.unwrap_or(scene.render.march_step), max_samples, ..scene.render }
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
    fn validate(&self) -> Result<()> {
        // The thesis mask rasterises shadow volumes and the stencil form is hybrid's fragment
        // program: over analytic neither exists.
        if self.method == Method::Adaptive && self.base == Base::Analytic {
            if self.mask == MaskKind::Thesis {
                return Err(Error::InvalidOption(
                    "the thesis mask needs shadow volumes: adaptive over analytic takes the exact mask".into(),
                ));
            }
            if self.masked_pass == MaskedPass::Stencil {
                return Err(Error::InvalidOption(
                    "the stencil-tested masked pass is hybrid's: adaptive over analytic takes --masked-pass tiles"
                        .into(),
                ));
            }
        }
        let filter = self.shadow_filter();
        let method = self.scattering_method();
        if method == Method::Analytic && filter == ShadowFilter::Bilinear {
            return Err(Error::InvalidOption(
                "the analytic method integrates the hard or the box-filtered shadow map exactly; the bilinear \
                 filter's weights are not integrable along a ray: take --shadow-filter hard or box"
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
                return Err(Error::InvalidOption(format!("--shadow-filter {}: {why}", filter.name())));
            }
        }
        // The scene file's ranges (scene/file.rs): a positive step (the sample bound caps the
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
        Ok(())
    }
}

/// What decides whether history may be reused at all: the camera, the light, the medium, the
/// render settings and the light's far plane (everything in the frame uniform). Not the
/// objects: any object may move in any frame (by its motion or by a new `transform`), and the
/// exact mask compares each pixel's inputs, so it catches every motion; the thesis mask draws
/// every object whose pose changed.
#[derive(Clone, Debug, PartialEq)]
struct HistoryKey {
    view: ViewKey,
    light: crate::scene::Light,
    medium: crate::scene::Medium,
    settings: RenderSettings,
    /// Bits of the light's far plane (m).
    light_far: u32,
}

/// Whose view the frame is seen from: the scene camera's (the harness) or a host's matrices
/// (their bits).
#[derive(Clone, Debug, PartialEq)]
enum ViewKey {
    Camera(crate::scene::Camera),
    Host([u32; 32]),
}

impl ViewKey {
    fn host(view_from_world: glam::Mat4, clip_from_view: glam::Mat4) -> Self {
        let mut bits = [0; 32];
        for (b, v) in
            bits.iter_mut().zip(view_from_world.to_cols_array().into_iter().chain(clip_from_view.to_cols_array()))
        {
            *b = v.to_bits();
        }
        ViewKey::Host(bits)
    }
}

/// What the frame constants are computed from: the history's inputs but the far plane, and
/// the timeline. Not the objects: the light's far plane must enclose them, and grows when one
/// leaves it (see [`Core::prepare`]), but an object's move leaves the constants alone.
#[derive(Clone, Debug, PartialEq)]
struct ConstantsKey {
    view: ViewKey,
    light: crate::scene::Light,
    medium: crate::scene::Medium,
    settings: RenderSettings,
    timeline: crate::scene::Timeline,
}

impl ConstantsKey {
    fn of(scene: &Scene, view: ViewKey, settings: RenderSettings) -> Self {
        Self { view, light: scene.light.clone(), medium: scene.medium, settings, timeline: scene.timeline }
    }

    fn history(&self, light_far: f32) -> HistoryKey {
        HistoryKey {
            view: self.view.clone(),
            light: self.light.clone(),
            medium: self.medium,
            settings: self.settings,
            light_far: light_far.to_bits(),
        }
    }
}

/// What the animated objects' reach over the timeline ([`animated_reach`], a walk over the
/// whole animation) was computed for: the light's position, the timeline, and each animated
/// object's rest placement and motion.
#[derive(Clone, Debug, PartialEq)]
struct ReachKey {
    from: [u32; 3],
    timeline: crate::scene::Timeline,
    animated: Vec<(usize, [f32; 16], crate::scene::Motion)>,
}

impl ReachKey {
    fn of(scene: &Scene) -> Self {
        let animated = scene
            .objects
            .iter()
            .enumerate()
            .filter_map(|(i, o)| o.motion.clone().map(|m| (i, o.transform.matrix().to_cols_array(), m)))
            .collect();
        Self { from: reach_origin(scene).to_array().map(f32::to_bits), timeline: scene.timeline, animated }
    }
}

struct Temporal {
    mask: TemporalMask,
    stencil: Option<StencilPass>,
    thesis: Option<ThesisMaskPass>,
    /// What the history belongs to (`None`: no history yet).
    history: Option<HistoryKey>,
    frames_since_full: u32,
    schedule: Schedule,
    /// Whether the masked arms' pipelines were warmed up (on the first frame recorded).
    warmed: bool,
}

/// The froxel passes and what their history belongs to (`None`: no history yet), with the view
/// depth the grid reaches (the scene's farthest point from the eye over the animation).
struct Froxel {
    pass: FroxelPass,
    history: Option<(HistoryKey, f32)>,
}

/// The masked arms `options` allow: the exact mask at its precision (all three, coarsest
/// first, when it is left to measurement) or the thesis mask.
fn masked_arms(options: &RenderOptions) -> Vec<Arm> {
    match options.mask {
        MaskKind::Exact => match options.precision {
            Some(p) => vec![Arm::Exact(p)],
            None => Precision::ALL.map(Arm::Exact).to_vec(),
        },
        MaskKind::Thesis => vec![Arm::Thesis],
        MaskKind::All => Vec::new(),
    }
}

/// What the frame uniform (written to its buffer) and the shadow-map faces were computed for:
/// they do not depend on the frame index, so they are computed once and again only when the
/// view, light, medium, render settings or timeline change, or when the light's far plane
/// must grow. The far plane stays where it was while the scene still fits inside it (so that
/// moving an object keeps the history) and grows when it does not.
struct FrameConstants {
    key: ConstantsKey,
    light_far: f32,
    faces: Vec<glam::Mat4>,
    view: View,
}

/// Where a frame's objects are.
#[derive(Clone, Copy)]
pub(crate) enum Poses {
    /// At frame `index` of the scene's timeline (their transforms and motions): the scene's
    /// object `i` is slot `i`.
    At(u32),
    /// Where [`Core::set_pose`] last put each slot's object (a host's placements).
    Current,
}

/// What a harness records into the core's frame: its surface shading, which writes `ds`, and
/// its use of the frame's result (the CLI's tone map). The core records them at their place in
/// the frame, inside its timer's scopes.
pub(crate) trait Harness {
    /// Its surface pass, after the shadow map (which it may sample): `(Ls, ds)` and the depth
    /// buffer into `targets`.
    fn record_surface(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        geometry: &SceneGeometry,
        targets: &SurfaceTargets,
        timer: &mut PassTimer,
    );

    /// Its output pass, after the scattering and the upsample (reading the `(Ls, ds)` target and
    /// `Lsctr` it was built with).
    fn record_output(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameResources, timer: &mut PassTimer);
}

/// Where a frame's `ds` comes from.
#[derive(Clone, Copy)]
pub(crate) enum DsSource<'a> {
    /// The harness's surface pass ([`Harness::record_surface`]), seen from the scene camera.
    Harness(&'a dyn Harness),
    /// The host's depth buffer, drawn with `clip_from_view`: `ds` reconstructed from it (`Ls`
    /// = 0: the host has its colour).
    Host {
        /// Its depth buffer.
        depth: &'a wgpu::TextureView,
        /// Its projection.
        clip_from_view: glam::Mat4,
        /// Its view matrix (`None`: the scene camera's).
        view_from_world: Option<glam::Mat4>,
    },
}

/// Where a frame's `L = colour·e^{−σt·ds} + Lsctr` goes.
#[derive(Clone, Copy)]
pub(crate) enum Output<'a> {
    /// The harness's output pass ([`Harness::record_output`]).
    Harness(&'a dyn Harness),
    /// The host's HDR `target` of `format`: blended into it after the frame's passes.
    Host {
        /// The host's target, holding its shaded surfaces.
        target: &'a wgpu::TextureView,
        /// Its format (blendable).
        format: wgpu::TextureFormat,
    },
}

/// A frame's decisions, taken before anything is recorded.
struct FramePlan {
    /// How the scattering is computed: [`Arm::Full`] for naive, hybrid and full adaptive frames.
    arm: Arm,
    /// Adaptive frames: what the history will belong to, and whether this frame keeps its
    /// targets as history (a masked frame may follow).
    adaptive: Option<(HistoryKey, bool)>,
}

/// The volumetric shadows of one set of objects at one image size: see the
/// [module documentation](self).
pub(crate) struct Core {
    options: RenderOptions,
    constants: Option<FrameConstants>,
    /// Every slot's `world_from_object` at the last frame prepared, and at the one before
    /// (`None`: the slot was empty).
    poses: [Vec<Option<glam::Mat4>>; 2],
    /// Whether an object was removed since the last frame prepared (the thesis mask cannot
    /// draw it at its previous pose any more: its next frame is a full recompute).
    despawned: bool,
    scatter_size: [u32; 2],
    geometry: SceneGeometry,
    shadow_map: ShadowMapPass,
    frame: FrameResources,
    /// `(Ls, ds)` and the depth buffer, written by the harness's surface pass or from the
    /// host's depth.
    targets: SurfaceTargets,
    /// Shadow volumes (hybrid and adaptive).
    volumes: Option<Box<ShadowVolumePass>>,
    /// The shadow map's min/max depth hierarchy (analytic).
    depth_bounds: Option<DepthBounds>,
    scatter: ScatterPass,
    temporal: Option<Temporal>,
    /// The froxel method's passes.
    froxel: Option<Froxel>,
    upsample: Option<UpsamplePass>,
    timer: PassTimer,
    /// The ring of statistics read-backs.
    readbacks: Readbacks<FrameTicket>,
    /// Frames recorded so far.
    frames: u64,
    /// The host's depth reconstruction (made on first use).
    host_depth: Option<HostDepthPass>,
    /// The composite into the host's target (made on first use, again when its format changes).
    host_composite: Option<HostCompositePass>,
    /// The animated objects' reach over the timeline, and what it was computed for.
    reach: Option<(ReachKey, f32)>,
    /// The airlight F table (hybrid and adaptive), built once and kept by [`Self::reconfigured`].
    f_table: Option<wgpu::Texture>,
}

/// What [`Core::build`] may take from an earlier core instead of creating it: what does
/// not depend on the image size or the method.
#[derive(Default)]
struct Kept {
    /// The object slots, their mesh buffers and uniforms.
    geometry: Option<SceneGeometry>,
    /// The shadow map, the frame uniform bound to it, and the casters' silhouette edges bound to
    /// both (same light faces, map size and history).
    light: Option<(ShadowMapPass, FrameResources, Option<Silhouettes>)>,
    f_table: Option<wgpu::Texture>,
    timer: Option<PassTimer>,
    /// Frames recorded so far (tickets keep counting).
    frames: u64,
}

impl Core {
    /// Builds the passes for `scene`.
    pub fn new(ctx: &GpuContext, scene: &Scene, options: RenderOptions) -> Result<Self> {
        options.validate()?;
        Self::supports(scene, options.scattering_method())?;
        if options.method == Method::Froxel {
            options.froxel.check_fits(options.size, &ctx.device.limits())?;
        }
        let blendable = wgpu::Features::FLOAT32_BLENDABLE;
        if Self::required_features(options.scattering_method()).contains(blendable)
            && !ctx.device.features().contains(blendable)
        {
            return Err(Error::Device(format!(
                "the {} method needs blendable 32-bit float targets (FLOAT32_BLENDABLE), which {} lacks",
                options.method.name(),
                ctx.adapter.name
            )));
        }
        ctx.scoped("renderer creation", || Self::build(&ctx.device, &ctx.queue, scene, options, Kept::default()))
    }

    /// The device features the `method` needs (hybrid and adaptive over it: blendable 32-bit float
    /// targets, `FLOAT32_BLENDABLE`, for the shadow volumes' MIN/MAX distances). A host
    /// requests them, and what its adapter has of [`Self::optional_features`], when it creates
    /// its device.
    pub fn required_features(method: Method) -> wgpu::Features {
        match method {
            Method::Naive | Method::Raymarch | Method::Froxel | Method::Analytic => wgpu::Features::empty(),
            Method::Hybrid | Method::Adaptive => wgpu::Features::FLOAT32_BLENDABLE,
        }
    }

    /// Whether `method` can render `scene`'s light and medium: a directional light needs a fog
    /// box (scene files are checked on load; scenes built in code here); the froxel method
    /// (its own grid and light falloff, `froxel.wgsl`) takes neither a directional light nor a
    /// fog box yet, and says so; the analytic method takes a fog box only with a directional
    /// light or a point or spot light inside it (its lit runs' closed form needs the light's
    /// whole path in the medium), and says so otherwise. Every other method supports every
    /// light and medium.
    pub fn supports(scene: &Scene, method: Method) -> Result<()> {
        let directional = matches!(scene.light.kind, LightKind::Directional { .. });
        if directional && scene.medium.bounds.is_none() {
            return Err(Error::InvalidOption(
                "a directional light needs a bounded medium (medium.bounds): through a medium filling all \
                 space its path would be infinitely long"
                    .into(),
            ));
        }
        // froxel has its own light falloff: it takes neither the fog box nor the orthographic map.
        if method == Method::Froxel && (directional || scene.medium.bounds.is_some()) {
            return Err(Error::InvalidOption(format!(
                "the {} method does not support directional lights or fog boxes (medium.bounds) yet; \
                 naive, raymarch, hybrid, adaptive and analytic do",
                method.name()
            )));
        }
        if let (Method::Analytic, Some(bounds), false) = (method, scene.medium.bounds, directional) {
            if !bounds.contains(scene.light.position) {
                return Err(Error::InvalidOption(
                    "the analytic method needs a point or spot light inside the fog box (medium.bounds): \
                     outside it, the light's path in the medium has no closed-form airlight; naive, \
                     raymarch, hybrid and adaptive take it"
                        .into(),
                ));
            }
        }
        Ok(())
    }

    /// Features used when present: timestamp queries (per-pass GPU times in the statistics).
    pub fn optional_features() -> wgpu::Features {
        wgpu::Features::TIMESTAMP_QUERY
    }

    /// Builds the passes for `scene` on the host's `device` and `queue`: no instance, adapter,
    /// error scope or error handler of ours, and nothing waits. Errors of wgpu go to the
    /// host's handlers.
    pub fn from_device(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        options: RenderOptions,
    ) -> Result<Self> {
        Self::check_options(device, scene, &options)?;
        Ok(Self::build(device, queue, scene, options, Kept::default()))
    }

    /// This core with new `options`, rebuilding only what they change: a change of the
    /// reuse, fallback coverage, precision, march step or sample bound is made in place (the
    /// history stays valid but for a march step or sample bound change, which the next frame
    /// notices); a new image size, method, mask, masked pass or scatter scale rebuilds the
    /// passes that depend on them and keeps the mesh buffers, the silhouette edges, the shadow
    /// map (when the method keeps the same history), the F table and the timer. The object
    /// slots are kept as they are (a harness's `scene` must have the objects it was built
    /// with). Statistics of frames still in flight are lost
    /// on a rebuild. Also says whether it rebuilt (a harness then rebuilds its passes over the
    /// new targets).
    pub fn reconfigured(
        mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        options: RenderOptions,
    ) -> Result<(Self, bool)> {
        self.check_reconfigure(device, scene, &options)?;
        let faces = match scene.light.kind {
            LightKind::Spot { .. } | LightKind::Directional { .. } => 1,
            LightKind::Point => 6,
        };
        let map = self.shadow_map.texture.slot(0);
        let history = options.method == Method::Adaptive;
        let keeps_light = self.shadow_map.texture.has_history() == history
            && (map.width(), map.depth_or_array_layers()) == (scene.light.shadow_map_size, faces);
        let old = self.options;
        let tuning = |o: RenderOptions| RenderOptions {
            reuse: old.reuse,
            fallback_coverage: old.fallback_coverage,
            precision: old.precision,
            march_step: old.march_step,
            max_samples: old.max_samples,
            ..o
        };
        if tuning(options) == old && keeps_light {
            self.options = options;
            if (options.fallback_coverage, options.precision) != (old.fallback_coverage, old.precision) {
                if let Some(t) = &mut self.temporal {
                    t.schedule = Schedule::new(&masked_arms(&options), options.fallback_coverage);
                }
            }
            return Ok((self, false));
        }
        let silhouettes = self.volumes.take().map(|v| v.silhouettes);
        let kept = Kept {
            geometry: Some(self.geometry),
            light: keeps_light.then_some((self.shadow_map, self.frame, silhouettes)),
            f_table: self.f_table,
            timer: Some(self.timer),
            frames: self.frames,
        };
        Ok((Self::build(device, queue, scene, options, kept), true))
    }

    /// Every reason [`Self::reconfigured`] can refuse `scene` and `options`, checked without
    /// consuming `self`: options out of range, a scene the method does not support
    /// ([`Self::supports`]), a froxel grid over the device's limits, missing device features.
    /// When it passes, `reconfigured` cannot fail, so a caller that
    /// checks first keeps its working core on a refusal.
    pub fn check_reconfigure(&self, device: &wgpu::Device, scene: &Scene, options: &RenderOptions) -> Result<()> {
        let _ = self;
        Self::check_options(device, scene, options)
    }

    /// Every reason [`Self::from_device`] can refuse `scene` and `options` on `device`.
    pub fn check_options(device: &wgpu::Device, scene: &Scene, options: &RenderOptions) -> Result<()> {
        options.validate()?;
        Self::supports(scene, options.scattering_method())?;
        if options.method == Method::Froxel {
            options.froxel.check_fits(options.size, &device.limits())?;
        }
        let missing = Self::required_features(options.scattering_method()) - device.features();
        if !missing.is_empty() {
            return Err(Error::Device(format!(
                "the {} method needs the device features {missing:?}, which the device lacks",
                options.method.name()
            )));
        }
        Ok(())
    }

    /// Fills object slot `slot` (emptied first if filled) with `desc` at `pose`, in place: the
    /// mesh is uploaded on its first use, the uniform buffers double when `slot` is past them,
    /// and the shadow volumes get the caster's silhouette list; no pass is rebuilt and the
    /// history stays (the exact mask sees the new object in every pixel it changes). The mesh
    /// must not be empty (checked by the callers).
    pub(crate) fn set_object(&mut self, device: &wgpu::Device, slot: usize, desc: ObjectDesc, pose: glam::Mat4) {
        if self.geometry.get(slot).is_some() {
            self.remove_object(slot);
        }
        self.geometry.insert(device, slot, desc, pose);
        if let Some(volumes) = &mut self.volumes {
            volumes.silhouettes.insert(device, &self.geometry, slot);
        }
    }

    /// Empties object slot `slot`, in place (see [`Self::set_object`]).
    pub(crate) fn remove_object(&mut self, slot: usize) {
        if self.geometry.remove(slot).is_none() {
            return;
        }
        self.despawned = true;
        if let Some(volumes) = &mut self.volumes {
            volumes.silhouettes.remove(slot);
        }
        if let Some(Temporal { thesis: Some(thesis), .. }) = &mut self.temporal {
            thesis.forget(slot);
        }
    }

    /// Places the object of slot `slot` for the next [`Poses::Current`] frame (its uniform is
    /// written only if the pose changed).
    pub(crate) fn set_pose(&mut self, slot: usize, pose: glam::Mat4) {
        self.geometry.set_pose(slot, pose);
    }

    /// The object slots (tests and benchmarks read their capacity and reallocations).
    pub(crate) fn slots(&self) -> &SceneGeometry {
        &self.geometry
    }

    fn build(device: &wgpu::Device, queue: &wgpu::Queue, scene: &Scene, options: RenderOptions, kept: Kept) -> Self {
        let size = options.size;
        let s = options.scatter_scale.divisor();
        let scatter_size = [size[0].div_ceil(s), size[1].div_ceil(s)];
        let geometry = kept.geometry.unwrap_or_else(|| {
            // A new core: the scene's object `i` in slot `i`, at its first frame's pose.
            let mut geometry = SceneGeometry::new(device);
            for (i, o) in scene.objects.iter().enumerate() {
                let desc = ObjectDesc {
                    mesh: o.mesh.clone(),
                    albedo: o.albedo,
                    casts_shadows: o.casts_shadows,
                    animated: o.motion.is_some(),
                };
                geometry.insert(device, i, desc, scene.world_from_object(i, 0));
            }
            geometry
        });
        let faces = match scene.light.kind {
            LightKind::Spot { .. } | LightKind::Directional { .. } => 1,
            LightKind::Point => 6,
        };
        // The targets the temporal mask compares with last frame's keep that frame's too.
        let history = options.method == Method::Adaptive;
        let (shadow_map, frame, silhouettes) = kept.light.unwrap_or_else(|| {
            let shadow_map = ShadowMapPass::new(device, &geometry, faces, scene.light.shadow_map_size, history);
            let frame = FrameResources::new(device, &shadow_map.array_view);
            (shadow_map, frame, None)
        });
        let targets = SurfaceTargets::new(device, size, history);
        let tiles_layout = compute::tiles_layout(device);
        let method = options.scattering_method();
        let filter = options.shadow_filter();
        let volumes = (method == Method::Hybrid)
            .then(|| Box::new(ShadowVolumePass::new(device, &frame, &geometry, silhouettes, size, history)));
        // With history (adaptive over analytic) the hierarchy is a pair, as the shadow map is.
        let depth_bounds = (method == Method::Analytic).then(|| DepthBounds::new(device, &shadow_map.texture));
        let f_table = match (volumes.is_some() || depth_bounds.is_some(), kept.f_table) {
            (false, kept) => kept,
            (true, Some(t)) => Some(t),
            (true, None) => Some(f_table_texture(device, queue)),
        };
        let scatter = match (&volumes, &depth_bounds) {
            (_, Some(bounds)) => {
                let f_table = f_table.as_ref().expect("made for the analytic method");
                let inputs = ScatterInputs::Analytic(AnalyticInputs {
                    surface: &targets.view,
                    f_table: &f_table.create_view(&Default::default()),
                    depth_bounds: bounds.view(),
                });
                ScatterPass::new(device, &frame, &inputs, &tiles_layout, scatter_size, false, filter)
            }
            // The froxel method writes the naive pass's target (its own passes do the work).
            (None, None) if options.method != Method::Raymarch => {
                let inputs = ScatterInputs::Naive { surface: &targets.view };
                ScatterPass::new(device, &frame, &inputs, &tiles_layout, scatter_size, false, filter)
            }
            (None, None) => {
                let inputs = ScatterInputs::Raymarch { surface: &targets.view };
                ScatterPass::new(device, &frame, &inputs, &tiles_layout, scatter_size, false, filter)
            }
            (Some(volumes), None) => {
                let f_table = f_table.as_ref().expect("made with the volumes");
                let inputs = ScatterInputs::Hybrid(HybridInputs {
                    surface: &targets.view,
                    front: volumes.front_view(),
                    back: volumes.back_view(),
                    f_table: &f_table.create_view(&Default::default()),
                });
                let stencilled = history && options.masked_pass == MaskedPass::Stencil;
                ScatterPass::new(device, &frame, &inputs, &tiles_layout, scatter_size, stencilled, filter)
            }
        };
        let temporal = history.then(|| {
            // The thesis mask exists over hybrid only (validate refuses it over analytic).
            let thesis = volumes
                .as_ref()
                .filter(|_| options.mask == MaskKind::Thesis)
                .map(|volumes| ThesisMaskPass::new(device, &frame, &geometry, volumes, size));
            let inputs = MaskInputs {
                surface: &targets.texture,
                distances: volumes.as_ref().map(|v| (&v.front, &v.back)),
                hierarchy: depth_bounds.as_ref().map(|b| b.pyramid()),
                shadow_map: &shadow_map.texture,
                thesis: thesis.as_ref().map(|t| t.view()),
            };
            let mask = TemporalMask::new(device, &frame, &tiles_layout, &inputs, scatter_size, filter);
            let stencil = (options.masked_pass == MaskedPass::Stencil)
                .then(|| StencilPass::new(device, &frame, mask.tile_flags(), scatter_size));
            Temporal {
                mask,
                stencil,
                thesis,
                history: None,
                frames_since_full: 0,
                schedule: Schedule::new(&masked_arms(&options), options.fallback_coverage),
                warmed: false,
            }
        });
        let froxel = (options.method == Method::Froxel).then(|| Froxel {
            pass: FroxelPass::new(device, &frame, &targets.view, &scatter.view, size, scatter_size, options.froxel),
            history: None,
        });
        let upsample = (s > 1).then(|| UpsamplePass::new(device, &frame, &targets.view, &scatter.view, size));
        let timer = kept.timer.unwrap_or_else(|| PassTimer::new(device, queue));
        let readbacks = Readbacks::new(device, &timer, temporal.as_ref().map(|t| t.mask.readback_size()));
        Self {
            options,
            constants: None,
            poses: Default::default(),
            despawned: false,
            scatter_size,
            geometry,
            shadow_map,
            frame,
            targets,
            volumes,
            depth_bounds,
            scatter,
            temporal,
            froxel,
            upsample,
            timer,
            readbacks,
            frames: kept.frames,
            host_depth: None,
            host_composite: None,
            reach: None,
            f_table,
        }
    }

    /// Checks that a `size` image fits `ctx`'s device, before anything is created: each side
    /// within `max_texture_dimension_2d`, and the largest target (RGBA32F) with its read-back
    /// buffer (rows padded to 256 bytes) within `max_buffer_size`. Past those, creating the
    /// targets or mapping the read-back fails later with a less telling GPU error.
    pub fn check_size(ctx: &GpuContext, size: [u32; 2]) -> Result<()> {
        let limits = ctx.device.limits();
        let [w, h] = size;
        let too_big = |why: String| {
            Err(Error::ImageTooBig(format!(
                "a {w}x{h} image is too big for this adapter ({}): {why}",
                ctx.adapter.name
            )))
        };
        let max_side = limits.max_texture_dimension_2d;
        if w.max(h) > max_side {
            return too_big(format!("a texture side may be at most {max_side} pixels (max_texture_dimension_2d)"));
        }
        let bytes = |[w, h]: [u32; 2]| {
            (w as u64 * 16).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as u64)
                * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as u64
                * h as u64
        };
        if bytes(size) > limits.max_buffer_size {
            // The largest square that fits, for the message.
            let (mut lo, mut hi) = (0u32, max_side);
            while lo < hi {
                let mid = lo + (hi - lo).div_ceil(2);
                if bytes([mid, mid]) <= limits.max_buffer_size {
                    lo = mid
                } else {
                    hi = mid - 1
                }
            }
            return too_big(format!(
                "reading back one RGBA32F target takes {} bytes, over max_buffer_size {} (the largest square image is {lo}x{lo})",
                bytes(size),
                limits.max_buffer_size
            ));
        }
        Ok(())
    }

    /// Image size.
    pub fn size(&self) -> [u32; 2] {
        self.options.size
    }

    /// Size of the scattering grid (the image size divided by the scatter scale).
    pub fn scatter_size(&self) -> [u32; 2] {
        self.scatter_size
    }

    /// The options it was built with.
    pub fn options(&self) -> RenderOptions {
        self.options
    }

    /// Forgets the temporal history: the next adaptive frame is a full recompute.
    pub fn reset_history(&mut self) {
        if let Some(t) = &mut self.temporal {
            t.history = None;
        }
        if let Some(f) = &mut self.froxel {
            f.history = None;
        }
    }

    /// Records a frame of `scene` into the caller's `encoder`: its objects at `poses`, `ds` from
    /// `ds`, `L` into `output`. Uploads what the frame reads (through `queue`), plans it,
    /// records its passes and the copies of its statistics. It neither submits nor waits: the
    /// caller submits `encoder` when it likes, then calls [`Self::collect`], which hands back
    /// the statistics of earlier frames as they arrive. The history (what the adaptive method
    /// reuses) is booked here, so frames may be recorded back to back.
    ///
    /// Any object may move between frames (by its motion, its `transform` or its given pose):
    /// the adaptive method keeps its history, and the exact mask stays bit-exact. The objects
    /// themselves (their number, meshes, shadow casting) are those `self` was built with.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        poses: Poses,
        ds: DsSource<'_>,
        output: Output<'_>,
    ) -> Result<FrameTicket> {
        if let Poses::At(_) = poses {
            if scene.objects.len() != self.geometry.slot_count() {
                return Err(Error::InvalidOption(format!(
                    "the renderer was built for {} objects, the scene has {}",
                    self.geometry.slot_count(),
                    scene.objects.len()
                )));
            }
        }
        let host_view = match ds {
            DsSource::Host { clip_from_view, view_from_world: Some(v), .. } => Some((v, clip_from_view)),
            _ => None,
        };
        self.prepare(device, queue, scene, poses, host_view)?;
        let plan = self.plan();
        let slot = self.readbacks.free();
        if matches!(ds, DsSource::Host { .. }) && self.host_depth.is_none() {
            self.host_depth = Some(HostDepthPass::new(device, &self.frame));
        }
        let labels = self.record_passes(device, queue, encoder, scene, plan.arm, slot, ds, output);
        let full = plan.arm == Arm::Full;
        let index = match poses {
            Poses::At(index) => index,
            Poses::Current => 0,
        };
        let ticket = FrameTicket { frame: self.frames, index, arm: plan.arm, full, stats: slot.is_some() };
        self.frames += 1;
        if let Some(k) = slot {
            let tiles = self.temporal.is_some() && !full;
            self.readbacks.recorded(k, Recorded { frame: ticket, labels, tiles }, encoder);
        }
        if let (Some(t), Some((key, keep_history))) = (&mut self.temporal, plan.adaptive) {
            t.history = keep_history.then_some(key);
            t.frames_since_full = if full { 0 } else { t.frames_since_full + 1 };
        }
        if let Output::Host { target, format } = output {
            self.composite_into(device, encoder, target, format);
        }
        Ok(ticket)
    }

    /// Refuses a host viewport of another size than the image's.
    pub fn check_viewport(&self, size: [u32; 2]) -> Result<()> {
        if size != self.options.size {
            return Err(Error::InvalidOption(format!(
                "the host's viewport is {}x{}, the renderer's image {}x{} (resize it first)",
                size[0], size[1], self.options.size[0], self.options.size[1]
            )));
        }
        Ok(())
    }

    /// Composites the frame last recorded into the host's HDR `target` (of the image's size
    /// and `format`, blendable): `L = colour·e^{−σt·ds} + Lsctr`, two blended full-screen
    /// draws, after the host drew its colour into `target`.
    pub fn composite_into(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        format: wgpu::TextureFormat,
    ) {
        if self.host_composite.as_ref().is_none_or(|c| c.format() != format) {
            let lsctr = self.upsample.as_ref().map(|u| &u.view).unwrap_or(&self.scatter.view);
            self.host_composite = Some(HostCompositePass::new(device, &self.frame, format, &self.targets.view, lsctr));
        }
        let composite = self.host_composite.as_ref().expect("made above");
        composite.record(encoder, &self.frame, target);
    }

    /// In-scattered radiance `Lsctr` (`Rgba32Float`, rgb) of the frame last recorded at full
    /// resolution, for hosts that composite themselves.
    pub fn lsctr_view(&self) -> &wgpu::TextureView {
        self.upsample.as_ref().map(|u| &u.view).unwrap_or(&self.scatter.view)
    }

    /// The texture behind [`Self::lsctr_view`] (`COPY_SRC`).
    pub fn lsctr_texture(&self) -> &wgpu::Texture {
        self.upsample.as_ref().map(|u| &u.texture).unwrap_or(&self.scatter.texture)
    }

    /// The `(Ls, ds)` target and the depth buffer (`Depth32Float`, reversed Z, the camera's
    /// `clip_from_view(NEAR)`, sampled-capable) that the frame's `ds` source writes.
    pub fn targets(&self) -> &SurfaceTargets {
        &self.targets
    }

    /// The frame uniform, its bind group and the shadow map's view (what a harness's passes
    /// bind).
    pub fn frame(&self) -> &FrameResources {
        &self.frame
    }

    /// The scene's mesh buffers and per-object uniforms.
    pub fn geometry(&self) -> &SceneGeometry {
        &self.geometry
    }

    /// The statistics of the frames recorded so far that have arrived, oldest first, without
    /// waiting: starts the read-back of the frames recorded since the last call (call it after
    /// submitting them), polls the device without blocking, and takes what is ready (usually a
    /// frame or more late). The schedule learns from them: a frame's cost is the GPU time of
    /// its [`ARM_PASSES`] or, without timestamp queries, the fraction of the scattering grid
    /// dispatched.
    pub fn collect(&mut self, device: &wgpu::Device) -> Result<Vec<FrameStats>> {
        device.poll(wgpu::PollType::Poll).map_err(|e| Error::Device(format!("polling the GPU: {e}")))?;
        self.take_stats(None)
    }

    /// [`Self::collect`] after waiting for the GPU to finish everything submitted: every
    /// submitted frame's statistics. For the end of a run or a test, not for the per-frame path.
    pub fn collect_all(&mut self, device: &wgpu::Device) -> Result<Vec<FrameStats>> {
        self.collect_with(device, None)
    }

    /// [`Self::collect_all`], frame `wall.0`'s cost for the schedule being the wall time `wall.1`.
    pub fn collect_with(&mut self, device: &wgpu::Device, wall: Option<(u64, f64)>) -> Result<Vec<FrameStats>> {
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Device(format!("waiting for the GPU: {e}")))?;
        self.take_stats(wall)
    }

    /// Turns the arrived read-backs into statistics, oldest first, and gives the schedule its
    /// measurements (frame `wall.0`'s cost is the wall time `wall.1` when given).
    fn take_stats(&mut self, wall: Option<(u64, f64)>) -> Result<Vec<FrameStats>> {
        let mut arrived = self.readbacks.take_ready()?;
        arrived.sort_by_key(|a| a.frame.frame);
        let mut out = Vec::with_capacity(arrived.len());
        for a in arrived {
            let ticket = a.frame;
            let passes_ms = if a.ticks.is_empty() { Vec::new() } else { self.timer.times(&a.labels, &a.ticks) };
            let tiles = a.tiles.map(|w| parse_tiles(&w)).unwrap_or_default();
            let (covered, tiles_covered) = if ticket.full {
                (1.0, 1.0)
            } else {
                (coverage(&tiles, self.scatter_size), tile_coverage(&tiles, self.scatter_size))
            };
            if let Some(t) = &mut self.temporal {
                let timed = |names: &[&str]| -> f64 {
                    passes_ms.iter().filter(|(l, _)| names.contains(l)).map(|(_, ms)| ms).sum()
                };
                let fixed: f64 = passes_ms.iter().filter(|(l, _)| !ARM_PASSES.contains(l)).map(|(_, ms)| ms).sum();
                // The part of the frame that depends on the arm (see the schedule's "Cost"):
                // never less than the arm's own timed passes.
                let cost = match wall {
                    Some((frame, ms)) if frame == ticket.frame => (ms - fixed).max(timed(&ARM_PASSES)),
                    _ if !passes_ms.is_empty() => timed(&ARM_PASSES),
                    _ => tiles_covered,
                };
                let mask_ms = (!passes_ms.is_empty()).then(|| timed(&MASK_PASSES));
                t.schedule.record(ticket.arm, cost, mask_ms, covered);
            }
            out.push(FrameStats { ticket, passes_ms, coverage: covered, tile_coverage: tiles_covered, tiles });
        }
        Ok(out)
    }

    /// Decides the frame: an adaptive frame is a full recompute when its history does not
    /// belong to this scene state or the reused frame number is reached, otherwise what the
    /// schedule picks.
    fn plan(&self) -> FramePlan {
        let Some(t) = &self.temporal else { return FramePlan { arm: Arm::Full, adaptive: None } };
        let c = self.constants.as_ref().expect("prepared");
        let key = c.key.history(c.light_far);
        let valid = t.history.as_ref() == Some(&key);
        let reuse_reached = self.options.reuse.frames().is_some_and(|n| t.frames_since_full + 1 >= n);
        let arm = if !valid || reuse_reached { Arm::Full } else { t.schedule.next() };
        FramePlan { arm, adaptive: Some((key, t.schedule.needs_history(arm))) }
    }

    /// Uploads what the frame reads: the frame uniform and shadow-map faces when the scene's
    /// constant part changed or the light's far plane must grow, the objects' poses at `index`
    /// (and the previous frame's, for the thesis mask, with the objects whose pose changed);
    /// swaps the history pairs. `host_view`: the host's `(view_from_world, clip_from_view)`
    /// (`None`: the scene camera).
    ///
    /// The far plane encloses every object: the animated ones over the whole timeline (a walk
    /// redone only when a motion, the timeline or the light changes) and the static ones at
    /// their current poses (eight corners each, every frame: a host may move any of them). It
    /// stays while the rest of the constants stay and the objects need between half of it and
    /// all of it, so that objects moving inside it keep the history; past either bound it is
    /// made anew (a full recompute).
    fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        poses: Poses,
        host_view: Option<(glam::Mat4, glam::Mat4)>,
    ) -> Result<()> {
        // A scene edited since the renderer was built (a host's set_medium) may have lost the
        // fog box its directional light needs: an error, never a panic.
        Self::supports(scene, self.options.scattering_method())?;
        let settings = self.options.render_settings(scene);
        let view_key = match host_view {
            None => ViewKey::Camera(scene.camera.clone()),
            Some((v, p)) => ViewKey::host(v, p),
        };
        let key = ConstantsKey::of(scene, view_key, settings);
        if let Poses::At(index) = poses {
            for (i, o) in scene.objects.iter().enumerate() {
                self.geometry.set_pose(i, scene.world_from_object(i, index));
                self.geometry.set_albedo(i, o.albedo);
            }
        }
        let from = reach_origin(scene);
        let reach_key = ReachKey::of(scene);
        let animated = match &self.reach {
            Some((k, reach)) if *k == reach_key => *reach,
            _ => {
                let reach = animated_reach(scene, from);
                self.reach = Some((reach_key, reach));
                reach
            }
        };
        let statics = self.geometry.iter().filter(|(_, o)| !o.desc.animated).map(|(_, o)| (o.pose, o.bounds));
        let needed = far_plane(animated.max(static_reach(statics, from)).max(fog_reach(scene)));
        // Kept while the objects fit inside it and it is less than twice what they need: an
        // object that went far and came back (or a removed one) shrinks it again, so the frame is
        // what a fresh core would render.
        let light_far = match &self.constants {
            Some(c) if c.key == key && needed <= c.light_far && 2.0 * needed >= c.light_far => c.light_far,
            _ => needed,
        };
        if self.constants.as_ref().is_none_or(|c| c.key != key || c.light_far != light_far) {
            let view = match host_view {
                None => View::of_camera(&scene.camera, self.options.size),
                Some((v, p)) => View::from_host(v, p)?,
            };
            let (size, scale) = (self.options.size, self.options.scatter_scale.divisor());
            let uniform = FrameUniform::new(scene, &view, &settings, size, scale, light_far);
            self.frame.update(queue, &uniform);
            self.constants = Some(FrameConstants { key, light_far, faces: light_faces_to(scene, light_far).0, view });
        }
        self.frame.advance();
        self.geometry.flush(queue);
        let now: Vec<Option<glam::Mat4>> =
            (0..self.geometry.slot_count()).map(|i| self.geometry.get(i).map(|o| o.pose)).collect();
        self.poses[1] = std::mem::replace(&mut self.poses[0], now);
        if let Some(Temporal { thesis: Some(thesis), history, .. }) = &mut self.temporal {
            let before = &self.poses[1];
            let bits = |m: &glam::Mat4| m.to_cols_array().map(f32::to_bits);
            // Spawned objects (no pose before) move, drawn at their current pose twice.
            let moved = |i: usize, o: &crate::passes::geometry::GpuObject| {
                o.desc.animated || before.get(i).copied().flatten().is_none_or(|b| bits(&b) != bits(&o.pose))
            };
            let moving = self.geometry.iter().filter(|&(i, o)| moved(i, o)).map(|(i, _)| i).collect();
            let volumes = self.volumes.as_ref().expect("the thesis mask has shadow volumes");
            thesis.set_moving(device, &self.geometry, volumes, moving);
            // A removed object's previous pose can no longer be drawn: a full recompute.
            if self.despawned {
                *history = None;
            }
        }
        self.despawned = false;
        Ok(())
    }

    /// Records the frame's passes, in frame order, and the copies of its statistics into
    /// read-back slot `slot` (if any); returns the timestamp labels copied.
    #[allow(clippy::too_many_arguments)]
    fn record_passes(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        arm: Arm,
        slot: Option<usize>,
        ds: DsSource<'_>,
        output: Output<'_>,
    ) -> Vec<&'static str> {
        let constants = self.constants.as_ref().expect("prepared");
        let faces = &constants.faces;
        let (frame, geometry, timer) = (&self.frame, &self.geometry, &mut self.timer);
        timer.begin_frame();
        self.shadow_map.record(queue, encoder, frame, geometry, faces, timer);
        if let Some(bounds) = &self.depth_bounds {
            bounds.record(encoder, frame, timer);
        }
        match ds {
            DsSource::Host { depth: host, clip_from_view, .. } => {
                let pass = self.host_depth.as_ref().expect("made before recording");
                let ours = constants.view.clip_from_view;
                let (surface, depth) = (self.targets.view.current(frame), &self.targets.depth_view);
                pass.record(device, queue, encoder, frame, host, clip_from_view, ours, surface, depth, timer);
            }
            DsSource::Harness(harness) => harness.record_surface(encoder, frame, geometry, &self.targets, timer),
        }
        if let Some(volumes) = &self.volumes {
            volumes.record(queue, encoder, frame, geometry, &self.targets.depth_view, timer);
        }
        if let Some(froxel) = &mut self.froxel {
            let c = self.constants.as_ref().expect("prepared");
            let key = c.key.history(c.light_far);
            let kept = froxel.history.as_ref().filter(|(k, _)| *k == key).map(|(_, far)| *far);
            // The grid reaches the scene's farthest point from the eye over the animation.
            let eye = c.view.eye;
            let far = kept.unwrap_or_else(|| {
                let statics = geometry.iter().filter(|(_, o)| !o.desc.animated).map(|(_, o)| (o.pose, o.bounds));
                far_plane(animated_reach(scene, eye).max(static_reach(statics, eye)))
            });
            let grid = GridFrame { far, history: kept.is_some(), sequence: self.frames };
            froxel.pass.record(queue, encoder, frame, grid, timer);
            froxel.history = Some((key, far));
        }
        match (&self.temporal, arm) {
            _ if self.froxel.is_some() => {}
            // Naive, hybrid, and a full adaptive frame of the compute form: the plain
            // full-screen dispatch (the same per-pixel function, so the same bits, with no mask
            // or tile list to pay for).
            (None, _) | (Some(Temporal { stencil: None, .. }), Arm::Full) => self.scatter.record(encoder, frame, timer),
            (Some(t), arm) => {
                let (kind, precision) = match arm {
                    Arm::Full => (MaskKind::All, Precision::Coarse),
                    Arm::Exact(p) => (MaskKind::Exact, p),
                    Arm::Thesis => (MaskKind::Thesis, Precision::Coarse),
                };
                if let (Some(thesis), MaskKind::Thesis) = (&t.thesis, kind) {
                    geometry.update_previous(queue, &self.poses[1]);
                    let volumes = self.volumes.as_ref().expect("the thesis mask has shadow volumes");
                    thesis.record(queue, encoder, frame, geometry, volumes);
                }
                t.mask.record(queue, encoder, frame, kind, precision, timer);
                match &t.stencil {
                    None => self.scatter.record_tiles(encoder, frame, &t.mask.tile_list(), timer),
                    Some(s) => {
                        s.record(encoder, frame, kind == MaskKind::All, timer);
                        self.scatter.record_stencilled(encoder, frame, s, timer)
                    }
                }
                if let (false, Some(buffer)) = (arm == Arm::Full, slot.and_then(|k| self.readbacks.tiles(k))) {
                    t.mask.record_tile_readback(encoder, buffer);
                }
            }
        }
        // On the first frame, the masked arms' pipelines, over no work (compute form: the
        // stencil form's fragment pipelines are the thesis's comparison, not warmed).
        if let Some(t @ Temporal { stencil: None, warmed: false, .. }) = &mut self.temporal {
            t.mask.record_warm_up(encoder, frame);
            self.scatter.record_warm_up(encoder, frame, &t.mask.idle_tiles());
            t.warmed = true;
        }
        if let Some(u) = &self.upsample {
            u.record(encoder, frame, timer);
        }
        // The harness's tone map (a host composites into its own target, after the read-backs).
        if let Output::Harness(harness) = output {
            harness.record_output(encoder, frame, timer);
        }
        timer.resolve(encoder, slot.and_then(|k| self.readbacks.timestamps(k)))
    }

    /// The in-scattered radiance `Lsctr` (`Rgba32Float`, rgb) of the last frame recorded, on
    /// the scattering grid (what the adaptive method reuses; [`Self::scatter_size`]), for
    /// hosts that composite it themselves or copy it (`COPY_SRC`). Valid once the frame's
    /// encoder was submitted, until the next frame is recorded.
    pub fn scatter_texture(&self) -> &wgpu::Texture {
        &self.scatter.texture
    }

    /// In-scattered radiance `Lsctr` of the last frame at full resolution (upsampled if the
    /// scattering runs at reduced resolution).
    pub fn read_lsctr(&self, ctx: &GpuContext) -> Result<Vec<[f32; 3]>> {
        let texture = self.upsample.as_ref().map(|u| &u.texture).unwrap_or(&self.scatter.texture);
        Ok(readback::read_rgba32f(ctx, texture)?.into_iter().map(|p| [p[0], p[1], p[2]]).collect())
    }

    /// `Lsctr` on the scattering grid itself (what temporal reuse keeps), rgb.
    pub fn read_scatter(&self, ctx: &GpuContext) -> Result<Vec<[f32; 3]>> {
        Ok(readback::read_rgba32f(ctx, &self.scatter.texture)?.into_iter().map(|p| [p[0], p[1], p[2]]).collect())
    }

    /// `(d_front, d_back)` per pixel of the last frame (hybrid and adaptive only).
    pub fn read_shadow_distances(&self, ctx: &GpuContext) -> Result<Option<(Vec<f32>, Vec<f32>)>> {
        let Some(volumes) = &self.volumes else { return Ok(None) };
        let f = readback::read_texture(ctx, volumes.front.current(&self.frame), 4)?;
        let b = readback::read_texture(ctx, volumes.back.current(&self.frame), 4)?;
        Ok(Some((bytemuck::cast_slice(&f).to_vec(), bytemuck::cast_slice(&b).to_vec())))
    }

    /// The first face of the light's shadow map of the last frame (depth per texel in [0, 1],
    /// 1 where no caster is; row-major) and its side in texels. A spot light has one face; a
    /// point light's cube has six.
    pub fn read_shadow_map(&self, ctx: &GpuContext) -> Result<(u32, Vec<f32>)> {
        let texture = self.shadow_map.texture.current(&self.frame);
        let bytes = readback::read_texture(ctx, texture, 4)?;
        Ok((texture.width(), bytemuck::cast_slice(&bytes).to_vec()))
    }

    /// Every face of the light's shadow map of the last frame with the matrices it was drawn
    /// with: the CPU reference's shadow-map visibility
    /// ([`crate::physics::reference::ReferenceWorld::with_shadow_map`]).
    pub fn read_shadow_map_visibility(
        &self,
        ctx: &GpuContext,
    ) -> Result<crate::physics::reference::ShadowMapVisibility> {
        let texture = self.shadow_map.texture.current(&self.frame);
        let depth = (0..texture.depth_or_array_layers())
            .map(|k| Ok(bytemuck::pod_collect_to_vec(&readback::read_texture_layer(ctx, texture, k, 4)?)))
            .collect::<Result<_>>()?;
        let clip_from_world = self.constants.as_ref().map(|c| c.faces.clone()).unwrap_or_default();
        Ok(crate::physics::reference::ShadowMapVisibility {
            size: texture.width(),
            clip_from_world,
            depth,
            offset: [0.0, 0.0],
        })
    }

    /// `(Ls.rgb, ds)` of the last frame.
    pub fn read_surface(&self, ctx: &GpuContext) -> Result<Vec<[f32; 4]>> {
        readback::read_rgba32f(ctx, self.targets.texture.current(&self.frame))
    }
}
