//! `render --hdr`: each frame's linear float images, as PFM files (`frame_NNNN.pfm`, the final
//! radiance, and `lsctr_NNNN.pfm`, the in-scattering alone) or as one OpenEXR file per frame
//! (`frame_NNNN.exr`: the radiance as `R`, `G`, `B`, the in-scattering as `lsctr.R`, `lsctr.G`,
//! `lsctr.B`, the view-ray length `ds` in metres, and for the adaptive method `mask`, 1 where
//! the frame recomputed the pixel and 0 where it reused it), in `f32` or `f16` samples.
//!
//! No paper: file formats. OpenEXR through the `exr` crate, ZIP compression over blocks of 16
//! scan lines (lossless), rows top to bottom; every file written atomically.

use std::path::Path;

use anyhow::Context as _;
use crepuscular::image::{write_atomic, write_pfm};

/// The file format of `--hdr`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum HdrFormat {
    /// Portable float maps: `frame_NNNN.pfm` and `lsctr_NNNN.pfm` (what `--hdr` alone writes).
    Pfm,
    /// OpenEXR with 32-bit float samples: `frame_NNNN.exr`, every image a channel group.
    Exr,
    /// OpenEXR with 16-bit half samples (rounded to nearest even; half the size).
    ExrHalf,
}

/// One frame's images, rows top to bottom.
pub struct HdrFrame<'a> {
    pub size: [u32; 2],
    pub radiance: &'a [[f32; 3]],
    pub lsctr: &'a [[f32; 3]],
    /// View-ray length per pixel (m).
    pub ds: &'a [f32],
    /// 1 recomputed, 0 reused (adaptive only).
    pub mask: Option<&'a [f32]>,
}

/// Writes frame `index` into `dir` in `format`.
pub fn write_frame(dir: &Path, index: u32, format: HdrFormat, frame: &HdrFrame<'_>) -> anyhow::Result<()> {
    let [w, h] = frame.size;
    match format {
        HdrFormat::Pfm => {
            write_pfm(&dir.join(format!("frame_{index:04}.pfm")), w, h, frame.radiance)?;
            write_pfm(&dir.join(format!("lsctr_{index:04}.pfm")), w, h, frame.lsctr)?;
        }
        HdrFormat::Exr | HdrFormat::ExrHalf => {
            let path = dir.join(format!("frame_{index:04}.exr"));
            let bytes = encode_exr(frame, format == HdrFormat::ExrHalf)
                .with_context(|| format!("encoding {}", path.display()))?;
            write_atomic(&path, &bytes)?;
        }
    }
    Ok(())
}

/// The frame as the bytes of a single-part scan-line OpenEXR file.
pub fn encode_exr(frame: &HdrFrame<'_>, half: bool) -> anyhow::Result<Vec<u8>> {
    use exr::prelude::*;
    let [w, h] = frame.size;
    let n = w as usize * h as usize;
    let lengths = [frame.radiance.len(), frame.lsctr.len(), frame.ds.len(), frame.mask.map_or(n, <[f32]>::len)];
    anyhow::ensure!(lengths.iter().all(|&l| l == n), "image sizes {lengths:?} differ from {w}x{h}");
    let samples = |values: Vec<f32>| {
        if half {
            FlatSamples::F16(values.into_iter().map(f16::from_f32).collect())
        } else {
            FlatSamples::F32(values)
        }
    };
    let rgb = |prefix: &str, image: &[[f32; 3]]| -> Vec<AnyChannel<FlatSamples>> {
        ["R", "G", "B"]
            .iter()
            .enumerate()
            .map(|(c, name)| {
                AnyChannel::new(format!("{prefix}{name}").as_str(), samples(image.iter().map(|p| p[c]).collect()))
            })
            .collect()
    };
    let mut channels = rgb("", frame.radiance);
    channels.extend(rgb("lsctr.", frame.lsctr));
    channels.push(AnyChannel::new("ds", samples(frame.ds.to_vec())));
    if let Some(mask) = frame.mask {
        channels.push(AnyChannel::new("mask", samples(mask.to_vec())));
    }
    let layer = Layer::new(
        (w as usize, h as usize),
        LayerAttributes::named("crepuscular"),
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(SmallVec::from_vec(channels)),
    );
    let mut out = std::io::Cursor::new(Vec::new());
    Image::from_layer(layer).write().to_buffered(&mut out).map_err(|e| anyhow::anyhow!("OpenEXR: {e}"))?;
    Ok(out.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Our own encoder read back by the `exr` crate's reader (the independent reader, Python's
    /// OpenEXR, is `tests/hdr_exr.rs`): every channel, every sample, bit for bit.
    #[test]
    fn exr_round_trips_through_the_exr_reader() {
        use exr::prelude::*;
        let size = [5u32, 3];
        let n = 15;
        let radiance: Vec<[f32; 3]> = (0..n).map(|i| [i as f32 * 0.5, -1.25, f32::MAX / (i + 1) as f32]).collect();
        let lsctr: Vec<[f32; 3]> = (0..n).map(|i| [1e-30 * i as f32, 3.0, 0.1]).collect();
        let ds: Vec<f32> = (0..n).map(|i| if i == 7 { f32::INFINITY } else { i as f32 }).collect();
        let mask: Vec<f32> = (0..n).map(|i| (i % 2) as f32).collect();
        let frame = HdrFrame { size, radiance: &radiance, lsctr: &lsctr, ds: &ds, mask: Some(&mask) };
        let bytes = encode_exr(&frame, false).unwrap();
        let image = read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .first_valid_layer()
            .all_attributes()
            .from_buffered(std::io::Cursor::new(bytes))
            .unwrap();
        let get = |name: &str| -> Vec<f32> {
            let channel = image.layer_data.channel_data.list.iter().find(|c| c.name == *name).unwrap();
            match &channel.sample_data {
                FlatSamples::F32(v) => v.clone(),
                other => panic!("{name}: {other:?}"),
            }
        };
        for (c, name) in ["R", "G", "B"].iter().enumerate() {
            let expect: Vec<u32> = radiance.iter().map(|p| p[c].to_bits()).collect();
            assert_eq!(get(name).iter().map(|v| v.to_bits()).collect::<Vec<_>>(), expect, "{name}");
            let expect: Vec<u32> = lsctr.iter().map(|p| p[c].to_bits()).collect();
            assert_eq!(get(&format!("lsctr.{name}")).iter().map(|v| v.to_bits()).collect::<Vec<_>>(), expect);
        }
        assert_eq!(
            get("ds").iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            ds.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(get("mask"), mask);
        // A size that does not match is refused, not written short.
        let short = HdrFrame { size: [4, 3], ..frame };
        assert!(encode_exr(&short, true).is_err());
    }
}
