//! The parts of an object that need more than a range check: its scale (a number or three),
//! its builtin mesh table (the shape and the parameters that shape takes), and the reach of its
//! motion (every vertex within the representable range at every frame, [`check_reach`]).
//!
//! No paper: the scene format is ours (README, "Scene format").

use glam::{DVec3, Vec3};

use super::check::{describe, number, Check};
use super::motion::{check_reach, Body};
use super::{WHY_SCALE, WHY_SIZE};
use crate::error::Result;
use crate::scene::shapes::{Shape, MAX_COUNT};
use crate::scene::{Object, MAX_COORDINATE, MAX_SCALE, MIN_SCALE};

/// A transform's scale: a number (uniform) or an array of 3 numbers, each in
/// `[MIN_SCALE, MAX_SCALE]`.
pub(super) fn scale(c: &Check, field: &str, v: Option<&toml::Value>) -> Result<Vec3> {
    let factor = |field: &str, v: &toml::Value| match number(v) {
        Some(x) => c.range(field, x, MIN_SCALE, MAX_SCALE, "", WHY_SCALE),
        None => c.fail(field, format!("must be a number, got {}", describe(v))),
    };
    match v {
        None => Ok(Vec3::ONE),
        Some(toml::Value::Array(a)) if a.len() == 3 => {
            let mut s = [0.0; 3];
            for (k, x) in a.iter().enumerate() {
                s[k] = factor(&format!("{field}[{k}]"), x)?;
            }
            Ok(Vec3::from(s))
        }
        Some(v @ (toml::Value::Integer(_) | toml::Value::Float(_))) => Ok(Vec3::splat(factor(field, v)?)),
        Some(other) => c.fail(
            field,
            format!("must be a number (uniform scale) or an array of 3 numbers (per axis), got {}", describe(other)),
        ),
    }
}

/// The built-in shapes and the parameters each takes.
const BUILTINS: [(&str, &[&str]); 5] = [
    ("plane", &["size"]),
    ("box", &["size"]),
    ("sphere", &["radius", "segments", "rings"]),
    ("torus", &["major_radius", "minor_radius", "segments", "sides"]),
    ("torus-knot", &["p", "q", "radius", "tube_radius", "segments", "sides"]),
];

pub(super) fn builtin_shape(c: &Check, field: &str, t: &toml::Table) -> Result<Shape> {
    let fx = |n: &str| format!("{field}.{n}");
    let names = || BUILTINS.map(|(n, _)| format!("\"{n}\"")).join(", ");
    let kind = match t.get("builtin") {
        Some(toml::Value::String(k)) => k.as_str(),
        Some(other) => {
            return c.fail(&fx("builtin"), format!("must be a shape name ({}), got {}", names(), describe(other)))
        }
        None => {
            return c
                .fail(field, format!("a builtin mesh table needs `builtin = <shape>` with a shape among {}", names()))
        }
    };
    let Some((_, allowed)) = BUILTINS.iter().find(|(n, _)| *n == kind) else {
        return c.fail(&fx("builtin"), format!("unknown shape \"{kind}\" ({})", names()));
    };
    if let Some(k) = t.keys().find(|k| *k != "builtin" && !allowed.contains(&k.as_str())) {
        let message = if BUILTINS.iter().any(|(_, p)| p.contains(&k.as_str())) {
            format!("not a parameter of builtin \"{kind}\" (it takes: {})", allowed.join(", "))
        } else {
            format!("unknown field `{k}` in builtin mesh \"{kind}\", expected one of: builtin, {}", allowed.join(", "))
        };
        return c.fail(&fx(k), message);
    }
    // A length in (0, MAX_COORDINATE] m.
    let length = |n: &str, v: &toml::Value| match number(v) {
        Some(x) => c.range_above(&fx(n), x, 0.0, MAX_COORDINATE, " m", WHY_SIZE),
        None => c.fail(&fx(n), format!("must be a number (m), got {}", describe(v))),
    };
    let f32_or = |n: &str, d: f32| t.get(n).map_or(Ok(d), |v| length(n, v));
    // A count; its range per shape is checked by `Shape::validate`.
    let u32_or = |n: &str, d: u32| match t.get(n) {
        None => Ok(d),
        Some(toml::Value::Integer(i)) => u32::try_from(*i)
            .or_else(|_| c.fail(&fx(n), format!("must be a non-negative integer (at most {MAX_COUNT}), got {i}"))),
        Some(v) => c.fail(&fx(n), format!("must be an integer, got {}", describe(v))),
    };
    let size = |dims: usize, d: &[f32]| -> Result<Vec<f32>> {
        match t.get("size") {
            None => Ok(d.to_vec()),
            Some(toml::Value::Array(a)) if a.len() == dims => {
                a.iter().enumerate().map(|(k, v)| length(&format!("size[{k}]"), v)).collect()
            }
            Some(v) => c.fail(&fx("size"), format!("must be an array of {dims} numbers (m), got {}", describe(v))),
        }
    };
    let shape = match kind {
        "plane" => {
            let s = size(2, &[1.0, 1.0])?;
            Shape::Plane { size: [s[0], s[1]] }
        }
        "box" => {
            let s = size(3, &[1.0, 1.0, 1.0])?;
            Shape::Box { size: Vec3::new(s[0], s[1], s[2]) }
        }
        "sphere" => Shape::Sphere {
            radius: f32_or("radius", 0.5)?,
            segments: u32_or("segments", 48)?,
            rings: u32_or("rings", 24)?,
        },
        "torus" => Shape::Torus {
            major_radius: f32_or("major_radius", 0.5)?,
            minor_radius: f32_or("minor_radius", 0.2)?,
            segments: u32_or("segments", 48)?,
            sides: u32_or("sides", 24)?,
        },
        _ => Shape::TorusKnot {
            p: u32_or("p", 2)?,
            q: u32_or("q", 3)?,
            radius: f32_or("radius", 0.5)?,
            tube_radius: f32_or("tube_radius", 0.1)?,
            segments: u32_or("segments", 256)?,
            sides: u32_or("sides", 24)?,
        },
    };
    if let Err(e) = shape.validate() {
        return c.fail(field, e);
    }
    Ok(shape)
}

/// Checks that every vertex of `o` stays within ±[`MAX_COORDINATE`] on every axis at every frame
/// up to `last_time` (s) ([`check_reach`]): its mesh's bounds, scaled and rotated, about its
/// translation at rest, its bounding sphere when it turns.
pub(super) fn check_object_reach(c: &Check, f: &dyn Fn(&str) -> String, o: &Object, last_time: f64) -> Result<()> {
    if let Some(p) = o.mesh.positions.iter().find(|p| !p.is_finite()) {
        return c.fail(&f("mesh"), format!("has a vertex at {p}: positions must be finite"));
    }
    let scale = o.transform.scale.as_dvec3();
    // Object-space radius of the mesh's bounding sphere about its origin, scaled.
    let radius = o.mesh.positions.iter().map(|p| p.as_dvec3().length()).fold(0.0, f64::max) * scale.max_element();
    // Half-extent of the rest pose's world bounding box about the object origin.
    let (lo, hi) = o.mesh.bounds();
    let rotation = o.transform.rotation().as_dquat();
    let mut rest_box = DVec3::ZERO;
    for k in 0..8 {
        let corner = DVec3::new(
            if k & 1 == 0 { lo.x } else { hi.x } as f64,
            if k & 2 == 0 { lo.y } else { hi.y } as f64,
            if k & 4 == 0 { lo.z } else { hi.z } as f64,
        );
        rest_box = rest_box.max((rotation * (corner * scale)).abs());
    }
    let body = Body {
        what: "the object's mesh",
        rest_field: "transform",
        rest_name: "translate",
        extent_name: "mesh extent",
        rest: o.transform.translate.as_dvec3(),
        rest_box,
        radius,
    };
    check_reach(c, f, &body, o.motion.as_ref(), last_time)
}
