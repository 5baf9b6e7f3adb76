//! `bench.md`: the bench's tables in Markdown, laid out like the thesis's Table 6.1, with the
//! thesis's ratios beside ours.

use super::rows::{Figure52Row, Row, RunInfo};
use super::thesis_ratio;

fn fmt_opt(v: Option<f64>, f: impl Fn(f64) -> String) -> String {
    v.map(f).unwrap_or_else(|| "—".into())
}

fn percent(v: f64) -> String {
    format!("{:.1} %", v * 100.0)
}

/// `bench.md`: the run's facts, then Table 6.1 (adaptive against hybrid), hybrid against naive,
/// GPU time per pass, and Figure 5.2 as a table when it was measured.
pub(super) fn bench_markdown(info: &RunInfo<'_>, rows: &[Row], figure: Option<&[Figure52Row]>) -> String {
    use std::fmt::Write as _;
    let a = info.adapter;
    let mut md = String::new();
    let _ = writeln!(md, "# crepuscular bench\n");
    let _ = writeln!(md, "- adapter: {} ({}, {}, {} {})", a.name, a.backend, a.device_type, a.driver, a.driver_info);
    let _ = writeln!(md, "- size: {}x{}", info.size[0], info.size[1]);
    let _ = writeln!(
        md,
        "- frames: {} timed per cell (frames 0–{} of each scene)",
        info.frames,
        info.frames.saturating_sub(1)
    );
    let _ = writeln!(
        md,
        "- warm-up: {} frames per cell, rendered by the cell's own renderer and discarded; then its temporal \
         history is reset, so an adaptive cell's first timed frame is a full recompute, as at the start of an animation; \
         its schedule keeps what it measured in the warm-up (each way of rendering is tried twice before it is trusted)",
        info.warmup
    );
    let _ = writeln!(
        md,
        "- frame time: wall time per frame, GPU finished (median over the timed frames); fps = 1000 / median"
    );
    if info.checked {
        let _ = writeln!(
            md,
            "- check: every adaptive cell is compared bit-wise with a full recompute of the same frames (the same \
             adaptive path with every tile recomputed every frame), rendered separately and not timed; true change \
             = fraction of scattering pixels whose full recompute differs from the previous frame's"
        );
    } else {
        let _ = writeln!(md, "- check: skipped (--no-check): no differing pixels, no true change");
    }
    let _ = writeln!(md, "- bench wall time: {:.1} s", info.wall_s);
    for n in info.notes {
        let _ = writeln!(md, "- note: {n}");
    }
    let _ = writeln!(md);

    let mut keys: Vec<(String, u32)> = Vec::new();
    for r in rows {
        if !keys.contains(&(r.scene.clone(), r.scatter_scale)) {
            keys.push((r.scene.clone(), r.scatter_scale));
        }
    }
    let find = |scene: &str, scale: u32, method: &str| {
        rows.iter().find(|r| r.scene == scene && r.scatter_scale == scale && r.method == method)
    };

    let _ = writeln!(md, "## Adaptive against hybrid (the thesis's Table 6.1)\n");
    let _ = writeln!(
        md,
        "Speedup = hybrid median frame time / adaptive median frame time: a frame-time ratio in one run on one \
         adapter. \"thesis\" is Table 6.1's adaptive/hybrid frame-rate ratio, measured on the thesis's GPU. \
         Ideal = the adaptive cell's own fixed passes (median GPU time of every pass but scatter, mask, changed texels \
         and stencil) + mean coverage × the hybrid cell's median scatter pass; actual/ideal = median frame \
         time / ideal. Per-pass times come from timestamp queries, which on lavapipe (a CPU rasteriser) are \
         approximate, and frame times are wall times, so actual/ideal above 1 also holds CPU overhead. \
         \"frames\" counts the timed frames by how they were rendered: full recomputes (forced: the first frame, \
         every N; or chosen: the fallback) and masked frames by mask (the exact mask's precision: coarse, runs, fine, \
         chosen by measured cost unless --precision says).\n"
    );
    any_adaptive_table(&mut md, rows, &keys, "hybrid", true);

    if rows.iter().any(|r| r.base == Some("analytic")) {
        let _ = writeln!(md, "## Adaptive over analytic against analytic\n");
        let _ = writeln!(
            md,
            "Table 6.1's layout for `adaptive --base analytic` (the exact mask made for the analytic walk): speedup = \
             analytic median frame time / adaptive median frame time, in the same run; ideal = the adaptive cell's \
             fixed passes + mean coverage × the analytic cell's median scatter pass. No thesis figure exists for it.\n"
        );
        any_adaptive_table(&mut md, rows, &keys, "analytic", false);
    }

    let _ = writeln!(md, "## Hybrid against naive\n");
    let _ = writeln!(
        md,
        "Speedup = naive median frame time / hybrid median frame time: a frame-time ratio in one run on one adapter, \
         at the scene's sample spacing for both.\n"
    );
    let _ = writeln!(md, "| scene | scale | naive fps | hybrid fps | naive ms | hybrid ms | speedup |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|");
    for (scene, scale) in &keys {
        let (n, h) = (find(scene, *scale, "naive"), find(scene, *scale, "hybrid"));
        if n.is_none() && h.is_none() {
            continue;
        }
        let speedup = n.zip(h).map(|(n, h)| n.frame_ms_median / h.frame_ms_median);
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} |",
            scene,
            scale,
            fmt_opt(n.map(|r| r.fps), |v| format!("{v:.2}")),
            fmt_opt(h.map(|r| r.fps), |v| format!("{v:.2}")),
            fmt_opt(n.map(|r| r.frame_ms_median), |v| format!("{v:.1}")),
            fmt_opt(h.map(|r| r.frame_ms_median), |v| format!("{v:.1}")),
            fmt_opt(speedup, |v| format!("{v:.2}×")),
        );
    }
    let _ = writeln!(md);

    let _ = writeln!(md, "## Analytic against hybrid and naive\n");
    let _ = writeln!(
        md,
        "Speedup = hybrid (naive) median frame time / analytic median frame time: frame-time ratios in one run on one \
         adapter; naive and hybrid at the scene's sample spacing, analytic has none. Scatter = the median scatter \
         pass (GPU ms; analytic's min/max hierarchy is its own \"depth bounds\" pass).\n"
    );
    let _ = writeln!(
        md,
        "| scene | scale | hybrid fps | analytic fps | vs hybrid | naive fps | vs naive | hybrid scatter ms | analytic scatter ms |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    for (scene, scale) in &keys {
        let Some(a) = find(scene, *scale, "analytic") else { continue };
        let (n, h) = (find(scene, *scale, "naive"), find(scene, *scale, "hybrid"));
        let ratio = |r: Option<&Row>| r.map(|r| r.frame_ms_median / a.frame_ms_median);
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.2} | {} | {} | {} | {} | {} |",
            scene,
            scale,
            fmt_opt(h.map(|r| r.fps), |v| format!("{v:.2}")),
            a.fps,
            fmt_opt(ratio(h), |v| format!("{v:.2}×")),
            fmt_opt(n.map(|r| r.fps), |v| format!("{v:.2}")),
            fmt_opt(ratio(n), |v| format!("{v:.2}×")),
            fmt_opt(h.and_then(|r| r.passes_ms.get("scatter")), |v| format!("{v:.1}")),
            fmt_opt(a.passes_ms.get("scatter"), |v| format!("{v:.1}")),
        );
    }
    let _ = writeln!(md);

    let mut pass_names: Vec<&str> = Vec::new();
    for r in rows {
        for (k, _) in &r.passes_ms.0 {
            if !pass_names.contains(&k.as_str()) {
                pass_names.push(k);
            }
        }
    }
    if !pass_names.is_empty() {
        let _ = writeln!(md, "## GPU time per pass\n");
        let _ = writeln!(
            md,
            "Median over the timed frames, ms, from timestamp queries (approximate on lavapipe); \"frame\" is the \
             median wall time per frame.\n"
        );
        let _ = writeln!(md, "| scene | scale | method | {} | frame |", pass_names.join(" | "));
        let _ = writeln!(md, "|---|---|---|{}---|", "---|".repeat(pass_names.len()));
        for r in rows {
            let cells: Vec<String> =
                pass_names.iter().map(|p| fmt_opt(r.passes_ms.get(p), |v| format!("{v:.1}"))).collect();
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {:.1} |",
                r.scene,
                r.scatter_scale,
                r.variant,
                cells.join(" | "),
                r.frame_ms_median
            );
        }
        let _ = writeln!(md);
    }

    if let Some(figure) = figure {
        let _ = writeln!(md, "## Frame rate against the reused frame number N (the thesis's Figure 5.2)\n");
        let _ = writeln!(
            md,
            "dragon, scale 1, adaptive method; a full recompute every N frames (N = 1: every frame). fps in one \
             run on one adapter.\n"
        );
        let _ = writeln!(md, "| mask | N | fps | ms | coverage | differing px (max) |");
        let _ = writeln!(md, "|---|---|---|---|---|---|");
        for f in figure {
            let n = match &f.reuse {
                serde_json::Value::Number(n) => n.to_string(),
                _ => "inf".into(),
            };
            let _ = writeln!(
                md,
                "| {} | {} | {:.2} | {:.1} | {} | {} |",
                f.mask,
                n,
                f.fps,
                f.frame_ms_median,
                percent(f.coverage_mean),
                f.differing_pixels_max.map(|d| d.to_string()).unwrap_or_else(|| "—".into())
            );
        }
        let _ = writeln!(md);
    }
    md
}

/// Table 6.1's rows for the adaptive cells over `base` (`hybrid` or `analytic`) against the base
/// method's cells, with the thesis's ratios when `thesis`.
fn any_adaptive_table(md: &mut String, rows: &[Row], keys: &[(String, u32)], base: &str, thesis: bool) {
    use std::fmt::Write as _;
    let find = |scene: &str, scale: u32, method: &str| {
        rows.iter().find(|r| r.scene == scene && r.scatter_scale == scale && r.method == method)
    };
    let _ = writeln!(
        md,
        "| scene | scale | {base} fps | method | adaptive fps | speedup | thesis | coverage | true change | frames | differing px (max) | max abs diff | adaptive ms | ideal ms | actual/ideal |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut any = false;
    for (scene, scale) in keys {
        let hybrid = find(scene, *scale, base);
        for r in rows.iter().filter(|r| {
            &r.scene == scene && r.scatter_scale == *scale && r.method == "adaptive" && r.base == Some(base)
        }) {
            any = true;
            let speedup = hybrid.map(|h| h.frame_ms_median / r.frame_ms_median);
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {:.2} | {} | {} | {} | {} | {} | {} | {} | {:.1} | {} | {} |",
                scene,
                scale,
                fmt_opt(hybrid.map(|h| h.fps), |v| format!("{v:.2}")),
                r.variant,
                r.fps,
                fmt_opt(speedup, |v| format!("{v:.2}×")),
                fmt_opt(thesis_ratio(scene).filter(|_| thesis), |v| format!("{v:.2}×")),
                percent(r.coverage_mean),
                fmt_opt(r.true_change_mean, percent),
                r.arms.iter().map(|(k, v)| format!("{k} {v}")).collect::<Vec<_>>().join(", "),
                r.differing_pixels_max.map(|d| d.to_string()).unwrap_or_else(|| "—".into()),
                fmt_opt(r.max_abs_diff, |v| if v == 0.0 { "0".into() } else { format!("{v:.3e}") }),
                r.frame_ms_median,
                fmt_opt(r.ideal_ms, |v| format!("{v:.1}")),
                fmt_opt(r.actual_over_ideal, |v| format!("{v:.2}")),
            );
        }
    }
    if !any {
        let _ = writeln!(md, "| (no adaptive method measured) |||||||||||||| ");
    }
    let _ = writeln!(md);
}
