//! The per-frame statistics read back without stalling: a ring of [`SLOTS`] pairs of
//! read-back buffers (the pass timestamps, the temporal mask's tile list). A frame takes a free
//! slot when it is recorded, copies its statistics into it and asks for the slot's mapping on
//! its encoder's submission (`map_buffer_on_submit`): the mapping happens only once that
//! command buffer has run on the GPU, so statistics exist only for frames that ran. The
//! device's polls (non-blocking in the per-frame path) finish the mapping, and
//! [`Readbacks::take_ready`] hands back what arrived, a frame or more late, and frees the slot.
//! A frame whose encoder was dropped unsubmitted never maps: once a later frame has arrived
//! (the queue runs in submission order), its slot is freed without statistics. A frame that
//! finds no free slot (the host collects too rarely, or the GPU is more than [`SLOTS`] frames
//! behind) is rendered all the same, without statistics.

use crate::error::{Error, Result};
use crate::gpu::profiling::PassTimer;
use crate::gpu::readback::{map_on_submit, on_work_done, PendingMap};

/// Frames whose statistics may be in flight at once.
pub const SLOTS: usize = 3;

/// What a frame recorded into its slot.
pub struct Recorded<T> {
    /// The caller's description of the frame.
    pub frame: T,
    /// The timestamp labels, in recorded order (empty: no times).
    pub labels: Vec<&'static str>,
    /// Bytes of tile lists copied (0: none).
    pub tiles: u64,
}

/// What came back for one frame.
pub struct Arrived<T> {
    /// The caller's description of the frame.
    pub frame: T,
    /// The timestamp labels, in recorded order.
    pub labels: Vec<&'static str>,
    /// Begin and end ticks of each label's pass.
    pub ticks: Vec<u64>,
    /// The tile lists' words, when they were copied.
    pub tiles: Option<Vec<u32>>,
}

struct Slot<T> {
    timestamps: Option<wgpu::Buffer>,
    tiles: Option<wgpu::Buffer>,
    /// The frame recorded into it: its recording number, what it recorded, its mappings.
    frame: Option<(u64, Recorded<T>, Vec<PendingMap>)>,
}

/// The ring.
pub struct Readbacks<T> {
    slots: Vec<Slot<T>>,
    /// Frames recorded into a slot so far.
    recorded: u64,
}

fn buffer(device: &wgpu::Device, label: &str, size: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    })
}

/// The first `n` bytes of mapped `buffer` as `W`s; unmaps it.
fn read<W: bytemuck::Pod>(buffer: &wgpu::Buffer, n: u64) -> Vec<W> {
    let slice = buffer.slice(..n);
    let out = bytemuck::cast_slice(&slice.get_mapped_range()).to_vec();
    buffer.unmap();
    out
}

impl<T> Readbacks<T> {
    /// Timestamp buffers when `timer` measures; tile-list buffers made as frames need them
    /// ([`Self::ensure_tiles`]).
    pub fn new(device: &wgpu::Device, timer: &PassTimer) -> Self {
        let slots = (0..SLOTS)
            .map(|_| Slot {
                timestamps: timer.enabled().then(|| buffer(device, "pass timestamps readback", PassTimer::BYTES)),
                tiles: None,
                frame: None,
            })
            .collect();
        Self { slots, recorded: 0 }
    }

    /// Gives free slot `k` a tile-list buffer of at least `bytes` (doubled past its size: a frame
    /// with more lights masked than before).
    pub fn ensure_tiles(&mut self, device: &wgpu::Device, k: usize, bytes: u64) {
        let slot = &mut self.slots[k];
        debug_assert!(slot.frame.is_none(), "only a free slot's buffer is replaced");
        let size = slot.tiles.as_ref().map_or(0, wgpu::Buffer::size);
        if size < bytes {
            slot.tiles = Some(buffer(device, "temporal::tiles readback", bytes.max(2 * size)));
        }
    }

    /// A free slot, if any.
    pub fn free(&self) -> Option<usize> {
        self.slots.iter().position(|s| s.frame.is_none())
    }

    /// Slot `k`'s timestamp buffer.
    pub fn timestamps(&self, k: usize) -> Option<&wgpu::Buffer> {
        self.slots[k].timestamps.as_ref()
    }

    /// Slot `k`'s tile-list buffer.
    pub fn tiles(&self, k: usize) -> Option<&wgpu::Buffer> {
        self.slots[k].tiles.as_ref()
    }

    /// Marks slot `k` as holding `recorded`, whose copies `encoder` holds: mapped once that
    /// encoder's command buffer has run.
    pub fn recorded(&mut self, k: usize, recorded: Recorded<T>, encoder: &wgpu::CommandEncoder) {
        let slot = &mut self.slots[k];
        // The frame's work itself (a frame with nothing to map arrives when it has run).
        let mut maps = vec![on_work_done(encoder)];
        if let (Some(b), n @ 1..) = (&slot.timestamps, recorded.labels.len() as u64 * 16) {
            maps.push(map_on_submit(encoder, b, n));
        }
        if let (Some(b), n @ 1..) = (&slot.tiles, recorded.tiles) {
            maps.push(map_on_submit(encoder, b, n));
        }
        slot.frame = Some((self.recorded, recorded, maps));
        self.recorded += 1;
    }

    /// The frames whose mappings finished (in slot order; the caller orders them), their slots
    /// freed. A failed mapping frees its slot and is reported after the others are taken.
    pub fn take_ready(&mut self) -> Result<Vec<Arrived<T>>> {
        let mut out = Vec::new();
        let mut failed = None;
        let mut newest = None;
        for slot in &mut self.slots {
            let Some((seq, _, maps)) = &slot.frame else { continue };
            let results: Option<Vec<_>> = maps.iter().map(PendingMap::result).collect();
            let Some(results) = results else { continue };
            newest = newest.max(Some(*seq));
            let (_, r, _) = slot.frame.take().expect("checked");
            if let Some(e) = results.into_iter().find_map(|r| r.err()) {
                for b in [&slot.timestamps, &slot.tiles].into_iter().flatten() {
                    b.unmap();
                }
                failed = Some(Error::Device(format!("mapping the frame statistics: {e}")));
                continue;
            }
            let n = r.labels.len() as u64 * 16;
            let ticks = match (&slot.timestamps, n) {
                (Some(b), 1..) => read(b, n),
                _ => Vec::new(),
            };
            let tiles = match (&slot.tiles, r.tiles) {
                (Some(b), n @ 1..) => Some(read(b, n)),
                _ => None,
            };
            out.push(Arrived { frame: r.frame, labels: r.labels, ticks, tiles });
        }
        // Frames recorded before one that ran, and still unmapped, were never submitted.
        if let Some(newest) = newest {
            for slot in &mut self.slots {
                if slot.frame.as_ref().is_some_and(|(seq, _, _)| *seq < newest) {
                    slot.frame = None;
                }
            }
        }
        match failed {
            Some(e) => Err(e),
            None => Ok(out),
        }
    }
}
