use glam::Vec3;

use super::*;
use crate::scene::{FogBox, LightKind, Motion};

const GOOD: &str = concat!(
    include_str!("../../../tests/data/scene-head.toml"),
    r#"
[[object]]
name = "ball"
mesh = { builtin = "sphere", radius = 0.5 }
motion = { spin = { axis = [0.0, 2.0, 0.0], deg_per_s = 10.0, pivot = [0.0, 0.0, 0.0] } }
"#
);

fn err(text: &str) -> String {
    match parse_scene(text, Path::new("scenes/test.toml")) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_good_scene_parses_with_defaults() {
    let s = parse_scene(GOOD, Path::new("scenes/test.toml")).unwrap();
    assert_eq!(s.name, "test");
    assert_eq!(s.timeline.frames, 90);
    assert_eq!(s.lights[0].light.shadow_map_size, 1024);
    assert_eq!(s.objects[0].mesh.triangles.len(), 2 * 48 * 23);
    // Axes are normalised on load.
    assert!(matches!(s.objects[0].motion, Some(Motion::Spin { axis, .. }) if (axis.length() - 1.0).abs() < 1e-6));
}

#[test]
fn bad_values_name_the_file_and_the_field() {
    let e = err(&GOOD.replace("sigma_s = [0.1, 0.1, 0.1]", "sigma_s = [0.1, -0.1, 0.1]"));
    assert!(e.contains("scenes/test.toml") && e.contains("medium.sigma_s[1]") && e.contains("[0, 1e4]"), "{e}");
    let e = err(&GOOD.replace("fov_y_deg = 50.0", "fov_y_deg = nan"));
    assert!(e.contains("camera.fov_y_deg") && e.contains("finite"), "{e}");
    let e = err(&GOOD.replace("cutoff_deg = 30.0", "cutoff_deg = 89.0"));
    assert!(e.contains("light.cutoff_deg"), "{e}");
    let e = err(&GOOD.replace("radius = 0.5 }", "radius = 0.5, rings = 1 }"));
    assert!(e.contains("object[0].mesh"), "{e}");
    let e = err(&GOOD.replace("radius = 0.5 }", "radius = 0.5, sides = 4 }"));
    assert!(e.contains("object[0].mesh.sides") && e.contains("not a parameter"), "{e}");
    let e = err(&GOOD.replace("axis = [0.0, 2.0, 0.0]", "axis = [0.0, 0.0, 0.0]"));
    assert!(e.contains("object[0].motion.spin.axis"), "{e}");
    let e = err(&GOOD.replace("kind = \"spot\"", "kind = \"area\""));
    assert!(e.contains("light.kind") && e.contains("area"), "{e}");
}

#[test]
fn fog_box_bounds_parse_and_are_checked() {
    let with = |b: &str| GOOD.replace("sigma_s = [0.1, 0.1, 0.1]", &format!("sigma_s = [0.1, 0.1, 0.1]\nbounds = {b}"));
    let s = parse_scene(&with("{ min = [-1.0, 0.0, -2.0], max = [1.0, 3.0, 2.0] }"), Path::new("t.toml")).unwrap();
    assert_eq!(s.medium.bounds, Some(FogBox { min: Vec3::new(-1.0, 0.0, -2.0), max: Vec3::new(1.0, 3.0, 2.0) }));
    assert_eq!(parse_scene(GOOD, Path::new("t.toml")).unwrap().medium.bounds, None);
    let e = err(&with("{ min = [-1.0, 0.0, -2.0], max = [1.0, 0.0, 2.0] }"));
    assert!(e.contains("medium.bounds.max[1]") && e.contains("greater than") && e.contains("line 18"), "{e}");
    let e = err(&with("{ min = [-1.0, 0.0, -2e7], max = [1.0, 3.0, 2.0] }"));
    assert!(e.contains("medium.bounds.min[2]") && e.contains("[-1e6, 1e6]"), "{e}");
    let e = err(&with("{ min = [-1.0, nan, -2.0], max = [1.0, 3.0, 2.0] }"));
    assert!(e.contains("medium.bounds.min[1]") && e.contains("finite"), "{e}");
    let e = err(&with("{ min = [-1.0, 0.0, -2.0] }"));
    assert!(e.contains("max"), "{e}");
    let e = err(&with("{ min = [-1.0, 0.0, -2.0], max = [1.0, 3.0, 2.0], centre = [0.0, 0.0, 0.0] }"));
    assert!(e.contains("centre"), "{e}");
}

#[test]
fn directional_lights_parse_and_need_a_fog_box() {
    let sun = GOOD.replace(
        "kind = \"spot\"\nposition = [-2.0, 3.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\ncutoff_deg = 30.0\nintensity = [10.0, 10.0, 10.0]",
        "kind = \"directional\"\ndirection = [2.0, -1.0, 0.0]\nirradiance = [3.0, 2.0, 1.0]",
    );
    assert_ne!(sun, GOOD);
    let boxed = sun.replace(
        "sigma_s = [0.1, 0.1, 0.1]",
        "sigma_s = [0.1, 0.1, 0.1]\nbounds = { min = [-1.0, 0.0, -2.0], max = [1.0, 3.0, 2.0] }",
    );
    let s = parse_scene(&boxed, Path::new("t.toml")).unwrap();
    let d = Vec3::new(2.0, -1.0, 0.0).normalize();
    assert!(matches!(s.lights[0].light.kind, LightKind::Directional { direction } if (direction - d).length() < 1e-6));
    assert_eq!(s.lights[0].light.intensity, Vec3::new(3.0, 2.0, 1.0));
    let e = err(&sun);
    assert!(e.contains("light.kind") && e.contains("bounded medium"), "{e}");
    let e =
        err(&boxed.replace("irradiance = [3.0, 2.0, 1.0]", "irradiance = [3.0, 2.0, 1.0]\nposition = [0.0, 1.0, 0.0]"));
    assert!(e.contains("light.position") && e.contains("not for a directional light"), "{e}");
    let e = err(&boxed.replace("irradiance = [3.0, 2.0, 1.0]", "intensity = [3.0, 2.0, 1.0]"));
    assert!(e.contains("light.intensity") && e.contains("not for a directional light"), "{e}");
    let e = err(&boxed.replace("direction = [2.0, -1.0, 0.0]", "direction = [0.0, 0.0, 0.0]"));
    assert!(e.contains("light.direction") && e.contains("non-zero"), "{e}");
    let e = err(&boxed.replace("irradiance = [3.0, 2.0, 1.0]", "irradiance = [3.0, -2.0, 1.0]"));
    assert!(e.contains("light.irradiance[1]") && e.contains("W/m²"), "{e}");
    let e = err(&boxed.replace("direction = [2.0, -1.0, 0.0]\n", ""));
    assert!(e.contains("missing field `direction`"), "{e}");
    let e =
        err(&GOOD
            .replace("intensity = [10.0, 10.0, 10.0]", "intensity = [10.0, 10.0, 10.0]\ndirection = [0.0, -1.0, 0.0]"));
    assert!(e.contains("light.direction") && e.contains("directional lights only"), "{e}");
}

#[test]
fn an_unknown_light_kind_is_named_before_missing_fields() {
    // Issue 24: without a position, `kind = "sun"` said "missing field `position` (a sun
    // light needs one)", as if "sun" were a kind. The kind is checked first now.
    let head = "kind = \"spot\"\nposition = [-2.0, 3.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\ncutoff_deg = 30.0\n";
    for rest in ["", "direction = [0.0, -1.0, 0.0]\n", "position = [0.0, 1.0, 0.0]\n"] {
        let e = err(&GOOD.replace(head, &format!("kind = \"sun\"\n{rest}")));
        assert!(e.contains("light.kind") && e.contains("\"sun\""), "{e}");
        assert!(e.contains("\"spot\", \"point\" or \"directional\""), "{e}");
        assert!(!e.contains("missing field"), "{e}");
    }
}

#[test]
fn a_leading_byte_order_mark_is_skipped() {
    // Issue 24: a scene file saved with a UTF-8 byte order mark (as some Windows editors do).
    let plain = parse_scene(GOOD, Path::new("scenes/test.toml")).unwrap();
    let marked = format!("\u{feff}{GOOD}");
    let s = parse_scene(&marked, Path::new("scenes/test.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((s.name.as_str(), s.objects.len(), s.camera.size), (plain.name.as_str(), 1, plain.camera.size));
    // Read from a file, too; and errors still give the file's own line numbers: the unknown
    // key is on line 6, as without the mark.
    let dir = crate::scene::loaders::test_util::temp_dir("bom-scene");
    let path = dir.join("bom.toml");
    std::fs::write(&path, &marked).unwrap();
    assert_eq!(load_scene(&path).unwrap_or_else(|e| panic!("{e}")).objects.len(), 1);
    let e = err(&marked.replace("fov_y_deg = 50.0", "fov_y_deg = 50.0\nfov_x_deg = 20.0"));
    assert!(e.contains("line 6") && e.contains("fov_x_deg"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unknown_fields_and_syntax_errors_give_the_line() {
    // GOOD starts with a newline: `fov_y_deg` is on line 5, the unknown key on line 6.
    let e = err(&GOOD.replace("fov_y_deg = 50.0", "fov_y_deg = 50.0\nfov_x_deg = 20.0"));
    assert!(e.contains("scenes/test.toml") && e.contains("line 6") && e.contains("fov_x_deg"), "{e}");
    let e = err(&GOOD.replace("size = [64, 36]", "size = [64, 36"));
    assert!(e.contains("line "), "{e}");
}

#[test]
fn an_empty_mesh_path_says_so() {
    let e = err(&GOOD.replace("{ builtin = \"sphere\", radius = 0.5 }", "\"\""));
    // Was "scenes/: unsupported mesh file extension".
    assert!(e.contains("object[0].mesh") && e.contains("the mesh path is empty"), "{e}");
}

#[test]
fn the_triangle_budget_is_scene_wide_and_set_in_render() {
    // The sphere has 2 x 48 x 23 = 2208 triangles.
    let e = err(&GOOD.replace("[[object]]", "[render]\nmax_triangles = 2207\n\n[[object]]"));
    assert!(e.contains("object[0].mesh") && e.contains("2208 triangles") && e.contains("budget of 2207"), "{e}");
    assert!(e.contains("max_triangles"), "{e}");
    let fits = GOOD.replace("[[object]]", "[render]\nmax_triangles = 2208\n\n[[object]]");
    parse_scene(&fits, Path::new("scenes/test.toml")).unwrap();
    // A second object with the same sphere: 4416 in the scene, over 4415.
    let second = "\n[[object]]\nname = \"ball2\"\nmesh = { builtin = \"sphere\", radius = 0.5 }\n";
    let two = format!("{}{second}", GOOD.replace("[[object]]", "[render]\nmax_triangles = 4415\n\n[[object]]"));
    let e = err(&two);
    assert!(e.contains("object[1].mesh") && e.contains("with the 2208 of the objects before it"), "{e}");
    // A builtin is counted before it is built: 4096 x 4096 x 2 = 33.5M triangles.
    let big = GOOD.replace("radius = 0.5 }", "radius = 0.5, segments = 4096, rings = 4096 }");
    let e = err(&big);
    assert!(e.contains(&format!("budget of {}", crate::scene::loaders::DEFAULT_MAX_TRIANGLES)), "{e}");
    let e = err(&GOOD.replace("[[object]]", "[render]\nmax_triangles = 0\n\n[[object]]"));
    assert!(e.contains("render.max_triangles") && e.contains("1..=268435456"), "{e}");
}

#[test]
fn a_missing_mesh_file_names_it() {
    let e = err(&GOOD.replace("{ builtin = \"sphere\", radius = 0.5 }", "\"meshes/nope.obj\""));
    assert!(e.contains("nope.obj"), "{e}");
}
