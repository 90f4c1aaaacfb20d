//! `scenes/cornell-box.xml` against the committed Mitsuba 3.9.1 reference
//! (`validation/references/cornell-box.*`, made by `validation/reference.py`: 4096 spp as 16
//! independent passes).
//!
//! luz renders 256 spp as 16 independent renders of 16 spp. Checks:
//! - the per-channel image mean agrees within 1%;
//! - a Welch t-test on every 16×16-pixel block and channel (768 tests) finds no bias at a
//!   familywise α = 0.01 (Bonferroni); both sides' variances come from their independent passes;
//! - the same test does detect a 2% darkening of the white material at the same spp.

use luz_render::image_io::read_exr;
use luz_tests::{json_field, render_loaded, root};
use luz_validate::{Blocks, bias_test, block_means, coarsen, scene_hash, split_passes};
use std::path::Path;

const PASSES: u64 = 16;
const SPP_PER_PASS: u32 = 16;

struct Reference {
    mean: luz_render::image_io::Image,
    passes: Vec<Blocks>,
    block: u32,
}

fn reference(scene: &Path) -> Reference {
    let dir = root().join("validation/references");
    let json = std::fs::read_to_string(dir.join("cornell-box.json")).expect("reference json");
    assert_eq!(
        json_field(&json, "scene_hash"),
        scene_hash(scene).unwrap(),
        "the reference is stale: run validation/.venv/bin/python validation/reference.py scenes/cornell-box.xml"
    );
    let passes: usize = json_field(&json, "passes").parse().unwrap();
    let block: u32 = json_field(&json, "block").parse().unwrap();
    let mean = read_exr(&dir.join("cornell-box.exr")).unwrap();
    let stacked = read_exr(&dir.join(json_field(&json, "passes_exr"))).unwrap();
    Reference {
        mean,
        passes: split_passes(&stacked, passes).unwrap(),
        block,
    }
}

fn render_blocks(xml_override: Option<&str>, block: u32) -> (Vec<Blocks>, [f64; 3]) {
    let path = root().join("scenes/cornell-box.xml");
    let loaded = match xml_override {
        None => luz_scene::load_file(&path, &[]).unwrap(),
        Some(xml) => {
            luz_scene::load_str(xml, "cornell-box (modified)", &root().join("scenes"), &[]).unwrap()
        }
    };
    let mut means = [0.0; 3];
    let blocks = (0..PASSES)
        .map(|seed| {
            let out = render_loaded(&loaded, SPP_PER_PASS, 1000 + seed);
            assert_eq!(out.stats.nonfinite, 0);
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
fn cornell_box_matches_mitsuba() {
    let scene = root().join("scenes/cornell-box.xml");
    let r = reference(&scene);
    let factor = (16 / r.block) as usize;
    let ref16: Vec<Blocks> = r.passes.iter().map(|b| coarsen(b, factor)).collect();
    let ref_mean = r.mean.channel_means();

    let (ours, our_mean) = render_blocks(None, r.block);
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

    // Power: the white material 2% darker must be caught at the same spp.
    let xml = std::fs::read_to_string(&scene).unwrap();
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
    let (dark, _) = render_blocks(Some(&darker), r.block);
    let dark16: Vec<Blocks> = dark.iter().map(|b| coarsen(b, factor)).collect();
    let report = bias_test(&dark16, &ref16, 0.01);
    eprintln!(
        "darkened: {} of {} tests fail (min p {:.3e})",
        report.failures.len(),
        report.tests,
        report.min_p
    );
    assert!(
        !report.passed(),
        "a 2% darker white material went undetected"
    );
}
