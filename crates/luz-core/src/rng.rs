//! Random numbers: PCG32 streams (O'Neill 2014), the generator Mitsuba's `independent` sampler
//! uses, and the stratified sample sets of Mitsuba 3's other samplers (`stratified`,
//! `multijitter`, `orthogonal`, `ldsampler`) and of luz's own `sobol` (Owen-scrambled Sobol
//! points). The sets are hash-based, with no stream: every value is a function of (seed, pixel,
//! sample, dimension); their permutations come from exactly pairwise-uniform families (see
//! [`Shuffle`]), which costs a few instructions per dimension.

use std::num::NonZeroU32;

/// Uniform samples in [0, 1) from one PCG32 stream, or, for the stratified samplers, one sample
/// of a pixel's stratified sample set (see [`Pattern`]; no stream then).
pub struct Sampler(Source);

/// Where a [`Sampler`]'s values come from: one enum rather than a stream next to an optional
/// set, so that a stratified sample builds no stream (and the test of which it is reads the
/// set's pattern pointer, the enum's niche).
enum Source {
    Stream(Pcg32),
    Set(SetState),
}

impl Sampler {
    /// A stream determined by `(seed, stream)` alone, so that a pixel's samples do not depend on
    /// which thread renders it.
    pub fn new(seed: u64, stream: u64) -> Self {
        Sampler(Source::Stream(Pcg32::new(
            mix64(seed),
            mix64(stream ^ 0x9e37_79b9_7f4a_7c15),
        )))
    }

    /// Sample `k` of pixel `pixel` when the pixel's samples form sets of `pattern.count()`
    /// stratified samples: sample `k` is element `k mod count` of set number `k / count`, each set
    /// stratified on its own with permutations seeded by `(seed, pixel, set)`. Everything,
    /// jitter included, is a function of `(seed, pixel, k)` (`stream` is not used: the set seed
    /// and the index already tell the samples apart). Any prefix of a set is an unbiased sample
    /// (the permutations are random), so a render may stop anywhere.
    ///
    /// The pattern's constructor for its kind (`Layout::make`) is called straight from here:
    /// no dispatch on the kind per sample.
    #[inline(always)]
    pub fn in_pattern(seed: u64, _stream: u64, pattern: &Pattern, pixel: u64, k: u32) -> Self {
        // The render's seed mixed here, where the caller's loop over samples can hoist it.
        (pattern.0.make.make)(render_seed(seed), pattern.0, pixel, k)
    }

    /// [`Sampler::in_pattern`] for the kinds whose samples share nothing between dimensions.
    #[inline(never)]
    /// `mixed`: [`render_seed`] of the render's seed, as for all the constructors.
    fn in_pattern_set(mixed: u64, pattern: &'static Layout, pixel: u64, k: u32) -> Self {
        let (index, epoch) = (k % pattern.sets, k / pattern.sets);
        let set_seed = set_seed(mixed, pixel, epoch);
        Sampler::of_set(SetState::keyed(
            pattern,
            index,
            set_seed,
            &pattern.requests,
            ([0; 3], [0; 2], [0; 2]),
            sample_key(set_seed, index),
        ))
    }

    /// [`Sampler::in_pattern_set`] for sobol: one set per pixel, indexed by k itself, and no
    /// jitter key (sobol does not jitter), with no test of the kind.
    #[inline(never)]
    fn in_pattern_sobol(mixed: u64, pattern: &'static Layout, pixel: u64, k: u32) -> Self {
        let requests = if k < pattern.ranges[0] {
            &pattern.first
        } else {
            &pattern.requests
        };
        Sampler::of_set(SetState::keyed(
            pattern,
            k,
            set_seed(mixed, pixel, 0),
            requests,
            ([0; 3], [0; 2], [0; 2]),
            0,
        ))
    }

    /// A sample of a stratified set: its values come from `set`.
    #[inline(always)]
    fn of_set(set: SetState) -> Self {
        Sampler(Source::Set(set))
    }

    /// The stream, if the sampler is one (for the lanes' streams to take it over).
    #[inline(always)]
    pub(crate) fn stream(&self) -> Option<&Pcg32> {
        match &self.0 {
            Source::Stream(pcg) => Some(pcg),
            Source::Set(_) => None,
        }
    }

    /// The sample's state in its set, if it is one.
    #[cfg(test)]
    fn set(&self) -> Option<SetState> {
        match &self.0 {
            Source::Set(set) => Some(*set),
            Source::Stream(_) => None,
        }
    }

    /// [`Sampler::in_pattern`] for the kinds whose samples share values between dimensions
    /// (`SetState::fixed`), out of line: the others' samples are built with no call, and so
    /// with no registers to save.
    #[inline(never)]
    fn in_pattern_fixed(mixed: u64, pattern: &'static Layout, pixel: u64, k: u32) -> Self {
        let (index, set_seed, requests) = Sampler::set_of(mixed, pattern, pixel, k);
        let fixed = SetState::fixed(pattern, index, set_seed);
        Sampler::of_set(SetState::new(pattern, index, set_seed, requests, fixed))
    }

    /// [`Sampler::in_pattern_fixed`] for Bose arrays of p ≤ [`PRIME_MAX`] (most orthogonal
    /// patterns), with no dispatch on the kind.
    #[inline(never)]
    /// `P`: the prime, where the constructor is specialized for it (0: any; see
    /// [`BOSE_PRIMES`]).
    fn in_pattern_bose<const P: u32>(
        mixed: u64,
        pattern: &'static Layout,
        pixel: u64,
        k: u32,
    ) -> Self {
        // One division (the layout's count, not P² as a constant: its multiplication takes more
        // instructions).
        let (index, epoch) = (k % pattern.sets, k / pattern.sets);
        let set_seed = set_seed(mixed, pixel, epoch);
        let (p, rows) = if P > 0 {
            (P, [const { bose_rows_offset(P) as u32 }, P * P - 1])
        } else {
            (pattern.a, pattern.bose_rows)
        };
        // The requests' state for the row, read as it is (the tabulated requests need neither
        // the row's number nor `fixed`).
        let [a1, a0, s1, s2] = bose_row(p, rows, index, set_seed);
        Sampler::of_set(SetState::keyed(
            pattern,
            index,
            set_seed,
            &pattern.first,
            ([0; 3], [a1, a0], [s1, s2]),
            sample_key(set_seed, index),
        ))
    }

    /// Sample `k`'s index in its set, the set's seed and the sample's requests.
    #[inline(always)]
    fn set_of(mixed: u64, pattern: &Layout, pixel: u64, k: u32) -> (u32, u64, &Requests) {
        // Sobol: one progressive sequence per pixel, indexed by k itself.
        let (epoch, index, requests) = match pattern.kind {
            Stratification::Sobol => {
                let first = k < pattern.ranges[0];
                (
                    0,
                    k,
                    if first {
                        &pattern.first
                    } else {
                        &pattern.requests
                    },
                )
            }
            _ => (k / pattern.sets, k % pattern.sets, &pattern.requests),
        };
        (index, set_seed(mixed, pixel, epoch), requests)
    }

    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        match &mut self.0 {
            Source::Set(set) => (set.one)(set),
            Source::Stream(rng) => uniform(rng),
        }
    }

    #[inline]
    pub fn next_2d(&mut self) -> glam::Vec2 {
        match &mut self.0 {
            Source::Set(set) => (set.two)(set),
            Source::Stream(rng) => {
                // Two lanes of `uniform4` (the optimizer narrows the vector to the lanes used).
                let [s0, s1] = rng.states();
                let [x, y, ..] = uniform4([s0, s1, s0, s1]);
                glam::Vec2::new(x, y)
            }
        }
    }

    /// A path vertex's three requests: [`Sampler::next_2d`], [`Sampler::next_1d`] and
    /// [`Sampler::next_2d`], in that order, with their values (the same bits as the three
    /// calls). A stream takes its five numbers' output permutations and conversions four at a
    /// time, in the lanes of one vector ([`uniform4`]), rather than one by one.
    #[inline]
    pub fn next_2d_1d_2d(&mut self) -> (glam::Vec2, f32, glam::Vec2) {
        match &mut self.0 {
            Source::Set(set) => (set.vertex)(set),
            Source::Stream(rng) => {
                let [x0, y0, u, x1] = uniform4(rng.states());
                let y1 = uniform(rng);
                (glam::Vec2::new(x0, y0), u, glam::Vec2::new(x1, y1))
            }
        }
    }

    /// Two 2D requests ([`Sampler::next_2d`] twice, the same bits; a stream's four numbers in
    /// one vector).
    #[inline]
    pub fn next_2d_2d(&mut self) -> (glam::Vec2, glam::Vec2) {
        match &mut self.0 {
            Source::Set(set) => {
                let a = (set.two)(set);
                (a, (set.two)(set))
            }
            Source::Stream(rng) => {
                let [x0, y0, x1, y1] = uniform4(rng.states());
                (glam::Vec2::new(x0, y0), glam::Vec2::new(x1, y1))
            }
        }
    }

    /// Advances past one 2D request as [`Sampler::next_2d`] would, without computing its value:
    /// every later request returns the same bits as after `next_2d` (for a request the caller
    /// does not read, e.g. a pinhole's aperture sample). The plain sets' requests only step
    /// their stream; orthogonal's keep per-column state (`dim`, or Bose's symbols and its first
    /// request's hand-over), so theirs is made and dropped.
    #[inline]
    pub fn skip_2d(&mut self) {
        match &mut self.0 {
            Source::Set(set) if !matches!(set.pattern.kind, Stratification::Orthogonal { .. }) => {
                set.stream = set.stream.wrapping_add(WY);
            }
            Source::Set(set) => {
                (set.two)(set);
            }
            Source::Stream(rng) => {
                rng.step();
                rng.step();
            }
        }
    }
}

/// The render's seed as the stratified sets mix it in (see [`set_seed`]).
#[inline(always)]
fn render_seed(seed: u64) -> u64 {
    wymix(seed ^ 0x5851_f42d_4c95_7f2d)
}

/// The seed of set `epoch` of pixel `pixel`: (pixel, epoch) → 64 distinct bits (the renderer's
/// pixel ids are below 2^32), mixed with the render's seed `mixed` ([`render_seed`]).
#[inline(always)]
fn set_seed(mixed: u64, pixel: u64, epoch: u32) -> u64 {
    wymix(mixed ^ (pixel << 32 | epoch as u64))
}

#[inline(always)]
fn uniform(rng: &mut Pcg32) -> f32 {
    // 24 random mantissa bits: every value is exactly representable and < 1.
    (rng.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// [`uniform`] of the outputs of four states (in order), computed in the four 64-bit lanes of
/// one vector: the same integer operations on each lane, so the same bits.
#[inline(always)]
fn uniform4(s: [u64; 4]) -> [f32; 4] {
    use wide::{f32x8, i32x8, u32x8, u64x4};
    let s = u64x4::from(s);
    // The xorshift of [`Pcg32::output`] in each lane's low half (its high bits are dropped
    // next, as the conversion to u32 drops them).
    let xsh = ((s >> 18) ^ s) >> 27;
    // xsh in both halves of the lane: shifted right by the rotation, the low half is
    // `xsh.rotate_right(rot)`.
    let high = xsh << 32;
    let rotated = (high | (high >> 32)) >> (s >> 59);
    // Each low half's top 24 bits, converted as `uniform` converts them (the high halves are
    // converted too, and dropped).
    let top: u32x8 = wide::bytemuck::cast::<u64x4, u32x8>(rotated) >> 8;
    let f = f32x8::from_i32x8(wide::bytemuck::cast::<u32x8, i32x8>(top))
        * f32x8::splat(1.0 / 16_777_216.0);
    let f = f.to_array();
    [f[0], f[2], f[4], f[6]]
}

/// PCG32 (O'Neill 2014: XSH RR output of a 64-bit LCG), the numbers of `rand_pcg::Pcg32`
/// (test `pcg32_is_rand_pcgs`), with its state at hand for [`uniform4`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Pcg32 {
    pub(crate) state: u64,
    pub(crate) increment: u64,
}

impl Pcg32 {
    pub(crate) const MULTIPLIER: u64 = 6_364_136_223_846_793_005;

    #[inline(always)]
    fn new(state: u64, stream: u64) -> Self {
        let increment = (stream << 1) | 1;
        let mut pcg = Pcg32 {
            state: state.wrapping_add(increment),
            increment,
        };
        pcg.step();
        pcg
    }

    #[inline(always)]
    fn step(&mut self) {
        self.state = self
            .state
            .wrapping_mul(Self::MULTIPLIER)
            .wrapping_add(self.increment);
    }

    /// The output permutation of a state.
    #[inline(always)]
    fn output(state: u64) -> u32 {
        let rot = (state >> 59) as u32;
        let xsh = (((state >> 18) ^ state) >> 27) as u32;
        xsh.rotate_right(rot)
    }

    #[inline(always)]
    fn next_u32(&mut self) -> u32 {
        let state = self.state;
        self.step();
        Self::output(state)
    }

    /// The next `N` states, whose outputs `N` calls of [`Pcg32::next_u32`] would return,
    /// stepped past.
    #[inline(always)]
    fn states<const N: usize>(&mut self) -> [u64; N] {
        std::array::from_fn(|_| {
            let state = self.state;
            self.step();
            state
        })
    }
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
    /// `sobol` (luz's own): one Owen-scrambled (van der Corput, Sobol 2) sequence per pixel and
    /// 2D dimension (Burley 2020), its index shuffled per dimension in blocks of the sample
    /// count rounded up to a power of two; any sample count.
    Sobol,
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
            Stratification::Independent | Stratification::Sobol => n,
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
///
/// A reference to the pattern's interned [`Layout`] (one per distinct layout for the life of the
/// process, see [`intern`]): every sample's [`SetState`] holds it, so building a sample copies
/// one pointer rather than the whole layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pattern(&'static Layout);

/// What a pattern's requests read: the ranges, their permutation families, the request
/// functions and the constants they use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Layout {
    kind: Stratification,
    count: u32,
    /// stratified: grid resolution; multijitter: columns; orthogonal: the prime.
    a: u32,
    /// multijitter: rows; orthogonal: strength.
    b: u32,
    /// The ranges the sampler shuffles: range 0 is the sample index's (`count`; Bush arrays:
    /// p^t rows; sobol: `count` rounded up to a power of two), 1 and 2 the sampler's inner
    /// permutations (multijitter: columns, rows; orthogonal: p, and p (Bose) or p^(t−1) (Bush)).
    ranges: [u32; 3],
    /// The permutation family that shuffles each range (see [`Shuffle`]).
    shuffles: [Shuffle; 3],
    /// Whether range r's key is drawn from fresh hash bits: the keys drawn before it in the same
    /// dimension would leave fewer than 24 bits of precision (see [`draw`]).
    fresh: [bool; 3],
    /// Whether samples are jittered inside their strata (else at their centres).
    jitter: bool,
    /// `a` (stratified, multijitter: the grid's columns), known not to be zero.
    columns: NonZeroU32,
    /// `count`, known not to be zero.
    sets: NonZeroU32,
    /// Which request functions the samples use.
    requests: Requests,
    /// The constructor of the kind's samples.
    make: Make,
    /// sobol: the requests of samples in the first block of indices (below `ranges[0]`), which
    /// need not test for later blocks; Bose arrays: of a sample's first request
    /// ([`first_block_requests`]).
    first: Requests,
    /// Range r's GF(2^k) parameters (order, log offset, exp offset), where it is a field.
    field: [[u32; 3]; 3],
    /// Range r's [`SMALL`] parameters (number of keys, table offset, k), where it is a field
    /// of at most 2^[`SMALL_BITS`] elements.
    small: [[u32; 3]; 3],
    /// orthogonal (Bose, p ≤ [`PRIME_MAX`]): the [`PRIME`] parameters of p (number of keys
    /// p(p − 1), table offset, p, 2p: the rows' stride), zeros otherwise.
    bose: [u32; 4],
    /// orthogonal (Bose, p ≤ [`PRIME_MAX`]): where p's rows start in [`BOSE_ROWS`], and p² − 1
    /// (see [`bose_row`]).
    bose_rows: [u32; 2],
    /// Whether every range a dimension shuffles is a field that needs no fresh bits (1), and
    /// also small (2), or neither (0): the requests then skip the family dispatch (see
    /// `SetState::one`).
    family: u8,
    /// `2^−24 / strata` as f64 bits, for [`cell`]: [0] for `count` strata, [1] for the 2D grid's
    /// `a` strata (stratified) or p^t (Bush arrays).
    inv: [u64; 2],
}

/// Kensler's mask for a permutation of [0, l): all bits up to the highest one of l − 1.
const fn kensler_mask(l: u32) -> u32 {
    if l <= 1 {
        0
    } else {
        u32::MAX >> (l - 1).leading_zeros()
    }
}

/// The one `'static` copy of `layout`: patterns are made once per render, and a process sees few
/// distinct ones (a kind and a set size each), so the copies are kept for its life rather than
/// reference-counted by every sample.
fn intern(layout: Layout) -> &'static Layout {
    static LAYOUTS: std::sync::Mutex<Vec<&'static Layout>> = std::sync::Mutex::new(Vec::new());
    let mut all = LAYOUTS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(&l) = all.iter().find(|&&l| *l == layout) {
        return l;
    }
    let l: &'static Layout = Box::leak(Box::new(layout));
    all.push(l);
    l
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
            Stratification::LowDiscrepancy | Stratification::Sobol => (0, 0),
        };
        let count = match kind {
            Stratification::Orthogonal { .. } => a * a,
            _ => count,
        };
        let ranges = match kind {
            Stratification::Multijitter { .. } => [count, a, b],
            Stratification::Orthogonal { .. } if b == 2 => [count, a, a],
            Stratification::Orthogonal { .. } => {
                let big = a.pow(b);
                [big, a, big / a]
            }
            // Sobol's index blocks (see `SetState::sobol`).
            Stratification::Sobol => [count.next_power_of_two(), 1, 1],
            _ => [count, 1, 1],
        };
        let shuffles = ranges.map(Shuffle::for_range);
        // Orthogonal arrays draw range 0's key (the row) once per sample from a hash of its own;
        // the others draw every key of a dimension from one hash while it has bits to spare.
        let first = if matches!(kind, Stratification::Orthogonal { .. }) {
            1
        } else {
            0
        };
        let mut fresh = [false; 3];
        let mut used = 0;
        for r in first..3 {
            let bits = shuffles[r].key_bits();
            if used + bits > 40 {
                fresh[r] = true;
                used = 0;
            }
            used += bits;
        }
        let second = match kind {
            Stratification::Stratified { .. } => a,
            Stratification::Orthogonal { .. } if b > 2 => ranges[0],
            _ => count,
        };
        let field = shuffles.map(|s| match s {
            Shuffle::Field { order, log, exp } => [order, log, exp],
            _ => [0; 3],
        });
        let used = match kind {
            Stratification::Multijitter { .. } => 3,
            Stratification::Orthogonal { .. } => 0,
            _ => 1,
        };
        let small = field.map(|[order, _, _]| {
            let k = 32 - order.leading_zeros();
            [order << k, small_offset(k) as u32, k]
        });
        let fields = used > 0
            && (0..used).all(|r| matches!(shuffles[r], Shuffle::Field { .. }) && !fresh[r]);
        let family = if fields && (0..used).all(|r| field[r][0] < 1 << SMALL_BITS) {
            2
        } else {
            fields as u8
        };
        let bose = match kind {
            Stratification::Orthogonal { strength: 2, .. } if a <= PRIME_MAX => {
                [a * (a - 1), prime_offset(a) as u32, a, 2 * a]
            }
            _ => [0; 4],
        };
        let bose_rows = match kind {
            Stratification::Orthogonal { strength: 2, .. } if a <= PRIME_MAX => {
                [bose_rows_offset(a) as u32, a * a - 1]
            }
            _ => [0; 2],
        };
        let inv = [count, second].map(|s| (1.0 / (16_777_216.0 * s as f64)).to_bits());
        Some(Pattern(intern(Layout {
            kind,
            count,
            a,
            b,
            ranges,
            shuffles,
            fresh,
            jitter: jittered(kind),
            columns: NonZeroU32::new(a).unwrap_or(NonZeroU32::MIN),
            sets: NonZeroU32::new(count).unwrap_or(NonZeroU32::MIN),
            requests: Requests::at(requests(kind, family, a, b, ranges[0])),
            make: Make::of(kind, bose[0] != 0, a),
            first: Requests::at(first_block_requests(requests(
                kind, family, a, b, ranges[0],
            ))),
            field,
            small,
            bose,
            bose_rows,
            family,
            inv,
        })))
    }

    /// The number of samples in one set.
    pub fn count(&self) -> u32 {
        self.0.count
    }

    pub fn kind(&self) -> Stratification {
        self.0.kind
    }
}

impl Layout {
    /// `i` (below `ranges[r]`) shuffled by the permutation whose key is drawn from `bits` (or,
    /// if range r needs fresh bits, from a hash of `h`, the dimension's hash, which `bits`
    /// then continues).
    #[inline(always)]
    fn shuffle(&self, r: usize, i: u32, h: u64, bits: &mut u64) -> u32 {
        if self.fresh[r] {
            *bits = mix64(h ^ FRESH[r]);
        }
        let s = self.shuffles[r];
        let key = s.key(bits);
        s.apply(i, key)
    }
}

/// Keys of the further hashes a dimension may need (`Pattern::fresh`).
const FRESH: [u64; 3] = [
    0x94d0_49bb_1331_11eb,
    0xd6e8_feb8_6659_fd93,
    0xa076_1d64_78bd_642f,
];

/// A permutation family on [0, l), chosen per range by `l`. Where one exists cheaply, the family
/// is sharply 2-transitive: for a uniformly random key and any i ≠ j, the pair (π(i), π(j)) is
/// uniform over the l(l − 1) distinct pairs, as for a uniformly random permutation. A sample
/// set's variance depends on its permutations only through such pairs (it is a sum over pairs
/// of samples), so these families stratify exactly as well as random permutations do — and at
/// a few instructions each, where Kensler's hash costs some forty. The affine maps x ↦ a·x + b
/// over a finite field with l elements (a ≠ 0) are such a family (e.g. Dixon & Mortimer,
/// "Permutation Groups", §7.7); fields exist for prime powers l, and luz uses them for the two
/// kinds that are cheap: GF(2^k) (powers of two, by log/exp tables) and GF(p) (primes). Other
/// sizes use Kensler's hash, which is what Mitsuba uses for every size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Shuffle {
    /// l ≤ 1: nothing to shuffle.
    Trivial,
    /// l = 2^k, 1 ≤ k ≤ [`FIELD_BITS`]: x ↦ g^e·x ⊕ b in GF(2^k); `order` = 2^k − 1 (the
    /// exponents e), `log` and `exp` the offsets of GF(2^k)'s tables in [`FIELD`].
    Field { order: u32, log: u32, exp: u32 },
    /// l = p prime below 2^16: x ↦ a·x + b mod p, with Lemire's remainder (`magic` = ⌈2^64/p⌉;
    /// Lemire, Kaser & Kurz 2019, "Faster remainder by direct computation").
    Prime { p: u32, magic: u64 },
    /// Other l: Kensler's [`permute`], `mask` its mask for l.
    Hash { l: u32, mask: u32 },
}

/// What selects one permutation of a [`Shuffle`] family (a multiplier and an offset, or for
/// Kensler's hash a seed in `a`).
#[derive(Clone, Copy)]
struct Key {
    a: u32,
    b: u32,
}

impl Shuffle {
    fn for_range(l: u32) -> Shuffle {
        if l <= 1 {
            Shuffle::Trivial
        } else if l.is_power_of_two() && l.trailing_zeros() <= FIELD_BITS {
            let k = l.trailing_zeros();
            Shuffle::Field {
                order: l - 1,
                log: field_log_offset(k) as u32,
                exp: field_exp_offset(k) as u32,
            }
        } else if l < 1 << 16 && is_prime(l as u64) {
            Shuffle::Prime {
                p: l,
                magic: u64::MAX / l as u64 + 1,
            }
        } else {
            Shuffle::Hash {
                l,
                mask: kensler_mask(l),
            }
        }
    }

    /// How many bits of a hash drawing a key consumes (at most).
    fn key_bits(self) -> u32 {
        match self {
            Shuffle::Trivial => 0,
            Shuffle::Field { order, .. } => 2 * (32 - order.leading_zeros()),
            Shuffle::Prime { p, .. } => 2 * (32 - p.leading_zeros()),
            Shuffle::Hash { .. } => 32,
        }
    }

    /// A uniformly random key, drawn from the hash bits `bits`.
    #[inline(always)]
    fn key(self, bits: &mut u64) -> Key {
        match self {
            Shuffle::Trivial => Key { a: 0, b: 0 },
            Shuffle::Field { order, .. } => {
                let e = draw(bits, order as u64);
                Key {
                    a: e,
                    b: draw(bits, order as u64 + 1),
                }
            }
            Shuffle::Prime { p, .. } => {
                let a = 1 + draw(bits, p as u64 - 1);
                Key {
                    a,
                    b: draw(bits, p as u64),
                }
            }
            Shuffle::Hash { .. } => Key {
                a: draw(bits, 1 << 32),
                b: 0,
            },
        }
    }

    /// `i` (in range) under the permutation `key` selects.
    #[inline(always)]
    fn apply(self, i: u32, key: Key) -> u32 {
        match self {
            Shuffle::Trivial => 0,
            Shuffle::Field { log, exp, .. } => field_apply(log, exp, i, key.a, key.b),
            Shuffle::Prime { p, magic } => {
                // a·i + b < p² < 2^32, the range of Lemire's 32-bit remainder.
                let x = key.a * i + key.b;
                ((magic.wrapping_mul(x as u64) as u128 * p as u128) >> 64) as u32
            }
            Shuffle::Hash { l, mask } => permute_masked(i, l, mask, key.a),
        }
    }
}

/// Fields up to this size have every permutation of their affine family tabulated ([`SMALL`]).
const SMALL_BITS: u32 = 5;

/// Where GF(2^k)'s permutations start in [`SMALL`]: after those of k' < k ((2^k' − 1)·4^k').
const fn small_offset(k: u32) -> usize {
    let mut off = 0;
    let mut j = 1;
    while j < k {
        off += ((1 << j) - 1) << (2 * j);
        j += 1;
    }
    off
}

// A power of two, so that a masked index needs no bounds check.
const SMALL_LEN: usize = small_offset(SMALL_BITS + 1).next_power_of_two();

/// `SMALL[small_offset(k) + (e·2^k + b)·2^k + x]` = g^e·x ⊕ b in GF(2^k), for k ≤ [`SMALL_BITS`]:
/// the permutation of key (e, b) as one row, so that applying it is one load.
static SMALL: [u8; SMALL_LEN] = small_tables();

const fn small_tables() -> [u8; SMALL_LEN] {
    let f = field_tables();
    let mut t = [0u8; SMALL_LEN];
    let mut k = 1;
    while k <= SMALL_BITS {
        let n = 1usize << k;
        let (lo, eo, so) = (field_log_offset(k), field_exp_offset(k), small_offset(k));
        let mut c = 0;
        while c < (n - 1) * n {
            let (e, b) = (c / n, c % n);
            let mut x = 0;
            while x < n {
                let lx = f.log[lo + x] as usize;
                t[so + c * n + x] = (f.exp[eo + lx + e] as usize ^ b) as u8;
                x += 1;
            }
            c += 1;
        }
        k += 1;
    }
    t
}

/// Primes up to this have every permutation of their affine family tabulated ([`PRIME`]).
const PRIME_MAX: u32 = 23;

/// Where the permutations of GF(p) start in [`PRIME`]: after those of the primes q < p
/// (q(q − 1) rows of 2q each).
const fn prime_offset(p: u32) -> usize {
    let mut off = 0;
    let mut q = 2;
    while q < p {
        if is_prime_const(q) {
            off += (2 * q * q * (q - 1)) as usize;
        }
        q += 1;
    }
    off
}

const fn is_prime_const(x: u32) -> bool {
    let mut i = 2;
    while i * i <= x {
        if x.is_multiple_of(i) {
            return false;
        }
        i += 1;
    }
    x >= 2
}

// A power of two, so that a masked index needs no bounds check.
const PRIME_LEN: usize = prime_offset(PRIME_MAX + 1).next_power_of_two();

/// `PRIME[prime_offset(p) + c·2p + x]` = a·x + b mod p with a = 1 + ⌊c / p⌋, b = c mod p, for
/// the primes p ≤ [`PRIME_MAX`] and x < 2p: the affine maps of GF(p) (sharply 2-transitive, see
/// [`Shuffle`]), one row per key c < p(p − 1), so that applying one is one load. A row takes
/// symbols below 2p, so that the sum of two symbols needs no reduction mod p (see
/// `SetState::orthogonal_bose_2d`).
static PRIME: [u8; PRIME_LEN] = prime_tables();

const fn prime_tables() -> [u8; PRIME_LEN] {
    let mut t = [0u8; PRIME_LEN];
    let mut p = 2;
    while p <= PRIME_MAX {
        if is_prime_const(p) {
            let off = prime_offset(p);
            let mut c = 0;
            while c < p * (p - 1) {
                let (a, b) = (1 + c / p, c % p);
                let mut x = 0;
                while x < 2 * p {
                    t[off + (c * 2 * p + x) as usize] = ((a * x + b) % p) as u8;
                    x += 1;
                }
                c += 1;
            }
        }
        p += 1;
    }
    t
}

/// Primes up to this have their 2D requests' pairs of affine maps tabulated ([`PAIRED`]).
const PAIRED_MAX: u32 = 5;

/// Where the pairs of GF(p)'s maps start in each table of [`PAIRED`]: after those of the primes
/// p < q ≤ [`PAIRED_MAX`] ((q(q − 1))² keys of 2q entries each; the largest first, at offset 0,
/// which then costs no addition).
const fn paired_offset(p: u32) -> usize {
    let mut off = 0;
    let mut q = p + 1;
    while q <= PAIRED_MAX {
        if is_prime_const(q) {
            let keys = q * (q - 1);
            off += (keys * keys * 2 * q) as usize;
        }
        q += 1;
    }
    off
}

// A power of two, so that a masked index needs no bounds check (offset 1: after every prime).
const PAIRED_LEN: usize = paired_offset(1).next_power_of_two();

/// For the primes p ≤ [`PAIRED_MAX`], two affine maps α, β of GF(p) (rows c, c′ of [`PRIME`])
/// applied to one symbol x < 2p at once, for the key c·p(p − 1) + c′ (uniform over the pairs
/// when drawn as one number: it is the two keys drawn one after the other, see [`draw`]):
/// `PAIRED[0][paired_offset(p) + key·2p + x]` = p·α(x) | β(x) ≪ 8 and `PAIRED[1][…]` =
/// α(x) | p·β(x) ≪ 8. A 2D request's columns d, d + 1 have symbols u, v, strata α_d(u),
/// α_{d+1}(v) and sub-strata β_d(v), β_{d+1}(u): one entry of each table holds the maps of u
/// and of v, and their sum is both cells' numbers, p·α_d(u) + β_d(v) and (p·α_{d+1}(v) +
/// β_{d+1}(u)) ≪ 8 (below p² ≤ 25 each: no carry), two loads where [`PRIME`] takes four.
static PAIRED: [[u16; PAIRED_LEN]; 2] = paired_tables();

const fn paired_tables() -> [[u16; PAIRED_LEN]; 2] {
    let mut t = [[0u16; PAIRED_LEN]; 2];
    let mut p = 2;
    while p <= PAIRED_MAX {
        if is_prime_const(p) {
            let off = paired_offset(p);
            let keys = p * (p - 1);
            let mut c = 0;
            while c < keys * keys {
                let (ca, cb) = (c / keys, c % keys);
                let mut x = 0;
                while x < 2 * p {
                    // Row k of PRIME: x ↦ (1 + ⌊k / p⌋)·x + k mod p, mod p.
                    let a = ((1 + ca / p) * x + ca % p) % p;
                    let b = ((1 + cb / p) * x + cb % p) % p;
                    let i = off + (c * 2 * p + x) as usize;
                    t[0][i] = ((p * a) | (b << 8)) as u16;
                    t[1][i] = (a | ((p * b) << 8)) as u16;
                    x += 1;
                }
                c += 1;
            }
        }
        p += 1;
    }
    t
}

/// Row `index` of a set's Bose array (p ≤ [`PRIME_MAX`]) as the requests' state for it: the
/// [`BOSE_ROWS`] entry [a1, a0, a1, 2·a1 mod p] of the row a0 + a1·t of GF(p²) (digits below p).
///
/// The rows are GF(p²)'s elements in the order of the powers of its generator t from t^e, e
/// drawn from the set seed below p + 1, with 0 last: index i < p² − 1 is t^(e + i), one load
/// from a window of the powers. This is not a uniformly random permutation of the rows, but
/// the samples' pair law is the same as under one: every column maps its symbols by affine
/// maps of GF(p) with keys of their own ([`SetState::bose_column`]), which absorb adding a
/// constant to the rows (column c's symbols shift by a constant) and multiplying them by an
/// element of GF(p)* (its symbols scale), so the law of two samples depends on their rows x ≠ y
/// only through y − x up to a factor in GF(p)*: the one column in which the two rows agree.
/// That class is t^e·(t^j − t^i), or t^(e + i) against the row 0, and t's powers run through
/// the p + 1 classes of GF(p²)*/GF(p)* with period p + 1: with e uniform below p + 1, the column
/// a pair of samples agrees in is uniform over the p + 1 columns, as it is for a uniformly
/// random pair of distinct rows (unit test). A set's variance is a sum over pairs of samples,
/// so a prefix of the set (spp below p², a time budget, an interrupted render) is as well
/// stratified as under a random permutation; a whole set is every row once whatever e.
/// (Replaces an affine map x ↦ t^e·x + b of GF(p²), also exact: a hash, three draws and two
/// loads.)
#[inline(always)]
fn bose_row(p: u32, [offset, order]: [u32; 2], index: u32, seed: u64) -> [u32; 4] {
    let e = draw(&mut seed.clone(), p as u64 + 1);
    let j = if index == order { order + p } else { index + e };
    // The mask changes no index in range.
    BOSE_ROWS[(offset + j) as usize & (BOSE_ROWS_LEN - 1)]
}

/// Where p's rows start in [`BOSE_ROWS`]: after those of the primes q < p (q² + q each).
const fn bose_rows_offset(p: u32) -> usize {
    let mut off = 0;
    let mut q = 2;
    while q < p {
        if is_prime_const(q) {
            off += (q * q + q) as usize;
        }
        q += 1;
    }
    off
}

// A power of two, so that a masked index needs no bounds check.
const BOSE_ROWS_LEN: usize = bose_rows_offset(PRIME_MAX + 1).next_power_of_two();

/// For the primes p ≤ [`PRIME_MAX`], at [`bose_rows_offset`]: entries j < p² + p − 1 the
/// requests' state [a1, a0, a1, 2·a1 mod p] (`SetState::sym`, `steps`) of the row t^(j mod
/// (p² − 1)) = a0 + a1·t of GF(p²) (the exp table of [`BoseField`]), then that of the row 0.
static BOSE_ROWS: [[u32; 4]; BOSE_ROWS_LEN] = bose_rows_tables();

const fn bose_rows_tables() -> [[u32; 4]; BOSE_ROWS_LEN] {
    let f = bose_field_tables();
    let mut t = [[0u32; 4]; BOSE_ROWS_LEN];
    let mut p = 2;
    while p <= PRIME_MAX {
        if is_prime_const(p) {
            let (off, order) = (bose_rows_offset(p), p * p - 1);
            let eo = bose_field_offsets(p).1;
            let mut j = 0;
            while j <= order + p {
                let (a0, a1) = if j < order + p {
                    let z = f.exp[eo + (j % order) as usize] as u32;
                    (z & 0xff, z >> 8)
                } else {
                    (0, 0)
                };
                t[off + j as usize] = [a1, a0, a1, 2 * a1 % p];
                j += 1;
            }
        }
        p += 1;
    }
    t
}

/// Where GF(p²)'s log and exp tables start in a [`BoseField`]: after those of the primes q < p
/// (q² log entries, 3(q² − 1) exp entries).
const fn bose_field_offsets(p: u32) -> (usize, usize) {
    let (mut lo, mut eo) = (0, 0);
    let mut q = 2;
    while q < p {
        if is_prime_const(q) {
            lo += (q * q) as usize;
            eo += 3 * (q * q - 1) as usize;
        }
        q += 1;
    }
    (lo, eo)
}

// Powers of two, so that a masked index needs no bounds check.
const BOSE_LOG_LEN: usize = bose_field_offsets(PRIME_MAX + 1).0.next_power_of_two();
const BOSE_EXP_LEN: usize = bose_field_offsets(PRIME_MAX + 1).1.next_power_of_two();

/// Log and exp tables of GF(p²) = GF(p)[t]/(t² − c1·t − c0) for the primes p ≤ [`PRIME_MAX`],
/// (c0, c1) the first pair for which t generates the multiplicative group (a primitive
/// polynomial). Element r0 + r1·t has label r0·p + r1; `log[label]` = the e < p² − 1 with
/// t^e = the element, and log of 0 = 2(p² − 1), the start of a run of zeros in `exp`, so that
/// exp[log x + e] = t^e·x for every x; `exp[e]` = t^(e mod p² − 1) as its digits r0 | r1 ≪ 8.
struct BoseField {
    log: [u16; BOSE_LOG_LEN],
    exp: [u16; BOSE_EXP_LEN],
}

// The tests' copy (the samples read [`BOSE_ROWS`], built from the same tables).
#[cfg(test)]
static BOSE_FIELD: BoseField = bose_field_tables();

/// (r0 + r1·t)·t = c0·r1 + (r0 + c1·r1)·t in GF(p)[t]/(t² − c1·t − c0).
const fn times_t(r: (u32, u32), c: (u32, u32), p: u32) -> (u32, u32) {
    ((c.0 * r.1) % p, (r.0 + c.1 * r.1) % p)
}

const fn bose_field_tables() -> BoseField {
    let mut t = BoseField {
        log: [0; BOSE_LOG_LEN],
        exp: [0; BOSE_EXP_LEN],
    };
    let mut p = 2;
    while p <= PRIME_MAX {
        if is_prime_const(p) {
            let order = p * p - 1;
            let (lo, eo) = bose_field_offsets(p);
            // The first (c0, c1) whose t has order p² − 1 (then t² − c1·t − c0 is irreducible).
            let mut c = (1, 0);
            loop {
                let mut v = times_t((1, 0), c, p);
                let mut n = 1;
                while !(v.0 == 1 && v.1 == 0) && n <= order {
                    v = times_t(v, c, p);
                    n += 1;
                }
                if n == order {
                    break;
                }
                c = if c.0 + 1 < p {
                    (c.0 + 1, c.1)
                } else {
                    (1, c.1 + 1)
                };
            }
            let mut v = (1, 0);
            let mut e = 0;
            while e < order {
                let packed = (v.0 | v.1 << 8) as u16;
                t.exp[eo + e as usize] = packed;
                t.exp[eo + (e + order) as usize] = packed;
                t.log[lo + (v.0 * p + v.1) as usize] = e as u16;
                v = times_t(v, c, p);
                e += 1;
            }
            t.log[lo] = (2 * order) as u16;
        }
        p += 1;
    }
    t
}

/// x ↦ g^e·x ⊕ b in the field whose tables start at `log`, `exp` in [`FIELD`]: g^e·x =
/// exp[log x + e], and log 0 points at a run of zeros (0 · anything = 0).
#[inline(always)]
fn field_apply(log: u32, exp: u32, x: u32, e: u32, b: u32) -> u32 {
    let t = &FIELD;
    // The masks change no index in range (`Pattern` only builds offsets of real tables).
    let lx = t.log[(log + x) as usize & (FIELD_LOG_LEN - 1)] as u32;
    t.exp[(exp + lx + e) as usize & (FIELD_EXP_LEN - 1)] as u32 ^ b
}

/// A number uniform in [0, n) (n ≤ 2^32) from the hash bits `bits`, read as a fraction in
/// [0, 1): ⌊bits·n / 2^64⌋; `bits` keeps the fraction's remainder (bits·n mod 2^64), which is
/// uniform again and independent of the number drawn, up to a bias of n / 2^(bits of precision
/// left). One multiplication per number; `Pattern::fresh` keeps at least 24 bits for each.
#[inline(always)]
fn draw(bits: &mut u64, n: u64) -> u32 {
    let m = *bits as u128 * n as u128;
    *bits = m as u64;
    (m >> 64) as u32
}

/// Fields GF(2^k) up to this k have tables (4096 elements; larger powers of two use Kensler's
/// hash).
const FIELD_BITS: u32 = 12;

/// Where GF(2^k)'s log table starts in [`FIELD`]: after those of k' = 1 … k − 1 (2^k' each).
const fn field_log_offset(k: u32) -> usize {
    (1 << k) - 2
}

/// Where GF(2^k)'s exp table starts: after those of k' < k (3·(2^k' − 1) each).
const fn field_exp_offset(k: u32) -> usize {
    3 * ((1 << k) - 2) - 3 * (k as usize - 1)
}

// Powers of two, so that an index masked to the length needs no bounds check.
const FIELD_LOG_LEN: usize = field_log_offset(FIELD_BITS + 1).next_power_of_two();
const FIELD_EXP_LEN: usize = field_exp_offset(FIELD_BITS + 1).next_power_of_two();

/// Log and exp tables of GF(2^k), k = 1 … [`FIELD_BITS`], for a generator g (a root of the first
/// primitive polynomial of degree k): `exp[e]` = g^(e mod 2^k − 1) for e < 2(2^k − 1), then
/// 2^k − 1 zeros; `log[x]` = the e < 2^k − 1 with g^e = x, and `log[0]` = 2(2^k − 1), the
/// zeros, so that exp[log x + e] = g^e·x for every x.
struct FieldTables {
    log: [u16; FIELD_LOG_LEN],
    exp: [u16; FIELD_EXP_LEN],
}

static FIELD: FieldTables = field_tables();

/// Multiplication by x in GF(2)[x] / `poly` (degree k).
const fn times_x(v: u32, poly: u32, k: u32) -> u32 {
    let v = v << 1;
    if v & (1 << k) != 0 { v ^ poly } else { v }
}

/// The first primitive polynomial of degree k (bit i = coefficient of x^i): the one in whose
/// quotient ring x has order 2^k − 1, i.e. its powers run through every non-zero element.
const fn primitive_polynomial(k: u32) -> u32 {
    let order = (1u32 << k) - 1;
    let mut poly = (1 << k) | 1;
    loop {
        let mut v = 1;
        let mut n = 0;
        loop {
            v = times_x(v, poly, k);
            n += 1;
            if v == 1 || n > order {
                break;
            }
        }
        if n == order {
            return poly;
        }
        poly += 2;
    }
}

const fn field_tables() -> FieldTables {
    let mut t = FieldTables {
        log: [0; FIELD_LOG_LEN],
        exp: [0; FIELD_EXP_LEN],
    };
    let mut k = 1;
    while k <= FIELD_BITS {
        let order = (1usize << k) - 1;
        let poly = primitive_polynomial(k);
        let (lo, eo) = (field_log_offset(k), field_exp_offset(k));
        let mut v = 1u32;
        let mut e = 0;
        while e < order {
            t.exp[eo + e] = v as u16;
            t.exp[eo + e + order] = v as u16;
            t.log[lo + v as usize] = e as u16;
            v = times_x(v, poly, k);
            e += 1;
        }
        t.log[lo] = (2 * order) as u16;
        k += 1;
    }
    t
}

/// One sample's position in its set, and how many dimensions it has used.
#[derive(Clone, Copy, Debug)]
struct SetState {
    pattern: &'static Layout,
    index: u32,
    dim: u32,
    seed: u64,
    /// `seed` advanced by one wyrand increment per request (the requests that do not need their
    /// dimension's number).
    stream: u64,
    /// The sample's jitter key (see [`jitter`]).
    key: u64,
    /// What every dimension of this sample shares, computed once: orthogonal: the sample's row
    /// of the array and (Bose) its two base-p digits (zeros for Bose arrays of p ≤
    /// [`PRIME_MAX`], whose requests read `sym` and `steps`); ldsampler: the pixel's XOR
    /// scrambles of 1D values, x and y.
    fixed: [u32; 3],
    /// Bose arrays of p ≤ [`PRIME_MAX`]: the symbols of the next two columns, below 2p (see
    /// [`SetState::orthogonal_bose_2d`]).
    sym: [u32; 2],
    /// Bose arrays of p ≤ [`PRIME_MAX`]: a1 and 2·a1 mod p, the steps of the progression of
    /// symbols past column 1.
    steps: [u32; 2],
    /// The 1D and 2D requests of this pattern's kind, chosen once per sample (and specialized
    /// for patterns whose ranges are all powers of two): one indirect call instead of a match
    /// on the kind and on every range's permutation family.
    one: Request1d,
    two: Request2d,
    vertex: RequestVertex,
}

/// Whether a kind jitters its samples inside their strata.
#[inline(always)]
fn jittered(kind: Stratification) -> bool {
    match kind {
        Stratification::Stratified { jitter }
        | Stratification::Multijitter { jitter }
        | Stratification::Orthogonal { jitter, .. } => jitter,
        _ => true,
    }
}

/// What a sample's dimensions share (`SetState::fixed`): its `fixed`, `sym` and `steps`.
type Fixed = ([u32; 3], [u32; 2], [u32; 2]);

type Request1d = fn(&mut SetState) -> f32;
type Request2d = fn(&mut SetState) -> glam::Vec2;
/// A path vertex's three requests ([`Sampler::next_2d_1d_2d`]): one indirect call for the three.
type RequestVertex = fn(&mut SetState) -> (glam::Vec2, f32, glam::Vec2);

/// A [`REQUESTS`] entry: the 1D and 2D request functions and their [`RequestVertex`], which
/// calls them directly. `first:` for a Bose sample's first requests, which hand the sample
/// over to others ([`SetState::steady`]): its vertex calls whichever the sample holds.
macro_rules! requests {
    ($one:expr, $two:expr $(,)?) => {
        ($one, $two, |s: &mut SetState| {
            let a = $two(s);
            let b = $one(s);
            (a, b, $two(s))
        })
    };
    (first: $one:expr, $two:expr $(,)?) => {
        ($one, $two, |s: &mut SetState| {
            let a = (s.two)(s);
            let b = (s.one)(s);
            (a, b, (s.two)(s))
        })
    };
}

/// The request functions of each kind, by `Pattern::requests`; the `FieldFamily` and
/// `SmallFamily` ones where every range the requests shuffle is a field (a small one).
static REQUESTS: [(Request1d, Request2d, RequestVertex); 69] = [
    requests!(SetState::uniform_1d, SetState::uniform_2d),
    requests!(
        SetState::strata_1d::<AnyFamily, false>,
        SetState::stratified_2d::<AnyFamily, false>,
    ),
    requests!(
        SetState::strata_1d::<AnyFamily, true>,
        SetState::stratified_2d::<AnyFamily, true>,
    ),
    requests!(
        SetState::strata_1d::<FieldFamily, false>,
        SetState::stratified_2d::<FieldFamily, false>,
    ),
    requests!(
        SetState::strata_1d::<FieldFamily, true>,
        SetState::stratified_2d::<FieldFamily, true>,
    ),
    requests!(
        SetState::strata_1d::<SmallFamily, false>,
        SetState::stratified_2d::<SmallFamily, false>,
    ),
    requests!(
        SetState::strata_1d::<SmallFamily, true>,
        SetState::stratified_2d::<SmallFamily, true>,
    ),
    requests!(
        SetState::strata_1d::<AnyFamily, false>,
        SetState::multijitter_2d::<AnyFamily, false>,
    ),
    requests!(
        SetState::strata_1d::<AnyFamily, true>,
        SetState::multijitter_2d::<AnyFamily, true>,
    ),
    requests!(
        SetState::strata_1d::<FieldFamily, false>,
        SetState::multijitter_2d::<FieldFamily, false>,
    ),
    requests!(
        SetState::strata_1d::<FieldFamily, true>,
        SetState::multijitter_2d::<FieldFamily, true>,
    ),
    requests!(
        SetState::strata_1d::<SmallFamily, false>,
        SetState::multijitter_2d::<SmallFamily, false>,
    ),
    requests!(
        SetState::strata_1d::<SmallFamily, true>,
        SetState::multijitter_2d::<SmallFamily, true>,
    ),
    requests!(SetState::orthogonal_1d, SetState::orthogonal_2d),
    requests!(SetState::ld_1d::<AnyFamily>, SetState::ld_2d::<AnyFamily>),
    requests!(
        SetState::ld_1d::<FieldFamily>,
        SetState::ld_2d::<FieldFamily>,
    ),
    requests!(
        SetState::ld_1d::<SmallFamily>,
        SetState::ld_2d::<SmallFamily>,
    ),
    requests!(
        SetState::sobol_1d::<AnyFamily, false>,
        SetState::sobol_2d::<AnyFamily, false>,
    ),
    requests!(
        SetState::sobol_1d::<FieldFamily, false>,
        SetState::sobol_2d::<FieldFamily, false>,
    ),
    requests!(
        SetState::sobol_1d::<SmallFamily, false>,
        SetState::sobol_2d::<SmallFamily, false>,
    ),
    // multijitter on square 2^K × 2^K grids (see `SetState::multijitter_square_2d`).
    requests!(
        SetState::strata_pow2_1d::<2, true, false>,
        SetState::multijitter_square_2d::<1, 2, true, false>,
    ),
    requests!(
        SetState::strata_pow2_1d::<2, true, true>,
        SetState::multijitter_square_2d::<1, 2, true, true>,
    ),
    requests!(
        SetState::strata_pow2_1d::<4, true, false>,
        SetState::multijitter_square_2d::<2, 4, true, false>,
    ),
    requests!(
        SetState::strata_pow2_1d::<4, true, true>,
        SetState::multijitter_square_2d::<2, 4, true, true>,
    ),
    requests!(
        SetState::strata_pow2_1d::<6, false, false>,
        SetState::multijitter_square_2d::<3, 6, false, false>,
    ),
    requests!(
        SetState::strata_pow2_1d::<6, false, true>,
        SetState::multijitter_square_2d::<3, 6, false, true>,
    ),
    // orthogonal, Bose arrays of p ≤ PRIME_MAX (see `SetState::orthogonal_bose_2d`).
    requests!(
        SetState::orthogonal_bose_1d::<0, false>,
        SetState::orthogonal_bose_2d::<0, false>,
    ),
    requests!(
        SetState::orthogonal_bose_1d::<0, true>,
        SetState::orthogonal_bose_2d::<0, true>,
    ),
    // sobol on 2^B-sample blocks, B = 1 … 5, and ldsampler on 4 and 16 samples (`Pow2`).
    requests!(
        SetState::sobol_1d::<Pow2<1>, false>,
        SetState::sobol_2d::<Pow2<1>, false>,
    ),
    requests!(
        SetState::sobol_1d::<Pow2<2>, false>,
        SetState::sobol_2d::<Pow2<2>, false>,
    ),
    requests!(
        SetState::sobol_1d::<Pow2<3>, false>,
        SetState::sobol_2d::<Pow2<3>, false>,
    ),
    requests!(
        SetState::sobol_1d::<Pow2<4>, false>,
        SetState::sobol_2d::<Pow2<4>, false>,
    ),
    requests!(
        SetState::sobol_1d::<Pow2<5>, false>,
        SetState::sobol_2d::<Pow2<5>, false>,
    ),
    requests!(SetState::ld_1d::<Pow2<2>>, SetState::ld_2d::<Pow2<2>>),
    requests!(SetState::ld_1d::<Pow2<4>>, SetState::ld_2d::<Pow2<4>>),
    // sobol's requests for samples of the first block (17 … 19 and 28 … 32 with `FIRST`).
    requests!(
        SetState::sobol_1d::<AnyFamily, true>,
        SetState::sobol_2d::<AnyFamily, true>,
    ),
    requests!(
        SetState::sobol_1d::<FieldFamily, true>,
        SetState::sobol_2d::<FieldFamily, true>,
    ),
    requests!(
        SetState::sobol_1d::<SmallFamily, true>,
        SetState::sobol_2d::<SmallFamily, true>,
    ),
    requests!(
        SetState::sobol_1d::<Pow2<1>, true>,
        SetState::sobol_2d::<Pow2<1>, true>,
    ),
    requests!(
        SetState::sobol_1d::<Pow2<2>, true>,
        SetState::sobol_2d::<Pow2<2>, true>,
    ),
    requests!(
        SetState::sobol_1d::<Pow2<3>, true>,
        SetState::sobol_2d::<Pow2<3>, true>,
    ),
    requests!(
        SetState::sobol_1d::<Pow2<4>, true>,
        SetState::sobol_2d::<Pow2<4>, true>,
    ),
    requests!(
        SetState::sobol_1d::<Pow2<5>, true>,
        SetState::sobol_2d::<Pow2<5>, true>,
    ),
    // orthogonal, Bose arrays of the primes in `BOSE_PRIMES`, p a constant.
    requests!(
        SetState::orthogonal_bose_1d::<2, false>,
        SetState::orthogonal_bose_2d::<2, false>,
    ),
    requests!(
        SetState::orthogonal_bose_1d::<2, true>,
        SetState::orthogonal_bose_2d::<2, true>,
    ),
    requests!(
        SetState::orthogonal_bose_1d::<3, false>,
        SetState::orthogonal_bose_2d::<3, false>,
    ),
    requests!(
        SetState::orthogonal_bose_1d::<3, true>,
        SetState::orthogonal_bose_2d::<3, true>,
    ),
    requests!(
        SetState::orthogonal_bose_1d::<5, false>,
        SetState::orthogonal_bose_2d::<5, false>,
    ),
    requests!(
        SetState::orthogonal_bose_1d::<5, true>,
        SetState::orthogonal_bose_2d::<5, true>,
    ),
    requests!(
        SetState::orthogonal_bose_1d::<7, false>,
        SetState::orthogonal_bose_2d::<7, false>,
    ),
    requests!(
        SetState::orthogonal_bose_1d::<7, true>,
        SetState::orthogonal_bose_2d::<7, true>,
    ),
    requests!(
        SetState::orthogonal_bose_1d::<11, false>,
        SetState::orthogonal_bose_2d::<11, false>,
    ),
    requests!(
        SetState::orthogonal_bose_1d::<11, true>,
        SetState::orthogonal_bose_2d::<11, true>,
    ),
    requests!(
        SetState::orthogonal_bose_1d::<13, false>,
        SetState::orthogonal_bose_2d::<13, false>,
    ),
    requests!(
        SetState::orthogonal_bose_1d::<13, true>,
        SetState::orthogonal_bose_2d::<13, true>,
    ),
    // orthogonal, Bose arrays: a sample's first request (see `SetState::orthogonal_bose_first_2d`),
    // for the entries 26, 27 and 43 … 54.
    requests!(first: SetState::orthogonal_bose_first_1d::<0, false>,
        SetState::orthogonal_bose_first_2d::<0, false>,),
    requests!(first: SetState::orthogonal_bose_first_1d::<0, true>,
        SetState::orthogonal_bose_first_2d::<0, true>,),
    requests!(first: SetState::orthogonal_bose_first_1d::<2, false>,
        SetState::orthogonal_bose_first_2d::<2, false>,),
    requests!(first: SetState::orthogonal_bose_first_1d::<2, true>,
        SetState::orthogonal_bose_first_2d::<2, true>,),
    requests!(first: SetState::orthogonal_bose_first_1d::<3, false>,
        SetState::orthogonal_bose_first_2d::<3, false>,),
    requests!(first: SetState::orthogonal_bose_first_1d::<3, true>,
        SetState::orthogonal_bose_first_2d::<3, true>,),
    requests!(first: SetState::orthogonal_bose_first_1d::<5, false>,
        SetState::orthogonal_bose_first_2d::<5, false>,),
    requests!(first: SetState::orthogonal_bose_first_1d::<5, true>,
        SetState::orthogonal_bose_first_2d::<5, true>,),
    requests!(first: SetState::orthogonal_bose_first_1d::<7, false>,
        SetState::orthogonal_bose_first_2d::<7, false>,),
    requests!(first: SetState::orthogonal_bose_first_1d::<7, true>,
        SetState::orthogonal_bose_first_2d::<7, true>,),
    requests!(first: SetState::orthogonal_bose_first_1d::<11, false>,
        SetState::orthogonal_bose_first_2d::<11, false>,),
    requests!(first: SetState::orthogonal_bose_first_1d::<11, true>,
        SetState::orthogonal_bose_first_2d::<11, true>,),
    requests!(first: SetState::orthogonal_bose_first_1d::<13, false>,
        SetState::orthogonal_bose_first_2d::<13, false>,),
    requests!(first: SetState::orthogonal_bose_first_1d::<13, true>,
        SetState::orthogonal_bose_first_2d::<13, true>,),
];

/// The primes whose Bose arrays have requests of their own (p² = 4 … 169 samples).
const BOSE_PRIMES: [u32; 6] = [2, 3, 5, 7, 11, 13];

/// An entry of [`REQUESTS`], kept in a [`Layout`] (no bounds check per sample), compared and
/// shown by its index there.
#[derive(Clone, Copy)]
struct Requests {
    index: u8,
    one: Request1d,
    two: Request2d,
    vertex: RequestVertex,
}

impl Requests {
    fn at(index: u8) -> Requests {
        let (one, two, vertex) = REQUESTS[index as usize];
        Requests {
            index,
            one,
            two,
            vertex,
        }
    }
}

/// A [`Sampler`] constructor for one kind of pattern (see [`Sampler::in_pattern`]), compared and
/// shown by which it is.
#[derive(Clone, Copy)]
struct Make {
    index: u8,
    make: MakeFn,
}

/// A [`Make`]'s constructor: (mixed seed, layout, pixel, sample) → sample.
type MakeFn = fn(u64, &'static Layout, u64, u32) -> Sampler;

impl Make {
    /// The constructor of `kind`'s samples (`bose`: a Bose array of p ≤ [`PRIME_MAX`]
    /// symbols, specialized for the primes of [`BOSE_PRIMES`]).
    fn of(kind: Stratification, bose: bool, p: u32) -> Make {
        let (index, make): (u8, MakeFn) = match kind {
            Stratification::Orthogonal { .. } if bose => match p {
                2 => (3, Sampler::in_pattern_bose::<2>),
                3 => (4, Sampler::in_pattern_bose::<3>),
                5 => (5, Sampler::in_pattern_bose::<5>),
                7 => (6, Sampler::in_pattern_bose::<7>),
                11 => (7, Sampler::in_pattern_bose::<11>),
                13 => (8, Sampler::in_pattern_bose::<13>),
                _ => (2, Sampler::in_pattern_bose::<0>),
            },
            Stratification::Orthogonal { .. } | Stratification::LowDiscrepancy => {
                (1, Sampler::in_pattern_fixed)
            }
            Stratification::Sobol => (9, Sampler::in_pattern_sobol),
            _ => (0, Sampler::in_pattern_set),
        };
        Make { index, make }
    }
}

impl PartialEq for Make {
    fn eq(&self, other: &Make) -> bool {
        self.index == other.index
    }
}

impl Eq for Make {}

impl std::fmt::Debug for Make {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Make({})", self.index)
    }
}

impl PartialEq for Requests {
    fn eq(&self, other: &Requests) -> bool {
        self.index == other.index
    }
}

impl Eq for Requests {}

impl std::fmt::Debug for Requests {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Requests({})", self.index)
    }
}

/// The requests of sobol's samples in the first block of indices (see `SetState::sobol`), and
/// of a Bose sample's first request, by the index of the pattern's requests in [`REQUESTS`];
/// the same index for other kinds.
const fn first_block_requests(requests: u8) -> u8 {
    match requests {
        17..=19 => requests + 18,
        28..=32 => requests + 10,
        // orthogonal (Bose): the requests of a sample's first request.
        26..=27 => requests + 29,
        43..=54 => requests + 14,
        _ => requests,
    }
}

/// The index in [`REQUESTS`] of a kind's request functions (by family and jitter; `a`, `b` the
/// multijitter grid's columns and rows, `range0` the size of range 0).
fn requests(kind: Stratification, family: u8, a: u32, b: u32, range0: u32) -> u8 {
    let variant = 2 * family + jittered(kind) as u8;
    match kind {
        Stratification::Independent => 0,
        Stratification::Stratified { .. } => 1 + variant,
        // Square grids of 2, 4 or 8 columns have requests with their sizes as constants (the
        // same values as the general ones: the same families, keys and tables).
        Stratification::Multijitter { .. }
            if a == b && matches!((a, family), (2 | 4, 2) | (8, 1)) =>
        {
            20 + 2 * a.trailing_zeros() as u8 - 2 + jittered(kind) as u8
        }
        Stratification::Multijitter { .. } => 7 + variant,
        Stratification::Orthogonal { strength: 2, .. } if a <= PRIME_MAX => {
            match BOSE_PRIMES.iter().position(|&q| q == a) {
                Some(i) => 43 + 2 * i as u8 + jittered(kind) as u8,
                None => 26 + jittered(kind) as u8,
            }
        }
        Stratification::Orthogonal { .. } => 13,
        Stratification::LowDiscrepancy if family == 2 && matches!(range0, 4 | 16) => {
            33 + (range0 == 16) as u8
        }
        Stratification::LowDiscrepancy => 14 + family,
        Stratification::Sobol if family == 2 => 27 + range0.trailing_zeros() as u8,
        Stratification::Sobol => 17 + family,
    }
}

/// wyrand's increment (Wang Yi 2019, "wyhash"; also its hash key below).
const WY: u64 = 0xa076_1d64_78bd_642f;

/// wyrand's output for the state `s`: the two halves of the 128-bit product s·(s ⊕ k), XORed.
/// A generator that passes BigCrush and PractRand, at one multiplication per 64 bits.
#[inline(always)]
fn wymix(s: u64) -> u64 {
    let t = s as u128 * (s ^ 0xe703_7ed1_a0b4_28db) as u128;
    (t >> 64) as u64 ^ t as u64
}

/// The jitter key of sample `index` of the set `seed` (see [`jitter`]): wyrand's output for an
/// index-dependent state (one multiplication).
#[inline(always)]
fn sample_key(seed: u64, index: u32) -> u64 {
    wymix(seed ^ (index as u64 + 1).wrapping_mul(0xd1b5_4a32_d192_ed03))
}

/// The jitter of an unjittered sample: both halves 1/2.
const CENTRE: u64 = 0x8000_0000_8000_0000;

/// The 64 jitter bits of a request whose dimension hash is `h`, for the sample whose jitter key
/// is `key` (high half: x, low half: y), or [`CENTRE`] without jitter. The key tells the samples
/// of a set apart, the hash the dimensions.
#[inline(always)]
fn jitter(h: u64, key: u64, on: bool) -> u64 {
    if on { wymix(h ^ key) } else { CENTRE }
}

/// [`jitter`] for the Bose requests: wyhash's `mum` of the dimension hash and the sample's key
/// (the two halves of their 128-bit product, XORed; Wang Yi 2019), without wyrand's own
/// state mixing: both are already wyrand outputs, independent of each other, so their product
/// needs no further scrambling, and `mum` is wyhash's step for combining two such words. For a
/// dimension (h fixed) the samples' jitters are then a fixed function of independent keys,
/// for a sample (key fixed) of independent hashes. Three instructions fewer than [`jitter`]
/// (no XOR of the two, no constant, the key a memory operand of the multiplication).
#[inline(always)]
fn bose_jitter(h: u64, key: u64, on: bool) -> u64 {
    if on {
        let t = h as u128 * key as u128;
        (t >> 64) as u64 ^ t as u64
    } else {
        CENTRE
    }
}

const ONE_MINUS_EPS: f32 = 1.0 - 1.0 / 16_777_216.0;

/// (stratum + jitter) / strata, the jitter being the top 24 bits of `bits` and `inv` the bits of
/// 2^−24 / strata: exact in double precision below 2^29 strata, and kept below 1 (the rounding to
/// float may reach it).
#[inline(always)]
fn cell(stratum: u32, bits: u32, inv: u64) -> f32 {
    // Below 2^56: a signed conversion (one instruction; the unsigned one takes several).
    let fixed = ((stratum as u64) << 24 | (bits >> 8) as u64) as i64;
    ((fixed as f64 * f64::from_bits(inv)) as f32).min(ONE_MINUS_EPS)
}

/// [`cell`] in single precision, `inv` = 2^−24 / strata rounded to f32: the fixed-point value
/// rounds to f32, then the product, so the result may differ from [`cell`]'s by an ulp or two
/// (not at all for a power of two of strata); an ulp of a value below 1 is at most 2^−24 of
/// the unit interval. One conversion fewer than [`cell`].
#[inline(always)]
fn cell_single(stratum: u32, bits: u32, inv: f32) -> f32 {
    // Below 2^56: a signed conversion, as in `cell`.
    let fixed = ((stratum as u64) << 24 | (bits >> 8) as u64) as i64;
    (fixed as f32 * inv).min(ONE_MINUS_EPS)
}

/// [`cell`] for 2^`B` strata, in single precision: the fixed-point value rounds to f32 once and
/// the power-of-two scaling is exact, so the result is [`cell`]'s to the bit (which rounds the
/// exact double once), at one conversion fewer.
#[inline(always)]
fn cell_pow2<const B: u32>(stratum: u32, bits: u32) -> f32 {
    let fixed = ((stratum as u64) << 24 | (bits >> 8) as u64) as i64;
    let inv = 1.0 / (16_777_216.0 * (1u64 << B) as f32);
    (fixed as f32 * inv).min(ONE_MINUS_EPS)
}

/// [`cell_single`] of a 2D request's two cells (x: `sx`, `bx`; y: `sy`, `by`) as one vector
/// conversion, multiplication and minimum, where both strata are below 2^7 (the fixed-point
/// values then fit 31 bits, a signed 32-bit lane): the same roundings, so the same values,
/// at two instructions fewer than two scalar [`cell_single`]s.
#[inline(always)]
fn cell_single_pair(sx: u32, bx: u32, sy: u32, by: u32, inv: f32) -> glam::Vec2 {
    use wide::bytemuck::cast;
    use wide::{f32x4, i32x4, u64x2};
    debug_assert!(sx < 1 << 7 && sy < 1 << 7);
    let (fx, fy) = (sx << 24 | bx >> 8, sy << 24 | by >> 8);
    let fixed: i32x4 = cast(u64x2::from_array([fx as u64 | (fy as u64) << 32, 0]));
    // Not splats (the upper lanes are unused), so that the constants are operands in memory
    // rather than broadcast to registers first; no NaN to handle (`fast_min`).
    let f = (fixed.round_float() * f32x4::from_array([inv, inv, 1.0, 2.0]))
        .fast_min(f32x4::from_array([ONE_MINUS_EPS, ONE_MINUS_EPS, 1.0, 2.0]));
    let [x, y, _, _] = f.to_array();
    glam::Vec2::new(x, y)
}

/// A 32-bit integer hash (Wellons' "lowbias32", 2018): derives a further scrambling seed from
/// one that already comes out of [`mix64`].
#[inline(always)]
fn hash32(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^ (x >> 16)
}

/// How a sample request shuffles range r of its pattern: through [`Pattern::shuffle`] (any
/// family), or, where the pattern's ranges are all GF(2^k) and need no fresh bits
/// (`Pattern::fields`), straight through the field tables.
trait Family {
    /// Whether shuffled indices are below 2^[`FIELD_BITS`] (they are for fields).
    const SMALL: bool;
    /// Range 0's size where it is known at compile time ([`Pow2`]), else 0.
    const RANGE0: u32 = 0;
    fn shuffle(pat: &Layout, r: usize, i: u32, h: u64, bits: &mut u64) -> u32;
}

struct AnyFamily;
struct FieldFamily;
struct SmallFamily;
/// `SmallFamily` for a range 0 of 2^B ≤ 2^[`SMALL_BITS`] elements, its constants known at
/// compile time (the same permutations: see [`pow2_shuffle`]).
struct Pow2<const B: u32>;

impl<const B: u32> Family for Pow2<B> {
    const SMALL: bool = true;
    const RANGE0: u32 = 1 << B;
    #[inline(always)]
    fn shuffle(_pat: &Layout, _r: usize, i: u32, _h: u64, bits: &mut u64) -> u32 {
        pow2_shuffle::<B, true>(i, bits)
    }
}

impl Family for AnyFamily {
    const SMALL: bool = false;
    #[inline(always)]
    fn shuffle(pat: &Layout, r: usize, i: u32, h: u64, bits: &mut u64) -> u32 {
        pat.shuffle(r, i, h, bits)
    }
}

impl Family for SmallFamily {
    const SMALL: bool = true;
    #[inline(always)]
    fn shuffle(pat: &Layout, r: usize, i: u32, _h: u64, bits: &mut u64) -> u32 {
        // Key c = e·2^k + b, uniform over the (2^k − 1)·2^k keys: one draw, one load.
        let [keys, offset, k] = pat.small[r];
        let c = draw(bits, keys as u64);
        SMALL[(offset + (c << k) + i) as usize & (SMALL_LEN - 1)] as u32
    }
}

impl Family for FieldFamily {
    const SMALL: bool = true;
    #[inline(always)]
    fn shuffle(pat: &Layout, r: usize, i: u32, _h: u64, bits: &mut u64) -> u32 {
        let [order, log, exp] = pat.field[r];
        let e = draw(bits, order as u64);
        let b = draw(bits, order as u64 + 1);
        field_apply(log, exp, i, e, b)
    }
}

/// `i` (below 2^B) shuffled by an affine map of GF(2^B) whose key is drawn from `bits`: what
/// `SmallFamily` (`TABLE`, B ≤ [`SMALL_BITS`]) or `FieldFamily` compute for such a range, with
/// the range's constants known at compile time.
#[inline(always)]
fn pow2_shuffle<const B: u32, const TABLE: bool>(i: u32, bits: &mut u64) -> u32 {
    let order = (1u32 << B) - 1;
    if TABLE {
        let c = draw(bits, (order as u64) << B);
        SMALL[(small_offset(B) as u32 + (c << B) + i) as usize & (SMALL_LEN - 1)] as u32
    } else {
        let e = draw(bits, order as u64);
        let b = draw(bits, order as u64 + 1);
        field_apply(
            field_log_offset(B) as u32,
            field_exp_offset(B) as u32,
            i,
            e,
            b,
        )
    }
}

impl SetState {
    /// Sample `index` of the set `seed` selects, answering with `requests` (the pattern's, or for
    /// sobol's first block `Layout::first`).
    #[inline(always)]
    fn new(
        pattern: &'static Layout,
        index: u32,
        seed: u64,
        requests: &Requests,
        fixed: Fixed,
    ) -> SetState {
        // Sobol does not jitter.
        let key = match pattern.kind {
            Stratification::Sobol => 0,
            _ => sample_key(seed, index),
        };
        SetState::keyed(pattern, index, seed, requests, fixed, key)
    }

    /// [`SetState::new`] with the jitter key `key` (for the kinds known to jitter, with no test
    /// of the kind).
    #[inline(always)]
    fn keyed(
        pattern: &'static Layout,
        index: u32,
        seed: u64,
        requests: &Requests,
        (fixed, sym, steps): Fixed,
        key: u64,
    ) -> SetState {
        let Requests {
            one, two, vertex, ..
        } = *requests;
        SetState {
            pattern,
            index,
            seed,
            stream: seed,
            dim: 0,
            key,
            fixed,
            sym,
            steps,
            one,
            two,
            vertex,
        }
    }

    /// [`Fixed`] for the row `f` = [row, a0, a1] of a Bose array of p symbols: the symbols of
    /// columns 0 and 1 (a1, a0; see [`SetState::bose_column_symbol`]) and the steps a1 and
    /// 2·a1 mod p.
    #[inline(always)]
    fn bose_fixed(p: u32, f: [u32; 3]) -> Fixed {
        let a1 = f[2];
        let a1x2 = if 2 * a1 >= p { 2 * a1 - p } else { 2 * a1 };
        (f, [a1, f[1]], [a1, a1x2])
    }

    /// `fixed` and `sym` for orthogonal and ldsampler.
    #[inline(always)]
    fn fixed(pattern: &Layout, index: u32, seed: u64) -> Fixed {
        if let Stratification::Orthogonal { .. } = pattern.kind {
            let p = pattern.a;
            let f = if pattern.b == 2 && p <= PRIME_MAX {
                let [a1, a0, _, _] = bose_row(p, pattern.bose_rows, index, seed);
                [a0 * p + a1, a0, a1]
            } else {
                let h = mix64(seed ^ 0x6a09_e667_f3bc_c909);
                let row = pattern.shuffle(0, index, h, &mut h.clone());
                [row, row / p, row % p]
            };
            SetState::bose_fixed(p, f)
        } else {
            let h = mix64(seed ^ 0xbb67_ae85_84ca_a73b);
            (
                [h as u32, (h >> 32) as u32, hash32(h as u32 ^ 0x68bc_21eb)],
                [0; 2],
                [0; 2],
            )
        }
    }

    /// 64 hashed bits for dimension `dim` of this set, shared by all its samples: wyrand's
    /// output for the set's stream (its seed advanced by dim + 1 increments).
    #[inline(always)]
    fn dim_hash(&self, dim: u32) -> u64 {
        wymix(self.seed.wrapping_add((dim as u64 + 1).wrapping_mul(WY)))
    }

    /// This request's dimension hash ([`SetState::dim_hash`] of the next dimension, advancing
    /// `stream` rather than multiplying out the dimension).
    #[inline(always)]
    fn next_dim(&mut self) -> u64 {
        self.stream = self.stream.wrapping_add(WY);
        wymix(self.stream)
    }

    /// Not a pattern (`Pattern::new` has none for `independent`); uniform values all the same.
    fn uniform_1d(&mut self) -> f32 {
        let h = self.next_dim();
        bits_to_unit((jitter(h, self.key, true) >> 32) as u32)
    }

    fn uniform_2d(&mut self) -> glam::Vec2 {
        let h = self.next_dim();
        let j = jitter(h, self.key, true);
        glam::Vec2::new(bits_to_unit((j >> 32) as u32), bits_to_unit(j as u32))
    }

    /// stratified and multijitter, 1D: N strata.
    fn strata_1d<F: Family, const J: bool>(&mut self) -> f32 {
        let h = self.next_dim();
        let pat = &self.pattern;
        let p = F::shuffle(pat, 0, self.index, h, &mut h.clone());
        cell(p, (jitter(h, self.key, J) >> 32) as u32, pat.inv[0])
    }

    fn stratified_2d<F: Family, const J: bool>(&mut self) -> glam::Vec2 {
        let h = self.next_dim();
        let pat = &self.pattern;
        let r = pat.columns;
        let p = F::shuffle(pat, 0, self.index, h, &mut h.clone());
        let (x, y) = (p % r, p / r);
        let j = jitter(h, self.key, J);
        glam::Vec2::new(
            cell(x, (j >> 32) as u32, pat.inv[1]),
            cell(y, j as u32, pat.inv[1]),
        )
    }

    /// Kensler 2013, §3 (correlated multi-jittering): cell (x, y) of an m×n grid, and inside it
    /// the sub-cell given by permutations of the column and row indices that every sample of
    /// the same column (row) shares.
    fn multijitter_2d<F: Family, const J: bool>(&mut self) -> glam::Vec2 {
        let h = self.next_dim();
        let pat = &self.pattern;
        let (m, rows) = (pat.columns, pat.b);
        let mut bits = h;
        let s = F::shuffle(pat, 0, self.index, h, &mut bits);
        let (x, y) = (s % m, s / m);
        let m = m.get();
        let sx = F::shuffle(pat, 1, x, h, &mut bits);
        let sy = F::shuffle(pat, 2, y, h, &mut bits);
        let j = jitter(h, self.key, J);
        glam::Vec2::new(
            cell(x * rows + sy, (j >> 32) as u32, pat.inv[0]),
            cell(y * m + sx, j as u32, pat.inv[0]),
        )
    }

    /// [`SetState::multijitter_2d`] on a 2^K × 2^K grid (`K2` = 2K), every range a field
    /// (`TABLE`: all small, as `SmallFamily`; else as `FieldFamily`): the sizes, table offsets
    /// and 1/N are constants, and the grid's division a shift.
    fn multijitter_square_2d<const K: u32, const K2: u32, const TABLE: bool, const J: bool>(
        &mut self,
    ) -> glam::Vec2 {
        let h = self.next_dim();
        let mut bits = h;
        let s = pow2_shuffle::<K2, TABLE>(self.index, &mut bits);
        let mask = (1 << K) - 1;
        let (x, y) = (s & mask, s >> K);
        let sx = pow2_shuffle::<K, TABLE>(x, &mut bits);
        let sy = pow2_shuffle::<K, TABLE>(y, &mut bits);
        let j = jitter(h, self.key, J);
        glam::Vec2::new(
            cell_pow2::<K2>(x << K | sy, (j >> 32) as u32),
            cell_pow2::<K2>(y << K | sx, j as u32),
        )
    }

    /// [`SetState::strata_1d`] for a set of 2^B samples (fields: see
    /// [`SetState::multijitter_square_2d`]).
    fn strata_pow2_1d<const B: u32, const TABLE: bool, const J: bool>(&mut self) -> f32 {
        let h = self.next_dim();
        let p = pow2_shuffle::<B, TABLE>(self.index, &mut h.clone());
        cell_pow2::<B>(p, (jitter(h, self.key, J) >> 32) as u32)
    }

    fn orthogonal_1d(&mut self) -> f32 {
        let d = self.dim;
        self.dim += 1;
        let h = self.dim_hash(d);
        let j = jitter(h, self.key, self.pattern.jitter);
        self.orthogonal(d, d + 1, (j >> 32) as u32, h)
    }

    /// Two consecutive columns of the orthogonal array, as Mitsuba.
    fn orthogonal_2d(&mut self) -> glam::Vec2 {
        let d = self.dim;
        self.dim += 2;
        let h = self.dim_hash(d);
        let j = jitter(h, self.key, self.pattern.jitter);
        let u = self.orthogonal(d, d + 1, (j >> 32) as u32, h);
        let v = self.orthogonal(d + 1, d, j as u32, self.dim_hash(d + 1));
        glam::Vec2::new(u, v)
    }

    /// Column `c`'s symbol in the sample's row of Bose's OA(p², p + 1, p, 2), whose digits are
    /// a0, a1: a1 for column 0 (the "infinite" column), a0 + (c − 1)·a1 mod p after it (as
    /// Mitsuba, with its columns 0 and 1 swapped: any bijection of the rows keeps their pair
    /// law; past column p the columns repeat with period p, as Mitsuba's). From column 1 on the
    /// symbols are an arithmetic progression of step a1, which the requests keep in `sym` (the
    /// next two columns' symbols), so that a column costs an addition and one conditional
    /// subtraction, with no test of the column number.
    #[inline(always)]
    fn bose_column_symbol(p: NonZeroU32, [a0, a1]: [u32; 2], c: u32) -> u32 {
        match c {
            0 => a1,
            _ => (a0 + ((c - 1) % p) * a1) % p,
        }
    }

    /// A column's value in [0, 1) from its symbol `u` and its partner's `v` (below 2p, taken mod
    /// p): stratum π(u), sub-stratum π′(v), both affine maps of GF(p) from [`PRIME`], their keys
    /// drawn from the hash bits `bits`.
    #[inline(always)]
    fn bose_column<const P: u32>(&self, u: u32, v: u32, bits: &mut u64, jitter: u32) -> f32 {
        if P > 0 && P <= PAIRED_MAX {
            // Both keys as one number (the same two keys, see [`PAIRED`]): the stratum's map α
            // and the sub-stratum's β of one key pair, p·α(u) from u's entry of PAIRED[0] and
            // β(v) from v's.
            let keys = const { (P * P.saturating_sub(1)) as u64 };
            let off = const { paired_offset(P) as u32 };
            let row = off + draw(bits, keys * keys) * 2 * P;
            let t = &PAIRED[0];
            let stratum = t[(row + u) as usize & (PAIRED_LEN - 1)] as u32 & 0xff;
            let sub = t[(row + v) as usize & (PAIRED_LEN - 1)] as u32 >> 8;
            return cell_single(stratum + sub, jitter, self.bose_inv::<P>());
        }
        let [keys, offset, p, stride] = self.bose::<P>();
        let mut perm = |x: u32| {
            let c = draw(bits, keys as u64);
            PRIME[(offset + c * stride + x) as usize & (PRIME_LEN - 1)] as u32
        };
        let stratum = perm(u);
        let sub = perm(v);
        cell_single(stratum * p + sub, jitter, self.bose_inv::<P>())
    }

    /// The pattern's [`PRIME`] parameters (`Layout::bose`): constants for the requests
    /// specialized for p = `P` (0: any p, read from the layout).
    #[inline(always)]
    fn bose<const P: u32>(&self) -> [u32; 4] {
        if P > 0 {
            const { [P * P.saturating_sub(1), prime_offset(P) as u32, P, 2 * P] }
        } else {
            self.pattern.bose
        }
    }

    /// `z` − p if z ≥ p (p = `P`, or the pattern's for 0): for z below 3p, a number below 2p
    /// that is z mod p (the rows of [`PRIME`] take symbols below 2p).
    #[inline(always)]
    fn reduce_p<const P: u32>(&self, z: u32) -> u32 {
        let p = if P > 0 { P } else { self.pattern.a };
        if z >= p { z - p } else { z }
    }

    /// [`SetState::orthogonal_1d`] for a Bose array of p ≤ [`PRIME_MAX`] (tabulated
    /// permutations): column d, its sub-stratum from column d + 1's symbol (any other column
    /// makes each column alone stratified into p² intervals; Jarosz et al. 2019, §5). `P`: the
    /// prime, where the requests are specialized for it (0: any). Past a sample's first request
    /// (see [`SetState::orthogonal_bose_first_2d`]), `sym[0]` is s = column d's symbol − a1
    /// (mod p, below p), so that columns d and d + 1 are s + a1 and s + 2·a1 (below 2p).
    fn orthogonal_bose_1d<const P: u32, const J: bool>(&mut self) -> f32 {
        let s = self.sym[0];
        let (u, v) = (s + self.steps[0], s + self.steps[1]);
        self.sym[0] = self.reduce_p::<P>(u);
        self.bose_1d::<P, J>(u, v)
    }

    /// Column d of [`SetState::orthogonal_bose_1d`] from its symbol `u` and its partner's `v`.
    #[inline(always)]
    fn bose_1d<const P: u32, const J: bool>(&mut self, u: u32, v: u32) -> f32 {
        // `stream` is the seed advanced by one increment per column: dim_hash(d).
        let h = self.next_dim();
        // The low half of the jitter bits (a 2D request takes both).
        let j = bose_jitter(h, self.key, J);
        self.bose_column::<P>(u, v, &mut h.clone(), j as u32)
    }

    /// [`SetState::orthogonal_2d`] for a Bose array of p ≤ [`PRIME_MAX`]: columns d and d + 1,
    /// each other's partners (the 2D projection is then Kensler's correlated multi-jitter: each
    /// column's sub-strata a random permutation of the other's strata). Mitsuba pairs an odd
    /// column with the one before it instead (its 2D requests are two 1D ones); either partner
    /// gives each column p² strata and the pair a p×p grid. Symbols as in
    /// [`SetState::orthogonal_bose_1d`].
    fn orthogonal_bose_2d<const P: u32, const J: bool>(&mut self) -> glam::Vec2 {
        let s = self.sym[0];
        let (u, v) = (s + self.steps[0], s + self.steps[1]);
        self.sym[0] = self.reduce_p::<P>(v);
        self.bose_2d::<P, J>(u, v)
    }

    /// Columns d, d + 1 of [`SetState::orthogonal_bose_2d`] from their symbols `u`, `v`.
    #[inline(always)]
    fn bose_2d<const P: u32, const J: bool>(&mut self, u: u32, v: u32) -> glam::Vec2 {
        // One hash for both columns' four keys (at most 9 bits each for p ≤ 23, so that the last
        // is drawn with 37 bits of precision left, see `draw`), the stream advanced past both.
        self.stream = self.stream.wrapping_add(WY);
        let h = self.next_dim();
        let j = bose_jitter(h, self.key, J);
        let (nx, ny) = self.bose_cells::<P>(u, v, h);
        let inv = self.bose_inv::<P>();
        if P > 0 && P * P < 1 << 7 {
            return cell_single_pair(nx, (j >> 32) as u32, ny, j as u32, inv);
        }
        glam::Vec2::new(
            cell_single(nx, (j >> 32) as u32, inv),
            cell_single(ny, j as u32, inv),
        )
    }

    /// A Bose sample's first request (columns 0 and 1 are a1 and a0, out of the progression:
    /// `sym` holds them), which then sets `sym[0]` for the progression (a0 for column 2 =
    /// a0 + a1; a0 − a1 after a 1D request, for column 1 = a0) and hands the sample over to
    /// [`SetState::orthogonal_bose_1d`] and `_2d`, so that those test nothing.
    fn orthogonal_bose_first_1d<const P: u32, const J: bool>(&mut self) -> f32 {
        let [u, a0] = self.sym;
        self.sym[0] = self.reduce_p::<P>(a0 + self.bose::<P>()[2] - self.steps[0]);
        self.steady::<P, J>();
        self.bose_1d::<P, J>(u, a0)
    }

    /// See [`SetState::orthogonal_bose_first_1d`].
    fn orthogonal_bose_first_2d<const P: u32, const J: bool>(&mut self) -> glam::Vec2 {
        let [u, v] = self.sym;
        // v = a0, below p.
        self.sym[0] = v;
        self.steady::<P, J>();
        self.bose_2d::<P, J>(u, v)
    }

    /// Past a Bose sample's first request: the requests of the progression.
    #[inline(always)]
    fn steady<const P: u32, const J: bool>(&mut self) {
        (self.one, self.two, self.vertex) = requests!(
            SetState::orthogonal_bose_1d::<P, J>,
            SetState::orthogonal_bose_2d::<P, J>
        );
    }

    /// The numbers of the cells (of p²) of columns d and d + 1 of a 2D request whose symbols
    /// are `u`, `v` (below 2p) and whose hash is `h`: p·α_d(u) + β_d(v) and p·α_{d+1}(v) +
    /// β_{d+1}(u), the four affine maps' keys drawn from `h` in the order α_d, β_{d+1}, β_d,
    /// α_{d+1} (by [`PAIRED`] for p ≤ [`PAIRED_MAX`] known at compile time, which draws them two
    /// at a time, the same numbers).
    #[inline(always)]
    fn bose_cells<const P: u32>(&self, u: u32, v: u32, h: u64) -> (u32, u32) {
        let mut bits = h;
        if P > 0 && P <= PAIRED_MAX {
            let keys = const { (P * P.saturating_sub(1)) as u64 };
            let off = const { paired_offset(P) as u32 };
            let mut pair = |t: &[u16; PAIRED_LEN], x: u32| {
                let c = draw(&mut bits, keys * keys);
                t[(off + c * 2 * P + x) as usize & (PAIRED_LEN - 1)] as u32
            };
            let n = pair(&PAIRED[0], u) + pair(&PAIRED[1], v);
            return (n & 0xff, n >> 8);
        }
        let [keys, offset, p, stride] = self.bose::<P>();
        let mut perm = |x: u32| {
            let c = draw(&mut bits, keys as u64);
            PRIME[(offset + c * stride + x) as usize & (PRIME_LEN - 1)] as u32
        };
        let (su, tu) = (perm(u), perm(u));
        let (tv, sv) = (perm(v), perm(v));
        (su * p + tv, sv * p + tu)
    }

    /// 2^−24 / p² for [`cell_single`]: `Layout::inv[0]` rounded to f32, a constant for p =
    /// `P` > 0.
    #[inline(always)]
    fn bose_inv<const P: u32>(&self) -> f32 {
        if P > 0 {
            // The same expression as `Layout::inv[0]`'s, so the same bits.
            const { (1.0 / (16_777_216.0 * (P * P) as f64)) as f32 }
        } else {
            f64::from_bits(self.pattern.inv[0]) as f32
        }
    }
    fn ld_1d<F: Family>(&mut self) -> f32 {
        let h = self.next_dim();
        let i = F::shuffle(self.pattern, 0, self.index, h, &mut h.clone());
        bits_to_unit(ld_point::<F>(i)[0] ^ self.fixed[0])
    }

    /// The first 4^k points of (van der Corput, Sobol dimension 2) form a (0, 2k, 2)-net in base
    /// 2; XOR (random digit) scrambling keeps that.
    fn ld_2d<F: Family>(&mut self) -> glam::Vec2 {
        let h = self.next_dim();
        let i = F::shuffle(self.pattern, 0, self.index, h, &mut h.clone());
        let [x, y] = ld_point::<F>(i);
        glam::Vec2::new(
            bits_to_unit(x ^ self.fixed[1]),
            bits_to_unit(y ^ self.fixed[2]),
        )
    }

    /// A 1D request: the x axis (van der Corput) of the dimension's point, scrambled in scalar
    /// code (see [`owen_unit`]). `FIRST`: the sample is known to lie in the first block of
    /// indices (see [`SetState::sobol`]).
    fn sobol_1d<F: Family, const FIRST: bool>(&mut self) -> f32 {
        let (lanes, h) = self.sobol::<F, FIRST>();
        owen_unit(lanes as u32, h as u32)
    }

    /// The point (van der Corput, Sobol 2) at the sample's shuffled index, Owen-scrambled per
    /// axis by hashing (Burley 2020, §3), both axes at once (see [`owen_pair`]); seeds differ
    /// per dimension. The dimension's hash h seeds x's scramble (its low 32 bits); y's seed is a
    /// wyrand output of h (one more multiplication), not a function of h as simple as the index
    /// key is. (Taking the key from the high half of h's wyrand product and y's seed from h's
    /// high half instead, saving that multiplication, doubled relMSE at 64 spp on the sampler
    /// scene; presumably because the product's top bits follow the stream's, which differ
    /// between dimensions by a near-constant step, relating the dimensions' permutations — not
    /// tested further.)
    fn sobol_2d<F: Family, const FIRST: bool>(&mut self) -> glam::Vec2 {
        let (lanes, h) = self.sobol::<F, FIRST>();
        let [x, y] = owen_pair(lanes, h, wymix(h ^ FRESH[1]) as u32);
        glam::Vec2::new(x, y)
    }

    /// The next dimension's point as [`sobol_lanes`] (the bit-reversed axes, the scramble's
    /// first step applied), and the dimension's hash h, which keys the index permutation (its
    /// top bits).
    ///
    /// The index: a random permutation inside each aligned block of 2^m indices, 2^m the set
    /// size rounded up to a power of two, new for every block. A block of 2^m indices of a
    /// (0,2)-sequence is a (0, m, 2)-net, and so is any aligned union of blocks (the first
    /// 2^(m+j) samples); the permutation decorrelates the dimensions. (An Owen-scrambled index,
    /// which would keep every 2^k prefix a net, left the dimensions correlated: relMSE 1.02×
    /// Mitsuba's multijitter at 64 spp on the sampler scene, against 0.88× this way.) Its key
    /// is drawn from h (the first block) or from a hash of h and the block. `FIRST`: the
    /// sample's index is in the first block (the requests chosen for such samples, see
    /// `Sampler::in_pattern`), which then needs no test per request.
    #[inline(always)]
    fn sobol<F: Family, const FIRST: bool>(&mut self) -> (u64, u64) {
        let h = self.next_dim();
        let key = h;
        let w = if F::RANGE0 > 0 {
            F::RANGE0 - 1
        } else {
            self.pattern.ranges[0] - 1
        };
        let block = self.index & !w;
        debug_assert!(!FIRST || block == 0);
        let lanes = if FIRST || block == 0 {
            let j = F::shuffle(self.pattern, 0, self.index, key, &mut key.clone());
            if F::RANGE0 > 0 && F::RANGE0 <= 256 {
                // Pow2: j < 32.
                SOBOL_PAIRS[j as usize & 0xff]
            } else {
                sobol_lanes(j)
            }
        } else {
            self.sobol_later_block::<F>(key, block, w)
        };
        (lanes, h)
    }

    /// [`SetState::sobol`]'s lanes past the first block (renders beyond the planned count), out
    /// of line: the first block's path then needs no saved registers.
    #[cold]
    #[inline(never)]
    fn sobol_later_block<F: Family>(&self, key: u64, block: u32, w: u32) -> u64 {
        let mut bits = mix64(key ^ (block as u64).wrapping_mul(WY));
        sobol_lanes(block | F::shuffle(self.pattern, 0, self.index & w, key, &mut bits))
    }

    /// The Sobol index sample `index` takes in a dimension whose index key is `key`, as
    /// [`SetState::sobol`] computes it in two paths: the reference its tests check it against.
    #[cfg(test)]
    fn sobol_index<F: Family>(&self, key: u64) -> u32 {
        let w = if F::RANGE0 > 0 {
            F::RANGE0 - 1
        } else {
            self.pattern.ranges[0] - 1
        };
        let block = self.index & !w;
        let mut bits = if block == 0 {
            key
        } else {
            mix64(key ^ (block as u64).wrapping_mul(WY))
        };
        block | F::shuffle(self.pattern, 0, self.index & w, key, &mut bits)
    }

    /// Column `j` of an orthogonal-array-based Latin hypercube for this sample (Jarosz et al.
    /// 2019, §4–5), jittered by the top 24 bits of `jitter`, `h` the column's hash: the sample is row
    /// `permute(index)` of the array (the same row in every column); the column's symbol picks
    /// the coarse stratum and the symbol of column `partner` (Bose; ≠ j) the sub-stratum, so
    /// each column alone is stratified into p² (Bose) or p^t (Bush) intervals.
    #[inline(always)]
    fn orthogonal(&self, j: u32, partner: u32, jitter: u32, h: u64) -> f32 {
        let pat = &self.pattern;
        let p = pat.a;
        if pat.b == 2 {
            // Bose's OA(p², p + 1, p, 2), the columns of `bose_column_symbol`; below 2^32, as
            // p² ≤ MAX_SET.
            let digits = [self.fixed[1], self.fixed[2]];
            let col = |c: u32| SetState::bose_column_symbol(pat.columns, digits, c);
            let mut bits = h;
            let stratum = pat.shuffle(1, col(j), h, &mut bits);
            let sub = pat.shuffle(2, col(partner), h, &mut bits);
            // (stratum + (sub + jitter) / p) / p = (stratum·p + sub + jitter) / p².
            cell(stratum * p + sub, jitter, pat.inv[0])
        } else {
            self.bush(j, jitter, h)
        }
    }

    /// Column `j` of a Bush array (strength t > 2; see [`SetState::orthogonal`]), out of line:
    /// its digit buffer would otherwise enlarge the stack frame of every sample request.
    #[inline(never)]
    #[cold]
    fn bush(&self, j: u32, jitter: u32, h: u64) -> f32 {
        let pat = &self.pattern;
        let (p, strength) = (pat.a, pat.b);
        let i = self.fixed[0];
        // Bush's OA(p^t, p, p, t): row i's base-p digits are the coefficients of a polynomial
        // of degree < t, evaluated at the column index (mod p).
        let x = (j % p) as u64;
        let mut digits = [0u64; 32];
        let mut rest = i;
        for digit in digits.iter_mut().take(strength as usize) {
            *digit = (rest % p) as u64;
            rest /= p;
        }
        let mut phi = 0u64;
        for l in (0..strength as usize).rev() {
            phi = (phi * x + digits[l]) % p as u64;
        }
        let stm = pat.ranges[2];
        let mut bits = h;
        let stratum = pat.shuffle(1, phi as u32, h, &mut bits);
        let sub = pat.shuffle(2, (i / p) % stm, h, &mut bits);
        cell(stratum * stm + sub, jitter, pat.inv[1])
    }
}

/// Point `i` of the (van der Corput, Sobol 2) sequence as 32-bit fractions: from [`LD_POINTS`]
/// where `F` keeps indices small (one load for two bit reversals and Sobol's matrix), computed
/// otherwise.
#[inline(always)]
fn ld_point<F: Family>(i: u32) -> [u32; 2] {
    if F::SMALL {
        LD_POINTS[i as usize & (LD_POINTS.len() - 1)]
    } else {
        [i.reverse_bits(), sobol2(i)]
    }
}

/// The first 2^[`FIELD_BITS`] points of (van der Corput, Sobol 2), for `ldsampler`'s sets
/// (at most 4096 samples use fields; see [`ld_point`]).
static LD_POINTS: [[u32; 2]; 1 << FIELD_BITS] = ld_points();

const fn ld_points() -> [[u32; 2]; 1 << FIELD_BITS] {
    let mut t = [[0u32; 2]; 1 << FIELD_BITS];
    let mut i = 0;
    while i < t.len() {
        // Sobol 2: XOR of the generator columns v_b over the bits b of i, v_0 = 2^31 and
        // v_(b+1) = v_b ⊕ (v_b ≫ 1) (as in `sobol2_tables`).
        let (mut v, mut y, mut rest) = (1u32 << 31, 0u32, i);
        while rest != 0 {
            if rest & 1 != 0 {
                y ^= v;
            }
            v ^= v >> 1;
            rest >>= 1;
        }
        t[i] = [(i as u32).reverse_bits(), y];
        i += 1;
    }
    t
}

/// The top 24 bits of `bits` as a number in [0, 1).
#[inline(always)]
fn bits_to_unit(bits: u32) -> f32 {
    (bits >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// Sobol's second dimension as a 32-bit fraction: the generator matrix is Pascal's triangle
/// mod 2, built column by column as v ← v ⊕ (v ≫ 1) (Kollig & Keller 2002, §3).
#[inline(always)]
pub fn sobol2(i: u32) -> u32 {
    sobol2_reversed(i).reverse_bits()
}

/// [`sobol2`] with its bits reversed (the form Owen scrambling works on), by byte tables of the
/// generator matrix's columns: four lookups instead of a loop over i's bits.
#[inline(always)]
fn sobol2_reversed(i: u32) -> u32 {
    let t = &SOBOL2_REVERSED;
    if i < 256 {
        // The first 256 points (every sample of a pixel up to 256 spp): one lookup.
        return t[0][i as usize];
    }
    t[0][(i & 0xff) as usize]
        ^ t[1][(i >> 8 & 0xff) as usize]
        ^ t[2][(i >> 16 & 0xff) as usize]
        ^ t[3][(i >> 24) as usize]
}

/// `SOBOL2_REVERSED[b][x]`: the XOR of the bit-reversed generator columns 8b + t of Sobol's
/// second dimension over the bits t set in x.
static SOBOL2_REVERSED: [[u32; 256]; 4] = sobol2_tables();

const fn sobol2_tables() -> [[u32; 256]; 4] {
    let mut columns = [0u32; 32];
    let mut v = 1u32 << 31;
    let mut c = 0;
    while c < 32 {
        columns[c] = v.reverse_bits();
        v ^= v >> 1;
        c += 1;
    }
    let mut t = [[0u32; 256]; 4];
    let mut b = 0;
    while b < 4 {
        let mut x: usize = 1;
        while x < 256 {
            // x = lowest bit + the rest, whose entry is already known.
            let low = x.trailing_zeros() as usize;
            t[b][x] = t[b][x & (x - 1)] ^ columns[8 * b + low];
            x += 1;
        }
        b += 1;
    }
    t
}

/// The first step of the [`laine_karras`] hash, x ⊕ x·`LK_FIRST`, does not depend on the seed:
/// [`sobol_lanes`] hold points with it applied.
const LK_FIRST: u32 = 0x3d20_adea;

/// The steps of the [`laine_karras`] hash after the first, which depend on the seed.
const LK_REST: [u32; 2] = [0x0552_6c56, 0x53a2_2864];

const fn lk_first(x: u32) -> u32 {
    x ^ x.wrapping_mul(LK_FIRST)
}

/// The bits of Owen-scrambled points, two at a time: lanes 0 and 1 of `lanes` (x: its low half,
/// y: its high half) hold the points in the bit-reversed domain with [`laine_karras`]'s first
/// step applied (as [`sobol_lanes`]), `sx`'s low half and `sy` their seeds; returns both as numbers in
/// [0, 1), exactly what `bits_to_unit(laine_karras(v, s).reverse_bits())` gives per lane. In
/// 128-bit vectors (`wide`): the hash's steps once for both lanes, and the bit reversal by byte
/// shuffles (a byte swap that also drops the low byte, as `bits_to_unit` does, then two nibble-
/// table lookups) where x86-64's scalar code needs some twenty instructions. The constants'
/// unused lanes differ from their used ones so that they load as whole vectors, not broadcasts.
#[inline(always)]
fn owen_pair(lanes: u64, sx: u64, sy: u32) -> [f32; 2] {
    use wide::bytemuck::cast;
    use wide::{f32x4, i32x4, u8x16, u32x4, u64x2};
    // [sx, sy, 0, 0] as a move and an insertion.
    let seeds: u32x4 = cast(u64x2::from_array([sx, 0]));
    let seeds = seeds.replace_const::<1>(sy);
    let mut x: u32x4 = cast(u64x2::from_array([lanes, 0]));
    x += seeds;
    x *= (seeds >> 16) | u32x4::from_array([1, 1, 3, 5]);
    x ^= x * u32x4::from_array([LK_REST[0], LK_REST[0], 1, 2]);
    x ^= x * u32x4::from_array([LK_REST[1], LK_REST[1], 1, 2]);
    // Bit reversal of each 32-bit lane, shifted right by 8: bytes 2, 1, 0 to 0, 1, 2 and a
    // zero byte 3 (an index with its high bit set), then each byte's nibbles looked up reversed
    // and exchanged.
    let bytes: u8x16 = cast(x);
    let bytes = bytes.shuffle(u8x16::from_array([
        2, 1, 0, 0x80, 6, 5, 4, 0x80, 10, 9, 8, 0x80, 14, 13, 12, 0x80,
    ]));
    let nibble = u8x16::from_array([
        15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 7,
    ]);
    let low = bytes & nibble;
    let high: u8x16 = cast(cast::<u8x16, u32x4>(bytes) >> 4);
    let high = high & nibble;
    let reversed_low = u8x16::from_array([
        0x00, 0x80, 0x40, 0xc0, 0x20, 0xa0, 0x60, 0xe0, 0x10, 0x90, 0x50, 0xd0, 0x30, 0xb0, 0x70,
        0xf0,
    ]);
    let reversed_high = u8x16::from_array([0, 8, 4, 12, 2, 10, 6, 14, 1, 9, 5, 13, 3, 11, 7, 15]);
    // The top 24 bits, exactly representable: a signed conversion.
    let top: i32x4 = cast(reversed_low.shuffle(low) | reversed_high.shuffle(high));
    let f =
        top.round_float() * f32x4::from_array([1.0 / 16_777_216.0, 1.0 / 16_777_216.0, 1.0, 2.0]);
    let [x, y, _, _] = f.to_array();
    [x, y]
}

/// One lane of [`owen_pair`] (a 1D request's x), in scalar code: the hash's steps, then the bit
/// reversal and conversion as three lookups in [`REVERSED_UNIT`] (no vector round trip).
#[inline(always)]
fn owen_unit(x: u32, seed: u32) -> f32 {
    let mut x = x.wrapping_add(seed);
    x = x.wrapping_mul((seed >> 16) | 1);
    x ^= x.wrapping_mul(LK_REST[0]);
    x ^= x.wrapping_mul(LK_REST[1]);
    reversed_unit(x)
}

/// `bits_to_unit(x.reverse_bits())`: the top 24 bits of the reversal are x's low three bytes,
/// each reversed, as fractions 2^−8, 2^−16 and 2^−24 apart; their sum is exact in single
/// precision (24 significant bits at most, as is every partial sum), so three table entries
/// added give the conversion's value to the bit.
#[inline(always)]
fn reversed_unit(x: u32) -> f32 {
    let t = &REVERSED_UNIT;
    t[0][(x & 0xff) as usize] + t[1][(x >> 8 & 0xff) as usize] + t[2][(x >> 16 & 0xff) as usize]
}

/// `REVERSED_UNIT[b][v]` = v's bits reversed, as a fraction of 2^(8(b + 1)).
static REVERSED_UNIT: [[f32; 256]; 3] = {
    let mut t = [[0.0f32; 256]; 3];
    let mut b = 0;
    while b < 3 {
        let mut v = 0;
        while v < 256 {
            let r = (v as u8).reverse_bits() as f32;
            t[b][v] = r / (1u32 << (8 * (b + 1))) as f32;
            v += 1;
        }
        b += 1;
    }
    t
};

/// Point `j` of (van der Corput, Sobol 2) in the bit-reversed domain with [`laine_karras`]'s
/// first step applied, as [`owen_pair`]'s lanes (x: from j itself, low half; y: from
/// [`sobol2_reversed`], high half): one load below 256.
#[inline(always)]
fn sobol_lanes(j: u32) -> u64 {
    if j < 256 {
        return SOBOL_PAIRS[j as usize];
    }
    (lk_first(sobol2_reversed(j)) as u64) << 32 | lk_first(j) as u64
}

/// [`sobol_lanes`] of the first 256 indices (every sample of a pixel up to 256 spp).
static SOBOL_PAIRS: [u64; 256] = {
    let t = sobol2_tables();
    let mut p = [0u64; 256];
    let mut j = 0;
    while j < 256 {
        p[j] = (lk_first(t[0][j]) as u64) << 32 | lk_first(j as u32) as u64;
        j += 1;
    }
    p
};

/// A Laine–Karras style permutation of 32-bit integers: every step (adding, multiplying by an
/// odd number, x ⊕= x·even) makes output bit k depend only on input bits 0…k, so applied to
/// bit-reversed values it is an Owen scrambling (Burley 2020, §3). Constants: Vegdahl 2021,
/// "Building a better LK hash".
#[inline(always)]
#[cfg(test)]
fn laine_karras(mut x: u32, seed: u32) -> u32 {
    x ^= x.wrapping_mul(LK_FIRST);
    x = x.wrapping_add(seed);
    x = x.wrapping_mul((seed >> 16) | 1);
    x ^= x.wrapping_mul(LK_REST[0]);
    x ^= x.wrapping_mul(LK_REST[1]);
    x
}

/// A pseudo-random permutation of [0, l), selected by `p` (Kensler 2013, §3, "permute"): an
/// invertible hash on the smallest power-of-two range containing l, cycle-walked back into
/// [0, l), then rotated by p. `i` must be below `l`.
pub fn permute(i: u32, l: u32, p: u32) -> u32 {
    if l <= 1 {
        return 0;
    }
    permute_masked(i, l, kensler_mask(l), p)
}

/// [`permute`] with `w = kensler_mask(l)` given (patterns precompute it), `l` ≥ 1.
#[inline(always)]
fn permute_masked(mut i: u32, l: u32, w: u32, p: u32) -> u32 {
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
    if w == l - 1 {
        // A power of two divides 2^32: the wrapped sum has the same residue.
        i.wrapping_add(p) & w
    } else {
        ((i as u64 + p as u64) % l as u64) as u32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pcg32_is_rand_pcgs() {
        use rand::Rng;
        for (seed, stream) in [(0, 0), (1, 7), (u64::MAX, 3), (0x9e37_79b9, u64::MAX)] {
            let mut ours = Pcg32::new(seed, stream);
            let mut theirs = rand_pcg::Pcg32::new(seed, stream);
            for _ in 0..1000 {
                assert_eq!(ours.next_u32(), theirs.next_u32());
            }
        }
    }

    #[test]
    fn a_streams_requests_convert_its_numbers_in_order() {
        // Vector lanes included (`uniform4`): each value is the scalar conversion of the next
        // of rand_pcg's numbers for the stream.
        use rand::Rng;
        for stream in [0, 9, u64::MAX] {
            let mut s = Sampler::new(4, stream);
            let mut pcg = rand_pcg::Pcg32::new(mix64(4), mix64(stream ^ 0x9e37_79b9_7f4a_7c15));
            let mut next = || ((pcg.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)).to_bits();
            for _ in 0..300 {
                let (u, v, w) = s.next_2d_1d_2d();
                let x = s.next_2d();
                let y = s.next_1d();
                s.skip_2d();
                let got = [u.x, u.y, v, w.x, w.y, x.x, x.y, y].map(f32::to_bits);
                let want: [u32; 8] = std::array::from_fn(|_| next());
                assert_eq!(got, want);
                next();
                next();
            }
        }
    }

    #[test]
    fn combined_requests_are_their_single_requests() {
        let same = |mut a: Sampler, mut b: Sampler| {
            for _ in 0..200 {
                let (u, v, w) = a.next_2d_1d_2d();
                let (x, y, z) = (b.next_2d(), b.next_1d(), b.next_2d());
                assert_eq!(
                    [u.x, u.y, v, w.x, w.y].map(f32::to_bits),
                    [x.x, x.y, y, z.x, z.y].map(f32::to_bits)
                );
                assert_eq!(a.next_1d().to_bits(), b.next_1d().to_bits());
                let (u, v) = a.next_2d_2d();
                let (x, y) = (b.next_2d(), b.next_2d());
                assert_eq!(
                    [u.x, u.y, v.x, v.y].map(f32::to_bits),
                    [x.x, x.y, y.x, y.y].map(f32::to_bits)
                );
            }
        };
        for stream in [0, 5, u64::MAX] {
            same(Sampler::new(3, stream), Sampler::new(3, stream));
        }
        let kinds = [
            Stratification::Stratified { jitter: true },
            Stratification::Multijitter { jitter: true },
            Stratification::Orthogonal {
                strength: 2,
                jitter: true,
            },
            Stratification::Sobol,
        ];
        for kind in kinds {
            let pat = Pattern::new(kind, 16).unwrap();
            for k in 0..16 {
                same(
                    Sampler::in_pattern(9, 0, &pat, 4, k),
                    Sampler::in_pattern(9, 0, &pat, 4, k),
                );
            }
        }
    }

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

    /// Every key of the family of range `l`, enumerated (small ranges only).
    fn all_keys(s: Shuffle) -> Vec<Key> {
        match s {
            Shuffle::Field { order, .. } => (0..order)
                .flat_map(|a| (0..=order).map(move |b| Key { a, b }))
                .collect(),
            Shuffle::Prime { p, .. } => (1..p)
                .flat_map(|a| (0..p).map(move |b| Key { a, b }))
                .collect(),
            _ => panic!("{s:?} has no enumerable keys"),
        }
    }

    #[test]
    fn field_tables_invert_each_other_and_their_generators_are_primitive() {
        for k in 1..=FIELD_BITS {
            let (lo, eo) = (field_log_offset(k), field_exp_offset(k));
            let order = (1usize << k) - 1;
            let mut seen = vec![false; order + 1];
            for e in 0..order {
                let x = FIELD.exp[eo + e] as usize;
                assert!(
                    x != 0 && x <= order && !seen[x],
                    "k={k}: g^{e} = {x} repeats"
                );
                seen[x] = true;
                assert_eq!(FIELD.exp[eo + e + order] as usize, x, "k={k} e={e}");
                assert_eq!(FIELD.log[lo + x] as usize, e, "k={k} x={x}");
            }
            // log 0 plus any exponent lands on a zero: 0 · g^e = 0.
            assert_eq!(FIELD.log[lo] as usize, 2 * order);
            assert!((0..order).all(|e| FIELD.exp[eo + 2 * order + e] == 0));
        }
        // The tables of the largest field end inside the arrays.
        assert!(field_exp_offset(FIELD_BITS + 1) <= FIELD_EXP_LEN);
        assert!(field_log_offset(FIELD_BITS + 1) <= FIELD_LOG_LEN);
    }

    #[test]
    fn each_range_gets_the_family_its_size_allows() {
        assert_eq!(Shuffle::for_range(1), Shuffle::Trivial);
        assert!(matches!(
            Shuffle::for_range(16),
            Shuffle::Field { order: 15, .. }
        ));
        assert!(matches!(Shuffle::for_range(4096), Shuffle::Field { .. }));
        assert!(matches!(Shuffle::for_range(8192), Shuffle::Hash { .. }));
        assert!(matches!(
            Shuffle::for_range(11),
            Shuffle::Prime { p: 11, .. }
        ));
        assert!(matches!(
            Shuffle::for_range(25),
            Shuffle::Hash { l: 25, .. }
        ));
    }

    #[test]
    fn field_and_prime_families_are_sharply_two_transitive() {
        // Over all keys, every ordered pair of distinct points goes to every ordered pair of
        // distinct points exactly once: the pair law of a uniformly random permutation.
        for l in [2u32, 3, 4, 5, 7, 8, 11, 13, 16, 32] {
            let s = Shuffle::for_range(l);
            let keys = all_keys(s);
            assert_eq!(keys.len() as u32, l * (l - 1), "l={l}");
            for key in &keys {
                let mut seen = vec![false; l as usize];
                for i in 0..l {
                    let j = s.apply(i, *key) as usize;
                    assert!(j < l as usize && !seen[j], "l={l}: not a bijection");
                    seen[j] = true;
                }
            }
            for (i, j) in [(0, 1), (1, 0), (0, l - 1), (l / 2, l - 1)] {
                if i == j {
                    continue;
                }
                let mut count = vec![0u32; (l * l) as usize];
                for key in &keys {
                    count[(s.apply(i, *key) * l + s.apply(j, *key)) as usize] += 1;
                }
                for x in 0..l {
                    for y in 0..l {
                        let want = (x != y) as u32;
                        assert_eq!(
                            count[(x * l + y) as usize],
                            want,
                            "l={l} ({i},{j})->({x},{y})"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn keys_drawn_from_hash_bits_are_uniform() {
        // Multijitter at 16 samples draws six numbers from one hash: each must be uniform on
        // its range (chi-square over 2^16 hashes, 6 sigma of its standard deviation).
        let sizes = [15u64, 16, 3, 4, 3, 4];
        let n = 1 << 16;
        let mut counts: Vec<Vec<u32>> = sizes.iter().map(|&s| vec![0; s as usize]).collect();
        for t in 0..n {
            let mut bits = wymix(0x1234_5678 + t * WY);
            for (c, &s) in counts.iter_mut().zip(&sizes) {
                c[draw(&mut bits, s) as usize] += 1;
            }
        }
        for (c, &s) in counts.iter().zip(&sizes) {
            let e = n as f64 / s as f64;
            let chi2: f64 = c.iter().map(|&k| (k as f64 - e).powi(2) / e).sum();
            let dof = s as f64 - 1.0;
            assert!(
                chi2 < dof + 6.0 * (2.0 * dof).sqrt(),
                "size {s}: chi2 {chi2}"
            );
        }
    }

    #[test]
    fn every_family_is_a_bijection_under_hashed_keys() {
        for l in [2u32, 6, 9, 12, 16, 25, 97, 100, 121, 4096, 5000, 8192] {
            let s = Shuffle::for_range(l);
            for t in 0..4u64 {
                let mut bits = mix64(t);
                let key = s.key(&mut bits);
                let mut seen = vec![false; l as usize];
                for i in 0..l {
                    let j = s.apply(i, key) as usize;
                    assert!(j < l as usize && !seen[j], "l={l} {s:?}");
                    seen[j] = true;
                }
            }
        }
    }

    #[test]
    fn bose_requests_specialized_for_a_prime_give_the_general_values() {
        // p = 2 … 13 (the specialized constructors and requests) and 17 (the general ones),
        // jittered or not,
        // samples of two sets, sequences of 1D and 2D requests starting at either parity.
        for planned in [4, 9, 25, 49, 121, 169, 289] {
            for jitter in [false, true] {
                let kind = Stratification::Orthogonal {
                    strength: 2,
                    jitter,
                };
                let pat = Pattern::new(kind, planned).unwrap();
                let p = pat.0.a;
                // The general first requests, which hand over to the general ones.
                let (one, two, vertex) = REQUESTS[55 + jitter as usize];
                assert_eq!(
                    pat.0.requests.two as usize == REQUESTS[26 + jitter as usize].1 as usize,
                    !BOSE_PRIMES.contains(&p),
                    "p {p}"
                );
                assert_eq!(
                    pat.0.first.two as usize == two as usize,
                    !BOSE_PRIMES.contains(&p),
                    "p {p}"
                );
                for k in (0..2 * p * p).step_by(3) {
                    let mut a = Sampler::in_pattern(11, 0, &pat, 6, k).set().unwrap();
                    // The general constructor too (`in_pattern` takes the specialized one).
                    let general = Sampler::in_pattern_bose::<0>(render_seed(11), pat.0, 6, k);
                    let mut b = SetState {
                        one,
                        two,
                        vertex,
                        ..general.set().unwrap()
                    };
                    for r in 0..40u32 {
                        if (r * 7 + k) % 3 == 0 {
                            assert_eq!((a.one)(&mut a).to_bits(), (b.one)(&mut b).to_bits());
                        } else {
                            let (x, y) = ((a.two)(&mut a), (b.two)(&mut b));
                            assert_eq!(
                                x.to_array().map(f32::to_bits),
                                y.to_array().map(f32::to_bits)
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn bose_symbols_follow_the_array_whatever_the_request_order() {
        // Column c's symbol: a1, then a0 + ((c − 1) mod p)·a1 mod p (Bose's OA(p², p + 1, p, 2),
        // Mitsuba's columns with its first two swapped), against the pair of symbols the
        // requests keep (below 2p), after every sequence of six 1D/2D requests; the first p + 1
        // columns are distinct (each two of them stratify the rows p×p).
        for planned in [4, 9, 25, 49, 121, 289] {
            let kind = Stratification::Orthogonal {
                strength: 2,
                jitter: true,
            };
            let pat = Pattern::new(kind, planned).unwrap();
            let p = pat.0.a;
            let q = pat.0.columns;
            for k in 0..p * p {
                let s = Sampler::in_pattern(0x1234_5678, 0, &pat, 3, k)
                    .set()
                    .unwrap();
                let [a1, a0] = s.sym;
                assert!(a0 < p && a1 < p && s.steps == [a1, 2 * a1 % p]);
                let col = |c: u32| SetState::bose_column_symbol(q, [a0, a1], c);
                if p <= PRIME_MAX {
                    for order in 0..64u32 {
                        let mut s = s;
                        let mut d = 0;
                        for r in 0..6 {
                            // Columns d and d + 1: `sym` before the first request, then
                            // sym[0] + a1 and sym[0] + 2·a1 mod p.
                            let next = if d == 0 {
                                s.sym
                            } else {
                                assert!(s.sym[0] < p);
                                s.steps.map(|t| s.sym[0] + t)
                            };
                            for (i, x) in next.into_iter().enumerate() {
                                let c = d + i as u32;
                                assert!(x < 2 * p && x % p == col(c), "p {p} column {c}: {x}");
                            }
                            if order >> r & 1 == 1 {
                                (s.two)(&mut s);
                                d += 2;
                            } else {
                                (s.one)(&mut s);
                                d += 1;
                            }
                        }
                    }
                }
            }
            // The first p + 1 columns: every two of them take each pair of symbols once over
            // the p² rows (strength 2); past them, column c + p repeats column c.
            for c in 0..=p {
                for e in c + 1..=p {
                    let mut seen = vec![false; (p * p) as usize];
                    for (a0, a1) in (0..p * p).map(|r| (r / p, r % p)) {
                        let sym = |c| SetState::bose_column_symbol(q, [a0, a1], c);
                        let pair = (sym(c) * p + sym(e)) as usize;
                        assert!(!seen[pair], "p {p} columns {c}, {e}");
                        seen[pair] = true;
                    }
                }
            }
            for (a0, a1) in (0..p * p).map(|r| (r / p, r % p)) {
                let sym = |c| SetState::bose_column_symbol(q, [a0, a1], c);
                for c in 1..=p {
                    assert_eq!(sym(c + p), sym(c), "p {p} column {c}");
                }
            }
        }
    }

    #[test]
    fn bose_field_tables_are_gf_p2s() {
        // The tables are GF(p²)'s: t^e runs through every non-zero element once (t generates
        // the multiplicative group, which `bose_row` relies on), log inverts exp, and 0 maps to
        // the zeros.
        for p in (2..=PRIME_MAX).filter(|&p| is_prime(p as u64)) {
            let (lo, eo) = bose_field_offsets(p);
            let order = p * p - 1;
            let mut seen = vec![false; (p * p) as usize];
            for e in 0..order {
                let z = BOSE_FIELD.exp[eo + e as usize] as u32;
                let label = (z & 0xff) * p + (z >> 8);
                assert!(label != 0 && !seen[label as usize], "p {p} e {e}");
                seen[label as usize] = true;
                assert_eq!(BOSE_FIELD.log[lo + label as usize] as u32, e, "p {p}");
            }
            assert_eq!(BOSE_FIELD.log[lo] as u32, 2 * order);
        }
    }

    #[test]
    fn bose_rows_are_a_bijection_and_any_two_agree_in_a_uniform_column() {
        // For every prime and every start e < p + 1 (`bose_row`'s key), the p² indices take
        // every row once (a whole set is the array whatever e), and any two indices i ≠ j
        // have rows that agree in exactly one of the p + 1 columns (Bose's array has index 1),
        // which over the p + 1 keys is each column once: the pair law, up to what the columns'
        // affine maps absorb, of a uniformly random pair of distinct rows (a prefix of a set is
        // as good as under a random permutation). A seed whose top bits are e selects e.
        for p in (2..=PRIME_MAX).filter(|&p| is_prime(p as u64)) {
            let (n, q) = (p * p, NonZeroU32::new(p).unwrap());
            let rows = [bose_rows_offset(p) as u32, n - 1];
            let row = |e: u32, i: u32| {
                let seed = ((e as u128) << 64).div_ceil(p as u128 + 1) as u64;
                let [a1, a0, s1, s2] = bose_row(p, rows, i, seed);
                assert!(a0 < p && a1 < p && [s1, s2] == [a1, 2 * a1 % p], "p {p}");
                [a0, a1]
            };
            let rows: Vec<Vec<[u32; 2]>> = (0..=p)
                .map(|e| (0..n).map(|i| row(e, i)).collect())
                .collect();
            for e in 0..=p {
                let mut seen = vec![false; n as usize];
                for &[a0, a1] in &rows[e as usize] {
                    assert!(!seen[(a0 * p + a1) as usize], "p {p} e {e}");
                    seen[(a0 * p + a1) as usize] = true;
                }
            }
            // The first key's rows are t^i, then 0 (a draw of 0).
            assert_eq!(rows[0][0], [1, 0]);
            assert_eq!(rows[0][n as usize - 1], [0, 0]);
            let pairs: Vec<(u32, u32)> = if p <= 7 {
                (0..n)
                    .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
                    .collect()
            } else {
                vec![(0, 1), (1, 0), (0, n - 1), (n - 1, n / 2), (3, n - 2)]
            };
            for (i, j) in pairs {
                let mut count = vec![0u32; p as usize + 1];
                for e in 0..=p as usize {
                    let (x, y) = (rows[e][i as usize], rows[e][j as usize]);
                    let agree: Vec<u32> = (0..=p)
                        .filter(|&c| {
                            SetState::bose_column_symbol(q, x, c)
                                == SetState::bose_column_symbol(q, y, c)
                        })
                        .collect();
                    assert_eq!(agree.len(), 1, "p {p} rows {x:?} {y:?}");
                    count[agree[0] as usize] += 1;
                }
                assert!(
                    count.iter().all(|&c| c == 1),
                    "p {p} i {i} j {j}: {count:?}"
                );
            }
        }
    }

    #[test]
    fn the_single_precision_cell_is_the_double_one() {
        fn check<const B: u32>() {
            let inv = (1.0 / (16_777_216.0 * (1u64 << B) as f64)).to_bits();
            let mut bits = 0x1234_5678_9abc_def0u64;
            for stratum in 0..1u32 << B {
                for extra in [0u32, 0xffff_ffff, 0x8000_0000, 0xffff_ff00, 0x0000_0100] {
                    bits = wymix(bits);
                    for b in [extra, bits as u32] {
                        assert_eq!(cell_pow2::<B>(stratum, b), cell(stratum, b, inv), "B {B}");
                    }
                }
            }
        }
        check::<1>();
        check::<2>();
        check::<4>();
        check::<6>();
        check::<12>();
    }

    #[test]
    fn prime_tables_hold_the_affine_maps() {
        for p in (2..=PRIME_MAX).filter(|&p| is_prime(p as u64)) {
            let off = prime_offset(p);
            for c in 0..p * (p - 1) {
                let row: Vec<u32> = (0..2 * p)
                    .map(|x| PRIME[off + (c * 2 * p + x) as usize] as u32)
                    .collect();
                let (a, b) = (1 + c / p, c % p);
                let want: Vec<u32> = (0..2 * p).map(|x| (a * (x % p) + b) % p).collect();
                assert_eq!(row, want, "p {p} key {c}");
            }
        }
    }

    #[test]
    fn paired_tables_hold_two_prime_rows_each() {
        for p in (2..=PAIRED_MAX).filter(|&p| is_prime(p as u64)) {
            let (off, prime) = (paired_offset(p), prime_offset(p));
            let keys = p * (p - 1);
            for c in 0..keys * keys {
                for x in 0..2 * p {
                    let row = |k: u32| PRIME[prime + (k * 2 * p + x) as usize] as u32;
                    let (a, b) = (row(c / keys), row(c % keys));
                    let i = off + (c * 2 * p + x) as usize;
                    assert_eq!(PAIRED[0][i] as u32, p * a + (b << 8), "p {p} key {c}");
                    assert_eq!(PAIRED[1][i] as u32, a + ((p * b) << 8), "p {p} key {c}");
                }
            }
        }
        // Drawing the pair's key is drawing its two keys one after the other.
        for t in 0..1000u64 {
            let (mut one, mut two) = (mix64(t), mix64(t));
            for keys in [2u64, 6, 20] {
                let c = draw(&mut one, keys * keys);
                let (a, b) = (draw(&mut two, keys), draw(&mut two, keys));
                assert_eq!((c as u64, one), (a as u64 * keys + b as u64, two));
            }
        }
    }

    #[test]
    fn a_skipped_2d_request_leaves_the_later_requests_as_a_made_one_does() {
        use Stratification as S;
        let kinds = [
            S::Stratified { jitter: true },
            S::Stratified { jitter: false },
            S::Multijitter { jitter: true },
            S::Multijitter { jitter: false },
            S::Orthogonal {
                strength: 2,
                jitter: true,
            },
            S::Orthogonal {
                strength: 3,
                jitter: true,
            },
            S::LowDiscrepancy,
            S::Sobol,
        ];
        // Set sizes: powers of two and four (the specialized requests), others, and a Bose
        // prime above PRIME_MAX; samples past the first set and past sobol's first block.
        let counts = [1u32, 4, 7, 16, 64, 100, 600];
        // The skipped request's place: first, second (a pinhole's aperture), after a 1D one.
        let leads: [&[bool]; 3] = [&[], &[true], &[false]];
        let later = |s: &mut Sampler| -> Vec<u32> {
            let mut v = Vec::new();
            for i in 0..12 {
                if i % 3 == 1 {
                    v.push(s.next_1d().to_bits());
                } else {
                    let u = s.next_2d();
                    v.extend([u.x.to_bits(), u.y.to_bits()]);
                }
            }
            v
        };
        let mut checked = 0;
        for kind in kinds {
            for count in counts {
                let pattern = Pattern::new(kind, count);
                for lead in leads {
                    for k in [0, 1, count - 1, count, 2 * count + 3] {
                        let make = || match &pattern {
                            Some(p) => Sampler::in_pattern(9, 0, p, 77, k),
                            None => Sampler::new(9, 77 << 32 | k as u64),
                        };
                        let (mut made, mut skipped) = (make(), make());
                        for &two in lead {
                            for s in [&mut made, &mut skipped] {
                                if two {
                                    s.next_2d();
                                } else {
                                    s.next_1d();
                                }
                            }
                        }
                        made.next_2d();
                        skipped.skip_2d();
                        assert_eq!(
                            later(&mut made),
                            later(&mut skipped),
                            "{kind:?} count {count} sample {k} after {lead:?}"
                        );
                        checked += 1;
                    }
                }
            }
        }
        // The stream of `independent` too.
        let (mut made, mut skipped) = (Sampler::new(3, 5), Sampler::new(3, 5));
        made.next_2d();
        skipped.skip_2d();
        assert_eq!(later(&mut made), later(&mut skipped));
        assert_eq!(checked, kinds.len() * counts.len() * leads.len() * 5);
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
    fn the_small_tables_hold_the_field_permutations() {
        for k in 1..=SMALL_BITS {
            let n = 1u32 << k;
            let s = Shuffle::for_range(n);
            let Shuffle::Field { log, exp, .. } = s else {
                panic!("{s:?}")
            };
            for e in 0..n - 1 {
                for b in 0..n {
                    for x in 0..n {
                        let c = (e * n + b) as usize;
                        assert_eq!(
                            SMALL[small_offset(k) + c * n as usize + x as usize] as u32,
                            field_apply(log, exp, x, e, b),
                            "k={k} e={e} b={b} x={x}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_ldsampler_table_holds_the_sequence() {
        for i in 0..1u32 << FIELD_BITS {
            assert_eq!(LD_POINTS[i as usize], [i.reverse_bits(), sobol2(i)], "{i}");
        }
    }

    /// Sobol's value in dimension `d` of the sample `state` starts, from the definitions
    /// (scalar Laine–Karras hash and bit reversals).
    fn sobol_reference(state: &SetState, d: u32, two: bool) -> [f32; 2] {
        let mut s = *state;
        s.dim = d;
        let h = s.dim_hash(d);
        let key = h;
        let j = match s.pattern.requests.one as usize {
            f if f == SetState::sobol_1d::<Pow2<4>, false> as Request1d as usize => {
                s.sobol_index::<Pow2<4>>(key)
            }
            _ => s.sobol_index::<AnyFamily>(key),
        };
        let (sx, sy) = (h as u32, wymix(h ^ FRESH[1]) as u32);
        let x = bits_to_unit(laine_karras(j, sx).reverse_bits());
        let y = bits_to_unit(laine_karras(sobol2_reversed(j), sy).reverse_bits());
        if two { [x, y] } else { [x, 0.0] }
    }

    #[test]
    fn sobol_requests_match_the_scalar_definition() {
        // The vector path against the scalar one: 16 samples (Pow2<4>, the table of pairs) and
        // 100 (AnyFamily, blocks of 128), samples past the first block too, 1D and 2D requests,
        // two pixels' samplers interleaved.
        for planned in [16u32, 100] {
            let pat = Pattern::new(Stratification::Sobol, planned).unwrap();
            for k in [0u32, 1, 5, 15, 16, 17, 40, 130] {
                let mut a = Sampler::in_pattern(7, 0, &pat, 3, k);
                let mut b = Sampler::in_pattern(7, 0, &pat, 4, k);
                let sa = a.set().unwrap();
                let sb = b.set().unwrap();
                for d in 0..70u32 {
                    let two = d % 3 != 1;
                    for (s, st) in [(&mut a, &sa), (&mut b, &sb)] {
                        let got = if two {
                            s.next_2d().to_array()
                        } else {
                            [s.next_1d(), 0.0]
                        };
                        assert_eq!(got, sobol_reference(st, d, two), "n {planned} k {k} d {d}");
                    }
                }
            }
        }
    }

    #[test]
    fn paired_cells_are_two_single_cells_to_the_bit() {
        // Every stratum pair below p² for the primes whose 2D Bose requests take the vector
        // path (p² < 2^7), with jitter bits from 0 to all ones, against two scalar cells.
        for p in [2u32, 3, 5, 7, 11] {
            let inv = (1.0 / (16_777_216.0 * (p * p) as f64)) as f32;
            let mut bits = 0x9e37_79b9_7f4a_7c15u64;
            for sx in 0..p * p {
                for sy in 0..p * p {
                    bits = wymix(bits);
                    for (bx, by) in [
                        (0, u32::MAX),
                        (u32::MAX, 0),
                        (bits as u32, (bits >> 32) as u32),
                    ] {
                        let pair = cell_single_pair(sx, bx, sy, by, inv);
                        let single = [cell_single(sx, bx, inv), cell_single(sy, by, inv)];
                        assert_eq!(
                            pair.to_array().map(f32::to_bits),
                            single.map(f32::to_bits),
                            "p {p} strata {sx} {sy} bits {bx:#x} {by:#x}"
                        );
                        assert!(pair.x < 1.0 && pair.y < 1.0);
                    }
                }
            }
        }
    }

    #[test]
    fn the_reversed_unit_tables_convert_as_bits_to_unit() {
        // Every low 24 bits (the top byte does not reach the result), with top bytes that vary.
        for x in 0..1u32 << 24 {
            let x = x | (x.wrapping_mul(0x9e37_79b9) & 0xff00_0000);
            assert_eq!(
                reversed_unit(x).to_bits(),
                bits_to_unit(x.reverse_bits()).to_bits(),
                "{x:#x}"
            );
        }
    }

    #[test]
    fn sobol_pairs_hold_the_points_with_the_first_step_applied() {
        for j in 0..600u32 {
            let lanes = sobol_lanes(j);
            assert_eq!(lanes as u32, lk_first(j), "{j}");
            assert_eq!((lanes >> 32) as u32, lk_first(sobol2_reversed(j)), "{j}");
        }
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
