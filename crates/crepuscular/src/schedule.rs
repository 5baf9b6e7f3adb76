//! Which way each adaptive frame is rendered, chosen by measured cost: a full recompute, or the
//! mask at one of its precisions (the automatic fallback of docs/ALGORITHM.md, "Temporal reuse", generalised). No paper: the
//! thesis predicts the fallback from coverage alone (§4.3); this measures it.
//!
//! The ways ("arms") are those a [`Schedule`] is built with: always [`Arm::Full`], and one
//! masked arm per mask precision allowed. With the exact mask every arm gives the same bits, so
//! the choice changes only the cost, and the schedule runs the arm that measured cheapest.
//!
//! - **Cost.** What the renderer reports per frame: the part of the frame that depends on the
//!   arm (its wall time less the GPU time of the passes every arm runs alike, see
//!   [`crate::options::ARM_PASSES`]), so that the noise of the fixed passes — on a loaded
//!   CPU rasteriser larger than the differences between arms — does not decide. An arm's
//!   estimate is the lowest of its last [`SAMPLES`] costs in a row as the chosen arm (a try, a
//!   probe or a forced frame starts it afresh: what it cost before may belong to another
//!   motion): the noise of a shared machine only ever adds time (contention, a cold cache), so
//!   the lowest sample is the nearest, and the arm that runs every frame is not made to lose by
//!   a few slow frames in a row. Every frame counts, the first included (one that ran slow
//!   loses once, and its probe corrects it), so no frame is spent uncounted.
//! - **Margin.** A masked arm replaces the full one only when cheaper by [`MARGIN`] of the full
//!   arm's cost: where masking saves less than that, the noise could as well have made it
//!   lose, and the full arm is what `adaptive` must never lose to.
//! - **Exploration.** An arm not measured yet is tried once — a finer precision only once the
//!   one just coarser is the cheapest arm: a finer test costs more, so it can only pay where
//!   masking pays already. An arm that is not the cheapest is re-measured now and then (a
//!   probe), after [`PROBE_INTERVAL`] frames, the wait doubling with every probe that does not
//!   win, up to [`PROBE_INTERVAL_MAX`], and never before the frames its last loss over
//!   [`PROBE_BUDGET`] (an arm that lost by 20 % waits 20 frames): the cost of probing is spread
//!   ever thinner, and a change in the motion is still noticed. The chosen arm that loses its
//!   place by its own frames (its cost rose, or the machine slowed) gets a rematch the next
//!   frame, so that a run of slow frames does not hand the frames to a dearer arm.
//! - **Prediction.** A masked arm costs its mask passes plus the scattering of the pixels it
//!   selects; where its mask passes alone (timed on its last frame) cost as much as the whole
//!   full arm, it cannot pay at any coverage and is not probed at all, until the full arm's
//!   cost grows past them.
//! - **Coverage.** A masked arm whose last coverage passed the coverage threshold is not chosen
//!   (only probed): the prediction rule of the thesis-era fallback, kept because it needs no
//!   timing.

use crate::options::Arm;

/// Frames an arm that lost waits before its first probe.
pub const PROBE_INTERVAL: u32 = 8;
/// The longest wait between probes of an arm.
pub const PROBE_INTERVAL_MAX: u32 = 64;
/// Fraction of the full arm's cost by which a masked arm must be cheaper to replace it: on
/// lavapipe the arm-dependent part of a frame (the scattering) varies by about this much
/// between frames that do the same work even on a quiet machine (docs/BENCHMARKS.md, "adaptive
/// never loses"), so a smaller saving is not told apart from noise.
pub const MARGIN: f64 = 0.03;
/// Costs an arm's estimate is the lowest of: on a loaded machine two slow frames in a row are
/// common (about one frame in three is slowed here), three much rarer.
pub const SAMPLES: usize = 3;
/// Fraction of the cheapest arm's cost that probing a dearer arm may cost per frame, on
/// average: an arm that lost by a fraction `L` waits at least `L / PROBE_BUDGET` frames.
pub const PROBE_BUDGET: f64 = 0.01;

#[derive(Clone, Debug)]
struct ArmState {
    arm: Arm,
    /// Frames it ran.
    runs: u32,
    /// Its last [`SAMPLES`] costs (ms), the newest first.
    last: [Option<f64>; SAMPLES],
    /// GPU time of its mask passes on its last frame (ms; masked arms, with timestamps).
    mask_ms: Option<f64>,
    /// Coverage of its last frame (masked arms).
    coverage: f64,
    /// Frames left before its next probe, and the wait after its next lost probe.
    wait: u32,
    interval: u32,
    /// Frames since it last ran.
    since: u32,
    /// Whether its next probe is a rematch (see [`Schedule::record`]), due at once.
    rematch: bool,
}

impl ArmState {
    /// The estimated cost: the lowest of the last [`SAMPLES`] (see the module's "Cost").
    fn cost(&self) -> Option<f64> {
        self.last.iter().flatten().copied().reduce(f64::min)
    }
}

/// The arms, their measured costs and the probe schedule.
#[derive(Clone, Debug)]
pub struct Schedule {
    arms: Vec<ArmState>,
    /// Coverage above which a masked arm is not chosen; `> 1`: the full arm is never chosen
    /// (the fallback is off) and coverage does not matter.
    threshold: f64,
}

impl Schedule {
    /// A schedule over the full arm and `masked` (in the order they are tried first).
    pub fn new(masked: &[Arm], threshold: f64) -> Self {
        let arms = std::iter::once(Arm::Full)
            .chain(masked.iter().copied())
            .map(|arm| ArmState {
                arm,
                runs: 0,
                last: [None; SAMPLES],
                mask_ms: None,
                coverage: 0.0,
                wait: 0,
                interval: PROBE_INTERVAL,
                since: 0,
                rematch: false,
            })
            .collect();
        Self { arms, threshold }
    }

    fn fallback_enabled(&self) -> bool {
        self.threshold <= 1.0
    }

    /// The full arm's estimated cost, when it may run and was measured.
    fn full_cost(&self) -> Option<f64> {
        self.arms.iter().find(|a| a.arm == Arm::Full).filter(|_| self.fallback_enabled()).and_then(ArmState::cost)
    }

    /// Whether arm `i` may be run at all (the full arm only with the fallback on).
    fn candidate(&self, i: usize) -> bool {
        self.arms[i].arm != Arm::Full || self.fallback_enabled()
    }

    /// Whether masked arm `i` cannot pay at any coverage: its mask passes alone cost as much
    /// as the full arm (see the module's "Prediction").
    fn cannot_pay(&self, i: usize) -> bool {
        let a = &self.arms[i];
        a.arm != Arm::Full && matches!((a.mask_ms, self.full_cost()), (Some(m), Some(full)) if m >= full)
    }

    /// Whether arm `i` may be chosen as the cheapest.
    fn eligible(&self, i: usize) -> bool {
        let a = &self.arms[i];
        self.candidate(i)
            && !self.cannot_pay(i)
            && (a.arm == Arm::Full || !self.fallback_enabled() || a.coverage <= self.threshold)
    }

    /// The measured cheapest eligible arm, the full arm's cost taken `MARGIN` lower (a masked
    /// arm must beat it by that much).
    fn best(&self) -> Option<usize> {
        (0..self.arms.len())
            .filter(|&i| self.eligible(i))
            .filter_map(|i| {
                let a = &self.arms[i];
                a.cost().map(|ms| (i, if a.arm == Arm::Full { ms * (1.0 - MARGIN) } else { ms }))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }

    /// Whether arm `i`, not measured yet, is to be tried: the full arm and the first masked arm
    /// always, a finer precision once the arm just before it is the cheapest (or once begun).
    fn open(&self, i: usize) -> bool {
        let first_masked = self.arms.iter().position(|a| a.arm != Arm::Full).unwrap_or(0);
        i <= first_masked || self.arms[i].runs > 0 || self.best() == Some(i - 1)
    }

    /// Whether arm `i` is to be tried next: not measured yet, and open.
    fn untried(&self, i: usize) -> bool {
        self.candidate(i) && self.arms[i].cost().is_none() && self.open(i)
    }

    /// Frames arm `i` must wait since it last ran so that probing it costs at most
    /// [`PROBE_BUDGET`] of the cheapest arm's cost per frame: its last loss over the budget.
    fn budget_wait(&self, i: usize, best: Option<usize>) -> u32 {
        let (Some(ms), Some(best_ms)) = (self.arms[i].cost(), best.and_then(|b| self.arms[b].cost())) else {
            return 0;
        };
        let frames = (ms - best_ms) / (PROBE_BUDGET * best_ms);
        if frames.is_finite() && frames > 0.0 {
            (frames.ceil() as u32).min(PROBE_INTERVAL_MAX)
        } else {
            0
        }
    }

    /// Whether measured arm `i` is to be probed `ahead` frames from now (0: now): not the
    /// cheapest, able to pay, and a rematch or its wait over (both the doubling one and the
    /// budget's).
    fn due_in(&self, i: usize, best: Option<usize>, ahead: u32) -> bool {
        let a = &self.arms[i];
        self.candidate(i)
            && Some(i) != best
            && a.cost().is_some()
            && !self.cannot_pay(i)
            && (a.rematch || (a.wait <= ahead && a.since + ahead >= self.budget_wait(i, best)))
    }

    /// The arm to run next (when the frame is free to reuse at all).
    pub fn next(&self) -> Arm {
        let candidates = (0..self.arms.len()).filter(|&i| self.candidate(i));
        // Untried arms first, then a probe that is due, then the cheapest.
        let untried = candidates.clone().find(|&i| self.untried(i));
        let best = self.best();
        let due = candidates.clone().find(|&i| self.due_in(i, best, 0));
        let i = untried.or(due).or(best).unwrap_or_else(|| candidates.clone().next().unwrap_or(0));
        self.arms[i].arm
    }

    /// Takes in a finished frame rendered by `arm` (also when it was forced, such as a full
    /// frame without history): its cost (ms, or any measure proportional to it), the GPU time
    /// of its mask passes where timed (masked arms), and its coverage.
    pub fn record(&mut self, arm: Arm, cost: f64, mask_ms: Option<f64>, coverage: f64) {
        let Some(ran) = self.arms.iter().position(|a| a.arm == arm) else {
            return;
        };
        let before = self.best();
        let a = &mut self.arms[ran];
        a.runs += 1;
        a.coverage = coverage;
        if Some(ran) == before {
            // The chosen arm again: its costs in a row.
            a.last.rotate_right(1);
            a.last[0] = Some(cost);
        } else {
            // Tried, probed or forced: what it cost before may belong to another motion.
            a.last = [None; SAMPLES];
            a.last[0] = Some(cost);
        }
        if arm != Arm::Full {
            a.mask_ms = mask_ms;
        }
        let best = self.best();
        for (i, a) in self.arms.iter_mut().enumerate() {
            a.since = if i == ran { 0 } else { a.since + 1 };
            if i == ran {
                a.rematch = false;
            }
            if Some(i) == best {
                a.wait = 0;
                a.interval = PROBE_INTERVAL;
            } else if i == ran && Some(i) == before {
                // The chosen arm lost by its own frames (slow ones in a row, or its cost rose):
                // a rematch at once, which a run of noise does not win twice.
                a.wait = 0;
                a.rematch = true;
            } else if i == ran || Some(i) == before {
                // Just lost (ran and was not the cheapest, or was and is no longer): wait,
                // longer each time in a row.
                a.wait = a.interval;
                a.interval = (a.interval * 2).min(PROBE_INTERVAL_MAX);
            } else {
                a.wait = a.wait.saturating_sub(1);
            }
        }
    }

    /// Whether the frame after one rendered by `arm` may be masked, so that this frame's inputs
    /// must be kept as history for it: not when `arm` is the full one, the full arm is the
    /// cheapest, and no masked arm is untried or has its probe due after this frame. (A "no"
    /// makes the next frame full. Keeping history once cost copies of the shadow map and the
    /// screen-size inputs; its targets are now ping-pong pairs, so it costs nothing.)
    pub fn needs_history(&self, arm: Arm) -> bool {
        if arm != Arm::Full {
            return true;
        }
        let best = self.best();
        let full_best = best.is_some_and(|i| self.arms[i].arm == Arm::Full);
        !full_best
            || (0..self.arms.len()).any(|i| {
                let a = &self.arms[i];
                a.arm != Arm::Full && (self.untried(i) || self.due_in(i, best, 1))
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::options::Precision;

    const COARSE: Arm = Arm::Exact(Precision::Coarse);
    const RUNS: Arm = Arm::Exact(Precision::Runs);
    const FINE: Arm = Arm::Exact(Precision::Fine);

    /// What a synthetic frame cost: its arm-dependent cost (ms), its mask passes' time (ms;
    /// masked arms), its coverage.
    #[derive(Clone, Copy)]
    struct Cost(f64, f64, f64);

    /// A full frame of `ms`.
    fn full(ms: f64) -> Cost {
        Cost(ms, 0.0, 1.0)
    }

    /// A masked frame of `ms` whose mask passes took a fifth of it, at coverage 0.3.
    fn masked(ms: f64) -> Cost {
        Cost(ms, 0.2 * ms, 0.3)
    }

    /// Runs `frames` frames (the first full, as without history) with the cost of each arm at
    /// each frame; returns the arms run and the sum of their costs.
    fn run_costed(s: &mut Schedule, frames: usize, cost: impl Fn(usize, Arm) -> Cost) -> (Vec<Arm>, f64) {
        let mut total = 0.0;
        let arms = (0..frames)
            .map(|i| {
                let arm = if i == 0 { Arm::Full } else { s.next() };
                let Cost(ms, mask_ms, coverage) = cost(i, arm);
                s.record(arm, ms, (arm != Arm::Full).then_some(mask_ms), coverage);
                total += ms;
                arm
            })
            .collect();
        (arms, total)
    }

    fn run(s: &mut Schedule, frames: usize, cost: impl Fn(Arm) -> Cost) -> Vec<Arm> {
        run_costed(s, frames, |_, arm| cost(arm)).0
    }

    fn at(v: &[Arm], arm: Arm) -> Vec<usize> {
        v.iter().enumerate().filter(|(_, a)| **a == arm).map(|(i, _)| i).collect()
    }

    /// One-sided noise of a shared machine, the same for every arm at frame `i`: on about one
    /// frame in three, 5–40 % more time (contention only ever adds time); none on frames
    /// `quiet`. A fixed pseudo-random sequence, so that the tests are reproducible.
    fn noise(i: usize, quiet: &[usize]) -> f64 {
        if quiet.contains(&i) {
            return 1.0;
        }
        let h = (i as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(17);
        if h.is_multiple_of(3) {
            1.05 + 0.35 * ((h >> 8) % 1000) as f64 / 1000.0
        } else {
            1.0
        }
    }

    #[test]
    fn a_cheaper_mask_runs_from_its_first_frame_and_the_full_arm_is_probed_within_the_budget() {
        let mut s = Schedule::new(&[FINE], 0.85);
        let v = run(&mut s, 100, |a| if a == Arm::Full { full(100.0) } else { masked(60.0) });
        // Frame 0 is forced full, frame 1 tries the mask, which wins at once. The full arm
        // lost by 67 % of the mask's cost: a probe every 67 frames would cost 1 % a frame, so
        // it waits the longest wait, 64 frames (if the mask's cost rises, the mask's own
        // frames show it).
        assert_eq!(at(&v, Arm::Full), vec![0, 65]);
        let mut s = Schedule::new(&[FINE], 0.85);
        let v = run(&mut s, 60, |a| if a == Arm::Full { full(100.0) } else { masked(95.0) });
        // Lost by 5 %: the doubling waits, 8 then 16 frames.
        assert_eq!(at(&v, Arm::Full), vec![0, 10, 27]);
    }

    #[test]
    fn a_mask_that_never_pays_is_tried_at_most_three_times_in_thirty_frames() {
        let mut s = Schedule::new(&[FINE], 0.85);
        let v = run(&mut s, 30, |a| if a == Arm::Full { full(100.0) } else { masked(104.0) });
        // Lost by 4 %: tried once (frame 1), then probed after waits of 8 and 16 frames.
        assert_eq!(at(&v, FINE), vec![1, 10, 27]);
        let mut s = Schedule::new(&[FINE], 0.85);
        let v = run(&mut s, 30, |a| if a == Arm::Full { full(100.0) } else { masked(120.0) });
        // Lost by 20 %: probed only after 20 frames (1 % of a frame per frame).
        assert_eq!(at(&v, FINE), vec![1, 22]);
    }

    #[test]
    fn under_noise_a_mask_that_loses_by_a_little_costs_under_one_percent_over_thirty_frames() {
        // The mask costs 4 % more than the full arm (more than the margin: it truly loses);
        // every frame's cost carries the same one-sided noise. What the schedule spends over
        // 30 frames must stay within 1 % of the full arm alone on the same noise: it may try
        // the mask only a few times (3 frames × 4 % = 0.4 % of the cell).
        let mut s = Schedule::new(&[FINE], 0.85);
        let (v, total) = run_costed(&mut s, 30, |i, a| {
            let n = noise(i, &[]);
            if a == Arm::Full {
                full(100.0 * n)
            } else {
                masked(104.0 * n)
            }
        });
        let full_only: f64 = (0..30).map(|i| 100.0 * noise(i, &[])).sum();
        assert!(at(&v, FINE).len() <= 3, "{v:?}");
        assert!(total <= 1.01 * full_only, "{total} against {full_only} for the full arm alone: {v:?}");
    }

    #[test]
    fn three_slow_frames_in_a_row_do_not_hand_the_frames_to_a_dearer_mask() {
        // The full arm runs from frame 2; frames 14–16 run 30 % slow (the machine is busy):
        // the lowest of its last three costs reaches the mask's, it loses its place, and wins
        // it back at its rematch (frame 17) before the mask ran a frame.
        let mut s = Schedule::new(&[FINE], 0.85);
        let v = run_costed(&mut s, 30, |i, a| {
            let n = if (14..=16).contains(&i) { 1.3 } else { 1.0 };
            if a == Arm::Full {
                full(100.0 * n)
            } else {
                masked(104.0 * n)
            }
        })
        .0;
        assert_eq!(at(&v, FINE), vec![1, 10, 26], "{v:?}");
    }

    #[test]
    fn under_noise_a_mask_that_pays_is_found_on_its_first_frame_or_at_its_first_probe() {
        let cost = |i: usize, a: Arm, quiet: &[usize]| {
            let n = noise(i, quiet);
            if a == Arm::Full {
                full(100.0 * n)
            } else {
                masked(90.0 * n)
            }
        };
        // Its first frame ran at its true cost: it runs from then on (full probes aside).
        let mut s = Schedule::new(&[FINE], 0.85);
        let (v, total) = run_costed(&mut s, 30, |i, a| cost(i, a, &[0, 1]));
        assert_eq!(&v[..2], &[Arm::Full, FINE]);
        assert!(at(&v, FINE).len() >= 26, "{v:?}");
        let full_only: f64 = (0..30).map(|i| 100.0 * noise(i, &[0, 1])).sum();
        assert!(total < 0.93 * full_only, "{total} against {full_only}: {v:?}");
        // Its first frame ran 30 % slow (noise): it loses by 17 %, waits 17 frames, and wins
        // at its first probe (frame 19).
        let mut s = Schedule::new(&[FINE], 0.85);
        let v = run_costed(&mut s, 30, |i, a| if i == 1 { masked(117.0) } else { cost(i, a, &[0, 19]) }).0;
        assert_eq!(at(&v[..20], FINE), vec![1, 19], "{v:?}");
        assert!(at(&v, FINE).len() >= 11, "{v:?}");
    }

    #[test]
    fn a_mask_cheaper_by_less_than_the_margin_does_not_replace_the_full_arm() {
        let mut s = Schedule::new(&[FINE], 0.85);
        let v = run(&mut s, 30, |a| if a == Arm::Full { full(100.0) } else { masked(98.0) });
        assert_eq!(at(&v, FINE), vec![1, 10, 27]);
        let mut s = Schedule::new(&[FINE], 0.85);
        let v = run(&mut s, 30, |a| if a == Arm::Full { full(100.0) } else { masked(95.0) });
        assert_eq!(at(&v, Arm::Full), vec![0, 10, 27]);
    }

    #[test]
    fn a_mask_whose_passes_alone_cost_the_full_arm_is_not_probed_until_the_full_arm_grows() {
        let mut s = Schedule::new(&[FINE], 0.85);
        // Its mask passes take 105 ms, the whole full arm 100: it cannot pay at any coverage.
        let dear = |i: usize, a: Arm| match a {
            Arm::Full if i < 30 => full(100.0),
            Arm::Full => full(200.0),
            _ => Cost(150.0, 105.0, 0.3),
        };
        let (v, _) = run_costed(&mut s, 30, dear);
        assert_eq!(at(&v, FINE), vec![1], "{v:?}");
        assert!(!s.needs_history(Arm::Full));
        // The full arm's cost doubles: from its third frame at 200 (the lowest of its last
        // three) the mask could pay, and takes over once the full arm lost its rematch.
        let v: Vec<Arm> = (30..40)
            .map(|i| {
                let arm = s.next();
                let Cost(ms, mask_ms, coverage) = dear(i, arm);
                s.record(arm, ms, (arm != Arm::Full).then_some(mask_ms), coverage);
                arm
            })
            .collect();
        assert_eq!(&v[..5], &[Arm::Full, Arm::Full, Arm::Full, Arm::Full, FINE], "{v:?}");
        assert!(v[5..].iter().all(|&a| a == FINE), "{v:?}");
    }

    #[test]
    fn the_cheapest_precision_wins_and_the_others_are_tried() {
        let mut s = Schedule::new(&[COARSE, FINE], 0.85);
        let v = run(&mut s, 40, |a| match a {
            Arm::Full => full(100.0),
            COARSE => masked(70.0),
            _ => masked(80.0),
        });
        assert_eq!(&v[..4], &[Arm::Full, COARSE, FINE, COARSE]);
        assert!(at(&v, COARSE).len() >= 33, "{v:?}");
    }

    #[test]
    fn history_is_kept_only_where_a_masked_frame_may_follow() {
        let mut s = Schedule::new(&[FINE], 0.85);
        // Untried: needed.
        assert!(s.needs_history(Arm::Full));
        let v = run(&mut s, 21, |a| if a == Arm::Full { full(100.0) } else { masked(120.0) });
        // FINE lost by 20 % at frame 1 and waits 20 frames: its probe is frame 22, so frame 21
        // (and no full frame before it) must keep history; a masked frame always does.
        assert_eq!(at(&v, FINE), vec![1]);
        assert!(s.needs_history(Arm::Full));
        assert!(s.needs_history(FINE));
        let mut t = Schedule::new(&[FINE], 0.85);
        run(&mut t, 4, |a| if a == Arm::Full { full(100.0) } else { masked(120.0) });
        assert!(!t.needs_history(Arm::Full));
        // When the mask is the cheapest, a forced full frame keeps history.
        let mut u = Schedule::new(&[FINE], 0.85);
        run(&mut u, 4, |a| if a == Arm::Full { full(100.0) } else { masked(60.0) });
        assert!(u.needs_history(Arm::Full));
    }

    #[test]
    fn a_finer_precision_is_tried_only_where_the_coarser_one_pays() {
        let mut s = Schedule::new(&[COARSE, RUNS, FINE], 0.85);
        let v = run(&mut s, 40, |a| if a == Arm::Full { full(100.0) } else { masked(120.0) });
        assert!(at(&v, RUNS).is_empty() && at(&v, FINE).is_empty(), "{v:?}");
        // Where coarse pays, runs is tried; where runs does not beat coarse, fine is not.
        let mut s = Schedule::new(&[COARSE, RUNS, FINE], 0.85);
        let v = run(&mut s, 40, |a| match a {
            Arm::Full => full(100.0),
            COARSE => masked(80.0),
            _ => masked(90.0),
        });
        assert_eq!(&v[..4], &[Arm::Full, COARSE, RUNS, COARSE]);
        assert!(at(&v, FINE).is_empty(), "{v:?}");
    }

    #[test]
    fn coverage_above_the_threshold_falls_back_even_when_cheaper() {
        let mut s = Schedule::new(&[FINE], 0.85);
        let v = run(&mut s, 12, |a| if a == Arm::Full { full(100.0) } else { Cost(90.0, 10.0, 0.95) });
        assert_eq!(at(&v, FINE), vec![1, 10], "{v:?}");
    }

    #[test]
    fn with_the_fallback_off_the_full_arm_is_never_chosen() {
        let mut s = Schedule::new(&[COARSE, FINE], 2.0);
        for _ in 0..40 {
            let arm = s.next();
            assert_ne!(arm, Arm::Full);
            // Mask passes dearer than any full frame would be: with the full arm off, nothing
            // to compare them with.
            s.record(arm, if arm == COARSE { 500.0 } else { 400.0 }, Some(300.0), 1.0);
        }
        assert_eq!(s.next(), FINE);
    }

    #[test]
    fn a_probe_that_wins_takes_over() {
        let mut s = Schedule::new(&[FINE], 0.85);
        run(&mut s, 3, |a| if a == Arm::Full { full(100.0) } else { masked(105.0) });
        assert_eq!(s.next(), Arm::Full);
        // Motion slows down: masked frames get cheap; the next probe must see it and stay.
        let v = run(&mut s, 30, |a| if a == Arm::Full { full(100.0) } else { masked(30.0) });
        assert!(at(&v[10..], Arm::Full).len() <= 1, "{v:?}");
        assert_eq!(s.next(), FINE);
    }
}
