//! `render --hdr exr` and `--hdr exr-half` read back by an independent reader, OpenEXR's own
//! Python bindings (`tests/scripts/exr_equals_pfm.py`): the radiance and `Lsctr` equal the
//! PFMs of the same frames bit for bit in f32 (and as f16, each the PFM's value rounded to
//! nearest even), `ds` and the mask where they belong.
//!
//! The reader's Python is `$CREPUSCULAR_PYTHON`, else the workspace's `.venv/bin/python`, else
//! `python3`; it needs `OpenEXR` and `numpy` (README, set-up; CI installs them). Without them
//! the test fails, naming what to install: it never skips.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::{crepuscular, run};

fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("CREPUSCULAR_PYTHON") {
        return PathBuf::from(p);
    }
    let venv = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../.venv/bin/python");
    if venv.is_file() {
        return venv;
    }
    PathBuf::from("python3")
}

fn render(out: &Path, hdr: &[&str]) {
    // Adaptive over analytic on the dragon, which moves: masked frames, so the mask channel
    // has both values.
    let (ok, err) = run(crepuscular()
        .args(["render", "--scene", "dragon", "--size", "64x36", "--frames", "3", "--start", "40", "--out"])
        .arg(out)
        .args(hdr));
    assert!(ok, "render {hdr:?}: {err}");
}

#[test]
fn exr_files_equal_the_pfms_through_openexr() {
    let python = python();
    let probe = Command::new(&python).args(["-c", "import OpenEXR, numpy"]).output();
    let ready = probe.as_ref().is_ok_and(|o| o.status.success());
    assert!(
        ready,
        "{} cannot import OpenEXR and numpy ({}): run `python3 -m venv .venv && .venv/bin/pip install OpenEXR numpy` \
         at the workspace root (README, set-up) or set CREPUSCULAR_PYTHON",
        python.display(),
        probe.map_or_else(|e| e.to_string(), |o| String::from_utf8_lossy(&o.stderr).trim().to_string())
    );
    let dir = tempfile::tempdir().unwrap();
    let (pfm, exr, half) = (dir.path().join("pfm"), dir.path().join("exr"), dir.path().join("half"));
    render(&pfm, &["--hdr"]);
    render(&exr, &["--hdr", "exr"]);
    render(&half, &["--hdr", "exr-half"]);
    // `--hdr exr` writes EXRs only, beside the PNGs and stats.json.
    for k in 40..43 {
        assert!(exr.join(format!("frame_{k:04}.exr")).is_file());
        assert!(!exr.join(format!("frame_{k:04}.pfm")).exists());
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scripts/exr_equals_pfm.py");
    for (dir, kind) in [(&exr, "f32"), (&half, "f16")] {
        let out = Command::new(&python)
            .arg(&script)
            .arg(&pfm)
            .arg(dir)
            .arg(kind)
            .args(["0040", "0041", "0042"])
            .output()
            .expect("running the reader");
        let stdout = String::from_utf8_lossy(&out.stdout);
        eprint!("{stdout}");
        assert!(out.status.success(), "{kind}: {stdout}{}", String::from_utf8_lossy(&out.stderr));
        assert_eq!(stdout.lines().filter(|l| l.contains("equal to the PFMs")).count(), 3, "{stdout}");
        // The adaptive frames carry their mask; every frame its ds.
        assert!(stdout.contains(" ds ") && stdout.contains("mask"), "{stdout}");
    }
    // Half samples: half the bytes of f32 (before compression) shows in the file size.
    let size = |d: &Path| std::fs::metadata(d.join("frame_0041.exr")).unwrap().len();
    assert!(size(&half) < size(&exr), "exr-half {} bytes, exr {} bytes", size(&half), size(&exr));
}
