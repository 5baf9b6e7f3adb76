//! Scene-file robustness (issue 9): every malformed or unrepresentable value is rejected with
//! the file, the line, the field, the value and the accepted range; none reaches the renderer.
//! No GPU needed.

use std::path::Path;

use crepuscular::scene::builtin::{resolve_scene, BUILTIN_SCENES};
use crepuscular::scene::file::{load_scene, parse_scene};
use crepuscular::scene::{Motion, Scene, MAX_COORDINATE};

/// A valid scene. It starts with a newline, so the first key is on line 2; the lines that the
/// tests below point at are noted on the right.
const GOOD: &str = concat!(
    include_str!("data/scene-head.toml"),
    r#"
[timeline]
fps = 30
frames = 90

[render]
exposure = 1.0

[[object]]
name = "ball"
mesh = { builtin = "sphere", radius = 0.5 }
transform = { translate = [0.0, 1.0, 0.0], scale = 2 }

[[object]]
name = "dragon"
mesh = { builtin = "box", size = [1.0, 2.0, 3.0] }
motion = { linear = { velocity = [1.0, 0.0, 0.0], duration_s = 2.0 } }
"#
);
// Lines of GOOD: 3 camera.position, 4 camera.target, 10 light.position, 13 light.intensity,
// 16 sigma_a, 17 sigma_s, 20 fps, 21 frames, 24 exposure, 28 ball's mesh, 29 ball's transform,
// 33 dragon's mesh, 34 dragon's motion.

fn parse(text: &str) -> Result<Scene, String> {
    parse_scene(text, Path::new("scenes/test.toml")).map_err(|e| e.to_string())
}

/// The error for `GOOD` with `from` replaced by `to` (which must occur exactly once).
fn err(from: &str, to: &str) -> String {
    assert_eq!(GOOD.matches(from).count(), 1, "`{from}` must occur once in GOOD");
    match parse(&GOOD.replacen(from, to, 1)) {
        Ok(_) => panic!("`{to}` was accepted"),
        Err(e) => e,
    }
}

/// Asserts that `e` contains every one of `parts`.
#[track_caller]
fn has(e: &str, parts: &[&str]) {
    for p in parts {
        assert!(e.contains(p), "missing {p:?} in: {e}");
    }
}

#[test]
fn the_good_scene_parses() {
    let s = parse(GOOD).unwrap();
    assert_eq!(s.objects.len(), 2);
    assert_eq!(s.objects[0].transform.scale, glam::Vec3::splat(2.0));
}

// ---------------------------------------------------------------------------------------------
// 1. Meshes and scales: no "data did not match any variant of untagged enum".

#[test]
fn a_typo_in_a_builtin_mesh_names_the_field_and_the_expected_ones() {
    let e = err("radius = 0.5 }", "radus = 0.5 }");
    has(
        &e,
        &[
            "scenes/test.toml",
            "line 28",
            "field `object[0].mesh.radus` of object \"ball\"",
            "unknown field `radus` in builtin mesh \"sphere\"",
            "expected one of: builtin, radius, segments, rings",
        ],
    );
    assert!(!e.contains("untagged"), "{e}");
}

#[test]
fn a_mesh_that_is_neither_a_path_nor_a_table_says_what_it_got() {
    let e = err("mesh = { builtin = \"sphere\", radius = 0.5 }", "mesh = 42");
    has(
        &e,
        &[
            "line 28",
            "field `object[0].mesh` of object \"ball\"",
            "must be a mesh file path string or a builtin table like { builtin = \"sphere\", radius = 1.0 }",
            "got an integer (42)",
        ],
    );
    let e = err("mesh = { builtin = \"box\", size = [1.0, 2.0, 3.0] }", "mesh = [1, 2]");
    has(&e, &["line 33", "field `object[1].mesh` of object \"dragon\"", "got an array of 2 elements"]);
}

#[test]
fn a_builtin_mesh_table_needs_a_shape_name() {
    let e = err("{ builtin = \"sphere\", radius = 0.5 }", "{ radius = 0.5 }");
    has(&e, &["line 28", "field `object[0].mesh`", "needs `builtin = <shape>`", "\"torus-knot\""]);
    let e = err("builtin = \"sphere\"", "builtin = 3");
    has(&e, &["line 28", "field `object[0].mesh.builtin`", "must be a shape name", "got an integer (3)"]);
}

#[test]
fn builtin_mesh_parameters_are_type_and_range_checked_in_place() {
    let e = err("radius = 0.5 }", "radius = \"big\" }");
    has(&e, &["line 28", "field `object[0].mesh.radius`", "must be a number (m), got a string (\"big\")"]);
    let e = err("radius = 0.5 }", "radius = 0.5, segments = 2.5 }");
    has(&e, &["field `object[0].mesh.segments`", "must be an integer, got a float (2.5)"]);
    let e = err("radius = 0.5 }", "radius = 0.5, segments = -3 }");
    has(&e, &["field `object[0].mesh.segments`", "non-negative integer", "got -3"]);
    let e = err("radius = 0.5 }", "radius = 1e30 }");
    has(&e, &["field `object[0].mesh.radius`", "must be in (0, 1e6] m", "got 1e30"]);
    let e = err("size = [1.0, 2.0, 3.0]", "size = [1.0, 2.0]");
    has(&e, &["line 33", "field `object[1].mesh.size`", "must be an array of 3 numbers (m), got an array of 2"]);
    let e = err("size = [1.0, 2.0, 3.0]", "size = [1.0, 0.0, 3.0]");
    has(&e, &["field `object[1].mesh.size[1]`", "must be in (0, 1e6] m", "got 0"]);
}

#[test]
fn a_scale_that_is_not_a_number_or_three_says_what_it_got() {
    let e = err("scale = 2 }", "scale = \"big\" }");
    has(
        &e,
        &[
            "line 29",
            "field `object[0].transform.scale` of object \"ball\"",
            "must be a number (uniform scale) or an array of 3 numbers (per axis), got a string (\"big\")",
        ],
    );
    let e = err("scale = 2 }", "scale = [1.0, 2.0] }");
    has(&e, &["field `object[0].transform.scale`", "got an array of 2 elements"]);
    let e = err("scale = 2 }", "scale = [1.0, true, 2.0] }");
    has(&e, &["line 29", "field `object[0].transform.scale[1]`", "must be a number, got a boolean (true)"]);
    // Both forms still work, integers included.
    let s = parse(&GOOD.replacen("scale = 2 }", "scale = [1, 2.5, 3] }", 1)).unwrap();
    assert_eq!(s.objects[0].transform.scale, glam::Vec3::new(1.0, 2.5, 3.0));
}

#[test]
fn serde_errors_name_the_field_and_the_object_too() {
    // Unknown keys and wrong types found by deserialisation get the field path from the span.
    let e = err("translate = [0.0, 1.0, 0.0]", "translat = [0.0, 1.0, 0.0]");
    has(&e, &["line 29", "field `object[0].transform.translat` of object \"ball\"", "unknown field `translat`"]);
    let e = err("duration_s = 2.0", "duration_s = \"long\"");
    has(&e, &["line 34", "field `object[1].motion.linear.duration_s` of object \"dragon\"", "invalid type"]);
    let e = err("frames = 90", "frames = -3");
    has(&e, &["line 21", "field `timeline.frames`", "-3"]);
}

// ---------------------------------------------------------------------------------------------
// 2. Representable ranges, each message with the field, the value, the range and the line.

#[test]
fn a_camera_at_1e30_is_out_of_range_not_vertical() {
    let e = err("position = [0.0, 1.0, 5.0]", "position = [0.0, 1.0, 1e30]");
    has(&e, &["line 3", "field `camera.position[2]`", "must be in [-1e6, 1e6] m", "MAX_COORDINATE", "got 1e30"]);
    assert!(!e.contains("vertical"), "{e}");
    let e = err("target = [0.0, 1.0, 0.0]", "target = [-2e6, 1.0, 0.0]");
    has(&e, &["line 4", "field `camera.target[0]`", "[-1e6, 1e6] m", "got -2e6"]);
}

#[test]
fn the_coordinate_bound_is_inclusive() {
    // A camera exactly at the bound is accepted (the renderer must cope with it).
    let s = parse(&GOOD.replacen("position = [0.0, 1.0, 5.0]", &format!("position = [0.0, 1.0, {MAX_COORDINATE}]"), 1))
        .unwrap();
    assert_eq!(s.camera.position.z, 1e6);
}

#[test]
fn light_positions_and_targets_are_bounded() {
    let e = err("position = [-2.0, 3.0, 0.0]", "position = [-2.0, 3e7, 0.0]");
    has(&e, &["line 10", "field `light.position[1]`", "[-1e6, 1e6] m", "got 3e7"]);
    let e = err("target = [0.0, 0.0, 0.0]", "target = [0.0, 0.0, 1e20]");
    has(&e, &["field `light.target[2]`", "got 1e20"]);
}

#[test]
fn sigma_is_bounded_so_products_cannot_overflow() {
    // sigma_s = 3e38 used to write NaN into the PFM.
    let e = err("sigma_s = [0.1, 0.1, 0.1]", "sigma_s = [3e38, 0.1, 0.1]");
    has(&e, &["line 17", "field `medium.sigma_s[0]`", "must be in [0, 1e4] 1/m", "MAX_SIGMA", "got 3e38"]);
    let e = err("sigma_a = [0.01, 0.01, 0.01]", "sigma_a = [0.01, 0.01, 2e4]");
    has(&e, &["line 16", "field `medium.sigma_a[2]`", "[0, 1e4] 1/m", "got 2e4"]);
    let e = err("sigma_a = [0.01, 0.01, 0.01]", "sigma_a = [0.01, -1e-3, 0.01]");
    has(&e, &["field `medium.sigma_a[1]`", "[0, 1e4] 1/m", "got -1e-3"]);
    // Overflowing the f32 range in the file itself is caught as non-finite.
    let e = err("sigma_a = [0.01, 0.01, 0.01]", "sigma_a = [0.01, 1e39, 0.01]");
    has(&e, &["field `medium.sigma_a[1]`", "finite"]);
}

#[test]
fn intensity_is_bounded() {
    let e = err("intensity = [10.0, 10.0, 10.0]", "intensity = [10.0, 1e9, 10.0]");
    has(&e, &["line 13", "field `light.intensity[1]`", "must be in [0, 1e8] W/sr", "MAX_INTENSITY", "got 1e9"]);
}

#[test]
fn fps_and_frames_are_bounded() {
    // fps = 1e-40 made frame times infinite and every moving object vanished.
    let e = err("fps = 30", "fps = 1e-40");
    has(&e, &["line 20", "field `timeline.fps`", "must be in [1e-3, 1e4] frames/s", "got 1e-40"]);
    let e = err("fps = 30", "fps = 1e5");
    has(&e, &["field `timeline.fps`", "[1e-3, 1e4]", "got 1e5"]);
    let e = err("frames = 90", "frames = 0");
    has(&e, &["line 21", "field `timeline.frames`", "must be in 1..=1000000, got 0"]);
}

#[test]
fn exposure_is_bounded() {
    let e = err("exposure = 1.0", "exposure = 1e30");
    has(&e, &["line 24", "field `render.exposure`", "must be in [1e-6, 1e6]", "got 1e30"]);
}

#[test]
fn transforms_are_bounded() {
    let e = err("scale = 2 }", "scale = 1e-30 }");
    has(&e, &["line 29", "field `object[0].transform.scale`", "must be in [1e-6, 1e6]", "got 1e-30"]);
    let e = err("scale = 2 }", "scale = [1.0, 0.0, 1.0] }");
    has(&e, &["field `object[0].transform.scale[1]`", "[1e-6, 1e6]", "got 0"]);
    let e = err("scale = 2 }", "scale = 2, rotate_deg = [0.0, 1e30, 0.0] }");
    has(&e, &["field `object[0].transform.rotate_deg[1]`", "must be in [-1e6, 1e6]°", "got 1e30"]);
    let e = err("translate = [0.0, 1.0, 0.0]", "translate = [0.0, 1e20, 0.0]");
    has(&e, &["line 29", "field `object[0].transform.translate[1]`", "[-1e6, 1e6] m", "got 1e20"]);
}

#[test]
fn motion_parameters_are_bounded() {
    let m = "motion = { linear = { velocity = [1.0, 0.0, 0.0], duration_s = 2.0 } }";
    let e = err("velocity = [1.0, 0.0, 0.0]", "velocity = [1e11, 0.0, 0.0]");
    has(&e, &["line 34", "field `object[1].motion.linear.velocity[0]`", "must be in [-2e10, 2e10] m/s", "got 1e11"]);
    let e = err("duration_s = 2.0", "duration_s = 1e10");
    has(&e, &["field `object[1].motion.linear.duration_s`", "must be in (0, 1e9] s", "got 1e10"]);
    let e = err("duration_s = 2.0", "duration_s = 0.0");
    has(&e, &["field `object[1].motion.linear.duration_s`", "(0, 1e9] s", "got 0"]);
    let e = err(m, "motion = { spin = { axis = [0.0, 1.0, 0.0], deg_per_s = 1e7, pivot = [0.0, 0.0, 0.0] } }");
    has(&e, &["line 34", "field `object[1].motion.spin.deg_per_s`", "must be in [-3.6e6, 3.6e6]°/s", "got 1e7"]);
    let e = err(m, "motion = { orbit = { axis = [0.0, 1.0, 0.0], deg_per_s = -1e38, center = [0.0, 0.0, 0.0] } }");
    has(&e, &["field `object[1].motion.orbit.deg_per_s`", "[-3.6e6, 3.6e6]°/s", "got -1e38"]);
    let e = err(m, "motion = { orbit = { axis = [0.0, 1.0, 0.0], deg_per_s = 10.0, center = [0.0, 5e6, 0.0] } }");
    has(&e, &["field `object[1].motion.orbit.center[1]`", "[-1e6, 1e6] m", "got 5e6"]);
    let e = err(m, "motion = { keyframes = [{ time_s = 0.0, translate = [0.0, 0.0, 0.0] }, { time_s = 1e12, translate = [1.0, 0.0, 0.0] }] }");
    has(&e, &["line 34", "field `object[1].motion.keyframes[1].time_s`", "must be in [-1e9, 1e9] s", "got 1e12"]);
    let e = err(
        m,
        "motion = { keyframes = [{ time_s = 0.0, translate = [0.0, 0.0, 0.0], rotate_deg = [1e9, 0.0, 0.0] }] }",
    );
    has(&e, &["field `object[1].motion.keyframes[0].rotate_deg[0]`", "[-1e6, 1e6]°", "got 1e9"]);
}

#[test]
fn a_huge_axis_is_normalised_without_overflow() {
    let m = "motion = { linear = { velocity = [1.0, 0.0, 0.0], duration_s = 2.0 } }";
    let s = parse(&GOOD.replacen(
        m,
        "motion = { spin = { axis = [0.0, 1e30, 0.0], deg_per_s = 10.0, pivot = [0.0, 0.0, 0.0] } }",
        1,
    ))
    .unwrap();
    // |axis|² overflows f32; dividing by the largest component first keeps it a unit vector.
    assert!(matches!(s.objects[1].motion, Some(Motion::Spin { axis, .. }) if axis == glam::Vec3::Y));
}

#[test]
fn already_validated_fields_now_give_the_line() {
    let e = err("fov_y_deg = 50.0", "fov_y_deg = 180.0");
    has(&e, &["line 5", "field `camera.fov_y_deg`", "[1, 170]", "got 180"]);
    let e = err("cutoff_deg = 30.0", "cutoff_deg = 85.0");
    has(&e, &["line 12", "field `light.cutoff_deg`", "[1, 80]"]);
    let e = err("[medium]", "[medium]\nphase = { henyey_greenstein = 0.999 }");
    has(&e, &["line 16", "field `medium.phase.henyey_greenstein`", "(-0.99, 0.99)", "got 0.999"]);
    let e = err("size = [64, 36]", "size = [64, 36]\nfov_x_deg = 1.0");
    has(&e, &["line 7", "field `camera.fov_x_deg`", "unknown field `fov_x_deg`"]);
    // A missing field is reported at its table's header.
    let e = err("kind = \"spot\"\n", "");
    has(&e, &["line 8", "missing field `kind`"]);
    let e = err("cutoff_deg = 30.0\n", "");
    has(&e, &["line 8", "field `light.cutoff_deg`", "a spot light needs a cone half-angle"]);
}

// ---------------------------------------------------------------------------------------------
// 3. Objects must stay within ±MAX_COORDINATE at every frame, mesh and motion included.

#[test]
fn a_static_mesh_reaching_past_the_bound_is_rejected() {
    // The translation alone is within range, but a 0.5 m sphere scaled by 2000 pokes out.
    let e = err("translate = [0.0, 1.0, 0.0], scale = 2 }", "translate = [999500.0, 1.0, 0.0], scale = 2000 }");
    has(
        &e,
        &[
            "line 29",
            "field `object[0].transform` of object \"ball\"",
            "at rest, the object's mesh reaches |x| = 1.0005e6 m",
            "[-1e6, 1e6] m at every frame",
        ],
    );
    // Inside: 998000 + 1000.
    parse(&GOOD.replacen(
        "translate = [0.0, 1.0, 0.0], scale = 2 }",
        "translate = [998000.0, 1.0, 0.0], scale = 2000 }",
        1,
    ))
    .unwrap();
}

#[test]
fn a_linear_motion_is_bounded_over_the_timeline_not_beyond() {
    // The leg lasts 1000 s but the timeline ends at 89/30 s: 1e5 m/s reaches 2.97e5 m, fine.
    let fast = "velocity = [1e5, 0.0, 0.0], duration_s = 1000.0";
    let g = GOOD.replacen("velocity = [1.0, 0.0, 0.0], duration_s = 2.0", fast, 1);
    parse(&g).unwrap();
    // Ten times as many frames: 899/30 s × 1e5 m/s ≈ 3e6 m, outside.
    let e = parse(&g.replacen("frames = 90", "frames = 900", 1)).unwrap_err();
    has(
        &e,
        &[
            "line 34",
            "field `object[1].motion.linear` of object \"dragon\"",
            "at the far end of its motion",
            "velocity × 29.966667 s",
            "the object's mesh reaches |x| = 2.99666",
            "[-1e6, 1e6] m",
        ],
    );
}

#[test]
fn spins_orbits_and_keyframes_are_bounded_by_their_sweep() {
    let m = "motion = { linear = { velocity = [1.0, 0.0, 0.0], duration_s = 2.0 } }";
    // Spinning about a pivot 9e5 m away sweeps a circle of radius 9e5 m around it.
    let e = err(m, "motion = { spin = { axis = [0.0, 1.0, 0.0], deg_per_s = 10.0, pivot = [9e5, 0.0, 0.0] } }");
    has(&e, &["line 34", "field `object[1].motion.spin`", "spinning about its pivot, ", "reaches |x| = 1.80000"]);
    let e = err(m, "motion = { orbit = { axis = [0.0, 1.0, 0.0], deg_per_s = 10.0, center = [0.0, 0.0, -6e5] } }");
    has(&e, &["field `object[1].motion.orbit`", "orbiting its center", "reaches |z| = 1.20000"]);
    let e = err(
        m,
        "motion = { keyframes = [{ time_s = 0.0, translate = [0.0, 0.0, 0.0] }, { time_s = 1.0, translate = [0.0, 0.0, 1e6] }] }",
    );
    has(&e, &["field `object[1].motion.keyframes[1].translate`", "at this keyframe", "reaches |z|"]);
}

// ---------------------------------------------------------------------------------------------
// 4. A non-UTF-8 file says where.

#[test]
fn invalid_utf8_gives_the_line_and_byte() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("scene_validation");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("latin1.toml");
    // "é" in Latin-1 (0xE9) in the scene name on line 2, byte 10 of that line.
    let mut bytes = b"\nname = \"caf".to_vec();
    bytes.push(0xE9);
    bytes.extend_from_slice(b"\"\n");
    bytes.extend_from_slice(GOOD.as_bytes());
    std::fs::write(&path, &bytes).unwrap();
    let e = load_scene(&path).unwrap_err().to_string();
    has(&e, &["latin1.toml", "line 2, byte 12", "not valid UTF-8", "0xE9", "byte offset 12"]);
    // The same file in UTF-8 loads.
    std::fs::write(&path, format!("\nname = \"café\"\n{GOOD}")).unwrap();
    assert_eq!(load_scene(&path).unwrap().name, "café");
}

// ---------------------------------------------------------------------------------------------
// 5. The other render settings still parse as before.

#[test]
fn march_step_and_max_samples_still_parse() {
    let s = parse(&GOOD.replacen("exposure = 1.0", "exposure = 1.0\nmarch_step = 0.1\nmax_samples = 77", 1)).unwrap();
    assert_eq!((s.render.march_step, s.render.max_samples), (0.1, 77));
}

#[test]
fn every_builtin_scene_passes_validation() {
    for (name, _) in BUILTIN_SCENES {
        resolve_scene(name).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}
