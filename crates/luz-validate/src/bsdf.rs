//! Model-independent checks of any [`Bsdf`], with the conventions of `luz_core::bsdf` (`eval`
//! without the cosine, solid-angle `pdf`, `weight = f·|cos θo|/pdf`). Directions cover the whole
//! sphere, so transmission lobes and the back side are checked too.
//!
//! - [`scan`]: NaN/Inf/negative values of `eval`, `pdf` and `sample` over a grid of directions
//!   (cos θ down to 1e-7, both hemispheres) and random samples, and `eval_pdf` and
//!   `eval_pdf_sample` against the separate calls, bit for bit;
//! - [`weight_consistency`]: `weight == eval·|cos θo|/pdf` and `sample.pdf == pdf(wi, wo)`;
//! - [`chi2_test`]: the sampled directions follow `pdf()` (Pearson's χ² as Mitsuba 3's
//!   `chi2.py`), with the integral of the pdf;
//! - [`albedo`]: directional albedo ∫ f |cos θo| dωo by sampling (delta lobes included);
//! - [`reciprocity`]: max relative |f(wi, wo) − f(wo, wi)| in the upper hemisphere.

use glam::{Vec2, Vec3};
use luz_core::Rgb;
use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, BsdfSample, ShadingPoint};
use luz_core::rng::Sampler;
use luz_core::sampling::square_to_uniform_sphere;
use statrs::distribution::{ChiSquared, ContinuousCDF, DiscreteCDF, Poisson};

/// The names of every registered BSDF (`luz_bsdfs::REGISTRY`).
pub fn registered_names() -> Vec<&'static str> {
    luz_bsdfs::names()
}

/// The direction of polar angle `theta_deg` (measured from +z, so > 90° is below the surface) at
/// azimuth `phi` (radians).
pub fn direction(theta_deg: f64, phi: f64) -> Vec3 {
    let t = theta_deg.to_radians();
    Vec3::new(
        (t.sin() * phi.cos()) as f32,
        (t.sin() * phi.sin()) as f32,
        t.cos() as f32,
    )
}

fn bad(x: f32) -> bool {
    !(x.is_finite() && x >= 0.0)
}

fn bad_rgb(c: Rgb) -> bool {
    bad(c.x) || bad(c.y) || bad(c.z)
}

/// What [`scan`] found.
#[derive(Clone, Debug, Default)]
pub struct ScanReport {
    pub evals: u64,
    pub samples: u64,
    /// eval values (any channel) that are NaN, infinite or negative, and `eval_pdf` results
    /// that are not bit for bit `(eval, pdf)`.
    pub bad_eval: u64,
    pub bad_pdf: u64,
    /// Samples with a non-finite or negative weight or pdf, a non-unit or non-finite `wo`, or a
    /// non-positive or non-finite `eta`, and `eval_pdf_sample` results that are not bit for bit
    /// `(eval_pdf, sample)`.
    pub bad_sample: u64,
    /// The first few failures, described.
    pub first: Vec<String>,
}

impl ScanReport {
    pub fn failures(&self) -> u64 {
        self.bad_eval + self.bad_pdf + self.bad_sample
    }
    fn note(&mut self, s: String) {
        if self.first.len() < 8 {
            self.first.push(s);
        }
    }
}

/// cos θ values of the scan grid: both hemispheres, from the poles to 1e-7 and the horizon.
fn scan_cosines(grid: usize) -> Vec<f32> {
    let mut c = vec![0.0f32, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1.0];
    let g = grid.max(2);
    for k in 1..g {
        c.push(k as f32 / g as f32);
    }
    c.push(1.0 - 1e-7);
    let neg: Vec<f32> = c.iter().filter(|&&x| x != 0.0).map(|&x| -x).collect();
    c.extend(neg);
    c
}

fn from_cos(c: f32, phi: f32) -> Vec3 {
    let s = (1.0 - c * c).max(0.0).sqrt();
    Vec3::new(s * phi.cos(), s * phi.sin(), c)
}

/// Evaluates `eval`, `pdf` and `sample` over a grid of `wi` × `wo` (cos θ from ±1 down to ±1e-7
/// and 0, `grid` azimuths) and `grid` random sample pairs per `wi` (plus the corners of the unit
/// square), counting NaN, infinite and negative results.
pub fn scan(bsdf: &dyn Bsdf, grid: usize, seed: u64) -> ScanReport {
    let ctx = BsdfContext::default();
    let sp = ShadingPoint::default();
    let cosines = scan_cosines(grid);
    let phis: Vec<f32> = (0..grid.max(1))
        .map(|k| (k as f32 + 0.25) * std::f32::consts::TAU / grid.max(1) as f32)
        .collect();
    let dirs: Vec<Vec3> = cosines
        .iter()
        .flat_map(|&c| phis.iter().map(move |&p| from_cos(c, p)))
        .collect();
    let mut r = ScanReport::default();
    let mut rng = Sampler::new(seed, 0x5ca9);
    let corners = [0.0f32, 0.5, 1.0 - f32::EPSILON / 2.0];
    for &wi in &dirs {
        for &wo in &dirs {
            let f = bsdf.eval(&ctx, &sp, wi, wo);
            let p = bsdf.pdf(&ctx, &sp, wi, wo);
            r.evals += 1;
            if bad_rgb(f) {
                r.bad_eval += 1;
                r.note(format!("eval(wi={wi}, wo={wo}) = {f}"));
            }
            if bad(p) {
                r.bad_pdf += 1;
                r.note(format!("pdf(wi={wi}, wo={wo}) = {p}"));
            }
            let (f2, p2) = bsdf.eval_pdf(&ctx, &sp, wi, wo);
            if f2.to_array().map(f32::to_bits) != f.to_array().map(f32::to_bits)
                || p2.to_bits() != p.to_bits()
            {
                r.bad_eval += 1;
                r.note(format!(
                    "eval_pdf(wi={wi}, wo={wo}) = ({f2}, {p2}), eval and pdf give ({f}, {p})"
                ));
            }
        }
        let mut us: Vec<(f32, Vec2)> = Vec::new();
        for &a in &corners {
            for &b in &corners {
                for &c in &corners {
                    us.push((a, Vec2::new(b, c)));
                }
            }
        }
        for _ in 0..grid {
            us.push((rng.next_1d(), rng.next_2d()));
        }
        for (k, (u1, u2)) in us.into_iter().enumerate() {
            r.samples += 1;
            let s = bsdf.sample(&ctx, &sp, wi, u1, u2);
            if let Some(s) = &s
                && !sample_ok(s)
            {
                r.bad_sample += 1;
                r.note(format!("sample(wi={wi}, u1={u1}, u2={u2}) = {s:?}"));
            }
            // The one-call form gives the bits of `eval_pdf` and `sample`, with the directions
            // of the grid in turn as next-event estimation's.
            let wo = dirs[k % dirs.len()];
            let ((f, p), s2) = bsdf.eval_pdf_sample(&ctx, &sp, wi, wo, u1, u2);
            let (f1, p1) = bsdf.eval_pdf(&ctx, &sp, wi, wo);
            if bits(f) != bits(f1)
                || p.to_bits() != p1.to_bits()
                || sample_bits(&s2) != sample_bits(&s)
            {
                r.bad_sample += 1;
                r.note(format!(
                    "eval_pdf_sample(wi={wi}, wo={wo}, u1={u1}, u2={u2}) = (({f}, {p}), {s2:?}), \
                     eval_pdf and sample give (({f1}, {p1}), {s:?})"
                ));
            }
        }
    }
    r
}

fn bits(c: Rgb) -> [u32; 3] {
    c.to_array().map(f32::to_bits)
}

/// Every field of a sample as bits: wo, weight, pdf, eta and the lobe.
type SampleBits = ([u32; 3], [u32; 3], u32, u32, u32);

fn sample_bits(s: &Option<BsdfSample>) -> Option<SampleBits> {
    s.as_ref().map(|s| {
        (
            s.wo.to_array().map(f32::to_bits),
            bits(s.weight),
            s.pdf.to_bits(),
            s.eta.to_bits(),
            s.lobe.0,
        )
    })
}

fn sample_ok(s: &BsdfSample) -> bool {
    s.wo.is_finite()
        && (s.wo.length() - 1.0).abs() < 1e-3
        && !bad_rgb(s.weight)
        && !bad(s.pdf)
        && s.eta.is_finite()
        && s.eta > 0.0
}

/// Worst disagreements found by [`weight_consistency`].
#[derive(Clone, Debug, Default)]
pub struct WeightReport {
    /// Non-delta samples checked.
    pub checked: u64,
    /// Max over samples and channels of |weight − f·|cos θo|/pdf| / max(|f·|cos θo|/pdf|, 1e-6).
    pub worst_weight: f64,
    /// Max relative |sample.pdf − pdf(wi, wo)|.
    pub worst_pdf: f64,
    pub worst_weight_case: String,
    pub worst_pdf_case: String,
}

/// Checks `weight == eval(wi, wo)·|cos θo|/pdf(wi, wo)` and `sample.pdf == pdf(wi, wo)` for the
/// non-delta samples of `n` random draws at each `wi` (relative error; the worst is reported).
pub fn weight_consistency(bsdf: &dyn Bsdf, wis: &[Vec3], n: usize, seed: u64) -> WeightReport {
    let ctx = BsdfContext::default();
    let sp = ShadingPoint::default();
    let mut r = WeightReport::default();
    for (k, &wi) in wis.iter().enumerate() {
        let mut rng = Sampler::new(seed, 0x3e16 + k as u64);
        for _ in 0..n {
            let (u1, u2) = (rng.next_1d(), rng.next_2d());
            let Some(s) = bsdf.sample(&ctx, &sp, wi, u1, u2) else {
                continue;
            };
            if s.lobe.is_delta() || !(s.pdf > 0.0) {
                continue;
            }
            r.checked += 1;
            let f = bsdf.eval(&ctx, &sp, wi, s.wo);
            let p = bsdf.pdf(&ctx, &sp, wi, s.wo);
            let ep = (p as f64 - s.pdf as f64).abs() / (s.pdf as f64).max(p as f64).max(1e-30);
            if ep > r.worst_pdf || ep.is_nan() {
                r.worst_pdf = if ep.is_nan() { f64::INFINITY } else { ep };
                r.worst_pdf_case = format!("wi={wi} wo={} sample.pdf={} pdf()={p}", s.wo, s.pdf);
            }
            let expect = f.as_dvec3() * (s.wo.z.abs() as f64) / (p as f64);
            for c in 0..3 {
                let e = if p > 0.0 { expect[c] } else { 0.0 };
                let err = (s.weight[c] as f64 - e).abs() / e.abs().max(1e-6);
                if err > r.worst_weight || err.is_nan() {
                    r.worst_weight = if err.is_nan() { f64::INFINITY } else { err };
                    r.worst_weight_case = format!(
                        "wi={wi} wo={} weight={} f·|cos|/pdf={expect} (f={f}, pdf()={p})",
                        s.wo, s.weight
                    );
                }
            }
        }
    }
    r
}

/// Result of [`chi2_test`].
#[derive(Clone, Debug)]
pub struct Chi2Result {
    /// p-value of Pearson's statistic (1 when there is nothing to test).
    pub p_value: f64,
    /// ∫ pdf over the sphere (≤ 1: the rest is the probability of delta lobes and failures).
    pub pdf_integral: f64,
    pub statistic: f64,
    pub dof: usize,
    /// Fraction of draws that gave a non-delta sample.
    pub smooth_fraction: f64,
    /// Set when a sample fell where the tabulated pdf is zero (then p = 0).
    pub note: Option<String>,
}

/// Parameters of [`chi2_test`].
#[derive(Clone, Copy, Debug)]
pub struct Chi2Params {
    /// Draws of `sample()` histogrammed.
    pub samples: usize,
    /// Cells along the polar coordinate u ∈ [−1, 1]; there are twice as many along φ.
    pub res: usize,
    /// Deepest subdivision of a cell by the adaptive quadrature.
    pub max_depth: u32,
}

impl Default for Chi2Params {
    fn default() -> Self {
        Chi2Params {
            samples: 40_000,
            res: 10,
            max_depth: 18,
        }
    }
}

/// The grid's coordinates: (u, φ) ∈ [−1, 1] × [−π, π] about a pole `a` perpendicular to the
/// plane of incidence (the plane of `wi` and the normal). Mirror and refracted directions (and
/// their rough lobes) then lie on the grid's equator, where (u, φ) cells are compact, instead of
/// at its pole, where a narrow lobe would be a thin ring no quadrature resolves. φ = ±π/2 is the
/// surface's horizon, a cell edge. dω = du dφ.
struct GridFrame {
    t: Vec3,
    b: Vec3,
    a: Vec3,
}

impl GridFrame {
    fn new(wi: Vec3) -> Self {
        let t = Vec3::Z;
        let a = Vec3::Z.cross(wi);
        // At normal incidence any horizontal pole will do: an oblique one, so that lobes
        // stretched along the tangent or bitangent (anisotropic models) do not reach it.
        let a = if a.length() > 1e-6 {
            a.normalize()
        } else {
            Vec3::new(0.8, 0.6, 0.0)
        };
        GridFrame {
            t,
            b: a.cross(t),
            a,
        }
    }
    fn to_uv(&self, w: Vec3) -> (f64, f64) {
        let u = (w.dot(self.a) as f64).clamp(-1.0, 1.0);
        let phi = (w.dot(self.b) as f64).atan2(w.dot(self.t) as f64);
        (u, phi)
    }
    fn to_dir(&self, u: f64, phi: f64) -> Vec3 {
        let s = (1.0 - u * u).max(0.0).sqrt();
        let (t, b, a) = (self.t.as_dvec3(), self.b.as_dvec3(), self.a.as_dvec3());
        (t * (s * phi.cos()) + b * (s * phi.sin()) + a * u)
            .normalize()
            .as_vec3()
    }
}

/// 4-point Gauss–Legendre nodes and weights on [−1, 1].
const GL_X: [f64; 4] = [
    -0.861_136_311_594_052_6,
    -0.339_981_043_584_856_3,
    0.339_981_043_584_856_3,
    0.861_136_311_594_052_6,
];
const GL_W: [f64; 4] = [
    0.347_854_845_137_453_9,
    0.652_145_154_862_546_1,
    0.652_145_154_862_546_1,
    0.347_854_845_137_453_9,
];

struct Quad<'a> {
    bsdf: &'a dyn Bsdf,
    wi: Vec3,
    frame: &'a GridFrame,
    pilot_n: f64,
    max_depth: u32,
}

impl Quad<'_> {
    fn gauss(&self, u0: f64, u1: f64, p0: f64, p1: f64) -> f64 {
        let ctx = BsdfContext::default();
        let sp = ShadingPoint::default();
        let (hu, hp) = (0.5 * (u1 - u0), 0.5 * (p1 - p0));
        let (cu, cp) = (0.5 * (u1 + u0), 0.5 * (p1 + p0));
        let mut s = 0.0;
        for i in 0..4 {
            for j in 0..4 {
                let w = self.frame.to_dir(cu + hu * GL_X[i], cp + hp * GL_X[j]);
                let p = self.bsdf.pdf(&ctx, &sp, self.wi, w) as f64;
                if p.is_finite() {
                    s += GL_W[i] * GL_W[j] * p;
                }
            }
        }
        s * hu * hp
    }

    /// ∫ pdf over a cell: Gauss–Legendre, subdivided where four children disagree with their
    /// parent or where the pilot samples in the cell disagree with the integral (a lobe narrower
    /// than the quadrature nodes is found through the samples that land in it). Cells along the
    /// horizon are graded towards it first (see [`HORIZON_STRIP`]). Refining only improves the
    /// quadrature; the integrand stays `pdf()`.
    fn cell(&self, b: [f64; 4], coarse: f64, pilot: &[(f64, f64)], depth: u32) -> f64 {
        let [u0, u1, p0, p1] = b;
        let inside = |k: &[f64; 4]| -> Vec<(f64, f64)> {
            pilot
                .iter()
                .copied()
                .filter(|&(u, p)| u >= k[0] && u < k[1] && p >= k[2] && p < k[3])
                .collect()
        };
        let on_horizon = |p: f64| (p.abs() - std::f64::consts::FRAC_PI_2).abs() < 1e-12;
        if (on_horizon(p0) || on_horizon(p1)) && p1 - p0 > HORIZON_STRIP {
            // Halve in φ only: the half on the horizon is graded further, the other half is an
            // ordinary cell.
            let pm = 0.5 * (p0 + p1);
            let (lo, hi) = ([u0, u1, p0, pm], [u0, u1, pm, p1]);
            return [lo, hi]
                .iter()
                .map(|k| self.cell(*k, self.gauss(k[0], k[1], k[2], k[3]), &inside(k), depth))
                .sum();
        }
        let (um, pm) = (0.5 * (u0 + u1), 0.5 * (p0 + p1));
        let kids = [
            [u0, um, p0, pm],
            [um, u1, p0, pm],
            [u0, um, pm, p1],
            [um, u1, pm, p1],
        ];
        let ests: Vec<f64> = kids
            .iter()
            .map(|k| self.gauss(k[0], k[1], k[2], k[3]))
            .collect();
        let fine: f64 = ests.iter().sum();
        if depth >= self.max_depth {
            return fine;
        }
        // Pilot counts against the quadrature: off by more than 4σ, or more samples than a
        // Poisson count of mean λ = N·∫ gives with probability 1e-4 (a handful of samples where
        // the nodes found almost nothing).
        let k = pilot.len() as f64;
        let lambda = fine.max(0.0) * self.pilot_n;
        let disagree_pilot = !pilot.is_empty()
            && ((lambda - k).abs() > 4.0 * k.max(1.0).sqrt()
                || (k > lambda && poisson_at_least(pilot.len() as u64, lambda) < 1e-4));
        if (fine - coarse).abs() <= 1e-6 && !disagree_pilot {
            return fine;
        }
        let mut total = 0.0;
        for (k, e) in kids.iter().zip(ests) {
            total += self.cell(*k, e, &inside(k), depth + 1);
        }
        total
    }
}

/// Width (radians of φ) down to which cells along the horizon are halved towards it before the
/// adaptive rule applies. Near grazing incidence a pdf can change within cos θi/η of the horizon
/// (refraction needs its microfacet above the horizon; transmission leaves in a thin strip):
/// features the Gauss nodes, 3.5 % of a cell away from its edge, would step over, with children
/// that agree with their parent.
const HORIZON_STRIP: f64 = 1e-6;

/// P(X ≥ k) for X ~ Poisson(λ).
fn poisson_at_least(k: u64, lambda: f64) -> f64 {
    if k == 0 {
        return 1.0;
    }
    if !(lambda > 0.0) {
        return 0.0;
    }
    Poisson::new(lambda).map_or(0.0, |d| d.sf(k - 1))
}

fn cell_index(u: f64, phi: f64, nu: usize, np: usize) -> usize {
    let iu = (((u + 1.0) * 0.5 * nu as f64) as usize).min(nu - 1);
    let ip =
        (((phi + std::f64::consts::PI) / std::f64::consts::TAU * np as f64) as usize).min(np - 1);
    iu * np + ip
}

/// Tests that `sample()` draws directions with the density `pdf()` at `wi`, as Mitsuba 3's
/// `chi2.py`: the pdf is integrated over each cell of a (u, φ) grid on the whole sphere (see
/// [`GridFrame`]), non-delta samples are histogrammed on the same grid, cells expecting fewer
/// than 5 samples are pooled, and Pearson's statistic gives the p-value (χ² distribution with
/// bins − 1 degrees of freedom). One more bin holds the draws that gave no non-delta sample
/// (delta lobes, failures), expected 1 − ∫pdf: so the lobe-selection probability is tested too.
pub fn chi2_test(bsdf: &dyn Bsdf, wi: Vec3, seed: u64, params: &Chi2Params) -> Chi2Result {
    let ctx = BsdfContext::default();
    let sp = ShadingPoint::default();
    let frame = GridFrame::new(wi);
    let (nu, np) = (params.res.max(2), 2 * params.res.max(2));
    let n = params.samples.max(1);

    // Histogram and pilot samples, from two different streams.
    let draw = |stream: u64, count: usize| -> (Vec<(f64, f64)>, usize) {
        let mut rng = Sampler::new(seed, stream);
        let mut pts = Vec::with_capacity(count);
        for _ in 0..count {
            let (u1, u2) = (rng.next_1d(), rng.next_2d());
            if let Some(s) = bsdf.sample(&ctx, &sp, wi, u1, u2)
                && !s.lobe.is_delta()
                && s.pdf > 0.0
                && s.wo.is_finite()
            {
                pts.push(frame.to_uv(s.wo.normalize()));
            }
        }
        (pts, count)
    };
    let (pts, _) = draw(0xc41, n);
    let (mut pilot, pilot_n) = draw(0xc42, n / 2);
    // The histogram's own samples guide the quadrature too: a cell where they land is
    // integrated finely. Only the accuracy of ∫pdf changes, never the integrand.
    pilot.extend_from_slice(&pts);
    let pilot_n = pilot_n + n;

    let mut pilot_cells: Vec<Vec<(f64, f64)>> = vec![Vec::new(); nu * np];
    for &(u, p) in &pilot {
        pilot_cells[cell_index(u, p, nu, np)].push((u, p));
    }
    let quad = Quad {
        bsdf,
        wi,
        frame: &frame,
        pilot_n: pilot_n.max(1) as f64,
        max_depth: params.max_depth,
    };
    let mut expected = vec![0.0f64; nu * np + 1];
    for iu in 0..nu {
        for ip in 0..np {
            let u0 = -1.0 + 2.0 * iu as f64 / nu as f64;
            let u1 = -1.0 + 2.0 * (iu + 1) as f64 / nu as f64;
            let p0 = -std::f64::consts::PI + std::f64::consts::TAU * ip as f64 / np as f64;
            let p1 = -std::f64::consts::PI + std::f64::consts::TAU * (ip + 1) as f64 / np as f64;
            let coarse = quad.gauss(u0, u1, p0, p1);
            let k = iu * np + ip;
            expected[k] = quad.cell([u0, u1, p0, p1], coarse, &pilot_cells[k], 0);
        }
    }
    let integral: f64 = expected[..nu * np].iter().sum();
    let mut observed = vec![0.0f64; nu * np + 1];
    for &(u, p) in &pts {
        observed[cell_index(u, p, nu, np)] += 1.0;
    }
    for e in expected.iter_mut() {
        *e *= n as f64;
    }
    // The bin of draws without a non-delta sample. When it expects fewer than 5 it is left out
    // (a handful of f32 corner cases, e.g. a cosine sample exactly on the horizon, is not a
    // failure), unless it holds more than 20 draws: Poisson(< 5) gives that with p < 1e-7.
    let other_o = (n - pts.len()) as f64;
    let other_e = (1.0 - integral).max(0.0) * n as f64;
    let mut note = None;
    if other_e >= 5.0 {
        observed[nu * np] = other_o;
        expected[nu * np] = other_e;
    } else {
        observed.pop();
        expected.pop();
        if other_o > 20.0 {
            note = Some(format!(
                "{other_o} draws gave no non-delta sample, where 1 - ∫pdf expects {other_e:.2}"
            ));
        }
    }
    let mut r = pearson(&observed, &expected, integral, pts.len() as f64 / n as f64);
    if note.is_some() {
        r.p_value = 0.0;
        r.note = note;
    }
    r
}

/// Pearson's χ² with Mitsuba's pooling: cells expecting < 5 are merged into one bin.
fn pearson(observed: &[f64], expected: &[f64], integral: f64, smooth: f64) -> Chi2Result {
    let mut note = None;
    for (k, (&o, &e)) in observed.iter().zip(expected).enumerate() {
        if o > 0.0 && e == 0.0 {
            note = Some(format!(
                "{o} samples in cell {k}, where the integrated pdf is 0"
            ));
        }
    }
    let (mut pooled_o, mut pooled_e) = (0.0, 0.0);
    let mut stat = 0.0;
    let mut bins = 0usize;
    for (&o, &e) in observed.iter().zip(expected) {
        if e < 5.0 {
            pooled_o += o;
            pooled_e += e;
        } else {
            stat += (o - e) * (o - e) / e;
            bins += 1;
        }
    }
    if pooled_e >= 5.0 || (pooled_e > 0.0 && bins > 0) {
        stat += (pooled_o - pooled_e) * (pooled_o - pooled_e) / pooled_e;
        bins += 1;
    } else if pooled_o > 0.0 && pooled_e == 0.0 && note.is_none() {
        note = Some(format!("{pooled_o} samples where the pdf is 0"));
    }
    let dof = bins.saturating_sub(1);
    let p_value = if note.is_some() {
        0.0
    } else if dof == 0 {
        1.0
    } else {
        ChiSquared::new(dof as f64)
            .map(|d| d.sf(stat))
            .unwrap_or(0.0)
    };
    Chi2Result {
        p_value,
        pdf_integral: integral,
        statistic: stat,
        dof,
        smooth_fraction: smooth,
        note,
    }
}

/// Directional albedo ∫ f(wi, ωo) |cos θo| dωo: the mean sample weight over `n` draws (a failed
/// draw counts 0; delta lobes included), with its standard error per channel.
pub fn albedo(bsdf: &dyn Bsdf, wi: Vec3, n: usize, seed: u64) -> ([f64; 3], [f64; 3]) {
    let ctx = BsdfContext::default();
    let sp = ShadingPoint::default();
    let mut rng = Sampler::new(seed, 0xa1be);
    let (mut s, mut s2) = ([0.0f64; 3], [0.0f64; 3]);
    for _ in 0..n {
        let (u1, u2) = (rng.next_1d(), rng.next_2d());
        if let Some(smp) = bsdf.sample(&ctx, &sp, wi, u1, u2) {
            for c in 0..3 {
                let w = smp.weight[c] as f64;
                s[c] += w;
                s2[c] += w * w;
            }
        }
    }
    let n = n.max(2) as f64;
    let mut mean = [0.0; 3];
    let mut err = [0.0; 3];
    for c in 0..3 {
        mean[c] = s[c] / n;
        let var = (s2[c] / n - mean[c] * mean[c]).max(0.0) * n / (n - 1.0);
        err[c] = (var / n).sqrt();
    }
    (mean, err)
}

/// Result of [`reciprocity`].
#[derive(Clone, Debug, Default)]
pub struct ReciprocityReport {
    /// Max over pairs and channels of |f(wi, wo) − f(wo, wi)| / max(f(wi, wo), f(wo, wi)).
    pub worst: f64,
    pub worst_case: String,
    /// Pairs where at least one value was positive.
    pub pairs: u64,
}

/// Compares f(wi, wo) with f(wo, wi) for `n` random pairs of directions in the upper hemisphere
/// (uniform on the sphere, folded up), for reflection models.
pub fn reciprocity(bsdf: &dyn Bsdf, n: usize, seed: u64) -> ReciprocityReport {
    let ctx = BsdfContext::default();
    let sp = ShadingPoint::default();
    let mut rng = Sampler::new(seed, 0x7ec1);
    let mut r = ReciprocityReport::default();
    let up = |v: Vec3| Vec3::new(v.x, v.y, v.z.abs().max(1e-4)).normalize();
    for _ in 0..n {
        let a = up(square_to_uniform_sphere(rng.next_2d()));
        let b = up(square_to_uniform_sphere(rng.next_2d()));
        let f = bsdf.eval(&ctx, &sp, a, b).as_dvec3();
        let g = bsdf.eval(&ctx, &sp, b, a).as_dvec3();
        let m = f.max(g);
        if m.max_element() <= 1e-30 {
            continue;
        }
        r.pairs += 1;
        for c in 0..3 {
            if m[c] <= 1e-30 {
                continue;
            }
            let e = (f[c] - g[c]).abs() / m[c];
            if e > r.worst || e.is_nan() {
                r.worst = if e.is_nan() { f64::INFINITY } else { e };
                r.worst_case = format!("wi={a} wo={b}: f(wi,wo)={f} f(wo,wi)={g}");
            }
        }
    }
    r
}

/// θi (degrees) of the directional-albedo table of `luz bsdf` and `luz.Bsdf.albedo`.
pub const ALBEDO_THETAS: &[f64] = &[
    0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 85.0, 89.0, 89.9,
];

/// The names of the lobes in `flags` (`diffuse-reflection`, `two-sided`, …), in bit order.
pub fn flag_names(flags: BsdfFlags) -> Vec<&'static str> {
    FLAG_NAMES
        .iter()
        .filter(|(b, _)| flags.intersects(*b))
        .map(|(_, n)| *n)
        .collect()
}

/// Every single-bit flag with its name.
pub const FLAG_NAMES: &[(BsdfFlags, &str)] = &[
    (BsdfFlags::NULL, "null"),
    (BsdfFlags::DIFFUSE_REFLECTION, "diffuse-reflection"),
    (BsdfFlags::DIFFUSE_TRANSMISSION, "diffuse-transmission"),
    (BsdfFlags::GLOSSY_REFLECTION, "glossy-reflection"),
    (BsdfFlags::GLOSSY_TRANSMISSION, "glossy-transmission"),
    (BsdfFlags::DELTA_REFLECTION, "delta-reflection"),
    (BsdfFlags::DELTA_TRANSMISSION, "delta-transmission"),
    (BsdfFlags::TWO_SIDED, "two-sided"),
];

/// [`albedo`] at each θi of `thetas` (degrees, azimuth 0), the k-th with seed `seed + k`: the
/// table `luz bsdf` prints.
pub fn albedo_table(
    bsdf: &dyn Bsdf,
    thetas: &[f64],
    samples: usize,
    seed: u64,
) -> Vec<([f64; 3], [f64; 3])> {
    thetas
        .iter()
        .enumerate()
        .map(|(k, &t)| {
            albedo(
                bsdf,
                direction(t, 0.0),
                samples,
                seed.wrapping_add(k as u64),
            )
        })
        .collect()
}

/// θi (degrees) at which `luz bsdf` runs [`chi2_test`]: none for a model with only delta lobes
/// (no density to test); 0°, 45°, 80°, 89°, and 135° (from below) for a model that transmits or
/// is two-sided.
pub fn chi2_angles(flags: BsdfFlags) -> Vec<f64> {
    if !flags.has_smooth() {
        return Vec::new();
    }
    let mut angles = vec![0.0, 45.0, 80.0, 89.0];
    if flags.intersects(BsdfFlags::TRANSMISSION | BsdfFlags::TWO_SIDED) {
        angles.push(135.0);
    }
    angles
}

/// Azimuth (radians) of the incident directions of the χ² tests of [`report`].
pub const CHI2_PHI: f64 = 0.4;

/// Everything `luz bsdf` reports on one model.
#[derive(Clone, Debug)]
pub struct Report {
    pub flags: BsdfFlags,
    /// (θi in degrees, mean, standard error) per θi of [`ALBEDO_THETAS`].
    pub albedo: Vec<(f64, [f64; 3], [f64; 3])>,
    /// Over 100 000 pairs.
    pub reciprocity: ReciprocityReport,
    /// (θi in degrees, result) per angle of [`chi2_angles`], at azimuth [`CHI2_PHI`].
    pub chi2: Vec<(f64, Chi2Result)>,
    /// [`scan`] with a grid of 12.
    pub scan: ScanReport,
}

/// The checks of `luz bsdf`: the albedo table with `samples` draws per θi, reciprocity, the χ²
/// tests at [`chi2_angles`] (default [`Chi2Params`]) and the NaN/Inf scan, seeded from `seed`.
pub fn report(bsdf: &dyn Bsdf, samples: usize, seed: u64) -> Report {
    let flags = bsdf.flags();
    let albedo = ALBEDO_THETAS
        .iter()
        .zip(albedo_table(bsdf, ALBEDO_THETAS, samples, seed))
        .map(|(&t, (m, e))| (t, m, e))
        .collect();
    let params = Chi2Params::default();
    let chi2 = chi2_angles(flags)
        .into_iter()
        .enumerate()
        .map(|(k, t)| {
            (
                t,
                chi2_test(
                    bsdf,
                    direction(t, CHI2_PHI),
                    seed.wrapping_add(k as u64),
                    &params,
                ),
            )
        })
        .collect();
    Report {
        flags,
        albedo,
        reciprocity: reciprocity(bsdf, 100_000, seed),
        chi2,
        scan: scan(bsdf, 12, seed),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A Lambertian reflector written here, so that the checks are tested against a model
    /// whose answers are known in closed form.
    struct Lambert {
        rho: f32,
        /// Sample with a wrong density (uniform hemisphere, but pdf claims cosine).
        wrong_sampling: bool,
        /// Multiplies the sample weight (1 for a consistent model).
        weight_scale: f32,
    }

    impl Bsdf for Lambert {
        fn flags(&self) -> BsdfFlags {
            BsdfFlags::DIFFUSE_REFLECTION
        }
        fn eval(&self, _: &BsdfContext, _: &ShadingPoint, wi: Vec3, wo: Vec3) -> Rgb {
            if wi.z > 0.0 && wo.z > 0.0 {
                Rgb::splat(self.rho / std::f32::consts::PI)
            } else {
                Rgb::ZERO
            }
        }
        fn pdf(&self, _: &BsdfContext, _: &ShadingPoint, wi: Vec3, wo: Vec3) -> f32 {
            if wi.z > 0.0 && wo.z > 0.0 {
                wo.z / std::f32::consts::PI
            } else {
                0.0
            }
        }
        fn sample(
            &self,
            _: &BsdfContext,
            _: &ShadingPoint,
            wi: Vec3,
            _: f32,
            u: Vec2,
        ) -> Option<BsdfSample> {
            if wi.z <= 0.0 {
                return None;
            }
            let wo = if self.wrong_sampling {
                let v = square_to_uniform_sphere(u);
                Vec3::new(v.x, v.y, v.z.abs())
            } else {
                luz_core::sampling::square_to_cosine_hemisphere(u)
            };
            if wo.z <= 0.0 {
                return None;
            }
            Some(BsdfSample {
                wo,
                weight: Rgb::splat(self.rho * self.weight_scale),
                pdf: wo.z / std::f32::consts::PI,
                eta: 1.0,
                lobe: BsdfFlags::DIFFUSE_REFLECTION,
            })
        }
    }

    #[test]
    fn lambert_passes_everything() {
        let b = Lambert {
            rho: 0.7,
            wrong_sampling: false,
            weight_scale: 1.0,
        };
        let s = scan(&b, 6, 1);
        assert_eq!(s.failures(), 0, "{:?}", s.first);
        let wis = [direction(0.0, 0.0), direction(60.0, 1.0)];
        let w = weight_consistency(&b, &wis, 2000, 2);
        assert!(
            w.checked > 3000 && w.worst_weight < 1e-5 && w.worst_pdf == 0.0,
            "{w:?}"
        );
        // α = 0.01 for each of the two angles.
        for wi in wis {
            let c = chi2_test(&b, wi, 3, &Chi2Params::default());
            assert!(c.p_value > 0.01, "{c:?}");
            assert!((c.pdf_integral - 1.0).abs() < 1e-4, "{c:?}");
        }
        let (m, e) = albedo(&b, direction(30.0, 0.0), 1000, 4);
        assert!((m[0] - 0.7).abs() < 1e-6 && e[0] < 1e-6, "{m:?} {e:?}");
        assert_eq!(reciprocity(&b, 1000, 5).worst, 0.0);
    }

    #[test]
    fn wrong_sampling_is_rejected() {
        let b = Lambert {
            rho: 0.7,
            wrong_sampling: true,
            weight_scale: 1.0,
        };
        let c = chi2_test(&b, direction(20.0, 0.0), 3, &Chi2Params::default());
        assert!(c.p_value < 1e-6, "{c:?}");
        // The weights agree with what pdf() claims: only the χ² test sees this bug.
        let w = weight_consistency(&b, &[direction(20.0, 0.0)], 1000, 2);
        assert!(w.worst_weight < 1e-5, "{w:?}");
        let b = Lambert {
            rho: 0.7,
            wrong_sampling: false,
            weight_scale: 1.01,
        };
        let w = weight_consistency(&b, &[direction(20.0, 0.0)], 1000, 2);
        assert!((w.worst_weight - 0.01).abs() < 1e-4, "{w:?}");
    }

    /// A test density on the sphere: probability `q` uniform in the band of directions at
    /// angle θ₀ ± (about) ε/sin θ₀ from `axis` (|w·axis − cos θ₀| < ε), the rest uniform on the
    /// lower hemisphere below z = −`gap` (nothing in the strip just under the horizon).
    struct BandAndCap {
        q: f32,
        axis: Vec3,
        cos0: f32,
        eps: f32,
        gap: f32,
    }

    impl Bsdf for BandAndCap {
        fn flags(&self) -> BsdfFlags {
            BsdfFlags::GLOSSY_REFLECTION | BsdfFlags::GLOSSY_TRANSMISSION
        }
        fn eval(&self, c: &BsdfContext, s: &ShadingPoint, wi: Vec3, wo: Vec3) -> Rgb {
            Rgb::splat(self.pdf(c, s, wi, wo) / wo.z.abs().max(1e-7))
        }
        fn pdf(&self, _: &BsdfContext, _: &ShadingPoint, _: Vec3, wo: Vec3) -> f32 {
            let tau = std::f32::consts::TAU;
            let band = if (wo.dot(self.axis) - self.cos0).abs() < self.eps {
                self.q / (2.0 * tau * self.eps)
            } else {
                0.0
            };
            let cap = if wo.z < -self.gap {
                (1.0 - self.q) / (tau * (1.0 - self.gap))
            } else {
                0.0
            };
            band + cap
        }
        fn sample(
            &self,
            c: &BsdfContext,
            s: &ShadingPoint,
            wi: Vec3,
            u1: f32,
            u: Vec2,
        ) -> Option<BsdfSample> {
            let (sp, cp) = (std::f32::consts::TAU * u.y).sin_cos();
            let wo = if u1 < self.q {
                let z = self.cos0 + self.eps * (2.0 * u.x - 1.0);
                let r = (1.0 - z * z).max(0.0).sqrt();
                let (t, b) = self.axis.any_orthonormal_pair();
                t * (r * cp) + b * (r * sp) + self.axis * z
            } else {
                let z = -self.gap - (1.0 - self.gap) * u.x;
                let r = (1.0 - z * z).max(0.0).sqrt();
                Vec3::new(r * cp, r * sp, z)
            };
            let pdf = self.pdf(c, s, wi, wo);
            (pdf > 0.0).then_some(BsdfSample {
                wo,
                weight: Rgb::ONE,
                pdf,
                eta: 1.0,
                lobe: BsdfFlags::GLOSSY_REFLECTION,
            })
        }
    }

    /// A pdf that is zero in a strip 0.004 deep under the horizon (as a refraction lobe at
    /// grazing incidence, whose microfacets would have to face down there): the Gauss nodes of
    /// the cells along the horizon step over the strip, and their children agree with them; the
    /// cells graded towards the horizon find it.
    #[test]
    fn a_gap_along_the_horizon_is_integrated() {
        let b = BandAndCap {
            q: 0.0,
            axis: Vec3::Z,
            cos0: 0.5,
            eps: 0.01,
            gap: 0.004,
        };
        let c = chi2_test(&b, direction(89.0, 0.4), 11, &Chi2Params::default());
        assert!((c.pdf_integral - 1.0).abs() < 3e-4, "{c:?}");
        assert!(c.p_value > 0.01, "{c:?}");
    }

    /// A faint narrow band (0.2 % of the samples, 0.006 rad wide) across the upper hemisphere,
    /// as the edge of an anisotropic lobe: a handful of samples per cell, where the nodes see
    /// nothing, too few for a 4σ disagreement. The Poisson test of the pilot counts finds it.
    #[test]
    fn a_faint_narrow_band_is_integrated() {
        let b = BandAndCap {
            q: 0.002,
            axis: Vec3::new(0.34, 0.0, 0.94).normalize(),
            cos0: 0.77,
            eps: 0.003,
            gap: 0.0,
        };
        for (seed, theta) in [(21, 30.0), (22, 70.0)] {
            let c = chi2_test(&b, direction(theta, 0.4), seed, &Chi2Params::default());
            assert!((c.pdf_integral - 1.0).abs() < 2e-4, "{c:?}");
            assert!(c.p_value > 0.01, "θ = {theta}: {c:?}");
        }
    }

    #[test]
    fn a_narrow_lobe_is_integrated() {
        // A uniform cone of half-angle 0.2° around the mirror direction (pdf = 1/(2π(1−cos))):
        // 40 000 times denser than the grid's cells are wide.
        struct Cone(f32);
        impl Bsdf for Cone {
            fn flags(&self) -> BsdfFlags {
                BsdfFlags::GLOSSY_REFLECTION
            }
            fn eval(&self, c: &BsdfContext, s: &ShadingPoint, wi: Vec3, wo: Vec3) -> Rgb {
                Rgb::splat(self.pdf(c, s, wi, wo) / wo.z.abs().max(1e-7))
            }
            fn pdf(&self, _: &BsdfContext, _: &ShadingPoint, wi: Vec3, wo: Vec3) -> f32 {
                let r = Vec3::new(-wi.x, -wi.y, wi.z);
                if r.dot(wo) >= self.0 {
                    1.0 / (std::f32::consts::TAU * (1.0 - self.0))
                } else {
                    0.0
                }
            }
            fn sample(
                &self,
                c: &BsdfContext,
                s: &ShadingPoint,
                wi: Vec3,
                _: f32,
                u: Vec2,
            ) -> Option<BsdfSample> {
                let l = luz_core::sampling::square_to_uniform_cone(u, self.0);
                let r = Vec3::new(-wi.x, -wi.y, wi.z);
                let (t, b) = r.any_orthonormal_pair();
                let wo = (t * l.x + b * l.y + r * l.z).normalize();
                let pdf = self.pdf(c, s, wi, wo);
                (pdf > 0.0).then_some(BsdfSample {
                    wo,
                    weight: Rgb::ONE,
                    pdf,
                    eta: 1.0,
                    lobe: BsdfFlags::GLOSSY_REFLECTION,
                })
            }
        }
        let b = Cone(0.2f32.to_radians().cos());
        let c = chi2_test(&b, direction(30.0, 0.5), 7, &Chi2Params::default());
        assert!((c.pdf_integral - c.smooth_fraction).abs() < 0.02, "{c:?}");
    }
}
