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

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

use glam::DVec3;

use super::quadrature::integrate;

/// Relative tolerance of every adaptive quadrature in this module.
const REL_TOL: f64 = 1e-12;

/// The geometry of a camera ray relative to a point light, as the airlight model needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayGeometry {
    /// `Dsv = |S − E|`, the distance from the eye to the light.
    pub dsv: f64,
    /// `cosγ`, `γ` the angle between the ray direction and `S − E`.
    pub cos_gamma: f64,
    /// `sinγ ≥ 0`.
    pub sin_gamma: f64,
}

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
    pub fn texcoord(&self, u: f64, w: f64) -> [f64; 2] {
        let s = (u.max(0.0) / self.u_max).sqrt();
        let (nu, nw) = (f64::from(self.nu), f64::from(self.nw));
        [(s * (nu - 1.0) + 0.5) / nu, (w / FRAC_PI_2 * (nw - 1.0) + 0.5) / nw]
    }

    /// The table sampled as a GPU linear sampler with clamp-to-edge does it, at normalised
    /// texture coordinates `tex` (texel centres at `(i + 0.5)/n`): returns the interpolated `G`.
    pub fn sample(&self, tex: [f64; 2]) -> f64 {
        self.sample_with(tex, |f| f)
    }

    /// `F(u, w)` as the GPU gets it: `w · sample(texcoord(u, w))`.
    pub fn lookup(&self, u: f64, w: f64) -> f64 {
        w * self.sample(self.texcoord(u, w))
    }

    /// The largest `|lookup − F|/F` (against [`f_exact`]) over a `samples × samples` grid,
    /// uniform in the table's coordinates: `s = sqrt(u/u_max)` over `u ∈ u_range` and `w` over
    /// `(0, π/2)`, at the centres `(k + 0.5)/samples` of the grid cells (so off the nodes).
    pub fn max_relative_error(&self, u_range: [f64; 2], samples: u32) -> f64 {
        self.max_relative_error_with(u_range, samples, |f| f)
    }

    /// [`Self::sample`] with the interpolation weights passed through `weight` (the tests model
    /// hardware filtering's 8-bit weights with it).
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
mod tests {
    use super::*;
    use crate::physics::quadrature::{WGK, XGK};

    const GAMMAS: [f64; 9] =
        [1e-4, 0.01, 0.3, 1.0, FRAC_PI_2, 2.0, 3.0, std::f64::consts::PI - 0.01, std::f64::consts::PI - 1e-4];
    const DSVS: [f64; 3] = [0.5, 3.0, 15.0];
    const SIGMAS: [f64; 4] = [0.001, 0.05, 0.3, 1.0];
    const SEGMENTS: [(f64, f64); 4] = [(0.0, 0.5), (0.0, 10.0), (2.0, 7.0), (5.0, 30.0)];

    fn geometry(gamma: f64, dsv: f64) -> RayGeometry {
        RayGeometry { dsv, cos_gamma: gamma.cos(), sin_gamma: gamma.sin() }
    }

    /// Every (γ, Dsv, σt, segment) of the brief's grid.
    fn grid() -> impl Iterator<Item = (f64, f64, f64, (f64, f64))> {
        GAMMAS.into_iter().flat_map(|g| {
            DSVS.into_iter()
                .flat_map(move |d| SIGMAS.into_iter().flat_map(move |s| SEGMENTS.map(move |seg| (g, d, s, seg))))
        })
    }

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    /// Composite Simpson with `n` (even) steps.
    fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
        let h = (b - a) / n as f64;
        let inner: f64 = (1..n).map(|k| f(a + k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 }).sum();
        (f(a) + f(b) + inner) * h / 3.0
    }

    #[test]
    fn f_exact_matches_brute_force_simpson() {
        for (u, w) in [(0.5, 1.0), (3.0, FRAC_PI_2), (10.0, 0.3), (0.05, 1.5), (0.05, FRAC_PI_2), (1.0, 0.01)] {
            let brute = simpson(|xi| (-u * xi.tan()).exp(), 0.0, w, 1_000_000);
            // 10^6 Simpson steps on this smooth integrand (its sharpest feature, the drop to 0
            // within ~u of π/2, is ≥ 3e4 steps wide) are accurate to ~1e-13 (truncation and
            // summation); f_exact targets 1e-12; 1e-9 leaves three orders of margin.
            assert!(rel(f_exact(u, w), brute) < 1e-9, "F({u}, {w}) = {} vs Simpson {brute}", f_exact(u, w));
        }
        // Exact special values: F(0, w) = w, F(u, 0) = 0 (no quadrature involved).
        assert_eq!(f_exact(0.0, 1.234), 1.234);
        assert_eq!(f_exact(0.0, FRAC_PI_2), FRAC_PI_2);
        assert_eq!(f_exact(2.0, 0.0), 0.0);
        // F(u, π/2) = ∫₀^∞ e^{−u·s}/(1+s²) ds → 1/u for large u (next term −2/u³): at u = 1000
        // the correction is 2e-6 relative, so 1e-5.
        assert!(rel(f_exact(1000.0, FRAC_PI_2), 1e-3) < 1e-5);
    }

    #[test]
    fn derivation_identities_hold() {
        for (gamma, dsv) in [(0.3, 3.0), (2.0, 15.0), (FRAC_PI_2, 0.5), (3.0, 3.0)] {
            let g = geometry(gamma, dsv);
            // ξ(0) = γ/2: the paper's lower limit F(A1, γ/2). Pure rounding: 1e-14.
            assert!((g.xi(0.0) - 0.5 * gamma).abs() < 1e-14, "ξ(0) = {} vs γ/2 = {}", g.xi(0.0), 0.5 * gamma);
            for x in [0.0, 0.7, 4.0, 29.0] {
                let xi = g.xi(x);
                let lhs = g.distance_to_light(x) + x;
                let rhs = dsv * g.cos_gamma + dsv * g.sin_gamma * xi.tan();
                // d + x = Dsv·cosγ + Dsv·sinγ·tanξ is an identity; the terms are ≤ ~60 and tanξ is
                // at most ~300 here, so rounding stays below 1e-12 relative.
                assert!(rel(rhs, lhs) < 1e-12, "γ={gamma} Dsv={dsv} x={x}: {lhs} vs {rhs}");
            }
        }
    }

    #[test]
    fn ray_geometry_matches_vectors() {
        let eye = DVec3::new(1.0, -2.0, 0.5);
        let light = DVec3::new(4.0, 3.0, -1.0);
        for dir in [DVec3::new(1.0, 2.0, 0.3), DVec3::new(-1.0, 0.1, 0.2), light - eye, eye - light] {
            let dir = dir.normalize();
            let g = RayGeometry::new(eye, dir, light);
            for x in [0.0, 1.0, 5.0, 20.0] {
                let d = (eye + x * dir - light).length();
                // Two roundings of the same distance; 1e-12 absolute on distances ≤ ~30.
                assert!((g.distance_to_light(x) - d).abs() < 1e-12, "{dir:?} x={x}");
            }
            // cos² + sin² = 1 to rounding.
            assert!((g.cos_gamma.powi(2) + g.sin_gamma.powi(2) - 1.0).abs() < 1e-14);
        }
        // A ray aimed exactly at the light has sinγ = 0 exactly (not sqrt(1 − cos²) noise).
        let at = RayGeometry::new(DVec3::ZERO, DVec3::X, DVec3::new(3.0, 0.0, 0.0));
        assert_eq!((at.dsv, at.cos_gamma, at.sin_gamma), (3.0, 1.0, 0.0));
    }

    /// Condition estimate of the closed form: `(F0 + F1)/ΔF + (π/2)/Δξ`, `ΔF` the exact
    /// difference (from the reference `K`, not from the cancelling subtraction).
    fn closed_form_condition(g: &RayGeometry, sigma_t: f64, x0: f64, x1: f64, k_ref: f64) -> f64 {
        let (h, u) = (g.height(), sigma_t * g.height());
        let delta_f = k_ref * h / 2.0 * (sigma_t * g.closest()).exp();
        let (xi0, xi1) = (g.xi(x0), g.xi(x1));
        (f_exact(u, xi0) + f_exact(u, xi1)) / delta_f + FRAC_PI_2 / (xi1 - xi0)
    }

    #[test]
    fn closed_form_matches_quadrature_where_well_conditioned() {
        let (mut passed, mut failed) = (0, Vec::new());
        let mut well_conditioned = 0;
        for (gamma, dsv, sigma_t, (x0, x1)) in grid() {
            let g = geometry(gamma, dsv);
            let k_ref = segment_quadrature(&g, sigma_t, x0, x1);
            let k = segment_analytic(&g, sigma_t, x0, x1);
            let err = rel(k, k_ref);
            let kappa = closed_form_condition(&g, sigma_t, x0, x1, k_ref);
            // F is accurate to ≤ 1e-12 relative and ξ to ~1e-16, so the closed form's relative
            // error is ≤ ~1e-12·κ: where κ ≤ 1e5 it must be within 1e-6 (10× margin).
            if kappa <= 1e5 {
                well_conditioned += 1;
                assert!(err <= 1e-6, "γ={gamma} Dsv={dsv} σt={sigma_t} [{x0},{x1}]: err {err:.2e}, κ {kappa:.1e}");
            }
            if err <= 1e-6 {
                passed += 1;
            } else {
                failed.push((gamma, dsv, sigma_t, x0, x1, err, kappa));
            }
        }
        eprintln!("closed form within 1e-6: {passed} cases; {well_conditioned} with κ ≤ 1e5; failures:");
        for (gamma, dsv, sigma_t, x0, x1, err, kappa) in &failed {
            eprintln!(
                "  γ={gamma:.4} Dsv={dsv} σt={sigma_t} [{x0},{x1}]  Tsv(1−cosγ)={:.2}  err={err:.2e}  κ={kappa:.1e}",
                sigma_t * dsv * (1.0 - gamma.cos())
            );
        }
        // Every failure is a predicted one (κ > 1e5), and every one of them lies in the two
        // documented regimes: light behind with large Tsv, or sinγ → 0.
        for &(gamma, dsv, sigma_t, .., kappa) in &failed {
            assert!(kappa > 1e5);
            let behind_thick = gamma.cos() < 0.0 && sigma_t * dsv * (1.0 - gamma.cos()) > 3.0;
            assert!(behind_thick || gamma.sin() < 0.02, "unexpected failure at γ={gamma} Dsv={dsv} σt={sigma_t}");
        }
        // The record is honest only if the ill-conditioned corner really fails.
        assert!(failed.iter().any(|f| f.0 == 3.0 && f.1 == 15.0 && f.2 == 1.0));
    }

    #[test]
    fn stable_form_matches_quadrature_everywhere() {
        let mut worst = (0.0, (0.0, 0.0, 0.0, 0.0));
        for (gamma, dsv, sigma_t, (x0, x1)) in grid() {
            let g = geometry(gamma, dsv);
            let k_ref = segment_quadrature(&g, sigma_t, x0, x1);
            let k = segment_stable(&g, sigma_t, x0, x1);
            assert!(k_ref.is_finite() && k_ref > 0.0);
            let err = rel(k, k_ref);
            if err > worst.0 {
                worst = (err, (gamma, dsv, sigma_t, x0));
            }
            // Two independent quadratures (in x with peak splitting, and in the rescaled ξ) to
            // 1e-12 each of a positive integrand: they must agree to 1e-6 with a wide margin.
            assert!(err <= 1e-6, "γ={gamma} Dsv={dsv} σt={sigma_t} [{x0},{x1}]: {k} vs {k_ref} ({err:.2e})");
        }
        eprintln!("stable vs quadrature: worst relative difference {:.2e} at {:?}", worst.0, worst.1);
    }

    #[test]
    fn stable_form_handles_rays_through_the_light_line() {
        let sigma_t = 0.3;
        // Light ahead, on the ray's line, segment before it: d = Dsv − x, d + x = Dsv, so
        // K = e^{−σt·Dsv}·(1/(Dsv − x1) − 1/(Dsv − x0)) exactly.
        let ahead = RayGeometry { dsv: 15.0, cos_gamma: 1.0, sin_gamma: 0.0 };
        let exact = (-sigma_t * 15.0f64).exp() * (1.0 / 5.0 - 1.0 / 15.0);
        // Only rounding and a 1e-12 quadrature of a constant: 1e-12.
        assert!(rel(segment_stable(&ahead, sigma_t, 0.0, 10.0), exact) < 1e-12);
        // Through the light: infinite, from both evaluations.
        assert_eq!(segment_stable(&ahead, sigma_t, 10.0, 20.0), f64::INFINITY);
        assert_eq!(segment_quadrature(&ahead, sigma_t, 10.0, 20.0), f64::INFINITY);
        assert_eq!(segment_stable(&ahead, sigma_t, 15.0, 20.0), f64::INFINITY);
        // Past the light and light behind: finite, and equal to the x-space reference (1e-9:
        // both are 1e-12 quadratures).
        let behind = RayGeometry { dsv: 15.0, cos_gamma: -1.0, sin_gamma: 0.0 };
        for (g, x0, x1) in [(ahead, 16.0, 30.0), (behind, 0.0, 10.0), (behind, 5.0, 30.0)] {
            let (s, q) = (segment_stable(&g, sigma_t, x0, x1), segment_quadrature(&g, sigma_t, x0, x1));
            assert!(rel(s, q) < 1e-9, "{g:?} [{x0},{x1}]: {s} vs {q}");
        }
        // Continuity in sinγ: sinγ = 1e-9 differs from sinγ = 0 by O(h²/t²) ~ 1e-16 (segment
        // clear of the light) or is ~π/h (segment through it).
        for (g0, x0, x1) in [(ahead, 0.0, 10.0), (ahead, 16.0, 30.0), (behind, 5.0, 30.0)] {
            let g = RayGeometry { sin_gamma: 1e-9, ..g0 };
            assert!(rel(segment_stable(&g, sigma_t, x0, x1), segment_stable(&g0, sigma_t, x0, x1)) < 1e-9);
        }
        // Through the light at h = 15e-9: K ≈ e^{−σt·Dsv}·π/h (the 1/d² peak's area). The
        // neglected terms are O(h) and O(1/(h·t)) relative, ~1e-8 here, hence 1e-6.
        let near = RayGeometry { sin_gamma: 1e-9, ..ahead };
        let peak = (-sigma_t * 15.0f64).exp() * std::f64::consts::PI / near.height();
        assert!(rel(segment_stable(&near, sigma_t, 10.0, 20.0), peak) < 1e-6);
    }

    /// The paper's closed form evaluated in `f32` arithmetic from `f32`-rounded inputs, with `F`
    /// rounded to `f32` from `f_exact` (what a perfect `f32` table would return).
    fn closed_form_f32(g: &RayGeometry, sigma_t: f64, x0: f64, x1: f64) -> f64 {
        let (dsv, cos, sin, st) = (g.dsv as f32, g.cos_gamma as f32, g.sin_gamma as f32, sigma_t as f32);
        let (h, c) = (dsv * sin, dsv * cos);
        let u = st * h;
        let xi = |x: f64| std::f32::consts::FRAC_PI_4 + 0.5 * ((x as f32 - c) / h).atan();
        let f = |w: f32| f_exact(f64::from(u), f64::from(w)) as f32;
        f64::from(2.0 * (-st * c).exp() / h * (f(xi(x1)) - f(xi(x0))))
    }

    /// The stable form in `f32` arithmetic from `f32`-rounded inputs, with a fixed rule (16
    /// panels of the 15-point Kronrod rule per side) instead of adaptivity: what a shader could do.
    fn stable_f32(g: &RayGeometry, sigma_t: f64, x0: f64, x1: f64) -> f64 {
        let (dsv, cos, sin, st) = (g.dsv as f32, g.cos_gamma as f32, g.sin_gamma as f32, sigma_t as f32);
        let (h, c) = (dsv * sin, dsv * cos);
        let (t0, t1) = (x0 as f32 - c, x1 as f32 - c);
        let angle = |s: f32| h.atan2(s) / h;
        let rule = |f: &dyn Fn(f32) -> f32, a: f32, b: f32| {
            let panels = 16;
            let step = (b - a) / panels as f32;
            (0..panels)
                .map(|k| {
                    let mid = a + (k as f32 + 0.5) * step;
                    let pts = XGK.iter().zip(&WGK).map(|(&x, &w)| {
                        let dx = 0.5 * step * x as f32;
                        let pair = if x == 0.0 { f(mid) } else { f(mid - dx) + f(mid + dx) };
                        w as f32 * pair
                    });
                    0.5 * step * pts.sum::<f32>()
                })
                .sum::<f32>()
        };
        let mut k = 0.0;
        if t0 < 0.0 {
            k += rule(&|p| (-st * (c + h * (0.5 * h * p).tan())).exp(), angle(-t0), angle(-t1.min(0.0)));
        }
        if t1 > 0.0 {
            let z_cot_z = |z: f32| z / z.tan();
            k += rule(&|q| (-st * (c + 2.0 / q * z_cot_z(0.5 * h * q))).exp(), angle(t1), angle(t0.max(0.0)));
        }
        f64::from(k)
    }

    #[test]
    fn f32_closed_form_is_garbage_where_stable_form_is_fine() {
        // Each segment's error is judged against its pixel's total in-scattering: the pixel's
        // ray is [0, 30], which contains every segment of the grid.
        let ds = 30.0;
        let mut worst = (0.0f64, 0.0f64, 0.0f64);
        for (gamma, dsv, sigma_t, (x0, x1)) in grid() {
            let g = geometry(gamma, dsv);
            if g.sin_gamma < 0.02 {
                // stable_f32's 16 uniform panels do not resolve the 1/d² peak of width h ≪ 1
                // (the f64 form splits geometrically); sinγ → 0 is covered in f64 above.
                continue;
            }
            let total = segment_quadrature(&g, sigma_t, 0.0, ds);
            let k_ref = segment_quadrature(&g, sigma_t, x0, x1);
            let naive = (closed_form_f32(&g, sigma_t, x0, x1) - k_ref).abs() / total;
            let stable = (segment_stable(&g, sigma_t, x0, x1) - k_ref).abs() / total;
            let stable32 = (stable_f32(&g, sigma_t, x0, x1) - k_ref).abs() / total;
            worst = (worst.0.max(naive), worst.1.max(stable), worst.2.max(stable32));
            if naive > 1e-3 {
                eprintln!(
                    "f32 closed form off by {naive:.1e} of the pixel at γ={gamma:.4} Dsv={dsv} σt={sigma_t} \
                     [{x0},{x1}] (Tsv(1−cosγ) = {:.2}); f32 stable form {stable32:.1e}",
                    sigma_t * dsv * (1.0 - gamma.cos())
                );
            }
            // A segment is part of its pixel, so the segment's own 1e-6 bound bounds this.
            assert!(stable <= 1e-6);
            // f32 rounds the exponent σt(d+x) (≤ ~15 where the light is, 15·6e-8 ≈ 1e-6) and the
            // inputs; the fixed 16×K15 rule is exact far below that. Measured ≤ 1.4e-6; 1e-5.
            assert!(stable32 <= 1e-5, "f32 stable form off by {stable32:.1e} of the pixel");
        }
        eprintln!(
            "worst of the pixel: f32 closed form {:.1e}, f64 stable {:.1e}, f32 stable {:.1e}",
            worst.0, worst.1, worst.2
        );
        // The corner itself, whole pixels: thick medium (Tsv = 15), light to the side or behind.
        // The f32 F values at both ends round to (nearly) the same number while the exact
        // difference is ~e^{−Tsv(1−cosγ)} smaller than F, so the f32 closed form loses (or
        // invents) a large part of the pixel's light. "Garbage": off by more than 10% of the
        // pixel (measured 22% … 100%).
        for gamma in [FRAC_PI_2, 2.0, 3.0, std::f64::consts::PI - 0.01] {
            let g = geometry(gamma, 15.0);
            let total = segment_quadrature(&g, 1.0, 0.0, ds);
            let naive = closed_form_f32(&g, 1.0, 0.0, ds);
            let stable32 = stable_f32(&g, 1.0, 0.0, ds);
            eprintln!(
                "γ={gamma:.4} whole pixel: exact {total:.3e}, f32 closed form {naive:.3e}, f32 stable {stable32:.3e}"
            );
            assert!(rel(naive, total) > 0.1, "f32 closed form at γ={gamma}: {naive} vs {total}");
            // The same bound as above: 1e-5 of the pixel.
            assert!(rel(stable32, total) <= 1e-5);
            assert!(rel(segment_stable(&g, 1.0, 0.0, ds), total) <= 1e-6);
        }
    }

    #[test]
    fn table_error_is_below_1e_minus_3() {
        let table = FTable::build(FTable::DEFAULT_NU, FTable::DEFAULT_NW, FTable::DEFAULT_U_MAX);
        assert_eq!(table.data.len(), 256 * 256);
        // Dense grid (600² points uniform in the table coordinates, ~2.3 per cell and axis, off
        // the nodes). Measured 4.4e-4 (at u → 0, w → π/2): the required 1e-3 holds with 2× margin.
        let dense = table.max_relative_error([0.0, 10.0], 600);
        // The bilinear error peaks mid-cell: check every cell centre of the table too (4.8e-4).
        let mut mid_cells = 0.0f64;
        for i in 0..table.nu - 1 {
            let s = (f64::from(i) + 0.5) / f64::from(table.nu - 1);
            let u = table.u_max * s * s;
            for j in 0..table.nw - 1 {
                let w = 0.5 * (table.node_w(j) + table.node_w(j + 1));
                mid_cells = mid_cells.max(rel(table.lookup(u, w), f_exact(u, w)));
            }
        }
        // Hardware filtering uses 8-bit fractional weights; the error budget must survive that
        // (4.4e-4: rounding a weight by ≤ 1/512 moves G by ≤ 1/512 of a cell's change, ≤ ~1e-4).
        let quantised = table.max_relative_error_with([0.0, 10.0], 300, |f| (f * 256.0).round() / 256.0);
        eprintln!(
            "FTable 256×256, u_max 10: dense {dense:.2e}, cell centres {mid_cells:.2e}, 8-bit weights {quantised:.2e}"
        );
        assert!(dense <= 1e-3 && mid_cells <= 1e-3 && quantised <= 1e-3);
        // Over the brief's range w ∈ [0.01, π/2 − 0.01] only, as a sanity bound on the corner.
        let inner_w = (0..400).flat_map(|a| (0..400).map(move |b| (a, b))).map(|(a, b)| {
            let s = (f64::from(a) + 0.5) / 400.0;
            let (u, w) = (10.0 * s * s, 0.01 + (FRAC_PI_2 - 0.02) * (f64::from(b) + 0.5) / 400.0);
            rel(table.lookup(u, w), f_exact(u, w))
        });
        // Measured 1.4e-4 in development; 1e-3 is the requirement.
        assert!(inner_w.fold(0.0, f64::max) <= 1e-3);
    }

    #[test]
    fn table_is_exact_at_texel_centres_and_samples_like_a_gpu() {
        let table = FTable::build(64, 48, 10.0);
        for i in (0..64).step_by(7).chain([63]) {
            for j in (0..48).step_by(5).chain([47]) {
                let (u, w) = (table.node_u(i), table.node_w(j));
                let tex = table.texcoord(u, w);
                // Texel centres at (i + 0.5)/n; the mapping must land on them (rounding only).
                assert!((tex[0] - (f64::from(i) + 0.5) / 64.0).abs() < 1e-12);
                assert!((tex[1] - (f64::from(j) + 0.5) / 48.0).abs() < 1e-12);
                // At a centre the sampler returns the texel: only the f32 rounding of G (6e-8
                // relative) and the 1e-12 of the tex coordinate remain, so 1e-6 (absolute at w = 0).
                let exact = f_exact(u, w);
                assert!((table.lookup(u, w) - exact).abs() <= 1e-6 * exact.max(1e-300), "({i},{j})");
            }
        }
        // Clamp-to-edge: outside the texture the edge texels are returned.
        let t = &table;
        assert_eq!(t.sample([-0.3, 0.0]), f64::from(t.data[0]));
        assert_eq!(t.sample([1.7, 2.0]), f64::from(t.data[t.data.len() - 1]));
        // Half-way between two texel centres: their mean (exact in f64 from f32 values).
        let between = t.sample([2.0 / 64.0, 0.5 / 48.0]);
        assert_eq!(between, 0.5 * (f64::from(t.data[1]) + f64::from(t.data[2])));
    }
}
