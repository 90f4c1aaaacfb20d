//! Importance sampling of `envmap` (scenes/lights/envmap.exr, rotated 30° about y, with a
//! bright 'sun'): a chi-square goodness-of-fit test of `sample_direction` against
//! `pdf_direction`, at α = 0.01 with a fixed seed.
//!
//! Directions are binned in world (cosθ, φ) cells of equal solid angle, 16 × 32; the expected
//! count of a bin is N·∫pdf dω by the midpoint rule on 32 × 32 points per bin; bins expecting
//! fewer than 5 samples are pooled. The p-value uses the Wilson–Hilferty normal approximation
//! of the χ² distribution (accurate to ~10⁻³ at these degrees of freedom).

use glam::{Vec2, Vec3};
use luz_core::emitter::{EmitterFlags, EmitterHit, RefPoint};
use luz_core::rng::Sampler;
use luz_tests::root;

const NC: usize = 16;
const NP: usize = 32;

fn bin(d: Vec3) -> usize {
    let c = ((1.0 - d.z) * 0.5 * NC as f32)
        .floor()
        .clamp(0.0, NC as f32 - 1.0) as usize;
    let phi = d.y.atan2(d.x);
    let phi = if phi < 0.0 {
        phi + 2.0 * luz_core::PI
    } else {
        phi
    };
    let p = (phi / (2.0 * luz_core::PI) * NP as f32)
        .floor()
        .clamp(0.0, NP as f32 - 1.0) as usize;
    c * NP + p
}

/// Standard normal upper tail.
fn normal_sf(z: f64) -> f64 {
    // Abramowitz & Stegun 7.1.26 on erfc, |error| < 1.5e-7.
    let x = z / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.3275911 * x.abs());
    let y = t
        * (0.254829592
            + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429))));
    let erfc = y * (-x * x).exp();
    if x >= 0.0 {
        0.5 * erfc
    } else {
        1.0 - 0.5 * erfc
    }
}

/// P(χ²_k ≥ x), Wilson–Hilferty.
fn chi2_sf(x: f64, k: f64) -> f64 {
    let a = 2.0 / (9.0 * k);
    normal_sf(((x / k).powf(1.0 / 3.0) - (1.0 - a)) / a.sqrt())
}

#[test]
fn envmap_sampling_matches_its_pdf() {
    let loaded = luz_scene::load_file(&root().join("scenes/lights/envmap.xml"), &[]).unwrap();
    let env = loaded
        .scene
        .emitters
        .iter()
        .find(|e| e.flags().contains(EmitterFlags::INFINITE))
        .expect("an envmap")
        .clone();
    let r = RefPoint {
        p: Vec3::ZERO,
        n: Vec3::ZERO,
    };
    let hit = |d: Vec3| EmitterHit {
        d,
        dist: f32::INFINITY,
        p: Vec3::ZERO,
        n: Vec3::ZERO,
    };

    // Expected probabilities.
    let sub = 32;
    let mut expected = vec![0.0f64; NC * NP];
    let dcos = 2.0 / NC as f64;
    let dphi = 2.0 * std::f64::consts::PI / NP as f64;
    for c in 0..NC {
        for p in 0..NP {
            let mut s = 0.0f64;
            for a in 0..sub {
                for b in 0..sub {
                    let z = 1.0 - (c as f64 + (a as f64 + 0.5) / sub as f64) * dcos;
                    let phi = (p as f64 + (b as f64 + 0.5) / sub as f64) * dphi;
                    let st = (1.0 - z * z).max(0.0).sqrt();
                    let d = Vec3::new((st * phi.cos()) as f32, (st * phi.sin()) as f32, z as f32);
                    s += env.pdf_direction(&r, &hit(d)) as f64;
                }
            }
            expected[c * NP + p] = s / (sub * sub) as f64 * dcos * dphi;
        }
    }
    let total: f64 = expected.iter().sum();
    assert!((total - 1.0).abs() < 2e-3, "∫pdf dω = {total}");

    // Observed.
    let n = 400_000usize;
    let mut observed = vec![0usize; NC * NP];
    let mut sampler = Sampler::new(12345, 0);
    let mut misses = 0;
    for _ in 0..n {
        let u: Vec2 = sampler.next_2d();
        match env.sample_direction(&r, u) {
            Some(s) => {
                let pd = env.pdf_direction(&r, &hit(s.d));
                assert!(
                    (pd / s.pdf - 1.0).abs() < 1e-3,
                    "sample pdf {} vs pdf_direction {pd}",
                    s.pdf
                );
                observed[bin(s.d)] += 1;
            }
            None => misses += 1,
        }
    }
    assert_eq!(misses, 0);

    // Pool small bins, then χ².
    let (mut chi2, mut dof) = (0.0f64, 0usize);
    let (mut pool_e, mut pool_o) = (0.0f64, 0usize);
    for (e, &o) in expected.iter().zip(&observed) {
        let e = e * n as f64 / total;
        if e < 5.0 {
            pool_e += e;
            pool_o += o;
            continue;
        }
        chi2 += (o as f64 - e).powi(2) / e;
        dof += 1;
    }
    if pool_e > 0.0 {
        chi2 += (pool_o as f64 - pool_e).powi(2) / pool_e.max(1.0);
        dof += 1;
    }
    let k = (dof - 1) as f64;
    let p = chi2_sf(chi2, k);
    eprintln!("chi-square {chi2:.1} with {k} degrees of freedom: p = {p:.4}");
    assert!(p > 0.01, "envmap sampling does not follow its pdf: p = {p}");
}
