//! The `independent` sampler in lanes: eight PCG32 streams, lane k the stream of its own
//! sample's [`Sampler`], with the scalar sampler's numbers bit for bit.
//!
//! A request of n numbers jumps each lane's LCG n steps at once: the state i steps on is
//! `s·Mⁱ + c·(1 + M + … + Mⁱ⁻¹)` (M the multiplier, c the lane's increment), so the request's
//! states are each one multiplication of the current state by a constant, in 64-bit vector
//! lanes (AVX2 has no 64-bit multiplication: three 32-bit ones each, the state's halves shared
//! between the request's states), with the lane's jumped increments kept at hand. The output
//! permutation and the conversion to [0, 1) are `uniform`'s integer operations, eight lanes
//! at a time.

use super::{LANES, Mask, f32x8};
use crate::rng::{Pcg32, Sampler};
use wide::{i32x8, u32x8, u64x4};

/// The most steps one request jumps (`next_2d_1d_2d`'s five numbers).
const JUMPS: usize = 5;

/// `Mⁱ` for i = 1..=[`JUMPS`]: the multiplier of an i-step jump.
const MULTIPLIERS: [u64; JUMPS] = {
    let mut m = [Pcg32::MULTIPLIER; JUMPS];
    let mut i = 1;
    while i < JUMPS {
        m[i] = m[i - 1].wrapping_mul(Pcg32::MULTIPLIER);
        i += 1;
    }
    m
};

/// `1 + M + … + Mⁱ⁻¹` for i = 1..=[`JUMPS`]: an i-step jump adds the increment times this.
const SUMS: [u64; JUMPS] = {
    let mut c = [1u64; JUMPS];
    let mut i = 1;
    while i < JUMPS {
        c[i] = c[i - 1].wrapping_add(MULTIPLIERS[i - 1]);
        i += 1;
    }
    c
};

/// Eight independent PCG32 streams, lane k the stream of `Sampler::new(seed, id_k)`.
#[derive(Clone, Debug)]
pub struct Streams8 {
    /// The lanes' states: lanes 0, 1, 4, 5, then 2, 3, 6, 7 (see [`uniform8`]).
    state: [u64x4; 2],
    /// `increment · SUMS[i]` of each lane: what an (i + 1)-step jump adds.
    jump: [[u64x4; 2]; JUMPS],
}

impl Default for Streams8 {
    fn default() -> Self {
        Self::new()
    }
}

impl Streams8 {
    /// All lanes unset (their numbers are unspecified until [`Streams8::start`]).
    pub fn new() -> Self {
        Streams8 {
            state: [u64x4::ZERO; 2],
            jump: [[u64x4::ZERO; 2]; JUMPS],
        }
    }

    /// Lane k becomes the stream `Sampler::new(seed, id)` starts.
    #[inline]
    pub fn start(&mut self, k: usize, seed: u64, id: u64) {
        self.start_from(k, &Sampler::new(seed, id));
    }

    /// Lane k continues `sampler`'s stream where it is (after the camera's requests, say):
    /// its later requests here are the sampler's own. False, with lane k unchanged, if the
    /// sampler is not a stream (a stratified sample).
    #[inline]
    pub fn start_from(&mut self, k: usize, sampler: &Sampler) -> bool {
        let Some(pcg) = sampler.stream() else {
            return false;
        };
        let (h, i) = half_of(k);
        let set = |v: &mut u64x4, x: u64| {
            let mut a = v.to_array();
            a[i] = x;
            *v = u64x4::from(a);
        };
        set(&mut self.state[h], pcg.state);
        for (jump, sum) in self.jump.iter_mut().zip(SUMS) {
            set(&mut jump[h], pcg.increment.wrapping_mul(sum));
        }
        true
    }

    /// `Sampler::next_2d_1d_2d` for each lane in `mask` (other lanes' streams do not advance;
    /// their values are unspecified): ((x0, y0), u, (x1, y1)). Always inlined: a call would
    /// return the five vectors through memory.
    #[inline(always)]
    pub fn next_2d_1d_2d(&mut self, mask: Mask) -> ((f32x8, f32x8), f32x8, (f32x8, f32x8)) {
        // Written out, not a loop: each jump's constants are then operands, not loads.
        let s0 = self.state;
        let (s1, s2, s3, s4) = (
            self.jumped(0),
            self.jumped(1),
            self.jumped(2),
            self.jumped(3),
        );
        self.advance(mask, self.jumped(4));
        (
            (uniform8(s0), uniform8(s1)),
            uniform8(s2),
            (uniform8(s3), uniform8(s4)),
        )
    }

    /// `Sampler::next_1d` for each lane in `mask`.
    #[inline]
    pub fn next_1d(&mut self, mask: Mask) -> f32x8 {
        let s0 = self.state;
        let s1 = self.jumped(0);
        self.advance(mask, s1);
        uniform8(s0)
    }

    /// Every lane's state `i + 1` steps on.
    #[inline(always)]
    fn jumped(&self, i: usize) -> [u64x4; 2] {
        std::array::from_fn(|h| jump(self.state[h], MULTIPLIERS[i], self.jump[i][h]))
    }

    /// The lanes in `mask` take their states in `to`.
    #[inline(always)]
    fn advance(&mut self, mask: Mask, to: [u64x4; 2]) {
        let m = u64x4::splat(mask as u64);
        for h in 0..2 {
            let bits = u64x4::from(HALVES[h].map(|k| 1 << k));
            self.state[h] = (m & bits).simd_eq(bits).select(to[h], self.state[h]);
        }
    }
}

/// `s·m + c` lane by lane, wrapping: the 64-bit product from three 32-bit ones (the low halves'
/// full product, and the two cross products, of which only the low halves count).
#[inline(always)]
fn jump(s: u64x4, m: u64, c: u64x4) -> u64x4 {
    let (lo, hi) = (u64x4::splat(m & 0xffff_ffff), u64x4::splat(m >> 32));
    let cross = mul_low32(s >> 32, lo) + mul_low32(s, hi);
    mul_low32(s, lo) + (cross << 32) + c
}

/// The full products of the lanes' low 32 bits.
#[inline(always)]
fn mul_low32(a: u64x4, b: u64x4) -> u64x4 {
    let low = u64x4::splat(0xffff_ffff);
    (a & low) * (b & low)
}

/// Which lanes each half of a [`Streams8`]'s states holds: their low 32-bit halves, taken
/// alternately two from each (one `vshufps` in each 128-bit half), are then in lane order.
const HALVES: [[usize; 4]; 2] = [[0, 1, 4, 5], [2, 3, 6, 7]];

/// Where lane k's state is: its half, and its place there.
#[inline(always)]
fn half_of(k: usize) -> (usize, usize) {
    (k >> 1 & 1, (k & 1) | (k >> 2) << 1)
}

/// [`uniform`](crate::rng) of the outputs of eight states (in [`HALVES`]' order): PCG32's
/// XSH RR output in each 64-bit lane, then the eight low halves' top 24 bits converted in one
/// vector.
#[inline(always)]
fn uniform8(s: [u64x4; 2]) -> f32x8 {
    let rotated = s.map(|s| {
        // The xorshift's 32 bits (bits 27..59 of `s ^ s >> 18`) in the lane's high half, and
        // copied into its low half: shifted right by the rotation, the low half is
        // `xsh.rotate_right(rot)`.
        let high = ((s >> 18) ^ s) << 5;
        let both = (high & u64x4::splat(0xffff_ffff_0000_0000)) | high >> 32;
        wide::bytemuck::cast::<u64x4, [u32; LANES]>(both >> (s >> 59))
    });
    let low: [u32; LANES] = std::array::from_fn(|k| {
        let (h, i) = half_of(k);
        rotated[h][2 * i]
    });
    let top = u32x8::from(low) >> 8;
    f32x8::from_i32x8(wide::bytemuck::cast::<u32x8, i32x8>(top)) * f32x8::splat(1.0 / 16_777_216.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lanes::{ALL, lane, lanes_of};
    use crate::rng::{Pattern, Stratification, mix64};

    /// A test's random numbers.
    struct Draws(u64);

    impl Draws {
        fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            mix64(self.0)
        }
    }

    fn bits(v: f32x8, k: usize) -> u32 {
        lane(v, k).to_bits()
    }

    /// The jump constants are those of repeated steps.
    #[test]
    fn the_halves_hold_every_lane_once() {
        for k in 0..LANES {
            let (h, i) = half_of(k);
            assert_eq!(HALVES[h][i], k);
        }
    }

    #[test]
    fn jumps_are_repeated_steps() {
        let mut draws = Draws(1);
        for _ in 0..1000 {
            let (s, c) = (draws.next(), draws.next() | 1);
            let mut stepped = s;
            for i in 0..JUMPS {
                stepped = stepped.wrapping_mul(Pcg32::MULTIPLIER).wrapping_add(c);
                let jumped = jump(
                    u64x4::splat(s),
                    MULTIPLIERS[i],
                    u64x4::splat(c.wrapping_mul(SUMS[i])),
                );
                assert_eq!(jumped.to_array(), [stepped; 4], "{i}");
            }
        }
    }

    /// Random masks over random request sequences, lanes restarted at random (from fresh
    /// streams and from samplers after a camera's requests): every lane's numbers are those of
    /// its scalar sampler making the same requests.
    #[test]
    fn every_lane_is_its_scalar_stream() {
        let mut draws = Draws(7);
        let mut lanes = Streams8::new();
        let mut scalar: [Sampler; LANES] = std::array::from_fn(|_| Sampler::new(0, 0));
        let mut started = 0;
        let mut requests = 0;
        for round in 0..4000 {
            // Restart some lanes (all in the first round).
            let restart = if round == 0 {
                ALL
            } else {
                (draws.next() & draws.next() & draws.next()) as Mask
            };
            for k in lanes_of(restart) {
                let (seed, id) = (draws.next() % 1000, draws.next());
                let mut s = Sampler::new(seed, id);
                match draws.next() % 4 {
                    0 => lanes.start(k, seed, id),
                    1 => {
                        s.next_2d_2d();
                        assert!(lanes.start_from(k, &s));
                    }
                    2 => {
                        s.next_2d();
                        s.skip_2d();
                        assert!(lanes.start_from(k, &s));
                    }
                    _ => {
                        s.next_1d();
                        assert!(lanes.start_from(k, &s));
                    }
                }
                scalar[k] = s;
                started += 1;
            }
            let mask = match draws.next() % 4 {
                0 => ALL,
                _ => draws.next() as Mask,
            };
            if draws.next().is_multiple_of(3) {
                let u = lanes.next_1d(mask);
                for k in lanes_of(mask) {
                    assert_eq!(bits(u, k), scalar[k].next_1d().to_bits(), "round {round}");
                }
            } else {
                let ((x0, y0), u, (x1, y1)) = lanes.next_2d_1d_2d(mask);
                for k in lanes_of(mask) {
                    let (a, b, c) = scalar[k].next_2d_1d_2d();
                    let want = [a.x, a.y, b, c.x, c.y].map(f32::to_bits);
                    let got = [x0, y0, u, x1, y1].map(|v| bits(v, k));
                    assert_eq!(got, want, "round {round} lane {k}");
                }
            }
            requests += mask.count_ones();
        }
        assert!(started >= 2000, "{started}");
        assert!(requests > 10_000, "{requests}");
    }

    /// A stratified sample is no stream: refused, and the lane keeps its stream.
    #[test]
    fn a_stratified_sampler_is_refused() {
        let pattern = Pattern::new(Stratification::Stratified { jitter: true }, 16).unwrap();
        let mut lanes = Streams8::new();
        lanes.start(3, 5, 9);
        assert!(!lanes.start_from(3, &Sampler::in_pattern(5, 0, &pattern, 2, 1)));
        let mut s = Sampler::new(5, 9);
        assert_eq!(bits(lanes.next_1d(ALL), 3), s.next_1d().to_bits());
    }
    /// One vertex's requests in lanes (out of line, for callgrind: `--toggle-collect` on it).
    #[inline(never)]
    fn vertex_lanes(s: &mut Streams8, mask: Mask) -> [f32x8; 5] {
        let ((x0, y0), u, (x1, y1)) = s.next_2d_1d_2d(mask);
        [x0, y0, u, x1, y1]
    }

    /// The same requests from eight scalar samplers, as a loop over lanes makes them.
    #[inline(never)]
    fn vertex_scalar(s: &mut [Sampler; LANES], mask: Mask) -> [[f32; LANES]; 5] {
        let mut out = [[0.0; LANES]; 5];
        for k in lanes_of(mask) {
            let (a, b, c) = s[k].next_2d_1d_2d();
            [a.x, a.y, b, c.x, c.y]
                .into_iter()
                .zip(&mut out)
                .for_each(|(v, o)| o[k] = v);
        }
        out
    }

    /// Russian roulette's request in lanes.
    #[inline(never)]
    fn roulette_lanes(s: &mut Streams8, mask: Mask) -> f32x8 {
        s.next_1d(mask)
    }

    /// The same request from eight scalar samplers.
    #[inline(never)]
    fn roulette_scalar(s: &mut [Sampler; LANES], mask: Mask) -> [f32; LANES] {
        let mut out = [0.0; LANES];
        for k in lanes_of(mask) {
            out[k] = s[k].next_1d();
        }
        out
    }

    /// Both kinds of call, many times (their instructions per call: callgrind on this test).
    #[test]
    fn vertex_calls() {
        let mut lanes = Streams8::new();
        let mut scalar: [Sampler; LANES] = std::array::from_fn(|k| Sampler::new(1, k as u64));
        for k in 0..LANES {
            lanes.start(k, 1, k as u64);
        }
        for _ in 0..1000 {
            let a = vertex_lanes(&mut lanes, std::hint::black_box(ALL));
            let b = vertex_scalar(&mut scalar, std::hint::black_box(ALL));
            assert_eq!(a.map(|v| v.to_array()), b);
            let a = roulette_lanes(&mut lanes, std::hint::black_box(ALL));
            assert_eq!(
                a.to_array(),
                roulette_scalar(&mut scalar, std::hint::black_box(ALL))
            );
        }
    }
}
