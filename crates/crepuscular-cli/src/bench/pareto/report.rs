//! `pareto.md`: the run and the references' convergence, a table per scene with the
//! Pareto-optimal configurations marked, the temporal configurations beside their twins, the
//! closing comparison of ours against the peers, and analytic against the cheapest hybrid
//! configuration at equal or lower error.
//!
//! No paper: the report's layout is ours (the peers follow Wronski 2014 and Hillaire 2015, see
//! [`super`]).

use crepuscular::renderer::Method;

use super::{skipped_lines, twin, ParetoRow, ParetoRun, SceneReference, Side};

fn pct(v: f64) -> String {
    let p = v * 100.0;
    if p.abs() >= 0.01 || p == 0.0 {
        format!("{p:.3} %")
    } else {
        format!("{p:.2e} %")
    }
}

fn opt_pct(v: Option<f64>) -> String {
    v.map(pct).unwrap_or_else(|| "–".into())
}

/// Where peers stand on the Pareto front below `limit` error (infinite: the whole front), per
/// scene, in words.
pub(super) fn closing_note(run: &ParetoRun, limit: f64) -> Vec<String> {
    let scope =
        if limit.is_finite() { format!("below {:.0} % error", limit * 100.0) } else { "at any error".to_string() };
    let mut lines = Vec::new();
    for reference in &run.references {
        let rows: Vec<&ParetoRow> = run.results.iter().filter(|r| r.scene == reference.scene).collect();
        let peers_on_front: Vec<&&ParetoRow> =
            rows.iter().filter(|r| r.pareto && r.side == Side::Peer && r.lsctr_error_mean < limit).collect();
        if peers_on_front.is_empty() {
            lines.push(format!("**{}**: {scope} the Pareto front is ours alone.", reference.scene));
            continue;
        }
        let mut parts = Vec::new();
        for p in peers_on_front {
            // Our cheapest configuration at least as accurate as the peer's.
            let ours = rows
                .iter()
                .filter(|r| r.side == Side::Ours && r.lsctr_error_mean <= p.lsctr_error_mean)
                .min_by(|a, b| a.frame_ms_median.total_cmp(&b.frame_ms_median));
            parts.push(match ours {
                Some(o) => format!(
                    "{} ({}) reaches {} in {:.0} ms, where ours needs {} ({}) at {:.0} ms: the peer is {:.2}× faster there",
                    p.family,
                    p.knob,
                    pct(p.lsctr_error_mean),
                    p.frame_ms_median,
                    o.family,
                    o.knob,
                    o.frame_ms_median,
                    o.frame_ms_median / p.frame_ms_median
                ),
                None => format!(
                    "{} ({}) reaches {} in {:.0} ms, which none of our configurations reaches",
                    p.family,
                    p.knob,
                    pct(p.lsctr_error_mean),
                    p.frame_ms_median
                ),
            });
        }
        lines.push(format!("**{}**: a peer is on the front {scope}: {}.", reference.scene, parts.join("; ")));
    }
    lines
}

/// Analytic against hybrid at equal or lower error, per scene and analytic configuration: the
/// cheapest hybrid configuration (any march step and scatter scale) whose mean `Lsctr` error
/// against the reference is at most analytic's, and the ratio of their frame times (where none
/// is that accurate, the most accurate one), as table rows.
pub(super) fn analytic_note(references: &[SceneReference], results: &[ParetoRow]) -> Vec<String> {
    let mut lines = Vec::new();
    for reference in references {
        let rows: Vec<&ParetoRow> = results.iter().filter(|r| r.scene == reference.scene).collect();
        for a in rows.iter().filter(|r| r.method == Method::Analytic.name()) {
            let hybrid = rows
                .iter()
                .filter(|r| r.method == Method::Hybrid.name() && r.lsctr_error_mean <= a.lsctr_error_mean)
                .min_by(|x, y| x.frame_ms_median.total_cmp(&y.frame_ms_median));
            // None as accurate: beside the most accurate hybrid configuration instead.
            let beside = match hybrid {
                Some(h) => Some((h, "")),
                None => rows
                    .iter()
                    .filter(|r| r.method == Method::Hybrid.name())
                    .min_by(|x, y| x.lsctr_error_mean.total_cmp(&y.lsctr_error_mean))
                    .map(|h| (h, "none reaches it; the most accurate: ")),
            };
            lines.push(match beside {
                Some((h, prefix)) => format!(
                    "| {} | {}, {} | {} | {:.0} | {prefix}{} ({}) | {} | {:.0} | {:.2}× |",
                    reference.scene,
                    a.family,
                    a.knob,
                    pct(a.lsctr_error_mean),
                    a.frame_ms_median,
                    h.family,
                    h.knob,
                    pct(h.lsctr_error_mean),
                    h.frame_ms_median,
                    h.frame_ms_median / a.frame_ms_median
                ),
                None => format!(
                    "| {} | {}, {} | {} | {:.0} | no hybrid configuration | – | – | – |",
                    reference.scene,
                    a.family,
                    a.knob,
                    pct(a.lsctr_error_mean),
                    a.frame_ms_median
                ),
            });
        }
    }
    lines
}

/// Flicker and ghosting of the temporal configurations beside their twins': what reusing last
/// frame adds.
fn temporal_table(run: &ParetoRun) -> String {
    let mut s = String::from("Temporal artefacts: each temporal configuration beside the same configuration recomputed every frame (its twin), over the scene's first frames; added = its ghosting − the twin's.\n\n| scene | configuration | knob | flicker | twin's flicker | ghosting | twin's ghosting | added ghosting |\n|---|---|---|---|---|---|---|---|\n");
    for r in &run.results {
        let Some(t) = twin(&r.family) else { continue };
        let Some(other) = run.results.iter().find(|o| o.scene == r.scene && o.family == t && o.knob == r.knob) else {
            continue;
        };
        let added = r.ghosting.zip(other.ghosting).map(|(a, b)| a - b);
        s.push_str(&format!(
            "| {} | {} (twin: {}) | {} | {} | {} | {} | {} | {} |\n",
            r.scene,
            r.family,
            t,
            r.knob,
            opt_pct(r.flicker),
            opt_pct(other.flicker),
            opt_pct(r.ghosting),
            opt_pct(other.ghosting),
            added.map(|a| if a == 0.0 { "0 (bit-exact)".to_string() } else { pct(a) }).unwrap_or_else(|| "–".into())
        ));
    }
    s.push('\n');
    s
}

/// `pareto.md`: the run, the references' convergence, a table per scene, the closing note.
pub(in crate::bench) fn markdown(run: &ParetoRun) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "- adapter: {} ({}, {:?}, {})\n- size: {}x{}\n- frames: {} per configuration (frames 0–{} of each scene), after {} warm-up frame(s) and a history reset (a temporal froxel configuration: its first frame {} times, its history kept)\n- run time: {:.0} s ({:.1} min)\n\n",
        run.adapter.name,
        run.adapter.backend,
        run.adapter.device_type,
        run.adapter.driver_info,
        run.size[0],
        run.size[1],
        run.frames,
        run.frames.saturating_sub(1),
        run.warmup,
        run.warmup.max(super::HISTORY_WARMUP),
        run.wall_s,
        run.wall_s / 60.0
    ));
    s.push_str("Reference convergence (`naive` at step/8 against step/16, first frame, relative L1 of Lsctr):\n\n| scene | reference step | step/8 vs step/16 | reference ms/frame |\n|---|---|---|---|\n");
    for r in &run.references {
        s.push_str(&format!(
            "| {} | {:.4} m | {} | {:.0} |\n",
            r.scene,
            r.step_m,
            pct(r.convergence),
            r.frame_ms_median
        ));
    }
    for reference in &run.references {
        s.push_str(&format!(
            "\n### {}\n\n![error against frame time, {}](images/pareto-{}.png)\n\n",
            reference.scene, reference.scene, reference.scene
        ));
        s.push_str("| | family | knob | ms/frame (median) | GPU ms per pass (median) | Lsctr error mean | worst | FLIP mean | worst | flicker | ghosting |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
        let mut rows: Vec<&ParetoRow> = run.results.iter().filter(|r| r.scene == reference.scene).collect();
        rows.sort_by(|a, b| a.frame_ms_median.total_cmp(&b.frame_ms_median));
        for r in rows {
            let passes: Vec<String> = r.passes_ms.iter().map(|(n, t)| format!("{n} {t:.1}")).collect();
            s.push_str(&format!(
                "| {} | {}{} | {} | {:.0} | {} | {} | {} | {:.4} | {:.4} | {} | {} |\n",
                if r.pareto { "★" } else { "" },
                r.family,
                if r.side == Side::Peer { " (peer)" } else { "" },
                r.knob,
                r.frame_ms_median,
                passes.join(", "),
                pct(r.lsctr_error_mean),
                pct(r.lsctr_error_worst),
                r.flip_mean,
                r.flip_worst,
                opt_pct(r.flicker),
                opt_pct(r.ghosting)
            ));
        }
        let skipped = skipped_lines(&run.skipped, &reference.scene);
        if !skipped.is_empty() {
            s.push('\n');
        }
        for line in skipped {
            s.push_str(&format!("Skipped {line}\n"));
        }
    }
    s.push_str(
        "\n★: Pareto-optimal (no other configuration of the scene is both faster and lower in mean Lsctr error).\n\n",
    );
    s.push_str(&temporal_table(run));
    for line in closing_note(run, 0.02) {
        s.push_str(&format!("- {line}\n"));
    }
    s.push_str("\nThe whole front, the fast end included:\n\n");
    for line in closing_note(run, f64::INFINITY) {
        s.push_str(&format!("- {line}\n"));
    }
    let analytic = analytic_note(&run.references, &run.results);
    if !analytic.is_empty() {
        s.push_str("\nAnalytic at equal or lower error: each analytic configuration against the cheapest hybrid configuration (any step, any scale) whose mean Lsctr error is at most analytic's; speedup = hybrid ms / analytic ms.\n\n| scene | analytic | error | ms/frame | cheapest hybrid at ≤ its error | error | ms/frame | speedup |\n|---|---|---|---|---|---|---|---|\n");
        for line in analytic {
            s.push_str(&line);
            s.push('\n');
        }
    }
    s
}
