//! The built-in scenes: the thesis's six scenes (its Table 6.1) and `sun-hall` (sunlight, past
//! the thesis), as TOML files in `assets/scenes/`.
//!
//! Each is an ordinary scene file a user can copy and edit. They are found in the directory named
//! by `CREPUSCULAR_ASSETS` if set, else in the `assets/` folder of the source tree this crate was
//! built from.

use std::path::PathBuf;

use super::Scene;
use crate::error::{Error, Result};

/// Name and one-line description of every built-in scene: Table 6.1's, in its order
/// (the first [`THESIS_SCENES`]), then ours.
pub const BUILTIN_SCENES: [(&str, &str); 7] = [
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
];

/// How many of [`BUILTIN_SCENES`] are the thesis's Table 6.1 (the bench's default set).
pub const THESIS_SCENES: usize = 6;

/// The built-in scene used when none is named.
pub const DEFAULT_SCENE: &str = "dragon";

/// The assets directory (meshes, scenes).
pub fn assets_dir() -> PathBuf {
    match std::env::var_os("CREPUSCULAR_ASSETS") {
        Some(p) => PathBuf::from(p),
        None => PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets")),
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
