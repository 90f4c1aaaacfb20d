//! `plastic`: a smooth dielectric coating over a diffuse base, with internal scattering between
//! the two (Mitsuba 3's `plastic`; Weidlich & Wilkie 2007, "Arbitrarily Layered Micro-Facet
//! Surfaces", and Mitsuba 0.6's documentation §8.8).
//!
//! | parameter              | type              | default         | meaning                                  |
//! |------------------------|-------------------|-----------------|------------------------------------------|
//! | `diffuse_reflectance`  | rgb/float/texture | 0.5             | albedo ρ of the diffuse base             |
//! | `specular_reflectance` | rgb/float/texture | 1               | scales the coating's mirror reflection (leave at 1 for realism) |
//! | `int_ior`              | float or string   | `polypropylene` | index inside the coating (number or a name from [`crate::ior`]) |
//! | `ext_ior`              | float or string   | `air`           | index outside                            |
//! | `nonlinear`            | boolean           | false           | account for the colour shift of repeated internal bounces |
//!
//! With η = int_ior/ext_ior, F the dielectric Fresnel reflectance and F̄_int the diffuse Fresnel
//! reflectance of the inside of the coating:
//!
//! - specular lobe: a mirror reflection of weight F(θi)·specular_reflectance;
//! - diffuse lobe: f = ρ̃ (1 − F(θi))(1 − F(θo)) / (π η²), with ρ̃ = ρ/(1 − F̄_int) (linear) or
//!   ρ̃ = ρ/(1 − ρ F̄_int) (`nonlinear`: light bouncing inside between base and coating is tinted
//!   by ρ at every bounce, so saturated colours get darker and more saturated).
//!
//! The lobe is chosen with probability ∝ F(θi)·w (specular) and ∝ (1 − F(θi))(1 − w) (diffuse),
//! where w = mean(specular_reflectance)/(mean(diffuse_reflectance) + mean(specular_reflectance))
//! (Mitsuba's specular sampling weight). One-sided: black from below.
//!
//! F̄ uses the fits Mitsuba 3 uses (`fresnel_diffuse_reflectance`): Egan & Hilgeman 1973 for
//! η < 1, d'Eon & Irving 2011 ("A quantized-diffusion model for rendering translucent
//! materials", eq. 29) otherwise. The fit overshoots 1 for unrealistic indices (η > ~4); it is
//! clamped to [0, 0.999] there, where Mitsuba would return negative values.
//!
//! ```xml
//! <bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.1, 0.27, 0.36"/>
//!     <float name="int_ior" value="1.9"/></bsdf>
//! ```

use crate::fresnel::fresnel_dielectric;
use crate::ior::read_ior;
use glam::{Vec2, Vec3};
use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, BsdfSample, ShadingPoint, frame};
use luz_core::props::{Props, Result};
use luz_core::sampling::{cosine_hemisphere_pdf, square_to_cosine_hemisphere};
use luz_core::texture::{RgbParam, Texture};
use luz_core::{INV_PI, Rgb};
use std::sync::Arc;

pub struct Plastic {
    /// η = int_ior / ext_ior.
    pub eta: f32,
    pub diffuse_reflectance: RgbParam,
    pub specular_reflectance: RgbParam,
    pub nonlinear: bool,
    /// Diffuse Fresnel reflectance of the coating seen from inside, F̄(1/η).
    pub fdr_int: f32,
    /// Mitsuba's specular sampling weight w (see the module doc).
    pub specular_sampling_weight: f32,
}

/// Diffuse (hemispherically averaged, cosine-weighted) Fresnel reflectance of an interface with
/// relative index `eta`, by the fits Mitsuba 3 uses: Egan & Hilgeman 1973 for η < 1 and
/// d'Eon & Irving 2011 (a polynomial in 1/η) for η ≥ 1. Clamped to [0, 0.999].
pub(crate) fn fresnel_diffuse_reflectance(eta: f32) -> f32 {
    let (e, inv) = (eta as f64, 1.0 / eta as f64);
    let r = if e < 1.0 {
        -1.4399 * e * e + 0.7099 * e + 0.6681 + 0.0636 * inv
    } else {
        let c = [0.919317, -3.4793, 6.75335, -7.80989, 4.98554, -1.36881];
        c.iter().rev().fold(0.0, |acc, &k| acc * inv + k)
    };
    (r as f32).clamp(0.0, 0.999)
}

/// Mean over the channels of a texture's mean, as Mitsuba's `Texture::mean` in RGB mode.
pub(crate) fn channel_mean(t: &dyn Texture) -> f32 {
    let m = t.mean();
    (m.x + m.y + m.z) / 3.0
}

/// w = s/(d + s), 1/2 when both are 0 (Mitsuba would divide 0 by 0).
pub(crate) fn sampling_weight(d_mean: f32, s_mean: f32) -> f32 {
    let sum = d_mean + s_mean;
    if sum > 0.0 { s_mean / sum } else { 0.5 }
}

/// Probability of the specular lobe given its unnormalized weight `spec` and the diffuse one's
/// `diff`; the specular lobe when both vanish.
pub(crate) fn specular_probability(spec: f32, diff: f32) -> f32 {
    let sum = spec + diff;
    if sum > 0.0 {
        (spec / sum).clamp(0.0, 1.0)
    } else {
        1.0
    }
}

/// Reads `diffuse_reflectance`, `specular_reflectance`, `int_ior`, `ext_ior` and `nonlinear`:
/// (η, diffuse, specular, nonlinear). Shared with `roughplastic`.
pub(crate) type PlasticParams = (f32, Arc<dyn Texture>, Arc<dyn Texture>, bool);

pub(crate) fn read_params(props: &mut Props) -> Result<PlasticParams> {
    let int_ior = read_ior(props, "int_ior", "polypropylene")?;
    let ext_ior = read_ior(props, "ext_ior", "air")?;
    let eta = int_ior / ext_ior;
    if !(eta > 0.0 && eta.is_finite()) {
        return Err(props.error("int_ior", format!("int_ior/ext_ior = {eta} is not usable")));
    }
    let diffuse = props.texture("diffuse_reflectance", Vec3::splat(0.5))?;
    if !(diffuse.mean().min_element() >= 0.0) {
        return Err(props.error("diffuse_reflectance", "must be non-negative"));
    }
    if diffuse.max() > 1.0 {
        props.warn("diffuse_reflectance above 1 reflects more light than it receives");
    }
    let specular = props.texture("specular_reflectance", Vec3::ONE)?;
    if !(specular.mean().min_element() >= 0.0) {
        return Err(props.error("specular_reflectance", "must be non-negative"));
    }
    if specular.max() > 1.0 {
        props.warn("specular_reflectance above 1 makes the coating create energy");
    }
    let nonlinear = props.bool("nonlinear", false)?;
    Ok((eta, diffuse, specular, nonlinear))
}

/// ρ̃: the base albedo divided by the internal-bounce series, 1 − F̄_int (linear) or 1 − ρ F̄_int.
pub(crate) fn diffuse_scale(rho: Rgb, internal: f32, nonlinear: bool) -> Rgb {
    let denom = if nonlinear {
        Rgb::ONE - rho * internal
    } else {
        Rgb::splat(1.0 - internal)
    };
    (rho / denom.max(Rgb::splat(1e-3))).max(Rgb::ZERO)
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Bsdf>> {
    let (eta, diffuse_reflectance, specular_reflectance, nonlinear) = read_params(props)?;
    let specular_sampling_weight = sampling_weight(
        channel_mean(diffuse_reflectance.as_ref()),
        channel_mean(specular_reflectance.as_ref()),
    );
    Ok(Arc::new(Plastic {
        eta,
        diffuse_reflectance: diffuse_reflectance.into(),
        specular_reflectance: specular_reflectance.into(),
        nonlinear,
        fdr_int: fresnel_diffuse_reflectance(1.0 / eta),
        specular_sampling_weight,
    }))
}

impl Plastic {
    /// Probability of choosing the mirror lobe, given F(θi).
    fn prob_specular(&self, f_i: f32) -> f32 {
        let w = self.specular_sampling_weight;
        specular_probability(f_i * w, (1.0 - f_i) * (1.0 - w))
    }

    /// The diffuse lobe's f (no cosine) for cos θi, cos θo > 0.
    fn diffuse(&self, sp: &ShadingPoint, f_i: f32, cos_o: f32) -> Rgb {
        let f_o = fresnel_dielectric(cos_o, self.eta).0;
        let rho = diffuse_scale(
            self.diffuse_reflectance.eval(sp.uv),
            self.fdr_int,
            self.nonlinear,
        );
        rho * ((1.0 - f_i) * (1.0 - f_o) * INV_PI / (self.eta * self.eta))
    }
}

impl Bsdf for Plastic {
    fn flags(&self) -> BsdfFlags {
        BsdfFlags::DELTA_REFLECTION | BsdfFlags::DIFFUSE_REFLECTION
    }

    fn eval(&self, _: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> Rgb {
        if !frame::same_upper(wi, wo) {
            return Rgb::ZERO;
        }
        let f_i = fresnel_dielectric(wi.z, self.eta).0;
        self.diffuse(sp, f_i, wo.z)
    }

    fn pdf(&self, _: &BsdfContext, _: &ShadingPoint, wi: Vec3, wo: Vec3) -> f32 {
        if !frame::same_upper(wi, wo) {
            return 0.0;
        }
        let f_i = fresnel_dielectric(wi.z, self.eta).0;
        (1.0 - self.prob_specular(f_i)) * cosine_hemisphere_pdf(wo)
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
        let f_i = fresnel_dielectric(wi.z, self.eta).0;
        self.sample_with(sp, wi, u1, u2, f_i, self.prob_specular(f_i))
    }

    /// Both with one F(θi) and lobe probability.
    fn eval_pdf_sample(
        &self,
        _: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        wo: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> ((Rgb, f32), Option<BsdfSample>) {
        if !(wi.z > 0.0) {
            return ((Rgb::ZERO, 0.0), None);
        }
        let f_i = fresnel_dielectric(wi.z, self.eta).0;
        let p_spec = self.prob_specular(f_i);
        let value = if wo.z > 0.0 {
            let pdf = (1.0 - p_spec) * cosine_hemisphere_pdf(wo);
            (self.diffuse(sp, f_i, wo.z), pdf)
        } else {
            (Rgb::ZERO, 0.0)
        };
        (value, self.sample_with(sp, wi, u1, u2, f_i, p_spec))
    }
}

impl Plastic {
    /// [`Bsdf::sample`] for wi above the surface, given `f_i` = F(θi) and `p_spec` = the
    /// specular probability.
    #[inline(always)]
    fn sample_with(
        &self,
        sp: &ShadingPoint,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
        f_i: f32,
        p_spec: f32,
    ) -> Option<BsdfSample> {
        if u1 < p_spec {
            return Some(BsdfSample {
                wo: frame::reflect(wi),
                weight: self.specular_reflectance.eval(sp.uv) * (f_i / p_spec),
                pdf: p_spec,
                eta: 1.0,
                lobe: BsdfFlags::DELTA_REFLECTION,
            });
        }
        let wo = square_to_cosine_hemisphere(u2);
        let pdf = (1.0 - p_spec) * cosine_hemisphere_pdf(wo);
        if !(pdf > 0.0 && wo.z > 0.0) {
            return None;
        }
        let weight = self.diffuse(sp, f_i, wo.z) * (wo.z / pdf);
        Some(BsdfSample {
            wo,
            weight,
            pdf,
            eta: 1.0,
            lobe: BsdfFlags::DIFFUSE_REFLECTION,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::conductor::tests::props;
    use luz_core::PI;
    use luz_core::props::Value;
    use luz_core::rng::Sampler;
    use luz_core::sampling::square_to_uniform_sphere;

    fn build(entries: Vec<(&str, Value)>) -> Arc<dyn Bsdf> {
        let mut p = props("plastic", entries);
        let b = create(&mut p).unwrap();
        p.finish().unwrap();
        b
    }

    fn variants() -> Vec<Arc<dyn Bsdf>> {
        vec![
            build(vec![]),
            build(vec![("diffuse_reflectance", Value::Float(1.0))]),
            build(vec![
                ("diffuse_reflectance", Value::Float(1.0)),
                ("nonlinear", Value::Bool(true)),
            ]),
            build(vec![("diffuse_reflectance", Value::Float(0.0))]),
            build(vec![
                ("diffuse_reflectance", Value::Rgb(Vec3::new(0.9, 0.5, 0.1))),
                ("int_ior", Value::Float(2.4)),
                ("nonlinear", Value::Bool(true)),
            ]),
            build(vec![
                ("int_ior", Value::Float(1.0)),
                ("ext_ior", Value::Float(1.5)),
            ]),
            build(vec![
                ("diffuse_reflectance", Value::Float(0.0)),
                ("specular_reflectance", Value::Float(0.0)),
            ]),
        ]
    }

    fn ctx() -> (BsdfContext, ShadingPoint) {
        (BsdfContext::default(), ShadingPoint::default())
    }

    #[test]
    fn diffuse_fresnel_fit_matches_numerical_integration() {
        // F̄(η) = ∫ F(cos θ, η) 2 cos θ sin θ dθ, midpoint rule in cos² θ.
        for eta in [1.0 / 1.49, 1.0 / 1.33, 1.33, 1.49, 2.0] {
            let n = 200_000;
            let mut s = 0.0f64;
            for i in 0..n {
                let c = (((i as f64) + 0.5) / n as f64).sqrt();
                s += fresnel_dielectric(c as f32, eta).0 as f64;
            }
            let exact = s / n as f64;
            let fit = fresnel_diffuse_reflectance(eta) as f64;
            assert!(
                (fit - exact).abs() < 0.01 * exact + 2e-3,
                "η={eta}: fit {fit} vs {exact}"
            );
        }
    }

    #[test]
    fn weight_is_eval_cos_over_pdf_and_values_are_finite() {
        let (c, sp) = ctx();
        let mut rng = Sampler::new(7, 1);
        for b in variants() {
            for _ in 0..4000 {
                let wi = square_to_uniform_sphere(rng.next_2d());
                let wo = square_to_uniform_sphere(rng.next_2d());
                let f = b.eval(&c, &sp, wi, wo);
                let p = b.pdf(&c, &sp, wi, wo);
                assert!(f.is_finite() && f.min_element() >= 0.0 && p.is_finite() && p >= 0.0);
                if let Some(s) = b.sample(&c, &sp, wi, rng.next_1d(), rng.next_2d()) {
                    assert!(s.weight.is_finite() && s.weight.min_element() >= 0.0);
                    assert!(s.pdf > 0.0 && s.pdf.is_finite());
                    if s.lobe == BsdfFlags::DIFFUSE_REFLECTION {
                        let f = b.eval(&c, &sp, wi, s.wo);
                        let pdf = b.pdf(&c, &sp, wi, s.wo);
                        let expect = f * s.wo.z / pdf;
                        assert!(
                            (s.weight - expect).abs().max_element()
                                <= 1e-4 * (1.0 + expect.max_element())
                        );
                        assert!((s.pdf - pdf).abs() <= 1e-5 * pdf);
                    } else {
                        assert_eq!(s.wo, frame::reflect(wi));
                    }
                } else {
                    assert!(wi.z <= 0.0, "no sample for wi={wi}");
                }
            }
            // Grazing incidence down to cos θ = 1e-7.
            for z in [1e-7f32, 1e-5, 1e-3] {
                let wi = Vec3::new((1.0 - z * z).sqrt(), 0.0, z);
                let f = b.eval(&c, &sp, wi, Vec3::new(0.0, (1.0 - z * z).sqrt(), z));
                assert!(f.is_finite() && f.min_element() >= 0.0);
                let s = b.sample(&c, &sp, wi, 0.99, Vec2::new(0.3, 0.6)).unwrap();
                assert!(s.weight.is_finite() && s.weight.min_element() >= 0.0);
            }
        }
    }

    #[test]
    fn albedo_is_at_most_one() {
        // Albedo = F(θi)·s + ∫ f cos θo dωo (midpoint rule in cos²θo, exact in φ since f does
        // not depend on it). With ρ = 1 it would be exactly 1 if F̄_int were exact (reciprocity of
        // the coating: 1 − F̄_ext = η²(1 − F̄_int)); the fits are good to ~0.3 %, hence 1.005.
        // The sampler's mean weight (20k samples) must agree with it within 4σ.
        let (c, sp) = ctx();
        for b in variants() {
            for theta in [0.0f32, 30.0, 60.0, 80.0, 89.0] {
                let t = theta.to_radians();
                let wi = Vec3::new(t.sin(), 0.0, t.cos());
                let n = 20_000;
                let mut exact = Rgb::ZERO;
                for i in 0..n {
                    let z = (((i as f32) + 0.5) / n as f32).sqrt();
                    let wo = Vec3::new((1.0 - z * z).sqrt(), 0.0, z);
                    // ∫ f cos dω = π ∫ f d(cos²θ).
                    exact += b.eval(&c, &sp, wi, wo) * (PI / n as f32);
                }
                let spec = b.sample(&c, &sp, wi, 0.0, Vec2::splat(0.5)).unwrap();
                if spec.lobe == BsdfFlags::DELTA_REFLECTION {
                    exact += spec.weight * spec.pdf;
                }
                assert!(exact.max_element() <= 1.005, "θ={theta}: albedo {exact}");
                let mut rng = Sampler::new(11, theta as u64);
                let (mut sum, mut sum2) = (Rgb::ZERO, Rgb::ZERO);
                for _ in 0..n {
                    if let Some(s) = b.sample(&c, &sp, wi, rng.next_1d(), rng.next_2d()) {
                        sum += s.weight;
                        sum2 += s.weight * s.weight;
                    }
                }
                let mean = sum / n as f32;
                let sigma = ((sum2 / n as f32 - mean * mean).max(Rgb::ZERO) / n as f32).sqrt();
                let tol = 4.0 * sigma + Rgb::splat(1e-3) * exact;
                assert!(
                    (mean - exact).abs().cmple(tol).all(),
                    "θ={theta}: sampled albedo {mean} vs {exact}"
                );
            }
        }
    }

    #[test]
    fn lobe_probability_follows_fresnel_and_means() {
        let (c, sp) = ctx();
        let b = build(vec![]);
        // Default: w = 1/(0.5 + 1); at normal incidence F = ((η−1)/(η+1))².
        let eta = 1.49f32 / 1.000277;
        let f0 = ((eta - 1.0) / (eta + 1.0)).powi(2);
        let w = 1.0 / 1.5;
        let p = f0 * w / (f0 * w + (1.0 - f0) * (1.0 - w));
        let s = b
            .sample(&c, &sp, Vec3::Z, 0.5 * p, Vec2::splat(0.5))
            .unwrap();
        assert_eq!(s.lobe, BsdfFlags::DELTA_REFLECTION);
        assert!((s.pdf - p).abs() < 1e-6 && (s.weight.x - f0 / p).abs() < 1e-5);
        let s = b
            .sample(&c, &sp, Vec3::Z, p + 1e-3, Vec2::splat(0.5))
            .unwrap();
        assert_eq!(s.lobe, BsdfFlags::DIFFUSE_REFLECTION);
    }
}
