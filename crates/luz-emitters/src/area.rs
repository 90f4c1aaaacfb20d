//! `area`: a diffuse emitter on the surface of the shape it is nested in (Mitsuba 3's `area`).
//!
//! | parameter  | type              | default  | meaning                           |
//! |------------|-------------------|----------|-----------------------------------|
//! | `radiance` | rgb/float/texture | required | emitted radiance L (W·m⁻²·sr⁻¹)   |
//!
//! Emits L on the side the shape's normal points to, nothing on the other side. Points are
//! sampled by the shape (by solid angle where the shape can, by area otherwise).
//!
//! ```xml
//! <shape type="rectangle"><emitter type="area"><rgb name="radiance" value="10"/></emitter></shape>
//! ```

use glam::{Vec2, Vec3};
use luz_core::Rgb;
use luz_core::emitter::{DiffuseSurface, Emitter, EmitterFlags, EmitterHit, EmitterSample, RefPoint};
use luz_core::props::{Error, Props, Result};
use luz_core::shape::Shape;
use luz_core::texture::RgbParam;
use std::sync::Arc;

pub struct AreaLight {
    radiance: RgbParam,
    /// The shape and the radiance, once attached.
    surface: Option<DiffuseSurface>,
}

pub fn create(props: &mut Props) -> Result<Box<dyn Emitter>> {
    let Some(radiance) = props.texture_opt("radiance")? else {
        return Err(Error::at(&props.pos, "<emitter type=\"area\"> needs the parameter 'radiance'"));
    };
    if !(radiance.mean().min_element() >= 0.0) || !radiance.mean().is_finite() {
        return Err(props.error("radiance", "must be finite and non-negative"));
    }
    Ok(Box::new(AreaLight {
        radiance: RgbParam::new(radiance),
        surface: None,
    }))
}

impl AreaLight {
    /// The light as a diffuse surface, whose sampling is also the scene's (see
    /// [`Emitter::diffuse_surface`]).
    fn surface(&self) -> &DiffuseSurface {
        self.surface.as_ref().expect("the loader attaches every area light to its shape")
    }
}

impl Emitter for AreaLight {
    fn flags(&self) -> EmitterFlags {
        EmitterFlags::SURFACE
    }

    fn attach_shape(&mut self, shape: Arc<dyn Shape>) -> std::result::Result<(), String> {
        if self.surface.is_some() {
            return Err("an area emitter can belong to one shape only".into());
        }
        self.surface = Some(DiffuseSurface::new(shape, self.radiance.clone()));
        Ok(())
    }

    fn sample_direction(&self, r: &RefPoint, u: Vec2) -> Option<EmitterSample> {
        self.surface().sample_direction(r, u)
    }

    fn pdf_direction(&self, r: &RefPoint, hit: &EmitterHit) -> f32 {
        self.surface().pdf_direction(r, hit)
    }

    fn diffuse_surface(&self) -> Option<DiffuseSurface> {
        Some(self.surface().clone())
    }

    fn eval_surface(&self, n: Vec3, uv: Vec2, w: Vec3) -> Rgb {
        if n.dot(w) > 0.0 { self.radiance.eval(uv) } else { Rgb::ZERO }
    }

    /// Φ = π·A·L̄ (one-sided Lambertian emitter; L̄ the texture mean).
    fn power(&self) -> Option<f32> {
        Some(luz_core::PI * self.surface().shape.area() * luz_core::luminance(self.radiance.mean()))
    }
}
