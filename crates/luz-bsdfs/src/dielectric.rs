//! `dielectric`: a smooth interface between two dielectrics, such as glass or water in air
//! (Mitsuba 3's `dielectric`).
//!
//! | parameter                | type              | default | meaning                                 |
//! |--------------------------|-------------------|---------|-----------------------------------------|
//! | `int_ior`                | float or string   | `bk7`   | interior index of refraction, or a name from [`crate::ior`] |
//! | `ext_ior`                | float or string   | `air`   | exterior index of refraction            |
//! | `specular_reflectance`   | rgb/float/texture | 1       | scales the reflected light (not physical; leave at 1) |
//! | `specular_transmittance` | rgb/float/texture | 1       | scales the transmitted light            |
//!
//! The normal points outside (towards `ext_ior`). A sample reflects with the Fresnel probability
//! F and refracts by Snell's law otherwise, so both lobes have weight 1 (times the colour
//! parameters): an unbiased choice between two delta lobes. Beyond the critical angle F = 1
//! (total internal reflection); with equal indices the light passes straight through.
//!
//! Radiance is scaled by (η_i/η_t)² when it crosses the interface (Veach 1997, §5.2: radiance
//! per solid angle is compressed or expanded with the beam); importance is not. The sample's
//! `eta` is η_t/η_i along the sampled direction, so the integrator's Russian roulette can undo the
//! scaling.
//!
//! ```xml
//! <bsdf type="dielectric"><string name="int_ior" value="water"/></bsdf>
//! ```

use crate::fresnel::{fresnel_dielectric, refract};
use crate::ior::read_ior;
use glam::{Vec2, Vec3};
use luz_core::Rgb;
use luz_core::bsdf::{
    Bsdf, BsdfContext, BsdfFlags, BsdfSample, ShadingPoint, TransportMode, frame,
};
use luz_core::props::{Props, Result};
use luz_core::texture::{RgbParam, Texture};
use std::sync::Arc;

pub struct Dielectric {
    /// η = int_ior / ext_ior.
    pub eta: f32,
    pub reflectance: RgbParam,
    pub transmittance: RgbParam,
}

/// Reads `specular_reflectance` or `specular_transmittance` (default 1, non-negative).
pub(crate) fn read_scale(props: &mut Props, name: &str) -> Result<Arc<dyn Texture>> {
    let t = props.texture(name, Vec3::ONE)?;
    if !(t.mean().min_element() >= 0.0) {
        return Err(props.error(name, "must be non-negative"));
    }
    if t.max() > 1.0 {
        props.warn(format!("{name} above 1 makes the interface create energy"));
    }
    Ok(t)
}

/// η = int_ior / ext_ior, both read through [`read_ior`].
pub(crate) fn read_eta(props: &mut Props) -> Result<f32> {
    let int_ior = read_ior(props, "int_ior", "bk7")?;
    let ext_ior = read_ior(props, "ext_ior", "air")?;
    let eta = int_ior / ext_ior;
    if !(eta > 0.0 && eta.is_finite()) {
        return Err(props.error("int_ior", format!("int_ior/ext_ior = {eta} is not usable")));
    }
    Ok(eta)
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Bsdf>> {
    let eta = read_eta(props)?;
    let reflectance = read_scale(props, "specular_reflectance")?;
    let transmittance = read_scale(props, "specular_transmittance")?;
    Ok(Arc::new(Dielectric {
        eta,
        reflectance: reflectance.into(),
        transmittance: transmittance.into(),
    }))
}

impl Bsdf for Dielectric {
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
        ctx: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        u1: f32,
        _u2: Vec2,
    ) -> Option<BsdfSample> {
        let cos_i = frame::cos_theta(wi);
        if !(cos_i != 0.0) {
            // Exactly tangent (or NaN): no direction leaves the surface.
            return None;
        }
        let (f, cos_t, eta_it, eta_ti) = fresnel_dielectric(cos_i, self.eta);
        // `u1 < F` (not ≤): F = 0 never reflects and F = 1 always does, for u1 ∈ [0, 1).
        if u1 < f {
            Some(BsdfSample {
                wo: frame::reflect(wi),
                weight: self.reflectance.eval(sp.uv),
                pdf: f,
                eta: 1.0,
                lobe: BsdfFlags::DELTA_REFLECTION,
            })
        } else {
            let scale = match ctx.mode {
                TransportMode::Radiance => eta_ti * eta_ti,
                TransportMode::Importance => 1.0,
            };
            Some(BsdfSample {
                wo: refract(wi, cos_t, eta_ti),
                weight: self.transmittance.eval(sp.uv) * scale,
                pdf: (1.0 - f).max(0.0),
                eta: eta_it,
                lobe: BsdfFlags::DELTA_TRANSMISSION,
            })
        }
    }
}
