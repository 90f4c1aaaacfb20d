//! `checkerboard`: two colours in a 2×2 checker pattern per unit of uv (Mitsuba 3's
//! `checkerboard`).
//!
//! | parameter | type              | default  | meaning                                  |
//! |-----------|-------------------|----------|------------------------------------------|
//! | `color0`  | rgb/float/texture | 0.4      | where frac(u) and frac(v) are on the same side of ½ |
//! | `color1`  | rgb/float/texture | 0.2      | elsewhere                                |
//! | `to_uv`   | transform         | identity | applied to the surface uv first          |
//!
//! Read as a scalar (`eval_1`, e.g. for roughness) the two patches are **swapped**, as in
//! Mitsuba 3.9.1, whose `eval_1` tests `mask.x != mask.y` where `eval` tests `==`: `color1`'s
//! `eval_1` where the colour lookup gives `color0`, and the reverse. luz matches it so that a
//! roughness checkerboard renders as in Mitsuba (checked with `Texture.eval_1` there: color0 =
//! 0.7, color1 = 0.02 gives 0.02 at uv (0.1, 0.1), where `eval` gives 0.7).

use crate::UvTransform;
use glam::{Vec2, Vec3};
use luz_core::Rgb;
use luz_core::props::{Props, Result};
use luz_core::texture::{RgbParam, Texture};
use std::sync::Arc;

pub struct Checkerboard {
    /// The nested colours; a constant one is read without a call ([`RgbParam`]).
    pub color0: RgbParam,
    pub color1: RgbParam,
    /// Their [`Texture::eval_1`] where they are constant (the same everywhere, as the colour).
    scalar0: Option<f32>,
    scalar1: Option<f32>,
    pub to_uv: UvTransform,
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Texture>> {
    let color0 = props.texture("color0", Vec3::splat(0.4))?;
    let color1 = props.texture("color1", Vec3::splat(0.2))?;
    let to_uv = props
        .transform_opt("to_uv")?
        .map_or(UvTransform::IDENTITY, |m| UvTransform::from_mat4(&m));
    Ok(Arc::new(Checkerboard::new(color0, color1, to_uv)))
}

/// [`Texture::eval_1`] of `t`, read once, when `t` is constant.
fn constant_scalar(t: &RgbParam) -> Option<f32> {
    t.constant().map(|_| t.eval_1(Vec2::ZERO))
}

/// `t`'s [`Texture::eval_1`] at `uv`, from `scalar` when `t` is constant.
#[inline(always)]
fn scalar(t: &RgbParam, scalar: Option<f32>, uv: Vec2) -> f32 {
    match scalar {
        Some(x) => x,
        None => t.eval_1(uv),
    }
}

impl Checkerboard {
    pub fn new(color0: Arc<dyn Texture>, color1: Arc<dyn Texture>, to_uv: UvTransform) -> Self {
        let (color0, color1) = (RgbParam::new(color0), RgbParam::new(color1));
        Checkerboard {
            scalar0: constant_scalar(&color0),
            scalar1: constant_scalar(&color1),
            color0,
            color1,
            to_uv,
        }
    }

    /// Whether the colour lookup at `uv` gives `color0`: frac(u) and frac(v) on the same side of
    /// ½ (after `to_uv`).
    fn is_color0(&self, uv: Vec2) -> bool {
        let t = self.to_uv.apply(uv);
        let a = t.x - t.x.floor() > 0.5;
        let b = t.y - t.y.floor() > 0.5;
        a == b
    }
}

impl Texture for Checkerboard {
    fn eval(&self, uv: Vec2) -> Rgb {
        // The nested textures are looked up at the surface uv, as Mitsuba does.
        if self.is_color0(uv) {
            self.color0.eval(uv)
        } else {
            self.color1.eval(uv)
        }
    }

    fn eval_1(&self, uv: Vec2) -> f32 {
        // Mitsuba 3.9.1's swapped patches (see the module documentation).
        if self.is_color0(uv) {
            scalar(&self.color1, self.scalar1, uv)
        } else {
            scalar(&self.color0, self.scalar0, uv)
        }
    }

    fn mean(&self) -> Rgb {
        0.5 * (self.color0.mean() + self.color1.mean())
    }

    fn max(&self) -> f32 {
        self.color0.max().max(self.color1.max())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use luz_core::texture::ConstantTexture;

    fn board(to_uv: UvTransform) -> Checkerboard {
        Checkerboard::new(
            Arc::new(ConstantTexture(Vec3::splat(0.4))),
            Arc::new(ConstantTexture(Vec3::splat(0.2))),
            to_uv,
        )
    }

    #[test]
    fn pattern_matches_mitsuba() {
        // Values from Mitsuba 3.9.1's checkerboard with its defaults.
        let b = board(UvTransform::IDENTITY);
        for (u, v, want) in [
            (0.1, 0.1, 0.4),
            (0.6, 0.1, 0.2),
            (0.1, 0.6, 0.2),
            (0.6, 0.6, 0.4),
            (1.1, 0.1, 0.4),
            (-0.1, 0.1, 0.2),
        ] {
            assert_eq!(b.eval(Vec2::new(u, v)).x, want, "({u}, {v})");
        }
        assert!((b.mean().x - 0.3).abs() < 1e-6);
        assert_eq!(b.max(), 0.4);
    }

    /// Mitsuba 3.9.1's checkerboard (color0 = 0.7, color1 = 0.02) read with `eval` and
    /// `eval_1` at the same points: the scalar lookup has the patches swapped.
    #[test]
    fn eval_1_matches_mitsuba_with_its_swapped_patches() {
        let b = Checkerboard::new(
            Arc::new(ConstantTexture(Vec3::splat(0.7))),
            Arc::new(ConstantTexture(Vec3::splat(0.02))),
            UvTransform::IDENTITY,
        );
        for (u, v, eval, eval_1) in [
            (0.1, 0.1, 0.7, 0.02),
            (0.6, 0.1, 0.02, 0.7),
            (0.1, 0.6, 0.02, 0.7),
            (0.6, 0.6, 0.7, 0.02),
            (1.1, 0.1, 0.7, 0.02),
            (-0.1, 0.1, 0.02, 0.7),
            (0.5, 0.1, 0.7, 0.02),
            (0.25, 0.75, 0.02, 0.7),
        ] {
            let uv = Vec2::new(u, v);
            assert_eq!(b.eval(uv).x, eval, "eval ({u}, {v})");
            assert_eq!(b.eval_1(uv), eval_1, "eval_1 ({u}, {v})");
        }
        // Mitsuba with to_uv = scale(2, 3): eval_1 0.02 at (0.1, 0.1), 0.7 at (0.3, 0.1) and
        // at (0.1, 0.2).
        let m = glam::Mat4::from_scale(Vec3::new(2.0, 3.0, 1.0));
        let s = Checkerboard {
            to_uv: UvTransform::from_mat4(&m),
            ..b
        };
        assert_eq!(s.eval_1(Vec2::new(0.1, 0.1)), 0.02);
        assert_eq!(s.eval_1(Vec2::new(0.3, 0.1)), 0.7);
        assert_eq!(s.eval_1(Vec2::new(0.1, 0.2)), 0.7);
        // Nested colours read as scalars by their own rule: an rgb gives its channel mean
        // (Mitsuba: color0 = rgb(0.5, 0.1, 0.2) reads 0.26666668 where eval_1 takes color0).
        let c = Checkerboard::new(
            Arc::new(ConstantTexture(Vec3::new(0.5, 0.1, 0.2))),
            Arc::new(ConstantTexture(Vec3::splat(0.02))),
            UvTransform::IDENTITY,
        );
        assert!((c.eval_1(Vec2::new(0.6, 0.1)) - 0.266_666_7).abs() < 1e-7);
        assert_eq!(c.eval_1(Vec2::new(0.1, 0.1)), 0.02);
    }

    #[test]
    fn to_uv_translation_shifts_the_pattern() {
        let m = glam::Mat4::from_translation(Vec3::new(0.6, 0.0, 0.0));
        let b = board(UvTransform::from_mat4(&m));
        assert_eq!(b.eval(Vec2::new(0.1, 0.1)).x, 0.2);
        assert_eq!(b.eval(Vec2::new(0.6, 0.1)).x, 0.4);
    }
}
