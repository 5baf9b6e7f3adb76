//! Image output: tone-mapped sRGB PNG and linear float PFM, written atomically.
//!
//! Every file is written to a temporary name beside its destination and renamed into place, so an
//! interrupted run never leaves a half-written image.
//!
//! No paper: file formats (PNG through the `png` crate; PFM, the portable float map).

use std::io::Write;
use std::path::Path;

use crate::error::{Error, Result};

/// Writes `bytes` to `path` atomically (temporary file + rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let io = |error| Error::Output { path: path.to_path_buf(), error };
    let file_name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = path.with_file_name(format!(".{file_name}.tmp{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_data()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}

/// Encodes RGBA8 pixels (sRGB) as PNG bytes.
pub fn encode_png(width: u32, height: u32, rgba: &[[u8; 4]]) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        let mut w = enc.write_header().expect("PNG header to a Vec cannot fail");
        w.write_image_data(bytemuck::cast_slice(rgba)).expect("PNG data to a Vec cannot fail");
    }
    out
}

/// Writes RGBA8 pixels as a PNG file, atomically.
pub fn write_png(path: &Path, width: u32, height: u32, rgba: &[[u8; 4]]) -> Result<()> {
    write_atomic(path, &encode_png(width, height, rgba))
}

/// Decodes a PNG file to RGBA8 (for tests and reference images).
pub fn read_png(path: &Path) -> Result<(u32, u32, Vec<[u8; 4]>)> {
    let bad = |m: String| Error::input(path, None, m);
    let file = std::fs::File::open(path).map_err(|e| bad(format!("cannot open: {e}")))?;
    let mut dec = png::Decoder::new(std::io::BufReader::new(file));
    dec.set_transformations(png::Transformations::EXPAND | png::Transformations::ALPHA);
    let mut reader = dec.read_info().map_err(|e| bad(e.to_string()))?;
    let mut buf = vec![0; reader.output_buffer_size().ok_or_else(|| bad("image too large".into()))?];
    let info = reader.next_frame(&mut buf).map_err(|e| bad(e.to_string()))?;
    let (w, h) = (info.width, info.height);
    let px = match info.color_type {
        png::ColorType::Rgba => buf.chunks_exact(4).take((w * h) as usize).map(|c| [c[0], c[1], c[2], c[3]]).collect(),
        png::ColorType::Rgb => buf.chunks_exact(3).take((w * h) as usize).map(|c| [c[0], c[1], c[2], 255]).collect(),
        png::ColorType::GrayscaleAlpha => {
            buf.chunks_exact(2).take((w * h) as usize).map(|c| [c[0], c[0], c[0], c[1]]).collect()
        }
        other => return Err(bad(format!("unsupported PNG colour type {other:?}"))),
    };
    Ok((w, h, px))
}

/// Encodes linear RGB floats as a PFM ("PF", little-endian, bottom-to-top rows).
pub fn encode_pfm(width: u32, height: u32, rgb: &[[f32; 3]]) -> Vec<u8> {
    let mut out = format!("PF\n{width} {height}\n-1.0\n").into_bytes();
    for y in (0..height as usize).rev() {
        for p in &rgb[y * width as usize..(y + 1) * width as usize] {
            for c in p {
                out.extend_from_slice(&c.to_le_bytes());
            }
        }
    }
    out
}

/// Writes linear RGB floats as a PFM file, atomically.
pub fn write_pfm(path: &Path, width: u32, height: u32, rgb: &[[f32; 3]]) -> Result<()> {
    write_atomic(path, &encode_pfm(width, height, rgb))
}

/// Reads a PFM file written by [`write_pfm`] (colour, little-endian) back to top-to-bottom rows.
pub fn read_pfm(path: &Path) -> Result<(u32, u32, Vec<[f32; 3]>)> {
    let bad = |m: &str| Error::input(path, None, m.to_string());
    let bytes = std::fs::read(path).map_err(|e| bad(&format!("cannot read: {e}")))?;
    let mut fields = Vec::new();
    let mut pos = 0;
    while fields.len() < 4 && pos < bytes.len() {
        while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        let start = pos;
        while pos < bytes.len() && !bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        fields.push(String::from_utf8_lossy(&bytes[start..pos]).into_owned());
    }
    pos += 1;
    if fields.len() != 4 || fields[0] != "PF" {
        return Err(bad("not a colour PFM"));
    }
    let w: u32 = fields[1].parse().map_err(|_| bad("bad width"))?;
    let h: u32 = fields[2].parse().map_err(|_| bad("bad height"))?;
    let little = fields[3].parse::<f32>().map_err(|_| bad("bad scale"))? < 0.0;
    let n = w as usize * h as usize;
    let data = bytes.get(pos..pos + n * 12).ok_or_else(|| bad("truncated"))?;
    let mut rows = vec![[0f32; 3]; n];
    for (i, c) in data.chunks_exact(12).enumerate() {
        let f = |k: usize| {
            let b = [c[k], c[k + 1], c[k + 2], c[k + 3]];
            if little {
                f32::from_le_bytes(b)
            } else {
                f32::from_be_bytes(b)
            }
        };
        let (x, y) = (i % w as usize, h as usize - 1 - i / w as usize);
        rows[y * w as usize + x] = [f(0), f(4), f(8)];
    }
    Ok((w, h, rows))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pfm_round_trips_bit_exactly() {
        let dir = std::env::temp_dir().join(format!("crepuscular-pfm-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let px: Vec<[f32; 3]> = (0..12).map(|i| [i as f32 * 0.1, -1.5e-7, 3.0e5 + i as f32]).collect();
        let p = dir.join("a.pfm");
        write_pfm(&p, 4, 3, &px).unwrap();
        let (w, h, back) = read_pfm(&p).unwrap();
        // Raw f32 bytes are stored: the round trip must be exact.
        assert_eq!((w, h), (4, 3));
        assert_eq!(back, px);
        // No temporary file is left beside it.
        let names: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names.len(), 1, "{names:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
