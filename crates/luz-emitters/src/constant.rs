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
    /// `radiance / UNIFORM_SPHERE_PDF`, every sample's weight (the same division, done once).
    weight: Rgb,
    /// Radius of the scene's bounding sphere.
    radius: f32,
}

pub fn create(props: &mut Props) -> Result<Box<dyn Emitter>> {
    let radiance = props.rgb("radiance", Vec3::ONE)?;
    if !(radiance.min_element() >= 0.0) || !radiance.is_finite() {
        return Err(props.error("radiance", "must be finite and non-negative"));
    }
    Ok(Box::new(Constant::new(radiance)))
}

impl Constant {
    pub(crate) fn new(radiance: Rgb) -> Constant {
        Constant {
            radiance,
            weight: radiance / UNIFORM_SPHERE_PDF,
            radius: 0.0,
        }
    }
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
            weight: self.weight,
        })
    }

    fn pdf_direction(&self, _r: &RefPoint, _hit: &EmitterHit) -> f32 {
        UNIFORM_SPHERE_PDF
    }

    fn eval_infinite(&self, _d: Vec3) -> Rgb {
        self.radiance
    }

    fn uniform_infinite(&self) -> Option<(Rgb, f32)> {
        Some((self.radiance, UNIFORM_SPHERE_PDF))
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_lights::{Lamp, summed};
    use luz_core::scene::Scene;

    fn sky(radiance: Vec3) -> Box<dyn Emitter> {
        Box::new(Constant::new(radiance))
    }

    /// A scene whose one light at infinity is `constant` answers escaped rays from two stored
    /// numbers: the same bits as the sum over its lights, for power and uniform selection, with
    /// and without other lights, and with two constants (summed as before).
    #[test]
    fn a_constant_environment_answers_with_the_bits_of_the_sum() {
        let c = Vec3::new(0.15, 0.17, 0.2);
        let scenes: Vec<Vec<Box<dyn Emitter>>> = vec![
            vec![sky(c)],
            vec![Box::new(Lamp(3.0)), sky(c)],
            vec![sky(c), Box::new(Lamp(0.01)), Box::new(Lamp(7.0))],
            vec![sky(c), sky(Vec3::new(1.0, 0.5, 0.25))],
        ];
        let r = RefPoint {
            p: Vec3::new(0.3, -2.0, 1.0),
            n: Vec3::Z,
        };
        let mut checked = 0;
        for emitters in scenes {
            let mut scene = Scene::new(Vec::new(), emitters);
            for uniform in [false, true] {
                scene.set_uniform_emitter_selection(uniform);
                for d in [Vec3::Y, -Vec3::X, Vec3::new(0.6, 0.0, -0.8)] {
                    let (l, pdf) = scene.environment(&r, d);
                    let (want_l, want_pdf) = summed(&scene, &r, d);
                    assert_eq!(l.to_array().map(f32::to_bits), want_l.to_array().map(f32::to_bits));
                    assert_eq!(pdf.to_bits(), want_pdf.to_bits(), "{d}");
                    assert!(pdf > 0.0 && pdf <= UNIFORM_SPHERE_PDF * 1.000_001);
                    let lr = scene.environment_radiance(d);
                    assert_eq!(lr.to_array().map(f32::to_bits), want_l.to_array().map(f32::to_bits));
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, 24);
    }
}
