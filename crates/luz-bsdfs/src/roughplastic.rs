//! `roughplastic`: a rough dielectric coating over a diffuse base (Mitsuba 3's `roughplastic`;
//! Weidlich & Wilkie 2007, "Arbitrarily Layered Micro-Facet Surfaces"; Kelemen &
//! Szirmay-Kalos 2001 for the coupling of the two lobes through the coating's transmittance).
//!
//! | parameter              | type              | default         | meaning                                  |
//! |------------------------|-------------------|-----------------|------------------------------------------|
//! | `distribution`         | string            | `beckmann`      | `beckmann` or `ggx`                      |
//! | `alpha`                | float             | 0.1             | roughness α of the coating (isotropic only, as Mitsuba; clamped to ≥ 1e-4) |
//! | `sample_visible`       | boolean           | true            | sample visible normals                   |
//! | `diffuse_reflectance`  | rgb/float/texture | 0.5             | albedo ρ of the base                     |
//! | `specular_reflectance` | rgb/float/texture | 1               | scales the coating's glossy reflection   |
//! | `int_ior`, `ext_ior`   | float or string   | `polypropylene`, `air` | indices inside / outside the coating |
//! | `nonlinear`            | boolean           | false           | colour shift of internal bounces (see `plastic`) |
//!
//! f = F(wi·h) D(h) G(wi, wo, h) / (4 cos θi cos θo) · specular_reflectance
//!   + ρ̃ T(θi) T(θo) / (π η²),
//!
//! with h the half vector, T(θ) the coating's directional transmittance and ρ̃ = ρ/(1 − R̄_int)
//! (or ρ/(1 − ρ R̄_int) when `nonlinear`), R̄_int the coating's cosine-weighted hemispherical
//! reflectance seen from inside. As Mitsuba 3, T is tabulated at 64 values of cos θ (linear in
//! cos θ, 1e-6 for the first) and interpolated linearly, and both T and R̄_int are integrals of
//! the rough dielectric over the visible normals, ∫ (1 − F(wi·m)) G1(wt, m) D_wi(m) dm (and
//! ∫ F G1(wr, m) D_wi(m) dm for the reflectance), by tensor Gauss–Legendre quadrature on the
//! unit square of the visible-normal sampler: 32² nodes when the light enters a denser medium,
//! 128² otherwise (total internal reflection makes the integrand discontinuous).
//!
//! The glossy lobe is sampled with probability ∝ (1 − T(θi))·w, the diffuse (cosine-weighted)
//! one ∝ T(θi)(1 − w), w = mean(specular)/(mean(diffuse) + mean(specular)). One-sided.
//!
//! ```xml
//! <bsdf type="roughplastic"><string name="distribution" value="ggx"/>
//!     <float name="alpha" value="0.2"/><rgb name="diffuse_reflectance" value="0.1, 0.3, 0.6"/></bsdf>
//! ```

use crate::fresnel::fresnel_dielectric;
use crate::microfacet::{
    MicrofacetDistribution, MicrofacetKind, beckmann_slope_x, beckmann_slope_y,
};
use crate::plastic::{
    channel_mean, diffuse_scale, read_params, sampling_weight, specular_probability,
};
use glam::{Vec2, Vec3};
use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, BsdfSample, ShadingPoint, frame, ValuedSample};
use luz_core::props::{Props, Result};
use luz_core::sampling::{
    cosine_hemisphere_pdf, square_to_cosine_hemisphere, square_to_uniform_disk_concentric,
};
use luz_core::texture::{RgbParam, Texture};
use luz_core::{INV_PI, Rgb};
use std::sync::{Arc, Mutex};

/// Number of cos θ values of the transmittance table (Mitsuba's `MI_ROUGH_TRANSMITTANCE_RES`).
const TABLE_RES: usize = 64;

pub struct RoughPlastic {
    pub distribution: MicrofacetDistribution,
    /// η = int_ior / ext_ior.
    pub eta: f32,
    pub diffuse_reflectance: RgbParam,
    pub specular_reflectance: RgbParam,
    pub nonlinear: bool,
    pub specular_sampling_weight: f32,
    /// T at cos θ = max(1e-6, i/63), i = 0…63.
    pub external_transmittance: [f32; TABLE_RES],
    /// R̄_int: cosine-weighted hemispherical reflectance of the coating from inside.
    pub internal_reflectance: f32,
    /// ρ̃ (`diffuse_scale`) of a constant `diffuse_reflectance`, computed once.
    pub diffuse_scaled: Option<Rgb>,
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Bsdf>> {
    let distribution = MicrofacetDistribution::from_props(props)?;
    if !distribution.is_isotropic() {
        return Err(props.error(
            "alpha_u",
            "'roughplastic' does not support anisotropic roughness (as Mitsuba 3)",
        ));
    }
    let (eta, diffuse_reflectance, specular_reflectance, nonlinear) = read_params(props)?;
    let specular_sampling_weight = sampling_weight(
        channel_mean(diffuse_reflectance.as_ref()),
        channel_mean(specular_reflectance.as_ref()),
    );
    Ok(Arc::new(RoughPlastic::new(
        distribution,
        eta,
        diffuse_reflectance,
        specular_reflectance,
        nonlinear,
        specular_sampling_weight,
    )))
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton's method on Pₙ; Abramowitz & Stegun
/// 25.4.29).
pub(crate) fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                // P_n(x) and P_{n−1}(x) by the three-term recurrence.
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() < 1e-15 {
                    break;
                }
            }
            (x, 2.0 / ((1.0 - x * x) * dp * dp))
        })
        .collect()
}

/// The GGX visible normal the tables' quadrature uses at `u`: the mapping of Mitsuba 3
/// (Heitz 2018's projected-hemisphere construction fed by the concentric disk map instead of
/// polar coordinates), so that both renderers make the same quadrature error; the mapping
/// changes only how the unit square covers the visible normals, not their density. (Beckmann
/// uses its sampler's normals, see [`visible_integral`].)
#[cfg(test)]
fn table_normal(d: &MicrofacetDistribution, wi: Vec3, u: Vec2) -> Vec3 {
    table_normal_at(d, wi, DiskNode::new(u))
}

/// What [`table_normal`] computes from the node `u` alone: the concentric disk point p and
/// √(1 − p.x²), the rim of the squashed half-disk. [`Quadrature`] keeps them per node, so
/// that the 64 table rows do not map the unit square again (the same operations on the same
/// values, so the same bits).
#[derive(Clone, Copy)]
struct DiskNode {
    p: Vec2,
    rim: f32,
}

impl DiskNode {
    fn new(u: Vec2) -> Self {
        let p = square_to_uniform_disk_concentric(u);
        DiskNode {
            p,
            rim: (1.0 - p.x * p.x).max(0.0).sqrt(),
        }
    }
}

/// [`table_normal`] at the node whose disk point is `node`.
#[inline(always)]
fn table_normal_at(d: &MicrofacetDistribution, wi: Vec3, node: DiskNode) -> Vec3 {
    // Stretch to unit roughness; wi then lies at (sin θ, 0, cos θ) after a rotation by φ.
    let w = Vec3::new(d.alpha_u * wi.x, d.alpha_v * wi.y, wi.z).normalize();
    let r = (w.x * w.x + w.y * w.y).sqrt();
    let (sin_phi, cos_phi) = if r > 0.0 {
        (w.y / r, w.x / r)
    } else {
        (0.0, 1.0)
    };
    let (cos_t, sin_t) = (w.z, r);
    let mut p = node.p;
    // Squash the far half of the disk by the visible fraction (Heitz 2018, §4).
    let s = 0.5 * (1.0 + cos_t);
    p.y = (1.0 - s) * node.rim + s * p.y;
    let z = (1.0 - p.length_squared()).max(0.0).sqrt();
    // The point on the hemisphere around w, as a slope of the unit-roughness surface.
    let inv = 1.0 / (sin_t * p.y + cos_t * z);
    let (sx, sy) = ((cos_t * p.y - sin_t * z) * inv, p.x * inv);
    let x = (cos_phi * sx - sin_phi * sy) * d.alpha_u;
    let y = (sin_phi * sx + cos_phi * sy) * d.alpha_v;
    Vec3::new(-x, -y, 1.0).normalize()
}

/// Tensor Gauss–Legendre quadrature on the unit square: `nodes` on [−1, 1] in each dimension,
/// and for GGX's [`table_normal`] the disk points of the node pairs (row-major in `nodes`).
struct Quadrature {
    nodes: Vec<(f64, f64)>,
    disk: Vec<DiskNode>,
}

/// The unit-square coordinate of a Gauss–Legendre node on [−1, 1].
fn u_of(x: f64) -> f32 {
    (0.5 * x + 0.5) as f32
}

impl Quadrature {
    fn new(n: usize) -> Self {
        let nodes = gauss_legendre(n);
        let disk = nodes
            .iter()
            .flat_map(|&(x, _)| {
                nodes
                    .iter()
                    .map(move |&(y, _)| DiskNode::new(Vec2::new(u_of(x), u_of(y))))
            })
            .collect();
        Quadrature { nodes, disk }
    }
}

/// ∫ g(m) D_wi(m) dm over the visible normals of `wi`, by tensor Gauss–Legendre quadrature of
/// `g(m(u))` over the unit square.
fn visible_integral(
    d: &MicrofacetDistribution,
    wi: Vec3,
    q: &Quadrature,
    g: impl Fn(Vec3) -> f64,
) -> f64 {
    let nodes = &q.nodes[..];
    let mut sum = 0.0;
    if d.kind == MicrofacetKind::Beckmann {
        // The normals of `MicrofacetDistribution::sample` (Vec3::Z where it has none), whose
        // slope x̃ depends on u₁ only and ỹ on u₂ only: one inversion per node and dimension
        // instead of one per node pair.
        let view = d.beckmann_view(wi);
        let ys: Vec<f64> = nodes.iter().map(|&(y, _)| beckmann_slope_y(u_of(y))).collect();
        for &(x, wx) in nodes {
            let sx = beckmann_slope_x(view.cos_t, view.sin_t, u_of(x));
            for (&(_, wy), &sy) in nodes.iter().zip(&ys) {
                let m = d.beckmann_normal(&view, sx, sy);
                let m = if m.is_finite() { m } else { Vec3::Z };
                sum += 0.25 * wx * wy * g(m);
            }
        }
        return sum;
    }
    for (&(_, wx), row) in nodes.iter().zip(q.disk.chunks_exact(nodes.len())) {
        for (&(_, wy), &node) in nodes.iter().zip(row) {
            let m = table_normal_at(d, wi, node);
            if m.is_finite() {
                sum += 0.25 * wx * wy * g(m);
            }
        }
    }
    sum
}

fn quadrature_res(eta: f32) -> usize {
    if eta > 1.0 { 32 } else { 128 }
}

/// Directional transmittance of the rough interface for light arriving along `wi` (upper
/// hemisphere) with relative index `eta` below: ∫ (1 − F(wi·m)) G1(wt, m) D_wi(m) dm.
fn rough_transmittance(
    d: &MicrofacetDistribution,
    wi: Vec3,
    eta: f32,
    q: &Quadrature,
) -> f64 {
    visible_integral(d, wi, q, |m| {
        let c = wi.dot(m);
        let (f, cos_t, _, eta_ti) = fresnel_dielectric(c, eta);
        // Refraction about m: wt = (η_ti (wi·m) + cos θt) m − η_ti wi.
        let wt = m * (eta_ti * c + cos_t) - wi * eta_ti;
        if wt.z * wi.z >= 0.0 {
            0.0
        } else {
            ((1.0 - f) * d.smith_g1(wt, m)) as f64
        }
    })
}

/// Directional reflectance of the rough interface: ∫ F(wi·m) G1(wr, m) D_wi(m) dm.
fn rough_reflectance(d: &MicrofacetDistribution, wi: Vec3, eta: f32, q: &Quadrature) -> f64 {
    visible_integral(d, wi, q, |m| {
        let c = wi.dot(m);
        let wr = 2.0 * c * m - wi;
        if wr.z <= 0.0 || wi.z <= 0.0 {
            0.0
        } else {
            (fresnel_dielectric(c, eta).0 * d.smith_g1(wr, m)) as f64
        }
    })
}

/// The table's cos θ values: max(1e-6, i/63).
fn table_cos(i: usize) -> f32 {
    (i as f32 / (TABLE_RES - 1) as f32).max(1e-6)
}

type Tables = ([f32; TABLE_RES], f32);
type TableKey = (MicrofacetKind, u32, u32);

/// Computed tables by (distribution kind, α bits, η bits): the quadrature takes a noticeable
/// fraction of a second, and scenes (and tests) create the same material many times.
static TABLE_CACHE: Mutex<Vec<(TableKey, Tables)>> = Mutex::new(Vec::new());

/// T at the 64 table cosines and R̄_int, for roughness `d.alpha_u` and relative index `eta`.
fn tables(d: &MicrofacetDistribution, eta: f32) -> Tables {
    let key = (d.kind, d.alpha_u.to_bits(), eta.to_bits());
    if let Some(t) = TABLE_CACHE
        .lock()
        .ok()
        .and_then(|c| c.iter().find(|(k, _)| *k == key).map(|(_, t)| *t))
    {
        return t;
    }
    // The tables integrate over visible normals, whatever `sample_visible` says for
    // sampling (as Mitsuba 3).
    let vis = MicrofacetDistribution {
        sample_visible: true,
        ..*d
    };
    let ext_nodes = Quadrature::new(quadrature_res(eta));
    let int_nodes = Quadrature::new(quadrature_res(1.0 / eta));
    // Rows in parallel (a second per material on one core otherwise); summed in row order, so
    // the result does not depend on the thread count.
    use rayon::prelude::*;
    let rows: Vec<(f32, f64)> = (0..TABLE_RES)
        .into_par_iter()
        .map(|i| {
            let mu = table_cos(i);
            let wi = Vec3::new((1.0 - mu * mu).sqrt(), 0.0, mu);
            let t = (rough_transmittance(&vis, wi, eta, &ext_nodes) as f32).clamp(0.0, 1.0);
            (t, rough_reflectance(&vis, wi, 1.0 / eta, &int_nodes) * mu as f64)
        })
        .collect();
    let mut external_transmittance = [0.0f32; TABLE_RES];
    let mut internal = 0.0f64;
    for (t, (e, r)) in external_transmittance.iter_mut().zip(rows) {
        *t = e;
        internal += r;
    }
    let internal_reflectance = ((2.0 * internal / TABLE_RES as f64) as f32).clamp(0.0, 1.0);
    let t = (external_transmittance, internal_reflectance);
    if let Ok(mut c) = TABLE_CACHE.lock() {
        c.push((key, t));
    }
    t
}

/// A vertex's terms that depend on wi alone: T(cos θi), the specular lobe's probability and
/// G1(wi) ([`MicrofacetDistribution::g1_front`]).
struct Incident {
    ti: f32,
    p_spec: f32,
    g1: f32,
}

impl RoughPlastic {
    pub fn new(
        distribution: MicrofacetDistribution,
        eta: f32,
        diffuse_reflectance: Arc<dyn Texture>,
        specular_reflectance: Arc<dyn Texture>,
        nonlinear: bool,
        specular_sampling_weight: f32,
    ) -> Self {
        let (external_transmittance, internal_reflectance) = tables(&distribution, eta);
        let diffuse_scaled = diffuse_reflectance
            .constant()
            .map(|rho| diffuse_scale(rho, internal_reflectance, nonlinear));
        RoughPlastic {
            distribution,
            eta,
            diffuse_reflectance: diffuse_reflectance.into(),
            specular_reflectance: specular_reflectance.into(),
            nonlinear,
            specular_sampling_weight,
            external_transmittance,
            internal_reflectance,
            diffuse_scaled,
        }
    }

    /// T(cos θ) interpolated linearly in the table (Mitsuba's `lerp_gather`).
    fn transmittance(&self, cos: f32) -> f32 {
        let x = cos.clamp(0.0, 1.0) * (TABLE_RES - 1) as f32;
        // The index through u32, not usize (x is in [0, 63], or NaN: 0 either way): the
        // conversions from and to f32 are then single instructions, not 64-bit unsigned ones.
        let i = (x as u32).min(TABLE_RES as u32 - 2);
        let (v0, v1) = (
            self.external_transmittance[i as usize],
            self.external_transmittance[i as usize + 1],
        );
        let t = x - i as f32;
        (v0 + (v1 - v0) * t).clamp(0.0, 1.0)
    }

    fn prob_specular(&self, t_i: f32) -> f32 {
        let w = self.specular_sampling_weight;
        specular_probability((1.0 - t_i) * w, t_i * (1.0 - w))
    }

    /// What depends on wi (above the surface) alone, for a vertex's evaluation and sample.
    #[inline]
    fn incident(&self, wi: Vec3) -> Incident {
        let ti = self.transmittance(wi.z);
        Incident {
            ti,
            p_spec: self.prob_specular(ti),
            g1: self.distribution.g1_front(wi),
        }
    }

    /// [`Bsdf::eval_pdf`] for wi and wo above the surface, given wi's [`Incident`] terms.
    // Always inlined (into both halves of `eval_pdf_sample`): out of line it cost a call, its
    // arguments and result through memory, twice per vertex.
    #[inline(always)]
    fn values(&self, sp: &ShadingPoint, wi: Vec3, wo: Vec3, at: &Incident) -> (Rgb, f32) {
        let (ti, p_spec) = (at.ti, at.p_spec);
        let d = &self.distribution;
        let h = (wi + wo).normalize();
        let dh = d.d(h);
        let g1i = d.smith_g1_from(wi, h, at.g1);
        let spec = if dh > 0.0 {
            // wi·h = wo·h; their mean keeps f(wi, wo) = f(wo, wi) bit for bit where F is steep
            // (near the critical angle when η < 1).
            let f = fresnel_dielectric(0.5 * (wi.dot(h) + wo.dot(h)), self.eta).0;
            let g = g1i * d.smith_g1(wo, h);
            self.specular_reflectance.eval(sp.uv) * (f * dh * g / (4.0 * wi.z * wo.z))
        } else {
            Rgb::ZERO
        };
        let rho = self.diffuse_scaled.unwrap_or_else(|| {
            diffuse_scale(
                self.diffuse_reflectance.eval(sp.uv),
                self.internal_reflectance,
                self.nonlinear,
            )
        });
        let t = ti * self.transmittance(wo.z);
        let v = spec + rho * (INV_PI * t / (self.eta * self.eta));
        let v = if crate::all_finite(v) {
            v.max(Rgb::ZERO)
        } else {
            Rgb::ZERO
        };
        // The density, as `pdf` computes it.
        let spec_pdf = if d.sample_visible {
            dh * g1i / (4.0 * wi.z)
        } else {
            d.pdf_from(wi, h, dh, g1i) / (4.0 * wo.dot(h))
        };
        let p = p_spec * spec_pdf + (1.0 - p_spec) * cosine_hemisphere_pdf(wo);
        (v, if p.is_finite() { p.max(0.0) } else { 0.0 })
    }

    /// [`Bsdf::sample_valued`] for wi above the surface, given wi's [`Incident`] terms, as
    /// `out` of the sample and its value (`|s, _| s` for the sample alone: no pair returned and
    /// unpacked).
    #[inline(always)]
    fn sample_with<T>(
        &self,
        sp: &ShadingPoint,
        wi: Vec3,
        (u1, u2): (f32, Vec2),
        at: &Incident,
        out: impl FnOnce(BsdfSample, (Rgb, f32)) -> T,
    ) -> Option<T> {
        let (wo, lobe) = if u1 < at.p_spec {
            // The normal only: the sample's pdf is `eval_pdf`'s, of the direction.
            let m = self.distribution.sample_facing_normal(wi, u2)?;
            (
                (2.0 * wi.dot(m) * m - wi).normalize(),
                BsdfFlags::GLOSSY_REFLECTION,
            )
        } else {
            (
                square_to_cosine_hemisphere(u2),
                BsdfFlags::DIFFUSE_REFLECTION,
            )
        };
        if !frame::same_upper(wi, wo) {
            return None;
        }
        // One evaluation for both: eval_pdf's pdf has the bits of `pdf`.
        let (f, pdf) = self.values(sp, wi, wo, at);
        if !(pdf > 0.0) {
            return None;
        }
        let weight = f * (wo.z / pdf);
        if !crate::all_finite(weight) {
            return None;
        }
        Some(out(
            BsdfSample {
                wo,
                weight,
                pdf,
                eta: 1.0,
                lobe,
            },
            (f, pdf),
        ))
    }

    /// [`Bsdf::sample_valued`]: T(cos θi) and the lobe probability once, for the sampling and
    /// the evaluation.
    #[inline(always)]
    fn sample_at<T>(
        &self,
        sp: &ShadingPoint,
        wi: Vec3,
        u: (f32, Vec2),
        out: impl FnOnce(BsdfSample, (Rgb, f32)) -> T,
    ) -> Option<T> {
        if !(wi.z > 0.0) {
            return None;
        }
        self.sample_with(sp, wi, u, &self.incident(wi), out)
    }

    /// [`Bsdf::eval_pdf_sample_valued`]: both with one T(cos θi), lobe probability and G1(wi).
    #[inline(always)]
    fn eval_pdf_sample_at<T>(
        &self,
        sp: &ShadingPoint,
        (wi, wo): (Vec3, Vec3),
        u: (f32, Vec2),
        out: impl FnOnce(BsdfSample, (Rgb, f32)) -> T,
    ) -> ((Rgb, f32), Option<T>) {
        if !(wi.z > 0.0) {
            return ((Rgb::ZERO, 0.0), None);
        }
        let at = self.incident(wi);
        let value = if wo.z > 0.0 {
            self.values(sp, wi, wo, &at)
        } else {
            (Rgb::ZERO, 0.0)
        };
        (value, self.sample_with(sp, wi, u, &at, out))
    }
}

impl Bsdf for RoughPlastic {
    fn flags(&self) -> BsdfFlags {
        BsdfFlags::GLOSSY_REFLECTION | BsdfFlags::DIFFUSE_REFLECTION
    }

    /// The value part of [`Bsdf::eval_pdf`] (its pdf part is a few instructions more).
    fn eval(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> Rgb {
        self.eval_pdf(ctx, sp, wi, wo).0
    }

    /// `(eval, pdf)` sharing the half vector, D(h), G1(wi, h) and the transmittance at wi; the
    /// pdf has the bits of [`Bsdf::pdf`] (as the proptest checks).
    fn eval_pdf(&self, _: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        if !frame::same_upper(wi, wo) {
            return (Rgb::ZERO, 0.0);
        }
        self.values(sp, wi, wo, &self.incident(wi))
    }

    fn pdf(&self, _: &BsdfContext, _: &ShadingPoint, wi: Vec3, wo: Vec3) -> f32 {
        if !frame::same_upper(wi, wo) {
            return 0.0;
        }
        let d = &self.distribution;
        let p_spec = self.prob_specular(self.transmittance(wi.z));
        let h = (wi + wo).normalize();
        // Density of the reflected direction: pdf(m)/(4 wo·h) (Walter et al. 2007, eq. 14).
        let spec = if d.sample_visible {
            d.d(h) * d.smith_g1(wi, h) / (4.0 * wi.z)
        } else {
            d.pdf(wi, h) / (4.0 * wo.dot(h))
        };
        let p = p_spec * spec + (1.0 - p_spec) * cosine_hemisphere_pdf(wo);
        if p.is_finite() { p.max(0.0) } else { 0.0 }
    }

    fn sample(
        &self,
        _: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> Option<BsdfSample> {
        self.sample_at(sp, wi, (u1, u2), |s, _| s)
    }

    fn eval_pdf_sample(
        &self,
        _: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        wo: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> ((Rgb, f32), Option<BsdfSample>) {
        self.eval_pdf_sample_at(sp, (wi, wo), (u1, u2), |s, _| s)
    }

    /// The sample with the evaluation that weighted it (`eval_pdf`'s bits: the same terms).
    fn sample_valued(
        &self,
        _: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> Option<ValuedSample> {
        self.sample_at(sp, wi, (u1, u2), |s, v| (s, v))
    }

    fn eval_pdf_sample_valued(
        &self,
        _: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        wo: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> ((Rgb, f32), Option<ValuedSample>) {
        self.eval_pdf_sample_at(sp, (wi, wo), (u1, u2), |s, v| (s, v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::conductor::tests::props;
    use crate::microfacet::tests::{chi2, chi2_sf};
    use luz_core::props::Value;
    use luz_core::rng::Sampler;
    use luz_core::sampling::square_to_uniform_sphere;

    fn build(entries: Vec<(&str, Value)>) -> Arc<dyn Bsdf> {
        let mut p = props("roughplastic", entries);
        let b = create(&mut p).unwrap();
        p.finish().unwrap();
        b
    }

    fn ctx() -> (BsdfContext, ShadingPoint) {
        (BsdfContext::default(), ShadingPoint::default())
    }

    fn variants() -> Vec<(String, Arc<dyn Bsdf>)> {
        let mut v = Vec::new();
        for dist in ["beckmann", "ggx"] {
            for alpha in [1e-4f32, 0.05, 0.3, 1.0] {
                for (rho, nonlinear) in [(0.5, false), (1.0, false), (1.0, true), (0.0, false)] {
                    v.push((
                        format!("{dist} α={alpha} ρ={rho} nonlinear={nonlinear}"),
                        build(vec![
                            ("distribution", Value::Str(dist.into())),
                            ("alpha", Value::Float(alpha as f64)),
                            ("diffuse_reflectance", Value::Float(rho)),
                            ("nonlinear", Value::Bool(nonlinear)),
                        ]),
                    ));
                }
            }
        }
        v.push((
            "η<1 unselected visible".into(),
            build(vec![
                ("int_ior", Value::Float(1.0)),
                ("ext_ior", Value::Float(1.5)),
                ("sample_visible", Value::Bool(false)),
                ("alpha", Value::Float(0.4)),
            ]),
        ));
        v
    }

    #[test]
    fn smooth_limit_matches_fresnel() {
        // α → 0: T(θ) → 1 − F(θ) and R̄_int → the smooth internal diffuse reflectance.
        let d = MicrofacetDistribution::new(MicrofacetKind::Beckmann, 1e-4, 1e-4, true);
        let eta = 1.5f32;
        let rp = RoughPlastic::new(
            d,
            eta,
            Arc::new(luz_core::texture::ConstantTexture(Rgb::splat(0.5))),
            Arc::new(luz_core::texture::ConstantTexture(Rgb::ONE)),
            false,
            0.5,
        );
        for i in 1..TABLE_RES {
            let mu = table_cos(i);
            let expect = 1.0 - fresnel_dielectric(mu, eta).0;
            assert!(
                (rp.external_transmittance[i] - expect).abs() < 1e-3,
                "μ={mu}"
            );
        }
        let n = 100_000;
        let mut s = 0.0f64;
        for i in 0..n {
            let c = (((i as f64) + 0.5) / n as f64).sqrt();
            s += fresnel_dielectric(c as f32, 1.0 / eta).0 as f64;
        }
        let exact = (s / n as f64) as f32;
        // The 64-point table rule of Mitsuba is coarse near the critical angle.
        assert!(
            (rp.internal_reflectance - exact).abs() < 0.02,
            "{} vs {exact}",
            rp.internal_reflectance
        );
    }

    #[test]
    fn weight_is_eval_cos_over_pdf_and_values_are_finite() {
        let (c, sp) = ctx();
        for (name, b) in variants() {
            let mut rng = Sampler::new(5, 2);
            for _ in 0..2000 {
                let wi = square_to_uniform_sphere(rng.next_2d());
                let wo = square_to_uniform_sphere(rng.next_2d());
                let f = b.eval(&c, &sp, wi, wo);
                let p = b.pdf(&c, &sp, wi, wo);
                assert!(
                    f.is_finite() && f.min_element() >= 0.0 && p.is_finite() && p >= 0.0,
                    "{name}"
                );
                if let Some(s) = b.sample(&c, &sp, wi, rng.next_1d(), rng.next_2d()) {
                    let f = b.eval(&c, &sp, wi, s.wo);
                    let pdf = b.pdf(&c, &sp, wi, s.wo);
                    let expect = f * s.wo.z / pdf;
                    assert!(
                        s.weight.is_finite() && s.weight.min_element() >= 0.0,
                        "{name}"
                    );
                    assert!(
                        (s.weight - expect).abs().max_element()
                            <= 1e-3 * (1.0 + expect.max_element()),
                        "{name}: weight {} vs {expect}",
                        s.weight
                    );
                    assert!((s.pdf - pdf).abs() <= 1e-4 * pdf, "{name}");
                }
            }
            for z in [1e-7f32, 1e-5, 1e-3] {
                let wi = Vec3::new((1.0 - z * z).sqrt(), 0.0, z);
                for wo in [
                    wi,
                    Vec3::new(-wi.x, 0.0, z),
                    Vec3::new(0.0, wi.x, z),
                    Vec3::Z,
                ] {
                    let f = b.eval(&c, &sp, wi, wo);
                    let p = b.pdf(&c, &sp, wi, wo);
                    assert!(
                        f.is_finite() && f.min_element() >= 0.0 && p.is_finite() && p >= 0.0,
                        "{name}"
                    );
                }
                for u1 in [0.0, 0.5, 0.999] {
                    if let Some(s) = b.sample(&c, &sp, wi, u1, Vec2::new(0.3, 0.7)) {
                        assert!(
                            s.weight.is_finite() && s.weight.min_element() >= 0.0,
                            "{name}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn albedo_is_at_most_one() {
        // Mean sample weight, 3σ one-sided bound (plus the ~1 % of the fitted Smith G1 and the
        // table's quadrature, which can push ρ = 1 a hair above 1).
        let (c, sp) = ctx();
        for (name, b) in variants() {
            for theta in [0.0f32, 45.0, 75.0, 89.0] {
                let t = theta.to_radians();
                let wi = Vec3::new(t.sin(), 0.0, t.cos());
                let mut rng = Sampler::new(13, theta as u64);
                let n = 20_000;
                let (mut sum, mut sum2) = (0.0f64, 0.0f64);
                for _ in 0..n {
                    if let Some(s) = b.sample(&c, &sp, wi, rng.next_1d(), rng.next_2d()) {
                        let w = s.weight.max_element() as f64;
                        sum += w;
                        sum2 += w * w;
                    }
                }
                let mean = sum / n as f64;
                let sigma = ((sum2 / n as f64 - mean * mean).max(0.0) / n as f64).sqrt();
                assert!(
                    mean <= 1.01 + 3.0 * sigma,
                    "{name} θ={theta}: albedo {mean} ± {sigma}"
                );
            }
        }
    }

    /// `visible_integral` of a test integrand for `kind` against the direct double loop over
    /// the quadrature's node pairs, whose normal at each pair is `normal(d, wi, u)` (`None`:
    /// the pair adds nothing): the same bits, for several roughnesses and incidences.
    fn assert_quadrature_is_the_double_loop(
        kind: MicrofacetKind,
        normal: impl Fn(&MicrofacetDistribution, Vec3, Vec2) -> Option<Vec3>,
    ) {
        let q = Quadrature::new(24);
        for alpha in [1e-4f32, 0.05, 0.3, 1.0] {
            let d = MicrofacetDistribution::new(kind, alpha, alpha, true);
            for mu in [1e-6f32, 0.01, 0.3, 0.7, 1.0] {
                let wi = Vec3::new((1.0 - mu * mu).sqrt(), 0.0, mu);
                let g = |m: Vec3| (3.0 * m.x + 5.0 * m.y + m.z) as f64 + (m.z as f64).powi(3);
                let mut direct = 0.0;
                for &(x, wx) in &q.nodes {
                    for &(y, wy) in &q.nodes {
                        let u = Vec2::new((0.5 * x + 0.5) as f32, (0.5 * y + 0.5) as f32);
                        if let Some(m) = normal(&d, wi, u) {
                            direct += 0.25 * wx * wy * g(m);
                        }
                    }
                }
                let fast = visible_integral(&d, wi, &q, g);
                assert_ne!(direct, 0.0, "{kind:?} α={alpha} μ={mu}");
                assert_eq!(
                    fast.to_bits(),
                    direct.to_bits(),
                    "{kind:?} α={alpha} μ={mu}: {fast} vs {direct}"
                );
            }
        }
    }

    /// The Beckmann quadrature, which inverts each slope once per node, sums the very
    /// normals of `MicrofacetDistribution::sample` at every node pair.
    #[test]
    fn beckmann_quadrature_uses_the_sampled_normals() {
        assert_quadrature_is_the_double_loop(MicrofacetKind::Beckmann, |d, wi, u| {
            Some(d.sample(wi, u).0)
        });
    }

    /// The GGX quadrature, which maps each node onto the disk once for all table rows, sums
    /// `table_normal` at every node pair (its finite normals).
    #[test]
    fn ggx_quadrature_maps_each_node_as_table_normal() {
        assert_quadrature_is_the_double_loop(MicrofacetKind::Ggx, |d, wi, u| {
            Some(table_normal(d, wi, u)).filter(|m| m.is_finite())
        });
    }

    #[test]
    fn chi2_sampling_matches_pdf() {
        // Pearson χ² of 100k samples in 24×24 (cos θ, φ) bins against the pdf integrated over
        // each bin (8×8 midpoint rule). Family significance 0.01, Bonferroni over the cases.
        let (c, sp) = ctx();
        let cases = [
            ("beckmann", 0.2f32, true, 0.0f32),
            ("beckmann", 0.5, true, 60.0),
            ("ggx", 0.3, true, 30.0),
            ("ggx", 0.3, false, 70.0),
            ("beckmann", 0.3, false, 45.0),
        ];
        let alpha_each = 0.01 / cases.len() as f64;
        let (nz, nphi, sub) = (24usize, 24usize, 8usize);
        for (dist, alpha, vis, theta) in cases {
            let b = build(vec![
                ("distribution", Value::Str(dist.into())),
                ("alpha", Value::Float(alpha as f64)),
                ("sample_visible", Value::Bool(vis)),
                ("diffuse_reflectance", Value::Float(0.3)),
            ]);
            let t = theta.to_radians();
            let wi = Vec3::new(t.sin(), 0.0, t.cos());
            let n = 100_000usize;
            let mut obs = vec![0.0f64; nz * nphi];
            let mut rng = Sampler::new(21, theta as u64);
            let mut got = 0usize;
            for _ in 0..n {
                if let Some(s) = b.sample(&c, &sp, wi, rng.next_1d(), rng.next_2d()) {
                    let iz = ((s.wo.z * nz as f32) as usize).min(nz - 1);
                    let phi = s.wo.y.atan2(s.wo.x).rem_euclid(std::f32::consts::TAU);
                    let ip = ((phi / std::f32::consts::TAU * nphi as f32) as usize).min(nphi - 1);
                    obs[iz * nphi + ip] += 1.0;
                    got += 1;
                }
            }
            let mut exp = vec![0.0f64; nz * nphi];
            let (dz, dphi) = (1.0 / nz as f64, std::f64::consts::TAU / nphi as f64);
            for iz in 0..nz {
                for ip in 0..nphi {
                    let mut s = 0.0;
                    for a in 0..sub {
                        for bb in 0..sub {
                            let z = (iz as f64 + (a as f64 + 0.5) / sub as f64) * dz;
                            let phi = (ip as f64 + (bb as f64 + 0.5) / sub as f64) * dphi;
                            let r = (1.0 - z * z).max(0.0).sqrt();
                            let wo =
                                Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32);
                            s += b.pdf(&c, &sp, wi, wo) as f64;
                        }
                    }
                    exp[iz * nphi + ip] = s / (sub * sub) as f64 * dz * dphi * n as f64;
                }
            }
            let total: f64 = exp.iter().sum();
            // Samples lost below the horizon are the pdf's missing mass.
            assert!(
                (total - got as f64).abs() < 5.0 * (n as f64).sqrt() + 0.01 * n as f64,
                "{dist} α={alpha}: expected {total}, got {got}"
            );
            let (stat, dof) = chi2(&obs, &exp);
            let p = chi2_sf(stat, dof);
            eprintln!("{dist} α={alpha} vis={vis} θ={theta}: χ²={stat:.1} dof={dof} p={p:.3}");
            assert!(
                p > alpha_each,
                "{dist} α={alpha} vis={vis} θ={theta}: χ²={stat:.1} dof={dof} p={p:.2e}"
            );
        }
    }
}
