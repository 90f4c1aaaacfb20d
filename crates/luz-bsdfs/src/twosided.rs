//! `twosided`: makes a one-sided model respond on both sides (Mitsuba 3's `twosided`).
//!
//! One nested BSDF is used on both sides; two nested BSDFs give the front and the back. Seen from
//! below, the directions are mirrored through the surface before the nested model sees them.
//!
//! ```xml
//! <bsdf type="twosided"><bsdf type="diffuse"/></bsdf>
//! ```

use glam::{Vec2, Vec3};
use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, BsdfSample, ShadingPoint};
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
