//! The shape interface, and the triangle mesh every mesh-based shape (rectangle, cube, obj, ply)
//! becomes. Analytic shapes live in `luz-shapes`, one file each.

use crate::PI;
use crate::geometry::{Aabb, Frame, Ray, TransformExt};
use crate::sampling::square_to_uniform_triangle;
use glam::{DVec3, Mat4, Vec2, Vec3, Vec4};
use std::sync::Arc;

/// A ray's hit on one primitive of a shape.
#[derive(Clone, Copy, Debug)]
pub struct PrimHit {
    pub t: f32,
    /// Barycentrics (b1, b2) for triangles; a shape-specific parameterization otherwise.
    pub uv: Vec2,
}

/// Local geometry at a surface point.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceGeom {
    pub p: Vec3,
    /// Unit geometric normal, on the same side as `ns`.
    pub ng: Vec3,
    /// Unit shading normal (interpolated vertex normal, or `ng`).
    pub ns: Vec3,
    /// Tangent along increasing u (not normalized; may be zero).
    pub dpdu: Vec3,
    pub uv: Vec2,
}

/// A hit on a flat triangle of a mesh that keeps its triangles' shading frames (see
/// [`Mesh::flat_geom_at`]): the frame is the triangle's own, its `n` the geometric normal.
#[derive(Clone, Copy, Debug)]
pub struct FlatGeom {
    pub p: Vec3,
    pub frame: Frame,
    pub uv: Vec2,
}

/// A small flat mesh's triangle as a hit reads it ([`Mesh::flat_triangles`]): its shading frame
/// (as [`Mesh::flat_geom_at`] gives it) and its three vertex positions in one record, so that a
/// hit does one bounds check and no index reads (the positions are copies of the mesh's).
#[derive(Clone, Copy, Debug)]
pub struct FlatTriangle {
    pub frame: Frame,
    pub p: [Vec3; 3],
    /// The frame's columns, (s[k], t[k], n[k], n[k]) for axis k: [`FlatTriangle::local`].
    /// (`[f32; 4]` arrays would spare the `Vec4`s' padding, 120 bytes a record instead of 128,
    /// for one instruction more per hit: Cornell box +0.07%.)
    pub cols: [Vec4; 3],
}

impl FlatTriangle {
    /// The hit at barycentrics (b1, b2), its point interpolated as [`Mesh::geom_at`] does, with
    /// texture coordinates `uv`.
    #[inline(always)]
    pub fn geom(&self, b: Vec2, uv: Vec2) -> FlatGeom {
        let [p0, p1, p2] = self.p;
        let b0 = 1.0 - b.x - b.y;
        FlatGeom {
            p: b0 * p0 + b.x * p1 + b.y * p2,
            frame: self.frame,
            uv,
        }
    }

    /// `frame.to_local(w)` and `w · frame.n` (its z again) as one vector, from the frame's
    /// columns: the same products and sums lane by lane as the dot products', so the same bits.
    #[inline(always)]
    pub fn local(&self, w: Vec3) -> Vec4 {
        self.cols[0] * w.x + self.cols[1] * w.y + self.cols[2] * w.z
    }
}

/// A point sampled on a shape's surface.
#[derive(Clone, Copy, Debug)]
pub struct PositionSample {
    pub p: Vec3,
    pub n: Vec3,
    pub uv: Vec2,
    /// Density with respect to surface area.
    pub pdf_area: f32,
}

pub trait Shape: Send + Sync {
    /// Meshes are flattened into the scene's triangle list and intersected there, without
    /// dynamic dispatch.
    fn mesh(&self) -> Option<&Mesh> {
        None
    }
    /// The mesh [`Shape::mesh`] borrows, as a handle the scene keeps next to the shape: a hit
    /// then reads it without a virtual call (−9% of a Cornell box's `Scene::interaction`).
    fn shared_mesh(self: Arc<Self>) -> Option<Arc<Mesh>> {
        None
    }
    fn prim_count(&self) -> u32;
    fn prim_bounds(&self, prim: u32) -> Aabb;
    /// Closest hit with 0 < t < `ray.tmax`.
    fn intersect(&self, prim: u32, ray: &Ray) -> Option<PrimHit>;
    fn surface(&self, prim: u32, ray: &Ray, hit: &PrimHit) -> SurfaceGeom;
    /// [`Shape::surface`] for a scene in which nothing reads `uv` (no texture: see
    /// [`crate::scene::Scene::set_reads_uv`]): the same position and frame bits, `uv` zero. A
    /// shape whose uv is more than a few instructions (the sphere's atan2 and acos) skips it.
    fn surface_without_uv(&self, prim: u32, ray: &Ray, hit: &PrimHit) -> SurfaceGeom {
        self.surface(prim, ray, hit)
    }
    fn area(&self) -> f32;
    fn sample_position(&self, u: Vec2) -> PositionSample;

    /// Samples a point seen from `r`: the point, the direction and distance to it and its
    /// solid-angle density at `r`. Default: area sampling converted to solid angle. `r` by
    /// reference: the caller's reference point is passed where it lies, not copied for the
    /// virtual call.
    fn sample_direction(&self, r: &Vec3, u: Vec2) -> Option<DirectionSample> {
        let ps = self.sample_position(u);
        DirectionSample::from_area(*r, ps.p, ps.n, ps.uv, ps.pdf_area)
    }

    /// Solid-angle density at `r` of [`Shape::sample_direction`] choosing the point `p` (normal `n`).
    fn pdf_direction(&self, r: Vec3, p: Vec3, n: Vec3) -> f32 {
        area_to_solid_angle(1.0 / self.area(), r, p, n).unwrap_or(0.0)
    }

    /// The shape as a [`Parallelogram`] whose area sampling [`Shape::sample_direction`] and
    /// [`Shape::pdf_direction`] use wherever [`Parallelogram::worth_spherical`] is false (a
    /// rectangle): a light on it is then sampled there without a virtual call. `None` (the
    /// default) for every other shape.
    fn parallelogram(&self) -> Option<Parallelogram> {
        None
    }

    /// [`Shape::sample_direction`] where the caller found [`Parallelogram::worth_spherical`]
    /// true for the shape's [`Shape::parallelogram`] (not tested again). Default:
    /// [`Shape::sample_direction`].
    fn sample_direction_near(&self, r: &Vec3, u: Vec2) -> Option<DirectionSample> {
        self.sample_direction(r, u)
    }

    /// [`Shape::pdf_direction`] where the caller found [`Parallelogram::worth_spherical`] true,
    /// as [`Shape::sample_direction_near`]. Default: [`Shape::pdf_direction`].
    fn pdf_direction_near(&self, r: Vec3, p: Vec3, n: Vec3) -> f32 {
        self.pdf_direction(r, p, n)
    }

    /// The shape's geometry when it is one sphere: the scene then intersects it and builds its
    /// hits' geometry itself, without a virtual call.
    fn sphere(&self) -> Option<SphereGeometry> {
        None
    }

    /// The shape as a [`SphereLight`] whose sampling [`Shape::sample_direction`] and
    /// [`Shape::pdf_direction`] are (a sphere): a light on it is then sampled without a virtual
    /// call. `None` (the default) for every other shape.
    fn sphere_light(&self) -> Option<SphereLight> {
        None
    }

    /// The shape's hit test when it is one cylinder or disk: the scene then runs it in its
    /// traversal, without a virtual call.
    fn quadric(&self) -> Option<Quadric> {
        None
    }
}

/// A point sampled on a shape as seen from a reference point ([`Shape::sample_direction`]).
#[derive(Clone, Copy, Debug)]
pub struct DirectionSample {
    pub p: Vec3,
    pub n: Vec3,
    pub uv: Vec2,
    /// The unit direction from the reference point to `p`, and the distance.
    pub d: Vec3,
    pub dist: f32,
    /// Solid-angle density at the reference point.
    pub pdf: f32,
}

impl DirectionSample {
    /// The point `p` (normal `n`, parameter `uv`) seen from `r` with solid-angle density `pdf`.
    #[inline]
    pub fn new(r: Vec3, p: Vec3, n: Vec3, uv: Vec2, pdf: f32) -> Self {
        let to = p - r;
        let dist = to.length();
        DirectionSample {
            p,
            n,
            uv,
            d: to / dist,
            dist,
            pdf,
        }
    }

    /// The point `p` chosen with area density `pdf_area`, seen from `r`: the density in solid
    /// angle is [`area_to_solid_angle`]'s, from the same distance (computed once for both).
    #[inline]
    pub fn from_area(r: Vec3, p: Vec3, n: Vec3, uv: Vec2, pdf_area: f32) -> Option<Self> {
        let to = p - r;
        let (pdf, dist) = solid_angle_density(pdf_area, to, n)?;
        Some(DirectionSample {
            p,
            n,
            uv,
            d: to / dist,
            dist,
            pdf,
        })
    }
}

/// Below this estimated solid angle (sr) a rectangle's spherical sampling costs more than it
/// saves: on the Cornell box (light ≈ 0.04 sr from the floor) it took 20% more time for 4% less
/// relMSE.
pub(crate) const CHEAP_SOLID_ANGLE: f32 = 0.1;

/// A flat parallelogram (a rectangle's shape, sheared or not) as its light samples see it:
/// uniform area sampling through its edges, and the small-angle test of whether a point sees
/// enough of it for solid-angle sampling (which the shape does itself).
#[derive(Clone, Copy, Debug)]
pub struct Parallelogram {
    /// Corner of uv (0, 0) and the edges towards uv (1, 0) and (0, 1): uv ↦ corner + u·e1 +
    /// v·e3 covers the shape uniformly.
    pub corner: Vec3,
    pub e1: Vec3,
    pub e3: Vec3,
    /// Outward normal (after `flip_normals`).
    pub n: Vec3,
    /// 1 / area, the density of area sampling.
    pub inv_area: f32,
    /// The unit edges' cross product, the centre and the edges' lengths' product, for the
    /// solid-angle estimate.
    pub z: Vec3,
    pub centre: Vec3,
    pub len_xy: f32,
    /// Whether the edges are orthogonal (no shear), so that solid-angle sampling applies.
    pub rectangular: bool,
}

impl Parallelogram {
    /// Whether `o` may see a spherical rectangle worth sampling by solid angle (where this is
    /// false, area sampling is used).
    #[inline(always)]
    pub fn worth_spherical(&self, o: Vec3) -> bool {
        // Where the rectangle subtends little, area sampling is nearly as good and far cheaper:
        // decide from the small-angle estimate A·|cos θ|/d² before the spherical set-up.
        let to_c = self.centre - o;
        let d2 = to_c.length_squared();
        let approx = self.len_xy * self.z.dot(to_c).abs() / (d2 * d2.sqrt());
        self.rectangular && approx > CHEAP_SOLID_ANGLE
    }

    /// Uniform in area through the uv parametrization (as Mitsuba's `rectangle`).
    #[inline(always)]
    pub fn sample_position(&self, u: Vec2) -> PositionSample {
        PositionSample {
            p: self.corner + u.x * self.e1 + u.y * self.e3,
            n: self.n,
            uv: u,
            pdf_area: self.inv_area,
        }
    }

    /// Area sampling seen from `r`: [`Parallelogram::sample_position`] converted to solid angle.
    #[inline(always)]
    pub fn sample_area(&self, r: Vec3, u: Vec2) -> Option<DirectionSample> {
        let ps = self.sample_position(u);
        DirectionSample::from_area(r, ps.p, ps.n, ps.uv, ps.pdf_area)
    }

    /// The density of [`Parallelogram::sample_area`] at `r` choosing `p` (normal `n`).
    #[inline(always)]
    pub fn pdf_area(&self, r: Vec3, p: Vec3, n: Vec3) -> f32 {
        area_to_solid_angle(self.inv_area, r, p, n).unwrap_or(0.0)
    }
}

/// pdf_ω = pdf_A · r² / |cos θ| (pbrt-v4 §4.2.3).
#[inline]
pub fn area_to_solid_angle(pdf_area: f32, r: Vec3, p: Vec3, n: Vec3) -> Option<f32> {
    solid_angle_density(pdf_area, p - r, n).map(|(pdf, _)| pdf)
}

/// [`area_to_solid_angle`] for the vector `to` from the reference point to the surface point
/// (normal `n`), with the distance |to| it used.
#[inline]
fn solid_angle_density(pdf_area: f32, to: Vec3, n: Vec3) -> Option<(f32, f32)> {
    let dist2 = to.length_squared();
    if !(dist2 > 0.0) {
        return None;
    }
    let dist = dist2.sqrt();
    let cos = (n.dot(to) / dist).abs();
    if !(cos > 0.0) {
        return None;
    }
    let pdf = pdf_area * dist2 / cos;
    pdf.is_finite().then_some((pdf, dist))
}

/// Meshes up to this many triangles keep, flat ones, each triangle's shading frame (also by
/// columns) and vertex positions (at most 8 MiB, [`Mesh::flat`]), smooth ones their face
/// normals (768 KiB) and, with uvs, a tangent per triangle (another 768 KiB, [`Mesh::face_t`]): a hit then reads them instead of
/// computing them (the normal: a cross product, a square root and a division, +3% of a Cornell
/// box's instructions; a flat triangle's frame: −5.5%, its bitangent too: another −1.1%).
pub const STORED_FACE_NORMALS: usize = 1 << 16;

/// A triangle mesh in world space.
pub struct Mesh {
    pub positions: Vec<Vec3>,
    pub normals: Option<Vec<Vec3>>,
    pub uvs: Option<Vec<Vec2>>,
    pub triangles: Vec<[u32; 3]>,
    pub face_normals: bool,
    pub flip_normals: bool,
    /// Unit face normals (flipped with `flip_normals`), kept for smooth meshes (with vertex
    /// normals) of at most [`STORED_FACE_NORMALS`] triangles; flat ones read theirs from
    /// `flat`, larger ones recompute theirs per hit (the same bits), 12 bytes per triangle
    /// less where the memory matters.
    face_n: Option<Vec<Vec3>>,
    /// For the same smooth meshes, when they have uvs: each triangle's dp/du (the uv
    /// derivatives then cost nothing per hit). 12 bytes per triangle.
    face_t: Option<Vec<Vec3>>,
    /// For flat meshes (no vertex normals) of at most [`STORED_FACE_NORMALS`] triangles: each
    /// triangle's `Frame::from_normal_tangent(n, dp/du)` for its unit face normal `n`, the
    /// shading frame at every point of it (no normal to interpolate or tilt), with its vertex
    /// positions, and the frame's columns again. 128 bytes per triangle; shared with the
    /// scene's instances of the mesh.
    flat: Option<Arc<[FlatTriangle]>>,
    /// Cumulative triangle areas for area sampling, made on first use.
    area_cdf: std::sync::OnceLock<Vec<f32>>,
    area: f32,
}

impl Mesh {
    /// Builds a world-space mesh from object-space data. Without vertex normals (and unless
    /// `face_normals`), vertex normals are computed as the angle-weighted average of the adjacent
    /// faces' normals (Thürmer & Wüthrich 1998), as Mitsuba 3 does.
    pub fn new(
        positions: Vec<Vec3>,
        normals: Option<Vec<Vec3>>,
        uvs: Option<Vec<Vec2>>,
        triangles: Vec<[u32; 3]>,
        to_world: &Mat4,
        face_normals: bool,
        flip_normals: bool,
    ) -> Result<Mesh, String> {
        if triangles.is_empty() {
            return Err("mesh has no triangles".into());
        }
        use rayon::prelude::*;
        let n = positions.len();
        let bad = |t: &[u32; 3]| t.iter().any(|&i| i as usize >= n);
        // Checked a block at a time (rayon's per-item search costs more than the test), the
        // first bad one looked for only if there is one.
        if triangles.par_chunks(1 << 12).any(|ts| ts.iter().any(bad))
            && let Some(t) = triangles.par_iter().find_first(|t| bad(t))
        {
            return Err(format!(
                "triangle {t:?} refers to a vertex beyond the {n} vertices"
            ));
        }
        if normals.as_ref().is_some_and(|v| v.len() != n)
            || uvs.as_ref().is_some_and(|v| v.len() != n)
        {
            return Err("normals or texture coordinates do not match the vertex count".into());
        }
        // Transformed in place, here and below: a new list would free the old one, and glibc
        // then keeps freed blocks of up to that size (6 MB at 10⁶ triangles) instead of
        // returning them, for the rest of the run (its mmap threshold follows the largest block
        // freed).
        let mut positions = positions;
        positions
            .par_iter_mut()
            .for_each(|p| *p = to_world.point(*p));
        if positions
            .par_chunks(1 << 12)
            .any(|ps| ps.iter().any(|p| !p.is_finite()))
        {
            return Err("mesh has non-finite vertex positions".into());
        }
        // The area: summed with the computed normals' pass when there is one.
        let mut area = None;
        let normals = if face_normals {
            None
        } else {
            let inv_t = to_world.inverse().transpose();
            Some(match normals {
                Some(mut ns) => {
                    ns.par_iter_mut()
                        .for_each(|v| *v = inv_t.transform_vector3(*v).normalize_or_zero());
                    ns
                }
                None => {
                    let (ns, a) = angle_weighted_normals(&positions, &triangles);
                    area = Some(a);
                    ns
                }
            })
        };
        // Cross-product lengths in parallel; the area sum in triangle order. (Face normals are not stored: [`Mesh::face_normal`] recomputes one
        // per hit from the vertices, the same bits for 12 bytes per triangle less.)
        // The cumulative areas are not kept: only emitters sample by area, and they make them
        // on first use ([`Mesh::area_cdf`]; 4 bytes per triangle less for every other mesh).
        // A block at a time (no list of them all).
        let area = area.unwrap_or_else(|| {
            let mut lengths = Vec::with_capacity(NORMAL_BLOCK.min(triangles.len()));
            let mut area = 0.0f64;
            for ts in triangles.chunks(NORMAL_BLOCK) {
                ts.par_iter()
                    .map(|t| cross_length(&positions, t))
                    .collect_into_vec(&mut lengths);
                area = lengths.iter().fold(area, |acc, &l| add_area(acc, l));
            }
            area
        }) as f32;
        // Edges of f32 positions can still give an infinite (or ∞ − ∞ = NaN) cross product.
        if !area.is_finite() {
            return Err(
                "the mesh's surface area overflows float32 (its vertices are too far apart for single precision)"
                    .into(),
            );
        }
        if !(area > 0.0) {
            return Err("mesh has zero surface area".into());
        }
        let sign = if flip_normals { -1.0 } else { 1.0 };
        let small = triangles.len() <= STORED_FACE_NORMALS;
        let face_n: Option<Vec<Vec3>> = (small && normals.is_some()).then(|| {
            triangles
                .iter()
                .map(|t| unit_face_normal(t.map(|i| positions[i as usize]), sign))
                .collect()
        });
        let face_t = match (&normals, &uvs) {
            (Some(_), Some(uvs)) if small => Some(
                triangles
                    .iter()
                    .map(|t| {
                        uv_tangent(t.map(|i| positions[i as usize]), t.map(|i| uvs[i as usize]))
                    })
                    .collect(),
            ),
            _ => None,
        };
        let flat = (small && normals.is_none())
            .then(|| flat_triangles(&positions, &uvs, &triangles, sign));
        Ok(Mesh {
            positions,
            normals,
            uvs,
            triangles,
            face_normals,
            flip_normals,
            face_n,
            face_t,
            flat,
            area_cdf: std::sync::OnceLock::new(),
            area,
        })
    }

    pub fn vertices(&self, prim: u32) -> [Vec3; 3] {
        self.triangles[prim as usize].map(|i| self.positions[i as usize])
    }

    /// The cumulative triangle areas, summed in f64 in triangle order (the sum whose total is
    /// `area`). Made serially: a rayon task blocked on the `OnceLock` while the thread that
    /// holds it waits on stolen work could deadlock.
    fn area_cdf(&self) -> &[f32] {
        self.area_cdf.get_or_init(|| {
            let mut acc = 0.0f64;
            self.triangles
                .iter()
                .map(|t| {
                    acc += 0.5 * cross_length(&self.positions, t) as f64;
                    acc as f32
                })
                .collect()
        })
    }

    /// The unit face normal of triangle `prim` with vertices `p` (flipped with `flip_normals`):
    /// stored for small meshes, else computed.
    #[inline(always)]
    fn face_normal(&self, prim: u32, p: [Vec3; 3]) -> Vec3 {
        match (&self.face_n, &self.flat) {
            (Some(n), _) => n[prim as usize],
            (None, Some(f)) => f[prim as usize].frame.n,
            (None, None) => self.computed_face_normal(p),
        }
    }

    /// The large meshes' per-hit face normal, out of line: inlined into `geom_at`, it cost the
    /// small meshes' stored lookup 5 instructions per hit (Cornell box −0.2% this way).
    #[cold]
    #[inline(never)]
    fn computed_face_normal(&self, p: [Vec3; 3]) -> Vec3 {
        unit_face_normal(p, if self.flip_normals { -1.0 } else { 1.0 })
    }

    /// Geometry at barycentrics (b1, b2) of a triangle.
    pub fn geom_at(&self, prim: u32, b: Vec2) -> SurfaceGeom {
        self.geom_at_reading(prim, b, true)
    }

    /// [`Mesh::geom_at`], its `uv` interpolated only if `read_uv` (else zero; dp/du, which
    /// the frame needs, is the same either way).
    #[inline(always)]
    pub fn geom_at_reading(&self, prim: u32, b: Vec2, read_uv: bool) -> SurfaceGeom {
        let idx = self.triangles[prim as usize];
        let [p0, p1, p2] = gather(&self.positions, idx);
        let b0 = 1.0 - b.x - b.y;
        let p = b0 * p0 + b.x * p1 + b.y * p2;
        let sign = if self.flip_normals { -1.0 } else { 1.0 };
        let mut ng = self.face_normal(prim, [p0, p1, p2]);
        let ns = match &self.normals {
            Some(ns) => {
                let [n0, n1, n2] = gather(ns, idx);
                let n = (b0 * n0 + b.x * n1 + b.y * n2).normalize_or_zero() * sign;
                if n == Vec3::ZERO { ng } else { n }
            }
            None => ng,
        };
        if ng.dot(ns) < 0.0 {
            ng = -ng;
        }
        let (uv, dpdu) = match &self.uvs {
            Some(uvs) => match (&self.normals, &self.face_t) {
                (Some(_), Some(ts)) if !read_uv => (Vec2::ZERO, ts[prim as usize]),
                (n, ts) => {
                    let t = gather(uvs, idx);
                    let uv = b0 * t[0] + b.x * t[1] + b.y * t[2];
                    let dpdu = match (n, ts) {
                        (Some(_), Some(ts)) => ts[prim as usize],
                        _ => uv_tangent([p0, p1, p2], t),
                    };
                    (if read_uv { uv } else { Vec2::ZERO }, dpdu)
                }
            },
            None => (if read_uv { b } else { Vec2::ZERO }, p1 - p0),
        };
        SurfaceGeom {
            p,
            ng,
            ns,
            dpdu,
            uv,
        }
    }
}

impl Mesh {
    /// [`Mesh::geom_at`] for a flat triangle whose shading frame the mesh keeps, the frame
    /// included (the same bits as [`crate::interaction::SurfaceInteraction::new`] makes from
    /// `geom_at`'s result: a flat triangle's shading normal is its face normal, which no `wi`
    /// tilts); `None` for the triangles of smooth and of large meshes.
    #[inline]
    pub fn flat_geom_at(&self, prim: u32, b: Vec2) -> Option<FlatGeom> {
        self.flat_geom_at_reading(prim, b, true)
    }

    /// [`Mesh::flat_geom_at`], its `uv` interpolated only if `read_uv` (else zero).
    #[inline(always)]
    pub fn flat_geom_at_reading(&self, prim: u32, b: Vec2, read_uv: bool) -> Option<FlatGeom> {
        let t = &self.flat.as_ref()?[prim as usize];
        let uv = match &self.uvs {
            _ if !read_uv => Vec2::ZERO,
            Some(uvs) => {
                let [t0, t1, t2] = gather(uvs, self.triangles[prim as usize]);
                (1.0 - b.x - b.y) * t0 + b.x * t1 + b.y * t2
            }
            None => b,
        };
        Some(t.geom(b, uv))
    }

    /// The triangles [`Mesh::flat_geom_at`] reads, for a mesh that keeps them (small and flat).
    pub fn flat_triangles(&self) -> Option<&Arc<[FlatTriangle]>> {
        self.flat.as_ref()
    }
}

/// A triangle's three vertex attributes. (`idx.map(..)` with a bounds-checked closure was not
/// always inlined: a call and a spill of every live register per hit.)
#[inline(always)]
fn gather<T: Copy>(v: &[T], idx: [u32; 3]) -> [T; 3] {
    [v[idx[0] as usize], v[idx[1] as usize], v[idx[2] as usize]]
}

/// dp/du of the triangle `p` with texture coordinates `t` (pbrt-v3 §3.6.2), or its first edge
/// where the uvs are degenerate.
#[inline(always)]
fn uv_tangent([p0, p1, p2]: [Vec3; 3], [t0, t1, t2]: [Vec2; 3]) -> Vec3 {
    let (d1, d2) = (t1 - t0, t2 - t0);
    let det = d1.x * d2.y - d1.y * d2.x;
    if det.abs() > 1e-12 {
        ((p1 - p0) * d2.y - (p2 - p0) * d1.y) / det
    } else {
        p1 - p0
    }
}

/// [`Mesh::flat`]: each triangle's frame around its unit face normal (times `sign`) with dp/du
/// as its tangent (its first edge without uvs), as `SurfaceInteraction::new` makes it, and its
/// vertices.
fn flat_triangles(
    positions: &[Vec3],
    uvs: &Option<Vec<Vec2>>,
    triangles: &[[u32; 3]],
    sign: f32,
) -> Arc<[FlatTriangle]> {
    triangles
        .iter()
        .map(|t| {
            let p = t.map(|i| positions[i as usize]);
            let dpdu = match uvs {
                Some(uvs) => uv_tangent(p, t.map(|i| uvs[i as usize])),
                None => p[1] - p[0],
            };
            let frame = Frame::from_normal_tangent(unit_face_normal(p, sign), dpdu);
            let (s, t, n) = (frame.s.to_array(), frame.t.to_array(), frame.n.to_array());
            let cols = [0, 1, 2].map(|k| Vec4::new(s[k], t[k], n[k], n[k]));
            FlatTriangle { frame, p, cols }
        })
        .collect()
}

/// The unit normal of the triangle `p`, times `sign` (−1 with `flip_normals`).
#[inline(always)]
fn unit_face_normal([p0, p1, p2]: [Vec3; 3], sign: f32) -> Vec3 {
    (p1 - p0).cross(p2 - p0).normalize_or_zero() * sign
}

/// The union of `shape`'s primitive boxes, computed in parallel (the union is exact, so the
/// order does not matter).
pub fn shape_bounds(shape: &dyn Shape) -> Aabb {
    use rayon::prelude::*;
    if let Some(m) = shape.mesh() {
        // A mesh's triangles read in place, not through a virtual `prim_bounds` call each
        // (a third of the cost at 10⁶ triangles).
        return m
            .triangles
            .par_iter()
            .with_min_len(1 << 12)
            .map(|t| Aabb::from_points(&t.map(|i| m.positions[i as usize])))
            .reduce(|| Aabb::EMPTY, Aabb::union);
    }
    (0..shape.prim_count())
        .into_par_iter()
        .with_min_len(1 << 12)
        .map(|k| shape.prim_bounds(k))
        .reduce(|| Aabb::EMPTY, Aabb::union)
}

/// The length of a triangle's edge cross product (twice its area).
fn cross_length(positions: &[Vec3], t: &[u32; 3]) -> f32 {
    let [a, b, c] = t.map(|i| positions[i as usize]);
    (b - a).cross(c - a).length()
}

/// The running area sum (f64, in triangle order) after a triangle of cross-product length `l`.
fn add_area(acc: f64, l: f32) -> f64 {
    acc + 0.5 * l as f64
}

/// A sphere's hit test and surface geometry (luz-shapes' `sphere` is one). Kept here so that the
/// scene intersects spheres without a virtual call ([`Shape::sphere`]); the shape calls the same
/// code, so both give the same bits.
#[derive(Clone, Copy, Debug)]
pub struct SphereGeometry {
    /// The centre, radius and r² in double precision, as the hit test and the hit geometry
    /// use them: converted once here, not at every test (the same values).
    pub(crate) center64: DVec3,
    pub(crate) radius64: f64,
    r2: f64,
    /// dp/du's length factor 2πr, and the normal's sign (−1 when flipped: a product by it is
    /// the negation for every number).
    pub(crate) tangent_scale: f32,
    pub(crate) orientation: f32,
    pub center: Vec3,
    pub radius: f32,
    /// Object-to-world rotation (for uv and tangents).
    pub frame: Frame,
    /// Normals point inwards.
    pub flip: bool,
}

impl SphereGeometry {
    pub fn new(center: Vec3, radius: f32, frame: Frame, flip: bool) -> SphereGeometry {
        let radius64 = radius as f64;
        SphereGeometry {
            center64: center.as_dvec3(),
            radius64,
            r2: radius64 * radius64,
            tangent_scale: 2.0 * PI * radius,
            orientation: if flip { -1.0 } else { 1.0 },
            center,
            radius,
            frame,
            flip,
        }
    }

    /// The closest hit's t with 0 < t < `tmax` on the ray `o + t·d`. In double precision, as
    /// Mitsuba's scalar variants (Haines et al., Ray Tracing Gems ch. 7): a sphere of radius 1e5
    /// seen from next to its surface (a planet under millimetre-sized objects) has a float32
    /// surface error of ~1e-2, larger than what stands on it.
    #[inline(always)]
    pub fn intersect(&self, o: Vec3, d: Vec3, tmax: f32) -> Option<f32> {
        let (o, d, c) = (o.as_dvec3(), d.as_dvec3(), self.center64);
        let f = o - c;
        let b = f.dot(d);
        let r2 = self.r2;
        let cc = f.length_squared() - r2;
        // From outside (cc > 0) heading away (b > 0) both roots are negative (q < 0, so cc/q
        // < 0 and q < 0): no hit, as the test below would find. A ray leaving the sphere's
        // surface outwards, which meets its own sphere's box first, ends here.
        if cc > 0.0 && b > 0.0 {
            return None;
        }
        let perp = f - b * d;
        let disc = r2 - perp.length_squared();
        if disc < 0.0 {
            return None;
        }
        let q = -b - disc.sqrt().copysign(b);
        let (mut t0, mut t1) = (cc / q, q);
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        let t = if t0 > 0.0 { t0 } else { t1 };
        let t = t as f32;
        (t > 0.0 && t < tmax && t.is_finite()).then_some(t)
    }

    /// The geometry of the hit at `t` on `ray`, its uv left zero, and the unit direction from
    /// the centre in the sphere's own frame (what [`SphereGeometry::uv`] takes). The hit point
    /// is reprojected onto the surface in double precision.
    #[inline(always)]
    pub fn geom(&self, ray: &Ray, t: f32) -> (SurfaceGeom, Vec3) {
        let c = self.center64;
        let hit_p = ray.o.as_dvec3() + t as f64 * ray.d.as_dvec3();
        let dir64 = (hit_p - c).normalize();
        let p = (c + self.radius64 * dir64).as_vec3();
        let dir = dir64.as_vec3();
        let local = self.frame.to_local(dir);
        // `frame.to_world((-y, x, 0))` without its zero z term.
        let dpdu = (self.frame.s * -local.y + self.frame.t * local.x) * self.tangent_scale;
        let n = self.oriented(dir);
        let g = SurfaceGeom {
            p,
            ng: n,
            ns: n,
            dpdu,
            uv: Vec2::ZERO,
        };
        (g, local)
    }

    /// The outward unit normal `n`, flipped when the sphere's normals point inwards.
    #[inline(always)]
    pub fn oriented(&self, n: Vec3) -> Vec3 {
        n * self.orientation
    }

    /// The uv (φ/2π, θ/π) of the local direction `local` from the centre.
    #[inline(always)]
    pub fn uv(local: Vec3) -> Vec2 {
        let phi = crate::simd_math::atan2(local.y, local.x);
        let phi = if phi < 0.0 { phi + 2.0 * PI } else { phi };
        let theta = crate::simd_math::acos(local.z.clamp(-1.0, 1.0));
        Vec2::new(phi / (2.0 * PI), theta / PI)
    }
}

/// A sphere as its light samples see it (luz-shapes' `sphere` samples through it): by the cone
/// it subtends (pbrt-v4 §6.2.4) from outside, by area from inside. Kept here, as
/// [`Parallelogram`], so that an area light on a sphere is sampled without a virtual call
/// ([`Shape::sphere_light`]); the shape calls the same code, so both give the same bits.
#[derive(Clone, Copy, Debug)]
pub struct SphereLight {
    pub g: SphereGeometry,
    /// r² and the squared distance from the centre within which a point counts as inside (the
    /// light is then sampled by area, not by its cone).
    r2: f32,
    inside2: f32,
}

impl SphereLight {
    pub fn new(g: SphereGeometry) -> SphereLight {
        let r2 = g.radius * g.radius;
        SphereLight {
            g,
            r2,
            inside2: r2 * (1.0 + 1e-4),
        }
    }

    /// A point uniform on the sphere ([`Shape::sample_position`]).
    #[inline(always)]
    pub fn sample_position(&self, u: Vec2) -> PositionSample {
        let dir = crate::sampling::square_to_uniform_sphere(u);
        PositionSample {
            p: self.g.center + self.g.radius * dir,
            n: self.g.oriented(dir),
            uv: u,
            pdf_area: crate::INV_FOUR_PI / self.r2,
        }
    }

    /// [`Shape::sample_direction`]: a point seen from `r`, by the cone from outside.
    #[inline(always)]
    pub fn sample_direction(&self, r: &Vec3, u: Vec2) -> Option<DirectionSample> {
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
        let (sin_p, cos_p) = crate::simd_math::sin_cos_turns(u.x); // of φ = 2π u.x
        // The point where the sampled ray first meets the sphere, as an angle α at the centre
        // measured from the direction towards r.
        let cos_a = sin2_t / sin2_max.sqrt() + cos_t * (1.0 - sin2_t / sin2_max).max(0.0).sqrt();
        let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
        let f = Frame::from_normal(-to_c / dc);
        let dir = f.to_world(Vec3::new(sin_a * cos_p, sin_a * sin_p, cos_a));
        let pdf = 1.0 / (2.0 * PI * one_minus_cos_max);
        Some(DirectionSample::new(
            r,
            self.g.center + self.g.radius * dir,
            self.g.oriented(dir),
            Vec2::ZERO,
            pdf,
        ))
    }

    /// [`Shape::pdf_direction`] of [`SphereLight::sample_direction`] choosing `p` (normal `n`).
    #[inline(always)]
    pub fn pdf_direction(&self, r: Vec3, p: Vec3, n: Vec3) -> f32 {
        let dc2 = (self.g.center - r).length_squared();
        let r2 = self.r2;
        if dc2 <= self.inside2 {
            return area_to_solid_angle(crate::INV_FOUR_PI / r2, r, p, n).unwrap_or(0.0);
        }
        let sin2_max = r2 / dc2;
        let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
        1.0 / (2.0 * PI * sin2_max / (1.0 + cos_max))
    }
}

/// An open cylinder's hit test (luz-shapes' `cylinder` is one, its fields described there):
/// kept here, as [`SphereGeometry`], so that the scene tests tubes in its traversal without a
/// virtual call ([`Shape::quadric`]); the shape calls the same code, so both give the same bits.
#[derive(Clone, Copy, Debug)]
pub struct CylinderGeometry {
    /// World position of the centre of the z = 0 end.
    pub c0: Vec3,
    /// Orthonormal frame: `s`, `t` span the cross-section, `n` is the axis.
    pub frame: Frame,
    pub radius: f32,
    pub length: f32,
    /// Normals point inwards.
    pub flip: bool,
}

impl CylinderGeometry {
    /// The closest hit with 0 < t < `tmax` on the ray `o + t·d`, its uv (0, height along the
    /// axis). The quadratic is solved as in Haines et al. (Ray Tracing Gems, ch. 7), in the
    /// cross-section plane.
    #[inline(always)]
    pub fn intersect(&self, o: Vec3, d: Vec3, tmax: f32) -> Option<PrimHit> {
        let f = o - self.c0;
        let o = self.frame.to_local(f);
        let d = self.frame.to_local(d);
        let (o2, d2) = (Vec2::new(o.x, o.y), Vec2::new(d.x, d.y));
        let d2_len = d2.length();
        if !(d2_len > 0.0) {
            return None; // parallel to the axis
        }
        let dn = d2 / d2_len;
        // Distances along the projected unit direction: s² + 2bs + c = 0 with
        // b = o2·dn, c = |o2|² − r², discriminant r² − |o2 − b dn|² (Haines et al.).
        let b = o2.dot(dn);
        let r = self.radius;
        let o_len = o2.length();
        let c = (o_len - r) * (o_len + r);
        // Outside the tube (c > 0) heading away from its axis (b > 0), both distances are
        // negative (q < 0, so c/q ≤ 0 and q < 0): no hit, as the test below would find. A ray
        // leaving the tube's outer surface, which meets its own box first, ends here.
        if c > 0.0 && b > 0.0 {
            return None;
        }
        let perp = o2 - b * dn;
        let disc = r * r - perp.length_squared();
        if disc < 0.0 {
            return None;
        }
        let q = -b - disc.sqrt().copysign(b);
        let (mut s0, mut s1) = (if q != 0.0 { c / q } else { 0.0 }, q);
        if s0 > s1 {
            std::mem::swap(&mut s0, &mut s1);
        }
        for s in [s0, s1] {
            let t = s / d2_len;
            if !(t > 0.0 && t < tmax && t.is_finite()) {
                continue;
            }
            let z = o.z + t * d.z;
            if (0.0..=self.length).contains(&z) {
                return Some(PrimHit {
                    t,
                    uv: Vec2::new(0.0, z),
                });
            }
        }
        None
    }

    /// Point on the tube at unit cross-section direction `dir` and height `z` (0..length).
    #[inline(always)]
    pub fn at(&self, dir: Vec2, z: f32) -> Vec3 {
        self.c0 + self.radius * (dir.x * self.frame.s + dir.y * self.frame.t) + z * self.frame.n
    }

    /// The unit normal at cross-section direction `dir`.
    #[inline(always)]
    pub fn outward(&self, dir: Vec2) -> Vec3 {
        let n = (dir.x * self.frame.s + dir.y * self.frame.t).normalize();
        if self.flip { -n } else { n }
    }

    /// The geometry of `hit` on `ray` (its uv (φ/2π, z/length) only `with_uv`; else zero). The
    /// point is reprojected onto the tube.
    #[inline(always)]
    pub fn surface(&self, ray: &Ray, hit: &PrimHit, with_uv: bool) -> SurfaceGeom {
        let l = self.frame.to_local(ray.at(hit.t) - self.c0);
        let dir = Vec2::new(l.x, l.y).normalize_or(Vec2::X);
        let z = hit.uv.y.clamp(0.0, self.length);
        let n = self.outward(dir);
        let dpdu = (2.0 * PI * self.radius) * (-dir.y * self.frame.s + dir.x * self.frame.t);
        let uv = if with_uv {
            // The frame comes from `dir`: the polynomial atan2, 2.5e-7 relative.
            let phi = crate::simd_math::atan2(dir.y, dir.x);
            let phi = if phi < 0.0 { phi + 2.0 * PI } else { phi };
            Vec2::new(phi / (2.0 * PI), z / self.length)
        } else {
            Vec2::ZERO
        };
        SurfaceGeom {
            p: self.at(dir, z),
            ng: n,
            ns: n,
            dpdu,
            uv,
        }
    }
}

/// A disk's hit test (luz-shapes' `disk`: the unit disk in the z = 0 plane placed by a
/// transform whose inverse is `to_object`), here for the reason [`CylinderGeometry`] is.
#[derive(Clone, Copy, Debug)]
pub struct DiskGeometry {
    pub to_world: Mat4,
    pub to_object: Mat4,
    /// The unit normal (flipped with `flip_normals`).
    pub n: Vec3,
}

impl DiskGeometry {
    /// The hit with 0 < t < `tmax` on the ray `o + t·d`, its uv the local point in the plane.
    #[inline(always)]
    pub fn intersect(&self, o: Vec3, d: Vec3, tmax: f32) -> Option<PrimHit> {
        let o = self.to_object.point(o);
        let d = self.to_object.vector(d);
        if d.z == 0.0 {
            return None;
        }
        let t = -o.z / d.z;
        if !(t > 0.0 && t < tmax) {
            return None;
        }
        let l = Vec2::new(o.x + t * d.x, o.y + t * d.y);
        (l.length_squared() <= 1.0).then_some(PrimHit { t, uv: l })
    }

    /// The world point at the local point `l` of the disk's plane.
    #[inline(always)]
    pub fn at_local(&self, l: Vec2) -> Vec3 {
        self.to_world.point(Vec3::new(l.x, l.y, 0.0))
    }

    /// The geometry of `hit` (its uv (r, φ/2π) only `with_uv`; else zero).
    #[inline(always)]
    pub fn surface(&self, hit: &PrimHit, with_uv: bool) -> SurfaceGeom {
        let l = hit.uv;
        let r = l.length();
        let dpdu = self.to_world.vector(if r > 0.0 {
            Vec3::new(l.x / r, l.y / r, 0.0)
        } else {
            Vec3::X
        });
        let uv = if with_uv {
            // dp/du comes from `l`: the polynomial atan2, 2.5e-7 relative.
            let phi = crate::simd_math::atan2(l.y, l.x);
            let phi = if phi < 0.0 { phi + 2.0 * PI } else { phi };
            Vec2::new(r, phi / (2.0 * PI))
        } else {
            Vec2::ZERO
        };
        SurfaceGeom {
            p: self.at_local(l),
            ng: self.n,
            ns: self.n,
            dpdu,
            uv,
        }
    }
}

/// The analytic shapes whose hit test the scene runs in its traversal ([`Shape::quadric`]).
#[derive(Clone, Copy, Debug)]
pub enum Quadric {
    Cylinder(CylinderGeometry),
    Disk(DiskGeometry),
}

impl Quadric {
    #[inline(always)]
    pub fn intersect(&self, o: Vec3, d: Vec3, tmax: f32) -> Option<PrimHit> {
        match self {
            Quadric::Cylinder(c) => c.intersect(o, d, tmax),
            Quadric::Disk(k) => k.intersect(o, d, tmax),
        }
    }

    /// The geometry of `hit` on `ray` (its uv only `with_uv`). Its shading normal is its
    /// geometric one.
    #[inline(always)]
    pub fn surface(&self, ray: &Ray, hit: &PrimHit, with_uv: bool) -> SurfaceGeom {
        match self {
            Quadric::Cylinder(c) => c.surface(ray, hit, with_uv),
            Quadric::Disk(k) => k.surface(hit, with_uv),
        }
    }
}

/// Möller–Trumbore ray/triangle test (Möller & Trumbore 1997); returns (t, b1, b2).
#[inline]
pub fn intersect_triangle(
    o: Vec3,
    d: Vec3,
    p0: Vec3,
    e1: Vec3,
    e2: Vec3,
    tmax: f32,
) -> Option<(f32, f32, f32)> {
    let pv = d.cross(e2);
    let det = e1.dot(pv);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let tv = o - p0;
    let b1 = tv.dot(pv) * inv;
    if !(0.0..=1.0).contains(&b1) {
        return None;
    }
    let qv = tv.cross(e1);
    let b2 = d.dot(qv) * inv;
    if b2 < 0.0 || b1 + b2 > 1.0 {
        return None;
    }
    let t = e2.dot(qv) * inv;
    (t > 0.0 && t < tmax).then_some((t, b1, b2))
}

/// The angle-weighted vertex normals and the surface area (summed in triangle order, as
/// [`Mesh::new`] sums it otherwise: the cross product's length is taken here, from the same
/// product as the face normal, instead of in a pass of its own).
fn angle_weighted_normals(positions: &[Vec3], triangles: &[[u32; 3]]) -> (Vec<Vec3>, f64) {
    use rayon::prelude::*;
    // The corners' weighted normals (three acos each, the cost) are computed in parallel, a
    // block of triangles at a time; they are summed per vertex in triangle order, as a serial
    // loop would, so the normals do not depend on the thread count.
    let corners = |t: &[u32; 3]| {
        let p = t.map(|i| positions[i as usize]);
        let cross = (p[1] - p[0]).cross(p[2] - p[0]);
        let (length, n) = (cross.length(), cross.normalize_or_zero());
        if n == Vec3::ZERO {
            return (None, length);
        }
        // Corner k's unit edges (p[k + 1] − p[k], p[k + 2] − p[k]; indices mod 3) from the three
        // edges normalized once: a − b is exactly −(b − a) (but for the sign of a zero, which
        // the angle does not see: acos(±0) is the same), and normalizing commutes with the sign.
        let [u01, u02, u12] =
            [(0, 1), (0, 2), (1, 2)].map(|(a, b)| (p[b] - p[a]).normalize_or_zero());
        let edges = [(u01, u02), (u12, -u01), (-u02, -u12)];
        let c = edges.map(|(e1, e2)| n * e1.dot(e2).clamp(-1.0, 1.0).acos());
        (Some(c), length)
    };
    let mut area = 0.0f64;
    let add =
        |acc: &mut [Vec3], area: &mut f64, ts: &[[u32; 3]], block: &[(Option<[Vec3; 3]>, f32)]| {
            for (t, (c, l)) in ts.iter().zip(block) {
                *area = add_area(*area, *l);
                if let Some(c) = c {
                    for k in 0..3 {
                        acc[t[k] as usize] += c[k];
                    }
                }
            }
        };
    let mut acc = vec![Vec3::ZERO; positions.len()];
    let cap = NORMAL_BLOCK.min(triangles.len());
    let (mut cur, mut next) = (Vec::with_capacity(cap), Vec::with_capacity(cap));
    let mut blocks = triangles.chunks(NORMAL_BLOCK);
    let mut done = blocks.next();
    if let Some(ts) = done {
        ts.par_iter().map(corners).collect_into_vec(&mut cur);
    }
    // Each block's serial sum overlaps the next block's corners (the serial part of the load).
    while let Some(ts) = done {
        let ahead = blocks.next();
        rayon::join(
            || {
                if let Some(a) = ahead {
                    a.par_iter().map(corners).collect_into_vec(&mut next);
                }
            },
            || add(&mut acc, &mut area, ts, &cur),
        );
        std::mem::swap(&mut cur, &mut next);
        done = ahead;
    }
    acc.par_iter_mut().for_each(|n| *n = n.normalize_or_zero());
    (acc, area)
}

/// Triangles per block of the per-triangle values that [`Mesh::new`] computes in parallel and
/// sums in triangle order.
const NORMAL_BLOCK: usize = 1 << 13;

impl Shape for Mesh {
    fn mesh(&self) -> Option<&Mesh> {
        Some(self)
    }
    fn shared_mesh(self: Arc<Self>) -> Option<Arc<Mesh>> {
        Some(self)
    }
    fn prim_count(&self) -> u32 {
        self.triangles.len() as u32
    }
    fn prim_bounds(&self, prim: u32) -> Aabb {
        Aabb::from_points(&self.vertices(prim))
    }
    fn intersect(&self, prim: u32, ray: &Ray) -> Option<PrimHit> {
        let [p0, p1, p2] = self.vertices(prim);
        intersect_triangle(ray.o, ray.d, p0, p1 - p0, p2 - p0, ray.tmax).map(|(t, b1, b2)| {
            PrimHit {
                t,
                uv: Vec2::new(b1, b2),
            }
        })
    }
    fn surface(&self, prim: u32, _ray: &Ray, hit: &PrimHit) -> SurfaceGeom {
        self.geom_at(prim, hit.uv)
    }
    fn surface_without_uv(&self, prim: u32, _ray: &Ray, hit: &PrimHit) -> SurfaceGeom {
        self.geom_at_reading(prim, hit.uv, false)
    }
    fn area(&self) -> f32 {
        self.area
    }
    fn sample_position(&self, u: Vec2) -> PositionSample {
        let target = u.x * self.area;
        let cdf = self.area_cdf();
        let i = cdf.partition_point(|&c| c <= target).min(cdf.len() - 1);
        let lo = if i == 0 { 0.0 } else { cdf[i - 1] };
        let width = cdf[i] - lo;
        let ux = if width > 0.0 {
            ((target - lo) / width).clamp(0.0, 1.0 - f32::EPSILON)
        } else {
            0.5
        };
        let b = square_to_uniform_triangle(Vec2::new(ux, u.y));
        // Only what emitters need: position, the normal on the shading side, and uv.
        let idx = self.triangles[i];
        let [p0, p1, p2] = gather(&self.positions, idx);
        let b0 = 1.0 - b.x - b.y;
        let mut n = self.face_normal(i as u32, [p0, p1, p2]);
        if let Some(ns) = &self.normals {
            let sign = if self.flip_normals { -1.0 } else { 1.0 };
            let [n0, n1, n2] = gather(ns, idx);
            if n.dot((b0 * n0 + b.x * n1 + b.y * n2) * sign) < 0.0 {
                n = -n;
            }
        }
        let uv = match &self.uvs {
            Some(t) => {
                b0 * t[idx[0] as usize] + b.x * t[idx[1] as usize] + b.y * t[idx[2] as usize]
            }
            None => b,
        };
        PositionSample {
            p: b0 * p0 + b.x * p1 + b.y * p2,
            n,
            uv,
            pdf_area: 1.0 / self.area,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The two frames' axes are the same bits.
    #[track_caller]
    fn assert_same_frame(a: &Frame, b: &Frame) {
        let bits = |v: Vec3| v.to_array().map(f32::to_bits);
        for (x, y) in [(a.s, b.s), (a.t, b.t), (a.n, b.n)] {
            assert_eq!(bits(x), bits(y));
        }
    }

    fn quad() -> Mesh {
        let p = vec![
            Vec3::new(-1., -1., 0.),
            Vec3::new(1., -1., 0.),
            Vec3::new(1., 1., 0.),
            Vec3::new(-1., 1., 0.),
        ];
        Mesh::new(
            p,
            None,
            None,
            vec![[0, 1, 2], [0, 2, 3]],
            &Mat4::IDENTITY,
            false,
            false,
        )
        .unwrap()
    }

    #[test]
    fn mesh_area_and_normals() {
        let m = quad();
        assert!((m.area() - 4.0).abs() < 1e-6);
        let g = m.geom_at(0, Vec2::new(0.2, 0.3));
        assert!((g.ng - Vec3::Z).length() < 1e-6 && (g.ns - Vec3::Z).length() < 1e-6);
    }

    /// The flat path's interaction is the general one's, bit for bit: with and without uvs,
    /// flipped, under a rotation and scale, from both sides and at grazing angles.
    #[test]
    fn flat_triangles_keep_the_frame_the_general_path_builds() {
        use crate::interaction::{BsdfRef, SurfaceInteraction};
        let bsdf = crate::group::tests::Black;
        let p = vec![
            Vec3::new(-1., -1., 0.),
            Vec3::new(1., -1., 0.),
            Vec3::new(1., 1., 0.),
            Vec3::new(-1., 1., 0.),
        ];
        let uv = vec![
            Vec2::new(0., 0.),
            Vec2::new(1., 0.),
            Vec2::new(1., 1.),
            Vec2::new(0., 1.),
        ];
        let m = Mat4::from_scale_rotation_translation(
            Vec3::new(0.3, 1.7, 1.0),
            glam::Quat::from_euler(glam::EulerRot::XYZ, 0.4, -1.1, 2.3),
            Vec3::new(5.0, -2.0, 1e3),
        );
        let mut checked = 0;
        for (uvs, flip) in [(Some(uv.clone()), false), (Some(uv), true), (None, false)] {
            let t = vec![[0, 1, 2], [2, 3, 0]];
            let mesh = Mesh::new(p.clone(), None, uvs, t, &m, true, flip).unwrap();
            let mut s = crate::rng::Sampler::new(7, 1);
            for k in 0..400 {
                let prim = k % 2;
                let b = square_to_uniform_triangle(s.next_2d());
                let wi = crate::sampling::square_to_uniform_sphere(s.next_2d());
                let wi = if k % 5 == 0 {
                    // Nearly in the plane.
                    (wi - mesh.geom_at(prim, b).ng * wi.dot(mesh.geom_at(prim, b).ng) * 0.9999)
                        .normalize()
                } else {
                    wi
                };
                let f = mesh
                    .flat_geom_at(prim, b)
                    .expect("a small flat mesh keeps its frames");
                let a = SurfaceInteraction::flat(&f, wi, 0, BsdfRef::of(&bsdf), None);
                let g = SurfaceInteraction::new(
                    &mesh.geom_at(prim, b),
                    wi,
                    0,
                    BsdfRef::of(&bsdf),
                    None,
                );
                let bits = |v: Vec3| v.to_array().map(f32::to_bits);
                assert_eq!(bits(a.p), bits(g.p));
                assert_eq!(bits(a.ng), bits(g.ng));
                assert_same_frame(&a.frame, &g.frame);
                assert_eq!(bits(a.wi_local), bits(g.wi_local));
                assert_eq!(
                    a.uv.to_array().map(f32::to_bits),
                    g.uv.to_array().map(f32::to_bits)
                );
                // The scene's read of the triangle's record: the same point, frame, local wi
                // and wi · ng.
                let r = &mesh.flat_triangles().expect("kept")[prim as usize];
                let c = SurfaceInteraction::flat_local(
                    &r.geom(b, f.uv),
                    wi,
                    r.local(wi),
                    0,
                    BsdfRef::of(&bsdf),
                    None,
                );
                assert_eq!(bits(c.p), bits(g.p));
                assert_same_frame(&c.frame, &g.frame);
                assert_eq!(bits(c.wi_local), bits(g.wi_local));
                assert_eq!(r.local(wi).w.to_bits(), wi.dot(g.ng).to_bits());
                checked += 1;
            }
        }
        assert_eq!(checked, 1200);
    }

    /// Without a uv reader a hit's geometry is the same bits but for its uv, which is zero:
    /// flat and smooth meshes, with and without uvs.
    #[test]
    fn geometry_without_uv_is_the_same_but_for_uv() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(0.3, 0.2, 1.0)];
        let uv = vec![
            Vec2::ZERO,
            Vec2::new(0.7, 0.1),
            Vec2::new(0.2, 0.9),
            Vec2::ONE,
        ];
        let t = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        let m = Mat4::from_rotation_translation(glam::Quat::from_rotation_x(0.7), Vec3::splat(3.0));
        let bits = |v: Vec3| v.to_array().map(f32::to_bits);
        let mut s = crate::rng::Sampler::new(5, 3);
        let mut flat_hits = 0;
        for (uvs, face_normals) in [
            (None, true),
            (Some(uv.clone()), true),
            (None, false),
            (Some(uv), false),
        ] {
            let mesh = Mesh::new(
                p.clone(),
                None,
                uvs.clone(),
                t.clone(),
                &m,
                face_normals,
                false,
            )
            .unwrap();
            for prim in 0..4 {
                let b = square_to_uniform_triangle(s.next_2d());
                let (g, w) = (mesh.geom_at(prim, b), mesh.geom_at_reading(prim, b, false));
                for (x, y) in [(g.p, w.p), (g.ng, w.ng), (g.ns, w.ns), (g.dpdu, w.dpdu)] {
                    assert_eq!(bits(x), bits(y));
                }
                assert_eq!(w.uv, Vec2::ZERO);
                assert!(g.uv != Vec2::ZERO, "{b}");
                assert_eq!(mesh.flat_geom_at(prim, b).is_some(), face_normals);
                if let (Some(f), Some(fw)) = (
                    mesh.flat_geom_at(prim, b),
                    mesh.flat_geom_at_reading(prim, b, false),
                ) {
                    assert_eq!(bits(f.p), bits(fw.p));
                    assert_same_frame(&f.frame, &fw.frame);
                    assert_eq!((fw.uv, f.uv.to_array()), (Vec2::ZERO, g.uv.to_array()));
                    flat_hits += 1;
                }
            }
        }
        assert_eq!(flat_hits, 8);
    }

    /// `DirectionSample::from_area` shares one distance between the density and the direction:
    /// the same bits as `area_to_solid_angle` and a separately normalized direction.
    #[test]
    fn area_direction_samples_match_the_separate_computations() {
        let mut s = crate::rng::Sampler::new(3, 9);
        for k in 0..1000 {
            let r = (s.next_2d().extend(s.next_1d()) - 0.5) * if k % 2 == 0 { 4.0 } else { 4e4 };
            let p = s.next_2d().extend(s.next_1d()) - 0.5;
            let n = crate::sampling::square_to_uniform_sphere(s.next_2d());
            let pdf_a = 0.25 + s.next_1d();
            let want = area_to_solid_angle(pdf_a, r, p, n);
            let got = DirectionSample::from_area(r, p, n, Vec2::ZERO, pdf_a);
            assert_eq!(got.map(|d| d.pdf.to_bits()), want.map(f32::to_bits));
            let d = got.unwrap();
            let to = p - r;
            assert_eq!(d.dist.to_bits(), to.length().to_bits());
            assert_eq!(d.d.to_array(), (to / to.length()).to_array());
        }
        assert!(DirectionSample::from_area(Vec3::X, Vec3::X, Vec3::Z, Vec2::ZERO, 1.0).is_none());
    }

    #[test]
    fn angle_weighted_normals_of_a_tetra_corner_are_symmetric() {
        // Three faces meeting at the origin, pointing out along -x, -y, -z.
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
        let t = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2]];
        let m = Mesh::new(p, None, None, t, &Mat4::IDENTITY, false, false).unwrap();
        let n = m.normals.as_ref().unwrap()[0];
        assert!((n - Vec3::splat(-1.0 / 3f32.sqrt())).length() < 1e-5, "{n}");
    }

    #[test]
    fn bad_meshes_are_rejected() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
        assert!(Mesh::new(p.clone(), None, None, vec![], &Mat4::IDENTITY, false, false).is_err());
        assert!(
            Mesh::new(
                p.clone(),
                None,
                None,
                vec![[0, 1, 5]],
                &Mat4::IDENTITY,
                false,
                false
            )
            .is_err()
        );
        let degenerate = vec![Vec3::ZERO, Vec3::X, 2.0 * Vec3::X];
        assert!(
            Mesh::new(
                degenerate,
                None,
                None,
                vec![[0, 1, 2]],
                &Mat4::IDENTITY,
                false,
                false
            )
            .is_err()
        );
    }

    #[test]
    fn triangle_hit_and_miss() {
        let (p0, e1, e2) = (Vec3::ZERO, Vec3::X, Vec3::Y);
        let h = intersect_triangle(
            Vec3::new(0.2, 0.2, 1.0),
            -Vec3::Z,
            p0,
            e1,
            e2,
            f32::INFINITY,
        )
        .unwrap();
        assert!((h.0 - 1.0).abs() < 1e-6 && (h.1 - 0.2).abs() < 1e-6 && (h.2 - 0.2).abs() < 1e-6);
        assert!(
            intersect_triangle(
                Vec3::new(0.8, 0.8, 1.0),
                -Vec3::Z,
                p0,
                e1,
                e2,
                f32::INFINITY
            )
            .is_none()
        );
        assert!(intersect_triangle(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z, p0, e1, e2, 0.5).is_none());
    }

    #[test]
    fn sampling_covers_both_triangles_uniformly() {
        let m = quad();
        let mut s = crate::rng::Sampler::new(1, 2);
        let n = 40_000;
        let upper = (0..n)
            .filter(|_| m.sample_position(s.next_2d()).p.y > 0.0)
            .count();
        let frac = upper as f64 / n as f64;
        assert!((frac - 0.5).abs() < 0.0125, "{frac}"); // 5 sigma
    }
}
