//! `box`: weight 1 within `radius` (default 0.5: each sample lands in exactly one pixel).

use crate::film::Rfilter;
use luz_core::props::{Props, Result};

pub fn create(props: &mut Props) -> Result<Rfilter> {
    let radius = props.float("radius", 0.5)?;
    super::check_radius(props, "radius", radius)?;
    Ok(Rfilter::Box { radius })
}
