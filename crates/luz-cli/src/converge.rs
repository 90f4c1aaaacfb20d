//! `luz converge`: error against a reference as a function of render time.
//!
//! The scene is rendered at the geometric schedule 1, 2, 4, … spp up to `--spp-max` (which is
//! appended when it is not a power of two). The schedule is rendered **cumulatively**: step k
//! renders only the `spp_k − spp_{k−1}` new samples, with its own seed (`seed + k`, so its PCG32
//! streams are independent of the earlier steps'), and the snapshot at `spp_k` is the
//! spp-weighted mean of all increments so far — the estimate a progressive render holds after
//! `spp_k` samples (with a box filter exactly the single render's film weighting; with wider
//! filters each increment is normalized by its own filter weights, an equally consistent
//! estimate). Its time is the summed wall time of the increments (scene loading excluded),
//! i.e. what one render of `spp_k` samples costs up to the few milliseconds each extra
//! `render` call spends starting its passes.
//!
//! With `--time`, the schedule stops before the first step that, at the seconds per sample
//! measured so far, would end past the budget, so the run stays within it up to timing noise.
//!
//! For every snapshot one CSV row `seconds,spp,relMSE,RMSE` is written (relMSE as
//! [`luz_validate::rel_mse`]: mean over pixels and RGB of (x − r)² / (r² + 10⁻²); RMSE: the
//! plain root mean squared difference over pixels and RGB), and a log–log plot of relMSE against
//! seconds goes to a PNG next to the CSV. The plot is drawn pixel by pixel with the `image` crate
//! (no font dependency): decade grid lines, decade labels in a built-in 3×5 digit font, the
//! measured curve in blue, and a grey line of slope −1 through the first point (what an
//! unbiased Monte Carlo estimator at constant cost per sample follows).

use luz_render::image_io::{Image, read_exr};
use luz_render::renderer::{Settings, render};
use luz_render::samples::Samples;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct ConvergeArgs {
    /// Mitsuba 3 XML scene file.
    scene: PathBuf,
    /// Reference image (linear EXR of the same size, e.g. validation/references/NAME.exr).
    #[arg(long = "ref")]
    reference: PathBuf,
    /// Largest samples per pixel of the schedule 1, 2, 4, …
    #[arg(long, default_value_t = 256)]
    spp_max: u32,
    /// Wall-clock budget for the whole schedule (e.g. 30s, 2m): a step is not started when,
    /// at the time per sample measured so far, it would end past the budget (the first step
    /// always runs). With --spp-max, whichever ends the schedule first.
    #[arg(long, value_parser = crate::parse_duration)]
    time: Option<std::time::Duration>,
    /// Seed of the first step (step k uses seed + k).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Override a scene parameter: -D name=value.
    #[arg(short = 'D', value_parser = crate::parse_define)]
    define: Vec<(String, String)>,
    /// Output CSV (default: the scene's name with .converge.csv, in the current directory);
    /// the plot is written beside it with .png.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Print nothing but errors.
    #[arg(short, long)]
    quiet: bool,
}

/// One snapshot of the schedule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    pub seconds: f64,
    pub spp: u32,
    pub rel_mse: f64,
    pub rmse: f64,
}

/// 1, 2, 4, … up to `max`, with `max` appended if it is not a power of two.
pub fn schedule(max: u32) -> Vec<u32> {
    let mut s = Vec::new();
    let mut n = 1u32;
    while n <= max {
        s.push(n);
        match n.checked_mul(2) {
            Some(m) => n = m,
            None => break,
        }
    }
    if s.last() != Some(&max) && max > 0 {
        s.push(max);
    }
    s
}

/// Root mean squared difference over pixels and the RGB channels.
pub fn rmse(img: &Image, reference: &Image) -> f64 {
    let mut sum = 0.0;
    let mut n = 0usize;
    for (p, r) in img
        .data
        .chunks(img.channels)
        .zip(reference.data.chunks(reference.channels))
    {
        for c in 0..3 {
            let d = p[c] as f64 - r[c] as f64;
            sum += d * d;
            n += 1;
        }
    }
    (sum / n as f64).sqrt()
}

pub fn run(args: &ConvergeArgs) -> Result<ExitCode, String> {
    if args.spp_max == 0 {
        return Err("--spp-max must be at least 1".into());
    }
    if let Some(n) = args.threads {
        if n == 0 {
            return Err("--threads must be at least 1".into());
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| e.to_string())?;
    }
    let csv = match &args.output {
        Some(o) => o.clone(),
        None => {
            let stem = args
                .scene
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "scene".into());
            PathBuf::from(format!("{stem}.converge.csv"))
        }
    };
    if csv
        .extension()
        .is_none_or(|e| !e.eq_ignore_ascii_case("csv"))
    {
        return Err(format!("the output '{}' must end in .csv", csv.display()));
    }
    let png = csv.with_extension("png");
    let reference = read_exr(&args.reference)?;
    let loaded = luz_scene::load_file(&args.scene, &args.define).map_err(|e| e.to_string())?;
    let film = &loaded.sensor.film;
    if (film.crop_width, film.crop_height) != (reference.width, reference.height) {
        return Err(format!(
            "the scene renders {}x{} but the reference '{}' is {}x{} (pass the -D defines the reference was made with)",
            film.crop_width,
            film.crop_height,
            args.reference.display(),
            reference.width,
            reference.height
        ));
    }
    if let Some((i, _)) = reference
        .data
        .iter()
        .enumerate()
        .find(|(i, v)| i % reference.channels < 3 && !v.is_finite())
    {
        let px = i / reference.channels;
        return Err(format!(
            "the reference has a non-finite value at pixel ({}, {})",
            px % reference.width as usize,
            px / reference.width as usize
        ));
    }

    let mut rows = Vec::new();
    let mut acc: Option<Image> = None;
    let (mut seconds, mut done, mut nonfinite) = (0.0f64, 0u32, 0u64);
    for (k, &target) in schedule(args.spp_max).iter().enumerate() {
        if let Some(budget) = args.time
            && done > 0
            && seconds + seconds / done as f64 * (target - done) as f64 > budget.as_secs_f64()
        {
            break;
        }
        let settings = Settings {
            samples: Samples::first(target - done),
            seed: args.seed.wrapping_add(k as u64),
            sampler: &loaded.sensor.sampler,
            time_limit: None,
            cancel: None,
            progress: None,
        };
        let out = render(
            &loaded.scene,
            &*loaded.sensor.camera,
            &*loaded.integrator,
            film,
            &settings,
        );
        seconds += out.stats.wall.as_secs_f64();
        nonfinite += out.stats.nonfinite;
        let w_new = (target - done) as f64 / target as f64;
        acc = Some(match acc {
            None => out.image,
            Some(mut a) => {
                for (x, y) in a.data.iter_mut().zip(&out.image.data) {
                    *x = ((1.0 - w_new) * *x as f64 + w_new * *y as f64) as f32;
                }
                a
            }
        });
        done = target;
        let img = acc.as_ref().expect("set above");
        let row = Row {
            seconds,
            spp: done,
            rel_mse: luz_validate::rel_mse(img, &reference),
            rmse: rmse(img, &reference),
        };
        if !args.quiet {
            println!(
                "{:>7} spp  {:>9.3} s  relMSE {:.4e}  RMSE {:.4e}",
                row.spp, row.seconds, row.rel_mse, row.rmse
            );
        }
        rows.push(row);
    }

    let mut text = String::from("seconds,spp,relMSE,RMSE\n");
    for r in &rows {
        let _ = writeln!(
            text,
            "{:.6},{},{:.6e},{:.6e}",
            r.seconds, r.spp, r.rel_mse, r.rmse
        );
    }
    write_atomic(&csv, text.as_bytes())?;
    let plot = plot(&rows);
    let tmp = csv.with_extension("png.tmp");
    plot.save_with_format(&tmp, image::ImageFormat::Png)
        .map_err(|e| format!("cannot write '{}': {e}", png.display()))?;
    std::fs::rename(&tmp, &png).map_err(|e| format!("cannot write '{}': {e}", png.display()))?;
    if !args.quiet {
        println!(
            "{}: {} steps to {} spp in {:.2} s, {} NaN/Inf samples -> {}, {}",
            args.scene.display(),
            rows.len(),
            done,
            seconds,
            nonfinite,
            csv.display(),
            png.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let tmp = path.with_extension("csv.tmp");
    std::fs::write(&tmp, bytes)
        .and_then(|()| std::fs::rename(&tmp, path))
        .map_err(|e| format!("cannot write '{}': {e}", path.display()))
}

pub const PLOT_W: u32 = 640;
pub const PLOT_H: u32 = 480;
const MARGIN_L: i64 = 70;
const MARGIN_R: i64 = 20;
const MARGIN_T: i64 = 20;
const MARGIN_B: i64 = 40;

/// 3×5 glyphs for axis labels: bit 2 of each row is the left column.
fn glyph(c: char) -> [u8; 5] {
    match c {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 1, 1],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        'e' => [0, 7, 7, 4, 7],
        '-' => [0, 0, 7, 0, 0],
        's' => [0, 7, 6, 1, 7],
        _ => [0; 5],
    }
}

struct Canvas(image::RgbImage);

impl Canvas {
    fn set(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as u32) < self.0.width() && (y as u32) < self.0.height() {
            self.0.put_pixel(x as u32, y as u32, image::Rgb(c));
        }
    }
    /// Bresenham line; `dash` > 0 draws `dash` pixels on, `dash` off.
    fn line(&mut self, (x0, y0): (i64, i64), (x1, y1): (i64, i64), c: [u8; 3], dash: i64) {
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
        let (mut x, mut y, mut err, mut i) = (x0, y0, dx + dy, 0i64);
        loop {
            if dash == 0 || (i / dash) % 2 == 0 {
                self.set(x, y, c);
            }
            i += 1;
            if x == x1 && y == y1 {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }
    fn dot(&mut self, (x, y): (i64, i64), c: [u8; 3]) {
        for dy in -2..=2 {
            for dx in -2..=2 {
                if dx * dx + dy * dy <= 5 {
                    self.set(x + dx, y + dy, c);
                }
            }
        }
    }
    /// Text at scale 2 with its top-left corner at (x, y).
    fn text(&mut self, x: i64, y: i64, s: &str, c: [u8; 3]) {
        for (k, ch) in s.chars().enumerate() {
            let g = glyph(ch);
            for (row, bits) in g.iter().enumerate() {
                for col in 0..3 {
                    if bits >> (2 - col) & 1 == 1 {
                        for (ox, oy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                            self.set(x + k as i64 * 8 + col * 2 + ox, y + row as i64 * 2 + oy, c);
                        }
                    }
                }
            }
        }
    }
}

/// Decade range [floor(log10 lo), ceil(log10 hi)], at least one decade wide.
fn decades(lo: f64, hi: f64) -> (i32, i32) {
    let a = lo.log10().floor() as i32;
    let b = (hi.log10().ceil() as i32).max(a + 1);
    (a, b)
}

/// Log–log plot of relMSE (y) against seconds (x). Non-positive values are left out.
pub fn plot(rows: &[Row]) -> image::RgbImage {
    let mut cv = Canvas(image::RgbImage::from_pixel(
        PLOT_W,
        PLOT_H,
        image::Rgb([255, 255, 255]),
    ));
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.seconds > 0.0 && r.rel_mse > 0.0 && r.rel_mse.is_finite())
        .map(|r| (r.seconds, r.rel_mse))
        .collect();
    let (x0, x1, y0, y1) = (
        MARGIN_L,
        PLOT_W as i64 - MARGIN_R,
        PLOT_H as i64 - MARGIN_B,
        MARGIN_T,
    );
    let black = [0, 0, 0];
    let grid = [225, 225, 225];
    if pts.is_empty() {
        cv.line((x0, y0), (x1, y0), black, 0);
        cv.line((x0, y0), (x0, y1), black, 0);
        return cv.0;
    }
    let fold = |f: fn(f64, f64) -> f64, init: f64, sel: fn(&(f64, f64)) -> f64| {
        pts.iter().map(sel).fold(init, f)
    };
    let (dx0, dx1) = decades(
        fold(f64::min, f64::INFINITY, |p| p.0),
        fold(f64::max, 0.0, |p| p.0),
    );
    let (dy0, dy1) = decades(
        fold(f64::min, f64::INFINITY, |p| p.1),
        fold(f64::max, 0.0, |p| p.1),
    );
    let px = |s: f64| {
        x0 + ((s.log10() - dx0 as f64) / (dx1 - dx0) as f64 * (x1 - x0) as f64).round() as i64
    };
    let py = |e: f64| {
        y0 - ((e.log10() - dy0 as f64) / (dy1 - dy0) as f64 * (y0 - y1) as f64).round() as i64
    };
    for d in dx0..=dx1 {
        let x = px(10f64.powi(d));
        cv.line((x, y0), (x, y1), grid, 0);
        let label = format!("1e{d}s");
        cv.text(x - 4 * label.len() as i64, y0 + 8, &label, black);
    }
    for d in dy0..=dy1 {
        let y = py(10f64.powi(d));
        cv.line((x0, y), (x1, y), grid, 0);
        let label = format!("1e{d}");
        cv.text(x0 - 8 - 8 * label.len() as i64, y - 5, &label, black);
    }
    cv.line((x0, y0), (x1, y0), black, 0);
    cv.line((x0, y0), (x0, y1), black, 0);
    // Slope −1 through the first point, clipped to the frame.
    let (s0, e0) = pts[0];
    let s_end = 10f64.powi(dx1);
    let e_end = e0 * s0 / s_end;
    let (s_end, e_end) = if e_end < 10f64.powi(dy0) {
        let e = 10f64.powi(dy0);
        (e0 * s0 / e, e)
    } else {
        (s_end, e_end)
    };
    cv.line((px(s0), py(e0)), (px(s_end), py(e_end)), [150, 150, 150], 4);
    let blue = [31, 90, 200];
    for w in pts.windows(2) {
        let a = (px(w[0].0), py(w[0].1));
        let b = (px(w[1].0), py(w[1].1));
        cv.line(a, b, blue, 0);
        cv.line((a.0, a.1 + 1), (b.0, b.1 + 1), blue, 0);
    }
    for &(s, e) in &pts {
        cv.dot((px(s), py(e)), blue);
    }
    cv.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_is_geometric_and_ends_at_the_maximum() {
        assert_eq!(schedule(1), vec![1]);
        assert_eq!(schedule(16), vec![1, 2, 4, 8, 16]);
        assert_eq!(schedule(20), vec![1, 2, 4, 8, 16, 20]);
        assert_eq!(schedule(u32::MAX).len(), 33);
    }

    #[test]
    fn rmse_of_a_constant_offset_is_the_offset() {
        let img = |v: f32| Image {
            width: 2,
            height: 2,
            channels: 4,
            data: (0..16).map(|i| if i % 4 == 3 { 9.0 } else { v }).collect(),
        };
        assert!((rmse(&img(0.75), &img(0.5)) - 0.25).abs() < 1e-7);
        assert_eq!(rmse(&img(0.5), &img(0.5)), 0.0);
    }

    #[test]
    fn plot_draws_the_points_where_the_axes_say() {
        let rows = [
            Row {
                seconds: 0.1,
                spp: 1,
                rel_mse: 1.0,
                rmse: 1.0,
            },
            Row {
                seconds: 10.0,
                spp: 100,
                rel_mse: 0.01,
                rmse: 0.1,
            },
        ];
        let img = plot(&rows);
        assert_eq!((img.width(), img.height()), (PLOT_W, PLOT_H));
        // x decades −1..1 span the frame, y decades −2..0: the first point is top-left, the
        // last bottom-right, both drawn in blue.
        let blue = image::Rgb([31u8, 90, 200]);
        assert_eq!(*img.get_pixel(MARGIN_L as u32, MARGIN_T as u32), blue);
        assert_eq!(
            *img.get_pixel(PLOT_W - MARGIN_R as u32, PLOT_H - MARGIN_B as u32),
            blue
        );
        // The centre of the frame (1 s, relMSE 0.1) lies on the straight segment between them.
        let cx = (MARGIN_L + (PLOT_W as i64 - MARGIN_R)) / 2;
        let cy = (MARGIN_T + (PLOT_H as i64 - MARGIN_B)) / 2;
        let near_blue = (-2..=2).any(|d| *img.get_pixel(cx as u32, (cy + d) as u32) == blue);
        assert!(near_blue);
    }
}
