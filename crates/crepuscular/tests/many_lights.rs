//! Many lights: every method's `Lsctr` over several lights is the sum of its single-light
//! renders (single scattering is linear in its source term); a light that only lights surfaces
//! adds nothing; the exact mask stays bit-exact with lights and objects moving and with lights
//! added and removed mid-run through the handle API, and a light that does not change costs
//! no recompute.

mod common;
#[path = "common/hosted.rs"]
mod hosted;

use crepuscular::compare::compare_bits;
use crepuscular::gpu::GpuContext;
use crepuscular::renderer::{Base, Method, RenderOptions, Renderer};
use crepuscular::scene::shapes::Shape;
use crepuscular::scene::{Camera, Light, Medium, Motion, Object, Scene, SceneLight};
use crepuscular::{MaskKind, Precision, Reuse, ScatterScale, Settings, ShadowFilter};
use glam::Vec3;
use hosted::frame;
use hosted::host::{self, Host};

const SIZE: [u32; 2] = [128, 72];

/// Two spots (warm and cold), a point lamp, a non-volumetric fill light and, when `sun`, moonlight
/// through the fog box; each lamp lighting its own part of the room.
fn lights(sun: bool) -> Vec<Light> {
    let mut lights = vec![
        Light::spot(Vec3::new(-3.5, 4.2, -2.0), Vec3::new(-2.5, 0.0, -1.0), 30.0, Vec3::new(60.0, 40.0, 20.0)),
        Light::spot(Vec3::new(3.0, 4.2, -1.5), Vec3::new(2.0, 0.0, 0.0), 25.0, Vec3::new(20.0, 35.0, 60.0))
            .with_shadow_map_size(512),
        Light::point(Vec3::new(0.5, 3.5, -3.0), Vec3::splat(15.0)),
        Light::point(Vec3::new(0.0, 2.0, 3.0), Vec3::splat(5.0)).not_volumetric(),
    ];
    if sun {
        lights.push(Light::directional(Vec3::new(0.4, -0.8, -0.45).normalize(), Vec3::new(0.3, 0.35, 0.5)));
    }
    lights
}

/// A 10 × 5 × 12 m room of fog (a fog box around the room when `bounded`) lit by `lights`, with
/// pillars and a sphere and a knot moving through the cones.
fn room(lights: &[Light], bounded: bool) -> Scene {
    let camera = Camera::look_at(Vec3::new(0.0, 1.8, 5.0), Vec3::new(0.0, 1.6, -1.0), 70.0, SIZE);
    let mut medium = Medium::isotropic(Vec3::splat(0.02), Vec3::splat(0.15));
    if bounded {
        medium = medium.in_box(Vec3::new(-5.0, 0.0, -6.0), Vec3::new(5.0, 5.0, 6.0));
    }
    let knot = Shape::TorusKnot { p: 2, q: 3, radius: 0.5, tube_radius: 0.15, segments: 96, sides: 12 };
    let centre = Vec3::new(-2.5, 1.8, -1.2);
    let mut scene = Scene::new("many-lights", camera, lights[0].clone(), medium)
        .with_march_step(0.08)
        .with_object(common::walls(Vec3::new(10.0, 5.0, 12.0)))
        .with_object(
            Object::new("pillar", Shape::Box { size: Vec3::new(0.3, 5.0, 0.3) }).at(Vec3::new(-1.5, 2.5, -2.5)),
        )
        .with_object(Object::new("pillar", Shape::Box { size: Vec3::new(0.3, 5.0, 0.3) }).at(Vec3::new(1.8, 2.5, -1.0)))
        .with_object(
            Object::new("ball", Shape::Sphere { radius: 0.4, segments: 24, rings: 12 })
                .at(Vec3::new(1.0, 1.5, -0.5))
                .moving(Motion::Linear { velocity: Vec3::new(1.5, 0.0, 0.0), duration_s: 1.0 }),
        )
        .with_object(Object::new("knot", knot).at(centre).moving(Motion::Spin {
            axis: Vec3::new(0.3, 1.0, 0.2).normalize(),
            deg_per_s: 180.0,
            pivot: centre,
        }));
    scene.lights = lights.iter().cloned().map(SceneLight::from).collect();
    scene
}

/// The methods compared, with whether each needs the open (unbounded, sunless) room: froxel takes
/// neither a fog box nor a directional light.
fn methods() -> Vec<(&'static str, RenderOptions, bool)> {
    let o = |method| RenderOptions::new(SIZE, method);
    let adaptive = |base| RenderOptions {
        base,
        mask: MaskKind::Exact,
        precision: Some(Precision::Coarse),
        reuse: Reuse::Never,
        fallback_coverage: 2.0,
        ..o(Method::Adaptive)
    };
    vec![
        ("naive", o(Method::Naive), false),
        ("raymarch", o(Method::Raymarch), false),
        ("hybrid", o(Method::Hybrid), false),
        ("analytic", o(Method::Analytic), false),
        ("adaptive over hybrid", adaptive(Base::Hybrid), false),
        ("adaptive over analytic", adaptive(Base::Analytic), false),
        ("froxel", o(Method::Froxel), true),
    ]
}

/// `Lsctr` (full resolution, rgb) of frames `frames` of `scene` under `options`, one image per frame.
fn render(ctx: &GpuContext, scene: &Scene, options: RenderOptions, frames: std::ops::Range<u32>) -> Vec<Vec<[f32; 3]>> {
    let mut r = Renderer::new(ctx, scene, options).unwrap();
    frames
        .map(|k| {
            r.render(ctx, scene, k).unwrap();
            r.read_lsctr(ctx).unwrap()
        })
        .collect()
}

/// Σ|a − b| / Σ|b| over every channel.
fn mean_relative(a: &[[f32; 3]], b: &[[f64; 3]]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (p, q) in a.iter().zip(b) {
        for c in 0..3 {
            num += (p[c] as f64 - q[c]).abs();
            den += q[c].abs();
        }
    }
    num / den
}

#[test]
fn every_method_sums_its_single_light_renders() {
    let ctx = common::gpu();
    let frames = 0..3;
    for (name, options, open) in methods() {
        let all = lights(!open);
        let scene = room(&all, !open);
        let together = render(&ctx, &scene, options, frames.clone());
        let mut sum = vec![vec![[0.0f64; 3]; (SIZE[0] * SIZE[1]) as usize]; frames.len()];
        let mut totals = Vec::new();
        for light in all.iter().filter(|l| l.volumetric) {
            let alone = render(&ctx, &room(std::slice::from_ref(light), !open), options, frames.clone());
            let mut total = 0.0;
            for (s, a) in sum.iter_mut().zip(&alone) {
                for (s, a) in s.iter_mut().zip(a) {
                    for c in 0..3 {
                        s[c] += a[c] as f64;
                        total += a[c] as f64;
                    }
                }
            }
            totals.push(total);
        }
        // Every light is a visible part of the total: the comparison would notice one left out.
        let whole: f64 = totals.iter().sum();
        for (i, t) in totals.iter().enumerate() {
            assert!(t / whole > 0.01, "{name}: light {i} carries only {:.3} % of the in-scattering", 100.0 * t / whole);
        }
        for (k, (t, s)) in together.iter().zip(&sum).enumerate() {
            let e = mean_relative(t, s);
            eprintln!("{name}, frame {k}: {} lights against the sum of their single renders: {e:.2e}", totals.len());
            // f32 sums of the same per-light values in another order: rounding, ~1e-7.
            assert!(e <= 1e-5, "{name}, frame {k}: mean relative {e:.2e} from the sum of the single-light renders");
        }
    }
}

#[test]
fn culling_each_light_to_its_rectangle_changes_no_bit() {
    let ctx = common::gpu();
    for (name, options, open) in methods() {
        let scene = room(&lights(!open), !open);
        for scale in [1, 2] {
            let options = RenderOptions { scatter_scale: ScatterScale::from_divisor(scale).unwrap(), ..options };
            let culled = render(&ctx, &scene, options, 0..3);
            let whole = render(&ctx, &scene, RenderOptions { cull_lights: false, ..options }, 0..3);
            for (k, (a, b)) in culled.iter().zip(&whole).enumerate() {
                assert!(b.iter().flatten().any(|&v| v > 0.0), "{name}: no in-scattering");
                assert_eq!(compare_bits(a, b).differing, 0, "{name} scale {scale}, frame {k}: culling changed Lsctr");
            }
        }
    }
    // The lamps do cull: a narrow spot high in a corner is scattered over a small rectangle.
    let narrow = Light::spot(Vec3::new(-4.0, 4.5, -5.0), Vec3::new(-4.0, 0.0, -5.0), 10.0, Vec3::splat(50.0));
    let scene = room(&[narrow], true);
    let mut r = Renderer::new(&ctx, &scene, RenderOptions::new(SIZE, Method::Analytic)).unwrap();
    r.render(&ctx, &scene, 0).unwrap();
    let covered = r.light_cull_coverage()[0];
    eprintln!("a 10° spot in the corner: its rectangle covers {:.1} % of the grid", 100.0 * covered);
    assert!(covered < 0.35, "the corner spot's rectangle covers {:.1} % of the grid", 100.0 * covered);
}

#[test]
fn a_light_that_only_lights_surfaces_adds_no_in_scattering() {
    let ctx = common::gpu();
    let with = lights(true);
    let without: Vec<Light> = with.iter().filter(|l| l.volumetric).cloned().collect();
    assert!(without.len() < with.len());
    for (name, options, open) in methods().into_iter().filter(|m| !m.2) {
        let a = render(&ctx, &room(&with, !open), options, 0..2);
        let b = render(&ctx, &room(&without, !open), options, 0..2);
        for (k, (a, b)) in a.iter().zip(&b).enumerate() {
            assert_eq!(compare_bits(a, b).differing, 0, "{name}, frame {k}: the non-volumetric light changed Lsctr");
        }
    }
}

/// Adaptive (exact mask, reuse never) against the full recompute of every frame, both through
/// the harness: differing pixels of the scattering grid over all frames, and each reused
/// frame's per-light coverage and lights skipped.
fn exact_against_full(
    ctx: &GpuContext,
    scene: &Scene,
    base: Base,
    frames: std::ops::Range<u32>,
) -> (usize, Vec<Vec<f64>>, Vec<usize>) {
    let options = RenderOptions {
        base,
        mask: MaskKind::Exact,
        reuse: Reuse::Never,
        fallback_coverage: 2.0,
        ..RenderOptions::new(SIZE, Method::Adaptive)
    };
    let mut adaptive = Renderer::new(ctx, scene, options).unwrap();
    let mut full = Renderer::new(ctx, scene, RenderOptions { reuse: Reuse::ALWAYS, ..options }).unwrap();
    let (mut differing, mut coverage, mut skipped) = (0, Vec::new(), Vec::new());
    for k in frames {
        let t = adaptive.render(ctx, scene, k).unwrap();
        full.render(ctx, scene, k).unwrap();
        if !t.full {
            coverage.push(t.light_coverage.clone());
            skipped.push(t.skipped_lights);
        }
        differing += compare_bits(&adaptive.read_scatter(ctx).unwrap(), &full.read_scatter(ctx).unwrap()).differing;
    }
    assert!(!coverage.is_empty(), "no frame reused anything: the test would prove nothing");
    (differing, coverage, skipped)
}

#[test]
fn the_exact_mask_is_bit_exact_with_lights_and_objects_moving() {
    let ctx = common::gpu();
    let mut scene = room(&lights(true), true);
    // The warm spot swings about a pivot above it, 30°/s (1° a frame).
    scene.lights[0].motion =
        Some(Motion::Spin { axis: Vec3::Z, deg_per_s: 30.0, pivot: scene.lights[0].light.position + Vec3::Y });
    for base in [Base::Hybrid, Base::Analytic] {
        let (differing, coverage, skipped) = exact_against_full(&ctx, &scene, base, 0..8);
        eprintln!("{base:?}: per-light coverage of the reused frames {coverage:.3?}, lights skipped {skipped:?}");
        assert_eq!(differing, 0, "{base:?}");
        // The swinging light is recomputed whole every frame; the others only where things move.
        for c in &coverage {
            assert_eq!(c[0], 1.0, "{base:?}: the moving light reused something");
            assert!(c[1..].iter().all(|&c| c < 0.6), "{base:?}: a static light recomputed most of the image: {c:?}");
        }
    }
}

#[test]
fn a_light_that_does_not_change_costs_no_recompute() {
    let ctx = common::gpu();
    // Nothing moves but the warm spot: every other light's mask is empty.
    let mut scene = room(&lights(true), true);
    for o in &mut scene.objects {
        o.motion = None;
    }
    scene.lights[0].motion =
        Some(Motion::Spin { axis: Vec3::Z, deg_per_s: 30.0, pivot: scene.lights[0].light.position + Vec3::Y });
    let (differing, coverage, skipped) = exact_against_full(&ctx, &scene, Base::Analytic, 0..5);
    assert_eq!(differing, 0);
    for c in &coverage {
        assert_eq!(c[0], 1.0);
        assert!(c[1..].iter().all(|&c| c == 0.0), "a light that did not change recomputed pixels: {c:?}");
    }
    // With nothing moving, the spot and the point lamp run no mask at all (the sun, whose map
    // covers the whole box, always masks).
    assert!(skipped.iter().all(|&n| n == 2), "lights skipped per reused frame: {skipped:?}");
}

#[test]
fn lights_added_and_removed_mid_run_keep_reuse_bit_exact() {
    let ctx = common::gpu();
    let scene = host::scene(SIZE);
    let adaptive = Settings {
        mask: MaskKind::Exact,
        reuse: Reuse::Never,
        fallback_coverage: 2.0,
        ..host::settings(&scene, Method::Adaptive)
    };
    let full = Settings { reuse: Reuse::ALWAYS, ..adaptive };
    let hdr = wgpu::TextureFormat::Rgba32Float;
    let mut a = Host::new(&ctx.device, &ctx.queue, scene.clone(), SIZE, hdr, adaptive).unwrap();
    let mut b = Host::new(&ctx.device, &ctx.queue, scene.clone(), SIZE, hdr, full).unwrap();
    let first = scene.lights[0].light.clone();
    let second = Light { position: first.position + Vec3::new(2.0, 0.0, 1.0), ..first.clone() };
    let third = Light::point(Vec3::new(0.5, 3.0, 0.0), Vec3::splat(8.0));
    let mut added = [None, None];
    let mut reused = 0;
    for k in 0..10 {
        match k {
            2 => {
                for (slot, host) in added.iter_mut().zip([&mut a, &mut b]) {
                    *slot = Some(host.volumetrics.add_light(second.clone()).unwrap());
                }
            }
            4 => {
                a.volumetrics.add_light(third.clone()).unwrap();
                b.volumetrics.add_light(third.clone()).unwrap();
            }
            6 => {
                a.volumetrics.remove_light(added[0].unwrap()).unwrap();
                b.volumetrics.remove_light(added[1].unwrap()).unwrap();
            }
            _ => {}
        }
        // The first light moves a little every other frame (its own full recompute).
        if k % 2 == 1 {
            let moved = Light { position: first.position + Vec3::new(0.02 * k as f32, 0.0, 0.0), ..first.clone() };
            a.volumetrics.set_light(a.lights[0], moved.clone()).unwrap();
            b.volumetrics.set_light(b.lights[0], moved).unwrap();
        }
        let (la, _, ta) = frame(&ctx, &mut a, k);
        let (lb, _, tb) = frame(&ctx, &mut b, k);
        assert!(tb.full);
        reused += usize::from(!ta.full);
        assert!(lb.iter().flatten().any(|&v| v > 0.0), "frame {k}: no in-scattering");
        assert_eq!(compare_bits(&la, &lb).differing, 0, "frame {k}: reuse differs from the full recompute");
        assert_eq!(a.volumetrics.light_count(), b.volumetrics.light_count());
    }
    assert!(reused >= 5, "only {reused} frames reused anything");
    // A removed light's handle is refused by name.
    let e = a.volumetrics.remove_light(added[0].unwrap()).unwrap_err().to_string();
    assert!(e.contains("light handle") && e.contains("was removed"), "{e}");
    ctx.take_uncaptured().unwrap();
}

/// `Lsctr` of `options` on frame 0 of `scene` at 64 × 36, and the CPU f64 reference over the
/// same rays with each light's own shadow map read back (the reference of several lights is the
/// sum of each light's): the mean relative error.
fn against_reference(ctx: &GpuContext, scene: &Scene, options: RenderOptions) -> f64 {
    use crepuscular::physics::reference::{ReferenceOptions, ReferenceWorld};
    let size = options.size;
    let mut renderer = Renderer::new(ctx, scene, options).unwrap();
    renderer.render(ctx, scene, 0).unwrap();
    let lsctr = renderer.read_lsctr(ctx).unwrap();
    let surface = renderer.read_surface(ctx).unwrap();
    let first = ReferenceWorld::new(scene, 0);
    // Samples per ray before bisection, as analytic_vs_reference.rs takes them.
    let reference_options = ReferenceOptions { visibility_samples: 4096, ..Default::default() };
    let mut reference = vec![[0.0f64; 3]; lsctr.len()];
    for i in 0..scene.lights.len() {
        let map = renderer.read_light_shadow_map_visibility(ctx, i).unwrap();
        let world = if i == 0 { first.clone() } else { first.relit(scene, 0, i) }.with_shadow_map(map);
        for (k, r) in reference.iter_mut().enumerate() {
            let p = [k as u32 % size[0], k as u32 / size[0]];
            let ds = surface[k][3] as f64;
            let ds = if ds >= 1e38 { f64::INFINITY } else { ds };
            let v = world.in_scattering(world.eye(), world.camera_dir(size, p), ds, &reference_options);
            for c in 0..3 {
                r[c] += v[c];
            }
        }
    }
    mean_relative(&lsctr, &reference)
}

#[test]
fn analytic_over_many_lights_matches_the_f64_reference_and_naive_converges_to_it() {
    let ctx = common::gpu();
    let size = [64, 36];
    let mut scene = room(&lights(true), true);
    scene.camera.size = size;
    let analytic =
        RenderOptions { shadow_filter: Some(ShadowFilter::Hard), ..RenderOptions::new(size, Method::Analytic) };
    let e = against_reference(&ctx, &scene, analytic);
    eprintln!(
        "analytic, {} lights: mean relative error against the f64 reference {:.3} %",
        scene.lights.len(),
        100.0 * e
    );
    // The bound: the analytic method's own error (airlight table, f32) is below it.
    assert!(e <= 5e-3, "analytic: {:.3} % from the reference", 100.0 * e);
    let naive = |step: f32| RenderOptions {
        march_step: Some(step),
        max_samples: Some(65536),
        shadow_filter: Some(ShadowFilter::Hard),
        ..RenderOptions::new(size, Method::Naive)
    };
    let errors: Vec<f64> = [0.2, 0.05, 0.0125].iter().map(|&s| against_reference(&ctx, &scene, naive(s))).collect();
    eprintln!(
        "naive at march steps 0.2, 0.05, 0.0125 m: {:.3?} %",
        errors.iter().map(|e| 100.0 * e).collect::<Vec<_>>()
    );
    // A finer march is closer to the exact integral (a quarter of the step each time).
    assert!(errors[0] > errors[1] && errors[1] > errors[2], "naive does not converge: {errors:?}");
    assert!(errors[2] < 0.02, "naive at 1.25 cm still {:.2} % off", 100.0 * errors[2]);
}
