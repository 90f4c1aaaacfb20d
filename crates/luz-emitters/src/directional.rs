//! `directional`: light from a single direction, as from a distant sun (Mitsuba 3's
//! `directional`).
//!
//! | parameter    | type      | default  | meaning                                            |
//! |--------------|-----------|----------|----------------------------------------------------|
//! | `irradiance` | rgb/float | required | irradiance E on a surface facing the light (W·m⁻²) |
//! | `direction`  | vector    | —        | direction the light travels in                     |
//! | `to_world`   | transform | —        | instead of `direction`: the light travels along +z |
//!
//! Exactly one of `direction` and `to_world` (Mitsuba defaults to +z when neither is given; luz
//! does too). A surface with normal n receives E·max(0, −n·d). Shadow rays end at a point
//! 2R beyond the reference point (R the radius of the scene's bounding sphere), as in Mitsuba.

use glam::{Vec2, Vec3};
use luz_core::Rgb;
use luz_core::emitter::{Emitter, EmitterFlags, EmitterHit, EmitterSample, RefPoint};
use luz_core::geometry::{Aabb, TransformExt};
use luz_core::props::{Error, Props, Result};

pub struct DirectionalLight {
    /// Unit direction of travel.
    direction: Vec3,
    irradiance: Rgb,
    /// Radius of the scene's bounding sphere.
    radius: f32,
}

impl DirectionalLight {
    pub fn new(direction: Vec3, irradiance: Rgb) -> Self {
        DirectionalLight {
            direction: direction.normalize(),
            irradiance,
            radius: 0.0,
        }
    }
}

pub fn create(props: &mut Props) -> Result<Box<dyn Emitter>> {
    let Some(irradiance) = props.rgb_opt("irradiance")? else {
        return Err(Error::at(
            &props.pos,
            "<emitter type=\"directional\"> needs the parameter 'irradiance'",
        ));
    };
    if !(irradiance.min_element() >= 0.0) || !irradiance.is_finite() {
        return Err(props.error("irradiance", "must be finite and non-negative"));
    }
    let direction = match (
        props.vector_opt("direction")?,
        props.transform_opt("to_world")?,
    ) {
        (Some(_), Some(_)) => {
            return Err(Error::at(
                &props.pos,
                "give either 'direction' or 'to_world', not both",
            ));
        }
        (Some(d), None) => {
            if !(d.length() > 0.0) || !d.is_finite() {
                return Err(props.error("direction", "must be a finite non-zero vector"));
            }
            d
        }
        (None, Some(m)) => {
            let d: Vec3 = m.vector(Vec3::Z);
            if !(d.length() > 0.0) || !d.is_finite() {
                return Err(props.error("to_world", "maps +z to a zero or non-finite vector"));
            }
            d
        }
        (None, None) => Vec3::Z,
    };
    Ok(Box::new(DirectionalLight::new(direction, irradiance)))
}

impl Emitter for DirectionalLight {
    fn flags(&self) -> EmitterFlags {
        EmitterFlags::DELTA_DIRECTION
    }

    fn set_scene_bounds(&mut self, bounds: Aabb) {
        self.radius = bounds.bounding_sphere().1;
    }

    fn sample_direction(&self, r: &RefPoint, _u: Vec2) -> Option<EmitterSample> {
        let d = -self.direction;
        // Far enough to leave the scene from any point inside it.
        let dist = if self.radius > 0.0 {
            2.0 * self.radius
        } else {
            1.0
        };
        Some(EmitterSample {
            d,
            dist,
            p: r.p + d * dist,
            n: Vec3::ZERO,
            pdf: 1.0,
            delta: true,
            weight: self.irradiance,
        })
    }

    fn pdf_direction(&self, _r: &RefPoint, _hit: &EmitterHit) -> f32 {
        0.0
    }

    /// Φ = πR²·E: the flux through the scene's bounding sphere.
    fn power(&self) -> Option<f32> {
        let r = self.radius.max(1e-3);
        Some(luz_core::PI * r * r * luz_core::luminance(self.irradiance))
    }
}
