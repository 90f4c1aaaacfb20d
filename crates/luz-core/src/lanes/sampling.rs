//! Sample warps in lanes (the lane forms of `crate::sampling`).

#[allow(unused_imports)]
use super::*;
