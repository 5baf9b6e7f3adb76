//! Wavefront OBJ: reading positions and faces, and writing a mesh back out.
//!
//! Read: `v x y z [w]` (extra numbers after `z`, a weight or the common `r g b` colour
//! extension, are checked to be numbers and ignored) and `f` with corners `i`, `i/t`, `i//n` or
//! `i/t/n`. Indices are 1-based; negative indices count back from the latest vertex (`-1` is the
//! last one defined so far). Polygons are fanned when convex and ear clipped otherwise, in the
//! plane of their Newell normal (see `polygon.rs`); a self-intersecting one that cannot be
//! triangulated is an error on its line. Everything else (`vn`, `vt`, `g`, `o`, `s`, `usemtl`, `mtllib`, lines,
//! comments, unknown statements) is ignored; `\` line continuations are not supported. A
//! leading UTF-8 byte order mark is skipped. Errors carry the line number.

use std::path::Path;

use glam::Vec3;

use super::polygon::Triangulator;
use super::{is_finite, strip_bom, MeshLimits};
use crate::error::{Error, Result};
use crate::scene::mesh::Mesh;

/// Parses OBJ text (bytes; invalid UTF-8 is tolerated in the statements we ignore).
pub(crate) fn parse(path: &Path, bytes: &[u8], limits: &MeshLimits) -> Result<Mesh> {
    let text = String::from_utf8_lossy(strip_bom(bytes));
    let mut mesh = Mesh::default();
    let mut corners: Vec<u32> = Vec::new();
    let mut triangulator = Triangulator::default();
    for (n, line) in text.lines().enumerate() {
        let err = |message: String| Error::input(path, Some(format!("line {}", n + 1)), message);
        let mut words = line.split_ascii_whitespace();
        match words.next() {
            Some("v") => {
                let mut coord = [0.0f32; 3];
                for (axis, c) in coord.iter_mut().enumerate() {
                    let word = words.next().ok_or_else(|| err(format!("vertex has {axis} coordinates, needs 3")))?;
                    *c = parse_number(word).ok_or_else(|| err(format!("bad number `{word}` in vertex")))?;
                }
                for word in words {
                    parse_number(word).ok_or_else(|| err(format!("bad number `{word}` in vertex")))?;
                }
                let p = Vec3::from(coord);
                if !is_finite(p) {
                    return Err(err(format!("vertex coordinate is not finite: {} {} {}", p.x, p.y, p.z)));
                }
                if mesh.positions.len() >= limits.max_vertices() {
                    return Err(limits.too_many_vertices(path, Some(format!("line {}", n + 1)), "vertices"));
                }
                mesh.positions.push(p);
            }
            Some("f") => {
                corners.clear();
                for word in words {
                    corners.push(resolve_index(word, mesh.positions.len()).map_err(&err)?);
                }
                if corners.len() < 3 {
                    return Err(err(format!("face has {} vertices, needs at least 3", corners.len())));
                }
                if mesh.triangles.len() + corners.len() - 2 > limits.max_triangles {
                    return Err(limits.too_many_triangles(path, Some(format!("line {}", n + 1)), "triangles"));
                }
                triangulator.polygon(&mesh.positions, &corners, &mut mesh.triangles).map_err(&err)?;
            }
            _ => {}
        }
    }
    Ok(mesh)
}

/// A finite-or-not `f32` (finiteness is checked by the caller so it can say so).
fn parse_number(word: &str) -> Option<f32> {
    word.parse::<f32>().ok()
}

/// The 0-based vertex index of a face corner `i[/t[/n]]`, given `count` vertices so far.
fn resolve_index(word: &str, count: usize) -> std::result::Result<u32, String> {
    let index = word.split('/').next().unwrap_or(word);
    let i: i64 = index.parse().map_err(|_| format!("bad vertex index `{word}` in face"))?;
    let resolved = match i {
        0 => return Err("vertex index 0 in face (OBJ indices start at 1)".into()),
        // 1-based from the first vertex.
        i if i > 0 => i - 1,
        // Relative: -1 is the latest vertex.
        i => (count as i64).saturating_add(i),
    };
    if resolved < 0 || resolved >= count as i64 {
        return Err(format!("vertex index {i} out of range: {count} vertices defined so far"));
    }
    // `count` is at most the vertex limit, below 2^32, so the index fits in u32.
    u32::try_from(resolved).map_err(|_| format!("vertex index {i} too large"))
}

/// Writes `mesh` as OBJ: a comment, one `v` line per vertex and one `f` line per triangle.
///
/// Coordinates are written in Rust's shortest round-trip form, so loading the file again gives
/// bit-identical positions.
pub fn write_obj(mesh: &Mesh, w: &mut impl std::io::Write) -> std::io::Result<()> {
    writeln!(w, "# crepuscular export: {} vertices, {} triangles", mesh.positions.len(), mesh.triangles.len())?;
    for p in &mesh.positions {
        writeln!(w, "v {} {} {}", p.x, p.y, p.z)?;
    }
    for t in &mesh.triangles {
        writeln!(w, "f {} {} {}", u64::from(t[0]) + 1, u64::from(t[1]) + 1, u64::from(t[2]) + 1)?;
    }
    Ok(())
}

/// Test-only writer: OBJ with every triangle's corners split (no sharing, as at UV seams) and
/// all four corner syntaxes, relative indices and ignorable statements mixed in.
#[cfg(test)]
pub(crate) fn write_split_test_obj(mesh: &Mesh) -> String {
    use std::fmt::Write;
    let mut s = String::from("# test file\nmtllib none.mtl\no object\ng group\ns 1\nusemtl stuff\n");
    let mut count = 0i64;
    for (n, tri) in mesh.triangle_positions().enumerate() {
        for p in tri {
            // Include a `w` on some vertices: it must be ignored.
            if n % 5 == 0 {
                writeln!(s, "v {} {} {} 1", p.x, p.y, p.z).unwrap();
            } else {
                writeln!(s, "v {} {} {}", p.x, p.y, p.z).unwrap();
            }
            writeln!(s, "vt 0.5 0.5\nvn 0 0 1").unwrap();
        }
        count += 3;
        // Corner references: absolute (1-based) or relative (negative).
        let idx = |k: i64| if n % 2 == 0 { (count - 2 + k).to_string() } else { (k - 3).to_string() };
        let corner = |k: i64| match (n + k as usize) % 4 {
            0 => idx(k),
            1 => format!("{}/{}", idx(k), idx(k)),
            2 => format!("{}//{}", idx(k), idx(k)),
            _ => format!("{}/{}/{}", idx(k), idx(k), idx(k)),
        };
        writeln!(s, "f {} {} {}", corner(0), corner(1), corner(2)).unwrap();
    }
    s
}

#[cfg(test)]
mod tests {
    use super::super::load_mesh_from_bytes;
    use super::super::test_util::*;
    use super::*;

    fn load(text: &str) -> Result<Mesh> {
        load_mesh_from_bytes(Path::new("t.obj"), text.as_bytes())
    }

    fn message(text: &str) -> String {
        load(text).expect_err("must fail").to_string()
    }

    #[test]
    fn quad_and_pentagon_fan_triangulate() {
        let m = load("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv -1 0.5 0\nf 1 2 3 4\nf 1 4 5\n").unwrap();
        // A quad fans to (1,2,3),(1,3,4); the triangle stays: 3 triangles, 0-based.
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 3, 4]]);
    }

    #[test]
    fn a_non_convex_polygon_is_ear_clipped() {
        // Issue 24: a 100-corner star was fanned from its first corner, the fan spilling out
        // of the star (1.679 m² of triangles for a 0.235 m² star there).
        let (corners, normal, area) = star(50);
        let mut text: String = corners.iter().map(|p| format!("v {} {} {}\n", p.x, p.y, p.z)).collect();
        text.push('f');
        (1..=corners.len()).for_each(|i| text.push_str(&format!(" {i}")));
        let m = load(&text).unwrap();
        assert_eq!(m.triangles.len(), 98);
        let (sum, flipped) = area_and_flipped(&m, normal);
        // The triangles tile the star: their area is the star's. Tolerance: the f32 corners are
        // within 2^-24 relative of the exact star, moving its area by about 1e-7 relative.
        assert!((sum - area).abs() < 1e-5 * area, "{sum} m² of triangles for a star of {area} m²");
        // And every one keeps the polygon's winding.
        assert_eq!(flipped, 0);
    }

    #[test]
    fn convex_polygons_in_any_plane_are_still_fanned() {
        // A regular 12-gon in a tilted plane, with a duplicated corner and a corner on a side:
        // convex, so the fan, index for index, as before ear clipping existed.
        let (u, v) = (glam::Vec3::new(1.0, 2.0, 2.0) / 3.0, glam::Vec3::new(2.0, 1.0, -2.0) / 3.0);
        let mut text = String::new();
        for k in 0..12 {
            let a = std::f32::consts::TAU * k as f32 / 12.0;
            let p = a.cos() * u + a.sin() * v;
            text.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
        }
        text.push_str("f 1 2 3 4 5 6 7 8 9 10 11 12\n");
        let m = load(&text).unwrap();
        let fan: Vec<[u32; 3]> = (1..11).map(|i| [0, i, i + 1]).collect();
        assert_eq!(m.triangles, fan);
    }

    #[test]
    fn a_self_intersecting_polygon_is_an_error_on_its_line() {
        let quad = "v 0 0 0\nv 2 2 0\nv 2 0 0\nv 0 1 0\n";
        // A symmetric bow tie encloses no net area; a lopsided one leaves ear clipping no ear;
        // a pentagram has ears at first, but what is left of it has none.
        let pentagram: String = (0..5)
            .map(|k| {
                let a = std::f32::consts::TAU * (2 * k) as f32 / 5.0;
                format!("v {} {} 0\n", a.cos(), a.sin())
            })
            .collect();
        let cases = [
            ("v 0 0 0\nv 1 1 0\nv 1 0 0\nv 0 1 0\nf 1 2 3 4\n".to_string(), "no net area"),
            (format!("{quad}f 1 2 3 4\n"), "no ear"),
            (format!("{pentagram}f 1 2 3 4 5\n"), "no ear"),
        ];
        for (text, why) in cases {
            let msg = message(&text);
            let line = format!("line {}", text.lines().count());
            assert!(msg.contains("t.obj") && msg.contains(&line), "{msg}");
            assert!(msg.contains("self-intersecting") && msg.contains(why), "{msg}");
        }
    }

    #[test]
    fn corner_syntaxes_and_relative_indices() {
        let text = "v 0 0 0\nvt 0 0\nvn 0 0 1\nv 1 0 0\nv 0 1 0\nf 1/1 2//1 3/1/1\nf -3 -2 -1\n";
        let m = load(text).unwrap();
        // Both faces name vertices 1,2,3; welding keeps 3 vertices and the two equal triangles.
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 1, 2]]);
    }

    #[test]
    fn write_obj_round_trips_exactly() {
        let mut mesh = crate::scene::shapes::Shape::Sphere { radius: 0.7, segments: 9, rings: 5 }.mesh();
        mesh.weld();
        let mut out = Vec::new();
        write_obj(&mesh, &mut out).unwrap();
        let back = load_mesh_from_bytes(Path::new("x.obj"), &out).unwrap();
        // `{}` on f32 is the shortest string that parses back to the same bits, and the writer
        // keeps vertex order, so the whole mesh (not just its triangle set) is identical.
        assert_eq!(back, mesh);
    }

    #[test]
    fn errors_name_line_and_problem() {
        // Each case: the file, and substrings the message must contain (file, line, what).
        let cases: &[(&str, &[&str])] = &[
            ("v 0 0 0\nv 1 x 0\n", &["line 2", "bad number `x`"]),
            ("v 0 0\n", &["line 1", "needs 3"]),
            ("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n", &["line 3", "not finite"]),
            ("v 0 0 0\nv 1 0 0\nv inf 1 0\n", &["line 3", "not finite"]),
            ("v 0 0 0\nv 1 0 0\nv 1e39 1 0\n", &["line 3", "not finite"]),
            ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", &["line 4", "index 0"]),
            ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", &["line 4", "index 4 out of range", "3 vertices"]),
            ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n", &["line 4", "index -4 out of range"]),
            ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", &["line 4", "2 vertices"]),
            ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 a\n", &["line 4", "bad vertex index `a`"]),
            // Forward references are not allowed: indices refer to vertices defined so far.
            ("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n", &["line 1", "out of range"]),
            ("", &["no triangles"]),
            ("v 0 0 0\nv 1 0 0\nv 0 1 0\n", &["no triangles"]),
            ("v 0 0 0\nv 0 0 0\nv 0 1 0\nf 1 2 3\n", &["no triangles", "degenerate"]),
        ];
        for (text, needles) in cases {
            let msg = message(text);
            assert!(msg.contains("t.obj"), "{msg}");
            for needle in *needles {
                assert!(msg.contains(needle), "{text:?}: `{msg}` lacks `{needle}`");
            }
        }
    }

    #[test]
    fn budget_is_checked_before_fanning() {
        let limits = MeshLimits::with_max_triangles(10);
        // A 13-gon fans to 11 triangles: over a budget of 10, refused on its line.
        let mut text = "v 0 0 0\n".repeat(13);
        text.push('f');
        for i in 1..=13 {
            text.push_str(&format!(" {i}"));
        }
        let msg = super::super::load_mesh_from_bytes_with_limits(Path::new("t.obj"), text.as_bytes(), &limits)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("line 14") && msg.contains("triangle budget of 10"), "{msg}");
        // 31 vertices pass the limit of 3 per triangle of the budget (30).
        let msg = super::super::load_mesh_from_bytes_with_limits(
            Path::new("t.obj"),
            "v 0 0 0\n".repeat(31).as_bytes(),
            &limits,
        )
        .unwrap_err()
        .to_string();
        assert!(msg.contains("line 31") && msg.contains("vertex limit of 30"), "{msg}");
    }

    #[test]
    fn truncation_never_panics() {
        let mut mesh = tetrahedron();
        mesh.weld();
        let text = write_split_test_obj(&mesh);
        // OBJ declares no counts, so a file cut at a line boundary is a valid smaller mesh: we
        // can only require no panic, and that any error names the file.
        for cut in 0..text.len() {
            if let Err(e) = load_mesh_from_bytes(Path::new("t.obj"), &text.as_bytes()[..cut]) {
                assert!(e.to_string().contains("t.obj"), "{e}");
            }
        }
    }
}
