//! Bind-group layouts, bind groups and pipelines from their few shapes (after rend3's layout
//! builders): a layout is a list of binding kinds, a compute pipeline its bind-group layouts and
//! an entry point, a render pipeline its stages, layouts, depth state and colour targets; every
//! pipeline layout and module keeps the label of its pipeline.

/// What a binding of a bind-group layout is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slot {
    /// A sampled (`textureLoad`) unfilterable float texture.
    Texture,
    /// A write-only storage texture of this format.
    Storage(wgpu::TextureFormat),
    /// A sampled `u32` 2D-array texture.
    UintArray,
    /// A depth 2D-array texture.
    DepthArray,
    /// A uniform buffer.
    Uniform,
    /// A storage buffer.
    Buffer {
        /// Read-only (`var<storage, read>`).
        read_only: bool,
    },
}

impl Slot {
    /// The layout entry of this kind at `binding`.
    pub fn entry(self, binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
        let ty = match self {
            Slot::Texture => wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: false },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            Slot::Storage(format) => wgpu::BindingType::StorageTexture {
                access: wgpu::StorageTextureAccess::WriteOnly,
                format,
                view_dimension: wgpu::TextureViewDimension::D2,
            },
            Slot::UintArray | Slot::DepthArray => wgpu::BindingType::Texture {
                sample_type: if self == Slot::UintArray {
                    wgpu::TextureSampleType::Uint
                } else {
                    wgpu::TextureSampleType::Depth
                },
                view_dimension: wgpu::TextureViewDimension::D2Array,
                multisampled: false,
            },
            Slot::Uniform => wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            Slot::Buffer { read_only } => wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
        };
        wgpu::BindGroupLayoutEntry { binding, visibility, ty, count: None }
    }
}

/// A bind-group layout with bindings `0..slots.len()` of the given kinds, visible to `visibility`.
pub fn layout(
    device: &wgpu::Device,
    label: &str,
    visibility: wgpu::ShaderStages,
    slots: &[Slot],
) -> wgpu::BindGroupLayout {
    let entries: Vec<_> = slots.iter().enumerate().map(|(i, s)| s.entry(i as u32, visibility)).collect();
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries: &entries })
}

/// A bind group of texture views in binding order.
pub fn bind_views(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    views: &[&wgpu::TextureView],
) -> wgpu::BindGroup {
    let numbered: Vec<_> = views.iter().enumerate().map(|(i, v)| (i as u32, *v)).collect();
    bind_views_at(device, label, layout, &numbered)
}

/// A bind group of texture views at the given binding numbers.
pub fn bind_views_at(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    views: &[(u32, &wgpu::TextureView)],
) -> wgpu::BindGroup {
    let entries: Vec<_> = views
        .iter()
        .map(|&(binding, view)| wgpu::BindGroupEntry { binding, resource: wgpu::BindingResource::TextureView(view) })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(label), layout, entries: &entries })
}

/// A pipeline layout of `groups` (group 0 first).
fn pipeline_layout(device: &wgpu::Device, label: &str, groups: &[&wgpu::BindGroupLayout]) -> wgpu::PipelineLayout {
    let groups: Vec<Option<&wgpu::BindGroupLayout>> = groups.iter().map(|g| Some(*g)).collect();
    device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &groups,
        immediate_size: 0,
    })
}

/// A compute pipeline of `module`'s `entry` with the bind-group layouts `groups` (group 0
/// first), or with the layout derived from the shader (`None`).
pub fn compute(
    device: &wgpu::Device,
    label: &str,
    module: &wgpu::ShaderModule,
    groups: Option<&[&wgpu::BindGroupLayout]>,
    entry: &str,
) -> wgpu::ComputePipeline {
    compute_with(device, label, module, groups, entry, &[])
}

/// [`compute`] with the values of pipeline-overridable constants (WGSL `override`).
pub fn compute_with(
    device: &wgpu::Device,
    label: &str,
    module: &wgpu::ShaderModule,
    groups: Option<&[&wgpu::BindGroupLayout]>,
    entry: &str,
    constants: &[(&str, f64)],
) -> wgpu::ComputePipeline {
    let layout = groups.map(|g| pipeline_layout(device, label, g));
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: layout.as_ref(),
        module,
        entry_point: Some(entry),
        compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
        cache: None,
    })
}

/// What makes one render pipeline: triangle lists, no culling, one sample.
pub struct RenderSpec<'a> {
    /// Label of the pipeline and its layout.
    pub label: &'a str,
    /// The module of both stages.
    pub module: &'a wgpu::ShaderModule,
    /// Bind-group layouts, group 0 first.
    pub groups: &'a [&'a wgpu::BindGroupLayout],
    /// Vertex entry point.
    pub vertex: &'a str,
    /// Vertex buffers.
    pub buffers: &'a [wgpu::VertexBufferLayout<'a>],
    /// Depth (and stencil) state, if there is a depth-stencil attachment.
    pub depth_stencil: Option<wgpu::DepthStencilState>,
    /// Fragment entry point and colour targets (`None`: no fragment stage).
    pub fragment: Option<(&'a str, &'a [Option<wgpu::ColorTargetState>])>,
}

/// The render pipeline `spec` describes.
pub fn render(device: &wgpu::Device, spec: &RenderSpec<'_>) -> wgpu::RenderPipeline {
    let layout = pipeline_layout(device, spec.label, spec.groups);
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(spec.label),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: spec.module,
            entry_point: Some(spec.vertex),
            compilation_options: Default::default(),
            buffers: spec.buffers,
        },
        primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
        depth_stencil: spec.depth_stencil.clone(),
        multisample: Default::default(),
        fragment: spec.fragment.map(|(entry, targets)| wgpu::FragmentState {
            module: spec.module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            targets,
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// A depth test with `compare`, writing depth or not, no stencil, no bias.
pub fn depth_test(format: wgpu::TextureFormat, write: bool, compare: wgpu::CompareFunction) -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format,
        depth_write_enabled: Some(write),
        depth_compare: Some(compare),
        stencil: Default::default(),
        bias: Default::default(),
    }
}

/// An unblended colour target writing the channels `write_mask`.
pub fn color_target(format: wgpu::TextureFormat, write_mask: wgpu::ColorWrites) -> Option<wgpu::ColorTargetState> {
    Some(wgpu::ColorTargetState { format, blend: None, write_mask })
}

/// For tests: panics unless every variable of group `group` in the WGSL `source` is one of
/// `bindings` (`(number, name)`) at that number, so bindings declared once in Rust agree with
/// the shader's.
#[cfg(test)]
pub fn assert_bindings(source: &str, group: u32, bindings: &[(u32, &str)]) {
    let module = naga::front::wgsl::parse_str(source).unwrap_or_else(|e| panic!("{}", e.emit_to_string(source)));
    for (_, var) in module.global_variables.iter() {
        let (Some(name), Some(b)) = (&var.name, &var.binding) else { continue };
        if b.group == group {
            assert!(
                bindings.contains(&(b.binding, name.as_str())),
                "group {group}: {name} at {} is undeclared",
                b.binding
            );
        }
    }
}
