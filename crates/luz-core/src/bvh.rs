//! luz's ray-traversal BVH: an 8-wide tree whose nodes test their eight children's boxes in one
//! AVX instruction per slab, and whose leaves hold up to eight triangles in one SoA block
//! (Wald et al. 2008, "Getting Rid of Packets"; Embree's BVH8 layout). The lane widths are the
//! two type aliases below; the workspace compiles for x86-64-v3 (AVX2, `.cargo/config.toml`).
//!
//! obvhs builds the binary tree (PLOC with reinsertion); [`Bvh::build`] collapses it to eight
//! children per node by opening, at each node, the child of largest surface area until eight are
//! open, and makes a leaf of every subtree of at most [`LEAF_TRIS`] triangles. Large inputs are
//! built in spatial chunks, in parallel, joined by a small SAH tree (`bvh/chunked.rs`); there
//! the wide nodes are chosen for the least SAH cost instead ([`OptimalCollapse`]: a third fewer
//! nodes at 10⁶ triangles, −6% expected node visits).
//!
//! Primitives are of two kinds, triangles (intersected here, Möller–Trumbore over the lanes)
//! and opaque "analytic" primitives that the caller intersects with a closure (spheres,
//! cylinders, disks). Triangle tests do exactly the arithmetic of
//! [`crate::shape::intersect_triangle`] lane by lane, so a hit's t and barycentrics are the same
//! bits as the scalar test's.
//!
//! Traversal is exact for rays starting on a surface: there is no t_min clamp (rays are offset
//! from their surfaces instead, see [`crate::geometry::offset_origin`]), and slab distances are
//! widened by 2γ₃ so that float rounding never culls a box the ray touches (pbrt-v4 §6.8.2).

use crate::geometry::Aabb;
use glam::Vec3;
use wide::{f32x4, f32x8};

mod chunked;
mod packet;

pub use packet::{PACKET, ShadowPacket};

/// Lanes of a node's box test: the children per node.
type NodeLanes = f32x8;
const NODE_W: usize = 8;
/// Lanes of a leaf block's triangle test: the triangles per block.
type TriLanes = f32x8;
const TRI_W: usize = 8;

/// Largest triangle count of a leaf (one SoA block).
pub const LEAF_TRIS: usize = TRI_W;

/// A triangle given as its first vertex and two edges, with the id the caller wants back.
#[derive(Clone, Copy, Debug)]
pub struct TriangleRef {
    pub p0: Vec3,
    pub e1: Vec3,
    pub e2: Vec3,
    pub id: u32,
}

/// A primitive the BVH holds: a triangle, or an opaque primitive the caller intersects (its
/// id below 2³⁰: the tree's analytic leaf holds the id itself).
#[derive(Clone, Copy, Debug)]
pub enum Primitive {
    Triangle(TriangleRef),
    Analytic { bounds: Aabb, id: u32 },
}

/// Where the builder reads its primitives: a list of them, or a scene's shapes read in place
/// (so that a large scene's whole list, 44 bytes per triangle, is never held: the chunked
/// build gathers each chunk's primitives into a small list of its own, and the triangle blocks
/// are made from the source at the end).
pub trait PrimitiveSource: Sync {
    fn len(&self) -> usize;
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Primitive `p` (`p < len()`). Called a few times per primitive, from several threads;
    /// every call returns the same bits.
    fn get(&self, p: u32) -> Primitive;
    /// Whether any primitive is analytic.
    fn any_analytic(&self) -> bool;
}

impl PrimitiveSource for [Primitive] {
    fn len(&self) -> usize {
        <[Primitive]>::len(self)
    }
    fn get(&self, p: u32) -> Primitive {
        self[p as usize]
    }
    fn any_analytic(&self) -> bool {
        any_analytic(self)
    }
}

impl Primitive {
    fn bounds(&self) -> Aabb {
        match self {
            Primitive::Triangle(t) => Aabb::from_points(&[t.p0, t.p0 + t.e1, t.p0 + t.e2]),
            Primitive::Analytic { bounds, .. } => *bounds,
        }
    }
}

/// What a closest-hit query found: the caller's id, t and the triangle's barycentrics (b1, b2)
/// or the analytic primitive's own parameterization.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BvhHit {
    pub t: f32,
    pub id: u32,
    /// Whether `id` names an analytic primitive.
    pub analytic: bool,
    pub u: f32,
    pub v: f32,
    /// What the analytic primitive's closure said about its hit (zeros for triangles): e.g.
    /// which member and primitive of an instanced group.
    pub payload: [u32; 2],
}

/// A hit on an analytic primitive, as the caller's closure reports it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnalyticHit {
    pub t: f32,
    pub u: f32,
    pub v: f32,
    /// Passed on in [`BvhHit::payload`].
    pub payload: [u32; 2],
}

/// [`Bvh::intersect_passable`]'s answer for a ray something stops.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Blocked;

/// What [`Bvh::stats`] reports.
#[derive(Clone, Copy, Debug)]
pub struct BvhStats {
    pub nodes: usize,
    pub tri_blocks: usize,
    pub triangles: usize,
    pub analytic: usize,
    pub depth: usize,
    /// Expected inner-node and leaf visits of a ray through the root box, by the surface-area
    /// heuristic (no early exit).
    pub node_visits: f64,
    pub leaf_visits: f64,
}

/// Four triangles in SoA form. Unused lanes are degenerate (zero edges) and never hit.
#[derive(Clone, Copy)]
#[repr(C, align(16))]
struct TriBlock {
    p0: [TriLanes; 3],
    e1: [TriLanes; 3],
    e2: [TriLanes; 3],
    id: [u32; TRI_W],
}

/// A child reference: the top two bits give the kind.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
struct Child(u32);

const KIND_SHIFT: u32 = 30;
const INNER: u32 = 0;
const TRIS: u32 = 1;
const ANALYTIC: u32 = 2;
const EMPTY: Child = Child(u32::MAX);
const INDEX_MASK: u32 = (1 << KIND_SHIFT) - 1;

impl Child {
    fn new(kind: u32, index: usize) -> Child {
        assert!(index < INDEX_MASK as usize, "BVH too large");
        Child(kind << KIND_SHIFT | index as u32)
    }
    fn kind(self) -> u32 {
        self.0 >> KIND_SHIFT
    }
    fn index(self) -> usize {
        (self.0 & INDEX_MASK) as usize
    }
}

/// Four children's boxes in SoA form: `bounds[0]` the minima, `bounds[1]` the maxima per axis.
/// Empty slots have min = +∞, max = −∞, which the ordered slab test never enters.
#[derive(Clone, Copy)]
#[repr(C, align(16))]
struct Node {
    bounds: [[NodeLanes; 3]; 2],
    child: [Child; NODE_W],
}

pub struct Bvh {
    nodes: Vec<Node>,
    tris: Vec<TriBlock>,
    /// How many analytic leaves the tree has. An `ANALYTIC` child's index is the caller's id of
    /// its primitive (below 2³⁰), not an index into a table: a leaf visit reads no table.
    analytic: usize,
    root: Child,
    bounds: Aabb,
    /// Which traversal stack the tree's depth needs.
    stack: StackSize,
    /// The root is the one inner node, all its children leaves (a scene of a few spheres and a
    /// wall): queries then visit them without a stack ([`Bvh::closest_flat`], [`Bvh::any_flat`]).
    flat: bool,
    /// The root's children are leaves or inner nodes over leaves only (two levels: a scene of
    /// a dozen spheres and a wall): queries visit them without a stack too (the spheres'
    /// closest hits, [`Bvh::closest_flat`], and the quadrics' occlusion, [`Bvh::any_two_level`]).
    two_level: bool,
}

/// The ray as the traversal uses it: origin, direction and reciprocal direction, broadcast to
/// the lanes by each test that uses them (see [`TraversalRay::held`]).
struct TraversalRay {
    o: [f32; 3],
    d: [f32; 3],
    inv_d: [f32; 3],
}

/// The smallest direction component the traversal divides by (see [`TraversalRay::new`]).
const TINY_DIR: f32 = 1e-30;

/// 1 + 2γ₃ with γₙ = nε/(1 − nε), ε = 2⁻²⁴ (pbrt-v4 eq. 6.22): widens a slab's far distance so
/// that rounding in the slab test cannot cull a box the ray touches.
const SLAB_WIDEN: f32 = 1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);

/// Entries of the fixed traversal stacks. The tree pushes at most `NODE_W − 1` entries per
/// level (a shadow ray `NODE_W` at its last level, of which it pops one at once), so a tree of
/// `d` levels needs `(NODE_W − 1)·d + 1` entries. The array is written in full when a query
/// starts (safe Rust has no uninitialized arrays), so shallow trees (a Cornell box's two
/// levels) get the small one: 16 entries are four AVX stores per query, 64 are sixteen. Trees
/// deeper than `STACK / (NODE_W − 1)` (degenerate input: thousands of coincident triangles)
/// use a growable stack instead.
const SMALL_STACK: usize = 16;
const STACK: usize = 64;

/// The traversal stack a tree needs (see [`STACK`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum StackSize {
    Small,
    Full,
    Deep,
}

impl StackSize {
    fn of_depth(depth: usize) -> StackSize {
        match (NODE_W - 1) * depth + 1 {
            n if n <= SMALL_STACK => StackSize::Small,
            n if n <= STACK => StackSize::Full,
            _ => StackSize::Deep,
        }
    }
}

/// The traversal stack: a fixed array for ordinary trees, a `Vec` for degenerate ones.
trait Stack<T: Copy> {
    fn push(&mut self, v: T);
    fn pop(&mut self) -> Option<T>;
}

/// A stack in the caller's array. The array is borrowed, not held: with the array and the
/// length in one struct, the length lived in memory (an aggregate indexed at a variable offset
/// is not split into registers), stored and reloaded at every push and pop.
struct ArrayStack<'a, T, const N: usize> {
    items: &'a mut [T; N],
    len: usize,
}

impl<'a, T: Copy, const N: usize> ArrayStack<'a, T, N> {
    /// Slots are indexed modulo N, a power of two: the tree's depth keeps the length below N
    /// ([`StackSize::of_depth`]), and the mask is one instruction where a bounds check was two.
    const MASK: usize = {
        assert!(N.is_power_of_two());
        N - 1
    };

    /// An empty stack in `items`.
    #[inline(always)]
    fn new(items: &'a mut [T; N]) -> Self {
        ArrayStack { items, len: 0 }
    }
}

impl<T: Copy, const N: usize> Stack<T> for ArrayStack<'_, T, N> {
    #[inline(always)]
    fn push(&mut self, v: T) {
        debug_assert!(self.len < N, "traversal stack overflow");
        self.items[self.len & Self::MASK] = v;
        self.len += 1;
    }
    #[inline(always)]
    fn pop(&mut self) -> Option<T> {
        self.len = self.len.checked_sub(1)?;
        Some(self.items[self.len & Self::MASK])
    }
}

impl<T: Copy> Stack<T> for Vec<T> {
    fn push(&mut self, v: T) {
        Vec::push(self, v);
    }
    fn pop(&mut self) -> Option<T> {
        Vec::pop(self)
    }
}

/// The closest-hit traversal's stack: entries with their entry distances.
trait ClosestStack: Stack<(Child, f32)> {
    /// Pushes the hit children `mask` (three or more) of node `n` (entry distances `tn`) far to
    /// near in [`by_distance`]'s order, all but the nearest, which it returns.
    #[inline(always)]
    fn push_by_distance(&mut self, n: &Node, tn: &[f32; NODE_W], mask: u32) -> Child {
        let (hits, k) = by_distance(n, tn, mask);
        for h in &hits[..k - 1] {
            self.push(*h);
        }
        hits[k - 1].0
    }
}

impl ClosestStack for Vec<(Child, f32)> {}

impl<const N: usize> ClosestStack for ArrayStack<'_, (Child, f32), N> {
    /// [`by_distance`]'s insertion done in the stack's top `NODE_W` slots (no list to copy
    /// from, no bounds check per entry), the nearest left in the slot above the new top. A tree
    /// of depth d holds at most (NODE_W − 1)·(l − 1) entries at a node of level l ≤ d, so the
    /// slots fit the stack [`StackSize::of_depth`] chose.
    #[inline(always)]
    fn push_by_distance(&mut self, n: &Node, tn: &[f32; NODE_W], mut mask: u32) -> Child {
        let top: &mut [(Child, f32); NODE_W] = (&mut self.items[self.len..self.len + NODE_W])
            .try_into()
            .expect("NODE_W slots");
        // `mask` has at most NODE_W bits: every index below is < NODE_W, and the masks
        // `& (NODE_W − 1)` (a power of two) only tell the compiler so.
        let w = NODE_W - 1;
        // The first two in lane order as the insertion places them: the second below the first
        // when strictly farther (`mask` holds three or more).
        let a = mask.trailing_zeros() as usize & w;
        mask &= mask - 1;
        let b = mask.trailing_zeros() as usize & w;
        mask &= mask - 1;
        let (below, above) = if tn[a] < tn[b] { (b, a) } else { (a, b) };
        top[0] = (n.child[below], tn[below]);
        top[1] = (n.child[above], tn[above]);
        let mut k = 2;
        while mask != 0 {
            let i = mask.trailing_zeros() as usize & w;
            mask &= mask - 1;
            let mut j = k & w;
            while j > 0 && top[(j - 1) & w].1 < tn[i] {
                top[j] = top[(j - 1) & w];
                j -= 1;
            }
            top[j] = (n.child[i], tn[i]);
            k += 1;
        }
        self.len += k - 1;
        top[(k - 1) & w].0
    }
}

impl TraversalRay {
    #[inline(always)]
    fn new(o: Vec3, d: Vec3) -> TraversalRay {
        // 1/d as if a component smaller than TINY_DIR in magnitude (a zero one too) were
        // ±TINY_DIR of its sign: 1/d stays finite, so that (bound − o)·(1/d) is ±∞ or finite,
        // never 0·∞ = NaN. Done as 1/d clamped to ±1/TINY_DIR, the same bits: rounding is
        // monotonic, so 1/|d| rounds to at least 1/TINY_DIR where |d| < TINY_DIR (the clamp
        // gives what ±TINY_DIR gave) and to at most it elsewhere (the clamp changes nothing);
        // a NaN stays NaN (min and max return their second operand then; test
        // `clamped_reciprocal_is_the_safe_division`). One 4-lane division (not three: the
        // same bits, division being correctly rounded either way) and two clamps, where
        // making the components safe first took six instructions.
        let d4 = f32x4::from_array([d.x, d.y, d.z, 1.0]);
        let lim = f32x4::splat(1.0 / TINY_DIR);
        let inv = lim
            .fast_min((-lim).fast_max(f32x4::splat(1.0) / d4))
            .to_array();
        TraversalRay {
            o: o.to_array(),
            d: d.to_array(),
            inv_d: [inv[0], inv[1], inv[2]],
        }
    }

    /// `self` as a query holds it: behind a reference the optimizer cannot see through, so
    /// that each test loads and broadcasts the components it uses (one instruction each)
    /// instead of the query broadcasting all nine once, keeping them in registers the tests
    /// need and spilling and reloading them around every test.
    #[inline(always)]
    fn held(&self) -> &TraversalRay {
        std::hint::black_box(self)
    }

    /// Entry distances of the node's boxes (as lanes: a caller that orders none stores none),
    /// and which of them the ray enters before `tmax`.
    ///
    /// Per axis the entry distance is the smaller of the two bounds' distances, the exit the
    /// larger: the same two products as picking the bounds by the ray's octant (rounding is
    /// monotonic, so with 1/d > 0 the lower bound's distance is never the larger, with 1/d < 0
    /// never the smaller), without the octant's per-ray offsets, and with the bounds read
    /// straight from the node. The distances are never NaN (see `TraversalRay::new`), so
    /// NaN-blind min/max do. An empty slot (min = +∞, max = −∞) would span every axis; its
    /// inverted x bounds reject it, as the octant order did.
    #[inline(always)]
    fn slabs(&self, n: &Node, tmax: f32) -> (NodeLanes, u32) {
        let mut tnear = NodeLanes::splat(0.0);
        let mut tfar = NodeLanes::splat(tmax);
        for a in 0..3 {
            let (o, inv_d) = (NodeLanes::splat(self.o[a]), NodeLanes::splat(self.inv_d[a]));
            let t0 = (n.bounds[0][a] - o) * inv_d;
            let t1 = (n.bounds[1][a] - o) * inv_d;
            tnear = tnear.fast_max(t0.fast_min(t1));
            tfar = tfar.fast_min(t0.fast_max(t1));
        }
        let filled = n.bounds[0][0].simd_le(n.bounds[1][0]);
        let hit = tnear.simd_le(tfar * NodeLanes::splat(SLAB_WIDEN)) & filled;
        (tnear, hit.to_bitmask())
    }

    /// Möller–Trumbore on a block's triangles, lane by lane the arithmetic of
    /// `shape::intersect_triangle`: returns (t, b1, b2) per lane and the lanes hit before `tmax`.
    #[inline(always)]
    fn triangles(&self, b: &TriBlock, tmax: f32) -> (TriLanes, TriLanes, TriLanes, TriLanes) {
        moller_trumbore(
            &self.o.map(TriLanes::splat),
            &self.d.map(TriLanes::splat),
            [&b.p0, &b.e1, &b.e2],
            TriLanes::splat(tmax),
        )
    }
}

/// Möller–Trumbore (1997) in eight lanes: lane k's ray (o, d) against lane k's triangle (p0,
/// e1, e2), with the arithmetic of `shape::intersect_triangle`. Which operands are broadcasts is
/// the caller's — one ray against a block's eight triangles, or eight rays against one
/// triangle ([`packet`]) — and products and sums do not depend on their operands' order, so
/// both give the scalar test's bits. Returns (t, b1, b2) per lane and the lanes hit before
/// `tmax`.
#[inline(always)]
fn moller_trumbore(
    o: &[TriLanes; 3],
    d: &[TriLanes; 3],
    [p0, e1, e2]: [&[TriLanes; 3]; 3],
    tmax: TriLanes,
) -> (TriLanes, TriLanes, TriLanes, TriLanes) {
    let [dx, dy, dz] = *d;
    let [e1x, e1y, e1z] = *e1;
    let [e2x, e2y, e2z] = *e2;
    // pv = d × e2
    let pvx = dy * e2z - e2y * dz;
    let pvy = dz * e2x - e2z * dx;
    let pvz = dx * e2y - e2x * dy;
    let det = e1x * pvx + e1y * pvy + e1z * pvz;
    let inv = TriLanes::splat(1.0) / det;
    let tvx = o[0] - p0[0];
    let tvy = o[1] - p0[1];
    let tvz = o[2] - p0[2];
    let b1 = (tvx * pvx + tvy * pvy + tvz * pvz) * inv;
    // qv = tv × e1
    let qvx = tvy * e1z - e1y * tvz;
    let qvy = tvz * e1x - e1z * tvx;
    let qvz = tvx * e1y - e1x * tvy;
    let b2 = (dx * qvx + dy * qvy + dz * qvz) * inv;
    let t = (e2x * qvx + e2y * qvy + e2z * qvz) * inv;
    let zero = TriLanes::splat(0.0);
    let one = TriLanes::splat(1.0);
    // The scalar test's b1 ≥ 0, b1 ≤ 1, b2 ≥ 0 and b1 + b2 ≤ 1 in fewer instructions, the same
    // answers: b1 ≥ 0 and b2 ≥ 0 as min(b1, b2) ≥ 0 (a NaN in either fails b1 + b2 ≤ 1), and
    // b1 ≤ 1 implied, since with b2 ≥ 0, b1 ≤ b1 + b2 after rounding too (rounding is
    // monotonic). The scalar test also rejects det = 0 and non-finite det; these checks imply
    // it: such a det makes 1/det infinite or zero, so b1 is ±∞ or NaN, or b1 = b2 = t = 0.
    let ok =
        b1.fast_min(b2).simd_ge(zero) & (b1 + b2).simd_le(one) & t.simd_gt(zero) & t.simd_lt(tmax);
    (t, b1, b2, ok)
}

impl Bvh {
    /// Builds the tree over `prims`; `None` if there are none.
    ///
    /// At the peak (PLOC) the memory is obvhs' node arrays and morton codes per distinct box
    /// beside `prims`: boxes are recomputed from `prims` where needed rather than kept in a
    /// list, and PLOC's leaves are written straight into its own array.
    pub fn build(prims: &[Primitive]) -> Option<Bvh> {
        Self::build_from(prims)
    }

    /// [`Bvh::build`] over the primitives of `src`. Small inputs are gathered into a list and
    /// built in one piece; large ones in chunks, each gathered on its own (see
    /// [`PrimitiveSource`]). The tree is the one [`Bvh::build`] makes of the same list.
    pub fn build_from<S: PrimitiveSource + ?Sized>(src: &S) -> Option<Bvh> {
        use rayon::prelude::*;
        if src.len() >= chunked::MIN_PRIMS {
            Self::build_chunked_from(src, chunked::CHUNK_PRIMS)
        } else {
            let prims: Vec<Primitive> = (0..src.len() as u32)
                .into_par_iter()
                .map(|p| src.get(p))
                .collect();
            Self::build_split(&prims, PAR_TRIS)
        }
    }

    /// [`Bvh::build`] with subtrees of at most `par_tris` triangles collapsed in parallel.
    fn build_split(prims: &[Primitive], par_tris: u32) -> Option<Bvh> {
        if prims.is_empty() {
            return None;
        }
        let clusters = Clusters::new(prims, (0..prims.len() as u32).collect());
        let mut bvh2 = binary_tree::<SEARCH>(prims, &clusters);
        obvhs::bvh2::reinsertion::ReinsertionOptimizer::default().run(&mut bvh2, 0.02, None);
        let ctx = Ctx {
            counts: subtree_counts(&bvh2, prims, &clusters, any_analytic(prims)),
            bvh2: &bvh2,
            prims,
            clusters: &clusters,
            optimal: None,
        };
        let mut tree = Part::default();
        let root = ctx.collapse(&mut tree, par_tris);
        let bounds = to_aabb(bvh2.nodes[0].aabb());
        drop(ctx);
        drop(bvh2);
        drop(clusters);
        Some(Self::finish(prims, tree, root, bounds))
    }

    /// The finished tree of `tree` (root `root`, box `bounds`). The triangle blocks (the bulk of
    /// the tree's memory) are made only now that the binary trees are freed, from the leaves'
    /// primitive lists, into an array of the exact size.
    fn finish<S: PrimitiveSource + ?Sized>(
        prims: &S,
        tree: Part,
        root: Child,
        bounds: Aabb,
    ) -> Bvh {
        let tris = {
            use rayon::prelude::*;
            tree.leaves.par_iter().map(|l| block(prims, l)).collect()
        };
        drop(tree.leaves);
        Self::assemble(tree.nodes, tris, tree.analytic, root, bounds)
    }

    /// The tree of these arrays. Their spare capacity is left as it is: it takes address space,
    /// not memory, where trimming it would copy the arrays (over-aligned types are reallocated
    /// by a new allocation and a copy).
    fn assemble(
        nodes: Vec<Node>,
        tris: Vec<TriBlock>,
        analytic: usize,
        root: Child,
        bounds: Aabb,
    ) -> Bvh {
        let mut out = Bvh {
            nodes,
            tris,
            analytic,
            root,
            bounds,
            stack: StackSize::Deep,
            flat: false,
            two_level: false,
        };
        let depth = out.depth(root);
        out.stack = StackSize::of_depth(depth);
        out.flat = depth == 1 && root.kind() == INNER;
        out.two_level = depth == 2;
        out
    }

    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Size and expected cost of the tree (for benchmarks and tuning).
    pub fn stats(&self) -> BvhStats {
        let area = |b: &Aabb| {
            let e = (b.max - b.min).max(Vec3::ZERO);
            e.x * e.y + e.y * e.z + e.z * e.x
        };
        let root_area = area(&self.bounds).max(f32::MIN_POSITIVE);
        let mut st = BvhStats {
            nodes: self.nodes.len(),
            tri_blocks: self.tris.len(),
            triangles: self
                .tris
                .iter()
                .map(|b| b.id.iter().filter(|&&i| i != u32::MAX).count())
                .sum(),
            analytic: self.analytic,
            depth: self.depth(self.root),
            node_visits: 0.0,
            leaf_visits: 0.0,
        };
        // Expected visits of a random ray that hits the root box: area ratios (the SAH).
        let mut todo = vec![(self.root, 1.0f32)];
        while let Some((c, p)) = todo.pop() {
            match c.kind() {
                INNER if c != EMPTY => {
                    st.node_visits += p as f64;
                    let n = &self.nodes[c.index()];
                    for k in 0..NODE_W {
                        if n.child[k] == EMPTY {
                            continue;
                        }
                        let b = Aabb {
                            min: Vec3::from_array([0, 1, 2].map(|a| n.bounds[0][a].to_array()[k])),
                            max: Vec3::from_array([0, 1, 2].map(|a| n.bounds[1][a].to_array()[k])),
                        };
                        todo.push((n.child[k], area(&b) / root_area));
                    }
                }
                TRIS | ANALYTIC => st.leaf_visits += p as f64,
                _ => {}
            }
        }
        st
    }

    /// Levels of inner nodes on the longest path from `c` (without recursion: depth is input).
    fn depth(&self, c: Child) -> usize {
        let mut deepest = 0;
        let mut todo = vec![(c, 0usize)];
        while let Some((c, d)) = todo.pop() {
            if c.kind() == INNER && c != EMPTY {
                deepest = deepest.max(d + 1);
                todo.extend(self.nodes[c.index()].child.iter().map(|&k| (k, d + 1)));
            }
        }
        deepest
    }

    /// The closest hit with 0 < t < `tmax` of the ray `o + t·d`; `analytic(id, tmax, any)`
    /// intersects the caller's analytic primitive `id`, returning a hit closer than `tmax` (the
    /// closest one; with `any`, as for [`Bvh::occluded`], any one).
    #[inline]
    pub fn intersect<F>(&self, o: Vec3, d: Vec3, tmax: f32, analytic: F) -> Option<BvhHit>
    where
        F: FnMut(u32, f32, bool) -> Option<AnalyticHit>,
    {
        let fill = (EMPTY, 0.0);
        match self.stack {
            StackSize::Small => self.closest(
                o,
                d,
                tmax,
                analytic,
                ArrayStack::new(&mut [fill; SMALL_STACK]),
            ),
            StackSize::Full => {
                self.closest(o, d, tmax, analytic, ArrayStack::new(&mut [fill; STACK]))
            }
            StackSize::Deep => self.closest(o, d, tmax, analytic, Vec::new()),
        }
    }

    /// [`Bvh::intersect`], in a flat tree by [`Bvh::closest_flat`], and with `TWO_LEVEL` in a
    /// tree of two levels too. For the scene's own sphere and quadric traversals (few
    /// primitives: often flat); the mesh scenes' queries call [`Bvh::intersect`], which does
    /// not test for it (+1.3% instructions of the Cornell box's closest hits when it did). The
    /// quadrics' two-level trees keep the stack (their larger tests inlined at every visit of
    /// the stackless order: straw +0.6%).
    #[inline]
    pub fn intersect_flat_first<const TWO_LEVEL: bool, F>(
        &self,
        o: Vec3,
        d: Vec3,
        tmax: f32,
        analytic: F,
    ) -> Option<BvhHit>
    where
        F: FnMut(u32, f32, bool) -> Option<AnalyticHit>,
    {
        if self.flat {
            self.closest_flat::<false, F>(o, d, tmax, analytic)
        } else if TWO_LEVEL && self.two_level {
            self.closest_flat::<true, F>(o, d, tmax, analytic)
        } else {
            self.intersect(o, d, tmax, analytic)
        }
    }

    /// [`Bvh::occluded`], in a flat tree by [`Bvh::any_flat`] (as [`Bvh::intersect_flat_first`]),
    /// and with `TWO_LEVEL` in a tree of two levels by [`Bvh::any_two_level`]. The spheres'
    /// occlusion keeps the stack there: with the two-level test in the same function, their
    /// flat trees' queries compiled worse (blinn-spheres −0.7%, fully-rough +0.2%).
    #[inline]
    pub fn occluded_flat_first<const TWO_LEVEL: bool, F>(
        &self,
        o: Vec3,
        d: Vec3,
        tmax: f32,
        analytic: F,
    ) -> bool
    where
        F: FnMut(u32, f32, bool) -> Option<AnalyticHit>,
    {
        if self.flat {
            self.any_flat(o, d, tmax, analytic)
        } else if TWO_LEVEL && self.two_level {
            self.any_two_level(o, d, tmax, analytic)
        } else {
            self.occluded(o, d, tmax, analytic)
        }
    }

    /// [`Bvh::intersect`] for a shadow ray that passes some surfaces (null BSDFs, masks) and is
    /// stopped by all others (`blocks(id, analytic, payload)`): `Err(Blocked)` when the traversal
    /// meets a blocker before the closest hit found so far, else the closest hit or `None`. So:
    /// a blocker closer than every passable hit gives `Blocked`; no blocker on the ray gives the
    /// closest (passable) hit; a blocker only beyond the closest passable hit may give either —
    /// both are right for a caller that walks on through passable hits (the blocker stops the
    /// ray then or later). Cheaper than a closest-hit query for blocked rays: the traversal ends
    /// at the first blocker it meets.
    #[inline]
    pub fn intersect_passable<F, P>(
        &self,
        o: Vec3,
        d: Vec3,
        tmax: f32,
        analytic: F,
        blocks: P,
    ) -> Result<Option<BvhHit>, Blocked>
    where
        F: FnMut(u32, f32, bool) -> Option<AnalyticHit>,
        P: Fn(u32, bool, [u32; 2]) -> bool,
    {
        let fill = (EMPTY, 0.0);
        match self.stack {
            StackSize::Small => self.closest_or_blocked::<true, _, _, _>(
                o,
                d,
                tmax,
                analytic,
                blocks,
                ArrayStack::new(&mut [fill; SMALL_STACK]),
            ),
            StackSize::Full => self.closest_or_blocked::<true, _, _, _>(
                o,
                d,
                tmax,
                analytic,
                blocks,
                ArrayStack::new(&mut [fill; STACK]),
            ),
            StackSize::Deep => {
                self.closest_or_blocked::<true, _, _, _>(o, d, tmax, analytic, blocks, Vec::new())
            }
        }
    }

    #[inline(always)]
    fn closest<F, S>(&self, o: Vec3, d: Vec3, tmax: f32, analytic: F, stack: S) -> Option<BvhHit>
    where
        F: FnMut(u32, f32, bool) -> Option<AnalyticHit>,
        S: ClosestStack,
    {
        let never = |_: u32, _: bool, _: [u32; 2]| false;
        match self.closest_or_blocked::<false, _, _, _>(o, d, tmax, analytic, never, stack) {
            Ok(h) => h,
            Err(Blocked) => unreachable!("nothing blocks a closest-hit query"),
        }
    }

    /// The closest hit; with `STOP`, `Err(Blocked)` at the first hit `blocks` accepts.
    #[inline(always)]
    fn closest_or_blocked<const STOP: bool, F, P, S>(
        &self,
        o: Vec3,
        d: Vec3,
        mut tmax: f32,
        mut analytic: F,
        blocks: P,
        mut stack: S,
    ) -> Result<Option<BvhHit>, Blocked>
    where
        F: FnMut(u32, f32, bool) -> Option<AnalyticHit>,
        P: Fn(u32, bool, [u32; 2]) -> bool,
        S: ClosestStack,
    {
        let ray = TraversalRay::new(o, d);
        let ray = ray.held();
        let mut best: Option<BvhHit> = None;
        let mut cur = self.root;
        loop {
            match cur.kind() {
                INNER => {
                    let n = &self.nodes[cur.index()];
                    let (tn, mut mask) = ray.slabs(n, tmax);
                    if mask != 0 {
                        let i = mask.trailing_zeros() as usize;
                        mask &= mask - 1;
                        if mask == 0 {
                            // One child hit (the common case): no ordering to do (and the
                            // distances not stored).
                            cur = n.child[i];
                            continue;
                        }
                        let tn = tn.to_array();
                        let j = mask.trailing_zeros() as usize;
                        mask &= mask - 1;
                        if mask == 0 {
                            // Two children hit (most of the rest): push the farther, go on
                            // with the nearer; at equal distances the lower lane is pushed, as
                            // the insertion below orders them.
                            let (far, near) = if tn[i] < tn[j] { (j, i) } else { (i, j) };
                            stack.push((n.child[far], tn[far]));
                            cur = n.child[near];
                            continue;
                        }
                        // Push the hit children far to near, then continue with the nearest.
                        cur = stack.push_by_distance(n, &tn, mask | 1 << i | 1 << j);
                        continue;
                    }
                }
                _ => self.leaf_hit::<STOP, _, _>(
                    ray,
                    cur,
                    &mut tmax,
                    &mut best,
                    &mut analytic,
                    &blocks,
                )?,
            }
            // Next entry on the stack that is still closer than the best hit.
            loop {
                let Some((c, tn)) = stack.pop() else {
                    return Ok(best);
                };
                if tn <= tmax * SLAB_WIDEN {
                    cur = c;
                    break;
                }
            }
        }
    }

    /// A leaf's part of [`Bvh::closest_or_blocked`]: its hits closer than `tmax` make the best
    /// hit (and `tmax`) nearer; with `STOP`, `Err(Blocked)` at the first hit `blocks` accepts.
    #[inline(always)]
    fn leaf_hit<const STOP: bool, F, P>(
        &self,
        ray: &TraversalRay,
        cur: Child,
        tmax: &mut f32,
        best: &mut Option<BvhHit>,
        analytic: &mut F,
        blocks: &P,
    ) -> Result<(), Blocked>
    where
        F: FnMut(u32, f32, bool) -> Option<AnalyticHit>,
        P: Fn(u32, bool, [u32; 2]) -> bool,
    {
        match cur.kind() {
            TRIS => {
                let b = &self.tris[cur.index()];
                let (t, b1, b2, ok) = ray.triangles(b, *tmax);
                let mask = ok.to_bitmask();
                if STOP {
                    let mut m = mask;
                    while m != 0 {
                        let i = m.trailing_zeros() as usize;
                        m &= m - 1;
                        if blocks(b.id[i], false, [0; 2]) {
                            return Err(Blocked);
                        }
                    }
                }
                if mask != 0 {
                    // The nearest of the lanes hit (all closer than tmax, none NaN); ties
                    // go to the lowest lane. A scan of the (usually one or two) hit lanes,
                    // not `wide`'s `reduce_min`: its shuffles are inline `pshufd`, legacy
                    // SSE amid AVX code, which stalled the core (perf: a tenth of the path
                    // integrator's time on the Cornell box went to the 5% of block tests
                    // with two or more hits).
                    let t = t.to_array();
                    let mut i = mask.trailing_zeros() as usize;
                    let mut rest = mask & (mask - 1);
                    while rest != 0 {
                        let j = rest.trailing_zeros() as usize;
                        rest &= rest - 1;
                        if t[j] < t[i] {
                            i = j;
                        }
                    }
                    *tmax = t[i];
                    *best = Some(BvhHit {
                        t: t[i],
                        id: b.id[i],
                        analytic: false,
                        u: b1.to_array()[i],
                        v: b2.to_array()[i],
                        payload: [0; 2],
                    });
                }
            }
            _ => {
                let id = cur.index() as u32;
                if let Some(h) = analytic(id, *tmax, false)
                    && h.t < *tmax
                {
                    if STOP && blocks(id, true, h.payload) {
                        return Err(Blocked);
                    }
                    *tmax = h.t;
                    *best = Some(BvhHit {
                        t: h.t,
                        id,
                        analytic: true,
                        u: h.u,
                        v: h.v,
                        payload: h.payload,
                    });
                }
            }
        }
        Ok(())
    }

    /// [`Bvh::closest`] in a flat tree ([`Bvh::flat`]; `NESTED` false) or a tree of two levels
    /// ([`Bvh::two_level`]; `NESTED` true): the root's hit children visited in the order the
    /// stack traversal visits them (see [`Bvh::visit_by_distance`]), an inner one's hit leaves
    /// in that order too before the root's next child — the stack's depth-first order, each
    /// entry tested against the best hit where the stack pops it — so the same hit is found
    /// (the same one of equally near hits too), without a stack.
    #[inline(always)]
    fn closest_flat<const NESTED: bool, F>(
        &self,
        o: Vec3,
        d: Vec3,
        mut tmax: f32,
        mut analytic: F,
    ) -> Option<BvhHit>
    where
        F: FnMut(u32, f32, bool) -> Option<AnalyticHit>,
    {
        let ray = TraversalRay::new(o, d);
        let mut best = None;
        let root = &self.nodes[self.root.index()];
        self.visit_by_distance::<NESTED, F>(&ray, root, &mut tmax, &mut best, &mut analytic);
        best
    }

    /// Visits the children of node `n` that the ray enters before `tmax` in the order the stack
    /// traversal visits them — nearest entry first, at equal entries the higher lane first,
    /// each after the first only while its entry is within `tmax` (which the visits lower) —
    /// by [`Bvh::visit_child`].
    #[inline(always)]
    fn visit_by_distance<const NESTED: bool, F>(
        &self,
        ray: &TraversalRay,
        n: &Node,
        tmax: &mut f32,
        best: &mut Option<BvhHit>,
        analytic: &mut F,
    ) where
        F: FnMut(u32, f32, bool) -> Option<AnalyticHit>,
    {
        let (tn, mask) = ray.slabs(n, *tmax);
        if mask == 0 {
            return;
        }
        let i = mask.trailing_zeros() as usize;
        let rest = mask & (mask - 1);
        if rest == 0 {
            // One (the common case): the distances not needed.
            self.visit_child::<NESTED, F>(ray, n.child[i], tmax, best, analytic);
            return;
        }
        let tn = tn.to_array();
        if rest & (rest - 1) == 0 {
            // Two: as the stack traversal, the nearer first, the higher lane at equal entries.
            let j = rest.trailing_zeros() as usize;
            let (far, near) = if tn[i] < tn[j] { (j, i) } else { (i, j) };
            self.visit_child::<NESTED, F>(ray, n.child[near], tmax, best, analytic);
            if tn[far] <= *tmax * SLAB_WIDEN {
                self.visit_child::<NESTED, F>(ray, n.child[far], tmax, best, analytic);
            }
        } else {
            let (hits, k) = by_distance(n, &tn, mask);
            self.visit_child::<NESTED, F>(ray, hits[k - 1].0, tmax, best, analytic);
            // Entries ascend and tmax only falls: past the first too far, all are.
            for &(c, t) in hits[..k - 1].iter().rev() {
                if !(t <= *tmax * SLAB_WIDEN) {
                    break;
                }
                self.visit_child::<NESTED, F>(ray, c, tmax, best, analytic);
            }
        }
    }

    /// A child's visit in [`Bvh::visit_by_distance`]: with `NESTED`, an inner child's children
    /// in their order (all leaves: [`Bvh::two_level`]); else the child is a leaf.
    #[inline(always)]
    fn visit_child<const NESTED: bool, F>(
        &self,
        ray: &TraversalRay,
        c: Child,
        tmax: &mut f32,
        best: &mut Option<BvhHit>,
        analytic: &mut F,
    ) where
        F: FnMut(u32, f32, bool) -> Option<AnalyticHit>,
    {
        if NESTED && c.kind() == INNER {
            self.visit_by_distance::<false, F>(ray, &self.nodes[c.index()], tmax, best, analytic);
        } else {
            // Nothing blocks a closest-hit query.
            let never = |_: u32, _: bool, _: [u32; 2]| false;
            let _ = self.leaf_hit::<false, _, _>(ray, c, tmax, best, analytic, &never);
        }
    }

    /// Whether anything lies on the ray `o + t·d` with 0 < t < `tmax`; `analytic` as for
    /// [`Bvh::intersect`], called with `any` set.
    #[inline]
    pub fn occluded<F>(&self, o: Vec3, d: Vec3, tmax: f32, analytic: F) -> bool
    where
        F: FnMut(u32, f32, bool) -> Option<AnalyticHit>,
    {
        match self.stack {
            StackSize::Small => self.any(
                o,
                d,
                tmax,
                analytic,
                ArrayStack::new(&mut [EMPTY; SMALL_STACK]),
            ),
            StackSize::Full => self.any(o, d, tmax, analytic, ArrayStack::new(&mut [EMPTY; STACK])),
            StackSize::Deep => self.any(o, d, tmax, analytic, Vec::new()),
        }
    }

    #[inline(always)]
    fn any<F, S>(&self, o: Vec3, d: Vec3, tmax: f32, mut analytic: F, mut stack: S) -> bool
    where
        F: FnMut(u32, f32, bool) -> Option<AnalyticHit>,
        S: Stack<Child>,
    {
        let ray = TraversalRay::new(o, d);
        // The tree and the ray held as `TraversalRay::held` holds the ray (the tree's arrays
        // loaded where a visit uses them, not all at the start and spilled), in one.
        let (this, ray) = std::hint::black_box((self, &ray));
        let mut cur = this.root;
        loop {
            match cur.kind() {
                INNER => {
                    let n = &this.nodes[cur.index()];
                    let (_, mut mask) = ray.slabs(n, tmax);
                    while mask != 0 {
                        let i = mask.trailing_zeros() as usize;
                        mask &= mask - 1;
                        // Leaves are tested at once, not pushed: any order of the tests gives
                        // the same answer.
                        let c = n.child[i];
                        if c.kind() == INNER {
                            stack.push(c);
                        } else if this.leaf_blocks(ray, c, tmax, &mut analytic) {
                            return true;
                        }
                    }
                }
                _ => {
                    if this.leaf_blocks(ray, cur, tmax, &mut analytic) {
                        return true;
                    }
                }
            }
            match stack.pop() {
                Some(c) => cur = c,
                None => return false,
            }
        }
    }

    /// Whether leaf `cur` holds a hit closer than `tmax` (a leaf's part of [`Bvh::any`]).
    #[inline(always)]
    fn leaf_blocks<F>(&self, ray: &TraversalRay, cur: Child, tmax: f32, analytic: &mut F) -> bool
    where
        F: FnMut(u32, f32, bool) -> Option<AnalyticHit>,
    {
        match cur.kind() {
            TRIS => ray.triangles(&self.tris[cur.index()], tmax).3.any(),
            // The closure reports only hits closer than tmax (in `any` mode their t need not be
            // computed).
            _ => analytic(cur.index() as u32, tmax, true).is_some(),
        }
    }

    /// [`Bvh::any`] in a flat tree ([`Bvh::flat`]): the root's hit children in lane order (any
    /// order gives the same answer), without a stack.
    #[inline(always)]
    fn any_flat<F>(&self, o: Vec3, d: Vec3, tmax: f32, mut analytic: F) -> bool
    where
        F: FnMut(u32, f32, bool) -> Option<AnalyticHit>,
    {
        let ray = TraversalRay::new(o, d);
        let root = &self.nodes[self.root.index()];
        self.node_blocks(&ray, root, tmax, &mut analytic)
    }

    /// [`Bvh::any`] in a tree of two levels ([`Bvh::two_level`]): the root's hit children in
    /// lane order, an inner one's hit leaves at once, without a stack.
    #[inline(always)]
    fn any_two_level<F>(&self, o: Vec3, d: Vec3, tmax: f32, mut analytic: F) -> bool
    where
        F: FnMut(u32, f32, bool) -> Option<AnalyticHit>,
    {
        let ray = TraversalRay::new(o, d);
        let n = &self.nodes[self.root.index()];
        let (_, mut mask) = ray.slabs(n, tmax);
        while mask != 0 {
            let i = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            let c = n.child[i];
            let blocks = if c.kind() == INNER {
                self.node_blocks(&ray, &self.nodes[c.index()], tmax, &mut analytic)
            } else {
                self.leaf_blocks(&ray, c, tmax, &mut analytic)
            };
            if blocks {
                return true;
            }
        }
        false
    }

    /// Whether a child of node `n` (all its children leaves) holds a hit closer than `tmax`,
    /// its hit children tested in lane order.
    #[inline(always)]
    fn node_blocks<F>(&self, ray: &TraversalRay, n: &Node, tmax: f32, analytic: &mut F) -> bool
    where
        F: FnMut(u32, f32, bool) -> Option<AnalyticHit>,
    {
        let (_, mut mask) = ray.slabs(n, tmax);
        while mask != 0 {
            let i = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            if self.leaf_blocks(ray, n.child[i], tmax, analytic) {
                return true;
            }
        }
        false
    }
}

/// The hit children (`mask`) of node `n` with their entry distances `tn`, sorted by an
/// insertion in lane order, nearest last (at equal distances the higher lane later): the order
/// in which the closest-hit traversal pushes them, and their count.
#[inline(always)]
fn by_distance(n: &Node, tn: &[f32; NODE_W], mut mask: u32) -> ([(Child, f32); NODE_W], usize) {
    let mut hits = [(EMPTY, 0.0f32); NODE_W];
    let mut k = 0;
    while mask != 0 {
        let i = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        // Insertion by distance, nearest last.
        let mut j = k;
        while j > 0 && hits[j - 1].1 < tn[i] {
            hits[j] = hits[j - 1];
            j -= 1;
        }
        hits[j] = (n.child[i], tn[i]);
        k += 1;
    }
    (hits, k)
}

/// Primitives grouped by bit-identical bounds. Duplicated or coincident triangles tie in every
/// merge cost PLOC compares, and obvhs then merges one pair per pass: quadratic time and a
/// chain-shaped tree. So PLOC sees each distinct box once, and the collapse spreads a cluster's
/// members over a balanced subtree ([`Builder::leaf_or_split`]).
struct Clusters {
    /// The members of cluster c are `members[first[c]..first[c + 1]]` (primitive indices).
    first: Vec<u32>,
    members: Vec<u32>,
}

impl Clusters {
    /// The clusters of primitives `ids` (indices into `prims`, ascending), numbered by their
    /// lowest member, members ascending. Hash order is random in space, and every later pass
    /// (PLOC's leaves, the counts, the collapse) reads the clusters and their primitives in this
    /// order; in primitive order (a mesh's triangles come in spatially coherent runs)
    /// neighbouring leaves read neighbouring memory.
    ///
    /// One pass through an open-addressing table of the boxes' bits (linear probing, load at
    /// most ½), where sorting (hash, index) pairs cost ~5× as much: a mesh's quads split along a
    /// diagonal often give both triangles the same box, so there are clusters nearly always.
    fn new(prims: &[Primitive], ids: Vec<u32>) -> Clusters {
        let key = |p: u32| {
            let b = prims[p as usize].bounds();
            let [a, c, d] = b.min.to_array().map(f32::to_bits);
            let [e, f, g] = b.max.to_array().map(f32::to_bits);
            [a, c, d, e, f, g]
        };
        let hash = |k: &[u32; 6]| {
            k.iter().fold(0u64, |h, &v| {
                (h.rotate_left(26) ^ v as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
            })
        };
        let n = ids.len();
        let bits = (2 * n.max(1)).next_power_of_two().trailing_zeros();
        let mask = (1usize << bits) - 1;
        // Per slot: the low half of a box's hash (the slot is from the high bits) and 1 + its
        // cluster (0: empty).
        let mut table = vec![(0u32, 0u32); mask + 1];
        // Each cluster's first member, and the cluster of each of `ids`.
        let mut rep: Vec<u32> = Vec::new();
        let mut of: Vec<u32> = Vec::with_capacity(n);
        for &p in &ids {
            let k = key(p);
            let h = hash(&k);
            // The top bits (`bits` ≥ 1): the best mixed of a multiplicative hash.
            let mut slot = (h >> (64 - bits)) as usize;
            let tag = h as u32;
            let c = loop {
                let (st, sc) = table[slot];
                if sc == 0 {
                    rep.push(p);
                    table[slot] = (tag, rep.len() as u32);
                    break rep.len() as u32 - 1;
                }
                if st == tag && key(rep[sc as usize - 1]) == k {
                    break sc - 1;
                }
                slot = (slot + 1) & mask;
            };
            of.push(c);
        }
        drop(table);
        if rep.len() == n {
            // All singletons: cluster c is primitive `ids[c]`.
            let n = n as u32;
            return Clusters {
                first: (0..=n).collect(),
                members: ids,
            };
        }
        // A counting sort of `ids` by cluster (stable: members stay ascending).
        let mut first = vec![0u32; rep.len() + 1];
        for &c in &of {
            first[c as usize + 1] += 1;
        }
        for c in 0..rep.len() {
            first[c + 1] += first[c];
        }
        let mut next = first.clone();
        let mut members = vec![0u32; n];
        for (&p, &c) in ids.iter().zip(&of) {
            members[next[c as usize] as usize] = p;
            next[c as usize] += 1;
        }
        Clusters { first, members }
    }

    fn len(&self) -> u32 {
        self.first.len() as u32 - 1
    }

    fn members(&self, c: u32) -> &[u32] {
        &self.members[self.first[c as usize] as usize..self.first[c as usize + 1] as usize]
    }
}

/// obvhs' PLOC over the clusters' boxes, one leaf per cluster (a leaf's `first_index` indexes
/// `primitive_indices`, the identity, so it is the cluster), with search distance `D`. The
/// leaves are written straight into the builder's node array rather than passed as a list of
/// boxes that PLOC would copy.
fn binary_tree<const D: usize>(prims: &[Primitive], clusters: &Clusters) -> obvhs::bvh2::Bvh2 {
    ploc_tree::<D>(clusters.len(), |c| {
        prims[clusters.members(c)[0] as usize].bounds()
    })
}

/// PLOC's search distance in the one-piece build: obvhs' `PlocSearchDistance::Low`.
const SEARCH: usize = 6;

/// Leaves up to this many are made serially in [`ploc_tree`] (a chunk of the chunked build is
/// one task already, where rayon's splitting only adds overhead).
const SERIAL_LEAVES: u32 = 1 << 15;

/// obvhs' PLOC over `n` leaves, leaf `c` of box `box_of(c)` with `first_index` c, search
/// distance `D` (1 for the first two passes, as `PlocBuilder::build` with a threshold of 2).
fn ploc_tree<const D: usize>(n: u32, box_of: impl Fn(u32) -> Aabb + Sync) -> obvhs::bvh2::Bvh2 {
    use obvhs::{aabb::Aabb as OAabb, bvh2::node::Bvh2Node};
    use rayon::prelude::*;
    let leaf = |c: u32| {
        let b = box_of(c);
        Bvh2Node::new(OAabb::new(b.min.into(), b.max.into()), 1, c)
    };
    let mut ploc = obvhs::ploc::PlocBuilder::new();
    ploc.current_nodes = if n > SERIAL_LEAVES {
        (0..n).into_par_iter().map(leaf).collect()
    } else {
        (0..n).map(leaf).collect()
    };
    // The union is exact: the same box in either order.
    let total = ploc
        .current_nodes
        .iter()
        .fold(OAabb::empty(), |a, n| a.union(n.aabb()));
    let mut bvh2 = obvhs::bvh2::Bvh2::zeroed(0);
    bvh2.reset_for_reuse(n as usize, Some((0..n).collect()));
    ploc.build_ploc_from_leaves::<D, false>(&mut bvh2, total, obvhs::ploc::SortPrecision::U64, 2);
    bvh2
}

/// Whether any of `prims` is analytic.
fn any_analytic(prims: &[Primitive]) -> bool {
    use rayon::prelude::*;
    prims
        .par_iter()
        .any(|p| matches!(p, Primitive::Analytic { .. }))
}

fn to_aabb(b: &obvhs::aabb::Aabb) -> Aabb {
    Aabb {
        min: b.min.into(),
        max: b.max.into(),
    }
}

/// Per binary node: its triangle count, saturated to `u32::MAX` if it holds an analytic
/// primitive (triangle ids are `u32`, so a real count never reaches it).
fn subtree_counts(
    bvh2: &obvhs::bvh2::Bvh2,
    prims: &[Primitive],
    clusters: &Clusters,
    any_analytic: bool,
) -> Vec<u32> {
    use rayon::prelude::*;
    let weight = |c: &u32| -> u32 {
        let m = clusters.members(*c);
        if !any_analytic {
            return m.len() as u32;
        }
        m.iter()
            .map(|&p| match prims[p as usize] {
                Primitive::Triangle(_) => 1,
                Primitive::Analytic { .. } => u32::MAX,
            })
            .fold(0, u32::saturating_add)
    };
    let mut counts: Vec<u32> = bvh2
        .nodes
        .par_iter()
        .map(|n| {
            let (first, count) = (n.first_index as usize, n.prim_count as usize);
            if n.prim_count == 0 {
                0
            } else {
                bvh2.primitive_indices[first..first + count]
                    .iter()
                    .map(weight)
                    .fold(0, u32::saturating_add)
            }
        })
        .collect();
    // Inner nodes children first: the reverse of a depth-first order, which puts children after
    // their parent (reinsertion leaves no index order to rely on).
    let mut order = Vec::with_capacity(bvh2.nodes.len());
    let mut todo = vec![0u32];
    while let Some(i) = todo.pop() {
        let n = &bvh2.nodes[i as usize];
        if n.prim_count == 0 {
            order.push(i);
            todo.extend([n.first_index, n.first_index + 1]);
        }
    }
    for &i in order.iter().rev() {
        let f = bvh2.nodes[i as usize].first_index as usize;
        counts[i as usize] = counts[f].saturating_add(counts[f + 1]);
    }
    counts
}

/// A piece of the wide tree still to build: the subtree under a binary node, or a list of
/// primitives (part of a cluster).
enum Work {
    Binary(usize),
    Prims(Vec<u32>),
}

/// Where a built child's reference goes: a slot (node, lane) of the output, or the root.
type Dst = Option<(usize, usize)>;

/// Subtrees of at most this many triangles are collapsed as separate rayon tasks, each into
/// arrays of its own that are appended afterwards (a few dozen tasks at 10⁶ triangles).
const PAR_TRIS: u32 = 1 << 14;

/// What the collapse of obvhs' binary tree reads; iterative throughout, since the depth comes
/// from the input.
struct Ctx<'a> {
    bvh2: &'a obvhs::bvh2::Bvh2,
    prims: &'a [Primitive],
    clusters: &'a Clusters,
    /// See [`subtree_counts`].
    counts: Vec<u32>,
    /// The inner nodes chosen by [`OptimalCollapse`]; `None`: opened greedily
    /// ([`open_largest`]), as in the one-piece build of smaller inputs.
    optimal: Option<OptimalCollapse>,
}

/// A wide tree (or subtree) being built: its nodes, analytic ids, and its triangle leaves as
/// lists of primitive indices (`u32::MAX` in unused lanes), 32 bytes each where the finished
/// block takes 320.
#[derive(Default)]
struct Part {
    nodes: Vec<Node>,
    leaves: Vec<[u32; TRI_W]>,
    /// How many analytic leaves (see [`Bvh::analytic`]).
    analytic: usize,
}

fn place(out: &mut Part, root: &mut Child, dst: Dst, c: Child) {
    match dst {
        Some((n, k)) => out.nodes[n].child[k] = c,
        None => *root = c,
    }
}

impl Ctx<'_> {
    fn children(&self, i: usize) -> Option<[usize; 2]> {
        let n = &self.bvh2.nodes[i];
        (n.prim_count == 0).then(|| [n.first_index as usize, n.first_index as usize + 1])
    }

    /// The primitives of binary leaf `i` (the members of its clusters).
    fn leaf_prims(&self, i: usize) -> impl Iterator<Item = u32> + '_ {
        let n = &self.bvh2.nodes[i];
        self.bvh2.primitive_indices[n.first_index as usize..(n.first_index + n.prim_count) as usize]
            .iter()
            .flat_map(|&c| self.clusters.members(c).iter().copied())
    }

    /// Whether binary node `i` becomes a leaf of the wide tree.
    fn is_leaf(&self, i: usize) -> bool {
        self.counts[i] as usize <= LEAF_TRIS || self.children(i).is_none()
    }

    /// Builds the wide tree into `out` and returns its root: the levels above subtrees of at
    /// most `par_tris` triangles here, those subtrees in parallel. Each subtree is built
    /// exactly as a serial build would (the shape of the tree does not depend on the split),
    /// and appended with its indices shifted.
    fn collapse(&self, out: &mut Part, par_tris: u32) -> Child {
        use rayon::prelude::*;
        let mut root = EMPTY;
        let mut tasks: Vec<Work> = Vec::new();
        let mut dsts: Vec<Dst> = Vec::new();
        let mut todo: Vec<(Work, Dst)> = vec![(Work::Binary(0), None)];
        while let Some((w, dst)) = todo.pop() {
            match w {
                Work::Binary(i) if !self.is_leaf(i) && self.counts[i] > par_tris => {
                    let c = self.expand(i, out, &mut todo);
                    place(out, &mut root, dst, c);
                }
                w => {
                    tasks.push(w);
                    dsts.push(dst);
                }
            }
        }
        let parts: Vec<(Part, Child)> = tasks
            .into_par_iter()
            .map(|w| {
                let mut part = Part::default();
                let c = self.build(w, &mut part);
                (part, c)
            })
            .collect();
        // Reserved exactly; each part is freed as soon as it is copied.
        out.nodes
            .reserve_exact(parts.iter().map(|p| p.0.nodes.len()).sum());
        out.leaves
            .reserve_exact(parts.iter().map(|p| p.0.leaves.len()).sum());
        for ((part, c), dst) in parts.into_iter().zip(dsts) {
            let c = append(out, part, c);
            place(out, &mut root, dst, c);
        }
        root
    }

    /// Builds the wide tree of `w` into `out`; returns its root.
    fn build(&self, w: Work, out: &mut Part) -> Child {
        let mut root = EMPTY;
        let mut todo: Vec<(Work, Dst)> = vec![(w, None)];
        // The primitives of a leaf of at most `LEAF_TRIS` triangles (nearly every leaf): one
        // list for them all, not one per leaf.
        let (mut ids, mut below) = (Vec::new(), Vec::new());
        while let Some((w, dst)) = todo.pop() {
            let c = match w {
                Work::Binary(i) if !self.is_leaf(i) => self.expand(i, out, &mut todo),
                // (A count of at most `LEAF_TRIS` is of triangles only: see `subtree_counts`.)
                Work::Binary(i) if self.counts[i] as usize <= LEAF_TRIS => {
                    self.subtree_prims_into(i, &mut ids, &mut below);
                    self.leaf(&ids, out)
                }
                Work::Binary(i) => self.leaf_or_split(self.subtree_prims(i), out, &mut todo),
                Work::Prims(ids) => self.leaf_or_split(ids, out, &mut todo),
            };
            place(out, &mut root, dst, c);
        }
        root
    }

    /// The primitives under binary node `i`.
    fn subtree_prims(&self, i: usize) -> Vec<u32> {
        let (mut ids, mut below) = (Vec::new(), Vec::new());
        self.subtree_prims_into(i, &mut ids, &mut below);
        ids
    }

    /// [`Ctx::subtree_prims`] into `ids` (cleared first), with `below` as the stack.
    fn subtree_prims_into(&self, i: usize, ids: &mut Vec<u32>, below: &mut Vec<usize>) {
        ids.clear();
        below.clear();
        below.push(i);
        while let Some(j) = below.pop() {
            match self.children(j) {
                Some(c) => below.extend(c),
                None => ids.extend(self.leaf_prims(j)),
            }
        }
    }

    /// The inner node of binary node `i` (not a wide leaf): its children are queued on `todo`.
    fn expand(&self, i: usize, out: &mut Part, todo: &mut Vec<(Work, Dst)>) -> Child {
        let open = self.open(i);
        let slot = inner(
            out,
            open.iter().map(|&j| to_aabb(self.bvh2.nodes[j].aabb())),
        );
        todo.extend(
            open.iter()
                .enumerate()
                .map(|(k, &j)| (Work::Binary(j), Some((slot, k)))),
        );
        Child::new(INNER, slot)
    }

    /// A leaf of `ids` if they fit one (one analytic primitive, or up to [`LEAF_TRIS`]
    /// triangles); otherwise (the members of a large cluster of identical boxes) an inner node
    /// over `NODE_W` equal parts of them, queued on `todo`: a balanced tree of depth log₈ n.
    fn leaf_or_split(&self, ids: Vec<u32>, out: &mut Part, todo: &mut Vec<(Work, Dst)>) -> Child {
        let all_tris = ids
            .iter()
            .all(|&p| matches!(self.prims[p as usize], Primitive::Triangle(_)));
        if ids.len() == 1 || (all_tris && ids.len() <= LEAF_TRIS) {
            return self.leaf(&ids, out);
        }
        // Parts of a whole number of full subtrees, so that the leaves are full.
        let mut part = if all_tris { LEAF_TRIS } else { 1 };
        while part * NODE_W < ids.len() {
            part *= NODE_W;
        }
        let parts: Vec<Vec<u32>> = ids.chunks(part).map(<[u32]>::to_vec).collect();
        let boxes: Vec<Aabb> = parts
            .iter()
            .map(|part| {
                part.iter().fold(Aabb::EMPTY, |b, &p| {
                    b.union(self.prims[p as usize].bounds())
                })
            })
            .collect();
        let slot = inner(out, boxes.into_iter());
        todo.extend(
            parts
                .into_iter()
                .enumerate()
                .map(|(k, part)| (Work::Prims(part), Some((slot, k)))),
        );
        Child::new(INNER, slot)
    }

    /// The up to `NODE_W` binary nodes under inner node `i` that become its children in the wide
    /// tree (see [`open_largest`]).
    fn open(&self, i: usize) -> Vec<usize> {
        match &self.optimal {
            Some(o) => o.open(self.bvh2, i),
            None => open_largest(self.bvh2, i, |j| self.is_leaf(j)),
        }
    }

    /// The leaf of `ids`: one analytic primitive, or up to [`LEAF_TRIS`] triangles (whose
    /// block [`block`] makes at the end).
    fn leaf(&self, ids: &[u32], out: &mut Part) -> Child {
        if let [p] = ids[..]
            && let Primitive::Analytic { id, .. } = self.prims[p as usize]
        {
            out.analytic += 1;
            return Child::new(ANALYTIC, id as usize);
        }
        let mut l = [u32::MAX; TRI_W];
        l[..ids.len()].copy_from_slice(ids);
        out.leaves.push(l);
        Child::new(TRIS, out.leaves.len() - 1)
    }
}

/// The up to `NODE_W` nodes of `bvh2` under inner node `i` that become its children in the wide
/// tree: the largest (by surface area) node that is not a wide leaf (`is_leaf`) is opened until
/// there are `NODE_W`.
fn open_largest(bvh2: &obvhs::bvh2::Bvh2, i: usize, is_leaf: impl Fn(usize) -> bool) -> Vec<usize> {
    let children = |j: usize| {
        let n = &bvh2.nodes[j];
        (n.prim_count == 0).then(|| [n.first_index as usize, n.first_index as usize + 1])
    };
    let mut open: Vec<usize> = children(i).into_iter().flatten().collect();
    while open.len() < NODE_W {
        let largest = open
            .iter()
            .enumerate()
            .filter(|(_, j)| !is_leaf(**j))
            .max_by(|a, b| {
                let area = |j: usize| bvh2.nodes[j].aabb().half_area();
                area(*a.1).total_cmp(&area(*b.1))
            })
            .map(|(k, _)| k);
        let Some(k) = largest else { break };
        let j = open.swap_remove(k);
        open.extend(children(j).into_iter().flatten());
    }
    open
}

/// Which nodes of a binary tree become the wide tree's inner nodes, chosen for the least SAH
/// cost by dynamic programming over the binary tree (Ylitie et al. 2017, "Efficient Incoherent
/// Ray Traversal on GPUs Through Compressed Wide BVHs", §3.1), where [`open_largest`] opens
/// greedily from the top and leaves the bottom nodes with two or three children. The leaves are
/// given (`is_leaf`), so their SAH term is fixed and the cost minimised is the sum of the inner
/// nodes' surface areas: the expected inner-node visits.
struct OptimalCollapse {
    /// Per binary node and `i` in 1..=[`NODE_W`] (index `i - 1`), how its subtree is best
    /// covered by at most `i` wide children: 0 as one (itself), else `k`, the left child's
    /// subtree by at most `k` and the right's by at most `i - k`.
    choice: Vec<[u8; NODE_W]>,
}

impl OptimalCollapse {
    fn new(bvh2: &obvhs::bvh2::Bvh2, is_leaf: impl Fn(usize) -> bool) -> OptimalCollapse {
        let nodes = &bvh2.nodes;
        // Children after their parent (depth first), so the reverse has children first.
        let mut order = Vec::with_capacity(nodes.len());
        let mut todo = vec![0usize];
        while let Some(i) = todo.pop() {
            order.push(i);
            if !is_leaf(i) && nodes[i].prim_count == 0 {
                let f = nodes[i].first_index as usize;
                todo.extend([f, f + 1]);
            }
        }
        // cost[i][j - 1]: the least cost of covering node i's subtree by at most j children.
        let mut cost = vec![[0.0f32; NODE_W]; nodes.len()];
        let mut choice = vec![[0u8; NODE_W]; nodes.len()];
        for &i in order.iter().rev() {
            if is_leaf(i) || nodes[i].prim_count > 0 {
                continue; // a leaf: one child, of fixed cost (0 here)
            }
            let f = nodes[i].first_index as usize;
            let (l, r) = (cost[f], cost[f + 1]);
            // split[j - 1]: the best cover by at most j ≥ 2 children shared between the two.
            let mut split = [(f32::INFINITY, 0u8); NODE_W];
            for j in 2..=NODE_W {
                for k in 1..j {
                    let c = l[k - 1] + r[j - k - 1];
                    if c < split[j - 1].0 {
                        split[j - 1] = (c, k as u8);
                    }
                }
            }
            // As one child: a wide node here, over the best cover by eight.
            let one = nodes[i].aabb().half_area() + split[NODE_W - 1].0;
            let mut c = [one; NODE_W];
            let mut ch = [0u8; NODE_W];
            for j in 2..=NODE_W {
                if split[j - 1].0 <= one {
                    c[j - 1] = split[j - 1].0;
                    ch[j - 1] = split[j - 1].1;
                }
            }
            // The wide node's own split by eight (used when it is one), kept in slot 0.
            ch[0] = split[NODE_W - 1].1;
            cost[i] = c;
            choice[i] = ch;
        }
        OptimalCollapse { choice }
    }

    /// The children of the wide node at binary inner node `i`: its subtree covered by at most
    /// [`NODE_W`] children at least cost.
    fn open(&self, bvh2: &obvhs::bvh2::Bvh2, i: usize) -> Vec<usize> {
        let mut out = Vec::with_capacity(NODE_W);
        let f = bvh2.nodes[i].first_index as usize;
        let k = self.choice[i][0] as usize;
        let mut todo = vec![(f + 1, NODE_W - k), (f, k)];
        while let Some((j, n)) = todo.pop() {
            let c = self.choice[j][n - 1] as usize;
            if n == 1 || c == 0 {
                out.push(j);
            } else {
                let f = bvh2.nodes[j].first_index as usize;
                todo.extend([(f + 1, n - c), (f, c)]);
            }
        }
        out
    }
}

/// The SoA block of a leaf's triangles (indices into `prims`).
fn block<S: PrimitiveSource + ?Sized>(prims: &S, leaf: &[u32; TRI_W]) -> TriBlock {
    let zero = TriLanes::splat(0.0);
    let mut b = TriBlock {
        p0: [zero; 3],
        e1: [zero; 3],
        e2: [zero; 3],
        id: [u32::MAX; TRI_W],
    };
    for (k, &p) in leaf.iter().take_while(|&&p| p != u32::MAX).enumerate() {
        let Primitive::Triangle(t) = prims.get(p) else {
            unreachable!("a leaf of several primitives holds triangles only")
        };
        for a in 0..3 {
            b.p0[a].as_mut_array()[k] = t.p0[a];
            b.e1[a].as_mut_array()[k] = t.e1[a];
            b.e2[a].as_mut_array()[k] = t.e2[a];
        }
        b.id[k] = t.id;
    }
    b
}

/// A new inner node of `out` with children of bounds `boxes` (up to `NODE_W`); returns its index.
fn inner(out: &mut Part, boxes: impl Iterator<Item = Aabb>) -> usize {
    let mut node = Node {
        bounds: [
            [NodeLanes::splat(f32::INFINITY); 3],
            [NodeLanes::splat(f32::NEG_INFINITY); 3],
        ],
        child: [EMPTY; NODE_W],
    };
    for (k, b) in boxes.enumerate() {
        for a in 0..3 {
            node.bounds[0][a].as_mut_array()[k] = b.min[a];
            node.bounds[1][a].as_mut_array()[k] = b.max[a];
        }
    }
    out.nodes.push(node);
    out.nodes.len() - 1
}

/// Appends a separately built subtree (`part`, root `c`) to `out`, shifting its references by
/// where its arrays land; returns its root's reference in `out`.
fn append(out: &mut Part, part: Part, c: Child) -> Child {
    let shift = append_part(out, part);
    shift(c)
}

/// Appends a separately built part to `out`; returns the map of its references to `out`'s.
fn append_part(out: &mut Part, part: Part) -> impl Fn(Child) -> Child + use<> {
    let shift = shifter([out.nodes.len(), out.leaves.len()]);
    out.nodes.extend(part.nodes.into_iter().map(|mut n| {
        n.child = n.child.map(shift);
        n
    }));
    out.leaves.extend_from_slice(&part.leaves);
    out.analytic += part.analytic;
    shift
}

/// The map of a part's references to those of arrays it is appended to at offsets `off`
/// (inner nodes, triangle leaves; an analytic leaf's index is its primitive's id, unchanged).
fn shifter(off: [usize; 2]) -> impl Fn(Child) -> Child + Copy {
    move |c: Child| {
        if c == EMPTY || c.kind() == ANALYTIC {
            c
        } else {
            Child::new(c.kind(), c.index() + off[c.kind() as usize])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Sampler;
    use crate::shape::intersect_triangle;

    fn random_tris(n: usize, seed: u64) -> Vec<TriangleRef> {
        let mut s = Sampler::new(seed, 0);
        let mut v = |scale: f32| {
            Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * scale - Vec3::splat(scale / 2.0)
        };
        (0..n)
            .map(|i| {
                let p0 = v(10.0);
                TriangleRef {
                    p0,
                    e1: v(1.0),
                    e2: v(1.0),
                    id: i as u32,
                }
            })
            .collect()
    }

    /// Brute force over all triangles, first-found wins ties (as the BVH's lanes do not promise).
    fn brute(tris: &[TriangleRef], o: Vec3, d: Vec3) -> Option<(f32, u32)> {
        let mut best: Option<(f32, u32)> = None;
        for t in tris {
            let tmax = best.map_or(f32::INFINITY, |b| b.0);
            if let Some((th, _, _)) = intersect_triangle(o, d, t.p0, t.e1, t.e2, tmax) {
                best = Some((th, t.id));
            }
        }
        best
    }

    #[test]
    fn closest_hits_and_occlusion_match_brute_force() {
        for (n, seed) in [(1, 1), (3, 2), (5, 3), (64, 4), (2000, 5)] {
            let tris = random_tris(n, seed);
            let prims: Vec<Primitive> = tris.iter().map(|t| Primitive::Triangle(*t)).collect();
            let bvh = Bvh::build(&prims).unwrap();
            let mut s = Sampler::new(99, seed);
            for _ in 0..2000 {
                let o = Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * 16.0 - Vec3::splat(8.0);
                let d = crate::sampling::square_to_uniform_sphere(s.next_2d());
                let want = brute(&tris, o, d);
                let got = bvh.intersect(o, d, f32::INFINITY, |_, _, _| None);
                assert_eq!(got.map(|h| h.t), want.map(|w| w.0), "n={n} o={o} d={d}");
                if let (Some(g), Some(w)) = (got, want) {
                    // Same t: the same triangle unless two share that distance.
                    let tw = tris[g.id as usize];
                    assert!(
                        intersect_triangle(o, d, tw.p0, tw.e1, tw.e2, f32::INFINITY)
                            .is_some_and(|h| h.0 == w.0)
                    );
                    for tmax in [w.0 * 0.999, w.0 * 1.001] {
                        assert_eq!(
                            bvh.occluded(o, d, tmax, |_, _, _| None),
                            tmax > w.0,
                            "n={n} tmax={tmax} t={}",
                            w.0
                        );
                    }
                } else {
                    assert!(!bvh.occluded(o, d, f32::INFINITY, |_, _, _| None));
                }
            }
        }
    }

    /// The octant-ordered slab test (each axis's entry bound picked by the sign of 1/d), lane
    /// by lane in scalar arithmetic: what `TraversalRay::slabs` must agree with bit for bit.
    fn ordered_slabs(o: Vec3, d: Vec3, n: &Node, tmax: f32) -> ([f32; NODE_W], u32) {
        let inv = TraversalRay::new(o, d).inv_d;
        let (mut tn, mut mask) = ([0.0f32; NODE_W], 0);
        for (k, tn) in tn.iter_mut().enumerate() {
            let mut tfar = tmax;
            for a in 0..3 {
                let near = (inv[a] < 0.0) as usize;
                let b = |side: usize| n.bounds[side][a].to_array()[k];
                *tn = tn.max((b(near) - o[a]) * inv[a]);
                tfar = tfar.min((b(near ^ 1) - o[a]) * inv[a]);
            }
            mask |= ((*tn <= tfar * SLAB_WIDEN) as u32) << k;
        }
        (tn, mask)
    }

    /// `TraversalRay::new`'s clamped 1/d gives, bit for bit, 1/d of d with its components below
    /// `TINY_DIR` in magnitude made ±`TINY_DIR`: zeros of both signs, subnormals, values around
    /// `TINY_DIR`, ordinary ones, infinities and NaN.
    #[test]
    fn clamped_reciprocal_is_the_safe_division() {
        let t = TINY_DIR;
        let mut values = vec![
            0.0,
            f32::MIN_POSITIVE,
            1e-40,
            1e-45,
            t,
            t * 0.5,
            t * 2.0,
            f32::from_bits(t.to_bits() - 1),
            f32::from_bits(t.to_bits() + 1),
            1e-20,
            0.3,
            1.0,
            3e5,
            f32::MAX,
            f32::INFINITY,
        ];
        // Bit patterns of every exponent (xorshift32).
        let mut x = 0x9e37_79b9u32;
        values.extend((0..4000).map(|_| {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            f32::from_bits(x & 0x7fff_ffff)
        }));
        for v in values.iter().flat_map(|&v| [v, -v]).chain([f32::NAN]) {
            let safe = if v.abs() < t { t.copysign(v) } else { v };
            let want = 1.0 / safe;
            let got = TraversalRay::new(Vec3::ZERO, Vec3::new(v, 1.0, v)).inv_d;
            for g in [got[0], got[2]] {
                assert!(
                    g.to_bits() == want.to_bits(),
                    "d = {v:e}: {g:e} != {want:e}"
                );
            }
        }
    }

    #[test]
    fn slab_test_matches_the_octant_ordered_test() {
        let mut s = Sampler::new(7, 1);
        let mut hits = 0;
        for i in 0..20_000 {
            // Boxes near the origin: some flat on an axis, some slots empty.
            let (mut lo, mut hi) = ([[0.0f32; NODE_W]; 3], [[0.0f32; NODE_W]; 3]);
            for k in 0..NODE_W {
                let empty = s.next_1d() < 0.25;
                for a in 0..3 {
                    let c = s.next_1d() * 8.0 - 4.0;
                    let h = if s.next_1d() < 0.2 {
                        0.0
                    } else {
                        s.next_1d() * 4.0
                    };
                    (lo[a][k], hi[a][k]) = if empty {
                        (f32::INFINITY, f32::NEG_INFINITY)
                    } else {
                        (c - h, c + h)
                    };
                }
            }
            let n = Node {
                bounds: [lo.map(NodeLanes::from), hi.map(NodeLanes::from)],
                child: [EMPTY; NODE_W],
            };
            let o = Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * 8.0 - Vec3::splat(4.0);
            let mut d = crate::sampling::square_to_uniform_sphere(s.next_2d());
            // Axis-aligned rays (zero components of either sign) and parallel slabs.
            for a in 0..3 {
                if s.next_1d() < 0.2 {
                    d[a] = if i % 2 == 0 { 0.0 } else { -0.0 };
                }
            }
            let tmax = if i % 3 == 0 {
                f32::INFINITY
            } else {
                s.next_1d() * 10.0
            };
            let ray = TraversalRay::new(o, d);
            let (tn, mask) = ray.slabs(&n, tmax);
            let tn = tn.to_array();
            let (want_tn, want_mask) = ordered_slabs(o, d, &n, tmax);
            assert_eq!(mask, want_mask, "o={o} d={d} tmax={tmax}");
            for k in (0..NODE_W).filter(|k| mask >> k & 1 == 1) {
                assert_eq!(
                    tn[k].to_bits(),
                    want_tn[k].to_bits(),
                    "lane {k} o={o} d={d}"
                );
            }
            hits += mask.count_ones();
        }
        // Many lanes are hit and many missed, so both answers were compared.
        assert!(hits > 5_000 && hits < 100_000, "{hits}");
    }

    /// The array stack's in-place insertion pushes what `by_distance` lists, in its order
    /// (ties in lane order, the higher lane nearer the top) and continues with its nearest, on
    /// top of entries already on the stack; so does the growable stack's.
    #[test]
    fn sorted_pushes_are_by_distance_order() {
        let mut s = Sampler::new(5, 0);
        let mut n = Node {
            bounds: [[NodeLanes::splat(0.0); 3]; 2],
            child: [EMPTY; NODE_W],
        };
        for (k, c) in n.child.iter_mut().enumerate() {
            *c = Child::new(if k % 2 == 0 { INNER } else { TRIS }, 10 + k);
        }
        for case in 0..2000 {
            // Few distinct distances, so that many are equal.
            let tn: [f32; NODE_W] = std::array::from_fn(|_| (s.next_1d() * 4.0).floor());
            let mask = loop {
                let m = (s.next_1d() * 256.0) as u32 & 0xff;
                if m.count_ones() >= 3 {
                    break m;
                }
            };
            let (hits, k) = by_distance(&n, &tn, mask);
            let below = case % 8;
            let old = (Child::new(TRIS, 99), 9.0);
            let mut items = [(EMPTY, 0.0); SMALL_STACK];
            let mut stack = ArrayStack::new(&mut items);
            let mut grown = Vec::new();
            for _ in 0..below {
                stack.push(old);
                grown.push(old);
            }
            assert_eq!(stack.push_by_distance(&n, &tn, mask), hits[k - 1].0);
            assert_eq!(grown.push_by_distance(&n, &tn, mask), hits[k - 1].0);
            let mut want: Vec<(Child, f32)> = vec![old; below];
            want.extend_from_slice(&hits[..k - 1]);
            let bits = |v: &[(Child, f32)]| v.iter().map(|&(c, t)| (c, t.to_bits())).collect();
            let got: Vec<(Child, u32)> = bits(&stack.items[..stack.len]);
            assert_eq!(got, bits(&want), "tn={tn:?} mask={mask:#b}");
            assert_eq!(bits(&grown), got);
        }
    }

    #[test]
    fn stack_size_holds_the_deepest_path() {
        // (NODE_W − 1) entries per level, one more for a shadow ray's last level.
        assert_eq!(StackSize::of_depth(1), StackSize::Small);
        assert_eq!(StackSize::of_depth(2), StackSize::Small);
        assert_eq!(StackSize::of_depth(3), StackSize::Full);
        assert_eq!(StackSize::of_depth(9), StackSize::Full);
        assert_eq!(StackSize::of_depth(10), StackSize::Deep);
    }

    /// Every stack a tree may use answers the same: a shallow tree traced with each of the
    /// three, a deeper one with the two that hold it.
    #[test]
    fn every_stack_size_gives_the_same_answers() {
        for (n, seed, sizes) in [
            (
                40,
                21,
                &[StackSize::Small, StackSize::Full, StackSize::Deep][..],
            ),
            (3000, 22, &[StackSize::Full, StackSize::Deep][..]),
        ] {
            let tris = random_tris(n, seed);
            let prims: Vec<Primitive> = tris.iter().map(|t| Primitive::Triangle(*t)).collect();
            let mut bvh = Bvh::build(&prims).unwrap();
            assert_eq!(bvh.stack, sizes[0], "n={n}");
            let mut s = Sampler::new(97, seed);
            // Rays towards the triangles' first vertices (so that most hit something).
            let rays: Vec<(Vec3, Vec3)> = (0..1000)
                .map(|i| {
                    let o =
                        Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * 16.0 - Vec3::splat(8.0);
                    (o, (tris[i % n].p0 - o).normalize())
                })
                .collect();
            let answers = |bvh: &Bvh| {
                rays.iter()
                    .map(|&(o, d)| {
                        let blocks = |id: u32, _: bool, _: [u32; 2]| id.is_multiple_of(5);
                        (
                            bvh.intersect(o, d, f32::INFINITY, |_, _, _| None),
                            bvh.intersect_passable(o, d, 9.0, |_, _, _| None, blocks),
                            bvh.occluded(o, d, 6.0, |_, _, _| None),
                        )
                    })
                    .collect::<Vec<_>>()
            };
            let want = answers(&bvh);
            assert!(want.iter().filter(|a| a.0.is_some()).count() > 300);
            assert!(want.iter().filter(|a| a.1 == Err(Blocked)).count() > 30);
            for &size in &sizes[1..] {
                bvh.stack = size;
                assert!(answers(&bvh) == want, "n={n} {size:?}");
            }
        }
    }

    /// The parallel collapse builds the same tree as a serial one: same size, depth and SAH
    /// cost, and the same hit (t and triangle) for every ray.
    #[test]
    fn parallel_collapse_builds_the_serial_tree() {
        let tris = random_tris(20_000, 6);
        let prims: Vec<Primitive> = tris.iter().map(|t| Primitive::Triangle(*t)).collect();
        let serial = Bvh::build_split(&prims, u32::MAX).unwrap();
        for par in [64, 1000, PAR_TRIS] {
            let split = Bvh::build_split(&prims, par).unwrap();
            let (a, b) = (serial.stats(), split.stats());
            assert_eq!(
                (a.nodes, a.tri_blocks, a.triangles, a.depth),
                (b.nodes, b.tri_blocks, b.triangles, b.depth)
            );
            assert!(
                (a.node_visits - b.node_visits).abs() < 1e-9 * a.node_visits,
                "{a:?} {b:?}"
            );
            assert!(
                (a.leaf_visits - b.leaf_visits).abs() < 1e-9 * a.leaf_visits,
                "{a:?} {b:?}"
            );
            let mut s = Sampler::new(7, par as u64);
            for _ in 0..2000 {
                let o = Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * 16.0 - Vec3::splat(8.0);
                let d = crate::sampling::square_to_uniform_sphere(s.next_2d());
                let hit = |b: &Bvh| b.intersect(o, d, f32::INFINITY, |_, _, _| None);
                assert_eq!(hit(&serial), hit(&split), "par={par} o={o} d={d}");
            }
        }
    }

    /// The optimal collapse covers the same wide leaves as the greedy one, each once, with at
    /// most eight children per wide node, at no more SAH cost (the sum of the inner nodes'
    /// areas) and, on this input, fewer wide nodes.
    /// The hash-table clusters are the primitives grouped by bit-identical box: every id once,
    /// numbered by lowest member, members ascending, one box per cluster and different boxes in
    /// different clusters (checked against the boxes' bits directly).
    #[test]
    fn clusters_group_equal_boxes_in_primitive_order() {
        let tris = random_tris(300, 5);
        // Copies of some triangles (same box), and the same box by another triangle (the
        // corners' order swapped): 300 + 150 + 40 primitives.
        let mut prims: Vec<Primitive> = tris.iter().map(|&t| Primitive::Triangle(t)).collect();
        for k in 0..150 {
            prims.push(Primitive::Triangle(tris[(k * 7) % 300]));
        }
        for k in 0..40 {
            let t = tris[k * 3];
            prims.push(Primitive::Triangle(TriangleRef {
                p0: t.p0,
                e1: t.e2,
                e2: t.e1,
                id: t.id,
            }));
        }
        let bits = |p: u32| {
            let b = prims[p as usize].bounds();
            [b.min.to_array(), b.max.to_array()].map(|a| a.map(f32::to_bits))
        };
        let ids: Vec<u32> = (0..prims.len() as u32).collect();
        let c = Clusters::new(&prims, ids.clone());
        let mut seen = c.members.clone();
        seen.sort_unstable();
        assert_eq!(seen, ids);
        let mut boxes = std::collections::HashSet::new();
        let mut lowest = None;
        for k in 0..c.len() {
            let m = c.members(k);
            assert!(m.windows(2).all(|w| w[0] < w[1]), "cluster {k}: {m:?}");
            assert!(m.iter().all(|&p| bits(p) == bits(m[0])));
            assert!(
                boxes.insert(bits(m[0])),
                "box of cluster {k} in another cluster"
            );
            assert!(lowest < Some(m[0]));
            lowest = Some(m[0]);
        }
        // Every copy joined its original: 300 distinct boxes.
        assert_eq!(c.len(), 300);
    }

    #[test]
    fn optimal_collapse_is_a_cheaper_cover_of_the_same_leaves() {
        let tris = random_tris(3000, 41);
        let prims: Vec<Primitive> = tris.iter().map(|t| Primitive::Triangle(*t)).collect();
        let clusters = Clusters::new(&prims, (0..prims.len() as u32).collect());
        let bvh2 = binary_tree::<SEARCH>(&prims, &clusters);
        let counts = subtree_counts(&bvh2, &prims, &clusters, false);
        let is_leaf = |i: usize| counts[i] as usize <= LEAF_TRIS || bvh2.nodes[i].prim_count > 0;
        let optimal = OptimalCollapse::new(&bvh2, is_leaf);
        // (sum of the wide nodes' areas, wide nodes, leaves reached sorted)
        let walk = |open: &dyn Fn(usize) -> Vec<usize>| {
            let (mut cost, mut nodes, mut leaves) = (0.0f64, 0usize, Vec::new());
            let mut todo = vec![0usize];
            while let Some(i) = todo.pop() {
                if is_leaf(i) {
                    leaves.push(i);
                    continue;
                }
                cost += bvh2.nodes[i].aabb().half_area() as f64;
                nodes += 1;
                let children = open(i);
                assert!((2..=NODE_W).contains(&children.len()), "{children:?}");
                todo.extend(children);
            }
            leaves.sort_unstable();
            (cost, nodes, leaves)
        };
        let (c_opt, n_opt, l_opt) = walk(&|i| optimal.open(&bvh2, i));
        let (c_greedy, n_greedy, l_greedy) = walk(&|i| open_largest(&bvh2, i, is_leaf));
        assert_eq!(l_opt, l_greedy);
        assert!(c_opt <= c_greedy * (1.0 + 1e-6), "{c_opt} {c_greedy}");
        assert!(n_opt < n_greedy, "{n_opt} {n_greedy}");
    }

    /// Every primitive id the tree's leaves hold, sorted.
    fn leaf_ids(bvh: &Bvh) -> Vec<u32> {
        // An analytic leaf is a child (or the root) whose index is the id.
        let analytic = (bvh.nodes.iter().flat_map(|n| n.child))
            .chain([bvh.root])
            .filter(|c| c.kind() == ANALYTIC)
            .map(|c| c.index() as u32);
        let mut ids: Vec<u32> = bvh
            .tris
            .iter()
            .flat_map(|b| b.id.into_iter().filter(|&i| i != u32::MAX))
            .chain(analytic)
            .collect();
        ids.sort_unstable();
        ids
    }

    /// The chunked build holds every primitive exactly once and finds the brute-force closest
    /// hit, with a tree about as good (by the SAH) as the one-piece build's.
    #[test]
    fn chunked_build_matches_brute_force_and_the_one_piece_tree() {
        let tris = random_tris(30_000, 21);
        let prims: Vec<Primitive> = tris.iter().map(|t| Primitive::Triangle(*t)).collect();
        let whole = Bvh::build_split(&prims, PAR_TRIS).unwrap();
        for chunk in [1000, 4096, 20_000] {
            let bvh = Bvh::build_chunked(&prims, chunk).unwrap();
            assert_eq!(leaf_ids(&bvh), (0..30_000).collect::<Vec<u32>>());
            let (a, b) = (whole.stats(), bvh.stats());
            assert!(b.node_visits < 1.25 * a.node_visits, "{a:?} {b:?}");
            assert!(b.leaf_visits < 1.1 * a.leaf_visits, "{a:?} {b:?}");
            let mut s = Sampler::new(31, chunk as u64);
            for _ in 0..700 {
                let o = Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * 16.0 - Vec3::splat(8.0);
                let d = crate::sampling::square_to_uniform_sphere(s.next_2d());
                let want = brute(&tris, o, d);
                let got = bvh.intersect(o, d, f32::INFINITY, |_, _, _| None);
                assert_eq!(
                    got.map(|h| h.t),
                    want.map(|w| w.0),
                    "chunk={chunk} o={o} d={d}"
                );
                if let Some(w) = want {
                    for tmax in [w.0 * 0.999, w.0 * 1.001] {
                        assert_eq!(bvh.occluded(o, d, tmax, |_, _, _| None), tmax > w.0);
                    }
                }
            }
        }
    }

    /// An input of several pieces of the chunks' id list (see `chunked::ID_PIECE`): every
    /// primitive once.
    #[test]
    fn chunked_build_over_several_id_pieces_holds_every_primitive() {
        let n = chunked::ID_PIECE * 5 / 2;
        let tris = random_tris(n, 23);
        let prims: Vec<Primitive> = tris.iter().map(|t| Primitive::Triangle(*t)).collect();
        let bvh = Bvh::build_chunked(&prims, 4096).unwrap();
        assert_eq!(leaf_ids(&bvh), (0..n as u32).collect::<Vec<u32>>());
    }

    /// The chunked build of a mixed input: coincident triangles (a cluster larger than a chunk),
    /// triangles large against the scene (the top tree's), analytic primitives; each primitive
    /// once, a shallow tree, and brute-force closest hits.
    #[test]
    fn chunked_build_of_coincident_large_and_analytic_primitives() {
        let mut tris = random_tris(6000, 22);
        let n = tris.len() as u32;
        tris.extend((0..3000).map(|i| TriangleRef {
            p0: Vec3::new(1.0, 2.0, 3.0),
            e1: Vec3::X * 0.1,
            e2: Vec3::Y * 0.1,
            id: n + i,
        }));
        let n = tris.len() as u32;
        tris.extend((0..2).map(|i| TriangleRef {
            p0: Vec3::new(-20.0, -20.0, -9.0 + 18.0 * i as f32),
            e1: Vec3::X * 40.0,
            e2: Vec3::Y * 40.0,
            id: n + i,
        }));
        let mut prims: Vec<Primitive> = tris.iter().map(|t| Primitive::Triangle(*t)).collect();
        let first_analytic = prims.len() as u32;
        prims.extend((0..50).map(|i| {
            let c = Vec3::new(i as f32 * 0.3 - 7.0, 0.0, 30.0);
            Primitive::Analytic {
                bounds: Aabb {
                    min: c - Vec3::splat(0.1),
                    max: c + Vec3::splat(0.1),
                },
                id: first_analytic + i,
            }
        }));
        let bvh = Bvh::build_chunked(&prims, 1024).unwrap();
        assert_eq!(
            leaf_ids(&bvh),
            (0..prims.len() as u32).collect::<Vec<u32>>()
        );
        let st = bvh.stats();
        assert!(st.depth <= 10, "{st:?}");
        let mut s = Sampler::new(32, 0);
        for _ in 0..700 {
            let o = Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * 16.0 - Vec3::splat(8.0);
            let d = crate::sampling::square_to_uniform_sphere(s.next_2d());
            let want = brute(&tris, o, d);
            let got = bvh.intersect(o, d, f32::INFINITY, |_, _, _| None);
            assert_eq!(got.map(|h| h.t), want.map(|w| w.0), "o={o} d={d}");
        }
        // Every analytic box is reached by a ray along the row of them.
        let mut seen = [false; 50];
        let _ = bvh.intersect(
            Vec3::new(-10.0, 0.0, 30.0),
            Vec3::X,
            f32::INFINITY,
            |id, _, _| {
                seen[(id - first_analytic) as usize] = true;
                None
            },
        );
        assert!(seen.iter().all(|&s| s));
    }

    /// Coincident triangles spread over many chunks: the join over their identical subtrees is
    /// balanced, not a chain.
    #[test]
    fn chunked_build_of_coincident_triangles_is_shallow() {
        let prims: Vec<Primitive> = (0..20_000)
            .map(|id| {
                Primitive::Triangle(TriangleRef {
                    p0: Vec3::ONE,
                    e1: Vec3::X,
                    e2: Vec3::Y,
                    id,
                })
            })
            .collect();
        let bvh = Bvh::build_chunked(&prims, 256).unwrap();
        assert_eq!(leaf_ids(&bvh), (0..20_000).collect::<Vec<u32>>());
        let st = bvh.stats();
        assert!(st.depth <= 8 && bvh.stack != StackSize::Deep, "{st:?}");
        let h = bvh.intersect(
            Vec3::new(1.2, 1.2, 3.0),
            -Vec3::Z,
            f32::INFINITY,
            |_, _, _| None,
        );
        assert_eq!(h.map(|h| h.t), Some(2.0));
    }

    #[test]
    fn passable_queries_stop_at_any_blocker_and_else_find_the_closest_hit() {
        // Every third triangle blocks; the rest are passable (null surfaces).
        let blocks = |id: u32, _: bool, _: [u32; 2]| id.is_multiple_of(3);
        for (n, seed) in [(1, 11), (5, 12), (64, 13), (2000, 14)] {
            let tris = random_tris(n, seed);
            let prims: Vec<Primitive> = tris.iter().map(|t| Primitive::Triangle(*t)).collect();
            let bvh = Bvh::build(&prims).unwrap();
            let mut s = Sampler::new(98, seed);
            let (mut blocked, mut passed) = (0, 0);
            for _ in 0..2000 {
                let o = Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * 16.0 - Vec3::splat(8.0);
                let d = crate::sampling::square_to_uniform_sphere(s.next_2d());
                let tmax = 2.0 + 14.0 * s.next_1d();
                let hits: Vec<(f32, u32)> = tris
                    .iter()
                    .filter_map(|t| {
                        intersect_triangle(o, d, t.p0, t.e1, t.e2, tmax).map(|h| (h.0, t.id))
                    })
                    .collect();
                let got = bvh.intersect_passable(o, d, tmax, |_, _, _| None, blocks);
                let first = |block: bool| {
                    hits.iter()
                        .filter(|h| h.1.is_multiple_of(3) == block)
                        .map(|h| h.0)
                        .fold(f32::INFINITY, f32::min)
                };
                let (blocker, pass) = (first(true), first(false));
                if blocker < pass {
                    assert_eq!(got, Err(Blocked), "n={n} o={o} d={d}: {hits:?}");
                    blocked += 1;
                } else if blocker.is_infinite() {
                    let got = got.expect("no blocker on the ray");
                    assert_eq!(got.map(|h| h.t), pass.is_finite().then_some(pass), "n={n}");
                    passed += got.is_some() as usize;
                } else {
                    // A blocker beyond the closest passable hit: either answer.
                    assert!(
                        got == Err(Blocked) || got.is_ok_and(|h| h.is_some_and(|h| h.t == pass))
                    );
                }
            }
            // Both outcomes occur often among 2000 triangles.
            assert!(
                n < 2000 || (blocked > 50 && passed > 50),
                "{blocked} {passed}"
            );
        }
    }

    #[test]
    fn axis_aligned_rays_and_flat_boxes_are_found() {
        // A triangle in the plane z = 0 (a box of zero thickness) hit by rays along the axes,
        // with exactly zero direction components.
        let t = TriangleRef {
            p0: Vec3::new(0.0, 0.0, 0.0),
            e1: Vec3::X,
            e2: Vec3::Y,
            id: 7,
        };
        let bvh = Bvh::build(&[Primitive::Triangle(t)]).unwrap();
        for d in [Vec3::Z, -Vec3::Z, Vec3::new(-0.0, 0.0, -1.0)] {
            let o = Vec3::new(0.25, 0.25, 0.0) - d;
            let h = bvh.intersect(o, d, f32::INFINITY, |_, _, _| None).unwrap();
            assert_eq!((h.t, h.id), (1.0, 7));
        }
        // In the plane, parallel to it: no hit, no NaN trouble.
        assert!(
            bvh.intersect(
                Vec3::new(-1.0, 0.25, 0.0),
                Vec3::X,
                f32::INFINITY,
                |_, _, _| None
            )
            .is_none()
        );
    }

    #[test]
    fn analytic_primitives_go_to_the_closure() {
        let b = |c: f32| Aabb {
            min: Vec3::new(c - 0.5, -0.5, -0.5),
            max: Vec3::new(c + 0.5, 0.5, 0.5),
        };
        let prims: Vec<Primitive> = (0..10)
            .map(|i| Primitive::Analytic {
                bounds: b(i as f32 * 2.0),
                id: 100 + i,
            })
            .chain(random_tris(3, 8).into_iter().map(|mut t| {
                t.p0 += Vec3::new(0.0, 50.0, 0.0);
                Primitive::Triangle(t)
            }))
            .collect();
        let bvh = Bvh::build(&prims).unwrap();
        // Unit "spheres" as boxes: hit at the near face, x = centre − 0.5.
        let hit = |id: u32, tmax: f32, _| {
            let c = (id - 100) as f32 * 2.0;
            let t = c - 0.5 + 10.0;
            (t < tmax).then_some(AnalyticHit {
                t,
                u: 0.0,
                v: 0.0,
                payload: [7, 0],
            })
        };
        let h = bvh
            .intersect(Vec3::new(-10.0, 0.0, 0.0), Vec3::X, f32::INFINITY, hit)
            .unwrap();
        assert_eq!((h.id, h.analytic, h.t, h.payload), (100, true, 9.5, [7, 0]));
        let h = bvh.intersect(
            Vec3::new(30.0, 0.0, 0.0),
            -Vec3::X,
            f32::INFINITY,
            |id, tmax, _| {
                let c = (id - 100) as f32 * 2.0;
                let t = 30.0 - (c + 0.5);
                (t < tmax).then_some(AnalyticHit {
                    t,
                    u: 0.0,
                    v: 0.0,
                    payload: [0; 2],
                })
            },
        );
        assert_eq!(h.map(|h| h.id), Some(109));
        assert!(bvh.occluded(Vec3::new(-10.0, 0.0, 0.0), Vec3::X, 10.0, hit));
        assert!(!bvh.occluded(Vec3::new(-10.0, 0.0, 0.0), Vec3::X, 9.0, hit));
    }

    /// The stackless queries of a flat tree (one inner node over leaves) and of a tree of two
    /// levels give the stack traversal's answers bit for bit, including which of equally near
    /// hits (coincident spheres in leaves of their own) is reported.
    #[test]
    fn flat_and_two_level_trees_give_the_stack_traversals_answers() {
        use crate::geometry::Frame;
        use crate::shape::SphereGeometry;
        for (n, seed) in [
            (1, 31),
            (2, 32),
            (3, 33),
            (5, 34),
            (7, 35),
            (12, 36),
            (24, 37),
        ] {
            let mut s = Sampler::new(seed, 0);
            let mut spheres: Vec<SphereGeometry> = (0..n)
                .map(|_| {
                    let c = Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * 4.0 - 2.0;
                    SphereGeometry::new(c, 0.3 + s.next_1d(), Frame::from_normal(Vec3::Z), false)
                })
                .collect();
            let bounds = |g: &SphereGeometry| Aabb {
                min: g.center - Vec3::splat(g.radius * (1.0 + 1e-5)),
                max: g.center + Vec3::splat(g.radius * (1.0 + 1e-5)),
            };
            let mut prims: Vec<Primitive> = (0..n)
                .map(|i| Primitive::Analytic {
                    bounds: bounds(&spheres[i]),
                    id: i as u32,
                })
                .collect();
            if n > 2 {
                // Primitive 1 reports sphere 0's hits (in a box a little larger: coincident boxes
                // would be built into a subtree of their own), so every ray that meets one ties
                // with the other.
                let b = bounds(&spheres[0]);
                let e = Vec3::splat(0.01);
                prims[1] = Primitive::Analytic {
                    bounds: Aabb {
                        min: b.min - e,
                        max: b.max + e,
                    },
                    id: 1,
                };
                spheres[1] = spheres[0];
            }
            // A wall of two triangles (one block) unless the flat root would overflow.
            if n != 7 {
                prims.extend(random_tris(2, seed).into_iter().map(|mut t| {
                    t.id += 1000;
                    Primitive::Triangle(t)
                }));
            }
            let bvh = Bvh::build(&prims).unwrap();
            if n <= 7 {
                assert!(bvh.flat, "n={n}");
            } else {
                assert!(bvh.two_level, "n={n}");
            }
            let mut ties = 0;
            for _ in 0..3000 {
                let o = Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * 12.0 - 6.0;
                let target = spheres[(s.next_1d() * n as f32) as usize % n].center;
                let d = (target - o + (Vec3::new(s.next_1d(), s.next_1d(), 0.0) - 0.5)).normalize();
                let test = |id: u32, tmax: f32, _| {
                    spheres[id as usize]
                        .intersect(o, d, tmax)
                        .map(|t| AnalyticHit {
                            t,
                            u: 0.0,
                            v: 0.0,
                            payload: [id, 0],
                        })
                };
                let want = bvh.intersect(o, d, f32::INFINITY, test);
                assert_eq!(
                    bvh.intersect_flat_first::<true, _>(o, d, f32::INFINITY, test),
                    want
                );
                ties += want.is_some_and(|h| h.analytic && h.id < 2) as u32;
                let t = want.map_or(10.0, |h| h.t);
                for tmax in [t * 0.999, t * 1.001] {
                    assert_eq!(
                        bvh.occluded_flat_first::<true, _>(o, d, tmax, test),
                        bvh.occluded(o, d, tmax, test)
                    );
                }
            }
            assert!(
                n < 3 || ties > 100,
                "n={n}: {ties} rays met the coincident spheres"
            );
        }
    }
}

#[cfg(test)]
mod hostile {
    use super::*;

    fn tri(p0: Vec3, e1: Vec3, e2: Vec3, id: u32) -> Primitive {
        Primitive::Triangle(TriangleRef { p0, e1, e2, id })
    }

    /// Tens of thousands of coincident triangles (a hostile mesh) used to make PLOC merge one
    /// pair per pass: minutes of build time and a chain 8571 nodes deep. Clustered, the tree
    /// is balanced and its leaves full.
    #[test]
    fn coincident_triangles_give_a_balanced_tree() {
        let n = 60_000u32;
        // Degenerate (zero area, never hit) and duplicated (all hit at the same t).
        let degenerate: Vec<Primitive> = (0..n)
            .map(|i| tri(Vec3::splat(1.0), Vec3::ZERO, Vec3::ZERO, i))
            .collect();
        let bvh = Bvh::build(&degenerate).unwrap();
        let st = bvh.stats();
        assert!(st.depth <= 6, "{st:?}");
        assert_eq!(st.tri_blocks, n.div_ceil(LEAF_TRIS as u32) as usize);
        assert!(
            bvh.intersect(
                Vec3::ZERO,
                Vec3::ONE.normalize(),
                f32::INFINITY,
                |_, _, _| None
            )
            .is_none()
        );
        let mut dup: Vec<Primitive> = (0..n)
            .map(|i| tri(Vec3::new(0.0, 0.0, 1.0), Vec3::X, Vec3::Y, i))
            .collect();
        dup.push(tri(Vec3::new(0.0, 0.0, 2.0), Vec3::X, Vec3::Y, n));
        let bvh = Bvh::build(&dup).unwrap();
        let st = bvh.stats();
        assert!(st.depth <= 6, "{st:?}");
        let h = bvh
            .intersect(
                Vec3::new(0.25, 0.25, 5.0),
                -Vec3::Z,
                f32::INFINITY,
                |_, _, _| None,
            )
            .unwrap();
        assert_eq!(h.t, 3.0);
        let h = bvh
            .intersect(
                Vec3::new(0.25, 0.25, -5.0),
                Vec3::Z,
                f32::INFINITY,
                |_, _, _| None,
            )
            .unwrap();
        assert_eq!(h.t, 6.0);
        assert!(h.id < n);
        assert!(bvh.occluded(Vec3::new(0.25, 0.25, -5.0), Vec3::Z, 6.5, |_, _, _| None));
        assert!(!bvh.occluded(Vec3::new(0.25, 0.25, -5.0), Vec3::Z, 5.5, |_, _, _| None));
    }

    /// Identical analytic boxes (a thousand copies of one sphere) are spread over a balanced
    /// tree too, one analytic leaf each.
    #[test]
    fn coincident_analytic_primitives_all_reach_the_closure() {
        let b = Aabb {
            min: Vec3::splat(-1.0),
            max: Vec3::splat(1.0),
        };
        let prims: Vec<Primitive> = (0..1000)
            .map(|id| Primitive::Analytic { bounds: b, id })
            .collect();
        let bvh = Bvh::build(&prims).unwrap();
        assert!(bvh.stats().depth <= 5, "{:?}", bvh.stats());
        let mut seen = vec![false; 1000];
        let _ = bvh.intersect(
            Vec3::new(0.0, 0.0, 5.0),
            -Vec3::Z,
            f32::INFINITY,
            |id, _, _| {
                seen[id as usize] = true;
                None
            },
        );
        assert!(seen.iter().all(|&s| s));
    }

    /// Huge boxes (a sphere of radius 1e13 crashed obvhs' CWBVH conversion) build and keep the
    /// small triangle beside them findable. Beyond about 1e18 the triangle test's products
    /// overflow float32, so the loader refuses such coordinates.
    #[test]
    fn huge_boxes_build_and_trace() {
        for s in [1e13f32, 1e16, 1e18] {
            let prims = vec![
                tri(
                    Vec3::new(-s, -s, 0.0),
                    Vec3::new(2.0 * s, 0.0, 0.0),
                    Vec3::new(0.0, 2.0 * s, 0.0),
                    0,
                ),
                tri(Vec3::new(0.0, 0.0, 1.0), Vec3::X, Vec3::Y, 1),
            ];
            let bvh = Bvh::build(&prims).unwrap();
            let h = bvh
                .intersect(
                    Vec3::new(0.1, 0.1, 5.0),
                    -Vec3::Z,
                    f32::INFINITY,
                    |_, _, _| None,
                )
                .unwrap();
            assert_eq!((h.t, h.id), (4.0, 1), "s = {s}");
            let h = bvh
                .intersect(
                    Vec3::new(-5.0, 0.1, 5.0),
                    -Vec3::Z,
                    f32::INFINITY,
                    |_, _, _| None,
                )
                .unwrap();
            // Möller–Trumbore's error scales with the triangle's size.
            assert!((h.t - 5.0).abs() < 1e-3 && h.id == 0, "s = {s}: {h:?}");
        }
    }
}
