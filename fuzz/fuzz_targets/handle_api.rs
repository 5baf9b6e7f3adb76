//! The handle API (`Volumetrics`) driven by a sequence of calls decoded from the input, on the
//! process's one device (lavapipe where no GPU is present), as a host would make them: meshes
//! (small, empty, degenerate, NaN, indices out of range), objects added, moved and removed with
//! valid, stale and foreign handles and any transform (NaN, 1e20, singular), lights, media and
//! settings of any value, viewports from 0 to past the device's limit, and frames of 16×16 to
//! 64×64 recorded with a host depth buffer and target (sometimes of the wrong size or format,
//! sometimes never submitted).
//!
//! Asserted: no panic; every refusal is an `Err` and no call makes wgpu raise an error (the
//! context's uncaptured-error handler is empty after every submit); and after any sequence,
//! once the instance is set back to a canonical light, medium, settings and objects, its next
//! frame is bit-identical to a fresh instance's first frame of the same canonical state.
//!
//! Each input makes its own `Volumetrics` (inputs are independent and reproducible); its first
//! frame builds the passes, which on lavapipe takes up to seconds: run with a long `-timeout`
//! (scripts/fuzz.sh gives this target 60 s). The memory budgets decoded are at most 64 MiB, so
//! no input asks for more than that of GPU memory (the fuzzer runs under `-rss_limit_mb`).
#![no_main]

use std::sync::OnceLock;

use crepuscular::gpu::context::ContextOptions;
use crepuscular::scene::shapes::Shape;
use crepuscular::scene::{FogBox, Light, LightKind, Medium, Mesh, Phase};
use crepuscular::{
    Base, GpuContext, HostView, MaskKind, MaskedPass, MeshId, Method, ObjectFlags, ObjectId, Precision, Reuse,
    ScatterScale, Settings, ShadowFilter, Volumetrics,
};
use glam::{Mat4, Vec3};
use libfuzzer_sys::fuzz_target;

const HDR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// The canonical frame's viewport.
const CANONICAL_SIZE: [u32; 2] = [32, 24];
/// Calls decoded from one input, at most.
const MAX_CALLS: usize = 24;
/// Frames recorded per input, at most (each rebuild costs time on lavapipe).
const MAX_FRAMES: usize = 4;

struct World {
    ctx: GpuContext,
    /// A second instance whose handles are foreign to every input's.
    other: std::sync::Mutex<(Volumetrics, MeshId, ObjectId)>,
    /// The canonical frame of a fresh instance.
    reference: Vec<u16>,
}

fn world() -> &'static World {
    static WORLD: OnceLock<World> = OnceLock::new();
    WORLD.get_or_init(|| {
        let ctx = GpuContext::new(ContextOptions { validation: true }).expect("a GPU adapter (lavapipe)");
        let mut other = Volumetrics::new(&ctx.device, &ctx.queue, HDR, Settings::default()).unwrap();
        let mesh = other.add_mesh(Shape::Box { size: Vec3::ONE }.mesh()).unwrap();
        let object = other.add_object(mesh, Mat4::IDENTITY, ObjectFlags::CASTS_SHADOWS).unwrap();
        let mut fresh = Volumetrics::new(&ctx.device, &ctx.queue, HDR, canonical_settings()).unwrap();
        canonical_objects(&mut fresh);
        let reference = canonical_frame(&ctx, &mut fresh);
        assert!(reference.iter().any(|&h| h != 0), "the canonical frame has no in-scattering");
        World { ctx, other: std::sync::Mutex::new((other, mesh, object)), reference }
    })
}

fn canonical_settings() -> Settings {
    Settings { method: Method::Naive, max_samples: 256, memory_budget: 64 << 20, ..Settings::default() }
}

fn canonical_light() -> Light {
    Light {
        kind: LightKind::Spot { target: Vec3::ZERO, cutoff_deg: 30.0 },
        position: Vec3::new(0.0, 3.0, 0.0),
        intensity: Vec3::splat(40.0),
        shadow_map_size: 256,
    }
}

fn canonical_medium() -> Medium {
    Medium { sigma_a: Vec3::splat(0.01), sigma_s: Vec3::splat(0.2), phase: Phase::Isotropic, bounds: None }
}

fn canonical_objects(v: &mut Volumetrics) {
    v.set_light_and_medium(canonical_light(), canonical_medium()).unwrap();
    let ball = v.add_mesh(Shape::Sphere { radius: 0.4, segments: 12, rings: 6 }.mesh()).unwrap();
    v.add_object(ball, Mat4::from_translation(Vec3::new(0.0, 1.5, 0.0)), ObjectFlags::CASTS_SHADOWS).unwrap();
}

fn view_matrices(size: [u32; 2]) -> (Mat4, Mat4) {
    let view = Mat4::look_at_rh(Vec3::new(0.0, 1.5, 5.0), Vec3::new(0.0, 1.2, 0.0), Vec3::Y);
    let proj = Mat4::perspective_rh(55f32.to_radians(), size[0] as f32 / size[1] as f32, 0.1, 100.0);
    (view, proj)
}

fn texture(
    device: &wgpu::Device,
    size: [u32; 2],
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some("fuzz host"),
        size: wgpu::Extent3d { width: size[0].max(1), height: size[1].max(1), depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

/// The host's targets of `size`: a depth buffer cleared to `depth` and a target cleared to black.
fn host_targets(
    device: &wgpu::Device,
    encoder: &mut wgpu::CommandEncoder,
    size: [u32; 2],
    depth: f32,
    format: wgpu::TextureFormat,
) -> (wgpu::Texture, wgpu::Texture) {
    let attach = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
    let d = texture(device, size, DEPTH, attach);
    let t = texture(device, size, format, attach | wgpu::TextureUsages::COPY_SRC);
    let (dv, tv) = (d.create_view(&Default::default()), t.create_view(&Default::default()));
    let _ = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("fuzz host clear"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: &tv,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
        })],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: &dv,
            depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(depth), store: wgpu::StoreOp::Store }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    (d, t)
}

/// The canonical frame of `v`: its target (`Rgba16Float`, cleared to black, so `L = Lsctr`)
/// read back as half-float bits.
fn canonical_frame(ctx: &GpuContext, v: &mut Volumetrics) -> Vec<u16> {
    let device = &ctx.device;
    let size = CANONICAL_SIZE;
    let mut encoder = device.create_command_encoder(&Default::default());
    let (d, t) = host_targets(device, &mut encoder, size, 1.0, HDR);
    let (view_from_world, clip_from_view) = view_matrices(size);
    let (dv, tv) = (d.create_view(&Default::default()), t.create_view(&Default::default()));
    let view = HostView { view_from_world, clip_from_view, size, depth: &dv, target: &tv };
    v.record(&mut encoder, &view).expect("the canonical frame is refused");
    let padded = (size[0] * 8).div_ceil(256) * 256;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("fuzz readback"),
        size: (padded * size[1]) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    encoder.copy_texture_to_buffer(
        t.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(size[1]),
            },
        },
        wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
    );
    ctx.queue.submit([encoder.finish()]);
    buffer.slice(..).map_async(wgpu::MapMode::Read, |r| r.expect("mapping"));
    device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    let data = buffer.slice(..).get_mapped_range();
    let out = data
        .chunks_exact(padded as usize)
        .flat_map(|row| bytemuck::cast_slice::<u8, u16>(&row[..size[0] as usize * 8]).to_vec())
        .collect();
    drop(data);
    buffer.unmap();
    v.collect_all().unwrap();
    no_gpu_error(ctx, "the canonical frame");
    out
}

fn no_gpu_error(ctx: &GpuContext, after: &str) {
    ctx.wait_idle().unwrap();
    if let Err(e) = ctx.take_uncaptured() {
        panic!("wgpu raised an error after {after}: {e}");
    }
}

/// Bytes of the input, read as needed (zeros past the end).
struct Input<'a>(&'a [u8]);

impl Input<'_> {
    fn byte(&mut self) -> u8 {
        match self.0.split_first() {
            Some((&b, rest)) => {
                self.0 = rest;
                b
            }
            None => 0,
        }
    }
    fn pick<T: Copy>(&mut self, from: &[T]) -> T {
        from[self.byte() as usize % from.len()]
    }
    fn done(&self) -> bool {
        self.0.is_empty()
    }
    /// A float: mostly ordinary values in ±8, sometimes an extreme one.
    fn float(&mut self) -> f32 {
        match self.byte() {
            0 => f32::NAN,
            1 => f32::INFINITY,
            2 => -1e20,
            3 => 1e20,
            4 => 5e5,
            5 => 0.0,
            6 => 1e-30,
            b => (b as f32 - 135.0) / 16.0,
        }
    }
    fn vec3(&mut self) -> Vec3 {
        Vec3::new(self.float(), self.float(), self.float())
    }
    fn positive(&mut self) -> f32 {
        self.pick(&[0.05, 0.2, 0.5, 1.0, 2.0, 0.0, -1.0, f32::NAN, 1e-7, 3e38, 0.01])
    }
    fn mesh(&mut self) -> Mesh {
        match self.byte() % 7 {
            0 => Shape::Box { size: Vec3::splat(self.positive().abs().clamp(0.01, 3.0)) }.mesh(),
            1 => {
                Shape::Sphere { radius: 0.3, segments: 3 + self.byte() as u32 % 12, rings: 2 + self.byte() as u32 % 6 }
                    .mesh()
            }
            2 => Mesh::default(),
            3 => Mesh { positions: vec![Vec3::ZERO, Vec3::ZERO, Vec3::X], triangles: vec![[0, 1, 2]] },
            4 => {
                Mesh { positions: vec![Vec3::ZERO, Vec3::new(f32::NAN, 0.0, 0.0), Vec3::Y], triangles: vec![[0, 1, 2]] }
            }
            _ => {
                // A soup from the input: up to 8 vertices, 8 triangles, indices a little past the end.
                let n = 1 + self.byte() as usize % 8;
                let positions = (0..n).map(|_| self.vec3()).collect();
                let t = self.byte() as usize % 9;
                let triangles = (0..t).map(|_| [0; 3].map(|_: u32| self.byte() as u32 % (n as u32 + 2))).collect();
                Mesh { positions, triangles }
            }
        }
    }
    fn transform(&mut self) -> Mat4 {
        match self.byte() % 8 {
            0 => Mat4::ZERO,
            1 => Mat4::from_scale(Vec3::new(1.0, 0.0, 1.0)),
            2 => Mat4::perspective_rh(1.0, 1.0, 0.1, 10.0),
            3 => Mat4::from_cols_array(&[0; 16].map(|_: i32| self.float())),
            _ => {
                let scale = self.pick(&[1.0, 0.5, 2.0, 1e-7, 1e6, -1.0]);
                let axis = self.vec3().normalize_or(Vec3::Y);
                Mat4::from_scale_rotation_translation(
                    Vec3::splat(scale),
                    glam::Quat::from_axis_angle(axis, self.float()),
                    self.vec3(),
                )
            }
        }
    }
    fn light(&mut self) -> Light {
        let kind = match self.byte() % 3 {
            0 => LightKind::Point,
            1 => {
                LightKind::Spot { target: self.vec3(), cutoff_deg: self.pick(&[30.0, 1.0, 80.0, 0.5, 89.0, f32::NAN]) }
            }
            _ => LightKind::Directional {
                direction: self.pick(&[Vec3::NEG_Y, Vec3::new(0.3, -1.0, 0.2).normalize(), Vec3::ZERO, Vec3::X * 2.0]),
            },
        };
        let shadow_map_size = self.pick(&[256, 16, 100, 512, 1024, 2048, 4096, 8192, 15, 0, 9000]);
        let intensity =
            self.pick(&[Vec3::splat(20.0), Vec3::ZERO, Vec3::splat(-1.0), Vec3::splat(1e9), Vec3::splat(f32::NAN)]);
        Light { kind, position: self.vec3(), intensity, shadow_map_size }
    }
    fn medium(&mut self) -> Medium {
        let sigma = |i: &mut Self| {
            i.pick(&[Vec3::splat(0.1), Vec3::ZERO, Vec3::splat(-0.1), Vec3::splat(1e5), Vec3::splat(f32::NAN)])
        };
        let phase = match self.byte() % 3 {
            0 => Phase::Isotropic,
            _ => Phase::HenyeyGreenstein(self.pick(&[0.4, -0.5, 0.99, -1.5, f32::NAN])),
        };
        let bounds = match self.byte() % 3 {
            0 => None,
            _ => Some(FogBox { min: self.vec3(), max: self.vec3() }),
        };
        Medium { sigma_a: sigma(self), sigma_s: sigma(self), phase, bounds }
    }
    fn settings(&mut self) -> Settings {
        Settings {
            method: self.pick(&Method::ALL),
            base: self.pick(&[Base::Hybrid, Base::Analytic]),
            scatter_scale: self.pick(&[
                ScatterScale::Full,
                ScatterScale::from_divisor(2).unwrap(),
                ScatterScale::from_divisor(4).unwrap(),
            ]),
            mask: self.pick(&[MaskKind::Exact, MaskKind::Thesis, MaskKind::All]),
            reuse: self.pick(&[Reuse::THESIS, Reuse::Never, Reuse::ALWAYS]),
            fallback_coverage: self.pick(&[0.85, 2.0, 0.0, f64::NAN]),
            precision: self.pick(&[None, Some(Precision::Coarse), Some(Precision::Runs), Some(Precision::Fine)]),
            masked_pass: self.pick(&[MaskedPass::Tiles, MaskedPass::Stencil]),
            march_step: self.pick(&[0.05, 0.2, 0.0, -0.05, f32::NAN, 1e-4]),
            max_samples: self.pick(&[256, 16, 1, 0, 70000]),
            shadow_filter: self.pick(&[
                None,
                Some(ShadowFilter::Bilinear),
                Some(ShadowFilter::Hard),
                Some(ShadowFilter::Box),
            ]),
            // Never the default (640 MiB): the fuzzer's RSS limit is 1 GB.
            memory_budget: self.pick(&[64 << 20, 16 << 20, 4 << 20, 1 << 20, 0]),
        }
    }
    fn size(&mut self) -> [u32; 2] {
        match self.byte() % 8 {
            0 => [0, 0],
            1 => [100_000, 16],
            _ => [16 + self.byte() as u32 % 49, 16 + self.byte() as u32 % 49],
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let w = world();
    let ctx = &w.ctx;
    let device = &ctx.device;
    let mut input = Input(data);
    let settings = Settings { memory_budget: 64 << 20, ..Settings::default() };
    let Ok(mut v) = Volumetrics::new(device, &ctx.queue, HDR, settings) else { panic!("new refused the defaults") };
    let mut meshes: Vec<MeshId> = Vec::new();
    let mut objects: Vec<ObjectId> = Vec::new();
    let (mut calls, mut frames) = (0, 0);
    while !input.done() && calls < MAX_CALLS {
        calls += 1;
        let op = input.byte() % 13;
        let foreign = || w.other.lock().unwrap().1;
        let foreign_object = || w.other.lock().unwrap().2;
        let mesh_handle = |input: &mut Input, meshes: &[MeshId]| match (input.byte() as usize, meshes.len()) {
            (255, _) | (_, 0) => foreign(),
            (k, n) => meshes[k % n],
        };
        let object_handle = |input: &mut Input, objects: &[ObjectId]| match (input.byte() as usize, objects.len()) {
            (255, _) | (_, 0) => foreign_object(),
            (k, n) => objects[k % n],
        };
        match op {
            0 | 1 => {
                let mesh = input.mesh();
                if let Ok(id) = v.add_mesh(mesh) {
                    meshes.push(id);
                }
            }
            2 => {
                let m = mesh_handle(&mut input, &meshes);
                let _ = v.remove_mesh(m);
            }
            3 | 4 => {
                let m = mesh_handle(&mut input, &meshes);
                let t = input.transform();
                let flags = if input.byte() % 4 == 0 { ObjectFlags::NONE } else { ObjectFlags::CASTS_SHADOWS };
                if let Ok(id) = v.add_object(m, t, flags) {
                    objects.push(id);
                }
            }
            5 => {
                let o = object_handle(&mut input, &objects);
                let _ = v.remove_object(o);
            }
            6 => {
                let o = object_handle(&mut input, &objects);
                let t = input.transform();
                let _ = v.set_object_transform(o, t);
            }
            7 => {
                let light = input.light();
                let _ = v.set_light(light);
            }
            8 => {
                let medium = input.medium();
                if input.byte() % 2 == 0 {
                    let _ = v.set_medium(medium);
                } else {
                    let light = input.light();
                    let _ = v.set_light_and_medium(light, medium);
                }
            }
            9 => {
                let s = input.settings();
                let _ = v.set_settings(s);
            }
            10 => {
                let size = input.size();
                let _ = v.resize(size);
            }
            11 => {
                match input.byte() % 3 {
                    0 => v.reset_history(),
                    1 => drop(v.collect()),
                    _ => drop(v.collect_all()),
                }
                no_gpu_error(ctx, "collect");
            }
            _ if frames < MAX_FRAMES => {
                frames += 1;
                let size = input.size();
                let depth = input.pick(&[1.0, 0.5, 0.999, 0.0]);
                let mut encoder = device.create_command_encoder(&Default::default());
                // Mostly matching targets; sometimes of another size or format (refused).
                let (tsize, format) = match input.byte() % 8 {
                    0 => ([size[0] / 2, size[1]], HDR),
                    1 => (size, wgpu::TextureFormat::Rgba32Float),
                    _ => (size, HDR),
                };
                let tsize = [tsize[0].clamp(1, 256), tsize[1].clamp(1, 256)];
                let (d, t) = host_targets(device, &mut encoder, tsize, depth, format);
                let (view_from_world, clip_from_view) = view_matrices(tsize);
                let (dv, tv) = (d.create_view(&Default::default()), t.create_view(&Default::default()));
                let view = HostView { view_from_world, clip_from_view, size, depth: &dv, target: &tv };
                let _ = v.record(&mut encoder, &view);
                if input.byte() % 8 == 0 {
                    drop(encoder); // never submitted
                } else {
                    ctx.queue.submit([encoder.finish()]);
                }
                let _ = v.collect();
                no_gpu_error(ctx, "a frame");
            }
            _ => {}
        }
    }
    // Back to the canonical state: every object removed, the canonical light, medium, settings
    // and objects; the next frame must be a fresh instance's.
    for o in objects {
        let _ = v.remove_object(o);
    }
    for m in meshes {
        let _ = v.remove_mesh(m);
    }
    v.set_settings(canonical_settings()).expect("the canonical settings are refused");
    canonical_objects(&mut v);
    v.reset_history();
    let frame = canonical_frame(ctx, &mut v);
    let differing = frame.iter().zip(&w.reference).filter(|(a, b)| a != b).count();
    assert_eq!(
        differing, 0,
        "the canonical frame after the calls differs from a fresh instance's in {differing} values"
    );
});
