//! `spot`: a point light emitting in a cone (Mitsuba 3's `spot`), with an optional
//! OpenGL-style falloff (luz's extension).
//!
//! | parameter      | type      | default          | meaning                                    |
//! |----------------|-----------|------------------|--------------------------------------------|
//! | `intensity`    | rgb/float | required         | radiant intensity I on the axis (W·sr⁻¹)   |
//! | `cutoff_angle` | float     | 20               | half-angle of the cone (degrees), ≤ 90     |
//! | `beam_width`   | float     | ¾·`cutoff_angle` | full intensity inside this angle (degrees) |
//! | `exponent`     | float     | —                | luz only: cos^exponent falloff (below)     |
//! | `to_world`     | transform | identity         | the light sits at the origin, looking along +z |
//!
//! Falloff at angle θ from the axis, as Mitsuba 3.9.1 evaluates it:
//! f = 1 for θ ≤ beam_width, f = (cutoff − θ)/(cutoff − beam_width) up to the cutoff, 0 beyond.
//!
//! **Extension** (not loaded by Mitsuba): with `exponent` e given, f = cos^e θ inside the cutoff
//! and 0 beyond, OpenGL's fixed-function spot light (`GL_SPOT_EXPONENT`, `GL_SPOT_CUTOFF`;
//! OpenGL 2.1 specification §2.14.1). `beam_width` may not be combined with it.

use glam::{Mat4, Vec2, Vec3};
use luz_core::Rgb;
use luz_core::emitter::{Emitter, EmitterFlags, EmitterHit, EmitterSample, PointSource, RefPoint};
use luz_core::geometry::TransformExt;
use luz_core::props::{Error, Props, Result};

#[derive(Clone, Copy, Debug)]
pub enum Falloff {
    /// Mitsuba 3: linear in the angle between the two angles (radians).
    Linear { beam: f32, cutoff: f32 },
    /// OpenGL: cos^exponent inside the cutoff (radians).
    Exponent { exponent: f32, cutoff: f32 },
}

impl Falloff {
    /// The falloff for a direction at angle acos(cos_theta) from the axis.
    pub fn eval(&self, cos_theta: f32) -> f32 {
        Cosines::of(self).eval(self, cos_theta)
    }

    /// The half-angle (radians) beyond which the falloff is 0.
    pub fn cutoff(&self) -> f32 {
        match *self {
            Falloff::Linear { cutoff, .. } | Falloff::Exponent { cutoff, .. } => cutoff,
        }
    }

    /// ∫ f dω over the sphere (for the power estimate), by the midpoint rule in θ.
    fn solid_angle(&self) -> f32 {
        let cutoff = self.cutoff();
        let cosines = Cosines::of(self);
        const N: usize = 256;
        let dt = cutoff / N as f32;
        let sum: f32 = (0..N)
            .map(|k| {
                let t = (k as f32 + 0.5) * dt;
                cosines.eval(self, t.cos()) * t.sin()
            })
            .sum();
        2.0 * luz_core::PI * sum * dt
    }
}

/// The cosines of a falloff's angles, computed once at load rather than at every evaluation
/// (the same values: `cos` is deterministic).
#[derive(Clone, Copy, Debug)]
struct Cosines {
    cutoff: f32,
    /// The beam width's (the linear falloff only; unused otherwise).
    beam: f32,
}

impl Cosines {
    fn of(falloff: &Falloff) -> Cosines {
        match *falloff {
            Falloff::Linear { beam, cutoff } => Cosines {
                cutoff: cutoff.cos(),
                beam: beam.cos(),
            },
            Falloff::Exponent { cutoff, .. } => Cosines {
                cutoff: cutoff.cos(),
                beam: 1.0,
            },
        }
    }

    /// [`Falloff::eval`] with these cosines.
    fn eval(&self, falloff: &Falloff, cos_theta: f32) -> f32 {
        let cos_theta = cos_theta.clamp(-1.0, 1.0);
        if !(cos_theta > self.cutoff) {
            return 0.0;
        }
        match *falloff {
            Falloff::Linear { beam, cutoff } => {
                if cos_theta >= self.beam {
                    return 1.0;
                }
                ((cutoff - cos_theta.acos()) / (cutoff - beam)).clamp(0.0, 1.0)
            }
            Falloff::Exponent { exponent, .. } => {
                if !(cos_theta > 0.0) {
                    return 0.0;
                }
                cos_theta.powf(exponent)
            }
        }
    }
}

/// How far (in cos θ) outside the world-space cone a direction must be for
/// [`Emitter::sample_direction`] to skip the exact test in light space: the two cosines differ by
/// rounding only (a few ulps), and the margin is far above that.
const CONE_MARGIN: f32 = 1e-3;

pub struct SpotLight {
    position: Vec3,
    /// World → light space (the light looks along +z there).
    to_local: Mat4,
    intensity: Rgb,
    falloff: Falloff,
    cosines: Cosines,
    /// The cone outside which the light is zero (see [`SpotLight::new`]).
    cone: Option<(Vec3, f32)>,
}

impl SpotLight {
    pub fn new(to_world: Mat4, intensity: Rgb, falloff: Falloff) -> SpotLight {
        // The lit cone in world space is circular when `to_world` is a similarity (orthogonal
        // axes of equal length); under a shear or an unequal scale it is elliptic and no cone
        // is reported (equiangular sampling then covers the whole segment).
        let [x, y, z] = [Vec3::X, Vec3::Y, Vec3::Z].map(|a| to_world.vector(a));
        let (lx, ly, lz) = (x.length(), y.length(), z.length());
        let tol = 1e-5 * lx.max(ly).max(lz);
        let similar = (lx - ly).abs() <= tol
            && (ly - lz).abs() <= tol
            && x.dot(y).abs() <= tol * lx
            && y.dot(z).abs() <= tol * ly
            && x.dot(z).abs() <= tol * lz;
        // A cutoff of (nearly) 90° lights a half-space: no convex cone to report.
        let cos_max = falloff.cutoff().cos();
        let cone = (similar && cos_max > 1e-3).then(|| (z / lz, cos_max));
        SpotLight {
            position: to_world.point(Vec3::ZERO),
            to_local: to_world.inverse(),
            intensity,
            falloff,
            cosines: Cosines::of(&falloff),
            cone,
        }
    }

    /// Intensity towards world direction `w` (from the light).
    pub fn intensity_towards(&self, w: Vec3) -> Rgb {
        // glam's `transform_vector3` (what `TransformExt::vector` calls) inlined here: the
        // trait's method is an out-of-line call per light sample.
        let local = self.to_local.transform_vector3(w).normalize_or_zero();
        self.intensity * self.cosines.eval(&self.falloff, local.z)
    }
}

pub fn create(props: &mut Props) -> Result<Box<dyn Emitter>> {
    let Some(intensity) = props.rgb_opt("intensity")? else {
        return Err(Error::at(
            &props.pos,
            "<emitter type=\"spot\"> needs the parameter 'intensity'",
        ));
    };
    if !(intensity.min_element() >= 0.0) || !intensity.is_finite() {
        return Err(props.error("intensity", "must be finite and non-negative"));
    }
    let cutoff = props.float("cutoff_angle", 20.0)?;
    if !(cutoff > 0.0 && cutoff <= 90.0) {
        return Err(props.error("cutoff_angle", "must be in (0, 90] degrees"));
    }
    let beam = props.float_opt("beam_width")?;
    let exponent = props.float_opt("exponent")?;
    let falloff = match exponent {
        Some(e) => {
            if beam.is_some() {
                return Err(props.error(
                    "beam_width",
                    "cannot be combined with 'exponent' (the OpenGL-style falloff)",
                ));
            }
            if !(e >= 0.0 && e.is_finite()) {
                return Err(props.error("exponent", "must be finite and non-negative"));
            }
            Falloff::Exponent {
                exponent: e,
                cutoff: cutoff.to_radians(),
            }
        }
        None => {
            let beam = beam.unwrap_or(0.75 * cutoff);
            if !(beam > 0.0 && beam <= cutoff) {
                return Err(props.error("beam_width", "must be in (0, cutoff_angle] degrees"));
            }
            Falloff::Linear {
                beam: beam.to_radians(),
                cutoff: cutoff.to_radians(),
            }
        }
    };
    let to_world = props.transform_opt("to_world")?.unwrap_or(Mat4::IDENTITY);
    if !(to_world.determinant().abs() > 0.0) {
        return Err(props.error("to_world", "must be invertible"));
    }
    Ok(Box::new(SpotLight::new(to_world, intensity, falloff)))
}

impl Emitter for SpotLight {
    fn flags(&self) -> EmitterFlags {
        EmitterFlags::DELTA_POSITION
    }

    fn point_source(&self) -> Option<PointSource> {
        Some(PointSource {
            position: self.position,
            cone: self.cone,
        })
    }

    fn sample_direction(&self, r: &RefPoint, _u: Vec2) -> Option<EmitterSample> {
        let to = self.position - r.p;
        let d2 = to.length_squared();
        if !(d2 > 0.0) {
            return None;
        }
        let dist = d2.sqrt();
        let d = to / dist;
        // Clearly outside the world-space cone: zero, without the transform to light space.
        if let Some((axis, cos_max)) = self.cone
            && -d.dot(axis) < cos_max - CONE_MARGIN
        {
            return None;
        }
        let i = self.intensity_towards(-d);
        if i == Rgb::ZERO {
            return None;
        }
        Some(EmitterSample {
            d,
            dist,
            p: self.position,
            n: Vec3::ZERO,
            pdf: 1.0,
            delta: true,
            weight: i / d2,
        })
    }

    fn pdf_direction(&self, _r: &RefPoint, _hit: &EmitterHit) -> f32 {
        0.0
    }

    /// Φ = I·∫ f dω.
    fn power(&self) -> Option<f32> {
        Some(luz_core::luminance(self.intensity) * self.falloff.solid_angle())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reported_cone_is_where_the_light_is_nonzero() {
        let falloff = Falloff::Linear {
            beam: 10f32.to_radians(),
            cutoff: 25f32.to_radians(),
        };
        let rigid = Mat4::from_translation(Vec3::new(1.0, 2.0, 3.0))
            * Mat4::from_rotation_x(0.7)
            * Mat4::from_scale(Vec3::splat(2.0));
        let spot = SpotLight::new(rigid, Rgb::ONE, falloff);
        let ps = spot.point_source().unwrap();
        assert!((ps.position - Vec3::new(1.0, 2.0, 3.0)).length() < 1e-6);
        let (axis, cos_max) = ps.cone.expect("a similarity keeps the cone circular");
        assert!((cos_max - 25f32.to_radians().cos()).abs() < 1e-6);
        // Directions just inside the cone are lit, just outside are not.
        let side = axis.any_orthonormal_vector();
        for (deg, lit) in [(24.9f32, true), (25.1, false)] {
            let w = axis * deg.to_radians().cos() + side * deg.to_radians().sin();
            assert_eq!(spot.intensity_towards(w) != Rgb::ZERO, lit, "{deg}°");
        }
        // An unequal scale makes the lit region elliptic: no cone is claimed.
        let squashed = Mat4::from_scale(Vec3::new(1.0, 3.0, 1.0));
        assert!(
            SpotLight::new(squashed, Rgb::ONE, falloff)
                .point_source()
                .unwrap()
                .cone
                .is_none()
        );
    }

    /// The early exit outside the world-space cone never drops a sample the light-space test
    /// keeps: over points all around the light (near the cone's edge most of all), a sample
    /// exists exactly where the light-space intensity towards the point is not zero.
    #[test]
    fn the_cone_shortcut_keeps_every_lit_sample() {
        let mut rng = luz_core::rng::Sampler::new(7, 0);
        let falloffs = [
            Falloff::Linear {
                beam: 10f32.to_radians(),
                cutoff: 25f32.to_radians(),
            },
            Falloff::Exponent {
                exponent: 30.0,
                cutoff: 60f32.to_radians(),
            },
        ];
        let similar = Mat4::from_translation(Vec3::new(-2.0, 0.5, 4.0))
            * Mat4::from_rotation_y(2.1)
            * Mat4::from_rotation_x(0.4)
            * Mat4::from_scale(Vec3::splat(0.3));
        let (mut lit, mut dark) = (0, 0);
        for falloff in falloffs {
            let spot = SpotLight::new(similar, Rgb::ONE, falloff);
            let (axis, cos_max) = spot.cone.expect("a similarity has a cone");
            let side = axis.any_orthonormal_vector();
            for _ in 0..20_000 {
                // Angles concentrated within ±2° of the cutoff, and some anywhere.
                let theta = if rng.next_1d() < 0.5 {
                    cos_max.acos() + (rng.next_1d() - 0.5) * 4f32.to_radians()
                } else {
                    rng.next_1d() * luz_core::PI
                };
                let phi = rng.next_1d() * 2.0 * luz_core::PI;
                let around = Mat4::from_axis_angle(axis, phi).transform_vector3(side);
                let w = axis * theta.cos() + around * theta.sin();
                let dist = 0.1 + 10.0 * rng.next_1d();
                let r = RefPoint {
                    p: spot.position + w * dist,
                    n: Vec3::ZERO,
                };
                let d = (spot.position - r.p).normalize();
                let want = spot.intensity_towards(-d) != Rgb::ZERO;
                assert_eq!(spot.sample_direction(&r, Vec2::ZERO).is_some(), want, "θ {theta}");
                if want { lit += 1 } else { dark += 1 }
            }
        }
        assert!(lit > 5_000 && dark > 5_000, "lit {lit}, dark {dark}");
    }

    #[test]
    fn linear_falloff_matches_mitsuba_values() {
        // Mitsuba 3.9.1 spot, cutoff 30°, beam 10°: weights at 1 m for these angles.
        let f = Falloff::Linear {
            beam: 10f32.to_radians(),
            cutoff: 30f32.to_radians(),
        };
        for (deg, want) in [
            (0.0, 1.0),
            (5.0, 1.0),
            (12.0, 0.9),
            (15.0, 0.75),
            (20.0, 0.5),
            (25.0, 0.25),
            (29.0, 0.05),
            (31.0, 0.0),
            (120.0, 0.0),
        ] {
            let got = f.eval(f32::to_radians(deg).cos());
            assert!((got - want).abs() < 2e-5, "{deg}°: {got} vs {want}");
        }
    }

    #[test]
    fn exponent_falloff_is_cosine_power_inside_the_cutoff() {
        let f = Falloff::Exponent {
            exponent: 8.0,
            cutoff: 40f32.to_radians(),
        };
        for deg in [0.0f32, 10.0, 25.0, 39.0] {
            let c = deg.to_radians().cos();
            assert!((f.eval(c) - c.powi(8)).abs() < 1e-6);
        }
        assert_eq!(f.eval(41f32.to_radians().cos()), 0.0);
        // Exponent 0 is a hard-edged cone; a 90° cutoff leaves the back hemisphere dark.
        let hard = Falloff::Exponent {
            exponent: 0.0,
            cutoff: 90f32.to_radians(),
        };
        assert_eq!(hard.eval(1e-7), 1.0);
        assert_eq!(hard.eval(-1e-7), 0.0);
    }

    #[test]
    fn solid_angle_of_a_hard_cone() {
        let f = Falloff::Exponent {
            exponent: 0.0,
            cutoff: 30f32.to_radians(),
        };
        let want = 2.0 * luz_core::PI * (1.0 - 30f32.to_radians().cos());
        assert!((f.solid_angle() / want - 1.0).abs() < 1e-3);
    }
}
