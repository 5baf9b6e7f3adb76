//! The analytic method (exact over the shadow map) against the CPU f64 reference integrator
//! made to use the very same visibility: the renderer's own shadow map read back, hard depth
//! comparison with the same texel and bias conventions
//! ([`ReferenceWorld::with_shadow_map`]), along the same camera rays over the GPU's `ds`. What
//! is left in the difference is the analytic method's own error (the airlight table, `f32`),
//! not the shadow map's discretisation: on every built-in scene (spot, point and, in
//! `sun-hall`, directional lights; in `hall-night` nine of them, summed), at scatter scales
//! 1, 2 and 4; in fog boxes; and in open
//! scenes, where sky rays run to infinity (or the fog box's far side) past the light's far plane.
//! Then against `naive` as its march step shrinks: the gap falls toward the shadow map's
//! filtering difference (naive's 2×2 PCF against the hard comparison).

mod common;

use std::path::Path;

use crepuscular::physics::reference::{ReferenceOptions, ReferenceWorld, ShadowMapVisibility};
use crepuscular::renderer::{Method, RenderOptions, Renderer, ScatterScale, ShadowFilter};
use crepuscular::scene::builtin::{resolve_scene, BUILTIN_SCENES, THESIS_SCENES};
use crepuscular::scene::file::parse_scene;
use crepuscular::scene::{FogBox, Scene};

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
    /// Which of its rays hit nothing (the sky).
    sky: Vec<bool>,
    /// The reference over the same rays with the renderer's shadow map.
    reference: Vec<[f64; 3]>,
    /// The reference with every texel lit (no shadows at all).
    unshadowed: Vec<[f64; 3]>,
}

/// Renders frame `frame` of `scene` by `analytic` at `scale`, and the reference with its shadow
/// map along the rays of the scattering grid's pixels (`common.wgsl`'s `scatter_pixel`).
fn render(ctx: &crepuscular::gpu::GpuContext, scene: &Scene, frame: u32, scale: ScatterScale) -> Frame {
    render_filtered(ctx, scene, frame, scale, ShadowFilter::Hard)
}

/// [`render`] with the shadow filter `filter` (hard or box), and the reference made to use it:
/// for the box filter the mean of the hard references at texel offsets (±½, ±½), its definition
/// ([`ShadowMapVisibility::box_offsets`]). With several lights (`hall-night`) the reference is
/// the sum of each volumetric light's, each over its own shadow map (single scattering is
/// linear in the lights; the reference integrator takes one light at a time).
fn render_filtered(
    ctx: &crepuscular::gpu::GpuContext,
    scene: &Scene,
    frame: u32,
    scale: ScatterScale,
    filter: ShadowFilter,
) -> Frame {
    let options = RenderOptions {
        scatter_scale: scale,
        shadow_filter: Some(filter),
        ..RenderOptions::new(SIZE, Method::Analytic)
    };
    let mut renderer = Renderer::new(ctx, scene, options).unwrap();
    renderer.render(ctx, scene, frame).unwrap();
    let lsctr = renderer.read_scatter(ctx).unwrap();
    let surface = renderer.read_surface(ctx).unwrap();
    let camera = ReferenceWorld::new(scene, frame);
    let options = ReferenceOptions { visibility_samples: SAMPLES, ..Default::default() };
    let [gw, gh] = renderer.scatter_size();
    let s = scale.divisor();
    let rays: Vec<_> = (0..gh)
        .flat_map(|y| (0..gw).map(move |x| [(x * s + s / 2).min(SIZE[0] - 1), (y * s + s / 2).min(SIZE[1] - 1)]))
        .map(|p| (camera.camera_dir(SIZE, p), surface[(p[1] * SIZE[0] + p[0]) as usize][3] as f64))
        // A sky ray (ds at the surface pass's clear value, NO_SURFACE_DS = 3e38) goes on to the
        // fog box's far side or to infinity.
        .map(|(dir, ds)| (dir, if ds >= 1e38 { f64::INFINITY } else { ds }))
        .collect();
    let sky = rays.iter().map(|(_, ds)| ds.is_infinite()).collect();
    let integrate = |world: &ReferenceWorld| -> Vec<[f64; 3]> {
        rays.iter()
            .map(|&(dir, ds)| if ds > 0.0 { world.in_scattering(world.eye(), dir, ds, &options) } else { [0.0; 3] })
            .collect()
    };
    let add = |sum: &mut Vec<[f64; 3]>, part: Vec<[f64; 3]>| {
        for (s, p) in sum.iter_mut().zip(part) {
            for c in 0..3 {
                s[c] += p[c];
            }
        }
    };
    let (mut reference, mut unshadowed) = (vec![[0.0; 3]; rays.len()], vec![[0.0; 3]; rays.len()]);
    let mut volumetric = 0;
    for (i, light) in scene.lights_at(frame).into_iter().enumerate() {
        if !light.volumetric {
            continue;
        }
        volumetric += 1;
        // The light as it is at this frame (its motion applied), alone.
        let alone = Scene { lights: vec![light.into()], ..scene.clone() };
        let world = ReferenceWorld::new(&alone, frame);
        let map = renderer.read_light_shadow_map_visibility(ctx, i).unwrap();
        assert_eq!(map.clip_from_world.len(), map.depth.len());
        let lit_map =
            ShadowMapVisibility { depth: map.depth.iter().map(|d| vec![1.0; d.len()]).collect(), ..map.clone() };
        add(&mut unshadowed, integrate(&world.clone().with_shadow_map(lit_map)));
        let part = match filter {
            ShadowFilter::Box => {
                let parts: Vec<Vec<[f64; 3]>> =
                    map.box_offsets().into_iter().map(|m| integrate(&world.clone().with_shadow_map(m))).collect();
                (0..rays.len()).map(|i| [0, 1, 2].map(|c| parts.iter().map(|p| p[i][c]).sum::<f64>() / 4.0)).collect()
            }
            _ => integrate(&world.with_shadow_map(map)),
        };
        add(&mut reference, part);
    }
    assert!(volumetric > 0, "no volumetric light: the comparison would prove nothing");
    Frame { lsctr, sky, reference, unshadowed }
}

/// Renders `scene` by `analytic` and checks it against the shadow-map reference (bound 0.5 %,
/// the issue's) and that the shadows matter far more than that; returns the frame.
fn check(ctx: &crepuscular::gpu::GpuContext, label: &str, scene: &Scene, frame: u32, scale: ScatterScale) -> Frame {
    let f = render(ctx, scene, frame, scale);
    let e = relative_l1(&f.lsctr, &f.reference);
    let e_unshadowed = relative_l1(&f.lsctr, &f.unshadowed);
    eprintln!(
        "{label} scale {}: Lsctr mean relative error {:.4} % (against an unshadowed reference {:.2} %)",
        scale.divisor(),
        e * 100.0,
        e_unshadowed * 100.0
    );
    // 0.5 %: the bound. Error sources left: the airlight F table (1e-3 relative
    // bound, 1.4e-4 measured), f32 ray set-up and transition roots.
    assert!(e < 0.005, "{label} scale {}: Lsctr error {e}", scale.divisor());
    // Sensitivity: the shadows must matter several times more than the bound, or it proves
    // little (measured 2.6 % for the open sunlit scene, whose casters are small, 9.5-91 % for the
    // others).
    assert!(e_unshadowed > 0.02, "{label}: shadows change Lsctr by only {e_unshadowed}");
    f
}

/// The frame of built-in scene `name` compared: one with its moving things in the shafts.
fn frame_of(name: &str) -> u32 {
    match name {
        "sun-hall" => 30,
        // The swinging lamp at -24° (t = 1.5 s), the ball half-way back across the aisle.
        "hall-night" => 45,
        _ => 0,
    }
}

#[test]
fn analytic_matches_the_shadow_map_reference_on_every_builtin_scene() {
    let ctx = common::gpu();
    // Every built-in scene: the thesis's six (spot and point lights) and ours (sun-hall: a
    // directional light through windows into a fog box, at a frame with the wheel and the sign
    // in the shafts; hall-night: nine lights, spot, point and directional, at a frame with the
    // swinging lamp at the far end of its swing).
    assert_eq!(BUILTIN_SCENES.len(), THESIS_SCENES + 2, "a new built-in scene: give it a case here");
    for &(name, _) in &BUILTIN_SCENES {
        let scene = resolve_scene(name).unwrap();
        let frame = frame_of(name);
        let scales: &[ScatterScale] =
            if name == "dragon" || name == "buddha" { &ScatterScale::ALL } else { &[ScatterScale::Full] };
        for &scale in scales {
            check(&ctx, name, &scene, frame, scale);
        }
    }
}

/// Small shadow maps, of sizes that are not powers of two too, where each texel holds a long
/// piece of a ray: a spot (dragon at 17² and 64²) and a point light (buddha at 129²), by the hard
/// comparison and by the box filter. Regression: the split inside a texel once had its lit and
/// shadowed pieces swapped, which the built-in 1024² maps (short pieces) hid: 0.52 % off at 17²,
/// 0.068 % at 64², 0.015 % at 129².
#[test]
fn analytic_matches_the_shadow_map_reference_on_small_shadow_maps() {
    let ctx = common::gpu();
    for (name, size) in [("dragon", 17u32), ("dragon", 64), ("buddha", 129)] {
        let mut scene = resolve_scene(name).unwrap();
        scene.lights[0].light.shadow_map_size = size;
        let hard = check(&ctx, &format!("{name}, {size}²"), &scene, 0, ScatterScale::Full);
        let e = relative_l1(&hard.lsctr, &hard.reference);
        // Measured 0.0018-0.0023 %, as at 1024²; 0.02 % is ten times that and fails the swapped
        // split at 17² and 64².
        assert!(e < 2e-4, "{name}, {size}²: hard Lsctr error {e}");
        // Box measured 0.0021 % (17², 64²) and 0.047 % (129²: a point light's shifted walks end
        // half a texel before each face edge, where the lookup still reads the clamped edge
        // texel: see docs/ALGORITHM.md), against 0.11-2.7 % from the hard reference.
        check_box(&ctx, &format!("{name}, {size}²"), &scene, 0, &hard);
    }
}

/// Fog boxes around the lights (the spot of dragon, the point of buddha), the eye outside: the
/// rays enter the medium part-way, the light's path is all inside (what the closed form needs).
#[test]
fn analytic_matches_the_shadow_map_reference_in_fog_boxes() {
    let ctx = common::gpu();
    for (name, min, max) in
        [("dragon", [-6.8, 0.2, -6.0], [3.0, 4.5, 2.5]), ("buddha", [-6.0, 0.2, -6.0], [2.5, 5.0, 3.0])]
    {
        let mut scene = resolve_scene(name).unwrap();
        let fog = FogBox { min: min.into(), max: max.into() };
        assert!(fog.contains(scene.lights[0].light.position), "{name}: the light must be inside");
        assert!(!fog.contains(scene.camera.position), "{name}: the eye must be outside");
        scene.medium.bounds = Some(fog);
        let f = check(&ctx, &format!("{name} in a fog box"), &scene, 0, ScatterScale::Full);
        // Sensitivity to the box: the unbounded medium's image differs by far more than the bound.
        scene.medium.bounds = None;
        let unbounded = render(&ctx, &scene, 0, ScatterScale::Full);
        let e_box = relative_l1(&unbounded.lsctr, &f.reference);
        eprintln!("{name}: the unbounded medium against the fog box's reference: {:.2} %", e_box * 100.0);
        assert!(e_box > 0.05, "{name}: the fog box changes Lsctr by only {e_box}");
    }
}

/// A point or spot light outside a fog box is refused by name (its path in the medium has no
/// closed-form airlight); froxel still refuses every fog box.
#[test]
fn analytic_refuses_a_light_outside_the_fog_box() {
    let mut scene = resolve_scene("dragon").unwrap();
    scene.medium.bounds = Some(FogBox { min: [-1.0, 0.0, -1.0].into(), max: [1.0, 1.0, 1.0].into() });
    assert!(!scene.medium.bounds.unwrap().contains(scene.lights[0].light.position));
    let refused = Renderer::supports(&scene, Method::Analytic).unwrap_err().to_string();
    assert!(refused.contains("analytic method needs a point or spot light inside the fog box"), "{refused}");
    assert!(Renderer::supports(&scene, Method::Hybrid).is_ok());
    let sun = resolve_scene("sun-hall").unwrap();
    assert!(Renderer::supports(&sun, Method::Analytic).is_ok());
    let refused = Renderer::supports(&sun, Method::Froxel).unwrap_err().to_string();
    assert!(refused.contains("froxel method does not support"), "{refused}");
}

/// An open scene under the sky, a spot light pointing down past a ball (its shadow goes on
/// below the ball past the light's far plane, where the lookup compares at depth 1 and still
/// shadows), a point light beside a sphere and a box, and sunlight through a fog box over a
/// plate, a ball and a post (the scenes of `hybrid_vs_naive.rs`).
fn open_scene(light: &str) -> Scene {
    let (camera, light, medium, objects) = match light {
        "spot" => (
            "position = [0.0, 1.5, 6.0]\ntarget = [0.0, 1.0, 0.0]",
            "kind = \"spot\"\nposition = [0.0, 4.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\ncutoff_deg = 40.0\nintensity = [40.0, 40.0, 40.0]",
            "sigma_a = [0.02, 0.02, 0.02]\nsigma_s = [0.1, 0.1, 0.1]",
            "[[object]]\nname = \"ball\"\nmesh = { builtin = \"sphere\", radius = 0.6 }\ntransform = { translate = [0.0, 2.0, 0.0] }",
        ),
        "point" => (
            "position = [0.0, 1.0, 5.0]\ntarget = [0.0, 1.6, 0.0]",
            "kind = \"point\"\nposition = [-0.2, 2.6, -0.5]\nintensity = [20.0, 20.0, 20.0]",
            "sigma_a = [0.02, 0.03, 0.04]\nsigma_s = [0.10, 0.12, 0.15]",
            "[[object]]\nname = \"ground\"\nmesh = { builtin = \"plane\", size = [6.0, 8.0] }\n\
             [[object]]\nname = \"sphere\"\nmesh = { builtin = \"sphere\", radius = 0.5 }\ntransform = { translate = [-0.6, 1.9, 0.0] }\n\
             [[object]]\nname = \"box\"\nmesh = { builtin = \"box\", size = [0.6, 1.2, 0.6] }\ntransform = { translate = [0.9, 0.6, -0.8], rotate_deg = [0.0, 30.0, 0.0] }",
        ),
        _ => (
            "position = [0.5, 2.6, 9.0]\ntarget = [0.0, 1.8, 0.0]",
            "kind = \"directional\"\ndirection = [0.5, -0.75, -0.3]\nirradiance = [5.0, 4.5, 4.0]\nshadow_map_size = 2048",
            "sigma_a = [0.02, 0.02, 0.02]\nsigma_s = [0.15, 0.18, 0.2]\nphase = { henyey_greenstein = 0.2 }\n\
             bounds = { min = [-4.0, 0.0, -4.0], max = [4.0, 4.0, 4.0] }",
            "[[object]]\nname = \"ground\"\nmesh = { builtin = \"plane\", size = [8.0, 8.0] }\n\
             [[object]]\nname = \"plate\"\nmesh = { builtin = \"box\", size = [3.0, 0.1, 1.2] }\ntransform = { translate = [-0.8, 3.4, 0.8], rotate_deg = [0.0, 25.0, 0.0] }\n\
             [[object]]\nname = \"ball\"\nmesh = { builtin = \"sphere\", radius = 0.6 }\ntransform = { translate = [1.4, 2.2, -0.6] }\n\
             [[object]]\nname = \"post\"\nmesh = { builtin = \"box\", size = [0.4, 2.0, 0.4] }\ntransform = { translate = [-1.6, 1.0, -1.5] }",
        ),
    };
    let text = format!(
        "[camera]\n{camera}\nfov_y_deg = 60.0\nsize = [{}, {}]\n\n[light]\n{light}\n\n[medium]\n{medium}\n\n{objects}\n",
        SIZE[0], SIZE[1]
    );
    parse_scene(&text, Path::new("open-sky.toml")).unwrap()
}

#[test]
fn analytic_matches_the_shadow_map_reference_under_an_open_sky() {
    let ctx = common::gpu();
    for light in ["spot", "point", "directional"] {
        let scene = open_scene(light);
        let f = check(&ctx, &format!("open sky, {light}"), &scene, 0, ScatterScale::Full);
        // The scene must be open, and its sky pixels' in-scattering a real part of the image.
        let sky_fraction = f.sky.iter().filter(|s| **s).count() as f64 / f.sky.len() as f64;
        let no_sky: Vec<[f32; 3]> = f.lsctr.iter().zip(&f.sky).map(|(l, s)| if *s { [0.0; 3] } else { *l }).collect();
        let e_no_sky = relative_l1(&no_sky, &f.reference);
        eprintln!(
            "open sky, {light}: sky {:.1} % of rays; black sky would be {:.2} % off",
            sky_fraction * 100.0,
            e_no_sky * 100.0
        );
        assert!(sky_fraction > 0.2, "open sky, {light}: sky fraction {sky_fraction}");
        assert!(e_no_sky > 0.05, "open sky, {light}: the sky adds only {e_no_sky}");
    }
}

/// Regression: a spot light's shadow reaching the sky past the light's far plane. The lookup
/// compares there at depth 1 (shadowed where the texel holds a caster); analytic once took the
/// part past the far plane as lit, 6 % off naive here. Against naive with a fine step (its own
/// lookup, independent of the walk): within hybrid's 1 % bound against naive, where the
/// filtering difference (naive's 2×2 PCF) is what is left.
#[test]
fn analytic_matches_naive_under_an_open_sky_with_a_spot_light() {
    let ctx = common::gpu();
    let scene = open_scene("spot");
    let lsctr = |method, step: Option<f32>| {
        let options = RenderOptions { march_step: step, max_samples: Some(65536), ..RenderOptions::new(SIZE, method) };
        let mut r = Renderer::new(&ctx, &scene, options).unwrap();
        r.render(&ctx, &scene, 0).unwrap();
        r.read_lsctr(&ctx).unwrap()
    };
    let naive: Vec<[f64; 3]> = lsctr(Method::Naive, Some(0.01)).iter().map(|p| p.map(f64::from)).collect();
    let e = relative_l1(&lsctr(Method::Analytic, None), &naive);
    eprintln!("open sky, spot: analytic {:.3} % from naive at 1 cm", e * 100.0);
    assert!(e < 0.01, "analytic is {:.3} % from naive", e * 100.0);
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
    // What is left at 5 mm, measured 0.067 %: naive's own march error (0.060 % with the same
    // filter on both sides, `naive_box_approaches_analytic_box_as_its_step_shrinks`) and the
    // filtering difference, bilinear 2×2 PCF against the hard comparison at shaft edges (0.05 %
    // between the hard and box references at 64 × 36); 0.2 % leaves room for f32 rounding on
    // other adapters.
    const FLOOR: f64 = 0.002;
    assert!(gaps[gaps.len() - 1] < FLOOR, "naive at the finest step is {} from analytic", gaps[gaps.len() - 1]);
}

/// Renders frame `frame` of `scene` by analytic with the box filter and checks it against the
/// box reference: within the bound, and following the box reference, not the hard one
/// (`hard`: the same frame by the hard comparison, with its reference).
fn check_box(ctx: &crepuscular::gpu::GpuContext, label: &str, scene: &Scene, frame: u32, hard: &Frame) {
    let boxed = render_filtered(ctx, scene, frame, ScatterScale::Full, ShadowFilter::Box);
    let e = relative_l1(&boxed.lsctr, &boxed.reference);
    let e_against_hard = relative_l1(&boxed.lsctr, &hard.reference);
    let filters_differ =
        relative_l1(&hard.reference.iter().map(|p| p.map(|v| v as f32)).collect::<Vec<_>>(), &boxed.reference);
    eprintln!(
        "{label}: box Lsctr {:.4} % from the box reference, {:.4} % from the hard one (the references differ by {:.4} %)",
        e * 100.0,
        e_against_hard * 100.0,
        filters_differ * 100.0
    );
    // 0.5 %: the bound (the same error sources as the hard walk's).
    assert!(e < 0.005, "{label}: box Lsctr error {e}");
    // The box walks must follow the box reference, not the hard one: at most half as far from
    // it (built-in scenes: 0.0009-0.0025 % against 0.009-0.085 %, ratios 0.01-0.21; what is left
    // is the walk's own error, the airlight table and f32 set-up, as for the hard walk). A box
    // filter doing nothing would sit as far from both (ratio ≈ 1).
    assert!(e < 0.5 * e_against_hard, "{label}: box error {e} against the hard reference's {e_against_hard}");
}

/// The box filter (even 2×2 PCF): analytic's four walks against the f64 reference made to use
/// the same filter, on every built-in scene. The filter changes `Lsctr` only at shaft edges, by
/// less than the 0.5 % bound, so the bound alone would pass a box filter that did
/// nothing: the box reference must also explain analytic's box image far better than the hard
/// reference does.
#[test]
fn analytic_box_matches_the_box_filtered_reference_on_every_builtin_scene() {
    let ctx = common::gpu();
    for &(name, _) in &BUILTIN_SCENES {
        let scene = resolve_scene(name).unwrap();
        let frame = frame_of(name);
        let hard = render(&ctx, &scene, frame, ScatterScale::Full);
        check_box(&ctx, name, &scene, frame, &hard);
    }
}

/// `naive` with the box filter (its lookup: four texel loads, `common.wgsl`) against analytic
/// with the box filter, as naive's step shrinks: with the same filter on both sides the floor
/// left by naive's bilinear PCF against the hard comparison (see
/// `naive_approaches_analytic_as_its_step_shrinks`) is gone, so the gap keeps falling with the
/// step, below that floor.
#[test]
fn naive_box_approaches_analytic_box_as_its_step_shrinks() {
    let ctx = common::gpu();
    let scene = resolve_scene("dragon").unwrap();
    let lsctr = |method, step: Option<f32>, filter| {
        let options = RenderOptions {
            march_step: step,
            max_samples: Some(65536),
            shadow_filter: Some(filter),
            ..RenderOptions::new(SIZE, method)
        };
        let mut r = Renderer::new(&ctx, &scene, options).unwrap();
        r.render(&ctx, &scene, 0).unwrap();
        r.read_lsctr(&ctx).unwrap()
    };
    let as_f64 = |v: &[[f32; 3]]| -> Vec<[f64; 3]> { v.iter().map(|p| p.map(f64::from)).collect() };
    let analytic = as_f64(&lsctr(Method::Analytic, None, ShadowFilter::Box));
    let steps = [0.08, 0.02, 0.005, 0.00125];
    let gap = |step: f32, filter| relative_l1(&lsctr(Method::Naive, Some(step), filter), &analytic);
    let gaps: Vec<f64> = steps.iter().map(|&s| gap(s, ShadowFilter::Box)).collect();
    let bilinear: Vec<f64> = [0.005, 0.00125].iter().map(|&s| gap(s, ShadowFilter::Bilinear)).collect();
    for (s, g) in steps.iter().zip(&gaps) {
        eprintln!("naive box at {s} m: {:.4} % from analytic box", g * 100.0);
    }
    eprintln!(
        "naive bilinear at 5 mm and 1.25 mm: {:.4} %, {:.4} % from analytic box",
        bilinear[0] * 100.0,
        bilinear[1] * 100.0
    );
    // Each fourfold refinement at least halves the same-filter gap (measured 3.9-4.9×: the
    // jittered march's error, first order in the step, with no floor under it).
    for k in 1..gaps.len() {
        assert!(gaps[k] < 0.5 * gaps[k - 1], "the gap went from {} to {} at step {}", gaps[k - 1], gaps[k], steps[k]);
    }
    // The other filter keeps a floor, the filtering difference: at 1.25 mm the same-filter gap
    // must be under half of it.
    let last = gaps[gaps.len() - 1];
    assert!(last < 0.5 * bilinear[1], "naive box at 1.25 mm is {last} from analytic box, bilinear {}", bilinear[1]);
}

/// Filters that are not exact where they are asked for are refused by name, before anything
/// is built: analytic cannot integrate the bilinear weights; froxel and the stencil form read
/// through the sampler only.
#[test]
fn shadow_filters_are_refused_where_they_are_not_built() {
    let ctx = common::gpu();
    let scene = resolve_scene("dragon").unwrap();
    let refused = |options: RenderOptions| match Renderer::new(&ctx, &scene, options) {
        Ok(_) => panic!("accepted {options:?}"),
        Err(e) => e.to_string(),
    };
    let with = |method, filter| RenderOptions { shadow_filter: Some(filter), ..RenderOptions::new(SIZE, method) };
    let e = refused(with(Method::Analytic, ShadowFilter::Bilinear));
    assert!(e.contains("bilinear filter's weights are not integrable"), "{e}");
    let e = refused(with(Method::Froxel, ShadowFilter::Box));
    assert!(e.contains("shadow_filter box: the froxel method"), "{e}");
    let e = refused(RenderOptions {
        masked_pass: crepuscular::MaskedPass::Stencil,
        ..with(Method::Adaptive, ShadowFilter::Hard)
    });
    assert!(e.contains("stencil-tested masked pass"), "{e}");
    // The defaults: analytic hard, the marching methods bilinear.
    assert_eq!(RenderOptions::new(SIZE, Method::Analytic).shadow_filter(), ShadowFilter::Hard);
    assert_eq!(RenderOptions::new(SIZE, Method::Naive).shadow_filter(), ShadowFilter::Bilinear);
    let adaptive = RenderOptions { base: crepuscular::Base::Analytic, ..RenderOptions::new(SIZE, Method::Adaptive) };
    assert_eq!(adaptive.shadow_filter(), ShadowFilter::Hard);
}
