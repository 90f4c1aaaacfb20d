//! `constant`: uniform radiance from every direction at infinity (Mitsuba 3's `constant`).
//!
//! | parameter  | type      | default | meaning                  |
//! |------------|-----------|---------|--------------------------|
//! | `radiance` | rgb/float | 1       | L (W·m⁻²·sr⁻¹)           |
//!
//! Directions are sampled uniformly on the sphere, as Mitsuba does.

use glam::{Vec2, Vec3};
use luz_core::emitter::{Emitter, EmitterFlags, EmitterHit, EmitterSample, RefPoint};
use luz_core::props::{Props, Result};
use luz_core::sampling::{UNIFORM_SPHERE_PDF, square_to_uniform_sphere};
use luz_core::Rgb;

pub struct Constant {
    radiance: Rgb,
    /// Radius of the scene's bounding sphere.
    radius: f32,
}

pub fn create(props: &mut Props) -> Result<Box<dyn Emitter>> {
    let radiance = props.rgb("radiance", Vec3::ONE)?;
    if !(radiance.min_element() >= 0.0) || !radiance.is_finite() {
        return Err(props.error("radiance", "must be finite and non-negative"));
    }
    Ok(Box::new(Constant { radiance, radius: 0.0 }))
}

impl Emitter for Constant {
    fn flags(&self) -> EmitterFlags {
        EmitterFlags::INFINITE
    }

    fn sample_direction(&self, r: &RefPoint, u: Vec2) -> Option<EmitterSample> {
        let d = square_to_uniform_sphere(u);
        Some(EmitterSample {
            d,
            dist: f32::INFINITY,
            p: r.p,
            n: Vec3::ZERO,
            pdf: UNIFORM_SPHERE_PDF,
            delta: false,
            weight: self.radiance / UNIFORM_SPHERE_PDF,
        })
    }

    fn pdf_direction(&self, _r: &RefPoint, _hit: &EmitterHit) -> f32 {
        UNIFORM_SPHERE_PDF
    }

    fn eval_infinite(&self, _d: Vec3) -> Rgb {
        self.radiance
    }

    fn set_scene_bounds(&mut self, bounds: luz_core::geometry::Aabb) {
        self.radius = if bounds.is_empty() { 0.0 } else { bounds.bounding_sphere().1 };
    }

    /// Flux into the scene's bounding sphere: π·(4πR²)·L (pbrt-v4's `UniformInfiniteLight::Phi`).
    fn power(&self) -> Option<f32> {
        let r = self.radius.max(1e-3);
        Some(luz_core::PI * 4.0 * luz_core::PI * r * r * luz_core::luminance(self.radiance))
    }
}
