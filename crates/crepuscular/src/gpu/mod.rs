//! Headless wgpu: device creation, error capture, read-back, and the builders the passes make
//! their textures ([`targets`]), layouts and pipelines ([`pipeline`]) with.

pub mod context;
pub mod pipeline;
pub mod profiling;
pub mod readback;
pub mod targets;

pub use context::{AdapterSummary, GpuContext};
