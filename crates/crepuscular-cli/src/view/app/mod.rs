//! The window and its event loop. One displayed frame: the UI runs (and edits the [`Model`]),
//! settings are applied, the scene is rendered for the frame index, the chosen view is put into
//! the offscreen frame, egui draws over it, and the frame is blitted to the swapchain.
//!
//! The window renders continuously while playing, while a script runs and while anything
//! changes; otherwise it waits for input (waking every half second to look at the scene file).
//!
//! No paper: command-line plumbing.
//!
//! This module holds the state: the play position, the frame statistics, the [`Model`] the UI
//! edits, the window's [`App`], and [`run`], which builds them and runs the event loop.
//!
//! - [`events`]: the event loop's handler: opening the window, its events, polling the scene
//!   file.
//! - [`loading`]: opening and reloading scenes (a failed load keeps the last good scene).
//! - [`scripted`]: scripted runs: carrying out a script's steps and summing up its frame times.
//! - [`frame`]: one displayed frame (options applied, render, UI, display, present) and
//!   screenshots of it.

mod events;
mod frame;
mod loading;
mod scripted;

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{anyhow, Context as _};
use crepuscular::scene::builtin::builtin_path;
use crepuscular::scene::Scene;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::window::Window;

use super::camera::CameraControl;
use super::engine::Engine;
use super::present::Presenter;
use super::script::{self, Script, Step};
use super::settings::{Options, SceneValues};
use super::ui;
use super::watch::Watcher;
use super::{View, ViewArgs};
use crate::console::{shown, shown_path, BadInput};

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
    let options = Options::of(&args.options.to_options(size, args.method.method()), args.aa);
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
}

#[cfg(test)]
mod tests;
