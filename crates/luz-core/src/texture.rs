//! Textures: colour-valued functions of the surface parameterization, which scalar parameters
//! (roughness) read as one number through [`Texture::eval_1`].
//!
//! `eval_1` follows Mitsuba 3.9.1 per texture, checked with `Texture.eval_1` there: a constant
//! (`<float>`, or Mitsuba's `srgb` for `<rgb>`) gives the mean of its channels (its value, for a
//! grey), a bitmap the Rec. 709 luminance of its (interpolated) texel, and a checkerboard the
//! `eval_1` of one of its two nested textures.

use crate::Rgb;
use glam::Vec2;
use std::sync::Arc;

pub trait Texture: Send + Sync {
    fn eval(&self, uv: Vec2) -> Rgb;
    /// The texture read as a scalar (roughness and other float parameters), Mitsuba 3's
    /// `eval_1`; the rule is each texture's own (see the module documentation).
    fn eval_1(&self, uv: Vec2) -> f32;
    /// Average over the texture's domain (for sampling weights and energy estimates).
    fn mean(&self) -> Rgb;
    /// Largest value of any channel anywhere (for parameter checks).
    fn max(&self) -> f32;
    /// `Some(c)` when the texture is the colour `c` everywhere, so that a model can read it once
    /// instead of at every lookup.
    fn constant(&self) -> Option<Rgb> {
        None
    }
    /// [`Texture::eval`] as a pair of scalars, x's and y's bits in a u64 and then z, for
    /// [`RgbParam::eval`]: a pair comes back from a call in registers, an `Rgb` through memory,
    /// and that memory would also be where the constant's branch leaves its colour for the
    /// caller to reload. Provided (and not to be overridden): each texture's own `eval`,
    /// statically dispatched, then packed.
    fn eval_packed(&self, uv: Vec2) -> (u64, f32) {
        let c = self.eval(uv);
        (c.x.to_bits() as u64 | (c.y.to_bits() as u64) << 32, c.z)
    }
}

/// A colour parameter read at every lookup (a BSDF's albedo, an emitter's radiance): a constant
/// one, the usual case, is kept inline and read without a call through the trait object.
#[derive(Clone)]
pub struct RgbParam {
    constant: Option<Rgb>,
    texture: Arc<dyn Texture>,
}

impl RgbParam {
    pub fn new(texture: Arc<dyn Texture>) -> RgbParam {
        RgbParam {
            constant: texture.constant(),
            texture,
        }
    }

    /// The colour `c` everywhere.
    pub fn constant(c: Rgb) -> RgbParam {
        RgbParam::new(Arc::new(ConstantTexture(c)))
    }

    /// `Some(c)` when the parameter is the colour `c` everywhere (its [`Texture::constant`]).
    #[inline(always)]
    pub fn as_constant(&self) -> Option<Rgb> {
        self.constant
    }

    /// [`Texture::eval`], bit for bit.
    #[inline(always)]
    pub fn eval(&self, uv: Vec2) -> Rgb {
        match self.constant {
            Some(c) => c,
            None => {
                let (xy, z) = self.texture.eval_packed(uv);
                Rgb::new(
                    f32::from_bits(xy as u32),
                    f32::from_bits((xy >> 32) as u32),
                    z,
                )
            }
        }
    }
}

impl From<Arc<dyn Texture>> for RgbParam {
    fn from(texture: Arc<dyn Texture>) -> RgbParam {
        RgbParam::new(texture)
    }
}

impl std::ops::Deref for RgbParam {
    type Target = dyn Texture;
    fn deref(&self) -> &(dyn Texture + 'static) {
        &*self.texture
    }
}

/// A single colour everywhere: what `<rgb>` and `<float>` parameters become.
#[derive(Clone, Copy, Debug)]
pub struct ConstantTexture(pub Rgb);

impl ConstantTexture {
    /// The scalar value: the mean of the channels, as Mitsuba 3's `srgb` texture's `eval_1`;
    /// exactly the value for a grey, so that `<float>` roughness reads back unchanged.
    pub fn value_1(&self) -> f32 {
        let c = self.0;
        if c.x == c.y && c.y == c.z {
            c.x
        } else {
            (c.x + c.y + c.z) / 3.0
        }
    }
}

impl Texture for ConstantTexture {
    fn eval(&self, _uv: Vec2) -> Rgb {
        self.0
    }
    fn eval_1(&self, _uv: Vec2) -> f32 {
        self.value_1()
    }
    fn mean(&self) -> Rgb {
        self.0
    }
    fn max(&self) -> f32 {
        self.0.max_element()
    }
    fn constant(&self) -> Option<Rgb> {
        Some(self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_eval_1_is_the_channel_mean_and_exact_for_grey() {
        // Mitsuba 3.9.1: srgb [0.5, 0.1, 0.2] → eval_1 0.26666668.
        let c = ConstantTexture(Rgb::new(0.5, 0.1, 0.2));
        assert!((c.eval_1(Vec2::ZERO) - 0.266_666_7).abs() < 1e-7);
        assert_eq!(c.constant(), Some(Rgb::new(0.5, 0.1, 0.2)));
        // A grey reads back bit for bit, including values whose triple sum rounds.
        for v in [0.1f32, 0.3, 1e-4, 0.7, 123.456] {
            assert_eq!(
                ConstantTexture(Rgb::splat(v)).eval_1(Vec2::new(0.3, 0.9)),
                v
            );
        }
    }
}
