//! RGB images for textures and environment maps: OpenEXR (linear) and PNG/JPEG (8/16-bit,
//! decoded from sRGB to linear unless `raw`).

use glam::Vec3;
use luz_core::props::{MAX_IMAGE_BYTES, check_input_file};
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
    check_input_file(path, "image file", MAX_IMAGE_BYTES)?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default();
    let img = if ext == "exr" {
        load_exr(path)?
    } else {
        let cannot = |e: &dyn std::fmt::Display| format!("cannot read '{}': {e}", path.display());
        let reader = || {
            ::image::ImageReader::open(path)
                .and_then(|r| r.with_guessed_format())
                .map_err(|e| cannot(&e))
        };
        // The header's size first: the decoder allocates what the header declares.
        let (w, h) = reader()?.into_dimensions().map_err(|e| cannot(&e))?;
        check_size(path, w as u64, h as u64)?;
        let mut r = reader()?;
        let mut limits = ::image::Limits::default();
        limits.max_image_width = Some(w);
        limits.max_image_height = Some(h);
        r.limits(limits);
        let dynimg = r.decode().map_err(|e| cannot(&e))?;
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

/// The most pixels of one image: 2^27 (16384 × 8192, a large environment map), 1.5 GiB as
/// linear RGB f32 texels. The header's size is checked before any pixel is allocated.
pub const MAX_PIXELS: u64 = 1 << 27;

/// Refuses an image whose header declares more than [`MAX_PIXELS`] pixels.
fn check_size(path: &Path, w: u64, h: u64) -> Result<(), String> {
    let pixels = w.saturating_mul(h);
    if pixels > MAX_PIXELS {
        return Err(format!(
            "'{}' declares {w}×{h} pixels ({pixels}); luz reads images of at most {MAX_PIXELS} pixels (16384×8192)",
            path.display()
        ));
    }
    Ok(())
}

fn load_exr(path: &Path) -> Result<RgbImage, String> {
    use exr::prelude::*;
    let meta = exr::meta::MetaData::read_from_file(path, false)
        .map_err(|e| format!("cannot read '{}': {e}", path.display()))?;
    for header in meta.headers.iter() {
        let size = header.layer_size;
        check_size(path, size.width() as u64, size.height() as u64)?;
    }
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
