//! RGB images for textures and environment maps: OpenEXR (linear) and PNG/JPEG (8/16-bit,
//! decoded from sRGB to linear unless `raw`).

use glam::Vec3;
use std::path::Path;

/// Linear RGB texels, row-major, row 0 first in the file (the top of the picture).
#[derive(Clone, Debug)]
pub struct RgbImage {
    pub width: u32,
    pub height: u32,
    pub data: Vec<Vec3>,
}

impl RgbImage {
    pub fn texel(&self, x: u32, y: u32) -> Vec3 {
        self.data[(y * self.width + x) as usize]
    }
}

/// sRGB → linear transfer function (IEC 61966-2-1).
pub fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// Loads an image; `raw` keeps 8/16-bit values as stored (no sRGB decoding). EXR is linear
/// already and `raw` does not change it. Non-finite or negative texels are an error.
pub fn load(path: &Path, raw: bool) -> Result<RgbImage, String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default();
    let img = if ext == "exr" {
        load_exr(path)?
    } else {
        let dynimg =
            ::image::open(path).map_err(|e| format!("cannot read '{}': {e}", path.display()))?;
        let rgb = dynimg.to_rgb32f();
        let (width, height) = rgb.dimensions();
        let data = rgb
            .pixels()
            .map(|p| {
                let c = Vec3::new(p.0[0], p.0[1], p.0[2]);
                if raw {
                    c
                } else {
                    Vec3::new(
                        srgb_to_linear(c.x),
                        srgb_to_linear(c.y),
                        srgb_to_linear(c.z),
                    )
                }
            })
            .collect();
        RgbImage {
            width,
            height,
            data,
        }
    };
    if img.width == 0 || img.height == 0 {
        return Err(format!("'{}' is empty", path.display()));
    }
    if let Some(i) = img
        .data
        .iter()
        .position(|c| !c.is_finite() || c.min_element() < 0.0)
    {
        return Err(format!(
            "'{}': texel ({}, {}) is negative or not finite: {:?}",
            path.display(),
            i as u32 % img.width,
            i as u32 / img.width,
            img.data[i]
        ));
    }
    Ok(img)
}

fn load_exr(path: &Path) -> Result<RgbImage, String> {
    use exr::prelude::*;
    let img = read_first_rgba_layer_from_file(
        path,
        |res, _| {
            (
                res.width(),
                vec![Vec3::ZERO; res.width() * res.height()],
                res.height(),
            )
        },
        |(w, buf, _), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
            buf[pos.y() * *w + pos.x()] = Vec3::new(r, g, b);
        },
    )
    .map_err(|e| format!("cannot read '{}': {e}", path.display()))?;
    let (w, data, h) = img.layer_data.channel_data.pixels;
    Ok(RgbImage {
        width: w as u32,
        height: h as u32,
        data,
    })
}
