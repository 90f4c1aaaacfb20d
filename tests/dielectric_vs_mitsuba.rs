//! The glass scenes of `scenes/glass/` against their committed Mitsuba 3.9.1 references
//! (`validation/references/glass-*.*`, made by `validation/reference.py SCENE --spp 1024
//! --passes 16 --out validation/references/glass-NAME.exr`, llvm_ad_rgb; `sphere-caustic` at
//! `--spp 16384`, as its caustic's blocks are heavy-tailed):
//! - `sphere-caustic`: a glass sphere and its caustic on the floor;
//! - `straw`: the straw in a glass of water, broken at the surface;
//! - `diamond`: a faceted brilliant, int_ior "diamond";
//! - `frosted`: rough glass (`roughdielectric`, GGX and Beckmann) pane and spheres;
//! - `fibre`: a glass rod carrying light from one end to the other by total internal reflection.
//!
//! luz renders each scene as 16 independent renders (seeds 3000…) of `spp` samples (table
//! below: 8 to 16 spp, so 128 to 256 spp in all). Checks, per scene:
//! - no NaN/Inf sample;
//! - the per-channel image mean agrees with Mitsuba's within 1% (and both means are known to
//!   better than 0.25%, one standard error, from their passes, so that 1% means something);
//! - the block bias test (`luz_validate::bias_test`): a Welch t-test per block and channel, both
//!   sides' variances from their 16 independent passes, at a familywise α = 0.01 Bonferroni-
//!   corrected over every block and channel of every scene. Blocks are 16×16 pixels, 32×32 in
//!   the caustic scenes: their per-pass block means then average enough caustic samples that a
//!   t-test on 16 passes stays honest despite the heavy-tailed caustic noise.
//!
//! A last check shows the test has power: the caustic sphere rendered with η = 1.45 instead of
//! bk7's 1.5046 must fail the bias test.

use luz_tests::mitsuba::{Reference, Renders};
use luz_tests::root;
use luz_validate::{BiasReport, Blocks, bias_test};

const PASSES: u64 = 16;
const ALPHA: f64 = 0.01;

/// (scene name, luz spp per pass, test block side in pixels).
const SCENES: &[(&str, u32, u32)] = &[
    ("sphere-caustic", 12, 32),
    ("straw", 8, 16),
    ("diamond", 16, 32),
    ("frosted", 12, 16),
    ("fibre", 16, 32),
];

fn scene(name: &str) -> String {
    format!("scenes/glass/{name}.xml")
}

/// Relative standard error of the mean of per-pass values, per channel.
fn rel_stderr(per_pass: &[[f64; 3]]) -> [f64; 3] {
    let n = per_pass.len() as f64;
    [0, 1, 2].map(|c| {
        let m = per_pass.iter().map(|p| p[c]).sum::<f64>() / n;
        let v = per_pass.iter().map(|p| (p[c] - m).powi(2)).sum::<f64>() / (n - 1.0);
        (v / n).sqrt() / m
    })
}

/// Mean of the block means of one pass (the image mean over whole blocks).
fn blocks_mean(b: &Blocks) -> [f64; 3] {
    let n = b.means.len() as f64;
    [0, 1, 2].map(|c| b.means.iter().map(|m| m[c]).sum::<f64>() / n)
}

struct Comparison {
    report: BiasReport,
    /// luz mean / Mitsuba mean − 1, per channel.
    rel: [f64; 3],
    /// Relative standard errors of the luz and Mitsuba means (largest channel).
    se_luz: f64,
    se_mitsuba: f64,
}

fn compare(name: &str, xml: &str, spp: u32, test_block: u32, alpha: f64) -> Comparison {
    let r = Reference::load(&format!("glass-{name}"), &scene(name));
    let ours = Renders::render(&scene(name), Some(xml), PASSES, spp, 3000, r.block);
    let ref_pass_means: Vec<[f64; 3]> = r.passes.iter().map(blocks_mean).collect();
    let mean = ours.mean();
    let max = |v: [f64; 3]| v.into_iter().fold(0.0, f64::max);
    Comparison {
        report: bias_test(&ours.blocks(test_block), &r.blocks(test_block), alpha),
        rel: [0, 1, 2].map(|c| mean[c] / r.mean[c] - 1.0),
        se_luz: max(rel_stderr(&ours.pass_means)),
        se_mitsuba: max(rel_stderr(&ref_pass_means)),
    }
}

fn scene_xml(name: &str) -> String {
    std::fs::read_to_string(root().join(scene(name))).unwrap()
}

#[test]
fn glass_scenes_match_mitsuba() {
    // Bonferroni over all scenes: each scene's family gets α / number of scenes.
    let alpha = ALPHA / SCENES.len() as f64;
    let mut failures = Vec::new();
    for &(name, spp, block) in SCENES {
        let Comparison {
            report,
            rel,
            se_luz,
            se_mitsuba,
        } = compare(name, &scene_xml(name), spp, block, alpha);
        eprintln!(
            "{name}: {PASSES}×{spp} spp; mean vs Mitsuba {:+.3}% {:+.3}% {:+.3}% (standard errors: \
             luz {:.3}%, Mitsuba {:.3}%); {} block tests ({block}×{block} px), min p {:.2e} at \
             {:?}, {} failures",
            100.0 * rel[0],
            100.0 * rel[1],
            100.0 * rel[2],
            100.0 * se_luz,
            100.0 * se_mitsuba,
            report.tests,
            report.min_p,
            report.min_at,
            report.failures.len()
        );
        // The 1% criterion is a test only if both means are known much better than that.
        assert!(se_luz < 0.0025 && se_mitsuba < 0.0025, "{name}: too noisy");
        if rel.iter().any(|r| r.abs() >= 0.01) {
            failures.push(format!("{name}: channel means differ by {rel:?}"));
        }
        if !report.passed() {
            failures.push(format!(
                "{name}: biased blocks {:?}",
                &report.failures[..report.failures.len().min(6)]
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn the_comparison_detects_a_wrong_index_of_refraction() {
    let xml = scene_xml("sphere-caustic");
    let needle = r#"<bsdf type="dielectric"/>"#;
    assert_eq!(xml.matches(needle).count(), 1);
    let wrong = xml.replace(
        needle,
        r#"<bsdf type="dielectric"><float name="int_ior" value="1.45"/></bsdf>"#,
    );
    let report = compare("sphere-caustic", &wrong, 12, 32, ALPHA).report;
    eprintln!(
        "η = 1.45 instead of 1.5046: {} of {} block tests fail (min p {:.2e})",
        report.failures.len(),
        report.tests,
        report.min_p
    );
    assert!(
        !report.passed(),
        "a glass sphere with the wrong IOR went undetected"
    );
}
