//! BSDF plugins. Each model is one file; this list is the whole registry.
//!
//! Adding a model: write `src/<model>.rs` with `pub fn create(props: &mut Props) ->
//! Result<Arc<dyn Bsdf>>`, then add one line below. The registry-wide tests in `tests/` pick it up.

use luz_core::bsdf::Bsdf;
use std::sync::Arc;

pub(crate) use luz_core::simd_math::all_finite;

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
