//! The GPU's airlight `F` lookup (`airlight.wgsl`, the table built by `physics::airlight`)
//! against the exact `F` (adaptive quadrature in f64), evaluated by the shader code itself.
//! A unit test of the crate (the passes are crate-private), on the GPU: like every GPU test it
//! fails, never skips, without an adapter.
//!
//! Follows Sun et al. 2005 (the `F` table of their analytic airlight).

use crate::gpu::context::ContextOptions;
use crate::gpu::GpuContext;
use crate::passes::scatter::f_table_texture;
use crate::passes::shader::AIRLIGHT_WGSL;
use crate::physics::airlight::f_exact;
use wgpu::util::DeviceExt;

const PROBE: &str = r#"
@group(1) @binding(0) var f_table: texture_2d<f32>;
@group(1) @binding(1) var<storage, read> points: array<vec2<f32>>;
@group(1) @binding(2) var<storage, read_write> values: array<f32>;

@compute @workgroup_size(64)
fn probe(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x < arrayLength(&points) {
        values[id.x] = table_f(points[id.x].x, points[id.x].y);
    }
}
"#;

#[test]
fn gpu_f_table_matches_exact_f() {
    let ctx = GpuContext::new(ContextOptions { validation: true })
        .unwrap_or_else(|e| panic!("GPU tests need an adapter and do not skip: {e}"));
    // The range the scenes use: u = σt·h ≤ 0.26 · 14 m ≈ 3.6 in the built-in scenes, the table
    // goes to 10; w over all of (0, π/2). Off-node points (irrational steps).
    let mut points = Vec::new();
    for i in 0..97 {
        for j in 1..120 {
            let u = 10.0 * (i as f32 * 0.010_309_278).powi(2) + 0.001 * i as f32;
            let w = std::f32::consts::FRAC_PI_2 * j as f32 / 120.0;
            points.push([u.min(10.0), w]);
        }
    }
    let source = format!("{}\n{AIRLIGHT_WGSL}\n{PROBE}", crate::passes::COMMON_WGSL);
    let device = &ctx.device;
    let values = ctx
        .scoped("airlight probe", || {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("airlight probe"),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            });
            let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("airlight probe"),
                layout: None,
                module: &module,
                entry_point: Some("probe"),
                compilation_options: Default::default(),
                cache: None,
            });
            let table = f_table_texture(device, &ctx.queue);
            let input = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("probe points"),
                contents: bytemuck::cast_slice(&points),
                usage: wgpu::BufferUsages::STORAGE,
            });
            let size = points.len() as u64 * 4;
            let output = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("probe values"),
                size,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            let readback = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("probe readback"),
                size,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            });
            let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("probe"),
                layout: &pipeline.get_bind_group_layout(1),
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(&table.create_view(&Default::default())),
                    },
                    wgpu::BindGroupEntry { binding: 1, resource: input.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 2, resource: output.as_entire_binding() },
                ],
            });
            let mut encoder = device.create_command_encoder(&Default::default());
            {
                let mut pass = encoder.begin_compute_pass(&Default::default());
                pass.set_pipeline(&pipeline);
                pass.set_bind_group(1, &bind, &[]);
                pass.dispatch_workgroups((points.len() as u32).div_ceil(64), 1, 1);
            }
            encoder.copy_buffer_to_buffer(&output, 0, &readback, 0, size);
            ctx.queue.submit([encoder.finish()]);
            readback.slice(..).map_async(wgpu::MapMode::Read, |r| r.unwrap());
            ctx.wait_idle().unwrap();
            let v: Vec<f32> = bytemuck::cast_slice(&readback.slice(..).get_mapped_range()).to_vec();
            v
        })
        .unwrap();
    let mut worst = (0.0f64, [0.0f32; 2]);
    for (p, v) in points.iter().zip(&values) {
        let exact = f_exact(p[0] as f64, p[1] as f64);
        let rel = (*v as f64 - exact).abs() / exact;
        if rel > worst.0 {
            worst = (rel, *p);
        }
    }
    eprintln!("GPU F table: worst relative error {:.2e} at u = {}, w = {}", worst.0, worst.1[0], worst.1[1]);
    // 1e-3: the issue's bound for the table (its bilinear error is 4.8e-4 on the CPU; the GPU
    // adds f32 rounding of the coordinates).
    assert!(worst.0 <= 1e-3, "worst relative error {} at {:?}", worst.0, worst.1);
}
