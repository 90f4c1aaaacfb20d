//! Wavefront OBJ reader.
//!
//! Follows Mitsuba 3's OBJ loader: every distinct (position, texcoord, normal)
//! index tuple becomes one vertex, all objects and groups of the file end up in
//! one mesh, polygons are split into fans, and materials are ignored.
//!
//! Before `tobj` parses the file, a light pass over the text checks the lines
//! `tobj` would otherwise reject without a line number (or accept wrongly) and
//! blanks the statements that play no part in a single merged mesh (`o`, `g`,
//! `s`, `l`, `mtllib`, `usemtl`). With those gone `tobj` sees one model, so the
//! vertex tuples are shared across the whole file just as in Mitsuba.

use std::io::Read;
use std::path::Path;

use glam::{Vec2, Vec3};

use super::MeshData;

/// Reads an OBJ file into one triangle mesh.
///
/// With `flip_tex_coords` (Mitsuba's default for OBJ) every texture
/// coordinate `(u, v)` becomes `(u, 1 - v)`. Normals and texture coordinates
/// are returned only when every vertex of the file has them.
pub fn read_obj(path: &Path, flip_tex_coords: bool) -> Result<MeshData, String> {
    let shown = path.display();
    let mut bytes = Vec::new();
    super::open(path)?
        .take(luz_core::props::MAX_MESH_BYTES)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("cannot read OBJ file '{shown}': {e}"))?;
    let text = String::from_utf8_lossy(&bytes);
    let cleaned = prepare(&text).map_err(|e| format!("invalid OBJ file '{shown}': {e}"))?;

    let options = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    // Materials are not used; a loader that finds none keeps a missing .mtl harmless.
    let (models, _materials) = tobj::load_obj_buf(&mut cleaned.as_bytes(), &options, |_| {
        Ok((Vec::new(), Default::default()))
    })
    .map_err(|e| format!("cannot parse OBJ file '{shown}': {e}"))?;

    let mesh = merge_models(&models, flip_tex_coords)
        .map_err(|e| format!("invalid OBJ file '{shown}': {e}"))?;
    super::validate(&mesh, path)?;
    Ok(mesh)
}

/// Joins the models `tobj` returned into one mesh, offsetting their indices.
fn merge_models(models: &[tobj::Model], flip_tex_coords: bool) -> Result<MeshData, String> {
    let mut all_normals = true;
    let mut all_uvs = true;
    let mut vertex_total = 0usize;
    for model in models {
        let mesh = &model.mesh;
        let count = mesh.positions.len() / 3;
        vertex_total += count;
        all_normals &= mesh.normals.len() == 3 * count;
        all_uvs &= mesh.texcoords.len() == 2 * count;
    }
    if u32::try_from(vertex_total).is_err() {
        return Err(format!(
            "{vertex_total} vertices are more than a mesh can index"
        ));
    }

    let mut out = MeshData {
        positions: Vec::with_capacity(vertex_total),
        normals: all_normals.then(|| Vec::with_capacity(vertex_total)),
        uvs: all_uvs.then(|| Vec::with_capacity(vertex_total)),
        triangles: Vec::new(),
    };
    for model in models {
        let mesh = &model.mesh;
        // Fits: vertex_total was checked above and this is a partial sum of it.
        let offset = out.positions.len() as u32;
        let count = mesh.positions.len() / 3;
        out.positions.extend(
            mesh.positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0], p[1], p[2])),
        );
        if let Some(normals) = out.normals.as_mut() {
            normals.extend(
                mesh.normals
                    .chunks_exact(3)
                    .map(|n| Vec3::new(n[0], n[1], n[2])),
            );
        }
        if let Some(uvs) = out.uvs.as_mut() {
            uvs.extend(mesh.texcoords.chunks_exact(2).map(|t| {
                let v = if flip_tex_coords { 1.0 - t[1] } else { t[1] };
                Vec2::new(t[0], v)
            }));
        }
        if mesh.indices.len() % 3 != 0 {
            return Err(format!(
                "object '{}' has {} face indices, not a whole number of triangles",
                model.name,
                mesh.indices.len()
            ));
        }
        for tri in mesh.indices.chunks_exact(3) {
            if let Some(&bad) = tri.iter().find(|&&i| i as usize >= count) {
                return Err(format!(
                    "object '{}' refers to vertex {bad} out of range ({count} vertices)",
                    model.name
                ));
            }
            out.triangles
                .push([tri[0] + offset, tri[1] + offset, tri[2] + offset]);
        }
    }
    Ok(out)
}

/// How many `v`, `vt` and `vn` statements a file has.
#[derive(Clone, Copy, Default)]
struct Counts {
    positions: usize,
    texcoords: usize,
    normals: usize,
}

/// Checks the statements of an OBJ text and returns the text to hand to `tobj`,
/// with the statements that do not matter for one merged mesh blanked out
/// (kept as empty lines, so line numbers stay the same).
fn prepare(text: &str) -> Result<String, String> {
    let mut totals = Counts::default();
    for line in text.lines() {
        match line.split_whitespace().next() {
            Some("v") => totals.positions += 1,
            Some("vt") => totals.texcoords += 1,
            Some("vn") => totals.normals += 1,
            _ => {}
        }
    }

    let mut out = String::with_capacity(text.len());
    let mut seen = Counts::default();
    for (number, line) in text.lines().enumerate() {
        let number = number + 1;
        let mut words = line.split_whitespace();
        let keep = match words.next() {
            Some("v") => {
                check_floats(words, 3, "vertex position", number, line)?;
                seen.positions += 1;
                true
            }
            Some("vt") => {
                check_floats(words, 2, "texture coordinate", number, line)?;
                seen.texcoords += 1;
                true
            }
            Some("vn") => {
                check_floats(words, 3, "vertex normal", number, line)?;
                seen.normals += 1;
                true
            }
            Some("f") => {
                check_face(words, &seen, &totals, number)?;
                true
            }
            Some("o" | "g" | "s" | "l" | "p" | "mtllib" | "usemtl") => false,
            _ => true,
        };
        if keep {
            out.push_str(line);
        }
        out.push('\n');
    }
    Ok(out)
}

/// Requires the first `n` words to be numbers.
fn check_floats<'a>(
    mut words: impl Iterator<Item = &'a str>,
    n: usize,
    what: &str,
    number: usize,
    line: &str,
) -> Result<(), String> {
    for k in 0..n {
        match words.next() {
            Some(word) if word.parse::<f32>().is_ok() => {}
            Some(word) => {
                return Err(format!(
                    "line {number}: malformed number '{word}' in {what} '{}'",
                    line.trim()
                ));
            }
            None => {
                return Err(format!(
                    "line {number}: {what} '{}' has {k} numbers, {n} are needed",
                    line.trim()
                ));
            }
        }
    }
    Ok(())
}

/// Checks one `f` statement: at least three corners, each `v`, `v/vt`,
/// `v//vn` or `v/vt/vn` with indices that refer to existing data.
///
/// Positive indices may refer to data defined later in the file; negative
/// (relative) ones count back from the data defined so far.
fn check_face<'a>(
    words: impl Iterator<Item = &'a str>,
    seen: &Counts,
    totals: &Counts,
    number: usize,
) -> Result<(), String> {
    let mut corners = 0usize;
    for word in words {
        corners += 1;
        let mut parts = word.split('/');
        let kinds = [
            ("vertex", seen.positions, totals.positions),
            ("texture coordinate", seen.texcoords, totals.texcoords),
            ("normal", seen.normals, totals.normals),
        ];
        for (slot, (what, so_far, total)) in kinds.into_iter().enumerate() {
            let Some(part) = parts.next() else { break };
            if part.is_empty() {
                if slot == 0 {
                    return Err(format!(
                        "line {number}: face corner '{word}' has no vertex index"
                    ));
                }
                continue;
            }
            let index: i64 = part.parse().map_err(|_| {
                format!("line {number}: malformed index '{part}' in face corner '{word}'")
            })?;
            let in_range = if index > 0 {
                usize::try_from(index).is_ok_and(|i| i <= total)
            } else if index < 0 {
                usize::try_from(index.unsigned_abs()).is_ok_and(|i| i <= so_far)
            } else {
                false
            };
            if !in_range {
                let defined = if index < 0 { so_far } else { total };
                return Err(format!(
                    "line {number}: face {what} index {index} is out of range \
                     ({defined} {what}s defined)"
                ));
            }
        }
        if parts.next().is_some() {
            return Err(format!(
                "line {number}: face corner '{word}' has more than three indices"
            ));
        }
    }
    if corners < 3 {
        return Err(format!(
            "line {number}: face has {corners} vertices, at least 3 are needed"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;
    use std::sync::atomic::{AtomicUsize, Ordering};

    fn fixture(name: &str) -> PathBuf {
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/meshes/")).join(name)
    }

    /// A file in the temp dir that is removed when dropped.
    struct TempFile(PathBuf);

    impl TempFile {
        fn new(name: &str, contents: &str) -> Self {
            static NEXT: AtomicUsize = AtomicUsize::new(0);
            let unique = NEXT.fetch_add(1, Ordering::Relaxed);
            let path = std::env::temp_dir().join(format!(
                "luz-obj-test-{}-{unique}-{name}",
                std::process::id()
            ));
            std::fs::write(&path, contents).expect("write temp file");
            TempFile(path)
        }
    }

    impl Drop for TempFile {
        fn drop(&mut self) {
            let _ = std::fs::remove_file(&self.0);
        }
    }

    fn read_err(name: &str, contents: &str) -> (String, String) {
        let file = TempFile::new(name, contents);
        let err = read_obj(&file.0, true).expect_err("reading should fail");
        let shown = file.0.display().to_string();
        assert!(
            err.contains(&shown),
            "error '{err}' does not name '{shown}'"
        );
        (err, shown)
    }

    #[test]
    fn smooth_sphere_has_normals_and_uvs() {
        let mesh = read_obj(&fixture("sphere_smooth.obj"), true).unwrap();
        // 7 rings of 17 (seam doubled) plus 16 corners at each pole.
        assert_eq!(mesh.positions.len(), 151);
        assert_eq!(mesh.triangles.len(), 224);
        let normals = mesh.normals.as_ref().expect("normals");
        let uvs = mesh.uvs.as_ref().expect("uvs");
        assert_eq!(normals.len(), 151);
        assert_eq!(uvs.len(), 151);
        for (p, n) in mesh.positions.iter().zip(normals) {
            assert!((p.length() - 1.0).abs() < 1e-4);
            assert!((*p - *n).length() < 1e-4);
        }
        for t in &mesh.triangles {
            for &i in t {
                assert!((i as usize) < mesh.positions.len());
            }
        }
    }

    #[test]
    fn smooth_sphere_faces_point_outward() {
        let mesh = read_obj(&fixture("sphere_smooth.obj"), true).unwrap();
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
            let n = (b - a).cross(c - a);
            assert!(n.dot(a + b + c) > 0.0);
        }
    }

    #[test]
    fn uv_flip() {
        let flipped = read_obj(&fixture("sphere_smooth.obj"), true).unwrap();
        let plain = read_obj(&fixture("sphere_smooth.obj"), false).unwrap();
        let (f, p) = (flipped.uvs.unwrap(), plain.uvs.unwrap());
        assert_eq!(f.len(), p.len());
        for (a, b) in f.iter().zip(&p) {
            assert_eq!(a.x, b.x);
            assert!((a.y - (1.0 - b.y)).abs() < 1e-6);
        }
        // The top pole (y = 1) has v = 1 in the file, so v = 0 once flipped.
        let top = plain.positions.iter().position(|p| p.y > 0.9999).unwrap();
        assert!((p[top].y - 1.0).abs() < 1e-6);
        assert!(f[top].y.abs() < 1e-6);
    }

    #[test]
    fn flat_sphere_shares_vertices_and_has_no_normals() {
        let mesh = read_obj(&fixture("sphere_flat.obj"), true).unwrap();
        assert_eq!(mesh.positions.len(), 114);
        // 32 pole triangles + 96 quads split in two.
        assert_eq!(mesh.triangles.len(), 224);
        assert!(mesh.normals.is_none());
        assert!(mesh.uvs.is_none());
    }

    #[test]
    fn polygons_become_fans() {
        let file = TempFile::new(
            "pentagon.obj",
            "v 0 0 0\nv 1 0 0\nv 2 1 0\nv 1 2 0\nv 0 1 0\nf 1 2 3 4 5\n",
        );
        let mesh = read_obj(&file.0, true).unwrap();
        assert_eq!(mesh.positions.len(), 5);
        assert_eq!(mesh.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 3, 4]]);
    }

    #[test]
    fn objects_merge_and_missing_mtl_is_ignored() {
        let text = "mtllib does_not_exist.mtl\n\
                    o first\nusemtl red\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n\
                    o second\nusemtl blue\nv 0 0 1\nv 1 0 1\nv 0 1 1\nf 4 5 6\nf -3 -2 -1\n\
                    g third\nl 1 2 3\nf 1 2 3\n";
        let file = TempFile::new("two_objects.obj", text);
        let mesh = read_obj(&file.0, true).unwrap();
        // The `l` line is no face; the last face reuses the first object's vertices.
        assert_eq!(mesh.positions.len(), 6);
        assert_eq!(mesh.triangles.len(), 4);
        assert_eq!(mesh.triangles[1], [3, 4, 5]);
        assert_eq!(mesh.triangles[2], [3, 4, 5]);
        assert_eq!(mesh.triangles[3], [0, 1, 2]);
        assert_eq!(mesh.positions[4], Vec3::new(1.0, 0.0, 1.0));
    }

    #[test]
    fn same_position_with_other_texcoord_is_another_vertex() {
        let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
                    vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\n\
                    f 1/1 2/2 3/3\nf 1/5 3/3 4/4\n";
        let file = TempFile::new("uv_split.obj", text);
        let mesh = read_obj(&file.0, false).unwrap();
        assert_eq!(mesh.positions.len(), 5);
        let uvs = mesh.uvs.unwrap();
        assert_eq!(uvs[3], Vec2::new(0.5, 0.5));
        assert!(mesh.normals.is_none());
    }

    #[test]
    fn partial_normals_are_dropped() {
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 1\n\
                    f 1//1 2//1 3//1\nf 2 4 3\n";
        let file = TempFile::new("partial_normals.obj", text);
        let mesh = read_obj(&file.0, true).unwrap();
        // (2, -, 1) and (2, -, -) are different vertices, as are those of 3.
        assert_eq!(mesh.positions.len(), 6);
        assert!(mesh.normals.is_none());
    }

    #[test]
    fn missing_file() {
        let path = std::env::temp_dir().join("luz-obj-test-no-such-file.obj");
        let err = read_obj(&path, true).unwrap_err();
        assert!(err.starts_with("cannot read mesh file '"), "{err}");
        assert!(err.contains(&path.display().to_string()), "{err}");
    }

    #[test]
    fn malformed_number() {
        let (err, _) = read_err("bad_number.obj", "v 0 0 0\nv 1 x 0\nv 0 1 0\nf 1 2 3\n");
        assert!(
            err.contains("line 2") && err.contains("malformed number 'x'"),
            "{err}"
        );
    }

    #[test]
    fn too_few_coordinates() {
        let (err, _) = read_err("short_vertex.obj", "v 0 0\nf 1 1 1\n");
        assert!(
            err.contains("line 1") && err.contains("3 are needed"),
            "{err}"
        );
    }

    #[test]
    fn index_out_of_range() {
        let (err, _) = read_err("out_of_range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n");
        assert!(
            err.contains("line 4") && err.contains("out of range"),
            "{err}"
        );
        let (err, _) = read_err("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n");
        assert!(err.contains("out of range"), "{err}");
        let (err, _) = read_err("relative.obj", "v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n");
        assert!(
            err.contains("line 3") && err.contains("out of range"),
            "{err}"
        );
        let (err, _) = read_err("texcoord.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n");
        assert!(
            err.contains("texture coordinate index 1 is out of range"),
            "{err}"
        );
    }

    #[test]
    fn face_with_two_vertices() {
        let (err, _) = read_err("line_face.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n");
        assert!(
            err.contains("line 3") && err.contains("at least 3"),
            "{err}"
        );
    }

    #[test]
    fn malformed_face_index() {
        let (err, _) = read_err("bad_face.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 three\n");
        assert!(err.contains("malformed index 'three'"), "{err}");
        let (err, _) = read_err(
            "four_part.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1/1 2 3\n",
        );
        assert!(err.contains("more than three indices"), "{err}");
    }

    #[test]
    fn empty_file() {
        let (err, _) = read_err("empty.obj", "");
        assert!(err.contains("no triangles"), "{err}");
        let (err, _) = read_err("no_faces.obj", "# only vertices\nv 0 0 0\nv 1 0 0\n");
        assert!(err.contains("no triangles"), "{err}");
    }

    #[test]
    fn non_finite_coordinates() {
        let (err, _) = read_err("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
        assert!(err.contains("non-finite position"), "{err}");
        let (err, _) = read_err("inf.obj", "v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n");
        assert!(err.contains("non-finite position"), "{err}");
    }
}
