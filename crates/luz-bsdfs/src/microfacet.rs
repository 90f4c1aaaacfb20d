//! Microfacet normal distributions with Smith shadowing-masking, as Mitsuba 3's
//! `MicrofacetDistribution`: shared by the rough models (`roughconductor`, and `roughplastic`,
//! `roughdielectric`).
//!
//! | parameter            | type    | default    | meaning                                              |
//! |----------------------|---------|------------|------------------------------------------------------|
//! | `distribution`       | string  | `beckmann` | `beckmann` or `ggx` (case-insensitive, as Mitsuba)   |
//! | `alpha`              | float   | 0.1        | isotropic roughness α                                 |
//! | `alpha_u`, `alpha_v` | float   | —          | anisotropic roughness along the tangent (s) and the bitangent (t); both or neither, never with `alpha` |
//! | `sample_visible`     | boolean | true       | sample the visible normals (lower variance)          |
//!
//! Roughness below [`MIN_ALPHA`] is clamped to it, as in Mitsuba (with a warning); use the smooth
//! model for a perfect mirror.
//!
//! Conventions: every vector is a unit vector in the local shading frame (z = the macro-surface
//! normal); `m` is a microfacet normal, `wi` and `wo` point away from the surface. The methods
//! that take an incident direction (`sample`, `pdf` with visible normals) expect it in the upper
//! hemisphere: models that can be hit from below (dielectrics) flip it first, as Mitsuba does.
//! Nothing here returns NaN or ∞ for unit inputs: `d` is 0 for normals at or below the horizon,
//! `smith_g1` is 0 for back-facing configurations, a degenerate sample has pdf 0.
//!
//! Formulas: D and the Smith G1 of Walter et al. 2007, "Microfacet Models for Refraction through
//! Rough Surfaces" (eqs. 25, 27, 33, 34), in the anisotropic form of Heitz 2014,
//! "Understanding the Masking-Shadowing Function" (§5.3). As in Mitsuba 3, Beckmann's G1 uses
//! Walter's rational approximation (eq. 27, < 0.35% error) and G is the separable product
//! G1(wi)·G1(wo). Visible-normal sampling: Heitz 2018, "Sampling the GGX Distribution of Visible
//! Normals" (JCGT 7(4)) for GGX; for Beckmann the slope inversion of Heitz & d'Eon 2014,
//! "Importance Sampling Microfacet-Based BSDFs using the Distribution of Visible Normals" (§4).

use glam::{Vec2, Vec3};
use luz_core::PI;
use luz_core::props::{Props, Result};

/// Smallest roughness used (Mitsuba 3 clamps to the same value).
pub const MIN_ALPHA: f32 = 1e-4;

/// The shape of the microfacet slope distribution.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MicrofacetKind {
    /// Gaussian random surface slopes (Beckmann & Spizzichino 1963).
    Beckmann,
    /// Trowbridge–Reitz, "GGX" (Walter et al. 2007): longer tails.
    Ggx,
}

/// A microfacet normal distribution: D, Smith's Λ and G1, sampling and its density.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MicrofacetDistribution {
    pub kind: MicrofacetKind,
    /// Roughness along the tangent s (local x), ≥ [`MIN_ALPHA`].
    pub alpha_u: f32,
    /// Roughness along the bitangent t (local y), ≥ [`MIN_ALPHA`].
    pub alpha_v: f32,
    /// `sample` draws visible normals (density D_wi) instead of D(m)·cos θm.
    pub sample_visible: bool,
}

impl MicrofacetDistribution {
    /// A distribution; roughness below [`MIN_ALPHA`] (or NaN) becomes [`MIN_ALPHA`].
    pub fn new(kind: MicrofacetKind, alpha_u: f32, alpha_v: f32, sample_visible: bool) -> Self {
        MicrofacetDistribution {
            kind,
            alpha_u: alpha_u.max(MIN_ALPHA),
            alpha_v: alpha_v.max(MIN_ALPHA),
            sample_visible,
        }
    }

    /// Reads `distribution`, `alpha` or `alpha_u` + `alpha_v`, and `sample_visible` with
    /// Mitsuba 3's names, defaults and errors (see the module table).
    pub fn from_props(props: &mut Props) -> Result<Self> {
        let (kind, sample_visible, alphas) = Self::read_kind(props)?;
        let (alpha_u, alpha_v) = match alphas {
            AlphaParams::Anisotropic => {
                (read_alpha(props, "alpha_u")?, read_alpha(props, "alpha_v")?)
            }
            AlphaParams::Isotropic => {
                let a = read_alpha(props, "alpha")?;
                (a, a)
            }
        };
        Ok(Self::new(kind, alpha_u, alpha_v, sample_visible))
    }

    /// Reads `distribution` and `sample_visible`, and which roughness parameters are given
    /// (`alpha_u` and `alpha_v` together, not with `alpha`; else `alpha`, defaulted), with
    /// Mitsuba 3's errors; the roughness values are left to the caller (floats or textures).
    pub(crate) fn read_kind(props: &mut Props) -> Result<(MicrofacetKind, bool, AlphaParams)> {
        let name = props.string("distribution", "beckmann")?.to_lowercase();
        let kind = match name.as_str() {
            "beckmann" => MicrofacetKind::Beckmann,
            "ggx" => MicrofacetKind::Ggx,
            _ => {
                return Err(props.error(
                    "distribution",
                    format!("'{name}' is not supported; expected one of: beckmann, ggx"),
                ));
            }
        };
        let sample_visible = props.bool("sample_visible", true)?;
        let (has_u, has_v) = (props.has("alpha_u"), props.has("alpha_v"));
        let alphas = if has_u || has_v {
            if !(has_u && has_v) {
                let given = if has_u { "alpha_u" } else { "alpha_v" };
                return Err(props.error(given, "'alpha_u' and 'alpha_v' must be given together"));
            }
            if props.has("alpha") {
                return Err(props.error(
                    "alpha",
                    "give either 'alpha' or 'alpha_u' and 'alpha_v', not both",
                ));
            }
            AlphaParams::Anisotropic
        } else {
            AlphaParams::Isotropic
        };
        if kind == MicrofacetKind::Beckmann && sample_visible {
            // The visible-slope table is built with the scene, not by the first sample.
            std::sync::LazyLock::force(&SLOPE_GUESS);
            std::sync::LazyLock::force(&SLOPE_TOP);
        }
        Ok((kind, sample_visible, alphas))
    }

    pub fn is_isotropic(&self) -> bool {
        self.alpha_u == self.alpha_v
    }

    /// The normal distribution D(m) (per unit solid angle of m; ∫ D(m) cos θm dm = 1).
    /// Zero at and below the horizon and where D·cos θm < 1e-20 (Mitsuba's cut-off).
    #[inline]
    pub fn d(&self, m: Vec3) -> f32 {
        if !(m.z > 0.0) {
            return 0.0;
        }
        let cos2 = m.z * m.z;
        let (x, y) = (m.x / self.alpha_u, m.y / self.alpha_v);
        let r = match self.kind {
            MicrofacetKind::Beckmann => {
                // exp(−tan²θ/α²)/(π α_u α_v cos⁴θ); beyond exponent 88 the value is < 1e-34.
                let e = (x * x + y * y) / cos2;
                if !(e < 88.0) {
                    return 0.0;
                }
                luz_core::simd_math::exp_f32(-e) / (PI * self.alpha_u * self.alpha_v * cos2 * cos2)
            }
            MicrofacetKind::Ggx => {
                let s = x * x + y * y + cos2;
                1.0 / (PI * self.alpha_u * self.alpha_v * s * s)
            }
        };
        if r * m.z > 1e-20 && r.is_finite() {
            r
        } else {
            0.0
        }
    }

    /// α²·tan²θ of `v` projected on the roughness ellipse: (α_u v_x)² + (α_v v_y)² over v_z².
    /// Returns (numerator, v_z²).
    fn projected_roughness(&self, v: Vec3) -> (f32, f32) {
        let (ax, ay) = (self.alpha_u * v.x, self.alpha_v * v.y);
        (ax * ax + ay * ay, v.z * v.z)
    }

    /// Smith's Λ(v) (Heitz 2014, §5): G1 = 1/(1 + Λ). Depends only on the direction's slope, so
    /// Λ(v) = Λ(−v). 0 along the normal; grows to `f32::MAX` in the tangent plane.
    pub fn lambda(&self, v: Vec3) -> f32 {
        let (xy, z2) = self.projected_roughness(v);
        if xy == 0.0 {
            return 0.0;
        }
        let t2 = xy / z2;
        if !t2.is_finite() {
            return f32::MAX;
        }
        let l = match self.kind {
            // (√(1 + α²tan²θ) − 1)/2, written without cancellation for small slopes.
            MicrofacetKind::Ggx => t2 / (2.0 * (1.0 + (1.0 + t2).sqrt())),
            MicrofacetKind::Beckmann => {
                // Walter et al. 2007, eq. 27, with a = 1/(α tan θ); the fit dips a hair below 0
                // just under a = 1.6.
                let a = (z2 / xy).sqrt();
                if a >= 1.6 {
                    0.0
                } else {
                    ((1.0 - 1.259 * a + 0.396 * a * a) / (3.535 * a + 2.181 * a * a)).max(0.0)
                }
            }
        };
        l.min(f32::MAX)
    }

    /// Smith's masking of microfacet `m` seen from `v`: 1/(1 + Λ(v)), and 0 when `v` sees the
    /// back of `m` (v·m and cos θv of opposite signs).
    #[inline]
    pub fn smith_g1(&self, v: Vec3, m: Vec3) -> f32 {
        if !(v.dot(m) * v.z > 0.0) {
            return 0.0;
        }
        self.g1_front(v)
    }

    /// [`Self::smith_g1`] for a caller that already has `g1` = [`Self::g1_front`] of `v` (one
    /// G1 of wi shared by a vertex's evaluation and sample): the same bits.
    #[inline]
    pub fn smith_g1_from(&self, v: Vec3, m: Vec3, g1: f32) -> f32 {
        if v.dot(m) * v.z > 0.0 { g1 } else { 0.0 }
    }

    /// [`Self::smith_g1`] of `v` for a microfacet whose front `v` sees: it depends on `v` alone.
    // Always inlined: `smith_g1` was, before it was split off.
    #[inline(always)]
    pub fn g1_front(&self, v: Vec3) -> f32 {
        let (xy, z2) = self.projected_roughness(v);
        if xy == 0.0 {
            return 1.0;
        }
        match self.kind {
            MicrofacetKind::Ggx => 2.0 / (1.0 + (1.0 + xy / z2).sqrt()),
            MicrofacetKind::Beckmann => {
                let a = (z2 / xy).sqrt();
                if a >= 1.6 {
                    1.0
                } else {
                    ((3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a)).min(1.0)
                }
            }
        }
    }

    /// Shadowing-masking G(wi, wo, m) = G1(wi, m)·G1(wo, m) (separable, as Mitsuba 3).
    pub fn g(&self, wi: Vec3, wo: Vec3, m: Vec3) -> f32 {
        self.smith_g1(wi, m) * self.smith_g1(wo, m)
    }

    /// Smith's 1/(1 + Λ(v)) with the exact Λ, in f64, without an orientation check: for
    /// Beckmann Λ = (erf a − 1)/2 + e^{−a²}/(2a√π), a = 1/(α tan θ) (Walter et al. 2007, eq. 25
    /// integrated; Heitz 2014, §5.1), where [`Self::lambda`] and [`Self::smith_g1`] use Walter's
    /// rational fit as Mitsuba does (0.3 % off either way for a < 1.6). For GGX both are exact.
    ///
    /// This is the normalization of the visible normals [`Self::sample`] draws:
    /// ∫ D(m) max(0, v·m) dm = cos θv (1 + Λ(v)) (Heitz 2014, eq. 17), so the density of the
    /// samples is D(m)·max(0, wi·m)·`g1_exact(wi)`/cos θi. [`Self::pdf`], Mitsuba's, uses the fit
    /// and integrates to 0.997–1.003.
    #[inline]
    pub fn g1_exact(&self, v: Vec3) -> f64 {
        let (xy, z2) = self.projected_roughness(v);
        if xy == 0.0 {
            return 1.0;
        }
        match self.kind {
            MicrofacetKind::Ggx => {
                let t2 = xy as f64 / z2 as f64;
                if !t2.is_finite() {
                    return 0.0;
                }
                2.0 / (1.0 + (1.0 + t2).sqrt())
            }
            MicrofacetKind::Beckmann => {
                let a = (z2 as f64 / xy as f64).sqrt();
                if a == 0.0 {
                    return 0.0;
                }
                // Beyond a = SLOPE_MAX, Λ < e^{−a²}/(4a³√π) < 1.4e-9: G1 = 1.
                if a > SLOPE_MAX {
                    return 1.0;
                }
                // 1 + Λ = (1 + erf a)/2 + e^{−a²}/(2a√π)
                //       = 1 + e^{−a²}·(1/(2a√π) − erfc(a)e^{a²}/2), one e^{−a²} for both
                // terms, erfc(a)e^{a²} in 4e-9: G1 within 1e-8 (see the test).
                let gauss = (-a * a).exp();
                1.0 / (1.0 + gauss * (INV_SQRT_PI / (2.0 * a) - 0.5 * erfc_scaled(a)))
            }
        }
    }

    /// Density of `sample(wi, ·)` at `m`, per unit solid angle of m: with visible normals
    /// D_wi(m) = G1(wi, m)·max(0, wi·m)·D(m)/cos θi (Heitz 2014, eq. 38), else D(m)·cos θm.
    /// As in Mitsuba, G1 is [`Self::smith_g1`]: for Beckmann its rational fit makes this differ
    /// from the exact density by up to 0.3 % (see [`Self::g1_exact`]).
    #[inline]
    pub fn pdf(&self, wi: Vec3, m: Vec3) -> f32 {
        if self.sample_visible {
            if !(wi.z > 0.0) {
                return 0.0;
            }
            let d = self.d(m);
            if d == 0.0 {
                return 0.0;
            }
            (d * self.smith_g1(wi, m) * wi.dot(m).max(0.0) / wi.z).max(0.0)
        } else {
            self.d(m) * m.z.max(0.0)
        }
    }

    /// [`Self::pdf`] for a caller that already has `d` = D(m) and `g1_wi` = G1(wi, m): the same
    /// arithmetic, so the same bits.
    #[inline]
    pub fn pdf_from(&self, wi: Vec3, m: Vec3, d: f32, g1_wi: f32) -> f32 {
        if self.sample_visible {
            if !(wi.z > 0.0) || d == 0.0 {
                return 0.0;
            }
            (d * g1_wi * wi.dot(m).max(0.0) / wi.z).max(0.0)
        } else {
            d * m.z.max(0.0)
        }
    }

    /// Samples a microfacet normal for the incident direction `wi` (upper hemisphere) from the
    /// unit square; returns (m, pdf(wi, m)). A pdf of 0 marks a sample to discard.
    pub fn sample(&self, wi: Vec3, u: Vec2) -> (Vec3, f32) {
        match self.sample_normal(wi, u) {
            Some(m) => (m, self.pdf(wi, m)),
            None => (Vec3::Z, 0.0),
        }
    }

    /// The normal [`Self::sample`] draws, without its density (for callers that evaluate the
    /// density of the direction they derive from it instead); `None` where `sample` gives
    /// pdf 0 for want of a normal (`wi` not in the upper hemisphere with visible normals, a
    /// non-finite result).
    // Always inlined: out of line, its Option<Vec3> went through memory and the caller's
    // vectors were spilled around the call (−0.3…−0.5% on rough-metal scenes).
    #[inline(always)]
    pub fn sample_normal(&self, wi: Vec3, u: Vec2) -> Option<Vec3> {
        let m = if self.sample_visible {
            if !(wi.z > 0.0) {
                return None;
            }
            match self.kind {
                MicrofacetKind::Ggx => self.sample_visible_ggx(wi, u),
                MicrofacetKind::Beckmann => self.sample_visible_beckmann(wi, u),
            }
        } else {
            self.sample_all(u)
        };
        crate::all_finite(m).then_some(m)
    }

    /// [`Self::sample_normal`], kept only where the sampler's density is positive: the normal
    /// faces `wi` (visible normals) or lies above the horizon (all normals). Elsewhere the
    /// density is not 0 but where D or G1 underflows f32 (tan²θ/α² > 88, |cos θi| < 1e-19).
    #[inline(always)]
    pub fn sample_facing_normal(&self, wi: Vec3, u: Vec2) -> Option<Vec3> {
        let m = self.sample_normal(wi, u)?;
        let faces = if self.sample_visible {
            wi.dot(m) > 0.0
        } else {
            m.z > 0.0
        };
        faces.then_some(m)
    }

    /// D(m)·cos θm: the azimuth from tan φ = (α_v/α_u) tan 2πu₂ (exact for both kinds), then the
    /// elevation for the roughness α(φ) of that azimuth (Walter et al. 2007, eqs. 28, 35).
    fn sample_all(&self, u: Vec2) -> Vec3 {
        let (sin_phi, cos_phi, alpha2) = if self.is_isotropic() {
            let (s, c) = luz_core::simd_math::sin_cos_turns(u.y);
            (s, c, self.alpha_u * self.alpha_u)
        } else {
            let (s0, c0) = luz_core::simd_math::sin_cos_turns(u.y);
            let (s, c) = luz_core::simd_math::atan2(self.alpha_v * s0, self.alpha_u * c0).sin_cos();
            let (cu, sv) = (c / self.alpha_u, s / self.alpha_v);
            (s, c, 1.0 / (cu * cu + sv * sv))
        };
        let ux = u.x.min(1.0 - f32::EPSILON / 2.0);
        let tan2 = match self.kind {
            MicrofacetKind::Beckmann => -alpha2 * (-ux).ln_1p(),
            MicrofacetKind::Ggx => alpha2 * ux / (1.0 - ux),
        };
        let cos_t = 1.0 / (1.0 + tan2).sqrt();
        let sin_t = tan2.sqrt() * cos_t;
        Vec3::new(cos_phi * sin_t, sin_phi * sin_t, cos_t)
    }

    /// Heitz 2018: stretch wi to unit roughness, sample the projected hemisphere (a disk whose
    /// far half is squashed by the visible fraction), unstretch the normal.
    #[inline]
    fn sample_visible_ggx(&self, wi: Vec3, u: Vec2) -> Vec3 {
        let vh = Vec3::new(self.alpha_u * wi.x, self.alpha_v * wi.y, wi.z).normalize();
        let len2 = vh.x * vh.x + vh.y * vh.y;
        let t1 = if len2 > 0.0 {
            Vec3::new(-vh.y, vh.x, 0.0) / len2.sqrt()
        } else {
            Vec3::X
        };
        let t2 = vh.cross(t1);
        let r = u.x.sqrt();
        let (sp, cp) = luz_core::simd_math::sin_cos_turns(u.y);
        let p1 = r * cp;
        let s = 0.5 * (1.0 + vh.z);
        let p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * r * sp;
        let nh = p1 * t1 + p2 * t2 + (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt() * vh;
        Vec3::new(self.alpha_u * nh.x, self.alpha_v * nh.y, nh.z.max(0.0)).normalize()
    }

    /// Heitz & d'Eon 2014: stretch wi to unit roughness and rotate it into the xz-plane; there
    /// the visible slopes (x̃, ỹ) of the unit Beckmann surface are independent, with densities
    /// ∝ max(0, cos θ − x̃ sin θ)·e^{−x̃²} and ∝ e^{−ỹ²}; invert both CDFs, rotate back and
    /// unstretch. m = (−x, −y, 1)/‖·‖.
    // Always inlined (into `sample_normal`): the slope inversion stays a call of its own.
    #[inline(always)]
    fn sample_visible_beckmann(&self, wi: Vec3, u: Vec2) -> Vec3 {
        let view = self.beckmann_view(wi);
        let (sx, sy) = beckmann_visible_slopes(view.cos_t, view.sin_t, u);
        self.beckmann_normal(&view, sx, sy)
    }

    /// `wi` stretched to unit roughness, as [`Self::sample_visible_beckmann`] sees it.
    #[inline]
    pub(crate) fn beckmann_view(&self, wi: Vec3) -> BeckmannView {
        let w = Vec3::new(self.alpha_u * wi.x, self.alpha_v * wi.y, wi.z).normalize();
        let r = (w.x * w.x + w.y * w.y).sqrt();
        let (sin_phi, cos_phi) = if r > 0.0 {
            (w.y / r, w.x / r)
        } else {
            (0.0, 1.0)
        };
        BeckmannView {
            sin_phi,
            cos_phi,
            cos_t: w.z as f64,
            sin_t: r as f64,
        }
    }

    /// The normal of the unit-roughness slopes (x̃, ỹ) drawn for `view`: rotated back by φ and
    /// unstretched.
    #[inline]
    pub(crate) fn beckmann_normal(&self, view: &BeckmannView, sx: f64, sy: f64) -> Vec3 {
        let (sx, sy) = (sx as f32, sy as f32);
        let (sin_phi, cos_phi) = (view.sin_phi, view.cos_phi);
        let x = (cos_phi * sx - sin_phi * sy) * self.alpha_u;
        let y = (sin_phi * sx + cos_phi * sy) * self.alpha_v;
        Vec3::new(-x, -y, 1.0).normalize()
    }
}

/// An incident direction stretched to unit roughness and rotated into the xz-plane by φ:
/// (sin θ, 0, cos θ), θ in f64 for the slope inversion.
pub(crate) struct BeckmannView {
    sin_phi: f32,
    cos_phi: f32,
    pub(crate) cos_t: f64,
    pub(crate) sin_t: f64,
}

/// Which roughness parameters a microfacet model was given.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum AlphaParams {
    /// `alpha` (or nothing: its default).
    Isotropic,
    /// `alpha_u` and `alpha_v`.
    Anisotropic,
}

fn read_alpha(props: &mut Props, name: &str) -> Result<f32> {
    let a = props.float(name, 0.1)?;
    if !(a >= 0.0) {
        return Err(props.error(name, format!("roughness must be non-negative, got {a}")));
    }
    if a < MIN_ALPHA {
        props.warn(format!(
            "'{name}' = {a} is clamped to {MIN_ALPHA}, as in Mitsuba; use the smooth model for a \
             perfect mirror"
        ));
    }
    Ok(a)
}

/// Largest unit-roughness slope sampled: the normal tails beyond it hold less than 1e-6 of
/// the visible-slope mass (erfc(3.8)/2 ≈ 4e-8), and erf⁻¹ below stays inside its fitted range.
const SLOPE_MAX: f64 = 3.8;
/// erf(SLOPE_MAX) and e^{−SLOPE_MAX²}/√π.
const ERF_SLOPE_MAX: f64 = 0.999_999_922_996_072_5;
const GAUSS_SLOPE_MAX: f64 = 3.021_431_446_611_236e-7;
const INV_SQRT_PI: f64 = 0.564_189_583_547_756_3;

/// Samples the visible slopes of the unit-roughness Beckmann surface seen from the direction
/// (sin θ, 0, cos θ), cos θ ≥ 0, by inverting the marginal CDF of x̃, then that of ỹ.
///
/// With P(x̃) ∝ (cos θ − x̃ sin θ)·e^{−x̃²}/√π on x̃ < cot θ, the CDF is
/// C(x) = ½ cos θ (1 + erf x) + ½ sin θ e^{−x²}/√π (Heitz & d'Eon 2014, §4); ỹ is normal with
/// variance ½. x̃ is looked up in a table of the inverse ([`SLOPE_GUESS`]) and refined by one
/// step that solves the quadratic Taylor model of C (cubic convergence).
fn beckmann_visible_slopes(cos_t: f64, sin_t: f64, u: Vec2) -> (f64, f64) {
    (beckmann_slope_x(cos_t, sin_t, u.x), beckmann_slope_y(u.y))
}

/// The x̃ of [`beckmann_visible_slopes`], which depends on u₁ only.
pub(crate) fn beckmann_slope_x(cos_t: f64, sin_t: f64, ux: f32) -> f64 {
    let cdf = SlopeCdf::new(cos_t, sin_t);
    let x = slope_guess(cos_t, sin_t, ux).max(-SLOPE_MAX).min(cdf.x_hi);
    let target = cdf.target(ux);
    let x = cdf.step(x, target);
    // Within 1e-3 of the top, where C⁻¹ bends into its square root (or its Gaussian tail), one
    // step leaves up to 2e-7; a second one 5e-8, as elsewhere.
    if ux > 0.999 { cdf.step(x, target) } else { x }
}

/// The x̃ CDF of [`beckmann_visible_slopes`] for one view, on [−SLOPE_MAX, x_hi].
struct SlopeCdf {
    cos_t: f64,
    sin_t: f64,
    /// The top of the range: min(SLOPE_MAX, cot θ).
    x_hi: f64,
    /// C(−SLOPE_MAX) and C(x_hi).
    c_lo: f64,
    c_hi: f64,
}

impl SlopeCdf {
    #[inline(always)]
    fn new(cos_t: f64, sin_t: f64) -> Self {
        let gauss = |c: f64| 0.5 * sin_t * GAUSS_SLOPE_MAX + 0.5 * cos_t * c;
        let mut cdf = SlopeCdf {
            cos_t,
            sin_t,
            x_hi: SLOPE_MAX,
            c_lo: gauss(1.0 - ERF_SLOPE_MAX),
            c_hi: gauss(1.0 + ERF_SLOPE_MAX),
        };
        // Unless wi is within atan(1/SLOPE_MAX) of the horizon, the range ends at SLOPE_MAX.
        if sin_t * SLOPE_MAX > cos_t {
            cdf.x_hi = cos_t / sin_t;
            cdf.c_hi = slope_top(cos_t, sin_t);
        }
        cdf
    }

    /// The CDF value that u ∈ [0, 1] maps to.
    #[inline(always)]
    fn target(&self, u: f32) -> f64 {
        self.target_f64(u as f64)
    }

    #[inline(always)]
    fn target_f64(&self, u: f64) -> f64 {
        self.c_lo + u * (self.c_hi - self.c_lo)
    }

    /// (C, C′, C″) at x ∈ [−SLOPE_MAX, x_hi]: 1 + erf x from erfc(|x|) = e^{−x²}·R(|x|), and
    /// C′ = (cos θ − x sin θ)·e^{−x²}/√π, C″ = −(sin θ + 2x(cos θ − x sin θ))·e^{−x²}/√π.
    #[inline(always)]
    fn eval(&self, x: f64) -> (f64, f64, f64) {
        // e^{−x²} in f32 (within 1 ulp): the root is wanted to 1e-7 of the CDF's range.
        let gauss = luz_core::simd_math::exp_f32((-x * x) as f32) as f64;
        let erfc = gauss * erfc_scaled(x.abs());
        let one_plus_erf = if x >= 0.0 { 2.0 - erfc } else { erfc };
        let g = (self.cos_t - x * self.sin_t).max(0.0);
        let gauss = gauss * INV_SQRT_PI;
        (
            0.5 * self.cos_t * one_plus_erf + 0.5 * self.sin_t * gauss,
            g * gauss,
            -(self.sin_t + 2.0 * x * g) * gauss,
        )
    }

    /// x moved toward C(x) = target by the smaller root of C's quadratic Taylor model at x
    /// (Newton's step where the model misses the target), kept in the range. The model's root
    /// also follows the square-root shape of C⁻¹ at x_hi, where C′ vanishes.
    #[inline(always)]
    fn step(&self, x: f64, target: f64) -> f64 {
        let (c, d1, d2) = self.eval(x);
        self.step_by(x, c - target, d1, d2)
    }

    /// [`Self::step`] given f = C(x) − target, C′(x) and C″(x).
    #[inline(always)]
    fn step_by(&self, x: f64, f: f64, d1: f64, d2: f64) -> f64 {
        let disc = d1 * d1 - 2.0 * f * d2;
        let dx = if disc >= 0.0 {
            let den = d1 + disc.sqrt();
            if den > 0.0 { -2.0 * f / den } else { 0.0 }
        } else {
            -f / d1
        };
        (x + dx).max(-SLOPE_MAX).min(self.x_hi)
    }

    /// C⁻¹(target) from `x`, far below f32's precision: the steps of [`Self::step`], with
    /// bisection of the bracket as a safeguard (for building [`SLOPE_GUESS`]).
    fn invert(&self, target: f64, mut x: f64) -> f64 {
        let (mut lo, mut hi) = (-SLOPE_MAX, self.x_hi);
        for _ in 0..100 {
            let (c, d1, d2) = self.eval(x);
            let f = c - target;
            if f > 0.0 {
                hi = x;
            } else if f < 0.0 {
                lo = x;
            } else {
                break;
            }
            let next = self.step_by(x, f, d1, d2);
            // The step converges cubically (and C, with e^{−x²} in f32, is noisy at 1e-7): a
            // step of 1e-5 leaves x exact to far below the table's f32.
            if (next - x).abs() <= 1e-5 {
                return next;
            }
            x = if next > lo && next < hi {
                next
            } else {
                0.5 * (lo + hi)
            };
        }
        x
    }
}

/// erfc(z)·e^{z²} for z ∈ [0, SLOPE_MAX], relative error < 4e-9: a degree-8 polynomial in
/// t = 1/(1 + 0.4 z), fitted to it (least squares reweighted toward minimax).
#[inline(always)]
fn erfc_scaled(z: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.4 * z);
    let mut p = 0.085_735_091_507_310_75;
    for c in [
        -0.453_779_668_344_625_8,
        0.815_775_294_530_784_6,
        -0.536_768_894_610_035_5,
        0.531_742_287_020_615_8,
        0.081_861_219_847_478_02,
        0.252_903_135_409_120_13,
        0.222_359_427_638_517_74,
        0.000_172_110_926_594_637_45,
    ] {
        p = c + p * t;
    }
    p
}

/// Cells of [`SLOPE_TOP`] in w = tan(θ/2) ∈ [0, 1].
const TOP_CELLS: usize = 256;

/// C(cot θ) of [`SlopeCdf`] (the top of its range where cot θ < SLOPE_MAX) as one cubic in the
/// cell's t ∈ [0, 1) per cell of w = tan(θ/2): the Lagrange cubic through the nodes around it
/// (within 1.0e-9, see the test), in place of an e^{−x²} and erfc for every such view.
static SLOPE_TOP: std::sync::LazyLock<Box<[[f64; 4]; TOP_CELLS]>> =
    std::sync::LazyLock::new(build_slope_top);

/// C(cot θ) at w = tan(θ/2) in f64: cos θ + ½e^{−c²}(sin θ/√π − cos θ·erfc(c)e^{c²}),
/// c = cot θ (C of [`SlopeCdf`], with erfc(c)e^{c²} within 4e-9 and e^{−c²} in f64).
fn slope_top_f64(w: f64) -> f64 {
    let (sin_t, cos_t) = (2.0 * w.atan()).sin_cos();
    let c = cos_t / sin_t;
    cos_t + 0.5 * (-c * c).exp() * (sin_t * INV_SQRT_PI - cos_t * erfc_scaled(c))
}

fn build_slope_top() -> Box<[[f64; 4]; TOP_CELLS]> {
    let node = |k: usize| slope_top_f64(k as f64 / TOP_CELLS as f64);
    let mut table = Box::new([[0.0; 4]; TOP_CELLS]);
    for (i, cell) in table.iter_mut().enumerate() {
        // Nodes i − 1 … i + 2 (shifted inside [0, 1] at the ends) at t = first − i, ….
        let first = i.clamp(1, TOP_CELLS - 2) - 1;
        let ts: [f64; 4] = std::array::from_fn(|k| (first + k) as f64 - i as f64);
        for k in 0..4 {
            // The Lagrange basis polynomial of node k, y_k/∏(t_k − r) · ∏(t − r) over the
            // other nodes r, expanded.
            let r: Vec<f64> = (0..4).filter(|&m| m != k).map(|m| ts[m]).collect();
            let scale = node(first + k) / r.iter().map(|&x| ts[k] - x).product::<f64>();
            let basis = [
                -r[0] * r[1] * r[2],
                r[0] * r[1] + r[0] * r[2] + r[1] * r[2],
                -(r[0] + r[1] + r[2]),
                1.0,
            ];
            for (c, b) in cell.iter_mut().zip(basis) {
                *c += scale * b;
            }
        }
    }
    table
}

/// The cell of a table of `cells` cells that the coordinate `p` ≥ 0 falls in (the last one
/// for p ≥ cells), and p's fraction of the way through it.
#[inline(always)]
fn table_cell(p: f64, cells: usize) -> (usize, f64) {
    // Through u32: a saturating f64 → usize conversion takes a dozen instructions.
    let i = (p as u32).min(cells as u32 - 1);
    (i as usize, p - i as f64)
}

/// [`SLOPE_TOP`] at the view (sin θ, 0, cos θ).
#[inline(always)]
fn slope_top(cos_t: f64, sin_t: f64) -> f64 {
    let (i, t) = table_cell(sin_t / (1.0 + cos_t) * TOP_CELLS as f64, TOP_CELLS);
    let [a, b, c, d] = SLOPE_TOP[i];
    a + t * (b + t * (c + t * d))
}

/// Cells of [`SLOPE_GUESS`] in w = tan(θ/2) ∈ [0, 1] (smooth in θ at both ends, unlike cos θ
/// or sin θ).
const GUESS_ROWS: usize = 16;
/// Its cells in u: per half of [0, 1], r = min(u, 1 − u) on octaves 2^−25 … 2^−1 of
/// GUESS_PER_OCTAVE cells each, uniform in r within an octave; so the Gaussian tail and the
/// square-root end of C⁻¹ at cot θ are resolved down to f32's u.
const GUESS_OCTAVES: usize = 24;
const GUESS_PER_OCTAVE: usize = 2;
const GUESS_HALF: usize = GUESS_OCTAVES * GUESS_PER_OCTAVE;
const GUESS_COLS: usize = 2 * GUESS_HALF + 1;

/// The column coordinate of u in [0, 2·GUESS_HALF]. The bits of a positive f32 r over 2²³ are
/// 127 + log₂ r where r is a power of 2, linear between: the octaves above, in one conversion.
#[inline(always)]
fn guess_column(u: f32) -> f64 {
    let upper = u >= 0.5;
    // 1 − u is exact for u ≥ ½ (Sterbenz).
    let r = if upper { 1.0 - u } else { u };
    const K: f64 = GUESS_PER_OCTAVE as f64;
    let first = (127 - GUESS_OCTAVES - 1) as f64;
    let pos = ((r.to_bits() as f64) * (K / (1u32 << 23) as f64) - K * first).max(0.0);
    if upper {
        2.0 * GUESS_HALF as f64 - pos
    } else {
        pos
    }
}

/// The u at integer column `j` of [`guess_column`] (its inverse there).
fn guess_u(j: usize) -> f64 {
    let k = j.min(2 * GUESS_HALF - j);
    let octave = (k / GUESS_PER_OCTAVE) as i32 - GUESS_OCTAVES as i32 - 1;
    let r = 2f64.powi(octave) * (1.0 + (k % GUESS_PER_OCTAVE) as f64 / GUESS_PER_OCTAVE as f64);
    if j > GUESS_HALF { 1.0 - r } else { r }
}

/// x̃ = C⁻¹(u) of [`beckmann_visible_slopes`] at the nodes w = i/GUESS_ROWS (θ = 2 atan w) and
/// u = [`guess_u`]\(j), row after row; each node inverted from its neighbour.
static SLOPE_GUESS: std::sync::LazyLock<Box<GuessTable>> =
    std::sync::LazyLock::new(build_slope_guess);

type GuessTable = [[f32; GUESS_COLS]; GUESS_ROWS + 1];

fn build_slope_guess() -> Box<GuessTable> {
    let rows: Vec<[f32; GUESS_COLS]> = (0..=GUESS_ROWS)
        .map(|i| {
            let (sin_t, cos_t) = (2.0 * (i as f64 / GUESS_ROWS as f64).atan()).sin_cos();
            let cdf = SlopeCdf::new(cos_t, sin_t);
            let mut row = [0.0; GUESS_COLS];
            let (mut prev, mut x) = (-SLOPE_MAX, -SLOPE_MAX);
            for (j, node) in row.iter_mut().enumerate() {
                // From the line through the last two nodes: one or two steps.
                let start = (2.0 * x - prev).max(-SLOPE_MAX).min(cdf.x_hi);
                prev = x;
                x = cdf.invert(cdf.target_f64(guess_u(j)), start);
                *node = x as f32;
            }
            row
        })
        .collect();
    rows.into_boxed_slice()
        .try_into()
        .expect("GUESS_ROWS + 1 rows")
}

/// C⁻¹(u) of [`beckmann_visible_slopes`] bilinearly interpolated in [`SLOPE_GUESS`].
#[inline(always)]
fn slope_guess(cos_t: f64, sin_t: f64, ux: f32) -> f64 {
    let (i, fi) = table_cell(sin_t / (1.0 + cos_t) * GUESS_ROWS as f64, GUESS_ROWS);
    let (j, fj) = table_cell(guess_column(ux), GUESS_COLS - 1);
    let table = &*SLOPE_GUESS;
    let lerp = |row: &[f32; GUESS_COLS]| row[j] as f64 + fj * (row[j + 1] as f64 - row[j] as f64);
    let (a, b) = (lerp(&table[i]), lerp(&table[i + 1]));
    a + fi * (b - a)
}

/// The ỹ of [`beckmann_visible_slopes`] (normal with variance ½), which depends on u₂ only.
#[inline]
pub(crate) fn beckmann_slope_y(uy: f32) -> f64 {
    erfinv((2.0 * uy as f64 - 1.0).clamp(-ERF_SLOPE_MAX, ERF_SLOPE_MAX))
}

/// Inverse error function on (−1, 1), relative error about 1e-7 for |x| ≤ 1 − 6e-8: Giles'
/// single-precision polynomials ("Approximating the erfinv function", GPU Computing Gems 2010).
// Always inlined (into `beckmann_slope_y`, on the Beckmann sampler's hot path).
#[inline(always)]
fn erfinv(x: f64) -> f64 {
    // ln in f32 (within 2 ulp): the polynomials below are single-precision ones.
    let w = -luz_core::simd_math::ln(((1.0 - x) * (1.0 + x)) as f32) as f64;
    let p = if w < 5.0 {
        let w = w - 2.5;
        let mut p = 2.810_226_36e-8;
        for c in [
            3.432_739_39e-7,
            -3.523_387_7e-6,
            -4.391_506_54e-6,
            2.185_808_7e-4,
            -1.253_725_03e-3,
            -4.177_681_64e-3,
            0.246_640_727,
            1.501_409_41,
        ] {
            p = c + p * w;
        }
        p
    } else {
        let w = w.sqrt() - 3.0;
        let mut p = -2.002_142_57e-4;
        for c in [
            1.009_505_58e-4,
            1.349_343_22e-3,
            -3.673_428_44e-3,
            5.739_507_73e-3,
            -7.622_461_3e-3,
            9.438_870_47e-3,
            1.001_674_06,
            2.832_976_82,
        ] {
            p = c + p * w;
        }
        p
    };
    p * x
}

/// Complementary error function, relative error < 1.2e-7 everywhere: the Chebyshev-fitted
/// form erfc(z) ≈ t·exp(−z² + P(t)), t = 1/(1 + z/2) (Press et al., Numerical Recipes, §6.2).
// The tests' (the samplers use erfc_scaled).
#[cfg(test)]
pub(crate) fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let p = -1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * (-z * z + p).exp();
    if x >= 0.0 { r } else { 2.0 - r }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use luz_core::rng::Sampler;

    /// The configurations the tests sweep: both kinds, isotropic and anisotropic.
    pub(crate) fn configs(sample_visible: bool) -> Vec<MicrofacetDistribution> {
        let mut v = Vec::new();
        for kind in [MicrofacetKind::Beckmann, MicrofacetKind::Ggx] {
            for (au, av) in [
                (0.05, 0.05),
                (0.3, 0.3),
                (1.0, 1.0),
                (0.1, 0.5),
                (0.6, 0.15),
            ] {
                v.push(MicrofacetDistribution::new(kind, au, av, sample_visible));
            }
        }
        v
    }

    /// ∫ f(ω) dω over the upper hemisphere by the midpoint rule in (s, φ) (see [`s_map`]),
    /// which resolves lobes of any roughness α.
    pub(crate) fn integrate_hemisphere(
        alpha: f64,
        ns: usize,
        nphi: usize,
        f: impl Fn(Vec3) -> f64,
    ) -> f64 {
        let mut sum = 0.0;
        for i in 0..ns {
            let (dir_z, dir_r, jac) = s_map(alpha, (i as f64 + 0.5) / ns as f64);
            for j in 0..nphi {
                let phi = (j as f64 + 0.5) / nphi as f64 * std::f64::consts::TAU;
                let w = Vec3::new(
                    (dir_r * phi.cos()) as f32,
                    (dir_r * phi.sin()) as f32,
                    dir_z as f32,
                );
                sum += f(w) * jac;
            }
        }
        sum * std::f64::consts::TAU / (ns * nphi) as f64
    }

    /// A parametrization of the hemisphere by s ∈ [0, 1) and φ: tan θ = α·√(q/(1−q)) with
    /// q = 1 − (1−s)². In q, GGX's D(m) cos θm is uniform; the square turns the (1−q)^{−1/2}
    /// growth of integrands like D(m)·(wi·m) at grazing tilts into a bounded one.
    /// Returns (cos θ, sin θ, dω/(ds dφ)).
    pub(crate) fn s_map(alpha: f64, s: f64) -> (f64, f64, f64) {
        let q = 1.0 - (1.0 - s) * (1.0 - s);
        let t = alpha * (q / (1.0 - q)).sqrt();
        let cos_t = 1.0 / (1.0 + t * t).sqrt();
        let sin_t = t * cos_t;
        // dθ/dq = (dt/dq)/(1 + t²), dt/dq = α/(2√q (1−q)^{3/2}), dq/ds = 2(1−s).
        let dtdq = alpha / (2.0 * q.sqrt() * (1.0 - q).powf(1.5));
        (cos_t, sin_t, sin_t * dtdq / (1.0 + t * t) * 2.0 * (1.0 - s))
    }

    /// The s of a direction (inverse of [`s_map`]).
    pub(crate) fn s_of(alpha: f64, v: Vec3) -> f64 {
        let t2 = ((v.x * v.x + v.y * v.y) as f64) / (v.z as f64 * v.z as f64);
        let q = t2 / (t2 + alpha * alpha);
        1.0 - (1.0 - q).max(0.0).sqrt()
    }

    fn alpha_ref(d: &MicrofacetDistribution) -> f64 {
        ((d.alpha_u * d.alpha_v) as f64).sqrt()
    }

    fn dir(theta_deg: f32, phi_deg: f32) -> Vec3 {
        let (st, ct) = theta_deg.to_radians().sin_cos();
        let (sp, cp) = phi_deg.to_radians().sin_cos();
        Vec3::new(st * cp, st * sp, ct)
    }

    /// Exact Smith Λ of the Beckmann distribution (Walter et al. 2007, eq. 26's Λ form):
    /// Λ = (erf(a) − 1)/2 + e^{−a²}/(2a√π), a = 1/(α tan θ).
    fn beckmann_lambda_exact(a: f64) -> f64 {
        -0.5 * erfc(a) + (-a * a).exp() / (2.0 * a * std::f64::consts::PI.sqrt())
    }

    #[test]
    fn erfc_matches_known_values() {
        // Values from Abramowitz & Stegun, Table 7.1.
        for (x, e) in [
            (0.0, 1.0),
            (0.5, 0.479_500_122_186_953_5),
            (1.0, 0.157_299_207_050_285_1),
            (2.0, 0.004_677_734_981_047_266),
            (3.0, 2.209_049_699_858_544e-5),
            (-1.0, 1.842_700_792_949_715),
        ] {
            assert!(
                (erfc(x) / e - 1.0).abs() < 2e-7,
                "erfc({x}) = {} vs {e}",
                erfc(x)
            );
        }
    }

    #[test]
    fn slope_constants_match_erfc() {
        assert!((1.0 - erfc(SLOPE_MAX) - ERF_SLOPE_MAX).abs() < 1e-14);
        let g = (-SLOPE_MAX * SLOPE_MAX).exp() * INV_SQRT_PI;
        assert!((g / GAUSS_SLOPE_MAX - 1.0).abs() < 1e-12);
    }

    #[test]
    fn erfinv_inverts_erfc() {
        for i in 0..=2000 {
            let x = -3.8 + 7.6 * i as f64 / 2000.0;
            let v = 1.0 - erfc(x);
            let back = erfinv(v);
            assert!(
                (back - x).abs() < 1e-5 * (1.0 + x.abs()),
                "erfinv(erf({x})) = {back}"
            );
        }
    }

    /// The sampled Beckmann slopes invert their CDFs: C(x̃)/C(cot θ) = u₁ and
    /// (1 + erf ỹ)/2 = u₂ to 2e-6, from normal to grazing incidence.
    #[test]
    fn beckmann_slope_inversion_is_accurate() {
        let mut rng = Sampler::new(17, 2);
        for theta in [0.0f64, 1.0, 20.0, 45.0, 70.0, 85.0, 89.0, 89.99] {
            let (s, c) = theta.to_radians().sin_cos();
            let cdf = |x: f64| 0.5 * c * (2.0 - erfc(x)) + 0.5 * s * (-x * x).exp() * INV_SQRT_PI;
            let hi = if s * SLOPE_MAX > c { c / s } else { SLOPE_MAX };
            let (lo_c, hi_c) = (cdf(-SLOPE_MAX), cdf(hi));
            for _ in 0..2000 {
                let u = rng.next_2d();
                let (x, y) = beckmann_visible_slopes(c, s, u);
                assert!(x <= hi + 1e-9 && x >= -SLOPE_MAX - 1e-9, "θ={theta}: x={x}");
                let got = (cdf(x) - lo_c) / (hi_c - lo_c);
                assert!(
                    (got - u.x as f64).abs() < 2e-6,
                    "θ={theta} u={u}: C(x)={got}"
                );
                let got_y = 1.0 - 0.5 * erfc(y);
                assert!((got_y - u.y as f64).abs() < 2e-6, "u={u}: {got_y}");
            }
        }
    }

    /// The x̃ inversion through every cell of [`SLOPE_GUESS`]: θ every 0.5° (and 89.999°), u
    /// random and at f32's ends, where the Gaussian tail and the square root at cot θ are.
    /// Measured: 8.1e-8 (the test's own erfc is within 1.2e-7).
    #[test]
    fn beckmann_slope_x_is_accurate_in_every_cell() {
        let mut rng = Sampler::new(5, 3);
        let mut us: Vec<f32> = (0..1000).map(|_| rng.next_2d().x).collect();
        for k in 0..64 {
            us.push(k as f32 * 2f32.powi(-24));
            us.push(1.0 - k as f32 * 2f32.powi(-24));
        }
        for theta in (0..180).map(|i| i as f64 * 0.5).chain([89.999]) {
            let (s, c) = theta.to_radians().sin_cos();
            let cdf = |x: f64| 0.5 * c * (2.0 - erfc(x)) + 0.5 * s * (-x * x).exp() * INV_SQRT_PI;
            let hi = if s * SLOPE_MAX > c { c / s } else { SLOPE_MAX };
            let (lo_c, hi_c) = (cdf(-SLOPE_MAX), cdf(hi));
            for &u in &us {
                let x = beckmann_slope_x(c, s, u);
                assert!(x <= hi && x >= -SLOPE_MAX, "θ={theta} u={u}: x={x}");
                let got = (cdf(x) - lo_c) / (hi_c - lo_c);
                assert!((got - u as f64).abs() < 3e-7, "θ={theta} u={u}: C(x)={got}");
            }
        }
    }

    #[test]
    fn d_cos_integrates_to_one() {
        for d in configs(true) {
            let i = integrate_hemisphere(alpha_ref(&d), 800, 256, |m| d.d(m) as f64 * m.z as f64);
            assert!((i - 1.0).abs() < 2e-3, "{d:?}: ∫D cos = {i}");
        }
        // Very rough and very smooth ends.
        for kind in [MicrofacetKind::Beckmann, MicrofacetKind::Ggx] {
            for a in [0.002f32, 2.0] {
                let d = MicrofacetDistribution::new(kind, a, a, true);
                let i = integrate_hemisphere(a as f64, 800, 64, |m| d.d(m) as f64 * m.z as f64);
                assert!((i - 1.0).abs() < 2e-3, "{d:?}: ∫D cos = {i}");
            }
        }
    }

    /// ∫ D(m) max(0, wi·m) dm = cos θi (1 + Λ(wi)) for the exact Λ (Heitz 2014, eq. 17): checks D
    /// and Λ together for GGX, and D with the exact Λ for Beckmann; the visible-normal pdf then
    /// integrates to 1 (to within the rational approximation of Beckmann's Λ).
    #[test]
    fn visible_normal_pdf_integrates_to_one() {
        for d in configs(true) {
            for (th, ph) in [
                (0.0, 0.0),
                (30.0, 10.0),
                (60.0, 45.0),
                (80.0, 100.0),
                (89.0, 200.0),
            ] {
                let wi = dir(th, ph);
                let proj = integrate_hemisphere(alpha_ref(&d), 800, 256, |m| {
                    d.d(m) as f64 * wi.dot(m).max(0.0) as f64
                });
                let lambda_exact = match d.kind {
                    MicrofacetKind::Ggx => d.lambda(wi) as f64,
                    MicrofacetKind::Beckmann => {
                        let (xy, z2) = d.projected_roughness(wi);
                        if xy == 0.0 {
                            0.0
                        } else {
                            beckmann_lambda_exact((z2 as f64 / xy as f64).sqrt())
                        }
                    }
                };
                let expected = wi.z as f64 * (1.0 + lambda_exact);
                assert!(
                    (proj / expected - 1.0).abs() < 3e-3,
                    "{d:?} θ={th}: ∫D(wi·m)⁺ = {proj}, cos(1+Λ) = {expected}"
                );
                let total = integrate_hemisphere(alpha_ref(&d), 800, 256, |m| d.pdf(wi, m) as f64);
                // GGX exact; Beckmann's G1 approximation is within 0.35% (Walter et al. 2007).
                let tol = match d.kind {
                    MicrofacetKind::Ggx => 3e-3,
                    MicrofacetKind::Beckmann => 6e-3,
                };
                assert!((total - 1.0).abs() < tol, "{d:?} θ={th}: ∫pdf = {total}");
            }
        }
    }

    /// [`SLOPE_TOP`] against its f64 form between the nodes, where cot θ < SLOPE_MAX.
    #[test]
    fn slope_top_matches_its_f64_form() {
        let mut worst = 0.0f64;
        for i in 0..=100_000 {
            let low = (1.0 / SLOPE_MAX).atan();
            let theta = low + i as f64 / 100_000.0 * (std::f64::consts::FRAC_PI_2 - low);
            let (sin_t, cos_t) = theta.sin_cos();
            let w = sin_t / (1.0 + cos_t);
            worst = worst.max((slope_top(cos_t, sin_t) - slope_top_f64(w)).abs());
        }
        // Measured 1.0e-9 (C(cot θ) through SlopeCdf::eval, with e^{−x²} in f32: 8.4e-9).
        assert!(worst < 2e-9, "max error {worst:e}");
    }

    /// Beckmann's `g1_exact` against 1/(1 + Λ) with Λ in f64's precision.
    #[test]
    fn beckmann_g1_exact_is_accurate() {
        // Λ from erf(a) = 2/√π·e^{−a²}·Σ (2a²)ⁿ a/(1·3·…·(2n+1)), all terms positive (f64's
        // precision), over a = 1e-6 … 16 on a log scale.
        let erf = |a: f64| {
            let (mut term, mut sum, mut n) = (a, a, 0.0);
            while term > 1e-18 * sum {
                n += 1.0;
                term *= 2.0 * a * a / (2.0 * n + 1.0);
                sum += term;
            }
            2.0 * INV_SQRT_PI * (-a * a).exp() * sum
        };
        let d = MicrofacetDistribution::new(MicrofacetKind::Beckmann, 1.0, 1.0, true);
        let mut worst = 0.0f64;
        for i in 0..=20_000 {
            let v = Vec3::new(1.0, 0.0, 10f32.powf(-6.0 + 7.2 * i as f32 / 20_000.0)).normalize();
            let (xy, z2) = d.projected_roughness(v);
            let a = (z2 as f64 / xy as f64).sqrt();
            let lambda = 0.5 * (erf(a) - 1.0) + (-a * a).exp() * INV_SQRT_PI / (2.0 * a);
            worst = worst.max((d.g1_exact(v) * (1.0 + lambda) - 1.0).abs());
        }
        // Measured 1.2e-9 (the previous form, with the erfc below: 1.8e-8).
        assert!(worst < 1e-8, "max relative error of G1 {worst:e}");
    }

    /// `g1_exact` is 1/(1 + Λ) for the exact Λ (both kinds), and it normalizes the visible
    /// normals: ∫ D(m) max(0, wi·m) dm · g1_exact(wi)/cos θi = 1 to the quadrature's 1e-3, also
    /// where Walter's fit (in `pdf`) is 0.3 % off.
    #[test]
    fn g1_exact_normalizes_the_visible_normals() {
        let mut rng = Sampler::new(9, 4);
        for d in configs(true) {
            for _ in 0..300 {
                let v = luz_core::sampling::square_to_cosine_hemisphere(rng.next_2d());
                let (xy, z2) = d.projected_roughness(v);
                let exact = match d.kind {
                    MicrofacetKind::Ggx => 1.0 / (1.0 + d.lambda(v) as f64),
                    MicrofacetKind::Beckmann if xy > 0.0 => {
                        1.0 / (1.0 + beckmann_lambda_exact((z2 as f64 / xy as f64).sqrt()))
                    }
                    MicrofacetKind::Beckmann => 1.0,
                };
                let g = d.g1_exact(v);
                assert!((g / exact - 1.0).abs() < 1e-6, "{d:?} {v}: {g} vs {exact}");
            }
            for (th, ph) in [(30.0, 10.0), (75.0, 45.0), (89.0, 200.0)] {
                let wi = dir(th, ph);
                let total = integrate_hemisphere(alpha_ref(&d), 800, 256, |m| {
                    d.d(m) as f64 * wi.dot(m).max(0.0) as f64 * d.g1_exact(wi) / wi.z as f64
                });
                assert!((total - 1.0).abs() < 1e-3, "{d:?} θ={th}: ∫ = {total}");
            }
        }
        // The two agree where the fit is exact by construction, and differ where it is not.
        let d = MicrofacetDistribution::new(MicrofacetKind::Beckmann, 0.2, 0.2, true);
        let wi = dir(89.0, 0.0);
        let ratio = d.smith_g1(wi, Vec3::Z) as f64 / d.g1_exact(wi);
        assert!(ratio > 1.002 && ratio < 1.0031, "{ratio}");
    }

    /// Wilson–Hilferty: P(χ²_k ≥ x) through the normal approximation of (χ²/k)^{1/3}, accurate
    /// to a few percent of p for the hundreds of degrees of freedom used here.
    pub(crate) fn chi2_sf(x: f64, k: f64) -> f64 {
        let s = 2.0 / (9.0 * k);
        let z = ((x / k).cbrt() - (1.0 - s)) / s.sqrt();
        0.5 * erfc(z / std::f64::consts::SQRT_2)
    }

    /// Pearson's χ² of observed against expected counts, pooling bins expected below 5.
    /// Returns (statistic, degrees of freedom).
    pub(crate) fn chi2(observed: &[f64], expected: &[f64]) -> (f64, f64) {
        let (mut stat, mut dof) = (0.0, 0.0);
        let (mut po, mut pe) = (0.0, 0.0);
        for (&o, &e) in observed.iter().zip(expected) {
            if e < 5.0 {
                po += o;
                pe += e;
            } else {
                stat += (o - e) * (o - e) / e;
                dof += 1.0;
            }
        }
        if pe > 0.0 {
            stat += (po - pe) * (po - pe) / pe.max(1e-9);
            dof += 1.0;
        }
        (stat, dof - 1.0)
    }

    const NQ: usize = 24;
    const NPHI: usize = 24;

    /// Histogram of n samples of m over the (s, φ) bins, and the counts pdf predicts.
    fn histogram(
        sampler: &MicrofacetDistribution,
        pdf: &MicrofacetDistribution,
        wi: Vec3,
        n: usize,
        seed: u64,
    ) -> (Vec<f64>, Vec<f64>) {
        let alpha = alpha_ref(pdf);
        let mut obs = vec![0.0; NQ * NPHI];
        let mut rng = Sampler::new(seed, 0);
        for _ in 0..n {
            let (m, p) = sampler.sample(wi, rng.next_2d());
            if !(p > 0.0) {
                continue;
            }
            let q = s_of(alpha, m);
            let phi = (m.y as f64)
                .atan2(m.x as f64)
                .rem_euclid(std::f64::consts::TAU);
            let i = ((q * NQ as f64) as usize).min(NQ - 1);
            let j = ((phi / std::f64::consts::TAU * NPHI as f64) as usize).min(NPHI - 1);
            obs[i * NPHI + j] += 1.0;
        }
        let sub = 6;
        let mut exp = vec![0.0; NQ * NPHI];
        for i in 0..NQ {
            for j in 0..NPHI {
                let mut s = 0.0;
                for a in 0..sub {
                    let q = (i as f64 + (a as f64 + 0.5) / sub as f64) / NQ as f64;
                    let (cz, sr, jac) = s_map(alpha, q);
                    for b in 0..sub {
                        let phi = (j as f64 + (b as f64 + 0.5) / sub as f64) / NPHI as f64
                            * std::f64::consts::TAU;
                        let m =
                            Vec3::new((sr * phi.cos()) as f32, (sr * phi.sin()) as f32, cz as f32);
                        s += pdf.pdf(wi, m) as f64 * jac;
                    }
                }
                let area = std::f64::consts::TAU / (NQ * NPHI * sub * sub) as f64;
                exp[i * NPHI + j] = s * area * n as f64;
            }
        }
        (obs, exp)
    }

    /// The sampled normals follow `pdf`: Pearson χ² at a familywise α = 0.01 (Bonferroni over
    /// every configuration, both sampling modes and three incident directions), 100 000
    /// samples each, fixed seeds.
    #[test]
    fn sampling_matches_pdf_chi_square() {
        let mut cases = Vec::new();
        for visible in [true, false] {
            for d in configs(visible) {
                for (th, ph) in [(5.0, 0.0), (50.0, 30.0), (85.0, 250.0)] {
                    cases.push((d, dir(th, ph)));
                }
            }
        }
        let alpha_each = 0.01 / cases.len() as f64;
        let mut worst = 1.0f64;
        for (k, (d, wi)) in cases.iter().enumerate() {
            let (obs, exp) = histogram(d, d, *wi, 100_000, k as u64);
            let (stat, dof) = chi2(&obs, &exp);
            let p = chi2_sf(stat, dof);
            worst = worst.min(p);
            assert!(
                p > alpha_each,
                "{d:?} wi={wi}: χ²={stat:.1} dof={dof} p={p:.2e}"
            );
        }
        eprintln!("{} χ² tests, smallest p = {worst:.3e}", cases.len());

        // Power: normals drawn 10% rougher than the pdf says are caught.
        for kind in [MicrofacetKind::Beckmann, MicrofacetKind::Ggx] {
            let d = MicrofacetDistribution::new(kind, 0.3, 0.3, true);
            let rougher = MicrofacetDistribution::new(kind, 0.33, 0.33, true);
            let (obs, exp) = histogram(&rougher, &d, dir(50.0, 30.0), 200_000, 99);
            let (stat, dof) = chi2(&obs, &exp);
            let p = chi2_sf(stat, dof);
            assert!(
                p < 1e-6,
                "{kind:?}: a 10% roughness error went unnoticed (p = {p:.2e})"
            );
        }
    }

    #[test]
    fn sampled_pdf_is_the_pdf_and_samples_face_wi() {
        let mut rng = Sampler::new(7, 3);
        for visible in [true, false] {
            for d in configs(visible) {
                for _ in 0..2000 {
                    let wi = luz_core::sampling::square_to_cosine_hemisphere(rng.next_2d());
                    let (m, p) = d.sample(wi, rng.next_2d());
                    if p == 0.0 {
                        continue;
                    }
                    assert!((m.length() - 1.0).abs() < 1e-5 && m.z >= 0.0, "{m}");
                    assert_eq!(p, d.pdf(wi, m));
                    if visible {
                        assert!(wi.dot(m) >= -1e-6, "a visible normal faces away: {wi} {m}");
                    }
                }
            }
        }
    }

    #[test]
    fn extreme_parameters_stay_finite() {
        let alphas = [
            (1e-4, 1e-4),
            (1e-3, 1e-3),
            (1.0, 1.0),
            (1e-4, 1e-2),
            (0.01, 1.0),
            (1.0, 0.01),
            (0.0, 0.0),
        ];
        let mut rng = Sampler::new(11, 0);
        let mut dirs = vec![
            Vec3::Z,
            -Vec3::Z,
            Vec3::X,
            Vec3::new(0.0, -1.0, 0.0),
            Vec3::new(1.0, 0.0, 1e-7).normalize(),
            Vec3::new(0.6, 0.8, 1e-7),
            Vec3::new(0.6, 0.8, -1e-7),
        ];
        for _ in 0..300 {
            let mut v = luz_core::sampling::square_to_uniform_sphere(rng.next_2d());
            if dirs.len() % 3 == 0 {
                v.z *= 1e-4;
                v = v.normalize();
            }
            dirs.push(v);
        }
        let us = [
            Vec2::ZERO,
            Vec2::new(1.0 - f32::EPSILON, 1.0 - f32::EPSILON),
            Vec2::new(0.5, 0.25),
            Vec2::new(1e-7, 0.999_999),
        ];
        for kind in [MicrofacetKind::Beckmann, MicrofacetKind::Ggx] {
            for visible in [true, false] {
                for (au, av) in alphas {
                    let d = MicrofacetDistribution::new(kind, au, av, visible);
                    for &wi in &dirs {
                        let l = d.lambda(wi);
                        assert!(l.is_finite() && l >= 0.0, "{d:?} Λ({wi}) = {l}");
                        for &m in &dirs {
                            let v = [d.d(m), d.smith_g1(wi, m), d.g(wi, m, m), d.pdf(wi, m)];
                            assert!(
                                v.iter().all(|x| x.is_finite() && *x >= 0.0),
                                "{d:?} wi={wi} m={m}: {v:?}"
                            );
                            assert!(v[1] <= 1.0);
                        }
                        for u in us.iter().copied().chain((0..20).map(|_| rng.next_2d())) {
                            let (m, p) = d.sample(wi, u);
                            assert!(m.is_finite() && p.is_finite() && p >= 0.0, "{d:?} {wi} {u}");
                            if p > 0.0 {
                                assert!((m.length() - 1.0).abs() < 1e-4, "{d:?} {wi} {u}: {m}");
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn lambda_and_g1_agree_and_beckmann_approximation_is_close() {
        let mut rng = Sampler::new(5, 5);
        for d in configs(true) {
            for _ in 0..500 {
                let v = luz_core::sampling::square_to_cosine_hemisphere(rng.next_2d());
                let g1 = d.smith_g1(v, Vec3::Z);
                let l = d.lambda(v);
                assert!((g1 - 1.0 / (1.0 + l)).abs() < 1e-5, "{d:?} {v}");
                if d.kind == MicrofacetKind::Beckmann {
                    let (xy, z2) = d.projected_roughness(v);
                    if xy > 0.0 {
                        let exact =
                            1.0 / (1.0 + beckmann_lambda_exact((z2 as f64 / xy as f64).sqrt()));
                        assert!(
                            (g1 as f64 / exact - 1.0).abs() < 4e-3,
                            "{d:?} {v}: {g1} vs {exact}"
                        );
                    }
                }
            }
        }
    }

    fn props(entries: Vec<(&str, luz_core::props::Value)>) -> Props {
        let pos = luz_core::props::SrcPos {
            file: "t.xml".into(),
            line: 1,
            col: 1,
        };
        let mut p = Props::new(
            "bsdf",
            "roughconductor",
            pos.clone(),
            std::path::Path::new("."),
        );
        for (n, v) in entries {
            p.insert(n, v, pos.clone()).unwrap();
        }
        p
    }

    #[test]
    fn props_follow_mitsuba() {
        use luz_core::props::Value::{Bool, Float, Str};
        let d = MicrofacetDistribution::from_props(&mut props(vec![])).unwrap();
        assert_eq!(
            d,
            MicrofacetDistribution::new(MicrofacetKind::Beckmann, 0.1, 0.1, true)
        );
        let mut p = props(vec![
            ("distribution", Str("GGX".into())),
            ("alpha_u", Float(0.2)),
            ("alpha_v", Float(0.4)),
            ("sample_visible", Bool(false)),
        ]);
        let d = MicrofacetDistribution::from_props(&mut p).unwrap();
        p.finish().unwrap();
        assert_eq!(
            d,
            MicrofacetDistribution::new(MicrofacetKind::Ggx, 0.2, 0.4, false)
        );
        let err = |e: Vec<(&str, luz_core::props::Value)>| {
            MicrofacetDistribution::from_props(&mut props(e))
                .unwrap_err()
                .to_string()
        };
        let e = err(vec![
            ("alpha", Float(0.2)),
            ("alpha_u", Float(0.1)),
            ("alpha_v", Float(0.1)),
        ]);
        assert!(e.contains("not both"), "{e}");
        let e = err(vec![("alpha_u", Float(0.1))]);
        assert!(e.contains("together"), "{e}");
        let e = err(vec![("distribution", Str("phong".into()))]);
        assert!(e.contains("beckmann, ggx"), "{e}");
        let e = err(vec![("alpha", Float(-0.1))]);
        assert!(e.contains("non-negative"), "{e}");
        let mut p = props(vec![("alpha", Float(0.0))]);
        let d = MicrofacetDistribution::from_props(&mut p).unwrap();
        assert_eq!(d.alpha_u, MIN_ALPHA);
        assert_eq!(p.take_warnings().len(), 1);
    }
}
