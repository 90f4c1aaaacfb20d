//! BSDF plugins. Each model is one file; this list is the whole registry.
//!
//! Adding a model: write `src/<model>.rs` with `pub fn create(props: &mut Props) ->
//! Result<Arc<dyn Bsdf>>`, then add one line below. The registry-wide tests in `tests/` pick it up.

use luz_core::bsdf::Bsdf;
use std::sync::Arc;

/// Whether every component of `v` is finite: `Vec3::is_finite` without its three tests and
/// branches. x·0 is ±0 for finite x and NaN for ±∞ or NaN, so the sum of the three products
/// is ±0 exactly when all three are finite.
#[inline(always)]
pub(crate) fn all_finite(v: glam::Vec3) -> bool {
    v.x * 0.0 + v.y * 0.0 + v.z * 0.0 == 0.0
}

mod conductor_presets;
pub mod fresnel;
pub mod ior;
pub mod microfacet;

luz_core::plugin_registry! { "bsdf", Arc<dyn Bsdf>;
    diffuse => ["diffuse", "lambert"],
    twosided => ["twosided"],
    conductor => ["conductor"],
    roughconductor => ["roughconductor"],
    phong => ["phong"],
    blinn => ["blinn"],
    ward => ["ward"],
    cooktorrance => ["cooktorrance"],
    dielectric => ["dielectric"],
    thindielectric => ["thindielectric"],
    roughdielectric => ["roughdielectric"],
    null => ["null"],
    blendbsdf => ["blendbsdf"],
    mask => ["mask"],
    normalmap => ["normalmap"],
    plastic => ["plastic"],
    roughplastic => ["roughplastic"],
}
