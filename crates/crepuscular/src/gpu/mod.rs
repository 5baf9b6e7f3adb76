//! Headless wgpu: device creation, error capture, read-back, and the builders the passes make
//! their textures (`targets`), layouts and pipelines (`pipeline`) with.
//!
//! No paper: plumbing (the builders after rend3's layout builders).

pub mod context;
pub(crate) mod pipeline;
pub(crate) mod profiling;
pub mod readback;
pub(crate) mod targets;

pub use context::{AdapterSummary, GpuContext};
