//! `bitmap` lookups through the whole pipeline: `scenes/lights/texture.png` (32×32, made by
//! `make_images.py`) as the radiance of a rectangle that exactly fills a 32×32 image, so pixel
//! (i, j) covers texel footprint i in u and v = 1 − (j + ½)/32 (the rectangle's v runs up, image
//! rows down: the picture appears upside down, as in Mitsuba). The expected texels are rebuilt
//! here from the generator's description (8-bit sRGB, decoded with IEC 61966-2-1), not read
//! with luz's loader.
//!
//! - `nearest`: each pixel is exactly one texel, for every wrap mode (`to_uv` shifts the lookup
//!   by one period in u, so repeat, mirror and clamp give three different images);
//! - `bilinear`: a pixel averages the interpolant over one texel footprint, which is
//!   ¾·t₀ + ⅛·(t₋₁ + t₊₁) per axis (the interpolant is linear between centres), with the
//!   neighbours given by the wrap mode; the random sample positions add noise only at the
//!   checker edges, bounded by 6σ with σ ≤ (range of the interpolant over the pixel)/2/√spp.

use luz_tests::render_str;

const N: i64 = 32;
const SPP: u32 = 64;

fn srgb_decode(v: f64) -> f64 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

fn texel(x: i64, y: i64) -> [f64; 3] {
    let palette = [
        [0.9, 0.2, 0.1],
        [0.1, 0.7, 0.2],
        [0.15, 0.2, 0.85],
        [0.9, 0.8, 0.1],
    ];
    let c = if x == 0 {
        [0.0; 3]
    } else if y == 0 {
        [1.0; 3]
    } else {
        palette[((x / 8 + 2 * (y / 8)) % 4) as usize]
    };
    c.map(|v: f64| srgb_decode((v * 255.0 + 0.5).floor() / 255.0))
}

fn wrap(mode: &str, i: i64) -> i64 {
    match mode {
        "repeat" => i.rem_euclid(N),
        "clamp" => i.clamp(0, N - 1),
        _ => {
            let m = i.rem_euclid(2 * N);
            if m >= N { 2 * N - 1 - m } else { m }
        }
    }
}

fn render(filter: &str, wrap_mode: &str) -> luz_render::image_io::Image {
    let xml = format!(
        r#"<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="1"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="90"/>
        <transform name="to_world"><lookat origin="0, 0, 1" target="0, 0, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="32"/><rfilter type="box"/></film>
    </sensor>
    <shape type="rectangle">
        <emitter type="area">
            <texture type="bitmap" name="radiance">
                <string name="filename" value="scenes/lights/texture.png"/>
                <string name="filter_type" value="{filter}"/>
                <string name="wrap_mode" value="{wrap_mode}"/>
                <transform name="to_uv"><translate x="1"/></transform>
            </texture>
        </emitter>
    </shape>
</scene>"#
    );
    let out = render_str(&xml, SPP, 9);
    assert_eq!(out.stats.nonfinite, 0);
    out.image
}

/// Texel (x, y) of the lookup seen by pixel (i, j): u shifted by one period, v flipped.
fn lookup(i: i64, j: i64) -> (i64, i64) {
    (i + N, N - 1 - j)
}

#[test]
fn nearest_lookups_are_the_texels_for_each_wrap_mode() {
    for mode in ["repeat", "mirror", "clamp"] {
        let img = render("nearest", mode);
        for j in 0..N {
            for i in 0..N {
                let (x, y) = lookup(i, j);
                let want = texel(wrap(mode, x), wrap(mode, y));
                let got = img.pixel(i as u32, j as u32);
                for c in 0..3 {
                    assert!(
                        (got[c] as f64 - want[c]).abs() < 1e-5 + 1e-5 * want[c],
                        "{mode}: pixel ({i}, {j}) channel {c}: {} vs {}",
                        got[c],
                        want[c]
                    );
                }
            }
        }
    }
}

#[test]
fn bilinear_lookups_average_the_interpolant_over_each_texel() {
    let w = [0.125, 0.75, 0.125];
    for mode in ["repeat", "mirror", "clamp"] {
        let img = render("bilinear", mode);
        let mut worst = 0.0f64;
        for j in 0..N {
            for i in 0..N {
                let (x, y) = lookup(i, j);
                for c in 0..3 {
                    let (mut want, mut lo, mut hi) = (0.0, f64::INFINITY, f64::NEG_INFINITY);
                    for (a, wa) in w.iter().enumerate() {
                        for (b, wb) in w.iter().enumerate() {
                            let t =
                                texel(wrap(mode, x + a as i64 - 1), wrap(mode, y + b as i64 - 1))
                                    [c];
                            want += wa * wb * t;
                            // The interpolant over the footprint stays within the 3×3 texels
                            // it blends with non-zero weight.
                            lo = lo.min(t);
                            hi = hi.max(t);
                        }
                    }
                    let sigma = (hi - lo) / 2.0 / (SPP as f64).sqrt();
                    let got = img.pixel(i as u32, j as u32)[c] as f64;
                    let tol = 6.0 * sigma + 1e-5 + 1e-5 * want;
                    worst = worst.max((got - want).abs() / tol);
                    assert!(
                        (got - want).abs() <= tol,
                        "{mode}: pixel ({i}, {j}) channel {c}: {got} vs {want} (±{tol})"
                    );
                }
            }
        }
        eprintln!("{mode}: worst error / tolerance {worst:.3}");
    }
}
