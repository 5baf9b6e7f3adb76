//! Bit-exact comparison of two images of linear RGB `f32` pixels, e.g. the scattering grid
//! (`Lsctr`) of an adaptive frame against a full recompute of it. The thesis's temporally
//! adaptive sampling (H.-Y. Lin, NCTU) reuses last frame's pixels where its mask says nothing
//! changed; the exact mask promises the reused frame equals the full recompute bit for bit, and
//! "true change" is the fraction of pixels whose full recompute differs bit-wise from the
//! previous frame's. Both are counted here, for the CLI, the bench and the tests alike.

/// How two images differ.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BitDiff {
    /// Pixels whose channels are not all bit-identical: `0.0` and `-0.0` differ, a NaN equals
    /// only a NaN of the same bits.
    pub differing: usize,
    /// The largest absolute channel difference over all pixels (NaN differences ignored); `0`
    /// when none differ.
    pub max_abs: f64,
}

impl BitDiff {
    /// Whether the images are bit-identical.
    pub fn is_exact(&self) -> bool {
        self.differing == 0
    }
}

/// Compares `a` and `b` pixel by pixel.
///
/// # Panics
/// If the images have different pixel counts.
pub fn compare_bits(a: &[[f32; 3]], b: &[[f32; 3]]) -> BitDiff {
    assert_eq!(a.len(), b.len(), "compare_bits: images of {} and {} pixels", a.len(), b.len());
    let mut diff = BitDiff::default();
    for (x, y) in a.iter().zip(b) {
        if x.map(f32::to_bits) != y.map(f32::to_bits) {
            diff.differing += 1;
        }
        for c in 0..3 {
            diff.max_abs = diff.max_abs.max(f64::from((x[c] - y[c]).abs()));
        }
    }
    diff
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_bit_differences_and_the_largest_one() {
        let a = [[1.0, 2.0, 3.0], [0.0, 0.5, f32::NAN], [4.0, 4.0, 4.0]];
        assert_eq!(compare_bits(&a, &a), BitDiff { differing: 0, max_abs: 0.0 });
        assert!(compare_bits(&a, &a).is_exact());
        // -0.0 == 0.0 as numbers but not as bits; the next f32 after 4.0 differs by one ulp.
        let b = [[1.0, 2.0, 3.0], [-0.0, 0.5, f32::NAN], [4.0, f32::from_bits(4.0f32.to_bits() + 1), 3.75]];
        let d = compare_bits(&a, &b);
        assert_eq!(d.differing, 2);
        assert_eq!(d.max_abs, 0.25);
        assert!(!d.is_exact());
        assert_eq!(compare_bits(&[], &[]), BitDiff::default());
    }

    #[test]
    #[should_panic(expected = "images of 1 and 0 pixels")]
    fn different_sizes_panic() {
        compare_bits(&[[0.0; 3]], &[]);
    }
}
