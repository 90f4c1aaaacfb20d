//! `mitchell`: the Mitchell–Netravali cubic filter (Mitchell & Netravali 1988, eq. 8), radius 2,
//! as Mitsuba 3's `mitchell`.
//!
//! | parameter | type  | default | meaning |
//! |-----------|-------|---------|---------|
//! | `B`       | float | 1/3     | the paper's B |
//! | `C`       | float | 1/3     | the paper's C |
//!
//! With B + 2C = 1 (the default, and Catmull–Rom) the filter's integer translates sum to 1. Its
//! negative lobes (1 < |x| < 2) are kept, as in Mitsuba: each pixel divides by its total weight.

use crate::film::Rfilter;
use luz_core::props::{Props, Result};

pub fn create(props: &mut Props) -> Result<Rfilter> {
    let b = props.float("B", 1.0 / 3.0)?;
    let c = props.float("C", 1.0 / 3.0)?;
    for (name, v) in [("B", b), ("C", c)] {
        if !v.is_finite() {
            return Err(props.error(name, format!("must be finite, got {v}")));
        }
    }
    Ok(Rfilter::Mitchell { b, c })
}

/// The Mitchell–Netravali kernel k(x) for parameters (B, C), zero for |x| ≥ 2.
pub fn eval(b: f32, c: f32, x: f32) -> f32 {
    let x = x.abs();
    let (x2, x3) = (x * x, x * x * x);
    let v = if x < 1.0 {
        (12.0 - 9.0 * b - 6.0 * c) * x3 + (-18.0 + 12.0 * b + 6.0 * c) * x2 + (6.0 - 2.0 * b)
    } else if x < 2.0 {
        (-b - 6.0 * c) * x3
            + (6.0 * b + 30.0 * c) * x2
            + (-12.0 * b - 48.0 * c) * x
            + (8.0 * b + 24.0 * c)
    } else {
        0.0
    };
    v * (1.0 / 6.0)
}

/// [`eval`] on eight lanes, with the same arithmetic lane by lane (the same bits).
pub fn eval8(b: f32, c: f32, x: wide::f32x8) -> wide::f32x8 {
    use wide::f32x8;
    let x = x.abs();
    let (x2, x3) = (x * x, x * x * x);
    let near = f32x8::splat(12.0 - 9.0 * b - 6.0 * c) * x3
        + f32x8::splat(-18.0 + 12.0 * b + 6.0 * c) * x2
        + f32x8::splat(6.0 - 2.0 * b);
    let far = f32x8::splat(-b - 6.0 * c) * x3
        + f32x8::splat(6.0 * b + 30.0 * c) * x2
        + f32x8::splat(-12.0 * b - 48.0 * c) * x
        + f32x8::splat(8.0 * b + 24.0 * c);
    let v = x
        .simd_lt(f32x8::splat(1.0))
        .select(near, x.simd_lt(f32x8::splat(2.0)).select(far, f32x8::splat(0.0)));
    v * f32x8::splat(1.0 / 6.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mitchell_netravali_values() {
        let (b, c) = (1.0 / 3.0, 1.0 / 3.0);
        // k(0) = (6 − 2B)/6 = 8/9 and k(1) = (12 − 9B − 6C − 18 + 12B + 6C + 6 − 2B)/6 = B/6.
        assert!((eval(b, c, 0.0) - 8.0 / 9.0).abs() < 1e-6);
        assert!((eval(b, c, 1.0) - 1.0 / 18.0).abs() < 1e-6);
        assert!((eval(b, c, -1.0) - 1.0 / 18.0).abs() < 1e-6);
        let outer = |x: f64| {
            let (b, c) = (1.0 / 3.0, 1.0 / 3.0);
            ((-b - 6.0 * c) * x * x * x
                + (6.0 * b + 30.0 * c) * x * x
                + (-12.0 * b - 48.0 * c) * x
                + (8.0 * b + 24.0 * c))
                / 6.0
        };
        assert!((eval(b, c, 1.5) as f64 - outer(1.5)).abs() < 1e-6);
        assert!(eval(b, c, 1.5) < 0.0, "the negative lobe");
        assert_eq!(eval(b, c, 2.0), 0.0);
        assert_eq!(eval(b, c, 7.0), 0.0);
        // Continuity at |x| = 1 and 2.
        assert!((eval(b, c, 1.0 - 1e-4) - eval(b, c, 1.0 + 1e-4)).abs() < 1e-3);
        assert!(eval(b, c, 2.0 - 1e-4).abs() < 1e-6);
    }

    #[test]
    fn matches_mitsuba() {
        // Mitsuba 3.9.1: mi.load_dict({'type': 'mitchell', …}).eval(x) at these x.
        let xs = [0.0f32, 0.3, 0.75, 1.0, 1.3, 1.75, 2.2, 2.8];
        let cases: [((f32, f32), [f32; 8]); 2] = [
            (
                (1.0 / 3.0, 1.0 / 3.0),
                [
                    0.888889, 0.740389, 0.2560764, 0.0555556, -0.0299445, -0.0147567, 0.0, 0.0,
                ],
            ),
            (
                (0.2, 0.4),
                [
                    0.9333333, 0.7704333, 0.2442707, 0.0333332, -0.047367, -0.0182295, 0.0, 0.0,
                ],
            ),
        ];
        for ((b, c), expected) in cases {
            for (x, e) in xs.iter().zip(expected) {
                assert!((eval(b, c, *x) - e).abs() < 2e-6, "B={b} C={c} x={x}");
            }
        }
    }

    #[test]
    fn integer_translates_sum_to_one_when_b_plus_2c_is_one() {
        for (b, c) in [(1.0f32 / 3.0, 1.0f32 / 3.0), (0.0, 0.5), (1.0, 0.0)] {
            for t in [0.0f32, 0.1, 0.37, 0.5, 0.9] {
                let s: f32 = (-3..=3).map(|k| eval(b, c, t + k as f32)).sum();
                assert!((s - 1.0).abs() < 1e-5, "B={b} C={c} t={t}: {s}");
            }
        }
    }

    #[test]
    fn the_kernel_integrates_to_one() {
        let n = 40_000;
        let h = 4.0 / n as f64;
        let s: f64 = (0..n)
            .map(|i| eval(1.0 / 3.0, 1.0 / 3.0, (-2.0 + (i as f64 + 0.5) * h) as f32) as f64 * h)
            .sum();
        assert!((s - 1.0).abs() < 1e-5, "{s}");
    }
}
