//! `tent`: max(0, 1 − |x|/radius), default radius 1.

use crate::film::Rfilter;
use luz_core::props::{Props, Result};

pub fn create(props: &mut Props) -> Result<Rfilter> {
    let radius = props.float("radius", 1.0)?;
    super::check_radius(props, "radius", radius)?;
    Ok(Rfilter::Tent { radius })
}
