//! Rigid motions of objects, as closed-form functions of time.
//!
//! The thesis's scenes move objects rigidly (translation and rotation); these four kinds cover
//! them. Each is evaluated from the frame time alone (no integration, no state), so frame `k`
//! is the same whether rendered in sequence or alone.

use glam::{Mat4, Quat, Vec3};

use super::Transform;

/// One keyframe of a [`Motion::Keyframes`] track.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Keyframe {
    /// Time (s); keyframes are strictly increasing in time.
    pub time_s: f32,
    /// Translation at this time (replaces the rest transform's translation).
    pub translate: Vec3,
    /// Rotation at this time, Euler degrees X, Y, Z (replaces the rest rotation).
    pub rotate_deg: Vec3,
}

/// How an object moves.
#[derive(Clone, Debug, PartialEq)]
pub enum Motion {
    /// Back and forth along a line: moves with `velocity` for `duration_s` seconds from the
    /// rest position, then back at the same speed, and so on (a triangle wave).
    Linear {
        /// Velocity (m/s) of the outward leg.
        velocity: Vec3,
        /// Duration of one leg (s); the extreme offset is `velocity · duration_s`.
        duration_s: f32,
    },
    /// Rotation of the object about a world-space axis through `pivot`.
    Spin {
        /// Unit axis.
        axis: Vec3,
        /// Angular speed (degrees/s), right-handed about `axis`.
        deg_per_s: f32,
        /// A point on the axis (world, m).
        pivot: Vec3,
    },
    /// The rest position circles `center` about `axis`; the orientation is unchanged.
    Orbit {
        /// Unit axis.
        axis: Vec3,
        /// Angular speed (degrees/s).
        deg_per_s: f32,
        /// Centre of the circle (world, m).
        center: Vec3,
    },
    /// Piecewise-linear translation and spherical-linear rotation between keyframes, held
    /// constant before the first and after the last.
    Keyframes(Vec<Keyframe>),
}

/// Offset along the leg of a triangle wave: `t` folded into `[0, d]`.
pub fn triangle_wave(t: f32, d: f32) -> f32 {
    let p = t.rem_euclid(2.0 * d);
    if p <= d {
        p
    } else {
        2.0 * d - p
    }
}

impl Motion {
    /// `world_from_object` at time `t` (s) for an object whose rest placement is `rest`.
    pub fn world_from_object(&self, rest: &Transform, t: f32) -> Mat4 {
        match self {
            Motion::Linear { velocity, duration_s } => {
                Mat4::from_translation(*velocity * triangle_wave(t, *duration_s)) * rest.matrix()
            }
            Motion::Spin { axis, deg_per_s, pivot } => {
                let r = Quat::from_axis_angle(*axis, (deg_per_s * t).to_radians());
                Mat4::from_translation(*pivot) * Mat4::from_quat(r) * Mat4::from_translation(-*pivot) * rest.matrix()
            }
            Motion::Orbit { axis, deg_per_s, center } => {
                let r = Quat::from_axis_angle(*axis, (deg_per_s * t).to_radians());
                let p = *center + r * (rest.translate - *center);
                Mat4::from_scale_rotation_translation(rest.scale, rest.rotation(), p)
            }
            Motion::Keyframes(keys) => {
                let (translate, rotation) = sample_keyframes(keys, t);
                Mat4::from_scale_rotation_translation(rest.scale, rotation, translate)
            }
        }
    }
}

fn sample_keyframes(keys: &[Keyframe], t: f32) -> (Vec3, Quat) {
    let rot = |k: &Keyframe| Transform { rotate_deg: k.rotate_deg, ..Transform::default() }.rotation();
    let first = &keys[0];
    let last = &keys[keys.len() - 1];
    if t <= first.time_s {
        return (first.translate, rot(first));
    }
    if t >= last.time_s {
        return (last.translate, rot(last));
    }
    let i = keys.windows(2).position(|w| t < w[1].time_s).unwrap_or(keys.len() - 2);
    let (a, b) = (&keys[i], &keys[i + 1]);
    let s = (t - a.time_s) / (b.time_s - a.time_s);
    (a.translate.lerp(b.translate, s), rot(a).slerp(rot(b), s))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn origin_at(m: Mat4) -> Vec3 {
        m.transform_point3(Vec3::ZERO)
    }
    // f32 matrix products of O(10) values: a few ulps of 10, far below any visible motion.
    const EPS: f32 = 1e-5;

    #[test]
    fn linear_is_a_triangle_wave() {
        let rest = Transform { translate: Vec3::new(1.0, 0.0, 0.0), ..Default::default() };
        let m = Motion::Linear { velocity: Vec3::new(0.5, 0.0, -1.0), duration_s: 2.0 };
        // Closed form: offset = v·t on the way out (t ≤ 2), v·(4 − t) on the way back, period 4.
        for (t, s) in [(0.0, 0.0), (1.0, 1.0), (2.0, 2.0), (3.0, 1.0), (4.0, 0.0), (5.5, 1.5), (7.25, 0.75)] {
            let want = Vec3::new(1.0 + 0.5 * s, 0.0, -s);
            assert!(origin_at(m.world_from_object(&rest, t)).distance(want) < EPS, "t={t}");
        }
    }

    #[test]
    fn spin_rotates_about_the_pivot() {
        let rest = Transform { translate: Vec3::new(2.0, 1.0, 0.0), ..Default::default() };
        let m = Motion::Spin { axis: Vec3::Y, deg_per_s: 90.0, pivot: Vec3::new(1.0, 0.0, 0.0) };
        // After 1 s (90° right-handed about +Y) the point 1 m along +X from the pivot is 1 m along −Z.
        let p = origin_at(m.world_from_object(&rest, 1.0));
        assert!(p.distance(Vec3::new(1.0, 1.0, -1.0)) < EPS, "{p}");
        // The object's own +X axis turns with it.
        let x = m.world_from_object(&rest, 1.0).transform_vector3(Vec3::X);
        assert!(x.distance(Vec3::NEG_Z) < EPS);
        // Full turn after 4 s.
        assert!(origin_at(m.world_from_object(&rest, 4.0)).distance(rest.translate) < 1e-4);
    }

    #[test]
    fn orbit_keeps_orientation() {
        let rest = Transform {
            translate: Vec3::new(3.0, 0.5, 0.0),
            rotate_deg: Vec3::new(0.0, 30.0, 0.0),
            ..Default::default()
        };
        let m = Motion::Orbit { axis: Vec3::Y, deg_per_s: 45.0, center: Vec3::ZERO };
        let w = m.world_from_object(&rest, 2.0); // 90°
        assert!(origin_at(w).distance(Vec3::new(0.0, 0.5, -3.0)) < EPS);
        let x = w.transform_vector3(Vec3::X);
        let want = rest.matrix().transform_vector3(Vec3::X);
        assert!(x.distance(want) < EPS, "orientation must not change: {x} vs {want}");
    }

    #[test]
    fn keyframes_interpolate_and_clamp() {
        let keys = vec![
            Keyframe { time_s: 1.0, translate: Vec3::ZERO, rotate_deg: Vec3::ZERO },
            Keyframe { time_s: 3.0, translate: Vec3::new(4.0, 0.0, 0.0), rotate_deg: Vec3::new(0.0, 90.0, 0.0) },
            Keyframe { time_s: 4.0, translate: Vec3::new(4.0, 2.0, 0.0), rotate_deg: Vec3::new(0.0, 90.0, 0.0) },
        ];
        let m = Motion::Keyframes(keys);
        let rest = Transform::default();
        assert!(origin_at(m.world_from_object(&rest, 0.0)).distance(Vec3::ZERO) < EPS);
        assert!(origin_at(m.world_from_object(&rest, 2.0)).distance(Vec3::new(2.0, 0.0, 0.0)) < EPS);
        assert!(origin_at(m.world_from_object(&rest, 3.5)).distance(Vec3::new(4.0, 1.0, 0.0)) < EPS);
        assert!(origin_at(m.world_from_object(&rest, 9.0)).distance(Vec3::new(4.0, 2.0, 0.0)) < EPS);
        // Halfway between 0° and 90° about Y by slerp: 45°.
        let x = m.world_from_object(&rest, 2.0).transform_vector3(Vec3::X);
        let h = std::f32::consts::FRAC_1_SQRT_2;
        assert!(x.distance(Vec3::new(h, 0.0, -h)) < EPS, "{x}");
    }
}
