//! `orthographic`: parallel projection (Mitsuba 3's `orthographic`).
//!
//! | parameter        | type      | default  | meaning                                                    |
//! |------------------|-----------|----------|------------------------------------------------------------|
//! | `to_world`       | transform | identity | rays run along local +z; the film covers local x ∈ [−1, 1] (+x is the image's left) and y ∈ [−1/a, 1/a] (a = width/height, +y up); a `scale` in `to_world` sizes the view |
//! | `near_clip`      | float     | 0.01     | rays start on the plane local z = near_clip              |
//! | `far_clip`       | float     | 10000    | and run for far_clip − near_clip (world units, as Mitsuba) |
//! | `focus_distance` | float     | —        | accepted for Mitsuba compatibility; unused                |
//!
//! Every ray has weight 1.

use super::perspective::{clip_range, focus_distance_opt};
use crate::sensor::{Camera, CameraKind, SensorDesc, film_and_sampler};
use glam::{Mat4, Vec2, Vec3};
use luz_core::geometry::{Ray, TransformExt};
use luz_core::props::{Props, Result};

pub struct Orthographic {
    to_world: Mat4,
    /// World direction of every ray.
    d: Vec3,
    inv_aspect: f32,
    near: f32,
    far: f32,
}

pub fn create(props: &mut Props) -> Result<SensorDesc> {
    let (film, sampler) = film_and_sampler(props)?;
    let to_world = props.transform("to_world")?;
    let (near, far) = clip_range(props)?;
    focus_distance_opt(props)?;
    let cam = Orthographic {
        to_world,
        d: to_world.vector(Vec3::Z).normalize(),
        inv_aspect: film.height as f32 / film.width as f32,
        near,
        far,
    };
    Ok(SensorDesc {
        camera: Box::new(cam),
        film,
        sampler,
    })
}

impl Camera for Orthographic {
    #[inline]
    fn sample_ray(&self, film: Vec2, _u: Vec2) -> (Ray, f32) {
        let local = Vec3::new(
            1.0 - 2.0 * film.x,
            (1.0 - 2.0 * film.y) * self.inv_aspect,
            self.near,
        );
        (
            Ray {
                // glam's transform itself (`TransformExt::point`'s, out of line): inlined.
                o: self.to_world.transform_point3(local),
                d: self.d,
                tmax: self.far - self.near,
            },
            1.0,
        )
    }

    fn kind(&self) -> CameraKind<'_> {
        CameraKind::Orthographic(self)
    }

    fn reads_aperture(&self) -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::super::perspective::test_support::{sensor, sensor_error};
    use glam::{Mat4, Vec2, Vec3};
    use luz_core::props::Value;

    #[track_caller]
    fn close(a: Vec3, b: Vec3, tol: f32) {
        assert!((a - b).abs().max_element() <= tol, "{a} vs {b}");
    }

    /// Rays of Mitsuba 3.9.1's `orthographic`, from `sensor.sample_ray(0, 0.5, film, (0.5,
    /// 0.5))` in `validation/.venv`.
    #[test]
    fn rays_equal_mitsubas() {
        let d = sensor("orthographic", vec![], (64, 32)).unwrap();
        for (film, o) in [
            ((0.5, 0.5), (0.0, 0.0, 0.01)),
            ((0.0, 0.0), (1.0, 0.5, 0.01)),
            ((1.0, 1.0), (-1.0, -0.5, 0.01)),
            ((1.0, 0.0), (-1.0, 0.5, 0.01)),
        ] {
            let (r, w) = d.camera.sample_ray(Vec2::new(film.0, film.1), Vec2::ZERO);
            assert_eq!(w, 1.0);
            close(r.o, Vec3::from(o), 1e-6);
            close(r.d, Vec3::Z, 0.0);
            assert!((r.tmax - 9999.99).abs() < 1e-3);
        }
        // A tall film: y spans ±height/width.
        let d = sensor("orthographic", vec![], (32, 64)).unwrap();
        let (r, _) = d.camera.sample_ray(Vec2::ZERO, Vec2::ZERO);
        close(r.o, Vec3::new(1.0, 2.0, 0.01), 1e-6);

        // to_world sizes the view; the clip range is not scaled.
        let clip = || {
            vec![
                ("near_clip", Value::Float(1.0)),
                ("far_clip", Value::Float(5.0)),
            ]
        };
        let mut p = clip();
        p.push((
            "to_world",
            Value::Transform(Mat4::from_scale(Vec3::new(2.0, 3.0, 1.0))),
        ));
        let d = sensor("orthographic", p, (64, 32)).unwrap();
        let (r, _) = d.camera.sample_ray(Vec2::ZERO, Vec2::ZERO);
        close(r.o, Vec3::new(2.0, 1.5, 1.0), 1e-6);
        assert_eq!(r.tmax, 4.0);
        let mut p = clip();
        p.push((
            "to_world",
            Value::Transform(Mat4::from_scale(Vec3::new(1.0, 1.0, 2.0))),
        ));
        let d = sensor("orthographic", p, (64, 32)).unwrap();
        let (r, _) = d.camera.sample_ray(Vec2::splat(0.5), Vec2::ZERO);
        close(r.o, Vec3::new(0.0, 0.0, 2.0), 1e-6);
        close(r.d, Vec3::Z, 0.0);
        assert_eq!(r.tmax, 4.0);
        // rotate(y, 90°) · scale(2, 1, 1)
        let mut p = clip();
        p.push((
            "to_world",
            Value::Transform(
                Mat4::from_rotation_y(90f32.to_radians())
                    * Mat4::from_scale(Vec3::new(2.0, 1.0, 1.0)),
            ),
        ));
        let d = sensor("orthographic", p, (64, 32)).unwrap();
        let (r, _) = d.camera.sample_ray(Vec2::ZERO, Vec2::ZERO);
        close(r.o, Vec3::new(1.0, 0.5, -2.0), 1e-5);
        close(r.d, Vec3::X, 1e-6);
    }

    #[test]
    fn perspective_only_parameters_are_errors() {
        for name in ["fov", "principal_point_offset_x", "aperture_radius"] {
            let msg = sensor_error("orthographic", vec![(name, Value::Float(0.1))], (8, 8));
            assert!(msg.contains(name), "{msg}");
        }
        let msg = sensor_error(
            "orthographic",
            vec![
                ("near_clip", Value::Float(5.0)),
                ("far_clip", Value::Float(1.0)),
            ],
            (8, 8),
        );
        assert!(msg.contains("need 0 < near_clip < far_clip"), "{msg}");
    }
}
