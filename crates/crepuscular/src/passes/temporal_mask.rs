//! Temporal reuse masks (the thesis's contribution, and our exact mask beyond it; docs/ALGORITHM.md, "Temporal reuse"):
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
//!   projections), reuse is then bit-exact for any motion. Over the analytic method (no
//!   `d_front`, `d_back`) the last is every comparison its walk may make: shadow-map texels
//!   and the min/max hierarchy's cells along the footprint and their ancestors (with
//!   [`super::hierarchy_changes`]; docs/ALGORITHM.md, *The exact mask over analytic*).
//!
//! History: the inputs of the last frame (`surface`, `d_front`, `d_back`, shadow map) are the
//! other slots of their [`PingPong`] pairs, swapped each frame: no copies. The changed shadow-map
//! texels are found by [`super::changed_texels`].

use super::changed_texels::ChangedTexels;
use super::compute::TileList;
use super::frame::{FrameResources, PingPong};
use super::hierarchy_changes::HierarchyChanges;
use super::shader::{Shader, PRELUDE};
use crate::gpu::pipeline::{self, Slot};
use crate::gpu::profiling::PassTimer;
use crate::gpu::targets;
use crate::options::{MaskKind, MaskTile, Precision, ShadowFilter, TILE};

const WGSL: &str = include_str!("../shaders/temporal_mask.wgsl");

const fn mask(label: &'static str, defines: &'static [&'static str]) -> Shader {
    Shader { label, prelude: PRELUDE, wgsl: WGSL, defines }
}

/// Every tile (entry `compact` alone).
const ALL: Shader = mask("temporal mask all", &["ALL"]);
/// The thesis mask's coverage to pixel masks (`main`), then the tile list (`compact`).
const THESIS: Shader = mask("temporal mask thesis", &["THESIS"]);
/// The exact mask (`main`, and `compact` for the tile list) for naive rays, then for hybrid rays
/// (`d_front`, `d_back` tested), then for analytic rays (the walk's comparisons tested), each at
/// every precision in [`Precision::ALL`]'s order.
const EXACT: [Shader; 9] = [
    mask("temporal mask exact", &["EXACT", "COARSE"]),
    mask("temporal mask exact", &["EXACT", "RUNS"]),
    mask("temporal mask exact", &["EXACT", "FINE"]),
    mask("temporal mask exact", &["EXACT", "COARSE", "HYBRID"]),
    mask("temporal mask exact", &["EXACT", "RUNS", "HYBRID"]),
    mask("temporal mask exact", &["EXACT", "FINE", "HYBRID"]),
    mask("temporal mask exact", &["EXACT", "COARSE", "ANALYTIC"]),
    mask("temporal mask exact", &["EXACT", "RUNS", "ANALYTIC"]),
    mask("temporal mask exact", &["EXACT", "FINE", "ANALYTIC"]),
];
/// The masks' shaders.
#[cfg(test)]
pub const SHADERS: &[Shader] =
    &[ALL, THESIS, EXACT[0], EXACT[1], EXACT[2], EXACT[3], EXACT[4], EXACT[5], EXACT[6], EXACT[7], EXACT[8]];

/// The inputs of the current frame the mask compares against the last one: pairs with history
/// (this frame's slot against last frame's, see [`PingPong`]).
pub struct MaskInputs<'a> {
    /// `(Ls, ds)` target.
    pub surface: &'a PingPong<wgpu::Texture>,
    /// `d_front`, `d_back` (hybrid), or `None` (naive, analytic).
    pub distances: Option<(&'a PingPong<wgpu::Texture>, &'a PingPong<wgpu::Texture>)>,
    /// The min/max depth hierarchy's pair (analytic), or `None`.
    pub hierarchy: Option<&'a PingPong<wgpu::Texture>>,
    /// The shadow map (depth array).
    pub shadow_map: &'a PingPong<wgpu::Texture>,
    /// The thesis mask's coverage target, when that mask is used.
    pub thesis: Option<&'a wgpu::TextureView>,
}

/// A binding of the masks' group 1 (`temporal_mask.wgsl`), declared once: number, WGSL name and
/// kind (storage buffers are read-write).
type Binding = (u32, &'static str, Slot);

const BUFFER: Slot = Slot::Buffer { read_only: false };
const TILES: Binding = (0, "tiles", BUFFER);
const DISPATCH: Binding = (1, "dispatch", BUFFER);
const SURFACE: Binding = (2, "surface", Slot::Texture);
const SURFACE_PREV: Binding = (3, "surface_prev", Slot::Texture);
const FRONT: Binding = (4, "d_front_tex", Slot::Texture);
const FRONT_PREV: Binding = (5, "d_front_prev", Slot::Texture);
const BACK: Binding = (6, "d_back_tex", Slot::Texture);
const BACK_PREV: Binding = (7, "d_back_prev", Slot::Texture);
const CHANGED: Binding = (8, "changed", Slot::UintArray);
const TILE_FLAGS: Binding = (9, "tile_flags", BUFFER);
const THESIS_COVERAGE: Binding = (10, "thesis_mask", Slot::Texture);
const SHADOW_PREV: Binding = (11, "shadow_prev", Slot::DepthArray);
const HIERARCHY_CHANGES: Binding = (12, "hierarchy_changes", Slot::UintArray);

/// The layout of the masks' buffers ([`TILES`], [`DISPATCH`], [`TILE_FLAGS`]) and `textures`.
fn mask_layout(device: &wgpu::Device, label: &str, textures: &[Binding]) -> wgpu::BindGroupLayout {
    let entries: Vec<_> = [TILES, DISPATCH, TILE_FLAGS]
        .iter()
        .chain(textures)
        .map(|&(binding, _, slot)| slot.entry(binding, wgpu::ShaderStages::COMPUTE))
        .collect();
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries: &entries })
}

/// The group of a [`mask_layout`] of the bindings of `textures`: `buffers` (tile list,
/// dispatch, tile pixel masks) and the textures.
fn mask_group(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    buffers: [&wgpu::Buffer; 3],
    textures: &[(Binding, wgpu::TextureView)],
) -> wgpu::BindGroup {
    let entries: Vec<_> =
        [TILES, DISPATCH, TILE_FLAGS]
            .iter()
            .zip(buffers)
            .map(|(b, buffer)| wgpu::BindGroupEntry { binding: b.0, resource: buffer.as_entire_binding() })
            .chain(textures.iter().map(|(b, view)| wgpu::BindGroupEntry {
                binding: b.0,
                resource: wgpu::BindingResource::TextureView(view),
            }))
            .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(label), layout, entries: &entries })
}

/// The bindings of `textures`.
fn bindings(textures: &[(Binding, wgpu::TextureView)]) -> Vec<Binding> {
    textures.iter().map(|(b, _)| *b).collect()
}

/// Tile lists, masks and the history they compare against.
pub struct TemporalMask {
    grid: [u32; 2],
    tiles: wgpu::Buffer,
    dispatch: wgpu::Buffer,
    tiles_group: wgpu::BindGroup,
    /// `DispatchIndirectArgs` of no workgroups (0, 1, 1): the warm-up's dispatches.
    idle: wgpu::Buffer,
    all: wgpu::ComputePipeline,
    all_group: wgpu::BindGroup,
    exact: [wgpu::ComputePipeline; 3],
    exact_compact: wgpu::ComputePipeline,
    /// Per slot of the inputs' pairs: that slot against the other.
    exact_group: PingPong<wgpu::BindGroup>,
    thesis: Option<(wgpu::ComputePipeline, wgpu::ComputePipeline, wgpu::BindGroup)>,
    tile_flags: wgpu::Buffer,
    changed: ChangedTexels,
    /// Over analytic: the hierarchy's changes.
    hierarchy: Option<HierarchyChanges>,
}

impl TemporalMask {
    /// Creates the tile list for scattering at `scatter_size`, masks reading `inputs`.
    pub fn new(
        device: &wgpu::Device,
        frame: &FrameResources,
        tiles_layout: &wgpu::BindGroupLayout,
        inputs: &MaskInputs<'_>,
        scatter_size: [u32; 2],
        filter: ShadowFilter,
    ) -> Self {
        assert!(inputs.surface.has_history(), "the temporal mask needs targets with history");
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
        let idle = wgpu::util::DeviceExt::create_buffer_init(
            device,
            &wgpu::util::BufferInitDescriptor {
                label: Some("temporal::idle dispatch"),
                contents: bytemuck::cast_slice(&[0u32, 1, 1]),
                usage: wgpu::BufferUsages::INDIRECT,
            },
        );
        let tiles_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("temporal::tile list"),
            layout: tiles_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: tiles.as_entire_binding() }],
        });
        let tile_flags = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("temporal::tile pixel masks"),
            size: 8 * count,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let buffers = [&tiles, &dispatch, &tile_flags];

        let all_layout = mask_layout(device, "temporal mask all layout", &[]);
        let all_group = mask_group(device, "temporal mask all", &all_layout, buffers, &[]);
        let all = pipeline::compute(
            device,
            "temporal mask all",
            &ALL.module(device),
            Some(&[&frame.layout, &all_layout]),
            "compact",
        );

        let changed = ChangedTexels::new(device, inputs.shadow_map);
        let hierarchy = inputs.hierarchy.map(|h| HierarchyChanges::new(device, h));
        let view = |t: &wgpu::Texture| t.create_view(&Default::default());
        // Slot k of the pairs against slot k + 1: this frame's against last frame's when the
        // frame's parity is k.
        let exact_textures = PingPong::like(inputs.surface, |k| {
            let mut textures = vec![
                (SURFACE, view(inputs.surface.slot(k))),
                (SURFACE_PREV, view(inputs.surface.slot(k + 1))),
                (CHANGED, changed.view().clone()),
                (SHADOW_PREV, targets::array_view(inputs.shadow_map.slot(k + 1), 0, None)),
            ];
            if let Some((f, b)) = inputs.distances {
                textures.extend([
                    (FRONT, view(f.slot(k))),
                    (FRONT_PREV, view(f.slot(k + 1))),
                    (BACK, view(b.slot(k))),
                    (BACK_PREV, view(b.slot(k + 1))),
                ]);
            }
            if let Some(h) = &hierarchy {
                textures.push((HIERARCHY_CHANGES, h.view().clone()));
            }
            textures
        });
        let exact_layout = mask_layout(device, "temporal mask exact layout", &bindings(exact_textures.slot(0)));
        let exact_group =
            exact_textures.map(|textures| mask_group(device, "temporal mask exact", &exact_layout, buffers, textures));
        let rays = match (inputs.distances, inputs.hierarchy) {
            (None, None) => 0,
            (Some(_), _) => 1,
            (None, Some(_)) => 2,
        };
        let exact_modules = Precision::ALL.map(|p| EXACT[3 * rays + p as usize].module(device));
        let exact_groups: &[_] = &[&frame.layout, &exact_layout];
        // The scattering's shadow-map filter: the mask compares the lookups the scattering makes.
        let constants = [("SHADOW_FILTER", filter.constant())];
        let exact = exact_modules
            .each_ref()
            .map(|m| pipeline::compute_with(device, "temporal mask exact", m, Some(exact_groups), "main", &constants));
        let exact_compact = pipeline::compute_with(
            device,
            "temporal mask exact compact",
            &exact_modules[0],
            Some(exact_groups),
            "compact",
            &constants,
        );

        let thesis = inputs.thesis.map(|view| {
            let textures = [(THESIS_COVERAGE, view.clone())];
            let layout = mask_layout(device, "temporal mask thesis layout", &bindings(&textures));
            let module = THESIS.module(device);
            let groups: &[_] = &[&frame.layout, &layout];
            let main = pipeline::compute(device, "temporal mask thesis", &module, Some(groups), "main");
            let compact = pipeline::compute(device, "temporal mask thesis compact", &module, Some(groups), "compact");
            (main, compact, mask_group(device, "temporal mask thesis", &layout, buffers, &textures))
        });
        Self {
            grid,
            tiles,
            dispatch,
            tiles_group,
            idle,
            all,
            all_group,
            exact,
            exact_compact,
            exact_group,
            thesis,
            tile_flags,
            changed,
            hierarchy,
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
            self.changed.record(encoder, frame, timer);
            if let Some(h) = &self.hierarchy {
                h.record(encoder, frame, timer);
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
        pass.set_bind_group(0, frame.bind_group(), &[]);
        match kind {
            MaskKind::All => {
                pass.set_pipeline(&self.all);
                pass.set_bind_group(1, &self.all_group, &[]);
            }
            MaskKind::Exact => {
                pass.set_pipeline(&self.exact[precision as usize]);
                pass.set_bind_group(1, self.exact_group.current(frame), &[]);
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

    /// The tile list with an indirect dispatch of no workgroups (for [`Self::record_warm_up`]'s
    /// callers: a tiled pass over it runs nothing but binds what a masked frame binds).
    pub fn idle_tiles(&self) -> TileList<'_> {
        TileList { group: &self.tiles_group, dispatch: &self.idle }
    }

    /// Records every mask pipeline once, each dispatched over no workgroups, with the bind groups
    /// a masked frame uses. It computes nothing and writes nothing; it is for drivers that
    /// compile a pipeline's shader at its first dispatch (lavapipe compiles a variant keyed on
    /// the bound resources then: ~0.9 s for analytic's exact mask), so that the first masked
    /// frame costs what the mask costs and the schedule, which times it, is not misled.
    pub fn record_warm_up(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameResources) {
        let mut pass = encoder
            .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("mask warm-up"), timestamp_writes: None });
        pass.set_bind_group(0, frame.bind_group(), &[]);
        let exact = self.exact.iter().chain([&self.exact_compact]).map(|p| (p, self.exact_group.current(frame)));
        let thesis = self.thesis.iter().flat_map(|(main, compact, group)| [(main, group), (compact, group)]);
        for (pipeline, group) in exact.chain(thesis).chain([(&self.all, &self.all_group)]) {
            pass.set_pipeline(pipeline);
            pass.set_bind_group(1, group, &[]);
            pass.dispatch_workgroups_indirect(&self.idle, 0);
        }
        drop(pass);
        self.changed.record_warm_up(encoder, frame, &self.idle);
        if let Some(h) = &self.hierarchy {
            h.record_warm_up(encoder, frame, &self.idle);
        }
    }

    /// Size of a read-back buffer for [`Self::record_tile_readback`] (`COPY_DST | MAP_READ`).
    pub fn readback_size(&self) -> u64 {
        12 + self.tiles.size()
    }

    /// Records the copy of the tile list into `readback` at byte `offset` ([`Self::readback_size`]
    /// bytes; see [`parse_tiles`]).
    pub fn record_tile_readback(&self, encoder: &mut wgpu::CommandEncoder, readback: &wgpu::Buffer, offset: u64) {
        encoder.copy_buffer_to_buffer(&self.dispatch, 0, readback, offset, 12);
        encoder.copy_buffer_to_buffer(&self.tiles, 0, readback, offset + 12, self.tiles.size());
    }
}

/// The tiles listed in a frame with their recomputed pixels, from the `words` of its tile-list
/// read-back (after the frame finished).
pub fn parse_tiles(words: &[u32]) -> Vec<MaskTile> {
    let n = (words[0] as usize).min((words.len() - 3) / 3);
    words[3..3 + 3 * n]
        .chunks_exact(3)
        .map(|t| MaskTile { position: [t[0] & 0xffff, t[0] >> 16], pixels: t[1] as u64 | (t[2] as u64) << 32 })
        .collect()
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
    fn bindings_match_the_wgsl() {
        let all = [
            TILES,
            DISPATCH,
            SURFACE,
            SURFACE_PREV,
            FRONT,
            FRONT_PREV,
            BACK,
            BACK_PREV,
            CHANGED,
            TILE_FLAGS,
            THESIS_COVERAGE,
            SHADOW_PREV,
            HIERARCHY_CHANGES,
        ];
        let named: Vec<(u32, &str)> = all.iter().map(|&(b, name, _)| (b, name)).collect();
        for shader in SHADERS {
            crate::gpu::pipeline::assert_bindings(&shader.source(), 1, &named);
        }
    }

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
