//! Shared by the plugin's integration tests: a headless Bevy app with the plugin (no window,
//! no pipelined rendering, so the render world can be read after each update), cameras
//! rendering into their own HDR images, and the image comparison.

#![allow(dead_code)]

use std::f32::consts::FRAC_PI_4;

use bevy::app::PluginsState;
use bevy::asset::RenderAssetUsages;
use bevy::camera::{Exposure, Hdr, RenderTarget};
use bevy::image::Image;
use bevy::prelude::*;
use bevy::render::render_resource::{TextureFormat, TextureUsages};
use bevy::render::view::Msaa;
use bevy::window::ExitCondition;
use bevy_crepuscular::CrepuscularPlugin;

/// The cameras' image size.
pub const SIZE: [u32; 2] = [64, 40];
/// Where every camera stands and looks.
pub const EYE: Vec3 = Vec3::new(0.0, 1.0, 9.0);
pub const LOOK_AT: Vec3 = Vec3::new(0.0, 1.0, 0.0);
/// Every light's shadow-map size (Bevy's resources).
pub const MAP: usize = 256;

pub fn headless_app() -> App {
    let mut app = App::new();
    app.add_plugins(
        DefaultPlugins
            .set(WindowPlugin { primary_window: None, exit_condition: ExitCondition::DontExit, ..default() })
            .disable::<bevy::winit::WinitPlugin>()
            .disable::<bevy::render::pipelined_rendering::PipelinedRenderingPlugin>(),
    )
    .add_plugins(CrepuscularPlugin)
    .insert_resource(bevy::light::PointLightShadowMap { size: MAP })
    .insert_resource(bevy::light::DirectionalLightShadowMap { size: MAP });
    while app.plugins_state() != PluginsState::Ready {
        bevy::tasks::tick_global_task_pools_on_main_thread();
    }
    app.finish();
    app.cleanup();
    app
}

pub fn target(images: &mut Assets<Image>) -> Handle<Image> {
    let mut image = Image::new_target_texture(SIZE[0], SIZE[1], TextureFormat::Rgba16Float, None);
    image.asset_usage = RenderAssetUsages::RENDER_WORLD;
    image.texture_descriptor.usage |= TextureUsages::COPY_SRC;
    images.add(image)
}

pub fn camera(target: Handle<Image>, msaa: Msaa) -> impl Bundle {
    (
        Camera3d::default(),
        RenderTarget::Image(target.into()),
        Hdr,
        msaa,
        // Bevy's default TonyMcMapface needs the tonemapping_luts feature, which we leave out.
        bevy::core_pipeline::tonemapping::Tonemapping::AcesFitted,
        Transform::from_translation(EYE).looking_at(LOOK_AT, Vec3::Y),
        Projection::Perspective(PerspectiveProjection { fov: FRAC_PI_4, near: 0.1, ..default() }),
        Exposure { ev100: 9.7 },
    )
}

/// Spawns a camera rendering to its own image, with `extra`.
pub fn spawn_camera(app: &mut App, extra: impl Bundle) -> Entity {
    spawn_camera_msaa(app, Msaa::Off, extra)
}

pub fn spawn_camera_msaa(app: &mut App, msaa: Msaa, extra: impl Bundle) -> Entity {
    let world = app.world_mut();
    let image = target(&mut world.resource_mut::<Assets<Image>>());
    world.spawn((camera(image, msaa), extra)).id()
}

/// Mean relative difference of `a` from `b` over RGB: Σ|a − b| / Σ|b|.
pub fn mean_relative(a: &[[f32; 4]], b: &[[f32; 4]]) -> f64 {
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for (p, q) in a.iter().zip(b) {
        for c in 0..3 {
            num += (p[c] as f64 - q[c] as f64).abs();
            den += q[c].abs() as f64;
        }
    }
    num / den.max(1e-30)
}
