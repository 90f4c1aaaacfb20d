//! `scenes/conductors.xml` (smooth and rough GGX/Beckmann gold, copper and aluminium spheres)
//! against the committed Mitsuba 3.9.1 reference (`validation/references/conductors.*`, made by
//! `validation/reference.py scenes/conductors.xml --spp 512 --passes 8`).
//!
//! luz renders 128 spp as 8 independent renders of 16 spp. Checks:
//! - the per-channel image mean agrees within 1%;
//! - a Welch t-test on every 16×16-pixel block and channel (180 tests) finds no bias at a
//!   familywise α = 0.01 (Bonferroni); both sides' variances come from their independent passes;
//! - the same test does detect the GGX row rendered with Beckmann's distribution instead.

use luz_render::image_io::read_exr;
use luz_tests::{json_field, render_loaded, root};
use luz_validate::{Blocks, bias_test, block_means, coarsen, scene_hash, split_passes};

const PASSES: u64 = 8;
const SPP_PER_PASS: u32 = 16;
const NAME: &str = "conductors";

fn render_blocks(xml: &str, block: u32) -> (Vec<Blocks>, [f64; 3]) {
    let loaded = luz_scene::load_str(xml, "conductors.xml", &root().join("scenes"), &[])
        .unwrap_or_else(|e| panic!("{e}"));
    let mut means = [0.0; 3];
    let blocks = (0..PASSES)
        .map(|seed| {
            let out = render_loaded(&loaded, SPP_PER_PASS, 2000 + seed);
            assert_eq!(out.stats.nonfinite, 0, "NaN/Inf samples");
            let m = out.image.channel_means();
            for c in 0..3 {
                means[c] += m[c] / PASSES as f64;
            }
            block_means(&out.image, block)
        })
        .collect();
    (blocks, means)
}

#[test]
fn conductors_match_mitsuba() {
    let scene = root().join(format!("scenes/{NAME}.xml"));
    let dir = root().join("validation/references");
    let json = std::fs::read_to_string(dir.join(format!("{NAME}.json"))).expect("reference json");
    assert_eq!(
        json_field(&json, "scene_hash"),
        scene_hash(&scene).unwrap(),
        "the reference is stale: run validation/.venv/bin/python validation/reference.py \
         scenes/{NAME}.xml --spp 512 --passes 8"
    );
    let passes: usize = json_field(&json, "passes").parse().unwrap();
    let block: u32 = json_field(&json, "block").parse().unwrap();
    let reference = read_exr(&dir.join(format!("{NAME}.exr"))).unwrap();
    let stacked = read_exr(&dir.join(json_field(&json, "passes_exr"))).unwrap();
    let factor = (16 / block) as usize;
    let ref16: Vec<Blocks> = split_passes(&stacked, passes)
        .unwrap()
        .iter()
        .map(|b| coarsen(b, factor))
        .collect();
    let ref_mean = reference.channel_means();

    let xml = std::fs::read_to_string(&scene).unwrap();
    let (ours, our_mean) = render_blocks(&xml, block);
    for c in 0..3 {
        let rel = our_mean[c] / ref_mean[c] - 1.0;
        eprintln!(
            "channel {c}: luz {:.6} mitsuba {:.6} ({:+.3}%)",
            our_mean[c],
            ref_mean[c],
            100.0 * rel
        );
        assert!(
            rel.abs() < 0.01,
            "channel {c} mean differs by {:.3}%",
            100.0 * rel
        );
    }
    let ours16: Vec<Blocks> = ours.iter().map(|b| coarsen(b, factor)).collect();
    let report = bias_test(&ours16, &ref16, 0.01);
    eprintln!(
        "bias test: {} tests, min p {:.3e} at {:?}, {} failures",
        report.tests,
        report.min_p,
        report.min_at,
        report.failures.len()
    );
    assert!(
        report.passed(),
        "biased blocks: {:?}",
        &report.failures[..report.failures.len().min(8)]
    );

    // Power: the GGX row rendered with Beckmann normals (same α) must be caught.
    let ggx = r#"<string name="distribution" value="ggx"/>"#;
    assert_eq!(xml.matches(ggx).count(), 3);
    let swapped = xml.replace(ggx, r#"<string name="distribution" value="beckmann"/>"#);
    let (wrong, _) = render_blocks(&swapped, block);
    let wrong16: Vec<Blocks> = wrong.iter().map(|b| coarsen(b, factor)).collect();
    let report = bias_test(&wrong16, &ref16, 0.01);
    eprintln!(
        "GGX row as Beckmann: {} of {} tests fail (min p {:.3e})",
        report.failures.len(),
        report.tests,
        report.min_p
    );
    assert!(!report.passed(), "Beckmann in place of GGX went undetected");
}
