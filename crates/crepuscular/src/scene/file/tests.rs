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

/// A fog box (for the directional light), four lights of every kind and an object.
const MANY: &str = r#"
[camera]
position = [0.0, 1.0, 5.0]
target = [0.0, 1.0, 0.0]
fov_y_deg = 50.0
size = [64, 36]

[medium]
sigma_a = [0.01, 0.01, 0.01]
sigma_s = [0.1, 0.1, 0.1]
bounds = { min = [-5.0, 0.0, -5.0], max = [5.0, 5.0, 5.0] }

[timeline]
fps = 10
frames = 20

[[light]]
kind = "spot"
position = [-2.0, 3.0, 0.0]
target = [-2.0, 0.0, 0.0]
cutoff_deg = 25.0
intensity = [8.0, 6.0, 4.0]
shadow_map_size = 512

[[light]]
kind = "point"
position = [1.0, 2.5, -1.0]
intensity = [1.0, 2.0, 3.0]
volumetric = false

[[light]]
kind = "directional"
direction = [0.0, -2.0, 2.0]
irradiance = [0.2, 0.3, 0.5]
shadow_map_size = 768

[[light]]
kind = "spot"
position = [2.0, 3.0, 0.0]
target = [2.0, 0.0, 0.0]
cutoff_deg = 20.0
intensity = [5.0, 5.0, 5.0]
volumetric = true
motion = { spin = { axis = [0.0, 0.0, 1.0], deg_per_s = 90.0, pivot = [2.0, 4.0, 0.0] } }

[[object]]
name = "ball"
mesh = { builtin = "sphere", radius = 0.5 }
"#;

/// 1-based line of the first line of `text` that starts with `start`, at or after line `from`.
fn line_of(text: &str, start: &str, from: usize) -> usize {
    from + text.lines().skip(from - 1).position(|l| l.starts_with(start)).unwrap()
}

fn close(a: Vec3, b: Vec3) -> bool {
    a.distance(b) < 1e-5
}

#[test]
fn several_lights_of_mixed_kinds_parse_in_file_order() {
    let s = parse_scene(MANY, Path::new("scenes/many.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.lights.len(), 4);
    let l = &s.lights[0].light;
    assert_eq!(l.kind, LightKind::Spot { target: Vec3::new(-2.0, 0.0, 0.0), cutoff_deg: 25.0 });
    assert_eq!((l.position, l.intensity), (Vec3::new(-2.0, 3.0, 0.0), Vec3::new(8.0, 6.0, 4.0)));
    assert_eq!((l.shadow_map_size, l.volumetric), (512, true));
    let l = &s.lights[1].light;
    assert_eq!(l.kind, LightKind::Point);
    assert_eq!((l.position, l.intensity), (Vec3::new(1.0, 2.5, -1.0), Vec3::new(1.0, 2.0, 3.0)));
    // The default shadow map; `volumetric = false` parses.
    assert_eq!((l.shadow_map_size, l.volumetric), (1024, false));
    let l = &s.lights[2].light;
    let d = Vec3::new(0.0, -1.0, 1.0).normalize();
    assert!(matches!(l.kind, LightKind::Directional { direction } if close(direction, d)), "{:?}", l.kind);
    assert_eq!((l.intensity, l.shadow_map_size, l.volumetric), (Vec3::new(0.2, 0.3, 0.5), 768, true));
    let l = &s.lights[3].light;
    assert_eq!(l.kind, LightKind::Spot { target: Vec3::new(2.0, 0.0, 0.0), cutoff_deg: 20.0 });
    assert!(l.volumetric);
    // Only the last one moves.
    assert_eq!(s.lights.iter().map(|l| l.motion.is_some()).collect::<Vec<_>>(), [false, false, false, true]);
    assert!(s.has_light_motion());
    // A single `[light]` table is one light, volumetric by default, or not when it says so.
    let one = parse_scene(GOOD, Path::new("t.toml")).unwrap();
    assert_eq!((one.lights.len(), one.lights[0].light.volumetric), (1, true));
    let dark = GOOD.replace("intensity = [10.0, 10.0, 10.0]", "intensity = [10.0, 10.0, 10.0]\nvolumetric = false");
    assert!(!parse_scene(&dark, Path::new("t.toml")).unwrap().lights[0].light.volumetric);
    let e = err(&GOOD.replace("intensity = [10.0, 10.0, 10.0]", "intensity = [10.0, 10.0, 10.0]\nvolumetric = 1"));
    assert!(e.contains("light.volumetric") && e.contains("line 14"), "{e}");
}

#[test]
fn a_light_motion_moves_the_light() {
    let s = parse_scene(MANY, Path::new("t.toml")).unwrap();
    // light[3] spins 90°/s about +Z through [2, 4, 0]; frame 10 is t = 1 s: a quarter turn
    // right-handed takes the position 1 m below the pivot to 1 m along +X of it, and the target
    // 4 m below it to 4 m along +X, the cone still pointing away from the pivot.
    let l = s.light_at(3, 10);
    assert!(close(l.position, Vec3::new(3.0, 4.0, 0.0)), "{}", l.position);
    let LightKind::Spot { target, cutoff_deg } = l.kind else { panic!("{:?}", l.kind) };
    assert!(close(target, Vec3::new(6.0, 4.0, 0.0)) && cutoff_deg == 20.0, "{target}");
    // Halfway (frame 5, 45°), and at rest at frame 0; the static lights stay.
    let h = std::f32::consts::FRAC_1_SQRT_2;
    assert!(close(s.light_at(3, 5).position, Vec3::new(2.0 + h, 4.0 - h, 0.0)));
    assert_eq!(s.light_at(3, 0), s.lights[3].light);
    assert_eq!(s.light_at(0, 10), s.lights[0].light);
    assert_eq!(s.lights_at(10)[3], l);

    // Every kind of motion, as objects spell them; the light rests where it is, as an object
    // whose translate is its position: an orbit circles the position about the centre, a
    // keyframe's translate is where the light is then.
    let with = |light: &str| {
        let text = MANY.replace("[[object]]", &format!("[[light]]\n{light}\n\n[[object]]"));
        let s = parse_scene(&text, Path::new("t.toml")).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(s.lights.len(), 5);
        s
    };
    let point = "kind = \"point\"\nposition = [3.0, 1.0, 0.0]\nintensity = [1.0, 1.0, 1.0]\n";
    let s = with(&format!(
        "{point}motion = {{ orbit = {{ axis = [0.0, 1.0, 0.0], deg_per_s = 90.0, center = [0.0, 1.0, 0.0] }} }}"
    ));
    assert!(close(s.light_at(4, 10).position, Vec3::new(0.0, 1.0, -3.0)), "{}", s.light_at(4, 10).position);
    let s = with(&format!("{point}motion = {{ linear = {{ velocity = [0.0, 0.0, -1.5], duration_s = 1.0 }} }}"));
    assert!(close(s.light_at(4, 5).position, Vec3::new(3.0, 1.0, -0.75)));
    // Out for 1 s and back: frame 15 (1.5 s) is halfway home.
    assert!(close(s.light_at(4, 15).position, Vec3::new(3.0, 1.0, -0.75)));
    let s = with(&format!(
        "{point}motion = {{ keyframes = [{{ time_s = 0.0, translate = [3.0, 1.0, 0.0] }}, \
         {{ time_s = 1.0, translate = [3.0, 1.0, 2.0] }}] }}"
    ));
    assert!(close(s.light_at(4, 5).position, Vec3::new(3.0, 1.0, 1.0)));
    assert!(close(s.light_at(4, 19).position, Vec3::new(3.0, 1.0, 2.0)));
    // A keyframe's rotation turns a spot's target about the light: 90° about +Z points the cone
    // (down at rest) along +X.
    let s = with(
        "kind = \"spot\"\nposition = [0.0, 3.0, 0.0]\ntarget = [0.0, 1.0, 0.0]\ncutoff_deg = 30.0\n\
         intensity = [1.0, 1.0, 1.0]\nmotion = { keyframes = [\n  { time_s = 0.0, translate = [0.0, 3.0, 0.0] },\n  \
         { time_s = 1.0, translate = [1.0, 3.0, 0.0], rotate_deg = [0.0, 0.0, 90.0] },\n] }",
    );
    let l = s.light_at(4, 10);
    assert!(close(l.position, Vec3::new(1.0, 3.0, 0.0)), "{}", l.position);
    assert!(close(l.spot_axis().unwrap(), Vec3::X), "{:?}", l.spot_axis());
    // A directional light's direction turns as a vector: 90° about +X takes [0, -1, 1]/√2 to
    // [0, -1, -1]/√2.
    let s = with(
        "kind = \"directional\"\ndirection = [0.0, -1.0, 1.0]\nirradiance = [1.0, 1.0, 1.0]\n\
         motion = { spin = { axis = [1.0, 0.0, 0.0], deg_per_s = 90.0, pivot = [0.0, 2.0, 0.0] } }",
    );
    let d = s.light_at(4, 10).direction().unwrap();
    assert!(close(d, Vec3::new(0.0, -1.0, -1.0).normalize()), "{d}");
    // A single `[light]` moves too.
    let one = GOOD.replace(
        "intensity = [10.0, 10.0, 10.0]",
        "intensity = [10.0, 10.0, 10.0]\nmotion = { linear = { velocity = [1.0, 0.0, 0.0], duration_s = 2.0 } }",
    );
    let s = parse_scene(&one, Path::new("t.toml")).unwrap();
    assert!(close(s.light_at(0, 30).position, Vec3::new(-1.0, 3.0, 0.0)), "{}", s.light_at(0, 30).position);
}

#[test]
fn light_motions_are_checked_like_object_motions() {
    let spin = "motion = { spin = { axis = [0.0, 0.0, 1.0], deg_per_s = 90.0, pivot = [2.0, 4.0, 0.0] } }";
    let at = line_of(MANY, "motion = { spin", 1);
    let e = err(&MANY.replace(spin, &spin.replace("[0.0, 0.0, 1.0]", "[0.0, 0.0, 0.0]")));
    assert!(e.contains("light[3].motion.spin.axis") && e.contains(&format!("line {at}")), "{e}");
    let e = err(&MANY.replace(spin, &spin.replace("deg_per_s = 90.0", "deg_per_s = 1e9")));
    assert!(e.contains("light[3].motion.spin.deg_per_s") && e.contains("MAX_DEG_PER_S"), "{e}");
    let e = err(&MANY.replace(spin, &spin.replace("pivot = [2.0, 4.0, 0.0]", "pivot = [2.0, nan, 0.0]")));
    assert!(e.contains("light[3].motion.spin.pivot[1]") && e.contains("finite"), "{e}");
    let e = err(&MANY.replace(spin, "motion = { keyframes = [] }"));
    assert!(e.contains("light[3].motion.keyframes") && e.contains("at least one keyframe"), "{e}");
    let e = err(&MANY.replace(spin, "motion = { wobble = { hz = 2.0 } }"));
    assert!(e.contains("light[3].motion") && e.contains("wobble") && e.contains(&format!("line {at}")), "{e}");
    // The reach: 1e6 m/s for the timeline's 1.9 s takes the light past 1e6 m.
    let e = err(&MANY.replace(spin, "motion = { linear = { velocity = [1e6, 0.0, 0.0], duration_s = 100.0 } }"));
    assert!(e.contains("light[3].motion.linear") && e.contains("the light reaches |x|"), "{e}");
    assert!(e.contains("position + velocity × 1.9 s"), "{e}");
    let e = err(&MANY.replace(spin, &spin.replace("pivot = [2.0, 4.0, 0.0]", "pivot = [2.0, 4.0, 999999.0]")));
    assert!(e.contains("light[3].motion.spin") && e.contains("spinning about its pivot"), "{e}");
    // The single light's fields go by `light.`.
    let e = err(&GOOD.replace(
        "intensity = [10.0, 10.0, 10.0]",
        "intensity = [10.0, 10.0, 10.0]\nmotion = { orbit = { axis = [0.0, 1.0, 0.0], deg_per_s = nan, center = [0.0, 0.0, 0.0] } }",
    ));
    assert!(e.contains("field `light.motion.orbit.deg_per_s`") && e.contains("line 14"), "{e}");
}

#[test]
fn a_bad_field_in_the_third_light_names_it_and_its_line() {
    // The third light (light[2], the directional one) starts at the third `[[light]]`.
    let third = line_of(MANY, "kind = \"directional\"", 1);
    let irradiance = line_of(MANY, "irradiance", third);
    assert_eq!((third, irradiance), (32, 34));
    let e = err(&MANY.replace("irradiance = [0.2, 0.3, 0.5]", "irradiance = [0.2, -0.3, 0.5]"));
    assert!(e.contains("scenes/test.toml") && e.contains("line 34"), "{e}");
    assert!(e.contains("field `light[2].irradiance[1]`") && e.contains("W/m²"), "{e}");
    // An unknown field (refused by the deserialiser) and a misplaced one.
    let e =
        err(&MANY.replace("irradiance = [0.2, 0.3, 0.5]", "irradiance = [0.2, 0.3, 0.5]\ncolour = [1.0, 1.0, 1.0]"));
    assert!(e.contains("line 35") && e.contains("light[2].colour") && e.contains("unknown field"), "{e}");
    let e = err(&MANY.replace("irradiance = [0.2, 0.3, 0.5]", "irradiance = [0.2, 0.3, 0.5]\ncutoff_deg = 20.0"));
    assert!(e.contains("line 35") && e.contains("field `light[2].cutoff_deg`"), "{e}");
    assert!(e.contains("not for a directional light"), "{e}");
    // Each light is checked by its own name: the first and the fourth.
    let e = err(&MANY.replace("cutoff_deg = 25.0", "cutoff_deg = 85.0"));
    assert!(e.contains("field `light[0].cutoff_deg`") && e.contains("[1, 80]") && e.contains("line 21"), "{e}");
    let e = err(&MANY.replace("target = [2.0, 0.0, 0.0]", "target = [2.0, 3.0, 0.0]"));
    assert!(e.contains("field `light[3].target`") && e.contains("must differ from light[3].position"), "{e}");
    let e = err(&MANY.replace("kind = \"point\"", "kind = \"area\""));
    assert!(e.contains("field `light[1].kind`") && e.contains("\"area\""), "{e}");
    let e = err(&MANY.replace("intensity = [1.0, 2.0, 3.0]\n", ""));
    assert!(e.contains("light[1]") && e.contains("missing field `intensity`"), "{e}");
    // A directional light needs the fog box, whichever light it is (its kind one line up, with
    // the bounds' line gone).
    let e = err(&MANY.replace("bounds = { min = [-5.0, 0.0, -5.0], max = [5.0, 5.0, 5.0] }\n", ""));
    assert!(e.contains("field `light[2].kind`") && e.contains("bounded medium") && e.contains("line 31"), "{e}");
}

#[test]
fn light_and_light_arrays_do_not_mix() {
    let both = GOOD.replace(
        "[medium]",
        "[[light]]\nkind = \"point\"\nposition = [1.0, 1.0, 1.0]\nintensity = [1.0, 1.0, 1.0]\n\n[medium]",
    );
    let e = err(&both);
    assert!(
        e.contains("scenes/test.toml") && e.contains("`[light]` (line 8)") && e.contains("`[[light]]` (line 15)"),
        "{e}"
    );
    assert!(e.contains("not both"), "{e}");
    // The other way round, with spaces and a comment in the headers.
    let e = err(&MANY
        .replacen("[[light]]", "[ light ]  # the first", 1)
        .replace("[[light]]\nkind = \"point\"", "[[ light ]]\nkind = \"point\""));
    assert!(e.contains("`[light]` (line 17)") && e.contains("`[[light]]` (line 25)"), "{e}");
    // `[light.motion]` is a sub-table of the last `[[light]]`, not a `[light]` table.
    let sub = MANY.replace(
        "motion = { spin = { axis = [0.0, 0.0, 1.0], deg_per_s = 90.0, pivot = [2.0, 4.0, 0.0] } }",
        "[light.motion.spin]\naxis = [0.0, 0.0, 1.0]\ndeg_per_s = 90.0\npivot = [2.0, 4.0, 0.0]",
    );
    let s = parse_scene(&sub, Path::new("t.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert!(matches!(s.lights[3].motion, Some(Motion::Spin { deg_per_s, .. }) if deg_per_s == 90.0));
}

#[test]
fn a_scene_needs_a_light() {
    let head = "[light]\nkind = \"spot\"\nposition = [-2.0, 3.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\ncutoff_deg = 30.0\nintensity = [10.0, 10.0, 10.0]\n";
    assert!(GOOD.contains(head));
    let none = GOOD.replace(head, "");
    let e = err(&none);
    assert!(e.contains("scenes/test.toml") && e.contains("field `light`") && e.contains("at least one light"), "{e}");
    // An empty array of lights.
    let e = err(&format!("light = []\n{none}"));
    assert!(e.contains("line 1") && e.contains("field `light`") && e.contains("at least one light"), "{e}");
    // Neither a table nor an array of them.
    let e = err(&format!("light = \"spot\"\n{none}"));
    assert!(e.contains("line 1") && e.contains("`[light]` table or an array of `[[light]]` tables"), "{e}");
}
