//! What the core's frame constants and temporal history belong to: the keys that decide whether
//! the frame uniform and the shadow-map faces are computed again ([`ConstantsKey`]), whether last
//! frame's scattering may be reused at all ([`HistoryKey`]), and whether the animated objects'
//! reach over the timeline is walked again ([`ReachKey`]). Not the objects: any object may move,
//! come or go in any frame, and the exact mask sees it (the thesis, temporally adaptive sampling).

use super::*;

/// What decides whether a light's history may be reused at all: the camera, the light, the
/// medium, the render settings and the light's far plane (everything in its frame uniform). Not the
/// objects: any object may move in any frame (by its motion or by a new `transform`), and the
/// exact mask compares each pixel's inputs, so it catches every motion; the thesis mask draws
/// every object whose pose changed.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct HistoryKey {
    pub(super) view: ViewKey,
    pub(super) light: crate::scene::Light,
    pub(super) medium: crate::scene::Medium,
    pub(super) settings: RenderSettings,
    /// Bits of the light's far plane (m).
    pub(super) light_far: u32,
}

/// Whose view the frame is seen from: the scene camera's (the harness) or a host's matrices
/// (their bits).
#[derive(Clone, Debug, PartialEq)]
pub(super) enum ViewKey {
    Camera(crate::scene::Camera),
    Host([u32; 32]),
}

impl ViewKey {
    pub(super) fn host(view_from_world: glam::Mat4, clip_from_view: glam::Mat4) -> Self {
        let mut bits = [0; 32];
        for (b, v) in
            bits.iter_mut().zip(view_from_world.to_cols_array().into_iter().chain(clip_from_view.to_cols_array()))
        {
            *b = v.to_bits();
        }
        ViewKey::Host(bits)
    }
}

/// What the frame constants are computed from: the history's inputs but the far plane, and
/// the timeline. Not the objects: the light's far plane must enclose them, and grows when one
/// leaves it (see [`Core::prepare`]), but an object's move leaves the constants alone.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct ConstantsKey {
    pub(super) view: ViewKey,
    pub(super) light: crate::scene::Light,
    pub(super) medium: crate::scene::Medium,
    pub(super) settings: RenderSettings,
    pub(super) timeline: crate::scene::Timeline,
}

impl ConstantsKey {
    pub(super) fn of(scene: &Scene, light: &crate::scene::Light, view: ViewKey, settings: RenderSettings) -> Self {
        Self { view, light: light.clone(), medium: scene.medium, settings, timeline: scene.timeline }
    }

    pub(super) fn history(&self, light_far: f32) -> HistoryKey {
        HistoryKey {
            view: self.view.clone(),
            light: self.light.clone(),
            medium: self.medium,
            settings: self.settings,
            light_far: light_far.to_bits(),
        }
    }
}

/// What the animated objects' reach over the timeline ([`animated_reach`], a walk over the
/// whole animation) was computed for: the light's position, the timeline, and each animated
/// object's rest placement and motion.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct ReachKey {
    pub(super) from: [u32; 3],
    pub(super) timeline: crate::scene::Timeline,
    pub(super) animated: Vec<(usize, [f32; 16], crate::scene::Motion)>,
}

impl ReachKey {
    pub(super) fn of(scene: &Scene, light: &crate::scene::Light) -> Self {
        let animated = scene
            .objects
            .iter()
            .enumerate()
            .filter_map(|(i, o)| o.motion.clone().map(|m| (i, o.transform.matrix().to_cols_array(), m)))
            .collect();
        Self { from: reach_origin(scene, light).to_array().map(f32::to_bits), timeline: scene.timeline, animated }
    }
}

/// What the frame uniform (written to its buffer) and the shadow-map faces were computed for:
/// they do not depend on the frame index, so they are computed once and again only when the
/// view, light, medium, render settings or timeline change, or when the light's far plane
/// must grow. The far plane stays where it was while the scene still fits inside it (so that
/// moving an object keeps the history) and grows when it does not.
pub(super) struct FrameConstants {
    pub(super) key: ConstantsKey,
    pub(super) light_far: f32,
    pub(super) faces: Vec<glam::Mat4>,
}

/// The scene's render settings with these options' overrides. For [`Method::Raymarch`]
/// the sample bound is the fixed step count (its shader marches exactly that many).
pub(super) fn render_settings(options: &RenderOptions, scene: &Scene) -> RenderSettings {
    let max_samples = match options.method {
        Method::Raymarch => options.raymarch_steps,
        _ => options.max_samples.unwrap_or(scene.render.max_samples),
    };
    RenderSettings { march_step: options.march_step.unwrap_or(scene.render.march_step), max_samples, ..scene.render }
}
