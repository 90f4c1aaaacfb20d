//! Emitter sampling in lanes: [`Scene::sample_emitter`] for eight reference points at once.
//!
//! A lane whose pick is an area light on a [`Parallelogram`] of constant radiance, and whose
//! reference point is not [`Parallelogram::worth_spherical`], is sampled by the lanes' kernel
//! (`Light8::sample_area`: `DiffuseSurface::sample_direction`'s area branch, operation for
//! operation); every other lane (the spherical-rectangle branch, any other emitter) by the
//! scalar call, so every lane has the scalar bits whatever the scene. With several emitters
//! the lanes pick theirs in lanes and the kernel reads each lane's light, selected over the
//! emitters picked: one kernel run however many lights the lanes picked.

use super::*;
use crate::emitter::{DiffuseSurface, EmitterSample, RefPoint};
use crate::scene::{BELOW_ONE, Scene};
use crate::shape::Parallelogram;
use glam::Vec2;

/// Eight emitter samples: lane k holds the fields of `scene.sample_emitter(r_k, u_k)` where
/// its bit is set in `valid` (the scalar call returned Some); other lanes unspecified.
#[derive(Clone, Copy, Debug, Default)]
pub struct EmitterSample8 {
    pub d: V3x8,
    pub dist: f32x8,
    pub p: V3x8,
    pub n: V3x8,
    pub pdf: f32x8,
    pub weight: Rgb8,
    pub valid: Mask,
}

impl EmitterSample8 {
    /// The lanes of `m` set to `sample(k)`, lane k's scalar sample (`None`: lane k not valid).
    /// Through the fields' arrays, each written once (and inlined, so that the fields stay in
    /// registers: as a call, `self` was copied to the caller's result, +76 instructions).
    #[inline(always)]
    fn set_lanes(&mut self, m: Mask, sample: impl Fn(usize) -> Option<EmitterSample>) {
        let v3 = |v: V3x8| [v.x, v.y, v.z].map(f32x8::to_array);
        let ([dx, dy, dz], [px, py, pz]) = (v3(self.d), v3(self.p));
        let ([nx, ny, nz], [wx, wy, wz]) = (v3(self.n), v3(self.weight));
        let mut c = [
            dx,
            dy,
            dz,
            self.dist.to_array(),
            px,
            py,
            pz,
            nx,
            ny,
            nz,
            self.pdf.to_array(),
            wx,
            wy,
            wz,
        ];
        for k in lanes_of(m) {
            let Some(s) = sample(k) else {
                self.valid &= !(1 << k);
                continue;
            };
            let values = [
                s.d.x, s.d.y, s.d.z, s.dist, s.p.x, s.p.y, s.p.z, s.n.x, s.n.y, s.n.z, s.pdf,
                s.weight.x, s.weight.y, s.weight.z,
            ];
            for (c, v) in c.iter_mut().zip(values) {
                c[k] = v;
            }
            self.valid |= 1 << k;
        }
        let [dx, dy, dz, dist, px, py, pz, nx, ny, nz, pdf, wx, wy, wz] = c.map(f32x8::from);
        (self.d, self.dist, self.p) = (V3x8::new(dx, dy, dz), dist, V3x8::new(px, py, pz));
        (self.n, self.pdf, self.weight) = (V3x8::new(nx, ny, nz), pdf, V3x8::new(wx, wy, wz));
    }

    /// `sample_emitter`'s last step: the pdf times the pick's probability and the weight
    /// divided by it (none with one emitter: x · 1 and x / 1 are x), then valid only where the
    /// weight is finite and the pdf positive.
    #[inline(always)]
    fn scale(&mut self, pmf: Option<f32x8>) {
        if let Some(pmf) = pmf {
            self.pdf *= pmf;
            self.weight = V3x8::new(
                self.weight.x / pmf,
                self.weight.y / pmf,
                self.weight.z / pmf,
            );
        }
        let w = self.weight;
        let ok = finite(w.x) & finite(w.y) & finite(w.z) & self.pdf.simd_gt(0.0);
        self.valid &= mask_of(ok);
    }
}

/// Lanes that are neither infinite nor NaN (`f32::is_finite`).
#[inline(always)]
fn finite(x: f32x8) -> f32x8 {
    x.abs().simd_lt(f32::INFINITY)
}

/// `x.clamp(0.0, BELOW_ONE)` lane by lane (f32's clamp: NaN and −0 kept).
#[inline(always)]
fn clamp_below_one(x: f32x8) -> f32x8 {
    let x = x.simd_lt(0.0).select(f32x8::ZERO, x);
    x.simd_gt(BELOW_ONE).select(f32x8::splat(BELOW_ONE), x)
}

/// The emitter as the lanes' kernel samples it: its parallelogram and constant radiance.
#[inline(always)]
fn flat_light(s: &DiffuseSurface) -> Option<(&Parallelogram, Rgb)> {
    Some((s.flat()?, s.radiance.constant_value()?))
}

/// Area lights on parallelograms of constant radiance, one per lane (the same in every lane
/// with one emitter): what [`Parallelogram::worth_spherical`] and area sampling read.
#[derive(Clone, Copy)]
struct Light8 {
    corner: V3x8,
    e1: V3x8,
    e3: V3x8,
    n: V3x8,
    inv_area: f32x8,
    z: V3x8,
    centre: V3x8,
    len_xy: f32x8,
    /// Set where the parallelogram is rectangular (a comparison mask).
    rectangular: f32x8,
    radiance: Rgb8,
}

impl Light8 {
    /// `f` with `radiance` in every lane.
    #[inline(always)]
    fn splat((f, radiance): (&Parallelogram, Rgb)) -> Light8 {
        let rectangular = if f.rectangular { u32::MAX } else { 0 };
        Light8 {
            corner: V3x8::splat(f.corner),
            e1: V3x8::splat(f.e1),
            e3: V3x8::splat(f.e3),
            n: V3x8::splat(f.n),
            inv_area: f32x8::splat(f.inv_area),
            z: V3x8::splat(f.z),
            centre: V3x8::splat(f.centre),
            len_xy: f32x8::splat(f.len_xy),
            rectangular: f32x8::from_bits(u32x8::splat(rectangular)),
            radiance: V3x8::splat(radiance),
        }
    }

    /// `o`'s lights where `m` is set, these elsewhere.
    #[inline(always)]
    fn select(self, m: f32x8, o: Light8) -> Light8 {
        let v = |a: V3x8, b: V3x8| V3x8::select(m, b, a);
        Light8 {
            corner: v(self.corner, o.corner),
            e1: v(self.e1, o.e1),
            e3: v(self.e3, o.e3),
            n: v(self.n, o.n),
            inv_area: m.select(o.inv_area, self.inv_area),
            z: v(self.z, o.z),
            centre: v(self.centre, o.centre),
            len_xy: m.select(o.len_xy, self.len_xy),
            rectangular: m.select(o.rectangular, self.rectangular),
            radiance: v(self.radiance, o.radiance),
        }
    }

    /// The lanes whose reference point `o` is [`Parallelogram::worth_spherical`].
    #[inline(always)]
    fn spherical(&self, o: V3x8) -> Mask {
        let to_c = self.centre - o;
        let d2 = to_c.length_squared();
        let approx = self.len_xy * self.z.dot(to_c).abs() / (d2 * d2.sqrt());
        mask_of(self.rectangular & approx.simd_gt(crate::shape::CHEAP_SOLID_ANGLE))
    }

    /// `DiffuseSurface::sample_direction` by area sampling (`Parallelogram::sample_area`, then
    /// the surface's tests and weight) seen from `r` with `(ux, uy)`, in every lane; `valid`
    /// the lanes where it returns Some. The selection's scaling is [`EmitterSample8::scale`]'s.
    #[inline(always)]
    fn sample_area(&self, r: V3x8, ux: f32x8, uy: f32x8) -> EmitterSample8 {
        // `Parallelogram::sample_position`.
        let p = self.corner + ux * self.e1 + uy * self.e3;
        let n = self.n;
        // `DirectionSample::from_area` (`solid_angle_density`).
        let to = p - r;
        let dist2 = to.length_squared();
        let dist = dist2.sqrt();
        let cos = (n.dot(to) / dist).abs();
        let pdf = self.inv_area * dist2 / cos;
        let d = V3x8::new(to.x / dist, to.y / dist, to.z / dist);
        // Its tests (dist2 > 0, cos > 0, a finite pdf), then `sample_direction`'s (dist > 0,
        // which dist2 > 0 implies; n·d < 0 or NaN; pdf > 0): a finite positive pdf is
        // 0 < pdf < ∞.
        let ok =
            dist2.simd_gt(0.0) & cos.simd_gt(0.0) & pdf.simd_gt(0.0) & pdf.simd_lt(f32::INFINITY);
        let valid = mask_of(ok) & !mask_of(n.dot(d).simd_ge(0.0));
        let l = self.radiance;
        EmitterSample8 {
            d,
            dist,
            p,
            n,
            pdf,
            weight: V3x8::new(l.x / pdf, l.y / pdf, l.z / pdf),
            valid,
        }
    }
}

/// Up to this many emitters, [`Scene::sample_emitter8`] picks in lanes (a compare per emitter);
/// with more, lane by lane (the selection's search).
const LANE_PICKS: usize = 16;

impl Scene {
    /// True when every emitter of the scene is a `DiffuseSurface` (area light) on a shape with
    /// a `Parallelogram` (SurfaceSampler::Flat) and a constant radiance, so that
    /// `sample_emitter8` serves every lane in lanes but those that see the light by its
    /// spherical rectangle (its samples are never delta, `dist` always finite). True also for
    /// a scene without emitters (where no lane is valid).
    pub fn lanes_emitters(&self) -> bool {
        self.selection
            .surfaces
            .iter()
            .all(|s| s.as_ref().and_then(flat_light).is_some())
    }

    /// `scene.sample_emitter(&RefPoint { p: p_k, n: n_k }, Vec2::new(ux_k, uy_k))` for each lane
    /// k in `mask`, bit for bit: in lanes where the pick is an area light on a parallelogram
    /// of constant radiance sampled by area, by the scalar call elsewhere (exact for any
    /// scene, fast for those of [`Scene::lanes_emitters`]). `valid` has no lane outside `mask`;
    /// `n` is read only by the lanes left to the scalar call (area sampling ignores it).
    pub fn sample_emitter8(
        &self,
        p: V3x8,
        n: V3x8,
        u: (f32x8, f32x8),
        mask: Mask,
    ) -> EmitterSample8 {
        let (mut out, scalar) = if let Some(single) = &self.selection.single {
            // One emitter of probability 1: `sample_emitter_picked`'s clamp, no scaling.
            match single.as_ref().and_then(flat_light) {
                Some(light) => {
                    let light = Light8::splat(light);
                    let near = light.spherical(p) & mask;
                    let mut s = light.sample_area(p, clamp_below_one(u.0), u.1);
                    s.valid &= mask & !near;
                    s.scale(None);
                    (s, near)
                }
                None => (EmitterSample8::default(), mask),
            }
        } else if self.emitters.is_empty() {
            return EmitterSample8::default();
        } else {
            self.sample_picked8(p, u, mask)
        };
        if scalar != 0 {
            let (p, n, ux, uy) = (p.to_lanes(), n.to_lanes(), u.0.to_array(), u.1.to_array());
            out.set_lanes(scalar, |k| {
                self.sample_emitter_lane(p[k], n[k], ux[k], uy[k])
            });
        }
        out
    }

    /// The scalar call for one lane (a call: rare, and its inlined copy spilled the lanes).
    #[inline(never)]
    fn sample_emitter_lane(&self, p: Vec3, n: Vec3, ux: f32, uy: f32) -> Option<EmitterSample> {
        self.sample_emitter(&RefPoint { p, n }, Vec2::new(ux, uy))
    }

    /// [`Scene::sample_emitter8`] with several emitters: each lane's pick
    /// (`EmitterSelection::sample_reuse`), its light and interval selected over the emitters
    /// picked, then the kernel once. Also the lanes left to the scalar call.
    fn sample_picked8(&self, p: V3x8, u: (f32x8, f32x8), mask: Mask) -> (EmitterSample8, Mask) {
        let sel = &self.selection;
        // `EmitterSelection::sample`: the number of cdf entries ≤ u, at most n − 1, is the
        // number among the first n − 1 (the cdf never decreases); the entry before interval
        // j's is its `lo`.
        let pick = if sel.intervals.len() <= LANE_PICKS {
            sel.intervals[1..]
                .iter()
                .fold(u32x8::ZERO, |i, iv| i - u.0.simd_ge(iv.lo).to_bits())
        } else {
            let ux = u.0.to_array();
            u32x8::from(std::array::from_fn::<u32, LANES, _>(|k| {
                sel.sample(ux[k]) as u32
            }))
        };
        let picks = pick.to_array();
        // Over the emitters picked: the interval's lower end, width and probability, and the
        // light (the first one picked in every lane, then each other one in its lanes).
        let (mut lo, mut width, mut pmf) = (f32x8::ZERO, f32x8::ONE, f32x8::ONE);
        let mut light: Option<Light8> = None;
        let (mut todo, mut scalar) = (mask, 0);
        while todo != 0 {
            let i = picks[todo.trailing_zeros() as usize];
            let same_f = f32x8::from_bits(pick.simd_eq(u32x8::splat(i)));
            let same = mask_of(same_f) & todo;
            todo &= !same;
            let iv = sel.intervals[i as usize];
            lo = same_f.select(f32x8::splat(iv.lo), lo);
            width = same_f.select(f32x8::splat(iv.width), width);
            pmf = same_f.select(f32x8::splat(iv.pmf), pmf);
            match sel.surfaces[i as usize].as_ref().and_then(flat_light) {
                Some(l) => {
                    let l = Light8::splat(l);
                    light = Some(light.map_or(l, |light| light.select(same_f, l)));
                }
                None => scalar |= same,
            }
        }
        let Some(light) = light else {
            return (EmitterSample8::default(), scalar);
        };
        // `sample_reuse`'s position in the interval; a pick of probability zero is not valid
        // (the scalar call's `None`).
        let x = width.simd_gt(0.0).select((u.0 - lo) / width, f32x8::ZERO);
        let lanes = mask & !scalar & mask_of(pmf.simd_gt(0.0));
        let near = light.spherical(p) & lanes;
        let mut out = light.sample_area(p, clamp_below_one(x), u.1);
        out.valid &= lanes & !near;
        out.scale(Some(pmf));
        (out, scalar | near)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::emitter::{Emitter, EmitterFlags, EmitterHit};
    use crate::geometry::{Aabb, Frame, Ray};
    use crate::group::tests::Black;
    use crate::rng::Sampler;
    use crate::scene::ShapeDesc;
    use crate::shape::{
        DirectionSample, PositionSample, PrimHit, Shape, SphereGeometry, SphereLight, SurfaceGeom,
    };
    use crate::texture::{RgbParam, Texture};
    use std::sync::Arc;

    /// A parallelogram as a shape (no hits: only its samples matter). Its spherical samples
    /// (`sample_direction_near`) are its own and unlike its area samples, so that a lane that
    /// took the wrong branch shows.
    struct Quad(Parallelogram);

    /// The parallelogram at `corner` with edges `e1`, `e3` (as `Rectangle::new` makes it).
    fn quad(corner: Vec3, e1: Vec3, e3: Vec3) -> Arc<Quad> {
        let (lx, ly) = (e1.length(), e3.length());
        let (ex, ey) = (e1 / lx, e3 / ly);
        Arc::new(Quad(Parallelogram {
            corner,
            e1,
            e3,
            n: e1.cross(e3).normalize(),
            inv_area: 1.0 / e1.cross(e3).length(),
            z: ex.cross(ey),
            centre: corner + 0.5 * (e1 + e3),
            len_xy: lx * ly,
            rectangular: ex.dot(ey).abs() < 1e-5,
        }))
    }

    impl Shape for Quad {
        fn prim_count(&self) -> u32 {
            1
        }
        fn prim_bounds(&self, _: u32) -> Aabb {
            let Parallelogram { corner, e1, e3, .. } = self.0;
            Aabb::from_points(&[corner, corner + e1, corner + e3, corner + e1 + e3])
        }
        fn intersect(&self, _: u32, _: &Ray) -> Option<PrimHit> {
            None
        }
        fn surface(&self, _: u32, _: &Ray, _: &PrimHit) -> SurfaceGeom {
            unreachable!("a quad is never hit")
        }
        fn area(&self) -> f32 {
            1.0 / self.0.inv_area
        }
        fn sample_position(&self, u: Vec2) -> PositionSample {
            self.0.sample_position(u)
        }
        fn parallelogram(&self) -> Option<Parallelogram> {
            Some(self.0)
        }
        fn sample_direction_near(&self, r: &Vec3, u: Vec2) -> Option<DirectionSample> {
            let s = self.0.sample_position(Vec2::new(u.y, u.x));
            Some(DirectionSample::new(*r, s.p, s.n, s.uv, 0.75))
        }
    }

    /// A sphere as a shape, sampled as a [`SphereLight`].
    struct Ball(SphereLight);

    impl Shape for Ball {
        fn prim_count(&self) -> u32 {
            1
        }
        fn prim_bounds(&self, _: u32) -> Aabb {
            let g = self.0.g;
            Aabb::from_points(&[
                g.center - Vec3::splat(g.radius),
                g.center + Vec3::splat(g.radius),
            ])
        }
        fn intersect(&self, _: u32, _: &Ray) -> Option<PrimHit> {
            None
        }
        fn surface(&self, _: u32, _: &Ray, _: &PrimHit) -> SurfaceGeom {
            unreachable!("a ball is never hit")
        }
        fn area(&self) -> f32 {
            4.0 * crate::PI * self.0.g.radius * self.0.g.radius
        }
        fn sample_position(&self, u: Vec2) -> PositionSample {
            self.0.sample_position(u)
        }
        fn sphere_light(&self) -> Option<SphereLight> {
            Some(self.0)
        }
    }

    /// An area light (as `luz-emitters`' `area`).
    struct Area(DiffuseSurface);

    impl Emitter for Area {
        fn flags(&self) -> EmitterFlags {
            EmitterFlags::SURFACE
        }
        fn sample_direction(&self, r: &RefPoint, u: Vec2) -> Option<EmitterSample> {
            self.0.sample_direction(r, u)
        }
        fn pdf_direction(&self, r: &RefPoint, hit: &EmitterHit) -> f32 {
            self.0.pdf_direction(r, hit)
        }
        fn diffuse_surface(&self) -> Option<DiffuseSurface> {
            Some(self.0.clone())
        }
        fn power(&self) -> Option<f32> {
            let l = crate::luminance(self.0.radiance.eval(Vec2::splat(0.5)));
            Some(crate::PI * self.0.shape.area() * l)
        }
    }

    /// A point light (`Some` position) or, without one, an environment that never samples.
    struct Other(Option<Vec3>);

    impl Emitter for Other {
        fn flags(&self) -> EmitterFlags {
            match self.0 {
                Some(_) => EmitterFlags::DELTA_POSITION,
                None => EmitterFlags::INFINITE,
            }
        }
        fn sample_direction(&self, r: &RefPoint, _: Vec2) -> Option<EmitterSample> {
            let p = self.0?;
            let to = p - r.p;
            let dist = to.length();
            Some(EmitterSample {
                d: to / dist,
                dist,
                p,
                n: Vec3::ZERO,
                pdf: 1.0,
                delta: true,
                weight: Rgb::splat(3.0) / (dist * dist),
            })
        }
        fn pdf_direction(&self, _: &RefPoint, _: &EmitterHit) -> f32 {
            0.0
        }
        fn power(&self) -> Option<f32> {
            Some(2.0)
        }
    }

    /// A radiance that varies over the surface.
    struct Ramp;

    impl Texture for Ramp {
        fn eval(&self, uv: Vec2) -> Rgb {
            Rgb::new(uv.x, uv.y, 1.0)
        }
        fn eval_1(&self, uv: Vec2) -> f32 {
            uv.x
        }
        fn mean(&self) -> Rgb {
            Rgb::new(0.5, 0.5, 1.0)
        }
        fn max(&self) -> f32 {
            1.0
        }
    }

    fn light(shape: Arc<dyn Shape>, radiance: RgbParam) -> ShapeDesc {
        ShapeDesc {
            emitter: Some(Box::new(Area(DiffuseSurface::new(shape.clone(), radiance)))),
            shape,
            bsdf: Arc::new(Black),
        }
    }

    fn constant(r: f32, g: f32, b: f32) -> RgbParam {
        RgbParam::constant(Rgb::new(r, g, b))
    }

    /// A ceiling light facing down (−y), 0.5 × 0.5 at y = 1.
    fn ceiling() -> ShapeDesc {
        let q = quad(
            Vec3::new(-0.25, 1.0, -0.25),
            Vec3::new(0.5, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 0.5),
        );
        light(q, constant(17.0, 12.0, 4.0))
    }

    /// Three lights of different sizes, radiances and orientations, one of them sheared (never
    /// sampled by solid angle).
    fn several() -> Vec<ShapeDesc> {
        let wall = quad(
            Vec3::new(1.0, -0.5, -1.0),
            Vec3::new(0.0, 0.0, 2.0),
            Vec3::new(0.0, 1.5, 0.0),
        );
        let sheared = quad(
            Vec3::new(-1.5, -1.0, 0.5),
            Vec3::new(0.3, 0.0, 0.1),
            Vec3::new(0.1, 0.0, -0.2),
        );
        vec![
            ceiling(),
            light(wall, constant(0.5, 0.75, 1.0)),
            light(sheared, constant(40.0, 40.0, 40.0)),
        ]
    }

    /// A sample coordinate: uniform, or one of the ends (0, just below 1, and 1).
    fn coordinate(s: &mut Sampler) -> f32 {
        match (s.next_1d() * 10.0) as u32 {
            0 => 0.0,
            1 => BELOW_ONE,
            2 => 1.0,
            _ => s.next_1d(),
        }
    }

    /// How many lanes [`check`] compared: all, valid ones, and valid ones by solid angle.
    #[derive(Debug, Default)]
    struct Counts {
        lanes: usize,
        valid: usize,
        spherical: usize,
    }

    /// `sample_emitter8` against `sample_emitter`, lane by lane and bit for bit, at `calls` × 8
    /// reference points in [−2, 2]³ (a quarter of them with a zero normal) under random masks.
    fn check(scene: &Scene, seed: u64, calls: usize) -> Counts {
        let bits = |v: Vec3| v.to_array().map(f32::to_bits);
        let mut s = Sampler::new(seed, 1);
        let mut c = Counts::default();
        for call in 0..calls {
            let mut point = || Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * 4.0 - 2.0;
            let p: [Vec3; LANES] = std::array::from_fn(|_| point());
            let n: [Vec3; LANES] = std::array::from_fn(|k| match k % 4 {
                0 => Vec3::ZERO,
                _ => (point() + Vec3::splat(1e-3)).normalize(),
            });
            let ux: [f32; LANES] = std::array::from_fn(|_| coordinate(&mut s));
            let uy: [f32; LANES] = std::array::from_fn(|_| coordinate(&mut s));
            let mask = match call % 4 {
                0 => ALL,
                _ => (s.next_1d() * 256.0) as Mask,
            };
            let u = (f32x8::from(ux), f32x8::from(uy));
            let got = scene.sample_emitter8(V3x8::from_lanes(&p), V3x8::from_lanes(&n), u, mask);
            assert_eq!(got.valid & !mask, 0, "valid lanes outside the mask");
            for k in lanes_of(mask) {
                let r = RefPoint { p: p[k], n: n[k] };
                let uk = Vec2::new(ux[k], uy[k]);
                let want = scene.sample_emitter(&r, uk);
                let valid = got.valid >> k & 1 == 1;
                assert_eq!(
                    valid,
                    want.is_some(),
                    "lane {k} of call {call}: {r:?} {want:?}"
                );
                c.lanes += 1;
                let (Some(w), Some((i, _))) = (want, scene.sample_emitter_indexed(&r, uk)) else {
                    continue;
                };
                c.valid += 1;
                let near = scene.selection.surfaces[i as usize]
                    .as_ref()
                    .and_then(|s| s.flat())
                    .is_some_and(|f| f.worth_spherical(r.p));
                c.spherical += near as usize;
                let what = format!("lane {k} of call {call}: {r:?} {w:?}");
                assert_eq!(bits(got.d.lane(k)), bits(w.d), "d, {what}");
                assert_eq!(
                    lane(got.dist, k).to_bits(),
                    w.dist.to_bits(),
                    "dist, {what}"
                );
                assert_eq!(bits(got.p.lane(k)), bits(w.p), "p, {what}");
                assert_eq!(bits(got.n.lane(k)), bits(w.n), "n, {what}");
                assert_eq!(lane(got.pdf, k).to_bits(), w.pdf.to_bits(), "pdf, {what}");
                assert_eq!(bits(got.weight.lane(k)), bits(w.weight), "weight, {what}");
            }
        }
        c
    }

    /// Enough lanes compared, some of them not valid (behind a light), some valid by area and
    /// some by solid angle.
    fn assert_mixed(c: &Counts) {
        assert!(c.lanes >= 10_000, "{c:?}");
        assert!(
            c.valid > c.lanes / 10 && c.valid < c.lanes * 9 / 10,
            "{c:?}"
        );
        assert!(c.spherical > 100 && c.spherical < c.valid / 2, "{c:?}");
    }

    #[test]
    fn one_rectangle_light_in_lanes_is_the_scalar_sample() {
        let scene = Scene::new(vec![ceiling()], Vec::new());
        assert!(scene.selection.single.is_some());
        assert!(scene.lanes_emitters());
        assert_mixed(&check(&scene, 1, 2500));
    }

    #[test]
    fn several_rectangle_lights_in_lanes_are_the_scalar_samples() {
        let mut scene = Scene::new(several(), Vec::new());
        assert!(scene.selection.single.is_none());
        assert!(scene.lanes_emitters());
        assert_mixed(&check(&scene, 2, 2500));
        scene.set_uniform_emitter_selection(true);
        assert!(scene.lanes_emitters());
        assert_mixed(&check(&scene, 3, 2500));
    }

    /// More lights than the lanes pick among (`LANE_PICKS`): each lane's pick by the search.
    #[test]
    fn many_rectangle_lights_in_lanes_are_the_scalar_samples() {
        let shapes: Vec<ShapeDesc> = (0..LANE_PICKS + 4)
            .map(|j| {
                let (a, s) = (j as f32 * 0.7, 0.1 + 0.05 * (j % 5) as f32);
                let centre = Vec3::new(1.5 * a.cos(), 0.3 * (j % 3) as f32 - 0.3, 1.5 * a.sin());
                let (e1, e3) = (Vec3::new(-a.sin(), 0.0, a.cos()) * s, Vec3::Y * s * 1.5);
                let l = 1.0 + (j % 4) as f32 * 3.0;
                light(
                    quad(centre - 0.5 * (e1 + e3), e1, e3),
                    constant(l, 2.0, 1.0),
                )
            })
            .collect();
        let scene = Scene::new(shapes, Vec::new());
        assert!(scene.lanes_emitters() && scene.selection.intervals.len() > LANE_PICKS);
        assert_mixed(&check(&scene, 10, 2500));
    }

    /// Near a light of huge radiance (and near its corner, far from its centre: sampled by
    /// area) the weight overflows, and the scalar call returns `None`: so do the lanes (one
    /// light, and two, whose infinite power makes the pick uniform).
    #[test]
    fn overflowing_weights_are_not_valid_in_lanes() {
        let huge = || {
            let q = quad(Vec3::new(-2.0, 1.0, -2.0), Vec3::X * 20.0, Vec3::Z * 20.0);
            light(q, constant(1e38, 1.0, 1.0))
        };
        let overflows = |scene: &Scene| {
            let r = RefPoint {
                p: Vec3::new(-1.9, 0.95, -1.9),
                n: Vec3::Y,
            };
            scene.sample_emitter(&r, Vec2::splat(1e-3)).is_none()
        };
        let one = Scene::new(vec![huge()], Vec::new());
        assert!(one.lanes_emitters() && overflows(&one));
        assert!(check(&one, 8, 1500).valid > 1000);
        let two = Scene::new(vec![huge(), ceiling()], Vec::new());
        assert!(two.lanes_emitters() && overflows(&two));
        assert!(check(&two, 9, 1500).valid > 1000);
    }

    /// Where the lanes' kernel serves no lane or some lanes only (other emitters, a textured
    /// radiance, no emitter), every lane is still the scalar call's.
    #[test]
    fn other_emitters_in_lanes_are_the_scalar_samples() {
        let mut shapes = several();
        shapes.push(light(
            quad(Vec3::new(0.0, -1.0, 0.0), Vec3::X, Vec3::Z),
            RgbParam::new(Arc::new(Ramp)),
        ));
        let standalone: Vec<Box<dyn Emitter>> = vec![
            Box::new(Other(Some(Vec3::new(0.5, 1.5, 0.5)))),
            Box::new(Other(None)),
        ];
        let mixed = Scene::new(shapes, standalone);
        assert!(!mixed.lanes_emitters());
        let c = check(&mixed, 4, 1500);
        assert!(c.valid > 1000 && c.spherical > 100, "{c:?}");
        let point = Scene::new(Vec::new(), vec![Box::new(Other(Some(Vec3::ONE)))]);
        assert!(point.selection.single.is_some() && !point.lanes_emitters());
        assert!(check(&point, 5, 200).valid > 1000);
        let sphere = Scene::new(vec![light(ball(), constant(1.0, 1.0, 1.0))], Vec::new());
        assert!(!sphere.lanes_emitters());
        assert!(check(&sphere, 6, 200).valid > 100);
        let none = Scene::new(Vec::new(), Vec::new());
        assert!(none.lanes_emitters());
        assert_eq!(check(&none, 7, 200).valid, 0);
    }

    fn ball() -> Arc<Ball> {
        let g = SphereGeometry::new(
            Vec3::new(0.0, 0.5, 0.0),
            0.3,
            Frame::from_normal(Vec3::Z),
            false,
        );
        Arc::new(Ball(SphereLight::new(g)))
    }

    #[test]
    fn lanes_emitters_only_for_rectangles_of_constant_radiance() {
        let lanes = |shapes: Vec<ShapeDesc>, standalone: Vec<Box<dyn Emitter>>| {
            Scene::new(shapes, standalone).lanes_emitters()
        };
        assert!(lanes(vec![ceiling()], Vec::new()));
        assert!(lanes(several(), Vec::new()));
        let point: Box<dyn Emitter> = Box::new(Other(Some(Vec3::ONE)));
        assert!(!lanes(vec![ceiling()], vec![point]));
        let environment: Box<dyn Emitter> = Box::new(Other(None));
        assert!(!lanes(vec![ceiling()], vec![environment]));
        let sphere = light(ball(), constant(1.0, 1.0, 1.0));
        assert!(!lanes(vec![ceiling(), sphere], Vec::new()));
        let sphere = light(ball(), constant(1.0, 1.0, 1.0));
        assert!(!lanes(vec![sphere], Vec::new()));
        let textured = light(
            quad(Vec3::ZERO, Vec3::X, Vec3::Z),
            RgbParam::new(Arc::new(Ramp)),
        );
        assert!(!lanes(vec![textured], Vec::new()));
    }
}
