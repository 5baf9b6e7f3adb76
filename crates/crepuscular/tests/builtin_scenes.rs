//! Every built-in scene renders (GPU, validation on) and matches its reviewed reference image.

mod common;

use crepuscular::renderer::Renderer;
use crepuscular::scene::builtin::{resolve_scene, BUILTIN_SCENES};

/// Size of the reference images: small, so six scenes render fast on lavapipe.
const SIZE: [u32; 2] = [192, 108];
/// The frame compared: mid-animation, objects away from their rest poses.
const FRAME: u32 = 45;

#[test]
fn builtin_scenes_match_reference_images() {
    let ctx = common::gpu();
    for (name, _) in BUILTIN_SCENES {
        let scene = resolve_scene(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut renderer = Renderer::new(&ctx, &scene, SIZE).unwrap();
        renderer.render(&ctx, &scene, FRAME).unwrap();
        let ldr = renderer.read_ldr(&ctx).unwrap();
        // FLIP bounds: the renderer is deterministic on one adapter, so a rerun gives ~0; the
        // bounds leave room for another driver's rasterisation and transcendental rounding
        // (isolated edge pixels, p99) while catching a missing shaft, a moved object or a
        // changed exposure, each of which raises the mean above 0.05 on these scenes.
        common::compare_with_reference(&format!("scene-{name}"), SIZE[0], SIZE[1], &ldr, 0.02, 0.25);
    }
}
