//! White-furnace tests: a convex diffuse sphere of albedo ρ under constant radiance L reflects
//! exactly ρ·L towards the camera (every reflected ray escapes to the environment), and the
//! background is L. Run for each integrator; noise is measured from independent seeds.

use luz_tests::{mean_and_stderr, render_str};

const L: f32 = 2.0;
const RHO: [f32; 3] = [0.3, 0.6, 0.9];

fn scene(integrator: &str) -> String {
    format!(
        r#"<scene version="3.0.0">
    {integrator}
    <sensor type="perspective">
        <float name="fov" value="30"/>
        <transform name="to_world"><lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm">
            <integer name="width" value="32"/><integer name="height" value="32"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="{L}"/></emitter>
    <shape type="sphere">
        <bsdf type="diffuse"><rgb name="reflectance" value="{}, {}, {}"/></bsdf>
    </shape>
</scene>"#,
        RHO[0], RHO[1], RHO[2]
    )
}

/// Pixels whose whole footprint sees the sphere (line of sight passes within 0.9 of its centre),
/// and pixels that see only the background (beyond 1.1).
fn region(x: u32, y: u32, inside: bool) -> bool {
    let t = (15.0f64).to_radians().tan();
    let nx = ((x as f64 + 0.5) / 32.0 * 2.0 - 1.0) * t;
    let ny = ((y as f64 + 0.5) / 32.0 * 2.0 - 1.0) * t;
    let tan_a = (nx * nx + ny * ny).sqrt();
    let dist = 5.0 * tan_a / (1.0 + tan_a * tan_a).sqrt();
    if inside { dist < 0.9 } else { dist > 1.1 }
}

fn check(integrator: &str) {
    let xml = scene(integrator);
    let images: Vec<_> = (0..8)
        .map(|seed| render_str(&xml, 16, seed).image)
        .collect();
    for c in 0..3 {
        let expected = (RHO[c] * L) as f64;
        let (m, se) = mean_and_stderr(&images, |x, y| region(x, y, true), c);
        // 5 standard errors: p ≈ 6e-7 per check.
        assert!(
            (m - expected).abs() <= 5.0 * se + 1e-6,
            "{integrator}: channel {c}: sphere {m} ± {se}, expected {expected}"
        );
        assert!(
            se < 0.01 * expected,
            "{integrator}: the estimate is too noisy to be a test ({se})"
        );
        let (bg, _) = mean_and_stderr(&images, |x, y| region(x, y, false), c);
        assert!(
            (bg - L as f64).abs() < 1e-5,
            "{integrator}: background {bg}, expected {L}"
        );
    }
}

#[test]
fn path_tracer_in_a_furnace_renders_albedo_times_radiance() {
    check(r#"<integrator type="path"/>"#);
}

#[test]
fn path_tracer_with_russian_roulette_from_depth_1_stays_unbiased() {
    check(r#"<integrator type="path"><integer name="rr_depth" value="1"/></integrator>"#);
}

#[test]
fn direct_integrator_in_a_furnace_renders_albedo_times_radiance() {
    check(r#"<integrator type="direct"><integer name="emitter_samples" value="2"/></integrator>"#);
}

#[test]
fn every_sample_is_finite() {
    let out = render_str(&scene(r#"<integrator type="path"/>"#), 16, 0);
    assert_eq!(out.stats.nonfinite, 0);
}
