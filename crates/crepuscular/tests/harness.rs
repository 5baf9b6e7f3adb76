//! The harness over the core: `Renderer::reconfigured` rebuilds its own surface pass and tone
//! map over the core's new targets whenever the core rebuilt them (a new size or method), and
//! keeps them when the core changed in place (a reuse change). Each reconfigured renderer's
//! frame is compared, bit for bit, with a renderer built fresh with the same options: a tone
//! map left bound to the old targets would show last frame's image (or the old size).

mod common;

use crepuscular::compare::compare_bits;
use crepuscular::renderer::{Method, RenderOptions, Renderer};
use crepuscular::scene::builtin::resolve_scene;
use crepuscular::Reuse;

#[test]
fn reconfigured_harness_renders_what_a_fresh_one_does() {
    let ctx = common::gpu();
    let scene = resolve_scene("dragon").unwrap();
    let (big, small) = ([96, 54], [64, 36]);
    // Never a scheduled full frame or a fallback: which frames are masked is known.
    let adaptive = |size| RenderOptions {
        reuse: Reuse::Never,
        fallback_coverage: 2.0,
        ..RenderOptions::new(size, Method::Adaptive)
    };
    let mut r = Renderer::new(&ctx, &scene, adaptive(big)).unwrap();
    r.render(&ctx, &scene, 40).unwrap();
    assert!(!r.render(&ctx, &scene, 41).unwrap().full);
    let same = |r: &Renderer, fresh: &Renderer, what: &str| {
        assert_eq!(r.size(), fresh.size(), "{what}");
        let (a, b) = (r.read_radiance(&ctx).unwrap(), fresh.read_radiance(&ctx).unwrap());
        assert_eq!(compare_bits(&a, &b).differing, 0, "{what}: radiance");
        assert!(a.iter().flatten().any(|&v| v > 0.0), "{what}: a black image proves nothing");
        assert_eq!(r.read_ldr(&ctx).unwrap(), fresh.read_ldr(&ctx).unwrap(), "{what}: tone-mapped image");
    };
    // A new size: the core rebuilds its targets (history gone: a full frame).
    let mut r = r.reconfigured(&ctx.device, &ctx.queue, &scene, adaptive(small)).unwrap();
    let mut fresh = Renderer::new(&ctx, &scene, adaptive(small)).unwrap();
    assert!(r.render(&ctx, &scene, 42).unwrap().full);
    fresh.render(&ctx, &scene, 42).unwrap();
    same(&r, &fresh, "resized");
    // A reuse change is made in place: the history stays, the next frame is masked.
    let every8 = RenderOptions { reuse: Reuse::every(8).unwrap(), ..adaptive(small) };
    let mut r = r.reconfigured(&ctx.device, &ctx.queue, &scene, every8).unwrap();
    assert!(!r.render(&ctx, &scene, 43).unwrap().full);
    assert!(!fresh.render(&ctx, &scene, 43).unwrap().full);
    same(&r, &fresh, "reuse changed");
    // A new method: new scattering and targets (hybrid keeps no history).
    let hybrid = RenderOptions::new(small, Method::Hybrid);
    let mut r = r.reconfigured(&ctx.device, &ctx.queue, &scene, hybrid).unwrap();
    let mut fresh = Renderer::new(&ctx, &scene, hybrid).unwrap();
    r.render(&ctx, &scene, 44).unwrap();
    fresh.render(&ctx, &scene, 44).unwrap();
    same(&r, &fresh, "method changed");
    ctx.take_uncaptured().unwrap();
}
