//! `thinlens`: a perspective camera with a thin lens, i.e. depth of field (Mitsuba 3's
//! `thinlens`).
//!
//! | parameter         | type      | default    | meaning                                                  |
//! |-------------------|-----------|------------|----------------------------------------------------------|
//! | `aperture_radius` | float     | required   | lens radius in world units; 0 is a pinhole              |
//! | `focus_distance`  | float     | `far_clip` | distance of the plane in focus, along the optical axis   |
//! | `to_world`        | transform | identity   | as `perspective`; must not scale (as in Mitsuba)         |
//! | `fov`             | float     | —          | field of view in degrees (or `focal_length`)              |
//! | `focal_length`    | string    | 50mm       | 35 mm-equivalent focal length, when `fov` is not given    |
//! | `fov_axis`        | string    | x          | x, y, diagonal, smaller or larger                         |
//! | `near_clip`       | float     | 0.01       | measured along the optical axis                           |
//! | `far_clip`        | float     | 10000      |                                                          |
//!
//! Mitsuba's `thinlens` has no principal point offset, so neither has this one. A ray leaves a
//! point of the lens disk (concentric mapping of the aperture sample) towards the point of the
//! focal plane that the pinhole camera would see at the same film position (pbrt-v4 §5.2.3);
//! its weight is 1.

use super::perspective::{Projection, focus_distance_opt};
use crate::sensor::{Camera, CameraKind, SensorDesc, film_and_sampler};
use glam::{Vec2, Vec3};
use luz_core::geometry::{Ray, TransformExt};
use luz_core::props::{Props, Result};
use luz_core::sampling::square_to_uniform_disk_concentric;

pub struct ThinLens {
    proj: Projection,
    aperture_radius: f32,
    focus_distance: f32,
}

pub fn create(props: &mut Props) -> Result<SensorDesc> {
    let (film, sampler) = film_and_sampler(props)?;
    let proj = Projection::read(props, &film, false)?;
    let Some(aperture_radius) = props.float_opt("aperture_radius")? else {
        return Err(props.error(
            "aperture_radius",
            "is required (the lens radius in world units; 0 makes a pinhole)",
        ));
    };
    if !(aperture_radius >= 0.0) {
        return Err(props.error(
            "aperture_radius",
            format!("must not be negative, got {aperture_radius}"),
        ));
    }
    let focus_distance = focus_distance_opt(props)?.unwrap_or(proj.far);
    if let Some(s) = scale_of(&proj.to_world) {
        return Err(props.error(
            "to_world",
            format!(
                "scales by {s} (scale factors are not allowed in a thinlens camera's to_world, as in Mitsuba)"
            ),
        ));
    }
    Ok(SensorDesc {
        camera: Box::new(ThinLens {
            proj,
            aperture_radius,
            focus_distance,
        }),
        film,
        sampler,
    })
}

/// The largest deviation from 1 of the lengths of the transformed axes, if above 10⁻³.
fn scale_of(m: &glam::Mat4) -> Option<f32> {
    let worst = [Vec3::X, Vec3::Y, Vec3::Z]
        .iter()
        .map(|a| m.vector(*a).length())
        .max_by(|a, b| (a - 1.0).abs().total_cmp(&(b - 1.0).abs()))
        .unwrap_or(1.0);
    ((worst - 1.0).abs() > 1e-3).then_some(worst)
}

impl Camera for ThinLens {
    #[inline]
    fn sample_ray(&self, film: Vec2, u_aperture: Vec2) -> (Ray, f32) {
        // The point in focus on the plane z = focus_distance, and the lens point.
        let focus = self.proj.film_point(film) * self.focus_distance;
        let lens = square_to_uniform_disk_concentric(u_aperture) * self.aperture_radius;
        let lens = Vec3::new(lens.x, lens.y, 0.0);
        let d = (focus - lens).normalize();
        // Clip distances along the optical axis: t = clip / d.z (d.z > 0 as focus.z > 0).
        let inv_z = 1.0 / d.z;
        let (near_t, far_t) = (self.proj.near * inv_z, self.proj.far * inv_z);
        // glam's transforms themselves (`TransformExt`'s, out of line): inlined.
        let dw = self.proj.to_world.transform_vector3(d).normalize();
        let o = self.proj.to_world.transform_point3(lens) + dw * near_t;
        (
            Ray {
                o,
                d: dw,
                tmax: far_t - near_t,
            },
            1.0,
        )
    }

    fn kind(&self) -> CameraKind<'_> {
        CameraKind::ThinLens(self)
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

    /// Rays of Mitsuba 3.9.1's `thinlens` on a 64×32 film, from
    /// `sensor.sample_ray(0, 0.5, film, aperture)` in `validation/.venv`.
    #[test]
    fn rays_equal_mitsubas() {
        let d = sensor(
            "thinlens",
            vec![
                ("aperture_radius", Value::Float(0.1)),
                ("focus_distance", Value::Float(2.0)),
                ("near_clip", Value::Float(0.5)),
                ("far_clip", Value::Float(10.0)),
            ],
            (64, 32),
        )
        .unwrap();
        let (r, w) = d
            .camera
            .sample_ray(Vec2::new(0.2, 0.7), Vec2::new(0.9, 0.3));
        assert_eq!(w, 1.0);
        close(r.o, Vec3::new(0.171529, -0.0616598, 0.5), 2e-6);
        close(r.d, Vec3::new(0.191265, -0.0608269, 0.979652), 2e-6);
        assert!((r.tmax - 9.697323).abs() < 1e-4, "{}", r.tmax);

        // Default fov (50 mm), clips and focus distance (= far_clip).
        let d = sensor(
            "thinlens",
            vec![("aperture_radius", Value::Float(0.1))],
            (64, 32),
        )
        .unwrap();
        let film = Vec2::new(0.25, 0.75);
        for (u, o, dir, tmax) in [
            (
                (0.5, 0.5),
                (0.00193494, -0.000967471, 0.01),
                (0.189119, -0.0945597, 0.977391),
                10231.314,
            ),
            (
                (0.0, 0.0),
                (-0.0687757, -0.0716781, 0.01),
                (0.189126, -0.0945527, 0.97739),
                10231.321,
            ),
            (
                (1.0, 0.5),
                (0.101935, -0.000967471, 0.01),
                (0.18911, -0.0945598, 0.977392),
                10231.296,
            ),
        ] {
            let (r, _) = d.camera.sample_ray(film, Vec2::new(u.0, u.1));
            close(r.o, Vec3::from(o), 2e-6);
            close(r.d, Vec3::from(dir), 2e-6);
            assert!((r.tmax - tmax).abs() < 0.02, "{} vs {tmax}", r.tmax);
        }
    }

    #[test]
    fn rays_from_one_film_point_meet_on_the_focal_plane() {
        let d = sensor(
            "thinlens",
            vec![
                ("aperture_radius", Value::Float(0.3)),
                ("focus_distance", Value::Float(3.0)),
                ("fov", Value::Float(60.0)),
                (
                    "to_world",
                    Value::Transform(
                        Mat4::from_rotation_y(0.7) * Mat4::from_translation(Vec3::ONE),
                    ),
                ),
            ],
            (48, 64),
        )
        .unwrap();
        let film = Vec2::new(0.9, 0.15);
        let pinhole = d.camera.sample_ray(film, Vec2::splat(0.5)).0;
        // The point of the pinhole ray at depth 3 along the optical axis.
        let axis = (Mat4::from_rotation_y(0.7)).transform_vector3(Vec3::Z);
        let eye = pinhole.o - pinhole.d * (0.01 / pinhole.d.dot(axis));
        let focus = eye + pinhole.d * (3.0 / pinhole.d.dot(axis));
        for u in [(0.0, 0.0), (0.9, 0.3), (1.0, 0.5), (0.25, 0.99), (0.6, 0.0)] {
            let (r, _) = d.camera.sample_ray(film, Vec2::new(u.0, u.1));
            assert!((r.d.length() - 1.0).abs() < 1e-6);
            let t = (focus - r.o).dot(axis) / r.d.dot(axis);
            close(r.o + r.d * t, focus, 1e-5);
            // The origin is on the near plane, at most the aperture radius off the axis.
            assert!(((r.o - eye).dot(axis) - 0.01).abs() < 1e-5);
            let lens = r.o - r.d * ((r.o - eye).dot(axis) / r.d.dot(axis));
            assert!((lens - eye).length() <= 0.3 + 1e-5, "lens point {lens}");
        }
    }

    #[test]
    fn zero_aperture_is_a_pinhole() {
        let d = sensor(
            "thinlens",
            vec![("aperture_radius", Value::Float(0.0))],
            (16, 16),
        )
        .unwrap();
        let p = sensor("perspective", vec![], (16, 16)).unwrap();
        for u in [(0.1, 0.9), (0.8, 0.2)] {
            let (a, _) = d
                .camera
                .sample_ray(Vec2::new(0.3, 0.6), Vec2::new(u.0, u.1));
            let (b, _) = p.camera.sample_ray(Vec2::new(0.3, 0.6), Vec2::ZERO);
            close(a.o, b.o, 1e-6);
            close(a.d, b.d, 1e-6);
        }
    }

    #[test]
    fn bad_parameters_are_errors() {
        let f = (8, 8);
        let ap = || ("aperture_radius", Value::Float(0.1));
        assert!(sensor_error("thinlens", vec![], f).contains("'aperture_radius': is required"));
        assert!(
            sensor_error("thinlens", vec![("aperture_radius", Value::Float(-0.1))], f)
                .contains("must not be negative")
        );
        assert!(
            sensor_error(
                "thinlens",
                vec![ap(), ("focus_distance", Value::Float(0.0))],
                f
            )
            .contains("must be positive")
        );
        let scaled = Value::Transform(Mat4::from_scale(Vec3::splat(2.0)));
        assert!(
            sensor_error("thinlens", vec![ap(), ("to_world", scaled)], f)
                .contains("scale factors are not allowed")
        );
        // Mitsuba's thinlens has no principal point offset.
        assert!(
            sensor_error(
                "thinlens",
                vec![ap(), ("principal_point_offset_x", Value::Float(0.1))],
                f
            )
            .contains("principal_point_offset_x")
        );
    }
}
