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
//!
//! The field of view, clip range and principal point are read by [`Projection`], which
//! `thinlens` shares.

use crate::film::FilmSpec;
use crate::sensor::{Camera, CameraKind, SensorDesc, film_and_sampler};
use glam::{Mat4, Vec2, Vec3};
use luz_core::geometry::{Ray, TransformExt};
use luz_core::props::{Error, Props, Result};

/// A pinhole projection: the film's extent on the camera-space plane z = 1, the principal point
/// offset and the clip distances (measured along the optical axis, as Mitsuba does).
pub(crate) struct Projection {
    pub to_world: Mat4,
    /// tan of the half field of view along x and y.
    pub tan: Vec2,
    pub offset: Vec2,
    pub near: f32,
    pub far: f32,
}

impl Projection {
    /// Reads `to_world`, `fov` or `focal_length`, `fov_axis`, `near_clip`, `far_clip` and, when
    /// `principal_point` is set, `principal_point_offset_x`/`_y` (Mitsuba's `thinlens` has none).
    pub(crate) fn read(props: &mut Props, film: &FilmSpec, principal_point: bool) -> Result<Self> {
        let aspect = film.width as f32 / film.height as f32;
        let to_world = props.transform("to_world")?;
        let fov_axis = props.choice(
            "fov_axis",
            "x",
            &["x", "y", "diagonal", "smaller", "larger"],
        )?;
        let x_fov = match (props.float_opt("fov")?, props.string_opt("focal_length")?) {
            (Some(_), Some(_)) => {
                return Err(Error::at(
                    &props.pos,
                    "give either 'fov' or 'focal_length', not both",
                ));
            }
            (Some(fov), None) => {
                if !(fov > 0.0 && fov < 180.0) {
                    return Err(props.error(
                        "fov",
                        format!("must be between 0 and 180 degrees, got {fov}"),
                    ));
                }
                x_fov(fov, &fov_axis, aspect)
            }
            (None, fl) => {
                let fl = fl.unwrap_or_else(|| "50mm".into());
                let mm: f32 = fl
                    .strip_suffix("mm")
                    .unwrap_or(&fl)
                    .trim()
                    .parse()
                    .map_err(|_| {
                        props.error(
                            "focal_length",
                            format!("'{fl}' is not a length like '50mm'"),
                        )
                    })?;
                if !(mm > 0.0) {
                    return Err(props.error("focal_length", "must be positive"));
                }
                // 35 mm film: 36 × 24 mm, diagonal fov from the focal length (Mitsuba's
                // convention; the fov_axis is then ignored, as in Mitsuba).
                let diag = (36.0f32 * 36.0 + 24.0 * 24.0).sqrt();
                let fov = 2.0 * (diag / (2.0 * mm)).atan().to_degrees();
                x_fov(fov, "diagonal", aspect)
            }
        };
        let (near, far) = clip_range(props)?;
        let offset = if principal_point {
            Vec2::new(
                props.float("principal_point_offset_x", 0.0)?,
                props.float("principal_point_offset_y", 0.0)?,
            )
        } else {
            Vec2::ZERO
        };
        let tan_x = (0.5 * x_fov.to_radians()).tan();
        Ok(Projection {
            to_world,
            tan: Vec2::new(tan_x, tan_x / aspect),
            offset,
            near,
            far,
        })
    }

    /// The camera-space point on the plane z = 1 seen at the film position `film` ([0, 1]² over
    /// the full film, y down; local +x is the image's left, +y its top).
    pub(crate) fn film_point(&self, film: Vec2) -> Vec3 {
        let s = film - self.offset;
        Vec3::new(
            (1.0 - 2.0 * s.x) * self.tan.x,
            (1.0 - 2.0 * s.y) * self.tan.y,
            1.0,
        )
    }
}

/// `near_clip` (default 0.01) and `far_clip` (default 10⁴), with 0 < near < far.
pub(crate) fn clip_range(props: &mut Props) -> Result<(f32, f32)> {
    let near = props.float("near_clip", 0.01)?;
    let far = props.float("far_clip", 10000.0)?;
    if !(near > 0.0 && far > near) {
        return Err(props.error(
            "near_clip",
            format!("need 0 < near_clip < far_clip, got {near} and {far}"),
        ));
    }
    Ok((near, far))
}

/// An optional positive `focus_distance`.
pub(crate) fn focus_distance_opt(props: &mut Props) -> Result<Option<f32>> {
    match props.float_opt("focus_distance")? {
        Some(fd) if !(fd > 0.0) => {
            Err(props.error("focus_distance", format!("must be positive, got {fd}")))
        }
        fd => Ok(fd),
    }
}

pub struct Perspective {
    proj: Projection,
    origin: Vec3,
}

pub fn create(props: &mut Props) -> Result<SensorDesc> {
    let (film, sampler) = film_and_sampler(props)?;
    let proj = Projection::read(props, &film, true)?;
    focus_distance_opt(props)?;
    let cam = Perspective {
        origin: proj.to_world.point(Vec3::ZERO),
        proj,
    };
    Ok(SensorDesc {
        camera: Box::new(cam),
        film,
        sampler,
    })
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

impl Camera for Perspective {
    #[inline]
    fn sample_ray(&self, film: Vec2, _u: Vec2) -> (Ray, f32) {
        let local = self.proj.film_point(film);
        // Clip distances are measured along the optical axis, as Mitsuba does: t = clip / cos θ.
        let inv_cos = local.length();
        let (near_t, far_t) = (self.proj.near * inv_cos, self.proj.far * inv_cos);
        // glam's transform itself (what `TransformExt::vector` calls, out of line): inlined.
        let d = self.proj.to_world.transform_vector3(local).normalize();
        (
            Ray {
                o: self.origin + d * near_t,
                d,
                tmax: far_t - near_t,
            },
            1.0,
        )
    }

    fn kind(&self) -> CameraKind<'_> {
        CameraKind::Perspective(self)
    }

    fn reads_aperture(&self) -> bool {
        false
    }
}

/// Building sensors from parameter lists in unit tests.
#[cfg(test)]
pub(crate) mod test_support {
    use crate::sensor::SensorDesc;
    use luz_core::props::{Object, ObjectValue, Props, Result, SrcPos, Value};
    use std::path::Path;

    fn pos() -> SrcPos {
        SrcPos {
            file: "t.xml".into(),
            line: 1,
            col: 1,
        }
    }

    /// `plugin` with the parameters `params` and a `width`×`height` hdrfilm; unread parameters
    /// are errors, as in a scene file.
    pub(crate) fn sensor(
        plugin: &str,
        params: Vec<(&str, Value)>,
        (width, height): (i64, i64),
    ) -> Result<SensorDesc> {
        let mut f = Props::new("film", "hdrfilm", pos(), Path::new("."));
        f.insert("width", Value::Int(width), pos())?;
        f.insert("height", Value::Int(height), pos())?;
        let film = crate::films::hdrfilm::create(&mut f)?;
        f.finish()?;
        let mut p = Props::new("sensor", plugin, pos(), Path::new("."));
        for (k, v) in params {
            p.insert(k, v, pos())?;
        }
        p.insert_object(
            None,
            Object {
                tag: "film".into(),
                plugin: "hdrfilm".into(),
                pos: pos(),
                value: ObjectValue::Other(Box::new(film)),
            },
        )?;
        let d = crate::sensors::create(&mut p)?;
        p.finish()?;
        Ok(d)
    }

    /// The error message of a sensor that must not build.
    pub(crate) fn sensor_error(
        plugin: &str,
        params: Vec<(&str, Value)>,
        film: (i64, i64),
    ) -> String {
        match sensor(plugin, params, film) {
            Ok(_) => panic!("{plugin} {film:?}: expected an error"),
            Err(e) => e.to_string(),
        }
    }
}
