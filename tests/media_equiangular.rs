//! Equiangular sampling (Kulla & Fajardo 2012) of a point light in fog, combined with distance
//! sampling by MIS in `volpath`: with and without it, the renders agree (Welch t-test on 8×8
//! blocks, familywise α = 0.01, Bonferroni) for a point light and for a spot the camera is
//! outside of, and for both it at least halves the variance at equal spp (for the spot, thanks
//! to clipping the ray segment to its cone).

use luz_tests::render_str;
use luz_validate::{Blocks, bias_test, block_means};

const POINT: &str = r#"<emitter type="point"><point name="position" x="0.5" y="1.5" z="0"/><rgb name="intensity" value="20"/></emitter>"#;

/// A spot whose cone the camera is outside of: equiangular sampling must not take weight from
/// distance sampling where it cannot find the light.
const SPOT: &str = r#"<emitter type="spot">
        <transform name="to_world"><lookat origin="-1, 3, 0" target="0, -0.5, 0" up="0, 0, 1"/></transform>
        <rgb name="intensity" value="40"/><float name="cutoff_angle" value="20"/>
    </emitter>"#;

fn scene(equiangular: bool, light: &str) -> String {
    format!(
        r#"<scene version="3.0.0">
    <integrator type="volpath">
        <integer name="max_depth" value="4"/>
        <boolean name="equiangular" value="{equiangular}"/>
    </integrator>
    <medium type="homogeneous" id="fog">
        <rgb name="sigma_t" value="0.15, 0.2, 0.3"/>
        <float name="albedo" value="0.8"/>
        <phase type="hg"><float name="g" value="0.4"/></phase>
    </medium>
    <sensor type="perspective">
        <float name="fov" value="60"/>
        <transform name="to_world"><lookat origin="0, 1, 6" target="0, 1, 0" up="0, 1, 0"/></transform>
        <ref id="fog"/>
        <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="32"/><rfilter type="box"/></film>
    </sensor>
    {light}
    <shape type="cube">
        <transform name="to_world"><scale value="8"/></transform>
        <bsdf type="null"/>
        <ref name="interior" id="fog"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="8"/><rotate x="1" angle="-90"/><translate y="-0.5"/></transform>
        <bsdf type="diffuse"/>
    </shape>
</scene>"#
    )
}

fn passes(equiangular: bool, light: &str) -> Vec<Blocks> {
    let xml = scene(equiangular, light);
    (0..16)
        .map(|seed| {
            let out = render_str(&xml, 16, 100 + seed);
            assert_eq!(out.stats.nonfinite, 0);
            block_means(&out.image, 8)
        })
        .collect()
}

/// Mean over blocks and channels of the across-pass variance of the block means.
fn mean_variance(p: &[Blocks]) -> f64 {
    let n = p.len() as f64;
    let mut s = 0.0;
    for i in 0..p[0].means.len() {
        for c in 0..3 {
            let m = p.iter().map(|b| b.means[i][c]).sum::<f64>() / n;
            s += p.iter().map(|b| (b.means[i][c] - m).powi(2)).sum::<f64>() / (n - 1.0);
        }
    }
    s / (3 * p[0].means.len()) as f64
}

#[test]
fn equiangular_agrees_with_distance_sampling_and_reduces_variance() {
    check("point", POINT, true);
    // The spot's segment is clipped to its cone before equiangular sampling, so it gains too.
    check("spot", SPOT, true);
}

fn check(name: &str, light: &str, expect_gain: bool) {
    let with = passes(true, light);
    let without = passes(false, light);
    let report = bias_test(&with, &without, 0.01);
    eprintln!(
        "{name}: {} tests, min p {:.3e}, {} failures",
        report.tests,
        report.min_p,
        report.failures.len()
    );
    assert!(report.passed(), "{:?}", report.failures);
    let (vw, vo) = (mean_variance(&with), mean_variance(&without));
    eprintln!("{name}: block variance: equiangular {vw:.3e}, distance sampling only {vo:.3e}");
    assert!(
        !expect_gain || vw < 0.5 * vo,
        "{name}: equiangular sampling should at least halve the variance: {vw} vs {vo}"
    );
}

/// A light shaft (`scenes/media/fog-shaft.xml` at 32×32, depth 6): a point light behind a
/// wall with a small opening, the camera in the fog on the other side, and a dim second point
/// light in front of the wall (two lights for the strategy to choose between). Multiple
/// scattering through the opening is what phase sampling alone finds as fireflies.
fn shaft(light_cones: bool) -> String {
    format!(
        r#"<scene version="3.0.0">
    <integrator type="volpath">
        <integer name="max_depth" value="6"/>
        <boolean name="light_cones" value="{light_cones}"/>
    </integrator>
    <medium type="homogeneous" id="fog">
        <rgb name="sigma_t" value="0.10, 0.15, 0.22"/>
        <float name="albedo" value="0.9"/>
        <phase type="hg"><float name="g" value="0.3"/></phase>
    </medium>
    <sensor type="perspective">
        <float name="fov" value="50"/>
        <transform name="to_world"><lookat origin="4.5, 2.2, 5.5" target="0, 1.8, -1" up="0, 1, 0"/></transform>
        <ref id="fog"/>
        <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="32"/><rfilter type="box"/></film>
    </sensor>
    <emitter type="point"><point name="position" x="0" y="4.2" z="-4"/><rgb name="intensity" value="60"/></emitter>
    <emitter type="point"><point name="position" x="-3" y="1" z="3"/><rgb name="intensity" value="0.5"/></emitter>
    <shape type="cube">
        <transform name="to_world"><scale value="6"/><translate y="3"/></transform>
        <bsdf type="null"/>
        <ref name="interior" id="fog"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="6"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"/>
    </shape>
    <!-- The wall at z = -2 with an opening x in [-0.4, 0.4], y in [2.6, 3.4]. -->
    <shape type="rectangle">
        <transform name="to_world"><scale x="2.3" y="3"/><translate x="-2.7" y="3" z="-2"/></transform>
        <bsdf type="diffuse"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="2.3" y="3"/><translate x="2.7" y="3" z="-2"/></transform>
        <bsdf type="diffuse"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="0.4" y="1.3"/><translate y="1.3" z="-2"/></transform>
        <bsdf type="diffuse"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="0.4" y="1.3"/><translate y="4.7" z="-2"/></transform>
        <bsdf type="diffuse"/>
    </shape>
</scene>"#
    )
}

/// Light cones (medium scattering directions also aimed at point lights) agree with phase
/// sampling alone (Welch t-test on 8×8 blocks, familywise α = 0.01) and at least halve the
/// variance of the shaft's pixels.
#[test]
fn light_cones_agree_with_phase_sampling_and_reduce_variance() {
    // Block means of 8×8 pixels for the bias test, single pixels for the variance (the
    // fireflies are single pixels).
    let passes = |cones: bool| -> (Vec<Blocks>, Vec<Blocks>) {
        let xml = shaft(cones);
        (0..16)
            .map(|seed| {
                let out = render_str(&xml, 16, 300 + seed);
                assert_eq!(out.stats.nonfinite, 0);
                (block_means(&out.image, 8), block_means(&out.image, 1))
            })
            .unzip()
    };
    let ((with, with_px), (without, without_px)) = (passes(true), passes(false));
    let report = bias_test(&with, &without, 0.01);
    eprintln!(
        "shaft: {} tests, min p {:.3e}, {} failures",
        report.tests,
        report.min_p,
        report.failures.len()
    );
    assert!(report.passed(), "{:?}", report.failures);
    let (vw, vo) = (mean_variance(&with_px), mean_variance(&without_px));
    eprintln!("shaft: pixel variance: light cones {vw:.3e}, phase sampling only {vo:.3e}");
    // Measured: 5.0e-4 against 6.4e-3 (a twelfth).
    assert!(
        vw < 0.5 * vo,
        "light cones should at least halve the variance: {vw} vs {vo}"
    );
}
