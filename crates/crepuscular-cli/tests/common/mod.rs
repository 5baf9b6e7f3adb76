//! Helpers shared by the command-line tests: running the binary, tiny scenes, reading outputs.
#![allow(dead_code)] // each test crate uses its own subset

use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

/// The `crepuscular` binary under test.
pub fn crepuscular() -> Command {
    Command::new(env!("CARGO_BIN_EXE_crepuscular"))
}

/// Runs `cmd` to the end: whether it succeeded, and its stderr.
pub fn run(cmd: &mut Command) -> (bool, String) {
    let out = cmd.output().expect("running crepuscular");
    (out.status.success(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// The write end of a pipe whose read end is already closed: every write to it fails with
/// `EPIPE`, as when the reader of `crepuscular … | head -1` has exited.
pub fn closed_pipe() -> std::io::PipeWriter {
    let (reader, writer) = std::io::pipe().expect("creating a pipe");
    drop(reader);
    writer
}

/// A scene of boxes only (no mesh files), 32×18, named `name`; one object per entry of
/// `objects`. Written to `dir/file`.
pub fn tiny_scene(dir: &Path, file: &str, name: &str, objects: &[&str]) -> PathBuf {
    let mut toml = format!(
        "name = \"{name}\"\n\n[camera]\nposition = [0.0, 1.5, 4.0]\ntarget = [0.0, 0.5, 0.0]\nfov_y_deg = 55.0\n\
         size = [32, 18]\n\n[light]\nkind = \"point\"\nposition = [0.0, 2.5, 0.0]\nintensity = [20.0, 20.0, 20.0]\n\n\
         [medium]\nsigma_a = [0.01, 0.01, 0.01]\nsigma_s = [0.1, 0.1, 0.1]\n"
    );
    for (i, o) in objects.iter().enumerate() {
        toml.push_str(&format!(
            "\n[[object]]\nname = \"{o}\"\nmesh = {{ builtin = \"box\", size = [1.0, 0.2, 1.0] }}\n\
             albedo = [0.5, 0.5, 0.5]\ntransform = {{ translate = [0.0, {}.0, 0.0] }}\n",
            i
        ));
    }
    let path = dir.join(file);
    std::fs::write(&path, toml).unwrap();
    path
}

/// `dir/stats.json`, parsed.
pub fn stats(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("stats.json")).expect("reading stats.json");
    serde_json::from_str(&text).expect("stats.json is JSON")
}

/// The names in `dir`, sorted.
pub fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

/// Waits until `path` exists while `child` keeps running; panics if `child` exits first or
/// `timeout` passes.
pub fn wait_for_file(child: &mut Child, path: &Path, timeout: Duration) {
    let start = Instant::now();
    while !path.exists() {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("crepuscular exited ({status}) before writing {}", path.display());
        }
        assert!(start.elapsed() < timeout, "no {} after {timeout:?}", path.display());
        std::thread::sleep(Duration::from_millis(50));
    }
}
