//! `luz`: renders Mitsuba 3 XML scenes to EXR.

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use luz_render::film::PixelFormat;
use luz_render::image_io::{write_exr, write_png};
use luz_render::samples::Samples;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

mod converge;
mod merge;
mod plot;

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
        return Err(
            "this build of luz needs a CPU with AVX2 and FMA (x86-64-v3); rebuild \
                    without `-C target-cpu=x86-64-v3` in .cargo/config.toml for older CPUs"
                .into(),
        );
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
    settings.samples = samples.clone();
    settings.seed = seed;
    settings.cancel = Some(&cancel);
    settings.progress = Some(&progress);
    let out = loaded.render(&settings);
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
    use luz_core::bsdf::BsdfFlags;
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
        let report = luz_validate::bsdf::report(b, args.samples, args.seed);
        let flags = report.flags;
        println!("flags: {}", flag_names(flags));

        println!(
            "directional albedo ∫ f |cos θo| dωo ({} samples per θi, ± standard error):",
            args.samples
        );
        println!("  θi [°]         R                   G                   B");
        let mut curve = Vec::new();
        for &(t, m, e) in &report.albedo {
            println!(
                "  {t:>5.1}  {:.5} ± {:.5}   {:.5} ± {:.5}   {:.5} ± {:.5}",
                m[0], e[0], m[1], e[1], m[2], e[2]
            );
            curve.push((t, m, e));
        }

        let r = &report.reciprocity;
        let note = if flags.intersects(BsdfFlags::TRANSMISSION) {
            " (a transmitting model: refraction is not symmetric in f)"
        } else {
            ""
        };
        println!(
            "reciprocity: max relative |f(wi,wo) - f(wo,wi)| = {:.3e} over {} pairs{note}",
            r.worst, r.pairs
        );

        if report.chi2.is_empty() {
            println!("chi2: not applicable (only delta lobes: no density to test)");
        }
        for (t, c) in &report.chi2 {
            println!(
                "chi2: θi = {t:>5.1}°: p = {:.4} (χ² = {:.1}, {} dof, ∫pdf = {:.4}){}",
                c.p_value,
                c.statistic,
                c.dof,
                c.pdf_integral,
                c.note
                    .as_ref()
                    .map(|n| format!(": {n}"))
                    .unwrap_or_default()
            );
        }

        let s = &report.scan;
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
            let label = match (&args.xml, &args.file, &args.id) {
                (Some(xml), _, _) => xml.clone(),
                (_, Some(file), Some(id)) => format!("<bsdf id=\"{id}\"> of {}", file.display()),
                _ => String::new(),
            };
            crate::plot::lobe(b, args.theta, &label)?.save(&lobe)?;
            crate::plot::albedo(&curve, &label)?.save(&alb)?;
            println!(
                "wrote {} (f·|cos θo| at θi = {}°) and {} (albedo vs θi)",
                lobe.display(),
                args.theta,
                alb.display()
            );
        }
        Ok(())
    }

    fn flag_names(f: BsdfFlags) -> String {
        let v = luz_validate::bsdf::flag_names(f);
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
}
