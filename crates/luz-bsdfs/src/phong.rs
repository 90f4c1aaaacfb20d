//! `phong`: the modified Phong model, normalized (Lafortune & Willems 1994, "Using the modified
//! Phong reflectance model for physically based rendering", eq. 4):
//!
//! f(wi, wo) = Kd/π + Ks·(n+2)/(2π)·max(0, R(wi)·wo)^n,  R(wi) = (−wi.x, −wi.y, wi.z).
//!
//! | parameter              | type              | default | meaning                          |
//! |------------------------|-------------------|---------|----------------------------------|
//! | `diffuse_reflectance`  | rgb/float/texture | 0.5     | Kd                               |
//! | `specular_reflectance` | rgb/float/texture | 0.2     | Ks                               |
//! | `exponent`             | float             | 30      | n ≥ 0 (larger: sharper highlight) |
//!
//! The normalization makes the specular albedo exactly Ks at normal incidence and less elsewhere
//! (the lobe is cut by the horizon), so Kd + Ks ≤ 1 conserves energy; a larger sum loads with a
//! warning. One-sided, as Mitsuba 3's `diffuse`: black unless both directions are above the
//! surface. Mitsuba 3 has no such plugin; `validation/mitsuba_plugins.py` adds one with the same
//! formulas and parameter names.
//!
//! Sampling picks the specular lobe with probability lum(Ks)/(lum(Kd) + lum(Ks)), then draws a
//! cosine-power lobe (n+1)/(2π)·cos^n around R(wi), or a cosine-weighted hemisphere direction;
//! the pdf is the mixture of both, so MIS stays exact. cos^n is evaluated as exp(n·ln1p(−d))
//! with d = 1 − R·wo = |R − wo|²/2 (`simd_math::pow_one_minus`, f32 from d itself): no overflow
//! or lost precision up to n ~ 1e7 (relative error (3 + 4·|n·ln(1 − d)|) ulp).
//!
//! This file also holds what the four classic models (`phong`, `blinn`, `ward`, `cooktorrance`)
//! share: parameter reading, the two-lobe sample skeleton and, for tests, a checking kit.
//!
//! ```xml
//! <bsdf type="phong">
//!     <rgb name="diffuse_reflectance" value="0.4, 0.1, 0.1"/>
//!     <float name="specular_reflectance" value="0.3"/>
//!     <float name="exponent" value="100"/>
//! </bsdf>
//! ```

use glam::{DVec3, Vec2, Vec3};
use luz_core::Rgb;
use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, BsdfSample, ShadingPoint};
use luz_core::props::{Props, Result};
use luz_core::sampling::square_to_cosine_hemisphere;
use luz_core::texture::{RgbParam, Texture};
use std::f64::consts::{FRAC_1_PI, PI};
use std::sync::Arc;

pub struct Phong {
    colours: Colours,
    n: f64,
    /// The value's normalization (n+2)/(2π) and the density's (n+1)/(2π), computed once.
    f_norm: f64,
    pdf_norm: f64,
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Bsdf>> {
    let (kd, ks) = read_kd_ks(props, 0.2)?;
    let n = read_exponent(props)?;
    Ok(Arc::new(Phong {
        colours: Colours::new(kd, ks),
        n,
        f_norm: (n + 2.0) / (2.0 * PI),
        pdf_norm: (n + 1.0) / (2.0 * PI),
    }))
}

impl Phong {
    /// `eval_pdf` for unit wi, wo above the surface, given the colours and the specular
    /// probability at the shading point.
    #[inline]
    fn values(&self, at: Lit, wi: DVec3, wo: DVec3) -> (Rgb, f32) {
        let lobe = self.lobe(wi, wo);
        (at.value(self.f_norm * lobe), mix_pdf(at.ps, wo, self.pdf_norm * lobe))
    }

    /// max(0, R(wi)·wo)^n for unit wi, wo.
    #[inline]
    fn lobe(&self, wi: DVec3, wo: DVec3) -> f64 {
        let r = DVec3::new(-wi.x, -wi.y, wi.z);
        // 1 − r·wo = |r − wo|²/2 for unit vectors, accurate where cos^n needs it (near 1).
        let d = 0.5 * (r - wo).length_squared();
        if !(d < 1.0) {
            return 0.0;
        }
        // (1 − d)^n in f32 from d itself (within 4.8e-6 relatively where it exceeds 1e-4).
        luz_core::simd_math::pow_one_minus(d as f32, self.n as f32) as f64
    }
}

impl Bsdf for Phong {
    fn flags(&self) -> BsdfFlags {
        BsdfFlags::DIFFUSE_REFLECTION | BsdfFlags::GLOSSY_REFLECTION
    }

    fn eval(&self, _: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> Rgb {
        if !(wi.z > 0.0 && wo.z > 0.0) {
            return Rgb::ZERO;
        }
        let spec = self.f_norm * self.lobe(unit(wi), unit(wo));
        let (kd, ks) = self.colours.eval(sp);
        to_rgb(kd.as_dvec3() * FRAC_1_PI + ks.as_dvec3() * spec)
    }

    fn pdf(&self, _: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> f32 {
        if !(wi.z > 0.0 && wo.z > 0.0) {
            return 0.0;
        }
        let (wi, wo) = (unit(wi), unit(wo));
        let spec = self.pdf_norm * self.lobe(wi, wo);
        mix_pdf(self.colours.spec_probability(sp), wo, spec)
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
            let r = DVec3::new(-wi.x, -wi.y, wi.z);
            // cos α = ξ^(1/(n+1)), ξ = 1 − u ∈ (0, 1]; 1 − cos α kept exactly for large n.
            let one_minus_cos = one_minus_root(u.x, self.n);
            let cos_a = 1.0 - one_minus_cos;
            let sin_a = (one_minus_cos * (2.0 - one_minus_cos)).max(0.0).sqrt();
            let (sin_p, cos_p) = luz_core::simd_math::sin_cos_turns(u.y);
            let (s, t) = r.any_orthonormal_pair();
            Some(s * (sin_a * cos_p as f64) + t * (sin_a * sin_p as f64) + r * cos_a)
        };
        sample_two_lobes(at.ps, u1, u2, spec, |wo| self.values(at, wi, unit(wo)))
    }
}

// ---- shared by the classic models ----

/// The diffuse and specular colours Kd and Ks, and the probability of sampling the specular
/// lobe that they give. With both constant (the usual case) the probability is computed once,
/// at load: the same expression of the same values as per lookup, so the same bits.
pub(crate) struct Colours {
    kd: RgbParam,
    ks: RgbParam,
    /// [`Lit`] of constant colours, computed once.
    constant: Option<Lit>,
}

/// The colours at a shading point as the evaluations use them: Kd/π and Ks in f64, and the
/// specular lobe's probability.
#[derive(Clone, Copy)]
pub(crate) struct Lit {
    kd_over_pi: DVec3,
    ks: DVec3,
    pub(crate) ps: f64,
}

impl Lit {
    fn new(kd: Rgb, ks: Rgb) -> Self {
        Lit {
            kd_over_pi: kd.as_dvec3() * FRAC_1_PI,
            ks: ks.as_dvec3(),
            ps: spec_probability(lum(kd), lum(ks)),
        }
    }

    /// f = Kd/π + Ks·`spec` for the specular lobe's value `spec`, in f32.
    #[inline]
    pub(crate) fn value(&self, spec: f64) -> Rgb {
        to_rgb(self.kd_over_pi + self.ks * spec)
    }
}

impl Colours {
    pub(crate) fn new(kd: Arc<dyn Texture>, ks: Arc<dyn Texture>) -> Self {
        let (kd, ks): (RgbParam, RgbParam) = (kd.into(), ks.into());
        let constant = match (kd.constant(), ks.constant()) {
            (Some(d), Some(s)) => Some(Lit::new(d, s)),
            _ => None,
        };
        Colours { kd, ks, constant }
    }

    /// (Kd, Ks) at `sp`.
    #[inline]
    pub(crate) fn eval(&self, sp: &ShadingPoint) -> (Rgb, Rgb) {
        (self.kd.eval(sp.uv), self.ks.eval(sp.uv))
    }

    /// The colours and the probability of the specular lobe at `sp`.
    #[inline]
    pub(crate) fn at(&self, sp: &ShadingPoint) -> Lit {
        self.constant.unwrap_or_else(|| {
            let (kd, ks) = self.eval(sp);
            Lit::new(kd, ks)
        })
    }

    /// The probability of the specular lobe at `sp`.
    #[inline]
    pub(crate) fn spec_probability(&self, sp: &ShadingPoint) -> f64 {
        self.at(sp).ps
    }
}

/// 1 − ξ^(1/(n+1)) for ξ = 1 − u, the cosine-power lobe's 1 − cos θ: −expm1(ln ξ/(n + 1)),
/// exact (not 1 minus a rounded cosine) for the sharpest lobes, in f32 by `simd_math` (1 − u is
/// exact for the samplers' u; ln within 2 ulp, expm1 within 1.5 ulp).
#[inline]
pub(crate) fn one_minus_root(u: f32, n: f64) -> f64 {
    use luz_core::simd_math::{exp_m1, ln};
    -exp_m1(ln(1.0 - u) / (n as f32 + 1.0)) as f64
}

/// Rec. 709 luminance (Mitsuba 3's `luminance`), never negative.
pub(crate) fn lum(c: Rgb) -> f64 {
    (0.212671 * c.x as f64 + 0.715160 * c.y as f64 + 0.072169 * c.z as f64).max(0.0)
}

/// A direction in f64, normalized: the models compute in double precision.
pub(crate) fn unit(v: Vec3) -> DVec3 {
    v.as_dvec3().normalize()
}

/// `wi` mirrored about the sampled half vector `h`, or `None` when `h` faces away from `wi`.
pub(crate) fn reflect_about(wi: DVec3, h: DVec3) -> Option<DVec3> {
    let d = wi.dot(h);
    (d > 0.0).then(|| 2.0 * d * h - wi)
}

/// Back to f32, saturating values too large for it (only reachable for cosines below ~1e-20).
pub(crate) fn to_rgb(v: DVec3) -> Rgb {
    v.max(DVec3::ZERO)
        .min(DVec3::splat(f32::MAX as f64))
        .as_vec3()
}

/// Probability of sampling the specular lobe from the two lobes' weights.
pub(crate) fn spec_probability(w_diffuse: f64, w_spec: f64) -> f64 {
    if w_diffuse + w_spec > 0.0 {
        w_spec / (w_diffuse + w_spec)
    } else {
        0.0
    }
}

/// The lobe mixture's pdf: cosine-weighted diffuse and a specular density `spec`.
pub(crate) fn mix_pdf(p_spec: f64, wo: DVec3, spec: f64) -> f32 {
    let pdf = (1.0 - p_spec) * wo.z.max(0.0) * FRAC_1_PI + p_spec * spec;
    pdf.clamp(0.0, f32::MAX as f64) as f32
}

/// Picks the specular lobe with probability `p_spec` (by `u1`), draws `wo` from it with
/// `spec(u2)` (an f64 direction, `None` if none) or from the cosine-weighted hemisphere, and
/// returns it with the mixture pdf and weight f·cos θo/pdf, both from `eval_pdf(wo)` (the bits
/// of the model's `eval_pdf`, hence of `eval` and `pdf`, for wi above the surface and the
/// f32 direction returned, which is above it too), so a sample agrees with them exactly.
/// Called with the model's own closures, so that both inline.
#[inline]
pub(crate) fn sample_two_lobes(
    p_spec: f64,
    u1: f32,
    u2: Vec2,
    spec: impl FnOnce(Vec2) -> Option<DVec3>,
    eval_pdf: impl FnOnce(Vec3) -> (Rgb, f32),
) -> Option<BsdfSample> {
    let (wo, lobe) = if (u1 as f64) < p_spec {
        (spec(u2)?.as_vec3(), BsdfFlags::GLOSSY_REFLECTION)
    } else {
        (
            square_to_cosine_hemisphere(u2),
            BsdfFlags::DIFFUSE_REFLECTION,
        )
    };
    if !(wo.z > 0.0) {
        return None;
    }
    let wo = wo.normalize();
    if !(wo.z > 0.0) {
        return None;
    }
    let (f, pdf) = eval_pdf(wo);
    if !(pdf > 0.0) {
        return None;
    }
    let weight = f * wo.z / pdf;
    crate::all_finite(weight).then_some(BsdfSample {
        wo,
        weight,
        pdf,
        eta: 1.0,
        lobe,
    })
}

/// `diffuse_reflectance` and `specular_reflectance`, non-negative, warning when their sum can
/// exceed 1 (max over channels of each: the bound textures offer).
pub(crate) fn read_kd_ks(
    props: &mut Props,
    ks_default: f32,
) -> Result<(Arc<dyn Texture>, Arc<dyn Texture>)> {
    let kd = props.texture("diffuse_reflectance", Vec3::splat(0.5))?;
    let ks = props.texture("specular_reflectance", Vec3::splat(ks_default))?;
    for (name, t) in [("diffuse_reflectance", &kd), ("specular_reflectance", &ks)] {
        if !(t.mean().min_element() >= 0.0) {
            return Err(props.error(name, "must be non-negative"));
        }
    }
    let sum = kd.max() + ks.max();
    if sum > 1.0 {
        props.warn(format!(
            "diffuse_reflectance + specular_reflectance reaches {sum} > 1: the surface may reflect more light than it receives"
        ));
    }
    Ok((kd, ks))
}

/// `exponent` n ≥ 0, default 30.
pub(crate) fn read_exponent(props: &mut Props) -> Result<f64> {
    let n = props.float("exponent", 30.0)?;
    if !(n >= 0.0) {
        return Err(props.error("exponent", format!("must be non-negative, got {n}")));
    }
    Ok(n as f64)
}

/// A tool kit for checking a reflection model numerically, shared by the classic models' tests:
/// robustness over extreme inputs, sample/pdf/eval consistency, quadrature of the pdf and the
/// albedo, a chi-square test of the sampler, reciprocity and Monte Carlo albedos.
#[cfg(test)]
pub(crate) mod testkit {
    use glam::{Vec2, Vec3};
    use luz_core::bsdf::{Bsdf, BsdfContext, ShadingPoint};
    use luz_core::props::{Props, SrcPos, Value};
    use luz_core::rng::Sampler;
    use std::f64::consts::PI;
    use std::path::Path;
    use std::sync::Arc;

    pub const CTX: BsdfContext = BsdfContext {
        mode: luz_core::bsdf::TransportMode::Radiance,
    };
    pub const SP: ShadingPoint = ShadingPoint { uv: Vec2::ZERO };

    /// Builds a plugin through the registry, as the loader does; returns it with its warnings.
    pub fn make(plugin: &str, params: Vec<(&str, Value)>) -> (Arc<dyn Bsdf>, Vec<String>) {
        let pos = SrcPos {
            file: "test.xml".into(),
            line: 1,
            col: 1,
        };
        let mut p = Props::new("bsdf", plugin, pos.clone(), Path::new("."));
        for (k, v) in params {
            p.insert(k, v, pos.clone()).unwrap();
        }
        let b = crate::create(&mut p).unwrap_or_else(|e| panic!("{e}"));
        let w = p.take_warnings();
        p.finish().unwrap_or_else(|e| panic!("{e}"));
        (b, w)
    }

    pub fn pos() -> SrcPos {
        SrcPos {
            file: "test".into(),
            line: 1,
            col: 1,
        }
    }

    /// Builds a plugin through the registry from parameters and nested BSDFs (for wrappers), and
    /// checks that it read everything.
    pub fn build(
        plugin: &str,
        params: Vec<(&str, Value)>,
        children: Vec<Arc<dyn Bsdf>>,
    ) -> luz_core::props::Result<Arc<dyn Bsdf>> {
        let mut props = Props::new("bsdf", plugin, pos(), Path::new("."));
        for (n, v) in params {
            props.insert(n, v, pos())?;
        }
        for c in children {
            let obj = luz_core::props::Object {
                tag: "bsdf".into(),
                plugin: "nested".into(),
                pos: pos(),
                value: luz_core::props::ObjectValue::Bsdf(c),
            };
            props.insert_object(None, obj)?;
        }
        let b = crate::create(&mut props)?;
        props.finish()?;
        Ok(b)
    }

    /// A `diffuse` of grey reflectance `r`.
    pub fn diffuse(r: f32) -> Arc<dyn Bsdf> {
        build(
            "diffuse",
            vec![("reflectance", Value::Float(r as f64))],
            vec![],
        )
        .unwrap()
    }

    pub fn fl(x: f64) -> Value {
        Value::Float(x)
    }

    /// Direction with the given cos θ and φ (radians).
    pub fn dir(cos_t: f64, phi: f64) -> Vec3 {
        let s = (1.0 - cos_t * cos_t).max(0.0).sqrt();
        Vec3::new((s * phi.cos()) as f32, (s * phi.sin()) as f32, cos_t as f32)
    }

    /// Direction at θ degrees from the normal, azimuth φ radians.
    pub fn dir_deg(theta: f64, phi: f64) -> Vec3 {
        dir(theta.to_radians().cos(), phi)
    }

    fn ok_rgb(c: Vec3) -> bool {
        c.is_finite() && c.min_element() >= 0.0
    }

    /// eval/pdf/sample never give NaN, Inf or negative values, for camera directions from
    /// cos θ = 1e-7 to 1 (and below the surface), light directions everywhere, every corner of
    /// the sample square.
    pub fn assert_robust(b: &dyn Bsdf, label: &str) {
        let mut wis = Vec::new();
        for &c in &[1e-7, 1e-5, 1e-3, 0.05, 0.3, 0.7, 0.99, 1.0] {
            for &phi in &[0.0, 0.7, 2.1, 4.0] {
                wis.push(dir(c, phi));
            }
        }
        let below = [
            dir(-0.5, 1.0),
            dir(-1e-7, 0.3),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, -1.0),
        ];
        let mut rng = Sampler::new(17, 3);
        let last = 1.0 - f32::EPSILON / 2.0;
        let us = [0.0, 1e-7, 0.25, 0.5, 0.75, last];
        for &wi in wis.iter().chain(&below) {
            let mirror = Vec3::new(-wi.x, -wi.y, wi.z);
            let mut wos = vec![mirror, wi, -wi, Vec3::Z, -Vec3::Z, Vec3::X];
            for &c in &[1e-7, 1e-4, -1e-7] {
                for &phi in &[0.0, 1.0, 3.0, 5.0] {
                    wos.push(dir(c, phi));
                }
            }
            for _ in 0..32 {
                let u = rng.next_2d();
                wos.push(dir(2.0 * u.x as f64 - 1.0, 2.0 * PI * u.y as f64));
            }
            // Slightly off the mirror direction, where sharp lobes peak.
            for &e in &[1e-6f32, 1e-4, 1e-2] {
                wos.push((mirror + Vec3::new(e, -e, 0.0)).normalize());
            }
            for &wo in &wos {
                let f = b.eval(&CTX, &SP, wi, wo);
                let p = b.pdf(&CTX, &SP, wi, wo);
                assert!(ok_rgb(f), "{label}: eval({wi}, {wo}) = {f}");
                assert!(p.is_finite() && p >= 0.0, "{label}: pdf({wi}, {wo}) = {p}");
                if !(wi.z > 0.0 && wo.z > 0.0) {
                    assert!(
                        f == Vec3::ZERO && p == 0.0,
                        "{label}: one-sided model answers below the surface"
                    );
                }
            }
            for &u1 in &us {
                for &ux in &us {
                    for &uy in &us {
                        let Some(s) = b.sample(&CTX, &SP, wi, u1, Vec2::new(ux, uy)) else {
                            continue;
                        };
                        assert!(wi.z > 0.0, "{label}: sampled from below");
                        assert!(ok_rgb(s.weight), "{label}: weight {} at wi {wi}", s.weight);
                        assert!(s.pdf.is_finite() && s.pdf > 0.0, "{label}: pdf {}", s.pdf);
                        assert!(
                            s.wo.z > 0.0 && (s.wo.length() - 1.0).abs() < 1e-5,
                            "{label}: wo {}",
                            s.wo
                        );
                    }
                }
            }
        }
    }

    /// A sample's pdf is `pdf()` at its direction and its weight is eval·cos θo/pdf.
    pub fn assert_consistent(b: &dyn Bsdf, label: &str) {
        let mut rng = Sampler::new(5, 9);
        let mut checked = 0;
        for &c in &[1e-4, 0.1, 0.5, 0.9, 1.0] {
            let wi = dir(c, 0.4);
            for _ in 0..2000 {
                let (u1, u2) = (rng.next_1d(), rng.next_2d());
                let Some(s) = b.sample(&CTX, &SP, wi, u1, u2) else {
                    continue;
                };
                let pdf = b.pdf(&CTX, &SP, wi, s.wo);
                let w = b.eval(&CTX, &SP, wi, s.wo) * s.wo.z / pdf;
                assert!(
                    (s.pdf - pdf).abs() <= 1e-6 * pdf,
                    "{label}: sample pdf {} vs pdf() {pdf}",
                    s.pdf
                );
                let err = (s.weight - w).abs().max_element();
                assert!(
                    err <= 1e-5 * w.max_element().max(1e-30),
                    "{label}: weight {} vs {w}",
                    s.weight
                );
                checked += 1;
            }
        }
        assert!(checked > 1000, "{label}: only {checked} samples");
    }

    pub(crate) use crate::roughplastic::gauss_legendre;

    /// Breakpoints in [lo, hi] clustered geometrically around each centre, in half decades
    /// from 1 down to 10^(−depth/2).
    fn clustered(lo: f64, hi: f64, centres: &[(f64, u32)]) -> Vec<f64> {
        let mut v = vec![lo, hi];
        for &(c, depth) in centres {
            v.push(c);
            for k in 0..=depth {
                let d = 10f64.powf(-(k as f64) / 2.0);
                v.push(c - d);
                v.push(c + d);
            }
        }
        v.retain(|x| *x >= lo && *x <= hi);
        v.sort_by(|a, b| a.total_cmp(b));
        v.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        v
    }

    /// ∫ over the upper hemisphere of [pdf, f·cos θo (3 channels)] for a fixed `wi`, by
    /// Gauss–Legendre quadrature in (cos θ, φ) on a grid refined geometrically around the mirror
    /// direction (where every classic lobe peaks) and, in φ, around the tangent axes (where
    /// anisotropic lobes stretch).
    pub fn hemisphere_integrals(b: &dyn Bsdf, wi: Vec3) -> [f64; 4] {
        let gl = gauss_legendre(6);
        let c0 = wi.z as f64;
        let phi0 = (-wi.y as f64).atan2(-wi.x as f64);
        // Lobes as narrow as 1e-4 rad: 1e-8 in cos θ at the pole, 1e-5 in φ.
        let us = clustered(0.0, 1.0, &[(c0, 16), (1.0, 16)]);
        let mut centres = vec![(phi0, 10)];
        for k in 0..4 {
            let mut a = k as f64 * PI / 2.0;
            while a < phi0 - PI {
                a += 2.0 * PI;
            }
            while a > phi0 + PI {
                a -= 2.0 * PI;
            }
            centres.push((a, 6));
        }
        let phis = clustered(phi0 - PI, phi0 + PI, &centres);
        let mut nodes_phi = Vec::new();
        for w in phis.windows(2) {
            let (m, h) = (0.5 * (w[0] + w[1]), 0.5 * (w[1] - w[0]));
            for &(x, wt) in &gl {
                nodes_phi.push((m + h * x, h * wt));
            }
        }
        let mut acc = [0.0f64; 4];
        for w in us.windows(2) {
            let (m, h) = (0.5 * (w[0] + w[1]), 0.5 * (w[1] - w[0]));
            for &(x, wu) in &gl {
                let u = m + h * x;
                for &(phi, wp) in &nodes_phi {
                    let wo = dir(u, phi);
                    let wt = h * wu * wp;
                    acc[0] += wt * b.pdf(&CTX, &SP, wi, wo) as f64;
                    let f = b.eval(&CTX, &SP, wi, wo);
                    for c in 0..3 {
                        acc[1 + c] += wt * f[c] as f64 * u;
                    }
                }
            }
        }
        acc
    }

    /// Fraction of `sample` calls that return a direction, with its standard error.
    pub fn valid_fraction(b: &dyn Bsdf, wi: Vec3, n: usize, seed: u64) -> (f64, f64) {
        let mut rng = Sampler::new(seed, 1);
        let k = (0..n)
            .filter(|_| {
                let (u1, u2) = (rng.next_1d(), rng.next_2d());
                b.sample(&CTX, &SP, wi, u1, u2).is_some()
            })
            .count();
        let p = k as f64 / n as f64;
        (p, (p * (1.0 - p) / n as f64).sqrt().max(1.0 / n as f64))
    }

    /// Monte Carlo directional albedo E[weight] per channel, with standard errors.
    pub fn albedo_mc(b: &dyn Bsdf, wi: Vec3, n: usize, seed: u64) -> ([f64; 3], [f64; 3]) {
        let mut rng = Sampler::new(seed, 2);
        let (mut s, mut s2) = ([0.0f64; 3], [0.0f64; 3]);
        for _ in 0..n {
            let (u1, u2) = (rng.next_1d(), rng.next_2d());
            if let Some(bs) = b.sample(&CTX, &SP, wi, u1, u2) {
                for c in 0..3 {
                    let w = bs.weight[c] as f64;
                    s[c] += w;
                    s2[c] += w * w;
                }
            }
        }
        let nf = n as f64;
        let mean = s.map(|x| x / nf);
        let se = std::array::from_fn(|c| {
            ((s2[c] / nf - mean[c] * mean[c]).max(0.0) / (nf - 1.0)).sqrt()
        });
        (mean, se)
    }

    /// Largest relative difference between f(wi, wo) and f(wo, wi) over random pairs.
    pub fn reciprocity_error(b: &dyn Bsdf, n: usize, seed: u64) -> f64 {
        let mut rng = Sampler::new(seed, 4);
        let mut worst = 0.0f64;
        for i in 0..n {
            let u = rng.next_2d();
            let v = rng.next_2d();
            // A quarter of the pairs near grazing.
            let (ca, cb) = if i % 4 == 0 {
                (u.x as f64 * 1e-2, v.x as f64)
            } else {
                (u.x as f64, v.x as f64)
            };
            let a = dir(ca.max(1e-6), 2.0 * PI * u.y as f64);
            let c = dir(cb.max(1e-6), 2.0 * PI * v.y as f64);
            let f1 = b.eval(&CTX, &SP, a, c);
            let f2 = b.eval(&CTX, &SP, c, a);
            for k in 0..3 {
                let m = f1[k].abs().max(f2[k].abs()) as f64;
                if m > 0.0 {
                    worst = worst.max((f1[k] - f2[k]).abs() as f64 / m);
                }
            }
        }
        worst
    }

    /// P(χ²_dof ≥ x), the upper tail of the chi-square distribution (statrs).
    pub fn chi2_sf(x: f64, dof: f64) -> f64 {
        use statrs::distribution::{ChiSquared, ContinuousCDF};
        ChiSquared::new(dof).map_or(f64::NAN, |d| if x > 0.0 { d.sf(x) } else { 1.0 })
    }

    /// Chi-square goodness of fit of `sample` against `pdf` for one `wi`: `n` samples binned in
    /// 20 (cos θ) × 40 (φ) cells over the upper hemisphere plus one cell for "no sample",
    /// expected counts by 5×5 Gauss–Legendre quadrature of `pdf` per cell, cells expecting fewer
    /// than 5 pooled (Mitsuba 3's `chi2` test does the same). Returns the p-value.
    pub fn chi2_test(b: &dyn Bsdf, wi: Vec3, n: usize, seed: u64) -> f64 {
        const NU: usize = 20;
        const NP: usize = 40;
        let mut obs = vec![0.0f64; NU * NP + 1];
        let mut rng = Sampler::new(seed, 6);
        for _ in 0..n {
            let (u1, u2) = (rng.next_1d(), rng.next_2d());
            match b.sample(&CTX, &SP, wi, u1, u2) {
                Some(s) => {
                    let iu = ((s.wo.z as f64 * NU as f64) as usize).min(NU - 1);
                    let mut phi = (s.wo.y as f64).atan2(s.wo.x as f64);
                    if phi < 0.0 {
                        phi += 2.0 * PI;
                    }
                    let ip = ((phi / (2.0 * PI) * NP as f64) as usize).min(NP - 1);
                    obs[iu * NP + ip] += 1.0;
                }
                None => obs[NU * NP] += 1.0,
            }
        }
        let gl = gauss_legendre(5);
        let mut exp = vec![0.0f64; NU * NP + 1];
        let (du, dp) = (1.0 / NU as f64, 2.0 * PI / NP as f64);
        for iu in 0..NU {
            for ip in 0..NP {
                let mut s = 0.0;
                for &(x, wx) in &gl {
                    for &(y, wy) in &gl {
                        let u = (iu as f64 + 0.5 + 0.5 * x) * du;
                        let phi = (ip as f64 + 0.5 + 0.5 * y) * dp;
                        s += 0.25 * wx * wy * b.pdf(&CTX, &SP, wi, dir(u, phi)) as f64;
                    }
                }
                exp[iu * NP + ip] = s * du * dp * n as f64;
            }
        }
        let total: f64 = exp.iter().sum();
        exp[NU * NP] = (n as f64 - total).max(0.0);
        // Pool cells expecting fewer than 5 samples.
        let (mut po, mut pe) = (0.0, 0.0);
        let mut cells: Vec<(f64, f64)> = Vec::new();
        for (&o, &e) in obs.iter().zip(&exp) {
            if e < 5.0 {
                po += o;
                pe += e;
            } else {
                cells.push((o, e));
            }
        }
        if pe >= 5.0 {
            cells.push((po, pe));
        } else if let Some(smallest) = cells.iter_mut().min_by(|a, b| a.1.total_cmp(&b.1)) {
            smallest.0 += po;
            smallest.1 += pe;
        }
        let chi2: f64 = cells.iter().map(|(o, e)| (o - e) * (o - e) / e).sum();
        chi2_sf(chi2, (cells.len() - 1) as f64)
    }

    #[test]
    fn the_kit_itself() {
        // Gauss–Legendre integrates x^9 exactly with 5 nodes; χ² tails against closed forms.
        let gl = gauss_legendre(5);
        let i: f64 = gl.iter().map(|(x, w)| w * (x.powi(8) + x.powi(9))).sum();
        assert!((i - 2.0 / 9.0).abs() < 1e-13, "{i}");
        for &x in &[0.5, 3.0, 20.0] {
            assert!((chi2_sf(x, 2.0) - (-x / 2.0).exp()).abs() < 1e-12);
        }
        assert!((chi2_sf(3.841_458_820_694_124, 1.0) - 0.05).abs() < 1e-9);
        // χ²(100) median is ~99.334.
        assert!((chi2_sf(99.334_12, 100.0) - 0.5).abs() < 1e-4);
        assert!((chi2_sf(135.806_7, 100.0) - 0.01).abs() < 1e-4);
    }

    /// ∫pdf over the sphere at `wi` is at most 1 and equals the fraction of draws `sample()`
    /// returns (200 000 draws, within 4σ + 2·10⁻³ for the quadrature); returns ∫pdf.
    pub fn assert_pdf_mass_is_the_sampled_fraction(b: &dyn Bsdf, wi: Vec3, label: &str) -> f64 {
        let mass = hemisphere_integrals(b, wi)[0];
        let (frac, se) = valid_fraction(b, wi, 200_000, 1);
        assert!(mass <= 1.0 + 2e-3, "{label}: mass {mass}");
        assert!(
            (mass - frac).abs() < 4.0 * se + 2e-3,
            "{label}: ∫pdf {mass} vs sampled {frac} ± {se}"
        );
        mass
    }

    /// χ² test of `sample()` against `pdf()` for every (label, model, θi°) case, at φi = 0.6,
    /// 200 000 draws each, seeds `seed`, `seed + 1`, …; familywise α = 0.01 (Bonferroni over
    /// the cases).
    pub fn assert_chi2_cases(cases: &[(String, Arc<dyn Bsdf>, f64)], seed: u64) {
        let alpha = 0.01 / cases.len() as f64;
        for (i, (label, b, theta)) in cases.iter().enumerate() {
            let p = chi2_test(&**b, dir_deg(*theta, 0.6), 200_000, seed + i as u64);
            eprintln!("{label} θ={theta}: p = {p:.4}");
            assert!(
                p >= alpha,
                "{label} θ={theta}: chi-square p = {p:.3e} < {alpha:.1e}"
            );
        }
    }

    /// Directional albedo ≤ 1 + 3σ over exponents and angles for a normalized cosine-lobe model
    /// `make(kd, ks, n)`; for the pure specular lobe the sampler's estimate also agrees with the
    /// quadrature of f·cos θo, which at normal incidence is Kd + Ks exactly (normalization).
    pub fn assert_energy_conserved(name: &str, make: fn(f64, f64, f64) -> Arc<dyn Bsdf>) {
        for &n in &[0.0, 1.0, 10.0, 100.0, 1e4] {
            for &(kd, ks) in &[(0.0, 1.0), (0.5, 0.5)] {
                let b = make(kd, ks, n);
                for &theta in &[0.0, 30.0, 60.0, 80.0, 89.0] {
                    let wi = dir_deg(theta, 2.0);
                    let (m, se) = albedo_mc(&*b, wi, 50_000, 7);
                    let label = format!("{name} kd={kd} ks={ks} n={n} θ={theta}");
                    assert!(
                        m[0] <= 1.0 + 3.0 * se[0],
                        "{label}: albedo {} ± {}",
                        m[0],
                        se[0]
                    );
                    if kd > 0.0 {
                        continue;
                    }
                    let quad = hemisphere_integrals(&*b, wi)[1];
                    assert!(
                        (m[0] - quad).abs() < 4.0 * se[0] + 1e-3,
                        "{label}: MC {} ± {} vs quadrature {quad}",
                        m[0],
                        se[0]
                    );
                    if theta == 0.0 {
                        assert!((quad - (kd + ks)).abs() < 1e-3, "{label}: {quad}");
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::testkit::*;
    use super::*;

    fn phong(kd: f64, ks: f64, n: f64) -> Arc<dyn Bsdf> {
        make(
            "phong",
            vec![
                ("diffuse_reflectance", fl(kd)),
                ("specular_reflectance", fl(ks)),
                ("exponent", fl(n)),
            ],
        )
        .0
    }

    #[test]
    fn defaults_and_warnings() {
        let (b, w) = make("phong", vec![]);
        assert!(w.is_empty());
        // Kd/π + Ks (n+2)/(2π) at the mirror direction, with Kd 0.5, Ks 0.2, n 30.
        let wi = dir_deg(30.0, 0.3);
        let f = b.eval(&CTX, &SP, wi, Vec3::new(-wi.x, -wi.y, wi.z));
        let expected = 0.5 / std::f32::consts::PI + 0.2 * 32.0 / (2.0 * std::f32::consts::PI);
        assert!((f.x - expected).abs() < 1e-5 * expected, "{f}");
        let (_, w) = make(
            "phong",
            vec![
                ("diffuse_reflectance", fl(0.7)),
                ("specular_reflectance", fl(0.5)),
            ],
        );
        assert_eq!(w.len(), 1, "Kd + Ks > 1 must warn");
        let mut p = Props::new(
            "bsdf",
            "phong",
            luz_core::props::SrcPos {
                file: "t".into(),
                line: 1,
                col: 1,
            },
            std::path::Path::new("."),
        );
        p.insert("exponent", fl(-1.0), p.pos.clone()).unwrap();
        assert!(crate::create(&mut p).is_err());
    }

    #[test]
    fn robust_at_extremes() {
        for &n in &[0.0, 1.0, 30.0, 1e4, 1e6] {
            for &(kd, ks) in &[(0.0, 0.0), (0.0, 1.0), (1.0, 0.0), (0.5, 0.5), (1.0, 1.0)] {
                let b = phong(kd, ks, n);
                let label = format!("phong n={n} kd={kd} ks={ks}");
                assert_robust(&*b, &label);
                assert_consistent(&*b, &label);
            }
        }
    }

    #[test]
    fn pdf_integrates_to_the_sampled_fraction() {
        for &n in &[0.0, 1.0, 30.0, 1e4, 1e6] {
            for &theta in &[0.0, 45.0, 80.0, 89.0] {
                let label = format!("phong n={n} θ={theta}");
                let b = phong(0.3, 0.7, n);
                let mass =
                    assert_pdf_mass_is_the_sampled_fraction(&*b, dir_deg(theta, 1.0), &label);
                if theta == 0.0 {
                    // The lobe around the normal lies entirely above the horizon.
                    assert!((mass - 1.0).abs() < 1e-3, "{label}: {mass}");
                }
            }
        }
    }

    #[test]
    fn sampler_matches_pdf_chi_square() {
        // (kd, ks, n, θi°)
        let cases = [
            (0.0, 1.0, 1.0, 30.0),
            (0.0, 1.0, 10.0, 0.0),
            (0.0, 1.0, 10.0, 70.0),
            (0.0, 1.0, 100.0, 45.0),
            (0.5, 0.5, 30.0, 60.0),
            (0.8, 0.2, 30.0, 85.0),
        ]
        .map(|(kd, ks, n, th)| (format!("phong kd={kd} ks={ks} n={n}"), phong(kd, ks, n), th));
        assert_chi2_cases(&cases, 100);
    }

    #[test]
    fn reciprocal() {
        for &n in &[0.0, 1.0, 30.0, 1e4] {
            let e = reciprocity_error(&*phong(0.3, 0.6, n), 20_000, 3);
            assert!(e < 1e-6, "n={n}: {e}");
        }
    }

    #[test]
    fn energy() {
        assert_energy_conserved("phong", phong);
    }
}
