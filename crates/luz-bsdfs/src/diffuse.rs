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
use luz_core::lanes::{
    BsdfSample8, LaneBsdf, LaneKernels, Mask, Params8, Rgb8, V3x8, Value8, cosine_hemisphere_pdf8,
    f32x8, mask_of, rgb_params, square_to_cosine_hemisphere8, u32x8,
};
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

    /// A constant reflectance in `params[0..3]`; none for a texture.
    fn lanes(&self) -> Option<LaneBsdf> {
        self.reflectance.constant_value().map(|rho| LaneBsdf {
            kernels: &LANE_KERNELS,
            params: rgb_params(rho),
        })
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

/// The kernels of a constant reflectance (`params[0..3]`).
pub(crate) static LANE_KERNELS: LaneKernels = LaneKernels {
    eval_pdf_sample: eval_pdf_sample_kernel,
    sample: sample_kernel,
};

/// [`Diffuse::eval_pdf_sample`] lane by lane.
fn eval_pdf_sample_kernel(p: &Params8, wi: V3x8, wo: V3x8, _u1: f32x8, u2: (f32x8, f32x8), mask: Mask) -> (Value8, BsdfSample8) {
    let lit = wi.z.simd_gt(f32x8::ZERO);
    let rho = rho8(p);
    (value8(rho, lit, wo.z), sample8(rho, u2, mask & mask_of(lit)))
}

/// [`Diffuse::sample`] lane by lane.
fn sample_kernel(p: &Params8, wi: V3x8, _u1: f32x8, u2: (f32x8, f32x8), mask: Mask) -> BsdfSample8 {
    sample8(rho8(p), u2, mask & mask_of(wi.z.simd_gt(f32x8::ZERO)))
}

/// The reflectance of each lane's [`LaneBsdf::params`].
#[inline(always)]
pub(crate) fn rho8(p: &Params8) -> Rgb8 {
    V3x8::new(p.0[0], p.0[1], p.0[2])
}

/// [`value_with`] lane by lane where `lit` (wi above the surface) is set, zero elsewhere (the
/// scalar methods' zero for wi below); `wo_z` is wo's z.
#[inline(always)]
pub(crate) fn value8(rho: Rgb8, lit: f32x8, wo_z: f32x8) -> Value8 {
    // `cosine_hemisphere_pdf` is nonzero where wo.z > 0, as f: one mask for both.
    // A comparison mask m's lanes are all ones or all zeros: `m & x` is x where m holds, +0
    // elsewhere.
    let above = lit & wo_z.simd_gt(f32x8::ZERO);
    let f = rho * f32x8::splat(INV_PI);
    let f = V3x8::new(above & f.x, above & f.y, above & f.z);
    (f, above & (wo_z * f32x8::splat(INV_PI)))
}

/// [`sample_with`] lane by lane: `valid` is `lit`, the lanes of wi above the surface, less
/// those whose sample has no density.
#[inline(always)]
pub(crate) fn sample8(rho: Rgb8, u2: (f32x8, f32x8), lit: Mask) -> BsdfSample8 {
    let wo = square_to_cosine_hemisphere8(u2);
    let pdf = cosine_hemisphere_pdf8(wo.z);
    BsdfSample8 {
        wo,
        weight: rho,
        pdf,
        eta: f32x8::ONE,
        lobe: u32x8::splat(BsdfFlags::DIFFUSE_REFLECTION.0),
        valid: lit & mask_of(pdf.simd_gt(f32x8::ZERO)),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use luz_core::lanes::{LANES, lane};
    use luz_core::rng::Sampler;
    use luz_core::sampling::square_to_uniform_sphere;
    use luz_core::texture::Texture;

    /// Reflectances for the tests: colours, grey, black, white, and a signed zero and a tiny one.
    pub(crate) const REFLECTANCES: [Rgb; 5] = [
        Rgb::new(0.8, 0.2, 0.2),
        Rgb::splat(0.5),
        Rgb::ZERO,
        Rgb::ONE,
        Rgb::new(-0.0, 0.33, 1e-30),
    ];

    pub(crate) fn diffuse(rho: Rgb) -> Arc<dyn Bsdf> {
        Arc::new(Diffuse {
            reflectance: RgbParam::constant(rho),
        })
    }

    /// A random direction on either side, a z of ±0 one time in four each side of it.
    fn direction(s: &mut Sampler) -> Vec3 {
        let mut v = square_to_uniform_sphere(s.next_2d());
        match (s.next_1d() * 8.0) as u32 {
            0 => v.z = 0.0,
            1 => v.z = -0.0,
            _ => {}
        }
        v
    }

    /// A sample number, the ends of [0, 1) and the centre one time in four.
    fn unit(s: &mut Sampler) -> f32 {
        match (s.next_1d() * 16.0) as u32 {
            0 => 0.0,
            1 => 0.5,
            2 => 1.0 - f32::EPSILON / 2.0,
            3 => 0.25,
            _ => s.next_1d(),
        }
    }

    fn bits(v: Vec3) -> [u32; 3] {
        v.to_array().map(f32::to_bits)
    }

    /// A lane's sample against the scalar one (`None`: the lane is not valid), every field.
    fn same_sample(s8: &BsdfSample8, k: usize, s: Option<BsdfSample>, what: &str) {
        assert_eq!(s8.valid >> k & 1 == 1, s.is_some(), "{what}: valid");
        if let Some(s) = s {
            assert_eq!(bits(s8.wo.lane(k)), bits(s.wo), "{what}: wo");
            assert_eq!(bits(s8.weight.lane(k)), bits(s.weight), "{what}: weight");
            assert_eq!(lane(s8.pdf, k).to_bits(), s.pdf.to_bits(), "{what}: pdf");
            assert_eq!(lane(s8.eta, k).to_bits(), s.eta.to_bits(), "{what}: eta");
            assert_eq!(s8.lobe.to_array()[k], s.lobe.0, "{what}: lobe");
        }
    }

    /// `bsdf`'s lane kernels against its scalar `eval_pdf_sample` and `sample`, bit for bit in
    /// every field of every lane of random masks, over 16 000 random (wi, wo, u1, u2).
    pub(crate) fn check_lanes(bsdf: &dyn Bsdf, seed: u64) {
        let lb = bsdf.lanes().expect("a lane form");
        let (ctx, sp) = (BsdfContext::default(), ShadingPoint::default());
        let mut params = Params8::default();
        for k in 0..LANES {
            params.set_lane(k, lb.params);
        }
        let mut s = Sampler::new(seed, 1);
        for _ in 0..2000 {
            let wi: [Vec3; LANES] = std::array::from_fn(|_| direction(&mut s));
            let wo: [Vec3; LANES] = std::array::from_fn(|_| direction(&mut s));
            let u1: [f32; LANES] = std::array::from_fn(|_| unit(&mut s));
            let u2: [Vec2; LANES] = std::array::from_fn(|_| Vec2::new(unit(&mut s), unit(&mut s)));
            let mask = (s.next_1d() * 256.0) as Mask;
            let (wi8, wo8) = (V3x8::from_lanes(&wi), V3x8::from_lanes(&wo));
            let u2_8 = (
                f32x8::from(u2.map(|u| u.x)),
                f32x8::from(u2.map(|u| u.y)),
            );
            let u1_8 = f32x8::from(u1);
            let ((f8, pdf8), es8) = (lb.kernels.eval_pdf_sample)(&params, wi8, wo8, u1_8, u2_8, mask);
            let s8 = (lb.kernels.sample)(&params, wi8, u1_8, u2_8, mask);
            assert_eq!(es8.valid & !mask, 0, "valid outside the mask");
            assert_eq!(s8.valid & !mask, 0, "valid outside the mask");
            for k in luz_core::lanes::lanes_of(mask) {
                let what = format!("wi {} wo {} u1 {} u2 {}", wi[k], wo[k], u1[k], u2[k]);
                let ((f, pdf), es) = bsdf.eval_pdf_sample(&ctx, &sp, wi[k], wo[k], u1[k], u2[k]);
                assert_eq!(bits(f8.lane(k)), bits(f), "{what}: f");
                assert_eq!(lane(pdf8, k).to_bits(), pdf.to_bits(), "{what}: pdf");
                same_sample(&es8, k, es, &format!("{what}, eval_pdf_sample"));
                let ss = bsdf.sample(&ctx, &sp, wi[k], u1[k], u2[k]);
                same_sample(&s8, k, ss, &format!("{what}, sample"));
            }
        }
    }

    #[test]
    fn lane_kernels_match_the_scalar_model_bit_for_bit() {
        for (i, rho) in REFLECTANCES.into_iter().enumerate() {
            check_lanes(&*diffuse(rho), i as u64);
        }
    }

    struct Ramp;

    impl Texture for Ramp {
        fn eval(&self, uv: Vec2) -> Rgb {
            Rgb::splat(uv.x)
        }
        fn eval_1(&self, uv: Vec2) -> f32 {
            uv.x
        }
        fn mean(&self) -> Rgb {
            Rgb::splat(0.5)
        }
        fn max(&self) -> f32 {
            1.0
        }
    }

    #[test]
    fn a_textured_reflectance_has_no_lane_form() {
        let textured = Diffuse {
            reflectance: RgbParam::new(Arc::new(Ramp)),
        };
        assert!(textured.lanes().is_none());
        let lb = diffuse(Rgb::new(0.1, 0.2, 0.3)).lanes().expect("constant");
        assert_eq!(lb.params, [0.1, 0.2, 0.3, 0.0]);
    }
}
