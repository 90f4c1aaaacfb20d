//! Glass in a white furnace: a non-absorbing dielectric sphere under constant radiance L sends
//! every path that enters it back out to the environment, with the (η_i/η_t)² radiance factors
//! of entering and leaving cancelling, so the whole image is L — sphere and background alike.
//! The path integrator runs with max_depth 100 and Russian roulette from depth 100, i.e. off:
//! with smooth glass every path then carries exactly weight 1, and *every pixel* must be L to
//! float precision (10⁻⁴), a deterministic check. (Roulette is unbiased but its rare kills of
//! long internal-reflection paths give a noise too heavy-tailed for a t-test on a few seeds;
//! `tests/furnace.rs` tests roulette itself.) Checked for glass (η = 1.5), diamond, an air
//! bubble in water (η < 1, total internal reflection from outside) and a thin glass shell; and,
//! with next-event estimation through the rough interface, rough glass, whose single-scattering
//! microfacet model may only lose energy: its mean over the sphere is ≤ L and equals Mitsuba
//! 3.9.1's for the same scene (within 5 combined standard errors, 8 independent seeds each).

use luz_tests::{mean_and_stderr, render_str};

const L: f32 = 2.0;

fn scene(bsdf: &str) -> String {
    format!(
        r#"<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="100"/><integer name="rr_depth" value="100"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="30"/>
        <transform name="to_world"><lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm">
            <integer name="width" value="32"/><integer name="height" value="32"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="{L}"/></emitter>
    <shape type="sphere">{bsdf}</shape>
</scene>"#
    )
}

/// Pixels whose footprint sees only the sphere (line of sight within 0.9 of its centre).
fn on_sphere(x: u32, y: u32) -> bool {
    let t = (15.0f64).to_radians().tan();
    let nx = ((x as f64 + 0.5) / 32.0 * 2.0 - 1.0) * t;
    let ny = ((y as f64 + 0.5) / 32.0 * 2.0 - 1.0) * t;
    let tan_a = (nx * nx + ny * ny).sqrt();
    5.0 * tan_a / (1.0 + tan_a * tan_a).sqrt() < 0.9
}

/// Renders 8 seeds of `spp`: the images and, per channel, (sphere mean, its standard error).
fn render(bsdf: &str, spp: u32) -> (Vec<luz_render::image_io::Image>, Vec<(f64, f64)>) {
    let xml = scene(bsdf);
    let outs: Vec<_> = (0..8).map(|seed| render_str(&xml, spp, seed)).collect();
    assert!(
        outs.iter().all(|o| o.stats.nonfinite == 0),
        "{bsdf}: NaN/Inf samples"
    );
    let images: Vec<_> = outs.into_iter().map(|o| o.image).collect();
    let stats = (0..3)
        .map(|c| mean_and_stderr(&images, on_sphere, c))
        .collect();
    (images, stats)
}

fn check_exact(name: &str, bsdf: &str) {
    let (images, stats) = render(bsdf, 16);
    let mut worst = 0.0f32;
    for img in &images {
        for y in 0..img.height {
            for x in 0..img.width {
                for &v in &img.pixel(x, y)[..3] {
                    worst = worst.max((v - L).abs());
                }
            }
        }
    }
    eprintln!(
        "{name}: sphere mean {:.7} (L = {L}), largest pixel error {worst:.2e}",
        stats[0].0
    );
    assert!(worst <= 1e-4 * L, "{name}: a pixel is off by {worst}");
}

#[test]
fn glass_sphere_in_a_furnace_is_invisible() {
    check_exact("glass", r#"<bsdf type="dielectric"/>"#);
}

#[test]
fn diamond_sphere_in_a_furnace_is_invisible() {
    check_exact(
        "diamond",
        r#"<bsdf type="dielectric"><string name="int_ior" value="diamond"/></bsdf>"#,
    );
}

#[test]
fn air_bubble_in_water_in_a_furnace_is_invisible() {
    check_exact(
        "bubble",
        r#"<bsdf type="dielectric"><string name="int_ior" value="air"/><string name="ext_ior" value="water"/></bsdf>"#,
    );
}

#[test]
fn thin_glass_shell_in_a_furnace_is_invisible() {
    check_exact("thin", r#"<bsdf type="thindielectric"/>"#);
}

/// The same scene in Mitsuba 3.9.1 (scalar_rgb, 8 seeds of 512 spp, the same pixel mask): mean
/// over the sphere and its standard error, by distribution, for α = 0.1.
const MITSUBA_ROUGH: [(&str, f64, f64); 2] = [
    ("ggx", 1.918035, 0.000441),
    ("beckmann", 1.993305, 0.000120),
];

#[test]
fn rough_glass_sphere_in_a_furnace_loses_what_mitsuba_loses() {
    for (dist, mi_mean, mi_se) in MITSUBA_ROUGH {
        let bsdf = format!(
            r#"<bsdf type="roughdielectric"><string name="distribution" value="{dist}"/><float name="alpha" value="0.1"/></bsdf>"#
        );
        for (c, (m, se)) in render(&bsdf, 64).1.into_iter().enumerate() {
            eprintln!(
                "rough {dist}: channel {c}: sphere {m:.6} ± {se:.2e}, Mitsuba {mi_mean:.6} ± {mi_se:.1e} (L = {L})"
            );
            assert!(
                m <= L as f64 + 5.0 * se,
                "{dist}: rough glass creates energy: {m} ± {se}"
            );
            let tol = 5.0 * (se * se + mi_se * mi_se).sqrt();
            assert!(
                (m - mi_mean).abs() <= tol,
                "{dist}: {m} ± {se} vs Mitsuba {mi_mean}"
            );
            assert!(tol < 0.005 * L as f64, "{dist}: too noisy to be a test");
        }
    }
}
