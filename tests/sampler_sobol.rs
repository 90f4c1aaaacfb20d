//! luz's own `sobol` sampler (Owen-scrambled (0,2)-sequence per 2D dimension, Burley 2020):
//! - its points, through `luz_core::rng` as the renderer uses it: every value in [0, 1); for a
//!   set size N and 2^m ≥ N the next power of two, the first 2^k samples of a pixel (k ≥ m) —
//!   and the next 2^k — form a (0, k, 2)-net in base 2 in every 2D dimension (every elementary
//!   interval of area 2^−k holds exactly one point, counted) and are stratified into 2^k strata
//!   in every 1D one; pixels, seeds and dimensions differ;
//! - its image: `scenes/features/sampler-multijitter.xml` rendered with `sobol` agrees with the
//!   Mitsuba reference (per-channel means within 1%, Welch t-test per 16×16 block and channel,
//!   familywise α = 0.01), as the Mitsuba samplers' do in `tests/samplers.rs`;
//! - its purpose: a lower relMSE than `independent` at equal spp (ratios against `independent`
//!   and `multijitter` printed);
//! - loading: `sample_count` is not rounded, `seed` is read, Mitsuba's `jitter` is refused.

use luz_core::rng::{Pattern, Sampler, Stratification};
use luz_tests::sampler_scene::{self, load_sensor};

/// One request of a sample's dimension sequence: true for 2D.
const PROGRAM: [bool; 7] = [true, true, false, true, false, true, true];

/// The values sample `k` of pixel `pixel` draws for [`PROGRAM`] (a 1D value is `[u, −1]`).
fn draw(pattern: &Pattern, seed: u64, pixel: u64, k: u32) -> Vec<[f32; 2]> {
    let mut s = Sampler::in_pattern(seed, (pixel << 32) | k as u64, pattern, pixel, k);
    PROGRAM
        .iter()
        .map(|&two| {
            if two {
                let v = s.next_2d();
                [v.x, v.y]
            } else {
                [s.next_1d(), -1.0]
            }
        })
        .collect()
}

fn pattern_for(planned: u32) -> Pattern {
    Pattern::new(Stratification::Sobol, planned).expect("sobol has a pattern")
}

fn pattern() -> Pattern {
    pattern_for(16)
}

fn stratum(u: f32, n: u32) -> usize {
    (u as f64 * n as f64) as usize
}

/// Asserts that `ids` are exactly 0..cells, each once.
fn one_per_cell(label: &str, cells: usize, ids: impl Iterator<Item = usize>) {
    let mut count = vec![0usize; cells];
    for id in ids {
        assert!(id < cells, "{label}: cell {id} of {cells}");
        count[id] += 1;
    }
    let bad: Vec<usize> = (0..cells).filter(|&i| count[i] != 1).collect();
    assert!(
        bad.is_empty(),
        "{label}: cells without exactly one sample: {bad:?}"
    );
}

#[test]
fn values_lie_in_the_unit_interval() {
    let p = pattern();
    for pixel in [0u64, 1, 77_777] {
        for k in (0..4096).chain([u32::MAX - 1, u32::MAX]) {
            for v in draw(&p, 3, pixel, k) {
                assert!((0.0..1.0).contains(&v[0]), "{v:?}");
                assert!(v[1] == -1.0 || (0.0..1.0).contains(&v[1]), "{v:?}");
            }
        }
    }
}

#[test]
fn aligned_blocks_of_2k_samples_are_02_nets_in_every_2d_dimension() {
    // (planned samples, m): the index shuffle works in blocks of 2^m ≥ planned.
    for (planned, m) in [(1u32, 0u32), (4, 2), (10, 4), (16, 4), (64, 6)] {
        let p = pattern_for(planned);
        assert_eq!(p.count(), planned, "sobol does not round");
        for k in m..=m + 4 {
            let n = 1u32 << k;
            for pixel in [0u64, 5, 123_456] {
                // The first 2^k samples, and the next 2^k (a later aligned block).
                for start in [0, n] {
                    let samples: Vec<Vec<[f32; 2]>> =
                        (start..start + n).map(|i| draw(&p, 7, pixel, i)).collect();
                    check_net(
                        &format!("N={planned} k={k} pixel {pixel} samples {start}.."),
                        k,
                        &samples,
                    );
                }
            }
        }
    }
}

/// Asserts that the 2^k `samples` are stratified into 2^k strata in each 1D dimension and
/// form a (0, k, 2)-net in each 2D one.
fn check_net(label: &str, k: u32, samples: &[Vec<[f32; 2]>]) {
    let n = 1u32 << k;
    for (d, &two) in PROGRAM.iter().enumerate() {
        let label = format!("{label} dim {d}");
        if !two {
            one_per_cell(
                &label,
                n as usize,
                samples.iter().map(|s| stratum(s[d][0], n)),
            );
            continue;
        }
        // Every elementary interval of area 2^−k: 2^a columns × 2^(k−a) rows.
        for a in 0..=k {
            let (cx, cy) = (1u32 << a, 1u32 << (k - a));
            one_per_cell(
                &format!("{label} box {cx}×{cy}"),
                n as usize,
                samples
                    .iter()
                    .map(|s| stratum(s[d][1], cy) * cx as usize + stratum(s[d][0], cx)),
            );
        }
    }
}

#[test]
fn points_differ_between_pixels_seeds_and_dimensions() {
    let p = pattern();
    let a = draw(&p, 7, 1, 0);
    assert_ne!(a, draw(&p, 7, 2, 0), "pixels");
    assert_ne!(a, draw(&p, 8, 1, 0), "seeds");
    assert_eq!(a, draw(&p, 7, 1, 0), "reproducible");
    // Dimensions are shuffled independently: over a net of 256 points, the point paired with
    // sample i in dimension 0 is not the one paired with it in dimension 1 (a shared order
    // would put equal x-strata in both).
    let n = 256u32;
    let s: Vec<Vec<[f32; 2]>> = (0..n).map(|i| draw(&p, 7, 9, i)).collect();
    let same = s
        .iter()
        .filter(|v| stratum(v[0][0], n) == stratum(v[1][0], n))
        .count();
    assert!(
        same < 8,
        "{same} of {n} samples share their x stratum in dims 0 and 1"
    );
}

#[test]
fn sobol_converges_to_the_mitsuba_image() {
    sampler_scene::assert_converges_to_mitsuba("sobol");
}

#[test]
fn sobol_has_a_lower_rel_mse_than_independent_at_equal_spp() {
    let rel = sampler_scene::rel_mse_at;
    let sobol = rel("sobol", 16);
    let ratio = sobol / rel("independent", 16);
    eprintln!(
        "sobol: relMSE / independent's at 16 spp = {ratio:.3}, / multijitter's = {:.3}",
        sobol / rel("multijitter", 16)
    );
    assert!(
        ratio < 0.97,
        "sobol: relMSE not lower than independent's ({ratio:.3})"
    );
}

#[test]
fn sobol_parameters_load_without_rounding_and_refuse_jitter() {
    let s = load_sensor(
        r#"<sampler type="sobol"><integer name="sample_count" value="10"/><integer name="seed" value="4"/></sampler>"#,
    )
    .unwrap_or_else(|e| panic!("{e}"))
    .sensor
    .sampler;
    assert_eq!(
        (s.sample_count, s.seed, s.kind),
        (10, 4, Stratification::Sobol)
    );
    let e = load_sensor(r#"<sampler type="sobol"><boolean name="jitter" value="true"/></sampler>"#)
        .err()
        .expect("sobol with jitter loaded");
    assert!(e.contains("jitter") && e.contains("test.xml:"), "{e}");
}
