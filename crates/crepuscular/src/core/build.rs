//! Building the core's passes for a method, a size and an object store (`Core::build`), keeping
//! what an earlier core hands over ([`super::Kept`]), and the size check against the device.

use super::*;

impl Core {
    pub(super) fn build(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        options: RenderOptions,
        kept: Kept,
    ) -> Result<Self> {
        let size = options.size;
        let s = options.scatter_scale.divisor();
        let scatter_size = [size[0].div_ceil(s), size[1].div_ceil(s)];
        let mut geometry = match kept.geometry {
            Some(g) => g,
            None => {
                // A new core: the scene's object `i` in slot `i`, at its first frame's pose.
                let mut geometry = SceneGeometry::new(device);
                for (i, o) in scene.objects.iter().enumerate() {
                    let desc = ObjectDesc {
                        mesh: o.mesh.clone(),
                        albedo: o.albedo,
                        casts_shadows: o.casts_shadows,
                        animated: o.motion.is_some(),
                    };
                    geometry.insert(device, i, desc, scene.world_from_object(i, 0))?;
                }
                geometry
            }
        };
        let faces = match scene.light.kind {
            LightKind::Spot { .. } | LightKind::Directional { .. } => 1,
            LightKind::Point => 6,
        };
        // The targets the temporal mask compares with last frame's keep that frame's too.
        let history = options.method == Method::Adaptive;
        let (shadow_map, frame, silhouettes) = kept.light.unwrap_or_else(|| {
            let shadow_map = ShadowMapPass::new(device, &geometry, faces, scene.light.shadow_map_size, history);
            let frame = FrameResources::new(device, &shadow_map.array_view);
            (shadow_map, frame, None)
        });
        let targets = SurfaceTargets::new(device, size, history);
        let tiles_layout = compute::tiles_layout(device);
        let method = options.scattering_method();
        let filter = options.shadow_filter();
        if method == Method::Hybrid {
            // Only the shadow volumes read the caster arrays: placed (edges built) from now on.
            geometry.use_caster_arrays(device)?;
        }
        let volumes = (method == Method::Hybrid)
            .then(|| Box::new(ShadowVolumePass::new(device, &frame, &geometry, silhouettes, size, history)));
        // With history (adaptive over analytic) the hierarchy is a pair, as the shadow map is.
        let depth_bounds = (method == Method::Analytic).then(|| DepthBounds::new(device, &shadow_map.texture));
        let f_table = match (volumes.is_some() || depth_bounds.is_some(), kept.f_table) {
            (false, kept) => kept,
            (true, Some(t)) => Some(t),
            (true, None) => Some(f_table_texture(device, queue)),
        };
        let scatter = match (&volumes, &depth_bounds) {
            (_, Some(bounds)) => {
                let f_table = f_table.as_ref().expect("made for the analytic method");
                let inputs = ScatterInputs::Analytic(AnalyticInputs {
                    surface: &targets.view,
                    f_table: &f_table.create_view(&Default::default()),
                    depth_bounds: bounds.view(),
                });
                ScatterPass::new(device, &frame, &inputs, &tiles_layout, scatter_size, false, filter)
            }
            // The froxel method writes the naive pass's target (its own passes do the work).
            (None, None) if options.method != Method::Raymarch => {
                let inputs = ScatterInputs::Naive { surface: &targets.view };
                ScatterPass::new(device, &frame, &inputs, &tiles_layout, scatter_size, false, filter)
            }
            (None, None) => {
                let inputs = ScatterInputs::Raymarch { surface: &targets.view };
                ScatterPass::new(device, &frame, &inputs, &tiles_layout, scatter_size, false, filter)
            }
            (Some(volumes), None) => {
                let f_table = f_table.as_ref().expect("made with the volumes");
                let inputs = ScatterInputs::Hybrid(HybridInputs {
                    surface: &targets.view,
                    front: volumes.front_view(),
                    back: volumes.back_view(),
                    f_table: &f_table.create_view(&Default::default()),
                });
                let stencilled = history && options.masked_pass == MaskedPass::Stencil;
                ScatterPass::new(device, &frame, &inputs, &tiles_layout, scatter_size, stencilled, filter)
            }
        };
        let temporal = history.then(|| {
            // The thesis mask exists over hybrid only (validate refuses it over analytic).
            let thesis = volumes
                .as_ref()
                .filter(|_| options.mask == MaskKind::Thesis)
                .map(|volumes| ThesisMaskPass::new(device, &frame, &geometry, volumes, size));
            let inputs = MaskInputs {
                surface: &targets.texture,
                distances: volumes.as_ref().map(|v| (&v.front, &v.back)),
                hierarchy: depth_bounds.as_ref().map(|b| b.pyramid()),
                shadow_map: &shadow_map.texture,
                thesis: thesis.as_ref().map(|t| t.view()),
            };
            let mask = TemporalMask::new(device, &frame, &tiles_layout, &inputs, scatter_size, filter);
            let stencil = (options.masked_pass == MaskedPass::Stencil)
                .then(|| StencilPass::new(device, &frame, mask.tile_flags(), scatter_size));
            Temporal {
                mask,
                stencil,
                thesis,
                history: None,
                frames_since_full: 0,
                schedule: Schedule::new(&masked_arms(&options), options.fallback_coverage),
                warmed: false,
            }
        });
        let froxel = (options.method == Method::Froxel).then(|| Froxel {
            pass: FroxelPass::new(device, &frame, &targets.view, &scatter.view, size, scatter_size, options.froxel),
            history: None,
        });
        let upsample = (s > 1).then(|| UpsamplePass::new(device, &frame, &targets.view, &scatter.view, size));
        let timer = kept.timer.unwrap_or_else(|| PassTimer::new(device, queue));
        let readbacks = Readbacks::new(device, &timer, temporal.as_ref().map(|t| t.mask.readback_size()));
        Ok(Self {
            options,
            constants: None,
            poses: Default::default(),
            despawned: false,
            scatter_size,
            geometry,
            shadow_map,
            frame,
            targets,
            volumes,
            depth_bounds,
            scatter,
            temporal,
            froxel,
            upsample,
            timer,
            readbacks,
            frames: kept.frames,
            host_depth: None,
            host_composite: None,
            reach: None,
            f_table,
        })
    }

    /// Checks that a `size` image fits `ctx`'s device, before anything is created: each side
    /// within `max_texture_dimension_2d`, and the largest target (RGBA32F) with its read-back
    /// buffer (rows padded to 256 bytes) within `max_buffer_size`. Past those, creating the
    /// targets or mapping the read-back fails later with a less telling GPU error.
    pub fn check_size(ctx: &GpuContext, size: [u32; 2]) -> Result<()> {
        let limits = ctx.device.limits();
        let [w, h] = size;
        let too_big = |why: String| {
            Err(Error::ImageTooBig(format!(
                "a {w}x{h} image is too big for this adapter ({}): {why}",
                ctx.adapter.name
            )))
        };
        let max_side = limits.max_texture_dimension_2d;
        if w.max(h) > max_side {
            return too_big(format!("a texture side may be at most {max_side} pixels (max_texture_dimension_2d)"));
        }
        let bytes = |[w, h]: [u32; 2]| {
            (w as u64 * 16).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as u64)
                * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as u64
                * h as u64
        };
        if bytes(size) > limits.max_buffer_size {
            // The largest square that fits, for the message.
            let (mut lo, mut hi) = (0u32, max_side);
            while lo < hi {
                let mid = lo + (hi - lo).div_ceil(2);
                if bytes([mid, mid]) <= limits.max_buffer_size {
                    lo = mid
                } else {
                    hi = mid - 1
                }
            }
            return too_big(format!(
                "reading back one RGBA32F target takes {} bytes, over max_buffer_size {} (the largest square image is {lo}x{lo})",
                bytes(size),
                limits.max_buffer_size
            ));
        }
        Ok(())
    }
}
