//! A headless Bevy app with the plugin, against crepuscular driven directly.
//!
//! The scene: a fog box, a spot light shining down (added later: a point light), casters above
//! the camera's view that throw their shadows into the fog it sees, so Bevy's depth buffer holds
//! only the cleared far plane and a bare `Volumetrics` fed a depth cleared the same way sees the
//! same rays. The bare instance is given values written here from Bevy's documented units (not
//! the plugin's conversions): lumens/(4π) × exposure, the spot's forward, the box from the fog
//! volume's scale, our own box mesh. Objects move, spawn and despawn, a light comes and a light
//! goes, through Bevy's components only.
//!
//! Checked every frame: Bevy's `Lsctr` equals the bare instance's (mean relative ≤ 1e-4), a
//! twin camera that recomputes every frame (`Reuse::ALWAYS`) equals the reusing one bit for bit,
//! Bevy's own fog does not run for our cameras, and a camera switched off runs Bevy's again.

mod common;

use std::f32::consts::{FRAC_PI_4, PI};

use bevy::light::{FogVolume, VolumetricFog, VolumetricLight};
use bevy::prelude::*;
use bevy::render::renderer::{RenderDevice, RenderQueue};
use bevy::render::sync_world::RenderEntity;
use bevy::render::view::Msaa;
use bevy::render::RenderApp;
use bevy_crepuscular::readback::{read_lsctr, read_rgba32f};
use bevy_crepuscular::{Crepuscular, CrepuscularStats};
use common::{headless_app, mean_relative, spawn_camera, spawn_camera_msaa, EYE, LOOK_AT, MAP, SIZE};
use crepuscular::scene::shapes::Shape;
use crepuscular::scene::{FogBox, Light, LightKind, Medium, Phase};
use crepuscular::{HostView, ObjectFlags, Precision, Reuse, Settings, Volumetrics};

/// Where the casters fly: 26° above the view axis seen from the eye, outside its 22.5°
/// half-height, inside the spot's cone.
fn caster_pose(x: f32) -> Vec3 {
    Vec3::new(x, 5.5, 0.5)
}
const CASTER: Vec3 = Vec3::new(0.8, 0.4, 0.8);
const SPOT_AT: Vec3 = Vec3::new(0.0, 8.0, 0.0);
const SPOT_LUMENS: f32 = 60_000.0;
const POINT_AT: Vec3 = Vec3::new(2.5, 7.0, -1.0);
const POINT_LUMENS: f32 = 20_000.0;
const FOG_SCALE: Vec3 = Vec3::new(12.0, 10.0, 10.0);
const FOG_CENTRE: Vec3 = Vec3::new(0.0, 3.0, 0.0);

/// The exposure of `ev100 = 9.7`, as Bevy defines it: `2^(−ev100)/1.2`.
fn exposure() -> f32 {
    2f32.powf(-9.7) / 1.2
}

/// The bare instance's view: the same eye, Bevy's reversed-Z infinite projection.
fn bare_view<'a>(depth: &'a wgpu::TextureView, target: &'a wgpu::TextureView) -> HostView<'a> {
    HostView {
        view_from_world: Mat4::look_at_rh(EYE, LOOK_AT, Vec3::Y),
        clip_from_view: Mat4::perspective_infinite_reverse_rh(FRAC_PI_4, SIZE[0] as f32 / SIZE[1] as f32, 0.1),
        size: SIZE,
        depth,
        target,
    }
}

fn spot() -> Light {
    Light {
        kind: LightKind::Spot { target: SPOT_AT - Vec3::Y, cutoff_deg: 40.0 },
        position: SPOT_AT,
        intensity: Vec3::splat(SPOT_LUMENS / (4.0 * PI) * exposure()),
        shadow_map_size: MAP as u32,
        volumetric: true,
    }
}

/// The point light; Bevy's colour is sRGB, its linear value is the light's colour.
fn point(color: Color) -> Light {
    let c = color.to_linear();
    Light {
        kind: LightKind::Point,
        position: POINT_AT,
        intensity: Vec3::new(c.red, c.green, c.blue) * (POINT_LUMENS / (4.0 * PI) * exposure()),
        shadow_map_size: MAP as u32,
        volumetric: true,
    }
}

const POINT_COLOR: Color = Color::srgb(1.0, 0.74, 0.54);

#[test]
fn bevy_frames_match_crepuscular_driven_directly() {
    let mut app = headless_app();
    let cube = app.world_mut().resource_mut::<Assets<Mesh>>().add(Cuboid::new(CASTER.x, CASTER.y, CASTER.z));
    let fog = || VolumetricFog { ambient_intensity: 0.0, ..default() };
    // The drop-in camera: Bevy's VolumetricFog and nothing of ours (the default settings).
    let drop_in = spawn_camera(&mut app, fog());
    // The same with Bevy's default 4x MSAA: sample 0 of its depth is resolved for us.
    let multisampled = spawn_camera_msaa(&mut app, Msaa::Sample4, fog());
    // A reusing camera at a fixed precision with no fallback and no periodic refresh (the exact
    // mask needs none), so that every frame after the first is masked and its coverage is the
    // mask's; and its twin recomputing every frame.
    let tuned = Settings {
        precision: Some(Precision::Fine),
        fallback_coverage: 2.0,
        reuse: Reuse::Never,
        ..Settings::default()
    };
    let ours = spawn_camera(&mut app, (fog(), Crepuscular { settings: tuned, enabled: true }));
    let full = Settings { reuse: Reuse::ALWAYS, ..tuned };
    let twin = spawn_camera(&mut app, Crepuscular { settings: full, enabled: true });
    // A camera with ours switched off: Bevy's fog.
    let bevys = spawn_camera(&mut app, (fog(), Crepuscular { enabled: false, ..default() }));
    app.world_mut().spawn((
        SpotLight {
            intensity: SPOT_LUMENS,
            color: Color::WHITE,
            outer_angle: 40f32.to_radians(),
            inner_angle: 0.0,
            ..default()
        },
        Transform::from_translation(SPOT_AT).looking_at(SPOT_AT - Vec3::Y, Vec3::Z),
        VolumetricLight,
    ));
    let coefficients =
        FogVolume { density_factor: 0.5, absorption: 0.04, scattering: 0.3, scattering_asymmetry: 0.0, ..default() };
    app.world_mut().spawn((coefficients, Transform::from_translation(FOG_CENTRE).with_scale(FOG_SCALE)));
    let caster = |x: f32| (Mesh3d(cube.clone()), Transform::from_translation(caster_pose(x)));
    let first = app.world_mut().spawn(caster(-1.0)).id();

    // The bare instance on Bevy's device, given everything by hand.
    let render = app.sub_app(RenderApp).world();
    let device = render.resource::<RenderDevice>().wgpu_device().clone();
    let queue: wgpu::Queue = (**render.resource::<RenderQueue>().0).clone();
    let mut bare = Volumetrics::new(&device, &queue, wgpu::TextureFormat::Rgba16Float, Settings::default()).unwrap();
    let half = FOG_SCALE / 2.0;
    let medium = Medium {
        sigma_a: Vec3::splat(0.04 * 0.5),
        sigma_s: Vec3::splat(0.3 * 0.5),
        phase: Phase::Isotropic,
        bounds: Some(FogBox { min: FOG_CENTRE - half, max: FOG_CENTRE + half }),
    };
    bare.set_medium(medium).unwrap();
    let spot_id = bare.add_light(spot()).unwrap();
    let box_mesh = bare.add_mesh(Shape::Box { size: CASTER }.mesh()).unwrap();
    let at = |x: f32| Mat4::from_translation(caster_pose(x));
    let mut bare_first = Some(bare.add_object(box_mesh, at(-1.0), ObjectFlags::CASTS_SHADOWS).unwrap());
    let (depth, hdr) = host_targets(&device);
    let (depth_view, hdr_view) = (depth.create_view(&Default::default()), hdr.create_view(&Default::default()));
    let mut coverage = Vec::new();
    let mut worst = 0.0f64;

    for k in 0..12u32 {
        let x = -1.0 + 0.15 * k as f32;
        // Bevy's side: move, spawn, despawn, light on and off through components.
        {
            let world = app.world_mut();
            if let Some(mut t) = world.get_mut::<Transform>(first) {
                t.translation = caster_pose(x);
            }
            match k {
                3 => {
                    world.spawn(caster(1.5));
                }
                5 => {
                    world.spawn((
                        PointLight { intensity: POINT_LUMENS, color: POINT_COLOR, ..default() },
                        Transform::from_translation(POINT_AT),
                        VolumetricLight,
                    ));
                }
                7 => {
                    world.despawn(first);
                }
                9 => {
                    let spot = world.query_filtered::<Entity, With<SpotLight>>().single(world).unwrap();
                    world.entity_mut(spot).remove::<VolumetricLight>();
                }
                _ => {}
            }
        }
        // The bare instance, the same changes by hand.
        if k < 7 {
            bare.set_object_transform(bare_first.unwrap(), at(x)).unwrap();
        }
        match k {
            3 => {
                bare.add_object(box_mesh, at(1.5), ObjectFlags::CASTS_SHADOWS).unwrap();
            }
            5 => {
                bare.add_light(point(POINT_COLOR)).unwrap();
            }
            7 => bare.remove_object(bare_first.take().unwrap()).unwrap(),
            9 => bare.remove_light(spot_id).unwrap(),
            _ => {}
        }
        app.update();
        let mut encoder = device.create_command_encoder(&Default::default());
        clear_far(&mut encoder, &depth_view, &hdr_view);
        bare.record(&mut encoder, &bare_view(&depth_view, &hdr_view)).unwrap();
        queue.submit([encoder.finish()]);
        let (want, _) = read_rgba32f(&device, &queue, bare.lsctr_texture().unwrap()).unwrap();

        let render = app.sub_app(RenderApp).world();
        let (got, size) = read_lsctr(render, drop_in).expect("the drop-in camera drew");
        assert_eq!(size, SIZE);
        let (reusing, _) = read_lsctr(render, ours).expect("the reusing camera drew");
        // Every sample of the cleared depth is the far plane: sample 0 gives the same rays.
        let (resolved, _) = read_lsctr(render, multisampled).expect("the MSAA camera drew");
        assert!(resolved == got, "frame {k}: the MSAA camera's Lsctr differs from the single-sampled one's");
        let (full, _) = read_lsctr(render, twin).expect("the twin camera drew");
        assert!(want.iter().any(|p| p[0] > 0.0), "frame {k}: no in-scattering at all");
        let err = mean_relative(&got, &want);
        // The same rays, lights, box and casters given two ways; what differs is f32 rounding
        // of the light's values (lumens/4π·exposure in another order), the camera matrix (from
        // Bevy's Transform vs look_at) and the caster's mesh (Bevy's cuboid vs ours): a few
        // ulps of the result, far below 1e-4 of it.
        worst = worst.max(err);
        assert!(err <= 1e-4, "frame {k}: Bevy's Lsctr differs from crepuscular's by {err:.2e} (mean relative)");
        let differing = reusing.iter().zip(&full).filter(|(a, b)| a != b).count();
        assert_eq!(differing, 0, "frame {k}: the reusing camera differs from the one recomputing everything");
        // Bevy's fog is off for our two cameras and on for the one with ours switched off.
        let fog_of = |camera: Entity| {
            let e = app.world().get::<RenderEntity>(camera).unwrap().id();
            render.get::<VolumetricFog>(e).is_some()
        };
        assert!(
            !fog_of(drop_in) && !fog_of(multisampled) && !fog_of(ours) && !fog_of(twin),
            "frame {k}: Bevy's fog would run for our cameras"
        );
        assert!(fog_of(bevys), "frame {k}: Bevy's fog is gone from the camera that switched ours off");
        assert!(bevy_crepuscular::CrepuscularViews::volumetrics(render.resource(), bevys).is_none());
        if let Some(stats) = app.world().resource::<CrepuscularStats>().get(ours) {
            if coverage.last().is_none_or(|c: &(u64, f64)| c.0 != stats.ticket.frame) {
                coverage.push((stats.ticket.frame, stats.coverage));
            }
        }
    }
    // Statistics arrive a frame or more late, for the frames in order.
    assert!(coverage.len() >= 6, "statistics of {} frames arrived", coverage.len());
    assert!(coverage.windows(2).all(|w| w[0].0 <= w[1].0));
    // Masked frames recompute less than the whole frame (at 64x40 the mask's tiles around a
    // moving caster's shadow column are a third to two thirds of it), and once nothing moves
    // (the last caster still since frame 7, the last light change at frame 9) nothing at all.
    eprintln!("coverage of the reusing camera per frame: {coverage:?}");
    eprintln!("largest mean relative difference from crepuscular driven directly: {worst:.2e}");
    let masked = coverage.iter().filter(|c| c.0 > 0 && c.1 < 1.0).count();
    assert!(masked >= 5, "only {masked} masked frames: {coverage:?}");
    let still: Vec<f64> = coverage.iter().filter(|c| c.0 >= 10).map(|c| c.1).collect();
    assert!(!still.is_empty() && still.iter().all(|&c| c == 0.0), "a still frame recomputed: {coverage:?}");
}

fn host_targets(device: &wgpu::Device) -> (wgpu::Texture, wgpu::Texture) {
    let size = wgpu::Extent3d { width: SIZE[0], height: SIZE[1], depth_or_array_layers: 1 };
    let make = |format, label| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        })
    };
    (make(wgpu::TextureFormat::Depth32Float, "bare depth"), make(wgpu::TextureFormat::Rgba16Float, "bare hdr"))
}

/// The bare host's frame: nothing drawn, depth cleared to reversed Z's far plane (0), as Bevy's.
fn clear_far(encoder: &mut wgpu::CommandEncoder, depth: &wgpu::TextureView, hdr: &wgpu::TextureView) {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("bare clear"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: hdr,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
        })],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: depth,
            depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0.0), store: wgpu::StoreOp::Store }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
}
