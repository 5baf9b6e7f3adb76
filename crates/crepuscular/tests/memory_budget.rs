//! Issue 24, item 13: the GPU memory the passes will allocate is computed before any GPU object
//! is made (`core/budget.rs`), each texture checked against the device's limits and the whole
//! against the memory budget (`RenderOptions::memory_budget`, `Settings::memory_budget`). A
//! point light's shadow map over 4096 under `adaptive` raised a raw wgpu validation error
//! ("Texture with 'temporal::changed texels' label is invalid": its changed-texel pyramid, one
//! texture of 4.3 GB, over lavapipe's 2 GiB allocations), and in-range maps peaked at 1.7–2.9 GB
//! resident. Each case here gets `Error::OverBudget` naming what was asked, the estimate or the
//! limit, and what fits; no wgpu validation error is raised (the context's uncaptured-error
//! handler is asserted empty); and the next correct frames render (through the handle API,
//! bit-identical to a twin host's that never made the call).

mod common;

#[path = "common/hosted.rs"]
mod hosted;

use hosted::host;

use crepuscular::renderer::{Base, Method, RenderOptions, Renderer};
use crepuscular::scene::shapes::Shape;
use crepuscular::scene::{Light, LightKind};
use crepuscular::{Error, ObjectFlags, Settings};
use glam::{Mat4, Vec3};
use host::{copy_out, read_copy, Host};
use hosted::same_frames;

const SIZE: [u32; 2] = [128, 72];
const HDR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

fn over_budget<T: std::fmt::Debug>(what: &str, result: crepuscular::Result<T>, needles: &[&str]) -> String {
    let message = match result {
        Ok(v) => panic!("{what}: accepted ({v:?}), should be refused"),
        Err(e @ Error::OverBudget(_)) => e.to_string(),
        Err(e) => panic!("{what}: refused, but not as over the budget: {e}"),
    };
    for needle in needles {
        assert!(message.contains(needle), "{what}: the error «{message}» does not say «{needle}»");
    }
    message
}

fn point(size: u32) -> Light {
    let spot = host::scene(SIZE).lights.remove(0).light;
    Light { kind: LightKind::Point, shadow_map_size: size, ..spot }
}

#[test]
fn a_scene_over_the_budget_is_refused_before_any_gpu_object_and_a_frame_renders_after() {
    let ctx = common::gpu();
    let mut scene = host::scene(SIZE);
    scene.lights[0].light = point(8192);
    let adaptive_analytic = RenderOptions { base: Base::Analytic, ..RenderOptions::new(SIZE, Method::Adaptive) };
    // The validation error: the changed-texel pyramid of a 6-face 8192² map (over the
    // largest allocation on lavapipe; over the budget on an adapter with larger allocations).
    let m = over_budget(
        "point 8192, adaptive over analytic",
        Renderer::new(&ctx, &scene, adaptive_analytic).map(drop),
        &["point light", "8192x8192", "adaptive over analytic", "changed-texel pyramid", "shadow_map_size of at most"],
    );
    eprintln!("{m}");
    ctx.take_uncaptured().unwrap();
    // In range and within every device limit, over the budget: the estimate, the budget and
    // the largest size that fits.
    for method in [Method::Naive, Method::Hybrid, Method::Analytic] {
        let m = over_budget(
            &format!("point 8192, {method:?}"),
            Renderer::new(&ctx, &scene, RenderOptions::new(SIZE, method)).map(drop),
            &["8192x8192", "GPU memory", "671.1 MB (640 MiB)", "memory_budget", "shadow_map_size of at most"],
        );
        eprintln!("{m}");
        ctx.take_uncaptured().unwrap();
    }
    // A budget set lower refuses what the default takes (the host path's `from_device` too).
    scene.lights[0].light = point(256);
    let tight = RenderOptions { memory_budget: 4 << 20, ..adaptive_analytic };
    over_budget("4 MiB", Renderer::new(&ctx, &scene, tight).map(drop), &["4.2 MB (4 MiB)"]);
    over_budget(
        "4 MiB, from_device",
        Renderer::from_device(&ctx.device, &ctx.queue, &scene, tight).map(drop),
        &["4.2 MB (4 MiB)"],
    );
    ctx.take_uncaptured().unwrap();
    // And a correct frame renders after, on the same device.
    let mut r = Renderer::new(&ctx, &scene, adaptive_analytic).unwrap();
    for k in 0..2 {
        r.render(&ctx, &scene, k).unwrap();
    }
    let lsctr = r.read_lsctr(&ctx).unwrap();
    assert!(lsctr.iter().flatten().all(|v| v.is_finite()));
    assert!(lsctr.iter().flatten().any(|&v| v > 0.0), "no in-scattering at all");
    ctx.take_uncaptured().unwrap();
}

fn frame(ctx: &crepuscular::GpuContext, host: &mut Host, k: u32) -> crepuscular::Result<Vec<[f32; 3]>> {
    let device = &ctx.device;
    let mut encoder = device.create_command_encoder(&Default::default());
    let result = host.frame(&mut encoder, k);
    if result.is_err() {
        // A refusal records nothing of ours: the host's own draws are accepted.
        ctx.queue.submit([encoder.finish()]);
        ctx.wait_idle().unwrap();
        ctx.take_uncaptured().unwrap();
        return result.map(|_| Vec::new());
    }
    let w = host.hdr.width();
    let (lsctr, lp) = copy_out(device, &mut encoder, host.volumetrics.lsctr_texture().unwrap(), 16);
    ctx.queue.submit([encoder.finish()]);
    let rgba: Vec<[f32; 4]> = bytemuck::cast_slice(&read_copy(device, &lsctr, lp, w * 16)).to_vec();
    ctx.take_uncaptured().unwrap();
    Ok(rgba.iter().map(|p| [p[0], p[1], p[2]]).collect())
}

#[test]
fn the_handle_api_refuses_what_is_over_the_budget_and_the_next_frames_are_the_twins() {
    let ctx = common::gpu();
    let scene = host::scene(SIZE);
    let settings = host::settings(&scene, Method::Adaptive);
    let mut a = Host::new(&ctx.device, &ctx.queue, scene.clone(), SIZE, HDR, settings).unwrap();
    let mut b = Host::new(&ctx.device, &ctx.queue, scene.clone(), SIZE, HDR, settings).unwrap();
    // Before the first frame (checked at any viewport): the point light at 8192.
    let needles = ["point light", "8192x8192", "shadow_map_size of at most"];
    over_budget("point 8192 before the first frame", a.volumetrics.set_light(a.lights[0], point(8192)), &needles);
    ctx.take_uncaptured().unwrap();
    same_frames(&ctx, &mut a, &mut b, 0, false, false);
    // After it, the same, and settings whose own budget is too small.
    over_budget("point 8192", a.volumetrics.set_light(a.lights[0], point(8192)), &needles);
    let m = over_budget(
        "a 4 MiB budget",
        a.volumetrics.set_settings(Settings { memory_budget: 4 << 20, ..settings }),
        &["4.2 MB (4 MiB)", "GPU memory"],
    );
    eprintln!("{m}");
    assert_eq!(a.volumetrics.settings(), settings, "a refused call changes nothing");
    same_frames(&ctx, &mut a, &mut b, 2, false, false);
    // The budget is the host's: set to what the frames take now and a little more, a larger
    // map is refused by it, and a mesh whose buffers would pass it.
    let now = a.volumetrics.memory_estimate(SIZE);
    let tight = Settings { memory_budget: now + (4 << 20), ..settings };
    a.volumetrics.set_settings(tight).unwrap();
    b.volumetrics.set_settings(tight).unwrap();
    let spot = |size| Light { shadow_map_size: size, ..scene.lights[0].light.clone() };
    over_budget("spot 2048", a.volumetrics.set_light(a.lights[0], spot(2048)), &["spot light", "2048x2048", "at most"]);
    let big = a.volumetrics.add_mesh(Shape::Sphere { radius: 0.2, segments: 500, rings: 200 }.mesh()).unwrap();
    let objects = a.volumetrics.object_count();
    let placed = Mat4::from_translation(Vec3::new(0.0, 1.0, 0.0));
    over_budget(
        "a 200k-triangle object",
        a.volumetrics.add_object(big, placed, ObjectFlags::CASTS_SHADOWS),
        &["GPU memory", "objects"],
    );
    assert_eq!(a.volumetrics.object_count(), objects, "a refused object is not added");
    a.volumetrics.remove_mesh(big).unwrap();
    same_frames(&ctx, &mut a, &mut b, 4, false, false);
    // A viewport whose targets would pass it: refused at the frame, before anything is
    // recorded; back at the old size the frames are the twin's.
    over_budget("resize to 1024x576", a.resize([1024, 576]), &["at 1024x576", "GPU memory"]);
    // The host's own targets are 1024x576 now: the frame's viewport is that size.
    over_budget("a 1024x576 frame", frame(&ctx, &mut a, 6), &["at 1024x576", "GPU memory"]);
    a.resize(SIZE).unwrap();
    same_frames(&ctx, &mut a, &mut b, 6, false, false);
}
