//! The handle API ([`crepuscular::Volumetrics`]) refuses bad input by name and is unchanged by
//! a refused call: every value a scene file refuses (`scene/rules.rs`, shared by both paths)
//! is refused through `set_light`, `set_medium`, `set_settings`, `add_object` and `resize`
//! with an error naming the field and the allowed range, and so is a light or medium the
//! method cannot render (`Core::supports`). "Unchanged" is proven on pixels: after the refused
//! calls the next frames are bit-identical (`Lsctr` and the composite) to those of a twin host
//! that never made them, and they reuse the history as the twin does (a refusal that rebuilt
//! the passes would make the adaptive frame a full recompute).

mod common;

#[path = "common/hosted.rs"]
mod hosted;

use hosted::host;
use hosted::{frame, refused, same_frames};

use crepuscular::renderer::Method;
use crepuscular::scene::shapes::Shape;
use crepuscular::scene::{FogBox, Light, LightKind, Medium, Phase};
use crepuscular::{Base, MaskKind, ObjectFlags, Settings, ShadowFilter};
use glam::{Mat4, Vec3};
use host::Host;

const SIZE: [u32; 2] = [128, 72];
const HDR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

#[test]
fn bad_values_are_refused_by_name_and_the_next_frames_are_unchanged() {
    let ctx = common::gpu();
    let scene = host::scene(SIZE);
    let settings = host::settings(&scene, Method::Adaptive);
    let mut a = Host::new(&ctx.device, &ctx.queue, scene.clone(), SIZE, HDR, settings).unwrap();
    let mut b = Host::new(&ctx.device, &ctx.queue, scene.clone(), SIZE, HDR, settings).unwrap();
    same_frames(&ctx, &mut a, &mut b, 0, true, true);

    let id = a.lights[0];
    let v = &mut a.volumetrics;
    let light = scene.lights[0].light.clone();
    let LightKind::Spot { target, .. } = light.kind else { panic!("the embed scene has a spot light") };
    let spot = |cutoff_deg: f32| Light { kind: LightKind::Spot { target, cutoff_deg }, ..light.clone() };
    refused("cone 89°", v.set_light(id, spot(89.0)), &["light.cutoff_deg", "[1, 80] degrees", "got 89"]);
    refused("cone 0°", v.set_light(id, spot(0.0)), &["light.cutoff_deg", "[1, 80] degrees", "got 0"]);
    refused("cone NaN", v.set_light(id, spot(f32::NAN)), &["light.cutoff_deg", "finite", "NaN"]);
    let at = |position: Vec3| Light { position, ..light.clone() };
    refused("NaN position", v.set_light(id, at(Vec3::new(f32::NAN, 1.0, 0.0))), &["light.position[0]", "finite"]);
    refused(
        "infinite position",
        v.set_light(id, at(Vec3::new(0.0, f32::INFINITY, 0.0))),
        &["light.position[1]", "finite"],
    );
    refused("far position", v.set_light(id, at(Vec3::new(0.0, 0.0, 2e7))), &["light.position[2]", " m ", "got 2e7"]);
    refused(
        "position on the target",
        v.set_light(id, at(target)),
        &["light.target", "must differ from light.position"],
    );
    let intensity = Light { intensity: Vec3::new(0.0, -1.0, 0.0), ..light.clone() };
    refused(
        "negative intensity",
        v.set_light(id, intensity),
        &["light.intensity[1]", "must be in [0, ", "W/sr", "got -1"],
    );
    for texels in [0, 15, 8193, 100_000] {
        let map = Light { shadow_map_size: texels, ..light.clone() };
        refused("shadow map", v.set_light(id, map), &["light.shadow_map_size", "16..=8192", &format!("got {texels}")]);
    }
    let sun = |direction: Vec3| Light { kind: LightKind::Directional { direction }, ..light.clone() };
    refused("sun of zero direction", v.set_light(id, sun(Vec3::ZERO)), &["light.direction", "non-zero"]);
    refused("sun of length 2", v.set_light(id, sun(Vec3::new(0.0, -2.0, 0.0))), &["light.direction", "unit vector"]);
    // Valid values, but sunlight through a medium filling all space: Core::supports refuses it.
    refused("sun in open haze", v.set_light(id, sun(Vec3::NEG_Y)), &["directional light needs a bounded medium"]);

    let medium = scene.medium;
    let sigma_a = Medium { sigma_a: Vec3::new(-0.1, 0.02, 0.02), ..medium };
    refused("negative σa", v.set_medium(sigma_a), &["medium.sigma_a[0]", "must be in [0, ", "1/m", "got -0.1"]);
    let sigma_s = Medium { sigma_s: Vec3::new(0.2, 0.2, f32::NAN), ..medium };
    refused("NaN σs", v.set_medium(sigma_s), &["medium.sigma_s[2]", "finite"]);
    for g in [0.99, -0.995, 1.5] {
        let phase = Medium { phase: Phase::HenyeyGreenstein(g), ..medium };
        refused("HG g", v.set_medium(phase), &["medium.phase.henyey_greenstein", "(-0.99, 0.99)"]);
    }
    let phase = Medium { phase: Phase::HenyeyGreenstein(f32::NAN), ..medium };
    refused("HG NaN", v.set_medium(phase), &["medium.phase.henyey_greenstein", "finite"]);
    let inverted = FogBox { min: Vec3::new(-5.0, 3.0, -5.0), max: Vec3::new(5.0, 1.0, 5.0) };
    let boxed = Medium { bounds: Some(inverted), ..medium };
    refused("inverted box", v.set_medium(boxed), &["medium.bounds.max[1]", "greater than medium.bounds.min[1] = 3"]);
    let endless = FogBox { min: Vec3::splat(-1e30), max: Vec3::splat(10.0) };
    refused("huge box", v.set_medium(Medium { bounds: Some(endless), ..medium }), &["medium.bounds.min[0]", " m "]);

    refused("march step", v.set_settings(Settings { march_step: -0.05, ..settings }), &["march step", "positive"]);
    refused("NaN march step", v.set_settings(Settings { march_step: f32::NAN, ..settings }), &["march step"]);
    refused("samples", v.set_settings(Settings { max_samples: 0, ..settings }), &["max samples", "[1, 65536]"]);
    let coverage = Settings { fallback_coverage: f64::NAN, ..settings };
    refused("fallback coverage", v.set_settings(coverage), &["fallback coverage"]);
    let thesis_over_analytic = Settings { base: Base::Analytic, mask: MaskKind::Thesis, ..settings };
    refused("thesis over analytic", v.set_settings(thesis_over_analytic), &["thesis mask", "exact mask"]);
    let bilinear = Settings { method: Method::Analytic, shadow_filter: Some(ShadowFilter::Bilinear), ..settings };
    refused("bilinear analytic", v.set_settings(bilinear), &["analytic", "bilinear filter", "not integrable"]);
    let froxel_box = Settings { method: Method::Froxel, shadow_filter: Some(ShadowFilter::Box), ..settings };
    refused("box froxel", v.set_settings(froxel_box), &["shadow_filter box", "froxel"]);

    refused("zero width", v.resize([0, SIZE[1]]), &["viewport size", "got 0x72"]);
    refused("huge", v.resize([1 << 20, SIZE[1]]), &["viewport size", "max_texture_dimension_2d"]);

    let mesh = v.add_mesh(Shape::Box { size: Vec3::ONE }.mesh()).unwrap();
    let mut nan = Mat4::IDENTITY.to_cols_array_2d();
    nan[3][0] = f32::NAN;
    let nan = Mat4::from_cols_array_2d(&nan);
    refused("NaN pose", v.add_object(mesh, nan, ObjectFlags::CASTS_SHADOWS), &["world_from_object", "column 3, row 0"]);
    v.remove_mesh(mesh).unwrap();
    refused(
        "removed mesh",
        v.add_object(mesh, Mat4::IDENTITY, ObjectFlags::CASTS_SHADOWS),
        &["mesh handle", "was removed"],
    );
    assert_eq!(v.settings(), settings);

    same_frames(&ctx, &mut a, &mut b, 2, true, true);
}

#[test]
fn a_light_or_medium_the_method_cannot_render_is_refused_and_changes_nothing() {
    let ctx = common::gpu();
    let scene = host::scene(SIZE);
    let settings = host::settings(&scene, Method::Analytic);
    let mut a = Host::new(&ctx.device, &ctx.queue, scene.clone(), SIZE, HDR, settings).unwrap();
    let mut b = Host::new(&ctx.device, &ctx.queue, scene.clone(), SIZE, HDR, settings).unwrap();
    same_frames(&ctx, &mut a, &mut b, 0, true, true);

    // The spot light is at (-5.5, 4.5, -1.4): this box leaves it outside, which analytic's
    // closed form cannot take.
    let small = FogBox { min: Vec3::new(-4.0, -0.5, -7.0), max: Vec3::new(4.0, 6.0, 4.0) };
    let outside = Medium { bounds: Some(small), ..scene.medium };
    refused("box without the light", a.volumetrics.set_medium(outside), &["analytic", "inside the fog box"]);
    same_frames(&ctx, &mut a, &mut b, 2, true, true);

    // A box holding it is taken by both; then moving the light out of it is refused.
    let room = FogBox { min: Vec3::new(-7.0, -0.5, -7.0), max: Vec3::new(7.0, 7.0, 7.0) };
    let inside = Medium { bounds: Some(room), ..scene.medium };
    a.volumetrics.set_medium(inside).unwrap();
    b.volumetrics.set_medium(inside).unwrap();
    let away = Light { position: Vec3::new(-8.0, 4.5, -1.4), ..scene.lights[0].light.clone() };
    refused("light out of the box", a.volumetrics.set_light(a.lights[0], away), &["analytic", "inside the fog box"]);
    // froxel takes no fog box: refused as settings, with the box kept.
    let froxel = Settings { method: Method::Froxel, ..settings };
    refused("froxel in a box", a.volumetrics.set_settings(froxel), &["froxel", "fog boxes"]);
    assert_eq!(a.volumetrics.settings(), settings);
    same_frames(&ctx, &mut a, &mut b, 4, true, true);
}

#[test]
fn the_handle_and_the_scene_file_refuse_with_the_same_words() {
    // One rule, two paths: the file's error is the model's refusal placed at a file and line.
    let light = host::scene(SIZE).lights.remove(0).light;
    let LightKind::Spot { target, .. } = light.kind else { panic!("a spot light") };
    let wide = Light { kind: LightKind::Spot { target, cutoff_deg: 89.0 }, ..light };
    let refusal = wide.check().unwrap_err();
    assert_eq!(refusal.field, "light.cutoff_deg");
    let text = "[camera]\nposition = [0.0, 1.0, 5.0]\ntarget = [0.0, 1.0, 0.0]\nfov_y_deg = 50.0\nsize = [64, 36]\n\n\
                [light]\nkind = \"spot\"\nposition = [0.0, 4.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\ncutoff_deg = 89.0\n\
                intensity = [10.0, 10.0, 10.0]\n\n[medium]\nsigma_a = [0.01, 0.01, 0.01]\nsigma_s = [0.1, 0.1, 0.1]\n\n\
                [[object]]\nname = \"ball\"\nmesh = { builtin = \"sphere\", radius = 0.5 }\n";
    let e = crepuscular::scene::file::parse_scene(text, std::path::Path::new("s.toml")).unwrap_err().to_string();
    assert!(e.contains("s.toml") && e.contains("line 11"), "{e}");
    assert!(e.contains(&refusal.message), "«{e}» lacks «{}»", refusal.message);
}

#[test]
fn changes_between_adding_an_object_and_the_next_frame_are_checked_and_kept() {
    // An object added, then a resize, a refused and an accepted light before the next frame:
    // that frame renders the new object with the accepted light, as a twin host that made
    // only the accepted calls (the object, the resize, undone by the host's own viewport, and
    // the light).
    let ctx = common::gpu();
    let scene = host::scene(SIZE);
    let settings = host::settings(&scene, Method::Adaptive);
    let mut a = Host::new(&ctx.device, &ctx.queue, scene.clone(), SIZE, HDR, settings).unwrap();
    let mut b = Host::new(&ctx.device, &ctx.queue, scene.clone(), SIZE, HDR, settings).unwrap();
    same_frames(&ctx, &mut a, &mut b, 0, true, true);
    let ball = crepuscular::scene::Object {
        name: "ball".into(),
        mesh: std::sync::Arc::new(Shape::Sphere { radius: 0.4, rings: 12, segments: 24 }.mesh()),
        albedo: Vec3::splat(0.7),
        transform: crepuscular::scene::Transform { translate: Vec3::new(-1.0, 2.0, 0.5), ..Default::default() },
        motion: None,
        casts_shadows: true,
    };
    a.add_object(ball.clone()).unwrap();
    b.add_object(ball).unwrap();
    a.volumetrics.resize([64, 36]).unwrap();
    b.volumetrics.resize([64, 36]).unwrap();
    let brighter = Light { intensity: scene.lights[0].light.intensity * 1.5, ..scene.lights[0].light.clone() };
    let wide = match brighter.kind {
        LightKind::Spot { target, .. } => {
            Light { kind: LightKind::Spot { target, cutoff_deg: 85.0 }, ..brighter.clone() }
        }
        _ => unreachable!("a spot light"),
    };
    refused("cone 85°", a.volumetrics.set_light(a.lights[0], wide), &["light.cutoff_deg"]);
    a.volumetrics.set_light(a.lights[0], brighter.clone()).unwrap();
    b.volumetrics.set_light(b.lights[0], brighter).unwrap();
    same_frames(&ctx, &mut a, &mut b, 2, true, true);
}

#[test]
fn settings_prepared_ahead_are_swapped_in_and_render_what_a_plain_change_renders() {
    // Issue 24: `set_settings` to another method builds (and compiles) its passes on the spot.
    // `prepare` builds them ahead; meanwhile the host adds, moves and removes objects, and
    // the prepared passes follow; the swap then renders exactly what the plain change renders.
    let ctx = common::gpu();
    let scene = host::scene(SIZE);
    let hybrid = Settings { base: Base::Hybrid, ..host::settings(&scene, Method::Adaptive) };
    let analytic = Settings { method: Method::Analytic, ..hybrid };
    let mut a = Host::new(&ctx.device, &ctx.queue, scene.clone(), SIZE, HDR, hybrid).unwrap();
    let mut b = Host::new(&ctx.device, &ctx.queue, scene.clone(), SIZE, HDR, hybrid).unwrap();
    same_frames(&ctx, &mut a, &mut b, 0, true, true);
    let t = std::time::Instant::now();
    a.volumetrics.prepare(analytic).unwrap();
    let prepare_s = t.elapsed().as_secs_f64();
    assert_eq!(a.volumetrics.prepared(), Some(analytic));
    let ball = crepuscular::scene::Object {
        name: "ball".into(),
        mesh: std::sync::Arc::new(Shape::Sphere { radius: 0.3, rings: 12, segments: 24 }.mesh()),
        albedo: Vec3::splat(0.7),
        transform: crepuscular::scene::Transform { translate: Vec3::new(-1.0, 2.0, 0.5), ..Default::default() },
        motion: None,
        casts_shadows: true,
    };
    for h in [&mut a, &mut b] {
        let added = h.add_object(ball.clone()).unwrap();
        h.remove_object(added - 1).unwrap();
    }
    // Frames 2 and 3 move the host's animated objects (their transforms reach both cores).
    same_frames(&ctx, &mut a, &mut b, 2, true, true);
    assert_eq!(a.volumetrics.prepared(), Some(analytic), "object changes keep what was prepared");
    let t = std::time::Instant::now();
    a.volumetrics.set_settings(analytic).unwrap();
    let swap_s = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    b.volumetrics.set_settings(analytic).unwrap();
    let plain_s = t.elapsed().as_secs_f64();
    eprintln!("prepare {prepare_s:.3} s, then set_settings {swap_s:.4} s; plain set_settings {plain_s:.3} s");
    assert_eq!(a.volumetrics.prepared(), None, "swapped in");
    assert_eq!(a.volumetrics.settings(), analytic);
    same_frames(&ctx, &mut a, &mut b, 4, true, true);
    // The tickets go on numbering the frames as the rebuilt core's do.
    let (_, _, ta) = frame(&ctx, &mut a, 6);
    let (_, _, tb) = frame(&ctx, &mut b, 6);
    assert_eq!((ta.frame, ta.index), (tb.frame, tb.index), "frame numbering continues across the swap");
    // A changed light keeps what was prepared (its passes follow the lights at the swap, as a
    // built core's do at the next frame); preparing something else drops it.
    a.volumetrics.prepare(hybrid).unwrap();
    a.volumetrics
        .set_light(
            a.lights[0],
            Light { intensity: scene.lights[0].light.intensity * 1.5, ..scene.lights[0].light.clone() },
        )
        .unwrap();
    assert_eq!(a.volumetrics.prepared(), Some(hybrid), "a changed light keeps the prepared passes");
    // What set_settings refuses, prepare refuses, preparing nothing.
    let thesis_over_analytic = Settings { mask: MaskKind::Thesis, base: Base::Analytic, ..hybrid };
    refused("prepare thesis over analytic", a.volumetrics.prepare(thesis_over_analytic), &["thesis mask"]);
    assert_eq!(a.volumetrics.prepared(), None);
    ctx.take_uncaptured().unwrap();
}
