//! TOML scene files: parsing, validation, mesh loading.
//!
//! Every field is documented in README.md ("Scene format"). Unknown fields are errors (a typo
//! must not be silently ignored), every number must be finite, and impossible values (negative
//! σ, a cone wider than a shadow map can hold, zero scale) are rejected. Numbers whose magnitude
//! `f32` rendering cannot represent are rejected too, against the bounds documented in
//! [`super`] ("Representable ranges"). Every error names the file, the line, the field's path
//! (and the object's name), the value and what is accepted. Mesh paths are relative to the
//! scene file.
//!
//! No paper: the scene format is ours (README, "Scene format").
//!
//! - `check`: the validation context, which places every refusal at its line, field and object.
//! - `convert`: [`parse_scene`], the parsed file checked field by field and turned into a [`Scene`].
//! - `lights`: each light (`[light]`, or any number of `[[light]]`) checked and turned into a
//!   [`super::SceneLight`], its motion included.
//! - `objects`: what an object needs beyond a range check: its scale, its builtin mesh, and the
//!   reach of its motion.
//! - `motion`: a motion table (objects' and lights' alike) checked and converted, and the reach
//!   of a moving body over the timeline.

mod check;
mod convert;
mod lights;
mod motion;
mod objects;

use std::path::Path;

use serde::Deserialize;

use super::{RenderSettings, Scene, Timeline};
use crate::error::{Error, Result};

pub use convert::parse_scene;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    name: Option<String>,
    camera: CameraFile,
    /// `[light]` (one light) or `[[light]]` (any number); `None` when the file has neither.
    light: Option<LightsFile>,
    medium: MediumFile,
    #[serde(default)]
    timeline: TimelineFile,
    #[serde(default)]
    render: RenderFile,
    #[serde(rename = "object", default)]
    objects: Vec<ObjectFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraFile {
    position: [f32; 3],
    target: [f32; 3],
    fov_y_deg: f32,
    size: [u32; 2],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LightFile {
    kind: String,
    position: Option<[f32; 3]>,
    target: Option<[f32; 3]>,
    cutoff_deg: Option<f32>,
    intensity: Option<[f32; 3]>,
    direction: Option<[f32; 3]>,
    irradiance: Option<[f32; 3]>,
    #[serde(default = "default_shadow_map_size")]
    shadow_map_size: u32,
    /// Whether it scatters in the medium (a light that does not only lights surfaces).
    #[serde(default = "default_true")]
    volumetric: bool,
    motion: Option<MotionFile>,
}

/// The lights of a file: one `[light]` table, or an array of `[[light]]` tables.
enum LightsFile {
    One(LightFile),
    Many(Vec<LightFile>),
}

impl<'de> Deserialize<'de> for LightsFile {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = LightsFile;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a `[light]` table or an array of `[[light]]` tables")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> std::result::Result<LightsFile, A::Error> {
                LightFile::deserialize(serde::de::value::MapAccessDeserializer::new(map)).map(LightsFile::One)
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, seq: A) -> std::result::Result<LightsFile, A::Error> {
                Vec::deserialize(serde::de::value::SeqAccessDeserializer::new(seq)).map(LightsFile::Many)
            }
        }
        d.deserialize_any(Visitor)
    }
}
fn default_shadow_map_size() -> u32 {
    super::DEFAULT_SHADOW_MAP_SIZE
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MediumFile {
    sigma_a: [f32; 3],
    sigma_s: [f32; 3],
    #[serde(default)]
    phase: PhaseFile,
    bounds: Option<BoundsFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BoundsFile {
    min: [f32; 3],
    max: [f32; 3],
}

#[derive(Deserialize, Default)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
enum PhaseFile {
    #[default]
    Isotropic,
    HenyeyGreenstein(f32),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TimelineFile {
    #[serde(default = "default_fps")]
    fps: f32,
    #[serde(default = "default_frames")]
    frames: u32,
}
fn default_fps() -> f32 {
    Timeline::default().fps
}
fn default_frames() -> u32 {
    Timeline::default().frames
}
impl Default for TimelineFile {
    fn default() -> Self {
        Self { fps: default_fps(), frames: default_frames() }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RenderFile {
    #[serde(default = "default_march_step")]
    march_step: f32,
    #[serde(default = "default_max_samples")]
    max_samples: u32,
    #[serde(default = "default_exposure")]
    exposure: f32,
    /// Triangle budget of the whole scene (every object's mesh, instances included).
    #[serde(default = "default_max_triangles")]
    max_triangles: u64,
}
fn default_max_triangles() -> u64 {
    super::loaders::DEFAULT_MAX_TRIANGLES as u64
}
fn default_march_step() -> f32 {
    RenderSettings::default().march_step
}
fn default_max_samples() -> u32 {
    RenderSettings::default().max_samples
}
fn default_exposure() -> f32 {
    RenderSettings::default().exposure
}
impl Default for RenderFile {
    fn default() -> Self {
        Self {
            march_step: default_march_step(),
            max_samples: default_max_samples(),
            exposure: default_exposure(),
            max_triangles: default_max_triangles(),
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectFile {
    name: String,
    /// A path string or a builtin table; converted by hand for precise messages.
    mesh: toml::Value,
    #[serde(default = "default_albedo")]
    albedo: [f32; 3],
    #[serde(default)]
    transform: TransformFile,
    motion: Option<MotionFile>,
    #[serde(default = "default_true")]
    casts_shadows: bool,
}
fn default_albedo() -> [f32; 3] {
    super::DEFAULT_ALBEDO.to_array()
}
fn default_true() -> bool {
    true
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct TransformFile {
    translate: Option<[f32; 3]>,
    rotate_deg: Option<[f32; 3]>,
    /// A number or an array of 3 numbers; converted by hand for precise messages.
    scale: Option<toml::Value>,
}

#[derive(Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
enum MotionFile {
    Linear { velocity: [f32; 3], duration_s: f32 },
    Spin { axis: [f32; 3], deg_per_s: f32, pivot: [f32; 3] },
    Orbit { axis: [f32; 3], deg_per_s: f32, center: [f32; 3] },
    Keyframes(Vec<KeyframeFile>),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct KeyframeFile {
    time_s: f32,
    translate: [f32; 3],
    #[serde(default)]
    rotate_deg: [f32; 3],
}

/// Why each bound exists, in the messages (the constants' docs say more).
const WHY_FPS: &str = "scene::MIN_FPS..MAX_FPS: frame times k / fps must stay representable";
const WHY_TIME: &str = "scene::MAX_TIME_S: no timeline is longer";
const WHY_SPEED: &str = "scene::MAX_SPEED";
const WHY_DEG_PER_S: &str = "scene::MAX_DEG_PER_S: one turn per frame at the highest frame rate";
const WHY_ANGLE: &str = "scene::MAX_ANGLE_DEG: f32 resolves 0.06° there";
const WHY_SCALE: &str = "scene::MIN_SCALE..MAX_SCALE";
const WHY_EXPOSURE: &str = "scene::MIN_EXPOSURE..MAX_EXPOSURE: about ±20 stops";
const WHY_SIZE: &str = "object-space size, scene::MAX_COORDINATE";

/// Decodes a scene file's bytes; an invalid UTF-8 sequence is reported by line and byte.
fn decode_utf8<'b>(path: &Path, bytes: &'b [u8]) -> Result<&'b str> {
    std::str::from_utf8(bytes).map_err(|e| {
        let at = e.valid_up_to();
        let before = &bytes[..at];
        let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
        let column = at - before.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1) + 1;
        let len = e.error_len().unwrap_or(bytes.len() - at);
        let seq: Vec<String> = bytes[at..at + len].iter().map(|b| format!("0x{b:02X}")).collect();
        Error::input(
            path,
            Some(format!("line {line}, byte {column}")),
            format!(
                "not valid UTF-8: invalid byte sequence {} at byte offset {at} of the file (scene files are \
                 UTF-8 text)",
                seq.join(" ")
            ),
        )
    })
}

/// Reads, validates and loads a scene file and its meshes.
pub fn load_scene(path: &Path) -> Result<Scene> {
    let bytes = std::fs::read(path).map_err(|e| Error::input(path, None, format!("cannot read scene file: {e}")))?;
    parse_scene(decode_utf8(path, &bytes)?, path)
}

#[cfg(test)]
mod tests;
