//! `lanczos`: the Lanczos-windowed sinc, sinc(x)·sinc(x/a) with a = `lobes`, radius a, as
//! Mitsuba 3's `lanczos`.
//!
//! | parameter | type    | default | meaning |
//! |-----------|---------|---------|---------|
//! | `lobes`   | integer | 3       | lobes a (1…6): the filter radius in pixels |
//!
//! Its negative lobes are kept, as in Mitsuba: each pixel divides by its total weight.

use crate::film::Rfilter;
use luz_core::props::{Props, Result};

pub fn create(props: &mut Props) -> Result<Rfilter> {
    let lobes = props.int("lobes", 3)?;
    if !(1..=6).contains(&lobes) {
        return Err(props.error(
            "lobes",
            format!("gives a filter radius of {lobes} pixels; it must be 1…6"),
        ));
    }
    Ok(Rfilter::Lanczos {
        lobes: lobes as u32,
    })
}

/// sin(πx)·sin(πx/a) / (πx·πx/a) for |x| ≤ a, 1 near 0, 0 beyond a.
pub fn eval(a: f32, x: f32) -> f32 {
    let x = x.abs();
    if x < f32::EPSILON {
        return 1.0;
    }
    if x > a {
        return 0.0;
    }
    let x1 = std::f32::consts::PI * x;
    let x2 = x1 / a;
    (x1.sin() * x2.sin()) / (x1 * x2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanczos_values() {
        let sinc = |x: f64| (std::f64::consts::PI * x).sin() / (std::f64::consts::PI * x);
        for &x in &[0.25f64, 0.5, 1.2, 1.5, 2.5, 2.9] {
            let expected = sinc(x) * sinc(x / 3.0);
            assert!((eval(3.0, x as f32) as f64 - expected).abs() < 1e-6, "{x}");
            assert!((eval(3.0, -x as f32) as f64 - expected).abs() < 1e-6, "{x}");
        }
        assert_eq!(eval(3.0, 0.0), 1.0);
        assert!(eval(3.0, 1.0).abs() < 1e-6 && eval(3.0, 2.0).abs() < 1e-6);
        assert!(eval(3.0, 1.5) < 0.0, "the first negative lobe");
        assert_eq!(eval(3.0, 3.5), 0.0);
        assert_eq!(eval(2.0, 2.5), 0.0);
        assert!(eval(2.0, 1e-9).is_finite());
        // Mitsuba 3.9.1's lanczos.eval(x), lobes 3 and 2.
        let xs = [0.3f32, 0.75, 1.3, 1.75, 2.2, 2.8];
        let three = [
            0.8443431f32,
            0.2701898,
            -0.1423301,
            -0.0677913,
            0.0274327,
            0.0047381,
        ];
        let two = [0.8269746f32, 0.2353467, -0.0864335, -0.0179052, 0.0, 0.0];
        for (i, &x) in xs.iter().enumerate() {
            assert!((eval(3.0, x) - three[i]).abs() < 2e-6, "{x}");
            assert!((eval(2.0, x) - two[i]).abs() < 2e-6, "{x}");
        }
    }
}
