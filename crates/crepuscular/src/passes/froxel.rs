//! The froxel method, what Unreal, Godot and Unity HDRP ship (Wronski, "Volumetric Fog",
//! SIGGRAPH 2014; Hillaire, "Physically Based and Unified Volumetric Rendering in Frostbite",
//! SIGGRAPH 2015): a frustum-aligned voxel grid, [`FroxelOptions::tile`] pixels per froxel in x
//! and y and [`FroxelOptions::slices`] slices in view depth (even spacing below
//! [`FroxelOptions::depth_scale`], exponential beyond), in three compute passes
//! (`froxel.wgsl`):
//!
//! 1. `froxel inject`: per froxel, the in-scattered radiance per metre at its centre, from the
//!    shadow map, with the light, phase and attenuation functions of the other methods
//!    (`common.wgsl`); with [`FroxelOptions::history`] > 0 at one point a frame, the same Halton
//!    (2, 3, 5) offset in every froxel (Unreal's `VolumetricFogTemporalRandom`, Godot's
//!    per-frame jitter), blended with last frame's grid, and where there is no history the mean
//!    of [`HISTORY_MISS_SAMPLES`] such points (Unreal's history-miss supersampling) (the
//!    engines' temporal reprojection; the camera is that of last frame whenever the history is
//!    kept, so the reprojection is the identity, and the history is dropped when the camera,
//!    light, medium or settings change);
//! 2. `froxel integrate`: per column, front to back, in-scattering and transmittance
//!    (Hillaire's energy-conserving integral over each slice);
//! 3. `froxel lookup`: per scattering pixel, trilinear interpolation of the integrated grid at
//!    the pixel's depth into the `Lsctr` target (the naive pass's), so that upsampling,
//!    composite and read-backs are those of every method.
//!
//! Without history every froxel is sampled at its centre, so a frame is a deterministic function
//! of the scene state, as with the other methods.

use bytemuck::{Pod, Zeroable};

use super::compute::{self, Over};
use super::frame::{FrameResources, PingPong};
use super::shader::{Shader, COMMON_WGSL};
use crate::error::{Error, Result};
use crate::gpu::pipeline::{self, Slot};
use crate::gpu::profiling::PassTimer;
pub use crate::options::FroxelOptions;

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

impl FroxelOptions {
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
    /// The renderer's frame sequence number: picks the Halton point when there is history.
    pub sequence: u64,
}

/// Mirrored in `froxel.wgsl` as `FroxelParams`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct FroxelParams {
    grid: [u32; 4],
    depth: [f32; 4],
    samples: [u32; 4],
    offsets: [[f32; 4]; HISTORY_MISS_SAMPLES],
}

/// Points injected per froxel where a temporal grid has no history (Unreal's
/// r.VolumetricFog.HistoryMissSupersampleCount default): the Halton points of this frame and the
/// three before it, so that the first frame after a reset is not one noisy sample.
pub const HISTORY_MISS_SAMPLES: usize = 4;

/// Element `index` of the Halton sequence in `base` (radical inverse; 0 at index 0).
pub fn halton(mut index: u32, base: u32) -> f32 {
    let (mut f, mut r) = (1.0f64, 0.0f64);
    while index > 0 {
        f /= base as f64;
        r += f * (index % base) as f64;
        index /= base;
    }
    r as f32
}

/// The offset inside a froxel that frame `sequence` of a temporal grid samples, the same for
/// every froxel (as Unreal's `VolumetricFogTemporalRandom`): the Halton (2, 3, 5) point of index
/// `1 + sequence mod 1024` (index 0, the cell's corner, is skipped).
pub fn temporal_offset(sequence: u64) -> [f32; 3] {
    let index = 1 + (sequence % 1024) as u32;
    [halton(index, 2), halton(index, 3), halton(index, 5)]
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
        // Without history the cell centre (what the engines take with their jitter off); with it
        // this frame's Halton point, or the mean of the last four where the history is missing.
        let mut offsets = [[0.5f32; 4]; HISTORY_MISS_SAMPLES];
        let samples = match (temporal, history) {
            (false, _) => 1,
            (true, true) => {
                let [x, y, z] = temporal_offset(sequence);
                offsets[0] = [x, y, z, 0.0];
                1
            }
            (true, false) => {
                for (n, o) in offsets.iter_mut().enumerate() {
                    let [x, y, z] = temporal_offset(sequence.wrapping_sub(n as u64));
                    *o = [x, y, z, 0.0];
                }
                HISTORY_MISS_SAMPLES as u32
            }
        };
        let params = FroxelParams {
            grid: [gx, gy, gz, self.options.tile],
            depth: [far, c, 1.0 / (1.0 + far / c).ln(), weight],
            samples: [samples, 0, 0, 0],
            offsets,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halton_points_are_the_radical_inverses_and_fill_the_cell() {
        // Base 2: 1/2, 1/4, 3/4, 1/8; base 3: 1/3, 2/3, 1/9.
        let b2: Vec<f32> = (1..=4).map(|i| halton(i, 2)).collect();
        assert_eq!(b2, [0.5, 0.25, 0.75, 0.125]);
        let b3: Vec<f32> = (1..=3).map(|i| halton(i, 3)).collect();
        assert!(
            (b3[0] - 1.0 / 3.0).abs() < 1e-7 && (b3[1] - 2.0 / 3.0).abs() < 1e-7 && (b3[2] - 1.0 / 9.0).abs() < 1e-7
        );
        // 64 frames' points: inside the cell, each octant of it visited (a low-discrepancy
        // sequence, not one corner over and over), and no two alike.
        let points: Vec<[f32; 3]> = (0..64).map(temporal_offset).collect();
        assert!(points.iter().flatten().all(|v| (0.0..1.0).contains(v)));
        let octants: std::collections::BTreeSet<u32> = points
            .iter()
            .map(|p| (p[0] >= 0.5) as u32 | ((p[1] >= 0.5) as u32) << 1 | ((p[2] >= 0.5) as u32) << 2)
            .collect();
        assert_eq!(octants.len(), 8);
        for (a, p) in points.iter().enumerate() {
            assert!(points[a + 1..].iter().all(|q| q != p), "point {a} repeats");
        }
    }

    fn with_scale(depth_scale: f32, slices: u32) -> FroxelOptions {
        FroxelOptions { depth_scale: Some(depth_scale), slices, ..FroxelOptions::default() }
    }

    #[test]
    fn depth_scale_is_bounded_and_the_error_names_field_and_range() {
        // Issue 24: 1e8 m rendered all zeros (1 + far/c rounds to 1 in f32, the slice factor
        // 1 / ln(1 + far/c) is infinite). Refused now, naming the field and the range.
        for bad in [1e8, 1e5, 0.01, 0.0, -1.0, f32::NAN, f32::INFINITY] {
            let err = with_scale(bad, 64).validate().expect_err(&format!("{bad} accepted")).to_string();
            assert!(
                err.contains("depth_scale") && err.contains("[0.02, 25000] m") && err.contains("64 slices"),
                "{err}"
            );
        }
        // The range's ends are accepted; the upper end shrinks as the slices grow.
        for ok in [0.02, 1.0, 25_000.0] {
            with_scale(ok, 64).validate().unwrap_or_else(|e| panic!("{ok}: {e}"));
        }
        let err = with_scale(2000.0, 1024).validate().unwrap_err().to_string();
        assert!(err.contains("[0.02, 1562.5] m") && err.contains("1024 slices"), "{err}");
    }

    #[test]
    fn at_the_largest_depth_scale_slices_stay_distinct_in_f32() {
        // The bound's derivation, checked: the smallest grid the renderer makes reaches 2.05 m.
        let far = crate::light::far_plane(0.0);
        // 1.05 + 1 in f32: 2.05 to within rounding (1e-6 is some ten f32 steps there).
        assert!((far - 2.05).abs() < 1e-6, "{far}");
        for slices in [1, 64, 1024] {
            let c = FroxelOptions::max_depth_scale(slices);
            let n = slices as f32;
            // As `record` and `slice_of` compute it, in f32, with WGSL's log error bound
            // (2^-21 absolute on [0.5, 2]) added either way.
            let inv = 1.0 / (1.0 + far / c).ln();
            let exact = (1.0 + f64::from(far) / f64::from(c)).ln();
            for k in 0..=slices {
                // Slice boundary k, exactly (f64), then rounded to f32 as a depth would be.
                let z = (f64::from(c) * ((f64::from(k) / f64::from(slices) * exact).exp() - 1.0)) as f32;
                for error in [-1.0 / (1u32 << 21) as f32, 1.0 / (1u32 << 21) as f32] {
                    let s = n * ((1.0 + z / c).ln() + error) * inv;
                    // Within half a slice of where it belongs: slices do not merge or swap.
                    assert!((s - k as f32).abs() < 0.5, "{slices} slices, c = {c}: boundary {k} at {s}");
                }
            }
        }
        // The failure the bound prevents: at 1e8 m the slice factor is infinite.
        assert!((1.0 / (1.0 + far / 1e8f32).ln()).is_infinite());
    }
}
