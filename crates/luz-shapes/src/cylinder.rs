//! `cylinder`: an open circular tube without end caps (Mitsuba 3's `cylinder`).
//!
//! | parameter      | type      | default  | meaning                                   |
//! |----------------|-----------|----------|-------------------------------------------|
//! | `p0`           | point     | 0, 0, 0  | centre of one end                         |
//! | `p1`           | point     | 0, 0, 1  | centre of the other end                   |
//! | `radius`       | float     | 1        |                                           |
//! | `to_world`     | transform | identity | applied after p0, p1 and radius; may scale, but not shear nor stretch the cross-section into an ellipse |
//! | `flip_normals` | boolean   | false    | normals point inwards                     |
//!
//! As in Mitsuba, the tube is the unit cylinder x² + y² = 1, 0 ≤ z ≤ 1 placed by
//! `to_world · translate(p0) · frame(p1 − p0) · scale(radius, radius, |p1 − p0|)`, its normals
//! point away from the axis and uv = (φ/2π, z). Close it with `disk`s for a solid rod.
//!
//! Rays are intersected in an orthonormal frame along the axis, unscaled, with the quadratic
//! solved as in Haines et al., "Precision Improvements for Ray/Sphere Intersection" (Ray Tracing
//! Gems, ch. 7) restricted to the cross-section plane; hit points are reprojected onto the
//! surface, so a ray spawned from the tube (e.g. inside a glass rod) does not find it again.

use glam::{Mat3, Vec2, Vec3};
use luz_core::PI;
use luz_core::geometry::{Aabb, Frame, Ray, TransformExt, offset_distance};
use luz_core::props::{Props, Result};
use luz_core::shape::{CylinderGeometry, PositionSample, PrimHit, Quadric, Shape, SurfaceGeom};
use std::sync::Arc;

pub struct Cylinder {
    /// World position of the centre of the z = 0 end.
    c0: Vec3,
    /// Orthonormal frame: `s`, `t` span the cross-section (object x, y), `n` is the axis.
    frame: Frame,
    radius: f32,
    length: f32,
    flip: bool,
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Shape>> {
    let p0 = props.point_opt("p0")?.unwrap_or(Vec3::ZERO);
    let p1 = props.point_opt("p1")?.unwrap_or(Vec3::Z);
    let radius = props.float("radius", 1.0)?;
    if !(radius > 0.0) {
        return Err(props.error("radius", format!("must be positive, got {radius}")));
    }
    let d = p1 - p0;
    let length = d.length();
    if !(length > 0.0) || !length.is_finite() {
        return Err(props.error("p1", "p0 and p1 must be distinct points"));
    }
    let to_world = props.transform("to_world")?;
    let flip = props.bool("flip_normals", false)?;
    let axis_frame = Frame::from_normal(d / length);
    let lin = Mat3::from_mat4(to_world);
    // Columns of the full object-to-world linear map.
    let (cx, cy, cz) = (
        lin * (axis_frame.s * radius),
        lin * (axis_frame.t * radius),
        lin * (axis_frame.n * length),
    );
    let (lx, ly, lz) = (cx.length(), cy.length(), cz.length());
    let tol = 1e-4;
    let orthogonal = cx.dot(cy).abs() <= tol * lx * ly
        && cx.dot(cz).abs() <= tol * lx * lz
        && cy.dot(cz).abs() <= tol * ly * lz;
    let circular = (lx - ly).abs() <= tol * lx;
    if !(lx > 0.0 && lz > 0.0 && lx.is_finite() && lz.is_finite() && orthogonal && circular) {
        return Err(props.error(
            "to_world",
            "a cylinder's to_world may rotate, translate and scale, but not shear it or make its cross-section elliptic",
        ));
    }
    if !(2.0 * PI * lx * lz).is_finite() {
        return Err(props.error("radius", "the cylinder's area 2πrl overflows float32"));
    }
    Ok(Arc::new(Cylinder::from_frame(
        to_world.point(p0),
        Frame {
            s: cx / lx,
            t: cy / ly,
            n: cz / lz,
        },
        lx,
        lz,
        flip,
    )))
}

impl Cylinder {
    /// A tube of `radius` from `p0` to `p1`.
    pub fn new(p0: Vec3, p1: Vec3, radius: f32) -> Self {
        let d = p1 - p0;
        let length = d.length();
        Self::from_frame(p0, Frame::from_normal(d / length), radius, length, false)
    }

    fn from_frame(c0: Vec3, frame: Frame, radius: f32, length: f32, flip: bool) -> Self {
        Cylinder {
            c0,
            frame,
            radius,
            length,
            flip,
        }
    }

    /// The hit test's view of the tube.
    #[inline(always)]
    fn geometry(&self) -> CylinderGeometry {
        CylinderGeometry {
            c0: self.c0,
            frame: self.frame,
            radius: self.radius,
            length: self.length,
            flip: self.flip,
        }
    }

    /// Point on the tube at unit cross-section direction `(cx, cy)` and height `z` (0..length).
    fn at(&self, dir: Vec2, z: f32) -> Vec3 {
        self.geometry().at(dir, z)
    }

    fn outward(&self, dir: Vec2) -> Vec3 {
        self.geometry().outward(dir)
    }
}

impl Shape for Cylinder {
    fn prim_count(&self) -> u32 {
        1
    }

    fn prim_bounds(&self, _: u32) -> Aabb {
        let a = self.frame.n;
        // Each end circle spans r·sqrt(1 − a_i²) about its centre along axis i.
        let ext = self.radius
            * Vec3::new(
                (1.0 - a.x * a.x).max(0.0).sqrt(),
                (1.0 - a.y * a.y).max(0.0).sqrt(),
                (1.0 - a.z * a.z).max(0.0).sqrt(),
            );
        let c1 = self.c0 + self.length * a;
        let pad = Vec3::splat(
            1e-5 * (self.radius + self.length) + offset_distance(self.c0.abs().max(c1.abs())),
        );
        Aabb {
            min: self.c0.min(c1) - ext - pad,
            max: self.c0.max(c1) + ext + pad,
        }
    }

    fn intersect(&self, _: u32, ray: &Ray) -> Option<PrimHit> {
        self.geometry().intersect(ray.o, ray.d, ray.tmax)
    }

    fn quadric(&self) -> Option<Quadric> {
        Some(Quadric::Cylinder(self.geometry()))
    }

    fn surface(&self, _: u32, ray: &Ray, hit: &PrimHit) -> SurfaceGeom {
        self.geometry().surface(ray, hit, true)
    }

    fn surface_without_uv(&self, _: u32, ray: &Ray, hit: &PrimHit) -> SurfaceGeom {
        self.geometry().surface(ray, hit, false)
    }

    fn area(&self) -> f32 {
        2.0 * PI * self.radius * self.length
    }

    fn sample_position(&self, u: Vec2) -> PositionSample {
        let phi = 2.0 * PI * u.y;
        let dir = Vec2::new(phi.cos(), phi.sin());
        PositionSample {
            p: self.at(dir, u.x * self.length),
            n: self.outward(dir),
            uv: Vec2::new(u.y, u.x),
            pdf_area: 1.0 / self.area(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use luz_core::rng::Sampler;

    fn dist_to_axis(c: &Cylinder, p: Vec3) -> f32 {
        let l = c.frame.to_local(p - c.c0);
        Vec2::new(l.x, l.y).length()
    }

    #[test]
    fn hits_lie_on_the_surface_and_respect_the_ends() {
        let c = Cylinder::new(Vec3::new(1.0, 2.0, 3.0), Vec3::new(1.0, 2.0, 7.0), 0.5);
        // From outside, across the axis: enters at x = 0.5.
        let ray = Ray::new(Vec3::new(-3.0, 2.0, 4.0), Vec3::X);
        let h = c.intersect(0, &ray).unwrap();
        assert!((h.t - 3.5).abs() < 1e-5, "{}", h.t);
        let g = c.surface(0, &ray, &h);
        assert!((g.p - Vec3::new(0.5, 2.0, 4.0)).length() < 1e-5);
        assert!((g.ng + Vec3::X).length() < 1e-5, "outward normal {}", g.ng);
        assert!((g.uv.y - 0.25).abs() < 1e-5);
        // Above and below the tube: miss (open, no caps).
        assert!(
            c.intersect(0, &Ray::new(Vec3::new(-3.0, 2.0, 7.5), Vec3::X))
                .is_none()
        );
        assert!(
            c.intersect(0, &Ray::new(Vec3::new(-3.0, 2.0, 2.5), Vec3::X))
                .is_none()
        );
        // Down the axis: parallel, no hit.
        assert!(
            c.intersect(0, &Ray::new(Vec3::new(1.0, 2.0, 0.0), Vec3::Z))
                .is_none()
        );
        // Through an open end at a slant: hits the inside wall.
        let d = Vec3::new(0.3, 0.0, 1.0).normalize();
        let ray = Ray::new(Vec3::new(1.0, 2.0, 2.0), d);
        let h = c.intersect(0, &ray).unwrap();
        let g = c.surface(0, &ray, &h);
        assert!((dist_to_axis(&c, g.p) - 0.5).abs() < 1e-6);
        assert!(g.ng.dot(ray.d) > 0.0, "seen from inside");
    }

    #[test]
    fn spawned_rays_do_not_find_the_surface_again_far_from_the_origin() {
        let base = Vec3::new(2e4, -2e4, 1e4);
        let c = Cylinder::new(base, base + Vec3::new(3.0, 4.0, 0.0), 0.05);
        let mut smp = Sampler::new(3, 4);
        let mut hits = 0;
        for _ in 0..2000 {
            let ps = c.sample_position(smp.next_2d());
            assert!((dist_to_axis(&c, ps.p) - 0.05).abs() < 4e-3);
            // A ray leaving inwards (as after a reflection inside a rod) hits the far wall.
            let w = luz_core::sampling::square_to_uniform_sphere(smp.next_2d());
            let w = if w.dot(ps.n) > 0.0 { -w } else { w };
            let o = luz_core::geometry::offset_origin(ps.p, ps.n, w);
            if let Some(h) = c.intersect(0, &Ray::new(o, w)) {
                let g = c.surface(0, &Ray::new(o, w), &h);
                assert!(
                    (g.p - ps.p).length() > 1e-3,
                    "self-intersection at t = {}",
                    h.t
                );
                hits += 1;
            }
        }
        assert!(hits > 1000, "{hits}");
    }

    /// The same tube and ray in Mitsuba 3.9.1 (`mi.load_dict` + `scene.ray_intersect`, scalar_rgb)
    /// gave t = 4.588324, p = (1.96603, 0.588324, 0.416026), n = (0.542298, −0.815214, 0.203321),
    /// uv = (0.782744, 0.457205), area 8.706236.
    #[test]
    fn placement_matches_mitsuba() {
        use glam::Mat4;
        use luz_core::props::{SrcPos, Value};
        let pos = SrcPos {
            file: "t.xml".into(),
            line: 1,
            col: 1,
        };
        let mut p = Props::new("shape", "cylinder", pos.clone(), std::path::Path::new("."));
        let m = Mat4::from_translation(Vec3::new(0.5, 0.0, 0.0))
            * Mat4::from_rotation_y(30f32.to_radians())
            * Mat4::from_scale(Vec3::splat(2.0));
        p.insert("p1", Value::Point(Vec3::ONE), pos.clone())
            .unwrap();
        p.insert("radius", Value::Float(0.2), pos.clone()).unwrap();
        p.insert("to_world", Value::Transform(m), pos).unwrap();
        let c = create(&mut p).unwrap();
        p.finish().unwrap();
        let ray = Ray::new(Vec3::new(1.96603, -4.0, 0.416025), Vec3::Y);
        let h = c.intersect(0, &ray).unwrap();
        let g = c.surface(0, &ray, &h);
        assert!((h.t - 4.588324).abs() < 1e-4, "{}", h.t);
        assert!((g.p - Vec3::new(1.96603, 0.588324, 0.416026)).length() < 1e-4);
        assert!((g.ng - Vec3::new(0.542298, -0.815214, 0.203321)).length() < 1e-4);
        assert!(
            (g.uv - Vec2::new(0.782744, 0.457205)).length() < 1e-4,
            "{}",
            g.uv
        );
        assert!((c.area() - 8.706236).abs() < 1e-4);
        // Stretching the cross-section into an ellipse is refused.
        let mut p = Props::new(
            "shape",
            "cylinder",
            SrcPos {
                file: "t.xml".into(),
                line: 1,
                col: 1,
            },
            std::path::Path::new("."),
        );
        p.insert(
            "to_world",
            Value::Transform(Mat4::from_scale(Vec3::new(1.0, 2.0, 1.0))),
            SrcPos {
                file: "t.xml".into(),
                line: 2,
                col: 1,
            },
        )
        .unwrap();
        assert!(create(&mut p).is_err());
    }

    #[test]
    fn area_and_bounds() {
        let c = Cylinder::new(Vec3::ZERO, Vec3::new(0.0, 0.0, 3.0), 0.5);
        assert!((c.area() - 3.0 * PI).abs() < 1e-5);
        let b = c.prim_bounds(0);
        assert!((b.min - Vec3::new(-0.5, -0.5, 0.0)).abs().max_element() < 1e-3);
        assert!((b.max - Vec3::new(0.5, 0.5, 3.0)).abs().max_element() < 1e-3);
        let tilted = Cylinder::new(Vec3::ZERO, Vec3::new(1.0, 1.0, 1.0), 0.2);
        let b = tilted.prim_bounds(0);
        let mut smp = Sampler::new(0, 0);
        for _ in 0..1000 {
            let p = tilted.sample_position(smp.next_2d()).p;
            assert!(
                p.cmpge(b.min).all() && p.cmple(b.max).all(),
                "{p} outside the bounds"
            );
        }
    }
}
