//! `isotropic`: the isotropic phase function, p = 1/(4π) (Mitsuba 3's `isotropic`). No
//! parameters. Sampled exactly (uniform sphere), so the sample weight is 1.

use glam::{Vec2, Vec3};
use luz_core::INV_FOUR_PI;
use luz_core::medium::{PhaseFunction, PhaseSample};
use luz_core::props::{Props, Result};
use luz_core::sampling::square_to_uniform_sphere;
use std::sync::Arc;

pub struct Isotropic;

pub fn create(_props: &mut Props) -> Result<Arc<dyn PhaseFunction>> {
    Ok(Arc::new(Isotropic))
}

impl PhaseFunction for Isotropic {
    fn eval(&self, _wi: Vec3, _wo: Vec3) -> f32 {
        INV_FOUR_PI
    }

    fn eval_pdf(&self, _wi: Vec3, _wo: Vec3) -> (f32, f32) {
        (INV_FOUR_PI, INV_FOUR_PI)
    }

    fn sample(&self, _wi: Vec3, u: Vec2) -> Option<PhaseSample> {
        Some(PhaseSample {
            wo: square_to_uniform_sphere(u),
            weight: 1.0,
            pdf: INV_FOUR_PI,
            value: INV_FOUR_PI,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sample reports the value and density `eval` and `pdf` give, and `eval_pdf` is the pair.
    #[test]
    fn sample_value_and_eval_pdf_are_the_calls() {
        let (wi, u) = (Vec3::Z, Vec2::new(0.3, 0.8));
        let s = Isotropic.sample(wi, u).expect("sample");
        assert_eq!((s.value, s.pdf), (Isotropic.eval(wi, s.wo), Isotropic.pdf(wi, s.wo)));
        assert_eq!(Isotropic.eval_pdf(wi, s.wo), (s.value, s.pdf));
    }
}
