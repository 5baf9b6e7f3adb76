//! The example's host application, a stand-in for a game engine: its own scene (a floor, three
//! pillars and a spinning torus knot in a spot light), its own WGSL shader drawing it into its
//! own HDR colour target and depth buffer (standard Z, finite far plane: not crepuscular's
//! conventions), and its own tone map. crepuscular's shafts are added through the handle API
//! ([`Volumetrics`]): meshes and objects by handle, each object moved by
//! `set_object_transform` every frame, `record` into the host's encoder with the host's view.
//!
//! Shared by `main.rs` (window and `--offscreen` modes) and `tests/embed.rs`.

#![allow(dead_code)] // Each user (the program, the test) calls a part.

use bytemuck::{Pod, Zeroable};
use crepuscular::scene::shapes::Shape;
use crepuscular::scene::{Camera, Light, LightKind, Medium, Motion, Object, Phase, RenderSettings, Scene, Timeline};
use crepuscular::scene::{Mesh, SceneLight, Transform};
use crepuscular::{FrameTicket, HostView, LightId, MeshId, ObjectFlags, ObjectId, Settings, Volumetrics};
use glam::{Mat4, Vec3};
use wgpu::util::DeviceExt;

/// The host's depth buffer format.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// The host's near and far planes (m): a standard-Z, finite projection.
pub const NEAR: f32 = 0.1;
/// See [`NEAR`].
pub const FAR: f32 = 100.0;

const SHADER: &str = r#"
struct Frame {
    clip_from_world: mat4x4<f32>,
    eye: vec4<f32>,
    // xyz: position; w: cos(cutoff).
    light: vec4<f32>,
    axis: vec4<f32>,
    intensity: vec4<f32>,
    // rgb: ambient radiance; w: exposure (tone map).
    ambient: vec4<f32>,
};
struct Object {
    world_from_object: mat4x4<f32>,
    albedo: vec4<f32>,
};
@group(0) @binding(0) var<uniform> frame: Frame;
@group(1) @binding(0) var<uniform> object: Object;

struct Out {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
};

@vertex
fn vs_scene(@location(0) position: vec3<f32>) -> Out {
    let world = object.world_from_object * vec4<f32>(position, 1.0);
    return Out(frame.clip_from_world * world, world.xyz);
}

// Lambertian surfaces under a hard-edged spot light with a soft falloff to the edge, and a
// little ambient light. No shadows of its own: the shafts carry them.
@fragment
fn fs_scene(in: Out) -> @location(0) vec4<f32> {
    var n = normalize(cross(dpdx(in.world), dpdy(in.world)));
    if dot(n, frame.eye.xyz - in.world) < 0.0 {
        n = -n;
    }
    let to_light = frame.light.xyz - in.world;
    let r = length(to_light);
    let l = to_light / r;
    let c = dot(-l, frame.axis.xyz);
    let cone = smoothstep(frame.light.w, mix(frame.light.w, 1.0, 0.2), c);
    let direct = frame.intensity.rgb * cone * max(dot(n, l), 0.0) / (r * r);
    let albedo = object.albedo.rgb;
    return vec4<f32>(albedo / 3.14159265 * direct + albedo * frame.ambient.rgb, 1.0);
}

@group(0) @binding(1) var hdr: texture_2d<f32>;

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

fn tone_map(p: vec4<f32>) -> vec3<f32> {
    let x = textureLoad(hdr, vec2<i32>(p.xy), 0).rgb * frame.ambient.w;
    return x / (1.0 + x);
}

// Into an sRGB target (the format encodes).
@fragment
fn fs_tone_map(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return vec4<f32>(tone_map(p), 1.0);
}

// Into a UNORM target: encode sRGB here.
@fragment
fn fs_tone_map_encode(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let c = tone_map(p);
    let lo = c * 12.92;
    let hi = 1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055;
    return vec4<f32>(select(hi, lo, c <= vec3<f32>(0.0031308)), 1.0);
}
"#;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct FrameUniform {
    clip_from_world: [[f32; 4]; 4],
    eye: [f32; 4],
    light: [f32; 4],
    axis: [f32; 4],
    intensity: [f32; 4],
    ambient: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct ObjectUniform {
    world_from_object: [[f32; 4]; 4],
    albedo: [f32; 4],
}

const OBJECT_STRIDE: u64 = 256;
/// Objects the host draws at most (its uniform buffer's slots).
pub const MAX_OBJECTS: u64 = 1024;

/// The example's scene, as a description both the host and crepuscular's harness can render
/// (the test renders it both ways): camera, spot light, haze, a floor and a back wall, three
/// pillars and a torus knot spinning in the beam. 120 frames at 30 frames/s.
pub fn scene(size: [u32; 2]) -> Scene {
    let object = |name: &str, shape: Shape, albedo: Vec3, translate: Vec3, motion: Option<Motion>| Object {
        name: name.into(),
        mesh: std::sync::Arc::new(shape.mesh()),
        albedo,
        transform: Transform { translate, ..Transform::default() },
        motion,
        casts_shadows: true,
    };
    let pillar = |k: i32| {
        let x = -1.6 + 1.6 * k as f32;
        let shape = Shape::Box { size: Vec3::new(0.35, 3.0, 0.35) };
        object(&format!("pillar {k}"), shape, Vec3::new(0.7, 0.65, 0.6), Vec3::new(x, 1.5, -1.2), None)
    };
    let knot = Shape::TorusKnot { p: 2, q: 3, radius: 0.55, tube_radius: 0.12, segments: 160, sides: 12 };
    let spin =
        Motion::Spin { axis: Vec3::new(0.3, 1.0, 0.2).normalize(), deg_per_s: 45.0, pivot: Vec3::new(0.2, 1.3, 0.4) };
    let mut objects = vec![object(
        "floor",
        Shape::Box { size: Vec3::new(12.0, 0.1, 12.0) },
        Vec3::splat(0.6),
        Vec3::new(0.0, -0.05, 0.0),
        None,
    )];
    objects.push(object(
        "back wall",
        Shape::Box { size: Vec3::new(12.0, 7.0, 0.1) },
        Vec3::splat(0.5),
        Vec3::new(0.0, 3.5, -6.0),
        None,
    ));
    objects.extend((0..3).map(pillar));
    objects.push(object("knot", knot, Vec3::new(0.8, 0.4, 0.2), Vec3::new(0.2, 1.3, 0.4), Some(spin)));
    Scene {
        name: "embed".into(),
        camera: Camera { position: Vec3::new(0.5, 1.7, 5.5), target: Vec3::new(0.0, 1.2, -0.5), fov_y_deg: 55.0, size },
        lights: vec![SceneLight::from(Light {
            kind: LightKind::Spot { target: Vec3::new(1.5, 0.0, -0.6), cutoff_deg: 35.0 },
            position: Vec3::new(-5.5, 4.5, -1.4),
            intensity: Vec3::new(260.0, 245.0, 215.0),
            shadow_map_size: 512,
            volumetric: true,
        })],
        medium: Medium {
            sigma_a: Vec3::splat(0.02),
            sigma_s: Vec3::splat(0.2),
            phase: Phase::HenyeyGreenstein(0.4),
            bounds: None,
        },
        timeline: Timeline { fps: 30.0, frames: 120 },
        render: RenderSettings { march_step: 0.05, max_samples: 1024, exposure: 0.8 },
        objects,
    }
}

/// The crepuscular settings for `scene`'s render settings and `method` (the other fields at
/// their defaults).
pub fn settings(scene: &Scene, method: crepuscular::Method) -> Settings {
    Settings {
        method,
        march_step: scene.render.march_step,
        max_samples: scene.render.max_samples,
        ..Settings::default()
    }
}

struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
}

struct Placed {
    mesh: std::rc::Rc<GpuMesh>,
    id: ObjectId,
}

/// A mesh the host uploaded, and crepuscular's handle of it: objects of the same `Arc<Mesh>`
/// share both (the cache keeps the `Arc`, so its address stays that mesh's).
struct SharedMesh {
    mesh: std::sync::Arc<Mesh>,
    gpu: std::rc::Rc<GpuMesh>,
    id: MeshId,
}

/// The host: its scene, pipelines, targets, and crepuscular's [`Volumetrics`].
pub struct Host {
    device: wgpu::Device,
    queue: wgpu::Queue,
    size: [u32; 2],
    hdr_format: wgpu::TextureFormat,
    /// The scene it animates (its objects' poses at each frame are what it draws and what it
    /// gives crepuscular).
    pub scene: Scene,
    placed: Vec<Placed>,
    meshes: Vec<SharedMesh>,
    frame_uniform: wgpu::Buffer,
    object_uniforms: wgpu::Buffer,
    frame_group: wgpu::BindGroup,
    object_group: wgpu::BindGroup,
    scene_pipeline: wgpu::RenderPipeline,
    tone_layout: wgpu::BindGroupLayout,
    tone_group: wgpu::BindGroup,
    tone_pipelines: Vec<(wgpu::TextureFormat, wgpu::RenderPipeline)>,
    module: wgpu::ShaderModule,
    /// Its HDR colour target.
    pub hdr: wgpu::Texture,
    /// Its depth buffer.
    pub depth: wgpu::Texture,
    /// crepuscular, through the handle API.
    pub volumetrics: Volumetrics,
    /// The scene's lights in crepuscular, in the scene's order.
    pub lights: Vec<LightId>,
}

impl Host {
    /// The host on `device`, drawing `scene` at `size` into an HDR target of `hdr_format`
    /// (blendable), with crepuscular's `settings`.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: Scene,
        size: [u32; 2],
        hdr_format: wgpu::TextureFormat,
        settings: Settings,
    ) -> crepuscular::Result<Self> {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("embed host"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let uniform = |binding, dynamic, size| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: dynamic,
                min_binding_size: wgpu::BufferSize::new(size),
            },
            count: None,
        };
        let frame_size = std::mem::size_of::<FrameUniform>() as u64;
        let object_size = std::mem::size_of::<ObjectUniform>() as u64;
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("embed frame"),
            entries: &[uniform(0, false, frame_size)],
        });
        let object_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("embed object"),
            entries: &[uniform(0, true, object_size)],
        });
        let tone_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("embed tone map"),
            entries: &[
                uniform(0, false, frame_size),
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
            ],
        });
        let buffer = |label, size| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let frame_uniform = buffer("embed frame", frame_size);
        let object_uniforms = buffer("embed objects", OBJECT_STRIDE * MAX_OBJECTS);
        let frame_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("embed frame"),
            layout: &frame_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: frame_uniform.as_entire_binding() }],
        });
        let object_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("embed objects"),
            layout: &object_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &object_uniforms,
                    offset: 0,
                    size: wgpu::BufferSize::new(object_size),
                }),
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("embed scene"),
            bind_group_layouts: &[Some(&frame_layout), Some(&object_layout)],
            immediate_size: 0,
        });
        let scene_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("embed scene"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_scene"),
                compilation_options: Default::default(),
                buffers: &[wgpu::VertexBufferLayout {
                    array_stride: 12,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x3],
                }],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_scene"),
                compilation_options: Default::default(),
                targets: &[Some(hdr_format.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        let (hdr, depth) = targets(device, size, hdr_format);
        let tone_group = tone_group(device, &tone_layout, &frame_uniform, &hdr);
        let volumetrics = Volumetrics::new(device, queue, hdr_format, settings)?;
        let mut host = Self {
            device: device.clone(),
            queue: queue.clone(),
            size,
            hdr_format,
            scene: Scene { objects: Vec::new(), ..scene.clone() },
            placed: Vec::new(),
            meshes: Vec::new(),
            frame_uniform,
            object_uniforms,
            frame_group,
            object_group,
            scene_pipeline,
            tone_layout,
            tone_group,
            tone_pipelines: Vec::new(),
            module,
            hdr,
            depth,
            volumetrics,
            lights: Vec::new(),
        };
        host.volumetrics.set_medium(scene.medium)?;
        // Every light scatters in crepuscular's passes; the host's own shading here takes the
        // first (an example's simplification).
        for light in &scene.lights {
            host.lights.push(host.volumetrics.add_light(light.light.clone())?);
        }
        for object in scene.objects {
            host.add_object(object)?;
        }
        Ok(host)
    }

    /// Adds an object: to the host's own draws and, by handle, to crepuscular. Objects of the
    /// same `Arc<Mesh>` share the host's buffers and crepuscular's mesh handle (uploaded once).
    pub fn add_object(&mut self, object: Object) -> crepuscular::Result<usize> {
        if self.placed.len() as u64 >= MAX_OBJECTS {
            return Err(crepuscular::Error::InvalidOption(format!("the host draws at most {MAX_OBJECTS} objects")));
        }
        let shared = match self.meshes.iter().position(|m| std::sync::Arc::ptr_eq(&m.mesh, &object.mesh)) {
            Some(k) => k,
            None => {
                let Mesh { positions, triangles } = object.mesh.as_ref().clone();
                let init = |label, contents: &[u8], usage| {
                    self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some(label),
                        contents,
                        usage,
                    })
                };
                let gpu = GpuMesh {
                    vertices: init("embed vertices", bytemuck::cast_slice(&positions), wgpu::BufferUsages::VERTEX),
                    indices: init("embed indices", bytemuck::cast_slice(&triangles), wgpu::BufferUsages::INDEX),
                    count: triangles.len() as u32 * 3,
                };
                let id = self.volumetrics.add_mesh(Mesh { positions, triangles })?;
                self.meshes.push(SharedMesh { mesh: object.mesh.clone(), gpu: std::rc::Rc::new(gpu), id });
                self.meshes.len() - 1
            }
        };
        let (mesh, mesh_id) = (self.meshes[shared].gpu.clone(), self.meshes[shared].id);
        let flags = if object.casts_shadows { ObjectFlags::CASTS_SHADOWS } else { ObjectFlags::NONE };
        let id = self.volumetrics.add_object(mesh_id, object.transform.matrix(), flags)?;
        self.scene.objects.push(object);
        self.placed.push(Placed { mesh, id });
        Ok(self.placed.len() - 1)
    }

    /// Removes object `index` (of [`Self::scene`]'s objects).
    pub fn remove_object(&mut self, index: usize) -> crepuscular::Result<()> {
        let placed = self.placed.remove(index);
        self.scene.objects.remove(index);
        self.volumetrics.remove_object(placed.id)
    }

    /// The host's view matrices: the scene camera's look-at and a standard-Z perspective with a
    /// finite far plane ([`NEAR`], [`FAR`]).
    pub fn view(&self) -> (Mat4, Mat4) {
        let c = &self.scene.camera;
        let aspect = self.size[0] as f32 / self.size[1] as f32;
        (c.view_from_world(), Mat4::perspective_rh(c.fov_y_deg.to_radians(), aspect, NEAR, FAR))
    }

    /// Draws frame `index` of the host's scene into its HDR target and depth buffer, and moves
    /// crepuscular's objects to the same poses (`set_object_transform`).
    pub fn draw(&mut self, encoder: &mut wgpu::CommandEncoder, index: u32) -> crepuscular::Result<()> {
        let (view_from_world, clip_from_view) = self.view();
        let light = &self.scene.lights[0].light;
        let (axis, cos_cutoff) = match light.kind {
            LightKind::Spot { target, cutoff_deg } => {
                ((target - light.position).normalize(), cutoff_deg.to_radians().cos())
            }
            LightKind::Point => (Vec3::NEG_Y, -1.0),
            // This example's own scene has a spot light; its host shading draws point and spot
            // lights only (crepuscular itself renders the sun: `LightKind::Directional`).
            LightKind::Directional { .. } => panic!("the embed example's host shading has no directional light"),
        };
        let u = FrameUniform {
            clip_from_world: (clip_from_view * view_from_world).to_cols_array_2d(),
            eye: self.scene.camera.position.extend(1.0).to_array(),
            light: light.position.extend(cos_cutoff).to_array(),
            axis: axis.extend(0.0).to_array(),
            intensity: light.intensity.extend(0.0).to_array(),
            ambient: [0.02, 0.022, 0.03, self.scene.render.exposure],
        };
        self.queue.write_buffer(&self.frame_uniform, 0, bytemuck::bytes_of(&u));
        let mut bytes = vec![0u8; OBJECT_STRIDE as usize * self.placed.len()];
        for (i, placed) in self.placed.iter().enumerate() {
            let pose = self.scene.world_from_object(i, index);
            self.volumetrics.set_object_transform(placed.id, pose)?;
            let o = ObjectUniform {
                world_from_object: pose.to_cols_array_2d(),
                albedo: self.scene.objects[i].albedo.extend(1.0).to_array(),
            };
            let at = i * OBJECT_STRIDE as usize;
            bytes[at..at + std::mem::size_of::<ObjectUniform>()].copy_from_slice(bytemuck::bytes_of(&o));
        }
        if !bytes.is_empty() {
            self.queue.write_buffer(&self.object_uniforms, 0, &bytes);
        }
        let hdr = self.hdr.create_view(&Default::default());
        let depth = self.depth.create_view(&Default::default());
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("embed scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &hdr,
                resolve_target: None,
                depth_slice: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color { r: 0.01, g: 0.012, b: 0.02, a: 1.0 }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.scene_pipeline);
        pass.set_bind_group(0, &self.frame_group, &[]);
        for (i, placed) in self.placed.iter().enumerate() {
            pass.set_bind_group(1, &self.object_group, &[(i as u64 * OBJECT_STRIDE) as u32]);
            pass.set_vertex_buffer(0, placed.mesh.vertices.slice(..));
            pass.set_index_buffer(placed.mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..placed.mesh.count, 0, 0..1);
        }
        Ok(())
    }

    /// Adds crepuscular's shafts to the frame drawn: [`Volumetrics::record`] with the host's
    /// view, depth buffer and HDR target.
    pub fn add_shafts(&mut self, encoder: &mut wgpu::CommandEncoder) -> crepuscular::Result<FrameTicket> {
        let (view_from_world, clip_from_view) = self.view();
        let depth = self.depth.create_view(&Default::default());
        let target = self.hdr.create_view(&Default::default());
        let view = HostView { view_from_world, clip_from_view, size: self.size, depth: &depth, target: &target };
        self.volumetrics.record(encoder, &view)
    }

    /// [`Self::draw`] then [`Self::add_shafts`].
    pub fn frame(&mut self, encoder: &mut wgpu::CommandEncoder, index: u32) -> crepuscular::Result<FrameTicket> {
        self.draw(encoder, index)?;
        self.add_shafts(encoder)
    }

    /// Tone-maps the HDR target into `target` (of `format`; an sRGB format encodes, a UNORM
    /// one is encoded by the shader).
    pub fn tone_map(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        format: wgpu::TextureFormat,
    ) {
        if !self.tone_pipelines.iter().any(|(f, _)| *f == format) {
            let layout = self.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("embed tone map"),
                bind_group_layouts: &[Some(&self.tone_layout)],
                immediate_size: 0,
            });
            let entry = if format.is_srgb() { "fs_tone_map" } else { "fs_tone_map_encode" };
            let pipeline = self.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("embed tone map"),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &self.module,
                    entry_point: Some("vs_fullscreen"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: Default::default(),
                depth_stencil: None,
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &self.module,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    targets: &[Some(format.into())],
                }),
                multiview_mask: None,
                cache: None,
            });
            self.tone_pipelines.push((format, pipeline));
        }
        let pipeline = &self.tone_pipelines.iter().find(|(f, _)| *f == format).expect("made above").1;
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("embed tone map"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                resolve_target: None,
                depth_slice: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
            })],
            ..Default::default()
        });
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, &self.tone_group, &[]);
        pass.draw(0..3, 0..1);
    }

    /// Resizes the host's targets and crepuscular's (which keeps what does not depend on size).
    pub fn resize(&mut self, size: [u32; 2]) -> crepuscular::Result<()> {
        self.size = size;
        (self.hdr, self.depth) = targets(&self.device, size, self.hdr_format);
        self.tone_group = tone_group(&self.device, &self.tone_layout, &self.frame_uniform, &self.hdr);
        self.volumetrics.resize(size)
    }

    /// The viewport size.
    pub fn size(&self) -> [u32; 2] {
        self.size
    }
}

fn targets(device: &wgpu::Device, [w, h]: [u32; 2], hdr_format: wgpu::TextureFormat) -> (wgpu::Texture, wgpu::Texture) {
    let texture = |label, format| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        })
    };
    (texture("embed hdr", hdr_format), texture("embed depth", DEPTH_FORMAT))
}

fn tone_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    frame: &wgpu::Buffer,
    hdr: &wgpu::Texture,
) -> wgpu::BindGroup {
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("embed tone map"),
        layout,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: frame.as_entire_binding() },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::TextureView(&hdr.create_view(&Default::default())),
            },
        ],
    })
}

/// An `Rgba8UnormSrgb` texture of `size` to tone-map into and read back.
pub fn ldr_texture(device: &wgpu::Device, [w, h]: [u32; 2]) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some("embed ldr"),
        size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8UnormSrgb,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    })
}

/// Copies `texture` (one mip, `bytes_per_texel` bytes a texel) into a new buffer through
/// `encoder`; returns it and its padded row length. Read it with [`read_copy`] once submitted.
pub fn copy_out(
    device: &wgpu::Device,
    encoder: &mut wgpu::CommandEncoder,
    texture: &wgpu::Texture,
    bytes_per_texel: u32,
) -> (wgpu::Buffer, u32) {
    let (w, h) = (texture.width(), texture.height());
    let padded =
        (w * bytes_per_texel).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("embed copy"),
        size: padded as u64 * h as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(padded), rows_per_image: Some(h) },
        },
        wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
    );
    (buffer, padded)
}

/// The texels of a [`copy_out`] buffer (`row` bytes of texels a row, `padded` a padded row),
/// waiting for the GPU: the example's read-back at the end of a frame, not crepuscular's.
pub fn read_copy(device: &wgpu::Device, buffer: &wgpu::Buffer, padded: u32, row: u32) -> Vec<u8> {
    buffer.slice(..).map_async(wgpu::MapMode::Read, |r| r.expect("mapping the copy"));
    device.poll(wgpu::PollType::wait_indefinitely()).expect("waiting for the GPU");
    let data = buffer.slice(..).get_mapped_range();
    let out = data.chunks_exact(padded as usize).flat_map(|r| r[..row as usize].to_vec()).collect();
    drop(data);
    buffer.unmap();
    out
}

/// The tone-mapped frame as RGBA8 (sRGB), read back.
pub fn read_ldr(host: &mut Host) -> Vec<[u8; 4]> {
    let ldr = ldr_texture(&host.device, host.size);
    let mut encoder = host.device.create_command_encoder(&Default::default());
    host.tone_map(&mut encoder, &ldr.create_view(&Default::default()), ldr.format());
    let (buffer, padded) = copy_out(&host.device, &mut encoder, &ldr, 4);
    host.queue.submit([encoder.finish()]);
    let bytes = read_copy(&host.device, &buffer, padded, host.size[0] * 4);
    bytes.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect()
}
