//! `sphere`: an analytic sphere (Mitsuba 3's `sphere`).
//!
//! | parameter      | type      | default  | meaning                                   |
//! |----------------|-----------|----------|-------------------------------------------|
//! | `center`       | point     | 0, 0, 0  |                                           |
//! | `radius`       | float     | 1        |                                           |
//! | `to_world`     | transform | identity | applied after center and radius; rotation, translation and uniform scale only |
//! | `flip_normals` | boolean   | false    | normals point inwards                      |
//!
//! Intersection follows Haines et al., "Precision Improvements for Ray/Sphere Intersection"
//! (Ray Tracing Gems, ch. 7), and hit points are reprojected onto the surface, so spheres stay
//! clean far from the origin. Lights on spheres are sampled by the solid angle they subtend
//! (pbrt-v4 §6.2.4), by area from inside.

use glam::{Vec2, Vec3};
use luz_core::geometry::{Aabb, Frame, Ray, TransformExt};
use luz_core::props::{Props, Result};
use luz_core::PI;
use luz_core::shape::{DirectionSample, PositionSample, PrimHit, Shape, SphereGeometry, SphereLight, SurfaceGeom};
use std::sync::Arc;

/// The centre, radius, object-to-world rotation (for uv and tangents) and orientation, kept as
/// the hit test's geometry (with its double-precision copies), inside the light sampling's
/// [`SphereLight`] (luz-core's, which the scene's area lights call directly).
pub struct Sphere {
    light: SphereLight,
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Shape>> {
    let center = props.point_opt("center")?.unwrap_or(Vec3::ZERO);
    let radius = props.float("radius", 1.0)?;
    if !(radius > 0.0) {
        return Err(props.error("radius", format!("must be positive, got {radius}")));
    }
    let m = props.transform("to_world")?;
    let (ax, ay, az) = (m.x_axis.truncate(), m.y_axis.truncate(), m.z_axis.truncate());
    let (sx, sy, sz) = (ax.length(), ay.length(), az.length());
    let uniform = (sx - sy).abs() <= 1e-4 * sx && (sx - sz).abs() <= 1e-4 * sx
        && ax.dot(ay).abs() <= 1e-4 * sx * sy && ax.dot(az).abs() <= 1e-4 * sx * sz && ay.dot(az).abs() <= 1e-4 * sy * sz;
    if !uniform || !(sx > 0.0) {
        return Err(props.error("to_world", "a sphere's to_world may only rotate, translate and scale uniformly"));
    }
    let flip = props.bool("flip_normals", false)?;
    // A mirroring transform turns the sphere inside out only in orientation, not in shape.
    let mirrored = ax.cross(ay).dot(az) < 0.0;
    let frame = Frame { s: ax / sx, t: ay / sy, n: if mirrored { -az / sz } else { az / sz } };
    let (center, radius) = (m.point(center), radius * sx);
    // Sampling divides by the area 4πr²: it must stay a finite f32.
    if !(4.0 * PI * radius * radius).is_finite() || !center.is_finite() {
        return Err(props.error(
            "radius",
            format!("the sphere's area 4πr² (r = {radius:e} in world space) overflows float32"),
        ));
    }
    Ok(Arc::new(Sphere::with_geometry(SphereGeometry::new(center, radius, frame, flip))))
}

impl Sphere {
    pub fn new(center: Vec3, radius: f32) -> Self {
        Self::with_geometry(SphereGeometry::new(center, radius, Frame::from_normal(Vec3::Z), false))
    }

    fn with_geometry(g: SphereGeometry) -> Self {
        Sphere { light: SphereLight::new(g) }
    }

    /// The hit test and surface geometry, which live in luz-core (the scene calls them too).
    #[inline(always)]
    fn geometry(&self) -> SphereGeometry {
        self.light.g
    }
}

impl Shape for Sphere {
    fn prim_count(&self) -> u32 {
        1
    }

    fn prim_bounds(&self, _: u32) -> Aabb {
        let r = Vec3::splat(self.light.g.radius * (1.0 + 1e-5));
        Aabb { min: self.light.g.center - r, max: self.light.g.center + r }
    }

    fn intersect(&self, _: u32, ray: &Ray) -> Option<PrimHit> {
        let t = self.geometry().intersect(ray.o, ray.d, ray.tmax)?;
        Some(PrimHit { t, uv: Vec2::ZERO })
    }

    fn surface(&self, _: u32, ray: &Ray, hit: &PrimHit) -> SurfaceGeom {
        let (g, local) = self.geometry().geom(ray, hit.t);
        SurfaceGeom { uv: SphereGeometry::uv(local), ..g }
    }

    fn surface_without_uv(&self, _: u32, ray: &Ray, hit: &PrimHit) -> SurfaceGeom {
        self.geometry().geom(ray, hit.t).0
    }

    fn sphere(&self) -> Option<SphereGeometry> {
        Some(self.geometry())
    }

    fn area(&self) -> f32 {
        4.0 * PI * self.light.g.radius * self.light.g.radius
    }

    fn sample_position(&self, u: Vec2) -> PositionSample {
        self.light.sample_position(u)
    }

    fn sample_direction(&self, r: &Vec3, u: Vec2) -> Option<DirectionSample> {
        self.light.sample_direction(r, u)
    }

    fn pdf_direction(&self, r: Vec3, p: Vec3, n: Vec3) -> f32 {
        self.light.pdf_direction(r, p, n)
    }

    fn sphere_light(&self) -> Option<SphereLight> {
        Some(self.light)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use luz_core::rng::Sampler;

    #[test]
    fn hits_far_from_the_origin_are_on_the_surface() {
        let c = Vec3::new(2e4, -2e4, 2e4);
        let s = Sphere::new(c, 0.5);
        let ray = Ray::new(c + Vec3::new(0.1, 0.2, 5.0), -Vec3::Z);
        let h = s.intersect(0, &ray).unwrap();
        let g = s.surface(0, &ray, &h);
        assert!(((g.p - c).length() - 0.5).abs() < 4e-3);
        // The hit is at local (0.1, 0.2, √(0.25 − 0.05)) on the radius-0.5 sphere.
        let expected = Vec3::new(0.1, 0.2, 0.2f32.sqrt()) / 0.5;
        assert!((g.ng - expected).length() < 1e-2, "{}", g.ng);
    }

    #[test]
    fn cone_sampling_points_lie_on_the_sphere_and_pdf_agrees() {
        let s = Sphere::new(Vec3::new(0.0, 0.0, 3.0), 1.0);
        let r = Vec3::ZERO;
        let mut smp = Sampler::new(0, 0);
        for _ in 0..1000 {
            let ps = s.sample_direction(&r, smp.next_2d()).unwrap();
            let pdf = ps.pdf;
            assert!(((ps.p - s.light.g.center).length() - 1.0).abs() < 1e-4);
            // The sampled point faces r (first hit along the ray).
            assert!(ps.n.dot(r - ps.p) >= -1e-4);
            assert!((pdf - s.pdf_direction(r, ps.p, ps.n)).abs() < 1e-3 * pdf);
        }
        // The cone's solid angle integrates the pdf to one: Ω = 2π(1 − cos θmax).
        let omega = 2.0 * PI * (1.0 - (1.0f32 - 1.0 / 9.0).sqrt());
        assert!((s.pdf_direction(r, Vec3::ZERO, Vec3::Z) * omega - 1.0).abs() < 1e-4);
    }
}
