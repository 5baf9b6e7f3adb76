//! Anti-aliased edges (`Renderer::with_antialias`): the final image against a 16×16-supersampled
//! render of the same method (the same renderer at 16× the size per side, each 16×16 block
//! averaged), over all pixels and over the depth-edge pixels, on built-in scenes and on an open
//! scene of thin objects against the sky (`data/thin-sky.toml`).

mod common;

use crepuscular::gpu::GpuContext;
use crepuscular::renderer::{Method, RenderOptions, Renderer, CAMERA_NEAR, MAX_ANTIALIAS};
use crepuscular::scene::builtin::resolve_scene;
use crepuscular::scene::file::load_scene;
use crepuscular::scene::Scene;

/// Small, so that the 16× reference (2560×1440) renders in seconds on lavapipe; at this size a
/// larger share of the pixels are edge pixels than at a real one, which makes the test harder.
const SIZE: [u32; 2] = [160, 90];
/// Samples per side of the reference.
const REFERENCE: u32 = 16;
/// Samples per side of the antialiased render held to the bound (the CLI's `--aa 8`; `--aa 4`
/// is measured and reported beside it).
const FACTOR: u32 = 8;
/// The bound on the final image over all pixels against the reference (mean relative,
/// Σ|a − b| / Σ|b| over every channel).
const BOUND: f64 = 0.005;
/// A pixel is an edge pixel when its reference block's surface distances spread by more than
/// this fraction of the largest (or mix a surface with the sky): a silhouette, not a slanted
/// surface (whose distances spread by a few per cent across a pixel at this size).
const EDGE_SPREAD: f32 = 0.1;

fn render(ctx: &GpuContext, scene: &Scene, options: RenderOptions, factor: u32, frame: u32) -> Renderer {
    let mut r =
        Renderer::new(ctx, scene, options).unwrap().with_antialias(&ctx.device, &ctx.queue, scene, factor).unwrap();
    r.render(ctx, scene, frame).unwrap();
    r
}

/// The 16×16 blocks' means of the reference's radiance, and which blocks hold a depth edge.
fn reference(ctx: &GpuContext, scene: &Scene, options: RenderOptions, frame: u32) -> (Vec<[f64; 3]>, Vec<bool>) {
    let big = [SIZE[0] * REFERENCE, SIZE[1] * REFERENCE];
    let r = render(ctx, scene, RenderOptions { size: big, memory_budget: 2 << 30, ..options }, 1, frame);
    let radiance = r.read_radiance(ctx).unwrap();
    let surface = r.read_surface(ctx).unwrap();
    let n = (SIZE[0] * SIZE[1]) as usize;
    let (mut mean, mut edge) = (vec![[0.0f64; 3]; n], vec![false; n]);
    for y in 0..SIZE[1] {
        for x in 0..SIZE[0] {
            let i = (y * SIZE[0] + x) as usize;
            let (mut lo, mut hi) = (f32::INFINITY, 0.0f32);
            for sy in 0..REFERENCE {
                for sx in 0..REFERENCE {
                    let j = ((y * REFERENCE + sy) * big[0] + x * REFERENCE + sx) as usize;
                    for c in 0..3 {
                        mean[i][c] += radiance[j][c] as f64 / (REFERENCE * REFERENCE) as f64;
                    }
                    let ds = surface[j][3];
                    (lo, hi) = (lo.min(ds), hi.max(ds));
                }
            }
            edge[i] = hi - lo > EDGE_SPREAD * hi;
        }
    }
    (mean, edge)
}

/// Σ|a − b| / Σ|b| over every channel of the pixels `keep` selects.
fn mean_relative(a: &[[f32; 3]], b: &[[f64; 3]], keep: impl Fn(usize) -> bool) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (_, (p, q)) in a.iter().zip(b).enumerate().filter(|(i, _)| keep(*i)) {
        for c in 0..3 {
            num += (p[c] as f64 - q[c]).abs();
            den += q[c].abs();
        }
    }
    num / den
}

fn thin_sky() -> Scene {
    load_scene(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/thin-sky.toml"))).unwrap()
}

#[test]
fn antialiased_images_match_a_16x16_supersampled_render() {
    let ctx = common::gpu();
    let analytic = RenderOptions::new(SIZE, Method::Analytic);
    // (what, scene, options, frame, exact): `exact` for the methods without a march, whose
    // image has no per-pixel jitter (see below). Adaptive over analytic renders analytic's bits
    // (tests/temporal_exact.rs) and the antialiasing is the harness's, after the scattering.
    let cases: Vec<(&str, Scene, RenderOptions, u32, bool)> = vec![
        ("dragon, analytic", resolve_scene("dragon").unwrap(), analytic, 45, true),
        ("dragon, hybrid", resolve_scene("dragon").unwrap(), RenderOptions::new(SIZE, Method::Hybrid), 45, false),
        ("bunny, analytic", resolve_scene("bunny").unwrap(), analytic, 45, true),
        ("sun-hall, analytic", resolve_scene("sun-hall").unwrap(), analytic, 45, true),
        ("hall-night, analytic", resolve_scene("hall-night").unwrap(), analytic, 45, true),
        ("thin-sky, analytic", thin_sky(), analytic, 0, true),
        ("thin-sky, naive", thin_sky(), RenderOptions::new(SIZE, Method::Naive), 0, false),
    ];
    let mut failures = Vec::new();
    for (what, scene, options, frame, exact) in &cases {
        let (truth, edge) = reference(&ctx, scene, *options, *frame);
        let edges = edge.iter().filter(|&&e| e).count();
        let on_edge = |i: usize| edge[i];
        let mut errors = Vec::new();
        for factor in [1, 4, FACTOR] {
            let image = render(&ctx, scene, *options, factor, *frame).read_radiance(&ctx).unwrap();
            errors.push((factor, mean_relative(&image, &truth, |_| true), mean_relative(&image, &truth, on_edge)));
        }
        let shown: Vec<String> = errors
            .iter()
            .map(|(k, all, on)| format!("{k}²: {:.3} % ({:.2} % on edges)", 100.0 * all, 100.0 * on))
            .collect();
        eprintln!("{what}: {:.1} % edge pixels; {}", 100.0 * edges as f64 / edge.len() as f64, shown.join(", "));
        let (plain, aa) = (errors[0], errors[2]);
        // The marching methods jitter each pixel's samples along its ray (a fixed offset per
        // pixel): the reference averages 256 such rays per pixel, one image keeps one, and no
        // surface supersampling removes that noise. For them the bound is on the gain: at least
        // halved over all pixels.
        if *exact && aa.1 > BOUND {
            failures.push(format!("{what}: {:.3} % over all pixels, over the bound {} %", 100.0 * aa.1, 100.0 * BOUND));
        }
        if !*exact && aa.1 > 0.5 * plain.1 {
            failures.push(format!(
                "{what}: {:.3} % against {:.3} % with one sample: less than halved",
                100.0 * aa.1,
                100.0 * plain.1
            ));
        }
        // The edges are where the gain is: an 8×8 grid against 16×16 leaves at most an eighth
        // of a pixel's width unresolved per edge crossing, so the edge pixels' error must fall
        // to a quarter of the one-sample image's (measured: a sixth to a fifth).
        if aa.2 > 0.25 * plain.2 {
            failures.push(format!(
                "{what}: edge pixels {:.2} % antialiased against {:.2} % with one sample: not a quarter",
                100.0 * aa.2,
                100.0 * plain.2
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn one_sample_is_the_plain_image_and_bad_factors_are_refused() {
    let ctx = common::gpu();
    let scene = thin_sky();
    let options = RenderOptions::new(SIZE, Method::Analytic);
    let mut plain = Renderer::new(&ctx, &scene, options).unwrap();
    plain.render(&ctx, &scene, 0).unwrap();
    let one = render(&ctx, &scene, options, 1, 0);
    assert_eq!(one.antialias(), 1);
    assert!(
        crepuscular::compare::compare_bits(&one.read_radiance(&ctx).unwrap(), &plain.read_radiance(&ctx).unwrap())
            .is_exact(),
        "factor 1 must render the renderer's own image"
    );
    // The antialiased image's Lsctr read-back stays the pixel centres' (bit for bit).
    let aa = render(&ctx, &scene, options, FACTOR, 0);
    assert!(
        crepuscular::compare::compare_bits(&aa.read_lsctr(&ctx).unwrap(), &plain.read_lsctr(&ctx).unwrap()).is_exact(),
        "antialiasing changes the final image only"
    );
    for bad in [0, MAX_ANTIALIAS + 1] {
        let r = Renderer::new(&ctx, &scene, options).unwrap();
        let e = r.with_antialias(&ctx.device, &ctx.queue, &scene, bad).err().expect("refused");
        assert!(e.to_string().contains("antialias must be in [1, 8]"), "{e}");
    }
    // A host's depth replaces the surface pass whose samples it would average: refused.
    let mut aa = render(&ctx, &scene, options, FACTOR, 0);
    let depth = aa.depth_view().clone();
    let host =
        crepuscular::renderer::HostDepth { view: &depth, clip_from_view: scene.camera.clip_from_view(CAMERA_NEAR) };
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    let e = aa.record_with_depth(&ctx.device, &ctx.queue, &mut encoder, &scene, 0, &host).expect_err("refused");
    assert!(e.to_string().contains("antialias 1"), "{e}");
    // The samples' targets count against the memory budget: 4096×4096 samples do not fit 64 MiB.
    let small = RenderOptions { memory_budget: 64 << 20, ..RenderOptions::new([512, 512], Method::Analytic) };
    let r = Renderer::new(&ctx, &scene, small).unwrap();
    let e = r.with_antialias(&ctx.device, &ctx.queue, &scene, 8).err().expect("over the budget");
    assert!(e.to_string().contains("antialias samples"), "{e}");
}
