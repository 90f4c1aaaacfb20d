//! Random numbers: PCG32 streams (O'Neill 2014), the generator Mitsuba's `independent` sampler
//! uses, and the stratified sample sets of Mitsuba 3's other samplers (`stratified`,
//! `multijitter`, `orthogonal`, `ldsampler`), which draw their jitter from the same streams.

use rand::Rng;
use rand_pcg::Pcg32;

/// Uniform samples in [0, 1) from one PCG32 stream, or, for the stratified samplers, one sample
/// of a pixel's stratified sample set (see [`Pattern`]).
pub struct Sampler {
    rng: Pcg32,
    set: Option<SetState>,
}

impl Sampler {
    /// A stream determined by `(seed, stream)` alone, so that a pixel's samples do not depend on
    /// which thread renders it.
    pub fn new(seed: u64, stream: u64) -> Self {
        Sampler {
            rng: Pcg32::new(mix64(seed), mix64(stream ^ 0x9e37_79b9_7f4a_7c15)),
            set: None,
        }
    }

    /// Sample `k` of pixel `pixel` when the pixel's samples form sets of `pattern.count()`
    /// stratified samples: sample `k` is element `k mod count` of set number `k / count`, each set
    /// stratified on its own with permutations seeded by `(seed, pixel, set)`. Jitter comes from
    /// the PCG32 stream `(seed, stream)`, as for [`Sampler::new`]. Any prefix of a set is an
    /// unbiased sample (the permutations are random), so a render may stop anywhere.
    pub fn in_pattern(seed: u64, stream: u64, pattern: &Pattern, pixel: u64, k: u32) -> Self {
        let epoch = k / pattern.count;
        let index = k % pattern.count;
        let set_seed = mix64(
            mix64(seed ^ 0x5851_f42d_4c95_7f2d)
                ^ pixel.wrapping_mul(0x9e37_79b9_7f4a_7c15)
                ^ ((epoch as u64) << 40 | 0x2545_f491),
        );
        let mut s = Sampler::new(seed, stream);
        s.set = Some(SetState {
            pattern: *pattern,
            index,
            seed: set_seed,
            dim: 0,
        });
        s
    }

    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        if let Some(set) = &mut self.set {
            return set.next_1d(&mut self.rng);
        }
        uniform(&mut self.rng)
    }

    #[inline]
    pub fn next_2d(&mut self) -> glam::Vec2 {
        if let Some(set) = &mut self.set {
            return set.next_2d(&mut self.rng);
        }
        let x = uniform(&mut self.rng);
        glam::Vec2::new(x, uniform(&mut self.rng))
    }
}

#[inline(always)]
fn uniform(rng: &mut Pcg32) -> f32 {
    // 24 random mantissa bits: every value is exactly representable and < 1.
    (rng.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// SplitMix64's finalizer: decorrelates nearby seeds and stream ids.
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Which of Mitsuba 3's sample generators a `<sampler>` names, with its parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Stratification {
    /// `independent`: every dimension of every sample independent.
    #[default]
    Independent,
    /// `stratified`: a √N×√N grid in every 2D dimension, N strata in every 1D one.
    Stratified { jitter: bool },
    /// `multijitter`: correlated multi-jittered sets (Kensler 2013) in every 2D dimension.
    Multijitter { jitter: bool },
    /// `orthogonal`: orthogonal-array Latin hypercubes (Jarosz et al. 2019): Bose's
    /// construction for strength 2, Bush's otherwise.
    Orthogonal { strength: u32, jitter: bool },
    /// `ldsampler`: a scrambled (0,2)-sequence (van der Corput × Sobol) per 2D dimension, the
    /// sample order shuffled per dimension (Kollig & Keller 2002).
    LowDiscrepancy,
}

/// Largest sample set a pattern is built over; more samples form further sets.
pub const MAX_SET: u32 = 1 << 24;

impl Stratification {
    /// Mitsuba 3.9's rounding of a sample count for this sampler (`set_sample_count`):
    /// `stratified` to the next square, `multijitter` to ⌈n/⌊√n⌋⌉·⌊√n⌋, `orthogonal` to the
    /// square of the next prime (at least 2), `ldsampler` to the next power of 4 (at least 4).
    pub fn round_count(self, n: u32) -> u32 {
        let n = n.max(1) as u64;
        let r = match self {
            Stratification::Independent => n,
            Stratification::Stratified { .. } => {
                let r = ceil_sqrt(n);
                r * r
            }
            Stratification::Multijitter { .. } => {
                let (m, k) = multijitter_grid(n);
                m * k
            }
            Stratification::Orthogonal { .. } => {
                let p = orthogonal_prime(n);
                p * p
            }
            Stratification::LowDiscrepancy => {
                let mut res = 2u64;
                while res * res < n {
                    res = (res + 1).next_power_of_two();
                }
                res * res
            }
        };
        r.min(u32::MAX as u64) as u32
    }
}

fn ceil_sqrt(n: u64) -> u64 {
    let mut r = (n as f64).sqrt() as u64;
    while r * r < n {
        r += 1;
    }
    while r > 1 && (r - 1) * (r - 1) >= n {
        r -= 1;
    }
    r.max(1)
}

fn floor_sqrt(n: u64) -> u64 {
    let mut r = (n as f64).sqrt() as u64;
    while r * r > n {
        r -= 1;
    }
    while (r + 1) * (r + 1) <= n {
        r += 1;
    }
    r
}

/// Mitsuba's multijitter grid for `n` samples: (columns, rows) = (⌈n/⌊√n⌋⌉, ⌊√n⌋).
fn multijitter_grid(n: u64) -> (u64, u64) {
    let rows = floor_sqrt(n).max(1);
    (n.div_ceil(rows), rows)
}

fn is_prime(x: u64) -> bool {
    x >= 2
        && (2..)
            .take_while(|i| i * i <= x)
            .all(|i| !x.is_multiple_of(i))
}

/// The smallest prime p ≥ 2 with p² ≥ n (Mitsuba's `orthogonal` resolution).
fn orthogonal_prime(n: u64) -> u64 {
    let mut p = 2;
    while p * p < n || !is_prime(p) {
        p += 1;
    }
    p
}

/// The stratified set a render draws each pixel's samples from: a [`Stratification`] and the set
/// size `count` it is built over (the sampler's rounding of the planned sample count).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pattern {
    kind: Stratification,
    count: u32,
    /// stratified: grid resolution; multijitter: columns; orthogonal: the prime.
    a: u32,
    /// multijitter: rows; orthogonal: strength.
    b: u32,
}

impl Pattern {
    /// The pattern of `kind` for `planned` samples per pixel (capped at [`MAX_SET`], and for
    /// Bush orthogonal arrays so that p^strength fits 32 bits), or `None` for `independent`.
    pub fn new(kind: Stratification, planned: u32) -> Option<Pattern> {
        let planned = planned.clamp(1, MAX_SET);
        let count = kind.round_count(planned);
        let (a, b) = match kind {
            Stratification::Independent => return None,
            Stratification::Stratified { .. } => {
                let r = ceil_sqrt(count as u64) as u32;
                (r, r)
            }
            Stratification::Multijitter { .. } => {
                let (m, n) = multijitter_grid(planned as u64);
                (m as u32, n as u32)
            }
            Stratification::Orthogonal { strength, .. } => {
                let mut p = orthogonal_prime(planned as u64);
                if strength > 2 {
                    // Bush arrays index p^strength rows.
                    while p > 2 && (p as u128).pow(strength) > u32::MAX as u128 {
                        p -= 1;
                        while !is_prime(p) {
                            p -= 1;
                        }
                    }
                }
                (p as u32, strength)
            }
            Stratification::LowDiscrepancy => (0, 0),
        };
        let count = match kind {
            Stratification::Orthogonal { .. } => a * a,
            _ => count,
        };
        Some(Pattern { kind, count, a, b })
    }

    /// The number of samples in one set.
    pub fn count(&self) -> u32 {
        self.count
    }

    pub fn kind(&self) -> Stratification {
        self.kind
    }
}

/// One sample's position in its set, and how many dimensions it has used.
#[derive(Clone, Copy, Debug)]
struct SetState {
    pattern: Pattern,
    index: u32,
    seed: u64,
    dim: u32,
}

const ONE_MINUS_EPS: f32 = 1.0 - 1.0 / 16_777_216.0;

/// (stratum + jitter) / strata, in double precision (a stratum index of 2^24 leaves no float
/// bits for the jitter) and kept below 1 (the rounding to float may reach it).
#[inline]
fn cell(stratum: u32, jitter: f32, strata: u32) -> f32 {
    (((stratum as f64 + jitter as f64) / strata as f64) as f32).min(ONE_MINUS_EPS)
}

impl SetState {
    /// A 32-bit seed for dimension `dim` and purpose `salt`.
    #[inline]
    fn hash(&self, dim: u32, salt: u32) -> u32 {
        (mix64(self.seed ^ ((dim as u64) << 32 | salt as u64)) >> 16) as u32
    }

    fn jitter(&self, rng: &mut Pcg32, on: bool) -> f32 {
        if on { uniform(rng) } else { 0.5 }
    }

    #[inline(never)]
    fn next_1d(&mut self, rng: &mut Pcg32) -> f32 {
        let d = self.dim;
        let n = self.pattern.count;
        match self.pattern.kind {
            Stratification::Independent => uniform(rng),
            Stratification::Stratified { jitter } | Stratification::Multijitter { jitter } => {
                self.dim += 1;
                let p = permute(self.index, n, self.hash(d, 1));
                cell(p, self.jitter(rng, jitter), n)
            }
            Stratification::Orthogonal { jitter, .. } => {
                self.dim += 1;
                self.orthogonal(d, rng, jitter)
            }
            Stratification::LowDiscrepancy => {
                self.dim += 1;
                let i = permute(self.index, n, self.hash(d, 1));
                let scramble = self.hash(u32::MAX, 2);
                bits_to_unit(i.reverse_bits() ^ scramble)
            }
        }
    }

    #[inline(never)]
    fn next_2d(&mut self, rng: &mut Pcg32) -> glam::Vec2 {
        let d = self.dim;
        let n = self.pattern.count;
        match self.pattern.kind {
            Stratification::Independent => {
                let x = uniform(rng);
                glam::Vec2::new(x, uniform(rng))
            }
            Stratification::Stratified { jitter } => {
                self.dim += 1;
                let r = self.pattern.a;
                let p = permute(self.index, n, self.hash(d, 1));
                let (x, y) = (p % r, p / r);
                let jx = self.jitter(rng, jitter);
                let jy = self.jitter(rng, jitter);
                glam::Vec2::new(cell(x, jx, r), cell(y, jy, r))
            }
            Stratification::Multijitter { jitter } => {
                // Kensler 2013, §3 (correlated multi-jittering): cell (x, y) of an m×n grid, and
                // inside it the sub-cell given by permutations of the column and row indices
                // that every sample of the same column (row) shares.
                self.dim += 1;
                let (m, rows) = (self.pattern.a, self.pattern.b);
                let s = permute(self.index, n, self.hash(d, 1));
                let (x, y) = (s % m, s / m);
                let sx = permute(x, m, self.hash(d, 2));
                let sy = permute(y, rows, self.hash(d, 3));
                let jx = self.jitter(rng, jitter);
                let jy = self.jitter(rng, jitter);
                glam::Vec2::new(cell(x * rows + sy, jx, n), cell(y * m + sx, jy, n))
            }
            Stratification::Orthogonal { jitter, .. } => {
                // Two consecutive columns of the orthogonal array, as Mitsuba.
                self.dim += 2;
                let u = self.orthogonal(d, rng, jitter);
                glam::Vec2::new(u, self.orthogonal(d + 1, rng, jitter))
            }
            Stratification::LowDiscrepancy => {
                // The first 4^k points of (van der Corput, Sobol dimension 2) form a
                // (0, 2k, 2)-net in base 2; XOR (random digit) scrambling keeps that.
                self.dim += 1;
                let i = permute(self.index, n, self.hash(d, 1));
                let sx = self.hash(u32::MAX, 3);
                let sy = self.hash(u32::MAX, 4);
                glam::Vec2::new(
                    bits_to_unit(i.reverse_bits() ^ sx),
                    bits_to_unit(sobol2(i) ^ sy),
                )
            }
        }
    }

    /// Column `j` of an orthogonal-array-based Latin hypercube for this sample (Jarosz et al.
    /// 2019, §4–5): the sample is row `permute(index)` of the array (the same row in every
    /// column); the column's symbol picks the coarse stratum and a partner column the sub-stratum,
    /// so each column alone is stratified into p² (Bose) or p^t (Bush) intervals.
    fn orthogonal(&self, j: u32, rng: &mut Pcg32, jitter: bool) -> f32 {
        let p = self.pattern.a;
        let strength = self.pattern.b;
        let row_seed = self.hash(u32::MAX, 5);
        if strength == 2 {
            // Bose's OA(p², p + 1, p, 2): columns a0, a1 and a0 + c·a1 (mod p).
            let i = permute(self.index, p * p, row_seed);
            let (a0, a1) = ((i / p) as u64, (i % p) as u64);
            let col = |c: u32| -> u32 {
                match c {
                    0 => a0 as u32,
                    1 => a1 as u32,
                    _ => ((a0 + ((c - 1) as u64 % p as u64) * a1) % p as u64) as u32,
                }
            };
            let partner = if j == 0 {
                1
            } else if j == 1 {
                0
            } else if j % 2 == 1 {
                j - 1
            } else {
                j + 1
            };
            let stratum = permute(col(j), p, self.hash(j, 6));
            let sub = permute(col(partner), p, self.hash(j, 7));
            // (stratum + (sub + jitter) / p) / p = (stratum·p + sub + jitter) / p².
            cell(stratum * p + sub, self.jitter(rng, jitter), p * p)
        } else {
            // Bush's OA(p^t, p, p, t): row i's base-p digits are the coefficients of a
            // polynomial of degree < t, evaluated at the column index (mod p).
            let big = p.pow(strength);
            let i = permute(self.index, big, row_seed);
            let x = (j % p) as u64;
            let mut phi = 0u64;
            let mut rest = i;
            let mut digits = [0u64; 32];
            for digit in digits.iter_mut().take(strength as usize) {
                *digit = (rest % p) as u64;
                rest /= p;
            }
            for l in (0..strength as usize).rev() {
                phi = (phi * x + digits[l]) % p as u64;
            }
            let stm = big / p;
            let stratum = permute(phi as u32, p, self.hash(j, 6));
            let sub = permute((i / p) % stm, stm, self.hash(j, 7));
            cell(stratum * stm + sub, self.jitter(rng, jitter), big)
        }
    }
}

/// The top 24 bits of `bits` as a number in [0, 1).
#[inline]
fn bits_to_unit(bits: u32) -> f32 {
    (bits >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// Sobol's second dimension as a 32-bit fraction: the generator matrix is Pascal's triangle
/// mod 2, built column by column as v ← v ⊕ (v ≫ 1) (Kollig & Keller 2002, §3).
pub fn sobol2(mut i: u32) -> u32 {
    let mut v = 1u32 << 31;
    let mut r = 0u32;
    while i != 0 {
        if i & 1 != 0 {
            r ^= v;
        }
        i >>= 1;
        v ^= v >> 1;
    }
    r
}

/// A pseudo-random permutation of [0, l), selected by `p` (Kensler 2013, §3, "permute"): an
/// invertible hash on the smallest power-of-two range containing l, cycle-walked back into
/// [0, l), then rotated by p. `i` must be below `l`.
pub fn permute(mut i: u32, l: u32, p: u32) -> u32 {
    if l <= 1 {
        return 0;
    }
    let mut w = l - 1;
    w |= w >> 1;
    w |= w >> 2;
    w |= w >> 4;
    w |= w >> 8;
    w |= w >> 16;
    loop {
        i ^= p;
        i = i.wrapping_mul(0xe170_893d);
        i ^= p >> 16;
        i ^= (i & w) >> 4;
        i ^= p >> 8;
        i = i.wrapping_mul(0x0929_eb3f);
        i ^= p >> 23;
        i ^= (i & w) >> 1;
        i = i.wrapping_mul(1 | p >> 27);
        i = i.wrapping_mul(0x6935_fa69);
        i ^= (i & w) >> 11;
        i = i.wrapping_mul(0x74dc_b303);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0x9e50_1cc3);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0xc860_a3df);
        i &= w;
        i ^= i >> 5;
        if i < l {
            break;
        }
    }
    ((i as u64 + p as u64) % l as u64) as u32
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

    #[test]
    fn permute_is_a_bijection_for_any_size() {
        for l in [1u32, 2, 3, 5, 16, 17, 100, 1023, 1024, 1369] {
            for p in [0u32, 1, 0xdead_beef, 12345] {
                let mut seen = vec![false; l as usize];
                for i in 0..l {
                    let j = permute(i, l, p);
                    assert!(j < l && !seen[j as usize], "l={l} p={p}");
                    seen[j as usize] = true;
                }
            }
        }
    }

    #[test]
    fn mitsuba_sample_count_rounding() {
        // Values printed by Mitsuba 3.9.1's sampler.sample_count() for these inputs.
        let cases: [(Stratification, [u32; 8]); 4] = [
            (
                Stratification::Stratified { jitter: true },
                [1, 4, 9, 16, 25, 36, 81, 1024],
            ),
            (
                Stratification::Multijitter { jitter: true },
                [1, 2, 6, 12, 20, 35, 72, 1023],
            ),
            (
                Stratification::Orthogonal {
                    strength: 2,
                    jitter: true,
                },
                [4, 4, 9, 25, 25, 49, 121, 1369],
            ),
            (
                Stratification::LowDiscrepancy,
                [4, 4, 16, 16, 64, 64, 256, 1024],
            ),
        ];
        let inputs = [1u32, 2, 5, 10, 17, 32, 65, 1000];
        for (kind, expected) in cases {
            let got: Vec<u32> = inputs.iter().map(|&n| kind.round_count(n)).collect();
            assert_eq!(got, expected, "{kind:?}");
        }
        assert_eq!(Stratification::Independent.round_count(7), 7);
    }

    #[test]
    fn sobol2_is_a_bijection_on_each_power_of_two_prefix() {
        for m in 0..10 {
            let n = 1u32 << m;
            let mut seen = vec![false; n as usize];
            for i in 0..n {
                let top = if m == 0 { 0 } else { sobol2(i) >> (32 - m) };
                assert!(!seen[top as usize]);
                seen[top as usize] = true;
            }
        }
    }
}
