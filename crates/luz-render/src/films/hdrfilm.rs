//! `hdrfilm`: a high dynamic range film written as OpenEXR (Mitsuba 3's `hdrfilm`).
//!
//! | parameter          | type    | default   | meaning                                       |
//! |--------------------|---------|-----------|-----------------------------------------------|
//! | `width`, `height`  | integer | 768, 576  | full film size in pixels                      |
//! | `crop_offset_x`/`_y`, `crop_width`/`_height` | integer | full film | the rendered window |
//! | `pixel_format`     | string  | rgba      | `rgb` or `rgba` (alpha = coverage)            |
//! | `component_format` | string  | float16   | `float16` or `float32`                        |
//! | `file_format`      | string  | openexr   | only `openexr`                                |
//! | `sample_border`    | boolean | false     | also sample pixels just outside the crop window |
//! | `compensate`       | boolean | false     | accepted; luz always accumulates in double precision |
//! | `<rfilter>`        | object  | gaussian  | reconstruction filter                          |

use crate::film::{ComponentFormat, FilmSpec, PixelFormat, Rfilter};
use luz_core::props::{Props, Result};

pub fn create(props: &mut Props) -> Result<FilmSpec> {
    let width = props.count("width", 768)?;
    let height = props.count("height", 576)?;
    if width == 0 || height == 0 {
        let name = if width == 0 { "width" } else { "height" };
        return Err(props.error(name, "the film must be at least 1×1 pixels"));
    }
    if width > 1 << 15 || height > 1 << 15 {
        let name = if width > 1 << 15 { "width" } else { "height" };
        return Err(props.error(name, "films larger than 32768 pixels per side are not supported"));
    }
    let crop_x = props.count("crop_offset_x", 0)?;
    let crop_y = props.count("crop_offset_y", 0)?;
    let crop_width = props.count("crop_width", width)?;
    let crop_height = props.count("crop_height", height)?;
    let x_bad = crop_width == 0 || crop_x as u64 + crop_width as u64 > width as u64;
    let y_bad = crop_height == 0 || crop_y as u64 + crop_height as u64 > height as u64;
    if x_bad || y_bad {
        // Located at the size if given, else at the offset, of the axis that is out.
        let (size, offset) = if x_bad { ("crop_width", "crop_offset_x") } else { ("crop_height", "crop_offset_y") };
        return Err(props.error(
            if props.has(size) { size } else { offset },
            format!("crop window {crop_width}×{crop_height} at ({crop_x}, {crop_y}) must be non-empty and inside the {width}×{height} film"),
        ));
    }
    let pixel_format = match props.choice("pixel_format", "rgba", &["rgb", "rgba"])?.as_str() {
        "rgb" => PixelFormat::Rgb,
        _ => PixelFormat::Rgba,
    };
    let component_format = match props.choice("component_format", "float16", &["float16", "float32"])?.as_str() {
        "float32" => ComponentFormat::Float32,
        _ => ComponentFormat::Float16,
    };
    props.choice("file_format", "openexr", &["openexr", "exr"])?;
    let sample_border = props.bool("sample_border", false)?;
    props.bool("compensate", false)?;
    let filter = match props.take_other::<Rfilter>("rfilter")? {
        Some((f, _)) => f,
        None => Rfilter::Gaussian { stddev: 0.5 },
    };
    Ok(FilmSpec { width, height, crop_x, crop_y, crop_width, crop_height, filter, pixel_format, component_format, sample_border })
}
