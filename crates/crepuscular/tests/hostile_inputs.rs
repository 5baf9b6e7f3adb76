//! Hostile mesh and scene files (issue 9): each must fail fast, with a named error, in bounded
//! memory, through the public API (scene files and `load_mesh`).
//!
//! Every file is built here, in a temporary directory. Set `CREPUSCULAR_KEEP_HOSTILE=DIR` to
//! also copy them (with a scene file per mesh) into DIR, for measuring time and peak RSS with
//! `/usr/bin/time -v crepuscular render --scene DIR/<name>.toml --frames 1`.
//!
//! The time limits below are generous (10 s) against refusals that take milliseconds: the old
//! code never returned (hangs) or ran out of memory on these files, and a loaded CI machine
//! must not make the tests flaky.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;

use crepuscular::scene::file::parse_scene;
use crepuscular::scene::loaders::{load_mesh, DEFAULT_MAX_TRIANGLES};

/// The time any of these refusals may take before it counts as a hang (see the module docs).
const HANG: Duration = Duration::from_secs(10);

/// Camera, spot light and medium of a small valid scene (shared with the scene-file tests).
const SCENE_HEAD: &str = include_str!("data/scene-head.toml");

/// A scene drawing `meshes` (paths relative to the scene), with `render` lines in [render].
fn scene_text(meshes: &[&str], render: &str) -> String {
    let mut text = format!("{SCENE_HEAD}\n[render]\n{render}\n");
    for (i, mesh) in meshes.iter().enumerate() {
        text.push_str(&format!("\n[[object]]\nname = \"o{i}\"\nmesh = \"{mesh}\"\n"));
    }
    text
}

/// Parses a scene drawing `mesh` from `dir`, on a thread, failing the test past [`HANG`].
fn load_scene_with(dir: &Path, meshes: &[&str], render: &str) -> Result<crepuscular::scene::Scene, String> {
    let text = scene_text(meshes, render);
    let path = dir.join("scene.toml");
    keep(&path, text.as_bytes(), meshes.first().copied().unwrap_or("scene"));
    within(move || parse_scene(&text, &path).map_err(|e| e.to_string()))
}

/// Runs `f` on a thread; panics if it takes longer than [`HANG`] (the thread is leaked).
fn within<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    let (send, receive) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = send.send(f());
    });
    receive.recv_timeout(HANG).unwrap_or_else(|_| panic!("no answer within {HANG:?}: it hangs"))
}

/// Copies a generated file to `$CREPUSCULAR_KEEP_HOSTILE` (if set), for measurements.
fn keep(path: &Path, bytes: &[u8], name: &str) {
    if let Some(dir) = std::env::var_os("CREPUSCULAR_KEEP_HOSTILE") {
        let dir = PathBuf::from(dir);
        std::fs::create_dir_all(&dir).unwrap();
        let file = path.file_name().unwrap().to_string_lossy();
        let target = if file == "scene.toml" { format!("{}.toml", name.replace(['/', '.'], "_")) } else { file.into() };
        std::fs::write(dir.join(target), bytes).unwrap();
    }
}

/// Writes `bytes` to `dir/name` (and keeps a copy, see [`keep`]).
fn put(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    keep(&path, bytes, name);
    path
}

fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    gz.write_all(bytes).unwrap();
    gz.finish().unwrap()
}

const TRIANGLE_PLY_LE: &str = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n\
                               property float y\nproperty float z\nelement face 1\n\
                               property list uchar int vertex_indices\nend_header\n";

/// A binary PLY of one triangle, after `TRIANGLE_PLY_LE`'s header.
fn triangle_ply_le() -> Vec<u8> {
    let mut bytes = TRIANGLE_PLY_LE.as_bytes().to_vec();
    for p in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        p.iter().for_each(|c| bytes.extend_from_slice(&c.to_le_bytes()));
    }
    bytes.push(3);
    [0i32, 1, 2].iter().for_each(|i| bytes.extend_from_slice(&i.to_le_bytes()));
    bytes
}

#[test]
fn ply_rows_of_zero_bytes_do_not_hang() {
    let dir = tempfile::tempdir().unwrap();
    // ~250 bytes: an element with 2^64 - 1 rows and no properties, after a good triangle. The
    // old row loop read nothing per row and never ended.
    let mut bytes = triangle_ply_le();
    let header_end = TRIANGLE_PLY_LE.len() - "end_header\n".len();
    bytes.splice(header_end..header_end, b"element void 18446744073709551615\n".iter().copied());
    assert!(bytes.len() < 300, "{}", bytes.len());
    put(dir.path(), "void.ply", &bytes);
    let e = load_scene_with(dir.path(), &["void.ply"], "").unwrap_err();
    assert!(e.contains("void.ply") && e.contains("element `void`") && e.contains("no properties"), "{e}");
}

#[cfg(unix)]
#[test]
fn mesh_paths_must_be_regular_files() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo.obj");
    assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    std::os::unix::fs::symlink("/dev/zero", dir.path().join("zero.ply")).unwrap();
    std::os::unix::fs::symlink("/dev/null", dir.path().join("null.stl")).unwrap();
    std::fs::create_dir(dir.path().join("dir.obj")).unwrap();
    // The FIFO blocked forever (nobody writes to it); /dev/zero was read until memory ran out.
    for (mesh, what) in [
        ("fifo.obj", "is a FIFO"),
        ("zero.ply", "is a character device"),
        ("null.stl", "is a character device"),
        ("dir.obj", "is a directory"),
    ] {
        let e = load_scene_with(dir.path(), &[mesh], "").unwrap_err();
        assert!(e.contains(mesh) && e.contains(what) && e.contains("not a regular file"), "{e}");
    }
}

#[test]
fn an_empty_mesh_path_is_named_as_such() {
    let dir = tempfile::tempdir().unwrap();
    let e = load_scene_with(dir.path(), &[""], "").unwrap_err();
    // Was "<dir>/: unsupported mesh file extension".
    assert!(e.contains("object[0].mesh") && e.contains("the mesh path is empty"), "{e}");
    assert!(!e.contains("extension"), "{e}");
}

#[test]
fn gzip_bombs_fail_fast() {
    let dir = tempfile::tempdir().unwrap();
    // Gzipped zeros: 70 members of 64 MiB each, 4.6 MB on disk, 4.7 GB inflated. Not PLY,
    // which the first three inflated bytes tell.
    let member = gzip(&vec![0u8; 64 << 20]);
    let zeros: Vec<u8> = member.iter().copied().cycle().take(member.len() * 70).collect();
    assert!(zeros.len() > 4_500_000 && zeros.len() < 5_000_000, "{}", zeros.len());
    put(dir.path(), "zeros.ply.gz", &zeros);
    let e = load_scene_with(dir.path(), &["zeros.ply.gz"], "").unwrap_err();
    assert!(e.contains("not a PLY file"), "{e}");

    // A PLY header, then the same zeros: 4 billion one-byte rows of junk. The old loader
    // inflated the first member whole (64 MiB) before parsing and then ran out of data; now the
    // rows the header needs (4e9 bytes) are past the cap on inflated data for the default
    // budget (128 B per triangle + 1 MiB = 257 MiB) and it fails before inflating any of them.
    let header = "ply\nformat binary_little_endian 1.0\nelement junk 4000000000\nproperty uchar a\nend_header\n";
    let mut bomb = gzip(header.as_bytes());
    bomb.extend_from_slice(&zeros);
    put(dir.path(), "junk.ply.gz", &bomb);
    let e = load_scene_with(dir.path(), &["junk.ply.gz"], "").unwrap_err();
    let cap = 128 * DEFAULT_MAX_TRIANGLES + (1 << 20);
    assert!(e.contains(&format!("cap on the decompressed data of {cap} bytes")), "{e}");
    assert!(e.contains("max_triangles"), "{e}");
}

#[test]
fn multi_member_ply_gz_loads() {
    let dir = tempfile::tempdir().unwrap();
    let ply = triangle_ply_le();
    // `gzip -c head tail > both.ply.gz`: valid (RFC 1952), and the old loader stopped after the
    // first member ("header ends without `end_header`").
    let mut bytes = gzip(&ply[..30]);
    bytes.extend(gzip(&ply[30..]));
    let path = put(dir.path(), "two.ply.gz", &bytes);
    let mesh = load_mesh(&path).unwrap();
    assert_eq!(mesh.triangles.len(), 1);
}

/// A GLB whose `nodes` nodes draw a mesh of `primitives` primitives sharing one accessor of
/// `triangles` triangles over 3 vertices (u16 indices).
fn amplified_glb(triangles: usize, primitives: usize, nodes: usize) -> Vec<u8> {
    let mut bin = Vec::new();
    for p in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        p.iter().for_each(|c| bin.extend_from_slice(&c.to_le_bytes()));
    }
    for _ in 0..triangles {
        [0u16, 1, 2].iter().for_each(|i| bin.extend_from_slice(&i.to_le_bytes()));
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let primitives = vec![r#"{"attributes":{"POSITION":0},"indices":1}"#; primitives].join(",");
    let nodes = vec![r#"{"mesh":0}"#; nodes].join(",");
    let mut json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[{}]}}],"nodes":[{nodes}],
            "meshes":[{{"primitives":[{primitives}]}}],
            "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}},
                         {{"bufferView":1,"componentType":5123,"count":{},"type":"SCALAR"}}],
            "bufferViews":[{{"buffer":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":{}}}],
            "buffers":[{{"byteLength":{}}}]}}"#,
        (0..nodes.matches("mesh").count()).map(|n| n.to_string()).collect::<Vec<_>>().join(","),
        3 * triangles,
        6 * triangles,
        bin.len()
    )
    .into_bytes();
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = b"glTF".to_vec();
    for word in [2, total as u32, json.len() as u32, 0x4E4F_534A] {
        out.extend_from_slice(&word.to_le_bytes());
    }
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

#[test]
fn gltf_amplification_is_refused_before_decoding() {
    let dir = tempfile::tempdir().unwrap();
    // The issue's numbers: one 100k-triangle accessor (600 KB of u16 indices here) drawn by 200
    // primitives (20M triangles, 3.1 GB when the old loader built them), by 3000 primitives or
    // by 2600 nodes (over 4 GB). All are far over the default budget of 2^21.
    for (name, primitives, nodes) in [("prims200.glb", 200, 1), ("prims3000.glb", 3000, 1), ("nodes2600.glb", 1, 2600)]
    {
        put(dir.path(), name, &amplified_glb(100_000, primitives, nodes));
        let e = load_scene_with(dir.path(), &[name], "").unwrap_err();
        assert!(e.contains(name) && e.contains(&format!("triangle budget of {DEFAULT_MAX_TRIANGLES}")), "{e}");
        assert!(e.contains("counted from the accessors before decoding") && e.contains("max_triangles"), "{e}");
    }
    // The budget is the scene's [render] max_triangles: 2 primitives x 3 nodes x 1000 triangles
    // = 6000 fit in 6000, not in 5999.
    put(dir.path(), "small.glb", &amplified_glb(1000, 2, 3));
    let e = load_scene_with(dir.path(), &["small.glb"], "max_triangles = 5999").unwrap_err();
    assert!(e.contains("at least 6000 triangles") && e.contains("triangle budget of 5999"), "{e}");
    let scene = load_scene_with(dir.path(), &["small.glb"], "max_triangles = 6000").unwrap();
    assert_eq!(scene.objects[0].mesh.triangles.len(), 6000);
    // Scene-wide: a second object drawing the same file is 12000 triangles in all.
    let e = load_scene_with(dir.path(), &["small.glb", "small.glb"], "max_triangles = 11999").unwrap_err();
    assert!(e.contains("object[1].mesh") && e.contains("budget of 11999"), "{e}");
}

#[test]
fn gltf_buffer_uris_cannot_leave_the_directory() {
    let dir = tempfile::tempdir().unwrap();
    let outside = tempfile::tempdir().unwrap();
    std::fs::write(outside.path().join("buffer.bin"), [0u8; 64]).unwrap();
    let outside = outside.path().join("buffer.bin").to_string_lossy().into_owned();
    let gltf = |uri: &str| {
        format!(
            r#"{{"asset":{{"version":"2.0"}},"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
                "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}}],
                "bufferViews":[{{"buffer":0,"byteLength":36}}],"buffers":[{{"byteLength":36,"uri":"{uri}"}}]}}"#
        )
    };
    // /dev/zero as a buffer was read until memory ran out; the others read files anywhere.
    let cases = [
        ("/dev/zero", "absolute path"),
        (outside.as_str(), "absolute path"),
        ("../../../../../../../../etc/passwd", "`..` component"),
        ("%2e%2e/buffer.bin", "`..` component"),
        ("file:///dev/zero", "URI scheme"),
    ];
    for (k, (uri, why)) in cases.iter().enumerate() {
        let name = format!("uri{k}.gltf");
        put(dir.path(), &name, gltf(uri).as_bytes());
        let e = load_scene_with(dir.path(), &[&name], "").unwrap_err();
        assert!(e.contains("buffer 0") && e.contains(why), "{uri}: {e}");
        assert!(e.contains("only relative paths inside the glTF file's directory"), "{e}");
    }
}

#[test]
fn ascii_stl_short_vertex_blames_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let text = "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 2\nvertex 0 1 0\nendloop\nendfacet\n\
                endsolid s\n";
    put(dir.path(), "short.stl", text.as_bytes());
    let e = load_scene_with(dir.path(), &["short.stl"], "").unwrap_err();
    // Line 5 has the short vertex; the old message blamed line 6 ("bad number `vertex`").
    assert!(e.contains("(line 5)") && e.contains("vertex has 2 coordinates"), "{e}");
}

#[test]
fn os_errors_are_printed_once() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.toml");
    let text = scene_text(&["missing.obj"], "");
    let e = parse_scene(&text, &path).unwrap_err();
    let os = std::io::Error::from_raw_os_error(2).to_string();
    // The message and its chain, as the CLI prints them (`{:#}`): the OS error once.
    let chain = format!("{:#}", anyhow::Error::new(e));
    assert!(chain.contains("missing.obj") && chain.contains("cannot read the mesh file"), "{chain}");
    assert_eq!(chain.matches(&os).count(), 1, "{chain}");
}

#[test]
fn fuzz_finding_ply_gz_corrupt_second_member() {
    // Found by the ply_gz fuzz target (1118 bytes): a good first member holding the start of a
    // header, then a corrupted second member that inflates to 1676 more bytes (the rest of the
    // header and 25 vertex rows) before its checksum fails. libFuzzer reported a 48 s timeout on
    // a loaded machine while the target ran at low priority; run alone the input takes a few
    // milliseconds. It must fail at the checksum, naming the row it was reading.
    let bytes = include_bytes!("data/fuzz-ply-gz-corrupt-member.ply.gz").to_vec();
    let dir = tempfile::tempdir().unwrap();
    let path = put(dir.path(), "fuzz.ply.gz", &bytes);
    let e = within(move || load_mesh(&path)).unwrap_err().to_string();
    assert!(e.contains("byte 1716 of the decompressed data") && e.contains("element `vertex` row 26 of 49"), "{e}");
    assert!(e.contains("cannot decompress gzip data"), "{e}");
}
