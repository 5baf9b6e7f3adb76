//! The hybrid method (shadow volumes + analytic airlight) against the naive ray march with many
//! samples, same shadow map, on every built-in scene (`sun-hall`: a directional light, its lit
//! segments in closed form), in fog boxes, and on the hard cases: an open mesh (a
//! mesh with holes), the non-manifold Stanford dragon (inside the built-in scenes), and the eye
//! inside a shadow volume.

mod common;

use std::path::Path;

use crepuscular::renderer::{Method, RenderOptions, Renderer, ScatterScale};
use crepuscular::scene::builtin::{resolve_scene, BUILTIN_SCENES};
use crepuscular::scene::file::parse_scene;
use crepuscular::scene::shapes::Shape;
use crepuscular::scene::{Camera, Light, Medium, Mesh, Object, Scene, Transform};
use glam::Vec3;

const SIZE: [u32; 2] = [192, 108];
/// Sample spacing for both methods (the scenes use 0.08 m): fine enough that the naive march's
/// quadrature error is far below the bound, so what is measured is the hybrid's own error.
const STEP: f32 = 0.02;

struct Difference {
    /// Σ|hybrid − naive| / Σ naive over pixels and channels.
    relative_l1: f64,
    /// Fraction of pixels off by more than 10 % of their value (and 1e-3 absolute): a missing
    /// or spurious shaft shows up here even when the mean is small.
    far_off: f64,
}

fn compare(ctx: &crepuscular::gpu::GpuContext, scene: &Scene, frame: u32) -> Difference {
    let mut scene = scene.clone();
    scene.render.march_step = STEP;
    scene.render.max_samples = 4096;
    let lsctr = |method| {
        let mut r = Renderer::new(ctx, &scene, RenderOptions::new(SIZE, method)).unwrap();
        r.render(ctx, &scene, frame).unwrap();
        r.read_lsctr(ctx).unwrap()
    };
    let naive = lsctr(Method::Naive);
    let hybrid = lsctr(Method::Hybrid);
    let (mut err, mut sum, mut far) = (0.0, 0.0, 0usize);
    for (h, n) in hybrid.iter().zip(&naive) {
        for c in 0..3 {
            err += (h[c] - n[c]).abs() as f64;
            sum += n[c].abs() as f64;
        }
        if (h[0] - n[0]).abs() > 0.1 * n[0] + 1e-3 {
            far += 1;
        }
    }
    Difference { relative_l1: err / sum, far_off: far as f64 / naive.len() as f64 }
}

fn assert_close(name: &str, d: &Difference) {
    eprintln!("{name}: relative L1 {:.3} %, pixels off by > 10 %: {:.3} %", d.relative_l1 * 100.0, d.far_off * 100.0);
    // 1 %: the issue's bound. What remains is the shadow map against exact shadow polygons at
    // shaft edges (the naive method sees the map's texels, the hybrid the polygons, on the
    // analytic ends) and the F table (≤ 1e-3 relative).
    assert!(d.relative_l1 < 0.01, "{name}: hybrid differs from naive by {:.3} %", d.relative_l1 * 100.0);
    // A missing shaft would put whole regions here; edge pixels of shafts may legitimately differ.
    assert!(d.far_off < 0.005, "{name}: {:.3} % of pixels far off", d.far_off * 100.0);
}

#[test]
fn hybrid_matches_naive_on_every_builtin_scene() {
    let ctx = common::gpu();
    for (name, _) in BUILTIN_SCENES {
        let scene = resolve_scene(name).unwrap();
        assert_close(name, &compare(&ctx, &scene, 45));
    }
}

#[test]
fn hybrid_matches_naive_in_fog_boxes() {
    let ctx = common::gpu();
    // Boxes around the lights (so the lit ends are analytic) that cut the camera rays: the spot
    // light of dragon, the point light of buddha.
    for (name, min, max) in
        [("dragon", [-6.8, 0.2, -6.0], [3.0, 4.5, 2.5]), ("buddha", [-6.0, 0.2, -6.0], [2.5, 5.0, 3.0])]
    {
        let mut scene = resolve_scene(name).unwrap();
        let fog = crepuscular::scene::FogBox { min: min.into(), max: max.into() };
        assert!(fog.contains(scene.lights[0].light.position), "{name}: the light must be inside");
        assert!(!fog.contains(scene.camera.position), "{name}: the eye must be outside");
        scene.medium.bounds = Some(fog);
        assert_close(&format!("{name} in a fog box"), &compare(&ctx, &scene, 45));
    }
}

/// Sunlight through a fog box in an open scene, the eye outside the box: most of each ray is
/// lit and integrated in closed form (the sunlight segment), the rest marched between the shadow
/// volumes of a plate, a ball and a post.
#[test]
fn hybrid_matches_naive_with_sunlight_in_an_open_scene() {
    let ctx = common::gpu();
    let text = r#"
[camera]
position = [0.5, 2.6, 9.0]
target = [0.0, 1.8, 0.0]
fov_y_deg = 55.0
size = [192, 108]

[light]
kind = "directional"
direction = [0.5, -0.75, -0.3]
irradiance = [5.0, 4.5, 4.0]
shadow_map_size = 2048

[medium]
sigma_a = [0.02, 0.02, 0.02]
sigma_s = [0.15, 0.18, 0.2]
phase = { henyey_greenstein = 0.2 }
bounds = { min = [-4.0, 0.0, -4.0], max = [4.0, 4.0, 4.0] }

[[object]]
name = "ground"
mesh = { builtin = "plane", size = [8.0, 8.0] }

[[object]]
name = "plate"
mesh = { builtin = "box", size = [3.0, 0.1, 1.2] }
transform = { translate = [-0.8, 3.4, 0.8], rotate_deg = [0.0, 25.0, 0.0] }

[[object]]
name = "ball"
mesh = { builtin = "sphere", radius = 0.6 }
transform = { translate = [1.4, 2.2, -0.6] }

[[object]]
name = "post"
mesh = { builtin = "box", size = [0.4, 2.0, 0.4] }
transform = { translate = [-1.6, 1.0, -1.5] }
"#;
    let scene = parse_scene(text, Path::new("sunlit-open.toml")).unwrap();
    assert_close("sunlight, open scene, fog box", &compare(&ctx, &scene, 0));
}

/// An open scene in a medium filling all space, a point light: the sky rays' analytic parts go
/// on to infinity (the closed form at ξ = π/2), their marched parts to optical depth 9.21.
#[test]
fn hybrid_matches_naive_under_an_open_sky() {
    let ctx = common::gpu();
    let text = r#"
[camera]
position = [0.0, 1.0, 5.0]
target = [0.0, 1.6, 0.0]
fov_y_deg = 60.0
size = [192, 108]

[light]
kind = "point"
position = [-0.2, 2.6, -0.5]
intensity = [20.0, 20.0, 20.0]

[medium]
sigma_a = [0.02, 0.03, 0.04]
sigma_s = [0.10, 0.12, 0.15]

[[object]]
name = "ground"
mesh = { builtin = "plane", size = [6.0, 8.0] }

[[object]]
name = "sphere"
mesh = { builtin = "sphere", radius = 0.5 }
transform = { translate = [-0.6, 1.9, 0.0] }

[[object]]
name = "box"
mesh = { builtin = "box", size = [0.6, 1.2, 0.6] }
transform = { translate = [0.9, 0.6, -0.8], rotate_deg = [0.0, 30.0, 0.0] }
"#;
    let scene = parse_scene(text, Path::new("open-sky.toml")).unwrap();
    assert_close("open sky, point light", &compare(&ctx, &scene, 0));
}

/// An open scene, a spot light pointing down past a ball: the ball's shadow goes on below it
/// past the light's far plane, where its shadow volume (extruded to that plane) ends but the
/// shadow map still shadows. Before sky rays were marched whole, hybrid counted that far part
/// of the shadow as lit: 6.0 % off naive here.
#[test]
fn hybrid_matches_naive_under_an_open_sky_with_a_spot_light() {
    let ctx = common::gpu();
    let text = r#"
[camera]
position = [0.0, 1.5, 6.0]
target = [0.0, 1.0, 0.0]
fov_y_deg = 60.0
size = [96, 54]

[light]
kind = "spot"
position = [0.0, 4.0, 0.0]
target = [0.0, 0.0, 0.0]
cutoff_deg = 40.0
intensity = [40.0, 40.0, 40.0]

[medium]
sigma_a = [0.02, 0.02, 0.02]
sigma_s = [0.1, 0.1, 0.1]

[[object]]
name = "ball"
mesh = { builtin = "sphere", radius = 0.6 }
transform = { translate = [0.0, 2.0, 0.0] }
"#;
    let scene = parse_scene(text, Path::new("open-sky-spot.toml")).unwrap();
    assert_close("open sky, spot light", &compare(&ctx, &scene, 0));
}

fn test_scene(light: Light, camera: (Vec3, Vec3)) -> Scene {
    // An open box (two faces missing) and a bowl (a sphere without its top cap): both have
    // boundary edges, which must be extruded for the shafts through their holes to be right.
    let corners = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]];
    // Bottom, back, left, right faces as quads (fan-triangulated); top and front are open.
    let quads = [[0, 1, 5, 4], [0, 3, 2, 1], [0, 4, 7, 3], [1, 2, 6, 5]];
    let open_box = Mesh {
        positions: corners.iter().map(|c| Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32) - 0.5).collect(),
        triangles: quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect(),
    };
    let sphere = Shape::Sphere { radius: 0.45, segments: 32, rings: 16 }.mesh();
    let mut bowl = sphere.clone();
    bowl.triangles.retain(|t| t.iter().map(|&i| sphere.positions[i as usize].y).fold(f32::MIN, f32::max) < 0.3);
    let camera = Camera::look_at(camera.0, camera.1, 60.0, SIZE);
    let medium = Medium::isotropic(Vec3::splat(0.02), Vec3::splat(0.2));
    Scene::new("open", camera, light, medium)
        .with_object(common::walls(Vec3::new(8.0, 4.0, 10.0)))
        .with_object(
            Object::new("open-box", open_box).with_albedo(Vec3::new(0.7, 0.5, 0.4)).with_transform(Transform::new(
                Vec3::new(-1.2, 2.0, -0.5),
                Vec3::new(20.0, 30.0, 0.0),
                0.9,
            )),
        )
        .with_object(Object::new("bowl", bowl).with_albedo(Vec3::new(0.4, 0.6, 0.7)).with_transform(Transform::new(
            Vec3::new(0.8, 1.6, -0.3),
            Vec3::new(0.0, 0.0, 60.0),
            1.0,
        )))
}

const CAMERA: (Vec3, Vec3) = (Vec3::new(0.0, 1.6, 4.5), Vec3::new(0.0, 1.4, 0.0));

fn spot() -> Light {
    Light::spot(Vec3::new(-2.5, 3.5, 1.0), Vec3::new(0.5, 0.8, -1.0), 45.0, Vec3::splat(30.0))
}

fn point() -> Light {
    Light::point(Vec3::new(-0.2, 3.2, 0.4), Vec3::splat(25.0))
}

#[test]
fn hybrid_matches_naive_on_open_meshes() {
    let ctx = common::gpu();
    for (label, light) in [("open meshes, spot", spot()), ("open meshes, point", point())] {
        let scene = test_scene(light, CAMERA);
        assert_close(label, &compare(&ctx, &scene, 0));
    }
}

#[test]
fn hybrid_matches_naive_with_the_eye_inside_a_shadow_volume() {
    let ctx = common::gpu();
    // The eye sits right under the bowl, in its shadow from the point light above.
    let scene = test_scene(point(), (Vec3::new(0.8, 0.9, -0.2), Vec3::new(-1.0, 1.2, -3.0)));
    let ctx_scene = scene.clone();
    let world = crepuscular::physics::reference::ReferenceWorld::new(&ctx_scene, 0);
    assert!(
        !world.lit(ctx_scene.camera.position.as_dvec3()),
        "the eye must be in shadow for this test to mean anything"
    );
    assert_close("eye in shadow", &compare(&ctx, &scene, 0));
}

#[test]
fn reduced_resolution_scattering_stays_close_to_full_resolution() {
    let ctx = common::gpu();
    let scene = resolve_scene("dragon").unwrap();
    for method in [Method::Naive, Method::Hybrid] {
        let lsctr = |scale| {
            let options = RenderOptions {
                scatter_scale: ScatterScale::from_divisor(scale).unwrap(),
                ..RenderOptions::new(SIZE, method)
            };
            let mut r = Renderer::new(&ctx, &scene, options).unwrap();
            r.render(&ctx, &scene, 45).unwrap();
            r.read_lsctr(&ctx).unwrap()
        };
        let full = lsctr(1);
        for (scale, bound) in [(2, 0.02), (4, 0.05)] {
            let low = lsctr(scale);
            let err: f64 =
                low.iter().zip(&full).map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).abs() as f64).sum::<f64>()).sum();
            let sum: f64 = full.iter().map(|b| (b[0] + b[1] + b[2]) as f64).sum();
            eprintln!("{} at 1/{scale} resolution: relative L1 {:.2} %", method.name(), err / sum * 100.0);
            // Bounds from the measured 0.9 % (1/2) and 2.8 % (1/4) on lavapipe, with room for
            // another adapter: the shafts are smooth, so the residual is at shaft and object
            // edges, which a depth-aware filter cannot recover below the sample spacing.
            assert!(err / sum < bound, "{} at 1/{scale}: {:.2} %", method.name(), err / sum * 100.0);
        }
    }
}
