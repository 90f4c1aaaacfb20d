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
use luz_core::sampling::square_to_uniform_sphere;
use luz_core::shape::{
    DirectionSample, PositionSample, PrimHit, Shape, SphereGeometry, SurfaceGeom, area_to_solid_angle,
};
use luz_core::{INV_FOUR_PI, PI};
use std::sync::Arc;

/// The centre, radius, object-to-world rotation (for uv and tangents) and orientation, kept as
/// the hit test's geometry (with its double-precision copies).
pub struct Sphere {
    g: SphereGeometry,
    /// r² and the squared distance from the centre within which a point counts as inside (the
    /// light is then sampled by area, not by its cone).
    r2: f32,
    inside2: f32,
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
        let r2 = g.radius * g.radius;
        Sphere { g, r2, inside2: r2 * (1.0 + 1e-4) }
    }

    fn oriented(&self, n: Vec3) -> Vec3 {
        self.g.oriented(n)
    }

    /// The hit test and surface geometry, which live in luz-core (the scene calls them too).
    #[inline(always)]
    fn geometry(&self) -> SphereGeometry {
        self.g
    }
}

impl Shape for Sphere {
    fn prim_count(&self) -> u32 {
        1
    }

    fn prim_bounds(&self, _: u32) -> Aabb {
        let r = Vec3::splat(self.g.radius * (1.0 + 1e-5));
        Aabb { min: self.g.center - r, max: self.g.center + r }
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
        4.0 * PI * self.g.radius * self.g.radius
    }

    fn sample_position(&self, u: Vec2) -> PositionSample {
        let dir = square_to_uniform_sphere(u);
        PositionSample {
            p: self.g.center + self.g.radius * dir,
            n: self.oriented(dir),
            uv: u,
            pdf_area: INV_FOUR_PI / self.r2,
        }
    }

    fn sample_direction(&self, r: &Vec3, u: Vec2) -> Option<DirectionSample> {
        let r = *r;
        let to_c = self.g.center - r;
        let dc2 = to_c.length_squared();
        let r2 = self.r2;
        if dc2 <= self.inside2 {
            let ps = self.sample_position(u);
            return DirectionSample::from_area(r, ps.p, ps.n, ps.uv, ps.pdf_area);
        }
        let dc = dc2.sqrt();
        let sin2_max = r2 / dc2;
        let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
        let one_minus_cos_max = sin2_max / (1.0 + cos_max); // exact even for tiny cones
        // cos θ = 1 − u·(1 − cos θmax), with sin²θ from (1 − cos θ)(1 + cos θ): both stay
        // accurate for cones of 1e-6 sr and less (a sun-sized light), where 1 − cos θmax
        // computed from cos θmax would carry percent-level error.
        let one_minus_cos_t = u.y * one_minus_cos_max;
        let cos_t = 1.0 - one_minus_cos_t;
        let sin2_t = one_minus_cos_t * (2.0 - one_minus_cos_t);
        let (sin_p, cos_p) = luz_core::simd_math::sin_cos_turns(u.x); // of φ = 2π u.x
        // The point where the sampled ray first meets the sphere, as an angle α at the centre
        // measured from the direction towards r.
        let cos_a = sin2_t / sin2_max.sqrt() + cos_t * (1.0 - sin2_t / sin2_max).max(0.0).sqrt();
        let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
        let f = Frame::from_normal(-to_c / dc);
        let dir = f.to_world(Vec3::new(sin_a * cos_p, sin_a * sin_p, cos_a));
        let pdf = 1.0 / (2.0 * PI * one_minus_cos_max);
        Some(DirectionSample::new(r, self.g.center + self.g.radius * dir, self.oriented(dir), Vec2::ZERO, pdf))
    }

    fn pdf_direction(&self, r: Vec3, p: Vec3, n: Vec3) -> f32 {
        let dc2 = (self.g.center - r).length_squared();
        let r2 = self.r2;
        if dc2 <= self.inside2 {
            return area_to_solid_angle(INV_FOUR_PI / r2, r, p, n).unwrap_or(0.0);
        }
        let sin2_max = r2 / dc2;
        let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
        1.0 / (2.0 * PI * sin2_max / (1.0 + cos_max))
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
            assert!(((ps.p - s.g.center).length() - 1.0).abs() < 1e-4);
            // The sampled point faces r (first hit along the ray).
            assert!(ps.n.dot(r - ps.p) >= -1e-4);
            assert!((pdf - s.pdf_direction(r, ps.p, ps.n)).abs() < 1e-3 * pdf);
        }
        // The cone's solid angle integrates the pdf to one: Ω = 2π(1 − cos θmax).
        let omega = 2.0 * PI * (1.0 - (1.0f32 - 1.0 / 9.0).sqrt());
        assert!((s.pdf_direction(r, Vec3::ZERO, Vec3::Z) * omega - 1.0).abs() < 1e-4);
    }
}
