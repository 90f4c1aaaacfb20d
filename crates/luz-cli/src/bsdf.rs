//! `luz bsdf`: the checks of `luz_validate::bsdf` on one BSDF, as a table and optional plots;
//! the exit code is non-zero when a check fails.

use luz_core::bsdf::BsdfFlags;
use luz_validate::bsdf::Report;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The χ² tests of one run are held at α = 0.01 together (Bonferroni: each at 0.01 / their
/// number), as `tests/bsdf_registry.rs` holds the registry's.
const ALPHA: f64 = 0.01;
/// ∫pdf over the sphere may exceed 1 by the quadrature's error only (the registry test's bound).
const PDF_INTEGRAL_TOL: f64 = 1e-3;
/// Largest relative asymmetry |f(wi,wo) − f(wo,wi)| / max accepted for a reflection model
/// (f32 rounding; the registry test's bound for models that claim reciprocity).
const RECIPROCITY_TOL: f64 = 1e-4;

#[derive(clap::Args, Debug)]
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
    #[arg(short = 'D', value_parser = crate::parse_define)]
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

pub fn run(args: &BsdfArgs) -> Result<ExitCode, String> {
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
    crate::say!("flags: {}", flag_names(flags));

    crate::say!(
        "directional albedo ∫ f |cos θo| dωo ({} samples per θi, ± standard error):",
        args.samples
    );
    crate::say!("  θi [°]         R                   G                   B");
    let mut curve = Vec::new();
    for &(t, m, e) in &report.albedo {
        crate::say!(
            "  {t:>5.1}  {:.5} ± {:.5}   {:.5} ± {:.5}   {:.5} ± {:.5}",
            m[0],
            e[0],
            m[1],
            e[1],
            m[2],
            e[2]
        );
        curve.push((t, m, e));
    }

    let r = &report.reciprocity;
    let note = if flags.intersects(BsdfFlags::TRANSMISSION) {
        " (a transmitting model: refraction is not symmetric in f)"
    } else {
        ""
    };
    crate::say!(
        "reciprocity: max relative |f(wi,wo) - f(wo,wi)| = {:.3e} over {} pairs{note}",
        r.worst,
        r.pairs
    );

    if report.chi2.is_empty() {
        crate::say!("chi2: not applicable (only delta lobes: no density to test)");
    }
    for (t, c) in &report.chi2 {
        crate::say!(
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
    crate::say!(
        "NaN/Inf/negative: {} ({} eval, {} pdf, {} sample) of {} evals and {} samples",
        s.failures(),
        s.bad_eval,
        s.bad_pdf,
        s.bad_sample,
        s.evals,
        s.samples
    );
    for f in &s.first {
        crate::say!("  {f}");
    }

    if let Some(prefix) = &args.plot {
        let lobe = with_suffix(prefix, "_lobe.png");
        let alb = with_suffix(prefix, "_albedo.png");
        let outputs = [lobe.clone(), alb.clone()];
        if let Some(file) = &args.file {
            luz_render::image_io::refuse_overwriting(&outputs, &crate::scene_inputs(file))?;
        }
        let label = match (&args.xml, &args.file, &args.id) {
            (Some(xml), _, _) => xml.clone(),
            (_, Some(file), Some(id)) => format!("<bsdf id=\"{id}\"> of {}", file.display()),
            _ => String::new(),
        };
        let lobe_plot = crate::plot::lobe(b, args.theta, &label)?;
        let albedo_plot = crate::plot::albedo(&curve, &label)?;
        let mut files = luz_render::image_io::Transaction::new();
        files.stage(&lobe, |tmp| lobe_plot.encode(tmp))?;
        files.stage(&alb, |tmp| albedo_plot.encode(tmp))?;
        files.commit()?;
        crate::say!(
            "wrote {} (f·|cos θo| at θi = {}°) and {} (albedo vs θi)",
            lobe.display(),
            args.theta,
            alb.display()
        );
    }
    let failed = failures(&report);
    if failed.is_empty() {
        crate::say!("all checks passed");
        return Ok(ExitCode::SUCCESS);
    }
    Err(format!(
        "{} check{} failed:\n  {}",
        failed.len(),
        if failed.len() == 1 { "" } else { "s" },
        failed.join("\n  ")
    ))
}

/// The checks of `report` that failed, one line each: χ² (p below α over the angles tested, or
/// NaN), ∫pdf above 1 (or NaN), non-finite or negative values, reciprocity of a reflection
/// model, a non-finite albedo.
pub fn failures(report: &Report) -> Vec<String> {
    let mut out = Vec::new();
    let level = ALPHA / report.chi2.len().max(1) as f64;
    for (t, c) in &report.chi2 {
        if !(c.p_value >= level) {
            out.push(format!(
                "chi2 at θi = {t}°: p = {:.3e} < {level:.4} (α = {ALPHA} over {} angles): the \
                 sampled directions do not follow pdf(){}",
                c.p_value,
                report.chi2.len(),
                c.note
                    .as_ref()
                    .map(|n| format!(" ({n})"))
                    .unwrap_or_default()
            ));
        }
        if !(c.pdf_integral <= 1.0 + PDF_INTEGRAL_TOL) {
            out.push(format!(
                "∫pdf at θi = {t}°: {:.4} > 1 + {PDF_INTEGRAL_TOL}: pdf() is not a density",
                c.pdf_integral
            ));
        }
    }
    let s = &report.scan;
    if s.failures() > 0 {
        out.push(format!(
            "NaN/Inf/negative: {} values ({} eval, {} pdf, {} sample)",
            s.failures(),
            s.bad_eval,
            s.bad_pdf,
            s.bad_sample
        ));
    }
    let r = &report.reciprocity;
    if !report.flags.intersects(BsdfFlags::TRANSMISSION)
        && r.pairs > 0
        && !(r.worst <= RECIPROCITY_TOL)
    {
        out.push(format!(
            "reciprocity: relative asymmetry {:.3e} > {RECIPROCITY_TOL} at {} (models that are not \
             reciprocal by design, e.g. normalmap, fail this check)",
            r.worst, r.worst_case
        ));
    }
    if let Some((t, _, _)) = report
        .albedo
        .iter()
        .find(|(_, m, e)| !m.iter().chain(e).all(|v| v.is_finite()))
    {
        out.push(format!("albedo at θi = {t}°: not finite"));
    }
    out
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
