//! From Bevy's main world into each camera's crepuscular instance, once per frame
//! (`ExtractSchedule`): the cameras that render our shafts, the fog volume as the medium, the
//! volumetric lights, the `Mesh3d` casters. Only changes reach the handle API — a mesh is
//! converted once per asset, an object is added when it appears, moved when its
//! `GlobalTransform` changed, removed when it is gone — so the temporal reuse keeps the rest.

use std::collections::{HashMap, HashSet};

use bevy::asset::{AssetEvent, AssetId, Assets};
use bevy::camera::visibility::InheritedVisibility;
use bevy::camera::{Camera, Exposure, Hdr};
use bevy::ecs::message::MessageReader;
use bevy::ecs::prelude::*;
use bevy::light::{
    DirectionalLight, DirectionalLightShadowMap, FogVolume, NotShadowCaster, PointLight, PointLightShadowMap,
    SpotLight, VolumetricFog, VolumetricLight,
};
use bevy::log::warn;
use bevy::math::Mat4;
use bevy::mesh::{Mesh, Mesh3d};
use bevy::render::renderer::{RenderDevice, RenderQueue};
use bevy::render::sync_world::{RenderEntity, SyncToRenderWorld};
use bevy::render::Extract;
use bevy::transform::components::GlobalTransform;
use crepuscular::scene::{Light, Medium};
use crepuscular::{LightId, MeshId, ObjectFlags, ObjectId, Settings, Volumetrics};

use crate::convert::{self, LightScale};
use crate::{Crepuscular, CrepuscularStats};

/// One camera's crepuscular instance and what it was last given.
pub(crate) struct ViewState {
    pub(crate) volumetrics: Volumetrics,
    settings: Settings,
    /// The meshes added, by asset, with how many objects use each.
    meshes: HashMap<AssetId<Mesh>, (MeshId, usize)>,
    objects: HashMap<Entity, Placed>,
    lights: HashMap<Entity, (LightId, Light)>,
    medium: Option<Medium>,
    /// Warnings already given (each once per camera).
    warned: HashSet<String>,
}

/// An object as last given to the handle API.
struct Placed {
    id: ObjectId,
    mesh: AssetId<Mesh>,
    pose: Mat4,
    flags: ObjectFlags,
    seen: u64,
}

impl ViewState {
    pub(crate) fn warn_once(&mut self, camera: Entity, message: String) {
        if self.warned.insert(message.clone()) {
            warn!("bevy_crepuscular, camera {camera}: {message}");
        }
    }
}

/// Every camera's state (render world), and which render entities draw ours this frame.
#[derive(Resource, Default)]
pub struct CrepuscularViews {
    pub(crate) views: HashMap<Entity, ViewState>,
    /// Render entity → main entity of the cameras recording this frame (fog volume present,
    /// requirements met).
    pub(crate) active: HashMap<Entity, Entity>,
    /// Warnings about cameras that have no state (no `Hdr`), once each.
    warned: HashSet<String>,
    frame: u64,
    /// Meshes whose conversion failed, until the asset changes (no retry every frame).
    refused_meshes: HashSet<AssetId<Mesh>>,
}

impl CrepuscularViews {
    /// The crepuscular instance of the camera whose main-world entity is `camera`.
    pub fn volumetrics(&self, camera: Entity) -> Option<&Volumetrics> {
        self.views.get(&camera).map(|v| &v.volumetrics)
    }

    fn warn_once(&mut self, message: String) {
        if self.warned.insert(message.clone()) {
            warn!("bevy_crepuscular: {message}");
        }
    }
}

/// Whether a camera renders our shafts: it has `VolumetricFog` or [`Crepuscular`], and not
/// `Crepuscular { enabled: false }`.
fn ours(fog: bool, settings: Option<&Crepuscular>) -> bool {
    match settings {
        Some(c) => c.enabled,
        None => fog,
    }
}

type CameraItem<'a> =
    (Entity, RenderEntity, &'a Camera, Option<&'a Crepuscular>, Has<VolumetricFog>, Option<&'a Exposure>, Has<Hdr>);
/// The volumetric lights of each kind.
type LightQueries<'w, 's> = (
    Query<'w, 's, (Entity, &'static PointLight, &'static GlobalTransform), With<VolumetricLight>>,
    Query<'w, 's, (Entity, &'static SpotLight, &'static GlobalTransform), With<VolumetricLight>>,
    Query<'w, 's, (Entity, &'static DirectionalLight, &'static GlobalTransform), With<VolumetricLight>>,
);
type ObjectItem<'a> = (Entity, &'a Mesh3d, Ref<'a, GlobalTransform>, Has<NotShadowCaster>, &'a InheritedVisibility);

/// Main world → each camera's instance (see the module documentation).
#[allow(clippy::too_many_arguments)]
pub(crate) fn extract(
    mut views: ResMut<CrepuscularViews>,
    stats: Res<CrepuscularStats>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    cameras: Extract<Query<CameraItem>>,
    assets: Extract<Res<Assets<Mesh>>>,
    mut mesh_events: Extract<MessageReader<AssetEvent<Mesh>>>,
    objects: Extract<Query<ObjectItem>>,
    lights: Extract<LightQueries>,
    fogs: Extract<Query<(Entity, &FogVolume, &GlobalTransform)>>,
    map_sizes: Extract<(Option<Res<PointLightShadowMap>>, Option<Res<DirectionalLightShadowMap>>)>,
) {
    let views = &mut *views;
    views.frame += 1;
    views.active.clear();
    let modified: HashSet<AssetId<Mesh>> = mesh_events
        .read()
        .filter_map(|e| match e {
            AssetEvent::Modified { id } | AssetEvent::Removed { id } => Some(*id),
            _ => None,
        })
        .collect();
    for id in &modified {
        views.refused_meshes.remove(id);
    }
    let (point_map, directional_map) =
        (map_sizes.0.as_ref().map_or(1024, |m| m.size), map_sizes.1.as_ref().map_or(2048, |m| m.size));
    // The fog volume: the lowest entity's; the others named.
    let mut fog_list: Vec<_> = fogs.iter().collect();
    fog_list.sort_by_key(|(e, ..)| *e);
    if fog_list.len() > 1 {
        let others: Vec<String> = fog_list[1..].iter().map(|(e, ..)| e.to_string()).collect();
        views.warn_once(format!(
            "{} fog volumes; crepuscular's medium is one box: {} is used, left out: {}",
            fog_list.len(),
            fog_list[0].0,
            others.join(", ")
        ));
    }
    let fog = fog_list.first().map(|(e, fog, at)| (*e, convert::fog_volume(fog, at)));

    let mut live = HashSet::new();
    for (camera, render_entity, bevy_camera, settings, has_fog, exposure, hdr) in cameras.iter() {
        if !bevy_camera.is_active || !ours(has_fog, settings) {
            continue;
        }
        if !hdr {
            views.warn_once(format!(
                "camera {camera} has no Hdr: our in-scattering is added before tone mapping, so it is skipped"
            ));
            continue;
        }
        let settings = settings.map_or_else(Settings::default, |c| c.settings);
        live.insert(camera);
        if let std::collections::hash_map::Entry::Vacant(slot) = views.views.entry(camera) {
            let device = device.wgpu_device();
            // An `Hdr` camera's main texture (the target we blend into) is `Rgba16Float`.
            match Volumetrics::new(device, &queue.0, wgpu::TextureFormat::Rgba16Float, settings) {
                Ok(volumetrics) => {
                    slot.insert(ViewState {
                        volumetrics,
                        settings,
                        meshes: HashMap::new(),
                        objects: HashMap::new(),
                        lights: HashMap::new(),
                        medium: None,
                        warned: HashSet::new(),
                    });
                }
                Err(e) => {
                    views.warn_once(format!("camera {camera}: crepuscular refused its settings: {e}"));
                    continue;
                }
            }
        }
        let frame = views.frame;
        let view = views.views.get_mut(&camera).expect("inserted above");
        if view.settings != settings {
            match view.volumetrics.set_settings(settings) {
                Ok(()) => view.settings = settings,
                Err(e) => view.warn_once(camera, format!("settings refused, the previous ones kept: {e}")),
            }
        }
        let Some((fog_entity, (medium, tint, fog_warnings))) = &fog else {
            continue;
        };
        for w in fog_warnings {
            view.warn_once(camera, format!("fog volume {fog_entity}: {w}"));
        }
        let scale = LightScale { exposure: exposure.copied().unwrap_or_default().exposure(), tint: *tint };
        let medium_changed = view.medium.as_ref() != Some(medium);
        // Lights first with the medium (one call when both changed: one refusal check).
        sync_lights(view, camera, &lights, scale, point_map, directional_map, medium_changed.then_some(medium));
        if view.medium.is_none() {
            // The medium was refused (with the lights it came with): nothing to draw.
            continue;
        }
        sync_objects(view, camera, &objects, &assets, &modified, &mut views.refused_meshes, frame);
        views.active.insert(render_entity, camera);
    }
    // Cameras gone, switched off or no longer qualifying: their state and statistics go.
    views.views.retain(|camera, _| {
        let keep = live.contains(camera);
        if !keep {
            stats.forget(*camera);
        }
        keep
    });
}

/// The volumetric lights of the frame into `view`: added, changed or removed by value, and the
/// medium with them when it changed.
fn sync_lights(
    view: &mut ViewState,
    camera: Entity,
    lights: &LightQueries,
    scale: LightScale,
    point_map: usize,
    directional_map: usize,
    medium: Option<&Medium>,
) {
    let mut wanted: Vec<(Entity, Light)> = Vec::new();
    for (e, light, at) in lights.0.iter() {
        wanted.push((e, convert::point_light(light, at, scale, point_map)));
    }
    for (e, light, at) in lights.1.iter() {
        let (light, warning) = convert::spot_light(light, at, scale, directional_map);
        if let Some(w) = warning {
            view.warn_once(camera, format!("spot light {e}: {w}"));
        }
        wanted.push((e, light));
    }
    for (e, light, at) in lights.2.iter() {
        wanted.push((e, convert::directional_light(light, at, scale, directional_map)));
    }
    if let Some(medium) = medium {
        // A new medium is checked against the lights it will have: remove the departed first,
        // then set the medium together with the first changed light, then the rest.
        match view.volumetrics.set_medium(*medium) {
            Ok(()) => view.medium = Some(*medium),
            Err(e) => {
                view.warn_once(camera, format!("fog volume refused: {e}"));
                return;
            }
        }
    }
    let present: HashSet<Entity> = wanted.iter().map(|(e, _)| *e).collect();
    let gone: Vec<Entity> = view.lights.keys().filter(|e| !present.contains(e)).copied().collect();
    for e in gone {
        let (id, _) = view.lights.remove(&e).expect("listed");
        if let Err(err) = view.volumetrics.remove_light(id) {
            view.warn_once(camera, format!("light {e}: {err}"));
        }
    }
    for (e, light) in wanted {
        match view.lights.get(&e) {
            Some((_, last)) if *last == light => {}
            Some(&(id, _)) => match view.volumetrics.set_light(id, light.clone()) {
                Ok(()) => {
                    view.lights.insert(e, (id, light));
                }
                Err(err) => view.warn_once(camera, format!("light {e} refused, kept as it was: {err}")),
            },
            None => match view.volumetrics.add_light(light.clone()) {
                Ok(id) => {
                    view.lights.insert(e, (id, light));
                }
                Err(err) => view.warn_once(camera, format!("light {e} refused: {err}")),
            },
        }
    }
}

/// The `Mesh3d` entities into `view`: added when they appear (their mesh converted at its first
/// object), moved when their transform changed, re-added when their mesh or flags changed,
/// removed when despawned, hidden or no longer a mesh.
fn sync_objects(
    view: &mut ViewState,
    camera: Entity,
    objects: &Query<ObjectItem>,
    assets: &Assets<Mesh>,
    modified: &HashSet<AssetId<Mesh>>,
    refused: &mut HashSet<AssetId<Mesh>>,
    frame: u64,
) {
    // Modified meshes: their objects re-added with the new data.
    for id in modified {
        if view.meshes.contains_key(id) {
            let users: Vec<Entity> = view.objects.iter().filter(|(_, p)| p.mesh == *id).map(|(e, _)| *e).collect();
            for e in users {
                remove_object(view, camera, e);
            }
        }
    }
    for (e, mesh3d, at, no_shadow, visible) in objects.iter() {
        if !visible.get() {
            continue;
        }
        let mesh = mesh3d.id();
        let flags = if no_shadow { ObjectFlags::NONE } else { ObjectFlags::CASTS_SHADOWS };
        if let Some(placed) = view.objects.get_mut(&e) {
            if placed.mesh == mesh && placed.flags == flags {
                placed.seen = frame;
                if at.is_changed() {
                    let pose = at.to_matrix();
                    if pose != placed.pose {
                        let id = placed.id;
                        placed.pose = pose;
                        if let Err(err) = view.volumetrics.set_object_transform(id, pose) {
                            view.warn_once(camera, format!("mesh entity {e}: {err}"));
                        }
                    }
                }
                continue;
            }
            remove_object(view, camera, e);
        }
        let Some(mesh_id) = mesh_handle(view, camera, assets, mesh, refused) else {
            continue;
        };
        let pose = at.to_matrix();
        match view.volumetrics.add_object(mesh_id, pose, flags) {
            Ok(id) => {
                view.meshes.get_mut(&mesh).expect("added").1 += 1;
                view.objects.insert(e, Placed { id, mesh, pose, flags, seen: frame });
            }
            Err(err) => view.warn_once(camera, format!("mesh entity {e} left out: {err}")),
        }
    }
    let gone: Vec<Entity> = view.objects.iter().filter(|(_, p)| p.seen != frame).map(|(e, _)| *e).collect();
    for e in gone {
        remove_object(view, camera, e);
    }
}

/// The handle of `mesh` in `view`, converting and adding it at its first use; `None` (warned
/// once) when it is not loaded yet or cannot be converted.
fn mesh_handle(
    view: &mut ViewState,
    camera: Entity,
    assets: &Assets<Mesh>,
    mesh: AssetId<Mesh>,
    refused: &mut HashSet<AssetId<Mesh>>,
) -> Option<MeshId> {
    if let Some((id, _)) = view.meshes.get(&mesh) {
        return Some(*id);
    }
    if refused.contains(&mesh) {
        return None;
    }
    // Not loaded yet: tried again next frame.
    let data = assets.get(mesh)?;
    let converted = match convert::mesh(data) {
        Ok(m) => m,
        Err(why) => {
            refused.insert(mesh);
            view.warn_once(camera, format!("mesh {mesh} casts no volumetric shadow: {why}"));
            return None;
        }
    };
    match view.volumetrics.add_mesh(converted) {
        Ok(id) => {
            view.meshes.insert(mesh, (id, 0));
            Some(id)
        }
        Err(err) => {
            refused.insert(mesh);
            view.warn_once(camera, format!("mesh {mesh} refused: {err}"));
            None
        }
    }
}

/// Removes entity `e`'s object, and its mesh once no object uses it.
fn remove_object(view: &mut ViewState, camera: Entity, e: Entity) {
    let Some(placed) = view.objects.remove(&e) else { return };
    if let Err(err) = view.volumetrics.remove_object(placed.id) {
        view.warn_once(camera, format!("mesh entity {e}: {err}"));
    }
    if let Some((id, users)) = view.meshes.get_mut(&placed.mesh) {
        *users -= 1;
        if *users == 0 {
            let id = *id;
            view.meshes.remove(&placed.mesh);
            if let Err(err) = view.volumetrics.remove_mesh(id) {
                view.warn_once(camera, format!("mesh {}: {err}", placed.mesh));
            }
        }
    }
}

/// Main world, `PostUpdate`: a camera with `VolumetricFog` that switches from Bevy's fog to ours
/// at run time gets a fresh render entity (its old one keeps Bevy's fog components, which we
/// cannot name; a fresh one never gets them).
pub(crate) fn resync_switched_cameras(
    mut commands: Commands,
    cameras: Query<(Entity, Option<&Crepuscular>, Has<VolumetricFog>), With<Camera>>,
    mut bevy_fog: Local<HashSet<Entity>>,
) {
    let mut now = HashSet::new();
    for (e, settings, fog) in cameras.iter() {
        if !fog {
            continue;
        }
        if ours(fog, settings) {
            if bevy_fog.contains(&e) {
                commands.entity(e).remove::<SyncToRenderWorld>().insert(SyncToRenderWorld);
            }
        } else {
            now.insert(e);
        }
    }
    *bevy_fog = now;
}
