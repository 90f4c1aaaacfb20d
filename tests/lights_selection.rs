//! Emitter selection half uniform, half in proportion to power (`Emitter::power`; the scene's discrete CDF in
//! `Scene::sample_emitter` / `Scene::emitter_pdf`) against uniform selection.
//!
//! `scenes/lights/many-lights.xml` has 24 point lights whose intensities span a factor 1000, a
//! spot and a dim directional light. At equal spp (16, four seeds each), power selection must
//! give a clearly lower relMSE against the Mitsuba 3.9.1 reference (1024 spp) than uniform
//! selection, and both must be unbiased (their means agree with the reference within 2%).

use luz_render::image_io::read_exr;
use luz_tests::{render_loaded, root};
use luz_validate::rel_mse;

#[test]
fn power_selection_beats_uniform_on_many_lights() {
    let path = root().join("scenes/lights/many-lights.xml");
    let reference = read_exr(&root().join("validation/references/lights-many-lights.exr")).unwrap();
    let ref_mean = reference.channel_means();
    let mut loaded = luz_scene::load_file(&path, &[]).unwrap();
    let mut result = Vec::new();
    for uniform in [true, false] {
        loaded.scene.set_uniform_emitter_selection(uniform);
        let (mut err, mut mean) = (0.0, [0.0; 3]);
        for seed in 0..4 {
            let out = render_loaded(&loaded, 16, 70 + seed);
            assert_eq!(out.stats.nonfinite, 0);
            err += rel_mse(&out.image, &reference) / 4.0;
            let m = out.image.channel_means();
            for c in 0..3 {
                mean[c] += m[c] / 4.0;
            }
        }
        for c in 0..3 {
            let rel = mean[c] / ref_mean[c] - 1.0;
            assert!(
                rel.abs() < 0.02,
                "uniform={uniform}: channel {c} off by {:.2}%",
                100.0 * rel
            );
        }
        eprintln!(
            "uniform selection: {uniform}: relMSE {err:.5}, mean {mean:?} (reference {ref_mean:?})"
        );
        result.push(err);
    }
    let (uniform, power) = (result[0], result[1]);
    eprintln!("relMSE ratio power/uniform: {:.3}", power / uniform);
    assert!(
        power < 0.7 * uniform,
        "power selection relMSE {power} vs uniform {uniform}"
    );
}

#[test]
fn selection_probabilities_follow_power() {
    // Two point lights of intensity 1 and 3 and a spot: pmf ∝ 4π·I and I·∫f dω.
    let xml = r#"<scene version="3.0.0">
        <sensor type="perspective"><film type="hdrfilm"><integer name="width" value="4"/><integer name="height" value="4"/></film></sensor>
        <shape type="sphere"/>
        <emitter type="point"><point name="position" value="0, 0, 3"/><float name="intensity" value="1"/></emitter>
        <emitter type="point"><point name="position" value="0, 0, -3"/><float name="intensity" value="3"/></emitter>
        <emitter type="spot"><float name="intensity" value="4"/><float name="cutoff_angle" value="90"/><float name="exponent" value="0"/></emitter>
    </scene>"#;
    let mut loaded = luz_scene::load_str(xml, "pmf.xml", &root(), &[]).unwrap();
    // A hard-edged hemisphere of intensity 4 has the power of a point light of intensity 2;
    // the selection is half uniform, half by power (defensive mixing).
    let want = [1.0 / 6.0, 3.0 / 6.0, 2.0 / 6.0].map(|x: f32| 0.5 / 3.0 + 0.5 * x);
    for (e, w) in want.iter().enumerate() {
        let p = loaded.scene.emitter_selection_pmf(e as u32);
        assert!((p - w).abs() < 2e-3, "emitter {e}: pmf {p}, want {w}");
    }
    loaded.scene.set_uniform_emitter_selection(true);
    for e in 0..3 {
        assert!((loaded.scene.emitter_selection_pmf(e) - 1.0 / 3.0).abs() < 1e-6);
    }
    // The selection draws with those probabilities.
    loaded.scene.set_uniform_emitter_selection(false);
    let r = luz_core::emitter::RefPoint {
        p: glam::Vec3::new(2.0, 0.0, 0.0),
        n: glam::Vec3::ZERO,
    };
    let n = 60_000;
    let mut counts = [0usize; 3];
    for k in 0..n {
        let u = (k as f32 + 0.5) / n as f32;
        if let Some(s) = loaded.scene.sample_emitter(&r, glam::Vec2::new(u, 0.5)) {
            let e = if s.p.z > 1.0 {
                0
            } else if s.p.z < -1.0 {
                1
            } else {
                2
            };
            counts[e] += 1;
        }
    }
    // Stratified u: the counts are exact up to rounding. (Emitter 2, at the origin looking
    // along +z, sees (2, 0, 0) exactly on its 90° cutoff and gives no sample there.)
    assert!(
        (counts[0] as f64 / n as f64 - want[0] as f64).abs() < 1e-3,
        "{counts:?}"
    );
    assert!(
        (counts[1] as f64 / n as f64 - want[1] as f64).abs() < 1e-3,
        "{counts:?}"
    );
}
