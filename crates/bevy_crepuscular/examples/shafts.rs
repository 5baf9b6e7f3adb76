//! Light shafts in Bevy with `bevy_crepuscular`, in the spirit of Bevy's own `volumetric_fog`
//! example: a spot light and the sun shining through shapes in a fog volume, things moving, an
//! orbit camera. Everything in it is Bevy's own vocabulary (`VolumetricFog`, `VolumetricLight`,
//! `FogVolume`, `Mesh3d`); adding `CrepuscularPlugin` is the whole switch.
//!
//! ```text
//! cargo run --release -p bevy_crepuscular --example shafts
//! cargo run --release -p bevy_crepuscular --example shafts -- --screenshot shot.png --frames 30
//! ```
//!
//! `--size WxH` sets the window's size (default 960x540); `--no-fog` draws the scene without fog.
//!
//! Keys: F flips between crepuscular and Bevy's own fog; arrows or a mouse drag orbit; the wheel
//! zooms; Space pauses the motion; Escape quits. The window title shows which fog is drawn and,
//! for ours, how much of the last frame was recomputed.

// Bevy systems take their resources as arguments (Bevy's own crates allow this lint).
#![allow(clippy::too_many_arguments)]

use std::f32::consts::PI;
use std::path::PathBuf;

use bevy::camera::{Exposure, Hdr};
use bevy::core_pipeline::tonemapping::Tonemapping;
use bevy::input::mouse::{AccumulatedMouseMotion, AccumulatedMouseScroll};
use bevy::light::{FogVolume, VolumetricFog, VolumetricLight};
use bevy::prelude::*;
use bevy::render::view::screenshot::{save_to_disk, Screenshot};
use bevy_crepuscular::{Crepuscular, CrepuscularPlugin, CrepuscularStats};

/// `--screenshot PATH --frames N`: save the window after `N` frames, then quit.
#[derive(Resource, Default)]
struct Capture {
    path: Option<PathBuf>,
    frames: u32,
    taken: Option<u32>,
}

/// The window's size (`--size WxH`, default 960x540).
struct Size(u32, u32);

/// `--no-fog`: the same scene without fog (neither ours nor Bevy's), for comparison.
#[derive(Resource)]
struct NoFog(bool);

#[derive(Resource)]
struct Orbit {
    yaw: f32,
    pitch: f32,
    distance: f32,
    paused: bool,
    time: f32,
}

#[derive(Component)]
struct Spinning(f32);

#[derive(Component)]
struct Swinging {
    centre: Vec3,
    amplitude: f32,
    speed: f32,
}

fn main() {
    let mut capture = Capture { frames: 30, ..default() };
    let mut size = Size(960, 540);
    let mut no_fog = false;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--screenshot" => capture.path = args.next().map(PathBuf::from),
            "--frames" => capture.frames = args.next().and_then(|n| n.parse().ok()).expect("--frames takes a number"),
            "--size" => {
                let v = args.next().unwrap_or_default();
                let parsed = v.split_once('x').and_then(|(w, h)| Some((w.parse().ok()?, h.parse().ok()?)));
                let (w, h) = parsed.unwrap_or_else(|| panic!("--size {v:?}: expected WxH"));
                size = Size(w, h);
            }
            "--no-fog" => no_fog = true,
            other => panic!("unknown argument {other:?} (--screenshot PATH, --frames N, --size WxH, --no-fog)"),
        }
    }
    App::new()
        .add_plugins(DefaultPlugins.set(WindowPlugin {
            primary_window: Some(Window {
                title: "bevy_crepuscular: shafts".into(),
                resolution: (size.0, size.1).into(),
                ..default()
            }),
            ..default()
        }))
        .add_plugins(CrepuscularPlugin)
        .insert_resource(ClearColor(Color::srgb(0.01, 0.012, 0.02)))
        .insert_resource(GlobalAmbientLight::NONE)
        .insert_resource(capture)
        .insert_resource(NoFog(no_fog))
        .insert_resource(Orbit { yaw: 0.8, pitch: 0.32, distance: 17.0, paused: false, time: 0.0 })
        .add_systems(Startup, setup)
        .add_systems(Update, (orbit, animate, toggle, title, screenshot))
        .run();
}

fn setup(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    no_fog: Res<NoFog>,
) {
    let mut camera = commands.spawn((
        Camera3d::default(),
        Hdr,
        // Bevy's default 4x MSAA stays on: crepuscular reads sample 0 of the depth.
        Tonemapping::AcesFitted,
        Exposure::default(),
        Transform::default(),
        Crepuscular { enabled: !no_fog.0, ..default() },
    ));
    if !no_fog.0 {
        camera.insert(VolumetricFog { ambient_intensity: 0.0, ..default() });
    }
    let stone = materials.add(StandardMaterial {
        base_color: Color::srgb(0.55, 0.53, 0.5),
        perceptual_roughness: 0.9,
        ..default()
    });
    let brass =
        materials.add(StandardMaterial { base_color: Color::srgb(0.8, 0.55, 0.25), metallic: 0.6, ..default() });
    // Floor and a colonnade the sun slants through.
    commands.spawn((Mesh3d(meshes.add(Plane3d::default().mesh().size(30.0, 30.0))), MeshMaterial3d(stone.clone())));
    let pillar = meshes.add(Cuboid::new(0.5, 5.0, 0.5));
    for i in 0..7 {
        let z = -6.0 + 2.0 * i as f32;
        commands.spawn((Mesh3d(pillar.clone()), MeshMaterial3d(stone.clone()), Transform::from_xyz(-4.0, 2.5, z)));
    }
    // A lintel over the colonnade.
    commands.spawn((
        Mesh3d(meshes.add(Cuboid::new(1.2, 0.4, 14.0))),
        MeshMaterial3d(stone.clone()),
        Transform::from_xyz(-4.0, 5.2, 0.0),
    ));
    // Things turning and swinging through the spot light's cone.
    commands.spawn((
        Mesh3d(meshes.add(Torus::new(0.7, 1.2))),
        MeshMaterial3d(brass.clone()),
        Transform::from_xyz(1.0, 3.0, 0.0),
        Spinning(0.8),
    ));
    commands.spawn((
        Mesh3d(meshes.add(Cuboid::new(0.8, 0.8, 0.8))),
        MeshMaterial3d(brass.clone()),
        Transform::from_xyz(2.5, 4.2, 1.0),
        Swinging { centre: Vec3::new(2.5, 4.2, 1.0), amplitude: 1.5, speed: 0.9 },
    ));
    commands.spawn((
        Mesh3d(meshes.add(Sphere::new(0.6).mesh().uv(32, 16))),
        MeshMaterial3d(brass),
        Transform::from_xyz(0.0, 1.2, 2.5),
        Swinging { centre: Vec3::new(0.0, 1.2, 2.5), amplitude: 2.0, speed: 0.5 },
    ));
    // The spot light from above, and the sun low through the colonnade.
    commands.spawn((
        SpotLight {
            // Bright: our in-scattering has the phase function's 1/(4π) that Bevy's point and spot
            // fog leaves out (docs/BEVY.md, units).
            intensity: 4_000_000.0,
            color: Color::srgb(1.0, 0.86, 0.7),
            shadow_maps_enabled: true,
            outer_angle: 0.5,
            inner_angle: 0.4,
            range: 40.0,
            ..default()
        },
        Transform::from_xyz(1.5, 9.0, 0.5).looking_at(Vec3::new(1.0, 0.0, 0.5), Vec3::Z),
        VolumetricLight,
    ));
    commands.spawn((
        DirectionalLight {
            illuminance: 4_000.0,
            color: Color::srgb(0.75, 0.82, 1.0),
            shadow_maps_enabled: true,
            ..default()
        },
        Transform::default().looking_to(Vec3::new(0.9, -0.45, 0.15), Vec3::Y),
        VolumetricLight,
    ));
    commands.spawn((
        FogVolume { density_factor: 0.25, absorption: 0.1, scattering: 0.5, scattering_asymmetry: 0.3, ..default() },
        // The spot light inside the box (the analytic method needs it there).
        Transform::from_xyz(0.0, 5.5, 0.0).with_scale(Vec3::new(26.0, 11.0, 26.0)),
    ));
    println!("F: crepuscular / Bevy's fog   arrows or drag: orbit   wheel: zoom   Space: pause   Esc: quit");
}

fn orbit(
    keys: Res<ButtonInput<KeyCode>>,
    buttons: Res<ButtonInput<MouseButton>>,
    motion: Res<AccumulatedMouseMotion>,
    scroll: Res<AccumulatedMouseScroll>,
    time: Res<Time>,
    mut state: ResMut<Orbit>,
    mut cameras: Query<&mut Transform, With<Camera3d>>,
    mut exit: MessageWriter<AppExit>,
) {
    let dt = time.delta_secs();
    let speed = 1.2 * dt;
    if keys.pressed(KeyCode::ArrowLeft) {
        state.yaw -= speed;
    }
    if keys.pressed(KeyCode::ArrowRight) {
        state.yaw += speed;
    }
    if keys.pressed(KeyCode::ArrowUp) {
        state.pitch += speed;
    }
    if keys.pressed(KeyCode::ArrowDown) {
        state.pitch -= speed;
    }
    if buttons.pressed(MouseButton::Left) {
        state.yaw -= motion.delta.x * 0.005;
        state.pitch += motion.delta.y * 0.005;
    }
    state.distance = (state.distance * (1.0 - 0.1 * scroll.delta.y)).clamp(4.0, 40.0);
    state.pitch = state.pitch.clamp(-0.1, 1.3);
    if keys.just_pressed(KeyCode::Space) {
        state.paused = !state.paused;
    }
    if keys.just_pressed(KeyCode::Escape) {
        exit.write(AppExit::Success);
    }
    let centre = Vec3::new(0.0, 2.0, 0.0);
    let eye = centre
        + state.distance
            * Vec3::new(state.yaw.sin() * state.pitch.cos(), state.pitch.sin(), state.yaw.cos() * state.pitch.cos());
    for mut t in cameras.iter_mut() {
        *t = Transform::from_translation(eye).looking_at(centre, Vec3::Y);
    }
}

fn animate(
    time: Res<Time>,
    mut state: ResMut<Orbit>,
    mut spinning: Query<(&mut Transform, &Spinning), Without<Swinging>>,
    mut swinging: Query<(&mut Transform, &Swinging), Without<Spinning>>,
) {
    if state.paused {
        return;
    }
    state.time += time.delta_secs().min(0.1);
    let t = state.time;
    for (mut transform, spin) in spinning.iter_mut() {
        transform.rotation = Quat::from_rotation_x(t * spin.0) * Quat::from_rotation_y(0.5 * t * spin.0);
    }
    for (mut transform, swing) in swinging.iter_mut() {
        transform.translation = swing.centre + Vec3::X * swing.amplitude * (t * swing.speed * 2.0 * PI / 4.0).sin();
    }
}

fn toggle(keys: Res<ButtonInput<KeyCode>>, mut cameras: Query<&mut Crepuscular>) {
    if keys.just_pressed(KeyCode::KeyF) {
        for mut c in cameras.iter_mut() {
            c.enabled = !c.enabled;
        }
    }
}

fn title(stats: Res<CrepuscularStats>, cameras: Query<(Entity, &Crepuscular)>, mut windows: Query<&mut Window>) {
    let Ok((camera, c)) = cameras.single() else { return };
    let text = if c.enabled {
        match stats.get(camera) {
            Some(s) => format!(
                "crepuscular ({}) - frame {}: {:.0} % recomputed - F: Bevy's fog",
                c.settings.method,
                s.ticket.frame,
                100.0 * s.coverage
            ),
            None => format!("crepuscular ({}) - F: Bevy's fog", c.settings.method),
        }
    } else {
        "Bevy's volumetric fog - F: crepuscular".to_string()
    };
    for mut w in windows.iter_mut() {
        if w.title != text {
            w.title = text.clone();
        }
    }
}

fn screenshot(
    mut commands: Commands,
    mut capture: ResMut<Capture>,
    mut exit: MessageWriter<AppExit>,
    mut frame: Local<u32>,
    stats: Res<CrepuscularStats>,
    cameras: Query<Entity, With<Crepuscular>>,
) {
    *frame += 1;
    let Some(path) = capture.path.clone() else { return };
    if *frame == capture.frames {
        commands.spawn(Screenshot::primary_window()).observe(save_to_disk(path));
        capture.taken = Some(*frame);
    }
    // A few frames for the screenshot to be read back and written.
    if capture.taken.is_some_and(|t| *frame >= t + 10) {
        // What the plugin drew, for tests/window.rs: its newest statistics.
        for camera in cameras.iter() {
            match stats.get(camera) {
                Some(s) => println!(
                    "crepuscular drew frame {} of camera {camera}: {:.1} % recomputed",
                    s.ticket.frame,
                    100.0 * s.coverage
                ),
                None => println!("crepuscular drew nothing for camera {camera}"),
            }
        }
        exit.write(AppExit::Success);
    }
}
