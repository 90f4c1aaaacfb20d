//! `stratified`: Mitsuba 3's stratified sampler. Every 1D dimension of a pixel's N samples is
//! split into N strata and every 2D dimension into a √N×√N grid, one sample per stratum, in an
//! order shuffled per dimension (so dimensions are not correlated), jittered within the stratum.
//!
//! | parameter      | type    | default | meaning |
//! |----------------|---------|---------|---------|
//! | `sample_count` | integer | 4       | samples per pixel, rounded up to a square (Mitsuba: 5 → 9) |
//! | `seed`         | integer | 0       | offsets all streams |
//! | `jitter`       | boolean | true    | a random position inside the stratum (false: its centre) |
//!
//! How a render's spp meets the set size: see `crate::renderer` (sets of the rounded spp the
//! render plans; more samples form further sets).

use crate::sensor::SamplerSpec;
use luz_core::props::{Props, Result};
use luz_core::rng::Stratification;

pub fn create(props: &mut Props) -> Result<SamplerSpec> {
    let jitter = props.bool("jitter", true)?;
    super::independent::spec(props, Stratification::Stratified { jitter })
}
