//! `thindielectric`: a thin dielectric sheet such as a window pane or a soap film, with both
//! faces parallel and infinitely close (Mitsuba 3's `thindielectric`).
//!
//! | parameter                | type              | default | meaning                                 |
//! |--------------------------|-------------------|---------|-----------------------------------------|
//! | `int_ior`                | float or string   | `bk7`   | index of refraction of the sheet, or a name from [`crate::ior`] |
//! | `ext_ior`                | float or string   | `air`   | index of refraction around it           |
//! | `specular_reflectance`   | rgb/float/texture | 1       | scales the reflected light              |
//! | `specular_transmittance` | rgb/float/texture | 1       | scales the transmitted light            |
//!
//! Light entering the sheet leaves it parallel to where it came from, so transmission goes
//! straight through (no bending, no η² scaling). All the internal bounces are summed: with the
//! single-interface Fresnel reflectance R and T = 1 − R, the sheet reflects
//! R' = R + T²R + T²R³ + … = R + T²R/(1 − R²) = 2R/(1 + R) and transmits 1 − R'
//! (pbrt-v4 §9.5.1; Mitsuba 3's `thindielectric`). Both sides behave the same.
//!
//! ```xml
//! <bsdf type="thindielectric"/>
//! ```

use crate::dielectric::{read_eta, read_scale};
use crate::fresnel::fresnel_dielectric;
use glam::{Vec2, Vec3};
use luz_core::Rgb;
use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, BsdfSample, ShadingPoint, frame};
use luz_core::props::{Props, Result};
use luz_core::texture::RgbParam;
use std::sync::Arc;

pub struct ThinDielectric {
    /// η = int_ior / ext_ior.
    pub eta: f32,
    pub reflectance: RgbParam,
    pub transmittance: RgbParam,
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Bsdf>> {
    let eta = read_eta(props)?;
    let reflectance = read_scale(props, "specular_reflectance")?;
    let transmittance = read_scale(props, "specular_transmittance")?;
    Ok(Arc::new(ThinDielectric {
        eta,
        reflectance: reflectance.into(),
        transmittance: transmittance.into(),
    }))
}

impl ThinDielectric {
    /// Total reflectance of the sheet at |cos θi| = `cos_i`.
    pub fn reflectance_at(&self, cos_i: f32) -> f32 {
        let r = fresnel_dielectric(cos_i.abs(), self.eta).0;
        // R + T²R/(1 − R²) with T = 1 − R simplifies to 2R/(1 + R), which stays exact at R = 1.
        (2.0 * r / (1.0 + r)).clamp(0.0, 1.0)
    }
}

impl Bsdf for ThinDielectric {
    fn flags(&self) -> BsdfFlags {
        BsdfFlags::DELTA_REFLECTION | BsdfFlags::DELTA_TRANSMISSION | BsdfFlags::TWO_SIDED
    }

    fn eval(&self, _: &BsdfContext, _: &ShadingPoint, _: Vec3, _: Vec3) -> Rgb {
        Rgb::ZERO
    }

    fn pdf(&self, _: &BsdfContext, _: &ShadingPoint, _: Vec3, _: Vec3) -> f32 {
        0.0
    }

    fn sample(
        &self,
        _: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        u1: f32,
        _u2: Vec2,
    ) -> Option<BsdfSample> {
        if !(wi.z != 0.0) {
            return None;
        }
        let r = self.reflectance_at(wi.z);
        if u1 < r {
            Some(BsdfSample {
                wo: frame::reflect(wi),
                weight: self.reflectance.eval(sp.uv),
                pdf: r,
                eta: 1.0,
                lobe: BsdfFlags::DELTA_REFLECTION,
            })
        } else {
            Some(BsdfSample {
                wo: -wi,
                weight: self.transmittance.eval(sp.uv),
                pdf: 1.0 - r,
                eta: 1.0,
                lobe: BsdfFlags::DELTA_TRANSMISSION,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sheet(eta: f32) -> ThinDielectric {
        ThinDielectric {
            eta,
            reflectance: RgbParam::constant(Rgb::ONE),
            transmittance: RgbParam::constant(Rgb::ONE),
        }
    }

    #[test]
    fn sheet_sums_the_internal_bounces() {
        let s = sheet(1.5);
        for k in 0..=90 {
            let c = (k as f32).to_radians().cos().max(1e-7);
            let r = fresnel_dielectric(c, 1.5).0 as f64;
            let t = 1.0 - r;
            // Sum the series R + T²R + T²R³ + … term by term.
            let (mut sum, mut term) = (r, t * t * r);
            for _ in 0..10_000 {
                sum += term;
                term *= r * r;
                if term < 1e-12 {
                    break;
                }
            }
            let got = s.reflectance_at(c) as f64;
            assert!((got - sum).abs() < 1e-5, "θ={k}°: {got} vs {sum}");
            assert!(s.reflectance_at(-c) as f64 == got, "both sides alike");
        }
        // Normal incidence: R = 0.04, R' = 0.08/1.04.
        assert!((s.reflectance_at(1.0) - 0.08 / 1.04).abs() < 1e-6);
    }

    #[test]
    fn transmission_goes_straight_through_with_the_right_probability() {
        let s = sheet(1.5);
        let ctx = BsdfContext::default();
        let sp = ShadingPoint::default();
        let wi = Vec3::new(0.6, 0.0, 0.8);
        let r = s.reflectance_at(0.8);
        let n = 100_000;
        let mut reflected = 0;
        for i in 0..n {
            let u1 = (i as f32 + 0.5) / n as f32;
            let b = s.sample(&ctx, &sp, wi, u1, Vec2::ZERO).unwrap();
            assert_eq!(b.eta, 1.0);
            assert_eq!(b.weight, Rgb::ONE);
            if b.lobe == BsdfFlags::DELTA_REFLECTION {
                reflected += 1;
                assert_eq!(b.wo, frame::reflect(wi));
                assert_eq!(b.pdf, r);
            } else {
                assert_eq!(b.wo, -wi);
                assert_eq!(b.pdf, 1.0 - r);
            }
        }
        assert!((reflected as f32 / n as f32 - r).abs() < 2e-5);
        // From below the same.
        let b = s.sample(&ctx, &sp, -wi, 0.999, Vec2::ZERO).unwrap();
        assert_eq!(b.wo, wi);
        // Grazing: everything reflects, nothing is NaN.
        let g = Vec3::new(1.0, 0.0, 1e-7).normalize();
        let b = s.sample(&ctx, &sp, g, 0.5, Vec2::ZERO).unwrap();
        assert!(b.weight.is_finite() && b.pdf.is_finite() && b.pdf > 0.0);
        assert!(s.sample(&ctx, &sp, Vec3::X, 0.5, Vec2::ZERO).is_none());
    }
}
