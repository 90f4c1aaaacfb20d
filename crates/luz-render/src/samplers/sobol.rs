//! `sobol`: luz's own low-discrepancy sampler (Mitsuba 3 has none). Every 2D dimension of a
//! pixel's samples is the (0,2)-sequence (van der Corput × Sobol's second dimension), Owen-
//! scrambled with a hash per pixel and dimension (Laine–Karras permutation; Burley 2020,
//! "Practical Hash-based Owen Scrambling"), with its order shuffled per dimension by a random
//! permutation (an affine map of GF(2^m); Kensler's hash above 4096) inside aligned blocks of
//! 2^m indices, 2^m the sample count rounded up to a power of two; the shuffle decorrelates the
//! dimensions. The points of a block are an aligned block of the sequence, so the first 2^m
//! samples of a pixel — and the first 2^k for any k ≥ m, e.g. a render that continues past the
//! planned count — form a (0, k, 2)-net in every 2D dimension: one point in every dyadic box of
//! area 2^−k, square or not (1D dimensions: one per stratum of 2^−k). Compared with `ldsampler`: Owen rather than XOR
//! scrambling (it randomizes the points inside their boxes), and nets at every power of two
//! rather than 4^k. Counts are not rounded (a prefix of a block is unbiased, only less
//! stratified); there is no jitter and no PCG32 stream.
//!
//! | parameter      | type    | default | meaning |
//! |----------------|---------|---------|---------|
//! | `sample_count` | integer | 4       | samples per pixel, not rounded (powers of two give full nets) |
//! | `seed`         | integer | 0       | selects the scrambles and shuffles |

use crate::sensor::SamplerSpec;
use luz_core::props::{Props, Result};
use luz_core::rng::Stratification;

pub fn create(props: &mut Props) -> Result<SamplerSpec> {
    super::independent::spec(props, Stratification::Sobol)
}
