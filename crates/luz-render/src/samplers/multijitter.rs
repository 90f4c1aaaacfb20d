//! `multijitter`: Mitsuba 3's correlated multi-jittered sampler (Kensler 2013). A pixel's N
//! samples lie one per cell of an m×n grid in every 2D dimension and one per stratum of N in
//! each axis's projection; the sub-cell offsets are permutations shared by a whole column (row),
//! which is what "correlated" means and what keeps samples from clumping.
//!
//! | parameter      | type    | default | meaning |
//! |----------------|---------|---------|---------|
//! | `sample_count` | integer | 4       | samples per pixel, rounded up to n·⌈N/n⌉ with n = ⌊√N⌋ (Mitsuba: 10 → 12) |
//! | `seed`         | integer | 0       | offsets all streams |
//! | `jitter`       | boolean | true    | a random position inside the sub-cell (false: its centre) |
//!
//! 1D dimensions are stratified into N strata, as Mitsuba's.

use crate::sensor::SamplerSpec;
use luz_core::props::{Props, Result};
use luz_core::rng::Stratification;

pub fn create(props: &mut Props) -> Result<SamplerSpec> {
    let jitter = props.bool("jitter", true)?;
    super::independent::spec(props, Stratification::Multijitter { jitter })
}
