//! The per-frame uniform shared by every pass after the shadow map, and its bind group
//! (group 0: the uniform, the shadow map, the comparison sampler); the frame's parity and the
//! [`PingPong`] pairs it selects from (kajiya's `PingPongTemporalResource`): the targets whose
//! last-frame values the temporal mask compares against are pairs, written alternately, so last
//! frame's are still there, without copies.

use bytemuck::{Pod, Zeroable};
use glam::{Vec3, Vec4};

use crate::light::light_faces_to;
use crate::scene::{Light, LightKind, Phase, RenderSettings, Scene};
use crate::view::View;

/// Mirrored in `common.wgsl` as `FrameUniform`; field comments there.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct FrameUniform {
    /// Clip from world (camera).
    pub clip_from_world: [[f32; 4]; 4],
    /// Columns: the camera's ray basis (right·tan·aspect, up·tan, forward; w unused), see
    /// [`crate::scene::Camera::ray_basis`].
    pub ray_basis: [[f32; 4]; 4],
    /// Eye position.
    pub eye: [f32; 4],
    /// Light position; w: 0 point, 1 spot.
    pub light_position: [f32; 4],
    /// Radiant intensity I0 (W/sr).
    pub light_intensity: [f32; 4],
    /// Spot axis; w: cos(cutoff).
    pub spot_axis: [f32; 4],
    /// σs (1/m).
    pub sigma_s: [f32; 4],
    /// σt (1/m).
    pub sigma_t: [f32; 4],
    /// x: HG g; y: 1 for HG.
    pub phase: [f32; 4],
    /// Width, height, 1/width, 1/height.
    pub size: [f32; 4],
    /// March step (m), max samples, exposure, shadow-volume extrusion length (m).
    pub march: [f32; 4],
    /// Scattering resolution divisor; the light's cull rectangle on the scattering grid,
    /// `[lo, hi)` packed `x | y << 16` in y (lo) and z (hi) (the whole grid unless
    /// [`Self::with_cull`]).
    pub scatter: [u32; 4],
    /// Faces, texels per side, texel angle, normal offset in texels.
    pub shadow: [f32; 4],
    /// Clip from world of each shadow-map face.
    pub light_clip_from_world: [[[f32; 4]; 4]; 6],
    /// Fog box lowest corner; w: 1 bounded, 0 the medium fills all space.
    pub medium_min: [f32; 4],
    /// Fog box highest corner.
    pub medium_max: [f32; 4],
}

/// Surface normal offset of the shadow lookup, in shadow-map texels (against acne).
pub const NORMAL_OFFSET_TEXELS: f32 = 1.5;

impl FrameUniform {
    /// The uniform of `light` (one of `scene`'s) seen from `view` at image size `size` with the light's far plane
    /// `light_far` (see [`far_plane`]; nothing in it depends on the frame index).
    pub fn new(
        scene: &Scene,
        light: &Light,
        view: &View,
        render: &RenderSettings,
        size: [u32; 2],
        scatter_scale: u32,
        light_far: f32,
    ) -> Self {
        let clip_from_world = view.clip_from_world;
        let [right, up, forward] = view.ray_basis;
        let (faces, texel_angle) = light_faces_to(scene, light, light_far);
        let mut light_clip_from_world = [[[0.0; 4]; 4]; 6];
        for (k, f) in faces.iter().enumerate() {
            light_clip_from_world[k] = f.to_cols_array_2d();
        }
        let (kind, axis, cos_cutoff) = match &light.kind {
            LightKind::Point => (0.0, Vec3::Z, -1.0),
            LightKind::Spot { target, cutoff_deg } => {
                (1.0, (*target - light.position).normalize(), cutoff_deg.to_radians().cos())
            }
            LightKind::Directional { direction } => (2.0, *direction, -1.0),
        };
        // Shadow volumes are extruded this far: past the far plane, or for a directional light
        // across the whole depth range around the fog box's centre.
        let extrude = if kind == 2.0 { 2.0 * light_far } else { light_far };
        let phase = match scene.medium.phase {
            Phase::Isotropic => [0.0, 0.0, 0.0, 0.0],
            Phase::HenyeyGreenstein(g) => [g, 1.0, 0.0, 0.0],
        };
        let v4 = |v: Vec3, w: f32| Vec4::from((v, w)).to_array();
        Self {
            clip_from_world: clip_from_world.to_cols_array_2d(),
            ray_basis: [v4(right, 0.0), v4(up, 0.0), v4(forward, 0.0), [0.0; 4]],
            eye: v4(view.eye, 1.0),
            light_position: v4(light.position, kind),
            light_intensity: v4(light.intensity, 0.0),
            spot_axis: v4(axis, cos_cutoff),
            sigma_s: v4(scene.medium.sigma_s, 0.0),
            sigma_t: v4(scene.medium.sigma_t(), 0.0),
            phase,
            size: [size[0] as f32, size[1] as f32, 1.0 / size[0] as f32, 1.0 / size[1] as f32],
            march: [render.march_step, render.max_samples as f32, render.exposure, extrude],
            scatter: [scatter_scale, 0, 0xffff | 0xffff << 16, 0],
            shadow: [faces.len() as f32, light.shadow_map_size as f32, texel_angle, NORMAL_OFFSET_TEXELS],
            light_clip_from_world,
            medium_min: scene.medium.bounds.map_or([0.0; 4], |b| v4(b.min, 1.0)),
            medium_max: scene.medium.bounds.map_or([0.0; 4], |b| v4(b.max, 0.0)),
        }
    }
}

impl FrameUniform {
    /// The uniform with the cull rectangle `[x0, y0, x1, y1)` on the scattering grid.
    pub fn with_cull(mut self, rect: [u32; 4]) -> Self {
        self.scatter[1] = rect[0] | rect[1] << 16;
        self.scatter[2] = rect[2] | rect[3] << 16;
        self
    }
}

/// This frame's and last frame's of a per-frame resource (kajiya's `PingPongTemporalResource`):
/// the frame writes the slot of its parity and reads last frame's from the other, and
/// [`FrameResources::advance`] swaps them. Without history it has one slot, in both roles.
pub struct PingPong<T>(Vec<T>);

impl<T> PingPong<T> {
    /// Two slots (`history`) or one, slot `k` made by `make(k)`.
    pub fn new(history: bool, make: impl FnMut(usize) -> T) -> Self {
        Self((0..1 + usize::from(history)).map(make).collect())
    }

    /// As many slots as `other`, slot `k` made by `make(k)`.
    pub fn like<U>(other: &PingPong<U>, make: impl FnMut(usize) -> T) -> Self {
        Self((0..other.0.len()).map(make).collect())
    }

    /// Slot `k` (modulo the number of slots).
    pub fn slot(&self, k: usize) -> &T {
        &self.0[k % self.0.len()]
    }

    /// This frame's.
    pub fn current(&self, frame: &FrameResources) -> &T {
        self.slot(frame.parity)
    }

    /// Whether it has two slots (last frame's kept).
    pub fn has_history(&self) -> bool {
        self.0.len() == 2
    }

    /// Each slot mapped by `f`.
    pub fn map<U>(&self, f: impl FnMut(&T) -> U) -> PingPong<U> {
        PingPong(self.0.iter().map(f).collect())
    }
}

/// The frame uniform buffer and the group-0 layout every pass after the shadow map binds.
pub struct FrameResources {
    /// The uniform buffer.
    pub buffer: wgpu::Buffer,
    /// Group 0 layout: uniform, shadow map (depth 2D array), comparison sampler.
    pub layout: wgpu::BindGroupLayout,
    /// Group 0 bind group per shadow-map slot.
    groups: PingPong<wgpu::BindGroup>,
    /// Which slot of every [`PingPong`] this frame writes.
    parity: usize,
}

impl FrameResources {
    /// Creates the buffer and binds `shadow_map` (depth 2D-array views).
    pub fn new(device: &wgpu::Device, shadow_map: &PingPong<wgpu::TextureView>) -> Self {
        Self::with_layout(device, Self::make_layout(device), shadow_map)
    }

    /// A frame (another light's) with `other`'s layout, so that a pipeline built over either
    /// binds both, and its parity.
    pub fn sharing(device: &wgpu::Device, other: &FrameResources, shadow_map: &PingPong<wgpu::TextureView>) -> Self {
        let mut frame = Self::with_layout(device, other.layout.clone(), shadow_map);
        frame.parity = other.parity;
        frame
    }

    /// Takes `other`'s parity: both write the same slot of their pairs this frame.
    pub fn follow(&mut self, other: &FrameResources) {
        self.parity = other.parity;
    }

    /// The camera's frame of a scene without a shadow map of its own (the passes shared by every
    /// light: the host's depth, the upsample, the composites): a 1×1 placeholder bound.
    pub fn camera(device: &wgpu::Device, history: bool) -> Self {
        let texture = crate::gpu::targets::texture(
            device,
            "camera frame placeholder shadow map",
            crate::gpu::targets::extent([1, 1]),
            1,
            wgpu::TextureFormat::Depth32Float,
            wgpu::TextureUsages::TEXTURE_BINDING,
        );
        let view = texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        Self::new(device, &PingPong::new(history, |_| view.clone()))
    }

    fn make_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
        let all = wgpu::ShaderStages::VERTEX_FRAGMENT | wgpu::ShaderStages::COMPUTE;
        device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame layout"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: all,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: all,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2Array,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: all,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
            ],
        })
    }

    fn with_layout(
        device: &wgpu::Device,
        layout: wgpu::BindGroupLayout,
        shadow_map: &PingPong<wgpu::TextureView>,
    ) -> Self {
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame uniform"),
            size: std::mem::size_of::<FrameUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow comparison sampler"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let groups = shadow_map.map(|view| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("frame bind group"),
                layout: &layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(view) },
                    wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(&sampler) },
                ],
            })
        });
        Self { buffer, layout, groups, parity: 0 }
    }

    /// Group 0 of this frame.
    pub fn bind_group(&self) -> &wgpu::BindGroup {
        self.groups.current(self)
    }

    /// Starts a new frame: every [`PingPong`] swaps, last frame's targets become the history.
    pub fn advance(&mut self) {
        self.parity ^= 1;
    }

    /// Uploads this frame's uniform.
    pub fn update(&self, queue: &wgpu::Queue, uniform: &FrameUniform) {
        queue.write_buffer(&self.buffer, 0, bytemuck::bytes_of(uniform));
    }
}
