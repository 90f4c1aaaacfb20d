//! `sobol`: luz's own low-discrepancy sampler (Mitsuba 3 has none). Every 2D dimension of a
//! pixel's samples is the (0,2)-sequence (van der Corput × Sobol's second dimension), Owen-
//! scrambled with a hash per pixel and dimension (Laine–Karras permutation; Burley 2020,
//! "Practical Hash-based Owen Scrambling"), and its order shuffled per dimension by Owen-
//! scrambling the sample index, which decorrelates the dimensions. The shuffle maps aligned
//! blocks of 2^k indices onto aligned blocks, so any 2^k consecutive samples from a multiple of
//! 2^k — in particular the first 2^k — form a (0, k, 2)-net in every 2D dimension: one point
//! in every dyadic box of area 2^−k. Unlike `ldsampler`, the sequence is progressive: there are
//! no sets, any sample count is unbiased, and counts need no rounding (powers of two give full
//! nets). Owen scrambling randomizes the points, so there is no jitter and no PCG32 stream.
//!
//! | parameter      | type    | default | meaning |
//! |----------------|---------|---------|---------|
//! | `sample_count` | integer | 4       | samples per pixel, not rounded (powers of two stratify best) |
//! | `seed`         | integer | 0       | selects the scrambles and shuffles |

use crate::sensor::SamplerSpec;
use luz_core::props::{Props, Result};
use luz_core::rng::Stratification;

pub fn create(props: &mut Props) -> Result<SamplerSpec> {
    super::independent::spec(props, Stratification::Sobol)
}
