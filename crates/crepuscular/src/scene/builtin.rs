//! The built-in scenes: the thesis's six scenes (its Table 6.1), `sun-hall` (sunlight, past
//! the thesis) and `hall-night` (many lights, one of them moving), as TOML files in this crate's `assets/scenes/`, their meshes in `assets/meshes/`.
//!
//! Each is an ordinary scene file a user can copy and edit. They are found in the directory named
//! by `CREPUSCULAR_ASSETS` if set, else in this crate's own `assets/` folder (part of the
//! packaged crate, so a build from crates.io finds them in its registry source).

use std::path::PathBuf;

use super::Scene;
use crate::error::{Error, Result};

/// Name and one-line description of every built-in scene: Table 6.1's, in its order
/// (the first [`THESIS_SCENES`]), then ours.
pub const BUILTIN_SCENES: [(&str, &str); 8] = [
    ("dragon", "the Stanford dragon (48k triangles, non-manifold) moving through shafts cut by pillars"),
    ("bunny", "the Stanford bunny (75k triangles) moving through shafts cut by a window lattice"),
    ("buddha", "the Stanford armadillo (52k, standing in for the Happy Buddha) spinning in the shafts"),
    ("donuts-dragon", "tori orbiting close to the camera and a dragon: the moving region covers most of the screen"),
    ("big-scene", "many moving objects and a big dragon over about half of the screen"),
    ("yeah-right", "one very complex moving model: a 200k-triangle torus knot"),
    (
        "sun-hall",
        "a low sun through four windows into a fog-filled hall; a wind wheel turns and a sign swings in the shafts",
    ),
    (
        "hall-night",
        "a pillared hall at night: eight warm and cold lamps, one swinging, and moonlight; things move in the cones",
    ),
];

/// How many of [`BUILTIN_SCENES`] are the thesis's Table 6.1 (the bench's default set).
pub const THESIS_SCENES: usize = 6;

/// The built-in scene used when none is named.
pub const DEFAULT_SCENE: &str = "dragon";

/// The assets directory (meshes, scenes).
pub fn assets_dir() -> PathBuf {
    match std::env::var_os("CREPUSCULAR_ASSETS") {
        Some(p) => PathBuf::from(p),
        None => PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/assets")),
    }
}

/// The scene file of built-in scene `name`, if `name` is one.
pub fn builtin_path(name: &str) -> Option<PathBuf> {
    BUILTIN_SCENES.iter().any(|(n, _)| *n == name).then(|| assets_dir().join("scenes").join(format!("{name}.toml")))
}

/// Loads a scene by built-in name or by file path.
pub fn resolve_scene(name_or_path: &str) -> Result<Scene> {
    if let Some(p) = builtin_path(name_or_path) {
        return super::file::load_scene(&p);
    }
    let p = PathBuf::from(name_or_path);
    if p.is_file() {
        return super::file::load_scene(&p);
    }
    Err(Error::UnknownScene(name_or_path.to_string()))
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;

    /// The packaged crate must carry everything the built-in scenes read (`cargo package`
    /// includes `assets/`): every mesh file a built-in scene names resolves inside this crate's
    /// `assets/` folder, and exists.
    #[test]
    fn builtin_scenes_read_only_files_inside_the_crate() {
        let crate_assets = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/assets")).canonicalize().unwrap();
        let mut meshes = 0;
        for (name, _) in BUILTIN_SCENES {
            let path = builtin_path(name).unwrap();
            let text = std::fs::read_to_string(&path).unwrap();
            let table: toml::Table = toml::from_str(&text).unwrap();
            for object in table["object"].as_array().unwrap() {
                if let Some(file) = object["mesh"].as_str() {
                    let full =
                        path.parent().unwrap().join(file).canonicalize().unwrap_or_else(|e| panic!("{file}: {e}"));
                    assert!(
                        full.starts_with(&crate_assets),
                        "{name}: {} is outside {}",
                        full.display(),
                        crate_assets.display()
                    );
                    meshes += 1;
                }
            }
        }
        // One mesh file each in dragon, bunny, buddha, donuts-dragon and big-scene (yeah-right's
        // knot and everything else are built-in shapes): the test must have looked at them.
        assert_eq!(meshes, 5, "mesh files named by the built-in scenes");
    }

    /// `hall-night`: eight lamps, spot and point, and the moon; one lamp swinging ±24°, and every
    /// lamp inside the fog box at every frame (the analytic method takes a point or spot light
    /// only inside it).
    #[test]
    fn hall_night_has_eight_lamps_and_the_moon_inside_its_fog_box() {
        use crate::scene::LightKind;
        let s = resolve_scene("hall-night").unwrap();
        let count = |f: fn(&LightKind) -> bool| s.lights.iter().filter(|l| f(&l.light.kind)).count();
        assert_eq!(s.lights.len(), 9);
        assert_eq!(count(|k| matches!(k, LightKind::Directional { .. })), 1);
        assert_eq!(count(|k| matches!(k, LightKind::Spot { .. })), 5);
        assert_eq!(count(|k| matches!(k, LightKind::Point)), 3);
        assert!(s.lights.iter().all(|l| l.light.volumetric));
        let moving: Vec<usize> = (0..s.lights.len()).filter(|&i| s.lights[i].motion.is_some()).collect();
        assert_eq!(moving, [2]);
        let fog = s.medium.bounds.expect("a fog box, for the moon");
        for frame in 0..s.timeline.frames {
            for (i, l) in s.lights_at(frame).iter().enumerate() {
                if !matches!(l.kind, LightKind::Directional { .. }) {
                    assert!(fog.contains(l.position), "light {i} at frame {frame}: {} is outside", l.position);
                }
            }
        }
        // The swing: the cone hangs straight down at rest and tilts 24° either way, at a quarter
        // and three quarters of its 2 s period (frames 15 and 45 at 30 frames/s).
        let tilt = |frame| {
            let axis = s.light_at(2, frame).spot_axis().unwrap();
            axis.x.atan2(-axis.y).to_degrees()
        };
        assert!(tilt(0).abs() < 1e-3, "{}", tilt(0));
        assert!((tilt(15) - 24.0).abs() < 0.01 && (tilt(45) + 24.0).abs() < 0.01, "{} {}", tilt(15), tilt(45));
    }
}
