//! A light's frustum, on the CPU (each light of a scene has its own): the shadow-map faces of a spot (one perspective map), point
//! (six faces) or directional light (one orthographic map fitted to the fog box), and the far
//! plane that must enclose every object (the animated ones over the whole timeline, the static
//! ones at their poses), and the depth a froxel grid must reach (the farthest visible point of
//! the objects). Used by the GPU passes (`passes/frame.rs` writes the faces into the
//! frame uniform) and by the CPU reference (`physics/reference/`), which must see the same
//! map: no GPU dependency here.
//!
//! No paper: standard shadow-map frustum fitting; the far-plane rule is ours (docs/ALGORITHM.md,
//! "Temporal reuse": the far plane stays while the objects fit so that history stays valid).

use glam::{DMat3, DVec3, DVec4, Mat4, Vec3};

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
    let mut far: f32 = 1.0;
    over_timeline(scene, |m, bounds| far = far.max(corner_reach(m, bounds, from)));
    far
}

/// Calls `f` with the pose and object-space bounds of every object of `scene` with a motion, at
/// up to 257 frames of the animation (every frame of a short one, the last always).
fn over_timeline(scene: &Scene, mut f: impl FnMut(Mat4, (Vec3, Vec3))) {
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
    if animated.is_empty() {
        return;
    }
    for frame in frames {
        for &(i, bounds) in &animated {
            f(scene.world_from_object(i, frame), bounds);
        }
    }
}

/// The view depth a froxel grid must reach: the farthest point, in view depth along the unit
/// `forward` from `eye`, of the objects' boxes inside the view pyramid of `clip_from_world` (the
/// animated objects over the timeline, the static ones at their poses; see [`visible_depth`]),
/// with a 1 % margin and at least [`far_plane`]`(0)`. Where every pixel sees an object this is
/// the visible depth, not the scene's extent behind or beside the camera; a sky ray ends there
/// too (as before at the farthest corner: a grid has a far end).
pub fn visible_far(
    scene: &Scene,
    statics: impl Iterator<Item = (Mat4, (Vec3, Vec3))>,
    clip_from_world: Mat4,
    eye: Vec3,
    forward: Vec3,
) -> f32 {
    let mut far: f32 = 0.0;
    let mut take = |m: Mat4, bounds| {
        if let Some(d) = visible_depth(clip_from_world, eye, forward, m, bounds) {
            far = far.max(d);
        }
    };
    over_timeline(scene, &mut take);
    for (m, bounds) in statics {
        take(m, bounds);
    }
    (far * 1.01 + 0.01).max(far_plane(0.0))
}

/// The largest view depth (`forward · (p − eye)`, `forward` a unit vector) over the part of the
/// box `(lo, hi)` placed by the affine `m` that lies inside the four side planes of
/// `clip_from_world`'s view pyramid, or `None` when none of it does. The part is the convex
/// intersection of the box's six planes and the pyramid's four (x ≥ −w, x ≤ w, y ≥ −w, y ≤ w of
/// clip space), so its deepest point is one of its vertices: every point where three of the
/// ten planes meet and that no other plane cuts off, in f64, in object space (a box wholly
/// inside or wholly beside the pyramid is decided from its corners alone).
pub fn visible_depth(clip_from_world: Mat4, eye: Vec3, forward: Vec3, m: Mat4, (lo, hi): (Vec3, Vec3)) -> Option<f32> {
    let clip = (clip_from_world * m).as_dmat4();
    let (r0, r1, r3) = (clip.row(0), clip.row(1), clip.row(3));
    let corners = box_corners(lo, hi).map(Vec3::as_dvec3);
    let (lo, hi) = (lo.as_dvec3(), hi.as_dvec3());
    // Planes (n, d) with the inside at n·p + d ≥ 0.
    let planes: [DVec4; 10] = [
        r3 + r0,
        r3 - r0,
        r3 + r1,
        r3 - r1,
        DVec4::new(1.0, 0.0, 0.0, -lo.x),
        DVec4::new(-1.0, 0.0, 0.0, hi.x),
        DVec4::new(0.0, 1.0, 0.0, -lo.y),
        DVec4::new(0.0, -1.0, 0.0, hi.y),
        DVec4::new(0.0, 0.0, 1.0, -lo.z),
        DVec4::new(0.0, 0.0, -1.0, hi.z),
    ];
    let m = m.as_dmat4();
    let f = forward.as_dvec3();
    let depth = DVec4::new(
        f.dot(m.x_axis.truncate()),
        f.dot(m.y_axis.truncate()),
        f.dot(m.z_axis.truncate()),
        f.dot(m.w_axis.truncate()) - f.dot(eye.as_dvec3()),
    );
    // The common cases without the enumeration (a camera move recomputes this for every
    // object): a box wholly outside one side plane is not seen; a box wholly inside all four is
    // its own intersection, whose deepest point is its deepest corner.
    let side = |q: &DVec4, c: &DVec3| q.truncate().dot(*c) + q.w;
    if planes[..4].iter().any(|q| corners.iter().all(|c| side(q, c) < 0.0)) {
        return None;
    }
    if planes[..4].iter().all(|q| corners.iter().all(|c| side(q, c) >= 0.0)) {
        let d = corners.iter().map(|c| depth.truncate().dot(*c) + depth.w).fold(f64::MIN, f64::max);
        return Some(d as f32);
    }
    let scale = lo.abs().max(hi.abs()).max_element().max(1.0);
    let mut deepest: Option<f64> = None;
    for a in 0..planes.len() {
        for b in a + 1..planes.len() {
            for c in b + 1..planes.len() {
                let (pa, pb, pc) = (planes[a], planes[b], planes[c]);
                let rows = DMat3::from_cols(pa.truncate(), pb.truncate(), pc.truncate()).transpose();
                let size = pa.truncate().length() * pb.truncate().length() * pc.truncate().length();
                if rows.determinant().abs() <= 1e-12 * size {
                    continue;
                }
                let p = rows.inverse() * DVec3::new(-pa.w, -pb.w, -pc.w);
                let inside = planes.iter().all(|q| side(q, &p) >= -1e-9 * (q.truncate().length() * scale + q.w.abs()));
                if inside {
                    let d = depth.truncate().dot(p) + depth.w;
                    deepest = Some(deepest.map_or(d, |e| e.max(d)));
                }
            }
        }
    }
    deepest.map(|d| d as f32)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A camera at `eye` looking down −Z with a 90° vertical field of view, square.
    fn camera(eye: Vec3) -> Mat4 {
        let clip_from_view = Mat4::perspective_infinite_reverse_rh(std::f32::consts::FRAC_PI_2, 1.0, NEAR);
        clip_from_view * Mat4::look_at_rh(eye, eye + Vec3::NEG_Z, Vec3::Y)
    }

    #[test]
    fn visible_depth_is_the_deepest_point_of_the_box_inside_the_view() {
        let (eye, forward) = (Vec3::ZERO, Vec3::NEG_Z);
        let depth = |m: Mat4, lo: Vec3, hi: Vec3| visible_depth(camera(eye), eye, forward, m, (lo, hi));
        // Inside a room [-5, 5]³ at its centre, at 90°: the back wall at 5 m bounds the view
        // (its corners at (±5, ±5, −5) on the pyramid's edges); the corners behind the eye
        // (8.66 m away, what the farthest-corner rule gave) are not seen.
        let room = depth(Mat4::IDENTITY, Vec3::splat(-5.0), Vec3::splat(5.0)).unwrap();
        assert!((room - 5.0).abs() < 1e-4, "{room}");
        assert!(corner_reach(Mat4::IDENTITY, (Vec3::splat(-5.0), Vec3::splat(5.0)), eye) > 8.66);
        // Wider than the view: its back face where the pyramid meets it, 20 m.
        let wide = depth(Mat4::IDENTITY, Vec3::new(-100.0, -100.0, -20.0), Vec3::new(100.0, 100.0, -5.0)).unwrap();
        assert!((wide - 20.0).abs() < 1e-3, "{wide}");
        // Behind the eye, or beside the view: nothing seen.
        assert_eq!(depth(Mat4::IDENTITY, Vec3::new(-1.0, -1.0, 2.0), Vec3::new(1.0, 1.0, 4.0)), None);
        assert_eq!(depth(Mat4::IDENTITY, Vec3::new(30.0, -1.0, -10.0), Vec3::new(31.0, 1.0, -8.0)), None);
        // Half in view: a long box along x from −50 to 50 at y ∈ [−1, 1], z ∈ [−12, −10]. Its
        // deepest visible point is at z = −12 (the view is 24 m wide there): 12 m.
        let half = depth(Mat4::IDENTITY, Vec3::new(-50.0, -1.0, -12.0), Vec3::new(50.0, 1.0, -10.0)).unwrap();
        assert!((half - 12.0).abs() < 1e-3, "{half}");
        // Wholly in view (decided from its corners): its deepest corner, 12 m.
        let inside = depth(Mat4::IDENTITY, Vec3::new(-1.0, -1.0, -12.0), Vec3::new(1.0, 1.0, -10.0)).unwrap();
        assert!((inside - 12.0).abs() < 1e-4, "{inside}");
        // Placed by a pose: a unit box scaled by 2 and moved to z = −30 reaches 32 m.
        let m = Mat4::from_translation(Vec3::new(0.0, 0.0, -30.0)) * Mat4::from_scale(Vec3::splat(2.0));
        let placed = depth(m, Vec3::splat(-1.0), Vec3::splat(1.0)).unwrap();
        assert!((placed - 32.0).abs() < 1e-3, "{placed}");
        // A flat box (a floor quad, no thickness) is still seen: y = −1 from z = −1 to −9.
        let floor = depth(Mat4::IDENTITY, Vec3::new(-10.0, -1.0, -9.0), Vec3::new(10.0, -1.0, -1.0)).unwrap();
        assert!((floor - 9.0).abs() < 1e-3, "{floor}");
    }
}
