//! The stiff and extreme scenes of `scenes/stiff/` (validation/README.md): every one of them
//!
//! - has a Mitsuba reference: some `validation/references/*.json` names it in its `"scene"`
//!   field, so `tests/all_scenes_vs_mitsuba.rs` compares it with Mitsuba (a stiff scene without
//!   a reference is a failure here, not just a note there);
//! - renders at a few spp with every single camera sample finite and non-negative in all three
//!   channels (the renderer drops and counts non-finite samples, so this test traces the samples
//!   itself, through the loaded camera and integrator, to see negative ones too), its alpha in
//!   [0, 1]; and the renderer's own image of it has no NaN/Inf or negative pixel.

use luz_core::rng::Sampler;
use luz_render::integrator::Counters;
use luz_tests::{json_field, render_loaded, root};
use rayon::prelude::*;

/// Samples per pixel of the per-sample scan (cheap: a few seconds for all scenes).
const SPP: u32 = 8;
const SEED: u64 = 77;

/// `scenes/stiff/*.xml`, relative to the repository root, sorted.
fn stiff_scenes() -> Vec<String> {
    let dir = root().join("scenes/stiff");
    let mut out: Vec<String> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "xml"))
        .map(|p| format!("scenes/stiff/{}", p.file_name().unwrap().to_string_lossy()))
        .collect();
    out.sort();
    out
}

/// The `"scene"` of every reference JSON.
fn referenced_scenes() -> Vec<String> {
    let dir = root().join("validation/references");
    std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .map(|p| {
            let text =
                std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            json_field(&text, "scene").to_string()
        })
        .collect()
}

/// Why a sample's value is unacceptable, if it is.
fn bad_value(rgb: [f32; 3], alpha: f32) -> Option<&'static str> {
    if rgb.iter().any(|v| !v.is_finite()) {
        Some("non-finite radiance")
    } else if rgb.iter().any(|&v| v < 0.0) {
        Some("negative radiance")
    } else if !(0.0..=1.0).contains(&alpha) {
        Some("alpha outside [0, 1]")
    } else {
        None
    }
}

#[test]
fn the_sample_check_rejects_nan_inf_negative_and_bad_alpha() {
    assert_eq!(bad_value([0.0, 1.0, 1e30], 1.0), None);
    assert_eq!(bad_value([-0.0, 0.0, 0.0], 0.0), None);
    assert!(bad_value([f32::NAN, 0.0, 0.0], 1.0).is_some());
    assert!(bad_value([0.0, f32::INFINITY, 0.0], 1.0).is_some());
    assert!(bad_value([0.0, 0.0, -1e-30], 1.0).is_some());
    assert!(bad_value([0.0, 0.0, 0.0], f32::NAN).is_some());
    assert!(bad_value([0.0, 0.0, 0.0], 1.5).is_some());
}

#[test]
fn every_stiff_scene_has_a_mitsuba_reference() {
    let scenes = stiff_scenes();
    assert!(
        scenes.len() >= 4,
        "expected the stiff scenes in scenes/stiff/, found {scenes:?}"
    );
    let refs = referenced_scenes();
    let missing: Vec<&String> = scenes.iter().filter(|s| !refs.contains(s)).collect();
    assert!(
        missing.is_empty(),
        "stiff scenes without a Mitsuba reference in validation/references/ (make one with \
         validation/.venv/bin/python validation/reference.py SCENE --spp 1024 --passes 16): {missing:?}"
    );
}

#[test]
fn stiff_scenes_have_no_nan_inf_or_negative_samples() {
    let mut problems = Vec::new();
    for rel in stiff_scenes() {
        let t = std::time::Instant::now();
        let loaded =
            luz_scene::load_file(&root().join(&rel), &[]).unwrap_or_else(|e| panic!("{rel}: {e}"));
        let film = &loaded.sensor.film;
        let full = glam::Vec2::new(film.width as f32, film.height as f32);
        let rows: Vec<u32> = (film.crop_y..film.crop_y + film.crop_height).collect();
        // Per row: (samples checked, bad samples, the first few bad ones).
        let per_row: Vec<(u64, u64, Vec<String>)> = rows
            .par_iter()
            .map(|&y| {
                let mut counters = Counters::default();
                let (mut n, mut bad, mut first) = (0u64, 0u64, Vec::new());
                for x in film.crop_x..film.crop_x + film.crop_width {
                    for k in 0..SPP {
                        let stream = ((y as u64 * film.width as u64 + x as u64) << 32) | k as u64;
                        let mut sampler = Sampler::new(SEED, stream);
                        let pos = glam::Vec2::new(x as f32, y as f32) + sampler.next_2d();
                        let u_ap = sampler.next_2d();
                        let (ray, w) = loaded.sensor.camera.sample_ray(pos / full, u_ap);
                        let (l, alpha) =
                            loaded
                                .integrator
                                .li(&loaded.scene, ray, &mut sampler, &mut counters);
                        let l = l * w;
                        n += 1;
                        if let Some(why) = bad_value([l.x, l.y, l.z], alpha) {
                            bad += 1;
                            if first.len() < 3 {
                                first.push(format!(
                                    "pixel ({x}, {y}) sample {k}: {why} ({l:?}, alpha {alpha})"
                                ));
                            }
                        }
                    }
                }
                (n, bad, first)
            })
            .collect();
        let n: u64 = per_row.iter().map(|r| r.0).sum();
        let bad: u64 = per_row.iter().map(|r| r.1).sum();
        // The renderer's own image at the same spp: no dropped samples, no bad pixel.
        let out = render_loaded(&loaded, SPP, SEED);
        let bad_pixels = out
            .image
            .data
            .chunks(out.image.channels)
            .filter(|p| bad_value([p[0], p[1], p[2]], p.get(3).copied().unwrap_or(1.0)).is_some())
            .count();
        eprintln!(
            "{rel}: {}x{}, {n} samples traced, {bad} bad; renderer: {} NaN/Inf samples, {bad_pixels} bad pixels; {:.1} s",
            film.crop_width,
            film.crop_height,
            out.stats.nonfinite,
            t.elapsed().as_secs_f64()
        );
        if bad > 0 {
            let first: Vec<&String> = per_row.iter().flat_map(|r| &r.2).take(6).collect();
            problems.push(format!("{rel}: {bad} of {n} samples bad: {first:?}"));
        }
        if out.stats.nonfinite > 0 || bad_pixels > 0 {
            problems.push(format!(
                "{rel}: the renderer dropped {} NaN/Inf samples (first: {:?}) and wrote {bad_pixels} bad pixels",
                out.stats.nonfinite, out.stats.first_nonfinite
            ));
        }
    }
    assert!(
        problems.is_empty(),
        "{} problem(s):\n{}",
        problems.len(),
        problems.join("\n")
    );
}
