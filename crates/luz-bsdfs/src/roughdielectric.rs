//! `roughdielectric`: a rough interface between two dielectrics, such as frosted or etched glass
//! (Mitsuba 3's `roughdielectric`; Walter et al. 2007, "Microfacet Models for Refraction through
//! Rough Surfaces").
//!
//! | parameter                | type              | default    | meaning                              |
//! |--------------------------|-------------------|------------|--------------------------------------|
//! | `distribution`           | string            | `beckmann` | `beckmann` or `ggx`                  |
//! | `alpha`                  | float             | 0.1        | isotropic roughness α                |
//! | `alpha_u`, `alpha_v`     | float             | —          | anisotropic roughness (both, instead of `alpha`) |
//! | `sample_visible`         | boolean           | true       | sample visible normals               |
//! | `int_ior`                | float or string   | `bk7`      | interior index of refraction, or a name from [`crate::ior`] |
//! | `ext_ior`                | float or string   | `air`      | exterior index of refraction         |
//! | `specular_reflectance`   | rgb/float/texture | 1          | scales the reflected light           |
//! | `specular_transmittance` | rgb/float/texture | 1          | scales the transmitted light         |
//!
//! The indices must differ (as in Mitsuba: with equal indices the transmission would be a delta
//! lobe; use `dielectric`). Roughness below 10⁻⁴ is clamped to it (`microfacet`).
//!
//! With η = η_t/η_i seen from the incident side and the generalized half vector
//! m = ±normalize(wi + η·wo) (η = 1 for reflection), facing the outside normal:
//! - reflection  f_r = F(wi·m)·D(m)·G(wi, wo, m) / (4 |cos θi| |cos θo|)            (eq. 20)
//! - transmission f_t = |wi·m| |wo·m| η² (1 − F)·D·G / (|cos θi| |cos θo| (wi·m + η wo·m)²)
//!   (eq. 21), times (1/η)² when carrying radiance (the same solid-angle compression as the
//!   smooth `dielectric`; Veach 1997 §5.2).
//!
//! A sample draws m (visible normals by default), picks reflection with probability F(wi·m)
//! and refraction otherwise, and maps m to wo; the pdf carries the Jacobians
//! 1/(4|wo·m|) and η²|wo·m|/(wi·m + η wo·m)² (eqs. 14, 17). The weight is then
//! G1(wo, m) with visible-normal sampling, D·G·|wi·m|/(pdf_m·|cos θi|) otherwise (with Walter's
//! widened sampling roughness α·(1.2 − 0.2√|cos θi|), §5.3, as Mitsuba).
//!
//! ```xml
//! <bsdf type="roughdielectric">
//!     <string name="distribution" value="ggx"/><float name="alpha" value="0.2"/>
//! </bsdf>
//! ```

use crate::dielectric::{read_eta, read_scale};
use crate::fresnel::fresnel_dielectric;
use crate::microfacet::MicrofacetDistribution;
use glam::{Vec2, Vec3};
use luz_core::Rgb;
use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, BsdfSample, ShadingPoint, TransportMode};
use luz_core::props::{Props, Result};
use luz_core::texture::Texture;
use std::sync::Arc;

pub struct RoughDielectric {
    /// η = int_ior / ext_ior.
    pub eta: f32,
    pub distr: MicrofacetDistribution,
    pub reflectance: Arc<dyn Texture>,
    pub transmittance: Arc<dyn Texture>,
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Bsdf>> {
    let distr = MicrofacetDistribution::from_props(props)?;
    let eta = read_eta(props)?;
    if eta == 1.0 {
        return Err(props.error(
            "int_ior",
            "the interior and exterior indices of refraction must differ (use 'dielectric' or 'null' for an index-matched interface)",
        ));
    }
    let reflectance = read_scale(props, "specular_reflectance")?;
    let transmittance = read_scale(props, "specular_transmittance")?;
    Ok(Arc::new(RoughDielectric {
        eta,
        distr,
        reflectance,
        transmittance,
    }))
}

/// The generalized half vector of a pair, its orientation checks, and η seen from `wi`.
struct Half {
    m: Vec3,
    /// η_t/η_i of the interface seen from `wi`'s side (also for reflection pairs).
    eta: f32,
    reflect: bool,
}

impl RoughDielectric {
    pub fn new(eta: f32, distr: MicrofacetDistribution) -> Self {
        use luz_core::texture::ConstantTexture;
        RoughDielectric {
            eta,
            distr,
            reflectance: Arc::new(ConstantTexture(Rgb::ONE)),
            transmittance: Arc::new(ConstantTexture(Rgb::ONE)),
        }
    }

    /// The distribution normals are sampled from: the model's own with visible normals, else
    /// widened by Walter et al.'s factor 1.2 − 0.2√|cos θi| (§5.3), as Mitsuba.
    fn sampling_distr(&self, cos_i: f32) -> MicrofacetDistribution {
        if self.distr.sample_visible {
            self.distr
        } else {
            let s = 1.2 - 0.2 * cos_i.abs().sqrt();
            MicrofacetDistribution::new(
                self.distr.kind,
                self.distr.alpha_u * s,
                self.distr.alpha_v * s,
                false,
            )
        }
    }

    /// The half vector of (wi, wo), or `None` when the pair cannot come from one microfacet
    /// (a direction in the tangent plane, a degenerate half vector, a back-facing facet).
    fn half(&self, wi: Vec3, wo: Vec3) -> Option<Half> {
        let (cos_i, cos_o) = (wi.z, wo.z);
        if !(cos_i != 0.0 && cos_o != 0.0) {
            return None;
        }
        let reflect = cos_i * cos_o > 0.0;
        let eta = if cos_i > 0.0 {
            self.eta
        } else {
            1.0 / self.eta
        };
        let h = wi + wo * if reflect { 1.0 } else { eta };
        let len2 = h.length_squared();
        if !(len2 > 0.0 && len2.is_finite()) {
            return None;
        }
        let m = h / len2.sqrt();
        let m = if m.z < 0.0 { -m } else { m };
        // Each direction must see the front of m from its own side.
        if !(wi.dot(m) * cos_i > 0.0 && wo.dot(m) * cos_o > 0.0) {
            return None;
        }
        Some(Half { m, eta, reflect })
    }
}

/// |d m / d wo| for refraction: η²|wo·m| / (wi·m + η wo·m)² (Walter et al. 2007, eq. 17).
fn refraction_jacobian(wi_m: f32, wo_m: f32, eta: f32) -> f32 {
    let denom = wi_m + eta * wo_m;
    let j = eta * eta * wo_m.abs() / (denom * denom);
    if j.is_finite() { j } else { 0.0 }
}

impl Bsdf for RoughDielectric {
    fn flags(&self) -> BsdfFlags {
        BsdfFlags::GLOSSY_REFLECTION | BsdfFlags::GLOSSY_TRANSMISSION | BsdfFlags::TWO_SIDED
    }

    fn eval(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> Rgb {
        let Some(Half { m, eta, reflect }) = self.half(wi, wo) else {
            return Rgb::ZERO;
        };
        let d = self.distr.d(m);
        if d == 0.0 {
            return Rgb::ZERO;
        }
        let (wi_m, wo_m) = (wi.dot(m), wo.dot(m));
        let f = fresnel_dielectric(wi_m, self.eta).0;
        let g = self.distr.g(wi, wo, m);
        let cos_io = (wi.z * wo.z).abs();
        let value = if reflect {
            self.reflectance.eval(sp.uv) * (f * d * g / (4.0 * cos_io))
        } else {
            let scale = match ctx.mode {
                TransportMode::Radiance => 1.0 / (eta * eta),
                TransportMode::Importance => 1.0,
            };
            let denom = wi_m + eta * wo_m;
            let t = scale * (1.0 - f) * d * g * eta * eta * (wi_m * wo_m).abs()
                / (cos_io * denom * denom);
            self.transmittance.eval(sp.uv) * t
        };
        if value.is_finite() {
            value.max(Rgb::ZERO)
        } else {
            Rgb::ZERO
        }
    }

    fn pdf(&self, _: &BsdfContext, _: &ShadingPoint, wi: Vec3, wo: Vec3) -> f32 {
        let Some(Half { m, eta, reflect }) = self.half(wi, wo) else {
            return 0.0;
        };
        let (wi_m, wo_m) = (wi.dot(m), wo.dot(m));
        let jac = if reflect {
            1.0 / (4.0 * wo_m.abs())
        } else {
            refraction_jacobian(wi_m, wo_m, eta)
        };
        let wi_up = if wi.z < 0.0 { -wi } else { wi };
        let pdf_m = self.sampling_distr(wi.z).pdf(wi_up, m);
        let f = fresnel_dielectric(wi_m, self.eta).0;
        let p = pdf_m * if reflect { f } else { 1.0 - f } * jac;
        if p.is_finite() { p.max(0.0) } else { 0.0 }
    }

    fn sample(
        &self,
        ctx: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> Option<BsdfSample> {
        let cos_i = wi.z;
        if !(cos_i != 0.0) {
            return None;
        }
        let sd = self.sampling_distr(cos_i);
        let wi_up = if cos_i < 0.0 { -wi } else { wi };
        let (m, pdf_m) = sd.sample(wi_up, u2);
        if !(pdf_m > 0.0) {
            return None;
        }
        let wi_m = wi.dot(m);
        if !(wi_m * cos_i > 0.0) {
            return None; // a back-facing normal (possible without visible-normal sampling)
        }
        let (f, cos_t, eta_it, eta_ti) = fresnel_dielectric(wi_m, self.eta);
        let (wo, pdf, weight, eta, lobe) = if u1 < f {
            let wo = (2.0 * wi_m * m - wi).normalize();
            if !(wo.z * cos_i > 0.0) {
                return None;
            }
            let pdf = pdf_m * f / (4.0 * wo.dot(m).abs());
            (
                wo,
                pdf,
                self.reflectance.eval(sp.uv),
                1.0,
                BsdfFlags::GLOSSY_REFLECTION,
            )
        } else {
            // Snell at the microfacet: wo = (η_ti (wi·m) + cos θt) m − η_ti wi.
            let wo = ((eta_ti * wi_m + cos_t) * m - eta_ti * wi).normalize();
            if !(wo.z * cos_i < 0.0) {
                return None;
            }
            let pdf = pdf_m * (1.0 - f) * refraction_jacobian(wi_m, wo.dot(m), eta_it);
            let scale = match ctx.mode {
                TransportMode::Radiance => eta_ti * eta_ti,
                TransportMode::Importance => 1.0,
            };
            (
                wo,
                pdf,
                self.transmittance.eval(sp.uv) * scale,
                eta_it,
                BsdfFlags::GLOSSY_TRANSMISSION,
            )
        };
        if !(wo.dot(m) * wo.z > 0.0) {
            return None;
        }
        // f·|cos θo|/pdf: the Fresnel factor and the Jacobians cancel (see the module notes).
        let g_ratio = if self.distr.sample_visible {
            self.distr.smith_g1(wo, m)
        } else {
            self.distr.d(m) * self.distr.g(wi, wo, m) * wi_m.abs() / (pdf_m * cos_i.abs())
        };
        let weight = weight * g_ratio;
        (pdf > 0.0 && pdf.is_finite() && weight.is_finite() && wo.is_finite()).then_some(
            BsdfSample {
                wo,
                weight,
                pdf,
                eta,
                lobe,
            },
        )
    }
}
