//! Single scattering: in-scattered radiance `Lsctr` per pixel (thesis Eq. 1), by either method
//! in one pass (`scatter.wgsl`, the method a define), both marching with `march_cells`
//! (`ray_plan.wgsl`) on the same sample grid with the same fixed per-pixel jitter (the same
//! every frame, so reuse can be bit-exact):
//!
//! - naive: every pixel's camera ray is marched over `[0, ds]` at the scene's sample spacing,
//!   one shadow-map lookup per sample: the reference the other methods are measured against;
//! - raymarch (Bevy's volumetric fog, the naive pass's `RAYMARCH` variant): the same march with
//!   a fixed number of samples per ray whatever its length, instead of a fixed spacing;
//! - hybrid (Wyman & Ramsey 2008, the thesis's baseline): analytic airlight (Sun et al. 2005) on
//!   the parts of each ray that meet no shadow polygon, marching only between the front-most and
//!   back-most shadow polygons ([`super::shadow_volumes`]). The `F` table of the airlight
//!   integral is built once on the CPU ([`crate::physics::airlight::FTable`]) and read in
//!   `airlight.wgsl`.

use wgpu::util::DeviceExt;

use super::analytic::{self, AnalyticInputs};
use super::compute::{self, Over, TileList};
use super::frame::{FrameResources, PingPong};
use super::shader::{Shader, AIRLIGHT_WGSL, COMMON_WGSL, PRELUDE, RAY_PLAN_WGSL};
use super::stencil::{stencil_test, StencilPass};
use crate::gpu::pipeline::{self, Slot};
use crate::gpu::profiling::PassTimer;
use crate::gpu::targets;
use crate::options::ShadowFilter;
use crate::physics::airlight::FTable;

/// Format of `Lsctr`.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

/// The program, then the compute entry points it shares with the analytic method.
const WGSL: &str = concat!(include_str!("../shaders/scatter.wgsl"), include_str!("../shaders/scatter_entry.wgsl"));
const HYBRID_PRELUDE: &[&str] = &[COMMON_WGSL, RAY_PLAN_WGSL, AIRLIGHT_WGSL];

const fn variant(label: &'static str, hybrid: bool, defines: &'static [&'static str]) -> Shader {
    Shader { label, prelude: if hybrid { HYBRID_PRELUDE } else { PRELUDE }, wgsl: WGSL, defines }
}

/// Naive, over every pixel and over a tile list.
const NAIVE: [Shader; 2] = [variant("scatter naive", false, &[]), variant("scatter naive tiled", false, &["TILED"])];
/// Raymarch (naive with a fixed sample count), over every pixel and over a tile list.
const RAYMARCH: [Shader; 2] = [
    variant("scatter raymarch", false, &["RAYMARCH"]),
    variant("scatter raymarch tiled", false, &["RAYMARCH", "TILED"]),
];
/// Hybrid, over every pixel and over a tile list.
const HYBRID: [Shader; 2] =
    [variant("scatter hybrid", true, &["HYBRID"]), variant("scatter hybrid tiled", true, &["HYBRID", "TILED"])];
/// The hybrid method as a stencil-tested full-screen fragment pass ([`super::stencil`]).
const FRAGMENT: Shader = variant("masked scatter", true, &["HYBRID", "FRAGMENT"]);
/// The pass's shaders.
#[cfg(test)]
pub const SHADERS: &[Shader] = &[NAIVE[0], NAIVE[1], RAYMARCH[0], RAYMARCH[1], HYBRID[0], HYBRID[1], FRAGMENT];

/// Uploads the `F/w` table as an `R32Float` texture (`u` along x, `w` along y). The table is
/// computed once per process (the core's hybrid and analytic passes and the harness's
/// anti-aliasing each upload it).
pub fn f_table_texture(device: &wgpu::Device, queue: &wgpu::Queue) -> wgpu::Texture {
    static TABLE: std::sync::OnceLock<FTable> = std::sync::OnceLock::new();
    let table = TABLE.get_or_init(|| FTable::build(FTable::DEFAULT_NU, FTable::DEFAULT_NW, FTable::DEFAULT_U_MAX));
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
    pub surface: &'a PingPong<wgpu::TextureView>,
    /// Nearest shadow-polygon distance.
    pub front: &'a PingPong<wgpu::TextureView>,
    /// Farthest shadow-polygon distance.
    pub back: &'a PingPong<wgpu::TextureView>,
    /// The `F/w` table.
    pub f_table: &'a wgpu::TextureView,
}

impl HybridInputs<'_> {
    /// The views of slot `k` of the pairs in binding order (group 1, bindings 0..4).
    pub fn views(&self, k: usize) -> [&wgpu::TextureView; 4] {
        [self.surface.slot(k), self.front.slot(k), self.back.slot(k), self.f_table]
    }
}

/// What the pass reads, which selects its method.
pub enum ScatterInputs<'a> {
    /// Naive: the surface target `(Ls, ds)` alone.
    Naive {
        /// `(Ls, ds)`.
        surface: &'a PingPong<wgpu::TextureView>,
    },
    /// Raymarch: the surface target alone, a fixed sample count per ray.
    Raymarch {
        /// `(Ls, ds)`.
        surface: &'a PingPong<wgpu::TextureView>,
    },
    /// Hybrid: the surface, the shadow-polygon distances and the airlight table.
    Hybrid(HybridInputs<'a>),
    /// Analytic ([`super::analytic`]): the surface, the airlight table and the shadow map's
    /// min/max depth hierarchy.
    Analytic(AnalyticInputs<'a>),
}

/// The scattering pass and its `Lsctr` target.
pub struct ScatterPass {
    pipeline: wgpu::ComputePipeline,
    tiled: wgpu::ComputePipeline,
    bind_group: PingPong<wgpu::BindGroup>,
    /// The stencil-tested fragment form and its groups (hybrid, when asked for).
    stencilled: Option<(wgpu::RenderPipeline, PingPong<wgpu::BindGroup>)>,
    size: [u32; 2],
    /// In-scattered radiance per pixel (rgb), `ds` of its ray (a).
    pub texture: wgpu::Texture,
    /// View of [`Self::texture`].
    pub view: wgpu::TextureView,
}

impl ScatterPass {
    /// Creates the pass reading `inputs` (its method), at `size`; with the stencil-tested
    /// fragment form too (`stencilled`, hybrid only).
    pub fn new(
        device: &wgpu::Device,
        frame: &FrameResources,
        inputs: &ScatterInputs<'_>,
        tiles_layout: &wgpu::BindGroupLayout,
        size: [u32; 2],
        stencilled: bool,
        filter: ShadowFilter,
    ) -> Self {
        let (method, surface, shaders) = match inputs {
            ScatterInputs::Naive { surface } => ("naive", surface, &NAIVE),
            ScatterInputs::Raymarch { surface } => ("raymarch", surface, &RAYMARCH),
            ScatterInputs::Hybrid(h) => ("hybrid", &h.surface, &HYBRID),
            ScatterInputs::Analytic(a) => ("analytic", &a.surface, &analytic::SCATTER),
        };
        // Render attachment too: the stencil-tested fragment form writes it, and a culled light
        // clears it (`record_culled`).
        let usage = targets::STORAGE | wgpu::TextureUsages::RENDER_ATTACHMENT;
        let views = |k| match inputs {
            ScatterInputs::Naive { surface } | ScatterInputs::Raymarch { surface } => vec![surface.slot(k)],
            ScatterInputs::Hybrid(h) => h.views(k).to_vec(),
            ScatterInputs::Analytic(a) => a.views(k).to_vec(),
        };
        let texture = targets::texture(device, "scatter::lsctr", targets::extent(size), 1, FORMAT, usage);
        let view = texture.create_view(&Default::default());
        let (layout, bind_group) = match inputs {
            // The hierarchy is a u32 2D array, not a plain float texture.
            ScatterInputs::Analytic(a) => {
                let slots = [Slot::Texture, Slot::Texture, Slot::UintArray, Slot::Storage(FORMAT)];
                let layout = pipeline::layout(device, "scatter analytic layout", wgpu::ShaderStages::COMPUTE, &slots);
                let groups = PingPong::like(a.surface, |k| {
                    let [s, f, d] = a.views(k);
                    pipeline::bind_views(device, "scatter analytic", &layout, &[s, f, d, &view])
                });
                (layout, groups)
            }
            _ => compute::texture_groups(device, &format!("scatter {method}"), surface, views, &[(&view, FORMAT)]),
        };
        let constants = [("SHADOW_FILTER", filter.constant())];
        let build = |shader: &Shader, groups: &[&wgpu::BindGroupLayout]| {
            pipeline::compute_with(device, shader.label, &shader.module(device), Some(groups), "main", &constants)
        };
        let pipeline = build(&shaders[0], &[&frame.layout, &layout]);
        let tiled = build(&shaders[1], &[&frame.layout, &layout, tiles_layout]);
        let stencilled = match inputs {
            ScatterInputs::Hybrid(h) if stencilled => {
                let fragment = wgpu::ShaderStages::FRAGMENT;
                let layout = pipeline::layout(device, "masked scatter layout", fragment, &[Slot::Texture; 4]);
                let groups =
                    PingPong::like(h.surface, |k| pipeline::bind_views(device, "masked scatter", &layout, &h.views(k)));
                let stencil = stencil_test(wgpu::CompareFunction::Equal, wgpu::StencilOperation::Keep);
                let spec = pipeline::RenderSpec {
                    label: "masked scatter",
                    module: &FRAGMENT.module(device),
                    groups: &[&frame.layout, &layout],
                    vertex: "vs_fullscreen",
                    buffers: &[],
                    depth_stencil: Some(stencil),
                    fragment: Some(("fs_main", &[pipeline::color_target(FORMAT, wgpu::ColorWrites::ALL)])),
                };
                Some((pipeline::render(device, &spec), groups))
            }
            _ => None,
        };
        Self { pipeline, tiled, bind_group, stencilled, size, texture, view }
    }

    /// Records the pass over the cull rectangle `[x0, y0, x1, y1)` of `frame`'s uniform alone;
    /// with `clear`, the rest of the target is cleared to zero first (the light's `Lsctr` there,
    /// by construction; a caller whose target is already zero outside `rect` skips it: a clear
    /// costs as much as a light's scattering on lavapipe).
    pub fn record_culled(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        rect: [u32; 4],
        clear: bool,
        timer: &mut PassTimer,
    ) {
        let [x0, y0, x1, y1] = rect;
        if clear && rect != [0, 0, self.size[0], self.size[1]] {
            let color = targets::color(&self.view, wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT));
            drop(targets::render_pass(encoder, "scatter cull clear", &[color], None, None));
        }
        if x1 <= x0 || y1 <= y0 {
            return;
        }
        let groups = [frame.bind_group(), self.bind_group.current(frame)];
        compute::dispatch(encoder, "scatter", &self.pipeline, groups, Over::Pixels([x1 - x0, y1 - y0]), timer);
    }

    /// Records the pass over the listed tiles only; the other pixels keep their value.
    pub fn record_tiles(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        tiles: &TileList<'_>,
        timer: &mut PassTimer,
    ) {
        let groups = [frame.bind_group(), self.bind_group.current(frame)];
        compute::dispatch(encoder, "scatter", &self.tiled, groups, Over::Tiles(tiles), timer);
    }

    /// Records the tiled form over no tiles (`TemporalMask::idle_tiles`): a warm-up of its
    /// pipeline that computes nothing (see `TemporalMask::record_warm_up`), untimed.
    pub fn record_warm_up(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameResources, idle: &TileList<'_>) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("scatter warm-up"),
            timestamp_writes: None,
        });
        pass.set_pipeline(&self.tiled);
        pass.set_bind_group(0, frame.bind_group(), &[]);
        pass.set_bind_group(1, self.bind_group.current(frame), &[]);
        pass.set_bind_group(2, idle.group, &[]);
        pass.dispatch_workgroups_indirect(idle.dispatch, 0);
    }

    /// Records the stencil-tested fragment form: the pixels where `stencil` is 1 are
    /// recomputed, the others keep their value (the thesis's form; built with `stencilled`).
    pub fn record_stencilled(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        stencil: &StencilPass,
        timer: &mut PassTimer,
    ) {
        let (pipeline, groups) = self.stencilled.as_ref().expect("the stencil-tested form was not built");
        let color = targets::color(&self.view, wgpu::LoadOp::Load);
        let stencil = targets::stencil(stencil.view(), wgpu::LoadOp::Load);
        let mut pass = targets::render_pass(encoder, "masked scatter pass", &[color], stencil, timer.render("scatter"));
        pass.set_pipeline(pipeline);
        pass.set_stencil_reference(1);
        pass.set_bind_group(0, frame.bind_group(), &[]);
        pass.set_bind_group(1, groups.current(frame), &[]);
        pass.draw(0..3, 0..1);
    }
}
