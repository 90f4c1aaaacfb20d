//! Sample warps in lanes (the lane forms of `crate::sampling`).

use super::*;
use crate::{INV_PI, PI};

/// [`crate::simd_math::sin_cos_octant`] lane by lane (the same fused multiply-adds).
#[inline(always)]
pub fn sin_cos_octant8(x: f32x8) -> (f32x8, f32x8) {
    let z = x * x;
    let s = f32x8::splat(-1.951_529_6e-4)
        .mul_add(z, f32x8::splat(8.332_161e-3))
        .mul_add(z, f32x8::splat(-1.666_665_5e-1));
    let s = (s * z).mul_add(x, x);
    let c = f32x8::splat(2.443_315_7e-5)
        .mul_add(z, f32x8::splat(-1.388_731_6e-3))
        .mul_add(z, f32x8::splat(4.166_664_6e-2));
    let c = (c * z).mul_add(z, f32x8::splat(-0.5).mul_add(z, f32x8::ONE));
    (s, c)
}

/// [`crate::sampling::square_to_uniform_disk_concentric`] lane by lane. The scalar branch on
/// |x| > |y| picks which coordinate is the numerator and which the radius; selecting those
/// first gives each lane its half's operations with one division and one sine and cosine.
#[inline(always)]
pub fn square_to_uniform_disk_concentric8(u: (f32x8, f32x8)) -> (f32x8, f32x8) {
    let two = f32x8::splat(2.0);
    let (ox, oy) = (two * u.0 - f32x8::ONE, two * u.1 - f32x8::ONE);
    let xs = ox.abs().simd_gt(oy.abs());
    let (num, r) = (xs.select(oy, ox), xs.select(ox, oy));
    let (s, c) = sin_cos_octant8(f32x8::splat(PI / 4.0) * (num / r));
    let (x, y) = (r * xs.select(c, s), r * xs.select(s, c));
    // The centre maps to the origin (where the division above gave 0/0). It is where r = 0:
    // r is x where |x| > |y| ≥ 0, else y, with |x| ≤ |y| = 0.
    // A comparison mask's lanes are all ones or all zeros: `!m & x` is +0 where m is set.
    let off_centre = !r.simd_eq(f32x8::ZERO);
    (off_centre & x, off_centre & y)
}

/// [`crate::sampling::square_to_cosine_hemisphere`] lane by lane.
#[inline(always)]
pub fn square_to_cosine_hemisphere8(u: (f32x8, f32x8)) -> V3x8 {
    let (x, y) = square_to_uniform_disk_concentric8(u);
    // f32::max's bits: `_mm256_max_ps(a, 0)` gives 0 for a NaN a, and 1 − r² is never −0.
    let z = (f32x8::ONE - (x * x + y * y)).fast_max(f32x8::ZERO).sqrt();
    V3x8::new(x, y, z)
}

/// [`crate::sampling::cosine_hemisphere_pdf`] of directions with these z, lane by lane.
#[inline(always)]
pub fn cosine_hemisphere_pdf8(z: f32x8) -> f32x8 {
    // `m & x`: x where the comparison m holds, +0 elsewhere.
    z.simd_gt(f32x8::ZERO) & (z * f32x8::splat(INV_PI))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Sampler;
    use crate::sampling::{
        cosine_hemisphere_pdf, square_to_cosine_hemisphere, square_to_uniform_disk_concentric,
    };
    use glam::Vec2;

    const BELOW_ONE: f32 = 1.0 - f32::EPSILON / 2.0;

    /// ≥ 100 000 points of the square: random ones, the corners, the centre and edge midpoints
    /// (0, 0.5 and just below 1 in each coordinate), the diagonals |x| = |y| and the axes
    /// x = 0.5 or y = 0.5, in groups of eight.
    fn square_points() -> Vec<[Vec2; LANES]> {
        let mut s = Sampler::new(7, 3);
        let special = [
            0.0,
            0.5,
            BELOW_ONE,
            0.25,
            0.75,
            f32::EPSILON,
            0.5 - f32::EPSILON / 4.0,
        ];
        let mut pts: Vec<Vec2> = Vec::new();
        for &a in &special {
            for &b in &special {
                pts.push(Vec2::new(a, b));
            }
        }
        for _ in 0..20_000 {
            let (a, b) = (s.next_1d(), s.next_1d());
            pts.extend([
                Vec2::new(a, b),
                Vec2::new(a, a),
                Vec2::new(a, 1.0 - a),
                Vec2::new(a, 0.5),
                Vec2::new(0.5, b),
            ]);
        }
        // The same points in other lanes too.
        let n = pts.len();
        let moved: Vec<Vec2> = (0..n).map(|i| pts[(i * 7 + 3) % n]).collect();
        pts.extend(moved);
        pts.chunks(LANES)
            .map(|c| std::array::from_fn(|k| c[k % c.len()]))
            .collect()
    }

    fn split(p: &[Vec2; LANES]) -> (f32x8, f32x8) {
        (f32x8::from(p.map(|v| v.x)), f32x8::from(p.map(|v| v.y)))
    }

    #[test]
    fn sin_cos_octant_matches_scalar_bit_for_bit() {
        let mut s = Sampler::new(11, 0);
        let q = std::f32::consts::FRAC_PI_4;
        let mut xs: Vec<f32> = vec![0.0, -0.0, q, -q, 1e-30, -1e-30];
        xs.extend((0..120_000).map(|_| (2.0 * s.next_1d() - 1.0) * q));
        for c in xs.chunks(LANES) {
            let a: [f32; LANES] = std::array::from_fn(|k| c[k % c.len()]);
            let (s8, c8) = sin_cos_octant8(f32x8::from(a));
            for k in 0..LANES {
                let (s1, c1) = crate::simd_math::sin_cos_octant(a[k]);
                assert_eq!(lane(s8, k).to_bits(), s1.to_bits(), "sin {}", a[k]);
                assert_eq!(lane(c8, k).to_bits(), c1.to_bits(), "cos {}", a[k]);
            }
        }
    }

    #[test]
    fn disk_and_hemisphere_warps_match_scalar_bit_for_bit() {
        let groups = square_points();
        assert!(groups.len() * LANES >= 100_000);
        for p in &groups {
            let u = split(p);
            let (dx, dy) = square_to_uniform_disk_concentric8(u);
            let h = square_to_cosine_hemisphere8(u);
            let pdf = cosine_hemisphere_pdf8(h.z);
            for k in 0..LANES {
                let d = square_to_uniform_disk_concentric(p[k]);
                assert_eq!(lane(dx, k).to_bits(), d.x.to_bits(), "disk x at {}", p[k]);
                assert_eq!(lane(dy, k).to_bits(), d.y.to_bits(), "disk y at {}", p[k]);
                let v = square_to_cosine_hemisphere(p[k]);
                let hk = h.lane(k);
                assert_eq!(
                    [hk.x, hk.y, hk.z].map(f32::to_bits),
                    [v.x, v.y, v.z].map(f32::to_bits),
                    "hemisphere at {}",
                    p[k]
                );
                assert_eq!(lane(pdf, k).to_bits(), cosine_hemisphere_pdf(v).to_bits());
            }
        }
    }

    #[test]
    fn cosine_pdf_matches_scalar_on_both_sides() {
        let zs = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.3,
            -0.3,
            f32::MIN_POSITIVE,
            -f32::MIN_POSITIVE,
        ];
        let pdf = cosine_hemisphere_pdf8(f32x8::from(zs));
        for (k, z) in zs.into_iter().enumerate() {
            let v = glam::Vec3::new(0.1, 0.2, z);
            assert_eq!(lane(pdf, k).to_bits(), cosine_hemisphere_pdf(v).to_bits());
        }
    }
}
