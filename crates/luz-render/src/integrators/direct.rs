//! `direct`: direct illumination only, with `emitter_samples` light samples and `bsdf_samples`
//! BSDF samples per hit combined by the power heuristic (Mitsuba 3's `direct`).
//!
//! | parameter         | type    | default | meaning                                       |
//! |-------------------|---------|---------|-----------------------------------------------|
//! | `shading_samples` | integer | 1       | sets both counts below unless they are given  |
//! | `emitter_samples` | integer | shading_samples | light samples per hit                 |
//! | `bsdf_samples`    | integer | shading_samples | BSDF samples per hit                  |
//! | `hide_emitters`   | boolean | false   | directly visible emitters render black        |

use crate::integrator::{Counters, Integrator};
use luz_core::bsdf::{BsdfContext, BsdfSample};
use luz_core::emitter::{EmitterHit, EmitterSample};
use luz_core::interaction::SurfaceInteraction;
use luz_core::geometry::Ray;
use luz_core::props::{Props, Result};
use luz_core::rng::Sampler;
use luz_core::scene::Scene;
use luz_core::Rgb;

pub struct DirectIntegrator {
    emitter_samples: u32,
    bsdf_samples: u32,
    hide_emitters: bool,
}

pub fn create(props: &mut Props) -> Result<Box<dyn Integrator>> {
    let shading = props.count("shading_samples", 1)?;
    let emitter_samples = props.count("emitter_samples", shading)?;
    let bsdf_samples = props.count("bsdf_samples", shading)?;
    if emitter_samples == 0 && bsdf_samples == 0 {
        return Err(props.error("shading_samples", "at least one emitter or BSDF sample is needed"));
    }
    let hide_emitters = props.bool("hide_emitters", false)?;
    Ok(Box::new(DirectIntegrator { emitter_samples, bsdf_samples, hide_emitters }))
}

/// Power heuristic over sample counts: (nₐpₐ)² / ((nₐpₐ)² + (n_b p_b)²).
fn mis(na_pa: f32, nb_pb: f32) -> f32 {
    luz_core::sampling::power_heuristic(na_pa, nb_pb)
}

impl DirectIntegrator {
    /// Light sample `es`'s share of the estimate, given the BSDF's value `f` and density
    /// `bsdf_pdf` at its direction (`ne_eff`, `nb_eff`: the sample counts MIS weighs with).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn emitter_term(
        &self,
        scene: &Scene,
        si: &SurfaceInteraction,
        es: &EmitterSample,
        (f, bsdf_pdf): (Rgb, f32),
        (ne_eff, nb_eff): (f32, f32),
        counters: &mut Counters,
    ) -> Rgb {
        if f == Rgb::ZERO {
            return Rgb::ZERO;
        }
        counters.rays += 1;
        if !scene.unoccluded(&si.ref_point(), es) {
            return Rgb::ZERO;
        }
        let w = if es.delta { 1.0 } else { mis(ne_eff * es.pdf, nb_eff * bsdf_pdf) };
        f * si.abs_cos(es.d) * es.weight * w / self.emitter_samples as f32
    }

    /// BSDF sample `bs`'s share of the estimate: the emission its ray finds, weighed against
    /// light sampling; `None` when it finds none.
    #[inline(always)]
    fn bsdf_term(
        &self,
        scene: &Scene,
        si: &SurfaceInteraction,
        bs: &BsdfSample,
        (ne_eff, nb_eff): (f32, f32),
        counters: &mut Counters,
    ) -> Option<Rgb> {
        let r = si.ref_point();
        let next = si.spawn_ray(bs.wo);
        counters.rays += 1;
        let (le, pdf_em) = match scene.intersect(&next) {
            Some(h2) => {
                let s2 = scene.interaction(&next, &h2);
                let le = s2.emitted();
                if le == Rgb::ZERO {
                    return None;
                }
                let e = scene.instances[s2.instance as usize].emitter.expect("emitter present");
                let eh = EmitterHit { d: next.d, dist: h2.t, p: s2.p, n: s2.ng };
                (le, scene.emitter_pdf(e, &r, &eh))
            }
            None => scene.environment(&r, next.d),
        };
        let w = if bs.lobe.is_delta() { 1.0 } else { mis(nb_eff * bs.pdf, ne_eff * pdf_em) };
        Some(bs.weight * le * w / self.bsdf_samples as f32)
    }
}

impl Integrator for DirectIntegrator {
    fn li(&self, scene: &Scene, ray: Ray, sampler: &mut Sampler, counters: &mut Counters) -> (Rgb, f32) {
        counters.rays += 1;
        let ctx = BsdfContext::default();
        let Some(hit) = scene.intersect(&ray) else {
            let le = if self.hide_emitters {
                Rgb::ZERO
            } else {
                scene.environment_radiance(ray.d)
            };
            return (le, if scene.has_environment() { 1.0 } else { 0.0 });
        };
        let si = scene.interaction(&ray, &hit);
        let mut l = if self.hide_emitters { Rgb::ZERO } else { si.emitted() };
        let r = si.ref_point();
        let (ne, nb) = (self.emitter_samples as f32, self.bsdf_samples as f32);
        let smooth = si.bsdf.flags().has_smooth();
        // With no density to weigh against, each strategy takes the whole estimate.
        let counts = (if smooth { ne } else { 0.0 }, nb);

        if smooth && self.emitter_samples == 1 && self.bsdf_samples == 1 {
            // One sample of each (the default): the sampler's order is u_em, u1, u2 as in the
            // loops below (the shadow ray draws none), so one BSDF call answers the light
            // sample's value and density and the BSDF sample.
            let (u_em, u1, u2) = sampler.next_2d_1d_2d();
            let bs = match scene.sample_emitter(&r, u_em) {
                Some(es) => {
                    let (value, bs) = si.bsdf_eval_pdf_sample_local(&ctx, es.d, u1, u2);
                    l += self.emitter_term(scene, &si, &es, value, counts, counters);
                    bs
                }
                None => si.bsdf_sample_local(&ctx, u1, u2),
            };
            if let Some(bs) = bs.and_then(|bs| si.sample_to_world(bs))
                && let Some(c) = self.bsdf_term(scene, &si, &bs, counts, counters)
            {
                l += c;
            }
            return (l, 1.0);
        }

        if smooth {
            for i in 0..self.emitter_samples {
                // A stop (Ctrl-C, the time budget) ends even a sample of many light samples
                // (the renderer discards the pass); checked every 64 light samples.
                if i % 64 == 63 && counters.stopped() {
                    return (Rgb::ZERO, 0.0);
                }
                let Some(es) = scene.sample_emitter(&r, sampler.next_2d()) else { continue };
                l += self.emitter_term(scene, &si, &es, si.bsdf_eval_pdf(&ctx, es.d), counts, counters);
            }
        }

        for i in 0..self.bsdf_samples {
            if i % 64 == 63 && counters.stopped() {
                return (Rgb::ZERO, 0.0);
            }
            let u1 = sampler.next_1d();
            let Some(bs) = si.bsdf_sample(&ctx, u1, sampler.next_2d()) else { continue };
            if let Some(c) = self.bsdf_term(scene, &si, &bs, counts, counters) {
                l += c;
            }
        }
        (l, 1.0)
    }
}
