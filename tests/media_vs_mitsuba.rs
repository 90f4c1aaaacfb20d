//! The scenes in `scenes/media/` against Mitsuba 3.9.1 `volpath` references
//! (`validation/references/media-<name>.*`, made by `validation/reference.py` at ≤ 1024 spp as 16
//! independent passes). luz renders 16 independent passes at a few spp each. Checks:
//! - the per-channel image mean agrees within 2%;
//! - a Welch t-test on every 16×16-pixel block and channel finds no bias at a familywise
//!   α = 0.01 (Bonferroni); both sides' variances come from their independent passes.

use luz_render::image_io::read_exr;
use luz_tests::{json_field, render_loaded, root};
use luz_validate::{BiasReport, Blocks, bias_test, block_means, coarsen, scene_hash, split_passes};

const PASSES: u64 = 16;

/// Blocks that are the same in every pass on both sides (directly seen constant sky: no noise)
/// cannot go through a t-test; they must agree to 1e-5 (Mitsuba's RGB → spectrum round trip
/// turns 0.3 into 0.29999998), and are then taken out of the t-test.
fn exact_blocks(name: &str, a: &mut [Blocks], b: &mut [Blocks]) {
    let constant =
        |x: &[Blocks], i: usize, c: usize| x.iter().all(|p| p.means[i][c] == x[0].means[i][c]);
    for i in 0..a[0].means.len() {
        for c in 0..3 {
            if constant(a, i, c) && constant(b, i, c) {
                let (va, vb) = (a[0].means[i][c], b[0].means[i][c]);
                assert!(
                    (va - vb).abs() <= 1e-5 * vb.abs().max(1e-6),
                    "{name}: noiseless block {i} channel {c}: luz {va} vs mitsuba {vb}"
                );
                for p in a.iter_mut().chain(b.iter_mut()) {
                    p.means[i][c] = 0.0;
                }
            }
        }
    }
}

fn check(name: &str, spp_per_pass: u32) {
    check_within(name, spp_per_pass, 0.02);
}

/// As [`check`], with the mean tolerance `tol` (relative).
fn check_within(name: &str, spp_per_pass: u32, tol: f64) {
    let (rels, report) = compare(name, spp_per_pass, None);
    for (c, rel) in rels.iter().enumerate() {
        assert!(
            rel.abs() < tol,
            "{name}: channel {c} mean differs by {:.3}%",
            100.0 * rel
        );
    }
    assert!(
        report.passed(),
        "{name}: biased blocks: {:?}",
        &report.failures[..report.failures.len().min(8)]
    );
}

/// Renders scene `name` (or `xml`, a modified copy of it) and compares it with the reference:
/// per-channel relative mean differences and the block bias test.
fn compare(name: &str, spp_per_pass: u32, xml: Option<&str>) -> ([f64; 3], BiasReport) {
    let scene = root().join(format!("scenes/media/{name}.xml"));
    let dir = root().join("validation/references");
    let json =
        std::fs::read_to_string(dir.join(format!("media-{name}.json"))).expect("reference json");
    assert_eq!(
        json_field(&json, "scene_hash"),
        scene_hash(&scene).unwrap(),
        "the reference is stale: run validation/.venv/bin/python validation/reference.py scenes/media/{name}.xml --spp 1024 --passes 16 --out validation/references/media-{name}.exr"
    );
    let passes: usize = json_field(&json, "passes").parse().unwrap();
    let block: u32 = json_field(&json, "block").parse().unwrap();
    let ref_mean = read_exr(&dir.join(format!("media-{name}.exr")))
        .unwrap()
        .channel_means();
    let stacked = read_exr(&dir.join(json_field(&json, "passes_exr"))).unwrap();
    let factor = (16 / block) as usize;
    let mut ref16: Vec<Blocks> = split_passes(&stacked, passes)
        .unwrap()
        .iter()
        .map(|b| coarsen(b, factor))
        .collect();

    let loaded = match xml {
        None => luz_scene::load_file(&scene, &[]),
        Some(x) => luz_scene::load_str(x, name, &root().join("scenes/media"), &[]),
    }
    .unwrap_or_else(|e| panic!("{e}"));
    let mut ours = [0.0; 3];
    let mut ours16: Vec<Blocks> = (0..PASSES)
        .map(|seed| {
            let out = render_loaded(&loaded, spp_per_pass, 1000 + seed);
            assert_eq!(out.stats.nonfinite, 0, "{name}: NaN/Inf samples");
            let m = out.image.channel_means();
            for c in 0..3 {
                ours[c] += m[c] / PASSES as f64;
            }
            coarsen(&block_means(&out.image, block), factor)
        })
        .collect();
    let mut rels = [0.0; 3];
    for c in 0..3 {
        rels[c] = ours[c] / ref_mean[c] - 1.0;
        eprintln!(
            "{name}: channel {c}: luz {:.6} mitsuba {:.6} ({:+.3}%)",
            ours[c],
            ref_mean[c],
            100.0 * rels[c]
        );
    }
    exact_blocks(name, &mut ours16, &mut ref16);
    let report = bias_test(&ours16, &ref16, 0.01);
    eprintln!(
        "{name}: bias test: {} tests, min p {:.3e} at {:?}, {} failures",
        report.tests,
        report.min_p,
        report.min_at,
        report.failures.len()
    );
    (rels, report)
}

/// Power: the translucent scene's light 2% dimmer must be caught at the same spp.
#[test]
fn a_two_percent_dimmer_light_is_detected() {
    let xml = std::fs::read_to_string(root().join("scenes/media/translucent.xml")).unwrap();
    let light = r#"<emitter type="area"><rgb name="radiance" value="6"/></emitter>"#;
    assert!(xml.contains(light));
    let dim = xml.replace(
        light,
        r#"<emitter type="area"><rgb name="radiance" value="5.88"/></emitter>"#,
    );
    let (_, report) = compare("translucent", 4, Some(&dim));
    eprintln!(
        "dimmed: {} of {} tests fail (min p {:.3e})",
        report.failures.len(),
        report.tests,
        report.min_p
    );
    assert!(!report.passed(), "a 2% dimmer light went undetected");
}

#[test]
fn fog_shaft_matches_mitsuba() {
    check("fog-shaft", 8);
}

#[test]
fn fog_spot_matches_mitsuba() {
    // The reference's own image mean has a standard error of 1.0/1.3/2.0% (R/G/B, from the
    // spread of its 16 passes: the spot's hot floor spot is noisy in Mitsuba), so 2% is not a
    // bound here; 4% is two of the reference's standard errors in blue.
    check_within("fog-spot", 8, 0.04);
}

#[test]
fn absorbing_glass_matches_mitsuba() {
    check("absorbing-glass", 4);
}

#[test]
fn translucent_backlit_matches_mitsuba() {
    check("translucent", 4);
}

#[test]
fn dense_high_albedo_matches_mitsuba() {
    check("dense", 4);
}
