//! `diffuse` (alias `lambert`): the ideal diffuse reflector, f = ρ/π (Lambert 1760).
//!
//! | parameter     | type            | default | meaning                  |
//! |---------------|-----------------|---------|--------------------------|
//! | `reflectance` | rgb/float/texture | 0.5   | albedo ρ                 |
//!
//! One-sided, as Mitsuba 3's: black when seen from below; wrap in `twosided` for both sides.
//! Sampling is cosine-weighted, so the sample weight is exactly ρ.
//!
//! ```xml
//! <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.2, 0.2"/></bsdf>
//! ```

use glam::{Vec2, Vec3};
use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, BsdfSample, ShadingPoint, ValuedSample};
use luz_core::props::{Props, Result};
use luz_core::sampling::{cosine_hemisphere_pdf, square_to_cosine_hemisphere};
use luz_core::texture::RgbParam;
use luz_core::{INV_PI, Rgb};
use std::sync::Arc;

pub struct Diffuse {
    pub reflectance: RgbParam,
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Bsdf>> {
    let reflectance = props.texture("reflectance", Vec3::splat(0.5))?;
    if !(reflectance.mean().min_element() >= 0.0) {
        return Err(props.error("reflectance", "must be non-negative"));
    }
    if reflectance.max() > 1.0 {
        props.warn("reflectance above 1 reflects more light than it receives");
    }
    Ok(Arc::new(Diffuse {
        reflectance: RgbParam::new(reflectance),
    }))
}

impl Bsdf for Diffuse {
    fn flags(&self) -> BsdfFlags {
        BsdfFlags::DIFFUSE_REFLECTION
    }

    fn lanes(&self) -> Option<luz_core::lanes::LaneBsdf> {
        let c = self.reflectance.constant_value()?;
        Some(luz_core::lanes::LaneBsdf { kernels: &stub::KERNELS, params: luz_core::lanes::rgb_params(c) })
    }

    fn eval(&self, _: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> Rgb {
        if wi.z > 0.0 && wo.z > 0.0 { self.reflectance.eval(sp.uv) * INV_PI } else { Rgb::ZERO }
    }

    fn pdf(&self, _: &BsdfContext, _: &ShadingPoint, wi: Vec3, wo: Vec3) -> f32 {
        if wi.z > 0.0 { cosine_hemisphere_pdf(wo) } else { 0.0 }
    }

    fn eval_pdf(&self, _: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        if !(wi.z > 0.0) {
            return (Rgb::ZERO, 0.0);
        }
        let f = if wo.z > 0.0 { self.reflectance.eval(sp.uv) * INV_PI } else { Rgb::ZERO };
        (f, cosine_hemisphere_pdf(wo))
    }

    fn sample(&self, _: &BsdfContext, sp: &ShadingPoint, wi: Vec3, _u1: f32, u2: Vec2) -> Option<BsdfSample> {
        if !(wi.z > 0.0) {
            return None;
        }
        sample_with(self.reflectance.eval(sp.uv), u2)
    }

    /// Both with one reflectance lookup.
    fn eval_pdf_sample(
        &self,
        _: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        wo: Vec3,
        _u1: f32,
        u2: Vec2,
    ) -> ((Rgb, f32), Option<BsdfSample>) {
        if !(wi.z > 0.0) {
            return ((Rgb::ZERO, 0.0), None);
        }
        let rho = self.reflectance.eval(sp.uv);
        (value_with(rho, wo), sample_with(rho, u2))
    }

    /// The sample and its value with one reflectance lookup.
    fn sample_valued(
        &self,
        _: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        _u1: f32,
        u2: Vec2,
    ) -> Option<ValuedSample> {
        if !(wi.z > 0.0) {
            return None;
        }
        let rho = self.reflectance.eval(sp.uv);
        sample_with(rho, u2).map(|s| (s, value_with(rho, s.wo)))
    }

    fn eval_pdf_sample_valued(
        &self,
        _: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        wo: Vec3,
        _u1: f32,
        u2: Vec2,
    ) -> ((Rgb, f32), Option<ValuedSample>) {
        if !(wi.z > 0.0) {
            return ((Rgb::ZERO, 0.0), None);
        }
        let rho = self.reflectance.eval(sp.uv);
        let s = sample_with(rho, u2).map(|s| (s, value_with(rho, s.wo)));
        (value_with(rho, wo), s)
    }
}

/// [`Bsdf::eval_pdf`] of the reflector of albedo `rho`, for wi above the surface.
#[inline(always)]
fn value_with(rho: Rgb, wo: Vec3) -> (Rgb, f32) {
    let f = if wo.z > 0.0 { rho * INV_PI } else { Rgb::ZERO };
    (f, cosine_hemisphere_pdf(wo))
}

/// A cosine-weighted sample of the reflector of albedo `rho`, for wi above the surface.
#[inline(always)]
fn sample_with(rho: Rgb, u2: Vec2) -> Option<BsdfSample> {
    let wo = square_to_cosine_hemisphere(u2);
    let pdf = cosine_hemisphere_pdf(wo);
    // Built only when kept (`then_some` built it first and copied it: ~7 instructions more).
    if pdf > 0.0 {
        Some(BsdfSample {
            wo,
            weight: rho,
            pdf,
            eta: 1.0,
            lobe: BsdfFlags::DIFFUSE_REFLECTION,
        })
    } else {
        None
    }
}

/// STUB kernels: scalar per lane.
mod stub {
    use super::*;
    use luz_core::lanes::*;
    pub static KERNELS: LaneKernels = LaneKernels { eval_pdf_sample, sample };

    fn put(out: &mut [BsdfSample; 8], valid: &mut u8, k: usize, s: Option<BsdfSample>) {
        if let Some(s) = s {
            out[k] = s;
            *valid |= 1 << k;
        }
    }
    fn pack(out: &[BsdfSample; 8], valid: u8) -> BsdfSample8 {
        BsdfSample8 {
            wo: V3x8::from_lanes(&out.map(|s| s.wo)),
            weight: V3x8::from_lanes(&out.map(|s| s.weight)),
            pdf: out.map(|s| s.pdf).into(),
            eta: out.map(|s| s.eta).into(),
            lobe: out.map(|s| s.lobe.0).into(),
            valid,
        }
    }
    fn rho(p: &Params8, k: usize) -> Rgb {
        Rgb::new(lane(p.0[0], k), lane(p.0[1], k), lane(p.0[2], k))
    }
    const NONE: BsdfSample = BsdfSample { wo: Vec3::ZERO, weight: Vec3::ZERO, pdf: 0.0, eta: 1.0, lobe: BsdfFlags::NONE };
    fn eval_pdf_sample(p: &Params8, wi: V3x8, wo: V3x8, _u1: f32x8, u2: (f32x8, f32x8), mask: u8) -> (Value8, BsdfSample8) {
        let mut out = [NONE; 8];
        let mut valid = 0;
        let mut f = [Vec3::ZERO; 8];
        let mut pdf = [0.0f32; 8];
        for k in lanes_of(mask) {
            if !(wi.lane(k).z > 0.0) {
                continue;
            }
            let r = rho(p, k);
            let (fk, pk) = value_with(r, wo.lane(k));
            f[k] = fk;
            pdf[k] = pk;
            put(&mut out, &mut valid, k, sample_with(r, Vec2::new(lane(u2.0, k), lane(u2.1, k))));
        }
        ((V3x8::from_lanes(&f), pdf.into()), pack(&out, valid))
    }
    fn sample(p: &Params8, wi: V3x8, _u1: f32x8, u2: (f32x8, f32x8), mask: u8) -> BsdfSample8 {
        let mut out = [NONE; 8];
        let mut valid = 0;
        for k in lanes_of(mask) {
            if !(wi.lane(k).z > 0.0) {
                continue;
            }
            put(&mut out, &mut valid, k, sample_with(rho(p, k), Vec2::new(lane(u2.0, k), lane(u2.1, k))));
        }
        pack(&out, valid)
    }
}
