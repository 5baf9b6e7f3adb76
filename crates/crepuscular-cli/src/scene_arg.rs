//! The `--scene` argument: a built-in name or a scene file, with errors that say what is
//! actually wrong with a path; and the directory name a scene's outputs go to by default.
//!
//! No paper: command-line plumbing.

use anyhow::bail;
use crepuscular::scene::builtin::{builtin_path, resolve_scene};
use crepuscular::scene::Scene;

use crate::console::shown;

/// Loads a built-in scene by name or a scene file by path. A path that exists but is not a
/// regular file (a directory, a FIFO, a device) or cannot be inspected is named as such, not
/// as an unknown scene.
pub fn resolve(arg: &str) -> anyhow::Result<Scene> {
    if builtin_path(arg).is_none() {
        match std::fs::metadata(arg) {
            Ok(m) if m.is_dir() => bail!("scene `{}` is a directory, not a scene file", shown(arg)),
            Ok(m) if !m.is_file() => {
                bail!("scene `{}` is not a regular file ({}): give a scene TOML file", shown(arg), kind_of(&m))
            }
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => bail!("scene `{}`: {e}", shown(arg)),
            _ => {}
        }
    }
    Ok(resolve_scene(arg)?)
}

fn kind_of(m: &std::fs::Metadata) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = m.file_type();
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_socket() {
            return "a socket";
        }
        if t.is_block_device() || t.is_char_device() {
            return "a device";
        }
    }
    let _ = m;
    "not a file or directory"
}

/// Longest default directory name (bytes; far below any file system's limit).
const MAX_DIR_NAME: usize = 64;

/// A scene name made safe as one directory name under `out/`: characters other than
/// `[A-Za-z0-9._-]` become `_`, leading dots become `_` (no `..`, no hidden directory), at most
/// 64 characters, never empty (`scene`). So `../../x` becomes `___.._x`, `/etc` becomes `_etc`.
pub fn dir_name(name: &str) -> String {
    let mut out: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') { c } else { '_' })
        .take(MAX_DIR_NAME)
        .collect();
    let dots = out.len() - out.trim_start_matches('.').len();
    out.replace_range(..dots, &"_".repeat(dots));
    if out.is_empty() {
        out.push_str("scene");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::dir_name;

    #[test]
    fn directory_names_stay_inside_out() {
        assert_eq!(dir_name("dragon"), "dragon");
        assert_eq!(dir_name("../../x"), "___.._x");
        assert_eq!(dir_name("/etc/passwd"), "_etc_passwd");
        assert_eq!(dir_name(".."), "__");
        assert_eq!(dir_name(""), "scene");
        assert_eq!(dir_name("a\u{1b}[31mb c"), "a__31mb_c");
        assert_eq!(dir_name("drägon"), "dr_gon");
        assert_eq!(dir_name(&"x".repeat(300)).len(), 64);
    }
}
