//! The samplers' test scene, `scenes/features/sampler-multijitter.xml`, as tests/samplers.rs and
//! tests/sampler_sobol.rs use it: with a chosen sampler, against its Mitsuba reference.

use crate::mitsuba::{Reference, Renders, assert_means_within, assert_unbiased};
use crate::{render_loaded, root};
use luz_validate::{bias_test, rel_mse};

pub const SCENE: &str = "scenes/features/sampler-multijitter.xml";

/// The scene with its `$sampler` default set to `sampler`.
pub fn with(sampler: &str) -> String {
    let xml = std::fs::read_to_string(root().join(SCENE)).unwrap();
    let default = r#"<default name="sampler" value="multijitter"/>"#;
    assert!(xml.contains(default));
    xml.replace(
        default,
        &format!(r#"<default name="sampler" value="{sampler}"/>"#),
    )
}

/// 8 renders of 16 spp with `sampler` agree with the Mitsuba reference: per-channel means within
/// 1% and a Welch t-test on every 16×16 block and channel at a familywise α = 0.01.
pub fn assert_converges_to_mitsuba(sampler: &str) {
    let r = Reference::load("features-sampler-multijitter", SCENE);
    let ours = Renders::render(SCENE, Some(&with(sampler)), 8, 16, 500, r.block);
    assert_means_within(sampler, ours.mean(), r.mean, 0.01);
    assert_unbiased(sampler, &bias_test(&ours.blocks(16), &r.blocks(16), 0.01));
}

/// The mean relMSE against the reference of 2 renders (seeds 900, 901) with `sampler` at `spp`.
pub fn rel_mse_at(sampler: &str, spp: u32) -> f64 {
    let dir = root().join("validation/references");
    let reference =
        luz_render::image_io::read_exr(&dir.join("features-sampler-multijitter.exr")).unwrap();
    let path = root().join(SCENE);
    let loaded = luz_scene::load_str(
        &with(sampler),
        "sampler-multijitter.xml",
        path.parent().unwrap(),
        &[],
    )
    .unwrap_or_else(|e| panic!("{e}"));
    (0..2)
        .map(|s| {
            let out = render_loaded(&loaded, spp, 900 + s);
            assert_eq!(out.stats.nonfinite, 0);
            rel_mse(&out.image, &reference)
        })
        .sum::<f64>()
        / 2.0
}

/// A scene of one perspective sensor whose body is `inner` (a sampler's parameters).
pub fn load_sensor(inner: &str) -> Result<luz_scene::LoadedScene, String> {
    let xml = format!(
        "<scene version=\"3.0.0\">\n<sensor type=\"perspective\">\n{inner}\n</sensor>\n</scene>"
    );
    luz_scene::load_str(&xml, "test.xml", &root(), &[]).map_err(|e| e.to_string())
}
