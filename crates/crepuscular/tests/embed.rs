//! The embed example's host (`examples/embed/host.rs`, the same code the program runs) through
//! the handle API ([`crepuscular::Volumetrics`]): its frames match the harness's render of the
//! same scene (the only difference is who shaded the surfaces, so `Lsctr` is compared, and the
//! composite against `colour·e^{−σt·ds} + Lsctr` from the host's own colour and depth); with the
//! exact mask they are bit-exact against the full recompute over an animation whose objects
//! are moved by `set_object_transform`, with an object added and one removed midway (neither
//! a rebuild nor a full recompute: `tests/despawn_exact.rs` does it every frame); a resize
//! and a settings change keep what they should; and the program's window mode (under Xvfb)
//! presents what its offscreen mode writes.

mod common;

#[path = "common/hosted.rs"]
mod hosted;

use hosted::frame;
use hosted::host;

use crepuscular::compare::compare_bits;
use crepuscular::renderer::{Method, RenderOptions, Renderer};
use crepuscular::scene::shapes::Shape;
use crepuscular::scene::{Object, Transform};
use crepuscular::{Base, MaskKind, Reuse, Settings};
use glam::{DVec4, Vec3};
use host::{copy_out, read_copy, Host};

const SIZE: [u32; 2] = [128, 72];
const HDR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

fn rgba32(bytes: &[u8]) -> Vec<[f32; 4]> {
    bytemuck::cast_slice(bytes).to_vec()
}

fn rgb(v: &[[f32; 4]]) -> Vec<[f32; 3]> {
    v.iter().map(|p| [p[0], p[1], p[2]]).collect()
}

#[test]
fn example_frames_match_the_harness_render_of_the_same_scene() {
    let ctx = common::gpu();
    let (device, queue) = (&ctx.device, &ctx.queue);
    let scene = host::scene(SIZE);
    let mut harness = Renderer::new(&ctx, &scene, RenderOptions::new(SIZE, Method::Hybrid)).unwrap();
    let settings = host::settings(&scene, Method::Hybrid);
    let mut host = Host::new(device, queue, scene.clone(), SIZE, HDR, settings).unwrap();
    let (_, clip_from_view) = host.view();
    let view_from_clip = clip_from_view.as_dmat4().inverse();
    let sigma_t = scene.medium.sigma_t().as_dvec3();
    let (mut worst_lsctr, mut off_lsctr, mut worst_composite, mut lit) = (0f32, 0usize, 0f64, 0usize);
    let mut sum_lsctr = 0f64;
    let mut min_transmittance = 1f64;
    let mut near_light = 0usize;
    let frames = [0, 25, 50, 75];
    for k in frames {
        harness.render(&ctx, &scene, k).unwrap();
        let mut encoder = device.create_command_encoder(&Default::default());
        host.draw(&mut encoder, k).unwrap();
        let (colour, cp) = copy_out(device, &mut encoder, &host.hdr, 16);
        let (depth, dp) = copy_out(device, &mut encoder, &host.depth, 4);
        host.add_shafts(&mut encoder).unwrap();
        let (lsctr, lp) = copy_out(device, &mut encoder, host.volumetrics.lsctr_texture().unwrap(), 16);
        let (out, op) = copy_out(device, &mut encoder, &host.hdr, 16);
        queue.submit([encoder.finish()]);
        host.volumetrics.collect_all().unwrap();
        ctx.take_uncaptured().unwrap();
        let row = SIZE[0] * 16;
        let (colour, lsctr, out) = (
            rgba32(&read_copy(device, &colour, cp, row)),
            rgba32(&read_copy(device, &lsctr, lp, row)),
            rgba32(&read_copy(device, &out, op, row)),
        );
        let depth: Vec<f32> = bytemuck::cast_slice(&read_copy(device, &depth, dp, SIZE[0] * 4)).to_vec();
        // Lsctr against the harness's (which shaded its own surfaces and rasterised ds),
        // relative to the image's brightest value (a pixel's own may be ~0).
        let want = harness.read_lsctr(&ctx).unwrap();
        let peak = want.iter().flatten().fold(0f32, |m, v| m.max(*v));
        assert!(peak > 0.0);
        // The scene is open: sky rays (no surface) are integrated to infinity (issue 14).
        let l = clip_from_view * host.view().0 * scene.lights[0].light.position.extend(1.0);
        let light_px = ((l.x / l.w + 1.0) * 0.5 * SIZE[0] as f32, (1.0 - l.y / l.w) * 0.5 * SIZE[1] as f32);
        let surface_peak = want
            .iter()
            .enumerate()
            .filter(|(i, _)| depth[*i] < 1.0)
            .fold(0f32, |m, (_, v)| m.max(v[0]).max(v[1]).max(v[2]));
        for (i, (a, b)) in want.iter().zip(&rgb(&lsctr)).enumerate() {
            let e = (0..3).map(|c| (a[c] - b[c]).abs() / peak).fold(0f32, f32::max);
            // The pixels around the light's own image: their rays pass within a pixel of the
            // light, where the march undersamples the 1/d² peak and a few ulps of the ray
            // (host projection against ours) move its samples against the light: before issue
            // 14 they were sky with ds = 0; now they are integrated, and ill-conditioned.
            let (px, py) = ((i as u32 % SIZE[0]) as f32 + 0.5, (i as u32 / SIZE[0]) as f32 + 0.5);
            if (px - light_px.0).powi(2) + (py - light_px.1).powi(2) <= 2.5 * 2.5 {
                near_light += 1;
                continue;
            }
            sum_lsctr += e as f64;
            worst_lsctr = worst_lsctr.max(e);
            off_lsctr += usize::from(e > 1e-4);
            lit += usize::from(depth[i] < 1.0 && a[0] > 0.01 * surface_peak);
        }
        // The composite against colour·e^{−σt·ds} + Lsctr, ds from the host's depth in f64.
        for (i, ((c, l), o)) in colour.iter().zip(&lsctr).zip(&out).enumerate() {
            let d = depth[i] as f64;
            let ds = if d >= 1.0 {
                0.0
            } else {
                let (x, y) = ((i as u32 % SIZE[0]) as f64 + 0.5, (i as u32 / SIZE[0]) as f64 + 0.5);
                let ndc = DVec4::new(x / SIZE[0] as f64 * 2.0 - 1.0, 1.0 - y / SIZE[1] as f64 * 2.0, d, 1.0);
                let v = view_from_clip * ndc;
                (v.truncate() / v.w).length()
            };
            // No surface: the medium fills all space, so the sky's light is extinguished
            // (e^{−σt·∞}), and the ray's in-scattering is all there is.
            let t = if d >= 1.0 { glam::DVec3::ZERO } else { (-sigma_t * ds).exp() };
            if d < 1.0 {
                min_transmittance = min_transmittance.min(t.x);
            }
            // What the GPU's f32 arithmetic allows: its ds comes from the standard-Z depth
            // through an f32 inverse projection, whose w is `F − d` (F = far/(far − near))
            // rounded near 0 for far surfaces: ds is off by about ε/(F − d) relative, so the
            // transmittance by σt·ds times that; the blends round each term by a few ε.
            let eps = f32::EPSILON as f64;
            let big_f = (host::FAR / (host::FAR - host::NEAR)) as f64;
            let ds_rel = if d >= 1.0 { 0.0 } else { 8.0 * eps / (big_f - d) };
            for ch in 0..3 {
                let transmitted = c[ch] as f64 * t[ch];
                let expected = transmitted + l[ch] as f64;
                let bound = transmitted * sigma_t[ch] * ds * ds_rel + expected.abs() * 8.0 * eps + 1e-9;
                worst_composite = worst_composite.max((o[ch] as f64 - expected).abs() / bound);
            }
        }
    }
    let pixels = (SIZE[0] * SIZE[1]) as usize * frames.len();
    eprintln!(
        "Lsctr: mean error {:e}, worst {worst_lsctr:e} of the peak, {:.3} % of pixels over 1e-4 ({:.0} % of pixels lit over 1 % of the peak); composite: worst error {worst_composite:.3} of its f32 bound, lowest transmittance {min_transmittance:.3}",
        sum_lsctr / pixels as f64,
        off_lsctr as f64 / pixels as f64 * 100.0,
        lit as f64 / pixels as f64 * 100.0
    );
    eprintln!("left out: {near_light} pixels within 2.5 pixels of the light's image");
    assert!(near_light <= 21 * frames.len(), "{near_light}");
    // The shafts must be there and the medium must attenuate, or the comparison says nothing.
    assert!(lit as f64 > 0.2 * pixels as f64, "only {lit} lit pixels");
    assert!(min_transmittance < 0.5);
    // Who shaded the surfaces does not enter Lsctr; what differs is ds (reconstructed from
    // the host's standard-Z depth, not rasterised: 1e-4 relative at most, tests/host.rs) and
    // the rays (from the host's projection, which glam builds from cos/sin where our camera
    // uses 1/tan: a few ulps). Such perturbations are amplified only at discontinuities (a
    // shadow volume's depth test where the volume meets a surface, a march sample on a shadow
    // map edge): measured, 2 static pixels of 9216 a frame differ by more than 1e-4 of the
    // peak, the worst by 3.3e-4, and the mean error is 1.9e-7 of the peak. Bounds (those of
    // tests/host.rs): under 0.1 % of pixels over 1e-4, none over 1e-3 of the peak; and a mean
    // under 1e-5 of the peak (a systematic error, e.g. a wrong ray basis or depth convention,
    // moves every lit pixel and fails it).
    assert!((off_lsctr as f64) < 0.001 * pixels as f64, "{off_lsctr} pixels off");
    assert!(worst_lsctr < 1e-3, "Lsctr off by {worst_lsctr} of the peak");
    assert!(sum_lsctr / (pixels as f64) < 1e-5, "Lsctr off by {} of the peak on average", sum_lsctr / pixels as f64);
    // The composite within the f32 bound above (a wrong transmittance or a missing Lsctr is
    // off by orders of magnitude more).
    assert!(worst_composite <= 1.0, "composite off by {worst_composite} of its bound");
}

#[test]
fn exact_mask_is_bit_exact_through_the_handle_api_with_objects_moved_by_the_host() {
    // Over hybrid: measured 0.075–0.217 of the pixels a masked frame at fine precision.
    moved_by_the_host(Base::Hybrid, 0.5);
}

#[test]
fn and_over_analytic_the_default_base() {
    // Over analytic (the default) the exact mask is looser (it follows each ray's walk over the
    // shadow map's texels): measured 0.269–0.505 of the pixels at fine precision; the bound
    // keeps it well short of a full frame.
    moved_by_the_host(Base::Analytic, 0.65);
}

/// 16 frames of the embed host with objects it moves (and one it adds and removes) over
/// `base`: every masked frame bit-exact against the full recompute, each recomputing more than
/// nothing and under `bound` of the pixels.
fn moved_by_the_host(base: Base, bound: f64) {
    let ctx = common::gpu();
    let scene = host::scene(SIZE);
    // The precision fixed (the measured choice varies with timing, and the coverage with it).
    let exact = Settings {
        base,
        mask: MaskKind::Exact,
        reuse: Reuse::Never,
        fallback_coverage: 2.0,
        precision: Some(crepuscular::Precision::Fine),
        ..host::settings(&scene, Method::Adaptive)
    };
    let full = Settings { reuse: Reuse::ALWAYS, ..exact };
    let mut a = Host::new(&ctx.device, &ctx.queue, scene.clone(), SIZE, HDR, exact).unwrap();
    let mut b = Host::new(&ctx.device, &ctx.queue, scene.clone(), SIZE, HDR, full).unwrap();
    let ball = Object {
        name: "ball".into(),
        mesh: std::sync::Arc::new(Shape::Sphere { radius: 0.3, segments: 24, rings: 12 }.mesh()),
        albedo: Vec3::splat(0.9),
        transform: Transform { translate: Vec3::new(-0.8, 2.2, -0.4), ..Transform::default() },
        motion: Some(crepuscular::scene::Motion::Linear { velocity: Vec3::new(0.6, 0.0, 0.3), duration_s: 2.0 }),
        casts_shadows: true,
    };
    let (mut differing, mut masked, mut covered) = (0usize, 0usize, Vec::new());
    for k in 0..16 {
        if k == 5 {
            a.add_object(ball.clone()).unwrap();
            b.add_object(ball.clone()).unwrap();
        }
        if k == 10 {
            // A pillar goes.
            a.remove_object(2).unwrap();
            b.remove_object(2).unwrap();
        }
        let (la, oa, ta) = frame(&ctx, &mut a, k);
        let (lb, ob, tb) = frame(&ctx, &mut b, k);
        assert!(tb.full);
        masked += usize::from(!ta.full);
        for s in a.volumetrics.collect_all().unwrap() {
            if !s.ticket.full {
                covered.push(s.coverage);
            }
        }
        b.volumetrics.collect_all().unwrap();
        ctx.take_uncaptured().unwrap();
        let d = compare_bits(&la, &lb).differing;
        assert_eq!(oa, ob, "frame {k}: the composites differ");
        differing += d;
        // Only frame 0 is full: adding an object (frame 5) and removing one (frame 10) rebuild
        // nothing and keep the history (the exact mask sees them like moves).
        assert_eq!(ta.full, k == 0, "frame {k}");
    }
    eprintln!(
        "exact mask through the handle API: {differing} differing over {masked} masked frames, coverage {covered:.3?}"
    );
    assert_eq!(differing, 0);
    assert_eq!(masked, 15);
    // The host's moves (the spinning knot, the sliding ball) are seen: every masked frame
    // recomputes something, and far from everything.
    assert!(covered.iter().all(|&c| c > 0.0 && c < bound), "{base:?}: {covered:?}");
}

#[test]
fn resize_and_settings_changes_keep_what_they_should() {
    let ctx = common::gpu();
    let scene = host::scene(SIZE);
    let settings = Settings { reuse: Reuse::Never, fallback_coverage: 2.0, ..host::settings(&scene, Method::Adaptive) };
    let mut host = Host::new(&ctx.device, &ctx.queue, scene.clone(), SIZE, HDR, settings).unwrap();
    assert!(frame(&ctx, &mut host, 0).2.full);
    assert!(!frame(&ctx, &mut host, 1).2.full);
    // A reuse change is made in place: the history stays, the next frame is masked.
    host.volumetrics.set_settings(Settings { reuse: Reuse::every(8).unwrap(), ..settings }).unwrap();
    assert!(!frame(&ctx, &mut host, 2).2.full);
    // A march step change keeps the passes but not the history.
    host.volumetrics.set_settings(Settings { march_step: 0.04, ..settings }).unwrap();
    assert!(frame(&ctx, &mut host, 3).2.full);
    // Resized: the same bits as a host built at that size.
    let small = [96, 54];
    host.resize(small).unwrap();
    let mut fresh =
        Host::new(&ctx.device, &ctx.queue, host::scene(small), small, HDR, Settings { march_step: 0.04, ..settings })
            .unwrap();
    let (resized, _, t) = frame(&ctx, &mut host, 4);
    let (built, _, _) = frame(&ctx, &mut fresh, 4);
    assert!(t.full);
    assert_eq!(compare_bits(&resized, &built).differing, 0);
    assert!(resized.iter().flatten().any(|&v| v > 0.0));
    host.volumetrics.collect_all().unwrap();
    fresh.volumetrics.collect_all().unwrap();
    ctx.take_uncaptured().unwrap();
}

#[test]
fn a_host_with_no_objects_gets_no_in_scattering_and_no_error() {
    // Nothing drawn: the host's depth stays at its clear value (no surface), so every ray is a
    // sky ray, integrated through the unshadowed medium to infinity (issue 14): in-scattering
    // inside the spot cone, none outside it, finite everywhere, the same bits every frame
    // (nothing changes); the passes run with no object, caster or silhouette.
    let ctx = common::gpu();
    let scene = crepuscular::scene::Scene { objects: Vec::new(), ..host::scene(SIZE) };
    let settings = host::settings(&scene, Method::Adaptive);
    let mut host = Host::new(&ctx.device, &ctx.queue, scene, SIZE, HDR, settings).unwrap();
    let mut first: Option<Vec<[f32; 3]>> = None;
    for k in 0..3 {
        let (lsctr, _, _) = frame(&ctx, &mut host, k);
        assert!(lsctr.iter().flatten().all(|v| v.is_finite() && *v >= 0.0), "frame {k}");
        let lit = lsctr.iter().filter(|p| p[0] > 0.0).count();
        assert!(lit > 0 && lit < lsctr.len(), "frame {k}: {lit} of {} pixels lit", lsctr.len());
        match &first {
            None => first = Some(lsctr),
            Some(f) => assert_eq!(compare_bits(f, &lsctr).differing, 0, "frame {k}"),
        }
    }
    host.volumetrics.collect_all().unwrap();
    ctx.take_uncaptured().unwrap();
}

/// The example program itself (built by `cargo test` with the tests): its window mode under
/// Xvfb presents what its offscreen mode writes, bit for bit (the same host code, device kind
/// and frames; the window's screenshot is its third frame tone-mapped again into a texture).
/// Without `xvfb-run` this test FAILS: install `xvfb` and `xauth` (CI's `.ci/run` does).
#[test]
fn the_window_mode_draws_what_the_offscreen_mode_writes() {
    use std::process::Command;
    let exe = std::env::current_exe().unwrap();
    let example = exe.parent().and_then(|deps| deps.parent()).unwrap().join("examples").join("embed");
    assert!(example.is_file(), "{} missing: `cargo test` builds the examples", example.display());
    let found = Command::new("sh").args(["-c", "command -v xvfb-run && command -v xauth"]).output();
    assert!(
        found.map(|o| o.status.success()).unwrap_or(false),
        "xvfb-run (and xauth) are needed: apt-get install xvfb xauth"
    );
    let dir = tempfile::tempdir().unwrap();
    let args = ["--size", "320x180", "--frames", "3"];
    let offscreen = Command::new(&example).args(args).arg("--offscreen").arg(dir.path()).output().unwrap();
    assert!(offscreen.status.success(), "{}", String::from_utf8_lossy(&offscreen.stderr));
    let shot = dir.path().join("window.png");
    let window = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x800x24"])
        .arg(&example)
        .args(args)
        .arg("--screenshot")
        .arg(&shot)
        .output()
        .unwrap();
    assert!(window.status.success(), "{}", String::from_utf8_lossy(&window.stderr));
    let (w, h, from_window) = crepuscular::image::read_png(&shot).unwrap();
    let (_, _, written) = crepuscular::image::read_png(&dir.path().join("frame_0002.png")).unwrap();
    assert_eq!((w, h), (320, 180));
    let differing = from_window.iter().zip(&written).filter(|(a, b)| a != b).count();
    assert_eq!(differing, 0, "{differing} pixels differ between the window and the offscreen frame");
    // Not a blank frame (a cleared or failed frame has one colour, flat surfaces without haze
    // a few dozen): the haze's gradients give hundreds (measured: 928 at 320×180).
    let distinct: std::collections::BTreeSet<_> = written.iter().collect();
    assert!(distinct.len() > 256, "{} colours", distinct.len());
}
