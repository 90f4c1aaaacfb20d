//! `point`: an isotropic point light (Mitsuba 3's `point`).
//!
//! | parameter   | type      | default  | meaning                                    |
//! |-------------|-----------|----------|--------------------------------------------|
//! | `intensity` | rgb/float | required | radiant intensity I (W·sr⁻¹)               |
//! | `position`  | point     | —        | location (or the translation of `to_world`) |
//! | `to_world`  | transform | identity |                                            |
//!
//! Irradiance at distance r on a surface facing the light: E = I/r².

use glam::{Vec2, Vec3};
use luz_core::Rgb;
use luz_core::emitter::{Emitter, EmitterFlags, EmitterHit, EmitterSample, PointSource, RefPoint};
use luz_core::geometry::TransformExt;
use luz_core::props::{Error, Props, Result};

pub struct PointLight {
    position: Vec3,
    intensity: Rgb,
}

pub fn create(props: &mut Props) -> Result<Box<dyn Emitter>> {
    let Some(intensity) = props.rgb_opt("intensity")? else {
        return Err(Error::at(
            &props.pos,
            "<emitter type=\"point\"> needs the parameter 'intensity'",
        ));
    };
    if !(intensity.min_element() >= 0.0) || !intensity.is_finite() {
        return Err(props.error("intensity", "must be finite and non-negative"));
    }
    let position = match (
        props.point_opt("position")?,
        props.transform_opt("to_world")?,
    ) {
        (Some(_), Some(_)) => {
            return Err(Error::at(
                &props.pos,
                "give either 'position' or 'to_world', not both",
            ));
        }
        (Some(p), None) => p,
        (None, Some(m)) => m.point(Vec3::ZERO),
        (None, None) => Vec3::ZERO,
    };
    Ok(Box::new(PointLight {
        position,
        intensity,
    }))
}

impl Emitter for PointLight {
    fn flags(&self) -> EmitterFlags {
        EmitterFlags::DELTA_POSITION
    }

    fn point_source(&self) -> Option<PointSource> {
        Some(PointSource {
            position: self.position,
            cone: None,
        })
    }

    fn sample_direction(&self, r: &RefPoint, _u: Vec2) -> Option<EmitterSample> {
        let to = self.position - r.p;
        let d2 = to.length_squared();
        if !(d2 > 0.0) {
            return None;
        }
        let dist = d2.sqrt();
        Some(EmitterSample {
            d: to / dist,
            dist,
            p: self.position,
            n: Vec3::ZERO,
            pdf: 1.0,
            delta: true,
            weight: self.intensity / d2,
        })
    }

    fn pdf_direction(&self, _r: &RefPoint, _hit: &EmitterHit) -> f32 {
        0.0
    }

    /// Φ = 4π·I.
    fn power(&self) -> Option<f32> {
        Some(4.0 * luz_core::PI * luz_core::luminance(self.intensity))
    }
}
