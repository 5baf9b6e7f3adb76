//! The masked scattering as the thesis does it: a stencil-tested full-screen fragment pass
//! (thesis §5.1–5.2), beside the compute pass over a compacted tile list. The stencil is written
//! from the same per-tile flags the mask set, so both forms recompute the same pixels and give the
//! same bits; which one is the default is decided by measurement (docs/BENCHMARKS.md).

use super::frame::FrameResources;
use super::scatter::{HybridInputs, FORMAT};
use crate::gpu::profiling::PassTimer;

const STENCIL: wgpu::TextureFormat = wgpu::TextureFormat::Stencil8;

/// The stencil write and the stencil-tested scattering pass.
pub struct MaskedFragmentPass {
    stencil_view: wgpu::TextureView,
    write: wgpu::RenderPipeline,
    write_group: wgpu::BindGroup,
    scatter: wgpu::RenderPipeline,
    scatter_group: wgpu::BindGroup,
}

impl MaskedFragmentPass {
    /// Creates the passes at scattering size `size`, reading the mask's `tile_flags`.
    pub fn new(
        device: &wgpu::Device,
        frame: &FrameResources,
        inputs: HybridInputs<'_>,
        tile_flags: &wgpu::Buffer,
        size: [u32; 2],
    ) -> Self {
        let stencil = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("temporal::stencil"),
            size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: STENCIL,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        let flags_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("stencil mask layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Storage { read_only: true },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let write_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("stencil mask"),
            layout: &flags_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: tile_flags.as_entire_binding() }],
        });
        let texture_entry = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: false },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let inputs_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("masked scatter layout"),
            entries: &[texture_entry(0), texture_entry(1), texture_entry(2), texture_entry(3)],
        });
        let scatter_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("masked scatter"),
            layout: &inputs_layout,
            entries: &[inputs.surface, inputs.front, inputs.back, inputs.f_table]
                .iter()
                .enumerate()
                .map(|(i, v)| wgpu::BindGroupEntry {
                    binding: i as u32,
                    resource: wgpu::BindingResource::TextureView(v),
                })
                .collect::<Vec<_>>(),
        });
        let stencil_state = |compare, pass_op| wgpu::DepthStencilState {
            format: STENCIL,
            depth_write_enabled: Some(false),
            depth_compare: Some(wgpu::CompareFunction::Always),
            stencil: wgpu::StencilState {
                front: wgpu::StencilFaceState {
                    compare,
                    fail_op: wgpu::StencilOperation::Keep,
                    depth_fail_op: wgpu::StencilOperation::Keep,
                    pass_op,
                },
                back: wgpu::StencilFaceState {
                    compare,
                    fail_op: wgpu::StencilOperation::Keep,
                    depth_fail_op: wgpu::StencilOperation::Keep,
                    pass_op,
                },
                read_mask: 0xff,
                write_mask: 0xff,
            },
            bias: Default::default(),
        };
        let pipeline = |label: &str,
                        module: &wgpu::ShaderModule,
                        vs: &str,
                        groups: &[Option<&wgpu::BindGroupLayout>],
                        color: bool,
                        ds| {
            let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: groups,
                immediate_size: 0,
            });
            let targets =
                [Some(wgpu::ColorTargetState { format: FORMAT, blend: None, write_mask: wgpu::ColorWrites::ALL })];
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: Default::default(),
                depth_stencil: Some(ds),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: if color { &targets } else { &[] },
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let write_module = super::shader_module(
            device,
            "stencil mask",
            &super::shader_source(include_str!("../shaders/stencil_mask.wgsl")),
        );
        let write = pipeline(
            "stencil mask",
            &write_module,
            "vs_main",
            &[Some(&frame.layout), Some(&flags_layout)],
            false,
            stencil_state(wgpu::CompareFunction::Always, wgpu::StencilOperation::Replace),
        );
        let scatter_module =
            super::shader_module(device, "masked scatter", &super::scatter::source(&["HYBRID", "FRAGMENT"]));
        let scatter = pipeline(
            "masked scatter",
            &scatter_module,
            "vs_fullscreen",
            &[Some(&frame.layout), Some(&inputs_layout)],
            true,
            stencil_state(wgpu::CompareFunction::Equal, wgpu::StencilOperation::Keep),
        );
        Self { stencil_view: stencil.create_view(&Default::default()), write, write_group, scatter, scatter_group }
    }

    /// Records the stencil write (`all`: every pixel) and the stencil-tested scattering into
    /// `lsctr`, which keeps its values where the stencil is 0.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        lsctr: &wgpu::TextureView,
        all: bool,
        timer: &mut PassTimer,
    ) {
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("stencil mask pass"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.stencil_view,
                    depth_ops: None,
                    stencil_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(u32::from(all)),
                        store: wgpu::StoreOp::Store,
                    }),
                }),
                timestamp_writes: timer.render("stencil"),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            if !all {
                pass.set_pipeline(&self.write);
                pass.set_stencil_reference(1);
                pass.set_bind_group(0, &frame.bind_group, &[]);
                pass.set_bind_group(1, &self.write_group, &[]);
                pass.draw(0..3, 0..1);
            }
        }
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("masked scatter pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: lsctr,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.stencil_view,
                depth_ops: None,
                stencil_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store }),
            }),
            timestamp_writes: timer.render("scatter"),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.scatter);
        pass.set_stencil_reference(1);
        pass.set_bind_group(0, &frame.bind_group, &[]);
        pass.set_bind_group(1, &self.scatter_group, &[]);
        pass.draw(0..3, 0..1);
    }
}
