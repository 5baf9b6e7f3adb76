//! Scripted runs: a script's steps carried out until one displays a frame (settings, views,
//! screenshots, scene loads, exit), and the summary of the frame times it displayed.
//!
//! No paper: command-line plumbing.

use anyhow::anyhow;
use winit::event_loop::ActiveEventLoop;

use super::App;
use crate::view::script::{Next, Setting, Step};

impl App {
    /// A script's setting refused before it reaches the panel: said as the renderer's refusals are.
    fn refuse_setting(&mut self, why: String) {
        let message = format!("settings not applied (kept the previous ones): {why}");
        note!("view: {message}");
        self.model.error = Some(message);
    }

    /// Carries out script steps until one displays a frame; `None`: nothing to display
    /// (exiting). `Some(advance)` otherwise.
    pub(super) fn run_script(&mut self, event_loop: &ActiveEventLoop) -> Option<bool> {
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
                                Setting::Exposure(x) => crate::view::settings::check_exposure(x),
                                Setting::MarchStep(x) => crate::view::settings::check_march_step(x),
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
}
