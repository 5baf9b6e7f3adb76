//! A frame of the core: `Core::record` uploads what the frame reads (`prepare`), decides it
//! (`plan`: the adaptive method's arm, after the thesis, temporally adaptive sampling, and per
//! light whether its history holds), records its passes in frame order (`record_passes`) and
//! books each light's history; `collect` turns the statistics read back late into
//! [`FrameStats`] and teaches the schedule.

use super::*;

impl Core {
    /// Records a frame of `scene` lit by `lights` (light slot `i` is `lights[i]`; `None`: an
    /// empty slot) into the caller's `encoder`: its objects at `poses`, `ds` from `ds`, `L` into
    /// `output`. Uploads what the frame reads (through `queue`), plans it, records its passes and
    /// the copies of its statistics. It neither submits nor waits: the caller submits `encoder`
    /// when it likes, then calls [`Self::collect`], which hands back the statistics of earlier
    /// frames as they arrive. The history (what the adaptive method reuses) is booked here, per
    /// light, so frames may be recorded back to back.
    ///
    /// Any object may move between frames (by its motion, its `transform` or its given pose):
    /// the adaptive method keeps its history, and the exact mask stays bit-exact. Lights may
    /// change, come and go: a light whose passes fit the new one (same faces, map size and
    /// scattering) keeps them (and, unchanged, its history); any other is built anew, alone.
    /// The objects themselves (their number, meshes, shadow casting) are those `self` was built
    /// with.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        lights: &[Option<Light>],
        poses: Poses,
        ds: DsSource<'_>,
        output: Output<'_>,
    ) -> Result<FrameTicket> {
        if let Poses::At(_) = poses {
            if scene.objects.len() != self.geometry.slot_count() {
                return Err(Error::InvalidOption(format!(
                    "the renderer was built for {} objects, the scene has {}",
                    self.geometry.slot_count(),
                    scene.objects.len()
                )));
            }
        }
        let host_view = match ds {
            DsSource::Host { clip_from_view, view_from_world: Some(v), .. } => Some((v, clip_from_view)),
            _ => None,
        };
        self.prepare(device, queue, scene, lights, poses, host_view, matches!(ds, DsSource::Harness(_)))?;
        let plan = self.plan();
        let slot = self.readbacks.free();
        if matches!(ds, DsSource::Host { .. }) && self.host_depth.is_none() {
            self.host_depth = Some(HostDepthPass::new(device, &self.camera));
        }
        // Per volumetric light, in slot order: how it is computed (a masked one's tile list read
        // back).
        let runs: Vec<LightRun> = plan.lights.iter().flatten().map(LightPlan::run).collect();
        let segment = self.tile_segment();
        let tile_bytes = runs.iter().filter(|r| **r == LightRun::Masked).count() as u64 * segment;
        if let (Some(k), 1..) = (slot, tile_bytes) {
            self.readbacks.ensure_tiles(device, k, tile_bytes);
        }
        let labels = self.record_passes(device, queue, encoder, scene, &plan, slot, ds, output);
        let any_masked = runs.iter().any(|r| *r != LightRun::Full);
        let index = match poses {
            Poses::At(index) => index,
            Poses::Current => 0,
        };
        let arm = if any_masked { plan.arm } else { Arm::Full };
        let ticket = FrameTicket { frame: self.frames, index, arm, full: !any_masked, stats: slot.is_some() };
        self.frames += 1;
        if let Some(k) = slot {
            let frame = RecordedFrame { ticket, runs };
            self.readbacks.recorded(k, Recorded { frame, labels, tiles: tile_bytes }, encoder);
        }
        for (l, p) in self.lights.iter_mut().zip(&plan.lights) {
            let (Some(l), Some(LightPlan { arm, history: Some((key, keep)), .. })) = (l, p) else { continue };
            let Some(t) = l.scattering.as_mut().and_then(|s| s.temporal.as_mut()) else { continue };
            t.history = keep.then(|| key.clone());
            t.frames_since_full = if *arm == Arm::Full { 0 } else { t.frames_since_full + 1 };
        }
        if let Output::Host { target, format } = output {
            self.composite_into(device, encoder, target, format);
        }
        Ok(ticket)
    }

    /// Whether light `l`'s scattering of the frame prepared is last frame's, bit for bit, with
    /// nothing recomputed: adaptive over analytic (its inputs are its shadow map, with the
    /// hierarchy built from it, and `ds`), `ds` from our own surface pass, no object removed, a
    /// point or spot light, and every object that moved (at its previous and its current pose)
    /// outside every face of the light's shadow map (so the map, and its hierarchy, hold the same
    /// bits) and projecting outside the light's cull rectangle (so `ds` is unchanged wherever the
    /// light scatters). Its history key held (checked by the caller), nothing else it reads can
    /// have changed. Hybrid's shadow volumes reach past the light's frustum: it never skips.
    fn quiet(&self, l: &LightPasses) -> bool {
        let (Some(moved), Some(c), Some(view)) = (&self.moved, &l.constants, &self.view) else { return false };
        if self.options.scattering_method() != Method::Analytic || matches!(l.light.kind, LightKind::Directional { .. })
        {
            return false;
        }
        let (size, scale) = (self.options.size, self.options.scatter_scale.divisor());
        moved.iter().all(|&(lo, hi)| {
            lights::outside_faces(lo, hi, &c.faces)
                && lights::project_box(lo, hi, view, size, scale).is_some_and(|r| !lights::overlaps(r, l.cull))
        })
    }

    /// Bytes of one light's tile-list read-back (0 without a temporal mask).
    fn tile_segment(&self) -> u64 {
        self.scatterings().find_map(|s| s.temporal.as_ref()).map_or(0, |t| t.mask.readback_size())
    }

    /// The statistics of the frames recorded so far that have arrived, oldest first, without
    /// waiting: starts the read-back of the frames recorded since the last call (call it after
    /// submitting them), polls the device without blocking, and takes what is ready (usually a
    /// frame or more late). The schedule learns from them: a frame's cost is the GPU time of
    /// its [`ARM_PASSES`] or, without timestamp queries, the fraction of the scattering grid
    /// dispatched.
    pub fn collect(&mut self, device: &wgpu::Device) -> Result<Vec<FrameStats>> {
        device.poll(wgpu::PollType::Poll).map_err(|e| Error::Device(format!("polling the GPU: {e}")))?;
        self.take_stats(None)
    }

    /// [`Self::collect`] after waiting for the GPU to finish everything submitted: every
    /// submitted frame's statistics. For the end of a run or a test, not for the per-frame path.
    pub fn collect_all(&mut self, device: &wgpu::Device) -> Result<Vec<FrameStats>> {
        self.collect_with(device, None)
    }

    /// [`Self::collect_all`], frame `wall.0`'s cost for the schedule being the wall time `wall.1`.
    pub fn collect_with(&mut self, device: &wgpu::Device, wall: Option<(u64, f64)>) -> Result<Vec<FrameStats>> {
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Device(format!("waiting for the GPU: {e}")))?;
        self.take_stats(wall)
    }

    /// Turns the arrived read-backs into statistics, oldest first, and gives the schedule its
    /// measurements (frame `wall.0`'s cost is the wall time `wall.1` when given). A frame's
    /// coverage is the mean over its volumetric lights (a light recomputed in full covers
    /// everything), its tiles the union of theirs.
    pub(super) fn take_stats(&mut self, wall: Option<(u64, f64)>) -> Result<Vec<FrameStats>> {
        let mut arrived = self.readbacks.take_ready()?;
        arrived.sort_by_key(|a| a.frame.ticket.frame);
        let words = (self.tile_segment() / 4) as usize;
        let mut out = Vec::with_capacity(arrived.len());
        for a in arrived {
            let ticket = a.frame.ticket;
            let passes_ms = if a.ticks.is_empty() { Vec::new() } else { self.timer.times(&a.labels, &a.ticks) };
            let all = a.tiles.unwrap_or_default();
            let mut segments = all.chunks_exact(words.max(1)).map(parse_tiles);
            let per_light: Vec<(f64, f64, Vec<MaskTile>)> = a
                .frame
                .runs
                .iter()
                .map(|run| match (run, (*run == LightRun::Masked).then(|| segments.next()).flatten()) {
                    (_, Some(t)) => (coverage(&t, self.scatter_size), tile_coverage(&t, self.scatter_size), t),
                    (LightRun::Skipped, None) => (0.0, 0.0, Vec::new()),
                    _ => (1.0, 1.0, Vec::new()),
                })
                .collect();
            let skipped_lights = a.frame.runs.iter().filter(|r| **r == LightRun::Skipped).count();
            let (covered, tiles_covered, tiles) = if ticket.full || per_light.is_empty() {
                (1.0, 1.0, Vec::new())
            } else {
                let n = per_light.len() as f64;
                let mean = |f: fn(&(f64, f64, Vec<MaskTile>)) -> f64| per_light.iter().map(f).sum::<f64>() / n;
                (mean(|l| l.0), mean(|l| l.1), union(per_light.iter().map(|l| &l.2)))
            };
            if let Some(schedule) = &mut self.schedule {
                let timed = |names: &[&str]| -> f64 {
                    passes_ms.iter().filter(|(l, _)| names.contains(l)).map(|(_, ms)| ms).sum()
                };
                let fixed: f64 = passes_ms.iter().filter(|(l, _)| !ARM_PASSES.contains(l)).map(|(_, ms)| ms).sum();
                // The part of the frame that depends on the arm (see the schedule's "Cost"):
                // never less than the arm's own timed passes.
                let cost = match wall {
                    Some((frame, ms)) if frame == ticket.frame => (ms - fixed).max(timed(&ARM_PASSES)),
                    _ if !passes_ms.is_empty() => timed(&ARM_PASSES),
                    _ => tiles_covered,
                };
                let mask_ms = (!passes_ms.is_empty()).then(|| timed(&MASK_PASSES));
                // The arm's coverage: over the lights that took it (a light recomputed in full
                // whatever the arm, being new or changed, says nothing of the arm).
                let on_arm: Vec<f64> = a
                    .frame
                    .runs
                    .iter()
                    .zip(&per_light)
                    .filter(|(r, _)| **r != LightRun::Full)
                    .map(|(_, l)| l.0)
                    .collect();
                let arm_coverage =
                    if on_arm.is_empty() { covered } else { on_arm.iter().sum::<f64>() / on_arm.len() as f64 };
                schedule.record(ticket.arm, cost, mask_ms, arm_coverage);
            }
            let light_coverage = per_light.iter().map(|l| if ticket.full { 1.0 } else { l.0 }).collect();
            out.push(FrameStats {
                ticket,
                passes_ms,
                coverage: covered,
                tile_coverage: tiles_covered,
                light_coverage,
                skipped_lights,
                tiles,
            });
        }
        Ok(out)
    }

    /// Decides the frame: the schedule's arm (adaptive), and per volumetric light a full
    /// recompute when its history does not belong to this frame's state or its reused frame
    /// number is reached, otherwise that arm.
    pub(super) fn plan(&self) -> FramePlan {
        let arm = self.schedule.as_ref().map_or(Arm::Full, Schedule::next);
        let lights = self
            .lights
            .iter()
            .map(|l| {
                let l = l.as_ref()?;
                let s = l.scattering.as_ref()?;
                let Some(t) = &s.temporal else {
                    return Some(LightPlan { arm: Arm::Full, skip: false, history: None });
                };
                let schedule = self.schedule.as_ref().expect("made with the temporal state");
                let key = l.history_key();
                let valid = t.history.as_ref() == Some(&key);
                let reuse_reached = self.options.reuse.frames().is_some_and(|n| t.frames_since_full + 1 >= n);
                let arm = if !valid || reuse_reached { Arm::Full } else { arm };
                let skip = arm != Arm::Full && self.quiet(l);
                Some(LightPlan { arm, skip, history: Some((key, schedule.needs_history(arm))) })
            })
            .collect();
        FramePlan { arm, lights }
    }

    /// Uploads what the frame reads: the camera's frame uniform, each light's frame uniform and
    /// shadow-map faces when its constant part changed or its far plane must grow (see
    /// [`LightPasses::prepare`]), the objects' poses at `index` (and the previous frame's, for
    /// the thesis mask, with the objects whose pose changed); makes the light slots those of
    /// `lights` ([`Self::sync_lights`]); swaps the history pairs; notes where the moved objects
    /// were and are (for [`Self::quiet`]). `host_view`: the host's `(view_from_world,
    /// clip_from_view)` (`None`: the scene camera); `harness`: whether `ds` comes from our own
    /// surface pass.
    ///
    /// Each light's far plane encloses every object: the animated ones over the whole timeline
    /// (a walk redone only when a motion, the timeline or the light changes) and the static ones
    /// at their current poses (eight corners each, every frame: a host may move any of them).
    /// It stays while the rest of the light's constants stay and the objects need between half
    /// of it and all of it, so that objects moving inside it keep the history; past either bound
    /// it is made anew (a full recompute of that light).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        lights: &[Option<Light>],
        poses: Poses,
        host_view: Option<(glam::Mat4, glam::Mat4)>,
        harness: bool,
    ) -> Result<()> {
        // A scene edited since the renderer was built (a host's set_medium) may have lost the
        // fog box its directional light needs: an error, never a panic.
        Self::supports_lights(scene, lights.iter().flatten(), self.options.scattering_method())?;
        let settings = render_settings(&self.options, scene);
        let (size, scale) = (self.options.size, self.options.scatter_scale.divisor());
        let (view_key, view) = match host_view {
            None => (ViewKey::Camera(scene.camera.clone()), View::of_camera(&scene.camera, size)),
            Some((v, p)) => (ViewKey::host(v, p), View::from_host(v, p)?),
        };
        if let Poses::At(index) = poses {
            for (i, o) in scene.objects.iter().enumerate() {
                self.geometry.set_pose(i, scene.world_from_object(i, index));
                self.geometry.set_albedo(i, o.albedo);
            }
        }
        self.sync_lights(device, lights, &mut []);
        let (low, id) = self.upsample_input();
        let low = (self.upsampled != Some(id)).then(|| low.clone());
        if let (Some(upsample), Some(low)) = (&mut self.upsample, low) {
            // The host's composite reads the upsampled target, which stays.
            upsample.rebind(device, &self.targets.view, &low);
            self.upsampled = Some(id);
        }
        // The camera's uniform: the passes every light shares read only its view, medium and
        // settings (the light terms are the first light's, or none).
        let none = Light {
            kind: LightKind::Point,
            position: glam::Vec3::ZERO,
            intensity: glam::Vec3::ZERO,
            shadow_map_size: 1,
            volumetric: false,
        };
        let first = lights.iter().flatten().next().unwrap_or(&none);
        self.camera.update(queue, &FrameUniform::new(scene, first, &view, &settings, size, scale, 1.0));
        self.camera.advance();
        for (l, light) in self.lights.iter_mut().zip(lights) {
            if let (Some(l), Some(light)) = (l, light) {
                l.prepare(queue, scene, light, &view_key, &view, settings, &self.options, &self.geometry);
            }
        }
        self.view = Some(view);
        self.geometry.flush(queue);
        for l in self.lights.iter_mut().flatten() {
            if let Some(volumes) = l.scattering.as_mut().and_then(|s| s.volumes.as_mut()) {
                volumes.silhouettes.sync(device, &self.geometry);
            }
        }
        let now: Vec<Option<glam::Mat4>> =
            (0..self.geometry.slot_count()).map(|i| self.geometry.get(i).map(|o| o.pose)).collect();
        self.poses[1] = std::mem::replace(&mut self.poses[0], now);
        let before = &self.poses[1];
        let bits = |m: &glam::Mat4| m.to_cols_array().map(f32::to_bits);
        // Spawned objects (no pose before) move, drawn at their current pose twice.
        let moved = |i: usize, o: &crate::passes::geometry::GpuObject| {
            o.desc.animated || before.get(i).copied().flatten().is_none_or(|b| bits(&b) != bits(&o.pose))
        };
        let moving: Vec<usize> = self.geometry.iter().filter(|&(i, o)| moved(i, o)).map(|(i, _)| i).collect();
        // Where they were and are, for the lights that skip (the previous pose of a spawned
        // object: none).
        self.moved = (harness && !self.despawned).then(|| {
            let mut boxes = Vec::new();
            for &i in &moving {
                let o = self.geometry.get(i).expect("a moving object is in its slot");
                boxes.push(crate::light::placed_box(&o.pose, o.bounds));
                if let Some(before) = before.get(i).copied().flatten() {
                    boxes.push(crate::light::placed_box(&before, o.bounds));
                }
            }
            boxes
        });
        for l in self.lights.iter_mut().flatten() {
            let Some(s) = &mut l.scattering else { continue };
            let Some(Temporal { thesis: Some(thesis), history, .. }) = &mut s.temporal else { continue };
            let volumes = s.volumes.as_ref().expect("the thesis mask has shadow volumes");
            thesis.set_moving(device, &self.geometry, volumes, moving.clone());
            // A removed object's previous pose can no longer be drawn: a full recompute.
            if self.despawned {
                *history = None;
            }
        }
        self.despawned = false;
        Ok(())
    }

    /// Records the frame's passes, in frame order — every light's shadow map (and hierarchy),
    /// `ds`, then per volumetric light its shadow volumes, mask and scattering, then the sum,
    /// the upsample and the harness's output — and the copies of its statistics into read-back
    /// slot `slot` (if any); returns the timestamp labels copied.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn record_passes(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        plan: &FramePlan,
        slot: Option<usize>,
        ds: DsSource<'_>,
        output: Output<'_>,
    ) -> Vec<&'static str> {
        let segment_bytes = self.tile_segment();
        let (camera, geometry, timer) = (&self.camera, &self.geometry, &mut self.timer);
        let view = self.view.as_ref().expect("prepared");
        timer.begin_frame();
        // A light that only lights surfaces needs its shadow map for the harness's shading alone.
        let shaded = matches!(ds, DsSource::Harness(_));
        for l in self.lights.iter().flatten().filter(|l| shaded || l.scattering.is_some()) {
            let faces = &l.constants.as_ref().expect("prepared").faces;
            l.shadow_map.record(queue, encoder, &l.frame, geometry, faces, timer);
            if let Some(bounds) = l.scattering.as_ref().and_then(|s| s.depth_bounds.as_ref()) {
                bounds.record(encoder, &l.frame, timer);
            }
        }
        match ds {
            DsSource::Host { depth: host, clip_from_view, .. } => {
                let pass = self.host_depth.as_ref().expect("made before recording");
                let ours = view.clip_from_view;
                let (surface, depth) = (self.targets.view.current(camera), &self.targets.depth_view);
                pass.record(device, queue, encoder, camera, host, clip_from_view, ours, surface, depth, timer);
            }
            DsSource::Harness(harness) => {
                let frames: Vec<&FrameResources> = self.lights.iter().flatten().map(|l| &l.frame).collect();
                harness.record_surface(encoder, camera, &frames, geometry, &self.targets, timer)
            }
        }
        // The froxel grid reaches the farthest visible point of the objects over the animation.
        let froxel_far = || {
            let statics = geometry.iter().filter(|(_, o)| !o.desc.animated).map(|(_, o)| (o.pose, o.bounds));
            let forward = view.ray_basis[2].normalize();
            crate::light::visible_far(scene, statics, view.clip_from_world, view.eye, forward)
        };
        let mut segment = 0u64;
        for (l, p) in self.lights.iter_mut().zip(&plan.lights) {
            let (Some(l), Some(p)) = (l, p) else { continue };
            let key = l.history_key();
            let (frame, cull, zeroed, s) =
                (&l.frame, l.cull, &mut l.zeroed, l.scattering.as_mut().expect("planned for volumetric lights"));
            if let Some(volumes) = &s.volumes {
                volumes.record(encoder, frame, geometry, &self.targets.depth_view, timer);
            }
            if let Some(froxel) = &mut s.froxel {
                let kept = froxel.history.as_ref().filter(|(k, _)| *k == key).map(|(_, far)| *far);
                let far = kept.unwrap_or_else(froxel_far);
                let grid = GridFrame { far, history: kept.is_some(), sequence: self.frames };
                froxel.pass.record(queue, encoder, frame, grid, timer);
                froxel.history = Some((key, far));
                continue;
            }
            match (&s.temporal, p.arm) {
                // Nothing it reads changed: its target is this frame's already.
                (Some(_), _) if p.skip => {}
                // Naive, hybrid, and a full adaptive frame of the compute form: the plain
                // full-screen dispatch (the same per-pixel function, so the same bits, with no
                // mask or tile list to pay for).
                (None, _) | (Some(Temporal { stencil: None, .. }), Arm::Full) => {
                    s.scatter.record_culled(encoder, frame, cull, *zeroed != Some(cull), timer);
                    *zeroed = Some(cull);
                }
                (Some(t), arm) => {
                    let (kind, precision) = match arm {
                        Arm::Full => (MaskKind::All, Precision::Coarse),
                        Arm::Exact(p) => (MaskKind::Exact, p),
                        Arm::Thesis => (MaskKind::Thesis, Precision::Coarse),
                    };
                    if let (Some(thesis), MaskKind::Thesis) = (&t.thesis, kind) {
                        geometry.update_previous(queue, &self.poses[1]);
                        let volumes = s.volumes.as_ref().expect("the thesis mask has shadow volumes");
                        thesis.record(encoder, frame, geometry, volumes);
                    }
                    t.mask.record(queue, encoder, frame, kind, precision, timer);
                    match &t.stencil {
                        None => s.scatter.record_tiles(encoder, frame, &t.mask.tile_list(), timer),
                        Some(st) => {
                            st.record(encoder, frame, kind == MaskKind::All, timer);
                            s.scatter.record_stencilled(encoder, frame, st, timer)
                        }
                    }
                    if let (false, Some(buffer)) = (arm == Arm::Full, slot.and_then(|k| self.readbacks.tiles(k))) {
                        t.mask.record_tile_readback(encoder, buffer, segment * segment_bytes);
                        segment += 1;
                    }
                }
            }
            // On the first frame, the masked arms' pipelines, over no work (compute form: the
            // stencil form's fragment pipelines are the thesis's comparison, not warmed).
            if let Some(t @ Temporal { stencil: None, warmed: false, .. }) = &mut s.temporal {
                t.mask.record_warm_up(encoder, frame);
                s.scatter.record_warm_up(encoder, frame, &t.mask.idle_tiles());
                t.warmed = true;
            }
        }
        // The frame's Lsctr: one light's target as it is (copied to the stable total at full
        // scale; the upsample reads it), none or several summed.
        let totals: Vec<&ScatterPass> =
            self.lights.iter().flatten().filter_map(|l| l.scattering.as_ref()).map(|s| &s.scatter).collect();
        match (totals.as_slice(), &self.upsample) {
            ([one], None) => encoder.copy_texture_to_texture(
                one.texture.as_image_copy(),
                self.sum.texture.as_image_copy(),
                one.texture.size(),
            ),
            ([_], Some(_)) => {}
            (many, _) => {
                let views: Vec<&wgpu::TextureView> = many.iter().map(|s| &s.view).collect();
                self.sum.record(device, encoder, camera, &views, timer);
            }
        }
        if let Some(u) = &self.upsample {
            u.record(encoder, camera, timer);
        }
        // The harness's tone map (a host composites into its own target, after the read-backs).
        if let Output::Harness(harness) = output {
            let volumetric: Vec<&FrameResources> =
                self.lights.iter().flatten().filter(|l| l.scattering.is_some()).map(|l| &l.frame).collect();
            harness.record_output(encoder, camera, &volumetric, timer);
        }
        timer.resolve(encoder, slot.and_then(|k| self.readbacks.timestamps(k)))
    }
}

/// The union of tile lists: each tile once, its pixel masks or-ed.
fn union<'a>(lists: impl Iterator<Item = &'a Vec<MaskTile>>) -> Vec<MaskTile> {
    let mut tiles = std::collections::BTreeMap::<[u32; 2], u64>::new();
    for t in lists.flatten() {
        *tiles.entry(t.position).or_default() |= t.pixels;
    }
    tiles.into_iter().map(|(position, pixels)| MaskTile { position, pixels }).collect()
}

/// One volumetric light's part of a frame's plan.
pub(super) struct LightPlan {
    /// How its scattering is computed.
    arm: Arm,
    /// A masked arm with nothing to recompute: no mask, no scattering (see [`Core::quiet`]).
    skip: bool,
    /// Adaptive: what its history will belong to, and whether this frame keeps its targets as
    /// history (a masked frame may follow).
    history: Option<(HistoryKey, bool)>,
}

impl LightPlan {
    fn run(&self) -> LightRun {
        match (self.arm, self.skip) {
            (Arm::Full, _) => LightRun::Full,
            (_, true) => LightRun::Skipped,
            (_, false) => LightRun::Masked,
        }
    }
}

/// A frame's decisions, taken before anything is recorded.
pub(super) struct FramePlan {
    /// The schedule's arm ([`Arm::Full`] but for adaptive frames).
    arm: Arm,
    /// Per light slot (`None`: empty, or a light without scattering).
    lights: Vec<Option<LightPlan>>,
}
