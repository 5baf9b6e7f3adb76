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
//! Gauss–Kronrod quadrature ([`super::quadrature::integrate_segments`]) to a relative tolerance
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

use std::sync::atomic::{AtomicUsize, Ordering};

use glam::{DVec3, DVec4};

use super::bvh::Bvh;
use super::quadrature::integrate_segments;
use crate::scene::{FogBox, LightKind, Phase, Scene};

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
/// from the camera's own size), in parallel over rows.
pub fn render_reference(scene: &Scene, frame: u32, size: [u32; 2], options: &ReferenceOptions) -> ReferenceImage {
    ReferenceWorld::new(scene, frame).render(size, options)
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
}

/// A shadow map as the GPU renderer drew it, read back: `V(p)` by the hard depth comparison
/// of its lookup (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct ShadowMapVisibility {
    /// Texels per side.
    pub size: u32,
    /// Clip from world of each face (one for a spot light; six for a point light, in the order
    /// +X −X +Y −Y +Z −Z), the `f32` matrices the renderer drew and looked up with.
    pub clip_from_world: Vec<glam::Mat4>,
    /// Stored depth of each face, row-major from the top-left (texel row 0 is `uv.y = 0`).
    pub depth: Vec<Vec<f32>>,
    /// Texel offset of the comparison: the texel compared is `floor(uv·size + offset)` per
    /// axis, clamped to the map. `[0, 0]` is the hard lookup; the box filter
    /// ([`crate::options::ShadowFilter::Box`]) is by definition the mean of the four hard
    /// lookups at offsets `(±½, ±½)` ([`Self::box_offsets`]), so its reference is the mean of
    /// the four references.
    pub offset: [f64; 2],
}

impl ShadowMapVisibility {
    /// `V(p)` for a light at `light`.
    pub fn visible(&self, light: DVec3, p: DVec3) -> bool {
        let face = if self.clip_from_world.len() == 1 { 0 } else { cube_face(p - light) };
        let c = self.clip_from_world[face].as_dmat4() * DVec4::from((p, 1.0));
        if c.w <= 0.0 {
            return false;
        }
        let ndc = c.truncate() / c.w;
        let (u, v) = (ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
        if !(0.0..=1.0).contains(&u) || !(0.0..=1.0).contains(&v) {
            return true;
        }
        let n = self.size as f64;
        let texel = |x: f64, o: f64| ((x * n + o).floor().max(0.0) as usize).min(self.size as usize - 1);
        let (i, j) = (texel(u, self.offset[0]), texel(v, self.offset[1]));
        ndc.z.min(1.0) <= self.depth[face][j * self.size as usize + i] as f64
    }

    /// The four hard lookups whose mean is the box filter: this map at texel offsets `(±½, ±½)`.
    pub fn box_offsets(&self) -> [ShadowMapVisibility; 4] {
        [[-0.5, -0.5], [0.5, -0.5], [-0.5, 0.5], [0.5, 0.5]].map(|offset| Self { offset, ..self.clone() })
    }
}

/// The cube face (+X −X +Y −Y +Z −Z) whose 90° frustum holds direction `v`: its major axis,
/// ties to x before y before z (as `common.wgsl`'s `cube_face`).
fn cube_face(v: DVec3) -> usize {
    let a = v.abs();
    if a.x >= a.y && a.x >= a.z {
        return if v.x > 0.0 { 0 } else { 1 };
    }
    if a.y >= a.z {
        return if v.y > 0.0 { 2 } else { 3 };
    }
    if v.z > 0.0 {
        4
    } else {
        5
    }
}

impl ReferenceWorld {
    /// Prepares frame `frame` of `scene`.
    ///
    /// # Panics
    ///
    /// If the light is directional and the medium has no fog box (scene files reject that on
    /// load, [`crate::Renderer::supports`] for scenes built in code).
    pub fn new(scene: &Scene, frame: u32) -> ReferenceWorld {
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
        let light = scene.light.position.as_dvec3();
        let spot = match &scene.light.kind {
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
            intensity: scene.light.intensity.as_dvec3().to_array(),
            shadow_map_size: scene.light.shadow_map_size,
            spot,
            sigma_s,
            sigma_t,
            hg: match m.phase {
                Phase::Isotropic => None,
                Phase::HenyeyGreenstein(g) => Some(g as f64),
            },
            bounds: m.bounds,
            sun: scene.light.direction().map(|d| d.as_dvec3().normalize()),
            sun_texel: match scene.light.kind {
                LightKind::Directional { direction } => crate::light::directional_fit(scene, direction, 1.0).1 as f64,
                _ => 0.0,
            },
            all,
            casters,
            first_triangle,
            albedo: scene.objects.iter().map(|o| o.albedo.as_dvec3().to_array()).collect(),
            shadow_map: None,
            light_radius: LIGHT_RADIUS,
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
            return super::sunlight::light_path(b, sun, p);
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

    /// `Lsctr` along the ray from `origin` along `dir` (normalised here) over `[0, t_end]`
    /// (its part inside the fog box, if any; `t_end` may be infinite: a ray into the sky).
    pub fn in_scattering(&self, origin: DVec3, dir: DVec3, t_end: f64, options: &ReferenceOptions) -> [f64; 3] {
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
    /// over those intervals, outside the light's ball ([`LIGHT_RADIUS`]).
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

    /// Whether the surface point `p` (unit normal `n`) is near a shadow or cone boundary.
    fn near_shadow_boundary(&self, p: DVec3, n: DVec3, options: &ReferenceOptions) -> bool {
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

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use glam::Vec3;

    use super::*;
    use crate::scene::{Camera, Light, Medium, Mesh, Object, RenderSettings, Timeline, Transform};

    /// An axis-aligned box, triangles counter-clockwise seen from outside.
    fn box_mesh(lo: Vec3, hi: Vec3) -> Mesh {
        let positions: Vec<Vec3> = (0..8)
            .map(|i| Vec3::new([lo.x, hi.x][i & 1], [lo.y, hi.y][(i >> 1) & 1], [lo.z, hi.z][(i >> 2) & 1]))
            .collect();
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let triangles = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
        Mesh { positions, triangles }
    }

    /// A closed UV sphere around the origin (`lon` ≥ 3, `lat` ≥ 2 segments).
    fn sphere_mesh(radius: f32, lon: u32, lat: u32) -> Mesh {
        let mut positions = vec![Vec3::new(0.0, radius, 0.0)];
        for j in 1..lat {
            let th = std::f32::consts::PI * j as f32 / lat as f32;
            for i in 0..lon {
                let ph = std::f32::consts::TAU * i as f32 / lon as f32;
                positions.push(radius * Vec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()));
            }
        }
        positions.push(Vec3::new(0.0, -radius, 0.0));
        let ring = |j: u32, i: u32| 1 + (j - 1) * lon + i % lon;
        let south = positions.len() as u32 - 1;
        let mut triangles = Vec::new();
        for i in 0..lon {
            triangles.push([0, ring(1, i + 1), ring(1, i)]);
            triangles.push([south, ring(lat - 1, i), ring(lat - 1, i + 1)]);
            for j in 1..lat - 1 {
                let (a, b, c, d) = (ring(j, i), ring(j, i + 1), ring(j + 1, i), ring(j + 1, i + 1));
                triangles.push([a, b, d]);
                triangles.push([a, d, c]);
            }
        }
        Mesh { positions, triangles }
    }

    fn object(name: &str, mesh: Mesh, translate: Vec3, casts_shadows: bool) -> Object {
        Object {
            name: name.into(),
            mesh: Arc::new(mesh),
            albedo: Vec3::new(0.8, 0.6, 0.4),
            transform: Transform { translate, ..Transform::default() },
            motion: None,
            casts_shadows,
        }
    }

    /// A 40 m room (not casting shadows) around the origin plus `objects`.
    fn scene(light: Light, medium: Medium, objects: Vec<Object>) -> Scene {
        let mut all = vec![object("room", box_mesh(Vec3::splat(-20.0), Vec3::splat(20.0)), Vec3::ZERO, false)];
        all.extend(objects);
        Scene {
            name: "test".into(),
            camera: Camera { position: Vec3::new(0.5, 1.0, 12.0), target: Vec3::ZERO, fov_y_deg: 50.0, size: [64, 36] },
            light,
            medium,
            timeline: Timeline { fps: 30.0, frames: 1 },
            render: RenderSettings { march_step: 0.1, max_samples: 512, exposure: 1.0 },
            objects: all,
        }
    }

    fn point_light(position: Vec3) -> Light {
        Light { kind: LightKind::Point, position, intensity: Vec3::new(10.0, 20.0, 5.0), shadow_map_size: 1024 }
    }

    fn medium(sigma_a: Vec3, sigma_s: Vec3, phase: Phase) -> Medium {
        Medium { sigma_a, sigma_s, phase, bounds: None }
    }

    /// Independent brute force: midpoint rule in `x` with `n` steps over `[x0, x1]` of the
    /// unshadowed integrand, written directly from Eq. 1.
    fn midpoint(world: &ReferenceWorld, dir: DVec3, x0: f64, x1: f64, n: usize) -> [f64; 3] {
        let dir = dir.normalize();
        let dx = (x1 - x0) / n as f64;
        let mut sum = [0.0; 3];
        for i in 0..n {
            let x = x0 + (i as f64 + 0.5) * dx;
            let v = world.eye + x * dir - world.light;
            let d = v.length();
            let cos = (v / d).dot(-dir);
            let rho = match world.hg {
                None => 1.0 / (4.0 * std::f64::consts::PI),
                Some(g) => (1.0 - g * g) / (4.0 * std::f64::consts::PI * (1.0 + g * g - 2.0 * g * cos).powf(1.5)),
            };
            for (c, acc) in sum.iter_mut().enumerate() {
                *acc +=
                    world.sigma_s[c] * rho * world.intensity[c] / (d * d) * (-world.sigma_t[c] * (d + x)).exp() * dx;
            }
        }
        sum
    }

    fn ds_of(world: &ReferenceWorld, dir: DVec3) -> f64 {
        world.all.closest_hit(world.eye, dir.normalize(), f64::INFINITY).expect("closed room").t
    }

    fn assert_rel(got: [f64; 3], want: [f64; 3], tol: f64, what: &str) {
        for c in 0..3 {
            let rel = (got[c] - want[c]).abs() / want[c].abs();
            assert!(rel <= tol, "{what}: channel {c}: got {} want {} (rel {rel:e} > {tol:e})", got[c], want[c]);
        }
    }

    /// Rays from the eye in several directions, including ones passing close to the light.
    fn test_dirs(world: &ReferenceWorld) -> Vec<DVec3> {
        let to_light = world.light - world.eye;
        let (a, b) = to_light.normalize().any_orthonormal_pair();
        let mut dirs = vec![DVec3::new(0.0, 0.0, -1.0), DVec3::new(0.3, -0.2, -1.0), DVec3::new(-0.7, 0.5, -0.4)];
        // Closest approach h ≈ 0.05, 0.5 and 3 m, and past the light (t* inside the ray).
        for off in [0.05, 0.5, 3.0] {
            dirs.push(to_light + off * (a + 0.3 * b));
        }
        dirs.push(-to_light + DVec3::new(0.1, 0.2, 0.0)); // away from the light (t* < 0)
        dirs
    }

    #[test]
    fn unshadowed_isotropic_matches_closed_form() {
        let sigma = 1e-9;
        let s = scene(
            point_light(Vec3::new(1.0, 2.0, -3.0)),
            medium(Vec3::ZERO, Vec3::splat(sigma), Phase::Isotropic),
            vec![],
        );
        let world = ReferenceWorld::new(&s, 0);
        let opts = ReferenceOptions::default();
        for dir in test_dirs(&world) {
            let dir = dir.normalize();
            let ds = ds_of(&world, dir);
            let got = world.in_scattering(world.eye, dir, ds, &opts);
            let w = world.eye - world.light;
            let ts = -w.dot(dir);
            let h = w.cross(dir).length();
            let (u0, u1) = (-ts, ds - ts);
            // e^{−σt(d+x)} = 1 − σt(d+x) + O((σt·60 m)²): the second-order term is < 1e-14
            // relative, so the closed form with the first-order term is exact to that.
            let a = ((u1 / h).atan() - (u0 / h).atan()) / h; // ∫ dx/d²
            let b = (u1 / h).asinh() - (u0 / h).asinh(); // ∫ dx/d
            let c = ts * a + 0.5 * ((h * h + u1 * u1) / (h * h + u0 * u0)).ln(); // ∫ x/d² dx
                                                                                 // The world holds the f32 coefficients converted to f64 (1e-9f32 ≠ 1e-9).
            let (ss, st) = (world.sigma_s, world.sigma_t);
            let want: [f64; 3] = std::array::from_fn(|k| {
                ss[k] * world.intensity[k] / (4.0 * std::f64::consts::PI) * (a - st[k] * (b + c))
            });
            // 1e-8 relative: the quadrature's tolerance is 1e-9 and the closed form is exact to
            // ~1e-14; the margin covers rounding in the closed form's atan differences.
            assert_rel(got, want, 1e-8, &format!("dir {dir}, h {h}"));
        }
    }

    #[test]
    fn unshadowed_extinction_matches_midpoint_quadrature() {
        for phase in [Phase::Isotropic, Phase::HenyeyGreenstein(0.7), Phase::HenyeyGreenstein(-0.4)] {
            let s = scene(
                point_light(Vec3::new(1.0, 2.0, -3.0)),
                medium(Vec3::new(0.05, 0.1, 0.2), Vec3::new(0.1, 0.05, 0.02), phase),
                vec![],
            );
            let world = ReferenceWorld::new(&s, 0);
            let opts = ReferenceOptions::default();
            for dir in test_dirs(&world) {
                let dir = dir.normalize();
                let w = world.eye - world.light;
                let h = w.cross(dir).length();
                if h < 0.3 {
                    // The midpoint rule needs steps ≪ h; covered by the closed-form test.
                    continue;
                }
                let ds = ds_of(&world, dir);
                let got = world.in_scattering(world.eye, dir, ds, &opts);
                let want = midpoint(&world, dir, 0.0, ds, 1_000_000);
                // 1e-6 relative: the midpoint rule's error is ~(Δx/h)²/24 ≈ (4e-5/0.3)²/24 < 1e-9
                // of the peak's contribution, plus summation rounding of 1e6 terms (~1e-10);
                // 1e-6 is the brief's bound, far above both.
                assert_rel(got, want, 1e-6, &format!("{phase:?} dir {dir}"));
            }
        }
    }

    /// Distance from `c` to the segment `[p, q]`.
    fn segment_distance(c: DVec3, p: DVec3, q: DVec3) -> f64 {
        let v = q - p;
        let t = ((c - p).dot(v) / v.length_squared()).clamp(0.0, 1.0);
        (p + t * v - c).length()
    }

    /// The interval of ray parameters whose segment to the light passes within `radius` of
    /// `center` (the shadow of a ball), given one parameter `inside` known to be in it.
    fn ball_shadow_interval(
        world: &ReferenceWorld,
        dir: DVec3,
        center: DVec3,
        radius: f64,
        inside: f64,
        ds: f64,
    ) -> (f64, f64) {
        let shadowed = |x: f64| segment_distance(center, world.eye + x * dir, world.light) <= radius;
        assert!(shadowed(inside));
        let edge = |mut a: f64, mut b: f64| {
            // a shadowed, b lit: bisect to f64 resolution.
            for _ in 0..200 {
                let m = 0.5 * (a + b);
                if shadowed(m) {
                    a = m;
                } else {
                    b = m;
                }
            }
            0.5 * (a + b)
        };
        assert!(!shadowed(0.0) && !shadowed(ds));
        (edge(inside, 0.0), edge(inside, ds))
    }

    #[test]
    fn sphere_occluder_removes_its_shadow_interval() {
        let center = Vec3::new(0.5, 1.0, 0.0);
        let light_pos = Vec3::new(0.5, 6.0, 0.0);
        let s = scene(
            point_light(light_pos),
            medium(Vec3::new(0.02, 0.04, 0.08), Vec3::new(0.05, 0.05, 0.05), Phase::HenyeyGreenstein(0.3)),
            vec![object("ball", sphere_mesh(1.0, 192, 96), center, true)],
        );
        let world = ReferenceWorld::new(&s, 0);
        // The ball's triangles as the renderer sees them: bound the polyhedron between an inner
        // ball (min distance of the centre to a face plane; the polyhedron is convex) and an outer
        // ball (max vertex distance).
        let (tris, first) = world_triangles(&s, 0);
        let c = center.as_dvec3();
        let ball = &tris[first[1]..];
        let r_out = ball.iter().flatten().map(|v| (*v - c).length()).fold(0.0, f64::max);
        let r_in = ball
            .iter()
            .map(|t| {
                let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize();
                (c - t[0]).dot(n).abs()
            })
            .fold(f64::INFINITY, f64::min);
        assert!(r_in > 0.999 && r_out < 1.000_001, "{r_in} {r_out}");
        let opts = ReferenceOptions::default();
        // Rays from the eye passing under the ball, through its shadow below it.
        for target in [DVec3::new(0.5, -1.0, 0.0), DVec3::new(0.9, -2.0, 0.3), DVec3::new(0.2, -0.5, -0.4)] {
            let dir = (target - world.eye).normalize();
            let ds = ds_of(&world, dir);
            let inside = (target - world.eye).length();
            let got = world.in_scattering(world.eye, dir, ds, &opts);
            let full = midpoint(&world, dir, 0.0, ds, 1_000_000);
            let expect = |r: f64| {
                let (a, b) = ball_shadow_interval(&world, dir, c, r, inside, ds);
                let shadow = midpoint(&world, dir, a, b, 200_000);
                std::array::from_fn::<f64, 3, _>(|k| full[k] - shadow[k])
            };
            // A bigger ball casts a bigger shadow: Lsctr(outer) ≤ Lsctr(mesh) ≤ Lsctr(inner).
            let (lo, hi) = (expect(r_out), expect(r_in));
            for k in 0..3 {
                // Slack 1e-7 relative: the midpoint sums are accurate to ~1e-9 (smooth
                // integrand, the light ≥ 1.5 m from the ray), the quadrature to 1e-9 and the
                // shadow edges to 1e-10·ds.
                let slack = 1e-7 * got[k];
                assert!(
                    lo[k] - slack <= got[k] && got[k] <= hi[k] + slack,
                    "target {target} ch {k}: {} not in [{}, {}]",
                    got[k],
                    lo[k],
                    hi[k]
                );
                // The bracket must be tight for the test to mean something: the faceting moves
                // the shadow edges by ~(1 − r_in) ≈ 5e-4 m.
                assert!(hi[k] - lo[k] < 2e-3 * got[k], "bracket too wide");
                // And the shadow must remove a real part of the integral.
                assert!(full[k] - got[k] > 0.05 * full[k]);
            }
        }
    }

    /// The in-cone interval of the ray `eye + x·dir` (|dir| = 1) within `[0, ds]`, from the
    /// quadratic `((p−L)·a)² = cos²·|p−L|²` and the nappe condition `(p−L)·a ≥ 0`.
    fn cone_interval(world: &ReferenceWorld, dir: DVec3, ds: f64) -> Option<(f64, f64)> {
        let s = world.spot.unwrap();
        let w = world.eye - world.light;
        let c2 = s.cos_cutoff * s.cos_cutoff;
        let a = dir.dot(s.axis).powi(2) - c2;
        let b = 2.0 * (dir.dot(s.axis) * w.dot(s.axis) - c2 * dir.dot(w));
        let c = w.dot(s.axis).powi(2) - c2 * w.length_squared();
        let disc = b * b - 4.0 * a * c;
        let mut pts = vec![0.0, ds];
        if disc >= 0.0 {
            for r in [(-b - disc.sqrt()) / (2.0 * a), (-b + disc.sqrt()) / (2.0 * a)] {
                if r > 0.0 && r < ds {
                    pts.push(r);
                }
            }
        }
        pts.sort_by(f64::total_cmp);
        // The cone is convex: the in-cone set is one interval, made of the pieces between
        // consecutive breakpoints whose midpoint is inside.
        let inside = |x: f64| {
            let v = world.eye + x * dir - world.light;
            v.dot(s.axis) >= 0.0 && v.dot(s.axis).powi(2) >= c2 * v.length_squared()
        };
        let pieces: Vec<(f64, f64)> =
            pts.windows(2).filter(|p| inside(0.5 * (p[0] + p[1]))).map(|p| (p[0], p[1])).collect();
        Some((pieces.first()?.0, pieces.last()?.1))
    }

    #[test]
    fn spot_cone_edges_match_the_analytic_interval() {
        let light = Light {
            kind: LightKind::Spot { target: Vec3::new(0.0, -10.0, 0.0), cutoff_deg: 20.0 },
            position: Vec3::new(0.0, 8.0, -2.0),
            intensity: Vec3::new(30.0, 30.0, 60.0),
            shadow_map_size: 1024,
        };
        let s =
            scene(light, medium(Vec3::splat(0.03), Vec3::new(0.04, 0.06, 0.08), Phase::HenyeyGreenstein(0.5)), vec![]);
        let world = ReferenceWorld::new(&s, 0);
        let opts = ReferenceOptions::default();
        let mut crossings = 0;
        for target in [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.5, 2.0, -2.0),
            DVec3::new(-1.0, -4.0, -1.0),
            DVec3::new(0.2, 5.0, -2.0),
        ] {
            let dir = (target - world.eye).normalize();
            let ds = ds_of(&world, dir);
            let (a, b) = cone_interval(&world, dir, ds).unwrap_or_else(|| panic!("ray to {target} misses the cone"));
            crossings += (a > 0.0) as usize + (b < ds) as usize;
            let h = (world.eye - world.light).cross(dir).length();
            assert!(h > 0.5, "the midpoint rule needs the light away from the ray (h = {h})");
            let got = world.in_scattering(world.eye, dir, ds, &opts);
            let want = midpoint(&world, dir, a, b, 1_000_000);
            // 1e-7 relative: each bisected edge is off by ≤ 1e-10·ds, which changes the integral
            // by ≤ 1e-10·ds·max(f) ≲ 1e-8 of it; the midpoint rule and the quadrature are
            // accurate to ~1e-9 (light ≥ 0.5 m from these rays).
            assert_rel(got, want, 1e-7, &format!("target {target}"));
        }
        // The rays must really cross the cone's surface.
        assert!(crossings >= 4, "{crossings}");
    }

    #[test]
    fn tiny_cone_sliver_is_not_missed() {
        // A 1° spot crossed side-on: the ray is inside it for ~0.3 m of ~33 m, between two of
        // only 4 samples 11 m apart. The analytic cone crossings added as samples must find it.
        let light = Light {
            kind: LightKind::Spot { target: Vec3::new(0.0, -10.0, 0.0), cutoff_deg: 1.0 },
            position: Vec3::new(0.0, 8.0, 0.0),
            intensity: Vec3::ONE,
            shadow_map_size: 512,
        };
        let s = scene(light, medium(Vec3::ZERO, Vec3::splat(0.1), Phase::Isotropic), vec![]);
        let world = ReferenceWorld::new(&s, 0);
        let dir = (DVec3::new(0.0, 0.0, 0.0) - world.eye).normalize();
        let ds = ds_of(&world, dir);
        // None of the 4 evenly spaced samples is in the cone: only the hints can find it.
        assert!((0..4).all(|i| !world.lit(world.eye + ds * i as f64 / 3.0 * dir)));
        let lit = world.lit_intervals(world.eye, dir, ds, 4);
        assert_eq!(lit.len(), 1, "{lit:?}");
        let (a, b) = cone_interval(&world, dir, ds).unwrap();
        // Bisection resolution 1e-10·ds, plus rounding.
        assert!((lit[0].0 - a).abs() < 2e-10 * ds && (lit[0].1 - b).abs() < 2e-10 * ds, "{lit:?} vs {a} {b}");
    }

    #[test]
    fn surface_radiance_and_composite() {
        let light_pos = Vec3::new(0.0, 5.0, 0.0);
        let occluder =
            object("plate", box_mesh(Vec3::new(-1.5, 2.0, -0.5), Vec3::new(-0.5, 2.1, 0.5)), Vec3::ZERO, true);
        let mut s = scene(
            point_light(light_pos),
            medium(Vec3::splat(0.01), Vec3::new(0.02, 0.03, 0.04), Phase::Isotropic),
            vec![occluder],
        );
        s.camera.position = Vec3::new(0.5, 10.0, 0.0);
        s.camera.target = Vec3::new(1.0, 0.0, 0.0);
        let world = ReferenceWorld::new(&s, 0);
        let opts = ReferenceOptions::default();
        // Straight down onto the floor (y = −20) at (0.5, −20, 0): normal up, the light 0.5 m
        // to the side of the vertical.
        let px = world.trace(DVec3::NEG_Y, &opts);
        // Rounding only (an axis-aligned ray against an axis-aligned floor).
        assert!((px.distance - 30.0).abs() < 1e-12, "{}", px.distance);
        let r = (0.25f64 + 625.0).sqrt();
        let cos = 25.0 / r;
        for c in 0..3 {
            let albedo = [0.8f32, 0.6, 0.4][c] as f64;
            let want =
                albedo / std::f64::consts::PI * world.intensity[c] / (r * r) * cos * (-world.sigma_t[c] * r).exp();
            // Rounding only (a handful of operations, and ds off by ≤ 1e-12): 1e-12.
            assert!((px.surface[c] - want).abs() <= 1e-12 * want, "{} vs {want}", px.surface[c]);
            let l = px.surface[c] * (-world.sigma_t[c] * 30.0).exp() + px.lsctr[c];
            // The same two operations: rounding only.
            assert!((px.radiance[c] - l).abs() <= 1e-15 * l);
        }
        // A floor point in the plate's shadow: Ls = 0 exactly, and the shadow shortens Lsctr
        // compared with the same ray without the plate.
        let p = DVec3::new(-25.0 / 2.95, -20.0, 0.0); // light→plate centre line, continued to the floor
        let dir = (p - world.eye).normalize();
        let shadowed = world.trace(dir, &opts);
        assert_eq!(shadowed.surface, [0.0; 3]);
        assert!(shadowed.radiance[0] > 0.0);
    }

    #[test]
    fn camera_rays_follow_the_convention() {
        let s = scene(point_light(Vec3::ZERO), medium(Vec3::ZERO, Vec3::splat(0.1), Phase::Isotropic), vec![]);
        let world = ReferenceWorld::new(&s, 0);
        let f = (s.camera.target - s.camera.position).as_dvec3().normalize();
        // Odd sizes: the centre pixel's ray is the view direction (up to rounding).
        assert!((world.camera_dir([5, 3], [2, 1]) - f).length() < 1e-15);
        // Top-left pixel of a 4×2 image: NDC (−0.75, 0.5).
        let r = f.cross(DVec3::Y).normalize();
        let u = r.cross(f);
        let th = (50.0f64.to_radians() / 2.0).tan();
        let want = (f - 0.75 * th * 2.0 * r + 0.5 * th * u).normalize();
        assert!((world.camera_dir([4, 2], [0, 0]) - want).length() < 1e-15);
        // Top-left is up and to the left.
        let d = world.camera_dir([4, 2], [0, 0]);
        assert!(d.dot(r) < 0.0 && d.dot(u) > 0.0);
    }

    #[test]
    fn boundary_mask_marks_only_the_shadow_edge() {
        // Oblique light over a floor that itself casts shadows (the case that would mark every
        // lit pixel without the slide onto the tangent plane), a plate casting a shadow on it.
        let light_pos = Vec3::new(-6.0, 0.0, 0.0);
        let floor =
            object("floor", box_mesh(Vec3::new(-20.0, -4.0, -20.0), Vec3::new(20.0, -3.0, 20.0)), Vec3::ZERO, true);
        let plate =
            object("plate", box_mesh(Vec3::new(-4.0, -2.0, -10.0), Vec3::new(-3.9, -1.0, 10.0)), Vec3::ZERO, true);
        let mut light = point_light(light_pos);
        light.shadow_map_size = 256;
        let s = scene(light, medium(Vec3::ZERO, Vec3::splat(0.01), Phase::Isotropic), vec![floor, plate]);
        let world = ReferenceWorld::new(&s, 0);
        let opts = ReferenceOptions::default();
        let l = world.light;
        // Shadow of the plate's edges on the floor y = −3: x where the line from the light over
        // the plate's top (y = −1, x = −3.9) and bottom (y = −2, x = −4) reaches y = −3.
        let edge_near = l.x + (-4.0 - l.x) * (l.y + 3.0) / (l.y + 2.0); // front bottom edge → x = −3
        let edge_far = l.x + (-3.9 - l.x) * (l.y + 3.0) / (l.y + 1.0); // back top edge → x = 0.3
        let n = DVec3::Y;
        let mask = |x: f64| world.near_shadow_boundary(DVec3::new(x, -3.0, 0.0), n, &opts);
        let width = |x: f64| 2.0 * (DVec3::new(x, -3.0, 0.0) - l).length() / 256.0;
        for edge in [edge_near, edge_far] {
            // On the edge: marked.
            assert!(mask(edge), "edge {edge}");
            // 2 texels on the floor are 2·width/cos(incidence) ≥ 2·width: 1.5 widths away is
            // still within reach on either side...
            assert!(mask(edge + 1.5 * width(edge)) && mask(edge - 1.5 * width(edge)));
        }
        // ...and well away from the edges (> 0.8 m), lit or shadowed, unmarked, although the floor
        // is lit obliquely (incidence up to 76°, a 2-texel footprint up to 2/cos ≈ 8 texel widths
        // ≈ 0.8 m long at x = 6).
        for x in [-5.0, -1.5, 3.0, 6.0] {
            assert!((x - edge_near).abs() > 0.8 && (x - edge_far).abs() > 0.8);
            assert!(!mask(x), "x = {x}");
        }
        assert!(!world.lit(DVec3::new(-1.5, -3.0, 0.0)));
        assert!(world.lit(DVec3::new(2.0, -3.0, 0.0)));
    }

    #[test]
    fn rendered_image_matches_single_pixels() {
        let ball = object("ball", sphere_mesh(1.0, 32, 16), Vec3::new(0.0, 1.0, 0.0), true);
        let mut light = point_light(Vec3::new(1.0, 5.0, 0.0));
        light.shadow_map_size = 128;
        let s = scene(light, medium(Vec3::splat(0.01), Vec3::splat(0.05), Phase::HenyeyGreenstein(0.2)), vec![ball]);
        let opts = ReferenceOptions { visibility_samples: 32, boundary_texels: 2.0 };
        let image = render_reference(&s, 0, [12, 7], &opts);
        assert_eq!(image.distance.len(), 84);
        let world = ReferenceWorld::new(&s, 0);
        for (x, y) in [(0, 0), (11, 6), (5, 3), (7, 2)] {
            // Exact: the same deterministic computation, whichever thread ran it.
            assert_eq!(image.pixel(x, y), world.pixel([12, 7], [x, y], &opts));
        }
        // A closed room: every ray hits something.
        assert!(image.distance.iter().all(|d| d.is_finite()));
        assert!(image.radiance.iter().all(|c| c.iter().all(|v| v.is_finite() && *v >= 0.0)));
    }

    /// Timing of a 96×54 reference image of the built-in dragon scene (48k-triangle dragon,
    /// spot light, pillars). Ignored by default (seconds of CPU); run with
    /// `cargo test --release -p crepuscular --lib reference_timing -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn reference_timing_dragon_96x54() {
        let scene = crate::scene::builtin::resolve_scene("dragon").expect("built-in dragon scene");
        let start = std::time::Instant::now();
        let world = ReferenceWorld::new(&scene, 0);
        let prep = start.elapsed().as_secs_f64();
        let image = world.render([96, 54], &ReferenceOptions::default());
        let total = start.elapsed().as_secs_f64();
        let marked = image.near_shadow_boundary.iter().filter(|b| **b).count();
        eprintln!(
            "dragon 96x54: {} triangles, BVH {prep:.3} s, total {total:.2} s on {} threads; {marked} of {} pixels near a shadow boundary",
            scene.triangle_count(),
            std::thread::available_parallelism().map_or(1, |n| n.get()),
            image.distance.len()
        );
        assert!(image.distance.iter().all(|d| d.is_finite()));
    }
}
