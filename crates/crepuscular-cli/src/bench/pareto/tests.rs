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
