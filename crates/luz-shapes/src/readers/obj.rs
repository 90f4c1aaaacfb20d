//! Wavefront OBJ reader.
//!
//! Follows Mitsuba 3's OBJ loader: every distinct (position, texcoord, normal)
//! index tuple becomes one vertex, all objects and groups of the file end up in
//! one mesh, polygons are split into fans, and materials are ignored.
//!
//! Two passes over the text: the first reads the `v`, `vt` and `vn` statements
//! (so that a face may name data defined after it, as OBJ allows), the second
//! the faces, each corner checked against the data defined so far (relative
//! indices) or in all (absolute ones). Vertices are numbered in the order the
//! faces first name them. Both passes read pieces of the text (about 1 MiB of whole lines
//! each) in parallel and join them in file order, so the mesh and the first error reported
//! are the serial reading's; files with texture coordinates or normals number their vertex
//! tuples serially. Every problem names its line. `o`, `g`, `s`, `l`,
//! `p`, `mtllib`, `usemtl` and unknown statements play no part in one merged
//! mesh and are skipped.

use std::collections::HashMap;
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
    // UTF-8 checked by the standard library's fast validation; only a file that fails it
    // takes the (byte-by-byte, several times slower) lossy conversion.
    let text = match std::str::from_utf8(&bytes) {
        Ok(text) => std::borrow::Cow::Borrowed(text),
        Err(_) => String::from_utf8_lossy(&bytes),
    };
    let mesh = read_text(&text, PIECE_BYTES, flip_tex_coords)
        .map_err(|e| format!("invalid OBJ file '{shown}': {e}"))?;
    super::validate(&mesh, path)?;
    Ok(mesh)
}

/// The mesh of an OBJ text, read in pieces of about `piece_bytes` bytes.
fn read_text(text: &str, piece_bytes: usize, flip_tex_coords: bool) -> Result<MeshData, String> {
    let pieces = pieces(text, piece_bytes);
    let data = read_data(&pieces)?;
    read_faces(&pieces, &data, flip_tex_coords)
}

/// How many `v`, `vt` and `vn` statements a file has.
#[derive(Clone, Copy, Default)]
struct Counts {
    positions: usize,
    texcoords: usize,
    normals: usize,
}

/// The vertex data of a file, in file order.
#[derive(Default)]
struct Data {
    positions: Vec<Vec3>,
    texcoords: Vec<Vec2>,
    normals: Vec<Vec3>,
}

/// Text pieces of about this many bytes are read in parallel.
const PIECE_BYTES: usize = 1 << 20;

/// A run of whole lines of the file and the number of its first line (1-based).
#[derive(Clone, Copy)]
struct Piece<'a> {
    text: &'a str,
    first_line: usize,
}

/// The text cut after a line end every `size` bytes or so. Each pass reads the pieces in
/// parallel and joins their results in file order, so the result, and the first error in line
/// order, are the serial reading's.
fn pieces(text: &str, size: usize) -> Vec<Piece<'_>> {
    use rayon::prelude::*;
    let bytes = text.as_bytes();
    let mut cuts = vec![0];
    let mut start = 0;
    while start < bytes.len() {
        let from = (start + size.max(1)).min(bytes.len());
        // After a '\n' (one byte, never inside a UTF-8 sequence): a char boundary.
        start = bytes[from..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |k| from + k + 1);
        cuts.push(start);
    }
    let texts: Vec<&str> = cuts.windows(2).map(|w| &text[w[0]..w[1]]).collect();
    let newlines: Vec<usize> = texts
        .par_iter()
        .map(|t| t.bytes().filter(|&b| b == b'\n').count())
        .collect();
    let mut first_line = 1;
    texts
        .into_iter()
        .zip(newlines)
        .map(|(text, n)| {
            let piece = Piece { text, first_line };
            first_line += n;
            piece
        })
        .collect()
}

impl Data {
    fn counts(&self) -> Counts {
        Counts {
            positions: self.positions.len(),
            texcoords: self.texcoords.len(),
            normals: self.normals.len(),
        }
    }
}

/// The first pass: every `v`, `vt` and `vn` statement, checked; the pieces in parallel.
fn read_data(pieces: &[Piece]) -> Result<Data, String> {
    use rayon::prelude::*;
    let parts: Vec<Result<Data, String>> = pieces.par_iter().map(read_piece_data).collect();
    let mut data = Data::default();
    for part in parts {
        let part = part?;
        data.positions.extend_from_slice(&part.positions);
        data.texcoords.extend_from_slice(&part.texcoords);
        data.normals.extend_from_slice(&part.normals);
    }
    Ok(data)
}

/// The `v`, `vt` and `vn` statements of one piece.
fn read_piece_data(piece: &Piece) -> Result<Data, String> {
    let mut data = Data::default();
    for (k, line) in piece.text.lines().enumerate() {
        let number = piece.first_line + k;
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => data.positions.push(position(words, number, line)?),
            Some("vt") => {
                let [u, v, _] = floats(&mut words, 2, "texture coordinate", number, line)?;
                data.texcoords.push(Vec2::new(u, v));
            }
            Some("vn") => {
                let n = floats(&mut words, 3, "vertex normal", number, line)?;
                data.normals.push(Vec3::from_array(n));
            }
            _ => {}
        }
    }
    Ok(data)
}

/// A `v` statement: x y z, then nothing, a weight w that divides them, or an r g b colour
/// (ignored), as `tobj` (the reader luz used before) reads it.
fn position<'a>(
    mut words: impl Iterator<Item = &'a str>,
    number: usize,
    line: &str,
) -> Result<Vec3, String> {
    let p = Vec3::from_array(floats(&mut words, 3, "vertex position", number, line)?);
    let rest: Vec<&str> = words.collect();
    match rest[..] {
        [] => Ok(p),
        [w] => match w.parse::<f32>() {
            Ok(w) if w != 0.0 => Ok(p / w),
            Ok(_) => Err(format!(
                "line {number}: vertex position '{}' has a weight w of 0",
                line.trim()
            )),
            Err(_) => Err(format!(
                "line {number}: malformed number '{w}' in vertex position '{}'",
                line.trim()
            )),
        },
        [_, _, _] => Ok(p),
        _ => Err(format!(
            "line {number}: vertex position '{}' has {} numbers; x y z, x y z w or \
             x y z r g b are supported",
            line.trim(),
            3 + rest.len()
        )),
    }
}

/// The first `n` (up to 3) words as numbers; the rest of the array is 0.
fn floats<'a>(
    words: &mut impl Iterator<Item = &'a str>,
    n: usize,
    what: &str,
    number: usize,
    line: &str,
) -> Result<[f32; 3], String> {
    let mut out = [0.0; 3];
    for (k, slot) in out.iter_mut().enumerate().take(n) {
        match words.next() {
            Some(word) => {
                *slot = word.parse::<f32>().map_err(|_| {
                    format!(
                        "line {number}: malformed number '{word}' in {what} '{}'",
                        line.trim()
                    )
                })?;
            }
            None => {
                return Err(format!(
                    "line {number}: {what} '{}' has {k} numbers, {n} are needed",
                    line.trim()
                ));
            }
        }
    }
    Ok(out)
}

/// No texture coordinate or normal index in a corner.
const NONE: u32 = u32::MAX;

/// The second pass: the faces, as fans of triangles over the vertex tuples they name. Files
/// with positions only (the common large case) are read in parallel: each piece writes its
/// triangles, as position indices, into its own part of the triangle list; then one serial
/// walk numbers the vertices in first-use order, as the serial reader does.
fn read_faces(pieces: &[Piece], data: &Data, flip_tex_coords: bool) -> Result<MeshData, String> {
    use rayon::prelude::*;
    let totals = data.counts();
    if totals.texcoords != 0 || totals.normals != 0 || totals.positions >= NONE as usize {
        return read_faces_serial(pieces, data, flip_tex_coords);
    }
    // The positions defined before each piece (for relative indices) and its triangle count.
    let scans: Vec<(usize, usize)> = pieces
        .par_iter()
        .map(|p| {
            let (mut v, mut t) = (0, 0);
            for line in p.text.lines() {
                let mut words = line.split_whitespace();
                match words.next() {
                    Some("v") => v += 1,
                    Some("f") => t += words.count().saturating_sub(2),
                    _ => {}
                }
            }
            (v, t)
        })
        .collect();
    let mut triangles = vec![[0u32; 3]; scans.iter().map(|s| s.1).sum()];
    let mut parts = Vec::with_capacity(pieces.len());
    let (mut rest, mut seen) = (&mut triangles[..], 0);
    for (piece, &(v, t)) in pieces.iter().zip(&scans) {
        let (part, tail) = rest.split_at_mut(t);
        parts.push((piece, seen, part));
        (rest, seen) = (tail, seen + v);
    }
    let results: Vec<Result<(), String>> = parts
        .into_par_iter()
        .map(|(piece, seen, part)| piece_triangles(piece, seen, totals, part))
        .collect();
    results.into_iter().collect::<Result<(), String>>()?;
    // Vertex numbers in first-use order; fan order meets a face's corners in its own order.
    let mut number = vec![NONE; totals.positions];
    let mut mesh = MeshData::default();
    for c in triangles.iter_mut().flatten() {
        let slot = &mut number[*c as usize];
        if *slot == NONE {
            *slot = mesh.positions.len() as u32;
            mesh.positions.push(data.positions[*c as usize]);
        }
        *c = *slot;
    }
    mesh.triangles = triangles;
    Ok(mesh)
}

/// One piece's faces of a positions-only file as fans of position indices into `out`, which
/// holds exactly as many triangles as the piece's faces make; `seen` positions precede it.
fn piece_triangles(
    piece: &Piece,
    mut seen: usize,
    totals: Counts,
    out: &mut [[u32; 3]],
) -> Result<(), String> {
    let mut corners: Vec<u32> = Vec::new();
    let mut fans = Vec::new();
    let mut next = 0;
    for (k, line) in piece.text.lines().enumerate() {
        let number = piece.first_line + k;
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => seen += 1,
            Some("f") => {
                corners.clear();
                let so_far = Counts {
                    positions: seen,
                    ..Counts::default()
                };
                for word in words {
                    corners.push(corner(word, &so_far, &totals, number)?[0]);
                }
                if corners.len() < 3 {
                    return Err(format!(
                        "line {number}: face has {} vertices, at least 3 are needed",
                        corners.len()
                    ));
                }
                fans.clear();
                super::fan(&corners, &mut fans);
                out[next..next + fans.len()].copy_from_slice(&fans);
                next += fans.len();
            }
            _ => {}
        }
    }
    Ok(())
}

/// Every line of the pieces with its number, in file order.
fn numbered_lines<'a>(pieces: &'a [Piece<'a>]) -> impl Iterator<Item = (usize, &'a str)> + 'a {
    pieces.iter().flat_map(|p| {
        p.text
            .lines()
            .enumerate()
            .map(move |(k, line)| (p.first_line + k, line))
    })
}

/// The second pass, serially, for files with texture coordinates or normals (and the
/// positions-only files too large for the parallel pass's vertex table): the faces, as fans of
/// triangles over the vertex tuples they name.
fn read_faces_serial(
    pieces: &[Piece],
    data: &Data,
    flip_tex_coords: bool,
) -> Result<MeshData, String> {
    let totals = data.counts();
    // Vertex numbers of (position, texcoord, normal) index tuples, in first-use order.
    let mut map: HashMap<[u32; 3], u32> = HashMap::new();
    let mut mesh = MeshData::default();
    let mut normals = Vec::new();
    let mut uvs = Vec::new();
    let (mut all_normals, mut all_uvs) = (true, true);
    let mut seen = Counts::default();
    let mut corners: Vec<u32> = Vec::new();
    for (number, line) in numbered_lines(pieces) {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => seen.positions += 1,
            Some("vt") => seen.texcoords += 1,
            Some("vn") => seen.normals += 1,
            Some("f") => {
                corners.clear();
                for word in words {
                    let tuple = corner(word, &seen, &totals, number)?;
                    let next = mesh.positions.len() as u32;
                    let slot = map.entry(tuple).or_insert(NONE);
                    if *slot == NONE {
                        if next == NONE {
                            return Err(format!(
                                "line {number}: more vertices than a mesh can index"
                            ));
                        }
                        *slot = next;
                        mesh.positions.push(data.positions[tuple[0] as usize]);
                        match tuple[1] {
                            NONE => all_uvs = false,
                            t => {
                                let uv = data.texcoords[t as usize];
                                let v = if flip_tex_coords { 1.0 - uv.y } else { uv.y };
                                uvs.push(Vec2::new(uv.x, v));
                            }
                        }
                        match tuple[2] {
                            NONE => all_normals = false,
                            n => normals.push(data.normals[n as usize]),
                        }
                    }
                    corners.push(*slot);
                }
                if corners.len() < 3 {
                    return Err(format!(
                        "line {number}: face has {} vertices, at least 3 are needed",
                        corners.len()
                    ));
                }
                super::fan(&corners, &mut mesh.triangles);
            }
            _ => {}
        }
    }
    mesh.normals = (all_normals && !mesh.positions.is_empty()).then_some(normals);
    mesh.uvs = (all_uvs && !mesh.positions.is_empty()).then_some(uvs);
    Ok(mesh)
}

/// One face corner, `v`, `v/vt`, `v//vn` or `v/vt/vn`, as 0-based indices into the file's
/// data ([`NONE`] where absent), checked to refer to existing data.
///
/// Positive indices may refer to data defined later in the file; negative
/// (relative) ones count back from the data defined so far.
fn corner(word: &str, seen: &Counts, totals: &Counts, number: usize) -> Result<[u32; 3], String> {
    let mut out = [NONE; 3];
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
        // 0-based; in range of what a u32 vertex list can hold, since `total` counts lines.
        let resolved = if index > 0 {
            usize::try_from(index)
                .ok()
                .filter(|&i| i <= total)
                .map(|i| i - 1)
        } else if index < 0 {
            usize::try_from(index.unsigned_abs())
                .ok()
                .filter(|&i| i <= so_far)
                .map(|i| so_far - i)
        } else {
            None
        };
        match resolved.and_then(|i| u32::try_from(i).ok()) {
            Some(i) => out[slot] = i,
            None => {
                let defined = if index < 0 { so_far } else { total };
                return Err(format!(
                    "line {number}: face {what} index {index} is out of range \
                     ({defined} {what}s defined)"
                ));
            }
        }
    }
    if parts.next().is_some() {
        return Err(format!(
            "line {number}: face corner '{word}' has more than three indices"
        ));
    }
    Ok(out)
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

    /// An OBJ text with polygons, shared and unused positions, relative and absolute indices,
    /// faces before the data they name, comments and CRLF lines; with `attributes`, texture
    /// coordinates and normals too.
    fn generated_obj(seed: u64, attributes: bool) -> String {
        let mut state = seed;
        let mut next = |n: u64| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) % n
        };
        let mut text = String::from("# generated\r\n");
        let mut defined = 0u64;
        for k in 0..400u64 {
            match next(4) {
                0 | 1 => {
                    text += &format!("v {} {} {}\n", next(100), next(100), k);
                    if attributes {
                        text += &format!("vt 0.{} 0.{}\nvn 0 0 1\n", next(10), next(10));
                    }
                    defined += 1;
                }
                2 if defined >= 3 => {
                    text += "f";
                    for _ in 0..3 + next(3) {
                        let i = next(defined) + 1;
                        let word = if next(2) == 0 {
                            format!("{i}")
                        } else {
                            format!("-{}", defined + 1 - i)
                        };
                        text += &if attributes {
                            format!(" {word}/{word}/{word}")
                        } else {
                            format!(" {word}")
                        };
                    }
                    text += if next(5) == 0 { "\r\n" } else { "\n" };
                }
                _ => text += "g part\n",
            }
        }
        // A face naming the last position before it is defined (absolute indices may).
        text += &format!("f 1 2 {}\nv 7 7 7", defined + 1);
        if attributes {
            text = text.replace(&format!("f 1 2 {}", defined + 1), "f 1/1/1 2/2/2 3/3/3")
                + "\nvt 0 0\nvn 0 1 0";
        }
        text
    }

    /// A mesh's positions, triangles, uvs and normals, as bits.
    type MeshBits = (
        Vec<[u32; 3]>,
        Vec<[u32; 3]>,
        Option<Vec<[u32; 2]>>,
        Option<Vec<[u32; 3]>>,
    );

    fn mesh_bits(m: &MeshData) -> MeshBits {
        let v3 = |v: &[Vec3]| {
            v.iter()
                .map(|p| p.to_array().map(f32::to_bits))
                .collect::<Vec<_>>()
        };
        (
            v3(&m.positions),
            m.triangles.clone(),
            m.uvs
                .as_ref()
                .map(|u| u.iter().map(|t| t.to_array().map(f32::to_bits)).collect()),
            m.normals.as_ref().map(|n| v3(n)),
        )
    }

    #[test]
    fn pieces_read_what_one_piece_reads() {
        for seed in 0..6 {
            for attributes in [false, true] {
                let text = generated_obj(seed, attributes);
                let whole = read_text(&text, usize::MAX, true).expect("valid");
                assert!(whole.triangles.len() > 20);
                assert_eq!(whole.normals.is_some(), attributes);
                for size in [1, 2, 7, 64, 500] {
                    let cut = read_text(&text, size, true).expect("valid");
                    assert_eq!(
                        mesh_bits(&cut),
                        mesh_bits(&whole),
                        "seed {seed} piece {size}"
                    );
                }
            }
        }
    }

    #[test]
    fn pieces_report_the_first_error_in_line_order() {
        let texts = [
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2\nv 0 0 x\nf 1 2 9\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 -4\nf 1 2\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 3\nf 1 2 three\nf 0 1 2\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\nf 1/2 2/1 3/1\nf 1 2\n",
        ];
        for text in texts {
            let whole = read_text(text, usize::MAX, true).expect_err("invalid");
            for size in [1, 5, 16, 30] {
                assert_eq!(
                    read_text(text, size, true).expect_err("invalid"),
                    whole,
                    "piece {size}"
                );
            }
        }
        // The data pass's error first, wherever the faces' are.
        let e = read_text("v 0 0 0\nf 1 2\nv 1 x 0\n", 1, true).expect_err("invalid");
        assert!(e.contains("line 3"), "{e}");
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
