//! Readers for triangle mesh files (Wavefront OBJ and Stanford PLY).
//!
//! Both readers return a [`MeshData`] in the file's own coordinate space and
//! report every problem as a `String` that names the file.

pub mod obj;
pub mod ply;
mod ply_binary;

use rayon::prelude::*;

/// A triangle mesh as read from a file, in the file's own (object) space.
#[derive(Clone, Debug, Default)]
pub struct MeshData {
    pub positions: Vec<glam::Vec3>,
    /// Per-vertex normals, present only when the file gives one for every vertex.
    pub normals: Option<Vec<glam::Vec3>>,
    /// Per-vertex texture coordinates, present only when the file gives them for every vertex.
    pub uvs: Option<Vec<glam::Vec2>>,
    /// Triangles as indices into the vertex arrays; polygons are split into fans (v0, vi, vi+1).
    pub triangles: Vec<[u32; 3]>,
}

/// The triangles of a polygon (at least 3 corners) as a fan around its first corner, as every
/// reader triangulates faces (Mitsuba's OBJ and PLY loaders do the same).
pub(crate) fn fan(corners: &[u32], out: &mut Vec<[u32; 3]>) {
    for k in 1..corners.len().saturating_sub(1) {
        out.push([corners[0], corners[k], corners[k + 1]]);
    }
}

/// Checks what both readers promise about a finished mesh: at least one
/// triangle, finite attributes, and indices inside the vertex arrays.
pub(crate) fn validate(mesh: &MeshData, path: &std::path::Path) -> Result<(), String> {
    let shown = path.display();
    if mesh.triangles.is_empty() {
        return Err(format!(
            "mesh file '{shown}' contains no triangles (empty mesh)"
        ));
    }
    let position = non_finite(&mesh.positions, |p| p.is_finite(), "position");
    let normal = mesh
        .normals
        .as_deref()
        .and_then(|n| non_finite(n, |v| v.is_finite(), "normal"));
    let uv = mesh
        .uvs
        .as_deref()
        .and_then(|t| non_finite(t, |v| v.is_finite(), "texture coordinate"));
    if let Some(problem) = position.or(normal).or(uv) {
        return Err(format!("mesh file '{shown}': {problem}"));
    }
    let count = mesh.positions.len();
    // In parallel; the first bad triangle, as a serial loop would report.
    let bad = mesh
        .triangles
        .par_iter()
        .enumerate()
        .find_map_first(|(t, tri)| tri.iter().find(|&&v| v as usize >= count).map(|&v| (t, v)));
    if let Some((t, bad)) = bad {
        return Err(format!(
            "mesh file '{shown}': triangle {t} refers to vertex {bad}, \
             but there are only {count} vertices"
        ));
    }
    Ok(())
}

/// Describes the first value that `finite` rejects, if any.
fn non_finite<T: std::fmt::Display + Sync>(
    values: &[T],
    finite: impl Fn(&T) -> bool + Sync,
    what: &str,
) -> Option<String> {
    let i = values.par_iter().position_first(|v| !finite(v))?;
    Some(format!("vertex {i} has a non-finite {what} {}", values[i]))
}

/// Opens a mesh file for reading, with the error message both readers share. A directory, a
/// FIFO or a device (`/dev/zero`) is refused before it is opened, and so is a file above
/// [`MAX_MESH_BYTES`](luz_core::props::MAX_MESH_BYTES).
pub(crate) fn open(path: &std::path::Path) -> Result<std::fs::File, String> {
    luz_core::props::check_input_file(path, "mesh file", luz_core::props::MAX_MESH_BYTES)?;
    std::fs::File::open(path)
        .map_err(|e| format!("cannot open mesh file '{}': {e}", path.display()))
}
