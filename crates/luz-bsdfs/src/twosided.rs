//! `twosided`: makes a one-sided model respond on both sides (Mitsuba 3's `twosided`).
//!
//! One nested BSDF is used on both sides; two nested BSDFs give the front and the back. Seen from
//! below, the directions are mirrored through the surface before the nested model sees them.
//!
//! ```xml
//! <bsdf type="twosided"><bsdf type="diffuse"/></bsdf>
//! ```

use glam::{Vec2, Vec3};
use crate::diffuse;
use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, BsdfSample, ShadingPoint};
use luz_core::lanes::{BsdfSample8, LaneBsdf, LaneKernels, Mask, Params8, V3x8, Value8, f32x8, mask_of};
use luz_core::props::{Error, Props, Result};
use luz_core::Rgb;
use std::sync::Arc;

pub struct TwoSided {
    front: Arc<dyn Bsdf>,
    back: Arc<dyn Bsdf>,
    /// Both sides' flags, computed once: asking the sides on every call would visit a chain of
    /// n twosided wrappers sharing one `Arc` for both sides 2^n times.
    flags: BsdfFlags,
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Bsdf>> {
    let mut children = props.bsdfs();
    let (front, back) = match children.len() {
        1 => {
            let b = children.pop().expect("one").2;
            (b.clone(), b)
        }
        2 => {
            let back = children.pop().expect("two").2;
            (children.pop().expect("two").2, back)
        }
        n => {
            return Err(Error::at(&props.pos, format!("{} needs one or two nested BSDFs, found {n}", props.element())));
        }
    };
    let (ff, bf) = (front.flags(), back.flags());
    if ff.intersects(BsdfFlags::TRANSMISSION) || bf.intersects(BsdfFlags::TRANSMISSION) {
        return Err(Error::at(&props.pos, "twosided cannot wrap a BSDF that transmits light"));
    }
    let flags = ff | bf | BsdfFlags::TWO_SIDED;
    Ok(Arc::new(TwoSided { front, back, flags }))
}

fn flip(v: Vec3) -> Vec3 {
    Vec3::new(v.x, v.y, -v.z)
}

impl Bsdf for TwoSided {
    fn flags(&self) -> BsdfFlags {
        self.flags
    }

    /// Both sides one constant diffuse reflectance (the parameters hold one colour): the
    /// diffuse kernels seen from the side wi is on.
    fn lanes(&self) -> Option<LaneBsdf> {
        let (front, back) = (self.front.lanes()?, self.back.lanes()?);
        let same = std::ptr::eq(front.kernels, &diffuse::LANE_KERNELS)
            && std::ptr::eq(back.kernels, front.kernels)
            && front.params.map(f32::to_bits) == back.params.map(f32::to_bits);
        same.then_some(LaneBsdf {
            kernels: &DIFFUSE_LANE_KERNELS,
            params: front.params,
        })
    }

    fn eval(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> Rgb {
        if wi.z >= 0.0 { self.front.eval(ctx, sp, wi, wo) } else { self.back.eval(ctx, sp, flip(wi), flip(wo)) }
    }

    fn pdf(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> f32 {
        if wi.z >= 0.0 { self.front.pdf(ctx, sp, wi, wo) } else { self.back.pdf(ctx, sp, flip(wi), flip(wo)) }
    }

    fn eval_pdf(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        if wi.z >= 0.0 { self.front.eval_pdf(ctx, sp, wi, wo) } else { self.back.eval_pdf(ctx, sp, flip(wi), flip(wo)) }
    }

    fn sample(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, u1: f32, u2: Vec2) -> Option<BsdfSample> {
        if wi.z >= 0.0 {
            self.front.sample(ctx, sp, wi, u1, u2)
        } else {
            let s = self.back.sample(ctx, sp, flip(wi), u1, u2)?;
            Some(BsdfSample { wo: flip(s.wo), ..s })
        }
    }

    fn eval_pdf_sample(
        &self,
        ctx: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        wo: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> ((Rgb, f32), Option<BsdfSample>) {
        if wi.z >= 0.0 {
            self.front.eval_pdf_sample(ctx, sp, wi, wo, u1, u2)
        } else {
            let (value, s) = self.back.eval_pdf_sample(ctx, sp, flip(wi), flip(wo), u1, u2);
            (value, s.map(|s| BsdfSample { wo: flip(s.wo), ..s }))
        }
    }
}

/// [`TwoSided`] of one constant diffuse reflectance lane by lane: where wi.z < 0 the diffuse
/// kernels see wi and wo mirrored (only their z matter), and the sample's wo is mirrored back.
static DIFFUSE_LANE_KERNELS: LaneKernels = LaneKernels {
    eval_pdf_sample: diffuse_eval_pdf_sample_kernel,
    sample: diffuse_sample_kernel,
};

fn diffuse_eval_pdf_sample_kernel(p: &Params8, wi: V3x8, wo: V3x8, _u1: f32x8, u2: (f32x8, f32x8), mask: Mask) -> (Value8, BsdfSample8) {
    let (front, lit) = sides8(wi.z);
    let value = diffuse::value8(diffuse::rho8(p), lit, flip8(front, wo.z));
    (value, diffuse_sample8(p, front, lit, u2, mask))
}

fn diffuse_sample_kernel(p: &Params8, wi: V3x8, _u1: f32x8, u2: (f32x8, f32x8), mask: Mask) -> BsdfSample8 {
    let (front, lit) = sides8(wi.z);
    diffuse_sample8(p, front, lit, u2, mask)
}

/// The lanes where the front is used (wi.z ≥ 0), and those where the side's model sees wi
/// above its surface.
#[inline(always)]
fn sides8(wi_z: f32x8) -> (f32x8, f32x8) {
    let front = wi_z.simd_ge(f32x8::ZERO);
    (front, flip8(front, wi_z).simd_gt(f32x8::ZERO))
}

/// The diffuse sample on the side of wi, its wo mirrored back outside `front`.
#[inline(always)]
fn diffuse_sample8(p: &Params8, front: f32x8, lit: f32x8, u2: (f32x8, f32x8), mask: Mask) -> BsdfSample8 {
    let mut s = diffuse::sample8(diffuse::rho8(p), u2, mask & mask_of(lit));
    s.wo.z = flip8(front, s.wo.z);
    s
}

/// [`flip`]'s z lane by lane outside `front`.
#[inline(always)]
fn flip8(front: f32x8, z: f32x8) -> f32x8 {
    front.select(z, -z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diffuse::tests::{REFLECTANCES, check_lanes, diffuse};
    use luz_core::Rgb;

    fn twosided(front: Arc<dyn Bsdf>, back: Arc<dyn Bsdf>) -> TwoSided {
        let flags = front.flags() | back.flags() | BsdfFlags::TWO_SIDED;
        TwoSided { front, back, flags }
    }

    #[test]
    fn diffuse_lane_kernels_match_the_scalar_model_bit_for_bit() {
        for (i, rho) in REFLECTANCES.into_iter().enumerate() {
            let d = diffuse(rho);
            // One nested model for both sides, and two equal ones.
            check_lanes(&twosided(d.clone(), d), 100 + i as u64);
            check_lanes(&twosided(diffuse(rho), diffuse(rho)), 200 + i as u64);
        }
    }

    #[test]
    fn only_one_diffuse_reflectance_on_both_sides_has_a_lane_form() {
        let (a, b) = (diffuse(Rgb::splat(0.5)), diffuse(Rgb::new(0.5, 0.5, 0.25)));
        assert!(twosided(a.clone(), b.clone()).lanes().is_none());
        // A twosided model nested in another has lane kernels, but not diffuse ones.
        let inner: Arc<dyn Bsdf> = Arc::new(twosided(a.clone(), a.clone()));
        assert!(inner.lanes().is_some());
        assert!(twosided(inner.clone(), inner).lanes().is_none());
    }
}
