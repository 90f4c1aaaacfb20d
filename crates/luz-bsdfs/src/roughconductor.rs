//! `roughconductor`: a rough metal, the microfacet model of Walter et al. 2007 with a conductor
//! Fresnel term (Mitsuba 3's `roughconductor`):
//! f(wi, wo) = F(wi·m)·D(m)·G(wi, wo, m) / (4 cos θi cos θo), m = (wi + wo)/‖wi + wo‖.
//!
//! | parameter              | type              | default    | meaning                                 |
//! |------------------------|-------------------|------------|-----------------------------------------|
//! | `distribution`         | string            | `beckmann` | `beckmann` or `ggx`                     |
//! | `alpha`                | float             | 0.1        | isotropic roughness                      |
//! | `alpha_u`, `alpha_v`   | float             | —          | anisotropic roughness (both, not with `alpha`) |
//! | `sample_visible`       | boolean           | true       | sample visible normals                   |
//! | `material`             | string            | `none`     | measured metal by name; `none` is η = 0, k = 1 (a perfect mirror) |
//! | `eta`, `k`             | rgb/float         | 0, 1       | complex index of refraction; not with `material` |
//! | `specular_reflectance` | rgb/float/texture | 1          | multiplier of the reflectance (not physical) |
//!
//! The microfacet parameters are [`crate::microfacet`]'s, the index ones [`crate::conductor`]'s.
//! One-sided, as Mitsuba's: zero unless both directions are above the surface.
//!
//! ```xml
//! <bsdf type="roughconductor">
//!     <string name="material" value="Cu"/>
//!     <string name="distribution" value="ggx"/>
//!     <float name="alpha" value="0.2"/>
//! </bsdf>
//! ```

use crate::conductor::{read_ior, read_specular_reflectance};
use crate::fresnel::fresnel_conductor;
use crate::microfacet::MicrofacetDistribution;
use glam::{Vec2, Vec3};
use luz_core::Rgb;
use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, BsdfSample, ShadingPoint};
use luz_core::props::{Props, Result};
use luz_core::texture::Texture;
use std::sync::Arc;

pub struct RoughConductor {
    pub distribution: MicrofacetDistribution,
    pub eta: Rgb,
    pub k: Rgb,
    pub specular_reflectance: Arc<dyn Texture>,
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Bsdf>> {
    let distribution = MicrofacetDistribution::from_props(props)?;
    let (eta, k) = read_ior(props)?;
    let specular_reflectance = read_specular_reflectance(props)?;
    Ok(Arc::new(RoughConductor {
        distribution,
        eta,
        k,
        specular_reflectance,
    }))
}

impl RoughConductor {
    fn fresnel(&self, sp: &ShadingPoint, cos_i: f32) -> Rgb {
        fresnel_conductor(cos_i, self.eta, self.k) * self.specular_reflectance.eval(sp.uv)
    }
}

impl Bsdf for RoughConductor {
    fn flags(&self) -> BsdfFlags {
        BsdfFlags::GLOSSY_REFLECTION
    }

    fn eval(&self, _: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> Rgb {
        if !(wi.z > 0.0 && wo.z > 0.0) {
            return Rgb::ZERO;
        }
        let m = (wi + wo).normalize_or_zero();
        let d = self.distribution.d(m);
        if d == 0.0 {
            return Rgb::ZERO;
        }
        let g1i = self.distribution.smith_g1(wi, m);
        let g1o = self.distribution.smith_g1(wo, m);
        if g1i == 0.0 || g1o == 0.0 {
            return Rgb::ZERO;
        }
        // G1(v)/cos θv stays below 2/α at grazing angles, so the quotient never overflows.
        let v = 0.25 * d * (g1i / wi.z) * (g1o / wo.z);
        if !v.is_finite() {
            return Rgb::ZERO;
        }
        self.fresnel(sp, wi.dot(m)) * v
    }

    fn pdf(&self, _: &BsdfContext, _: &ShadingPoint, wi: Vec3, wo: Vec3) -> f32 {
        if !(wi.z > 0.0 && wo.z > 0.0) {
            return 0.0;
        }
        let m = (wi + wo).normalize_or_zero();
        let (dot_i, dot_o) = (wi.dot(m), wo.dot(m));
        if !(dot_i > 0.0 && dot_o > 0.0) {
            return 0.0;
        }
        // Jacobian of the reflection m → wo: dωm/dωo = 1/(4 wo·m) (Walter et al. 2007, eq. 14).
        let p = self.distribution.pdf(wi, m) / (4.0 * dot_o);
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
        if !(wi.z > 0.0) {
            return None;
        }
        let (m0, pdf_m) = self.distribution.sample(wi, u2);
        if !(pdf_m > 0.0) {
            return None;
        }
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
        let pdf = self.distribution.pdf(wi, m) / (4.0 * dot_o);
        // f·cos θo/pdf, simplified: with visible normals G1(wo, m) (Heitz 2014, eq. 46), else
        // G·(wi·m)/(cos θi cos θm) (Walter et al. 2007, eq. 41); dot_o/dot_i = 1 up to rounding.
        let w = if self.distribution.sample_visible {
            self.distribution.smith_g1(wo, m) * dot_o / dot_i
        } else {
            self.distribution.g(wi, wo, m) * dot_o / (wi.z * m.z)
        };
        if !(pdf.is_finite() && pdf > 0.0 && w.is_finite() && w > 0.0) {
            return None;
        }
        Some(BsdfSample {
            wo,
            weight: self.fresnel(sp, dot_i) * w,
            pdf,
            eta: 1.0,
            lobe: BsdfFlags::GLOSSY_REFLECTION,
        })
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
            eta: Rgb::ZERO,
            k: Rgb::ONE,
            specular_reflectance: Arc::new(luz_core::texture::ConstantTexture(Rgb::ONE)),
        }
    }

    fn gold(d: MicrofacetDistribution) -> RoughConductor {
        let (eta, k) = crate::conductor::preset("Au").unwrap();
        RoughConductor {
            eta,
            k,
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
