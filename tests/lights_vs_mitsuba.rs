//! The scenes in `scenes/lights/` (spot, directional, envmap and textures) against their
//! committed Mitsuba 3.9.1 references (`validation/references/lights-*.{exr,json}`, made by
//! `validation/reference.py SCENE --spp 1024 --passes 16`).
//!
//! luz renders each as 16 independent renders of 16 spp. Checks, per scene:
//! - the per-channel image mean agrees within 1%;
//! - a Welch t-test on every 8×8-pixel block and channel (768 tests) finds no bias at a
//!   familywise α = 0.01 (Bonferroni), both sides' variances from independent passes;
//! - (spot) the same test catches a 3% dimmer light, so it has the power to see such errors.

use luz_render::image_io::read_exr;
use luz_tests::{json_field, render_loaded, root};
use luz_validate::{Blocks, bias_test, block_means, scene_hash, split_passes};

const PASSES: u64 = 16;
const SPP_PER_PASS: u32 = 16;

struct Reference {
    mean: [f64; 3],
    passes: Vec<Blocks>,
    block: u32,
}

fn reference(name: &str) -> Reference {
    let dir = root().join("validation/references");
    let scene = root().join(format!("scenes/lights/{name}.xml"));
    let json = std::fs::read_to_string(dir.join(format!("lights-{name}.json"))).unwrap();
    assert_eq!(
        json_field(&json, "scene_hash"),
        scene_hash(&scene).unwrap(),
        "the reference is stale: run validation/.venv/bin/python validation/reference.py \
         scenes/lights/{name}.xml --spp 1024 --passes 16 --out validation/references/lights-{name}.exr"
    );
    let passes: usize = json_field(&json, "passes").parse().unwrap();
    let block: u32 = json_field(&json, "block").parse().unwrap();
    let mean = read_exr(&dir.join(format!("lights-{name}.exr")))
        .unwrap()
        .channel_means();
    let stacked = read_exr(&dir.join(json_field(&json, "passes_exr"))).unwrap();
    Reference {
        mean,
        passes: split_passes(&stacked, passes).unwrap(),
        block,
    }
}

fn render_blocks(name: &str, xml: Option<&str>, block: u32) -> (Vec<Blocks>, [f64; 3]) {
    let dir = root().join("scenes/lights");
    let loaded = match xml {
        None => luz_scene::load_file(&dir.join(format!("{name}.xml")), &[]).unwrap(),
        Some(x) => luz_scene::load_str(x, name, &dir, &[]).unwrap(),
    };
    let mut means = [0.0; 3];
    let blocks = (0..PASSES)
        .map(|seed| {
            let out = render_loaded(&loaded, SPP_PER_PASS, 500 + seed);
            assert_eq!(out.stats.nonfinite, 0, "non-finite samples");
            let m = out.image.channel_means();
            for c in 0..3 {
                means[c] += m[c] / PASSES as f64;
            }
            block_means(&out.image, block)
        })
        .collect();
    (blocks, means)
}

/// Asserts the means and the block test; returns the reference for further checks.
fn matches_mitsuba(name: &str) -> Reference {
    let r = reference(name);
    let (ours, mean) = render_blocks(name, None, r.block);
    for (c, (m, rm)) in mean.iter().zip(r.mean).enumerate() {
        let rel = m / rm - 1.0;
        eprintln!(
            "{name} channel {c}: luz {m:.6} mitsuba {rm:.6} ({:+.3}%)",
            100.0 * rel
        );
        assert!(
            rel.abs() < 0.01,
            "{name}: channel {c} mean off by {:.3}%",
            100.0 * rel
        );
    }
    let report = bias_test(&ours, &r.passes, 0.01);
    eprintln!(
        "{name} bias test: {} tests, min p {:.3e} at {:?}, {} failures",
        report.tests,
        report.min_p,
        report.min_at,
        report.failures.len()
    );
    assert!(
        report.passed(),
        "{name}: biased blocks: {:?}",
        &report.failures[..report.failures.len().min(8)]
    );
    r
}

#[test]
fn spot_matches_mitsuba_and_a_dimmer_spot_is_caught() {
    let r = matches_mitsuba("spot");
    let xml = std::fs::read_to_string(root().join("scenes/lights/spot.xml")).unwrap();
    let bright = "\"40, 36, 30\"";
    assert!(xml.contains(bright));
    let dimmer = xml.replace(
        bright,
        &format!("\"{}, {}, {}\"", 40.0 * 0.97, 36.0 * 0.97, 30.0 * 0.97),
    );
    let (blocks, _) = render_blocks("spot", Some(&dimmer), r.block);
    let report = bias_test(&blocks, &r.passes, 0.01);
    eprintln!(
        "spot 3% dimmer: {} of {} tests fail (min p {:.3e})",
        report.failures.len(),
        report.tests,
        report.min_p
    );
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
