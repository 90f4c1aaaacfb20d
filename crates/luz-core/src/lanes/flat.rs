//! Interactions on flat triangles, spawned rays and the BSDF calls around them, in lanes.

#[allow(unused_imports)]
use super::*;
