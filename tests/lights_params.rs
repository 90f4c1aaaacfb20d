//! Parameter handling of the light and texture plugins: defaults as Mitsuba 3.9.1 has them
//! (spot: cutoff 20°, beam ¾ of it; checkerboard: 0.4 / 0.2) and errors for bad values.

use luz_tests::{render_str, root};

fn scene(body: &str) -> String {
    format!(
        r#"<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="2"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="60"/>
        <transform name="to_world"><lookat origin="0, 0, 2" target="0, 0, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/><rfilter type="box"/></film>
    </sensor>
    <shape type="rectangle"><transform name="to_world"><scale value="4"/></transform></shape>
    {body}
</scene>"#
    )
}

fn error(body: &str) -> String {
    match luz_scene::load_str(&scene(body), "test.xml", &root(), &[]) {
        Ok(_) => panic!("loaded: {body}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_values_are_errors_with_their_names() {
    let cases = [
        (r#"<emitter type="spot"/>"#, "intensity"),
        (
            r#"<emitter type="spot"><float name="intensity" value="1"/><float name="cutoff_angle" value="95"/></emitter>"#,
            "cutoff_angle",
        ),
        (
            r#"<emitter type="spot"><float name="intensity" value="1"/><float name="beam_width" value="30"/></emitter>"#,
            "beam_width",
        ),
        (
            r#"<emitter type="spot"><float name="intensity" value="1"/><float name="exponent" value="2"/><float name="beam_width" value="5"/></emitter>"#,
            "beam_width",
        ),
        (
            r#"<emitter type="spot"><float name="intensity" value="-1"/></emitter>"#,
            "intensity",
        ),
        (
            r#"<emitter type="directional"><float name="irradiance" value="1"/><vector name="direction" value="0, 0, -1"/><transform name="to_world"><rotate x="1" angle="1"/></transform></emitter>"#,
            "not both",
        ),
        (
            r#"<emitter type="directional"><float name="irradiance" value="1"/><vector name="direction" value="0, 0, 0"/></emitter>"#,
            "direction",
        ),
        (
            r#"<emitter type="envmap"><string name="filename" value="no-such-file.exr"/></emitter>"#,
            "no-such-file.exr",
        ),
        (
            r#"<emitter type="envmap"><string name="filename" value="scenes/lights/envmap.exr"/><float name="scale" value="-2"/></emitter>"#,
            "scale",
        ),
        (
            r#"<emitter type="point"><float name="intensity" value="1"/></emitter><texture type="bitmap" id="t"><string name="filename" value="scenes/lights/texture.png"/><string name="wrap_mode" value="wrap"/></texture>"#,
            "wrap_mode",
        ),
        (
            r#"<emitter type="point"><float name="intensity" value="1"/></emitter><texture type="bitmap" id="t"><string name="filename" value="scenes/lights/texture.png"/><string name="filter_type" value="trilinear"/></texture>"#,
            "filter_type",
        ),
        (
            r#"<emitter type="point"><float name="intensity" value="1"/></emitter><texture type="bitmap" id="t"/>"#,
            "filename",
        ),
        (
            r#"<emitter type="point"><float name="intensity" value="1"/></emitter><texture type="checkerboard" id="t"><float name="colour0" value="1"/></texture>"#,
            "colour0",
        ),
    ];
    for (body, needle) in cases {
        let e = error(body);
        assert!(e.contains(needle), "{body}\n→ {e}");
        assert!(e.starts_with("test.xml:"), "no position in: {e}");
    }
}

#[test]
fn spot_defaults_are_mitsubas() {
    // cutoff 20°, beam 15°: the camera (fov 60, at 2) sees the floor under a spot at height 1.
    // At angle θ the pixel value is ρ/π · I·f(θ)·cos³θ/h²; compare the explicit defaults.
    let implicit = r#"<emitter type="spot"><float name="intensity" value="3"/><transform name="to_world"><lookat origin="0, 0, 1" target="0, 0, 0" up="0, 1, 0"/></transform></emitter>"#;
    let explicit = r#"<emitter type="spot"><float name="intensity" value="3"/><float name="cutoff_angle" value="20"/><float name="beam_width" value="15"/><transform name="to_world"><lookat origin="0, 0, 1" target="0, 0, 0" up="0, 1, 0"/></transform></emitter>"#;
    let other = r#"<emitter type="spot"><float name="intensity" value="3"/><float name="cutoff_angle" value="20"/><float name="beam_width" value="10"/><transform name="to_world"><lookat origin="0, 0, 1" target="0, 0, 0" up="0, 1, 0"/></transform></emitter>"#;
    let a = render_str(&scene(implicit), 16, 1).image;
    let b = render_str(&scene(explicit), 16, 1).image;
    let c = render_str(&scene(other), 16, 1).image;
    assert_eq!(a.data, b.data, "defaults differ from cutoff 20 / beam 15");
    assert_ne!(a.data, c.data);
}

#[test]
fn checkerboard_defaults_are_mitsubas() {
    // Directional light straight down: L = ρ/π · E, ρ ∈ {0.4, 0.2}.
    let body = r#"<emitter type="directional"><vector name="direction" value="0, 0, -1"/><float name="irradiance" value="1"/></emitter>"#;
    let xml = scene(body).replace(
        r#"<shape type="rectangle"><transform name="to_world"><scale value="4"/></transform></shape>"#,
        r#"<shape type="rectangle"><transform name="to_world"><scale value="4"/></transform>
            <bsdf type="diffuse"><texture type="checkerboard" name="reflectance"/></bsdf></shape>"#,
    );
    let img = render_str(&xml, 16, 1).image;
    let pi = std::f32::consts::PI;
    let (mut light, mut dark) = (0, 0);
    for v in img.data.chunks(img.channels) {
        if (v[0] - 0.4 / pi).abs() < 1e-5 {
            light += 1;
        } else if (v[0] - 0.2 / pi).abs() < 1e-5 {
            dark += 1;
        }
    }
    // Most pixels lie inside one checker cell; both colours appear.
    assert!(
        light > 50 && dark > 50 && light + dark > 200,
        "{light} {dark}"
    );
}
