//! The analytic airlight model of Sun, Ramamoorthi, Narasimhan & Nayar (2005) in `f64`, a
//! numerically stable evaluation of it, and the data of a GPU lookup table of its special
//! function `F`.
//!
//! Reference: B. Sun, R. Ramamoorthi, S. G. Narasimhan, S. K. Nayar, *A Practical Analytic
//! Single Scattering Model for Real Time Rendering*, ACM Trans. Graph. 24(3) (SIGGRAPH 2005),
//! 1040–1049. Quadrature: the 7/15-point Gauss–Kronrod pair of R. Piessens et al., *QUADPACK*
//! (Springer 1983), in [`super::quadrature`].
//!
//! # The integral
//!
//! Point light of intensity `I0` at `S`, isotropic phase `1/(4π)`, homogeneous medium
//! `σs, σt`, camera ray `E + x·v` (`v` unit, `x` the distance from the eye). On a fully lit
//! segment `[x0, x1]` the single-scattered radiance is
//!
//! ```text
//! L(x0, x1) = σs·I0/(4π) · K(x0, x1),   K(x0, x1) = ∫_{x0}^{x1} e^{−σt·(d(x) + x)} / d(x)² dx,
//! ```
//!
//! `d(x) = |E + x·v − S|`. Everything here computes the *normalised airlight* `K`.
//!
//! # Derivation of the closed form
//!
//! Let `Dsv = |S − E|`, `γ` the angle between `v` and `S − E`, `c = Dsv·cosγ` (the ray
//! parameter of the point closest to the light), `h = Dsv·sinγ` (the light's distance from the
//! ray's line), `t = x − c`. Then `d² = h² + t²`. Substitute `t = h·tanθ`, `θ ∈ (−π/2, π/2)`:
//! `dx = h·sec²θ dθ` and `d = h·secθ`, so `dx/d² = dθ/h`, and
//! `d + x = h·secθ + h·tanθ + c = c + h·(1 + sinθ)/cosθ`. Now put `θ = 2ξ − π/2`:
//! `sinθ = −cos2ξ`, `cosθ = sin2ξ`, hence `(1 + sinθ)/cosθ = (1 − cos2ξ)/sin2ξ =
//! 2sin²ξ/(2 sinξ cosξ) = tanξ` and `dθ = 2dξ`:
//!
//! ```text
//! d + x = Dsv·cosγ + Dsv·sinγ·tanξ,       ξ(x) = π/4 + ½·atan((x − Dsv·cosγ)/(Dsv·sinγ)) ∈ (0, π/2),
//! K = (2/h) ∫_{ξ(x0)}^{ξ(x1)} e^{−Tsv·cosγ − A1·tanξ} dξ
//!   = 2·e^{−Tsv·cosγ} / (Dsv·sinγ) · [F(A1, ξ(x1)) − F(A1, ξ(x0))],
//! ```
//!
//! with `Tsv = σt·Dsv`, `A1 = Tsv·sinγ = σt·h`, `F(u, w) = ∫₀^w e^{−u·tanξ} dξ`. Times
//! `σs·I0/(4π)` this is the claimed `σs·I0·e^{−Tsv·cosγ}/(2π·Dsv·sinγ)·[F(A1, ξ1) − F(A1, ξ0)]`.
//! For a segment starting at the eye `ξ(0) = π/4 − ½·atan(cotγ) = γ/2`, which is the lower limit
//! `F(A1, γ/2)` of the paper. Both identities (`d + x` in terms of `ξ`, `ξ(0) = γ/2`) are checked
//! by the tests, and the closed form against direct quadrature.
//!
//! # Where the plain closed form fails ([`segment_analytic`])
//!
//! Its relative error is about `ε_F·(F(A1, ξ0) + F(A1, ξ1))/ΔF + ε_ξ·(π/2)/Δξ`, with `ε_F` the
//! relative error of the `F` values, `ε_ξ` the rounding of `ξ` and `ΔF`, `Δξ` the exact
//! differences. Two regimes make this large:
//!
//! - **Thick medium, light to the side or behind: `Tsv·(1 − cosγ)` large** (worst for
//!   `cosγ < 0`). Since `d + x ≥ Dsv` (triangle inequality) the `ξ`-integrand
//!   `e^{−A1·tanξ} = e^{−σt(d+x)}·e^{Tsv·cosγ} ≤ e^{−Tsv(1−cosγ)}`, so `ΔF` is as small as
//!   `e^{−Tsv(1−cosγ)}` (down to `e^{−2Tsv}`) while the `F` values are `O(1/(1 + A1))`: the
//!   factor `e^{−Tsv·cosγ}` multiplies a catastrophically cancelling difference.
//! - **`sinγ → 0`.** The prefactor `1/h` blows up while `Δξ ∝ h` vanishes (`ξ` crowds at `0`
//!   or `π/2`), so the error grows like `ε/h`; at `sinγ = 0` it is `0/0` (non-finite).
//!
//! Measured on the brief's grid (`γ ∈ {1e-4 … π − 1e-4}`, `Dsv ∈ {0.5, 3, 15}`,
//! `σt ∈ {0.001 … 1}`, four segments within `[0, 30]`; test
//! `closed_form_matches_quadrature_where_well_conditioned`), in `f64` with `F` from
//! [`f_exact`]: 408 of 432 cases are within `1e-6`, among them all 320 whose condition estimate
//! is `≤ 1e5`. The 24 failures: 15 at `Dsv = 15, σt = 1, γ ∈ {2, 3, π − 0.01, π − 1e-4}`
//! (`Tsv(1 − cosγ) ≥ 21`; errors `1e-6 … 6e5`, i.e. meaningless), 5 at `γ = π − 1e-4` with
//! `Tsv(1 − cosγ) ∈ {6, 9}` (errors `2e-6 … 4e-3`), and 4 on the segment `[5, 30]` past the
//! light at `σt = 1`, `sinγ ≤ 0.01`, `Dsv ≤ 3` (errors `1e-6 … 2.4e-5`). In `f32` (the
//! GPU with a perfect `F` table; test `f32_closed_form_is_garbage_where_stable_form_is_fine`)
//! the error exceeds `1e-3` of the pixel's whole in-scattering from `Tsv(1 − cosγ) ≈ 6`, reaches
//! 10–100 % at `Tsv(1 − cosγ) ≥ 15`, and a whole `[0, 30]` pixel at `Dsv = 15, σt = 1, γ ≥ 2`
//! comes out as exactly `0`.
//!
//! # The stable evaluation ([`segment_stable`])
//!
//! Fold the prefactor into the integrand: `e^{−Tsv·cosγ}·e^{−A1·tanξ} = e^{−σt·(d+x)}`, whose
//! exponent is `≤ −Tsv ≤ 0`. The integrand is positive and bounded, so there is nothing to cancel.
//! The `1/h` is folded into the variable as well, and `ξ` is measured from the nearer end of
//! `[0, π/2]`, so no precision is lost when `ξ` crowds there. The segment is split at the closest
//! point `t = 0`:
//!
//! - before it (`t ≤ 0`): `p = 2ξ/h = atan2(h, −t)/h`, `dp = dx/d²`, `d + x = c + h·tan(h·p/2)`;
//! - after it (`t ≥ 0`): `q = (π − 2ξ)/h = atan2(h, t)/h`, `dq = −dx/d²`,
//!   `d + x = c + (2/q)·z·cot z` with `z = h·q/2`.
//!
//! `atan2` gives `p, q` to full relative precision even for tiny `h`, and as `h → 0` they tend
//! continuously to `1/|t|` (then `d + x = c` before the light and `c + 2t` after it), so
//! `sinγ = 0` needs no separate branch. The only singular case is a segment through the light
//! itself (`h = 0` and `t = 0` inside it), where `K = ∞`: then [`segment_stable`] (and
//! [`segment_quadrature`]) return `f64::INFINITY`. For `h > 0` the `p, q` intervals are at most
//! `π/(2h)` long and the integrand is smooth and bounded: before the light it is nearly constant
//! (between `e^{−σt·c}` and `e^{−σt·(c+h)}`), after it decays smoothly (like `e^{−2σt/q}`) as
//! `q → 0`. It is integrated by globally adaptive Gauss–Kronrod to relative `1e-12` rather than
//! by a fixed Gauss–Legendre rule, because for large `σt` the integrand can fall by many orders of
//! magnitude over the interval, where a fixed rule would need a case-dependent panel count.
//!
//! # The GPU table of `F` ([`FTable`])
//!
//! It tabulates `G(u, w) = F(u, w)/w` (`G(u, 0) = 1`), not `F`: `F ≈ w − u·w²/2` near `w = 0`,
//! so linear interpolation of `F` has a relative error `≈ u·Δw/8` in the first cells, while `G` is
//! smooth with `G = O(1)` there. Measured during development (`u_max = 10`, `u = u_max·s²`, max
//! over `u ∈ [0, 10]`, `w ∈ [0.01, π/2 − 0.01]`): bilinear `F` needs `≥ 512²` texels (`6.7e-4`),
//! bilinear `G` has `6.0e-4` at `128²` and `1.4e-4` at `256²`; a uniform `u` mapping is ~10× worse
//! (the `u·ln u` behaviour of `F(u, π/2)` at small `u`). Default and tested: `256 × 256`,
//! `u_max = 10`, max relative error `4.8e-4` (at cell centres; `4.4e-4` on a dense off-node grid)
//! over the whole `u ∈ [0, 10]`, `w ∈ (0, π/2)`, worst at `u → 0`, `w → π/2`. Should scenes need
//! `A1` up to 20: `256²` with `u_max = 20` measured `5.9e-4` over `u ∈ [0, 20]` in development.
//!
//! Layout: `data` is row-major, `nu` texels wide (texture `x` = the `u` axis) and `nw` rows high
//! (texture `y` = the `w` axis): texel `(i, j)` is `data[j·nu + i]` and holds `G(u_i, w_j)` with
//! `u_i = u_max·(i/(nu−1))²`, `w_j = (π/2)·j/(nw−1)`. Upload as an `R32Float` texture of size
//! `nu × nw`, and sample it (linear filter, clamp-to-edge) at
//!
//! ```text
//! tx = (sqrt(u/u_max)·(nu−1) + 0.5)/nu,   ty = (w/(π/2)·(nw−1) + 0.5)/nw,   F ≈ w · texel(tx, ty),
//! ```
//!
//! which puts the first and last nodes on texel centres, so clamping never acts inside the domain
//! ([`FTable::texcoord`], [`FTable::lookup`]). `u > u_max` is clamped to `u_max` (wrong there).
//! Note for the GPU side: `R32Float` is only filterable with `wgpu::Features::FLOAT32_FILTERABLE`;
//! without it, `textureLoad` the four texels and interpolate as [`FTable::sample`] does. Hardware
//! filtering rounds the weights to 8 fractional bits; the tests show the table stays within
//! `1e-3` with such weights too.

use std::f64::consts::FRAC_PI_2;
#[cfg(test)]
use std::f64::consts::FRAC_PI_4;

#[cfg(test)]
use glam::DVec3;

use super::quadrature::integrate;

/// Relative tolerance of every adaptive quadrature in this module.
const REL_TOL: f64 = 1e-12;

/// The geometry of a camera ray relative to a point light, as the airlight model needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg(test)]
pub struct RayGeometry {
    /// `Dsv = |S − E|`, the distance from the eye to the light.
    pub dsv: f64,
    /// `cosγ`, `γ` the angle between the ray direction and `S − E`.
    pub cos_gamma: f64,
    /// `sinγ ≥ 0`.
    pub sin_gamma: f64,
}

#[cfg(test)]
impl RayGeometry {
    /// The geometry of the ray from `eye` along the unit vector `dir`, for a light at `light`.
    /// `sinγ` comes from the cross product, so it is accurate for rays nearly through the light.
    /// An eye at the light gets `Dsv = 0`, `cosγ = 1`, `sinγ = 0` (then `d(x) = x`).
    pub fn new(eye: DVec3, dir: DVec3, light: DVec3) -> RayGeometry {
        debug_assert!((dir.length() - 1.0).abs() < 1e-9, "dir must be a unit vector");
        let to_light = light - eye;
        let dsv = to_light.length();
        if dsv == 0.0 {
            return RayGeometry { dsv, cos_gamma: 1.0, sin_gamma: 0.0 };
        }
        let cos_gamma = (dir.dot(to_light) / dsv).clamp(-1.0, 1.0);
        let sin_gamma = (dir.cross(to_light).length() / dsv).clamp(0.0, 1.0);
        RayGeometry { dsv, cos_gamma, sin_gamma }
    }

    /// `c = Dsv·cosγ`: the ray parameter of the point closest to the light.
    pub fn closest(&self) -> f64 {
        self.dsv * self.cos_gamma
    }

    /// `h = Dsv·sinγ`: the light's distance from the ray's line.
    pub fn height(&self) -> f64 {
        self.dsv * self.sin_gamma
    }

    /// `d(x)`: the distance from the light to the ray point at distance `x` from the eye.
    pub fn distance_to_light(&self, x: f64) -> f64 {
        self.height().hypot(x - self.closest())
    }

    /// `ξ(x) = π/4 + ½·atan((x − Dsv·cosγ)/(Dsv·sinγ))`, the paper's variable (needs `sinγ > 0`).
    pub fn xi(&self, x: f64) -> f64 {
        FRAC_PI_4 + 0.5 * ((x - self.closest()) / self.height()).atan()
    }
}

/// `F(u, w) = ∫₀^w e^{−u·tanξ} dξ` for `u ≥ 0`, `w ∈ [0, π/2]` (clamped into it), by adaptive
/// Gauss–Kronrod to relative `1e-12`. `F(0, w) = w` and `F(u, 0) = 0` exactly; `w = π/2` is fine
/// (the integrand tends smoothly to 0 there for `u > 0`).
pub fn f_exact(u: f64, w: f64) -> f64 {
    debug_assert!(u >= 0.0, "F(u, w) needs u ≥ 0, got {u}");
    let w = w.clamp(0.0, FRAC_PI_2);
    if u == 0.0 || w == 0.0 {
        return w;
    }
    integrate(|xi: f64| (-u * xi.tan()).exp(), &[0.0, w], REL_TOL)
}

/// The normalised airlight `K(x0, x1) = ∫_{x0}^{x1} e^{−σt(d+x)}/d² dx` (multiply by
/// `σs·I0/(4π)` for radiance) by adaptive Gauss–Kronrod in `x` to relative `1e-12`: the
/// reference. The interval is split at the closest point and at `c ± h·4^k`, so the `1/d²`
/// peak of width `h` is resolved however narrow it is. `0` for `x1 ≤ x0`; `f64::INFINITY` when
/// the segment passes through the light.
#[cfg(test)]
pub fn segment_quadrature(geom: &RayGeometry, sigma_t: f64, x0: f64, x1: f64) -> f64 {
    if x1 <= x0 {
        return 0.0;
    }
    let (c, h) = (geom.closest(), geom.height());
    if h == 0.0 && x0 <= c && c <= x1 {
        return f64::INFINITY;
    }
    let mut breaks = vec![x0, x1];
    if c > x0 && c < x1 {
        breaks.push(c);
    }
    let mut s = h;
    while s > 0.0 && s.is_finite() && (c - s > x0 || c + s < x1) {
        breaks.extend([c - s, c + s].into_iter().filter(|&x| x > x0 && x < x1));
        s *= 4.0;
    }
    breaks.sort_by(f64::total_cmp);
    breaks.dedup();
    integrate(
        |x: f64| {
            let d = h.hypot(x - c);
            (-sigma_t * (d + x)).exp() / (d * d)
        },
        &breaks,
        REL_TOL,
    )
}

/// `K(x0, x1)` by the closed form `2·e^{−Tsv·cosγ}/(Dsv·sinγ)·[F(A1, ξ(x1)) − F(A1, ξ(x0))]`
/// with [`f_exact`], exactly as written in the paper. Ill-conditioned where `Tsv·(1 − cosγ)` is
/// large (worst with the light behind, `cosγ < 0`) and for `sinγ → 0` (see the module doc for
/// the measured failures); non-finite at `sinγ = 0`.
#[cfg(test)]
pub fn segment_analytic(geom: &RayGeometry, sigma_t: f64, x0: f64, x1: f64) -> f64 {
    let h = geom.height();
    let u = sigma_t * h;
    2.0 * (-sigma_t * geom.closest()).exp() / h * (f_exact(u, geom.xi(x1)) - f_exact(u, geom.xi(x0)))
}

/// `K(x0, x1)`, numerically stable in every regime: the paper's `ξ`-integral with the prefactor
/// folded into the (positive, bounded) integrand `e^{−σt(d+x)}` and `ξ` rescaled by `2/h` from
/// the nearer end of `[0, π/2]` (see the module doc), integrated by adaptive Gauss–Kronrod to
/// relative `1e-12`. `0` for `x1 ≤ x0`; `f64::INFINITY` exactly when the segment passes through
/// the light (`sinγ = 0` and the light's ray parameter in `[x0, x1]`).
#[cfg(test)]
pub fn segment_stable(geom: &RayGeometry, sigma_t: f64, x0: f64, x1: f64) -> f64 {
    if x1 <= x0 {
        return 0.0;
    }
    let (c, h) = (geom.closest(), geom.height());
    let (t0, t1) = (x0 - c, x1 - c);
    if h == 0.0 && t0 <= 0.0 && t1 >= 0.0 {
        return f64::INFINITY;
    }
    // `atan2(h, s)/h` for `s ≥ 0`: `2ξ/h` before the closest point (`s = −t`), `(π − 2ξ)/h`
    // after it (`s = t`); its `h → 0` limit `1/s` for `h = 0`.
    let scaled_angle = |s: f64| if h == 0.0 { 1.0 / s } else { h.atan2(s) / h };
    let mut k = 0.0;
    if t0 < 0.0 {
        // d + x = c + h·tanξ, ξ = h·p/2; dp = dx/d².
        let (pa, pb) = (scaled_angle(-t0), scaled_angle(-t1.min(0.0)));
        k += integrate(|p: f64| (-sigma_t * (c + h * (0.5 * h * p).tan())).exp(), &[pa, pb], REL_TOL);
    }
    if t1 > 0.0 {
        // d + x = c + h·cot(π/2 − ξ) = c + (2/q)·z·cot z, z = h·q/2; dq = −dx/d².
        let (qa, qb) = (scaled_angle(t1), scaled_angle(t0.max(0.0)));
        let z_cot_z = |z: f64| if z == 0.0 { 1.0 } else { z / z.tan() };
        // The integrand's features scale with q (it behaves like e^{−2σt/q}), and qb/qa can be
        // ~1/h: split geometrically so each piece spans a factor ≤ 4.
        let mut breaks = vec![qa];
        while qa > 0.0 && breaks[breaks.len() - 1] * 4.0 < qb {
            breaks.push(breaks[breaks.len() - 1] * 4.0);
        }
        breaks.push(qb);
        k += integrate(|q: f64| (-sigma_t * (c + 2.0 / q * z_cot_z(0.5 * h * q))).exp(), &breaks, REL_TOL);
    }
    k
}

/// The data of a GPU lookup table of `F`: `G(u, w) = F(u, w)/w` on `u = u_max·s²`, `s ∈ [0, 1]`,
/// × `w ∈ [0, π/2]`, both with nodes on texel centres. Row-major, `nu` wide (`x` = `u`), `nw`
/// high (`y` = `w`); the module doc gives the layout and the shader's texture coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct FTable {
    /// The largest tabulated `u`; larger `u` are clamped to it.
    pub u_max: f64,
    /// Texels along `u` (texture width).
    pub nu: u32,
    /// Texels along `w` (texture height).
    pub nw: u32,
    /// `nu·nw` values `G(u_i, w_j)` at `data[j·nu + i]`.
    pub data: Vec<f32>,
}

impl FTable {
    /// Recommended texels along `u`.
    pub const DEFAULT_NU: u32 = 256;
    /// Recommended texels along `w`.
    pub const DEFAULT_NW: u32 = 256;
    /// Recommended `u_max`: covers `A1 = σt·Dsv·sinγ` whenever `σt·Dsv ≤ 10` (e.g. `σt ≤ 1/m`,
    /// `Dsv ≤ 10 m`); larger `A1` are clamped to it.
    pub const DEFAULT_U_MAX: f64 = 10.0;

    /// Samples `G = F/w` (`G(u, 0) = 1`) at the `nu × nw` nodes, rounded to `f32`.
    pub fn build(nu: u32, nw: u32, u_max: f64) -> FTable {
        assert!(nu >= 2 && nw >= 2 && u_max > 0.0, "need nu, nw ≥ 2 and u_max > 0");
        let mut table = FTable { u_max, nu, nw, data: Vec::with_capacity(nu as usize * nw as usize) };
        for j in 0..nw {
            let w = table.node_w(j);
            for i in 0..nu {
                let g = if w == 0.0 { 1.0 } else { f_exact(table.node_u(i), w) / w };
                table.data.push(g as f32);
            }
        }
        table
    }

    /// `u_i = u_max·(i/(nu−1))²`, the `u` of texel column `i`.
    pub fn node_u(&self, i: u32) -> f64 {
        let s = f64::from(i) / f64::from(self.nu - 1);
        self.u_max * s * s
    }

    /// `w_j = (π/2)·j/(nw−1)`, the `w` of texel row `j`.
    pub fn node_w(&self, j: u32) -> f64 {
        FRAC_PI_2 * f64::from(j) / f64::from(self.nw - 1)
    }

    /// The normalised texture coordinates of `(u, w)`:
    /// `[(sqrt(u/u_max)·(nu−1) + 0.5)/nu, (w/(π/2)·(nw−1) + 0.5)/nw]`.
    #[cfg(test)]
    pub fn texcoord(&self, u: f64, w: f64) -> [f64; 2] {
        let s = (u.max(0.0) / self.u_max).sqrt();
        let (nu, nw) = (f64::from(self.nu), f64::from(self.nw));
        [(s * (nu - 1.0) + 0.5) / nu, (w / FRAC_PI_2 * (nw - 1.0) + 0.5) / nw]
    }

    /// The table sampled as a GPU linear sampler with clamp-to-edge does it, at normalised
    /// texture coordinates `tex` (texel centres at `(i + 0.5)/n`): returns the interpolated `G`.
    #[cfg(test)]
    pub fn sample(&self, tex: [f64; 2]) -> f64 {
        self.sample_with(tex, |f| f)
    }

    /// `F(u, w)` as the GPU gets it: `w · sample(texcoord(u, w))`.
    #[cfg(test)]
    pub fn lookup(&self, u: f64, w: f64) -> f64 {
        w * self.sample(self.texcoord(u, w))
    }

    /// The largest `|lookup − F|/F` (against [`f_exact`]) over a `samples × samples` grid,
    /// uniform in the table's coordinates: `s = sqrt(u/u_max)` over `u ∈ u_range` and `w` over
    /// `(0, π/2)`, at the centres `(k + 0.5)/samples` of the grid cells (so off the nodes).
    #[cfg(test)]
    pub fn max_relative_error(&self, u_range: [f64; 2], samples: u32) -> f64 {
        self.max_relative_error_with(u_range, samples, |f| f)
    }

    /// [`Self::sample`] with the interpolation weights passed through `weight` (the tests model
    /// hardware filtering's 8-bit weights with it).
    #[cfg(test)]
    fn sample_with(&self, tex: [f64; 2], weight: impl Fn(f64) -> f64) -> f64 {
        let axis = |t: f64, n: u32| {
            let p = t * f64::from(n) - 0.5;
            let i0 = p.floor();
            let clamp = |i: f64| i.clamp(0.0, f64::from(n - 1)) as usize;
            (clamp(i0), clamp(i0 + 1.0), weight(p - i0))
        };
        let (i0, i1, fx) = axis(tex[0], self.nu);
        let (j0, j1, fy) = axis(tex[1], self.nw);
        let texel = |i: usize, j: usize| f64::from(self.data[j * self.nu as usize + i]);
        let row = |j: usize| (1.0 - fx) * texel(i0, j) + fx * texel(i1, j);
        (1.0 - fy) * row(j0) + fy * row(j1)
    }

    /// [`Self::max_relative_error`] with the weights passed through `weight`.
    #[cfg(test)]
    fn max_relative_error_with(&self, u_range: [f64; 2], samples: u32, weight: impl Fn(f64) -> f64) -> f64 {
        let s_lo = (u_range[0].max(0.0) / self.u_max).sqrt();
        let s_hi = (u_range[1].max(0.0) / self.u_max).sqrt();
        let mut worst = 0.0f64;
        for a in 0..samples {
            let s = s_lo + (s_hi - s_lo) * (f64::from(a) + 0.5) / f64::from(samples);
            let u = self.u_max * s * s;
            for b in 0..samples {
                let w = FRAC_PI_2 * (f64::from(b) + 0.5) / f64::from(samples);
                let exact = f_exact(u, w);
                let table = w * self.sample_with(self.texcoord(u, w), &weight);
                worst = worst.max(((table - exact) / exact).abs());
            }
        }
        worst
    }
}

#[cfg(test)]
mod tests;
