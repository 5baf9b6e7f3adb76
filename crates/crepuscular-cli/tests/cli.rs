//! The command line end to end: outputs, their JSON keys (other tools script against them),
//! and errors that name the problem and write nothing.

use std::path::Path;

mod common;
use common::{crepuscular, run};

#[test]
fn render_writes_frames_and_stats_with_stable_keys() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let (ok, err) = run(crepuscular()
        .args(["render", "--scene", "dragon", "--size", "64x36", "--frames", "3", "--start", "40", "--hdr", "--out"])
        .arg(&out));
    assert!(ok, "{err}");
    for k in 40..43 {
        for f in [format!("frame_{k:04}.png"), format!("frame_{k:04}.pfm"), format!("lsctr_{k:04}.pfm")] {
            assert!(out.join(&f).is_file(), "missing {f}");
        }
    }
    // Nothing but the outputs: no temporary files left behind.
    let names: Vec<String> =
        std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(names.len(), 3 * 3 + 1, "{names:?}");
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("stats.json")).unwrap()).unwrap();
    let frames = stats["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 3);
    assert_eq!(frames[0]["index"], 40);
    for f in frames {
        assert!(f["full"].is_boolean() && f["coverage"].is_number() && f["frame_ms"].as_f64().unwrap() > 0.0, "{f}");
    }
    // The dragon moves every frame, so some pixels change and most do not.
    let change = frames[1]["true_change"].as_f64().unwrap();
    assert!(change > 0.0 && change < 0.9, "true_change {change}");
    assert!(frames[0]["true_change"].is_null());
    assert!(stats["adapter"]["name"].is_string());
    // The linear image reads back with the right size.
    let (w, h, px) = crepuscular::image::read_pfm(&out.join("frame_0040.pfm")).unwrap();
    assert_eq!((w, h, px.len()), (64, 36, 64 * 36));
}

#[test]
fn a_bad_scene_is_reported_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("bad.toml");
    let good = std::fs::read_to_string(crepuscular::scene::builtin::builtin_path("dragon").unwrap()).unwrap();
    std::fs::write(&scene, good.replace("sigma_s = [0.25, 0.25, 0.25]", "sigma_s = [0.25, -1.0, 0.25]")).unwrap();
    let out = dir.path().join("out");
    let (ok, err) = run(crepuscular().args(["render", "--scene"]).arg(&scene).arg("--out").arg(&out));
    assert!(!ok);
    assert!(err.contains("bad.toml") && err.contains("medium.sigma_s[1]"), "{err}");
    assert!(!out.exists(), "an output directory was created for a bad scene");

    std::fs::write(&scene, good.replace("../meshes/dragon_vrip_res3.ply.gz", "../meshes/missing.ply")).unwrap();
    let (ok, err) = run(crepuscular().args(["render", "--scene"]).arg(&scene).arg("--out").arg(&out));
    assert!(!ok && err.contains("missing.ply"), "{err}");
    assert!(!out.exists());

    let (ok, err) = run(crepuscular().args(["render", "--scene", "no-such-scene"]));
    assert!(!ok && err.contains("no-such-scene"), "{err}");
}

#[cfg(target_os = "linux")]
#[test]
fn no_adapter_says_what_to_install() {
    // Metal is never available on Linux, so asking for it alone leaves no adapter.
    let dir = tempfile::tempdir().unwrap();
    let (ok, err) = run(crepuscular()
        .env("WGPU_BACKEND", "metal")
        .args(["render", "--frames", "1", "--out"])
        .arg(dir.path().join("o")));
    assert!(!ok);
    assert!(err.contains("no GPU adapter") && err.contains("mesa-vulkan-drivers"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn export_writes_world_space_objs_and_scene_json() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, err) = run(crepuscular().args(["export", "--scene", "dragon", "--frame", "30", "--out"]).arg(dir.path()));
    assert!(ok, "{err}");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("scene.json")).unwrap()).unwrap();
    let objects = doc["objects"].as_array().unwrap();
    let dragon = objects.iter().find(|o| o["name"] == "dragon").unwrap();
    let mesh = crepuscular::scene::loaders::load_mesh(&dir.path().join(dragon["file"].as_str().unwrap())).unwrap();
    assert_eq!(mesh.triangles.len() as u64, dragon["triangles"].as_u64().unwrap());
    // World space at frame 30 (t = 1 s): the dragon has moved +1.2 m in x from its rest pose.
    let scene = crepuscular::scene::builtin::resolve_scene("dragon").unwrap();
    let i = scene.objects.iter().position(|o| o.name == "dragon").unwrap();
    let want = scene.world_from_object(i, 30).transform_point3(scene.objects[i].mesh.positions[0]);
    assert!(mesh.positions[0].distance(want) < 1e-5, "{} vs {want}", mesh.positions[0]);
    assert!(Path::new(&dir.path().join("scene.json")).is_file());
}

#[test]
fn export_carries_the_directional_light_and_the_fog_box() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, err) =
        run(crepuscular().args(["export", "--scene", "sun-hall", "--frame", "10", "--out"]).arg(dir.path()));
    assert!(ok, "{err}");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("scene.json")).unwrap()).unwrap();
    let scene = crepuscular::scene::builtin::resolve_scene("sun-hall").unwrap();
    let light = &doc["light"];
    assert_eq!(light["kind"], "directional");
    let floats = |v: &serde_json::Value| -> Vec<f32> {
        v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap() as f32).collect()
    };
    assert_eq!(floats(&light["direction"]), scene.lights[0].light.direction().unwrap().to_array());
    assert_eq!(floats(&light["irradiance"]), scene.lights[0].light.intensity.to_array());
    assert!(light.get("position").is_none() && light.get("intensity").is_none());
    let fog = scene.medium.bounds.unwrap();
    assert_eq!(floats(&doc["medium"]["bounds"]["min"]), fog.min.to_array());
    assert_eq!(floats(&doc["medium"]["bounds"]["max"]), fog.max.to_array());
    // A medium filling all space says so.
    let (ok, err) = run(crepuscular().args(["export", "--scene", "dragon", "--out"]).arg(dir.path().join("d")));
    assert!(ok, "{err}");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("d/scene.json")).unwrap()).unwrap();
    assert!(doc["medium"]["bounds"].is_null());
}

#[test]
fn adaptive_check_records_differences_and_writes_overlays() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let (ok, err) = run(crepuscular()
        .args(["render", "--scene", "bunny", "--method", "adaptive", "--reuse", "inf", "--check", "--size", "96x54"])
        .args(["--frames", "4", "--start", "30", "--fallback", "2", "--out"])
        .arg(&out));
    assert!(ok, "{err}");
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("stats.json")).unwrap()).unwrap();
    assert_eq!(stats["method"], "adaptive");
    assert_eq!(stats["mask"], "exact");
    assert_eq!(stats["reuse"], "inf");
    let frames = stats["frames"].as_array().unwrap();
    // First frame full, the others reused (the fallback is off: on lavapipe masked frames may
    // measure slower than full ones): the mask must select less than everything.
    assert_eq!(frames[0]["full"], true);
    assert!(frames[1..].iter().all(|f| f["full"] == false && f["coverage"].as_f64().unwrap() < 1.0), "{frames:?}");
    // The exact mask's promise, checked against the full recompute of every frame.
    assert!(frames.iter().all(|f| f["differing_pixels"] == 0 && f["max_abs_diff"] == 0.0), "{frames:?}");
    assert_eq!(stats["differing_pixels_max"], 0);
    for k in 30..34 {
        assert!(out.join(format!("mask_{k:04}.png")).is_file());
    }
    let (ok, err) = run(crepuscular().args(["render", "--method", "adaptive", "--reuse", "0"]));
    assert!(!ok && err.contains("--reuse"), "{err}");
}
