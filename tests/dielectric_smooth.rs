//! The smooth `dielectric` and `thindielectric` BSDFs, built through the scene loader, at many
//! angles and for η ∈ {1, 1 + 10⁻⁶, 1.33, 1.5, 2.42, 4} and their inverses, from both sides:
//! - the reflection probability equals the Fresnel reflectance F, compared with the closed form
//!   of Hecht (Optics §4.6) written here independently, both as the sample's pdf and as the
//!   measured fraction of reflected samples over a stratified u1 grid;
//! - refracted directions obey Snell's law (sinθt·η_t = sinθi·η_i) and turn to the opposite
//!   azimuth; reflected ones are mirrored;
//! - total internal reflection starts exactly at arcsin(1/η);
//! - importance-mode weights sum to exactly 1 (reflection + transmission), radiance-mode
//!   transmission is scaled by (η_i/η_t)², and the sample's η undoes it;
//! - nothing is NaN or Inf, down to cosθ = 10⁻⁷ and at exactly grazing incidence.
//!
//! All checks are deterministic (stratified u1, no random numbers).

use glam::{Vec2, Vec3};
use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, ShadingPoint, TransportMode};
use luz_tests::root;
use std::sync::Arc;

fn bsdf(xml: &str) -> Arc<dyn Bsdf> {
    let scene = format!(
        r#"<scene version="3.0.0"><sensor type="perspective"><film type="hdrfilm"><integer name="width" value="1"/><integer name="height" value="1"/></film></sensor><shape type="sphere">{xml}</shape></scene>"#
    );
    let loaded =
        luz_scene::load_str(&scene, "test.xml", &root(), &[]).unwrap_or_else(|e| panic!("{e}"));
    loaded.scene.instances[0].bsdf.clone()
}

fn dielectric(int_ior: f64, ext_ior: f64) -> Arc<dyn Bsdf> {
    bsdf(&format!(
        r#"<bsdf type="dielectric"><float name="int_ior" value="{int_ior}"/><float name="ext_ior" value="{ext_ior}"/></bsdf>"#
    ))
}

/// Unpolarized Fresnel reflectance from the closed forms Rs = sin²(θi−θt)/sin²(θi+θt),
/// Rp = tan²(θi−θt)/tan²(θi+θt), in f64.
fn fresnel_closed_form(theta_i: f64, n1: f64, n2: f64) -> f64 {
    let s = n1 / n2 * theta_i.sin();
    if s >= 1.0 {
        return 1.0;
    }
    let theta_t = s.asin();
    if theta_i < 1e-9 || (n1 - n2).abs() < 1e-12 * n1 {
        let r = (n1 - n2) / (n1 + n2);
        return r * r;
    }
    let rs = ((theta_i - theta_t).sin() / (theta_i + theta_t).sin()).powi(2);
    let rp = ((theta_i - theta_t).tan() / (theta_i + theta_t).tan()).powi(2);
    0.5 * (rs + rp)
}

const ETAS: [f64; 6] = [1.0, 1.0 + 1e-6, 1.33, 1.5, 2.42, 4.0];

/// Incidence angles in degrees: a regular sweep plus the awkward ones.
fn angles() -> Vec<f64> {
    let mut a: Vec<f64> = (0..90).map(|k| k as f64).collect();
    a.extend([0.5, 24.4, 48.7, 48.8, 89.5, 89.9, 89.99]);
    a
}

/// Direction at angle θ from the normal, on the outside (`side` = 1) or inside (−1), with a
/// generic azimuth.
fn direction(theta: f64, side: f64) -> Vec3 {
    let (s, c) = theta.sin_cos();
    let phi = 0.7f64;
    Vec3::new(
        (s * phi.cos()) as f32,
        (s * phi.sin()) as f32,
        (side * c) as f32,
    )
}

struct Counts {
    reflect: usize,
    n: usize,
}

#[test]
fn sampled_lobes_follow_fresnel_snell_and_the_mirror_law() {
    let sp = ShadingPoint::default();
    let importance = BsdfContext {
        mode: TransportMode::Importance,
    };
    let radiance = BsdfContext::default();
    let mut checked = 0;
    for &eta in &ETAS {
        for &(int_ior, ext_ior) in &[(eta, 1.0), (1.0, eta)] {
            let b = dielectric(int_ior, ext_ior);
            assert!(b.flags().is_delta());
            assert_eq!(b.eval(&radiance, &sp, Vec3::Z, -Vec3::Z), Vec3::ZERO);
            assert_eq!(b.pdf(&radiance, &sp, Vec3::Z, -Vec3::Z), 0.0);
            for side in [1.0, -1.0] {
                // The relative indices of the medium wi is in and of the other one, from the
                // f32 η the model holds (near η = 1 and grazing, F depends on η − 1 strongly).
                let eta_rel = (int_ior as f32 / ext_ior as f32) as f64;
                let (n_i, n_t) = if side > 0.0 {
                    (1.0, eta_rel)
                } else {
                    (eta_rel, 1.0)
                };
                for deg in angles() {
                    let theta = deg.to_radians();
                    let wi = direction(theta, side);
                    let theta = (wi.z.abs() as f64).acos(); // the angle wi really has in f32
                    let f_expected = fresnel_closed_form(theta, n_i, n_t);
                    // The model works in f32: near η = 1 at grazing incidence F depends on
                    // η − 1 and cos²θi so strongly that their rounding matters. Accept the
                    // closed form's range over η and cos θi within 2 f32 ulps (a range of a few
                    // 1e-7 elsewhere).
                    let (f_lo, f_hi) = {
                        let u = 2.0 * f32::EPSILON as f64;
                        let mut v = [f_expected; 2];
                        for de in [-u, u] {
                            for dc in [-u, u] {
                                let th = ((theta.cos() * (1.0 + dc)).min(1.0)).acos();
                                let f = fresnel_closed_form(th, n_i, n_t * (1.0 + de));
                                v = [v[0].min(f), v[1].max(f)];
                            }
                        }
                        (v[0] - 2e-5, v[1] + 2e-5)
                    };
                    let n = 2000;
                    let mut c = Counts { reflect: 0, n };
                    let (mut pdf_r, mut pdf_t) = (None, None);
                    for k in 0..n {
                        let u1 = (k as f32 + 0.5) / n as f32;
                        let s = b
                            .sample(&importance, &sp, wi, u1, Vec2::new(0.3, 0.6))
                            .unwrap();
                        let sr = b
                            .sample(&radiance, &sp, wi, u1, Vec2::new(0.3, 0.6))
                            .unwrap();
                        assert!(s.wo.is_finite() && s.weight.is_finite() && s.pdf.is_finite());
                        assert!((s.wo.length() - 1.0).abs() < 1e-5);
                        assert_eq!((s.wo, s.lobe, s.pdf), (sr.wo, sr.lobe, sr.pdf));
                        // Importance: every lobe has weight exactly 1.
                        assert_eq!(s.weight, Vec3::ONE);
                        if s.lobe == BsdfFlags::DELTA_REFLECTION {
                            c.reflect += 1;
                            assert_eq!(s.wo, Vec3::new(-wi.x, -wi.y, wi.z));
                            assert_eq!((s.eta, sr.weight), (1.0, Vec3::ONE));
                            pdf_r = Some(s.pdf);
                        } else {
                            assert_eq!(s.lobe, BsdfFlags::DELTA_TRANSMISSION);
                            assert!(s.wo.z * wi.z < 0.0, "transmission crosses the surface");
                            // Snell: |wo_xy| η_t = |wi_xy| η_i, opposite azimuth.
                            let (st, si) = (
                                Vec2::new(s.wo.x, s.wo.y).length() as f64,
                                Vec2::new(wi.x, wi.y).length() as f64,
                            );
                            assert!(
                                (st * n_t - si * n_i).abs() <= 2e-6 * (si * n_i).max(1e-6),
                                "η_i={n_i} η_t={n_t} θ={deg}°: sinθt η_t = {} vs sinθi η_i = {}",
                                st * n_t,
                                si * n_i
                            );
                            let cross = s.wo.x * wi.y - s.wo.y * wi.x;
                            assert!(cross.abs() < 1e-6 && s.wo.x * wi.x + s.wo.y * wi.y <= 0.0);
                            // The sample's η is η_t/η_i; radiance is scaled by (η_i/η_t)².
                            let eta_it = n_t / n_i;
                            assert!((s.eta as f64 / eta_it - 1.0).abs() < 1e-6);
                            let w = sr.weight.x as f64;
                            assert!(
                                (w * eta_it * eta_it - 1.0).abs() < 1e-5,
                                "radiance weight {w}"
                            );
                            assert!(
                                (sr.weight * sr.eta * sr.eta - Vec3::ONE)
                                    .abs()
                                    .max_element()
                                    < 1e-5
                            );
                            pdf_t = Some(s.pdf);
                        }
                    }
                    // The lobe probabilities are F and 1 − F and add up to exactly 1.
                    let (pr, pt) = (pdf_r.unwrap_or(0.0) as f64, pdf_t.unwrap_or(0.0) as f64);
                    if let (Some(r), Some(t)) = (pdf_r, pdf_t) {
                        assert!(((r + t) as f64 - 1.0).abs() < 1e-6);
                    }
                    let f_pdf = if pdf_r.is_some() { pr } else { 1.0 - pt };
                    assert!(
                        (f_lo..=f_hi).contains(&f_pdf),
                        "η_i={n_i} η_t={n_t} θ={deg}°: F = {f_pdf}, closed form {f_expected} (accepted {f_lo}..{f_hi})"
                    );
                    let frac = c.reflect as f64 / c.n as f64;
                    assert!(
                        frac >= f_lo - 1.0 / n as f64 && frac <= f_hi + 1.0 / n as f64,
                        "η_i={n_i} η_t={n_t} θ={deg}°: reflected fraction {frac}, F = {f_expected}"
                    );
                    if n_i == n_t {
                        // Index matched: straight through, never reflected.
                        assert_eq!(c.reflect, 0);
                    }
                    checked += 1;
                }
            }
        }
    }
    assert_eq!(checked, 12 * 2 * angles().len());
}

#[test]
fn index_matched_interface_is_invisible() {
    let b = dielectric(1.0, 1.0);
    let sp = ShadingPoint::default();
    for deg in [0.0, 30.0, 89.9] {
        for side in [1.0, -1.0] {
            let wi = direction(f64::to_radians(deg), side);
            for u1 in [0.0, 0.5, 0.999_999] {
                let s = b
                    .sample(&BsdfContext::default(), &sp, wi, u1, Vec2::ZERO)
                    .unwrap();
                assert_eq!(s.wo, -wi);
                assert_eq!((s.weight, s.pdf, s.eta), (Vec3::ONE, 1.0, 1.0));
            }
        }
    }
}

#[test]
fn total_internal_reflection_starts_exactly_at_the_critical_angle() {
    let sp = ShadingPoint::default();
    let ctx = BsdfContext::default();
    let cases = [
        ("water (1.33) into air (1)", 1.33, 1.0, 48.753),
        ("diamond (2.42) into air (1)", 2.42, 1.0, 24.41),
    ];
    for (name, n_in, n_out, crit_deg) in cases {
        let b = dielectric(n_in, n_out);
        let crit = (n_out / n_in).asin();
        eprintln!("{name}: critical angle {:.3}°", crit.to_degrees());
        assert!((crit.to_degrees() - crit_deg).abs() < 0.01);
        for (delta, tir) in [(-2e-4, false), (2e-4, true), (-1e-3, false), (1e-3, true)] {
            // From inside (below the surface): wi.z < 0.
            let wi = direction(crit + delta, -1.0);
            let transmits = (0..1000).any(|k| {
                let u1 = (k as f32 + 0.5) / 1000.0;
                b.sample(&ctx, &sp, wi, u1, Vec2::ZERO).unwrap().lobe
                    == BsdfFlags::DELTA_TRANSMISSION
            });
            assert_eq!(!transmits, tir, "{name}: θ = crit {delta:+} rad");
            if tir {
                let s = b.sample(&ctx, &sp, wi, 0.999_999, Vec2::ZERO).unwrap();
                assert_eq!((s.pdf, s.lobe), (1.0, BsdfFlags::DELTA_REFLECTION));
            }
        }
        // Entering the denser medium never reflects totally.
        let wi = direction(89.9f64.to_radians(), 1.0);
        let s = b.sample(&ctx, &sp, wi, 0.999_999, Vec2::ZERO).unwrap();
        assert_eq!(s.lobe, BsdfFlags::DELTA_TRANSMISSION);
    }
    // The named presets: Mitsuba's water and diamond against its air.
    for (name, crit_deg) in [("water", 48.62), ("diamond", 24.42)] {
        let b = bsdf(&format!(
            r#"<bsdf type="dielectric"><string name="int_ior" value="{name}"/></bsdf>"#
        ));
        let n = if name == "water" { 1.3330 } else { 2.419 };
        let crit = (1.000277f64 / n).asin();
        assert!(
            (crit.to_degrees() - crit_deg).abs() < 0.01,
            "{}",
            crit.to_degrees()
        );
        let inside_tir = b
            .sample(
                &ctx,
                &sp,
                direction(crit + 1e-3, -1.0),
                0.999_999,
                Vec2::ZERO,
            )
            .unwrap();
        let inside_not = b
            .sample(
                &ctx,
                &sp,
                direction(crit - 1e-3, -1.0),
                0.999_999,
                Vec2::ZERO,
            )
            .unwrap();
        assert_eq!(inside_tir.lobe, BsdfFlags::DELTA_REFLECTION, "{name}");
        assert_eq!(inside_not.lobe, BsdfFlags::DELTA_TRANSMISSION, "{name}");
    }
}

#[test]
fn grazing_incidence_never_produces_nan() {
    let sp = ShadingPoint::default();
    for &eta in &ETAS {
        for &(a, b_) in &[(eta, 1.0), (1.0, eta)] {
            for xml in [
                format!(
                    r#"<bsdf type="dielectric"><float name="int_ior" value="{a}"/><float name="ext_ior" value="{b_}"/></bsdf>"#
                ),
                format!(
                    r#"<bsdf type="thindielectric"><float name="int_ior" value="{a}"/><float name="ext_ior" value="{b_}"/></bsdf>"#
                ),
            ] {
                let b = bsdf(&xml);
                for z in [1e-7f32, -1e-7, 1e-6, -1e-6, 1e-30, -1e-30] {
                    let wi = Vec3::new((1.0 - z * z).sqrt(), 0.0, z);
                    for mode in [TransportMode::Radiance, TransportMode::Importance] {
                        for u1 in [0.0, 0.5, 0.999_999] {
                            let ctx = BsdfContext { mode };
                            if let Some(s) = b.sample(&ctx, &sp, wi, u1, Vec2::ZERO) {
                                assert!(
                                    s.wo.is_finite()
                                        && s.weight.is_finite()
                                        && s.pdf.is_finite()
                                        && s.eta.is_finite(),
                                    "{xml} z={z}: {s:?}"
                                );
                                assert!(s.weight.min_element() >= 0.0 && s.pdf >= 0.0);
                            }
                        }
                    }
                }
                // Exactly tangent: no sample.
                assert!(
                    b.sample(&BsdfContext::default(), &sp, Vec3::X, 0.5, Vec2::ZERO)
                        .is_none()
                );
            }
        }
    }
}

#[test]
fn colour_parameters_scale_their_lobe_only() {
    let b = bsdf(
        r#"<bsdf type="dielectric"><rgb name="specular_reflectance" value="0.2, 0.4, 0.6"/>
            <rgb name="specular_transmittance" value="0.9, 0.8, 0.7"/></bsdf>"#,
    );
    let ctx = BsdfContext {
        mode: TransportMode::Importance,
    };
    let sp = ShadingPoint::default();
    let wi = direction(0.5, 1.0);
    let r = b.sample(&ctx, &sp, wi, 0.0, Vec2::ZERO).unwrap();
    let t = b.sample(&ctx, &sp, wi, 0.999, Vec2::ZERO).unwrap();
    assert_eq!(r.weight, Vec3::new(0.2, 0.4, 0.6));
    assert_eq!(t.weight, Vec3::new(0.9, 0.8, 0.7));
}

#[test]
fn bad_parameters_are_reported() {
    for (xml, needle) in [
        (r#"<string name="int_ior" value="unobtainium"/>"#, "bk7"),
        (r#"<float name="int_ior" value="-1.5"/>"#, "positive"),
        (r#"<float name="ext_ior" value="0"/>"#, "positive"),
        (r#"<float name="alpha" value="0.1"/>"#, "alpha"),
    ] {
        let scene = format!(
            r#"<scene version="3.0.0"><sensor type="perspective"><film type="hdrfilm"><integer name="width" value="1"/><integer name="height" value="1"/></film></sensor><shape type="sphere"><bsdf type="dielectric">{xml}</bsdf></shape></scene>"#
        );
        let err = match luz_scene::load_str(&scene, "test.xml", &root(), &[]) {
            Ok(_) => panic!("{xml} was accepted"),
            Err(e) => e.to_string(),
        };
        assert!(err.contains(needle) && err.contains("test.xml:"), "{err}");
    }
}

/// Mitsuba 3.9.1 (`mi.load_dict({"type": …})` with default parameters, scalar_rgb,
/// `bsdf.sample` with sample1 = 0 and 0.9999): the reflection probability at θi, and the
/// radiance weight of the transmitted sample (1/η² for `dielectric`, 1 for `thindielectric`).
const MITSUBA_DEFAULTS: &[(&str, f64, f64, f32)] = &[
    ("thindielectric", 0.0, 0.077_914_33, 1.0),
    ("thindielectric", 30.0, 0.080_739_05, 1.0),
    ("thindielectric", 60.0, 0.164_935_41, 1.0),
    ("thindielectric", 85.0, 0.760_275_48, 1.0),
    ("thindielectric", 120.0, 0.164_935_41, 1.0),
    ("dielectric", 0.0, 0.040_536_35, 0.441_976),
    ("dielectric", 30.0, 0.042_067_78, 0.441_976),
    ("dielectric", 60.0, 0.089_879_89, 0.441_976),
    ("dielectric", 85.0, 0.613_261_64, 0.441_976),
    ("dielectric", 120.0, 1.0, 1.0),
];

#[test]
fn defaults_match_mitsuba() {
    let sp = ShadingPoint::default();
    let ctx = BsdfContext::default();
    for &(plugin, deg, r_mi, w_t) in MITSUBA_DEFAULTS {
        let b = bsdf(&format!(r#"<bsdf type="{plugin}"/>"#));
        // θ > 90°: from below, inside the glass.
        let wi = direction(f64::to_radians(deg), 1.0);
        let r = b.sample(&ctx, &sp, wi, 0.0, Vec2::ZERO).unwrap();
        let t = b.sample(&ctx, &sp, wi, 0.9999, Vec2::ZERO).unwrap();
        assert_eq!(r.lobe, BsdfFlags::DELTA_REFLECTION);
        assert!(
            (r.pdf as f64 - r_mi).abs() < 2e-6,
            "{plugin} θ={deg}: R = {} vs {r_mi}",
            r.pdf
        );
        if r_mi < 1.0 {
            assert_eq!(t.lobe, BsdfFlags::DELTA_TRANSMISSION);
            assert!(
                (t.weight.x - w_t).abs() < 2e-6,
                "{plugin} θ={deg}: {}",
                t.weight.x
            );
        }
    }
}
