//! `ldsampler`: Mitsuba 3's low-discrepancy sampler (after Kollig & Keller 2002, "Efficient
//! multidimensional sampling"). Every 2D dimension of a pixel's N = 4^k samples is the same
//! (0,2)-sequence (van der Corput × Sobol's second dimension), so the N points form a
//! (0, 2k, 2)-net: one point in every dyadic box of area 1/N, square or not. The sequence is
//! scrambled per pixel (random digit XOR) and its order permuted per dimension, which
//! decorrelates the dimensions. No jitter: the scrambling randomizes the points.
//!
//! | parameter      | type    | default | meaning |
//! |----------------|---------|---------|---------|
//! | `sample_count` | integer | 4       | samples per pixel, rounded up to a power of 4 (Mitsuba: 5 → 16, 65 → 256) |
//! | `seed`         | integer | 0       | offsets all streams |

use crate::sensor::SamplerSpec;
use luz_core::props::{Props, Result};
use luz_core::rng::Stratification;

pub fn create(props: &mut Props) -> Result<SamplerSpec> {
    super::independent::spec(props, Stratification::LowDiscrepancy)
}
