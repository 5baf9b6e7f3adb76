//! The bench's charts, drawn with `plotters` on its bitmap backend, text in DejaVu Sans
//! (`crates/crepuscular-cli/assets/fonts/`, embedded in the binary):
//!
//! - `bench.png`: frame rate per scene and method, and below it each adaptive method's frame-rate
//!   ratio to hybrid beside the thesis's Table 6.1 ratio (H.-Y. Lin, *Temporally Adaptive
//!   Sampling for Volumetric Shadow Algorithms*, NCTU), at the smallest scatter scale measured;
//! - `figure52.png`: the thesis's Figure 5.2, frame rate against the reused frame number `N`, one
//!   line per mask, hybrid as a dashed line.

use std::sync::OnceLock;

use anyhow::anyhow;
use plotters::coord::combinators::WithKeyPoints;
use plotters::coord::types::{RangedCoordf64, RangedCoordi32};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle, RGBColor, TextStyle};

use super::rows::{Figure52Row, Row, RunInfo};
use super::thesis_ratio;

/// DejaVu Sans 2.37 (Bitstream Vera licence; crates/crepuscular-cli/assets/CREDITS.md).
static FONT: &[u8] = include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/fonts/DejaVuSans.ttf"));
/// The family name the font is registered under.
const FAMILY: &str = "sans-serif";

/// An RGBA8 image, ready for [`crepuscular::image::write_png`].
pub(super) struct Image {
    pub(super) w: u32,
    pub(super) h: u32,
    pub(super) px: Vec<[u8; 4]>,
}

pub(super) type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

pub(super) const BLACK_TEXT: RGBColor = RGBColor(20, 20, 20);
pub(super) const GREY: RGBColor = RGBColor(100, 100, 100);
pub(super) const GRID: RGBColor = RGBColor(225, 225, 225);
/// The thesis's bars.
const THESIS: RGBColor = RGBColor(45, 45, 45);
/// The dashed line of a bar panel (visible on every bar colour).
const LINE: RGBColor = RGBColor(215, 25, 28);
/// Method colours, in the default list's order, then cycled for others.
pub(super) const PALETTE: [RGBColor; 8] = [
    RGBColor(150, 150, 150),
    RGBColor(52, 101, 164),
    RGBColor(230, 140, 30),
    RGBColor(60, 160, 80),
    RGBColor(140, 80, 170),
    RGBColor(200, 60, 60),
    RGBColor(40, 170, 190),
    RGBColor(170, 130, 80),
];

fn method_colour(label: &str, index: usize) -> RGBColor {
    match label {
        "naive" => PALETTE[0],
        "hybrid" => PALETTE[1],
        "adaptive-thesis" => PALETTE[2],
        "adaptive-exact" => PALETTE[3],
        "adaptive-exact-inf" => PALETTE[4],
        _ => PALETTE[5 + index % 3],
    }
}

pub(super) fn font(size: u32) -> TextStyle<'static> {
    (FAMILY, size).into_font().color(&BLACK_TEXT)
}

/// Draws on a white `w`×`h` bitmap (registering the font on first use) and returns it as RGBA.
pub(super) fn draw(w: u32, h: u32, paint: impl FnOnce(&Area<'_>) -> anyhow::Result<()>) -> anyhow::Result<Image> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    if !*REGISTERED.get_or_init(|| register_font(FAMILY, FontStyle::Normal, FONT).is_ok()) {
        return Err(anyhow!("the embedded chart font does not parse"));
    }
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        paint(&root)?;
        root.present()?;
    }
    Ok(Image { w, h, px: rgb.chunks_exact(3).map(|c| [c[0], c[1], c[2], 255]).collect() })
}

/// The line every chart starts with: what ran, where.
fn subtitle(info: &RunInfo<'_>) -> String {
    format!(
        "{}×{}, {} timed frames per cell ({} warm-up), on {} ({})",
        info.size[0], info.size[1], info.frames, info.warmup, info.adapter.name, info.adapter.backend
    )
}

/// Draws a title and a grey subtitle at the top of `area`; returns the area below them.
pub(super) fn titled<'a>(area: &Area<'a>, title: &str, sub: &str) -> anyhow::Result<Area<'a>> {
    let w = area.dim_in_pixel().0 as i32;
    area.draw(&Text::new(title.to_string(), (w / 2, 10), font(22).pos(Pos::new(HPos::Center, VPos::Top))))?;
    area.draw(&Text::new(sub.to_string(), (w / 2, 40), font(15).color(&GREY).pos(Pos::new(HPos::Center, VPos::Top))))?;
    Ok(area.split_vertically(66).1)
}

/// One legend entry: a filled swatch, or a dashed line.
pub(super) struct Entry {
    pub(super) label: String,
    pub(super) colour: RGBColor,
    pub(super) dashed: bool,
}

/// Lays the legend out in rows across `area` from `left`, draws it, and returns the area below.
pub(super) fn legend<'a>(area: &Area<'a>, left: i32, entries: &[Entry]) -> anyhow::Result<Area<'a>> {
    let style = font(16);
    let width = area.dim_in_pixel().0 as i32;
    let (mut x, mut y) = (left, 4);
    for e in entries {
        let text_w = area.estimate_text_size(&e.label, &style)?.0 as i32;
        let w = 28 + text_w + 28;
        if x + w > width - 10 && x > left {
            (x, y) = (left, y + 26);
        }
        if e.dashed {
            for k in 0..3 {
                area.draw(&Rectangle::new([(x + k * 8, y + 8), (x + k * 8 + 5, y + 10)], e.colour.filled()))?;
            }
        } else {
            area.draw(&Rectangle::new([(x, y + 2), (x + 20, y + 16)], e.colour.filled()))?;
        }
        area.draw(&Text::new(e.label.clone(), (x + 28, y + 9), style.pos(Pos::new(HPos::Left, VPos::Center))))?;
        x += w;
    }
    Ok(area.split_vertically(y + 30).1)
}

/// One bar of a grouped bar chart.
struct Bar {
    group: usize,
    slot: usize,
    value: f64,
    colour: RGBColor,
    label: String,
}

/// A panel of grouped bars: `groups` along x, `slots` bars per group, an optional dashed
/// horizontal line (its legend entry says what it is).
struct BarPanel<'a> {
    title: String,
    legend: Vec<Entry>,
    groups: &'a [&'a str],
    slots: usize,
    bars: Vec<Bar>,
    x_desc: &'a str,
    y_desc: &'a str,
    line: Option<f64>,
}

/// Width of the y label area: room for tick labels and the rotated axis description.
const Y_LABELS: u32 = 80;
/// x units per group of bars.
const GROUP: i32 = 1000;

type Chart<'a, 'b> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<WithKeyPoints<RangedCoordi32>, RangedCoordf64>>;

/// What the axes of a chart show.
struct Axes<'a> {
    /// x in integer units (plotters labels only integer key points), labelled at `keys`.
    x: std::ops::Range<i32>,
    keys: Vec<i32>,
    x_label: &'a dyn Fn(&i32) -> String,
    x_desc: &'a str,
    y_desc: &'a str,
    /// The largest value drawn: y runs from 0 to 15 % above it.
    y_max: f64,
}

/// A chart filling `area`, with its axes, labels and horizontal grid lines drawn.
fn chart<'a, 'b>(area: &'a Area<'b>, axes: Axes<'_>) -> anyhow::Result<Chart<'a, 'b>> {
    let top = if axes.y_max > 0.0 && axes.y_max.is_finite() { axes.y_max * 1.15 } else { 1.0 };
    let mut chart = ChartBuilder::on(area)
        .margin_left(10)
        .margin_right(28)
        .margin_bottom(6)
        .x_label_area_size(56)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(axes.x.with_key_points(axes.keys), 0.0..top)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .bold_line_style(GRID)
        .light_line_style(TRANSPARENT)
        .axis_style(BLACK_TEXT)
        .x_label_formatter(axes.x_label)
        .y_labels(8)
        .label_style(font(16))
        .axis_desc_style(font(17))
        .x_desc(axes.x_desc)
        .y_desc(axes.y_desc)
        .draw()?;
    Ok(chart)
}

fn bar_panel(area: &Area<'_>, p: &BarPanel<'_>) -> anyhow::Result<()> {
    let w = area.dim_in_pixel().0 as i32;
    area.draw(&Text::new(p.title.clone(), (w / 2, 6), font(19).pos(Pos::new(HPos::Center, VPos::Top))))?;
    let area = legend(&area.split_vertically(34).1, Y_LABELS as i32 + 10, &p.legend)?;
    let n = p.groups.len().max(1) as i32;
    let group_label = |x: &i32| p.groups.get((x / GROUP) as usize).map(|s| s.to_string()).unwrap_or_default();
    let mut chart = chart(
        &area,
        Axes {
            x: 0..n * GROUP,
            keys: (0..n).map(|g| g * GROUP + GROUP / 2).collect(),
            x_label: &group_label,
            x_desc: p.x_desc,
            y_desc: p.y_desc,
            y_max: p.bars.iter().map(|b| b.value).chain(p.line).fold(0.0, f64::max),
        },
    )?;
    let top = chart.y_range().end;
    // Bars at most a quarter of a group wide, the group's set centred.
    let slots = p.slots.max(1) as i32;
    let slot_w = (GROUP * 84 / 100 / slots).min(GROUP / 4);
    let gap = (slot_w / 16).max(1);
    let value_style = font(15).pos(Pos::new(HPos::Center, VPos::Bottom));
    for b in &p.bars {
        let x0 = b.group as i32 * GROUP + (GROUP - slots * slot_w) / 2 + b.slot as i32 * slot_w;
        let (x1, y) = (x0 + slot_w, b.value.min(top));
        chart.draw_series(std::iter::once(Rectangle::new([(x0 + gap, 0.0), (x1 - gap, y)], b.colour.filled())))?;
        // The value above the bar, where it fits the bar's width.
        let bar_px = chart.backend_coord(&(x1, 0.0)).0 - chart.backend_coord(&(x0, 0.0)).0;
        if area.estimate_text_size(&b.label, &value_style)?.0 as i32 <= bar_px + 4 {
            chart.plotting_area().draw(&Text::new(b.label.clone(), (x0 + slot_w / 2, y), value_style.clone()))?;
        }
    }
    if let Some(y) = p.line {
        chart.draw_series(DashedLineSeries::new([(0, y), (n * GROUP, y)], 10, 6, LINE.stroke_width(2)))?;
    }
    Ok(())
}

/// `bench.png`: fps per scene and method, then adaptive/hybrid ratios beside the thesis's, at
/// scale 1 (the smallest scale measured if 1 was not).
pub(super) fn bench_chart(info: &RunInfo<'_>, rows: &[Row]) -> anyhow::Result<Image> {
    let scale = rows.iter().map(|r| r.scatter_scale).min().unwrap_or(1);
    let rows: Vec<&Row> = rows.iter().filter(|r| r.scatter_scale == scale).collect();
    let mut scenes: Vec<&str> = Vec::new();
    let mut methods: Vec<&str> = Vec::new();
    for r in &rows {
        if !scenes.contains(&r.scene.as_str()) {
            scenes.push(&r.scene);
        }
        if !methods.contains(&r.variant.as_str()) {
            methods.push(&r.variant);
        }
    }
    let colour = |m: &str| method_colour(m, methods.iter().position(|x| *x == m).unwrap_or(0));
    let row = |scene: &str, variant: &str| rows.iter().find(|r| r.scene == scene && r.variant == variant);

    let mut fps_bars = Vec::new();
    for (g, scene) in scenes.iter().enumerate() {
        for (s, m) in methods.iter().enumerate() {
            if let Some(r) = row(scene, m) {
                fps_bars.push(Bar {
                    group: g,
                    slot: s,
                    value: r.fps,
                    colour: colour(m),
                    label: format!("{:.2}", r.fps),
                });
            }
        }
    }
    let fps = BarPanel {
        title: format!("Frame rate per method, scatter scale {scale}"),
        legend: methods.iter().map(|m| Entry { label: m.to_string(), colour: colour(m), dashed: false }).collect(),
        groups: &scenes,
        slots: methods.len(),
        bars: fps_bars,
        x_desc: "scene",
        y_desc: "frames per second (1000 / median frame time)",
        line: None,
    };

    // Adaptive / hybrid: each adaptive variant over hybrid, its ratio in this run, then the
    // thesis's (adaptive over analytic has its own table in bench.md).
    let adaptive: Vec<&str> = methods
        .iter()
        .copied()
        .filter(|m| rows.iter().any(|r| r.variant == *m && r.method == "adaptive" && r.base == Some("hybrid")))
        .collect();
    let mut ratio_bars = Vec::new();
    for (g, scene) in scenes.iter().enumerate() {
        let hybrid = rows.iter().find(|r| r.scene == *scene && r.method == "hybrid");
        for (s, m) in adaptive.iter().enumerate() {
            if let (Some(h), Some(a)) = (hybrid, row(scene, m)) {
                let v = h.frame_ms_median / a.frame_ms_median;
                if v.is_finite() {
                    ratio_bars.push(Bar { group: g, slot: s, value: v, colour: colour(m), label: format!("{v:.2}×") });
                }
            }
        }
        if let Some(t) = thesis_ratio(scene) {
            ratio_bars.push(Bar {
                group: g,
                slot: adaptive.len(),
                value: t,
                colour: THESIS,
                label: format!("{t:.2}×"),
            });
        }
    }
    let mut ratio_legend: Vec<Entry> =
        adaptive.iter().map(|m| Entry { label: format!("{m} (this run)"), colour: colour(m), dashed: false }).collect();
    ratio_legend.push(Entry { label: "thesis, Table 6.1 (its GPU)".into(), colour: THESIS, dashed: false });
    ratio_legend.push(Entry { label: "1: as fast as hybrid".into(), colour: LINE, dashed: true });
    let ours = ratio_bars.iter().any(|b| b.slot < adaptive.len());
    let ratio = BarPanel {
        title: if ours {
            format!("Adaptive / hybrid frame-rate ratio, scatter scale {scale}: this run beside the thesis")
        } else {
            "Adaptive / hybrid frame-rate ratio: the thesis's only (no adaptive and hybrid pair in this run)".into()
        },
        legend: ratio_legend,
        groups: &scenes,
        slots: adaptive.len() + 1,
        bars: ratio_bars,
        x_desc: "scene",
        y_desc: "adaptive fps / hybrid fps",
        line: Some(1.0),
    };

    draw(1200, 1100, |root| {
        let body = titled(root, "crepuscular bench", &subtitle(info))?;
        let (top, bottom) = body.split_vertically(body.dim_in_pixel().1 / 2);
        bar_panel(&top, &fps)?;
        bar_panel(&bottom, &ratio)
    })
}

/// `figure52.png`: fps against N ∈ {1,…,8, inf}, one line per mask, hybrid as a dashed line.
pub(super) fn figure52_chart(
    info: &RunInfo<'_>,
    figure: &[Figure52Row],
    hybrid_fps: Option<f64>,
) -> anyhow::Result<Image> {
    let mut masks: Vec<&str> = Vec::new();
    for f in figure {
        if !masks.contains(&f.mask) {
            masks.push(f.mask);
        }
    }
    let colour = |m: &str| method_colour(&format!("adaptive-{m}"), 0);
    let n_index = |f: &Figure52Row| match &f.reuse {
        serde_json::Value::Number(n) => n.as_u64().filter(|n| (1..=8).contains(n)).map(|n| (n as i32 - 1) * 10),
        _ => Some(80),
    };
    let mut entries: Vec<Entry> =
        masks.iter().map(|m| Entry { label: format!("adaptive-{m}"), colour: colour(m), dashed: false }).collect();
    if hybrid_fps.is_some() {
        entries.push(Entry { label: "hybrid".into(), colour: method_colour("hybrid", 0), dashed: true });
    }
    // x = 10·(index of N in 1, …, 8, inf).
    let n_label = |x: &i32| match (x + 5) / 10 {
        8 => "inf".to_string(),
        i => (i + 1).to_string(),
    };
    draw(1000, 640, |root| {
        let body = titled(root, "Figure 5.2: dragon, frame rate against N (scatter scale 1)", &subtitle(info))?;
        let area = legend(&body, Y_LABELS as i32 + 10, &entries)?;
        let mut chart = chart(
            &area,
            Axes {
                x: -4..84,
                keys: (0..9).map(|i| i * 10).collect(),
                x_label: &n_label,
                x_desc: "reused frame number N (a full recompute every N frames)",
                y_desc: "frames per second",
                y_max: figure.iter().map(|f| f.fps).chain(hybrid_fps).fold(0.0, f64::max),
            },
        )?;
        if let Some(hf) = hybrid_fps {
            let style = method_colour("hybrid", 0).stroke_width(2);
            chart.draw_series(DashedLineSeries::new([(-4, hf), (84, hf)], 10, 6, style))?;
        }
        for m in &masks {
            let points: Vec<(i32, f64)> =
                figure.iter().filter(|f| f.mask == *m).filter_map(|f| n_index(f).map(|x| (x, f.fps))).collect();
            chart.draw_series(LineSeries::new(points.iter().copied(), colour(m).stroke_width(3)))?;
            chart.draw_series(points.iter().map(|&p| Circle::new(p, 5, colour(m).filled())))?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use crepuscular::gpu::AdapterSummary;
    use crepuscular::renderer::{Base, Method};

    use super::super::args::MethodSpec;
    use super::super::measure::FrameRecord;
    use super::super::rows::summarize;
    use super::*;

    fn adapter() -> AdapterSummary {
        let s = |v: &str| v.to_string();
        AdapterSummary {
            name: s("test adapter"),
            backend: s("Vulkan"),
            device_type: s("Cpu"),
            driver: s("test"),
            driver_info: s("1"),
        }
    }

    fn row(scene: &str, spec: &MethodSpec, frame_ms: f64) -> Row {
        let record = FrameRecord {
            frame_ms,
            passes_ms: vec![("scatter", frame_ms / 2.0)],
            coverage: 1.0,
            tile_coverage: 1.0,
            full: true,
            arm: "full",
            differing_pixels: None,
            max_abs_diff: None,
        };
        summarize(scene, spec, 1, &[record], None, 0.0)
    }

    fn has(image: &Image, c: RGBColor) -> bool {
        image.px.iter().any(|p| p[..3] == [c.0, c.1, c.2])
    }

    #[test]
    fn bench_chart_shows_fps_and_ratios_beside_the_thesis() {
        let adapter = adapter();
        let info =
            RunInfo { adapter: &adapter, size: [64, 36], frames: 4, warmup: 1, checked: true, notes: &[], wall_s: 1.0 };
        let hybrid = MethodSpec { method: Method::Hybrid, base: Base::Hybrid, mask: None, reuse: None, filter: None };
        let exact = MethodSpec {
            method: Method::Adaptive,
            base: Base::Hybrid,
            mask: Some("exact"),
            reuse: Some(3),
            filter: None,
        };
        let rows = [row("dragon", &hybrid, 100.0), row("dragon", &exact, 80.0), row("my-scene", &hybrid, 50.0)];
        let image = bench_chart(&info, &rows).unwrap();
        assert_eq!((image.w, image.h, image.px.len()), (1200, 1100, 1200 * 1100));
        // Bars of both methods, the thesis's bar (dragon has one) and the dashed 1.0 line.
        for c in [method_colour("hybrid", 0), method_colour("adaptive-exact", 0), THESIS, LINE] {
            assert!(has(&image, c), "{c:?} missing");
        }
        // Text was drawn: anti-aliased glyph edges give grey levels no fill has.
        assert!(image.px.iter().any(|p| p[0] == p[1] && p[1] == p[2] && (60..200).contains(&p[0])));
        // Nothing measured still gives a chart (axes only).
        assert_eq!(bench_chart(&info, &[]).unwrap().w, 1200);
    }

    #[test]
    fn figure52_chart_draws_a_line_per_mask_and_hybrid() {
        let adapter = adapter();
        let info =
            RunInfo { adapter: &adapter, size: [64, 36], frames: 4, warmup: 1, checked: true, notes: &[], wall_s: 1.0 };
        let point = |mask, reuse: serde_json::Value, fps| Figure52Row {
            mask,
            reuse,
            fps,
            frame_ms_median: 1000.0 / fps,
            coverage_mean: 0.5,
            differing_pixels_max: Some(0),
        };
        let mut figure: Vec<Figure52Row> = (1..=8).map(|n| point("exact", n.into(), 10.0 - n as f64 / 2.0)).collect();
        figure.push(point("exact", "inf".into(), 4.0));
        figure.push(point("thesis", 3.into(), 7.0));
        let image = figure52_chart(&info, &figure, Some(5.0)).unwrap();
        assert_eq!((image.w, image.h), (1000, 640));
        for c in [method_colour("adaptive-exact", 0), method_colour("adaptive-thesis", 0), method_colour("hybrid", 0)] {
            assert!(has(&image, c), "{c:?} missing");
        }
    }
}
