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
//! [`MeshLimits::max_data_bytes`]; the header itself at [`MAX_HEADER_BYTES`].
//!
//! Errors name a header line, or the element and row, with the line (ASCII) or byte offset
//! (binary; in the decompressed data for `.ply.gz`) where the data went wrong. A leading UTF-8
//! byte order mark is skipped (byte offsets still count it: they are the file's).

use std::borrow::Cow;
use std::io::BufRead;
use std::path::Path;

use glam::Vec3;

use super::polygon::Triangulator;
use super::{is_finite, MeshLimits, BOM, RAISE_HINT};
use crate::error::{Error, Result};
use crate::scene::mesh::Mesh;

/// The longest header we read (real ones are well under a kilobyte).
const MAX_HEADER_BYTES: usize = 1 << 20;

/// The longest ASCII value (a number), in bytes.
const MAX_TOKEN_BYTES: usize = 256;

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

fn parse_header<R: BufRead>(path: &Path, input: &mut Input<R>) -> Result<Header> {
    let fail = |line: usize, (message, _): Fail| Error::input(path, Some(format!("line {line}")), message);
    // The magic first, from the first three bytes: a file of zeros (or a gzip bomb of them)
    // fails here, before a line is looked for.
    let mut magic = [0u8; 3];
    let mut got = input.read_up_to(&mut magic).map_err(|e| fail(1, e))?;
    if magic.get(..got) == Some(BOM) {
        got = input.read_up_to(&mut magic).map_err(|e| fail(1, e))?;
    }
    if magic.get(..got) != Some(b"ply".as_slice()) {
        return Err(Error::input(path, Some("line 1".into()), "not a PLY file (it does not start with `ply`)"));
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut line_no = 0usize;
    let mut raw = Vec::new();
    loop {
        line_no += 1;
        raw.clear();
        let room = MAX_HEADER_BYTES.saturating_sub(usize::try_from(input.pos).unwrap_or(usize::MAX));
        match input.read_line(&mut raw, room).map_err(|e| fail(line_no, e))? {
            LineEnd::Newline => {}
            LineEnd::Eof => {
                return Err(Error::input(path, Some(format!("line {line_no}")), "header ends without `end_header`"))
            }
            LineEnd::TooLong => {
                return Err(Error::input(
                    path,
                    Some(format!("line {line_no}")),
                    format!("header is longer than {MAX_HEADER_BYTES} bytes (no `end_header`?)"),
                ))
            }
        }
        let err =
            |message: String| Error::input(path, Some(format!("line {line_no}")), format!("bad header: {message}"));
        let line = std::str::from_utf8(&raw).map_err(|_| err("not text".into()))?.trim();
        let words: Vec<&str> = line.split_ascii_whitespace().collect();
        if line_no == 1 {
            // The rest of the first line, after `ply`.
            if !line.is_empty() {
                return Err(Error::input(path, Some("line 1".into()), "not a PLY file (it does not start with `ply`)"));
            }
            continue;
        }
        match words.as_slice() {
            [] | ["comment", ..] | ["obj_info", ..] => {}
            ["format", format, version] => {
                if encoding.is_some() {
                    return Err(err("second `format` line".into()));
                }
                encoding = Some(match *format {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::LittleEndian,
                    "binary_big_endian" => Encoding::BigEndian,
                    other => return Err(err(format!("unknown format `{other}`"))),
                });
                if !version.starts_with('1') {
                    return Err(err(format!("unsupported PLY version `{version}` (only 1.0)")));
                }
            }
            ["element", name, count] => {
                let count: usize = count.parse().map_err(|_| err(format!("bad element count `{count}`")))?;
                if elements.iter().any(|e| e.name == *name) {
                    return Err(err(format!("element `{name}` declared twice")));
                }
                elements.push(Element { name: name.to_string(), count, properties: Vec::new(), line: line_no });
            }
            ["property", rest @ ..] => {
                let element = elements.last_mut().ok_or_else(|| err("property before any element".into()))?;
                let scalar = |name: &str| Scalar::from_name(name).ok_or_else(|| err(format!("unknown type `{name}`")));
                let (kind, name) = match rest {
                    ["list", count, item, name] => (Kind::List { count: scalar(count)?, item: scalar(item)? }, name),
                    [t, name] if *t != "list" => (Kind::Scalar(scalar(t)?), name),
                    _ => return Err(err(format!("malformed property line `{line}`"))),
                };
                if let Kind::List { count: Scalar::F32 | Scalar::F64, .. } = kind {
                    return Err(err(format!("list `{name}` has a floating-point length type")));
                }
                element.properties.push(Property { name: name.to_string(), kind });
            }
            ["end_header"] => break,
            _ => return Err(err(format!("unrecognised line `{line}`"))),
        }
    }
    let encoding = encoding.ok_or_else(|| Error::input(path, Some("header".into()), "bad header: no `format` line"))?;
    // The elements we read must have the properties we read, with usable kinds.
    for element in &elements {
        let err = |message: String| Error::input(path, Some("header".into()), format!("bad header: {message}"));
        match element.name.as_str() {
            "vertex" => {
                for axis in ["x", "y", "z"] {
                    match element.properties.iter().find(|p| p.name == axis) {
                        Some(Property { kind: Kind::Scalar(_), .. }) => {}
                        Some(_) => return Err(err(format!("vertex property `{axis}` is a list"))),
                        None => return Err(err(format!("element vertex has no property `{axis}`"))),
                    }
                }
            }
            "face" => {
                match element.properties.iter().find(|p| p.name == "vertex_indices" || p.name == "vertex_index") {
                    Some(Property { kind: Kind::List { .. }, .. }) => {}
                    Some(_) => return Err(err("face property `vertex_indices` is not a list".into())),
                    None => return Err(err("element face has no `vertex_indices` (or `vertex_index`) list".into())),
                }
            }
            _ => {}
        }
    }
    let data_start = usize::try_from(input.pos).unwrap_or(usize::MAX);
    Ok(Header { encoding, elements, data_start, lines: line_no })
}

/// A value read from the data: every PLY scalar fits an `f64` exactly.
#[derive(Clone, Copy, Debug)]
struct Value(f64);

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // f64's Display prints integral values without a fractional part (`4`, `-1`).
        write!(f, "{}", self.0)
    }
}

impl Value {
    fn as_f32(self) -> f32 {
        self.0 as f32
    }

    /// A non-negative integer (list length or vertex index) below 2^32, if it is one.
    fn as_count(self) -> Option<usize> {
        let v = self.0;
        (v >= 0.0 && v.fract() == 0.0 && v <= f64::from(u32::MAX)).then_some(v as usize)
    }
}

/// An error from a reader: message and location.
type Fail = (String, String);

/// "byte N", in the decompressed data for `.ply.gz`.
fn location_at(pos: u64, gzipped: bool) -> String {
    if gzipped {
        format!("byte {pos} of the decompressed data")
    } else {
        format!("byte {pos}")
    }
}

/// How [`Input::read_line`] stopped.
enum LineEnd {
    Newline,
    Eof,
    TooLong,
}

/// The data as a byte stream, with its offset (for locations), the decompression's errors and
/// a cap on how much may be read.
struct Input<R> {
    reader: R,
    /// Bytes consumed so far.
    pos: u64,
    gzipped: bool,
    /// The total size, when known (uncompressed data in memory).
    total: Option<u64>,
    /// The most bytes that may be consumed, and why (for the error).
    limit: Option<(u64, String)>,
}

impl<R: BufRead> Input<R> {
    fn new(reader: R, gzipped: bool, total: Option<u64>) -> Self {
        Input { reader, pos: 0, gzipped, total, limit: None }
    }

    /// The buffered bytes (refilled if empty; empty at the end of the data), cut at the limit.
    fn fill(&mut self) -> std::result::Result<&[u8], Fail> {
        let (pos, gzipped) = (self.pos, self.gzipped);
        let buf = match self.reader.fill_buf() {
            Ok(buf) => buf,
            Err(e) if gzipped => return Err((format!("cannot decompress gzip data: {e}"), location_at(pos, gzipped))),
            Err(e) => return Err((format!("cannot read the data: {e}"), location_at(pos, gzipped))),
        };
        match &self.limit {
            Some((limit, why)) if !buf.is_empty() && pos >= *limit => Err((
                format!("the decompressed data is larger than the cap of {limit} bytes ({why})"),
                location_at(pos, gzipped),
            )),
            Some((limit, _)) => {
                let room = usize::try_from(limit.saturating_sub(pos)).unwrap_or(usize::MAX);
                Ok(buf.get(..buf.len().min(room)).unwrap_or_default())
            }
            None => Ok(buf),
        }
    }

    fn consume(&mut self, n: usize) {
        self.reader.consume(n);
        self.pos += n as u64;
    }

    /// The next byte, not consumed; `None` at the end.
    fn peek(&mut self) -> std::result::Result<Option<u8>, Fail> {
        Ok(self.fill()?.first().copied())
    }

    /// Fills `out` as far as the data goes; returns how many bytes were read.
    fn read_up_to(&mut self, out: &mut [u8]) -> std::result::Result<usize, Fail> {
        let mut done = 0;
        while done < out.len() {
            let buf = self.fill()?;
            if buf.is_empty() {
                break;
            }
            let n = buf.len().min(out.len() - done);
            out[done..done + n].copy_from_slice(&buf[..n]);
            self.consume(n);
            done += n;
        }
        Ok(done)
    }

    /// Skips `n` bytes; returns how many there were.
    fn skip(&mut self, mut n: u64) -> std::result::Result<u64, Fail> {
        let wanted = n;
        while n > 0 {
            let available = self.fill()?.len();
            if available == 0 {
                break;
            }
            let k = usize::try_from(n).unwrap_or(usize::MAX).min(available);
            self.consume(k);
            n -= k as u64;
        }
        Ok(wanted - n)
    }

    /// Appends the bytes up to the next `\n` (consumed, not appended) to `out`, reading at most
    /// `max` bytes.
    fn read_line(&mut self, out: &mut Vec<u8>, max: usize) -> std::result::Result<LineEnd, Fail> {
        loop {
            let buf = self.fill()?;
            if buf.is_empty() {
                return Ok(LineEnd::Eof);
            }
            let (n, newline) = match buf.iter().position(|&b| b == b'\n') {
                Some(i) => (i, true),
                None => (buf.len(), false),
            };
            if out.len() + n + usize::from(newline) > max {
                return Ok(LineEnd::TooLong);
            }
            out.extend_from_slice(&buf[..n]);
            self.consume(n + usize::from(newline));
            if newline {
                return Ok(LineEnd::Newline);
            }
        }
    }
}

/// Row-by-row access to the data, ASCII or binary.
trait Reader {
    /// Starts a row (ASCII: finds its line).
    fn begin_row(&mut self) -> std::result::Result<(), Fail>;
    /// Reads one scalar of type `t`.
    fn scalar(&mut self, t: Scalar) -> std::result::Result<Value, Fail>;
    /// Skips `n` scalars of type `t`.
    fn skip(&mut self, t: Scalar, n: usize) -> std::result::Result<(), Fail>;
    /// Ends a row (ASCII: checks nothing is left on the line).
    fn end_row(&mut self) -> std::result::Result<(), Fail>;
    /// Where the next read happens, for error messages.
    fn location(&self) -> String {
        self.location_at(self.mark())
    }
    /// Where the next read happens, as a number (a line or a byte offset): cheap to take.
    fn mark(&self) -> u64;
    /// A mark, described for an error message.
    fn location_at(&self, mark: u64) -> String;
    /// The bytes left, when known.
    fn remaining(&self) -> Option<u64>;
}

/// ASCII data: one row per line, values separated by blanks.
struct AsciiReader<'a, R> {
    input: &'a mut Input<R>,
    /// The line of the next byte (1-based, counting the header).
    line: usize,
    /// The last value read by `token` (reused, so reading a value allocates nothing).
    token: Vec<u8>,
}

impl<R: BufRead> AsciiReader<'_, R> {
    /// Skips blanks other than `\n`; returns the next byte (not consumed), `None` at the end.
    fn skip_blanks(&mut self) -> std::result::Result<Option<u8>, Fail> {
        loop {
            let buf = self.input.fill()?;
            let n = buf.iter().position(|&b| !b.is_ascii_whitespace() || b == b'\n');
            match n {
                Some(n) => {
                    let next = buf.get(n).copied();
                    self.input.consume(n);
                    return Ok(next);
                }
                None if buf.is_empty() => return Ok(None),
                None => {
                    let n = buf.len();
                    self.input.consume(n);
                }
            }
        }
    }

    /// Reads the next value of the current line into `self.token`; `false` at the end of the
    /// line (the newline is not consumed).
    fn token(&mut self) -> std::result::Result<bool, Fail> {
        match self.skip_blanks()? {
            None | Some(b'\n') => return Ok(false),
            Some(_) => {}
        }
        self.token.clear();
        loop {
            let buf = self.input.fill()?;
            let n = buf.iter().position(|b| b.is_ascii_whitespace()).unwrap_or(buf.len());
            if self.token.len() + n > MAX_TOKEN_BYTES {
                return Err((format!("value longer than {MAX_TOKEN_BYTES} bytes"), self.location()));
            }
            self.token.extend_from_slice(&buf[..n]);
            let ended = n < buf.len() || buf.is_empty();
            self.input.consume(n);
            if ended {
                return Ok(true);
            }
        }
    }

    /// The last token, as text for parsing and messages.
    fn word(&self) -> Cow<'_, str> {
        String::from_utf8_lossy(&self.token)
    }
}

impl<R: BufRead> Reader for AsciiReader<'_, R> {
    fn begin_row(&mut self) -> std::result::Result<(), Fail> {
        // Blank lines between rows are tolerated.
        loop {
            match self.skip_blanks()? {
                None => return Err(("data ends early (missing row)".into(), self.location())),
                Some(b'\n') => {
                    self.input.consume(1);
                    self.line += 1;
                }
                Some(_) => return Ok(()),
            }
        }
    }

    fn scalar(&mut self, t: Scalar) -> std::result::Result<Value, Fail> {
        let line = self.line;
        let at = move || format!("line {line}");
        if !self.token()? {
            return Err(("row ends early (missing value)".to_string(), at()));
        }
        let word = self.word();
        let bad = || (format!("bad {} value `{word}`", t.name()), at());
        match t.int_range() {
            Some((lo, hi)) => {
                let v: i64 = word.parse().map_err(|_| bad())?;
                if v < lo || v > hi {
                    return Err((format!("value {v} out of range for {}", t.name()), at()));
                }
                Ok(Value(v as f64))
            }
            // Parse `float` as f32 directly: going through f64 could round twice.
            None if t == Scalar::F32 => word.parse::<f32>().map(|v| Value(v.into())).map_err(|_| bad()),
            None => word.parse::<f64>().map(Value).map_err(|_| bad()),
        }
    }

    fn skip(&mut self, t: Scalar, n: usize) -> std::result::Result<(), Fail> {
        for _ in 0..n {
            self.scalar(t)?;
        }
        Ok(())
    }

    fn end_row(&mut self) -> std::result::Result<(), Fail> {
        if self.token()? {
            Err((format!("unexpected extra value `{}` at the end of the row", self.word()), self.location()))
        } else {
            if self.input.peek()? == Some(b'\n') {
                self.input.consume(1);
                self.line += 1;
            }
            Ok(())
        }
    }

    fn mark(&self) -> u64 {
        self.line as u64
    }

    fn location_at(&self, mark: u64) -> String {
        format!("line {mark}")
    }

    fn remaining(&self) -> Option<u64> {
        self.input.total.map(|t| t.saturating_sub(self.input.pos))
    }
}

/// Binary data: scalars back to back, little- or big-endian.
struct BinaryReader<'a, R> {
    input: &'a mut Input<R>,
    big_endian: bool,
}

impl<R: BufRead> BinaryReader<'_, R> {
    fn data_ends_early(needed: u64, got: u64) -> String {
        format!("data ends early (needs {needed} more bytes, {got} left)")
    }
}

impl<R: BufRead> Reader for BinaryReader<'_, R> {
    fn begin_row(&mut self) -> std::result::Result<(), Fail> {
        Ok(())
    }

    fn scalar(&mut self, t: Scalar) -> std::result::Result<Value, Fail> {
        let big = self.big_endian;
        let mark = self.mark();
        let mut b = [0u8; 8];
        let n = t.size();
        let got = self.input.read_up_to(&mut b[..n])?;
        if got < n {
            return Err((Self::data_ends_early(n as u64, got as u64), self.location_at(mark)));
        }
        macro_rules! read {
            ($ty:ty) => {{
                let mut raw = [0u8; std::mem::size_of::<$ty>()];
                raw.copy_from_slice(&b[..std::mem::size_of::<$ty>()]);
                if big {
                    <$ty>::from_be_bytes(raw)
                } else {
                    <$ty>::from_le_bytes(raw)
                }
            }};
        }
        Ok(Value(match t {
            Scalar::I8 => read!(i8).into(),
            Scalar::U8 => read!(u8).into(),
            Scalar::I16 => read!(i16).into(),
            Scalar::U16 => read!(u16).into(),
            Scalar::I32 => read!(i32).into(),
            Scalar::U32 => read!(u32).into(),
            Scalar::F32 => read!(f32).into(),
            Scalar::F64 => read!(f64),
        }))
    }

    fn skip(&mut self, t: Scalar, n: usize) -> std::result::Result<(), Fail> {
        let mark = self.mark();
        let bytes = (t.size() as u64).saturating_mul(n as u64);
        let got = self.input.skip(bytes)?;
        if got < bytes {
            return Err((Self::data_ends_early(bytes, got), self.location_at(mark)));
        }
        Ok(())
    }

    fn end_row(&mut self) -> std::result::Result<(), Fail> {
        Ok(())
    }

    fn mark(&self) -> u64 {
        self.input.pos
    }

    fn location_at(&self, mark: u64) -> String {
        location_at(mark, self.input.gzipped)
    }

    fn remaining(&self) -> Option<u64> {
        self.input.total.map(|t| t.saturating_sub(self.input.pos))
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
mod tests {
    use super::super::load_mesh_from_bytes;
    use super::super::test_util::*;
    use super::*;

    fn load(name: &str, bytes: &[u8]) -> Result<Mesh> {
        load_mesh_from_bytes(Path::new(name), bytes)
    }

    const HEAD: &str =
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                        element face 1\nproperty list uchar int vertex_indices\nend_header\n";

    #[test]
    fn the_scalar_table_is_in_declaration_order() {
        // `name` and `size` index SCALARS by the enum's discriminant.
        for (i, (scalar, name, alias, _)) in SCALARS.iter().enumerate() {
            assert_eq!(*scalar as usize, i);
            assert_eq!((Scalar::from_name(name), Scalar::from_name(alias)), (Some(*scalar), Some(*scalar)));
        }
        assert_eq!((Scalar::F64.size(), Scalar::U16.name()), (8, "ushort"));
    }

    #[test]
    fn ascii_polygon_fans() {
        let text = "ply\nformat ascii 1.0\nelement vertex 4\nproperty int x\nproperty uint8 y\nproperty double z\n\
                    element face 1\nproperty list int uint vertex_index\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
        let m = load("q.ply", text.as_bytes()).unwrap();
        // Integer coordinate types are accepted; the quad fans to two triangles.
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.positions[2], Vec3::new(1.0, 1.0, 0.0));
    }

    #[test]
    fn a_non_convex_polygon_is_ear_clipped_wherever_its_vertices_are() {
        let (corners, normal, area) = star(50);
        let vertices: String = corners.iter().map(|p| format!("{} {} {}\n", p.x, p.y, p.z)).collect();
        let face: String =
            format!("{}{}\n", corners.len(), (0..corners.len()).map(|i| format!(" {i}")).collect::<String>());
        let element = |name: &str| match name {
            "vertex" => {
                format!("element vertex {}\nproperty float x\nproperty float y\nproperty float z\n", corners.len())
            }
            _ => "element face 1\nproperty list uchar int vertex_indices\n".to_string(),
        };
        // Vertices first, as usual, and faces first (PLY allows any order of elements).
        let files = [
            format!("ply\nformat ascii 1.0\n{}{}end_header\n{vertices}{face}", element("vertex"), element("face")),
            format!("ply\nformat ascii 1.0\n{}{}end_header\n{face}{vertices}", element("face"), element("vertex")),
        ];
        for text in files {
            let m = load("star.ply", text.as_bytes()).unwrap();
            assert_eq!(m.triangles.len(), 98);
            let (sum, flipped) = area_and_flipped(&m, normal);
            // As for OBJ: the star's area to 1e-5 (its f32 corners move it by about 1e-7).
            assert!((sum - area).abs() < 1e-5 * area, "{sum} m² of triangles for a star of {area} m²");
            assert_eq!(flipped, 0);
        }
        // A lopsided bow tie: an error naming the row and its line.
        let text = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
                    element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n2 2 0\n2 0 0\n0 1 0\n4 0 1 2 3\n";
        let msg = load("bow.ply", text.as_bytes()).unwrap_err().to_string();
        assert!(msg.contains("bow.ply") && msg.contains("line 14") && msg.contains("row 1 of 1"), "{msg}");
        assert!(msg.contains("self-intersecting"), "{msg}");
    }

    #[test]
    fn header_errors() {
        let cases: &[(&str, &[&str])] = &[
            ("", &["not a PLY file"]),
            ("obj\n", &["line 1", "not a PLY file"]),
            ("ply\nformat ascii 1.0\nelement vertex 1\n", &["without `end_header`"]),
            ("ply\nformat foo 1.0\nend_header\n", &["line 2", "unknown format `foo`"]),
            ("ply\nformat ascii 1.0\nproperty float x\nend_header\n", &["line 3", "property before any element"]),
            (
                "ply\nformat ascii 1.0\nelement vertex 1\nproperty half x\nend_header\n",
                &["line 4", "unknown type `half`"],
            ),
            ("ply\nformat ascii 1.0\nelement vertex -1\nend_header\n", &["line 3", "bad element count"]),
            (
                "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n",
                &["no property `z`"],
            ),
            ("ply\nformat ascii 1.0\nelement face 1\nproperty int vertex_indices\nend_header\n", &["not a list"]),
            ("ply\nelement vertex 0\nend_header\n", &["no `format` line"]),
            ("ply\nformat ascii 1.0\nbogus\nend_header\n", &["line 3", "unrecognised line `bogus`"]),
        ];
        for (text, needles) in cases {
            let msg = load("h.ply", text.as_bytes()).expect_err(text).to_string();
            assert!(msg.contains("h.ply"), "{msg}");
            for needle in *needles {
                assert!(msg.contains(needle), "{text:?}: `{msg}` lacks `{needle}`");
            }
        }
    }

    #[test]
    fn data_errors_name_element_row_and_problem() {
        let cases: &[(String, &[&str])] = &[
            (format!("{HEAD}0 0 0\n1 0 0\n"), &["element `vertex` row 3 of 3", "data ends early"]),
            (
                format!("{HEAD}0 0 0\n1 0 0\n0 1\n3 0 1 2\n"),
                &["element `vertex` row 3 of 3", "line 12", "missing value"],
            ),
            (format!("{HEAD}0 0 0\n1 0 0\n0 nan 0\n3 0 1 2\n"), &["row 3", "not finite"]),
            (
                format!("{HEAD}0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"),
                &["element `face` row 1", "vertex index 3", "3 vertices"],
            ),
            (format!("{HEAD}0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n"), &["element `face` row 1", "line 13"]),
            (format!("{HEAD}0 0 0\n1 0 0\n0 1 0\n2 0 1\n"), &["face has 2 vertices"]),
            (format!("{HEAD}0 0 0\n1 0 0\n0 1 0\n300 0 1 2\n"), &["value 300 out of range"]),
            (format!("{HEAD}0 0 0\n1 0 0\n0 1 0 5\n3 0 1 2\n"), &["row 3", "extra value `5`"]),
            (format!("{HEAD}0 0 0\n1 0 0\n0 1 0\n3 0 1 2 3\n"), &["face` row 1", "extra value"]),
        ];
        for (text, needles) in cases {
            let msg = load("d.ply", text.as_bytes()).expect_err(text).to_string();
            assert!(msg.contains("d.ply"), "{msg}");
            for needle in *needles {
                assert!(msg.contains(needle), "{text:?}: `{msg}` lacks `{needle}`");
            }
        }
    }

    #[test]
    fn binary_errors() {
        let mesh = tetrahedron();
        for encoding in ["binary_little_endian", "binary_big_endian"] {
            let good = write_test_ply(&mesh, encoding);
            let data_start = good.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
            // NaN: the first vertex's x (a double after the 1-byte `red`) set to NaN.
            let mut nan = good.clone();
            let bits = if encoding == "binary_big_endian" { f64::NAN.to_be_bytes() } else { f64::NAN.to_le_bytes() };
            nan[data_start + 1..data_start + 9].copy_from_slice(&bits);
            let msg = load("b.ply", &nan).unwrap_err().to_string();
            // Reported for vertex row 1, which must be named.
            assert!(msg.contains("element `vertex` row 1 of 4") && msg.contains("not finite"), "{msg}");
            // Out-of-range index: the last face's last index (4 bytes before its 9-byte texcoord
            // list) set to 4 with 4 vertices.
            let mut bad = good.clone();
            let at = bad.len() - 9 - 4;
            let four = if encoding == "binary_big_endian" { 4u32.to_be_bytes() } else { 4u32.to_le_bytes() };
            bad[at..at + 4].copy_from_slice(&four);
            let msg = load("b.ply", &bad).unwrap_err().to_string();
            assert!(msg.contains("element `face` row 4 of 4") && msg.contains("vertex index 4"), "{msg}");
            // The byte offset named is that of the bad index.
            assert!(msg.contains(&format!("byte {at}")), "{msg}");
        }
    }

    #[test]
    fn truncation_is_an_error() {
        let mesh = tetrahedron();
        for encoding in ["ascii", "binary_little_endian", "binary_big_endian"] {
            let good = write_test_ply(&mesh, encoding);
            // The last token of an ASCII file (the final texcoord value `0.5`) can be cut to a
            // valid shorter number; any earlier cut loses a value or row the header promises.
            let last_token = good.iter().rposition(|&b| b == b' ').unwrap() + 1;
            for cut in (0..good.len()).step_by(7).chain([good.len() - 1]) {
                match load("cut.ply", &good[..cut]) {
                    Err(e) => assert!(e.to_string().contains("cut.ply"), "{e}"),
                    Ok(_) => assert!(encoding == "ascii" && cut >= last_token, "{encoding}: cut at {cut} loaded"),
                }
            }
        }
    }

    fn gzip(bytes: &[u8]) -> Vec<u8> {
        use std::io::Write;
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        gz.write_all(bytes).unwrap();
        gz.finish().unwrap()
    }

    #[test]
    fn rows_of_zero_bytes_are_refused_fast() {
        // 2^64 - 1 rows of an element without properties: each row takes no bytes, so the old
        // row loop never ended on this 150-byte file.
        let text = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                    property float z\nelement nothing 18446744073709551615\nend_header\n";
        let mut bytes = text.as_bytes().to_vec();
        bytes.extend_from_slice(&[0; 36]);
        for name in ["z.ply", "z.ply.gz"] {
            let bytes = if name.ends_with(".gz") { gzip(&bytes) } else { bytes.clone() };
            // 10 s: a hang is the failure; the check itself is immediate.
            let msg = within(10, move || load(name, &bytes)).unwrap_err().to_string();
            assert!(
                msg.contains("line 7") && msg.contains("element `nothing`") && msg.contains("no properties"),
                "{msg}"
            );
        }
    }

    #[test]
    fn counts_beyond_the_limits_fail_at_the_header() {
        let limits = MeshLimits::with_max_triangles(100);
        let vertices =
            "ply\nformat ascii 1.0\nelement vertex 301\nproperty float x\nproperty float y\nproperty float z\n\
                        end_header\n";
        let msg = super::super::load_mesh_from_bytes_with_limits(Path::new("v.ply"), vertices.as_bytes(), &limits)
            .unwrap_err()
            .to_string();
        // 301 > 3 x 100: refused from the header, naming the limit and how to raise it.
        assert!(
            msg.contains("line 3") && msg.contains("vertex limit of 300") && msg.contains("max_triangles"),
            "{msg}"
        );
        let faces = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                     element face 101\nproperty list uchar int vertex_indices\nend_header\n";
        let msg = super::super::load_mesh_from_bytes_with_limits(Path::new("f.ply"), faces.as_bytes(), &limits)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("line 7") && msg.contains("triangle budget of 100"), "{msg}");
        // One polygon of 200 corners fans to 198 triangles: refused from its list length, before
        // the corners are read (a list may announce 4 billion).
        let mut polygon =
            b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                            property float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n"
                .to_vec();
        polygon.extend_from_slice(&[0; 36]);
        polygon.extend_from_slice(&u32::MAX.to_le_bytes());
        let msg = super::super::load_mesh_from_bytes_with_limits(Path::new("p.ply"), &polygon, &limits)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("element `face` row 1 of 1") && msg.contains("triangle budget"), "{msg}");
    }

    #[test]
    fn binary_counts_must_fit_the_data() {
        // A billion 12-byte vertices promised by a 150-byte file: refused from the header, not
        // after reading (and reserving for) rows.
        let text = "ply\nformat binary_big_endian 1.0\nelement vertex 1000000\nproperty float x\nproperty float y\n\
                    property float z\nend_header\n";
        let msg = load("short.ply", text.as_bytes()).unwrap_err().to_string();
        assert!(msg.contains("need at least 12000000 bytes of data, the file has 0"), "{msg}");
    }

    #[test]
    fn multi_member_gzip_loads() {
        let mesh = tetrahedron();
        for encoding in ["ascii", "binary_little_endian"] {
            let ply = write_test_ply(&mesh, encoding);
            // Members split inside the header and inside the data: concatenated gzip members are
            // one stream (RFC 1952), which `gzip -c a b > c` produces.
            for cut in [20, ply.len() - 10] {
                let mut bytes = gzip(&ply[..cut]);
                bytes.extend(gzip(&ply[cut..]));
                let loaded = load("multi.ply.gz", &bytes).unwrap_or_else(|e| panic!("{encoding} cut {cut}: {e}"));
                assert_eq!(canonical(&loaded), canonical(&mesh), "{encoding} cut {cut}");
            }
        }
    }

    #[test]
    fn gzip_inflation_is_capped_and_streamed() {
        let limits = MeshLimits::with_max_triangles(1000);
        // The cap on the inflated data for a budget of 1000 triangles: 128 B each + 1 MiB.
        let cap = 128 * 1000 + (1 << 20);
        // ASCII rows of junk (2 bytes each), a thousand times more than the cap: inflation must
        // stop at the cap, not inflate everything first (the old code inflated 8 MiB, then
        // parsed and failed on missing rows).
        let header = "ply\nformat ascii 1.0\nelement junk 1000000000\nproperty uchar a\nend_header\n";
        let mut ply = header.as_bytes().to_vec();
        ply.extend(b"0\n".repeat(4 << 20));
        let msg = super::super::load_mesh_from_bytes_with_limits(Path::new("bomb.ply.gz"), &gzip(&ply), &limits)
            .unwrap_err()
            .to_string();
        assert!(msg.contains(&format!("larger than the cap of {}", header.len() + cap)), "{msg}");
        assert!(msg.contains("max_triangles") && msg.contains("decompressed data"), "{msg}");
        // Binary: the header's rows need 2^30 bytes at the least, past the cap: refused before
        // inflating any data.
        let header = "ply\nformat binary_little_endian 1.0\nelement junk 1073741824\nproperty uchar a\nend_header\n";
        let msg =
            super::super::load_mesh_from_bytes_with_limits(Path::new("b.ply.gz"), &gzip(header.as_bytes()), &limits)
                .unwrap_err()
                .to_string();
        assert!(
            msg.contains("need at least 1073741824 bytes")
                && msg.contains(&format!("cap on the decompressed data of {cap}")),
            "{msg}"
        );
        // Zeros: not PLY, told from the first three bytes.
        let msg = load("zeros.ply.gz", &gzip(&vec![0; 1 << 20])).unwrap_err().to_string();
        assert!(msg.contains("not a PLY file"), "{msg}");
    }

    #[test]
    fn huge_declared_counts_fail_cleanly() {
        // A header promising 4 billion vertices in a tiny file: a truncation error, no huge
        // allocation (the reservation is bounded by the data size).
        let text =
            "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n\
                    property float z\nend_header\n\0\0\0\0";
        let msg = load("big.ply", text.as_bytes()).unwrap_err().to_string();
        assert!(msg.contains("more than") || msg.contains("data ends early"), "{msg}");
        // A list claiming u32::MAX items in an element we skip.
        let mut bytes =
            b"ply\nformat binary_little_endian 1.0\nelement junk 1\nproperty list uint double v\nend_header\n".to_vec();
        bytes.extend_from_slice(&u32::MAX.to_le_bytes());
        let msg = load("big.ply", &bytes).unwrap_err().to_string();
        assert!(msg.contains("element `junk` row 1 of 1"), "{msg}");
    }
}
