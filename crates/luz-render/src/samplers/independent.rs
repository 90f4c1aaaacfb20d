//! `independent`: independent uniform samples (Mitsuba 3's `independent`; PCG32 streams).
//!
//! | parameter      | type    | default | meaning            |
//! |----------------|---------|---------|--------------------|
//! | `sample_count` | integer | 4       | samples per pixel  |
//! | `seed`         | integer | 0       | offsets all streams |

use crate::sensor::SamplerSpec;
use luz_core::props::{Props, Result};
use luz_core::rng::Stratification;

pub fn create(props: &mut Props) -> Result<SamplerSpec> {
    spec(props, Stratification::Independent)
}

/// `sample_count` and `seed`, the parameters every sampler has; `sample_count` is rounded as
/// the sampler `kind` rounds it in Mitsuba 3.9 (`Stratification::round_count`), so that the spp
/// a scene asks for is the spp Mitsuba renders.
pub(crate) fn spec(props: &mut Props, kind: Stratification) -> Result<SamplerSpec> {
    let sample_count = props.count("sample_count", 4)?;
    if sample_count == 0 {
        return Err(props.error("sample_count", "must be at least 1"));
    }
    let seed = props.int("seed", 0)?;
    let seed = u64::try_from(seed)
        .map_err(|_| props.error("seed", format!("must be non-negative, got {seed}")))?;
    Ok(SamplerSpec {
        sample_count: kind.round_count(sample_count),
        seed,
        kind,
    })
}
