//! Hostile scene files: each gives a clear error at its file:line:col (or naming the file) in
//! bounded time, memory and stack, instead of a panic, a stack overflow, a hang or an
//! exponential blow-up. Every input is built so that a regression would take seconds, exhaust
//! memory or overflow the stack.

use luz_scene::{load_bsdf_str, load_file, load_str};
use std::fmt::Write as _;
use std::path::Path;

/// A fresh temporary folder for one test, removed when it drops (also when the test fails).
fn temp(test: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(&format!("luz-hostile-{test}-"))
        .tempdir()
        .unwrap()
}

/// A scene from a string, resolving file names in `dir`; the error as text.
fn load_err(xml: &str, dir: &Path) -> String {
    match load_str(xml, "test.xml", dir, &[]) {
        Ok(_) => panic!(
            "the scene loaded; expected an error\n{}",
            &xml[..xml.len().min(400)]
        ),
        Err(e) => e.to_string(),
    }
}

/// A scene file's error as text.
fn load_file_err(path: &Path) -> String {
    match load_file(path, &[]) {
        Ok(_) => panic!("'{}' loaded; expected an error", path.display()),
        Err(e) => e.to_string(),
    }
}

#[track_caller]
fn contains_all(msg: &str, needles: &[&str]) {
    for n in needles {
        assert!(msg.contains(n), "expected '{n}' in the error, got: {msg}");
    }
}

const SENSOR: &str = r#"<sensor type="perspective"><film type="hdrfilm"><integer name="width" value="4"/><integer name="height" value="4"/></film></sensor>"#;

// --- nesting ----------------------------------------------------------------------------------

/// 10⁴ nested `twosided`: the loader would recurse 10⁴ × several frames deep (a stack overflow);
/// the XML depth is checked first, without recursion.
#[test]
fn ten_thousand_nested_bsdfs_are_refused_at_the_first_too_deep_element() {
    let n = 10_000;
    let xml = format!(
        "<scene version=\"3.0.0\">\n<shape type=\"sphere\">\n{}<bsdf type=\"diffuse\"/>{}</shape></scene>",
        "<bsdf type=\"twosided\">\n".repeat(n),
        "</bsdf>".repeat(n)
    );
    let msg = load_err(&xml, Path::new("."));
    // <scene> is level 1 (line 1), <shape> 2, the k-th twosided is level k + 2 on line k + 2.
    assert!(msg.starts_with("test.xml:257:1:"), "got: {msg}");
    contains_all(&msg, &["nested 257 elements deep", "at most 256 levels"]);
}

/// 100 nested `twosided` (within the XML depth): refused at the 65th object.
#[test]
fn objects_nested_beyond_64_are_refused() {
    let n = 100;
    let xml = format!(
        "<scene version=\"3.0.0\">\n<shape type=\"sphere\">\n{}<bsdf type=\"diffuse\"/>{}</shape></scene>",
        "<bsdf type=\"twosided\">\n".repeat(n),
        "</bsdf>".repeat(n)
    );
    let msg = load_err(&xml, Path::new("."));
    assert!(msg.starts_with("test.xml:67:1:"), "got: {msg}");
    contains_all(&msg, &["nested in 64 objects", "at most 64 deep"]);
}

/// A chain of top-level BSDFs, each a `twosided` of a `<ref>` to the one before: flat XML, but
/// 10⁴ wrappers deep for the renderer (which recurses through them on every sample).
#[test]
fn a_ref_chain_deeper_than_64_is_refused() {
    let mut xml = String::from("<scene version=\"3.0.0\">\n<bsdf type=\"diffuse\" id=\"b0\"/>\n");
    for k in 1..10_000 {
        writeln!(
            xml,
            "<bsdf type=\"twosided\" id=\"b{k}\"><ref id=\"b{}\"/></bsdf>",
            k - 1
        )
        .unwrap();
    }
    xml.push_str("</scene>");
    let msg = load_err(&xml, Path::new("."));
    // b64 is the 65th object of the chain, on line 66.
    assert!(msg.starts_with("test.xml:66:1:"), "got: {msg}");
    contains_all(
        &msg,
        &["nests objects 65 deep through <ref>s", "at most 64 deep"],
    );
}

/// `blendbsdf`s of two `<ref>`s to the same BSDF, per level: the work per evaluation doubles
/// each level (2^40 here); refused when the tree passes 10⁴ objects.
#[test]
fn a_blend_tree_that_doubles_through_refs_is_refused() {
    let mut xml = String::from("<scene version=\"3.0.0\">\n<bsdf type=\"diffuse\" id=\"b0\"/>\n");
    for k in 1..=40 {
        let p = k - 1;
        writeln!(xml, "<bsdf type=\"blendbsdf\" id=\"b{k}\"><float name=\"weight\" value=\"0.5\"/><ref id=\"b{p}\"/><ref id=\"b{p}\"/></bsdf>").unwrap();
    }
    xml.push_str("</scene>");
    let msg = load_err(&xml, Path::new("."));
    // b_k holds 2^(k+1) − 1 objects: b13 is the first above 10⁴ (16383), on line 15.
    assert!(msg.starts_with("test.xml:15:1:"), "got: {msg}");
    contains_all(&msg, &["holds 16383 objects", "at most 10000 objects"]);
}

/// 30 nested `twosided` using one `Arc` for both sides: `flags()` asked both sides at every
/// level (2^30 calls, in construction too); now each wrapper answers from a stored value.
#[test]
fn thirty_nested_twosided_load_and_answer_flags_at_once() {
    let n = 30;
    let xml = format!(
        "{}<bsdf type=\"diffuse\"/>{}",
        "<bsdf type=\"twosided\">".repeat(n),
        "</bsdf>".repeat(n)
    );
    let b = load_bsdf_str(&xml).unwrap();
    for _ in 0..1000 {
        assert!(b.flags().intersects(luz_core::bsdf::BsdfFlags::TWO_SIDED));
    }
    // Nested masks and blends too.
    let xml = format!(
        "{}<bsdf type=\"diffuse\"/>{}",
        "<bsdf type=\"mask\">".repeat(n),
        "</bsdf>".repeat(n)
    );
    let b = load_bsdf_str(&xml).unwrap();
    assert!(b.flags().intersects(luz_core::bsdf::BsdfFlags::NULL));
}

// --- includes ---------------------------------------------------------------------------------

/// A 30-level chain of files each including its child twice: 2^30 includes; refused at the
/// 1001st.
#[test]
fn an_include_tree_that_doubles_is_refused_after_1000_includes() {
    let tmp = temp("include-doubling");
    let dir = tmp.path();
    for k in 0..30 {
        let body = if k == 29 {
            String::new()
        } else {
            let c = k + 1;
            format!("<include filename=\"l{c}.xml\"/>\n<include filename=\"l{c}.xml\"/>\n")
        };
        std::fs::write(
            dir.join(format!("l{k}.xml")),
            format!("<scene version=\"3.0.0\">\n{body}</scene>\n"),
        )
        .unwrap();
    }
    let msg = load_file_err(&dir.join("l0.xml"));
    contains_all(
        &msg,
        &[
            "include number 1001 of this load",
            "at most 1000 included files",
            "(in the file included at",
        ],
    );
    // The error is at an <include> element, line 2 or 3 of its file.
    assert!(
        msg.contains(".xml:2:1:") || msg.contains(".xml:3:1:"),
        "got: {msg}"
    );
}

/// A chain of 40 distinct files, each including the next: refused at depth 32.
#[test]
fn an_include_chain_deeper_than_32_is_refused() {
    let tmp = temp("include-depth");
    let dir = tmp.path();
    for k in 0..40 {
        std::fs::write(
            dir.join(format!("l{k}.xml")),
            format!(
                "<scene version=\"3.0.0\">\n<include filename=\"l{}.xml\"/>\n</scene>\n",
                k + 1
            ),
        )
        .unwrap();
    }
    let msg = load_file_err(&dir.join("l0.xml"));
    contains_all(
        &msg,
        &[
            "l32.xml:2:1:",
            "includes nested 33 deep",
            "at most 32 levels",
        ],
    );
}

/// An `<include>` of a directory: not "file not found".
#[test]
fn an_included_directory_is_named_a_directory() {
    let tmp = temp("include-dir");
    let dir = tmp.path();
    std::fs::create_dir_all(dir.join("parts.xml")).unwrap();
    let msg = load_err(
        "<scene version=\"3.0.0\">\n  <include filename=\"parts.xml\"/>\n</scene>",
        dir,
    );
    assert!(msg.starts_with("test.xml:2:3:"), "got: {msg}");
    contains_all(&msg, &["parts.xml' is a directory, not a file"]);
    assert!(!msg.contains("not found"), "got: {msg}");
}

// --- substitution -----------------------------------------------------------------------------

/// Defaults that double by substitution, 40 times (2^40 bytes): refused past 1 MiB.
#[test]
fn defaults_that_double_are_refused_past_one_mib() {
    let mut xml = String::from("<scene version=\"3.0.0\">\n<default name=\"a0\" value=\"xx\"/>\n");
    for k in 1..=40 {
        let p = k - 1;
        writeln!(xml, "<default name=\"a{k}\" value=\"$a{p}$a{p}\"/>").unwrap();
    }
    xml.push_str("</scene>");
    let msg = load_err(&xml, Path::new("."));
    // a_k is 2^(k+1) bytes: a19 is exactly 1 MiB, a20 is refused (line 22).
    assert!(msg.starts_with("test.xml:22:1:"), "got: {msg}");
    contains_all(
        &msg,
        &["'$a19$a19' expands to more than 1.0 MiB", "at most 1.0 MiB"],
    );
}

// --- files ------------------------------------------------------------------------------------

fn obj_scene(file: &str) -> String {
    format!(
        "<scene version=\"3.0.0\">\n  <shape type=\"obj\">\n    <string name=\"filename\" value=\"{file}\"/>\n  </shape>\n</scene>"
    )
}

/// A FIFO as a mesh: opening it would block until a writer comes; refused before the open.
#[test]
fn a_fifo_mesh_is_refused_without_opening_it() {
    let tmp = temp("fifo");
    let dir = tmp.path();
    let fifo = dir.join("mesh.obj");
    let ok = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success();
    assert!(ok, "mkfifo failed");
    let msg = load_err(&obj_scene("mesh.obj"), dir);
    assert!(msg.starts_with("test.xml:3:5:"), "got: {msg}");
    contains_all(&msg, &["mesh.obj' is not a regular file (a FIFO)"]);
}

/// `/dev/zero` as a mesh: never ends; refused as a device.
#[test]
fn dev_zero_as_a_mesh_is_refused() {
    let msg = load_err(&obj_scene("/dev/zero"), Path::new("."));
    assert!(msg.starts_with("test.xml:3:5:"), "got: {msg}");
    contains_all(
        &msg,
        &["mesh file '/dev/zero' is not a regular file (a character device)"],
    );
}

/// `/dev/zero` as the scene file itself, and a directory.
#[test]
fn dev_zero_or_a_directory_as_the_scene_is_refused() {
    let msg = load_file_err(Path::new("/dev/zero"));
    contains_all(
        &msg,
        &["scene file '/dev/zero' is not a regular file (a character device)"],
    );
    let tmp = temp("scene-dir");
    let dir = tmp.path();
    let msg = load_file_err(dir);
    contains_all(&msg, &["is a directory, not a file"]);
}

/// A (sparse) 5 GiB mesh and a 300 MiB scene file: refused by size before reading.
#[test]
fn files_above_the_size_caps_are_refused_before_reading() {
    let tmp = temp("sizes");
    let dir = tmp.path();
    let f = std::fs::File::create(dir.join("huge.obj")).unwrap();
    f.set_len(5 << 30).unwrap();
    let msg = load_err(&obj_scene("huge.obj"), dir);
    assert!(msg.starts_with("test.xml:3:5:"), "got: {msg}");
    contains_all(
        &msg,
        &["huge.obj' is 5.0 GiB (5368709120 bytes)", "at most 4.0 GiB"],
    );
    let scene = dir.join("huge.xml");
    std::fs::File::create(&scene)
        .unwrap()
        .set_len(300 << 20)
        .unwrap();
    let msg = load_file_err(&scene);
    contains_all(&msg, &["huge.xml' is 300.0 MiB", "at most 256.0 MiB"]);
}

/// A minimal RGB float EXR of `w`×`h` written by the exr crate.
fn write_exr(path: &Path, w: usize, h: usize) {
    use exr::prelude::*;
    write_rgb_file(path, w, h, |_, _| (0.5f32, 0.5f32, 0.5f32)).unwrap();
}

/// Rewrites the `dataWindow` and `displayWindow` of an EXR header to 100000 × 100000 pixels.
fn patch_exr_size(path: &Path) {
    let mut bytes = std::fs::read(path).unwrap();
    for name in [&b"dataWindow\0box2i\0"[..], &b"displayWindow\0box2i\0"[..]] {
        let at = bytes
            .windows(name.len())
            .position(|w| w == name)
            .expect("the attribute is in the header")
            + name.len();
        // size (i32 = 16), then xmin, ymin, xmax, ymax.
        let mut v = Vec::new();
        v.extend_from_slice(&16i32.to_le_bytes());
        for x in [0i32, 0, 99_999, 99_999] {
            v.extend_from_slice(&x.to_le_bytes());
        }
        bytes[at..at + 20].copy_from_slice(&v);
    }
    std::fs::write(path, bytes).unwrap();
}

/// An EXR whose header declares 100000² pixels (120 GB of texels): refused from the header.
#[test]
fn an_exr_declaring_huge_dimensions_is_refused_before_allocation() {
    let tmp = temp("exr");
    let dir = tmp.path();
    let path = dir.join("big.exr");
    write_exr(&path, 4, 4);
    patch_exr_size(&path);
    let xml = format!(
        "<scene version=\"3.0.0\">\n{SENSOR}\n  <shape type=\"sphere\"><bsdf type=\"diffuse\">\n    <texture type=\"bitmap\" name=\"reflectance\"><string name=\"filename\" value=\"big.exr\"/></texture>\n  </bsdf></shape>\n</scene>"
    );
    let msg = load_err(&xml, dir);
    assert!(msg.starts_with("test.xml:4:5:"), "got: {msg}");
    contains_all(
        &msg,
        &[
            "big.exr' declares 100000×100000 pixels",
            "at most 134217728 pixels",
        ],
    );
}

/// A PNG whose header declares 100000² pixels (IHDR patched, CRC fixed): refused likewise.
#[test]
fn a_png_declaring_huge_dimensions_is_refused_before_allocation() {
    let tmp = temp("png");
    let dir = tmp.path();
    let path = dir.join("big.png");
    image::RgbImage::from_raw(1, 1, vec![1, 2, 3])
        .unwrap()
        .save(&path)
        .unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    // Signature (8), chunk length (4), "IHDR" (4), width, height.
    assert_eq!(&bytes[12..16], b"IHDR");
    bytes[16..20].copy_from_slice(&100_000u32.to_be_bytes());
    bytes[20..24].copy_from_slice(&100_000u32.to_be_bytes());
    let crc = crc32(&bytes[12..29]);
    bytes[29..33].copy_from_slice(&crc.to_be_bytes());
    std::fs::write(&path, bytes).unwrap();
    let xml = format!(
        "<scene version=\"3.0.0\">\n{SENSOR}\n  <emitter type=\"envmap\">\n    <string name=\"filename\" value=\"big.png\"/>\n  </emitter>\n</scene>"
    );
    let msg = load_err(&xml, dir);
    contains_all(
        &msg,
        &[
            "big.png' declares 100000×100000 pixels",
            "at most 134217728 pixels",
        ],
    );
}

/// CRC-32 of PNG chunks (ISO 3309, polynomial 0xEDB88320).
fn crc32(data: &[u8]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for &b in data {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

// --- numbers ----------------------------------------------------------------------------------

/// A radius of 1e39: finite as f64, infinite as f32.
#[test]
fn a_radius_that_overflows_float32_is_an_error() {
    let xml = "<scene version=\"3.0.0\">\n  <shape type=\"sphere\">\n    <float name=\"radius\" value=\"1e39\"/>\n  </shape>\n</scene>";
    let msg = load_err(xml, Path::new("."));
    assert!(msg.starts_with("test.xml:3:5:"), "got: {msg}");
    contains_all(&msg, &["parameter 'radius': 1e39 overflows float32"]);
}

/// A sphere whose radius is a finite f32 but whose area 4πr² is not.
#[test]
fn a_sphere_area_that_overflows_float32_is_an_error() {
    let xml = "<scene version=\"3.0.0\">\n  <shape type=\"sphere\">\n    <float name=\"radius\" value=\"1e30\"/>\n  </shape>\n</scene>";
    let msg = load_err(xml, Path::new("."));
    assert!(msg.starts_with("test.xml:3:5:"), "got: {msg}");
    contains_all(&msg, &["area 4πr²", "overflows float32"]);
}

/// A mesh whose triangle is finite but whose area overflows: not "zero surface area".
#[test]
fn a_mesh_area_that_overflows_float32_is_an_error() {
    let tmp = temp("mesh-area");
    let dir = tmp.path();
    std::fs::write(
        dir.join("big.obj"),
        "v -3e38 -3e38 0\nv 3e38 -3e38 0\nv 0 3e38 0\nf 1 2 3\n",
    )
    .unwrap();
    let msg = load_err(&obj_scene("big.obj"), dir);
    contains_all(&msg, &["area overflows float32"]);
    assert!(!msg.contains("zero surface area"), "got: {msg}");
}

/// A `constant` emitter of radiance 1e39 (an `<rgb>` and a `<float>`): an error, not a black
/// render.
#[test]
fn a_constant_radiance_that_overflows_float32_is_an_error() {
    for (prop, col) in [("rgb", 5), ("float", 5)] {
        let xml = format!(
            "<scene version=\"3.0.0\">\n  <emitter type=\"constant\">\n    <{prop} name=\"radiance\" value=\"1e39\"/>\n  </emitter>\n</scene>"
        );
        let msg = load_err(&xml, Path::new("."));
        assert!(msg.starts_with(&format!("test.xml:3:{col}:")), "got: {msg}");
        contains_all(&msg, &["1e39 overflows float32"]);
    }
}

/// A point light's intensity of 1e39 as `<spectrum>`.
#[test]
fn a_spectrum_that_overflows_float32_is_an_error() {
    let xml = "<scene version=\"3.0.0\">\n  <emitter type=\"point\">\n    <spectrum name=\"intensity\" value=\"1e39\"/>\n  </emitter>\n</scene>";
    let msg = load_err(xml, Path::new("."));
    assert!(msg.starts_with("test.xml:3:5:"), "got: {msg}");
    contains_all(&msg, &["overflows float32"]);
}

// --- messages ---------------------------------------------------------------------------------

/// A file cut in the middle of an element: the error is where the text ends, not at 1:1.
#[test]
fn truncated_xml_reports_where_it_ends() {
    let xml =
        "<scene version=\"3.0.0\">\n  <shape type=\"sphere\">\n    <float name=\"radius\" val";
    let msg = load_err(xml, Path::new("."));
    assert!(!msg.starts_with("test.xml:1:1:"), "got: {msg}");
    assert!(msg.starts_with("test.xml:3:"), "got: {msg}");
    contains_all(&msg, &["malformed XML"]);
    // Cut after a complete element: the root is never closed.
    let xml = "<scene version=\"3.0.0\">\n  <shape type=\"sphere\">\n  </shape>\n";
    let msg = load_err(xml, Path::new("."));
    assert!(msg.starts_with("test.xml:4:1:"), "got: {msg}");
    contains_all(&msg, &["malformed XML", "<scene>"]);
}

/// A 64 MiB attribute value is shown by its first 100 characters and its length.
#[test]
fn a_64_mib_attribute_is_not_echoed_whole() {
    let big = "9".repeat(64 << 20) + "x";
    let xml = format!(
        "<scene version=\"3.0.0\">\n  <shape type=\"sphere\">\n    <float name=\"radius\" value=\"{big}\"/>\n  </shape>\n</scene>"
    );
    let msg = load_err(&xml, Path::new("."));
    assert!(
        msg.starts_with("test.xml:3:5:"),
        "got: {}",
        &msg[..msg.len().min(300)]
    );
    assert!(msg.len() < 1000, "the message is {} bytes", msg.len());
    contains_all(&msg, &["… (67108865 bytes)", "is not a finite number"]);
}

/// Non-UTF-8 bytes: the error is at the line:col of the first invalid byte.
#[test]
fn non_utf8_bytes_are_reported_at_their_position() {
    let tmp = temp("utf8");
    let dir = tmp.path();
    let path = dir.join("latin1.xml");
    let mut bytes = b"<scene version=\"3.0.0\">\n  <!-- caf".to_vec();
    bytes.push(0xE9); // é in Latin-1
    bytes.extend_from_slice(b" -->\n</scene>\n");
    std::fs::write(&path, bytes).unwrap();
    let msg = load_file_err(&path);
    assert!(msg.contains("latin1.xml:2:11:"), "got: {msg}");
    contains_all(&msg, &["not valid UTF-8: byte 0xe9"]);
}

// --- inputs -----------------------------------------------------------------------------------

/// `input_files` lists the scene, its includes and the files plugins read, canonicalized.
#[test]
fn input_files_lists_every_file_read() {
    let tmp = temp("inputs");
    let dir = tmp.path();
    std::fs::write(dir.join("tri.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    std::fs::write(
        dir.join("part.xml"),
        "<scene version=\"3.0.0\"><shape type=\"obj\"><string name=\"filename\" value=\"tri.obj\"/></shape></scene>",
    )
    .unwrap();
    std::fs::write(
        dir.join("main.xml"),
        format!("<scene version=\"3.0.0\">{SENSOR}<include filename=\"part.xml\"/></scene>"),
    )
    .unwrap();
    let loaded = load_file(&dir.join("main.xml"), &[]).unwrap();
    let canon = |f: &str| dir.join(f).canonicalize().unwrap();
    assert_eq!(
        loaded.input_files,
        vec![canon("main.xml"), canon("part.xml"), canon("tri.obj")]
    );
}

/// Shapes reaching beyond 1e18 (a sphere of radius 1e13 and a rectangle scaled 1e20 crashed
/// obvhs' CWBVH conversion) are refused with their position: float32 ray–triangle products
/// overflow there. A thin sliver (finite area) and a small sphere far away.
#[test]
fn shapes_beyond_1e18_are_refused() {
    let xml = "<scene version=\"3.0.0\"><sensor type=\"perspective\"/>\n<shape type=\"rectangle\"><transform name=\"to_world\"><scale x=\"3e18\" y=\"1e-9\"/></transform></shape>\n</scene>";
    let e = luz_scene::load_str(xml, "big.xml", std::path::Path::new("."), &[])
        .err()
        .expect("refused")
        .to_string();
    assert!(
        e.starts_with("big.xml:2:1:") && e.contains("beyond ±1e18"),
        "{e}"
    );
    let ok = xml.replace("3e18", "3e17");
    assert!(luz_scene::load_str(&ok, "big.xml", std::path::Path::new("."), &[]).is_ok());
    let far = "<scene version=\"3.0.0\"><sensor type=\"perspective\"/>\n<shape type=\"sphere\"><point name=\"center\" x=\"5e18\" y=\"0\" z=\"0\"/></shape>\n</scene>";
    let e = luz_scene::load_str(far, "far.xml", std::path::Path::new("."), &[])
        .err()
        .expect("refused")
        .to_string();
    assert!(
        e.starts_with("far.xml:2:1:") && e.contains("beyond ±1e18"),
        "{e}"
    );
    // An instance scaling its group beyond the limit.
    let inst = "<scene version=\"3.0.0\"><sensor type=\"perspective\"/><shape type=\"shapegroup\" id=\"g\"><shape type=\"sphere\"/></shape>\n<shape type=\"instance\"><ref id=\"g\"/><transform name=\"to_world\"><scale x=\"1e19\"/></transform></shape>\n</scene>";
    let e = luz_scene::load_str(inst, "inst.xml", std::path::Path::new("."), &[])
        .err()
        .expect("refused")
        .to_string();
    assert!(
        e.starts_with("inst.xml:2:1:") && e.contains("the instance reaches"),
        "{e}"
    );
}

/// Millions of tiny elements (a few MiB of `<a/>`) would take gigabytes in the XML tree: the
/// node count is capped, with a message naming the file and the limit.
#[test]
fn millions_of_xml_nodes_are_refused() {
    let xml = format!(
        "<scene version=\"3.0.0\">{}</scene>",
        "<a/>".repeat(4_000_001)
    );
    let e = luz_scene::load_str(&xml, "many.xml", std::path::Path::new("."), &[])
        .err()
        .expect("refused")
        .to_string();
    assert!(
        e.starts_with("many.xml: the file holds more than 4000000 XML nodes"),
        "{e}"
    );
}
