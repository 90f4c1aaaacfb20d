//! Image buffers and their files: float EXR (linear) and an sRGB PNG preview.
//!
//! Files are written to a temporary sibling and renamed into place, so a failed or interrupted
//! write never leaves a half-written file over a good one.

use crate::film::ComponentFormat;
use std::path::{Path, PathBuf};

/// Row-major float pixels.
#[derive(Clone, Debug)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub channels: usize,
    pub data: Vec<f32>,
}

impl Image {
    pub fn pixel(&self, x: u32, y: u32) -> &[f32] {
        let i = (y as usize * self.width as usize + x as usize) * self.channels;
        &self.data[i..i + self.channels]
    }

    /// Mean of each of the first three channels, in f64.
    pub fn channel_means(&self) -> [f64; 3] {
        let mut m = [0.0f64; 3];
        for px in self.data.chunks(self.channels) {
            for c in 0..3 {
                m[c] += px[c] as f64;
            }
        }
        let n = (self.width * self.height) as f64;
        m.map(|v| v / n)
    }
}

fn temp_sibling(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

fn commit(tmp: &Path, path: &Path, result: Result<(), String>) -> Result<(), String> {
    match result {
        Ok(()) => std::fs::rename(tmp, path)
            .map_err(|e| format!("cannot write '{}': {e}", path.display())),
        Err(e) => {
            let _ = std::fs::remove_file(tmp);
            Err(format!("cannot write '{}': {e}", path.display()))
        }
    }
}

/// Writes `path` by `write(temporary)` to a temporary sibling, renamed into place on success.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), String> {
    let tmp = temp_sibling(path);
    let result = write(&tmp);
    commit(&tmp, path, result)
}

/// Writes RGB or RGBA (as `channels` of the image says; `alpha` false drops it) with string
/// attributes in the header.
pub fn write_exr(
    path: &Path,
    img: &Image,
    alpha: bool,
    format: ComponentFormat,
    attributes: &[(String, String)],
) -> Result<(), String> {
    use exr::prelude::*;
    let tmp = temp_sibling(path);
    let (w, h, ch) = (img.width as usize, img.height as usize, img.channels);
    let get = |x: usize, y: usize, c: usize| -> f32 {
        if c < ch {
            img.data[(y * w + x) * ch + c]
        } else {
            1.0
        }
    };
    let mut layer_attrs = LayerAttributes::named("");
    for (k, v) in attributes {
        layer_attrs.other.insert(
            Text::from(k.as_str()),
            AttributeValue::Text(Text::from(v.as_str())),
        );
    }
    let size = (w, h);
    let result = match (alpha, format) {
        (false, ComponentFormat::Float32) => Image::from_layer(Layer::new(
            size,
            layer_attrs,
            Encoding::FAST_LOSSLESS,
            SpecificChannels::rgb(|p: Vec2<usize>| {
                (get(p.0, p.1, 0), get(p.0, p.1, 1), get(p.0, p.1, 2))
            }),
        ))
        .write()
        .to_file(&tmp),
        (true, ComponentFormat::Float32) => Image::from_layer(Layer::new(
            size,
            layer_attrs,
            Encoding::FAST_LOSSLESS,
            SpecificChannels::rgba(|p: Vec2<usize>| {
                (
                    get(p.0, p.1, 0),
                    get(p.0, p.1, 1),
                    get(p.0, p.1, 2),
                    get(p.0, p.1, 3),
                )
            }),
        ))
        .write()
        .to_file(&tmp),
        (false, ComponentFormat::Float16) => Image::from_layer(Layer::new(
            size,
            layer_attrs,
            Encoding::FAST_LOSSLESS,
            SpecificChannels::rgb(|p: Vec2<usize>| {
                (
                    f16::from_f32(get(p.0, p.1, 0)),
                    f16::from_f32(get(p.0, p.1, 1)),
                    f16::from_f32(get(p.0, p.1, 2)),
                )
            }),
        ))
        .write()
        .to_file(&tmp),
        (true, ComponentFormat::Float16) => Image::from_layer(Layer::new(
            size,
            layer_attrs,
            Encoding::FAST_LOSSLESS,
            SpecificChannels::rgba(|p: Vec2<usize>| {
                (
                    f16::from_f32(get(p.0, p.1, 0)),
                    f16::from_f32(get(p.0, p.1, 1)),
                    f16::from_f32(get(p.0, p.1, 2)),
                    f16::from_f32(get(p.0, p.1, 3)),
                )
            }),
        ))
        .write()
        .to_file(&tmp),
    };
    commit(&tmp, path, result.map_err(|e| e.to_string()))
}

/// Reads the first RGB(A) layer of an EXR as 4-channel f32 (alpha 1 when absent).
pub fn read_exr(path: &Path) -> Result<Image, String> {
    use exr::prelude::*;
    let img = read_first_rgba_layer_from_file(
        path,
        |res, _| {
            (
                res.width(),
                res.height(),
                vec![0.0f32; res.width() * res.height() * 4],
            )
        },
        |(w, _, buf), pos, (r, g, b, a): (f32, f32, f32, f32)| {
            let i = (pos.y() * *w + pos.x()) * 4;
            buf[i..i + 4].copy_from_slice(&[r, g, b, a]);
        },
    )
    .map_err(|e| format!("cannot read '{}': {e}", path.display()))?;
    let (w, h, data) = img.layer_data.channel_data.pixels;
    Ok(self::Image {
        width: w as u32,
        height: h as u32,
        channels: 4,
        data,
    })
}

/// Linear → sRGB transfer function (IEC 61966-2-1).
pub fn srgb_encode(v: f32) -> f32 {
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// Writes an 8-bit sRGB PNG preview (colours clipped to [0, 1]).
pub fn write_png(path: &Path, img: &Image) -> Result<(), String> {
    let mut buf = image::RgbImage::new(img.width, img.height);
    for (x, y, px) in buf.enumerate_pixels_mut() {
        let p = img.pixel(x, y);
        *px = image::Rgb(std::array::from_fn(|c| {
            let v = if p[c].is_finite() { p[c] } else { 0.0 };
            (srgb_encode(v.clamp(0.0, 1.0)) * 255.0 + 0.5) as u8
        }));
    }
    let tmp = temp_sibling(path);
    let result = buf
        .save_with_format(&tmp, image::ImageFormat::Png)
        .map_err(|e| e.to_string());
    commit(&tmp, path, result)
}

/// Reads the string attributes of an EXR header (for tests and tools).
pub fn read_exr_attributes(path: &Path) -> Result<Vec<(String, String)>, String> {
    let meta = exr::meta::MetaData::read_from_file(path, false)
        .map_err(|e| format!("cannot read '{}': {e}", path.display()))?;
    let mut out = Vec::new();
    for h in &meta.headers {
        for (k, v) in &h.own_attributes.other {
            if let exr::meta::attribute::AttributeValue::Text(t) = v {
                out.push((k.to_string(), t.to_string()));
            }
        }
    }
    Ok(out)
}
