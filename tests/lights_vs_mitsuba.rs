//! The scenes in `scenes/lights/` (spot, directional, envmap and textures) against their
//! committed Mitsuba 3.9.1 references (`validation/references/lights-*.{exr,json}`, made by
//! `validation/reference.py SCENE --spp 1024 --passes 16`).
//!
//! luz renders each as 16 independent renders of 16 spp. Checks, per scene:
//! - the per-channel image mean agrees within 1%;
//! - a Welch t-test on every 8×8-pixel block and channel (768 tests) finds no bias at a
//!   familywise α = 0.01 (Bonferroni), both sides' variances from independent passes;
//! - (spot) the same test catches a 3% dimmer light, so it has the power to see such errors.

use luz_tests::mitsuba::{Reference, Renders, assert_means_within, assert_unbiased, print_report};
use luz_tests::root;
use luz_validate::bias_test;

const PASSES: u64 = 16;
const SPP_PER_PASS: u32 = 16;

fn scene(name: &str) -> String {
    format!("scenes/lights/{name}.xml")
}

fn render(name: &str, xml: Option<&str>, r: &Reference) -> Renders {
    Renders::render(&scene(name), xml, PASSES, SPP_PER_PASS, 500, r.block)
}

/// Asserts the means and the block test; returns the reference for further checks.
fn matches_mitsuba(name: &str) -> Reference {
    let r = Reference::load(&format!("lights-{name}"), &scene(name));
    let ours = render(name, None, &r);
    assert_means_within(name, ours.mean(), r.mean, 0.01);
    assert_unbiased(name, &bias_test(&ours.blocks(r.block), &r.passes, 0.01));
    r
}

#[test]
fn spot_matches_mitsuba_and_a_dimmer_spot_is_caught() {
    let r = matches_mitsuba("spot");
    let xml = std::fs::read_to_string(root().join(scene("spot"))).unwrap();
    let bright = "\"40, 36, 30\"";
    assert!(xml.contains(bright));
    let dimmer = xml.replace(
        bright,
        &format!("\"{}, {}, {}\"", 40.0 * 0.97, 36.0 * 0.97, 30.0 * 0.97),
    );
    let dim = render("spot", Some(&dimmer), &r);
    let report = bias_test(&dim.blocks(r.block), &r.passes, 0.01);
    print_report("spot 3% dimmer", &report);
    assert!(!report.passed(), "a 3% dimmer spot light went undetected");
}

#[test]
fn directional_matches_mitsuba() {
    matches_mitsuba("directional");
}

#[test]
fn envmap_matches_mitsuba() {
    matches_mitsuba("envmap");
}

#[test]
fn textures_match_mitsuba() {
    matches_mitsuba("textures");
}
