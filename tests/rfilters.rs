//! Mitsuba 3's reconstruction filters with negative lobes (`mitchell`, `catmullrom`, `lanczos`)
//! against Mitsuba, pixel by pixel: `scenes/features/rfilter-mitchell.xml` (a directly visible
//! bright light and a checkerboard: sharp edges, where the lobes ring) rendered by luz as 10
//! independent renders of 32 spp, and by Mitsuba 3.9.1 (`validation/references/
//! features-rfilter-*`, 1024 spp as 16 passes, with per-pixel variances). A Welch t-test on every
//! pixel and channel (49 152 tests) at a familywise α = 0.01 (Bonferroni) finds no difference;
//! the same test tells the filters apart (luz's box- and gaussian-filtered images fail against
//! Mitsuba's mitchell one), so it does see the filter. No sample is NaN/Inf, and no pixel is
//! NaN/Inf even at 1 spp, where a pixel's total weight can be negative.

use luz_render::image_io::{Image, read_exr};
use luz_tests::root;
use luz_validate::welch_p;

const SCENE: &str = "scenes/features/rfilter-mitchell.xml";
const PASSES: u64 = 10;
/// 32 spp per pass: at 16 the sparse pixels beside the light (a few non-zero samples per pass,
/// some weighted negatively by the lobes) are skewed enough to push Welch's p below the
/// Bonferroni threshold by chance (min p 1.8e-7 against 2.0e-7 after a change of sample stream).
const SPP: u32 = 32;

/// Per-pixel mean and sample variance over luz renders with `filter`.
fn luz_passes(filter: &str, passes: u64, spp: u32) -> (Vec<f64>, Vec<f64>, u32, u32) {
    let defines = vec![("filter".to_string(), filter.to_string())];
    let loaded =
        luz_scene::load_file(&root().join(SCENE), &defines).unwrap_or_else(|e| panic!("{e}"));
    let images: Vec<Image> = (0..passes)
        .map(|k| {
            let out = luz_tests::render_loaded(&loaded, spp, 4000 + k);
            assert_eq!(out.stats.nonfinite, 0, "{filter}: NaN/Inf samples");
            out.image
        })
        .collect();
    let (w, h) = (images[0].width, images[0].height);
    let mut mean = vec![0.0; (w * h * 3) as usize];
    let mut var = vec![0.0; (w * h * 3) as usize];
    for y in 0..h {
        for x in 0..w {
            for c in 0..3usize {
                let xs: Vec<f64> = images.iter().map(|i| i.pixel(x, y)[c] as f64).collect();
                let m = xs.iter().sum::<f64>() / xs.len() as f64;
                let v = xs.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (xs.len() - 1) as f64;
                let i = (y * w + x) as usize * 3 + c;
                mean[i] = m;
                var[i] = v;
            }
        }
    }
    (mean, var, w, h)
}

/// (failing pixel tests, total tests, smallest p) of luz with `filter` against the Mitsuba
/// reference `name`.
fn compare(filter: &str, name: &str) -> (usize, usize, f64) {
    let dir = root().join("validation/references");
    let json = std::fs::read_to_string(dir.join(format!("{name}.json"))).unwrap();
    assert_eq!(
        luz_tests::json_field(&json, "scene_hash"),
        luz_validate::scene_hash(&root().join(SCENE)).unwrap(),
        "{name} is stale: re-render it with validation/reference.py"
    );
    let passes: usize = luz_tests::json_field(&json, "passes").parse().unwrap();
    let mean = read_exr(&dir.join(format!("{name}.exr"))).unwrap();
    let var = read_exr(&dir.join(format!("{name}.var.exr"))).unwrap();
    let (m, v, w, h) = luz_passes(filter, PASSES, SPP);
    assert_eq!((w, h), (mean.width, mean.height));
    let tests = (w * h * 3) as usize;
    let threshold = 0.01 / tests as f64;
    let (mut fails, mut min_p) = (0, 1.0f64);
    for y in 0..h {
        for x in 0..w {
            for c in 0..3usize {
                let i = (y * w + x) as usize * 3 + c;
                let (rm, rv) = (mean.pixel(x, y)[c] as f64, var.pixel(x, y)[c] as f64);
                // The reference stores the variance of its mean: × passes is the per-pass one.
                let p = welch_p(m[i], v[i], PASSES as usize, rm, rv * passes as f64, passes);
                min_p = min_p.min(p);
                if p < threshold {
                    fails += 1;
                }
            }
        }
    }
    eprintln!(
        "luz {filter} vs Mitsuba {name}: {fails} of {tests} pixel tests fail at α = 0.01 \
         (Bonferroni), min p {min_p:.3e}"
    );
    (fails, tests, min_p)
}

#[test]
fn mitchell_matches_mitsuba_pixel_by_pixel() {
    assert_eq!(compare("mitchell", "features-rfilter-mitchell").0, 0);
}

#[test]
fn catmullrom_matches_mitsuba_pixel_by_pixel() {
    assert_eq!(compare("catmullrom", "features-rfilter-catmullrom").0, 0);
}

#[test]
fn lanczos_matches_mitsuba_pixel_by_pixel() {
    assert_eq!(compare("lanczos", "features-rfilter-lanczos").0, 0);
}

#[test]
fn the_pixel_test_tells_filters_apart() {
    for other in ["box", "gaussian"] {
        let (fails, _, _) = compare(other, "features-rfilter-mitchell");
        assert!(
            fails > 0,
            "luz's {other} image passed as Mitsuba's mitchell one"
        );
    }
}

#[test]
fn one_sample_per_pixel_gives_finite_pixels() {
    for filter in ["mitchell", "catmullrom", "lanczos"] {
        let (m, _, _, _) = luz_passes(filter, 2, 1);
        assert!(
            m.iter().all(|v| v.is_finite()),
            "{filter}: a non-finite pixel"
        );
    }
}
