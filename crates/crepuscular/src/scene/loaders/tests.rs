use super::test_util::*;
use super::*;

#[test]
fn unknown_extension_names_supported_ones() {
    let err = load_mesh_from_bytes(Path::new("model.fbx"), b"").unwrap_err().to_string();
    // The message must name the file and list every supported extension.
    assert!(err.contains("model.fbx"), "{err}");
    for ext in SUPPORTED_EXTENSIONS {
        assert!(err.contains(ext), "{err} lacks {ext}");
    }
}

#[test]
fn extension_is_case_insensitive() {
    // `.PLY.GZ` must be recognised as gzipped PLY, not as an unknown `.GZ`.
    assert_eq!(Format::from_path(Path::new("a/B.PLY.GZ")), Some(Format::PlyGz));
    assert_eq!(Format::from_path(Path::new("x.Obj")), Some(Format::Obj));
    assert_eq!(Format::from_path(Path::new("x.GLB")), Some(Format::Glb));
    assert_eq!(Format::from_path(Path::new("x.gz")), None);
}

#[test]
fn missing_file_is_an_error_naming_it() {
    let err = load_mesh(Path::new("/nonexistent/dir/mesh.obj")).unwrap_err().to_string();
    // A read failure names the file and says it could not be read.
    assert!(err.contains("/nonexistent/dir/mesh.obj") && err.contains("cannot read"), "{err}");
}

#[test]
fn an_empty_path_says_so() {
    let err = load_mesh(Path::new("")).unwrap_err().to_string();
    // Not "unsupported mesh file extension": the path is empty.
    assert!(err.contains("the mesh path is empty"), "{err}");
}

#[cfg(unix)]
#[test]
fn only_regular_files_are_opened() {
    let dir = temp_dir("special-files");
    let fifo = dir.join("pipe.obj");
    let status = std::process::Command::new("mkfifo").arg(&fifo).status().expect("run mkfifo");
    assert!(status.success());
    let zero = dir.join("zero.stl");
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    let sub = dir.join("folder.ply");
    std::fs::create_dir(&sub).unwrap();
    let cases = [(fifo, "is a FIFO"), (zero, "is a character device"), (sub, "is a directory")];
    for (path, what) in cases {
        // Opening the FIFO would block forever and /dev/zero never ends: both must be refused
        // before they are opened, within a second or so (10 s leaves room for a loaded
        // machine; the old code never returned).
        let shown = path.clone();
        let err = within(10, move || load_mesh(&path)).unwrap_err().to_string();
        assert!(err.contains(&*shown.to_string_lossy()) && err.contains(what), "{err}");
        assert!(err.contains("not a regular file"), "{err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_file_too_big_for_the_budget_is_refused_unread() {
    let dir = temp_dir("too-big");
    let path = dir.join("big.obj");
    // A sparse 2 GiB file: its size alone exceeds what 1000 triangles can need
    // (512 B each + 1 MiB); it must be refused from its size, not read.
    let file = std::fs::File::create(&path).unwrap();
    file.set_len(2 << 30).unwrap();
    let err = load_mesh_with_limits(&path, &MeshLimits::with_max_triangles(1000)).unwrap_err().to_string();
    assert!(err.contains("big.obj") && err.contains("bytes") && err.contains("max_triangles"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn corrupt_gzip_is_an_error() {
    let err = load_mesh_from_bytes(Path::new("d.ply.gz"), b"\x1f\x8b\x08garbage").unwrap_err().to_string();
    // Bad gzip data is reported as such (before any PLY parsing).
    assert!(err.contains("d.ply.gz") && err.contains("gzip"), "{err}");
}

/// Writes `mesh` in every format and variant into `dir`; returns the paths.
fn write_all_formats(mesh: &Mesh, dir: &Path, stem: &str) -> Vec<std::path::PathBuf> {
    use std::io::Write;
    let mut files = Vec::new();
    let mut put = |name: String, bytes: &[u8]| {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        files.push(path);
    };
    put(format!("{stem}.obj"), obj::write_split_test_obj(mesh).as_bytes());
    put(format!("{stem}-ascii.ply"), &ply::write_test_ply(mesh, "ascii"));
    put(format!("{stem}-le.PLY"), &ply::write_test_ply(mesh, "binary_little_endian"));
    put(format!("{stem}-be.ply"), &ply::write_test_ply(mesh, "binary_big_endian"));
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(&ply::write_test_ply(mesh, "binary_little_endian")).unwrap();
    put(format!("{stem}.ply.gz"), &gz.finish().unwrap());
    put(format!("{stem}-ascii.stl"), stl::write_test_ascii(mesh).as_bytes());
    put(format!("{stem}-binary.stl"), &stl::write_test_binary(mesh));
    let bin_name = format!("{stem} buffer.bin");
    let (json, bin) = gltf::write_test_gltf(mesh, gltf::TestLayout::External, &bin_name.replace(' ', "%20"));
    std::fs::write(dir.join(&bin_name), bin).unwrap();
    put(format!("{stem}-external.gltf"), &json);
    put(format!("{stem}-embedded.gltf"), &gltf::write_test_gltf(mesh, gltf::TestLayout::DataUri, "").0);
    put(format!("{stem}.glb"), &gltf::write_test_gltf(mesh, gltf::TestLayout::Glb, "").0);
    files
}

#[test]
fn every_format_gives_the_same_triangles() {
    let mut torus =
        crate::scene::shapes::Shape::Torus { major_radius: 1.0, minor_radius: 0.3, segments: 24, sides: 12 }.mesh();
    torus.weld();
    let bunny = load_mesh(&assets().join("bunny_3k.obj")).unwrap();
    let dir = temp_dir("all-formats");
    for (stem, mesh) in [("torus", &torus), ("bunny", &bunny)] {
        let expected = canonical(mesh);
        let files = write_all_formats(mesh, &dir, stem);
        // Ten variants: split OBJ, PLY x3, PLY.gz, STL x2, glTF x2, GLB.
        assert_eq!(files.len(), 10);
        for file in files {
            let loaded = load_mesh(&file).unwrap_or_else(|e| panic!("{e}"));
            // Every writer stores the exact f32 bits (shortest round-trip decimals or raw
            // binary), and welding is by exact position, so the triangle sets (orientation
            // included) must be identical, not merely close.
            assert_eq!(canonical(&loaded), expected, "{}", file.display());
            // Welding restores full sharing, even from split OBJ corners and STL.
            assert_eq!(loaded.positions.len(), mesh.positions.len(), "{}", file.display());
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn shipped_meshes_load_with_expected_counts() {
    // (file, vertices, triangles) after welding, measured; see the notes per file.
    let cases = [
        // File: 1,839 v / 3,674 t; welding changes nothing (all distinct, all used).
        ("bunny_3k.obj", 1_839, 3_674),
        ("bunny_75k.obj", 37_706, 75_408),
        ("armadillo_52k.obj", 26_002, 52_000),
        ("knot_genus1_4k.obj", 2_080, 4_160),
        // Non-manifold with 1,254 duplicate faces: welding keeps duplicates (they are not
        // degenerate), so the count is the file's.
        ("dragon_vrip_res3.ply.gz", 22_998, 47_794),
        ("dragon_vrip_res4.ply.gz", 5_205, 11_102),
    ];
    for (name, vertices, triangles) in cases {
        let mesh = load_mesh(&assets().join(name)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((mesh.positions.len(), mesh.triangles.len()), (vertices, triangles), "{name}");
    }
}

#[test]
fn triangles_without_area_are_degenerate_in_every_format() {
    // Issue 24: an object of collinear triangles loaded (and drew nothing), while one with
    // two corners at the same position was refused as "no triangles". Both are refused now.
    let dir = temp_dir("collinear");
    let collinear = [
        // Exactly on a line.
        [Vec3::ZERO, Vec3::new(1.0, 1.0, 1.0), Vec3::new(3.0, 3.0, 3.0)],
        // On a line in decimal, off it by f32 rounding (about 1e-5 m at 100 m).
        [Vec3::new(100.1, 0.1, 0.1), Vec3::new(100.2, 0.2, 0.2), Vec3::new(100.3, 0.3, 0.3)],
        // A spike: the third corner back on the first side.
        [Vec3::ZERO, Vec3::X, Vec3::new(0.5, 0.0, 0.0)],
    ];
    for (k, corners) in collinear.iter().enumerate() {
        let mesh = Mesh { positions: corners.to_vec(), triangles: vec![[0, 1, 2]] };
        for file in write_all_formats(&mesh, &dir, &format!("line{k}")) {
            let msg = load_mesh(&file).expect_err("a mesh without area loaded").to_string();
            assert!(msg.contains("no triangles") && msg.contains("degenerate"), "{}: {msg}", file.display());
        }
    }
    // Only the triangles without area are dropped: a thin but real triangle stays (height
    // 1e-5 of its length, ten times the threshold), one ten times under it goes.
    let text = "v 0 0 0\nv 1 0 0\nv 0.5 1e-5 0\nv 0.5 1e-7 0\nf 1 2 3\nf 1 2 4\n";
    let m = load_mesh_from_bytes(Path::new("thin.obj"), text.as_bytes()).unwrap();
    assert_eq!(m.triangles, vec![[0, 1, 2]]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_leading_byte_order_mark_is_skipped_in_text_formats() {
    // Issue 24: an OBJ starting with a UTF-8 byte order mark lost its first line (`\u{feff}v`
    // is no statement), so its faces pointed one vertex too far, blamed on the wrong line.
    // Likewise ASCII STL (taken for binary) and PLY ("not a PLY file").
    use std::io::Write;
    let mut mesh = crate::scene::shapes::Shape::Box { size: Vec3::ONE }.mesh();
    mesh.weld();
    let bom = |bytes: &[u8]| [b"\xef\xbb\xbf".as_slice(), bytes].concat();
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(&bom(&ply::write_test_ply(&mesh, "ascii"))).unwrap();
    let files: Vec<(&str, Vec<u8>)> = vec![
        ("b.obj", bom(obj::write_split_test_obj(&mesh).as_bytes())),
        ("b.obj", bom(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n")),
        ("b.ply", bom(&ply::write_test_ply(&mesh, "ascii"))),
        ("b.ply", bom(&ply::write_test_ply(&mesh, "binary_little_endian"))),
        ("b.ply.gz", gz.finish().unwrap()),
        ("b.stl", bom(stl::write_test_ascii(&mesh).as_bytes())),
    ];
    for (k, (name, bytes)) in files.iter().enumerate() {
        let loaded = load_mesh_from_bytes(Path::new(name), bytes).unwrap_or_else(|e| panic!("file {k}: {e}"));
        let expected = if k == 1 {
            let mut m = tetrahedron();
            m.triangles = vec![[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]];
            m
        } else {
            mesh.clone()
        };
        // The same triangles as without the mark (exact: the same text after it).
        assert_eq!(canonical(&loaded), canonical(&expected), "file {k} ({name})");
    }
    // Lines are counted as in the file: the mark is no line.
    let msg = load_mesh_from_bytes(Path::new("b.obj"), &bom(b"v 0 0 0\nv 1 x 0\n")).unwrap_err().to_string();
    assert!(msg.contains("line 2") && msg.contains("bad number `x`"), "{msg}");
    let msg = load_mesh_from_bytes(Path::new("b.stl"), &bom(b"solid a\nfacet normal 0 0 0\nouter loop\nvertex 0 0\n"))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("line 4"), "{msg}");
}

#[test]
fn every_format_rejects_empty_and_garbage_without_panicking() {
    for ext in SUPPORTED_EXTENSIONS {
        let path = std::path::PathBuf::from(format!("empty{ext}"));
        let msg = load_mesh_from_bytes(&path, b"").unwrap_err().to_string();
        // An empty file is an error naming the file, whatever the format.
        assert!(msg.contains(&format!("empty{ext}")), "{msg}");
        // Arbitrary bytes (a deterministic pseudo-random stream) must fail cleanly too.
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let noise: Vec<u8> = (0..4096)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                (x >> 24) as u8
            })
            .collect();
        for len in [1, 3, 12, 84, 85, 100, 1000, 4096] {
            let _ = load_mesh_from_bytes(&path, &noise[..len]);
        }
    }
}

#[test]
fn random_corruption_never_panics() {
    // Deterministic xorshift, so a failure is reproducible.
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    let mut mesh = crate::scene::shapes::Shape::Box { size: glam::Vec3::ONE }.mesh();
    mesh.weld();
    let files: Vec<(&str, Vec<u8>)> = vec![
        ("f.obj", obj::write_split_test_obj(&mesh).into_bytes()),
        ("f.ply", ply::write_test_ply(&mesh, "ascii")),
        ("f.ply", ply::write_test_ply(&mesh, "binary_little_endian")),
        ("f.ply", ply::write_test_ply(&mesh, "binary_big_endian")),
        ("f.stl", stl::write_test_ascii(&mesh).into_bytes()),
        ("f.stl", stl::write_test_binary(&mesh)),
        ("f.gltf", gltf::write_test_gltf(&mesh, gltf::TestLayout::DataUri, "").0),
        ("f.glb", gltf::write_test_gltf(&mesh, gltf::TestLayout::Glb, "").0),
    ];
    // Bytes that tend to matter: digits, separators, signs, extreme binary values.
    let interesting = [b'0', b'9', b'-', b' ', b'\n', b'/', b'"', b'{', b'e', 0x00, 0x7f, 0x80, 0xff];
    for (name, good) in &files {
        for _ in 0..1500 {
            let mut bytes = good.clone();
            for _ in 0..1 + next() % 3 {
                let at = (next() % bytes.len() as u64) as usize;
                let r = next();
                bytes[at] =
                    if r % 2 == 0 { interesting[(r / 2 % interesting.len() as u64) as usize] } else { (r >> 8) as u8 };
            }
            // Ok or Err are both fine; a panic fails the test. Errors must name the file.
            if let Err(e) = load_mesh_from_bytes(Path::new(name), &bytes) {
                assert!(e.to_string().contains(name), "{e}");
            }
        }
    }
}

#[test]
fn tokens_track_lines() {
    let mut t = Tokens::new("a b\n\n  c # x\nd");
    // Tokens come with the 1-based line they start on; blank lines count.
    assert_eq!(t.next_token(), Some(("a", 1)));
    t.skip_line();
    assert_eq!(t.next_token(), Some(("c", 3)));
    t.skip_line();
    assert_eq!(t.next_token(), Some(("d", 4)));
    assert_eq!(t.next_token(), None);
}
