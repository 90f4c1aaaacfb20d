//! Statistics for checking a render against a reference.
//!
//! The bias test compares block means, as Mitsuba 3's `test_renders.py` compares pixels: each
//! side provides several *independent* estimates of every block (renders with different seeds),
//! so that each side's variance — pixel correlations from the reconstruction filter included — is
//! measured, not assumed. Every block and channel gets a Welch t-test; the family of tests is held
//! at significance α by the Bonferroni correction (each test at α / number of tests).

pub mod bsdf;

use luz_render::image_io::Image;
use statrs::distribution::{ContinuousCDF, StudentsT};
use std::path::Path;

/// Per-block channel means of one image, row-major over a `cols × rows` grid.
#[derive(Clone, Debug)]
pub struct Blocks {
    pub cols: usize,
    pub rows: usize,
    pub means: Vec<[f64; 3]>,
}

/// Means over `block × block` pixel squares (trailing partial blocks dropped).
pub fn block_means(img: &Image, block: u32) -> Blocks {
    let (cols, rows) = ((img.width / block) as usize, (img.height / block) as usize);
    let mut means = vec![[0.0f64; 3]; cols * rows];
    for by in 0..rows {
        for bx in 0..cols {
            let m = &mut means[by * cols + bx];
            for y in 0..block {
                for x in 0..block {
                    let p = img.pixel(bx as u32 * block + x, by as u32 * block + y);
                    for c in 0..3 {
                        m[c] += p[c] as f64;
                    }
                }
            }
            let n = (block * block) as f64;
            for v in m.iter_mut() {
                *v /= n;
            }
        }
    }
    Blocks { cols, rows, means }
}

/// Merges `factor × factor` neighbouring blocks into one.
pub fn coarsen(b: &Blocks, factor: usize) -> Blocks {
    let (cols, rows) = (b.cols / factor, b.rows / factor);
    let mut means = vec![[0.0f64; 3]; cols * rows];
    for y in 0..rows * factor {
        for x in 0..cols * factor {
            let src = b.means[y * b.cols + x];
            let dst = &mut means[(y / factor) * cols + x / factor];
            for c in 0..3 {
                dst[c] += src[c] / (factor * factor) as f64;
            }
        }
    }
    Blocks { cols, rows, means }
}

/// Splits an image of block means stacked vertically (pass after pass, as
/// `validation/reference.py` writes `NAME.passes.exr`) into one [`Blocks`] per pass.
pub fn split_passes(img: &Image, passes: usize) -> Result<Vec<Blocks>, String> {
    if passes == 0 || !(img.height as usize).is_multiple_of(passes) {
        return Err(format!(
            "{} rows do not split into {passes} passes",
            img.height
        ));
    }
    let rows = img.height as usize / passes;
    let cols = img.width as usize;
    Ok((0..passes)
        .map(|k| Blocks {
            cols,
            rows,
            means: (0..rows * cols)
                .map(|i| {
                    let p = img.pixel((i % cols) as u32, (k * rows + i / cols) as u32);
                    [p[0] as f64, p[1] as f64, p[2] as f64]
                })
                .collect(),
        })
        .collect())
}

/// The outcome of [`bias_test`].
#[derive(Clone, Debug)]
pub struct BiasReport {
    /// Familywise significance level.
    pub alpha: f64,
    /// Number of (block, channel) tests.
    pub tests: usize,
    /// Tests whose p-value fell below α / tests: (block x, block y, channel, p, mean a, mean b).
    pub failures: Vec<(usize, usize, usize, f64, f64, f64)>,
    /// Smallest p-value and where.
    pub min_p: f64,
    pub min_at: (usize, usize, usize),
}

impl BiasReport {
    pub fn passed(&self) -> bool {
        self.failures.is_empty()
    }
}

fn mean_var(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let m = xs.iter().sum::<f64>() / n;
    let v = xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, v)
}

/// Two-sided Welch t-test of equal means for samples summarized by (mean, variance, count).
pub fn welch_p(ma: f64, va: f64, na: usize, mb: f64, vb: f64, nb: usize) -> f64 {
    // Images are f32 and their means are sums of many rounded terms: a noiseless block (pure
    // environment, say) differs between renderers by rounding alone. A floor of 2e-6 relative
    // on each side's standard error stands for that rounding, so such blocks are not "biased".
    let floor = (2e-6 * ma.abs().max(mb.abs())).powi(2);
    let (sa, sb) = (va / na as f64 + floor, vb / nb as f64 + floor);
    let se2 = sa + sb;
    if se2 <= 0.0 {
        return if ma == mb { 1.0 } else { 0.0 };
    }
    let t = (ma - mb) / se2.sqrt();
    // Welch–Satterthwaite degrees of freedom.
    let df = se2 * se2 / (sa * sa / (na as f64 - 1.0) + sb * sb / (nb as f64 - 1.0));
    let dist = StudentsT::new(0.0, 1.0, df.max(1.0)).expect("valid t distribution");
    2.0 * dist.cdf(-t.abs())
}

/// Tests whether two sets of independent block estimates have the same block means.
/// `a` and `b` each need at least two estimates of the same grid.
pub fn bias_test(a: &[Blocks], b: &[Blocks], alpha: f64) -> BiasReport {
    assert!(
        a.len() >= 2 && b.len() >= 2,
        "each side needs at least two independent estimates"
    );
    let (cols, rows) = (a[0].cols, a[0].rows);
    assert!(
        a.iter().chain(b).all(|x| x.cols == cols && x.rows == rows),
        "block grids differ"
    );
    let tests = cols * rows * 3;
    let threshold = alpha / tests as f64;
    let mut report = BiasReport {
        alpha,
        tests,
        failures: Vec::new(),
        min_p: 1.0,
        min_at: (0, 0, 0),
    };
    for i in 0..cols * rows {
        for c in 0..3 {
            let xa: Vec<f64> = a.iter().map(|x| x.means[i][c]).collect();
            let xb: Vec<f64> = b.iter().map(|x| x.means[i][c]).collect();
            let (ma, va) = mean_var(&xa);
            let (mb, vb) = mean_var(&xb);
            let p = welch_p(ma, va, xa.len(), mb, vb, xb.len());
            let at = (i % cols, i / cols, c);
            if p < report.min_p {
                report.min_p = p;
                report.min_at = at;
            }
            if p < threshold {
                report.failures.push((at.0, at.1, c, p, ma, mb));
            }
        }
    }
    report
}

/// P(χ²_dof ≥ x), the upper tail of the chi-square distribution (statrs).
pub fn chi2_sf(x: f64, dof: f64) -> f64 {
    use statrs::distribution::{ChiSquared, ContinuousCDF};
    match ChiSquared::new(dof) {
        Ok(d) if x > 0.0 => d.sf(x),
        Ok(_) => 1.0,
        Err(_) => f64::NAN,
    }
}

/// Relative mean squared error of `img` against `reference`: mean over pixels and channels of
/// (x − r)² / (r² + ε), ε = 1e-2 (the usual guard for dark pixels).
pub fn rel_mse(img: &Image, reference: &Image) -> f64 {
    let mut sum = 0.0;
    let mut n = 0usize;
    for (p, r) in img
        .data
        .chunks(img.channels)
        .zip(reference.data.chunks(reference.channels))
    {
        for c in 0..3 {
            let (x, r) = (p[c] as f64, r[c] as f64);
            sum += (x - r) * (x - r) / (r * r + 1e-2);
            n += 1;
        }
    }
    sum / n as f64
}

/// `validation/mitsuba_plugins.py`: luz's models that Mitsuba renders through Python plugins.
pub fn mitsuba_plugins_py() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../validation/mitsuba_plugins.py")
}

/// The BSDF types `mitsuba_plugins.py` defines: the quoted names of its `NAMES = (…)` line.
pub fn mitsuba_plugin_names(plugins_py: &str) -> Vec<String> {
    let Some(line) = plugins_py
        .lines()
        .find(|l| l.starts_with("NAMES") && l[5..].trim_start().starts_with('='))
    else {
        return Vec::new();
    };
    line.split('"')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

/// sha256 of a scene file and every file it references (`<string name="filename">`), as
/// `validation/mitsuba_common.py::scene_hash` computes it, to detect stale references. A scene
/// with a `<bsdf>` of a type from [`mitsuba_plugin_names`] also hashes `mitsuba_plugins.py`
/// (Mitsuba renders it with that code, so editing the plugins makes its reference stale).
pub fn scene_hash(xml: &Path) -> Result<String, String> {
    scene_hash_with_plugins(xml, &mitsuba_plugins_py())
}

/// [`scene_hash`] with the plugin file given (for tests).
pub fn scene_hash_with_plugins(xml: &Path, plugins_py: &Path) -> Result<String, String> {
    use sha2::{Digest, Sha256};
    let bytes = std::fs::read(xml).map_err(|e| format!("cannot read '{}': {e}", xml.display()))?;
    let mut h = Sha256::new();
    h.update(&bytes);
    let mut files = Vec::new();
    referenced_files(xml, &[], &mut vec![absolute(xml)], &mut files)?;
    for p in &files {
        h.update(b"\0file\0");
        match std::fs::read(p) {
            Ok(b) => h.update(&b),
            Err(_) => h.update(b"\0missing\0"),
        }
    }
    let plugins = std::fs::read(plugins_py).unwrap_or_default();
    let names = mitsuba_plugin_names(&String::from_utf8_lossy(&plugins));
    let mut xmls = vec![xml.to_path_buf()];
    xmls.extend(
        files
            .iter()
            .filter(|p| p.extension().is_some_and(|e| e == "xml") && p.is_file())
            .cloned(),
    );
    let mut uses_plugin = false;
    for x in &xmls {
        let text = std::fs::read_to_string(x).map_err(|e| format!("'{}': {e}", x.display()))?;
        let doc = roxmltree::Document::parse(&text).map_err(|e| e.to_string())?;
        uses_plugin |= doc.descendants().any(|n| {
            n.has_tag_name("bsdf")
                && n.attribute("type")
                    .is_some_and(|t| names.iter().any(|x| x == t))
        });
    }
    if uses_plugin {
        h.update(b"\0plugins\0");
        h.update(&plugins);
    }
    Ok(h.finalize().iter().map(|b| format!("{b:02x}")).collect())
}

/// The files a scene uses (see [`scene_hash`]): meshes, images, spectra, included XML files and
/// theirs, as absolute paths in document order.
pub fn scene_files_used(xml: &Path) -> Result<Vec<std::path::PathBuf>, String> {
    let mut files = Vec::new();
    referenced_files(xml, &[], &mut vec![absolute(xml)], &mut files)?;
    Ok(files)
}

/// `p` made absolute and normalized (symlinks resolved where it exists), as Python's
/// `Path.resolve()` does.
fn absolute(p: &Path) -> std::path::PathBuf {
    if let Ok(c) = p.canonicalize() {
        return c;
    }
    let p = if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(p)
    };
    let mut out = std::path::PathBuf::new();
    for c in p.components() {
        match c {
            std::path::Component::ParentDir => {
                out.pop();
            }
            std::path::Component::CurDir => {}
            c => out.push(c),
        }
    }
    out
}

/// The files a scene uses, as `validation/mitsuba_common.py::referenced_files` lists them: the
/// `value` of every `<string name="filename">`, the `filename` of every `<include>` and
/// `<spectrum>` (resolved next to the XML, else in the folders of its `<path>` elements), and
/// recursively what included files use; in document order, deduplicated.
fn referenced_files(
    xml: &Path,
    paths: &[std::path::PathBuf],
    seen: &mut Vec<std::path::PathBuf>,
    files: &mut Vec<std::path::PathBuf>,
) -> Result<(), String> {
    let text = std::fs::read_to_string(xml).map_err(|e| format!("'{}': {e}", xml.display()))?;
    let doc = roxmltree::Document::parse(&text).map_err(|e| e.to_string())?;
    let base = absolute(xml.parent().unwrap_or(Path::new(".")));
    let mut paths = paths.to_vec();
    paths.extend(
        doc.descendants()
            .filter(|n| n.has_tag_name("path"))
            .filter_map(|n| n.attribute("value"))
            .map(|v| absolute(&base.join(v))),
    );
    let resolve = |name: &str| {
        std::iter::once(&base)
            .chain(&paths)
            .map(|d| absolute(&d.join(name)))
            .find(|p| p.exists())
            .unwrap_or_else(|| absolute(&base.join(name)))
    };
    for n in doc.descendants().filter(|n| n.is_element()) {
        let name = match n.tag_name().name() {
            "string" if n.attribute("name") == Some("filename") => n.attribute("value"),
            "include" | "spectrum" => n.attribute("filename"),
            _ => None,
        };
        let Some(name) = name else {
            continue;
        };
        let p = resolve(name);
        if !files.contains(&p) {
            files.push(p.clone());
        }
        if n.has_tag_name("include") && p.is_file() && !seen.contains(&p) {
            seen.push(p.clone());
            let mut sub = Vec::new();
            referenced_files(&p, &paths, seen, &mut sub)?;
            for q in sub {
                if !files.contains(&q) {
                    files.push(q);
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `w × h` image whose pixels are `base` plus Gaussian-ish noise of std `sigma`.
    fn noisy(w: u32, h: u32, base: f32, sigma: f32, seed: u64) -> Image {
        let mut s = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
        let mut next = || {
            // Sum of 12 uniforms: approximately normal with unit variance.
            let mut acc = 0.0f32;
            for _ in 0..12 {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                acc += (s >> 40) as f32 / (1u64 << 24) as f32;
            }
            acc - 6.0
        };
        let data = (0..w * h * 4)
            .map(|i| {
                if i % 4 == 3 {
                    1.0
                } else {
                    base + sigma * next()
                }
            })
            .collect();
        Image {
            width: w,
            height: h,
            channels: 4,
            data,
        }
    }

    fn estimates(base: f32, seed0: u64) -> Vec<Blocks> {
        (0..8)
            .map(|k| block_means(&noisy(64, 64, base, 0.2, seed0 + k), 8))
            .collect()
    }

    #[test]
    fn equal_means_pass_and_a_two_percent_shift_fails() {
        let a = estimates(1.0, 0);
        let b = estimates(1.0, 100);
        let same = bias_test(&a, &b, 0.01);
        assert!(same.passed(), "{:?}", same.failures);
        assert_eq!(same.tests, 8 * 8 * 3);
        let dark = estimates(0.98, 200);
        let shifted = bias_test(&a, &dark, 0.01);
        assert!(
            !shifted.passed(),
            "a 2% darkening must be detected (min p {})",
            shifted.min_p
        );
    }

    #[test]
    fn coarsen_averages_and_split_passes_inverts_stacking() {
        let img = noisy(32, 32, 0.5, 0.1, 7);
        let b8 = block_means(&img, 8);
        let b16 = coarsen(&b8, 2);
        let direct = block_means(&img, 16);
        for (x, y) in b16.means.iter().zip(&direct.means) {
            for c in 0..3 {
                assert!((x[c] - y[c]).abs() < 1e-9);
            }
        }
        let stacked = Image {
            width: 2,
            height: 4,
            channels: 4,
            data: (0..32).map(|i| i as f32).collect(),
        };
        let passes = split_passes(&stacked, 2).unwrap();
        assert_eq!(passes.len(), 2);
        assert_eq!(passes[1].means[0][0], 16.0);
    }

    #[test]
    fn noiseless_blocks_that_differ_by_rounding_pass_and_real_differences_fail() {
        assert!(welch_p(0.25, 0.0, 8, 0.25 * (1.0 + 5e-8), 0.0, 8) > 0.5);
        assert!(welch_p(0.25, 0.0, 8, 0.25 * (1.0 + 1e-3), 0.0, 8) < 1e-6);
    }

    #[test]
    fn welch_matches_a_known_value() {
        // Variances 1.25 over n = 10 a side: standard error 0.5, t = 2, df = 18, two-sided p ≈ 0.0608.
        let p = welch_p(1.0, 1.25, 10, 0.0, 1.25, 10);
        assert!((p - 0.0608).abs() < 1e-3, "{p}");
    }

    #[test]
    fn plugin_scenes_hash_the_plugin_code_and_other_scenes_do_not() {
        let dir = std::env::temp_dir().join(format!("luz-hash-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let py = dir.join("plugins.py");
        let uses = dir.join("uses.xml");
        let plain = dir.join("plain.xml");
        std::fs::write(
            &uses,
            r#"<scene version="3.0.0"><bsdf type="ward"/></scene>"#,
        )
        .unwrap();
        std::fs::write(
            &plain,
            r#"<scene version="3.0.0"><bsdf type="diffuse"/></scene>"#,
        )
        .unwrap();
        let hashes = |code: &str| {
            std::fs::write(&py, code).unwrap();
            (
                scene_hash_with_plugins(&uses, &py).unwrap(),
                scene_hash_with_plugins(&plain, &py).unwrap(),
            )
        };
        let a = hashes("NAMES = (\"phong\", \"ward\")\nx = 1\n");
        let b = hashes("NAMES = (\"phong\", \"ward\")\nx = 2\n");
        assert_ne!(
            a.0, b.0,
            "editing the plugins must make a ward scene's reference stale"
        );
        assert_eq!(a.1, b.1, "a scene without plugins does not depend on them");
        std::fs::remove_dir_all(&dir).unwrap();
        // The real file's list, read the way mitsuba_common.plugin_names() reads it.
        let real = std::fs::read_to_string(mitsuba_plugins_py()).unwrap();
        assert_eq!(
            mitsuba_plugin_names(&real),
            ["phong", "blinn", "ward", "cooktorrance"]
        );
    }

    #[test]
    fn included_files_and_spectra_found_through_path_enter_the_hash() {
        let dir = std::env::temp_dir().join(format!("luz-hash-inc-{}", std::process::id()));
        let sub = dir.join("parts");
        std::fs::create_dir_all(&sub).unwrap();
        let main = dir.join("main.xml");
        std::fs::write(
            &main,
            r#"<scene version="3.0.0"><path value="parts"/><include filename="parts/a.xml"/></scene>"#,
        )
        .unwrap();
        let part = |spd_in_a: &str| {
            std::fs::write(
                sub.join("a.xml"),
                format!(
                    r#"<scene version="3.0.0"><bsdf type="diffuse"><spectrum name="reflectance" filename="{spd_in_a}"/></bsdf></scene>"#
                ),
            )
            .unwrap();
        };
        let py = dir.join("none.py");
        let hash = || scene_hash_with_plugins(&main, &py).unwrap();
        part("c.spd");
        std::fs::write(sub.join("c.spd"), "400 0.5\n700 0.5\n").unwrap();
        let h0 = hash();
        std::fs::write(sub.join("c.spd"), "400 0.5\n700 0.6\n").unwrap();
        let h1 = hash();
        assert_ne!(h0, h1, "a spectrum file of an included file");
        part("c.spd ");
        assert_ne!(hash(), h1, "the included file itself");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
