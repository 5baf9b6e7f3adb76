//! The frame's surface inputs, which every scattering pass reads: per pixel `(Ls.rgb, ds)` in
//! one `Rgba32Float` target (the visible surface's direct light and its distance from the eye
//! along the ray, [`NO_SURFACE_DS`] where the ray hits nothing) and a reversed-Z depth buffer
//! (the shadow-volume pass tests against it). The core owns them; each frame either the
//! harness's surface pass (`surface.rs`) or the reconstruction from a host's depth buffer
//! (`host.rs`, `Ls` = 0) writes them.
//!
//! No paper: plumbing for the `Ls` and `ds` of the thesis's (Lin) Eq. 1.

use super::frame::PingPong;
use crate::gpu::targets;

/// `ds` of a pixel whose ray hits no geometry (`NO_SURFACE_DS` in `common.wgsl`; any `ds` of
/// 1e38 or more is read as "no surface"): the ray is integrated through the medium to the fog
/// box's far side, or to infinity when the medium fills all space.
pub const NO_SURFACE_DS: f32 = 3.0e38;

/// Format of the `(Ls, ds)` target.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
/// Format of the surface depth buffer (shared with the shadow-volume pass).
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The `(Ls, ds)` target and the depth buffer.
pub struct SurfaceTargets {
    /// `(Ls.rgb, ds)` per pixel (this frame's and last frame's with history).
    pub texture: PingPong<wgpu::Texture>,
    /// Views of [`Self::texture`].
    pub view: PingPong<wgpu::TextureView>,
    /// The depth buffer (read by the shadow-volume pass).
    pub depth_view: wgpu::TextureView,
}

impl SurfaceTargets {
    /// The targets for images of `size`, with last frame's `(Ls, ds)` kept (`history`) or not.
    pub fn new(device: &wgpu::Device, size: [u32; 2], history: bool) -> Self {
        let texture = PingPong::new(history, |_| targets::render_target(device, "surface (Ls, ds)", size, FORMAT));
        // Sampled too: a host of the library may read it as its depth buffer (the tests do).
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
        let depth = targets::texture(device, "surface depth", targets::extent(size), 1, DEPTH_FORMAT, usage);
        let view = texture.map(|t| t.create_view(&Default::default()));
        let depth_view = depth.create_view(&Default::default());
        Self { texture, view, depth_view }
    }
}
