//! `orthogonal`: Mitsuba 3's orthogonal-array sampler (Jarosz et al. 2019, "Orthogonal array
//! sampling for Monte Carlo rendering"). The N = p² samples of a pixel (p prime) are the rows of
//! an orthogonal array: with the default strength 2 (Bose's construction), every pair among the
//! first p + 1 dimensions is stratified on a p×p grid, and every dimension alone into N strata
//! (the Latin-hypercube offsets). A 2D request takes two consecutive dimensions, as in Mitsuba,
//! and each takes its offset from the other's symbol (a 1D request: from the next dimension's);
//! Mitsuba, whose 2D requests are two 1D ones, pairs an odd dimension with the one before it.
//!
//! | parameter      | type    | default | meaning |
//! |----------------|---------|---------|---------|
//! | `sample_count` | integer | 4       | samples per pixel, rounded up to the square of a prime (Mitsuba: 10 → 25, 64 → 121) |
//! | `strength`     | integer | 2       | strength t of the array, 2…8; t ≠ 2 uses Bush's OA(p^t) (Mitsuba: the sample count stays p², drawn from the p^t rows) |
//! | `seed`         | integer | 0       | offsets all streams |
//! | `jitter`       | boolean | true    | a random position inside the sub-stratum (false: its centre) |

use crate::sensor::SamplerSpec;
use luz_core::props::{Props, Result};
use luz_core::rng::Stratification;

pub fn create(props: &mut Props) -> Result<SamplerSpec> {
    let strength = props.int("strength", 2)?;
    if !(2..=8).contains(&strength) {
        return Err(props.error(
            "strength",
            format!("must be between 2 and 8, got {strength}"),
        ));
    }
    let jitter = props.bool("jitter", true)?;
    super::independent::spec(
        props,
        Stratification::Orthogonal {
            strength: strength as u32,
            jitter,
        },
    )
}
