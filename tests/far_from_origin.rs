//! Robustness far from the origin: the same scene translated by 2·10⁴ units renders the same
//! image within noise — no self-intersection acne, no black spheres, no light leaking through.
//! Compared block by block with the bias test (α = 0.01, Bonferroni-corrected).

use luz_tests::render_str;
use luz_validate::{bias_test, block_means};

fn scene(offset: [f64; 3]) -> String {
    let [ox, oy, oz] = offset;
    let t = format!(r#"<translate x="{ox}" y="{oy}" z="{oz}"/>"#);
    format!(
        r#"<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="6"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0, 1.2, 4.5" target="0, 0.3, 0" up="0, 1, 0"/>{t}</transform>
        <film type="hdrfilm"><integer name="width" value="48"/><integer name="height" value="48"/></film>
    </sensor>
    <bsdf type="diffuse" id="grey"><rgb name="reflectance" value="0.7"/></bsdf>
    <shape type="rectangle">
        <transform name="to_world"><rotate x="1" angle="-90"/><scale value="3"/>{t}</transform>
        <ref id="grey"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="-0.8" y="0.5" z="0"/><float name="radius" value="0.5"/>
        <transform name="to_world">{t}</transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.3, 0.2"/></bsdf>
    </shape>
    <shape type="cube">
        <transform name="to_world"><scale value="0.4"/><rotate y="1" angle="30"/><translate x="0.8" y="0.4" z="0"/>{t}</transform>
        <ref id="grey"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="scenes/meshes/sphere_flat.obj"/>
        <transform name="to_world"><scale value="0.3"/><translate x="0" y="0.3" z="1"/>{t}</transform>
        <ref id="grey"/>
    </shape>
    <shape type="disk">
        <transform name="to_world"><rotate x="1" angle="90"/><scale value="0.6"/><translate x="0" y="2.5" z="0.5"/>{t}</transform>
        <emitter type="area"><rgb name="radiance" value="12"/></emitter>
    </shape>
    <emitter type="point"><point name="position" x="{}" y="{}" z="{}"/><rgb name="intensity" value="1.5"/></emitter>
</scene>"#,
        2.0 + ox,
        2.0 + oy,
        2.0 + oz
    )
}

#[test]
fn a_scene_translated_by_2e4_renders_the_same_image() {
    let near = scene([0.0; 3]);
    let far = scene([2e4, -2e4, 2e4]);
    let est = |xml: &str, seed0: u64| -> Vec<_> {
        (0..8)
            .map(|k| {
                let out = render_str(xml, 32, seed0 + k);
                assert_eq!(out.stats.nonfinite, 0);
                block_means(&out.image, 12)
            })
            .collect()
    };
    let a = est(&near, 0);
    let b = est(&far, 100);
    if let Ok(dir) = std::env::var("LUZ_TEST_DUMP") {
        for (name, xml) in [("near", &near), ("far", &far)] {
            let img = render_str(xml, 64, 0).image;
            luz_render::image_io::write_png(
                &std::path::Path::new(&dir).join(format!("{name}.png")),
                &img,
            )
            .unwrap();
        }
    }
    let report = bias_test(&a, &b, 0.01);
    assert!(
        report.passed(),
        "{} of {} block tests failed, e.g. {:?}",
        report.failures.len(),
        report.tests,
        &report.failures[..report.failures.len().min(5)]
    );
    // The test has power: a uniformly 3% darker far render would fail it.
    let darker: Vec<_> = b
        .iter()
        .map(|bl| luz_validate::Blocks {
            means: bl.means.iter().map(|m| m.map(|v| v * 0.97)).collect(),
            ..bl.clone()
        })
        .collect();
    assert!(!bias_test(&a, &darker, 0.01).passed());
}
