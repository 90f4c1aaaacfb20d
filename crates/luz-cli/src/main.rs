//! `luz`: renders Mitsuba 3 XML scenes to EXR.

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use luz_render::film::PixelFormat;
use luz_render::image_io::{write_exr, write_png};
use luz_render::renderer::{Settings, render};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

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

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Render(args) => match run_render(&args) {
            Ok(code) => code,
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
    let output = match &args.output {
        Some(o) => o.clone(),
        None => args.scene.with_extension("exr"),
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
    let spp = args.spp.unwrap_or(if args.time.is_some() {
        u32::MAX
    } else {
        loaded.sensor.sampler.sample_count
    });
    if spp == 0 {
        return Err("--spp must be at least 1".into());
    }
    let seed = args.seed.unwrap_or(loaded.sensor.sampler.seed);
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
        spp,
        seed,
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
    let alpha = film.pixel_format == PixelFormat::Rgba;
    write_exr(&output, &out.image, alpha, film.component_format, &attrs)?;
    write_png(&png, &out.image)?;

    let s = &out.stats;
    let secs = s.wall.as_secs_f64().max(1e-9);
    println!(
        "{}: {}x{} at {} spp in {:.2} s (load {:.2} s): {:.2} Msamples/s, {:.2} Mrays/s, {} NaN/Inf samples -> {}, {}",
        args.scene.display(),
        film.crop_width,
        film.crop_height,
        out.spp,
        secs,
        load_secs,
        s.samples as f64 / secs * 1e-6,
        s.rays as f64 / secs * 1e-6,
        s.nonfinite,
        output.display(),
        png.display()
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
