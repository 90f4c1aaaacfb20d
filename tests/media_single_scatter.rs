//! Single scattering in a dense medium against a quadrature: `volpath` with `max_depth` = 2
//! (camera segment, one scattering event, next-event estimation) of a directional light in a
//! null-bounded homogeneous sphere, seen along the light's direction.
//!
//! The expected image is L = ∫ σs·e^(−σt·s)·p·E·e^(−σt·ℓ(s)) ds along each camera ray (s from the
//! entry point, ℓ the distance from the scattering point to the sphere towards the light,
//! p = 1/4π), averaged over each pixel's footprint (box filter). With σt = 200 and radius 1
//! (a mean free path of 0.005), a renderer that starts the ray behind the boundary a little too
//! deep loses e^(−σt·δ) of this term: Mitsuba 3.9.1's ray offset δ ≈ 1.8e-4 makes it 3.6% dark
//! here (the evidence behind the `media-dense` entry of `tests/all_scenes_vs_mitsuba.rs`). The
//! same scene scaled ×10 with σt/10 must give the same image.
//!
//! Check: per channel, |luz − quadrature| < 5 standard errors (8 independent seeds; p ≈ 6e-7
//! each) and below 0.3% of the value.

use luz_tests::{mean_and_stderr, render_str};

const SIZE: u32 = 16;
const FOV_DEG: f64 = 10.0;
const ALBEDO: [f64; 3] = [0.995, 0.98, 0.95];

fn scene(radius: f64, sigma_t: f64) -> String {
    format!(
        r#"<scene version="3.0.0">
    <integrator type="volpath"><integer name="max_depth" value="2"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="{FOV_DEG}"/>
        <transform name="to_world"><lookat origin="0, 0, {}" target="0, 0, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm">
            <integer name="width" value="{SIZE}"/><integer name="height" value="{SIZE}"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="directional"><vector name="direction" x="0" y="0" z="-1"/><rgb name="irradiance" value="1"/></emitter>
    <shape type="sphere">
        <float name="radius" value="{radius}"/>
        <bsdf type="null"/>
        <medium type="homogeneous" name="interior">
            <float name="sigma_t" value="{sigma_t}"/>
            <rgb name="albedo" value="{}, {}, {}"/>
        </medium>
    </shape>
</scene>"#,
        5.0 * radius,
        ALBEDO[0],
        ALBEDO[1],
        ALBEDO[2]
    )
}

/// The film mean of the single-scattering radiance for albedo 1 (double precision): 8×8 rays per
/// pixel, composite Simpson over the optical depth τ = σt·s in [0, 40] (e^(−40) is negligible).
fn quadrature(radius: f64, sigma_t: f64) -> f64 {
    let t = (FOV_DEG.to_radians() / 2.0).tan();
    let n = SIZE * 8;
    let o = [0.0, 0.0, 5.0 * radius];
    let steps = 2000;
    let h = 40.0 / steps as f64;
    let mut sum = 0.0;
    for j in 0..n {
        for i in 0..n {
            let x = ((i as f64 + 0.5) / n as f64 * 2.0 - 1.0) * t;
            let y = ((j as f64 + 0.5) / n as f64 * 2.0 - 1.0) * t;
            let len = (x * x + y * y + 1.0).sqrt();
            let d = [x / len, y / len, -1.0 / len];
            let b = o[2] * d[2];
            let disc = b * b - (o[2] * o[2] - radius * radius);
            assert!(disc > 0.0, "every pixel sees the sphere");
            let (t_in, t_out) = (-b - disc.sqrt(), -b + disc.sqrt());
            let f = |tau: f64| {
                let s = tau / sigma_t;
                if s >= t_out - t_in {
                    return 0.0;
                }
                let p = [
                    (t_in + s) * d[0],
                    (t_in + s) * d[1],
                    o[2] + (t_in + s) * d[2],
                ];
                let ell = (radius * radius - p[0] * p[0] - p[1] * p[1])
                    .max(0.0)
                    .sqrt()
                    - p[2];
                (-tau - sigma_t * ell).exp() / (4.0 * std::f64::consts::PI)
            };
            let mut acc = f(0.0) + f(40.0);
            for k in 1..steps {
                acc += f(k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
            }
            sum += acc * h / 3.0;
        }
    }
    sum / (n * n) as f64
}

fn check(radius: f64, sigma_t: f64) -> [f64; 3] {
    let xml = scene(radius, sigma_t);
    let images: Vec<_> = (0..8)
        .map(|seed| {
            let out = render_str(&xml, 256, 500 + seed);
            assert_eq!(out.stats.nonfinite, 0);
            out.image
        })
        .collect();
    let base = quadrature(radius, sigma_t);
    std::array::from_fn(|c| {
        let want = base * ALBEDO[c];
        let (m, se) = mean_and_stderr(&images, |_, _| true, c);
        eprintln!(
            "radius {radius}, σt {sigma_t}, channel {c}: luz {m:.6} ± {se:.1e}, quadrature {want:.6} ({:+.3}%)",
            100.0 * (m / want - 1.0)
        );
        assert!(
            (m - want).abs() < 5.0 * se && (m - want).abs() < 3e-3 * want,
            "radius {radius}, σt {sigma_t}, channel {c}: {m} ± {se} vs quadrature {want}"
        );
        m
    })
}

#[test]
fn single_scattering_in_a_dense_sphere_matches_the_quadrature_at_two_scales() {
    let a = check(1.0, 200.0);
    let b = check(10.0, 20.0);
    for c in 0..3 {
        assert!(
            (a[c] / b[c] - 1.0).abs() < 3e-3,
            "channel {c}: scale 1 gives {}, scale 10 gives {}",
            a[c],
            b[c]
        );
    }
}
