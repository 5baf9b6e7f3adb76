//! A motion table, the same syntax for an object (`[[object]] motion`) and a light
//! (`[light] motion`): its values checked and turned into a [`Motion`]; and the reach of a body
//! moved by it (every point within the representable range at every frame).
//!
//! No paper: the scene format is ours (README, "Scene format").

use glam::{DVec3, Vec3};

use super::check::Check;
use super::{MotionFile, WHY_DEG_PER_S, WHY_SPEED, WHY_TIME};
use crate::error::Result;
use crate::scene::motion::Keyframe;
use crate::scene::rules::{num, num64, WHY_COORDINATE};
use crate::scene::{Motion, MAX_COORDINATE, MAX_DEG_PER_S, MAX_SPEED, MAX_TIME_S};

/// Checks `m` and converts it; `f(name)` is the path of the motion's owner's field `name`
/// (`object[2].motion.spin.axis`, `light[1].motion.linear.velocity`).
pub(super) fn motion(c: &Check, f: &dyn Fn(&str) -> String, m: MotionFile) -> Result<Motion> {
    // A spin's or an orbit's axis, angular speed and point on the axis.
    let turning = |kind: &str, point_name: &str, axis, deg_per_s, point| -> Result<(Vec3, f32, Vec3)> {
        let g = |n: &str| f(&format!("motion.{kind}.{n}"));
        let axis = c.axis(&g("axis"), axis)?;
        let speed = c.range(&g("deg_per_s"), deg_per_s, -MAX_DEG_PER_S, MAX_DEG_PER_S, "°/s", WHY_DEG_PER_S)?;
        Ok((axis, speed, c.point(&g(point_name), point)?))
    };
    Ok(match m {
        MotionFile::Linear { velocity, duration_s } => Motion::Linear {
            velocity: c.range3(&f("motion.linear.velocity"), velocity, -MAX_SPEED, MAX_SPEED, " m/s", WHY_SPEED)?,
            duration_s: c.range_above(&f("motion.linear.duration_s"), duration_s, 0.0, MAX_TIME_S, " s", WHY_TIME)?,
        },
        MotionFile::Spin { axis, deg_per_s, pivot } => {
            let (axis, deg_per_s, pivot) = turning("spin", "pivot", axis, deg_per_s, pivot)?;
            Motion::Spin { axis, deg_per_s, pivot }
        }
        MotionFile::Orbit { axis, deg_per_s, center } => {
            let (axis, deg_per_s, center) = turning("orbit", "center", axis, deg_per_s, center)?;
            Motion::Orbit { axis, deg_per_s, center }
        }
        MotionFile::Keyframes(keys) => {
            if keys.is_empty() {
                return c.fail(&f("motion.keyframes"), "needs at least one keyframe");
            }
            let mut out: Vec<Keyframe> = Vec::with_capacity(keys.len());
            for (k, key) in keys.iter().enumerate() {
                let g = |n: &str| f(&format!("motion.keyframes[{k}].{n}"));
                let time_s = c.range(&g("time_s"), key.time_s, -MAX_TIME_S, MAX_TIME_S, " s", WHY_TIME)?;
                if let Some(prev) = out.last() {
                    if time_s <= prev.time_s {
                        return c
                            .fail(&g("time_s"), format!("keyframe times must increase, {time_s} ≤ {}", prev.time_s));
                    }
                }
                out.push(Keyframe {
                    time_s,
                    translate: c.point(&g("translate"), key.translate)?,
                    rotate_deg: c.angles(&g("rotate_deg"), key.rotate_deg)?,
                });
            }
            Motion::Keyframes(out)
        }
    })
}

/// A moving body's extent, for [`check_reach`].
pub(super) struct Body<'a> {
    /// What reaches, in the message: "the object's mesh", "the light".
    pub what: &'a str,
    /// The field the rest pose is given by, at fault when it is out of range: "transform",
    /// "position".
    pub rest_field: &'a str,
    /// The name of its rest position, in the message: "translate", "position".
    pub rest_name: &'a str,
    /// The name of its extent, in the message: "mesh extent", "extent to its target".
    pub extent_name: &'a str,
    /// The rest position (world, m).
    pub rest: DVec3,
    /// Half-extent of its rest pose's world bounding box about `rest`.
    pub rest_box: DVec3,
    /// Radius of its bounding sphere about its origin (any orientation).
    pub radius: f64,
}

/// Checks that every point of `body` stays within ±[`MAX_COORDINATE`] on every axis at every
/// frame up to `last_time` (s) under `motion`. Each pose is bounded by a box around a centre:
/// the rest box around the rest position for a body at rest and both ends of a linear motion
/// (its extreme positions); the bounding sphere swept around the pivot or centre for a spin or
/// an orbit, and around each keyframe (whose rotations vary). `f(name)` names the owner's
/// fields.
pub(super) fn check_reach(
    c: &Check,
    f: &dyn Fn(&str) -> String,
    body: &Body,
    motion: Option<&Motion>,
    last_time: f64,
) -> Result<()> {
    let Body { what, rest_field, rest_name, extent_name, rest, rest_box, radius } = *body;
    let sphere = DVec3::splat(radius);
    let at_rest = f(rest_field);
    // (field at fault, which pose, centre, half-extent about it)
    let poses: Vec<(String, String, DVec3, DVec3)> = match motion {
        None => vec![(at_rest, "at rest".into(), rest, rest_box)],
        Some(Motion::Linear { velocity, duration_s }) => {
            let s = (*duration_s as f64).min(last_time);
            vec![
                (at_rest, "at rest".into(), rest, rest_box),
                (
                    f("motion.linear"),
                    format!(
                        "at the far end of its motion ({rest_name} + velocity × {} s, the shorter of duration_s \
                         and the last frame's time)",
                        num64(s)
                    ),
                    rest + velocity.as_dvec3() * s,
                    rest_box,
                ),
            ]
        }
        Some(Motion::Spin { pivot, .. }) => {
            let p = pivot.as_dvec3();
            vec![(f("motion.spin"), "spinning about its pivot".into(), p, sphere + (rest - p).length())]
        }
        Some(Motion::Orbit { center, .. }) => {
            let p = center.as_dvec3();
            vec![(f("motion.orbit"), "orbiting its center".into(), p, sphere + (rest - p).length())]
        }
        Some(Motion::Keyframes(keys)) => keys
            .iter()
            .enumerate()
            .map(|(k, key)| {
                (
                    f(&format!("motion.keyframes[{k}].translate")),
                    "at this keyframe".into(),
                    key.translate.as_dvec3(),
                    sphere,
                )
            })
            .collect(),
    };
    for (field, pose, centre, extent) in poses {
        for (axis, name) in ["x", "y", "z"].iter().enumerate() {
            let reach = centre[axis].abs() + extent[axis];
            if reach.is_nan() || reach > MAX_COORDINATE as f64 {
                return c.fail(
                    &field,
                    format!(
                        "{pose}, {what} reaches |{name}| = {} m (centre {name} = {} m, {extent_name} {} m); \
                         every point of the scene must stay in [{}, {}] m at every frame ({WHY_COORDINATE})",
                        num64(reach),
                        num64(centre[axis]),
                        num64(extent[axis]),
                        num(-MAX_COORDINATE),
                        num(MAX_COORDINATE)
                    ),
                );
            }
        }
    }
    Ok(())
}
