//! Stanford PLY: `ascii`, `binary_little_endian` and `binary_big_endian`, version 1.0.
//!
//! The header declares elements (a name, a row count) and their properties, each a scalar
//! (`char uchar short ushort int uint float double`, or the sized aliases `int8 uint8 int16
//! uint16 int32 uint32 float32 float64`) or a list (`property list <count type> <item type>
//! name`). We read `x`, `y`, `z` of `element vertex` (any scalar type, anywhere among other
//! properties) and the `vertex_indices` (or `vertex_index`) list of `element face`; polygons
//! are fan-triangulated. Every other property and element is skipped, which in binary files
//! needs their sizes, so every property type must be known. ASCII data is one row per line.
//!
//! Errors name a header line, or the element and row, with the line (ASCII) or byte offset
//! (binary; in the decompressed data for `.ply.gz`) where the data went wrong.

use std::path::Path;

use glam::Vec3;

use super::{fan, is_finite, MAX_ELEMENTS};
use crate::error::{Error, Result};
use crate::scene::mesh::Mesh;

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

impl Scalar {
    fn from_name(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn name(self) -> &'static str {
        match self {
            Scalar::I8 => "char",
            Scalar::U8 => "uchar",
            Scalar::I16 => "short",
            Scalar::U16 => "ushort",
            Scalar::I32 => "int",
            Scalar::U32 => "uint",
            Scalar::F32 => "float",
            Scalar::F64 => "double",
        }
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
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

/// Parses PLY bytes. `gzipped` only changes how byte offsets are described in errors.
pub(crate) fn parse(path: &Path, bytes: &[u8], gzipped: bool) -> Result<Mesh> {
    let header = parse_header(path, bytes)?;
    let vertex_count = header.elements.iter().find(|e| e.name == "vertex").map_or(0, |e| e.count);
    if vertex_count > MAX_ELEMENTS {
        return Err(Error::input(path, Some("header".into()), format!("more than {MAX_ELEMENTS} vertices")));
    }
    let mut mesh = Mesh::default();
    let data = bytes.get(header.data_start..).unwrap_or_default();
    let mut reader: Box<dyn Reader + '_> = match header.encoding {
        Encoding::Ascii => Box::new(AsciiReader::new(data, header.lines)),
        encoding => Box::new(BinaryReader {
            data,
            pos: 0,
            base: header.data_start,
            big_endian: encoding == Encoding::BigEndian,
            gzipped,
        }),
    };
    let mut corners: Vec<u32> = Vec::new();
    for element in &header.elements {
        let role = role_of(element);
        // Don't trust the declared count for allocation: a short file may claim billions.
        let reserve = element.count.min(data.len() / 4);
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
                        let location = reader.location();
                        let n = reader.scalar(count).map_err(|(m, l)| at(m, l))?;
                        let n = n.as_count().ok_or_else(|| at(format!("bad list length {n}"), location.clone()))?;
                        if n < 3 {
                            return Err(at(format!("face has {n} vertices, needs at least 3"), location));
                        }
                        for _ in 0..n {
                            let location = reader.location();
                            let v = reader.scalar(item).map_err(|(m, l)| at(m, l))?;
                            let i = v.as_count().filter(|&i| i < vertex_count).ok_or_else(|| {
                                at(format!("vertex index {v} out of range: {vertex_count} vertices"), location)
                            })?;
                            // vertex_count <= MAX_ELEMENTS < u32::MAX.
                            corners.push(i as u32);
                        }
                        if mesh.triangles.len() + n - 2 > MAX_ELEMENTS {
                            return Err(at(format!("more than {MAX_ELEMENTS} triangles"), reader.location()));
                        }
                    }
                    (Kind::List { count, item }, _) => {
                        let location = reader.location();
                        let n = reader.scalar(count).map_err(|(m, l)| at(m, l))?;
                        let n = n.as_count().ok_or_else(|| at(format!("bad list length {n}"), location))?;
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
                Role::Face(_) => fan(&corners, &mut mesh.triangles),
                Role::Skip => {}
            }
        }
    }
    Ok(mesh)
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

fn parse_header(path: &Path, bytes: &[u8]) -> Result<Header> {
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut pos = 0usize;
    let mut line_no = 0usize;
    loop {
        let rest = bytes.get(pos..).unwrap_or_default();
        let Some(len) = rest.iter().position(|&b| b == b'\n') else {
            let what = if line_no == 0 && !rest.starts_with(b"ply") {
                "not a PLY file (it does not start with `ply`)"
            } else {
                "header ends without `end_header`"
            };
            return Err(Error::input(path, Some(format!("line {}", line_no + 1)), what));
        };
        line_no += 1;
        let raw = rest.get(..len).unwrap_or_default();
        pos += len + 1;
        let err =
            |message: String| Error::input(path, Some(format!("line {line_no}")), format!("bad header: {message}"));
        let line = std::str::from_utf8(raw).map_err(|_| err("not text".into()))?.trim();
        let words: Vec<&str> = line.split_ascii_whitespace().collect();
        if line_no == 1 {
            if line != "ply" {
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
                elements.push(Element { name: name.to_string(), count, properties: Vec::new() });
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
    Ok(Header { encoding, elements, data_start: pos, lines: line_no })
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

    /// A non-negative integer (list length or vertex index), if it is one.
    fn as_count(self) -> Option<usize> {
        let v = self.0;
        (v >= 0.0 && v.fract() == 0.0 && v <= MAX_ELEMENTS as f64).then_some(v as usize)
    }
}

/// An error from a reader: message and location.
type Fail = (String, String);

/// Row-by-row access to the data, ASCII or binary.
trait Reader {
    /// Starts a row (ASCII: reads its line).
    fn begin_row(&mut self) -> std::result::Result<(), Fail>;
    /// Reads one scalar of type `t`.
    fn scalar(&mut self, t: Scalar) -> std::result::Result<Value, Fail>;
    /// Skips `n` scalars of type `t`.
    fn skip(&mut self, t: Scalar, n: usize) -> std::result::Result<(), Fail>;
    /// Ends a row (ASCII: checks nothing is left on the line).
    fn end_row(&mut self) -> std::result::Result<(), Fail>;
    /// Where the next read happens, for error messages.
    fn location(&self) -> String;
}

struct AsciiReader<'a> {
    lines: std::iter::Peekable<std::iter::Enumerate<std::str::Lines<'a>>>,
    words: std::str::SplitAsciiWhitespace<'a>,
    /// Line number of the current row (1-based, counting the header).
    line: usize,
    header_lines: usize,
}

impl<'a> AsciiReader<'a> {
    fn new(data: &'a [u8], header_lines: usize) -> Self {
        // Non-UTF-8 data can only be garbage in a PLY ASCII body: parse up to it and let the
        // row reader report the missing rows there.
        let text = match std::str::from_utf8(data) {
            Ok(text) => text,
            Err(e) => std::str::from_utf8(data.get(..e.valid_up_to()).unwrap_or_default()).unwrap_or_default(),
        };
        AsciiReader {
            lines: text.lines().enumerate().peekable(),
            words: "".split_ascii_whitespace(),
            line: header_lines,
            header_lines,
        }
    }
}

impl Reader for AsciiReader<'_> {
    fn begin_row(&mut self) -> std::result::Result<(), Fail> {
        // Blank lines between rows are tolerated.
        for (n, line) in self.lines.by_ref() {
            if !line.trim().is_empty() {
                self.line = self.header_lines + n + 1;
                self.words = line.split_ascii_whitespace();
                return Ok(());
            }
        }
        Err(("data ends early (missing row)".into(), format!("line {}", self.line + 1)))
    }

    fn scalar(&mut self, t: Scalar) -> std::result::Result<Value, Fail> {
        let location = format!("line {}", self.line);
        let word = self.words.next().ok_or_else(|| ("row ends early (missing value)".to_string(), location.clone()))?;
        let bad = || (format!("bad {} value `{word}`", t.name()), location.clone());
        match t.int_range() {
            Some((lo, hi)) => {
                let v: i64 = word.parse().map_err(|_| bad())?;
                if v < lo || v > hi {
                    return Err((format!("value {v} out of range for {}", t.name()), location));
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
        match self.words.next() {
            Some(word) => Err((format!("unexpected extra value `{word}` at the end of the row"), self.location())),
            None => Ok(()),
        }
    }

    fn location(&self) -> String {
        format!("line {}", self.line)
    }
}

struct BinaryReader<'a> {
    data: &'a [u8],
    pos: usize,
    /// Offset of `data` in the file, for error locations.
    base: usize,
    big_endian: bool,
    gzipped: bool,
}

impl<'a> BinaryReader<'a> {
    fn take(&mut self, n: usize) -> std::result::Result<&'a [u8], Fail> {
        let end = self.pos.checked_add(n).filter(|&end| end <= self.data.len());
        match end {
            Some(end) => {
                let bytes = self.data.get(self.pos..end).unwrap_or_default();
                self.pos = end;
                Ok(bytes)
            }
            None => Err((
                format!("data ends early (needs {n} more bytes, {} left)", self.data.len().saturating_sub(self.pos)),
                self.location(),
            )),
        }
    }
}

impl Reader for BinaryReader<'_> {
    fn begin_row(&mut self) -> std::result::Result<(), Fail> {
        Ok(())
    }

    fn scalar(&mut self, t: Scalar) -> std::result::Result<Value, Fail> {
        let big = self.big_endian;
        let b = self.take(t.size())?;
        macro_rules! read {
            ($ty:ty) => {{
                let mut raw = [0u8; std::mem::size_of::<$ty>()];
                raw.copy_from_slice(b);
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
        let bytes =
            t.size().checked_mul(n).ok_or_else(|| (format!("list of {n} items is too long"), self.location()))?;
        self.take(bytes).map(|_| ())
    }

    fn end_row(&mut self) -> std::result::Result<(), Fail> {
        Ok(())
    }

    fn location(&self) -> String {
        let at = self.base.saturating_add(self.pos);
        if self.gzipped {
            format!("byte {at} of the decompressed data")
        } else {
            format!("byte {at}")
        }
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
    fn ascii_polygon_fans() {
        let text = "ply\nformat ascii 1.0\nelement vertex 4\nproperty int x\nproperty uint8 y\nproperty double z\n\
                    element face 1\nproperty list int uint vertex_index\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
        let m = load("q.ply", text.as_bytes()).unwrap();
        // Integer coordinate types are accepted; the quad fans to two triangles.
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.positions[2], Vec3::new(1.0, 1.0, 0.0));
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
