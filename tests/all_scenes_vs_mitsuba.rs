//! The quick cross-check against Mitsuba 3: every reference in `validation/references/*.json`
//! (made by `validation/reference.py`) against a low-spp luz render of its scene.
//!
//! For each reference:
//! - its scene file must exist and its `scene_hash` must equal `luz_validate::scene_hash` of the
//!   scene now (otherwise the reference is stale and the failure prints the command that
//!   re-renders it); nothing is skipped;
//! - luz renders the scene with the reference's `-D` defines (so at the reference's resolution —
//!   block grids must coincide; scenes that want a cheap reference declare `$res`/`$spp`
//!   defaults and the reference is made at a small `-D res=…`) as `PASSES` independent renders
//!   (seeds 1000…), at an spp per pass chosen from a 1-spp probe's ray count so each scene costs
//!   about `RAY_BUDGET` rays (4·10⁶: about 4 s a scene, a minute for 17 scenes on 2 busy cores);
//! - no sample may be NaN/Inf (every scene, the stiff ones of `scenes/stiff/` included);
//! - the block bias test (`luz_validate::bias_test`, Welch t-test per 16×16-pixel block and
//!   channel, both sides' variances from their independent passes) at a familywise α = 0.01,
//!   Bonferroni-corrected over all blocks and channels of all scenes together;
//! - the per-channel image mean (the mean of the blocks, same pixels on both sides) agrees within
//!   the noise: a Welch test of the per-pass means, α = 0.01 Bonferroni over all channels of all
//!   scenes; the printed tolerance is 4 combined standard errors.
//!
//! Scenes in `scenes/` that no reference names are listed on stderr but do not fail the test:
//! references need Mitsuba (not available where tests run), scenes are committed before their
//! references by design, and some scenes exist for luz-only tests. `validation/README.md`
//! documents the convention; `validation/report.py` renders the missing references.

use luz_tests::{render_loaded, root};
use luz_validate::{Blocks, bias_test, block_means, coarsen, scene_hash, split_passes, welch_p};
use std::path::{Path, PathBuf};

const ALPHA: f64 = 0.01;
const PASSES: usize = 8;
/// Side of the test blocks in pixels (a multiple of every reference's block).
const TEST_BLOCK: u32 = 16;
/// luz samples per scene (all passes), before rounding the spp per pass.
/// Rays luz may trace per scene (all passes), before rounding the spp per pass; a 1-spp probe
/// render measures the scene's rays per sample (deterministic, unlike a timing).
const RAY_BUDGET: f64 = 4e6;
const MIN_SPP_PER_PASS: u32 = 2;
const MAX_SPP_PER_PASS: u32 = 64;
/// Block means closer than this (relative) are equal: float32 rounding in constant regions (a
/// uniform sky) gives both sides near-zero variances, and the t-test would call 1e-7 a bias.
const EQUAL_REL: f64 = 1e-5;

/// The value of `"key": value` in a flat JSON object written by reference.py.
fn json_field<'a>(json: &'a str, key: &str) -> Option<&'a str> {
    let k = format!("\"{key}\":");
    let at = json.find(&k)? + k.len();
    Some(
        json[at..]
            .trim_start()
            .split([',', '\n', '}'])
            .next()?
            .trim()
            .trim_matches('"'),
    )
}

/// The `"defines": {"k": "v", …}` object as pairs.
fn json_defines(json: &str) -> Vec<(String, String)> {
    let Some(at) = json.find("\"defines\":") else {
        return Vec::new();
    };
    let rest = &json[at..];
    let (Some(open), Some(close)) = (rest.find('{'), rest.find('}')) else {
        return Vec::new();
    };
    rest[open + 1..close]
        .split(',')
        .filter_map(|kv| {
            let (k, v) = kv.split_once(':')?;
            let unq = |s: &str| s.trim().trim_matches('"').to_string();
            Some((unq(k), unq(v)))
        })
        .filter(|(k, _)| !k.is_empty())
        .collect()
}

struct Case {
    name: String,
    scene: PathBuf,
    defines: Vec<(String, String)>,
    passes: Vec<Blocks>,
    factor: usize,
    width: u32,
    height: u32,
}

fn rerender_command(json: &str, scene_rel: &str, name: &str) -> String {
    let mut cmd = format!(
        "validation/.venv/bin/python validation/reference.py {scene_rel} --spp {} --passes {} --out validation/references/{name}.exr",
        json_field(json, "spp").unwrap_or("1024"),
        json_field(json, "passes").unwrap_or("16"),
    );
    for (k, v) in json_defines(json) {
        cmd += &format!(" -D {k}={v}");
    }
    cmd
}

/// Reads and checks one reference; `Err` says why it cannot be used.
fn load_case(json_path: &Path) -> Result<Case, String> {
    let name = json_path
        .file_stem()
        .unwrap()
        .to_string_lossy()
        .into_owned();
    let json = std::fs::read_to_string(json_path).map_err(|e| format!("{name}: {e}"))?;
    let field = |k: &str| json_field(&json, k).ok_or_else(|| format!("{name}: json has no {k}"));
    let scene_rel = field("scene")?.to_string();
    let scene = root().join(&scene_rel);
    if !scene.is_file() {
        return Err(format!(
            "{name}: the reference's scene {scene_rel} does not exist (moved? re-run reference.py on its new path, or delete the reference)"
        ));
    }
    let hash = scene_hash(&scene)?;
    if field("scene_hash")? != hash {
        return Err(format!(
            "{name}: the reference is stale ({scene_rel} changed since it was rendered); re-render it with: {}",
            rerender_command(&json, &scene_rel, &name)
        ));
    }
    let passes: usize = field("passes")?
        .parse()
        .map_err(|e| format!("{name}: {e}"))?;
    let block: u32 = field("block")?
        .parse()
        .map_err(|e| format!("{name}: {e}"))?;
    let width: u32 = field("width")?
        .parse()
        .map_err(|e| format!("{name}: {e}"))?;
    let height: u32 = field("height")?
        .parse()
        .map_err(|e| format!("{name}: {e}"))?;
    if !TEST_BLOCK.is_multiple_of(block) {
        return Err(format!(
            "{name}: reference block {block} does not divide {TEST_BLOCK}"
        ));
    }
    let stacked_path = json_path.with_file_name(field("passes_exr")?);
    let stacked = luz_render::image_io::read_exr(&stacked_path)?;
    let factor = (TEST_BLOCK / block) as usize;
    let passes = split_passes(&stacked, passes)?
        .iter()
        .map(|b| coarsen(b, factor))
        .collect();
    Ok(Case {
        name,
        scene,
        // `ref_*` defines condition the scene for Mitsuba only (validation/README.md); luz
        // renders the scene's own defaults for them.
        defines: json_defines(&json)
            .into_iter()
            .filter(|(k, _)| !k.starts_with("ref_"))
            .collect(),
        passes,
        factor,
        width,
        height,
    })
}

/// Per-pass mean of each channel over the blocks (the same pixels on both sides).
fn pass_means(passes: &[Blocks]) -> Vec<[f64; 3]> {
    passes
        .iter()
        .map(|b| {
            let n = b.means.len() as f64;
            std::array::from_fn(|c| b.means.iter().map(|m| m[c]).sum::<f64>() / n)
        })
        .collect()
}

fn mean_var(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let m = xs.iter().sum::<f64>() / n;
    (
        m,
        xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0),
    )
}

/// Every scene file under `scenes/`, relative to the repository root.
fn scene_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            scene_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "xml") {
            out.push(p.strip_prefix(root()).unwrap_or(&p).to_path_buf());
        }
    }
}

/// Known disagreements with the reference, each with its evidence or its open question. Their
/// scenes still render here (zero NaN/Inf is asserted), but a disagreement is expected;
/// agreement means the entry is stale and fails the test.
const WRONG_REFERENCES: &[(&str, &str)] = &[
    (
        "media-dense",
        "Mitsuba is low: its ray offset (1 + max|p|)·RayEpsilon, RayEpsilon = 1500·2^-24 = \
         8.9e-5, moves a ray that enters the null sphere 1.8e-4 inwards, so the outer 0.036 mean \
         free paths (σt 200) are skipped on the way in but not on the way out. Single scattering of \
         a directional light in the same sphere (max_depth 2) against a double-precision \
         quadrature (0.040085 in R): Mitsuba scalar_rgb 0.038639 (−3.6%, predicted \
         e^(−200·1.79e-4) = −3.5%), llvm_ad_rgb 0.038677; scaled ×10 with σt 20: −1.9% \
         (predicted −1.95%); ×0.1 with σt 2000: −18.5% (predicted −17.9%); luz −0.06%, −0.02%, \
         −0.4% (its offset is 2^-19·(1+max|p|), 23× smaller; tests/media_single_scatter.rs). \
         This scene, 8×128 spp each side: Mitsuba llvm G/B 0.068378/0.065570 at scale 1, \
         0.068450/0.065664 scaled ×10 (σt 20; stderr 1.4e-5/7e-6); luz 0.068523/0.065757 at \
         both scales; extrapolating Mitsuba's two scales to zero offset gives 0.068514/0.065748",
    ),
    (
        "mixed-scales",
        "Mitsuba 3.9.1 scalar_rgb is 9% below the closed-form irradiance ρL·r²/(r²+h²) under the \
     millimetre disk light (0.3625 vs 0.4 at the pixel below its centre); luz gives 0.3994 — \
     tests/stiff_analytic.rs checks luz against the closed form instead",
    ),
];

#[test]
fn every_scene_with_a_reference_matches_mitsuba() {
    let t0 = std::time::Instant::now();
    let dir = root().join("validation/references");
    let mut jsons: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("validation/references exists")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    jsons.sort();
    assert!(!jsons.is_empty(), "no references in {}", dir.display());

    let mut failures = Vec::new();
    let mut cases = Vec::new();
    for j in &jsons {
        match load_case(j) {
            Ok(c) => cases.push(c),
            Err(e) => failures.push(e),
        }
    }

    // Scenes without a reference: reported, not failed (see the module doc).
    let mut scenes = Vec::new();
    scene_files(&root().join("scenes"), &mut scenes);
    scenes.sort();
    let covered: Vec<PathBuf> = jsons
        .iter()
        .filter_map(|j| {
            let t = std::fs::read_to_string(j).ok()?;
            json_field(&t, "scene").map(PathBuf::from)
        })
        .collect();
    // Fragments that other scenes <include> are not scenes of their own.
    let included: Vec<PathBuf> = scenes
        .iter()
        .flat_map(|s| luz_validate::scene_files_used(&root().join(s)).unwrap_or_default())
        .collect();
    for s in &scenes {
        let fragment = root()
            .join(s)
            .canonicalize()
            .is_ok_and(|p| included.contains(&p));
        if !covered.contains(s) && !fragment {
            eprintln!(
                "note: {} has no Mitsuba reference (make one with validation/.venv/bin/python validation/reference.py {} --spp 1024)",
                s.display(),
                s.display()
            );
        }
    }

    // Bonferroni over every block and channel of every scene (and, separately, every channel
    // mean of every scene).
    let total_tests: usize = cases
        .iter()
        .map(|c| c.passes[0].means.len() * 3)
        .sum::<usize>()
        .max(1);
    let mean_threshold = ALPHA / (3 * cases.len().max(1)) as f64;
    eprintln!(
        "{} references, {} usable; {total_tests} block tests at alpha {ALPHA} (each at {:.2e})",
        jsons.len(),
        cases.len(),
        ALPHA / total_tests as f64
    );

    for c in &cases {
        let t = std::time::Instant::now();
        let failures_before = failures.len();
        let loaded = match luz_scene::load_file(&c.scene, &c.defines) {
            Ok(l) => l,
            Err(e) => {
                failures.push(format!("{}: luz cannot load the scene: {e}", c.name));
                continue;
            }
        };
        let film = &loaded.sensor.film;
        if (film.crop_width, film.crop_height) != (c.width, c.height) {
            failures.push(format!(
                "{}: luz renders {}x{}, the reference is {}x{}",
                c.name, film.crop_width, film.crop_height, c.width, c.height
            ));
            continue;
        }
        let pixels = (c.width * c.height) as f64;
        let probe = render_loaded(&loaded, 1, 999);
        let rays_per_sample = (probe.stats.rays as f64 / pixels).max(1.0);
        let spp = ((RAY_BUDGET / (rays_per_sample * pixels * PASSES as f64)) as u32 / 2 * 2)
            .clamp(MIN_SPP_PER_PASS, MAX_SPP_PER_PASS);
        let mut nonfinite = probe.stats.nonfinite;
        let ours: Vec<Blocks> = (0..PASSES)
            .map(|k| {
                let out = render_loaded(&loaded, spp, 1000 + k as u64);
                nonfinite += out.stats.nonfinite;
                coarsen(
                    &block_means(&out.image, TEST_BLOCK / c.factor as u32),
                    c.factor,
                )
            })
            .collect();
        if nonfinite > 0 {
            failures.push(format!(
                "{}: {nonfinite} NaN/Inf samples in {PASSES} x {spp} spp",
                c.name
            ));
        }
        let alpha_scene = ALPHA * (c.passes[0].means.len() * 3) as f64 / total_tests as f64;
        let mut report = bias_test(&ours, &c.passes, alpha_scene);
        report
            .failures
            .retain(|f| (f.4 - f.5).abs() > EQUAL_REL * f.4.abs().max(f.5.abs()));
        let (ma, mb) = (pass_means(&ours), pass_means(&c.passes));
        let mut mean_text = String::new();
        for ch in 0..3 {
            let (a, va) = mean_var(&ma.iter().map(|m| m[ch]).collect::<Vec<_>>());
            let (b, vb) = mean_var(&mb.iter().map(|m| m[ch]).collect::<Vec<_>>());
            let p = welch_p(a, va, ma.len(), b, vb, mb.len());
            let tol = 4.0 * (va / ma.len() as f64 + vb / mb.len() as f64).sqrt();
            mean_text += &format!(
                " {}: {a:.5} vs {b:.5} ({:+.2}%, tol {:.2}%, p {p:.2e})",
                ["R", "G", "B"][ch],
                100.0 * (a / b - 1.0),
                100.0 * tol / b.abs().max(1e-12)
            );
            if p < mean_threshold {
                failures.push(format!(
                    "{}: channel {ch} mean luz {a:.6} vs Mitsuba {b:.6} ({:+.3}%), p = {p:.2e} < {mean_threshold:.2e}",
                    c.name,
                    100.0 * (a / b - 1.0)
                ));
            }
        }
        eprintln!(
            "{}: {}x{}, {rays_per_sample:.1} rays/sample, {PASSES} x {spp} spp in {:.1} s; {} block tests, min p {:.2e} at {:?}, {} biased;{mean_text}",
            c.name,
            c.width,
            c.height,
            t.elapsed().as_secs_f64(),
            report.tests,
            report.min_p,
            report.min_at,
            report.failures.len()
        );
        if !report.passed() {
            failures.push(format!(
                "{}: {} of {} blocks biased (16-px blocks: x, y, channel, p, luz, Mitsuba): {:?}",
                c.name,
                report.failures.len(),
                report.tests,
                &report.failures[..report.failures.len().min(6)]
            ));
        }
        if let Some((_, why)) = WRONG_REFERENCES.iter().find(|(n, _)| *n == c.name) {
            let disagreements: Vec<String> = failures.drain(failures_before..).collect();
            if disagreements.iter().any(|f| f.contains("NaN/Inf")) {
                failures.extend(disagreements);
            } else if disagreements.is_empty() {
                failures.push(format!(
                    "{}: now agrees with its reference; remove it from WRONG_REFERENCES",
                    c.name
                ));
            } else {
                eprintln!(
                    "{}: disagrees as expected (known-wrong reference: {why})",
                    c.name
                );
            }
        }
    }
    eprintln!("total {:.1} s", t0.elapsed().as_secs_f64());
    assert!(
        failures.is_empty(),
        "{} problem(s):\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn the_json_readers_understand_reference_py_output() {
    let json = "{\n  \"spp\": 1024,\n  \"scene\": \"scenes/a b.xml\",\n  \"defines\": {\n    \"res\": \"64\",\n    \"spp\": \"8\"\n  },\n  \"block\": 8\n}\n";
    assert_eq!(json_field(json, "spp"), Some("1024"));
    assert_eq!(json_field(json, "scene"), Some("scenes/a b.xml"));
    assert_eq!(json_field(json, "block"), Some("8"));
    assert_eq!(json_field(json, "missing"), None);
    assert_eq!(
        json_defines(json),
        vec![
            ("res".to_string(), "64".to_string()),
            ("spp".to_string(), "8".to_string())
        ]
    );
    assert!(json_defines("{\"defines\": {}}").is_empty());
    assert!(rerender_command(json, "scenes/x.xml", "x").ends_with(" -D res=64 -D spp=8"));
}

#[test]
fn stale_and_orphaned_references_are_failures_that_say_what_to_do() {
    let dir = std::env::temp_dir().join(format!("luz-allscenes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, scene: &str, hash: &str| {
        let p = dir.join(format!("{name}.json"));
        std::fs::write(
            &p,
            format!(
                "{{\n  \"spp\": 256,\n  \"passes\": 8,\n  \"scene\": \"{scene}\",\n  \"scene_hash\": \"{hash}\",\n  \"defines\": {{\n    \"res\": \"32\"\n  }},\n  \"block\": 8\n}}\n"
            ),
        )
        .unwrap();
        p
    };
    let stale = load_case(&write("stale", "scenes/cornell-box.xml", "0123"))
        .err()
        .expect("a wrong scene hash is stale");
    assert!(stale.contains("stale"), "{stale}");
    assert!(
        stale.contains(
            "validation/reference.py scenes/cornell-box.xml --spp 256 --passes 8 --out validation/references/stale.exr -D res=32"
        ),
        "{stale}"
    );
    let orphan = load_case(&write("orphan", "scenes/no-such-scene.xml", "0123"))
        .err()
        .expect("a missing scene is a failure");
    assert!(orphan.contains("does not exist"), "{orphan}");
    let _ = std::fs::remove_dir_all(&dir);
}
