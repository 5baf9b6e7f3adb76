//! `Lsctr` along a ray (Eq. 1 of the thesis): the lit intervals of `V·cone`, found by sampling
//! and bisection, integrated by globally adaptive Gauss–Kronrod quadrature after the
//! substitution `x = t* ∓ h·cot β` (the module docs of [`super`], "How `Lsctr` is
//! integrated").

use glam::DVec3;

use super::{ReferenceOptions, ReferenceWorld};
use crate::physics::quadrature::integrate_segments;

/// Relative tolerance of the `Lsctr` quadrature.
const REL_TOL: f64 = 1e-9;
/// `V·cone` transitions are located to this fraction of `ds`.
const TRANSITION_TOLERANCE: f64 = 1e-10;
/// Cap on adaptive subdivisions per ray (never reached by smooth integrands; a guard).
const MAX_SEGMENTS: usize = 4000;
/// Optical depth (`σt·x`, least positive `σt`) out to which an unbounded sky ray's visibility is
/// sampled; past it the ray is taken as lit, to infinity: what it could miss is below
/// `e^{−18.4} = 1e-8` of the light reaching that far.
const SKY_OPTICAL_DEPTH: f64 = 18.4;

/// Which substitution an integration segment uses (see the module docs).
#[derive(Clone, Copy, Debug)]
enum Var {
    /// `x = t* − h·cot β`, `x ≤ t*`.
    Before,
    /// `x = t* + h·cot α`, `x ≥ t*`.
    After,
    /// Plain `x` (the ray passes exactly through the light).
    Plain,
}

impl ReferenceWorld {
    /// `Lsctr` along the ray from `origin` along `dir` (normalised here) over `[0, t_end]`
    /// (its part inside the fog box, if any; `t_end` may be infinite: a ray into the sky).
    pub fn in_scattering(&self, origin: DVec3, dir: DVec3, t_end: f64, options: &ReferenceOptions) -> [f64; 3] {
        if !self.volumetric {
            return [0.0; 3];
        }
        let dir = dir.normalize();
        let (a, b) = self.medium_stretch(origin, dir, t_end);
        if a.is_nan() || b.is_nan() || b <= a {
            return [0.0; 3];
        }
        let lit = if b.is_finite() {
            self.lit_intervals_in(origin, dir, a, b, options.visibility_samples)
        } else {
            // An unbounded sky ray: visibility sampled out to SKY_OPTICAL_DEPTH, lit past it.
            let least = self.sigma_t.iter().copied().filter(|s| *s > 0.0).fold(f64::INFINITY, f64::min);
            if !least.is_finite() {
                return [0.0; 3];
            }
            let reach = a + SKY_OPTICAL_DEPTH / least;
            let mut lit = self.lit_intervals_in(origin, dir, a, reach, options.visibility_samples);
            match lit.last_mut() {
                Some(last) if last.1 >= reach => last.1 = f64::INFINITY,
                _ => lit.push((reach, f64::INFINITY)),
            }
            lit
        };
        self.integrate_from(origin, dir, &lit, a)
    }

    /// The lit sub-intervals (`V·cone = 1`) of `[0, t_end]` along the ray from `origin` along
    /// `dir` (normalised here), found with `samples` evenly spaced samples and bisection (see
    /// the module docs). Sorted and disjoint.
    pub fn lit_intervals(&self, origin: DVec3, dir: DVec3, t_end: f64, samples: u32) -> Vec<(f64, f64)> {
        self.lit_intervals_in(origin, dir, 0.0, t_end, samples)
    }

    /// [`Self::lit_intervals`] over `[t_start, t_end]`.
    pub fn lit_intervals_in(
        &self,
        origin: DVec3,
        dir: DVec3,
        t_start: f64,
        t_end: f64,
        samples: u32,
    ) -> Vec<(f64, f64)> {
        if t_end.is_nan() || t_start.is_nan() || t_end <= t_start || !t_end.is_finite() {
            return Vec::new();
        }
        let dir = dir.normalize();
        let n = samples.max(2) as usize;
        let len = t_end - t_start;
        let mut xs: Vec<f64> = (0..n).map(|i| t_start + len * i as f64 / (n - 1) as f64).collect();
        xs.extend(self.cone_hints(origin, dir, t_end).into_iter().filter(|x| *x > t_start));
        xs.sort_by(f64::total_cmp);
        xs.dedup();
        let f = |x: f64| self.lit(origin + x * dir);
        let vals: Vec<bool> = xs.iter().map(|&x| f(x)).collect();
        let tol = TRANSITION_TOLERANCE * t_end.max(len);
        let mut out = Vec::new();
        let mut open = vals[0].then_some(xs[0]);
        for i in 0..xs.len() - 1 {
            if vals[i] == vals[i + 1] {
                continue;
            }
            let (mut a, mut b) = (xs[i], xs[i + 1]);
            while b - a > tol {
                let m = 0.5 * (a + b);
                if m <= a || m >= b {
                    break;
                }
                if f(m) == vals[i] {
                    a = m;
                } else {
                    b = m;
                }
            }
            let t = 0.5 * (a + b);
            match open.take() {
                Some(start) => {
                    if t > start {
                        out.push((start, t));
                    }
                }
                None => open = Some(t),
            }
        }
        if let Some(start) = open {
            if t_end > start {
                out.push((start, t_end));
            }
        }
        out
    }

    /// Extra `V·cone` sample points for a spot light: the ray's crossings of the cone surface
    /// in `(0, t_end)` and the midpoints between consecutive crossings (and the ends).
    fn cone_hints(&self, origin: DVec3, dir: DVec3, t_end: f64) -> Vec<f64> {
        let Some(s) = &self.spot else { return Vec::new() };
        // (w + x·d)·a)² − cos²·|w + x·d|² = A x² + B x + C, w = origin − light, |d| = 1.
        let w = origin - self.light;
        let c2 = s.cos_cutoff * s.cos_cutoff;
        let (da, wa) = (dir.dot(s.axis), w.dot(s.axis));
        let a = da * da - c2;
        let b = 2.0 * (da * wa - c2 * dir.dot(w));
        let c = wa * wa - c2 * w.length_squared();
        let mut roots = Vec::new();
        if a != 0.0 {
            let disc = b * b - 4.0 * a * c;
            if disc >= 0.0 {
                let q = -0.5 * (b + b.signum() * disc.sqrt());
                roots.push(q / a);
                if q != 0.0 {
                    roots.push(c / q);
                }
            }
        } else if b != 0.0 {
            roots.push(-c / b);
        }
        let mut pts: Vec<f64> = roots.into_iter().filter(|r| r.is_finite() && *r > 0.0 && *r < t_end).collect();
        if pts.is_empty() {
            return pts;
        }
        pts.sort_by(f64::total_cmp);
        let mut all = vec![0.0];
        all.extend_from_slice(&pts);
        all.push(t_end);
        pts.extend(all.windows(2).map(|w| 0.5 * (w[0] + w[1])));
        pts
    }

    /// `∫ σs·ρ·I0/d²·e^{−σt·(d+x)} dx` over the given intervals of the ray from `origin` along
    /// `dir` (normalised here), with `V·cone` taken as 1 on them: the unshadowed in-scattering
    /// over those intervals, outside the light's ball ([`LIGHT_RADIUS`](super::LIGHT_RADIUS)).
    pub fn integrate_in_scattering(&self, origin: DVec3, dir: DVec3, intervals: &[(f64, f64)]) -> [f64; 3] {
        self.integrate_from(origin, dir, intervals, 0.0)
    }

    /// [`Self::integrate_in_scattering`] for a ray that enters the medium at `entry` (its path
    /// to the eye inside the medium is `x − entry`; the light's is [`Self::light_path`]). With
    /// a fog box the intervals must lie inside it.
    fn integrate_from(&self, origin: DVec3, dir: DVec3, intervals: &[(f64, f64)], entry: f64) -> [f64; 3] {
        let dir = dir.normalize();
        if let Some(sun) = self.sun {
            // Parallel light: no falloff, ρ the same along the ray; the integrand in plain x
            // (the light's path has kinks where it changes faces: adaptive bisection finds them).
            let rho = self.phase(sun.dot(-dir));
            let segs: Vec<((), f64, f64)> = intervals.iter().filter(|(a, b)| b > a).map(|&(a, b)| ((), a, b)).collect();
            let integrand = |(), x: f64| -> [f64; 3] {
                let path = self.light_path(origin + x * dir) + (x - entry);
                std::array::from_fn(|c| (-self.sigma_t[c] * path).exp())
            };
            let sum = integrate_segments(integrand, &segs, REL_TOL, MAX_SEGMENTS);
            return std::array::from_fn(|c| self.sigma_s[c] * self.intensity[c] * rho * sum[c]);
        }
        let w = origin - self.light;
        let ts = -w.dot(dir);
        let h = w.cross(dir).length();
        let half_pi = std::f64::consts::FRAC_PI_2;
        // The ray's chord of the light's ball, cut out of every interval (none where h ≥ R).
        let q = (self.light_radius * self.light_radius - h * h).max(0.0).sqrt();
        let outside: Vec<(f64, f64)> = if h < self.light_radius {
            intervals.iter().flat_map(|&(x0, x1)| [(x0, x1.min(ts - q)), (x0.max(ts + q), x1)]).collect()
        } else {
            intervals.to_vec()
        };
        let mut segs: Vec<(Var, f64, f64)> = Vec::new();
        for &(x0, x1) in &outside {
            if x1.is_nan() || x0.is_nan() || x1 <= x0 {
                continue;
            }
            if h > 0.0 {
                let before = |x: f64| h.atan2(ts - x);
                let after = |x: f64| h.atan2(x - ts);
                if x1 <= ts {
                    segs.push((Var::Before, before(x0), before(x1)));
                } else if x0 >= ts {
                    segs.push((Var::After, after(x1), after(x0)));
                } else {
                    segs.push((Var::Before, before(x0), half_pi));
                    segs.push((Var::After, after(x1), half_pi));
                }
            } else {
                if x0 <= ts && ts <= x1 {
                    return [f64::INFINITY; 3];
                }
                // A ray straight away from the light into the sky: the integrand falls as
                // e^{−2σt·x}/x²; 1e6 m is past any scene (MAX_COORDINATE).
                segs.push((Var::Plain, x0, x1.min(x0 + 1e6)));
            }
        }
        let integrand = |var: Var, s: f64| -> [f64; 3] {
            // (cosθ, d + x, Jacobian·1/d²)
            let (cos_theta, path, scale) = match var {
                Var::Before => {
                    let (sn, cs) = s.sin_cos();
                    (cs, ts + h * sn / (1.0 + cs), 1.0 / h)
                }
                Var::After => {
                    let (sn, cs) = s.sin_cos();
                    (-cs, ts + h * (1.0 + cs) / sn, 1.0 / h)
                }
                Var::Plain => {
                    let u = s - ts;
                    (-u.signum(), u.abs() + s, 1.0 / (u * u))
                }
            };
            let path = match &self.bounds {
                None => path,
                Some(_) => {
                    // The ray point from the substitution: x = t* ∓ h·cot, or x itself.
                    let x = match var {
                        Var::Before => ts - h * s.cos() / s.sin(),
                        Var::After => ts + h * s.cos() / s.sin(),
                        Var::Plain => s,
                    };
                    self.light_path(origin + x * dir) + (x - entry)
                }
            };
            let base = self.phase(cos_theta) * scale;
            std::array::from_fn(|c| base * (-self.sigma_t[c] * path).exp())
        };
        let sum = integrate_segments(integrand, &segs, REL_TOL, MAX_SEGMENTS);
        std::array::from_fn(|c| self.sigma_s[c] * self.intensity[c] * sum[c])
    }
}
