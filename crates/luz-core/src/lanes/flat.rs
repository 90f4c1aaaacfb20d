//! Interactions on flat triangles, spawned rays and the BSDF calls around them, in lanes.
//!
//! The lane forms of [`Scene::interaction`] at hits read from flat-triangle records (its flat
//! path: [`FlatTriangle::geom`] and [`FlatTriangle::local`]), of [`SurfaceInteraction`]'s
//! spawned rays, side tests and BSDF calls, and of [`spawn_ray_between`]: the scalar code's
//! operations in its order, lane by lane, so its bits.
//!
//! [`SurfaceInteraction`]: crate::interaction::SurfaceInteraction
//! [`spawn_ray_between`]: crate::interaction::spawn_ray_between

use super::*;
use crate::geometry::OFFSET_SCALE;
use crate::scene::{Hit, Scene};
use crate::shape::FlatTriangle;
use glam::Vec4;

/// Eight interactions on flat triangles: lane k holds the fields of
/// `scene.interaction(&ray_k, &hit_k)` (a `SurfaceInteraction`) for lanes in the mask.
#[derive(Clone, Copy, Debug, Default)]
pub struct Interaction8 {
    pub p: V3x8,
    /// The geometric normal: `frame.n` (a flat triangle's shading frame is its own).
    pub ng: V3x8,
    pub frame: Frame8,
    /// `-ray.d`.
    pub wi: V3x8,
    pub wi_local: V3x8,
    /// `wi · ng`.
    pub wi_ng: f32x8,
    pub instance: [u32; LANES],
}

/// What a lane outside the mask reads instead of a record (its hit may name nothing).
static FILLER: FlatTriangle = FlatTriangle {
    frame: Frame {
        s: Vec3::ZERO,
        t: Vec3::ZERO,
        n: Vec3::ZERO,
    },
    p: [Vec3::ZERO; 3],
    cols: [Vec4::ZERO; 3],
};

impl Scene {
    /// True when every instance's hits are read from flat-triangle records (`Instance::flat`
    /// is Some for every instance, so no placements: a placed group's members have none), so
    /// that `interactions8` serves every hit `Scene::intersect` can return.
    pub fn lanes_flat(&self) -> bool {
        (0..self.instances.len()).all(|i| self.lanes_flat_instance(i))
    }

    /// Whether instance `i`'s hits are read from flat-triangle records (what
    /// [`Scene::lanes_flat`] asks of every instance).
    pub fn lanes_flat_instance(&self, i: usize) -> bool {
        self.instances[i].flat.is_some()
    }

    /// The interactions at `hits[k]` on rays with directions `d` (lane k), for lanes in `mask`
    /// (the scalar `Scene::interaction`'s flat path, `interaction_general`, lane by lane).
    /// Every hit in the mask must be on a flat-triangle record ([`Scene::lanes_flat`]).
    pub fn interactions8(&self, d: &V3x8, hits: &[Hit; LANES], mask: Mask) -> Interaction8 {
        let rec: [&FlatTriangle; LANES] = std::array::from_fn(|k| {
            if mask >> k & 1 != 0 {
                self.flat_record(&hits[k])
            } else {
                &FILLER
            }
        });
        // Each record's frame and vertices as two rows of eight numbers (one load each),
        // turned into lanes by two 8×8 transposes; the two numbers left gathered one by one.
        // The fields are written as they are made (fewer values live at once: fewer spills).
        let mut out = Interaction8 {
            instance: hits.each_ref().map(|h| h.instance),
            ..Default::default()
        };
        let [sx, sy, sz, tx, ty, tz, nx, ny] = f32x8::transpose(rec.map(|r| {
            let Frame { s, t, n } = r.frame;
            f32x8::from([s.x, s.y, s.z, t.x, t.y, t.z, n.x, n.y])
        }));
        let nz = f32x8::from(rec.map(|r| r.frame.n.z));
        out.frame = Frame8 {
            s: V3x8::new(sx, sy, sz),
            t: V3x8::new(tx, ty, tz),
            n: V3x8::new(nx, ny, nz),
        };
        out.ng = out.frame.n;
        out.wi = -*d;
        // `FlatTriangle::local`: the columns' products are the dot products' (commuted), and
        // its fourth lane is the third again.
        out.wi_local = out.frame.to_local(out.wi);
        out.wi_ng = out.wi_local.z;
        let [p0x, p0y, p0z, p1x, p1y, p1z, p2x, p2y] = f32x8::transpose(rec.map(|r| {
            let [p0, p1, p2] = r.p;
            f32x8::from([p0.x, p0.y, p0.z, p1.x, p1.y, p1.z, p2.x, p2.y])
        }));
        let p2z = f32x8::from(rec.map(|r| r.p[2].z));
        // `FlatTriangle::geom`: b0·p0 + b1·p1 + b2·p2 with b0 = 1 − b1 − b2.
        let b1 = f32x8::from(hits.each_ref().map(|h| h.uv.x));
        let b2 = f32x8::from(hits.each_ref().map(|h| h.uv.y));
        let b0 = f32x8::ONE - b1 - b2;
        out.p = b0 * V3x8::new(p0x, p0y, p0z)
            + b1 * V3x8::new(p1x, p1y, p1z)
            + b2 * V3x8::new(p2x, p2y, p2z);
        out
    }

    /// The flat-triangle record `hit` reads.
    #[inline(always)]
    fn flat_record(&self, hit: &Hit) -> &FlatTriangle {
        let flat = self.instances[hit.instance as usize]
            .flat
            .as_deref()
            .expect("interactions8: a hit on an instance without flat records (lanes_flat)");
        &flat[hit.prim as usize]
    }
}

impl Interaction8 {
    /// `si.spawn_ray(wo).o` lane by lane (offset_origin(p, ng, wo)); the ray's tmax is infinite.
    #[inline]
    pub fn spawn_origin8(&self, wo: V3x8) -> V3x8 {
        offset_origin8(self.p, self.ng, wo)
    }

    /// `si.abs_cos(wo)` lane by lane.
    #[inline]
    pub fn abs_cos8(&self, wo: V3x8) -> f32x8 {
        wo.dot(self.frame.n).abs()
    }

    /// `SurfaceInteraction::consistent` lane by lane, as a comparison mask: the shading and
    /// geometric normals agree on whether `wo` is a reflection or a transmission.
    #[inline(always)]
    fn consistent8(&self, wo_local: V3x8, wo: V3x8) -> f32x8 {
        let geo = self.wi_ng * wo.dot(self.ng);
        let sh = self.wi_local.z * wo_local.z;
        (geo * sh).simd_gt(f32x8::ZERO)
    }

    /// `si.bsdf_eval_pdf_sample_local(ctx, wo, u1, u2)` lane by lane for a model whose lane
    /// kernels are `k` with per-lane `params` (default BsdfContext): the `consistent` side test,
    /// then the kernel. Where the side test fails the scalar code still samples, with `sample`,
    /// whose bits the kernel's `eval_pdf_sample` gives too: one kernel call, its value zeroed in
    /// those lanes (the sampling kernel alone where no lane passes).
    #[inline]
    pub fn eval_pdf_sample8(
        &self,
        k: &LaneKernels,
        params: &Params8,
        wo: V3x8,
        u1: f32x8,
        u2: (f32x8, f32x8),
        mask: Mask,
    ) -> (Value8, BsdfSample8) {
        let wo_local = self.frame.to_local(wo);
        let ok = self.consistent8(wo_local, wo);
        if mask_of(ok) & mask == 0 {
            let s = (k.sample)(params, self.wi_local, u1, u2, mask);
            return ((V3x8::ZERO, f32x8::ZERO), s);
        }
        let ((f, pdf), s) = (k.eval_pdf_sample)(params, self.wi_local, wo_local, u1, u2, mask);
        let f = V3x8::select(ok, f, V3x8::ZERO);
        ((f, ok.select(pdf, f32x8::ZERO)), s)
    }

    /// `si.bsdf_sample_local(ctx, u1, u2)` lane by lane.
    #[inline]
    pub fn sample8(
        &self,
        k: &LaneKernels,
        params: &Params8,
        u1: f32x8,
        u2: (f32x8, f32x8),
        mask: Mask,
    ) -> BsdfSample8 {
        (k.sample)(params, self.wi_local, u1, u2, mask)
    }

    /// `si.sample_to_world(s)` lane by lane: the world directions and the mask of lanes whose
    /// scalar call returns Some (lanes not in `s.valid` are not kept).
    #[inline]
    pub fn sample_to_world8(&self, s: &BsdfSample8) -> (V3x8, Mask) {
        let ok = s.pdf.simd_gt(f32x8::ZERO) & all_finite8(s.weight);
        let wo = self.frame.to_world(s.wo);
        let ok = ok & self.consistent8(s.wo, wo);
        (wo, mask_of(ok) & s.valid)
    }
}

/// `offset_origin(p, ng, d)` lane by lane (and `offset_origin_a`'s, the same arithmetic):
/// `p` moved off its surface by (1 + max |p_i|)·2⁻¹⁹ along ±`ng`, to the side `d` points into.
#[inline(always)]
fn offset_origin8(p: V3x8, ng: V3x8, d: V3x8) -> V3x8 {
    // glam's `max_element` is max(max(x, y), z) with `a > b ? a : b`: `fast_max`'s.
    let m = p.x.abs().fast_max(p.y.abs()).fast_max(p.z.abs());
    let off = ((f32x8::ONE + m) * f32x8::splat(OFFSET_SCALE)) * ng;
    V3x8::select(d.dot(ng).simd_ge(f32x8::ZERO), p + off, p - off)
}

/// The lanes where every component of `v` is finite (`simd_math::all_finite`): x·0 is ±0 for a
/// finite x and NaN for an infinite or NaN one, so the sum of the three is zero exactly when
/// all are finite (six instructions; `is_finite` takes five per component).
#[inline(always)]
fn all_finite8(v: V3x8) -> f32x8 {
    let z = v * f32x8::ZERO;
    (z.x + z.y + z.z).simd_eq(f32x8::ZERO)
}

/// The lanes where `v` is the zero vector (each component `== 0`: glam's `==`).
#[inline(always)]
fn is_zero8(v: V3x8) -> f32x8 {
    v.x.simd_eq(f32x8::ZERO) & v.y.simd_eq(f32x8::ZERO) & v.z.simd_eq(f32x8::ZERO)
}

/// `spawn_ray_between(p, n, target, target_n)` (interaction.rs `segment`) lane by lane:
/// (origin, direction, tmax). A zero normal (a point in space) leaves its end unmoved.
#[inline]
pub fn segment8(p: V3x8, n: V3x8, target: V3x8, target_n: V3x8) -> (V3x8, V3x8, f32x8) {
    let d0 = target - p;
    let o = V3x8::select(is_zero8(n), p, offset_origin8(p, n, d0));
    let end = V3x8::select(
        is_zero8(target_n),
        target,
        offset_origin8(target, target_n, -d0),
    );
    let d = end - o;
    let dist = d.length_squared().sqrt();
    let dir = V3x8::new(d.x / dist, d.y / dist, d.z / dist);
    (o, dir, dist * f32x8::splat(1.0 - 1e-5))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::{Bsdf, BsdfContext, BsdfFlags, BsdfSample, ShadingPoint};
    use crate::geometry::Ray;
    use crate::interaction::{BsdfRef, SurfaceInteraction, spawn_ray_between};
    use crate::rng::Sampler;
    use crate::scene::ShapeDesc;
    use crate::shape::Mesh;
    use glam::{Mat4, Quat, Vec2};
    use std::sync::Arc;

    /// A one-sided Lambertian reflector whose sample is refused for some `u1` (a `None` lane).
    struct Lambert(Rgb);

    impl Bsdf for Lambert {
        fn flags(&self) -> BsdfFlags {
            BsdfFlags::DIFFUSE_REFLECTION
        }
        fn lanes(&self) -> Option<LaneBsdf> {
            Some(LaneBsdf {
                kernels: &LAMBERT8,
                params: rgb_params(self.0),
            })
        }
        fn eval(&self, _: &BsdfContext, _: &ShadingPoint, wi: Vec3, wo: Vec3) -> Rgb {
            if wi.z > 0.0 && wo.z > 0.0 {
                self.0 * crate::INV_PI
            } else {
                Rgb::ZERO
            }
        }
        fn pdf(&self, _: &BsdfContext, _: &ShadingPoint, wi: Vec3, wo: Vec3) -> f32 {
            if wi.z > 0.0 && wo.z > 0.0 {
                wo.z * crate::INV_PI
            } else {
                0.0
            }
        }
        fn sample(
            &self,
            _: &BsdfContext,
            _: &ShadingPoint,
            wi: Vec3,
            u1: f32,
            u2: Vec2,
        ) -> Option<BsdfSample> {
            if !(wi.z > 0.0) || u1 < 0.05 {
                return None;
            }
            let wo = crate::sampling::square_to_cosine_hemisphere(u2);
            Some(BsdfSample {
                wo,
                weight: self.0,
                pdf: wo.z * crate::INV_PI,
                eta: 1.0,
                lobe: BsdfFlags::DIFFUSE_REFLECTION,
            })
        }
    }

    /// [`Lambert`]'s kernels: the scalar model lane by lane (what is under test here is the
    /// wrappers around a kernel, not a kernel).
    static LAMBERT8: LaneKernels = LaneKernels {
        eval_pdf_sample: lambert_eval_pdf_sample8,
        sample: lambert_sample8,
    };

    fn lambert_of(params: &Params8, k: usize) -> Lambert {
        let [r, g, b, _] = params.0.map(|c| lane(c, k));
        Lambert(Rgb::new(r, g, b))
    }

    fn set(v: &mut f32x8, k: usize, x: f32) {
        let mut a = v.to_array();
        a[k] = x;
        *v = a.into();
    }

    fn lambert_sample8(
        params: &Params8,
        wi: V3x8,
        u1: f32x8,
        u2: (f32x8, f32x8),
        mask: Mask,
    ) -> BsdfSample8 {
        let mut out = BsdfSample8::default();
        let mut lobe = out.lobe.to_array();
        for k in lanes_of(mask) {
            let u = Vec2::new(lane(u2.0, k), lane(u2.1, k));
            let ctx = BsdfContext::default();
            let sp = ShadingPoint::default();
            if let Some(s) = lambert_of(params, k).sample(&ctx, &sp, wi.lane(k), lane(u1, k), u) {
                out.wo.set_lane(k, s.wo);
                out.weight.set_lane(k, s.weight);
                set(&mut out.pdf, k, s.pdf);
                set(&mut out.eta, k, s.eta);
                lobe[k] = s.lobe.0;
                out.valid |= 1 << k;
            }
        }
        out.lobe = lobe.into();
        out
    }

    fn lambert_eval_pdf_sample8(
        params: &Params8,
        wi: V3x8,
        wo: V3x8,
        u1: f32x8,
        u2: (f32x8, f32x8),
        mask: Mask,
    ) -> (Value8, BsdfSample8) {
        let (mut f, mut pdf) = (V3x8::ZERO, f32x8::ZERO);
        for k in lanes_of(mask) {
            let ctx = BsdfContext::default();
            let sp = ShadingPoint::default();
            let (fk, pk) = lambert_of(params, k).eval_pdf(&ctx, &sp, wi.lane(k), wo.lane(k));
            f.set_lane(k, fk);
            set(&mut pdf, k, pk);
        }
        ((f, pdf), lambert_sample8(params, wi, u1, u2, mask))
    }

    #[track_caller]
    fn same(a: Vec3, b: Vec3, what: &str) {
        assert_eq!(
            a.to_array().map(f32::to_bits),
            b.to_array().map(f32::to_bits),
            "{what}: {a} against {b}"
        );
    }

    #[track_caller]
    fn same_f(a: f32, b: f32, what: &str) {
        assert_eq!(a.to_bits(), b.to_bits(), "{what}: {a} against {b}");
    }

    /// The sample lanes `k` of `s` hold, as a scalar `BsdfSample`.
    fn sample_lane(s: &BsdfSample8, k: usize) -> Option<BsdfSample> {
        (s.valid >> k & 1 != 0).then(|| BsdfSample {
            wo: s.wo.lane(k),
            weight: s.weight.lane(k),
            pdf: lane(s.pdf, k),
            eta: lane(s.eta, k),
            lobe: BsdfFlags(s.lobe.to_array()[k]),
        })
    }

    #[track_caller]
    fn same_sample(a: Option<BsdfSample>, b: Option<BsdfSample>, what: &str) {
        assert_eq!(a.is_some(), b.is_some(), "{what}: Some/None");
        if let (Some(a), Some(b)) = (a, b) {
            same(a.wo, b.wo, what);
            same(a.weight, b.weight, what);
            same_f(a.pdf, b.pdf, what);
            same_f(a.eta, b.eta, what);
            assert_eq!(a.lobe, b.lobe, "{what}");
        }
    }

    /// A room of flat meshes around `at`: a closed box (12 triangles, its normals in), a
    /// rectangle with uvs (its frame's tangent from them) and a flipped one, each tilted, and a
    /// rotated, scaled cube; every BSDF a [`Lambert`] of its own colour.
    fn flat_room(at: Vec3) -> Scene {
        let cube = |m: Mat4, flip: bool| {
            let p = (0..8)
                .map(|i| Vec3::new((i & 1) as f32, (i >> 1 & 1) as f32, (i >> 2 & 1) as f32))
                .map(|v| v * 2.0 - 1.0)
                .collect();
            let t = vec![
                [0, 2, 1],
                [1, 2, 3],
                [4, 5, 6],
                [5, 7, 6],
                [0, 1, 4],
                [1, 5, 4],
                [2, 6, 3],
                [3, 6, 7],
                [0, 4, 2],
                [2, 4, 6],
                [1, 3, 5],
                [3, 7, 5],
            ];
            Mesh::new(p, None, None, t, &m, true, flip).unwrap()
        };
        let rect = |m: Mat4, uvs: bool, flip: bool| {
            let p = vec![
                Vec3::new(-1., -1., 0.),
                Vec3::new(1., -1., 0.),
                Vec3::new(1., 1., 0.),
                Vec3::new(-1., 1., 0.),
            ];
            let uv = uvs.then(|| {
                vec![
                    Vec2::new(0.1, 0.),
                    Vec2::new(1., 0.3),
                    Vec2::new(0.8, 1.),
                    Vec2::new(0., 0.9),
                ]
            });
            Mesh::new(p, None, uv, vec![[0, 1, 2], [2, 3, 0]], &m, true, flip).unwrap()
        };
        let place = |s: Vec3, r: (f32, f32, f32), t: Vec3| {
            Mat4::from_scale_rotation_translation(
                s,
                Quat::from_euler(glam::EulerRot::XYZ, r.0, r.1, r.2),
                t + at,
            )
        };
        let meshes = [
            cube(place(Vec3::splat(3.0), (0.0, 0.0, 0.0), Vec3::ZERO), true),
            rect(
                place(Vec3::new(0.9, 1.3, 1.0), (0.4, -1.1, 2.3), Vec3::X),
                true,
                false,
            ),
            rect(place(Vec3::ONE, (1.2, 0.3, -0.2), -Vec3::Y), false, true),
            cube(
                place(Vec3::new(0.3, 0.5, 0.4), (0.7, 0.2, 1.9), Vec3::Z),
                false,
            ),
        ];
        let shapes = meshes
            .into_iter()
            .enumerate()
            .map(|(i, m)| ShapeDesc {
                shape: Arc::new(m),
                bsdf: Arc::new(Lambert(Rgb::new(0.1 + i as f32 * 0.2, 0.5, 0.3))),
                emitter: None,
            })
            .collect();
        let mut scene = Scene::new(shapes, Vec::new());
        for i in 0..4 {
            scene.set_reads_uv(i, false);
        }
        scene
    }

    /// A hit that names nothing: what a lane outside the mask may hold.
    const JUNK: Hit = Hit {
        t: f32::NAN,
        instance: u32::MAX,
        prim: u32::MAX,
        uv: Vec2::NAN,
        own_geom: true,
    };

    /// Groups of eight random rays' hits in `scene` with random masks: the rays, hits, mask.
    fn groups(
        scene: &Scene,
        at: Vec3,
        seed: u64,
        count: usize,
    ) -> Vec<([Ray; LANES], [Hit; LANES], Mask)> {
        let mut s = Sampler::new(seed, 3);
        let mut out = Vec::new();
        while out.len() < count {
            // (Never empty.)
            let mask = (s.next_1d() * 256.0) as u8 | 1 << ((s.next_1d() * 8.0) as u32 & 7);
            let mut rays = [Ray::new(Vec3::ZERO, Vec3::Z); LANES];
            let mut hits = [JUNK; LANES];
            for k in lanes_of(mask) {
                loop {
                    let o = at + (Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * 5.6 - 2.8);
                    let d = crate::sampling::square_to_uniform_sphere(s.next_2d());
                    let ray = Ray::new(o, d);
                    if let Some(h) = scene.intersect(&ray) {
                        (rays[k], hits[k]) = (ray, h);
                        break;
                    }
                }
            }
            out.push((rays, hits, mask));
        }
        out
    }

    fn directions(rays: &[Ray; LANES]) -> V3x8 {
        V3x8::from_lanes(&rays.map(|r| r.d))
    }

    /// Every field of `interactions8` is `Scene::interaction`'s, bit for bit, lane by lane
    /// (near the origin and far from it), lanes outside the mask unread.
    #[test]
    fn interactions_are_the_scalar_ones() {
        let mut lanes = 0;
        for (seed, at) in [(1, Vec3::ZERO), (2, Vec3::new(5.0, -2.0, 3e3))] {
            let scene = flat_room(at);
            assert!(scene.lanes_flat());
            for (rays, hits, mask) in groups(&scene, at, seed, 1500) {
                let i8 = scene.interactions8(&directions(&rays), &hits, mask);
                for k in lanes_of(mask) {
                    let si = scene.interaction(&rays[k], &hits[k]);
                    same(i8.p.lane(k), si.p, "p");
                    same(i8.ng.lane(k), si.ng, "ng");
                    same(i8.frame.s.lane(k), si.frame.s, "s");
                    same(i8.frame.t.lane(k), si.frame.t, "t");
                    same(i8.frame.n.lane(k), si.frame.n, "n");
                    same(i8.wi.lane(k), si.wi, "wi");
                    same(i8.wi_local.lane(k), si.wi_local, "wi_local");
                    same_f(lane(i8.wi_ng, k), si.wi_ng, "wi_ng");
                    assert_eq!(i8.instance[k], si.instance);
                    lanes += 1;
                }
            }
        }
        assert!(lanes >= 10_000, "{lanes}");
    }

    /// A random unit direction.
    fn unit(s: &mut Sampler) -> Vec3 {
        crate::sampling::square_to_uniform_sphere(s.next_2d())
    }

    /// A direction for lane `k` of a side test: mostly random, sometimes exactly along or
    /// against the normal, in the frame's plane, zero, or so short that the side test's
    /// products underflow to zero (inconsistent).
    fn test_direction(s: &mut Sampler, frame: &Frame) -> Vec3 {
        let w = unit(s);
        match (s.next_1d() * 16.0) as u32 {
            0 => frame.n,
            1 => -frame.n,
            2 => frame.s,
            3 => Vec3::ZERO,
            4 => w * 1e-25,
            _ => w,
        }
    }

    /// Eight synthetic interactions whose shading normal is tilted away from the geometric one
    /// (so that the side tests disagree often), each with its own [`Lambert`], and the same in
    /// lanes.
    fn tilted<'a>(
        s: &mut Sampler,
        models: &'a [Lambert; LANES],
    ) -> ([SurfaceInteraction<'a>; LANES], Interaction8) {
        let si: [SurfaceInteraction; LANES] = std::array::from_fn(|k| {
            let ng = unit(s);
            let frame = Frame::from_normal((ng + 0.8 * unit(s)).normalize());
            let wi = if k == 0 { frame.s } else { unit(s) };
            SurfaceInteraction {
                p: Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * 40.0 - 20.0,
                ng,
                frame,
                uv: Vec2::ZERO,
                wi,
                wi_local: frame.to_local(wi),
                wi_ng: wi.dot(ng),
                instance: k as u32,
                bsdf: BsdfRef::of(&models[k]),
                emitter: None,
            }
        });
        let v = |f: fn(&SurfaceInteraction) -> Vec3| {
            V3x8::from_lanes(&std::array::from_fn(|k| f(&si[k])))
        };
        let i8 = Interaction8 {
            p: v(|s| s.p),
            ng: v(|s| s.ng),
            frame: Frame8::from_lanes(&std::array::from_fn(|k| si[k].frame)),
            wi: v(|s| s.wi),
            wi_local: v(|s| s.wi_local),
            wi_ng: f32x8::from(std::array::from_fn::<f32, LANES, _>(|k| si[k].wi_ng)),
            instance: std::array::from_fn(|k| si[k].instance),
        };
        (si, i8)
    }

    /// Spawned rays' origins and |cos| are the scalar ones, towards random directions and
    /// directions along, against and across the normal.
    #[test]
    fn spawned_origins_and_cosines_are_the_scalar_ones() {
        let mut lanes = 0;
        for (seed, at) in [(3, Vec3::ZERO), (4, Vec3::new(-7.0, 2e4, 1.0))] {
            let scene = flat_room(at);
            let mut s = Sampler::new(seed, 9);
            for (rays, hits, mask) in groups(&scene, at, seed, 1500) {
                let i8 = scene.interactions8(&directions(&rays), &hits, mask);
                let si: [_; LANES] = std::array::from_fn(|k| {
                    (mask >> k & 1 != 0).then(|| scene.interaction(&rays[k], &hits[k]))
                });
                let wo: [Vec3; LANES] = std::array::from_fn(|k| match &si[k] {
                    Some(si) => test_direction(&mut s, &si.frame),
                    None => Vec3::NAN,
                });
                let wo8 = V3x8::from_lanes(&wo);
                let (o, c) = (i8.spawn_origin8(wo8), i8.abs_cos8(wo8));
                for k in lanes_of(mask) {
                    let si = si[k].as_ref().unwrap();
                    let ray = si.spawn_ray(wo[k]);
                    assert_eq!(ray.tmax, f32::INFINITY);
                    same(o.lane(k), ray.o, "spawn origin");
                    same_f(lane(c, k), si.abs_cos(wo[k]), "abs_cos");
                    lanes += 1;
                }
            }
        }
        assert!(lanes >= 10_000, "{lanes}");
    }

    /// A segment's end: a point and its normal (zero for a point in space).
    type End = (Vec3, Vec3);

    /// Segments between hit points (and points in space: zero normals, of either sign), to
    /// targets on either side of the surface, are `spawn_ray_between`'s.
    #[test]
    fn segments_are_the_scalar_ones() {
        let mut lanes = 0;
        for (seed, at) in [(5, Vec3::ZERO), (6, Vec3::new(3e3, -1.0, 40.0))] {
            let scene = flat_room(at);
            let mut s = Sampler::new(seed, 11);
            let all = groups(&scene, at, seed, 3000);
            // Every lane's hit point and normal, in order.
            let points: Vec<(Vec3, Vec3)> = all
                .iter()
                .flat_map(|(rays, hits, mask)| {
                    lanes_of(*mask).map(|k| {
                        let si = scene.interaction(&rays[k], &hits[k]);
                        (si.p, si.ng)
                    })
                })
                .collect();
            let pick = |s: &mut Sampler| {
                let (p, n) = points[(s.next_1d() * points.len() as f32) as usize % points.len()];
                match (s.next_1d() * 8.0) as u32 {
                    0 => (p, Vec3::ZERO),
                    1 => (p, Vec3::new(-0.0, 0.0, -0.0)),
                    2 => (p, -n),
                    3 => (at + unit(s) * 2.0, Vec3::ZERO),
                    _ => (p, n),
                }
            };
            for _ in 0..1500 {
                let mask = (s.next_1d() * 256.0) as u8 | 1 << ((s.next_1d() * 8.0) as u32 & 7);
                let ends: [(End, End); LANES] = std::array::from_fn(|_| {
                    let a = pick(&mut s);
                    // Now and then the same point at both ends (a zero-length segment).
                    let b = if s.next_1d() < 0.01 {
                        (a.0, Vec3::ZERO)
                    } else {
                        pick(&mut s)
                    };
                    (a, b)
                });
                let v = |f: fn(&(End, End)) -> Vec3| V3x8::from_lanes(&ends.each_ref().map(f));
                let (o, d, tmax) = segment8(v(|e| e.0.0), v(|e| e.0.1), v(|e| e.1.0), v(|e| e.1.1));
                for k in lanes_of(mask) {
                    let ((p, n), (t, tn)) = ends[k];
                    let r = spawn_ray_between(p, n, t, tn);
                    same(o.lane(k), r.o, "segment origin");
                    same(d.lane(k), r.d, "segment direction");
                    same_f(lane(tmax, k), r.tmax, "segment tmax");
                    lanes += 1;
                }
            }
        }
        assert!(lanes >= 10_000, "{lanes}");
    }

    /// A sample for `sample_to_world8`: valid or not, pdfs zero (of either sign), negative, NaN
    /// or infinite, non-finite weights, and directions below the surface, in the shading plane
    /// (`wo.z == 0`) or so short that the side test underflows.
    fn test_samples(s: &mut Sampler) -> BsdfSample8 {
        // A plain value three times in four, else a special one.
        let pick = |s: &mut Sampler, plain: f32, v: &[f32]| {
            let u = s.next_1d() * 4.0;
            if u < 3.0 {
                plain * u
            } else {
                v[((u - 3.0) * v.len() as f32) as usize % v.len()]
            }
        };
        let pdfs = [0.0, -0.0, f32::NAN, -1.0, f32::INFINITY, 1e-30];
        let weights = [0.0, 1e30, f32::INFINITY, f32::NAN, -f32::INFINITY];
        let mut out = BsdfSample8::default();
        for k in 0..LANES {
            let w = unit(s);
            let wo = match (s.next_1d() * 8.0) as u32 {
                0 => Vec3::new(w.x, w.y, 0.0).normalize_or_zero(),
                1 => w * 1e-25,
                2 => Vec3::new(w.x, w.y, -0.0),
                _ => w,
            };
            out.wo.set_lane(k, wo);
            let weight = Vec3::new(
                pick(s, 0.3, &weights),
                pick(s, 0.2, &weights),
                pick(s, 0.1, &weights),
            );
            out.weight.set_lane(k, weight);
            set(&mut out.pdf, k, pick(s, 0.7, &pdfs));
            set(&mut out.eta, k, 1.0 + k as f32);
            if s.next_1d() < 0.8 {
                out.valid |= 1 << k;
            }
        }
        out
    }

    #[track_caller]
    fn check_to_world(
        si: &SurfaceInteraction,
        i8: &Interaction8,
        s: &BsdfSample8,
        k: usize,
    ) -> bool {
        let (wo, mask) = i8.sample_to_world8(s);
        let want = sample_lane(s, k).and_then(|x| si.sample_to_world(x));
        assert_eq!(mask >> k & 1 != 0, want.is_some(), "lane {k} of {s:?}");
        if let Some(w) = want {
            same(wo.lane(k), w.wo, "world sample");
        }
        want.is_some()
    }

    /// `all_finite8` is `simd_math::all_finite` on every triple of special values.
    #[test]
    fn finite_lanes_are_all_finite_ones() {
        let specials = [
            0.0,
            -0.0,
            1.0,
            -3.4e38,
            1e-45,
            f32::INFINITY,
            -f32::INFINITY,
            f32::NAN,
        ];
        let triples: Vec<Vec3> = (0..specials.len().pow(3))
            .map(|i| Vec3::new(specials[i % 8], specials[i / 8 % 8], specials[i / 64]))
            .collect();
        for t in triples.chunks(LANES) {
            let t: &[Vec3; LANES] = t.try_into().unwrap();
            let m = mask_of(all_finite8(V3x8::from_lanes(t)));
            for (k, v) in t.iter().enumerate() {
                assert_eq!(m >> k & 1 != 0, crate::simd_math::all_finite(*v), "{v}");
            }
        }
    }

    /// `sample_to_world8` keeps the lanes `sample_to_world` keeps, with its directions, on the
    /// scene's interactions and on tilted ones.
    #[test]
    fn samples_turn_to_the_world_as_scalar_ones_do() {
        let (mut lanes, mut kept) = (0, 0);
        let scene = flat_room(Vec3::ZERO);
        let mut s = Sampler::new(7, 13);
        for (rays, hits, mask) in groups(&scene, Vec3::ZERO, 7, 1500) {
            let i8 = scene.interactions8(&directions(&rays), &hits, mask);
            let samples = test_samples(&mut s);
            for k in lanes_of(mask) {
                let si = scene.interaction(&rays[k], &hits[k]);
                kept += check_to_world(&si, &i8, &samples, k) as u32;
                lanes += 1;
            }
        }
        let models: [Lambert; LANES] = std::array::from_fn(|k| Lambert(Rgb::splat(k as f32 * 0.1)));
        for _ in 0..1000 {
            let (si, i8) = tilted(&mut s, &models);
            let samples = test_samples(&mut s);
            for k in 0..LANES {
                kept += check_to_world(&si[k], &i8, &samples, k) as u32;
                lanes += 1;
            }
        }
        assert!(
            lanes >= 10_000 && kept > lanes / 10 && kept < lanes / 2,
            "{kept} of {lanes}"
        );
    }

    /// `eval_pdf_sample8` and `sample8` are `bsdf_eval_pdf_sample_local` and
    /// `bsdf_sample_local` lane by lane (the side test failing, refused samples, and groups
    /// where no lane passes the side test included), with each lane's model parameters.
    #[test]
    fn bsdf_wrappers_are_the_scalar_calls() {
        let ctx = BsdfContext::default();
        let (mut lanes, mut refused, mut none_consistent) = (0, 0, 0);
        let mut check = |si: &[Option<SurfaceInteraction>; LANES],
                         i8: &Interaction8,
                         mask: Mask,
                         s: &mut Sampler| {
            let mut params = Params8::default();
            let mut wo = [Vec3::NAN; LANES];
            for k in lanes_of(mask) {
                let si = si[k].as_ref().unwrap();
                params.set_lane(k, si.bsdf.lanes().unwrap().params);
                wo[k] = test_direction(s, &si.frame);
            }
            // Now and then every lane's direction too short for the side test.
            if s.next_1d() < 0.1 {
                wo = wo.map(|w| w * 1e-25);
            }
            let u1 = f32x8::from(std::array::from_fn::<f32, LANES, _>(|_| s.next_1d()));
            let u2 = std::array::from_fn::<Vec2, LANES, _>(|_| s.next_2d());
            let u2_8 = (f32x8::from(u2.map(|u| u.x)), f32x8::from(u2.map(|u| u.y)));
            let wo8 = V3x8::from_lanes(&wo);
            let ((f, pdf), sample) = i8.eval_pdf_sample8(&LAMBERT8, &params, wo8, u1, u2_8, mask);
            let sampled = i8.sample8(&LAMBERT8, &params, u1, u2_8, mask);
            let mut consistent = 0;
            for k in lanes_of(mask) {
                let si = si[k].as_ref().unwrap();
                let ((fs, ps), ss) = si.bsdf_eval_pdf_sample_local(&ctx, wo[k], lane(u1, k), u2[k]);
                same(f.lane(k), fs, "value");
                same_f(lane(pdf, k), ps, "pdf");
                same_sample(sample_lane(&sample, k), ss, "eval_pdf_sample's sample");
                let ss = si.bsdf_sample_local(&ctx, lane(u1, k), u2[k]);
                same_sample(sample_lane(&sampled, k), ss, "sample");
                refused += ss.is_none() as u32;
                let wo_l = si.frame.to_local(wo[k]);
                consistent += (si.wi_ng * wo[k].dot(si.ng) * (si.wi_local.z * wo_l.z) > 0.0) as u32;
                lanes += 1;
            }
            none_consistent += (consistent == 0) as u32;
        };
        let scene = flat_room(Vec3::ZERO);
        let mut s = Sampler::new(8, 17);
        for (rays, hits, mask) in groups(&scene, Vec3::ZERO, 8, 1500) {
            let i8 = scene.interactions8(&directions(&rays), &hits, mask);
            let si = std::array::from_fn(|k| {
                (mask >> k & 1 != 0).then(|| scene.interaction(&rays[k], &hits[k]))
            });
            check(&si, &i8, mask, &mut s);
        }
        let models: [Lambert; LANES] =
            std::array::from_fn(|k| Lambert(Rgb::new(0.1 * k as f32, 0.5, 1.0 / (k as f32 + 1.0))));
        for _ in 0..1000 {
            let (si, i8) = tilted(&mut s, &models);
            let mask = (s.next_1d() * 256.0) as u8 | 1;
            check(&si.map(Some), &i8, mask, &mut s);
        }
        assert!(
            lanes >= 10_000 && refused > 1000 && none_consistent > 100,
            "{lanes} {refused} {none_consistent}"
        );
    }

    /// A sphere as a shape of its own (luz-shapes' is out of reach here): an analytic shape.
    struct Ball(crate::shape::SphereGeometry);

    impl crate::shape::Shape for Ball {
        fn prim_count(&self) -> u32 {
            1
        }
        fn prim_bounds(&self, _: u32) -> crate::geometry::Aabb {
            let r = Vec3::splat(self.0.radius);
            crate::geometry::Aabb {
                min: self.0.center - r,
                max: self.0.center + r,
            }
        }
        fn intersect(&self, _: u32, ray: &Ray) -> Option<crate::shape::PrimHit> {
            let t = self.0.intersect(ray.o, ray.d, ray.tmax)?;
            Some(crate::shape::PrimHit { t, uv: Vec2::ZERO })
        }
        fn surface(
            &self,
            _: u32,
            ray: &Ray,
            hit: &crate::shape::PrimHit,
        ) -> crate::shape::SurfaceGeom {
            self.0.geom(ray, hit.t).0
        }
        fn area(&self) -> f32 {
            4.0 * crate::PI * self.0.radius * self.0.radius
        }
        fn sample_position(&self, _: Vec2) -> crate::shape::PositionSample {
            unreachable!("not an emitter")
        }
        fn sphere(&self) -> Option<crate::shape::SphereGeometry> {
            Some(self.0)
        }
    }

    /// `lanes_flat` holds for a scene of flat meshes whose hits read no uv, not with a sphere,
    /// a smooth mesh, or a flat one whose hits read uv.
    #[test]
    fn lanes_flat_only_for_flat_records() {
        assert!(flat_room(Vec3::ZERO).lanes_flat());
        let quad = |face_normals: bool| {
            let p = vec![
                Vec3::new(-1., -1., 0.),
                Vec3::new(1., -1., 0.),
                Vec3::new(1., 1., 0.5),
                Vec3::new(-1., 1., 0.),
            ];
            let t = vec![[0, 1, 2], [0, 2, 3]];
            Arc::new(Mesh::new(p, None, None, t, &Mat4::IDENTITY, face_normals, false).unwrap())
        };
        let ball = Arc::new(Ball(crate::shape::SphereGeometry::new(
            Vec3::Z,
            0.5,
            Frame::from_normal(Vec3::Z),
            false,
        )));
        let scene = |shapes: Vec<Arc<dyn crate::shape::Shape>>, reads_uv: bool| {
            let n = shapes.len();
            let shapes = shapes
                .into_iter()
                .map(|shape| ShapeDesc {
                    shape,
                    bsdf: Arc::new(Lambert(Rgb::ONE)),
                    emitter: None,
                })
                .collect();
            let mut scene = Scene::new(shapes, Vec::new());
            for i in 0..n {
                scene.set_reads_uv(i, reads_uv);
            }
            scene
        };
        assert!(scene(vec![quad(true), quad(true)], false).lanes_flat());
        assert!(!scene(vec![quad(true), ball], false).lanes_flat());
        assert!(!scene(vec![quad(true), quad(false)], false).lanes_flat());
        assert!(!scene(vec![quad(true)], true).lanes_flat());
    }
}
