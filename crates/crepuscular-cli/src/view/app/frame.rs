//! One displayed frame: the panel's render options applied, the scene rendered for the frame
//! index (unless nothing changed while paused), the UI run, the chosen view and egui drawn into
//! the offscreen frame, and the frame blitted to the swapchain; and screenshots of what is shown.
//!
//! No paper: command-line plumbing.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::anyhow;
use winit::event_loop::ActiveEventLoop;

use super::{App, RenderKey, Sample, NUMBERS_EVERY};
use crate::console::shown_path;
use crate::view::ui::{self, Action};

impl App {
    /// Writes a screenshot of the last displayed frame (and the radiance as PFM if `hdr`).
    pub(super) fn screenshot(&mut self, png: Option<PathBuf>, hdr: Option<PathBuf>) -> Result<(), String> {
        let Some(open) = &self.open else { return Err("no window".into()) };
        let frame = &open.presenter.frame;
        let [w, h] = self.model.size;
        let [x, y] = self.view_origin;
        if let Some(path) = png {
            crate::view::screenshot::window_png(&open.engine, frame, &path)
                .map_err(|e| format!("screenshot {}: {e}", shown_path(&path)))?;
            note!(
                "view: screenshot {}: window {}x{}, 3d-view {x},{y},{w},{h}, frame {}",
                shown_path(&path),
                frame.width(),
                frame.height(),
                self.shown_index
            );
            self.model.last_note = Some(format!("saved {}", shown_path(&path)));
        }
        if let Some(path) = hdr {
            crate::view::screenshot::radiance_pfm(&open.engine, &path)
                .map_err(|e| format!("radiance {}: {e}", shown_path(&path)))?;
            note!("view: radiance {} ({w}x{h}, frame {})", shown_path(&path), self.shown_index);
        }
        Ok(())
    }

    fn interactive_screenshot(&mut self, hdr: bool) {
        let (name, index) = (self.model.base.name.clone(), self.shown_index);
        let png = crate::view::screenshot::next_path(&self.screenshot_dir, &name, index, "png");
        let pfm = hdr.then(|| crate::view::screenshot::next_path(&self.screenshot_dir, &name, index, "pfm"));
        if let Err(e) = self.screenshot(Some(png), pfm) {
            note!("view: {e}");
            self.model.error = Some(e);
        }
    }

    /// Applies the panel's render options (rebuilding the renderer); a refusal reverts them.
    fn apply_options(&mut self) {
        let Some(open) = &mut self.open else { return };
        let m = &mut self.model;
        let first = !open.engine.is_ready();
        if m.options == m.good_options && !first {
            return;
        }
        let result = m.options.check().and_then(|()| {
            let scene = m.frame_scene();
            open.engine.prepare(&scene, m.scene_id, m.options.render_options(m.size), m.options.antialias)
        });
        match result {
            Ok(_) => {
                m.good_options = m.options;
                if !first {
                    m.error = None;
                }
                open.window.set_title(&format!("crepuscular — {} — {}", m.base.name, m.good_options.method.name()));
            }
            Err(e) => {
                let message = format!("settings not applied (kept the previous ones): {e}");
                note!("view: {message}");
                m.error = Some(message);
                m.options = m.good_options;
            }
        }
    }

    pub(super) fn frame(&mut self, event_loop: &ActiveEventLoop) {
        let Some(advance) = self.run_script(event_loop) else { return };
        // After the script's steps (screenshots are not the frame's time).
        let start = Instant::now();
        if self.open.is_none() {
            return;
        }
        if let Err(e) = self.display(event_loop, start, advance) {
            self.fail(event_loop, e);
        }
    }

    /// One displayed frame (`advance`: a script moves the index on after it).
    fn display(&mut self, event_loop: &ActiveEventLoop, start: Instant, advance: bool) -> anyhow::Result<()> {
        self.apply_options();
        if self.open.as_ref().is_some_and(|o| !o.engine.is_ready()) {
            let e = self.model.error.clone().unwrap_or_else(|| "the renderer could not be created".into());
            return Err(anyhow!(e));
        }
        let scripted = self.script.is_some();
        // Interactive playback follows the wall clock (a stall of over a second counts as one
        // second), or shows every frame.
        let dt = self.last_start.map(|t| start.duration_since(t).as_secs_f64()).unwrap_or(0.0);
        let t = &mut self.model.time;
        if !scripted && t.playing && self.last_start.is_some() {
            let by =
                if t.every_frame { 1.0 } else { dt.min(1.0) * self.model.base.timeline.fps as f64 * t.speed as f64 };
            t.advance(by, self.model.base.timeline.frames);
        }

        // Render (unless nothing changed while paused), with what the last frame's UI set.
        let m = &mut self.model;
        let index = m.time.index().min(m.frames() - 1);
        let key = RenderKey {
            index,
            scene_id: m.scene_id,
            camera: m.camera.camera.clone(),
            values: m.values.clone(),
            options: m.good_options,
        };
        let must_render = scripted || self.last_key.as_ref() != Some(&key);
        self.busy = must_render || m.time.playing;
        let open = self.open.as_mut().expect("checked above");
        let mut render_ms = 0.0;
        if must_render {
            let i = open.engine.render(&m.frame_scene(), index).map_err(|e| anyhow!("rendering frame {index}: {e}"))?;
            render_ms = i.frame_ms;
            m.stats.push(Sample {
                index,
                period_ms: dt * 1e3,
                render_ms: i.frame_ms,
                passes_ms: i.passes_ms,
                arm: i.arm,
                coverage: i.coverage,
                tile_coverage: i.tile_coverage,
            });
            self.last_key = Some(key);
        }

        if scripted || m.numbers_at.elapsed() >= NUMBERS_EVERY {
            m.numbers = m.stats.clone();
            m.numbers_at = Instant::now();
        }
        let rendered = Instant::now();
        // UI: shows this frame's numbers; what it changes applies from the next frame on.
        let raw = open.egui_state.take_egui_input(&open.window);
        let image_size = open.engine.size().unwrap_or(m.size);
        let mut ui_out = None;
        let ctx = open.egui_state.egui_ctx().clone();
        let full = ctx.run_ui(raw, |ui| ui_out = Some(ui::draw(ui, m, image_size)));
        open.egui_state.handle_platform_output(&open.window, full.platform_output);
        let ui_out = ui_out.expect("run_ui calls the closure");
        let repaint = full.viewport_output.get(&egui::ViewportId::ROOT).map(|v| v.repaint_delay);
        self.repaint_at = start + repaint.unwrap_or(Duration::MAX).min(Duration::from_secs(3600));
        for action in ui_out.actions {
            match action {
                Action::Screenshot { hdr } => self.interactive_screenshot(hdr),
                Action::Reload => self.reload(),
                Action::Open(p) => self.load(&p.to_string_lossy(), false),
                Action::Quit => {
                    event_loop.exit();
                    return Ok(());
                }
            }
        }
        let m = &mut self.model;
        let open = self.open.as_mut().expect("checked above");

        // Display.
        let gpu = &open.gpu;
        let mut encoder =
            gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("viewer frame") });
        // The frame persists: when egui draws exactly what it drew last time and nothing of it
        // lies over the 3D view, only the view is copied in again (no clear, no UI pass).
        let view_rect = ui_out.view_rect;
        let ui_unchanged = self.last_ui.as_ref().is_some_and(|(shapes, origin, size)| {
            *shapes == full.shapes && *origin == ui_out.view_origin && *size == open.presenter.size()
        }) && full.textures_delta.set.is_empty();
        let over_view = full
            .shapes
            .iter()
            .any(|s| s.clip_rect.intersects(view_rect) && s.shape.visual_bounding_rect().intersects(view_rect));
        let redraw_ui = !ui_unchanged || over_view || m.view_note.is_some();
        if redraw_ui {
            open.presenter.clear(&mut encoder, ui::BACKGROUND);
        }
        m.view_note = open
            .engine
            .draw(m.view, m.overlay, &mut encoder, &open.presenter.frame, ui_out.view_origin)
            .map_err(|e| anyhow!("drawing the view: {e}"))?;
        let ppp = full.pixels_per_point;
        let screen = egui_wgpu::ScreenDescriptor { size_in_pixels: open.presenter.size(), pixels_per_point: ppp };
        for (id, delta) in &full.textures_delta.set {
            open.egui_renderer.update_texture(&gpu.device, &gpu.queue, *id, delta);
        }
        let mut extra = Vec::new();
        if redraw_ui {
            self.last_ui = Some((full.shapes.clone(), ui_out.view_origin, open.presenter.size()));
            let jobs = ctx.tessellate(full.shapes, ppp);
            extra = open.egui_renderer.update_buffers(&gpu.device, &gpu.queue, &mut encoder, &jobs, &screen);
            let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("viewer ui"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &open.presenter.frame_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            open.egui_renderer.render(&mut pass.forget_lifetime(), &jobs, &screen);
        }
        let surface_texture = match gpu.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => Some(t),
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                gpu.surface.configure(&gpu.device, &gpu.config);
                None
            }
            _ => None,
        };
        if let Some(t) = &surface_texture {
            let view = t.texture.create_view(&Default::default());
            open.presenter.blit(&mut encoder, &view);
        }
        gpu.queue.submit(extra.into_iter().chain([encoder.finish()]));
        if let Some(t) = surface_texture {
            open.window.pre_present_notify();
            t.present();
        }
        for id in &full.textures_delta.free {
            open.egui_renderer.free_texture(id);
        }
        open.engine.take_uncaptured().map_err(|e| anyhow!("GPU error in the viewer: {e}"))?;

        m.stats.display_ms = rendered.elapsed().as_secs_f64() * 1e3;
        self.last_start = Some(start);
        self.view_origin = ui_out.view_origin;
        self.shown_index = index;
        if scripted {
            self.script_times.push((start.elapsed().as_secs_f64() * 1e3, render_ms));
            if advance && m.time.playing {
                m.time.advance(1.0, m.frames());
            }
        }
        Ok(())
    }
}
