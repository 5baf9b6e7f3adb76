//! The host's frame: `ds` reconstructed from a host depth buffer (here the harness's own, fed
//! back through `Renderer::record_with_depth`) gives today's `ds` and `Lsctr` within a stated
//! tolerance, the exact mask stays bit-exact on that path, and `composite_into` blends
//! `colour·e^{−σt·ds} + Lsctr` into a host HDR target.

mod common;

use crepuscular::compare::compare_bits;
use crepuscular::gpu::readback::read_rgba32f;
use crepuscular::renderer::{HostDepth, Method, RenderOptions, Renderer, CAMERA_NEAR};
use crepuscular::scene::builtin::resolve_scene;
use crepuscular::{MaskKind, Reuse};

const SIZE: [u32; 2] = [128, 72];

#[test]
fn host_depth_gives_todays_ds_and_lsctr_and_the_exact_mask_stays_bit_exact() {
    let ctx = common::gpu();
    let (device, queue) = (&ctx.device, &ctx.queue);
    let scene = resolve_scene("bunny").unwrap();
    let camera = crepuscular::scene::Camera { size: SIZE, ..scene.camera.clone() };
    let clip_from_view = camera.clip_from_view(CAMERA_NEAR);
    // The "host": the harness's hybrid render, whose depth buffer is the host's.
    let mut host = Renderer::new(&ctx, &scene, RenderOptions::new(SIZE, Method::Hybrid)).unwrap();
    let mut hybrid = Renderer::new(&ctx, &scene, RenderOptions::new(SIZE, Method::Hybrid)).unwrap();
    let exact = RenderOptions {
        mask: MaskKind::Exact,
        reuse: Reuse::Never,
        fallback_coverage: 2.0,
        ..RenderOptions::new(SIZE, Method::Adaptive)
    };
    let mut adaptive = Renderer::new(&ctx, &scene, exact).unwrap();
    let mut full = Renderer::new(&ctx, &scene, RenderOptions { reuse: Reuse::ALWAYS, ..exact }).unwrap();
    let (mut worst_ds, mut worst_lsctr, mut off_lsctr, mut differing, mut masked) = (0f32, 0f32, 0usize, 0usize, 0);
    for k in 30..38 {
        host.render(&ctx, &scene, k).unwrap();
        let depth = HostDepth { view: host.depth_view(), clip_from_view };
        let mut encoder = device.create_command_encoder(&Default::default());
        hybrid.record_with_depth(device, queue, &mut encoder, &scene, k, &depth).unwrap();
        let t = adaptive.record_with_depth(device, queue, &mut encoder, &scene, k, &depth).unwrap();
        full.record_with_depth(device, queue, &mut encoder, &scene, k, &depth).unwrap();
        queue.submit([encoder.finish()]);
        for r in [&mut hybrid, &mut adaptive, &mut full] {
            r.collect_all(device).unwrap();
        }
        ctx.take_uncaptured().unwrap();
        masked += usize::from(!t.full);
        // ds: reconstructed against rasterised.
        let (a, b) = (host.read_surface(&ctx).unwrap(), hybrid.read_surface(&ctx).unwrap());
        for (a, b) in a.iter().zip(&b) {
            worst_ds = worst_ds.max((a[3] - b[3]).abs() / a[3].max(1e-3));
        }
        // Lsctr: relative to the image's brightest value (a pixel's own may be ~0).
        let (a, b) = (host.read_lsctr(&ctx).unwrap(), hybrid.read_lsctr(&ctx).unwrap());
        let peak = a.iter().flatten().fold(0f32, |m, v| m.max(*v));
        for (a, b) in a.iter().zip(&b) {
            let e = (0..3).map(|c| (a[c] - b[c]).abs() / peak).fold(0f32, f32::max);
            worst_lsctr = worst_lsctr.max(e);
            off_lsctr += usize::from(e > 1e-4);
        }
        // Exact reuse on the host-depth path: bit-exact against its full recompute.
        differing += compare_bits(&adaptive.read_scatter(&ctx).unwrap(), &full.read_scatter(&ctx).unwrap()).differing;
    }
    let pixels = (SIZE[0] * SIZE[1] * 8) as f64;
    eprintln!(
        "ds: worst relative error {worst_ds:e}; Lsctr: worst error {worst_lsctr:e} of the peak, {:.3} % of pixels over 1e-4; exact mask: {differing} differing over {masked} masked frames",
        off_lsctr as f64 / pixels * 100.0
    );
    assert!(worst_ds < 1e-4, "ds reconstructed off by {worst_ds}");
    // The shadow volumes' depth test may flip at a surface they touch (ds differs in the last
    // bits): a few pixels may be off by more, none by much.
    assert!((off_lsctr as f64) < 0.001 * pixels, "{off_lsctr} pixels off");
    assert!(worst_lsctr < 1e-3, "Lsctr off by {worst_lsctr} of the peak");
    assert_eq!(differing, 0);
    assert!(masked >= 6);
}

#[test]
fn composite_into_blends_transmittance_and_inscatter_into_the_host_target() {
    let ctx = common::gpu();
    let (device, queue) = (&ctx.device, &ctx.queue);
    let scene = resolve_scene("dragon").unwrap();
    let camera = crepuscular::scene::Camera { size: SIZE, ..scene.camera.clone() };
    let mut host = Renderer::new(&ctx, &scene, RenderOptions::new(SIZE, Method::Naive)).unwrap();
    let mut renderer = Renderer::new(&ctx, &scene, RenderOptions::new(SIZE, Method::Hybrid)).unwrap();
    host.render(&ctx, &scene, 40).unwrap();
    let format = wgpu::TextureFormat::Rgba32Float;
    let target = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("host hdr"),
        size: wgpu::Extent3d { width: SIZE[0], height: SIZE[1], depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view = target.create_view(&Default::default());
    let colour = [0.5f32, 0.25, 2.0];
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        // The host's own colour.
        let clear = wgpu::Color { r: colour[0] as f64, g: colour[1] as f64, b: colour[2] as f64, a: 1.0 };
        let _ = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &view,
                resolve_target: None,
                depth_slice: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(clear), store: wgpu::StoreOp::Store },
            })],
            ..Default::default()
        });
    }
    let depth = HostDepth { view: host.depth_view(), clip_from_view: camera.clip_from_view(CAMERA_NEAR) };
    renderer.record_with_depth(device, queue, &mut encoder, &scene, 40, &depth).unwrap();
    renderer.composite_into(device, &mut encoder, &view, format);
    queue.submit([encoder.finish()]);
    renderer.collect_all(device).unwrap();
    ctx.take_uncaptured().unwrap();
    let out = read_rgba32f(&ctx, &target).unwrap();
    let (surface, lsctr) = (renderer.read_surface(&ctx).unwrap(), renderer.read_lsctr(&ctx).unwrap());
    let sigma_t = scene.medium.sigma_t();
    let mut worst = 0f32;
    for ((o, s), l) in out.iter().zip(&surface).zip(&lsctr) {
        for c in 0..3 {
            let want = colour[c] * (-sigma_t[c] * s[3]).exp() + l[c];
            worst = worst.max((o[c] - want).abs() / want.abs().max(1e-3));
        }
        assert_eq!(o[3], 1.0, "alpha kept");
    }
    eprintln!("composite: worst relative error {worst:e}");
    assert!(worst < 1e-5, "{worst}");
}

#[test]
fn objects_moved_by_the_host_on_the_host_depth_path_stay_bit_exact() {
    let ctx = common::gpu();
    let (device, queue) = (&ctx.device, &ctx.queue);
    let mut scene = resolve_scene("bunny").unwrap();
    let camera = crepuscular::scene::Camera { size: SIZE, ..scene.camera.clone() };
    let clip_from_view = camera.clip_from_view(CAMERA_NEAR);
    // The motionless shadow casters, moved by the host every frame (the bunny keeps its motion).
    let moved: Vec<usize> = (0..scene.objects.len())
        .filter(|&i| scene.objects[i].motion.is_none() && scene.objects[i].casts_shadows)
        .collect();
    assert!(!moved.is_empty());
    let rest: Vec<_> = moved.iter().map(|&i| scene.objects[i].transform.translate).collect();
    let mut host = Renderer::new(&ctx, &scene, RenderOptions::new(SIZE, Method::Hybrid)).unwrap();
    let exact = RenderOptions {
        mask: MaskKind::Exact,
        reuse: Reuse::Never,
        fallback_coverage: 2.0,
        ..RenderOptions::new(SIZE, Method::Adaptive)
    };
    let mut adaptive = Renderer::from_device(device, queue, &scene, exact).unwrap();
    let mut full =
        Renderer::from_device(device, queue, &scene, RenderOptions { reuse: Reuse::ALWAYS, ..exact }).unwrap();
    let (mut differing, mut masked) = (0, 0);
    for k in 30..36 {
        for (&i, r) in moved.iter().zip(&rest) {
            scene.objects[i].transform.translate = *r + glam::Vec3::new(0.04, 0.0, -0.03) * (k - 30) as f32;
        }
        host.render(&ctx, &scene, k).unwrap();
        let depth = HostDepth { view: host.depth_view(), clip_from_view };
        let mut encoder = device.create_command_encoder(&Default::default());
        let t = adaptive.record_with_depth(device, queue, &mut encoder, &scene, k, &depth).unwrap();
        full.record_with_depth(device, queue, &mut encoder, &scene, k, &depth).unwrap();
        queue.submit([encoder.finish()]);
        adaptive.collect(device).unwrap();
        full.collect(device).unwrap();
        masked += usize::from(!t.full);
        differing += compare_bits(&adaptive.read_scatter(&ctx).unwrap(), &full.read_scatter(&ctx).unwrap()).differing;
    }
    ctx.take_uncaptured().unwrap();
    eprintln!("host-moved objects, host depth: {differing} differing over {masked} masked frames");
    assert_eq!(differing, 0);
    assert_eq!(masked, 5, "the history was thrown away");
}
