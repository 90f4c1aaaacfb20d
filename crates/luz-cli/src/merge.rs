//! `luz merge`: sums part files into the image of all their samples (see `luz_render::part`).

use luz_render::image_io::{write_exr, write_png};
use luz_render::part::{merge, write_part};
use std::path::PathBuf;

#[derive(clap::Args)]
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

pub fn run(args: &MergeArgs) -> Result<(), String> {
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
    // A raw merge is itself a part: it may hold some of the samples only.
    let m = merge(&args.parts, args.partial || args.raw)?;
    let info = &m.info;
    let spp = info.samples.count();
    let total = info
        .total
        .map_or("an unbounded render".to_string(), |t| t.to_string());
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
        write_exr(
            &args.output,
            &image,
            info.alpha,
            info.component_format,
            &attrs,
        )?;
        write_png(&args.output.with_extension("png"), &image)?;
    }
    println!(
        "merged {} parts: {}x{}, samples {} of {total} ({spp} spp), {:.2} s of rendering, {} NaN/Inf samples -> {}{}",
        m.files,
        info.crop[2],
        info.crop[3],
        info.samples,
        info.seconds,
        info.nonfinite,
        args.output.display(),
        if args.raw {
            " (raw: a part)".to_string()
        } else {
            format!(", {}", args.output.with_extension("png").display())
        }
    );
    if !m.missing.is_empty() && !args.raw {
        eprintln!(
            "warning: samples {} are missing: the image holds {spp} of {total} spp",
            m.missing
        );
    }
    if !m.missing_parts.is_empty() && !args.raw {
        let n = info.parts.as_ref().map_or(0, |p| p.1);
        let ks: Vec<String> = m.missing_parts.iter().map(|k| format!("{k}/{n}")).collect();
        eprintln!("warning: part {} of the split missing", ks.join(", "));
    }
    Ok(())
}
