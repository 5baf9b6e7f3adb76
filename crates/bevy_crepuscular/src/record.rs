//! The render world's side: Bevy's fog turned off for our cameras, their depth made readable,
//! our frame recorded into Bevy's encoder between the main pass and post-processing (where Bevy
//! 0.19's own fog records, `Core3dSystems::MainPass` → `EarlyPostProcess`), the statistics
//! collected after Bevy's submit.

use bevy::camera::Camera3d;
use bevy::ecs::prelude::*;
use bevy::light::VolumetricFog;
use bevy::render::renderer::{RenderContext, ViewQuery};
use bevy::render::sync_world::MainEntity;
use bevy::render::view::{ExtractedView, ViewDepthTexture, ViewTarget};
use crepuscular::HostView;

use crate::extract::CrepuscularViews;
use crate::CrepuscularStats;

/// Removes the render-world `VolumetricFog` from our cameras before Bevy prepares its fog
/// (`RenderSystems::Prepare`): its pipelines and uniforms are made only for views that have it,
/// and its pass runs only for views with both, so Bevy's fog does not also run there.
pub(crate) fn suppress_bevy_fog(world: &mut World) {
    let ours: Vec<Entity> = world.resource::<CrepuscularViews>().active.keys().copied().collect();
    for e in ours {
        if let Ok(mut entity) = world.get_entity_mut(e) {
            entity.remove::<VolumetricFog>();
        }
    }
}

/// Our cameras' depth textures get `TEXTURE_BINDING` (`ds` is reconstructed from them), before
/// Bevy makes them; as Bevy's fog does for its cameras.
pub(crate) fn depth_texture_binding(views: Res<CrepuscularViews>, mut cameras: Query<(Entity, &mut Camera3d)>) {
    for (e, mut camera) in cameras.iter_mut() {
        if views.active.contains_key(&e) {
            camera.depth_texture_usages.0 |= wgpu::TextureUsages::TEXTURE_BINDING.bits();
        }
    }
}

/// `Core3d`, after the main pass: records the camera's shadow maps, `ds` from Bevy's depth
/// (reversed Z, infinite far plane: told from the matrix), the scattering and the composite into
/// Bevy's HDR main texture, in Bevy's encoder (submitted with the frame).
pub(crate) fn record(
    view: ViewQuery<(&ViewTarget, &ViewDepthTexture, &ExtractedView, &MainEntity)>,
    mut views: ResMut<CrepuscularViews>,
    mut ctx: RenderContext,
) {
    let (target, depth, extracted, main) = view.into_inner();
    let camera = main.id();
    let views = &mut *views;
    if !views.active.values().any(|&c| c == camera) {
        return;
    }
    let Some(state) = views.views.get_mut(&camera) else { return };
    let size = depth.texture.size();
    let size = [size.width, size.height];
    let viewport = extracted.viewport;
    if viewport.x != 0 || viewport.y != 0 || viewport.z != size[0] || viewport.w != size[1] {
        state.warn_once(
            camera,
            format!(
                "its viewport {viewport} does not cover its {}x{} target; crepuscular draws whole targets only, so it is skipped",
                size[0], size[1]
            ),
        );
        return;
    }
    let host = HostView {
        view_from_world: extracted.world_from_view.to_matrix().inverse(),
        clip_from_view: extracted.clip_from_view,
        size,
        // With MSAA crepuscular reads sample 0 of the multisampled depth.
        depth: depth.view(),
        target: target.main_texture_view(),
    };
    if let Err(e) = state.volumetrics.record(ctx.command_encoder(), &host) {
        state.warn_once(camera, format!("frame not recorded: {e}"));
    }
}

/// `RenderSystems::Cleanup` (after Bevy's submit): each camera's statistics that arrived, the
/// newest kept in [`CrepuscularStats`]. Never waits.
pub(crate) fn collect_stats(mut views: ResMut<CrepuscularViews>, stats: Res<CrepuscularStats>) {
    for (&camera, state) in views.views.iter_mut() {
        match state.volumetrics.collect() {
            Ok(arrived) => {
                if let Some(newest) = arrived.into_iter().last() {
                    stats.set(camera, newest);
                }
            }
            Err(e) => state.warn_once(camera, format!("statistics lost: {e}")),
        }
    }
}
