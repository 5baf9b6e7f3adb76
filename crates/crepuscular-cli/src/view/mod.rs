//! `crepuscular view`: an interactive window on the renderer (issue 12).
//!
//! - [`app`]: the window, the event loop and one displayed frame (UI → settings → render →
//!   display → present).
//! - [`engine`]: the only module that talks to the renderer, so that it can move to the
//!   engine-facing core API in one place.
//! - [`present`]: the offscreen window frame and its blit to the swapchain (a screenshot reads
//!   back exactly what is shown).
//! - [`camera`]: orbit, pan, zoom and fly controls.
//! - [`settings`]: the settings panel's values and how they become a scene and render options.
//! - [`ui`]: the egui panels, the pass-time plot and the help overlay.
//! - [`script`]: scripted runs for tests (`--frames N --screenshot PATH --exit`, `--script FILE`).
//! - [`screenshot`]: PNG (and PFM) files of what is shown.
//! - [`watch`]: polling the scene file's modification time.
//!
//! No paper: command-line plumbing.

mod app;
mod camera;
mod engine;
mod present;
mod screenshot;
mod script;
mod settings;
mod ui;
mod watch;

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use crepuscular::scene::builtin::DEFAULT_SCENE;

use crate::render_options::{MethodArg, RenderOptionArgs};

/// Default size of the 3D view: the render command's default.
pub const DEFAULT_VIEW_SIZE: [u32; 2] = crate::render::DEFAULT_SIZE;

/// What the 3D view shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Default)]
pub enum View {
    /// The final, tone-mapped image.
    #[default]
    Final,
    /// In-scattered light alone (Lsctr, tone-mapped).
    Scattering,
    /// Distance to the first shadow boundary along each ray (false colour).
    DFront,
    /// Distance to the last shadow boundary along each ray (false colour).
    DBack,
    /// The light's shadow map (first face), false colour.
    ShadowMap,
}

impl View {
    pub const ALL: [View; 5] = [View::Final, View::Scattering, View::DFront, View::DBack, View::ShadowMap];

    pub fn label(self) -> &'static str {
        match self {
            View::Final => "final image",
            View::Scattering => "in-scattering alone",
            View::DFront => "d_front",
            View::DBack => "d_back",
            View::ShadowMap => "shadow map",
        }
    }

    /// The name used on the command line and in scripts.
    pub fn name(self) -> &'static str {
        match self {
            View::Final => "final",
            View::Scattering => "scattering",
            View::DFront => "d-front",
            View::DBack => "d-back",
            View::ShadowMap => "shadow-map",
        }
    }

    pub fn parse(s: &str) -> Option<View> {
        View::ALL.into_iter().find(|v| v.name() == s)
    }
}

#[derive(Args)]
pub struct ViewArgs {
    /// Built-in scene name (see `crepuscular scenes`) or path to a scene TOML file (watched and
    /// reloaded when it changes; a scene file can also be dropped onto the window).
    #[arg(long, default_value = DEFAULT_SCENE)]
    pub scene: String,
    /// How in-scattering is computed: naive (ray march every pixel over [0, ds]), hybrid (shadow
    /// volumes bound the march, analytic airlight elsewhere; Wyman & Ramsey 2008), adaptive (its
    /// --base method on the pixels a temporal mask selects, last frame's scattering elsewhere;
    /// the thesis), raymarch (Bevy's: --raymarch-steps samples per ray), froxel (the engines'
    /// grid), analytic (exact over the shadow map, no march step). Changeable in the window.
    #[arg(long, default_value = "adaptive", value_parser = MethodArg::parser())]
    pub method: MethodArg,
    /// Size of the 3D view WIDTHxHEIGHT (default 480x270; the scene's own size with `scene`).
    #[arg(long, allow_hyphen_values = true)]
    pub size: Option<String>,
    #[command(flatten)]
    pub options: RenderOptionArgs,
    /// Anti-aliasing: K×K surface samples per pixel (1 to 8; 1: off), the in-scattering averaged
    /// over each depth edge's pixel area (as `render --aa`). Changeable in the window.
    #[arg(long, default_value_t = 1, value_name = "K", allow_negative_numbers = true)]
    pub aa: u32,
    /// First frame index shown.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub start: u32,
    /// What the 3D view shows at start.
    #[arg(long, value_enum, default_value = "final")]
    pub view: View,
    /// Scripted run: display this many frames (the frame index advances by one per displayed
    /// frame, not by wall time), then take the --screenshot and --exit if given.
    #[arg(long, allow_negative_numbers = true)]
    pub frames: Option<u32>,
    /// Scripted run: turn the mask overlay on after this many displayed frames.
    #[arg(long, requires = "frames", allow_negative_numbers = true)]
    pub overlay_at: Option<u32>,
    /// Scripted run: write a PNG of the whole window after the --frames.
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// Scripted run: close the window at the end of the script.
    #[arg(long)]
    pub exit: bool,
    /// Scripted run from a file of lines such as `frames 5`, `toggle overlay`,
    /// `screenshot out.png`, `reload`, `exit` (see `crepuscular view --help-script`).
    #[arg(long, conflicts_with_all = ["frames", "screenshot"])]
    pub script: Option<PathBuf>,
    /// Print the script language and exit.
    #[arg(long)]
    pub help_script: bool,
    /// Directory for interactive screenshots (F12 / P).
    #[arg(long, default_value = ".")]
    pub screenshot_dir: PathBuf,
}

pub fn run(args: ViewArgs) -> anyhow::Result<()> {
    if args.help_script {
        out!("{}", script::HELP)?;
        return Ok(());
    }
    app::run(args)
}
