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
