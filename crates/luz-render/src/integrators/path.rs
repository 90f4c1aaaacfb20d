//! `path`: unidirectional path tracing with next-event estimation, combined with BSDF sampling
//! by multiple importance sampling (power heuristic; Veach 1997 §9.2), as Mitsuba 3's `path`.
//!
//! | parameter       | type    | default | meaning                                                   |
//! |-----------------|---------|---------|-----------------------------------------------------------|
//! | `max_depth`     | integer | −1      | longest path in segments; −1 unbounded (at most 2²⁰, `MAX_PATH_SEGMENTS`), 1 = emitters seen directly only |
//! | `rr_depth`      | integer | 5       | depth from which Russian roulette may end paths            |
//! | `hide_emitters` | boolean | false   | directly visible emitters render black                     |
//!
//! Russian roulette follows Mitsuba: survival probability min(max(β)·η², 0.95).

use crate::integrator::{Counters, Integrator, IntegratorKind, Prev, read_depths};
use luz_core::bsdf::{BsdfContext, BsdfFlags};
use luz_core::emitter::EmitterHit;
use luz_core::geometry::Ray;
use luz_core::props::{Props, Result};
use luz_core::rng::Sampler;
use luz_core::sampling::power_heuristic;
use luz_core::scene::Scene;
use luz_core::Rgb;
use glam::Vec3A;

pub struct PathIntegrator {
    pub max_depth: Option<u32>,
    pub rr_depth: u32,
    pub hide_emitters: bool,
}

pub fn create(props: &mut Props) -> Result<Box<dyn Integrator>> {
    let (max_depth, rr_depth) = read_depths(props)?;
    let hide_emitters = props.bool("hide_emitters", false)?;
    Ok(Box::new(PathIntegrator { max_depth, rr_depth, hide_emitters }))
}

impl Integrator for PathIntegrator {
    // Inlined into the renderer's sample loop ([`Integrator::kind`]).
    #[inline(always)]
    fn li(&self, scene: &Scene, mut ray: Ray, sampler: &mut Sampler, counters: &mut Counters) -> (Rgb, f32) {
        if self.max_depth == Some(0) {
            return (Rgb::ZERO, 0.0);
        }
        let ctx = BsdfContext::default();
        // Read once: the loop's tests then use registers, not `self` in memory.
        let hide_first = self.hide_emitters;
        let last = self.max_depth.map_or(u32::MAX, |m| m - 1);
        let rr_depth = self.rr_depth;
        // Radiance and throughput in 16-byte vectors: one instruction per operation, not two
        // (the same arithmetic lane by lane, so the same bits as with `Rgb`).
        let mut l = Vec3A::ZERO;
        let mut beta = Vec3A::ONE;
        let mut eta = 1.0f32;
        // Opaque unless the camera ray escapes where no environment is seen (set there, not
        // at every vertex).
        let mut alpha = 1.0;
        let mut prev = Prev::camera();
        // The previous event's lobe, kept as the sample gave it; `prev.delta` is derived from it
        // only where emission is weighted (at an emitter or an escape), not at every vertex.
        // The camera's stands for a delta event.
        let mut prev_lobe = BsdfFlags::DELTA_REFLECTION;
        let mut depth = 0u32;
        // Whether emission found at `depth` counts (tested after the rarer condition: at a hit
        // on an emitter or an escape, not at every vertex).
        let visible = |depth: u32| depth > 0 || !hide_first;
        // Shadow rays counted here; the paths' rays, one per iteration, are what the loop
        // gives back (the depth, plus one where it ends before the depth's increment). Added
        // once, on every return.
        let mut shadow_rays = 0u64;
        let iterations = loop {
            // The hit is read where the query left it (bound by reference: moved out of the
            // `Option`, it was copied before every interaction).
            let found = scene.intersect(&ray);
            let Some(hit) = &found else {
                if scene.has_environment() && visible(depth) {
                    prev.delta = prev_lobe.is_delta();
                    let (le, w) = prev.environment(scene, ray.d);
                    l += beta * Vec3A::from(le) * w;
                } else if depth == 0 {
                    alpha = 0.0;
                }
                break depth + 1;
            };
            let si = scene.interaction(&ray, hit);

            // Emission found by the BSDF sample (or the camera ray).
            if si.emitter.is_some() && visible(depth) {
                let le = si.emitted();
                if le != Rgb::ZERO {
                    let w = if !prev_lobe.is_delta() {
                        let e = scene.instances[si.instance as usize].emitter.expect("emitter present");
                        let h = EmitterHit { d: ray.d, dist: hit.t, p: si.p, n: si.ng };
                        power_heuristic(prev.pdf, scene.emitter_pdf(e, &prev.r, &h))
                    } else {
                        1.0
                    };
                    l += beta * Vec3A::from(le) * w;
                }
            }

            // `depth + 1 >= max_depth`, without the overflow at u32::MAX.
            if depth >= last {
                break depth + 1;
            }

            // Next-event estimation. The previous event has been read: this vertex's point goes
            // straight into it (the emitter sample and the shadow ray read it there, no copy).
            // Its pdf and lobe are set below once sampled (a path that samples none ends).
            prev.r.p = si.p;
            prev.r.n = si.ng;
            let r = &prev.r;
            // BSDF sampling's numbers are drawn before the shadow ray (the sampler's order is
            // still u_em, u1, u2), so that one BSDF call answers next-event estimation and the
            // continuation; the three requests in one call (a stream's numbers four at a time).
            let (u_em, u1, u2) = sampler.next_2d_1d_2d();
            let bs = if si.bsdf.flags().has_smooth()
                && let Some(es) = scene.sample_emitter(r, u_em) {
                    // A delta light takes f alone (`eval_pdf`'s f has the bits of `eval`).
                    let ((f, bsdf_pdf), bs) = si.bsdf_eval_pdf_sample_local(&ctx, es.d, u1, u2);
                    if f != Rgb::ZERO {
                        shadow_rays += 1;
                        if scene.unoccluded(r, &es) {
                            let w = if es.delta { 1.0 } else { power_heuristic(es.pdf, bsdf_pdf) };
                            l += beta * Vec3A::from(f) * si.abs_cos(es.d) * Vec3A::from(es.weight) * w;
                        }
                    }
                    bs
                } else {
                    si.bsdf_sample_local(&ctx, u1, u2)
                };

            // BSDF sampling.
            let Some(bs) = bs.and_then(|bs| si.sample_to_world(bs)) else { break depth + 1 };
            beta *= Vec3A::from(bs.weight);
            eta *= bs.eta;
            prev.pdf = bs.pdf;
            prev_lobe = bs.lobe;
            ray = si.spawn_ray(bs.wo);
            depth += 1;
            // A path without a depth limit (max_depth -1 and a large rr_depth in a closed
            // scene) may bounce for ever: a stop ends it (the renderer discards the pass).
            // Looked at every 16th bounce: soon enough, and most paths end before the second
            // (not at the camera ray: the renderer looked after the previous sample).
            if depth.is_multiple_of(16) && counters.stopped() {
                counters.rays += shadow_rays + depth as u64;
                return (Rgb::ZERO, 0.0);
            }

            let beta_max = beta.max_element();
            if !(beta_max > 0.0) {
                break depth;
            }
            if depth >= rr_depth {
                let q = (beta_max * eta * eta).min(0.95);
                if sampler.next_1d() >= q {
                    break depth;
                }
                beta /= q;
            }
        };
        counters.rays += shadow_rays + iterations as u64;
        (l.into(), alpha)
    }

    fn kind(&self) -> IntegratorKind<'_> {
        IntegratorKind::Path(self)
    }
}
