//! `crepuscular scenes`: the built-in scenes and where their files are.
//!
//! No paper: command-line plumbing.

use crepuscular::scene::builtin::{builtin_path, BUILTIN_SCENES, DEFAULT_SCENE};

use crate::console::shown_path;

pub fn run() -> anyhow::Result<()> {
    for (name, description) in BUILTIN_SCENES {
        let default = if name == DEFAULT_SCENE { " (default)" } else { "" };
        out!("{name:<14} {description}{default}")?;
    }
    if let Some(p) = builtin_path(DEFAULT_SCENE) {
        if let Some(dir) = p.parent() {
            out!("\nscene files: {} (copy one to start your own)", shown_path(dir))?;
        }
    }
    Ok(())
}
