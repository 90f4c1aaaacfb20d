//! `blendbsdf`: a linear blend of two BSDFs (Mitsuba 3's `blendbsdf`).
//!
//! | parameter  | type          | default  | meaning                                                    |
//! |------------|---------------|----------|------------------------------------------------------------|
//! | `weight`   | float/texture | required | w, clamped to [0, 1]: 0 gives the first nested BSDF, 1 the second |
//! | (nested)   | two `<bsdf>`  | required | the first and the second model, in file order (inline or `<ref>`) |
//!
//! f = (1 − w)·f₀ + w·f₁ and pdf = (1 − w)·p₀ + w·p₁ (w read per shading point with
//! `Texture::eval_1`: a bitmap's luminance). Flags are the union of the nested ones.
//! As in Mitsuba 3.9.1, `weight` has no default (Mitsuba's documentation says 0.5, its loader
//! refuses a blend without one), and the nested models are taken in file order whatever their
//! `name`s or ids.
//!
//! Sampling picks the second model with probability w (`u1` is re-used, rescaled), then:
//! - a smooth sample is weighted as a sample of the whole blend: pdf = the blend's pdf at `wo`,
//!   weight = f·|cos θo|/pdf with the blend's f (the draw comes from the mixture density: Veach
//!   1997 §9.2.4, the one-sample model with the balance heuristic), exactly as Mitsuba 3.9.1;
//! - a delta sample of model k, chosen with probability P_k·p (p the nested lobe's probability),
//!   keeps the nested weight W and reports pdf P_k·p: the unbiased one-sample weight
//!   P_k·p·W / (P_k·p).
//!
//! Mitsuba 3.9.1 differs in the delta case (measured with its `sample`, scalar_rgb): it reports
//! pdf P_k·p + pdf(wo) and weight (P_k·p·W + eval(wo)) / (P_k·p + pdf(wo)), mixing the smooth
//! model's density at the mirror direction into a discrete probability. Where the other model
//! is smooth at that direction (a mirror blended with a diffuse) this under-weights the mirror:
//! with w = ½ of a diffuse ρ = 0.5 and a perfect mirror seen at normal incidence Mitsuba's
//! albedo is 0.688 (4000 samples) instead of ½·0.5 + ½·1 = 0.75. luz keeps the unbiased weight;
//! where the delta direction lies outside the other model's support (delta transmission next to
//! a reflector, two delta models, a `mask`'s pass-through) both renderers agree exactly.
//!
//! ```xml
//! <bsdf type="blendbsdf">
//!     <float name="weight" value="0.3"/>
//!     <bsdf type="diffuse"/>
//!     <bsdf type="roughconductor"><float name="alpha" value="0.2"/></bsdf>
//! </bsdf>
//! ```

use glam::{Vec2, Vec3};
use luz_core::Rgb;
use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, BsdfSample, ShadingPoint, ValuedSample};
use luz_core::props::{Error, Props, Result};
use luz_core::texture::Texture;
use std::sync::Arc;

pub struct BlendBsdf {
    weight: Arc<dyn Texture>,
    bsdfs: [Arc<dyn Bsdf>; 2],
    /// The union of both models' flags, computed once: asking both on every call would visit
    /// a chain of n blends of one shared `Arc` 2^n times.
    flags: BsdfFlags,
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Bsdf>> {
    let Some(weight) = props.float_texture_opt("weight")? else {
        return Err(Error::at(
            &props.pos,
            format!(
                "{} needs the parameter 'weight' (a float or a texture; Mitsuba 3 has no default)",
                props.element()
            ),
        ));
    };
    let mut children = props.bsdfs();
    if children.len() != 2 {
        return Err(Error::at(
            &props.pos,
            format!(
                "{} needs exactly two nested BSDFs, found {}",
                props.element(),
                children.len()
            ),
        ));
    }
    let second = children.pop().expect("two").2;
    let first = children.pop().expect("two").2;
    Ok(Arc::new(BlendBsdf::new(weight, first, second)))
}

/// Largest f32 below 1, so that a rescaled `u1` stays in [0, 1).
const ONE_MINUS_EPS: f32 = 1.0 - f32::EPSILON / 2.0;

impl BlendBsdf {
    pub fn new(weight: Arc<dyn Texture>, first: Arc<dyn Bsdf>, second: Arc<dyn Bsdf>) -> Self {
        let flags = first.flags() | second.flags();
        BlendBsdf {
            weight,
            bsdfs: [first, second],
            flags,
        }
    }

    /// w at the shading point, clamped to [0, 1] as Mitsuba does (a NaN texel counts as 0).
    fn weight_at(&self, sp: &ShadingPoint) -> f32 {
        let w = self.weight.eval_1(sp.uv);
        if w > 0.0 { w.min(1.0) } else { 0.0 }
    }

    /// [`Bsdf::eval_pdf`] at the weight `w`: each nested model's own `eval_pdf`, where its
    /// weight is not zero.
    fn eval_pdf_at(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3, w: f32) -> (Rgb, f32) {
        let [a, b] = used(w);
        mix(
            w,
            a.then(|| self.bsdfs[0].eval_pdf(ctx, sp, wi, wo)),
            b.then(|| self.bsdfs[1].eval_pdf(ctx, sp, wi, wo)),
        )
    }

    /// The chosen model `k`'s sample `s` (drawn with probability `chosen`) as a sample of the
    /// blend, paired with the blend's `eval_pdf` at its direction ([`Bsdf::sample_valued`]);
    /// `value_k` is model k's own there (`None` where its weight is zero), so that only the
    /// other model is evaluated again.
    fn blend_sample(
        &self,
        ctx: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        w: f32,
        (k, chosen): (usize, f32),
        (s, value_k): (BsdfSample, Option<(Rgb, f32)>),
    ) -> Option<ValuedSample> {
        if s.lobe.is_delta() {
            let pdf = chosen * s.pdf;
            return (pdf > 0.0).then_some((BsdfSample { pdf, ..s }, (Rgb::ZERO, 0.0)));
        }
        // The bits of `eval_pdf_at`: each model's own `eval_pdf` where its weight is not zero.
        let mut values = [None, None];
        values[k] = value_k;
        if used(w)[1 - k] {
            values[1 - k] = Some(self.bsdfs[1 - k].eval_pdf(ctx, sp, wi, s.wo));
        }
        let (f, pdf) = mix(w, values[0], values[1]);
        if !(pdf > 0.0) {
            return None;
        }
        let weight = f * (s.wo.z.abs() / pdf);
        weight
            .is_finite()
            .then_some((BsdfSample { weight, pdf, ..s }, (f, pdf)))
    }

    /// The chosen model's sample with its own value there ([`Bsdf::sample_valued`]); the
    /// blend's value at the sample is the mix it weights the sample with.
    #[inline(always)]
    fn sample_at(
        &self,
        ctx: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> Option<ValuedSample> {
        let w = self.weight_at(sp);
        let (k, chosen, u) = pick(w, u1);
        let (s, value) = self.bsdfs[k].sample_valued(ctx, sp, wi, u, u2)?;
        let value_k = used(w)[k].then_some(value);
        self.blend_sample(ctx, sp, wi, w, (k, chosen), (s, value_k))
    }

    /// [`Bsdf::eval_pdf_sample_valued`] with one weight lookup; the chosen model answers both
    /// of its queries and its value at its sample in one call (the blend evaluates it at `wo`:
    /// its weight is not zero), the other only `wo` and the sample's direction.
    #[inline(always)]
    fn eval_pdf_sample_at(
        &self,
        ctx: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        wo: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> ((Rgb, f32), Option<ValuedSample>) {
        let w = self.weight_at(sp);
        let (k, chosen, u) = pick(w, u1);
        let used = used(w);
        let mut values = [None, None];
        let s = if used[k] {
            let (value, s) = self.bsdfs[k].eval_pdf_sample_valued(ctx, sp, wi, wo, u, u2);
            values[k] = Some(value);
            s.map(|(s, at_s)| (s, Some(at_s)))
        } else {
            self.bsdfs[k].sample(ctx, sp, wi, u, u2).map(|s| (s, None))
        };
        if used[1 - k] {
            values[1 - k] = Some(self.bsdfs[1 - k].eval_pdf(ctx, sp, wi, wo));
        }
        (
            mix(w, values[0], values[1]),
            s.and_then(|s| self.blend_sample(ctx, sp, wi, w, (k, chosen), s)),
        )
    }
}

/// Which of the two models the blend evaluates at the weight `w` (those whose weight is not
/// zero).
fn used(w: f32) -> [bool; 2] {
    [w < 1.0, w > 0.0]
}

/// The model `u1` picks at the weight `w`, its probability, and `u1` rescaled for it.
fn pick(w: f32, u1: f32) -> (usize, f32, f32) {
    let (k, chosen, u) = if u1 < w {
        (1, w, u1 / w)
    } else {
        (0, 1.0 - w, (u1 - w) / (1.0 - w))
    };
    (k, chosen, u.clamp(0.0, ONE_MINUS_EPS))
}

/// (1 − w)·a + w·b of the models' `(eval, pdf)` (`None`: a model not evaluated).
fn mix(w: f32, a: Option<(Rgb, f32)>, b: Option<(Rgb, f32)>) -> (Rgb, f32) {
    let (mut f, mut p) = (Rgb::ZERO, 0.0);
    if let Some((fa, pa)) = a {
        f += (1.0 - w) * fa;
        p += (1.0 - w) * pa;
    }
    if let Some((fb, pb)) = b {
        f += w * fb;
        p += w * pb;
    }
    (f, p)
}

impl Bsdf for BlendBsdf {
    fn flags(&self) -> BsdfFlags {
        self.flags
    }

    fn eval(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> Rgb {
        let w = self.weight_at(sp);
        let mut f = Rgb::ZERO;
        if w < 1.0 {
            f += (1.0 - w) * self.bsdfs[0].eval(ctx, sp, wi, wo);
        }
        if w > 0.0 {
            f += w * self.bsdfs[1].eval(ctx, sp, wi, wo);
        }
        f
    }

    fn pdf(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> f32 {
        let w = self.weight_at(sp);
        let mut p = 0.0;
        if w < 1.0 {
            p += (1.0 - w) * self.bsdfs[0].pdf(ctx, sp, wi, wo);
        }
        if w > 0.0 {
            p += w * self.bsdfs[1].pdf(ctx, sp, wi, wo);
        }
        p
    }

    /// `(eval, pdf)` with one weight lookup and each nested model's own `eval_pdf`: the bits
    /// of [`Bsdf::eval`] and [`Bsdf::pdf`].
    fn eval_pdf(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        self.eval_pdf_at(ctx, sp, wi, wo, self.weight_at(sp))
    }

    fn sample(
        &self,
        ctx: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> Option<BsdfSample> {
        self.sample_at(ctx, sp, wi, u1, u2).map(|(s, _)| s)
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
        let (value, s) = self.eval_pdf_sample_at(ctx, sp, wi, wo, u1, u2);
        (value, s.map(|(s, _)| s))
    }

    fn sample_valued(
        &self,
        ctx: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> Option<ValuedSample> {
        self.sample_at(ctx, sp, wi, u1, u2)
    }

    fn eval_pdf_sample_valued(
        &self,
        ctx: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        wo: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> ((Rgb, f32), Option<ValuedSample>) {
        self.eval_pdf_sample_at(ctx, sp, wi, wo, u1, u2)
    }

    fn null_transmission(&self, sp: &ShadingPoint) -> Rgb {
        let w = self.weight_at(sp);
        (1.0 - w) * self.bsdfs[0].null_transmission(sp) + w * self.bsdfs[1].null_transmission(sp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::phong::testkit::{build, diffuse};
    use luz_core::props::Value;
    use luz_core::texture::ConstantTexture;


    fn conductor() -> Arc<dyn Bsdf> {
        // Mitsuba's `material="none"`: η = 0, k = 1, a perfect mirror (F = 1).
        build(
            "conductor",
            vec![("material", Value::Str("none".into()))],
            vec![],
        )
        .unwrap()
    }

    fn rough_conductor() -> Arc<dyn Bsdf> {
        build("roughconductor", vec![("alpha", Value::Float(0.3))], vec![]).unwrap()
    }

    fn blend(w: f64, a: Arc<dyn Bsdf>, b: Arc<dyn Bsdf>) -> Arc<dyn Bsdf> {
        build("blendbsdf", vec![("weight", Value::Float(w))], vec![a, b]).unwrap()
    }

    const CTX: BsdfContext = BsdfContext {
        mode: luz_core::bsdf::TransportMode::Radiance,
    };

    fn rel(a: f32, b: f32) -> f32 {
        (a - b).abs() / b.abs().max(1e-12)
    }

    #[test]
    fn eval_and_pdf_equal_mitsuba() {
        // Mitsuba 3.9.1 scalar_rgb: blendbsdf(weight 0.3, diffuse 0.8, roughconductor α 0.3),
        // wi ∝ (0.3, −0.2, 0.9), wo ∝ (−0.4, 0.1, 0.6): eval (with cos θo) 0.384303, pdf
        // 0.4210307; the parts: diffuse 0.209871 / 0.2623394, roughconductor 0.79131 / 0.7913104.
        let b = blend(0.3, diffuse(0.8), rough_conductor());
        let wi = Vec3::new(0.3, -0.2, 0.9).normalize();
        let wo = Vec3::new(-0.4, 0.1, 0.6).normalize();
        let sp = ShadingPoint::default();
        let f = b.eval(&CTX, &sp, wi, wo) * wo.z;
        assert!(rel(f.x, 0.384303) < 1e-4, "{f}");
        assert!(rel(b.pdf(&CTX, &sp, wi, wo), 0.421_030_7) < 1e-4);
        // Clamping: Mitsuba gives the first model alone at w = −0.5 (0.209871 with the cosine
        // for diffuse 0.8) and the second alone at 1.5 (0.0524679 for diffuse 0.2).
        let lo = blend(-0.5, diffuse(0.8), diffuse(0.2));
        assert!(rel(lo.eval(&CTX, &sp, wi, wo).x * wo.z, 0.209871) < 1e-4);
        let hi = blend(1.5, diffuse(0.8), diffuse(0.2));
        assert!(rel(hi.eval(&CTX, &sp, wi, wo).x * wo.z, 0.052_467_9) < 1e-4);
    }

    #[test]
    fn smooth_samples_carry_the_blend_pdf_and_weight() {
        // Mitsuba 3.9.1, same blend and wi, u2 = (0.3, 0.7): u1 = 0.1 samples the conductor
        // (pdf 0.4352104, weight 0.900766), u1 = 0.9 the diffuse (pdf 0.4849861, weight
        // 0.915785); both are the blend's pdf and f·cos/pdf, whichever model drew them.
        let b = blend(0.3, diffuse(0.8), rough_conductor());
        let wi = Vec3::new(0.3, -0.2, 0.9).normalize();
        let sp = ShadingPoint::default();
        let u2 = Vec2::new(0.3, 0.7);
        let s = b.sample(&CTX, &sp, wi, 0.1, u2).unwrap();
        assert_eq!(s.lobe, BsdfFlags::GLOSSY_REFLECTION);
        assert!(rel(s.pdf, 0.435_210_4) < 1e-3, "{}", s.pdf);
        assert!(rel(s.weight.x, 0.900766) < 1e-3, "{}", s.weight);
        let s = b.sample(&CTX, &sp, wi, 0.9, u2).unwrap();
        assert_eq!(s.lobe, BsdfFlags::DIFFUSE_REFLECTION);
        assert!(rel(s.pdf, 0.484_986_1) < 1e-3, "{}", s.pdf);
        assert!(rel(s.weight.x, 0.915785) < 1e-3, "{}", s.weight);
        let f = b.eval(&CTX, &sp, wi, s.wo);
        let p = b.pdf(&CTX, &sp, wi, s.wo);
        assert!((s.weight - f * s.wo.z / p).abs().max_element() < 1e-5);
    }

    #[test]
    fn delta_samples_keep_their_weight_and_the_albedo_is_exact() {
        // w = ½ of diffuse 0.5 and a perfect mirror: albedo ½·0.5 + ½·1 = 0.75 at any θi
        // (Mitsuba 3.9.1 gives 0.688 at normal incidence: see the module documentation).
        let b = blend(0.5, diffuse(0.5), conductor());
        let sp = ShadingPoint::default();
        for wi in [Vec3::Z, Vec3::new(0.6, 0.0, 0.8)] {
            let s = b.sample(&CTX, &sp, wi, 0.25, Vec2::splat(0.5)).unwrap();
            assert_eq!(s.lobe, BsdfFlags::DELTA_REFLECTION);
            assert!(
                (s.weight - Rgb::ONE).abs().max_element() < 1e-5,
                "{}",
                s.weight
            );
            assert!((s.pdf - 0.5).abs() < 1e-6);
            let n = 20_000;
            let mut rng = luz_core::rng::Sampler::new(7, 1);
            let mut sum = 0.0f64;
            for _ in 0..n {
                if let Some(s) = b.sample(&CTX, &sp, wi, rng.next_1d(), rng.next_2d()) {
                    sum += s.weight.x as f64;
                }
            }
            // Diffuse samples weigh 0.5 (the mirror has no f), mirror samples 1: the mean is
            // exact up to the binomial noise of the choice, σ = 0.25/√n.
            let mean = sum / n as f64;
            assert!(
                (mean - 0.75).abs() < 4.0 * 0.25 / (n as f64).sqrt(),
                "{mean}"
            );
        }
    }

    #[test]
    fn delta_transmission_matches_mitsuba() {
        // Mitsuba 3.9.1: blend(weight 0.45, diffuse 0.5, dielectric 1.5/1) from
        // wi ∝ (0.3, −0.2, 0.9): the refracted sample has pdf 0.431584 (0.45·(1 − F)) and
        // weight 0.44197583 (1/η²); the diffuse is zero there, so Mitsuba's formula and the
        // unbiased one coincide.
        let dielectric = build("dielectric", vec![], vec![]).unwrap();
        let b = blend(0.45, diffuse(0.5), dielectric);
        let wi = Vec3::new(0.3, -0.2, 0.9).normalize();
        let s = b
            .sample(
                &CTX,
                &ShadingPoint::default(),
                wi,
                0.13,
                Vec2::new(0.37, 0.81),
            )
            .unwrap();
        assert_eq!(s.lobe, BsdfFlags::DELTA_TRANSMISSION);
        assert!(rel(s.pdf, 0.431584) < 1e-3, "{}", s.pdf);
        assert!(rel(s.weight.x, 0.441_975_83) < 1e-3, "{}", s.weight);
    }

    #[test]
    fn flags_are_the_union_and_extreme_weights_pick_one_model() {
        let b = blend(0.0, diffuse(0.5), conductor());
        assert_eq!(
            b.flags(),
            BsdfFlags::DIFFUSE_REFLECTION | BsdfFlags::DELTA_REFLECTION
        );
        let sp = ShadingPoint::default();
        let wi = Vec3::new(0.2, 0.1, 0.9).normalize();
        for k in 0..64 {
            let u1 = k as f32 / 64.0;
            let s = b.sample(&CTX, &sp, wi, u1, Vec2::splat(0.3)).unwrap();
            assert_eq!(s.lobe, BsdfFlags::DIFFUSE_REFLECTION);
        }
        let b = blend(1.0, diffuse(0.5), conductor());
        for u1 in [0.0, 0.5, ONE_MINUS_EPS] {
            let s = b.sample(&CTX, &sp, wi, u1, Vec2::splat(0.3)).unwrap();
            assert_eq!(s.lobe, BsdfFlags::DELTA_REFLECTION);
        }
    }

    #[test]
    fn a_textured_weight_is_read_per_point() {
        // weight = a texture that is 0.2 for u < ½ and 0.9 above.
        struct Halves;
        impl Texture for Halves {
            fn eval(&self, uv: Vec2) -> Rgb {
                Rgb::splat(self.eval_1(uv))
            }
            fn eval_1(&self, uv: Vec2) -> f32 {
                if uv.x < 0.5 { 0.2 } else { 0.9 }
            }
            fn mean(&self) -> Rgb {
                Rgb::splat(0.55)
            }
            fn max(&self) -> f32 {
                0.9
            }
        }
        let b = BlendBsdf::new(Arc::new(Halves), diffuse(0.8), diffuse(0.1));
        let (wi, wo) = (Vec3::Z, Vec3::new(0.6, 0.0, 0.8));
        for (u, w) in [(0.2, 0.2f32), (0.7, 0.9)] {
            let sp = ShadingPoint {
                uv: Vec2::new(u, 0.2),
            };
            let f = b.eval(&CTX, &sp, wi, wo).x;
            let expect = ((1.0 - w) * 0.8 + w * 0.1) * luz_core::INV_PI;
            assert!(rel(f, expect) < 1e-6, "{f} {expect}");
        }
    }

    #[test]
    fn needs_a_weight_and_two_models() {
        let e = build("blendbsdf", vec![], vec![diffuse(0.5), diffuse(0.2)])
            .err()
            .expect("no weight");
        assert!(e.to_string().contains("weight"), "{e}");
        let e = build(
            "blendbsdf",
            vec![("weight", Value::Float(0.5))],
            vec![diffuse(0.5)],
        )
        .err()
        .expect("one model");
        assert!(e.to_string().contains("two nested"), "{e}");
        let e = build(
            "blendbsdf",
            vec![("weight", Value::Float(0.5))],
            vec![diffuse(0.5), diffuse(0.5), diffuse(0.5)],
        )
        .err()
        .expect("three models");
        assert!(e.to_string().contains("found 3"), "{e}");
        let e = build(
            "blendbsdf",
            vec![("weight", Value::Rgb(Vec3::new(0.1, 0.2, 0.3)))],
            vec![diffuse(0.5), diffuse(0.5)],
        )
        .err()
        .expect("rgb weight");
        assert!(e.to_string().contains("weight"), "{e}");
        // The constant texture reads back the number given.
        let b = BlendBsdf::new(
            Arc::new(ConstantTexture(Rgb::splat(0.25))),
            diffuse(1.0),
            diffuse(0.0),
        );
        assert!(
            rel(
                b.eval(&CTX, &ShadingPoint::default(), Vec3::Z, Vec3::Z).x,
                0.75 * luz_core::INV_PI
            ) < 1e-6
        );
    }

    /// `sample_valued` and `eval_pdf_sample_valued` give the bits of `sample`, `eval_pdf_sample`
    /// and `eval_pdf` at the sample's direction (zero for a delta lobe), for the models that
    /// override them (the rough conductor's four variants, rough plastic, diffuse, blends of
    /// them and a blend in a blend) and two that do not.
    #[test]
    fn valued_samples_carry_eval_pdf_at_their_direction() {
        use luz_core::rng::Sampler;
        let rough = |extra: Vec<(&str, Value)>| {
            let mut params = vec![("material", Value::Str("Cu".into()))];
            params.extend(extra);
            build("roughconductor", params, vec![]).unwrap()
        };
        let models: Vec<Arc<dyn Bsdf>> = vec![
            rough(vec![("alpha", Value::Float(0.3))]),
            rough(vec![
                ("alpha", Value::Float(0.2)),
                ("distribution", Value::Str("ggx".into())),
            ]),
            rough(vec![
                ("alpha_u", Value::Float(0.05)),
                ("alpha_v", Value::Float(0.4)),
                ("distribution", Value::Str("ggx".into())),
            ]),
            rough(vec![
                ("alpha", Value::Float(0.3)),
                ("sample_visible", Value::Bool(false)),
            ]),
            build("roughplastic", vec![("alpha", Value::Float(0.2))], vec![]).unwrap(),
            diffuse(0.6),
            build("roughdielectric", vec![("alpha", Value::Float(0.2))], vec![]).unwrap(),
            blend(0.4, diffuse(0.5), conductor()),
            blend(0.3, rough_conductor(), diffuse(0.7)),
            blend(
                0.65,
                diffuse(0.3),
                blend(
                    0.3,
                    build("roughplastic", vec![], vec![]).unwrap(),
                    rough_conductor(),
                ),
            ),
        ];
        let bits = |(f, p): (Rgb, f32)| (f.to_array().map(f32::to_bits), p.to_bits());
        let sample_bits = |s: &BsdfSample| {
            (
                s.wo.to_array().map(f32::to_bits),
                bits((s.weight, s.pdf)),
                s.eta.to_bits(),
                s.lobe,
            )
        };
        let sp = ShadingPoint::default();
        let mut rng = Sampler::new(7, 0x5a1);
        let mut checked = 0;
        for b in &models {
            for _ in 0..2000 {
                let (wi, wo) = (
                    luz_core::sampling::square_to_uniform_sphere(rng.next_2d()),
                    luz_core::sampling::square_to_uniform_sphere(rng.next_2d()),
                );
                let (u1, u2) = (rng.next_1d(), rng.next_2d());
                let s = b.sample(&CTX, &sp, wi, u1, u2);
                let (v, s2) = b.eval_pdf_sample(&CTX, &sp, wi, wo, u1, u2);
                let (v3, s3) = b.eval_pdf_sample_valued(&CTX, &sp, wi, wo, u1, u2);
                let s4 = b.sample_valued(&CTX, &sp, wi, u1, u2);
                assert_eq!(bits(v3), bits(v));
                assert_eq!(s2.as_ref().map(sample_bits), s.as_ref().map(sample_bits));
                for sv in [s3, s4] {
                    assert_eq!(sv.as_ref().map(|(s, _)| sample_bits(s)), s.as_ref().map(sample_bits));
                    if let Some((s, at)) = sv {
                        let expected = if s.lobe.is_delta() {
                            (Rgb::ZERO, 0.0)
                        } else {
                            b.eval_pdf(&CTX, &sp, wi, s.wo)
                        };
                        assert_eq!(bits(at), bits(expected), "wi {wi}, u1 {u1}, u2 {u2}");
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked > 10_000, "{checked}");
    }
}
