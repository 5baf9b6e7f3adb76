//! The settings a host sets on [`super::Volumetrics`]: how the in-scattering is computed, the
//! core's [`RenderOptions`] less the image size (which comes from the host's view) and the
//! peers' knobs (at their defaults).
//!
//! No paper: plumbing.

use crate::options::{
    Base, MaskKind, MaskedPass, Method, Precision, RenderOptions, Reuse, ScatterScale, ShadowFilter,
    DEFAULT_FALLBACK_COVERAGE, DEFAULT_MEMORY_BUDGET,
};

/// How the in-scattering is computed (the [`RenderOptions`] a host sets; the image size comes
/// from the host's view).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Scattering method.
    pub method: Method,
    /// The adaptive method's base method.
    pub base: Base,
    /// Resolution of the scattering grid.
    pub scatter_scale: ScatterScale,
    /// Mask of the adaptive method.
    pub mask: MaskKind,
    /// Reused frame number `N` of the adaptive method.
    pub reuse: Reuse,
    /// Coverage above which the adaptive method recomputes everything (see
    /// [`RenderOptions::fallback_coverage`]).
    pub fallback_coverage: f64,
    /// Precision of the exact mask; `None`: the cheapest, measured.
    pub precision: Option<Precision>,
    /// How the adaptive method runs its masked scattering.
    pub masked_pass: MaskedPass,
    /// Distance between ray-march samples (m).
    pub march_step: f32,
    /// Upper bound on samples per ray.
    pub max_samples: u32,
    /// The in-scattering's shadow-map filter; `None`: the method's own (see
    /// [`RenderOptions::shadow_filter`]).
    pub shadow_filter: Option<ShadowFilter>,
    /// The GPU memory the passes and the objects' buffers may take (bytes; see
    /// [`RenderOptions::memory_budget`], default [`DEFAULT_MEMORY_BUDGET`]).
    pub memory_budget: u64,
}

impl Default for Settings {
    /// The library's default method ([`crate::options::DEFAULT_METHOD`]: adaptive over
    /// analytic) with the exact mask, `N = 3`, full resolution, a 5 cm march step (for a
    /// marching base), at most 1024 samples (a scene file's defaults).
    fn default() -> Self {
        Self {
            method: crate::options::DEFAULT_METHOD,
            base: crate::options::DEFAULT_BASE,
            scatter_scale: ScatterScale::Full,
            mask: MaskKind::Exact,
            reuse: Reuse::THESIS,
            fallback_coverage: DEFAULT_FALLBACK_COVERAGE,
            precision: None,
            masked_pass: MaskedPass::Tiles,
            march_step: 0.05,
            max_samples: 1024,
            shadow_filter: None,
            memory_budget: DEFAULT_MEMORY_BUDGET,
        }
    }
}

impl Settings {
    /// The core's options for images of `size`.
    pub(super) fn options(&self, size: [u32; 2]) -> RenderOptions {
        RenderOptions {
            size,
            method: self.method,
            base: self.base,
            scatter_scale: self.scatter_scale,
            mask: self.mask,
            reuse: self.reuse,
            fallback_coverage: self.fallback_coverage,
            precision: self.precision,
            masked_pass: self.masked_pass,
            march_step: Some(self.march_step),
            max_samples: Some(self.max_samples),
            shadow_filter: self.shadow_filter,
            memory_budget: self.memory_budget,
            // The peers' knobs (raymarch steps, the froxel grid) at their defaults.
            ..RenderOptions::new(size, self.method)
        }
    }
}
