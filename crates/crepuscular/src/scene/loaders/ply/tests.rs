use super::super::load_mesh_from_bytes;
use super::super::test_util::*;
use super::*;

fn load(name: &str, bytes: &[u8]) -> Result<Mesh> {
    load_mesh_from_bytes(Path::new(name), bytes)
}

const HEAD: &str = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                    element face 1\nproperty list uchar int vertex_indices\nend_header\n";

#[test]
fn the_scalar_table_is_in_declaration_order() {
    // `name` and `size` index SCALARS by the enum's discriminant.
    for (i, (scalar, name, alias, _)) in SCALARS.iter().enumerate() {
        assert_eq!(*scalar as usize, i);
        assert_eq!((Scalar::from_name(name), Scalar::from_name(alias)), (Some(*scalar), Some(*scalar)));
    }
    assert_eq!((Scalar::F64.size(), Scalar::U16.name()), (8, "ushort"));
}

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
fn a_non_convex_polygon_is_ear_clipped_wherever_its_vertices_are() {
    let (corners, normal, area) = star(50);
    let vertices: String = corners.iter().map(|p| format!("{} {} {}\n", p.x, p.y, p.z)).collect();
    let face: String =
        format!("{}{}\n", corners.len(), (0..corners.len()).map(|i| format!(" {i}")).collect::<String>());
    let element = |name: &str| match name {
        "vertex" => {
            format!("element vertex {}\nproperty float x\nproperty float y\nproperty float z\n", corners.len())
        }
        _ => "element face 1\nproperty list uchar int vertex_indices\n".to_string(),
    };
    // Vertices first, as usual, and faces first (PLY allows any order of elements).
    let files = [
        format!("ply\nformat ascii 1.0\n{}{}end_header\n{vertices}{face}", element("vertex"), element("face")),
        format!("ply\nformat ascii 1.0\n{}{}end_header\n{face}{vertices}", element("face"), element("vertex")),
    ];
    for text in files {
        let m = load("star.ply", text.as_bytes()).unwrap();
        assert_eq!(m.triangles.len(), 98);
        let (sum, flipped) = area_and_flipped(&m, normal);
        // As for OBJ: the star's area to 1e-5 (its f32 corners move it by about 1e-7).
        assert!((sum - area).abs() < 1e-5 * area, "{sum} m² of triangles for a star of {area} m²");
        assert_eq!(flipped, 0);
    }
    // A lopsided bow tie: an error naming the row and its line.
    let text = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
                element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n2 2 0\n2 0 0\n0 1 0\n4 0 1 2 3\n";
    let msg = load("bow.ply", text.as_bytes()).unwrap_err().to_string();
    assert!(msg.contains("bow.ply") && msg.contains("line 14") && msg.contains("row 1 of 1"), "{msg}");
    assert!(msg.contains("self-intersecting"), "{msg}");
}

#[test]
fn header_errors() {
    let cases: &[(&str, &[&str])] = &[
        ("", &["not a PLY file"]),
        ("obj\n", &["line 1", "not a PLY file"]),
        ("ply\nformat ascii 1.0\nelement vertex 1\n", &["without `end_header`"]),
        ("ply\nformat foo 1.0\nend_header\n", &["line 2", "unknown format `foo`"]),
        ("ply\nformat ascii 1.0\nproperty float x\nend_header\n", &["line 3", "property before any element"]),
        ("ply\nformat ascii 1.0\nelement vertex 1\nproperty half x\nend_header\n", &["line 4", "unknown type `half`"]),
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
        (format!("{HEAD}0 0 0\n1 0 0\n0 1\n3 0 1 2\n"), &["element `vertex` row 3 of 3", "line 12", "missing value"]),
        (format!("{HEAD}0 0 0\n1 0 0\n0 nan 0\n3 0 1 2\n"), &["row 3", "not finite"]),
        (format!("{HEAD}0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"), &["element `face` row 1", "vertex index 3", "3 vertices"]),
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

fn gzip(bytes: &[u8]) -> Vec<u8> {
    use std::io::Write;
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(bytes).unwrap();
    gz.finish().unwrap()
}

#[test]
fn rows_of_zero_bytes_are_refused_fast() {
    // 2^64 - 1 rows of an element without properties: each row takes no bytes, so the old
    // row loop never ended on this 150-byte file.
    let text = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                property float z\nelement nothing 18446744073709551615\nend_header\n";
    let mut bytes = text.as_bytes().to_vec();
    bytes.extend_from_slice(&[0; 36]);
    for name in ["z.ply", "z.ply.gz"] {
        let bytes = if name.ends_with(".gz") { gzip(&bytes) } else { bytes.clone() };
        // 10 s: a hang is the failure; the check itself is immediate.
        let msg = within(10, move || load(name, &bytes)).unwrap_err().to_string();
        assert!(msg.contains("line 7") && msg.contains("element `nothing`") && msg.contains("no properties"), "{msg}");
    }
}

#[test]
fn counts_beyond_the_limits_fail_at_the_header() {
    let limits = MeshLimits::with_max_triangles(100);
    let vertices = "ply\nformat ascii 1.0\nelement vertex 301\nproperty float x\nproperty float y\nproperty float z\n\
                    end_header\n";
    let msg = super::super::load_mesh_from_bytes_with_limits(Path::new("v.ply"), vertices.as_bytes(), &limits)
        .unwrap_err()
        .to_string();
    // 301 > 3 x 100: refused from the header, naming the limit and how to raise it.
    assert!(msg.contains("line 3") && msg.contains("vertex limit of 300") && msg.contains("max_triangles"), "{msg}");
    let faces = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                 element face 101\nproperty list uchar int vertex_indices\nend_header\n";
    let msg = super::super::load_mesh_from_bytes_with_limits(Path::new("f.ply"), faces.as_bytes(), &limits)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("line 7") && msg.contains("triangle budget of 100"), "{msg}");
    // One polygon of 200 corners fans to 198 triangles: refused from its list length, before
    // the corners are read (a list may announce 4 billion).
    let mut polygon = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                        property float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n"
        .to_vec();
    polygon.extend_from_slice(&[0; 36]);
    polygon.extend_from_slice(&u32::MAX.to_le_bytes());
    let msg =
        super::super::load_mesh_from_bytes_with_limits(Path::new("p.ply"), &polygon, &limits).unwrap_err().to_string();
    assert!(msg.contains("element `face` row 1 of 1") && msg.contains("triangle budget"), "{msg}");
}

#[test]
fn binary_counts_must_fit_the_data() {
    // A billion 12-byte vertices promised by a 150-byte file: refused from the header, not
    // after reading (and reserving for) rows.
    let text = "ply\nformat binary_big_endian 1.0\nelement vertex 1000000\nproperty float x\nproperty float y\n\
                property float z\nend_header\n";
    let msg = load("short.ply", text.as_bytes()).unwrap_err().to_string();
    assert!(msg.contains("need at least 12000000 bytes of data, the file has 0"), "{msg}");
}

#[test]
fn multi_member_gzip_loads() {
    let mesh = tetrahedron();
    for encoding in ["ascii", "binary_little_endian"] {
        let ply = write_test_ply(&mesh, encoding);
        // Members split inside the header and inside the data: concatenated gzip members are
        // one stream (RFC 1952), which `gzip -c a b > c` produces.
        for cut in [20, ply.len() - 10] {
            let mut bytes = gzip(&ply[..cut]);
            bytes.extend(gzip(&ply[cut..]));
            let loaded = load("multi.ply.gz", &bytes).unwrap_or_else(|e| panic!("{encoding} cut {cut}: {e}"));
            assert_eq!(canonical(&loaded), canonical(&mesh), "{encoding} cut {cut}");
        }
    }
}

#[test]
fn gzip_inflation_is_capped_and_streamed() {
    let limits = MeshLimits::with_max_triangles(1000);
    // The cap on the inflated data for a budget of 1000 triangles: 128 B each + 1 MiB.
    let cap = 128 * 1000 + (1 << 20);
    // ASCII rows of junk (2 bytes each), a thousand times more than the cap: inflation must
    // stop at the cap, not inflate everything first (the old code inflated 8 MiB, then
    // parsed and failed on missing rows).
    let header = "ply\nformat ascii 1.0\nelement junk 1000000000\nproperty uchar a\nend_header\n";
    let mut ply = header.as_bytes().to_vec();
    ply.extend(b"0\n".repeat(4 << 20));
    let msg = super::super::load_mesh_from_bytes_with_limits(Path::new("bomb.ply.gz"), &gzip(&ply), &limits)
        .unwrap_err()
        .to_string();
    assert!(msg.contains(&format!("larger than the cap of {}", header.len() + cap)), "{msg}");
    assert!(msg.contains("max_triangles") && msg.contains("decompressed data"), "{msg}");
    // Binary: the header's rows need 2^30 bytes at the least, past the cap: refused before
    // inflating any data.
    let header = "ply\nformat binary_little_endian 1.0\nelement junk 1073741824\nproperty uchar a\nend_header\n";
    let msg = super::super::load_mesh_from_bytes_with_limits(Path::new("b.ply.gz"), &gzip(header.as_bytes()), &limits)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("need at least 1073741824 bytes")
            && msg.contains(&format!("cap on the decompressed data of {cap}")),
        "{msg}"
    );
    // Zeros: not PLY, told from the first three bytes.
    let msg = load("zeros.ply.gz", &gzip(&vec![0; 1 << 20])).unwrap_err().to_string();
    assert!(msg.contains("not a PLY file"), "{msg}");
}

#[test]
fn huge_declared_counts_fail_cleanly() {
    // A header promising 4 billion vertices in a tiny file: a truncation error, no huge
    // allocation (the reservation is bounded by the data size).
    let text = "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n\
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
