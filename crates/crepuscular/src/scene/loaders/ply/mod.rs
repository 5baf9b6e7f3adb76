//! Stanford PLY: `ascii`, `binary_little_endian` and `binary_big_endian`, version 1.0.
//!
//! The header declares elements (a name, a row count) and their properties, each a scalar
//! (`char uchar short ushort int uint float double`, or the sized aliases `int8 uint8 int16
//! uint16 int32 uint32 float32 float64`) or a list (`property list <count type> <item type>
//! name`). We read `x`, `y`, `z` of `element vertex` (any scalar type, anywhere among other
//! properties) and the `vertex_indices` (or `vertex_index`) list of `element face`; polygons
//! are fanned when convex and ear clipped otherwise (see `polygon.rs`; faces declared before
//! the vertices are triangulated once the vertices are read). Every other property and element is skipped, which in binary files
//! needs their sizes, so every property type must be known. ASCII data is one row per line.
//!
//! The data is parsed as a stream, row by row, so a `.ply.gz` is inflated as it is read and
//! never held whole. Before any row is read the header's counts are checked: the vertex and
//! face counts against the [`MeshLimits`], an element with rows but no properties (rows of
//! zero bytes) is refused, and in binary files the bytes the rows need at the least must be
//! there (uncompressed) or fit the inflation cap (`.ply.gz`). The inflated size of a `.ply.gz`
//! is capped at the most its header can describe (binary: every row at its largest) and at
//! [`MeshLimits::max_data_bytes`]; the header itself at [`MAX_HEADER_BYTES`](header::MAX_HEADER_BYTES).
//!
//! Errors name a header line, or the element and row, with the line (ASCII) or byte offset
//! (binary; in the decompressed data for `.ply.gz`) where the data went wrong. A leading UTF-8
//! byte order mark is skipped (byte offsets still count it: they are the file's).
//!
//! - [`header`]: the header, its elements and properties, read up to `end_header`.
//! - [`input`]: the data as a byte stream, with its offset for locations and a cap on what may be
//!   read (the inflation cap of a `.ply.gz`).
//! - [`body`]: the rows after the header, read value by value from ASCII or binary data.
//!
//! This module checks the header's counts and reads the rows into a [`Mesh`].

mod body;
mod header;
mod input;

use std::io::BufRead;
use std::path::Path;

use glam::Vec3;

use super::polygon::Triangulator;
use super::{is_finite, MeshLimits, RAISE_HINT};
use crate::error::{Error, Result};
use crate::scene::mesh::Mesh;
use body::{AsciiReader, BinaryReader, Reader};
use header::parse_header;
use input::Input;

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

/// Every scalar type: its names (the classic one first, then the sized alias) and byte size.
const SCALARS: [(Scalar, &str, &str, usize); 8] = [
    (Scalar::I8, "char", "int8", 1),
    (Scalar::U8, "uchar", "uint8", 1),
    (Scalar::I16, "short", "int16", 2),
    (Scalar::U16, "ushort", "uint16", 2),
    (Scalar::I32, "int", "int32", 4),
    (Scalar::U32, "uint", "uint32", 4),
    (Scalar::F32, "float", "float32", 4),
    (Scalar::F64, "double", "float64", 8),
];

impl Scalar {
    fn from_name(name: &str) -> Option<Scalar> {
        SCALARS.iter().find(|s| s.1 == name || s.2 == name).map(|s| s.0)
    }

    fn name(self) -> &'static str {
        SCALARS[self as usize].1
    }

    fn size(self) -> usize {
        SCALARS[self as usize].3
    }

    /// The longest list a count of this type can announce.
    fn max_list_len(self) -> u64 {
        match self.int_range() {
            Some((_, hi)) => hi as u64,
            None => 0,
        }
    }

    /// Range of the integer types (for checking ASCII values).
    fn int_range(self) -> Option<(i64, i64)> {
        Some(match self {
            Scalar::I8 => (i8::MIN.into(), i8::MAX.into()),
            Scalar::U8 => (0, u8::MAX.into()),
            Scalar::I16 => (i16::MIN.into(), i16::MAX.into()),
            Scalar::U16 => (0, u16::MAX.into()),
            Scalar::I32 => (i32::MIN.into(), i32::MAX.into()),
            Scalar::U32 => (0, u32::MAX.into()),
            Scalar::F32 | Scalar::F64 => return None,
        })
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug)]
struct Property {
    name: String,
    kind: Kind,
}

#[derive(Debug)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
    /// The header line that declares it.
    line: usize,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    LittleEndian,
    BigEndian,
}

struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    /// Byte offset of the data (just past the `end_header` line).
    data_start: usize,
    /// Number of header lines (ASCII data starts on the next line).
    lines: usize,
}

/// What one element's rows contribute to the mesh.
enum Role {
    /// Vertices: the property indices of x, y, z.
    Vertex([usize; 3]),
    /// Faces: the property index of the vertex index list.
    Face(usize),
    Skip,
}

/// Parses an uncompressed PLY file.
pub(crate) fn parse(path: &Path, bytes: &[u8], limits: &MeshLimits) -> Result<Mesh> {
    parse_stream(path, Input::new(bytes, false, Some(bytes.len() as u64)), limits)
}

/// Parses a gzipped PLY file, inflating it as it is parsed. `MultiGzDecoder` reads every
/// member of a multi-member file (RFC 1952 allows concatenated members).
pub(crate) fn parse_gz(path: &Path, bytes: &[u8], limits: &MeshLimits) -> Result<Mesh> {
    let inflate = std::io::BufReader::with_capacity(1 << 16, flate2::read::MultiGzDecoder::new(bytes));
    parse_stream(path, Input::new(inflate, true, None), limits)
}

fn parse_stream<R: BufRead>(path: &Path, mut input: Input<R>, limits: &MeshLimits) -> Result<Mesh> {
    let header = parse_header(path, &mut input)?;
    check_counts(path, &header, &mut input, limits)?;
    let vertex_count = header.elements.iter().find(|e| e.name == "vertex").map_or(0, |e| e.count);
    let mut mesh = Mesh::default();
    let mut reader: Box<dyn Reader + '_> = match header.encoding {
        Encoding::Ascii => Box::new(AsciiReader { input: &mut input, line: header.lines + 1, token: Vec::new() }),
        encoding => Box::new(BinaryReader { input: &mut input, big_endian: encoding == Encoding::BigEndian }),
    };
    let mut corners: Vec<u32> = Vec::new();
    let mut triangulator = Triangulator::default();
    // Polygons need their corners' positions: faces declared before the vertices wait for them
    // (their corners, and row, count and list mark for an error), in file order.
    let element_at = |name: &str| header.elements.iter().position(|e| e.name == name);
    let defer = matches!((element_at("face"), element_at("vertex")), (Some(f), Some(v)) if f < v);
    let mut waiting: Vec<(usize, usize, usize, u64)> = Vec::new();
    let mut waiting_corners: Vec<u32> = Vec::new();
    let mut face_rows = 0;
    let mut list_mark = 0;
    for element in &header.elements {
        let role = role_of(element);
        // The counts are within the limits, but a short file may still claim millions of rows:
        // reserve what the data can hold at the most, and no more than 2^20 up front.
        let reserve = element.count.min(1 << 20).min(input_room(&header, reader.remaining()));
        match role {
            Role::Vertex(_) => mesh.positions.reserve(reserve),
            Role::Face(_) => mesh.triangles.reserve(reserve),
            Role::Skip => {}
        }
        for row in 0..element.count {
            let at = |message: String, location: String| {
                Error::input(
                    path,
                    Some(location),
                    format!("element `{}` row {} of {}: {message}", element.name, row + 1, element.count),
                )
            };
            reader.begin_row().map_err(|(m, l)| at(m, l))?;
            let mut xyz = [0.0f32; 3];
            corners.clear();
            for (index, property) in element.properties.iter().enumerate() {
                match (property.kind, &role) {
                    (Kind::Scalar(t), Role::Vertex(axes)) => {
                        let value = reader.scalar(t).map_err(|(m, l)| at(m, l))?;
                        if let Some(axis) = axes.iter().position(|&a| a == index) {
                            xyz[axis] = value.as_f32();
                        }
                    }
                    (Kind::Scalar(t), _) => {
                        reader.skip(t, 1).map_err(|(m, l)| at(m, l))?;
                    }
                    (Kind::List { count, item }, Role::Face(list)) if *list == index => {
                        // Locations are marks, described only for an error: reading a value
                        // must not allocate.
                        let mark = reader.mark();
                        list_mark = mark;
                        let n = reader.scalar(count).map_err(|(m, l)| at(m, l))?;
                        let n =
                            n.as_count().ok_or_else(|| at(format!("bad list length {n}"), reader.location_at(mark)))?;
                        if n < 3 {
                            return Err(at(
                                format!("face has {n} vertices, needs at least 3"),
                                reader.location_at(mark),
                            ));
                        }
                        // Checked before the corners are read: a list may claim 4 billion.
                        if mesh.triangles.len().saturating_add(n - 2) > limits.max_triangles {
                            return Err(limits.too_many_triangles(
                                path,
                                Some(reader.location_at(mark)),
                                &format!("element `face` row {} of {}", row + 1, element.count),
                            ));
                        }
                        for _ in 0..n {
                            let mark = reader.mark();
                            let v = reader.scalar(item).map_err(|(m, l)| at(m, l))?;
                            let i = v.as_count().filter(|&i| i < vertex_count).ok_or_else(|| {
                                at(
                                    format!("vertex index {v} out of range: {vertex_count} vertices"),
                                    reader.location_at(mark),
                                )
                            })?;
                            // vertex_count <= max_vertices < u32::MAX (check_counts).
                            corners.push(i as u32);
                        }
                    }
                    (Kind::List { count, item }, _) => {
                        let mark = reader.mark();
                        let n = reader.scalar(count).map_err(|(m, l)| at(m, l))?;
                        let n =
                            n.as_count().ok_or_else(|| at(format!("bad list length {n}"), reader.location_at(mark)))?;
                        reader.skip(item, n).map_err(|(m, l)| at(m, l))?;
                    }
                }
            }
            reader.end_row().map_err(|(m, l)| at(m, l))?;
            match role {
                Role::Vertex(_) => {
                    let p = Vec3::from(xyz);
                    if !is_finite(p) {
                        return Err(at(
                            format!("vertex coordinate is not finite: {} {} {}", p.x, p.y, p.z),
                            reader.location(),
                        ));
                    }
                    mesh.positions.push(p);
                }
                Role::Face(_) if defer => {
                    waiting.push((waiting_corners.len(), corners.len(), row, list_mark));
                    waiting_corners.extend_from_slice(&corners);
                    face_rows = element.count;
                }
                Role::Face(_) => triangulator
                    .polygon(&mesh.positions, &corners, &mut mesh.triangles)
                    .map_err(|m| at(m, reader.location_at(list_mark)))?,
                Role::Skip => {}
            }
        }
    }
    for (start, len, row, mark) in waiting {
        let polygon = waiting_corners.get(start..start + len).unwrap_or_default();
        triangulator.polygon(&mesh.positions, polygon, &mut mesh.triangles).map_err(|m| {
            Error::input(
                path,
                Some(reader.location_at(mark)),
                format!("element `face` row {} of {face_rows}: {m}", row + 1),
            )
        })?;
    }
    Ok(mesh)
}

/// Rows worth reserving for: the bytes left (when known) over the smallest row, 4 bytes.
fn input_room(header: &Header, remaining: Option<u64>) -> usize {
    match (header.encoding, remaining) {
        (Encoding::Ascii, Some(r)) => usize::try_from(r / 2).unwrap_or(usize::MAX),
        (_, Some(r)) => usize::try_from(r / 4).unwrap_or(usize::MAX),
        (_, None) => usize::MAX,
    }
}

/// Checks the header's counts against the limits and the data size, and sets the inflation
/// cap of a gzipped file; all before any row is read.
fn check_counts<R: BufRead>(path: &Path, header: &Header, input: &mut Input<R>, limits: &MeshLimits) -> Result<()> {
    let at = |e: &Element| Some(format!("line {}", e.line));
    let (mut min_bytes, mut max_bytes) = (0u64, 0u64);
    for e in &header.elements {
        if e.count > 0 && e.properties.is_empty() {
            return Err(Error::input(
                path,
                at(e),
                format!("bad header: element `{}` has {} rows but no properties (rows of zero bytes)", e.name, e.count),
            ));
        }
        let what = format!("element `{}` declares {} rows", e.name, e.count);
        match e.name.as_str() {
            "vertex" if e.count > limits.max_vertices() => return Err(limits.too_many_vertices(path, at(e), &what)),
            // Every face is at least one triangle.
            "face" if e.count > limits.max_triangles => return Err(limits.too_many_triangles(path, at(e), &what)),
            _ => {}
        }
        let (lo, hi) = e.properties.iter().fold((0u64, 0u64), |(lo, hi), p| match p.kind {
            Kind::Scalar(t) => (lo + t.size() as u64, hi + t.size() as u64),
            Kind::List { count, item } => (
                lo + count.size() as u64,
                hi.saturating_add(count.size() as u64 + count.max_list_len().saturating_mul(item.size() as u64)),
            ),
        });
        let rows = e.count as u64;
        min_bytes = min_bytes.saturating_add(rows.saturating_mul(lo));
        max_bytes = max_bytes.saturating_add(rows.saturating_mul(hi));
    }
    let start = header.data_start as u64;
    if header.encoding != Encoding::Ascii {
        if let Some(total) = input.total {
            let have = total.saturating_sub(start);
            if min_bytes > have {
                return Err(Error::input(
                    path,
                    Some(format!("byte {start}")),
                    format!(
                        "the header's element counts need at least {min_bytes} bytes of data, the file has {have} \
                         (truncated, or a count is wrong)"
                    ),
                ));
            }
        }
    }
    if input.gzipped {
        let budget = limits.max_data_bytes();
        let (cap, why) = if header.encoding != Encoding::Ascii && max_bytes < budget {
            (max_bytes, "the most the header's element counts describe".to_string())
        } else {
            (
                budget,
                format!("128 bytes per triangle of the budget of {} plus 1 MiB; {RAISE_HINT}", limits.max_triangles),
            )
        };
        if header.encoding != Encoding::Ascii && min_bytes > cap {
            return Err(Error::input(
                path,
                Some(format!("byte {start} of the decompressed data")),
                format!(
                    "the header's element counts need at least {min_bytes} bytes of data, more than the cap on the \
                     decompressed data of {cap} bytes ({why})"
                ),
            ));
        }
        input.limit = Some((start.saturating_add(cap), why));
    }
    Ok(())
}

fn role_of(element: &Element) -> Role {
    let find = |name: &str| element.properties.iter().position(|p| p.name == name);
    match element.name.as_str() {
        // parse_header checked that these exist and have the right kinds.
        "vertex" => match (find("x"), find("y"), find("z")) {
            (Some(x), Some(y), Some(z)) => Role::Vertex([x, y, z]),
            _ => Role::Skip,
        },
        "face" => find("vertex_indices").or_else(|| find("vertex_index")).map_or(Role::Skip, Role::Face),
        _ => Role::Skip,
    }
}

/// Test-only PLY writer, with unread properties and an extra element around the ones we read
/// (so skipping is exercised), and different type names per encoding (aliases).
#[cfg(test)]
pub(crate) fn write_test_ply(mesh: &Mesh, encoding: &str) -> Vec<u8> {
    let big = encoding == "binary_big_endian";
    let ascii = encoding == "ascii";
    // x as double (exact for f32 values), y, z as float; names vary so aliases are covered.
    let (double, float, uchar, uint) =
        if big { ("float64", "float32", "uint8", "uint32") } else { ("double", "float", "uchar", "uint") };
    let index_name = if big { "vertex_index" } else { "vertex_indices" };
    let mut out = format!(
        "ply\r\nformat {encoding} 1.0\ncomment written by a test\nelement vertex {}\nproperty {uchar} red\nproperty {double} x\n\
         property {float} y\nproperty list {uchar} int16 junk\nproperty {float} z\nproperty {float} confidence\n\
         element material 2\nproperty list {uint} {double} coefficients\nproperty short id\n\
         element face {}\nproperty {uchar} flags\nproperty list {uchar} {uint} {index_name}\nproperty list uint8 float texcoord\n\
         end_header\n",
        mesh.positions.len(),
        mesh.triangles.len()
    )
    .into_bytes();
    macro_rules! put {
        ($v:expr) => {
            if big {
                out.extend_from_slice(&$v.to_be_bytes())
            } else {
                out.extend_from_slice(&$v.to_le_bytes())
            }
        };
    }
    for p in &mesh.positions {
        if ascii {
            out.extend(format!("7 {} {} 2 -5 300 {} 0.5\n", f64::from(p.x), p.y, p.z).bytes());
        } else {
            put!(7u8);
            put!(f64::from(p.x));
            put!(p.y);
            put!(2u8);
            put!(-5i16);
            put!(300i16);
            put!(p.z);
            put!(0.5f32);
        }
    }
    for id in 0..2i16 {
        if ascii {
            out.extend(format!("3 0.25 0.5 1e300 {id}\n").bytes());
        } else {
            put!(3u32);
            put!(0.25f64);
            put!(0.5f64);
            put!(1e300f64);
            put!(id);
        }
    }
    for t in &mesh.triangles {
        if ascii {
            out.extend(format!("1 3 {} {} {} 2 0.5 0.5\n", t[0], t[1], t[2]).bytes());
        } else {
            put!(1u8);
            put!(3u8);
            for i in t {
                put!(*i);
            }
            put!(2u8);
            put!(0.5f32);
            put!(0.5f32);
        }
    }
    out
}

#[cfg(test)]
mod tests;
