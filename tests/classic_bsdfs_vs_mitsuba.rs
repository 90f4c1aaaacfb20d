//! The lecture's sphere scenes for the classic reflection models (`scenes/bsdfs/*-spheres.xml`:
//! `phong`, `blinn`, `ward`, `cooktorrance`) against Mitsuba 3.9.1 references rendered with the
//! same models as Python plugins (`validation/mitsuba_plugins.py`; references made by
//! `validation/reference.py SCENE --spp 512 --passes 8`, `llvm_ad_rgb`).
//!
//! luz renders 32 spp per scene as 8 independent renders of 4 spp. Checks, per scene:
//! - the per-channel image mean agrees within 1%;
//! - a Welch t-test on every 16×16-pixel block and channel (480 tests) finds no bias at a
//!   familywise α = 0.01 (Bonferroni), each side's variance from its independent passes
//!   (blocks of constant background, equal to float rounding, are not counted as biased);
//! - and the same test at the same spp does catch `blinn` with the approximate (n+8)/(8π)
//!   normalization, 0.4–7.5% too bright in the specular lobe.

use luz_tests::mitsuba::{Reference, Renders, assert_means_within, assert_unbiased, print_report};
use luz_tests::root;
use luz_validate::{BiasReport, Blocks, bias_test};

const PASSES: u64 = 16;
const SPP_PER_PASS: u32 = 4;
const ALPHA: f64 = 0.01;

fn scene(name: &str) -> String {
    format!("scenes/bsdfs/{name}-spheres.xml")
}

fn reference(name: &str) -> Reference {
    Reference::load(&format!("{name}-spheres"), &scene(name))
}

/// The bias test, less the blocks whose two means agree to float32 rounding: the constant
/// background (the environment seen directly) has zero variance on both sides, where any
/// rounding difference (here ~5e-8 relative) is "significant".
fn bias(ours: &[Blocks], reference: &[Blocks]) -> BiasReport {
    let mut r = bias_test(ours, reference, ALPHA);
    let before = r.failures.len();
    r.failures
        .retain(|&(_, _, _, _, a, b)| (a - b).abs() > 1e-5 * a.abs().max(b.abs()));
    let excluded = before - r.failures.len();
    if excluded > 0 {
        eprintln!("{excluded} failing blocks equal to float rounding not counted");
    }
    r
}

fn matches_mitsuba(name: &str) {
    let r = reference(name);
    let ours = Renders::render(&scene(name), None, PASSES, SPP_PER_PASS, 2000, r.block);
    assert_means_within(name, ours.mean(), r.mean, 0.01);
    assert_unbiased(name, &bias(&ours.blocks(16), &r.blocks(16)));
}

#[test]
fn phong_spheres_match_mitsuba() {
    matches_mitsuba("phong");
}

#[test]
fn blinn_spheres_match_mitsuba() {
    matches_mitsuba("blinn");
}

#[test]
fn ward_spheres_match_mitsuba() {
    matches_mitsuba("ward");
}

#[test]
fn cooktorrance_spheres_match_mitsuba() {
    matches_mitsuba("cooktorrance");
}

#[test]
fn the_bias_test_catches_a_wrong_normalization() {
    let r = reference("blinn");
    let xml = std::fs::read_to_string(root().join(scene("blinn"))).unwrap();
    let open = "<bsdf type=\"blinn\">";
    assert_eq!(xml.matches(open).count(), 15);
    let wrong = xml.replace(
        open,
        &format!("{open}<string name=\"normalization\" value=\"approximate\"/>"),
    );
    let ours = Renders::render(
        &scene("blinn"),
        Some(&wrong),
        PASSES,
        SPP_PER_PASS,
        2000,
        r.block,
    );
    let rep = bias(&ours.blocks(16), &r.blocks(16));
    print_report("blinn with (n+8)/(8π)", &rep);
    assert!(
        !rep.passed(),
        "the approximate Blinn normalization went undetected"
    );
}
