//! The lights of a scene file: one `[light]` table, or any number (at least one) of `[[light]]`
//! tables, never both. Each is checked by the model's rules ([`Light::check_as`]) under its name
//! in the file, `light` for the single table, `light[i]` (0-based, file order) for the array's
//! entries, and its motion (the objects' syntax, [`super::motion`]) is checked like an
//! object's.
//!
//! No paper: the scene format is ours (README, "Scene format").

use std::path::Path;

use glam::{DVec3, Vec3};

use super::check::Check;
use super::motion::{check_reach, motion, Body};
use super::{LightFile, LightsFile, MotionFile};
use crate::error::{Error, Result};
use crate::scene::{Light, LightKind, Medium, SceneLight};

/// The file's lights, each with the name its fields go by (`light`, or `light[i]`), in file
/// order; none is an error.
pub(super) fn entries(c: &Check, lights: Option<LightsFile>) -> Result<Vec<(String, LightFile)>> {
    let entries: Vec<(String, LightFile)> = match lights {
        None => Vec::new(),
        Some(LightsFile::One(l)) => vec![("light".to_string(), l)],
        Some(LightsFile::Many(ls)) => ls.into_iter().enumerate().map(|(i, l)| (format!("light[{i}]"), l)).collect(),
    };
    if entries.is_empty() {
        return c
            .fail("light", "a scene needs at least one light: a `[light]` table, or one `[[light]]` table per light");
    }
    Ok(entries)
}

/// `[light]` and `[[light]]` headers in one file (which TOML refuses, as a key defined twice):
/// the error naming both, with their lines; `None` when the file does not mix them.
pub(super) fn mixed_tables(path: &Path, text: &str) -> Option<Error> {
    let (mut table, mut array) = (None, None);
    for (n, line) in text.lines().enumerate() {
        let line = line.trim_start_matches('\u{feff}').trim_start();
        let header = |open: &str, close: &str| {
            line.strip_prefix(open).and_then(|r| r.split_once(close)).is_some_and(|(key, rest)| {
                key.trim() == "light" && matches!(rest.trim_start().chars().next(), None | Some('#'))
            })
        };
        if header("[[", "]]") {
            array.get_or_insert(n + 1);
        } else if header("[", "]") {
            table.get_or_insert(n + 1);
        }
    }
    let (table, array) = (table?, array?);
    Some(Error::input(
        path,
        Some(format!("line {}", table.max(array))),
        format!(
            "`[light]` (line {table}) and `[[light]]` (line {array}) in one file: give either one `[light]` \
             table or one `[[light]]` table per light, not both (write every light as `[[light]]`)"
        ),
    ))
}

/// The light `name` at rest, its fields checked: what is missing or misplaced for its kind
/// here, the values by [`Light::check_as`].
pub(super) fn light(c: &Check, name: &str, l: &LightFile) -> Result<Light> {
    let field = |f: &str| format!("{name}.{f}");
    let kind_name = l.kind.as_str();
    // The kind first: what is missing or misplaced depends on it.
    if !matches!(kind_name, "spot" | "point" | "directional") {
        return c.fail(&field("kind"), format!("must be \"spot\", \"point\" or \"directional\", got \"{kind_name}\""));
    }
    if kind_name == "directional" {
        for (given, f) in [
            (l.position.is_some(), "position"),
            (l.target.is_some(), "target"),
            (l.cutoff_deg.is_some(), "cutoff_deg"),
            (l.intensity.is_some(), "intensity"),
        ] {
            if given {
                return c.fail(&field(f), "is not for a directional light (it has `direction` and `irradiance`)");
            }
        }
    } else {
        for (given, f) in [(l.direction.is_some(), "direction"), (l.irradiance.is_some(), "irradiance")] {
            if given {
                return c.fail(&field(f), format!("is for directional lights only; this light is `{kind_name}`"));
            }
        }
    }
    // The values are checked by the model's rules (`Light::check_as`, shared with the host's
    // handle API); here only what is missing or misplaced.
    let position = match (kind_name, l.position) {
        ("directional", _) => Vec3::ZERO,
        (_, Some(p)) => Vec3::from(p),
        (_, None) => return c.fail(name, format!("missing field `position` (a {kind_name} light needs one)")),
    };
    let kind = match kind_name {
        "point" => {
            if l.target.is_some() || l.cutoff_deg.is_some() {
                return c
                    .fail(&field("kind"), "`target` and `cutoff_deg` are for spot lights only; this light is `point`");
            }
            LightKind::Point
        }
        "spot" => {
            let Some(target) = l.target else { return c.fail(&field("target"), "a spot light needs a target") };
            let Some(cutoff) = l.cutoff_deg else {
                return c.fail(&field("cutoff_deg"), "a spot light needs a cone half-angle");
            };
            LightKind::Spot { target: Vec3::from(target), cutoff_deg: cutoff }
        }
        _ => {
            let Some(direction) = l.direction else {
                return c.fail(name, "missing field `direction` (where a directional light travels)");
            };
            // Any non-zero direction: normalised here (the model takes a unit vector).
            LightKind::Directional { direction: c.axis(&field("direction"), direction)? }
        }
    };
    let intensity = match (&kind, l.intensity, l.irradiance) {
        (LightKind::Directional { .. }, _, Some(e)) => Vec3::from(e),
        (LightKind::Directional { .. }, _, None) => {
            return c.fail(name, "missing field `irradiance` (W/m², RGB, of a directional light)")
        }
        (_, Some(i), _) => Vec3::from(i),
        (_, None, _) => return c.fail(name, "missing field `intensity`"),
    };
    let light = Light { kind, position, intensity, shadow_map_size: l.shadow_map_size, volumetric: l.volumetric };
    c.at(light.check_as(name))?;
    Ok(light)
}

/// A directional light needs a fog box: its path through a medium filling all space would be
/// infinitely long.
pub(super) fn check_medium(c: &Check, name: &str, light: &Light, medium: &Medium) -> Result<()> {
    if matches!(light.kind, LightKind::Directional { .. }) && medium.bounds.is_none() {
        return c.fail(
            &format!("{name}.kind"),
            "a directional light needs a bounded medium: give `[medium] bounds = { min = [..], max = [..] }` \
             (sunlight through a medium filling all space would cross infinitely much of it)",
        );
    }
    Ok(())
}

/// The light `name` with its motion, checked like an object's: its values in range, and its
/// position and a spot's target within the representable range at every frame up to
/// `last_time` (s) (conservatively: a box of the target's distance about the position). A
/// directional light's position is not used; its motion turns only its direction.
pub(super) fn with_motion(
    c: &Check,
    name: &str,
    light: Light,
    m: Option<MotionFile>,
    last_time: f64,
) -> Result<SceneLight> {
    let f = |n: &str| format!("{name}.{n}");
    let Some(m) = m else { return Ok(light.into()) };
    let m = motion(c, &f, m)?;
    let offset = match light.kind {
        LightKind::Spot { target, .. } => (target - light.position).as_dvec3(),
        LightKind::Point => DVec3::ZERO,
        LightKind::Directional { .. } => return Ok(SceneLight { light, motion: Some(m) }),
    };
    let body = Body {
        what: "the light",
        rest_field: "position",
        rest_name: "position",
        extent_name: "extent to its target",
        rest: light.position.as_dvec3(),
        rest_box: DVec3::splat(offset.length()),
        radius: offset.length(),
    };
    check_reach(c, &f, &body, Some(&m), last_time)?;
    Ok(SceneLight { light, motion: Some(m) })
}
