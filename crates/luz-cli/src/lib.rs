//! `luz`, the command-line renderer, as a library: the argument parser ([`parse_args`], for the
//! binary, the tests and a fuzz target) and the commands ([`run`]).
//!
//! Hostile use is expected (farms, files luz did not write): every command ends with a correct
//! image or a clear error, in bounded time, and never destroys a file. Outputs that are inputs
//! are refused, files are written all or none (`luz_render::image_io::Transaction`), a time
//! budget or a signal (Ctrl-C, SIGTERM, SIGHUP) stops a render within a sample and keeps its
//! finished passes, and non-finite pixels are an error.

/// `println!` that ignores a closed or full stdout (`luz … | head -1`): a report line is not
/// worth a panic after the files are written.
#[macro_export]
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

/// `eprintln!` that ignores a closed stderr.
#[macro_export]
macro_rules! tell {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

use clap::{Parser, Subcommand};
use std::ffi::OsString;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

pub mod bsdf;
pub mod converge;
pub mod merge;
pub mod plot;
pub mod render;

#[derive(Parser, Debug)]
#[command(
    name = "luz",
    version,
    about = "A physically based path tracer for Mitsuba 3 scenes"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// A `luz` command with its arguments, as parsed by [`parse_args`].
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render a scene to a linear EXR, with an sRGB PNG preview beside it.
    Render(render::RenderArgs),
    /// Check one BSDF: albedo vs θi, reciprocity, χ² p-values, NaN/Inf count (and PNG plots).
    Bsdf(bsdf::BsdfArgs),
    /// Render at 1, 2, 4, … spp against a reference: CSV of seconds, spp, relMSE, RMSE and a plot.
    Converge(converge::ConvergeArgs),
    /// Sum part files (`luz render --part`/`--samples`) into the image of all their samples.
    Merge(merge::MergeArgs),
}

/// Parses a command line (the program name first, as `std::env::args_os()` gives it). Never
/// panics: anything clap or luz's value parsers refuse (and `--help`, `--version`) is an
/// `Err`, whose `exit()` prints it as clap does.
pub fn parse_args<I, T>(args: I) -> Result<Command, clap::Error>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    Cli::try_parse_from(args).map(|c| c.command)
}

/// Runs a parsed command: its exit code, with any error printed as `error: …`.
pub fn run(command: &Command) -> ExitCode {
    let result = match command {
        Command::Render(args) => render::run(args),
        Command::Bsdf(args) => bsdf::run(args),
        Command::Converge(args) => converge::run(args),
        Command::Merge(args) => merge::run(args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            crate::tell!("error: {e}");
            ExitCode::from(1)
        }
    }
}

/// `-D name=value`.
pub fn parse_define(s: &str) -> Result<(String, String), String> {
    match s.split_once('=') {
        Some((k, v)) if !k.is_empty() => Ok((k.to_string(), v.to_string())),
        _ => Err(format!("expected name=value, got '{s}'")),
    }
}

/// A time budget: a positive number with an optional unit ms, s (the default), m/min or h, e.g.
/// `30s`, `2m`, `500ms`, `1.5h`, `1e3s`.
pub fn parse_duration(s: &str) -> Result<Duration, String> {
    let t = s.trim();
    // The unit is a suffix (not the first letter: `1e3s` is a number in seconds).
    let (num, scale) = [
        ("ms", 1e-3),
        ("min", 60.0),
        ("s", 1.0),
        ("m", 60.0),
        ("h", 3600.0),
    ]
    .iter()
    .find_map(|&(u, k)| t.strip_suffix(u).map(|n| (n, k)))
    .unwrap_or((t, 1.0));
    let v: f64 = num.trim().parse().map_err(|_| {
        // A number followed by letters that are not a unit.
        let unit = t.trim_start_matches(|c: char| !c.is_ascii_alphabetic() || c == 'e');
        let number = &t[..t.len() - unit.len()];
        if !unit.is_empty() && number.trim().parse::<f64>().is_ok() {
            format!("unknown time unit '{unit}' in '{s}'; use ms, s, m, min or h")
        } else {
            format!("'{s}' is not a duration like 30s, 2m, 500ms or 1.5h (units: ms, s, m, min, h)")
        }
    })?;
    let secs = v * scale;
    if !(secs > 0.0) {
        return Err(format!("the time budget must be positive, got '{s}'"));
    }
    let d = Duration::try_from_secs_f64(secs).map_err(|_| {
        format!(
            "the time budget '{s}' is too long: at most {:.3e} s",
            Duration::MAX.as_secs_f64()
        )
    })?;
    if d.is_zero() {
        return Err(format!(
            "the time budget '{s}' is shorter than a nanosecond"
        ));
    }
    Ok(d)
}

/// `--spp`: samples per pixel, from 1 to 2³² − 2 (2³² − 1 stands for "unbounded" in the
/// renderer's sample ranges).
pub fn parse_spp(s: &str) -> Result<u32, String> {
    match s.trim().parse::<u32>() {
        Ok(0) => Err("--spp must be at least 1".into()),
        Ok(u32::MAX) => Err(format!("--spp must be at most {}", u32::MAX - 1)),
        Ok(n) => Ok(n),
        Err(_) => Err(format!(
            "'{s}' is not a number of samples per pixel (a whole number from 1 to {})",
            u32::MAX - 1
        )),
    }
}

/// `--threads`: a number of worker threads, at least 1.
pub fn parse_threads(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(0) => Err("--threads must be at least 1".into()),
        Ok(n) => Ok(n),
        Err(_) => Err(format!(
            "'{s}' is not a number of threads (a whole number from 1)"
        )),
    }
}

/// Sets up rayon's pool for `--threads`: more threads than the machine runs at once (its
/// parallelism as the OS and cgroup quota report it) only add start-up and scheduling cost
/// (10 000 threads turned a 0.07 s render into 45 s), so they are capped with a warning.
pub fn thread_pool(threads: Option<usize>) -> Result<(), String> {
    let Some(n) = threads else {
        return Ok(());
    };
    let available = std::thread::available_parallelism().map_or(1, |a| a.get());
    let n = if n > available {
        crate::tell!(
            "warning: --threads {n} is more than the {available} threads this machine runs at once; using {available}"
        );
        available
    } else {
        n
    };
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build_global()
        .map_err(|e| format!("cannot start {n} worker threads: {e}"))
}

/// Installs the handler of SIGINT (Ctrl-C), SIGTERM and SIGHUP (SIGTERM is what Slurm and
/// Kubernetes send at a time limit or a preemption): the first raises the returned flag, on
/// which a render stops within a sample and writes the passes it finished; a second removes the
/// temporary files of any write in progress (waiting for a rename of files that belong
/// together to finish) and exits with 130.
pub fn stop_on_signals() -> Result<Arc<AtomicBool>, String> {
    let cancel = Arc::new(AtomicBool::new(false));
    let c = cancel.clone();
    ctrlc::set_handler(move || {
        if c.swap(true, Ordering::SeqCst) {
            luz_render::image_io::remove_temporary_files();
            std::process::exit(130);
        }
        crate::tell!(
            "\nstopping: writing the passes finished so far (signal again to quit without writing)"
        );
    })
    .map_err(|e| format!("cannot install the signal handler: {e}"))?;
    Ok(cancel)
}

/// The workspace is compiled for x86-64-v3 (`.cargo/config.toml`); say so instead of dying of an
/// illegal instruction on an older CPU.
#[inline(never)]
pub fn check_cpu() -> Result<(), String> {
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

/// The scene file of a command: it must be a regular file (a directory is an error, and a FIFO
/// or `/dev/zero` would be read for ever).
pub fn check_scene_file(scene: &std::path::Path) -> Result<(), String> {
    let name = scene.display();
    match std::fs::metadata(scene) {
        Ok(m) if m.is_file() => Ok(()),
        Ok(m) if m.is_dir() => Err(format!("'{name}' is a directory, not a scene file")),
        Ok(_) => Err(format!(
            "'{name}' is not a regular file (a device, FIFO or socket): give a Mitsuba XML scene file"
        )),
        Err(e) => Err(format!("cannot read scene file '{name}': {e}")),
    }
}

/// The files a render of `scene` reads: the scene and what it references (meshes, images,
/// spectra, includes), for `luz_render::image_io::refuse_overwriting`. A scene the reference
/// scan cannot read lists itself only (the loader then reports what is wrong with it).
pub fn scene_inputs(scene: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut v = vec![scene.to_path_buf()];
    v.extend(luz_validate::scene_files_used(scene).unwrap_or_default());
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations() {
        assert_eq!(parse_duration("30s"), Ok(Duration::from_secs(30)));
        assert_eq!(parse_duration("2m"), Ok(Duration::from_secs(120)));
        assert_eq!(parse_duration("2min"), Ok(Duration::from_secs(120)));
        assert_eq!(parse_duration("500ms"), Ok(Duration::from_millis(500)));
        assert_eq!(parse_duration("1.5h"), Ok(Duration::from_secs(5400)));
        assert_eq!(parse_duration("1e3s"), Ok(Duration::from_secs(1000)));
        assert_eq!(parse_duration(" 7 "), Ok(Duration::from_secs(7)));
        for (bad, why) in [
            ("-1s", "positive"),
            ("0s", "positive"),
            ("nan", "positive"),
            ("1e30s", "too long"),
            ("1e400s", "too long"),
            ("inf", "too long"),
            ("1e-12s", "nanosecond"),
            ("", "not a duration"),
            ("s", "not a duration"),
            ("1x", "unknown time unit 'x'"),
            ("5 days", "unknown time unit 'days'"),
            ("1e3e", "not a duration"),
        ] {
            let e = parse_duration(bad).unwrap_err();
            assert!(e.contains(why), "'{bad}': {e}");
        }
    }

    #[test]
    fn defines_and_threads() {
        assert_eq!(parse_define("a=b=c"), Ok(("a".into(), "b=c".into())));
        assert_eq!(parse_define("a="), Ok(("a".into(), String::new())));
        assert!(parse_define("a").is_err() && parse_define("=x").is_err());
        assert_eq!(parse_spp("4"), Ok(4));
        assert!(parse_spp("0").unwrap_err().contains("at least 1"));
        assert!(parse_spp("4294967295").unwrap_err().contains("at most"));
        assert!(parse_spp("4294967296").is_err() && parse_spp("-1").is_err());
        assert_eq!(parse_threads("3"), Ok(3));
        assert!(parse_threads("0").unwrap_err().contains("at least 1"));
        assert!(parse_threads("1e9").is_err() && parse_threads("-2").is_err());
    }
}
