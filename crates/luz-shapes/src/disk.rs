//! `disk`: the unit disk in the z = 0 plane, normal +z, placed by any affine `to_world`
//! (Mitsuba 3's `disk`).
//!
//! | parameter      | type      | default  |
//! |----------------|-----------|----------|
//! | `to_world`     | transform | identity |
//! | `flip_normals` | boolean   | false    |
//!
//! Rays are intersected in the disk's own space; the hit is rebuilt from its local coordinates
//! so that it lies on the plane to the precision of the transform.

use glam::{Mat4, Vec2, Vec3};
use luz_core::PI;
use luz_core::geometry::{Aabb, Ray, TransformExt};
use luz_core::props::{Props, Result};
use luz_core::sampling::square_to_uniform_disk_concentric;
use luz_core::shape::{DiskGeometry, PositionSample, PrimHit, Quadric, Shape, SurfaceGeom};
use std::sync::Arc;

pub struct Disk {
    to_world: Mat4,
    to_object: Mat4,
    n: Vec3,
    area: f32,
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Shape>> {
    let to_world = props.transform("to_world")?;
    let flip = props.bool("flip_normals", false)?;
    let (du, dv) = (to_world.vector(Vec3::X), to_world.vector(Vec3::Y));
    let area = PI * du.cross(dv).length();
    if !area.is_finite() && du.is_finite() && dv.is_finite() {
        return Err(props.error("to_world", "the disk's area overflows float32"));
    }
    if !(area > 0.0) || to_world.determinant() == 0.0 {
        return Err(props.error("to_world", "the transform collapses the disk"));
    }
    let n = to_world.normal(Vec3::Z) * if flip { -1.0 } else { 1.0 };
    Ok(Arc::new(Disk { to_world, to_object: to_world.inverse(), n, area }))
}

impl Disk {
    /// The unit disk placed by `to_world` (invertible, normals not flipped).
    #[cfg(test)]
    pub(crate) fn placed(to_world: Mat4) -> Self {
        let (du, dv) = (to_world.vector(Vec3::X), to_world.vector(Vec3::Y));
        let area = PI * du.cross(dv).length();
        Disk { to_world, to_object: to_world.inverse(), n: to_world.normal(Vec3::Z), area }
    }

    /// The hit test's and hit geometry's view of the disk.
    #[inline(always)]
    fn geometry(&self) -> DiskGeometry {
        DiskGeometry { to_world: self.to_world, to_object: self.to_object, n: self.n }
    }

    fn at_local(&self, l: Vec2) -> Vec3 {
        self.geometry().at_local(l)
    }
}

impl Shape for Disk {
    fn prim_count(&self) -> u32 {
        1
    }

    fn prim_bounds(&self, _: u32) -> Aabb {
        let c = self.to_world.point(Vec3::ZERO);
        let (du, dv) = (self.to_world.vector(Vec3::X), self.to_world.vector(Vec3::Y));
        let ext = Vec3::new(du.x.hypot(dv.x), du.y.hypot(dv.y), du.z.hypot(dv.z)) * (1.0 + 1e-5);
        Aabb { min: c - ext, max: c + ext }
    }

    fn intersect(&self, _: u32, ray: &Ray) -> Option<PrimHit> {
        self.geometry().intersect(ray.o, ray.d, ray.tmax)
    }

    fn quadric(&self) -> Option<Quadric> {
        Some(Quadric::Disk(self.geometry()))
    }

    fn surface(&self, _: u32, _ray: &Ray, hit: &PrimHit) -> SurfaceGeom {
        self.geometry().surface(hit, true)
    }

    fn surface_without_uv(&self, _: u32, _ray: &Ray, hit: &PrimHit) -> SurfaceGeom {
        self.geometry().surface(hit, false)
    }

    fn area(&self) -> f32 {
        self.area
    }

    fn sample_position(&self, u: Vec2) -> PositionSample {
        let l = square_to_uniform_disk_concentric(u);
        PositionSample { p: self.at_local(l), n: self.n, uv: l, pdf_area: 1.0 / self.area }
    }
}
