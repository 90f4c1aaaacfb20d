//! luz-core: the contracts every plugin implements and the machinery they share.
//!
//! - [`bsdf`], [`emitter`], [`shape`], [`texture`]: one interface file per concept;
//! - [`props`]: the property bag each plugin reads its parameters from (unread keys are errors);
//! - [`scene`]: shapes and emitters behind one BVH, ray queries and emitter sampling;
//! - [`geometry`], [`sampling`], [`rng`]: frames, rays, warps and random numbers.
//!
//! Conventions (see ARCHITECTURE.md): directions point away from the surface; `wi` is the
//! direction towards the previous path vertex (the camera side), `wo` the sampled one; BSDF `eval`
//! returns f without the cosine; solid-angle pdfs unless a name says otherwise.

pub mod bsdf;
pub mod bvh;
pub mod emitter;
pub mod geometry;
pub mod group;
pub mod interaction;
pub mod lanes;
pub mod medium;
pub mod props;
pub mod rng;
pub mod sampling;
pub mod scene;
pub mod shape;
pub mod simd_math;
pub mod texture;

pub use glam::{Mat4, Vec2, Vec3};

/// Linear RGB radiometric quantity, as in Mitsuba's `*_rgb` variants.
pub type Rgb = Vec3;

pub const PI: f32 = std::f32::consts::PI;
pub const INV_PI: f32 = std::f32::consts::FRAC_1_PI;
pub const INV_TWO_PI: f32 = 0.5 * std::f32::consts::FRAC_1_PI;
pub const INV_FOUR_PI: f32 = 0.25 * std::f32::consts::FRAC_1_PI;

/// Luminance of a linear sRGB/Rec.709 colour.
pub fn luminance(c: Rgb) -> f32 {
    0.212671 * c.x + 0.715160 * c.y + 0.072169 * c.z
}

/// Declares a plugin registry: one line per plugin gives its module and the names it is known by.
///
/// ```text
/// luz_core::plugin_registry! { "bsdf", Arc<dyn Bsdf>;
///     diffuse => ["diffuse", "lambert"],
/// }
/// ```
/// expands to the `mod` declarations, `REGISTRY` (name → constructor), `names()` and `create()`,
/// which reports an unknown name with the list of supported ones. Each module provides
/// `pub fn create(props: &mut Props) -> luz_core::props::Result<T>`.
#[macro_export]
macro_rules! plugin_registry {
    ($kind:literal, $out:ty; $($module:ident => [$($name:literal),+ $(,)?]),* $(,)?) => {
        $(pub mod $module;)*

        pub type Constructor = fn(&mut $crate::props::Props) -> $crate::props::Result<$out>;

        /// Every plugin of this kind, by the names scene files use.
        pub const REGISTRY: &[(&str, Constructor)] = &[$($(($name, $module::create)),+),*];

        pub fn names() -> Vec<&'static str> {
            REGISTRY.iter().map(|e| e.0).collect()
        }

        /// Builds the plugin named by `props.plugin`.
        pub fn create(props: &mut $crate::props::Props) -> $crate::props::Result<$out> {
            match REGISTRY.iter().find(|e| e.0 == props.plugin) {
                Some((_, ctor)) => ctor(props),
                None => Err($crate::props::Error::at(
                    &props.pos,
                    format!(
                        "unknown {} type '{}'; supported: {}",
                        $kind,
                        props.plugin,
                        names().join(", ")
                    ),
                )),
            }
        }
    };
}
