//! `blinn`: Blinn–Phong (Blinn 1977, "Models of light reflection for computer synthesized
//! pictures"), normalized so that the specular albedo is exactly Ks at normal incidence:
//!
//! f(wi, wo) = Kd/π + Ks·(n+2)(n+4)/(8π(2^(−n/2) + n))·max(0, n·h)^n,  h = normalize(wi + wo).
//!
//! | parameter              | type              | default   | meaning                                  |
//! |------------------------|-------------------|-----------|------------------------------------------|
//! | `diffuse_reflectance`  | rgb/float/texture | 0.5       | Kd                                       |
//! | `specular_reflectance` | rgb/float/texture | 0.2       | Ks                                       |
//! | `exponent`             | float             | 30        | n ≥ 0                                    |
//! | `normalization`        | string            | `exact`   | `exact`, or `approximate`: the common (n+8)/(8π), which reflects up to ~7.5% more than it receives (albedo (n+8)(n+2^(−n/2))/((n+2)(n+4)) at normal incidence, 1.075 at n = 10) |
//!
//! The exact factor is 1/∫cos^n(θo/2)·cos θo dωo at normal incidence, where θh = θo/2: with
//! x = cos θh the integral is 8π∫_{1/√2}^1 (2x^(n+3) − x^(n+1)) dx = 8π(n + 2^(−n/2))/((n+2)(n+4)).
//! Away from the normal the lobe loses energy below the horizon, so Kd + Ks ≤ 1 conserves
//! energy; a larger sum loads with a warning. One-sided, black unless both directions are above
//! the surface. Mitsuba 3 has no such plugin; `validation/mitsuba_plugins.py` adds one.
//!
//! Sampling picks the specular lobe with probability lum(Ks)/(lum(Kd) + lum(Ks)) and draws the
//! half vector from (n+1)/(2π)·cos^n θh, reflecting wi about it (pdf_h / (4 wo·h)); otherwise a
//! cosine-weighted direction. cos^n θh = exp(n·ln1p(−(1 − cos θh))) with 1 − cos θh from
//! (Hx² + Hy²)/(|H|(|H| + Hz)), H = wi + wo: exact up to very large n.
//!
//! ```xml
//! <bsdf type="blinn"><float name="exponent" value="200"/></bsdf>
//! ```

use crate::phong::{
    Colours, Lit, mix_pdf, one_minus_root, read_exponent, read_kd_ks, reflect_about, sample_two_lobes,
    to_rgb, unit,
};
use glam::{DVec3, Vec2, Vec3};
use luz_core::Rgb;
use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, BsdfSample, ShadingPoint};
use luz_core::props::{Props, Result};
use std::f64::consts::{FRAC_1_PI, LN_2, PI};
use std::sync::Arc;

pub struct Blinn {
    colours: Colours,
    n: f64,
    /// The specular lobe's normalization factor.
    norm: f64,
    /// The half vector's density normalization (n+1)/(2π), computed once.
    pdf_norm: f64,
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Bsdf>> {
    let (kd, ks) = read_kd_ks(props, 0.2)?;
    let n = read_exponent(props)?;
    let norm = match props
        .choice("normalization", "exact", &["exact", "approximate"])?
        .as_str()
    {
        "exact" => exact_normalization(n),
        _ => (n + 8.0) / (8.0 * PI),
    };
    Ok(Arc::new(Blinn {
        colours: Colours::new(kd, ks),
        n,
        norm,
        pdf_norm: (n + 1.0) / (2.0 * PI),
    }))
}

/// (n+2)(n+4)/(8π(2^(−n/2) + n)), 1/π at n = 0.
pub fn exact_normalization(n: f64) -> f64 {
    (n + 2.0) * (n + 4.0) / (8.0 * PI * ((-0.5 * n * LN_2).exp() + n))
}

impl Blinn {
    /// cos^n θh for unit wi, wo in the upper hemisphere, and |wi + wo|.
    // Always inlined: `sample` called it out of line (ward's was tried too: +0.3%).
    #[inline(always)]
    fn lobe(&self, wi: DVec3, wo: DVec3) -> (f64, f64) {
        let h = wi + wo;
        let len = h.length();
        if !(len > 0.0 && h.z > 0.0) {
            return (0.0, len);
        }
        let one_minus_cos = (h.x * h.x + h.y * h.y) / (len * (len + h.z));
        let c = luz_core::simd_math::pow_one_minus(one_minus_cos as f32, self.n as f32);
        (c as f64, len)
    }

    /// pdf_h/(4 wo·h) for cos^n θh = `c`, and wo·h = |wi + wo|/2 for unit vectors.
    #[inline]
    fn spec_pdf(&self, c: f64, len: f64) -> f64 {
        if len > 0.0 {
            self.pdf_norm * c / (2.0 * len)
        } else {
            0.0
        }
    }

    /// `eval_pdf` for unit wi, wo above the surface, given the colours and the specular
    /// probability at the shading point.
    #[inline]
    fn values(&self, at: Lit, wi: DVec3, wo: DVec3) -> (Rgb, f32) {
        let (c, len) = self.lobe(wi, wo);
        (at.value(self.norm * c), mix_pdf(at.ps, wo, self.spec_pdf(c, len)))
    }
}

impl Bsdf for Blinn {
    fn flags(&self) -> BsdfFlags {
        BsdfFlags::DIFFUSE_REFLECTION | BsdfFlags::GLOSSY_REFLECTION
    }

    fn eval(&self, _: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> Rgb {
        if !(wi.z > 0.0 && wo.z > 0.0) {
            return Rgb::ZERO;
        }
        let spec = self.norm * self.lobe(unit(wi), unit(wo)).0;
        let (kd, ks) = self.colours.eval(sp);
        to_rgb(kd.as_dvec3() * FRAC_1_PI + ks.as_dvec3() * spec)
    }

    fn pdf(&self, _: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> f32 {
        if !(wi.z > 0.0 && wo.z > 0.0) {
            return 0.0;
        }
        let (wi, wo) = (unit(wi), unit(wo));
        let (c, len) = self.lobe(wi, wo);
        mix_pdf(self.colours.spec_probability(sp), wo, self.spec_pdf(c, len))
    }

    /// The bits of `eval` and `pdf`, with the normalization, the textures and cos^n once.
    fn eval_pdf(&self, _: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        if !(wi.z > 0.0 && wo.z > 0.0) {
            return (Rgb::ZERO, 0.0);
        }
        self.values(self.colours.at(sp), unit(wi), unit(wo))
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
        let at = self.colours.at(sp);
        let wi = unit(wi);
        let spec = |u: Vec2| {
            // cos θh = ξ^(1/(n+1)), ξ = 1 − u ∈ (0, 1].
            let one_minus_cos = one_minus_root(u.x, self.n);
            let cos_t = 1.0 - one_minus_cos;
            let sin_t = (one_minus_cos * (2.0 - one_minus_cos)).max(0.0).sqrt();
            let (sin_p, cos_p) = luz_core::simd_math::sin_cos_turns(u.y);
            let h = DVec3::new(sin_t * cos_p as f64, sin_t * sin_p as f64, cos_t);
            reflect_about(wi, h)
        };
        sample_two_lobes(at.ps, u1, u2, spec, |wo| self.values(at, wi, unit(wo)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::phong::lum;
    use crate::phong::testkit::*;
    use luz_core::props::Value;

    fn blinn(kd: f64, ks: f64, n: f64) -> Arc<dyn Bsdf> {
        make(
            "blinn",
            vec![
                ("diffuse_reflectance", fl(kd)),
                ("specular_reflectance", fl(ks)),
                ("exponent", fl(n)),
            ],
        )
        .0
    }

    fn approximate(n: f64) -> Arc<dyn Bsdf> {
        make(
            "blinn",
            vec![
                ("diffuse_reflectance", fl(0.0)),
                ("specular_reflectance", fl(1.0)),
                ("exponent", fl(n)),
                ("normalization", Value::Str("approximate".into())),
            ],
        )
        .0
    }

    #[test]
    fn defaults_and_warnings() {
        let (b, w) = make("blinn", vec![]);
        assert!(w.is_empty());
        let wi = dir_deg(40.0, 1.0);
        let f = b.eval(&CTX, &SP, wi, Vec3::new(-wi.x, -wi.y, wi.z));
        // h = n at the mirror direction: Kd/π + Ks·norm(30).
        let expected = 0.5 / PI + 0.2 * 32.0 * 34.0 / (8.0 * PI * (2f64.powf(-15.0) + 30.0));
        assert!(
            (f.x as f64 - expected).abs() < 1e-5 * expected,
            "{f} vs {expected}"
        );
        assert!((exact_normalization(0.0) - 1.0 / PI).abs() < 1e-15);
        let (_, w) = make(
            "blinn",
            vec![
                ("diffuse_reflectance", fl(0.9)),
                ("specular_reflectance", fl(0.2)),
            ],
        );
        assert_eq!(w.len(), 1, "Kd + Ks > 1 must warn");
    }

    #[test]
    fn robust_at_extremes() {
        for &n in &[0.0, 1.0, 30.0, 1e4, 1e6] {
            for &(kd, ks) in &[(0.0, 0.0), (0.0, 1.0), (1.0, 0.0), (0.5, 0.5), (1.0, 1.0)] {
                let b = blinn(kd, ks, n);
                let label = format!("blinn n={n} kd={kd} ks={ks}");
                assert_robust(&*b, &label);
                assert_consistent(&*b, &label);
            }
            assert_robust(&*approximate(n), "blinn approximate");
        }
    }

    #[test]
    fn pdf_integrates_to_the_sampled_fraction() {
        for &n in &[0.0, 1.0, 30.0, 1e4, 1e6] {
            for &theta in &[0.0, 45.0, 80.0, 89.0] {
                let label = format!("blinn n={n} θ={theta}");
                let b = blinn(0.3, 0.7, n);
                let mass =
                    assert_pdf_mass_is_the_sampled_fraction(&*b, dir_deg(theta, 1.0), &label);
                if theta == 0.0 {
                    // At normal incidence wo is lost iff θh > 45°: probability 2^(−(n+1)/2).
                    let p_spec =
                        lum(Vec3::splat(0.7)) / (lum(Vec3::splat(0.3)) + lum(Vec3::splat(0.7)));
                    let expected = 1.0 - p_spec * (-0.5 * (n + 1.0) * LN_2).exp();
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
        // (kd, ks, n, θi°)
        let cases = [
            (0.0, 1.0, 0.0, 30.0),
            (0.0, 1.0, 1.0, 30.0),
            (0.0, 1.0, 10.0, 0.0),
            (0.0, 1.0, 20.0, 70.0),
            (0.0, 1.0, 200.0, 45.0),
            (0.5, 0.5, 30.0, 60.0),
            (0.8, 0.2, 50.0, 85.0),
        ]
        .map(|(kd, ks, n, th)| (format!("blinn kd={kd} ks={ks} n={n}"), blinn(kd, ks, n), th));
        assert_chi2_cases(&cases, 200);
    }

    #[test]
    fn reciprocal() {
        for &n in &[0.0, 1.0, 30.0, 1e4] {
            let e = reciprocity_error(&*blinn(0.3, 0.6, n), 20_000, 3);
            assert!(e < 1e-6, "n={n}: {e}");
        }
    }

    #[test]
    fn energy() {
        assert_energy_conserved("blinn", blinn);
    }

    #[test]
    fn approximate_normalization_exceeds_one() {
        // (n+8)(n + 2^(−n/2))/((n+2)(n+4)) at normal incidence: 1.0748 at n = 10.
        let n = 10.0;
        let expected = (n + 8.0) * (n + 2f64.powf(-n / 2.0)) / ((n + 2.0) * (n + 4.0));
        assert!((expected - 1.0748).abs() < 1e-4);
        let b = approximate(n);
        let (m, se) = albedo_mc(&*b, Vec3::Z, 200_000, 11);
        eprintln!("approximate n=10: albedo {} ± {}", m[0], se[0]);
        assert!(
            m[0] > 1.0 + 5.0 * se[0],
            "albedo {} ± {} does not exceed 1",
            m[0],
            se[0]
        );
        assert!(
            (m[0] - expected).abs() < 4.0 * se[0],
            "albedo {} ± {} vs {expected}",
            m[0],
            se[0]
        );
        let quad = hemisphere_integrals(&*b, Vec3::Z)[1];
        assert!((quad - expected).abs() < 1e-4, "{quad} vs {expected}");
    }
}
