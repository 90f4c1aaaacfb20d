//! `cube`: the cube [−1, 1]³ with outward normals, placed by `to_world` (Mitsuba 3's `cube`:
//! 6 faces of 2 triangles, flat shaded, uv per face).
//!
//! | parameter      | type      | default  |
//! |----------------|-----------|----------|
//! | `to_world`     | transform | identity |
//! | `flip_normals` | boolean   | false    |
//! | `face_normals` | boolean   | true     |

use glam::{Vec2, Vec3};
use luz_core::props::{Props, Result};
use luz_core::shape::{Mesh, Shape};
use std::sync::Arc;

pub fn create(props: &mut Props) -> Result<Arc<dyn Shape>> {
    let mut positions = Vec::with_capacity(24);
    let mut uvs = Vec::with_capacity(24);
    let mut triangles = Vec::with_capacity(12);
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            let n = Vec3::from(std::array::from_fn(|k| if k == axis { sign } else { 0.0 }));
            // Two tangents with s × t = n, so the winding is counter-clockwise seen from outside.
            let s = Vec3::from(std::array::from_fn(|k| if k == (axis + 1) % 3 { 1.0 } else { 0.0 }));
            let t = n.cross(s);
            let base = positions.len() as u32;
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                positions.push(n + a * s + b * t);
                uvs.push(Vec2::new((a + 1.0) * 0.5, (b + 1.0) * 0.5));
            }
            triangles.push([base, base + 1, base + 2]);
            triangles.push([base + 2, base + 3, base]);
        }
    }
    let to_world = props.transform("to_world")?;
    let flip_normals = props.bool("flip_normals", false)?;
    // Accepted as in Mitsuba; the faces are flat either way.
    props.bool("face_normals", true)?;
    let mesh = Mesh::new(positions, None, Some(uvs), triangles, &to_world, true, flip_normals)
        .map_err(|e| props.error("to_world", e))?;
    Ok(Arc::new(mesh))
}

#[cfg(test)]
mod tests {
    use super::*;
    use luz_core::props::SrcPos;

    #[test]
    fn unit_cube_has_outward_faces_and_area_24() {
        let mut p = Props::new("shape", "cube", SrcPos { file: "t".into(), line: 1, col: 1 }, std::path::Path::new("."));
        let s = create(&mut p).unwrap();
        let m = s.mesh().unwrap();
        assert!((s.area() - 24.0).abs() < 1e-4);
        for k in 0..m.triangles.len() as u32 {
            let g = m.geom_at(k, Vec2::new(1.0 / 3.0, 1.0 / 3.0));
            assert!(g.ng.dot(g.p) > 0.0, "face {k} points inwards");
        }
    }
}
