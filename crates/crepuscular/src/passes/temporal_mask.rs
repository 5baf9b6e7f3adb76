//! Temporal reuse masks (the thesis's contribution, and our exact mask beyond it; DESIGN §4):
//! which scattering pixels must be recomputed this frame, as a per-pixel mask grouped into 8×8
//! tiles and a compact list of the tiles with any pixel set (each with its 64-bit pixel mask),
//! with an indirect dispatch, so the scattering pass runs only there, only on the set pixels,
//! and every other pixel keeps last frame's `Lsctr`.
//!
//! - [`MaskKind::All`]: every tile (a full recompute; also the reference of `--check`, which
//!   must take the very same path).
//! - [`MaskKind::Exact`]: a pixel is recomputed iff an input of its computation changed: its
//!   `ds`, `d_front`, `d_back` (bit-wise), or a shadow-map texel one of its lookups reads. The
//!   last is tested through a max-mip pyramid of the changed-texel bitmap along the ray's
//!   light-space footprint, so its cost does not grow with triangle count. Since the scattering
//!   of a pixel is a pure function of exactly those inputs (fixed jitter, frame-independent
//!   projections), reuse is then bit-exact for any motion.
//!
//! History: the inputs of the last frame (`surface`, `d_front`, `d_back`, shadow map) are
//! copied at the end of each frame ([`TemporalMask::record_history`]).

use super::compute::{self, TileList};
use super::frame::FrameResources;
use crate::gpu::profiling::PassTimer;

/// Which mask selects the recomputed tiles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MaskKind {
    /// Every tile.
    All,
    /// Exactly the pixels whose inputs changed.
    Exact,
    /// The thesis's: moving objects and their shadow volumes at both poses, depth test off.
    Thesis,
}

impl MaskKind {
    /// Command-line name.
    pub fn name(self) -> &'static str {
        match self {
            MaskKind::All => "all",
            MaskKind::Exact => "exact",
            MaskKind::Thesis => "thesis",
        }
    }
}

/// How tightly the exact mask tests a pixel. Every precision selects a superset of the pixels
/// whose value changes (so each reuses bit-exactly); a tighter one recomputes fewer pixels but
/// costs more to test. Which is cheaper overall depends on the adapter and the motion, so by
/// default the renderer measures and picks (see `renderer`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// `ds`, `d_front`, `d_back` and the whole ray's light-space footprint.
    Coarse,
    /// And the planning lookups and 8 runs of marched samples' footprints.
    Runs,
    /// And each sample of a flagged run, looked up in both maps.
    Fine,
}

impl Precision {
    /// Every precision, coarsest first.
    pub const ALL: [Precision; 3] = [Precision::Coarse, Precision::Runs, Precision::Fine];

    /// Command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Precision::Coarse => "coarse",
            Precision::Runs => "runs",
            Precision::Fine => "fine",
        }
    }

    fn define(self) -> &'static str {
        match self {
            Precision::Coarse => "COARSE",
            Precision::Runs => "RUNS",
            Precision::Fine => "FINE",
        }
    }
}

/// Source of the exact mask at `precision`, for hybrid (`d_front`, `d_back` tested) or naive rays.
pub fn exact_source(hybrid: bool, precision: Precision) -> String {
    let mut defines = vec!["EXACT", precision.define()];
    if hybrid {
        defines.push("HYBRID");
    }
    super::shader_source(&super::shader_variant(include_str!("../shaders/temporal_mask.wgsl"), &defines))
}

/// Tile edge in scattering pixels.
pub const TILE: u32 = 8;

/// A listed tile: its position in the tile grid and the pixels of it that were recomputed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MaskTile {
    /// `[column, row]` in the grid of 8×8 tiles.
    pub position: [u32; 2],
    /// Bit `i` set: pixel `(i % 8, i / 8)` of the tile was recomputed.
    pub pixels: u64,
}

impl MaskTile {
    /// Whether pixel `(x, y)` of the tile (each in `0..8`) was recomputed.
    pub fn has(&self, x: u32, y: u32) -> bool {
        self.pixels >> (y * TILE + x) & 1 == 1
    }
}

/// The inputs of the current frame the mask compares against the last one.
pub struct MaskInputs<'a> {
    /// `(Ls, ds)` target.
    pub surface: &'a wgpu::Texture,
    /// `d_front`, `d_back` (hybrid), or `None` (naive).
    pub distances: Option<(&'a wgpu::Texture, &'a wgpu::Texture)>,
    /// The shadow map (depth array).
    pub shadow_map: &'a wgpu::Texture,
    /// The thesis mask's coverage target, when that mask is used.
    pub thesis: Option<&'a wgpu::TextureView>,
}

/// Tile lists, masks and the history they compare against.
pub struct TemporalMask {
    grid: [u32; 2],
    tiles: wgpu::Buffer,
    dispatch: wgpu::Buffer,
    readback: wgpu::Buffer,
    tiles_group: wgpu::BindGroup,
    all: wgpu::ComputePipeline,
    all_group: wgpu::BindGroup,
    exact: [wgpu::ComputePipeline; 3],
    exact_compact: wgpu::ComputePipeline,
    exact_group: wgpu::BindGroup,
    thesis: Option<(wgpu::ComputePipeline, wgpu::ComputePipeline, wgpu::BindGroup)>,
    tile_flags: wgpu::Buffer,
    surface_prev: wgpu::Texture,
    distances_prev: Option<(wgpu::Texture, wgpu::Texture)>,
    shadow_prev: wgpu::Texture,
    diff: wgpu::ComputePipeline,
    diff_group: wgpu::BindGroup,
    reduce: wgpu::ComputePipeline,
    reduce_groups: Vec<(wgpu::BindGroup, u32)>,
    pyramid_size: u32,
    shadow_layers: u32,
}

fn copy_target(device: &wgpu::Device, like: &wgpu::Texture, label: &str) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: like.size(),
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: like.format(),
        usage: wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    })
}

impl TemporalMask {
    /// Creates the tile list for scattering at `scatter_size`, masks reading `inputs`.
    pub fn new(
        device: &wgpu::Device,
        frame: &FrameResources,
        tiles_layout: &wgpu::BindGroupLayout,
        inputs: &MaskInputs<'_>,
        scatter_size: [u32; 2],
    ) -> Self {
        let grid = [scatter_size[0].div_ceil(TILE), scatter_size[1].div_ceil(TILE)];
        let count = (grid[0] * grid[1]) as u64;
        let tiles = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("temporal::tiles"),
            size: 12 * count,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let dispatch = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("temporal::dispatch"),
            size: 12,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::INDIRECT
                | wgpu::BufferUsages::COPY_DST
                | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("temporal::tiles readback"),
            size: 12 + 12 * count,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let tiles_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("temporal::tile list"),
            layout: tiles_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: tiles.as_entire_binding() }],
        });

        let wgsl = include_str!("../shaders/temporal_mask.wgsl");
        let hybrid = inputs.distances.is_some();
        let all_layout = mask_layout(device, "temporal mask all layout", &[]);
        let mut exact_textures = vec![(2, false), (3, false)];
        if hybrid {
            exact_textures.extend([(4, false), (5, false), (6, false), (7, false)]);
        }
        exact_textures.push((8, true));
        exact_textures.push((11, false));
        let exact_layout = mask_layout(device, "temporal mask exact layout", &exact_textures);
        let all = compute::pipeline_entry(
            device,
            "temporal mask all",
            &super::shader_source(&super::shader_variant(wgsl, &["ALL"])),
            &[&frame.layout, &all_layout],
            "compact",
        );
        let exact = Precision::ALL.map(|p| {
            let source = exact_source(hybrid, p);
            compute::pipeline_with(device, "temporal mask exact", &source, &[&frame.layout, &exact_layout])
        });
        let exact_compact = compute::pipeline_entry(
            device,
            "temporal mask exact compact",
            &exact_source(hybrid, Precision::Coarse),
            &[&frame.layout, &exact_layout],
            "compact",
        );
        let tile_flags = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("temporal::tile pixel masks"),
            size: 8 * count,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let buffer_entries = |b| {
            vec![
                wgpu::BindGroupEntry { binding: 0, resource: tiles.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: dispatch.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 9, resource: tile_flags.as_entire_binding() },
            ]
            .into_iter()
            .chain(b)
            .collect::<Vec<_>>()
        };
        let all_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("temporal mask all"),
            layout: &all_layout,
            entries: &buffer_entries(vec![]),
        });

        let surface_prev = copy_target(device, inputs.surface, "temporal::surface prev");
        let distances_prev = inputs.distances.map(|(f, b)| {
            (copy_target(device, f, "temporal::front prev"), copy_target(device, b, "temporal::back prev"))
        });
        let shadow_size = inputs.shadow_map.width();
        let shadow_layers = inputs.shadow_map.depth_or_array_layers();
        let shadow_prev = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("temporal::shadow map prev"),
            size: inputs.shadow_map.size(),
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: inputs.shadow_map.format(),
            usage: wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        // Level 0 is the shadow map's size rounded up to a power of two, so that every level is
        // exactly half the one below: texel `i` of a level covers texels `2i` and `2i + 1` of
        // the level below at every size. With mip sizes rounded down (`size >> level`), an odd
        // level's last row and column never reached the level above, and a lookup there read
        // past the level's edge (an empty interval): changed texels went unseen (issue 9).
        // Texels past the shadow map's edge hold the empty interval.
        let pyramid_size = shadow_size.next_power_of_two();
        let levels = pyramid_size.ilog2() + 1;
        let pyramid = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("temporal::changed texels"),
            size: wgpu::Extent3d { width: pyramid_size, height: pyramid_size, depth_or_array_layers: shadow_layers },
            mip_level_count: levels,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rg32Uint,
            usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let array_view = |t: &wgpu::Texture, base: u32, count: Option<u32>| {
            t.create_view(&wgpu::TextureViewDescriptor {
                dimension: Some(wgpu::TextureViewDimension::D2Array),
                base_mip_level: base,
                mip_level_count: count,
                ..Default::default()
            })
        };
        let diff_src = include_str!("../shaders/shadow_diff.wgsl");
        let diff = compute_auto(device, "shadow diff", diff_src, "diff");
        let reduce = compute_auto(device, "shadow diff reduce", diff_src, "reduce");
        let diff_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow diff"),
            layout: &diff.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&array_view(inputs.shadow_map, 0, None)),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&array_view(&shadow_prev, 0, None)),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(&array_view(&pyramid, 0, Some(1))),
                },
            ],
        });
        let reduce_groups = (1..levels)
            .map(|level| {
                let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("shadow diff reduce"),
                    layout: &reduce.get_bind_group_layout(0),
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 3,
                            resource: wgpu::BindingResource::TextureView(&array_view(&pyramid, level - 1, Some(1))),
                        },
                        wgpu::BindGroupEntry {
                            binding: 4,
                            resource: wgpu::BindingResource::TextureView(&array_view(&pyramid, level, Some(1))),
                        },
                    ],
                });
                (group, pyramid_size >> level)
            })
            .collect();
        let view = |t: &wgpu::Texture| t.create_view(&Default::default());
        let mut exact_entries: Vec<(u32, wgpu::TextureView)> =
            vec![(2, view(inputs.surface)), (3, view(&surface_prev))];
        if let (Some((f, b)), Some((fp, bp))) = (inputs.distances, &distances_prev) {
            exact_entries.extend([(4, view(f)), (5, view(fp)), (6, view(b)), (7, view(bp))]);
        }
        exact_entries.push((8, array_view(&pyramid, 0, None)));
        exact_entries.push((11, array_view(&shadow_prev, 0, None)));
        let thesis = inputs.thesis.map(|view| {
            let layout = mask_layout(device, "temporal mask thesis layout", &[(10, false)]);
            let source = super::shader_source(&super::shader_variant(wgsl, &["THESIS"]));
            let groups = [&frame.layout, &layout];
            let main = compute::pipeline_with(device, "temporal mask thesis", &source, &groups);
            let compact = compute::pipeline_entry(device, "temporal mask thesis compact", &source, &groups, "compact");
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("temporal mask thesis"),
                layout: &layout,
                entries: &buffer_entries(vec![wgpu::BindGroupEntry {
                    binding: 10,
                    resource: wgpu::BindingResource::TextureView(view),
                }]),
            });
            (main, compact, group)
        });
        let exact_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("temporal mask exact"),
            layout: &exact_layout,
            entries: &buffer_entries(
                exact_entries
                    .iter()
                    .map(|(b, v)| wgpu::BindGroupEntry { binding: *b, resource: wgpu::BindingResource::TextureView(v) })
                    .collect(),
            ),
        });
        Self {
            grid,
            tiles,
            dispatch,
            readback,
            tiles_group,
            all,
            all_group,
            exact,
            exact_compact,
            exact_group,
            thesis,
            tile_flags,
            surface_prev,
            distances_prev,
            shadow_prev,
            diff,
            diff_group,
            reduce,
            reduce_groups,
            pyramid_size,
            shadow_layers,
        }
    }

    /// Per-tile pixel masks (two `u32` per tile, row-major; bit `i` of the pair: pixel
    /// `(i % 8, i / 8)`) set by the last mask.
    pub fn tile_flags(&self) -> &wgpu::Buffer {
        &self.tile_flags
    }

    /// The tile list for the scattering pass.
    pub fn tile_list(&self) -> TileList<'_> {
        TileList { group: &self.tiles_group, dispatch: &self.dispatch }
    }

    /// Records the mask `kind` (the exact one at `precision`) and the tile compaction. The thesis
    /// mask needs its raster recorded before.
    pub fn record(
        &self,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        kind: MaskKind,
        precision: Precision,
        timer: &mut PassTimer,
    ) {
        queue.write_buffer(&self.dispatch, 0, bytemuck::cast_slice(&[0u32, 1, 1]));
        if kind == MaskKind::Exact {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("changed texels"),
                timestamp_writes: timer.compute("changed texels"),
            });
            pass.set_pipeline(&self.diff);
            pass.set_bind_group(0, &self.diff_group, &[]);
            pass.dispatch_workgroups(self.pyramid_size.div_ceil(8), self.pyramid_size.div_ceil(8), self.shadow_layers);
            pass.set_pipeline(&self.reduce);
            for (group, size) in &self.reduce_groups {
                pass.set_bind_group(0, group, &[]);
                pass.dispatch_workgroups(size.div_ceil(8), size.div_ceil(8), self.shadow_layers);
            }
        }
        let tiles = self.grid[0] * self.grid[1];
        if kind != MaskKind::All {
            encoder.clear_buffer(&self.tile_flags, 0, None);
        }
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("mask"),
            timestamp_writes: timer.compute("mask"),
        });
        pass.set_bind_group(0, &frame.bind_group, &[]);
        match kind {
            MaskKind::All => {
                pass.set_pipeline(&self.all);
                pass.set_bind_group(1, &self.all_group, &[]);
            }
            MaskKind::Exact => {
                pass.set_pipeline(&self.exact[precision as usize]);
                pass.set_bind_group(1, &self.exact_group, &[]);
                pass.dispatch_workgroups(self.grid[0], self.grid[1], 1);
                pass.set_pipeline(&self.exact_compact);
            }
            MaskKind::Thesis => {
                let (main, compact, group) = self.thesis.as_ref().expect("thesis mask requested but not built");
                pass.set_pipeline(main);
                pass.set_bind_group(1, group, &[]);
                pass.dispatch_workgroups(self.grid[0], self.grid[1], 1);
                pass.set_pipeline(compact);
            }
        }
        pass.dispatch_workgroups(tiles.div_ceil(64), 1, 1);
    }

    /// Records the copies that make this frame's inputs the next frame's history.
    pub fn record_history(&self, encoder: &mut wgpu::CommandEncoder, inputs: &MaskInputs<'_>) {
        encoder.copy_texture_to_texture(
            inputs.surface.as_image_copy(),
            self.surface_prev.as_image_copy(),
            inputs.surface.size(),
        );
        if let (Some((f, b)), Some((fp, bp))) = (inputs.distances, &self.distances_prev) {
            encoder.copy_texture_to_texture(f.as_image_copy(), fp.as_image_copy(), f.size());
            encoder.copy_texture_to_texture(b.as_image_copy(), bp.as_image_copy(), b.size());
        }
        encoder.copy_texture_to_texture(
            inputs.shadow_map.as_image_copy(),
            self.shadow_prev.as_image_copy(),
            inputs.shadow_map.size(),
        );
    }

    /// Records the copy of the tile list for [`Self::read_tiles`].
    pub fn record_tile_readback(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.copy_buffer_to_buffer(&self.dispatch, 0, &self.readback, 0, 12);
        encoder.copy_buffer_to_buffer(&self.tiles, 0, &self.readback, 12, self.tiles.size());
    }

    /// The tiles listed in the last frame with their recomputed pixels, after the frame finished.
    pub fn read_tiles(&self, ctx: &crate::gpu::GpuContext) -> crate::Result<Vec<MaskTile>> {
        let slice = self.readback.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        ctx.wait_idle()?;
        let err = |e: String| crate::Error::Device(format!("reading the tile list: {e}"));
        rx.recv().map_err(|e| err(e.to_string()))?.map_err(|e| err(e.to_string()))?;
        let words: Vec<u32> =
            bytemuck::cast_slice(&slice.get_mapped_range().map_err(|e| err(format!("{e:?}")))?).to_vec();
        self.readback.unmap();
        let n = (words[0] as usize).min((words.len() - 3) / 3);
        Ok(words[3..3 + 3 * n]
            .chunks_exact(3)
            .map(|t| MaskTile { position: [t[0] & 0xffff, t[0] >> 16], pixels: t[1] as u64 | (t[2] as u64) << 32 })
            .collect())
    }
}

/// Group 1 of a mask pipeline: the tile list and dispatch (0, 1), then textures
/// `(binding, is the u32 pyramid)`; binding 11 is last frame's shadow map (depth array).
fn mask_layout(device: &wgpu::Device, label: &str, textures: &[(u32, bool)]) -> wgpu::BindGroupLayout {
    let buffer = |binding| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: false },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    };
    let mut entries = vec![buffer(0), buffer(1), buffer(9)];
    for &(binding, pyramid) in textures {
        let (sample_type, view_dimension) = match (binding, pyramid) {
            (11, _) => (wgpu::TextureSampleType::Depth, wgpu::TextureViewDimension::D2Array),
            (_, true) => (wgpu::TextureSampleType::Uint, wgpu::TextureViewDimension::D2Array),
            _ => (wgpu::TextureSampleType::Float { filterable: false }, wgpu::TextureViewDimension::D2),
        };
        entries.push(wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Texture { sample_type, view_dimension, multisampled: false },
            count: None,
        });
    }
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries: &entries })
}

fn compute_auto(device: &wgpu::Device, label: &str, source: &str, entry: &str) -> wgpu::ComputePipeline {
    let module = super::shader_module(device, label, source);
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: None,
        module: &module,
        entry_point: Some(entry),
        compilation_options: Default::default(),
        cache: None,
    })
}

/// The part of tile `t` inside a `scatter_size` image, as a pixel mask.
fn inside(t: [u32; 2], scatter_size: [u32; 2]) -> u64 {
    let w = (scatter_size[0] - (t[0] * TILE).min(scatter_size[0])).min(TILE);
    let h = (scatter_size[1] - (t[1] * TILE).min(scatter_size[1])).min(TILE);
    let row = (1u64 << w) - 1;
    (0..h).fold(0, |m, y| m | row << (y * TILE))
}

/// Fraction of the scattering pixels of a `scatter_size` image that `tiles` recomputed.
pub fn coverage(tiles: &[MaskTile], scatter_size: [u32; 2]) -> f64 {
    let pixels: u64 = tiles.iter().map(|t| (t.pixels & inside(t.position, scatter_size)).count_ones() as u64).sum();
    pixels as f64 / (scatter_size[0] as u64 * scatter_size[1] as u64) as f64
}

/// Fraction of the scattering pixels of a `scatter_size` image inside the listed `tiles` (what
/// a pass that recomputed whole tiles would have covered).
pub fn tile_coverage(tiles: &[MaskTile], scatter_size: [u32; 2]) -> f64 {
    let pixels: u64 = tiles.iter().map(|t| inside(t.position, scatter_size).count_ones() as u64).sum();
    pixels as f64 / (scatter_size[0] as u64 * scatter_size[1] as u64) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coverage_counts_set_pixels_inside_the_image() {
        // A 12×10 image: tile (1, 1) holds 4×2 image pixels.
        let size = [12, 10];
        let full = MaskTile { position: [0, 0], pixels: u64::MAX };
        let corner = MaskTile { position: [1, 1], pixels: u64::MAX };
        assert_eq!(coverage(&[full], size), 64.0 / 120.0);
        assert_eq!(coverage(&[corner], size), 8.0 / 120.0);
        assert_eq!(tile_coverage(&[corner], size), 8.0 / 120.0);
        // One set pixel inside, one outside the image (x = 5 of tile 1 is image column 13).
        let sparse = MaskTile { position: [1, 0], pixels: 1 | 1 << 5 };
        assert_eq!(coverage(&[sparse], size), 1.0 / 120.0);
        assert_eq!(tile_coverage(&[sparse], size), 32.0 / 120.0);
        assert!(sparse.has(0, 0) && !sparse.has(1, 0));
    }
}
