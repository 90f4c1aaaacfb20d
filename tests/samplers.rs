//! Mitsuba 3's stratified samplers (`stratified`, `multijitter`, `orthogonal`, `ldsampler`):
//! - their point sets, through `luz_core::rng` as the renderer uses it: every value in [0, 1),
//!   and each 1D and 2D dimension stratified as the sampler claims (exactly one sample per
//!   stratum, counted), a second set (samples N…2N−1) stratified again with new permutations,
//!   and `jitter = false` putting samples at stratum centres;
//! - their images: `scenes/features/sampler-multijitter.xml` rendered with each sampler agrees
//!   with the Mitsuba reference (rendered with `multijitter`; every sampler must converge to the
//!   same image) — per-channel means within 1% and a Welch t-test on every 16×16 block and
//!   channel at a familywise α = 0.01 (Bonferroni) per sampler;
//! - their purpose: at equal spp each has a lower relMSE against the reference than
//!   `independent` (the ratios are printed);
//! - the renderer's rule for the set size: an `--spp`-style override stratifies over the spp
//!   requested, whatever the scene's `sample_count` (see `luz_render::renderer`);
//! - loading: Mitsuba's parameter names, defaults and sample-count rounding, for the samplers
//!   and for the `mitchell`, `catmullrom` and `lanczos` reconstruction filters.

use luz_core::rng::{Pattern, Sampler, Stratification};
use luz_tests::sampler_scene::{self, SCENE, load_sensor};
use luz_tests::{render_loaded, root};

/// One request of a sample's dimension sequence.
#[derive(Clone, Copy)]
enum Req {
    D1,
    D2,
}

/// The values sample `k` of pixel `pixel` draws for the requests `program`, one entry per
/// request (a 1D value is `[u, −1]`).
fn draw(pattern: &Pattern, seed: u64, pixel: u64, k: u32, program: &[Req]) -> Vec<[f32; 2]> {
    let mut s = Sampler::in_pattern(seed, (pixel << 32) | k as u64, pattern, pixel, k);
    program
        .iter()
        .map(|r| match r {
            Req::D1 => [s.next_1d(), -1.0],
            Req::D2 => {
                let v = s.next_2d();
                [v.x, v.y]
            }
        })
        .collect()
}

/// The samples `k0 .. k0 + n` of one pixel.
fn set(pattern: &Pattern, pixel: u64, k0: u32, n: u32, program: &[Req]) -> Vec<Vec<[f32; 2]>> {
    (k0..k0 + n)
        .map(|k| draw(pattern, 7, pixel, k, program))
        .collect()
}

/// Asserts that the cells `cell(sample)` of the samples are exactly 0..cells, each once.
fn one_per_cell(label: &str, cells: usize, ids: impl Iterator<Item = usize>) {
    let mut count = vec![0usize; cells];
    let mut n = 0;
    for id in ids {
        assert!(id < cells, "{label}: cell {id} of {cells}");
        count[id] += 1;
        n += 1;
    }
    assert_eq!(n, cells, "{label}: {n} samples for {cells} cells");
    let bad: Vec<usize> = (0..cells).filter(|&i| count[i] != 1).collect();
    assert!(
        bad.is_empty(),
        "{label}: cells without exactly one sample: {bad:?}"
    );
}

fn stratum(u: f32, n: u32) -> usize {
    (u as f64 * n as f64) as usize
}

const PROGRAM: [Req; 6] = [Req::D2, Req::D2, Req::D1, Req::D2, Req::D1, Req::D2];

fn all_in_unit_interval(label: &str, samples: &[Vec<[f32; 2]>]) {
    for s in samples {
        for (r, v) in PROGRAM.iter().zip(s) {
            let n = if matches!(r, Req::D1) { 1 } else { 2 };
            for &u in &v[..n] {
                assert!((0.0..1.0).contains(&u), "{label}: {u} outside [0, 1)");
            }
        }
    }
}

/// Checks every 1D request and every 1D projection of a 2D one for N strata, and every 2D
/// request with `grid2d` (cells of the 2D stratification as (columns, rows)).
fn check_set(label: &str, samples: &[Vec<[f32; 2]>], n: u32, grid2d: Option<(u32, u32)>) {
    all_in_unit_interval(label, samples);
    for (d, r) in PROGRAM.iter().enumerate() {
        match r {
            Req::D1 => one_per_cell(
                &format!("{label} dim {d} (1D)"),
                n as usize,
                samples.iter().map(|s| stratum(s[d][0], n)),
            ),
            Req::D2 => {
                if let Some((cx, cy)) = grid2d {
                    one_per_cell(
                        &format!("{label} dim {d} (2D {cx}×{cy})"),
                        (cx * cy) as usize,
                        samples
                            .iter()
                            .map(|s| stratum(s[d][1], cy) * cx as usize + stratum(s[d][0], cx)),
                    );
                }
            }
        }
    }
}

fn check_projections(label: &str, samples: &[Vec<[f32; 2]>], n: u32) {
    for (d, r) in PROGRAM.iter().enumerate() {
        if matches!(r, Req::D2) {
            for axis in 0..2 {
                one_per_cell(
                    &format!("{label} dim {d} axis {axis} (1D projection)"),
                    n as usize,
                    samples.iter().map(|s| stratum(s[d][axis], n)),
                );
            }
        }
    }
}

#[test]
fn stratified_sets_have_one_sample_per_stratum() {
    for n in [4u32, 9, 16, 64, 100] {
        let p = Pattern::new(Stratification::Stratified { jitter: true }, n).unwrap();
        assert_eq!(p.count(), n);
        let r = (n as f64).sqrt() as u32;
        for pixel in [0u64, 1, 4242] {
            let label = format!("stratified N={n} pixel {pixel}");
            check_set(&label, &set(&p, pixel, 0, n, &PROGRAM), n, Some((r, r)));
            // The second set of the pixel: stratified again.
            check_set(
                &format!("{label} set 2"),
                &set(&p, pixel, n, n, &PROGRAM),
                n,
                Some((r, r)),
            );
        }
    }
}

#[test]
fn multijitter_sets_are_stratified_in_2d_and_in_both_projections() {
    // (samples, columns, rows) as Mitsuba 3.9 rounds them.
    for (n, cx, cy) in [
        (4u32, 2u32, 2u32),
        (12, 4, 3),
        (16, 4, 4),
        (30, 6, 5),
        (64, 8, 8),
    ] {
        let p = Pattern::new(Stratification::Multijitter { jitter: true }, n).unwrap();
        assert_eq!(p.count(), cx * cy);
        for pixel in [0u64, 3, 99] {
            let label = format!("multijitter N={n} pixel {pixel}");
            let s = set(&p, pixel, 0, n, &PROGRAM);
            check_set(&label, &s, n, Some((cx, cy)));
            check_projections(&label, &s, n);
            let s2 = set(&p, pixel, n, n, &PROGRAM);
            check_set(&format!("{label} set 2"), &s2, n, Some((cx, cy)));
            check_projections(&format!("{label} set 2"), &s2, n);
        }
    }
}

#[test]
fn orthogonal_sets_are_latin_hypercubes_stratified_in_every_pair_of_dimensions() {
    // The program draws 1D columns 0..9 (a 2D request takes two columns); Bose's array has p + 1
    // mutually orthogonal columns.
    for prime in [2u32, 3, 5, 7, 11] {
        let n = prime * prime;
        let p = Pattern::new(
            Stratification::Orthogonal {
                strength: 2,
                jitter: true,
            },
            n,
        )
        .unwrap();
        assert_eq!(p.count(), n);
        for pixel in [0u64, 17] {
            let samples: Vec<Vec<f32>> = (0..n)
                .map(|k| {
                    draw(&p, 7, pixel, k, &PROGRAM)
                        .iter()
                        .zip(PROGRAM)
                        .flat_map(|(v, r)| match r {
                            Req::D1 => vec![v[0]],
                            Req::D2 => vec![v[0], v[1]],
                        })
                        .collect()
                })
                .collect();
            let columns = samples[0].len().min(prime as usize + 1);
            for a in 0..columns {
                one_per_cell(
                    &format!("orthogonal p={prime} pixel {pixel} column {a} (1D)"),
                    n as usize,
                    samples.iter().map(|s| stratum(s[a], n)),
                );
                for b in a + 1..columns {
                    one_per_cell(
                        &format!("orthogonal p={prime} pixel {pixel} columns {a},{b}"),
                        n as usize,
                        samples
                            .iter()
                            .map(|s| stratum(s[b], prime) * prime as usize + stratum(s[a], prime)),
                    );
                }
            }
            for s in &samples {
                assert!(s.iter().all(|u| (0.0..1.0).contains(u)));
            }
        }
    }
}

#[test]
fn bush_orthogonal_arrays_of_strength_3_are_latin_in_each_dimension_over_their_rows() {
    // Strength 3, p = 3: Mitsuba's set is p² = 9 samples drawn from the 27 rows; each column's
    // values then fall in distinct strata of 27 (the Latin property of the rows used).
    let p = Pattern::new(
        Stratification::Orthogonal {
            strength: 3,
            jitter: true,
        },
        9,
    )
    .unwrap();
    assert_eq!(p.count(), 9);
    let s = set(&p, 5, 0, 9, &PROGRAM);
    all_in_unit_interval("bush", &s);
    for (d, r) in PROGRAM.iter().enumerate() {
        let n = if matches!(r, Req::D1) { 1 } else { 2 };
        for axis in 0..n {
            let mut strata: Vec<usize> = s.iter().map(|x| stratum(x[d][axis], 27)).collect();
            strata.sort();
            strata.dedup();
            assert_eq!(strata.len(), 9, "bush dim {d} axis {axis}: {strata:?}");
        }
    }
}

#[test]
fn ldsampler_sets_are_02_nets() {
    for k in 1..=4u32 {
        let n = 1u32 << (2 * k);
        let p = Pattern::new(Stratification::LowDiscrepancy, n).unwrap();
        assert_eq!(p.count(), n);
        for pixel in [0u64, 8] {
            let s = set(&p, pixel, 0, n, &PROGRAM);
            all_in_unit_interval("ldsampler", &s);
            for (d, r) in PROGRAM.iter().enumerate() {
                match r {
                    Req::D1 => one_per_cell(
                        &format!("ldsampler N={n} dim {d}"),
                        n as usize,
                        s.iter().map(|x| stratum(x[d][0], n)),
                    ),
                    Req::D2 => {
                        // Every dyadic box of area 1/N: 2^a columns × 2^(2k−a) rows.
                        for a in 0..=2 * k {
                            let (cx, cy) = (1u32 << a, 1u32 << (2 * k - a));
                            one_per_cell(
                                &format!("ldsampler N={n} pixel {pixel} dim {d} box {cx}×{cy}"),
                                n as usize,
                                s.iter().map(|x| {
                                    stratum(x[d][1], cy) * cx as usize + stratum(x[d][0], cx)
                                }),
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn without_jitter_samples_sit_at_stratum_centres() {
    let p = Pattern::new(Stratification::Stratified { jitter: false }, 16).unwrap();
    for s in set(&p, 2, 0, 16, &PROGRAM) {
        for (r, v) in PROGRAM.iter().zip(&s) {
            let (n, strata) = if matches!(r, Req::D1) {
                (1, 16.0)
            } else {
                (2, 4.0)
            };
            for &u in &v[..n] {
                let f = (u as f64 * strata).fract();
                assert!((f - 0.5).abs() < 1e-5, "{u}");
            }
        }
    }
    let p = Pattern::new(Stratification::Multijitter { jitter: false }, 16).unwrap();
    for s in set(&p, 2, 0, 16, &PROGRAM) {
        for &u in &s[0] {
            assert!(((u as f64 * 16.0).fract() - 0.5).abs() < 1e-5, "{u}");
        }
    }
}

/// Pearson's chi-square of `counts` against `expected` per cell (cells with `expected` 0 must
/// be empty), and its degrees of freedom.
fn chi_square(counts: &[u32], expected: &[f64]) -> (f64, f64) {
    let mut chi2 = 0.0;
    let mut dof = -1.0;
    for (&c, &e) in counts.iter().zip(expected) {
        if e == 0.0 {
            assert_eq!(c, 0, "a cell that cannot occur was hit");
            continue;
        }
        chi2 += (c as f64 - e).powi(2) / e;
        dof += 1.0;
    }
    (chi2, dof)
}

#[test]
fn permutations_are_independent_between_dimensions_and_pairwise_uniform_within_a_set() {
    // Over many pixels (random permutations), for the sets of each sampler at 16 samples:
    // (a) one sample's strata in two 1D dimensions are jointly uniform on 16×16 (the dimensions'
    //     permutations are independent), and (b) two samples' strata in one dimension are
    //     uniform on the 240 ordered pairs of distinct strata (the pair law of a uniformly
    //     random permutation, which is what a set's variance depends on). Pearson's chi-square
    //     must stay below dof + 6·sqrt(2·dof) (about 6 standard deviations).
    let kinds = [
        Stratification::Stratified { jitter: true },
        Stratification::Multijitter { jitter: true },
        Stratification::LowDiscrepancy,
        Stratification::Sobol,
    ];
    let pixels = 24_000u64;
    for kind in kinds {
        let p = Pattern::new(kind, 16).unwrap();
        let mut joint = vec![0u32; 256];
        let mut pairs = vec![0u32; 256];
        for pixel in 0..pixels {
            let a = draw(&p, 3, pixel, 0, &PROGRAM);
            let b = draw(&p, 3, pixel, 1, &PROGRAM);
            joint[stratum(a[2][0], 16) * 16 + stratum(a[4][0], 16)] += 1;
            pairs[stratum(a[2][0], 16) * 16 + stratum(b[2][0], 16)] += 1;
        }
        let uniform = vec![pixels as f64 / 256.0; 256];
        let distinct: Vec<f64> = (0..256)
            .map(|c| {
                if c / 16 == c % 16 {
                    0.0
                } else {
                    pixels as f64 / 240.0
                }
            })
            .collect();
        for (what, counts, expected) in [
            ("two dimensions", &joint, &uniform),
            ("two samples", &pairs, &distinct),
        ] {
            let (chi2, dof) = chi_square(counts, expected);
            let bound = dof + 6.0 * (2.0 * dof).sqrt();
            eprintln!("{kind:?} {what}: chi2 {chi2:.1} (dof {dof})");
            assert!(chi2 < bound, "{kind:?} {what}: chi2 {chi2:.1} ≥ {bound:.1}");
        }
    }
}

#[test]
fn sets_differ_between_pixels_seeds_and_sets() {
    let p = Pattern::new(Stratification::Multijitter { jitter: true }, 16).unwrap();
    let a = draw(&p, 7, 1, 0, &PROGRAM);
    assert_ne!(a, draw(&p, 7, 2, 0, &PROGRAM), "pixels");
    assert_ne!(a, draw(&p, 8, 1, 0, &PROGRAM), "seeds");
    assert_ne!(a, draw(&p, 7, 1, 16, &PROGRAM), "sets");
    assert_eq!(a, draw(&p, 7, 1, 0, &PROGRAM), "reproducible");
    assert!(Pattern::new(Stratification::Independent, 16).is_none());
}

const KINDS: [&str; 4] = ["stratified", "multijitter", "orthogonal", "ldsampler"];

#[test]
fn every_sampler_converges_to_the_mitsuba_image() {
    for kind in KINDS {
        // 8 renders of 16 spp (orthogonal: the first 16 of a set of 25).
        sampler_scene::assert_converges_to_mitsuba(kind);
    }
}

#[test]
fn stratified_samplers_have_lower_rel_mse_than_independent_at_equal_spp() {
    let rel = sampler_scene::rel_mse_at;
    for kind in KINDS {
        // Equal spp at a count every sampler takes as a full set.
        let spp = if kind == "orthogonal" { 25 } else { 16 };
        let ratio = rel(kind, spp) / rel("independent", spp);
        eprintln!("{kind}: relMSE / independent's at {spp} spp = {ratio:.3}");
        assert!(
            ratio < 0.97,
            "{kind}: relMSE not lower than independent's ({ratio:.3})"
        );
    }
}

#[test]
fn sampler_parameters_load_with_mitsubas_names_defaults_and_rounding() {
    let spec = |inner: &str| {
        load_sensor(inner)
            .unwrap_or_else(|e| panic!("{e}"))
            .sensor
            .sampler
    };
    let s = spec(
        r#"<sampler type="stratified"><integer name="sample_count" value="10"/><boolean name="jitter" value="false"/><integer name="seed" value="3"/></sampler>"#,
    );
    assert_eq!((s.sample_count, s.seed), (16, 3));
    assert_eq!(s.kind, Stratification::Stratified { jitter: false });
    let s =
        spec(r#"<sampler type="multijitter"><integer name="sample_count" value="10"/></sampler>"#);
    assert_eq!(
        (s.sample_count, s.kind),
        (12, Stratification::Multijitter { jitter: true })
    );
    let s =
        spec(r#"<sampler type="orthogonal"><integer name="sample_count" value="64"/></sampler>"#);
    assert_eq!(s.sample_count, 121);
    assert_eq!(
        s.kind,
        Stratification::Orthogonal {
            strength: 2,
            jitter: true
        }
    );
    let s =
        spec(r#"<sampler type="ldsampler"><integer name="sample_count" value="65"/></sampler>"#);
    assert_eq!(
        (s.sample_count, s.kind),
        (256, Stratification::LowDiscrepancy)
    );
    let s =
        spec(r#"<sampler type="independent"><integer name="sample_count" value="10"/></sampler>"#);
    assert_eq!((s.sample_count, s.kind), (10, Stratification::Independent));

    // Mitsuba's ldsampler has no jitter; an orthogonal array needs strength ≥ 2.
    let e = load_sensor(
        r#"<sampler type="ldsampler"><boolean name="jitter" value="false"/></sampler>"#,
    )
    .err()
    .expect("ldsampler with jitter loaded");
    assert!(e.contains("jitter"), "{e}");
    let e =
        load_sensor(r#"<sampler type="orthogonal"><integer name="strength" value="1"/></sampler>"#)
            .err()
            .expect("strength 1 loaded");
    assert!(e.contains("strength") && e.contains("test.xml:"), "{e}");
}

#[test]
fn rfilter_parameters_load_with_mitsubas_names_and_defaults() {
    use luz_render::film::Rfilter;
    let filter = |inner: &str| {
        load_sensor(&format!("<film type=\"hdrfilm\">{inner}</film>"))
            .unwrap_or_else(|e| panic!("{e}"))
            .sensor
            .film
            .filter
    };
    let third = 1.0f32 / 3.0;
    assert_eq!(
        filter(r#"<rfilter type="mitchell"/>"#),
        Rfilter::Mitchell { b: third, c: third }
    );
    assert_eq!(
        filter(
            r#"<rfilter type="mitchell"><float name="B" value="0.2"/><float name="C" value="0.4"/></rfilter>"#
        ),
        Rfilter::Mitchell { b: 0.2, c: 0.4 }
    );
    assert_eq!(
        filter(r#"<rfilter type="catmullrom"/>"#),
        Rfilter::Mitchell { b: 0.0, c: 0.5 }
    );
    assert_eq!(
        filter(r#"<rfilter type="lanczos"/>"#),
        Rfilter::Lanczos { lobes: 3 }
    );
    let l = filter(r#"<rfilter type="lanczos"><integer name="lobes" value="2"/></rfilter>"#);
    assert_eq!((l, l.radius()), (Rfilter::Lanczos { lobes: 2 }, 2.0));
    let e = load_sensor(r#"<film type="hdrfilm"><rfilter type="lanczos"><integer name="lobes" value="0"/></rfilter></film>"#)
        .err()
        .expect("lobes 0 loaded");
    assert!(e.contains("lobes"), "{e}");
    let e = load_sensor(r#"<film type="hdrfilm"><rfilter type="catmullrom"><float name="radius" value="2"/></rfilter></film>"#)
        .err()
        .expect("catmullrom radius loaded");
    assert!(e.contains("radius"), "{e}");
}

#[test]
fn an_spp_override_stratifies_over_the_requested_count() {
    // The set size comes from the spp a render plans, not the scene's sample_count: a scene
    // asking for 4 and one asking for 16, both rendered at 16 spp, give the same image.
    let load = |sampler: &str, spp: &str| {
        let defines = [("sampler", sampler), ("spp", spp), ("res", "32")]
            .map(|(k, v)| (k.to_string(), v.to_string()));
        luz_scene::load_file(&root().join(SCENE), &defines).unwrap_or_else(|e| panic!("{e}"))
    };
    for kind in KINDS {
        let a = render_loaded(&load(kind, "4"), 16, 3).image;
        let b = render_loaded(&load(kind, "16"), 16, 3).image;
        assert_eq!(a.data, b.data, "{kind}");
        let c = render_loaded(&load("independent", "16"), 16, 3).image;
        assert_ne!(a.data, c.data, "{kind} rendered as independent");
    }
}
