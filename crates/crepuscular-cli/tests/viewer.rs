//! The viewer in a real window: `crepuscular view` under Xvfb (lavapipe's Vulkan draws into an
//! X11 window), driven by a script, against `crepuscular render` of the same frames.
//!
//! Without `xvfb-run` these tests FAIL (they never skip): install `xvfb` and `xauth` (CI's
//! `.ci/run` does).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

mod common;
use common::{crepuscular, run, tiny_scene};

/// `xvfb-run -a` picks a free display, but two starting at once can pick the same one: the
/// window tests take turns.
static XVFB: Mutex<()> = Mutex::new(());

/// `crepuscular` under `xvfb-run`, or a failure that says what to install.
fn viewer() -> Command {
    let found = Command::new("sh").args(["-c", "command -v xvfb-run && command -v xauth"]).output();
    assert!(
        found.map(|o| o.status.success()).unwrap_or(false),
        "xvfb-run (and xauth) are needed: the viewer test opens a real window under Xvfb. \
         Install them: apt-get install xvfb xauth (CI's .ci/run does when they are missing)"
    );
    let mut c = Command::new("xvfb-run");
    c.args(["-a", "-s", "-screen 0 1280x800x24"]).arg(env!("CARGO_BIN_EXE_crepuscular")).arg("view");
    c
}

/// Where the 3D view is in a screenshot, from the viewer's stderr line
/// `view: screenshot PATH: window WxH, 3d-view X,Y,W,H, frame K`.
#[derive(Debug)]
struct Shot {
    window: [u32; 2],
    view: [u32; 4],
    frame: u32,
}

fn shot(stderr: &str, path: &Path) -> Shot {
    let name = path.display().to_string();
    let line = stderr
        .lines()
        .find(|l| l.contains("view: screenshot") && l.contains(&name))
        .unwrap_or_else(|| panic!("no screenshot line for {name} in:\n{stderr}"));
    let nums = |after: &str, sep: char| -> Vec<u32> {
        let rest = &line[line.find(after).unwrap_or_else(|| panic!("{after} in {line}")) + after.len()..];
        let field: String = rest.chars().take_while(|c| c.is_ascii_digit() || *c == sep).collect();
        field.trim_end_matches(sep).split(sep).map(|v| v.parse().unwrap()).collect()
    };
    let w = nums(": window ", 'x');
    let v = nums("3d-view ", ',');
    let f = nums("frame ", ',');
    Shot { window: [w[0], w[1]], view: [v[0], v[1], v[2], v[3]], frame: f[0] }
}

fn png(path: &Path) -> (u32, u32, Vec<[u8; 4]>) {
    crepuscular::image::read_png(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// `[x, y, w, h]` of a `width`-wide image.
fn crop(img: &[[u8; 4]], width: u32, r: [u32; 4]) -> Vec<[u8; 4]> {
    let mut out = Vec::new();
    for y in r[1]..r[1] + r[3] {
        for x in r[0]..r[0] + r[2] {
            out.push(img[(y * width + x) as usize]);
        }
    }
    out
}

/// Mean absolute difference per channel (RGB, 8-bit levels).
fn mean_abs_diff(a: &[[u8; 4]], b: &[[u8; 4]]) -> f64 {
    assert_eq!(a.len(), b.len());
    let sum: u64 =
        a.iter().zip(b).flat_map(|(p, q)| (0..3).map(move |c| (p[c] as i32 - q[c] as i32).unsigned_abs() as u64)).sum();
    sum as f64 / (3 * a.len()) as f64
}

fn distinct(pixels: &[[u8; 4]]) -> usize {
    let mut v: Vec<[u8; 4]> = pixels.to_vec();
    v.sort();
    v.dedup();
    v.len()
}

/// The bound on the mean absolute difference between the viewer's 3D view and `render`'s PNG
/// of the same frame: the same renderer draws both, the final image is copied texture to
/// texture into the window's frame and the overlay is made by the same function on the same
/// bytes, so they should be identical (0); half an 8-bit level per channel on average leaves
/// room only for rounding in a display path, not for a wrong frame, camera or setting (a
/// one-frame shift of the dragon is several levels, a wrong exposure tens).
const VIEW_TOLERANCE: f64 = 0.5;

fn script(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("script.txt");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn the_window_shows_what_render_renders_and_a_drawn_ui() {
    let _turn = XVFB.lock().unwrap_or_else(|p| p.into_inner());
    let started = Instant::now();
    let dir = tempfile::tempdir().unwrap();
    let (plain, overlay) = (dir.path().join("plain.png"), dir.path().join("overlay.png"));
    let s = script(
        dir.path(),
        &format!(
            "frames 5\nscreenshot {}\ntoggle overlay\nframes 1\nscreenshot {}\nexit\n",
            plain.display(),
            overlay.display()
        ),
    );
    // Deterministic settings: the exact mask at one precision and no measured fallback, so
    // the frames' masks (and so the overlay) are the same in both runs.
    let settings = ["--scene", "dragon", "--size", "320x180", "--method", "adaptive", "--precision", "coarse"];
    let out = viewer().args(settings).args(["--fallback", "2", "--script"]).arg(&s).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "the viewer failed:\n{stderr}");

    let reference = dir.path().join("render");
    let (ok, err) = run(crepuscular()
        .arg("render")
        .args(settings)
        .args(["--fallback", "2", "--frames", "6", "--overlay", "--out"])
        .arg(&reference));
    assert!(ok, "{err}");

    let a = shot(&stderr, &plain);
    assert_eq!((a.view[2], a.view[3], a.frame), (320, 180, 4), "{a:?}");
    let (w, h, window) = png(&plain);
    assert_eq!([w, h], a.window);
    let (_, _, frame) = png(&reference.join("frame_0004.png"));
    let d = mean_abs_diff(&crop(&window, w, a.view), &frame);
    eprintln!("3D view vs render frame 4: mean abs diff {d:.4} levels per channel (bound {VIEW_TOLERANCE})");
    assert!(d <= VIEW_TOLERANCE, "3D view differs from render's frame 4 by {d:.3} levels per channel");

    // The overlay shot is frame 5 with its recomputed pixels in red, as render --overlay draws it.
    let b = shot(&stderr, &overlay);
    assert_eq!(b.frame, 5);
    let (_, _, window_b) = png(&overlay);
    let (_, _, mask) = png(&reference.join("mask_0005.png"));
    let (_, _, frame5) = png(&reference.join("frame_0005.png"));
    let view_b = crop(&window_b, w, b.view);
    let d = mean_abs_diff(&view_b, &mask);
    eprintln!("overlay view vs render --overlay mask 5: mean abs diff {d:.4}");
    assert!(d <= VIEW_TOLERANCE, "overlay view differs from render's mask_0005.png by {d:.3}");
    assert!(mean_abs_diff(&view_b, &frame5) > 0.5, "the overlay shot shows no overlay");

    // The panels are drawn: left of and right of the view, not uniform, and not the 3D image.
    let [x, _, vw, vh] = a.view;
    for (name, r) in [("settings", [0, 0, x.min(240), vh]), ("numbers", [x + vw, 0, (w - x - vw).min(240), vh])] {
        assert!(r[2] >= 100, "{name} panel is only {} pixels wide: {a:?}", r[2]);
        let panel = crop(&window, w, r);
        assert!(distinct(&panel) >= 16, "{name} panel looks blank ({} colours)", distinct(&panel));
        let same_place = crop(&frame, 320, [0, 0, r[2].min(320), vh]);
        let panel_part = crop(&window, w, [r[0], 0, r[2].min(320), vh]);
        let d = mean_abs_diff(&panel_part, &same_place);
        assert!(d > 5.0, "{name} panel looks like the 3D image ({d:.2})");
    }
    assert!(stderr.contains("mean frame time"), "no timing summary:\n{stderr}");
    assert!(started.elapsed() < Duration::from_secs(120), "took {:?}", started.elapsed());
}

#[test]
fn a_broken_reload_a_missing_file_and_an_impossible_setting_keep_the_last_good_scene() {
    let _turn = XVFB.lock().unwrap_or_else(|p| p.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let scene = tiny_scene(dir.path(), "boxes.toml", "boxes", &["floor", "shelf"]);
    let good = std::fs::read_to_string(&scene).unwrap();
    let (before, after, go) = (dir.path().join("before.png"), dir.path().join("after.png"), dir.path().join("go"));
    let s = script(
        dir.path(),
        &format!(
            "frames 3\nscreenshot {}\nopen {}\nset scatter-scale 3\nwait-for {}\nreload\nframes 2\nscreenshot {}\nexit\n",
            before.display(),
            dir.path().join("missing.toml").display(),
            go.display(),
            after.display()
        ),
    );
    let settings = ["--size", "64x36", "--method", "hybrid"];
    let mut child = viewer()
        .arg("--scene")
        .arg(&scene)
        .args(settings)
        .arg("--script")
        .arg(&s)
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    while !before.exists() {
        assert!(Instant::now() < deadline, "no first screenshot within 60 s");
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
            panic!("the viewer exited early ({status}):\n{err}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    // Break the scene file while the viewer runs, then let the script reload it.
    std::fs::write(&scene, good.replace("sigma_s = [0.1, 0.1, 0.1]", "sigma_s = [0.1, -1.0, 0.1]")).unwrap();
    std::fs::write(&go, "").unwrap();
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "a bad scene must not end the viewer:\n{stderr}");
    assert!(stderr.contains("missing.toml") && stderr.contains("failed"), "no message for the missing file:\n{stderr}");
    assert!(
        stderr.contains("settings not applied") && stderr.contains("scatter scale must be 1, 2 or 4"),
        "no message for the impossible setting:\n{stderr}"
    );
    assert!(
        stderr.contains("reload of") && stderr.contains("medium.sigma_s[1]") && stderr.contains("last good scene"),
        "no message for the broken reload:\n{stderr}"
    );
    // Still the good scene: the same image as render of the good file.
    std::fs::write(&scene, &good).unwrap();
    let reference = dir.path().join("render");
    let (ok, err) = run(crepuscular()
        .args(["render", "--scene"])
        .arg(&scene)
        .args(settings)
        .args(["--frames", "5", "--out"])
        .arg(&reference));
    assert!(ok, "{err}");
    let a = shot(&stderr, &after);
    let (w, _, window) = png(&after);
    let (_, _, frame) = png(&reference.join(format!("frame_{:04}.png", a.frame)));
    let d = mean_abs_diff(&crop(&window, w, a.view), &frame);
    assert!(d <= VIEW_TOLERANCE, "after the failed reload the view differs from the good scene by {d:.3}");
}

#[test]
fn without_a_display_the_viewer_says_what_to_do() {
    let (ok, err) = run(crepuscular()
        .args(["view", "--scene", "dragon", "--frames", "1", "--exit"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY"));
    assert!(!ok);
    assert!(err.contains("xvfb-run"), "{err}");
}

#[test]
fn scripts_are_checked_before_a_window_opens() {
    let dir = tempfile::tempdir().unwrap();
    let s = script(dir.path(), "frames 2\nfly to the moon\n");
    let (ok, err) = run(crepuscular().args(["view", "--script"]).arg(&s).env_remove("DISPLAY"));
    assert!(!ok && err.contains("line 2") && err.contains("fly to the moon"), "{err}");
    let (ok, err) = run(crepuscular().args(["view", "--screenshot", "x.png"]));
    assert!(!ok && err.contains("--frames"), "{err}");
    let out = crepuscular().args(["view", "--help-script"]).output().unwrap();
    assert!(out.status.success() && String::from_utf8_lossy(&out.stdout).contains("wait-for"));
}

// ---- Issue 24: the window's size, scripts, settings, the watched file ------------------------

/// Runs the viewer to its end, or kills it after `limit` (a window left open): its exit
/// status (`None` when it had to be killed) and its stderr.
fn run_for(cmd: &mut Command, limit: Duration) -> (Option<std::process::ExitStatus>, String) {
    let mut child = cmd.stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    let mut pipe = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut pipe, &mut s);
        s
    });
    let deadline = Instant::now() + limit;
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break Some(status);
        }
        if Instant::now() > deadline {
            // Killing xvfb-run alone would leave its children (Xvfb, the viewer) running:
            // they go first, by their parent's pid.
            let _ = Command::new("pkill").args(["-KILL", "-P", &child.id().to_string()]).status();
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    (status, reader.join().unwrap())
}

#[test]
fn a_window_wider_than_the_adapter_allows_is_refused_by_name() {
    let _turn = XVFB.lock().unwrap_or_else(|p| p.into_inner());
    // 15900 px of view plus the two panels is a 16,444 px window: past lavapipe's 16384
    // (max_texture_dimension_2d). Used to panic in Surface::configure (exit 101).
    let (status, stderr) = run_for(
        viewer().args(["--scene", "dragon", "--size", "15900x36", "--frames", "1", "--exit"]),
        Duration::from_secs(120),
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(status.and_then(|s| s.code()), Some(2), "{stderr}");
    assert!(stderr.contains("15900x36") && stderr.contains("16444x560"), "{stderr}");
    assert!(stderr.contains("max_texture_dimension_2d") && stderr.contains("16384"), "{stderr}");
    // The largest view width that fits is named: 16384 minus the panels' 544 px.
    assert!(stderr.contains("15840"), "{stderr}");
}

#[test]
fn a_screenshot_before_any_frames_shows_the_first_frame() {
    let _turn = XVFB.lock().unwrap_or_else(|p| p.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let first = dir.path().join("first.png");
    let s = script(dir.path(), &format!("screenshot {}\nexit\n", first.display()));
    let settings = ["--scene", "dragon", "--size", "320x180", "--method", "hybrid"];
    let (status, stderr) = run_for(viewer().args(settings).arg("--script").arg(&s), Duration::from_secs(120));
    assert!(status.is_some_and(|s| s.success()), "{status:?}:\n{stderr}");
    // Used to write the never-drawn frame (all black) and report the view at 0,0.
    let a = shot(&stderr, &first);
    assert_eq!((a.view[2], a.view[3], a.frame), (320, 180, 0), "{a:?}");
    assert!(a.view[0] > 0, "the view's rectangle is that of no drawn frame: {a:?}");
    let reference = dir.path().join("render");
    let (ok, err) = run(crepuscular().arg("render").args(settings).args(["--frames", "1", "--out"]).arg(&reference));
    assert!(ok, "{err}");
    let (w, _, window) = png(&first);
    let (_, _, frame) = png(&reference.join("frame_0000.png"));
    let d = mean_abs_diff(&crop(&window, w, a.view), &frame);
    assert!(d <= VIEW_TOLERANCE, "the first screenshot differs from render's frame 0 by {d:.3} levels per channel");
}

#[test]
fn out_of_range_exposure_and_march_step_are_refused_by_name_and_exit_ends_a_script() {
    let _turn = XVFB.lock().unwrap_or_else(|p| p.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let after = dir.path().join("after.png");
    // No `exit` line: `--exit` closes the window once the script is done (it used to be
    // ignored with --script, and the window stayed open).
    let s = script(
        dir.path(),
        &format!("set exposure 0\nset exposure -1\nset march-step 0\nframes 2\nscreenshot {}\n", after.display()),
    );
    let settings = ["--scene", "dragon", "--size", "64x36", "--method", "hybrid"];
    let (status, stderr) =
        run_for(viewer().args(settings).arg("--script").arg(&s).arg("--exit"), Duration::from_secs(120));
    assert!(status.is_some(), "--exit with --script left the window open:\n{stderr}");
    assert!(status.unwrap().success(), "{stderr}");
    // Each refusal named, with the value and the accepted range (exposure 0 and -1 gave a
    // black view without a word; march-step 0 was clamped to 0.005 m silently).
    for value in ["0", "-1"] {
        let line = format!("exposure must be in [1e-6, 1e6], not {value}");
        assert!(stderr.contains(&line), "no `{line}` in:\n{stderr}");
    }
    assert!(stderr.contains("march step must be in [0.005, 10] m, not 0"), "{stderr}");
    assert_eq!(stderr.matches("settings not applied").count(), 3, "{stderr}");
    // The previous values kept: the view is render's frame 1 at the scene's own settings.
    let reference = dir.path().join("render");
    let (ok, err) = run(crepuscular().arg("render").args(settings).args(["--frames", "2", "--out"]).arg(&reference));
    assert!(ok, "{err}");
    let a = shot(&stderr, &after);
    assert_eq!(a.frame, 1);
    let (w, _, window) = png(&after);
    let (_, _, frame) = png(&reference.join("frame_0001.png"));
    let d = mean_abs_diff(&crop(&window, w, a.view), &frame);
    assert!(d <= VIEW_TOLERANCE, "after the refused settings the view differs from frame 1 by {d:.3}");
}

#[test]
fn a_deleted_scene_file_is_reported() {
    let _turn = XVFB.lock().unwrap_or_else(|p| p.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let scene = tiny_scene(dir.path(), "boxes.toml", "boxes", &["floor"]);
    let (shown, go) = (dir.path().join("shown.png"), dir.path().join("go"));
    let s = script(dir.path(), &format!("frames 1\nscreenshot {}\nwait-for {}\nexit\n", shown.display(), go.display()));
    let mut child = viewer()
        .arg("--scene")
        .arg(&scene)
        .args(["--size", "64x36", "--method", "hybrid", "--script"])
        .arg(&s)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // stderr as it comes, to see the report while the viewer still runs.
    let seen = std::sync::Arc::new(Mutex::new(String::new()));
    let mut pipe = child.stderr.take().unwrap();
    let sink = seen.clone();
    let reader = std::thread::spawn(move || {
        let mut buf = [0u8; 4096];
        while let Ok(n) = std::io::Read::read(&mut pipe, &mut buf) {
            if n == 0 {
                break;
            }
            sink.lock().unwrap().push_str(&String::from_utf8_lossy(&buf[..n]));
        }
    });
    common::wait_for_file(&mut child, &shown, Duration::from_secs(60));
    std::fs::remove_file(&scene).unwrap();
    // The file is looked at every half second while the script waits: 20 s is room for a
    // loaded machine, not a timing the test depends on.
    let deadline = Instant::now() + Duration::from_secs(20);
    while !seen.lock().unwrap().contains("is gone") && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(50));
    }
    std::fs::write(&go, "").unwrap();
    let status = child.wait().unwrap();
    reader.join().unwrap();
    let stderr = seen.lock().unwrap().clone();
    assert!(status.success(), "{stderr}");
    let name = scene.display().to_string();
    assert!(
        stderr.lines().any(|l| l.contains(&name) && l.contains("is gone") && l.contains("last loaded scene")),
        "no report of the deleted scene file:\n{stderr}"
    );
}
