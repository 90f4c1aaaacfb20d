//! `rectangle`: the square [−1, 1]² in the z = 0 plane, normal +z, placed by `to_world`
//! (Mitsuba 3's `rectangle`; uv = ((x+1)/2, (y+1)/2)).
//!
//! | parameter      | type      | default  |
//! |----------------|-----------|----------|
//! | `to_world`     | transform | identity |
//! | `flip_normals` | boolean   | false    |
//! | `face_normals` | boolean   | true     |
//!
//! ```xml
//! <shape type="rectangle"><transform name="to_world"><scale value="2"/></transform></shape>
//! ```

use crate::readers::MeshData;
use glam::{Vec2, Vec3};
use luz_core::props::{Props, Result};
use luz_core::shape::Shape;
use std::sync::Arc;

pub fn create(props: &mut Props) -> Result<Arc<dyn Shape>> {
    let data = MeshData {
        positions: vec![Vec3::new(-1., -1., 0.), Vec3::new(1., -1., 0.), Vec3::new(1., 1., 0.), Vec3::new(-1., 1., 0.)],
        normals: None,
        uvs: Some(vec![Vec2::new(0., 0.), Vec2::new(1., 0.), Vec2::new(1., 1.), Vec2::new(0., 1.)]),
        triangles: vec![[0, 1, 2], [2, 3, 0]],
    };
    let to_world = props.transform("to_world")?;
    let flip_normals = props.bool("flip_normals", false)?;
    // Accepted as in Mitsuba; the faces are flat either way.
    props.bool("face_normals", true)?;
    let mesh = luz_core::shape::Mesh::new(data.positions, None, data.uvs, data.triangles, &to_world, true, flip_normals)
        .map_err(|e| props.error("to_world", e))?;
    Ok(Arc::new(mesh))
}
