//! A light's frustum, on the CPU (each light of a scene has its own): the shadow-map faces of a spot (one perspective map), point
//! (six faces) or directional light (one orthographic map fitted to the fog box), and the far
//! plane that must enclose every object (the animated ones over the whole timeline, the static
//! ones at their poses). Used by the GPU passes (`passes/frame.rs` writes the faces into the
//! frame uniform) and by the CPU reference (`physics/reference/`), which must see the same
//! map: no GPU dependency here.
//!
//! No paper: standard shadow-map frustum fitting; the far-plane rule is ours (docs/ALGORITHM.md,
//! "Temporal reuse": the far plane stays while the objects fit so that history stays valid).

use glam::{Mat4, Vec3};

use crate::scene::{Light, LightKind, Scene};

/// Near plane of the camera and of the light's shadow-map projections (m).
pub const NEAR: f32 = 0.02;

/// The light's far plane from the scene's reach (the farthest object corner from the light,
/// see [`animated_reach`] and [`static_reach`]): a 5 % margin and 1 m more, so that projections
/// do not change from frame to frame: temporal reuse needs a pixel's inputs to change only when
/// the scene does.
pub fn far_plane(reach: f32) -> f32 {
    reach.max(1.0) * 1.05 + 1.0
}

/// The farthest corner from `from` of the object-space bounds of `scene`'s objects with a
/// motion over the whole animation (sampled at up to 257 frames), at least 1 m. A walk over the
/// timeline: computed again only when the timeline, the light or a motion changes.
pub fn animated_reach(scene: &Scene, from: Vec3) -> f32 {
    let last = scene.timeline.frames.saturating_sub(1);
    let stride = (last / 256).max(1);
    let frames = (0..=last).step_by(stride as usize).chain(std::iter::once(last));
    let animated: Vec<(usize, (Vec3, Vec3))> = scene
        .objects
        .iter()
        .enumerate()
        .filter(|(_, o)| o.motion.is_some())
        .map(|(i, o)| (i, o.mesh.bounds()))
        .collect();
    let mut far: f32 = 1.0;
    if animated.is_empty() {
        return far;
    }
    for frame in frames {
        for &(i, bounds) in &animated {
            far = far.max(corner_reach(scene.world_from_object(i, frame), bounds, from));
        }
    }
    far
}

/// The farthest corner from `from` of the static objects' bounds at their poses (this frame's:
/// a host may move any of them in any frame), at least 1 m: eight corners an object.
pub fn static_reach(objects: impl Iterator<Item = (Mat4, (Vec3, Vec3))>, from: Vec3) -> f32 {
    let mut far: f32 = 1.0;
    for (pose, bounds) in objects {
        far = far.max(corner_reach(pose, bounds, from));
    }
    far
}

/// The eight corners of the axis-aligned box `[lo, hi]`.
pub fn box_corners(lo: Vec3, hi: Vec3) -> [Vec3; 8] {
    std::array::from_fn(|k| Vec3::new([lo.x, hi.x][k & 1], [lo.y, hi.y][(k >> 1) & 1], [lo.z, hi.z][(k >> 2) & 1]))
}

/// The world box `(lo, hi)` holding the box `bounds` placed by `m`.
pub fn placed_box(m: &Mat4, (lo, hi): (Vec3, Vec3)) -> (Vec3, Vec3) {
    let placed = box_corners(lo, hi).map(|c| m.transform_point3(c));
    placed.iter().fold((Vec3::MAX, Vec3::MIN), |(a, b), c| (a.min(*c), b.max(*c)))
}

/// The farthest corner from `from` of the box `(lo, hi)` placed by `m`.
fn corner_reach(m: Mat4, (lo, hi): (Vec3, Vec3), from: Vec3) -> f32 {
    let mut far: f32 = 0.0;
    for c in box_corners(lo, hi) {
        far = far.max(m.transform_point3(c).distance(from));
    }
    far
}

/// The point the light's reach is measured from ([`animated_reach`], [`static_reach`]): a point
/// or spot light's position; for a directional light the fog box's centre, around which its
/// orthographic map's depth range is the reach on either side ([`directional_fit`]).
pub fn reach_origin(scene: &Scene, light: &Light) -> Vec3 {
    match (&light.kind, scene.medium.bounds) {
        (LightKind::Directional { .. }, Some(b)) => 0.5 * (b.min + b.max),
        _ => light.position,
    }
}

/// How far from [`reach_origin`] the light's depth range must reach for the medium alone: a
/// directional light's fog box corners (its map must hold the whole box); 0 for the others.
pub fn fog_reach(scene: &Scene, light: &Light) -> f32 {
    match (&light.kind, scene.medium.bounds) {
        (LightKind::Directional { .. }, Some(b)) => 0.5 * (b.max - b.min).length(),
        _ => 0.0,
    }
}

/// The orthographic shadow map of a directional light travelling along `direction`, with the
/// depth range `far` (see [`far_plane`]: from the reach around the fog box's centre) on either
/// side of the box's centre: `(light_clip_from_world, texel size (m))`. Its square covers the fog
/// box seen along the light (only what lies over the box can shadow the medium; surfaces outside
/// that square are unshadowed). It depends on the box, the direction and `far` alone, so, as the
/// other lights' far planes, it stays while objects move inside the reach and temporal reuse
/// sees unchanged inputs.
pub fn directional_fit(scene: &Scene, light: &Light, direction: Vec3, far: f32) -> (Mat4, f32) {
    let b = scene.medium.bounds.expect("a directional light needs a fog box (checked on load)");
    let centre = 0.5 * (b.min + b.max);
    let up = if direction.cross(Vec3::Y).length() < 1e-3 { Vec3::Z } else { Vec3::Y };
    let basis = Mat4::look_at_rh(centre, centre + direction, up);
    let mut half = 0.0f32;
    for c in box_corners(b.min, b.max) {
        let v = basis.transform_point3(c);
        half = half.max(v.x.abs()).max(v.y.abs());
    }
    let half = half * 1.01 + 0.01;
    let proj = Mat4::orthographic_rh(-half, half, -half, half, -far, far);
    (proj * basis, 2.0 * half / light.shadow_map_size as f32)
}

/// Clip-from-world matrices of the shadow-map faces (1 for a spot light, 6 for a point light)
/// and the texel angle (tangent units per texel at unit distance), with the light's far plane
/// `far` (see [`far_plane`]); for a directional light its one orthographic map
/// ([`directional_fit`]) and its texel size (m).
pub fn light_faces_to(scene: &Scene, light: &Light, far: f32) -> (Vec<Mat4>, f32) {
    match &light.kind {
        LightKind::Spot { target, cutoff_deg } => {
            let axis = (*target - light.position).normalize();
            let up = if axis.cross(Vec3::Y).length() < 1e-3 { Vec3::Z } else { Vec3::Y };
            let view = Mat4::look_at_rh(light.position, light.position + axis, up);
            let proj = Mat4::perspective_rh(2.0 * cutoff_deg.to_radians(), 1.0, NEAR, far);
            (vec![proj * view], 2.0 * cutoff_deg.to_radians().tan() / light.shadow_map_size as f32)
        }
        LightKind::Point => {
            let proj = Mat4::perspective_rh(std::f32::consts::FRAC_PI_2, 1.0, NEAR, far);
            let dirs = [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z];
            let faces = dirs
                .iter()
                .map(|d| {
                    let up = if d.y.abs() > 0.5 { Vec3::Z } else { Vec3::Y };
                    proj * Mat4::look_at_rh(light.position, light.position + *d, up)
                })
                .collect();
            (faces, 2.0 / light.shadow_map_size as f32)
        }
        LightKind::Directional { direction } => {
            let (m, texel) = directional_fit(scene, light, *direction, far);
            (vec![m], texel)
        }
    }
}
