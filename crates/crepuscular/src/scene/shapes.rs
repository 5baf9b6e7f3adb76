//! Built-in parametric shapes: plane, box, UV sphere, torus and (p, q) torus knot.
//!
//! All are centred at the origin, with counter-clockwise winding seen from outside (outward
//! normals). Box, sphere, torus and knot are closed 2-manifolds with shared vertices: seams
//! wrap their indices instead of duplicating vertices, so the edge adjacency later passes
//! build is complete. The plane lies in XZ facing +Y; sphere poles and torus axes are along Y.
//!
//! The torus knot follows the standard curve `((2 + cos qt) cos pt, -sin qt, -(2 + cos qt)
//! sin pt)` (the usual xy-plane curve turned to lie around the Y axis), scaled so its largest
//! distance from the origin, 3, becomes `radius`. The tube is swept along a rotation-minimizing
//! frame (double reflection), with the small leftover twist at the end spread evenly over the
//! curve so the last ring joins the first without a twist seam.
//!
//! The knot's frame follows W. Wang, B. Jüttler, D. Zheng, Y. Liu, *Computation of Rotation
//! Minimizing Frames* (ACM TOG 2008); the rest is no paper.

use std::f64::consts::TAU;

use glam::{DVec3, Vec3};

use crate::scene::mesh::Mesh;

/// Largest segment, side or ring count a shape may have.
pub const MAX_COUNT: u32 = 4096;
/// Largest winding number (`p`, `q`) of a torus knot.
pub const MAX_WINDING: u32 = 64;

/// A built-in shape, sized in object-space units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A rectangle in the XZ plane facing +Y: `size` is its extent along x and z (2 triangles).
    Plane {
        /// Extent along x and z.
        size: [f32; 2],
    },
    /// An axis-aligned box with edge lengths `size` (12 triangles).
    Box {
        /// Edge lengths along x, y, z.
        size: Vec3,
    },
    /// A UV sphere: `segments` around the Y axis, `rings` latitude bands from pole to pole
    /// (`2 * segments * (rings - 1)` triangles). Vertices lie on the sphere.
    Sphere {
        /// Radius.
        radius: f32,
        /// Divisions around the Y axis (at least 3).
        segments: u32,
        /// Latitude bands (at least 2).
        rings: u32,
    },
    /// A ring torus around the Y axis (`2 * segments * sides` triangles).
    Torus {
        /// Distance from the centre to the tube's centre line.
        major_radius: f32,
        /// Tube radius (less than `major_radius`).
        minor_radius: f32,
        /// Divisions along the ring (at least 3).
        segments: u32,
        /// Divisions around the tube (at least 3).
        sides: u32,
    },
    /// A tube around the (p, q) torus knot: winds `p` times around the Y axis and `q` times
    /// through the hole (`2 * segments * sides` triangles). (2, 3) is the trefoil.
    TorusKnot {
        /// Windings around the axis (at least 1, coprime with `q`).
        p: u32,
        /// Windings through the hole (at least 1, coprime with `p`).
        q: u32,
        /// The curve's largest distance from the centre.
        radius: f32,
        /// Tube radius (less than `radius / 3`, the radius of the torus the curve winds on).
        tube_radius: f32,
        /// Divisions along the curve (at least 3; use many more than `p * q` for a smooth knot).
        segments: u32,
        /// Divisions around the tube (at least 3).
        sides: u32,
    },
}

impl Shape {
    /// Checks the parameters: sizes finite and positive, counts within `3..=4096` (rings
    /// `2..=4096`), torus tube thinner than its ring, knot windings coprime in `1..=64` and its
    /// tube thinner than `radius / 3`. The message names the bad parameter.
    pub fn validate(&self) -> Result<(), String> {
        match *self {
            Shape::Plane { size } => {
                positive("plane size x", size[0])?;
                positive("plane size z", size[1])
            }
            Shape::Box { size } => {
                positive("box size x", size.x)?;
                positive("box size y", size.y)?;
                positive("box size z", size.z)
            }
            Shape::Sphere { radius, segments, rings } => {
                positive("sphere radius", radius)?;
                count("sphere segments", segments, 3)?;
                count("sphere rings", rings, 2)
            }
            Shape::Torus { major_radius, minor_radius, segments, sides } => {
                positive("torus major_radius", major_radius)?;
                positive("torus minor_radius", minor_radius)?;
                if minor_radius >= major_radius {
                    return Err(format!(
                        "torus minor_radius ({minor_radius}) must be less than major_radius ({major_radius}): \
                         the tube would intersect itself"
                    ));
                }
                count("torus segments", segments, 3)?;
                count("torus sides", sides, 3)
            }
            Shape::TorusKnot { p, q, radius, tube_radius, segments, sides } => {
                for (name, w) in [("p", p), ("q", q)] {
                    if !(1..=MAX_WINDING).contains(&w) {
                        return Err(format!("torus knot {name} is {w}, must be in 1..={MAX_WINDING}"));
                    }
                }
                if gcd(p, q) != 1 {
                    return Err(format!("torus knot p ({p}) and q ({q}) must be coprime (else it is a link)"));
                }
                positive("torus knot radius", radius)?;
                positive("torus knot tube_radius", tube_radius)?;
                if tube_radius >= radius / 3.0 {
                    return Err(format!(
                        "torus knot tube_radius ({tube_radius}) must be less than radius / 3 ({}), the radius of the \
                         torus the knot winds on",
                        radius / 3.0
                    ));
                }
                count("torus knot segments", segments, 3)?;
                count("torus knot sides", sides, 3)
            }
        }
    }

    /// Number of triangles [`Shape::mesh`] produces for a shape that passes
    /// [`Shape::validate`], from the formula alone (no mesh is built): plane 2, box 12,
    /// sphere `2 * segments * (rings - 1)`, torus and knot `2 * segments * sides`.
    pub fn triangle_count(&self) -> u64 {
        match *self {
            Shape::Plane { .. } => 2,
            Shape::Box { .. } => 12,
            Shape::Sphere { segments, rings, .. } => 2 * u64::from(segments) * u64::from(rings.saturating_sub(1)),
            Shape::Torus { segments, sides, .. } | Shape::TorusKnot { segments, sides, .. } => {
                2 * u64::from(segments) * u64::from(sides)
            }
        }
    }

    /// Builds the mesh. Call [`Shape::validate`] first: for invalid parameters the result is
    /// meaningless (counts are clamped into their valid range, so it never panics).
    pub fn mesh(&self) -> Mesh {
        match *self {
            Shape::Plane { size } => {
                let (x, z) = (size[0] / 2.0, size[1] / 2.0);
                Mesh {
                    positions: vec![
                        Vec3::new(-x, 0.0, -z),
                        Vec3::new(-x, 0.0, z),
                        Vec3::new(x, 0.0, z),
                        Vec3::new(x, 0.0, -z),
                    ],
                    triangles: vec![[0, 1, 2], [0, 2, 3]],
                }
            }
            Shape::Box { size } => box_mesh(size / 2.0),
            Shape::Sphere { radius, segments, rings } => sphere(f64::from(radius), clamp(segments, 3), clamp(rings, 2)),
            Shape::Torus { major_radius, minor_radius, segments, sides } => {
                let (segments, sides) = (clamp(segments, 3), clamp(sides, 3));
                let (big, small) = (f64::from(major_radius), f64::from(minor_radius));
                let frames: Vec<Frame> = (0..segments)
                    .map(|i| {
                        let u = TAU * f64::from(i) / f64::from(segments);
                        let radial = DVec3::new(u.cos(), 0.0, u.sin());
                        Frame { centre: big * radial, tangent: DVec3::new(-u.sin(), 0.0, u.cos()), normal: radial }
                    })
                    .collect();
                tube(&frames, small, sides)
            }
            Shape::TorusKnot { p, q, radius, tube_radius, segments, sides } => {
                let frames = knot_frames(p.max(1), q.max(1), f64::from(radius), clamp(segments, 3));
                tube(&frames, f64::from(tube_radius), clamp(sides, 3))
            }
        }
    }
}

fn positive(name: &str, v: f32) -> Result<(), String> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(format!("{name} is {v}, must be finite and positive"))
    }
}

fn count(name: &str, v: u32, min: u32) -> Result<(), String> {
    if (min..=MAX_COUNT).contains(&v) {
        Ok(())
    } else {
        Err(format!("{name} is {v}, must be in {min}..={MAX_COUNT}"))
    }
}

fn clamp(v: u32, min: u32) -> u32 {
    v.clamp(min, MAX_COUNT)
}

fn gcd(a: u32, b: u32) -> u32 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// An axis-aligned box with half extents `h`: corner `i` has x, y, z from bits 0, 1, 2.
fn box_mesh(h: Vec3) -> Mesh {
    let positions = (0..8)
        .map(|i| {
            let s = |bit: u32| if i & (1 << bit) != 0 { 1.0 } else { -1.0 };
            Vec3::new(s(0) * h.x, s(1) * h.y, s(2) * h.z)
        })
        .collect();
    // Each face's corners counter-clockwise seen from outside: +x, -x, +y, -y, +z, -z.
    let faces: [[u32; 4]; 6] = [[1, 3, 7, 5], [0, 4, 6, 2], [2, 6, 7, 3], [0, 1, 5, 4], [4, 5, 7, 6], [0, 2, 3, 1]];
    let triangles = faces.iter().flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]]).collect();
    Mesh { positions, triangles }
}

/// A UV sphere: vertex 0 is the north pole (+y), then `rings - 1` rings of `segments` vertices
/// from north to south, then the south pole.
fn sphere(radius: f64, segments: u32, rings: u32) -> Mesh {
    let mut positions = vec![Vec3::new(0.0, radius as f32, 0.0)];
    for k in 1..rings {
        let theta = std::f64::consts::PI * f64::from(k) / f64::from(rings);
        for j in 0..segments {
            let phi = TAU * f64::from(j) / f64::from(segments);
            let p = radius * DVec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin());
            positions.push(p.as_vec3());
        }
    }
    positions.push(Vec3::new(0.0, -radius as f32, 0.0));
    let south = positions.len() as u32 - 1;
    let ring = |k: u32, j: u32| 1 + (k - 1) * segments + j % segments;
    let mut triangles = Vec::with_capacity(2 * segments as usize * (rings as usize - 1));
    for j in 0..segments {
        triangles.push([0, ring(1, j + 1), ring(1, j)]);
    }
    for k in 1..rings - 1 {
        for j in 0..segments {
            let (a, b, c, d) = (ring(k, j), ring(k, j + 1), ring(k + 1, j + 1), ring(k + 1, j));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    for j in 0..segments {
        triangles.push([south, ring(rings - 1, j), ring(rings - 1, j + 1)]);
    }
    Mesh { positions, triangles }
}

/// A point of a tube's centre line with an orthonormal frame (`normal` perpendicular to
/// `tangent`; the binormal is `tangent x normal`).
struct Frame {
    centre: DVec3,
    tangent: DVec3,
    normal: DVec3,
}

/// A closed tube of `sides`-gons around a closed curve given by `frames` (the last frame
/// connects back to the first). Vertex `(i, k)` is `i * sides + k`.
fn tube(frames: &[Frame], radius: f64, sides: u32) -> Mesh {
    let segments = frames.len() as u32;
    let mut positions = Vec::with_capacity(frames.len() * sides as usize);
    for f in frames {
        let binormal = f.tangent.cross(f.normal);
        for k in 0..sides {
            let a = TAU * f64::from(k) / f64::from(sides);
            positions.push((f.centre + radius * (a.cos() * f.normal + a.sin() * binormal)).as_vec3());
        }
    }
    let vertex = |i: u32, k: u32| (i % segments) * sides + k % sides;
    let mut triangles = Vec::with_capacity(2 * positions.len());
    for i in 0..segments {
        for k in 0..sides {
            // Around the tube first, then along it: (d/dk x d/di) points outward.
            let (a, b, c, d) = (vertex(i, k), vertex(i, k + 1), vertex(i + 1, k + 1), vertex(i + 1, k));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    Mesh { positions, triangles }
}

/// The torus knot curve and its derivative at `t`, scaled by `s`.
fn knot_curve(p: f64, q: f64, s: f64, t: f64) -> (DVec3, DVec3) {
    let (sp, cp, sq, cq) = ((p * t).sin(), (p * t).cos(), (q * t).sin(), (q * t).cos());
    let rho = 2.0 + cq;
    let position = s * DVec3::new(rho * cp, -sq, -rho * sp);
    let derivative = s * DVec3::new(-q * sq * cp - p * rho * sp, -q * cq, q * sq * sp - p * rho * cp);
    (position, derivative)
}

/// Rotation-minimizing frames at `segments` evenly spaced parameters of the knot, with the
/// closing twist distributed so the frame after the last equals the first.
fn knot_frames(p: u32, q: u32, radius: f64, segments: u32) -> Vec<Frame> {
    let (p, q, s) = (f64::from(p), f64::from(q), radius / 3.0);
    // The derivative never vanishes: its component along the direction of motion around the
    // axis is p * (2 + cos qt) * s >= p * s > 0.
    let sample = |i: u32| {
        let (c, d) = knot_curve(p, q, s, TAU * f64::from(i) / f64::from(segments));
        (c, d.normalize())
    };
    let (c0, t0) = sample(0);
    let helper = if t0.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
    let n0 = t0.cross(helper).normalize();
    let mut frames = vec![Frame { centre: c0, tangent: t0, normal: n0 }];
    // Double reflection (Wang et al. 2008), carried one step past the end to measure the twist.
    let mut last = (c0, t0, n0);
    for i in 1..=segments {
        let (x0, t0, r0) = last;
        let (x1, t1) = sample(i);
        let v1 = x1 - x0;
        let c1 = v1.length_squared();
        let (rl, tl) =
            if c1 > 0.0 { (r0 - (2.0 / c1) * v1.dot(r0) * v1, t0 - (2.0 / c1) * v1.dot(t0) * v1) } else { (r0, t0) };
        let v2 = t1 - tl;
        let c2 = v2.length_squared();
        let r1 = if c2 > 1e-30 { rl - (2.0 / c2) * v2.dot(rl) * v2 } else { rl };
        // Re-orthonormalize against rounding drift.
        let r1 = (r1 - r1.dot(t1) * t1).normalize();
        last = (x1, t1, r1);
        if i < segments {
            frames.push(Frame { centre: x1, tangent: t1, normal: r1 });
        }
    }
    // Signed angle about the tangent from the carried-around normal back to the first one.
    let (_, t_end, r_end) = last;
    let twist = t_end.dot(r_end.cross(n0)).atan2(r_end.dot(n0));
    for (i, f) in frames.iter_mut().enumerate() {
        let a = twist * i as f64 / f64::from(segments);
        f.normal = a.cos() * f.normal + a.sin() * f.tangent.cross(f.normal);
    }
    frames
}

#[cfg(test)]
mod tests {
    use std::collections::HashMap;
    use std::f64::consts::PI;

    use super::*;

    fn signed_volume(mesh: &Mesh) -> f64 {
        mesh.triangle_positions().map(|[a, b, c]| a.as_dvec3().dot(b.as_dvec3().cross(c.as_dvec3())) / 6.0).sum()
    }

    /// Asserts every undirected edge is used by exactly two triangles, once in each direction
    /// (closed, consistently oriented 2-manifold), and returns V - E + F.
    fn euler_of_closed_manifold(mesh: &Mesh) -> i64 {
        let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
        for t in &mesh.triangles {
            for k in 0..3 {
                *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
            }
        }
        for (&(a, b), &n) in &directed {
            // Each directed edge once, and its reverse once: two faces, opposite directions.
            assert_eq!(n, 1, "edge {a}->{b} used {n} times in the same direction");
            assert_eq!(directed.get(&(b, a)), Some(&1), "edge {a}->{b} has no opposite");
        }
        // No welding needed: the shapes must already share every vertex (no duplicates).
        let mut seen = std::collections::HashSet::new();
        for p in &mesh.positions {
            assert!(seen.insert(p.to_array().map(f32::to_bits)), "duplicate vertex {p}");
        }
        let used: std::collections::HashSet<u32> = mesh.triangles.iter().flatten().copied().collect();
        assert_eq!(used.len(), mesh.positions.len(), "unreferenced vertices");
        mesh.positions.len() as i64 - (directed.len() / 2) as i64 + mesh.triangles.len() as i64
    }

    /// Volume of a polyhedron made by revolving, in `m` steps, the (rho, y) profile polyline
    /// `profile` (closed or ending on the axis), when each band between profile points is a
    /// planar trapezoid: each of the m wedges' horizontal slices is a triangle (or a difference
    /// of two) of area sin(2 pi/m) rho^2 / 2, so V = m sin(2 pi/m) / 2 * integral of rho^2 dy.
    fn revolved_volume(profile: &[(f64, f64)], m: u32) -> f64 {
        let integral: f64 = profile
            .windows(2)
            .map(|w| {
                let ((ra, ya), (rb, yb)) = (w[0], w[1]);
                (ya - yb) * (ra * ra + ra * rb + rb * rb) / 3.0
            })
            .sum();
        f64::from(m) * (TAU / f64::from(m)).sin() / 2.0 * integral
    }

    #[test]
    fn triangle_counts_match_the_formula() {
        let shapes = [
            Shape::Plane { size: [2.0, 3.0] },
            Shape::Box { size: Vec3::new(1.0, 2.0, 3.0) },
            Shape::Sphere { radius: 1.0, segments: 3, rings: 2 },
            Shape::Sphere { radius: 1.0, segments: 17, rings: 9 },
            Shape::Torus { major_radius: 1.0, minor_radius: 0.25, segments: 24, sides: 12 },
            Shape::TorusKnot { p: 2, q: 3, radius: 1.0, tube_radius: 0.1, segments: 120, sides: 8 },
            Shape::TorusKnot { p: 3, q: 5, radius: 2.0, tube_radius: 0.1, segments: 300, sides: 5 },
        ];
        for shape in shapes {
            shape.validate().unwrap();
            // The formula is what budgets are checked against; the mesh must honour it exactly.
            assert_eq!(shape.mesh().triangles.len() as u64, shape.triangle_count(), "{shape:?}");
        }
    }

    #[test]
    fn plane_faces_up() {
        let m = Shape::Plane { size: [2.0, 4.0] }.mesh();
        for [a, b, c] in m.triangle_positions() {
            let n = (b - a).cross(c - a);
            // Each triangle is half the 2 x 4 rectangle: normal +Y with length 2 * area = 8.
            assert_eq!(n, Vec3::new(0.0, 8.0, 0.0));
        }
        // Centred: bounds are +-1 in x, +-2 in z, exactly (halving is exact).
        assert_eq!(m.bounds(), (Vec3::new(-1.0, 0.0, -2.0), Vec3::new(1.0, 0.0, 2.0)));
    }

    #[test]
    fn box_is_closed_outward_and_exact() {
        let m = Shape::Box { size: Vec3::new(1.0, 2.0, 3.0) }.mesh();
        // A box is a sphere topologically.
        assert_eq!(euler_of_closed_manifold(&m), 2);
        // Half extents are exact in f32 and the volume sums exactly representable products, so
        // only f64 summation rounding (~1e-16 relative) separates it from 1 * 2 * 3.
        assert!((signed_volume(&m) - 6.0).abs() < 1e-12, "{}", signed_volume(&m));
        // Every face normal points away from the centre (the box is convex).
        for [a, b, c] in m.triangle_positions() {
            assert!((b - a).cross(c - a).dot(a + b + c) > 0.0);
        }
    }

    #[test]
    fn sphere_is_closed_outward_with_the_right_volume() {
        for (segments, rings) in [(3, 2), (4, 3), (32, 16), (64, 33)] {
            let r = 1.5f64;
            let m = Shape::Sphere { radius: r as f32, segments, rings }.mesh();
            assert_eq!(euler_of_closed_manifold(&m), 2, "{segments}x{rings}");
            // The mesh is exactly the revolved polygon with vertices at the ring latitudes.
            let profile: Vec<(f64, f64)> = (0..=rings)
                .map(|k| {
                    let theta = PI * f64::from(k) / f64::from(rings);
                    (r * theta.sin(), r * theta.cos())
                })
                .collect();
            let polygonal = revolved_volume(&profile, segments);
            let v = signed_volume(&m);
            // Positions are rounded to f32 (relative 6e-8 each), so the volume agrees with the
            // polygonal formula to well within 1e-6 relative.
            assert!(((v - polygonal) / polygonal).abs() < 1e-6, "{segments}x{rings}: {v} vs {polygonal}");
            // The sphere's volume exceeds the inscribed polyhedron's by exactly the polygonal
            // approximation error computed above (plus the same f32 rounding).
            let sphere = 4.0 / 3.0 * PI * r.powi(3);
            assert!(v > 0.0 && v < sphere);
            assert!((sphere - v) <= (sphere - polygonal) + 1e-6 * sphere);
        }
        // And the error shrinks as it should: 64 x 33 is within 0.5% of the sphere (measured
        // 0.39%: the segment term 1 - sin(2 pi/m) / (2 pi/m) is 0.16%, the rings give the rest).
        let m = Shape::Sphere { radius: 1.0, segments: 64, rings: 33 }.mesh();
        assert!((signed_volume(&m) / (4.0 / 3.0 * PI) - 1.0).abs() < 5e-3);
    }

    #[test]
    fn torus_is_closed_outward_with_the_right_volume() {
        for (segments, sides) in [(3, 3), (24, 12), (128, 64)] {
            let (big, small) = (2.0f64, 0.5f64);
            let m = Shape::Torus { major_radius: big as f32, minor_radius: small as f32, segments, sides }.mesh();
            // A torus has genus 1: V - E + F = 0.
            assert_eq!(euler_of_closed_manifold(&m), 0, "{segments}x{sides}");
            // Revolving the regular `sides`-gon of circumradius r centred at rho = R: Pappus'
            // discrete form V = m sin(2pi/m) * area * R with area = n/2 r^2 sin(2pi/n).
            let n = f64::from(sides);
            let polygonal = f64::from(segments)
                * (TAU / f64::from(segments)).sin()
                * (n / 2.0 * small * small * (TAU / n).sin())
                * big;
            let v = signed_volume(&m);
            // f32 positions: agreement to 1e-6 relative, as for the sphere.
            assert!(((v - polygonal) / polygonal).abs() < 1e-6, "{segments}x{sides}: {v} vs {polygonal}");
            let torus = 2.0 * PI * PI * big * small * small;
            // Inscribed in the smooth torus: smaller by exactly the polygonal error.
            assert!(v > 0.0 && v < torus && (torus - v) <= (torus - polygonal) + 1e-6 * torus);
        }
    }

    #[test]
    fn torus_knot_is_closed_outward_and_untwisted() {
        for (p, q) in [(2, 3), (3, 2), (3, 5), (1, 1), (5, 2)] {
            let (segments, sides) = (512, 16);
            let (radius, tube) = (1.0f64, 0.08f64);
            let shape = Shape::TorusKnot { p, q, radius: radius as f32, tube_radius: tube as f32, segments, sides };
            shape.validate().unwrap();
            let m = shape.mesh();
            // A knotted tube is still a torus topologically.
            assert_eq!(euler_of_closed_manifold(&m), 0, "({p},{q})");
            // Volume of a tube (no self-overlap) is cross-section area times centre-line length
            // (Pappus-Guldin); here the regular 16-gon's area times the polyline length.
            let n = f64::from(sides);
            let area = n / 2.0 * tube * tube * (TAU / n).sin();
            let length: f64 = (0..segments)
                .map(|i| {
                    let at = |i: u32| {
                        knot_curve(f64::from(p), f64::from(q), radius / 3.0, TAU * f64::from(i) / f64::from(segments)).0
                    };
                    (at(i + 1) - at(i)).length()
                })
                .sum();
            let v = signed_volume(&m);
            // Sweeping in discrete steps differs from the smooth formula by O((curvature * step)^2)
            // (inner and outer sides of each bent piece no longer cancel exactly); measured at
            // most 6.7e-4 relative for these knots with 512 segments; 2e-3 leaves room for that
            // while a wrong tube radius or cross-section (volume ~ radius^2) or a self-overlapping
            // tube would be far off. Orientation errors are caught by the sign and the edge test.
            assert!(((v - area * length) / (area * length)).abs() < 2e-3, "({p},{q}): {v} vs {}", area * length);
            // The curve's largest distance from the origin is `radius` (3 before scaling),
            // reached where cos qt = 1; the tube adds at most its radius.
            let max = m.positions.iter().map(|p| p.length()).fold(0.0f32, f32::max) as f64;
            assert!(max <= radius + tube + 1e-6 && max >= radius, "({p},{q}): max radius {max}");
            // No twist seam. The curve is mirror-symmetric about t = 0, so the step from the
            // last ring into ring 0 must equal the step from ring 0 to ring 1 (largest distance
            // between corresponding vertices). Without the twist correction the frame comes
            // back rotated (measured: 3.03 rad for (2,3), 1.41 for (5,2), 0.26 for (1,1)), which
            // would add up to 2 * tube * sin(angle / 2) (0.16 for the trefoil) to the closing step
            // against regular steps of 0.014..0.067; 1% allows for rounding only.
            let s = sides as usize;
            let ring_step = |i: usize, j: usize| {
                (0..s).map(|k| (m.positions[i * s + k] - m.positions[j * s + k]).length()).fold(0.0f32, f32::max)
            };
            let closing = ring_step(segments as usize - 1, 0);
            let opening = ring_step(0, 1);
            assert!((closing - opening).abs() <= 0.01 * opening, "({p},{q}): closing step {closing} vs {opening}");
        }
    }

    #[test]
    fn validation_names_bad_parameters() {
        let cases: &[(Shape, &str)] = &[
            (Shape::Plane { size: [0.0, 1.0] }, "plane size x"),
            (Shape::Box { size: Vec3::new(1.0, f32::NAN, 1.0) }, "box size y"),
            (Shape::Sphere { radius: -1.0, segments: 8, rings: 4 }, "sphere radius"),
            (Shape::Sphere { radius: 1.0, segments: 2, rings: 4 }, "sphere segments"),
            (Shape::Sphere { radius: 1.0, segments: 8, rings: 1 }, "sphere rings"),
            (Shape::Sphere { radius: 1.0, segments: 5000, rings: 4 }, "4096"),
            (Shape::Torus { major_radius: 1.0, minor_radius: 1.0, segments: 8, sides: 8 }, "less than major_radius"),
            (Shape::Torus { major_radius: 1.0, minor_radius: 0.2, segments: 8, sides: 2 }, "torus sides"),
            (Shape::TorusKnot { p: 2, q: 4, radius: 1.0, tube_radius: 0.1, segments: 64, sides: 8 }, "coprime"),
            (Shape::TorusKnot { p: 0, q: 1, radius: 1.0, tube_radius: 0.1, segments: 64, sides: 8 }, "torus knot p"),
            (Shape::TorusKnot { p: 2, q: 3, radius: 1.0, tube_radius: 0.4, segments: 64, sides: 8 }, "radius / 3"),
            (
                Shape::TorusKnot { p: 2, q: 3, radius: f32::INFINITY, tube_radius: 0.1, segments: 64, sides: 8 },
                "torus knot radius",
            ),
        ];
        for (shape, needle) in cases {
            let msg = shape.validate().expect_err("must be invalid");
            assert!(msg.contains(needle), "{shape:?}: `{msg}` lacks `{needle}`");
            // Invalid shapes still build without panicking (counts are clamped).
            let _ = shape.mesh();
        }
    }
}
