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
//!
//! Points for area lights are sampled by solid angle, uniformly in the spherical rectangle the
//! shape subtends (Ureña, Fajardo & King 2013, "An Area-Preserving Parametrization for
//! Spherical Rectangles", §3–4). Where that is ill-conditioned — a sheared `to_world` (not a
//! rectangle), a solid angle below 10⁻³ sr (far away: area sampling is then nearly uniform in
//! solid angle too) or a reference point in the rectangle's plane — uniform area sampling is
//! used; `pdf_direction` makes the same choice from the same inputs.

use crate::readers::MeshData;
use glam::{Vec2, Vec3, Vec4, Vec4Swizzles};
use luz_core::geometry::{Aabb, Ray};
use luz_core::props::{Props, Result};
use luz_core::shape::{DirectionSample, Mesh, Parallelogram, PositionSample, PrimHit, Shape, SurfaceGeom};
use std::sync::Arc;

pub fn create(props: &mut Props) -> Result<Arc<dyn Shape>> {
    let data = MeshData {
        positions: vec![
            Vec3::new(-1., -1., 0.),
            Vec3::new(1., -1., 0.),
            Vec3::new(1., 1., 0.),
            Vec3::new(-1., 1., 0.),
        ],
        normals: None,
        uvs: Some(vec![
            Vec2::new(0., 0.),
            Vec2::new(1., 0.),
            Vec2::new(1., 1.),
            Vec2::new(0., 1.),
        ]),
        triangles: vec![[0, 1, 2], [2, 3, 0]],
    };
    let to_world = props.transform("to_world")?;
    let flip_normals = props.bool("flip_normals", false)?;
    // Accepted as in Mitsuba; the faces are flat either way.
    props.bool("face_normals", true)?;
    let mesh = luz_core::shape::Mesh::new(
        data.positions,
        None,
        data.uvs,
        data.triangles,
        &to_world,
        true,
        flip_normals,
    )
    .map_err(|e| props.error("to_world", e))?;
    Ok(Arc::new(Rectangle::new(mesh)))
}

/// The rectangle's two triangles, plus what sampling needs.
pub struct Rectangle {
    /// Shared with the scene ([`Shape::shared_mesh`]).
    mesh: Arc<Mesh>,
    /// The corner, edges, normal, area and solid-angle estimate (also the scene's, through
    /// [`Shape::parallelogram`]: its area samples are made there).
    pg: Parallelogram,
    /// The unit edge directions towards uv (1, 0) and (0, 1) (`pg.z` is their cross product),
    /// their lengths.
    ex: Vec3,
    ey: Vec3,
    len: Vec2,
    /// 10⁻⁴ of the longer edge: nearer its plane than this, a point sees no spherical rectangle.
    min_height: f32,
}

/// Smallest solid angle sampled as a spherical rectangle (below it, area sampling).
const MIN_SOLID_ANGLE: f32 = 1e-3;

/// The spherical rectangle seen from a point o (Ureña et al. 2013, §3), in the rectangle's frame
/// (`ex`, `ey`, `z`) with origin o.
struct SphRect {
    x0: f32,
    x1: f32,
    y0: f32,
    y1: f32,
    /// The plane's height on o's side, −|dz| (the paper's frame has z0 < 0).
    z0: f32,
    /// (corner − o)·z: `dz · z` is the paper's `z0 · z` (its z is ±`z`, the sign of dz's).
    dz: f32,
    b0: f32,
    b1: f32,
    k: f32,
    /// Solid angle.
    s: f32,
}

impl Rectangle {
    pub fn new(mesh: Mesh) -> Rectangle {
        let p = &mesh.positions;
        let (corner, e1, e3) = (p[0], p[1] - p[0], p[3] - p[0]);
        let len = Vec2::new(e1.length(), e3.length());
        let (ex, ey) = (e1 / len.x, e3 / len.y);
        let rectangular = ex.is_finite() && ey.is_finite() && ex.dot(ey).abs() < 1e-5;
        let n = mesh.sample_position(Vec2::splat(0.5)).n;
        let (len_xy, inv_area) = (len.x * len.y, 1.0 / mesh.area());
        Rectangle {
            mesh: Arc::new(mesh),
            pg: Parallelogram {
                corner,
                e1,
                e3,
                n,
                inv_area,
                z: ex.cross(ey),
                centre: corner + 0.5 * (e1 + e3),
                len_xy,
                rectangular,
            },
            ex,
            ey,
            len,
            min_height: 1e-4 * len.max_element(),
        }
    }

    /// [`Shape::sample_direction`] by solid angle: `None` where [`Rectangle::spherical_rect`] is
    /// ill-conditioned (area sampling then), else the sample, `None` if not finite. Inlined, with
    /// the set-up, into [`Shape::sample_direction_near`] (the scene's area samples do not get
    /// there: it makes them itself), so that the spherical rectangle stays in registers.
    #[inline(always)]
    fn sample_spherical(&self, r: Vec3, u: Vec2) -> Option<Option<DirectionSample>> {
        let q = self.spherical_rect(r)?;
        let (xu, yv) = q.sample(u);
        let p = r + xu * self.ex + yv * self.ey + q.dz * self.pg.z;
        let uv = Vec2::new(
            ((xu - q.x0) / self.len.x).clamp(0.0, 1.0),
            ((yv - q.y0) / self.len.y).clamp(0.0, 1.0),
        );
        let pdf = 1.0 / q.s;
        Some((p.is_finite() && pdf.is_finite()).then(|| DirectionSample::new(r, p, self.pg.n, uv, pdf)))
    }

    /// The spherical rectangle `o` samples (`None` where area sampling is used instead): the
    /// choice `sample_direction` and `pdf_direction` make, for the tests.
    #[cfg(test)]
    fn spherical(&self, o: Vec3) -> Option<SphRect> {
        if !self.pg.worth_spherical(o) {
            return None;
        }
        self.spherical_rect(o)
    }

    /// The spherical rectangle seen from `o`, or `None` where it is ill-conditioned.
    #[inline]
    fn spherical_rect(&self, o: Vec3) -> Option<SphRect> {
        let d = self.pg.corner - o;
        let (x0, y0, dz) = (d.dot(self.ex), d.dot(self.ey), d.dot(self.pg.z));
        // In (or numerically at) the plane: the spherical rectangle degenerates.
        if !(dz.abs() > self.min_height) {
            return None;
        }
        // The frame's z is flipped to face o when dz > 0: z0 = −|dz| either way.
        let z0 = -dz.abs();
        let (x1, y1) = (x0 + self.len.x, y0 + self.len.y);
        // The inner normals of the four great-circle edges (§3, eq. 3–4) are (0, z0, −y0),
        // (−z0, 0, x1), (0, −z0, y1) and (z0, 0, −x0), normalized: in four lanes, their
        // lengths from z0² + c² (c the other non-zero component) and their z components w. The
        // dot product of two neighbours is then the product of their w: each other term is a
        // product with a component 0·(1/length), zero wherever the lengths' reciprocals and
        // z0 are finite — so the same bits as normalizing the vectors and taking the three-term
        // dot products. Elsewhere those give NaN (no solid angle), except for an infinite z0,
        // where both forms give w = 0 and a solid angle of 0; `w · (1/length)` is finite
        // exactly where the reciprocals are finite and the other components too.
        let c = Vec4::new(y0, x1, y1, x0);
        let len2 = Vec4::splat(z0 * z0) + c * c;
        let inv_len = 1.0 / len2.sqrt();
        let w = Vec4::new(-y0, x1, y1, -x0) * inv_len;
        if !(w * inv_len).is_finite() {
            return None;
        }
        // `Vec4::clamp` is `f32::clamp` lane by lane for these finite values.
        let cos = (-(w * w.yzwx())).clamp(-Vec4::ONE, Vec4::ONE);
        let g = luz_core::simd_math::acos4(cos);
        let k = 2.0 * luz_core::PI - g.z - g.w;
        let s = g.x + g.y - k;
        if !(s > MIN_SOLID_ANGLE) || !s.is_finite() {
            return None;
        }
        Some(SphRect {
            x0,
            x1,
            y0,
            y1,
            z0,
            dz,
            b0: w.x,
            b1: w.z,
            k,
            s,
        })
    }
}

impl SphRect {
    /// The point for `u` (§4, Algorithm 1), in rectangle coordinates (x, y) relative to `o`.
    fn sample(&self, u: Vec2) -> (f32, f32) {
        // Invert the solid angle of the sub-rectangle [x0, xu] for xu.
        let au = u.x * self.s + self.k;
        // au lies in [0, 4π] (k and s in [0, 2π]).
        let (sin_au, cos_au) = luz_core::simd_math::sin_cos(au);
        let fu = (cos_au * self.b0 - self.b1) / sin_au;
        let cu = (1.0 / (fu * fu + self.b0 * self.b0).sqrt())
            .copysign(fu)
            .clamp(-1.0, 1.0);
        let xu = (-(cu * self.z0) / (1.0 - cu * cu).max(1e-12).sqrt()).clamp(self.x0, self.x1);
        let xu = if xu.is_finite() { xu } else { self.x0 };
        // Then y uniformly in the projected height h = y/√(d² + y²).
        let d = (xu * xu + self.z0 * self.z0).sqrt();
        let h0 = self.y0 / (d * d + self.y0 * self.y0).sqrt();
        let h1 = self.y1 / (d * d + self.y1 * self.y1).sqrt();
        let hv = h0 + u.y * (h1 - h0);
        let hv2 = hv * hv;
        let yv = if hv2 < 1.0 - 1e-6 {
            hv * d / (1.0 - hv2).sqrt()
        } else {
            self.y1
        };
        (xu, yv.clamp(self.y0, self.y1))
    }
}

impl Shape for Rectangle {
    fn mesh(&self) -> Option<&Mesh> {
        Some(&self.mesh)
    }
    fn shared_mesh(self: Arc<Self>) -> Option<Arc<Mesh>> {
        Some(self.mesh.clone())
    }
    fn prim_count(&self) -> u32 {
        self.mesh.prim_count()
    }
    fn prim_bounds(&self, prim: u32) -> Aabb {
        self.mesh.prim_bounds(prim)
    }
    fn intersect(&self, prim: u32, ray: &Ray) -> Option<PrimHit> {
        self.mesh.intersect(prim, ray)
    }
    fn surface(&self, prim: u32, ray: &Ray, hit: &PrimHit) -> SurfaceGeom {
        self.mesh.surface(prim, ray, hit)
    }
    fn surface_without_uv(&self, prim: u32, ray: &Ray, hit: &PrimHit) -> SurfaceGeom {
        self.mesh.surface_without_uv(prim, ray, hit)
    }
    fn area(&self) -> f32 {
        self.mesh.area()
    }
    fn sample_position(&self, u: Vec2) -> PositionSample {
        self.pg.sample_position(u)
    }

    fn sample_direction(&self, r: &Vec3, u: Vec2) -> Option<DirectionSample> {
        if self.pg.worth_spherical(*r) {
            return self.sample_direction_near(r, u);
        }
        self.pg.sample_area(*r, u)
    }

    fn sample_direction_near(&self, r: &Vec3, u: Vec2) -> Option<DirectionSample> {
        match self.sample_spherical(*r, u) {
            Some(s) => s,
            None => self.pg.sample_area(*r, u),
        }
    }

    fn pdf_direction(&self, r: Vec3, p: Vec3, n: Vec3) -> f32 {
        if self.pg.worth_spherical(r) {
            return self.pdf_direction_near(r, p, n);
        }
        self.pg.pdf_area(r, p, n)
    }

    fn pdf_direction_near(&self, r: Vec3, p: Vec3, n: Vec3) -> f32 {
        match self.spherical_rect(r) {
            Some(q) => 1.0 / q.s,
            None => self.pg.pdf_area(r, p, n),
        }
    }

    fn parallelogram(&self) -> Option<Parallelogram> {
        Some(self.pg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use luz_core::rng::Sampler;

    fn rect(to_world: glam::Mat4) -> Rectangle {
        let mesh = Mesh::new(
            vec![
                Vec3::new(-1., -1., 0.),
                Vec3::new(1., -1., 0.),
                Vec3::new(1., 1., 0.),
                Vec3::new(-1., 1., 0.),
            ],
            None,
            Some(vec![
                Vec2::new(0., 0.),
                Vec2::new(1., 0.),
                Vec2::new(1., 1.),
                Vec2::new(0., 1.),
            ]),
            vec![[0, 1, 2], [2, 3, 0]],
            &to_world,
            true,
            false,
        )
        .unwrap();
        Rectangle::new(mesh)
    }

    /// Solid angle of an axis-aligned rectangle [x0, x1] × [y0, y1] at height h above the
    /// origin, by the corner formula Ω = Σ ± atan(xy / (h √(x² + y² + h²))).
    fn solid_angle(x0: f64, x1: f64, y0: f64, y1: f64, h: f64) -> f64 {
        let f = |x: f64, y: f64| (x * y / (h * (x * x + y * y + h * h).sqrt())).atan();
        f(x1, y1) - f(x0, y1) - f(x1, y0) + f(x0, y0)
    }

    #[test]
    fn solid_angle_matches_the_closed_form_and_samples_are_uniform() {
        // Rectangle [0.5, 3.5] × [−1, 1] (scaled by 1.5 and 1, moved by 2 in x), seen from
        // (0, 0, 0.8) above and from below.
        let m = glam::Mat4::from_translation(Vec3::new(2.0, 0.0, 0.0))
            * glam::Mat4::from_scale(Vec3::new(1.5, 1.0, 1.0));
        let r = rect(m);
        for h in [0.8f32, -0.8] {
            let o = Vec3::new(0.0, 0.0, h);
            let q = r.spherical(o).expect("well conditioned");
            let want = solid_angle(0.5, 3.5, -1.0, 1.0, h.abs() as f64);
            assert!((q.s as f64 / want - 1.0).abs() < 1e-4, "{} vs {want}", q.s);
            // Uniform in solid angle: the fraction of samples landing in x < 2 equals the
            // sub-rectangle's share of the solid angle (binomial, 5σ).
            let share = solid_angle(0.5, 2.0, -1.0, 1.0, h.abs() as f64) / want;
            let mut rng = Sampler::new(3, 0);
            let n = 100_000;
            let mut inside = 0;
            for _ in 0..n {
                let ps = r.sample_direction(&o, rng.next_2d()).unwrap();
                let pdf = ps.pdf;
                assert!(
                    ps.p.z.abs() < 1e-5
                        && (0.5..=3.5).contains(&ps.p.x)
                        && ps.p.y.abs() <= 1.0 + 1e-5
                );
                assert!((pdf - 1.0 / q.s).abs() < 1e-6 * pdf);
                assert!(
                    (ps.uv.x - (ps.p.x - 0.5) / 3.0).abs() < 1e-4
                        && (ps.uv.y - (ps.p.y + 1.0) / 2.0).abs() < 1e-4
                );
                inside += (ps.p.x < 2.0) as usize;
            }
            let frac = inside as f64 / n as f64;
            let sd = (share * (1.0 - share) / n as f64).sqrt();
            assert!((frac - share).abs() < 5.0 * sd, "{frac} vs {share}");
        }
    }

    /// `spherical_rect`'s closed form against the normalized edge normals and their full dot
    /// products (the paper's construction), bit for bit, from points near and far.
    #[test]
    fn spherical_set_up_matches_the_full_normals() {
        let reference = |r: &Rectangle, o: Vec3| -> Option<[f32; 4]> {
            let d = r.pg.corner - o;
            let (x0, y0, mut z0) = (d.dot(r.ex), d.dot(r.ey), d.dot(r.pg.z));
            if !(z0.abs() > 1e-4 * r.len.max_element()) {
                return None;
            }
            if z0 > 0.0 {
                z0 = -z0;
            }
            let (x1, y1) = (x0 + r.len.x, y0 + r.len.y);
            let n0 = Vec3::new(0.0, z0, -y0).normalize();
            let n1 = Vec3::new(-z0, 0.0, x1).normalize();
            let n2 = Vec3::new(0.0, -z0, y1).normalize();
            let n3 = Vec3::new(z0, 0.0, -x0).normalize();
            let angle = |a: Vec3, b: Vec3| luz_core::simd_math::acos((-a.dot(b)).clamp(-1.0, 1.0));
            let (g0, g1, g2, g3) = (angle(n0, n1), angle(n1, n2), angle(n2, n3), angle(n3, n0));
            let k = 2.0 * luz_core::PI - g2 - g3;
            let s = g0 + g1 - k;
            (s > MIN_SOLID_ANGLE && s.is_finite()).then_some([n0.z, n2.z, k, s])
        };
        let m = glam::Mat4::from_rotation_translation(
            glam::Quat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 0.7),
            Vec3::new(0.5, -2.0, 1.0),
        ) * glam::Mat4::from_scale(Vec3::new(1.5, 0.25, 1.0));
        let mut rng = Sampler::new(5, 2);
        for r in [rect(glam::Mat4::IDENTITY), rect(m)] {
            let mut some = 0;
            for i in 0..20_000 {
                let scale = [0.01, 1.0, 10.0, 1e4][i % 4];
                let o = (Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) - 0.5) * scale;
                let got = r.spherical_rect(o).map(|q| [q.b0, q.b1, q.k, q.s].map(f32::to_bits));
                assert_eq!(got, reference(&r, o).map(|v| v.map(f32::to_bits)), "{o}");
                some += got.is_some() as usize;
            }
            assert!(some > 5000, "{some}");
        }
    }

    #[test]
    fn ill_conditioned_cases_fall_back_to_area_sampling() {
        let r = rect(glam::Mat4::IDENTITY);
        // In the plane, and very far away.
        assert!(r.spherical(Vec3::new(3.0, 0.0, 0.0)).is_none());
        assert!(r.spherical(Vec3::new(0.0, 0.0, 500.0)).is_none());
        let far = Vec3::new(0.0, 0.0, 500.0);
        let ps = r.sample_direction(&far, Vec2::splat(0.3)).unwrap();
        let pdf = ps.pdf;
        assert!((pdf - r.pdf_direction(far, ps.p, ps.n)).abs() < 1e-3 * pdf);
        // Sheared: not a rectangle.
        let shear = glam::Mat4::from_cols_array(&[
            1.0, 0.0, 0.0, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
        ]);
        assert!(rect(shear).spherical(Vec3::new(0.0, 0.0, 1.0)).is_none());
    }
}
