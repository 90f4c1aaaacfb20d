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

use luz_render::image_io::{Image, read_exr};
use luz_tests::{json_field, render_loaded, root};
use luz_validate::{BiasReport, Blocks, bias_test, block_means, coarsen, scene_hash, split_passes};

const PASSES: u64 = 16;
const SPP_PER_PASS: u32 = 4;
const ALPHA: f64 = 0.01;

struct Reference {
    mean: Image,
    passes: Vec<Blocks>,
    block: u32,
}

fn reference(name: &str) -> Reference {
    let scene = root().join(format!("scenes/bsdfs/{name}-spheres.xml"));
    let dir = root().join("validation/references");
    let json =
        std::fs::read_to_string(dir.join(format!("{name}-spheres.json"))).expect("reference json");
    assert_eq!(
        json_field(&json, "scene_hash"),
        scene_hash(&scene).unwrap(),
        "the reference is stale: run validation/.venv/bin/python validation/reference.py \
         scenes/bsdfs/{name}-spheres.xml --spp 512 --passes 8 --out validation/references/{name}-spheres.exr"
    );
    let passes: usize = json_field(&json, "passes").parse().unwrap();
    let block: u32 = json_field(&json, "block").parse().unwrap();
    let mean = read_exr(&dir.join(format!("{name}-spheres.exr"))).unwrap();
    let stacked = read_exr(&dir.join(json_field(&json, "passes_exr"))).unwrap();
    Reference {
        mean,
        passes: split_passes(&stacked, passes).unwrap(),
        block,
    }
}

/// luz's independent renders of a scene (file or modified text) as 16×16 block means, and the
/// per-channel image mean.
fn render_blocks(name: &str, xml: Option<&str>, block: u32) -> (Vec<Blocks>, [f64; 3]) {
    let path = root().join(format!("scenes/bsdfs/{name}-spheres.xml"));
    let loaded = match xml {
        None => luz_scene::load_file(&path, &[]),
        Some(x) => luz_scene::load_str(x, "modified.xml", &root().join("scenes/bsdfs"), &[]),
    }
    .unwrap_or_else(|e| panic!("{e}"));
    let factor = (16 / block) as usize;
    let mut means = [0.0; 3];
    let blocks = (0..PASSES)
        .map(|seed| {
            let out = render_loaded(&loaded, SPP_PER_PASS, 2000 + seed);
            assert_eq!(out.stats.nonfinite, 0, "{name}: non-finite samples");
            let m = out.image.channel_means();
            for c in 0..3 {
                means[c] += m[c] / PASSES as f64;
            }
            coarsen(&block_means(&out.image, block), factor)
        })
        .collect();
    (blocks, means)
}

/// The bias test, less the blocks whose two means agree to float32 rounding: the constant
/// background (the environment seen directly) has zero variance on both sides, where any
/// rounding difference (here ~5e-8 relative) is "significant".
fn bias(ours: &[Blocks], reference: &[Blocks]) -> (BiasReport, usize) {
    let mut r = bias_test(ours, reference, ALPHA);
    let before = r.failures.len();
    r.failures
        .retain(|&(_, _, _, _, a, b)| (a - b).abs() > 1e-5 * a.abs().max(b.abs()));
    let excluded = before - r.failures.len();
    (r, excluded)
}

fn report(label: &str, (r, excluded): &(BiasReport, usize)) {
    eprintln!(
        "{label}: {} tests, min p {:.3e} at {:?}, {} failures ({excluded} more at blocks equal to \
         float rounding)",
        r.tests,
        r.min_p,
        r.min_at,
        r.failures.len()
    );
}

fn matches_mitsuba(name: &str) {
    let r = reference(name);
    let factor = (16 / r.block) as usize;
    let ref16: Vec<Blocks> = r.passes.iter().map(|b| coarsen(b, factor)).collect();
    let ref_mean = r.mean.channel_means();
    let (ours, our_mean) = render_blocks(name, None, r.block);
    for c in 0..3 {
        let rel = our_mean[c] / ref_mean[c] - 1.0;
        eprintln!(
            "{name} channel {c}: luz {:.6} mitsuba {:.6} ({:+.3}%)",
            our_mean[c],
            ref_mean[c],
            100.0 * rel
        );
        assert!(
            rel.abs() < 0.01,
            "{name}: channel {c} mean differs by {:.3}%",
            100.0 * rel
        );
    }
    let out = bias(&ours, &ref16);
    report(name, &out);
    let rep = out.0;
    assert!(
        rep.passed(),
        "{name}: biased blocks (x, y, channel, p, luz, mitsuba): {:?}",
        &rep.failures[..rep.failures.len().min(8)]
    );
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
    let factor = (16 / r.block) as usize;
    let ref16: Vec<Blocks> = r.passes.iter().map(|b| coarsen(b, factor)).collect();
    let xml = std::fs::read_to_string(root().join("scenes/bsdfs/blinn-spheres.xml")).unwrap();
    let open = "<bsdf type=\"blinn\">";
    assert_eq!(xml.matches(open).count(), 15);
    let wrong = xml.replace(
        open,
        &format!("{open}<string name=\"normalization\" value=\"approximate\"/>"),
    );
    let (ours, _) = render_blocks("blinn", Some(&wrong), r.block);
    let rep = bias(&ours, &ref16);
    report("blinn with (n+8)/(8π)", &rep);
    assert!(
        !rep.0.passed(),
        "the approximate Blinn normalization went undetected"
    );
}
