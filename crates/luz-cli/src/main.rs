//! `luz`: renders Mitsuba 3 XML scenes to EXR.

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use luz_render::film::PixelFormat;
use luz_render::image_io::{write_exr, write_png};
use luz_render::renderer::{Settings, render};
use luz_render::samples::Samples;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

mod converge;
mod merge;

#[derive(Parser)]
#[command(
    name = "luz",
    version,
    about = "A physically based path tracer for Mitsuba 3 scenes"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene to a linear EXR, with an sRGB PNG preview beside it.
    Render(RenderArgs),
    /// Check one BSDF: albedo vs θi, reciprocity, χ² p-values, NaN/Inf count (and PNG plots).
    Bsdf(BsdfArgs),
    /// Render at 1, 2, 4, … spp against a reference: CSV of seconds, spp, relMSE, RMSE and a plot.
    Converge(converge::ConvergeArgs),
    /// Sum part files (`luz render --part`/`--samples`) into the image of all their samples.
    Merge(merge::MergeArgs),
}

#[derive(clap::Args)]
struct RenderArgs {
    /// Mitsuba 3 XML scene file.
    scene: PathBuf,
    /// Output EXR (default: the scene's name with .exr, next to it, as Mitsuba).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Samples per pixel (default: the scene's sampler `sample_count`).
    #[arg(long)]
    spp: Option<u32>,
    /// Seed of the sampler streams (default: the scene's sampler `seed`).
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Render until this wall-clock budget (e.g. 30s, 2m, 500ms); with --spp, whichever comes first.
    #[arg(long, value_parser = parse_duration)]
    time: Option<Duration>,
    /// Override a scene parameter: -D name=value (replaces `<default name=… value=…>`).
    #[arg(short = 'D', value_parser = parse_define)]
    define: Vec<(String, String)>,
    /// Render part K of N (0-based) of the frame's samples and write a part file for
    /// `luz merge`: samples ⌊K·spp/N⌋..⌊(K+1)·spp/N⌋, or with --time and no --spp whole sample
    /// sets K, K+N, K+2N, … until the budget.
    #[arg(long, value_name = "K/N", value_parser = luz_render::samples::parse_part)]
    part: Option<(u32, u32)>,
    /// Render samples A..B of the --spp total (default: the scene's) and write a part file.
    #[arg(long, value_name = "A..B", value_parser = luz_render::samples::parse_range, conflicts_with = "part")]
    samples: Option<std::ops::Range<u32>>,
    /// No progress bar.
    #[arg(short, long)]
    quiet: bool,
}

fn parse_define(s: &str) -> Result<(String, String), String> {
    match s.split_once('=') {
        Some((k, v)) if !k.is_empty() => Ok((k.to_string(), v.to_string())),
        _ => Err(format!("expected name=value, got '{s}'")),
    }
}

fn parse_duration(s: &str) -> Result<Duration, String> {
    let s = s.trim();
    let (num, unit) = match s.find(|c: char| c.is_ascii_alphabetic()) {
        Some(i) => (&s[..i], &s[i..]),
        None => (s, "s"),
    };
    let v: f64 = num
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a duration like 30s, 2m or 500ms"))?;
    let secs = match unit {
        "ms" => v / 1000.0,
        "s" => v,
        "m" | "min" => v * 60.0,
        "h" => v * 3600.0,
        _ => return Err(format!("unknown time unit '{unit}'; use ms, s, m or h")),
    };
    if !(secs > 0.0 && secs.is_finite()) {
        return Err(format!("the time budget must be positive, got '{s}'"));
    }
    Ok(Duration::from_secs_f64(secs))
}

/// The workspace is compiled for x86-64-v3 (`.cargo/config.toml`); say so instead of dying of an
/// illegal instruction on an older CPU.
#[inline(never)]
fn check_cpu() -> Result<(), String> {
    #[cfg(target_arch = "x86_64")]
    if !(std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma"))
    {
        return Err("this build of luz needs a CPU with AVX2 and FMA (x86-64-v3); rebuild \
                    without `-C target-cpu=x86-64-v3` in .cargo/config.toml for older CPUs"
            .into());
    }
    Ok(())
}

fn main() -> ExitCode {
    if let Err(e) = check_cpu() {
        eprintln!("error: {e}");
        return ExitCode::from(1);
    }
    let cli = Cli::parse();
    match cli.command {
        Command::Render(args) => match run_render(&args) {
            Ok(code) => code,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(1)
            }
        },
        Command::Bsdf(args) => match bsdf_cmd::run(&args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(1)
            }
        },
        Command::Converge(args) => match converge::run(&args) {
            Ok(code) => code,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(1)
            }
        },
        Command::Merge(args) => match merge::run(&args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(1)
            }
        },
    }
}

fn run_render(args: &RenderArgs) -> Result<ExitCode, String> {
    if let Some(n) = args.threads {
        if n == 0 {
            return Err("--threads must be at least 1".into());
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| e.to_string())?;
    }
    // A part of a farm render writes the film's sums (see luz_render::part).
    let is_part = args.part.is_some() || args.samples.is_some();
    let output = match (&args.output, args.part, &args.samples) {
        (Some(o), _, _) => o.clone(),
        (None, Some((k, n)), _) => args.scene.with_extension(format!("part-{k}-of-{n}.exr")),
        (None, None, Some(r)) => args
            .scene
            .with_extension(format!("samples-{}-{}.exr", r.start, r.end)),
        (None, None, None) => args.scene.with_extension("exr"),
    };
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

    let t_load = std::time::Instant::now();
    let loaded = luz_scene::load_file(&args.scene, &args.define).map_err(|e| e.to_string())?;
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let film = &loaded.sensor.film;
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
    let load_secs = t_load.elapsed().as_secs_f64();

    let cancel = Arc::new(AtomicBool::new(false));
    {
        let c = cancel.clone();
        ctrlc::set_handler(move || {
            if c.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
            eprintln!("\ninterrupted: finishing the current pass and writing what is rendered (Ctrl-C again to quit)");
        })
        .map_err(|e| format!("cannot install the Ctrl-C handler: {e}"))?;
    }

    let pixels = film.crop_width as u64 * film.crop_height as u64;
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else if spp == u32::MAX {
        let b = ProgressBar::new(args.time.map_or(0, |t| t.as_millis() as u64));
        b.set_style(
            ProgressStyle::with_template("{spinner} {elapsed_precise} {msg}").expect("template"),
        );
        b
    } else {
        let b = ProgressBar::new(pixels * spp as u64);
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
    let settings = Settings {
        samples: samples.clone(),
        seed,
        sampler: &loaded.sensor.sampler,
        time_limit: args.time,
        cancel: Some(&cancel),
        progress: Some(&progress),
    };
    let out = render(
        &loaded.scene,
        &*loaded.sensor.camera,
        &*loaded.integrator,
        film,
        &settings,
    );
    bar.finish_and_clear();

    if out.spp == 0 {
        return Err("interrupted before the first pass finished: nothing was written".into());
    }
    let attrs = vec![
        (
            "luz:version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
        ("luz:scene".to_string(), args.scene.display().to_string()),
        ("luz:spp".to_string(), out.spp.to_string()),
        (
            "luz:spp_requested".to_string(),
            if spp == u32::MAX {
                "unbounded".into()
            } else {
                spp.to_string()
            },
        ),
        ("luz:seed".to_string(), seed.to_string()),
        ("luz:interrupted".to_string(), out.interrupted.to_string()),
        (
            "luz:render_seconds".to_string(),
            format!("{:.3}", out.stats.wall.as_secs_f64()),
        ),
    ];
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
        let alpha = film.pixel_format == PixelFormat::Rgba;
        write_exr(&output, &out.image, alpha, film.component_format, &attrs)?;
        write_png(&png, &out.image)?;
    }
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
    println!(
        "{}: {}x{} at {} in {:.2} s (load {:.2} s): {:.2} Msamples/s, {:.2} Mrays/s, {} NaN/Inf samples -> {}{}",
        args.scene.display(),
        film.crop_width,
        film.crop_height,
        what,
        secs,
        load_secs,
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
    for b in &s.first_nonfinite {
        eprintln!(
            "warning: non-finite sample at pixel ({}, {}), sample {}",
            b.x, b.y, b.sample
        );
    }
    if out.interrupted {
        eprintln!(
            "interrupted: wrote {} of {} spp",
            out.spp,
            if spp == u32::MAX {
                "unbounded".into()
            } else {
                spp.to_string()
            }
        );
        return Ok(ExitCode::from(130));
    }
    Ok(ExitCode::SUCCESS)
}

use bsdf_cmd::BsdfArgs;

/// `luz bsdf`: the checks of `luz_validate::bsdf` on one BSDF, as a table and optional plots.
mod bsdf_cmd {
    use glam::Vec3;
    use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, ShadingPoint};
    use luz_validate::bsdf::{Chi2Params, albedo, chi2_test, direction, reciprocity, scan};
    use std::path::{Path, PathBuf};

    #[derive(clap::Args)]
    pub struct BsdfArgs {
        /// The BSDF as XML, e.g. '<bsdf type="diffuse"/>' (or use --file and --id).
        pub xml: Option<String>,
        /// A scene file holding the BSDF (with --id).
        #[arg(long, requires = "id", conflicts_with = "xml")]
        pub file: Option<PathBuf>,
        /// The id of the <bsdf> in --file.
        #[arg(long, requires = "file")]
        pub id: Option<String>,
        /// Override a scene parameter of --file: -D name=value.
        #[arg(short = 'D', value_parser = super::parse_define)]
        pub define: Vec<(String, String)>,
        /// Samples per incidence angle for the albedo.
        #[arg(long, default_value_t = 100_000)]
        pub samples: usize,
        /// Seed of the random streams.
        #[arg(long, default_value_t = 0)]
        pub seed: u64,
        /// Write OUT_PREFIX_lobe.png (f·|cos θo| for --theta) and OUT_PREFIX_albedo.png.
        #[arg(long, value_name = "OUT_PREFIX")]
        pub plot: Option<PathBuf>,
        /// Incidence angle θi of the lobe plot, in degrees from the normal.
        #[arg(long, default_value_t = 45.0)]
        pub theta: f64,
    }

    /// θi of the albedo table.
    const THETAS: &[f64] = &[
        0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 85.0, 89.0, 89.9,
    ];

    pub fn run(args: &BsdfArgs) -> Result<(), String> {
        let bsdf = match (&args.xml, &args.file, &args.id) {
            (Some(xml), None, _) => luz_scene::load_bsdf_str(xml).map_err(|e| e.to_string())?,
            (None, Some(file), Some(id)) => {
                luz_scene::load_bsdf_file(file, id, &args.define).map_err(|e| e.to_string())?
            }
            _ => {
                return Err(
                    "give the BSDF as XML ('<bsdf type=\"…\">…</bsdf>') or as --file SCENE --id NAME"
                        .into(),
                );
            }
        };
        if args.samples < 2 {
            return Err("--samples must be at least 2".into());
        }
        if !(0.0..=180.0).contains(&args.theta) {
            return Err(format!(
                "--theta must be in [0, 180] degrees, got {}",
                args.theta
            ));
        }
        let b = &*bsdf;
        let flags = b.flags();
        println!("flags: {}", flag_names(flags));

        println!(
            "directional albedo ∫ f |cos θo| dωo ({} samples per θi, ± standard error):",
            args.samples
        );
        println!("  θi [°]         R                   G                   B");
        let mut curve = Vec::new();
        for (k, &t) in THETAS.iter().enumerate() {
            let (m, e) = albedo(b, direction(t, 0.0), args.samples, args.seed + k as u64);
            println!(
                "  {t:>5.1}  {:.5} ± {:.5}   {:.5} ± {:.5}   {:.5} ± {:.5}",
                m[0], e[0], m[1], e[1], m[2], e[2]
            );
            curve.push((t, m));
        }

        let r = reciprocity(b, 100_000, args.seed);
        let note = if flags.intersects(BsdfFlags::TRANSMISSION) {
            " (a transmitting model: refraction is not symmetric in f)"
        } else {
            ""
        };
        println!(
            "reciprocity: max relative |f(wi,wo) - f(wo,wi)| = {:.3e} over {} pairs{note}",
            r.worst, r.pairs
        );

        if flags.has_smooth() {
            let mut angles = vec![0.0, 45.0, 80.0, 89.0];
            if flags.intersects(BsdfFlags::TRANSMISSION | BsdfFlags::TWO_SIDED) {
                angles.push(135.0);
            }
            let params = Chi2Params::default();
            for (k, t) in angles.into_iter().enumerate() {
                let c = chi2_test(b, direction(t, 0.4), args.seed + k as u64, &params);
                println!(
                    "chi2: θi = {t:>5.1}°: p = {:.4} (χ² = {:.1}, {} dof, ∫pdf = {:.4}){}",
                    c.p_value,
                    c.statistic,
                    c.dof,
                    c.pdf_integral,
                    c.note.map(|n| format!(": {n}")).unwrap_or_default()
                );
            }
        } else {
            println!("chi2: not applicable (only delta lobes: no density to test)");
        }

        let s = scan(b, 12, args.seed);
        println!(
            "NaN/Inf/negative: {} ({} eval, {} pdf, {} sample) of {} evals and {} samples",
            s.failures(),
            s.bad_eval,
            s.bad_pdf,
            s.bad_sample,
            s.evals,
            s.samples
        );
        for f in &s.first {
            println!("  {f}");
        }

        if let Some(prefix) = &args.plot {
            let lobe = with_suffix(prefix, "_lobe.png");
            let alb = with_suffix(prefix, "_albedo.png");
            plot_lobe(b, args.theta, &lobe)?;
            plot_albedo(&curve, &alb)?;
            println!(
                "wrote {} (f·|cos θo| at θi = {}°, log scale over 4 decades, equal-area disks: upper hemisphere left{}; the cross marks the mirror direction) and {} (albedo vs θi 0–90°, grid every 10° and 0.1, the line at 1 darker)",
                lobe.display(),
                args.theta,
                if flags.intersects(BsdfFlags::TRANSMISSION | BsdfFlags::TWO_SIDED) {
                    ", lower right"
                } else {
                    ""
                },
                alb.display()
            );
        }
        Ok(())
    }

    fn flag_names(f: BsdfFlags) -> String {
        let names = [
            (BsdfFlags::NULL, "null"),
            (BsdfFlags::DIFFUSE_REFLECTION, "diffuse-reflection"),
            (BsdfFlags::DIFFUSE_TRANSMISSION, "diffuse-transmission"),
            (BsdfFlags::GLOSSY_REFLECTION, "glossy-reflection"),
            (BsdfFlags::GLOSSY_TRANSMISSION, "glossy-transmission"),
            (BsdfFlags::DELTA_REFLECTION, "delta-reflection"),
            (BsdfFlags::DELTA_TRANSMISSION, "delta-transmission"),
            (BsdfFlags::TWO_SIDED, "two-sided"),
        ];
        let v: Vec<&str> = names
            .iter()
            .filter(|(b, _)| f.intersects(*b))
            .map(|(_, n)| *n)
            .collect();
        if v.is_empty() {
            "none".into()
        } else {
            v.join(", ")
        }
    }

    fn with_suffix(prefix: &Path, suffix: &str) -> PathBuf {
        let mut s = prefix.as_os_str().to_owned();
        s.push(suffix);
        PathBuf::from(s)
    }

    fn save(img: &image::RgbImage, path: &Path) -> Result<(), String> {
        img.save(path)
            .map_err(|e| format!("cannot write '{}': {e}", path.display()))
    }

    /// A perceptually ordered dark-to-bright ramp (black, purple, orange, yellow-white).
    fn ramp(t: f64) -> [u8; 3] {
        const STOPS: [[f64; 3]; 5] = [
            [0.0, 0.0, 0.02],
            [0.34, 0.06, 0.43],
            [0.73, 0.21, 0.33],
            [0.98, 0.55, 0.04],
            [0.99, 1.0, 0.64],
        ];
        let x = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
        let i = (x as usize).min(STOPS.len() - 2);
        let f = x - i as f64;
        std::array::from_fn(|c| {
            ((STOPS[i][c] * (1.0 - f) + STOPS[i + 1][c] * f) * 255.0).round() as u8
        })
    }

    /// f·|cos θo| (luminance) over one or two equal-area hemisphere disks (r² = 1 − |cos θ|).
    fn plot_lobe(b: &dyn Bsdf, theta: f64, path: &Path) -> Result<(), String> {
        const S: u32 = 256;
        let ctx = BsdfContext::default();
        let sp = ShadingPoint::default();
        let wi = direction(theta, 0.0);
        let two = b
            .flags()
            .intersects(BsdfFlags::TRANSMISSION | BsdfFlags::TWO_SIDED);
        let sides: &[f32] = if two { &[1.0, -1.0] } else { &[1.0] };
        let w = S * sides.len() as u32;
        let dir = |side: f32, px: u32, py: u32| -> Option<Vec3> {
            let x = (px as f32 + 0.5) / S as f32 * 2.0 - 1.0;
            let y = 1.0 - (py as f32 + 0.5) / S as f32 * 2.0;
            let r2 = x * x + y * y;
            if r2 >= 1.0 {
                return None;
            }
            let c = 1.0 - r2;
            let s = (2.0 - r2).max(0.0).sqrt();
            Some(Vec3::new(x * s, y * s, side * c).normalize())
        };
        let mut values = vec![None; (w * S) as usize];
        let mut vmax = 0.0f64;
        for (k, &side) in sides.iter().enumerate() {
            for py in 0..S {
                for px in 0..S {
                    if let Some(wo) = dir(side, px, py) {
                        let f = b.eval(&ctx, &sp, wi, wo);
                        let v = luz_core::luminance(f) as f64 * wo.z.abs() as f64;
                        let v = if v.is_finite() { v.max(0.0) } else { 0.0 };
                        vmax = vmax.max(v);
                        values[(py * w + k as u32 * S + px) as usize] = Some(v);
                    }
                }
            }
        }
        let mut img = image::RgbImage::new(w, S);
        for (i, v) in values.iter().enumerate() {
            let px = match v {
                None => [48, 48, 48],
                Some(v) if *v <= 0.0 || vmax <= 0.0 => [0, 0, 0],
                Some(v) => ramp(1.0 + (v / vmax).log10() / 4.0),
            };
            img.put_pixel(i as u32 % w, i as u32 / w, image::Rgb(px));
        }
        // The mirror direction, where a specular lobe peaks.
        let m = Vec3::new(-wi.x, -wi.y, wi.z);
        let k = if m.z >= 0.0 {
            0
        } else {
            1.min(sides.len() - 1)
        };
        let r = (1.0 - m.z.abs()).max(0.0).sqrt();
        let hor = (m.x * m.x + m.y * m.y).sqrt();
        let (ux, uy) = if hor > 1e-6 {
            (m.x / hor * r, m.y / hor * r)
        } else {
            (0.0, 0.0)
        };
        let cx = ((ux + 1.0) * 0.5 * S as f32) as i64 + (k as u32 * S) as i64;
        let cy = ((1.0 - uy) * 0.5 * S as f32) as i64;
        for d in -6i64..=6 {
            for (x, y) in [(cx + d, cy), (cx, cy + d)] {
                if x >= 0 && y >= 0 && (x as u32) < w && (y as u32) < S {
                    img.put_pixel(x as u32, y as u32, image::Rgb([255, 255, 255]));
                }
            }
        }
        save(&img, path)
    }

    fn put(img: &mut image::RgbImage, x: f64, y: f64, c: [u8; 3]) {
        let (x, y) = (x.round() as i64, y.round() as i64);
        if x >= 0 && y >= 0 && (x as u32) < img.width() && (y as u32) < img.height() {
            img.put_pixel(x as u32, y as u32, image::Rgb(c));
        }
    }

    fn line(img: &mut image::RgbImage, a: (f64, f64), b: (f64, f64), c: [u8; 3]) {
        let n = ((b.0 - a.0).abs().max((b.1 - a.1).abs()) * 2.0)
            .ceil()
            .max(1.0) as usize;
        for i in 0..=n {
            let f = i as f64 / n as f64;
            put(img, a.0 + (b.0 - a.0) * f, a.1 + (b.1 - a.1) * f, c);
        }
    }

    /// Albedo per channel against θi, drawn with the `image` crate (no fonts: the axes are
    /// described on stdout).
    fn plot_albedo(curve: &[(f64, [f64; 3])], path: &Path) -> Result<(), String> {
        let (w, h, margin) = (600u32, 400u32, 30u32);
        let ymax = curve
            .iter()
            .flat_map(|(_, m)| m.iter().copied())
            .filter(|v| v.is_finite())
            .fold(1.2f64, |a, v| a.max(v * 1.1));
        let mut img = image::RgbImage::from_pixel(w, h, image::Rgb([255, 255, 255]));
        let (pw, ph) = ((w - 2 * margin) as f64, (h - 2 * margin) as f64);
        let to_px = |t: f64, a: f64| -> (f64, f64) {
            (
                margin as f64 + t / 90.0 * pw,
                (h - margin) as f64 - (a / ymax).clamp(0.0, 1.0) * ph,
            )
        };
        for t in (0..=9).map(|k| k as f64 * 10.0) {
            line(&mut img, to_px(t, 0.0), to_px(t, ymax), [220, 220, 220]);
        }
        let mut a = 0.0;
        while a <= ymax + 1e-9 {
            line(&mut img, to_px(0.0, a), to_px(90.0, a), [220, 220, 220]);
            a += 0.1;
        }
        line(&mut img, to_px(0.0, 1.0), to_px(90.0, 1.0), [90, 90, 90]);
        line(&mut img, to_px(0.0, 0.0), to_px(90.0, 0.0), [0, 0, 0]);
        line(&mut img, to_px(0.0, 0.0), to_px(0.0, ymax), [0, 0, 0]);
        let colours = [[220, 30, 30], [20, 160, 40], [30, 60, 220]];
        for c in 0..3 {
            for pair in curve.windows(2) {
                let (p, q) = (
                    to_px(pair[0].0, pair[0].1[c]),
                    to_px(pair[1].0, pair[1].1[c]),
                );
                line(&mut img, p, q, colours[c]);
            }
            for (t, m) in curve {
                let (x, y) = to_px(*t, m[c]);
                for dx in -2..=2 {
                    for dy in -2..=2 {
                        put(&mut img, x + dx as f64, y + dy as f64, colours[c]);
                    }
                }
            }
        }
        save(&img, path)
    }
}
