//! The viewer's one door to the renderer. Everything the viewer asks of the library goes
//! through [`Engine`]: building a renderer for a scene and settings, rendering a frame, and
//! putting one of the views into the window's frame texture. When the engine-facing core
//! (objects by handle, `record(encoder, view)`) lands, this module is what changes: `draw` then
//! records into the frame instead of copying the finished image, and settings changes stop
//! rebuilding the renderer.
//!
//! Today: `Renderer::render` waits for the GPU; the final image is copied texture to texture
//! into the frame; the other views (and the mask overlay) are read back, made on the CPU and
//! uploaded.
//!
//! No paper: command-line plumbing.

use crepuscular::gpu::context::{required_features, required_limits};
use crepuscular::gpu::{readback, GpuContext};
use crepuscular::renderer::{FrameTiming, RenderOptions, Renderer};
use crepuscular::scene::{LightKind, Scene};
use crepuscular::MaskTile;

use super::View;

/// What one rendered frame did, for the numbers panel.
#[derive(Clone, Debug)]
pub struct FrameInfo {
    /// Wall time of the render, GPU included (ms).
    pub frame_ms: f64,
    /// GPU time per pass (ms), empty without timestamp queries.
    pub passes_ms: Vec<(&'static str, f64)>,
    /// How it was rendered: full, thesis, or the exact mask's precision.
    pub arm: &'static str,
    pub coverage: f64,
    pub tile_coverage: f64,
}

/// What a renderer was built for; any change rebuilds it.
#[derive(Clone, Debug, PartialEq)]
struct Build {
    scene_id: u64,
    spot: bool,
    shadow_map_size: u32,
    options: RenderOptions,
    antialias: u32,
}

pub struct Engine {
    ctx: GpuContext,
    renderer: Option<Renderer>,
    built: Option<Build>,
    /// The last frame's mask (tiles) and whether it was full.
    last_mask: (Vec<MaskTile>, bool),
    /// Exposure of the last frame (the in-scattering view tone-maps with it).
    exposure: f32,
    /// Holds a CPU-made view on its way into the frame.
    upload: Option<wgpu::Texture>,
}

/// Features and limits to request for a device the engine will use.
pub fn device_descriptor(adapter: &wgpu::Adapter) -> wgpu::DeviceDescriptor<'static> {
    wgpu::DeviceDescriptor {
        label: Some("crepuscular viewer device"),
        required_features: required_features(adapter),
        required_limits: required_limits(adapter),
        experimental_features: wgpu::ExperimentalFeatures::disabled(),
        memory_hints: wgpu::MemoryHints::Performance,
        trace: wgpu::Trace::Off,
    }
}

fn message(e: crepuscular::Error) -> String {
    e.to_string()
}

impl Engine {
    /// An engine on the window's device (created with [`device_descriptor`]).
    pub fn new(device: wgpu::Device, queue: wgpu::Queue, adapter: &wgpu::Adapter) -> Self {
        Self {
            ctx: GpuContext::from_device(device, queue, adapter),
            renderer: None,
            built: None,
            last_mask: (Vec::new(), true),
            exposure: 1.0,
            upload: None,
        }
    }

    pub fn adapter_name(&self) -> &str {
        &self.ctx.adapter.name
    }

    pub fn backend(&self) -> &str {
        &self.ctx.adapter.backend
    }

    pub fn has_timestamps(&self) -> bool {
        self.ctx.has_timestamps
    }

    /// Whether a renderer exists (the first scene and settings were accepted).
    pub fn is_ready(&self) -> bool {
        self.renderer.is_some()
    }

    /// Makes the renderer fit `scene` (`scene_id` changes whenever its objects do), `options`
    /// and `antialias` (surface samples per pixel side), rebuilding it only when needed. On an
    /// error the previous renderer stays.
    pub fn prepare(
        &mut self,
        scene: &Scene,
        scene_id: u64,
        options: RenderOptions,
        antialias: u32,
    ) -> Result<bool, String> {
        let build = Build {
            scene_id,
            spot: matches!(scene.lights[0].light.kind, LightKind::Spot { .. }),
            shadow_map_size: scene.lights[0].light.shadow_map_size,
            options,
            antialias,
        };
        if self.built.as_ref() == Some(&build) && self.renderer.is_some() {
            return Ok(false);
        }
        Renderer::check_size(&self.ctx, options.size).map_err(message)?;
        let renderer = Renderer::new(&self.ctx, scene, options)
            .and_then(|r| r.with_antialias(&self.ctx.device, &self.ctx.queue, scene, antialias))
            .map_err(message)?;
        self.renderer = Some(renderer);
        self.built = Some(build);
        Ok(true)
    }

    fn renderer(&self) -> Result<&Renderer, String> {
        self.renderer.as_ref().ok_or_else(|| "no renderer yet".to_string())
    }

    /// Renders frame `index` of `scene` (waits for the GPU).
    pub fn render(&mut self, scene: &Scene, index: u32) -> Result<FrameInfo, String> {
        let renderer = self.renderer.as_mut().ok_or_else(|| "no renderer yet".to_string())?;
        let t: FrameTiming = renderer.render(&self.ctx, scene, index).map_err(message)?;
        self.exposure = scene.render.exposure;
        self.last_mask = (t.tiles, t.full);
        Ok(FrameInfo {
            frame_ms: t.frame_ms,
            passes_ms: t.passes_ms,
            arm: t.arm.name(),
            coverage: t.coverage,
            tile_coverage: t.tile_coverage,
        })
    }

    /// Size of the rendered image.
    pub fn size(&self) -> Option<[u32; 2]> {
        self.renderer.as_ref().map(|r| r.size())
    }

    /// Records `view` of the last frame (with the mask overlay if `overlay`) into `target` at
    /// pixel `origin`, clipped to `target`. Returns a note when the view is not available for
    /// the method (the view area is then left as cleared).
    pub fn draw(
        &mut self,
        view: View,
        overlay: bool,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::Texture,
        origin: [u32; 2],
    ) -> Result<Option<String>, String> {
        let renderer = self.renderer()?;
        let [w, h] = renderer.size();
        let copy_w = w.min(target.width().saturating_sub(origin[0]));
        let copy_h = h.min(target.height().saturating_sub(origin[1]));
        if copy_w == 0 || copy_h == 0 {
            return Ok(None);
        }
        let extent = wgpu::Extent3d { width: copy_w, height: copy_h, depth_or_array_layers: 1 };
        let dst = wgpu::TexelCopyTextureInfo {
            texture: target,
            mip_level: 0,
            origin: wgpu::Origin3d { x: origin[0], y: origin[1], z: 0 },
            aspect: wgpu::TextureAspect::All,
        };
        if view == View::Final && !overlay {
            // The finished image, GPU to GPU: no read-back.
            encoder.copy_texture_to_texture(renderer.ldr_texture().as_image_copy(), dst, extent);
            return Ok(None);
        }
        let (image, note) = self.cpu_view(view)?;
        let image = match (overlay, view) {
            (true, v) if v != View::ShadowMap => {
                let scale = renderer.options().scatter_scale.divisor();
                crate::render::mask_overlay(&image, [w, h], scale, &self.last_mask.0, self.last_mask.1)
            }
            _ => image,
        };
        if self.upload.as_ref().is_none_or(|t| t.width() != w || t.height() != h) {
            self.upload = Some(self.ctx.device.create_texture(&wgpu::TextureDescriptor {
                label: Some("viewer upload"),
                size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba8Unorm,
                usage: wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            }));
        }
        let upload = self.upload.as_ref().expect("created above");
        self.ctx.queue.write_texture(
            upload.as_image_copy(),
            bytemuck_bytes(&image),
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * w), rows_per_image: Some(h) },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
        encoder.copy_texture_to_texture(upload.as_image_copy(), dst, extent);
        Ok(note)
    }

    /// `view` made on the CPU at the image size, and a note when it does not apply.
    fn cpu_view(&self, view: View) -> Result<(Vec<[u8; 4]>, Option<String>), String> {
        let renderer = self.renderer()?;
        let ctx = &self.ctx;
        let [w, h] = renderer.size();
        let blank = || vec![[24, 24, 28, 255]; (w * h) as usize];
        Ok(match view {
            View::Final => (renderer.read_ldr(ctx).map_err(message)?, None),
            View::Scattering => {
                let lsctr = renderer.read_lsctr(ctx).map_err(message)?;
                (lsctr.iter().map(|p| tone_map(*p, self.exposure)).collect(), None)
            }
            View::DFront | View::DBack => match renderer.read_shadow_distances(ctx).map_err(message)? {
                Some((front, back)) => (distances_image(&front, &back, view == View::DFront), None),
                None => (blank(), Some("d_front and d_back exist for the hybrid and adaptive methods".into())),
            },
            View::ShadowMap => {
                let (side, depth) = renderer.read_shadow_map(ctx).map_err(message)?;
                (shadow_map_image(side, &depth, [w, h]), None)
            }
        })
    }

    /// Linear radiance of the last frame and its size.
    pub fn radiance(&self) -> Result<([u32; 2], Vec<[f32; 3]>), String> {
        let r = self.renderer()?;
        Ok((r.size(), r.read_radiance(&self.ctx).map_err(message)?))
    }

    /// Reads an `Rgba8Unorm` texture of the window (a screenshot).
    pub fn read_rgba8(&self, texture: &wgpu::Texture) -> Result<Vec<[u8; 4]>, String> {
        readback::read_rgba8(&self.ctx, texture).map_err(message)
    }

    /// GPU errors that no scope caught (e.g. in the window's own passes).
    pub fn take_uncaptured(&self) -> Result<(), String> {
        self.ctx.take_uncaptured().map_err(message)
    }
}

fn bytemuck_bytes(pixels: &[[u8; 4]]) -> &[u8] {
    pixels.as_flattened()
}

/// The composite pass's tone mapping (exposure, ACES fit with its input clamped at 1e4, sRGB
/// encoding), on the CPU.
pub fn tone_map(rgb: [f32; 3], exposure: f32) -> [u8; 4] {
    let f = |c: f32| {
        let x = (c * exposure).min(1.0e4);
        let a = ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0);
        let s = if a <= 0.0031308 { a * 12.92 } else { 1.055 * a.powf(1.0 / 2.4) - 0.055 };
        (s * 255.0 + 0.5).clamp(0.0, 255.0) as u8
    };
    [f(rgb[0]), f(rgb[1]), f(rgb[2]), 255]
}

/// A blue → green → yellow → red ramp of `t` in [0, 1].
pub fn false_colour(t: f32) -> [u8; 4] {
    let t = t.clamp(0.0, 1.0);
    let stops = [[0.10, 0.15, 0.60], [0.05, 0.65, 0.75], [0.45, 0.85, 0.25], [0.98, 0.85, 0.15], [0.85, 0.15, 0.10]];
    let x = t * (stops.len() - 1) as f32;
    let i = (x as usize).min(stops.len() - 2);
    let f = x - i as f32;
    let c = |k: usize| ((stops[i][k] * (1.0 - f) + stops[i + 1][k] * f) * 255.0) as u8;
    [c(0), c(1), c(2), 255]
}

/// `d_front` or `d_back` in false colour on one scale (the largest distance of either);
/// black where no shadow polygon covers the pixel.
pub fn distances_image(front: &[f32], back: &[f32], show_front: bool) -> Vec<[u8; 4]> {
    let covered = |f: f32, b: f32| f.is_finite() && b > 0.0 && b.is_finite();
    let max =
        front.iter().zip(back).filter(|(f, b)| covered(**f, **b)).map(|(_, b)| *b).fold(0.0f32, f32::max).max(1e-6);
    front
        .iter()
        .zip(back)
        .map(
            |(f, b)| {
                if covered(*f, *b) {
                    false_colour((if show_front { *f } else { *b }) / max)
                } else {
                    [0, 0, 0, 255]
                }
            },
        )
        .collect()
}

/// The shadow map's square fitted (nearest texel) into a `size` image, depth in false colour
/// stretched over the range of its casters; black where no caster is (depth 1).
pub fn shadow_map_image(side: u32, depth: &[f32], size: [u32; 2]) -> Vec<[u8; 4]> {
    let [w, h] = size;
    let (lo, hi) = depth.iter().filter(|d| **d < 1.0).fold((1.0f32, 0.0f32), |(lo, hi), d| (lo.min(*d), hi.max(*d)));
    let span = (hi - lo).max(1e-6);
    let square = w.min(h).max(1);
    let (ox, oy) = ((w - square) / 2, (h - square) / 2);
    let mut out = vec![[24, 24, 28, 255]; (w * h) as usize];
    for y in 0..square {
        for x in 0..square {
            let (u, v) =
                ((x as u64 * side as u64 / square as u64) as u32, (y as u64 * side as u64 / square as u64) as u32);
            let d = depth[(v * side + u) as usize];
            out[((oy + y) * w + ox + x) as usize] =
                if d < 1.0 { false_colour(1.0 - (d - lo) / span) } else { [0, 0, 0, 255] };
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tone_mapping_matches_the_composite_pass_at_its_ends() {
        assert_eq!(tone_map([0.0; 3], 1.0), [0, 0, 0, 255]);
        assert_eq!(tone_map([1e30; 3], 1.0), [255, 255, 255, 255]);
        let mid = tone_map([0.18; 3], 1.0);
        assert!(mid[0] > 60 && mid[0] < 200, "{mid:?}");
    }

    #[test]
    fn uncovered_pixels_are_black_and_the_scale_is_shared() {
        let front = [f32::INFINITY, 1.0, 2.0];
        let back = [0.0, 4.0, 2.0];
        let f = distances_image(&front, &back, true);
        assert_eq!(f[0], [0, 0, 0, 255]);
        assert_eq!(distances_image(&front, &back, false)[1], false_colour(1.0));
        assert_eq!(f[2], false_colour(0.5));
    }

    #[test]
    fn the_shadow_map_is_letterboxed() {
        let img = shadow_map_image(2, &[0.5, 1.0, 0.25, 0.75], [8, 4]);
        assert_eq!(img.len(), 32);
        assert_eq!(img[0], [24, 24, 28, 255], "left of the square");
        assert_eq!(img[1], [24, 24, 28, 255]);
        assert_eq!(img[2], false_colour(1.0 - (0.5 - 0.25) / 0.5));
        assert_eq!(img[4], [0, 0, 0, 255], "no caster");
    }
}
