//! The `path` integrator over eight lanes: eight samples of a tile in lock step, one per lane.
//!
//! Where a scene's every surface, BSDF and emitter has an eight-lane form
//! ([`luz_core::lanes`]: flat-triangle records, BSDFs whose [`Bsdf::lanes`] is some, area
//! lights on parallelograms), a tile's samples are traced eight at a time. The ray queries are
//! still one ray per lane (the shadow rays one packet of up to eight); everything between them
//! — the interactions, the emitter samples, the BSDF kernels, the MIS weights, the path's
//! throughput and roulette — runs once for all eight lanes. A lane whose path ends takes the
//! tile's next sample at once, so lanes stay busy whatever the paths' lengths.
//!
//! Every lane computes what `PathIntegrator::li` computes for its sample, operation for
//! operation (the lane kernels are tested against their scalar counterparts bit for bit), and a
//! lane takes its sample's requests from the sample's own sampler, in the scalar order; the
//! finished samples are splatted in the scalar loop's order (pixel by pixel, sample by sample)
//! once the tile's samples are done. So the image is the scalar loop's, bit for bit
//! (`validation/allsame.py`), for every thread count.
//!
//! [`Bsdf::lanes`]: luz_core::bsdf::Bsdf::lanes

use crate::film::{Block, Splat};
use crate::integrator::{Counters, Integrator, IntegratorKind};
use crate::integrators::path::PathIntegrator;
use crate::renderer::Stats;
use crate::renderer::{
    FilmFrame, SampleLoop, SampleStart, TileJob, finish_sample, render_tile_for, start_sample,
};
use crate::sensor::Camera;
use glam::Vec2;
use luz_core::Rgb;
use luz_core::bsdf::BsdfFlags;
use luz_core::emitter::{EmitterHit, RefPoint};
use luz_core::geometry::Ray;
use luz_core::lanes::{
    self, ALL, BsdfSample8, LANES, LaneBsdf, LaneKernels, Mask, Params8, Streams8, V3x8, Value8,
    f32x8, lane_mask, lanes_of, mask_of, u32x8,
};
use luz_core::rng::Sampler;
use luz_core::sampling::power_heuristic;
use luz_core::scene::{Hit, Scene};
use std::sync::atomic::Ordering;
use wide::i32x8;

/// What the lane loop needs of a scene that has lane forms throughout, read once per render.
pub struct LaneScene {
    /// Per instance, what a hit on it needs: its BSDF's lane form and its flags.
    instances: Vec<LaneInstance>,
}

#[derive(Clone, Copy)]
struct LaneInstance {
    bsdf: LaneBsdf,
    /// [`EMITS`], [`SMOOTH`].
    flags: u8,
}

/// The instance is an emitter.
const EMITS: u8 = 1;
/// Its BSDF has a smooth lobe (next-event estimation there).
const SMOOTH: u8 = 2;
/// It is a sphere (its interactions from `Scene::sphere_interactions8`).
const SPHERE: u8 = 4;

impl LaneScene {
    /// The lane form of `scene` for `integrator`, if it is `path` and the scene has one.
    pub fn of(scene: &Scene, integrator: &dyn Integrator) -> Option<LaneScene> {
        match integrator.kind() {
            IntegratorKind::Path(p) => LaneScene::new(scene, p),
            _ => None,
        }
    }

    /// The lane form of `scene` for `path`, if every surface, BSDF and emitter has one (and the
    /// integrator traces any segment at all).
    pub fn new(scene: &Scene, path: &PathIntegrator) -> Option<LaneScene> {
        // Flat-triangle records and spheres; area lights on parallelograms (sampled in lanes).
        let shapes = (0..scene.instances.len())
            .all(|i| scene.lanes_flat_instance(i) || scene.lanes_sphere(i));
        if path.max_depth == Some(0)
            || scene.has_environment()
            || !shapes
            || !scene.lanes_emitters()
        {
            return None;
        }
        let instances = scene
            .instances
            .iter()
            .enumerate()
            .map(|(k, i)| {
                let flags = if i.emitter.is_some() { EMITS } else { 0 }
                    | if i.bsdf.flags().has_smooth() {
                        SMOOTH
                    } else {
                        0
                    }
                    | if scene.lanes_sphere(k) { SPHERE } else { 0 };
                Some(LaneInstance {
                    bsdf: i.bsdf.lanes()?,
                    flags,
                })
            })
            .collect::<Option<Vec<_>>>()?;
        Some(LaneScene { instances })
    }
}

/// A sample's result, kept until the tile's samples are splatted in order.
#[derive(Clone, Copy)]
struct Done {
    pos: Vec2,
    w: f32,
    l: Rgb,
    alpha: f32,
}

/// The paths in flight, one per lane (structure of arrays).
struct Paths {
    o: V3x8,
    d: V3x8,
    tmax: [f32; LANES],
    l: V3x8,
    beta: V3x8,
    eta: f32x8,
    alpha: [f32; LANES],
    prev_p: V3x8,
    prev_n: V3x8,
    prev_pdf: f32x8,
    /// Lanes whose previous event was a delta lobe (or the camera).
    prev_delta: Mask,
    depth: [u32; LANES],
    /// Each lane's sample: its index in the tile's order, its sampler, where it lands.
    slot: [usize; LANES],
    /// (An idle lane keeps its last sampler, never asked again.)
    sampler: [Sampler; LANES],
    start: [(Vec2, f32); LANES],
}

/// `path`'s eight-lane sample loop for `renderer::render_tile` (which picks the camera and the
/// splat it is compiled for).
pub(crate) struct Lanes<'a>(pub &'a PathIntegrator, pub &'a LaneScene);

impl SampleLoop for Lanes<'_> {
    #[inline(always)]
    fn run<C: Camera + ?Sized, S: Splat>(
        &self,
        camera: &C,
        splat: S,
        job: &TileJob,
        block: Block,
    ) -> Option<(Block, Stats)> {
        render_samples_lanes(camera, self.0, self.1, splat, job, block)
    }

    #[inline(always)]
    fn run_any_camera(
        &self,
        camera: &dyn Camera,
        job: &TileJob,
        block: Block,
    ) -> Option<(Block, Stats)> {
        render_tile_for(camera, self, job, block)
    }
}

/// [`crate::renderer::render_samples`] for `path` over eight lanes (see the module
/// documentation): the same block, bit for bit.
#[inline(never)]
fn render_samples_lanes<C: Camera + ?Sized, S: Splat>(
    camera: &C,
    path: &PathIntegrator,
    ls: &LaneScene,
    splat: S,
    job: &TileJob,
    mut block: Block,
) -> Option<(Block, Stats)> {
    let TileJob {
        scene, tile, stop, ..
    } = *job;
    let samples = job.samples.clone();
    let frame = FilmFrame::new(camera, job.film);
    let per_pixel = samples.len();
    let total = (tile.w * tile.h) as usize * per_pixel;
    // The k-th sample of the tile in the scalar loop's order: pixel by pixel, row by row.
    let sample_at = |i: usize| {
        let (px, k) = (i / per_pixel, i % per_pixel);
        let (x, y) = (tile.x0 + px as u32 % tile.w, tile.y0 + px as u32 / tile.w);
        (x, y, samples.start + k as u32)
    };
    let mut done = vec![
        Done {
            pos: Vec2::ZERO,
            w: 0.0,
            l: Rgb::ZERO,
            alpha: 0.0
        };
        total
    ];
    let mut counters = Counters {
        rays: 0,
        stop: Some(stop),
    };
    let hide_first = path.hide_emitters;
    let last = path.max_depth.map_or(u32::MAX, |m| m - 1);
    let rr_depth = path.rr_depth;
    let z = V3x8::ZERO;
    let mut st = Paths {
        o: z,
        d: z,
        tmax: [0.0; LANES],
        l: z,
        beta: z,
        eta: f32x8::ONE,
        alpha: [0.0; LANES],
        prev_p: z,
        prev_n: z,
        prev_pdf: f32x8::ZERO,
        prev_delta: 0,
        depth: [0; LANES],
        slot: [0; LANES],
        sampler: std::array::from_fn(|_| Sampler::new(0, 0)),
        start: [(Vec2::ZERO, 0.0); LANES],
    };
    // The independent sampler's streams in lanes (each lane's numbers its scalar stream's,
    // taken over after the camera's requests); a stratified sampler's lanes keep their own.
    let streams = job.pattern.is_none();
    let mut lane_streams = Streams8::new();
    let mut next = 0usize;
    let mut active: Mask = 0;
    // Each lane's last hit (read only where `found` says the lane has one).
    let mut hits = [NO_HIT; LANES];
    loop {
        // Idle lanes take the next samples: their camera rays, in the scalar loop's requests.
        let mut fresh: Mask = 0;
        if active != ALL && next < total {
            let (mut o, mut d) = (st.o.to_lanes(), st.d.to_lanes());
            for k in lanes_of(!active) {
                if next == total {
                    break;
                }
                let (x, y, s) = sample_at(next);
                let SampleStart {
                    sampler,
                    pos,
                    ray,
                    w,
                } = start_sample(camera, job, &frame, x, y, s);
                st.slot[k] = next;
                next += 1;
                if streams {
                    lane_streams.start_from(k, &sampler);
                } else {
                    st.sampler[k] = sampler;
                }
                st.start[k] = (pos, w);
                o[k] = ray.o;
                d[k] = ray.d;
                st.tmax[k] = ray.tmax;
                st.depth[k] = 0;
                st.alpha[k] = 1.0;
                fresh |= 1 << k;
            }
            (st.o, st.d) = (V3x8::from_lanes(&o), V3x8::from_lanes(&d));
            active |= fresh;
            // The new lanes' paths start together (selects, not lane writes).
            st.prev_delta |= fresh;
            let fresh = lane_mask(fresh);
            st.l = V3x8::select(fresh, V3x8::ZERO, st.l);
            st.beta = V3x8::select(fresh, V3x8::ONE, st.beta);
            st.eta = fresh.select(f32x8::ONE, st.eta);
            st.prev_pdf = fresh.select(f32x8::ZERO, st.prev_pdf);
        }
        if active == 0 {
            break;
        }
        if stop.load(Ordering::Relaxed) {
            return None;
        }

        // Closest hits, one ray per lane.
        let mut found: Mask = 0;
        let (o, d) = (st.o.to_lanes(), st.d.to_lanes());
        for k in lanes_of(active) {
            let ray = Ray {
                o: o[k],
                d: d[k],
                tmax: st.tmax[k],
            };
            if let Some(h) = scene.intersect(&ray) {
                hits[k] = h;
                found |= 1 << k;
            }
        }
        // Escaped: no environment in a lane scene, so only the camera ray's alpha changes.
        for k in lanes_of(active & !found) {
            if st.depth[k] == 0 {
                st.alpha[k] = 0.0;
            }
            let it = st.depth[k] + 1;
            finish(&mut st, &mut done, &mut counters, &mut active, k, it);
        }
        if found == 0 {
            continue;
        }
        // The lanes' instances' flags.
        let (mut emitting, mut smooth, mut spheres): (Mask, Mask, Mask) = (0, 0, 0);
        for k in lanes_of(found) {
            let f = ls.instances[hits[k].instance as usize].flags;
            emitting |= (f & EMITS) << k;
            smooth |= ((f & SMOOTH) >> 1) << k;
            spheres |= ((f & SPHERE) >> 2) << k;
        }
        let si = if spheres == 0 {
            scene.interactions8(&st.d, &hits, found)
        } else if spheres == found {
            scene.sphere_interactions8(&st.o, &st.d, &hits, found)
        } else {
            let a = scene.sphere_interactions8(&st.o, &st.d, &hits, spheres);
            let b = scene.interactions8(&st.d, &hits, found & !spheres);
            select_interaction(spheres, &a, &b)
        };

        // The depth limit (`depth + 1 >= max_depth`: such a path ends after its emission); then
        // the vertex's three requests, each lane from its own sampler.
        let depth = depths(&st.depth);
        let camera_rays = mask_of_i(depth.simd_eq(i32x8::ZERO));
        let emits = found & emitting & if hide_first { !camera_rays } else { ALL };
        let m = found & !mask_of_i(depth.simd_gt(i32x8::splat(below(last))));
        let nee = m & smooth;
        let (u_em, u1, u2) = if streams {
            lane_streams.next_2d_1d_2d(m)
        } else {
            let mut u_em = ([0.0f32; LANES], [0.0f32; LANES]);
            let mut u1 = [0.0f32; LANES];
            let mut u2 = ([0.0f32; LANES], [0.0f32; LANES]);
            for k in lanes_of(m) {
                let (a, b, c) = st.sampler[k].next_2d_1d_2d();
                (u_em.0[k], u_em.1[k]) = (a.x, a.y);
                u1[k] = b;
                (u2.0[k], u2.1[k]) = (c.x, c.y);
            }
            (
                (f32x8::from(u_em.0), f32x8::from(u_em.1)),
                f32x8::from(u1),
                (f32x8::from(u2.0), f32x8::from(u2.1)),
            )
        };

        // Emission found by the BSDF sample (or the camera ray): few lanes, one at a time.
        for k in lanes_of(emits) {
            let e = scene.instances[si.instance[k] as usize]
                .emitter
                .expect("an emitting instance");
            let (p, ng, wi) = (si.p.lane(k), si.ng.lane(k), si.wi.lane(k));
            let le = scene.emitters[e as usize].eval_surface(ng, Vec2::ZERO, wi);
            if le == Rgb::ZERO {
                continue;
            }
            let w = if st.prev_delta >> k & 1 == 0 {
                let r = RefPoint {
                    p: st.prev_p.lane(k),
                    n: st.prev_n.lane(k),
                };
                let h = EmitterHit {
                    d: d[k],
                    dist: hits[k].t,
                    p,
                    n: ng,
                };
                power_heuristic(lanes::lane(st.prev_pdf, k), scene.emitter_pdf(e, &r, &h))
            } else {
                1.0
            };
            let l = st.l.lane(k) + st.beta.lane(k) * le * w;
            st.l.set_lane(k, l);
        }
        for k in lanes_of(found & !m) {
            let it = st.depth[k] + 1;
            finish(&mut st, &mut done, &mut counters, &mut active, k, it);
        }
        if m == 0 {
            continue;
        }

        // This vertex becomes the previous event.
        let mf = lane_mask(m);
        st.prev_p = V3x8::select(mf, si.p, st.prev_p);
        st.prev_n = V3x8::select(mf, si.ng, st.prev_n);

        // Next-event estimation's emitter samples, then one BSDF call per lane for its value
        // there and the continuation.
        let es = scene.sample_emitter8(si.p, si.ng, u_em, nee);
        let with_es = es.valid & nee;
        let ((f, bsdf_pdf), bs) = bsdf_calls(ls, &si, es.d, u1, u2, m, with_es);

        // Shadow rays where the BSDF's value is not zero.
        let nonzero =
            mask_of(f.x.simd_ne(f32x8::ZERO) | f.y.simd_ne(f32x8::ZERO) | f.z.simd_ne(f32x8::ZERO));
        let shadow = with_es & nonzero;
        if shadow != 0 {
            let (so, sd, stmax) = lanes::segment8(si.p, si.ng, es.p, es.n);
            let (so, sd, stmax) = (so.to_lanes(), sd.to_lanes(), stmax.to_array());
            let mut lit: Mask = 0;
            for k in lanes_of(shadow) {
                let ray = Ray {
                    o: so[k],
                    d: sd[k],
                    tmax: stmax[k],
                };
                if !scene.occluded(&ray) {
                    lit |= 1 << k;
                }
            }
            counters.rays += shadow.count_ones() as u64;
            if lit != 0 {
                // Area lights only: never delta, so always the power heuristic.
                let w = power_heuristic8(es.pdf, bsdf_pdf);
                let c = (st.beta * f) * si.abs_cos8(es.d);
                let c = (c * es.weight) * w;
                st.l = V3x8::select(lane_mask(lit), st.l + c, st.l);
            }
        }

        // BSDF sampling.
        let (wo, kept) = si.sample_to_world8(&bs);
        let kept = kept & bs.valid & m;
        for k in lanes_of(m & !kept) {
            let it = st.depth[k] + 1;
            finish(&mut st, &mut done, &mut counters, &mut active, k, it);
        }
        let m = kept;
        if m == 0 {
            continue;
        }
        let mf = lane_mask(m);
        st.beta = V3x8::select(mf, st.beta * bs.weight, st.beta);
        st.eta = mf.select(st.eta * bs.eta, st.eta);
        st.prev_pdf = mf.select(bs.pdf, st.prev_pdf);
        // The lobe's delta test (`BsdfFlags::is_delta`), the depth's increment and the lanes
        // past `rr_depth`, all eight at once.
        let delta = (bs.lobe & u32x8::splat(BsdfFlags::DELTA.0)).simd_ne(u32x8::ZERO)
            & (bs.lobe & u32x8::splat(BsdfFlags::SMOOTH.0)).simd_eq(u32x8::ZERO);
        let delta = wide::bytemuck::cast::<u32x8, f32x8>(delta).to_bitmask() as Mask;
        st.prev_delta = (st.prev_delta & !m) | (delta & m);
        let depth = depths(&st.depth) + (lane_mask_i(m) & i32x8::ONE);
        st.depth = depth.to_array().map(|d| d as u32);
        let roulette = m & mask_of_i(depth.simd_gt(i32x8::splat(below(rr_depth))));
        for k in lanes_of(m) {
            st.tmax[k] = f32::INFINITY;
        }
        st.o = V3x8::select(mf, si.spawn_origin8(wo), st.o);
        st.d = V3x8::select(mf, wo, st.d);

        // Russian roulette.
        let beta_max = st.beta.max_element();
        let alive = mask_of(beta_max.simd_gt(f32x8::ZERO));
        for k in lanes_of(m & !alive) {
            let it = st.depth[k];
            finish(&mut st, &mut done, &mut counters, &mut active, k, it);
        }
        let roulette = roulette & alive;
        if roulette != 0 {
            let q = (beta_max * st.eta * st.eta).min(f32x8::splat(0.95));
            let qs = q.to_array();
            let us = if streams {
                lane_streams.next_1d(roulette).to_array()
            } else {
                let mut us = [0.0f32; LANES];
                for k in lanes_of(roulette) {
                    us[k] = st.sampler[k].next_1d();
                }
                us
            };
            let mut survived: Mask = 0;
            for k in lanes_of(roulette) {
                if us[k] >= qs[k] {
                    let it = st.depth[k];
                    finish(&mut st, &mut done, &mut counters, &mut active, k, it);
                } else {
                    survived |= 1 << k;
                }
            }
            if survived != 0 {
                let b = st.beta;
                let divided = V3x8::new(b.x / q, b.y / q, b.z / q);
                st.beta = V3x8::select(lane_mask(survived), divided, b);
            }
        }
    }

    let mut stats = Stats::default();
    for (i, d) in done.iter().enumerate() {
        let (x, y, k) = sample_at(i);
        finish_sample(
            &splat, &mut block, &mut stats, x, y, k, d.pos, d.l, d.w, d.alpha,
        );
    }
    stats.rays = counters.rays;
    stats.samples = total as u64;
    Some((block, stats))
}

const NO_HIT: Hit = Hit {
    t: 0.0,
    instance: 0,
    prim: 0,
    uv: Vec2::ZERO,
    own_geom: false,
};

/// Ends lane k's path after `iterations` closest-hit queries: its result waits for the splat.
fn finish(
    st: &mut Paths,
    done: &mut [Done],
    counters: &mut Counters,
    active: &mut Mask,
    k: usize,
    iterations: u32,
) {
    counters.rays += iterations as u64;
    let (pos, w) = st.start[k];
    done[st.slot[k]] = Done {
        pos,
        w,
        l: st.l.lane(k),
        alpha: st.alpha[k],
    };
    *active &= !(1 << k);
}

/// `a`'s interactions in the lanes of `m`, `b`'s elsewhere.
#[inline(always)]
fn select_interaction(
    m: Mask,
    a: &lanes::Interaction8,
    b: &lanes::Interaction8,
) -> lanes::Interaction8 {
    let f = lane_mask(m);
    let v = |a: V3x8, b: V3x8| V3x8::select(f, a, b);
    lanes::Interaction8 {
        p: v(a.p, b.p),
        ng: v(a.ng, b.ng),
        frame: lanes::Frame8 {
            s: v(a.frame.s, b.frame.s),
            t: v(a.frame.t, b.frame.t),
            n: v(a.frame.n, b.frame.n),
        },
        wi: v(a.wi, b.wi),
        wi_local: v(a.wi_local, b.wi_local),
        wi_ng: f.select(a.wi_ng, b.wi_ng),
        instance: std::array::from_fn(|k| {
            if m >> k & 1 != 0 {
                a.instance[k]
            } else {
                b.instance[k]
            }
        }),
    }
}

/// The lanes' depths as signed integers (a path has at most 2²⁰ segments).
#[inline(always)]
fn depths(d: &[u32; LANES]) -> i32x8 {
    i32x8::from(d.map(|d| d as i32))
}

/// `v − 1` as a signed bound for `depth > below(v)` ⇔ `depth >= v` (depths are below 2²⁰;
/// a bound past `i32::MAX` is never reached).
#[inline(always)]
fn below(v: u32) -> i32 {
    (v.min(i32::MAX as u32) as i32) - 1
}

#[inline(always)]
fn mask_of_i(m: i32x8) -> Mask {
    m.to_bitmask() as Mask
}

#[inline(always)]
fn lane_mask_i(m: Mask) -> i32x8 {
    wide::bytemuck::cast(lane_mask(m))
}

/// Lane by lane, [`power_heuristic`]: the same operations, so the same bits.
#[inline(always)]
fn power_heuristic8(a: f32x8, b: f32x8) -> f32x8 {
    let r = b / a;
    let h = f32x8::ONE / (f32x8::ONE + r * r);
    let h = a
        .abs()
        .simd_eq(f32x8::splat(f32::INFINITY))
        .select(f32x8::ONE, h);
    a.simd_eq(f32x8::ZERO).select(f32x8::ZERO, h)
}

/// Each lane's BSDF call, grouped by model: `eval_pdf_sample` where an emitter sample was
/// taken (`with_es`), `sample` elsewhere in `m`.
#[inline(always)]
fn bsdf_calls(
    ls: &LaneScene,
    si: &lanes::Interaction8,
    wo: V3x8,
    u1: f32x8,
    u2: (f32x8, f32x8),
    m: Mask,
    with_es: Mask,
) -> (Value8, BsdfSample8) {
    let mut left = m;
    let mut out: Option<(Value8, BsdfSample8)> = None;
    while left != 0 {
        // The first lane's model, and every lane that shares it.
        let first = left.trailing_zeros() as usize;
        let kernels: &'static LaneKernels = ls.instances[si.instance[first] as usize].bsdf.kernels;
        let mut group: Mask = 0;
        let mut params = [[0.0f32; LANES]; 4];
        for k in lanes_of(left) {
            let b = &ls.instances[si.instance[k] as usize].bsdf;
            if std::ptr::eq(b.kernels, kernels) {
                group |= 1 << k;
                for (c, v) in params.iter_mut().zip(b.params) {
                    c[k] = v;
                }
            }
        }
        left &= !group;
        let params = Params8(params.map(f32x8::from));
        // One kernel call for the group: `eval_pdf_sample` where any lane took an emitter
        // sample (its sample has `sample`'s bits in every lane, and its value is read only in
        // those lanes), `sample` otherwise.
        let r = if group & with_es != 0 {
            let mut r = si.eval_pdf_sample8(kernels, &params, wo, u1, u2, group);
            r.1.valid &= group;
            r
        } else {
            let mut b = si.sample8(kernels, &params, u1, u2, group);
            b.valid &= group;
            ((V3x8::ZERO, f32x8::ZERO), b)
        };
        out = Some(match out {
            None => r,
            Some(o) => {
                let g = lane_mask(group);
                (
                    (V3x8::select(g, r.0.0, o.0.0), g.select(r.0.1, o.0.1)),
                    BsdfSample8 {
                        valid: (o.1.valid & !group) | (r.1.valid & group),
                        ..merge(group, r.1, o.1)
                    },
                )
            }
        });
    }
    out.unwrap_or_default()
}

/// `a` in the lanes of `m`, `b` elsewhere (the valid mask is the caller's).
#[inline(always)]
fn merge(m: Mask, a: BsdfSample8, b: BsdfSample8) -> BsdfSample8 {
    let g = lane_mask(m);
    BsdfSample8 {
        wo: V3x8::select(g, a.wo, b.wo),
        weight: V3x8::select(g, a.weight, b.weight),
        pdf: g.select(a.pdf, b.pdf),
        eta: g.select(a.eta, b.eta),
        lobe: {
            let (la, lb) = (a.lobe.to_array(), b.lobe.to_array());
            std::array::from_fn::<u32, LANES, _>(|k| if m >> k & 1 != 0 { la[k] } else { lb[k] })
                .into()
        },
        valid: b.valid,
    }
}
