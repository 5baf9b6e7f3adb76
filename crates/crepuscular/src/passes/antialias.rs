//! Anti-aliased edges (the harness's, not the core's): the surface pass again at k×k samples
//! per pixel into targets of its own, and the in-scattering over each pixel's area where its
//! samples' surface distances spread (a depth edge): the pixel centre's `Lsctr` (what every
//! method computes) corrected by the mean over the samples, integrated in one march per edge
//! pixel and light over the span of their distances (`antialias.wgsl`). The tone map's
//! antialiased form (`composite.rs`) then takes the samples' mean of `Ls·e^{−σt·ds}`, each along
//! its own ray. A pixel whose samples agree costs its classification alone.
//!
//! The surfaces are supersampled on a regular k×k grid and box-filtered over the pixel, as an
//! offline renderer's pixel integral is; the in-scattering correction is ours
//! (docs/ALGORITHM.md, "Anti-aliased edges").

use super::frame::{FrameResources, PingPong};
use super::geometry::SceneGeometry;
use super::scatter::f_table_texture;
use super::shader::{Shader, AIRLIGHT_WGSL, COMMON_WGSL, RAY_PLAN_WGSL};
use super::surface::SurfacePass;
use super::surface_targets::SurfaceTargets;
use crate::gpu::pipeline::{self, Slot};
use crate::gpu::profiling::PassTimer;
use crate::options::ShadowFilter;

const SHADER: Shader = Shader {
    label: "antialias",
    prelude: &[COMMON_WGSL, RAY_PLAN_WGSL, AIRLIGHT_WGSL],
    wgsl: include_str!("../shaders/antialias.wgsl"),
    defines: &[],
};
/// The pass's shaders.
#[cfg(test)]
pub const SHADERS: &[Shader] = &[SHADER];

/// The largest supersampling factor (samples per pixel side; `MAX_SAMPLES` = its square in
/// `antialias.wgsl`).
pub const MAX_FACTOR: u32 = 8;

/// Side of the square of pixels around a light's projection that its glow correction covers
/// (`GLOW_SQUARE` in `antialias.wgsl`).
const GLOW_SQUARE: u32 = 32;

/// The supersampled surface targets, the edge classification and the per-light corrections.
pub struct AntialiasPass {
    /// Samples per pixel side.
    pub factor: u32,
    size: [u32; 2],
    /// The samples' `(Ls, ds)` (and depth), `factor`× the image per side.
    pub samples: SurfaceTargets,
    /// Per pixel the area's in-scattering correction `ΔL` (rgb, `vec4<f32>` each), summed over
    /// the volumetric lights; zero off the edges.
    pub delta: wgpu::Buffer,
    classify: wgpu::ComputePipeline,
    edges: wgpu::ComputePipeline,
    glows: wgpu::ComputePipeline,
    /// Group 1, per slot of the core's `(Ls, ds)` pair.
    group: PingPong<wgpu::BindGroup>,
}

impl AntialiasPass {
    /// The pass for images of `size` at `factor` samples per side (2..=[`MAX_FACTOR`]), over the
    /// core's `(Ls, ds)` target `surface` and its `lsctr` (the pixel centres'), in-scattering
    /// read through `filter` as the method does.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        frame: &FrameResources,
        surface: &PingPong<wgpu::TextureView>,
        lsctr: &wgpu::TextureView,
        size: [u32; 2],
        factor: u32,
        filter: ShadowFilter,
    ) -> Self {
        let samples = SurfaceTargets::new(device, [size[0] * factor, size[1] * factor], false);
        let pixels = size[0] as u64 * size[1] as u64;
        let buffer = |label, bytes| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes,
                usage: wgpu::BufferUsages::STORAGE,
                mapped_at_creation: false,
            })
        };
        let spans = buffer("antialias spans", pixels * 8);
        let delta = buffer("antialias delta", pixels * 16);
        let slots = [
            Slot::Texture,
            Slot::Texture,
            Slot::Buffer { read_only: false },
            Slot::Buffer { read_only: false },
            Slot::Texture,
            Slot::Texture,
        ];
        let f_table = f_table_texture(device, queue).create_view(&Default::default());
        let layout = pipeline::layout(device, "antialias layout", wgpu::ShaderStages::COMPUTE, &slots);
        let group = PingPong::like(surface, |k| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("antialias"),
                layout: &layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(samples.view.slot(0)),
                    },
                    wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(surface.slot(k)) },
                    wgpu::BindGroupEntry { binding: 2, resource: spans.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 3, resource: delta.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 4, resource: wgpu::BindingResource::TextureView(lsctr) },
                    wgpu::BindGroupEntry { binding: 5, resource: wgpu::BindingResource::TextureView(&f_table) },
                ],
            })
        });
        let module = SHADER.module(device);
        let constants = [("SHADOW_FILTER", filter.constant())];
        let groups: &[&wgpu::BindGroupLayout] = &[&frame.layout, &layout];
        let build = |entry| pipeline::compute_with(device, "antialias", &module, Some(groups), entry, &constants);
        let (classify, edges, glows) = (build("classify"), build("edges"), build("glows"));
        Self { factor, size, samples, delta, classify, edges, glows, group }
    }

    /// Records `surface` into the samples' targets (after the core's shadow maps).
    pub fn record_samples(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        surface: &SurfacePass,
        camera: &FrameResources,
        lights: &[&FrameResources],
        geometry: &SceneGeometry,
        timer: &mut PassTimer,
    ) {
        surface.record(encoder, "surface samples", camera, lights, geometry, &self.samples, timer);
    }

    /// Records the classification and each of the volumetric `lights`' corrections (after the
    /// core's `(Ls, ds)` is written; before the tone map reads [`Self::delta`]).
    pub fn record_edges(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        camera: &FrameResources,
        lights: &[&FrameResources],
        timer: &mut PassTimer,
    ) {
        let group = self.group.current(camera);
        let [x, y] = [self.size[0].div_ceil(8), self.size[1].div_ceil(8)];
        let mut run = |label, pipeline: &wgpu::ComputePipeline, frame: &FrameResources, [x, y]: [u32; 2]| {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(label),
                timestamp_writes: timer.compute(label),
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, frame.bind_group(), &[]);
            pass.set_bind_group(1, group, &[]);
            pass.dispatch_workgroups(x, y, 1);
        };
        run("edge classify", &self.classify, camera, [x, y]);
        for light in lights {
            run("edge scatter", &self.edges, light, [x, y]);
            // The GLOW_SQUARE² pixels around the light (antialias.wgsl).
            run("glow", &self.glows, light, [GLOW_SQUARE / 8, GLOW_SQUARE / 8]);
        }
    }
}
