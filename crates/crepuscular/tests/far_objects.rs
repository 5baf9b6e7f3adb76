//! Depth precision for any scene the format accepts (issue 9): one object far away used to
//! stretch the camera's far plane until the inverse projection that reconstructed camera rays
//! lost all precision, and every pixel's in-scattering came out zero. The camera now uses
//! reversed Z with an infinite far plane and rays from a ray basis, so a distant object changes
//! nothing it should not: the in-scattering with a box 10⁶ m away equals the scene's without it.

mod common;

use std::path::Path;

use crepuscular::renderer::{Method, RenderOptions, Renderer};
use crepuscular::scene::file::parse_scene;
use crepuscular::scene::Scene;

const SIZE: [u32; 2] = [96, 54];

fn dragon_with(extra: &str) -> Scene {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scenes"));
    let text = std::fs::read_to_string(dir.join("dragon.toml")).unwrap() + extra;
    parse_scene(&text, &dir.join("dragon.toml")).unwrap()
}

fn far_box(distance: f64) -> String {
    format!(
        "\n[[object]]\nname = \"far\"\nmesh = {{ builtin = \"box\", size = [1.0, 1.0, 1.0] }}\ntransform = {{ translate = [{distance:e}, 0.0, {distance:e}] }}\n"
    )
}

fn lsctr(ctx: &crepuscular::gpu::GpuContext, scene: &Scene, method: Method) -> Vec<[f32; 3]> {
    let mut r = Renderer::new(ctx, scene, RenderOptions::new(SIZE, method)).unwrap();
    r.render(ctx, scene, 45).unwrap();
    r.read_lsctr(ctx).unwrap()
}

#[test]
fn a_far_away_object_changes_no_in_scattering() {
    let ctx = common::gpu();
    let base = dragon_with("");
    for method in [Method::Naive, Method::Hybrid] {
        let reference = lsctr(&ctx, &base, method);
        let total: f64 = reference.iter().map(|p| p[0] as f64).sum();
        assert!(total > 0.0);
        for distance in [1e4, 7e5] {
            let far = lsctr(&ctx, &dragon_with(&far_box(distance)), method);
            let nan = far.iter().flatten().filter(|v| !v.is_finite()).count();
            assert_eq!(nan, 0, "{method:?}, object at {distance:e} m: non-finite in-scattering");
            let err: f64 = far.iter().zip(&reference).map(|(a, b)| (a[0] - b[0]).abs() as f64).sum();
            eprintln!("{method:?}, object at {distance:e} m: relative L1 {:.2e}", err / total);
            // The far box is sub-pixel and outside the light's cone: only the light's depth
            // mapping may change (its far plane encloses the box), by float rounding of the
            // shadow-map depths (measured ≤ 2e-8 relative in the mean). 1e-4 leaves
            // rounding room and catches any lost shaft (the old failure was a relative L1 of 1).
            assert!(err / total < 1e-4, "{method:?}, object at {distance:e} m: relative L1 {}", err / total);
        }
    }
}
