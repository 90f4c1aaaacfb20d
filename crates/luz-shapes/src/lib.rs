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

#[cfg(test)]
mod tests {
    use glam::{Mat4, Quat, Vec2, Vec3};
    use luz_core::geometry::Ray;
    use luz_core::rng::Sampler;
    use luz_core::sampling::square_to_uniform_sphere;
    use luz_core::shape::Shape;

    /// Rays from random points around `centre` (within `reach`) towards random points near
    /// it: [`Shape::surface_without_uv`] gives the same bits as [`Shape::surface`] but for a
    /// zero uv. Returns how many rays hit.
    fn same_but_for_uv(shape: &dyn Shape, centre: Vec3, reach: f32) -> u32 {
        let bits = |v: Vec3| v.to_array().map(f32::to_bits);
        let mut s = Sampler::new(11, 4);
        let mut hits = 0;
        for _ in 0..400 {
            let o = centre + reach * square_to_uniform_sphere(s.next_2d());
            let target = centre + 0.5 * reach * square_to_uniform_sphere(s.next_2d());
            let ray = Ray::new(o, (target - o).normalize());
            let Some(h) = shape.intersect(0, &ray) else {
                continue;
            };
            let (g, w) = (
                shape.surface(0, &ray, &h),
                shape.surface_without_uv(0, &ray, &h),
            );
            for (x, y) in [(g.p, w.p), (g.ng, w.ng), (g.ns, w.ns), (g.dpdu, w.dpdu)] {
                assert_eq!(bits(x), bits(y));
            }
            assert_eq!(w.uv, Vec2::ZERO);
            hits += 1;
        }
        hits
    }

    #[test]
    fn analytic_shapes_without_uv_are_the_same_but_for_uv() {
        let c = Vec3::new(1.0, -2.0, 3.0);
        let sphere = crate::sphere::Sphere::new(c, 0.7);
        assert!(same_but_for_uv(&sphere, c, 2.0) > 100);
        let cyl = crate::cylinder::Cylinder::new(c, c + Vec3::new(0.3, 0.5, 1.0), 0.4);
        assert!(same_but_for_uv(&cyl, c, 2.0) > 50);
        let m =
            Mat4::from_scale_rotation_translation(Vec3::splat(0.8), Quat::from_rotation_y(0.9), c);
        let disk = crate::disk::Disk::placed(m);
        assert!(same_but_for_uv(&disk, c, 2.0) > 50);
    }
}
