//! Elementary functions over eight lanes, for hot loops that evaluate many at once (filter
//! weights of a splat), and scalar ones where libm's call costs more than the hot path needs
//! (`acos`). Deterministic: plain arithmetic, no platform intrinsics beyond what `wide` maps to,
//! so a given build gives the same bits on every call. The newer scalar polynomials use
//! `mul_add`, which Rust defines as fused (one rounding) on every target: an FMA instruction in
//! the x86-64-v3 build, half the instructions of a multiply and an add.

use glam::Vec4;
use std::ops::{Add, Mul};
use wide::{f32x8, i32x8, u32x8};

/// e^x per lane, within 2 ulp of the correctly rounded value for x in [−87, 88] (clamped
/// outside). Range reduction x = n·ln 2 + r with ln 2 split in two parts (Cody & Waite), then
/// the degree-7 minimax polynomial of Cephes' `expf` on |r| ≤ ln 2 / 2, scaled by 2ⁿ through
/// the exponent bits.
#[inline]
pub fn exp(x: f32x8) -> f32x8 {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    // `fast_max` returns its second operand for a NaN lane, so x is finite from here on.
    let x = x.fast_max(f32x8::splat(-87.0)).fast_min(f32x8::splat(88.0));
    let n = round_half_away(x * f32x8::splat(LOG2E));
    let r = x - n * f32x8::splat(LN2_HI) - n * f32x8::splat(LN2_LO);
    let p = f32x8::splat(1.987_569_1e-4);
    let p = p * r + f32x8::splat(1.398_2e-3);
    let p = p * r + f32x8::splat(8.333_452e-3);
    let p = p * r + f32x8::splat(4.166_579_6e-2);
    let p = p * r + f32x8::splat(1.666_666_5e-1);
    let p = p * r + f32x8::splat(0.5);
    let y = p * (r * r) + r + f32x8::splat(1.0);
    // n is a small integer: the conversion needs no NaN or range handling.
    let bits: i32x8 = (n.fast_trunc_int() + i32x8::splat(127)) << 23;
    y * f32x8::from_bits(wide::bytemuck::cast::<i32x8, u32x8>(bits))
}

/// `v.round()` (halves away from zero) for finite |v| < 2²³, in four instructions rather than
/// `wide`'s general twelve: trunc(v + copysign(½⁻, v)), ½⁻ the float below ½. v + ½⁻ reaches the
/// next integer exactly when v's fraction is at least ½ (for v = ½⁻ itself the sum 1 − 2⁻²⁴ is
/// exact; above, a fraction of ½ rounds the sum up to the integer and any smaller one stays
/// below it). Test `round_half_away_is_round`.
#[inline(always)]
fn round_half_away(v: f32x8) -> f32x8 {
    let sign = v & f32x8::splat(-0.0);
    (v + (sign | f32x8::splat(0.5f32.next_down()))).trunc()
}

/// arccos x on [−1, 1], within 2e-7 of the exact value relatively and 3.2e-7 absolutely (one
/// ulp of π near −1; measured 1.4e-7 and 3.0e-7 on 6·10⁶ points by the test); NaN outside
/// or for NaN. acos a = π/2 − asin a for |a| ≤ ½ and 2·asin √((1 − a)/2) above (no cancellation
/// near ±1), acos(−a) = π − acos a, with asin from the minimax polynomial of Cephes' `asinf`
/// on [0, ½] (Moshier 1989). A third of libm's instructions and no call.
#[inline]
pub fn acos(x: f32) -> f32 {
    let a = x.abs();
    let (z, s) = if a > 0.5 {
        let z = 0.5 * (1.0 - a);
        (z, z.sqrt())
    } else {
        (a * a, a)
    };
    let asin_s = asin_poly(z, s);
    let r = if a > 0.5 {
        2.0 * asin_s
    } else {
        std::f32::consts::FRAC_PI_2 - asin_s
    };
    let r = if (-1.0..=1.0).contains(&x) {
        r
    } else {
        f32::NAN
    };
    if x < 0.0 { std::f32::consts::PI - r } else { r }
}

/// [`acos`] in four lanes, for x in [−1, 1] (no NaN for arguments outside): the same operations
/// on each lane, so the same bits (test `acos4_is_acos_bit_for_bit`).
#[inline(always)]
pub fn acos4(x: Vec4) -> Vec4 {
    let a = x.abs();
    let big = a.cmpgt(Vec4::splat(0.5));
    let z_big = 0.5 * (1.0 - a);
    let z = Vec4::select(big, z_big, a * a);
    let s = Vec4::select(big, z_big.sqrt(), a);
    let asin_s = asin_poly(z, s);
    let r = Vec4::select(big, 2.0 * asin_s, std::f32::consts::FRAC_PI_2 - asin_s);
    Vec4::select(x.cmplt(Vec4::ZERO), std::f32::consts::PI - r, r)
}

/// asin s for s in [0, ½] given z = s², by the minimax polynomial of Cephes' `asinf`, for
/// [`acos`] and [`acos4`] (one or four lanes: the same operations).
#[inline(always)]
fn asin_poly<T>(z: T, s: T) -> T
where
    T: Copy + Mul<Output = T> + Add<Output = T> + Mul<f32, Output = T> + Add<f32, Output = T>,
{
    ((((z * 4.216_32e-2 + 2.418_131e-2) * z + 4.547_002_6e-2) * z + 7.495_300_3e-2) * z
        + 1.666_675_2e-1)
        * z
        * s
        + s
}

/// arctan x, within 2e-7 relatively of the exact value (measured by the test): reduced to
/// |t| ≤ tan(π/8) by atan x = π/2 − atan(1/x) and atan x = π/4 + atan((x − 1)/(x + 1)), then the
/// minimax polynomial of Cephes' `atanf` (Moshier 1989). NaN for NaN.
#[inline]
pub fn atan(x: f32) -> f32 {
    const TAN_3PI_8: f32 = 2.414_213_5;
    const TAN_PI_8: f32 = 0.414_213_57;
    let a = x.abs();
    let (base, t) = if a > TAN_3PI_8 {
        (std::f32::consts::FRAC_PI_2, -1.0 / a)
    } else if a > TAN_PI_8 {
        (std::f32::consts::FRAC_PI_4, (a - 1.0) / (a + 1.0))
    } else {
        (0.0, a)
    };
    let z = t * t;
    let p =
        (((8.053_745e-2 * z - 1.387_768_5e-1) * z + 1.997_771_1e-1) * z - 3.333_295e-1) * z * t + t;
    (base + p).copysign(x)
}

/// atan2(y, x) in (−π, π] for finite arguments (the angle of (x, y), as libm's for every input
/// but infinite ones), within 2.5e-7 relatively: the octant by comparisons, then [`atan`] of a
/// ratio in [0, 1].
#[inline]
pub fn atan2(y: f32, x: f32) -> f32 {
    let (ax, ay) = (x.abs(), y.abs());
    let swap = ay > ax;
    let (num, den) = if swap { (ax, ay) } else { (ay, ax) };
    let t = if den > 0.0 { num / den } else { 0.0 };
    let a = atan(t);
    let a = if swap {
        std::f32::consts::FRAC_PI_2 - a
    } else {
        a
    };
    let a = if x.is_sign_negative() {
        std::f32::consts::PI - a
    } else {
        a
    };
    if x.is_nan() || y.is_nan() {
        f32::NAN
    } else {
        a.copysign(y)
    }
}

/// (sin x, cos x) for |x| ≤ π/4, by the minimax polynomials of Cephes' `sinf` and `cosf` on
/// that interval (Moshier 1989), by fused multiply-adds: within 1.2e-7 of the exact values
/// (measured: 7.4e-8).
#[inline]
pub fn sin_cos_octant(x: f32) -> (f32, f32) {
    let z = x * x;
    let s = (-1.951_529_6e-4f32)
        .mul_add(z, 8.332_161e-3)
        .mul_add(z, -1.666_665_5e-1);
    let s = (s * z).mul_add(x, x);
    let c = 2.443_315_7e-5f32
        .mul_add(z, -1.388_731_6e-3)
        .mul_add(z, 4.166_664_6e-2);
    let c = (c * z).mul_add(z, (-0.5f32).mul_add(z, 1.0));
    (s, c)
}

/// (sin 2πu, cos 2πu) for finite u with |u| < 2²¹: the quadrant from 4u rounded, exactly (no
/// rounding of 2πu before a range reduction), then [`sin_cos_octant`] of the remainder (within
/// 1.2e-7; measured 1.07e-7). For
/// azimuths drawn from a uniform sample.
#[inline]
pub fn sin_cos_turns(u: f32) -> (f32, f32) {
    let q = (4.0 * u).round();
    let (s, c) = sin_cos_octant((4.0 * u - q) * std::f32::consts::FRAC_PI_2);
    match (q as i32) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// tan x for |x| < π/2 (the equiangular sampler's angles): [`sin_cos_octant`] on |x| ≤ π/4,
/// and cot(π/2 − |x|) above, with π/2 split in two parts (Cody & Waite) so that the reduced
/// angle carries no rounding of π/2. Within 3e-7 relatively of tan of the given f32 while
/// |x| ≤ π/2 − 1e-3 (measured by the test); nearer the pole the result is as steep as tan
/// itself (libm's `tanf` of the same input is no closer to the intended angle).
#[inline]
pub fn tan(x: f32) -> f32 {
    const PI_2_HI: f32 = 1.570_796_4; // π/2 rounded to f32 (above π/2 by 4.37e-8)
    const PI_2_LO: f32 = -4.371_139e-8; // π/2 − PI_2_HI
    let a = x.abs();
    if a <= std::f32::consts::FRAC_PI_4 {
        let (s, c) = sin_cos_octant(x);
        return s / c;
    }
    let r = (PI_2_HI - a) + PI_2_LO;
    let (s, c) = sin_cos_octant(r);
    (c / s).copysign(x)
}

/// ln x for finite x > 0 (0 gives −∞; negative or NaN inputs give NaN). x = m·2ᵉ with
/// m in [√½, √2), then Cephes' `logf` minimax polynomial in f = m − 1 (Moshier 1989) and ln 2
/// in two parts: within 2 ulp (measured by the test). For −ln(1 − u) in free-flight sampling,
/// where 1 − u is exact for the samplers' u and f = m − 1 is exact near 1 (Sterbenz), so small
/// u keep their relative accuracy.
#[inline]
pub fn ln(x: f32) -> f32 {
    if !(x > 0.0) || x == f32::INFINITY {
        return if x == 0.0 {
            f32::NEG_INFINITY
        } else if x == f32::INFINITY {
            x
        } else {
            f32::NAN
        };
    }
    // Subnormals scaled into the normal range first.
    let (x, bias) = if x < f32::MIN_POSITIVE {
        (x * 16_777_216.0, -24)
    } else {
        (x, 0)
    };
    let bits = x.to_bits();
    let mut e = ((bits >> 23) as i32) - 126 + bias;
    // m in [0.5, 1)
    let mut m = f32::from_bits((bits & 0x007f_ffff) | 0x3f00_0000);
    if m < std::f32::consts::FRAC_1_SQRT_2 {
        e -= 1;
        m = m + m - 1.0;
    } else {
        m -= 1.0;
    }
    let f = m;
    let z = f * f;
    let e = e as f32;
    let y = (f * z).mul_add(ln_poly(f), e.mul_add(-2.121_944_4e-4, -0.5 * z));
    e.mul_add(0.693_359_4, f + y)
}

/// The Cephes `logf` polynomial P with ln(1 + f) ≈ f − f²/2 + f³·P(f) on [√½ − 1, √2 − 1]
/// (Moshier 1989), by fused multiply-adds.
#[inline]
fn ln_poly(f: f32) -> f32 {
    let p = 7.037_683_6e-2f32;
    let p = p.mul_add(f, -1.151_461e-1);
    let p = p.mul_add(f, 1.167_699_9e-1);
    let p = p.mul_add(f, -1.242_014_1e-1);
    let p = p.mul_add(f, 1.424_932_3e-1);
    let p = p.mul_add(f, -1.666_805_8e-1);
    let p = p.mul_add(f, 2.000_071_4e-1);
    let p = p.mul_add(f, -2.499_999_4e-1);
    p.mul_add(f, 3.333_333e-1)
}

/// e^x for one f32: the reduction and the Cephes `expf` polynomial of [`exp`]: within 1 ulp
/// of the exact value for normal results (measured 0.69 ulp by the test), with 2ⁿ applied as
/// two factors so that results down to the subnormals (x ≥ −103.9) and up to f32::MAX
/// (x ≤ 88.72) need no clamp; 0 below, +∞ above, NaN for NaN. Inline, no table, no call.
#[inline]
pub fn exp_f32(x: f32) -> f32 {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    if !(x > -104.0 && x < 88.73) {
        return if x > 0.0 {
            f32::INFINITY
        } else if x.is_nan() {
            x
        } else {
            0.0
        };
    }
    // n = round(x·log₂e) by adding 1.5·2²³, which leaves n in the low mantissa bits (no
    // rounding instruction or saturating conversion).
    const SHIFT: f32 = 12_582_912.0;
    let t = x.mul_add(LOG2E, SHIFT);
    let n = t - SHIFT;
    let r = n.mul_add(-LN2_HI, x);
    let r = n.mul_add(-LN2_LO, r);
    let p = 1.987_569_1e-4f32;
    let p = p.mul_add(r, 1.398_2e-3);
    let p = p.mul_add(r, 8.333_452e-3);
    let p = p.mul_add(r, 4.166_579_6e-2);
    let p = p.mul_add(r, 1.666_666_5e-1);
    let p = p.mul_add(r, 0.5);
    let y = p.mul_add(r * r, r) + 1.0;
    // 2ⁿ as 2^⌊n/2⌋·2^(n − ⌊n/2⌋): each factor a normal f32 for n in [−150, 128].
    let n = t.to_bits() as i32 - SHIFT.to_bits() as i32;
    let (a, b) = (n >> 1, n - (n >> 1));
    let two_to = |k: i32| f32::from_bits(((k + 127) as u32) << 23);
    y * two_to(a) * two_to(b)
}

/// ln(1 + x) for finite x ≥ −1 (−∞ at −1, NaN below), within 2 ulp of the exact value (measured
/// 1.47 ulp by the test) and with full relative accuracy for tiny x. On [√½ − 1, √2 − 1] the
/// polynomial of [`ln`] in x itself (no rounding of 1 + x); elsewhere u = 1 + x rounded, then
/// ln(u)·x/(u − 1), where u − 1 is exact and the quotient corrects the rounding of 1 + x
/// (Goldberg 1991, "What every computer scientist should know about floating-point arithmetic",
/// Theorem 4).
#[inline]
pub fn ln_1p(x: f32) -> f32 {
    if x > std::f32::consts::FRAC_1_SQRT_2 - 1.0 && x < std::f32::consts::SQRT_2 - 1.0 {
        let z = x * x;
        return x + (x * z).mul_add(ln_poly(x), -0.5 * z);
    }
    let u = 1.0 + x;
    if u == 1.0 {
        // |x| ≤ 2⁻²⁴: ln(1 + x) = x(1 − x/2 + …) is x to within 3e-8 relatively.
        return x;
    }
    if u == 0.0 {
        return f32::NEG_INFINITY;
    }
    ln(u) * (x / (u - 1.0))
}

/// e^x − 1 for one f32, within 1.5 ulp of the exact value (measured 1.0 ulp by the test) and
/// with full relative accuracy near 0: the Taylor series to x¹⁰/10! on |x| < ln 2 (remainder below
/// 5e-10 relatively), e^x − 1 by [`exp_f32`] outside it, where e^x − 1 loses at most a factor
/// 2 to cancellation. −1 for x below −17.4 (where eˣ < 2⁻²⁵, half an ulp of 1 − eˣ), +∞ above
/// 88.72.
#[inline]
pub fn exp_m1(x: f32) -> f32 {
    if !(x.abs() < std::f32::consts::LN_2) {
        return exp_f32(x) - 1.0;
    }
    let mut p = 1.0f32 / 3_628_800.0;
    for c in [
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
    ] {
        p = p.mul_add(x, c);
    }
    p.mul_add(x * x, x)
}

/// (1 − d)^n for d in [0, 1] and n ≥ 0 (1 for n = 0, also at d = 1): e^(n·ln(1 − d)) by
/// [`ln_1p`] and [`exp_f32`], so that d itself, not 1 − d, carries the precision: exact up to
/// huge n (10⁶ and more, the sharpest Phong lobes), where 1 − d rounds to 1 in f32. Relative
/// error within (3 + 4·|n·ln(1 − d)|) ulp of the exact value (measured: 0.28 of that bound, for
/// n from 0 to 10⁷ and d from 1e-14 to 1): the
/// logarithm's relative error grows by the size of the exponent, as any evaluation by exp and
/// ln does; where the result is above 1e-4 (|n·ln(1 − d)| < 9.3) that is 4.8e-6 at most.
#[inline]
pub fn pow_one_minus(d: f32, n: f32) -> f32 {
    // −∞ at d = 1 made finite, so that n = 0 gives e^0 = 1 rather than e^NaN.
    let l = ln_1p(-d).max(f32::MIN);
    exp_f32(n * l)
}

/// (sin x, cos x) for |x| ≤ 4096: the quadrant q = round(2x/π), the remainder x − q·π/2 with
/// π/2 in three parts (Cody & Waite; the first two have 8 and 12 significant bits, so that
/// q·P₁ and q·P₂ are exact for q < 2¹²), then [`sin_cos_octant`]. Within 1.2e-7 of sin and cos
/// of the given f32 (measured 9.3e-8 by the test). For angles computed on the hot path (the
/// spherical rectangle's), instead of libm's `sincosf`.
#[inline]
pub fn sin_cos(x: f32) -> (f32, f32) {
    const P1: f32 = 1.570_312_5;
    const P2: f32 = 4.838_705e-4;
    const P3: f32 = -4.371_139e-8;
    let q = (x * std::f32::consts::FRAC_2_PI).round();
    let r = x - q * P1 - q * P2 - q * P3;
    let (s, c) = sin_cos_octant(r);
    match (q as i32) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// e^(−σᵢ·t) for the three channels in one eight-lane [`exp`]: 1 where σᵢ = 0 (also for
/// t = ∞), 0 where σᵢ·t > 87.33 (where libm's `expf` is subnormal or 0), so that a transmittance
/// that libm makes 0 is 0 here too.
#[inline]
pub fn exp_neg_product(sigma: [f32; 3], t: f32) -> [f32; 3] {
    let x = sigma.map(|s| if s == 0.0 { 0.0 } else { -s * t });
    let e = exp(f32x8::from([x[0], x[1], x[2], 0.0, 0.0, 0.0, 0.0, 0.0])).to_array();
    std::array::from_fn(|i| if x[i] < -87.33 { 0.0 } else { e[i] })
}

/// Whether every component of `v` is finite: `Vec3::is_finite` in one four-lane test (glam's
/// tests the three components one by one, with branches; test `all_finite_is_glams_is_finite`).
#[inline(always)]
pub fn all_finite(v: glam::Vec3) -> bool {
    wide::f32x4::from([v.x, v.y, v.z, 0.0]).is_finite().all()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_finite_is_glams_is_finite() {
        let specials = [
            0.0,
            -0.0,
            1.0,
            -3.4e38,
            1e-45,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        for x in specials {
            for y in specials {
                for z in specials {
                    let v = glam::Vec3::new(x, y, z);
                    assert_eq!(all_finite(v), v.is_finite(), "{v}");
                }
            }
        }
    }

    /// Compares [`round_half_away`] with `f32::round` on the eight values from `bits` up
    /// (both signs).
    fn check_round(bits: u32) {
        let v: [f32; 8] = std::array::from_fn(|k| f32::from_bits(bits + k as u32));
        for s in [1.0f32, -1.0] {
            let v = v.map(|v| s * v);
            let got = round_half_away(f32x8::from(v)).to_array();
            for (g, v) in got.iter().zip(v) {
                assert_eq!(g.to_bits(), v.round().to_bits(), "{v}");
            }
        }
    }

    #[test]
    fn round_half_away_is_round() {
        // Every 61st float below 2²³, and every float within 64 of each half-integer below
        // 2¹² and at the binades' edges.
        for bits in (0..8_388_608f32.to_bits()).step_by(61) {
            check_round(bits);
        }
        let near = |x: f32| (x.to_bits().saturating_sub(64)..x.to_bits() + 64).step_by(8);
        for k in 0..4096 {
            near(k as f32 + 0.5).for_each(check_round);
        }
        for e in -30..23 {
            near(2f32.powi(e)).for_each(check_round);
        }
    }

    /// [`round_half_away_is_round`] for every float below 2²³ (seconds in release, the
    /// README's test command; minutes in a debug build, where it is left out).
    #[test]
    #[cfg_attr(debug_assertions, ignore = "exhaustive: run with --release")]
    fn round_half_away_is_round_everywhere() {
        for bits in (0..8_388_608f32.to_bits()).step_by(8) {
            check_round(bits);
        }
    }

    #[test]
    fn exp_is_within_two_ulp_of_libm() {
        let mut worst = 0.0f64;
        for i in 0..200_000 {
            let x0 = -87.0 + 175.0 * i as f32 / 200_000.0;
            let xs: [f32; 8] = std::array::from_fn(|k| x0 + k as f32 * 1e-4);
            let got = exp(f32x8::from(xs)).to_array();
            for (x, g) in xs.iter().zip(got) {
                let want = (*x as f64).exp();
                let ulp = (want as f32).abs() as f64 * f32::EPSILON as f64;
                worst = worst.max((g as f64 - want).abs() / ulp);
            }
        }
        assert!(worst <= 2.0, "worst error {worst} ulp");
        // Clamped, finite, at the ends.
        let e = exp(f32x8::from([-1e4, 1e4, -87.0, 88.0, 0.0, -0.0, 1.0, -1.0])).to_array();
        assert!(e.iter().all(|v| v.is_finite() && *v >= 0.0), "{e:?}");
        assert_eq!(e[4], 1.0);
    }

    /// Error of `got` against the exact `want` in ulp of the f32 nearest to `want` (the ulp of
    /// the smallest normal below it).
    fn ulps(got: f32, want: f64) -> f64 {
        let w = (want as f32).abs().max(f32::MIN_POSITIVE) as f64;
        (got as f64 - want).abs() / (w * f32::EPSILON as f64)
    }

    #[test]
    fn exp_f32_is_within_one_ulp_of_the_exact_value() {
        let mut worst = 0.0f64;
        let n = 4_000_000;
        for i in 0..=n {
            // Every normal result, −87.33 to 88.72, on a grid finer than the reduction's steps.
            let x = -87.33 + (88.72 + 87.33) * i as f32 / n as f32;
            worst = worst.max(ulps(exp_f32(x), (x as f64).exp()));
        }
        for i in 0..100_000 {
            let x = i as f32 * 1e-9 - 5e-5; // around 0, where r is the argument itself
            worst = worst.max(ulps(exp_f32(x), (x as f64).exp()));
        }
        assert!(worst <= 1.0, "worst error {worst} ulp");
        // Subnormal results: within 2 ulp of the result plus one rounding in the subnormals.
        let tiny = f32::from_bits(1) as f64;
        for i in 0..=100_000 {
            let x = -103.9 + 16.5 * i as f32 / 100_000.0;
            let want = (x as f64).exp();
            let got = exp_f32(x) as f64;
            assert!(
                (got - want).abs() <= tiny + 2.0 * want * f32::EPSILON as f64,
                "{x}: {got:e} {want:e}"
            );
        }
        assert_eq!(exp_f32(0.0), 1.0);
        assert_eq!((exp_f32(-200.0), exp_f32(f32::NEG_INFINITY)), (0.0, 0.0));
        assert_eq!(
            (exp_f32(89.0), exp_f32(f32::INFINITY)),
            (f32::INFINITY, f32::INFINITY)
        );
        assert!(exp_f32(88.72).is_finite() && exp_f32(f32::NAN).is_nan());
    }

    #[test]
    fn ln_1p_and_exp_m1_are_within_two_ulp_of_the_exact_values() {
        let (mut worst_ln, mut worst_exp) = (0.0f64, 0.0f64);
        let n = 1_000_000;
        for i in 0..=n {
            // Magnitudes 1e-30 to 1e30 of both signs (ln_1p: above −1 only), and a uniform grid
            // of (−1, 1).
            let m = (i as f32 / n as f32 * 60.0 - 30.0).exp2() * std::f32::consts::LN_10;
            let g = -1.0 + 2.0 * (i as f32 + 0.5) / (n as f32 + 1.0);
            for x in [m, -m, g] {
                if x > -1.0 {
                    worst_ln = worst_ln.max(ulps(ln_1p(x), (x as f64).ln_1p()));
                }
                if x.abs() < 80.0 {
                    worst_exp = worst_exp.max(ulps(exp_m1(x), (x as f64).exp_m1()));
                }
            }
        }
        assert!(
            worst_ln <= 2.0 && worst_exp <= 1.5,
            "ln_1p {worst_ln} ulp, exp_m1 {worst_exp} ulp"
        );
        assert_eq!((ln_1p(0.0), ln_1p(-1.0)), (0.0, f32::NEG_INFINITY));
        assert!(ln_1p(-1.5).is_nan() && ln_1p(f32::NAN).is_nan());
        assert_eq!((exp_m1(0.0), exp_m1(-30.0)), (0.0, -1.0));
        assert_eq!(exp_m1(1e-30), 1e-30);
    }

    #[test]
    fn pow_one_minus_is_exact_up_to_the_exponent_size() {
        let mut worst = 0.0f64;
        for n in [0.0f32, 0.5, 1.0, 3.0, 30.0, 1e3, 1e4, 1e5, 1e6, 1e7] {
            for i in 0..=200_000 {
                // d from 1e-14 to 1, log-spaced, and a uniform grid of [0, 1].
                let dl = 10f64.powf(-14.0 + 14.0 * i as f64 / 200_000.0) as f32;
                let du = i as f32 / 200_000.0;
                for d in [dl.min(1.0), du] {
                    let y = if n == 0.0 {
                        0.0
                    } else {
                        n as f64 * (-(d as f64)).ln_1p()
                    };
                    let want = y.exp();
                    let got = pow_one_minus(d, n);
                    if want > 1e-37 {
                        worst = worst.max(ulps(got, want) / (3.0 + 4.0 * y.abs()));
                    } else {
                        assert!(got <= 2e-37, "n {n}, d {d}: {got:e} for {want:e}");
                    }
                }
            }
        }
        assert!(
            worst <= 1.0,
            "worst error {worst} of the bound (3 + 4|n ln(1 − d)|) ulp"
        );
        assert_eq!(
            (pow_one_minus(1.0, 0.0), pow_one_minus(1.0, 2.0)),
            (1.0, 0.0)
        );
        assert_eq!(
            (pow_one_minus(0.0, 1e6), pow_one_minus(0.3, 0.0)),
            (1.0, 1.0)
        );
        // The sharpest lobes: 1 − d rounds to 1 in f32, the power does not.
        let (d, n) = (1e-9f32, 1e6f32);
        let want = (n as f64 * -(d as f64)).exp();
        assert!(((pow_one_minus(d, n) as f64) / want - 1.0).abs() < 1e-6);
    }

    #[test]
    fn sin_cos_is_within_1e7_of_the_exact_values() {
        let mut worst = 0.0f64;
        let mut check = |x: f32| {
            let (s, c) = sin_cos(x);
            let (ws, wc) = (x as f64).sin_cos();
            worst = worst.max((s as f64 - ws).abs()).max((c as f64 - wc).abs());
        };
        let n = 1 << 22;
        for i in -n..=n {
            // [−4π, 4π] densely (the spherical rectangle's angles lie in [0, 4π]), then the
            // whole domain |x| ≤ 4096 more coarsely.
            check(4.0 * std::f32::consts::PI * i as f32 / n as f32);
            check(4096.0 * i as f32 / n as f32);
        }
        assert!(worst <= 1.2e-7, "worst error {worst:e}");
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sin_cos(std::f32::consts::PI).1, -1.0);
    }

    #[test]
    fn tan_is_within_3e7_of_the_exact_value_away_from_the_pole() {
        let mut worst = 0.0f64;
        let n = 1 << 21;
        let edge = std::f32::consts::FRAC_PI_2 - 1e-3;
        for i in -n..=n {
            let x = edge * i as f32 / n as f32;
            let want = (x as f64).tan();
            let err = (tan(x) as f64 - want).abs();
            worst = worst.max(if want == 0.0 { err } else { err / want.abs() });
        }
        assert!(worst <= 3e-7, "worst relative error {worst:e}");
        // Nearer the pole: large, finite, of the right sign, increasing.
        let near = std::f32::consts::FRAC_PI_2 - 1e-6;
        assert!(tan(near) > 1e5 && tan(near).is_finite() && tan(-near) == -tan(near));
        assert!(tan(near) > tan(near - 1e-6));
        assert_eq!(tan(0.0), 0.0);
    }

    #[test]
    fn ln_is_within_two_ulp_of_the_exact_value() {
        let mut worst = 0.0f64;
        let mut check = |x: f32| {
            let want = (x as f64).ln();
            let got = ln(x) as f64;
            let ulp = ((want as f32).abs().max(f32::MIN_POSITIVE) as f64) * f32::EPSILON as f64;
            worst = worst.max((got - want).abs() / ulp);
        };
        for i in 0..1_000_000 {
            // 1 − u for u on the samplers' grid, then magnitudes from 1e-30 to 1e30.
            check(1.0 - i as f32 / 16_777_216.0);
            check(1.0 - (i as f32 + 0.5) / 1_000_000.0);
            check((i as f32 / 1_000_000.0 * 60.0 - 30.0).exp2() * std::f32::consts::LN_10);
        }
        check(f32::MIN_POSITIVE / 8.0);
        assert!(worst <= 2.0, "worst error {worst} ulp");
        assert_eq!(ln(1.0), 0.0);
        assert_eq!(ln(0.0), f32::NEG_INFINITY);
        assert_eq!(ln(f32::INFINITY), f32::INFINITY);
        assert!(ln(-1.0).is_nan() && ln(f32::NAN).is_nan());
        // −ln(1 − u) keeps its relative accuracy for the smallest u of the grid.
        let u = 1.0 / 16_777_216.0f32;
        assert!(((-ln(1.0 - u)) as f64 / u as f64 - 1.0).abs() < 1e-6);
    }

    #[test]
    fn exp_neg_product_is_libm_transmittance_to_two_ulp() {
        for (sigma, t) in [
            ([0.1f32, 0.15, 0.22], 3.7f32),
            ([0.0, 2.0, 1e4], 0.5),
            ([0.0, 0.0, 0.0], f32::INFINITY),
            ([1.0, 50.0, 100.0], 1.0),
            ([1e-3, 1e-4, 1e-5], 1e3),
        ] {
            let got = exp_neg_product(sigma, t);
            for i in 0..3 {
                let want = if sigma[i] == 0.0 {
                    1.0
                } else {
                    (-sigma[i] * t).exp()
                };
                let tol = 2.0 * want * f32::EPSILON + if want < 1e-37 { 1e-37 } else { 0.0 };
                assert!((got[i] - want).abs() <= tol, "{sigma:?} {t}: {got:?}");
            }
        }
        assert_eq!(
            exp_neg_product([0.0, 1.0, 1e4], f32::INFINITY),
            [1.0, 0.0, 0.0]
        );
    }

    #[test]
    fn acos4_is_acos_bit_for_bit() {
        let mut xs = vec![0.0f32, -0.0, 0.5, -0.5, 1.0, -1.0, 1e-40, -1e-40];
        xs.extend([
            0.5f32.next_up(),
            0.5f32.next_down(),
            1.0f32.next_down(),
            (-1.0f32).next_up(),
        ]);
        xs.extend((0..40_000).map(|i| -1.0 + 2.0 * (i as f32 + 0.37) / 40_000.0));
        for c in xs.chunks(4) {
            let mut v = [0.25f32; 4];
            v[..c.len()].copy_from_slice(c);
            let got = acos4(Vec4::from_array(v)).to_array();
            for (g, x) in got.iter().zip(v) {
                assert_eq!(g.to_bits(), acos(x).to_bits(), "{x}");
            }
        }
    }

    #[test]
    fn acos_is_within_a_few_1e7_of_the_exact_value() {
        let (mut worst_abs, mut worst_rel) = (0.0f64, 0.0f64);
        let n = 1 << 21;
        for i in 0..=n {
            let x = -1.0 + 2.0 * i as f32 / n as f32;
            // And points crowding the ends, where acos is steep.
            for x in [
                x,
                1.0 - (i as f32 + 1.0) * 1e-9,
                -1.0 + (i as f32 + 1.0) * 1e-9,
            ] {
                let want = (x as f64).acos();
                let err = (acos(x) as f64 - want).abs();
                worst_abs = worst_abs.max(err);
                if want > 0.0 {
                    worst_rel = worst_rel.max(err / want);
                }
            }
        }
        assert!(
            worst_abs <= 3.2e-7 && worst_rel <= 2e-7,
            "abs {worst_abs:e}, rel {worst_rel:e}"
        );
        assert_eq!(
            (acos(1.0), acos(-1.0), acos(0.0)),
            (0.0, std::f32::consts::PI, std::f32::consts::FRAC_PI_2)
        );
        assert!(acos(1.0 + 1e-6).is_nan() && acos(-1.5).is_nan() && acos(f32::NAN).is_nan());
    }

    #[test]
    fn atan_and_atan2_are_within_a_few_1e7_of_the_exact_values() {
        let mut worst = 0.0f64;
        let mut rel = |got: f32, want: f64| {
            if want != 0.0 {
                worst = worst.max((got as f64 - want).abs() / want.abs());
            } else {
                assert_eq!(got, 0.0);
            }
        };
        for i in -200_000..=200_000 {
            // Magnitudes from 1e-12 to 1e12, both signs.
            let x = (i as f32 / 200_000.0 * 12.0 * std::f32::consts::LN_10).exp()
                * if i % 2 == 0 { 1.0 } else { -1.0 };
            rel(atan(x), (x as f64).atan());
        }
        let worst_atan = worst;
        worst = 0.0;
        let mut rel = |got: f32, want: f64| {
            worst = worst.max((got as f64 - want).abs() / want.abs().max(1e-30))
        };
        for i in 0..400_000 {
            let phi = -std::f64::consts::PI + std::f64::consts::TAU * (i as f64 + 0.5) / 400_000.0;
            for r in [1e-20f32, 1e-3, 1.0, 7.5e3, 1e20] {
                let (x, y) = ((phi.cos() as f32) * r, (phi.sin() as f32) * r);
                rel(atan2(y, x), (y as f64).atan2(x as f64));
            }
        }
        assert!(
            worst_atan <= 2e-7 && worst <= 2.5e-7,
            "atan {worst_atan:e}, atan2 {worst:e}"
        );
        // libm's conventions on the axes and at the origin.
        for (y, x) in [
            (0.0f32, 1.0f32),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (0.0, 0.0),
            (-0.0, -0.0),
            (0.0, -0.0),
        ] {
            assert_eq!(atan2(y, x), y.atan2(x), "atan2({y}, {x})");
        }
        assert!(
            atan(f32::NAN).is_nan()
                && atan2(f32::NAN, 1.0).is_nan()
                && atan2(1.0, f32::NAN).is_nan()
        );
        assert_eq!(atan(f32::INFINITY), std::f32::consts::FRAC_PI_2);
    }

    #[test]
    fn sin_cos_are_within_1e7_of_the_exact_values() {
        let mut worst = 0.0f64;
        let n = 1 << 20;
        for i in -n..=n {
            let x = std::f32::consts::FRAC_PI_4 * i as f32 / n as f32;
            let (s, c) = sin_cos_octant(x);
            let (ws, wc) = (x as f64).sin_cos();
            worst = worst.max((s as f64 - ws).abs()).max((c as f64 - wc).abs());
        }
        assert!(worst <= 1.2e-7, "octant {worst:e}");
        let mut worst = 0.0f64;
        for i in 0..=4 * n {
            for u in [
                i as f32 / (4 * n) as f32,
                -(i as f32) / (4 * n) as f32 + 0.3,
                1e3 + i as f32 / n as f32,
            ] {
                let (s, c) = sin_cos_turns(u);
                let (ws, wc) = (std::f64::consts::TAU * u as f64).sin_cos();
                worst = worst.max((s as f64 - ws).abs()).max((c as f64 - wc).abs());
            }
        }
        assert!(worst <= 1.2e-7, "turns {worst:e}");
        assert_eq!(sin_cos_turns(0.0), (0.0, 1.0));
        assert_eq!(sin_cos_turns(0.25), (1.0, -0.0));
        assert_eq!(sin_cos_turns(0.5).1, -1.0);
    }
}
