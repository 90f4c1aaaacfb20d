//! `hg`: the Henyey–Greenstein phase function (Henyey & Greenstein 1941; Mitsuba 3's `hg`).
//!
//! | parameter | type  | default | meaning                                                     |
//! |-----------|-------|---------|-------------------------------------------------------------|
//! | `g`       | float | 0.8     | mean cosine, in (−1, 1): > 0 forward, < 0 backward scattering |
//!
//! p(θ) = (1 − g²) / (4π (1 + g² − 2g cos θ)^{3/2}) with θ the angle between the incoming
//! propagation direction (−wi) and wo. Sampled exactly by inverting its CDF (pbrt-v4 §11.3.1),
//! so the sample weight is 1.

use glam::{Vec2, Vec3};
use luz_core::INV_FOUR_PI;
use luz_core::geometry::Frame;
use luz_core::medium::{PhaseFunction, PhaseSample};
use luz_core::props::{Props, Result};
use std::sync::Arc;

pub struct HenyeyGreenstein {
    pub g: f32,
}

pub fn create(props: &mut Props) -> Result<Arc<dyn PhaseFunction>> {
    let g = props.float("g", 0.8)?;
    if !(g > -1.0 && g < 1.0) {
        return Err(props.error("g", format!("must lie in (-1, 1), got {g}")));
    }
    Ok(Arc::new(HenyeyGreenstein { g }))
}

impl HenyeyGreenstein {
    /// p as a function of cos θ (θ measured from the propagation direction).
    pub fn p(&self, cos_theta: f32) -> f32 {
        let g = self.g;
        let c = cos_theta.clamp(-1.0, 1.0);
        // 1 + g² − 2g·c without cancellation near c = ±1 for |g| → 1.
        let denom = if g >= 0.0 {
            (1.0 - g) * (1.0 - g) + 2.0 * g * (1.0 - c)
        } else {
            (1.0 + g) * (1.0 + g) - 2.0 * g * (1.0 + c)
        };
        INV_FOUR_PI * (1.0 - g * g) / (denom * denom.sqrt())
    }

    /// cos θ for a uniform `u`, inverting the CDF.
    pub fn sample_cos(&self, u: f32) -> f32 {
        let g = self.g;
        if g.abs() < 1e-3 {
            return (1.0 - 2.0 * u).clamp(-1.0, 1.0);
        }
        let s = (1.0 - g * g) / (1.0 + g - 2.0 * g * u);
        ((1.0 + g * g - s * s) / (2.0 * g)).clamp(-1.0, 1.0)
    }
}

impl PhaseFunction for HenyeyGreenstein {
    fn eval(&self, wi: Vec3, wo: Vec3) -> f32 {
        self.p(-wi.dot(wo))
    }

    fn eval_pdf(&self, wi: Vec3, wo: Vec3) -> (f32, f32) {
        let p = self.eval(wi, wo);
        (p, p)
    }

    fn sample(&self, wi: Vec3, u: Vec2) -> Option<PhaseSample> {
        let c = self.sample_cos(u.x);
        let s = (1.0 - c * c).max(0.0).sqrt();
        let phi = 2.0 * std::f32::consts::PI * u.y;
        let local = Vec3::new(s * phi.cos(), s * phi.sin(), c);
        let wo = Frame::from_normal(-wi).to_world(local).normalize();
        let pdf = self.p(-wi.dot(wo));
        (pdf > 0.0 && pdf < f32::INFINITY && wo.is_finite()).then_some(PhaseSample {
            wo,
            weight: 1.0,
            pdf,
            value: pdf,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Integrates p over the sphere with a fine midpoint rule in cos θ.
    fn integral(g: f32) -> f64 {
        let hg = HenyeyGreenstein { g };
        let n = 200_000;
        (0..n)
            .map(|i| {
                let c = -1.0 + (i as f64 + 0.5) * 2.0 / n as f64;
                hg.p(c as f32) as f64 * 2.0 * std::f64::consts::PI * 2.0 / n as f64
            })
            .sum()
    }

    #[test]
    fn normalised_and_finite_for_extreme_g() {
        for g in [-0.99, -0.5, 0.0, 0.3, 0.8, 0.99] {
            let i = integral(g);
            assert!((i - 1.0).abs() < 2e-3, "g = {g}: ∫p = {i}");
            let hg = HenyeyGreenstein { g };
            for k in 0..=1000 {
                let c = -1.0 + 2.0 * k as f32 / 1000.0;
                let p = hg.p(c);
                assert!(p.is_finite() && p > 0.0, "g = {g}, cos = {c}: p = {p}");
            }
        }
    }

    /// A sample reports the value and density `eval` and `pdf` give at its direction, and
    /// `eval_pdf` is the pair, bit for bit (callers use them in place of the calls).
    #[test]
    fn sample_value_and_eval_pdf_are_the_calls_bits() {
        for g in [-0.9, -0.2, 0.0, 0.3, 0.95] {
            let hg = HenyeyGreenstein { g };
            let wi = Vec3::new(0.2, 0.7, -0.4).normalize();
            for i in 0..64 {
                for j in 0..16 {
                    let u = Vec2::new((i as f32 + 0.5) / 64.0, (j as f32 + 0.5) / 16.0);
                    let s = hg.sample(wi, u).expect("sample");
                    assert_eq!(s.value.to_bits(), hg.eval(wi, s.wo).to_bits());
                    assert_eq!(s.pdf.to_bits(), hg.pdf(wi, s.wo).to_bits());
                    let (e, p) = hg.eval_pdf(wi, s.wo);
                    assert_eq!((e.to_bits(), p.to_bits()), (s.value.to_bits(), s.pdf.to_bits()));
                }
            }
        }
    }

    #[test]
    fn forward_scattering_for_positive_g() {
        // Mitsuba 3 (hg, g = 0.8): wi = +z, wo = −z gives 3.58099 (the forward peak).
        let hg = HenyeyGreenstein { g: 0.8 };
        let p = hg.eval(Vec3::Z, -Vec3::Z);
        assert!((p - 3.58099).abs() < 1e-4, "{p}");
        let p = hg.eval(Vec3::Z, Vec3::Z);
        assert!((p - 0.00491219).abs() < 1e-7, "{p}");
    }

    /// χ² test of the sampled cos θ against the pdf integrated over 40 bins (significance 1e-3
    /// per g; critical value of χ²(39) at 1e-3 is 72.05). Samples from a fixed-seed LCG.
    #[test]
    fn sampling_matches_pdf_chi_square() {
        for g in [-0.99, -0.7, 0.0, 0.5, 0.99] {
            let hg = HenyeyGreenstein { g };
            let bins = 40;
            let n = 200_000;
            let mut counts = vec![0f64; bins];
            let mut state = 0x853c49e6748fea9bu64;
            let wi = Vec3::new(0.3, -0.4, 0.866).normalize();
            for _ in 0..n {
                let mut next = || {
                    state = state
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    ((state >> 40) as f32) / (1u64 << 24) as f32
                };
                let u = Vec2::new(next(), next());
                let s = hg.sample(wi, u).expect("sample");
                assert!(s.wo.is_finite() && s.pdf.is_finite() && s.pdf > 0.0);
                assert!((s.wo.length() - 1.0).abs() < 1e-4);
                assert!((s.pdf - hg.eval(wi, s.wo)).abs() <= 1e-3 * s.pdf);
                let c = (-wi.dot(s.wo)).clamp(-1.0, 1.0) as f64;
                let b = (((c + 1.0) * 0.5 * bins as f64) as usize).min(bins - 1);
                counts[b] += 1.0;
            }
            let mut chi2 = 0.0;
            for b in 0..bins {
                // Expected count: n ∫ 2π p(c) dc over the bin (fine midpoint rule, f64).
                let (lo, hi) = (
                    -1.0 + 2.0 * b as f64 / bins as f64,
                    -1.0 + 2.0 * (b + 1) as f64 / bins as f64,
                );
                let m = 2000;
                let mut e = 0.0;
                for k in 0..m {
                    let c = lo + (k as f64 + 0.5) * (hi - lo) / m as f64;
                    e += hg.p(c as f32) as f64 * 2.0 * std::f64::consts::PI * (hi - lo) / m as f64;
                }
                let e = e * n as f64;
                chi2 += (counts[b] - e).powi(2) / e.max(1e-9);
            }
            assert!(chi2 < 72.05, "g = {g}: χ² = {chi2}");
        }
    }
}
