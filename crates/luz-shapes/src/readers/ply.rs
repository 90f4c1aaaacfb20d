//! Stanford PLY reader (ASCII, binary little endian and binary big endian).
//!
//! Follows Mitsuba 3's PLY loader: the `vertex` element gives positions
//! (`x y z`), optional normals (`nx ny nz`) and optional texture coordinates
//! under any of the names `u v`, `s t`, `texture_u texture_v` or
//! `texture_s texture_t`; the `face` element gives polygons as the integer
//! list `vertex_indices` (or `vertex_index`), split into fans. Every other
//! element and property is skipped.

use std::io::{BufReader, Read};
use std::path::Path;

use glam::{Vec2, Vec3};
use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{
    BeginList, ElementDef, Encoding, Header, Property, PropertyAccess, PropertyAccessResult,
    PropertyType, ScalarType,
};

use super::MeshData;

/// Accepted texture coordinate property pairs, in order of preference.
pub(crate) const UV_NAMES: [[&str; 2]; 4] = [
    ["u", "v"],
    ["s", "t"],
    ["texture_u", "texture_v"],
    ["texture_s", "texture_t"],
];

/// Accepted names of the face index list, in order of preference.
pub(crate) const INDEX_NAMES: [&str; 2] = ["vertex_indices", "vertex_index"];

/// Reads a PLY file into one triangle mesh.
///
/// With `flip_tex_coords` (off by default for PLY in Mitsuba) every texture
/// coordinate `(u, v)` becomes `(u, 1 - v)`.
pub fn read_ply(path: &Path, flip_tex_coords: bool) -> Result<MeshData, String> {
    let shown = path.display();
    let mut reader = Reader::new(BufReader::new(super::open(path)?));
    let header = Parser::<Skipped>::new()
        .read_header(&mut reader)
        .map_err(|e| format!("cannot parse PLY header of '{shown}': {}", one_line(&e)))?;
    let layout = Layout::of(&header).map_err(|e| format!("unsupported PLY file '{shown}': {e}"))?;
    if header.encoding != Encoding::Ascii {
        // The rest of the file (the BufReader's buffer first), read whole: a third of the
        // memory a parse element by element took.
        let mut data = Vec::new();
        reader
            .get_mut()
            .take(luz_core::props::MAX_MESH_BYTES)
            .read_to_end(&mut data)
            .map_err(|e| format!("cannot read PLY file '{shown}': {e}"))?;
        let mesh = super::ply_binary::read(
            &shown.to_string(),
            &data,
            &header,
            &layout,
            header.encoding == Encoding::BinaryBigEndian,
            flip_tex_coords,
        )?;
        super::validate(&mesh, path)?;
        return Ok(mesh);
    }

    let mut vertices: Option<Vec<[f64; SLOTS]>> = None;
    let mut faces: Option<Vec<Vec<i64>>> = None;
    for (name, element) in &header.elements {
        if vertices.is_some() && (faces.is_some() || layout.face_index.is_none()) {
            break; // everything needed is read; the rest of the file does not matter
        }
        let read = |e: ply_rs_bw::parser::ParseError| {
            format!(
                "cannot parse PLY file '{shown}' (element '{name}'): {}",
                one_line(&e)
            )
        };
        if name == "vertex" && vertices.is_none() {
            vertices = Some(read_vertices(&mut reader, element, &header, layout.uv).map_err(read)?);
        } else if name == "face" && faces.is_none() {
            if let Some(index) = layout.face_index {
                faces = Some(read_faces(&mut reader, element, &header, index).map_err(read)?);
            }
        } else {
            Parser::<Skipped>::new()
                .read_payload_for_element(&mut reader, element, &header)
                .map_err(read)?;
        }
    }

    let vertices = vertices.unwrap_or_default();
    let mesh = build(
        &vertices,
        faces.as_deref().unwrap_or_default(),
        &layout,
        flip_tex_coords,
    )
    .map_err(|e| format!("invalid PLY file '{shown}': {e}"))?;
    super::validate(&mesh, path)?;
    Ok(mesh)
}

/// The parser's message with its line breaks and tabs folded into single spaces.
fn one_line(error: &ply_rs_bw::parser::ParseError) -> String {
    error
        .to_string()
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

/// What the header says the file holds.
pub(crate) struct Layout {
    pub(crate) normals: bool,
    /// Index into [`UV_NAMES`] of the texture coordinate pair, if any.
    pub(crate) uv: Option<usize>,
    /// Index into [`INDEX_NAMES`] of the face index list, if there is a face element.
    pub(crate) face_index: Option<usize>,
}

impl Layout {
    fn of(header: &Header) -> Result<Self, String> {
        let vertex = header
            .elements
            .get("vertex")
            .ok_or("the file has no 'vertex' element")?;
        if u32::try_from(vertex.count).is_err() {
            return Err(format!(
                "{} vertices are more than a mesh can index",
                vertex.count
            ));
        }
        let is_scalar = |name: &str| {
            matches!(
                vertex.properties.get(name).map(|p| &p.data_type),
                Some(PropertyType::Scalar(_))
            )
        };
        for name in ["x", "y", "z"] {
            match vertex.properties.get(name).map(|p| &p.data_type) {
                Some(PropertyType::Scalar(_)) => {}
                Some(PropertyType::List(..)) => {
                    return Err(format!("vertex property '{name}' is a list, not a number"));
                }
                None => return Err(format!("the vertex element has no property '{name}'")),
            }
        }
        let normals = ["nx", "ny", "nz"].into_iter().all(is_scalar);
        let uv = UV_NAMES
            .iter()
            .position(|pair| pair.iter().all(|name| is_scalar(name)));

        let face_index = match header.elements.get("face") {
            None => None,
            Some(face) => {
                let found = INDEX_NAMES
                    .iter()
                    .position(|name| face.properties.contains_key(*name))
                    .ok_or("the face element has no 'vertex_indices' list")?;
                let name = INDEX_NAMES[found];
                match face.properties.get(name).map(|p| &p.data_type) {
                    Some(PropertyType::List(_, item)) if is_integer(item) => {}
                    Some(other) => {
                        return Err(format!(
                            "face property '{name}' must be a list of integers, not {other:?}"
                        ));
                    }
                    None => {}
                }
                Some(found)
            }
        };
        Ok(Layout {
            normals,
            uv,
            face_index,
        })
    }
}

fn is_integer(t: &ScalarType) -> bool {
    !matches!(t, ScalarType::Float | ScalarType::Double)
}

/// Number of values kept per vertex: position, normal, texture coordinate.
const SLOTS: usize = 8;

/// Where a vertex property goes among the [`SLOTS`] values, if it is kept.
/// `UV` is the index into [`UV_NAMES`] of the pair in use.
fn vertex_slot<const UV: usize>(name: &str) -> Option<usize> {
    match name {
        "x" => Some(0),
        "y" => Some(1),
        "z" => Some(2),
        "nx" => Some(3),
        "ny" => Some(4),
        "nz" => Some(5),
        _ => match UV_NAMES.get(UV) {
            Some([u, _]) if name == *u => Some(6),
            Some([_, v]) if name == *v => Some(7),
            _ => None,
        },
    }
}

/// One vertex as parsed, for texture coordinate pair `UV` (an index into
/// [`UV_NAMES`]; anything past its end means no texture coordinates).
struct PlyVertex<const UV: usize>([f64; SLOTS]);

impl<const UV: usize> PlyVertex<UV> {
    fn set(&mut self, name: &str, value: f64) -> PropertyAccessResult {
        match vertex_slot::<UV>(name) {
            Some(slot) => {
                self.0[slot] = value;
                PropertyAccessResult::Set
            }
            None => PropertyAccessResult::Ignored,
        }
    }
}

impl<const UV: usize> PropertyAccess for PlyVertex<UV> {
    fn new() -> Self {
        PlyVertex([0.0; SLOTS])
    }

    fn set_float(&mut self, name: &str, value: f32) -> PropertyAccessResult {
        self.set(name, f64::from(value))
    }

    fn set_double(&mut self, name: &str, value: f64) -> PropertyAccessResult {
        self.set(name, value)
    }

    fn set_property(&mut self, name: &str, property: Property) -> PropertyAccessResult {
        let value = match property {
            Property::Char(v) => f64::from(v),
            Property::UChar(v) => f64::from(v),
            Property::Short(v) => f64::from(v),
            Property::UShort(v) => f64::from(v),
            Property::Int(v) => f64::from(v),
            Property::UInt(v) => f64::from(v),
            Property::Float(v) => f64::from(v),
            Property::Double(v) => v,
            _ => return PropertyAccessResult::Ignored,
        };
        self.set(name, value)
    }
}

fn read_vertices<R: std::io::BufRead>(
    reader: &mut Reader<R>,
    element: &ElementDef,
    header: &Header,
    uv: Option<usize>,
) -> Result<Vec<[f64; SLOTS]>, ply_rs_bw::parser::ParseError> {
    fn with<const UV: usize, R: std::io::BufRead>(
        reader: &mut Reader<R>,
        element: &ElementDef,
        header: &Header,
    ) -> Result<Vec<[f64; SLOTS]>, ply_rs_bw::parser::ParseError> {
        let parsed =
            Parser::<PlyVertex<UV>>::new().read_payload_for_element(reader, element, header)?;
        Ok(parsed.into_iter().map(|v| v.0).collect())
    }
    match uv {
        Some(0) => with::<0, R>(reader, element, header),
        Some(1) => with::<1, R>(reader, element, header),
        Some(2) => with::<2, R>(reader, element, header),
        Some(3) => with::<3, R>(reader, element, header),
        _ => with::<{ UV_NAMES.len() }, R>(reader, element, header),
    }
}

/// One face as parsed, keeping the list `INDEX_NAMES[NAME]`. The common list
/// types are filled in place; the others are widened to `i64`.
#[derive(Default)]
struct PlyFace<const NAME: usize> {
    signed: Vec<i32>,
    unsigned: Vec<u32>,
    other: Vec<i64>,
}

impl<const NAME: usize> PlyFace<NAME> {
    fn wanted(name: &str) -> bool {
        INDEX_NAMES.get(NAME) == Some(&name)
    }

    fn into_indices(self) -> Vec<i64> {
        let mut all = self.other;
        all.extend(self.signed.into_iter().map(i64::from));
        all.extend(self.unsigned.into_iter().map(i64::from));
        all
    }
}

impl<const NAME: usize> PropertyAccess for PlyFace<NAME> {
    fn new() -> Self {
        Self::default()
    }

    fn begin_list_int(&mut self, name: &str, _len: usize) -> BeginList<'_, i32> {
        if Self::wanted(name) {
            BeginList::Fill(&mut self.signed)
        } else {
            BeginList::UseSetter
        }
    }

    fn begin_list_uint(&mut self, name: &str, _len: usize) -> BeginList<'_, u32> {
        if Self::wanted(name) {
            BeginList::Fill(&mut self.unsigned)
        } else {
            BeginList::UseSetter
        }
    }

    fn set_property(&mut self, name: &str, property: Property) -> PropertyAccessResult {
        if !Self::wanted(name) {
            return PropertyAccessResult::Ignored;
        }
        self.other = match property {
            Property::ListChar(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUChar(v) => v.into_iter().map(i64::from).collect(),
            Property::ListShort(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUShort(v) => v.into_iter().map(i64::from).collect(),
            Property::ListInt(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUInt(v) => v.into_iter().map(i64::from).collect(),
            _ => return PropertyAccessResult::UnsupportedType,
        };
        PropertyAccessResult::Set
    }
}

fn read_faces<R: std::io::BufRead>(
    reader: &mut Reader<R>,
    element: &ElementDef,
    header: &Header,
    index: usize,
) -> Result<Vec<Vec<i64>>, ply_rs_bw::parser::ParseError> {
    fn with<const NAME: usize, R: std::io::BufRead>(
        reader: &mut Reader<R>,
        element: &ElementDef,
        header: &Header,
    ) -> Result<Vec<Vec<i64>>, ply_rs_bw::parser::ParseError> {
        let parsed =
            Parser::<PlyFace<NAME>>::new().read_payload_for_element(reader, element, header)?;
        Ok(parsed.into_iter().map(PlyFace::into_indices).collect())
    }
    if index == 0 {
        with::<0, R>(reader, element, header)
    } else {
        with::<1, R>(reader, element, header)
    }
}

/// An element whose values are not needed.
struct Skipped;

impl PropertyAccess for Skipped {
    fn new() -> Self {
        Skipped
    }
}

/// Turns parsed vertices and polygons into a mesh, checking every index.
fn build(
    vertices: &[[f64; SLOTS]],
    faces: &[Vec<i64>],
    layout: &Layout,
    flip_tex_coords: bool,
) -> Result<MeshData, String> {
    let vec3 =
        |v: &[f64; SLOTS], at: usize| Vec3::new(v[at] as f32, v[at + 1] as f32, v[at + 2] as f32);
    let positions: Vec<Vec3> = vertices.iter().map(|v| vec3(v, 0)).collect();
    let normals = layout
        .normals
        .then(|| vertices.iter().map(|v| vec3(v, 3)).collect());
    let uvs = layout.uv.map(|_| {
        vertices
            .iter()
            .map(|v| {
                let t = if flip_tex_coords { 1.0 - v[7] } else { v[7] };
                Vec2::new(v[6] as f32, t as f32)
            })
            .collect()
    });

    let count = vertices.len();
    let mut triangles = Vec::with_capacity(faces.len());
    for (f, face) in faces.iter().enumerate() {
        if face.len() < 3 {
            return Err(format!(
                "face {f} has {} vertices, at least 3 are needed",
                face.len()
            ));
        }
        let mut corners = Vec::with_capacity(face.len());
        for &index in face {
            match u32::try_from(index) {
                Ok(i) if (i as usize) < count => corners.push(i),
                _ => {
                    return Err(format!(
                        "face {f} refers to vertex {index}, which is out of range \
                         (the file has {count} vertices)"
                    ));
                }
            }
        }
        super::fan(&corners, &mut triangles);
    }
    Ok(MeshData {
        positions,
        normals,
        uvs,
        triangles,
    })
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
        fn new(name: &str, contents: &[u8]) -> Self {
            static NEXT: AtomicUsize = AtomicUsize::new(0);
            let unique = NEXT.fetch_add(1, Ordering::Relaxed);
            let path = std::env::temp_dir().join(format!(
                "luz-ply-test-{}-{unique}-{name}",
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

    fn read_err(name: &str, contents: &[u8]) -> String {
        let file = TempFile::new(name, contents);
        let err = read_ply(&file.0, false).expect_err("reading should fail");
        let shown = file.0.display().to_string();
        assert!(
            err.contains(&shown),
            "error '{err}' does not name '{shown}'"
        );
        err
    }

    const ASCII_TRIANGLE_HEADER: &str = "ply\nformat ascii 1.0\nelement vertex 3\n\
        property float x\nproperty float y\nproperty float z\n\
        element face 1\nproperty list uchar int vertex_indices\nend_header\n";

    #[test]
    fn smooth_sphere_binary_little_endian() {
        let mesh = read_ply(&fixture("sphere_smooth.ply"), false).unwrap();
        assert_eq!(mesh.positions.len(), 114);
        assert_eq!(mesh.triangles.len(), 224);
        let normals = mesh.normals.as_ref().expect("normals");
        assert_eq!(normals.len(), 114);
        assert!(mesh.uvs.is_none());
        for (p, n) in mesh.positions.iter().zip(normals) {
            assert!((p.length() - 1.0).abs() < 1e-4);
            assert!((*p - *n).length() < 1e-6);
        }
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
            assert!((b - a).cross(c - a).dot(a + b + c) > 0.0);
        }
    }

    #[test]
    fn sphere_ascii_quads_and_triangles_without_normals() {
        let mesh = read_ply(&fixture("sphere_nonormals.ply"), false).unwrap();
        assert_eq!(mesh.positions.len(), 114);
        // 32 pole triangles + 96 quads split in two.
        assert_eq!(mesh.triangles.len(), 224);
        assert!(mesh.normals.is_none());
        assert!(mesh.uvs.is_none());
        // Same geometry as the binary sphere.
        let binary = read_ply(&fixture("sphere_smooth.ply"), false).unwrap();
        for (a, b) in mesh.positions.iter().zip(&binary.positions) {
            assert!((*a - *b).length() < 1e-5);
        }
    }

    #[test]
    fn quad_splits_into_two_triangles() {
        let mesh = read_ply(&fixture("quad.ply"), false).unwrap();
        assert_eq!(mesh.positions.len(), 4);
        assert_eq!(mesh.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert!(mesh.normals.is_none());
        let uvs = mesh.uvs.expect("s t texture coordinates");
        assert_eq!(uvs[1], Vec2::new(1.0, 0.0));
        assert_eq!(uvs[3], Vec2::new(0.0, 1.0));
    }

    #[test]
    fn uv_flip() {
        let mesh = read_ply(&fixture("quad.ply"), true).unwrap();
        let uvs = mesh.uvs.unwrap();
        assert_eq!(uvs[0], Vec2::new(0.0, 1.0));
        assert_eq!(uvs[1], Vec2::new(1.0, 1.0));
        assert_eq!(uvs[2], Vec2::new(1.0, 0.0));
        assert_eq!(uvs[3], Vec2::new(0.0, 0.0));
    }

    #[test]
    fn texture_coordinate_names() {
        for [u, v] in UV_NAMES {
            let text = format!(
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n\
                 property float y\nproperty float z\nproperty float {u}\nproperty float {v}\n\
                 element face 1\nproperty list uchar uint vertex_indices\nend_header\n\
                 0 0 0 0.25 0.5\n1 0 0 1 0\n0 1 0 0 1\n3 0 1 2\n"
            );
            let file = TempFile::new("uvnames.ply", text.as_bytes());
            let mesh = read_ply(&file.0, false).unwrap();
            let uvs = mesh.uvs.unwrap_or_else(|| panic!("no uvs from {u} {v}"));
            assert_eq!(uvs[0], Vec2::new(0.25, 0.5));
        }
    }

    #[test]
    fn big_endian_double_and_short_indices_with_extra_elements() {
        let header = "ply\nformat binary_big_endian 1.0\n\
            element material 1\nproperty uchar red\n\
            element vertex 5\nproperty double x\nproperty double y\nproperty double z\n\
            property float confidence\n\
            element face 2\nproperty uchar flags\nproperty list ushort short vertex_index\n\
            element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n";
        let mut bytes = header.as_bytes().to_vec();
        bytes.push(7); // the material
        let points = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        for p in points.iter().chain(&[[0.5, 0.5, 2.5]]) {
            for c in p {
                bytes.extend_from_slice(&f64::to_be_bytes(*c));
            }
            bytes.extend_from_slice(&0.5f32.to_be_bytes());
        }
        // A pentagon-less pair: one quad and one triangle.
        bytes.push(1);
        bytes.extend_from_slice(&4u16.to_be_bytes());
        for i in [0i16, 1, 2, 3] {
            bytes.extend_from_slice(&i.to_be_bytes());
        }
        bytes.push(0);
        bytes.extend_from_slice(&3u16.to_be_bytes());
        for i in [0i16, 1, 4] {
            bytes.extend_from_slice(&i.to_be_bytes());
        }
        bytes.extend_from_slice(&0i32.to_be_bytes());
        bytes.extend_from_slice(&1i32.to_be_bytes());
        let file = TempFile::new("big_endian.ply", &bytes);
        let mesh = read_ply(&file.0, false).unwrap();
        assert_eq!(mesh.positions.len(), 5);
        assert_eq!(mesh.positions[4], Vec3::new(0.5, 0.5, 2.5));
        assert_eq!(mesh.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 1, 4]]);
        assert!(mesh.normals.is_none() && mesh.uvs.is_none());
    }

    #[test]
    fn larger_polygons_become_fans() {
        let text = "ply\nformat ascii 1.0\nelement vertex 5\n\
            property float x\nproperty float y\nproperty float z\n\
            element face 1\nproperty list uchar uchar vertex_indices\nend_header\n\
            0 0 0\n1 0 0\n2 1 0\n1 2 0\n0 1 0\n5 0 1 2 3 4\n";
        let file = TempFile::new("pentagon.ply", text.as_bytes());
        let mesh = read_ply(&file.0, false).unwrap();
        assert_eq!(mesh.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 3, 4]]);
    }

    #[test]
    fn missing_file() {
        let path = std::env::temp_dir().join("luz-ply-test-no-such-file.ply");
        let err = read_ply(&path, false).unwrap_err();
        assert!(err.starts_with("cannot read mesh file '"), "{err}");
        assert!(err.contains(&path.display().to_string()), "{err}");
    }

    #[test]
    fn malformed_number() {
        let text = format!("{ASCII_TRIANGLE_HEADER}0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n");
        let err = read_err("bad_number.ply", text.as_bytes());
        assert!(
            err.contains("cannot parse PLY file") && err.contains("zero"),
            "{err}"
        );
    }

    #[test]
    fn index_out_of_range() {
        let text = format!("{ASCII_TRIANGLE_HEADER}0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n");
        let err = read_err("out_of_range.ply", text.as_bytes());
        assert!(
            err.contains("vertex 3") && err.contains("out of range"),
            "{err}"
        );
        let text = format!("{ASCII_TRIANGLE_HEADER}0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n");
        let err = read_err("negative.ply", text.as_bytes());
        assert!(
            err.contains("vertex -1") && err.contains("out of range"),
            "{err}"
        );
    }

    #[test]
    fn face_with_two_vertices() {
        let text = format!("{ASCII_TRIANGLE_HEADER}0 0 0\n1 0 0\n0 1 0\n2 0 1\n");
        let err = read_err("line_face.ply", text.as_bytes());
        assert!(err.contains("face 0 has 2 vertices, at least 3"), "{err}");
    }

    #[test]
    fn empty_file() {
        let err = read_err("empty.ply", b"");
        assert!(err.contains("cannot parse PLY header"), "{err}");
        let header_only = "ply\nformat ascii 1.0\nelement vertex 0\n\
            property float x\nproperty float y\nproperty float z\nend_header\n";
        let err = read_err("no_faces.ply", header_only.as_bytes());
        assert!(err.contains("no triangles"), "{err}");
    }

    #[test]
    fn non_finite_coordinates() {
        for bad in [f32::NAN, f32::INFINITY] {
            let header = "ply\nformat binary_little_endian 1.0\nelement vertex 3\n\
                property float x\nproperty float y\nproperty float z\n\
                element face 1\nproperty list uchar uint vertex_indices\nend_header\n";
            let mut bytes = header.as_bytes().to_vec();
            for c in [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, bad, 0.0f32] {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
            bytes.push(3);
            for i in [0u32, 1, 2] {
                bytes.extend_from_slice(&i.to_le_bytes());
            }
            let err = read_err("non_finite.ply", &bytes);
            assert!(err.contains("vertex 2 has a non-finite position"), "{err}");
        }
    }

    #[test]
    fn missing_coordinate_property() {
        let text = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n\
            property float y\nend_header\n0 0\n";
        let err = read_err("no_z.ply", text.as_bytes());
        assert!(err.contains("no property 'z'"), "{err}");
        let text = "ply\nformat ascii 1.0\nelement point 1\nproperty float x\nend_header\n0\n";
        let err = read_err("no_vertex.ply", text.as_bytes());
        assert!(err.contains("no 'vertex' element"), "{err}");
    }

    #[test]
    fn float_face_indices_are_rejected() {
        let text = "ply\nformat ascii 1.0\nelement vertex 3\n\
            property float x\nproperty float y\nproperty float z\n\
            element face 1\nproperty list uchar float vertex_indices\nend_header\n\
            0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
        let err = read_err("float_faces.ply", text.as_bytes());
        assert!(err.contains("must be a list of integers"), "{err}");
    }

    /// A binary header may claim more records than the payload holds: an error naming where
    /// the file ends, not an allocation of the claimed size.
    #[test]
    fn binary_counts_beyond_the_payload_are_errors() {
        let mut bytes = b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\n\
            property float x\nproperty float y\nproperty float z\nelement face 1\n\
            property list uchar int vertex_indices\nend_header\n"
            .to_vec();
        bytes.extend([0u8; 36]);
        let err = read_err("huge_count.ply", &bytes);
        assert!(err.contains("ends inside vertex 3 of 4000000000"), "{err}");
    }

    #[test]
    fn truncated_binary() {
        let bytes = std::fs::read(fixture("sphere_smooth.ply")).unwrap();
        let err = read_err("truncated.ply", &bytes[..bytes.len() - 100]);
        assert!(err.contains("cannot parse PLY file"), "{err}");
    }
}
