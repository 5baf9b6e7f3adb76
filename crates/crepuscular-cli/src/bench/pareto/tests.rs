use super::report::analytic_note;
use super::*;

fn row(ms: f64, error: f64) -> ParetoRow {
    ParetoRow {
        scene: "s".into(),
        family: "f".into(),
        knob: "k".into(),
        side: Side::Ours,
        method: "naive",
        frame_ms_median: ms,
        passes_ms: Vec::new(),
        lsctr_error_mean: error,
        lsctr_error_worst: error,
        flip_mean: 0.0,
        flip_worst: 0.0,
        flicker: None,
        ghosting: None,
        pareto: false,
    }
}

#[test]
fn pareto_front_keeps_only_the_unbeaten() {
    let mut rows = vec![row(10.0, 0.05), row(20.0, 0.01), row(15.0, 0.06), row(30.0, 0.01), row(5.0, 0.2)];
    mark_pareto(&mut rows);
    let front: Vec<bool> = rows.iter().map(|r| r.pareto).collect();
    // 15 ms at 6 % is beaten by 10 ms at 5 %; 30 ms at 1 % by 20 ms at 1 %.
    assert_eq!(front, [true, true, false, false, true]);
}

#[test]
fn analytic_is_set_against_the_cheapest_hybrid_at_most_as_far_off() {
    let with = |family: &str, knob: &str, method, ms, error| ParetoRow {
        family: family.into(),
        knob: knob.into(),
        method,
        ..row(ms, error)
    };
    let rows = vec![
        with("analytic", "scale 1", "analytic", 300.0, 0.001),
        with("analytic", "scale 2", "analytic", 100.0, 0.004),
        with("hybrid", "step 0.04", "hybrid", 800.0, 0.0035),
        with("hybrid ×2", "step 0.08", "hybrid", 400.0, 0.004),
        with("hybrid ×4", "step 0.08", "hybrid", 200.0, 0.01),
        // Not hybrid: never the comparison, however cheap and accurate.
        with("naive", "step 0.04", "naive", 10.0, 0.0001),
    ];
    let reference = SceneReference { scene: "s".into(), step_m: 0.005, convergence: 0.0, frame_ms_median: 0.0 };
    let lines = analytic_note(&[reference], &rows);
    assert_eq!(lines.len(), 2);
    // Scale 1: no hybrid as accurate; set beside the most accurate (800 ms: 2.67×).
    assert!(lines[0].contains("none reaches it; the most accurate: hybrid (step 0.04)"), "{}", lines[0]);
    assert!(lines[0].ends_with("| 2.67× |"), "{}", lines[0]);
    // Scale 2: at equal error the ×2 (400 ms) is cheaper than step 0.04 (800 ms): 4.00×.
    assert!(lines[1].contains("| hybrid ×2 (step 0.08) |") && lines[1].ends_with("| 4.00× |"), "{}", lines[1]);
}

#[test]
fn relative_l1_over_selected_pixels() {
    let r = [[1.0, 1.0, 1.0], [2.0, 2.0, 2.0]];
    let a = [[1.5, 1.0, 1.0], [2.0, 2.0, 2.0]];
    assert!((relative_l1(&a, &r, None) - 0.5 / 9.0).abs() < 1e-12);
    assert_eq!(relative_l1(&a, &r, Some(&[false, true])), 0.0);
}

#[test]
fn every_marching_method_gets_the_scales_and_froxel_a_grid_in_two_dimensions() {
    let scene = crepuscular::scene::builtin::resolve_scene("dragon").unwrap();
    let (configs, skipped) = sweep(&scene, [64, 36], false);
    assert!(skipped.is_empty(), "{}", skipped.len());
    let scales = |family: &str| -> Vec<u32> {
        configs.iter().filter(|c| c.family == family).map(|c| c.options.scatter_scale.divisor()).collect()
    };
    for (family, scale) in [("naive ×2", 2), ("naive ×4", 4), ("raymarch ×2", 2), ("raymarch ×4", 4)] {
        let s = scales(family);
        assert!(!s.is_empty() && s.iter().all(|&d| d == scale), "{family}: {s:?}");
    }
    // Every tile at several slice counts, the engines' defaults named by their knob.
    for tile in [16, 8, 4] {
        let slices: Vec<u32> = configs
            .iter()
            .filter(|c| c.family == format!("froxel {tile} px"))
            .map(|c| c.options.froxel.slices)
            .collect();
        assert!(
            slices.len() >= 4
                && configs
                    .iter()
                    .filter(|c| c.family == format!("froxel {tile} px"))
                    .all(|c| c.options.froxel.tile == tile),
            "{tile}: {slices:?}"
        );
    }
    let knob = |family: &str, slices: u32| {
        configs.iter().find(|c| c.family == family && c.options.froxel.slices == slices).map(|c| c.knob.clone())
    };
    assert_eq!(knob("froxel 16 px", 64).as_deref(), Some("64 slices (Unreal's default)"));
    assert_eq!(knob("froxel 8 px", 64).as_deref(), Some("64 slices (≈ Godot's default)"));
    // The temporal configurations: history 0.9, each with its twin recomputed every frame.
    for c in configs.iter().filter(|c| c.options.froxel.history > 0.0) {
        let t = twin(&c.family).unwrap_or_else(|| panic!("{} has no twin", c.family));
        assert!(configs.iter().any(|o| o.family == t && o.knob == c.knob && o.options.froxel.history == 0.0), "{t}");
    }
    // --temporal-only keeps the temporal configurations and their twins, nothing else of froxel.
    let (temporal, _) = sweep(&scene, [64, 36], true);
    let froxels: Vec<(&str, &str)> = temporal
        .iter()
        .filter(|c| c.family.starts_with("froxel"))
        .map(|c| (c.family.as_str(), c.knob.as_str()))
        .collect();
    assert_eq!(froxels.len(), 4, "{froxels:?}");
}

#[test]
fn twins_are_the_same_configuration_without_reuse() {
    assert_eq!(twin("adaptive-exact-inf"), Some("analytic"));
    assert_eq!(twin("adaptive-exact-inf hybrid"), Some("hybrid"));
    assert_eq!(twin("froxel 16 px history 0.9"), Some("froxel 16 px"));
    assert_eq!(twin("froxel 8 px"), None);
    assert_eq!(twin("raymarch history 0.9"), None);
}
