//! GPU `naive` against the CPU f64 reference integrator (exact ray-cast visibility, adaptive
//! quadrature) on small scenes with a sphere and a box as occluders, for a spot and a point light.

mod common;

use crepuscular::physics::reference::{render_reference, ReferenceOptions};
use crepuscular::renderer::{Method, RenderOptions, Renderer};
use crepuscular::scene::builtin::resolve_scene;
use crepuscular::scene::shapes::Shape;
use crepuscular::scene::{Camera, FogBox, Light, Medium, Object, Scene, Transform};
use glam::Vec3;

const SIZE: [u32; 2] = [96, 54];

/// An 8 × 4 × 10 m room (its walls cast no shadows) with a sphere at `sphere` and a box.
fn scene(light: Light, sphere: Vec3, bounds: Option<FogBox>) -> Scene {
    let camera = Camera::look_at(Vec3::new(0.0, 1.5, 4.5), Vec3::new(0.0, 1.0, 0.0), 60.0, SIZE);
    let medium = Medium { bounds, ..Medium::isotropic(Vec3::new(0.02, 0.03, 0.04), Vec3::new(0.10, 0.12, 0.15)) };
    let turned = Transform::new(Vec3::new(0.9, 0.6, -0.8), Vec3::new(0.0, 30.0, 0.0), 1.0);
    Scene::new("test-scene", camera, light, medium)
        // Fine steps: the quadrature error of the jittered march is then far below the bound.
        .with_march_step(0.01)
        .with_object(common::walls(Vec3::new(8.0, 4.0, 10.0)))
        .with_object(
            Object::new("sphere", Shape::Sphere { radius: 0.5, segments: 64, rings: 32 })
                .with_albedo(Vec3::new(0.8, 0.4, 0.3))
                .at(sphere),
        )
        .with_object(
            Object::new("box", Shape::Box { size: Vec3::new(0.6, 1.2, 0.6) })
                .with_albedo(Vec3::new(0.3, 0.6, 0.8))
                .with_transform(turned),
        )
}

/// Relative L1 error Σ|gpu − ref| / Σ|ref| over the pixels kept and all three channels.
fn relative_l1(gpu: &[[f32; 3]], reference: &[[f64; 3]], keep: &[bool]) -> f64 {
    let (mut err, mut sum) = (0.0, 0.0);
    for ((g, r), k) in gpu.iter().zip(reference).zip(keep) {
        if *k {
            for c in 0..3 {
                err += (g[c] as f64 - r[c]).abs();
                sum += r[c].abs();
            }
        }
    }
    err / sum
}

fn check(light: Light, sphere: Vec3, bounds: Option<FogBox>, label: &str) {
    let ctx = common::gpu();
    let scene = scene(light, sphere, bounds);
    let mut renderer = Renderer::new(&ctx, &scene, RenderOptions::new(SIZE, Method::Naive)).unwrap();
    renderer.render(&ctx, &scene, 0).unwrap();
    let lsctr = renderer.read_lsctr(&ctx).unwrap();
    let radiance = renderer.read_radiance(&ctx).unwrap();
    let reference = render_reference(&scene, 0, SIZE, &ReferenceOptions::default());

    // Pixels whose surface point lies within two shadow-map texels of a shadow boundary are
    // where a shadow map legitimately differs from exact visibility (texel quantisation, PCF,
    // depth bias); they are excluded from the radiance bound, and only there.
    let keep: Vec<bool> = reference.near_shadow_boundary.iter().map(|b| !b).collect();
    let excluded = keep.iter().filter(|k| !**k).count() as f64 / keep.len() as f64;
    let all = vec![true; keep.len()];
    let e_lsctr_all = relative_l1(&lsctr, &reference.lsctr, &all);
    let e_lsctr = relative_l1(&lsctr, &reference.lsctr, &keep);
    let e_radiance = relative_l1(&radiance, &reference.radiance, &keep);
    eprintln!(
        "{label}: Lsctr rel. L1 {:.4} % (all pixels {:.4} %), radiance {:.4} %, excluded {:.1} % of pixels",
        e_lsctr * 100.0,
        e_lsctr_all * 100.0,
        e_radiance * 100.0,
        excluded * 100.0
    );
    // 2 %: the bound. Expected error sources: shadow-map quantisation of the shafts'
    // edges (one 1024² texel ≈ 2 mm at 2 m), the jittered 1 cm march, f32 arithmetic.
    assert!(e_lsctr < 0.02, "{label}: Lsctr error {e_lsctr}");
    assert!(e_radiance < 0.02, "{label}: radiance error {e_radiance}");
    // The exclusion must stay a thin band around shadow edges, or the bound would mean little.
    assert!(excluded < 0.10, "{label}: {excluded} of pixels excluded");
    // The scene must actually have shadows in view and in the medium, or the test proves little.
    // Sensitivity: the same comparison against a reference without shadows (occluders made
    // non-casting) must fail the bound by far, so the bound can tell a missing shadow.
    let mut unshadowed = scene.clone();
    for o in &mut unshadowed.objects {
        o.casts_shadows = false;
    }
    let no_shadow = render_reference(&unshadowed, 0, SIZE, &ReferenceOptions::default());
    let e_no_shadow = relative_l1(&lsctr, &no_shadow.lsctr, &all);
    eprintln!("{label}: against an unshadowed reference the Lsctr error would be {:.2} %", e_no_shadow * 100.0);
    assert!(e_no_shadow > 0.05, "{label}: the scene's shadows barely change Lsctr ({e_no_shadow})");
    if bounds.is_some() {
        // The fog box must matter: against the same scene filling all space the error is large.
        let mut everywhere = scene.clone();
        everywhere.medium.bounds = None;
        let unbounded = render_reference(&everywhere, 0, SIZE, &ReferenceOptions::default());
        let e_unbounded = relative_l1(&lsctr, &unbounded.lsctr, &all);
        eprintln!("{label}: against the unbounded medium's reference the error would be {:.2} %", e_unbounded * 100.0);
        assert!(e_unbounded > 0.10, "{label}: the fog box barely changes Lsctr ({e_unbounded})");
    }
    let lit = reference.surface.iter().filter(|s| s[0] > 0.0).count();
    assert!(lit > keep.len() / 4 && lit < keep.len() * 19 / 20, "{label}: {lit} lit pixels of {}", keep.len());
}

#[test]
fn naive_matches_cpu_reference_spot_light() {
    let light = Light::spot(Vec3::new(-2.6, 3.0, 0.6), Vec3::new(0.0, 0.6, -0.4), 40.0, Vec3::splat(30.0));
    check(light, Vec3::new(-1.7, 2.3, 0.2), None, "spot");
}

#[test]
fn naive_matches_cpu_reference_point_light() {
    check(Light::point(Vec3::new(-0.2, 2.2, 0.0), Vec3::splat(20.0)), Vec3::new(-0.9, 1.8, 0.3), None, "point");
}

fn spot() -> Light {
    Light::spot(Vec3::new(-2.6, 3.0, 0.6), Vec3::new(0.0, 0.6, -0.4), 40.0, Vec3::splat(30.0))
}

fn point() -> Light {
    Light::point(Vec3::new(-0.2, 2.2, 0.0), Vec3::splat(20.0))
}

/// A fog box that leaves the spot light outside it (its path is attenuated only over its part
/// inside) and cuts the camera rays on both sides (the eye at z = 4.5 is outside too).
const BOX_WITHOUT_THE_LIGHT: FogBox = FogBox { min: Vec3::new(-2.0, 0.0, -3.0), max: Vec3::new(2.5, 2.6, 2.0) };
/// A fog box around the point light, with the eye outside it.
const BOX_WITH_THE_LIGHT: FogBox = FogBox { min: Vec3::new(-3.0, 0.5, -3.5), max: Vec3::new(2.0, 3.5, 1.5) };

#[test]
fn naive_matches_cpu_reference_spot_light_in_a_fog_box() {
    check(spot(), Vec3::new(-1.7, 2.3, 0.2), Some(BOX_WITHOUT_THE_LIGHT), "spot, fog box");
}

#[test]
fn naive_matches_cpu_reference_point_light_in_a_fog_box() {
    check(point(), Vec3::new(-0.9, 1.8, 0.3), Some(BOX_WITH_THE_LIGHT), "point, fog box");
}

/// An open scene: a ground plate, a sphere and a box under the sky, so that the rays above the
/// horizon hit nothing and are integrated to infinity (unbounded medium) or to where they leave
/// the fog box.
fn open_scene(light: Light, bounds: Option<FogBox>) -> Scene {
    let camera = Camera::look_at(Vec3::new(0.0, 1.0, 5.0), Vec3::new(0.0, 1.6, 0.0), 60.0, SIZE);
    let medium = Medium { bounds, ..Medium::isotropic(Vec3::new(0.02, 0.03, 0.04), Vec3::new(0.10, 0.12, 0.15)) };
    let turned = Transform::new(Vec3::new(0.9, 0.6, -0.8), Vec3::new(0.0, 30.0, 0.0), 1.0);
    Scene::new("open-scene", camera, light, medium)
        // Sky rays are long (to an optical depth of 9.2: 77 m here): enough samples for 1 cm steps.
        .with_march_step(0.01)
        .with_max_samples(8192)
        .with_object(Object::new("ground", Shape::Plane { size: [6.0, 8.0] }).with_albedo(Vec3::splat(0.6)))
        .with_object(
            Object::new("sphere", Shape::Sphere { radius: 0.5, segments: 64, rings: 32 })
                .with_albedo(Vec3::new(0.8, 0.4, 0.3))
                .at(Vec3::new(-0.6, 1.9, 0.0)),
        )
        .with_object(
            Object::new("box", Shape::Box { size: Vec3::new(0.6, 1.2, 0.6) })
                .with_albedo(Vec3::new(0.3, 0.6, 0.8))
                .with_transform(turned),
        )
}

fn check_open(light: Light, bounds: Option<FogBox>, label: &str) {
    let ctx = common::gpu();
    let scene = open_scene(light, bounds);
    let mut renderer = Renderer::new(&ctx, &scene, RenderOptions::new(SIZE, Method::Naive)).unwrap();
    renderer.render(&ctx, &scene, 0).unwrap();
    let lsctr = renderer.read_lsctr(&ctx).unwrap();
    let radiance = renderer.read_radiance(&ctx).unwrap();
    // Sky rays cross 77 m: denser visibility samples so the shadows are not stepped over.
    let options = ReferenceOptions { visibility_samples: 2048, ..ReferenceOptions::default() };
    let reference = render_reference(&scene, 0, SIZE, &options);
    let sky: Vec<bool> = reference.distance.iter().map(|d| d.is_infinite()).collect();
    let sky_fraction = sky.iter().filter(|s| **s).count() as f64 / sky.len() as f64;
    let keep: Vec<bool> = reference.near_shadow_boundary.iter().map(|b| !b).collect();
    let all = vec![true; keep.len()];
    let e_lsctr = relative_l1(&lsctr, &reference.lsctr, &all);
    let e_sky = relative_l1(&lsctr, &reference.lsctr, &sky);
    let e_radiance = relative_l1(&radiance, &reference.radiance, &keep);
    eprintln!(
        "{label}: sky {:.1} % of pixels; Lsctr rel. L1 {:.4} % (sky pixels alone {:.4} %), radiance {:.4} %",
        sky_fraction * 100.0,
        e_lsctr * 100.0,
        e_sky * 100.0,
        e_radiance * 100.0
    );
    // The scene must be open: a good part of the image is sky.
    assert!(sky_fraction > 0.2 && sky_fraction < 0.9, "{label}: sky fraction {sky_fraction}");
    // 2 %: the bound, as for the closed scenes.
    assert!(e_lsctr < 0.02, "{label}: Lsctr error {e_lsctr}");
    assert!(e_sky < 0.02, "{label}: sky Lsctr error {e_sky}");
    assert!(e_radiance < 0.02, "{label}: radiance error {e_radiance}");
    // Sensitivity: the sky's in-scattering is a real part of the image (before, sky pixels were
    // black): zeroing it must fail the bound by far.
    let no_sky: Vec<[f32; 3]> = lsctr.iter().zip(&sky).map(|(l, s)| if *s { [0.0; 3] } else { *l }).collect();
    let e_no_sky = relative_l1(&no_sky, &reference.lsctr, &all);
    eprintln!("{label}: with black sky pixels the error would be {:.2} %", e_no_sky * 100.0);
    assert!(e_no_sky > 0.10, "{label}: {e_no_sky}");
}

#[test]
fn naive_matches_cpu_reference_in_an_open_scene() {
    check_open(Light::point(Vec3::new(-0.2, 2.6, -0.5), Vec3::splat(20.0)), None, "open, point, unbounded");
}

#[test]
fn naive_matches_cpu_reference_in_an_open_scene_with_a_fog_box() {
    let fog = FogBox { min: Vec3::new(-3.0, 0.0, -4.0), max: Vec3::new(3.0, 3.5, 2.5) };
    check_open(spot(), Some(fog), "open, spot, fog box");
}

/// The built-in `sun-hall` (a directional light through four windows into a fog box) at a
/// frame where the wind wheel and the sign are in the shafts.
#[test]
fn naive_matches_cpu_reference_directional_light_sun_hall() {
    let ctx = common::gpu();
    let scene = resolve_scene("sun-hall").unwrap();
    let frame = 30;
    // 2 cm steps (the scene's own 8 cm are for speed): the march's quadrature error then stays
    // far below the bound.
    let options = RenderOptions { march_step: Some(0.02), ..RenderOptions::new(SIZE, Method::Naive) };
    let mut renderer = Renderer::new(&ctx, &scene, options).unwrap();
    renderer.render(&ctx, &scene, frame).unwrap();
    let lsctr = renderer.read_lsctr(&ctx).unwrap();
    let radiance = renderer.read_radiance(&ctx).unwrap();
    let reference = render_reference(&scene, frame, SIZE, &ReferenceOptions::default());
    let keep: Vec<bool> = reference.near_shadow_boundary.iter().map(|b| !b).collect();
    let all = vec![true; keep.len()];
    let excluded = keep.iter().filter(|k| !**k).count() as f64 / keep.len() as f64;
    let e_lsctr = relative_l1(&lsctr, &reference.lsctr, &all);
    let e_radiance = relative_l1(&radiance, &reference.radiance, &keep);
    eprintln!(
        "sun-hall: Lsctr rel. L1 {:.4} %, radiance {:.4} % (excluded {:.1} % of pixels near shadow edges)",
        e_lsctr * 100.0,
        e_radiance * 100.0,
        excluded * 100.0
    );
    // 2 %: the bound; the shafts' edges are quantised by the 2048² orthographic map
    // (one texel ≈ 1 cm over the 14 m it covers).
    assert!(e_lsctr < 0.02, "Lsctr error {e_lsctr}");
    assert!(e_radiance < 0.02, "radiance error {e_radiance}");
    assert!(excluded < 0.10, "{excluded} of pixels excluded");
    // Sensitivity: the shafts are what the image is made of. Against the reference with the
    // wall, wheel and sign casting no shadows the error is large, and so it is against the
    // reference of another frame (the wheel and the sign moved).
    let mut unshadowed = scene.clone();
    for o in &mut unshadowed.objects {
        o.casts_shadows = false;
    }
    let open = render_reference(&unshadowed, frame, SIZE, &ReferenceOptions::default());
    let e_open = relative_l1(&lsctr, &open.lsctr, &all);
    let moved = render_reference(&scene, frame + 8, SIZE, &ReferenceOptions::default());
    let e_moved = relative_l1(&lsctr, &moved.lsctr, &all);
    eprintln!(
        "sun-hall: against an unshadowed reference {:.2} %, against frame {} {:.2} %",
        e_open * 100.0,
        frame + 8,
        e_moved * 100.0
    );
    assert!(e_open > 0.5, "{e_open}");
    assert!(e_moved > 0.02, "the moving objects barely change Lsctr ({e_moved})");
}
