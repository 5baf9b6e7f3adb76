//! crepuscular in another wgpu application: this program has its own wgpu device, draws its own
//! scene with its own shader into its own HDR target and depth buffer (see `host.rs`), and adds
//! crepuscular's light shafts through the handle API ([`crepuscular::Volumetrics`]).
//!
//! `cargo run --release --example embed` opens a window (winit; Esc closes it).
//! `cargo run --release --example embed -- --offscreen DIR [--frames N] [--size WxH]` writes
//! `DIR/frame_NNNN.png` instead. In the window, `--screenshot FILE --frames N` saves the Nth
//! frame as a PNG and exits. `--method naive|hybrid|adaptive` (default adaptive).

#[path = "host.rs"]
mod host;

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{anyhow, bail, Context};
use crepuscular::{Method, Volumetrics};
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::window::{Window, WindowId};

struct Args {
    offscreen: Option<PathBuf>,
    screenshot: Option<PathBuf>,
    frames: Option<u32>,
    size: [u32; 2],
    method: Method,
}

fn parse_args() -> anyhow::Result<Args> {
    let mut args = Args { offscreen: None, screenshot: None, frames: None, size: [960, 540], method: Method::Adaptive };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = || it.next().ok_or_else(|| anyhow!("{a} needs a value"));
        match a.as_str() {
            "--offscreen" => args.offscreen = Some(value()?.into()),
            "--screenshot" => args.screenshot = Some(value()?.into()),
            "--frames" => args.frames = Some(value()?.parse().context("--frames")?),
            "--size" => {
                let v = value()?;
                let (w, h) = v.split_once('x').ok_or_else(|| anyhow!("--size takes WxH, got {v}"))?;
                args.size = [w.parse()?, h.parse()?];
            }
            "--method" => {
                args.method = match value()?.as_str() {
                    "naive" => Method::Naive,
                    "hybrid" => Method::Hybrid,
                    "adaptive" => Method::Adaptive,
                    m => bail!("unknown method {m}"),
                }
            }
            _ => bail!("unknown argument {a} (see the example's doc comment)"),
        }
    }
    Ok(args)
}

/// The host's device: crepuscular's required features, and its optional ones where present.
fn device_descriptor(adapter: &wgpu::Adapter, method: Method) -> wgpu::DeviceDescriptor<'static> {
    wgpu::DeviceDescriptor {
        label: Some("embed"),
        required_features: Volumetrics::required_features(method)
            | (adapter.features() & Volumetrics::optional_features()),
        required_limits: Volumetrics::required_limits(),
        ..Default::default()
    }
}

/// The HDR format the host draws in.
const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

fn offscreen(args: &Args, dir: &std::path::Path) -> anyhow::Result<()> {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&Default::default()))
        .map_err(|e| anyhow!("no GPU adapter: {e} (install a Vulkan driver, e.g. mesa-vulkan-drivers)"))?;
    let (device, queue) = pollster::block_on(adapter.request_device(&device_descriptor(&adapter, args.method)))?;
    let scene = host::scene(args.size);
    let settings = host::settings(&scene, args.method);
    let mut host = host::Host::new(&device, &queue, scene, args.size, HDR_FORMAT, settings)?;
    std::fs::create_dir_all(dir)?;
    for k in 0..args.frames.unwrap_or(4) {
        let mut encoder = device.create_command_encoder(&Default::default());
        let ticket = host.frame(&mut encoder, k)?;
        queue.submit([encoder.finish()]);
        for stats in host.volumetrics.collect()? {
            eprintln!("frame {}: {:.0} % recomputed", stats.ticket.frame, stats.coverage * 100.0);
        }
        let ldr = host::read_ldr(&mut host);
        let path = dir.join(format!("frame_{k:04}.png"));
        crepuscular::image::write_png(&path, args.size[0], args.size[1], &ldr)?;
        eprintln!("{} ({})", path.display(), if ticket.full { "full" } else { "masked" });
    }
    host.volumetrics.collect_all()?;
    Ok(())
}

struct Open {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    device: wgpu::Device,
    queue: wgpu::Queue,
    host: host::Host,
    frame: u32,
}

struct App {
    args: Args,
    open: Option<Open>,
    failure: Option<anyhow::Error>,
}

impl App {
    fn open(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<Open> {
        let [w, h] = self.args.size;
        let attributes = Window::default_attributes()
            .with_title("crepuscular — embed example")
            .with_inner_size(winit::dpi::PhysicalSize::new(w, h));
        let window = Arc::new(event_loop.create_window(attributes)?);
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(Box::new(
            event_loop.owned_display_handle(),
        )));
        let surface = instance.create_surface(window.clone())?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            compatible_surface: Some(&surface),
            ..Default::default()
        }))
        .map_err(|e| anyhow!("no GPU adapter can draw into this window: {e}"))?;
        let (device, queue) =
            pollster::block_on(adapter.request_device(&device_descriptor(&adapter, self.args.method)))?;
        let size = window.inner_size();
        let caps = surface.get_capabilities(&adapter);
        let format = caps.formats.first().copied().ok_or_else(|| anyhow!("the surface offers no format"))?;
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: wgpu::PresentMode::Fifo,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps.alpha_modes.first().copied().unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
        };
        surface.configure(&device, &config);
        let size = [config.width, config.height];
        let scene = host::scene(size);
        let settings = host::settings(&scene, self.args.method);
        let host = host::Host::new(&device, &queue, scene, size, HDR_FORMAT, settings)?;
        window.request_redraw();
        Ok(Open { window, surface, config, device, queue, host, frame: 0 })
    }

    /// One frame: the host's draws, the shafts, the tone map into the swapchain image. Returns
    /// whether the program is done.
    fn redraw(&mut self) -> anyhow::Result<bool> {
        let open = self.open.as_mut().expect("open");
        let surface_texture = match open.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            _ => {
                open.surface.configure(&open.device, &open.config);
                open.window.request_redraw();
                return Ok(false);
            }
        };
        let mut encoder = open.device.create_command_encoder(&Default::default());
        let index = open.frame % open.host.scene.timeline.frames;
        open.host.frame(&mut encoder, index)?;
        let view = surface_texture.texture.create_view(&Default::default());
        open.host.tone_map(&mut encoder, &view, open.config.format);
        open.queue.submit([encoder.finish()]);
        open.window.pre_present_notify();
        surface_texture.present();
        open.host.volumetrics.collect()?;
        open.frame += 1;
        if let (Some(path), Some(n)) = (&self.args.screenshot, self.args.frames) {
            if open.frame >= n {
                // The frame just presented, tone-mapped again into a texture we can read.
                let ldr = host::read_ldr(&mut open.host);
                let [w, h] = open.host.size();
                crepuscular::image::write_png(path, w, h, &ldr)?;
                eprintln!("{}", path.display());
                return Ok(true);
            }
        } else if self.args.frames.is_some_and(|n| open.frame >= n) {
            return Ok(true);
        }
        open.window.request_redraw();
        Ok(false)
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.open.is_none() {
            match self.open(event_loop) {
                Ok(open) => self.open = Some(open),
                Err(e) => {
                    self.failure = Some(e);
                    event_loop.exit();
                }
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let result = match event {
            WindowEvent::CloseRequested => Ok(true),
            WindowEvent::KeyboardInput { event, .. }
                if event.logical_key == winit::keyboard::Key::Named(winit::keyboard::NamedKey::Escape) =>
            {
                Ok(true)
            }
            WindowEvent::Resized(size) if size.width > 0 && size.height > 0 => {
                let open = self.open.as_mut().expect("open");
                open.config.width = size.width;
                open.config.height = size.height;
                open.surface.configure(&open.device, &open.config);
                open.host.resize([size.width, size.height]).map(|_| false).map_err(Into::into)
            }
            WindowEvent::RedrawRequested if self.open.is_some() => self.redraw(),
            _ => Ok(false),
        };
        match result {
            Ok(false) => {}
            Ok(true) => event_loop.exit(),
            Err(e) => {
                self.failure = Some(e);
                event_loop.exit();
            }
        }
    }
}

fn main() -> anyhow::Result<()> {
    let args = parse_args()?;
    if let Some(dir) = args.offscreen.clone() {
        return offscreen(&args, &dir);
    }
    let event_loop = EventLoop::new().context("opening the display (no X server? try --offscreen or xvfb-run)")?;
    let mut app = App { args, open: None, failure: None };
    event_loop.run_app(&mut app)?;
    if let Some(open) = &mut app.open {
        open.host.volumetrics.collect_all()?;
    }
    app.failure.map_or(Ok(()), Err)
}
