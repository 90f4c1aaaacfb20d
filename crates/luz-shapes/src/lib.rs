//! Shape plugins. Mesh shapes (rectangle, cube, obj, ply) become a [`luz_core::shape::Mesh`];
//! analytic ones (sphere, disk) implement [`luz_core::shape::Shape`] themselves.
//!
//! Adding a shape: one file with `pub fn create(props: &mut Props) -> Result<Arc<dyn Shape>>`,
//! one line below.

use luz_core::shape::Shape;
use std::sync::Arc;

pub mod readers;

luz_core::plugin_registry! { "shape", Arc<dyn Shape>;
    rectangle => ["rectangle"],
    cube => ["cube"],
    sphere => ["sphere"],
    disk => ["disk"],
    cylinder => ["cylinder"],
    obj => ["obj"],
    ply => ["ply"],
}

/// The parameters every mesh shape shares: `to_world`, `face_normals`, `flip_normals`.
pub(crate) mod mesh_params {
    use luz_core::props::{Error, Props, Result};
    use luz_core::shape::{Mesh, Shape};
    use std::sync::Arc;

    use crate::readers::MeshData;

    pub fn build(
        props: &mut Props,
        data: MeshData,
        default_face_normals: bool,
    ) -> Result<Arc<dyn Shape>> {
        let to_world = props.transform("to_world")?;
        let face_normals = props.bool("face_normals", default_face_normals)?;
        let flip_normals = props.bool("flip_normals", false)?;
        let mesh = Mesh::new(
            data.positions,
            data.normals,
            data.uvs,
            data.triangles,
            &to_world,
            face_normals,
            flip_normals,
        )
        .map_err(|e| Error::at(&props.pos, format!("{}: {e}", props.element())))?;
        Ok(Arc::new(mesh))
    }
}
