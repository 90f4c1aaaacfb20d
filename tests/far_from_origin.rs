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
    assert_same_image(&near, &far, 32);
}

/// Renders `near` and `far` eight times each (independent seeds) at `spp` and asserts that the
/// block bias test (α = 0.01) passes, and that it has power: a uniformly 3% darker far render
/// fails it.
fn assert_same_image(near: &str, far: &str, spp: u32) {
    let est = |xml: &str, seed0: u64| -> Vec<_> {
        (0..8)
            .map(|k| {
                let out = render_str(xml, spp, seed0 + k);
                assert_eq!(out.stats.nonfinite, 0);
                block_means(&out.image, 12)
            })
            .collect()
    };
    let a = est(near, 0);
    let b = est(far, 100);
    let report = bias_test(&a, &b, 0.01);
    assert!(
        report.passed(),
        "{} of {} block tests failed, e.g. {:?}",
        report.failures.len(),
        report.tests,
        &report.failures[..report.failures.len().min(5)]
    );
    let darker: Vec<_> = b
        .iter()
        .map(|bl| luz_validate::Blocks {
            means: bl.means.iter().map(|m| m.map(|v| v * 0.97)).collect(),
            ..bl.clone()
        })
        .collect();
    assert!(!bias_test(&a, &darker, 0.01).passed());
}

/// The hard case: near-specular glass of IOR 4, metal spheres of radius 0.2–0.4, a Phong lobe of
/// exponent 10⁴ and an area light 0.01 under the ceiling, all 2·10⁴ units from the origin.
/// Without the loader's recentring (`luz-scene/src/recentre.rs`) the 16-ulp ray offset there is
/// 0.03 units, a tenth of a sphere's radius, and the same-seed check below fails.
fn specular_scene(offset: [f64; 3]) -> String {
    let [ox, oy, oz] = offset;
    let t = format!(r#"<translate x="{ox}" y="{oy}" z="{oz}"/>"#);
    let wall = |rot: &str| {
        format!(
            r#"<shape type="rectangle"><transform name="to_world">{rot}<scale value="2"/>{t}</transform><ref id="white"/></shape>"#
        )
    };
    let sphere = |x: f64, y: f64, z: f64, r: f64, bsdf: &str| {
        format!(
            r#"<shape type="sphere"><float name="radius" value="{r}"/><transform name="to_world"><translate x="{x}" y="{y}" z="{z}"/>{t}</transform>{bsdf}</shape>"#
        )
    };
    format!(
        r#"<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="8"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="50"/>
        <transform name="to_world"><lookat origin="0, 1, 4.2" target="0, 0.5, 0" up="0, 1, 0"/>{t}</transform>
        <film type="hdrfilm"><integer name="width" value="48"/><integer name="height" value="48"/></film>
    </sensor>
    <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.75"/></bsdf>
    {floor}{ceiling}{back}
    <shape type="rectangle">
        <transform name="to_world"><rotate x="1" angle="90"/><scale value="0.5"/><translate x="0" y="1.99" z="0"/>{t}</transform>
        <emitter type="area"><rgb name="radiance" value="12"/></emitter>
    </shape>
    {glass}{gold}{mirror}{phong}
</scene>"#,
        floor = wall(r#"<rotate x="1" angle="-90"/>"#),
        ceiling = wall(r#"<rotate x="1" angle="90"/><translate y="2"/>"#),
        back = wall(r#"<translate z="-2"/>"#),
        glass = sphere(
            -0.5,
            0.35,
            0.0,
            0.3,
            r#"<bsdf type="roughdielectric"><float name="alpha" value="0.0001"/><float name="int_ior" value="4"/><float name="ext_ior" value="1"/></bsdf>"#
        ),
        gold = sphere(
            0.45,
            0.2,
            0.6,
            0.2,
            r#"<bsdf type="conductor"><string name="material" value="Au"/></bsdf>"#
        ),
        mirror = sphere(
            0.6,
            0.4,
            -0.7,
            0.4,
            r#"<bsdf type="roughconductor"><float name="alpha" value="0.02"/></bsdf>"#
        ),
        phong = sphere(
            -0.1,
            0.25,
            0.9,
            0.25,
            r#"<bsdf type="phong"><float name="exponent" value="10000"/><rgb name="diffuse_reflectance" value="0.3"/><rgb name="specular_reflectance" value="0.6"/></bsdf>"#
        ),
    )
}

#[test]
fn a_specular_scene_translated_by_2e4_passes_the_bias_test() {
    let near = specular_scene([0.0; 3]);
    let far = specular_scene([2e4, -1.5e4, 2e4]);
    // The loader moves the far scene back near the origin, by whole units.
    let root = luz_tests::root();
    let l = luz_scene::load_str(&far, "far.xml", &root, &[]).unwrap();
    let c = l.world_shift.expect("the far scene is moved");
    assert!(
        c.distance(glam::DVec3::new(2e4, -1.5e4 + 1.0, 2e4)) < 2.0,
        "{c}"
    );
    assert_eq!(c, c.round());
    assert!(
        luz_scene::load_str(&near, "near.xml", &root, &[])
            .unwrap()
            .world_shift
            .is_none()
    );
    assert_same_image(&near, &far, 64);
    // Sharper: with the same seed both scenes trace the same paths, so their blocks differ only
    // by what the geometry's precision changes. Recentred, within 1% (it was 0.67–1.30 in 16×16
    // blocks of a 192² render without recentring).
    let (x, y) = (
        render_str(&near, 64, 7).image,
        render_str(&far, 64, 7).image,
    );
    let (bx, by) = (block_means(&x, 12), block_means(&y, 12));
    for (k, (p, q)) in bx.means.iter().zip(&by.means).enumerate() {
        let (p, q) = (p.iter().sum::<f64>(), q.iter().sum::<f64>());
        assert!(
            (q / p - 1.0).abs() < 0.01,
            "block {k}: far {q} against near {p}"
        );
    }
}
