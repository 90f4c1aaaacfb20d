//! Random numbers: PCG32 streams (O'Neill 2014), the generator Mitsuba's `independent` sampler uses.

use rand::Rng;
use rand_pcg::Pcg32;

/// Uniform samples in [0, 1) from one PCG32 stream.
pub struct Sampler {
    rng: Pcg32,
}

impl Sampler {
    /// A stream determined by `(seed, stream)` alone, so that a pixel's samples do not depend on
    /// which thread renders it.
    pub fn new(seed: u64, stream: u64) -> Self {
        Sampler {
            rng: Pcg32::new(mix64(seed), mix64(stream ^ 0x9e37_79b9_7f4a_7c15)),
        }
    }
    pub fn next_1d(&mut self) -> f32 {
        // 24 random mantissa bits: every value is exactly representable and < 1.
        (self.rng.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }
    pub fn next_2d(&mut self) -> glam::Vec2 {
        let x = self.next_1d();
        glam::Vec2::new(x, self.next_1d())
    }
}

/// SplitMix64's finalizer: decorrelates nearby seeds and stream ids.
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: Vec<f32> = (0..4)
            .map({
                let mut s = Sampler::new(1, 7);
                move |_| s.next_1d()
            })
            .collect();
        let b: Vec<f32> = (0..4)
            .map({
                let mut s = Sampler::new(1, 7);
                move |_| s.next_1d()
            })
            .collect();
        let c: Vec<f32> = (0..4)
            .map({
                let mut s = Sampler::new(1, 8);
                move |_| s.next_1d()
            })
            .collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert!(a.iter().all(|&x| (0.0..1.0).contains(&x)));
    }

    #[test]
    fn mean_is_one_half() {
        let mut s = Sampler::new(3, 0);
        let n = 100_000;
        let mean: f64 = (0..n).map(|_| s.next_1d() as f64).sum::<f64>() / n as f64;
        // Standard error 1/sqrt(12 n) ≈ 9e-4: 5 sigma.
        assert!((mean - 0.5).abs() < 4.6e-3, "{mean}");
    }
}
