//! The analytic method (exact over the shadow map) against the CPU f64 reference integrator
//! made to use the very same visibility: the renderer's own shadow map read back, hard depth
//! comparison with the same texel and bias conventions
//! ([`ReferenceWorld::with_shadow_map`]), along the same camera rays over the GPU's `ds`. What
//! is left in the difference is the analytic method's own error (the airlight table, `f32`),
//! not the shadow map's discretisation: on every built-in scene, spot and point lights, at
//! scatter scales 1, 2 and 4. Then against `naive` as its march step shrinks: the gap falls
//! toward the shadow map's filtering difference (naive's 2×2 PCF against the hard comparison).

mod common;

use crepuscular::physics::reference::{ReferenceOptions, ReferenceWorld, ShadowMapVisibility};
use crepuscular::renderer::{Method, RenderOptions, Renderer, ScatterScale};
use crepuscular::scene::builtin::{resolve_scene, BUILTIN_SCENES, THESIS_SCENES};
use crepuscular::scene::Scene;

/// Small, to keep CI time sane (the reference walks 4096 visibility samples per ray).
const SIZE: [u32; 2] = [64, 36];
/// The reference's visibility samples per ray before bisection: at 64 × 36 pixels a ray
/// crosses a few hundred shadow-map texels, so transitions closer than a sample apart are
/// rare (missed ones would count against the analytic method).
const SAMPLES: u32 = 4096;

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

struct Frame {
    /// `Lsctr` on the scattering grid.
    lsctr: Vec<[f32; 3]>,
    /// The reference over the same rays with the renderer's shadow map.
    reference: Vec<[f64; 3]>,
    /// The reference with every texel lit (no shadows at all).
    unshadowed: Vec<[f64; 3]>,
}

/// Renders frame 0 of `scene` by `analytic` at `scale`, and the reference with its shadow map
/// along the rays of the scattering grid's pixels (`common.wgsl`'s `scatter_pixel`).
fn render(ctx: &crepuscular::gpu::GpuContext, scene: &Scene, scale: ScatterScale) -> Frame {
    let options = RenderOptions { scatter_scale: scale, ..RenderOptions::new(SIZE, Method::Analytic) };
    let mut renderer = Renderer::new(ctx, scene, options).unwrap();
    renderer.render(ctx, scene, 0).unwrap();
    let lsctr = renderer.read_scatter(ctx).unwrap();
    let surface = renderer.read_surface(ctx).unwrap();
    let map = renderer.read_shadow_map_visibility(ctx).unwrap();
    assert_eq!(map.clip_from_world.len(), map.depth.len());
    let lit_map = ShadowMapVisibility { depth: map.depth.iter().map(|d| vec![1.0; d.len()]).collect(), ..map.clone() };
    let world = ReferenceWorld::new(scene, 0);
    let options = ReferenceOptions { visibility_samples: SAMPLES, ..Default::default() };
    let [gw, gh] = renderer.scatter_size();
    let s = scale.divisor();
    let rays: Vec<_> = (0..gh)
        .flat_map(|y| (0..gw).map(move |x| [(x * s + s / 2).min(SIZE[0] - 1), (y * s + s / 2).min(SIZE[1] - 1)]))
        .map(|p| (world.camera_dir(SIZE, p), surface[(p[1] * SIZE[0] + p[0]) as usize][3] as f64))
        .collect();
    let integrate = |world: &ReferenceWorld| -> Vec<[f64; 3]> {
        rays.iter()
            .map(|&(dir, ds)| if ds > 0.0 { world.in_scattering(world.eye(), dir, ds, &options) } else { [0.0; 3] })
            .collect()
    };
    let unshadowed = integrate(&world.clone().with_shadow_map(lit_map));
    let reference = integrate(&world.with_shadow_map(map));
    Frame { lsctr, reference, unshadowed }
}

#[test]
fn analytic_matches_the_shadow_map_reference_on_every_builtin_scene() {
    let ctx = common::gpu();
    // The thesis's six scenes; the others (sun-hall: a directional light in a fog box) are
    // refused by the analytic method with a named error, checked here so the list cannot
    // silently shrink.
    for &(name, _) in &BUILTIN_SCENES[THESIS_SCENES..] {
        let scene = resolve_scene(name).unwrap();
        let refused = Renderer::supports(&scene, Method::Analytic).unwrap_err().to_string();
        assert!(refused.contains("analytic method does not support"), "{name}: {refused}");
    }
    for &(name, _) in &BUILTIN_SCENES[..THESIS_SCENES] {
        let scene = resolve_scene(name).unwrap();
        let scales: &[ScatterScale] =
            if name == "dragon" || name == "buddha" { &ScatterScale::ALL } else { &[ScatterScale::Full] };
        for &scale in scales {
            let f = render(&ctx, &scene, scale);
            let e = relative_l1(&f.lsctr, &f.reference);
            let e_unshadowed = relative_l1(&f.lsctr, &f.unshadowed);
            eprintln!(
                "{name} scale {}: Lsctr mean relative error {:.4} % (against an unshadowed reference {:.2} %)",
                scale.divisor(),
                e * 100.0,
                e_unshadowed * 100.0
            );
            // 0.5 %: the bound. Error sources left: the airlight F table (1e-3 relative
            // bound, 1.4e-4 measured), f32 ray set-up and transition roots.
            assert!(e < 0.005, "{name} scale {}: Lsctr error {e}", scale.divisor());
            // Sensitivity: the shadows must matter far more than the bound, or it proves little.
            assert!(e_unshadowed > 0.05, "{name}: shadows change Lsctr by only {e_unshadowed}");
        }
    }
}

/// Against `naive` as its march step shrinks: naive's quadrature error falls with the step, so
/// its gap to analytic (which has no step) must fall too, toward what is left between them at
/// any step: naive's 2×2 PCF lookup against the hard comparison at shaft edges.
#[test]
fn naive_approaches_analytic_as_its_step_shrinks() {
    let ctx = common::gpu();
    let scene = resolve_scene("dragon").unwrap();
    let lsctr = |method, step: Option<f32>| {
        let options = RenderOptions { march_step: step, max_samples: Some(65536), ..RenderOptions::new(SIZE, method) };
        let mut r = Renderer::new(&ctx, &scene, options).unwrap();
        r.render(&ctx, &scene, 0).unwrap();
        r.read_lsctr(&ctx).unwrap()
    };
    let analytic = lsctr(Method::Analytic, None);
    let as_f64 = |v: &[[f32; 3]]| -> Vec<[f64; 3]> { v.iter().map(|p| p.map(f64::from)).collect() };
    let reference = as_f64(&analytic);
    let steps = [0.32, 0.08, 0.02, 0.005];
    let gaps: Vec<f64> = steps.iter().map(|&s| relative_l1(&lsctr(Method::Naive, Some(s)), &reference)).collect();
    for (s, g) in steps.iter().zip(&gaps) {
        eprintln!("naive at {s} m: {:.3} % from analytic", g * 100.0);
    }
    // Each fourfold refinement must at least halve the gap (measured 3.3-5.3× on this image:
    // the jittered march's error falls with the step, the PCF floor below it does not).
    for k in 1..gaps.len() {
        assert!(gaps[k] < 0.5 * gaps[k - 1], "the gap went from {} to {} at step {}", gaps[k - 1], gaps[k], steps[k]);
    }
    // The floor: naive's 2×2 PCF against the hard comparison on the shaft edges of a 64×36
    // image, measured 0.067 % at 5 mm; 0.2 % leaves room for f32 rounding on other adapters.
    const FLOOR: f64 = 0.002;
    assert!(gaps[gaps.len() - 1] < FLOOR, "naive at the finest step is {} from analytic", gaps[gaps.len() - 1]);
}
