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
//! A **stratified** sampler (`stratified`, `multijitter`, `orthogonal`, `ldsampler`) is the
//! exception: its sets are built over the spp a render asks for, and a union of the increments'
//! small sets (1, 1, 2, 4, …) is stratified far worse than one set of `spp_k`. So with such a
//! sampler every step is a **fresh render** of `spp_k` samples (seed + k), timed on its own:
//! the error and time a user gets by asking for `spp_k`, as Mitsuba re-rounds its sampler to
//! the spp of each render. The schedule then costs about twice its last step.
//!
//! With `--time`, the schedule stops before the first step that, at the seconds per sample
//! measured so far, would end past the budget, so the run stays within it up to timing noise.
//!
//! For every snapshot one CSV row `seconds,spp,relMSE,RMSE` is written (relMSE as
//! [`luz_validate::rel_mse`]: mean over pixels and RGB of (x − r)² / (r² + 10⁻²); RMSE: the
//! plain root mean squared difference over pixels and RGB), and a log–log plot of relMSE against
//! seconds goes to a PNG next to the CSV ([`crate::plot::convergence`]): titled with the scene and
//! reference names, axis titles with units, decade grid, the measured curve in blue with each
//! point's spp, and a grey line of slope −1 through the first point (what an unbiased Monte Carlo
//! estimator at constant cost per sample follows), with a legend.

use luz_render::image_io::{Image, Transaction, check_writable, read_exr, refuse_overwriting};
use luz_render::renderer::{Settings, render};
use luz_render::samples::Samples;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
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
    /// Worker threads (default: all cores; more than the machine runs at once are capped).
    #[arg(long, value_parser = crate::parse_threads)]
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
    crate::thread_pool(args.threads)?;
    crate::check_scene_file(&args.scene)?;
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
    let outputs = [csv.clone(), png.clone()];
    let mut inputs = crate::scene_inputs(&args.scene);
    inputs.push(args.reference.clone());
    refuse_overwriting(&outputs, &inputs)?;
    check_writable(&outputs)?;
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

    let fresh = loaded.sensor.sampler.kind != luz_core::rng::Stratification::Independent;
    let mut rows = Vec::new();
    let mut acc: Option<Image> = None;
    let (mut seconds, mut done, mut nonfinite) = (0.0f64, 0u32, 0u64);
    // Wall time and samples of all steps so far (differs from `seconds`, `done` when fresh).
    let (mut spent, mut rendered) = (0.0f64, 0u64);
    for (k, &target) in schedule(args.spp_max).iter().enumerate() {
        // Samples this step renders, and the time the schedule will have spent after it.
        let new = if fresh { target } else { target - done };
        if let Some(budget) = args.time
            && done > 0
            && spent + spent / rendered as f64 * new as f64 > budget.as_secs_f64()
        {
            break;
        }
        let settings = Settings {
            samples: Samples::first(new),
            seed: args.seed.wrapping_add(k as u64),
            sampler: &loaded.sensor.sampler,
            time_limit: None,
            cancel: None,
            progress: None,
            lanes: luz_render::renderer::lanes_default(),
        };
        let out = render(
            &loaded.scene,
            &*loaded.sensor.camera,
            &*loaded.integrator,
            film,
            &settings,
        );
        let wall = out.stats.wall.as_secs_f64();
        spent += wall;
        rendered += new as u64;
        seconds = if fresh { wall } else { seconds + wall };
        nonfinite += out.stats.nonfinite;
        let w_new = new as f64 / target as f64;
        acc = Some(match acc {
            Some(mut a) if !fresh => {
                for (x, y) in a.data.iter_mut().zip(&out.image.data) {
                    *x = ((1.0 - w_new) * *x as f64 + w_new * *y as f64) as f32;
                }
                a
            }
            _ => out.image,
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
            crate::say!(
                "{:>7} spp  {:>9.3} s  relMSE {:.4e}  RMSE {:.4e}",
                row.spp,
                row.seconds,
                row.rel_mse,
                row.rmse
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

    let points: Vec<crate::plot::ConvergencePoint> = rows
        .iter()
        .map(|r| crate::plot::ConvergencePoint {
            seconds: r.seconds,
            spp: r.spp,
            rel_mse: r.rel_mse,
        })
        .collect();
    let name = |p: &Path| {
        p.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let title = format!(
        "Convergence of {} against {}",
        name(&args.scene),
        name(&args.reference)
    );
    let plot = crate::plot::convergence(&points, &title)?.0;
    let mut files = Transaction::new();
    files.stage(&csv, |tmp| {
        std::fs::write(tmp, text.as_bytes()).map_err(|e| e.to_string())
    })?;
    files.stage(&png, |tmp| plot.encode(tmp))?;
    files.commit()?;
    if !args.quiet {
        crate::say!(
            "{}: {} steps to {} spp{} in {:.2} s, {} NaN/Inf samples -> {}, {}",
            args.scene.display(),
            rows.len(),
            done,
            if fresh {
                " (a fresh render per step: stratified sampler)"
            } else {
                ""
            },
            spent,
            nonfinite,
            csv.display(),
            png.display()
        );
    }
    Ok(ExitCode::SUCCESS)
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
}
