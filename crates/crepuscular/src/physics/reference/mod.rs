//! The CPU `f64` reference renderer: ground truth for the GPU renderer's tests.
//!
//! For every pixel it traces the camera ray to the nearest surface and computes, per RGB
//! channel, in `f64`:
//!
//! - `ds`: distance from the eye to the visible surface (along the unit ray direction);
//! - `Ls = albedo/π · I0/r² · max(n·l̂, 0) · V(p) · cone(p) · e^{−σt·r}`, the light reflected by
//!   the Lambertian surface point `p` at distance `r` from the light;
//! - `Lsctr = ∫₀^{ds} σs · ρ(θ(x)) · I0/d(x)² · e^{−σt·(d(x)+x)} · V(x) · cone(x) dx`, the
//!   single-scattered light along the ray (Eq. 1 of the thesis), `d(x)` the distance from the
//!   light to the ray point at distance `x` from the eye, over the points with
//!   `d(x) ≥ `[`LIGHT_RADIUS`] (a point or spot light is a ball inside which the medium scatters
//!   none of its light: along a ray through the light the integral would diverge);
//! - `L = Ls · e^{−σt·ds} + Lsctr`.
//!
//! # Conventions (the GPU renderer follows exactly these)
//!
//! - Pixel `(px, py)`, 0-based from the top-left, image size `[W, H]`:
//!   NDC `x = (px + 0.5)/W·2 − 1`, `y = 1 − (py + 0.5)/H·2`. Camera basis in `f64`:
//!   `f = normalize(target − eye)`, `r = normalize(f × Y)`, `u = r × f`, `th = tan(fov_y/2)`,
//!   `aspect = W/H`, ray direction `normalize(f + x·th·aspect·r + y·th·u)` from the eye.
//! - World triangles of frame `k`: every object's mesh positions transformed by its `f32`
//!   [`Scene::world_from_object`] matrix, the product taken in `f64`.
//! - Visible surface: the nearest hit over all objects; its normal is the hit triangle's
//!   geometric normal, flipped to face the eye (two-sided shading).
//! - `V(p)`: 1 when the segment from `p` to the light hits no triangle of an object with
//!   `casts_shadows`, hits closer than `1e-6·(1 + |p|)` to either end ignored (the surface
//!   point's own triangle).
//! - `cone(p)`: for a spot light 1 when `normalize(p − light)·axis ≥ cos(cutoff)`, else 0; for a
//!   point light always 1.
//! - Phase `ρ`: isotropic `1/(4π)`, or Henyey–Greenstein `(1−g²)/(4π(1+g²−2g·cosθ)^{3/2})` with
//!   `cosθ = normalize(x − light) · (−dir)`.
//!
//! # How `Lsctr` is integrated
//!
//! `V·cone` is piecewise constant along the ray. It is sampled at
//! [`ReferenceOptions::visibility_samples`] evenly spaced points over `[0, ds]` (both ends
//! included), plus the ray's analytic crossings of the spot cone and points between them (so
//! the cone is never missed); wherever neighbouring samples differ, the transition is bisected
//! to `1e-10·ds`. Shadow features thinner than the sample spacing between two samples are
//! missed (by design: they are as invisible to any ray marcher).
//!
//! On each lit interval the smooth integrand is integrated by globally adaptive 15-point
//! Gauss–Kronrod quadrature (`quadrature::integrate_segments`) to a relative tolerance
//! of `1e-9`, after the substitution
//! `x = t* ∓ h·cot β` (`t*` the ray parameter closest to the light, `h` the light's distance to
//! the ray's line), split at `t*`. It turns the `1/d²` peak where the ray passes near the light
//! into a bounded, smooth integrand (`dx/d² = dβ/h`), and is accurate however close the ray
//! passes (the case `h = 0` falls back to plain `x`). A ray passing within [`LIGHT_RADIUS`] of
//! the light (`h < R`) first has its chord of the light's ball, `|x − t*| < √(R² − h²)`, cut
//! out of its lit intervals.
//!
//! # Shadow-map visibility
//!
//! [`ReferenceWorld::with_shadow_map`] replaces the ray-cast `V(p)` by the GPU renderer's own
//! shadow map, read back ([`ShadowMapVisibility`]): `p` projected by the face's `f32`
//! clip-from-world matrix (taken in `f64`; the face by the major axis of `p − light` for a
//! point light), `V = 1` when `ndc.z ≤` the depth stored in texel `floor(uv·size)` (the hard
//! comparison, with the rasteriser's depth bias already in the stored depth), also past the
//! map's edge; past its far plane `p` is compared at depth 1 (behind every caster: lit exactly
//! where the texel holds none, as `common.wgsl`'s lookup does); `V = 0` behind the light's plane. Integrating it is unchanged, so
//! a method exact over the shadow map (`analytic`) can be checked against it without the
//! shadow map's own discretisation in the difference.
//!
//! # Shadow-boundary mask
//!
//! [`ReferenceImage::near_shadow_boundary`] marks the pixels whose surface point's `V·cone`
//! differs from that of any of 8 points around it, `boundary_texels` shadow-map texels away:
//! points displaced from `p` in the plane perpendicular to the light direction by that many
//! texel widths (`2·tan(cutoff)·r/size` for a spot, `2·r/size` for a point light's 90° cube
//! faces), then slid along their light ray onto the surface's tangent plane at `p`. Sliding
//! along the light ray keeps the shadow-map texel the point falls in, and puts it on the
//! receiver, where a shadow map looks it up (without it, points displaced below a tilted
//! receiver would see the receiver itself as an occluder and every obliquely lit pixel would
//! be marked). Points whose light ray misses the tangent plane (grazing light) mark the pixel.
//! These are the pixels where a shadow-map renderer legitimately differs from the reference.
//!
//! # Modules
//!
//! - `integrator`: `Lsctr` along a ray: the lit intervals (sampling and bisection of
//!   `V·cone`) and their adaptive quadrature.
//! - `lighting`: what the reference evaluates at a point: `V(p)`, `cone(p)`, `Ls`, the light's
//!   path in the medium, the phase function, and the shadow-boundary mask.
//! - `shadow_map`: `V(p)` from a read-back shadow map ([`ShadowMapVisibility`]).

mod integrator;
mod lighting;
mod shadow_map;

use std::sync::atomic::{AtomicUsize, Ordering};

use glam::{DVec3, DVec4};

use super::bvh::Bvh;
use crate::scene::{FogBox, LightKind, Phase, Scene};

pub use shadow_map::ShadowMapVisibility;

/// Radius (m) of a point or spot light: the medium within it scatters none of the light, so a
/// ray through the light, or from an eye at the light (a flashlight carried by the camera), has
/// a finite `Lsctr` (docs/ALGORITHM.md, "A light at the eye"). It is the near plane of the
/// light's shadow map (`light::NEAR`, as `f32`: the shaders' `LIGHT_RADIUS`, `common.wgsl`),
/// which holds no visibility closer to the light.
pub const LIGHT_RADIUS: f64 = crate::light::NEAR as f64;

/// Sampling parameters of the reference renderer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceOptions {
    /// Evenly spaced `V·cone` samples along each camera ray, ends included (at least 2 are used).
    pub visibility_samples: u32,
    /// Radius, in shadow-map texels, of the neighbourhood checked for
    /// [`ReferenceImage::near_shadow_boundary`].
    pub boundary_texels: f64,
}

impl Default for ReferenceOptions {
    fn default() -> Self {
        Self { visibility_samples: 256, boundary_texels: 2.0 }
    }
}

/// A reference rendering; all buffers row-major from the top-left, `width·height` long.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceImage {
    /// Width (pixels).
    pub width: u32,
    /// Height (pixels).
    pub height: u32,
    /// In-scattered radiance `Lsctr`, RGB.
    pub lsctr: Vec<[f64; 3]>,
    /// Surface radiance `Ls` (before attenuation by `e^{−σt·ds}`), RGB.
    pub surface: Vec<[f64; 3]>,
    /// Final radiance `Ls·e^{−σt·ds} + Lsctr`, RGB.
    pub radiance: Vec<[f64; 3]>,
    /// Distance `ds` from the eye to the visible surface; `f64::INFINITY` when the ray hits nothing.
    pub distance: Vec<f64>,
    /// Whether the surface point is within `boundary_texels` shadow-map texels of a shadow or
    /// cone boundary (see the module docs).
    pub near_shadow_boundary: Vec<bool>,
}

impl ReferenceImage {
    /// Adds another light's image of the same rays (radiances summed; a pixel near a shadow
    /// boundary of either light is near one).
    pub fn add(&mut self, other: &ReferenceImage) {
        assert_eq!((self.width, self.height), (other.width, other.height), "images of different sizes");
        let add = |a: &mut [[f64; 3]], b: &[[f64; 3]]| {
            for (a, b) in a.iter_mut().zip(b) {
                for c in 0..3 {
                    a[c] += b[c];
                }
            }
        };
        add(&mut self.lsctr, &other.lsctr);
        add(&mut self.surface, &other.surface);
        add(&mut self.radiance, &other.radiance);
        for (a, b) in self.near_shadow_boundary.iter_mut().zip(&other.near_shadow_boundary) {
            *a |= *b;
        }
    }

    /// Index of pixel `(x, y)` in the buffers.
    pub fn index(&self, x: u32, y: u32) -> usize {
        y as usize * self.width as usize + x as usize
    }

    /// The values of pixel `(x, y)`.
    pub fn pixel(&self, x: u32, y: u32) -> PixelSample {
        let i = self.index(x, y);
        PixelSample {
            lsctr: self.lsctr[i],
            surface: self.surface[i],
            radiance: self.radiance[i],
            distance: self.distance[i],
            near_shadow_boundary: self.near_shadow_boundary[i],
        }
    }
}

/// The reference values of one camera ray (one pixel of a [`ReferenceImage`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelSample {
    /// `Lsctr`, RGB.
    pub lsctr: [f64; 3],
    /// `Ls`, RGB.
    pub surface: [f64; 3],
    /// `Ls·e^{−σt·ds} + Lsctr`, RGB.
    pub radiance: [f64; 3],
    /// `ds`; `f64::INFINITY` when nothing is hit.
    pub distance: f64,
    /// See [`ReferenceImage::near_shadow_boundary`].
    pub near_shadow_boundary: bool,
}

impl PixelSample {
    /// The values of a ray that hits nothing.
    pub const MISS: PixelSample = PixelSample {
        lsctr: [0.0; 3],
        surface: [0.0; 3],
        radiance: [0.0; 3],
        distance: f64::INFINITY,
        near_shadow_boundary: false,
    };
}

/// Renders the reference image of `scene` at frame `frame` and size `size` (which may differ
/// from the camera's own size), in parallel over rows: the sum of each light's
/// ([`ReferenceWorld::of_light`]; only volumetric lights scatter).
pub fn render_reference(scene: &Scene, frame: u32, size: [u32; 2], options: &ReferenceOptions) -> ReferenceImage {
    let world = ReferenceWorld::new(scene, frame);
    let mut image = world.render(size, options);
    for i in 1..scene.lights.len() {
        image.add(&world.relit(scene, frame, i).render(size, options));
    }
    image
}

/// The reference values of one pixel (builds the acceleration structures for this call; use
/// [`ReferenceWorld`] for many pixels).
pub fn render_reference_pixel(
    scene: &Scene,
    frame: u32,
    size: [u32; 2],
    pixel: [u32; 2],
    options: &ReferenceOptions,
) -> PixelSample {
    ReferenceWorld::new(scene, frame).pixel(size, pixel, options)
}

/// The world triangles of `scene` at frame `frame`, all objects in order (see the module docs),
/// and for each object the index of its first triangle.
pub fn world_triangles(scene: &Scene, frame: u32) -> (Vec<[DVec3; 3]>, Vec<usize>) {
    let mut tris = Vec::with_capacity(scene.triangle_count());
    let mut first = Vec::with_capacity(scene.objects.len());
    for (i, object) in scene.objects.iter().enumerate() {
        first.push(tris.len());
        let m = scene.world_from_object(i, frame).as_dmat4();
        let world: Vec<DVec3> =
            object.mesh.positions.iter().map(|p| (m * DVec4::from((p.as_dvec3(), 1.0))).truncate()).collect();
        tris.extend(object.mesh.triangles.iter().map(|t| t.map(|k| world[k as usize])));
    }
    (tris, first)
}

#[derive(Clone, Copy, Debug)]
struct Spot {
    axis: DVec3,
    cos_cutoff: f64,
    tan_cutoff: f64,
}

/// A frame of a scene prepared for reference rendering: world-space triangles in BVHs and the
/// camera, light and medium in `f64`.
#[derive(Clone, Debug)]
pub struct ReferenceWorld {
    eye: DVec3,
    forward: DVec3,
    right: DVec3,
    up: DVec3,
    tan_half_fov: f64,
    light: DVec3,
    intensity: [f64; 3],
    shadow_map_size: u32,
    spot: Option<Spot>,
    sigma_s: [f64; 3],
    sigma_t: [f64; 3],
    /// Henyey–Greenstein `g`; `None` for isotropic.
    hg: Option<f64>,
    /// The fog box; `None`: the medium fills all space.
    bounds: Option<FogBox>,
    /// A directional light's unit direction of travel (then `light` is unused and `intensity`
    /// is the irradiance `E`).
    sun: Option<DVec3>,
    /// A directional light's shadow-map texel size (m; the renderer's orthographic fit).
    sun_texel: f64,
    /// All triangles (camera rays).
    all: Bvh,
    /// The shadow casters' triangles; `None` when every object casts shadows (use `all`).
    casters: Option<Bvh>,
    /// First triangle of each object in `all`.
    first_triangle: Vec<usize>,
    albedo: Vec<[f64; 3]>,
    /// Visibility from a read-back shadow map instead of ray casts.
    shadow_map: Option<ShadowMapVisibility>,
    /// A point or spot light's radius ([`LIGHT_RADIUS`] unless [`Self::with_light_radius`]).
    light_radius: f64,
    /// Whether the light scatters in the medium (`false`: `Lsctr` is 0, the surfaces lit).
    volumetric: bool,
}

impl ReferenceWorld {
    /// Prepares frame `frame` of `scene` lit by its first light.
    ///
    /// # Panics
    ///
    /// If the light is directional and the medium has no fog box (scene files reject that on
    /// load, [`crate::Renderer::supports`] for scenes built in code).
    pub fn new(scene: &Scene, frame: u32) -> ReferenceWorld {
        Self::of_light(scene, frame, 0)
    }

    /// Prepares frame `frame` of `scene` lit by its light `index` alone (at that frame: its
    /// motion applied). Single scattering and the surface term are linear in the lights, so a
    /// scene's reference is the sum of its lights' (the volumetric ones' for `Lsctr`).
    ///
    /// # Panics
    ///
    /// As [`Self::new`], and if the scene has no light `index`.
    pub fn of_light(scene: &Scene, frame: u32, index: usize) -> ReferenceWorld {
        let lit_by = scene.light_at(index, frame);
        let (tris, first_triangle) = world_triangles(scene, frame);
        let all = Bvh::new(&tris);
        let casters = if scene.objects.iter().all(|o| o.casts_shadows) {
            None
        } else {
            let mut c = Vec::new();
            for (i, o) in scene.objects.iter().enumerate() {
                if o.casts_shadows {
                    let end = first_triangle.get(i + 1).copied().unwrap_or(tris.len());
                    c.extend_from_slice(&tris[first_triangle[i]..end]);
                }
            }
            Some(Bvh::new(&c))
        };
        let cam = &scene.camera;
        let eye = cam.position.as_dvec3();
        let forward = (cam.target.as_dvec3() - eye).normalize();
        let right = forward.cross(DVec3::Y).normalize();
        let up = right.cross(forward);
        let light = lit_by.position.as_dvec3();
        let spot = match &lit_by.kind {
            LightKind::Point | LightKind::Directional { .. } => None,
            LightKind::Spot { target, cutoff_deg } => {
                let c = (*cutoff_deg as f64).to_radians();
                Some(Spot { axis: (target.as_dvec3() - light).normalize(), cos_cutoff: c.cos(), tan_cutoff: c.tan() })
            }
        };
        let m = &scene.medium;
        let sigma_s = m.sigma_s.as_dvec3().to_array();
        let sigma_t = (m.sigma_a.as_dvec3() + m.sigma_s.as_dvec3()).to_array();
        ReferenceWorld {
            eye,
            forward,
            right,
            up,
            tan_half_fov: ((cam.fov_y_deg as f64).to_radians() * 0.5).tan(),
            light,
            intensity: lit_by.intensity.as_dvec3().to_array(),
            shadow_map_size: lit_by.shadow_map_size,
            spot,
            sigma_s,
            sigma_t,
            hg: match m.phase {
                Phase::Isotropic => None,
                Phase::HenyeyGreenstein(g) => Some(g as f64),
            },
            bounds: m.bounds,
            sun: lit_by.direction().map(|d| d.as_dvec3().normalize()),
            sun_texel: match lit_by.kind {
                LightKind::Directional { direction } => {
                    crate::light::directional_fit(scene, &lit_by, direction, 1.0).1 as f64
                }
                _ => 0.0,
            },
            all,
            casters,
            first_triangle,
            albedo: scene.objects.iter().map(|o| o.albedo.as_dvec3().to_array()).collect(),
            shadow_map: None,
            light_radius: LIGHT_RADIUS,
            volumetric: lit_by.volumetric,
        }
    }

    /// The same world (its triangles and acceleration structures kept) lit by `scene`'s light
    /// `index` at frame `frame` instead, with ray-cast visibility (no shadow map).
    pub fn relit(&self, scene: &Scene, frame: u32, index: usize) -> ReferenceWorld {
        let lit = Self::of_light(&Scene { objects: Vec::new(), ..scene.clone() }, frame, index);
        ReferenceWorld {
            light: lit.light,
            intensity: lit.intensity,
            shadow_map_size: lit.shadow_map_size,
            spot: lit.spot,
            sun: lit.sun,
            // The orthographic fit frames the objects: taken with them.
            sun_texel: match scene.light_at(index, frame).kind {
                LightKind::Directional { direction } => {
                    crate::light::directional_fit(scene, &scene.light_at(index, frame), direction, 1.0).1 as f64
                }
                _ => 0.0,
            },
            volumetric: lit.volumetric,
            shadow_map: None,
            ..self.clone()
        }
    }

    /// The same world with a point or spot light of radius `radius` (m) instead of
    /// [`LIGHT_RADIUS`]: for tests that must tell the definition apart.
    pub fn with_light_radius(self, radius: f64) -> Self {
        Self { light_radius: radius, ..self }
    }

    /// The same world with `V(p)` from `map` (see the module docs on shadow-map visibility).
    pub fn with_shadow_map(self, map: ShadowMapVisibility) -> Self {
        Self { shadow_map: Some(map), ..self }
    }

    /// The eye (camera position).
    pub fn eye(&self) -> DVec3 {
        self.eye
    }

    /// The light position.
    pub fn light_position(&self) -> DVec3 {
        self.light
    }

    /// Unit direction of the camera ray through the centre of pixel `pixel` of an image of
    /// size `size` (see the module docs).
    pub fn camera_dir(&self, size: [u32; 2], pixel: [u32; 2]) -> DVec3 {
        let (w, h) = (size[0] as f64, size[1] as f64);
        let x = (pixel[0] as f64 + 0.5) / w * 2.0 - 1.0;
        let y = 1.0 - (pixel[1] as f64 + 0.5) / h * 2.0;
        let th = self.tan_half_fov;
        (self.forward + x * th * (w / h) * self.right + y * th * self.up).normalize()
    }

    /// The reference values of pixel `pixel` of an image of size `size`.
    pub fn pixel(&self, size: [u32; 2], pixel: [u32; 2], options: &ReferenceOptions) -> PixelSample {
        self.trace(self.camera_dir(size, pixel), options)
    }

    /// The reference values of the ray from the eye along `dir` (normalised here).
    pub fn trace(&self, dir: DVec3, options: &ReferenceOptions) -> PixelSample {
        let dir = dir.normalize();
        let Some(hit) = self.all.closest_hit(self.eye, dir, f64::INFINITY) else {
            // The sky: in-scattering out to the fog box's far side or to infinity.
            let lsctr = self.in_scattering(self.eye, dir, f64::INFINITY, options);
            return PixelSample { lsctr, radiance: lsctr, ..PixelSample::MISS };
        };
        let ds = hit.t;
        let p = self.eye + ds * dir;
        let n = if hit.normal.dot(-dir) < 0.0 { -hit.normal } else { hit.normal };
        let object = self.first_triangle.partition_point(|&f| f <= hit.triangle) - 1;
        let surface = self.surface_radiance(p, n, self.albedo[object]);
        let lsctr = self.in_scattering(self.eye, dir, ds, options);
        let eye_path = self.bounds.map_or(ds, |b| b.overlap(self.eye, dir, 0.0, ds));
        let radiance = std::array::from_fn(|c| surface[c] * (-self.sigma_t[c] * eye_path).exp() + lsctr[c]);
        PixelSample {
            lsctr,
            surface,
            radiance,
            distance: ds,
            near_shadow_boundary: self.near_shadow_boundary(p, n, options),
        }
    }

    /// Renders an image of size `size`, rows in parallel.
    pub fn render(&self, size: [u32; 2], options: &ReferenceOptions) -> ReferenceImage {
        let [w, h] = size;
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(h.max(1) as usize);
        let next_row = AtomicUsize::new(0);
        let rows: Vec<(usize, Vec<PixelSample>)> = std::thread::scope(|s| {
            let workers: Vec<_> = (0..threads)
                .map(|_| {
                    s.spawn(|| {
                        let mut done = Vec::new();
                        loop {
                            let y = next_row.fetch_add(1, Ordering::Relaxed);
                            if y >= h as usize {
                                return done;
                            }
                            let row = (0..w).map(|x| self.pixel(size, [x, y as u32], options)).collect();
                            done.push((y, row));
                        }
                    })
                })
                .collect();
            workers.into_iter().flat_map(|t| t.join().expect("reference render thread panicked")).collect()
        });
        let n = w as usize * h as usize;
        let mut image = ReferenceImage {
            width: w,
            height: h,
            lsctr: vec![[0.0; 3]; n],
            surface: vec![[0.0; 3]; n],
            radiance: vec![[0.0; 3]; n],
            distance: vec![f64::INFINITY; n],
            near_shadow_boundary: vec![false; n],
        };
        for (y, row) in rows {
            for (x, s) in row.into_iter().enumerate() {
                let i = y * w as usize + x;
                image.lsctr[i] = s.lsctr;
                image.surface[i] = s.surface;
                image.radiance[i] = s.radiance;
                image.distance[i] = s.distance;
                image.near_shadow_boundary[i] = s.near_shadow_boundary;
            }
        }
        image
    }
}

#[cfg(test)]
mod tests;
