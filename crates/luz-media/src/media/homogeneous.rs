//! `homogeneous`: a medium with the same extinction and albedo everywhere (Mitsuba 3's
//! `homogeneous`).
//!
//! | parameter | type      | default   | meaning                                               |
//! |-----------|-----------|-----------|-------------------------------------------------------|
//! | `sigma_t` | rgb/float | 1         | extinction coefficient σt (1/length), before `scale`  |
//! | `albedo`  | rgb/float | 0.75      | single-scattering albedo σs/σt, in [0, 1]             |
//! | `scale`   | float     | 1         | multiplies `sigma_t`                                  |
//! | `<phase>` | phase     | isotropic | nested phase function                                 |
//!
//! Transmittance is exp(−σt·d) (Beer–Lambert; the GL_EXP fog factor). Free-flight distances are
//! sampled per channel and weighted by the channel-averaged density (see `luz_core::medium`).
//!
//! ```xml
//! <medium type="homogeneous" id="fog">
//!     <rgb name="sigma_t" value="0.5, 0.4, 0.3"/>
//!     <float name="albedo" value="0.9"/>
//!     <phase type="hg"><float name="g" value="0.6"/></phase>
//! </medium>
//! ```

use glam::Vec3;
use luz_core::Rgb;
use luz_core::geometry::Ray;
use luz_core::medium::{Medium, MediumSample, PhaseFunction};
use luz_core::props::{Props, Result};
use std::sync::Arc;

pub struct Homogeneous {
    pub sigma_t: Rgb,
    pub sigma_s: Rgb,
    pub phase: Arc<dyn PhaseFunction>,
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Medium>> {
    let sigma_t = props.rgb("sigma_t", Vec3::ONE)?;
    let albedo = props.rgb("albedo", Vec3::splat(0.75))?;
    let scale = props.float("scale", 1.0)?;
    if !(sigma_t.min_element() >= 0.0) || !sigma_t.is_finite() {
        return Err(props.error("sigma_t", "must be finite and non-negative"));
    }
    if !(albedo.min_element() >= 0.0 && albedo.max_element() <= 1.0) {
        return Err(props.error("albedo", "must lie in [0, 1]"));
    }
    if !(scale >= 0.0) || !scale.is_finite() {
        return Err(props.error("scale", "must be finite and non-negative"));
    }
    let phase = match props.take_other::<Arc<dyn PhaseFunction>>("phase")? {
        Some((p, _)) => p,
        None => Arc::new(crate::phases::isotropic::Isotropic),
    };
    Ok(Arc::new(Homogeneous::new(sigma_t * scale, albedo, phase)))
}

impl Homogeneous {
    pub fn new(sigma_t: Rgb, albedo: Rgb, phase: Arc<dyn PhaseFunction>) -> Self {
        Homogeneous {
            sigma_t,
            sigma_s: sigma_t * albedo,
            phase,
        }
    }
}

/// exp(−σ·t) per channel, 1 where σ = 0 (also for t = ∞); the three in one vector exp.
fn tr(sigma: Rgb, t: f32) -> Rgb {
    Rgb::from_array(luz_core::simd_math::exp_neg_product(sigma.to_array(), t))
}

impl Medium for Homogeneous {
    fn phase(&self) -> &dyn PhaseFunction {
        &*self.phase
    }

    fn is_homogeneous(&self) -> bool {
        true
    }

    fn sigma_t(&self, _p: Vec3) -> Rgb {
        self.sigma_t
    }

    fn sigma_s(&self, _p: Vec3) -> Rgb {
        self.sigma_s
    }

    fn transmittance(&self, _ray: &Ray, t: f32) -> Rgb {
        tr(self.sigma_t, t)
    }

    fn sample_distance(&self, ray: &Ray, tmax: f32, channel: usize, u: f32) -> MediumSample {
        let s = self.sigma_t[channel.min(2)];
        // t = −ln(1 − u)/σ: 1 − u is exact for the samplers' u (see `simd_math::ln`), and
        // u < 1 keeps t finite.
        let t = if s > 0.0 {
            -luz_core::simd_math::ln(1.0 - u) / s
        } else {
            f32::INFINITY
        };
        if t < tmax {
            self.eval_distance(ray, t)
        } else {
            let trt = tr(self.sigma_t, tmax);
            MediumSample {
                t: None,
                value: trt,
                pdf: trt,
            }
        }
    }

    fn eval_distance(&self, _ray: &Ray, t: f32) -> MediumSample {
        let trt = tr(self.sigma_t, t);
        MediumSample {
            t: Some(t),
            value: self.sigma_s * trt,
            pdf: self.sigma_t * trt,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::phases::isotropic::Isotropic;

    fn medium(sigma_t: Rgb, albedo: Rgb) -> Homogeneous {
        Homogeneous::new(sigma_t, albedo, Arc::new(Isotropic))
    }

    /// The transmittance function is Beer–Lambert to f32 precision over σt in [1e-6, 1e4].
    #[test]
    fn transmittance_is_beer_lambert() {
        let ray = Ray::new(Vec3::ZERO, Vec3::Z);
        for k in -6..=4 {
            let sigma = 10f64.powi(k);
            let m = medium(Rgb::splat(sigma as f32), Rgb::splat(0.5));
            for d in [1e-4f64, 0.01, 0.5, 1.0, 3.0] {
                let want = (-sigma * d).exp();
                let got = m.transmittance(&ray, d as f32).x as f64;
                assert!(
                    (got - want).abs() <= 1e-5 * want + 1e-30,
                    "σt = {sigma}, d = {d}: {got} vs {want}"
                );
            }
        }
    }

    /// E[weight] over the free-flight sampler: pass weight averages to Tr(tmax) and scatter
    /// weight to ∫σs·Tr = albedo·(1 − Tr(tmax)), per channel, for a chromatic medium (stratified
    /// u, so the check is deterministic; tolerance 1e-3 relative).
    #[test]
    fn distance_sampling_is_unbiased_per_channel() {
        let ray = Ray::new(Vec3::ZERO, Vec3::Z);
        let m = medium(Rgb::new(0.2, 2.0, 20.0), Rgb::new(0.9, 0.5, 0.99));
        let tmax = 0.7;
        let n = 300_000;
        let (mut pass, mut scat) = (Rgb::ZERO.as_dvec3(), Rgb::ZERO.as_dvec3());
        for i in 0..n {
            for c in 0..3 {
                let u = (i as f32 + 0.5) / n as f32;
                let s = m.sample_distance(&ray, tmax, c, u);
                let p = s.pdf.element_sum() / 3.0;
                assert!(p > 0.0);
                let w = s.value / p;
                assert!(w.is_finite() && w.min_element() >= 0.0);
                match s.t {
                    Some(t) => {
                        assert!(t > 0.0 && t < tmax);
                        scat += w.as_dvec3() / (3 * n) as f64;
                    }
                    None => pass += w.as_dvec3() / (3 * n) as f64,
                }
            }
        }
        let trm = m.transmittance(&ray, tmax).as_dvec3();
        let albedo = glam::DVec3::new(0.9, 0.5, 0.99);
        for c in 0..3 {
            assert!(
                (pass[c] - trm[c]).abs() < 1e-3 * trm[c].max(1e-3),
                "pass {c}: {pass} vs {trm}"
            );
            let want = albedo[c] * (1.0 - trm[c]);
            assert!(
                (scat[c] - want).abs() < 1e-3 * want,
                "scatter {c}: {scat} vs {want}"
            );
        }
    }

    #[test]
    fn extreme_coefficients_stay_finite() {
        let ray = Ray::new(Vec3::ZERO, Vec3::Z);
        for s in [0.0, 1e-6, 1e4, 1e6] {
            let m = medium(Rgb::new(s, 1.0, 0.0), Rgb::splat(0.999));
            for tmax in [1e-7, 1.0, f32::INFINITY] {
                for k in 0..=100 {
                    let u = (k as f32 / 100.0).min(1.0 - f32::EPSILON);
                    for c in 0..3 {
                        let r = m.sample_distance(&ray, tmax, c, u);
                        let ok = |v: Rgb| v.is_finite() && v.min_element() >= 0.0;
                        assert!(ok(r.value) && ok(r.pdf), "{s} {tmax} {u}: {r:?}");
                        // The chosen channel's own density is positive whenever it sampled.
                        if r.t.is_some() {
                            assert!(r.pdf[c] > 0.0, "{s} {tmax} {u}: {r:?}");
                        }
                    }
                }
            }
        }
    }
}
