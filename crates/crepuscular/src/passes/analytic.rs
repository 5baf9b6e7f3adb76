//! The analytic method's scattering (`analytic.wgsl`, run by [`super::scatter::ScatterPass`]
//! like the other methods, profiler scope "scatter"): per pixel, the view ray's in-scattering
//! integrated exactly over the shadow map's hard visibility, with no march step. The ray's
//! footprint in each shadow-map face is a line (the face's projection is projective), walked
//! texel by texel (a 2D DDA); inside a texel the lit/shadowed transition is the root of a
//! linear function of the ray parameter, solved exactly; each lit run is integrated with the
//! analytic airlight of Sun et al. (2005), as hybrid does for its lit segments (a directional
//! light's, over its orthographic face, by the sunlight closed form of `common.wgsl`). The ray's
//! interval is its stretch in the medium: clipped to a fog box, to infinity for a sky ray of an
//! unbounded medium (past the light's far plane the walk compares at depth 1). Runs of texels
//! entirely lit or entirely shadowed are skipped with the min/max depth hierarchy built each
//! frame ([`super::depth_bounds`]; Chen, Baran, Durand, Jarosz 2011 do it in 1D per epipolar
//! line). The shadows are those of Billeter, Sintorn and Assarsson (HPG 2010), exact with
//! respect to the shadow map, found here by traversal instead of rasterised light volumes.
//! With the box filter ([`crate::options::ShadowFilter::Box`], the even 2×2 PCF) the ray is
//! walked four times, at texel offsets (±½, ±½), and the four results averaged: still exact.
//! Derivation in docs/ALGORITHM.md.

use super::frame::PingPong;
use super::shader::{Shader, AIRLIGHT_WGSL, COMMON_WGSL, RAY_PLAN_WGSL};

/// The program, then the compute entry points it shares with the other methods.
const WGSL: &str = concat!(include_str!("../shaders/analytic.wgsl"), include_str!("../shaders/scatter_entry.wgsl"));
const PRELUDE: &[&str] = &[COMMON_WGSL, RAY_PLAN_WGSL, AIRLIGHT_WGSL];

/// Analytic, over every pixel and over a tile list.
pub const SCATTER: [Shader; 2] = [
    Shader { label: "scatter analytic", prelude: PRELUDE, wgsl: WGSL, defines: &[] },
    Shader { label: "scatter analytic tiled", prelude: PRELUDE, wgsl: WGSL, defines: &["TILED"] },
];
/// The pass's shaders.
#[cfg(test)]
pub const SHADERS: &[Shader] = &SCATTER;

/// The textures the analytic method reads.
pub struct AnalyticInputs<'a> {
    /// `(Ls, ds)`.
    pub surface: &'a PingPong<wgpu::TextureView>,
    /// The `F/w` table.
    pub f_table: &'a wgpu::TextureView,
    /// The min/max depth hierarchy, per slot ([`super::depth_bounds::DepthBounds::view`]).
    pub depth_bounds: &'a PingPong<wgpu::TextureView>,
}

impl AnalyticInputs<'_> {
    /// The views of slot `k` in binding order (group 1, bindings 0..3), with the slot kinds.
    pub fn views(&self, k: usize) -> [&wgpu::TextureView; 3] {
        [self.surface.slot(k), self.f_table, self.depth_bounds.slot(k)]
    }
}
