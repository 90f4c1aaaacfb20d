//! The PNG plots of `luz bsdf --plot` (lobe and albedo) and `luz converge` (error against time),
//! drawn with `plotters` into an RGB buffer and saved with the `image` crate (atomically, as every
//! file luz writes).
//!
//! Text is set in DejaVu Sans, embedded in the binary (`fonts/DejaVuSans.ttf`; Bitstream Vera
//! licence with the DejaVu changes in the public domain, `fonts/LICENSE`: redistribution and
//! embedding allowed) and drawn by plotters' `ab_glyph` backend, which reads no system font: the
//! plots come out the same on a headless machine with no fonts installed.

use glam::Vec3;
use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, ShadingPoint};
use luz_validate::bsdf::direction;
use plotters::coord::ReverseCoordTranslate;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters_backend::{BackendColor, BackendCoord, DrawingErrorKind};
use std::path::Path;

const FONT: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";

/// Registers the embedded font under [`FAMILY`] (once per process).
fn font() -> Result<(), String> {
    static REGISTERED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *REGISTERED
        .get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok {
        Ok(())
    } else {
        Err("the embedded plot font could not be read".into())
    }
}

fn err<E: std::fmt::Display>(e: E) -> String {
    format!("plotting failed: {e}")
}

/// plotters' bitmap backend with its text drawn here: plotters 0.3.7's `ab_glyph` renderer
/// places each glyph at the pen position without its left side bearing, which spaces letters
/// unevenly. Every other primitive goes to the bitmap backend unchanged.
struct Backend<'a>(BitMapBackend<'a>);

/// The embedded font, parsed once.
fn glyphs() -> &'static ab_glyph::FontRef<'static> {
    static FONT_REF: std::sync::OnceLock<ab_glyph::FontRef<'static>> = std::sync::OnceLock::new();
    FONT_REF.get_or_init(|| {
        ab_glyph::FontRef::try_from_slice(FONT).expect("the embedded font is a valid TrueType file")
    })
}

/// Glyph outlines of `text` at `size` px laid out from the origin (top of the ascent), with the
/// advance width and line height.
fn layout(text: &str, size: f64) -> (Vec<ab_glyph::OutlinedGlyph>, f32, f32) {
    use ab_glyph::{Font, ScaleFont};
    let font = glyphs().as_scaled(size as f32);
    let (mut x, mut prev) = (0.0f32, None);
    let mut out = Vec::new();
    for c in text.chars() {
        let id = font.glyph_id(c);
        if let Some(p) = prev {
            x += font.kern(p, id);
        }
        let g = id.with_scale_and_position(font.scale(), ab_glyph::point(x, font.ascent()));
        if let Some(o) = glyphs().outline_glyph(g) {
            out.push(o);
        }
        x += font.h_advance(id);
        prev = Some(id);
    }
    (out, x, font.ascent() - font.descent())
}

impl plotters_backend::DrawingBackend for Backend<'_> {
    type ErrorType = <BitMapBackend<'static> as plotters_backend::DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }
    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.ensure_prepared()
    }
    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.present()
    }
    fn draw_pixel(
        &mut self,
        p: BackendCoord,
        c: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_pixel(p, c)
    }
    fn draw_line<S: plotters_backend::BackendStyle>(
        &mut self,
        a: BackendCoord,
        b: BackendCoord,
        s: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_line(a, b, s)
    }
    fn draw_rect<S: plotters_backend::BackendStyle>(
        &mut self,
        a: BackendCoord,
        b: BackendCoord,
        s: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_rect(a, b, s, fill)
    }
    fn draw_path<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        s: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_path(path, s)
    }
    fn draw_circle<S: plotters_backend::BackendStyle>(
        &mut self,
        c: BackendCoord,
        r: u32,
        s: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_circle(c, r, s, fill)
    }
    fn fill_polygon<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        v: I,
        s: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.fill_polygon(v, s)
    }
    fn blit_bitmap(
        &mut self,
        p: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.blit_bitmap(p, size, src)
    }

    fn estimate_text_size<T: plotters_backend::BackendTextStyle>(
        &self,
        text: &str,
        style: &T,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        let (_, w, h) = layout(text, style.size());
        Ok((w.ceil() as u32, h.ceil() as u32))
    }

    fn draw_text<T: plotters_backend::BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let colour = style.color();
        if colour.alpha == 0.0 {
            return Ok(());
        }
        let (outlines, w, h) = layout(text, style.size());
        let anchor = style.anchor();
        let dx = match anchor.h_pos {
            plotters_backend::text_anchor::HPos::Left => 0.0,
            plotters_backend::text_anchor::HPos::Center => -w / 2.0,
            plotters_backend::text_anchor::HPos::Right => -w,
        };
        let dy = match anchor.v_pos {
            plotters_backend::text_anchor::VPos::Top => 0.0,
            plotters_backend::text_anchor::VPos::Center => -h / 2.0,
            plotters_backend::text_anchor::VPos::Bottom => -h,
        };
        let trans = style.transform();
        for o in outlines {
            let b = o.px_bounds();
            let mut px = Vec::new();
            o.draw(|x, y, c| px.push((x, y, c)));
            for (x, y, c) in px {
                if c <= 0.0 {
                    continue;
                }
                let (x, y) = trans.transform(
                    (b.min.x + x as f32 + dx).round() as i32,
                    (b.min.y + y as f32 + dy).round() as i32,
                );
                let c = BackendColor {
                    alpha: colour.alpha * c.min(1.0) as f64,
                    rgb: colour.rgb,
                };
                self.0.draw_pixel((pos.0 + x, pos.1 + y), c)?;
            }
        }
        Ok(())
    }
}

/// A drawing area on `buf` (`w × h` RGB) drawn through [`Backend`].
fn area(buf: &mut [u8], w: u32, h: u32) -> DrawingArea<Backend<'_>, plotters::coord::Shift> {
    Backend(BitMapBackend::with_buffer(buf, (w, h))).into_drawing_area()
}

fn text_style(size: f64, colour: RGBColor) -> TextStyle<'static> {
    TextStyle {
        font: (FAMILY, size).into_font(),
        color: colour.to_backend_color(),
        pos: Pos::default(),
    }
}

fn anchored(size: f64, colour: RGBColor, h: HPos, v: VPos) -> TextStyle<'static> {
    text_style(size, colour).pos(Pos::new(h, v))
}

/// An RGB canvas of `w × h` pixels.
pub struct Canvas {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<u8>,
}

impl Canvas {
    fn new(width: u32, height: u32) -> Self {
        Canvas {
            width,
            height,
            rgb: vec![255; (width * height * 3) as usize],
        }
    }

    #[cfg(test)]
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = ((y * self.width + x) * 3) as usize;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// Writes a PNG: to a temporary sibling first, renamed over `path` once complete.
    pub fn save(self, path: &Path) -> Result<(), String> {
        luz_render::image_io::write_atomically(path, |tmp| self.encode(tmp))
    }

    /// Writes the PNG to `tmp` directly (for a `luz_render::image_io::Transaction`).
    pub fn encode(self, tmp: &Path) -> Result<(), String> {
        let img = image::RgbImage::from_raw(self.width, self.height, self.rgb)
            .ok_or("plot buffer of the wrong size")?;
        img.save_with_format(tmp, image::ImageFormat::Png)
            .map_err(|e| e.to_string())
    }
}

/// Shortens `s` to `n` characters with an ellipsis, whitespace runs collapsed.
pub fn shorten(s: &str, n: usize) -> String {
    let s = s.split_whitespace().collect::<Vec<_>>().join(" ");
    if s.chars().count() <= n {
        s
    } else {
        s.chars().take(n - 1).collect::<String>() + "…"
    }
}

// ---------------------------------------------------------------------------------------------
// The lobe plot.

/// Side of the square holding a hemisphere disk, in pixels.
const DISK: u32 = 460;
/// Half-width of the disk charts' coordinate range (the disk has radius 1).
const DISK_RANGE: f64 = 1.3;
/// Decades of the logarithmic colour scale.
const DECADES: f64 = 4.0;
/// Layout of the lobe plot: left margin, colour bar width, title band, disk captions, notes.
const LOBE_LEFT: u32 = 20;
const LOBE_BAR: u32 = 170;
const LOBE_TOP: u32 = 84;
const LOBE_CAPTION: u32 = 26;
const LOBE_BOTTOM: u32 = 56;

/// Pixel size of the lobe plot with `disks` hemisphere disks.
pub fn lobe_size(disks: u32) -> (u32, u32) {
    (
        LOBE_LEFT + DISK * disks + LOBE_BAR,
        LOBE_TOP + LOBE_CAPTION + DISK + LOBE_BOTTOM,
    )
}

/// The direction at equal-area disk coordinates (x, y) (r² = 1 − |cos θ|) on the side `side`
/// (+1 upper hemisphere, −1 lower, seen from above), or None outside the disk.
fn disk_direction(side: f32, x: f64, y: f64) -> Option<Vec3> {
    let r2 = x * x + y * y;
    if r2 >= 1.0 {
        return None;
    }
    let s = (2.0 - r2).max(0.0).sqrt();
    Some(Vec3::new((x * s) as f32, (y * s) as f32, side * (1.0 - r2) as f32).normalize())
}

/// Equal-area disk coordinates of a direction.
fn disk_point(w: Vec3) -> (f64, f64) {
    let r = (1.0 - w.z.abs() as f64).max(0.0).sqrt();
    let hor = ((w.x * w.x + w.y * w.y) as f64).sqrt();
    if hor > 1e-9 {
        (w.x as f64 / hor * r, w.y as f64 / hor * r)
    } else {
        (0.0, 0.0)
    }
}

/// Text with a one-pixel dark outline, readable on any colour of the map.
fn halo_text<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    s: &str,
    (x, y): (i32, i32),
    size: f64,
    h: HPos,
    v: VPos,
) -> Result<(), String> {
    for (dx, dy) in [(-1, 0), (1, 0), (0, -1), (0, 1)] {
        area.draw(&Text::new(
            s.to_string(),
            (x + dx, y + dy),
            anchored(size, BLACK, h, v),
        ))
        .map_err(err)?;
    }
    area.draw(&Text::new(
        s.to_string(),
        (x, y),
        anchored(size, WHITE, h, v),
    ))
    .map_err(err)
}

/// `luz bsdf --plot`'s lobe: f·|cos θo| (luminance) for wi at polar angle `theta` (azimuth 0) on
/// equal-area disks of the upper hemisphere, and of the lower one for models that transmit or
/// are two-sided, on a logarithmic colour scale over four decades below the maximum; the
/// incident and mirror directions marked. `label` names the BSDF under the title.
pub fn lobe(b: &dyn Bsdf, theta: f64, label: &str) -> Result<Canvas, String> {
    font()?;
    let ctx = BsdfContext::default();
    let sp = ShadingPoint::default();
    let wi = direction(theta, 0.0);
    let two = b
        .flags()
        .intersects(BsdfFlags::TRANSMISSION | BsdfFlags::TWO_SIDED);
    let sides: &[f32] = if two { &[1.0, -1.0] } else { &[1.0] };
    let (w, h) = lobe_size(sides.len() as u32);
    let grey = RGBColor(70, 70, 70);
    let mut canvas = Canvas::new(w, h);
    {
        let root = area(&mut canvas.rgb, w, h);
        root.draw(&Text::new(
            format!("BSDF lobe f·|cos θo| for light arriving at θi = {theta}°, φi = 0°"),
            (w as i32 / 2, 24),
            anchored(22.0, BLACK, HPos::Center, VPos::Center),
        ))
        .map_err(err)?;
        root.draw(&Text::new(
            shorten(label, ((w - 40) as f64 / 7.6) as usize),
            (w as i32 / 2, 56),
            anchored(14.0, grey, HPos::Center, VPos::Center),
        ))
        .map_err(err)?;
        let notes = [
            "equal-area projection (radius² = 1 − |cos θo|), each disk seen from above the surface;",
            "θo is the angle from the normal +z, φo the azimuth from +x; wi lies at φ = 0°",
        ];
        for (k, n) in notes.iter().enumerate() {
            root.draw(&Text::new(
                n.to_string(),
                (w as i32 / 2, (h - LOBE_BOTTOM) as i32 + 16 + 20 * k as i32),
                anchored(13.0, grey, HPos::Center, VPos::Center),
            ))
            .map_err(err)?;
        }

        let mut charts = Vec::new();
        for (k, &side) in sides.iter().enumerate() {
            let x0 = (LOBE_LEFT + k as u32 * DISK) as i32;
            let caption = if side > 0.0 {
                "upper hemisphere z > 0: reflection"
            } else {
                "lower hemisphere z < 0: transmission"
            };
            root.draw(&Text::new(
                caption,
                (x0 + DISK as i32 / 2, (LOBE_TOP + LOBE_CAPTION / 2) as i32),
                anchored(16.0, BLACK, HPos::Center, VPos::Center),
            ))
            .map_err(err)?;
            let sq = root
                .clone()
                .shrink((x0, (LOBE_TOP + LOBE_CAPTION) as i32), (DISK, DISK));
            let chart = ChartBuilder::on(&sq)
                .build_cartesian_2d(-DISK_RANGE..DISK_RANGE, -DISK_RANGE..DISK_RANGE)
                .map_err(err)?;
            charts.push(chart);
        }

        // The values first: the colour scale needs their maximum.
        let mut values = Vec::new();
        let mut vmax = 0.0f64;
        for (k, chart) in charts.iter().enumerate() {
            let pa = chart.plotting_area();
            let (xr, yr) = pa.get_pixel_range();
            for py in yr.clone() {
                for px in xr.clone() {
                    let Some((x, y)) = pa.as_coord_spec().reverse_translate((px, py)) else {
                        continue;
                    };
                    let Some(wo) = disk_direction(sides[k], x, y) else {
                        continue;
                    };
                    let f = b.eval(&ctx, &sp, wi, wo);
                    let v = luz_core::luminance(f) as f64 * wo.z.abs() as f64;
                    let v = if v.is_finite() { v.max(0.0) } else { 0.0 };
                    vmax = vmax.max(v);
                    values.push((px, py, v));
                }
            }
        }
        let all_zero = !(vmax > 0.0);
        let top_v = if all_zero { 1.0 } else { vmax };
        let lo = top_v * 10f64.powf(-DECADES);
        let colour = |v: f64| -> RGBColor {
            let t = if v > lo {
                (v / top_v).log10() / DECADES + 1.0
            } else {
                0.0
            };
            ViridisRGB.get_color(t.clamp(0.0, 1.0) as f32)
        };
        for &(px, py, v) in &values {
            root.draw_pixel((px, py), &colour(v)).map_err(err)?;
        }

        // Polar grid, the horizon, azimuths at the rim and the marked directions.
        let grid = WHITE.mix(0.6);
        let circle = |r: f64| {
            (0..=240).map(move |i| {
                let a = i as f64 / 240.0 * std::f64::consts::TAU;
                (r * a.cos(), r * a.sin())
            })
        };
        for (k, chart) in charts.iter_mut().enumerate() {
            let side = sides[k];
            for a in [0.0f64, 90.0, 180.0, 270.0] {
                let (s, c) = a.to_radians().sin_cos();
                chart
                    .draw_series(LineSeries::new([(0.0, 0.0), (c, s)], grid.stroke_width(1)))
                    .map_err(err)?;
            }
            for deg in [30.0f64, 60.0] {
                let r = (1.0 - deg.to_radians().cos()).sqrt();
                chart
                    .draw_series(LineSeries::new(circle(r), grid.stroke_width(1)))
                    .map_err(err)?;
                let t = if side > 0.0 { deg } else { 180.0 - deg };
                let at = chart.backend_coord(&(r * 0.6428, -r * 0.7660));
                halo_text(
                    &root,
                    &format!("θo = {t}°"),
                    (at.0 + 3, at.1 + 2),
                    12.0,
                    HPos::Left,
                    VPos::Top,
                )?;
            }
            chart
                .draw_series(LineSeries::new(circle(1.0), BLACK.stroke_width(2)))
                .map_err(err)?;
            let rim = [
                ("φo = 0°", (1.03, 0.0), HPos::Left, VPos::Center),
                ("90°", (0.0, 1.03), HPos::Center, VPos::Bottom),
                ("180°", (-1.03, 0.0), HPos::Right, VPos::Center),
                ("270°", (0.0, -1.03), HPos::Center, VPos::Top),
                ("θo = 90°", (0.74, -0.74), HPos::Left, VPos::Top),
            ];
            for (s, at, hp, vp) in rim {
                chart
                    .draw_series(std::iter::once(Text::new(
                        s,
                        at,
                        anchored(13.0, BLACK, hp, vp),
                    )))
                    .map_err(err)?;
            }
            // wi, and the mirror direction (−wi.x, −wi.y, wi.z), on the disk of their side.
            let mirror = Vec3::new(-wi.x, -wi.y, wi.z);
            for (v, is_mirror) in [(wi, false), (mirror, true)] {
                if (v.z >= 0.0) != (side > 0.0) {
                    continue;
                }
                let p = disk_point(v);
                let c = chart.backend_coord(&p);
                if is_mirror {
                    for (colour, width, arm) in [(BLACK, 5, 11), (WHITE, 2, 10)] {
                        root.draw(&PathElement::new(
                            vec![(c.0 - arm, c.1), (c.0 + arm, c.1)],
                            colour.stroke_width(width),
                        ))
                        .map_err(err)?;
                        root.draw(&PathElement::new(
                            vec![(c.0, c.1 - arm), (c.0, c.1 + arm)],
                            colour.stroke_width(width),
                        ))
                        .map_err(err)?;
                    }
                    halo_text(
                        &root,
                        "mirror direction",
                        (c.0, c.1 - 14),
                        14.0,
                        HPos::Center,
                        VPos::Bottom,
                    )?;
                } else {
                    root.draw(&Circle::new(c, 8, BLACK.stroke_width(4)))
                        .map_err(err)?;
                    root.draw(&Circle::new(c, 8, WHITE.stroke_width(2)))
                        .map_err(err)?;
                    halo_text(&root, "wi", (c.0, c.1 + 13), 14.0, HPos::Center, VPos::Top)?;
                }
            }
            if all_zero {
                let c = chart.backend_coord(&(0.0, 0.35));
                halo_text(
                    &root,
                    "f = 0 everywhere",
                    c,
                    16.0,
                    HPos::Center,
                    VPos::Center,
                )?;
                let c = chart.backend_coord(&(0.0, 0.2));
                halo_text(
                    &root,
                    "(delta or null lobes only)",
                    c,
                    13.0,
                    HPos::Center,
                    VPos::Center,
                )?;
            }
        }

        // The colour bar, as tall as a disk.
        let r_px = (DISK as f64 / (2.0 * DISK_RANGE)).round() as u32;
        let x0 = (LOBE_LEFT + DISK * sides.len() as u32) as i32;
        let y0 = (LOBE_TOP + LOBE_CAPTION + DISK / 2 - r_px) as i32;
        let bar_area = root.clone().shrink((x0, y0 - 8), (LOBE_BAR, 2 * r_px + 16));
        let mut bar = ChartBuilder::on(&bar_area)
            .margin_top(8)
            .margin_bottom(8)
            .margin_left(6)
            .margin_right(LOBE_BAR - 6 - 28 - 72)
            .right_y_label_area_size(72)
            .build_cartesian_2d(0.0f64..1.0, (lo..top_v).log_scale())
            .map_err(err)?;
        let steps = 256;
        bar.draw_series((0..steps).map(|i| {
            let a = lo * 10f64.powf(DECADES * i as f64 / steps as f64);
            let b = lo * 10f64.powf(DECADES * (i + 1) as f64 / steps as f64);
            Rectangle::new([(0.0, a), (1.0, b)], colour(b.min(top_v)).filled())
        }))
        .map_err(err)?;
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc("f·|cos θo|  [sr⁻¹], log scale")
            .y_label_style(text_style(13.0, BLACK))
            .axis_desc_style(text_style(15.0, BLACK))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(canvas)
}

// ---------------------------------------------------------------------------------------------
// The albedo plot.

const CHANNEL_COLOURS: [RGBColor; 3] = [
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(31, 119, 180),
];

/// `luz bsdf --plot`'s albedo: ∫ f |cos θo| dωo per channel against θi, with ± standard-error
/// bars and the line albedo = 1. `curve` holds (θi in degrees, mean, standard error).
pub fn albedo(curve: &[(f64, [f64; 3], [f64; 3])], label: &str) -> Result<Canvas, String> {
    font()?;
    let (w, h) = (820u32, 580u32);
    let mut canvas = Canvas::new(w, h);
    {
        let root = area(&mut canvas.rgb, w, h);
        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        let ymax = curve
            .iter()
            .flat_map(|(_, m, e)| (0..3).map(move |c| finite(m[c] + e[c])))
            .fold(1.5f64, |a, v| a.max(v * 1.08)); // room for the legend above albedo = 1
        let grey = curve.iter().all(|(_, m, _)| m[0] == m[1] && m[1] == m[2]);
        root.draw(&Text::new(
            "Directional albedo against the angle of incidence",
            (w as i32 / 2, 22),
            anchored(22.0, BLACK, HPos::Center, VPos::Center),
        ))
        .map_err(err)?;
        root.draw(&Text::new(
            shorten(label, ((w - 40) as f64 / 7.6) as usize),
            (w as i32 / 2, 50),
            anchored(14.0, RGBColor(70, 70, 70), HPos::Center, VPos::Center),
        ))
        .map_err(err)?;
        let below = root.split_vertically(64).1;
        let mut chart = ChartBuilder::on(&below)
            .margin(16)
            .margin_top(8)
            .x_label_area_size(52)
            .y_label_area_size(72)
            .build_cartesian_2d(0.0f64..90.0, 0.0f64..ymax)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("θi: angle of incidence from the normal [°]")
            .y_desc("albedo ∫ f |cos θo| dωo  (reflected + transmitted fraction)")
            .x_labels(10)
            .y_labels(12)
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.1}"))
            .label_style(text_style(13.0, BLACK))
            .axis_desc_style(text_style(15.0, BLACK))
            .light_line_style(TRANSPARENT)
            .bold_line_style(RGBColor(225, 225, 225))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(DashedLineSeries::new(
                [(0.0, 1.0), (90.0, 1.0)],
                8,
                5,
                RGBColor(90, 90, 90).stroke_width(2),
            ))
            .map_err(err)?
            .label("albedo = 1: all energy scattered")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], RGBColor(90, 90, 90)));
        let channels: Vec<(usize, &str, RGBColor)> = if grey {
            vec![(0, "R = G = B", BLACK)]
        } else {
            vec![
                (0, "R", CHANNEL_COLOURS[0]),
                (1, "G", CHANNEL_COLOURS[1]),
                (2, "B", CHANNEL_COLOURS[2]),
            ]
        };
        for (c, name, colour) in channels {
            let pts: Vec<(f64, f64)> = curve.iter().map(|(t, m, _)| (*t, finite(m[c]))).collect();
            chart
                .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
                .map_err(err)?
                .label(format!("{name} (± standard error)"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(2))
                });
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 4, colour.filled())))
                .map_err(err)?;
            chart
                .draw_series(curve.iter().map(|(t, m, e)| {
                    let (m, e) = (finite(m[c]), finite(e[c]));
                    ErrorBar::new_vertical(*t, m - e, m, m + e, colour.stroke_width(1), 8)
                }))
                .map_err(err)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(160, 160, 160))
            .label_font(text_style(14.0, BLACK))
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(canvas)
}

// ---------------------------------------------------------------------------------------------
// The convergence plot.

/// One point of `luz converge`: cumulative seconds, spp and relMSE.
pub struct ConvergencePoint {
    pub seconds: f64,
    pub spp: u32,
    pub rel_mse: f64,
}

/// Decade range [floor(log10 lo), ceil(log10 hi)], at least one decade wide.
fn decades(lo: f64, hi: f64) -> (i32, i32) {
    let a = lo.log10().floor() as i32;
    let b = (hi.log10().ceil() as i32).max(a + 1);
    (a, b)
}

/// A tick label of a logarithmic axis: plain decimals from 0.001 to 1000, else 1e-5 style.
fn decade_label(v: f64) -> String {
    if (1e-3..=1e3).contains(&v) {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.0e}")
    }
}

/// Colour of the measured convergence curve.
pub const CURVE: RGBColor = RGBColor(31, 90, 200);

/// `luz converge`'s plot: relMSE against render time on log–log axes, each point labelled with
/// its spp, with the slope −1 through the first point. Points with a non-positive time or error
/// are left out. Returns the canvas and the pixel position of every point drawn.
pub fn convergence(
    points: &[ConvergencePoint],
    title: &str,
) -> Result<(Canvas, Vec<(i32, i32)>), String> {
    font()?;
    let (w, h) = (860u32, 600u32);
    let mut canvas = Canvas::new(w, h);
    let pts: Vec<&ConvergencePoint> = points
        .iter()
        .filter(|p| p.seconds > 0.0 && p.rel_mse > 0.0 && p.rel_mse.is_finite())
        .collect();
    let mut at = Vec::new();
    {
        let root = area(&mut canvas.rgb, w, h);
        let (xs, ys) = if pts.is_empty() {
            ((-1, 0), (-1, 0))
        } else {
            let fold = |f: fn(f64, f64) -> f64, init: f64, g: fn(&ConvergencePoint) -> f64| {
                pts.iter().map(|p| g(p)).fold(init, f)
            };
            (
                decades(
                    fold(f64::min, f64::INFINITY, |p| p.seconds),
                    fold(f64::max, 0.0, |p| p.seconds),
                ),
                decades(
                    fold(f64::min, f64::INFINITY, |p| p.rel_mse),
                    fold(f64::max, 0.0, |p| p.rel_mse),
                ),
            )
        };
        let (x0, x1) = (10f64.powi(xs.0), 10f64.powi(xs.1));
        let (y0, y1) = (10f64.powi(ys.0), 10f64.powi(ys.1));
        let mut chart = ChartBuilder::on(&root)
            .caption(shorten(title, 80), text_style(22.0, BLACK))
            .margin(18)
            .x_label_area_size(52)
            .y_label_area_size(80)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("render time [s] (cumulative over the schedule, scene loading excluded)")
            .y_desc("relMSE: mean of (x − ref)² / (ref² + 0.01)")
            .label_style(text_style(13.0, BLACK))
            .axis_desc_style(text_style(15.0, BLACK))
            .x_label_formatter(&|v| decade_label(*v))
            .y_label_formatter(&|v| decade_label(*v))
            .light_line_style(RGBColor(244, 244, 244))
            .bold_line_style(RGBColor(215, 215, 215))
            .draw()
            .map_err(err)?;
        if let Some(first) = pts.first() {
            // relMSE ∝ 1/t through the first point, clipped to the frame.
            let (s0, e0) = (first.seconds, first.rel_mse);
            let (mut s_end, mut e_end) = (x1, e0 * s0 / x1);
            if e_end < y0 {
                (s_end, e_end) = (e0 * s0 / y0, y0);
            }
            chart
                .draw_series(DashedLineSeries::new(
                    [(s0, e0), (s_end, e_end)],
                    8,
                    6,
                    RGBColor(140, 140, 140).stroke_width(2),
                ))
                .map_err(err)?
                .label("slope −1: unbiased Monte Carlo at a constant cost per sample")
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], RGBColor(140, 140, 140))
                });
            let line: Vec<(f64, f64)> = pts.iter().map(|p| (p.seconds, p.rel_mse)).collect();
            chart
                .draw_series(LineSeries::new(line.clone(), CURVE.stroke_width(2)))
                .map_err(err)?
                .label(format!(
                    "luz: {} to {} spp (each point labelled with its spp)",
                    pts[0].spp,
                    pts.last().map_or(0, |p| p.spp)
                ))
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], CURVE.stroke_width(2))
                });
            chart
                .draw_series(line.iter().map(|&p| Circle::new(p, 4, CURVE.filled())))
                .map_err(err)?;
            chart
                .draw_series(pts.iter().map(|p| {
                    EmptyElement::at((p.seconds, p.rel_mse))
                        + Text::new(
                            format!("{}", p.spp),
                            (7, -5),
                            anchored(12.0, RGBColor(40, 40, 40), HPos::Left, VPos::Bottom),
                        )
                }))
                .map_err(err)?;
            for p in &line {
                at.push(chart.backend_coord(p));
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.9))
                .border_style(RGBColor(160, 160, 160))
                .label_font(text_style(14.0, BLACK))
                .draw()
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok((canvas, at))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pixel is "ink" when it is clearly darker than the white page.
    fn ink(c: &Canvas, x0: u32, y0: u32, x1: u32, y1: u32) -> usize {
        let mut n = 0;
        for y in y0..y1 {
            for x in x0..x1 {
                let p = c.pixel(x, y);
                if p.iter().map(|&v| v as u32).sum::<u32>() < 3 * 160 {
                    n += 1;
                }
            }
        }
        n
    }

    #[test]
    fn convergence_points_land_where_the_log_axes_say() {
        let pts = [
            ConvergencePoint {
                seconds: 0.1,
                spp: 1,
                rel_mse: 1.0,
            },
            ConvergencePoint {
                seconds: 1.0,
                spp: 10,
                rel_mse: 0.1,
            },
            ConvergencePoint {
                seconds: 10.0,
                spp: 100,
                rel_mse: 0.01,
            },
        ];
        let (c, at) = convergence(&pts, "test scene").unwrap();
        assert_eq!(at.len(), 3);
        // Log axes: equal ratios are equal steps, time to the right, error downwards.
        let (dx1, dx2) = (at[1].0 - at[0].0, at[2].0 - at[1].0);
        let (dy1, dy2) = (at[1].1 - at[0].1, at[2].1 - at[1].1);
        assert!(dx1 > 50 && (dx1 - dx2).abs() <= 1, "{at:?}");
        assert!(dy1 > 50 && (dy1 - dy2).abs() <= 1, "{at:?}");
        for &(x, y) in &at {
            let p = c.pixel(x as u32, y as u32);
            assert_eq!(p, [CURVE.0, CURVE.1, CURVE.2], "point at ({x}, {y})");
        }
        // The title was drawn with the embedded font: ink in the top band.
        assert!(ink(&c, 0, 0, c.width, 40) > 200);
    }

    #[test]
    fn the_lobe_peaks_at_the_mirror_direction_of_a_narrow_lobe() {
        let b = luz_scene::load_bsdf_str(
            r#"<bsdf type="phong"><float name="exponent" value="200"/><float name="diffuse_reflectance" value="0"/><float name="specular_reflectance" value="1"/></bsdf>"#,
        )
        .unwrap();
        let c = lobe(&*b, 40.0, "phong").unwrap();
        assert_eq!((c.width, c.height), lobe_size(1));
        // One disk (phong only reflects); its brightest pixel (viridis' yellow end has the
        // largest R+G) lies left of the centre, where the mirror of wi (at +x) is.
        let (mut best, mut at) = (0u32, (0u32, 0u32));
        let top = LOBE_TOP + LOBE_CAPTION;
        for y in top..top + DISK {
            for x in LOBE_LEFT..LOBE_LEFT + DISK {
                let p = c.pixel(x, y);
                let v = p[0] as u32 + p[1] as u32;
                if p[2] < 100 && v > best {
                    best = v;
                    at = (x, y);
                }
            }
        }
        let centre = (LOBE_LEFT + DISK / 2, top + DISK / 2);
        assert!(best > 400, "no bright lobe");
        assert!(
            at.0 + 60 < centre.0,
            "peak {at:?} not on the mirror side of {centre:?}"
        );
        assert!((at.1 as i64 - centre.1 as i64).abs() < 20, "{at:?}");
    }
}
