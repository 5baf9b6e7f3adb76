//! `pareto-<scene>.png`: mean `Lsctr` error against median frame time, both on log scales, one
//! line per family of the sweep (ours solid circles, peers hollow triangles), the Pareto front
//! as a dashed black line and the 2 % error line the goal is stated at; drawn with
//! `plotters` and the helpers of [`super::chart`].

use plotters::prelude::*;
use plotters::style::RGBColor;

use super::chart::{draw, font, legend, titled, Entry, Image, BLACK_TEXT, GREY, GRID, PALETTE};
use super::pareto::{ParetoRow, ParetoRun, Side};

/// The families' colours, in the sweep's order.
fn colour(family: &str) -> RGBColor {
    match family {
        "naive" => PALETTE[0],
        "naive ×2" => RGBColor(190, 190, 190),
        "naive ×4" => RGBColor(100, 100, 100),
        "hybrid" => PALETTE[1],
        "hybrid ×2" => PALETTE[6],
        "hybrid ×4" => PALETTE[7],
        "adaptive-exact-inf" => PALETTE[3],
        "adaptive-exact-inf hybrid" => RGBColor(30, 100, 45),
        // Outside the shared palette (its eight colours are taken here): magenta.
        "analytic" => RGBColor(215, 45, 140),
        "analytic box" => RGBColor(120, 20, 90),
        // The peers in their own hues, a shade per scale or froxel size.
        "raymarch" => PALETTE[2],
        "raymarch ×2" => RGBColor(245, 185, 95),
        "raymarch ×4" => RGBColor(170, 95, 10),
        "froxel 16 px" => PALETTE[5],
        "froxel 8 px" => RGBColor(235, 130, 130),
        "froxel 4 px" => RGBColor(130, 25, 25),
        "froxel 16 px history 0.9" => PALETTE[4],
        "froxel 8 px history 0.9" => RGBColor(195, 150, 225),
        _ => RGBColor(0, 0, 0),
    }
}

/// A power-of-ten-ish range around `values` for a log axis.
fn log_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) =
        values.filter(|v| *v > 0.0 && v.is_finite()).fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
    if lo > hi {
        return 1.0..10.0;
    }
    (lo / 1.5)..(hi * 1.5)
}

/// The chart of `scene`.
pub(super) fn pareto_chart(run: &ParetoRun, scene: &str) -> anyhow::Result<Image> {
    let rows: Vec<&ParetoRow> = run.results.iter().filter(|r| r.scene == scene).collect();
    let mut families: Vec<&str> = Vec::new();
    for r in &rows {
        if !families.contains(&r.family.as_str()) {
            families.push(&r.family);
        }
    }
    draw(1100, 760, |root| {
        let sub = format!(
            "{}×{}, {} frames per configuration, on {} ({}); reference: naive at the scene's step / 16",
            run.size[0], run.size[1], run.frames, run.adapter.name, run.adapter.backend
        );
        let area = titled(root, &format!("{scene}: error against frame time"), &sub)?;
        let mut entries: Vec<Entry> = families
            .iter()
            .map(|f| {
                let peer = rows.iter().any(|r| r.family == *f && r.side == Side::Peer);
                Entry { label: format!("{f}{}", if peer { " (peer)" } else { "" }), colour: colour(f), dashed: false }
            })
            .collect();
        entries.push(Entry { label: "Pareto front".into(), colour: BLACK_TEXT, dashed: true });
        entries.push(Entry { label: "2 % error".into(), colour: GREY, dashed: true });
        let area = legend(&area, 90, &entries)?;
        let x = log_range(rows.iter().map(|r| r.frame_ms_median));
        let y = log_range(rows.iter().map(|r| r.lsctr_error_mean * 100.0).chain(std::iter::once(2.0)));
        let mut chart = ChartBuilder::on(&area)
            .margin_left(10)
            .margin_right(30)
            .margin_bottom(8)
            .x_label_area_size(56)
            .y_label_area_size(80)
            .build_cartesian_2d(x.clone().log_scale(), y.clone().log_scale())?;
        chart
            .configure_mesh()
            .bold_line_style(GRID)
            .light_line_style(TRANSPARENT)
            .axis_style(BLACK_TEXT)
            .label_style(font(16))
            .axis_desc_style(font(17))
            .x_desc("median frame time (ms, log scale)")
            .y_desc("mean Lsctr error against the reference (%, log scale)")
            // Labels at 1, 2, 3, 5 × 10^k only: 700, 800, 900 and 1000 ran into one another.
            .x_label_formatter(&|v| {
                let lead = (v / 10f64.powf(v.log10().floor())).round() as i32;
                if [1, 2, 3, 5, 10].contains(&lead) {
                    format!("{v:.0}")
                } else {
                    String::new()
                }
            })
            .y_label_formatter(&|v| if *v >= 1.0 { format!("{v:.0}") } else { format!("{v:.2}") })
            .draw()?;
        chart.draw_series(DashedLineSeries::new([(x.start, 2.0), (x.end, 2.0)], 8, 6, GREY.stroke_width(1)))?;
        for f in &families {
            let mut points: Vec<(f64, f64, Side)> = rows
                .iter()
                .filter(|r| r.family == *f)
                .map(|r| (r.frame_ms_median, r.lsctr_error_mean * 100.0, r.side))
                .collect();
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            let c = colour(f);
            chart.draw_series(LineSeries::new(points.iter().map(|p| (p.0, p.1)), c.stroke_width(2)))?;
            for p in &points {
                match p.2 {
                    Side::Ours => chart.draw_series(std::iter::once(Circle::new((p.0, p.1), 6, c.filled())))?,
                    Side::Peer => {
                        chart.draw_series(std::iter::once(TriangleMarker::new((p.0, p.1), 8, c.stroke_width(2))))?
                    }
                };
            }
        }
        // The front as a staircase: from each optimal point, as fast as it, down to the next.
        let mut front: Vec<(f64, f64)> =
            rows.iter().filter(|r| r.pareto).map(|r| (r.frame_ms_median, r.lsctr_error_mean * 100.0)).collect();
        front.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut stairs = Vec::new();
        for (i, p) in front.iter().enumerate() {
            if i > 0 {
                stairs.push((p.0, front[i - 1].1));
            }
            stairs.push(*p);
        }
        chart.draw_series(DashedLineSeries::new(stairs, 6, 4, BLACK_TEXT.stroke_width(1)))?;
        Ok(())
    })
}
