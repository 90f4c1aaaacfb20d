//! `luz render`: a scene to a linear EXR and an sRGB PNG preview, or to a part file of a farm
//! render.

use indicatif::{ProgressBar, ProgressStyle};
use luz_render::film::PixelFormat;
use luz_render::image_io::{
    Transaction, check_writable, encode_exr, encode_png, nonfinite_pixels, refuse_overwriting,
};
use luz_render::renderer::{Output, Stop};
use luz_render::samples::Samples;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// Mitsuba 3 XML scene file.
    pub scene: PathBuf,
    /// Output EXR (default: the scene's name with .exr, next to it, as Mitsuba).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Samples per pixel (default: the scene's sampler `sample_count`).
    #[arg(long, value_parser = crate::parse_spp)]
    pub spp: Option<u32>,
    /// Seed of the sampler streams (default: the scene's sampler `seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: all cores; more than the machine runs at once are capped).
    #[arg(long, value_parser = crate::parse_threads)]
    pub threads: Option<usize>,
    /// Render until this wall-clock budget (e.g. 30s, 2m, 500ms); with --spp, whichever comes
    /// first. The render stops within a sample when it ends; the pass it cuts short is dropped.
    #[arg(long, value_parser = crate::parse_duration)]
    pub time: Option<Duration>,
    /// Override a scene parameter: -D name=value (replaces `<default name=… value=…>`).
    #[arg(short = 'D', value_parser = crate::parse_define)]
    pub define: Vec<(String, String)>,
    /// Render part K of N (0-based) of the frame's samples and write a part file for
    /// `luz merge`: samples ⌊K·spp/N⌋..⌊(K+1)·spp/N⌋, or with --time and no --spp sample
    /// sets K, K+N, K+2N, … until the budget.
    #[arg(long, value_name = "K/N", value_parser = luz_render::samples::parse_part)]
    pub part: Option<(u32, u32)>,
    /// Render samples A..B of the --spp total (default: the scene's) and write a part file.
    #[arg(long, value_name = "A..B", value_parser = luz_render::samples::parse_range, conflicts_with = "part")]
    pub samples: Option<std::ops::Range<u32>>,
    /// No progress bar.
    #[arg(short, long)]
    pub quiet: bool,
}

/// The default output: the scene's name with `.exr`, or for a part `.part-K-of-N.exr` /
/// `.samples-A-B.exr`.
fn output_path(args: &RenderArgs) -> PathBuf {
    match (&args.output, args.part, &args.samples) {
        (Some(o), _, _) => o.clone(),
        (None, Some((k, n)), _) => args.scene.with_extension(format!("part-{k}-of-{n}.exr")),
        (None, None, Some(r)) => args
            .scene
            .with_extension(format!("samples-{}-{}.exr", r.start, r.end)),
        (None, None, None) => args.scene.with_extension("exr"),
    }
}

fn spp_str(spp: u32) -> String {
    if spp == u32::MAX {
        "unbounded".into()
    } else {
        spp.to_string()
    }
}

/// The error of a render that finished no pass: nothing is written.
fn nothing_rendered(out: &Output, time: Option<Duration>) -> String {
    let pass = out.discarded.as_ref().map_or(String::new(), |d| {
        let per_tile = d.seconds / d.tiles_done.max(1) as f64;
        let progress = if d.tiles_done == 0 {
            format!(
                "not one of its {} tiles finished in {:.1} s",
                d.tiles, d.seconds
            )
        } else {
            format!(
                "{} of its {} tiles in {:.1} s: the pass needs about {:.0} s",
                d.tiles_done,
                d.tiles,
                d.seconds,
                per_tile * d.tiles as f64
            )
        };
        format!(
            " (samples {}..{} of each pixel: {progress})",
            d.samples.start, d.samples.end
        )
    });
    match (out.stopped, time) {
        (Stop::Budget, Some(t)) => format!(
            "the time budget of {:.3} s ended before the first pass finished{pass}: nothing was \
             written; give a longer --time, or make a sample cheaper (fewer emitter samples, a \
             max_depth for paths)",
            t.as_secs_f64()
        ),
        _ => format!("interrupted before the first pass finished{pass}: nothing was written"),
    }
}

pub fn run(args: &RenderArgs) -> Result<ExitCode, String> {
    crate::thread_pool(args.threads)?;
    crate::check_scene_file(&args.scene)?;
    // A part of a farm render writes the film's sums (see luz_render::part).
    let is_part = args.part.is_some() || args.samples.is_some();
    let output = output_path(args);
    if output
        .extension()
        .is_none_or(|e| !e.eq_ignore_ascii_case("exr"))
    {
        return Err(format!(
            "the output '{}' must end in .exr",
            output.display()
        ));
    }
    let png = output.with_extension("png");
    let outputs = if is_part {
        vec![output.clone()]
    } else {
        vec![output.clone(), png.clone()]
    };
    // Before the render: an output that is an input, or that cannot be written, is an error
    // now rather than after hours of rendering.
    let mut inputs = crate::scene_inputs(&args.scene);
    refuse_overwriting(&outputs, &inputs)?;
    check_writable(&outputs)?;

    let t_load = std::time::Instant::now();
    let loaded = luz_scene::load_file(&args.scene, &args.define).map_err(|e| e.to_string())?;
    // Every file the load read (includes, meshes, textures …), as the loader resolved them.
    inputs.extend(loaded.input_files.iter().cloned());
    refuse_overwriting(&outputs, &inputs)?;
    for w in &loaded.warnings {
        crate::tell!("warning: {w}");
    }
    let film = &loaded.sensor.film;
    let mut settings = loaded
        .render_settings(args.spp, args.seed, args.time)
        .map_err(|e| format!("--{e}"))?; // the library names the option without its dashes
    // The declared total: --spp, else the scene's count, else (a time budget) none.
    let total = match args.spp {
        Some(n) => Some(n),
        None if args.time.is_some() => None,
        None => Some(loaded.sensor.sampler.sample_count),
    };
    if total == Some(0) {
        return Err("--spp must be at least 1".into());
    }
    let samples = match (args.part, &args.samples) {
        (Some((k, n)), _) => Samples::part(k, n, total)?,
        (None, Some(r)) => Samples::range(
            r.clone(),
            total.ok_or("--samples A..B is a range of the --spp total: give --spp with --time")?,
        )?,
        (None, None) => total.map_or_else(Samples::unbounded, Samples::first),
    };
    let spp = samples.count().map_or(u32::MAX, |n| n as u32);
    let seed = args.seed.unwrap_or(loaded.sensor.sampler.seed);
    let hash = if is_part {
        luz_validate::scene_hash(&args.scene)?
    } else {
        String::new()
    };
    let load_secs = (t_load.elapsed().as_secs_f64(), loaded.build_secs);

    let cancel = crate::stop_on_signals()?;
    let pixels = (film.crop_width as u64 * film.crop_height as u64).max(1);
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else if spp == u32::MAX {
        let ms = args
            .time
            .map_or(0, |t| u64::try_from(t.as_millis()).unwrap_or(u64::MAX));
        let b = ProgressBar::new(ms);
        b.set_style(
            ProgressStyle::with_template("{spinner} {elapsed_precise} {msg}").expect("template"),
        );
        b
    } else {
        let b = ProgressBar::new(pixels.saturating_mul(spp as u64));
        b.set_style(
            ProgressStyle::with_template(
                "{bar:40} {percent:>3}% {msg} [{elapsed_precise} < {eta_precise}]",
            )
            .expect("template"),
        );
        b
    };
    let start = std::time::Instant::now();
    let progress = |done: u64| {
        let secs = start.elapsed().as_secs_f64().max(1e-9);
        if spp != u32::MAX {
            bar.set_position(done);
        } else {
            bar.tick();
        }
        bar.set_message(format!(
            "{} spp, {:.2} Msamples/s",
            done / pixels,
            done as f64 / secs * 1e-6
        ));
    };
    settings.samples = samples.clone();
    settings.seed = seed;
    settings.cancel = Some(&cancel);
    settings.progress = Some(&progress);
    let out = loaded.render(&settings);
    bar.finish_and_clear();

    if out.spp == 0 {
        return Err(nothing_rendered(&out, args.time));
    }
    // Again: the render may have taken hours, and files may have moved meanwhile.
    refuse_overwriting(&outputs, &inputs)?;
    let alpha = film.pixel_format == PixelFormat::Rgba;
    let (bad_pixels, first_bad) = nonfinite_pixels(&out.image, alpha, film.component_format);
    if is_part {
        let mut info = luz_render::part::PartInfo::new(
            film,
            args.scene.display().to_string(),
            hash,
            &args.define,
            &loaded.sensor.sampler,
            seed,
            total,
            args.part,
        );
        info.samples = out.rendered.clone();
        info.seconds = out.stats.wall.as_secs_f64();
        info.nonfinite = out.stats.nonfinite;
        info.interrupted = out.interrupted;
        luz_render::part::write_part(&output, &info, &out.film)?;
    } else {
        let attrs = header(args, &out, spp, seed, bad_pixels);
        let mut files = Transaction::new();
        files.stage(&output, |tmp| {
            encode_exr(tmp, &out.image, alpha, film.component_format, &attrs)
        })?;
        files.stage(&png, |tmp| encode_png(tmp, &out.image))?;
        files.commit()?;
    }
    summary(
        args, &out, total, is_part, load_secs, bad_pixels, &output, &png,
    );
    for b in &out.stats.first_nonfinite {
        crate::tell!(
            "warning: non-finite sample at pixel ({}, {}), sample {} (dropped)",
            b.x,
            b.y,
            b.sample
        );
    }
    if let Some(d) = &out.discarded {
        crate::tell!(
            "note: the pass of samples {}..{} was cut short ({} of {} tiles) and is not in the image",
            d.samples.start,
            d.samples.end,
            d.tiles_done,
            d.tiles
        );
    }
    if !is_part && bad_pixels > 0 {
        let (x, y) = first_bad.unwrap_or_default();
        return Err(format!(
            "{bad_pixels} of {} pixels of '{}' are not finite (+Inf or NaN), the first at ({x}, {y}): {}; \
             the file was written for inspection, but it is not a valid image",
            pixels,
            output.display(),
            overflow_hint(film.component_format)
        ));
    }
    if out.interrupted {
        crate::tell!("interrupted: wrote {} of {} spp", out.spp, spp_str(spp));
        return Ok(ExitCode::from(130));
    }
    Ok(ExitCode::SUCCESS)
}

/// Why pixels overflow, and what to do.
pub fn overflow_hint(format: luz_render::film::ComponentFormat) -> &'static str {
    match format {
        luz_render::film::ComponentFormat::Float16 => {
            "their radiance exceeds float16's 65504 (the film's component_format); use \
             <string name=\"component_format\" value=\"float32\"/> or dimmer emitters"
        }
        luz_render::film::ComponentFormat::Float32 => {
            "their radiance exceeds float32's 3.4e38; the scene's emitters or BSDFs are far out of \
             range"
        }
    }
}

/// The EXR header of an ordinary render: what it holds and how it ended.
fn header(
    args: &RenderArgs,
    out: &Output,
    spp: u32,
    seed: u64,
    bad_pixels: u64,
) -> Vec<(String, String)> {
    let mut a = vec![
        ("luz:version", env!("CARGO_PKG_VERSION").to_string()),
        ("luz:scene", args.scene.display().to_string()),
        ("luz:spp", out.spp.to_string()),
        ("luz:spp_requested", spp_str(spp)),
        ("luz:seed", seed.to_string()),
        ("luz:interrupted", out.interrupted.to_string()),
        (
            "luz:stopped_by",
            match out.stopped {
                Stop::Done => "completion",
                Stop::Budget => "time budget",
                Stop::Cancelled => "signal",
            }
            .to_string(),
        ),
        (
            "luz:render_seconds",
            format!("{:.3}", out.stats.wall.as_secs_f64()),
        ),
        ("luz:nonfinite_samples", out.stats.nonfinite.to_string()),
        ("luz:nonfinite_pixels", bad_pixels.to_string()),
    ];
    if let Some(d) = &out.discarded {
        a.push((
            "luz:discarded_pass",
            format!(
                "samples {}..{} ({} of {} tiles done when stopped; not in the image)",
                d.samples.start, d.samples.end, d.tiles_done, d.tiles
            ),
        ));
    }
    a.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
}

#[allow(clippy::too_many_arguments)]
fn summary(
    args: &RenderArgs,
    out: &Output,
    total: Option<u32>,
    is_part: bool,
    // (the whole load, the part of it that assembled the scene and built its BVH)
    load_secs: (f64, f64),
    bad_pixels: u64,
    output: &std::path::Path,
    png: &std::path::Path,
) {
    let film = (out.image.width, out.image.height);
    let s = &out.stats;
    let secs = s.wall.as_secs_f64().max(1e-9);
    let what = if is_part {
        format!(
            "samples {} of {}{}",
            out.rendered,
            total.map_or("an unbounded render".into(), |t| t.to_string()),
            args.part
                .map_or(String::new(), |(k, n)| format!(" (part {k}/{n})"))
        )
    } else {
        format!("{} spp", out.spp)
    };
    let pixels = if is_part {
        String::new()
    } else {
        format!(", {bad_pixels} non-finite pixels")
    };
    crate::say!(
        "{}: {}x{} at {} in {:.3} s (load {:.3} s, BVH {:.3} s): {:.2} Msamples/s, {:.2} Mrays/s, {} NaN/Inf samples{pixels} -> {}{}",
        args.scene.display(),
        film.0,
        film.1,
        what,
        secs,
        load_secs.0,
        load_secs.1,
        s.samples as f64 / secs * 1e-6,
        s.rays as f64 / secs * 1e-6,
        s.nonfinite,
        output.display(),
        if is_part {
            String::new()
        } else {
            format!(", {}", png.display())
        }
    );
}
