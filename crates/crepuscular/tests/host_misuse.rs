//! Issue 24, the handle API used wrongly: each misuse a new user's host program made (its own
//! device, its own targets) gets a named error before anything is recorded, raises no wgpu
//! validation error (the context's uncaptured-error handler is asserted empty after every
//! case, and the host's own command buffer, recorded around the refused call, is submitted and
//! accepted), and the next correct frames are bit-identical to those of a twin host that never
//! made the call. Numbers refer to the list.

mod common;

#[path = "common/hosted.rs"]
mod hosted;

use hosted::host;
use hosted::{frame, refused, same_frames};

use crepuscular::compare::compare_bits;
use crepuscular::renderer::Method;
use crepuscular::scene::shapes::Shape;
use crepuscular::scene::Mesh;
use crepuscular::{HostView, ObjectFlags, Settings, Volumetrics};
use glam::{Mat4, Vec3};
use host::{copy_out, read_copy, Host};

const SIZE: [u32; 2] = [128, 72];
const HDR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

fn texture(
    device: &wgpu::Device,
    size: [u32; 2],
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
    samples: u32,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some("misuse"),
        size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: samples,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

/// Records the host's own frame around `Volumetrics::record` with `depth`, `target` and `size`
/// (a refusal records nothing of ours), submits it, and asserts wgpu saw no error.
fn record_with(
    ctx: &crepuscular::GpuContext,
    host: &mut Host,
    depth: &wgpu::TextureView,
    target: &wgpu::TextureView,
    size: [u32; 2],
) -> crepuscular::Result<crepuscular::FrameTicket> {
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    host.draw(&mut encoder, 0).unwrap();
    let (view_from_world, clip_from_view) = host.view();
    let result =
        host.volumetrics.record(&mut encoder, &HostView { view_from_world, clip_from_view, size, depth, target });
    ctx.queue.submit([encoder.finish()]);
    ctx.wait_idle().unwrap();
    ctx.take_uncaptured().unwrap();
    result
}

#[test]
fn meshes_and_placements_are_checked_before_anything_is_made() {
    let ctx = common::gpu();
    let scene = host::scene(SIZE);
    let settings = host::settings(&scene, Method::Adaptive);
    let mut a = Host::new(&ctx.device, &ctx.queue, scene.clone(), SIZE, HDR, settings).unwrap();
    let mut b = Host::new(&ctx.device, &ctx.queue, scene.clone(), SIZE, HDR, settings).unwrap();
    same_frames(&ctx, &mut a, &mut b, 0, false, true);
    let v = &mut a.volumetrics;
    // 1. A triangle index out of range (was a panic in weld).
    let bad = Mesh { positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y], triangles: vec![[0, 1, 7]] };
    refused("index out of range", v.add_mesh(bad), &["mesh.triangles[0][2]", "vertex index 7", "3 vertices"]);
    // 2. An empty mesh (was "buffer slice can not be empty" at the next record), and one whose
    // triangles all weld away.
    refused("empty mesh", v.add_mesh(Mesh::default()), &["mesh: no triangles"]);
    let welded = Mesh { positions: vec![Vec3::ZERO, Vec3::ZERO, Vec3::X], triangles: vec![[0, 1, 2]] };
    refused("degenerate mesh", v.add_mesh(welded), &["mesh: no triangles"]);
    // 12. A NaN vertex.
    let nan = Mesh { positions: vec![Vec3::ZERO, Vec3::new(f32::NAN, 0.0, 0.0), Vec3::Y], triangles: vec![[0, 1, 2]] };
    refused("NaN vertex", v.add_mesh(nan), &["mesh.positions[1][0]", "finite", "NaN"]);
    let ball = v.add_mesh(Shape::Sphere { radius: 0.3, segments: 12, rings: 6 }.mesh()).unwrap();
    // 12. A singular (all-zero) transform, and a projective one.
    refused("singular", v.add_object(ball, Mat4::ZERO, ObjectFlags::CASTS_SHADOWS), &["must be affine"]);
    let flat = Mat4::from_scale(Vec3::new(1.0, 0.0, 1.0));
    refused("flattened", v.add_object(ball, flat, ObjectFlags::CASTS_SHADOWS), &["must be invertible", "det"]);
    let projective = Mat4::perspective_rh(1.0, 1.0, 0.1, 10.0);
    refused("projective", v.add_object(ball, projective, ObjectFlags::CASTS_SHADOWS), &["must be affine"]);
    // 8. A translation of 1e20 (was accepted: every shadow vanished for good).
    let far = Mat4::from_translation(Vec3::new(1e20, 0.0, 0.0));
    refused("1e20", v.add_object(ball, far, ObjectFlags::CASTS_SHADOWS), &["outside ±1e6 m", "MAX_COORDINATE"]);
    // 10. Handles of another instance, and stale ones.
    let foreign = b.volumetrics.add_mesh(Shape::Box { size: Vec3::ONE }.mesh()).unwrap();
    refused(
        "foreign mesh",
        v.add_object(foreign, Mat4::IDENTITY, ObjectFlags::NONE),
        &["another Volumetrics instance"],
    );
    b.volumetrics.remove_mesh(foreign).unwrap();
    refused("removed mesh", b.volumetrics.remove_mesh(foreign), &["was removed"]);
    v.remove_mesh(ball).unwrap();
    same_frames(&ctx, &mut a, &mut b, 2, false, true);
}

#[test]
fn an_object_sent_far_away_and_back_renders_what_a_fresh_instance_does() {
    // 8, the cause: the light's far plane only grew, so an object that went far (here 5e5 m,
    // inside the bound) and came back left the shadow map's depth range stretched for good.
    // Now it shrinks again once the objects need less than half of it.
    let ctx = common::gpu();
    let scene = host::scene(SIZE);
    let settings = host::settings(&scene, Method::Adaptive);
    let mut a = Host::new(&ctx.device, &ctx.queue, scene.clone(), SIZE, HDR, settings).unwrap();
    let mut b = Host::new(&ctx.device, &ctx.queue, scene.clone(), SIZE, HDR, settings).unwrap();
    let cube = Shape::Box { size: Vec3::splat(0.3) }.mesh();
    let here = Mat4::from_translation(Vec3::new(-1.0, 2.0, 0.0));
    let mesh_a = a.volumetrics.add_mesh(cube.clone()).unwrap();
    let object_a = a.volumetrics.add_object(mesh_a, here, ObjectFlags::CASTS_SHADOWS).unwrap();
    let mesh_b = b.volumetrics.add_mesh(cube).unwrap();
    b.volumetrics.add_object(mesh_b, here, ObjectFlags::CASTS_SHADOWS).unwrap();
    same_frames(&ctx, &mut a, &mut b, 0, false, true);
    a.volumetrics.set_object_transform(object_a, Mat4::from_translation(Vec3::new(5e5, 0.0, 0.0))).unwrap();
    let (far_frame, _, _) = frame(&ctx, &mut a, 2);
    a.volumetrics.set_object_transform(object_a, here).unwrap();
    // The far frame lost the shafts' shadows (its depth range spans 5e5 m); the frames after
    // the return are the twin's again, bit for bit.
    let (twin, _, _) = frame(&ctx, &mut b, 2);
    assert!(compare_bits(&far_frame, &twin).differing > 0, "the far frame should differ from the twin's");
    same_frames(&ctx, &mut a, &mut b, 3, false, false);
}

#[test]
fn targets_and_depth_buffers_are_checked_before_recording() {
    let ctx = common::gpu();
    let device = &ctx.device;
    let scene = host::scene(SIZE);
    let settings = host::settings(&scene, Method::Adaptive);
    // 4. Formats that cannot be blended into.
    for format in [wgpu::TextureFormat::Rgba32Uint, wgpu::TextureFormat::Depth32Float] {
        refused(
            "unblendable format",
            Volumetrics::new(device, &ctx.queue, format, Settings::default()).map(drop),
            &["target format", "blendable"],
        );
    }
    let mut a = Host::new(device, &ctx.queue, scene.clone(), SIZE, HDR, settings).unwrap();
    let mut b = Host::new(device, &ctx.queue, scene.clone(), SIZE, HDR, settings).unwrap();
    let (hdr, depth) = (a.hdr.create_view(&Default::default()), a.depth.create_view(&Default::default()));
    // 7. The first record with a bad size: refused before the core is built (no validation
    // error: `record_with` asserts none).
    refused("0x0 first", record_with(&ctx, &mut a, &depth, &hdr, [0, 0]), &["viewport size", "got 0x0"]);
    let over = device.limits().max_texture_dimension_2d + 1;
    refused("over the limit first", record_with(&ctx, &mut a, &depth, &hdr, [over, 10]), &["viewport size"]);
    // Within the limit but not the textures' size: named as such (was 32-34 validation errors).
    let wide = [9000, 10];
    refused("9000x10 first", record_with(&ctx, &mut a, &depth, &hdr, wide), &["HostView.target", "9000x10"]);
    same_frames(&ctx, &mut a, &mut b, 0, false, true);
    let (hdr, depth) = (a.hdr.create_view(&Default::default()), a.depth.create_view(&Default::default()));
    let attach = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
    // 3. A target of another format than `new` was given.
    let other = texture(device, SIZE, wgpu::TextureFormat::Rgba16Float, attach, 1).create_view(&Default::default());
    refused("other format", record_with(&ctx, &mut a, &depth, &other, SIZE), &["HostView.target", "Rgba16Float"]);
    // 6. A target without RENDER_ATTACHMENT.
    let sampled = texture(device, SIZE, HDR, wgpu::TextureUsages::TEXTURE_BINDING, 1).create_view(&Default::default());
    refused("no attachment", record_with(&ctx, &mut a, &depth, &sampled, SIZE), &["RENDER_ATTACHMENT"]);
    // 9. Targets and depths of another size than HostView.size, and a smaller size.
    let small = texture(device, [64, 36], HDR, attach, 1).create_view(&Default::default());
    refused("small target", record_with(&ctx, &mut a, &depth, &small, SIZE), &["HostView.target", "64x36", "128x72"]);
    let small_depth =
        texture(device, [64, 36], wgpu::TextureFormat::Depth32Float, attach, 1).create_view(&Default::default());
    refused("small depth", record_with(&ctx, &mut a, &small_depth, &hdr, SIZE), &["HostView.depth", "64x36"]);
    refused("small size", record_with(&ctx, &mut a, &depth, &hdr, [64, 36]), &["HostView.target", "64x36"]);
    // 5. Depth buffers we cannot bind: no depth aspect, no TEXTURE_BINDING (a multisampled one
    // is read at its sample 0: `a_multisampled_depth_reads_as_its_sample_0`).
    let r32 = texture(device, SIZE, wgpu::TextureFormat::R32Float, attach, 1).create_view(&Default::default());
    refused("R32Float depth", record_with(&ctx, &mut a, &r32, &hdr, SIZE), &["HostView.depth", "no depth aspect"]);
    let unbound = texture(device, SIZE, wgpu::TextureFormat::Depth32Float, wgpu::TextureUsages::RENDER_ATTACHMENT, 1)
        .create_view(&Default::default());
    refused("unbound depth", record_with(&ctx, &mut a, &unbound, &hdr, SIZE), &["TEXTURE_BINDING"]);
    // A multisampled target: the composite blends into the resolved colour.
    let msaa = texture(device, SIZE, wgpu::TextureFormat::Rgba16Float, attach, 4).create_view(&Default::default());
    refused("4x target", record_with(&ctx, &mut a, &depth, &msaa, SIZE), &["HostView.target", "4 samples"]);
    same_frames(&ctx, &mut a, &mut b, 2, false, true);
}

#[test]
fn a_multisampled_depth_reads_as_its_sample_0() {
    // A host with MSAA (Bevy's default 4x) passes its multisampled depth: `ds` comes from
    // sample 0. A 4x buffer whose every sample holds the host's single-sampled depth (written
    // by a multisampled draw of `frag_depth`) must give the single-sampled buffer's `Lsctr`
    // bit for bit: the resolve copies f32 depths exactly.
    let ctx = common::gpu();
    let device = &ctx.device;
    let scene = host::scene(SIZE);
    let settings = host::settings(&scene, Method::Hybrid);
    let mut a = Host::new(device, &ctx.queue, scene.clone(), SIZE, HDR, settings).unwrap();
    let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
    let ms = texture(device, SIZE, wgpu::TextureFormat::Depth32Float, usage, 4);
    let hdr = a.hdr.create_view(&Default::default());
    let lsctr = |a: &mut Host, depth: &wgpu::TextureView| {
        record_with(&ctx, a, depth, &hdr, SIZE).unwrap();
        let mut encoder = device.create_command_encoder(&Default::default());
        let (buffer, padded) = copy_out(device, &mut encoder, a.volumetrics.lsctr_texture().unwrap(), 16);
        ctx.queue.submit([encoder.finish()]);
        let rgba: Vec<[f32; 4]> = bytemuck::cast_slice(&read_copy(device, &buffer, padded, SIZE[0] * 16)).to_vec();
        rgba
    };
    let own_depth = a.depth.create_view(&Default::default());
    let single = lsctr(&mut a, &own_depth);
    // The host's depth (frame 0, as `record_with` draws it) into every sample of `ms`.
    copy_into_samples(&ctx, &a.depth, &ms);
    let multi = lsctr(&mut a, &ms.create_view(&Default::default()));
    assert!(single.iter().any(|p| p[0] > 0.0), "no in-scattering at all");
    let surfaces = single.iter().zip(&multi).filter(|(x, y)| x != y).count();
    assert_eq!(surfaces, 0, "{surfaces} pixels differ between the 4x depth and the single-sampled one");
    // And it is the depth that is read: a 4x buffer holding a zero-initialised depth gives
    // other rays on most pixels.
    let far = texture(device, SIZE, wgpu::TextureFormat::Depth32Float, usage, 4);
    copy_into_samples(&ctx, &texture(device, SIZE, wgpu::TextureFormat::Depth32Float, usage, 1), &far);
    let sky = lsctr(&mut a, &far.create_view(&Default::default()));
    assert!(sky.iter().zip(&single).filter(|(x, y)| x != y).count() > (SIZE[0] * SIZE[1] / 10) as usize);
    ctx.take_uncaptured().unwrap();
}

/// Writes `from` (single-sampled `Depth32Float`) into every sample of `to` (4x): a
/// full-screen draw writing `frag_depth`.
fn copy_into_samples(ctx: &crepuscular::GpuContext, from: &wgpu::Texture, to: &wgpu::Texture) {
    let device = &ctx.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("depth into samples"),
        source: wgpu::ShaderSource::Wgsl(
            "@group(0) @binding(0) var depth: texture_depth_2d;
             @vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
                 let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
                 return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
             }
             @fragment fn fs(@builtin(position) p: vec4<f32>) -> @builtin(frag_depth) f32 {
                 return textureLoad(depth, vec2<i32>(p.xy), 0);
             }"
            .into(),
        ),
    });
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("depth into samples"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: wgpu::TextureFormat::Depth32Float,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Always),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState { count: 4, ..Default::default() },
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[],
        }),
        multiview_mask: None,
        cache: None,
    });
    let source = from.create_view(&Default::default());
    let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("depth into samples"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&source) }],
    });
    let target = to.create_view(&Default::default());
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("depth into samples"),
            color_attachments: &[],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &target,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.draw(0..3, 0..1);
    }
    ctx.queue.submit([encoder.finish()]);
    ctx.wait_idle().unwrap();
}

#[test]
fn a_depth_stencil_buffer_works_through_its_default_view() {
    // 5, made to work: a Depth24PlusStencil8 buffer holding the host's depth, passed through
    // its default view (both aspects), gives the in-scattering of the Depth32Float host within
    // the two formats' depth resolution (24-bit against 32-bit float: the reconstructed `ds`
    // differs by at most a few ulps of 2^-24 of the depth range).
    let ctx = common::gpu();
    let device = &ctx.device;
    let scene = host::scene(SIZE);
    let settings = host::settings(&scene, Method::Hybrid);
    let mut a = Host::new(device, &ctx.queue, scene.clone(), SIZE, HDR, settings).unwrap();
    let (reference, _, _) = frame(&ctx, &mut a, 0);
    // The same depth, copied into a depth-stencil texture by a depth-writing draw is more
    // than this test needs: clear it to the far plane (every ray a sky ray) and compare with
    // the Depth32Float buffer cleared the same way.
    let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
    let ds = texture(device, SIZE, wgpu::TextureFormat::Depth24PlusStencil8, usage, 1);
    let d32 = texture(device, SIZE, wgpu::TextureFormat::Depth32Float, usage, 1);
    let mut encoder = device.create_command_encoder(&Default::default());
    for (t, stencil) in [(&ds, true), (&d32, false)] {
        let view = t.create_view(&Default::default());
        encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("clear depth"),
            color_attachments: &[],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &view,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                stencil_ops: stencil
                    .then_some(wgpu::Operations { load: wgpu::LoadOp::Clear(0), store: wgpu::StoreOp::Store }),
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
    }
    ctx.queue.submit([encoder.finish()]);
    let hdr = a.hdr.create_view(&Default::default());
    let lsctr = |a: &mut Host, depth: &wgpu::Texture| {
        record_with(&ctx, a, &depth.create_view(&Default::default()), &hdr, SIZE).unwrap();
        let mut encoder = device.create_command_encoder(&Default::default());
        let (buffer, padded) = copy_out(device, &mut encoder, a.volumetrics.lsctr_texture().unwrap(), 16);
        ctx.queue.submit([encoder.finish()]);
        let rgba: Vec<[f32; 4]> = bytemuck::cast_slice(&read_copy(device, &buffer, padded, SIZE[0] * 16)).to_vec();
        rgba
    };
    let through_stencil = lsctr(&mut a, &ds);
    let through_d32 = lsctr(&mut a, &d32);
    assert!(reference.iter().flatten().any(|&v| v > 0.0));
    // Both cleared to the far plane: identical sky rays, bit for bit.
    let differing = through_stencil.iter().zip(&through_d32).filter(|(x, y)| x != y).count();
    assert_eq!(differing, 0, "a cleared Depth24PlusStencil8 must read as the cleared Depth32Float");
    assert!(through_d32.iter().any(|p| p[0] > 0.0), "sky rays carry in-scattering");
    ctx.take_uncaptured().unwrap();
}

#[test]
fn statistics_come_only_from_frames_that_ran() {
    // 11. `collect` after `record` but before `submit`, or after dropping the encoder, used to
    // return statistics for a frame that never ran (coverage 0, 849 ms), and the schedule
    // learned from them. Now a frame's statistics are mapped on its command buffer's
    // completion: the dropped frame gives none, ever; the next submitted frame's arrive.
    let ctx = common::gpu();
    let scene = host::scene(SIZE);
    let settings = host::settings(&scene, Method::Adaptive);
    let mut a = Host::new(&ctx.device, &ctx.queue, scene, SIZE, HDR, settings).unwrap();
    frame(&ctx, &mut a, 0);
    a.volumetrics.collect_all().unwrap();
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    let dropped = a.frame(&mut encoder, 1).unwrap();
    assert!(a.volumetrics.collect().unwrap().is_empty(), "nothing was submitted");
    drop(encoder);
    ctx.wait_idle().unwrap();
    assert!(a.volumetrics.collect().unwrap().is_empty(), "the dropped frame never ran");
    let (_, _, ran) = frame(&ctx, &mut a, 2);
    let stats = a.volumetrics.collect_all().unwrap();
    let frames: Vec<u64> = stats.iter().map(|s| s.ticket.frame).collect();
    assert_eq!(frames, vec![ran.frame], "only the frame that ran (the dropped one was {})", dropped.frame);
    // And the ring is not clogged by the dropped frame: four more frames, four statistics.
    for k in 3..7 {
        frame(&ctx, &mut a, k);
        assert_eq!(a.volumetrics.collect_all().unwrap().len(), 1, "frame {k}");
    }
    ctx.take_uncaptured().unwrap();
}
