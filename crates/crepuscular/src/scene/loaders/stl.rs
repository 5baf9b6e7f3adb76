//! STL, ASCII and binary. STL stores unshared triangles; welding restores the sharing.
//!
//! Binary: an 80-byte header, a little-endian `u32` triangle count `n`, then `n` records of
//! 50 bytes (normal, three vertices as `f32` triples, a 2-byte attribute). ASCII: `solid name`,
//! then `facet normal nx ny nz / outer loop / vertex x y z` (three times) `/ endloop /
//! endfacet`, ending in `endsolid name`; several solids may follow each other. Loops with more
//! than three vertices (a non-standard extension) are fanned when convex and ear clipped
//! otherwise (see `polygon.rs`).
//!
//! Telling the two apart: many binary exporters begin their header with `solid` too, so a
//! file is binary if its size is exactly `84 + 50 n`; otherwise it is ASCII if it begins with
//! `solid` and its start is text, and else a binary file whose size does not match its count.
//! A leading UTF-8 byte order mark is skipped before looking for `solid` (a binary header may
//! begin with any bytes, so its size is checked first, on the file as it is).
//! Facet normals are not used (they may be zero or even NaN in the wild) and not checked.

use std::path::Path;

use glam::Vec3;

use super::polygon::Triangulator;
use super::{is_finite, strip_bom, MeshLimits, Tokens};
use crate::error::{Error, Result};
use crate::scene::mesh::Mesh;

const HEADER: usize = 84;
const RECORD: usize = 50;

/// Parses STL bytes, ASCII or binary.
pub(crate) fn parse(path: &Path, bytes: &[u8], limits: &MeshLimits) -> Result<Mesh> {
    let text = strip_bom(bytes);
    if text.trim_ascii().is_empty() {
        return Err(Error::input(path, Some("byte 0".into()), "empty file"));
    }
    if binary_size_matches(bytes) {
        return parse_binary(path, bytes, limits);
    }
    let head = text.get(..text.len().min(1024)).unwrap_or_default();
    let starts_solid = text.trim_ascii_start().get(..5).is_some_and(|w| w.eq_ignore_ascii_case(b"solid"));
    let textual = head.iter().all(|&b| b >= 0x20 || b == b'\n' || b == b'\r' || b == b'\t');
    if starts_solid && textual {
        parse_ascii(path, text, limits)
    } else {
        parse_binary(path, bytes, limits)
    }
}

fn binary_size_matches(bytes: &[u8]) -> bool {
    binary_count(bytes).is_some_and(|n| (n as u64) * RECORD as u64 + HEADER as u64 == bytes.len() as u64)
}

fn binary_count(bytes: &[u8]) -> Option<u32> {
    let raw: [u8; 4] = bytes.get(80..84)?.try_into().ok()?;
    Some(u32::from_le_bytes(raw))
}

fn parse_binary(path: &Path, bytes: &[u8], limits: &MeshLimits) -> Result<Mesh> {
    let Some(n) = binary_count(bytes) else {
        return Err(Error::input(
            path,
            Some(format!("byte {}", bytes.len())),
            format!(
                "not ASCII STL (no `solid`) and too short for binary STL ({} bytes, the header alone is 84)",
                bytes.len()
            ),
        ));
    };
    let expected = n as u64 * RECORD as u64 + HEADER as u64;
    if expected != bytes.len() as u64 {
        return Err(Error::input(
            path,
            Some("byte 80".into()),
            format!(
                "binary STL header says {n} triangles, which take {expected} bytes, but the file has {} \
                 (truncated, or the triangle count is wrong)",
                bytes.len()
            ),
        ));
    }
    let n = n as usize;
    if n > limits.max_triangles {
        return Err(limits.too_many_triangles(path, Some("byte 80".into()), &format!("the header says {n} triangles")));
    }
    let mut mesh = Mesh { positions: Vec::with_capacity(3 * n), triangles: Vec::with_capacity(n) };
    for (t, record) in bytes.get(HEADER..).unwrap_or_default().chunks_exact(RECORD).enumerate() {
        let float = |k: usize| {
            let at = 12 + 4 * k;
            record.get(at..at + 4).and_then(|b| b.try_into().ok()).map_or(f32::NAN, f32::from_le_bytes)
        };
        for v in 0..3 {
            let p = Vec3::new(float(3 * v), float(3 * v + 1), float(3 * v + 2));
            if !is_finite(p) {
                return Err(Error::input(
                    path,
                    Some(format!("byte {}", HEADER + t * RECORD + 12 + 12 * v)),
                    format!("triangle {} vertex {}: coordinate is not finite: {} {} {}", t + 1, v + 1, p.x, p.y, p.z),
                ));
            }
            mesh.positions.push(p);
        }
        // 3n <= 3 * MAX_TRIANGLES_CEILING < u32::MAX.
        let base = 3 * t as u32;
        mesh.triangles.push([base, base + 1, base + 2]);
    }
    Ok(mesh)
}

fn parse_ascii(path: &Path, bytes: &[u8], limits: &MeshLimits) -> Result<Mesh> {
    let text = String::from_utf8_lossy(bytes);
    let mut tokens = Tokens::new(&text);
    let mut mesh = Mesh::default();
    let mut corners: Vec<u32> = Vec::new();
    let mut triangulator = Triangulator::default();
    let err = |line: usize, message: String| Error::input(path, Some(format!("line {line}")), message);
    // One solid per iteration.
    loop {
        match tokens.next_token() {
            None => break,
            Some((word, _)) if word.eq_ignore_ascii_case("solid") => tokens.skip_line(),
            Some((word, line)) => return Err(err(line, format!("expected `solid`, found `{word}`"))),
        }
        loop {
            let (word, line) = tokens
                .next_token()
                .ok_or_else(|| err(tokens.line(), "file ends inside a solid (no `endsolid`)".into()))?;
            if word.eq_ignore_ascii_case("endsolid") {
                tokens.skip_line();
                break;
            }
            if !word.eq_ignore_ascii_case("facet") {
                return Err(err(line, format!("expected `facet` or `endsolid`, found `{word}`")));
            }
            // Every facet is at least one more triangle.
            if mesh.triangles.len() >= limits.max_triangles {
                return Err(limits.too_many_triangles(path, Some(format!("line {line}")), "triangles"));
            }
            expect(&mut tokens, "normal", path)?;
            for _ in 0..3 {
                // Normals are unused and may legitimately be NaN; they must still be numbers.
                number(&mut tokens, path)?;
            }
            expect(&mut tokens, "outer", path)?;
            expect(&mut tokens, "loop", path)?;
            corners.clear();
            let loop_line = tokens.line();
            loop {
                let (word, line) =
                    tokens.next_token().ok_or_else(|| err(tokens.line(), "file ends inside a facet".into()))?;
                if word.eq_ignore_ascii_case("endloop") {
                    break;
                }
                if !word.eq_ignore_ascii_case("vertex") {
                    return Err(err(line, format!("expected `vertex` or `endloop`, found `{word}`")));
                }
                let mut c = [0.0f32; 3];
                for (k, c) in c.iter_mut().enumerate() {
                    *c = coordinate(&mut tokens, path, line, k)?;
                }
                let p = Vec3::from(c);
                if !is_finite(p) {
                    return Err(err(line, format!("vertex coordinate is not finite: {} {} {}", p.x, p.y, p.z)));
                }
                if corners.len() >= 2 && mesh.triangles.len() + corners.len() - 1 > limits.max_triangles {
                    return Err(limits.too_many_triangles(path, Some(format!("line {line}")), "triangles"));
                }
                if mesh.positions.len() >= limits.max_vertices() {
                    return Err(limits.too_many_vertices(path, Some(format!("line {line}")), "vertices"));
                }
                corners.push(mesh.positions.len() as u32);
                mesh.positions.push(p);
            }
            if corners.len() < 3 {
                return Err(err(loop_line, format!("facet has {} vertices, needs at least 3", corners.len())));
            }
            expect(&mut tokens, "endfacet", path)?;
            triangulator.polygon(&mesh.positions, &corners, &mut mesh.triangles).map_err(|m| err(loop_line, m))?;
        }
    }
    Ok(mesh)
}

fn expect(tokens: &mut Tokens<'_>, keyword: &str, path: &Path) -> Result<()> {
    match tokens.next_token() {
        Some((word, _)) if word.eq_ignore_ascii_case(keyword) => Ok(()),
        Some((word, line)) => {
            Err(Error::input(path, Some(format!("line {line}")), format!("expected `{keyword}`, found `{word}`")))
        }
        None => Err(Error::input(
            path,
            Some(format!("line {}", tokens.line())),
            format!("file ends early (expected `{keyword}`)"),
        )),
    }
}

/// Coordinate `k` (0-based) of the `vertex` on line `line`. The three coordinates belong on
/// that line: a missing one is blamed there, not on the line whose token was read instead.
fn coordinate(tokens: &mut Tokens<'_>, path: &Path, line: usize, k: usize) -> Result<f32> {
    let short =
        || Error::input(path, Some(format!("line {line}")), format!("vertex has {k} coordinates, needs 3 (x y z)"));
    match tokens.next_token() {
        Some((word, at)) if at == line => word
            .parse::<f32>()
            .map_err(|_| Error::input(path, Some(format!("line {line}")), format!("bad number `{word}`"))),
        _ => Err(short()),
    }
}

fn number(tokens: &mut Tokens<'_>, path: &Path) -> Result<f32> {
    match tokens.next_token() {
        Some((word, line)) => word
            .parse::<f32>()
            .map_err(|_| Error::input(path, Some(format!("line {line}")), format!("bad number `{word}`"))),
        None => Err(Error::input(path, Some(format!("line {}", tokens.line())), "file ends early (expected a number)")),
    }
}

/// Test-only ASCII STL writer (normals written as zero: they are ignored).
#[cfg(test)]
pub(crate) fn write_test_ascii(mesh: &Mesh) -> String {
    use std::fmt::Write;
    let mut s = String::from("solid test mesh\n");
    for [a, b, c] in mesh.triangle_positions() {
        s.push_str("  facet normal 0 0 0\n    outer loop\n");
        for p in [a, b, c] {
            writeln!(s, "      vertex {} {} {}", p.x, p.y, p.z).unwrap();
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s.push_str("endsolid test mesh\n");
    s
}

/// Test-only binary STL writer. The header deliberately starts with `solid` (as many
/// exporters' do), padded with spaces, to exercise the ASCII/binary detection.
#[cfg(test)]
pub(crate) fn write_test_binary(mesh: &Mesh) -> Vec<u8> {
    let mut out = format!("{:<80}", "solid binary STL whose header looks like ASCII").into_bytes();
    out.extend_from_slice(&(mesh.triangles.len() as u32).to_le_bytes());
    for tri in mesh.triangle_positions() {
        out.extend_from_slice(&[0u8; 12]);
        for p in tri {
            for c in p.to_array() {
                out.extend_from_slice(&c.to_le_bytes());
            }
        }
        out.extend_from_slice(&[0u8; 2]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::load_mesh_from_bytes;
    use super::super::test_util::*;
    use super::*;

    fn load(bytes: &[u8]) -> Result<Mesh> {
        load_mesh_from_bytes(Path::new("s.stl"), bytes)
    }

    fn assert_err(bytes: &[u8], needles: &[&str]) {
        let msg = load(bytes).expect_err("must fail").to_string();
        assert!(msg.contains("s.stl"), "{msg}");
        for needle in needles {
            assert!(msg.contains(needle), "`{msg}` lacks `{needle}`");
        }
    }

    #[test]
    fn both_encodings_load_and_weld() {
        let mesh = tetrahedron();
        let a = load(write_test_ascii(&mesh).as_bytes()).unwrap();
        let b = load(&write_test_binary(&mesh)).unwrap();
        // 4 triangles x 3 unshared corners weld back to the 4 corners of the tetrahedron.
        assert_eq!(a.positions.len(), 4);
        assert_eq!(canonical(&a), canonical(&mesh));
        assert_eq!(canonical(&b), canonical(&mesh));
    }

    #[test]
    fn ascii_quirks() {
        // Upper-case keywords, a NaN normal, two solids, a quad loop.
        let text =
            "SOLID a\nFACET NORMAL nan 0 0\nOUTER LOOP\nVERTEX 0 0 0\nVERTEX 1 0 0\nVERTEX 0 1 0\nENDLOOP\nENDFACET\n\
                    ENDSOLID a\nsolid b\nfacet normal 0 0 1\nouter loop\nvertex 0 0 1\nvertex 1 0 1\nvertex 1 1 1\n\
                    vertex 0 1 1\nendloop\nendfacet\nendsolid\n";
        let m = load(text.as_bytes()).unwrap();
        // 1 triangle from solid a, 2 from the quad of solid b.
        assert_eq!(m.triangles.len(), 3);
    }

    #[test]
    fn a_non_convex_loop_is_ear_clipped() {
        let (corners, normal, area) = star(50);
        let vertices: String = corners.iter().map(|p| format!("vertex {} {} {}\n", p.x, p.y, p.z)).collect();
        let text = format!("solid s\nfacet normal 0 0 0\nouter loop\n{vertices}endloop\nendfacet\nendsolid s\n");
        let m = load(text.as_bytes()).unwrap();
        assert_eq!(m.triangles.len(), 98);
        let (sum, flipped) = area_and_flipped(&m, normal);
        // As for OBJ: the star's area to 1e-5 (its f32 corners move it by about 1e-7).
        assert!((sum - area).abs() < 1e-5 * area, "{sum} m² of triangles for a star of {area} m²");
        assert_eq!(flipped, 0);
    }

    #[test]
    fn errors() {
        assert_err(b"", &["empty file"]);
        assert_err(b"   \n", &["empty file"]);
        assert_err(b"garbage", &["too short for binary STL"]);
        let ascii = write_test_ascii(&tetrahedron());
        let nan = ascii.replacen("vertex 0 0 0", "vertex 0 NaN 0", 1);
        assert_err(nan.as_bytes(), &["line 4", "not finite"]);
        assert_err(ascii.replacen("vertex 0 0 0", "vertex 0 zero 0", 1).as_bytes(), &["line 4", "bad number `zero`"]);
        assert_err(ascii.replacen("endloop", "vertex 1 1 1", 1).as_bytes(), &["expected `vertex` or `endloop`"]);
        // A vertex with two coordinates is blamed on its own line (4), not on line 5, whose
        // `vertex` keyword would otherwise be read as the missing number.
        let short = ascii.replacen("vertex 0 0 0", "vertex 0 0", 1);
        assert_err(short.as_bytes(), &["(line 4)", "vertex has 2 coordinates, needs 3"]);
        let two = "solid\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid\n";
        assert_err(two.as_bytes(), &["line 3", "facet has 2 vertices"]);

        let binary = write_test_binary(&tetrahedron());
        // NaN in triangle 2's first vertex (record offset 12).
        let mut nan = binary.clone();
        nan[HEADER + RECORD + 12..HEADER + RECORD + 16].copy_from_slice(&f32::NAN.to_le_bytes());
        assert_err(&nan, &[&format!("byte {}", HEADER + RECORD + 12), "triangle 2 vertex 1", "not finite"]);
        // Count says 5, data holds 4: mismatch. The header's `solid` does not make it ASCII.
        let mut count = binary.clone();
        count[80..84].copy_from_slice(&5u32.to_le_bytes());
        assert_err(&count, &["says 5 triangles", "334 bytes", "has 284"]);
        // Count 0 with no records is well-formed but has nothing to draw.
        let mut empty = binary[..84].to_vec();
        empty[80..84].copy_from_slice(&0u32.to_le_bytes());
        assert_err(&empty, &["no triangles"]);
    }

    #[test]
    fn triangle_budget() {
        let limits = MeshLimits::with_max_triangles(3);
        let path = Path::new("s.stl");
        let mesh = tetrahedron();
        // Four triangles against a budget of three, in both encodings.
        let binary = super::super::load_mesh_from_bytes_with_limits(path, &write_test_binary(&mesh), &limits);
        let msg = binary.unwrap_err().to_string();
        assert!(msg.contains("byte 80") && msg.contains("triangle budget of 3"), "{msg}");
        let ascii = super::super::load_mesh_from_bytes_with_limits(path, write_test_ascii(&mesh).as_bytes(), &limits);
        let msg = ascii.unwrap_err().to_string();
        assert!(msg.contains("triangle budget of 3") && msg.contains("max_triangles"), "{msg}");
        // Three fit.
        let three = Mesh { positions: mesh.positions.clone(), triangles: mesh.triangles[..3].to_vec() };
        super::super::load_mesh_from_bytes_with_limits(path, write_test_ascii(&three).as_bytes(), &limits).unwrap();
    }

    #[test]
    fn truncation_is_an_error() {
        let mesh = tetrahedron();
        let binary = write_test_binary(&mesh);
        // Any cut breaks size == 84 + 50 n. (Cuts inside the textual 80-byte header are taken
        // for ASCII and fail there.)
        for cut in (0..binary.len()).step_by(7).chain([binary.len() - 1]) {
            let msg = load(&binary[..cut]).expect_err("truncated binary").to_string();
            assert!(msg.contains("s.stl"), "{msg}");
        }
        let ascii = write_test_ascii(&mesh);
        // Cutting inside or after the final `endsolid` keyword only loses the optional name.
        let end = ascii.rfind("endsolid").unwrap() + "endsolid".len();
        for cut in (0..ascii.len()).step_by(7).chain([end - 1]) {
            match load(&ascii.as_bytes()[..cut]) {
                Err(e) => assert!(e.to_string().contains("s.stl"), "{e}"),
                Ok(_) => assert!(cut >= end, "cut at {cut} loaded"),
            }
        }
    }
}
