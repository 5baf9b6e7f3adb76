//! Which way each adaptive frame is rendered, chosen by measured cost: a full recompute, or the
//! mask at one of its precisions (DESIGN §4's automatic fallback, generalised).
//!
//! The ways ("arms") are those a [`Schedule`] is built with: always [`Arm::Full`], and one
//! masked arm per mask precision allowed. With the exact mask every arm gives the same bits, so
//! the choice changes only the cost, and the schedule runs the arm that measured cheapest (wall
//! time per frame, smoothed). An arm not measured yet is tried first (its first frame is not
//! counted: the first dispatches of a pipeline can be slower, and one slow frame would make it
//! lose for a while) — but a finer precision only once the one just coarser is the cheapest
//! arm: a finer test costs more, so it can only pay where masking pays already, and trying
//! it where it does not costs frames; an arm that is not the
//! cheapest is re-measured now and then (a probe), after [`PROBE_INTERVAL`] frames, the wait
//! doubling with every probe that does not win, up to [`PROBE_INTERVAL_MAX`]: the cost of
//! probing is spread ever thinner, and a change in the motion is still noticed. A masked arm
//! whose last coverage passed the coverage threshold is not chosen (only probed): the
//! prediction rule of the thesis-era fallback, kept because it needs no timing.

use crate::passes::temporal_mask::Precision;

/// One way of rendering an adaptive frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arm {
    /// Recompute every pixel.
    Full,
    /// Recompute the pixels the exact mask at this precision selects.
    Exact(Precision),
    /// Recompute the pixels the thesis's mask selects.
    Thesis,
}

impl Arm {
    /// Name in statistics: `full`, `thesis` or the exact mask's precision.
    pub fn name(self) -> &'static str {
        match self {
            Arm::Full => "full",
            Arm::Exact(p) => p.name(),
            Arm::Thesis => "thesis",
        }
    }
}

/// Frames an arm that lost waits before its first probe.
pub const PROBE_INTERVAL: u32 = 8;
/// The longest wait between probes of an arm.
pub const PROBE_INTERVAL_MAX: u32 = 64;

#[derive(Clone, Debug)]
struct ArmState {
    arm: Arm,
    /// Frames it ran.
    runs: u32,
    /// Smoothed wall time per frame (ms), from its second frame on.
    ms: Option<f64>,
    /// Coverage of its last frame (masked arms).
    coverage: f64,
    /// Frames left before its next probe, and the wait after its next lost probe.
    wait: u32,
    interval: u32,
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
            .map(|arm| ArmState { arm, runs: 0, ms: None, coverage: 0.0, wait: 0, interval: PROBE_INTERVAL })
            .collect();
        Self { arms, threshold }
    }

    fn fallback_enabled(&self) -> bool {
        self.threshold <= 1.0
    }

    /// Whether arm `i` may be run at all (the full arm only with the fallback on).
    fn candidate(&self, i: usize) -> bool {
        self.arms[i].arm != Arm::Full || self.fallback_enabled()
    }

    /// Whether arm `i` may be chosen as the cheapest.
    fn eligible(&self, i: usize) -> bool {
        let a = &self.arms[i];
        self.candidate(i) && (a.arm == Arm::Full || !self.fallback_enabled() || a.coverage <= self.threshold)
    }

    /// The measured cheapest eligible arm.
    fn best(&self) -> Option<usize> {
        (0..self.arms.len())
            .filter(|&i| self.eligible(i))
            .filter_map(|i| self.arms[i].ms.map(|ms| (i, ms)))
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
        self.candidate(i) && self.arms[i].ms.is_none() && self.open(i)
    }

    /// The arm to run next (when the frame is free to reuse at all).
    pub fn next(&self) -> Arm {
        let candidates = (0..self.arms.len()).filter(|&i| self.candidate(i));
        // Untried arms first, then a probe that is due, then the cheapest.
        let untried = candidates.clone().find(|&i| self.untried(i));
        let best = self.best();
        let due = candidates.clone().find(|&i| Some(i) != best && self.arms[i].ms.is_some() && self.arms[i].wait == 0);
        let i = untried.or(due).or(best).unwrap_or_else(|| candidates.clone().next().unwrap_or(0));
        self.arms[i].arm
    }

    /// Takes in a finished frame rendered by `arm` (also when it was forced, such as a full
    /// frame without history): its wall time and coverage.
    pub fn record(&mut self, arm: Arm, frame_ms: f64, coverage: f64) {
        let Some(ran) = self.arms.iter().position(|a| a.arm == arm) else {
            return;
        };
        let before = self.best();
        let a = &mut self.arms[ran];
        a.runs += 1;
        a.coverage = coverage;
        if a.runs == 1 {
            return;
        }
        a.ms = Some(a.ms.map_or(frame_ms, |old| 0.5 * (old + frame_ms)));
        let best = self.best();
        for (i, a) in self.arms.iter_mut().enumerate() {
            if Some(i) == best {
                a.wait = 0;
                a.interval = PROBE_INTERVAL;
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
        let full_best = self.best().is_some_and(|i| self.arms[i].arm == Arm::Full);
        !full_best
            || (0..self.arms.len()).any(|i| {
                let a = &self.arms[i];
                a.arm != Arm::Full && (self.untried(i) || (self.candidate(i) && a.ms.is_some() && a.wait <= 1))
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const COARSE: Arm = Arm::Exact(Precision::Coarse);
    const FINE: Arm = Arm::Exact(Precision::Fine);

    /// Runs `frames` frames (the first full, as without history) with the given cost and
    /// coverage per arm; returns the arms run.
    fn run(s: &mut Schedule, frames: usize, cost: impl Fn(Arm) -> (f64, f64)) -> Vec<Arm> {
        (0..frames)
            .map(|i| {
                let arm = if i == 0 { Arm::Full } else { s.next() };
                let (ms, coverage) = cost(arm);
                s.record(arm, ms, coverage);
                arm
            })
            .collect()
    }

    fn at(v: &[Arm], arm: Arm) -> Vec<usize> {
        v.iter().enumerate().filter(|(_, a)| **a == arm).map(|(i, _)| i).collect()
    }

    #[test]
    fn a_cheaper_mask_runs_and_the_full_arm_is_probed_ever_more_rarely() {
        let mut s = Schedule::new(&[FINE], 0.85);
        let v = run(&mut s, 60, |a| if a == Arm::Full { (100.0, 1.0) } else { (60.0, 0.3) });
        // Each arm's first frame is not counted (frames 0 and 2), so full runs twice; it loses
        // once the mask is measured (frame 3): probes after 8, then 16 frames.
        assert_eq!(at(&v, Arm::Full), vec![0, 1, 12, 29]);
    }

    #[test]
    fn a_dearer_mask_falls_back_and_is_probed_ever_more_rarely() {
        let mut s = Schedule::new(&[FINE], 0.85);
        let v = run(&mut s, 60, |a| if a == Arm::Full { (100.0, 1.0) } else { (120.0, 0.3) });
        assert_eq!(at(&v, FINE), vec![2, 3, 12, 29]);
    }

    #[test]
    fn the_cheapest_precision_wins_and_the_others_are_tried() {
        let mut s = Schedule::new(&[COARSE, FINE], 0.85);
        let v = run(&mut s, 40, |a| match a {
            Arm::Full => (100.0, 1.0),
            COARSE => (70.0, 0.5),
            _ => (80.0, 0.3),
        });
        assert_eq!(&v[..6], &[Arm::Full, Arm::Full, COARSE, COARSE, FINE, FINE]);
        assert!(at(&v, COARSE).len() >= 30, "{v:?}");
    }

    #[test]
    fn history_is_kept_only_where_a_masked_frame_may_follow() {
        let mut s = Schedule::new(&[FINE], 0.85);
        // Untried: needed.
        assert!(s.needs_history(Arm::Full));
        let v = run(&mut s, 12, |a| if a == Arm::Full { (100.0, 1.0) } else { (120.0, 0.3) });
        // FINE lost at frame 3 and waits 8 frames: its probe is frame 12, so frame 11 (and no
        // full frame before it) must keep history; a masked frame always does.
        assert_eq!(at(&v, FINE), vec![2, 3]);
        assert!(s.needs_history(Arm::Full));
        assert!(s.needs_history(FINE));
        let mut t = Schedule::new(&[FINE], 0.85);
        run(&mut t, 6, |a| if a == Arm::Full { (100.0, 1.0) } else { (120.0, 0.3) });
        assert!(!t.needs_history(Arm::Full));
        // When the mask is the cheapest, a forced full frame keeps history.
        let mut u = Schedule::new(&[FINE], 0.85);
        run(&mut u, 6, |a| if a == Arm::Full { (100.0, 1.0) } else { (60.0, 0.3) });
        assert!(u.needs_history(Arm::Full));
    }

    #[test]
    fn a_finer_precision_is_tried_only_where_the_coarser_one_pays() {
        let runs = Arm::Exact(Precision::Runs);
        let mut s = Schedule::new(&[COARSE, runs, FINE], 0.85);
        let v = run(&mut s, 40, |a| if a == Arm::Full { (100.0, 1.0) } else { (120.0, 0.3) });
        assert!(at(&v, runs).is_empty() && at(&v, FINE).is_empty(), "{v:?}");
        // Where coarse pays, runs is tried; where runs does not beat coarse, fine is not.
        let mut s = Schedule::new(&[COARSE, runs, FINE], 0.85);
        let v = run(&mut s, 40, |a| match a {
            Arm::Full => (100.0, 1.0),
            COARSE => (80.0, 0.6),
            _ => (90.0, 0.3),
        });
        assert_eq!(&v[..6], &[Arm::Full, Arm::Full, COARSE, COARSE, runs, runs]);
        assert!(at(&v, FINE).is_empty(), "{v:?}");
    }

    #[test]
    fn coverage_above_the_threshold_falls_back_even_when_cheaper() {
        let mut s = Schedule::new(&[FINE], 0.85);
        let v = run(&mut s, 12, |a| if a == Arm::Full { (100.0, 1.0) } else { (90.0, 0.95) });
        assert_eq!(at(&v, FINE), vec![2, 3], "{v:?}");
    }

    #[test]
    fn with_the_fallback_off_the_full_arm_is_never_chosen() {
        let mut s = Schedule::new(&[COARSE, FINE], 2.0);
        for _ in 0..40 {
            let arm = s.next();
            assert_ne!(arm, Arm::Full);
            s.record(arm, if arm == COARSE { 500.0 } else { 400.0 }, 1.0);
        }
        assert_eq!(s.next(), FINE);
    }

    #[test]
    fn a_probe_that_wins_takes_over() {
        let mut s = Schedule::new(&[FINE], 0.85);
        run(&mut s, 4, |a| if a == Arm::Full { (100.0, 1.0) } else { (120.0, 0.3) });
        assert_eq!(s.next(), Arm::Full);
        // Motion slows down: masked frames get cheap; the next probe must see it and stay.
        let v = run(&mut s, 30, |a| if a == Arm::Full { (100.0, 1.0) } else { (30.0, 0.1) });
        assert!(at(&v[10..], Arm::Full).len() <= 1, "{v:?}");
        assert_eq!(s.next(), FINE);
    }
}
