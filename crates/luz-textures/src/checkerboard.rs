//! `checkerboard`: two colours in a 2×2 checker pattern per unit of uv (Mitsuba 3's
//! `checkerboard`).
//!
//! | parameter | type              | default  | meaning                                  |
//! |-----------|-------------------|----------|------------------------------------------|
//! | `color0`  | rgb/float/texture | 0.4      | where frac(u) and frac(v) are on the same side of ½ |
//! | `color1`  | rgb/float/texture | 0.2      | elsewhere                                |
//! | `to_uv`   | transform         | identity | applied to the surface uv first          |

use crate::UvTransform;
use glam::{Vec2, Vec3};
use luz_core::Rgb;
use luz_core::props::{Props, Result};
use luz_core::texture::Texture;
use std::sync::Arc;

pub struct Checkerboard {
    pub color0: Arc<dyn Texture>,
    pub color1: Arc<dyn Texture>,
    pub to_uv: UvTransform,
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Texture>> {
    let color0 = props.texture("color0", Vec3::splat(0.4))?;
    let color1 = props.texture("color1", Vec3::splat(0.2))?;
    let to_uv = props
        .transform_opt("to_uv")?
        .map_or(UvTransform::IDENTITY, |m| UvTransform::from_mat4(&m));
    Ok(Arc::new(Checkerboard {
        color0,
        color1,
        to_uv,
    }))
}

impl Texture for Checkerboard {
    fn eval(&self, uv: Vec2) -> Rgb {
        let t = self.to_uv.apply(uv);
        let a = t.x - t.x.floor() > 0.5;
        let b = t.y - t.y.floor() > 0.5;
        // The nested textures are looked up at the surface uv, as Mitsuba does.
        if a == b {
            self.color0.eval(uv)
        } else {
            self.color1.eval(uv)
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
        Checkerboard {
            color0: Arc::new(ConstantTexture(Vec3::splat(0.4))),
            color1: Arc::new(ConstantTexture(Vec3::splat(0.2))),
            to_uv,
        }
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

    #[test]
    fn to_uv_translation_shifts_the_pattern() {
        let m = glam::Mat4::from_translation(Vec3::new(0.6, 0.0, 0.0));
        let b = board(UvTransform::from_mat4(&m));
        assert_eq!(b.eval(Vec2::new(0.1, 0.1)).x, 0.2);
        assert_eq!(b.eval(Vec2::new(0.6, 0.1)).x, 0.4);
    }
}
