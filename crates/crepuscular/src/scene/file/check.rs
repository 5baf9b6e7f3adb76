//! The validation context of a scene file: its text parsed with spans, so that every refusal,
//! including those found after deserialisation, names the line, the field's path and the object;
//! and how TOML values are described in the messages.
//!
//! No paper: the scene format is ours (README, "Scene format").

use std::path::Path;

use glam::Vec3;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

use super::WHY_ANGLE;
use crate::error::{Error, Result};
use crate::scene::rules::{self, Checked};
use crate::scene::MAX_ANGLE_DEG;

/// What a TOML value is, for "got …" in messages.
pub(super) fn describe(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("a string ({s:?})"),
        toml::Value::Integer(i) => format!("an integer ({i})"),
        toml::Value::Float(x) => format!("a float ({x})"),
        toml::Value::Boolean(b) => format!("a boolean ({b})"),
        toml::Value::Datetime(d) => format!("a date-time ({d})"),
        toml::Value::Array(a) => format!("an array of {} elements", a.len()),
        toml::Value::Table(_) => "a table".to_string(),
    }
}

/// A TOML number (integer or float) as `f32`.
pub(super) fn number(v: &toml::Value) -> Option<f32> {
    match v {
        toml::Value::Float(x) => Some(*x as f32),
        toml::Value::Integer(i) => Some(*i as f32),
        _ => None,
    }
}

/// One step of a field path such as `object[2].transform.scale[1]`.
enum Seg<'s> {
    Key(&'s str),
    Index(usize),
}

fn segments(field: &str) -> Vec<Seg<'_>> {
    let mut out = Vec::new();
    for part in field.split('.') {
        let (key, mut rest) = part.split_at(part.find('[').unwrap_or(part.len()));
        if !key.is_empty() {
            out.push(Seg::Key(key));
        }
        while let Some((n, tail)) = rest.strip_prefix('[').and_then(|r| r.split_once(']')) {
            match n.parse() {
                Ok(n) => out.push(Seg::Index(n)),
                Err(_) => break,
            }
            rest = tail;
        }
    }
    out
}

/// Validation context: the file and its text parsed with spans, so that every error, including
/// those found after deserialisation, gives the line of the field at fault.
pub(super) struct Check<'a> {
    path: &'a Path,
    text: &'a str,
    /// The document as a spanned tree; `None` only if it does not parse (then serde's error,
    /// which has its own span, is reported first).
    tree: Option<Spanned<DeValue<'a>>>,
}

impl<'a> Check<'a> {
    pub(super) fn new(path: &'a Path, text: &'a str) -> Self {
        let tree = DeTable::parse(text).ok().map(|t| {
            let span = t.span();
            Spanned::new(span, DeValue::Table(t.into_inner()))
        });
        Check { path, text, tree }
    }

    /// 1-based line of byte `offset`.
    fn line(&self, offset: usize) -> usize {
        self.text.as_bytes()[..offset.min(self.text.len())].iter().filter(|&&b| b == b'\n').count() + 1
    }

    /// The spanned node of `field`, or of its deepest ancestor present in the file (a missing
    /// field is reported at its table).
    fn node(&self, field: &str) -> Option<&Spanned<DeValue<'a>>> {
        let mut node = self.tree.as_ref()?;
        for seg in segments(field) {
            let next = match seg {
                Seg::Key(k) => node.get_ref().get(k),
                Seg::Index(i) => node.get_ref().get(i),
            };
            match next {
                Some(n) => node = n,
                None => break,
            }
        }
        Some(node)
    }

    /// The name of the object a field path `object[i]…` belongs to.
    fn object_name(&self, field: &str) -> Option<&str> {
        let segs = segments(field);
        let (Some(Seg::Key("object")), Some(Seg::Index(i))) = (segs.first(), segs.get(1)) else { return None };
        self.tree.as_ref()?.get_ref().get("object")?.get_ref().get(*i)?.get_ref().get("name")?.get_ref().as_str()
    }

    /// `line N, field `path`` (with the object's name for object fields).
    pub(super) fn location(&self, field: &str, offset: Option<usize>) -> String {
        let mut l = String::new();
        if let Some(o) = offset.or_else(|| self.node(field).map(|n| n.span().start)) {
            l = format!("line {}, ", self.line(o));
        }
        l += &format!("field `{field}`");
        if let Some(name) = self.object_name(field) {
            l += &format!(" of object \"{name}\"");
        }
        l
    }

    /// The path of the deepest key or value whose span holds byte `offset`.
    fn path_at(&self, offset: usize) -> Option<String> {
        fn walk(v: &DeValue, offset: usize, path: &mut String, best: &mut Option<String>) {
            let mut visit = |path: &mut String, key_span: Option<std::ops::Range<usize>>, x: &Spanned<DeValue>| {
                if key_span.is_some_and(|s| s.contains(&offset)) || x.span().contains(&offset) {
                    *best = Some(path.clone());
                }
                walk(x.get_ref(), offset, path, best);
            };
            match v {
                DeValue::Table(t) => {
                    for (k, x) in t.iter() {
                        let len = path.len();
                        if !path.is_empty() {
                            path.push('.');
                        }
                        path.push_str(k.get_ref());
                        visit(path, Some(k.span()), x);
                        path.truncate(len);
                    }
                }
                DeValue::Array(a) => {
                    for (i, x) in a.iter().enumerate() {
                        let len = path.len();
                        path.push_str(&format!("[{i}]"));
                        visit(path, None, x);
                        path.truncate(len);
                    }
                }
                _ => {}
            }
        }
        let mut best = None;
        walk(self.tree.as_ref()?.get_ref(), offset, &mut String::new(), &mut best);
        best
    }

    /// A deserialisation error from `toml`, with its line and, where the document parses, the
    /// field it is about.
    pub(super) fn toml_error(&self, e: &toml::de::Error) -> Error {
        let location = e.span().map(|s| {
            let at = s.start.min(self.text.len());
            match self.path_at(at) {
                Some(field) => self.location(&field, Some(at)),
                None => format!("line {}", self.line(at)),
            }
        });
        Error::input(self.path, location, e.message().to_string())
    }

    pub(super) fn fail<T>(&self, field: &str, message: impl Into<String>) -> Result<T> {
        Err(Error::input(self.path, Some(self.location(field, None)), message))
    }
    /// A rule's verdict ([`crate::scene::rules`]), its refusal placed in the file.
    pub(super) fn at<T>(&self, checked: Checked<T>) -> Result<T> {
        checked.or_else(|e| self.fail(&e.field, e.message))
    }
    pub(super) fn finite(&self, field: &str, v: f32) -> Result<f32> {
        self.at(rules::finite(field, v))
    }
    pub(super) fn range(&self, field: &str, v: f32, lo: f32, hi: f32, unit: &str, why: &str) -> Result<f32> {
        self.at(rules::range(field, v, lo, hi, unit, why))
    }
    pub(super) fn range_above(&self, field: &str, v: f32, lo: f32, hi: f32, unit: &str, why: &str) -> Result<f32> {
        self.at(rules::range_above(field, v, lo, hi, unit, why))
    }
    pub(super) fn range3(&self, field: &str, v: [f32; 3], lo: f32, hi: f32, unit: &str, why: &str) -> Result<Vec3> {
        self.at(rules::range3(field, v, lo, hi, unit, why))
    }
    pub(super) fn point(&self, field: &str, v: [f32; 3]) -> Result<Vec3> {
        self.at(rules::point(field, v))
    }
    pub(super) fn angles(&self, field: &str, v: [f32; 3]) -> Result<Vec3> {
        self.range3(field, v, -MAX_ANGLE_DEG, MAX_ANGLE_DEG, "°", WHY_ANGLE)
    }
    pub(super) fn positive(&self, field: &str, v: f32) -> Result<f32> {
        self.at(rules::positive(field, v))
    }
    pub(super) fn range_u32(&self, field: &str, v: u32, lo: u32, hi: u32) -> Result<u32> {
        self.at(rules::range_u32(field, v, lo, hi))
    }
    pub(super) fn axis(&self, field: &str, v: [f32; 3]) -> Result<Vec3> {
        self.at(rules::axis(field, v))
    }
}
