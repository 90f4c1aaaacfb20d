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
pub mod emitter;
pub mod geometry;
pub mod interaction;
pub mod props;
pub mod rng;
pub mod sampling;
pub mod scene;
pub mod shape;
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
