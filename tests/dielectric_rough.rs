//! `roughdielectric`, built through the scene loader:
//! - eval and pdf equal Mitsuba 3.9.1's at fixed direction pairs (both sides, both lobes, both
//!   transport modes);
//! - radiance-mode f(wi, wo) equals importance-mode f(wo, wi) (the adjoint BSDF, Veach §5.3);
//! - every sample's weight is eval·|cos θo|/pdf and its pdf is `pdf(wi, wo)`;
//! - energy: the directional albedo (importance mode) never exceeds 1; the single-scattering loss
//!   is measured and printed per roughness, α from 10⁻⁴ to 1;
//! - χ² goodness of fit of the sampled directions against `pdf()` over the whole sphere
//!   (reflection and transmission hemispheres), for α from 10⁻³ to 1, GGX and Beckmann, visible
//!   and all-normal sampling, η ∈ {1.33, 1.5, 2.42, 4} and their inverses, from above and below;
//!   familywise α = 0.01 with the Bonferroni correction, fixed seeds; and it detects a 5% error
//!   of the pdf. (η = 1 is rejected by the plugin, as by Mitsuba; η = 1 + 10⁻⁶ makes the
//!   transmission lobe 10⁻⁶ rad wide, below what a histogram of f32 directions can bin, so it
//!   is checked for finiteness, lobe probabilities and direction instead.)

use glam::Vec3;
use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, ShadingPoint, TransportMode};
use luz_core::geometry::Frame;
use luz_core::rng::Sampler;
use luz_tests::root;
use rayon::prelude::*;
use std::sync::Arc;

fn load(xml: &str) -> luz_core::props::Result<Arc<dyn Bsdf>> {
    let scene = format!(
        r#"<scene version="3.0.0"><sensor type="perspective"><film type="hdrfilm"><integer name="width" value="1"/><integer name="height" value="1"/></film></sensor><shape type="sphere">{xml}</shape></scene>"#
    );
    luz_scene::load_str(&scene, "test.xml", &root(), &[]).map(|l| l.scene.instances[0].bsdf.clone())
}

fn rough(dist: &str, au: f32, av: f32, eta: f64, visible: bool) -> Arc<dyn Bsdf> {
    let alpha = if au == av {
        format!(r#"<float name="alpha" value="{au}"/>"#)
    } else {
        format!(r#"<float name="alpha_u" value="{au}"/><float name="alpha_v" value="{av}"/>"#)
    };
    load(&format!(
        r#"<bsdf type="roughdielectric"><string name="distribution" value="{dist}"/>{alpha}
            <boolean name="sample_visible" value="{visible}"/>
            <float name="int_ior" value="{eta}"/><float name="ext_ior" value="1"/></bsdf>"#
    ))
    .unwrap_or_else(|e| panic!("{e}"))
}

fn dir(theta_deg: f64, phi_deg: f64) -> Vec3 {
    let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
    Vec3::new(
        (t.sin() * p.cos()) as f32,
        (t.sin() * p.sin()) as f32,
        t.cos() as f32,
    )
}

/// (distribution, α_u, α_v, η, wi (θ, φ in degrees), wo, radiance mode, f = Mitsuba's eval
/// / |cos θo|, pdf), from `mi.load_dict({"type": "roughdielectric", ...})` in scalar_rgb.
#[allow(clippy::type_complexity)]
const MITSUBA: &[(&str, f32, f32, f64, (f64, f64), (f64, f64), u8, f64, f64)] = &[
    (
        "ggx",
        0.3,
        0.3,
        1.5,
        (30.0, 0.0),
        (40.0, 180.0),
        1,
        4.8372520e-02,
        3.7633512e-02,
    ),
    (
        "ggx",
        0.3,
        0.3,
        1.5,
        (30.0, 0.0),
        (160.0, 180.0),
        1,
        1.1471013e+01,
        2.4325335e+01,
    ),
    (
        "ggx",
        0.3,
        0.3,
        1.5,
        (30.0, 0.0),
        (160.0, 180.0),
        0,
        2.5809778e+01,
        2.4325335e+01,
    ),
    (
        "ggx",
        0.3,
        0.3,
        1.5,
        (60.0, 20.0),
        (150.0, 210.0),
        1,
        1.1649798e+00,
        2.2869294e+00,
    ),
    (
        "ggx",
        0.3,
        0.3,
        1.5,
        (60.0, 20.0),
        (150.0, 210.0),
        0,
        2.6212044e+00,
        2.2869294e+00,
    ),
    (
        "ggx",
        0.3,
        0.3,
        1.5,
        (150.0, 0.0),
        (140.0, 180.0),
        1,
        9.6769929e-02,
        7.5286396e-02,
    ),
    (
        "ggx",
        0.3,
        0.3,
        1.5,
        (150.0, 0.0),
        (20.0, 180.0),
        1,
        5.8272361e-01,
        2.4409263e-01,
    ),
    (
        "ggx",
        0.3,
        0.3,
        1.5,
        (150.0, 0.0),
        (20.0, 180.0),
        0,
        2.5898824e-01,
        2.4409263e-01,
    ),
    (
        "ggx",
        0.3,
        0.3,
        1.5,
        (120.0, 45.0),
        (10.0, 200.0),
        1,
        0.0,
        0.0,
    ),
    (
        "ggx",
        0.3,
        0.3,
        1.5,
        (80.0, 0.0),
        (100.0, 170.0),
        1,
        1.2278339e+00,
        7.1323156e-01,
    ),
    (
        "ggx",
        0.3,
        0.3,
        1.5,
        (80.0, 0.0),
        (100.0, 170.0),
        0,
        2.7626262e+00,
        7.1323156e-01,
    ),
    (
        "beckmann",
        0.2,
        0.2,
        1.5,
        (30.0, 0.0),
        (40.0, 180.0),
        1,
        1.0827217e-01,
        8.2941294e-02,
    ),
    (
        "beckmann",
        0.2,
        0.2,
        1.5,
        (30.0, 0.0),
        (160.0, 180.0),
        1,
        2.6036540e+01,
        5.5049274e+01,
    ),
    (
        "beckmann",
        0.2,
        0.2,
        1.5,
        (30.0, 0.0),
        (160.0, 180.0),
        0,
        5.8582210e+01,
        5.5049274e+01,
    ),
    (
        "beckmann",
        0.2,
        0.2,
        1.5,
        (60.0, 20.0),
        (150.0, 210.0),
        1,
        1.9053627e+00,
        3.7127082e+00,
    ),
    (
        "beckmann",
        0.2,
        0.2,
        1.5,
        (150.0, 0.0),
        (140.0, 180.0),
        1,
        2.1660007e-01,
        1.6592528e-01,
    ),
    (
        "beckmann",
        0.2,
        0.2,
        1.5,
        (150.0, 0.0),
        (20.0, 180.0),
        0,
        1.3978875e-12,
        1.3135847e-12,
    ),
    (
        "beckmann",
        0.2,
        0.2,
        1.5,
        (80.0, 0.0),
        (100.0, 170.0),
        1,
        0.0,
        0.0,
    ),
    (
        "ggx",
        0.1,
        0.4,
        0.7518796992481203,
        (30.0, 0.0),
        (40.0, 180.0),
        1,
        3.1998917e-02,
        2.4555665e-02,
    ),
    (
        "ggx",
        0.1,
        0.4,
        0.7518796992481203,
        (30.0, 0.0),
        (160.0, 180.0),
        1,
        1.6450227e-02,
        8.7417467e-03,
    ),
    (
        "ggx",
        0.1,
        0.4,
        0.7518796992481203,
        (30.0, 0.0),
        (160.0, 180.0),
        0,
        9.2996922e-03,
        8.7417467e-03,
    ),
    (
        "ggx",
        0.1,
        0.4,
        0.7518796992481203,
        (60.0, 20.0),
        (150.0, 210.0),
        1,
        0.0,
        0.0,
    ),
    (
        "ggx",
        0.1,
        0.4,
        0.7518796992481203,
        (150.0, 0.0),
        (140.0, 180.0),
        1,
        2.1636641e-02,
        1.6603751e-02,
    ),
    (
        "ggx",
        0.1,
        0.4,
        0.7518796992481203,
        (150.0, 0.0),
        (20.0, 180.0),
        1,
        8.2946767e+00,
        1.3792165e+01,
    ),
    (
        "ggx",
        0.1,
        0.4,
        0.7518796992481203,
        (150.0, 0.0),
        (20.0, 180.0),
        0,
        1.4672454e+01,
        1.3792165e+01,
    ),
    (
        "ggx",
        0.1,
        0.4,
        0.7518796992481203,
        (80.0, 0.0),
        (100.0, 170.0),
        1,
        2.9797488e-01,
        3.2340981e-02,
    ),
    (
        "ggx",
        0.1,
        0.4,
        0.7518796992481203,
        (80.0, 0.0),
        (100.0, 170.0),
        0,
        1.6845206e-01,
        3.2340981e-02,
    ),
    (
        "beckmann",
        0.5,
        0.5,
        2.419,
        (30.0, 0.0),
        (40.0, 180.0),
        1,
        8.2762950e-02,
        6.3400105e-02,
    ),
    (
        "beckmann",
        0.5,
        0.5,
        2.419,
        (30.0, 0.0),
        (160.0, 180.0),
        1,
        5.2735879e-01,
        2.8997712e+00,
    ),
    (
        "beckmann",
        0.5,
        0.5,
        2.419,
        (30.0, 0.0),
        (160.0, 180.0),
        0,
        3.0858721e+00,
        2.8997712e+00,
    ),
    (
        "beckmann",
        0.5,
        0.5,
        2.419,
        (60.0, 20.0),
        (150.0, 210.0),
        0,
        2.8481461e+00,
        2.4665668e+00,
    ),
    (
        "beckmann",
        0.5,
        0.5,
        2.419,
        (150.0, 0.0),
        (140.0, 180.0),
        1,
        4.7248919e-01,
        3.6194772e-01,
    ),
    (
        "beckmann",
        0.5,
        0.5,
        2.419,
        (150.0, 0.0),
        (20.0, 180.0),
        1,
        8.8401842e-01,
        1.4196308e-01,
    ),
    (
        "beckmann",
        0.5,
        0.5,
        2.419,
        (150.0, 0.0),
        (20.0, 180.0),
        0,
        1.5107395e-01,
        1.4196308e-01,
    ),
    (
        "beckmann",
        0.5,
        0.5,
        2.419,
        (120.0, 45.0),
        (10.0, 200.0),
        1,
        0.0,
        0.0,
    ),
    // Grazing incidence (θi = 80°–91°; wo from luz's sampler): GGX α = 1 with η = 4, Beckmann
    // α = (0.01, 1), and Beckmann α = 0.2 with η = 1.01, where Mitsuba's f32 half vector is still
    // accurate to 1e-4 (for the pairs where it is not, see the notes in roughdielectric.rs).
    (
        "ggx",
        1.0,
        1.0,
        4.0,
        (89.0, 40.107046),
        (107.31805, 249.518191),
        1,
        4.3199443e-02,
        4.4847098e-01,
    ),
    (
        "ggx",
        1.0,
        1.0,
        4.0,
        (89.0, 40.107046),
        (69.460233, 355.257739),
        1,
        8.3352489e-02,
        5.6298655e-02,
    ),
    (
        "ggx",
        1.0,
        1.0,
        4.0,
        (89.0, 40.107046),
        (131.265531, 163.077249),
        1,
        5.7193553e-03,
        7.5932428e-02,
    ),
    (
        "ggx",
        1.0,
        1.0,
        4.0,
        (89.0, 40.107046),
        (63.918385, 78.565998),
        1,
        7.8216517e-02,
        5.6302246e-02,
    ),
    (
        "beckmann",
        0.01,
        1.0,
        1.5,
        (80.0, 40.107046),
        (117.48613, 235.144325),
        1,
        4.0446085e+01,
        4.6864201e+01,
    ),
    (
        "beckmann",
        0.01,
        1.0,
        1.5,
        (80.0, 40.107046),
        (118.906724, 234.911224),
        1,
        2.2788770e+02,
        2.7211768e+02,
    ),
    (
        "beckmann",
        0.01,
        1.0,
        1.5,
        (80.0, 40.107046),
        (49.626966, 168.794114),
        1,
        2.7438166e+00,
        1.7773386e+00,
    ),
    (
        "beckmann",
        0.01,
        1.0,
        1.5,
        (80.0, 40.107046),
        (60.347561, 149.872789),
        1,
        3.1282641e+00,
        1.5661842e+00,
    ),
    (
        "beckmann",
        0.01,
        1.0,
        1.5,
        (89.0, 40.107046),
        (111.181433, 236.494081),
        1,
        4.8354832e+01,
        4.8618355e+01,
    ),
    (
        "beckmann",
        0.01,
        1.0,
        1.5,
        (89.0, 40.107046),
        (112.501778, 236.42625),
        1,
        2.7431996e+02,
        2.8475696e+02,
    ),
    (
        "beckmann",
        0.01,
        1.0,
        1.5,
        (89.0, 40.107046),
        (49.680935, 175.347867),
        1,
        5.3123036e+00,
        3.4372909e+00,
    ),
    (
        "beckmann",
        0.01,
        1.0,
        1.5,
        (89.0, 40.107046),
        (56.078589, 156.916101),
        1,
        4.3849583e+00,
        2.4470489e+00,
    ),
    (
        "beckmann",
        0.2,
        0.2,
        1.01,
        (89.9, 40.107046),
        (92.574542, 219.417026),
        1,
        2.3294543e+03,
        1.9366275e+02,
    ),
    (
        "beckmann",
        0.2,
        0.2,
        1.01,
        (89.9, 40.107046),
        (92.785175, 219.954864),
        1,
        1.2477007e+04,
        1.0669852e+03,
    ),
    (
        "beckmann",
        0.2,
        0.2,
        1.01,
        (89.9, 40.107046),
        (87.527904, 219.925221),
        1,
        2.0096400e+02,
        1.6153214e+01,
    ),
    (
        "beckmann",
        0.2,
        0.2,
        1.01,
        (89.9, 40.107046),
        (63.869232, 222.897341),
        1,
        1.0504919e-01,
        4.6265915e-02,
    ),
    (
        "beckmann",
        0.2,
        0.2,
        1.01,
        (91.0, 40.107046),
        (95.376083, 219.81865),
        1,
        2.4340488e+02,
        2.8067871e+01,
    ),
    (
        "beckmann",
        0.2,
        0.2,
        1.01,
        (91.0, 40.107046),
        (103.199911, 222.888827),
        1,
        4.2274612e+01,
        9.7454338e+00,
    ),
];

fn mode(radiance: bool) -> BsdfContext {
    BsdfContext {
        mode: if radiance {
            TransportMode::Radiance
        } else {
            TransportMode::Importance
        },
    }
}

/// Smith's G1 of the Beckmann distribution at a = 1/(α tan θ): Walter et al.'s rational fit
/// (2007, eq. 27), which Mitsuba uses in `eval` and `pdf`, and the exact 1/(1 + Λ) with
/// Λ = (erf a − 1)/2 + e^{−a²}/(2a√π) = −erfc(a)/2 + e^{−a²}/(2a√π).
fn beckmann_g1_fit(a: f64) -> f64 {
    if a >= 1.6 {
        1.0
    } else {
        (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a)
    }
}

fn beckmann_g1_exact(a: f64) -> f64 {
    let lambda = -0.5 * statrs::function::erf::erfc(a)
        + (-a * a).exp() / (2.0 * a * std::f64::consts::PI.sqrt());
    1.0 / (1.0 + lambda)
}

/// a = 1/(α tan θ) of a direction, with α the roughness along its azimuth:
/// α² tan²θ = ((α_u w_x)² + (α_v w_y)²)/w_z².
fn beckmann_a(au: f64, av: f64, w: Vec3) -> f64 {
    let w = w.as_dvec3();
    w.z.abs() / ((au * w.x).powi(2) + (av * w.y).powi(2)).sqrt()
}

/// f matches Mitsuba's eval. The pdf matches Mitsuba's too, except that for Beckmann visible
/// normals luz's is the density the normals are actually drawn with (by luz and by Mitsuba):
/// Mitsuba's pdf has Walter's fit G1(wi) where the sampler's normalization is the exact G1, so
/// it is compared with Mitsuba's × G1_exact/G1_fit (a 0.25 % correction for α = 0.5 at 60°).
#[test]
fn eval_and_pdf_match_mitsuba() {
    let sp = ShadingPoint::default();
    for &(dist, au, av, eta, wi, wo, radiance, f_mi, pdf_mi) in MITSUBA {
        let b = rough(dist, au, av, eta, true);
        let (wi, wo) = (dir(wi.0, wi.1), dir(wo.0, wo.1));
        let ctx = mode(radiance == 1);
        let f = b.eval(&ctx, &sp, wi, wo).x as f64;
        let p = b.pdf(&ctx, &sp, wi, wo) as f64;
        let pdf_mi = if dist == "beckmann" {
            let a = beckmann_a(au as f64, av as f64, wi);
            pdf_mi * beckmann_g1_exact(a) / beckmann_g1_fit(a)
        } else {
            pdf_mi
        };
        let close = |a: f64, m: f64| (a - m).abs() <= 2e-4 * m.abs() + 1e-12;
        assert!(
            close(f, f_mi) && close(p, pdf_mi),
            "{dist} α=({au},{av}) η={eta} wi={wi} wo={wo} radiance={radiance}: f {f:e} vs {f_mi:e}, pdf {p:e} vs {pdf_mi:e}"
        );
    }
}

/// Relative tolerance for comparing two evaluations of the model at (wi, wo) in f32. The half
/// vector is the normalized h = wi + η·wo; as h shrinks (both directions near the horizon in
/// reflection) the 1-ulp length errors of unit f32 vectors, δ ≈ 2.4e-7, make wi·m and wo·m
/// differ by δ/|h| ≈ their own size |h|/2 times 2δ/|h|²; near the critical angle (seen from
/// either side: cos θt → 0 from wi's side, or wi·m → 0, which is the critical angle from wo's)
/// 1 − F ∝ cos θt moves by δ/(2 cos²θt) relatively. Away from these the tolerance is 10⁻³.
fn tolerance(wi: Vec3, wo: Vec3, eta: f64) -> f64 {
    let (wi, wo) = (wi.as_dvec3(), wo.as_dvec3());
    let e = if wi.z > 0.0 { eta } else { 1.0 / eta };
    let h = if wi.z * wo.z > 0.0 {
        wi + wo
    } else {
        wi + wo * e
    };
    let c = wi.dot(h.normalize()).abs();
    let cos2_t = 1.0 - (1.0 - c * c) / (e * e);
    1e-3 + 4e-6 * (1.0 / h.length_squared() + 1.0 / (c * c) + 1.0 / cos2_t.abs())
}

#[test]
fn radiance_and_importance_are_adjoint() {
    let sp = ShadingPoint::default();
    let mut rng = Sampler::new(17, 0);
    let (mut checked, mut ill) = (0, 0);
    for &(dist, a) in &[("ggx", 0.3f32), ("beckmann", 0.15)] {
        for &eta in &[1.5, 1.0 / 1.33, 2.42] {
            let b = rough(dist, a, a, eta, true);
            for _ in 0..6000 {
                let wi = luz_core::sampling::square_to_uniform_sphere(rng.next_2d());
                let wo = luz_core::sampling::square_to_uniform_sphere(rng.next_2d());
                let fr = b.eval(&mode(true), &sp, wi, wo).x as f64;
                let fi = b.eval(&mode(false), &sp, wo, wi).x as f64;
                let tol = tolerance(wi, wo, eta);
                ill += (tol > 2e-3) as usize;
                assert!(
                    (fr - fi).abs() <= tol * fr.max(fi) + 1e-30,
                    "{dist} η={eta} wi={wi} wo={wo}: f(wi,wo) radiance {fr:e}, f*(wo,wi) {fi:e}"
                );
                checked += (fr > 0.0 && wi.z * wo.z < 0.0) as usize;
            }
        }
    }
    assert!(
        checked > 2000,
        "too few transmission pairs tested: {checked}"
    );
    eprintln!(
        "{checked} transmission pairs; {ill} of all pairs near the horizon or the critical angle, checked to more than 2e-3"
    );
}

#[test]
fn sample_weights_and_pdfs_are_consistent() {
    let sp = ShadingPoint::default();
    let (mut total, mut ill) = (0, 0);
    let mut rng = Sampler::new(5, 1);
    for &dist in &["ggx", "beckmann"] {
        for &visible in &[true, false] {
            for &(au, av) in &[(0.01f32, 0.01f32), (0.2, 0.2), (0.05, 0.5), (1.0, 1.0)] {
                for &eta in &[1.5, 1.0 / 1.5, 4.0] {
                    let b = rough(dist, au, av, eta, visible);
                    for radiance in [true, false] {
                        let ctx = mode(radiance);
                        let mut n = 0;
                        for _ in 0..2000 {
                            let wi = luz_core::sampling::square_to_uniform_sphere(rng.next_2d());
                            let Some(s) = b.sample(&ctx, &sp, wi, rng.next_1d(), rng.next_2d())
                            else {
                                continue;
                            };
                            assert!(s.weight.is_finite() && s.pdf.is_finite() && s.pdf > 0.0);
                            assert!(s.weight.min_element() >= 0.0);
                            assert!((s.wo.length() - 1.0).abs() < 1e-4);
                            let refl = s.lobe == BsdfFlags::GLOSSY_REFLECTION;
                            assert_eq!(refl, wi.z * s.wo.z > 0.0);
                            assert_eq!(s.eta == 1.0, refl);
                            let f = b.eval(&ctx, &sp, wi, s.wo).x as f64;
                            let p = b.pdf(&ctx, &sp, wi, s.wo) as f64;
                            let w = f * s.wo.z.abs() as f64 / p;
                            n += 1;
                            let tol = tolerance(wi, s.wo, eta);
                            ill += (tol > 2e-3) as usize;
                            assert!(
                                (s.pdf as f64 - p).abs() <= tol * p
                                    && (s.weight.x as f64 - w).abs() <= tol * w.max(1e-6),
                                "{dist} visible={visible} α=({au},{av}) η={eta} radiance={radiance} wi={wi} wo={}: pdf {} vs {p}, weight {} vs {w}",
                                s.wo,
                                s.pdf,
                                s.weight.x
                            );
                        }
                        assert!(n > 1000, "{dist} α=({au},{av}) η={eta}: only {n} samples");
                        total += n;
                    }
                }
            }
        }
    }
    eprintln!(
        "{total} samples checked, {ill} of them near the horizon or the critical angle, checked to more than 2e-3"
    );
    assert!(ill * 20 < total, "the strict check covers too few samples");
}

/// Mean importance-mode sample weight (the directional albedo) and its standard error.
fn albedo(b: &dyn Bsdf, wi: Vec3, n: usize, seed: u64) -> (f64, f64, f32) {
    let ctx = mode(false);
    let sp = ShadingPoint::default();
    let mut rng = Sampler::new(seed, 0);
    let (mut s, mut s2, mut wmax) = (0.0f64, 0.0f64, 0.0f32);
    for _ in 0..n {
        let w = b
            .sample(&ctx, &sp, wi, rng.next_1d(), rng.next_2d())
            .map_or(0.0, |s| s.weight.x);
        assert!(w.is_finite() && w >= 0.0);
        wmax = wmax.max(w);
        s += w as f64;
        s2 += (w as f64) * (w as f64);
    }
    let m = s / n as f64;
    let var = (s2 / n as f64 - m * m).max(0.0);
    (m, (var / n as f64).sqrt(), wmax)
}

#[test]
fn energy_is_conserved_up_to_the_single_scattering_loss() {
    let alphas = [1e-4f32, 1e-3, 1e-2, 0.1, 0.3, 0.6, 1.0];
    let angles = [0.0, 45.0, 80.0, 135.0];
    eprintln!(
        "single-scattering energy loss 1 − albedo (η = 1.5; wi at θ = 0°, 45°, 80° outside, 135° inside):"
    );
    // Visible-normal sampling: each weight is G1(wo)·G1(wi)/G1_exact(wi) (× the colour, here
    // 1): ≤ 1 for GGX; for Beckmann, whose G1 (Mitsuba's) is Walter's fit, ≤ the largest ratio
    // of the fit to the exact G1, 1.0031.
    let fit_excess = (0..=4000)
        .map(|k| {
            let a = 10f64.powf(-4.0 + 5.0 * k as f64 / 4000.0);
            beckmann_g1_fit(a) / beckmann_g1_exact(a)
        })
        .fold(1.0, f64::max);
    assert!(fit_excess > 1.003 && fit_excess < 1.0032, "{fit_excess}");
    for dist in ["ggx", "beckmann"] {
        let mut prev_mean_loss = -1.0;
        let w_bound = if dist == "beckmann" { fit_excess } else { 1.0 };
        for &a in &alphas {
            let b = rough(dist, a, a, 1.5, true);
            let mut losses = Vec::new();
            for (k, &th) in angles.iter().enumerate() {
                let (m, se, wmax) = albedo(&*b, dir(th, 30.0), 100_000, k as u64);
                assert!(
                    wmax as f64 <= w_bound + 1e-6,
                    "{dist} α={a} θ={th}: weight {wmax}"
                );
                assert!(
                    m <= 1.0 + 4.0 * se + 1e-6,
                    "{dist} α={a} θ={th}: albedo {m} ± {se}"
                );
                losses.push(1.0 - m);
            }
            eprintln!(
                "  {dist:8} α={a:<7}: {}",
                losses
                    .iter()
                    .map(|l| format!("{l:8.5}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            );
            if a <= 1e-3 {
                // A near-smooth interface loses nothing.
                assert!(losses.iter().all(|&l| l < 2e-3), "{dist} α={a}: {losses:?}");
            }
            let mean_loss = losses.iter().sum::<f64>() / losses.len() as f64;
            assert!(
                mean_loss >= prev_mean_loss - 2e-3,
                "{dist}: the loss should grow with roughness ({mean_loss} after {prev_mean_loss})"
            );
            prev_mean_loss = mean_loss;
        }
        assert!(
            prev_mean_loss > 0.02,
            "{dist}: α = 1 should lose energy to multiple scattering"
        );
    }
    // Without visible-normal sampling the weights vary, the mean is still ≤ 1.
    for dist in ["ggx", "beckmann"] {
        for &a in &[0.05f32, 0.5] {
            let b = rough(dist, a, a, 1.5, false);
            for (k, &th) in angles.iter().enumerate() {
                let (m, se, _) = albedo(&*b, dir(th, 30.0), 100_000, 10 + k as u64);
                // Beckmann's rational G1 is within 0.35% of the exact one (Walter et al. 2007).
                assert!(
                    m <= 1.0 + 4.0 * se + 4e-3,
                    "{dist} α={a} θ={th}: albedo {m} ± {se}"
                );
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// χ² goodness of fit.

use luz_validate::chi2_sf;

const NR: usize = 20;
const NPHI: usize = 24;
const SUB: usize = 10;
const SUB_EDGE: usize = 48;

/// One chart of the sphere centred on a lobe's axis `c`: a direction at angle θ' from `c` and
/// azimuth φ' has the coordinate r = ln(1 + θ'/s)/ln(1 + π/s) ∈ [0, 1], so bins are ~s wide
/// (however narrow the lobe) near the axis and grow geometrically away from it, still covering
/// the whole sphere. Only directions on the chart's side of the surface (`side`·cos θ > 0)
/// count in it: one chart per hemisphere.
struct Chart {
    frame: Frame,
    s: f64,
    side: f32,
    /// ln(1 + π/s).
    log_span: f64,
}

impl Chart {
    fn new(c: Vec3, s: f64, side: f32) -> Self {
        Chart {
            frame: Frame::from_normal(c.normalize()),
            s,
            side,
            log_span: (std::f64::consts::PI / s).ln_1p(),
        }
    }
    fn bin(&self, w: Vec3) -> usize {
        let l = self.frame.to_local(w);
        let (lx, ly, lz) = (l.x as f64, l.y as f64, l.z as f64);
        let theta = (lx * lx + ly * ly).sqrt().atan2(lz);
        let r = (theta / self.s).ln_1p() / self.log_span;
        let phi = ly.atan2(lx).rem_euclid(std::f64::consts::TAU);
        let ir = ((r * NR as f64) as usize).min(NR - 1);
        let ip = ((phi / std::f64::consts::TAU * NPHI as f64) as usize).min(NPHI - 1);
        ir * NPHI + ip
    }
    /// ∫ pdf over one bin by the midpoint rule on `sub` × `sub` points; also whether the
    /// surface's horizon cut through it.
    fn integrate_bin(
        &self,
        ir: usize,
        ip: usize,
        sub: usize,
        pdf: &impl Fn(Vec3) -> f64,
    ) -> (f64, bool) {
        let dr = 1.0 / (NR * sub) as f64;
        let dphi = std::f64::consts::TAU / (NPHI * sub) as f64;
        let (s, t, n) = (
            self.frame.s.as_dvec3(),
            self.frame.t.as_dvec3(),
            self.frame.n.as_dvec3(),
        );
        let (mut sum, mut inside, mut outside) = (0.0, false, false);
        for a in 0..sub {
            let r = (ir as f64 + (a as f64 + 0.5) / sub as f64) / NR as f64;
            let e = (r * self.log_span).exp();
            let theta = self.s * (e - 1.0);
            let jac = theta.sin() * self.s * self.log_span * e * dr * dphi;
            for b in 0..sub {
                let phi = (ip as f64 + (b as f64 + 0.5) / sub as f64) / NPHI as f64
                    * std::f64::consts::TAU;
                let w = (s * (theta.sin() * phi.cos())
                    + t * (theta.sin() * phi.sin())
                    + n * theta.cos())
                .as_vec3();
                if w.z * self.side > 0.0 {
                    inside = true;
                    sum += pdf(w) * jac;
                } else {
                    outside = true;
                }
            }
        }
        (sum, inside && outside)
    }

    /// ∫ pdf over each bin: SUB² points, SUB_EDGE² where the horizon cuts the bin (the pdf is
    /// discontinuous there).
    fn integrate(&self, pdf: impl Fn(Vec3) -> f64) -> Vec<f64> {
        let mut out = vec![0.0; NR * NPHI];
        for ir in 0..NR {
            for ip in 0..NPHI {
                let (v, cut) = self.integrate_bin(ir, ip, SUB, &pdf);
                out[ir * NPHI + ip] = if cut {
                    self.integrate_bin(ir, ip, SUB_EDGE, &pdf).0
                } else {
                    v
                };
            }
        }
        out
    }
}

/// Pearson's χ² with bins expecting fewer than 5 samples pooled; (statistic, dof).
fn pearson(obs: &[f64], exp: &[f64]) -> (f64, f64) {
    let (mut stat, mut bins, mut po, mut pe) = (0.0, 0.0, 0.0, 0.0);
    for (&o, &e) in obs.iter().zip(exp) {
        if e < 5.0 {
            po += o;
            pe += e;
        } else {
            stat += (o - e) * (o - e) / e;
            bins += 1.0;
        }
    }
    if pe > 0.0 {
        stat += (po - pe) * (po - pe) / pe.max(1.0);
        bins += 1.0;
    }
    (stat, bins - 1.0)
}

struct Chi2Case {
    dist: &'static str,
    alpha: (f32, f32),
    eta: f64,
    visible: bool,
    wi: Vec3,
}

/// p-value of the sampled directions against `pdf_scale · pdf()`, n samples.
fn chi2_case(c: &Chi2Case, n: usize, seed: u64, pdf_scale: f64) -> (f64, f64, f64) {
    let b = rough(c.dist, c.alpha.0, c.alpha.1, c.eta, c.visible);
    let ctx = BsdfContext::default();
    let sp = ShadingPoint::default();
    let wi = c.wi;
    let side = wi.z.signum();
    let alpha = ((c.alpha.0 * c.alpha.1) as f64).sqrt();
    // Lobe axes: the mirror direction, and the macro-surface refraction (if any).
    let eta_i_over_t = if side > 0.0 { 1.0 / c.eta } else { c.eta };
    let sin2_t = eta_i_over_t * eta_i_over_t * (1.0 - (wi.z as f64).powi(2));
    let refl_axis = Vec3::new(-wi.x, -wi.y, wi.z);
    let trans_axis = if sin2_t < 1.0 {
        Vec3::new(
            (-eta_i_over_t * wi.x as f64) as f32,
            (-eta_i_over_t * wi.y as f64) as f32,
            (-(side as f64) * (1.0 - sin2_t).sqrt()) as f32,
        )
    } else {
        Vec3::new(-wi.x, -wi.y, -wi.z)
    };
    let s_r = 2.0 * alpha;
    let s_t = alpha * (1.0 - eta_i_over_t).abs().max(0.1);
    let charts = [
        Chart::new(refl_axis, s_r, side),
        Chart::new(trans_axis, s_t, -side),
    ];
    let mut obs = vec![0.0; 2 * NR * NPHI];
    let mut rng = Sampler::new(seed, 7);
    for _ in 0..n {
        if let Some(s) = b.sample(&ctx, &sp, wi, rng.next_1d(), rng.next_2d()) {
            assert!(s.wo.is_finite() && s.pdf.is_finite() && s.weight.is_finite());
            let k = if s.wo.z * side > 0.0 { 0 } else { 1 };
            obs[k * NR * NPHI + charts[k].bin(s.wo)] += 1.0;
        }
    }
    let mut exp = Vec::with_capacity(2 * NR * NPHI);
    for ch in &charts {
        exp.extend(
            ch.integrate(|w| b.pdf(&ctx, &sp, wi, w) as f64)
                .into_iter()
                .map(|e| e * n as f64 * pdf_scale),
        );
    }
    let integral = exp.iter().sum::<f64>() / n as f64 / pdf_scale;
    let (stat, dof) = pearson(&obs, &exp);
    (chi2_sf(stat, dof), stat, integral)
}

fn chi2_cases() -> Vec<Chi2Case> {
    let mut cases = Vec::new();
    let etas = [
        1.33,
        1.5,
        2.42,
        4.0,
        1.0 / 1.33,
        1.0 / 1.5,
        1.0 / 2.42,
        0.25,
    ];
    let wis = [
        dir(10.0, 20.0),
        dir(60.0, 100.0),
        dir(85.0, 200.0),
        dir(140.0, 300.0),
    ];
    for dist in ["ggx", "beckmann"] {
        for &a in &[1e-3f32, 1e-2, 0.1, 0.4, 1.0] {
            for &eta in &etas {
                for &wi in &wis {
                    cases.push(Chi2Case {
                        dist,
                        alpha: (a, a),
                        eta,
                        visible: true,
                        wi,
                    });
                }
            }
        }
        for &(au, av, visible) in &[
            (0.1f32, 0.1f32, false),
            (0.7, 0.7, false),
            (0.05, 0.4, true),
            (0.5, 0.1, false),
        ] {
            for &eta in &[1.5, 1.0 / 1.33] {
                for &wi in &wis {
                    cases.push(Chi2Case {
                        dist,
                        alpha: (au, av),
                        eta,
                        visible,
                        wi,
                    });
                }
            }
        }
    }
    cases
}

#[test]
fn sampling_matches_pdf_chi_square_over_the_whole_sphere() {
    let cases = chi2_cases();
    let n = 40_000;
    let threshold = 0.01 / cases.len() as f64;
    let results: Vec<(f64, f64, f64)> = cases
        .par_iter()
        .enumerate()
        .map(|(k, c)| chi2_case(c, n, 1000 + k as u64, 1.0))
        .collect();
    let mut worst = (1.0f64, 0usize);
    for (k, (c, &(p, stat, integral))) in cases.iter().zip(&results).enumerate() {
        assert!(p.is_finite() && integral.is_finite());
        if p < worst.0 {
            worst = (p, k);
        }
        assert!(
            p >= threshold,
            "{} α={:?} η={} visible={} wi={}: χ² = {stat:.1}, p = {p:.3e} < {threshold:.1e} (∫pdf = {integral:.4})",
            c.dist,
            c.alpha,
            c.eta,
            c.visible,
            c.wi
        );
        assert!(integral <= 1.0 + 1e-2, "∫pdf = {integral}");
    }
    let c = &cases[worst.1];
    eprintln!(
        "{} χ² tests of {n} samples at a familywise α = 0.01 (each p ≥ {threshold:.2e}): smallest p = {:.3e} ({} α={:?} η={:.3} wi={})",
        cases.len(),
        worst.0,
        c.dist,
        c.alpha,
        c.eta,
        c.wi
    );
}

#[test]
fn chi_square_detects_a_five_percent_error() {
    // The same machinery must reject a pdf that is 5% off somewhere: here the transmission lobe
    // is compared with a 5% larger pdf (the reflection lobe is then off by the complement).
    let c = Chi2Case {
        dist: "ggx",
        alpha: (0.3, 0.3),
        eta: 1.5,
        visible: true,
        wi: dir(40.0, 10.0),
    };
    let (p, stat, _) = chi2_case(&c, 200_000, 4242, 1.05);
    assert!(
        p < 1e-6,
        "a 5% pdf error went unnoticed: χ² = {stat}, p = {p:e}"
    );
    // And the statistic's distribution itself: Q(k/2, x/2) at known points.
    assert!((chi2_sf(3.841_458_820_694_124, 1.0) - 0.05).abs() < 1e-9);
    assert!((chi2_sf(124.342_113_404_070_7, 100.0) - 0.05).abs() < 1e-9);
    assert!((chi2_sf(18.307_038_053_275_146, 10.0) - 0.05).abs() < 1e-9);
}

#[test]
fn nearly_index_matched_interfaces_stay_finite_and_transmit_straight() {
    let sp = ShadingPoint::default();
    for dist in ["ggx", "beckmann"] {
        for &a in &[1e-3f32, 0.3, 1.0] {
            for &eta in &[1.0 + 1e-6, 1.0 / (1.0 + 1e-6)] {
                let b = rough(dist, a, a, eta, true);
                let mut rng = Sampler::new(3, 3);
                for side in [1.0f32, -1.0] {
                    let wi = Vec3::new(0.6, 0.0, 0.8 * side);
                    let (mut transmitted, mut straight) = (0, 0);
                    for _ in 0..10_000 {
                        let Some(s) = b.sample(&mode(true), &sp, wi, rng.next_1d(), rng.next_2d())
                        else {
                            continue;
                        };
                        assert!(s.wo.is_finite() && s.weight.is_finite() && s.pdf.is_finite());
                        if s.lobe == BsdfFlags::GLOSSY_TRANSMISSION {
                            transmitted += 1;
                            // Refraction at a facet seen at grazing angle bends by up to
                            // √(1 − 1/η²) ≈ 1.4e-3 rad even for η = 1 + 1e-6; most facets far less.
                            let dev = (s.wo + wi).length();
                            assert!(dev < 3e-3, "bent by η = {eta}: {}", s.wo);
                            straight += (dev < 1e-4) as usize;
                        }
                        let f = b.eval(&mode(true), &sp, wi, s.wo);
                        let p = b.pdf(&mode(true), &sp, wi, s.wo);
                        assert!(f.is_finite() && p.is_finite());
                    }
                    // F ≈ ((η−1)/(η+1))² ≈ 2.5e-13: essentially everything is transmitted.
                    assert!(transmitted >= 9_900, "{dist} α={a} η={eta}: {transmitted}");
                    assert!(
                        straight * 100 >= transmitted * 99,
                        "{dist} α={a} η={eta}: {straight}"
                    );
                }
            }
        }
    }
    // An exactly index-matched rough interface is refused, as by Mitsuba.
    let e = load(
        r#"<bsdf type="roughdielectric"><float name="int_ior" value="1.2"/><float name="ext_ior" value="1.2"/></bsdf>"#,
    );
    assert!(e.is_err_and(|e| e.to_string().contains("must differ")));
}
