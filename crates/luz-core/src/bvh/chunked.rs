//! The build of large inputs in spatial chunks. obvhs' PLOC passes and reinsertion are mostly
//! serial and hold ~150 bytes per box of temporaries; so the primitives are split top-down (at
//! the median centroid along the longest axis, a k-d split) into chunks of at most
//! [`CHUNK_PRIMS`], each chunk gets its own PLOC tree, reinsertion and collapse as one rayon
//! task (a few MB of temporaries each, in flight on as many threads as there are), and a small
//! SAH tree over the chunks' top subtrees joins them. Measured at 10⁶ triangles (a bumpy sphere
//! in a room): CPU time of load + build −30%, peak RSS −20%; the tree's SAH cost about equal
//! (inner-node visits +5%, leaf visits −13%).
//!
//! A chunk exports not its root but the up to eight subtrees its collapse would open there, so
//! that the joining tree can regroup them: no half-empty level appears where the chunks meet.
//! Primitives whose box is large against the whole scene's (a room's walls around a detailed
//! mesh) would stretch whichever chunk their centroid falls in over the scene; they join the
//! top tree directly instead.

use super::*;
use rayon::prelude::*;
use std::sync::{Mutex, PoisonError};

/// Inputs of at least this many primitives are built in chunks (smaller ones in one piece: the
/// split gains nothing there and keeps the exact tree of [`Bvh::build_split`]).
pub(super) const MIN_PRIMS: usize = 1 << 17;

/// Largest primitive count of a chunk; the median splits make chunks of half to all of it.
pub(super) const CHUNK_PRIMS: usize = 1 << 13;

/// PLOC's search distance in a chunk (where the one-piece build has [`SEARCH`], 6). Measured at
/// 10⁶ triangles against 6 (both PLOC passes of a chunk): −9% of the load's instructions; SAH
/// node visits −0.35%, leaf visits +0.5%. Distance 3: node −0.2%, leaf +0.9%, and more
/// instructions than 4 (more passes).
const SEARCH_CHUNK: usize = 4;

/// Subtrees of at most this many triangles are packed into full leaves (see [`packed`]).
const PACK_REGION: usize = 16;

/// A primitive goes to the top tree if its box's surface area exceeds this fraction of the
/// scene box's.
const LARGE_AREA: f32 = 1.0 / 64.0;

/// At most this many primitives go to the top tree (the largest ones).
const MAX_LARGE: usize = 1024;

/// The chunks' id list is held in pieces of at least this many ids (512 KiB), each freed when
/// its chunks have copied their parts: while the chunks are built the tree grows to its full
/// size, and a list freed only whole would add its 4 bytes per primitive to the peak. Blocks of
/// this size are above glibc's mmap threshold when they are made (nothing larger was freed
/// before in a load), so freeing one returns its memory.
pub(super) const ID_PIECE: usize = 1 << 17;

/// A subtree of the finished tree and its box: what the top tree is built over.
type Item = (Child, Aabb);

impl Bvh {
    /// [`Bvh::build`] in chunks of at most `chunk` primitives.
    #[cfg(test)]
    pub(super) fn build_chunked(prims: &[Primitive], chunk: usize) -> Option<Bvh> {
        Self::build_chunked_from(prims, chunk)
    }

    /// [`Bvh::build_chunked`] over the primitives of `prims`, read chunk by chunk.
    pub(super) fn build_chunked_from<S: PrimitiveSource + ?Sized>(
        prims: &S,
        chunk: usize,
    ) -> Option<Bvh> {
        if prims.is_empty() {
            return None;
        }
        let any_analytic = prims.any_analytic();
        let (large, pieces, chunks) = split(prims, chunk.max(1));
        // Reserved above the finished tree's size (5–8 triangles per block, 3–5 blocks per
        // node), so that appending seldom reallocates (a copy: see `Bvh::assemble`); only the
        // pages written take memory.
        let n = prims.len();
        let joined = Mutex::new(Joined {
            nodes: Vec::with_capacity(n / 8 + 64),
            tris: Vec::with_capacity(n / 3 + 64),
            analytic: 0,
        });
        // Each piece of the id list is freed as soon as the last of its chunks has copied its
        // part (the peak is at the end, with the tree nearly whole: see [`ID_PIECE`]).
        let mut users = vec![0usize; pieces.len()];
        for (p, _) in &chunks {
            users[*p] += 1;
        }
        let shared: Vec<Mutex<(Option<Vec<u32>>, usize)>> = pieces
            .into_iter()
            .zip(users)
            .map(|(ids, u)| Mutex::new((Some(ids), u)))
            .collect();
        let mut items: Vec<Vec<Item>> = chunks
            .par_iter()
            .map(|(p, r)| {
                let mut ids = {
                    let mut s = shared[*p].lock().unwrap_or_else(PoisonError::into_inner);
                    let all =
                        s.0.as_ref()
                            .expect("a piece is kept until its every chunk copied");
                    let part = all[r.clone()].to_vec();
                    s.1 -= 1;
                    let last = if s.1 == 0 { s.0.take() } else { None };
                    drop(s);
                    drop(last);
                    part
                };
                // Ascending: primitive order is memory order (see `Clusters::new`).
                ids.sort_unstable();
                build_chunk(prims, ids, any_analytic, &joined)
            })
            .collect();
        // The large primitives: a chunk of their own (their collapse groups, say, a wall's two
        // triangles into one leaf).
        if !large.is_empty() {
            items.push(build_chunk(prims, large, any_analytic, &joined));
        }
        let Joined {
            nodes,
            tris,
            analytic,
        } = joined.into_inner().unwrap_or_else(PoisonError::into_inner);
        let items: Vec<Item> = items.into_iter().flatten().collect();
        let bounds = items.iter().fold(Aabb::EMPTY, |a, it| a.union(it.1));
        let mut out = Part {
            nodes,
            leaves: Vec::new(),
            analytic,
        };
        let root = join(&items, &mut out);
        Some(Self::assemble(out.nodes, tris, out.analytic, root, bounds))
    }
}

/// The finished tree's arrays, which each chunk appends its part to when it is done (so that
/// no chunk's part waits for the others: parts freed at once are reused by the next chunk
/// instead of piling up as free memory the allocator keeps). The order of the parts depends on
/// which chunk finishes first; the tree, and so every query's answer, does not.
struct Joined {
    nodes: Vec<Node>,
    tris: Vec<TriBlock>,
    analytic: usize,
}

/// A chunk's primitives: `pieces[p][range]` of [`split`]'s id pieces for `(p, range)`.
type ChunkIds = (usize, std::ops::Range<usize>);

/// Splits `prims` into the large ones (see [`LARGE_AREA`]) and chunks of the rest of at most
/// `chunk` primitives: the pieces of the id list and each chunk's part of them.
fn split<S: PrimitiveSource + ?Sized>(
    prims: &S,
    chunk: usize,
) -> (Vec<u32>, Vec<Vec<u32>>, Vec<ChunkIds>) {
    let half_area = |b: &Aabb| {
        let e = (b.max - b.min).max(Vec3::ZERO);
        e.x * e.y + e.y * e.z + e.z * e.x
    };
    // One read of each primitive: its centroid into a list of the exact size (a filtered
    // parallel collect gathers per-thread pieces and copies them: 2 × 8 MB at 10⁶ that the
    // worker threads' malloc arenas then keep; `vec!` of zeros is fresh zeroed pages), the
    // scene box, and the candidates for the large ones.
    let mut centroids = vec![([0.0f32; 3], 0u32); prims.len()];
    let (scene, large) = centroids
        .par_iter_mut()
        .enumerate()
        .fold(
            || (Aabb::EMPTY, Large::default()),
            |(scene, mut large), (p, c)| {
                let b = prims.get(p as u32).bounds();
                *c = (((b.min + b.max) * 0.5).to_array(), p as u32);
                large.offer(half_area(&b), p as u32);
                (scene.union(b), large)
            },
        )
        .reduce(
            || (Aabb::EMPTY, Large::default()),
            |(sa, la), (sb, lb)| (sa.union(sb), la.merge(lb)),
        );
    let threshold = half_area(&scene) * LARGE_AREA;
    let large = large.above(threshold);
    // The large ones removed, in place and in order.
    if !large.is_empty() {
        for &p in &large {
            centroids[p as usize].1 = u32::MAX;
        }
        centroids.retain(|c| c.1 != u32::MAX);
    }
    let mut ranges = Vec::new();
    kd_split(&mut centroids, 0, chunk, &mut ranges);
    // The ranges tile the list; consecutive ones are grouped into pieces of the id list.
    ranges.sort_unstable_by_key(|r: &std::ops::Range<usize>| r.start);
    let mut pieces = Vec::new();
    let mut chunks = Vec::with_capacity(ranges.len());
    let mut from = 0;
    for (k, r) in ranges.iter().enumerate() {
        chunks.push((pieces.len(), r.start - from..r.end - from));
        if r.end - from >= ID_PIECE || k + 1 == ranges.len() {
            let ids: Vec<u32> = centroids[from..r.end].par_iter().map(|c| c.1).collect();
            pieces.push(ids);
            from = r.end;
        }
    }
    drop(centroids);
    (large, pieces, chunks)
}

/// The candidates for [`split`]'s large primitives, gathered in one pass before the scene box
/// (and so the threshold) is known: a primitive is large only if its box's area exceeds
/// [`LARGE_AREA`] × the scene box's, which is at least any box's seen (a box holds the other),
/// so those at most [`LARGE_AREA`] × the largest area seen are dropped as they come. Of the
/// rest only the [`MAX_LARGE`] first by (area descending, index) can be chosen: a total order,
/// so that the choice does not depend on how rayon grouped the primitives.
#[derive(Default)]
struct Large {
    largest: f32,
    list: Vec<(f32, u32)>,
}

impl Large {
    fn offer(&mut self, area: f32, p: u32) {
        self.largest = self.largest.max(area);
        if area > self.largest * LARGE_AREA {
            self.list.push((area, p));
            if self.list.len() >= 2 * MAX_LARGE {
                self.prune();
            }
        }
    }

    fn merge(mut self, other: Large) -> Large {
        self.largest = self.largest.max(other.largest);
        self.list.extend(other.list);
        self.prune();
        self
    }

    /// Drops the candidates that can no longer be chosen.
    fn prune(&mut self) {
        let floor = self.largest * LARGE_AREA;
        self.list.retain(|c| c.0 > floor);
        if self.list.len() > MAX_LARGE {
            self.list
                .select_nth_unstable_by(MAX_LARGE, |a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
            self.list.truncate(MAX_LARGE);
        }
    }

    /// The chosen primitives (area above `threshold`), ascending.
    fn above(mut self, threshold: f32) -> Vec<u32> {
        self.prune();
        let mut out: Vec<u32> = self
            .list
            .into_iter()
            .filter_map(|(a, p)| (a > threshold).then_some(p))
            .collect();
        out.sort_unstable();
        out
    }
}

/// Splits `c` (at offset `at` of the whole list) at the middle of the longest axis of its
/// centroids' box (one partition pass; at the median when that leaves a side with less than an
/// eighth) until parts have at most `chunk` members; pushes the parts' ranges.
fn kd_split(
    c: &mut [([f32; 3], u32)],
    at: usize,
    chunk: usize,
    out: &mut Vec<std::ops::Range<usize>>,
) {
    if c.len() <= chunk {
        if !c.is_empty() {
            out.push(at..at + c.len());
        }
        return;
    }
    let bounds = |c: &[([f32; 3], u32)]| {
        c.iter().fold(
            ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]),
            |(lo, hi), (p, _)| {
                (
                    [0, 1, 2].map(|a| lo[a].min(p[a])),
                    [0, 1, 2].map(|a| hi[a].max(p[a])),
                )
            },
        )
    };
    let (lo, hi) = if c.len() > 1 << 16 {
        c.par_chunks(1 << 14).map(bounds).reduce(
            || ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]),
            |a, b| {
                (
                    [0, 1, 2].map(|k| a.0[k].min(b.0[k])),
                    [0, 1, 2].map(|k| a.1[k].max(b.1[k])),
                )
            },
        )
    } else {
        bounds(c)
    };
    let ext = [0, 1, 2].map(|a| hi[a] - lo[a]);
    let axis = (0..3)
        .max_by(|&a, &b| ext[a].total_cmp(&ext[b]))
        .unwrap_or(0);
    let n = c.len();
    let balanced = |k: usize| k >= n / 8 && k <= n - n / 8;
    // The middle of the box if that is balanced (counted first, in parallel when large),
    // else the median of a sample of 1024 (one partition pass, where an exact selection took
    // three or four serial passes over the top levels' millions); the exact median only when
    // that too is not balanced (many equal centroids).
    let mut value = lo[axis] + 0.5 * ext[axis];
    let below = if n > 1 << 16 {
        c.par_iter().filter(|p| p.0[axis] < value).count()
    } else {
        c.iter().filter(|p| p.0[axis] < value).count()
    };
    if !balanced(below) {
        let mut sample: Vec<f32> = c
            .iter()
            .step_by((n / 1024).max(1))
            .map(|p| p.0[axis])
            .collect();
        let m = sample.len() / 2;
        sample.select_nth_unstable_by(m, f32::total_cmp);
        value = sample[m];
    }
    let mut mid = partition(c, |p| p.0[axis] < value);
    if !balanced(mid) {
        mid = c.len() / 2;
        // All centroids equal (coincident primitives): any split is as good, the order is kept.
        if ext[axis] > 0.0 {
            c.select_nth_unstable_by(mid, |a, b| a.0[axis].total_cmp(&b.0[axis]));
        }
    }
    let (l, r) = c.split_at_mut(mid);
    let (mut ol, mut or) = (Vec::new(), Vec::new());
    rayon::join(
        || kd_split(l, at, chunk, &mut ol),
        || kd_split(r, at + mid, chunk, &mut or),
    );
    out.extend(ol);
    out.extend(or);
}

/// Reorders `c` so that the members `left` accepts come first; returns how many there are.
fn partition<T>(c: &mut [T], left: impl Fn(&T) -> bool) -> usize {
    let mut k = 0;
    for j in 0..c.len() {
        if left(&c[j]) {
            c.swap(k, j);
            k += 1;
        }
    }
    k
}

/// One chunk's wide subtrees, the up to eight its root would open to, appended to `joined`
/// (their triangle blocks made at once, from the chunk's own list); returns them with their
/// boxes. `ids` ascending.
fn build_chunk<S: PrimitiveSource + ?Sized>(
    src: &S,
    ids: Vec<u32>,
    any_analytic: bool,
    joined: &Mutex<Joined>,
) -> Vec<Item> {
    // The chunk's primitives in a list of their own (under a MB: in cache), indexed locally.
    // Local order is `ids`' order, so the clusters, their order and the tree are those of the
    // whole list's indices; blocks and analytic leaves take the ids from the primitives.
    let prims: &[Primitive] = &ids.iter().map(|&p| src.get(p)).collect::<Vec<_>>();
    drop(ids);
    let clusters = Clusters::new(prims, (0..prims.len() as u32).collect());
    // This tree only groups the primitives into leaves (see `packed`): reinsertion changed
    // those groups' SAH cost by < 0.01% at 10⁶ triangles, for 4% of the load's instructions.
    let bvh2 = binary_tree::<SEARCH_CHUNK>(prims, &clusters);
    let counts = subtree_counts(&bvh2, prims, &clusters, any_analytic);
    let groups = packed(&bvh2, &counts, &clusters);
    drop(counts);
    drop(bvh2);
    drop(clusters);
    let clusters = groups;
    let mut bvh2 = ploc_tree::<SEARCH_CHUNK>(clusters.len(), |g| {
        clusters
            .members(g)
            .iter()
            .fold(Aabb::EMPTY, |b, &p| b.union(prims[p as usize].bounds()))
    });
    obvhs::bvh2::reinsertion::ReinsertionOptimizer::default().run(&mut bvh2, 0.02, None);
    let mut ctx = Ctx {
        counts: subtree_counts(&bvh2, prims, &clusters, any_analytic),
        bvh2: &bvh2,
        prims,
        clusters: &clusters,
        optimal: None,
    };
    ctx.optimal = Some(OptimalCollapse::new(&bvh2, |j| ctx.is_leaf(j)));
    // One wide level's worth: exporting two or three (64, 512 subtrees) measured worse.
    let tops = if ctx.is_leaf(0) { vec![0] } else { ctx.open(0) };
    let mut part = Part::default();
    let items: Vec<Item> = tops
        .into_iter()
        .map(|j| {
            let c = ctx.build(Work::Binary(j), &mut part);
            (c, to_aabb(bvh2.nodes[j].aabb()))
        })
        .collect();
    drop(ctx);
    drop(bvh2);
    drop(clusters);
    let mut j = joined.lock().unwrap_or_else(PoisonError::into_inner);
    let shift = shifter([j.nodes.len(), j.tris.len()]);
    j.nodes.extend(part.nodes.into_iter().map(|mut n| {
        n.child = n.child.map(&shift);
        n
    }));
    j.tris.extend(part.leaves.iter().map(|l| block(prims, l)));
    j.analytic += part.analytic;
    drop(j);
    items.into_iter().map(|(c, b)| (shift(c), b)).collect()
}

/// The primitives of a chunk packed into leaf-sized groups, over which its final tree is built
/// (each group a leaf): the subtrees of its binary tree (`counts` per node, see
/// [`subtree_counts`]) of at most [`PACK_REGION`] triangles, each cut in depth-first order into
/// groups of [`LEAF_TRIS`]. Leaves made of whole subtrees of at most [`LEAF_TRIS`] hold 5.9
/// triangles on average (a block of eight lanes is then 55 bytes per triangle, not 40);
/// measured at 10⁶ triangles, regions of 16 / 24 / 32 / 64 give 6.4 / 6.8 / 7.0 / 7.4 per
/// block, peak RSS −4% / −7% / −9% / −11%, SAH leaf visits +4% / +7% / +9% / +16% (node visits
/// equal): 16 keeps the render as fast. A cluster too large for that (identical boxes) or an
/// analytic primitive is a group of its own.
fn packed(bvh2: &obvhs::bvh2::Bvh2, counts: &[u32], clusters: &Clusters) -> Clusters {
    let mut first = Vec::new();
    let mut members = Vec::with_capacity(clusters.members.len());
    let mut todo = vec![0usize];
    while let Some(i) = todo.pop() {
        let n = &bvh2.nodes[i];
        let big = counts[i] as usize > PACK_REGION;
        if big && n.prim_count == 0 {
            // Left child first.
            todo.extend([n.first_index as usize + 1, n.first_index as usize]);
            continue;
        }
        let start = members.len();
        let mut below = vec![i];
        while let Some(j) = below.pop() {
            let m = &bvh2.nodes[j];
            if m.prim_count == 0 {
                below.extend([m.first_index as usize + 1, m.first_index as usize]);
            } else {
                let (f, c) = (m.first_index as usize, m.prim_count as usize);
                for &cl in &bvh2.primitive_indices[f..f + c] {
                    members.extend_from_slice(clusters.members(cl));
                }
            }
        }
        if big {
            first.push(start as u32);
        } else {
            first.extend((start..members.len()).step_by(LEAF_TRIS).map(|k| k as u32));
        }
    }
    first.push(members.len() as u32);
    Clusters { first, members }
}

/// The wide tree over `items` (subtrees already in `out`): collapsed from a binary SAH tree over
/// their boxes ([`sah_tree`]) as [`Ctx::collapse`] does, a binary leaf being its item. Returns the
/// root.
fn join(items: &[Item], out: &mut Part) -> Child {
    let bvh2 = sah_tree(items);
    let is_leaf = |j: usize| bvh2.nodes[j].prim_count > 0;
    let optimal = OptimalCollapse::new(&bvh2, is_leaf);
    let mut root = EMPTY;
    let mut todo: Vec<(usize, Dst)> = vec![(0, None)];
    while let Some((i, dst)) = todo.pop() {
        let n = &bvh2.nodes[i];
        let c = if is_leaf(i) {
            // PLOC's leaves hold one box each.
            items[bvh2.primitive_indices[n.first_index as usize] as usize].0
        } else {
            let open = optimal.open(&bvh2, i);
            let slot = inner(out, open.iter().map(|&j| to_aabb(bvh2.nodes[j].aabb())));
            todo.extend(open.iter().enumerate().map(|(k, &j)| (j, Some((slot, k)))));
            Child::new(INNER, slot)
        };
        place(out, &mut root, dst, c);
    }
    root
}

/// A binary tree over `items` by the surface-area heuristic with a full sweep (all split
/// positions along each axis, items ordered by their boxes' centres; MacDonald & Booth 1990):
/// the join has a few hundred to a few thousand items, of very different sizes (the chunks' top
/// subtrees and the large primitives), where PLOC's nearest-neighbour merges do worse. As an
/// obvhs tree: leaf k is item k (`primitive_indices` the identity), a node's children adjacent.
fn sah_tree(items: &[Item]) -> obvhs::bvh2::Bvh2 {
    use obvhs::{aabb::Aabb as OAabb, bvh2::node::Bvh2Node};
    let oaabb = |b: Aabb| OAabb::new(b.min.into(), b.max.into());
    let half_area = |b: &Aabb| {
        let e = (b.max - b.min).max(Vec3::ZERO);
        e.x * e.y + e.y * e.z + e.z * e.x
    };
    // Computed once: the sorts below compare them some n log² n times.
    let centres: Vec<Vec3> = items.iter().map(|it| (it.1.min + it.1.max) * 0.5).collect();
    let centre = |k: u32| centres[k as usize];
    let mut order: Vec<u32> = (0..items.len() as u32).collect();
    let mut nodes = vec![Bvh2Node::default()];
    let mut todo = vec![(0usize, 0..order.len())];
    let mut right_areas = vec![0.0f32; order.len()];
    while let Some((i, range)) = todo.pop() {
        let part = &mut order[range.clone()];
        let bounds = part
            .iter()
            .fold(Aabb::EMPTY, |a, &k| a.union(items[k as usize].1));
        if let [k] = part[..] {
            nodes[i] = Bvh2Node::new(oaabb(bounds), 1, k);
            continue;
        }
        // The best (cost, axis, left count). Items of one centre (coincident primitives over
        // many chunks) would tie at every position and make a chain: they split at the median.
        let n = part.len();
        let mut best = (f32::INFINITY, 0usize, n / 2);
        let c0 = centre(part[0]);
        let spread = part.iter().any(|&k| centre(k) != c0);
        for axis in (0..3).filter(|_| spread) {
            part.sort_by(|&a, &b| centre(a)[axis].total_cmp(&centre(b)[axis]));
            let mut acc = Aabb::EMPTY;
            for j in (1..n).rev() {
                acc = acc.union(items[part[j] as usize].1);
                right_areas[j] = half_area(&acc);
            }
            let mut acc = Aabb::EMPTY;
            for j in 1..n {
                acc = acc.union(items[part[j - 1] as usize].1);
                let cost = half_area(&acc) * j as f32 + right_areas[j] * (n - j) as f32;
                if cost < best.0 {
                    best = (cost, axis, j);
                }
            }
        }
        let (_, axis, split) = best;
        part.sort_by(|&a, &b| centre(a)[axis].total_cmp(&centre(b)[axis]));
        let left = nodes.len();
        nodes.extend([Bvh2Node::default(); 2]);
        nodes[i] = Bvh2Node::new(oaabb(bounds), 0, left as u32);
        todo.push((left, range.start..range.start + split));
        todo.push((left + 1, range.start + split..range.end));
    }
    let mut bvh2 = obvhs::bvh2::Bvh2::zeroed(0);
    bvh2.nodes = nodes;
    bvh2.primitive_indices = (0..items.len() as u32).collect();
    bvh2
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The one-pass candidates give the large primitives of the rule itself (area above
    /// `LARGE_AREA` × the scene's, at most `MAX_LARGE` by area then index), however the
    /// primitives are grouped and merged.
    #[test]
    fn large_candidates_choose_as_the_rule_does() {
        let mut s = crate::rng::Sampler::new(3, 0);
        // Many ties (areas on a coarse grid) and more than `MAX_LARGE` above the threshold.
        let areas: Vec<f32> = (0..20_000).map(|_| (s.next_1d() * 200.0).floor()).collect();
        let scene = 64.0 * 150.0;
        let threshold = scene * LARGE_AREA;
        let mut want: Vec<(f32, u32)> = areas
            .iter()
            .enumerate()
            .filter(|(_, a)| **a > threshold)
            .map(|(p, &a)| (a, p as u32))
            .collect();
        want.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        want.truncate(MAX_LARGE);
        let mut want: Vec<u32> = want.into_iter().map(|w| w.1).collect();
        want.sort_unstable();
        assert!(want.len() == MAX_LARGE);
        for group in [1, 7, 1000, 20_000] {
            let got = areas
                .chunks(group)
                .enumerate()
                .map(|(g, part)| {
                    let mut l = Large::default();
                    for (k, &a) in part.iter().enumerate() {
                        l.offer(a, (g * group + k) as u32);
                    }
                    l
                })
                .reduce(Large::merge)
                .unwrap_or_default()
                .above(threshold);
            assert_eq!(got, want, "groups of {group}");
        }
    }
}
