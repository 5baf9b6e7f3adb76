//! GPU `naive` against the CPU f64 reference integrator (exact ray-cast visibility, adaptive
//! quadrature) on small scenes with a sphere and a box as occluders, for a spot and a point light.

mod common;

use crepuscular::physics::reference::{render_reference, ReferenceOptions};
use crepuscular::renderer::{Method, RenderOptions, Renderer};
use crepuscular::scene::shapes::Shape;
use crepuscular::scene::{Camera, Light, Medium, Object, Scene, Transform};
use glam::Vec3;

const SIZE: [u32; 2] = [96, 54];

/// An 8 × 4 × 10 m room (its walls cast no shadows) with a sphere at `sphere` and a box.
fn scene(light: Light, sphere: Vec3) -> Scene {
    let camera = Camera::look_at(Vec3::new(0.0, 1.5, 4.5), Vec3::new(0.0, 1.0, 0.0), 60.0, SIZE);
    let medium = Medium::isotropic(Vec3::new(0.02, 0.03, 0.04), Vec3::new(0.10, 0.12, 0.15));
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

fn check(light: Light, sphere: Vec3, label: &str) {
    let ctx = common::gpu();
    let scene = scene(light, sphere);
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
    let lit = reference.surface.iter().filter(|s| s[0] > 0.0).count();
    assert!(lit > keep.len() / 4 && lit < keep.len() * 19 / 20, "{label}: {lit} lit pixels of {}", keep.len());
}

#[test]
fn naive_matches_cpu_reference_spot_light() {
    let light = Light::spot(Vec3::new(-2.6, 3.0, 0.6), Vec3::new(0.0, 0.6, -0.4), 40.0, Vec3::splat(30.0));
    check(light, Vec3::new(-1.7, 2.3, 0.2), "spot");
}

#[test]
fn naive_matches_cpu_reference_point_light() {
    check(Light::point(Vec3::new(-0.2, 2.2, 0.0), Vec3::splat(20.0)), Vec3::new(-0.9, 1.8, 0.3), "point");
}
