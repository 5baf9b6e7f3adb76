//! Every built-in scene renders (GPU, validation on) and matches its reviewed reference image.

mod common;

use crepuscular::renderer::{Method, RenderOptions, Renderer};
use crepuscular::scene::builtin::{resolve_scene, BUILTIN_SCENES};

/// Size of the reference images: small, so six scenes render fast on lavapipe.
const SIZE: [u32; 2] = [192, 108];
/// The frame compared: mid-animation, objects away from their rest poses.
const FRAME: u32 = 45;
/// FLIP bounds. The renderer is deterministic on one adapter (a rerun gives exactly 0); the
/// bounds leave room for another driver's rasterisation and transcendental rounding, which move
/// isolated edge pixels (hence a looser 99th percentile) but not the image as a whole. Measured
/// on lavapipe: the frame ten frames early scores mean 0.009–0.18 and p99 0.20–0.69 against the
/// reference (the spinning armadillo of `buddha` the least), so these bounds still reject it.
const MEAN: f32 = 0.005;
const P99: f32 = 0.15;

#[test]
fn builtin_scenes_match_reference_images() {
    let ctx = common::gpu();
    let mut failures = Vec::new();
    for (name, _) in BUILTIN_SCENES {
        let scene = resolve_scene(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut renderer = Renderer::new(&ctx, &scene, RenderOptions::new(SIZE, Method::Naive)).unwrap();
        renderer.render(&ctx, &scene, FRAME).unwrap();
        let ldr = renderer.read_ldr(&ctx).unwrap();
        if let Err(e) = common::compare_with_reference(&format!("scene-{name}"), SIZE[0], SIZE[1], &ldr, MEAN, P99) {
            failures.push(e);
        }
        // Sensitivity: the same scene ten frames earlier (moving objects a few decimetres away)
        // must fail these bounds, so they can tell a wrong frame from driver noise.
        renderer.render(&ctx, &scene, FRAME - 10).unwrap();
        let earlier = renderer.read_ldr(&ctx).unwrap();
        let (mean, p99) = common::flip_stats(&format!("scene-{name}"), SIZE[0], SIZE[1], &earlier);
        eprintln!(
            "{name}: frame {} against the frame-{FRAME} reference: FLIP mean {mean:.4}, p99 {p99:.4}",
            FRAME - 10
        );
        if mean <= MEAN && p99 <= P99 {
            failures.push(format!("{name}: a frame 10 frames off passes the bounds (mean {mean}, p99 {p99})"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
