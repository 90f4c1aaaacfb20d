//! Emitter sampling in lanes.

#[allow(unused_imports)]
use super::*;
