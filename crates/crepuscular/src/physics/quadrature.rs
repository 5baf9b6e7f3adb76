//! Gauss–Kronrod quadrature in `f64`: the 15-point Kronrod rule with its embedded 7-point Gauss
//! rule (G7K15), and the two globally adaptive drivers the airlight model ([`super::airlight`])
//! and the reference integrator ([`super::reference`]) integrate with.
//!
//! Reference: R. Piessens, E. de Doncker-Kapenga, C. W. Überhuber, D. K. Kahaner, *QUADPACK: A
//! Subroutine Package for Automatic Integration*, Springer 1983, routine `qk15` (nodes and
//! weights below are its digits, verbatim); the rule is A. S. Kronrod's extension of Gauss
//! quadrature (*Nodes and Weights of Quadrature Formulas*, Consultants Bureau 1965). On `[a, b]`
//! the Kronrod value is exact for polynomials of degree ≤ 22 and the Gauss value for degree ≤ 13;
//! `|Kronrod − Gauss|` is the error estimate.
//!
//! Both drivers bisect the piece with the largest error estimate until the summed estimate is
//! within a relative tolerance of the summed value; they differ in what they integrate and in
//! how they pick and sum, and each keeps the exact order of operations its callers' results
//! were measured and tested with:
//!
//! - [`integrate`]: a scalar integrand over the consecutive intervals of a list of breakpoints,
//!   pieces in a max-heap on the absolute error, running sums (the airlight model's `F` table
//!   and segment integrals, to `1e-12`);
//! - [`integrate_segments`]: an `N`-channel integrand over tagged segments (the tag selects the
//!   substitution, e.g. before or after the point closest to the light), the worst piece chosen
//!   by its largest channel error relative to that channel's total, every channel converged
//!   (the reference's RGB in-scattering, to `1e-9`).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Kronrod nodes on `[−1, 1]` (the non-negative half, descending; the odd-indexed ones are the
/// Gauss nodes) and their weights.
#[allow(clippy::excessive_precision)] // QUADPACK's digits, verbatim
pub(crate) const XGK: [f64; 8] = [
    0.991455371120812639206854697526329,
    0.949107912342758524526189684047851,
    0.864864423359769072789712788640926,
    0.741531185599394439863864773280788,
    0.586087235467691130294144845693013,
    0.405845151377397166906606412076961,
    0.207784955007898467600689403773245,
    0.0,
];
#[allow(clippy::excessive_precision)] // QUADPACK's digits, verbatim
pub(crate) const WGK: [f64; 8] = [
    0.022935322010529224963732008058970,
    0.063092092629978553290700663189204,
    0.104790010322250183839876322541518,
    0.140653259715525918745189590510238,
    0.169004726639267902826583426598550,
    0.190350578064785409913256402421014,
    0.204432940075298892414161999234649,
    0.209482141084727828012999174891714,
];
/// 7-point Gauss weights of the nodes `XGK[1], XGK[3], XGK[5], XGK[7]`.
#[allow(clippy::excessive_precision)] // QUADPACK's digits, verbatim
pub(crate) const WG: [f64; 4] = [
    0.129484966168869693270611432679082,
    0.279705391489276667901467771423780,
    0.381830050505118944950369775488975,
    0.417959183673469387755102040816327,
];

/// G7K15 of an `N`-channel integrand over `[a, b]`: per channel the Kronrod value and
/// `|Kronrod − Gauss|` as its error estimate. The centre first, then the node pairs from the
/// outside in, each pair summed `f(mid − half·x) + f(mid + half·x)` before it is weighted.
pub fn gk15<const N: usize>(f: impl Fn(f64) -> [f64; N], a: f64, b: f64) -> ([f64; N], [f64; N]) {
    let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
    let f_mid = f(mid);
    let mut k = f_mid.map(|v| WGK[7] * v);
    let mut g = f_mid.map(|v| WG[3] * v);
    for (j, (&x, &wk)) in XGK.iter().zip(&WGK).take(7).enumerate() {
        let dx = half * x;
        let (lo, hi) = (f(mid - dx), f(mid + dx));
        for ch in 0..N {
            let pair = lo[ch] + hi[ch];
            k[ch] += wk * pair;
            if j % 2 == 1 {
                g[ch] += WG[j / 2] * pair;
            }
        }
    }
    (k.map(|v| v * half), std::array::from_fn(|ch| ((k[ch] - g[ch]) * half).abs()))
}

/// The most pieces [`integrate`] may split into.
const MAX_PIECES: usize = 100_000;

/// One interval of [`integrate`], ordered by its error estimate.
struct Piece {
    a: f64,
    b: f64,
    value: f64,
    error: f64,
}

impl Piece {
    fn new(f: &impl Fn(f64) -> f64, a: f64, b: f64) -> Piece {
        let ([value], [error]) = gk15(|x| [f(x)], a, b);
        Piece { a, b, value, error }
    }
}

impl PartialEq for Piece {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Piece {}
impl PartialOrd for Piece {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Piece {
    fn cmp(&self, other: &Self) -> Ordering {
        self.error.total_cmp(&other.error)
    }
}

/// Globally adaptive G7K15 of `f` over the consecutive intervals of the sorted `breaks` (empty
/// and reversed intervals skipped): bisects the piece with the largest error estimate until the
/// summed estimate is within `rel_tol` of the summed value (or pieces cannot be split further,
/// or there are 100,000 of them).
pub fn integrate(f: impl Fn(f64) -> f64, breaks: &[f64], rel_tol: f64) -> f64 {
    let mut heap: BinaryHeap<Piece> =
        breaks.windows(2).filter(|ab| ab[1] > ab[0]).map(|ab| Piece::new(&f, ab[0], ab[1])).collect();
    let sums = |heap: &BinaryHeap<Piece>| heap.iter().fold((0.0, 0.0), |(v, e), p| (v + p.value, e + p.error));
    let (mut value, mut error) = sums(&heap);
    while heap.len() < MAX_PIECES {
        if error <= rel_tol * value.abs() {
            // The running sums drift; confirm on exact ones.
            (value, error) = sums(&heap);
            if error <= rel_tol * value.abs() {
                break;
            }
        }
        let Some(worst) = heap.pop() else { break };
        if worst.error == 0.0 {
            heap.push(worst);
            break;
        }
        let mid = 0.5 * (worst.a + worst.b);
        if mid <= worst.a || mid >= worst.b {
            // Too short to split: keep its value, stop refining it.
            error -= worst.error;
            heap.push(Piece { error: 0.0, ..worst });
            continue;
        }
        let (left, right) = (Piece::new(&f, worst.a, mid), Piece::new(&f, mid, worst.b));
        value += left.value + right.value - worst.value;
        error += left.error + right.error - worst.error;
        heap.push(left);
        heap.push(right);
    }
    heap.iter().map(|p| p.value).sum()
}

/// Globally adaptive G7K15 of the `N`-channel `f(tag, x)` over `segments` `(tag, a, b)`,
/// summed (empty and reversed segments skipped): bisects the segment whose largest
/// channel error, relative to that channel's summed value, is largest, until every channel's
/// summed error is within `rel_tol` of its summed value, no segment can be split, or there are
/// `max_segments`.
pub fn integrate_segments<T: Copy, const N: usize>(
    f: impl Fn(T, f64) -> [f64; N],
    segments: &[(T, f64, f64)],
    rel_tol: f64,
    max_segments: usize,
) -> [f64; N] {
    struct Seg<T, const N: usize> {
        tag: T,
        a: f64,
        b: f64,
        val: [f64; N],
        err: [f64; N],
    }
    let seg = |tag: T, a: f64, b: f64| {
        let (val, err) = gk15(|x| f(tag, x), a, b);
        Seg { tag, a, b, val, err }
    };
    let mut segs: Vec<Seg<T, N>> = segments.iter().filter(|s| s.2 > s.1).map(|&(tag, a, b)| seg(tag, a, b)).collect();
    loop {
        let mut total = [0.0; N];
        let mut error = [0.0; N];
        for s in &segs {
            for c in 0..N {
                total[c] += s.val[c];
                error[c] += s.err[c];
            }
        }
        let done = (0..N).all(|c| error[c] <= rel_tol * total[c].abs());
        if done || segs.len() >= max_segments {
            return total;
        }
        let scale = total.map(|t| 1.0 / t.abs().max(1e-300));
        let worst = (0..segs.len())
            .filter(|&i| {
                let m = 0.5 * (segs[i].a + segs[i].b);
                m > segs[i].a && m < segs[i].b
            })
            .max_by(|&i, &j| {
                let e = |s: &Seg<T, N>| (0..N).map(|c| s.err[c] * scale[c]).fold(0.0, f64::max);
                e(&segs[i]).total_cmp(&e(&segs[j]))
            });
        let Some(i) = worst else { return total };
        let s = segs.swap_remove(i);
        let m = 0.5 * (s.a + s.b);
        for (a, b) in [(s.a, m), (m, s.b)] {
            segs.push(seg(s.tag, a, b));
        }
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::{E, PI};

    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn weights_integrate_constants_exactly() {
        // Kronrod and Gauss weights each sum to 2 (the length of [−1, 1]).
        let k = WGK[7] + 2.0 * WGK[..7].iter().sum::<f64>();
        let g = WG[3] + 2.0 * WG[..3].iter().sum::<f64>();
        assert!((k - 2.0).abs() < 1e-15 && (g - 2.0).abs() < 1e-15, "{k} {g}");
    }

    #[test]
    fn one_panel_is_exact_to_its_degree() {
        // ∫₀¹ x^n = 1/(n+1): Kronrod exact to degree 22, Gauss to 13, so the estimate vanishes
        // up to degree 13 and not beyond.
        for n in 0..=22 {
            let ([k], [e]) = gk15(|x: f64| [x.powi(n)], 0.0, 1.0);
            assert!(rel(k, 1.0 / f64::from(n + 1)) < 1e-14, "x^{n}: {k}");
            if n <= 13 {
                assert!(e < 1e-15, "x^{n}: error estimate {e}");
            }
        }
        let ([_], [e]) = gk15(|x: f64| [x.powi(14)], 0.0, 1.0);
        assert!(e > 1e-12, "x^14: the Gauss rule is not exact, yet error estimate {e}");
        // On another interval, with channels independent: ∫₁³ (1, x, x²) = (2, 4, 26/3).
        let (k, _) = gk15(|x: f64| [1.0, x, x * x], 1.0, 3.0);
        assert!(rel(k[0], 2.0) < 1e-15 && rel(k[1], 4.0) < 1e-15 && rel(k[2], 26.0 / 3.0) < 1e-15, "{k:?}");
    }

    #[test]
    fn adaptive_scalar_matches_closed_forms() {
        type Case = (&'static str, fn(f64) -> f64, &'static [f64], f64);
        let cases: [Case; 5] = [
            ("exp on [0, 1]", f64::exp, &[0.0, 1.0], E - 1.0),
            ("sin on [0, π] in two pieces", f64::sin, &[0.0, 1.0, PI], 2.0),
            // An integrable endpoint singularity: many bisections towards 0.
            ("1/√x on [0, 1]", |x| 1.0 / x.sqrt(), &[0.0, 1.0], 2.0),
            // A peak of width 1e-3: ∫ 1/(1 + (x/ε)²) = 2ε·atan(1/ε) over [−1, 1].
            ("Lorentzian", |x| 1.0 / (1.0 + (x / 1e-3).powi(2)), &[-1.0, 1.0], 2e-3 * 1e3f64.atan()),
            ("e^{-x²} over [−8, 8]", |x| (-x * x).exp(), &[-8.0, 8.0], PI.sqrt()),
        ];
        for (name, f, breaks, exact) in cases {
            let v = integrate(f, breaks, 1e-12);
            assert!(rel(v, exact) < 1e-10, "{name}: {v} vs {exact}");
        }
        // Empty and reversed intervals contribute nothing.
        assert_eq!(integrate(f64::exp, &[1.0, 1.0], 1e-12), 0.0);
        assert_eq!(integrate(f64::exp, &[2.0, 1.0], 1e-12), 0.0);
        assert!(rel(integrate(|x| x, &[0.0, 0.0, 2.0], 1e-12), 2.0) < 1e-15);
    }

    #[test]
    fn adaptive_segments_converge_every_channel() {
        // Tag 0: (e^{−x}, x², cos x) on [0, 2]; tag 1: (1/x², 1, 1/x) on [1, 4]; summed.
        let f = |tag: u8, x: f64| match tag {
            0 => [(-x).exp(), x * x, x.cos()],
            _ => [1.0 / (x * x), 1.0, 1.0 / x],
        };
        let segs = [(0u8, 0.0, 2.0), (1, 1.0, 4.0), (1, 3.0, 3.0)];
        let v = integrate_segments(f, &segs, 1e-9, 4000);
        let exact = [1.0 - (-2.0f64).exp() + 0.75, 8.0 / 3.0 + 3.0, 2f64.sin() + 4f64.ln()];
        for c in 0..3 {
            assert!(rel(v[c], exact[c]) < 1e-9, "channel {c}: {} vs {}", v[c], exact[c]);
        }
        // A channel that needs refinement (a narrow peak) beside one that does not: the peak
        // decides, the smooth channel stays exact.
        let v =
            integrate_segments(|(), x: f64| [1.0, 1.0 / (1.0 + (x / 1e-4).powi(2))], &[((), -1.0, 1.0)], 1e-9, 4000);
        assert!(rel(v[0], 2.0) < 1e-14 && rel(v[1], 2e-4 * 1e4f64.atan()) < 1e-9, "{v:?}");
        // The cap stops refinement: one segment is one G7K15.
        let capped = integrate_segments(|(), x: f64| [1.0 / x.sqrt()], &[((), 0.0, 1.0)], 1e-12, 1);
        assert_eq!(capped, gk15(|x: f64| [1.0 / x.sqrt()], 0.0, 1.0).0);
        assert_eq!(integrate_segments(|(), x: f64| [x], &[], 1e-9, 10), [0.0]);
    }
}
