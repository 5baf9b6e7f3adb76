//! Bevy's own volumetric fog against crepuscular's, side by side in one Bevy app and one scene:
//! the error of each against a converged reference, and what each adds to Bevy's frame.
//!
//! ```text
//! cargo run --release -p bevy_crepuscular --example versus_bevy_fog -- \
//!     --light spot --size 640x360 --frames 8 --out target/versus-bevy
//! ```
//!
//! The scene: a floor, a back wall and a grate of bars under a spot light (`--light spot`) or
//! the sun (`--light sun`), a box moving through the light, a fog volume filling the room with
//! the camera inside it. Each configuration is a camera of its own, drawn alone:
//!
//! - Bevy's fog (`VolumetricFog`, ambient off, no jitter: its defaults) at its default 64 steps,
//!   at 4× that and at 1024 (its own converged limit, to split its step error from its model);
//! - crepuscular through the plugin: its default (adaptive over analytic), `analytic` at full
//!   and half scattering resolution;
//! - the reference: crepuscular's `naive` ray march at a 5 mm step (a quadrature independent of
//!   the analytic walk) over the same shadow map.
//!
//! **Error** is the final HDR image's (Bevy's surfaces plus the fog, tone mapping off) mean
//! relative difference from the reference's, Σ|a − r| / Σ|r| over RGB, and the same sum over
//! the fog's own signal, Σ|a − r| / Σ|r − n| (`n`: the frame without fog), with the box at one
//! pose after the image stopped changing. **Cost** is the GPU time of the camera's `Core3d`
//! frame (timestamps before `Prepass` and after `PostProcess`) less the frame without fog, the
//! median over `--frames` frames with the box moving (so our reuse recomputes what it moved
//! through, as in a game); the wall time of the same difference beside it.
//!
//! Bevy's model is not ours, and the differences that remain with the same medium are stated
//! where the results are written (docs/BENCHMARKS.md, "In Bevy"): its point and spot lights
//! scatter without a phase function (4π× the isotropic phase's light at g = 0; the `spot` run
//! adds Bevy rows with `FogVolume::light_intensity` = 1/(4π) so the step error can be read), its
//! light-side attenuation is one constant, `exp(−σt · r)` with `r` the volume's bounding
//! radius, and its spot cone is `smoothstep`-free only with `inner_angle = outer_angle` (set).
//!
//! Writes `results.md` (the table), `chart.png` (error against cost) and one tone-mapped crop
//! per configuration (`crop-*.png`) into `--out`.

// Bevy systems take their resources as arguments (Bevy's own crates allow these lints).
#![allow(clippy::too_many_arguments, clippy::type_complexity)]

use std::f32::consts::PI;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use bevy::app::PluginsState;
use bevy::asset::RenderAssetUsages;
use bevy::camera::{Exposure, Hdr, RenderTarget};
use bevy::core_pipeline::tonemapping::Tonemapping;
use bevy::core_pipeline::{Core3d, Core3dSystems};
use bevy::image::Image;
use bevy::light::{FogVolume, VolumetricFog, VolumetricLight};
use bevy::prelude::*;
use bevy::render::render_asset::RenderAssets;
use bevy::render::render_resource::{TextureFormat, TextureUsages};
use bevy::render::renderer::{RenderContext, RenderDevice, RenderQueue, ViewQuery};
use bevy::render::sync_world::MainEntity;
use bevy::render::texture::GpuImage;
use bevy::render::view::Msaa;
use bevy::render::RenderApp;
use bevy::window::ExitCondition;
use bevy_crepuscular::crepuscular::options::{Method, ScatterScale};
use bevy_crepuscular::readback::read_rgba32f;
use bevy_crepuscular::{Crepuscular, CrepuscularPlugin, CrepuscularStats, Settings};

/// What a configuration draws.
#[derive(Clone, Copy)]
enum Fog {
    None,
    /// Bevy's `VolumetricFog` with this step count; `phase_matched`: the fog volume's
    /// `light_intensity` at 1/(4π) for this camera (Bevy's punctual lights have no phase).
    Bevy {
        steps: u32,
        phase_matched: bool,
    },
    Ours(Settings),
}

struct Config {
    label: &'static str,
    fog: Fog,
}

#[derive(Clone, Copy, PartialEq)]
enum LightKind {
    Spot,
    Sun,
}

struct Args {
    size: [u32; 2],
    frames: usize,
    light: LightKind,
    out: PathBuf,
}

fn parse_args() -> Args {
    let mut args =
        Args { size: [640, 360], frames: 8, light: LightKind::Spot, out: PathBuf::from("target/versus-bevy") };
    let mut it = std::env::args().skip(1);
    let usage = "arguments: --light spot|sun, --size WxH, --frames N, --out DIR";
    while let Some(arg) = it.next() {
        let mut value = || it.next().unwrap_or_else(|| panic!("{arg} takes a value ({usage})"));
        match arg.as_str() {
            "--size" => {
                let v = value();
                let (w, h) = v.split_once('x').unwrap_or_else(|| panic!("--size {v}: expected WxH"));
                args.size = [w.parse().expect("--size: width"), h.parse().expect("--size: height")];
            }
            "--frames" => args.frames = value().parse().expect("--frames takes a number"),
            "--light" => {
                args.light = match value().as_str() {
                    "spot" => LightKind::Spot,
                    "sun" => LightKind::Sun,
                    other => panic!("--light {other}: spot or sun"),
                }
            }
            "--out" => args.out = PathBuf::from(value()),
            other => panic!("unknown argument {other:?} ({usage})"),
        }
    }
    args
}

fn configs(light: LightKind) -> Vec<Config> {
    let ours = |method, scale| Settings { method, scatter_scale: scale, ..Settings::default() };
    let mut list = vec![
        Config { label: "no fog", fog: Fog::None },
        Config { label: "Bevy, 64 steps (default)", fog: Fog::Bevy { steps: 64, phase_matched: false } },
        Config { label: "Bevy, 256 steps (4x)", fog: Fog::Bevy { steps: 256, phase_matched: false } },
        Config { label: "Bevy, 1024 steps", fog: Fog::Bevy { steps: 1024, phase_matched: false } },
    ];
    if light == LightKind::Spot {
        list.extend([
            Config { label: "Bevy 1/(4pi), 64 steps", fog: Fog::Bevy { steps: 64, phase_matched: true } },
            Config { label: "Bevy 1/(4pi), 256 steps", fog: Fog::Bevy { steps: 256, phase_matched: true } },
            Config { label: "Bevy 1/(4pi), 1024 steps", fog: Fog::Bevy { steps: 1024, phase_matched: true } },
        ]);
    }
    list.extend([
        Config { label: "crepuscular default", fog: Fog::Ours(Settings::default()) },
        Config { label: "analytic, full", fog: Fog::Ours(ours(Method::Analytic, ScatterScale::Full)) },
        Config { label: "analytic, half", fog: Fog::Ours(ours(Method::Analytic, ScatterScale::Half)) },
        Config {
            label: "reference: naive 5 mm",
            fog: Fog::Ours(Settings {
                method: Method::Naive,
                march_step: 0.005,
                max_samples: 8192,
                ..Settings::default()
            }),
        },
    ]);
    list
}

/// The moving box's position at `t` (s): across the light, the same path for every camera.
fn box_at(t: f32) -> Vec3 {
    Vec3::new(1.8 * (0.9 * t).sin(), 2.2, 0.6 * (0.6 * t).cos())
}
/// The pose every error is measured at.
const STILL: f32 = 0.7;
/// Time between timed frames (s).
const DT: f32 = 1.0 / 30.0;

#[derive(Component)]
struct Moving;

/// GPU timestamps around the active camera's `Core3d` frame (render world).
#[derive(Resource, Clone)]
struct Stamps {
    inner: Arc<StampsInner>,
}

struct StampsInner {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    read: wgpu::Buffer,
    written: Mutex<bool>,
}

fn main() {
    let args = parse_args();
    let configs = configs(args.light);
    let mut app = App::new();
    app.add_plugins(
        DefaultPlugins
            .set(WindowPlugin { primary_window: None, exit_condition: ExitCondition::DontExit, ..default() })
            .disable::<bevy::winit::WinitPlugin>()
            .disable::<bevy::render::pipelined_rendering::PipelinedRenderingPlugin>(),
    )
    .add_plugins(CrepuscularPlugin)
    // Bevy's default shadow-map sizes, shared by its fog and ours.
    .insert_resource(bevy::light::PointLightShadowMap { size: 1024 })
    .insert_resource(bevy::light::DirectionalLightShadowMap { size: 2048 })
    .insert_resource(GlobalAmbientLight::NONE)
    .insert_resource(ClearColor(Color::BLACK));
    while app.plugins_state() != PluginsState::Ready {
        bevy::tasks::tick_global_task_pools_on_main_thread();
    }
    app.finish();
    app.cleanup();

    let timestamps = {
        let render = app.sub_app(RenderApp).world();
        let device = render.resource::<RenderDevice>().wgpu_device().clone();
        device.features().contains(wgpu::Features::TIMESTAMP_QUERY).then(|| Stamps {
            inner: Arc::new(StampsInner {
                set: device.create_query_set(&wgpu::QuerySetDescriptor {
                    label: Some("versus_bevy_fog frame stamps"),
                    ty: wgpu::QueryType::Timestamp,
                    count: 2,
                }),
                resolve: device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("versus_bevy_fog stamps resolve"),
                    size: 16,
                    usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: false,
                }),
                read: device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("versus_bevy_fog stamps read"),
                    size: 16,
                    usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                    mapped_at_creation: false,
                }),
                written: Mutex::new(false),
            }),
        })
    };
    if let Some(stamps) = &timestamps {
        app.sub_app_mut(RenderApp).insert_resource(stamps.clone()).add_systems(
            Core3d,
            (stamp_start.before(Core3dSystems::Prepass), stamp_end.after(Core3dSystems::PostProcess)),
        );
    } else {
        eprintln!("no TIMESTAMP_QUERY on this adapter: costs are wall times only");
    }

    let (cameras, fog_entity) = setup(app.world_mut(), &args, &configs);
    let adapter = {
        let render = app.sub_app(RenderApp).world();
        let info = render.resource::<bevy::render::renderer::RenderAdapterInfo>();
        format!("{} ({:?})", info.name, info.backend)
    };
    eprintln!("adapter: {adapter}; {} configurations at {}x{}", configs.len(), args.size[0], args.size[1]);

    let mut results = Vec::new();
    for (i, config) in configs.iter().enumerate() {
        let light_intensity = match config.fog {
            Fog::Bevy { phase_matched: true, .. } => 1.0 / (4.0 * PI),
            _ => 1.0,
        };
        app.world_mut().get_mut::<FogVolume>(fog_entity).expect("the fog volume").light_intensity = light_intensity;
        for (j, &(camera, _)) in cameras.iter().enumerate() {
            app.world_mut().get_mut::<Camera>(camera).expect("a camera").is_active = i == j;
        }
        let (camera, ref image) = cameras[i];
        let started = Instant::now();
        // The still pose until the image stops changing for a second and a half (Bevy compiles
        // pipelines in the background; our reuse settles) and, but for the frame without fog,
        // differs from the frame without fog; then that image.
        place_box(&mut app, STILL);
        let mut previous: Option<Vec<[f32; 4]>> = None;
        let mut stable_since = Instant::now();
        let mut settle = 0;
        let still = loop {
            app.update();
            settle += 1;
            let now = read_target(&mut app, image);
            let drawn =
                now.iter().any(|p| p[0] > 0.0) && results.first().is_none_or(|base: &Measured| base.still != now);
            if !drawn || previous.as_ref() != Some(&now) {
                stable_since = Instant::now();
            } else if settle >= 4 && stable_since.elapsed().as_secs_f64() > 1.5 {
                break now;
            }
            assert!(settle < 1000, "{}: the image never settled", config.label);
            previous = Some(now);
            std::thread::sleep(std::time::Duration::from_millis(10));
        };
        // Timed frames with the box moving; the converged ones once (they are not contenders).
        let converged = config.label.starts_with("reference") || config.label.contains("1024");
        let frames = if converged { 1 } else { args.frames };
        let (mut gpu, mut wall, mut coverage) = (Vec::new(), Vec::new(), Vec::new());
        for f in 0..frames {
            place_box(&mut app, STILL + DT * (f + 1) as f32);
            let t0 = Instant::now();
            app.update();
            wait_gpu(&mut app);
            wall.push(t0.elapsed().as_secs_f64() * 1e3);
            if let Some(ms) = read_stamps(&mut app) {
                gpu.push(ms);
            }
            // Our statistics arrive a frame or more late: the newest, once the first moving frame's can.
            if let (Fog::Ours(_), true) = (config.fog, f > 0) {
                if let Some(stats) = app.world().resource::<CrepuscularStats>().get(camera) {
                    coverage.push(stats.coverage);
                }
            }
        }
        eprintln!(
            "{:<28} settled in {settle:>3} frames, {frames} timed, {:.1} s",
            config.label,
            started.elapsed().as_secs_f64()
        );
        results.push(Measured { still, gpu_ms: median(&gpu), wall_ms: median(&wall), coverage: mean(&coverage) });
    }
    report(&args, &adapter, &configs, &results).expect("writing the results");
}

/// What one configuration gave.
struct Measured {
    still: Vec<[f32; 4]>,
    gpu_ms: Option<f64>,
    wall_ms: Option<f64>,
    coverage: Option<f64>,
}

fn median(v: &[f64]) -> Option<f64> {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    (!v.is_empty()).then(|| v[v.len() / 2])
}

fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

fn setup(world: &mut World, args: &Args, configs: &[Config]) -> (Vec<(Entity, Handle<Image>)>, Entity) {
    let (floor, wall, bar, cube) = {
        let mut meshes = world.resource_mut::<Assets<Mesh>>();
        (
            meshes.add(Plane3d::default().mesh().size(24.0, 24.0)),
            meshes.add(Cuboid::new(24.0, 12.0, 0.3)),
            meshes.add(Cuboid::new(0.25, 0.25, 7.0)),
            meshes.add(Cuboid::new(0.9, 0.9, 0.9)),
        )
    };
    let (stone, brass) = {
        let mut materials = world.resource_mut::<Assets<StandardMaterial>>();
        (
            materials.add(StandardMaterial {
                base_color: Color::srgb(0.55, 0.53, 0.5),
                perceptual_roughness: 0.9,
                ..default()
            }),
            materials.add(StandardMaterial { base_color: Color::srgb(0.8, 0.55, 0.25), ..default() }),
        )
    };
    world.spawn((Mesh3d(floor), MeshMaterial3d(stone.clone())));
    world.spawn((Mesh3d(wall), MeshMaterial3d(stone.clone()), Transform::from_xyz(0.0, 6.0, -5.0)));
    // A grate of bars between the light and the floor: the shafts.
    for i in 0..7 {
        let x = -3.0 + i as f32;
        world.spawn((Mesh3d(bar.clone()), MeshMaterial3d(stone.clone()), Transform::from_xyz(x, 4.5, 0.0)));
    }
    world.spawn((Mesh3d(cube), MeshMaterial3d(brass), Transform::from_translation(box_at(STILL)), Moving));
    match args.light {
        LightKind::Spot => {
            world.spawn((
                SpotLight {
                    intensity: 3.0e6,
                    range: 1000.0,
                    // Bevy's cone is a smooth step from inner to outer; equal angles make its
                    // edge as hard as ours.
                    outer_angle: 0.55,
                    inner_angle: 0.55,
                    shadow_maps_enabled: true,
                    ..default()
                },
                Transform::from_xyz(0.5, 8.0, 1.0).looking_at(Vec3::new(0.0, 0.0, -0.5), Vec3::Z),
                VolumetricLight,
            ));
        }
        LightKind::Sun => {
            world.spawn((
                DirectionalLight { illuminance: 30_000.0, shadow_maps_enabled: true, ..default() },
                Transform::from_xyz(0.0, 0.0, 0.0).looking_to(Vec3::new(0.45, -1.0, -0.35), Vec3::Y),
                VolumetricLight,
            ));
        }
    }
    // The room's fog, the camera inside it.
    let fog = world
        .spawn((
            FogVolume {
                density_factor: 1.0,
                absorption: 0.02,
                scattering: 0.08,
                // Bevy's point and spot lights scatter with no phase function: at g = 0 its
                // 1/(4π) rows then differ from ours by the model's other terms only.
                scattering_asymmetry: if args.light == LightKind::Spot { 0.0 } else { 0.3 },
                ..default()
            },
            Transform::from_xyz(0.0, 5.0, 1.0).with_scale(Vec3::new(20.0, 10.0, 14.0)),
        ))
        .id();
    let mut cameras = Vec::new();
    for config in configs {
        let mut image = Image::new_target_texture(args.size[0], args.size[1], TextureFormat::Rgba32Float, None);
        image.asset_usage = RenderAssetUsages::RENDER_WORLD;
        image.texture_descriptor.usage |= TextureUsages::COPY_SRC;
        let image = world.resource_mut::<Assets<Image>>().add(image);
        let mut camera = world.spawn((
            Camera3d::default(),
            Camera { is_active: false, ..default() },
            RenderTarget::Image(image.clone().into()),
            Hdr,
            Msaa::Off,
            // The HDR values themselves: errors are measured before any tone curve.
            Tonemapping::None,
            Transform::from_xyz(0.0, 2.2, 7.0).looking_at(Vec3::new(0.0, 2.6, -2.0), Vec3::Y),
            Projection::Perspective(PerspectiveProjection { fov: 1.0, near: 0.1, ..default() }),
            Exposure { ev100: 12.0 },
        ));
        match config.fog {
            Fog::None => {}
            Fog::Bevy { steps, .. } => {
                camera.insert((
                    VolumetricFog { ambient_intensity: 0.0, step_count: steps, ..default() },
                    Crepuscular { enabled: false, ..default() },
                ));
            }
            Fog::Ours(settings) => {
                camera.insert((
                    VolumetricFog { ambient_intensity: 0.0, ..default() },
                    Crepuscular { settings, enabled: true },
                ));
            }
        }
        cameras.push((camera.id(), image));
    }
    (cameras, fog)
}

fn place_box(app: &mut App, t: f32) {
    let world = app.world_mut();
    let mut q = world.query_filtered::<&mut Transform, With<Moving>>();
    for mut at in q.iter_mut(world) {
        at.translation = box_at(t);
        at.rotation = Quat::from_rotation_y(0.8 * t);
    }
}

fn read_target(app: &mut App, image: &Handle<Image>) -> Vec<[f32; 4]> {
    let render = app.sub_app(RenderApp).world();
    let gpu = render.resource::<RenderAssets<GpuImage>>().get(image.id()).expect("the target image is on the GPU");
    let device = render.resource::<RenderDevice>().wgpu_device();
    let queue: &wgpu::Queue = &render.resource::<RenderQueue>().0;
    read_rgba32f(device, queue, &gpu.texture).expect("device lost").0
}

fn wait_gpu(app: &mut App) {
    let render = app.sub_app(RenderApp).world();
    render.resource::<RenderDevice>().wgpu_device().poll(wgpu::PollType::wait_indefinitely()).expect("device lost");
}

/// `Core3d`, before the prepass: the frame's first timestamp (an empty compute pass's start).
fn stamp_start(_view: ViewQuery<&MainEntity>, stamps: Res<Stamps>, mut ctx: RenderContext) {
    stamp(&stamps, &mut ctx, 0);
}

/// `Core3d`, after post-processing: the last timestamp, resolved for [`read_stamps`].
fn stamp_end(_view: ViewQuery<&MainEntity>, stamps: Res<Stamps>, mut ctx: RenderContext) {
    stamp(&stamps, &mut ctx, 1);
    let s = &stamps.inner;
    let encoder = ctx.command_encoder();
    encoder.resolve_query_set(&s.set, 0..2, &s.resolve, 0);
    encoder.copy_buffer_to_buffer(&s.resolve, 0, &s.read, 0, 16);
    *s.written.lock().expect("stamps lock") = true;
}

fn stamp(stamps: &Stamps, ctx: &mut RenderContext, index: u32) {
    let encoder = ctx.command_encoder();
    drop(encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
        label: Some("versus_bevy_fog stamp"),
        timestamp_writes: Some(wgpu::ComputePassTimestampWrites {
            query_set: &stamps.inner.set,
            beginning_of_pass_write_index: Some(index),
            end_of_pass_write_index: None,
        }),
    }));
}

/// The last frame's `Core3d` GPU time (ms), after [`wait_gpu`].
fn read_stamps(app: &mut App) -> Option<f64> {
    let render = app.sub_app(RenderApp).world();
    let stamps = render.get_resource::<Stamps>()?;
    let s = &stamps.inner;
    if !std::mem::take(&mut *s.written.lock().ok()?) {
        return None;
    }
    let device = render.resource::<RenderDevice>().wgpu_device();
    let period = render.resource::<RenderQueue>().0.get_timestamp_period() as f64;
    let slice = s.read.slice(..);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    device.poll(wgpu::PollType::wait_indefinitely()).ok()?;
    let ticks: [u64; 2] = {
        let data = slice.get_mapped_range();
        *bytemuck::from_bytes(&data[..16])
    };
    s.read.unmap();
    Some(ticks[1].wrapping_sub(ticks[0]) as f64 * period * 1e-6)
}

/// Σ|a − b| / Σ|d| over RGB.
fn relative(a: &[[f32; 4]], b: &[[f32; 4]], d: impl Fn(usize, usize) -> f64) -> f64 {
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for (i, (p, q)) in a.iter().zip(b).enumerate() {
        for c in 0..3 {
            num += (p[c] as f64 - q[c] as f64).abs();
            den += d(i, c).abs();
        }
    }
    num / den.max(1e-30)
}

/// A crop of the image, tone-mapped alike for every configuration (`x / (1 + x)` after scaling
/// the reference's mean to 0.35, then sRGB).
fn crop(image: &[[f32; 4]], size: [u32; 2], key: f32) -> (u32, u32, Vec<[u8; 4]>) {
    let (x0, y0, w, h) = (size[0] / 6, size[1] / 8, size[0] * 2 / 3, size[1] * 3 / 4);
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in y0..y0 + h {
        for x in x0..x0 + w {
            let p = image[(y * size[0] + x) as usize];
            let mut px = [0u8; 4];
            for c in 0..3 {
                let v = (p[c] * key).max(0.0);
                let v = v / (1.0 + v);
                let s = if v <= 0.003_130_8 { 12.92 * v } else { 1.055 * v.powf(1.0 / 2.4) - 0.055 };
                px[c] = (s.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
            }
            px[3] = 255;
            out.push(px);
        }
    }
    (w, h, out)
}

fn slug(label: &str) -> String {
    let mut s: String =
        label.chars().map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '-' }).collect();
    while s.contains("--") {
        s = s.replace("--", "-");
    }
    s.trim_matches('-').to_string()
}

fn report(args: &Args, adapter: &str, configs: &[Config], results: &[Measured]) -> anyhow::Result<()> {
    std::fs::create_dir_all(&args.out)?;
    let reference = results.last().expect("the reference runs last");
    let nofog = &results[0];
    let base_gpu = nofog.gpu_ms;
    let base_wall = nofog.wall_ms;
    let mean_ref =
        reference.still.iter().map(|p| (p[0] + p[1] + p[2]) as f64 / 3.0).sum::<f64>() / reference.still.len() as f64;
    let key = (0.35 / mean_ref.max(1e-12)) as f32;
    let light = if args.light == LightKind::Spot { "spot" } else { "sun" };
    let mut md = String::new();
    writeln!(
        md,
        "{}x{}, {} light, on {adapter}; {} timed frames per configuration (median), the box moving",
        args.size[0], args.size[1], light, args.frames
    )?;
    writeln!(md)?;
    writeln!(
        md,
        "| configuration | image error | fog error | step error | GPU ms over no fog | wall ms over no fog | coverage |"
    )?;
    writeln!(md, "|---|---:|---:|---:|---:|---:|---:|")?;
    let mut points = Vec::new();
    let is_base = |m: &Measured| std::ptr::eq(m, nofog);
    for (config, m) in configs.iter().zip(results) {
        let image_err = relative(&m.still, &reference.still, |i, c| reference.still[i][c] as f64);
        let fog_err =
            relative(&m.still, &reference.still, |i, c| reference.still[i][c] as f64 - nofog.still[i][c] as f64);
        let over = |x: Option<f64>, base: Option<f64>| match (x, base) {
            (Some(x), Some(b)) => format!("{:.1}", x - b),
            _ => "–".into(),
        };
        // Bevy's against its own 1024 steps (same variant), ours against the reference.
        let own = match config.fog {
            Fog::Bevy { phase_matched, .. } => configs.iter().zip(results).find_map(|(c, r)| match c.fog {
                Fog::Bevy { steps: 1024, phase_matched: p } if p == phase_matched => Some(r),
                _ => None,
            }),
            _ => Some(reference),
        };
        let step_err = own
            .filter(|o| !std::ptr::eq(*o, m))
            .map(|o| relative(&m.still, &o.still, |i, c| o.still[i][c] as f64 - nofog.still[i][c] as f64));
        let step = match (step_err, is_base(m)) {
            (Some(e), false) => format!("{:.2} %", e * 100.0),
            _ => "–".into(),
        };
        let cov = m.coverage.map_or("–".into(), |c| format!("{c:.2}"));
        let is_reference = std::ptr::eq(m, reference);
        let is_base = is_base(m);
        writeln!(
            md,
            "| {} | {} | {} | {step} | {} | {} | {cov} |",
            config.label,
            if is_reference { "(reference)".into() } else { format!("{:.2} %", image_err * 100.0) },
            if is_reference || is_base { "–".into() } else { format!("{:.2} %", fog_err * 100.0) },
            if is_base { "(base)".into() } else { over(m.gpu_ms, base_gpu) },
            if is_base { "(base)".into() } else { over(m.wall_ms, base_wall) },
        )?;
        let (w, h, px) = crop(&m.still, args.size, key);
        let path = args.out.join(format!("crop-{light}-{}.png", slug(config.label)));
        bevy_crepuscular::crepuscular::image::write_png(&path, w, h, &px)?;
        if !is_base && !is_reference {
            let cost = m.gpu_ms.zip(base_gpu).map(|(x, b)| x - b).or(m.wall_ms.zip(base_wall).map(|(x, b)| x - b));
            if let Some(cost) = cost {
                points.push((config.label, cost.max(0.01), fog_err.max(1e-5)));
            }
        }
    }
    std::fs::write(args.out.join(format!("results-{light}.md")), &md)?;
    print!("{md}");
    chart::draw(
        &args.out.join(format!("chart-{light}.png")),
        light,
        &format!("{}x{}, {adapter}", args.size[0], args.size[1]),
        &points,
    )?;
    Ok(())
}

mod chart {
    //! Error against cost, log–log, one labelled point per configuration.
    use std::path::Path;

    use plotters::prelude::*;
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    use plotters::style::{register_font, FontStyle, RGBColor};

    /// DejaVu Sans (the command line's chart font; crates/crepuscular-cli/assets/CREDITS.md).
    static FONT: &[u8] =
        include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/../crepuscular-cli/assets/fonts/DejaVuSans.ttf"));

    pub fn draw(path: &Path, light: &str, sub: &str, points: &[(&str, f64, f64)]) -> anyhow::Result<()> {
        register_font("sans-serif", FontStyle::Normal, FONT).map_err(|_| anyhow::anyhow!("font"))?;
        let (w, h) = (900u32, 560u32);
        let mut rgb = vec![255u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
            root.fill(&WHITE)?;
            let (xmin, xmax) = points.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
            let (ymin, ymax) = points.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.2), b.max(p.2)));
            let mut chart = ChartBuilder::on(&root)
                .caption(format!("In Bevy, {light} light: fog error against cost ({sub})"), ("sans-serif", 18))
                .margin(16)
                .x_label_area_size(44)
                .y_label_area_size(64)
                .build_cartesian_2d(
                    ((xmin / 1.6)..(xmax * 2.5)).log_scale(),
                    ((ymin / 1.6)..(ymax * 1.6)).log_scale(),
                )?;
            chart
                .configure_mesh()
                .x_desc("GPU ms added to Bevy's frame (log)")
                .x_label_formatter(&|v| format!("{v:.0}"))
                .y_desc("fog error against the reference (log)")
                .y_label_formatter(&|v| format!("{:.1} %", v * 100.0))
                .label_style(("sans-serif", 14))
                .axis_desc_style(("sans-serif", 15))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()?;
            // Labels right of their points, moved down past any point or label already there.
            let mut placed: Vec<(i32, i32, i32)> = points
                .iter()
                .map(|&(_, x, y)| {
                    let (px, py) = chart.backend_coord(&(x, y));
                    (px - 6, py, 12)
                })
                .collect();
            for &(label, x, y) in points {
                let colour = if label.starts_with("Bevy") { RGBColor(200, 60, 60) } else { RGBColor(52, 101, 164) };
                chart.draw_series([Circle::new((x, y), 6, colour.filled())])?;
                let (px, mut py) = chart.backend_coord(&(x, y));
                let style = ("sans-serif", 13).into_font().color(&colour).pos(Pos::new(HPos::Left, VPos::Center));
                let width = root.estimate_text_size(label, &style)?.0 as i32;
                while placed
                    .iter()
                    .any(|&(lx, ly, lw)| (ly - py).abs() < 16 && px + 10 < lx + lw && lx < px + 10 + width)
                {
                    py += 16;
                }
                placed.push((px + 10, py, width));
                root.draw(&Text::new(label.to_string(), (px + 10, py), style))?;
            }
            root.present()?;
        }
        let px: Vec<[u8; 4]> = rgb.chunks_exact(3).map(|c| [c[0], c[1], c[2], 255]).collect();
        bevy_crepuscular::crepuscular::image::write_png(path, w, h, &px)?;
        Ok(())
    }
}
