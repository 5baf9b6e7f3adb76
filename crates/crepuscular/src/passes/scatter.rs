//! Single scattering: in-scattered radiance `Lsctr` per pixel (thesis Eq. 1), by either method
//! in one pass (`scatter.wgsl`, the method a define), both marching with `march_cells`
//! (`ray_plan.wgsl`) on the same sample grid with the same fixed per-pixel jitter (the same
//! every frame, so reuse can be bit-exact):
//!
//! - naive: every pixel's camera ray is marched over `[0, ds]` at the scene's sample spacing,
//!   one shadow-map lookup per sample: the reference the other methods are measured against;
//! - hybrid (Wyman & Ramsey 2008, the thesis's baseline): analytic airlight (Sun et al. 2005) on
//!   the parts of each ray that meet no shadow polygon, marching only between the front-most and
//!   back-most shadow polygons ([`super::shadow_volumes`]). The `F` table of the airlight
//!   integral is built once on the CPU ([`crate::physics::airlight::FTable`]) and read in
//!   `airlight.wgsl`.

use wgpu::util::DeviceExt;

use super::compute::{self, Slot};
use super::frame::FrameResources;
use crate::gpu::profiling::PassTimer;
use crate::physics::airlight::FTable;

/// Format of `Lsctr`.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

/// The airlight functions (`airlight.wgsl`); whoever includes them declares `f_table`.
pub const AIRLIGHT_WGSL: &str = include_str!("../shaders/airlight.wgsl");

const WGSL: &str = include_str!("../shaders/scatter.wgsl");

/// WGSL of the pass with the variant `defines` (`HYBRID`, `TILED`, `FRAGMENT`) and its prelude
/// (the airlight functions too for `HYBRID`).
pub fn source(defines: &[&str]) -> String {
    let pass = super::shader_variant(WGSL, defines);
    if defines.contains(&"HYBRID") {
        super::shader_source(&format!("{AIRLIGHT_WGSL}\n{pass}"))
    } else {
        super::shader_source(&pass)
    }
}

/// Uploads the `F/w` table as an `R32Float` texture (`u` along x, `w` along y).
pub fn f_table_texture(device: &wgpu::Device, queue: &wgpu::Queue) -> wgpu::Texture {
    let table = FTable::build(FTable::DEFAULT_NU, FTable::DEFAULT_NW, FTable::DEFAULT_U_MAX);
    device.create_texture_with_data(
        queue,
        &wgpu::TextureDescriptor {
            label: Some("airlight F table"),
            size: wgpu::Extent3d { width: table.nu, height: table.nw, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::R32Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        },
        wgpu::util::TextureDataOrder::LayerMajor,
        bytemuck::cast_slice(&table.data),
    )
}

/// The textures the hybrid method reads.
pub struct HybridInputs<'a> {
    /// `(Ls, ds)`.
    pub surface: &'a wgpu::TextureView,
    /// Nearest shadow-polygon distance.
    pub front: &'a wgpu::TextureView,
    /// Farthest shadow-polygon distance.
    pub back: &'a wgpu::TextureView,
    /// The `F/w` table.
    pub f_table: &'a wgpu::TextureView,
}

impl HybridInputs<'_> {
    /// The views in binding order (group 1, bindings 0..4).
    pub fn views(&self) -> [&wgpu::TextureView; 4] {
        [self.surface, self.front, self.back, self.f_table]
    }
}

/// What the pass reads, which selects its method.
pub enum ScatterInputs<'a> {
    /// Naive: the surface target `(Ls, ds)` alone.
    Naive {
        /// `(Ls, ds)`.
        surface: &'a wgpu::TextureView,
    },
    /// Hybrid: the surface, the shadow-polygon distances and the airlight table.
    Hybrid(HybridInputs<'a>),
}

/// The scattering pass and its `Lsctr` target.
pub struct ScatterPass {
    pipeline: wgpu::ComputePipeline,
    tiled: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    size: [u32; 2],
    /// In-scattered radiance per pixel (rgb), `ds` of its ray (a).
    pub texture: wgpu::Texture,
    /// View of [`Self::texture`].
    pub view: wgpu::TextureView,
}

impl ScatterPass {
    /// Creates the pass reading `inputs` (its method), at `size`.
    pub fn new(
        device: &wgpu::Device,
        frame: &FrameResources,
        inputs: &ScatterInputs<'_>,
        tiles_layout: &wgpu::BindGroupLayout,
        size: [u32; 2],
    ) -> Self {
        let (method, views, defines): (_, Vec<&wgpu::TextureView>, &[&str]) = match inputs {
            ScatterInputs::Naive { surface } => ("naive", vec![surface], &[]),
            ScatterInputs::Hybrid(h) => ("hybrid", h.views().to_vec(), &["HYBRID"]),
        };
        // Render attachment too for hybrid: the stencil-tested fragment form writes it.
        let usage = wgpu::TextureUsages::STORAGE_BINDING
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC
            | if defines.is_empty() { wgpu::TextureUsages::empty() } else { wgpu::TextureUsages::RENDER_ATTACHMENT };
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("scatter::lsctr"),
            size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        let mut slots = vec![Slot::Texture; views.len()];
        slots.push(Slot::Storage(FORMAT));
        let layout = compute::layout(device, &format!("scatter {method} layout"), &slots);
        let mut group_views = views;
        group_views.push(&view);
        let bind_group = compute::bind_views(device, &format!("scatter {method}"), &layout, &group_views);
        let pipeline =
            compute::pipeline(device, &format!("scatter {method}"), &source(defines), &frame.layout, &layout);
        let tiled_defines: Vec<&str> = defines.iter().copied().chain(["TILED"]).collect();
        let tiled = compute::pipeline_with(
            device,
            &format!("scatter {method} tiled"),
            &source(&tiled_defines),
            &[&frame.layout, &layout, tiles_layout],
        );
        Self { pipeline, tiled, bind_group, size, texture, view }
    }

    /// Records the pass.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameResources, timer: &mut PassTimer) {
        compute::dispatch(encoder, "scatter", &self.pipeline, [&frame.bind_group, &self.bind_group], self.size, timer);
    }

    /// Records the pass over the listed tiles only; the other pixels keep their value.
    pub fn record_tiles(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        tiles: &compute::TileList<'_>,
        timer: &mut PassTimer,
    ) {
        compute::dispatch_tiles(encoder, "scatter", &self.tiled, [&frame.bind_group, &self.bind_group], tiles, timer);
    }
}
