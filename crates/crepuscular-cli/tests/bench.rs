//! `crepuscular bench` end to end: bench.json with the key names of README.md, "Command line" and sane values,
//! bench.md with the Table 6.1 layout, a decodable chart; an unknown method fails and writes
//! nothing.

mod common;

use common::{crepuscular, tiny_scene};

#[test]
fn bench_writes_json_table_and_chart() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bench");
    let output = crepuscular()
        .args([
            "bench",
            "--scenes",
            "dragon",
            "--methods",
            "naive,hybrid,adaptive-exact",
            "--scales",
            "1",
            "--size",
            "64x36",
            "--frames",
            "4",
            "--warmup",
            "1",
            "--out",
        ])
        .arg(&out)
        .output()
        .expect("running crepuscular");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");

    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("bench.json")).unwrap()).unwrap();
    assert!(json["adapter"]["name"].is_string() && json["adapter"]["backend"].is_string(), "{}", json["adapter"]);
    assert_eq!(json["size"], serde_json::json!([64, 36]));
    assert_eq!(json["frames"], 4);
    assert_eq!(json["warmup"], 1);
    let results = json["results"].as_array().unwrap();
    assert_eq!(results.len(), 3, "{results:?}");
    let keys = [
        "scene",
        "method",
        "mask",
        "reuse",
        "scatter_scale",
        "frame_ms_median",
        "frame_ms_mean",
        "frame_ms_p95",
        "fps",
        "coverage_mean",
        "true_change_mean",
        "passes_ms",
        "differing_pixels_max",
        "max_abs_diff",
        "full_frames",
        "ideal_ms",
        "actual_over_ideal",
    ];
    for r in results {
        for k in keys {
            assert!(r.get(k).is_some(), "missing key {k} in {r}");
        }
        assert_eq!(r["scene"], "dragon");
        assert_eq!(r["scatter_scale"], 1);
        let fps = r["fps"].as_f64().unwrap();
        let median = r["frame_ms_median"].as_f64().unwrap();
        assert!(fps > 0.0 && (fps * median - 1000.0).abs() < 1e-6, "{r}");
        assert!(r["frame_ms_p95"].as_f64().unwrap() >= median, "{r}");
        let coverage = r["coverage_mean"].as_f64().unwrap();
        assert!(coverage > 0.0 && coverage <= 1.0, "{r}");
        assert!(r["passes_ms"].is_object(), "{r}");
    }
    let row = |m: &str| results.iter().find(|r| r["method"] == m).unwrap_or_else(|| panic!("no {m} row"));
    let (naive, hybrid, adaptive) = (row("naive"), row("hybrid"), row("adaptive"));
    for r in [naive, hybrid] {
        assert!(r["mask"].is_null() && r["reuse"].is_null(), "{r}");
        assert_eq!(r["coverage_mean"], 1.0, "{r}");
        assert_eq!(r["full_frames"], 4, "{r}");
        assert!(r["ideal_ms"].is_null() && r["actual_over_ideal"].is_null(), "{r}");
        assert!(r["differing_pixels_max"].is_null() && r["true_change_mean"].is_null(), "{r}");
    }
    assert_eq!(adaptive["mask"], "exact");
    assert_eq!(adaptive["reuse"], 3);
    // The exact mask reuses bit-exactly.
    assert_eq!(adaptive["differing_pixels_max"], 0, "{adaptive}");
    assert_eq!(adaptive["max_abs_diff"], 0.0, "{adaptive}");
    // Frame 0 (history reset after warm-up) and frame 3 (N = 3) are full recomputes.
    assert!(adaptive["full_frames"].as_u64().unwrap() >= 2, "{adaptive}");
    let change = adaptive["true_change_mean"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&change), "{adaptive}");
    // The limit of docs/BENCHMARKS.md, "Adaptive against hybrid": needs per-pass timestamps, which lavapipe has.
    let ideal = adaptive["ideal_ms"].as_f64().unwrap();
    assert!(ideal > 0.0, "{adaptive}");
    assert!(
        (adaptive["actual_over_ideal"].as_f64().unwrap() - adaptive["frame_ms_median"].as_f64().unwrap() / ideal).abs()
            < 1e-9
    );
    assert!(hybrid["passes_ms"]["scatter"].as_f64().unwrap() > 0.0, "{hybrid}");

    let md = std::fs::read_to_string(out.join("bench.md")).unwrap();
    assert!(md.contains("| scene | scale | hybrid fps |"), "{md}");
    let dragon_row = md.lines().find(|l| l.starts_with("| dragon | 1 |") && l.contains("adaptive-exact")).unwrap();
    assert!(dragon_row.contains("1.31×"), "{dragon_row}");
    assert!(md.contains("frame-time ratio in one run on one adapter"), "{md}");
    assert!(md.contains("## Hybrid against naive"), "{md}");

    let (w, h, px) = crepuscular::image::read_png(&out.join("bench.png")).unwrap();
    assert!((400..=4000).contains(&w) && (200..=4000).contains(&h), "{w}x{h}");
    // Not blank: bars in more than two colours.
    let mut colours: Vec<[u8; 4]> = px.clone();
    colours.sort();
    colours.dedup();
    assert!(colours.len() > 3, "{colours:?}");
    // Only the outputs, no temporary files left behind.
    let mut names: Vec<String> =
        std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    assert_eq!(names, ["bench.json", "bench.md", "bench.png"]);
}

#[test]
fn interleaved_cells_each_time_every_frame_and_reuse_bit_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bench");
    let output = crepuscular()
        .args(["bench", "--interleave", "--scenes", "dragon", "--methods", "hybrid,adaptive-exact-inf", "--scales"])
        .args(["1", "--size", "64x36", "--frames", "5", "--warmup", "1", "--out"])
        .arg(&out)
        .output()
        .expect("running crepuscular");
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("bench.json")).unwrap()).unwrap();
    let results = json["results"].as_array().unwrap();
    assert_eq!(results.len(), 2, "{results:?}");
    for r in results {
        assert_eq!(r["frames"], 5, "{r}");
        // The mean counts every timed frame: it lies between the fastest frame and five times
        // the median (the other four frames are at least 0 ms).
        let (mean, median) = (r["frame_ms_mean"].as_f64().unwrap(), r["frame_ms_median"].as_f64().unwrap());
        assert!(mean > 0.0 && mean <= 5.0 * median, "{r}");
    }
    let adaptive = results.iter().find(|r| r["method"] == "adaptive").unwrap();
    // Interleaving gives every cell its own renderer: the adaptive one keeps its history
    // between its frames and reuses bit-exactly (a renderer shared with hybrid would not).
    assert_eq!(adaptive["differing_pixels_max"], 0, "{adaptive}");
    assert!(adaptive["full_frames"].as_u64().unwrap() < 5, "{adaptive}");
}

#[test]
fn unknown_method_or_scene_fails_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bench");
    let output = crepuscular()
        .args(["bench", "--scenes", "dragon", "--methods", "hybrid,warp-drive", "--size", "64x36", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success());
    assert!(stderr.contains("warp-drive") && stderr.contains("adaptive-exact"), "{stderr}");
    assert!(!out.join("bench.json").exists() && !out.exists());

    let output = crepuscular()
        .args(["bench", "--scenes", "dragon,no-such-scene", "--size", "64x36", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success());
    assert!(stderr.contains("no-such-scene") && stderr.contains("donuts-dragon"), "{stderr}");
    assert!(!out.exists());
}

/// `bench --pareto` end to end at a tiny size: every configuration of the sweep measured
/// against the reference, a Pareto front that is a real front, the table and the chart.
#[test]
fn pareto_writes_rows_front_table_and_chart() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pareto");
    let output = crepuscular()
        .args(["bench", "--pareto", "--scenes", "buddha", "--size", "48x27", "--frames", "2", "--warmup", "0", "--out"])
        .arg(&out)
        .output()
        .expect("running crepuscular");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("pareto.json")).unwrap()).unwrap();
    let convergence = json["references"][0]["convergence"].as_f64().unwrap();
    // The reference's own step/8 error: small, but a real comparison (not the reference itself).
    assert!(convergence > 0.0 && convergence < 0.01, "{convergence}");
    let rows = json["results"].as_array().unwrap();
    let families: std::collections::BTreeSet<&str> = rows.iter().map(|r| r["family"].as_str().unwrap()).collect();
    for f in [
        "naive",
        "hybrid",
        "adaptive-exact-inf",
        "adaptive-exact-inf hybrid",
        "analytic",
        "analytic box",
        "raymarch",
        "naive ×2",
        "naive ×4",
        "raymarch ×2",
        "raymarch ×4",
        "froxel 16 px",
        "froxel 8 px",
        "froxel 4 px",
        "froxel 16 px history 0.9",
        "froxel 8 px history 0.9",
    ] {
        assert!(families.contains(f), "{f} missing: {families:?}");
    }
    let point =
        |r: &serde_json::Value| (r["frame_ms_median"].as_f64().unwrap(), r["lsctr_error_mean"].as_f64().unwrap());
    for r in rows {
        let (ms, e) = point(r);
        // Finite and non-zero (at 48x27 the coarsest froxel grid, 3x2 columns, is off by more
        // than 100 %, so no tighter bound holds for every configuration).
        assert!(ms > 0.0 && e > 0.0 && e.is_finite(), "{r}");
        // Pareto: marked exactly when no other row is both faster and more accurate.
        let beaten = rows.iter().any(|o| {
            let (om, oe) = point(o);
            om <= ms && oe <= e && (om < ms || oe < e)
        });
        assert_eq!(r["pareto"].as_bool().unwrap(), !beaten, "{r}");
    }
    // The knob matters: the coarsest froxel grid is far worse than the finest raymarch.
    let error = |family: &str, knob: &str| {
        rows.iter().find(|r| r["family"] == family && r["knob"] == knob).map(|r| point(r).1).unwrap()
    };
    assert!(error("froxel 16 px", "32 slices") > 2.0 * error("raymarch", "256 steps"));
    let md = std::fs::read_to_string(out.join("pareto.md")).unwrap();
    assert!(md.contains("### buddha") && md.contains("★") && md.contains("Temporal artefacts"), "{md}");
    // Analytic against hybrid at equal or lower error: one line per analytic configuration
    // (hard and box filters, each at three scales), naming the cheapest hybrid configuration at
    // most as far off (or, if none is, the most accurate).
    let analytic_lines: Vec<&str> = md.lines().filter(|l| l.starts_with("| buddha | analytic")).collect();
    assert_eq!(analytic_lines.len(), 6, "{md}");
    assert_eq!(analytic_lines.iter().filter(|l| l.starts_with("| buddha | analytic box, scale ")).count(), 3, "{md}");
    for l in analytic_lines {
        assert!(l.contains("| hybrid") || l.contains("the most accurate: hybrid"), "{l}");
    }
    let (w, h, px) = crepuscular::image::read_png(&out.join("pareto-buddha.png")).unwrap();
    assert!(w >= 800 && h >= 600, "{w}x{h}");
    let mut colours = px;
    colours.sort();
    colours.dedup();
    assert!(colours.len() > 6, "a blank chart");
    let mut names: Vec<String> =
        std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    assert_eq!(names, ["pareto-buddha.png", "pareto.json", "pareto.md"]);
}

// ---- Issue 24: methods a scene does not support --------------------------------------------

/// A tiny scene of boxes whose medium is a fog box (`medium.bounds`), the point light at
/// `light` (inside the box or not).
fn fog_box_scene(dir: &std::path::Path, name: &str, light: &str) -> std::path::PathBuf {
    let path = tiny_scene(dir, &format!("{name}.toml"), name, &["floor"]);
    let text = std::fs::read_to_string(&path).unwrap();
    let text = text
        .replace(
            "sigma_s = [0.1, 0.1, 0.1]\n",
            "sigma_s = [0.1, 0.1, 0.1]\nbounds = { min = [-3.0, -1.0, -3.0], max = [3.0, 3.0, 3.0] }\n",
        )
        .replace("position = [0.0, 2.5, 0.0]", &format!("position = {light}"));
    assert!(text.contains("bounds = ") && text.contains(light), "{text}");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn pareto_on_a_fog_box_says_which_methods_it_skipped_and_why() {
    let dir = tempfile::tempdir().unwrap();
    let scene = fog_box_scene(dir.path(), "fog", "[0.0, 2.5, 0.0]");
    let out = dir.path().join("pareto");
    let output = crepuscular()
        .args(["bench", "--pareto", "--temporal-only", "--scenes"])
        .arg(&scene)
        .args(["--size", "32x18", "--frames", "1", "--warmup", "0", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    // froxel takes no fog box: its rows (with and without history) used to vanish without a note.
    let why = "does not support directional lights or fog boxes";
    for family in ["froxel 16 px", "froxel 8 px", "froxel 16 px history 0.9", "froxel 8 px history 0.9"] {
        let line = format!("fog: skipped {family} (");
        assert!(stderr.lines().any(|l| l.contains(&line) && l.contains(why)), "no `{line}` in:\n{stderr}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("pareto.json")).unwrap()).unwrap();
    let skipped = json["skipped"].as_array().unwrap_or_else(|| panic!("no `skipped` in pareto.json: {json}"));
    let families: Vec<&str> = skipped.iter().map(|s| s["family"].as_str().unwrap()).collect();
    // The temporal sweep has the engines' two temporal grids and their twins: four skipped.
    assert_eq!(
        families,
        ["froxel 16 px", "froxel 8 px", "froxel 16 px history 0.9", "froxel 8 px history 0.9"],
        "{json}"
    );
    assert!(skipped.iter().all(|s| s["scene"] == "fog" && s["reason"].as_str().unwrap().contains(why)), "{json}");
    let rows = json["results"].as_array().unwrap();
    assert!(!rows.is_empty() && rows.iter().all(|r| !r["family"].as_str().unwrap().starts_with("froxel")));
    let md = std::fs::read_to_string(out.join("pareto.md")).unwrap();
    assert!(md.lines().any(|l| l.contains("Skipped") && l.contains("froxel") && l.contains(why)), "{md}");
}

#[test]
fn a_method_a_scene_does_not_support_is_refused_before_any_cell_runs() {
    let dir = tempfile::tempdir().unwrap();
    let inside = fog_box_scene(dir.path(), "fog-inside", "[0.0, 2.5, 0.0]");
    let outside = fog_box_scene(dir.path(), "fog-outside", "[0.0, 5.0, 0.0]");
    let out = dir.path().join("bench");
    let scenes = format!("dragon,{},{}", inside.display(), outside.display());
    let started = std::time::Instant::now();
    let output = crepuscular()
        .args(["bench", "--scenes", &scenes, "--methods", "naive,froxel,analytic", "--scales", "1"])
        .args(["--size", "32x18", "--frames", "1", "--warmup", "0", "--no-check", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success(), "{stderr}");
    // Every unsupported pair named at once (it used to fail at the first of them, after the
    // dragon cells had run and written bench.partial.json).
    for pair in ["fog-inside × froxel", "fog-outside × froxel", "fog-outside × analytic"] {
        assert!(stderr.contains(pair), "no `{pair}` in:\n{stderr}");
    }
    assert!(!stderr.contains("fog-inside × analytic") && !stderr.contains("dragon ×"), "{stderr}");
    assert!(stderr.contains("does not support directional lights or fog boxes"), "{stderr}");
    assert!(stderr.contains("needs a point or spot light inside the fog box"), "{stderr}");
    assert!(!out.exists(), "the bench wrote {:?}", std::fs::read_dir(&out).map(|d| d.count()));
    // Refused before the GPU is touched for a cell: well under a cell's set-up (seconds).
    eprintln!("refused in {:?}", started.elapsed());
}

#[test]
fn antialias_writes_a_row_per_scene_and_factor_with_its_passes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("aa");
    let output = crepuscular()
        .args([
            "bench",
            "--antialias",
            "1,2",
            "--scenes",
            "dragon",
            "--size",
            "64x36",
            "--frames",
            "2",
            "--warmup",
            "0",
        ])
        .arg("--out")
        .arg(&out)
        .output()
        .expect("running crepuscular");
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("antialias.json")).unwrap()).unwrap();
    let rows = json["results"].as_array().unwrap();
    assert_eq!(rows.len(), 2, "{json}");
    assert_eq!((rows[0]["factor"].as_u64(), rows[1]["factor"].as_u64()), (Some(1), Some(2)));
    assert_eq!(rows[0]["vs_first"], 1.0);
    let pass = |row: &serde_json::Value, name: &str| {
        row["passes_ms"].as_array().unwrap().iter().find(|p| p[0] == name).map(|p| p[1].clone()).unwrap()
    };
    // One sample records none of the antialiasing's passes; 2×2 records its samples' surface
    // pass (where the adapter times passes at all: lavapipe does).
    assert!(pass(&rows[0], "surface samples").is_null(), "{json}");
    if pass(&rows[1], "surface").is_number() {
        assert!(pass(&rows[1], "surface samples").is_number(), "{json}");
    }
    let md = std::fs::read_to_string(out.join("antialias.md")).unwrap();
    assert!(md.contains("| dragon | 2×2 |"), "{md}");
    // A factor out of range is refused before anything is written.
    let bad = crepuscular().args(["bench", "--antialias", "9", "--out"]).arg(dir.path().join("bad")).output().unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--antialias: 9 samples per pixel side; 1 to 8"));
    assert!(!dir.path().join("bad").exists());
}
