//! `roughdielectric`: a rough interface between two dielectrics, such as frosted or etched glass
//! (Mitsuba 3's `roughdielectric`; Walter et al. 2007, "Microfacet Models for Refraction through
//! Rough Surfaces").
//!
//! | parameter                | type              | default    | meaning                              |
//! |--------------------------|-------------------|------------|--------------------------------------|
//! | `distribution`           | string            | `beckmann` | `beckmann` or `ggx`                  |
//! | `alpha`                  | float or texture  | 0.1        | isotropic roughness α                |
//! | `alpha_u`, `alpha_v`     | float or texture  | —          | anisotropic roughness (both, instead of `alpha`) |
//! | `sample_visible`         | boolean           | true       | sample visible normals               |
//! | `int_ior`                | float or string   | `bk7`      | interior index of refraction, or a name from [`crate::ior`] |
//! | `ext_ior`                | float or string   | `air`      | exterior index of refraction         |
//! | `specular_reflectance`   | rgb/float/texture | 1          | scales the reflected light           |
//! | `specular_transmittance` | rgb/float/texture | 1          | scales the transmitted light         |
//!
//! The indices must differ (as in Mitsuba: with equal indices the transmission would be a delta
//! lobe; use `dielectric`). Roughness below 10⁻⁴ is clamped to it (`microfacet`). A roughness
//! texture is read as in `roughconductor` ([`crate::roughconductor::Roughness`]).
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
//! 1/(4|wo·m|) and η²|wo·m|/(wi·m + η wo·m)² (eqs. 14, 17). The weight f·|cos θo|/pdf is then
//! G1(wo, m)·G1(wi)/G1_exact(wi) with visible-normal sampling (G1(wo) for GGX, within 0.31 % of it
//! for Beckmann), D·G·|wi·m|/(pdf_m·|cos θi|) otherwise (with Walter's widened sampling
//! roughness α·(1.2 − 0.2√|cos θi|), §5.3, as Mitsuba).
//!
//! Precision (what differs from Mitsuba's f32 code, and why):
//! - the half vector and its dot products are computed in f64 from the f32 directions
//!   (renormalized), with the well-conditioned forms wi·m = wo·m = |h|/2 for reflection and
//!   (wi·m + η wo·m)² = |h|² for refraction: in f32, 1 + wi·wo loses all its digits when both
//!   directions are near the horizon or η ≈ 1 (|h| → 0), and pdf values moved by percents
//!   (Mitsuba 3.9.1's pdf is 3 % off at α = 0.2, η = 1.01, θi = 89.9°, and its f and pdf
//!   are off by factors at α = 10⁻⁴, θi = 89.99°);
//! - a sample's pdf and weight are those of the f32 direction it returns, evaluated by the same
//!   code as `eval` and `pdf`: at grazing incidence and α ≈ 10⁻⁴ rounding wo to f32 moves its
//!   half vector by more than α, so the sampled normal's own values described another direction
//!   (only where η is within ~10⁻⁴ of 1 does the f32 direction not determine its normal at all;
//!   there the sample keeps its normal's values, as Mitsuba);
//! - with visible normals the pdf uses the exact Smith G1(wi) ([`MicrofacetDistribution::
//!   g1_exact`]), the normalization of the normals actually drawn; Mitsuba's pdf uses Walter's
//!   rational fit for Beckmann and is 0.3 % off its sampler at some angles (`eval` keeps the
//!   fit, as Mitsuba: f is Mitsuba's to f32 precision).
//!
//! ```xml
//! <bsdf type="roughdielectric">
//!     <string name="distribution" value="ggx"/><float name="alpha" value="0.2"/>
//! </bsdf>
//! ```

use crate::dielectric::{read_eta, read_scale};
use crate::fresnel::fresnel_dielectric;
use crate::microfacet::MicrofacetDistribution;
use crate::roughconductor::{Roughness, read_roughness};
use glam::{DVec3, Vec2, Vec3};
use luz_core::Rgb;
use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, BsdfSample, ShadingPoint, TransportMode};
use luz_core::props::{Props, Result};
use luz_core::texture::RgbParam;
use std::sync::Arc;

pub struct RoughDielectric {
    /// η = int_ior / ext_ior.
    pub eta: f32,
    pub distr: MicrofacetDistribution,
    /// With a roughness texture, `distr` holds the kind and sampling only.
    pub roughness: Roughness,
    pub reflectance: RgbParam,
    pub transmittance: RgbParam,
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Bsdf>> {
    let (distr, roughness) = read_roughness(props)?;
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
        roughness,
        reflectance: reflectance.into(),
        transmittance: transmittance.into(),
    }))
}

/// A pair (wi, wo) seen through the one microfacet that connects them, in f64.
struct Half {
    /// The generalized half vector, oriented up (rounded to f32 for D and Λ, which depend on
    /// its slopes only: those keep their relative precision).
    m: Vec3,
    /// wi·m and wo·m (signed).
    wi_m: f64,
    wo_m: f64,
    /// |cos θi|, |cos θo|.
    cos_i: f64,
    cos_o: f64,
    /// η_t/η_i of the interface seen from `wi`'s side (also for reflection pairs).
    eta: f64,
    /// |h|² for h = wi + η wo: (wi·m + η wo·m)², the refraction Jacobian's denominator.
    h2: f64,
    reflect: bool,
}

/// What the pairs (wi, ·) of one vertex share (its evaluation and its sample).
struct Incident {
    wi: Vec3,
    /// wi/|wi| in f64 ([`Interface::half`]'s); `None` where |wi| is 0 or not finite.
    unit: Option<DVec3>,
    /// wi·(1/|wi|) in f64 (`sample`'s).
    unit_normalized: DVec3,
    /// Smith's G1(wi) of the model ([`Interface::g1`]).
    g1: f64,
    /// [`MicrofacetDistribution::g1_exact`] of wi with visible normals (else unused).
    g1_exact: f64,
}

/// The Fresnel reflectance F(θ) of the interface at one cosine (its f32 bits), for
/// [`Interface::values`] to reuse where its half vector's cosine rounds to the same f32: the
/// sampled normal's and that of the sample's f32 direction mostly do.
#[derive(Clone, Copy)]
struct KnownFresnel {
    cos: u32,
    f: f32,
}

/// What `eval`, `pdf` and `sample` share for one pair: f without the texture (the transport
/// mode's (1/η)² included), and the pdf.
struct Lobe {
    f: f64,
    pdf: f64,
    reflect: bool,
}

impl RoughDielectric {
    pub fn new(eta: f32, distr: MicrofacetDistribution) -> Self {
        RoughDielectric {
            eta,
            distr,
            roughness: Roughness::Constant,
            reflectance: RgbParam::constant(Rgb::ONE),
            transmittance: RgbParam::constant(Rgb::ONE),
        }
    }

    /// The interface at `sp`: the roughness looked up for a texture (the constant
    /// distribution itself otherwise).
    #[inline]
    fn interface(&self, sp: &ShadingPoint) -> Interface {
        Interface {
            eta: self.eta,
            distr: self.roughness.at(&self.distr, sp),
        }
    }

    /// [`Bsdf::eval_pdf`] through the interface at `sp`, for the incident direction `inc`.
    #[inline(always)]
    fn eval_pdf_with(
        &self,
        it: &Interface,
        inc: &Incident,
        ctx: &BsdfContext,
        sp: &ShadingPoint,
        wo: Vec3,
    ) -> (Rgb, f32) {
        it.lobe(ctx.mode, inc, wo, None)
            .map_or((Rgb::ZERO, 0.0), |l| (self.value(sp, &l), l.pdf as f32))
    }

    /// f of a lobe times its reflectance or transmittance texture; 0 where not finite.
    fn value(&self, sp: &ShadingPoint, l: &Lobe) -> Rgb {
        let tex = if l.reflect {
            self.reflectance.eval(sp.uv)
        } else {
            self.transmittance.eval(sp.uv)
        };
        let value = tex * l.f as f32;
        if crate::all_finite(value) {
            value.max(Rgb::ZERO)
        } else {
            Rgb::ZERO
        }
    }


    /// [`Bsdf::sample`] through the interface at `sp`, for the incident direction `inc`.
    #[inline(always)]
    fn sample_with(
        &self,
        it: &Interface,
        inc: &Incident,
        ctx: &BsdfContext,
        sp: &ShadingPoint,
        u1: f32,
        u2: Vec2,
    ) -> Option<BsdfSample> {
        let wi = inc.wi;
        let cos_i = wi.z;
        if !(cos_i != 0.0) {
            return None;
        }
        let sd = it.sampling_distr(cos_i);
        let wi_up = if cos_i < 0.0 { -wi } else { wi };
        // The normal only: the pdf and weight are those of the direction derived from it
        // (`lobe` below), so the sampler's own density of m would be discarded.
        // (Where D or G1 underflows f32, `lobe` evaluates the pair in f64.)
        let m = sd.sample_facing_normal(wi_up, u2)?;
        // The outgoing direction in f64, rounded once.
        let (wi_d, m_d) = (inc.unit_normalized, m.as_dvec3().normalize());
        let wi_m = wi_d.dot(m_d);
        if !(wi_m * cos_i as f64 > 0.0) {
            return None; // a back-facing normal (possible without visible-normal sampling)
        }
        let (f, _, eta_it, _) = fresnel_dielectric(wi_m as f32, self.eta);
        let reflect = u1 < f;
        let wo = if reflect {
            2.0 * wi_m * m_d - wi_d
        } else {
            // Snell at the microfacet: wo = (η_ti (wi·m) − sign(wi·m) cos θt) m − η_ti wi.
            let eta_ti = if cos_i > 0.0 {
                1.0 / self.eta as f64
            } else {
                self.eta as f64
            };
            let sin2_t = eta_ti * eta_ti * (1.0 - wi_m * wi_m);
            if !(sin2_t < 1.0) {
                return None; // total internal reflection (F = 1: not reached for u1 < 1)
            }
            let cos_t = (1.0 - sin2_t).sqrt().copysign(wi_m);
            (eta_ti * wi_m - cos_t) * m_d - eta_ti * wi_d
        };
        let wo_d = wo.normalize();
        let wo = wo_d.as_vec3();
        if !(crate::all_finite(wo) && (wo.z * cos_i > 0.0) == reflect && wo.z != 0.0) {
            return None;
        }
        // The pdf and the weight of the direction returned, as `pdf` and `eval` see it. Only
        // where its f32 rounding hides the normal (|h| = |wi + η wo| comparable to 1e-7/α:
        // in practice η within 1e-4 of 1, whose transmission lobe is that narrow) are they
        // those of the sampled normal.
        let known = Some(KnownFresnel {
            cos: (wi_m as f32).to_bits(),
            f,
        });
        let l = match it.lobe(ctx.mode, inc, wo, known) {
            Some(l) if l.pdf > 0.0 && l.reflect == reflect => l,
            _ => it.lobe_through(ctx.mode, inc, [wi_d, wo_d, m_d], wo, reflect, known)?,
        };
        if !(l.pdf > 0.0) {
            return None;
        }
        let (tex, eta, lobe) = if reflect {
            (
                self.reflectance.eval(sp.uv),
                1.0,
                BsdfFlags::GLOSSY_REFLECTION,
            )
        } else {
            (
                self.transmittance.eval(sp.uv),
                eta_it,
                BsdfFlags::GLOSSY_TRANSMISSION,
            )
        };
        let weight = tex * (l.f * wo.z.abs() as f64 / l.pdf) as f32;
        let pdf = l.pdf as f32;
        (pdf > 0.0 && crate::all_finite(weight)).then_some(BsdfSample {
            wo,
            weight,
            pdf,
            eta,
            lobe,
        })
    }
}

/// The rough interface at one shading point (η and the distribution, the roughness looked
/// up): what `eval`, `pdf` and `sample` evaluate, without the textures.
#[derive(Clone, Copy)]
struct Interface {
    eta: f32,
    distr: MicrofacetDistribution,
}

impl Interface {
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

    /// What every pair with the incident direction `wi` shares (see [`Incident`]).
    // Always inlined: it stayed out of line (five callers).
    #[inline(always)]
    fn incident(&self, wi: Vec3) -> Incident {
        let w = wi.as_dvec3();
        let len = w.length();
        Incident {
            wi,
            unit: (len > 0.0 && len.is_finite()).then(|| w / len),
            // glam's `normalize`: w times 1/|w|.
            unit_normalized: w * (1.0 / len),
            g1: self.g1(wi),
            g1_exact: if self.distr.sample_visible {
                self.distr.g1_exact(wi)
            } else {
                0.0
            },
        }
    }

    /// The half vector of (wi, wo), or `None` when the pair cannot come from one microfacet
    /// (a direction in the tangent plane, a degenerate half vector, a back-facing facet).
    #[inline]
    fn half(&self, inc: &Incident, wo: Vec3) -> Option<Half> {
        let wi = inc.unit?;
        let wo = wo.as_dvec3();
        let lo = wo.length();
        if !(lo > 0.0 && lo.is_finite()) {
            return None;
        }
        let wo = wo / lo;
        let (cos_i, cos_o) = (wi.z, wo.z);
        if !(cos_i != 0.0 && cos_o != 0.0) {
            return None;
        }
        let reflect = cos_i * cos_o > 0.0;
        let eta = if cos_i > 0.0 {
            self.eta as f64
        } else {
            1.0 / self.eta as f64
        };
        let h = if reflect { wi + wo } else { wi + wo * eta };
        let h2 = h.length_squared();
        if !(h2 > 0.0) {
            return None;
        }
        let len = h2.sqrt();
        let m: DVec3 = if h.z < 0.0 { -h / len } else { h / len };
        let (wi_m, wo_m) = if reflect {
            // wi·h = wo·h = |h|²/2 for unit wi, wo; the sign is the side both are on.
            let c = (0.5 * len).copysign(cos_i);
            (c, c)
        } else {
            (wi.dot(m), wo.dot(m))
        };
        // Each direction must see the front of m from its own side.
        if !(wi_m * cos_i > 0.0 && wo_m * cos_o > 0.0) {
            return None;
        }
        Some(Half {
            m: m.as_vec3(),
            wi_m,
            wo_m,
            cos_i: cos_i.abs(),
            cos_o: cos_o.abs(),
            eta,
            h2,
            reflect,
        })
    }

    /// Smith's G1 of the model (Mitsuba's: Walter's fit for Beckmann) for a direction whose
    /// orientation against m was checked in f64 by [`Self::half`].
    fn g1(&self, v: Vec3) -> f64 {
        1.0 / (1.0 + self.distr.lambda(v) as f64)
    }

    /// f (without the texture) and the pdf of the pair, or `None` where both are 0.
    fn lobe(
        &self,
        mode: TransportMode,
        inc: &Incident,
        wo: Vec3,
        known: Option<KnownFresnel>,
    ) -> Option<Lobe> {
        let h = self.half(inc, wo)?;
        // D before the call: where it is 0 (most light directions seen through a near-specular
        // interface) the pair has no values.
        self.values(mode, inc, wo, &h, self.d_of(&h)?, known)
    }

    /// D(m) of the pair's microfacet in f64; `None` where it is 0 (no f, no pdf).
    #[inline(always)]
    fn d_of(&self, h: &Half) -> Option<f64> {
        let d = self.distr.d(h.m) as f64;
        (d != 0.0).then_some(d)
    }

    /// [`Self::lobe`] of the pair (wi, wo) (unit, in f64, with `wo` rounded to f32) through
    /// the sampled normal m ([`Self::half_through`]): the rare sample whose f32 direction no
    /// longer determines its normal. Out of line, so that [`Self::values`] is inlined into
    /// `lobe` only.
    #[cold]
    #[inline(never)]
    fn lobe_through(
        &self,
        mode: TransportMode,
        inc: &Incident,
        [wi_d, wo_d, m_d]: [DVec3; 3],
        wo: Vec3,
        reflect: bool,
        known: Option<KnownFresnel>,
    ) -> Option<Lobe> {
        let h = self.half_through(wi_d, wo_d, m_d, reflect)?;
        self.values(mode, inc, wo, &h, self.d_of(&h)?, known)
    }

    /// The pair (wi, wo) through a given microfacet normal `m` (unit, oriented up), in f64:
    /// for a sample whose f32 direction no longer determines its normal (see `sample`).
    fn half_through(&self, wi: DVec3, wo: DVec3, m: DVec3, reflect: bool) -> Option<Half> {
        let eta = if wi.z > 0.0 {
            self.eta as f64
        } else {
            1.0 / self.eta as f64
        };
        let (wi_m, wo_m) = (wi.dot(m), wo.dot(m));
        if !(wi_m * wi.z > 0.0 && wo_m * wo.z > 0.0 && wo.z != 0.0) {
            return None;
        }
        let d = wi_m + eta * wo_m;
        Some(Half {
            m: m.as_vec3(),
            wi_m,
            wo_m,
            cos_i: wi.z.abs(),
            cos_o: wo.z.abs(),
            eta,
            h2: d * d,
            reflect,
        })
    }

    /// Density (per solid angle of m) with which `sample` draws the normal `m` for `inc`, given
    /// wi·m (signed, facing wi's side) and the model's D(m) = `d`: the exact visible-normal
    /// density D·G1(wi)·|wi·m|/|cos θi| with the exact G1 (see the module notes), or D·cos θm
    /// of the widened distribution.
    #[inline(always)]
    fn normal_pdf(&self, inc: &Incident, m: Vec3, wi_m: f64, d: f64) -> f64 {
        if self.distr.sample_visible {
            d * inc.g1_exact * wi_m.abs() / (inc.wi.z as f64).abs()
        } else {
            self.sampling_distr(inc.wi.z).d(m) as f64 * m.z as f64
        }
    }

    /// f and the pdf of `h`, the pair (wi, wo) and its microfacet, given `d` = D(m) ≠ 0
    /// ([`Self::d_of`]). Inlined into its two callers, `lobe` and the cold `lobe_through`: the
    /// half vector then stays in registers.
    #[inline(always)]
    fn values(
        &self,
        mode: TransportMode,
        inc: &Incident,
        wo: Vec3,
        h: &Half,
        d: f64,
        known: Option<KnownFresnel>,
    ) -> Option<Lobe> {
        let cos = h.wi_m as f32;
        let f_r = match known {
            Some(k) if k.cos == cos.to_bits() => k.f,
            _ => fresnel_dielectric(cos, self.eta).0,
        } as f64;
        let g = inc.g1 * self.g1(wo);
        let pdf_m = self.normal_pdf(inc, h.m, h.wi_m, d);
        let (f, pdf) = if h.reflect {
            (
                f_r * d * g / (4.0 * h.cos_i * h.cos_o),
                pdf_m * f_r / (4.0 * h.wo_m.abs()),
            )
        } else {
            let eta2 = h.eta * h.eta;
            let scale = match mode {
                TransportMode::Radiance => 1.0 / eta2,
                TransportMode::Importance => 1.0,
            };
            (
                scale * (1.0 - f_r) * d * g * eta2 * (h.wi_m * h.wo_m).abs()
                    / (h.cos_i * h.cos_o * h.h2),
                pdf_m * (1.0 - f_r) * eta2 * h.wo_m.abs() / h.h2,
            )
        };
        // x ≥ 0 excludes NaN, and a finite f32 rounding excludes ∞ and values beyond f32.
        let ok = |x: f64| x >= 0.0 && (x as f32).is_finite();
        (ok(f) && ok(pdf)).then_some(Lobe {
            f,
            pdf,
            reflect: h.reflect,
        })
    }
}

impl Bsdf for RoughDielectric {
    fn flags(&self) -> BsdfFlags {
        BsdfFlags::GLOSSY_REFLECTION | BsdfFlags::GLOSSY_TRANSMISSION | BsdfFlags::TWO_SIDED
    }

    fn eval(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> Rgb {
        let it = self.interface(sp);
        it.lobe(ctx.mode, &it.incident(wi), wo, None)
            .map_or(Rgb::ZERO, |l| self.value(sp, &l))
    }

    /// `(eval, pdf)` from one roughness lookup, half vector, D, G and Fresnel: the bits of
    /// [`Bsdf::eval`] and [`Bsdf::pdf`], which compute the same [`Lobe`].
    fn eval_pdf(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        let it = self.interface(sp);
        self.eval_pdf_with(&it, &it.incident(wi), ctx, sp, wo)
    }

    fn pdf(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> f32 {
        let it = self.interface(sp);
        it.lobe(ctx.mode, &it.incident(wi), wo, None)
            .map_or(0.0, |l| l.pdf as f32)
    }

    fn sample(
        &self,
        ctx: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> Option<BsdfSample> {
        let it = self.interface(sp);
        self.sample_with(&it, &it.incident(wi), ctx, sp, u1, u2)
    }

    /// Both through one interface (one roughness lookup) and one [`Incident`].
    fn eval_pdf_sample(
        &self,
        ctx: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        wo: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> ((Rgb, f32), Option<BsdfSample>) {
        let it = self.interface(sp);
        let inc = it.incident(wi);
        let s = self.sample_with(&it, &inc, ctx, sp, u1, u2);
        (self.eval_pdf_with(&it, &inc, ctx, sp, wo), s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::microfacet::MicrofacetKind;
    use crate::microfacet::tests::integrate_hemisphere;
    use luz_core::rng::Sampler;

    fn dir(theta_deg: f64, phi: f64) -> Vec3 {
        let (s, c) = theta_deg.to_radians().sin_cos();
        Vec3::new((s * phi.cos()) as f32, (s * phi.sin()) as f32, c as f32)
    }

    fn model(kind: MicrofacetKind, au: f32, av: f32, eta: f32) -> RoughDielectric {
        RoughDielectric::new(eta, MicrofacetDistribution::new(kind, au, av, true))
    }

    /// The pdf of (wi, wo) written out in f64 from its definition for isotropic GGX, with the
    /// naive half vector normalize(wi + η wo): f64 has the digits that f32 lacks for it.
    fn ggx_pdf_reference(alpha: f64, eta: f32, wi: Vec3, wo: Vec3) -> f64 {
        let (wi, wo) = (wi.as_dvec3().normalize(), wo.as_dvec3().normalize());
        let reflect = wi.z * wo.z > 0.0;
        let e = if wi.z > 0.0 {
            eta as f64
        } else {
            1.0 / eta as f64
        };
        let h = if reflect { wi + wo } else { wi + e * wo };
        let m = h.normalize() * h.z.signum();
        let (wi_m, wo_m) = (wi.dot(m), wo.dot(m));
        if !(wi_m * wi.z > 0.0 && wo_m * wo.z > 0.0) {
            return 0.0;
        }
        let a2 = alpha * alpha;
        let s = (m.x * m.x + m.y * m.y) / a2 + m.z * m.z;
        let d = 1.0 / (std::f64::consts::PI * a2 * s * s);
        let t2 = (wi.x * wi.x + wi.y * wi.y) / (wi.z * wi.z);
        let g1 = 2.0 / (1.0 + (1.0 + a2 * t2).sqrt());
        let pdf_m = d * g1 * wi_m.abs() / wi.z.abs();
        let f = fresnel_dielectric(wi_m as f32, eta).0 as f64;
        if reflect {
            pdf_m * f / (4.0 * wo_m.abs())
        } else {
            let denom = wi_m + e * wo_m;
            pdf_m * (1.0 - f) * e * e * wo_m.abs() / (denom * denom)
        }
    }

    /// Root cause 1 (bsdf_registry: "at θi = 89.9° sample.pdf differs from pdf() by 0.4 %"):
    /// in f32, 1 + wi·wo and wi·m + η wo·m cancel when both directions are near the horizon in
    /// reflection or η ≈ 1 in refraction, and pdf() was off by up to 3 %. It now matches the
    /// definition evaluated in f64 to 1e-5 at the directions the sampler produces there.
    #[test]
    fn pdf_keeps_its_digits_where_the_half_vector_is_short() {
        let ctx = BsdfContext::default();
        let sp = ShadingPoint::default();
        let mut rng = Sampler::new(3, 1);
        let mut worst = 0.0f64;
        for (alpha, eta) in [
            (0.2f32, 1.01f32),
            (0.05, 1.01),
            (0.3, 1.5),
            (0.2, 1.0 / 1.01),
        ] {
            let b = model(MicrofacetKind::Ggx, alpha, alpha, eta);
            for theta in [89.9, 89.0, 90.1, 91.0, 60.0] {
                let wi = dir(theta, 0.7);
                for _ in 0..3000 {
                    let Some(s) = b.sample(&ctx, &sp, wi, rng.next_1d(), rng.next_2d()) else {
                        continue;
                    };
                    let p = b.pdf(&ctx, &sp, wi, s.wo) as f64;
                    let r = ggx_pdf_reference(alpha as f64, eta, wi, s.wo);
                    let e = (p - r).abs() / r;
                    worst = worst.max(e);
                    assert!(
                        e < 1e-5,
                        "α={alpha} η={eta} θ={theta} wo={}: {p} vs {r}",
                        s.wo
                    );
                }
            }
        }
        eprintln!("largest relative pdf error: {worst:.2e}");
    }

    /// Root cause 2 (bsdf_registry: "at θi = 89.99° sample() returns directions where eval()
    /// and pdf() are 0"): at α ≈ 1e-4 and cos θi ≈ 1.7e-4, rounding the sampled direction to f32
    /// moves its half vector by more than α, so values computed at the sampled normal described
    /// another direction. A sample now reports the pdf and weight of the direction it returns.
    #[test]
    fn grazing_samples_are_evaluated_where_they_land() {
        let ctx = BsdfContext::default();
        let sp = ShadingPoint::default();
        let mut rng = Sampler::new(5, 2);
        for (alpha, eta) in [(1e-4f32, 1.5f32), (1e-3, 2.42), (1e-4, 1.0 / 1.5)] {
            for kind in [MicrofacetKind::Beckmann, MicrofacetKind::Ggx] {
                let b = model(kind, alpha, alpha, eta);
                for theta in [89.99, 90.01, 89.9] {
                    let wi = dir(theta, 0.7);
                    let mut n = 0;
                    for _ in 0..3000 {
                        let Some(s) = b.sample(&ctx, &sp, wi, rng.next_1d(), rng.next_2d()) else {
                            continue;
                        };
                        n += 1;
                        let f = b.eval(&ctx, &sp, wi, s.wo).x as f64;
                        let p = b.pdf(&ctx, &sp, wi, s.wo) as f64;
                        let w = f * s.wo.z.abs() as f64 / p;
                        let case = format!("{kind:?} α={alpha} η={eta} θ={theta} wo={}", s.wo);
                        assert!(p > 0.0 && f > 0.0, "{case}: f = {f}, pdf = {p}");
                        assert!(
                            ((s.pdf as f64 - p) / p).abs() < 1e-6,
                            "{case}: {} vs {p}",
                            s.pdf
                        );
                        assert!(
                            ((s.weight.x as f64 - w) / w).abs() < 1e-5,
                            "{case}: weight {} vs {w}",
                            s.weight.x
                        );
                    }
                    assert!(n > 2500, "{kind:?} α={alpha} θ={theta}: {n} samples");
                }
            }
        }
    }

    /// Where η is so close to 1 that the returned f32 direction no longer determines its normal
    /// (|wi + η wo| ≈ 1e-6), the sample keeps the values of the normal it drew instead of being
    /// dropped: the interface still transmits (almost) everything, with finite values.
    #[test]
    fn nearly_index_matched_samples_are_kept() {
        let ctx = BsdfContext::default();
        let sp = ShadingPoint::default();
        let mut rng = Sampler::new(8, 8);
        for eta in [1.0 + 1e-6f32, 1.0 / (1.0 + 1e-6)] {
            let b = model(MicrofacetKind::Beckmann, 1e-3, 1e-3, eta);
            let wi = dir(50.0, 0.3);
            let mut sum = 0.0;
            for _ in 0..10_000 {
                if let Some(s) = b.sample(&ctx, &sp, wi, rng.next_1d(), rng.next_2d()) {
                    assert!(s.pdf > 0.0 && s.pdf.is_finite() && s.weight.is_finite());
                    sum += s.weight.x as f64;
                }
            }
            // Weights G1(wo) ≈ 1: the albedo is that of a smooth interface, 1.
            assert!(sum > 9_950.0, "η = {eta}: albedo {}", sum / 1e4);
        }
    }

    /// Root cause 3 (bsdf_registry: "more failed draws than 1 − ∫pdf allows", ∫pdf = 1.0012 at
    /// θi = 89°): the visible normals are drawn with the exact Smith normalization, but Walter's
    /// rational G1 in the pdf is up to 0.3 % off it for Beckmann. The density of the normals
    /// now integrates to 1 over the hemisphere (to the quadrature's 2e-4) at the angles where
    /// the fit errs most (a = 1/(α tan θi) ≈ 0.087, 1.15, 1.34, and anisotropic).
    #[test]
    fn normal_density_integrates_to_one() {
        let cases = [
            (MicrofacetKind::Beckmann, 0.2f32, 0.2f32, 89.0, 0.4),
            (MicrofacetKind::Beckmann, 0.5, 0.5, 60.0, 1.0),
            (MicrofacetKind::Beckmann, 0.2, 0.2, 75.0, 2.0),
            (MicrofacetKind::Beckmann, 0.1, 0.5, 85.0, 0.4),
            (MicrofacetKind::Ggx, 0.2, 0.2, 89.0, 0.4),
        ];
        for (kind, au, av, theta, phi) in cases {
            let b = model(kind, au, av, 1.5);
            for side in [1.0f32, -1.0] {
                let wi = dir(theta, phi) * Vec3::new(1.0, 1.0, side);
                let alpha = ((au * av) as f64).sqrt();
                let total = integrate_hemisphere(alpha, 1600, 512, |m| {
                    let wi_m = wi.as_dvec3().dot(m.as_dvec3());
                    if wi_m * wi.z as f64 > 0.0 {
                        let it = b.interface(&ShadingPoint::default());
                        it.normal_pdf(&it.incident(wi), m, wi_m, it.distr.d(m) as f64)
                    } else {
                        0.0
                    }
                });
                assert!(
                    (total - 1.0).abs() < 2e-4,
                    "{kind:?} α=({au},{av}) θ={theta} side={side}: ∫ = {total}"
                );
            }
        }
    }
}
