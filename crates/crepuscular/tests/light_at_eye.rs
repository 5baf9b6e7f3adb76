//! A light at the eye (issue 24, item 16): a point light at the camera position, a spot light
//! there pointing where the camera looks (a flashlight carried by the camera), the same lights
//! 1e-4 m off the eye, and a point light in view half a metre ahead, so that some rays pass
//! within its radius. Along a ray through a point light `d = |x − c|` and Eq. 1's
//! `∫ e^{−σt(d+x)}/d² dx` diverges; every method and the CPU reference take a point or spot
//! light to be a ball of radius `LIGHT_RADIUS` (`light::NEAR`, 2 cm) inside which the medium
//! scatters none of its light (docs/ALGORITHM.md, "A light at the eye"). Each method must be
//! finite and agree with the f64 reference integrated by that definition, within the bounds of
//! the tests that check it on ordinary scenes: analytic against the reference with the
//! renderer's own shadow map (`analytic_vs_reference.rs`, 0.5 %), naive against the exact
//! reference (`naive_vs_reference.rs`, 2 %), hybrid and adaptive against the exact reference
//! at hybrid's bound (`hybrid_vs_naive.rs`, 1 %). And the answer must be continuous: 1e-4 m
//! off the eye gives nearly the image at the eye.

mod common;

use crepuscular::physics::reference::{ReferenceOptions, ReferenceWorld, LIGHT_RADIUS};
use crepuscular::renderer::{Method, RenderOptions, Renderer};
use crepuscular::scene::shapes::Shape;
use crepuscular::scene::{Camera, Light, Medium, Object, Scene, Transform};
use crepuscular::Base;
use glam::Vec3;

/// Small: the naive march below takes ~50,000 samples per ray.
const SIZE: [u32; 2] = [64, 36];
const EYE: Vec3 = Vec3::new(0.0, 1.5, 4.5);
const TARGET: Vec3 = Vec3::new(0.0, 1.0, 0.0);
/// March step of naive and of hybrid's marched cells. With the light at the eye the integrand
/// starts at `1/R²` where the ray leaves the light's ball and falls as `1/x²`: its scale is
/// R = 2 cm, not the scene's, so a jittered march's error is about `dx/R` times a quarter (the
/// per-pixel jitter's mean offset against the slope) plus up to a half (the cell holding the
/// ball's edge): 0.2 mm gives ~0.4 %, under naive's 2 % bound with room for the rest.
const FINE_STEP: f32 = 0.0002;
/// Enough cells for the room's longest ray (about 9.5 m) at `FINE_STEP`.
const MAX_SAMPLES: u32 = 65536;

/// The room of `naive_vs_reference.rs` (8 × 4 × 10 m, walls casting no shadows) with its sphere
/// and box, seen from `EYE`, lit by `light`.
fn scene(light: Light) -> Scene {
    let camera = Camera::look_at(EYE, TARGET, 60.0, SIZE);
    let medium = Medium::isotropic(Vec3::new(0.02, 0.03, 0.04), Vec3::new(0.10, 0.12, 0.15));
    let turned = Transform::new(Vec3::new(0.9, 0.6, -0.8), Vec3::new(0.0, 30.0, 0.0), 1.0);
    Scene::new("light-at-eye", camera, light, medium)
        .with_object(common::walls(Vec3::new(8.0, 4.0, 10.0)))
        .with_object(
            Object::new("sphere", Shape::Sphere { radius: 0.5, segments: 64, rings: 32 })
                .with_albedo(Vec3::new(0.8, 0.4, 0.3))
                .at(Vec3::new(-0.9, 1.8, 0.3)),
        )
        .with_object(
            Object::new("box", Shape::Box { size: Vec3::new(0.6, 1.2, 0.6) })
                .with_albedo(Vec3::new(0.3, 0.6, 0.8))
                .with_transform(turned),
        )
}

fn point_at(position: Vec3) -> Light {
    Light::point(position, Vec3::splat(20.0))
}

/// A flashlight at `position` pointing where the camera looks (25° half-angle).
fn spot_at(position: Vec3) -> Light {
    Light::spot(position, position + (TARGET - EYE), 25.0, Vec3::splat(30.0))
}

/// Σ|gpu − ref| / Σ ref over the pixels and channels: the mean relative error of `Lsctr`.
fn relative_l1(gpu: &[[f32; 3]], reference: &[[f64; 3]]) -> f64 {
    let (mut err, mut sum) = (0.0, 0.0);
    for (g, r) in gpu.iter().zip(reference) {
        for c in 0..3 {
            err += (g[c] as f64 - r[c]).abs();
            sum += r[c].abs();
        }
    }
    err / sum
}

fn as_f32(v: &[[f64; 3]]) -> Vec<[f32; 3]> {
    v.iter().map(|p| p.map(|c| c as f32)).collect()
}

/// `Lsctr` of `scene` by `method` (with `base` for adaptive) after `frames` frames (adaptive's
/// second frame reuses the first's pixels), and the renderer.
fn lsctr(
    ctx: &crepuscular::gpu::GpuContext,
    scene: &Scene,
    method: Method,
    base: Base,
    frames: u32,
) -> (Vec<[f32; 3]>, Renderer) {
    let options = RenderOptions {
        base,
        march_step: Some(FINE_STEP),
        max_samples: Some(MAX_SAMPLES),
        ..RenderOptions::new(SIZE, method)
    };
    let mut r = Renderer::new(ctx, scene, options).unwrap();
    for frame in 0..frames {
        r.render(ctx, scene, frame).unwrap();
    }
    (r.read_lsctr(ctx).unwrap(), r)
}

/// The reference along the pixels' rays over the GPU's `ds` (sky rays to infinity), in parallel.
fn reference(world: &ReferenceWorld, surface: &[[f32; 4]], samples: u32) -> Vec<[f64; 3]> {
    let options = ReferenceOptions { visibility_samples: samples, ..Default::default() };
    let rays: Vec<_> = (0..SIZE[1])
        .flat_map(|y| (0..SIZE[0]).map(move |x| [x, y]))
        .map(|p| {
            let ds = surface[(p[1] * SIZE[0] + p[0]) as usize][3] as f64;
            (world.camera_dir(SIZE, p), if ds >= 1e38 { f64::INFINITY } else { ds })
        })
        .collect();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let chunk = rays.len().div_ceil(threads);
    std::thread::scope(|s| {
        let parts: Vec<_> = rays
            .chunks(chunk)
            .map(|part| {
                s.spawn(|| {
                    part.iter()
                        .map(
                            |&(dir, ds)| {
                                if ds > 0.0 {
                                    world.in_scattering(world.eye(), dir, ds, &options)
                                } else {
                                    [0.0; 3]
                                }
                            },
                        )
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        parts.into_iter().flat_map(|p| p.join().unwrap()).collect()
    })
}

/// What one scene gave: each method's image, the exact and the shadow-map references.
struct Case {
    analytic: Vec<[f32; 3]>,
    naive: Vec<[f32; 3]>,
    exact: Vec<[f64; 3]>,
    shadow_map: Vec<[f64; 3]>,
    /// The surface pass's `(Ls, ds)`: the rays' ends.
    surface: Vec<[f32; 4]>,
}

fn check(ctx: &crepuscular::gpu::GpuContext, label: &str, light: Light) -> Case {
    let scene = scene(light);
    let (analytic, renderer) = lsctr(ctx, &scene, Method::Analytic, Base::Hybrid, 1);
    let surface = renderer.read_surface(ctx).unwrap();
    let map = renderer.read_shadow_map_visibility(ctx).unwrap();
    let world = ReferenceWorld::new(&scene, 0);
    // 2048 samples: 5 mm apart on the longest ray, finer than any shadow here (the exact
    // reference), and 4096 with the shadow map, as analytic_vs_reference.rs (rays crossing a few
    // hundred texels).
    let exact = reference(&world, &surface, 2048);
    let shadow_map = reference(&world.clone().with_shadow_map(map), &surface, 4096);
    // Sensitivity: a ball of twice the radius must be told apart by far more than any bound.
    let wider = reference(&world.clone().with_light_radius(2.0 * LIGHT_RADIUS), &surface, 2048);
    let mut images = vec![("analytic", analytic.clone(), &shadow_map, 0.005)];
    let naive = lsctr(ctx, &scene, Method::Naive, Base::Hybrid, 1).0;
    images.push(("naive", naive.clone(), &exact, 0.02));
    images.push(("hybrid", lsctr(ctx, &scene, Method::Hybrid, Base::Hybrid, 1).0, &exact, 0.01));
    images.push(("adaptive", lsctr(ctx, &scene, Method::Adaptive, Base::Hybrid, 2).0, &exact, 0.01));
    images.push((
        "adaptive --base analytic",
        lsctr(ctx, &scene, Method::Adaptive, Base::Analytic, 2).0,
        &shadow_map,
        0.005,
    ));
    assert!(exact.iter().flatten().all(|v| v.is_finite()), "{label}: the reference is not finite");
    let e_wider = relative_l1(&as_f32(&wider), &exact);
    let lit = exact.iter().filter(|p| p[0] > 0.1).count();
    let (eye, light) = (world.eye(), world.light_position());
    let through = (0..SIZE[1])
        .flat_map(|y| (0..SIZE[0]).map(move |x| [x, y]))
        .filter(|&p| (eye - light).cross(world.camera_dir(SIZE, p)).length() < LIGHT_RADIUS)
        .count();
    eprintln!(
        "{label}: {through} rays pass within the light's radius, {lit} of {} pixels over 0.1; a ball of twice the radius would be {:.1} % off",
        exact.len(),
        e_wider * 100.0
    );
    let errors: Vec<(f64, usize)> = images
        .iter()
        .map(|(method, image, reference, bound)| {
            let bad = image.iter().flatten().filter(|v| !v.is_finite()).count();
            let e = relative_l1(image, reference);
            eprintln!(
                "{label}, {method}: Lsctr mean relative error {:.2e} (bound {bound}), {bad} non-finite values",
                e
            );
            (e, bad)
        })
        .collect();
    assert!(lit > exact.len() / 10, "{label}: only {lit} pixels with in-scattering over 0.1");
    assert!(through > 0, "{label}: no ray passes within the light's radius");
    // Sensitivity: the definition must matter far more than the bounds: a ball of twice the
    // radius is more than five times the strictest bound (0.5 %) off (measured 51 % with the
    // light at the eye, where Lsctr ≈ σs·I0/(4π R) from the ball's edge; 3.6 % half a metre
    // ahead, where a few rays pass through it).
    assert!(e_wider > 0.025, "{label}: the light's radius changes Lsctr by only {e_wider}");
    for ((method, _, _, bound), (e, bad)) in images.iter().zip(errors) {
        assert_eq!(bad, 0, "{label}, {method}: {bad} non-finite values");
        // The bounds, per method, are those of the test that checks it on ordinary scenes (the
        // module docs): what they cover is unchanged here (the F table and f32 set-up for
        // analytic; the march step, here FINE_STEP against the 2 cm scale, for naive; the shadow
        // map against exact visibility at shaft edges for hybrid), and the quadrature near the
        // light (airlight.wgsl, ln s: 2e-7 relative in f64 over the cases it takes) adds nothing
        // measurable.
        assert!(e < *bound, "{label}, {method}: Lsctr error {:.4} %", e * 100.0);
    }
    Case { analytic, naive, exact, shadow_map, surface }
}

/// The WGSL's light radius is the reference's (the shaders hold it as a literal).
#[test]
fn the_shaders_light_radius_is_the_references() {
    let source = include_str!("../src/shaders/common.wgsl");
    let line =
        source.lines().find(|l| l.starts_with("const LIGHT_RADIUS: f32 = ")).expect("LIGHT_RADIUS in common.wgsl");
    let value: f64 = line.trim_start_matches("const LIGHT_RADIUS: f32 = ").trim_end_matches(';').parse().unwrap();
    assert_eq!(value as f32, LIGHT_RADIUS as f32);
    assert_eq!(LIGHT_RADIUS as f32, crepuscular::renderer::CAMERA_NEAR);
}

#[test]
fn a_point_light_at_the_eye_matches_the_reference_and_is_continuous() {
    let ctx = common::gpu();
    let at = check(&ctx, "point at the eye", point_at(EYE));
    let off = check(&ctx, "point 1e-4 m off the eye", point_at(EYE + Vec3::new(1e-4, 0.0, 0.0)));
    continuity("point", point_at, &at, &off);
    // The reference's own two forms agree: at the eye (h = 0) it integrates in plain x, 1e-9 m
    // off (h ≤ 1e-9, EYE.x = 0 holds it exactly in f32) in the angle β. They differ by the
    // offset's 1e-9/R = 5e-8 and the quadrature's 1e-9 tolerance.
    let nearly = scene(point_at(EYE + Vec3::new(1e-9, 0.0, 0.0)));
    assert_ne!(nearly.lights[0].light.position, EYE);
    let e = relative_l1(&as_f32(&reference(&ReferenceWorld::new(&nearly, 0), &at.surface, 2048)), &at.exact);
    eprintln!("point: the reference 1e-9 m off against at the eye: {e:.2e}");
    // 1e-6: the f32 rounding of the compared values (6e-8) and the above, with margin.
    assert!(e < 1e-6, "the reference's forms differ by {e}");
}

#[test]
fn a_spot_light_at_the_eye_matches_the_reference_and_is_continuous() {
    let ctx = common::gpu();
    let at = check(&ctx, "spot at the eye", spot_at(EYE));
    let off = check(&ctx, "spot 1e-4 m off the eye", spot_at(EYE + Vec3::new(1e-4, 0.0, 0.0)));
    continuity("spot", spot_at, &at, &off);
}

/// Rays passing within the light's radius of a light in view (half a metre ahead: pixels 1.6 cm
/// apart there): the ball is cut out of them, the others are as they were.
#[test]
fn rays_through_a_lights_ball_in_view_match_the_reference() {
    let ctx = common::gpu();
    let ahead = EYE + 0.5 * (TARGET - EYE).normalize() + Vec3::new(0.004, 0.003, 0.0);
    check(&ctx, "point half a metre ahead", point_at(ahead));
}

/// Continuity in the light's position: moving the light by ε moves where each ray leaves its ball
/// by at most ε (`Lsctr` from there ≈ σs·I0/(4π R): a change of order ε/R = 0.5 % at 1e-4 m),
/// and a spot's apex with it, which moves the rays near the cone's edge in or out over their
/// first `ε/δ` metres (δ their angle to the cone). Both vanish with ε: the reference at
/// ε = 1e-5 m must be under a fifth as far from the eye's as at 1e-4 m (linear: a tenth), and the
/// images 1e-4 m off as close to those at the eye as the references are (within the methods'
/// own errors, measured above). Before, the eye gave NaN and ±inf, and 1e-4 m off about 1/ε.
fn continuity(label: &str, light: fn(Vec3) -> Light, at: &Case, off: &Case) {
    let near = reference(&ReferenceWorld::new(&scene(light(EYE + Vec3::new(1e-5, 0.0, 0.0))), 0), &at.surface, 2048);
    let e_near = relative_l1(&as_f32(&near), &at.exact);
    let e_reference = relative_l1(&as_f32(&off.exact), &at.exact);
    let e_shadow_map = relative_l1(&as_f32(&off.shadow_map), &at.shadow_map);
    let e_analytic = relative_l1(&off.analytic, &at.analytic.iter().map(|p| p.map(f64::from)).collect::<Vec<_>>());
    let e_naive = relative_l1(&off.naive, &at.naive.iter().map(|p| p.map(f64::from)).collect::<Vec<_>>());
    eprintln!(
        "{label}: 1e-4 m off against at the eye: reference {e_reference:.2e} (1e-5 m off: {e_near:.2e}), shadow-map reference {e_shadow_map:.2e}, analytic {e_analytic:.2e}, naive {e_naive:.2e}"
    );
    assert!(e_near < 0.2 * e_reference, "{label}: the reference moves by {e_near} at 1e-5 m, {e_reference} at 1e-4 m");
    // 2 %: measured 1.3 % for the spot (the cone's edge), 1e-5 for the point.
    assert!(e_reference < 0.02, "{label}: the reference moves by {e_reference} for 1e-4 m");
    // Each image is as close as its reference, give or take the method's own error against
    // it: analytic's (above, ≤ 1e-6 here) with margin, naive's jittered march (0.26 %), whose
    // cell holding the ball's edge changes as the edge moves.
    assert!(
        (e_analytic - e_shadow_map).abs() < 5e-4,
        "{label}: analytic moves by {e_analytic}, its reference by {e_shadow_map}"
    );
    assert!((e_naive - e_reference).abs() < 5e-3, "{label}: naive moves by {e_naive}, its reference by {e_reference}");
}
