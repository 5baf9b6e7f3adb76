//! # crepuscular
//!
//! Real-time volumetric shadows ("god rays") in a homogeneous single-scattering medium, on the
//! GPU through wgpu, after H.-Y. Lin, *Temporally Adaptive Sampling for Volumetric Shadow
//! Algorithms* (NCTU), which builds on C. Wyman and S. Ramsey, *Interactive Volumetric Shadows
//! in Participating Media with Single-Scattering* (IEEE RT 2008) and B. Sun, R. Ramamoorthi,
//! S. Narasimhan, S. Nayar, *A Practical Analytic Single Scattering Model for Real Time
//! Rendering* (SIGGRAPH 2005).
//!
//! The frame (see [`renderer`]): animate → shadow map → surface pass (`ds`, `Ls`) →
//! scattering (`Lsctr`, Eq. 1 of the thesis) → composite `Ls·e^{−σt·ds} + Lsctr` → tone map.
//!
//! - [`scene`]: the scene model, TOML scene files, mesh loaders, built-in scenes.
//! - [`physics`]: the CPU f64 reference integrator (ground truth for tests).
//! - [`gpu`]: headless wgpu context and read-back helpers.
//! - `passes` (crate-private): one module per GPU pass; `schedule` (crate-private): how the
//!   adaptive method picks each frame's way by measured cost.
//! - [`renderer`]: the frame; the types a caller sets ([`RenderOptions`], [`Method`],
//!   [`MaskKind`], [`Precision`], [`ScatterScale`], [`Reuse`], [`MaskedPass`]) are re-exported
//!   here at the crate root.
//! - [`image`]: PNG and PFM output.
//! - [`compare`]: bit-exact comparison of two images.

#![deny(missing_docs)]

pub mod compare;
pub mod error;
pub mod gpu;
pub mod image;
pub(crate) mod passes;
pub mod physics;
pub(crate) mod readbacks;
pub mod renderer;
pub mod scene;
pub(crate) mod schedule;

pub use error::{Error, Result};
pub use gpu::context::ContextOptions;
pub use gpu::{AdapterSummary, GpuContext};
pub use passes::shadow_volumes::NONE_FRONT;
pub use passes::surface::NO_SURFACE_DS;
pub use passes::temporal_mask::{MaskKind, MaskTile, Precision, TILE};
pub use renderer::{
    FrameStats, FrameTicket, FrameTiming, HostDepth, MaskedPass, Method, RenderOptions, Renderer, Reuse, ScatterScale,
    DEFAULT_FALLBACK_COVERAGE,
};
pub use schedule::Arm;
