//! GPU `naive` against the CPU f64 reference integrator (exact ray-cast visibility, adaptive
//! quadrature) on small scenes with a sphere and a box as occluders, for a spot and a point light.

mod common;

use std::path::Path;

use crepuscular::physics::reference::{render_reference, ReferenceOptions};
use crepuscular::renderer::{Method, RenderOptions, Renderer};
use crepuscular::scene::builtin::resolve_scene;
use crepuscular::scene::file::parse_scene;
use crepuscular::scene::Scene;

const SIZE: [u32; 2] = [96, 54];

fn scene(light: &str, sphere: &str, bounds: &str) -> Scene {
    let text = format!(
        r#"
[camera]
position = [0.0, 1.5, 4.5]
target = [0.0, 1.0, 0.0]
fov_y_deg = 60.0
size = [96, 54]

{light}

[medium]
sigma_a = [0.02, 0.03, 0.04]
sigma_s = [0.10, 0.12, 0.15]
{bounds}

[render]
# Fine steps: the quadrature error of the jittered march is then far below the bound.
march_step = 0.01

[[object]]
name = "room"
mesh = {{ builtin = "box", size = [8.0, 4.0, 10.0] }}
albedo = [0.6, 0.6, 0.6]
transform = {{ translate = [0.0, 2.0, 0.0] }}
casts_shadows = false

[[object]]
name = "sphere"
mesh = {{ builtin = "sphere", radius = 0.5, segments = 64, rings = 32 }}
albedo = [0.8, 0.4, 0.3]
transform = {{ translate = {sphere} }}

[[object]]
name = "box"
mesh = {{ builtin = "box", size = [0.6, 1.2, 0.6] }}
albedo = [0.3, 0.6, 0.8]
transform = {{ translate = [0.9, 0.6, -0.8], rotate_deg = [0.0, 30.0, 0.0] }}
"#
    );
    parse_scene(&text, Path::new("test-scene.toml")).unwrap()
}

/// Relative L1 error Σ|gpu − ref| / Σ|ref| over the pixels kept and all three channels.
fn relative_l1(gpu: &[[f32; 3]], reference: &[[f64; 3]], keep: &[bool]) -> f64 {
    let (mut err, mut sum) = (0.0, 0.0);
    for ((g, r), k) in gpu.iter().zip(reference).zip(keep) {
        if *k {
            for c in 0..3 {
                err += (g[c] as f64 - r[c]).abs();
                sum += r[c].abs();
            }
        }
    }
    err / sum
}

fn check(light: &str, sphere: &str, bounds: &str, label: &str) {
    let ctx = common::gpu();
    let scene = scene(light, sphere, bounds);
    let mut renderer = Renderer::new(&ctx, &scene, RenderOptions::new(SIZE, Method::Naive)).unwrap();
    renderer.render(&ctx, &scene, 0).unwrap();
    let lsctr = renderer.read_lsctr(&ctx).unwrap();
    let radiance = renderer.read_radiance(&ctx).unwrap();
    let reference = render_reference(&scene, 0, SIZE, &ReferenceOptions::default());

    // Pixels whose surface point lies within two shadow-map texels of a shadow boundary are
    // where a shadow map legitimately differs from exact visibility (texel quantisation, PCF,
    // depth bias); they are excluded from the radiance bound, and only there.
    let keep: Vec<bool> = reference.near_shadow_boundary.iter().map(|b| !b).collect();
    let excluded = keep.iter().filter(|k| !**k).count() as f64 / keep.len() as f64;
    let all = vec![true; keep.len()];
    let e_lsctr_all = relative_l1(&lsctr, &reference.lsctr, &all);
    let e_lsctr = relative_l1(&lsctr, &reference.lsctr, &keep);
    let e_radiance = relative_l1(&radiance, &reference.radiance, &keep);
    eprintln!(
        "{label}: Lsctr rel. L1 {:.4} % (all pixels {:.4} %), radiance {:.4} %, excluded {:.1} % of pixels",
        e_lsctr * 100.0,
        e_lsctr_all * 100.0,
        e_radiance * 100.0,
        excluded * 100.0
    );
    // 2 %: the issue's bound. Expected error sources: shadow-map quantisation of the shafts'
    // edges (one 1024² texel ≈ 2 mm at 2 m), the jittered 1 cm march, f32 arithmetic.
    assert!(e_lsctr < 0.02, "{label}: Lsctr error {e_lsctr}");
    assert!(e_radiance < 0.02, "{label}: radiance error {e_radiance}");
    // The exclusion must stay a thin band around shadow edges, or the bound would mean little.
    assert!(excluded < 0.10, "{label}: {excluded} of pixels excluded");
    // The scene must actually have shadows in view and in the medium, or the test proves little.
    // Sensitivity: the same comparison against a reference without shadows (occluders made
    // non-casting) must fail the bound by far, so the bound can tell a missing shadow.
    let mut unshadowed = scene.clone();
    for o in &mut unshadowed.objects {
        o.casts_shadows = false;
    }
    let no_shadow = render_reference(&unshadowed, 0, SIZE, &ReferenceOptions::default());
    let e_no_shadow = relative_l1(&lsctr, &no_shadow.lsctr, &all);
    eprintln!("{label}: against an unshadowed reference the Lsctr error would be {:.2} %", e_no_shadow * 100.0);
    assert!(e_no_shadow > 0.05, "{label}: the scene's shadows barely change Lsctr ({e_no_shadow})");
    if !bounds.is_empty() {
        // The fog box must matter: against the same scene filling all space the error is large.
        let mut everywhere = scene.clone();
        everywhere.medium.bounds = None;
        let unbounded = render_reference(&everywhere, 0, SIZE, &ReferenceOptions::default());
        let e_unbounded = relative_l1(&lsctr, &unbounded.lsctr, &all);
        eprintln!("{label}: against the unbounded medium's reference the error would be {:.2} %", e_unbounded * 100.0);
        assert!(e_unbounded > 0.10, "{label}: the fog box barely changes Lsctr ({e_unbounded})");
    }
    let lit = reference.surface.iter().filter(|s| s[0] > 0.0).count();
    assert!(lit > keep.len() / 4 && lit < keep.len() * 19 / 20, "{label}: {lit} lit pixels of {}", keep.len());
}

#[test]
fn naive_matches_cpu_reference_spot_light() {
    check(
        r#"[light]
kind = "spot"
position = [-2.6, 3.0, 0.6]
target = [0.0, 0.6, -0.4]
cutoff_deg = 40.0
intensity = [30.0, 30.0, 30.0]"#,
        "[-1.7, 2.3, 0.2]",
        "",
        "spot",
    );
}

#[test]
fn naive_matches_cpu_reference_point_light() {
    check(
        r#"[light]
kind = "point"
position = [-0.2, 2.2, 0.0]
intensity = [20.0, 20.0, 20.0]"#,
        "[-0.9, 1.8, 0.3]",
        "",
        "point",
    );
}

const SPOT: &str = r#"[light]
kind = "spot"
position = [-2.6, 3.0, 0.6]
target = [0.0, 0.6, -0.4]
cutoff_deg = 40.0
intensity = [30.0, 30.0, 30.0]"#;

const POINT: &str = r#"[light]
kind = "point"
position = [-0.2, 2.2, 0.0]
intensity = [20.0, 20.0, 20.0]"#;

/// A fog box that leaves the spot light outside it (its path is attenuated only over its part
/// inside) and cuts the camera rays on both sides (the eye at z = 4.5 is outside too).
const BOX_WITHOUT_THE_LIGHT: &str = "bounds = { min = [-2.0, 0.0, -3.0], max = [2.5, 2.6, 2.0] }";
/// A fog box around the point light, with the eye outside it.
const BOX_WITH_THE_LIGHT: &str = "bounds = { min = [-3.0, 0.5, -3.5], max = [2.0, 3.5, 1.5] }";

#[test]
fn naive_matches_cpu_reference_spot_light_in_a_fog_box() {
    check(SPOT, "[-1.7, 2.3, 0.2]", BOX_WITHOUT_THE_LIGHT, "spot, fog box");
}

#[test]
fn naive_matches_cpu_reference_point_light_in_a_fog_box() {
    check(POINT, "[-0.9, 1.8, 0.3]", BOX_WITH_THE_LIGHT, "point, fog box");
}

/// An open scene: a ground plate, a sphere and a box under the sky, so that the rays above the
/// horizon hit nothing and are integrated to infinity (unbounded medium) or to where they leave
/// the fog box.
fn open_scene(light: &str, bounds: &str) -> Scene {
    let text = format!(
        r#"
[camera]
position = [0.0, 1.0, 5.0]
target = [0.0, 1.6, 0.0]
fov_y_deg = 60.0
size = [96, 54]

{light}

[medium]
sigma_a = [0.02, 0.03, 0.04]
sigma_s = [0.10, 0.12, 0.15]
{bounds}

[render]
# Sky rays are long (to an optical depth of 9.2: 77 m here): enough samples for 1 cm steps.
march_step = 0.01
max_samples = 8192

[[object]]
name = "ground"
mesh = {{ builtin = "plane", size = [6.0, 8.0] }}
albedo = [0.6, 0.6, 0.6]

[[object]]
name = "sphere"
mesh = {{ builtin = "sphere", radius = 0.5, segments = 64, rings = 32 }}
albedo = [0.8, 0.4, 0.3]
transform = {{ translate = [-0.6, 1.9, 0.0] }}

[[object]]
name = "box"
mesh = {{ builtin = "box", size = [0.6, 1.2, 0.6] }}
albedo = [0.3, 0.6, 0.8]
transform = {{ translate = [0.9, 0.6, -0.8], rotate_deg = [0.0, 30.0, 0.0] }}
"#
    );
    parse_scene(&text, Path::new("open-scene.toml")).unwrap()
}

fn check_open(light: &str, bounds: &str, label: &str) {
    let ctx = common::gpu();
    let scene = open_scene(light, bounds);
    let mut renderer = Renderer::new(&ctx, &scene, RenderOptions::new(SIZE, Method::Naive)).unwrap();
    renderer.render(&ctx, &scene, 0).unwrap();
    let lsctr = renderer.read_lsctr(&ctx).unwrap();
    let radiance = renderer.read_radiance(&ctx).unwrap();
    // Sky rays cross 77 m: denser visibility samples so the shadows are not stepped over.
    let options = ReferenceOptions { visibility_samples: 2048, ..ReferenceOptions::default() };
    let reference = render_reference(&scene, 0, SIZE, &options);
    let sky: Vec<bool> = reference.distance.iter().map(|d| d.is_infinite()).collect();
    let sky_fraction = sky.iter().filter(|s| **s).count() as f64 / sky.len() as f64;
    let keep: Vec<bool> = reference.near_shadow_boundary.iter().map(|b| !b).collect();
    let all = vec![true; keep.len()];
    let e_lsctr = relative_l1(&lsctr, &reference.lsctr, &all);
    let e_sky = relative_l1(&lsctr, &reference.lsctr, &sky);
    let e_radiance = relative_l1(&radiance, &reference.radiance, &keep);
    eprintln!(
        "{label}: sky {:.1} % of pixels; Lsctr rel. L1 {:.4} % (sky pixels alone {:.4} %), radiance {:.4} %",
        sky_fraction * 100.0,
        e_lsctr * 100.0,
        e_sky * 100.0,
        e_radiance * 100.0
    );
    // The scene must be open: a good part of the image is sky.
    assert!(sky_fraction > 0.2 && sky_fraction < 0.9, "{label}: sky fraction {sky_fraction}");
    // 2 %: the issue's bound, as for the closed scenes.
    assert!(e_lsctr < 0.02, "{label}: Lsctr error {e_lsctr}");
    assert!(e_sky < 0.02, "{label}: sky Lsctr error {e_sky}");
    assert!(e_radiance < 0.02, "{label}: radiance error {e_radiance}");
    // Sensitivity: the sky's in-scattering is a real part of the image (before, sky pixels were
    // black): zeroing it must fail the bound by far.
    let no_sky: Vec<[f32; 3]> = lsctr.iter().zip(&sky).map(|(l, s)| if *s { [0.0; 3] } else { *l }).collect();
    let e_no_sky = relative_l1(&no_sky, &reference.lsctr, &all);
    eprintln!("{label}: with black sky pixels the error would be {:.2} %", e_no_sky * 100.0);
    assert!(e_no_sky > 0.10, "{label}: {e_no_sky}");
}

#[test]
fn naive_matches_cpu_reference_in_an_open_scene() {
    check_open(
        r#"[light]
kind = "point"
position = [-0.2, 2.6, -0.5]
intensity = [20.0, 20.0, 20.0]"#,
        "",
        "open, point, unbounded",
    );
}

#[test]
fn naive_matches_cpu_reference_in_an_open_scene_with_a_fog_box() {
    check_open(SPOT, "bounds = { min = [-3.0, 0.0, -4.0], max = [3.0, 3.5, 2.5] }", "open, spot, fog box");
}

/// The built-in `sun-hall` (a directional light through four windows into a fog box) at a
/// frame where the wind wheel and the sign are in the shafts.
#[test]
fn naive_matches_cpu_reference_directional_light_sun_hall() {
    let ctx = common::gpu();
    let scene = resolve_scene("sun-hall").unwrap();
    let frame = 30;
    // 2 cm steps (the scene's own 8 cm are for speed): the march's quadrature error then stays
    // far below the bound.
    let options = RenderOptions { march_step: Some(0.02), ..RenderOptions::new(SIZE, Method::Naive) };
    let mut renderer = Renderer::new(&ctx, &scene, options).unwrap();
    renderer.render(&ctx, &scene, frame).unwrap();
    let lsctr = renderer.read_lsctr(&ctx).unwrap();
    let radiance = renderer.read_radiance(&ctx).unwrap();
    let reference = render_reference(&scene, frame, SIZE, &ReferenceOptions::default());
    let keep: Vec<bool> = reference.near_shadow_boundary.iter().map(|b| !b).collect();
    let all = vec![true; keep.len()];
    let excluded = keep.iter().filter(|k| !**k).count() as f64 / keep.len() as f64;
    let e_lsctr = relative_l1(&lsctr, &reference.lsctr, &all);
    let e_radiance = relative_l1(&radiance, &reference.radiance, &keep);
    eprintln!(
        "sun-hall: Lsctr rel. L1 {:.4} %, radiance {:.4} % (excluded {:.1} % of pixels near shadow edges)",
        e_lsctr * 100.0,
        e_radiance * 100.0,
        excluded * 100.0
    );
    // 2 %: the issue's bound; the shafts' edges are quantised by the 2048² orthographic map
    // (one texel ≈ 1 cm over the 14 m it covers).
    assert!(e_lsctr < 0.02, "Lsctr error {e_lsctr}");
    assert!(e_radiance < 0.02, "radiance error {e_radiance}");
    assert!(excluded < 0.10, "{excluded} of pixels excluded");
    // Sensitivity: the shafts are what the image is made of. Against the reference with the
    // wall, wheel and sign casting no shadows the error is large, and so it is against the
    // reference of another frame (the wheel and the sign moved).
    let mut unshadowed = scene.clone();
    for o in &mut unshadowed.objects {
        o.casts_shadows = false;
    }
    let open = render_reference(&unshadowed, frame, SIZE, &ReferenceOptions::default());
    let e_open = relative_l1(&lsctr, &open.lsctr, &all);
    let moved = render_reference(&scene, frame + 8, SIZE, &ReferenceOptions::default());
    let e_moved = relative_l1(&lsctr, &moved.lsctr, &all);
    eprintln!(
        "sun-hall: against an unshadowed reference {:.2} %, against frame {} {:.2} %",
        e_open * 100.0,
        frame + 8,
        e_moved * 100.0
    );
    assert!(e_open > 0.5, "{e_open}");
    assert!(e_moved > 0.02, "the moving objects barely change Lsctr ({e_moved})");
}
