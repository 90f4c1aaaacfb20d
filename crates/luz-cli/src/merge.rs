//! `luz merge`: sums part files into the image of all their samples (see `luz_render::part`).

use luz_render::image_io::{
    Transaction, check_writable, encode_exr, encode_png, nonfinite_pixels, refuse_overwriting,
};
use luz_render::part::{merge, write_part};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// Part files written by `luz render --part K/N` or `--samples A..B` (or `luz merge --raw`),
    /// in any order.
    #[arg(required = true, value_name = "PARTS")]
    pub parts: Vec<PathBuf>,
    /// The output EXR (a PNG preview is written beside it, except with --raw).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Write the image of the samples present when some are missing (the header says which).
    #[arg(long)]
    pub partial: bool,
    /// Write the summed part (Σw·L and Σw) instead of the image: a part that can be merged
    /// again, and so may hold some of the samples only.
    #[arg(long)]
    pub raw: bool,
}

pub fn run(args: &MergeArgs) -> Result<ExitCode, String> {
    if args
        .output
        .extension()
        .is_none_or(|e| !e.eq_ignore_ascii_case("exr"))
    {
        return Err(format!(
            "the output '{}' must end in .exr",
            args.output.display()
        ));
    }
    let png = args.output.with_extension("png");
    let outputs = if args.raw {
        vec![args.output.clone()]
    } else {
        vec![args.output.clone(), png.clone()]
    };
    refuse_overwriting(&outputs, &args.parts)?;
    check_writable(&outputs)?;
    // A raw merge is itself a part: it may hold some of the samples only.
    let m = merge(&args.parts, args.partial || args.raw)?;
    let info = &m.info;
    let spp = info.samples.count();
    let total = info
        .total
        .map_or("an unbounded render".to_string(), |t| t.to_string());
    let mut bad_pixels = None;
    if args.raw {
        write_part(&args.output, info, &m.film)?;
    } else {
        let mut attrs = vec![
            ("luz:version", info.version.clone()),
            ("luz:scene", info.scene.clone()),
            ("luz:scene_hash", info.scene_hash.clone()),
            ("luz:defines", info.defines.clone()),
            ("luz:seed", info.seed.to_string()),
            ("luz:spp", spp.to_string()),
            (
                "luz:spp_total",
                info.total.map_or("unbounded".into(), |t| t.to_string()),
            ),
            ("luz:samples", info.samples.to_string()),
            ("luz:parts_merged", m.files.to_string()),
            ("luz:render_seconds", format!("{:.3}", info.seconds)),
            ("luz:nonfinite", info.nonfinite.to_string()),
            ("luz:interrupted", info.interrupted.to_string()),
        ];
        if !m.missing.is_empty() {
            attrs.push(("luz:missing", m.missing.to_string()));
        }
        if !m.missing_parts.is_empty() {
            let n = info.parts.as_ref().map_or(0, |p| p.1);
            let ks: Vec<String> = m.missing_parts.iter().map(|k| format!("{k}/{n}")).collect();
            attrs.push(("luz:missing_parts", ks.join(",")));
        }
        let attrs: Vec<(String, String)> =
            attrs.into_iter().map(|(k, v)| (k.to_string(), v)).collect();
        let image = m.film.develop();
        let (bad, first) = nonfinite_pixels(&image, info.alpha, info.component_format);
        let mut attrs = attrs;
        attrs.push(("luz:nonfinite_pixels".into(), bad.to_string()));
        let mut files = Transaction::new();
        files.stage(&args.output, |tmp| {
            encode_exr(tmp, &image, info.alpha, info.component_format, &attrs)
        })?;
        files.stage(&png, |tmp| encode_png(tmp, &image))?;
        files.commit()?;
        bad_pixels = Some((bad, first, image.width as u64 * image.height as u64));
    }
    crate::say!(
        "merged {} parts: {}x{}, samples {} of {total} ({spp} spp), {:.2} s of rendering, {} NaN/Inf samples{} -> {}{}",
        m.files,
        info.crop[2],
        info.crop[3],
        info.samples,
        info.seconds,
        info.nonfinite,
        bad_pixels.map_or(String::new(), |(b, _, _)| format!(
            ", {b} non-finite pixels"
        )),
        args.output.display(),
        if args.raw {
            " (raw: a part)".to_string()
        } else {
            format!(", {}", png.display())
        }
    );
    if !m.missing.is_empty() && !args.raw {
        crate::tell!(
            "warning: samples {} are missing: the image holds {spp} of {total} spp",
            m.missing
        );
    }
    if !m.missing_parts.is_empty() && !args.raw {
        let n = info.parts.as_ref().map_or(0, |p| p.1);
        let ks: Vec<String> = m.missing_parts.iter().map(|k| format!("{k}/{n}")).collect();
        crate::tell!("warning: part {} of the split missing", ks.join(", "));
    }
    if let Some((bad, first, pixels)) = bad_pixels
        && bad > 0
    {
        let (x, y) = first.unwrap_or_default();
        return Err(format!(
            "{bad} of {pixels} pixels of '{}' are not finite (+Inf or NaN), the first at ({x}, {y}): {}; \
             the file was written for inspection, but it is not a valid image",
            args.output.display(),
            crate::render::overflow_hint(info.component_format)
        ));
    }
    Ok(ExitCode::SUCCESS)
}
