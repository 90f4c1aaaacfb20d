//! Spectra in RGB mode: Mitsuba 3's conversion of `<spectrum>` values to the linear sRGB
//! colours its `*_rgb` variants render with.
//!
//! - A uniform value `v` is `v` (grey), except on an emitter, where Mitsuba gives it the colour
//!   of an equal-energy spectrum in sRGB, `v · M·(1, 1, 1)` (M = XYZ → linear sRGB; a reddish
//!   (1.2048, 0.9483, 0.9089) per unit), for consistency with its spectral variants.
//! - Wavelength:value pairs (or a `.spd` file) are integrated against the CIE 1931 colour
//!   matching functions: a Riemann sum of 1000 samples over 360–830 nm, the spectrum linearly
//!   interpolated between its entries and zero outside them; for reflectances (everything
//!   not on an emitter) weighted by the D65 illuminant, so that a constant 1 gives white; the
//!   XYZ result, times `MI_CIE_Y_NORMALIZATION`, goes through M. Reflectance colours are then
//!   clipped to [0, 1] (a warning, as Mitsuba's), emitter colours and the unbounded conductor
//!   indices `eta` and `k` only to ≥ 0.
//!
//! Checked against Mitsuba 3.9.1 (`mi.traverse` of BSDFs and emitters built from the same
//! spectra) in this module's tests.

use glam::Vec3;

/// Mitsuba's XYZ → linear sRGB matrix (rows; `xyz_to_srgb`).
const XYZ_TO_SRGB: [[f64; 3]; 3] = [
    [3.240479, -1.537150, -0.498535],
    [-0.969256, 1.875991, 0.041556],
    [0.055648, -0.204043, 1.057311],
];
/// 1 / ∫ ȳ(λ) dλ (Mitsuba's `MI_CIE_Y_NORMALIZATION`, 1/106.75).
const CIE_Y_NORMALIZATION: f64 = 0.009367658735689113;
const CIE_MIN: f64 = 360.0;
const CIE_MAX: f64 = 830.0;
const STEPS: usize = 1000;

/// What a spectrum describes, which decides its conversion.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpectrumKind {
    /// A reflectance or other bounded quantity: D65-weighted, clipped to [0, 1].
    Reflectance,
    /// `eta` and `k`: D65-weighted, only clipped to ≥ 0.
    Unbounded,
    /// An emitter's radiance, intensity or irradiance: unweighted, clipped to ≥ 0.
    Emission,
}

impl SpectrumKind {
    /// The kind of the parameter `name` of an element with tag `tag` (Mitsuba's rules).
    pub fn of(tag: &str, name: &str) -> Self {
        if tag == "emitter" {
            SpectrumKind::Emission
        } else if name == "eta" || name == "k" {
            SpectrumKind::Unbounded
        } else {
            SpectrumKind::Reflectance
        }
    }
}

/// The colour of a uniform spectrum of value `v`.
pub fn uniform_to_rgb(v: f64, kind: SpectrumKind) -> Vec3 {
    match kind {
        SpectrumKind::Emission => {
            let m = XYZ_TO_SRGB.map(|r| (v * (r[0] + r[1] + r[2])) as f32);
            Vec3::from(m)
        }
        _ => Vec3::splat(v as f32),
    }
}

/// The colour of a piecewise-linear spectrum (`wavelengths` in nm, strictly increasing, at
/// least two), and whether it had to be clipped (then the unclipped colour is returned too).
pub fn pairs_to_rgb(
    wavelengths: &[f64],
    values: &[f64],
    kind: SpectrumKind,
) -> (Vec3, Option<Vec3>) {
    assert!(wavelengths.len() >= 2 && wavelengths.len() == values.len());
    let (first, last) = (wavelengths[0], wavelengths[wavelengths.len() - 1]);
    let mut xyz = [0.0f64; 3];
    let mut k = 0;
    for i in 0..STEPS {
        let w = CIE_MIN + (i as f64 / (STEPS - 1) as f64) * (CIE_MAX - CIE_MIN);
        if w < first || w > last {
            continue;
        }
        // The interval [wavelengths[k], wavelengths[k + 1]] holding w (k ≤ len − 2).
        while k + 2 < wavelengths.len() && wavelengths[k + 1] <= w {
            k += 1;
        }
        let (w0, w1, v0, v1) = (wavelengths[k], wavelengths[k + 1], values[k], values[k + 1]);
        let v = ((w - w1) * v0 + (w0 - w) * v1) / (w0 - w1) * CIE_Y_NORMALIZATION;
        let c = cie_xyz(w);
        let weight = if kind == SpectrumKind::Emission {
            1.0
        } else {
            d65(w)
        };
        for j in 0..3 {
            xyz[j] += c[j] * v * weight;
        }
    }
    let xyz = xyz.map(|c| c * (CIE_MAX - CIE_MIN) / STEPS as f64);
    let rgb = XYZ_TO_SRGB.map(|r| r[0] * xyz[0] + r[1] * xyz[1] + r[2] * xyz[2]);
    let rgb = Vec3::new(rgb[0] as f32, rgb[1] as f32, rgb[2] as f32);
    let clipped = match kind {
        SpectrumKind::Reflectance => rgb.clamp(Vec3::ZERO, Vec3::ONE),
        _ => rgb.max(Vec3::ZERO),
    };
    if clipped == rgb {
        (rgb, None)
    } else {
        (clipped, Some(rgb))
    }
}

/// Linear interpolation in a 5 nm table from 360 nm; 0 outside.
fn lerp_table(t: &[f32; 95], w: f64) -> f64 {
    if !(CIE_MIN..=CIE_MAX).contains(&w) {
        return 0.0;
    }
    let x = (w - CIE_MIN) / 5.0;
    let i = (x.floor() as usize).min(93);
    let f = x - i as f64;
    (1.0 - f) * t[i] as f64 + f * t[i + 1] as f64
}

fn cie_xyz(w: f64) -> [f64; 3] {
    [
        lerp_table(&CIE_X, w),
        lerp_table(&CIE_Y, w),
        lerp_table(&CIE_Z, w),
    ]
}

fn d65(w: f64) -> f64 {
    lerp_table(&D65, w)
}

// The CIE 1931 2° colour matching functions and the CIE D65 illuminant (CIE 015:2018), every
// 5 nm from 360 to 830 nm; D65 scaled by 1/98.997 (Mitsuba's `MI_CIE_D65_NORMALIZATION`), so
// that ∫ D65·ȳ = ∫ ȳ. The f32 values are those Mitsuba 3.9.1's `cie1931_xyz` and `cie_d65`
// return at the nodes, which it interpolates linearly, as `lerp_table` does.
const CIE_X: [f32; 95] = [
    0.0001299,
    0.0002321,
    0.0004149,
    0.0007416,
    0.001368,
    0.002236,
    0.004243,
    0.00765,
    0.01431,
    0.02319,
    0.04351,
    0.07763,
    0.13438,
    0.21477,
    0.2839,
    0.3285,
    0.34828,
    0.34806,
    0.3362,
    0.3187,
    0.2908,
    0.2511,
    0.19536,
    0.1421,
    0.09564,
    0.05795001,
    0.03201,
    0.0147,
    0.0049,
    0.0024,
    0.0093,
    0.0291,
    0.06327,
    0.1096,
    0.1655,
    0.2257499,
    0.2904,
    0.3597,
    0.4334499,
    0.5120501,
    0.5945,
    0.6784,
    0.7621,
    0.8425,
    0.9163,
    0.9786,
    1.0263,
    1.0567,
    1.0622,
    1.0456,
    1.0026,
    0.9384,
    0.8544499,
    0.7514,
    0.6424,
    0.5419,
    0.4479,
    0.3608,
    0.2835,
    0.2187,
    0.1649,
    0.1212,
    0.0874,
    0.0636,
    0.04677,
    0.0329,
    0.0227,
    0.01584,
    0.01135916,
    0.008110916,
    0.005790346,
    0.004109457,
    0.002899327,
    0.00204919,
    0.001439971,
    0.0009999493,
    0.0006900786,
    0.0004760213,
    0.0003323011,
    0.0002348261,
    0.0001661505,
    0.000117413,
    0.00008307527,
    0.00005870652,
    0.00004150994,
    0.00002935326,
    0.00002067383,
    0.00001455977,
    0.00001025398,
    0.000007221456,
    0.000005085868,
    0.000003581652,
    0.000002522525,
    0.000001776509,
    0.000001251141,
];
const CIE_Y: [f32; 95] = [
    0.000003917,
    0.000006965,
    0.00001239,
    0.00002202,
    0.000039,
    0.000064,
    0.00012,
    0.000217,
    0.000396,
    0.00064,
    0.00121,
    0.00218,
    0.004,
    0.0073,
    0.0116,
    0.01684,
    0.023,
    0.0298,
    0.038,
    0.048,
    0.06,
    0.0739,
    0.09098,
    0.1126,
    0.13902,
    0.1693,
    0.20802,
    0.2586,
    0.323,
    0.4073,
    0.503,
    0.6082,
    0.71,
    0.7932,
    0.862,
    0.9148501,
    0.954,
    0.9803,
    0.9949501,
    1.0,
    0.995,
    0.9786,
    0.952,
    0.9154,
    0.87,
    0.8163,
    0.757,
    0.6949,
    0.631,
    0.5668,
    0.503,
    0.4412,
    0.381,
    0.321,
    0.265,
    0.217,
    0.175,
    0.1382,
    0.107,
    0.0816,
    0.061,
    0.04458,
    0.032,
    0.0232,
    0.017,
    0.01192,
    0.00821,
    0.005723,
    0.004102,
    0.002929,
    0.002091,
    0.001484,
    0.001047,
    0.00074,
    0.00052,
    0.0003611,
    0.0002492,
    0.0001719,
    0.00012,
    0.0000848,
    0.00006,
    0.0000424,
    0.00003,
    0.0000212,
    0.00001499,
    0.0000106,
    0.0000074657,
    0.0000052578,
    0.0000037029,
    0.0000026078,
    0.0000018366,
    0.0000012934,
    0.00000091093,
    0.00000064153,
    0.00000045181,
];
const CIE_Z: [f32; 95] = [
    0.0006061,
    0.001086,
    0.001946,
    0.003486,
    0.006450001,
    0.01054999,
    0.02005001,
    0.03621,
    0.06785001,
    0.1102,
    0.2074,
    0.3713,
    0.6456,
    1.0390501,
    1.3856,
    1.62296,
    1.74706,
    1.7826,
    1.77211,
    1.7441,
    1.6692,
    1.5281,
    1.28764,
    1.0419,
    0.8129501,
    0.6162,
    0.46518,
    0.3533,
    0.272,
    0.2123,
    0.1582,
    0.1117,
    0.07824999,
    0.05725001,
    0.04216,
    0.02984,
    0.0203,
    0.0134,
    0.008749999,
    0.005749999,
    0.0039,
    0.002749999,
    0.0021,
    0.0018,
    0.001650001,
    0.0014,
    0.0011,
    0.001,
    0.0008,
    0.0006,
    0.00034,
    0.00024,
    0.00019,
    0.0001,
    0.00004999999,
    0.00003,
    0.00002,
    0.00001,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
];
const D65: [f32; 95] = [
    0.47110626, 0.49863625, 0.52616626, 0.51549125, 0.5048162, 0.5284158, 0.55201644, 0.69397265,
    0.8359299, 0.880027, 0.92412513, 0.9339526, 0.9437802, 0.9096904, 0.8756016, 0.9674353,
    1.05927, 1.1205949, 1.1819298, 1.1859906, 1.1900512, 1.1751418, 1.1602424, 1.1656061, 1.17097,
    1.1350498, 1.0991297, 1.1018672, 1.1046146, 1.0967761, 1.0889375, 1.073725, 1.0585124,
    1.0731492, 1.0877961, 1.0712098, 1.0546235, 1.0528052, 1.0509971, 1.0305623, 1.0101273,
    0.99161273, 0.9730981, 0.9703394, 0.9675808, 0.9317092, 0.89583755, 0.9025074, 0.9091773,
    0.9071206, 0.905065, 0.8954668, 0.88586855, 0.86359423, 0.84132093, 0.8433947, 0.8454686,
    0.82692057, 0.8083726, 0.8093211, 0.8102696, 0.8206901, 0.8311106, 0.8109403, 0.7907702,
    0.7475215, 0.70427394, 0.71380854, 0.72334313, 0.7371808, 0.7510196, 0.68664926, 0.62227887,
    0.6641062, 0.7059336, 0.7322039, 0.7584743, 0.70042026, 0.6423673, 0.5556246, 0.46888295,
    0.5718513, 0.6748196, 0.65753335, 0.64024705, 0.64489967, 0.6495523, 0.6250456, 0.6005399,
    0.5626955, 0.5248521, 0.5525376, 0.58022326, 0.59472764, 0.6092331,
];

#[cfg(test)]
mod tests {
    use super::*;

    /// (wavelength, value) pairs from "400:0.1, 500:0.5, …".
    fn pairs(s: &str) -> (Vec<f64>, Vec<f64>) {
        s.split(',')
            .map(|p| {
                let (w, v) = p.trim().split_once(':').unwrap();
                (w.parse::<f64>().unwrap(), v.parse::<f64>().unwrap())
            })
            .unzip()
    }

    #[track_caller]
    fn check(spec: &str, kind: SpectrumKind, mitsuba: [f32; 3]) {
        let (w, v) = pairs(spec);
        let (rgb, _) = pairs_to_rgb(&w, &v, kind);
        let m = Vec3::from(mitsuba);
        assert!(
            ((rgb - m) / m.max(Vec3::splat(1e-3))).abs().max_element() < 2e-5,
            "{spec} as {kind:?}: {rgb} but Mitsuba 3.9.1 gives {m}"
        );
    }

    /// The colours Mitsuba 3.9.1 (scalar_rgb) builds from these spectra: `mi.traverse` of a
    /// diffuse `reflectance`, a conductor `eta` and an area emitter's `radiance`.
    #[test]
    fn pairs_convert_as_in_mitsuba() {
        use SpectrumKind::*;
        let l = "400:0.1, 500:0.5, 600:0.9, 700:0.3";
        check(l, Reflectance, [0.854797, 0.68754, 0.265015]);
        check(l, Unbounded, [0.854797, 0.68754, 0.265015]);
        check(l, Emission, [0.999234, 0.6597, 0.229444]);
        let h = "400:1.5, 500:2.5, 600:0.9, 700:3";
        check(h, Emission, [1.24675, 1.74116, 1.87912]);
        check(h, Unbounded, [0.923008, 1.8537, 2.07787]);
        check(h, Reflectance, [0.923008, 1.0, 1.0]);
        check("400:1, 700:1", Reflectance, [0.995342, 0.999756, 0.994909]);
        check("300:1, 900:1", Reflectance, [0.998985, 0.998874, 0.998802]);
        check("300:1, 900:1", Emission, [1.20488, 0.948228, 0.909267]);
        check("400:10, 700:10", Emission, [11.9969, 9.4952, 9.03443]);
        check(
            "400:0.1, 500:0.5, 600:0.9",
            Reflectance,
            [0.223602, 0.711799, 0.274743],
        );
        // Out of gamut: Mitsuba clips (−0.039173, 0.0222131, 0.340056) to 0.
        check("400:0.1, 500:0.5", Reflectance, [0.0, 0.0222131, 0.340056]);
        let (w, v) = pairs("400:0.1, 500:0.5");
        let (_, unclipped) = pairs_to_rgb(&w, &v, Reflectance);
        let u = unclipped.expect("clipped");
        assert!((u.x + 0.039173).abs() < 1e-5, "{u}");
        assert!(pairs_to_rgb(&w, &v, Emission).1.is_some());
        let (w, v) = pairs(l);
        assert!(pairs_to_rgb(&w, &v, Reflectance).1.is_none());
    }

    #[test]
    fn uniform_values_are_grey_except_on_emitters() {
        assert_eq!(
            uniform_to_rgb(0.25, SpectrumKind::Reflectance),
            Vec3::splat(0.25)
        );
        assert_eq!(
            uniform_to_rgb(2.0, SpectrumKind::Unbounded),
            Vec3::splat(2.0)
        );
        // Mitsuba 3.9.1: a point light's intensity "2" is (2.40959, 1.89658, 1.81783), an area
        // light's radiance "2.5" is (3.01198, 2.37073, 2.27229).
        for (v, m) in [
            (2.0, Vec3::new(2.40959, 1.89658, 1.81783)),
            (2.5, Vec3::new(3.01198, 2.37073, 2.27229)),
        ] {
            let c = uniform_to_rgb(v, SpectrumKind::Emission);
            assert!(((c - m) / m).abs().max_element() < 1e-5, "{c} vs {m}");
        }
    }

    #[test]
    fn tables_are_the_cie_data() {
        // ȳ peaks at 555 nm with 1; the sum of ȳ over 5 nm steps is ∫ȳ ≈ 106.86 / 5.
        assert_eq!(CIE_Y[39], 1.0);
        let sum: f64 = CIE_Y.iter().map(|&y| y as f64 * 5.0).sum();
        assert!((sum - 106.86).abs() < 0.1, "{sum}");
        // D65 is 100 at 560 nm before Mitsuba's 1/98.997 scaling.
        assert!(
            (D65[40] as f64 * 98.9974 - 100.0).abs() < 1e-3,
            "{}",
            D65[40]
        );
        assert_eq!(lerp_table(&CIE_Y, 830.5), 0.0);
        assert!((lerp_table(&CIE_Y, 557.5) - 0.9975).abs() < 1e-6);
    }
}
