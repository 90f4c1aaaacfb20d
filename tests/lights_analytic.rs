//! Closed-form images for delta lights over a diffuse plane (direct lighting only,
//! `max_depth` 2), checked pixel by pixel.
//!
//! A camera at height H looks straight down at the plane z = 0 (albedo ρ); the light sits on
//! the camera axis, so the expected image is radially symmetric and independent of the image
//! orientation. A point at distance s from the axis, r² = s² + h², cosθ = h/r:
//! - point light (intensity I at height h): L = ρ/π · I·cosθ/r²;
//! - spot light looking down: L = ρ/π · I·f(θ)·cosθ/r², f the falloff (both kinds);
//! - directional light (irradiance E, incidence angle α): L = ρ/π · E·cos α everywhere.
//!
//! Each pixel's value is compared with the formula averaged over the pixel (8×8 points; box
//! filter). Delta lights have no sampling noise here: the only noise is the random position of
//! the 64 samples within the pixel: σ = (standard deviation of the formula over the pixel's
//! 8×8 points)/√64. Each pixel must agree within 6σ plus 2·10⁻⁴ relative (float rounding):
//! for ~2300 near-normal pixel means a correct renderer fails with probability < 10⁻⁵
//! (measured: the standardized errors have mean 0.02 and deviation 0.88).

use luz_tests::render_str;

const W: u32 = 48;
const H_CAM: f32 = 2.0;
const FOV: f32 = 60.0;
const ALBEDO: f32 = 0.6;

fn scene(emitter: &str) -> String {
    format!(
        r#"<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="2"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="{FOV}"/>
        <transform name="to_world"><lookat origin="0, 0, {H_CAM}" target="0, 0, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="{W}"/><integer name="height" value="{W}"/><rfilter type="box"/></film>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world"><scale value="10"/></transform>
        <bsdf type="diffuse"><float name="reflectance" value="{ALBEDO}"/></bsdf>
    </shape>
    {emitter}
</scene>"#
    )
}

/// The floor point (x, y) seen through image position (px, py) in pixels.
fn floor_point(px: f32, py: f32) -> (f32, f32) {
    let t = (0.5 * FOV).to_radians().tan();
    let x = (2.0 * px / W as f32 - 1.0) * t * H_CAM;
    let y = (2.0 * py / W as f32 - 1.0) * t * H_CAM;
    (x, y)
}

/// Renders and compares every pixel with `expected(s)` (s = distance from the axis) averaged
/// over the pixel; pixels for which `skip(s_min, s_max)` holds are left out (discontinuities).
fn check(emitter: &str, expected: impl Fn(f32) -> f32, skip: impl Fn(f32, f32) -> bool) -> usize {
    let out = render_str(&scene(emitter), 64, 3);
    assert_eq!(out.stats.nonfinite, 0);
    let img = &out.image;
    let mut checked = 0;
    let mut worst = 0.0f32;
    for j in 0..W {
        for i in 0..W {
            let (mut sum, mut smin, mut smax) = (0.0f64, f32::INFINITY, 0.0f32);
            let mut sum2 = 0.0f64;
            for a in 0..8 {
                for b in 0..8 {
                    let (x, y) = floor_point(
                        i as f32 + (a as f32 + 0.5) / 8.0,
                        j as f32 + (b as f32 + 0.5) / 8.0,
                    );
                    let s = (x * x + y * y).sqrt();
                    smin = smin.min(s);
                    smax = smax.max(s);
                    let e = expected(s);
                    sum2 += (e as f64).powi(2) / 64.0;
                    sum += e as f64 / 64.0;
                }
            }
            if skip(smin, smax) {
                continue;
            }
            let want = sum as f32;
            let sd = ((sum2 - sum * sum).max(0.0).sqrt() / 8.0) as f32;
            for c in 0..3 {
                let got = img.pixel(i, j)[c];
                let err = (got - want).abs();
                worst = worst.max(err / (6.0 * sd + 2e-4 * want + 1e-7));
                assert!(
                    err <= 6.0 * sd + 2e-4 * want + 1e-7,
                    "pixel ({i}, {j}) channel {c}: {got} vs {want}"
                );
            }
            checked += 1;
        }
    }
    eprintln!("{checked} pixels checked, worst error / tolerance {worst:.3}");
    checked
}

fn point_irradiance(i: f32, h: f32, s: f32) -> f32 {
    let r2 = s * s + h * h;
    i * (h / r2.sqrt()) / r2
}

#[test]
fn point_light_gives_inverse_square_cosine_irradiance() {
    let (i, h) = (5.0, 1.0);
    let n = check(
        &format!(
            r#"<emitter type="point"><point name="position" value="0, 0, {h}"/><float name="intensity" value="{i}"/></emitter>"#
        ),
        |s| ALBEDO / luz_core::PI * point_irradiance(i, h, s),
        |_, _| false,
    );
    assert_eq!(n, (W * W) as usize);
}

fn spot(attrs: &str, i: f32, h: f32) -> String {
    format!(
        r#"<emitter type="spot"><float name="intensity" value="{i}"/>{attrs}
            <transform name="to_world"><lookat origin="0, 0, {h}" target="0, 0, 0" up="0, 1, 0"/></transform></emitter>"#
    )
}

#[test]
fn spot_profile_is_mitsubas_linear_falloff() {
    let (i, h) = (4.0f32, 1.0f32);
    let (cutoff, beam) = (35f32.to_radians(), 20f32.to_radians());
    let f = |theta: f32| {
        if theta >= cutoff {
            0.0
        } else if theta <= beam {
            1.0
        } else {
            (cutoff - theta) / (cutoff - beam)
        }
    };
    let n = check(
        &spot(
            r#"<float name="cutoff_angle" value="35"/><float name="beam_width" value="20"/>"#,
            i,
            h,
        ),
        |s| ALBEDO / luz_core::PI * point_irradiance(i, h, s) * f((s / h).atan()),
        // The falloff has kinks at both angles: leave out pixels across them.
        |a, b| {
            let (ta, tb) = ((a / h).atan(), (b / h).atan());
            (ta..=tb).contains(&beam) || (ta..=tb).contains(&cutoff)
        },
    );
    assert!(n > 1500, "{n}");
}

#[test]
fn spot_profile_with_exponent_is_opengls() {
    let (i, h, e) = (4.0f32, 1.0f32, 6.0f32);
    let cutoff = 40f32.to_radians();
    let n = check(
        &spot(
            &format!(
                r#"<float name="cutoff_angle" value="40"/><float name="exponent" value="{e}"/>"#
            ),
            i,
            h,
        ),
        |s| {
            let theta = (s / h).atan();
            if theta >= cutoff {
                0.0
            } else {
                ALBEDO / luz_core::PI * point_irradiance(i, h, s) * theta.cos().powf(e)
            }
        },
        |a, b| ((a / h).atan()..=(b / h).atan()).contains(&cutoff),
    );
    assert!(n > 1500, "{n}");
}

#[test]
fn directional_light_shading_is_exact() {
    // Incidence 60° from the normal: L = ρ/π · E · ½.
    let e = 3.0f32;
    let d = format!(
        "{}, 0, {}",
        60f32.to_radians().sin(),
        -60f32.to_radians().cos()
    );
    let n = check(
        &format!(
            r#"<emitter type="directional"><vector name="direction" value="{d}"/><float name="irradiance" value="{e}"/></emitter>"#
        ),
        |_| ALBEDO / luz_core::PI * e * 0.5,
        |_, _| false,
    );
    assert_eq!(n, (W * W) as usize);
    // From below the plane: no light on its top.
    let out = render_str(
        &scene(
            r#"<emitter type="directional"><vector name="direction" value="0.2, 0, 1"/><float name="irradiance" value="3"/></emitter>"#,
        ),
        4,
        1,
    );
    assert!(
        out.image.data.iter().all(|&v| v == 0.0 || v == 1.0),
        "light leaked through the plane"
    );
    // `to_world` maps +z to the direction of travel: straight down gives L = ρ/π · E.
    let n = check(
        &format!(
            r#"<emitter type="directional"><float name="irradiance" value="{e}"/><transform name="to_world"><rotate x="1" angle="180"/></transform></emitter>"#
        ),
        |_| ALBEDO / luz_core::PI * e,
        |_, _| false,
    );
    assert_eq!(n, (W * W) as usize);
}

#[test]
fn directional_light_casts_exact_shadows() {
    // A small occluding square 0.5 above the plane; light straight down: its shadow is the
    // square's footprint, everything else is lit.
    let xml = scene(
        r#"<emitter type="directional"><vector name="direction" value="0, 0, -1"/><float name="irradiance" value="2"/></emitter>
        <shape type="rectangle"><transform name="to_world"><scale value="0.3"/><translate z="0.5"/></transform>
            <bsdf type="diffuse"><float name="reflectance" value="0"/></bsdf></shape>"#,
    );
    let out = render_str(&xml, 16, 2);
    let lit = ALBEDO / luz_core::PI * 2.0;
    let (mut dark, mut bright) = (0, 0);
    for j in 0..W {
        for i in 0..W {
            let v = out.image.pixel(i, j)[0];
            // Pixel fully inside the camera's view of the shadow region (|x|, |y| < 0.3 on the
            // floor) or of the occluder itself are black; pixels well outside see full light.
            let (x0, y0) = floor_point(i as f32, j as f32);
            let (x1, y1) = floor_point(i as f32 + 1.0, j as f32 + 1.0);
            let inside = x0.abs().max(x1.abs()) < 0.3 && y0.abs().max(y1.abs()) < 0.3;
            // The occluder at z = 0.5 hides floor points |x| < 0.3·2/1.5 = 0.4 as seen from H.
            let outside = x0.abs().min(x1.abs()) > 0.4 || y0.abs().min(y1.abs()) > 0.4;
            if inside {
                assert_eq!(v, 0.0, "pixel ({i}, {j}) should be in shadow");
                dark += 1;
            } else if outside {
                assert!(
                    (v - lit).abs() < 1e-5 * lit,
                    "pixel ({i}, {j}): {v} vs {lit}"
                );
                bright += 1;
            }
        }
    }
    assert!(dark > 50 && bright > 1000, "{dark} {bright}");
}
