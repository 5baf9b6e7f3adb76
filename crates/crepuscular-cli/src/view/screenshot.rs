//! Screenshots: the whole window as shown (the offscreen frame read back) as PNG, and with
//! Shift the last frame's linear radiance as PFM.
//!
//! No paper: command-line plumbing.

use std::path::{Path, PathBuf};

use crepuscular::image::{write_pfm, write_png};

use super::engine::Engine;

/// Writes the window's frame `texture` to `path` as PNG.
pub fn window_png(engine: &Engine, texture: &wgpu::Texture, path: &Path) -> Result<(), String> {
    let pixels = engine.read_rgba8(texture)?;
    write_png(path, texture.width(), texture.height(), &pixels).map_err(|e| e.to_string())
}

/// Writes the last frame's linear radiance to `path` as PFM.
pub fn radiance_pfm(engine: &Engine, path: &Path) -> Result<(), String> {
    let ([w, h], rgb) = engine.radiance()?;
    write_pfm(path, w, h, &rgb).map_err(|e| e.to_string())
}

/// `dir/crepuscular-SCENE-FRAME[-k].EXT`, the first name not taken.
pub fn next_path(dir: &Path, scene: &str, frame: u32, ext: &str) -> PathBuf {
    let stem = format!("crepuscular-{}-{frame:04}", crate::scene_arg::dir_name(scene));
    let mut path = dir.join(format!("{stem}.{ext}"));
    let mut k = 1;
    while path.exists() {
        path = dir.join(format!("{stem}-{k}.{ext}"));
        k += 1;
    }
    path
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn screenshot_names_never_overwrite() {
        let dir = tempfile::tempdir().unwrap();
        let a = next_path(dir.path(), "../x y", 7, "png");
        assert_eq!(a.file_name().unwrap(), "crepuscular-___x_y-0007.png");
        std::fs::write(&a, b"").unwrap();
        let b = next_path(dir.path(), "../x y", 7, "png");
        assert_eq!(b.file_name().unwrap(), "crepuscular-___x_y-0007-1.png");
    }
}
