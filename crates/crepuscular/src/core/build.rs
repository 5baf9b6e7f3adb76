//! Building the core's passes for a method, a size and an object store (`Core::build`), keeping
//! what an earlier core hands over ([`super::Kept`]), and the size check against the device.

use super::*;

impl Core {
    pub(super) fn build(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        lights: &[Option<Light>],
        options: RenderOptions,
        mut kept: Kept,
    ) -> Result<Self> {
        let size = options.size;
        let s = options.scatter_scale.divisor();
        let scatter_size = [size[0].div_ceil(s), size[1].div_ceil(s)];
        let mut geometry = match kept.geometry.take() {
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
        // The targets the temporal mask compares with last frame's keep that frame's too.
        let history = options.method == Method::Adaptive;
        let camera = FrameResources::camera(device, history);
        let targets = SurfaceTargets::new(device, size, history);
        let method = options.scattering_method();
        if method == Method::Hybrid {
            // Only the shadow volumes read the caster arrays: placed (edges built) from now on.
            geometry.use_caster_arrays(device)?;
        }
        let f_table = match (matches!(method, Method::Hybrid | Method::Analytic), kept.f_table.take()) {
            (false, kept) => kept,
            (true, Some(t)) => Some(t),
            (true, None) => Some(f_table_texture(device, queue)),
        };
        let schedule = history.then(|| Schedule::new(&masked_arms(&options), options.fallback_coverage));
        let sum = LightSum::new(device, &camera, scatter_size);
        let timer = kept.timer.take().unwrap_or_else(|| PassTimer::new(device, queue));
        let readbacks = Readbacks::new(device, &timer);
        let mut core = Self {
            options,
            camera,
            view: None,
            lights: Vec::new(),
            lights_built: 0,
            poses: Default::default(),
            despawned: false,
            scatter_size,
            geometry,
            targets,
            sum,
            schedule,
            upsample: None,
            upsampled: None,
            timer,
            readbacks,
            frames: kept.frames,
            host_depth: None,
            host_composite: None,
            f_table,
            moved: None,
        };
        core.sync_lights(device, lights, &mut kept.lights);
        let low = core.upsample_input().0;
        core.upsample = (s > 1).then(|| UpsamplePass::new(device, &core.camera, &core.targets.view, low, size));
        core.upsampled = Some(core.upsample_input().1);
        Ok(core)
    }

    /// Makes the light slots those of `lights`: a slot's passes are kept when they fit its light
    /// ([`LightPasses::fits`]), built anew otherwise (from `kept`'s shadow map and frame for
    /// that slot when they fit), dropped for an empty slot. Nothing else is rebuilt.
    pub(super) fn sync_lights(
        &mut self,
        device: &wgpu::Device,
        lights: &[Option<Light>],
        kept: &mut [Option<KeptLight>],
    ) {
        self.lights.resize_with(lights.len().max(self.lights.len()), || None);
        self.lights.truncate(lights.len());
        let history = self.options.method == Method::Adaptive;
        for (i, light) in lights.iter().enumerate() {
            let Some(light) = light else {
                self.lights[i] = None;
                continue;
            };
            if self.lights[i].as_ref().is_some_and(|l| l.fits(light)) {
                continue;
            }
            let reuse = |k: &KeptLight| lights::map_fits(&k.0, light, Some(history));
            let old =
                self.lights[i].take().map(LightPasses::into_kept).or_else(|| kept.get_mut(i).and_then(Option::take));
            let shared = Shared {
                device,
                options: &self.options,
                geometry: &self.geometry,
                targets: &self.targets,
                camera: &self.camera,
                f_table: self.f_table.as_ref(),
                scatter_size: self.scatter_size,
            };
            self.lights_built += 1;
            self.lights[i] = Some(LightPasses::new(&shared, light, self.lights_built, old.filter(reuse)));
        }
    }

    /// What the upsample reads: the one volumetric light's target, or the sum of the others
    /// (and that light's passes' id, `None` for the sum).
    pub(super) fn upsample_input(&self) -> (&wgpu::TextureView, Option<u64>) {
        let mut volumetric = self.lights.iter().flatten().filter(|l| l.scattering.is_some());
        match (volumetric.next(), volumetric.next()) {
            (Some(l), None) => (&l.scattering.as_ref().expect("volumetric").scatter.view, Some(l.id)),
            _ => (&self.sum.view, None),
        }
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
