//! The field's peers, `raymarch` (Bevy's volumetric fog) and `froxel` (Wronski 2014; Hillaire
//! 2015), converge to the reference as their quality knobs grow: the reference is `naive` at
//! the scene's march step / 16 (the bench's, docs/BENCHMARKS.md), on the built-in `dragon` and
//! `buddha` scenes (a spot light and a point light) at a small size. Froxel without history is a
//! deterministic function of the frame: two renders are bit-identical.

mod common;

use crepuscular::gpu::GpuContext;
use crepuscular::renderer::{Method, RenderOptions, Renderer};
use crepuscular::scene::builtin::resolve_scene;
use crepuscular::scene::Scene;
use crepuscular::FroxelOptions;

const SIZE: [u32; 2] = [160, 90];
/// A frame with the dragon inside the shafts.
const FRAME: u32 = 30;

fn lsctr(ctx: &GpuContext, scene: &Scene, options: RenderOptions) -> Vec<[f32; 3]> {
    let mut r = Renderer::new(ctx, scene, options).unwrap();
    r.render(ctx, scene, FRAME).unwrap();
    r.read_lsctr(ctx).unwrap()
}

/// The bench's reference: naive at the scene's march step / 16, no sample bound in the way.
fn reference(ctx: &GpuContext, scene: &Scene) -> Vec<[f32; 3]> {
    let options = RenderOptions {
        march_step: Some(scene.render.march_step / 16.0),
        max_samples: Some(65536),
        ..RenderOptions::new(SIZE, Method::Naive)
    };
    lsctr(ctx, scene, options)
}

/// Σ|a − r| / Σ|r| over pixels and channels.
fn relative_l1(a: &[[f32; 3]], r: &[[f32; 3]]) -> f64 {
    let (mut err, mut sum) = (0.0, 0.0);
    for (a, r) in a.iter().zip(r) {
        for c in 0..3 {
            err += (a[c] as f64 - r[c] as f64).abs();
            sum += (r[c] as f64).abs();
        }
    }
    err / sum
}

/// Errors along a knob's sweep: each at most `slack` × the previous (monotonic up to the
/// jitter's noise), the last below `bound`, and the first well above the last (the knob
/// matters, so the sweep can tell convergence from a constant error).
fn assert_converges(label: &str, errors: &[(String, f64)], slack: f64, bound: f64) {
    for (knob, e) in errors {
        eprintln!("{label} {knob}: Lsctr relative L1 {:.3} %", e * 100.0);
    }
    for w in errors.windows(2) {
        assert!(
            w[1].1 <= w[0].1 * slack,
            "{label}: error rose from {} ({}) to {} ({})",
            w[0].1,
            w[0].0,
            w[1].1,
            w[1].0
        );
    }
    let (first, last) = (errors[0].1, errors[errors.len() - 1].1);
    assert!(last < bound, "{label}: final error {last} above {bound}");
    assert!(first > 2.0 * last, "{label}: the knob barely matters ({first} → {last})");
}

#[test]
fn raymarch_converges_with_steps() {
    let ctx = common::gpu();
    for name in ["dragon", "buddha"] {
        let scene = resolve_scene(name).unwrap();
        let reference = reference(&ctx, &scene);
        let errors: Vec<(String, f64)> = [16, 32, 64, 128, 256, 512]
            .iter()
            .map(|&steps| {
                let options = RenderOptions { raymarch_steps: steps, ..RenderOptions::new(SIZE, Method::Raymarch) };
                (format!("{steps} steps"), relative_l1(&lsctr(&ctx, &scene, options), &reference))
            })
            .collect();
        // Bound 0.5 % at 512 steps: the jittered midpoint rule's error on a ray of ~12 m with
        // 2.3 cm cells, a fifth of the scene's own 8 cm step (whose naive error is ~1 %, see
        // docs/BENCHMARKS.md), plus shadow-map sampling noise. Slack 1.15: one fixed jitter per
        // pixel, so a doubling may gain nothing on a pixel, never lose much on the mean.
        assert_converges(name, &errors, 1.15, 0.005);
    }
}

#[test]
fn froxel_converges_with_grid() {
    let ctx = common::gpu();
    for name in ["dragon", "buddha"] {
        let scene = resolve_scene(name).unwrap();
        let reference = reference(&ctx, &scene);
        let errors: Vec<(String, f64)> = [(16, 32), (8, 64), (4, 128), (2, 256), (2, 512)]
            .iter()
            .map(|&(tile, slices)| {
                let froxel = FroxelOptions { tile, slices, ..FroxelOptions::default() };
                let options = RenderOptions { froxel, ..RenderOptions::new(SIZE, Method::Froxel) };
                (format!("tile {tile} px, {slices} slices"), relative_l1(&lsctr(&ctx, &scene, options), &reference))
            })
            .collect();
        // Bound 1 % at 2-pixel froxels and 512 slices (measured here 0.54 % on dragon, 0.22 %
        // on buddha, with every froxel sampled at its centre and the grid's far end at the
        // visible depth; 1.1–1.5 % and 0.5–0.8 % with a random point per froxel and the
        // farthest box corner as the far end): what no grid removes is its sampling, one
        // injected point per froxel interpolated linearly across a shaft's edge in x, y and
        // depth, where the reference resolves the edge per pixel and per 5 mm sample. Slack
        // 1.15 as for raymarch.
        assert_converges(name, &errors, 1.15, 0.01);
    }
}

#[test]
fn froxel_without_history_is_deterministic() {
    let ctx = common::gpu();
    let scene = resolve_scene("dragon").unwrap();
    let options = RenderOptions::new(SIZE, Method::Froxel);
    let bits = |v: &[[f32; 3]]| v.iter().flat_map(|p| p.map(f32::to_bits)).collect::<Vec<u32>>();
    let first = lsctr(&ctx, &scene, options);
    let second = lsctr(&ctx, &scene, options);
    assert!(bits(&first) == bits(&second), "two renders of the same frame differ");
    // The same frame after others in one renderer: nothing carried over without history.
    let mut r = Renderer::new(&ctx, &scene, options).unwrap();
    for index in [FRAME - 2, FRAME - 1, FRAME] {
        r.render(&ctx, &scene, index).unwrap();
    }
    assert!(bits(&r.read_lsctr(&ctx).unwrap()) == bits(&first), "a renderer with frames behind it differs");
    // Sensitivity: with history the grid does carry last frame's values (and a new jitter).
    let history = RenderOptions { froxel: FroxelOptions { history: 0.9, ..FroxelOptions::default() }, ..options };
    let mut r = Renderer::new(&ctx, &scene, history).unwrap();
    for index in [FRAME - 2, FRAME - 1, FRAME] {
        r.render(&ctx, &scene, index).unwrap();
    }
    let blended = r.read_lsctr(&ctx).unwrap();
    let e = relative_l1(&blended, &first);
    eprintln!("history 0.9 after 3 frames against no history: {:.3} %", e * 100.0);
    assert!(e > 1e-4, "history changed nothing ({e})");
}
