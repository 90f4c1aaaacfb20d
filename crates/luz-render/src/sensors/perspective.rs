//! `perspective`: a pinhole camera (Mitsuba 3's `perspective`).
//!
//! | parameter         | type      | default  | meaning                                                   |
//! |-------------------|-----------|----------|-----------------------------------------------------------|
//! | `to_world`        | transform | identity | camera looks along local +z, +y up, +x to the image's left |
//! | `fov`             | float     | —        | field of view in degrees (or `focal_length`)               |
//! | `focal_length`    | string    | 50mm     | 35 mm-equivalent focal length, when `fov` is not given     |
//! | `fov_axis`        | string    | x        | x, y, diagonal, smaller or larger                          |
//! | `near_clip`       | float     | 0.01     |                                                           |
//! | `far_clip`        | float     | 10000    |                                                           |
//! | `principal_point_offset_x`/`_y` | float | 0 | shift of the image centre, in film fractions         |
//! | `focus_distance`  | float     | —        | accepted for Mitsuba compatibility; a pinhole has no focus |

use crate::sensor::{Camera, SensorDesc, film_and_sampler};
use glam::{Mat4, Vec2, Vec3};
use luz_core::geometry::{Ray, TransformExt};
use luz_core::props::{Error, Props, Result};

pub struct Perspective {
    to_world: Mat4,
    origin: Vec3,
    tan_x: f32,
    tan_y: f32,
    offset: Vec2,
    near: f32,
    far: f32,
}

pub fn create(props: &mut Props) -> Result<SensorDesc> {
    let (film, sampler) = film_and_sampler(props)?;
    let aspect = film.width as f32 / film.height as f32;
    let to_world = props.transform("to_world")?;
    let fov_axis = props.choice("fov_axis", "x", &["x", "y", "diagonal", "smaller", "larger"])?;
    let fov = match (props.float_opt("fov")?, props.string_opt("focal_length")?) {
        (Some(_), Some(_)) => return Err(Error::at(&props.pos, "give either 'fov' or 'focal_length', not both")),
        (Some(f), None) => f,
        (None, fl) => {
            let fl = fl.unwrap_or_else(|| "50mm".into());
            let mm: f32 = fl
                .strip_suffix("mm")
                .unwrap_or(&fl)
                .trim()
                .parse()
                .map_err(|_| props.error("focal_length", format!("'{fl}' is not a length like '50mm'")))?;
            if !(mm > 0.0) {
                return Err(props.error("focal_length", "must be positive"));
            }
            // 35 mm film: 36 × 24 mm, diagonal fov from the focal length (Mitsuba's convention).
            let diag = (36.0f32 * 36.0 + 24.0 * 24.0).sqrt();
            let fov = 2.0 * (diag / (2.0 * mm)).atan().to_degrees();
            return finish(props, film, sampler, to_world, x_fov(fov, "diagonal", aspect));
        }
    };
    if !(fov > 0.0 && fov < 180.0) {
        return Err(props.error("fov", format!("must be between 0 and 180 degrees, got {fov}")));
    }
    let x = x_fov(fov, &fov_axis, aspect);
    finish(props, film, sampler, to_world, x)
}

/// Horizontal field of view (degrees) from a fov measured along `axis`.
fn x_fov(fov: f32, axis: &str, aspect: f32) -> f32 {
    let t = (0.5 * fov.to_radians()).tan();
    let tx = match axis {
        "x" => t,
        "y" => t * aspect,
        "diagonal" => t * aspect / (1.0 + aspect * aspect).sqrt(),
        "smaller" if aspect > 1.0 => t * aspect,
        "larger" if aspect < 1.0 => t * aspect,
        _ => t,
    };
    2.0 * tx.atan().to_degrees()
}

fn finish(
    props: &mut Props,
    film: crate::film::FilmSpec,
    sampler: crate::sensor::SamplerSpec,
    to_world: Mat4,
    x_fov: f32,
) -> Result<SensorDesc> {
    let near = props.float("near_clip", 0.01)?;
    let far = props.float("far_clip", 10000.0)?;
    if !(near > 0.0 && far > near) {
        return Err(props.error("near_clip", format!("need 0 < near_clip < far_clip, got {near} and {far}")));
    }
    if let Some(fd) = props.float_opt("focus_distance")?
        && !(fd > 0.0) {
            return Err(props.error("focus_distance", "must be positive"));
        }
    let offset = Vec2::new(props.float("principal_point_offset_x", 0.0)?, props.float("principal_point_offset_y", 0.0)?);
    let aspect = film.width as f32 / film.height as f32;
    let tan_x = (0.5 * x_fov.to_radians()).tan();
    let cam = Perspective {
        to_world,
        origin: to_world.point(Vec3::ZERO),
        tan_x,
        tan_y: tan_x / aspect,
        offset,
        near,
        far,
    };
    Ok(SensorDesc { camera: Box::new(cam), film, sampler })
}

impl Camera for Perspective {
    fn sample_ray(&self, film: Vec2, _u: Vec2) -> (Ray, f32) {
        let s = film - self.offset;
        let local = Vec3::new((1.0 - 2.0 * s.x) * self.tan_x, (1.0 - 2.0 * s.y) * self.tan_y, 1.0);
        // Clip distances are measured along the optical axis, as Mitsuba does: t = clip / cos θ.
        let inv_cos = local.length();
        let (near_t, far_t) = (self.near * inv_cos, self.far * inv_cos);
        let d = self.to_world.vector(local).normalize();
        (Ray { o: self.origin + d * near_t, d, tmax: far_t - near_t }, 1.0)
    }
}
