//! # crepuscular
//!
//! Real-time volumetric shadows ("god rays") in a homogeneous single-scattering medium, on the
//! GPU through wgpu, after H.-Y. Lin, *Temporally Adaptive Sampling for Volumetric Shadow
//! Algorithms* (NCTU), which builds on C. Wyman and S. Ramsey, *Interactive Volumetric Shadows
//! in Participating Media with Single-Scattering* (IEEE RT 2008) and B. Sun, R. Ramamoorthi,
//! S. Narasimhan, S. Nayar, *A Practical Analytic Single Scattering Model for Real Time
//! Rendering* (SIGGRAPH 2005).
//!
//! The frame: animate → shadow map → surface pass (`ds`, `Ls`) → scattering (`Lsctr`, Eq. 1 of
//! the thesis) → composite `Ls·e^{−σt·ds} + Lsctr` → tone map.
//!
//! Three layers. The core (`core/`, crate-private) holds every volumetric pass — shadow map
//! and its hierarchy, silhouettes and shadow volumes, the scattering of each method, the
//! temporal state, mask and schedule, upsample, the composite into a host's target, timers and
//! read-backs — and no surface shading: per frame it takes where `ds` comes from (a host's
//! depth buffer, or a harness's surface pass) and where `L` goes (a host's HDR target, or a
//! harness's pass). [`Volumetrics`] is the handle API over it for a host's frame; [`Renderer`]
//! is the harness over it for scene files (the CLI, the tests, the viewer): it owns the surface
//! pass and the tone map with its LDR target, which a host never builds.
//!
//! The public modules, each item documented:
//!
//! - [`options`]: the vocabulary a caller sets and reads, with no GPU in it — methods, bases,
//!   masks, precisions, filters, froxel options, arms, frame statistics — each named option
//!   parsed and printed by the names the command line and scene files use (`FromStr`,
//!   `Display`), and the one default, [`DEFAULT_METHOD`] over [`DEFAULT_BASE`]; re-exported here.
//! - [`scene`]: the scene model, TOML scene files, mesh loaders, built-in scenes.
//! - [`physics`]: [`physics::reference`], the CPU f64 reference integrator (ground truth for
//!   tests); its airlight, BVH, quadrature and sunlight parts are crate-private.
//! - [`gpu`]: headless wgpu context ([`GpuContext`], [`ContextOptions`], the features and limits
//!   it asks for) and read-back helpers ([`gpu::readback`]); the pipeline, target and profiling
//!   builders the passes use are crate-private.
//! - `passes` (crate-private): one module per GPU pass; `schedule` (crate-private): how the
//!   adaptive method picks each frame's way by measured cost.
//! - [`renderer`]: the harness, [`Renderer`] (with its anti-aliased edges,
//!   [`Renderer::with_antialias`] up to [`renderer::MAX_ANTIALIAS`] samples per pixel side); the types a caller sets ([`RenderOptions`], [`Method`],
//!   [`MaskKind`], [`Precision`], [`ScatterScale`], [`Reuse`], [`MaskedPass`], [`FroxelOptions`], [`ShadowFilter`]) are re-exported
//!   here at the crate root.
//! - [`volumetrics`]: the engine-facing handle API over the core, [`Volumetrics`] (below).
//! - [`image`]: PNG and PFM output.
//! - [`compare`]: bit-exact comparison of two images.
//! - [`error`]: [`Error`], one enum whose every variant says what to change.
//!
//! # Use as a library: shafts in your own wgpu frame
//!
//! [`Volumetrics`] works on your `wgpu::Device` and `Queue` (create the device with
//! [`Volumetrics::required_features`], and what your adapter has of
//! [`Volumetrics::optional_features`]). You keep your renderer: you draw your surfaces into
//! your HDR target and depth buffer (any depth convention: standard or reversed Z, finite or
//! infinite far plane), then [`Volumetrics::record`] records the shadow map, `ds` from your
//! depth, the shadow volumes and the (temporally reused) scattering into your encoder and
//! blends `L = colour·e^{−σt·ds} + Lsctr` into your target ([`Volumetrics::lsctr_view`] if you
//! composite yourself). It never submits or waits; statistics come back a frame or more late
//! from [`Volumetrics::collect`]. Meshes and objects are handles; move any object in any frame.
//! `examples/embed/` is the whole program (window and offscreen), this is its core:
//!
//! ```no_run
//! use crepuscular::scene::{shapes::Shape, Light, LightKind, Medium, Phase};
//! use crepuscular::{HostView, ObjectFlags, Settings, Volumetrics};
//! use glam::{Mat4, Vec3};
//!
//! fn run(
//!     device: &wgpu::Device, // created with Volumetrics::required_features(method)
//!     queue: &wgpu::Queue,
//!     hdr: &wgpu::TextureView,   // your HDR target (Rgba16Float), your surfaces drawn into it
//!     depth: &wgpu::TextureView, // your depth buffer (Depth32Float, TEXTURE_BINDING)
//!     size: [u32; 2],
//! ) -> crepuscular::Result<()> {
//!     let format = wgpu::TextureFormat::Rgba16Float;
//!     let mut shafts = Volumetrics::new(device, queue, format, Settings::default())?;
//!     let kind = LightKind::Spot { target: Vec3::ZERO, cutoff_deg: 35.0 };
//!     let position = Vec3::new(-5.0, 4.5, -1.0);
//!     let lamp = Light { kind, position, intensity: Vec3::splat(250.0), shadow_map_size: 1024, volumetric: true };
//!     let _lamp = shafts.add_light(lamp)?; // any number of lights: add_light each
//!     let haze = Medium { sigma_a: Vec3::splat(0.02), sigma_s: Vec3::splat(0.2), phase: Phase::Isotropic, bounds: None };
//!     shafts.set_medium(haze)?;
//!     let pillar = shafts.add_mesh(Shape::Box { size: Vec3::new(0.4, 3.0, 0.4) }.mesh())?;
//!     let at = |t: f32| Mat4::from_rotation_y(t) * Mat4::from_translation(Vec3::new(1.0, 1.5, 0.0));
//!     let object = shafts.add_object(pillar, at(0.0), ObjectFlags::CASTS_SHADOWS)?;
//!     let view_from_world = Mat4::look_at_rh(Vec3::new(0.0, 1.7, 6.0), Vec3::Y, Vec3::Y);
//!     let clip_from_view = Mat4::perspective_rh(1.0, size[0] as f32 / size[1] as f32, 0.1, 100.0);
//!     for frame in 0..100 {
//!         let mut encoder = device.create_command_encoder(&Default::default());
//!         // ... your passes draw the frame into `hdr` and `depth` ...
//!         shafts.set_object_transform(object, at(frame as f32 * 0.02))?;
//!         let view = HostView { view_from_world, clip_from_view, size, depth, target: hdr };
//!         shafts.record(&mut encoder, &view)?;
//!         // ... your tone map and UI read `hdr` ...
//!         queue.submit([encoder.finish()]);
//!         for stats in shafts.collect()? {
//!             println!("frame {}: {:.0} % recomputed", stats.ticket.frame, stats.coverage * 100.0);
//!         }
//!     }
//!     Ok(())
//! }
//! ```
//!
//! The CLI's [`Renderer`] (TOML scenes, its own surface pass, anti-aliasing and tone map,
//! `--check`) is the harness over the same core.

#![deny(missing_docs)]

pub mod compare;
pub(crate) mod core;
pub mod error;
pub mod gpu;
pub mod image;
pub(crate) mod light;
pub mod options;
pub(crate) mod passes;
pub mod physics;
pub(crate) mod readbacks;
pub mod renderer;
pub mod scene;
pub(crate) mod schedule;
pub(crate) mod slots;
pub(crate) mod view;
pub mod volumetrics;

pub use error::{Error, Result};
pub use gpu::context::ContextOptions;
pub use gpu::{AdapterSummary, GpuContext};
pub use options::{
    Arm, Base, FrameStats, FrameTicket, FroxelOptions, MaskKind, MaskTile, MaskedPass, Method, Precision,
    RenderOptions, Reuse, ScatterScale, ShadowFilter, DEFAULT_BASE, DEFAULT_FALLBACK_COVERAGE, DEFAULT_MEMORY_BUDGET,
    DEFAULT_METHOD, DEFAULT_RAYMARCH_STEPS, TILE,
};
pub use renderer::{FrameTiming, HostDepth, HostView, Renderer};
pub use volumetrics::{LightId, MeshId, ObjectFlags, ObjectId, Settings, Volumetrics};
