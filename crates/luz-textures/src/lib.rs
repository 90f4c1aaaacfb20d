//! Texture plugins (Mitsuba 3's `bitmap` and `checkerboard`) and the RGB image loader shared
//! with image-based emitters (`envmap`). Each texture is one file; this list is the registry.
//!
//! uv conventions are Mitsuba 3's: a lookup at (u, v) reads texel (⌊u·W⌋, ⌊v·H⌋) with row 0 the
//! first (top) row of the file, so v grows downwards in the image; `to_uv` maps the surface uv
//! first (its 2D part: rows 0 and 1 of the 4×4 matrix, columns 0, 1 and 3).

use glam::{Mat4, Vec2};
use luz_core::texture::Texture;
use std::sync::Arc;

pub mod image;

luz_core::plugin_registry! { "texture", Arc<dyn Texture>;
    bitmap => ["bitmap"],
    checkerboard => ["checkerboard"],
}

/// The 2D affine part of a `to_uv` transform, as Mitsuba 3 extracts it.
#[derive(Clone, Copy, Debug)]
pub struct UvTransform {
    pub m: [[f32; 3]; 2],
}

impl UvTransform {
    pub const IDENTITY: UvTransform = UvTransform {
        m: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
    };

    pub fn from_mat4(t: &Mat4) -> UvTransform {
        // glam is column-major: `col(j)[i]` is row i, column j.
        let r = |i: usize, j: usize| t.col(j)[i];
        UvTransform {
            m: [[r(0, 0), r(0, 1), r(0, 3)], [r(1, 0), r(1, 1), r(1, 3)]],
        }
    }

    pub fn apply(&self, uv: Vec2) -> Vec2 {
        let m = &self.m;
        Vec2::new(
            m[0][0] * uv.x + m[0][1] * uv.y + m[0][2],
            m[1][0] * uv.x + m[1][1] * uv.y + m[1][2],
        )
    }
}
