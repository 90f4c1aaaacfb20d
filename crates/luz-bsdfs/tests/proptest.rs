//! Property tests of every registered BSDF over arbitrary parameters within the documented
//! ranges and arbitrary directions, grazing ones included:
//!
//! - `eval` and `pdf` are finite and non-negative; `eval_pdf` is `(eval, pdf)` bit for bit;
//! - `sample` gives a finite unit direction and a finite, non-negative weight and pdf;
//! - for a sample from a non-delta lobe with pdf > 0: `sample.pdf == pdf(wi, wo)` and
//!   `weight == eval(wi, wo)·|cos θo| / pdf(wi, wo)` to a relative [`TOL`] (the convention of
//!   `luz_core::bsdf`).
//!
//! Parameter ranges: roughness α in [1e-4, 1] (log-uniform, the ends included), indices of
//! refraction in [1.0001, 5] or exactly 1 (index-matched; `roughdielectric` documents that it
//! rejects η = 1, as Mitsuba 3 does, which is asserted), either side denser; Phong/Blinn
//! exponents in [0, 1e4]; reflectances and weights in [0, 1]. Wrappers (`twosided`,
//! `blendbsdf`, `mask`, `normalmap`) nest arbitrary leaf models.
//!
//! Runs are deterministic: a fixed RNG seed and case count ([`config`]), no persisted failures.

use glam::{Vec2, Vec3};
use luz_core::bsdf::{Bsdf, BsdfContext, ShadingPoint, TransportMode};
use luz_core::props::{Object, ObjectValue, Props, SrcPos, Value};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed, TestCaseError};
use std::fmt;
use std::path::Path;
use std::sync::Arc;

/// Relative tolerance of the weight and pdf identities: both sides are computed in f32 along
/// different paths; the registry test (`tests/bsdf_registry.rs`) holds the same 2e-3.
const TOL: f64 = 2e-3;
/// Absolute floor of the relative error's denominator (a weight of 1e-6 is not worth a digit).
const FLOOR: f64 = 1e-6;

/// Cases per model; each case checks [`QUERIES`] direction pairs and samples on one BSDF.
const CASES: u32 = 40;
const QUERIES: usize = 24;

fn config() -> Config {
    Config {
        cases: CASES,
        rng_algorithm: RngAlgorithm::ChaCha,
        rng_seed: RngSeed::Fixed(0x1u64 << 40 | 12),
        failure_persistence: None,
        max_shrink_iters: 2048,
        ..Config::default()
    }
}

/// One parameter of a BSDF element.
#[derive(Clone, Debug)]
enum Param {
    Float(f64),
    Rgb(Vec3),
    Str(&'static str),
    Bool(bool),
}

/// A `<bsdf>` element: plugin name, parameters, nested BSDFs.
#[derive(Clone)]
struct Spec {
    plugin: &'static str,
    params: Vec<(&'static str, Param)>,
    children: Vec<Spec>,
}

/// Shown as the XML it stands for, so a failing case can be pasted into a scene.
impl fmt::Debug for Spec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "<bsdf type=\"{}\">", self.plugin)?;
        for (name, p) in &self.params {
            match p {
                Param::Float(x) => write!(f, "<float name=\"{name}\" value=\"{x:e}\"/>")?,
                Param::Rgb(c) => write!(
                    f,
                    "<rgb name=\"{name}\" value=\"{:e}, {:e}, {:e}\"/>",
                    c.x, c.y, c.z
                )?,
                Param::Str(s) => write!(f, "<string name=\"{name}\" value=\"{s}\"/>")?,
                Param::Bool(b) => write!(f, "<boolean name=\"{name}\" value=\"{b}\"/>")?,
            }
        }
        for c in &self.children {
            write!(f, "{c:?}")?;
        }
        write!(f, "</bsdf>")
    }
}

impl Spec {
    fn new(plugin: &'static str) -> Spec {
        Spec {
            plugin,
            params: Vec::new(),
            children: Vec::new(),
        }
    }
    fn with(mut self, name: &'static str, p: Param) -> Spec {
        self.params.push((name, p));
        self
    }
    fn child(mut self, c: Spec) -> Spec {
        self.children.push(c);
        self
    }

    /// Builds the BSDF through the registry, as the scene loader does; unused parameters are an
    /// error (`Props::finish`), so a misspelt name here cannot go unnoticed.
    fn build(&self) -> luz_core::props::Result<Arc<dyn Bsdf>> {
        let pos = SrcPos {
            file: "proptest".into(),
            line: 1,
            col: 1,
        };
        let mut props = Props::new("bsdf", self.plugin, pos.clone(), Path::new("."));
        for (name, p) in &self.params {
            let v = match p {
                Param::Float(x) => Value::Float(*x),
                Param::Rgb(c) => Value::Rgb(*c),
                Param::Str(s) => Value::Str((*s).into()),
                Param::Bool(b) => Value::Bool(*b),
            };
            props.insert(name, v, pos.clone())?;
        }
        for c in &self.children {
            let obj = Object {
                tag: "bsdf".into(),
                plugin: c.plugin.into(),
                pos: pos.clone(),
                value: ObjectValue::Bsdf(c.build()?),
            };
            props.insert_object(None, obj)?;
        }
        let bsdf = luz_bsdfs::create(&mut props)?;
        props.finish()?;
        Ok(bsdf)
    }
}

// ---- parameter strategies ----------------------------------------------------------------

/// A value in [0, 1], the ends included.
fn unit() -> impl Strategy<Value = f64> {
    prop_oneof![1 => Just(0.0), 1 => Just(1.0), 6 => 0.0..=1.0f64]
}

/// A reflectance: a grey (float) or a colour (rgb), each channel in [0, 1].
fn reflectance() -> impl Strategy<Value = Param> {
    prop_oneof![
        unit().prop_map(Param::Float),
        (unit(), unit(), unit())
            .prop_map(|(r, g, b)| Param::Rgb(Vec3::new(r as f32, g as f32, b as f32))),
    ]
}

/// Roughness α in [1e-4, 1]: log-uniform (every decade equally), the ends included.
fn alpha() -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => Just(1e-4),
        1 => Just(1.0),
        6 => (-4.0..=0.0f64).prop_map(|e| 10f64.powf(e)),
    ]
}

/// An index of refraction: exactly 1 (index-matched) or in [1.0001, 5].
fn ior() -> impl Strategy<Value = f64> {
    prop_oneof![1 => Just(1.0), 1 => Just(1.0001), 1 => Just(5.0), 5 => 1.0001..=5.0f64]
}

/// `int_ior` and `ext_ior`: one is 1 (air), the other arbitrary; either side may be denser.
fn iors(spec: Spec) -> impl Strategy<Value = Spec> {
    (ior(), any::<bool>()).prop_map(move |(eta, inside)| {
        let (int, ext) = if inside { (eta, 1.0) } else { (1.0, eta) };
        spec.clone()
            .with("int_ior", Param::Float(int))
            .with("ext_ior", Param::Float(ext))
    })
}

/// A Phong/Blinn exponent in [0, 1e4]: log-uniform above 1, and 0 and 1e4 themselves.
fn exponent() -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => Just(0.0),
        1 => Just(1e4),
        1 => 0.0..=1.0f64,
        5 => (0.0..=4.0f64).prop_map(|e| 10f64.powf(e)),
    ]
}

fn distribution() -> impl Strategy<Value = Param> {
    prop_oneof![Just(Param::Str("beckmann")), Just(Param::Str("ggx"))]
}

/// Isotropic `alpha` or anisotropic `alpha_u`/`alpha_v`.
fn roughness(spec: Spec) -> impl Strategy<Value = Spec> {
    prop_oneof![
        alpha().prop_map({
            let s = spec.clone();
            move |a| s.clone().with("alpha", Param::Float(a))
        }),
        (alpha(), alpha()).prop_map(move |(u, v)| spec
            .clone()
            .with("alpha_u", Param::Float(u))
            .with("alpha_v", Param::Float(v))),
    ]
}

/// A conductor's index: a measured metal by name, or η in [0, 5] and k in [0, 10] per channel.
fn conductor_index(spec: Spec) -> impl Strategy<Value = Spec> {
    let metals = ["none", "Au", "Ag", "Al", "Cu", "Cr", "Hg", "Ir", "Li", "Te"];
    let rgb = |hi: f32| (0.0..=hi, 0.0..=hi, 0.0..=hi).prop_map(|(r, g, b)| Vec3::new(r, g, b));
    prop_oneof![
        proptest::sample::select(metals.to_vec()).prop_map({
            let s = spec.clone();
            move |m| s.clone().with("material", Param::Str(m))
        }),
        (rgb(5.0), rgb(10.0)).prop_map(move |(eta, k)| spec
            .clone()
            .with("eta", Param::Rgb(eta))
            .with("k", Param::Rgb(k))),
    ]
}

fn diffuse() -> impl Strategy<Value = Spec> {
    reflectance().prop_map(|r| Spec::new("diffuse").with("reflectance", r))
}

fn conductor() -> impl Strategy<Value = Spec> {
    (conductor_index(Spec::new("conductor")), reflectance())
        .prop_map(|(s, r)| s.with("specular_reflectance", r))
}

fn roughconductor() -> impl Strategy<Value = Spec> {
    let base = (distribution(), any::<bool>(), reflectance()).prop_map(|(d, v, r)| {
        Spec::new("roughconductor")
            .with("distribution", d)
            .with("sample_visible", Param::Bool(v))
            .with("specular_reflectance", r)
    });
    base.prop_flat_map(roughness).prop_flat_map(conductor_index)
}

/// Phong and Blinn share their parameters (Blinn adds `normalization`).
fn lobe_model(plugin: &'static str) -> impl Strategy<Value = Spec> {
    (reflectance(), reflectance(), exponent()).prop_map(move |(kd, ks, n)| {
        Spec::new(plugin)
            .with("diffuse_reflectance", kd)
            .with("specular_reflectance", ks)
            .with("exponent", Param::Float(n))
    })
}

fn blinn() -> impl Strategy<Value = Spec> {
    (
        lobe_model("blinn"),
        prop_oneof![Just("exact"), Just("approximate")],
    )
        .prop_map(|(s, n)| s.with("normalization", Param::Str(n)))
}

fn ward() -> impl Strategy<Value = Spec> {
    let variant = prop_oneof![Just("ward"), Just("ward-duer"), Just("balanced")];
    (reflectance(), reflectance(), variant)
        .prop_map(|(kd, ks, v)| {
            Spec::new("ward")
                .with("diffuse_reflectance", kd)
                .with("specular_reflectance", ks)
                .with("variant", Param::Str(v))
        })
        .prop_flat_map(roughness)
}

fn cooktorrance() -> impl Strategy<Value = Spec> {
    (reflectance(), reflectance(), alpha()).prop_map(|(kd, ks, a)| {
        Spec::new("cooktorrance")
            .with("diffuse_reflectance", kd)
            .with("specular_reflectance", ks)
            .with("alpha", Param::Float(a))
    })
}

/// `dielectric` and `thindielectric`: indices and the two (non-physical) scale factors.
fn smooth_dielectric(plugin: &'static str) -> impl Strategy<Value = Spec> {
    (reflectance(), reflectance())
        .prop_map(move |(r, t)| {
            Spec::new(plugin)
                .with("specular_reflectance", r)
                .with("specular_transmittance", t)
        })
        .prop_flat_map(iors)
}

fn roughdielectric() -> impl Strategy<Value = Spec> {
    (distribution(), any::<bool>(), reflectance(), reflectance())
        .prop_map(|(d, v, r, t)| {
            Spec::new("roughdielectric")
                .with("distribution", d)
                .with("sample_visible", Param::Bool(v))
                .with("specular_reflectance", r)
                .with("specular_transmittance", t)
        })
        .prop_flat_map(roughness)
        .prop_flat_map(iors)
}

fn plastic() -> impl Strategy<Value = Spec> {
    (reflectance(), reflectance(), any::<bool>())
        .prop_map(|(kd, ks, nl)| {
            Spec::new("plastic")
                .with("diffuse_reflectance", kd)
                .with("specular_reflectance", ks)
                .with("nonlinear", Param::Bool(nl))
        })
        .prop_flat_map(iors)
}

fn roughplastic() -> impl Strategy<Value = Spec> {
    (
        distribution(),
        any::<bool>(),
        alpha(),
        reflectance(),
        reflectance(),
        any::<bool>(),
    )
        .prop_map(|(d, v, a, kd, ks, nl)| {
            Spec::new("roughplastic")
                .with("distribution", d)
                .with("sample_visible", Param::Bool(v))
                .with("alpha", Param::Float(a))
                .with("diffuse_reflectance", kd)
                .with("specular_reflectance", ks)
                .with("nonlinear", Param::Bool(nl))
        })
        .prop_flat_map(iors)
}

/// A model that nests no other and only reflects (what `twosided` accepts). `roughplastic`
/// is drawn less often: building one integrates its tables (milliseconds).
fn reflecting_leaf() -> impl Strategy<Value = Spec> {
    prop_oneof![
        3 => diffuse().boxed(),
        3 => conductor().boxed(),
        3 => roughconductor().boxed(),
        3 => lobe_model("phong").boxed(),
        3 => blinn().boxed(),
        3 => ward().boxed(),
        3 => cooktorrance().boxed(),
        3 => plastic().boxed(),
        1 => roughplastic().boxed(),
    ]
}

/// A model that nests no other: what `blendbsdf`, `mask` and `normalmap` wrap.
fn leaf() -> impl Strategy<Value = Spec> {
    prop_oneof![
        9 => reflecting_leaf().boxed(),
        1 => smooth_dielectric("dielectric").boxed(),
        1 => smooth_dielectric("thindielectric").boxed(),
        1 => roughdielectric().boxed(),
        1 => Just(Spec::new("null")).boxed(),
    ]
}

/// `twosided` refuses transmitting models (documented), so it wraps reflecting ones only.
fn twosided() -> impl Strategy<Value = Spec> {
    prop_oneof![
        reflecting_leaf().prop_map(|a| Spec::new("twosided").child(a)),
        (reflecting_leaf(), reflecting_leaf())
            .prop_map(|(a, b)| Spec::new("twosided").child(a).child(b)),
    ]
}

fn blendbsdf() -> impl Strategy<Value = Spec> {
    (unit(), leaf(), leaf()).prop_map(|(w, a, b)| {
        Spec::new("blendbsdf")
            .with("weight", Param::Float(w))
            .child(a)
            .child(b)
    })
}

fn mask() -> impl Strategy<Value = Spec> {
    (reflectance(), leaf()).prop_map(|(o, a)| Spec::new("mask").with("opacity", o).child(a))
}

fn normalmap() -> impl Strategy<Value = Spec> {
    // Texel colours c in [0, 1]³ encode n = 2c − 1; (0.5, 0.5, 0.5) is the degenerate n = 0.
    let c = (unit(), unit(), unit()).prop_map(|(r, g, b)| Vec3::new(r as f32, g as f32, b as f32));
    (c, any::<bool>(), any::<bool>(), leaf()).prop_map(|(c, flip, shadow, a)| {
        Spec::new("normalmap")
            .with("normalmap", Param::Rgb(c))
            .with("flip_invalid_normals", Param::Bool(flip))
            .with("use_shadowing_function", Param::Bool(shadow))
            .child(a)
    })
}

// ---- directions and checks ---------------------------------------------------------------

/// cos θ of a direction: uniform on [−1, 1], or grazing (|cos θ| down to 1e-7), or ±1.
fn cos_theta() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -1.0..=1.0f32,
        2 => (-7.0..=-1.0f32, any::<bool>())
            .prop_map(|(e, up)| if up { 10f32.powf(e) } else { -(10f32.powf(e)) }),
        1 => prop_oneof![Just(1.0f32), Just(-1.0f32)],
    ]
}

/// A unit direction from cos θ and φ.
fn direction() -> impl Strategy<Value = Vec3> {
    (cos_theta(), 0.0..std::f32::consts::TAU).prop_map(|(c, phi)| {
        let s = (1.0 - c * c).max(0.0).sqrt();
        Vec3::new(s * phi.cos(), s * phi.sin(), c)
    })
}

/// A sample coordinate in [0, 1), the corners included.
fn u01() -> impl Strategy<Value = f32> {
    prop_oneof![
        1 => Just(0.0f32),
        1 => Just(1.0 - f32::EPSILON / 2.0),
        6 => 0.0..1.0f32,
    ]
}

/// One query: an evaluated pair (wi, wo), and a sample at wi from (u1, u2).
#[derive(Clone, Debug)]
struct Query {
    wi: Vec3,
    wo: Vec3,
    u1: f32,
    u2: Vec2,
    importance: bool,
}

fn queries() -> impl Strategy<Value = Vec<Query>> {
    let q = (direction(), direction(), u01(), u01(), u01(), any::<bool>()).prop_map(
        |(wi, wo, u1, a, b, importance)| Query {
            wi,
            wo,
            u1,
            u2: Vec2::new(a, b),
            importance,
        },
    );
    proptest::collection::vec(q, QUERIES)
}

fn good(x: f32) -> bool {
    x.is_finite() && x >= 0.0
}

fn good_rgb(c: Vec3) -> bool {
    good(c.x) && good(c.y) && good(c.z)
}

/// How far (radians) a sampled direction may be moved to meet the identities: ten times the
/// f32 rounding of a rotated unit vector.
const WIGGLE: f32 = 1e-6;

/// `wo` and four directions WIGGLE away from it (along two tangents, both ways).
fn wiggled(wo: Vec3) -> Vec<Vec3> {
    let t = wo.any_orthonormal_vector();
    let b = wo.cross(t);
    let mut v = vec![wo];
    for d in [t, -t, b, -b] {
        v.push((wo + WIGGLE * d).normalize());
    }
    v
}

/// Whether `x` lies in the range of `values`, widened by TOL (and FLOOR) at both ends.
fn within(x: f64, values: &[f64]) -> bool {
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    x >= lo - TOL * lo.abs().max(FLOOR) && x <= hi + TOL * hi.abs().max(FLOOR)
}

/// |a − b| / max(|b|, FLOOR).
fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(FLOOR)
}

/// Every property of the module doc on one BSDF and its queries.
fn check(bsdf: &dyn Bsdf, queries: &[Query]) -> Result<(), TestCaseError> {
    let sp = ShadingPoint::default();
    for q in queries {
        let ctx = BsdfContext {
            mode: if q.importance {
                TransportMode::Importance
            } else {
                TransportMode::Radiance
            },
        };
        let (wi, wo) = (q.wi, q.wo);
        let f = bsdf.eval(&ctx, &sp, wi, wo);
        let p = bsdf.pdf(&ctx, &sp, wi, wo);
        prop_assert!(good_rgb(f), "eval(wi={wi}, wo={wo}) = {f}");
        prop_assert!(good(p), "pdf(wi={wi}, wo={wo}) = {p}");
        let (f2, p2) = bsdf.eval_pdf(&ctx, &sp, wi, wo);
        prop_assert!(
            f2.to_array().map(f32::to_bits) == f.to_array().map(f32::to_bits)
                && p2.to_bits() == p.to_bits(),
            "eval_pdf(wi={wi}, wo={wo}) = ({f2}, {p2}), eval and pdf give ({f}, {p})"
        );

        let Some(s) = bsdf.sample(&ctx, &sp, wi, q.u1, q.u2) else {
            continue;
        };
        let at = format!("sample(wi={wi}, u1={}, u2={})", q.u1, q.u2);
        prop_assert!(
            s.wo.is_finite() && (s.wo.length() - 1.0).abs() < 1e-3,
            "{at}: wo = {} is not a unit vector",
            s.wo
        );
        prop_assert!(good_rgb(s.weight), "{at}: weight {}", s.weight);
        prop_assert!(good(s.pdf), "{at}: pdf {}", s.pdf);
        if s.lobe.is_delta() || !(s.pdf > 0.0) {
            continue;
        }
        // The identities are checked at s.wo and, where that fails, at directions within
        // WIGGLE of it: a wrapper that rotates a direction (normalmap) rounds it by ~1e-7 rad,
        // and near a sharp lobe (α = 1e-4) that moves pdf and eval by percents.
        let dirs = wiggled(s.wo);
        let pdfs: Vec<f64> = dirs
            .iter()
            .map(|&d| f64::from(bsdf.pdf(&ctx, &sp, wi, d)))
            .collect();
        let ps = pdfs[0];
        prop_assert!(
            rel(f64::from(s.pdf), ps) <= TOL || within(f64::from(s.pdf), &pdfs),
            "{at}: wo={} lobe={:?} sample.pdf={} but pdf()={ps} (near wo: {pdfs:?})",
            s.wo,
            s.lobe,
            s.pdf
        );
        let expects: Vec<glam::DVec3> = dirs
            .iter()
            .zip(&pdfs)
            .map(|(&d, &p)| {
                let f = bsdf.eval(&ctx, &sp, wi, d).as_dvec3();
                if p > 0.0 {
                    f * f64::from(d.z.abs()) / p
                } else {
                    glam::DVec3::ZERO
                }
            })
            .collect();
        if ps > 0.0 {
            let expect = expects[0];
            for c in 0..3 {
                let near: Vec<f64> = expects.iter().map(|e| e[c]).collect();
                let w = f64::from(s.weight[c]);
                prop_assert!(
                    rel(w, expect[c]) <= TOL || within(w, &near),
                    "{at}: wo={} lobe={:?} weight={} but eval·|cos θo|/pdf = {expect} \
                     (eval={}, pdf()={ps}; channel {c} near wo: {near:?})",
                    s.wo,
                    s.lobe,
                    s.weight,
                    bsdf.eval(&ctx, &sp, wi, s.wo)
                );
            }
        }
    }
    Ok(())
}

/// Builds `spec` and checks it; a spec within the documented ranges must build, except
/// `roughdielectric` at η = 1, which must be refused.
fn run(spec: &Spec, queries: &[Query]) -> Result<(), TestCaseError> {
    match spec.build() {
        Ok(bsdf) => {
            prop_assert!(
                !index_matched_roughdielectric(spec),
                "roughdielectric with η = 1 was accepted"
            );
            check(&*bsdf, queries)
        }
        Err(e) if index_matched_roughdielectric(spec) => {
            prop_assert!(e.msg.contains("must differ"), "unexpected message: {e}");
            Ok(())
        }
        Err(e) => Err(TestCaseError::fail(format!(
            "{spec:?} failed to build: {e}"
        ))),
    }
}

/// Whether `spec` is (or nests) a `roughdielectric` with int_ior = ext_ior.
fn index_matched_roughdielectric(spec: &Spec) -> bool {
    let get = |n: &str| {
        spec.params.iter().find_map(|(k, p)| match p {
            Param::Float(x) if *k == n => Some(*x),
            _ => None,
        })
    };
    (spec.plugin == "roughdielectric" && get("int_ior") == get("ext_ior"))
        || spec.children.iter().any(index_matched_roughdielectric)
}

/// The registered names this file has a property test for (aliases included).
const TESTED: &[&str] = &[
    "diffuse",
    "lambert",
    "twosided",
    "conductor",
    "roughconductor",
    "phong",
    "blinn",
    "ward",
    "cooktorrance",
    "dielectric",
    "thindielectric",
    "roughdielectric",
    "null",
    "blendbsdf",
    "mask",
    "normalmap",
    "plastic",
    "roughplastic",
];

#[test]
fn every_registered_bsdf_has_a_property_test() {
    let missing: Vec<_> = luz_bsdfs::names()
        .into_iter()
        .filter(|n| !TESTED.contains(n))
        .collect();
    assert!(
        missing.is_empty(),
        "no property test for {missing:?}: add a strategy"
    );
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn diffuse_props(spec in diffuse(), q in queries()) { run(&spec, &q)?; }

    #[test]
    fn lambert_props(r in reflectance(), q in queries()) {
        run(&Spec::new("lambert").with("reflectance", r), &q)?;
    }

    #[test]
    fn twosided_props(spec in twosided(), q in queries()) { run(&spec, &q)?; }

    #[test]
    fn conductor_props(spec in conductor(), q in queries()) { run(&spec, &q)?; }

    #[test]
    fn roughconductor_props(spec in roughconductor(), q in queries()) { run(&spec, &q)?; }

    #[test]
    fn phong_props(spec in lobe_model("phong"), q in queries()) { run(&spec, &q)?; }

    #[test]
    fn blinn_props(spec in blinn(), q in queries()) { run(&spec, &q)?; }

    #[test]
    fn ward_props(spec in ward(), q in queries()) { run(&spec, &q)?; }

    #[test]
    fn cooktorrance_props(spec in cooktorrance(), q in queries()) { run(&spec, &q)?; }

    #[test]
    fn dielectric_props(spec in smooth_dielectric("dielectric"), q in queries()) {
        run(&spec, &q)?;
    }

    #[test]
    fn thindielectric_props(spec in smooth_dielectric("thindielectric"), q in queries()) {
        run(&spec, &q)?;
    }

    #[test]
    fn roughdielectric_props(spec in roughdielectric(), q in queries()) { run(&spec, &q)?; }

    #[test]
    fn null_props(q in queries()) { run(&Spec::new("null"), &q)?; }

    #[test]
    fn blendbsdf_props(spec in blendbsdf(), q in queries()) { run(&spec, &q)?; }

    #[test]
    fn mask_props(spec in mask(), q in queries()) { run(&spec, &q)?; }

    #[test]
    fn normalmap_props(spec in normalmap(), q in queries()) { run(&spec, &q)?; }

    #[test]
    fn plastic_props(spec in plastic(), q in queries()) { run(&spec, &q)?; }
}

proptest! {
    // Building a roughplastic integrates its tables; fewer cases keep the test to seconds.
    #![proptest_config(Config { cases: CASES / 4, ..config() })]

    #[test]
    fn roughplastic_props(spec in roughplastic(), q in queries()) { run(&spec, &q)?; }
}
