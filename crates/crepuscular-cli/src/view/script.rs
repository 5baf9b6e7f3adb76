//! Scripted runs (for tests and figures): a list of steps the viewer carries out one displayed
//! frame at a time. While a script runs the frame index advances by exactly one per displayed
//! frame (not by wall time), so a run is deterministic and can be compared with
//! `crepuscular render` of the same frames.
//!
//! No paper: command-line plumbing.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};

use crepuscular::renderer::{Base, MaskedPass, Method};
use crepuscular::{MaskKind, Precision};

use super::View;

pub const HELP: &str = "\
Script lines (one per line; `#` starts a comment):
  frames N            display N frames, the frame index advancing by one per frame (while playing)
  play | pause        start or stop the frame index advancing
  toggle overlay      turn the mask overlay on or off
  overlay on|off      set the mask overlay
  view NAME           final, scattering, d-front, d-back or shadow-map
  help on|off         show or hide the keyboard help overlay (it fades in: visible from the
                      second frame displayed after `help on`)
  screenshot PATH     write a PNG of the whole window as last displayed (before any `frames`,
                      one frame is displayed first, the index not advancing)
  hdr PATH            write the last frame's linear radiance as PFM (likewise)
  open PATH           load another scene file (as if dropped on the window)
  set NAME VALUE      a setting, as in the panel: method naive|hybrid|adaptive|analytic, base hybrid|analytic,
                      mask exact|thesis,
                      reuse N|inf, scatter-scale N, precision auto|coarse|runs|fine,
                      masked-pass tiles|stencil, fallback C, exposure X (1e-6 to 1e6),
                      march-step M (0.005 to 10 m) (one out of range or that the renderer
                      refuses is reported and the previous one kept)
  reload              reload the scene file now
  wait-for PATH       keep displaying the same frame until PATH exists (at most 60 s)
  exit                close the window (exit status 0 unless a step failed); `--exit` adds
                      one at the end of the script
The window reports each screenshot on stderr with where the 3D view is in it.";

/// A setting a script changes (applied from the next frame, checked as the panel's are).
#[derive(Clone, Debug, PartialEq)]
pub enum Setting {
    Method(Method),
    Base(Base),
    Mask(MaskKind),
    Reuse(Option<u32>),
    ScatterScale(u32),
    Precision(Option<Precision>),
    MaskedPass(MaskedPass),
    Fallback(f64),
    Exposure(f32),
    MarchStep(f32),
}

fn setting(rest: &str, line: usize) -> Result<Setting, String> {
    let (name, value) = rest.split_once(char::is_whitespace).map(|(a, b)| (a, b.trim())).unwrap_or((rest, ""));
    let bad = || format!("line {line}: bad value `{value}` for `set {name}`");
    let number = |v: &str| v.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(bad);
    Ok(match name {
        "method" => Setting::Method(match value {
            "naive" => Method::Naive,
            "hybrid" => Method::Hybrid,
            "adaptive" => Method::Adaptive,
            "raymarch" => Method::Raymarch,
            "froxel" => Method::Froxel,
            "analytic" => Method::Analytic,
            _ => return Err(bad()),
        }),
        "base" => Setting::Base(match value {
            "hybrid" => Base::Hybrid,
            "analytic" => Base::Analytic,
            _ => return Err(bad()),
        }),
        "mask" => Setting::Mask(match value {
            "exact" => MaskKind::Exact,
            "thesis" => MaskKind::Thesis,
            _ => return Err(bad()),
        }),
        "reuse" => Setting::Reuse(if value == "inf" { None } else { Some(value.parse().map_err(|_| bad())?) }),
        "scatter-scale" => Setting::ScatterScale(value.parse().map_err(|_| bad())?),
        "precision" => Setting::Precision(match value {
            "auto" => None,
            _ => Some(Precision::ALL.into_iter().find(|p| p.name() == value).ok_or_else(bad)?),
        }),
        "masked-pass" => Setting::MaskedPass(match value {
            "tiles" => MaskedPass::Tiles,
            "stencil" => MaskedPass::Stencil,
            _ => return Err(bad()),
        }),
        "fallback" => Setting::Fallback(number(value)?),
        "exposure" => Setting::Exposure(number(value)? as f32),
        "march-step" => Setting::MarchStep(number(value)? as f32),
        _ => return Err(format!("line {line}: unknown setting `{name}`")),
    })
}

#[derive(Clone, Debug, PartialEq)]
pub enum Step {
    Set(Setting),
    Frames(u32),
    Play(bool),
    ToggleOverlay,
    Overlay(bool),
    View(View),
    Help(bool),
    Screenshot(PathBuf),
    Hdr(PathBuf),
    Open(PathBuf),
    Reload,
    WaitFor(PathBuf),
    Exit,
}

fn on_off(word: &str, line: usize) -> Result<bool, String> {
    match word {
        "on" => Ok(true),
        "off" => Ok(false),
        _ => Err(format!("line {line}: expected `on` or `off`, got `{word}`")),
    }
}

/// Parses a script; relative paths are joined to `base` (the viewer passes the working directory).
pub fn parse(text: &str, base: &Path) -> Result<Vec<Step>, String> {
    let mut steps = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let n = i + 1;
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let (word, rest) = line.split_once(char::is_whitespace).map(|(a, b)| (a, b.trim())).unwrap_or((line, ""));
        let path = |what: &str| -> Result<PathBuf, String> {
            if rest.is_empty() {
                return Err(format!("line {n}: `{what}` needs a path"));
            }
            Ok(base.join(rest))
        };
        let step = match word {
            "frames" => match rest.parse::<u32>() {
                Ok(k) if k >= 1 => Step::Frames(k),
                _ => return Err(format!("line {n}: `frames` needs a whole number ≥ 1, got `{rest}`")),
            },
            "play" => Step::Play(true),
            "pause" => Step::Play(false),
            "toggle" if rest == "overlay" => Step::ToggleOverlay,
            "overlay" => Step::Overlay(on_off(rest, n)?),
            "help" => Step::Help(on_off(rest, n)?),
            "view" => Step::View(View::parse(rest).ok_or_else(|| {
                let names: Vec<_> = View::ALL.iter().map(|v| v.name()).collect();
                format!("line {n}: unknown view `{rest}` (one of {})", names.join(", "))
            })?),
            "screenshot" => Step::Screenshot(path("screenshot")?),
            "hdr" => Step::Hdr(path("hdr")?),
            "open" => Step::Open(path("open")?),
            "set" => Step::Set(setting(rest, n)?),
            "reload" => Step::Reload,
            "wait-for" => Step::WaitFor(path("wait-for")?),
            "exit" => Step::Exit,
            _ => return Err(format!("line {n}: unknown step `{line}` (see `crepuscular view --help-script`)")),
        };
        steps.push(step);
    }
    Ok(steps)
}

/// The script of `--frames N [--overlay-at K] [--screenshot PATH] [--exit]`.
pub fn from_flags(frames: u32, overlay_at: Option<u32>, screenshot: Option<&Path>, exit: bool) -> Vec<Step> {
    let mut steps = Vec::new();
    match overlay_at {
        Some(k) if k < frames => {
            if k > 0 {
                steps.push(Step::Frames(k));
            }
            steps.push(Step::ToggleOverlay);
            steps.push(Step::Frames(frames - k));
        }
        _ => steps.push(Step::Frames(frames)),
    }
    if let Some(p) = screenshot {
        steps.push(Step::Screenshot(p.to_path_buf()));
    }
    if exit {
        steps.push(Step::Exit);
    }
    steps
}

/// A script being carried out.
pub struct Script {
    steps: VecDeque<Step>,
    /// Frames still to display for the current `frames` step.
    frames_left: u32,
    /// When the current `wait-for` began.
    waiting_since: Option<std::time::Instant>,
    /// Whether a frame has been displayed (a screenshot before any shows the first one).
    displayed: bool,
}

/// What the viewer must do before displaying the next frame.
pub enum Next {
    /// Carry out this step, then ask again.
    Do(Step),
    /// Display one frame (advancing the index if `advance`).
    Display { advance: bool },
    /// The script is over: back to interactive use.
    Done,
}

/// Longest `wait-for`.
pub const WAIT_LIMIT: std::time::Duration = std::time::Duration::from_secs(60);

impl Script {
    pub fn new(steps: Vec<Step>) -> Self {
        Self { steps: steps.into(), frames_left: 0, waiting_since: None, displayed: false }
    }

    /// The next thing to do; `Err` when a `wait-for` timed out.
    pub fn next(&mut self) -> Result<Next, String> {
        let next = self.step()?;
        if let Next::Display { .. } = next {
            self.displayed = true;
        }
        Ok(next)
    }

    fn step(&mut self) -> Result<Next, String> {
        if self.frames_left > 0 {
            self.frames_left -= 1;
            return Ok(Next::Display { advance: true });
        }
        match self.steps.front() {
            None => Ok(Next::Done),
            Some(Step::Frames(n)) => {
                self.frames_left = n - 1;
                self.steps.pop_front();
                Ok(Next::Display { advance: true })
            }
            Some(Step::WaitFor(p)) => {
                if p.exists() {
                    self.waiting_since = None;
                    self.steps.pop_front();
                    return self.step();
                }
                let since = *self.waiting_since.get_or_insert_with(std::time::Instant::now);
                if since.elapsed() > WAIT_LIMIT {
                    return Err(format!("script: `wait-for {}` waited over {} s", p.display(), WAIT_LIMIT.as_secs()));
                }
                std::thread::sleep(std::time::Duration::from_millis(20));
                Ok(Next::Display { advance: false })
            }
            // Nothing drawn yet: the window's frame is blank and the view has no place.
            Some(Step::Screenshot(_) | Step::Hdr(_)) if !self.displayed => Ok(Next::Display { advance: false }),
            Some(_) => Ok(Next::Do(self.steps.pop_front().expect("front exists"))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scripts_parse_with_line_numbers_in_errors() {
        let base = Path::new("/tmp/x");
        let steps =
            parse("# a test\nframes 5\ntoggle overlay\nview d-front\nscreenshot out.png # here\nreload\nexit\n", base)
                .unwrap();
        assert_eq!(
            steps,
            vec![
                Step::Frames(5),
                Step::ToggleOverlay,
                Step::View(View::DFront),
                Step::Screenshot(base.join("out.png")),
                Step::Reload,
                Step::Exit
            ]
        );
        assert!(parse("frames 0", base).unwrap_err().contains("line 1"));
        assert!(parse("\nfly away", base).unwrap_err().contains("line 2"));
        assert!(parse("view sideways", base).unwrap_err().contains("shadow-map"));
        assert!(parse("screenshot", base).unwrap_err().contains("needs a path"));
        assert_eq!(
            parse("set method hybrid\nset reuse inf\nset scatter-scale 3\nset precision runs", base).unwrap(),
            vec![
                Step::Set(Setting::Method(Method::Hybrid)),
                Step::Set(Setting::Reuse(None)),
                // Not refused here: the viewer checks it as it would the panel's value.
                Step::Set(Setting::ScatterScale(3)),
                Step::Set(Setting::Precision(Some(Precision::Runs))),
            ]
        );
        assert!(parse("set exposure lots", base).unwrap_err().contains("bad value"));
        assert!(parse("set colour red", base).unwrap_err().contains("unknown setting"));
    }

    #[test]
    fn flags_become_a_script_that_displays_exactly_n_frames() {
        let steps = from_flags(6, Some(4), Some(Path::new("s.png")), true);
        assert_eq!(
            steps,
            vec![Step::Frames(4), Step::ToggleOverlay, Step::Frames(2), Step::Screenshot("s.png".into()), Step::Exit]
        );
        let mut s = Script::new(steps);
        let mut displayed = 0;
        let mut overlay_after = None;
        loop {
            match s.next().unwrap() {
                Next::Display { advance } => {
                    assert!(advance);
                    displayed += 1
                }
                Next::Do(Step::ToggleOverlay) => overlay_after = Some(displayed),
                Next::Do(Step::Exit) => break,
                Next::Do(_) => {}
                Next::Done => panic!("exit comes first"),
            }
        }
        assert_eq!((displayed, overlay_after), (6, Some(4)));
    }

    #[test]
    fn a_screenshot_before_any_frame_displays_one_first() {
        let mut s = Script::new(vec![Step::Screenshot("a.png".into()), Step::Frames(1), Step::Hdr("b.pfm".into())]);
        assert!(matches!(s.next(), Ok(Next::Display { advance: false })));
        assert!(matches!(s.next(), Ok(Next::Do(Step::Screenshot(_)))));
        assert!(matches!(s.next(), Ok(Next::Display { advance: true })));
        assert!(matches!(s.next(), Ok(Next::Do(Step::Hdr(_)))));
        assert!(matches!(s.next(), Ok(Next::Done)));
    }
}
