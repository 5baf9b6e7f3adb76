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
        lights: vec![light.into()],
        medium,
        timeline: Timeline { fps: 30.0, frames: 1 },
        render: RenderSettings { march_step: 0.1, max_samples: 512, exposure: 1.0 },
        objects: all,
    }
}

fn point_light(position: Vec3) -> Light {
    Light {
        kind: LightKind::Point,
        position,
        intensity: Vec3::new(10.0, 20.0, 5.0),
        shadow_map_size: 1024,
        volumetric: true,
    }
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
            *acc += world.sigma_s[c] * rho * world.intensity[c] / (d * d) * (-world.sigma_t[c] * (d + x)).exp() * dx;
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
    let s =
        scene(point_light(Vec3::new(1.0, 2.0, -3.0)), medium(Vec3::ZERO, Vec3::splat(sigma), Phase::Isotropic), vec![]);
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
        let want: [f64; 3] =
            std::array::from_fn(|k| ss[k] * world.intensity[k] / (4.0 * std::f64::consts::PI) * (a - st[k] * (b + c)));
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
        volumetric: true,
    };
    let s = scene(light, medium(Vec3::splat(0.03), Vec3::new(0.04, 0.06, 0.08), Phase::HenyeyGreenstein(0.5)), vec![]);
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
        volumetric: true,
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
    let occluder = object("plate", box_mesh(Vec3::new(-1.5, 2.0, -0.5), Vec3::new(-0.5, 2.1, 0.5)), Vec3::ZERO, true);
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
        let want = albedo / std::f64::consts::PI * world.intensity[c] / (r * r) * cos * (-world.sigma_t[c] * r).exp();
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
    let floor = object("floor", box_mesh(Vec3::new(-20.0, -4.0, -20.0), Vec3::new(20.0, -3.0, 20.0)), Vec3::ZERO, true);
    let plate = object("plate", box_mesh(Vec3::new(-4.0, -2.0, -10.0), Vec3::new(-3.9, -1.0, 10.0)), Vec3::ZERO, true);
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
