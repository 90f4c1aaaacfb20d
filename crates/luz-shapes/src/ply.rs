//! `ply`: a Stanford PLY mesh, ASCII or binary (Mitsuba 3's `ply`).
//!
//! | parameter         | type      | default  | meaning                                          |
//! |-------------------|-----------|----------|--------------------------------------------------|
//! | `filename`        | string    | required | relative to the scene file                       |
//! | `to_world`        | transform | identity |                                                  |
//! | `face_normals`    | boolean   | false    | flat shading; otherwise the file's vertex normals, or angle-weighted averages of the face normals when it has none |
//! | `flip_normals`    | boolean   | false    |                                                  |
//! | `flip_tex_coords` | boolean   | false    | v → 1 − v                                        |

use luz_core::props::{Props, Result};
use luz_core::shape::Shape;
use std::sync::Arc;

pub fn create(props: &mut Props) -> Result<Arc<dyn Shape>> {
    let path = props.path("filename")?;
    let flip_tex = props.bool("flip_tex_coords", false)?;
    let data = crate::readers::ply::read_ply(&path, flip_tex).map_err(|e| props.error("filename", e))?;
    crate::mesh_params::build(props, data, false)
}
