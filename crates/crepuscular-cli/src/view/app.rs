//! The window and its event loop. One displayed frame: the UI runs (and edits the [`Model`]),
//! settings are applied, the scene is rendered for the frame index, the chosen view is put into
//! the offscreen frame, egui draws over it, and the frame is blitted to the swapchain.
//!
//! The window renders continuously while playing, while a script runs and while anything
//! changes; otherwise it waits for input (waking every half second to look at the scene file).
//!
//! No paper: command-line plumbing.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{anyhow, Context as _};
use crepuscular::scene::builtin::builtin_path;
use crepuscular::scene::Scene;
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::{Window, WindowId};

use super::camera::CameraControl;
use super::engine::Engine;
use super::present::{Presenter, FRAME_FORMAT};
use super::script::{self, Next, Script, Setting, Step};
use super::settings::{Options, SceneValues};
use super::ui::{self, Action};
use super::watch::{Seen, Watcher, POLL_EVERY};
use super::{View, ViewArgs};
use crate::console::{error_message, shown, shown_path, BadInput};

/// Frames kept for the numbers panel and its plot.
pub const HISTORY: usize = 300;

/// How often the numbers panel is refreshed outside scripts.
const NUMBERS_EVERY: Duration = Duration::from_millis(250);

/// Play position.
pub struct Time {
    /// Fractional frame (playback advances by wall time outside scripts).
    pub frame: f64,
    pub playing: bool,
    pub speed: f32,
    pub looping: bool,
    /// Advance by one frame per displayed frame instead of by wall time (every frame shown,
    /// however slow the renderer).
    pub every_frame: bool,
}

impl Time {
    pub fn index(&self) -> u32 {
        self.frame.max(0.0) as u32
    }

    /// Steps by `d` frames and pauses.
    pub fn step(&mut self, d: i64, frames: u32) {
        self.playing = false;
        let n = frames.max(1) as i64;
        let i = self.index() as i64 + d;
        self.frame = if self.looping { i.rem_euclid(n) } else { i.clamp(0, n - 1) } as f64;
    }

    pub fn seek(&mut self, index: u32) {
        self.frame = index as f64;
    }

    /// Moves on by `by` frames: wraps when looping, stops at the last frame otherwise.
    pub fn advance(&mut self, by: f64, frames: u32) {
        let n = frames.max(1) as f64;
        self.frame += by;
        if self.frame >= n {
            if self.looping {
                self.frame = self.frame.rem_euclid(n);
            } else {
                self.frame = n - 1.0;
                self.playing = false;
            }
        }
    }
}

/// One displayed frame, for the numbers panel.
#[derive(Clone)]
pub struct Sample {
    pub index: u32,
    /// Time since the previous displayed frame began (ms).
    pub period_ms: f64,
    /// The render's own wall time (ms); 0 when the frame was not re-rendered.
    pub render_ms: f64,
    pub passes_ms: Vec<(&'static str, f64)>,
    pub arm: &'static str,
    pub coverage: f64,
    pub tile_coverage: f64,
}

#[derive(Clone, Default)]
pub struct Stats {
    samples: VecDeque<Sample>,
    /// Every pass seen, in order of first appearance (plot colours).
    pub pass_names: Vec<&'static str>,
    /// Wall time of the last displayed frame after its render: UI, copy, egui, blit, present (ms).
    pub display_ms: f64,
}

impl Stats {
    fn push(&mut self, s: Sample) {
        for (n, _) in &s.passes_ms {
            if !self.pass_names.contains(n) {
                self.pass_names.push(n);
            }
        }
        if self.samples.len() == HISTORY {
            self.samples.pop_front();
        }
        self.samples.push_back(s);
    }
    pub fn samples(&self) -> impl Iterator<Item = &Sample> {
        self.samples.iter()
    }
    pub fn len(&self) -> usize {
        self.samples.len()
    }
    pub fn last(&self) -> Option<&Sample> {
        self.samples.back()
    }
    /// Mean time between displayed frames over the last 30.
    pub fn mean_period_ms(&self) -> Option<f64> {
        let recent: Vec<f64> = self.samples.iter().rev().take(30).map(|s| s.period_ms).filter(|p| *p > 0.0).collect();
        (!recent.is_empty()).then(|| recent.iter().sum::<f64>() / recent.len() as f64)
    }
}

/// What the viewer shows and how: everything the panels edit.
pub struct Model {
    /// The scene as given (built-in name or path) and its file.
    pub scene_arg: String,
    pub scene_path: Option<PathBuf>,
    /// The last good scene as loaded.
    pub base: Scene,
    /// Changes whenever `base`'s objects may have (a load or reload).
    scene_id: u64,
    pub values: SceneValues,
    pub options: Options,
    good_options: Options,
    pub camera: CameraControl,
    pub time: Time,
    pub view: View,
    pub overlay: bool,
    pub help: bool,
    pub stats: Stats,
    /// What the numbers panel shows: `stats` as of its last refresh (4 times a second, every
    /// frame in a script), so that the numbers can be read and an unchanged UI is not redrawn.
    pub numbers: Stats,
    numbers_at: Instant,
    /// A scene or settings error, shown until dismissed or fixed.
    pub error: Option<String>,
    /// Why the current view shows nothing (e.g. d_front with the naive method).
    pub view_note: Option<String>,
    /// The last screenshot or reload, for the files panel.
    pub last_note: Option<String>,
    pub open_path: String,
    pub size: [u32; 2],
    pub adapter: String,
    pub has_timestamps: bool,
    pub script_running: bool,
}

impl Model {
    pub fn frames(&self) -> u32 {
        self.base.timeline.frames
    }

    pub fn scene_label(&self) -> String {
        match &self.scene_path {
            Some(p) => format!("{} ({})", shown(&self.base.name), shown_path(p)),
            None => shown(&self.base.name).to_string(),
        }
    }

    /// The scene of this frame: the loaded one with the panel's values and the camera.
    fn frame_scene(&self) -> Scene {
        let mut s = self.values.apply(&self.base);
        s.camera = self.camera.camera.clone();
        s
    }
}

/// The file a scene argument names (a built-in's TOML file, or the path itself).
fn scene_file(arg: &str) -> Option<PathBuf> {
    builtin_path(arg).or_else(|| Path::new(arg).is_file().then(|| PathBuf::from(arg)))
}

struct Gpu {
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    device: wgpu::Device,
    queue: wgpu::Queue,
}

struct Open {
    window: Arc<Window>,
    gpu: Gpu,
    egui_state: egui_winit::State,
    egui_renderer: egui_wgpu::Renderer,
    presenter: Presenter,
    engine: Engine,
}

struct App {
    model: Model,
    open: Option<Open>,
    script: Option<Script>,
    watcher: Option<Watcher>,
    /// Set when the viewer must stop with an error.
    failure: Option<anyhow::Error>,
    /// When the last displayed frame began.
    last_start: Option<Instant>,
    /// What the last render was for (no re-render while it is unchanged and paused).
    last_key: Option<RenderKey>,
    /// Whether the last frame changed anything (keep rendering then).
    busy: bool,
    /// When egui wants the next repaint.
    repaint_at: Instant,
    /// Top-left pixel of the 3D view in the last displayed frame.
    view_origin: [u32; 2],
    /// What egui drew into the frame last (its shapes, the view's origin, the frame's size).
    last_ui: Option<(Vec<egui::epaint::ClippedShape>, [u32; 2], [u32; 2])>,
    /// Index of the last displayed frame.
    shown_index: u32,
    /// Wall times (the whole displayed frame) and render times of the frames the script
    /// displayed, ms (for its summary).
    script_times: Vec<(f64, f64)>,
    screenshot_dir: PathBuf,
}

#[derive(Clone, PartialEq)]
struct RenderKey {
    index: u32,
    scene_id: u64,
    camera: crepuscular::scene::Camera,
    values: SceneValues,
    options: Options,
}

pub fn run(args: ViewArgs) -> anyhow::Result<()> {
    let base = crate::scene_arg::resolve(&args.scene)?;
    let size = match args.size.as_deref() {
        None => super::DEFAULT_VIEW_SIZE,
        Some("scene") => base.camera.size,
        Some(s) => crate::render::parse_size(s)?,
    };
    let options = Options::of(&args.options.to_options(size, args.method.method()));
    let steps = match (&args.script, args.frames) {
        (Some(path), _) => {
            let text = std::fs::read_to_string(path).with_context(|| format!("reading script {}", shown_path(path)))?;
            let mut steps =
                script::parse(&text, Path::new("")).map_err(|e| anyhow!("script {}: {e}", shown_path(path)))?;
            // `--exit`: close the window once the script is done (was ignored with --script).
            if args.exit {
                steps.push(Step::Exit);
            }
            Some(steps)
        }
        (None, Some(n)) => {
            if n == 0 {
                anyhow::bail!("--frames must be at least 1");
            }
            Some(script::from_flags(n, args.overlay_at, args.screenshot.as_deref(), args.exit))
        }
        (None, None) => {
            if args.screenshot.is_some() || args.exit {
                anyhow::bail!("--screenshot and --exit belong to a scripted run: give --frames N too");
            }
            None
        }
    };
    if args.start >= base.timeline.frames {
        anyhow::bail!("--start {} is past the scene's last frame {}", args.start, base.timeline.frames - 1);
    }
    let scripted = steps.is_some();
    let model = Model {
        scene_arg: args.scene.clone(),
        scene_path: scene_file(&args.scene),
        values: SceneValues::of(&base),
        camera: CameraControl::new(&base.camera),
        base,
        scene_id: 0,
        options,
        good_options: options,
        time: Time { frame: args.start as f64, playing: true, speed: 1.0, looping: !scripted, every_frame: false },
        view: args.view,
        overlay: false,
        help: false,
        stats: Stats::default(),
        numbers: Stats::default(),
        numbers_at: Instant::now(),
        error: None,
        view_note: None,
        last_note: None,
        open_path: String::new(),
        size,
        adapter: String::new(),
        has_timestamps: false,
        script_running: scripted,
    };
    let event_loop = EventLoop::new().map_err(|e| {
        anyhow!(
            "cannot open a window: {e} (is there a display? set DISPLAY, or run headless under \
             `xvfb-run -a crepuscular view …`; the `render` command needs no display)"
        )
    })?;
    let watcher = model.scene_path.as_deref().map(Watcher::new);
    let mut app = App {
        model,
        open: None,
        script: steps.map(Script::new),
        watcher,
        failure: None,
        last_start: None,
        last_key: None,
        busy: true,
        repaint_at: Instant::now(),
        view_origin: [0, 0],
        last_ui: None,
        shown_index: args.start,
        script_times: Vec::new(),
        screenshot_dir: args.screenshot_dir.clone(),
    };
    event_loop.run_app(&mut app).context("running the window's event loop")?;
    match app.failure {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// Width of the side panels and height of the time bar around the 3D view (px).
const AROUND_VIEW: [u32; 2] = [2 * ui::PANEL_WIDTH as u32 + 24, 80];

/// Inner size of the window for a 3D view of `size`: room for the two side panels and the
/// time bar.
fn window_size(size: [u32; 2]) -> [u32; 2] {
    [(size[0] + AROUND_VIEW[0]).max(960), (size[1] + AROUND_VIEW[1]).max(560)]
}

/// The window for a view of `size` must fit in one texture of the adapter (`max` a side):
/// the surface, and the frame it is drawn into, are the window's size.
fn check_window_size(size: [u32; 2], max: u32, adapter: &str) -> Result<(), BadInput> {
    let [w, h] = window_size(size);
    if w <= max && h <= max {
        return Ok(());
    }
    Err(BadInput(format!(
        "--size {}x{}: the viewer's window would be {w}x{h} (the view and {} px of panels beside it, {} px of \
         time bar below), larger than this adapter's max_texture_dimension_2d {max} ({adapter}); the largest view \
         that fits is {}x{} (`crepuscular render` takes the size alone)",
        size[0],
        size[1],
        AROUND_VIEW[0],
        AROUND_VIEW[1],
        max.saturating_sub(AROUND_VIEW[0]),
        max.saturating_sub(AROUND_VIEW[1]),
    )))
}

/// The surface's size for a window whose inner size is `inner`: the window system may make it
/// other than asked (or the user larger), but a surface is at most `max` a side (wgpu panics
/// past the device's limit), so it is clamped there.
fn surface_size(inner: winit::dpi::PhysicalSize<u32>, max: u32) -> [u32; 2] {
    [inner.width.clamp(1, max), inner.height.clamp(1, max)]
}

impl App {
    fn fail(&mut self, event_loop: &ActiveEventLoop, e: anyhow::Error) {
        if self.failure.is_none() {
            self.failure = Some(e);
        }
        event_loop.exit();
    }

    fn title(&self) -> String {
        format!("crepuscular — {} — {}", self.model.base.name, self.model.good_options.method.name())
    }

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
            ..Default::default()
        }))
        .map_err(|e| {
            anyhow!(
                "no GPU adapter can draw into this window: {e} (install a Vulkan driver, e.g. Mesa's \
                 lavapipe: apt-get install mesa-vulkan-drivers)"
            )
        })?;
        let (device, queue) = pollster::block_on(adapter.request_device(&super::engine::device_descriptor(&adapter)))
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
            color_space: Default::default(),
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

    /// Loads `arg` (a built-in name or a file). `reload`: the same file again (a moved camera
    /// stays). On an error the last good scene keeps running and the error is shown.
    fn load(&mut self, arg: &str, reload: bool) {
        let result = (|| -> Result<Scene, String> {
            let scene = crate::scene_arg::resolve(arg).map_err(|e| error_message(&e))?;
            if let Some(open) = &mut self.open {
                let values = SceneValues::of(&scene);
                let mut s = values.apply(&scene);
                s.camera = if reload { self.model.camera.camera.clone() } else { scene.camera.clone() };
                let options = self.model.good_options.render_options(self.model.size);
                open.engine.prepare(&s, self.model.scene_id + 1, options)?;
            }
            Ok(scene)
        })();
        let what = if reload { "reload" } else { "open" };
        match result {
            Ok(scene) => {
                let m = &mut self.model;
                m.scene_id += 1;
                m.values = SceneValues::of(&scene);
                m.camera.set_scene_camera(&scene.camera, !reload);
                if !reload || m.time.index() >= scene.timeline.frames {
                    m.time.seek(0);
                }
                m.base = scene;
                m.scene_arg = arg.to_string();
                m.scene_path = scene_file(arg);
                m.error = None;
                m.last_note = Some(format!("{what}: {}", m.scene_label()));
                note!("view: {what} {}", m.scene_label());
                self.watcher = m.scene_path.as_deref().map(Watcher::new);
                self.busy = true;
                if let Some(open) = &self.open {
                    open.window.set_title(&self.title());
                }
            }
            Err(e) => {
                let message = format!(
                    "{what} of {} failed, still showing the last good scene ({}): {e}",
                    shown(arg),
                    shown(&self.model.base.name)
                );
                note!("view: {message}");
                self.model.error = Some(message);
            }
        }
    }

    fn reload(&mut self) {
        let arg = self.model.scene_arg.clone();
        self.load(&arg, true);
    }

    /// The watched scene file has disappeared: said in the window and on stderr (it used to
    /// go unsaid); the scene stays, and the file is reloaded if it comes back.
    fn scene_file_gone(&mut self) {
        let Some(path) = self.watcher.as_ref().map(|w| w.path().to_path_buf()) else { return };
        let message = format!(
            "scene file {} is gone (deleted or moved): still showing the last loaded scene ({}); it is \
             reloaded if the file comes back",
            shown_path(&path),
            shown(&self.model.base.name)
        );
        note!("view: {message}");
        self.model.error = Some(message);
        self.busy = true;
    }

    /// A script's setting refused before it reaches the panel: said as the renderer's refusals are.
    fn refuse_setting(&mut self, why: String) {
        let message = format!("settings not applied (kept the previous ones): {why}");
        note!("view: {message}");
        self.model.error = Some(message);
    }

    /// Writes a screenshot of the last displayed frame (and the radiance as PFM if `hdr`).
    fn screenshot(&mut self, png: Option<PathBuf>, hdr: Option<PathBuf>) -> Result<(), String> {
        let Some(open) = &self.open else { return Err("no window".into()) };
        let frame = &open.presenter.frame;
        let [w, h] = self.model.size;
        let [x, y] = self.view_origin;
        if let Some(path) = png {
            super::screenshot::window_png(&open.engine, frame, &path)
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
            super::screenshot::radiance_pfm(&open.engine, &path)
                .map_err(|e| format!("radiance {}: {e}", shown_path(&path)))?;
            note!("view: radiance {} ({w}x{h}, frame {})", shown_path(&path), self.shown_index);
        }
        Ok(())
    }

    fn interactive_screenshot(&mut self, hdr: bool) {
        let (name, index) = (self.model.base.name.clone(), self.shown_index);
        let png = super::screenshot::next_path(&self.screenshot_dir, &name, index, "png");
        let pfm = hdr.then(|| super::screenshot::next_path(&self.screenshot_dir, &name, index, "pfm"));
        if let Err(e) = self.screenshot(Some(png), pfm) {
            note!("view: {e}");
            self.model.error = Some(e);
        }
    }

    /// Carries out script steps until one displays a frame; `None`: nothing to display
    /// (exiting). `Some(advance)` otherwise.
    fn run_script(&mut self, event_loop: &ActiveEventLoop) -> Option<bool> {
        loop {
            let Some(script) = &mut self.script else { return Some(false) };
            let next = match script.next() {
                Ok(n) => n,
                Err(e) => {
                    self.fail(event_loop, anyhow!(e));
                    return None;
                }
            };
            match next {
                Next::Display { advance } => return Some(advance),
                Next::Done => {
                    self.script_summary();
                    self.script = None;
                    self.model.script_running = false;
                    self.model.time.looping = true;
                    return Some(false);
                }
                Next::Do(step) => {
                    let result = match step {
                        Step::Frames(_) | Step::WaitFor(_) => unreachable!("handled by the script"),
                        Step::Play(p) => {
                            self.model.time.playing = p;
                            Ok(())
                        }
                        Step::ToggleOverlay => {
                            self.model.overlay = !self.model.overlay;
                            Ok(())
                        }
                        Step::Overlay(on) => {
                            self.model.overlay = on;
                            Ok(())
                        }
                        Step::View(v) => {
                            self.model.view = v;
                            Ok(())
                        }
                        Step::Help(on) => {
                            self.model.help = on;
                            Ok(())
                        }
                        Step::Set(setting) => {
                            let checked = match setting {
                                Setting::Exposure(x) => super::settings::check_exposure(x),
                                Setting::MarchStep(x) => super::settings::check_march_step(x),
                                _ => Ok(()),
                            };
                            if let Err(why) = checked {
                                self.refuse_setting(why);
                                continue;
                            }
                            let (o, v) = (&mut self.model.options, &mut self.model.values);
                            match setting {
                                Setting::Method(x) => o.method = x,
                                Setting::Base(x) => o.base = x,
                                Setting::Mask(x) => o.mask = x,
                                Setting::Reuse(x) => o.reuse = x,
                                Setting::ScatterScale(x) => o.scatter_scale = x,
                                Setting::Precision(x) => o.precision = x,
                                Setting::MaskedPass(x) => o.masked_pass = x,
                                Setting::Fallback(x) => o.fallback = x,
                                Setting::Exposure(x) => v.exposure = x,
                                Setting::MarchStep(x) => v.march_step = x,
                            }
                            Ok(())
                        }
                        Step::Screenshot(p) => self.screenshot(Some(p), None),
                        Step::Hdr(p) => self.screenshot(None, Some(p)),
                        Step::Open(p) => {
                            self.load(&p.to_string_lossy(), false);
                            Ok(())
                        }
                        Step::Reload => {
                            self.reload();
                            Ok(())
                        }
                        Step::Exit => {
                            self.script_summary();
                            event_loop.exit();
                            return None;
                        }
                    };
                    if let Err(e) = result {
                        self.fail(event_loop, anyhow!(e));
                        return None;
                    }
                }
            }
        }
    }

    fn script_summary(&mut self) {
        // The first frame builds pipelines: left out of the means.
        let t = self.script_times.get(1..).unwrap_or(&[]);
        if t.is_empty() {
            return;
        }
        let n = t.len() as f64;
        let frame = t.iter().map(|x| x.0).sum::<f64>() / n;
        let render = t.iter().map(|x| x.1).sum::<f64>() / n;
        let (frame_median, _) = crate::render::median_p95(&t.iter().map(|x| x.0).collect::<Vec<_>>());
        let (render_median, _) = crate::render::median_p95(&t.iter().map(|x| x.1).collect::<Vec<_>>());
        note!(
            "view: script displayed {} frames; frames after the first: mean frame time {frame:.2} ms ({:.1} fps), \
             of which render {render:.2} ms and display + UI {:.2} ms; median frame time {frame_median:.2} ms, \
             median render {render_median:.2} ms",
            self.script_times.len(),
            1000.0 / frame,
            frame - render
        );
        self.script_times.clear();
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
            open.engine.prepare(&scene, m.scene_id, m.options.render_options(m.size))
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

    fn frame(&mut self, event_loop: &ActiveEventLoop) {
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
        for (id, deltas) in &full.textures_delta.set {
            for delta in deltas {
                open.egui_renderer.update_texture(&gpu.device, &gpu.queue, *id, delta);
            }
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
            gpu.queue.present(t);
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

#[cfg(test)]
mod tests {
    use super::Time;

    fn time(looping: bool) -> Time {
        Time { frame: 0.0, playing: true, speed: 1.0, looping, every_frame: false }
    }

    #[test]
    fn time_loops_or_stops_at_the_end() {
        let mut t = time(true);
        t.advance(12.5, 10);
        assert_eq!(t.index(), 2);
        assert!(t.playing);
        let mut t = time(false);
        t.advance(12.5, 10);
        assert_eq!((t.index(), t.playing), (9, false));
    }

    #[test]
    fn stepping_pauses_and_wraps_only_when_looping() {
        let mut t = time(true);
        t.step(-1, 10);
        assert_eq!((t.index(), t.playing), (9, false));
        let mut t = time(false);
        t.step(-1, 10);
        assert_eq!(t.index(), 0);
        t.seek(9);
        t.step(1, 10);
        assert_eq!(t.index(), 9);
    }
}
