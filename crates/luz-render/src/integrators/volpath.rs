//! `volpath`: volumetric path tracing with next-event estimation, as Mitsuba 3's `volpath`, plus
//! equiangular sampling for point-like lights.
//!
//! | parameter       | type    | default | meaning                                                   |
//! |-----------------|---------|---------|-----------------------------------------------------------|
//! | `max_depth`     | integer | −1      | longest path in scattering events; −1 unbounded (at most 2²⁰), 1 = emitters seen directly (through media: attenuated) |
//! | `rr_depth`      | integer | 5       | Russian roulette runs once the depth exceeds this          |
//! | `hide_emitters` | boolean | false   | emitters seen directly (also through null surfaces) render black |
//! | `equiangular`   | boolean | true    | luz only: equiangular sampling of point and spot lights in media |
//! | `light_cones`   | boolean | true    | luz only (with `equiangular`): medium scattering directions also aimed at point and spot lights |
//!
//! Semantics follow Mitsuba 3's `volpath`:
//! - a path starts in the sensor's medium; crossing a shape that names an interior or exterior
//!   medium switches to the medium on the side the ray enters (shapes naming none keep the
//!   current one);
//! - surfaces with a `null` BSDF are crossed without counting as a scattering event (depth,
//!   MIS and `hide_emitters` see through them);
//! - in a medium, a free-flight distance is sampled in the path's colour channel (one chosen
//!   uniformly per path, as Mitsuba); unlike Mitsuba, the throughput is weighted by spectral MIS
//!   over the whole path (Miller et al. 2019, §5: divide by the channel-averaged path density),
//!   so chromatic media show no colour noise; a scattering event counts one depth, samples an
//!   emitter and the phase function, combined by the power heuristic;
//! - shadow rays carry the transmittance of every medium they cross (analytic for homogeneous
//!   media; Mitsuba's ratio tracking has the same expectation), pass through null surfaces and
//!   are blocked by any other surface;
//! - Russian roulette: once depth > `rr_depth`, survival probability min(max(β)·η², 0.95).
//!
//! Equiangular sampling (Kulla & Fajardo 2012, §3): for each ray segment in a medium, a light is
//! picked; if it is a point-like light (delta position) a scattering distance is sampled with
//! density ∝ 1/(D² + (t − t₀)²) over the segment and the single-scattering contribution is added,
//! weighted by the power heuristic against distance sampling; the next-event estimate at
//! distance-sampled scattering points takes the complementary weight for such lights.
//!
//! Light cones (with equiangular sampling, for scenes with at most four point-like lights): at
//! a scattering event in a medium, the next direction is the phase
//! function's or, with probability ½, one aimed at a point-like light (picked by its emitter
//! selection probability) with its angle θ from the light uniform on [0, π]; a one-sample
//! mixture (balance heuristic), its density the one every MIS weight against the direction
//! uses. The equiangular estimate on the next segment grows as 1/θ for a direction passing
//! the light at angle θ, which phase sampling finds with probability ∝ θ dθ (a log-divergent
//! variance: the fireflies of multiple scattering through a light shaft), while the mixture's
//! density grows as 1/θ itself, so the product stays bounded (see `Cones::sample`).
//!
//! A scene without media or null surfaces runs no medium code: shadow rays are plain occlusion
//! tests and the loop is the one of `path`.

use crate::integrator::{Counters, Integrator, IntegratorKind, Prev, read_depths};
use crate::integrators::path::PathIntegrator;
use glam::{Vec3, Vec3A};
use luz_core::Rgb;
use luz_core::bsdf::{BsdfContext, BsdfFlags};
use luz_core::emitter::{EmitterHit, EmitterSample, PointSource, RefPoint};
use luz_core::geometry::{Ray, offset_origin};
use luz_core::medium::{Medium, MediumSample, PhaseFunction};
use luz_core::props::{Props, Result};
use luz_core::rng::Sampler;
use luz_core::sampling::power_heuristic;
use luz_core::simd_math::{atan, tan};
use luz_core::scene::{Scene, SceneMedia};

pub struct VolpathIntegrator {
    pub max_depth: Option<u32>,
    pub rr_depth: u32,
    pub hide_emitters: bool,
    pub equiangular: bool,
    /// Medium scattering directions also aimed at point-like lights (with `equiangular`).
    pub light_cones: bool,
    /// What a scene without media and without pass-through surfaces is rendered with: `path`
    /// with the same depths, its Russian roulette one bounce later (Mitsuba's `volpath` tests
    /// depth > rr_depth before a segment, its `path` depth ≥ rr_depth after a bounce, so
    /// volpath's rr_depth d is path's d + 1). The estimators are then the same.
    surfaces: PathIntegrator,
}

pub fn create(props: &mut Props) -> Result<Box<dyn Integrator>> {
    let (max_depth, rr_depth) = read_depths(props)?;
    let hide_emitters = props.bool("hide_emitters", false)?;
    let equiangular = props.bool("equiangular", true)?;
    let light_cones = props.bool("light_cones", true)?;
    Ok(Box::new(VolpathIntegrator {
        max_depth,
        rr_depth,
        hide_emitters,
        equiangular,
        light_cones,
        surfaces: PathIntegrator {
            max_depth,
            rr_depth: rr_depth.saturating_add(1),
            hide_emitters,
        },
    }))
}

/// Most surfaces a shadow ray crosses before it gives up (null boundaries only).
const MAX_SHADOW_CROSSINGS: u32 = 256;

/// Most point-like lights the light-cone strategy aims at: scenes with more sample the phase
/// function alone.
const MAX_CONES: usize = 4;
/// The share of medium scattering directions the light-cone strategy draws when it applies.
const CONE_FRACTION: f32 = 0.5;

/// The point-like lights a medium scattering event may aim its next direction at (the
/// light-cone strategy, see [`Cones::sample`]): positions, and the probability the strategy
/// picks each ([`SceneMedia::point_lights`]: emitter selection, renormalized over them).
#[derive(Clone, Copy)]
struct Cones<'a> {
    lights: &'a [(Vec3, f32)],
}

impl<'a> Cones<'a> {
    /// The strategy at `p`: the unit directions to the lights, or `None` when `p` is next to
    /// one of them (that one could not be aimed at; the phase function alone samples there).
    #[inline(never)]
    fn at(self, p: Vec3) -> Option<Aim<'a>> {
        let mut dirs = [Vec3::ZERO; MAX_CONES];
        for (d, &(pos, _)) in dirs.iter_mut().zip(self.lights) {
            let v = pos - p;
            let len = v.length();
            if !(len > 1e-6 * (1.0 + p.abs().max_element())) {
                return None;
            }
            *d = v / len;
        }
        Some(Aim { cones: self, dirs })
    }

    /// A direction aimed at a light in direction `axis`: the polar angle θ from it uniform on
    /// [0, π], the azimuth uniform: density 1/(2π² sin θ) over solid angle. It grows as 1/θ
    /// towards the light, which is what the single-scattering estimate on the next segment
    /// (equiangular: ∝ 1/D for a line passing the light at distance D ≈ r·sin θ) needs for a
    /// bounded weight: phase sampling alone lets a path aimed past the light by θ carry
    /// ∝ 1/θ with probability ∝ θ dθ, a variance of ∫ dθ/θ (the fireflies of a light shaft's
    /// multiple scattering; Georgiev et al. 2013, "Joint importance sampling of low-order
    /// volumetric scattering", §1, make the same point).
    fn sample(axis: Vec3, u: glam::Vec2) -> Vec3 {
        let (sin_t, cos_t) = luz_core::simd_math::sin_cos_turns(0.5 * u.x);
        let (sin_p, cos_p) = luz_core::simd_math::sin_cos_turns(u.y);
        luz_core::geometry::Frame::from_normal(axis).to_world(Vec3::new(
            sin_t.max(0.0) * cos_p,
            sin_t.max(0.0) * sin_p,
            cos_t,
        ))
    }
}

/// The light-cone strategy at one scattering point (see [`Cones::at`]).
#[derive(Clone, Copy)]
struct Aim<'a> {
    cones: Cones<'a>,
    dirs: [Vec3; MAX_CONES],
}

impl Aim<'_> {
    /// The strategy's own density of direction `w` (solid angle).
    fn cone_pdf(&self, w: Vec3) -> f32 {
        let mut pdf = 0.0;
        for (d, &(_, p)) in self.dirs.iter().zip(self.cones.lights) {
            // sin θ = |w × d|, kept above 1e-6 (a density bound of 5·10⁴).
            let sin_t = w.cross(*d).length().max(1e-6);
            pdf += p / (2.0 * std::f32::consts::PI * std::f32::consts::PI * sin_t);
        }
        pdf
    }

    /// The density of direction `w` the mixture samples with, given the phase function's
    /// density `phase_pdf` of it: the phase function's with probability 1 − [`CONE_FRACTION`],
    /// the strategy's with [`CONE_FRACTION`].
    fn pdf(&self, phase_pdf: f32, w: Vec3) -> f32 {
        (1.0 - CONE_FRACTION) * phase_pdf + CONE_FRACTION * self.cone_pdf(w)
    }

    /// A direction of the mixture from `u`, its density and phase ÷ density; `None` when the
    /// phase function has no sample or the density vanishes.
    #[inline(never)]
    fn sample(&self, phase: &dyn PhaseFunction, wi: Vec3, u: glam::Vec2) -> Option<(Vec3, f32, f32)> {
        let c = CONE_FRACTION;
        // The direction with the phase function's value and density there (a phase sample
        // reports both).
        let (wo, value, phase_pdf) = if u.x < c {
            // A light by the strategy's probabilities, then a direction at it.
            let lights = self.cones.lights;
            let mut v = u.x / c;
            let mut k = 0;
            while k + 1 < lights.len() && v >= lights[k].1 {
                v -= lights[k].1;
                k += 1;
            }
            let v = (v / lights[k].1).min(1.0);
            let wo = Cones::sample(self.dirs[k], glam::Vec2::new(v, u.y));
            let (value, pdf) = phase.eval_pdf(wi, wo);
            (wo, value, pdf)
        } else {
            let ps = phase.sample(wi, glam::Vec2::new((u.x - c) / (1.0 - c), u.y))?;
            (ps.wo, ps.value, ps.pdf)
        };
        let pdf = self.pdf(phase_pdf, wo);
        (pdf > 0.0).then(|| (wo, pdf, value / pdf))
    }
}

/// How far outside a spot light's cone (in cos θ) a point must lie for [`unlit`] to count it
/// as unlit: far above the rounding of the light's own test (its transform and normalization).
const CONE_MARGIN: f32 = 1e-3;

/// Whether no emitter can light `p`: every one is a spot light ([`SceneMedia::cones`]) and `p`
/// lies outside each cone (by [`CONE_MARGIN`]), where a spot light has no sample. Emitter
/// sampling, a virtual call that transforms the direction into the light's frame, is skipped
/// there (most of a narrow beam's fog).
fn unlit(cones: &[(Vec3, Vec3, f32)], p: Vec3) -> bool {
    !cones.is_empty()
        && cones.iter().all(|&(apex, axis, cos_max)| {
            let v = p - apex;
            v.dot(axis) < (cos_max - CONE_MARGIN) * v.length()
        })
}

/// The equiangular density over the part [lo, hi] of a ray (Kulla & Fajardo 2012, eq. 5) for a
/// light at `c`: returns (t₀, D, θa, θb) or `None` when the light is (nearly) on the ray line or
/// the part is empty.
#[inline(always)]
fn equiangular_frame(ray: &Ray, lo: f32, hi: f32, c: Vec3) -> Option<(f32, f32, f32, f32)> {
    let oc = c - ray.o;
    let t0 = oc.dot(ray.d);
    let dist = (oc - t0 * ray.d).length();
    if !(dist > 1e-6 * (1.0 + oc.length())) {
        return None;
    }
    let ta = atan((lo - t0) / dist);
    let tb = if hi.is_finite() {
        atan((hi - t0) / dist)
    } else {
        std::f32::consts::FRAC_PI_2
    };
    (tb - ta > 1e-7).then_some((t0, dist, ta, tb))
}

/// The part of [0, tmax] of `ray` where point source `ps` can shine (the whole segment when it
/// has no cone), or `None` when there is none.
#[inline]
fn lit_segment(ps: &PointSource, ray: &Ray, tmax: f32) -> Option<(f32, f32)> {
    let Some((axis, cos_max)) = ps.cone else {
        return (tmax > 0.0).then_some((0.0, tmax));
    };
    clip_to_cone(ray, tmax, ps.position, axis, cos_max)
}

/// The interval of t in [0, tmax] where ray.at(t) − apex lies in the cone w·axis ≥ cos_max·|w|
/// (cos_max > 0: one convex nappe), computed in double precision: the roots of
/// ((v + t·d)·a)² − cos²·|v + t·d|² = 0 (v = o − apex) intersected with the forward half-space
/// (v + t·d)·a ≥ 0.
#[inline(never)]
fn clip_to_cone(ray: &Ray, tmax: f32, apex: Vec3, axis: Vec3, cos_max: f32) -> Option<(f32, f32)> {
    let v = (ray.o - apex).as_dvec3();
    let d = ray.d.as_dvec3();
    let a = axis.as_dvec3();
    let (da, va) = (d.dot(a), v.dot(a));
    // Behind the apex and not moving towards its plane: the forward half-space below (where
    // t ≤ −va/da ≤ 0, or none for da = 0) leaves nothing, whatever the quadratic gives.
    if va < 0.0 && da <= 0.0 {
        return None;
    }
    let k2 = (cos_max as f64).powi(2);
    let qa = da * da - k2 * d.length_squared();
    let qb = 2.0 * (da * va - k2 * v.dot(d));
    let qc = va * va - k2 * v.length_squared();
    let inf = f64::INFINITY;
    // Where the quadratic is non-negative: up to two intervals (none: no part of the line is
    // in the cone, the common case for a narrow one).
    let mut parts: [(f64, f64); 2] = [(1.0, 0.0); 2];
    if qa.abs() < 1e-12 {
        if qb > 0.0 {
            parts[0] = (-qc / qb, inf);
        } else if qb < 0.0 {
            parts[0] = (-inf, -qc / qb);
        } else if qc >= 0.0 {
            parts[0] = (-inf, inf);
        } else {
            return None;
        }
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc < 0.0 {
            if qa > 0.0 {
                parts[0] = (-inf, inf);
            } else {
                return None;
            }
        } else {
            // Numerically stable roots.
            let q = -0.5 * (qb + disc.sqrt().copysign(qb));
            let (r1, r2) = if q != 0.0 {
                let (x, y) = (q / qa, qc / q);
                (x.min(y), x.max(y))
            } else {
                (0.0, 0.0)
            };
            if qa < 0.0 {
                parts[0] = (r1, r2);
            } else {
                parts = [(-inf, r1), (r2, inf)];
            }
        }
    }
    // The forward nappe.
    let half = if da > 0.0 {
        (-va / da, inf)
    } else if da < 0.0 {
        (-inf, -va / da)
    } else if va >= 0.0 {
        (-inf, inf)
    } else {
        return None;
    };
    let (mut lo, mut hi) = (inf, -inf);
    for (p0, p1) in parts {
        let l = p0.max(half.0).max(0.0);
        let h = p1.min(half.1).min(tmax as f64);
        if l < h {
            lo = lo.min(l);
            hi = hi.max(h);
        }
    }
    (lo < hi).then_some((lo as f32, hi as f32))
}

/// Applies a medium event to the throughput under path-level spectral MIS: `rel` holds the
/// path's per-channel densities divided by their mean, `beta` the throughput divided by that
/// mean. Returns the event's channel-averaged density relative to the path's (for MIS), or
/// `None` when no channel could have produced it.
fn apply_medium_event(beta: &mut Vec3A, rel: &mut Vec3A, ev: &MediumSample) -> Option<f32> {
    let q = *rel * Vec3A::from(ev.pdf);
    let m = sum3(q) / 3.0;
    if !positive_finite(m) {
        return None;
    }
    *beta = *beta * Vec3A::from(ev.value) / m;
    *rel = q / m;
    Some(m)
}

/// 0 < x < ∞ (NaN fails): the positive finite floats are exactly the bit patterns 1 to
/// 0x7f7f_ffff, so one integer comparison. (Written as `x > 0.0 && x < f32::INFINITY`, LLVM
/// turns it into a classification of the bits of a dozen instructions.)
#[inline(always)]
fn positive_finite(x: f32) -> bool {
    x.to_bits().wrapping_sub(1) < 0x7f7f_ffff
}

/// x + y + z in that order (`Rgb::element_sum`'s bits; `Vec3A`'s adds a zero lane, which can
/// change the sign of a zero sum).
#[inline(always)]
fn sum3(v: Vec3A) -> f32 {
    v.x + v.y + v.z
}

/// The length of medium a ray spawned at `o` skips: `o` is the surface point `p` moved off the
/// surface (normal `n`) by the robust-origin offset, so the ray `o + t·d` starts that far into the
/// medium behind the surface; along the ray, the skipped part is |(o − p)·n| / |d·n| (capped at
/// 8× the offset, i.e. exact down to |cos| = 1/8). Adding it back keeps dense media behind
/// boundaries exact (with σt = 1e4 the offset is already 1/50 of a mean free path).
fn skipped_length(p: Vec3, n: Vec3, o: Vec3, d: Vec3) -> f32 {
    let off = (o - p).dot(n).abs();
    let cos = d.dot(n).abs();
    if !(off > 0.0) {
        return 0.0;
    }
    (off / cos.max(0.125)).min(8.0 * (o - p).length())
}

/// [`skipped_length`] for a ray that enters `medium` (none: 0, which no medium code reads).
fn skipped_into(medium: Option<u32>, p: Vec3, n: Vec3, o: Vec3, d: Vec3) -> f32 {
    if medium.is_some() {
        skipped_length(p, n, o, d)
    } else {
        0.0
    }
}

fn equiangular_pdf(f: (f32, f32, f32, f32), t: f32) -> f32 {
    let (t0, dist, ta, tb) = f;
    let x = t - t0;
    dist / ((tb - ta) * (dist * dist + x * x))
}

impl VolpathIntegrator {
    /// Transmittance from `r` to the emitter sample `es`, starting in `medium`: through null
    /// surfaces (switching media), zero at any other surface.
    #[inline(always)]
    fn shadow_transmittance(
        &self,
        scene: &Scene,
        sm: &SceneMedia,
        r: &RefPoint,
        es: &EmitterSample,
        medium: Option<u32>,
        rays: &mut u64,
    ) -> Rgb {
        *rays += 1;
        if !sm.has_null_surfaces {
            if !scene.unoccluded(r, es) {
                return Rgb::ZERO;
            }
            return match medium {
                Some(m) => {
                    let ray = Ray::new(r.p, es.d);
                    sm.media[m as usize].transmittance(&ray, es.dist)
                }
                None => Rgb::ONE,
            };
        }
        let ray = if es.dist.is_finite() {
            luz_core::interaction::spawn_ray_between(r.p, r.n, es.p, es.n)
        } else {
            let o = if r.n == Vec3::ZERO {
                r.p
            } else {
                offset_origin(r.p, r.n, es.d)
            };
            Ray::new(o, es.d)
        };
        // Any surface but a passable one stops the ray: the first query ends at the first such
        // hit instead of looking for the closest (see `Scene::shadow_hit`). Most shadow rays
        // end here, before the set-up of the walk through media and passable surfaces.
        let Ok(hit) = scene.shadow_hit(&ray, sm, true) else {
            return Rgb::ZERO;
        };
        // Medium skipped by the offset origin (see `skipped_length`).
        let skip = if r.n == Vec3::ZERO {
            0.0
        } else {
            skipped_into(medium, r.p, r.n, ray.o, ray.d)
        };
        Self::shadow_walk(scene, sm, ray, hit, skip, es, medium, rays)
    }

    /// The rest of [`Self::shadow_transmittance`] after the first query found `hit` on `ray`
    /// (whose origin skipped `skip` of medium): the transmittance up to the hit, and on through
    /// passable surfaces.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn shadow_walk(
        scene: &Scene,
        sm: &SceneMedia,
        mut ray: Ray,
        mut hit: Option<luz_core::scene::Hit>,
        mut skip: f32,
        es: &EmitterSample,
        mut medium: Option<u32>,
        rays: &mut u64,
    ) -> Rgb {
        let end = ray.at(ray.tmax);
        let mut tr = Rgb::ONE;
        for k in 0..MAX_SHADOW_CROSSINGS {
            if k > 0 {
                *rays += 1;
                let Ok(h) = scene.shadow_hit(&ray, sm, false) else {
                    return Rgb::ZERO;
                };
                hit = h;
            }
            let seg = hit.map_or(ray.tmax, |h| h.t);
            if let Some(m) = medium {
                tr *= sm.media[m as usize].transmittance(&ray, seg + skip);
                if tr.max_element() <= 0.0 {
                    return Rgb::ZERO;
                }
            }
            let Some(hit) = hit else {
                return tr;
            };
            let bsdf = &scene.instances[hit.instance as usize].bsdf;
            debug_assert!(bsdf.flags().intersects(BsdfFlags::NULL));
            let si = scene.interaction(&ray, &hit);
            // Through null surfaces with weight 1, through masks with 1 − α (Mitsuba's
            // `eval_null_transmission`).
            tr *= bsdf.null_transmission(&si.shading_point());
            if tr == Rgb::ZERO {
                return Rgb::ZERO;
            }
            let mi = sm.interface(hit.instance);
            if mi.is_transition() {
                medium = mi.target(si.ng, ray.d);
            }
            let o = offset_origin(si.p, si.ng, ray.d);
            skip = skipped_into(medium, si.p, si.ng, o, ray.d);
            ray = if es.dist.is_finite() {
                let rest = (end - o).dot(ray.d);
                if !(rest > 0.0) {
                    return tr;
                }
                Ray {
                    o,
                    d: ray.d,
                    tmax: rest,
                }
            } else {
                Ray::new(o, ray.d)
            };
        }
        Rgb::ZERO
    }

    /// The equiangular single-scattering estimate over the segment [0, tmax] of `ray` in
    /// `medium` (already multiplied by the throughput `beta`), whose first `skip` lies behind
    /// the ray's robust origin (see `skipped_length`): a light is picked as next-event
    /// estimation picks it; for a point light the distance is sampled over the part of the
    /// segment inside its cone only.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn equiangular_nee(
        &self,
        scene: &Scene,
        sm: &SceneMedia,
        m: &dyn Medium,
        medium: u32,
        ray: &Ray,
        tmax: f32,
        skip: f32,
        beta: Vec3A,
        rel: Vec3A,
        sampler: &mut Sampler,
        rays: &mut u64,
    ) -> Vec3A {
        let u_sel = sampler.next_1d();
        let u_em = sampler.next_2d();
        let u_t = sampler.next_1d();
        // Without point-like lights every pick below ends with no estimate (the samples are
        // still drawn: the sampler's sequence stays the same).
        if sm.point_lights.is_empty() {
            return Vec3A::ZERO;
        }
        // One emitter is the only pick (its probability permitting), without the selection's
        // search.
        let pick = if scene.emitters.len() == 1 {
            (scene.emitter_selection_pmf(0) > 0.0).then_some(0)
        } else {
            scene.pick_emitter(u_sel)
        };
        let Some(i) = pick else {
            return Vec3A::ZERO;
        };
        let Some(ps) = &sm.point_sources[i as usize] else {
            return Vec3A::ZERO;
        };
        let Some((lo, hi)) = lit_segment(ps, ray, tmax) else {
            return Vec3A::ZERO;
        };
        let Some(f) = equiangular_frame(ray, lo, hi, ps.position) else {
            return Vec3A::ZERO;
        };
        let (t0, dist, ta, tb) = f;
        let t = t0 + dist * tan(ta + u_t * (tb - ta));
        if !(t > lo && t < hi && t > 0.0 && t < tmax) {
            return Vec3A::ZERO;
        }
        let pe = equiangular_pdf(f, t);
        if !positive_finite(pe) {
            return Vec3A::ZERO;
        }
        // The first `skip` of the segment lies before the ray's robust origin: points sampled
        // there are placed at the origin.
        let x = ray.at(t.max(skip));
        let r = RefPoint {
            p: x,
            n: Vec3::ZERO,
        };
        // With passable surfaces, the shadow ray's first query (that of `shadow_transmittance`)
        // goes before the emitter sample: it needs only the light's position (a point source's
        // samples lie there, with no normal), and most such rays are blocked (the fog behind a
        // wall), which then sample no emitter.
        let first = if sm.has_null_surfaces {
            let sray = luz_core::interaction::spawn_ray_between_points(x, ps.position);
            *rays += 1;
            let Ok(hit) = scene.shadow_hit(&sray, sm, true) else {
                return Vec3A::ZERO;
            };
            Some((sray, hit))
        } else {
            None
        };
        let Some(mut es) = scene.emitters[i as usize].sample_direction(&r, u_em) else {
            return Vec3A::ZERO;
        };
        es.weight /= scene.emitter_selection_pmf(i);
        if !luz_core::simd_math::all_finite(es.weight) {
            return Vec3A::ZERO;
        }
        debug_assert!(es.p == ps.position && es.n == Vec3::ZERO && es.dist.is_finite());
        let tr = match first {
            // The rest of the shadow ray (its origin skips no medium: the point has no normal).
            Some((sray, hit)) => {
                Self::shadow_walk(scene, sm, sray, hit, 0.0, &es, Some(medium), rays)
            }
            None => self.shadow_transmittance(scene, sm, &r, &es, Some(medium), rays),
        };
        if tr == Rgb::ZERO {
            return Vec3A::ZERO;
        }
        // The phase function after the shadow ray, which most often is blocked (a phase
        // function is rarely zero: for isotropic and Henyey–Greenstein, never).
        let ph = m.phase().eval(-ray.d, es.d);
        if !(ph > 0.0) {
            return Vec3A::ZERO;
        }
        // The path's density with distance sampling at t, relative to the prefix's (see
        // `apply_medium_event`); the equiangular estimate is beta·σs·Tr(t)/pe.
        let ev = m.eval_distance(ray, t);
        let pd = sum3(rel * Vec3A::from(ev.pdf)) / 3.0;
        let w = power_heuristic(pe, pd);
        beta * Vec3A::from(ev.value) * ph * Vec3A::from(es.weight) * Vec3A::from(tr) * (w / pe)
    }

    /// The equiangular density with which [`Self::equiangular_nee`] on segment [0, tmax] of
    /// `ray` would have produced distance t for point light `i` (given that it picked `i`; 0
    /// outside the light's cone or for other lights).
    fn equiangular_density(sm: &SceneMedia, i: u32, ray: &Ray, tmax: f32, t: f32) -> f32 {
        let Some(ps) = &sm.point_sources[i as usize] else {
            return 0.0;
        };
        let Some((lo, hi)) = lit_segment(ps, ray, tmax) else {
            return 0.0;
        };
        if !(t > lo && t < hi) {
            return 0.0;
        }
        equiangular_frame(ray, lo, hi, ps.position).map_or(0.0, |f| equiangular_pdf(f, t))
    }
}

impl Integrator for VolpathIntegrator {
    // Inlined into the renderer's sample loop ([`Integrator::kind`]).
    #[inline(always)]
    fn li(
        &self,
        scene: &Scene,
        mut ray: Ray,
        sampler: &mut Sampler,
        counters: &mut Counters,
    ) -> (Rgb, f32) {
        if self.max_depth == Some(0) {
            return (Rgb::ZERO, 0.0);
        }
        let sm = scene.media();
        if sm.is_empty() {
            // No medium and nothing to pass through: the path integrator's estimator, at no
            // cost for media bookkeeping (see `VolpathIntegrator::surfaces`).
            return self.surfaces.li(scene, ray, sampler, counters);
        }
        let ctx = BsdfContext::default();
        // Read once: the loop's tests then use registers or the stack, not `self` in memory.
        // Without a limit (`None`), u32::MAX segments stand for it (never reached).
        let max_depth = self.max_depth.unwrap_or(u32::MAX);
        // Next-event estimation at depth d needs d + 1 < max_depth (max_depth ≥ 1 here).
        let last = max_depth - 1;
        let rr_depth = self.rr_depth;
        let hide_first = self.hide_emitters;
        let equiangular = self.equiangular;
        // Rays traced, counted here and added once (and on every return).
        let mut rays = 0u64;
        let mut medium: Option<u32> = sm.camera;
        // Radiance, throughput and the spectral MIS state in 16-byte vectors (as in `path`: the
        // same arithmetic lane by lane, so the same bits as with `Rgb`).
        let mut l = Vec3A::ZERO;
        let mut beta = Vec3A::ONE;
        let mut eta = 1.0f32;
        let mut alpha = 0.0;
        let mut prev = Prev::camera();
        let mut depth = 0u32;
        // Medium the current ray's robust origin skipped (see `skipped_length`).
        let mut skip = 0.0f32;
        // Path-level spectral MIS state (see `apply_medium_event`) and the path's channel.
        let mut rel = Vec3A::ONE;
        // The light-cone strategy's lights (with equiangular sampling only: it is what bounds
        // the strategy's weights).
        let cones = Cones {
            lights: if self.equiangular && self.light_cones && sm.point_lights.len() <= MAX_CONES {
                &sm.point_lights
            } else {
                &[]
            },
        };
        let channel = if sm.media.is_empty() {
            0
        } else {
            ((sampler.next_1d() * 3.0) as usize).min(2)
        };
        loop {
            // As `path`: a stop ends a path that could otherwise go on for ever. Looked at while
            // the depth is a multiple of 16 (a path that never ends scatters for ever, and a
            // pass-through keeps the depth: its ray goes on straight and leaves the scene).
            if depth.is_multiple_of(16) && counters.stopped() {
                counters.rays += rays;
                return (Rgb::ZERO, 0.0);
            }
            if depth > rr_depth {
                let q = (beta.max_element() * eta * eta).min(0.95);
                if sampler.next_1d() >= q {
                    break;
                }
                beta /= q;
            }
            if depth >= max_depth {
                break;
            }
            rays += 1;
            // The hit is read where the query left it (bound by reference, as in `path`).
            let hit = scene.intersect(&ray);

            // ---------------- Medium: free flight, scattering ----------------
            if let Some(mid) = medium {
                let m = &*sm.media[mid as usize];
                // The segment as the medium sees it: from the surface the ray left, not from its
                // offset origin.
                let tmax = hit.as_ref().map_or(f32::INFINITY, |h| h.t) + skip;
                let mray = Ray {
                    o: ray.o - skip * ray.d,
                    ..ray
                };
                let eq = equiangular && depth < last;
                if eq {
                    l += self.equiangular_nee(
                        scene, sm, m, mid, &mray, tmax, skip, beta, rel, sampler, &mut rays,
                    );
                }
                let ms = m.sample_distance(&mray, tmax, channel, sampler.next_1d());
                let Some(pd_rel) = apply_medium_event(&mut beta, &mut rel, &ms) else {
                    break;
                };
                if let Some(t) = ms.t {
                    alpha = 1.0;
                    depth += 1;
                    if depth >= max_depth || !(beta.max_element() > 0.0) {
                        break;
                    }
                    let p = mray.at(t.max(skip));
                    let wi = -ray.d;
                    let r = RefPoint { p, n: Vec3::ZERO };
                    let phase = m.phase();
                    // The next direction: the phase function's, or with probability
                    // `CONE_FRACTION` the light-cone strategy's (`Cones::sample`), a one-sample
                    // mixture (balance heuristic) whose density every MIS weight against it uses.
                    let aim = if eq && !cones.lights.is_empty() {
                        cones.at(p)
                    } else {
                        None
                    };
                    // Next-event estimation (knowing which emitter was picked, for MIS with
                    // equiangular sampling of point lights).
                    let u_em = sampler.next_2d();
                    if !unlit(&sm.cones, p)
                        && let Some((i, es)) = scene.sample_emitter_indexed(&r, u_em)
                    {
                        // The shadow ray before the phase function, as in `equiangular_nee`.
                        let tr = self.shadow_transmittance(scene, sm, &r, &es, medium, &mut rays);
                        let (ph, ph_pdf) = if tr != Rgb::ZERO {
                            phase.eval_pdf(wi, es.d)
                        } else {
                            (0.0, 0.0)
                        };
                        if ph > 0.0 {
                            let w = if !es.delta {
                                let pd = match &aim {
                                    Some(a) => a.pdf(ph_pdf, es.d),
                                    None => ph_pdf,
                                };
                                power_heuristic(es.pdf, pd)
                            } else if eq {
                                // Equiangular sampling picks light i with the same
                                // probability; it competes where it samples (the part of
                                // the segment inside the light's cone).
                                let pe = Self::equiangular_density(sm, i, &mray, tmax, t);
                                if pe > 0.0 {
                                    power_heuristic(pd_rel, pe)
                                } else {
                                    1.0
                                }
                            } else {
                                1.0
                            };
                            l += beta * ph * Vec3A::from(es.weight) * Vec3A::from(tr) * w;
                        }
                    }
                    let u = sampler.next_2d();
                    let (wo, pdf) = match &aim {
                        None => {
                            // Phase-function sampling alone.
                            let Some(ps) = phase.sample(wi, u) else {
                                break;
                            };
                            beta *= ps.weight;
                            (ps.wo, ps.pdf)
                        }
                        Some(a) => {
                            let Some((wo, pdf, f)) = a.sample(phase, wi, u) else {
                                break;
                            };
                            beta *= f;
                            (wo, pdf)
                        }
                    };
                    prev = Prev {
                        r,
                        pdf,
                        delta: false,
                    };
                    ray = Ray::new(p, wo);
                    skip = 0.0;
                    continue;
                }
                if !(beta.max_element() > 0.0) {
                    break;
                }
            }

            // ---------------- Surfaces and escaped rays ----------------
            let visible = !(hide_first && depth == 0);
            let Some(hit) = &hit else {
                if scene.has_environment() && visible {
                    let (le, w) = prev.environment(scene, ray.d);
                    l += beta * Vec3A::from(le) * w;
                    if depth == 0 {
                        alpha = 1.0;
                    }
                }
                break;
            };
            if depth == 0 {
                alpha = 1.0;
            }
            let si = scene.interaction(&ray, hit);

            if visible && si.emitter.is_some() {
                let le = si.emitted();
                if le != Rgb::ZERO {
                    let w = if !prev.delta {
                        let e = scene.instances[si.instance as usize]
                            .emitter
                            .expect("emitter present");
                        // The density is measured from the last scattering event, through any
                        // null surfaces in between.
                        let h = EmitterHit {
                            d: ray.d,
                            dist: (si.p - prev.r.p).length(),
                            p: si.p,
                            n: si.ng,
                        };
                        power_heuristic(prev.pdf, scene.emitter_pdf(e, &prev.r, &h))
                    } else {
                        1.0
                    };
                    l += beta * Vec3A::from(le) * w;
                }
            }

            let flags = si.bsdf.flags();
            let mi = if sm.interfaces.is_empty() {
                Default::default()
            } else {
                sm.interface(si.instance)
            };
            if flags == BsdfFlags::NULL {
                // An index-matched boundary: cross it without a scattering event.
                if mi.is_transition() {
                    medium = mi.target(si.ng, ray.d);
                }
                ray = si.spawn_ray(ray.d);
                skip = skipped_into(medium, si.p, si.ng, ray.o, ray.d);
                continue;
            }
            if depth >= last {
                break;
            }

            // Next-event estimation. BSDF sampling's numbers are drawn before the shadow ray
            // (the shadow ray draws none: the sampler's order is still u_em, u1, u2), so that
            // one BSDF call answers both, as in `path`.
            let r = si.ref_point();
            let (u_em, u1, u2) = sampler.next_2d_1d_2d();
            let bs = if flags.has_smooth()
                && !unlit(&sm.cones, r.p)
                && let Some(es) = scene.sample_emitter(&r, u_em)
            {
                // The BSDF's value with its density (a delta light takes f alone:
                // `eval_pdf`'s f has the bits of `eval`).
                let ((f, bsdf_pdf), bs) = si.bsdf_eval_pdf_sample_local(&ctx, es.d, u1, u2);
                if f != Rgb::ZERO {
                    let start = if mi.is_transition() {
                        mi.target(si.ng, es.d)
                    } else {
                        medium
                    };
                    let tr = self.shadow_transmittance(scene, sm, &r, &es, start, &mut rays);
                    if tr != Rgb::ZERO {
                        let w = if es.delta {
                            1.0
                        } else {
                            power_heuristic(es.pdf, bsdf_pdf)
                        };
                        l += beta * Vec3A::from(f) * si.abs_cos(es.d) * Vec3A::from(es.weight) * Vec3A::from(tr) * w;
                    }
                }
                bs
            } else {
                si.bsdf_sample_local(&ctx, u1, u2)
            };

            // BSDF sampling (the model's sample turned to the world after the shadow ray).
            let Some(bs) = bs.and_then(|bs| si.sample_to_world(bs)) else {
                break;
            };
            beta *= Vec3A::from(bs.weight);
            eta *= bs.eta;
            if mi.is_transition() {
                medium = mi.target(si.ng, bs.wo);
            }
            ray = si.spawn_ray(bs.wo);
            skip = skipped_into(medium, si.p, si.ng, ray.o, ray.d);
            // A pass-through (a mask's NULL lobe) is not a scattering event, as in Mitsuba's
            // `volpath`: it does not count towards max_depth, and MIS at the next emitter hit
            // still refers to the last real vertex (its weights depend on the direction only,
            // so they still sum to 1 with next-event estimation, whose shadow rays carry the
            // mask's 1 − α).
            if bs.lobe == BsdfFlags::NULL {
                if !(beta.max_element() > 0.0) {
                    break;
                }
                continue;
            }
            prev = Prev {
                r,
                pdf: bs.pdf,
                delta: bs.lobe.is_delta(),
            };
            depth += 1;
            if !(beta.max_element() > 0.0) {
                break;
            }
        }
        counters.rays += rays;
        (l.into(), alpha)
    }

    fn kind(&self) -> IntegratorKind<'_> {
        IntegratorKind::Volpath(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `Cones::sample` draws directions with the density `Aim::cone_pdf` gives: a chi-square test
    /// over 16 × 16 bins of (θ from the axis, azimuth) at α = 0.01, each bin's expected count
    /// the pdf integrated over it (8 × 8 midpoints), and the expected counts summing to the
    /// sample count (the pdf is normalized).
    #[test]
    fn cone_samples_follow_the_cone_pdf() {
        let axis = Vec3::new(0.3, -0.5, 0.8).normalize();
        let frame = luz_core::geometry::Frame::from_normal(axis);
        let cones = Cones {
            lights: &[(axis, 1.0)],
        };
        // Directions from the origin to the light at `axis`.
        let aim = cones.at(Vec3::ZERO).expect("away from the light");
        assert!((aim.dirs[0] - axis).length() < 1e-6);
        const B: usize = 16;
        let n = 200_000;
        let mut counts = [[0u32; B]; B];
        let mut s = Sampler::new(1, 12);
        let pi = std::f32::consts::PI;
        for _ in 0..n {
            let w = Cones::sample(axis, s.next_2d());
            assert!((w.length() - 1.0).abs() < 1e-5, "{w}");
            let l = Vec3::new(w.dot(frame.s), w.dot(frame.t), w.dot(frame.n));
            let theta = l.z.clamp(-1.0, 1.0).acos();
            let phi = l.y.atan2(l.x).rem_euclid(2.0 * pi);
            let (i, j) = (
                ((theta / pi * B as f32) as usize).min(B - 1),
                ((phi / (2.0 * pi) * B as f32) as usize).min(B - 1),
            );
            counts[i][j] += 1;
        }
        let (mut chi2, mut total) = (0.0f64, 0.0f64);
        for (i, row) in counts.iter().enumerate() {
            for (j, &c) in row.iter().enumerate() {
                // ∫ pdf dω over the bin, dω = sin θ dθ dφ, by 8 × 8 midpoints.
                let mut mass = 0.0f64;
                for a in 0..8 {
                    for b in 0..8 {
                        let theta = (i as f32 + (a as f32 + 0.5) / 8.0) / B as f32 * pi;
                        let phi = (j as f32 + (b as f32 + 0.5) / 8.0) / B as f32 * 2.0 * pi;
                        let w = frame.to_world(Vec3::new(
                            theta.sin() * phi.cos(),
                            theta.sin() * phi.sin(),
                            theta.cos(),
                        ));
                        let dw = theta.sin() * (pi / B as f32 / 8.0) * (2.0 * pi / B as f32 / 8.0);
                        mass += (aim.cone_pdf(w) * dw) as f64;
                    }
                }
                let expected = mass * n as f64;
                total += expected;
                chi2 += (c as f64 - expected).powi(2) / expected;
            }
        }
        assert!((total / n as f64 - 1.0).abs() < 1e-3, "pdf mass {}", total / n as f64);
        // χ² quantile 0.99 for 255 degrees of freedom. (Seeds 1 to 8 gave 224–269, mean 252;
        // seed 11 gave 316, the 1% a test at this level fails by chance.)
        assert!(chi2 < 310.5, "chi² {chi2:.1} over {} bins", B * B);
    }

    /// `positive_finite` is `0 < x < ∞` on the edges of every class of floats.
    #[test]
    fn positive_finite_is_zero_below_x_below_infinity() {
        let xs = [
            0.0,
            -0.0,
            f32::from_bits(1),
            f32::MIN_POSITIVE,
            1.0,
            f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            -f32::NAN,
            f32::from_bits(0x7fc0_0001),
            -f32::from_bits(1),
            -1.0,
            f32::MIN,
        ];
        for x in xs {
            assert_eq!(positive_finite(x), x > 0.0 && x < f32::INFINITY, "{x:e} ({:#x})", x.to_bits());
        }
    }

    /// `unlit` holds only outside every cone, by more than the margin, and never without cones.
    #[test]
    fn unlit_is_outside_every_cone_by_the_margin() {
        let deg = |a: f32| a.to_radians();
        let down = Vec3::NEG_Y;
        let cone = (Vec3::new(0.0, 4.0, 0.0), down, deg(20.0).cos());
        let at = |a: f32| cone.0 + 3.0 * Vec3::new(deg(a).sin(), -deg(a).cos(), 0.0);
        assert!(!unlit(&[], at(90.0)));
        assert!(!unlit(&[cone], at(0.0)));
        assert!(!unlit(&[cone], at(19.9)));
        // Just outside the cutoff but within the margin: left to the light.
        assert!(!unlit(&[cone], at(20.01)));
        assert!(unlit(&[cone], at(25.0)));
        assert!(unlit(&[cone], at(120.0)));
        assert!(!unlit(&[cone], cone.0));
        // A second cone that lights the point.
        let other = (Vec3::new(5.0, 4.0, 0.0), down, deg(20.0).cos());
        assert!(!unlit(&[cone, other], Vec3::new(5.0, 1.0, 0.0)));
        assert!(unlit(&[cone, other], Vec3::new(2.5, 3.9, 0.0)));
    }

    /// A point next to a light cannot aim at it; the strategy's density is the lights'
    /// probability-weighted sum, and the mixture samples with the density it reports.
    #[test]
    fn cones_mix_their_lights_and_the_phase_function() {
        let c = Cones {
            lights: &[(Vec3::X, 0.25), (Vec3::Y, 0.75)],
        };
        assert!(c.at(Vec3::X).is_none());
        let aim = c.at(Vec3::new(0.0, 0.0, 5.0)).expect("away from the lights");
        let w = Vec3::new(0.2, 0.3, -0.9).normalize();
        let one = |k: usize| {
            Cones {
                lights: &[(c.lights[k].0, 1.0)],
            }
            .at(Vec3::new(0.0, 0.0, 5.0))
            .unwrap()
            .cone_pdf(w)
        };
        let mix = aim.cone_pdf(w);
        assert!((mix - (0.25 * one(0) + 0.75 * one(1))).abs() <= 1e-6 * mix, "{mix}");
        // The isotropic phase function: 1/4π.
        struct Iso;
        impl PhaseFunction for Iso {
            fn eval(&self, _: Vec3, _: Vec3) -> f32 {
                0.25 / std::f32::consts::PI
            }
            fn sample(&self, _: Vec3, u: glam::Vec2) -> Option<luz_core::medium::PhaseSample> {
                let z = 1.0 - 2.0 * u.x;
                let r = (1.0 - z * z).max(0.0).sqrt();
                let (s, c) = luz_core::simd_math::sin_cos_turns(u.y);
                Some(luz_core::medium::PhaseSample {
                    wo: Vec3::new(r * c, r * s, z),
                    weight: 1.0,
                    pdf: 0.25 / std::f32::consts::PI,
                    value: 0.25 / std::f32::consts::PI,
                })
            }
        }
        let wi = Vec3::Z;
        let mut s = Sampler::new(3, 4);
        for _ in 0..1000 {
            let (wo, pdf, f) = aim.sample(&Iso, wi, s.next_2d()).expect("a direction");
            let want = 0.5 * 0.25 / std::f32::consts::PI + 0.5 * aim.cone_pdf(wo);
            assert!((pdf - want).abs() <= 1e-5 * want, "{pdf} {want}");
            assert!((f * pdf - 0.25 / std::f32::consts::PI).abs() < 1e-6);
        }
    }
}
