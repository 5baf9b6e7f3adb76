//! The GPU context: one headless device on any adapter (a real GPU or Mesa's lavapipe).
//!
//! Validation errors are never lost: every frame runs inside an error scope
//! ([`GpuContext::scoped`]), and errors outside any scope are collected by an uncaptured-error
//! handler and reported by [`GpuContext::take_uncaptured`].
//!
//! No paper: device plumbing; errors caught with wgpu's error scopes, as gfx-rs/wgpu's own tests
//! do.

use std::sync::{Arc, Mutex};

use serde::Serialize;

use crate::error::{Error, Result};

/// What the adapter is, for logs, `stats.json` and `bench.json`.
#[derive(Clone, Debug, Serialize)]
pub struct AdapterSummary {
    /// Adapter name, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
    pub name: String,
    /// Backend, e.g. "Vulkan".
    pub backend: String,
    /// Device type, e.g. "Cpu" or "DiscreteGpu".
    pub device_type: String,
    /// Driver name.
    pub driver: String,
    /// Driver version / info string.
    pub driver_info: String,
}

/// A device and queue, with what we know about the adapter.
pub struct GpuContext {
    /// The wgpu device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// Adapter description.
    pub adapter: AdapterSummary,
    /// Whether timestamp queries are available (per-pass GPU times).
    pub has_timestamps: bool,
    uncaptured: Arc<Mutex<Vec<String>>>,
}

/// How to create the context.
#[derive(Clone, Copy, Debug, Default)]
pub struct ContextOptions {
    /// Turn on backend validation layers (tests do; costs time).
    pub validation: bool,
}

/// The device features the renderer uses where `adapter` has them: timestamp queries (per-pass
/// GPU times) and blendable 32-bit float targets (needed by the hybrid and adaptive methods).
pub fn required_features(adapter: &wgpu::Adapter) -> wgpu::Features {
    let mut features = wgpu::Features::empty();
    if adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
        features |= wgpu::Features::TIMESTAMP_QUERY;
    }
    // MIN/MAX blending of R32Float gives the shadow volumes' front and back distances in one
    // pass (lavapipe and desktop GPUs have it); the hybrid method reports its absence.
    features | (adapter.features() & wgpu::Features::FLOAT32_BLENDABLE)
}

/// The device limits the renderer asks for: wgpu's defaults with `adapter`'s largest textures
/// (up to 16384), storage bindings and buffers.
pub fn required_limits(adapter: &wgpu::Adapter) -> wgpu::Limits {
    let adapter_limits = adapter.limits();
    wgpu::Limits {
        max_texture_dimension_2d: adapter_limits.max_texture_dimension_2d.min(16384),
        max_storage_buffer_binding_size: adapter_limits.max_storage_buffer_binding_size,
        max_buffer_size: adapter_limits.max_buffer_size,
        ..wgpu::Limits::default()
    }
}

impl GpuContext {
    /// Creates a device on the first adapter wgpu offers (honouring `WGPU_BACKEND`,
    /// `WGPU_ADAPTER_NAME`), or fails with an [`Error::NoAdapter`] that says what to install.
    pub fn new(options: ContextOptions) -> Result<Self> {
        pollster::block_on(Self::new_async(options))
    }

    async fn new_async(options: ContextOptions) -> Result<Self> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        if options.validation {
            desc.flags |= wgpu::InstanceFlags::debugging();
        }
        let instance = wgpu::Instance::new(desc);
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                force_fallback_adapter: false,
                compatible_surface: None,
            })
            .await
            .map_err(|e| Error::NoAdapter(e.to_string()))?;
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("crepuscular device"),
                required_features: required_features(&adapter),
                required_limits: required_limits(&adapter),
                experimental_features: wgpu::ExperimentalFeatures::disabled(),
                memory_hints: wgpu::MemoryHints::Performance,
                trace: wgpu::Trace::Off,
            })
            .await
            .map_err(|e| Error::Device(e.to_string()))?;
        Ok(Self::from_device(device, queue, &adapter))
    }

    /// Wraps a device that the caller created (e.g. on an adapter compatible with a window's
    /// surface), ideally with [`required_features`] and [`required_limits`] of its adapter:
    /// the adapter summary is filled in, timestamp queries are used when the device has them,
    /// and errors outside any scope are collected as with [`GpuContext::new`].
    pub fn from_device(device: wgpu::Device, queue: wgpu::Queue, adapter: &wgpu::Adapter) -> Self {
        let info = adapter.get_info();
        let has_timestamps = device.features().contains(wgpu::Features::TIMESTAMP_QUERY);
        let uncaptured = Arc::new(Mutex::new(Vec::new()));
        let sink = uncaptured.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            sink.lock().unwrap_or_else(|p| p.into_inner()).push(e.to_string());
        }));
        Self {
            device,
            queue,
            adapter: AdapterSummary {
                name: info.name,
                backend: format!("{:?}", info.backend),
                device_type: format!("{:?}", info.device_type),
                driver: info.driver,
                driver_info: info.driver_info,
            },
            has_timestamps,
            uncaptured,
        }
    }

    /// Runs `f` inside validation and out-of-memory error scopes; any error becomes
    /// [`Error::Gpu`] naming `scope`.
    pub fn scoped<T>(&self, scope: &str, f: impl FnOnce() -> T) -> Result<T> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let out = f();
        let v = pollster::block_on(validation.pop());
        let o = pollster::block_on(oom.pop());
        if let Some(e) = v.or(o) {
            return Err(Error::Gpu { scope: scope.to_string(), message: e.to_string() });
        }
        self.take_uncaptured()?;
        Ok(out)
    }

    /// Fails with the first error that no scope caught, if any.
    pub fn take_uncaptured(&self) -> Result<()> {
        let mut errors = self.uncaptured.lock().unwrap_or_else(|p| p.into_inner());
        if errors.is_empty() {
            return Ok(());
        }
        let message = errors.join("\n");
        errors.clear();
        Err(Error::Gpu { scope: "uncaptured".into(), message })
    }

    /// Blocks until the GPU has finished all submitted work.
    pub fn wait_idle(&self) -> Result<()> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| Error::Device(format!("waiting for the GPU: {e}")))
    }
}
