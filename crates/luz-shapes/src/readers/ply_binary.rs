//! The payload of a binary PLY file (either byte order), read in one pass over its bytes.
//!
//! `ply_rs_bw` hands every property of every element to a callback by name and builds a list
//! per face; at millions of triangles that was most of the reader's time and about 100 bytes
//! per face. Here the header (parsed by `ply_rs_bw`) decides once which property goes where,
//! and vertices and triangles go straight into the mesh's arrays. The ASCII encoding stays
//! with `ply_rs_bw` (see [`super::ply`]).

use glam::{Vec2, Vec3};
use ply_rs_bw::ply::{ElementDef, Header, PropertyType, ScalarType};

use super::MeshData;
use super::ply::{INDEX_NAMES, Layout, UV_NAMES};

/// A PLY scalar type (`ScalarType`, which is not `Copy`).
#[derive(Clone, Copy, PartialEq, Eq)]
enum Ty {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl From<&ScalarType> for Ty {
    fn from(t: &ScalarType) -> Ty {
        match t {
            ScalarType::Char => Ty::I8,
            ScalarType::UChar => Ty::U8,
            ScalarType::Short => Ty::I16,
            ScalarType::UShort => Ty::U16,
            ScalarType::Int => Ty::I32,
            ScalarType::UInt => Ty::U32,
            ScalarType::Float => Ty::F32,
            ScalarType::Double => Ty::F64,
        }
    }
}

/// What to do with one property of an element.
#[derive(Clone, Copy)]
enum Field {
    /// A scalar kept in slot k of the vertex (x y z, nx ny nz, u v).
    Keep(Ty, usize),
    /// The face's index list: count type, index type.
    Indices(Ty, Ty),
    Skip(Ty),
    SkipList(Ty, Ty),
}

impl Field {
    /// The fewest bytes the property takes in a record (an empty list: its count).
    fn min_bytes(self) -> usize {
        match self {
            Field::Keep(t, _) | Field::Skip(t) => size(t),
            Field::Indices(count, _) | Field::SkipList(count, _) => size(count),
        }
    }
}

/// A cursor over the payload bytes.
struct Bytes<'a> {
    data: &'a [u8],
    at: usize,
    big: bool,
}

impl Bytes<'_> {
    fn take<const N: usize>(&mut self) -> Option<[u8; N]> {
        let b: [u8; N] = self.data.get(self.at..self.at + N)?.try_into().ok()?;
        self.at += N;
        Some(if self.big { reverse(b) } else { b })
    }

    /// One value of type `t` as f64 (exact for every PLY scalar type).
    fn scalar(&mut self, t: Ty) -> Option<f64> {
        Some(match t {
            Ty::I8 => i8::from_le_bytes(self.take()?) as f64,
            Ty::U8 => u8::from_le_bytes(self.take()?) as f64,
            Ty::I16 => i16::from_le_bytes(self.take()?) as f64,
            Ty::U16 => u16::from_le_bytes(self.take()?) as f64,
            Ty::I32 => i32::from_le_bytes(self.take()?) as f64,
            Ty::U32 => u32::from_le_bytes(self.take()?) as f64,
            Ty::F32 => f32::from_le_bytes(self.take()?) as f64,
            Ty::F64 => f64::from_le_bytes(self.take()?),
        })
    }

    /// An integer of type `t` (list counts and indices; the header check made them integers):
    /// [`Bytes::scalar`] truncated, exact for every integer type. Only the count of a skipped
    /// list can be a float (the header check refuses float face indices); a negative or NaN one
    /// fails in `skip`.
    fn integer(&mut self, t: Ty) -> Option<i64> {
        self.scalar(t).map(|v| v as i64)
    }

    /// Moves past `n` bytes; `None` past the end.
    fn advance(&mut self, n: usize) -> Option<()> {
        self.at = self.at.checked_add(n).filter(|&e| e <= self.data.len())?;
        Some(())
    }

    /// Moves past a property that is not kept.
    fn skip(&mut self, f: Field) -> Option<()> {
        match f {
            Field::Keep(t, _) | Field::Skip(t) => self.advance(size(t)),
            Field::Indices(count, item) | Field::SkipList(count, item) => {
                let n = usize::try_from(self.integer(count)?).ok()?;
                self.advance(n.checked_mul(size(item))?)
            }
        }
    }
}

fn reverse<const N: usize>(mut b: [u8; N]) -> [u8; N] {
    b.reverse();
    b
}

fn size(t: Ty) -> usize {
    match t {
        Ty::I8 | Ty::U8 => 1,
        Ty::I16 | Ty::U16 => 2,
        Ty::I32 | Ty::U32 | Ty::F32 => 4,
        Ty::F64 => 8,
    }
}

/// How the properties of `element` are read: vertex slots by name (texture coordinates under
/// `UV_NAMES[uv]`), or the face list `INDEX_NAMES[index]`.
fn fields(element: &ElementDef, uv: Option<usize>, index: Option<usize>) -> Vec<Field> {
    let slot = |name: &str| -> Option<usize> {
        let fixed = ["x", "y", "z", "nx", "ny", "nz"]
            .iter()
            .position(|n| *n == name);
        fixed.or_else(|| {
            let pair = UV_NAMES.get(uv?)?;
            pair.iter().position(|n| *n == name).map(|k| 6 + k)
        })
    };
    element
        .properties
        .values()
        .map(|p| match (&p.data_type, element.name.as_str()) {
            (PropertyType::Scalar(t), "vertex") => match slot(&p.name) {
                Some(k) => Field::Keep(t.into(), k),
                None => Field::Skip(t.into()),
            },
            (PropertyType::List(c, i), "face")
                if index.is_some_and(|k| INDEX_NAMES[k] == p.name) =>
            {
                Field::Indices(c.into(), i.into())
            }
            (PropertyType::Scalar(t), _) => Field::Skip(t.into()),
            (PropertyType::List(c, i), _) => Field::SkipList(c.into(), i.into()),
        })
        .collect()
}

/// The mesh in a binary payload `data` (everything after `end_header`), `big` for big endian.
/// Errors say which element and which record the file could not provide.
pub(crate) fn read(
    shown: &str,
    data: &[u8],
    header: &Header,
    layout: &Layout,
    big: bool,
    flip_tex_coords: bool,
) -> Result<MeshData, String> {
    let (normals, uv, face_index) = (layout.normals, layout.uv, layout.face_index);
    let vertex_count = header.elements.get("vertex").map_or(0, |e| e.count);
    let mut mesh = MeshData {
        positions: Vec::new(),
        normals: normals.then(Vec::new),
        uvs: uv.map(|_| Vec::new()),
        triangles: Vec::new(),
    };
    let mut bytes = Bytes { data, at: 0, big };
    let (mut have_vertices, mut have_faces) = (false, false);
    for (name, element) in &header.elements {
        if have_vertices && (have_faces || face_index.is_none()) {
            break; // everything needed is read; the rest of the file does not matter
        }
        let fields = fields(element, uv, face_index);
        let truncated = |k: usize| {
            format!(
                "cannot parse PLY file '{shown}' (element '{name}'): the file ends inside {name} {k} of {}",
                element.count
            )
        };
        // The header's count, but no more records than the bytes left can hold: a header may
        // claim billions.
        let min_bytes: usize = fields.iter().map(|f| f.min_bytes()).sum();
        let records = element
            .count
            .min((data.len() - bytes.at) / min_bytes.max(1));
        if name == "vertex" && !have_vertices {
            have_vertices = true;
            // Records of scalars only (the usual vertex) have a fixed size: read at offsets, in
            // parallel.
            let record: Option<usize> = fields
                .iter()
                .map(|f| match *f {
                    Field::Keep(t, _) | Field::Skip(t) => Some(size(t)),
                    _ => None,
                })
                .sum();
            if let Some(rs) = record
                .filter(|&rs| rs > 0 && element.count.saturating_mul(rs) <= data.len() - bytes.at)
            {
                let mut keep = Vec::new();
                let mut off = 0;
                for f in &fields {
                    if let Field::Keep(t, slot) = *f {
                        keep.push((off, t, slot));
                    }
                    off += f.min_bytes();
                }
                let payload = &data[bytes.at..bytes.at + element.count * rs];
                bytes.at += element.count * rs;
                read_vertices(&mut mesh, payload, rs, &keep, big, flip_tex_coords);
                continue;
            }
            mesh.positions.reserve_exact(records);
            if let Some(n) = mesh.normals.as_mut() {
                n.reserve_exact(records);
            }
            if let Some(t) = mesh.uvs.as_mut() {
                t.reserve_exact(records);
            }
            for k in 0..element.count {
                let mut v = [0.0f64; 8];
                for f in &fields {
                    let ok = match *f {
                        Field::Keep(t, slot) => bytes.scalar(t).map(|x| v[slot] = x),
                        _ => bytes.skip(*f),
                    };
                    ok.ok_or_else(|| truncated(k))?;
                }
                push_vertex(&mut mesh, &v, flip_tex_coords);
            }
        } else if name == "face" && !have_faces && face_index.is_some() {
            have_faces = true;
            if let Some((tris, end)) =
                fixed_triangles(&fields, &data[bytes.at..], element.count, big, vertex_count)
            {
                mesh.triangles = tris;
                bytes.at += end;
                continue;
            }
            mesh.triangles.reserve(records);
            let mut corners = Vec::new();
            for k in 0..element.count {
                for f in &fields {
                    match *f {
                        Field::Indices(count, item) => {
                            let n = bytes.integer(count).ok_or_else(|| truncated(k))?;
                            if n == 3 {
                                // A triangle (nearly every face): no corner list, no fan.
                                let mut t = [0u32; 3];
                                for c in &mut t {
                                    let i = bytes.integer(item).ok_or_else(|| truncated(k))?;
                                    *c = corner(i, k, vertex_count)
                                        .map_err(|e| format!("invalid PLY file '{shown}': {e}"))?;
                                }
                                mesh.triangles.push(t);
                                continue;
                            }
                            corners.clear();
                            for _ in 0..n.max(0) {
                                let i = bytes.integer(item).ok_or_else(|| truncated(k))?;
                                corners.push(
                                    corner(i, k, vertex_count)
                                        .map_err(|e| format!("invalid PLY file '{shown}': {e}"))?,
                                );
                            }
                            if corners.len() < 3 {
                                return Err(format!(
                                    "invalid PLY file '{shown}': face {k} has {} vertices, at least 3 are needed",
                                    corners.len()
                                ));
                            }
                            super::fan(&corners, &mut mesh.triangles);
                        }
                        _ => bytes.skip(*f).ok_or_else(|| truncated(k))?,
                    }
                }
            }
        } else if !fields.is_empty() {
            // (An element without properties takes no bytes, whatever its count.)
            for k in 0..element.count {
                for f in &fields {
                    bytes.skip(*f).ok_or_else(|| truncated(k))?;
                }
            }
        }
    }
    Ok(mesh)
}

/// The vertices of fixed-size records (`rs` bytes, properties kept as `keep`: offset, type,
/// slot) in `payload`, in parallel: the values [`push_vertex`] would append, one pass per array.
fn read_vertices(
    mesh: &mut MeshData,
    payload: &[u8],
    rs: usize,
    keep: &[(usize, Ty, usize)],
    big: bool,
    flip_tex_coords: bool,
) {
    use rayon::prelude::*;
    // The record's slots `from..from + N` (the others are not read).
    let slots = |r: &[u8], from: usize| {
        let mut v = [0.0f64; 8];
        for &(off, t, slot) in keep.iter().filter(|k| (from..from + 3).contains(&k.2)) {
            v[slot] = scalar_at(&r[off..], t, big);
        }
        v
    };
    let vec3 = |v: [f64; 8], at: usize| Vec3::new(v[at] as f32, v[at + 1] as f32, v[at + 2] as f32);
    let records = || payload.par_chunks_exact(rs);
    // The usual layout, float32 x, y and z once each: read as such (the same values as through
    // f64), not through the general conversion per property.
    let f32_at = |slot: usize| {
        let mut of = keep.iter().filter(|k| k.2 == slot);
        match (of.next(), of.next()) {
            (Some(&(off, Ty::F32, _)), None) => Some(off),
            _ => None,
        }
    };
    mesh.positions = match (f32_at(0), f32_at(1), f32_at(2)) {
        (Some(x), Some(y), Some(z)) => records()
            .map(|r| {
                Vec3::new(
                    f32_bytes(r, x, big),
                    f32_bytes(r, y, big),
                    f32_bytes(r, z, big),
                )
            })
            .collect(),
        _ => records().map(|r| vec3(slots(r, 0), 0)).collect(),
    };
    if mesh.normals.is_some() {
        mesh.normals = Some(records().map(|r| vec3(slots(r, 3), 3)).collect());
    }
    if mesh.uvs.is_some() {
        mesh.uvs = Some(
            records()
                .map(|r| {
                    let v = slots(r, 6);
                    let tv = if flip_tex_coords { 1.0 - v[7] } else { v[7] };
                    Vec2::new(v[6] as f32, tv as f32)
                })
                .collect(),
        );
    }
}

/// The triangles of a face element whose records have a fixed size: scalars and the index list
/// only, every list of three valid indices. Read in parallel; with the bytes they took. `None`
/// when the element is not of that form or any record is not such a triangle (the serial
/// reader then reads it and reports the first bad record as it always did).
fn fixed_triangles(
    fields: &[Field],
    data: &[u8],
    count: usize,
    big: bool,
    vertex_count: usize,
) -> Option<(Vec<[u32; 3]>, usize)> {
    use rayon::prelude::*;
    let mut list = None;
    let mut rs = 0;
    for f in fields {
        match *f {
            Field::Skip(t) => rs += size(t),
            Field::Indices(c, item) if list.is_none() => {
                list = Some((rs, c, item));
                rs += size(c) + 3 * size(item);
            }
            _ => return None,
        }
    }
    let (at, c, item) = list?;
    let end = count.checked_mul(rs).filter(|&e| e <= data.len())?;
    let int_at = |b: &[u8], t: Ty| match t {
        // The usual count and index types read as such (the same values as through f64).
        Ty::U8 => b[0] as i64,
        Ty::I32 => u32_bytes(b, big) as i32 as i64,
        Ty::U32 => u32_bytes(b, big) as i64,
        _ => scalar_at(b, t, big) as i64,
    };
    // A record that is no such triangle is marked with `u32::MAX` corners (no valid index:
    // the vertex count fits a `u32`), so that the list is collected straight into its exact
    // size (a parallel collect into `Option<Vec>` gathers per-thread pieces and copies them).
    const BAD: [u32; 3] = [u32::MAX; 3];
    let records = data[..end].par_chunks_exact(rs);
    let tris: Vec<[u32; 3]> = if c == Ty::U8 && matches!(item, Ty::I32 | Ty::U32) {
        // The usual layout: one loop without the general conversions. An `int` index is
        // valid if it is not negative, i.e. below 2³¹ as a `u32`.
        let limit = match item {
            Ty::I32 => vertex_count.min(1 << 31),
            _ => vertex_count,
        };
        records
            .map(|r| {
                let Some(&[n, ref ix @ ..]) = r.get(at..at + 13) else {
                    return BAD;
                };
                let (a, b, c) = (
                    u32_bytes(ix, big),
                    u32_bytes(&ix[4..], big),
                    u32_bytes(&ix[8..], big),
                );
                let ok = |i: u32| (i as usize) < limit;
                if n == 3 && ok(a) && ok(b) && ok(c) {
                    [a, b, c]
                } else {
                    BAD
                }
            })
            .collect()
    } else {
        records
            .map(|r| {
                if int_at(&r[at..], c) != 3 {
                    return BAD;
                }
                let first = at + size(c);
                let corner = |k: usize| {
                    let i = int_at(&r[first + k * size(item)..], item);
                    u32::try_from(i)
                        .ok()
                        .filter(|&v| (v as usize) < vertex_count)
                };
                match (corner(0), corner(1), corner(2)) {
                    (Some(a), Some(b), Some(c)) => [a, b, c],
                    _ => BAD,
                }
            })
            .collect()
    };
    if tris.par_iter().any(|t| *t == BAD) {
        return None;
    }
    Some((tris, end))
}

/// Appends the vertex of slots `v` (x y z, nx ny nz, u v) to `mesh`.
fn push_vertex(mesh: &mut MeshData, v: &[f64; 8], flip_tex_coords: bool) {
    let vec3 = |at: usize| Vec3::new(v[at] as f32, v[at + 1] as f32, v[at + 2] as f32);
    mesh.positions.push(vec3(0));
    if let Some(n) = mesh.normals.as_mut() {
        n.push(vec3(3));
    }
    if let Some(t) = mesh.uvs.as_mut() {
        let tv = if flip_tex_coords { 1.0 - v[7] } else { v[7] };
        t.push(Vec2::new(v[6] as f32, tv as f32));
    }
}

/// The scalar of type `t` at the start of `b` (which holds at least its bytes) as f64.
fn scalar_at(b: &[u8], t: Ty, big: bool) -> f64 {
    let mut bytes = Bytes {
        data: b,
        at: 0,
        big,
    };
    // The caller sized `b` by the record layout, so the value is there.
    bytes.scalar(t).unwrap_or(f64::NAN)
}

/// The 4 bytes at the start of `b` (which holds at least those) as a `u32` of the file's order.
#[inline]
fn u32_bytes(b: &[u8], big: bool) -> u32 {
    let w = [b[0], b[1], b[2], b[3]];
    if big {
        u32::from_be_bytes(w)
    } else {
        u32::from_le_bytes(w)
    }
}

/// The float32 at byte `off` of record `r` (sized by the record layout).
#[inline]
fn f32_bytes(r: &[u8], off: usize, big: bool) -> f32 {
    f32::from_bits(u32_bytes(&r[off..], big))
}

/// Index `i` of face `face`, checked against the vertex count.
fn corner(i: i64, face: usize, count: usize) -> Result<u32, String> {
    match u32::try_from(i) {
        Ok(v) if (v as usize) < count => Ok(v),
        _ => Err(format!(
            "face {face} refers to vertex {i}, which is out of range \
             (the file has {count} vertices)"
        )),
    }
}
