//! Triangulating polygon faces (OBJ `f`, PLY `vertex_indices` lists, STL loops of more than
//! three vertices): convex polygons are fanned, exactly as before; non-convex ones are ear
//! clipped in the plane of their Newell normal.
//!
//! A polygon is projected onto the plane through its first corner perpendicular to its Newell
//! normal (Newell 1972: the sum of the edges' cross products, twice the vector area; it is
//! defined for any polygon and orients the projection so that the polygon winds
//! counter-clockwise). It is convex when, there, every turn from one side to the next is a left
//! turn (or a right turn of under 2^-20 rad: rounding noise, or a slightly bent quad) and the
//! turns add up to one revolution (a pentagram turns left at every corner but twice around).
//! Convex polygons get the fan `(c0, ci, ci+1)`, so meshes of triangles, quads and other convex
//! polygons give the same triangles as before; only the others are ear clipped (Eberly,
//! "Triangulation by Ear Clipping", 2002; the tests as in Mapbox's earcut): a corner whose
//! triangle with its two neighbours turns left and holds no reflex corner of the polygon is cut
//! off, until three corners are left. Triangles keep the polygon's winding.
//!
//! Ear clipping fails on self-intersecting polygons such as bow ties and pentagrams (no ear is
//! left, the last triangle turns the wrong way, or the sides enclose no net area): that is an
//! error for the caller to place (file and line). One whose crossing survives every cut (rare:
//! the crossing loop must keep offering ears) is triangulated with overlapping triangles, its
//! signed area kept; finding every self-intersection would need a sweep, for faces that are
//! malformed anyway.
//!
//! Ear clipping costs up to one point test per remaining corner for each corner tried, so a
//! hostile file could ask for cubic work; a [`Triangulator`] (one per file) allows
//! [`EAR_CLIP_WORK`] point tests in all and then fails the polygon.

use glam::Vec3;

use super::fan;

/// Point-in-triangle tests the ear clipping of one file may spend: 2^28, about a second. A
/// polygon of n corners takes about n²/4 when ears are found in order (a 100-corner star takes
/// 2,600), so this allows non-convex polygons of some 30,000 corners, or many smaller ones.
pub(crate) const EAR_CLIP_WORK: u64 = 1 << 28;

/// Turns to the right by less than this (the sine of the angle) still count as convex.
const CONVEX_TOLERANCE: f64 = 1.0 / (1u64 << 20) as f64;

/// Triangulates polygons, fanning convex ones and ear clipping the rest, within a work budget
/// for the file (see the module documentation).
pub(crate) struct Triangulator {
    work_left: u64,
    /// Scratch, kept between polygons: corners relative to the first (3D), projected (2D),
    /// the projected sides, and the ear clipper's ring and reflex flags.
    space: Vec<[f64; 3]>,
    points: Vec<[f64; 2]>,
    sides: Vec<[f64; 2]>,
    prev: Vec<usize>,
    next: Vec<usize>,
    reflex: Vec<bool>,
}

impl Default for Triangulator {
    fn default() -> Self {
        Triangulator::with_work(EAR_CLIP_WORK)
    }
}

impl Triangulator {
    /// A triangulator allowed `work` point tests in all.
    pub(crate) fn with_work(work: u64) -> Self {
        Triangulator {
            work_left: work,
            space: Vec::new(),
            points: Vec::new(),
            sides: Vec::new(),
            prev: Vec::new(),
            next: Vec::new(),
            reflex: Vec::new(),
        }
    }

    /// Appends the triangles of the polygon with corners `corners` (indices into `positions`,
    /// at least three, each in range): `corners.len() - 2` of them. Triangles are appended
    /// as-is; convex polygons give their fan. The error says why the polygon cannot be
    /// triangulated, to be prefixed with the file and line.
    pub(crate) fn polygon(
        &mut self,
        positions: &[Vec3],
        corners: &[u32],
        triangles: &mut Vec<[u32; 3]>,
    ) -> std::result::Result<(), String> {
        if corners.len() <= 3 {
            fan(corners, triangles);
            return Ok(());
        }
        self.space.clear();
        for &c in corners {
            let v = positions.get(c as usize).ok_or_else(|| format!("vertex index {c} out of range"))?;
            self.space.push([f64::from(v.x), f64::from(v.y), f64::from(v.z)]);
        }
        match self.project() {
            Projection::Flat => {
                // All corners (nearly) on a line: the fan's triangles have no area; they are
                // dropped as degenerate with the others.
                fan(corners, triangles);
                Ok(())
            }
            Projection::NoNetArea => Err(format!(
                "cannot triangulate the polygon of {} corners: it is self-intersecting (its sides \
                 enclose no net area)",
                corners.len()
            )),
            Projection::Plane if self.is_convex() => {
                fan(corners, triangles);
                Ok(())
            }
            Projection::Plane => self.ear_clip(corners, triangles),
        }
    }

    /// Projects the corners in `self.space` into `self.points`, counter-clockwise about the
    /// Newell normal (`self.space` is left relative to the first corner).
    fn project(&mut self) -> Projection {
        let o = self.space[0];
        self.space.iter_mut().for_each(|q| *q = sub3(*q, o));
        let rel = &self.space;
        let mut normal = [0.0; 3];
        for (k, a) in rel.iter().enumerate() {
            let b = rel[(k + 1) % rel.len()];
            let c = cross3(*a, b);
            normal = [normal[0] + c[0], normal[1] + c[1], normal[2] + c[2]];
        }
        let extent = rel.iter().map(|q| dot3(*q, *q)).fold(0.0, f64::max);
        let length = dot3(normal, normal).sqrt();
        // Finite: the loaders refuse non-finite coordinates, and f32 values squared fit in f64.
        if length <= CONVEX_TOLERANCE * extent {
            // Next to no net area: a line (flat) or sides that cancel (a symmetric bow tie).
            let far = rel.iter().copied().fold([0.0; 3], |f, q| if dot3(q, q) > dot3(f, f) { q } else { f });
            let spread = rel.iter().map(|q| dot3(cross3(far, *q), cross3(far, *q)).sqrt()).fold(0.0, f64::max);
            return if spread <= CONVEX_TOLERANCE * extent { Projection::Flat } else { Projection::NoNetArea };
        }
        let n = [normal[0] / length, normal[1] / length, normal[2] / length];
        // u: perpendicular to n, from the axis n is least along; v = n × u, so (u, v, n) is
        // right-handed and the polygon winds counter-clockwise in (u, v).
        let axis = if n[0].abs() <= n[1].abs() && n[0].abs() <= n[2].abs() {
            [1.0, 0.0, 0.0]
        } else if n[1].abs() <= n[2].abs() {
            [0.0, 1.0, 0.0]
        } else {
            [0.0, 0.0, 1.0]
        };
        let u = cross3(axis, n);
        let ul = dot3(u, u).sqrt();
        let u = [u[0] / ul, u[1] / ul, u[2] / ul];
        let v = cross3(n, u);
        self.points.clear();
        self.points.extend(rel.iter().map(|q| [dot3(*q, u), dot3(*q, v)]));
        Projection::Plane
    }

    /// Whether the projected polygon is convex: between its sides of non-zero length only left
    /// turns (or right turns within the tolerance), none of about half a revolution, and the
    /// sides' direction winding once around (counted as its net crossings of +x, in place of
    /// adding up angles).
    fn is_convex(&mut self) -> bool {
        let p = &self.points;
        let sides = &mut self.sides;
        sides.clear();
        sides.extend((0..p.len()).map(|k| sub2(p[(k + 1) % p.len()], p[k])).filter(|e| e[0] != 0.0 || e[1] != 0.0));
        if sides.len() < 3 {
            return true;
        }
        let tolerance = CONVEX_TOLERANCE * CONVEX_TOLERANCE;
        let mut winding = 0i64;
        for (k, a) in sides.iter().enumerate() {
            let b = sides[(k + 1) % sides.len()];
            let (cross, dot) = (cross2(*a, b), dot2(*a, b));
            // |sin| of the turn within the tolerance, squared, without a square root.
            let straight = cross * cross <= tolerance * dot2(*a, *a) * dot2(b, b);
            if (cross < 0.0 && !straight) || (dot < 0.0 && straight) {
                // A right turn, or a turn back.
                return false;
            }
            // Every turn is now under half a revolution either way: the direction crosses +x
            // turning left from below, or turning right from above.
            if a[1] < 0.0 && b[1] >= 0.0 && cross > 0.0 {
                winding += 1;
            } else if a[1] >= 0.0 && b[1] < 0.0 && cross < 0.0 {
                winding -= 1;
            }
        }
        // One revolution; a pentagram's sides wind twice.
        winding == 1
    }

    /// Ear clips the projected polygon (see the module documentation).
    fn ear_clip(&mut self, corners: &[u32], triangles: &mut Vec<[u32; 3]>) -> std::result::Result<(), String> {
        let n = corners.len();
        let no_ear = || {
            format!(
                "cannot triangulate the non-convex polygon of {n} corners: it is self-intersecting (ear \
                 clipping found no ear)"
            )
        };
        self.prev.clear();
        self.prev.extend((0..n).map(|k| (k + n - 1) % n));
        self.next.clear();
        self.next.extend((0..n).map(|k| (k + 1) % n));
        self.reflex.clear();
        for k in 0..n {
            let r = self.orient(self.prev[k], k, self.next[k]) <= 0.0;
            self.reflex.push(r);
        }
        let start = triangles.len();
        let (mut left, mut i, mut tried) = (n, 0usize, 0usize);
        while left > 3 {
            let (a, c) = (self.prev[i], self.next[i]);
            if self.is_ear(a, i, c)? {
                triangles.push([corners[a], corners[i], corners[c]]);
                self.next[a] = c;
                self.prev[c] = a;
                left -= 1;
                tried = 0;
                self.reflex[a] = self.orient(self.prev[a], a, c) <= 0.0;
                self.reflex[c] = self.orient(a, c, self.next[c]) <= 0.0;
                i = c;
            } else {
                tried += 1;
                if tried > left {
                    triangles.truncate(start);
                    return Err(no_ear());
                }
                i = self.next[i];
            }
        }
        let (a, c) = (self.prev[i], self.next[i]);
        let (pa, pi, pc) = (self.points[a], self.points[i], self.points[c]);
        let longest = dot2(sub2(pi, pa), sub2(pi, pa))
            .max(dot2(sub2(pc, pi), sub2(pc, pi)))
            .max(dot2(sub2(pa, pc), sub2(pa, pc)));
        if self.orient(a, i, c) < -CONVEX_TOLERANCE * longest {
            // The last triangle turns the wrong way: a loop of the polygon crossed another.
            triangles.truncate(start);
            return Err(no_ear());
        }
        triangles.push([corners[a], corners[i], corners[c]]);
        Ok(())
    }

    /// Whether corner `i`, between `a` and `c`, is an ear: its triangle turns left (or is flat,
    /// cut off as a triangle without area) and no reflex or flat corner other than these three,
    /// at another position, lies in it (edges included).
    fn is_ear(&mut self, a: usize, i: usize, c: usize) -> std::result::Result<bool, String> {
        let turn = self.orient(a, i, c);
        if turn < 0.0 {
            return Ok(false);
        }
        if turn == 0.0 {
            return Ok(true);
        }
        let (pa, pi, pc) = (self.points[a], self.points[i], self.points[c]);
        let mut j = self.next[c];
        while j != a {
            if self.work_left == 0 {
                return Err(format!(
                    "cannot triangulate the non-convex polygon of {} corners: the file's polygons need \
                     more than {EAR_CLIP_WORK} point tests to ear clip",
                    self.prev.len()
                ));
            }
            self.work_left -= 1;
            let q = self.points[j];
            if self.reflex[j]
                && q != pa
                && q != pi
                && q != pc
                && cross2(sub2(pi, pa), sub2(q, pa)) >= 0.0
                && cross2(sub2(pc, pi), sub2(q, pi)) >= 0.0
                && cross2(sub2(pa, pc), sub2(q, pc)) >= 0.0
            {
                return Ok(false);
            }
            j = self.next[j];
        }
        Ok(true)
    }

    /// Twice the signed area of the projected triangle (a, b, c): positive when it turns left.
    fn orient(&self, a: usize, b: usize, c: usize) -> f64 {
        let (pa, pb, pc) = (self.points[a], self.points[b], self.points[c]);
        cross2(sub2(pb, pa), sub2(pc, pa))
    }
}

/// How a polygon projects.
enum Projection {
    /// Onto the plane of its Newell normal, into `Triangulator::points`.
    Plane,
    /// Its corners (nearly) on a line.
    Flat,
    /// Spread out, but its sides enclose next to no net area.
    NoNetArea,
}

fn sub3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn sub2(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn dot2(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn cross2(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}
