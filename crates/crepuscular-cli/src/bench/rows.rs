//! `bench.json`: one [`Row`] per measured cell (the keys of README.md, "Command line"), the points of Figure 5.2,
//! the run's [`RunInfo`], and the limit of docs/BENCHMARKS.md, "Adaptive against hybrid" ([`fill_ideal`]).
//!
//! No paper: command-line plumbing.

use crepuscular::gpu::AdapterSummary;
// The passes that are not part of an adaptive frame's fixed cost (the limit of docs/BENCHMARKS.md, "Adaptive against hybrid"): those
// that depend on how the frame was rendered, as the schedule counts them ("stencil" is the
// mask's stencil of the fragment form of the masked scattering, when that runs).
use crepuscular::renderer::ARM_PASSES as VARIABLE_PASSES;
use serde::Serialize;

use super::args::MethodSpec;
use super::measure::{FrameRecord, Reference};
use crate::render::median_p95;

/// A JSON object whose keys keep their insertion order (pass names in frame order).
pub(super) struct OrderedMap(pub(super) Vec<(String, f64)>);

impl Serialize for OrderedMap {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl OrderedMap {
    pub(super) fn get(&self, key: &str) -> Option<f64> {
        self.0.iter().find(|(k, _)| k == key).map(|(_, v)| *v)
    }
}

/// One row of `bench.json`'s `results`.
#[derive(Serialize)]
pub(super) struct Row {
    pub(super) scene: String,
    /// `naive`, `hybrid` or `adaptive`.
    pub(super) method: &'static str,
    /// The `--methods` name, e.g. `adaptive-exact-inf`.
    pub(super) variant: String,
    /// The adaptive method's base method (`hybrid` or `analytic`; `None` for the others).
    pub(super) base: Option<&'static str>,
    pub(super) mask: Option<&'static str>,
    pub(super) reuse: serde_json::Value,
    pub(super) scatter_scale: u32,
    pub(super) frames: usize,
    pub(super) frame_ms_median: f64,
    /// Mean frame time: every timed frame counts, the schedule's exploration included.
    pub(super) frame_ms_mean: f64,
    pub(super) frame_ms_p95: f64,
    pub(super) fps: f64,
    pub(super) coverage_mean: f64,
    /// Mean fraction of pixels inside the dispatched 8×8 tiles.
    pub(super) tile_coverage_mean: f64,
    /// Mean coverage over the frames the mask chose (the full recomputes left out).
    pub(super) masked_coverage_mean: Option<f64>,
    pub(super) true_change_mean: Option<f64>,
    pub(super) passes_ms: OrderedMap,
    pub(super) differing_pixels_max: Option<usize>,
    pub(super) max_abs_diff: Option<f64>,
    pub(super) full_frames: usize,
    /// Timed frames per way of rendering (full, thesis, or the exact mask's precision).
    pub(super) arms: std::collections::BTreeMap<&'static str, usize>,
    pub(super) ideal_ms: Option<f64>,
    pub(super) actual_over_ideal: Option<f64>,
    /// Wall time of the cell (renderer creation, warm-up, timed frames, checks), seconds.
    pub(super) wall_s: f64,
}

/// Median per pass over the frames, in first-seen order.
fn median_passes(records: &[FrameRecord]) -> OrderedMap {
    let mut names: Vec<&'static str> = Vec::new();
    for r in records {
        for (name, _) in &r.passes_ms {
            if !names.contains(name) {
                names.push(name);
            }
        }
    }
    OrderedMap(
        names
            .into_iter()
            .map(|name| {
                let v: Vec<f64> =
                    records.iter().filter_map(|r| r.passes_ms.iter().find(|(n, _)| *n == name).map(|p| p.1)).collect();
                (name.to_string(), median_p95(&v).0)
            })
            .collect(),
    )
}

/// The row of one cell from its timed frames.
pub(super) fn summarize(
    scene: &str,
    spec: &MethodSpec,
    scale: u32,
    records: &[FrameRecord],
    reference: Option<&Reference>,
    wall_s: f64,
) -> Row {
    let times: Vec<f64> = records.iter().map(|r| r.frame_ms).collect();
    let (median, p95) = median_p95(&times);
    let n = records.len().max(1) as f64;
    Row {
        scene: scene.to_string(),
        method: spec.method.name(),
        variant: spec.label(),
        base: spec.is_adaptive().then(|| spec.base.name()),
        mask: spec.mask,
        reuse: spec.reuse_json(),
        scatter_scale: scale,
        frames: records.len(),
        frame_ms_median: median,
        frame_ms_mean: times.iter().sum::<f64>() / n,
        frame_ms_p95: p95,
        fps: if median > 0.0 { 1000.0 / median } else { 0.0 },
        coverage_mean: records.iter().map(|r| r.coverage).sum::<f64>() / n,
        tile_coverage_mean: records.iter().map(|r| r.tile_coverage).sum::<f64>() / n,
        masked_coverage_mean: {
            let masked: Vec<f64> = records.iter().filter(|r| !r.full).map(|r| r.coverage).collect();
            (!masked.is_empty()).then(|| masked.iter().sum::<f64>() / masked.len() as f64)
        },
        true_change_mean: reference.and_then(Reference::true_change_mean),
        passes_ms: median_passes(records),
        differing_pixels_max: records.iter().filter_map(|r| r.differing_pixels).max(),
        max_abs_diff: records.iter().filter_map(|r| r.max_abs_diff).reduce(f64::max),
        full_frames: records.iter().filter(|r| r.full).count(),
        arms: records.iter().fold(Default::default(), |mut m, r| {
            *m.entry(r.arm).or_insert(0) += 1;
            m
        }),
        ideal_ms: None,
        actual_over_ideal: None,
        wall_s,
    }
}

/// The limit of docs/BENCHMARKS.md, "Adaptive against hybrid" for every adaptive row: its fixed passes plus its mean coverage times
/// its base method's row's scattering time (hybrid or analytic; same scene and scale).
pub(super) fn fill_ideal(rows: &mut [Row]) {
    let base_scatter: Vec<(String, u32, &'static str, Option<f64>)> = rows
        .iter()
        .filter(|r| r.method == "hybrid" || r.method == "analytic")
        .map(|r| (r.scene.clone(), r.scatter_scale, r.method, r.passes_ms.get("scatter")))
        .collect();
    for row in rows.iter_mut().filter(|r| r.method == "adaptive") {
        let Some(scatter) = base_scatter
            .iter()
            .find(|h| h.0 == row.scene && h.1 == row.scatter_scale && Some(h.2) == row.base)
            .and_then(|h| h.3)
        else {
            continue;
        };
        if row.passes_ms.0.is_empty() {
            continue;
        }
        let fixed: f64 =
            row.passes_ms.0.iter().filter(|(k, _)| !VARIABLE_PASSES.contains(&k.as_str())).map(|(_, v)| v).sum();
        let ideal = fixed + row.coverage_mean * scatter;
        if ideal > 0.0 {
            row.ideal_ms = Some(ideal);
            row.actual_over_ideal = Some(row.frame_ms_median / ideal);
        }
    }
}

/// One point of Figure 5.2.
#[derive(Serialize)]
pub(super) struct Figure52Row {
    pub(super) mask: &'static str,
    pub(super) reuse: serde_json::Value,
    pub(super) fps: f64,
    pub(super) frame_ms_median: f64,
    pub(super) coverage_mean: f64,
    pub(super) differing_pixels_max: Option<usize>,
}

/// The whole of `bench.json`: the run's facts, then the rows.
#[derive(Serialize)]
pub(super) struct BenchJson<'a> {
    #[serde(flatten)]
    pub(super) info: &'a RunInfo<'a>,
    pub(super) results: &'a [Row],
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) figure52: Option<&'a [Figure52Row]>,
}

/// What every output states at its top (and bench.json's first keys).
#[derive(Serialize)]
pub(super) struct RunInfo<'a> {
    pub(super) adapter: &'a AdapterSummary,
    pub(super) size: [u32; 2],
    pub(super) frames: u32,
    pub(super) warmup: u32,
    /// Whether adaptive cells were checked against the full recompute.
    pub(super) checked: bool,
    /// What was asked for but is not in this build, and similar remarks.
    pub(super) notes: &'a [String],
    /// Wall time of the whole bench, seconds.
    pub(super) wall_s: f64,
}

#[cfg(test)]
mod tests {
    use crepuscular::renderer::{Base, Method};

    use super::*;

    #[test]
    fn ideal_is_fixed_passes_plus_coverage_times_hybrid_scatter() {
        let records = |passes: Vec<(&'static str, f64)>, coverage: f64| {
            vec![FrameRecord {
                frame_ms: 100.0,
                passes_ms: passes,
                coverage,
                tile_coverage: coverage,
                full: false,
                arm: "fine",
                differing_pixels: None,
                max_abs_diff: None,
            }]
        };
        let hybrid = MethodSpec { method: Method::Hybrid, base: Base::Hybrid, mask: None, reuse: None, filter: None };
        let adaptive = MethodSpec {
            method: Method::Adaptive,
            base: Base::Hybrid,
            mask: Some("exact"),
            reuse: Some(3),
            filter: None,
        };
        let mut rows = vec![
            summarize("dragon", &hybrid, 1, &records(vec![("surface", 10.0), ("scatter", 80.0)], 1.0), None, 0.0),
            summarize(
                "dragon",
                &adaptive,
                1,
                &records(vec![("surface", 10.0), ("mask", 5.0), ("changed texels", 2.0), ("scatter", 30.0)], 0.25),
                None,
                0.0,
            ),
        ];
        fill_ideal(&mut rows);
        assert!(rows[0].ideal_ms.is_none());
        assert_eq!(rows[1].ideal_ms, Some(10.0 + 0.25 * 80.0));
        assert_eq!(rows[1].actual_over_ideal, Some(100.0 / 30.0));
    }
}
