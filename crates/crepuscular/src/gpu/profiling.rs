//! Per-pass GPU times from timestamp queries.
//!
//! A small replacement for `wgpu-profiler` (one dependency fewer, and our frame is a flat list
//! of passes, no nesting): each pass asks for its begin/end timestamp writes under a label; after
//! the frame the queries are resolved, read back, and summed per label (the six shadow-map faces
//! of a point light are six passes under one label). Without `TIMESTAMP_QUERY` every request
//! returns `None` and [`PassTimer::read`] returns no times.

use crate::error::Result;
use crate::gpu::GpuContext;

/// Most timestamped passes per frame.
const CAPACITY: u32 = 32;

/// Timestamp queries of one frame's passes.
pub struct PassTimer {
    queries: Option<(wgpu::QuerySet, wgpu::Buffer, wgpu::Buffer)>,
    labels: Vec<&'static str>,
    period_ns: f64,
}

impl PassTimer {
    /// Creates the query set when the device has timestamp queries.
    pub fn new(ctx: &GpuContext) -> Self {
        let queries = ctx.device.features().contains(wgpu::Features::TIMESTAMP_QUERY).then(|| {
            let size = CAPACITY as u64 * 2 * 8;
            (
                ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
                    label: Some("pass timestamps"),
                    ty: wgpu::QueryType::Timestamp,
                    count: CAPACITY * 2,
                }),
                ctx.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("pass timestamps resolve"),
                    size,
                    usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: false,
                }),
                ctx.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("pass timestamps readback"),
                    size,
                    usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                    mapped_at_creation: false,
                }),
            )
        });
        Self { queries, labels: Vec::new(), period_ns: ctx.queue.get_timestamp_period() as f64 }
    }

    /// Whether times will be measured.
    pub fn enabled(&self) -> bool {
        self.queries.is_some()
    }

    /// Starts a frame.
    pub fn begin_frame(&mut self) {
        self.labels.clear();
    }

    fn slot(&mut self, label: &'static str) -> Option<(&wgpu::QuerySet, u32)> {
        let (set, _, _) = self.queries.as_ref()?;
        if self.labels.len() as u32 >= CAPACITY {
            return None;
        }
        self.labels.push(label);
        Some((set, (self.labels.len() as u32 - 1) * 2))
    }

    /// Timestamp writes for a render pass labelled `label`.
    pub fn render(&mut self, label: &'static str) -> Option<wgpu::RenderPassTimestampWrites<'_>> {
        self.slot(label).map(|(query_set, i)| wgpu::RenderPassTimestampWrites {
            query_set,
            beginning_of_pass_write_index: Some(i),
            end_of_pass_write_index: Some(i + 1),
        })
    }

    /// Timestamp writes for a compute pass labelled `label`.
    pub fn compute(&mut self, label: &'static str) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        self.slot(label).map(|(query_set, i)| wgpu::ComputePassTimestampWrites {
            query_set,
            beginning_of_pass_write_index: Some(i),
            end_of_pass_write_index: Some(i + 1),
        })
    }

    /// Records the resolve of this frame's queries (call after the last pass).
    pub fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        if let Some((set, resolve, readback)) = &self.queries {
            let n = self.labels.len() as u32 * 2;
            if n > 0 {
                encoder.resolve_query_set(set, 0..n, resolve, 0);
                encoder.copy_buffer_to_buffer(resolve, 0, readback, 0, n as u64 * 8);
            }
        }
    }

    /// Milliseconds per label, in first-recorded order (after the frame's submission finished).
    pub fn read(&self, ctx: &GpuContext) -> Result<Vec<(&'static str, f64)>> {
        let Some((_, _, readback)) = &self.queries else { return Ok(Vec::new()) };
        let n = self.labels.len() as u64 * 2;
        if n == 0 {
            return Ok(Vec::new());
        }
        let ticks: Vec<u64> = super::readback::map_read(ctx, readback.slice(..n * 8), "timestamps", |data| {
            bytemuck::cast_slice(data).to_vec()
        })?;
        let mut out: Vec<(&'static str, f64)> = Vec::new();
        for (k, label) in self.labels.iter().enumerate() {
            let ms = ticks[2 * k + 1].saturating_sub(ticks[2 * k]) as f64 * self.period_ns * 1e-6;
            match out.iter_mut().find(|(l, _)| l == label) {
                Some((_, t)) => *t += ms,
                None => out.push((label, ms)),
            }
        }
        Ok(out)
    }
}
