//! The froxel method, what Unreal, Godot and Unity HDRP ship (Wronski, "Volumetric Fog",
//! SIGGRAPH 2014; Hillaire, "Physically Based and Unified Volumetric Rendering in Frostbite",
//! SIGGRAPH 2015): a frustum-aligned voxel grid, [`FroxelOptions::tile`] pixels per froxel in x
//! and y and [`FroxelOptions::slices`] slices in view depth (even spacing below
//! [`FroxelOptions::depth_scale`], exponential beyond), in three compute passes
//! (`froxel.wgsl`):
//!
//! 1. `froxel inject`: per froxel, the in-scattered radiance per metre at one point jittered
//!    inside it, from the shadow map, with the light, phase and attenuation functions of the
//!    other methods (`common.wgsl`); with [`FroxelOptions::history`] > 0 blended with last
//!    frame's grid, the jitter changing every frame (the engines' temporal reprojection; the
//!    camera is that of last frame whenever the history is kept, so the reprojection is the
//!    identity, and the history is dropped when the camera, light, medium or settings change);
//! 2. `froxel integrate`: per column, front to back, in-scattering and transmittance
//!    (Hillaire's energy-conserving integral over each slice);
//! 3. `froxel lookup`: per scattering pixel, trilinear interpolation of the integrated grid at
//!    the pixel's depth into the `Lsctr` target (the naive pass's), so that upsampling,
//!    composite and read-backs are those of every method.
//!
//! Without history the jitter is fixed per froxel, so a frame is a deterministic function of
//! the scene state, as with the other methods.

use bytemuck::{Pod, Zeroable};

use super::compute::{self, Over};
use super::frame::{FrameResources, PingPong};
use super::shader::{Shader, COMMON_WGSL};
use crate::error::{Error, Result};
use crate::gpu::pipeline::{self, Slot};
use crate::gpu::profiling::PassTimer;

const WGSL: &str = include_str!("../shaders/froxel.wgsl");
const PRELUDE: &[&str] = &[COMMON_WGSL];
const INJECT: Shader = Shader { label: "froxel inject", prelude: PRELUDE, wgsl: WGSL, defines: &["INJECT"] };
const INJECT_HISTORY: Shader =
    Shader { label: "froxel inject history", prelude: PRELUDE, wgsl: WGSL, defines: &["INJECT", "HISTORY"] };
const INTEGRATE: Shader = Shader { label: "froxel integrate", prelude: PRELUDE, wgsl: WGSL, defines: &["INTEGRATE"] };
const LOOKUP: Shader = Shader { label: "froxel lookup", prelude: PRELUDE, wgsl: WGSL, defines: &["LOOKUP"] };
/// The pass's shaders.
#[cfg(test)]
pub const SHADERS: &[Shader] = &[INJECT, INJECT_HISTORY, INTEGRATE, LOOKUP];

/// The froxel grid (Wronski 2014's defaults: 1/8 of the screen in x and y, 64 slices).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FroxelOptions {
    /// Image pixels per froxel along x and y (1–64; default 8).
    pub tile: u32,
    /// Depth slices (1–1024; default 64).
    pub slices: u32,
    /// View depth `c` (m) of the slice distribution `w(z) = ln(1 + z/c) / ln(1 + far/c)`: even
    /// spacing well below `c`, exponential well beyond; `None`: far / 16, far being the
    /// farthest point of the scene from the eye over the animation.
    pub depth_scale: Option<f32>,
    /// Weight of last frame's grid in each froxel, in [0, 1) (0: no history; the engines use
    /// about 0.9).
    pub history: f32,
}

impl Default for FroxelOptions {
    fn default() -> Self {
        Self { tile: 8, slices: 64, depth_scale: None, history: 0.0 }
    }
}

impl FroxelOptions {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<()> {
        if !(1..=64).contains(&self.tile) {
            return Err(Error::InvalidOption(format!("froxel tile must be in [1, 64] pixels, got {}", self.tile)));
        }
        if !(1..=1024).contains(&self.slices) {
            return Err(Error::InvalidOption(format!("froxel slices must be in [1, 1024], got {}", self.slices)));
        }
        if let Some(c) = self.depth_scale {
            if !(c.is_finite() && c > 0.0) {
                return Err(Error::InvalidOption(format!("froxel depth scale must be a positive length, got {c}")));
            }
        }
        if !(0.0..1.0).contains(&self.history) {
            return Err(Error::InvalidOption(format!("froxel history must be in [0, 1), got {}", self.history)));
        }
        Ok(())
    }

    /// Checks that the grid for an image of `size` fits one storage buffer of the device
    /// (16 bytes per froxel within `max_storage_buffer_binding_size` and `max_buffer_size`).
    pub fn check_fits(&self, size: [u32; 2], limits: &wgpu::Limits) -> Result<()> {
        let [gx, gy, gz] = self.grid(size);
        let bytes = gx as u64 * gy as u64 * gz as u64 * 16;
        let max = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
        if bytes > max {
            return Err(Error::InvalidOption(format!(
                "a froxel grid of {gx}x{gy}x{gz} takes {bytes} bytes, over the device's {max}-byte storage buffers: use larger tiles or fewer slices"
            )));
        }
        Ok(())
    }

    /// Froxels along x, y and z for an image of `size`.
    pub fn grid(&self, size: [u32; 2]) -> [u32; 3] {
        [size[0].div_ceil(self.tile), size[1].div_ceil(self.tile), self.slices]
    }
}

/// What a frame's grid depends on besides the options.
#[derive(Clone, Copy, Debug)]
pub struct GridFrame {
    /// The view depth the grid reaches (m).
    pub far: f32,
    /// Whether last frame's grid belongs to this camera, light, medium and settings (blended in
    /// only then, with the options' weight).
    pub history: bool,
    /// The renderer's frame sequence number: seeds the jitter when there is history.
    pub sequence: u64,
}

/// Mirrored in `froxel.wgsl` as `FroxelParams`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct FroxelParams {
    grid: [u32; 4],
    depth: [f32; 4],
    seed: [u32; 4],
}

/// The three passes, the grids and the parameters.
pub struct FroxelPass {
    options: FroxelOptions,
    /// Froxels along x, y and z.
    grid: [u32; 3],
    scatter_size: [u32; 2],
    params: wgpu::Buffer,
    inject: wgpu::ComputePipeline,
    integrate: wgpu::ComputePipeline,
    lookup: wgpu::ComputePipeline,
    /// Slot k writes injected grid k (and reads grid k + 1, last frame's, with history).
    inject_groups: PingPong<wgpu::BindGroup>,
    /// Slot k integrates injected grid k.
    integrate_groups: PingPong<wgpu::BindGroup>,
    /// One per slot of the surface target.
    lookup_groups: PingPong<wgpu::BindGroup>,
}

fn buffer_entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry { binding, resource: buffer.as_entire_binding() }
}

fn view_entry(binding: u32, view: &wgpu::TextureView) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry { binding, resource: wgpu::BindingResource::TextureView(view) }
}

impl FroxelPass {
    /// Creates the passes for an image of `size`, writing `lsctr` (`Rgba32Float` storage, of
    /// `scatter_size`) from `surface`'s `ds`.
    pub fn new(
        device: &wgpu::Device,
        frame: &FrameResources,
        surface: &PingPong<wgpu::TextureView>,
        lsctr: &wgpu::TextureView,
        size: [u32; 2],
        scatter_size: [u32; 2],
        options: FroxelOptions,
    ) -> Self {
        let grid = options.grid(size);
        let history = options.history > 0.0;
        let bytes = grid.iter().map(|&n| n as u64).product::<u64>() * 16;
        let storage = |label: &str| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes,
                usage: wgpu::BufferUsages::STORAGE,
                mapped_at_creation: false,
            })
        };
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("froxel params"),
            size: std::mem::size_of::<FroxelParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let injected = PingPong::new(history, |_| storage("froxel injected"));
        let integrated = storage("froxel integrated");
        let stages = wgpu::ShaderStages::COMPUTE;
        let (write, read) = (Slot::Buffer { read_only: false }, Slot::Buffer { read_only: true });
        let inject_slots: &[Slot] = if history { &[Slot::Uniform, write, read] } else { &[Slot::Uniform, write] };
        let inject_layout = pipeline::layout(device, "froxel inject layout", stages, inject_slots);
        let inject_groups = PingPong::like(&injected, |k| {
            let mut entries = vec![buffer_entry(0, &params), buffer_entry(1, injected.slot(k))];
            if history {
                entries.push(buffer_entry(2, injected.slot(k + 1)));
            }
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("froxel inject"),
                layout: &inject_layout,
                entries: &entries,
            })
        });
        let integrate_layout =
            pipeline::layout(device, "froxel integrate layout", stages, &[Slot::Uniform, read, write]);
        let integrate_groups = PingPong::like(&inject_groups, |k| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("froxel integrate"),
                layout: &integrate_layout,
                entries: &[buffer_entry(0, &params), buffer_entry(1, injected.slot(k)), buffer_entry(2, &integrated)],
            })
        });
        let lookup_slots = [Slot::Uniform, read, Slot::Texture, Slot::Storage(super::scatter::FORMAT)];
        let lookup_layout = pipeline::layout(device, "froxel lookup layout", stages, &lookup_slots);
        let lookup_groups = PingPong::like(surface, |k| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("froxel lookup"),
                layout: &lookup_layout,
                entries: &[
                    buffer_entry(0, &params),
                    buffer_entry(1, &integrated),
                    view_entry(2, surface.slot(k)),
                    view_entry(3, lsctr),
                ],
            })
        });
        let build = |shader: &Shader, layout: &wgpu::BindGroupLayout| {
            pipeline::compute(device, shader.label, &shader.module(device), Some(&[&frame.layout, layout]), "main")
        };
        Self {
            options,
            grid,
            scatter_size,
            params,
            inject: build(if history { &INJECT_HISTORY } else { &INJECT }, &inject_layout),
            integrate: build(&INTEGRATE, &integrate_layout),
            lookup: build(&LOOKUP, &lookup_layout),
            inject_groups,
            integrate_groups,
            lookup_groups,
        }
    }

    /// Records the three passes for `grid_frame`.
    pub fn record(
        &self,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        grid_frame: GridFrame,
        timer: &mut PassTimer,
    ) {
        let GridFrame { far, history, sequence } = grid_frame;
        let c = self.options.depth_scale.unwrap_or(far / 16.0);
        let temporal = self.options.history > 0.0;
        let weight = if temporal && history { self.options.history } else { 0.0 };
        let [gx, gy, gz] = self.grid;
        let params = FroxelParams {
            grid: [gx, gy, gz, self.options.tile],
            depth: [far, c, 1.0 / (1.0 + far / c).ln(), weight],
            seed: [if temporal { sequence as u32 } else { 0 }, 0, 0, 0],
        };
        queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        let g0 = frame.bind_group();
        let inject = [g0, self.inject_groups.current(frame)];
        compute::dispatch(encoder, "froxel inject", &self.inject, inject, Over::Pixels([gx, gy * gz]), timer);
        let integrate = [g0, self.integrate_groups.current(frame)];
        compute::dispatch(encoder, "froxel integrate", &self.integrate, integrate, Over::Pixels([gx, gy]), timer);
        let lookup = [g0, self.lookup_groups.current(frame)];
        compute::dispatch(encoder, "froxel lookup", &self.lookup, lookup, Over::Pixels(self.scatter_size), timer);
    }
}
