//! In-scattering of parallel light (a directional light, the sun) in a fog box, in closed form.
//!
//! For a lit segment `[x0, x1]` of the eye ray `p(x) = e + x·v` inside an axis-aligned fog box,
//! the light reaching `p(x)` has crossed the box from where the line from `p(x)` towards the sun
//! (`−ω`, `ω` the direction of travel) leaves it: `ℓ(x) = min_k (b_k − p_k(x)) / (−ω_k)` over
//! the axes with `ω_k ≠ 0`, `b_k` the face the line meets on axis `k` (`max` where `−ω_k > 0`,
//! `min` otherwise). Each term is linear in `x`: `α_k + β_k·x` with `α_k = (b_k − e_k)/(−ω_k)`,
//! `β_k = v_k/ω_k`. So `ℓ` is piecewise linear (concave) with at most three breaks, where two of
//! the lines cross. The eye's path in the box is `x − entry`, the Henyey–Greenstein (or
//! isotropic) phase `ρ(ω·(−v))` is the same at every point of the ray, and on a piece where line
//! `k` is least, with `A = α_k − entry`, `B = β_k + 1`,
//!
//! ```text
//! ∫ e^{−σt(A + B·x)} dx over [a, b] = e^{−σt(A + B·a)} · (b − a) · φ(σt·B·(b − a)),
//! φ(z) = (1 − e^{−z}) / z  (φ(0) = 1),
//! ```
//!
//! evaluated from the end with the larger integrand (`z ≥ 0`: `a`; otherwise `b` with `φ(−z)`),
//! so nothing overflows. The GPU's `sunlight_segment` (`common.wgsl`) is the same formula in
//! `f32`; [`segment`] is the `f64` one, proved against adaptive quadrature below.

use glam::DVec3;

use crate::scene::FogBox;

/// `φ(z) = (1 − e^{−z})/z` for `z ≥ 0`, by its series near 0.
#[cfg(test)]
fn phi(z: f64) -> f64 {
    if z < 1e-5 {
        1.0 - 0.5 * z + z * z / 6.0
    } else {
        -(-z).exp_m1() / z
    }
}

/// `∫_a^b e^{−σt(A + B·x)} dx`.
#[cfg(test)]
fn exp_piece(sigma_t: f64, big_a: f64, big_b: f64, a: f64, b: f64) -> f64 {
    let len = b - a;
    let z = sigma_t * big_b * len;
    if z >= 0.0 {
        (-sigma_t * (big_a + big_b * a)).exp() * len * phi(z)
    } else {
        (-sigma_t * (big_a + big_b * b)).exp() * len * phi(-z)
    }
}

/// The lines `ℓ_k(x) = α_k + β_k·x` whose least is the light's path in the box (module docs).
#[cfg(test)]
fn lines(fog: &FogBox, travel: DVec3, eye: DVec3, dir: DVec3) -> Vec<(f64, f64)> {
    let (lo, hi) = (fog.min.as_dvec3(), fog.max.as_dvec3());
    let l = -travel;
    (0..3)
        .filter(|&k| l[k] != 0.0)
        .map(|k| {
            let face = if l[k] > 0.0 { hi[k] } else { lo[k] };
            ((face - eye[k]) / l[k], -dir[k] / l[k])
        })
        .collect()
}

/// Where two of the `lines` cross inside `(x0, x1)`: the possible breaks of `ℓ`.
#[cfg(test)]
fn crossings(lines: &[(f64, f64)], x0: f64, x1: f64) -> Vec<f64> {
    let mut out = Vec::new();
    for i in 0..lines.len() {
        for j in i + 1..lines.len() {
            let (ai, bi) = lines[i];
            let (aj, bj) = lines[j];
            if bi != bj {
                let x = (aj - ai) / (bi - bj);
                if x > x0 && x < x1 {
                    out.push(x);
                }
            }
        }
    }
    out
}

/// The light's path inside the box to `p` (inside it): the distance from `p` towards the sun to
/// where it leaves the box.
pub fn light_path(fog: &FogBox, travel: DVec3, p: DVec3) -> f64 {
    fog.overlap(p, -travel, 0.0, f64::INFINITY)
}

/// An eye ray `eye + x·dir` (unit `dir`) that entered the fog box at `entry`.
#[derive(Clone, Copy, Debug)]
#[cfg(test)]
pub struct EyeRay {
    /// Origin.
    pub eye: DVec3,
    /// Unit direction.
    pub dir: DVec3,
    /// Ray parameter where it entered the box (0 if it starts inside).
    pub entry: f64,
}

/// `∫_{x0}^{x1} e^{−σt(ℓ(x) + x − entry)} dx` along `ray`, `[x0, x1]` inside the fog box `fog`,
/// for parallel light travelling along `travel` (unit): the closed form of the module docs.
/// Multiply by `σs·E·ρ` for the in-scattered radiance.
#[cfg(test)]
pub fn segment(fog: &FogBox, travel: DVec3, ray: &EyeRay, x0: f64, x1: f64, sigma_t: f64) -> f64 {
    let EyeRay { eye, dir, entry } = *ray;
    if x1 <= x0 {
        return 0.0;
    }
    let lines = lines(fog, travel, eye, dir);
    let mut cuts = vec![x0, x1];
    cuts.extend(crossings(&lines, x0, x1));
    cuts.sort_by(f64::total_cmp);
    cuts.windows(2)
        .map(|w| {
            let mid = 0.5 * (w[0] + w[1]);
            let (a, b) = lines.iter().copied().min_by(|p, q| (p.0 + p.1 * mid).total_cmp(&(q.0 + q.1 * mid))).unwrap();
            exp_piece(sigma_t, a - entry, b + 1.0, w[0], w[1])
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::physics::quadrature::integrate;

    #[test]
    fn closed_form_matches_quadrature() {
        let fog = FogBox { min: Vec3::new(-3.0, 0.0, -2.0), max: Vec3::new(4.0, 5.0, 3.0) };
        let travels = [
            DVec3::new(0.6, -0.5, -0.3),
            DVec3::new(-0.2, -1.0, 0.1),
            DVec3::new(0.0, -1.0, 0.0),
            DVec3::new(1.0, -0.05, 0.0),
            DVec3::new(-0.7, -0.2, 0.7),
        ];
        let eyes = [DVec3::new(0.5, 1.5, 8.0), DVec3::new(0.2, 2.0, 0.5), DVec3::new(-6.0, 4.0, -1.0)];
        let targets = [DVec3::new(0.0, 1.0, 0.0), DVec3::new(3.0, 4.5, -1.5), DVec3::new(-2.5, 0.2, 2.5)];
        let mut tested = 0;
        let mut broken = 0;
        for travel in travels.map(|t| t.normalize()) {
            for eye in eyes {
                for target in targets {
                    let dir = (target - eye).normalize();
                    let (t0, t1) = fog.span(eye, dir);
                    let entry = t0.max(0.0);
                    if t1 <= entry {
                        continue;
                    }
                    for sigma_t in [1e-4, 0.05, 0.3, 2.0] {
                        // The whole stretch and an inner segment.
                        for (x0, x1) in [(entry, t1), (entry + 0.3 * (t1 - entry), entry + 0.8 * (t1 - entry))] {
                            let got = segment(&fog, travel, &EyeRay { eye, dir, entry }, x0, x1, sigma_t);
                            // Quadrature in x of the integrand as defined (path by the slab test,
                            // not the lines), split where the path's face changes is not known to
                            // it: adaptive bisection finds the kinks.
                            let f = |x: f64| {
                                let p = eye + x * dir;
                                (-sigma_t * (light_path(&fog, travel, p) + x - entry)).exp()
                            };
                            let want = integrate(f, &[x0, x1], 1e-12);
                            let rel = (got - want).abs() / want;
                            // 1e-10: the closed form is exact; quadrature and rounding only.
                            assert!(rel < 1e-10, "travel {travel} eye {eye} → {target} σt {sigma_t}: {got} vs {want}");
                            tested += 1;
                            // Segments where ℓ really changes faces (the least line changes).
                            let lines = lines(&fog, travel, eye, dir);
                            let least = |x: f64| {
                                (0..lines.len()).min_by(|&i, &j| {
                                    (lines[i].0 + lines[i].1 * x).total_cmp(&(lines[j].0 + lines[j].1 * x))
                                })
                            };
                            broken += usize::from(least(x0 + 1e-9 * (x1 - x0)) != least(x1 - 1e-9 * (x1 - x0)));
                        }
                    }
                }
            }
        }
        assert!(tested > 100 && broken > 20, "{tested} {broken}");
    }

    #[test]
    fn the_path_has_real_breaks() {
        // A ray across the box under a low sun: ℓ(x) changes faces along the ray, so a single
        // line would be wrong; the closed form must still match (done above), and a one-piece
        // formula must not.
        let fog = FogBox { min: Vec3::new(-3.0, 0.0, -2.0), max: Vec3::new(4.0, 5.0, 3.0) };
        let travel = DVec3::new(0.9, -0.3, -0.3).normalize();
        let eye = DVec3::new(3.5, 4.9, 0.0);
        let dir = (DVec3::new(-2.5, 0.3, 0.0) - eye).normalize();
        let (t0, t1) = fog.span(eye, dir);
        let entry = t0.max(0.0);
        let all = segment(&fog, travel, &EyeRay { eye, dir, entry }, entry, t1, 0.4);
        let lines = lines(&fog, travel, eye, dir);
        let k = (0..lines.len())
            .min_by(|&i, &j| (lines[i].0 + lines[i].1 * entry).total_cmp(&(lines[j].0 + lines[j].1 * entry)))
            .unwrap();
        let one = exp_piece(0.4, lines[k].0 - entry, lines[k].1 + 1.0, entry, t1);
        assert!((one - all).abs() > 0.05 * all, "{one} vs {all}");
    }
}
