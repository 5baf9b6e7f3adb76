//! Per-pass GPU times from timestamp queries.
//!
//! A small replacement for `wgpu-profiler` (one dependency fewer, and our frame is a flat list
//! of passes, no nesting): each pass asks for its begin/end timestamp writes under a label; after
//! the frame the queries are resolved and copied into a read-back buffer of the caller's (one per
//! frame in flight, so that reading them never stalls the next frames), and
//! [`PassTimer::times`] sums the ticks per label (the six shadow-map faces of a point light are
//! six passes under one label). Without `TIMESTAMP_QUERY` every request returns `None` and
//! there are no times.

/// Most timestamped passes per frame (hall-night's eight lights, six faces each for its point
/// lamps and a depth hierarchy each, past 256 with anti-aliasing: the last passes went untimed).
const CAPACITY: u32 = 1024;

/// Timestamp queries of one frame's passes.
pub struct PassTimer {
    queries: Option<(wgpu::QuerySet, wgpu::Buffer)>,
    labels: Vec<&'static str>,
    period_ns: f64,
}

impl PassTimer {
    /// Creates the query set when the device has timestamp queries.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Self {
        let queries = device.features().contains(wgpu::Features::TIMESTAMP_QUERY).then(|| {
            (
                device.create_query_set(&wgpu::QuerySetDescriptor {
                    label: Some("pass timestamps"),
                    ty: wgpu::QueryType::Timestamp,
                    count: CAPACITY * 2,
                }),
                device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("pass timestamps resolve"),
                    size: Self::BYTES,
                    usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: false,
                }),
            )
        });
        Self { queries, labels: Vec::new(), period_ns: queue.get_timestamp_period() as f64 }
    }

    /// Size of a read-back buffer for [`Self::resolve`] (`COPY_DST | MAP_READ`).
    pub const BYTES: u64 = CAPACITY as u64 * 2 * 8;

    /// Whether times will be measured.
    pub fn enabled(&self) -> bool {
        self.queries.is_some()
    }

    /// Starts a frame.
    pub fn begin_frame(&mut self) {
        self.labels.clear();
    }

    fn slot(&mut self, label: &'static str) -> Option<(&wgpu::QuerySet, u32)> {
        let (set, _) = self.queries.as_ref()?;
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

    /// Records the resolve of this frame's queries and their copy into `readback` (call after
    /// the last pass; `None`: the frame's times are not read). Returns the labels, in recorded
    /// order, that [`Self::times`] needs with the ticks read from `readback`.
    pub fn resolve(&self, encoder: &mut wgpu::CommandEncoder, readback: Option<&wgpu::Buffer>) -> Vec<&'static str> {
        let (Some((set, resolve)), Some(readback)) = (&self.queries, readback) else { return Vec::new() };
        let n = self.labels.len() as u32 * 2;
        if n > 0 {
            encoder.resolve_query_set(set, 0..n, resolve, 0);
            encoder.copy_buffer_to_buffer(resolve, 0, readback, 0, n as u64 * 8);
        }
        self.labels.clone()
    }

    /// Milliseconds per label, in first-recorded order, from the `ticks` (two per label, begin
    /// and end) read back for the frame that recorded `labels`.
    pub fn times(&self, labels: &[&'static str], ticks: &[u64]) -> Vec<(&'static str, f64)> {
        let mut out: Vec<(&'static str, f64)> = Vec::new();
        for (k, label) in labels.iter().enumerate() {
            let ms = ticks[2 * k + 1].saturating_sub(ticks[2 * k]) as f64 * self.period_ns * 1e-6;
            match out.iter_mut().find(|(l, _)| l == label) {
                Some((_, t)) => *t += ms,
                None => out.push((label, ms)),
            }
        }
        out
    }
}
