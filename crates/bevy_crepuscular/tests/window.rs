//! The `shafts` example in a real window under Xvfb (lavapipe in CI): a Bevy app with a window,
//! Bevy's default 4x MSAA and the plugin draws its frames, saves a screenshot and quits; the
//! plugin's statistics say it drew through the window's camera, and the screenshot holds the
//! shafts: brighter than the same frame without fog (`--no-fog`) wherever there is air.
//!
//! Needs `xvfb-run` (README, set-up; CI installs it) and the example built (`cargo test`
//! builds examples; alone: `cargo build --release -p bevy_crepuscular --example shafts`).
//! Without either the test fails, saying which: it never skips.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn example() -> PathBuf {
    // target/<profile>/deps/window-HASH → target/<profile>/examples/shafts
    let exe = std::env::current_exe().unwrap();
    exe.parent().and_then(|d| d.parent()).unwrap().join("examples").join("shafts")
}

#[test]
fn the_shafts_example_draws_through_the_plugin_in_a_window() {
    let shafts = example();
    assert!(
        shafts.is_file(),
        "{} is not built: `cargo test` builds it, or `cargo build --release -p bevy_crepuscular --example shafts`",
        shafts.display()
    );
    let have_xvfb = Command::new("sh").args(["-c", "command -v xvfb-run"]).output().is_ok_and(|o| o.status.success());
    assert!(have_xvfb, "xvfb-run is missing: apt-get install -y xvfb xauth (README, set-up)");
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (320u32, 180u32);
    let (fog, fog_out) = screenshot(&shafts, &dir.path().join("fog.png"), w, h, &[]);
    let (clear, _) = screenshot(&shafts, &dir.path().join("clear.png"), w, h, &["--no-fog"]);
    // The plugin's statistics for the window's camera: frames drawn, a recording number past
    // the first frames (ours ran every frame, not once).
    let drew = fog_out.lines().find(|l| l.starts_with("crepuscular drew frame")).unwrap_or_else(|| {
        panic!("no statistics from the plugin:\n{fog_out}");
    });
    let frame: u64 = drew.split_whitespace().nth(3).and_then(|n| n.parse().ok()).expect("a frame number");
    assert!(frame >= 20, "the plugin drew only {frame} frames of 34: {drew}");
    // The fog is what the plugin adds: the air in the spot's cone and the sun's shafts make most
    // of the frame brighter than the same frame without fog (the surfaces behind it a little
    // darker, seen through the medium). Measured: 31,900 of 57,600 pixels brighter by more
    // than 2 levels; mean 36.4 of 255 with the fog, 33.4 without.
    let mean = |px: &[[u8; 4]]| {
        px.iter().map(|p| (p[0] as f64 + p[1] as f64 + p[2] as f64) / 3.0).sum::<f64>() / px.len() as f64
    };
    let (with, without) = (mean(&fog), mean(&clear));
    let brighter = fog
        .iter()
        .zip(&clear)
        .filter(|(a, b)| a[0] as u32 + a[1] as u32 + a[2] as u32 > b[0] as u32 + b[1] as u32 + b[2] as u32 + 6)
        .count();
    eprintln!("screenshots {w}x{h}: mean {with:.1} of 255 with the fog, {without:.1} without; {brighter} of {} pixels brighter by more than 2 levels", fog.len());
    assert!(with > without, "the fog darkens the frame: mean {with:.1} against {without:.1} without it");
    assert!(brighter > fog.len() / 3, "only {brighter} of {} pixels are brighter with the fog", fog.len());
}

/// Runs the example under Xvfb at `w`×`h` with `extra` arguments, saving `shot`: its pixels and
/// its standard output.
fn screenshot(shafts: &Path, shot: &Path, w: u32, h: u32, extra: &[&str]) -> (Vec<[u8; 4]>, String) {
    let mut child = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1024x768x24"])
        .arg(shafts)
        .args(["--size", &format!("{w}x{h}"), "--frames", "24", "--screenshot"])
        .arg(shot)
        .args(extra)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("starting xvfb-run");
    // Measured about 25 s on lavapipe with two cores; the limit is for a hung window only.
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(300) {
            let _ = child.kill();
            panic!("the example did not quit within 300 s");
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "the example {extra:?} failed:\n{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    let (sw, sh, px) = crepuscular::image::read_png(shot).expect("the screenshot");
    assert_eq!((sw, sh), (w, h), "the screenshot is the window's size");
    (px, stdout)
}
