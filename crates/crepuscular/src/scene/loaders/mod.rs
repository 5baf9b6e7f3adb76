//! Mesh file loaders: OBJ, PLY (also gzipped), STL and glTF 2.0 (`.gltf` and `.glb`).
//!
//! [`load_mesh`] picks the format from the file extension (case-insensitive), parses the file
//! into a [`Mesh`], welds it by position ([`Mesh::weld`]), drops triangles without area (see
//! `is_degenerate`) and rejects meshes without triangles.
//! Only geometry is read: positions and triangles. Normals, texture coordinates, colours and
//! materials are ignored, since shadow casting needs none of them.
//!
//! Every loader treats the file as untrusted: sizes and indices read from it are checked before
//! use (checked arithmetic, no unchecked slicing), so malformed input gives an
//! [`Error::Input`] naming the file, a location (`line 12`, `byte 84`, `accessor 2`) and
//! what is wrong, never a panic.
//!
//! Resources are bounded before they are spent, by [`MeshLimits`]: a mesh may have at most
//! `max_triangles` triangles (default [`DEFAULT_MAX_TRIANGLES`]) and `3 × max_triangles`
//! vertices; the bytes read or inflated to get them are capped in proportion (see
//! [`MeshLimits::max_file_bytes`] and [`MeshLimits::max_data_bytes`]). Counts declared in a
//! file (PLY element counts, glTF accessor counts times node instances) are checked against
//! these limits before anything is allocated. Only regular files are opened (not FIFOs,
//! devices or directories, which could block or never end), and glTF buffer URIs must stay
//! inside the glTF file's directory.

use std::io::Read;
use std::path::Path;

use glam::Vec3;

use crate::error::{Error, Result};
use crate::scene::mesh::Mesh;

mod gltf;
mod obj;
mod ply;
mod polygon;
mod stl;

pub use obj::write_obj;

/// The extensions [`load_mesh`] understands, for error messages and help texts.
pub const SUPPORTED_EXTENSIONS: &[&str] = &[".obj", ".ply", ".ply.gz", ".stl", ".gltf", ".glb"];

/// Default triangle budget of one mesh and of a whole scene: 2^21 = 2,097,152 triangles.
///
/// Chosen from the renderer's memory per triangle, measured with `/usr/bin/time -v
/// crepuscular render` (lavapipe, so GPU buffers count as host memory) over about 170 MB that
/// do not depend on the mesh:
/// - closed meshes (tori of 0.5M and 2.1M triangles): 76 bytes a triangle with `--method
///   naive`, 150 with `hybrid` or `adaptive` (mesh, per-object vertex and index buffers, the
///   shadow-volume edge list, its hash map and per-edge lists, silhouette buffers);
/// - triangle soup (no shared vertices, three boundary edges per triangle; a 3.8 MB `.glb`
///   drawing a 105k-triangle soup from 20 nodes): about 330 bytes a triangle with `hybrid`.
///
/// The soup is the worst a small file can ask for, so the budget is the largest power of two
/// that keeps it under 1 GB: 2^21 soup triangles peaked at 860 MB, 2^22 at 1.6 GB. It also keeps
/// every per-mesh storage buffer under wgpu's default 128 MiB binding limit even then: at most
/// 3 edges of 16 bytes (100 MB) and 3 vertices of 12 bytes (75 MB) per triangle. Bigger scenes
/// raise it with `max_triangles` in their `[render]` section (up to [`MAX_TRIANGLES_CEILING`]).
pub const DEFAULT_MAX_TRIANGLES: usize = 1 << 21;

/// The largest triangle budget that may be asked for: 2^28. Vertices are bounded by three per
/// triangle, so every vertex index stays below 3 × 2^28 < 2^32 and fits in a `u32`.
pub const MAX_TRIANGLES_CEILING: usize = 1 << 28;

/// How the limits are raised, for error messages.
pub(crate) const RAISE_HINT: &str = "raise `max_triangles` in the scene file's [render] section";

/// Limits on what loading one mesh may produce and read, checked before allocating.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MeshLimits {
    /// The most triangles the mesh may have (counted before welding; instances in glTF count
    /// once per node that draws them).
    pub max_triangles: usize,
}

impl Default for MeshLimits {
    fn default() -> Self {
        MeshLimits { max_triangles: DEFAULT_MAX_TRIANGLES }
    }
}

impl MeshLimits {
    /// Limits with a budget of `max_triangles`, capped at [`MAX_TRIANGLES_CEILING`].
    pub fn with_max_triangles(max_triangles: usize) -> Self {
        MeshLimits { max_triangles: max_triangles.min(MAX_TRIANGLES_CEILING) }
    }

    /// The most vertices: three per triangle, what unshared triangles (STL, unindexed glTF)
    /// need before welding.
    pub fn max_vertices(&self) -> usize {
        self.max_triangles.saturating_mul(3)
    }

    /// The largest mesh file read into memory: 512 bytes per triangle of the budget plus 1 MiB.
    /// ASCII STL, the most verbose format, takes about 250 bytes a triangle (seven lines per
    /// facet); twice that leaves room for long numbers and indentation.
    pub fn max_file_bytes(&self) -> u64 {
        (self.max_triangles as u64).saturating_mul(512).saturating_add(1 << 20)
    }

    /// The most data bytes decoded behind the file's back: the inflated size of a `.ply.gz`
    /// and the total `byteLength` of external glTF buffers. 128 bytes per triangle of the
    /// budget plus 1 MiB: binary data needs 12 bytes of indices and 6 to 12 bytes of positions
    /// per triangle, ASCII PLY about 60 with normals and colours; 128 leaves twice that.
    pub fn max_data_bytes(&self) -> u64 {
        (self.max_triangles as u64).saturating_mul(128).saturating_add(1 << 20)
    }

    /// The error for a mesh with more than `max_triangles` triangles.
    pub(crate) fn too_many_triangles(&self, path: &Path, location: Option<String>, what: &str) -> Error {
        Error::input(
            path,
            location,
            format!("{what}: more than the triangle budget of {} ({RAISE_HINT})", self.max_triangles),
        )
    }

    /// The error for a mesh with more than [`MeshLimits::max_vertices`] vertices.
    pub(crate) fn too_many_vertices(&self, path: &Path, location: Option<String>, what: &str) -> Error {
        Error::input(
            path,
            location,
            format!(
                "{what}: more than the vertex limit of {} (3 per triangle of the budget of {}; {RAISE_HINT})",
                self.max_vertices(),
                self.max_triangles
            ),
        )
    }
}

/// Mesh file formats, chosen by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Obj,
    Ply,
    PlyGz,
    Stl,
    Gltf,
    Glb,
}

impl Format {
    fn from_path(path: &Path) -> Option<Format> {
        let name = path.file_name()?.to_string_lossy().to_ascii_lowercase();
        // `.ply.gz` first: its last extension alone (`.gz`) says nothing about the content.
        [
            (".ply.gz", Format::PlyGz),
            (".obj", Format::Obj),
            (".ply", Format::Ply),
            (".stl", Format::Stl),
            (".gltf", Format::Gltf),
            (".glb", Format::Glb),
        ]
        .into_iter()
        .find(|(ext, _)| name.ends_with(ext))
        .map(|(_, format)| format)
    }
}

/// Loads a triangle mesh from an OBJ, PLY, gzipped PLY, STL, glTF or GLB file, within the
/// default [`MeshLimits`].
///
/// The format follows from the extension (case-insensitive). The result is welded by position
/// and has at least one triangle; any problem with the file is an [`Error::Input`] that names
/// the file and, where possible, the line, byte or glTF object at fault.
pub fn load_mesh(path: &Path) -> Result<Mesh> {
    load_mesh_with_limits(path, &MeshLimits::default())
}

/// [`load_mesh`] within the given limits.
pub fn load_mesh_with_limits(path: &Path, limits: &MeshLimits) -> Result<Mesh> {
    if path.as_os_str().is_empty() {
        return Err(Error::input(path, None, "the mesh path is empty"));
    }
    // Check the extension before reading, so a wrong file type is reported as such.
    format_of(path)?;
    let bytes = read_regular_file(path, limits.max_file_bytes())
        .map_err(|e| Error::input(path, None, format!("cannot read the mesh file: {e}")))?;
    load_mesh_from_bytes_with_limits(path, &bytes, limits)
}

/// Parses a mesh file already in memory. `path` chooses the format (by extension), names the
/// file in errors and, for `.gltf`, is where external buffers are looked up relative to.
/// Otherwise identical to [`load_mesh`].
pub fn load_mesh_from_bytes(path: &Path, bytes: &[u8]) -> Result<Mesh> {
    load_mesh_from_bytes_with_limits(path, bytes, &MeshLimits::default())
}

/// [`load_mesh_from_bytes`] within the given limits.
pub fn load_mesh_from_bytes_with_limits(path: &Path, bytes: &[u8], limits: &MeshLimits) -> Result<Mesh> {
    let limits = &MeshLimits::with_max_triangles(limits.max_triangles);
    let mut mesh = match format_of(path)? {
        Format::Obj => obj::parse(path, bytes, limits)?,
        Format::Ply => ply::parse(path, bytes, limits)?,
        Format::PlyGz => ply::parse_gz(path, bytes, limits)?,
        Format::Stl => stl::parse(path, bytes, limits)?,
        Format::Gltf => gltf::parse(path, bytes, false, limits)?,
        Format::Glb => gltf::parse(path, bytes, true, limits)?,
    };
    // Welding drops the triangles with two corners at one position; then those without area.
    mesh.weld();
    let Mesh { positions, triangles } = &mut mesh;
    triangles.retain(|t| match t.map(|i| positions.get(i as usize)) {
        [Some(&a), Some(&b), Some(&c)] => !is_degenerate(a, b, c),
        _ => false,
    });
    if mesh.triangles.is_empty() {
        return Err(Error::input(
            path,
            None,
            "no triangles (the file has none, or all are degenerate: two corners at the same position, \
             or all three on a line)",
        ));
    }
    Ok(mesh)
}

/// Triangles whose height (twice the area over the longest side) is at most this fraction of
/// the larger of their longest side and their largest coordinate are degenerate: 2^-20.
///
/// Above f32 rounding: three points on a line, each coordinate rounded to f32 (by at most
/// 2^-24 of the largest coordinate M), form a triangle of height under about 10·2^-24 M, below
/// 2^-20 M. And nothing of value below: at the triangle's own scale a height of 2^-20 of its
/// longest side is under 1/64 pixel even when that side spans the largest image (16384 =
/// 2^14 pixels), so such a triangle covers no pixel and casts no visible shadow.
pub(crate) const DEGENERATE_HEIGHT: f64 = 1.0 / (1u64 << 20) as f64;

/// Whether the triangle (a, b, c) has no area to speak of (see [`DEGENERATE_HEIGHT`]): two
/// corners at one position, all three on a line, or so close to it that f32 cannot tell.
pub(crate) fn is_degenerate(a: Vec3, b: Vec3, c: Vec3) -> bool {
    let (a, b, c) = (a.as_dvec3(), b.as_dvec3(), c.as_dvec3());
    let twice_area = (b - a).cross(c - a).length();
    let longest = (b - a).length().max((c - b).length()).max((a - c).length());
    let largest = a.abs().max(b.abs()).max(c.abs()).max_element();
    // height = twice_area / longest; compared without dividing (longest may be 0).
    twice_area <= DEGENERATE_HEIGHT * longest * longest.max(largest)
}

fn format_of(path: &Path) -> Result<Format> {
    Format::from_path(path).ok_or_else(|| {
        Error::input(
            path,
            None,
            format!("unsupported mesh file extension; supported are {}", SUPPORTED_EXTENSIONS.join(", ")),
        )
    })
}

/// What kind of non-regular file `file_type` is, for "it is a FIFO"-style messages.
fn describe(file_type: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if file_type.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if file_type.is_char_device() {
            return "a character device";
        }
        if file_type.is_block_device() {
            return "a block device";
        }
        if file_type.is_socket() {
            return "a socket";
        }
    }
    if file_type.is_dir() {
        "a directory"
    } else {
        "not a regular file"
    }
}

/// Opens `path` if it is a regular file (after following symlinks) and returns it with its
/// size. FIFOs, devices and directories are refused before they are opened: opening a FIFO
/// blocks until a writer appears, and a device like `/dev/zero` never ends. The opened file is
/// checked again, in case the path changed in between. Errors are phrased to follow "cannot
/// read …: ".
pub(crate) fn open_regular_file(path: &Path) -> std::result::Result<(std::fs::File, u64), String> {
    let not_regular = |t: std::fs::FileType| format!("`{}` is {}, not a regular file", path.display(), describe(t));
    let metadata = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !metadata.is_file() {
        return Err(not_regular(metadata.file_type()));
    }
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let metadata = file.metadata().map_err(|e| e.to_string())?;
    if !metadata.is_file() {
        return Err(not_regular(metadata.file_type()));
    }
    Ok((file, metadata.len()))
}

/// Reads a regular file of at most `max` bytes (see [`open_regular_file`]).
fn read_regular_file(path: &Path, max: u64) -> std::result::Result<Vec<u8>, String> {
    let (file, len) = open_regular_file(path)?;
    if len > max {
        return Err(format!(
            "the file has {len} bytes, more than the {max} a mesh within the triangle budget can need \
             (512 bytes per triangle plus 1 MiB; {RAISE_HINT})"
        ));
    }
    // `take`: the file may grow after the size check.
    let mut bytes = Vec::with_capacity(usize::try_from(len).unwrap_or(0));
    file.take(len).read_to_end(&mut bytes).map_err(|e| e.to_string())?;
    Ok(bytes)
}

/// Whether all three coordinates are finite (neither NaN nor infinite).
pub(crate) fn is_finite(p: Vec3) -> bool {
    p.x.is_finite() && p.y.is_finite() && p.z.is_finite()
}

/// Appends the fan triangulation `(c0, ci, ci+1)` of a convex polygon's corner indices.
/// The caller guarantees at least three corners. Polygons that may not be convex go through
/// [`polygon::Triangulator`], which fans only the convex ones.
pub(crate) fn fan(corners: &[u32], triangles: &mut Vec<[u32; 3]>) {
    if let Some((&first, rest)) = corners.split_first() {
        triangles.extend(rest.windows(2).map(|w| [first, w[0], w[1]]));
    }
}

/// The UTF-8 byte order mark, which some editors (Notepad among them) write at the start of
/// text files.
pub(crate) const BOM: &[u8] = b"\xef\xbb\xbf";

/// `bytes` without a leading UTF-8 byte order mark. For the text formats (OBJ, ASCII STL; PLY
/// skips it in its header): left in, it glued itself to the first statement (`\u{feff}v`), so
/// an OBJ lost its first vertex. It is no line, so line numbers stay those of the file.
pub(crate) fn strip_bom(bytes: &[u8]) -> &[u8] {
    bytes.strip_prefix(BOM).unwrap_or(bytes)
}

/// Whitespace-separated tokens of a text, with 1-based line numbers.
pub(crate) struct Tokens<'a> {
    text: &'a str,
    pos: usize,
    line: usize,
}

impl<'a> Tokens<'a> {
    pub(crate) fn new(text: &'a str) -> Self {
        Tokens { text, pos: 0, line: 1 }
    }

    /// The line the next token would be read from (the current line at the end of the text).
    pub(crate) fn line(&self) -> usize {
        self.line
    }

    /// The next token and its line, or `None` at the end of the text.
    pub(crate) fn next_token(&mut self) -> Option<(&'a str, usize)> {
        let bytes = self.text.as_bytes();
        while let Some(&b) = bytes.get(self.pos) {
            if !b.is_ascii_whitespace() {
                break;
            }
            if b == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        let start = self.pos;
        while bytes.get(self.pos).is_some_and(|b| !b.is_ascii_whitespace()) {
            self.pos += 1;
        }
        // Token boundaries are ASCII whitespace, hence char boundaries.
        (self.pos > start).then(|| (&self.text[start..self.pos], self.line))
    }

    /// Skips the rest of the current line (up to and including its newline).
    pub(crate) fn skip_line(&mut self) {
        match self.text.as_bytes().get(self.pos..).and_then(|rest| rest.iter().position(|&b| b == b'\n')) {
            Some(n) => {
                self.pos += n + 1;
                self.line += 1;
            }
            None => self.pos = self.text.len(),
        }
    }
}

/// Shared helpers for the loader tests: canonical triangle sets, temp dirs, small meshes.
#[cfg(test)]
pub(crate) mod test_util {
    use std::path::PathBuf;

    use glam::Vec3;

    use crate::scene::mesh::Mesh;

    /// The mesh's triangles as position triples, each rotated (keeping its cyclic order, hence
    /// its orientation) to start at its lexicographically smallest corner, then sorted. Two
    /// meshes with equal canonical lists have the same triangles, whatever their vertex order.
    pub fn canonical(mesh: &Mesh) -> Vec<[[u32; 3]; 3]> {
        let key = |p: Vec3| [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f32::to_bits);
        let lex = |a: &Vec3, b: &Vec3| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)).then(a.z.total_cmp(&b.z));
        let mut out: Vec<[[u32; 3]; 3]> = mesh
            .triangle_positions()
            .map(|t| {
                let first = (0..3).min_by(|&i, &j| lex(&t[i], &t[j])).unwrap_or(0);
                [0, 1, 2].map(|k| key(t[(first + k) % 3]))
            })
            .collect();
        out.sort_unstable();
        out
    }

    /// A fresh, empty directory under the system temp dir, unique to this process and `name`.
    pub fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("crepuscular-test-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create temp dir");
        dir
    }

    /// Runs `f` on a thread and returns its result, failing the test if it takes more than
    /// `secs` seconds: a hang (the old PLY zero-size-row loop, opening a FIFO) becomes a test
    /// failure instead of a stuck test run. The thread is leaked if it hangs.
    pub fn within<T: Send + 'static>(secs: u64, f: impl FnOnce() -> T + Send + 'static) -> T {
        let (send, receive) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = send.send(f());
        });
        receive
            .recv_timeout(std::time::Duration::from_secs(secs))
            .unwrap_or_else(|_| panic!("did not finish within {secs} s: it hangs"))
    }

    /// The shipped meshes folder.
    pub fn assets() -> PathBuf {
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/meshes"))
    }

    /// A unit tetrahedron, outward CCW, for small format tests.
    pub fn tetrahedron() -> Mesh {
        Mesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        }
    }

    /// A star of `points` points, `2 points` corners alternately at radii 0.5 and 0.2 m, in the
    /// tilted plane through (0.5, 1, -0.25) spanned by u = (1, 2, 2)/3 and v = (2, 1, -2)/3:
    /// its corners in order (counter-clockwise about the returned normal u × v) and its exact
    /// area, by the shoelace formula in (u, v) coordinates, in f64.
    pub fn star(points: usize) -> (Vec<Vec3>, glam::DVec3, f64) {
        let (u, v) = (glam::DVec3::new(1.0, 2.0, 2.0) / 3.0, glam::DVec3::new(2.0, 1.0, -2.0) / 3.0);
        let flat: Vec<[f64; 2]> = (0..2 * points)
            .map(|k| {
                let r = if k % 2 == 0 { 0.5 } else { 0.2 };
                let a = std::f64::consts::PI * k as f64 / points as f64;
                [r * a.cos(), r * a.sin()]
            })
            .collect();
        let area = (0..flat.len())
            .map(|k| {
                let (a, b) = (flat[k], flat[(k + 1) % flat.len()]);
                a[0] * b[1] - a[1] * b[0]
            })
            .sum::<f64>()
            / 2.0;
        let origin = glam::DVec3::new(0.5, 1.0, -0.25);
        let corners = flat.iter().map(|&[x, y]| (origin + x * u + y * v).as_vec3()).collect();
        (corners, u.cross(v), area)
    }

    /// The mesh's total triangle area (each triangle's own, unsigned, in f64) and how many of
    /// its triangles face against `normal`.
    pub fn area_and_flipped(mesh: &Mesh, normal: glam::DVec3) -> (f64, usize) {
        mesh.triangle_positions().fold((0.0, 0), |(area, flipped), [a, b, c]| {
            let n = (b - a).as_dvec3().cross((c - a).as_dvec3());
            (area + n.length() / 2.0, flipped + usize::from(n.dot(normal) < 0.0))
        })
    }

    /// Signed volume (divergence theorem); positive for a closed mesh with outward winding.
    pub fn signed_volume(mesh: &Mesh) -> f64 {
        mesh.triangle_positions().map(|[a, b, c]| a.as_dvec3().dot(b.as_dvec3().cross(c.as_dvec3())) / 6.0).sum()
    }
}

#[cfg(test)]
mod tests;
