//! `mask`: an opacity mask over a nested BSDF (Mitsuba 3's `mask`): cut-out leaves, fences.
//!
//! | parameter  | type              | default  | meaning                                          |
//! |------------|-------------------|----------|--------------------------------------------------|
//! | `opacity`  | float/rgb/texture | 0.5      | α, clamped to [0, 1]: 1 opaque, 0 fully transparent |
//! | (nested)   | one `<bsdf>`      | required | the opaque part's model                          |
//!
//! α is read per shading point with `Texture::eval_1`, as Mitsuba's `eval_1` (an `<rgb>` gives
//! the mean of its channels, a bitmap its luminance).
//!
//! The surface is the nested model with weight α plus a pass-through with weight 1 − α:
//! - `eval` = α·f, `pdf` = α·p (the pass-through is a delta and has neither);
//! - `sample`: with probability α the nested model is sampled (`u1` rescaled), keeping its
//!   weight, with pdf α·p; otherwise the ray continues unchanged: wo = −wi, weight 1, pdf 1 − α,
//!   lobe [`BsdfFlags::NULL`] (from either side);
//! - flags: the nested ones plus `NULL`.
//!
//! All as Mitsuba 3.9.1 (checked with its `eval`, `pdf` and `sample`, scalar_rgb). The
//! integrators see no `mask`, only flags and samples:
//! - `path` (as Mitsuba's `path`): the pass-through is an ordinary delta event: it counts one
//!   towards `max_depth` and Russian roulette, emission reached through it has MIS weight 1, and
//!   next-event estimation runs at the mask for its nested lobes; shadow rays are blocked by a
//!   masked surface whatever its opacity (Mitsuba's `path` tests occlusion with `ray_test`).
//!   Light reaches a point behind a mask only through BSDF sampling: unbiased, noisier.
//! - `volpath`: luz's treats the mask like any non-null surface, as `path` does (shadow rays
//!   stop at it, a pass-through counts one depth). Mitsuba's `volpath` instead scales shadow
//!   rays by 1 − α (`eval_null_transmission`) and does not count pass-throughs towards
//!   `max_depth`; the expectation is the same without a depth limit.
//!
//! ```xml
//! <bsdf type="mask">
//!     <texture type="bitmap" name="opacity"><string name="filename" value="leaf_mask.png"/></texture>
//!     <bsdf type="twosided"><bsdf type="diffuse"/></bsdf>
//! </bsdf>
//! ```

use glam::{Vec2, Vec3};
use luz_core::Rgb;
use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, BsdfSample, ShadingPoint};
use luz_core::props::{Error, Props, Result};
use luz_core::texture::{ConstantTexture, Texture};
use std::sync::Arc;

pub struct Mask {
    opacity: Arc<dyn Texture>,
    nested: Arc<dyn Bsdf>,
    /// The nested model's flags and `NULL`, computed once (a chain of wrappers then answers
    /// `flags()` in O(1), not by walking the chain on every call).
    flags: BsdfFlags,
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Bsdf>> {
    let opacity = props
        .texture_opt("opacity")?
        .unwrap_or_else(|| Arc::new(ConstantTexture(Rgb::splat(0.5))));
    let mut children = props.bsdfs();
    if children.len() != 1 {
        return Err(Error::at(
            &props.pos,
            format!(
                "{} needs exactly one nested BSDF, found {}",
                props.element(),
                children.len()
            ),
        ));
    }
    let nested = children.pop().expect("one").2;
    Ok(Arc::new(Mask::new(opacity, nested)))
}

/// Largest f32 below 1, so that a rescaled `u1` stays in [0, 1).
const ONE_MINUS_EPS: f32 = 1.0 - f32::EPSILON / 2.0;

impl Mask {
    pub fn new(opacity: Arc<dyn Texture>, nested: Arc<dyn Bsdf>) -> Self {
        let flags = nested.flags() | BsdfFlags::NULL;
        Mask {
            opacity,
            nested,
            flags,
        }
    }

    /// α at the shading point, clamped to [0, 1] (a NaN texel counts as 0).
    fn opacity_at(&self, sp: &ShadingPoint) -> f32 {
        let a = self.opacity.eval_1(sp.uv);
        if a > 0.0 { a.min(1.0) } else { 0.0 }
    }
}

/// The nested model's sample `s` as a sample of the mask of opacity `a`.
fn opaque_sample(a: f32, s: BsdfSample) -> Option<BsdfSample> {
    let pdf = a * s.pdf;
    (pdf > 0.0).then_some(BsdfSample { pdf, ..s })
}

/// The transparent part's sample: straight through.
fn pass_through(a: f32, wi: Vec3) -> BsdfSample {
    BsdfSample {
        wo: -wi,
        weight: Rgb::ONE,
        pdf: 1.0 - a,
        eta: 1.0,
        lobe: BsdfFlags::NULL,
    }
}

impl Bsdf for Mask {
    fn flags(&self) -> BsdfFlags {
        self.flags
    }

    fn eval(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> Rgb {
        let a = self.opacity_at(sp);
        if a > 0.0 {
            a * self.nested.eval(ctx, sp, wi, wo)
        } else {
            Rgb::ZERO
        }
    }

    fn pdf(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> f32 {
        let a = self.opacity_at(sp);
        if a > 0.0 {
            a * self.nested.pdf(ctx, sp, wi, wo)
        } else {
            0.0
        }
    }

    /// `(eval, pdf)` with one opacity lookup and the nested model's own `eval_pdf`: the bits
    /// of [`Bsdf::eval`] and [`Bsdf::pdf`].
    fn eval_pdf(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        let a = self.opacity_at(sp);
        if a > 0.0 {
            let (f, p) = self.nested.eval_pdf(ctx, sp, wi, wo);
            (a * f, a * p)
        } else {
            (Rgb::ZERO, 0.0)
        }
    }

    fn sample(
        &self,
        ctx: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> Option<BsdfSample> {
        let a = self.opacity_at(sp);
        if u1 < a {
            let s = self.nested.sample(ctx, sp, wi, (u1 / a).min(ONE_MINUS_EPS), u2)?;
            return opaque_sample(a, s);
        }
        Some(pass_through(a, wi))
    }

    /// Both with one opacity lookup (and one nested call where the opaque part is sampled).
    fn eval_pdf_sample(
        &self,
        ctx: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        wo: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> ((Rgb, f32), Option<BsdfSample>) {
        let a = self.opacity_at(sp);
        let scaled = |(f, p): (Rgb, f32)| (a * f, a * p);
        if u1 < a {
            let (value, s) =
                self.nested
                    .eval_pdf_sample(ctx, sp, wi, wo, (u1 / a).min(ONE_MINUS_EPS), u2);
            return (scaled(value), s.and_then(|s| opaque_sample(a, s)));
        }
        let value = if a > 0.0 {
            scaled(self.nested.eval_pdf(ctx, sp, wi, wo))
        } else {
            (Rgb::ZERO, 0.0)
        };
        (value, Some(pass_through(a, wi)))
    }

    fn null_transmission(&self, sp: &ShadingPoint) -> Rgb {
        let a = self.opacity_at(sp);
        (1.0 - a) * Rgb::ONE + a * self.nested.null_transmission(sp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::phong::testkit::{build, diffuse};
    use luz_core::props::Value;


    const CTX: BsdfContext = BsdfContext {
        mode: luz_core::bsdf::TransportMode::Radiance,
    };

    fn rel(a: f32, b: f32) -> f32 {
        (a - b).abs() / b.abs().max(1e-12)
    }

    #[test]
    fn eval_pdf_and_samples_equal_mitsuba() {
        // Mitsuba 3.9.1 scalar_rgb: mask(opacity 0.3, diffuse 0.8), wi ∝ (0.3, −0.2, 0.9),
        // wo ∝ (−0.4, 0.1, 0.6): eval (with cos θo) 0.0629615, pdf 0.0787018; sample with
        // u2 = (0.3, 0.7): u1 < 0.3 gives the diffuse sample (pdf 0.08752075, weight 0.8), u1 ≥ 0.3
        // the pass-through wo = −wi (pdf 0.7, weight 1, Null, η 1).
        let m = build(
            "mask",
            vec![("opacity", Value::Float(0.3))],
            vec![diffuse(0.8)],
        )
        .unwrap();
        let wi = Vec3::new(0.3, -0.2, 0.9).normalize();
        let wo = Vec3::new(-0.4, 0.1, 0.6).normalize();
        let sp = ShadingPoint::default();
        assert!(rel(m.eval(&CTX, &sp, wi, wo).x * wo.z, 0.0629615) < 1e-4);
        assert!(rel(m.pdf(&CTX, &sp, wi, wo), 0.078_701_8) < 1e-4);
        let u2 = Vec2::new(0.3, 0.7);
        for u1 in [0.1, 0.29] {
            let s = m.sample(&CTX, &sp, wi, u1, u2).unwrap();
            assert_eq!(s.lobe, BsdfFlags::DIFFUSE_REFLECTION);
            assert!(rel(s.pdf, 0.087_520_75) < 1e-3, "{}", s.pdf);
            assert!(rel(s.weight.x, 0.8) < 1e-5);
            // The weight is eval·cos/pdf of the mask as a whole.
            let f = m.eval(&CTX, &sp, wi, s.wo);
            assert!(rel(s.weight.x, f.x * s.wo.z / m.pdf(&CTX, &sp, wi, s.wo)) < 1e-5);
        }
        for u1 in [0.31, 0.9, ONE_MINUS_EPS] {
            let s = m.sample(&CTX, &sp, wi, u1, u2).unwrap();
            assert_eq!(s.lobe, BsdfFlags::NULL);
            assert!(s.lobe.is_delta());
            assert_eq!(s.wo, -wi);
            assert_eq!(s.weight, Rgb::ONE);
            assert!(rel(s.pdf, 0.7) < 1e-6);
            assert_eq!(s.eta, 1.0);
        }
        // From below the one-sided diffuse answers nothing, the pass-through still works
        // (Mitsuba: eval 0, u1 = 0.1 no sample, u1 = 0.9 wo = −wi with pdf 0.7).
        assert_eq!(m.eval(&CTX, &sp, -wi, -wo), Rgb::ZERO);
        assert!(m.sample(&CTX, &sp, -wi, 0.1, u2).is_none());
        let s = m.sample(&CTX, &sp, -wi, 0.9, u2).unwrap();
        assert_eq!((s.wo, s.lobe), (wi, BsdfFlags::NULL));
    }

    #[test]
    fn opacity_defaults_to_half_and_reads_rgb_as_its_mean() {
        let m = build("mask", vec![], vec![diffuse(1.0)]).unwrap();
        let sp = ShadingPoint::default();
        let f = m.eval(&CTX, &sp, Vec3::Z, Vec3::Z).x;
        assert!(rel(f, 0.5 * luz_core::INV_PI) < 1e-6);
        // Mitsuba 3.9.1: opacity rgb (0.2, 0.5, 0.8) over diffuse 0.8 evaluates 0.104936 at the
        // directions above (cos θo included): α = 0.5.
        let m = build(
            "mask",
            vec![("opacity", Value::Rgb(Vec3::new(0.2, 0.5, 0.8)))],
            vec![diffuse(0.8)],
        )
        .unwrap();
        let wi = Vec3::new(0.3, -0.2, 0.9).normalize();
        let wo = Vec3::new(-0.4, 0.1, 0.6).normalize();
        assert!(rel(m.eval(&CTX, &sp, wi, wo).x * wo.z, 0.104936) < 1e-4);
    }

    #[test]
    fn extreme_opacities() {
        let sp = ShadingPoint::default();
        let wi = Vec3::new(0.1, 0.2, 0.7).normalize();
        // Opaque: never passes through, identical to the nested model.
        let d = diffuse(0.6);
        let m = Mask::new(Arc::new(ConstantTexture(Rgb::splat(1.0))), d.clone());
        for k in 0..100 {
            let u1 = k as f32 / 100.0;
            let s = m.sample(&CTX, &sp, wi, u1, Vec2::new(0.4, 0.6)).unwrap();
            assert_eq!(s.lobe, BsdfFlags::DIFFUSE_REFLECTION);
            assert_eq!(s.pdf, d.pdf(&CTX, &sp, wi, s.wo));
        }
        // Clear (and beyond, clamped): always passes, with probability 1.
        for a in [0.0, -2.0] {
            let m = Mask::new(Arc::new(ConstantTexture(Rgb::splat(a))), d.clone());
            for u1 in [0.0, 0.5, ONE_MINUS_EPS] {
                let s = m.sample(&CTX, &sp, wi, u1, Vec2::splat(0.5)).unwrap();
                assert_eq!((s.lobe, s.pdf, s.weight), (BsdfFlags::NULL, 1.0, Rgb::ONE));
            }
            assert_eq!(m.eval(&CTX, &sp, wi, Vec3::Z), Rgb::ZERO);
            assert_eq!(m.pdf(&CTX, &sp, wi, Vec3::Z), 0.0);
        }
        let m = Mask::new(Arc::new(ConstantTexture(Rgb::splat(3.0))), d.clone());
        assert_eq!(
            m.eval(&CTX, &sp, wi, Vec3::Z),
            d.eval(&CTX, &sp, wi, Vec3::Z)
        );
    }

    #[test]
    fn flags_add_null_and_the_model_is_required() {
        let m = build("mask", vec![], vec![diffuse(0.5)]).unwrap();
        assert_eq!(m.flags(), BsdfFlags::DIFFUSE_REFLECTION | BsdfFlags::NULL);
        assert!(m.flags().has_smooth());
        assert!(m.flags().intersects(BsdfFlags::TRANSMISSION));
        let e = build("mask", vec![], vec![]).err().expect("no model");
        assert!(e.to_string().contains("exactly one nested"), "{e}");
        let e = build("mask", vec![], vec![diffuse(0.5), diffuse(0.5)])
            .err()
            .expect("two models");
        assert!(e.to_string().contains("found 2"), "{e}");
        let e = build(
            "mask",
            vec![("alpha", Value::Float(0.5))],
            vec![diffuse(0.5)],
        )
        .err()
        .expect("unknown parameter");
        assert!(e.to_string().contains("alpha"), "{e}");
    }

    #[test]
    fn albedo_is_opacity_times_nested_plus_pass_through() {
        // The mean sample weight splits into α·ρ reflected and 1 − α passed (both exact here:
        // the diffuse weight is ρ, the pass-through 1).
        let m = build(
            "mask",
            vec![("opacity", Value::Float(0.35))],
            vec![diffuse(0.6)],
        )
        .unwrap();
        let sp = ShadingPoint::default();
        let wi = Vec3::new(0.5, 0.0, 0.5).normalize();
        let n = 50_000;
        let mut rng = luz_core::rng::Sampler::new(3, 9);
        let (mut refl, mut pass) = (0.0f64, 0.0f64);
        for _ in 0..n {
            let s = m
                .sample(&CTX, &sp, wi, rng.next_1d(), rng.next_2d())
                .unwrap();
            if s.lobe == BsdfFlags::NULL {
                pass += s.weight.x as f64;
            } else {
                refl += s.weight.x as f64;
            }
        }
        let (refl, pass) = (refl / n as f64, pass / n as f64);
        // Binomial noise of the choice: σ ≤ 0.5/√n per fraction; 4σ bounds.
        let tol = 4.0 * 0.5 / (n as f64).sqrt();
        assert!((refl - 0.35 * 0.6).abs() < tol * 0.6, "{refl}");
        assert!((pass - 0.65).abs() < tol, "{pass}");
    }
}
