//! Hybrid scattering (Wyman & Ramsey 2008, the thesis's baseline): analytic airlight (Sun et
//! al. 2005) on the parts of each ray that meet no shadow polygon, ray marching only between the
//! front-most and back-most shadow polygons ([`super::shadow_volumes`]), on the naive method's
//! sample grid. The `F` table of the airlight integral is built once on the CPU
//! ([`crate::physics::airlight::FTable`]) and read in `airlight.wgsl`.

use wgpu::util::DeviceExt;

use super::compute::{self, Slot};
use super::frame::FrameResources;
use crate::gpu::profiling::PassTimer;
use crate::physics::airlight::FTable;

/// Format of `Lsctr`.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

/// The airlight functions (`airlight.wgsl`); whoever includes them declares `f_table`.
pub const AIRLIGHT_WGSL: &str = include_str!("../shaders/airlight.wgsl");

/// WGSL of the pass: common prelude, airlight, the pass; `tiled`: over a tile list.
pub fn source(tiled: bool) -> String {
    let pass =
        super::scatter_variant(include_str!("../shaders/scatter_hybrid.wgsl"), if tiled { &["TILED"] } else { &[] });
    super::shader_source(&format!("{AIRLIGHT_WGSL}\n{pass}"))
}

/// WGSL of the stencil-tested full-screen fragment form of the pass.
pub fn fragment_source() -> String {
    let pass = super::scatter_variant(include_str!("../shaders/scatter_hybrid.wgsl"), &["FRAGMENT"]);
    super::shader_source(&format!("{AIRLIGHT_WGSL}\n{pass}"))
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

/// The hybrid scattering pass and its `Lsctr` target.
pub struct HybridScatterPass {
    pipeline: wgpu::ComputePipeline,
    tiled: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    size: [u32; 2],
    /// In-scattered radiance per pixel (rgb).
    pub texture: wgpu::Texture,
    /// View of [`Self::texture`].
    pub view: wgpu::TextureView,
}

/// The textures the hybrid pass reads.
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

impl HybridScatterPass {
    /// Creates the pass at `size`.
    pub fn new(
        device: &wgpu::Device,
        frame: &FrameResources,
        inputs: HybridInputs<'_>,
        tiles_layout: &wgpu::BindGroupLayout,
        size: [u32; 2],
    ) -> Self {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("scatter::lsctr"),
            size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            // Render attachment too: the stencil-tested fragment form writes it.
            usage: wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        let layout = compute::layout(
            device,
            "scatter hybrid layout",
            &[Slot::Texture, Slot::Texture, Slot::Texture, Slot::Texture, Slot::Storage(FORMAT)],
        );
        let bind_group = compute::bind_views(
            device,
            "scatter hybrid",
            &layout,
            &[inputs.surface, inputs.front, inputs.back, inputs.f_table, &view],
        );
        let pipeline = compute::pipeline(device, "scatter hybrid", &source(false), &frame.layout, &layout);
        let tiled = compute::pipeline_with(
            device,
            "scatter hybrid tiled",
            &source(true),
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
