//! Warps from the unit square to directions and points, with their densities
//! (pbrt-v4 §A.5; Shirley & Chiu 1997 concentric mapping).

use crate::{INV_FOUR_PI, INV_PI, INV_TWO_PI, PI};
use glam::{Vec2, Vec3};

/// Concentric map of the square onto the unit disk.
#[inline]
pub fn square_to_uniform_disk_concentric(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o.x == 0.0 && o.y == 0.0 {
        return Vec2::ZERO;
    }
    // θ = (π/4)(y/x), or π/2 − (π/4)(x/y) in the other half, whose cosine and sine are the
    // sine and cosine of (π/4)(x/y): both need sin and cos on [−π/4, π/4] only.
    if o.x.abs() > o.y.abs() {
        let (s, c) = crate::simd_math::sin_cos_octant((PI / 4.0) * (o.y / o.x));
        Vec2::new(o.x * c, o.x * s)
    } else {
        let (s, c) = crate::simd_math::sin_cos_octant((PI / 4.0) * (o.x / o.y));
        Vec2::new(o.y * s, o.y * c)
    }
}

/// Cosine-weighted hemisphere around +z (Malley's method); pdf = cosθ/π.
#[inline]
pub fn square_to_cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = square_to_uniform_disk_concentric(u);
    let z = (1.0 - d.length_squared()).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

pub fn cosine_hemisphere_pdf(v: Vec3) -> f32 {
    if v.z > 0.0 { v.z * INV_PI } else { 0.0 }
}

pub fn square_to_uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.y;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (s, c) = crate::simd_math::sin_cos_turns(u.x);
    Vec3::new(r * c, r * s, z)
}

pub const UNIFORM_SPHERE_PDF: f32 = INV_FOUR_PI;
pub const UNIFORM_HEMISPHERE_PDF: f32 = INV_TWO_PI;

/// Uniform direction in the cone around +z with cos θ ≥ `cos_max`; pdf = 1/(2π(1 − cos_max)).
pub fn square_to_uniform_cone(u: Vec2, cos_max: f32) -> Vec3 {
    let cos_t = 1.0 - u.y * (1.0 - cos_max);
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let (s, c) = crate::simd_math::sin_cos_turns(u.x);
    Vec3::new(sin_t * c, sin_t * s, cos_t)
}

/// Uniform barycentrics (b1, b2) on a triangle (pbrt-v4 §6.5.4: square-root parametrization).
pub fn square_to_uniform_triangle(u: Vec2) -> Vec2 {
    let su = u.x.sqrt();
    Vec2::new(1.0 - su, u.y * su)
}

/// Veach's power heuristic with β = 2, written to stay finite for huge pdfs.
pub fn power_heuristic(pdf_a: f32, pdf_b: f32) -> f32 {
    if pdf_a == 0.0 {
        return 0.0;
    }
    if pdf_a.is_infinite() {
        return 1.0;
    }
    let r = pdf_b / pdf_a;
    1.0 / (1.0 + r * r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Sampler;

    #[test]
    fn cosine_hemisphere_matches_its_pdf_in_mean_cos() {
        // E[cosθ] under pdf cosθ/π is 2/3.
        let mut s = Sampler::new(0, 0);
        let n = 200_000;
        let mean: f64 = (0..n)
            .map(|_| square_to_cosine_hemisphere(s.next_2d()).z as f64)
            .sum::<f64>()
            / n as f64;
        assert!((mean - 2.0 / 3.0).abs() < 5e-3, "{mean}");
    }

    #[test]
    fn warps_stay_on_their_domains() {
        let mut s = Sampler::new(5, 1);
        for _ in 0..10_000 {
            let u = s.next_2d();
            let v = square_to_uniform_sphere(u);
            assert!((v.length() - 1.0).abs() < 1e-5);
            let c = square_to_cosine_hemisphere(u);
            assert!(c.z >= 0.0 && (c.length() - 1.0).abs() < 1e-5);
            let b = square_to_uniform_triangle(u);
            assert!(b.x >= 0.0 && b.y >= 0.0 && b.x + b.y <= 1.0 + 1e-6);
            let k = square_to_uniform_cone(u, 0.9);
            assert!(k.z >= 0.9 - 1e-6);
        }
    }

    #[test]
    fn power_heuristic_is_a_partition_of_unity() {
        for &(a, b) in &[(1.0f32, 2.0f32), (1e-30, 1e30), (3.0, 3.0)] {
            assert!((power_heuristic(a, b) + power_heuristic(b, a) - 1.0).abs() < 1e-6);
        }
        assert_eq!(power_heuristic(0.0, 1.0), 0.0);
    }
}
