//! A PLY header: the magic, the format line, comments, and the elements with their properties,
//! read line by line up to `end_header` (at most [`MAX_HEADER_BYTES`]).

use std::io::BufRead;
use std::path::Path;

use super::input::{Fail, Input, LineEnd};
use super::{Element, Encoding, Header, Kind, Property, Scalar};
use crate::error::{Error, Result};
use crate::scene::loaders::BOM;

/// The longest header we read (real ones are well under a kilobyte).
pub(super) const MAX_HEADER_BYTES: usize = 1 << 20;

pub(super) fn parse_header<R: BufRead>(path: &Path, input: &mut Input<R>) -> Result<Header> {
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
