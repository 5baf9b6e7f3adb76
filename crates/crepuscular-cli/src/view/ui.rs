//! The egui panels: settings (left), numbers and the pass-time plot (right), time (bottom),
//! errors (top, only when there is one), the keyboard help overlay, and the keys themselves.
//! The 3D view is not drawn by egui: the central panel only reserves its rectangle (and takes
//! the camera's drags and wheel there); the image is copied into that rectangle of the frame.
//!
//! No paper: command-line plumbing.

use std::path::PathBuf;

use crepuscular::renderer::{Base, MaskedPass, Method, ShadowFilter};
use crepuscular::{MaskKind, Precision};
use egui::{Color32, Key, PointerButton, RichText, Sense, Vec2};
use glam::Vec3;

use super::app::Model;
use super::View;

/// What the panels ask of the window beyond editing the model.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    Screenshot { hdr: bool },
    Reload,
    Open(PathBuf),
    Quit,
}

pub struct UiOut {
    /// Top-left pixel of the 3D view in the window.
    pub view_origin: [u32; 2],
    /// The 3D view's rectangle (points).
    pub view_rect: egui::Rect,
    pub actions: Vec<Action>,
}

/// Width of each side panel (points).
pub const PANEL_WIDTH: f32 = 260.0;

/// Background of the window: the panels and around the 3D view (sRGB bytes; egui's dark
/// panel colour).
pub const BACKGROUND: [u8; 3] = [27, 27, 27];

pub const KEYS: &[(&str, &str)] = &[
    ("Left drag", "orbit around the target (turn the view in fly mode)"),
    ("Right / middle drag", "pan"),
    ("Wheel", "zoom"),
    ("W A S D, Q E", "fly forward, left, back, right, down, up (Shift: faster)"),
    ("F", "fly mode on/off (left drag turns the view)"),
    ("R", "reset to the scene's camera"),
    ("Space", "play / pause"),
    (". and ,", "step one frame forward / back"),
    ("L", "loop on/off"),
    ("1 … 5", "view: final, in-scattering, d_front, d_back, shadow map"),
    ("O", "mask overlay (recomputed pixels in red)"),
    ("F12 or P", "screenshot (PNG of the window); with Shift also the HDR radiance (PFM)"),
    ("F5", "reload the scene file"),
    ("F1 or ?", "this help"),
    ("Ctrl+Q", "quit"),
];

/// egui's own fonts (from `epaint_default_fonts`, see Cargo.toml).
pub fn install_fonts(ctx: &egui::Context) {
    use egui::{FontData, FontDefinitions, FontFamily};
    use std::sync::Arc;
    let mut fonts = FontDefinitions::empty();
    for (name, bytes) in [
        ("Ubuntu-Light", epaint_default_fonts::UBUNTU_LIGHT),
        ("Hack", epaint_default_fonts::HACK_REGULAR),
        ("NotoEmoji-Regular", epaint_default_fonts::NOTO_EMOJI_REGULAR),
        ("emoji-icon-font", epaint_default_fonts::EMOJI_ICON),
    ] {
        fonts.font_data.insert(name.to_owned(), Arc::new(FontData::from_static(bytes)));
    }
    let family = |names: &[&str]| names.iter().map(|n| n.to_string()).collect::<Vec<_>>();
    fonts.families.insert(FontFamily::Proportional, family(&["Ubuntu-Light", "NotoEmoji-Regular", "emoji-icon-font"]));
    fonts
        .families
        .insert(FontFamily::Monospace, family(&["Hack", "Ubuntu-Light", "NotoEmoji-Regular", "emoji-icon-font"]));
    ctx.set_fonts(fonts);
    // The panels are not filled by egui: the frame is cleared to their colour first, so that
    // egui only draws widgets and text (on a software rasteriser such as lavapipe, filling the
    // panels every frame cost more than the rest of the display together).
    let mut visuals = egui::Visuals::dark();
    visuals.panel_fill = Color32::TRANSPARENT;
    ctx.set_visuals(visuals);
}

/// One frame of UI.
pub fn draw(ui: &mut egui::Ui, m: &mut Model, image_size: [u32; 2]) -> UiOut {
    let ctx = ui.ctx().clone();
    let mut actions = Vec::new();
    keys(&ctx, m, &mut actions);

    if let Some(error) = m.error.clone() {
        egui::Panel::top("errors").show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.colored_label(Color32::from_rgb(255, 110, 100), RichText::new(error).strong());
                if ui.small_button("dismiss").clicked() {
                    m.error = None;
                }
            });
        });
    }
    egui::Panel::bottom("time").show(ui, |ui| time_panel(ui, m));
    egui::Panel::left("settings").resizable(false).exact_size(PANEL_WIDTH).show(ui, |ui| {
        egui::ScrollArea::vertical().show(ui, |ui| settings_panel(ui, m, &mut actions));
    });
    egui::Panel::right("numbers").resizable(false).exact_size(PANEL_WIDTH).show(ui, |ui| {
        egui::ScrollArea::vertical().show(ui, |ui| numbers_panel(ui, m));
    });
    let ppp = ctx.pixels_per_point();
    let mut view_origin = [0, 0];
    let mut view_rect = egui::Rect::NOTHING;
    egui::CentralPanel::no_frame().show(ui, |ui| {
        let avail = ui.available_rect_before_wrap();
        // The 3D view at 1:1 pixels, centred, its corner on a whole pixel.
        let [w, h] = image_size.map(|v| v as f32);
        let x = (avail.min.x * ppp + ((avail.width() * ppp - w) / 2.0).max(0.0)).round().max(0.0);
        let y = (avail.min.y * ppp + ((avail.height() * ppp - h) / 2.0).max(0.0)).round().max(0.0);
        view_origin = [x as u32, y as u32];
        let rect = egui::Rect::from_min_size(egui::pos2(x / ppp, y / ppp), Vec2::new(w / ppp, h / ppp));
        view_rect = rect;
        let response = ui.allocate_rect(rect.intersect(avail), Sense::click_and_drag());
        camera_input(ui, m, &response, h);
        if let Some(note) = &m.view_note {
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                note,
                egui::FontId::proportional(14.0),
                Color32::LIGHT_GRAY,
            );
        }
    });
    if m.help {
        let mut open = true;
        egui::Window::new("Keys").open(&mut open).collapsible(false).resizable(false).show(&ctx, |ui| {
            egui::Grid::new("keys").num_columns(2).striped(true).show(ui, |ui| {
                for (k, what) in KEYS {
                    ui.label(RichText::new(*k).monospace().strong());
                    ui.label(*what);
                    ui.end_row();
                }
            });
        });
        m.help = open;
    }
    UiOut { view_origin, view_rect, actions }
}

fn keys(ctx: &egui::Context, m: &mut Model, actions: &mut Vec<Action>) {
    if ctx.egui_wants_keyboard_input() {
        return;
    }
    ctx.input(|i| {
        let shift = i.modifiers.shift;
        if i.modifiers.command && i.key_pressed(Key::Q) {
            actions.push(Action::Quit);
            return;
        }
        if i.key_pressed(Key::F1)
            || i.key_pressed(Key::Questionmark)
            || i.events.iter().any(|e| matches!(e, egui::Event::Text(t) if t == "?"))
        {
            m.help = !m.help;
        }
        if i.key_pressed(Key::Escape) {
            m.help = false;
        }
        if i.key_pressed(Key::Space) {
            m.time.playing = !m.time.playing;
        }
        if i.key_pressed(Key::Period) {
            m.time.step(1, m.frames());
        }
        if i.key_pressed(Key::Comma) {
            m.time.step(-1, m.frames());
        }
        if i.key_pressed(Key::L) {
            m.time.looping = !m.time.looping;
        }
        if i.key_pressed(Key::R) && !i.modifiers.command {
            m.camera.reset();
        }
        if i.key_pressed(Key::F) {
            m.camera.fly = !m.camera.fly;
        }
        if i.key_pressed(Key::O) {
            m.overlay = !m.overlay;
        }
        for (k, v) in [Key::Num1, Key::Num2, Key::Num3, Key::Num4, Key::Num5].into_iter().zip(View::ALL) {
            if i.key_pressed(k) {
                m.view = v;
            }
        }
        if i.key_pressed(Key::F12) || i.key_pressed(Key::P) {
            actions.push(Action::Screenshot { hdr: shift });
        }
        if i.key_pressed(Key::F5) {
            actions.push(Action::Reload);
        }
        // Flying: held keys, by the frame's time step.
        let dt = i.stable_dt.min(0.1);
        let speed = m.camera.fly_speed() * if shift { 4.0 } else { 1.0 } * dt;
        let mut d = Vec3::ZERO;
        for (key, axis) in [
            (Key::W, Vec3::Z),
            (Key::S, -Vec3::Z),
            (Key::D, Vec3::X),
            (Key::A, -Vec3::X),
            (Key::E, Vec3::Y),
            (Key::Q, -Vec3::Y),
        ] {
            if i.key_down(key) && !i.modifiers.command {
                d += axis;
            }
        }
        if d != Vec3::ZERO {
            m.camera.fly_by(d * speed);
        }
    });
}

fn camera_input(ui: &egui::Ui, m: &mut Model, response: &egui::Response, height: f32) {
    let ppp = ui.ctx().pixels_per_point();
    let delta = response.drag_delta() * ppp;
    if response.dragged_by(PointerButton::Primary) {
        m.camera.drag(delta.x, delta.y);
    } else if response.dragged_by(PointerButton::Secondary) || response.dragged_by(PointerButton::Middle) {
        m.camera.pan(delta.x, delta.y, height);
    }
    if response.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            m.camera.zoom(scroll / 50.0);
        }
    }
}

fn time_panel(ui: &mut egui::Ui, m: &mut Model) {
    let frames = m.frames();
    ui.horizontal(|ui| {
        if ui.button(if m.time.playing { "pause" } else { "play" }).clicked() {
            m.time.playing = !m.time.playing;
        }
        if ui.button("<").on_hover_text("one frame back (,)").clicked() {
            m.time.step(-1, frames);
        }
        if ui.button(">").on_hover_text("one frame forward (.)").clicked() {
            m.time.step(1, frames);
        }
        let mut index = m.time.index();
        let slider = egui::Slider::new(&mut index, 0..=frames.saturating_sub(1)).text(format!("/ {frames}"));
        if ui.add(slider).changed() {
            m.time.seek(index);
        }
        ui.add_enabled(
            !m.time.every_frame,
            egui::Slider::new(&mut m.time.speed, 0.05..=8.0).logarithmic(true).text("speed"),
        );
        ui.checkbox(&mut m.time.every_frame, "every frame")
            .on_hover_text("one frame per displayed frame instead of following the clock");
        ui.checkbox(&mut m.time.looping, "loop");
        if m.script_running {
            ui.label(RichText::new("script").color(Color32::YELLOW));
        }
    });
}

fn vec3_edit(ui: &mut egui::Ui, label: &str, v: &mut Vec3, speed: f64, range: std::ops::RangeInclusive<f32>) {
    ui.horizontal(|ui| {
        ui.label(label);
        for c in [&mut v.x, &mut v.y, &mut v.z] {
            ui.add(egui::DragValue::new(c).speed(speed).range(range.clone()).max_decimals(4));
        }
    });
}

fn settings_panel(ui: &mut egui::Ui, m: &mut Model, actions: &mut Vec<Action>) {
    ui.heading("Settings");
    let o = &mut m.options;
    egui::Grid::new("render settings").num_columns(2).show(ui, |ui| {
        ui.label("method");
        egui::ComboBox::from_id_salt("method").selected_text(o.method.name()).show_ui(ui, |ui| {
            for v in
                [Method::Naive, Method::Hybrid, Method::Adaptive, Method::Raymarch, Method::Froxel, Method::Analytic]
            {
                ui.selectable_value(&mut o.method, v, v.name());
            }
        });
        ui.end_row();
        let adaptive = o.method == Method::Adaptive;
        ui.label("base");
        ui.add_enabled_ui(adaptive, |ui| {
            ui.horizontal(|ui| {
                ui.radio_value(&mut o.base, Base::Hybrid, "hybrid");
                ui.radio_value(&mut o.base, Base::Analytic, "analytic");
            });
        });
        ui.end_row();
        ui.label("mask");
        ui.add_enabled_ui(adaptive, |ui| {
            egui::ComboBox::from_id_salt("mask")
                .selected_text(if o.mask == MaskKind::Thesis { "thesis" } else { "exact" })
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut o.mask, MaskKind::Exact, "exact");
                    ui.selectable_value(&mut o.mask, MaskKind::Thesis, "thesis");
                });
        });
        ui.end_row();
        ui.label("reuse N");
        ui.add_enabled_ui(adaptive, |ui| {
            ui.horizontal(|ui| {
                let mut never = o.reuse.is_none();
                let mut n = o.reuse.unwrap_or(3);
                ui.add_enabled(!never, egui::DragValue::new(&mut n).range(1..=1000));
                ui.checkbox(&mut never, "∞");
                o.reuse = if never { None } else { Some(n) };
            });
        });
        ui.end_row();
        ui.label("scatter scale");
        ui.horizontal(|ui| {
            for s in [1, 2, 4] {
                ui.radio_value(&mut o.scatter_scale, s, format!("1/{s}"));
            }
        });
        ui.end_row();
        ui.label("anti-aliasing k×k");
        ui.horizontal(|ui| {
            ui.radio_value(&mut o.antialias, 1, "off");
            for k in [2, 4, 8] {
                ui.radio_value(&mut o.antialias, k, k.to_string());
            }
        });
        ui.end_row();
        ui.label("shadow filter");
        let name = o.shadow_filter.map(|f| f.name()).unwrap_or("method's own");
        egui::ComboBox::from_id_salt("shadow filter").selected_text(name).show_ui(ui, |ui| {
            ui.selectable_value(&mut o.shadow_filter, None, "method's own");
            for f in [ShadowFilter::Bilinear, ShadowFilter::Hard, ShadowFilter::Box] {
                ui.selectable_value(&mut o.shadow_filter, Some(f), f.name());
            }
        })
        .response
        .on_hover_text("bilinear: the marching methods' 2×2 PCF; hard: analytic's default; box: even 2×2 PCF, exact in analytic");
        ui.end_row();
        ui.label("precision");
        ui.add_enabled_ui(adaptive && o.mask == MaskKind::Exact, |ui| {
            let name = o.precision.map(|p| p.name()).unwrap_or("auto");
            egui::ComboBox::from_id_salt("precision").selected_text(name).show_ui(ui, |ui| {
                ui.selectable_value(&mut o.precision, None, "auto");
                for p in Precision::ALL {
                    ui.selectable_value(&mut o.precision, Some(p), p.name());
                }
            });
        });
        ui.end_row();
        ui.label("masked pass");
        ui.add_enabled_ui(adaptive, |ui| {
            ui.horizontal(|ui| {
                ui.radio_value(&mut o.masked_pass, MaskedPass::Tiles, "tiles");
                ui.radio_value(&mut o.masked_pass, MaskedPass::Stencil, "stencil");
            });
        });
        ui.end_row();
        ui.label("fallback");
        ui.add_enabled(adaptive, egui::Slider::new(&mut o.fallback, 0.0..=2.0).max_decimals(2))
            .on_hover_text("coverage above which a frame is recomputed in full (above 1: never)");
        ui.end_row();
    });
    ui.separator();
    ui.heading("Scene");
    let v = &mut m.values;
    ui.horizontal(|ui| {
        ui.label("march step");
        ui.add(
            egui::DragValue::new(&mut v.march_step)
                .speed(0.001)
                .range(super::settings::MIN_MARCH_STEP..=10.0)
                .suffix(" m"),
        );
    });
    vec3_edit(ui, "σa", &mut v.sigma_a, 0.001, 0.0..=crepuscular::scene::MAX_SIGMA);
    vec3_edit(ui, "σs", &mut v.sigma_s, 0.001, 0.0..=crepuscular::scene::MAX_SIGMA);
    ui.horizontal(|ui| {
        let mut g = v.phase_g.unwrap_or(0.0);
        let label = if v.phase_g.is_some() { "phase g" } else { "g (isotropic)" };
        if ui.add(egui::Slider::new(&mut g, -0.95..=0.95).text(label)).changed() {
            v.phase_g = Some(g);
        }
    });
    if v.lights.len() > 1 {
        let selected = v.selected.min(v.lights.len() - 1);
        egui::ComboBox::from_label("edit light").selected_text(v.lights[selected].label(selected)).show_ui(ui, |ui| {
            for (i, l) in v.lights.iter().enumerate() {
                ui.selectable_value(&mut v.selected, i, l.label(i));
            }
        });
    }
    if let Some(l) = v.lights.get_mut(v.selected) {
        if l.directional {
            // The sun has no position; its strength is an irradiance.
            vec3_edit(ui, "irradiance", &mut l.intensity, 0.5, 0.0..=crepuscular::scene::MAX_INTENSITY);
        } else {
            vec3_edit(ui, "intensity", &mut l.intensity, 0.5, 0.0..=crepuscular::scene::MAX_INTENSITY);
            vec3_edit(ui, "light at", &mut l.position, 0.02, -1e6..=1e6);
        }
        if let Some(c) = &mut l.cone_deg {
            ui.add(egui::Slider::new(c, 1.0..=80.0).text("spot cone °"));
        }
        ui.checkbox(&mut l.volumetric, "scatters in the medium (volumetric)");
    }
    ui.add(egui::Slider::new(&mut v.exposure, 0.01..=100.0).logarithmic(true).text("exposure"));
    if ui.button("scene values from the file").clicked() {
        m.values = super::settings::SceneValues::of(&m.base);
    }
    ui.separator();
    ui.heading("View");
    for view in View::ALL {
        ui.radio_value(&mut m.view, view, view.label());
    }
    ui.checkbox(&mut m.overlay, "mask overlay (recomputed pixels in red)");
    ui.separator();
    ui.heading("Files");
    ui.label(RichText::new(m.scene_label()).small());
    ui.horizontal(|ui| {
        ui.text_edit_singleline(&mut m.open_path);
        if ui.button("open").clicked() && !m.open_path.trim().is_empty() {
            actions.push(Action::Open(PathBuf::from(m.open_path.trim())));
        }
    });
    ui.horizontal(|ui| {
        if ui.button("reload").clicked() {
            actions.push(Action::Reload);
        }
        if ui.button("screenshot").clicked() {
            actions.push(Action::Screenshot { hdr: false });
        }
        if ui.button("+ HDR").clicked() {
            actions.push(Action::Screenshot { hdr: true });
        }
    });
    if let Some(note) = &m.last_note {
        ui.label(RichText::new(note).small());
    }
    ui.label(RichText::new("F1 or ? for the keys").small().weak());
}

/// Colour of the `k`-th pass in the plot.
fn pass_colour(k: usize) -> Color32 {
    const P: [Color32; 10] = [
        Color32::from_rgb(86, 180, 233),
        Color32::from_rgb(230, 159, 0),
        Color32::from_rgb(0, 158, 115),
        Color32::from_rgb(240, 228, 66),
        Color32::from_rgb(204, 121, 167),
        Color32::from_rgb(213, 94, 0),
        Color32::from_rgb(0, 114, 178),
        Color32::from_rgb(170, 170, 170),
        Color32::from_rgb(120, 200, 120),
        Color32::from_rgb(200, 120, 120),
    ];
    P[k % P.len()]
}

fn numbers_panel(ui: &mut egui::Ui, m: &mut Model) {
    ui.heading("Numbers");
    let s = &m.numbers;
    egui::Grid::new("numbers").num_columns(2).show(ui, |ui| {
        let mut row = |k: &str, v: String| {
            ui.label(k);
            ui.label(RichText::new(v).monospace());
            ui.end_row();
        };
        match s.mean_period_ms() {
            Some(p) => row("fps", format!("{:.1}  ({p:.1} ms)", 1000.0 / p)),
            None => row("fps", "–".into()),
        }
        if let Some(last) = s.last() {
            row("render", format!("{:.2} ms", last.render_ms));
            row("display + UI", format!("{:.2} ms", s.display_ms));
            row("frame", format!("{}", last.index));
            row("arm", last.arm.to_string());
            row("coverage", format!("{:.1} %", last.coverage * 100.0));
            row("tile coverage", format!("{:.1} %", last.tile_coverage * 100.0));
        }
        row("size", format!("{}x{}", m.size[0], m.size[1]));
        row("camera", if m.camera.is_moved() { "moved (R resets)".into() } else { "the scene's".into() });
        row("fly mode", if m.camera.fly { "on (F)".into() } else { "off (F)".into() });
    });
    ui.label(RichText::new(format!("adapter: {}", m.adapter)).small());
    ui.separator();
    ui.label(format!("GPU time per pass, last {} frames", s.len()));
    if !m.has_timestamps {
        ui.label(RichText::new("(no timestamp queries on this adapter)").weak());
        return;
    }
    let height = 120.0;
    let (rect, _) = ui.allocate_exact_size(Vec2::new(ui.available_width(), height), Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, Color32::from_gray(12));
    let totals: Vec<f64> = s.samples().map(|x| x.passes_ms.iter().map(|(_, v)| v).sum()).collect();
    // Scaled to the 95th percentile (the first frames build pipelines and would flatten the rest).
    let mut sorted = totals.clone();
    sorted.sort_by(f64::total_cmp);
    let top =
        sorted.get((sorted.len() as f64 * 0.95) as usize).or(sorted.last()).copied().unwrap_or(0.0).max(1e-3) * 1.2;
    let n = super::app::HISTORY as f32;
    let column = rect.width() / n;
    let names = &s.pass_names;
    for (i, sample) in s.samples().enumerate() {
        let x0 = rect.right() - (s.len() - i) as f32 * column;
        let mut y = rect.bottom();
        for (name, ms) in &sample.passes_ms {
            let k = names.iter().position(|n| n == name).unwrap_or(0);
            let dy = ((*ms / top) as f32 * height).min(y - rect.top());
            painter.rect_filled(
                egui::Rect::from_min_max(egui::pos2(x0, y - dy), egui::pos2(x0 + column.max(1.0), y)),
                0.0,
                pass_colour(k),
            );
            y -= dy;
        }
    }
    painter.text(
        rect.left_top() + Vec2::new(4.0, 2.0),
        egui::Align2::LEFT_TOP,
        format!("{top:.1} ms"),
        egui::FontId::monospace(10.0),
        Color32::GRAY,
    );
    // Legend: the mean of each pass over the history.
    egui::Grid::new("passes").num_columns(2).show(ui, |ui| {
        for (k, name) in names.iter().enumerate() {
            let values: Vec<f64> =
                s.samples().filter_map(|x| x.passes_ms.iter().find(|(n, _)| n == name).map(|(_, v)| *v)).collect();
            if values.is_empty() {
                continue;
            }
            ui.horizontal(|ui| {
                let (r, _) = ui.allocate_exact_size(Vec2::splat(10.0), Sense::hover());
                ui.painter().rect_filled(r, 1.0, pass_colour(k));
                ui.label(RichText::new(*name).color(pass_colour(k)));
            });
            ui.label(RichText::new(format!("{:.3} ms", values.iter().sum::<f64>() / values.len() as f64)).monospace());
            ui.end_row();
        }
    });
}
