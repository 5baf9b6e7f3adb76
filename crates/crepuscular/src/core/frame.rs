//! A frame of the core: `Core::record` uploads what the frame reads (`prepare`), decides it
//! (`plan`: the adaptive method's arm, after the thesis, temporally adaptive sampling), records
//! its passes in frame order (`record_passes`) and books the history; `collect` turns the
//! statistics read back late into [`FrameStats`] and teaches the schedule.

use super::*;

impl Core {
    /// Records a frame of `scene` into the caller's `encoder`: its objects at `poses`, `ds` from
    /// `ds`, `L` into `output`. Uploads what the frame reads (through `queue`), plans it,
    /// records its passes and the copies of its statistics. It neither submits nor waits: the
    /// caller submits `encoder` when it likes, then calls [`Self::collect`], which hands back
    /// the statistics of earlier frames as they arrive. The history (what the adaptive method
    /// reuses) is booked here, so frames may be recorded back to back.
    ///
    /// Any object may move between frames (by its motion, its `transform` or its given pose):
    /// the adaptive method keeps its history, and the exact mask stays bit-exact. The objects
    /// themselves (their number, meshes, shadow casting) are those `self` was built with.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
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
        self.prepare(device, queue, scene, poses, host_view)?;
        let plan = self.plan();
        let slot = self.readbacks.free();
        if matches!(ds, DsSource::Host { .. }) && self.host_depth.is_none() {
            self.host_depth = Some(HostDepthPass::new(device, &self.frame));
        }
        let labels = self.record_passes(device, queue, encoder, scene, plan.arm, slot, ds, output);
        let full = plan.arm == Arm::Full;
        let index = match poses {
            Poses::At(index) => index,
            Poses::Current => 0,
        };
        let ticket = FrameTicket { frame: self.frames, index, arm: plan.arm, full, stats: slot.is_some() };
        self.frames += 1;
        if let Some(k) = slot {
            let tiles = self.temporal.is_some() && !full;
            self.readbacks.recorded(k, Recorded { frame: ticket, labels, tiles }, encoder);
        }
        if let (Some(t), Some((key, keep_history))) = (&mut self.temporal, plan.adaptive) {
            t.history = keep_history.then_some(key);
            t.frames_since_full = if full { 0 } else { t.frames_since_full + 1 };
        }
        if let Output::Host { target, format } = output {
            self.composite_into(device, encoder, target, format);
        }
        Ok(ticket)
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
    /// measurements (frame `wall.0`'s cost is the wall time `wall.1` when given).
    pub(super) fn take_stats(&mut self, wall: Option<(u64, f64)>) -> Result<Vec<FrameStats>> {
        let mut arrived = self.readbacks.take_ready()?;
        arrived.sort_by_key(|a| a.frame.frame);
        let mut out = Vec::with_capacity(arrived.len());
        for a in arrived {
            let ticket = a.frame;
            let passes_ms = if a.ticks.is_empty() { Vec::new() } else { self.timer.times(&a.labels, &a.ticks) };
            let tiles = a.tiles.map(|w| parse_tiles(&w)).unwrap_or_default();
            let (covered, tiles_covered) = if ticket.full {
                (1.0, 1.0)
            } else {
                (coverage(&tiles, self.scatter_size), tile_coverage(&tiles, self.scatter_size))
            };
            if let Some(t) = &mut self.temporal {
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
                t.schedule.record(ticket.arm, cost, mask_ms, covered);
            }
            out.push(FrameStats { ticket, passes_ms, coverage: covered, tile_coverage: tiles_covered, tiles });
        }
        Ok(out)
    }

    /// Decides the frame: an adaptive frame is a full recompute when its history does not
    /// belong to this scene state or the reused frame number is reached, otherwise what the
    /// schedule picks.
    pub(super) fn plan(&self) -> FramePlan {
        let Some(t) = &self.temporal else { return FramePlan { arm: Arm::Full, adaptive: None } };
        let c = self.constants.as_ref().expect("prepared");
        let key = c.key.history(c.light_far);
        let valid = t.history.as_ref() == Some(&key);
        let reuse_reached = self.options.reuse.frames().is_some_and(|n| t.frames_since_full + 1 >= n);
        let arm = if !valid || reuse_reached { Arm::Full } else { t.schedule.next() };
        FramePlan { arm, adaptive: Some((key, t.schedule.needs_history(arm))) }
    }

    /// Uploads what the frame reads: the frame uniform and shadow-map faces when the scene's
    /// constant part changed or the light's far plane must grow, the objects' poses at `index`
    /// (and the previous frame's, for the thesis mask, with the objects whose pose changed);
    /// swaps the history pairs. `host_view`: the host's `(view_from_world, clip_from_view)`
    /// (`None`: the scene camera).
    ///
    /// The far plane encloses every object: the animated ones over the whole timeline (a walk
    /// redone only when a motion, the timeline or the light changes) and the static ones at
    /// their current poses (eight corners each, every frame: a host may move any of them). It
    /// stays while the rest of the constants stay and the objects need between half of it and
    /// all of it, so that objects moving inside it keep the history; past either bound it is
    /// made anew (a full recompute).
    pub(super) fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        poses: Poses,
        host_view: Option<(glam::Mat4, glam::Mat4)>,
    ) -> Result<()> {
        // A scene edited since the renderer was built (a host's set_medium) may have lost the
        // fog box its directional light needs: an error, never a panic.
        Self::supports(scene, self.options.scattering_method())?;
        let settings = render_settings(&self.options, scene);
        let view_key = match host_view {
            None => ViewKey::Camera(scene.camera.clone()),
            Some((v, p)) => ViewKey::host(v, p),
        };
        let key = ConstantsKey::of(scene, view_key, settings);
        if let Poses::At(index) = poses {
            for (i, o) in scene.objects.iter().enumerate() {
                self.geometry.set_pose(i, scene.world_from_object(i, index));
                self.geometry.set_albedo(i, o.albedo);
            }
        }
        let from = reach_origin(scene);
        let reach_key = ReachKey::of(scene);
        let animated = match &self.reach {
            Some((k, reach)) if *k == reach_key => *reach,
            _ => {
                let reach = animated_reach(scene, from);
                self.reach = Some((reach_key, reach));
                reach
            }
        };
        let statics = self.geometry.iter().filter(|(_, o)| !o.desc.animated).map(|(_, o)| (o.pose, o.bounds));
        let needed = far_plane(animated.max(static_reach(statics, from)).max(fog_reach(scene)));
        // Kept while the objects fit inside it and it is less than twice what they need: an
        // object that went far and came back (or a removed one) shrinks it again, so the frame is
        // what a fresh core would render.
        let light_far = match &self.constants {
            Some(c) if c.key == key && needed <= c.light_far && 2.0 * needed >= c.light_far => c.light_far,
            _ => needed,
        };
        if self.constants.as_ref().is_none_or(|c| c.key != key || c.light_far != light_far) {
            let view = match host_view {
                None => View::of_camera(&scene.camera, self.options.size),
                Some((v, p)) => View::from_host(v, p)?,
            };
            let (size, scale) = (self.options.size, self.options.scatter_scale.divisor());
            let uniform = FrameUniform::new(scene, &view, &settings, size, scale, light_far);
            self.frame.update(queue, &uniform);
            self.constants = Some(FrameConstants { key, light_far, faces: light_faces_to(scene, light_far).0, view });
        }
        self.frame.advance();
        self.geometry.flush(queue);
        if let Some(volumes) = &mut self.volumes {
            volumes.silhouettes.sync(device, &self.geometry);
        }
        let now: Vec<Option<glam::Mat4>> =
            (0..self.geometry.slot_count()).map(|i| self.geometry.get(i).map(|o| o.pose)).collect();
        self.poses[1] = std::mem::replace(&mut self.poses[0], now);
        if let Some(Temporal { thesis: Some(thesis), history, .. }) = &mut self.temporal {
            let before = &self.poses[1];
            let bits = |m: &glam::Mat4| m.to_cols_array().map(f32::to_bits);
            // Spawned objects (no pose before) move, drawn at their current pose twice.
            let moved = |i: usize, o: &crate::passes::geometry::GpuObject| {
                o.desc.animated || before.get(i).copied().flatten().is_none_or(|b| bits(&b) != bits(&o.pose))
            };
            let moving = self.geometry.iter().filter(|&(i, o)| moved(i, o)).map(|(i, _)| i).collect();
            let volumes = self.volumes.as_ref().expect("the thesis mask has shadow volumes");
            thesis.set_moving(device, &self.geometry, volumes, moving);
            // A removed object's previous pose can no longer be drawn: a full recompute.
            if self.despawned {
                *history = None;
            }
        }
        self.despawned = false;
        Ok(())
    }

    /// Records the frame's passes, in frame order, and the copies of its statistics into
    /// read-back slot `slot` (if any); returns the timestamp labels copied.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn record_passes(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        arm: Arm,
        slot: Option<usize>,
        ds: DsSource<'_>,
        output: Output<'_>,
    ) -> Vec<&'static str> {
        let constants = self.constants.as_ref().expect("prepared");
        let faces = &constants.faces;
        let (frame, geometry, timer) = (&self.frame, &self.geometry, &mut self.timer);
        timer.begin_frame();
        self.shadow_map.record(queue, encoder, frame, geometry, faces, timer);
        if let Some(bounds) = &self.depth_bounds {
            bounds.record(encoder, frame, timer);
        }
        match ds {
            DsSource::Host { depth: host, clip_from_view, .. } => {
                let pass = self.host_depth.as_ref().expect("made before recording");
                let ours = constants.view.clip_from_view;
                let (surface, depth) = (self.targets.view.current(frame), &self.targets.depth_view);
                pass.record(device, queue, encoder, frame, host, clip_from_view, ours, surface, depth, timer);
            }
            DsSource::Harness(harness) => harness.record_surface(encoder, frame, geometry, &self.targets, timer),
        }
        if let Some(volumes) = &self.volumes {
            volumes.record(encoder, frame, geometry, &self.targets.depth_view, timer);
        }
        if let Some(froxel) = &mut self.froxel {
            let c = self.constants.as_ref().expect("prepared");
            let key = c.key.history(c.light_far);
            let kept = froxel.history.as_ref().filter(|(k, _)| *k == key).map(|(_, far)| *far);
            // The grid reaches the scene's farthest point from the eye over the animation.
            let eye = c.view.eye;
            let far = kept.unwrap_or_else(|| {
                let statics = geometry.iter().filter(|(_, o)| !o.desc.animated).map(|(_, o)| (o.pose, o.bounds));
                far_plane(animated_reach(scene, eye).max(static_reach(statics, eye)))
            });
            let grid = GridFrame { far, history: kept.is_some(), sequence: self.frames };
            froxel.pass.record(queue, encoder, frame, grid, timer);
            froxel.history = Some((key, far));
        }
        match (&self.temporal, arm) {
            _ if self.froxel.is_some() => {}
            // Naive, hybrid, and a full adaptive frame of the compute form: the plain
            // full-screen dispatch (the same per-pixel function, so the same bits, with no mask
            // or tile list to pay for).
            (None, _) | (Some(Temporal { stencil: None, .. }), Arm::Full) => self.scatter.record(encoder, frame, timer),
            (Some(t), arm) => {
                let (kind, precision) = match arm {
                    Arm::Full => (MaskKind::All, Precision::Coarse),
                    Arm::Exact(p) => (MaskKind::Exact, p),
                    Arm::Thesis => (MaskKind::Thesis, Precision::Coarse),
                };
                if let (Some(thesis), MaskKind::Thesis) = (&t.thesis, kind) {
                    geometry.update_previous(queue, &self.poses[1]);
                    let volumes = self.volumes.as_ref().expect("the thesis mask has shadow volumes");
                    thesis.record(encoder, frame, geometry, volumes);
                }
                t.mask.record(queue, encoder, frame, kind, precision, timer);
                match &t.stencil {
                    None => self.scatter.record_tiles(encoder, frame, &t.mask.tile_list(), timer),
                    Some(s) => {
                        s.record(encoder, frame, kind == MaskKind::All, timer);
                        self.scatter.record_stencilled(encoder, frame, s, timer)
                    }
                }
                if let (false, Some(buffer)) = (arm == Arm::Full, slot.and_then(|k| self.readbacks.tiles(k))) {
                    t.mask.record_tile_readback(encoder, buffer);
                }
            }
        }
        // On the first frame, the masked arms' pipelines, over no work (compute form: the
        // stencil form's fragment pipelines are the thesis's comparison, not warmed).
        if let Some(t @ Temporal { stencil: None, warmed: false, .. }) = &mut self.temporal {
            t.mask.record_warm_up(encoder, frame);
            self.scatter.record_warm_up(encoder, frame, &t.mask.idle_tiles());
            t.warmed = true;
        }
        if let Some(u) = &self.upsample {
            u.record(encoder, frame, timer);
        }
        // The harness's tone map (a host composites into its own target, after the read-backs).
        if let Output::Harness(harness) = output {
            harness.record_output(encoder, frame, timer);
        }
        timer.resolve(encoder, slot.and_then(|k| self.readbacks.timestamps(k)))
    }
}

/// A frame's decisions, taken before anything is recorded.
pub(super) struct FramePlan {
    /// How the scattering is computed: [`Arm::Full`] for naive, hybrid and full adaptive frames.
    arm: Arm,
    /// Adaptive frames: what the history will belong to, and whether this frame keeps its
    /// targets as history (a masked frame may follow).
    adaptive: Option<(HistoryKey, bool)>,
}
