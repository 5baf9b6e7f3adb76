//! The event loop's handler: the window (its surface, GPU device, egui state and presenter)
//! opened on the first resume, window events (close, redraw, resize, a dropped scene file, and
//! egui's input), and between events a look at the scene file and the choice of when to wake.
//!
//! No paper: command-line plumbing.

use std::sync::Arc;
use std::time::Instant;

use anyhow::{anyhow, Context as _};
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow};
use winit::window::{Window, WindowId};

use super::{check_window_size, surface_size, window_size, App, Gpu, Open};
use crate::console::shown;
use crate::view::engine::Engine;
use crate::view::present::{Presenter, FRAME_FORMAT};
use crate::view::ui;
use crate::view::watch::{Seen, Watcher, POLL_EVERY};

impl App {
    fn open_window(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<Open> {
        let [w, h] = window_size(self.model.size);
        let attributes =
            Window::default_attributes().with_title(self.title()).with_inner_size(winit::dpi::PhysicalSize::new(w, h));
        let window = Arc::new(event_loop.create_window(attributes).context("creating the window")?);
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(Box::new(
            event_loop.owned_display_handle(),
        )));
        let surface = instance.create_surface(window.clone()).context("creating the window's surface")?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: Some(&surface),
        }))
        .map_err(|e| {
            anyhow!(
                "no GPU adapter can draw into this window: {e} (install a Vulkan driver, e.g. Mesa's \
                 lavapipe: apt-get install mesa-vulkan-drivers)"
            )
        })?;
        let (device, queue) =
            pollster::block_on(adapter.request_device(&crate::view::engine::device_descriptor(&adapter)))
                .context("creating the GPU device")?;
        let max_side = device.limits().max_texture_dimension_2d;
        check_window_size(self.model.size, max_side, &adapter.get_info().name)?;
        let inner = window.inner_size();
        let [width, height] = surface_size(inner, max_side);
        if [width, height] != [inner.width.max(1), inner.height.max(1)] {
            note!(
                "view: the window system made the window {}x{}, past this adapter's max_texture_dimension_2d \
                 {max_side}: its surface is clamped to {width}x{height}",
                inner.width,
                inner.height
            );
        }
        let caps = surface.get_capabilities(&adapter);
        // A UNORM swapchain takes the frame's sRGB-encoded bytes as they are.
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| !f.is_srgb() && matches!(f, wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Rgba8Unorm))
            .or_else(|| caps.formats.first().copied())
            .ok_or_else(|| anyhow!("the window's surface offers no format on {}", adapter.get_info().name))?;
        let present_mode = [wgpu::PresentMode::Immediate, wgpu::PresentMode::Mailbox]
            .into_iter()
            .find(|m| caps.present_modes.contains(m))
            .unwrap_or(wgpu::PresentMode::Fifo);
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            width,
            height,
            present_mode,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps.alpha_modes.first().copied().unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
        };
        surface.configure(&device, &config);
        let engine = Engine::new(device.clone(), queue.clone(), &adapter);
        let egui_ctx = egui::Context::default();
        ui::install_fonts(&egui_ctx);
        let egui_state = egui_winit::State::new(
            egui_ctx,
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(max_side as usize),
        );
        let egui_renderer = egui_wgpu::Renderer::new(
            &device,
            FRAME_FORMAT,
            egui_wgpu::RendererOptions { dithering: false, ..Default::default() },
        );
        let presenter = Presenter::new(&device, format, [config.width, config.height]);
        note!(
            "view: {} on {} ({}), {}x{} view in a {}x{} window",
            shown(&self.model.base.name),
            engine.adapter_name(),
            engine.backend(),
            self.model.size[0],
            self.model.size[1],
            config.width,
            config.height
        );
        Ok(Open { window, gpu: Gpu { surface, config, device, queue }, egui_state, egui_renderer, presenter, engine })
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.open.is_some() {
            return;
        }
        match self.open_window(event_loop) {
            Ok(open) => {
                self.model.adapter = open.engine.adapter_name().to_string();
                self.model.has_timestamps = open.engine.has_timestamps();
                open.window.request_redraw();
                self.open = Some(open);
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(open) = &mut self.open else { return };
        match &event {
            WindowEvent::CloseRequested => {
                event_loop.exit();
                return;
            }
            WindowEvent::RedrawRequested => {
                self.frame(event_loop);
                return;
            }
            WindowEvent::Resized(size) => {
                let gpu = &mut open.gpu;
                [gpu.config.width, gpu.config.height] =
                    surface_size(*size, gpu.device.limits().max_texture_dimension_2d);
                gpu.surface.configure(&gpu.device, &gpu.config);
                open.presenter.resize(&gpu.device, [gpu.config.width, gpu.config.height]);
                open.window.request_redraw();
            }
            WindowEvent::DroppedFile(path) => {
                let p = path.to_string_lossy().into_owned();
                self.load(&p, false);
                if let Some(o) = &self.open {
                    o.window.request_redraw();
                }
                return;
            }
            _ => {}
        }
        let Some(open) = &mut self.open else { return };
        let response = open.egui_state.on_window_event(&open.window, &event);
        if response.repaint {
            open.window.request_redraw();
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        match self.watcher.as_mut().map(Watcher::poll) {
            Some(Seen::Changed) => self.reload(),
            Some(Seen::Gone) => self.scene_file_gone(),
            Some(Seen::Same) | None => {}
        }
        let Some(open) = &self.open else { return };
        let now = Instant::now();
        if self.busy || self.script.is_some() || now >= self.repaint_at {
            open.window.request_redraw();
            event_loop.set_control_flow(ControlFlow::Poll);
        } else {
            event_loop.set_control_flow(ControlFlow::WaitUntil(self.repaint_at.min(now + POLL_EVERY)));
        }
    }
}
