//! What the reference evaluates at a point: `V(p)` (ray cast, or the shadow map), `cone(p)`,
//! `Ls` of a Lambertian surface point, the light's path inside the medium, the phase function
//! (isotropic or Henyey–Greenstein), and the shadow-boundary mask (the module docs of
//! [`super`], "Shadow-boundary mask").

use glam::DVec3;

use super::{ReferenceOptions, ReferenceWorld};

impl ReferenceWorld {
    /// `V(p)`: whether the segment from `p` to the light is free of shadow casters (or, with
    /// [`Self::with_shadow_map`], whether the shadow map says so).
    pub fn visible(&self, p: DVec3) -> bool {
        if let Some(map) = &self.shadow_map {
            return map.visible(self.light, p);
        }
        if let Some(sun) = self.sun {
            let eps = 1e-6 * (1.0 + p.length());
            return !self.casters.as_ref().unwrap_or(&self.all).any_hit(p, -sun, eps, f64::INFINITY);
        }
        let v = self.light - p;
        let r = v.length();
        let eps = 1e-6 * (1.0 + p.length());
        if r <= 2.0 * eps {
            return true;
        }
        !self.casters.as_ref().unwrap_or(&self.all).any_hit(p, v / r, eps, r - eps)
    }

    /// `cone(p)`: whether `p` is inside the spot cone (always for a point light).
    pub fn in_cone(&self, p: DVec3) -> bool {
        match &self.spot {
            None => true,
            Some(s) => {
                let v = p - self.light;
                let l = v.length();
                l > 0.0 && (v / l).dot(s.axis) >= s.cos_cutoff
            }
        }
    }

    /// `V(p)·cone(p)` as a boolean.
    pub fn lit(&self, p: DVec3) -> bool {
        self.in_cone(p) && self.visible(p)
    }

    /// `Ls` of a surface point `p` with unit normal `n` (facing the viewer) and albedo `albedo`.
    pub fn surface_radiance(&self, p: DVec3, n: DVec3, albedo: [f64; 3]) -> [f64; 3] {
        if let Some(sun) = self.sun {
            let cos = n.dot(-sun).max(0.0);
            if cos.is_nan() || cos <= 0.0 || !self.lit(p) {
                return [0.0; 3];
            }
            let path = self.light_path(p);
            return std::array::from_fn(|c| {
                albedo[c] / std::f64::consts::PI * self.intensity[c] * cos * (-self.sigma_t[c] * path).exp()
            });
        }
        let v = self.light - p;
        let r = v.length();
        let cos = n.dot(v / r).max(0.0);
        if cos.is_nan() || cos <= 0.0 || !self.lit(p) {
            return [0.0; 3];
        }
        let path = self.light_path(p);
        std::array::from_fn(|c| {
            albedo[c] / std::f64::consts::PI * self.intensity[c] / (r * r) * cos * (-self.sigma_t[c] * path).exp()
        })
    }

    /// Length of the light's path to `p` inside the medium (all of it without a fog box).
    pub fn light_path(&self, p: DVec3) -> f64 {
        if let (Some(sun), Some(b)) = (self.sun, &self.bounds) {
            return crate::physics::sunlight::light_path(b, sun, p);
        }
        let v = p - self.light;
        let d = v.length();
        match &self.bounds {
            None => d,
            Some(b) if d > 0.0 => b.overlap(self.light, v / d, 0.0, d),
            Some(_) => 0.0,
        }
    }

    /// The stretch `[a, b]` of the ray from `origin` along `dir` (unit) within `[0, t_end]`
    /// that lies in the medium (`t_end` infinite for a ray that hits nothing); `a > b` if none.
    pub fn medium_stretch(&self, origin: DVec3, dir: DVec3, t_end: f64) -> (f64, f64) {
        match &self.bounds {
            None => (0.0, t_end),
            Some(b) => {
                let (t0, t1) = b.span(origin, dir);
                (t0.max(0.0), t1.min(t_end))
            }
        }
    }

    /// The phase function at `cosθ`.
    pub fn phase(&self, cos_theta: f64) -> f64 {
        let inv4pi = 0.25 / std::f64::consts::PI;
        match self.hg {
            None => inv4pi,
            Some(g) => inv4pi * (1.0 - g * g) / (1.0 + g * g - 2.0 * g * cos_theta).powf(1.5),
        }
    }

    /// Whether the surface point `p` (unit normal `n`) is near a shadow or cone boundary.
    pub(super) fn near_shadow_boundary(&self, p: DVec3, n: DVec3, options: &ReferenceOptions) -> bool {
        if let Some(sun) = self.sun {
            // Parallel light: displaced perpendicular to it, slid along it onto the tangent plane.
            let delta = options.boundary_texels * self.sun_texel;
            let here = self.lit(p);
            let (e1, e2) = sun.any_orthonormal_pair();
            let along = sun.dot(n);
            return (0..8).any(|k| {
                let (sn, cs) = (k as f64 * std::f64::consts::FRAC_PI_4).sin_cos();
                let q = p + delta * (cs * e1 + sn * e2);
                let s = -(q - p).dot(n) / along;
                if !s.is_finite() {
                    return true;
                }
                self.lit(q + s * sun) != here
            });
        }
        let v = self.light - p;
        let r = v.length();
        let size = self.shadow_map_size.max(1) as f64;
        let texel = match &self.spot {
            Some(s) => 2.0 * s.tan_cutoff * r / size,
            None => 2.0 * r / size,
        };
        let delta = options.boundary_texels * texel;
        if delta.is_nan() || delta <= 0.0 || r.is_nan() || r <= 0.0 {
            return false;
        }
        let here = self.lit(p);
        let (e1, e2) = (v / r).any_orthonormal_pair();
        let num = (p - self.light).dot(n);
        (0..8).any(|k| {
            let (sn, cs) = (k as f64 * std::f64::consts::FRAC_PI_4).sin_cos();
            let q = p + delta * (cs * e1 + sn * e2);
            let s = num / (q - self.light).dot(n);
            if s.is_nan() || s <= 0.0 || !s.is_finite() {
                return true;
            }
            self.lit(self.light + s * (q - self.light)) != here
        })
    }
}
