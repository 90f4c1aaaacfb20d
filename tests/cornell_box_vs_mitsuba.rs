//! `scenes/cornell-box.xml` against the committed Mitsuba 3.9.1 reference
//! (`validation/references/cornell-box.*`, made by `validation/reference.py`: 4096 spp as 16
//! independent passes).
//!
//! luz renders 256 spp as 16 independent renders of 16 spp. Checks:
//! - the per-channel image mean agrees within 1%;
//! - a Welch t-test on every 16×16-pixel block and channel (768 tests) finds no bias at a
//!   familywise α = 0.01 (Bonferroni); both sides' variances come from their independent passes;
//! - the same test does detect a 2% darkening of the white material at the same spp.

use luz_tests::mitsuba::{Reference, Renders, assert_means_within, assert_unbiased, print_report};
use luz_validate::bias_test;

const PASSES: u64 = 16;
const SPP_PER_PASS: u32 = 16;
const SCENE: &str = "scenes/cornell-box.xml";

fn render(xml: Option<&str>, r: &Reference) -> Renders {
    Renders::render(SCENE, xml, PASSES, SPP_PER_PASS, 1000, r.block)
}

#[test]
fn cornell_box_matches_mitsuba() {
    let r = Reference::load("cornell-box", SCENE);
    let ours = render(None, &r);
    assert_means_within("cornell-box", ours.mean(), r.mean, 0.01);
    assert_unbiased(
        "cornell-box",
        &bias_test(&ours.blocks(16), &r.blocks(16), 0.01),
    );

    // Power: the white material 2% darker must be caught at the same spp.
    let xml = std::fs::read_to_string(luz_tests::root().join(SCENE)).unwrap();
    let white = "0.885809, 0.698859, 0.666422";
    assert!(xml.contains(white));
    let darker = xml.replace(
        white,
        &format!(
            "{}, {}, {}",
            0.885809 * 0.98,
            0.698859 * 0.98,
            0.666422 * 0.98
        ),
    );
    let dark = render(Some(&darker), &r);
    let report = bias_test(&dark.blocks(16), &r.blocks(16), 0.01);
    print_report("white 2% darker", &report);
    assert!(
        !report.passed(),
        "a 2% darker white material went undetected"
    );
}
