use super::super::load_mesh_from_bytes;
use super::super::test_util::*;
use super::buffers::decode_base64;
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
    let err = super::super::load_mesh_from_bytes_with_limits(Path::new("a.glb"), &amplified_glb(1000, 2, 3), &limits);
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
