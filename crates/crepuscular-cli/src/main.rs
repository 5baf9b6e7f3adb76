//! `crepuscular`: headless renderer of volumetric shadows. Parses the command line and hands
//! over to one module per subcommand.
//!
//! No paper: command-line plumbing.

#[macro_use]
mod console;
mod bench;
mod export;
mod hdr;
mod interrupt;
mod output;
mod render;
mod render_options;
mod scene_arg;
mod scenes;
mod view;

use clap::{Parser, Subcommand};

/// Real-time volumetric shadows (god rays) in participating media, on any wgpu adapter.
#[derive(Parser)]
#[command(name = "crepuscular", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Render an animation to PNG frames (and optionally linear PFM) with per-frame statistics.
    Render(render::RenderArgs),
    /// Benchmark scenes × methods × scatter scales: bench.json, bench.md (Table 6.1) and a chart.
    Bench(bench::BenchArgs),
    /// List the built-in scenes.
    Scenes,
    /// Write one frame's geometry as world-space OBJ files plus scene.json.
    Export(export::ExportArgs),
    /// Open an interactive window on a scene: camera, time, settings, views, numbers.
    View(view::ViewArgs),
}

fn main() {
    // No subcommand: `render` with its defaults.
    let command = Cli::parse().command.or_else(|| Cli::parse_from(["crepuscular", "render"]).command);
    let result = match command.expect("`render` parses with its defaults") {
        Command::Render(args) => render::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Scenes => scenes::run(),
        Command::Export(args) => export::run(args),
        Command::View(args) => view::run(args),
    };
    if let Err(e) = result {
        // The reader of stdout stopped reading (`crepuscular scenes | head -1`): not a failure.
        if e.downcast_ref::<console::ReaderGone>().is_some() {
            std::process::exit(0);
        }
        // SIGINT/SIGTERM: the run stopped cleanly and said so; the shell's status for the signal.
        if let Some(interrupted) = e.downcast_ref::<interrupt::Interrupted>() {
            note!("{}", console::error_message(&e));
            std::process::exit(interrupted.exit_code());
        }
        note!("error: {}", console::error_message(&e));
        std::process::exit(if e.downcast_ref::<console::BadInput>().is_some() { 2 } else { 1 });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `crepuscular` alone is `render` with its defaults, and those are the library's
    /// (`RenderOptions::new`): one set of defaults for both.
    #[test]
    fn render_without_arguments_takes_the_library_defaults() {
        let Some(Command::Render(args)) = Cli::parse_from(["crepuscular", "render"]).command else {
            panic!("`render` did not parse as render");
        };
        assert_eq!((args.scene.as_str(), args.start, args.frames), ("dragon", 0, None));
        let method = args.method.method();
        assert_eq!(method, crepuscular::options::DEFAULT_METHOD);
        let size = render::DEFAULT_SIZE;
        assert_eq!(args.options.to_options(size, method), crepuscular::RenderOptions::new(size, method));
        // And `view` shares the flags, with its own method default.
        let Some(Command::View(view)) = Cli::parse_from(["crepuscular", "view"]).command else {
            panic!("`view` did not parse as view");
        };
        assert_eq!(view.method.method(), crepuscular::options::DEFAULT_METHOD);
        let options = view.options.to_options(size, crepuscular::Method::Adaptive);
        assert_eq!(options, crepuscular::RenderOptions::new(size, crepuscular::Method::Adaptive));
    }
}
