//! The exact temporal mask makes reuse bit-exact: `adaptive --mask exact --reuse inf` against the
//! full recompute of every frame by the same path (all tiles), on every built-in scene and on
//! scenes built to break masks: fast rotation, objects entering and leaving the view and the
//! light's frustum, the eye inside a moving object's shadow volume, a point light; and the same
//! over the analytic method (`--base analytic`), whose mask tests its walk's comparisons.

mod common;

use crepuscular::compare::compare_bits;
use crepuscular::gpu::GpuContext;
use crepuscular::renderer::{Base, MaskedPass, Method, RenderOptions, Renderer};
use crepuscular::scene::builtin::{resolve_scene, BUILTIN_SCENES};
use crepuscular::scene::motion::Keyframe;
use crepuscular::scene::shapes::Shape;
use crepuscular::scene::{Camera, Light, Medium, Motion, Object, Scene};
use crepuscular::{MaskKind, Precision, Reuse, ScatterScale, ShadowFilter};
use glam::Vec3;

const SIZE: [u32; 2] = [128, 72];

/// Renders `frames` with reuse and with a full recompute; returns (differing pixels over all
/// frames, mean coverage of the reused frames).
fn check(ctx: &GpuContext, scene: &Scene, frames: std::ops::Range<u32>, scale: u32) -> (usize, f64) {
    check_with(
        ctx,
        scene,
        frames,
        RenderOptions { scatter_scale: ScatterScale::from_divisor(scale).unwrap(), ..exact_inf() },
    )
}

/// Over hybrid (the thesis's base; analytic's mask has tests of its own), exact mask, reuse
/// `inf`, fallback off, precision measured: the schedule tries the coarse precision, a finer
/// one where the coarser is the cheapest, and switches among them by cost (every precision is
/// checked on its own on the built-in scenes).
fn exact_inf() -> RenderOptions {
    RenderOptions {
        base: crepuscular::Base::Hybrid,
        mask: MaskKind::Exact,
        reuse: Reuse::Never,
        fallback_coverage: 2.0,
        ..RenderOptions::new(SIZE, Method::Adaptive)
    }
}

fn check_with(ctx: &GpuContext, scene: &Scene, frames: std::ops::Range<u32>, options: RenderOptions) -> (usize, f64) {
    let mut adaptive = Renderer::new(ctx, scene, options).unwrap();
    let mut full = Renderer::new(ctx, scene, RenderOptions { reuse: Reuse::ALWAYS, ..options }).unwrap();
    let (mut differing, mut coverage, mut reused) = (0, 0.0, 0);
    for k in frames {
        let t = adaptive.render(ctx, scene, k).unwrap();
        let f = full.render(ctx, scene, k).unwrap();
        assert!(f.full && f.coverage == 1.0);
        if !t.full {
            coverage += t.coverage;
            reused += 1;
        }
        let (a, b) = (adaptive.read_scatter(ctx).unwrap(), full.read_scatter(ctx).unwrap());
        differing += compare_bits(&a, &b).differing;
    }
    assert!(reused > 0, "no frame reused anything: the test would prove nothing");
    (differing, coverage / reused as f64)
}

#[test]
fn exact_mask_is_bit_exact_on_every_builtin_scene_at_every_precision() {
    let ctx = common::gpu();
    for (name, _) in BUILTIN_SCENES {
        let scene = resolve_scene(name).unwrap();
        for precision in Precision::ALL {
            let options = RenderOptions { precision: Some(precision), ..exact_inf() };
            let (differing, coverage) = check_with(&ctx, &scene, 40..48, options);
            eprintln!(
                "{name} {}: {differing} differing pixels, mean coverage {:.1} %",
                precision.name(),
                coverage * 100.0
            );
            // Bit-exact by construction: any difference is a bug, no tolerance.
            assert_eq!(differing, 0, "{name} {}", precision.name());
            // And the mask must actually skip work where little moves, or exactness would be
            // trivial (donuts-dragon and big-scene are built to cover most of the screen).
            if !matches!(name, "donuts-dragon" | "big-scene") {
                assert!(coverage < 0.8, "{name} {}: coverage {coverage}", precision.name());
            }
        }
    }
}

/// Mean over the reused frames of `frames` of (coverage of the exact mask, true change: the
/// fraction of pixels whose full recompute differs bit-wise from the previous frame's).
fn coverage_and_true_change(
    ctx: &GpuContext,
    scene: &Scene,
    frames: std::ops::Range<u32>,
    precision: Precision,
) -> (f64, f64) {
    let mut adaptive = Renderer::new(ctx, scene, RenderOptions { precision: Some(precision), ..exact_inf() }).unwrap();
    let mut full = Renderer::new(ctx, scene, RenderOptions { reuse: Reuse::ALWAYS, ..exact_inf() }).unwrap();
    let (mut coverage, mut change, mut reused) = (0.0, 0.0, 0);
    let mut previous: Option<Vec<[f32; 3]>> = None;
    for k in frames {
        let t = adaptive.render(ctx, scene, k).unwrap();
        full.render(ctx, scene, k).unwrap();
        let now = full.read_scatter(ctx).unwrap();
        if let (false, Some(p)) = (t.full, &previous) {
            let changed = compare_bits(p, &now).differing as f64 / now.len() as f64;
            // A bit-exact mask recomputes at least every pixel that changed.
            assert!(t.coverage >= changed, "frame {k}: coverage {} < true change {changed}", t.coverage);
            coverage += t.coverage;
            change += changed;
            reused += 1;
        }
        previous = Some(now);
    }
    assert!(reused > 0);
    (coverage / reused as f64, change / reused as f64)
}

#[test]
fn the_fine_exact_mask_covers_little_more_than_what_changes() {
    let ctx = common::gpu();
    for name in ["dragon", "bunny", "buddha"] {
        let scene = resolve_scene(name).unwrap();
        let (coverage, change) = coverage_and_true_change(&ctx, &scene, 40..50, Precision::Fine);
        let ratio = coverage / change;
        eprintln!("{name}: coverage {:.1} %, true change {:.1} %, ratio {ratio:.2}", coverage * 100.0, change * 100.0);
        let (runs, _) = coverage_and_true_change(&ctx, &scene, 40..50, Precision::Runs);
        eprintln!("{name}: runs precision coverage {:.1} %, ratio {:.2}", runs * 100.0, runs / change);
        // The bound (1.3× the true change). Measured 1.02×–1.04× here; the runs
        // precision (a flagged run of samples recomputes the pixel, no per-sample lookups)
        // measures 1.31×–1.69× (printed), so the bound tells the two apart.
        assert!(ratio <= 1.3, "{name}: coverage {coverage} is {ratio:.2}× the true change {change}");
    }
}

#[test]
fn exact_mask_is_bit_exact_at_reduced_scattering_resolution() {
    let ctx = common::gpu();
    let scene = resolve_scene("bunny").unwrap();
    let (differing, _) = check(&ctx, &scene, 30..38, 2);
    assert_eq!(differing, 0);
}

/// A 10 × 5 × 12 m room (its walls cast no shadows) with a pillar beside the light, and
/// `objects`.
fn room(light: Light, camera: Camera, objects: impl IntoIterator<Item = Object>) -> Scene {
    let medium = Medium::isotropic(Vec3::splat(0.02), Vec3::splat(0.2));
    let mut scene = Scene::new("temporal-test", camera, light, medium)
        .with_march_step(0.08)
        .with_object(common::walls(Vec3::new(10.0, 5.0, 12.0)))
        .with_object(
            Object::new("pillar", Shape::Box { size: Vec3::new(0.3, 5.0, 0.3) }).at(Vec3::new(-2.5, 2.5, -1.0)),
        );
    scene.objects.extend(objects);
    scene
}

fn camera(position: Vec3, target: Vec3) -> Camera {
    Camera::look_at(position, target, 60.0, SIZE)
}

fn default_camera() -> Camera {
    camera(Vec3::new(0.0, 1.8, 5.0), Vec3::new(0.0, 1.4, 0.0))
}

fn spot() -> Light {
    Light::spot(Vec3::new(-4.5, 2.5, -1.0), Vec3::new(1.0, 1.2, -0.5), 35.0, Vec3::splat(60.0))
}

fn point() -> Light {
    Light::point(Vec3::new(-1.0, 3.8, -0.5), Vec3::splat(40.0))
}

/// A torus knot with `segments` × `sides` spinning at `deg_per_s` about a tilted axis.
fn spinning_knot(segments: u32, sides: u32, deg_per_s: f32) -> Object {
    let centre = Vec3::new(-0.5, 1.5, -0.5);
    let shape = Shape::TorusKnot { p: 2, q: 3, radius: 0.8, tube_radius: 0.2, segments, sides };
    Object::new("knot", shape).at(centre).moving(Motion::Spin {
        axis: Vec3::new(0.3, 1.0, 0.2).normalize(),
        deg_per_s,
        pivot: centre,
    })
}

#[test]
fn exact_mask_is_bit_exact_under_fast_rotation() {
    let ctx = common::gpu();
    // A torus knot turning 720°/s about a tilted axis: 24° a frame, the thesis's worst case.
    for light in [spot(), point()] {
        let (differing, coverage) =
            check(&ctx, &room(light, default_camera(), [spinning_knot(256, 16, 720.0)]), 0..12, 1);
        eprintln!("fast rotation: {differing} differing, coverage {:.1} %", coverage * 100.0);
        assert_eq!(differing, 0);
    }
}

#[test]
fn exact_mask_is_bit_exact_for_objects_entering_and_leaving_view_and_light() {
    let ctx = common::gpu();
    // A sphere sweeping 4 m/s across the whole room: it leaves the spot cone and the view and
    // comes back; a box dropping through the top of the view.
    let objects = || {
        let ball = Object::new("ball", Shape::Sphere { radius: 0.5, segments: 32, rings: 16 })
            .at(Vec3::new(-4.0, 1.5, -0.5))
            .moving(Motion::Linear { velocity: Vec3::new(4.0, 0.0, 0.0), duration_s: 2.0 });
        let keys = [
            Keyframe { time_s: 0.0, translate: Vec3::new(1.0, 6.0, 0.0), rotate_deg: Vec3::ZERO },
            Keyframe { time_s: 0.5, translate: Vec3::new(1.0, 0.3, 0.0), rotate_deg: Vec3::new(0.0, 90.0, 0.0) },
        ];
        let crate_ = Object::new("crate", Shape::Box { size: Vec3::splat(0.6) })
            .at(Vec3::new(1.0, 6.0, 0.0))
            .moving(Motion::Keyframes(keys.to_vec()));
        [ball, crate_]
    };
    for light in [spot(), point()] {
        let (differing, _) = check(&ctx, &room(light, default_camera(), objects()), 0..30, 1);
        assert_eq!(differing, 0);
    }
}

#[test]
fn exact_mask_is_bit_exact_with_the_eye_in_a_moving_shadow_volume() {
    let ctx = common::gpu();
    // A slab passes between the spot light and the camera, putting the eye in its shadow.
    let camera = camera(Vec3::new(-2.0, 2.0, 3.0), Vec3::new(1.0, 1.2, -1.0));
    let slab = Object::new("slab", Shape::Box { size: Vec3::new(0.2, 2.0, 2.0) })
        .at(Vec3::new(-3.5, 2.0, -1.0))
        .moving(Motion::Linear { velocity: Vec3::new(0.0, 0.0, 3.0), duration_s: 1.5 });
    let light = Light::spot(Vec3::new(-4.5, 2.2, 1.0), Vec3::new(1.0, 1.5, 2.0), 40.0, Vec3::splat(60.0));
    let s = room(light, camera, [slab]);
    // Some frame has the eye in shadow, some not (else the test would not cover the case).
    let lit: Vec<bool> = (0..45)
        .map(|k| crepuscular::physics::reference::ReferenceWorld::new(&s, k).lit(s.camera.position.as_dvec3()))
        .collect();
    assert!(lit.iter().any(|l| *l) && lit.iter().any(|l| !*l), "{lit:?}");
    let (differing, _) = check(&ctx, &s, 0..45, 1);
    assert_eq!(differing, 0);
}

#[test]
fn the_stencil_tested_fragment_form_is_bit_exact_and_equals_the_tile_form() {
    let ctx = common::gpu();
    let scene = resolve_scene("dragon").unwrap();
    let stencil = RenderOptions { masked_pass: MaskedPass::Stencil, ..exact_inf() };
    let (differing, _) = check_with(&ctx, &scene, 40..48, stencil);
    assert_eq!(differing, 0);
    // Both forms compute each pixel with the same WGSL function on the same inputs.
    let mut a = Renderer::new(&ctx, &scene, stencil).unwrap();
    let mut b = Renderer::new(&ctx, &scene, exact_inf()).unwrap();
    for k in 40..44 {
        a.render(&ctx, &scene, k).unwrap();
        b.render(&ctx, &scene, k).unwrap();
        let (x, y) = (a.read_scatter(&ctx).unwrap(), b.read_scatter(&ctx).unwrap());
        let diff = compare_bits(&x, &y).differing;
        assert_eq!(diff, 0, "frame {k}: the fragment and compute forms differ in {diff} pixels");
    }
}

#[test]
fn thesis_mask_misses_are_measured_and_reuse_one_repairs_everything() {
    let ctx = common::gpu();
    for name in ["dragon", "buddha"] {
        let scene = resolve_scene(name).unwrap();
        for reuse in [Reuse::ALWAYS, Reuse::THESIS, Reuse::Never] {
            let options = RenderOptions { mask: MaskKind::Thesis, reuse, ..exact_inf() };
            let mut adaptive = Renderer::new(&ctx, &scene, options).unwrap();
            let mut full = Renderer::new(&ctx, &scene, RenderOptions { reuse: Reuse::ALWAYS, ..options }).unwrap();
            let (mut differing, mut max_err) = (0usize, 0.0f64);
            for k in 40..52 {
                adaptive.render(&ctx, &scene, k).unwrap();
                full.render(&ctx, &scene, k).unwrap();
                let (x, y) = (adaptive.read_scatter(&ctx).unwrap(), full.read_scatter(&ctx).unwrap());
                let diff = compare_bits(&x, &y);
                differing += diff.differing;
                max_err = max_err.max(diff.max_abs);
            }
            eprintln!("{name}, thesis mask, reuse {reuse:?}: {differing} differing pixels over 12 frames, max error {max_err:.2e}");
            if reuse == Reuse::ALWAYS {
                // Every frame recomputed: nothing may differ.
                assert_eq!(differing, 0, "{name}");
            }
            assert!(max_err.is_finite());
        }
    }
}

#[test]
fn exact_mask_is_bit_exact_for_every_shadow_map_size() {
    let ctx = common::gpu();
    // Odd and non-power-of-two sizes: the changed-texel pyramid must see every texel of every
    // level (issue 9: with levels rounded down, an odd level's last row and column were lost
    // and 3-101 pixels per frame differed at 255, 1000, 1023). Masked frames are forced
    // (fallback off) and every precision is checked, fine included (the tightest test).
    let mut spot = resolve_scene("dragon").unwrap();
    let mut point = room(point(), default_camera(), [spinning_knot(128, 12, 240.0)]);
    for (light, sizes) in [("spot", &[255u32, 1000, 1023, 17][..]), ("point", &[600, 255, 129][..])] {
        let s = if light == "spot" { &mut spot } else { &mut point };
        let frames = if light == "spot" { 40..46 } else { 0..6 };
        for &size in sizes {
            s.lights[0].light.shadow_map_size = size;
            for precision in Precision::ALL {
                let options = RenderOptions { precision: Some(precision), ..exact_inf() };
                let (differing, _) = check_with(&ctx, s, frames.clone(), options);
                eprintln!("{light} {size}² {}: {differing} differing pixels", precision.name());
                // Bit-exact by construction: any difference is a bug, no tolerance.
                assert_eq!(differing, 0, "{light} light, shadow map {size}², {}", precision.name());
            }
        }
    }
}

/// Objects with no motion, moved by the caller between frames through their `transform` (a
/// translated block, a turning knot, a block entering the spot light's cone from outside it).
fn host_moved() -> [Object; 3] {
    let knot = Shape::TorusKnot { p: 2, q: 3, radius: 0.6, tube_radius: 0.15, segments: 128, sides: 12 };
    [
        Object::new("block", Shape::Box { size: Vec3::splat(0.6) }).at(Vec3::new(-1.5, 1.2, -1.0)),
        Object::new("knot", knot).at(Vec3::new(0.5, 1.6, -0.8)),
        Object::new("visitor", Shape::Box { size: Vec3::new(0.4, 0.8, 0.4) }).at(Vec3::new(-1.0, 1.5, 3.5)),
    ]
}

/// Moves `host_moved()`'s objects (indices 2, 3, 4 after the room and the pillar) to frame `k`'s
/// placement: the block slides, the knot turns 15° a frame about two axes, the visitor walks
/// from outside the spot cone into it.
fn move_host_objects(scene: &mut Scene, k: u32) {
    let k = k as f32;
    scene.objects[2].transform.translate = glam::Vec3::new(-1.5 + 0.12 * k, 1.2, -1.0);
    scene.objects[3].transform.rotate_deg = glam::Vec3::new(15.0 * k, 7.0 * k, 0.0);
    scene.objects[4].transform.translate = glam::Vec3::new(-1.0, 1.5, 3.5 - 0.4 * k);
}

#[test]
fn exact_mask_is_bit_exact_and_keeps_history_when_the_host_moves_objects() {
    let ctx = common::gpu();
    for light in [spot(), point()] {
        let mut scene = room(light, default_camera(), host_moved());
        assert!(scene.objects.iter().all(|o| o.motion.is_none()));
        let options = exact_inf();
        let mut adaptive = Renderer::new(&ctx, &scene, options).unwrap();
        let mut full = Renderer::new(&ctx, &scene, RenderOptions { reuse: Reuse::ALWAYS, ..options }).unwrap();
        let (mut differing, mut reused) = (0, 0);
        let frames = 0..11;
        for k in frames.clone() {
            move_host_objects(&mut scene, k);
            let t = adaptive.render(&ctx, &scene, k).unwrap();
            let f = full.render(&ctx, &scene, k).unwrap();
            assert!(f.full && f.coverage == 1.0);
            eprintln!("frame {k}: full {}, coverage {:.1} %", t.full, t.coverage * 100.0);
            // The history is kept: every frame after the first reuses it (moving a motionless
            // object used to throw it away).
            if k > 0 {
                assert!(!t.full, "frame {k}: the history was thrown away");
                assert!(t.coverage > 0.0, "frame {k}: objects moved, yet nothing was recomputed");
            }
            if !t.full && t.coverage < 1.0 {
                reused += 1;
            }
            let (a, b) = (adaptive.read_scatter(&ctx).unwrap(), full.read_scatter(&ctx).unwrap());
            differing += compare_bits(&a, &b).differing;
        }
        assert_eq!(differing, 0, "bit-exact against the full recompute");
        assert!(reused >= (frames.len() - 1) * 3 / 4, "only {reused} frames reused part of the history");
    }
}

#[test]
fn thesis_mask_draws_the_objects_the_host_moved() {
    let ctx = common::gpu();
    let mut scene = room(spot(), default_camera(), host_moved());
    let options = RenderOptions { mask: MaskKind::Thesis, ..exact_inf() };
    let mut renderer = Renderer::new(&ctx, &scene, options).unwrap();
    for k in 0..4 {
        move_host_objects(&mut scene, k);
        let t = renderer.render(&ctx, &scene, k).unwrap();
        if k > 0 {
            assert!(!t.full, "frame {k}: the history was thrown away");
            assert!(t.coverage > 0.0 && t.coverage < 1.0, "frame {k}: coverage {}", t.coverage);
        }
    }
    // Nothing moved: the thesis mask covers nothing.
    let t = renderer.render(&ctx, &scene, 4).unwrap();
    assert!(!t.full && t.coverage == 0.0, "coverage {}", t.coverage);
}

/// The whole animation of `sun-hall` (a directional light: orthographic shadow map, shadow
/// volumes extruded along the light, sunlight segments in closed form), every frame masked
/// (fallback off, reuse `inf`): bit-exact against the full recompute; and the thesis mask runs
/// over it too (its misses measured, not hidden).
#[test]
fn exact_mask_is_bit_exact_over_the_sun_hall_animation() {
    let ctx = common::gpu();
    let scene = resolve_scene("sun-hall").unwrap();
    let frames = 0..scene.timeline.frames;
    let (differing, coverage) = check(&ctx, &scene, frames.clone(), 1);
    eprintln!(
        "sun-hall, exact mask, {} frames: {differing} differing pixels, mean coverage {:.1} %",
        frames.len(),
        coverage * 100.0
    );
    assert_eq!(differing, 0);
    // The wheel and the sign cover a small part of the view: most pixels must be reused.
    assert!(coverage < 0.6, "coverage {coverage}");
    let thesis = RenderOptions { mask: MaskKind::Thesis, reuse: Reuse::every(3).unwrap(), ..exact_inf() };
    let (missed, coverage) = check_with(&ctx, &scene, 30..42, thesis);
    eprintln!("sun-hall, thesis mask, reuse 3: {missed} differing pixels, mean coverage {:.1} %", coverage * 100.0);
    assert!(coverage > 0.0 && coverage < 1.0, "{coverage}");
}

/// Sky rays are masked like any other: an open scene (a medium filling all space, rays that hit
/// nothing integrated to infinity) with a ball moving through the point light's shafts, and the
/// same under a fog box with a spot light.
#[test]
fn exact_mask_is_bit_exact_under_an_open_sky() {
    let ctx = common::gpu();
    let point = Light::point(Vec3::new(-0.2, 2.6, -0.5), Vec3::splat(20.0));
    let spot = Light::spot(Vec3::new(-2.6, 3.0, 0.6), Vec3::new(0.0, 0.6, -0.4), 40.0, Vec3::splat(30.0));
    let medium = Medium::isotropic(Vec3::new(0.02, 0.03, 0.04), Vec3::new(0.10, 0.12, 0.15));
    let fogged = medium.in_box(Vec3::new(-3.0, 0.0, -4.0), Vec3::new(3.0, 3.5, 2.5));
    for (label, light, medium) in [("unbounded", point, medium), ("fog box", spot, fogged)] {
        let camera = Camera::look_at(Vec3::new(0.0, 1.0, 5.0), Vec3::new(0.0, 1.6, 0.0), 60.0, SIZE);
        let scene = Scene::new("open-sky", camera, light, medium)
            .with_object(Object::new("ground", Shape::Plane { size: [6.0, 8.0] }))
            .with_object(
                Object::new("ball", Shape::Sphere { radius: 0.4, segments: 48, rings: 24 })
                    .at(Vec3::new(-1.2, 1.9, 0.0))
                    .moving(Motion::Linear { velocity: Vec3::new(1.5, 0.0, 0.0), duration_s: 2.0 }),
            );
        let (differing, coverage) = check(&ctx, &scene, 0..10, 1);
        eprintln!("open sky ({label}): {differing} differing pixels, mean coverage {:.1} %", coverage * 100.0);
        assert_eq!(differing, 0);
        assert!(coverage < 0.8, "coverage {coverage}");
    }
}

/// Adaptive over analytic with the exact mask, reuse `inf`, fallback off (every frame after the
/// first masked), precision measured; at 96×54 (analytic walks every texel boundary a ray
/// crosses: dearer per pixel than hybrid on lavapipe).
fn analytic_inf() -> RenderOptions {
    RenderOptions { base: Base::Analytic, size: [96, 54], ..exact_inf() }
}

#[test]
fn exact_mask_over_analytic_is_bit_exact_on_the_builtin_scenes_at_every_precision() {
    let ctx = common::gpu();
    let mut checked = 0;
    for (name, _) in BUILTIN_SCENES {
        let scene = resolve_scene(name).unwrap();
        // Every built-in scene analytic takes: all eight (sun-hall: a directional light in a
        // fog box, walked over its orthographic map; hall-night: nine lights in one, every lamp
        // inside its fog box).
        if Renderer::supports(&scene, Method::Analytic).is_err() {
            continue;
        }
        for precision in Precision::ALL {
            let options = RenderOptions { precision: Some(precision), ..analytic_inf() };
            let (differing, coverage) = check_with(&ctx, &scene, 40..44, options);
            eprintln!(
                "{name} over analytic, {}: {differing} differing pixels, mean coverage {:.1} %",
                precision.name(),
                coverage * 100.0
            );
            // Bit-exact by construction: any difference is a bug, no tolerance.
            assert_eq!(differing, 0, "{name} {}", precision.name());
            if !matches!(name, "donuts-dragon" | "big-scene") {
                assert!(coverage < 0.8, "{name} {}: coverage {coverage}", precision.name());
            }
        }
        checked += 1;
    }
    // dragon, bunny, buddha (point light), donuts-dragon, yeah-right, big-scene, sun-hall,
    // hall-night.
    assert!(checked >= 8, "only {checked} built-in scenes take the analytic method");
}

/// A knot turning 720°/s in the room under a spot light.
fn knot_room() -> Scene {
    room(spot(), default_camera(), [spinning_knot(256, 16, 720.0)])
}

/// A ball crossing the room at 4 m/s under `light`, entering and leaving its frustum.
fn ball_room(light: Light) -> Scene {
    let ball = Object::new("ball", Shape::Sphere { radius: 0.5, segments: 32, rings: 16 })
        .at(Vec3::new(-4.0, 1.5, -0.5))
        .moving(Motion::Linear { velocity: Vec3::new(4.0, 0.0, 0.0), duration_s: 2.0 });
    room(light, default_camera(), [ball])
}

/// The shadow filters other than the bilinear sampler: the exact masks compare the lookups the
/// scattering makes (over hybrid the same `visibility_in`, with the same pipeline constant; over
/// analytic the walk's footprint with one texel of margin, which holds the box filter's
/// texels at offsets ±½): bit-exact for the hard and the box filter over hybrid, the box
/// filter's four walks over analytic, under a fast rotation and under motion through spot and
/// point lights, every precision.
#[test]
fn exact_masks_are_bit_exact_with_the_hard_and_box_shadow_filters() {
    let ctx = common::gpu();
    let cases =
        [(Base::Hybrid, ShadowFilter::Hard), (Base::Hybrid, ShadowFilter::Box), (Base::Analytic, ShadowFilter::Box)];
    for (base, filter) in cases {
        for (label, scene, frames) in [("knot, spot", knot_room(), 0..4), ("ball, point", ball_room(point()), 8..12)] {
            for precision in Precision::ALL {
                let options = RenderOptions {
                    precision: Some(precision),
                    shadow_filter: Some(filter),
                    ..RenderOptions { base, ..analytic_inf() }
                };
                let (differing, coverage) = check_with(&ctx, &scene, frames.clone(), options);
                eprintln!(
                    "{label} over {}, {} filter, {}: {differing} differing, coverage {:.1} %",
                    base.name(),
                    filter.name(),
                    precision.name(),
                    coverage * 100.0
                );
                assert_eq!(
                    differing,
                    0,
                    "{label} over {}, {} filter, {}",
                    base.name(),
                    filter.name(),
                    precision.name()
                );
            }
        }
    }
    // Shadow maps of sizes that are not powers of two, and small ones, whose edge texels the box
    // filter's clamped lookups read often: over both bases, the precision measured.
    for (label, mut scene, frames, size) in [
        ("knot, spot", knot_room(), 0..4, 255u32),
        ("knot, spot", knot_room(), 0..4, 17),
        ("ball, point", ball_room(point()), 8..12, 129),
    ] {
        scene.lights[0].light.shadow_map_size = size;
        for base in [Base::Hybrid, Base::Analytic] {
            let options =
                RenderOptions { shadow_filter: Some(ShadowFilter::Box), ..RenderOptions { base, ..analytic_inf() } };
            let (differing, _) = check_with(&ctx, &scene, frames.clone(), options);
            eprintln!("{label}, {size}², over {}, box filter: {differing} differing", base.name());
            assert_eq!(differing, 0, "{label}, shadow map {size}², over {}, box filter", base.name());
        }
    }
}

#[test]
fn exact_mask_over_analytic_is_bit_exact_at_reduced_resolution_under_motion() {
    let ctx = common::gpu();
    // Spot and point lights, a knot turning 720°/s and objects entering and leaving the light's
    // frustum, at scatter scales 1 and 2, every precision.
    for (label, scene, frames) in [
        ("knot, spot", knot_room(), 0..5),
        ("ball, spot", ball_room(spot()), 8..13),
        ("ball, point", ball_room(point()), 8..13),
    ] {
        for scale in [1, 2] {
            for precision in Precision::ALL {
                let options = RenderOptions {
                    precision: Some(precision),
                    scatter_scale: ScatterScale::from_divisor(scale).unwrap(),
                    ..analytic_inf()
                };
                let (differing, coverage) = check_with(&ctx, &scene, frames.clone(), options);
                eprintln!(
                    "{label}, scale {scale}, {}: {differing} differing, coverage {:.1} %",
                    precision.name(),
                    coverage * 100.0
                );
                assert_eq!(differing, 0, "{label}, scale {scale}, {}", precision.name());
            }
        }
    }
}

#[test]
fn exact_mask_over_analytic_is_bit_exact_for_odd_shadow_map_sizes_and_under_an_open_sky() {
    let ctx = common::gpu();
    // Sizes that are not powers of two: the hierarchy and its changes are padded to one (the
    // walk and the mask must agree on every cell, edges included).
    let mut spot_scene = resolve_scene("dragon").unwrap();
    for size in [255u32, 1000, 17] {
        spot_scene.lights[0].light.shadow_map_size = size;
        let (differing, _) = check_with(&ctx, &spot_scene, 40..43, analytic_inf());
        eprintln!("dragon over analytic, {size}²: {differing} differing pixels");
        assert_eq!(differing, 0, "shadow map {size}²");
    }
    let mut point_scene = room(point(), default_camera(), [spinning_knot(128, 12, 240.0)]);
    point_scene.lights[0].light.shadow_map_size = 129;
    let (differing, _) = check_with(&ctx, &point_scene, 0..4, analytic_inf());
    assert_eq!(differing, 0, "point light, shadow map 129²");
    // Sky rays walked to the far plane (analytic: a medium filling all space).
    let light = Light::point(Vec3::new(-0.2, 2.6, -0.5), Vec3::splat(20.0));
    let medium = Medium::isotropic(Vec3::new(0.02, 0.03, 0.04), Vec3::new(0.10, 0.12, 0.15));
    let camera = Camera::look_at(Vec3::new(0.0, 1.0, 5.0), Vec3::new(0.0, 1.6, 0.0), 60.0, SIZE);
    let open = Scene::new("open-sky", camera, light, medium)
        .with_object(Object::new("ground", Shape::Plane { size: [6.0, 8.0] }))
        .with_object(
            Object::new("ball", Shape::Sphere { radius: 0.4, segments: 48, rings: 24 })
                .at(Vec3::new(-1.2, 1.9, 0.0))
                .moving(Motion::Linear { velocity: Vec3::new(1.5, 0.0, 0.0), duration_s: 2.0 }),
        );
    let (differing, coverage) = check_with(&ctx, &open, 0..5, analytic_inf());
    eprintln!("open sky over analytic: {differing} differing pixels, coverage {:.1} %", coverage * 100.0);
    assert_eq!(differing, 0);
    assert!(coverage < 0.8, "coverage {coverage}");
}

/// The coarse cells: the analytic walk starts at the hierarchy's top cell (the whole face) and
/// takes it in one step when the ray's depth stays in front of the face's nearest depth. Here a
/// plate is the spot light's nearest caster, and a block flies into the light's frustum nearer
/// still, far (in the map) from the centre pixel's ray, which runs level through the cone between
/// the two depths: at the block's entry the face's nearest depth moves past the ray's depth, and
/// the walk, which took the ray in one step, descends. No texel near the ray's footprint
/// changes (the footprint test alone leaves the pixel out); the mask must recompute it because
/// the top cell's comparison changed. Every precision has the term; dropping it fails here.
#[test]
fn exact_mask_over_analytic_recomputes_rays_whose_coarse_cells_changed() {
    let ctx = common::gpu();
    let light = Light::spot(Vec3::new(0.0, 4.0, 0.0), Vec3::new(0.0, 0.0, 0.0), 40.0, Vec3::splat(60.0));
    // Looking along −z at height 2.3 m (1.7 m below the light), at x = −0.8.
    let camera = camera(Vec3::new(-0.8, 2.3, 4.0), Vec3::new(-0.8, 2.3, -4.0));
    let medium = Medium::isotropic(Vec3::splat(0.02), Vec3::splat(0.2));
    // The plate's top 1.975 m below the light; the block's bottom 1.55 m below it, at x = 0.9:
    // it enters the frustum from −z at about frame 5 and stays at x ≥ 0.75 (the ray: −0.8).
    let scene = Scene::new("coarse-cells", camera, light, medium)
        .with_object(common::walls(Vec3::new(10.0, 5.0, 12.0)))
        .with_object(Object::new("plate", Shape::Box { size: Vec3::new(1.0, 0.05, 1.0) }).at(Vec3::new(-1.0, 2.0, 0.0)))
        .with_object(
            Object::new("block", Shape::Box { size: Vec3::splat(0.3) })
                .at(Vec3::new(0.9, 2.6, -3.0))
                .moving(Motion::Linear { velocity: Vec3::new(0.0, 0.0, 9.0), duration_s: 2.0 }),
        );
    let centre = [SIZE[0] / 2, SIZE[1] / 2];
    let index = (centre[1] * SIZE[0] + centre[0]) as usize;
    for precision in Precision::ALL {
        let options = RenderOptions { precision: Some(precision), size: SIZE, ..analytic_inf() };
        let mut adaptive = Renderer::new(&ctx, &scene, options).unwrap();
        let mut full = Renderer::new(&ctx, &scene, RenderOptions { reuse: Reuse::ALWAYS, ..options }).unwrap();
        let (mut differing, mut flagged, mut lit) = (0, Vec::new(), true);
        for k in 0..10 {
            let t = adaptive.render(&ctx, &scene, k).unwrap();
            full.render(&ctx, &scene, k).unwrap();
            let (a, b) = (adaptive.read_scatter(&ctx).unwrap(), full.read_scatter(&ctx).unwrap());
            differing += compare_bits(&a, &b).differing;
            lit &= b[index][0] > 0.0;
            let tile = [centre[0] / crepuscular::TILE, centre[1] / crepuscular::TILE];
            let has = t
                .tiles
                .iter()
                .any(|m| m.position == tile && m.has(centre[0] % crepuscular::TILE, centre[1] % crepuscular::TILE));
            if !t.full && has {
                flagged.push((k, b[index]));
            }
        }
        eprintln!("{}: centre pixel recomputed at frames {flagged:?}", precision.name());
        assert_eq!(differing, 0, "{}", precision.name());
        assert!(lit, "the centre ray is in the light: something lies between it and the light");
        // The top cell's comparison changes once, when the block enters (frame 6): the centre
        // pixel is recomputed then, and in no other frame (its ds and its footprint's texels
        // never change). Without the hierarchy's changes it is never recomputed.
        let frames: Vec<u32> = flagged.iter().map(|f| f.0).collect();
        assert_eq!(frames, [6], "{}: the centre pixel was recomputed at frames {frames:?}", precision.name());
    }
}
