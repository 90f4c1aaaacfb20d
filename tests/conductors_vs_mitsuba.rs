//! `scenes/conductors.xml` (smooth and rough GGX/Beckmann gold, copper and aluminium spheres)
//! against the committed Mitsuba 3.9.1 reference (`validation/references/conductors.*`, made by
//! `validation/reference.py scenes/conductors.xml --spp 512 --passes 8`).
//!
//! luz renders 128 spp as 8 independent renders of 16 spp. Checks:
//! - the per-channel image mean agrees within 1%;
//! - a Welch t-test on every 16×16-pixel block and channel (180 tests) finds no bias at a
//!   familywise α = 0.01 (Bonferroni); both sides' variances come from their independent passes;
//! - the same test does detect the GGX row rendered with Beckmann's distribution instead.

use luz_tests::mitsuba::{Reference, Renders, assert_means_within, assert_unbiased, print_report};
use luz_validate::bias_test;

const PASSES: u64 = 8;
const SPP_PER_PASS: u32 = 16;
const SCENE: &str = "scenes/conductors.xml";

fn render(xml: Option<&str>, r: &Reference) -> Renders {
    Renders::render(SCENE, xml, PASSES, SPP_PER_PASS, 2000, r.block)
}

#[test]
fn conductors_match_mitsuba() {
    let r = Reference::load("conductors", SCENE);
    let ours = render(None, &r);
    assert_means_within("conductors", ours.mean(), r.mean, 0.01);
    assert_unbiased(
        "conductors",
        &bias_test(&ours.blocks(16), &r.blocks(16), 0.01),
    );

    // Power: the GGX row rendered with Beckmann normals (same α) must be caught.
    let xml = std::fs::read_to_string(luz_tests::root().join(SCENE)).unwrap();
    let ggx = r#"<string name="distribution" value="ggx"/>"#;
    assert_eq!(xml.matches(ggx).count(), 3);
    let swapped = xml.replace(ggx, r#"<string name="distribution" value="beckmann"/>"#);
    let wrong = render(Some(&swapped), &r);
    let report = bias_test(&wrong.blocks(16), &r.blocks(16), 0.01);
    print_report("GGX row as Beckmann", &report);
    assert!(!report.passed(), "Beckmann in place of GGX went undetected");
}
