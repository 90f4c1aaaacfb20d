//! `null`: an index-matched boundary that does not interact with light (Mitsuba 3's `null`).
//! No parameters. Rays pass straight through; it exists to delimit participating media
//! (a shape's `interior`/`exterior`). Its only lobe is `NULL`: `eval` and `pdf` are zero, and
//! sampling continues the ray (wo = −wi) with weight 1. `volpath` lets shadow rays through it.

use glam::{Vec2, Vec3};
use luz_core::Rgb;
use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, BsdfSample, ShadingPoint};
use luz_core::props::{Props, Result};
use std::sync::Arc;

pub struct Null;

pub fn create(_props: &mut Props) -> Result<Arc<dyn Bsdf>> {
    Ok(Arc::new(Null))
}

impl Bsdf for Null {
    fn flags(&self) -> BsdfFlags {
        BsdfFlags::NULL
    }

    fn eval(&self, _: &BsdfContext, _: &ShadingPoint, _wi: Vec3, _wo: Vec3) -> Rgb {
        Rgb::ZERO
    }

    fn pdf(&self, _: &BsdfContext, _: &ShadingPoint, _wi: Vec3, _wo: Vec3) -> f32 {
        0.0
    }

    fn sample(
        &self,
        _: &BsdfContext,
        _: &ShadingPoint,
        wi: Vec3,
        _u1: f32,
        _u2: Vec2,
    ) -> Option<BsdfSample> {
        Some(BsdfSample {
            wo: -wi,
            weight: Rgb::ONE,
            pdf: 1.0,
            eta: 1.0,
            lobe: BsdfFlags::NULL,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passes_rays_unchanged() {
        let wi = Vec3::new(0.3, -0.2, 0.9).normalize();
        let s = Null
            .sample(
                &BsdfContext::default(),
                &ShadingPoint::default(),
                wi,
                0.5,
                Vec2::splat(0.5),
            )
            .expect("sample");
        assert_eq!(s.wo, -wi);
        assert_eq!(s.weight, Rgb::ONE);
        assert!(s.lobe.is_delta());
        assert_eq!(
            Null.eval(&BsdfContext::default(), &ShadingPoint::default(), wi, -wi),
            Rgb::ZERO
        );
    }
}
