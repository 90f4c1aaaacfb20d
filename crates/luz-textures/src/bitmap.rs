//! `bitmap`: an image texture (Mitsuba 3's `bitmap`).
//!
//! | parameter     | type      | default    | meaning                                              |
//! |---------------|-----------|------------|------------------------------------------------------|
//! | `filename`    | string    | required   | PNG/JPEG (sRGB-decoded unless `raw`) or EXR (linear) |
//! | `filter_type` | string    | `bilinear` | `bilinear` or `nearest`                              |
//! | `wrap_mode`   | string    | `repeat`   | `repeat`, `mirror` or `clamp`                        |
//! | `raw`         | boolean   | false      | keep PNG/JPEG values as stored (no sRGB decoding)    |
//! | `to_uv`       | transform | identity   | applied to the surface uv before the lookup          |
//!
//! As Mitsuba 3: (u, v) falls in texel (⌊u·W⌋, ⌊v·H⌋), row 0 being the first row of the file;
//! bilinear filtering interpolates between texel centres (u·W − ½, v·H − ½); wrapping acts on
//! texel indices (mirror: …, 1, 0 | 0, 1, …, W−1 | W−1, …).
//!
//! Read as a scalar (`eval_1`, e.g. for roughness), the texture gives the Rec. 709 luminance of
//! the filtered RGB value (a grey's value exactly), and PNG/JPEG values are sRGB-decoded unless
//! `raw` just as for colours; both as Mitsuba 3.9.1, where a grey 8-bit texel of 64 reads as
//! 0.0513 (0.251 with `raw`) and the RGB texel (200, 50, 10) as 0.1459 (0.3099 with `raw`).

use crate::UvTransform;
use crate::image::{RgbImage, load};
use glam::Vec2;
use luz_core::props::{Error, Props, Result};
use luz_core::texture::Texture;
use luz_core::{Rgb, luminance};
use std::sync::Arc;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Filter {
    Nearest,
    Bilinear,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    Repeat,
    Mirror,
    Clamp,
}

impl Wrap {
    /// Texel index `i` wrapped into 0..n.
    // Inlined for the usual index inside the image, which every mode keeps as it is, and for
    // a repeat one period off (a bilinear lookup's neighbour across the edge, a uv tiled
    // twice: most indices outside); the other wrapping out of line.
    #[inline(always)]
    pub fn index(self, i: i64, n: u32) -> u32 {
        let n64 = n as i64;
        if (0..n64).contains(&i) {
            return i as u32;
        }
        let j = if i < 0 { i + n64 } else { i - n64 };
        if self == Wrap::Repeat && (0..n64).contains(&j) {
            j as u32
        } else {
            self.index_outside(i, n)
        }
    }

    /// [`Self::index`] of an index outside 0..n.
    #[inline(never)]
    fn index_outside(self, i: i64, n: u32) -> u32 {
        let n = n as i64;
        let j = match self {
            Wrap::Repeat => i.rem_euclid(n),
            Wrap::Clamp => i.clamp(0, n - 1),
            Wrap::Mirror => {
                let m = i.rem_euclid(2 * n);
                if m >= n { 2 * n - 1 - m } else { m }
            }
        };
        j as u32
    }
}

pub struct Bitmap {
    image: RgbImage,
    filter: Filter,
    wrap: Wrap,
    to_uv: UvTransform,
    /// (W, H) as f32, for the lookups.
    res: Vec2,
    mean: Rgb,
    max: f32,
}

impl Bitmap {
    pub fn new(image: RgbImage, filter: Filter, wrap: Wrap, to_uv: UvTransform) -> Bitmap {
        let sum = image
            .data
            .iter()
            .fold(glam::DVec3::ZERO, |s, c| s + c.as_dvec3());
        let mean = (sum / image.data.len() as f64).as_vec3();
        let max = image
            .data
            .iter()
            .fold(0.0f32, |m, c| m.max(c.max_element()));
        Bitmap {
            res: Vec2::new(image.width as f32, image.height as f32),
            image,
            filter,
            wrap,
            to_uv,
            mean,
            max,
        }
    }

    fn fetch(&self, x: i64, y: i64) -> Rgb {
        let (w, h) = (self.image.width, self.image.height);
        self.image
            .texel(self.wrap.index(x, w), self.wrap.index(y, h))
    }
}

/// ⌊x⌋ as an index, saturating for huge or non-finite coordinates.
fn floor_index(x: f32) -> i64 {
    if x.is_finite() { x.floor() as i64 } else { 0 }
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Texture>> {
    let path = props.path("filename")?;
    let filter = match props
        .choice("filter_type", "bilinear", &["bilinear", "nearest"])?
        .as_str()
    {
        "nearest" => Filter::Nearest,
        _ => Filter::Bilinear,
    };
    let wrap = match props
        .choice("wrap_mode", "repeat", &["repeat", "mirror", "clamp"])?
        .as_str()
    {
        "mirror" => Wrap::Mirror,
        "clamp" => Wrap::Clamp,
        _ => Wrap::Repeat,
    };
    let raw = props.bool("raw", false)?;
    let to_uv = props
        .transform_opt("to_uv")?
        .map_or(UvTransform::IDENTITY, |m| UvTransform::from_mat4(&m));
    let image = load(&path, raw).map_err(|e| Error::at(&props.pos, e))?;
    Ok(Arc::new(Bitmap::new(image, filter, wrap, to_uv)))
}

impl Texture for Bitmap {
    // Always inlined, into `eval_1` and the provided `eval_packed` (what `RgbParam` calls): a
    // call of its own cost them ~10 instructions per lookup.
    #[inline(always)]
    fn eval(&self, uv: Vec2) -> Rgb {
        let uv = self.to_uv.apply(uv);
        let res = self.res;
        match self.filter {
            Filter::Nearest => {
                let p = uv * res;
                self.fetch(floor_index(p.x), floor_index(p.y))
            }
            Filter::Bilinear => {
                let p = uv * res - 0.5;
                let (x0, y0) = (floor_index(p.x), floor_index(p.y));
                let fx = if p.x.is_finite() {
                    p.x - p.x.floor()
                } else {
                    0.0
                };
                let fy = if p.y.is_finite() {
                    p.y - p.y.floor()
                } else {
                    0.0
                };
                // Each of the two columns and rows wrapped once (not once per texel); wrapping
                // add: ⌊x⌋ saturates at i64::MAX for huge coordinates.
                let (w, h) = (self.image.width, self.image.height);
                let (x1, y1) = (x0.wrapping_add(1), y0.wrapping_add(1));
                let (xa, xb) = (self.wrap.index(x0, w), self.wrap.index(x1, w));
                let (ya, yb) = (self.wrap.index(y0, h), self.wrap.index(y1, h));
                let t = |x, y| self.image.texel(x, y);
                let top = t(xa, ya) * (1.0 - fx) + t(xb, ya) * fx;
                let bottom = t(xa, yb) * (1.0 - fx) + t(xb, yb) * fx;
                (top * (1.0 - fy) + bottom * fy).max(Rgb::ZERO)
            }
        }
    }

    fn eval_1(&self, uv: Vec2) -> f32 {
        let c = self.eval(uv);
        if c.x == c.y && c.y == c.z {
            c.x
        } else {
            luminance(c).max(0.0)
        }
    }

    fn mean(&self) -> Rgb {
        self.mean
    }

    fn max(&self) -> f32 {
        self.max
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// 4×2 texels with distinct values: red = x + 10·y.
    fn image() -> RgbImage {
        let mut data = Vec::new();
        for y in 0..2 {
            for x in 0..4 {
                data.push(Vec3::new((x + 10 * y) as f32, 1.0, 0.5));
            }
        }
        RgbImage {
            width: 4,
            height: 2,
            data,
        }
    }

    fn tex(filter: Filter, wrap: Wrap) -> Bitmap {
        Bitmap::new(image(), filter, wrap, UvTransform::IDENTITY)
    }

    fn centre(x: i64, y: i64) -> Vec2 {
        Vec2::new((x as f32 + 0.5) / 4.0, (y as f32 + 0.5) / 2.0)
    }

    #[test]
    fn texel_centres_read_the_texel_for_every_filter_and_wrap() {
        for filter in [Filter::Nearest, Filter::Bilinear] {
            for wrap in [Wrap::Repeat, Wrap::Mirror, Wrap::Clamp] {
                let t = tex(filter, wrap);
                for y in 0..2 {
                    for x in 0..4 {
                        let v = t.eval(centre(x, y));
                        let want = (x + 10 * y) as f32;
                        assert!(
                            (v.x - want).abs() < 1e-4,
                            "{filter:?} {wrap:?} ({x},{y}): {v}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn texel_centres_outside_the_unit_square_follow_the_wrap_mode() {
        // Texel index −1 and 4 (one period out) in x, for each mode.
        let cases = [
            (Wrap::Repeat, -1, 3.0),
            (Wrap::Repeat, 4, 0.0),
            (Wrap::Mirror, -1, 0.0),
            (Wrap::Mirror, 4, 3.0),
            (Wrap::Mirror, 5, 2.0),
            (Wrap::Clamp, -3, 0.0),
            (Wrap::Clamp, 9, 3.0),
        ];
        for (wrap, x, want) in cases {
            for filter in [Filter::Nearest, Filter::Bilinear] {
                let v = tex(filter, wrap).eval(centre(x, 0));
                assert!((v.x - want).abs() < 1e-4, "{filter:?} {wrap:?} x={x}: {v}");
            }
        }
    }

    #[test]
    fn bilinear_interpolates_between_centres_and_across_the_wrap() {
        let t = tex(Filter::Bilinear, Wrap::Repeat);
        // Midway between the four texels (1,0), (2,0), (1,1), (2,1).
        let v = t.eval(Vec2::new(0.5, 0.5));
        assert!((v.x - 6.5).abs() < 1e-4, "{v}");
        // A quarter of the way from texel (3,0) to texel (0,0) across the u = 1 seam.
        let v = t.eval(Vec2::new((3.5 + 0.25) / 4.0, 0.25));
        assert!((v.x - 0.75 * 3.0).abs() < 1e-4, "{v}");
        // Clamp: beyond the edge centre the edge value stays.
        let c = tex(Filter::Bilinear, Wrap::Clamp);
        let v = c.eval(Vec2::new(0.01, 0.25));
        assert!((v.x - 0.0).abs() < 1e-4, "{v}");
        // Matches Mitsuba 3.9.1 at (0.01, 0.01), repeat: 6.18.
        let v = t.eval(Vec2::new(0.01, 0.01));
        assert!((v.x - 6.18).abs() < 1e-3, "{v}");
    }

    #[test]
    fn nearest_picks_the_texel_containing_the_point() {
        let t = tex(Filter::Nearest, Wrap::Repeat);
        assert_eq!(t.eval(Vec2::new(0.26, 0.49)).x, 1.0);
        assert_eq!(t.eval(Vec2::new(0.24, 0.51)).x, 10.0);
        assert_eq!(t.eval(Vec2::new(-0.1, 0.25)).x, 3.0);
        assert_eq!(t.eval(Vec2::new(0.125, -0.2)).x, 10.0);
        // Non-finite uv must not panic or produce NaN.
        assert!(t.eval(Vec2::new(f32::NAN, f32::INFINITY)).is_finite());
    }

    #[test]
    fn to_uv_scales_and_translates() {
        // u' = 2u + 0.25: u = 0.0625 lands on the centre of texel 1 (u' = 0.375).
        let m = glam::Mat4::from_translation(Vec3::new(0.25, 0.0, 0.0))
            * glam::Mat4::from_scale(Vec3::new(2.0, 1.0, 1.0));
        let t = Bitmap::new(
            image(),
            Filter::Nearest,
            Wrap::Repeat,
            UvTransform::from_mat4(&m),
        );
        assert_eq!(t.eval(Vec2::new(0.0625, 0.25)).x, 1.0);
    }

    /// 3×2 texels whose channels differ: eval_1 at each centre is the texel's Rec. 709
    /// luminance (Mitsuba 3's `luminance`: 0.212671 R + 0.715160 G + 0.072169 B), for every
    /// filter; a grey texel reads back exactly.
    #[test]
    fn eval_1_at_texel_centres_is_the_luminance() {
        let texels = [
            Vec3::new(0.9, 0.1, 0.0),
            Vec3::new(0.0, 0.8, 0.3),
            Vec3::new(0.2, 0.2, 1.0),
            Vec3::new(0.05, 0.6, 0.6),
            Vec3::splat(0.37),
            Vec3::new(2.0, 0.0, 0.5),
        ];
        let img = RgbImage {
            width: 3,
            height: 2,
            data: texels.to_vec(),
        };
        for filter in [Filter::Nearest, Filter::Bilinear] {
            let t = Bitmap::new(img.clone(), filter, Wrap::Repeat, UvTransform::IDENTITY);
            for (i, c) in texels.iter().enumerate() {
                let uv =
                    Vec2::new((i % 3) as f32 + 0.5, (i / 3) as f32 + 0.5) / Vec2::new(3.0, 2.0);
                let want = 0.212671 * c.x as f64 + 0.715160 * c.y as f64 + 0.072169 * c.z as f64;
                let got = t.eval_1(uv);
                assert!(
                    (got as f64 - want).abs() < 1e-6,
                    "{filter:?} texel {i}: {got} vs {want}"
                );
            }
            assert_eq!(t.eval_1(Vec2::new(1.5 / 3.0, 0.75)), 0.37);
        }
        // Between centres, bilinear eval_1 is the luminance of the interpolated colour.
        let t = Bitmap::new(img, Filter::Bilinear, Wrap::Repeat, UvTransform::IDENTITY);
        let uv = Vec2::new(0.4, 0.3);
        assert!((t.eval_1(uv) - luminance(t.eval(uv))).abs() < 1e-7);
    }

    /// An 8-bit PNG through the loader, as Mitsuba 3.9.1 reads it (its `bitmap` `eval_1` at the
    /// texel centres, nearest filter, printed by a script in validation/.venv): sRGB-decoded
    /// unless `raw`, then the luminance; a grey PNG gives its (decoded) value.
    #[test]
    fn eval_1_of_png_files_matches_mitsuba() {
        let dir = std::env::temp_dir().join(format!("luz-bitmap-eval1-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let rgb = dir.join("rgb.png");
        let grey = dir.join("grey.png");
        ::image::RgbImage::from_raw(2, 1, vec![200, 50, 10, 10, 120, 240])
            .unwrap()
            .save(&rgb)
            .unwrap();
        ::image::GrayImage::from_raw(2, 1, vec![64, 200])
            .unwrap()
            .save(&grey)
            .unwrap();
        let cases = [
            (&rgb, false, [0.145_864_46, 0.197_853_09]),
            (&rgb, true, [0.309_858_4, 0.412_809_7]),
            (&grey, false, [0.051_269_44, 0.577_580_75]),
            (&grey, true, [0.250_980_4, 0.784_313_8]),
        ];
        for (path, raw, want) in cases {
            let img = load(path, raw).unwrap();
            let t = Bitmap::new(img, Filter::Nearest, Wrap::Repeat, UvTransform::IDENTITY);
            for (x, w) in want.iter().enumerate() {
                let got = t.eval_1(Vec2::new((x as f32 + 0.5) / 2.0, 0.5));
                assert!(
                    (got - w).abs() < 2e-6,
                    "{} raw={raw} texel {x}: {got} vs Mitsuba {w}",
                    path.display()
                );
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn mean_and_max() {
        let t = tex(Filter::Nearest, Wrap::Repeat);
        assert!((t.mean().x - 6.5).abs() < 1e-5);
        assert_eq!(t.max(), 13.0);
    }
    /// Each wrap mode against its definition, inside, at both edges, far outside and at the
    /// extremes of i64 (which ⌊x⌋ of huge coordinates saturates to).
    #[test]
    fn wrap_index_follows_its_definition() {
        for n in [1u32, 2, 3, 7, 64] {
            let nn = n as i64;
            let mut is: Vec<i64> = (-3 * nn - 2..=3 * nn + 2).collect();
            is.extend([i64::MIN, i64::MIN + 1, i64::MAX - 1, i64::MAX]);
            for i in is {
                assert_eq!(Wrap::Repeat.index(i, n) as i64, i.rem_euclid(nn), "repeat {i} {n}");
                assert_eq!(Wrap::Clamp.index(i, n) as i64, i.clamp(0, nn - 1), "clamp {i} {n}");
                let m = i.rem_euclid(2 * nn);
                let mirror = if m >= nn { 2 * nn - 1 - m } else { m };
                assert_eq!(Wrap::Mirror.index(i, n) as i64, mirror, "mirror {i} {n}");
            }
        }
        assert_eq!(Wrap::Repeat.index(-1, 5), 4);
        assert_eq!(Wrap::Mirror.index(-1, 5), 0);
        assert_eq!(Wrap::Mirror.index(5, 5), 4);
    }
}
