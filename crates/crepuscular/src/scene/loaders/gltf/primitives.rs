//! A glTF mesh's primitives decoded from their accessors: the mode checked (`TRIANGLES` only),
//! `POSITION` read as `FLOAT` `VEC3` (byteOffset and byteStride honoured), indices of any
//! unsigned type (or vertices taken in order), every index and byte range checked.

use ::gltf::json;
use glam::{DMat4, Vec3};
use json::accessor::{ComponentType, Type};
use json::mesh::{Mode, Semantic};
use json::validation::Checked;

use super::{Loader, Primitive};
use crate::error::{Error, Result};
use crate::scene::loaders::{is_finite, RAISE_HINT};
use crate::scene::mesh::Mesh;

impl<'a> Loader<'a> {
    /// Checks a primitive's mode; returns its POSITION and indices accessors.
    pub(super) fn primitive_accessors(
        &self,
        at: &str,
        primitive: &json::mesh::Primitive,
    ) -> Result<(usize, Option<usize>)> {
        match primitive.mode {
            Checked::Valid(Mode::Triangles) => {}
            Checked::Valid(mode) => {
                return Err(self.err(at, format!("primitive mode {mode:?} is not supported (only TRIANGLES)")))
            }
            Checked::Invalid => return Err(self.err(at, "unknown primitive mode")),
        }
        let position = primitive
            .attributes
            .get(&Checked::Valid(Semantic::Positions))
            .ok_or_else(|| self.err(at, "primitive has no POSITION attribute"))?
            .value();
        Ok((position, primitive.indices.map(|i| i.value())))
    }

    /// Appends every primitive of mesh `m`, transformed by `world`.
    pub(super) fn emit(&mut self, m: usize, world: DMat4, out: &mut Mesh) -> Result<()> {
        let primitives = self.decode(m)?;
        let mirrored = world.determinant() < 0.0;
        for primitive in primitives.iter() {
            // The counting walk bounded the totals by the limits (below 2^32); this is a
            // safety net, should decoding produce more than the accessors declared.
            let base = out.positions.len();
            if base + primitive.positions.len() > self.limits.max_vertices()
                || out.triangles.len() + primitive.triangles.len() > self.limits.max_triangles
            {
                return Err(
                    self.err(format!("mesh {m}"), format!("more vertices or triangles than counted ({RAISE_HINT})"))
                );
            }
            for &p in &primitive.positions {
                let q = if world == DMat4::IDENTITY { p } else { world.transform_point3(p.as_dvec3()).as_vec3() };
                if !is_finite(q) {
                    return Err(self.err(format!("mesh {m}"), "vertex position is not finite after the node transform"));
                }
                out.positions.push(q);
            }
            let base = base as u32;
            out.triangles.extend(primitive.triangles.iter().map(|&[a, b, c]| {
                if mirrored {
                    [a + base, c + base, b + base]
                } else {
                    [a + base, b + base, c + base]
                }
            }));
        }
        Ok(())
    }

    fn decode(&mut self, m: usize) -> Result<std::rc::Rc<Vec<Primitive>>> {
        if let Some(Some(done)) = self.decoded.get(m) {
            return Ok(done.clone());
        }
        let root = self.root;
        let mesh = root.meshes.get(m).ok_or_else(|| self.err("meshes", format!("mesh {m} does not exist")))?;
        let mut primitives = Vec::with_capacity(mesh.primitives.len());
        for (k, primitive) in mesh.primitives.iter().enumerate() {
            let at = format!("mesh {m} primitive {k}");
            let (position, indices) = self.primitive_accessors(&at, primitive)?;
            let positions = self.read_positions(position)?;
            let triangles = match indices {
                Some(indices) => self.read_triangles(indices, positions.len())?,
                None => {
                    if positions.len() % 3 != 0 {
                        return Err(
                            self.err(at, format!("{} vertices without indices: not a multiple of 3", positions.len()))
                        );
                    }
                    // positions.len() is within the vertex limit, below 2^32.
                    (0..positions.len() as u32 / 3).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect()
                }
            };
            primitives.push(Primitive { positions, triangles });
        }
        let primitives = std::rc::Rc::new(primitives);
        if let Some(slot) = self.decoded.get_mut(m) {
            *slot = Some(primitives.clone());
        }
        Ok(primitives)
    }

    fn read_positions(&mut self, a: usize) -> Result<Vec<Vec3>> {
        let path = self.path;
        let view = self.accessor(a, &[ComponentType::F32], Type::Vec3)?;
        let at = Some(format!("accessor {a}"));
        let mut out = Vec::with_capacity(view.count);
        for i in 0..view.count {
            let e = view.element(i);
            let c =
                |k: usize| e.get(4 * k..4 * k + 4).and_then(|b| b.try_into().ok()).map_or(f32::NAN, f32::from_le_bytes);
            let p = Vec3::new(c(0), c(1), c(2));
            if !is_finite(p) {
                return Err(Error::input(path, at, format!("position {i} is not finite: {} {} {}", p.x, p.y, p.z)));
            }
            out.push(p);
        }
        Ok(out)
    }

    fn read_triangles(&mut self, a: usize, vertex_count: usize) -> Result<Vec<[u32; 3]>> {
        let path = self.path;
        let view = self.accessor(a, &[ComponentType::U8, ComponentType::U16, ComponentType::U32], Type::Scalar)?;
        let at = Some(format!("accessor {a}"));
        if view.count % 3 != 0 {
            return Err(Error::input(path, at, format!("{} indices: not a multiple of 3", view.count)));
        }
        let mut indices = Vec::with_capacity(view.count);
        for i in 0..view.count {
            let e = view.element(i);
            let index = match *e {
                [b] => u32::from(b),
                [b0, b1] => u32::from(u16::from_le_bytes([b0, b1])),
                [b0, b1, b2, b3] => u32::from_le_bytes([b0, b1, b2, b3]),
                _ => u32::MAX,
            };
            if index as usize >= vertex_count {
                return Err(Error::input(
                    path,
                    at,
                    format!("index {index} (element {i}) out of range: {vertex_count} vertices"),
                ));
            }
            indices.push(index);
        }
        Ok(indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect())
    }

    /// Checks accessor `a` (type, component type, byte range) and returns its elements.
    fn accessor(&mut self, a: usize, components: &[ComponentType], ty: Type) -> Result<Elements<'_>> {
        let root = self.root;
        let at = format!("accessor {a}");
        let accessor =
            root.accessors.get(a).ok_or_else(|| self.err(at.clone(), format!("accessor {a} does not exist")))?;
        let component = match accessor.component_type {
            Checked::Valid(json::accessor::GenericComponentType(c)) if components.contains(&c) => c,
            Checked::Valid(json::accessor::GenericComponentType(c)) => {
                return Err(
                    self.err(at, format!("component type {c:?} not supported here (need one of {components:?})"))
                )
            }
            Checked::Invalid => return Err(self.err(at, "unknown component type")),
        };
        if accessor.type_ != Checked::Valid(ty) {
            return Err(self.err(at, format!("accessor type must be {ty:?}")));
        }
        if accessor.sparse.is_some() {
            return Err(self.err(at, "sparse accessors are not supported"));
        }
        // Not allocated from: the byte range below must hold `count` elements.
        let count = usize::try_from(accessor.count.0).unwrap_or(usize::MAX);
        let size = component.size() * ty.multiplicity();
        let v = accessor
            .buffer_view
            .ok_or_else(|| {
                self.err(at.clone(), "accessor has no bufferView (zero-filled accessors are not supported)")
            })?
            .value();
        let view =
            root.buffer_views.get(v).ok_or_else(|| self.err(at.clone(), format!("bufferView {v} does not exist")))?;
        let stride = view.byte_stride.map_or(size, |s| s.0);
        if stride < size {
            return Err(self.err(
                format!("bufferView {v}"),
                format!("byteStride {stride} is smaller than an element ({size} bytes)"),
            ));
        }
        let offset = usize::try_from(accessor.byte_offset.map_or(0, |o| o.0)).unwrap_or(usize::MAX);
        let view_offset = usize::try_from(view.byte_offset.map_or(0, |o| o.0)).unwrap_or(usize::MAX);
        let view_length = usize::try_from(view.byte_length.0).unwrap_or(usize::MAX);
        let needed = match count {
            0 => Some(0),
            n => (n - 1).checked_mul(stride).and_then(|b| b.checked_add(size)).and_then(|b| b.checked_add(offset)),
        };
        if needed.is_none_or(|needed| needed > view_length) {
            return Err(self.err(
                at,
                format!(
                    "accessor out of range: {count} elements of {size} bytes (stride {stride}, offset {offset}) \
                     do not fit in bufferView {v} ({view_length} bytes)"
                ),
            ));
        }
        let b = view.buffer.value();
        let path = self.path;
        let buffer = self.buffer(b)?;
        let bytes =
            view_offset.checked_add(view_length).and_then(|end| buffer.get(view_offset..end)).ok_or_else(|| {
                Error::input(
                    path,
                    Some(format!("bufferView {v}")),
                    format!(
                        "bufferView out of range: bytes {view_offset}..+{view_length} exceed buffer {b} ({} bytes)",
                        buffer.len()
                    ),
                )
            })?;
        Ok(Elements { bytes: bytes.get(offset..).unwrap_or_default(), stride, size, count })
    }
}

/// Elements of an accessor whose byte range has been checked.
struct Elements<'b> {
    bytes: &'b [u8],
    stride: usize,
    size: usize,
    count: usize,
}

impl Elements<'_> {
    /// Element `i` (empty only if the range check was wrong, never a panic).
    fn element(&self, i: usize) -> &[u8] {
        let start = i.saturating_mul(self.stride);
        self.bytes.get(start..start.saturating_add(self.size)).unwrap_or_default()
    }
}
