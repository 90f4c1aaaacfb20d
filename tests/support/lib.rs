//! Helpers shared by the workspace-level tests in `tests/`: rendering a scene file or string
//! with a given spp and seed, straight through the library (no CLI, no files written).

pub mod mitsuba;
pub mod sampler_scene;

use luz_render::image_io::Image;
use luz_render::renderer::{Output, Settings, render};
use luz_render::samples::Samples;
use std::path::{Path, PathBuf};

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn render_loaded(loaded: &luz_scene::LoadedScene, spp: u32, seed: u64) -> Output {
    let settings = Settings {
        samples: Samples::first(spp),
        seed,
        sampler: &loaded.sensor.sampler,
        time_limit: None,
        cancel: None,
        progress: None,
        lanes: true,
    };
    render(
        &loaded.scene,
        &*loaded.sensor.camera,
        &*loaded.integrator,
        &loaded.sensor.film,
        &settings,
    )
}

/// Loads and renders a scene file; panics with the loader's message on error.
pub fn render_file(path: &Path, defines: &[(&str, &str)], spp: u32, seed: u64) -> Output {
    let defines: Vec<(String, String)> = defines
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let loaded = luz_scene::load_file(path, &defines).unwrap_or_else(|e| panic!("{e}"));
    render_loaded(&loaded, spp, seed)
}

/// Loads and renders a scene given as a string (files resolve against the repository root).
pub fn render_str(xml: &str, spp: u32, seed: u64) -> Output {
    let loaded =
        luz_scene::load_str(xml, "test.xml", &root(), &[]).unwrap_or_else(|e| panic!("{e}"));
    render_loaded(&loaded, spp, seed)
}

/// Mean and standard error of the mean of a pixel set over `images` independent renders.
pub fn mean_and_stderr(
    images: &[Image],
    select: impl Fn(u32, u32) -> bool,
    channel: usize,
) -> (f64, f64) {
    let per: Vec<f64> = images
        .iter()
        .map(|img| {
            let (mut s, mut n) = (0.0, 0usize);
            for y in 0..img.height {
                for x in 0..img.width {
                    if select(x, y) {
                        s += img.pixel(x, y)[channel] as f64;
                        n += 1;
                    }
                }
            }
            s / n as f64
        })
        .collect();
    let k = per.len() as f64;
    let m = per.iter().sum::<f64>() / k;
    let var = per.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (k - 1.0);
    (m, (var / k).sqrt())
}

/// The value of `key` in a reference's JSON (as `validation/reference.py` writes it: flat,
/// one key per line), without quotes; panics if the key is missing.
pub fn json_field<'a>(json: &'a str, key: &str) -> &'a str {
    let k = format!("\"{key}\":");
    let at = json
        .find(&k)
        .unwrap_or_else(|| panic!("reference json has no {key}"))
        + k.len();
    json[at..]
        .trim_start()
        .split([',', '\n', '}'])
        .next()
        .unwrap()
        .trim()
        .trim_matches('"')
}
