//! `crepuscular export`: one frame's geometry in world space, one OBJ per object, plus a
//! `scene.json` with camera, light, medium and the object list (for other renderers, e.g. a
//! Mitsuba comparison).
//!
//! No paper: command-line plumbing.

use std::path::PathBuf;

use clap::Args;
use crepuscular::image::write_atomic;
use crepuscular::scene::loaders::write_obj;
use crepuscular::scene::{LightKind, Mesh, Phase};
use serde_json::json;

use crate::console::{shown, shown_path};
use crate::output::Staging;

/// The names `export` writes: `NN_object.obj` per object and `scene.json`.
pub fn owns(name: &str) -> bool {
    name == "scene.json"
        || name
            .strip_suffix(".obj")
            .and_then(|s| s.split_once('_'))
            .is_some_and(|(index, _)| index.len() >= 2 && index.bytes().all(|b| b.is_ascii_digit()))
}

#[derive(Args)]
pub struct ExportArgs {
    /// Built-in scene name or scene file.
    #[arg(long)]
    pub scene: String,
    /// Frame index whose object placements are exported.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub frame: u32,
    /// Output directory: new, empty, or an earlier export's (replaced as a whole once the new
    /// export is complete).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: ExportArgs) -> anyhow::Result<()> {
    let scene = crate::scene_arg::resolve(&args.scene)?;
    if args.frame >= scene.timeline.frames {
        anyhow::bail!("--frame {} is past the scene's last frame {}", args.frame, scene.timeline.frames - 1);
    }
    // Written into a fresh directory beside --out, renamed into place once complete.
    let staging = Staging::new(&args.out, owns)?;
    let dir = staging.path().to_path_buf();
    let mut objects = Vec::new();
    for (i, o) in scene.objects.iter().enumerate() {
        let m = scene.world_from_object(i, args.frame);
        let world = Mesh {
            positions: o.mesh.positions.iter().map(|p| m.transform_point3(*p)).collect(),
            triangles: o.mesh.triangles.clone(),
        };
        let file = object_file_name(i, &o.name);
        let mut bytes = Vec::new();
        write_obj(&world, &mut bytes)?;
        write_atomic(&dir.join(&file), &bytes)?;
        objects.push(json!({
            "name": o.name, "file": file, "albedo": o.albedo.to_array(),
            "casts_shadows": o.casts_shadows, "triangles": o.mesh.triangles.len(),
        }));
    }
    let light = &scene.lights[0].light;
    let light_json = match &light.kind {
        LightKind::Point => {
            json!({"kind": "point", "position": light.position.to_array(), "intensity": light.intensity.to_array()})
        }
        LightKind::Spot { target, cutoff_deg } => json!({
            "kind": "spot", "position": light.position.to_array(), "target": target.to_array(),
            "cutoff_deg": cutoff_deg, "intensity": light.intensity.to_array(),
        }),
        LightKind::Directional { direction } => json!({
            "kind": "directional", "direction": direction.to_array(), "irradiance": light.intensity.to_array(),
        }),
    };
    let bounds = scene.medium.bounds.map(|b| json!({"min": b.min.to_array(), "max": b.max.to_array()}));
    let phase = match scene.medium.phase {
        Phase::Isotropic => json!("isotropic"),
        Phase::HenyeyGreenstein(g) => json!({"henyey_greenstein": g}),
    };
    let doc = json!({
        "scene": scene.name, "frame": args.frame, "time_s": scene.time(args.frame),
        "camera": {"position": scene.camera.position.to_array(), "target": scene.camera.target.to_array(),
                   "up": [0.0, 1.0, 0.0], "fov_y_deg": scene.camera.fov_y_deg, "size": scene.camera.size},
        "light": light_json,
        "medium": {"sigma_a": scene.medium.sigma_a.to_array(), "sigma_s": scene.medium.sigma_s.to_array(), "phase": phase,
                   "bounds": bounds},
        "objects": objects,
    });
    write_atomic(&dir.join("scene.json"), serde_json::to_string_pretty(&doc)?.as_bytes())?;
    staging.commit()?;
    note!(
        "exported {} objects of {} frame {} to {}",
        scene.objects.len(),
        shown(&scene.name),
        args.frame,
        shown_path(&args.out)
    );
    Ok(())
}

/// Longest object name kept in an export's file name (characters; scene.json keeps the whole
/// name, and the index prefix keeps the files apart).
const MAX_FILE_NAME_CHARS: usize = 64;

/// The OBJ file of object `i` named `name`: `NN_name.obj`, the name's characters other than
/// `[A-Za-z0-9-]` as `_`, at most [`MAX_FILE_NAME_CHARS`] of them (a 5,000-character name is
/// a valid scene object name but no file system's file name).
fn object_file_name(i: usize, name: &str) -> String {
    let safe: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' })
        .take(MAX_FILE_NAME_CHARS)
        .collect();
    format!("{i:02}_{safe}.obj")
}

#[cfg(test)]
mod tests {
    use super::object_file_name;

    #[test]
    fn object_file_names_are_safe_and_bounded() {
        assert_eq!(object_file_name(3, "left pillar/2"), "03_left_pillar_2.obj");
        let long = object_file_name(12, &"é".repeat(5000));
        assert_eq!(long, format!("12_{}.obj", "_".repeat(64)));
    }
}
