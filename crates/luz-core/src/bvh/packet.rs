//! Eight occlusion queries in one traversal: a ray packet, the rays in the SIMD lanes (Wald et
//! al. 2001, "Interactive Rendering with Coherent Ray Tracing"), over the same 8-wide tree the
//! single-ray queries use.
//!
//! A single ray's query tests one ray against a node's eight boxes (or a block's eight
//! triangles) per instruction; a packet tests one box (or triangle) against eight rays. The
//! packet visits the union of the nodes its rays need, each node once, so it pays where the
//! rays are coherent (next-event rays of neighbouring samples towards one light) and the
//! per-ray set-up (the reciprocal direction, the broadcasts, the stack) is shared by eight.
//!
//! Answers are those of [`Bvh::occluded`] ray by ray: the slab and triangle tests are the same
//! arithmetic lane by lane (only which operand is broadcast differs, and IEEE products and
//! sums do not depend on the order of their operands), so a ray is occluded in the packet
//! exactly when it is on its own.

use super::{
    ANALYTIC, ArrayStack, Bvh, Child, INNER, NODE_W, Node, SLAB_WIDEN, SMALL_STACK, STACK, Stack,
    StackSize, TINY_DIR, TRI_W, TRIS, TriBlock, moller_trumbore,
};
use glam::Vec3;
use wide::f32x8;

/// Rays per packet.
pub const PACKET: usize = 8;

/// Up to [`PACKET`] rays in SoA form: origin, direction, its reciprocal, the far end.
pub struct ShadowPacket {
    o: [f32x8; 3],
    d: [f32x8; 3],
    inv_d: [f32x8; 3],
    tmax: f32x8,
    /// Lanes that hold a ray.
    live: u8,
}

impl ShadowPacket {
    /// The packet of `rays` (origin, direction, tmax), at most [`PACKET`] of them; lanes past
    /// the last are empty (never tested, never reported occluded).
    pub fn new(rays: &[(Vec3, Vec3, f32)]) -> ShadowPacket {
        assert!(
            rays.len() <= PACKET,
            "{} rays in a packet of {PACKET}",
            rays.len()
        );
        let (mut o, mut d, mut tmax) = ([[0.0f32; PACKET]; 3], [[1.0f32; PACKET]; 3], [-1.0; 8]);
        for (k, &(ro, rd, rt)) in rays.iter().enumerate() {
            for a in 0..3 {
                o[a][k] = ro[a];
                d[a][k] = rd[a];
            }
            tmax[k] = rt;
        }
        let o = o.map(f32x8::from);
        let d = d.map(f32x8::from);
        // A component below `TINY_DIR` becomes ±`TINY_DIR` of its sign, so that
        // (bound − o)·(1/d) is ±∞ or finite, never NaN; per lane the bits of
        // `TraversalRay::new`'s clamped reciprocal.
        let tiny = f32x8::splat(TINY_DIR);
        let inv_d = d.map(|c| {
            let safe = c.abs().simd_lt(tiny).select(tiny.copysign(c), c);
            f32x8::splat(1.0) / safe
        });
        ShadowPacket {
            o,
            d,
            inv_d,
            tmax: f32x8::from(tmax),
            live: if rays.len() == PACKET {
                u8::MAX
            } else {
                (1u8 << rays.len()) - 1
            },
        }
    }

    /// The rays among `active` that enter child `c`'s box of node `n` before their tmax: the
    /// slab test of `TraversalRay::slabs`, lane by lane (`c` a filled slot).
    #[inline(always)]
    fn enter(&self, n: &Node, c: usize, active: u8) -> u8 {
        let lo = [0, 1, 2].map(|a| n.bounds[0][a].as_array()[c]);
        let hi = [0, 1, 2].map(|a| n.bounds[1][a].as_array()[c]);
        let mut tnear = f32x8::splat(0.0);
        let mut tfar = self.tmax;
        for a in 0..3 {
            let t0 = (f32x8::splat(lo[a]) - self.o[a]) * self.inv_d[a];
            let t1 = (f32x8::splat(hi[a]) - self.o[a]) * self.inv_d[a];
            tnear = tnear.fast_max(t0.fast_min(t1));
            tfar = tfar.fast_min(t0.fast_max(t1));
        }
        let hit = tnear.simd_le(tfar * f32x8::splat(SLAB_WIDEN));
        hit.to_bitmask() as u8 & active
    }

    /// The rays among `active` that hit triangle `k` of block `b` before their tmax:
    /// [`moller_trumbore`] with the rays in the lanes and the triangle broadcast.
    #[inline(always)]
    fn hit_triangle(&self, b: &TriBlock, k: usize, active: u8) -> u8 {
        let s = |v: &[f32x8; 3]| [0, 1, 2].map(|a| f32x8::splat(v[a].as_array()[k]));
        let ok = moller_trumbore(
            &self.o,
            &self.d,
            [&s(&b.p0), &s(&b.e1), &s(&b.e2)],
            self.tmax,
        )
        .3;
        ok.to_bitmask() as u8 & active
    }
}

impl ShadowPacket {
    /// Ray `k` alone, as the single-ray queries hold it.
    #[inline(always)]
    fn ray(&self, k: usize) -> super::TraversalRay {
        let c = |v: &[f32x8; 3]| [0, 1, 2].map(|a| v[a].as_array()[k]);
        super::TraversalRay {
            o: c(&self.o),
            d: c(&self.d),
            inv_d: c(&self.inv_d),
        }
    }
}

/// The lanes of block `b` that hold a triangle (unused lanes have zero edges).
#[inline(always)]
fn filled_lanes(b: &TriBlock) -> u32 {
    let zero = f32x8::splat(0.0);
    let e = (b.e1[0].simd_ne(zero) | b.e1[1].simd_ne(zero)) | b.e1[2].simd_ne(zero);
    e.to_bitmask()
}

impl Bvh {
    /// Which rays of `packet` something blocks (bit k for its ray k): [`Bvh::occluded`] for
    /// each, in one traversal. `analytic(k, id, tmax)` tells whether the caller's analytic
    /// primitive `id` blocks ray k before `tmax` (as `occluded`'s closure in `any` mode).
    pub fn occluded_packet<F>(&self, packet: &ShadowPacket, analytic: F) -> u8
    where
        F: FnMut(usize, u32, f32) -> bool,
    {
        let fill = (super::EMPTY, 0u8);
        match self.stack {
            StackSize::Small => {
                self.any_packet(packet, analytic, ArrayStack::new(&mut [fill; SMALL_STACK]))
            }
            StackSize::Full => {
                self.any_packet(packet, analytic, ArrayStack::new(&mut [fill; STACK]))
            }
            StackSize::Deep => self.any_packet(packet, analytic, Vec::new()),
        }
    }

    #[inline(always)]
    fn any_packet<F, S>(&self, packet: &ShadowPacket, mut analytic: F, mut stack: S) -> u8
    where
        F: FnMut(usize, u32, f32) -> bool,
        S: Stack<(Child, u8)>,
    {
        let mut blocked = 0u8;
        let (mut cur, mut rays) = (self.root, packet.live);
        loop {
            match cur.kind() {
                INNER => {
                    let n = &self.nodes[cur.index()];
                    let children = n.bounds[0][0].simd_le(n.bounds[1][0]).to_bitmask();
                    if rays.count_ones() < children.count_ones() {
                        // Fewer rays than boxes: each ray against the eight boxes at once, as
                        // a single-ray query does, the answers gathered per child.
                        let mut per_child = [0u8; NODE_W];
                        let mut m = rays;
                        while m != 0 {
                            let k = m.trailing_zeros() as usize;
                            m &= m - 1;
                            let tmax = packet.tmax.as_array()[k];
                            let mut hit = packet.ray(k).slabs(n, tmax).1;
                            while hit != 0 {
                                let c = hit.trailing_zeros() as usize;
                                hit &= hit - 1;
                                per_child[c] |= 1 << k;
                            }
                        }
                        for (c, &m) in per_child.iter().enumerate() {
                            if m != 0 {
                                stack.push((n.child[c], m));
                            }
                        }
                    } else {
                        let mut cs = children;
                        while cs != 0 {
                            let c = cs.trailing_zeros() as usize;
                            cs &= cs - 1;
                            let m = packet.enter(n, c, rays);
                            if m != 0 {
                                stack.push((n.child[c], m));
                            }
                        }
                    }
                }
                TRIS => {
                    let b = &self.tris[cur.index()];
                    let mut lanes = filled_lanes(b);
                    if rays.count_ones() < lanes.count_ones() {
                        // Fewer rays than triangles: each ray against the block at once.
                        let mut m = rays;
                        while m != 0 {
                            let k = m.trailing_zeros() as usize;
                            m &= m - 1;
                            let tmax = packet.tmax.as_array()[k];
                            if packet.ray(k).triangles(b, tmax).3.any() {
                                blocked |= 1 << k;
                            }
                        }
                        rays = 0;
                    }
                    while lanes != 0 && rays != 0 {
                        let k = lanes.trailing_zeros() as usize;
                        lanes &= lanes - 1;
                        let hit = packet.hit_triangle(b, k, rays);
                        blocked |= hit;
                        rays &= !hit;
                    }
                }
                ANALYTIC => {
                    let id = cur.index() as u32;
                    let mut m = rays;
                    while m != 0 {
                        let k = m.trailing_zeros() as usize;
                        m &= m - 1;
                        if analytic(k, id, packet.tmax.as_array()[k]) {
                            blocked |= 1 << k;
                        }
                    }
                }
                // `EMPTY` is never pushed; nothing else has this kind.
                _ => {}
            }
            if blocked == packet.live {
                return blocked;
            }
            // Next entry with a ray not yet known to be blocked.
            loop {
                let Some((c, m)) = stack.pop() else {
                    return blocked;
                };
                let m = m & !blocked;
                if m != 0 {
                    (cur, rays) = (c, m);
                    break;
                }
            }
        }
    }
}

/// Keeps [`TRI_W`] and [`NODE_W`] at the packet width this module's masks assume.
const _: () = assert!(TRI_W == PACKET && NODE_W == PACKET);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::{AnalyticHit, Primitive, TriangleRef};
    use crate::geometry::Aabb;
    use crate::rng::Sampler;

    /// Random triangles in a 10-unit cube and a few spheres (the analytic primitives, ids from
    /// `n`), and a closure that intersects the spheres.
    fn scene(n: usize, seed: u64) -> (Vec<Primitive>, Vec<(Vec3, f32)>) {
        let mut s = Sampler::new(seed, 0);
        let mut v = |scale: f32| {
            Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * scale - Vec3::splat(scale / 2.0)
        };
        let mut prims: Vec<Primitive> = (0..n)
            .map(|i| {
                Primitive::Triangle(TriangleRef {
                    p0: v(10.0),
                    e1: v(1.5),
                    e2: v(1.5),
                    id: i as u32,
                })
            })
            .collect();
        let spheres: Vec<(Vec3, f32)> = (0..6).map(|_| (v(8.0), 0.3 + v(1.0).x.abs())).collect();
        for (k, &(c, r)) in spheres.iter().enumerate() {
            prims.push(Primitive::Analytic {
                bounds: Aabb {
                    min: c - Vec3::splat(r),
                    max: c + Vec3::splat(r),
                },
                id: (n + k) as u32,
            });
        }
        (prims, spheres)
    }

    fn hits_sphere((c, r): (Vec3, f32), o: Vec3, d: Vec3, tmax: f32) -> bool {
        let oc = o - c;
        let (a, b, cc) = (d.dot(d), oc.dot(d), oc.dot(oc) - r * r);
        let disc = b * b - a * cc;
        if !(disc >= 0.0) {
            return false;
        }
        let q = disc.sqrt();
        [(-b - q) / a, (-b + q) / a]
            .iter()
            .any(|&t| t > 0.0 && t < tmax)
    }

    /// Packets of coherent rays (from one small region towards another, as next-event rays of
    /// neighbouring samples), incoherent ones (anywhere to anywhere), rays along the axes
    /// (zero direction components), short and unbounded ones, and partial packets: every ray
    /// blocked in the packet exactly when `Bvh::occluded` says so on its own.
    #[test]
    fn packets_answer_as_single_rays_do() {
        let mut disagree = 0;
        let mut blocked_total = 0;
        let mut total = 0;
        for (n, seed) in [(1, 1), (9, 2), (64, 3), (3000, 4)] {
            let (prims, spheres) = scene(n, seed);
            let bvh = Bvh::build(&prims).unwrap();
            let sphere_of = |id: u32| spheres[id as usize - n];
            let single = |o: Vec3, d: Vec3, tmax: f32| {
                bvh.occluded(o, d, tmax, |id, tmax, _| {
                    hits_sphere(sphere_of(id), o, d, tmax).then_some(AnalyticHit {
                        t: 0.0,
                        u: 0.0,
                        v: 0.0,
                        payload: [0; 2],
                    })
                })
            };
            let mut s = Sampler::new(seed + 100, 0);
            let mut p = |scale: f32| {
                Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * scale - Vec3::splat(scale / 2.0)
            };
            for case in 0..400 {
                let len = 1 + case % PACKET;
                let (from, to) = (p(12.0), p(12.0));
                let rays: Vec<(Vec3, Vec3, f32)> = (0..len)
                    .map(|k| {
                        let (a, b) = match case % 4 {
                            0 => (from + p(0.3), to + p(0.3)),
                            1 => (p(12.0), p(12.0)),
                            _ => (from + p(1.0), to + p(6.0)),
                        };
                        let mut d = b - a;
                        if case % 5 == 0 {
                            // Along an axis: two direction components exactly zero.
                            let axis = (case + k) % 3;
                            d = Vec3::ZERO;
                            d[axis] = if k % 2 == 0 { 1.0 } else { -1.0 };
                        }
                        let tmax = match case % 3 {
                            0 => f32::INFINITY,
                            1 => 1.0,
                            _ => 0.999 * (b - a).length() / d.length(),
                        };
                        (a, d, tmax)
                    })
                    .collect();
                let packet = ShadowPacket::new(&rays);
                let got = bvh.occluded_packet(&packet, |k, id, tmax| {
                    hits_sphere(sphere_of(id), rays[k].0, rays[k].1, tmax)
                });
                assert_eq!(u32::from(got) >> len, 0, "an empty lane reported blocked");
                for (k, &(o, d, tmax)) in rays.iter().enumerate() {
                    let want = single(o, d, tmax);
                    disagree += usize::from(want != (got >> k & 1 == 1));
                    blocked_total += usize::from(want);
                    total += 1;
                }
            }
        }
        assert_eq!(
            disagree, 0,
            "{disagree} of {total} rays answered differently"
        );
        // The cases exercise both answers.
        assert!(
            blocked_total > total / 10 && blocked_total < total * 9 / 10,
            "{blocked_total} of {total}"
        );
    }

    #[test]
    #[should_panic(expected = "9 rays in a packet of 8")]
    fn a_packet_holds_at_most_eight_rays() {
        ShadowPacket::new(&[(Vec3::ZERO, Vec3::X, 1.0); 9]);
    }
}
