//! Fresnel equations, shared by every model with an interface (pbrt-v4 §9.5; Mitsuba 3
//! `fresnel.h`). Angles are measured from the normal on the incident side.

use luz_core::Rgb;
use wide::f64x4;

/// Unpolarized Fresnel reflectance of a dielectric interface and the refracted cosine.
///
/// `cos_i` is the cosine of the incident direction with the normal (negative: the direction is
/// inside, below the surface); `eta` = η_inside / η_outside. Returns (F, cos_t, η_it, η_ti) as
/// Mitsuba 3's `fresnel()`: cos_t has the opposite sign of cos_i (0 under total internal
/// reflection, where F = 1), η_it is the relative index along the transmitted direction
/// (η_t/η_i) and η_ti its inverse. Exact for all angles, including η = 1 (F = 0) and grazing
/// incidence (F → 1).
#[inline]
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> (f32, f32, f32, f32) {
    let outside = cos_i >= 0.0;
    let (eta_it, eta_ti) = if outside {
        (eta, 1.0 / eta)
    } else {
        (1.0 / eta, eta)
    };
    if eta == 1.0 {
        return (0.0, -cos_i, 1.0, 1.0);
    }
    // Snell: sin²θt = η_ti² (1 − cos²θi).
    let ci = cos_i.abs().min(1.0);
    let sin2_t = eta_ti * eta_ti * (1.0 - ci * ci);
    if sin2_t >= 1.0 {
        return (1.0, 0.0, eta_it, eta_ti);
    }
    let ct = (1.0 - sin2_t).max(0.0).sqrt();
    // Amplitude coefficients for s and p polarization (pbrt-v4 eq. 9.4–9.5).
    let r_s = (ci - eta_it * ct) / (ci + eta_it * ct);
    let r_p = (eta_it * ci - ct) / (eta_it * ci + ct);
    let f = 0.5 * (r_s * r_s + r_p * r_p);
    (
        f.clamp(0.0, 1.0),
        if outside { -ct } else { ct },
        eta_it,
        eta_ti,
    )
}

/// Fresnel reflectance of a conductor with complex index η + ik (relative to the outside), per
/// channel, for an incident cosine in [0, 1] (exact form; pbrt-v4 §9.5.3, Mitsuba 3's
/// `fresnel_conductor`).
pub fn fresnel_conductor(cos_i: f32, eta: Rgb, k: Rgb) -> Rgb {
    ConductorIndex::new(eta, k).fresnel(cos_i)
}

/// A conductor's complex index η + ik with the per-channel terms of [`fresnel_conductor`] that
/// do not depend on the angle (η², k², 4η²k²) computed once, the three channels side by side in
/// f64x4 lanes (the fourth a dummy): the same IEEE operations in the same order as one channel
/// at a time, so the same bits, in a fraction of the instructions.
#[derive(Clone, Copy, Debug)]
pub struct ConductorIndex {
    e2: f64x4,
    k2: f64x4,
    four_e2k2: f64x4,
}

impl ConductorIndex {
    pub fn new(eta: Rgb, k: Rgb) -> Self {
        let eta = f64x4::from_array([eta.x as f64, eta.y as f64, eta.z as f64, 1.0]);
        let k = f64x4::from_array([k.x as f64, k.y as f64, k.z as f64, 0.0]);
        let (e2, k2) = (eta * eta, k * k);
        ConductorIndex {
            e2,
            k2,
            four_e2k2: f64x4::splat(4.0) * e2 * k2,
        }
    }

    /// [`fresnel_conductor`] of this index.
    #[inline]
    pub fn fresnel(&self, cos_i: f32) -> Rgb {
        let r = self.reflectance_x4(cos_i.clamp(0.0, 1.0) as f64);
        // Per lane `if r.is_finite() { r.clamp(0.0, 1.0) } else { 1.0 }`, by selects in the
        // four lanes: below 0 gives +0, above 1 gives 1, anything else (−0 included) itself,
        // exactly as `f64::clamp`.
        let (zero, one) = (f64x4::ZERO, f64x4::ONE);
        let clamped = r.simd_lt(zero).select(zero, r.simd_gt(one).select(one, r));
        let r = r.is_finite().select(clamped, one).to_array();
        Rgb::new(r[0] as f32, r[1] as f32, r[2] as f32)
    }

    /// The unclamped reflectance of each lane at the incident cosine `c`.
    #[inline]
    fn reflectance_x4(&self, c: f64) -> f64x4 {
        // Computed in f64: the intermediate terms cancel badly for large k at grazing angles.
        let c2 = c * c;
        let s2 = 1.0 - c2;
        let t0 = self.e2 - self.k2 - f64x4::splat(s2);
        let a2b2 = (t0 * t0 + self.four_e2k2).sqrt();
        let a = (f64x4::splat(0.5) * (a2b2 + t0)).max(f64x4::ZERO).sqrt();
        let t1 = a2b2 + f64x4::splat(c2);
        let t2 = f64x4::splat(2.0 * c) * a;
        let rs = (t1 - t2) / (t1 + t2);
        let t3 = f64x4::splat(c2) * a2b2 + f64x4::splat(s2 * s2);
        let t4 = t2 * f64x4::splat(s2);
        let rp = rs * (t3 - t4) / (t3 + t4);
        f64x4::splat(0.5) * (rs + rp)
    }
}

/// Refracts `wi` (local frame, pointing away from the surface) given the transmitted cosine and
/// η_ti from [`fresnel_dielectric`]: wt = −η_ti·wi + (η_ti cos_i + cos_t) n.
pub fn refract(wi: glam::Vec3, cos_t: f32, eta_ti: f32) -> glam::Vec3 {
    glam::Vec3::new(-eta_ti * wi.x, -eta_ti * wi.y, cos_t)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Closed forms of the Fresnel reflectance, written independently of the code above
    /// (Hecht, Optics §4.6): with θt from Snell's law,
    /// Rs = sin²(θi−θt)/sin²(θi+θt), Rp = tan²(θi−θt)/tan²(θi+θt).
    fn closed_form(theta_i: f64, n1: f64, n2: f64) -> f64 {
        let s = n1 / n2 * theta_i.sin();
        if s >= 1.0 {
            return 1.0;
        }
        let theta_t = s.asin();
        if theta_i == 0.0 {
            let r = (n1 - n2) / (n1 + n2);
            return r * r;
        }
        let rs = ((theta_i - theta_t).sin() / (theta_i + theta_t).sin()).powi(2);
        let rp = ((theta_i - theta_t).tan() / (theta_i + theta_t).tan()).powi(2);
        0.5 * (rs + rp)
    }

    #[test]
    fn dielectric_matches_the_closed_form_both_ways_across_all_angles() {
        for &eta in &[1.0 + 1e-6, 1.33, 1.5, 2.42, 4.0] {
            for inside in [false, true] {
                let (n1, n2) = if inside {
                    (eta as f64, 1.0)
                } else {
                    (1.0, eta as f64)
                };
                for k in 0..=90 {
                    let theta = (k as f64)
                        .to_radians()
                        .min(std::f64::consts::FRAC_PI_2 - 1e-7);
                    let cos_i = theta.cos() as f32 * if inside { -1.0 } else { 1.0 };
                    let (f, cos_t, ..) = fresnel_dielectric(cos_i, eta);
                    let expected = closed_form(theta, n1, n2);
                    assert!(
                        (f as f64 - expected).abs() < 2e-5,
                        "η={eta} inside={inside} θ={k}°: {f} vs {expected}"
                    );
                    assert!(
                        f == 1.0 || cos_t * cos_i < 0.0 || cos_i == 0.0,
                        "cos_t must cross the surface"
                    );
                }
            }
        }
    }

    #[test]
    fn total_internal_reflection_starts_at_the_critical_angle() {
        for &(eta, crit_deg) in &[(1.33f32, 48.753f64), (2.42, 24.41)] {
            let crit = (1.0 / eta as f64).asin();
            assert!((crit.to_degrees() - crit_deg).abs() < 0.01);
            let below = fresnel_dielectric(-((crit - 1e-4).cos() as f32), eta).0;
            let above = fresnel_dielectric(-((crit + 1e-4).cos() as f32), eta).0;
            assert!(below < 1.0 && above == 1.0, "η={eta}: {below} {above}");
        }
    }

    #[test]
    fn index_matched_interfaces_pass_everything_straight_through() {
        let (f, cos_t, eta_it, _) = fresnel_dielectric(0.3, 1.0);
        assert_eq!((f, cos_t, eta_it), (0.0, -0.3, 1.0));
        let wi = glam::Vec3::new(0.4, 0.1, 0.3f32.mul_add(1.0, 0.0)).normalize();
        let (_, ct, _, eti) = fresnel_dielectric(wi.z, 1.0);
        let wt = refract(wi, ct, eti);
        assert!((wt + wi).length() < 1e-6, "η = 1 must not bend the ray");
    }

    #[test]
    fn conductor_limits() {
        // k = 0 reduces to the dielectric; normal incidence gives ((η−1)² + k²)/((η+1)² + k²).
        let f = fresnel_conductor(0.6, Rgb::splat(1.5), Rgb::ZERO).x;
        assert!((f - fresnel_dielectric(0.6, 1.5).0).abs() < 1e-5);
        let (eta, k) = (0.2f32, 3.9f32);
        let f0 = ((eta - 1.0).powi(2) + k * k) / ((eta + 1.0).powi(2) + k * k);
        assert!((fresnel_conductor(1.0, Rgb::splat(eta), Rgb::splat(k)).x - f0).abs() < 1e-5);
        assert!((fresnel_conductor(0.0, Rgb::splat(eta), Rgb::splat(k)).x - 1.0).abs() < 1e-5);
        assert!(fresnel_conductor(1e-7, Rgb::splat(eta), Rgb::splat(100.0)).is_finite());
    }
    /// The one-channel f64 form the three-lane code computes, operation for operation.
    fn conductor_scalar(c: f32, eta: f32, k: f32) -> f32 {
        let (c, eta, k) = (c.clamp(0.0, 1.0) as f64, eta as f64, k as f64);
        let c2 = c * c;
        let s2 = 1.0 - c2;
        let (e2, k2) = (eta * eta, k * k);
        let t0 = e2 - k2 - s2;
        let a2b2 = (t0 * t0 + 4.0 * e2 * k2).sqrt();
        let a = (0.5 * (a2b2 + t0)).max(0.0).sqrt();
        let t1 = a2b2 + c2;
        let t2 = 2.0 * c * a;
        let rs = (t1 - t2) / (t1 + t2);
        let t3 = c2 * a2b2 + s2 * s2;
        let t4 = t2 * s2;
        let rp = rs * (t3 - t4) / (t3 + t4);
        let r = 0.5 * (rs + rp);
        if r.is_finite() {
            r.clamp(0.0, 1.0) as f32
        } else {
            1.0
        }
    }

    /// Each lane of the vector code has the bits of the scalar form, over the measured metals
    /// and extreme indices, at every angle including the horizon and normal incidence.
    #[test]
    fn conductor_lanes_have_the_scalar_bits() {
        let mut iors: Vec<(Rgb, Rgb)> = ["Au", "Cu", "Al", "Ag", "Cr", "W", "none"]
            .iter()
            .filter_map(|m| crate::conductor::preset(m))
            .collect();
        iors.push((Rgb::new(0.0, 1e-3, 40.0), Rgb::new(1.0, 0.0, 1e3)));
        iors.push((Rgb::new(1.5, 1.0, 0.2), Rgb::new(1e-6, 5.0, 0.0)));
        assert!(iors.len() >= 5, "{}", iors.len());
        for (eta, k) in iors {
            for i in 0..=2000 {
                let c = if i == 2000 { 1e-7 } else { i as f32 / 1999.0 };
                let f = fresnel_conductor(c, eta, k);
                assert_eq!(f, ConductorIndex::new(eta, k).fresnel(c));
                for (ch, v) in f.to_array().into_iter().enumerate() {
                    let want = conductor_scalar(c, eta[ch], k[ch]);
                    assert_eq!(v.to_bits(), want.to_bits(), "cos {c} η {eta} k {k} ch {ch}");
                }
            }
        }
    }
}
