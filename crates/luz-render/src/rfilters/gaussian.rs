//! `gaussian`: a Gaussian of standard deviation `stddev` (default 0.5) truncated at 4σ and
//! shifted to reach zero there, as Mitsuba 3.

use crate::film::Rfilter;
use luz_core::props::{Props, Result};

pub fn create(props: &mut Props) -> Result<Rfilter> {
    let stddev = props.float("stddev", 0.5)?;
    super::check_radius(props, "stddev", 4.0 * stddev)?;
    Ok(Rfilter::Gaussian { stddev })
}
