//! A ray's hit on a surface, and the BSDF wrapper that owns the shading frame.
//!
//! Models see only local directions. This wrapper converts to and from the world, and keeps
//! shading normals honest (they are interpolated, so they disagree with the true surface):
//! - a direction towards the camera that the geometry puts above the surface is never below the
//!   shading horizon: the shading normal is tilted towards it just enough (no black pixels);
//! - a lobe is only used on the geometric side it claims: light from behind the geometric surface
//!   is never reflected, nor reflected light sent through it (no light leaks; pbrt-v3 §9.1).

use crate::Rgb;
use crate::bsdf::{Bsdf, BsdfContext, BsdfFlags, BsdfSample, ShadingPoint};
use crate::emitter::{Emitter, RefPoint};
use crate::geometry::{Frame, Ray, offset_origin, offset_origin_a};
use crate::shape::{FlatGeom, SurfaceGeom};
use glam::{Vec2, Vec3, Vec3A, Vec4};

/// A surface's BSDF with its flags, read once when the scene is built: `flags()` is a field,
/// not a virtual call at every vertex (and the spills of live registers around it). Every
/// other method goes to the model (`Deref`).
#[derive(Clone, Copy)]
pub struct BsdfRef<'a> {
    model: &'a dyn Bsdf,
    flags: BsdfFlags,
}

impl<'a> BsdfRef<'a> {
    /// `model` with its [`Bsdf::flags`] (which a model computes once: they never change).
    #[inline(always)]
    pub fn new(model: &'a dyn Bsdf, flags: BsdfFlags) -> Self {
        BsdfRef { model, flags }
    }
    /// `model`, asking it for its flags.
    pub fn of(model: &'a dyn Bsdf) -> Self {
        Self::new(model, model.flags())
    }
    /// [`Bsdf::flags`], without the call.
    #[inline(always)]
    pub fn flags(&self) -> BsdfFlags {
        self.flags
    }
}

impl<'a> std::ops::Deref for BsdfRef<'a> {
    type Target = dyn Bsdf + 'a;
    #[inline(always)]
    fn deref(&self) -> &Self::Target {
        self.model
    }
}

pub struct SurfaceInteraction<'a> {
    pub p: Vec3,
    /// Unit geometric normal.
    pub ng: Vec3,
    /// Shading frame (z = the possibly tilted shading normal).
    pub frame: Frame,
    pub uv: Vec2,
    /// Unit world direction towards the previous vertex.
    pub wi: Vec3,
    /// `wi` in the shading frame.
    pub wi_local: Vec3,
    /// `wi · ng`, computed once for the side tests of every BSDF query.
    pub(crate) wi_ng: f32,
    pub instance: u32,
    pub bsdf: BsdfRef<'a>,
    pub emitter: Option<&'a dyn Emitter>,
}

/// Smallest cosine kept between `wi` and the shading horizon after tilting the normal.
const MIN_SHADING_COS: f32 = 1e-3;

impl<'a> SurfaceInteraction<'a> {
    /// The interaction at `g` seen from `wi`, its shading normal tilted where `wi` is below its
    /// horizon. Inlined into `Scene::interaction_read`, its one caller in the render loop (a
    /// call there passed the geometry through memory; the flat triangles' path, which a bigger
    /// function slowed when this was tried before, is no longer in the same function).
    #[inline(always)]
    pub fn new(
        g: &SurfaceGeom,
        wi: Vec3,
        instance: u32,
        bsdf: BsdfRef<'a>,
        emitter: Option<&'a dyn Emitter>,
    ) -> Self {
        let wi_ng = wi.dot(g.ng);
        let side = if wi_ng >= 0.0 { 1.0 } else { -1.0 };
        let mut ns = g.ns;
        let c = side * wi.dot(ns);
        // Only where the shading normal makes wi more grazing than the surface itself does: a
        // flat surface seen at a grazing angle keeps its normal.
        let target = MIN_SHADING_COS.min(side * wi_ng);
        if c < target {
            // Rotate ns towards wi until wi sits just above its horizon on the geometric side.
            let tilted = (ns + side * (target - c) * wi).normalize_or_zero();
            ns = if tilted == Vec3::ZERO { g.ng } else { tilted };
        }
        let g = SurfaceGeom { ns, ..*g };
        Self::framed(&g, wi_ng, wi, instance, bsdf, emitter)
    }

    /// [`SurfaceInteraction::new`] for a surface whose shading normal is its geometric normal
    /// (`g.ns == g.ng`: a sphere), without the tilt test: with ns = ng,
    /// `wi · ns` is `wi · ng` (but for the sign of a zero), which never falls below the target
    /// `min(MIN_SHADING_COS, |wi · ng|)`, so `new` keeps the normal too — the same interaction,
    /// bit for bit. Inlined into the caller's analytic path.
    #[inline(always)]
    pub fn untilted(
        g: &SurfaceGeom,
        wi: Vec3,
        instance: u32,
        bsdf: BsdfRef<'a>,
        emitter: Option<&'a dyn Emitter>,
    ) -> Self {
        Self::framed(g, wi.dot(g.ng), wi, instance, bsdf, emitter)
    }

    /// The interaction with the shading frame of `g.ns` and `g.dpdu` (Gram–Schmidt).
    #[inline(always)]
    fn framed(
        g: &SurfaceGeom,
        wi_ng: f32,
        wi: Vec3,
        instance: u32,
        bsdf: BsdfRef<'a>,
        emitter: Option<&'a dyn Emitter>,
    ) -> Self {
        let frame = Frame::from_normal_tangent(g.ns, g.dpdu);
        SurfaceInteraction {
            p: g.p,
            ng: g.ng,
            frame,
            uv: g.uv,
            wi,
            wi_local: frame.to_local(wi),
            wi_ng,
            instance,
            bsdf,
            emitter,
        }
    }

    /// The interaction at a flat triangle's hit, whose shading frame is known (what
    /// [`SurfaceInteraction::new`] gives for its [`SurfaceGeom`], without building the frame).
    #[inline]
    pub fn flat(
        g: &FlatGeom,
        wi: Vec3,
        instance: u32,
        bsdf: BsdfRef<'a>,
        emitter: Option<&'a dyn Emitter>,
    ) -> Self {
        let local = g.frame.to_local(wi).extend(wi.dot(g.frame.n));
        Self::flat_local(g, wi, local, instance, bsdf, emitter)
    }

    /// [`SurfaceInteraction::flat`] with `wi` in the frame (`local`: its coordinates, then
    /// `wi · n`) computed by the caller.
    #[inline(always)]
    pub fn flat_local(
        g: &FlatGeom,
        wi: Vec3,
        local: Vec4,
        instance: u32,
        bsdf: BsdfRef<'a>,
        emitter: Option<&'a dyn Emitter>,
    ) -> Self {
        SurfaceInteraction {
            p: g.p,
            ng: g.frame.n,
            frame: g.frame,
            uv: g.uv,
            wi,
            wi_local: local.truncate(),
            wi_ng: local.w,
            instance,
            bsdf,
            emitter,
        }
    }

    #[inline]
    pub fn shading_point(&self) -> ShadingPoint {
        ShadingPoint { uv: self.uv }
    }

    #[inline]
    pub fn ref_point(&self) -> RefPoint {
        RefPoint {
            p: self.p,
            n: self.ng,
        }
    }

    #[inline]
    pub fn spawn_ray(&self, d: Vec3) -> Ray {
        Ray::new(offset_origin(self.p, self.ng, d), d)
    }

    /// Shadow ray towards `target` (with normal `target_n`, zero for points in space), stopping
    /// short of it.
    #[inline]
    pub fn spawn_ray_to(&self, target: Vec3, target_n: Vec3) -> Ray {
        spawn_ray_between(self.p, self.ng, target, target_n)
    }

    /// Emitted radiance towards `wi` if this surface is an emitter.
    #[inline]
    pub fn emitted(&self) -> Rgb {
        match self.emitter {
            Some(e) => e.eval_surface(self.ng, self.uv, self.wi),
            None => Rgb::ZERO,
        }
    }

    /// The shading and geometric normals agree on whether `wo` is a reflection or a transmission.
    #[inline]
    fn consistent(&self, wo_local: Vec3, wo: Vec3) -> bool {
        let geo = self.wi_ng * wo.dot(self.ng);
        let sh = self.wi_local.z * wo_local.z;
        geo * sh > 0.0
    }

    /// f(wi, wo) for a world direction `wo`, without the cosine.
    #[inline]
    pub fn bsdf_eval(&self, ctx: &BsdfContext, wo: Vec3) -> Rgb {
        let wo_l = self.frame.to_local(wo);
        if !self.consistent(wo_l, wo) {
            return Rgb::ZERO;
        }
        self.bsdf
            .eval(ctx, &self.shading_point(), self.wi_local, wo_l)
    }

    /// `(bsdf_eval, bsdf_pdf)` for the same `wo`, with one frame change and one model call.
    #[inline]
    pub fn bsdf_eval_pdf(&self, ctx: &BsdfContext, wo: Vec3) -> (Rgb, f32) {
        let wo_l = self.frame.to_local(wo);
        if !self.consistent(wo_l, wo) {
            return (Rgb::ZERO, 0.0);
        }
        self.bsdf
            .eval_pdf(ctx, &self.shading_point(), self.wi_local, wo_l)
    }

    #[inline]
    pub fn bsdf_pdf(&self, ctx: &BsdfContext, wo: Vec3) -> f32 {
        let wo_l = self.frame.to_local(wo);
        if !self.consistent(wo_l, wo) {
            return 0.0;
        }
        self.bsdf
            .pdf(ctx, &self.shading_point(), self.wi_local, wo_l)
    }

    /// Samples the BSDF; the returned `wo` is in world space.
    #[inline]
    pub fn bsdf_sample(&self, ctx: &BsdfContext, u1: f32, u2: Vec2) -> Option<BsdfSample> {
        self.sample_to_world(self.bsdf_sample_local(ctx, u1, u2)?)
    }

    /// |cos| between `wo` and the shading normal.
    #[inline]
    pub fn abs_cos(&self, wo: Vec3) -> f32 {
        wo.dot(self.frame.n).abs()
    }

    /// `bsdf_eval_pdf(wo)` for next-event estimation's direction `wo` and the model's sample
    /// for `u1`, `u2` in one model call ([`Bsdf::eval_pdf_sample`]), with the same frame change
    /// and side test, so the same value bit for bit. The sample is still the model's, in the
    /// shading frame: [`SurfaceInteraction::sample_to_world`] makes it `bsdf_sample`'s result.
    /// (The integrator traces the shadow ray in between: the model's result waits in memory,
    /// where a world sample would be spilled across the ray query.)
    #[inline]
    pub fn bsdf_eval_pdf_sample_local(
        &self,
        ctx: &BsdfContext,
        wo: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> ((Rgb, f32), Option<BsdfSample>) {
        let wo_l = self.frame.to_local(wo);
        let sp = self.shading_point();
        if !self.consistent(wo_l, wo) {
            return (
                (Rgb::ZERO, 0.0),
                self.bsdf.sample(ctx, &sp, self.wi_local, u1, u2),
            );
        }
        self.bsdf
            .eval_pdf_sample(ctx, &sp, self.wi_local, wo_l, u1, u2)
    }

    /// The model's sample for `u1`, `u2`, in the shading frame (see
    /// [`SurfaceInteraction::bsdf_eval_pdf_sample_local`]).
    #[inline]
    pub fn bsdf_sample_local(&self, ctx: &BsdfContext, u1: f32, u2: Vec2) -> Option<BsdfSample> {
        self.bsdf
            .sample(ctx, &self.shading_point(), self.wi_local, u1, u2)
    }

    /// A model's sample in the shading frame checked and turned to the world as `bsdf_sample`
    /// does: `bsdf_sample`'s result.
    #[inline]
    pub fn sample_to_world(&self, s: BsdfSample) -> Option<BsdfSample> {
        // (A sample with `wo.z == 0` is refused too: the side test below finds wi_local.z · 0,
        // never > 0.)
        if !(s.pdf > 0.0) || !crate::simd_math::all_finite(s.weight) {
            return None;
        }
        // The frame is orthonormal, so a unit local direction stays unit (to a few ulps).
        let wo = self.frame.to_world(s.wo);
        if !self.consistent(s.wo, wo) {
            return None;
        }
        Some(BsdfSample { wo, ..s })
    }
}

/// A segment from `p` (geometric normal `n`, zero for points in space) to `target`, offset at
/// both ends so that neither surface occludes it. Inlined: a shadow ray's set-up is most of its
/// cost on small scenes, and the call passed the ray back through memory.
/// Computed in `Vec3A`: the same arithmetic lane by lane (so the same bits as in `Vec3`), one
/// instruction per vector operation instead of an xy pair and a z scalar.
#[inline]
pub fn spawn_ray_between(p: Vec3, n: Vec3, target: Vec3, target_n: Vec3) -> Ray {
    segment(p, n, target, target_n)
}

/// [`spawn_ray_between`] for two points in space (no normals: no offsets), always inlined: its
/// tests then vanish (volpath's equiangular shadow rays, from a point in a medium to a point
/// light, called it out of line).
#[inline(always)]
pub fn spawn_ray_between_points(p: Vec3, target: Vec3) -> Ray {
    segment(p, Vec3::ZERO, target, Vec3::ZERO)
}

/// [`spawn_ray_between`]'s body.
#[inline(always)]
fn segment(p: Vec3, n: Vec3, target: Vec3, target_n: Vec3) -> Ray {
    let (p, n, target, target_n) = (
        Vec3A::from(p),
        Vec3A::from(n),
        Vec3A::from(target),
        Vec3A::from(target_n),
    );
    let d0 = target - p;
    let o = if n == Vec3A::ZERO {
        p
    } else {
        offset_origin_a(p, n, d0)
    };
    let end = if target_n == Vec3A::ZERO {
        target
    } else {
        offset_origin_a(target, target_n, -d0)
    };
    let d = end - o;
    let dist = d.length();
    Ray {
        o: o.into(),
        d: (d / dist).into(),
        tmax: dist * (1.0 - 1e-5),
    }
}
