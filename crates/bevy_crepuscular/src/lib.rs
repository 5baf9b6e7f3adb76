//! # bevy_crepuscular
//!
//! Exact volumetric light shafts in Bevy 0.19: [crepuscular]'s single scattering (the
//! thesis *Temporally Adaptive Sampling for Volumetric Shadow Algorithms*, on the analytic
//! integral over the shadow map, with last frame's scattering reused where nothing changed) as a
//! drop-in for Bevy's own volumetric fog.
//!
//! ```no_run
//! use bevy::prelude::*;
//! use bevy_crepuscular::CrepuscularPlugin;
//!
//! App::new().add_plugins((DefaultPlugins, CrepuscularPlugin)).run();
//! ```
//!
//! **Drop-in.** The plugin reads Bevy's own components: `VolumetricFog` on a camera,
//! `VolumetricLight` on `DirectionalLight`, `PointLight` and `SpotLight` entities, a
//! `FogVolume`, and every `Mesh3d` with its `GlobalTransform` as a shadow caster (unless
//! `NotShadowCaster`). A camera with `VolumetricFog` renders crepuscular's shafts instead of
//! Bevy's (Bevy's fog pass is turned off for it); add a [`Crepuscular`] component to choose the
//! method, scale and reuse, or to turn ours off for that camera (`enabled: false`: Bevy's fog
//! runs again). A camera with [`Crepuscular`] and no `VolumetricFog` renders ours too.
//!
//! **Every volumetric light in the frame** is a light of ours, each with its own shadow map
//! (sizes from `PointLightShadowMap` and `DirectionalLightShadowMap`, as Bevy's). Lights without
//! `VolumetricLight` are not added (they light Bevy's surfaces only). Ours always shadow, from
//! the `Mesh3d` casters, whatever `shadow_maps_enabled` says.
//!
//! **One fog volume.** crepuscular's medium is one axis-aligned box: the `FogVolume` with the
//! lowest `Entity` is used and a warning names the others. Without a `FogVolume` nothing is
//! drawn (as Bevy draws no fog without one).
//!
//! **Units.** Bevy's HDR target holds luminance × exposure. A point or spot light's `intensity`
//! (lumens) enters as `colour · intensity/(4π)` — Bevy's own candela divisor, for spots too —
//! and a directional light's `illuminance` (lux) as it is, each times the camera's exposure
//! (`2^(−ev100)/1.2`) and the fog volume's tint (`fog_color · light_tint · light_intensity`).
//! So our `Lsctr`, in those units, adds to Bevy's shading. Radiometrically (a 555 nm source)
//! divide by 683 lm/W: `I = Φ/(4π·683)` W/sr, `E = E_v/683` W/m². The medium:
//! `σa = absorption · density_factor`, `σs = scattering · density_factor` per metre,
//! Henyey–Greenstein with `scattering_asymmetry`. See [`convert`].
//!
//! **What a camera needs**: `Hdr` (our `L = colour·e^{−σt·ds} + Lsctr` is added before tone
//! mapping) and a viewport covering its whole target; a camera without them is skipped with a
//! warning naming it. With MSAA (Bevy's default, 4×) crepuscular reads sample 0 of the
//! multisampled depth (it resolves it into a single-sampled one each frame: one depth per
//! pixel): at silhouette pixels `ds` is then sample 0's, while Bevy's colour there is the
//! samples' average. The plugin adds
//! `TEXTURE_BINDING` to the depth textures of its cameras itself. With `TemporalJitter` (TAA)
//! the depth is jittered against the unjittered matrix we are given.
//!
//! **Nothing is re-uploaded per frame**: meshes are converted once per asset (re-read when the
//! asset is modified), objects and lights go through crepuscular's handle API only when their
//! values change (a spawned entity is `add_object`, a moved one `set_object_transform`, a
//! despawned one `remove_object`), so the temporal reuse keeps everything that did not change.
//!
//! Statistics of each camera's frames (coverage, per-pass GPU times) arrive a frame or more late
//! in [`CrepuscularStats`].
//!
//! [crepuscular]: crepuscular

#![deny(missing_docs)]
// ECS system parameters are tuples of queries by nature (Bevy's own crates allow this lint).
#![allow(clippy::type_complexity)]

pub mod convert;
mod extract;
pub mod readback;
mod record;

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use bevy::app::{App, Plugin};
use bevy::core_pipeline::core_3d::prepare_core_3d_depth_textures;
use bevy::core_pipeline::{Core3d, Core3dSystems};
use bevy::ecs::prelude::*;
use bevy::render::{ExtractSchedule, Render, RenderApp, RenderSystems};

pub use crepuscular;
pub use crepuscular::{FrameStats, Settings};
pub use extract::CrepuscularViews;

/// crepuscular's settings for one camera (method, scattering scale, reuse, …); a camera with
/// `VolumetricFog` and no `Crepuscular` uses [`Settings::default`].
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Crepuscular {
    /// How the in-scattering is computed.
    pub settings: Settings,
    /// `false`: this camera renders no crepuscular shafts (Bevy's own fog, if it has
    /// `VolumetricFog`). Switching is immediate; switching back rebuilds the camera's state.
    pub enabled: bool,
}

impl Default for Crepuscular {
    fn default() -> Self {
        Self { settings: Settings::default(), enabled: true }
    }
}

/// The newest statistics of each camera (by its main-world `Entity`), shared by the main and
/// the render world: a frame or more late, as the GPU finishes.
#[derive(Resource, Clone, Default)]
pub struct CrepuscularStats(Arc<Mutex<HashMap<Entity, FrameStats>>>);

impl CrepuscularStats {
    /// The newest statistics of `camera`, if any arrived.
    pub fn get(&self, camera: Entity) -> Option<FrameStats> {
        self.0.lock().ok()?.get(&camera).cloned()
    }

    pub(crate) fn set(&self, camera: Entity, stats: FrameStats) {
        if let Ok(mut map) = self.0.lock() {
            map.insert(camera, stats);
        }
    }

    pub(crate) fn forget(&self, camera: Entity) {
        if let Ok(mut map) = self.0.lock() {
            map.remove(&camera);
        }
    }
}

/// The `Core3d` system set in which the plugin records a camera's crepuscular frame (shadow
/// maps, scattering, composite into the HDR main texture), after `Core3dSystems::MainPass` and
/// before `Core3dSystems::EarlyPostProcess`: order your own `Core3d` systems against it.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct CrepuscularPass;

/// The plugin: see the [crate documentation](crate).
#[derive(Default)]
pub struct CrepuscularPlugin;

impl Plugin for CrepuscularPlugin {
    fn build(&self, app: &mut App) {
        let stats = CrepuscularStats::default();
        app.insert_resource(stats.clone()).add_systems(bevy::app::PostUpdate, extract::resync_switched_cameras);
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .insert_resource(stats)
            .init_resource::<extract::CrepuscularViews>()
            .add_systems(ExtractSchedule, extract::extract.before(bevy::render::render_asset::AssetExtractionSystems))
            .add_systems(
                Render,
                (
                    record::suppress_bevy_fog.in_set(RenderSystems::PrepareViews),
                    record::depth_texture_binding.in_set(RenderSystems::Prepare).before(prepare_core_3d_depth_textures),
                    record::collect_stats.in_set(RenderSystems::Cleanup),
                ),
            )
            .add_systems(
                Core3d,
                record::record
                    .in_set(CrepuscularPass)
                    .after(Core3dSystems::MainPass)
                    .before(Core3dSystems::EarlyPostProcess),
            );
    }
}
