//! Headless wgpu: device creation, error capture, read-back of textures.

pub mod context;
pub mod profiling;
pub mod readback;

pub use context::{AdapterSummary, GpuContext};
