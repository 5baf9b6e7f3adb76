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
//!
//! - [`nodes`]: the node tree: which nodes are drawn, their world matrices, and the counting walk
//!   that checks the limits before anything is decoded.
//! - [`primitives`]: a mesh's primitives decoded from their accessors (positions and triangles).
//! - [`buffers`]: the buffers the accessors read: the GLB BIN chunk, base64 `data:` URIs, and
//!   files inside the glTF file's directory.

mod buffers;
mod nodes;
mod primitives;

use std::borrow::Cow;
use std::path::Path;

use ::gltf::json;
use glam::{DMat4, Vec3};

use super::MeshLimits;
use crate::error::{Error, Result};
use crate::scene::mesh::Mesh;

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
}

#[cfg(test)]
const GLB_MAGIC: &[u8; 4] = b"glTF";
#[cfg(test)]
const CHUNK_JSON: u32 = 0x4E4F_534A;
#[cfg(test)]
const CHUNK_BIN: u32 = 0x004E_4942;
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
mod tests;
