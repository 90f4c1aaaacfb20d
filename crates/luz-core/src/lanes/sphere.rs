//! Interactions on spheres, in lanes: [`Scene::sphere_interactions8`], the lane form of
//! `Scene::sphere_interaction` (its geometry `SphereGeometry::geom`, with its reprojection in
//! double precision, and `SurfaceInteraction::untilted`'s frame).

use super::*;
use crate::scene::{Hit, Scene};
use crate::shape::SphereGeometry;
use wide::f64x8;

/// Eight `DVec3`s, for the reprojection (an `f64x8` is two halves of four lanes in AVX2).
#[derive(Clone, Copy)]
struct D3x8 {
    x: f64x8,
    y: f64x8,
    z: f64x8,
}

impl D3x8 {
    /// `v` widened lane by lane (`Vec3::as_dvec3`).
    #[inline(always)]
    fn widen(v: &V3x8) -> Self {
        let w = |a: f32x8| f64x8::from(a.to_array().map(f64::from));
        D3x8 {
            x: w(v.x),
            y: w(v.y),
            z: w(v.z),
        }
    }

    /// Rounded to f32 lane by lane (`DVec3::as_vec3`).
    #[inline(always)]
    fn narrow(self) -> V3x8 {
        let n = |a: f64x8| f32x8::from(a.to_array().map(|x| x as f32));
        V3x8::new(n(self.x), n(self.y), n(self.z))
    }

    /// `s · self` (each component times `s`, as `f64 * DVec3`).
    #[inline(always)]
    fn scale(self, s: f64x8) -> Self {
        D3x8 {
            x: s * self.x,
            y: s * self.y,
            z: s * self.z,
        }
    }

    #[inline(always)]
    fn add(self, o: Self) -> Self {
        D3x8 {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }

    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        D3x8 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }

    /// `DVec3::normalize`: `self * (1 / sqrt((x·x + y·y) + z·z))`.
    #[inline(always)]
    fn normalize(self) -> Self {
        let len = (self.x * self.x + self.y * self.y + self.z * self.z).sqrt();
        self.scale(f64x8::ONE / len)
    }
}

/// A sphere's fields as [`Scene::sphere_interactions8`] reads them (the scene keeps one per
/// instance): two rows of eight floats, which one transpose of eight lanes' rows turns into
/// the lanes' fields (fewer instructions than loading each lane's every field).
#[derive(Clone, Copy, Default)]
pub(crate) struct SphereLanes {
    /// `frame.s`, `frame.t`, `frame.n.x`, `frame.n.y`.
    a: f32x8,
    /// `frame.n.z`, `tangent_scale`, `orientation`, then zeros.
    b: f32x8,
    /// `center64` and `radius64`.
    c: [f64; 4],
}

impl SphereLanes {
    pub(crate) fn new(g: &SphereGeometry) -> Self {
        let (s, t, n) = (g.frame.s, g.frame.t, g.frame.n);
        let b = [n.z, g.tangent_scale, g.orientation, 0.0, 0.0, 0.0, 0.0, 0.0];
        SphereLanes {
            a: f32x8::from([s.x, s.y, s.z, t.x, t.y, t.z, n.x, n.y]),
            b: f32x8::from(b),
            c: [g.center64.x, g.center64.y, g.center64.z, g.radius64],
        }
    }
}

/// What the hit geometry reads of each lane's sphere.
struct Spheres8 {
    center: D3x8,
    radius: f64x8,
    tangent_scale: f32x8,
    orientation: f32x8,
    frame: Frame8,
}

impl Spheres8 {
    /// Lane k is `s[k]`'s.
    #[inline(always)]
    fn gather(s: &[&SphereLanes; LANES]) -> Self {
        let c = |i: usize| f64x8::from(s.map(|s| s.c[i]));
        let a = f32x8::transpose(s.map(|s| s.a));
        let b = f32x8::transpose(s.map(|s| s.b));
        Self::of(a, b, [c(0), c(1), c(2), c(3)])
    }

    /// `s`'s in every lane.
    #[inline(always)]
    fn splat(s: &SphereLanes) -> Self {
        let (a, b) = (
            s.a.to_array().map(f32x8::splat),
            s.b.to_array().map(f32x8::splat),
        );
        Self::of(a, b, s.c.map(f64x8::splat))
    }

    /// From the lanes' [`SphereLanes`] rows, transposed.
    #[inline(always)]
    fn of(a: [f32x8; 8], b: [f32x8; 8], c: [f64x8; 4]) -> Self {
        Spheres8 {
            center: D3x8 {
                x: c[0],
                y: c[1],
                z: c[2],
            },
            radius: c[3],
            tangent_scale: b[1],
            orientation: b[2],
            frame: Frame8 {
                s: V3x8::new(a[0], a[1], a[2]),
                t: V3x8::new(a[3], a[4], a[5]),
                n: V3x8::new(a[6], a[7], b[0]),
            },
        }
    }
}

impl Spheres8 {
    /// The hits at `t` on the rays `o + t·d` reprojected onto the spheres in f64, and the unit
    /// directions to them from the centres (`SphereGeometry::geom`'s `(c + r·dir, dir)`).
    #[inline(always)]
    fn reproject(&self, o: &V3x8, d: &V3x8, t: f64x8) -> (D3x8, D3x8) {
        let hit_p = D3x8::widen(o).add(D3x8::widen(d).scale(t));
        let dir = hit_p.sub(self.center).normalize();
        (self.center.add(dir.scale(self.radius)), dir)
    }
}

/// [`crate::geometry::Frame::from_normal_tangent`] lane by lane for the lanes in `mask` (unit
/// normals `n`): Gram–Schmidt, and [`crate::geometry::Frame::from_normal`] per lane where `s`
/// is parallel to `n` (rare: a sphere's poles).
#[inline(always)]
fn frame_from_normal_tangent8(n: V3x8, s: V3x8, mask: Mask) -> Frame8 {
    let s = s - n * n.dot(s);
    let len2 = s.length_squared();
    let s = s * (f32x8::ONE / len2.sqrt());
    let mut f = Frame8 {
        s,
        t: n.cross(s),
        n,
    };
    // `!(len2 > 1e-12)`, as the scalar test (a NaN falls back too).
    let parallel = !mask_of(len2.simd_gt(f32x8::splat(1e-12))) & mask;
    for k in lanes_of(parallel) {
        let g = crate::geometry::Frame::from_normal(n.lane(k));
        f.s.set_lane(k, g.s);
        f.t.set_lane(k, g.t);
    }
    f
}

impl Scene {
    /// True when instance `i` is a sphere whose hits [`Scene::sphere_interactions8`] serves:
    /// the scalar `Scene::sphere_interaction` path with the instance's sphere known (an
    /// unplaced sphere) and nothing reading its hits' uv ([`Scene::set_reads_uv`]).
    pub fn lanes_sphere(&self, i: usize) -> bool {
        self.instances
            .get(i)
            .is_some_and(|inst| inst.sphere.is_some() && !inst.reads_uv)
    }

    /// `self.interaction(&ray_k, &hit_k)` for the lanes k in `mask`, whose hits are on
    /// instances for which [`Scene::lanes_sphere`] holds (`hit.own_geom` true): the rays have
    /// origins `o` and directions `d`. Lane by lane the same bits; the other lanes hold
    /// unspecified values (of their hits only `t` and `instance` are read, whatever they are).
    /// About 475 instructions for eight lanes on several spheres, 330 on one, against 180 for
    /// each scalar call. `#[inline]`: the caller's crate may inline it.
    #[inline]
    pub fn sphere_interactions8(
        &self,
        o: &V3x8,
        d: &V3x8,
        hits: &[Hit; LANES],
        mask: Mask,
    ) -> Interaction8 {
        if mask == 0 {
            return Interaction8::default();
        }
        // Every lane's t and instance are read (any values outside the mask), the spheres only
        // of the lanes in it: the others compute with the first lane's.
        let instance = hits.map(|h| h.instance);
        let first = mask.trailing_zeros() as usize;
        debug_assert!(lanes_of(mask).all(|k| self.lanes_sphere(instance[k] as usize)));
        let sphere = |k: usize| {
            let k = if mask >> k & 1 != 0 { k } else { first };
            &self.sphere_lanes[instance[k] as usize]
        };
        // Eight hits on one sphere (a tile's camera rays, mostly) read it once.
        let one = u32x8::from(instance).simd_eq(u32x8::splat(instance[first]));
        let s = if (one.to_bitmask() as Mask | !mask) == ALL {
            Spheres8::splat(sphere(first))
        } else {
            Spheres8::gather(&std::array::from_fn(sphere))
        };
        let t = f64x8::from(hits.map(|h| f64::from(h.t)));

        // `SphereGeometry::geom`.
        let (p, dir) = s.reproject(o, d, t);
        let (p, dir) = (p.narrow(), dir.narrow());
        let local = s.frame.to_local(dir);
        let dpdu = (s.frame.s * -local.y + s.frame.t * local.x) * s.tangent_scale;
        let n = dir * s.orientation;

        // `SurfaceInteraction::untilted`.
        let wi = -*d;
        let frame = frame_from_normal_tangent8(n, dpdu, mask);
        Interaction8 {
            p,
            ng: n,
            frame,
            wi,
            wi_local: frame.to_local(wi),
            wi_ng: wi.dot(n),
            instance,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Aabb, Frame, Ray};
    use crate::group::tests::Black;
    use crate::rng::Sampler;
    use crate::scene::ShapeDesc;
    use crate::shape::{Mesh, PositionSample, PrimHit, Shape, SphereLight, SurfaceGeom};
    use glam::{Mat4, Vec2, Vec3};
    use std::sync::Arc;

    /// A sphere shape as luz-shapes' `sphere` is one (which this crate cannot use).
    struct TestSphere(SphereGeometry);

    impl Shape for TestSphere {
        fn prim_count(&self) -> u32 {
            1
        }
        fn prim_bounds(&self, _: u32) -> Aabb {
            let r = Vec3::splat(self.0.radius * (1.0 + 1e-5));
            Aabb {
                min: self.0.center - r,
                max: self.0.center + r,
            }
        }
        fn intersect(&self, _: u32, ray: &Ray) -> Option<PrimHit> {
            let t = self.0.intersect(ray.o, ray.d, ray.tmax)?;
            Some(PrimHit { t, uv: Vec2::ZERO })
        }
        fn surface(&self, _: u32, ray: &Ray, hit: &PrimHit) -> SurfaceGeom {
            let (g, local) = self.0.geom(ray, hit.t);
            SurfaceGeom {
                uv: SphereGeometry::uv(local),
                ..g
            }
        }
        fn area(&self) -> f32 {
            4.0 * crate::PI * self.0.radius * self.0.radius
        }
        fn sample_position(&self, u: Vec2) -> PositionSample {
            SphereLight::new(self.0).sample_position(u)
        }
        fn sphere(&self) -> Option<SphereGeometry> {
            Some(self.0)
        }
    }

    /// A random rotation's frame, mirrored (n = −s × t) when `mirror`.
    fn random_frame(s: &mut Sampler, mirror: bool) -> Frame {
        let n = crate::sampling::square_to_uniform_sphere(s.next_2d());
        let f = Frame::from_normal_tangent(n, Vec3::new(0.3, -0.7, 0.2));
        Frame {
            n: if mirror { -f.n } else { f.n },
            ..f
        }
    }

    /// Spheres of several radii and centres (one far from the origin, two with flipped normals,
    /// one enclosing the others, rotated and mirrored frames) and a mesh; with `placed`, also a
    /// placed group (a sphere), which makes every hit take the general path (`own_geom` false).
    fn scene(s: &mut Sampler, placed: bool) -> (Scene, Vec<SphereGeometry>) {
        let spheres = vec![
            SphereGeometry::new(Vec3::ZERO, 1.0, Frame::from_normal(Vec3::Z), false),
            SphereGeometry::new(
                Vec3::new(3.0, 1.0, -2.0),
                0.25,
                random_frame(s, false),
                false,
            ),
            SphereGeometry::new(
                Vec3::new(2e4, -2e4, 2e4),
                0.5,
                random_frame(s, false),
                false,
            ),
            SphereGeometry::new(Vec3::new(-2.5, 0.5, 1.0), 1.5, random_frame(s, true), true),
            SphereGeometry::new(
                Vec3::new(0.1, 0.2, -0.3),
                60.0,
                Frame::from_normal(Vec3::Z),
                true,
            ),
            SphereGeometry::new(
                Vec3::new(-3.0, -4.0, 5.0),
                7e-3,
                Frame::from_normal(-Vec3::X),
                false,
            ),
        ];
        let mut shapes: Vec<ShapeDesc> = spheres
            .iter()
            .map(|&g| ShapeDesc {
                shape: Arc::new(TestSphere(g)),
                bsdf: Arc::new(Black),
                emitter: None,
            })
            .collect();
        let quad = Mesh::new(
            vec![
                Vec3::new(-1.0, 2.0, -1.0),
                Vec3::new(1.0, 2.0, -1.0),
                Vec3::new(1.0, 2.0, 1.0),
                Vec3::new(-1.0, 2.0, 1.0),
            ],
            None,
            None,
            vec![[0, 1, 2], [0, 2, 3]],
            &Mat4::IDENTITY,
            false,
            false,
        )
        .unwrap();
        shapes.push(ShapeDesc {
            shape: Arc::new(quad),
            bsdf: Arc::new(Black),
            emitter: None,
        });
        let placed = placed.then(|| {
            let member = crate::group::GroupMember {
                shape: Arc::new(TestSphere(spheres[1])),
                bsdf: Arc::new(Black),
            };
            let group = Arc::new(crate::group::ShapeGroup::new(vec![member]));
            let to_world = Mat4::from_translation(Vec3::splat(100.0));
            crate::group::Placement::new(group, to_world).unwrap()
        });
        let mut scene = Scene::with_groups(shapes, placed.into_iter().collect(), Vec::new());
        for i in 0..scene.instances.len() {
            scene.set_reads_uv(i, false);
        }
        (scene, spheres)
    }

    /// A ray towards sphere `g`: from outside, inside, or straight down onto a pole.
    fn ray_towards(s: &mut Sampler, g: &SphereGeometry) -> Ray {
        let (c, r) = (g.center, g.radius);
        let dir = crate::sampling::square_to_uniform_sphere(s.next_2d());
        let kind = s.next_1d();
        if kind < 0.05 {
            // A pole of the frame's axis (where dp/du vanishes).
            let n = if s.next_1d() < 0.5 {
                g.frame.n
            } else {
                -g.frame.n
            };
            return Ray::new(c + 3.0 * r * n, -n);
        }
        let o = if kind < 0.3 {
            c + dir * (r * 0.9 * s.next_1d())
        } else {
            c + dir * (r * (1.05 + 4.0 * s.next_1d()))
        };
        let target = c + crate::sampling::square_to_uniform_sphere(s.next_2d()) * (r * 1.1);
        Ray::new(o, (target - o).normalize())
    }

    fn assert_v3(what: impl Fn() -> String, got: Vec3, want: Vec3) {
        let bits = |v: Vec3| v.to_array().map(f32::to_bits);
        assert!(bits(got) == bits(want), "{}: {got} vs {want}", what());
    }

    /// Hits found by the spheres' own traversal, and by the general one (whose interactions take
    /// `Shape::surface_without_uv` and the tilt test, the same bits).
    #[test]
    fn sphere_interactions_match_the_scalar_ones_bit_for_bit() {
        match_the_scalar_ones(false);
        match_the_scalar_ones(true);
    }

    fn match_the_scalar_ones(placed: bool) {
        let mut s = Sampler::new(11, 3);
        let (scene, spheres) = scene(&mut s, placed);
        let mut found: Vec<(Ray, Hit)> = Vec::new();
        let mut poles = 0;
        while found.len() < 16_000 {
            let g = &spheres[(s.next_1d() * spheres.len() as f32) as usize % spheres.len()];
            let ray = ray_towards(&mut s, g);
            let Some(hit) = scene.intersect(&ray) else {
                continue;
            };
            if !scene.lanes_sphere(hit.instance as usize) {
                continue;
            }
            assert_eq!(hit.own_geom, !placed);
            let dpdu = spheres[hit.instance as usize].geom(&ray, hit.t).0.dpdu;
            poles += usize::from(dpdu.length_squared() <= 1e-12);
            found.push((ray, hit));
        }
        assert!(poles > 100, "{poles} hits at poles");
        let junk = Hit {
            t: f32::NAN,
            instance: u32::MAX,
            prim: u32::MAX,
            uv: Vec2::ZERO,
            own_geom: true,
        };
        let mut at = 0;
        while at < found.len() {
            let mask = (s.next_1d() * 256.0) as Mask;
            let mut hits = [junk; LANES];
            let mut o = [Vec3::NAN; LANES];
            let mut d = [Vec3::NAN; LANES];
            let mut rays = [Ray::new(Vec3::ZERO, Vec3::Z); LANES];
            for k in lanes_of(mask) {
                let Some(&(ray, hit)) = found.get(at) else {
                    break;
                };
                at += 1;
                (hits[k], o[k], d[k], rays[k]) = (hit, ray.o, ray.d, ray);
            }
            let mask = lanes_of(mask)
                .filter(|&k| hits[k].instance != u32::MAX)
                .fold(0, |m, k| m | 1 << k);
            let got = scene.sphere_interactions8(
                &V3x8::from_lanes(&o),
                &V3x8::from_lanes(&d),
                &hits,
                mask,
            );
            for k in lanes_of(mask) {
                let want = scene.interaction(&rays[k], &hits[k]);
                let what = |f: &'static str| {
                    move || format!("{f}, lane {k}, {:?}, {:?}", rays[k], hits[k])
                };
                assert_v3(what("p"), got.p.lane(k), want.p);
                assert_v3(what("ng"), got.ng.lane(k), want.ng);
                assert_v3(what("frame.s"), got.frame.s.lane(k), want.frame.s);
                assert_v3(what("frame.t"), got.frame.t.lane(k), want.frame.t);
                assert_v3(what("frame.n"), got.frame.n.lane(k), want.frame.n);
                assert_v3(what("wi"), got.wi.lane(k), want.wi);
                assert_v3(what("wi_local"), got.wi_local.lane(k), want.wi_local);
                // The scalar interaction's `wi_ng` is `wi · ng` of these (`untilted`).
                let wi_ng = want.wi.dot(want.ng);
                assert!(
                    lane(got.wi_ng, k).to_bits() == wi_ng.to_bits(),
                    "{}",
                    what("wi_ng")()
                );
                assert!(got.instance[k] == want.instance, "{}", what("instance")());
            }
        }
    }

    /// The reprojection's f64 values (of which the interaction sees only their f32 rounding,
    /// which hides most differences of an ulp) against glam's, bit for bit.
    #[test]
    fn reprojection_matches_glam_in_double_precision() {
        let mut s = Sampler::new(4, 8);
        let (_, spheres) = scene(&mut s, false);
        for _ in 0..20_000 {
            let g: [SphereGeometry; LANES] = std::array::from_fn(|_| {
                spheres[(s.next_1d() * spheres.len() as f32) as usize % spheres.len()]
            });
            let rays: [Ray; LANES] = std::array::from_fn(|k| ray_towards(&mut s, &g[k]));
            let t: [f32; LANES] = std::array::from_fn(|k| {
                (g[k].intersect(rays[k].o, rays[k].d, f32::INFINITY)).unwrap_or(s.next_1d() * 10.0)
            });
            let (o, d) = (rays.map(|r| r.o), rays.map(|r| r.d));
            let lanes = g.map(|g| SphereLanes::new(&g));
            let (p, dir) = Spheres8::gather(&std::array::from_fn(|k| &lanes[k])).reproject(
                &V3x8::from_lanes(&o),
                &V3x8::from_lanes(&d),
                f64x8::from(t.map(f64::from)),
            );
            let bits = |v: D3x8, k: usize| [v.x, v.y, v.z].map(|c| c.to_array()[k].to_bits());
            for k in 0..LANES {
                let c = g[k].center64;
                let hit_p = o[k].as_dvec3() + t[k] as f64 * d[k].as_dvec3();
                let want_dir = (hit_p - c).normalize();
                let want_p = c + g[k].radius64 * want_dir;
                assert_eq!(bits(dir, k), want_dir.to_array().map(f64::to_bits));
                assert_eq!(bits(p, k), want_p.to_array().map(f64::to_bits));
            }
        }
    }

    #[test]
    fn lanes_serve_unplaced_spheres_whose_uv_nobody_reads() {
        let mut s = Sampler::new(2, 9);
        let (mut scene, spheres) = scene(&mut s, false);
        let n = spheres.len();
        assert!((0..n).all(|i| scene.lanes_sphere(i)));
        // The mesh, and indices past the instances.
        assert!(!scene.lanes_sphere(n) && !scene.lanes_sphere(n + 1));
        // A sphere whose BSDF reads uv (a texture).
        scene.set_reads_uv(1, true);
        assert!(!scene.lanes_sphere(1) && scene.lanes_sphere(0));
        // A fresh scene reads every uv until told otherwise.
        let shapes = vec![ShapeDesc {
            shape: Arc::new(TestSphere(spheres[0])),
            bsdf: Arc::new(Black),
            emitter: None,
        }];
        assert!(!Scene::new(shapes, Vec::new()).lanes_sphere(0));
        // A sphere in a placed group (whose members' hits the placement builds), told that
        // nothing reads its uv, next to an unplaced one.
        let member = || crate::group::GroupMember {
            shape: Arc::new(TestSphere(spheres[1])),
            bsdf: Arc::new(Black),
        };
        let group = Arc::new(crate::group::ShapeGroup::new(vec![member()]));
        let placed = crate::group::Placement::new(group, Mat4::from_translation(Vec3::X)).unwrap();
        let shapes = vec![ShapeDesc {
            shape: Arc::new(TestSphere(spheres[0])),
            bsdf: Arc::new(Black),
            emitter: None,
        }];
        let mut scene = Scene::with_groups(shapes, vec![placed], Vec::new());
        assert_eq!(scene.instances.len(), 2);
        scene.set_reads_uv(0, false);
        scene.set_reads_uv(1, false);
        assert!(scene.lanes_sphere(0) && !scene.lanes_sphere(1));
    }
}
