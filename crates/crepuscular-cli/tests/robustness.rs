//! Issue 9, the command line: no panic or abort on odd input or closed pipes, frame indices
//! that cannot wrap, output directories that hold one run's outputs (locked, cleaned, marked
//! complete or not), safe default paths and printed names, and messages that name the problem.

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

mod common;
use common::{closed_pipe, crepuscular, names, run, stats, tiny_scene, wait_for_file};

/// A tiny, quick render into `out` (the arguments any test adds come after).
fn tiny_render(out: &Path) -> Command {
    let mut cmd = crepuscular();
    cmd.args(["render", "--size", "32x18", "--frames", "1", "--out"]).arg(out);
    cmd
}

// ---- 1. Closed pipes, huge frame counts -------------------------------------------------

#[test]
fn a_closed_stdout_ends_quietly() {
    // `crepuscular scenes | true`: the reader is gone before the first line.
    let out = crepuscular().arg("scenes").stdout(closed_pipe()).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.is_empty(), "{stderr}");
}

#[test]
fn a_closed_stderr_neither_panics_nor_stops_the_render() {
    // `render 2>&1 | head -1`: stdout and stderr both a pipe whose reader has gone.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let pipe = closed_pipe();
    let status =
        tiny_render(&out).stdout(pipe.try_clone().unwrap()).stderr(pipe).status().expect("running crepuscular");
    // A panic exits 101; the messages are lost, the frames are not.
    assert_eq!(status.code(), Some(0));
    assert!(out.join("frame_0000.png").is_file());
    assert_eq!(stats(&out)["complete"], true);

    // An error with nowhere to print it still exits 1, not 101.
    let status = crepuscular()
        .args(["render", "--scene", "no-such-scene"])
        .stderr(closed_pipe())
        .status()
        .expect("running crepuscular");
    assert_eq!(status.code(), Some(1));
}

#[test]
fn a_huge_frame_count_streams_and_an_interrupted_run_is_marked_incomplete() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    // Used to abort at once: "memory allocation of 515396075400 bytes failed".
    let mut child = crepuscular()
        .args(["render", "--size", "32x18", "--frames", "4294967295", "--out"])
        .arg(&out)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for_file(&mut child, &out.join("frame_0002.png"), Duration::from_secs(300));
    child.kill().unwrap();
    child.wait().unwrap();
    let s = stats(&out);
    assert_eq!(s["complete"], false, "{s}");
    assert_eq!(s["frames_requested"], 4294967295u32);

    // The next, shorter run into the same directory replaces the killed run's outputs: its
    // frames past this run's count and its stats.json are gone, the stale lock is taken over.
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let (ok, err) = run(&mut tiny_render(&out));
    assert!(ok, "{err}");
    assert_eq!(names(&out), ["frame_0000.png", "notes.txt", "stats.json"]);
    let s = stats(&out);
    assert_eq!(s["complete"], true, "{s}");
    assert_eq!(s["frames"].as_array().unwrap().len(), 1);
}

// ---- 2. Frame indices ----------------------------------------------------------------------

#[test]
fn frame_indices_never_wrap() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    // The last index there is: rendered (frame k is at time k / fps, past the timeline too).
    let (ok, err) = run(tiny_render(&out).args(["--start", "4294967295"]));
    assert!(ok, "{err}");
    assert!(out.join("frame_4294967295.png").is_file(), "{:?}", names(&out));
    assert_eq!(stats(&out)["frames"][0]["index"], 4294967295u32);

    // One past it: a named error, nothing written (used to wrap and write nothing, "wrote 1 frames").
    let out2 = dir.path().join("out2");
    let (ok, err) = run(crepuscular()
        .args(["render", "--size", "32x18", "--start", "4294967295", "--frames", "2", "--out"])
        .arg(&out2));
    assert!(!ok);
    assert!(err.contains("--start 4294967295 --frames 2") && err.contains("4294967296"), "{err}");
    assert!(!err.contains("wrote"), "{err}");
    assert!(!out2.exists());
}

// ---- 3. Output directories -------------------------------------------------------------

#[test]
fn a_second_run_into_a_locked_directory_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("frame_0000.png"), "the holder's frame").unwrap();
    // This test process plays the run in progress.
    let mut lock = std::fs::File::create(out.join(".crepuscular.lock")).unwrap();
    lock.lock().unwrap();
    writeln!(lock, "{}", std::process::id()).unwrap();

    let (ok, err) = run(&mut tiny_render(&out));
    assert!(!ok);
    assert!(err.contains(&out.display().to_string()), "{err}");
    assert!(err.contains(&format!("pid {}", std::process::id())) && err.contains("in use"), "{err}");
    // The holder's outputs are untouched.
    assert_eq!(std::fs::read_to_string(out.join("frame_0000.png")).unwrap(), "the holder's frame");

    let (ok, err) = run(crepuscular()
        .args(["bench", "--scenes", "dragon", "--methods", "naive", "--scales", "1", "--size", "32x18"])
        .args(["--frames", "1", "--warmup", "0", "--no-check", "--out"])
        .arg(&out));
    assert!(!ok);
    assert!(err.contains("in use") && err.contains(&format!("pid {}", std::process::id())), "{err}");
    assert!(!out.join("bench.partial.json").exists() && !out.join("bench.json").exists());

    // Released: the next run goes ahead, and takes its lock file away when done.
    drop(lock);
    let (ok, err) = run(&mut tiny_render(&out));
    assert!(ok, "{err}");
    assert_eq!(names(&out), ["frame_0000.png", "stats.json"]);
}

#[test]
fn a_run_replaces_only_its_own_kind_of_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    // An earlier, longer run's outputs, a file a kill during fsync left, and files not ours.
    let stale = [
        "frame_0000.png",
        "frame_0004.png",
        "frame_0004.pfm",
        "lsctr_0003.pfm",
        "mask_0002.png",
        "stats.json",
        ".frame_0007.png.tmp4242",
    ];
    let foreign = ["notes.txt", "frame_0001.jpg", ".hidden", "frame_0004.png.bak", ".notes.txt.tmp12"];
    for f in stale.iter().chain(&foreign) {
        std::fs::write(out.join(f), "old").unwrap();
    }
    std::fs::create_dir(out.join("frame_0009.png")).unwrap(); // a directory is never removed

    let (ok, err) = run(&mut tiny_render(&out));
    assert!(ok, "{err}");
    let mut want: Vec<&str> = foreign.to_vec();
    want.extend(["frame_0000.png", "frame_0009.png", "stats.json"]);
    want.sort();
    assert_eq!(names(&out), want);
    let (w, h, _) = crepuscular::image::read_png(&out.join("frame_0000.png")).unwrap();
    assert_eq!((w, h), (32, 18));
    let s = stats(&out);
    assert_eq!(s["complete"], true, "{s}");
    assert_eq!(s["frames"].as_array().unwrap().len(), 1);
}

/// A directory path of exactly `len` bytes under `base` (components of at most 200 bytes).
fn path_of_length(base: &Path, len: usize) -> std::path::PathBuf {
    let mut p = base.to_path_buf();
    while p.as_os_str().len() < len {
        let room = len - p.as_os_str().len() - 1;
        p.push("d".repeat(room.min(200)));
    }
    assert_eq!(p.as_os_str().len(), len);
    p
}

#[cfg(target_os = "linux")]
#[test]
fn a_run_failing_before_its_first_frame_removes_the_directory_it_created() {
    // A directory path of 4090 bytes can be created, but no file in it can (PATH_MAX 4096):
    // the run fails right after creating its output directory.
    let dir = tempfile::tempdir().unwrap();
    let out = path_of_length(dir.path(), 4090);
    let existing = out.parent().unwrap().parent().unwrap().to_path_buf();
    std::fs::create_dir_all(&existing).unwrap();
    let (ok, err) = run(&mut tiny_render(&out));
    assert!(!ok);
    assert!(err.contains("File name too long"), "{err}");
    assert_eq!(err.matches("os error").count(), 1, "{err}");
    // The two levels it created are gone, the directory that existed stays.
    assert!(existing.is_dir());
    assert_eq!(names(&existing), Vec::<String>::new());

    // Into a directory that existed, a failing run leaves the directory and what it held.
    std::fs::create_dir_all(&out).unwrap();
    let (ok, err) = run(&mut tiny_render(&out));
    assert!(!ok, "{err}");
    assert!(out.is_dir());
}

#[test]
fn a_write_error_names_the_file_and_the_os_error_once() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir_all(out.join("stats.json")).unwrap(); // a directory where stats.json goes
    let (ok, err) = run(&mut tiny_render(&out));
    assert!(!ok);
    assert!(err.contains("stats.json"), "{err}");
    assert_eq!(err.matches("os error").count(), 1, "{err}");
    // Failed before its first frame: no frame, the directory as it was.
    assert_eq!(names(&out), ["stats.json"]);
}

#[test]
fn a_long_object_name_exports_under_a_bounded_file_name() {
    // Issue 24, item 23: a 5,000-character object name (valid in a scene file, and `render`
    // takes it) failed the export with "File name too long".
    let dir = tempfile::tempdir().unwrap();
    let long = "x".repeat(5000);
    let scene = tiny_scene(dir.path(), "long.toml", "long", &["floor", &long]);
    let target = dir.path().join("export");
    let (ok, err) = run(crepuscular().args(["export", "--scene"]).arg(&scene).arg("--out").arg(&target));
    assert!(ok, "{err}");
    assert_eq!(names(&target), ["00_floor.obj".to_string(), format!("01_{}.obj", "x".repeat(64)), "scene.json".into()]);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(target.join("scene.json")).unwrap()).unwrap();
    assert_eq!(json["objects"][1]["name"], long.as_str(), "scene.json keeps the whole name");
}

#[cfg(target_os = "linux")]
#[test]
fn export_is_all_or_nothing() {
    let dir = tempfile::tempdir().unwrap();
    // The second object's path is too long (PATH_MAX 4096) where the first's is not: used to
    // leave the first object's file behind. Beside --out, the staging directory
    // `.export.tmpPID` (at most 18 bytes): `00_floor.obj` ends at most 32 bytes past `parent`,
    // `01_` + 64 x + `.obj` at least 89.
    let parent = path_of_length(&dir.path().join("deep"), 4036);
    std::fs::create_dir_all(&parent).unwrap();
    let scene = tiny_scene(dir.path(), "long.toml", "long", &["floor", &"x".repeat(64)]);
    let target = parent.join("export");
    let (ok, err) = run(crepuscular().args(["export", "--scene"]).arg(&scene).arg("--out").arg(&target));
    assert!(!ok);
    assert!(err.contains("File name too long"), "{err}");
    assert!(!target.exists());
    assert_eq!(names(&parent), Vec::<String>::new(), "a temporary directory was left behind");
    let target = dir.path().join("export");

    // An earlier export is replaced as a whole: its files that the new one lacks go.
    let scene = tiny_scene(dir.path(), "two.toml", "two", &["floor", "shelf"]);
    std::fs::create_dir(&target).unwrap();
    std::fs::write(target.join("07_old.obj"), "o").unwrap();
    std::fs::write(target.join("scene.json"), "{}").unwrap();
    let (ok, err) = run(crepuscular().args(["export", "--scene"]).arg(&scene).arg("--out").arg(&target));
    assert!(ok, "{err}");
    assert_eq!(names(&target), ["00_floor.obj", "01_shelf.obj", "scene.json"]);
    assert_eq!(names(dir.path()), ["deep", "export", "long.toml", "two.toml"]);

    // A directory with anything else in it is not export's to replace.
    std::fs::write(target.join("notes.txt"), "mine").unwrap();
    let (ok, err) = run(crepuscular().args(["export", "--scene"]).arg(&scene).arg("--out").arg(&target));
    assert!(!ok);
    assert!(err.contains("notes.txt"), "{err}");
    assert_eq!(names(&target), ["00_floor.obj", "01_shelf.obj", "notes.txt", "scene.json"]);
}

// ---- 4. Paths and printed names ---------------------------------------------------------

#[test]
fn the_default_output_directory_stays_under_out_and_names_print_escaped() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path().join("a").join("b");
    std::fs::create_dir_all(&cwd).unwrap();
    // TOML's \u001b is ESC: the name would clear the screen colour-code and climb out of out/.
    let scene = tiny_scene(dir.path(), "s.toml", "../../escape\\u001b[31m", &["floor"]);
    let out = crepuscular()
        .current_dir(&cwd)
        .args(["render", "--size", "32x18", "--frames", "1", "--scene"])
        .arg(&scene)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert_eq!(names(&cwd.join("out")), ["___.._escape__31m"]);
    assert!(cwd.join("out/___.._escape__31m/frame_0000.png").is_file());
    assert_eq!(names(&dir.path().join("a")), ["b"], "wrote outside ./out");
    assert!(!stderr.contains('\u{1b}'), "{stderr:?}");
    assert!(stderr.contains("escape\\u{1b}[31m"), "{stderr}");
}

// ---- 5. Messages --------------------------------------------------------------------------

#[test]
fn fallback_must_be_a_fraction_in_0_to_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for bad in [["--fallback", "NaN"], ["--fallback", "-1"], ["--fallback", "85"], ["--fallback", "inf"]] {
        let (ok, err) = run(tiny_render(&out).args(bad));
        assert!(!ok, "{bad:?} accepted");
        assert!(err.contains("--fallback") && err.contains("[0, 2]") && err.contains(bad[1]), "{err}");
        assert!(!out.exists());
    }
    let (ok, err) = run(crepuscular().args(["bench", "--fallback", "-0.5", "--out"]).arg(&out));
    assert!(!ok && err.contains("[0, 2]"), "{err}");
}

#[test]
fn an_image_too_big_for_the_adapter_names_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let (ok, err) = run(crepuscular().args(["render", "--size", "16384x16384", "--frames", "1", "--out"]).arg(&out));
    assert!(!ok);
    assert!(err.contains("16384x16384") && err.contains("too big for this adapter"), "{err}");
    assert!(err.contains("max_buffer_size") || err.contains("max_texture_dimension_2d"), "{err}");
    assert!(!err.contains("Validation Error") && !err.contains("map a buffer"), "{err}");
    assert!(!out.exists());
}

#[test]
fn a_scene_path_that_is_not_a_file_says_what_it_is() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, err) = run(crepuscular().args(["render", "--scene"]).arg(dir.path()));
    assert!(!ok);
    assert!(err.contains("is a directory") && !err.contains("no such file"), "{err}");
    let (ok, err) = run(crepuscular().args(["export", "--scene"]).arg(dir.path()).arg("--out").arg(dir.path()));
    assert!(!ok && err.contains("is a directory"), "{err}");

    #[cfg(unix)]
    {
        let fifo = dir.path().join("scene.fifo");
        assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
        let (ok, err) = run(crepuscular().args(["render", "--scene"]).arg(&fifo));
        assert!(!ok);
        assert!(err.contains("not a regular file") && err.contains("FIFO"), "{err}");
    }
}

// ---- 6. Issue 24: negative values, bounds ----------------------------------------------------

#[test]
fn negative_values_get_the_checks_of_the_equals_form() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    // `--flag -1` was taken for an unknown flag `-1` ("unexpected argument '-1' found"), while
    // `--flag=-1` reached the flag's own check. Both forms must now give the same message, and
    // it must quote the value. (command, flag, value.)
    let cases = [
        ("render", "--size", "-64x36"),
        ("render", "--march-step", "-1"),
        ("render", "--start", "-1"),
        ("render", "--frames", "-1"),
        ("render", "--max-samples", "-1"),
        ("render", "--reuse", "-1"),
        ("render", "--raymarch-steps", "-1"),
        ("render", "--froxel-tile", "-8"),
        ("render", "--froxel-slices", "-64"),
        ("render", "--froxel-depth-scale", "-1"),
        ("render", "--froxel-history", "-0.5"),
        ("view", "--size", "-64x36"),
        ("view", "--start", "-1"),
        ("view", "--frames", "-1"),
        ("bench", "--size", "-64x36"),
        ("bench", "--frames", "-1"),
        ("bench", "--warmup", "-1"),
        ("export", "--frame", "-1"),
    ];
    for (command, flag, value) in cases {
        let with = |flag_and_value: &[&str]| {
            let mut cmd = crepuscular();
            cmd.arg(command).args(flag_and_value);
            // A small, quick run where the value would be accepted; `view` has no `--out`.
            if command != "view" {
                cmd.arg("--out").arg(&out);
            }
            if command == "export" {
                cmd.args(["--scene", "dragon"]);
            }
            if command == "render" && flag != "--frames" {
                cmd.args(["--frames", "1"]);
            }
            if matches!(command, "render" | "bench") && flag != "--size" {
                cmd.args(["--size", "32x18"]);
            }
            run(&mut cmd)
        };
        let (ok, spaced) = with(&[flag, value]);
        assert!(!ok, "{command} {flag} {value} accepted");
        assert!(!spaced.contains("unexpected argument"), "{command} {flag} {value}: {spaced}");
        // The value, or for `--size` its width: "--size width `-64` is not a number".
        assert!(spaced.contains(value.split('x').next().unwrap_or(value)), "{command} {flag} {value}: {spaced}");
        let (_, equals) = with(&[&format!("{flag}={value}")]);
        assert_eq!(spaced, equals, "{command} {flag} {value}");
        assert!(!out.exists());
    }
}

#[test]
fn reuse_names_its_bound() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    // One past u32::MAX: was "must be a whole number ≥ 1 or `inf`", as if any number would do.
    let (ok, err) = run(tiny_render(&out).args(["--reuse", "4294967296"]));
    assert!(!ok);
    assert!(err.contains("--reuse") && err.contains("[1, 4294967295]") && err.contains("4294967296"), "{err}");
    let (ok, err) = run(tiny_render(&out).args(["--reuse", "0"]));
    assert!(!ok && err.contains("[1, 4294967295]"), "{err}");
    assert!(!out.exists());
}

// ---- 7. Issue 24: interrupted runs ------------------------------------------------------------

/// Sends `signal` (`INT`, `TERM`) to `child`.
#[cfg(unix)]
fn signal(child: &std::process::Child, signal: &str) {
    let sent = Command::new("kill").arg(format!("-{signal}")).arg(child.id().to_string()).status().unwrap();
    assert!(sent.success(), "kill -{signal} failed");
}

/// Waits for `child` at most `limit`: its exit status (killed and a failure after that).
fn wait_at_most(child: &mut std::process::Child, limit: Duration) -> std::process::ExitStatus {
    let start = std::time::Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("crepuscular still running {limit:?} after the signal");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The frame files in `dir`, sorted.
fn frame_files(dir: &Path) -> Vec<String> {
    names(dir).into_iter().filter(|n| n.starts_with("frame_") && n.ends_with(".png")).collect()
}

#[cfg(unix)]
#[test]
fn sigint_or_sigterm_stop_a_render_after_its_frame_and_leave_a_consistent_directory() {
    // (signal, exit status: 128 + the signal's number, as a shell reports a process the
    // signal ended).
    for (sig, code) in [("INT", 130), ("TERM", 143)] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let mut child = crepuscular()
            .args(["render", "--size", "32x18", "--frames", "100000", "--out"])
            .arg(&out)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        wait_for_file(&mut child, &out.join("frame_0002.png"), Duration::from_secs(300));
        signal(&child, sig);
        // Used to die by the signal: no exit code, stats.json listing 0 frames beside 3.
        let status = wait_at_most(&mut child, Duration::from_secs(60));
        let mut stderr = String::new();
        std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut stderr).unwrap();
        assert_eq!(status.code(), Some(code), "SIG{sig}: {status}\n{stderr}");
        assert!(stderr.contains(&format!("interrupted (SIG{sig})")), "{stderr}");
        let s = stats(&out);
        assert_eq!(s["complete"], false, "{s}");
        assert!(s["error"].as_str().unwrap().contains(&format!("SIG{sig}")), "{s}");
        // stats.json lists exactly the frames on disk, the frame in flight included.
        let files = frame_files(&out);
        let listed: Vec<String> = s["frames"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| format!("frame_{:04}.png", f["index"].as_u64().unwrap()))
            .collect();
        assert!(files.len() >= 3, "{files:?}");
        assert_eq!(listed, files, "SIG{sig}");
        assert!(!out.join(".crepuscular.lock").exists(), "the lock file was left: {:?}", names(&out));
        assert_eq!(names(&out).len(), files.len() + 1, "{:?}", names(&out));
    }
}

#[cfg(unix)]
#[test]
fn sigint_during_set_up_removes_the_directory_the_run_created() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("new").join("out");
    // Adaptive with --check builds two renderers after locking the directory: seconds of
    // set-up on lavapipe (10 s measured) in which to interrupt it.
    let mut child = crepuscular()
        .args(["render", "--size", "32x18", "--frames", "3", "--method", "adaptive", "--check", "--out"])
        .arg(&out)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_file(&mut child, &out.join(".crepuscular.lock"), Duration::from_secs(60));
    signal(&child, "INT");
    let status = wait_at_most(&mut child, Duration::from_secs(120));
    let mut stderr = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut stderr).unwrap();
    assert_eq!(status.code(), Some(130), "{status}\n{stderr}");
    assert!(!stderr.contains("wrote"), "{stderr}");
    // Used to leave `new/out` holding only the lock file.
    assert_eq!(names(dir.path()), Vec::<String>::new(), "{stderr}");
}
