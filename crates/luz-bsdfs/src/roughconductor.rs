//! `roughconductor`: a rough metal, the microfacet model of Walter et al. 2007 with a conductor
//! Fresnel term (Mitsuba 3's `roughconductor`):
//! f(wi, wo) = F(wi·m)·D(m)·G(wi, wo, m) / (4 cos θi cos θo), m = (wi + wo)/‖wi + wo‖.
//!
//! | parameter              | type              | default    | meaning                                 |
//! |------------------------|-------------------|------------|-----------------------------------------|
//! | `distribution`         | string            | `beckmann` | `beckmann` or `ggx`                     |
//! | `alpha`                | float or texture  | 0.1        | isotropic roughness                      |
//! | `alpha_u`, `alpha_v`   | float or texture  | —          | anisotropic roughness (both, not with `alpha`) |
//! | `sample_visible`       | boolean           | true       | sample visible normals                   |
//! | `material`             | string            | `none`     | measured metal by name; `none` is η = 0, k = 1 (a perfect mirror) |
//! | `eta`, `k`             | rgb/float         | 0, 1       | complex index of refraction; not with `material` |
//! | `specular_reflectance` | rgb/float/texture | 1          | multiplier of the reflectance (not physical) |
//!
//! The microfacet parameters are [`crate::microfacet`]'s, the index ones [`crate::conductor`]'s.
//! One-sided, as Mitsuba's: zero unless both directions are above the surface.
//!
//! A roughness texture (`bitmap`, `checkerboard`, nested or by `<ref>`) is read with
//! [`Texture::eval_1`] at the shading point's uv in `eval`, `pdf` and `sample`, and clamped to
//! [`MIN_ALPHA`] there, as Mitsuba 3 does (`MicrofacetDistribution(m_type,
//! m_alpha_u->eval_1(si), …)`); plain numbers are read once, so a constant roughness costs
//! nothing per lookup.
//!
//! ```xml
//! <bsdf type="roughconductor">
//!     <string name="material" value="Cu"/>
//!     <string name="distribution" value="ggx"/>
//!     <float name="alpha" value="0.2"/>
//! </bsdf>
//! ```
//!
//! ```xml
//! <bsdf type="roughconductor">
//!     <texture type="checkerboard" name="alpha">
//!         <float name="color0" value="0.02"/>
//!         <float name="color1" value="0.4"/>
//!     </texture>
//! </bsdf>
//! ```

use crate::conductor::{read_ior, read_specular_reflectance};
use crate::fresnel::ConductorIndex;
use crate::microfacet::{AlphaParams, MIN_ALPHA, MicrofacetDistribution};
use glam::{Vec2, Vec3};
use luz_core::Rgb;
use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, BsdfSample, ShadingPoint, ValuedSample};
use luz_core::props::{Props, Result};
use luz_core::texture::{RgbParam, Texture};
use std::sync::Arc;

pub struct RoughConductor {
    /// The distribution; with a roughness texture, its kind and sampling only (the roughness is
    /// looked up per shading point).
    pub distribution: MicrofacetDistribution,
    pub roughness: Roughness,
    /// The complex index of refraction η + ik.
    pub index: ConductorIndex,
    pub specular_reflectance: RgbParam,
}

/// Where a microfacet model's roughness comes from.
#[derive(Clone)]
pub enum Roughness {
    /// The distribution's own α (plain `<float>`s): no lookups.
    Constant,
    /// `alpha` as a texture: α_u = α_v = eval_1(uv), one lookup.
    Isotropic(Arc<dyn Texture>),
    /// `alpha_u` and `alpha_v`, at least one a texture.
    Anisotropic(Alpha, Alpha),
}

/// One roughness of [`Roughness::Anisotropic`]: a texture, or a plain number's value (its
/// `eval_1`, the same everywhere) kept so that it is read without a call.
#[derive(Clone)]
pub enum Alpha {
    Fixed(f32),
    Varying(Arc<dyn Texture>),
}

impl Alpha {
    fn new(t: Arc<dyn Texture>) -> Self {
        match t.constant() {
            Some(_) => Alpha::Fixed(t.eval_1(Vec2::ZERO)),
            None => Alpha::Varying(t),
        }
    }

    #[inline]
    fn at(&self, uv: Vec2) -> f32 {
        match self {
            Alpha::Fixed(a) => *a,
            Alpha::Varying(t) => t.eval_1(uv),
        }
    }
}

impl Roughness {
    /// The distribution at `sp`: `base` itself for a constant roughness, else `base`'s kind and
    /// sampling with the looked-up roughness (clamped to [`MIN_ALPHA`], NaN included, by
    /// [`MicrofacetDistribution::new`]).
    #[inline]
    pub fn at(&self, base: &MicrofacetDistribution, sp: &ShadingPoint) -> MicrofacetDistribution {
        match self {
            Roughness::Constant => *base,
            Roughness::Isotropic(a) => {
                let a = a.eval_1(sp.uv);
                MicrofacetDistribution::new(base.kind, a, a, base.sample_visible)
            }
            Roughness::Anisotropic(u, v) => MicrofacetDistribution::new(
                base.kind,
                u.at(sp.uv),
                v.at(sp.uv),
                base.sample_visible,
            ),
        }
    }
}

const ALPHAS: [&str; 3] = ["alpha", "alpha_u", "alpha_v"];

/// Reads `distribution`, `alpha` or `alpha_u` + `alpha_v` (floats or textures) and
/// `sample_visible`. Without a texture this is exactly [`MicrofacetDistribution::from_props`];
/// with one, the same names, defaults and errors, the kind and sampling going into the returned
/// distribution (its α is then a placeholder, the textures' mean) and the textures into the
/// [`Roughness`]. For the microfacet models whose roughness Mitsuba 3 lets vary.
pub(crate) fn read_roughness(props: &mut Props) -> Result<(MicrofacetDistribution, Roughness)> {
    // Type errors first, so that they name what the parameters take here.
    for name in ALPHAS {
        props.float_texture_opt(name)?;
    }
    if !ALPHAS.iter().any(|n| props.is_texture(n)) {
        return Ok((
            MicrofacetDistribution::from_props(props)?,
            Roughness::Constant,
        ));
    }
    let (kind, sample_visible, alphas) = MicrofacetDistribution::read_kind(props)?;
    let mean = |t: &Arc<dyn Texture>| luz_core::luminance(t.mean());
    let (au, av, roughness) = match alphas {
        AlphaParams::Anisotropic => {
            let u = read_alpha_texture(props, "alpha_u")?;
            let v = read_alpha_texture(props, "alpha_v")?;
            let (au, av) = (mean(&u), mean(&v));
            (au, av, Roughness::Anisotropic(Alpha::new(u), Alpha::new(v)))
        }
        AlphaParams::Isotropic => {
            let a = read_alpha_texture(props, "alpha")?;
            (mean(&a), mean(&a), Roughness::Isotropic(a))
        }
    };
    let base = MicrofacetDistribution::new(kind, au, av, sample_visible);
    Ok((base, roughness))
}

/// A roughness texture; a plain number among them is checked as a float roughness is.
fn read_alpha_texture(props: &mut Props, name: &str) -> Result<Arc<dyn Texture>> {
    let t = props.float_texture(name, 0.1)?;
    if let Some(c) = t.constant() {
        let a = c.x;
        if !(a >= 0.0) {
            return Err(props.error(name, format!("roughness must be non-negative, got {a}")));
        }
        if a < MIN_ALPHA {
            props.warn(format!(
                "'{name}' = {a} is clamped to {MIN_ALPHA}, as in Mitsuba; use the smooth model \
                 for a perfect mirror"
            ));
        }
    }
    Ok(t)
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Bsdf>> {
    let (distribution, roughness) = read_roughness(props)?;
    let (eta, k) = read_ior(props)?;
    let specular_reflectance = read_specular_reflectance(props)?;
    Ok(Arc::new(RoughConductor {
        distribution,
        roughness,
        index: ConductorIndex::new(eta, k),
        specular_reflectance: specular_reflectance.into(),
    }))
}

impl RoughConductor {
    /// F(cos θi) times `ks`, the specular reflectance at the shading point.
    #[inline]
    fn fresnel(&self, ks: Rgb, cos_i: f32) -> Rgb {
        self.index.fresnel(cos_i) * ks
    }

    #[inline]
    fn distribution_at(&self, sp: &ShadingPoint) -> MicrofacetDistribution {
        self.roughness.at(&self.distribution, sp)
    }

    /// [`Bsdf::eval_pdf`] with what depends on the shading point and wi alone looked up: the
    /// distribution, `ks` = the specular reflectance and `g1_wi` =
    /// [`MicrofacetDistribution::g1_front`] of wi. The half vector, D and G1(wi) serve both; the
    /// pdf has the bits of [`Bsdf::pdf`] (as the proptest checks).
    #[inline(always)]
    fn eval_pdf_with(
        &self,
        distribution: &MicrofacetDistribution,
        ks: Rgb,
        wi: Vec3,
        wo: Vec3,
        g1_wi: f32,
    ) -> (Rgb, f32) {
        if !(wi.z > 0.0 && wo.z > 0.0) {
            return (Rgb::ZERO, 0.0);
        }
        let m = (wi + wo).normalize_or_zero();
        let d = distribution.d(m);
        let g1i = distribution.smith_g1_from(wi, m, g1_wi);
        let (dot_i, dot_o) = (wi.dot(m), wo.dot(m));
        let pdf = if dot_i > 0.0 && dot_o > 0.0 {
            let p = distribution.pdf_from(wi, m, d, g1i) / (4.0 * dot_o);
            if p.is_finite() { p } else { 0.0 }
        } else {
            0.0
        };
        if d == 0.0 {
            return (Rgb::ZERO, pdf);
        }
        let g1o = distribution.smith_g1(wo, m);
        let f = pair_value(d, g1i, g1o, wi.z, wo.z).map_or(Rgb::ZERO, |v| self.fresnel(ks, dot_i) * v);
        (f, pdf)
    }

    /// [`Bsdf::sample`] and [`Bsdf::sample_valued`] (as `out` keeps the sample, or the sample
    /// and its value): one roughness and reflectance lookup and one G1(wi).
    #[inline(always)]
    fn sample_at<T>(
        &self,
        sp: &ShadingPoint,
        wi: Vec3,
        u2: Vec2,
        out: impl FnOnce(BsdfSample, (Rgb, f32)) -> T,
    ) -> Option<T> {
        let distribution = self.distribution_at(sp);
        let ks = self.specular_reflectance.eval(sp.uv);
        let g1_wi = distribution.g1_front(wi);
        self.sample_with(&distribution, ks, wi, u2, g1_wi, out)
    }

    /// [`Bsdf::eval_pdf_sample`] and [`Bsdf::eval_pdf_sample_valued`] (`out` as for
    /// [`RoughConductor::sample_at`]), with the same one lookup and G1(wi) for both.
    #[inline(always)]
    fn eval_pdf_sample_at<T>(
        &self,
        sp: &ShadingPoint,
        (wi, wo): (Vec3, Vec3),
        u2: Vec2,
        out: impl FnOnce(BsdfSample, (Rgb, f32)) -> T,
    ) -> ((Rgb, f32), Option<T>) {
        let distribution = self.distribution_at(sp);
        let ks = self.specular_reflectance.eval(sp.uv);
        let g1_wi = distribution.g1_front(wi);
        let s = self.sample_with(&distribution, ks, wi, u2, g1_wi, out);
        (self.eval_pdf_with(&distribution, ks, wi, wo, g1_wi), s)
    }

    /// [`Bsdf::sample_valued`] given the terms of [`Self::eval_pdf_with`], as `out` of the
    /// sample and its value (`|s, _| s` for the sample alone: its code is then the sample's,
    /// with no pair to unpack).
    #[inline(always)]
    fn sample_with<T>(
        &self,
        distribution: &MicrofacetDistribution,
        ks: Rgb,
        wi: Vec3,
        u2: Vec2,
        g1_wi: f32,
        out: impl FnOnce(BsdfSample, (Rgb, f32)) -> T,
    ) -> Option<T> {
        if !(wi.z > 0.0) {
            return None;
        }
        // The normal only: the pdf is that of the half vector of (wi, wo) below, which rounding
        // moves off m0 in most samples.
        let m0 = distribution.sample_facing_normal(wi, u2)?;
        let wo = 2.0 * wi.dot(m0) * m0 - wi;
        if !(wo.z > 0.0) {
            return None;
        }
        // Weight and pdf use the half vector eval() and pdf() see, so that they agree exactly
        // with them: near grazing incidence wi + wo cancels and rounding moves it off m0.
        let m = (wi + wo).normalize_or_zero();
        let (dot_i, dot_o) = (wi.dot(m), wo.dot(m));
        if !(dot_i > 0.0 && dot_o > 0.0) {
            return None;
        }
        // `pdf`'s arithmetic, with G1(wi, m) kept for the weight without visible normals.
        let g1i = distribution.smith_g1_from(wi, m, g1_wi);
        let d = distribution.d(m);
        let pdf = distribution.pdf_from(wi, m, d, g1i) / (4.0 * dot_o);
        let g1o = distribution.smith_g1(wo, m);
        // f·cos θo/pdf, simplified: with visible normals G1(wo, m) (Heitz 2014, eq. 46), else
        // G·(wi·m)/(cos θi cos θm) (Walter et al. 2007, eq. 41); dot_o/dot_i = 1 up to rounding.
        let w = if distribution.sample_visible {
            g1o * dot_o / dot_i
        } else {
            // `g`: G1(wi, m)·G1(wo, m).
            g1i * g1o * dot_o / (wi.z * m.z)
        };
        // Finite and positive (NaN fails either comparison).
        if !(pdf > 0.0 && pdf < f32::INFINITY && w > 0.0 && w < f32::INFINITY) {
            return None;
        }
        let fresnel = self.fresnel(ks, dot_i);
        // `eval_pdf_with`'s value from the same terms (its pdf is this one: positive and
        // finite); dropped by the callers that only sample.
        let f = pair_value(d, g1i, g1o, wi.z, wo.z).map_or(Rgb::ZERO, |v| fresnel * v);
        Some(out(
            BsdfSample {
                wo,
                weight: fresnel * w,
                pdf,
                eta: 1.0,
                lobe: BsdfFlags::GLOSSY_REFLECTION,
            },
            (f, pdf),
        ))
    }
}

/// f/F of a pair, D·G1(wi)·G1(wo)/(4 cos θi cos θo), from its D and G1s (`None` where f is 0).
#[inline(always)]
fn pair_value(d: f32, g1i: f32, g1o: f32, cos_i: f32, cos_o: f32) -> Option<f32> {
    if d == 0.0 || g1i == 0.0 || g1o == 0.0 {
        return None;
    }
    // G1(v)/cos θv stays below 2/α at grazing angles, so the quotient never overflows.
    let v = 0.25 * d * (g1i / cos_i) * (g1o / cos_o);
    v.is_finite().then_some(v)
}

impl Bsdf for RoughConductor {
    fn flags(&self) -> BsdfFlags {
        BsdfFlags::GLOSSY_REFLECTION
    }

    /// The value part of [`Bsdf::eval_pdf`] (its pdf part is a few instructions more).
    fn eval(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> Rgb {
        self.eval_pdf(ctx, sp, wi, wo).0
    }

    /// `(eval, pdf)` with one roughness lookup, half vector, D and G1(wi) for both.
    fn eval_pdf(&self, _: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        let distribution = self.distribution_at(sp);
        let ks = self.specular_reflectance.eval(sp.uv);
        self.eval_pdf_with(&distribution, ks, wi, wo, distribution.g1_front(wi))
    }

    fn pdf(&self, _: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> f32 {
        if !(wi.z > 0.0 && wo.z > 0.0) {
            return 0.0;
        }
        let m = (wi + wo).normalize_or_zero();
        let (dot_i, dot_o) = (wi.dot(m), wo.dot(m));
        if !(dot_i > 0.0 && dot_o > 0.0) {
            return 0.0;
        }
        // Jacobian of the reflection m → wo: dωm/dωo = 1/(4 wo·m) (Walter et al. 2007, eq. 14).
        let p = self.distribution_at(sp).pdf(wi, m) / (4.0 * dot_o);
        if p.is_finite() { p } else { 0.0 }
    }

    fn sample(
        &self,
        _: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        _u1: f32,
        u2: Vec2,
    ) -> Option<BsdfSample> {
        self.sample_at(sp, wi, u2, |s, _| s)
    }

    /// Both with one roughness and reflectance lookup and one G1(wi).
    fn eval_pdf_sample(
        &self,
        _: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        wo: Vec3,
        _u1: f32,
        u2: Vec2,
    ) -> ((Rgb, f32), Option<BsdfSample>) {
        self.eval_pdf_sample_at(sp, (wi, wo), u2, |s, _| s)
    }

    /// The sample's value through the same roughness, reflectance and G1(wi): `eval_pdf`'s
    /// bits.
    fn sample_valued(
        &self,
        _: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        _u1: f32,
        u2: Vec2,
    ) -> Option<ValuedSample> {
        self.sample_at(sp, wi, u2, |s, v| (s, v))
    }

    /// [`Bsdf::eval_pdf_sample`] and the sample's value, all with one roughness and
    /// reflectance lookup and one G1(wi).
    fn eval_pdf_sample_valued(
        &self,
        _: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        wo: Vec3,
        _u1: f32,
        u2: Vec2,
    ) -> ((Rgb, f32), Option<ValuedSample>) {
        self.eval_pdf_sample_at(sp, (wi, wo), u2, |s, v| (s, v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::conductor::tests::props;
    use crate::microfacet::tests::integrate_hemisphere;
    use crate::microfacet::{MicrofacetKind, tests::configs};
    use luz_core::props::Value;
    use luz_core::rng::Sampler;
    use luz_core::sampling::square_to_uniform_sphere;

    fn ctx() -> (BsdfContext, ShadingPoint) {
        (BsdfContext::default(), ShadingPoint::default())
    }

    fn mirror(d: MicrofacetDistribution) -> RoughConductor {
        RoughConductor {
            distribution: d,
            roughness: Roughness::Constant,
            index: ConductorIndex::new(Rgb::ZERO, Rgb::ONE),
            specular_reflectance: luz_core::texture::RgbParam::constant(Rgb::ONE),
        }
    }

    fn gold(d: MicrofacetDistribution) -> RoughConductor {
        let (eta, k) = crate::conductor::preset("Au").unwrap();
        RoughConductor {
            index: ConductorIndex::new(eta, k),
            ..mirror(d)
        }
    }

    fn all_configs() -> Vec<MicrofacetDistribution> {
        let mut v = configs(true);
        v.extend(configs(false));
        v
    }

    #[test]
    fn weight_is_eval_cos_over_pdf_and_pdf_is_consistent() {
        let (c, sp) = ctx();
        let mut rng = Sampler::new(3, 1);
        let mut checked = 0;
        for d in all_configs() {
            let b = gold(d);
            for _ in 0..3000 {
                let wi = luz_core::sampling::square_to_cosine_hemisphere(rng.next_2d());
                let Some(s) = b.sample(&c, &sp, wi, rng.next_1d(), rng.next_2d()) else {
                    continue;
                };
                let f = b.eval(&c, &sp, wi, s.wo);
                let pdf = b.pdf(&c, &sp, wi, s.wo);
                assert!(
                    (pdf / s.pdf - 1.0).abs() < 2e-3,
                    "{d:?}: pdf {pdf} vs sampled {}",
                    s.pdf
                );
                let expected = f * s.wo.z / s.pdf;
                let err = (s.weight - expected).abs().max_element();
                assert!(
                    err <= 2e-3 * expected.max_element() + 1e-6,
                    "{d:?} wi={wi} wo={}: weight {} vs f cos/pdf {expected}",
                    s.wo,
                    s.weight
                );
                checked += 1;
            }
        }
        assert!(checked > 50_000, "{checked}");
    }

    /// ∫ f cos θo dωo, by quadrature over the half vector (dωo = 4 (wo·m) dωm).
    fn albedo(b: &RoughConductor, wi: Vec3) -> f64 {
        let (c, sp) = ctx();
        let a = ((b.distribution.alpha_u * b.distribution.alpha_v) as f64).sqrt();
        integrate_hemisphere(a, 600, 256, |m| {
            let dot = wi.dot(m);
            if dot <= 0.0 {
                return 0.0;
            }
            let wo = 2.0 * dot * m - wi;
            if wo.z <= 0.0 {
                return 0.0;
            }
            let f = b.eval(&c, &sp, wi, wo).x as f64;
            f * wo.z as f64 * 4.0 * dot as f64
        })
    }

    /// The perfect-mirror conductor (F = 1) loses energy only to masking: its albedo is at most
    /// 1 and close to 1 at normal incidence when smooth. The sampling estimate (mean weight,
    /// 20 000 samples) agrees with the quadrature within 5 standard errors (p ≈ 6e-7 each).
    #[test]
    fn albedo_is_at_most_one_and_sampling_agrees_with_eval() {
        let (c, sp) = ctx();
        for d in all_configs() {
            let b = mirror(d);
            for (k, theta) in [0.0f32, 45.0, 80.0, 88.0].into_iter().enumerate() {
                let (s, co) = theta.to_radians().sin_cos();
                let wi = Vec3::new(s * 0.8, s * 0.6, co);
                let q = albedo(&b, wi);
                assert!(q <= 1.0 + 2e-3, "{d:?} θ={theta}: albedo {q}");
                if theta == 0.0 && d.alpha_u <= 0.1 && d.alpha_v <= 0.1 {
                    assert!(q > 0.98, "{d:?}: albedo {q}");
                }
                let mut rng = Sampler::new(21, k as u64);
                let n = 20_000;
                let (mut sum, mut sum2) = (0.0f64, 0.0f64);
                for _ in 0..n {
                    let w = b
                        .sample(&c, &sp, wi, rng.next_1d(), rng.next_2d())
                        .map_or(0.0, |s| s.weight.x as f64);
                    sum += w;
                    sum2 += w * w;
                }
                let mean = sum / n as f64;
                let se = ((sum2 / n as f64 - mean * mean).max(0.0) / n as f64).sqrt();
                assert!(
                    (mean - q).abs() <= 5.0 * se + 2e-3,
                    "{d:?} θ={theta}: sampled {mean} ± {se} vs quadrature {q}"
                );
                // 1e-6: f32 rounding of weights that are exactly 1.
                assert!(mean <= 1.0 + 5.0 * se + 1e-6, "{d:?} θ={theta}: {mean}");
            }
        }
    }

    #[test]
    fn one_sided_and_finite_at_extremes() {
        let (c, sp) = ctx();
        let mut rng = Sampler::new(8, 8);
        let mut dirs = vec![
            Vec3::Z,
            Vec3::new(1.0, 0.0, 1e-7),
            Vec3::new(0.0, 1.0, 1e-7),
            Vec3::new(-0.6, 0.8, 1e-6),
            Vec3::new(0.6, 0.0, -0.8),
        ];
        for _ in 0..200 {
            let mut v = square_to_uniform_sphere(rng.next_2d());
            if dirs.len() % 4 == 0 {
                v.z *= 1e-5;
            }
            dirs.push(v.normalize());
        }
        for kind in [MicrofacetKind::Beckmann, MicrofacetKind::Ggx] {
            for visible in [true, false] {
                for (au, av) in [
                    (1e-4, 1e-4),
                    (1e-4, 1e-2),
                    (0.01, 1.0),
                    (1.0, 1.0),
                    (0.3, 0.3),
                ] {
                    let b = gold(MicrofacetDistribution::new(kind, au, av, visible));
                    for &wi in &dirs {
                        for &wo in &dirs {
                            let f = b.eval(&c, &sp, wi, wo);
                            let p = b.pdf(&c, &sp, wi, wo);
                            assert!(f.is_finite() && f.min_element() >= 0.0, "{wi} {wo}: {f}");
                            assert!(p.is_finite() && p >= 0.0, "{wi} {wo}: {p}");
                            if wi.z <= 0.0 || wo.z <= 0.0 {
                                assert_eq!((f, p), (Rgb::ZERO, 0.0));
                            }
                        }
                        for _ in 0..10 {
                            let s = b.sample(&c, &sp, wi, rng.next_1d(), rng.next_2d());
                            if wi.z <= 0.0 {
                                assert!(s.is_none());
                            }
                            if let Some(s) = s {
                                assert!(s.weight.is_finite() && s.weight.min_element() >= 0.0);
                                assert!(s.pdf.is_finite() && s.pdf > 0.0 && s.wo.z > 0.0);
                            }
                        }
                    }
                }
            }
        }
    }

    /// A roughness texture for the tests: `lo` for u < ½, `hi` elsewhere (its colour lookup is
    /// never used by the model).
    struct Halves {
        lo: f32,
        hi: f32,
    }

    impl Texture for Halves {
        fn eval(&self, uv: Vec2) -> Rgb {
            Rgb::splat(self.eval_1(uv))
        }
        fn eval_1(&self, uv: Vec2) -> f32 {
            if uv.x < 0.5 { self.lo } else { self.hi }
        }
        fn mean(&self) -> Rgb {
            Rgb::splat(0.5 * (self.lo + self.hi))
        }
        fn max(&self) -> f32 {
            self.lo.max(self.hi)
        }
    }

    fn texture(t: impl Texture + 'static) -> Value {
        Value::Object(luz_core::props::Object {
            tag: "texture".into(),
            plugin: "test".into(),
            pos: luz_core::props::SrcPos {
                file: "t.xml".into(),
                line: 2,
                col: 5,
            },
            value: luz_core::props::ObjectValue::Texture(Arc::new(t)),
        })
    }

    fn build(entries: Vec<(&str, Value)>) -> Result<Arc<dyn Bsdf>> {
        let mut p = props("roughconductor", entries);
        let b = create(&mut p)?;
        p.finish()?;
        Ok(b)
    }

    /// eval, pdf and sample of `a` and `b` agree bit for bit at `uv`, over directions covering
    /// the hemisphere, grazing ones and ones below it.
    fn assert_same_bits(a: &dyn Bsdf, b: &dyn Bsdf, uv: Vec2, what: &str, min_nonzero: usize) {
        let c = BsdfContext::default();
        let sp = ShadingPoint { uv };
        let mut rng = Sampler::new(17, 4);
        let mut nonzero = 0;
        for k in 0..2000 {
            let mut wi = square_to_uniform_sphere(rng.next_2d());
            if k % 7 == 0 {
                wi.z *= 1e-6;
                wi = wi.normalize();
            }
            let wo = square_to_uniform_sphere(rng.next_2d());
            let (fa, fb) = (a.eval(&c, &sp, wi, wo), b.eval(&c, &sp, wi, wo));
            assert_eq!(
                fa.to_array().map(f32::to_bits),
                fb.to_array().map(f32::to_bits),
                "{what} eval {wi} {wo}"
            );
            let (pa, pb) = (a.pdf(&c, &sp, wi, wo), b.pdf(&c, &sp, wi, wo));
            assert_eq!(pa.to_bits(), pb.to_bits(), "{what} pdf {wi} {wo}");
            let (u1, u2) = (rng.next_1d(), rng.next_2d());
            match (a.sample(&c, &sp, wi, u1, u2), b.sample(&c, &sp, wi, u1, u2)) {
                (None, None) => {}
                (Some(x), Some(y)) => {
                    nonzero += 1;
                    assert_eq!(
                        x.wo.to_array().map(f32::to_bits),
                        y.wo.to_array().map(f32::to_bits),
                        "{what}"
                    );
                    assert_eq!(
                        x.weight.to_array().map(f32::to_bits),
                        y.weight.to_array().map(f32::to_bits),
                        "{what}"
                    );
                    assert_eq!(x.pdf.to_bits(), y.pdf.to_bits(), "{what}");
                }
                (x, y) => panic!(
                    "{what}: sample {:?} vs {:?}",
                    x.map(|s| s.wo),
                    y.map(|s| s.wo)
                ),
            }
            if fa.x > 0.0 {
                nonzero += 1;
            }
        }
        // The comparison saw the lobe (values and samples), not only zeros.
        assert!(nonzero >= min_nonzero, "{what}: {nonzero} non-zero values");
    }

    /// A roughness given as a texture that is constant gives the same model, bit for bit, as the
    /// same roughness given as a float: isotropic, anisotropic (one texture, one float), both
    /// distributions, with and without visible-normal sampling. The texture path is forced (the
    /// constant is hidden behind a texture that does not report it), and a spatially varying
    /// texture equals, on each of its halves, the float model of that half's value.
    #[test]
    fn a_constant_roughness_texture_equals_the_float_bit_for_bit() {
        for kind in ["ggx", "beckmann"] {
            for visible in [true, false] {
                let common = |mut v: Vec<(&'static str, Value)>| {
                    v.push(("distribution", Value::Str(kind.into())));
                    v.push(("sample_visible", Value::Bool(visible)));
                    v.push(("material", Value::Str("Au".into())));
                    v
                };
                let what = format!("{kind} visible={visible}");
                let float = build(common(vec![("alpha", Value::Float(0.2))])).unwrap();
                let tex = build(common(vec![(
                    "alpha",
                    texture(Halves { lo: 0.2, hi: 0.2 }),
                )]))
                .unwrap();
                assert_same_bits(&*float, &*tex, Vec2::new(0.3, 0.6), &what, 500);
                let float = build(common(vec![
                    ("alpha_u", Value::Float(0.05)),
                    ("alpha_v", Value::Float(0.3)),
                ]))
                .unwrap();
                let tex = build(common(vec![
                    ("alpha_u", texture(Halves { lo: 0.05, hi: 0.05 })),
                    ("alpha_v", Value::Float(0.3)),
                ]))
                .unwrap();
                assert_same_bits(
                    &*float,
                    &*tex,
                    Vec2::new(0.7, 0.1),
                    &format!("{what} aniso"),
                    500,
                );
                let varying = build(common(vec![(
                    "alpha",
                    texture(Halves { lo: 0.02, hi: 0.4 }),
                )]))
                .unwrap();
                for (u, a) in [(0.25, 0.02), (0.75, 0.4)] {
                    let float = build(common(vec![("alpha", Value::Float(a))])).unwrap();
                    assert_same_bits(
                        &*float,
                        &*varying,
                        Vec2::new(u, 0.5),
                        &format!("{what} u={u}"),
                        500,
                    );
                }
            }
        }
    }

    /// `roughdielectric` reads its roughness the same way: a texture equals, on each half, the
    /// float model of that half's value, bit for bit, for reflection and refraction from both
    /// sides (`assert_same_bits` draws wi over the whole sphere).
    #[test]
    fn roughdielectric_roughness_texture_equals_the_float_bit_for_bit() {
        let build = |entries: Vec<(&str, Value)>| {
            let mut p = props("roughdielectric", entries);
            let b = crate::roughdielectric::create(&mut p).unwrap();
            p.finish().unwrap();
            b
        };
        for kind in ["ggx", "beckmann"] {
            for visible in [true, false] {
                let common = |mut v: Vec<(&'static str, Value)>| {
                    v.push(("distribution", Value::Str(kind.into())));
                    v.push(("sample_visible", Value::Bool(visible)));
                    v
                };
                let varying = build(common(vec![(
                    "alpha",
                    texture(Halves { lo: 0.05, hi: 0.4 }),
                )]));
                for (u, a) in [(0.25, 0.05), (0.75, 0.4)] {
                    let float = build(common(vec![("alpha", Value::Float(a))]));
                    let what = format!("roughdielectric {kind} visible={visible} u={u}");
                    assert_same_bits(&*float, &*varying, Vec2::new(u, 0.5), &what, 500);
                }
                let aniso = build(common(vec![
                    ("alpha_u", Value::Float(0.1)),
                    ("alpha_v", texture(Halves { lo: 0.3, hi: 0.3 })),
                ]));
                let float = build(common(vec![
                    ("alpha_u", Value::Float(0.1)),
                    ("alpha_v", Value::Float(0.3)),
                ]));
                let what = format!("roughdielectric {kind} visible={visible} aniso");
                assert_same_bits(&*float, &*aniso, Vec2::new(0.1, 0.9), &what, 500);
            }
        }
    }

    #[test]
    fn roughness_parameters_take_floats_and_textures_with_clear_errors() {
        let tex = || texture(Halves { lo: 0.1, hi: 0.3 });
        // A texture with a float partner, and the partner checked as a float roughness is.
        assert!(build(vec![("alpha_u", tex()), ("alpha_v", Value::Float(0.2))]).is_ok());
        let e = build(vec![("alpha_u", tex()), ("alpha_v", Value::Float(-0.2))])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("'alpha_v'") && e.contains("non-negative"), "{e}");
        let e = build(vec![("alpha_u", tex())]).err().unwrap().to_string();
        assert!(e.contains("must be given together"), "{e}");
        let e = build(vec![
            ("alpha", tex()),
            ("alpha_u", tex()),
            ("alpha_v", tex()),
        ])
        .err()
        .unwrap()
        .to_string();
        assert!(e.contains("not both"), "{e}");
        let e = build(vec![
            ("alpha", tex()),
            ("distribution", Value::Str("phong".into())),
        ])
        .err()
        .unwrap()
        .to_string();
        assert!(e.contains("'phong' is not supported"), "{e}");
        let e = build(vec![("alpha", Value::Rgb(Vec3::new(0.1, 0.2, 0.3)))])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("'alpha'") && e.contains("found rgb"), "{e}");
        // Distribution names are case-insensitive on the texture path too.
        assert!(
            build(vec![
                ("alpha", tex()),
                ("distribution", Value::Str("GGX".into()))
            ])
            .is_ok()
        );
    }

    /// A texture roughness below the minimum (or NaN) is clamped per lookup, as a float one is,
    /// and stays finite.
    #[test]
    fn texture_roughness_is_clamped_at_each_lookup() {
        let tiny = build(vec![(
            "alpha",
            texture(Halves {
                lo: 0.0,
                hi: f32::NAN,
            }),
        )])
        .unwrap();
        let min = build(vec![("alpha", Value::Float(MIN_ALPHA as f64))]).unwrap();
        for u in [0.25, 0.75] {
            assert_same_bits(&*min, &*tiny, Vec2::new(u, 0.5), &format!("u={u}"), 500);
        }
    }

    #[test]
    fn reads_mitsuba_parameters() {
        let mut p = props(
            "roughconductor",
            vec![
                ("distribution", Value::Str("ggx".into())),
                ("alpha_u", Value::Float(0.05)),
                ("alpha_v", Value::Float(0.3)),
                ("material", Value::Str("Cu".into())),
                ("specular_reflectance", Value::Float(0.5)),
            ],
        );
        let b = create(&mut p).unwrap();
        p.finish().unwrap();
        assert_eq!(b.flags(), BsdfFlags::GLOSSY_REFLECTION);
        // Copper at normal incidence: ½·F0(Cu)·D(z)/4.
        let (eta, k) = crate::conductor::preset("Cu").unwrap();
        let f0 = ((eta - 1.0) * (eta - 1.0) + k * k) / ((eta + 1.0) * (eta + 1.0) + k * k);
        // GGX at m = z: D = 1/(π α_u α_v); no masking at normal incidence.
        let d_z = 1.0 / (luz_core::PI * 0.05 * 0.3);
        let (c, sp) = ctx();
        let f = b.eval(&c, &sp, Vec3::Z, Vec3::Z);
        let expected = 0.5 * f0 * d_z / 4.0;
        assert!((f - expected).abs().max_element() < 1e-4 * expected.max_element());
        let mut p = props("roughconductor", vec![("alpha", Value::Str("x".into()))]);
        assert!(create(&mut p).is_err());
    }
}
