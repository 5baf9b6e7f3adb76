//! glTF 2.0, as `.gltf` (JSON, buffers external or in `data:` URIs) or `.glb` (binary container).
//!
//! We read the scene a viewer would show: the default scene (`scene`), else the first scene,
//! else (no scenes) every root node, else (no nodes either) every mesh untransformed. Each node
//! with a mesh contributes every primitive of that mesh, transformed by the node's world matrix
//! (`matrix`, or `translation * rotation * scale`, composed down the hierarchy); a node
//! reached twice (a cycle or shared child) is an error. Mirroring transforms (negative
//! determinant) have their triangles' winding flipped so they stay counter-clockwise from
//! outside, as glTF specifies.
//!
//! Primitives must be `TRIANGLES` (mode 4, the default): other modes are an error rather than
//! silently dropped geometry. `POSITION` must be `FLOAT` `VEC3` (byteOffset and byteStride are
//! honoured); indices `UNSIGNED_BYTE`, `UNSIGNED_SHORT` or `UNSIGNED_INT`, or absent (then
//! vertices are taken in order). Sparse accessors and required extensions (Draco, meshopt,
//! quantization) are reported as unsupported.
//!
//! Amplification is bounded before anything is decoded: a first walk of the node tree adds up
//! the vertices and triangles every drawn primitive will produce, from the accessors' declared
//! counts, and fails if that exceeds the [`MeshLimits`]; only then are buffers read and
//! primitives decoded (once per mesh, however many nodes draw it).
//!
//! The `gltf` crate splits GLB containers ([`Glb`](::gltf::Glb)), deserialises the JSON and
//! says where each buffer lives ([`Source`](::gltf::buffer::Source)). Its validation is not run
//! (it indexes arrays unchecked and can panic on bad indices), so every index and byte range is
//! checked here. Nor are its `import` functions used: they read every buffer and image whole,
//! from any path (absolute or `../` included) and before any count is known, so limits could
//! not be enforced before allocation. Instead a small resolver of our own fetches only the
//! buffers the drawn primitives use: base64 `data:` URIs (decoded here: the crate's decoder is
//! private to `import`), or files given by a relative URI (percent-decoded by the
//! `percent-encoding` crate) inside the glTF file's directory (no
//! absolute paths, no `..`, no symlink out of it; regular files only), reading at most the
//! buffer's `byteLength` after checking the file holds that many, and at most
//! [`MeshLimits::max_data_bytes`] in all.
//! Images are never opened: only geometry is read.
//!
//! `extras` may be of any JSON type anywhere, as the specification allows: the crate's
//! `extras` feature keeps them as raw JSON (they are never looked at); without it the crate
//! typed them as an empty object and refused `"extras": 5`.

use std::borrow::Cow;
use std::io::Read;
use std::path::{Component, Path, PathBuf};

use ::gltf::json;
use glam::{DMat4, DQuat, DVec3, Vec3};
use json::accessor::{ComponentType, Type};
use json::mesh::{Mode, Semantic};
use json::validation::Checked;

use super::{is_finite, open_regular_file, MeshLimits, RAISE_HINT};
use crate::error::{Error, Result};
use crate::scene::mesh::Mesh;

#[cfg(test)]
const GLB_MAGIC: &[u8; 4] = b"glTF";
#[cfg(test)]
const CHUNK_JSON: u32 = 0x4E4F_534A;
#[cfg(test)]
const CHUNK_BIN: u32 = 0x004E_4942;

/// Parses glTF bytes. `glb` is what the extension says; the content's magic decides.
pub(crate) fn parse(path: &Path, bytes: &[u8], glb: bool, limits: &MeshLimits) -> Result<Mesh> {
    let (json_bytes, bin) =
        if bytes.starts_with(b"glTF") || glb { split_glb(path, bytes)? } else { (Cow::Borrowed(bytes), None) };
    let root = json::Root::from_slice(&json_bytes).map_err(|e| {
        let location = (e.line() > 0).then(|| format!("JSON line {} column {}", e.line(), e.column()));
        Error::input(path, location, format!("invalid glTF JSON: {e}"))
    })?;
    if !root.asset.version.starts_with("2.") {
        return Err(Error::input(
            path,
            Some("asset.version".into()),
            format!("glTF version {} is not supported (only 2.x)", root.asset.version),
        ));
    }
    if !root.extensions_required.is_empty() {
        return Err(Error::input(
            path,
            Some("extensionsRequired".into()),
            format!("requires unsupported extensions: {}", root.extensions_required.join(", ")),
        ));
    }
    let document = ::gltf::Document::from_json_without_validation(root);
    let mut loader = Loader {
        path,
        document: &document,
        root: document.as_json(),
        bin: bin.as_deref(),
        limits,
        buffers: vec![None; document.as_json().buffers.len()],
        external_bytes: 0,
        decoded: Vec::new(),
        counts: vec![None; document.as_json().meshes.len()],
    };
    loader.decoded.resize_with(document.as_json().meshes.len(), || None);
    loader.load()
}

/// A GLB chunk (borrowed from the file).
type GlbChunk<'a> = Cow<'a, [u8]>;

/// What [`Loader::walk`] calls per drawn mesh instance: (loader, mesh, world matrix, node).
type Visit<'v, 'a> = dyn FnMut(&mut Loader<'a>, usize, DMat4, Option<usize>) -> Result<()> + 'v;

/// Splits a GLB container into its JSON chunk and optional BIN chunk, with [`::gltf::Glb`].
/// The header is checked first: the crate subtracts the 12-byte header from the declared
/// length unchecked, and splits the chunks of the whole slice rather than of that length.
fn split_glb<'a>(path: &Path, bytes: &'a [u8]) -> Result<(Cow<'a, [u8]>, Option<GlbChunk<'a>>)> {
    use ::gltf::binary::Error as GlbError;
    let err = |at: usize, message: String| Error::input(path, Some(format!("byte {at}")), message);
    let u32_at = |at: usize| bytes.get(at..at + 4).and_then(|b| b.try_into().ok()).map(u32::from_le_bytes);
    if bytes.len() < 12 {
        return Err(err(0, format!("too short for a GLB header ({} bytes, needs 12)", bytes.len())));
    }
    if !bytes.starts_with(b"glTF") {
        return Err(err(0, "not a GLB file (it does not start with `glTF`)".into()));
    }
    let version = u32_at(4).unwrap_or(0);
    if version != 2 {
        return Err(err(4, format!("GLB version {version} is not supported (only 2)")));
    }
    let length = u32_at(8).unwrap_or(0) as usize;
    if length > bytes.len() {
        return Err(err(8, format!("GLB header says {length} bytes but the file has {} (truncated?)", bytes.len())));
    }
    if length < 12 + 8 {
        return Err(err(8, format!("GLB header says {length} bytes: too short to hold a JSON chunk (no JSON chunk)")));
    }
    let glb = ::gltf::Glb::from_slice(bytes.get(..length).unwrap_or_default()).map_err(|e| match e {
        ::gltf::Error::Binary(GlbError::ChunkLength { ty, length, length_read }) => err(
            12,
            format!("GLB {ty:?} chunk of {length} bytes runs past the end of the file ({length_read} bytes left)"),
        ),
        ::gltf::Error::Binary(GlbError::ChunkType(::gltf::binary::ChunkType::Bin)) => {
            err(12, "the first GLB chunk is not JSON".into())
        }
        ::gltf::Error::Binary(GlbError::ChunkType(::gltf::binary::ChunkType::Json)) => {
            err(12, "the second GLB chunk is JSON again (expected BIN)".into())
        }
        ::gltf::Error::Binary(GlbError::UnknownChunkType(ty)) => err(
            12,
            format!("unknown GLB chunk type {:?} (only JSON and BIN chunks are read)", String::from_utf8_lossy(&ty)),
        ),
        other => err(12, format!("malformed GLB container: {other}")),
    })?;
    Ok((glb.json, glb.bin))
}

/// A decoded primitive in mesh space.
struct Primitive {
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
}

struct Loader<'a> {
    path: &'a Path,
    document: &'a ::gltf::Document,
    root: &'a json::Root,
    bin: Option<&'a [u8]>,
    limits: &'a MeshLimits,
    /// Buffer contents, loaded on first use.
    buffers: Vec<Option<Cow<'a, [u8]>>>,
    /// Bytes read from external buffer files so far.
    external_bytes: u64,
    /// Decoded primitives per mesh, decoded on first use (meshes may be instanced).
    decoded: Vec<Option<std::rc::Rc<Vec<Primitive>>>>,
    /// (vertices, triangles) per mesh, from the accessors' declared counts.
    counts: Vec<Option<(u64, u64)>>,
}

/// The totals of the counting walk.
#[derive(Default)]
struct Totals {
    vertices: u64,
    triangles: u64,
}

impl<'a> Loader<'a> {
    fn err(&self, location: impl Into<String>, message: impl Into<String>) -> Error {
        Error::input(self.path, Some(location.into()), message)
    }

    /// Walks the drawn nodes twice: first counting what they produce (nothing is decoded), then,
    /// within the limits, emitting it.
    fn load(&mut self) -> Result<Mesh> {
        let mut totals = Totals::default();
        self.walk(&mut |loader, m, _world, node| loader.count(m, node, &mut totals))?;
        // Both are within the limits, hence below 2^32.
        let mut out = Mesh {
            positions: Vec::with_capacity(totals.vertices as usize),
            triangles: Vec::with_capacity(totals.triangles as usize),
        };
        self.walk(&mut |loader, m, world, _node| loader.emit(m, world, &mut out))?;
        Ok(out)
    }

    /// Calls `visit(self, mesh, world matrix, node)` for every drawn mesh instance (`node` is
    /// `None` when the file has no nodes and meshes are drawn as they are).
    fn walk(&mut self, visit: &mut Visit<'_, 'a>) -> Result<()> {
        let root = self.root;
        let scene = root.scene.map(|s| s.value()).or(if root.scenes.is_empty() { None } else { Some(0) });
        let roots: Vec<usize> = match scene {
            Some(s) => {
                let scene = root.scenes.get(s).ok_or_else(|| self.err("scene", format!("scene {s} does not exist")))?;
                scene.nodes.iter().map(|n| n.value()).collect()
            }
            None if root.nodes.is_empty() => {
                // No node tree at all: every mesh, as is.
                for m in 0..root.meshes.len() {
                    visit(self, m, DMat4::IDENTITY, None)?;
                }
                return Ok(());
            }
            None => {
                let mut is_child = vec![false; root.nodes.len()];
                for node in &root.nodes {
                    for child in node.children.iter().flatten() {
                        if let Some(c) = is_child.get_mut(child.value()) {
                            *c = true;
                        }
                    }
                }
                (0..root.nodes.len()).filter(|&n| !is_child[n]).collect()
            }
        };
        let mut visited = vec![false; root.nodes.len()];
        // Depth-first with an explicit stack of (node, its world matrix, next child to visit): a
        // long node chain cannot overflow the call stack, and a node with a million children
        // takes one entry, not a million.
        let mut stack: Vec<(usize, DMat4, usize)> = Vec::new();
        let mut enter = |loader: &mut Self, n: usize, parent: DMat4, referrer: Option<usize>| -> Result<DMat4> {
            let referrer = || referrer.map_or("scene nodes".to_string(), |p| format!("node {p} children"));
            let node = root.nodes.get(n).ok_or_else(|| loader.err(referrer(), format!("node {n} does not exist")))?;
            if std::mem::replace(&mut visited[n], true) {
                return Err(
                    loader.err(referrer(), format!("node {n} is reached twice (the node hierarchy must be a tree)"))
                );
            }
            let world = parent * loader.local_transform(n, node)?;
            if let Some(mesh) = node.mesh {
                let m = mesh.value();
                if m >= root.meshes.len() {
                    return Err(loader.err(format!("node {n}"), format!("mesh {m} does not exist")));
                }
                visit(loader, m, world, Some(n))?;
            }
            Ok(world)
        };
        for r in roots {
            let world = enter(self, r, DMat4::IDENTITY, None)?;
            stack.push((r, world, 0));
            while let Some((n, world, next)) = stack.last_mut() {
                let (n, world) = (*n, *world);
                let children = root.nodes.get(n).and_then(|node| node.children.as_deref()).unwrap_or_default();
                match children.get(*next) {
                    Some(child) => {
                        *next += 1;
                        let child_world = enter(self, child.value(), world, Some(n))?;
                        stack.push((child.value(), child_world, 0));
                    }
                    None => {
                        stack.pop();
                    }
                }
            }
        }
        Ok(())
    }

    fn local_transform(&self, n: usize, node: &json::scene::Node) -> Result<DMat4> {
        if let Some(m) = node.matrix {
            return Ok(DMat4::from_cols_array(&m.map(f64::from)));
        }
        let t = node.translation.map_or(DVec3::ZERO, |t| DVec3::from(t.map(f64::from)));
        let s = node.scale.map_or(DVec3::ONE, |s| DVec3::from(s.map(f64::from)));
        let r = match node.rotation {
            Some(json::scene::UnitQuaternion([x, y, z, w])) => {
                let q = DQuat::from_xyzw(x.into(), y.into(), z.into(), w.into());
                let len = q.length();
                if !(len.is_finite() && len > 0.0) {
                    return Err(self.err(format!("node {n}"), "rotation is not a valid quaternion"));
                }
                q / len
            }
            None => DQuat::IDENTITY,
        };
        Ok(DMat4::from_scale_rotation_translation(s, r, t))
    }

    /// Adds mesh `m`'s declared vertices and triangles to `totals`; fails past the limits.
    fn count(&mut self, m: usize, node: Option<usize>, totals: &mut Totals) -> Result<()> {
        let (vertices, triangles) = match self.counts.get(m).copied().flatten() {
            Some(c) => c,
            None => {
                let c = self.declared_counts(m)?;
                self.counts[m] = Some(c);
                c
            }
        };
        totals.vertices = totals.vertices.saturating_add(vertices);
        totals.triangles = totals.triangles.saturating_add(triangles);
        let location = || Some(node.map_or(format!("mesh {m}"), |n| format!("node {n} (mesh {m})")));
        let what = |n: u64, kind: &str| {
            format!(
                "the drawn meshes have at least {n} {kind} (counted from the accessors before decoding; \
                 instances count once per node)"
            )
        };
        if totals.triangles > self.limits.max_triangles as u64 {
            return Err(self.limits.too_many_triangles(self.path, location(), &what(totals.triangles, "triangles")));
        }
        if totals.vertices > self.limits.max_vertices() as u64 {
            return Err(self.limits.too_many_vertices(self.path, location(), &what(totals.vertices, "vertices")));
        }
        Ok(())
    }

    /// The vertices and triangles mesh `m` declares, without reading any buffer. Also checks
    /// the primitive modes and that the accessors exist.
    fn declared_counts(&self, m: usize) -> Result<(u64, u64)> {
        let mesh = self.root.meshes.get(m).ok_or_else(|| self.err("meshes", format!("mesh {m} does not exist")))?;
        let (mut vertices, mut triangles) = (0u64, 0u64);
        for (k, primitive) in mesh.primitives.iter().enumerate() {
            let at = format!("mesh {m} primitive {k}");
            let (position, indices) = self.primitive_accessors(&at, primitive)?;
            let count = |a: usize| {
                self.root
                    .accessors
                    .get(a)
                    .map(|a| a.count.0)
                    .ok_or_else(|| self.err(format!("accessor {a}"), format!("accessor {a} does not exist")))
            };
            let v = count(position)?;
            vertices = vertices.saturating_add(v);
            triangles = triangles.saturating_add(match indices {
                Some(i) => count(i)? / 3,
                None => v / 3,
            });
        }
        Ok((vertices, triangles))
    }

    /// Checks a primitive's mode; returns its POSITION and indices accessors.
    fn primitive_accessors(&self, at: &str, primitive: &json::mesh::Primitive) -> Result<(usize, Option<usize>)> {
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
    fn emit(&mut self, m: usize, world: DMat4, out: &mut Mesh) -> Result<()> {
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

    /// The contents of buffer `b`, cut to its byteLength.
    fn buffer(&mut self, b: usize) -> Result<&[u8]> {
        let at = format!("buffer {b}");
        let buffer =
            self.document.buffers().nth(b).ok_or_else(|| self.err(at.clone(), format!("buffer {b} does not exist")))?;
        if self.buffers.get(b).is_some_and(|slot| slot.is_none()) {
            let length = buffer.length();
            let data: Cow<'a, [u8]> = match buffer.source() {
                ::gltf::buffer::Source::Bin => Cow::Borrowed(self.bin.ok_or_else(|| {
                    self.err(at.clone(), "missing buffer: it has no uri and the file has no GLB binary chunk")
                })?),
                ::gltf::buffer::Source::Uri(uri) => Cow::Owned(self.fetch(&at, uri, length)?),
            };
            if data.len() < length {
                return Err(self.err(
                    at,
                    format!("buffer holds {} bytes, fewer than its byteLength {length} (truncated?)", data.len()),
                ));
            }
            let data = match data {
                Cow::Borrowed(d) => Cow::Borrowed(d.get(..length).unwrap_or_default()),
                Cow::Owned(mut d) => {
                    d.truncate(length);
                    Cow::Owned(d)
                }
            };
            if let Some(slot) = self.buffers.get_mut(b) {
                *slot = Some(data);
            }
        }
        Ok(self.buffers.get(b).and_then(|slot| slot.as_deref()).unwrap_or_default())
    }

    /// Reads a buffer URI of `length` (the byteLength) bytes: a base64 `data:` URI, or a file
    /// inside the glTF file's directory (see [`Loader::buffer_file`]).
    fn fetch(&mut self, at: &str, uri: &str, length: usize) -> Result<Vec<u8>> {
        if let Some(rest) = uri.strip_prefix("data:") {
            let (header, payload) =
                rest.split_once(',').ok_or_else(|| self.err(at, "malformed data URI (no comma)"))?;
            if !header.ends_with(";base64") {
                return Err(self.err(at, "data URI is not base64 (only base64 data URIs are supported)"));
            }
            // Bounded by the file itself: 3 bytes per 4 characters of the URI.
            return decode_base64(payload).ok_or_else(|| self.err(at, "data URI holds invalid base64"));
        }
        let file = self.buffer_file(at, uri)?;
        let budget = self.limits.max_data_bytes();
        let length = length as u64;
        if self.external_bytes.saturating_add(length) > budget {
            return Err(self.err(
                at,
                format!(
                    "buffer `{uri}` has a byteLength of {length} bytes; with the buffers read before it, that is \
                     more than the {budget} bytes of external buffers a mesh within the triangle budget may read \
                     (128 bytes per triangle plus 1 MiB; {RAISE_HINT})"
                ),
            ));
        }
        let path = self.path;
        let missing = |e: String| {
            Error::input(path, Some(at.to_string()), format!("missing buffer: cannot read `{}`: {e}", file.display()))
        };
        let (handle, size) = open_regular_file(&file).map_err(missing)?;
        if size < length {
            return Err(self.err(
                at,
                format!(
                    "buffer file `{}` holds {size} bytes, fewer than its byteLength {length} (truncated?)",
                    file.display()
                ),
            ));
        }
        self.external_bytes += length;
        // At most byteLength bytes, whatever the file's size (it may also grow meanwhile).
        let mut data = Vec::with_capacity(usize::try_from(length).unwrap_or(0));
        handle.take(length).read_to_end(&mut data).map_err(|e| missing(e.to_string()))?;
        Ok(data)
    }

    /// The file a buffer URI names. Only a relative path inside the glTF file's directory is
    /// accepted: after percent-decoding, no scheme (`file:`, `http:`), no absolute path or
    /// drive, no `..` component, and the file, symlinks resolved, must lie inside that
    /// directory. A `.gltf` from elsewhere must not make us read `/dev/zero`, `/etc/shadow` or
    /// `../../secret`.
    fn buffer_file(&self, at: &str, uri: &str) -> Result<PathBuf> {
        let refuse = |why: &str| {
            self.err(
                at,
                format!(
                    "buffer URI `{uri}` {why}; only relative paths inside the glTF file's directory (or base64 \
                     data URIs) are accepted"
                ),
            )
        };
        let scheme = uri.split_once(':').map(|(s, _)| s).filter(|s| {
            s.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
                && s.chars().all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
        });
        if scheme.is_some() {
            return Err(refuse("has a URI scheme or drive letter"));
        }
        let relative = percent_encoding::percent_decode_str(uri)
            .decode_utf8()
            .map_err(|_| refuse("is not valid UTF-8 once percent-decoded"))?
            .into_owned();
        if relative.is_empty() {
            return Err(refuse("is empty"));
        }
        if relative.starts_with(['/', '\\']) || Path::new(&relative).has_root() || Path::new(&relative).is_absolute() {
            return Err(refuse("is an absolute path"));
        }
        if relative.split(['/', '\\']).any(|c| c == "..")
            || Path::new(&relative).components().any(|c| !matches!(c, Component::Normal(_) | Component::CurDir))
        {
            return Err(refuse("has a `..` component"));
        }
        let dir = match self.path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let file = dir.join(&relative);
        // Symlinks: the file must resolve inside the (resolved) directory. A file that does
        // not exist is reported as missing when it is opened.
        if let (Ok(real_dir), Ok(real_file)) = (dir.canonicalize(), file.canonicalize()) {
            if !real_file.starts_with(&real_dir) {
                return Err(refuse(&format!("resolves to `{}`, outside the directory", real_file.display())));
            }
        }
        Ok(file)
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

/// Decodes standard or URL-safe base64, with or without `=` padding.
fn decode_base64(s: &str) -> Option<Vec<u8>> {
    let s = s.trim_end_matches('=');
    let mut out = Vec::with_capacity(s.len() / 4 * 3 + 3);
    let (mut acc, mut bits) = (0u32, 0u32);
    for c in s.bytes() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            _ => return None,
        };
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    // A single leftover character (6 bits) cannot encode a byte.
    (bits < 6).then_some(out)
}

/// How the test writer stores the buffer.
#[cfg(test)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum TestLayout {
    /// `.gltf` + `.bin` next to it (named `bin_name`); positions interleaved with a dummy normal
    /// (byteStride 24, accessor byteOffset 12, bufferView byteOffset 4), `u32` indices.
    External,
    /// `.gltf` with a base64 `data:` URI; packed positions, `u16` indices where they fit.
    DataUri,
    /// `.glb`; packed positions, `u32` indices split over two primitives sharing the positions.
    Glb,
}

/// Test-only glTF writer: returns the main file and, for [`TestLayout::External`], the `.bin`.
#[cfg(test)]
pub(crate) fn write_test_gltf(mesh: &Mesh, layout: TestLayout, bin_name: &str) -> (Vec<u8>, Vec<u8>) {
    let n = mesh.positions.len();
    let t = mesh.triangles.len();
    let put3 = |out: &mut Vec<u8>, p: Vec3| p.to_array().iter().for_each(|c| out.extend_from_slice(&c.to_le_bytes()));
    let mut bin = Vec::new();
    let (pos_view, pos_offset) = match layout {
        TestLayout::External => {
            bin.extend_from_slice(&[0xEE; 4]);
            for &p in &mesh.positions {
                put3(&mut bin, Vec3::new(0.0, 0.0, 1.0));
                put3(&mut bin, p);
            }
            (format!(r#"{{"buffer":0,"byteOffset":4,"byteLength":{},"byteStride":24}}"#, 24 * n), 12)
        }
        _ => {
            mesh.positions.iter().for_each(|&p| put3(&mut bin, p));
            (format!(r#"{{"buffer":0,"byteLength":{}}}"#, 12 * n), 0)
        }
    };
    let small = layout == TestLayout::DataUri && n <= 65536;
    let index_start = bin.len();
    for tri in &mesh.triangles {
        for &i in tri {
            if small {
                bin.extend_from_slice(&(i as u16).to_le_bytes());
            } else {
                bin.extend_from_slice(&i.to_le_bytes());
            }
        }
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let (lo, hi) = mesh.bounds();
    let index_type = if small { 5123 } else { 5125 };
    let index_size = if small { 2 } else { 4 };
    let index_view = format!(r#"{{"buffer":0,"byteOffset":{index_start},"byteLength":{}}}"#, index_size * 3 * t);
    let first = if layout == TestLayout::Glb { t / 2 } else { t };
    let accessors = format!(
        r#"[{{"bufferView":0,"byteOffset":{pos_offset},"componentType":5126,"count":{n},"type":"VEC3","min":[{},{},{}],"max":[{},{},{}]}},
            {{"bufferView":1,"componentType":{index_type},"count":{},"type":"SCALAR"}},
            {{"bufferView":1,"byteOffset":{},"componentType":{index_type},"count":{},"type":"SCALAR"}}]"#,
        lo.x,
        lo.y,
        lo.z,
        hi.x,
        hi.y,
        hi.z,
        3 * first,
        index_size * 3 * first,
        3 * (t - first)
    );
    let primitives = if layout == TestLayout::Glb {
        r#"[{"attributes":{"POSITION":0},"indices":1},{"attributes":{"POSITION":0},"indices":2,"mode":4}]"#
    } else {
        r#"[{"attributes":{"POSITION":0,"_CUSTOM":0},"indices":1}]"#
    };
    let uri = match layout {
        TestLayout::External => format!(r#","uri":"{bin_name}""#),
        TestLayout::DataUri => format!(r#","uri":"data:application/octet-stream;base64,{}""#, test_base64(&bin, true)),
        TestLayout::Glb => String::new(),
    };
    // Scene 0 (the default) holds node 0, whose child node 1 carries the mesh with identity
    // transforms; node 2 (in scene 1, not shown) would move a copy far away.
    let json = format!(
        r#"{{"asset":{{"version":"2.0","generator":"crepuscular test"}},"scene":0,
            "scenes":[{{"nodes":[0]}},{{"nodes":[2]}}],
            "nodes":[{{"children":[1],"translation":[0,0,0]}},{{"mesh":0,"matrix":[1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1]}},
                     {{"mesh":0,"translation":[100,0,0]}}],
            "meshes":[{{"primitives":{primitives}}}],
            "accessors":{accessors},
            "bufferViews":[{pos_view},{index_view}],
            "buffers":[{{"byteLength":{}{uri}}}]}}"#,
        bin.len()
    );
    match layout {
        TestLayout::External => (json.into_bytes(), bin),
        TestLayout::DataUri => (json.into_bytes(), Vec::new()),
        TestLayout::Glb => (glb(json.as_bytes(), &bin), Vec::new()),
    }
}

/// Test-only base64 encoder (standard alphabet), optionally `=`-padded.
#[cfg(test)]
pub(crate) fn test_base64(bytes: &[u8], pad: bool) -> String {
    const ABC: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for chunk in bytes.chunks(3) {
        let v = chunk.iter().enumerate().fold(0u32, |v, (k, &b)| v | (u32::from(b) << (16 - 8 * k)));
        for k in 0..=chunk.len() {
            s.push(ABC[((v >> (18 - 6 * k)) & 63) as usize] as char);
        }
    }
    while pad && !s.len().is_multiple_of(4) {
        s.push('=');
    }
    s
}

/// Test-only GLB container writer (JSON padded with spaces, BIN with zeros).
#[cfg(test)]
pub(crate) fn glb(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let pad = |n: usize| n.div_ceil(4) * 4;
    let (jl, bl) = (pad(json.len()), pad(bin.len()));
    let total = 12 + 8 + jl + if bin.is_empty() { 0 } else { 8 + bl };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(GLB_MAGIC);
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(jl as u32).to_le_bytes());
    out.extend_from_slice(&CHUNK_JSON.to_le_bytes());
    out.extend_from_slice(json);
    out.resize(20 + jl, b' ');
    if !bin.is_empty() {
        out.extend_from_slice(&(bl as u32).to_le_bytes());
        out.extend_from_slice(&CHUNK_BIN.to_le_bytes());
        out.extend_from_slice(bin);
        out.resize(total, 0);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::load_mesh_from_bytes;
    use super::super::test_util::*;
    use super::*;

    /// A glTF with the tetrahedron in a data URI (packed f32 positions, u8 indices) and the
    /// given `nodes`/`scenes` JSON.
    fn tetra_gltf(nodes_and_scenes: &str) -> String {
        let mesh = tetrahedron();
        let mut bin = Vec::new();
        mesh.positions.iter().for_each(|p| p.to_array().iter().for_each(|c| bin.extend_from_slice(&c.to_le_bytes())));
        mesh.triangles.iter().flatten().for_each(|&i| bin.push(i as u8));
        // Unpadded, to check the decoder accepts that too.
        let b64 = test_base64(&bin, false);
        format!(
            r#"{{"asset":{{"version":"2.0"}},{nodes_and_scenes}
                "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],
                "accessors":[{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,1]}},
                             {{"bufferView":1,"componentType":5121,"count":12,"type":"SCALAR"}}],
                "bufferViews":[{{"buffer":0,"byteLength":48}},{{"buffer":0,"byteOffset":48,"byteLength":12}}],
                "buffers":[{{"byteLength":60,"uri":"data:application/octet-stream;base64,{b64}"}}]}}"#
        )
    }

    fn load(name: &str, bytes: &[u8]) -> Result<Mesh> {
        load_mesh_from_bytes(Path::new(name), bytes)
    }

    fn transformed(mesh: &Mesh, f: impl Fn(Vec3) -> Vec3, mirror: bool) -> Mesh {
        Mesh {
            positions: mesh.positions.iter().map(|&p| f(p)).collect(),
            triangles: mesh.triangles.iter().map(|&[a, b, c]| if mirror { [a, c, b] } else { [a, b, c] }).collect(),
        }
    }

    #[test]
    fn base64_decodes() {
        // RFC 4648 test vectors, padded and unpadded.
        assert_eq!(decode_base64("Zm9vYmFy").unwrap(), b"foobar");
        assert_eq!(decode_base64("Zm9vYg==").unwrap(), b"foob");
        assert_eq!(decode_base64("Zm9vYmE").unwrap(), b"fooba");
        assert_eq!(decode_base64("").unwrap(), b"");
        // One leftover character can't be a byte; `*` isn't base64.
        assert!(decode_base64("Zm9vY").is_none());
        assert!(decode_base64("Zm9*").is_none());
    }

    #[test]
    fn node_transforms_compose_and_mirrors_keep_winding() {
        // Node 0 translates by (1,2,3) and has children 1 (scale 2) and 2 (mirror in x). Node 3
        // is a second root (by `matrix`); with no scenes in the file, all root nodes are drawn.
        let text = tetra_gltf(
            r#""nodes":[{"translation":[1,2,3],"children":[1,2]},{"mesh":0,"scale":[2,2,2]},
                        {"mesh":0,"scale":[-1,1,1]},{"mesh":0,"matrix":[1,0,0,0,0,1,0,0,0,0,1,0,0,0,-4,1]}],"#,
        );
        let m = load("t.gltf", text.as_bytes()).unwrap();
        let tet = tetrahedron();
        let mut expected = transformed(&tet, |p| 2.0 * p + Vec3::new(1.0, 2.0, 3.0), false);
        let mirrored = transformed(&tet, |p| Vec3::new(-p.x, p.y, p.z) + Vec3::new(1.0, 2.0, 3.0), true);
        let moved = transformed(&tet, |p| p + Vec3::new(0.0, 0.0, -4.0), false);
        for extra in [mirrored, moved] {
            let base = expected.positions.len() as u32;
            expected.positions.extend(extra.positions);
            expected.triangles.extend(extra.triangles.iter().map(|t| t.map(|i| i + base)));
        }
        // Scales by 2, unit translations and sign flips are exact in f32 and f64, so the
        // triangle sets match exactly, including the flipped winding of the mirrored copy.
        assert_eq!(canonical(&m), canonical(&expected));
        // Every copy is outward: volumes 8/6 (scaled by 2, so 2^3 * 1/6), 1/6 and 1/6.
        assert!((signed_volume(&m) - 10.0 / 6.0).abs() < 1e-9, "{}", signed_volume(&m));
    }

    #[test]
    fn rotation_and_default_scene() {
        // Scene 1 is the default: node 1, rotated 90 degrees about +y (x -> -z, z -> x).
        let h = std::f32::consts::FRAC_1_SQRT_2;
        let text = tetra_gltf(&format!(
            r#""scene":1,"scenes":[{{"nodes":[0]}},{{"nodes":[1]}}],
               "nodes":[{{"mesh":0,"translation":[50,0,0]}},{{"mesh":0,"rotation":[0,{h},0,{h}]}}],"#
        ));
        let m = load("r.gltf", text.as_bytes()).unwrap();
        // Only scene 1's copy: scene 0's node is not drawn.
        assert_eq!(m.triangles.len(), 4);
        let expected = transformed(&tetrahedron(), |p| Vec3::new(p.z, p.y, -p.x), false);
        // The quaternion is rounded to f32 (1/sqrt 2 to ~6e-8 relative), so positions are off by
        // about 1e-7: compare triangle by triangle with a 1e-6 tolerance. Welding keeps the
        // tetrahedron's vertex order, so triangles correspond one to one.
        for (got, want) in m.triangle_positions().zip(expected.triangle_positions()) {
            for (g, w) in got.iter().zip(&want) {
                assert!((*g - *w).length() < 1e-6, "{g} vs {w}");
            }
        }
        // A rotation keeps orientation: volume stays +1/6 (up to the same rounding).
        assert!((signed_volume(&m) - 1.0 / 6.0).abs() < 1e-6);
    }

    #[test]
    fn extras_of_any_json_type_are_accepted_anywhere() {
        // glTF 2.0 (glTFProperty.schema.json): `extras` is application-specific data of any JSON
        // type. Each kind of value, on the root, the asset, a scene, a node, a mesh, a primitive,
        // an accessor, a buffer view and a buffer, must load the same tetrahedron.
        let values = ["5", "-1.5e3", r#""text""#, "true", "null", r#"[1, [2], {"a": 3}]"#, r#"{"k": [null]}"#];
        for value in values {
            let text = tetra_gltf(&format!(
                r#""extras":{value},"scene":0,"scenes":[{{"nodes":[0],"extras":{value}}}],
                   "nodes":[{{"mesh":0,"extras":{value}}}],"#
            ))
            .replace(r#""version":"2.0""#, &format!(r#""version":"2.0","extras":{value}"#))
            .replace(r#""primitives":[{"#, &format!(r#""extras":{value},"primitives":[{{"extras":{value},"#))
            .replace(r#""count":4,"#, &format!(r#""count":4,"extras":{value},"#))
            .replace(r#""byteLength":48}"#, &format!(r#""byteLength":48,"extras":{value}}}"#))
            .replace(r#""byteLength":60,"#, &format!(r#""byteLength":60,"extras":{value},"#));
            assert_eq!(text.matches("extras").count(), 9, "{text}");
            let m = load("x.gltf", text.as_bytes()).unwrap_or_else(|e| panic!("extras {value}: {e}"));
            // The extras change nothing: the tetrahedron, exactly (no transform).
            assert_eq!(canonical(&m), canonical(&tetrahedron()), "extras {value}");
        }
    }

    #[test]
    fn meshes_without_nodes_are_drawn_untransformed() {
        let m = load("n.gltf", tetra_gltf("").as_bytes()).unwrap();
        // No scenes, no nodes: the one mesh, as stored.
        assert_eq!(canonical(&m), canonical(&tetrahedron()));
    }

    #[test]
    fn errors() {
        let good = tetra_gltf(r#""nodes":[{"mesh":0}],"#);
        let cases: Vec<(String, &[&str])> = vec![
            (String::new(), &["invalid glTF JSON"]),
            (good.replace(r#""version":"2.0""#, r#""version":"1.0""#), &["version 1.0"]),
            (good.replace(r#""count":12"#, r#""count":15"#), &["accessor 1", "out of range"]),
            (good.replace(r#""count":4"#, r#""count":5"#), &["accessor 0", "out of range"]),
            (good.replace(r#""POSITION":0"#, r#""POSITION":7"#), &["accessor 7 does not exist"]),
            (good.replace(r#""mesh":0"#, r#""mesh":3"#), &["node 0", "mesh 3 does not exist"]),
            (good.replace(r#""byteLength":60"#, r#""byteLength":64"#), &["buffer 0", "fewer than its byteLength"]),
            (
                good.replace(r#""byteOffset":48,"byteLength":12"#, r#""byteOffset":58,"byteLength":12"#),
                &["bufferView 1", "out of range"],
            ),
            (
                good.replace(
                    r#","uri":"data:application/octet-stream;base64,"#,
                    r#","uri":"data:application/octet-stream;base64,!"#,
                ),
                &["invalid base64"],
            ),
            (
                good.replace(r#""uri":"data:"#, r#""uri":"nothere.bin","x":""#),
                &["buffer 0", "missing buffer", "nothere.bin"],
            ),
            (good.replace(r#","uri":"#, r#","x":"#), &["missing buffer", "no GLB binary chunk"]),
            (good.replace(r#""indices":1"#, r#""indices":1,"mode":1"#), &["mesh 0 primitive 0", "mode Lines"]),
            (
                good.replace(
                    r#""nodes":[{"mesh":0}]"#,
                    r#""scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0,"children":[0]}]"#,
                ),
                &["node 0 children", "reached twice"],
            ),
            (
                good.replace(r#""nodes":[{"mesh":0}]"#, r#""nodes":[{"children":[5]}]"#),
                &["node 0 children", "node 5 does not exist"],
            ),
            (good.replace(r#""componentType":5126"#, r#""componentType":5123"#), &["accessor 0", "component type"]),
            (good.replace(r#""type":"VEC3""#, r#""type":"VEC2""#), &["accessor 0", "type must be Vec3"]),
            (
                good.replace(r#""asset""#, r#""extensionsRequired":["KHR_draco_mesh_compression"],"asset""#),
                &["KHR_draco_mesh_compression"],
            ),
            (good.replace(r#""nodes":[{"mesh":0}],"#, r#""scene":2,"scenes":[],"#), &["scene 2 does not exist"]),
            (good.replace(r#""count":12"#, r#""count":11"#), &["accessor 1", "not a multiple of 3"]),
        ];
        for (text, needles) in &cases {
            let msg = load("e.gltf", text.as_bytes()).expect_err(text).to_string();
            assert!(msg.contains("e.gltf"), "{msg}");
            for needle in *needles {
                assert!(msg.contains(needle), "`{msg}` lacks `{needle}`");
            }
        }
    }

    #[test]
    fn bad_values_in_buffers() {
        // NaN position, out-of-range index: built from the GLB writer so the bytes are at known
        // offsets (positions first in the BIN chunk, which starts at byte 20 + JSON + 8).
        let mesh = tetrahedron();
        let (glb_bytes, _) = write_test_gltf(&mesh, TestLayout::Glb, "");
        let json_len = u32::from_le_bytes(glb_bytes[12..16].try_into().unwrap()) as usize;
        let bin = 20 + json_len + 8;
        let mut nan = glb_bytes.clone();
        nan[bin + 4..bin + 8].copy_from_slice(&f32::NAN.to_le_bytes());
        let msg = load("v.glb", &nan).unwrap_err().to_string();
        assert!(msg.contains("accessor 0") && msg.contains("position 0 is not finite"), "{msg}");
        let mut index = glb_bytes.clone();
        let first_index = bin + 12 * mesh.positions.len();
        index[first_index..first_index + 4].copy_from_slice(&99u32.to_le_bytes());
        let msg = load("v.glb", &index).unwrap_err().to_string();
        assert!(msg.contains("accessor 1") && msg.contains("index 99") && msg.contains("4 vertices"), "{msg}");
    }

    #[test]
    fn glb_container_errors() {
        let cases: &[(&[u8], &str)] = &[
            (b"", "too short for a GLB header"),
            (b"glTF\x01\0\0\0\x0c\0\0\0", "GLB version 1"),
            (b"glTF\x02\0\0\0\x00\x01\0\0", "truncated"),
            (b"glTF\x02\0\0\0\x0c\0\0\0", "no JSON chunk"),
            (b"glTF\x02\0\0\0\x18\0\0\0\x10\0\0\0JSON{}  ", "runs past the end"),
            (b"glTF\x02\0\0\0\x18\0\0\0\x04\0\0\0BIN\0{}  ", "first GLB chunk is not JSON"),
            (b"GLTF\x02\0\0\0\x0c\0\0\0", "not a GLB file"),
            // A length field below the 12-byte header must not underflow anything.
            (b"glTF\x02\0\0\0\x01\0\0\0", "no JSON chunk"),
        ];
        for (bytes, needle) in cases {
            let msg = load("c.glb", bytes).unwrap_err().to_string();
            assert!(msg.contains("c.glb") && msg.contains(needle), "`{msg}` lacks `{needle}`");
        }
    }

    /// A GLB whose `nodes` nodes each draw one mesh of `primitives` primitives, all sharing one
    /// accessor of `triangles` triangles over the tetrahedron's 4 vertices (u8 indices): small
    /// files that expand to `nodes * primitives * triangles` triangles.
    fn amplified_glb(triangles: usize, primitives: usize, nodes: usize) -> Vec<u8> {
        let mesh = tetrahedron();
        let mut bin = Vec::new();
        mesh.positions.iter().for_each(|p| p.to_array().iter().for_each(|c| bin.extend_from_slice(&c.to_le_bytes())));
        bin.extend((0..triangles).flat_map(|t| mesh.triangles[t % 4]).map(|i| i as u8));
        let primitive = r#"{"attributes":{"POSITION":0},"indices":1}"#;
        let primitives = vec![primitive; primitives].join(",");
        let node_list = vec![r#"{"mesh":0}"#; nodes].join(",");
        let json = format!(
            r#"{{"asset":{{"version":"2.0"}},"nodes":[{node_list}],"meshes":[{{"primitives":[{primitives}]}}],
                "accessors":[{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3"}},
                             {{"bufferView":1,"componentType":5121,"count":{},"type":"SCALAR"}}],
                "bufferViews":[{{"buffer":0,"byteLength":48}},{{"buffer":0,"byteOffset":48,"byteLength":{}}}],
                "buffers":[{{"byteLength":{}}}]}}"#,
            3 * triangles,
            3 * triangles,
            bin.len()
        );
        glb(json.as_bytes(), &bin)
    }

    #[test]
    fn amplification_is_counted_before_decoding() {
        // The issue's files: 200 primitives or 3000 primitives sharing one 100k-triangle
        // accessor, or 2600 nodes drawing such a mesh: 20M, 300M and 260M triangles from files of
        // about 300 KB. The old decoder built them (3.1 GB for the first) before any limit
        // applied; now the counting walk refuses them against the default budget (2M) before a
        // byte of the buffer is decoded.
        for (primitives, nodes, total) in [(200, 1, 20_000_000u64), (3000, 1, 300_000_000), (1, 2600, 260_000_000)] {
            let bytes = amplified_glb(100_000, primitives, nodes);
            // A few hundred kilobytes (3000 primitives of JSON take the most, 430 KB).
            assert!(bytes.len() < 500_000, "{}", bytes.len());
            // 10 s: refusing takes milliseconds; building the meshes took minutes and gigabytes.
            let msg = within(10, move || load("amp.glb", &bytes)).unwrap_err().to_string();
            let budget = format!("triangle budget of {}", super::super::DEFAULT_MAX_TRIANGLES);
            assert!(msg.contains(&budget) && msg.contains("max_triangles"), "{msg}");
            // The walk stops at the instance that crosses the budget, naming it.
            let first_over = (super::super::DEFAULT_MAX_TRIANGLES as u64 / (100_000 * primitives as u64)) as usize;
            let at = if nodes > 1 { format!("node {first_over} (mesh 0)") } else { "node 0 (mesh 0)".to_string() };
            assert!(msg.contains(&at), "{msg} lacks {at} ({total} triangles)");
        }
        // Within the budget the same file loads: 2 primitives x 3 nodes x 1000 triangles.
        let m = load("amp.glb", &amplified_glb(1000, 2, 3)).unwrap();
        // All copies are identical (no transforms), and welding keeps duplicate triangles.
        assert_eq!(m.triangles.len(), 6000);
        // A smaller budget through the limits.
        let limits = MeshLimits::with_max_triangles(5999);
        let err =
            super::super::load_mesh_from_bytes_with_limits(Path::new("a.glb"), &amplified_glb(1000, 2, 3), &limits);
        assert!(err.unwrap_err().to_string().contains("at least 6000 triangles"));
    }

    /// A .gltf in a fresh directory whose buffer 0 (the tetrahedron, 60 bytes) has URI `uri`, and
    /// which has an image of URI `image`.
    fn gltf_with_uri(dir: &Path, uri: &str, image: &str) -> std::path::PathBuf {
        let text = tetra_gltf(r#""nodes":[{"mesh":0}],"#)
            .replace(r#""buffers":"#, &format!(r#""images":[{{"uri":"{image}"}}],"buffers":"#));
        let text = text.replacen(
            &text[text.find(r#""uri":"data:"#).unwrap()..text.rfind('"').unwrap() + 1],
            &format!(r#""uri":"{uri}""#),
            1,
        );
        let path = dir.join("model.gltf");
        std::fs::write(&path, text).unwrap();
        path
    }

    /// The tetrahedron's 60-byte buffer, as `tetra_gltf` stores it.
    fn tetra_bin() -> Vec<u8> {
        let mesh = tetrahedron();
        let mut bin = Vec::new();
        mesh.positions.iter().for_each(|p| p.to_array().iter().for_each(|c| bin.extend_from_slice(&c.to_le_bytes())));
        mesh.triangles.iter().flatten().for_each(|&i| bin.push(i as u8));
        bin
    }

    #[test]
    fn buffer_uris_stay_inside_the_directory() {
        let base = temp_dir("gltf-uris");
        let dir = base.join("model");
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        std::fs::write(base.join("outside.bin"), tetra_bin()).unwrap();
        std::fs::write(dir.join("sub").join("in side.bin"), tetra_bin()).unwrap();
        // Relative and inside, percent-encoded: loads.
        let ok = gltf_with_uri(&dir, "sub/in%20side.bin", "tex.png");
        assert_eq!(canonical(&super::super::load_mesh(&ok).unwrap()), canonical(&tetrahedron()));
        let outside = base.join("outside.bin").to_string_lossy().into_owned();
        let cases = [
            ("/dev/zero".to_string(), "absolute path"),
            (outside.clone(), "absolute path"),
            ("../outside.bin".to_string(), "`..` component"),
            ("sub/../../outside.bin".to_string(), "`..` component"),
            // Encoded dots are decoded first.
            ("%2E%2E/outside.bin".to_string(), "`..` component"),
            ("%2Fdev%2Fzero".to_string(), "absolute path"),
            (format!("file://{outside}"), "URI scheme"),
            ("C:/Windows/win.ini".to_string(), "URI scheme or drive letter"),
        ];
        for (uri, why) in cases {
            let path = gltf_with_uri(&dir, &uri, "tex.png");
            let msg = super::super::load_mesh(&path).unwrap_err().to_string();
            assert!(msg.contains("buffer 0") && msg.contains(why), "{uri}: {msg}");
            assert!(msg.contains("only relative paths inside the glTF file's directory"), "{msg}");
        }
        // A symlink inside the directory that points out of it.
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(base.join("outside.bin"), dir.join("link.bin")).unwrap();
            let msg = super::super::load_mesh(&gltf_with_uri(&dir, "link.bin", "tex.png")).unwrap_err().to_string();
            assert!(msg.contains("outside the directory"), "{msg}");
        }
        let _ = std::fs::remove_dir_all(&base);
    }

    #[test]
    fn buffer_files_are_read_up_to_their_byte_length() {
        let dir = temp_dir("gltf-buffer-files");
        // Longer than byteLength (60): only 60 bytes are read, and it loads.
        let mut long = tetra_bin();
        long.extend(vec![0xAB; 1 << 20]);
        std::fs::write(dir.join("long.bin"), long).unwrap();
        super::super::load_mesh(&gltf_with_uri(&dir, "long.bin", "tex.png")).unwrap();
        // Shorter: named as truncated, from the file's size.
        std::fs::write(dir.join("short.bin"), &tetra_bin()[..59]).unwrap();
        let msg = super::super::load_mesh(&gltf_with_uri(&dir, "short.bin", "tex.png")).unwrap_err().to_string();
        assert!(msg.contains("holds 59 bytes, fewer than its byteLength 60"), "{msg}");
        // A byteLength beyond the external-buffer allowance is refused before reading.
        let path = gltf_with_uri(&dir, "long.bin", "tex.png");
        let text = std::fs::read_to_string(&path).unwrap().replace(r#""byteLength":60,"#, r#""byteLength":2000000,"#);
        std::fs::write(&path, text).unwrap();
        // 4 triangles allow 128 x 4 + 1 MiB = 1049088 bytes of external buffers.
        let limits = MeshLimits::with_max_triangles(4);
        let msg = super::super::load_mesh_with_limits(&path, &limits).unwrap_err().to_string();
        assert!(msg.contains("2000000 bytes") && msg.contains("1049088") && msg.contains("max_triangles"), "{msg}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[cfg(unix)]
    #[test]
    fn special_files_as_buffers_are_refused_and_images_are_never_opened() {
        let dir = temp_dir("gltf-fifo");
        let fifo = dir.join("pipe.bin");
        assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
        std::os::unix::fs::symlink("/dev/zero", dir.join("zero.bin")).unwrap();
        // The symlink to /dev/zero is caught as leading out of the directory (before it is
        // opened); a device inside it would be "a character device" like the mesh files' test.
        for (uri, what) in [("pipe.bin", "is a FIFO"), ("zero.bin", "resolves to `/dev/zero`, outside the directory")] {
            let path = gltf_with_uri(&dir, uri, "tex.png");
            // 10 s: opening the FIFO blocked forever, /dev/zero was read until memory ran out.
            let msg = within(10, move || super::super::load_mesh(&path)).unwrap_err().to_string();
            assert!(msg.contains("buffer 0") && msg.contains(what), "{msg}");
        }
        // An image URI naming the FIFO: images are not read, so this loads (opening it would
        // block).
        std::fs::write(dir.join("good.bin"), tetra_bin()).unwrap();
        let path = gltf_with_uri(&dir, "good.bin", "pipe.bin");
        within(10, move || super::super::load_mesh(&path)).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn truncation_is_an_error() {
        let mut mesh = crate::scene::shapes::Shape::Box { size: Vec3::ONE }.mesh();
        mesh.weld();
        let dir = temp_dir("gltf-truncation");
        for layout in [TestLayout::External, TestLayout::DataUri, TestLayout::Glb] {
            let (main, bin) = write_test_gltf(&mesh, layout, "cut.bin");
            let name = if layout == TestLayout::Glb { "cut.glb" } else { "cut.gltf" };
            let path = dir.join(name);
            std::fs::write(dir.join("cut.bin"), &bin).unwrap();
            // The JSON ends in `}` and the GLB length is in its header: every strict prefix is
            // invalid.
            for cut in (0..main.len()).step_by(7).chain([main.len() - 1]) {
                let msg = load_mesh_from_bytes(&path, &main[..cut]).expect_err("truncated").to_string();
                assert!(msg.contains(name), "{msg}");
            }
            // The untruncated file loads.
            load_mesh_from_bytes(&path, &main).unwrap();
            if layout == TestLayout::External {
                // A truncated .bin is shorter than the buffer's byteLength.
                for cut in (0..bin.len()).step_by(7) {
                    std::fs::write(dir.join("cut.bin"), &bin[..cut]).unwrap();
                    let msg = load_mesh_from_bytes(&path, &main).expect_err("truncated bin").to_string();
                    assert!(msg.contains("fewer than its byteLength"), "{msg}");
                }
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
