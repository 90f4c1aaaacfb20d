//! Textures: colour-valued functions of the surface parameterization.

use crate::Rgb;
use glam::Vec2;

pub trait Texture: Send + Sync {
    fn eval(&self, uv: Vec2) -> Rgb;
    /// Average over the texture's domain (for sampling weights and energy estimates).
    fn mean(&self) -> Rgb;
    /// Largest value of any channel anywhere (for parameter checks).
    fn max(&self) -> f32;
}

/// A single colour everywhere: what `<rgb>` and `<float>` parameters become.
#[derive(Clone, Copy, Debug)]
pub struct ConstantTexture(pub Rgb);

impl Texture for ConstantTexture {
    fn eval(&self, _uv: Vec2) -> Rgb {
        self.0
    }
    fn mean(&self) -> Rgb {
        self.0
    }
    fn max(&self) -> f32 {
        self.0.max_element()
    }
}
