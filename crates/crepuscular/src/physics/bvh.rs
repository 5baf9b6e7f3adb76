//! A bounding-volume hierarchy over `f64` triangles, for the CPU reference renderer.
//!
//! Built top-down with binned surface-area-heuristic splits (16 bins on each axis, a median
//! split once the tree gets deep, so the depth stays bounded on any input), in `O(n log n)`.
//! Queries traverse iteratively with a fixed stack and test triangles with Möller–Trumbore in
//! `f64` ([`intersect_triangle`]), so a query returns exactly what a brute-force loop over all
//! triangles with the same triangle test returns:
//!
//! - [`Bvh::closest_hit`]: the hit with the smallest `t` (ties go to the smallest triangle
//!   index, as in a brute-force loop that keeps the first minimum);
//! - [`Bvh::any_hit`]: whether any triangle is hit with `t_min < t < t_max`.
//!
//! Node boxes are padded by a relative `1e-9` so that rounding in the slab test can never cull
//! a box whose triangle Möller–Trumbore would report as hit.
//!
//! Follows I. Wald, *On fast Construction of SAH-based Bounding Volume Hierarchies* (IEEE RT 2007)
//! for the binned build and T. Möller, B. Trumbore, *Fast, Minimum Storage Ray/Triangle
//! Intersection* (JGT 1997) for the triangle test.

use glam::DVec3;

/// Leaves hold at most this many triangles (fewer when the SAH says a split does not pay).
const MAX_LEAF: usize = 4;
/// SAH bins per axis.
const BINS: usize = 16;
/// Below this depth splits are chosen by SAH; at and beyond it by object median, which halves
/// the triangle count, so the depth is at most `SAH_DEPTH + log2(n) + 1`.
const SAH_DEPTH: usize = 48;
/// Traversal stack size: more than the maximal depth for any `n < 2^32`.
const STACK: usize = 96;
/// Relative box padding (see the module docs).
const PAD: f64 = 1e-9;

/// A ray–triangle hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter: the hit point is `origin + t·dir` (a distance when `dir` is unit).
    pub t: f64,
    /// Index of the triangle in the slice the BVH was built from.
    pub triangle: usize,
    /// Unit geometric normal `(b − a) × (c − a)`, normalised, not flipped towards the ray.
    pub normal: DVec3,
}

/// Möller–Trumbore: the ray parameter `t` where `origin + t·dir` crosses triangle `tri`, if the
/// ray's line crosses it (any sign of `t`; callers restrict the range). Edges and vertices count
/// as inside; rays parallel to the triangle's plane (determinant exactly 0) miss.
#[cfg(test)]
pub fn intersect_triangle(origin: DVec3, dir: DVec3, tri: &[DVec3; 3]) -> Option<f64> {
    moller_trumbore(origin, dir, tri[0], tri[1] - tri[0], tri[2] - tri[0])
}

#[inline(always)]
fn moller_trumbore(origin: DVec3, dir: DVec3, a: DVec3, e1: DVec3, e2: DVec3) -> Option<f64> {
    let p = dir.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let s = origin - a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = dir.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    t.is_finite().then_some(t)
}

/// One node: a leaf (`count > 0`, triangles `first..first + count` of the reordered arrays) or
/// an interior node (`count == 0`, children `self + 1` and `first`).
#[derive(Clone, Copy, Debug)]
struct Node {
    lo: DVec3,
    hi: DVec3,
    first: u32,
    count: u32,
}

/// A BVH over a triangle soup. See the module docs.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<Node>,
    /// Triangles in leaf order as `[a, b − a, c − a]` (the edges Möller–Trumbore uses).
    tris: Vec<[DVec3; 3]>,
    /// Original index of each reordered triangle.
    ids: Vec<u32>,
}

#[derive(Clone, Copy)]
struct Aabb {
    lo: DVec3,
    hi: DVec3,
}

impl Aabb {
    const EMPTY: Aabb = Aabb { lo: DVec3::INFINITY, hi: DVec3::NEG_INFINITY };
    fn grow(&mut self, o: &Aabb) {
        self.lo = self.lo.min(o.lo);
        self.hi = self.hi.max(o.hi);
    }
    fn grow_point(&mut self, p: DVec3) {
        self.lo = self.lo.min(p);
        self.hi = self.hi.max(p);
    }
    fn half_area(&self) -> f64 {
        let d = self.hi - self.lo;
        if d.x < 0.0 {
            return 0.0;
        }
        d.x * d.y + d.y * d.z + d.z * d.x
    }
}

struct Builder {
    boxes: Vec<Aabb>,
    centroids: Vec<DVec3>,
    order: Vec<u32>,
    nodes: Vec<Node>,
}

impl Bvh {
    /// Builds the hierarchy over `triangles` (any count, degenerate triangles allowed; they are
    /// never hit). Hit indices refer to positions in `triangles`.
    ///
    /// # Panics
    /// If there are `2^32` triangles or more.
    pub fn new(triangles: &[[DVec3; 3]]) -> Bvh {
        assert!(triangles.len() < u32::MAX as usize, "too many triangles for the BVH");
        let n = triangles.len();
        if n == 0 {
            return Bvh::default();
        }
        let boxes: Vec<Aabb> =
            triangles.iter().map(|t| Aabb { lo: t[0].min(t[1]).min(t[2]), hi: t[0].max(t[1]).max(t[2]) }).collect();
        let centroids = boxes.iter().map(|b| (b.lo + b.hi) * 0.5).collect();
        let mut b = Builder {
            boxes,
            centroids,
            order: (0..n as u32).collect(),
            nodes: Vec::with_capacity(2 * n / MAX_LEAF + 1),
        };
        b.build(0, n, 0);
        let tris = b
            .order
            .iter()
            .map(|&i| {
                let t = &triangles[i as usize];
                [t[0], t[1] - t[0], t[2] - t[0]]
            })
            .collect();
        Bvh { nodes: b.nodes, tris, ids: b.order }
    }

    /// Number of triangles.
    #[cfg(test)]
    pub fn len(&self) -> usize {
        self.tris.len()
    }

    /// Whether there are no triangles.
    #[cfg(test)]
    pub fn is_empty(&self) -> bool {
        self.tris.is_empty()
    }

    /// Depth of the tree (1 for a single leaf, 0 when empty); for diagnostics.
    #[cfg(test)]
    pub fn depth(&self) -> usize {
        if self.nodes.is_empty() {
            return 0;
        }
        let mut best = 0;
        let mut stack = vec![(0usize, 1usize)];
        while let Some((i, d)) = stack.pop() {
            best = best.max(d);
            let n = &self.nodes[i];
            if n.count == 0 {
                stack.push((i + 1, d + 1));
                stack.push((n.first as usize, d + 1));
            }
        }
        best
    }

    /// The nearest hit with `0 < t < t_max` of the ray `origin + t·dir` (`dir` need not be unit;
    /// `t` is in units of `|dir|`). Ties in `t` go to the smaller triangle index.
    pub fn closest_hit(&self, origin: DVec3, dir: DVec3, t_max: f64) -> Option<Hit> {
        self.closest_hit_in(origin, dir, 0.0, t_max)
    }

    /// [`Bvh::closest_hit`] restricted to `t_min < t < t_max`.
    pub fn closest_hit_in(&self, origin: DVec3, dir: DVec3, t_min: f64, t_max: f64) -> Option<Hit> {
        let mut best_t = t_max;
        let mut best: Option<(u32, usize)> = None; // (original id, reordered index)
        self.traverse(origin, dir, t_min, &mut best_t, |k, t, best_t| {
            if t > t_min && t <= *best_t {
                let id = self.ids[k];
                let better = match best {
                    None => t < t_max,
                    Some((bid, _)) => t < *best_t || id < bid,
                };
                if better {
                    *best_t = t;
                    best = Some((id, k));
                }
            }
            false
        });
        best.map(|(id, k)| {
            let [_, e1, e2] = self.tris[k];
            Hit { t: best_t, triangle: id as usize, normal: e1.cross(e2).normalize() }
        })
    }

    /// Whether any triangle is hit with `t_min < t < t_max` (shadow rays).
    pub fn any_hit(&self, origin: DVec3, dir: DVec3, t_min: f64, t_max: f64) -> bool {
        let mut t_far = t_max;
        self.traverse(origin, dir, t_min, &mut t_far, |_, t, _| t > t_min && t < t_max)
    }

    /// Iterative depth-first traversal of the nodes the ray enters within `[t_min, t_far]`,
    /// nearer child first, with a fixed stack: `hit(k, t, t_far)` is called for every triangle
    /// `k` (reordered index) the ray hits at `t` in a visited leaf, and may shrink `t_far` (the
    /// closest hit does, so that farther nodes are culled). Returns `true` as soon as `hit`
    /// does (the any-hit query stops there), `false` once every node is visited.
    #[inline(always)]
    fn traverse(
        &self,
        origin: DVec3,
        dir: DVec3,
        t_min: f64,
        t_far: &mut f64,
        mut hit: impl FnMut(usize, f64, &mut f64) -> bool,
    ) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let inv = dir.recip();
        let mut stack = [0u32; STACK];
        let mut sp = 0usize;
        let mut node = 0usize;
        loop {
            let n = &self.nodes[node];
            if n.count > 0 {
                let first = n.first as usize;
                for k in first..first + n.count as usize {
                    let [a, e1, e2] = self.tris[k];
                    if let Some(t) = moller_trumbore(origin, dir, a, e1, e2) {
                        if hit(k, t, t_far) {
                            return true;
                        }
                    }
                }
            } else {
                let (l, r) = (node + 1, n.first as usize);
                let tl = slab(&self.nodes[l], origin, inv, t_min, *t_far);
                let tr = slab(&self.nodes[r], origin, inv, t_min, *t_far);
                match (tl, tr) {
                    (Some(a), Some(b)) => {
                        let (near, far) = if a <= b { (l, r) } else { (r, l) };
                        stack[sp] = far as u32;
                        sp += 1;
                        node = near;
                        continue;
                    }
                    (Some(_), None) => {
                        node = l;
                        continue;
                    }
                    (None, Some(_)) => {
                        node = r;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            // Pop the next node still worth visiting.
            loop {
                if sp == 0 {
                    return false;
                }
                sp -= 1;
                let c = stack[sp] as usize;
                if slab(&self.nodes[c], origin, inv, t_min, *t_far).is_some() {
                    node = c;
                    break;
                }
            }
        }
    }
}

/// Slab test: the entry parameter of the ray into the node's box within `[t_min, t_max]`, if
/// it enters. `f64::min`/`max` skip NaN (`0·∞` for an origin on a slab plane of an axis the ray
/// is parallel to), which keeps that axis from culling.
#[inline(always)]
fn slab(n: &Node, origin: DVec3, inv: DVec3, t_min: f64, t_max: f64) -> Option<f64> {
    let t1 = (n.lo - origin) * inv;
    let t2 = (n.hi - origin) * inv;
    let near = t1.min(t2);
    let far = t1.max(t2);
    let t0 = t_min.max(near.x).max(near.y).max(near.z);
    let t1 = t_max.min(far.x).min(far.y).min(far.z);
    (t0 <= t1).then_some(t0)
}

impl Builder {
    /// Builds the subtree over `order[start..end]`, returns its node index.
    fn build(&mut self, start: usize, end: usize, depth: usize) -> usize {
        let index = self.nodes.len();
        let mut bounds = Aabb::EMPTY;
        let mut cbounds = Aabb::EMPTY;
        for &i in &self.order[start..end] {
            bounds.grow(&self.boxes[i as usize]);
            cbounds.grow_point(self.centroids[i as usize]);
        }
        let pad = (bounds.hi - bounds.lo).max(bounds.lo.abs().max(bounds.hi.abs())) * PAD + f64::MIN_POSITIVE;
        self.nodes.push(Node {
            lo: bounds.lo - pad,
            hi: bounds.hi + pad,
            first: start as u32,
            count: (end - start) as u32,
        });
        let n = end - start;
        if n <= 1 {
            return index;
        }
        let extent = cbounds.hi - cbounds.lo;
        if extent.max_element() <= 0.0 || !extent.is_finite() {
            // All centroids coincide (or are not finite): no split separates them.
            if n <= MAX_LEAF {
                return index;
            }
            return self.split_at(index, start, start + n / 2, end, depth);
        }
        if depth >= SAH_DEPTH {
            let axis = extent.max_position();
            let mid = start + n / 2;
            let c = &self.centroids;
            self.order[start..end]
                .select_nth_unstable_by(n / 2, |&a, &b| c[a as usize][axis].total_cmp(&c[b as usize][axis]));
            return self.split_at(index, start, mid, end, depth);
        }
        // Binned SAH over all three axes.
        let leaf_cost = n as f64;
        let mut best: Option<(f64, usize, usize)> = None; // (cost, axis, bins on the left)
        for axis in 0..3 {
            if extent[axis] <= 0.0 {
                continue;
            }
            let scale = BINS as f64 / extent[axis];
            let mut bin_box = [Aabb::EMPTY; BINS];
            let mut bin_count = [0usize; BINS];
            for &i in &self.order[start..end] {
                let b = bin_of(self.centroids[i as usize][axis], cbounds.lo[axis], scale);
                bin_count[b] += 1;
                bin_box[b].grow(&self.boxes[i as usize]);
            }
            // Sweep: right-side areas, then left-side costs.
            let mut right_area = [0.0; BINS];
            let mut right_count = [0usize; BINS];
            let mut acc = Aabb::EMPTY;
            let mut cnt = 0;
            for b in (1..BINS).rev() {
                acc.grow(&bin_box[b]);
                cnt += bin_count[b];
                right_area[b] = acc.half_area();
                right_count[b] = cnt;
            }
            let mut acc = Aabb::EMPTY;
            let mut cnt = 0;
            for b in 0..BINS - 1 {
                acc.grow(&bin_box[b]);
                cnt += bin_count[b];
                let rc = right_count[b + 1];
                if cnt == 0 || rc == 0 {
                    continue;
                }
                let cost = 1.0
                    + (acc.half_area() * cnt as f64 + right_area[b + 1] * rc as f64) / bounds.half_area().max(1e-300);
                if best.is_none_or(|(c, _, _)| cost < c) {
                    best = Some((cost, axis, b + 1));
                }
            }
        }
        match best {
            Some((cost, axis, split)) if cost < leaf_cost || n > MAX_LEAF => {
                let lo = cbounds.lo[axis];
                let scale = BINS as f64 / extent[axis];
                let c = &self.centroids;
                let slice = &mut self.order[start..end];
                let mut left = 0;
                for k in 0..slice.len() {
                    if bin_of(c[slice[k] as usize][axis], lo, scale) < split {
                        slice.swap(k, left);
                        left += 1;
                    }
                }
                self.split_at(index, start, start + left, end, depth)
            }
            _ if n <= MAX_LEAF => index,
            _ => {
                // No bin boundary separates the centroids (all in one bin): median split.
                let axis = extent.max_position();
                let c = &self.centroids;
                self.order[start..end]
                    .select_nth_unstable_by(n / 2, |&a, &b| c[a as usize][axis].total_cmp(&c[b as usize][axis]));
                self.split_at(index, start, start + n / 2, end, depth)
            }
        }
    }

    fn split_at(&mut self, index: usize, start: usize, mid: usize, end: usize, depth: usize) -> usize {
        debug_assert!(start < mid && mid < end);
        self.build(start, mid, depth + 1);
        let right = self.build(mid, end, depth + 1);
        self.nodes[index].first = right as u32;
        self.nodes[index].count = 0;
        index
    }
}

#[inline(always)]
fn bin_of(c: f64, lo: f64, scale: f64) -> usize {
    (((c - lo) * scale) as usize).min(BINS - 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Small deterministic generator (SplitMix64) so the tests need no crates.
    struct Rng(u64);
    impl Rng {
        fn next_u64(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
        fn uniform(&mut self) -> f64 {
            (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
        }
        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.uniform()
        }
        fn vec(&mut self, lo: f64, hi: f64) -> DVec3 {
            DVec3::new(self.range(lo, hi), self.range(lo, hi), self.range(lo, hi))
        }
        fn unit(&mut self) -> DVec3 {
            loop {
                let v = self.vec(-1.0, 1.0);
                let l = v.length_squared();
                if l > 1e-6 && l <= 1.0 {
                    return v / l.sqrt();
                }
            }
        }
    }

    /// Brute force with the same tie rule as the BVH: smallest `t`, then smallest index.
    fn brute_closest(tris: &[[DVec3; 3]], o: DVec3, d: DVec3, t_max: f64) -> Option<(f64, usize)> {
        let mut best: Option<(f64, usize)> = None;
        for (i, tri) in tris.iter().enumerate() {
            if let Some(t) = intersect_triangle(o, d, tri) {
                if t > 0.0 && t < t_max && best.is_none_or(|(bt, _)| t < bt) {
                    best = Some((t, i));
                }
            }
        }
        best
    }

    fn brute_any(tris: &[[DVec3; 3]], o: DVec3, d: DVec3, t_min: f64, t_max: f64) -> bool {
        tris.iter().any(|tri| intersect_triangle(o, d, tri).is_some_and(|t| t > t_min && t < t_max))
    }

    /// A closed UV sphere (shared vertices, so rays through edges and vertices occur).
    fn uv_sphere(center: DVec3, radius: f64, lon: usize, lat: usize) -> Vec<[DVec3; 3]> {
        let p = |i: usize, j: usize| {
            let th = std::f64::consts::PI * j as f64 / lat as f64;
            let ph = 2.0 * std::f64::consts::PI * (i % lon) as f64 / lon as f64;
            center + radius * DVec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin())
        };
        let mut out = Vec::new();
        for j in 0..lat {
            for i in 0..lon {
                let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i, j + 1), p(i + 1, j + 1));
                if j > 0 {
                    out.push([a, c, b]);
                }
                if j + 1 < lat {
                    out.push([b, c, d]);
                }
            }
        }
        out
    }

    /// Checks the BVH against brute force for `rays` rays aimed at points of `target_box`.
    fn check_against_brute_force(tris: &[[DVec3; 3]], rng: &mut Rng, rays: usize, lo: f64, hi: f64) {
        let bvh = Bvh::new(tris);
        assert_eq!(bvh.len(), tris.len());
        let mut hits = 0;
        let mut any_true = 0;
        for r in 0..rays {
            let o = rng.vec(lo - 1.0, hi + 1.0);
            // Half the rays aim at the geometry, half are random (many misses).
            let d = if r % 2 == 0 { (rng.vec(lo, hi) - o).normalize() } else { rng.unit() };
            let d = d * rng.range(0.5, 2.0); // non-unit directions: `t` scales with |dir|
            let t_max = if r % 3 == 0 { f64::INFINITY } else { rng.range(0.0, 3.0 * (hi - lo)) };
            let got = bvh.closest_hit(o, d, t_max);
            let want = brute_closest(tris, o, d, t_max);
            // Exact equality: both run the same Möller–Trumbore arithmetic on the same numbers,
            // so the BVH may only differ by culling, and culling must never lose a hit.
            assert_eq!(got.map(|h| (h.t, h.triangle)), want, "ray {r}: o={o} d={d} t_max={t_max}");
            if let Some(h) = got {
                hits += 1;
                let tri = tris[h.triangle];
                let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize();
                // The normal is computed from the same edges; equal up to normalisation rounding.
                assert!((h.normal - n).length() < 1e-12);
            }
            let t_min = rng.range(0.0, 0.5 * (hi - lo));
            let t_max2 = t_min + rng.range(0.0, 2.0 * (hi - lo));
            let a = bvh.any_hit(o, d, t_min, t_max2);
            // Exact: same reasoning as above.
            assert_eq!(a, brute_any(tris, o, d, t_min, t_max2), "any_hit ray {r}");
            any_true += a as usize;
        }
        // The ray distribution must actually exercise hits and misses.
        assert!(hits > rays / 10 && hits < rays, "hits {hits} of {rays}");
        assert!(any_true > rays / 10 && any_true < rays, "any_hit true {any_true} of {rays}");
    }

    #[test]
    fn bvh_matches_brute_force_on_random_soup() {
        let mut rng = Rng(1);
        let tris: Vec<[DVec3; 3]> = (0..3000)
            .map(|_| {
                let c = rng.vec(-5.0, 5.0);
                let s = rng.range(0.05, 1.5);
                [c + s * rng.unit(), c + s * rng.unit(), c + s * rng.unit()]
            })
            .collect();
        check_against_brute_force(&tris, &mut rng, 2000, -5.0, 5.0);
    }

    #[test]
    fn bvh_matches_brute_force_on_sphere_mesh() {
        let mut rng = Rng(2);
        let tris = uv_sphere(DVec3::new(0.3, -0.2, 0.1), 2.0, 64, 32);
        check_against_brute_force(&tris, &mut rng, 2000, -2.0, 2.0);
        // Rays from the centre must hit the closed sphere exactly once in front.
        let bvh = Bvh::new(&tris);
        for _ in 0..500 {
            let d = rng.unit();
            let h = bvh.closest_hit(DVec3::new(0.3, -0.2, 0.1), d, f64::INFINITY);
            // The polyhedron is inscribed in the radius-2 sphere with 64×32 segments; its
            // surface lies between radius 2·cos²(π/32) ≈ 1.981 and 2.
            let t = h.expect("closed mesh").t;
            assert!(t > 1.98 && t <= 2.0 + 1e-12, "t = {t}");
        }
    }

    #[test]
    fn bvh_handles_degenerate_inputs() {
        let empty = Bvh::new(&[]);
        assert!(empty.is_empty());
        assert!(empty.closest_hit(DVec3::ZERO, DVec3::X, f64::INFINITY).is_none());
        assert!(!empty.any_hit(DVec3::ZERO, DVec3::X, 0.0, f64::INFINITY));
        // Many identical triangles (coincident centroids) and axis-parallel rays.
        let tri = [DVec3::new(0.0, -1.0, -1.0), DVec3::new(0.0, 1.0, -1.0), DVec3::new(0.0, 0.0, 1.0)];
        let tris = vec![tri; 100];
        let bvh = Bvh::new(&tris);
        let h = bvh.closest_hit(DVec3::new(-3.0, 0.0, 0.0), DVec3::X, f64::INFINITY).unwrap();
        // Exact: t = 3 is representable and Möller–Trumbore computes it without rounding here;
        // the tie between 100 identical triangles goes to index 0.
        assert_eq!((h.t, h.triangle), (3.0, 0));
        assert!(bvh.any_hit(DVec3::new(-3.0, 0.0, 0.0), DVec3::X, 0.0, 3.5));
        assert!(!bvh.any_hit(DVec3::new(-3.0, 0.0, 0.0), DVec3::X, 0.0, 2.5));
    }

    #[test]
    fn bvh_builds_200k_triangles_quickly() {
        let mut rng = Rng(3);
        let mut tris = uv_sphere(DVec3::ZERO, 1.0, 400, 250); // ~200k triangles
        tris.extend((0..1000).map(|_| {
            let c = rng.vec(-2.0, 2.0);
            [c, c + 0.01 * rng.unit(), c + 0.01 * rng.unit()]
        }));
        let start = std::time::Instant::now();
        let bvh = Bvh::new(&tris);
        let secs = start.elapsed().as_secs_f64();
        eprintln!("BVH over {} triangles: {:.3} s, depth {}", tris.len(), secs, bvh.depth());
        // Generous bound (release builds take ~0.1 s); catches accidental O(n²) builds, which
        // take minutes at this size. Unoptimised builds are slower, hence the margin.
        assert!(secs < 5.0, "build took {secs} s");
        assert!(bvh.depth() < STACK);
    }
}
