//! `cooktorrance`: the Cook–Torrance microfacet model (Cook & Torrance 1982, "A reflectance
//! model for computer graphics") with a Lambertian base:
//!
//! f(wi, wo) = Kd/π + D·G·F/(4 cos θi cos θo), h = normalize(wi + wo), with
//! - Beckmann D = exp(−tan²θh/α²)/(π α² cos⁴θh);
//! - the V-cavity G = min(1, 2(n·h)(n·wo)/(wo·h), 2(n·h)(n·wi)/(wi·h));
//! - Schlick's F = F0 + (1 − F0)(1 − wi·h)⁵ (Schlick 1994), F0 = `specular_reflectance`.
//!
//! | parameter              | type              | default | meaning                                  |
//! |------------------------|-------------------|---------|------------------------------------------|
//! | `diffuse_reflectance`  | rgb/float/texture | 0.5     | Kd                                       |
//! | `specular_reflectance` | rgb/float/texture | 0.04    | F0, reflectance at normal incidence, ≤ 1 |
//! | `alpha`                | float             | 0.1     | Beckmann roughness α (RMS slope) > 0     |
//!
//! The specular term alone never reflects more than it receives (D is normalized over projected
//! microfacet area and G ≤ 1 is a valid V-cavity masking, Heitz 2014 §4). The diffuse base is
//! simply added, as in the 1982 paper, so Kd + F0 ≤ 1 is not enough near grazing incidence,
//! where F → 1: the albedo can exceed 1 there. Kd + F0 > 1 loads with a warning. One-sided,
//! black unless both directions are above the surface. Reciprocal: wi·h = wo·h. Mitsuba 3 has no
//! such plugin; `validation/mitsuba_plugins.py` adds one.
//!
//! Sampling picks the specular lobe with probability lum(F(cos θi))/(lum(Kd) + lum(F(cos θi)))
//! and draws h from D·cos θh (tan²θh = −α² ln ξ, φ uniform; pbrt-v3 §8.4.3), wo = reflect(wi, h),
//! pdf = D cos θh/(4 wo·h); otherwise a cosine-weighted direction.
//!
//! ```xml
//! <bsdf type="cooktorrance">
//!     <rgb name="specular_reflectance" value="0.95, 0.64, 0.54"/>
//!     <float name="diffuse_reflectance" value="0"/>
//!     <float name="alpha" value="0.2"/>
//! </bsdf>
//! ```

use crate::phong::{
    lum, mix_pdf, read_kd_ks, reflect_about, sample_two_lobes, spec_probability, to_rgb, unit,
};
use crate::ward::read_alpha;
use glam::{DVec3, Vec2, Vec3};
use luz_core::Rgb;
use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, BsdfSample, ShadingPoint};
use luz_core::props::{Props, Result};
use luz_core::texture::RgbParam;
use std::f64::consts::{FRAC_1_PI, PI};
use std::sync::Arc;

pub struct CookTorrance {
    kd: RgbParam,
    f0: RgbParam,
    /// α² and π·α² of the roughness α, computed once.
    a2: f64,
    pi_a2: f64,
    /// [`Colours`] of constant Kd and F0, computed once.
    constant: Option<Colours>,
}

/// Kd/π, lum(Kd) and F0 in f64: what the evaluations read of the colours at a point.
#[derive(Clone, Copy)]
struct Colours {
    kd_over_pi: DVec3,
    lum_kd: f64,
    f0: DVec3,
}

impl Colours {
    fn new(kd: Rgb, f0: Rgb) -> Self {
        Colours {
            kd_over_pi: kd.as_dvec3() * FRAC_1_PI,
            lum_kd: lum(kd),
            f0: f0.as_dvec3(),
        }
    }
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Bsdf>> {
    let (kd, f0) = read_kd_ks(props, 0.04)?;
    if f0.max() > 1.0 {
        return Err(props.error(
            "specular_reflectance",
            format!("F0 must be at most 1, got {}", f0.max()),
        ));
    }
    let alpha = read_alpha(props, "alpha", 0.1)?;
    let constant = match (kd.constant(), f0.constant()) {
        (Some(kd), Some(f0)) => Some(Colours::new(kd, f0)),
        _ => None,
    };
    let a2 = alpha * alpha;
    Ok(Arc::new(CookTorrance {
        kd: kd.into(),
        f0: f0.into(),
        a2,
        pi_a2: PI * a2,
        constant,
    }))
}

/// Schlick's approximation, (1 − c)⁵ weighting towards 1 at grazing angles.
fn schlick(f0: DVec3, cos: f64) -> DVec3 {
    let m = (1.0 - cos).clamp(0.0, 1.0);
    let m2 = m * m;
    f0 + (DVec3::ONE - f0) * (m2 * m2 * m)
}

impl CookTorrance {
    fn spec_probability(&self, sp: &ShadingPoint, wi: Vec3) -> f64 {
        let f = schlick(self.f0.eval(sp.uv).as_dvec3(), unit(wi).z).as_vec3();
        spec_probability(lum(self.kd.eval(sp.uv)), lum(f))
    }

    /// D·G/(4 cos θi cos θo), the pdf D cos θh/(4 wo·h), and wi·h, for unit wi, wo above.
    #[inline]
    fn lobe(&self, wi: DVec3, wo: DVec3) -> (f64, f64, f64) {
        let hv = wi + wo;
        let len = hv.length();
        if !(len > 0.0 && hv.z > 0.0) {
            return (0.0, 0.0, 0.0);
        }
        let a2 = self.a2;
        let tan2 = (hv.x * hv.x + hv.y * hv.y) / (hv.z * hv.z);
        let cos_h = hv.z / len;
        let c2 = cos_h * cos_h;
        let d = luz_core::simd_math::exp_f32((-tan2 / a2) as f32) as f64 / (self.pi_a2 * c2 * c2);
        // wi·h = wo·h = |H|/2 for unit vectors.
        let dot_h = 0.5 * len;
        let g = (2.0 * cos_h * wo.z / dot_h)
            .min(2.0 * cos_h * wi.z / dot_h)
            .min(1.0);
        let spec = d * g / (4.0 * wi.z * wo.z);
        let pdf = d * cos_h / (4.0 * dot_h);
        (spec, pdf, dot_h)
    }

    /// The colours at `sp`, and `spec_probability`'s value for unit `wi` (Schlick's Fresnel
    /// term at wi's incidence): what `eval_pdf` and `sample` look up once.
    #[inline]
    fn at(&self, sp: &ShadingPoint, wi: DVec3) -> (Colours, f64) {
        let c = self.constant.unwrap_or_else(|| {
            Colours::new(self.kd.eval(sp.uv), self.f0.eval(sp.uv))
        });
        let ps = spec_probability(c.lum_kd, lum(schlick(c.f0, wi.z).as_vec3()));
        (c, ps)
    }

    /// `eval_pdf` for unit wi, wo above the surface, given [`Self::at`].
    #[inline]
    fn values(&self, (c, ps): (Colours, f64), wi: DVec3, wo: DVec3) -> (Rgb, f32) {
        let (dg, pdf, dot_h) = self.lobe(wi, wo);
        let f = to_rgb(c.kd_over_pi + schlick(c.f0, dot_h) * dg);
        (f, mix_pdf(ps, wo, pdf))
    }
}

impl Bsdf for CookTorrance {
    fn flags(&self) -> BsdfFlags {
        BsdfFlags::DIFFUSE_REFLECTION | BsdfFlags::GLOSSY_REFLECTION
    }

    fn eval(&self, _: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> Rgb {
        if !(wi.z > 0.0 && wo.z > 0.0) {
            return Rgb::ZERO;
        }
        let (dg, _, dot_h) = self.lobe(unit(wi), unit(wo));
        let f = schlick(self.f0.eval(sp.uv).as_dvec3(), dot_h);
        to_rgb(self.kd.eval(sp.uv).as_dvec3() * FRAC_1_PI + f * dg)
    }

    fn pdf(&self, _: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> f32 {
        if !(wi.z > 0.0 && wo.z > 0.0) {
            return 0.0;
        }
        let ps = self.spec_probability(sp, wi);
        let (wi, wo) = (unit(wi), unit(wo));
        mix_pdf(ps, wo, self.lobe(wi, wo).1)
    }

    /// The bits of `eval` and `pdf`, with the normalization, the textures and the lobe once.
    fn eval_pdf(&self, _: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        if !(wi.z > 0.0 && wo.z > 0.0) {
            return (Rgb::ZERO, 0.0);
        }
        let wi = unit(wi);
        self.values(self.at(sp, wi), wi, unit(wo))
    }

    fn sample(
        &self,
        _: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> Option<BsdfSample> {
        if !(wi.z > 0.0) {
            return None;
        }
        // The colours, the probability and wi in f64 once, for the sampling and the evaluation.
        let wi = unit(wi);
        let at = self.at(sp, wi);
        let spec = |u: Vec2| {
            let tan2 = -self.a2 * luz_core::simd_math::ln(1.0 - u.x) as f64;
            let cos_t = 1.0 / (1.0 + tan2).sqrt();
            let sin_t = tan2.sqrt() * cos_t;
            let (sin_p, cos_p) = luz_core::simd_math::sin_cos_turns(u.y);
            let h = DVec3::new(sin_t * cos_p as f64, sin_t * sin_p as f64, cos_t);
            reflect_about(wi, h)
        };
        sample_two_lobes(at.1, u1, u2, spec, |wo| self.values(at, wi, unit(wo)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::phong::testkit::*;

    fn ct(kd: f64, f0: f64, alpha: f64) -> Arc<dyn Bsdf> {
        make(
            "cooktorrance",
            vec![
                ("diffuse_reflectance", fl(kd)),
                ("specular_reflectance", fl(f0)),
                ("alpha", fl(alpha)),
            ],
        )
        .0
    }

    #[test]
    fn defaults_parameters_and_warnings() {
        let (b, w) = make("cooktorrance", vec![]);
        assert!(w.is_empty());
        // At the mirror direction h = n: D = 1/(πα²), G = 1, F = F0 + (1 − F0)(1 − cos θi)⁵.
        let wi = dir_deg(60.0, 0.5);
        let f = b.eval(&CTX, &SP, wi, Vec3::new(-wi.x, -wi.y, wi.z));
        let c = wi.z as f64;
        let fresnel = 0.04 + 0.96 * (1.0 - c).powi(5);
        let expected = 0.5 / PI + fresnel / (PI * 0.01) / (4.0 * c * c);
        assert!(
            (f.x as f64 - expected).abs() < 1e-5 * expected,
            "{f} vs {expected}"
        );
        let (_, w) = make(
            "cooktorrance",
            vec![
                ("diffuse_reflectance", fl(0.9)),
                ("specular_reflectance", fl(0.2)),
            ],
        );
        assert_eq!(w.len(), 1, "Kd + F0 > 1 must warn");
        let pos = luz_core::props::SrcPos {
            file: "t".into(),
            line: 1,
            col: 1,
        };
        for bad in [("specular_reflectance", fl(1.5)), ("alpha", fl(-0.1))] {
            let mut p = Props::new(
                "bsdf",
                "cooktorrance",
                pos.clone(),
                std::path::Path::new("."),
            );
            p.insert(bad.0, bad.1, pos.clone()).unwrap();
            assert!(crate::create(&mut p).is_err(), "{}", bad.0);
        }
    }

    #[test]
    fn robust_at_extremes() {
        for &alpha in &[1e-4, 1e-3, 1e-2, 0.1, 1.0] {
            for &(kd, f0) in &[
                (0.0, 0.0),
                (0.0, 1.0),
                (1.0, 0.0),
                (0.5, 0.5),
                (1.0, 1.0),
                (0.5, 0.04),
            ] {
                let b = ct(kd, f0, alpha);
                let label = format!("cooktorrance α={alpha} kd={kd} F0={f0}");
                assert_robust(&*b, &label);
                assert_consistent(&*b, &label);
            }
        }
    }

    #[test]
    fn pdf_integrates_to_the_sampled_fraction() {
        for &alpha in &[1e-4, 0.05, 0.3, 1.0] {
            for &theta in &[0.0, 45.0, 80.0, 89.0] {
                let label = format!("cooktorrance α={alpha} θ={theta}");
                let b = ct(0.3, 0.7, alpha);
                let mass =
                    assert_pdf_mass_is_the_sampled_fraction(&*b, dir_deg(theta, 1.0), &label);
                if theta == 0.0 {
                    // Lost iff tan²θh > 1: probability exp(−1/α²); F(1) = F0 sets the mixture.
                    let p_spec =
                        lum(Vec3::splat(0.7)) / (lum(Vec3::splat(0.3)) + lum(Vec3::splat(0.7)));
                    let expected = 1.0 - p_spec * (-1.0 / (alpha * alpha)).exp();
                    assert!(
                        (mass - expected).abs() < 1e-3,
                        "{label}: {mass} vs {expected}"
                    );
                }
            }
        }
    }

    #[test]
    fn sampler_matches_pdf_chi_square() {
        // (kd, F0, α, θi°)
        let cases = [
            (0.0, 1.0, 0.1, 0.0),
            (0.0, 1.0, 0.1, 60.0),
            (0.0, 0.5, 0.5, 30.0),
            (0.0, 1.0, 1.0, 80.0),
            (0.5, 0.04, 0.2, 45.0),
            (0.5, 0.04, 0.2, 85.0),
            (0.3, 0.7, 0.05, 20.0),
        ]
        .map(|(kd, f0, a, th)| {
            (
                format!("cooktorrance kd={kd} F0={f0} α={a}"),
                ct(kd, f0, a),
                th,
            )
        });
        assert_chi2_cases(&cases, 400);
    }

    #[test]
    fn reciprocal() {
        for &a in &[0.01, 0.1, 0.5, 1.0] {
            let e = reciprocity_error(&*ct(0.3, 0.5, a), 20_000, 3);
            assert!(e < 1e-6, "α={a}: {e}");
        }
    }

    #[test]
    fn specular_term_conserves_energy() {
        for &a in &[0.01, 0.1, 0.3, 0.6, 1.0] {
            for &f0 in &[0.04, 1.0] {
                let b = ct(0.0, f0, a);
                for &theta in &[0.0, 45.0, 80.0, 89.0] {
                    let wi = dir_deg(theta, 2.0);
                    let (m, se) = albedo_mc(&*b, wi, 50_000, 7);
                    let quad = hemisphere_integrals(&*b, wi)[1];
                    let label = format!("cooktorrance F0={f0} α={a} θ={theta}");
                    // (1e-6: f32 rounding of weights that are exactly 1 at normal incidence.)
                    assert!(
                        m[0] <= 1.0 + 3.0 * se[0] + 1e-6,
                        "{label}: albedo {} ± {}",
                        m[0],
                        se[0]
                    );
                    assert!(
                        (m[0] - quad).abs() < 4.0 * se[0] + 2e-3,
                        "{label}: MC {} ± {} vs quadrature {quad}",
                        m[0],
                        se[0]
                    );
                }
            }
        }
    }

    #[test]
    fn added_diffuse_base_can_exceed_one_near_grazing() {
        // Documented behaviour: Kd + F0 = 1, but F → 1 towards grazing incidence.
        let b = ct(0.8, 0.2, 0.1);
        let wi = dir_deg(80.0, 0.0);
        let (m, se) = albedo_mc(&*b, wi, 200_000, 13);
        let quad = hemisphere_integrals(&*b, wi)[1];
        eprintln!(
            "cooktorrance kd=0.8 F0=0.2 α=0.1 θ=80: albedo {} ± {} (quadrature {quad})",
            m[0], se[0]
        );
        assert!(
            m[0] > 1.0 + 5.0 * se[0] && quad > 1.0,
            "albedo {} ± {}",
            m[0],
            se[0]
        );
        // ... and at normal incidence it is Kd + F0 at most.
        let (m0, se0) = albedo_mc(&*b, Vec3::Z, 50_000, 13);
        assert!(m0[0] <= 1.0 + 3.0 * se0[0] + 1e-6, "{}", m0[0]);
    }
}
