//! `normalmap`: perturbs the shading frame of a nested BSDF by a tangent-space normal map
//! (Mitsuba 3's `normalmap`).
//!
//! | parameter                | type         | default  | meaning                                        |
//! |--------------------------|--------------|----------|------------------------------------------------|
//! | `normalmap`              | texture      | required | colour c of each texel encodes the normal n = 2c − 1 in the shading frame |
//! | `flip_invalid_normals`   | boolean      | true     | mirror n's tangential part when it faces away from `wi` |
//! | `use_shadowing_function` | boolean      | true     | attenuate by the bump-terminator shadowing term |
//! | (nested)                 | one `<bsdf>` | required | the model that sees the perturbed frame        |
//!
//! The texture is used as it is: an 8-bit PNG is sRGB-decoded before 2c − 1 unless the bitmap
//! says `<boolean name="raw" value="true"/>`, exactly as in Mitsuba 3 (whose documentation asks
//! for `raw` on normal maps); EXR normal maps are linear either way.
//!
//! Semantics of Mitsuba 3.9.1 (checked with its `eval`, `pdf`, `sample`, scalar_rgb):
//! 1. n = 2·c(uv) − 1 in the shading frame (x = s along ∂p/∂u made orthogonal to the normal,
//!    y = t = n × s, z = the shading normal; luz's `SurfaceInteraction` frame is built the same
//!    way, which Mitsuba's `sh_frame` is on rectangles and spheres); with
//!    `flip_invalid_normals`, if cos θi·(wi·n) ≤ 0 then n ← (−nₓ, −n_y, n_z) (Schüssler et al.
//!    2017, "Microfacet-based Normal Mapping for Robust Monte Carlo Path Tracing"); then n is
//!    normalized.
//! 2. The perturbed frame: n, s′ = normalize(x̂ − n·nₓ) (Gram–Schmidt of the shading s),
//!    t′ = n × s′. wi′, wo′ are wi, wo in it. A degenerate n (zero, or along x̂) gives nothing.
//! 3. Directions whose side flips (cos θo·cos θo′ ≤ 0) give f = pdf = 0 and no sample.
//! 4. With `use_shadowing_function`, the value is scaled by G = 2 / (1 + √(1 + α²·tan²θo)),
//!    α² = min(tan²θₙ / 8, 1), θo and θₙ measured from the unperturbed normal (Conty Estevez,
//!    Lecocq & Stein 2019, "A Microfacet-Based Shadowing Function to Solve the Bump Terminator
//!    Problem", Ray Tracing Gems, ch. 12).
//!
//! The cosine: Mitsuba's `eval` includes the cosine, and the nested model's is taken in the
//! perturbed frame: eval_M = f_N(wi′, wo′)·|cos θo′|·G. luz's `eval` excludes the cosine and
//! the integrator multiplies by |cos θo| in the unperturbed shading frame, so the same image
//! needs f = eval_M / |cos θo|:
//!
//!   f(wi, wo) = f_N(wi′, wo′) · |cos θo′| / |cos θo| · G.
//!
//! The pdf is a solid-angle density and rotations keep solid angle: pdf = p_N(wi′, wo′). Hence
//! weight = f·|cos θo|/pdf = W_N·G (the nested weight times G), as Mitsuba's `sample`. Near the
//! horizon f grows like 1/|cos θo| but f·|cos θo| stays bounded (and G → 0 as cos θo → 0 when
//! the map is tilted). The albedo is at most the nested one at wi′ (G ≤ 1, and the directions
//! kept are a subset), so a conserving model stays conserving; reciprocity is not kept (the
//! ratio of cosines, G(wo) and the flip depend on the direction's role).
//!
//! ```xml
//! <bsdf type="normalmap">
//!     <texture name="normalmap" type="bitmap">
//!         <boolean name="raw" value="true"/>
//!         <string name="filename" value="normalmap.png"/>
//!     </texture>
//!     <bsdf type="roughplastic"/>
//! </bsdf>
//! ```

use glam::{Vec2, Vec3};
use luz_core::Rgb;
use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, BsdfSample, ShadingPoint};
use luz_core::geometry::Frame;
use luz_core::props::{Error, Props, Result};
use luz_core::texture::Texture;
use std::cell::Cell;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

pub struct NormalMap {
    /// This model's own number among all normal maps made (never 0), in the key of [`LAST_FRAME`].
    id: u64,
    normals: Arc<dyn Texture>,
    nested: Arc<dyn Bsdf>,
    /// The nested model's flags, computed once (O(1) `flags()` through chains of wrappers).
    flags: BsdfFlags,
    flip_invalid_normals: bool,
    use_shadowing_function: bool,
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Bsdf>> {
    let Some(normals) = props.texture_opt("normalmap")? else {
        return Err(Error::at(
            &props.pos,
            format!(
                "{} needs the texture 'normalmap' (tangent-space normals encoded as (n + 1)/2)",
                props.element()
            ),
        ));
    };
    let flip_invalid_normals = props.bool("flip_invalid_normals", true)?;
    let use_shadowing_function = props.bool("use_shadowing_function", true)?;
    let mut children = props.bsdfs();
    if children.len() != 1 {
        return Err(Error::at(
            &props.pos,
            format!(
                "{} needs exactly one nested BSDF, found {}",
                props.element(),
                children.len()
            ),
        ));
    }
    let nested = children.pop().expect("one").2;
    Ok(Arc::new(NormalMap::new(
        normals,
        nested,
        flip_invalid_normals,
        use_shadowing_function,
    )))
}

/// The numbers of [`NormalMap::id`].
static NEXT_ID: AtomicU64 = AtomicU64::new(1);

/// The perturbed frame at a point for one wi, with what every query takes from it.
#[derive(Clone, Copy)]
struct Perturbed {
    frame: Frame,
    /// wi in the perturbed frame.
    wi: Vec3,
    /// α² of the shadowing term, min(tan²θₙ / 8, 1); 0 without `use_shadowing_function`.
    a2: f32,
}

/// The last [`Perturbed`] built on a thread, and what it was built from: the model's id and
/// the bits of uv and wi.
struct LastFrame {
    key: Cell<(u64, [u32; 5])>,
    value: Cell<Option<Perturbed>>,
}

thread_local! {
    /// `direct` with several light or BSDF samples per hit asks for `eval_pdf` once per light
    /// sample and then for `sample` once per BSDF sample at one point with one wi, so all but
    /// the first call find the frame here instead of another bitmap lookup and Gram–Schmidt
    /// (~320 instructions); `path`, `volpath` and `direct` with one sample of each ask once
    /// (`eval_pdf_sample`, which builds the frame without this memo). The key is everything
    /// the frame depends on, so a hit is the value that building it again would give, bit
    /// for bit.
    static LAST_FRAME: LastFrame = const {
        LastFrame {
            key: Cell::new((0, [0; 5])),
            value: Cell::new(None),
        }
    };
}

/// tan²θ of a unit vector (∞ on the horizon).
fn tan2(v: Vec3) -> f32 {
    let c2 = v.z * v.z;
    if c2 > 0.0 {
        (1.0 - c2).max(0.0) / c2
    } else {
        f32::INFINITY
    }
}

impl NormalMap {
    pub fn new(
        normals: Arc<dyn Texture>,
        nested: Arc<dyn Bsdf>,
        flip_invalid_normals: bool,
        use_shadowing_function: bool,
    ) -> Self {
        let flags = nested.flags();
        NormalMap {
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            normals,
            nested,
            flags,
            flip_invalid_normals,
            use_shadowing_function,
        }
    }

    /// The perturbed frame in shading-frame coordinates (steps 1–2 of the module
    /// documentation); `None` for a degenerate normal. Built once per point and wi on each
    /// thread ([`LAST_FRAME`]): this check inlined, the building out of line.
    #[inline(always)]
    fn perturbed(&self, sp: &ShadingPoint, wi: Vec3) -> Option<Perturbed> {
        let key = (self.id, [sp.uv.x, sp.uv.y, wi.x, wi.y, wi.z].map(f32::to_bits));
        LAST_FRAME.with(|last| {
            if last.key.get() == key {
                return last.value.get();
            }
            let p = self.build(sp, wi);
            last.key.set(key);
            last.value.set(p);
            p
        })
    }

    /// [`Self::perturbed`] computed, out of line (for the memo's callers).
    #[inline(never)]
    fn build(&self, sp: &ShadingPoint, wi: Vec3) -> Option<Perturbed> {
        self.frame_at(sp, wi)
    }

    /// [`Self::build`]'s body, inlined into `eval_pdf_sample` (the one call per vertex of
    /// `path`): out of line, the frame came back through memory and was reloaded.
    #[inline(always)]
    fn frame_at(&self, sp: &ShadingPoint, wi: Vec3) -> Option<Perturbed> {
        let mut n = 2.0 * self.normals.eval(sp.uv) - Vec3::ONE;
        if self.flip_invalid_normals && wi.z * wi.dot(n) <= 0.0 {
            n = Vec3::new(-n.x, -n.y, n.z);
        }
        let len2 = n.length_squared();
        if !(len2 > 0.0 && len2.is_finite()) {
            return None;
        }
        let n = n / len2.sqrt();
        let s = Vec3::X - n * n.x;
        let ls2 = s.length_squared();
        if !(ls2 > 0.0) {
            return None;
        }
        let s = s / ls2.sqrt();
        let frame = Frame {
            s,
            t: n.cross(s),
            n,
        };
        Some(Perturbed {
            frame,
            wi: frame.to_local(wi),
            a2: if self.use_shadowing_function {
                (0.125 * tan2(n)).min(1.0)
            } else {
                0.0
            },
        })
    }
}

/// The shadowing term G for the perturbed normal's α² (see [`Perturbed::a2`]) and `wo` in the
/// shading frame.
fn shadowing(a2: f32, wo: Vec3) -> f32 {
    if !(a2 > 0.0) {
        return 1.0;
    }
    2.0 / (1.0 + (1.0 + a2 * tan2(wo)).sqrt())
}

impl Bsdf for NormalMap {
    fn flags(&self) -> BsdfFlags {
        self.flags
    }

    fn eval(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> Rgb {
        let Some(p) = self.perturbed(sp, wi) else {
            return Rgb::ZERO;
        };
        let wo_p = p.frame.to_local(wo);
        if !(wo.z * wo_p.z > 0.0) {
            return Rgb::ZERO;
        }
        p.value(wo, wo_p, self.nested.eval(ctx, sp, p.wi, wo_p))
    }

    fn pdf(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> f32 {
        let Some(p) = self.perturbed(sp, wi) else {
            return 0.0;
        };
        let wo_p = p.frame.to_local(wo);
        if !(wo.z * wo_p.z > 0.0) {
            return 0.0;
        }
        self.nested.pdf(ctx, sp, p.wi, wo_p)
    }

    /// `(eval, pdf)` with one normal-map lookup and frame, and the nested model's own
    /// `eval_pdf`: the bits of [`Bsdf::eval`] and [`Bsdf::pdf`].
    fn eval_pdf(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        let Some(p) = self.perturbed(sp, wi) else {
            return (Rgb::ZERO, 0.0);
        };
        let wo_p = p.frame.to_local(wo);
        if !(wo.z * wo_p.z > 0.0) {
            return (Rgb::ZERO, 0.0);
        }
        let (f, pdf) = self.nested.eval_pdf(ctx, sp, p.wi, wo_p);
        (p.value(wo, wo_p, f), pdf)
    }

    fn sample(
        &self,
        ctx: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> Option<BsdfSample> {
        let p = self.perturbed(sp, wi)?;
        p.sample(self.nested.sample(ctx, sp, p.wi, u1, u2)?)
    }

    /// Both through one perturbed frame, built here (not remembered: nothing asks again) and
    /// the nested model's own `eval_pdf_sample`.
    fn eval_pdf_sample(
        &self,
        ctx: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        wo: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> ((Rgb, f32), Option<BsdfSample>) {
        let Some(p) = self.frame_at(sp, wi) else {
            return ((Rgb::ZERO, 0.0), None);
        };
        let wo_p = p.frame.to_local(wo);
        let (value, s) = if wo.z * wo_p.z > 0.0 {
            let ((f, pdf), s) = self.nested.eval_pdf_sample(ctx, sp, p.wi, wo_p, u1, u2);
            ((p.value(wo, wo_p, f), pdf), s)
        } else {
            // A direction whose side flips has value and pdf 0: the nested model only samples.
            ((Rgb::ZERO, 0.0), self.nested.sample(ctx, sp, p.wi, u1, u2))
        };
        (value, s.and_then(|s| p.sample(s)))
    }
}

impl Perturbed {
    /// The value for `wo` (`wo_p` in this frame) from the nested model's `f` (module
    /// documentation): f·|cos θo′|/|cos θo|·G.
    #[inline(always)]
    fn value(&self, wo: Vec3, wo_p: Vec3, f: Rgb) -> Rgb {
        if f == Rgb::ZERO {
            return f;
        }
        let v = f * (wo_p.z.abs() / wo.z.abs() * shadowing(self.a2, wo));
        if v.is_finite() { v } else { Rgb::ZERO }
    }

    /// A nested model's sample in this frame turned into the shading frame's.
    #[inline(always)]
    fn sample(&self, s: BsdfSample) -> Option<BsdfSample> {
        let wo = self.frame.to_world(s.wo).normalize_or_zero();
        if !(s.wo.z * wo.z > 0.0) {
            return None;
        }
        let weight = s.weight * shadowing(self.a2, wo);
        Some(BsdfSample { wo, weight, ..s })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::phong::testkit::{build, diffuse};
    use luz_core::props::Value;
    use luz_core::texture::ConstantTexture;


    /// A constant normal map encoding the unit normal `n`.
    fn encoded(n: Vec3) -> Value {
        Value::Rgb((n.normalize() + Vec3::ONE) * 0.5)
    }

    fn mapped(n: Vec3, nested: Arc<dyn Bsdf>, extra: Vec<(&str, Value)>) -> Arc<dyn Bsdf> {
        let mut params = vec![("normalmap", encoded(n))];
        params.extend(extra);
        build("normalmap", params, vec![nested]).unwrap()
    }

    const CTX: BsdfContext = BsdfContext {
        mode: luz_core::bsdf::TransportMode::Radiance,
    };
    const TILT: Vec3 = Vec3::new(0.3, -0.5, 0.8);

    fn rel(a: f32, b: f32) -> f32 {
        (a - b).abs() / b.abs().max(1e-12)
    }

    fn n(x: f32, y: f32, z: f32) -> Vec3 {
        Vec3::new(x, y, z).normalize()
    }

    #[test]
    fn diffuse_under_a_tilted_map_equals_mitsuba() {
        // Mitsuba 3.9.1 scalar_rgb, normalmap (raw bitmap of (n + 1)/2, n ∝ (0.3, −0.5, 0.8))
        // over diffuse 0.7. eval includes Mitsuba's cosine, so luz's eval·cos θo is compared.
        // (wi, wo, eval, pdf, eval without shadowing, eval without flipping)
        let cases = [
            (
                n(0.3, -0.2, 0.9),
                n(-0.4, 0.1, 0.6),
                0.095_102_85,
                0.136_918_1,
                0.095_842_67,
                0.095_102_85,
            ),
            (n(0.1, 0.7, 0.3), n(0.5, -0.6, 0.2), 0.0, 0.0, 0.0, 0.0),
            (
                n(-0.6, 0.5, 0.3),
                n(0.2, 0.2, 0.9),
                0.181_027,
                0.259_033_4,
                0.181_323_3,
                0.0,
            ),
            (
                n(0.9, 0.1, 0.05),
                n(0.6, -0.7, 0.03),
                0.030_098_74,
                0.193_111_2,
                0.135_177_9,
                0.030_098_74,
            ),
        ];
        let b = mapped(TILT, diffuse(0.7), vec![]);
        let no_shadow = mapped(
            TILT,
            diffuse(0.7),
            vec![("use_shadowing_function", Value::Bool(false))],
        );
        let no_flip = mapped(
            TILT,
            diffuse(0.7),
            vec![("flip_invalid_normals", Value::Bool(false))],
        );
        let sp = ShadingPoint::default();
        let close = |a: f32, b: f32| (a - b).abs() <= 2e-4 * b.abs() + 1e-7;
        for (wi, wo, e, p, e_ns, e_nf) in cases {
            let f = b.eval(&CTX, &sp, wi, wo).x * wo.z;
            assert!(close(f, e), "eval {f} vs {e} at {wi} {wo}");
            let pdf = b.pdf(&CTX, &sp, wi, wo);
            assert!(close(pdf, p), "pdf {pdf} vs {p}");
            let f = no_shadow.eval(&CTX, &sp, wi, wo).x * wo.z;
            assert!(close(f, e_ns), "no shadowing {f} vs {e_ns}");
            let f = no_flip.eval(&CTX, &sp, wi, wo).x * wo.z;
            assert!(close(f, e_nf), "no flip {f} vs {e_nf}");
        }
        // Sample, u1 = 0.5, u2 = (0.3, 0.6), first wi: Mitsuba's wo = (−0.0744279, −0.392459,
        // 0.916753), pdf 0.2917358, weight 0.697807 (= 0.7·G).
        let wi = n(0.3, -0.2, 0.9);
        let s = b.sample(&CTX, &sp, wi, 0.5, Vec2::new(0.3, 0.6)).unwrap();
        assert!((s.wo - Vec3::new(-0.074_427_9, -0.392_459, 0.916_753)).length() < 1e-4);
        assert!(rel(s.pdf, 0.291_735_8) < 1e-3);
        assert!(rel(s.weight.x, 0.697_807) < 1e-3);
    }

    #[test]
    fn anisotropic_model_sees_the_tangent_mitsuba_uses() {
        // An anisotropic nested model pins the perturbed tangent s′ (Gram–Schmidt of the
        // shading frame's x). Mitsuba 3.9.1: normalmap(n ∝ (0.3, −0.5, 0.8)) over
        // roughconductor ggx α_u 0.05, α_v 0.4 (material none): eval (with cosine) and pdf.
        let rc = build(
            "roughconductor",
            vec![
                ("alpha_u", Value::Float(0.05)),
                ("alpha_v", Value::Float(0.4)),
                ("distribution", Value::Str("ggx".into())),
            ],
            vec![],
        )
        .unwrap();
        let b = mapped(TILT, rc, vec![]);
        let sp = ShadingPoint::default();
        let cases = [
            (
                n(0.3, -0.2, 0.9),
                n(-0.4, 0.1, 0.6),
                0.000_984_351_5,
                0.001_055_326,
            ),
            (
                n(0.2, 0.3, 0.9),
                n(-0.1, -0.8, 0.5),
                0.010_286_38,
                0.010_833_76,
            ),
            (
                n(0.6, 0.1, 0.6),
                n(-0.3, -0.5, 0.7),
                0.728_115_4,
                0.736_824_1,
            ),
        ];
        for (wi, wo, e, p) in cases {
            let f = b.eval(&CTX, &sp, wi, wo).x * wo.z;
            assert!(rel(f, e) < 2e-3, "eval {f} vs {e}");
            let pdf = b.pdf(&CTX, &sp, wi, wo);
            assert!(rel(pdf, p) < 2e-3, "pdf {pdf} vs {p}");
        }
        // The same map with x and y of the normal swapped is a different surface: the model
        // is not rotationally symmetric, so a wrong tangent would show here.
        let swapped = mapped(
            Vec3::new(-0.5, 0.3, 0.8),
            build(
                "roughconductor",
                vec![
                    ("alpha_u", Value::Float(0.05)),
                    ("alpha_v", Value::Float(0.4)),
                    ("distribution", Value::Str("ggx".into())),
                ],
                vec![],
            )
            .unwrap(),
            vec![],
        );
        let (wi, wo, e, _) = cases[2];
        let f = swapped.eval(&CTX, &sp, wi, wo).x * wo.z;
        assert!(rel(f, e) > 0.1, "{f} vs {e}");
    }

    #[test]
    fn a_flat_map_changes_nothing() {
        // n = (0, 0, 1): the perturbed frame is the shading frame and G = 1.
        let d = diffuse(0.6);
        let b = mapped(Vec3::Z, d.clone(), vec![]);
        let sp = ShadingPoint::default();
        let mut rng = luz_core::rng::Sampler::new(5, 2);
        for _ in 0..200 {
            let wi = luz_core::sampling::square_to_cosine_hemisphere(rng.next_2d());
            let wo = luz_core::sampling::square_to_cosine_hemisphere(rng.next_2d());
            if wi.z <= 0.0 || wo.z <= 0.0 {
                continue;
            }
            assert!(
                (b.eval(&CTX, &sp, wi, wo) - d.eval(&CTX, &sp, wi, wo))
                    .abs()
                    .max_element()
                    < 1e-6
            );
            assert!((b.pdf(&CTX, &sp, wi, wo) - d.pdf(&CTX, &sp, wi, wo)).abs() < 1e-5);
        }
    }

    #[test]
    fn the_remembered_frame_is_the_one_built_for_each_model_point_and_wi() {
        // Two models queried in turn at the same point and wi, and one model at two points:
        // every answer has the bits of a model asked for the first time (its own thread).
        let (a, b) = (TILT, n(-0.6, 0.1, 0.7));
        let fresh = |normal: Vec3, wi: Vec3, wo: Vec3| {
            let m = mapped(normal, diffuse(0.7), vec![]);
            (m.eval(&CTX, &ShadingPoint::default(), wi, wo), m.pdf(&CTX, &ShadingPoint::default(), wi, wo))
        };
        let (ma, mb) = (mapped(a, diffuse(0.7), vec![]), mapped(b, diffuse(0.7), vec![]));
        let sp = ShadingPoint::default();
        let (wi, wo) = (n(0.3, -0.2, 0.9), n(-0.4, 0.1, 0.6));
        for _ in 0..3 {
            for (m, normal) in [(&ma, a), (&mb, b)] {
                assert_eq!(m.eval_pdf(&CTX, &sp, wi, wo), fresh(normal, wi, wo));
            }
        }
        // The same model, the same uv, another wi: its frame may flip, so it is built again.
        let wi2 = n(-0.6, 0.5, 0.3);
        for w in [wi, wi2, wi] {
            let got = (ma.eval(&CTX, &sp, w, wo), ma.pdf(&CTX, &sp, w, wo));
            assert_eq!(got, fresh(a, w, wo));
        }
        // A map that varies with uv (a for u < ½, b beyond): two points, one wi.
        struct Halves(Vec3, Vec3);
        impl Texture for Halves {
            fn eval(&self, uv: Vec2) -> Rgb {
                (if uv.x < 0.5 { self.0 } else { self.1 } + Vec3::ONE) * 0.5
            }
            fn eval_1(&self, uv: Vec2) -> f32 {
                self.eval(uv).x
            }
            fn mean(&self) -> Rgb {
                Rgb::splat(0.5)
            }
            fn max(&self) -> f32 {
                1.0
            }
        }
        let m = NormalMap::new(Arc::new(Halves(a, b)), diffuse(0.7), true, true);
        let at = |u: f32| ShadingPoint {
            uv: Vec2::new(u, 0.25),
        };
        let (e0, e1) = (m.eval(&CTX, &at(0.25), wi, wo), m.eval(&CTX, &at(0.75), wi, wo));
        assert_ne!(e0, e1);
        assert_eq!(m.eval(&CTX, &at(0.25), wi, wo), e0);
        assert_eq!(m.eval(&CTX, &at(0.75), wi, wo), e1);
    }

    #[test]
    fn cosine_conversion_and_sample_weights_agree() {
        // eval·|cos θo| is the nested value·cos θo′·G; sample weights are eval·|cos θo|/pdf.
        let b = NormalMap::new(
            Arc::new(ConstantTexture((n(0.5, 0.2, 0.6) + Vec3::ONE) * 0.5)),
            diffuse(0.9),
            true,
            true,
        );
        let sp = ShadingPoint::default();
        let mut rng = luz_core::rng::Sampler::new(11, 4);
        let mut checked = 0;
        for _ in 0..2000 {
            let wi = luz_core::sampling::square_to_cosine_hemisphere(rng.next_2d());
            if !(wi.z > 1e-3) {
                continue;
            }
            let Some(s) = b.sample(&CTX, &sp, wi, rng.next_1d(), rng.next_2d()) else {
                continue;
            };
            let f = b.eval(&CTX, &sp, wi, s.wo);
            let p = b.pdf(&CTX, &sp, wi, s.wo);
            assert!(rel(p, s.pdf) < 1e-3, "{p} {}", s.pdf);
            let w = f * s.wo.z.abs() / p;
            assert!(rel(s.weight.x, w.x) < 2e-3, "{} {}", s.weight, w);
            assert!(s.weight.x <= 0.9 + 1e-6);
            checked += 1;
        }
        assert!(checked > 1000, "{checked}");
    }

    #[test]
    fn grazing_and_degenerate_normals_give_finite_values() {
        let sp = ShadingPoint::default();
        for normal in [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, -1.0),
            Vec3::new(0.999, 0.0, 1e-4),
            n(0.2, 0.9, 0.01),
        ] {
            let b = NormalMap::new(
                Arc::new(ConstantTexture((normal + Vec3::ONE) * 0.5)),
                diffuse(0.8),
                true,
                true,
            );
            for wi in [
                Vec3::Z,
                n(1.0, 0.0, 1e-7),
                n(0.3, 0.4, 0.5),
                n(0.3, 0.4, -0.5),
            ] {
                for wo in [
                    Vec3::Z,
                    n(-1.0, 0.0, 1e-7),
                    n(0.0, 1.0, 1e-6),
                    n(0.3, -0.4, 0.5),
                ] {
                    let f = b.eval(&CTX, &sp, wi, wo);
                    let p = b.pdf(&CTX, &sp, wi, wo);
                    assert!(
                        f.is_finite() && f.min_element() >= 0.0,
                        "{normal} {wi} {wo} {f}"
                    );
                    assert!(p.is_finite() && p >= 0.0);
                    // The value the integrator uses, f·|cos θo|, stays below ρ/π·(1/cos…) bounds:
                    // at most the nested value with cosine 0.8/π.
                    assert!((f * wo.z.abs()).max_element() <= 0.8 * luz_core::INV_PI + 1e-6);
                }
                for k in 0..16 {
                    let u = Vec2::new((k % 4) as f32 / 4.0 + 0.1, (k / 4) as f32 / 4.0 + 0.1);
                    if let Some(s) = b.sample(&CTX, &sp, wi, 0.5, u) {
                        assert!(s.weight.is_finite() && s.pdf > 0.0 && s.wo.is_finite());
                        assert!(s.wo.z * wi.z > 0.0);
                    }
                }
            }
        }
        // Mitsuba gives 0 for a zero normal and for one along x (a degenerate tangent).
        for normal in [Vec3::ZERO, Vec3::X] {
            let b = NormalMap::new(
                Arc::new(ConstantTexture((normal + Vec3::ONE) * 0.5)),
                diffuse(0.8),
                true,
                true,
            );
            let (wi, wo) = (n(0.3, -0.2, 0.9), n(-0.4, 0.1, 0.6));
            assert_eq!(b.eval(&CTX, &sp, wi, wo), Rgb::ZERO);
            assert!(b.sample(&CTX, &sp, wi, 0.3, Vec2::new(0.2, 0.4)).is_none());
        }
    }

    #[test]
    fn parameters_are_checked() {
        let e = build("normalmap", vec![], vec![diffuse(0.5)])
            .err()
            .expect("no map");
        assert!(e.to_string().contains("normalmap"), "{e}");
        let e = build("normalmap", vec![("normalmap", encoded(Vec3::Z))], vec![])
            .err()
            .expect("no model");
        assert!(e.to_string().contains("exactly one nested"), "{e}");
        let e = build(
            "normalmap",
            vec![
                ("normalmap", encoded(Vec3::Z)),
                ("scale", Value::Float(2.0)),
            ],
            vec![diffuse(0.5)],
        )
        .err()
        .expect("unknown parameter");
        assert!(e.to_string().contains("scale"), "{e}");
        let b = build(
            "normalmap",
            vec![("normalmap", encoded(Vec3::Z))],
            vec![diffuse(0.5)],
        )
        .unwrap();
        assert_eq!(b.flags(), BsdfFlags::DIFFUSE_REFLECTION);
    }
}
