//! The scene: shape instances and emitters behind one BVH (luz's 8-wide BVH, `bvh.rs`).

use crate::Rgb;
use crate::bsdf::{Bsdf, BsdfFlags};
use crate::bvh::{AnalyticHit, Bvh, Primitive, TriangleRef};
use crate::emitter::{DiffuseSurface, Emitter, EmitterHit, EmitterSample, RefPoint};
use crate::geometry::{Aabb, Ray};
use crate::group::{Placement, ShapeGroup};
use crate::interaction::{BsdfRef, SurfaceInteraction};
use crate::lanes::SphereLanes;
use crate::shape::{FlatTriangle, Mesh, PrimHit, Quadric, Shape, SphereGeometry};
use glam::{Vec2, Vec3, Vec4};
use std::sync::Arc;

/// A shape with its material and, for area lights, its emitter.
pub struct ShapeDesc {
    pub shape: Arc<dyn Shape>,
    pub bsdf: Arc<dyn Bsdf>,
    pub emitter: Option<Box<dyn Emitter>>,
}

/// A shape group placed in the scene by `to_world` (Mitsuba's `instance`).
pub struct InstanceDesc {
    pub group: Arc<ShapeGroup>,
    pub to_world: glam::Mat4,
}

pub struct Instance {
    pub shape: Arc<dyn Shape>,
    pub bsdf: Arc<dyn Bsdf>,
    /// Index into [`Scene::emitters`].
    pub emitter: Option<u32>,
    /// For a member of a placed shape group: the placement (index into the scene's
    /// placements); the shape is then in the group's space.
    pub placement: Option<u32>,
    /// The shape's mesh ([`Shape::shared_mesh`]) when it is one and not placed: read at every
    /// hit, without a virtual call.
    mesh: Option<Arc<Mesh>>,
    /// Whether its BSDF or emitter reads a hit's uv ([`Scene::set_reads_uv`]).
    pub(crate) reads_uv: bool,
    /// `mesh`'s flat triangles ([`Mesh::flat_triangles`]) when it keeps them and nothing reads
    /// a hit's uv: a hit reads one record (and its uv is zero).
    pub(crate) flat: Option<Arc<[FlatTriangle]>>,
    /// The shape's sphere ([`Shape::sphere`]) when it is one and not placed: intersected and
    /// its hits' geometry built without a virtual call.
    pub(crate) sphere: Option<SphereGeometry>,
    /// The shape's cylinder or disk ([`Shape::quadric`]) when it is one and not placed: as
    /// `sphere`.
    quadric: Option<Quadric>,
    /// `bsdf.flags()`, for [`BsdfRef`]: read at every hit, without a virtual call.
    bsdf_flags: BsdfFlags,
}

impl Instance {
    /// [`Instance::flat`] for `mesh` with `reads_uv`. (Hits that read uv, on flat meshes with
    /// or without uvs, take the mesh's general read: a per-instance choice of uv in the flat
    /// path cost every flat hit 6 instructions.)
    fn flat_of(mesh: &Option<Arc<Mesh>>, reads_uv: bool) -> Option<Arc<[FlatTriangle]>> {
        mesh.as_ref()
            .filter(|_| !reads_uv)
            .and_then(|m| m.flat_triangles().cloned())
    }

    /// The BSDF with its flags, for an interaction.
    #[inline(always)]
    fn bsdf_ref(&self) -> BsdfRef<'_> {
        BsdfRef::new(&*self.bsdf, self.bsdf_flags)
    }
}

/// Which instance and which of its primitives an analytic BVH primitive id names; for a placed
/// group, `instance` is [`PLACED`] and `prim` the placement.
#[derive(Clone, Copy)]
struct PrimOwner {
    instance: u32,
    prim: u32,
}

const PLACED: u32 = u32::MAX;

/// The `s` for [`Scene::tri_shift`]: the bits of the largest mesh's last triangle index, if the
/// instances' numbers fit in the bits left (every id then stays below `u32::MAX`, the BVH's
/// empty lane). Else `None`: ids are consecutive and the owner a binary search.
fn triangle_id_shift(instances: &[Instance]) -> Option<u32> {
    let largest = instances
        .iter()
        .filter_map(|i| i.shape.mesh().map(|m| m.triangles.len() as u64))
        .fold(1, u64::max);
    let shift = 64 - (largest - 1).leading_zeros();
    ((instances.len() as u64) << shift < u32::MAX as u64).then_some(shift)
}

/// A run of consecutive BVH primitives of the scene: one shape's, or one placement's.
#[derive(Clone, Copy)]
enum PrimRun<'a> {
    /// A mesh's triangles; the first one's BVH id.
    Mesh(&'a crate::shape::Mesh, u32),
    /// An analytic shape's primitives; the first one's BVH id.
    Analytic(&'a dyn Shape, u32),
    /// A placed group: its world box and BVH id.
    Placed(Aabb, u32),
}

/// The scene's BVH primitives read in place from its shapes, for [`Bvh::build_from`]: the
/// primitive list (44 bytes per triangle) is never made whole.
struct ScenePrims<'a> {
    /// Index of each run's first primitive, ascending.
    first: Vec<u32>,
    runs: Vec<PrimRun<'a>>,
    len: u32,
}

impl<'a> ScenePrims<'a> {
    /// The primitives of `instances` (shapes placed directly), in order, then one per
    /// placement: BVH ids count triangles and analytic primitives separately, in this order.
    /// With `keep`, only the instances it marks (and no placements); ids stay those of the
    /// whole scene.
    fn new(
        instances: &'a [Instance],
        placements: &[PlacedGroup],
        tri_first: &[u32],
        keep: Option<&dyn Fn(usize) -> bool>,
    ) -> ScenePrims<'a> {
        let mut out = ScenePrims {
            first: Vec::new(),
            runs: Vec::new(),
            len: 0,
        };
        let (mut meshes, mut analytic) = (0usize, 0u32);
        let push = |out: &mut ScenePrims<'a>, run: PrimRun<'a>, count: u32| {
            if count > 0 {
                out.first.push(out.len);
                out.runs.push(run);
                out.len += count;
            }
        };
        for (i, inst) in instances.iter().enumerate() {
            let count = inst.shape.prim_count();
            let count_in = if keep.is_none_or(|k| k(i)) { count } else { 0 };
            match inst.shape.mesh() {
                Some(m) => {
                    push(&mut out, PrimRun::Mesh(m, tri_first[meshes]), count_in);
                    meshes += 1;
                }
                None => {
                    push(
                        &mut out,
                        PrimRun::Analytic(&*inst.shape, analytic),
                        count_in,
                    );
                    analytic += count;
                }
            }
        }
        let placements = if keep.is_some() { &[][..] } else { placements };
        for pg in placements {
            push(
                &mut out,
                PrimRun::Placed(pg.placement.world_bounds(), analytic),
                1,
            );
            analytic += 1;
        }
        out
    }
}

impl crate::bvh::PrimitiveSource for ScenePrims<'_> {
    fn len(&self) -> usize {
        self.len as usize
    }

    fn get(&self, p: u32) -> Primitive {
        let r = self.first.partition_point(|&f| f <= p) - 1;
        let k = p - self.first[r];
        match self.runs[r] {
            // As `shape_primitives` makes them.
            PrimRun::Mesh(m, id) => {
                let [a, b, c] = m.triangles[k as usize].map(|j| m.positions[j as usize]);
                Primitive::Triangle(TriangleRef {
                    p0: a,
                    e1: b - a,
                    e2: c - a,
                    id: id + k,
                })
            }
            PrimRun::Analytic(shape, id) => Primitive::Analytic {
                bounds: shape.prim_bounds(k),
                id: id + k,
            },
            PrimRun::Placed(bounds, id) => Primitive::Analytic { bounds, id },
        }
    }

    fn any_analytic(&self) -> bool {
        self.runs.iter().any(|r| !matches!(r, PrimRun::Mesh(..)))
    }
}

/// The BVH primitives of `shape` (its triangles, or its analytic primitives); `own(prim)` gives
/// each its BVH id.
pub(crate) fn shape_primitives(
    shape: &dyn Shape,
    mut own: impl FnMut(u32) -> u32,
    out: &mut Vec<Primitive>,
) {
    match shape.mesh() {
        Some(m) => {
            use rayon::prelude::*;
            // `own` numbers consecutively (its callers push to a list), so the ids are
            // first + k, and the triangles are made in parallel.
            let n = m.triangles.len() as u32;
            if n == 0 {
                return;
            }
            let first = own(0);
            let last = (1..n).fold(first, |_, k| own(k));
            debug_assert_eq!(last, first + n - 1);
            out.par_extend(m.triangles.par_iter().enumerate().map(|(k, t)| {
                let [a, b, c] = t.map(|j| m.positions[j as usize]);
                Primitive::Triangle(TriangleRef {
                    p0: a,
                    e1: b - a,
                    e2: c - a,
                    id: first + k as u32,
                })
            }));
        }
        None => {
            for k in 0..shape.prim_count() {
                out.push(Primitive::Analytic {
                    bounds: shape.prim_bounds(k),
                    id: own(k),
                });
            }
        }
    }
}

#[derive(Clone, Copy, Debug)]
pub struct Hit {
    pub t: f32,
    pub instance: u32,
    pub prim: u32,
    pub uv: Vec2,
    /// The hit is on a sphere, cylinder or disk whose geometry [`Scene::interaction`] builds
    /// itself (found by [`Scene::intersect_spheres`] or [`Scene::intersect_quadrics`]): it
    /// goes there without reading the instance first.
    pub own_geom: bool,
}

pub struct Scene {
    pub instances: Vec<Instance>,
    pub emitters: Vec<Arc<dyn Emitter>>,
    /// Emitters at infinity (seen by escaping rays).
    infinite: Vec<u32>,
    /// How [`Scene::sample_emitter`] picks an emitter (see [`EmitterSelection`]).
    pub(crate) selection: EmitterSelection,
    /// Triangle BVH ids are numbered over the meshes in instance order: mesh `k`'s first id is
    /// `tri_first[k]` (ascending), its instance `tri_instance[k]` (a binary search over the
    /// meshes, not an entry per triangle).
    tri_first: Vec<u32>,
    tri_instance: Vec<u32>,
    /// When every mesh's triangle count fits in `s` bits and the instances in the rest, the ids
    /// of instance `i`'s mesh are `i << s | triangle` (`tri_first[k] = tri_instance[k] << s`):
    /// the owner is a shift and the triangle a mask, no table read (see [`triangle_id_shift`]).
    tri_shift: Option<u32>,
    /// Indexed by analytic BVH primitive id (analytic shapes' primitives and placed groups).
    analytic: Vec<PrimOwner>,
    /// The analytic primitives' spheres when they are all spheres ([`only`]).
    spheres: Vec<(SphereGeometry, u32)>,
    /// The analytic primitives' hit tests when they are all cylinders and disks
    /// ([`only`]).
    quadrics: Vec<(Quadric, u32)>,
    /// Whether neither `spheres` nor `quadrics` is used: one test for the general traversal.
    general: bool,
    /// Per instance, its sphere's fields for the lanes (zeros where it has none).
    pub(crate) sphere_lanes: Vec<crate::lanes::SphereLanes>,
    /// Placed shape groups (Mitsuba's `instance`s).
    placements: Vec<PlacedGroup>,
    bvh: Option<Bvh>,
    bounds: Aabb,
    /// Participating media, read only by `volpath` (see [`Scene::media`]).
    media: std::sync::OnceLock<SceneMedia>,
}

/// When every analytic primitive of the scene's BVH has what `own` takes from its instance (an
/// unplaced sphere's geometry, an unplaced cylinder's or disk's hit test), those and the
/// instance, indexed by analytic BVH primitive id (else none): [`Scene::intersect`] and
/// [`Scene::occluded`] then run a traversal that tests them inline (no virtual call, no ray
/// copy) instead of calling [`Scene::intersect_analytic`].
fn only<G: Copy>(
    analytic: &[PrimOwner],
    instances: &[Instance],
    own: impl Fn(&Instance) -> Option<G>,
) -> Vec<(G, u32)> {
    let all: Option<Vec<_>> = analytic
        .iter()
        .map(|o| {
            let inst = instances.get(o.instance as usize)?;
            Some((own(inst)?, o.instance))
        })
        .collect();
    all.unwrap_or_default()
}

/// A cylinder or disk leaf's hit for the traversal (the hit record
/// [`Scene::intersect_analytic`] gives: the shape's one primitive, 0).
#[inline(always)]
fn quadric_hit(&(ref q, instance): &(Quadric, u32), ray: &Ray, tmax: f32) -> Option<AnalyticHit> {
    q.intersect(ray.o, ray.d, tmax).map(|h| AnalyticHit {
        t: h.t,
        u: h.uv.x,
        v: h.uv.y,
        payload: [instance, 0],
    })
}

/// A sphere leaf's hit for the traversal (the hit record [`Scene::intersect_analytic`] gives).
#[inline(always)]
fn sphere_hit(
    &(ref s, instance): &(SphereGeometry, u32),
    ray: &Ray,
    tmax: f32,
) -> Option<AnalyticHit> {
    s.intersect(ray.o, ray.d, tmax).map(|t| AnalyticHit {
        t,
        u: 0.0,
        v: 0.0,
        payload: [instance, 0],
    })
}

/// `ray` as the traversal's cylinder and disk tests read it: behind a reference the optimizer
/// cannot see through, so that a test reads (and converts to f64) the ray where it runs, not
/// the query at its start, holding the converted ray across the loop and spilling and reloading
/// it around every triangle block (straw −1.4%; sphere scenes, whose flat trees test a sphere
/// per query or more, gain nothing from it: near-mirror +0.5%).
#[inline(always)]
fn held_ray(ray: &Ray) -> &Ray {
    std::hint::black_box(ray)
}

/// A placement and the index of its first member's instance entry.
struct PlacedGroup {
    placement: Placement,
    first: u32,
}

impl Scene {
    pub fn new(shapes: Vec<ShapeDesc>, standalone: Vec<Box<dyn Emitter>>) -> Scene {
        Self::with_groups(shapes, Vec::new(), standalone)
    }

    /// A scene of `shapes`, shape groups placed by `placed`, and emitters not on shapes.
    pub fn with_groups(
        shapes: Vec<ShapeDesc>,
        placed: Vec<Placement>,
        mut standalone: Vec<Box<dyn Emitter>>,
    ) -> Scene {
        let mut instances = Vec::with_capacity(shapes.len());
        let mut pending: Vec<Box<dyn Emitter>> = Vec::new();
        let (mut tri_first, mut tri_instance) = (Vec::new(), Vec::new());
        let mut analytic = Vec::new();
        let mut triangles = 0u32;
        let mut bounds = Aabb::EMPTY;
        for (i, sd) in shapes.into_iter().enumerate() {
            let instance = i as u32;
            let count = sd.shape.prim_count();
            if sd.shape.mesh().is_some() {
                tri_first.push(triangles);
                tri_instance.push(instance);
                triangles += count;
            } else {
                analytic.extend((0..count).map(|prim| PrimOwner { instance, prim }));
            }
            bounds = bounds.union(crate::shape::shape_bounds(&*sd.shape));
            let emitter = sd.emitter.map(|e| {
                pending.push(e);
                (pending.len() - 1) as u32
            });
            let mesh = sd.shape.clone().shared_mesh();
            instances.push(Instance {
                flat: Instance::flat_of(&mesh, true),
                mesh,
                sphere: sd.shape.sphere(),
                quadric: sd.shape.quadric(),
                shape: sd.shape,
                bsdf_flags: sd.bsdf.flags(),
                bsdf: sd.bsdf,
                emitter,
                placement: None,
                reads_uv: true,
            });
        }
        // Placed groups: one BVH primitive each, and an instance entry per member.
        let shape_instances = instances.len();
        let mut placements = Vec::with_capacity(placed.len());
        for p in placed {
            let k = placements.len() as u32;
            let first = instances.len() as u32;
            for m in &p.group.members {
                instances.push(Instance {
                    shape: m.shape.clone(),
                    bsdf: m.bsdf.clone(),
                    bsdf_flags: m.bsdf.flags(),
                    emitter: None,
                    placement: Some(k),
                    mesh: None,
                    flat: None,
                    reads_uv: true,
                    sphere: None,
                    quadric: None,
                });
            }
            bounds = bounds.union(p.world_bounds());
            analytic.push(PrimOwner {
                instance: PLACED,
                prim: k,
            });
            placements.push(PlacedGroup {
                placement: p,
                first,
            });
        }
        let tri_shift = triangle_id_shift(&instances[..shape_instances]);
        if let Some(shift) = tri_shift {
            for (f, &i) in tri_first.iter_mut().zip(&tri_instance) {
                *f = i << shift;
            }
        }
        let bvh = Bvh::build_from(&ScenePrims::new(
            &instances[..shape_instances],
            &placements,
            &tri_first,
            None,
        ));
        // Area emitters first (their indices are already in the instances), then the others.
        pending.append(&mut standalone);
        for e in &mut pending {
            e.set_scene_bounds(bounds);
        }
        let emitters: Vec<Arc<dyn Emitter>> = pending.into_iter().map(Arc::from).collect();
        let infinite = (0..emitters.len() as u32)
            .filter(|&i| {
                emitters[i as usize]
                    .flags()
                    .contains(crate::emitter::EmitterFlags::INFINITE)
            })
            .collect();
        let selection = EmitterSelection::by_power(&emitters);
        let spheres = only(&analytic, &instances, |i| i.sphere);
        let quadrics = only(&analytic, &instances, |i| i.quadric);
        let sphere_lanes = instances
            .iter()
            .map(|i| i.sphere.as_ref().map(SphereLanes::new).unwrap_or_default())
            .collect();
        Scene {
            general: spheres.is_empty() && quadrics.is_empty(),
            sphere_lanes,
            spheres,
            quadrics,
            instances,
            emitters,
            infinite,
            selection,
            tri_first,
            tri_instance,
            tri_shift,
            analytic,
            placements,
            bvh,
            bounds,
            media: std::sync::OnceLock::new(),
        }
    }

    /// Tells the scene whether the BSDF or emitter of shape `instance` (an index into the
    /// shapes it was built from) reads a hit's uv: they do only through a texture that is not
    /// constant, which the loader sees. Where nothing reads it, [`Scene::interaction`] leaves
    /// `uv` zero and skips computing it (a sphere's atan2 and acos, a mesh's interpolation):
    /// the same image, as nothing else depends on it. Every instance starts as read, so a
    /// scene built in code pays for uv unless told; an index past the shapes is ignored.
    pub fn set_reads_uv(&mut self, instance: usize, reads_uv: bool) {
        if let Some(inst) = self.instances.get_mut(instance)
            && inst.placement.is_none()
        {
            inst.reads_uv = reads_uv;
            inst.flat = Instance::flat_of(&inst.mesh, reads_uv);
        }
    }

    /// Whether hits on `instance` compute their uv (see [`Scene::set_reads_uv`]).
    pub fn reads_uv(&self, instance: usize) -> bool {
        self.instances.get(instance).is_none_or(|i| i.reads_uv)
    }

    /// Switches emitter selection between power-proportional (the default) and uniform (as
    /// Mitsuba 3 does without `sampling_weight`s; kept for comparisons).
    pub fn set_uniform_emitter_selection(&mut self, uniform: bool) {
        self.selection = if uniform {
            EmitterSelection::uniform(self.emitters.len()).with_environment(&self.emitters)
        } else {
            EmitterSelection::by_power(&self.emitters)
        };
    }

    /// Probability with which [`Scene::sample_emitter`] picks emitter `e`.
    pub fn emitter_selection_pmf(&self, e: u32) -> f32 {
        self.selection.pmf[e as usize]
    }

    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// The BVH's size and expected traversal cost (none for an empty scene).
    pub fn bvh_stats(&self) -> Option<crate::bvh::BvhStats> {
        self.bvh.as_ref().map(|b| b.stats())
    }

    /// Intersects analytic primitive `id` (a BVH primitive id) for the BVH's traversal: an
    /// analytic shape's primitive, or a placed group (its hit's `sub` the group's member).
    #[inline]
    fn intersect_analytic(&self, id: u32, ray: &Ray, tmax: f32, any: bool) -> Option<AnalyticHit> {
        let o = self.analytic[id as usize];
        if o.instance == PLACED {
            return self.intersect_placed(o.prim, ray, tmax, any);
        }
        let r = Ray { tmax, ..*ray };
        self.instances[o.instance as usize]
            .shape
            .intersect(o.prim, &r)
            .map(|h| AnalyticHit {
                t: h.t,
                u: h.uv.x,
                v: h.uv.y,
                payload: [o.instance, o.prim],
            })
    }

    /// [`Scene::intersect_analytic`] for placed group `k`. Never inlined: inlined, the ray's
    /// components splatted for the placement's transform were hoisted out of the traversal
    /// loop and computed by every query, also in scenes without placed groups (callgrind: 12
    /// of a Cornell box shadow ray's instructions).
    #[inline(never)]
    fn intersect_placed(&self, k: u32, ray: &Ray, tmax: f32, any: bool) -> Option<AnalyticHit> {
        let pg = &self.placements[k as usize];
        let (lo, ld) = pg.placement.local_ray(ray.o, ray.d);
        let group = &pg.placement.group;
        if any {
            // Occlusion asks only whether: t is not needed.
            return group.occluded(lo, ld, tmax).then_some(AnalyticHit {
                t: 0.0,
                u: 0.0,
                v: 0.0,
                payload: [0; 2],
            });
        }
        let h = group.intersect(lo, ld, tmax)?;
        // The member's instance entry and its primitive.
        Some(AnalyticHit {
            t: h.t,
            u: h.uv.x,
            v: h.uv.y,
            payload: [pg.first + h.member, h.prim],
        })
    }

    /// The instance and triangle of triangle BVH id `id`.
    #[inline]
    fn triangle_owner(&self, id: u32) -> (u32, u32) {
        if let Some(s) = self.tri_shift {
            return (id >> s, id & ((1 << s) - 1));
        }
        // The first mesh's first id is 0, so the point is at least 1.
        let k = self.tri_first.partition_point(|&f| f <= id) - 1;
        (self.tri_instance[k], id - self.tri_first[k])
    }

    /// The closest hit on `ray` before `ray.tmax`.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        if self.general {
            self.intersect_general(ray)
        } else if !self.spheres.is_empty() {
            self.intersect_spheres(ray)
        } else {
            self.intersect_quadrics(ray)
        }
    }

    /// [`Scene::intersect`] through [`Scene::intersect_analytic`]. Its own function, as
    /// [`Scene::intersect_spheres`]: with the test for spheres in the same function, the
    /// traversal's registers were allocated differently, 9 more instructions per query on the
    /// Cornell box.
    #[inline(never)]
    fn intersect_general(&self, ray: &Ray) -> Option<Hit> {
        let bvh = self.bvh.as_ref()?;
        let h = bvh.intersect(ray.o, ray.d, ray.tmax, |id, tmax, any| {
            self.intersect_analytic(id, ray, tmax, any)
        })?;
        Some(self.hit_of::<false>(h))
    }

    /// [`Scene::intersect`] in a scene whose analytic primitives are all spheres.
    #[inline(never)]
    fn intersect_spheres(&self, ray: &Ray) -> Option<Hit> {
        self.intersect_own::<true>(
            ray,
            #[inline(always)]
            |id, tmax| sphere_hit(&self.spheres[id as usize], ray, tmax),
        )
    }

    /// [`Scene::intersect`] in a scene whose analytic primitives are all cylinders and disks.
    #[inline(never)]
    fn intersect_quadrics(&self, ray: &Ray) -> Option<Hit> {
        let held = held_ray(ray);
        self.intersect_own::<false>(
            ray,
            #[inline(always)]
            |id, tmax| quadric_hit(&self.quadrics[id as usize], held, tmax),
        )
    }

    /// The closest hit with the analytic primitives tested by `test` (id, tmax) in the
    /// traversal's loop, the scene building their hits' geometry itself ([`Hit::own_geom`]);
    /// `TWO_LEVEL` as for [`crate::bvh::Bvh::intersect_flat_first`].
    #[inline(always)]
    fn intersect_own<const TWO_LEVEL: bool>(
        &self,
        ray: &Ray,
        test: impl Fn(u32, f32) -> Option<AnalyticHit>,
    ) -> Option<Hit> {
        let bvh = self.bvh.as_ref()?;
        let h = bvh.intersect_flat_first::<TWO_LEVEL, _>(
            ray.o,
            ray.d,
            ray.tmax,
            #[inline(always)]
            |id, tmax, _| test(id, tmax),
        )?;
        Some(self.hit_of::<true>(h))
    }

    /// The scene's hit record of a BVH hit; with `OWN`, of a traversal whose analytic primitives
    /// are all spheres, or all cylinders and disks ([`Hit::own_geom`]).
    #[inline(always)]
    fn hit_of<const OWN: bool>(&self, h: crate::bvh::BvhHit) -> Hit {
        let (instance, prim) = if h.analytic {
            (h.payload[0], h.payload[1])
        } else {
            self.triangle_owner(h.id)
        };
        Hit {
            t: h.t,
            instance,
            prim,
            uv: Vec2::new(h.u, h.v),
            own_geom: OWN && h.analytic,
        }
    }

    /// The next hit on a shadow ray through the scene's passable surfaces (see
    /// [`Scene::intersect_passable`], whose answers it gives): `first` for the ray from the
    /// shading point, not for the rest of it after a passable crossing. With the split trees
    /// of [`ShadowTrees`] (scenes with media and passable surfaces), the first query is an
    /// occlusion test over the stopping surfaces alone — most shadow rays there end at one,
    /// and the test never visits the passable ones (a null box around the whole scene is
    /// tested by every ray otherwise) — and every query after it a closest hit among the
    /// passable surfaces alone: the occlusion test covered the whole ray.
    pub fn shadow_hit(
        &self,
        ray: &Ray,
        sm: &SceneMedia,
        first: bool,
    ) -> Result<Option<Hit>, crate::bvh::Blocked> {
        let Some(split) = &sm.shadow_trees else {
            return self.intersect_passable(ray, &sm.passable);
        };
        // The analytic primitives tested as `Scene::intersect` tests them: in the traversal's
        // loop when they are all spheres, or all cylinders and disks (their hits then build
        // their geometry in the scene, [`Hit::own_geom`]).
        if self.general {
            self.shadow_hit_split::<false>(
                split,
                ray,
                first,
                #[inline(always)]
                |id, tmax, any| self.intersect_analytic(id, ray, tmax, any),
            )
        } else if !self.spheres.is_empty() {
            self.shadow_hit_split::<true>(
                split,
                ray,
                first,
                #[inline(always)]
                |id, tmax, _| sphere_hit(&self.spheres[id as usize], ray, tmax),
            )
        } else {
            self.shadow_hit_split::<true>(
                split,
                ray,
                first,
                #[inline(always)]
                |id, tmax, _| quadric_hit(&self.quadrics[id as usize], ray, tmax),
            )
        }
    }

    /// [`Scene::shadow_hit`] through the split trees, `test` (id, tmax, any) intersecting the
    /// analytic primitives; `OWN` as for [`Scene::hit_of`].
    #[inline(always)]
    fn shadow_hit_split<const OWN: bool>(
        &self,
        split: &ShadowTrees,
        ray: &Ray,
        first: bool,
        test: impl Fn(u32, f32, bool) -> Option<AnalyticHit> + Copy,
    ) -> Result<Option<Hit>, crate::bvh::Blocked> {
        if first
            && let Some(b) = &split.blockers
            && b.occluded(ray.o, ray.d, ray.tmax, test)
        {
            return Err(crate::bvh::Blocked);
        }
        // The passable tree's closest hit by the passable query with nothing blocking (a
        // second caller of `Bvh::intersect` would stop it being inlined into
        // `Scene::intersect`: +1.6% on the Cornell box).
        let Some(b) = &split.passables else {
            return Ok(None);
        };
        let h = b.intersect_passable(ray.o, ray.d, ray.tmax, test, |_, _, _| false)?;
        Ok(h.map(|h| self.hit_of::<OWN>(h)))
    }

    /// The next hit on a shadow ray that passes the instances `passable` marks (null BSDFs,
    /// masks; see [`SceneMedia::passable`]) and is stopped by every other: `Err(Blocked)` when
    /// the traversal meets a stopping surface before the closest hit so far, else the closest
    /// (passable) hit or `None` ([`crate::bvh::Bvh::intersect_passable`] says exactly when).
    pub fn intersect_passable(
        &self,
        ray: &Ray,
        passable: &[bool],
    ) -> Result<Option<Hit>, crate::bvh::Blocked> {
        let Some(bvh) = self.bvh.as_ref() else {
            return Ok(None);
        };
        let blocks = |id: u32, analytic: bool, payload: [u32; 2]| {
            let instance = if !analytic {
                self.triangle_owner(id).0
            } else {
                match self.analytic[id as usize] {
                    o if o.instance == PLACED => payload[0],
                    o => o.instance,
                }
            };
            !passable.get(instance as usize).copied().unwrap_or(false)
        };
        let h = bvh.intersect_passable(
            ray.o,
            ray.d,
            ray.tmax,
            |id, tmax, any| self.intersect_analytic(id, ray, tmax, any),
            blocks,
        )?;
        Ok(h.map(|h| self.hit_of::<false>(h)))
    }

    /// Whether anything lies on the ray before `ray.tmax`.
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        if self.general {
            self.occluded_general(ray)
        } else if !self.spheres.is_empty() {
            self.occluded_spheres(ray)
        } else {
            self.occluded_quadrics(ray)
        }
    }

    /// [`Scene::occluded`] through [`Scene::intersect_analytic`] (apart, as
    /// [`Scene::intersect_general`]).
    #[inline(never)]
    fn occluded_general(&self, ray: &Ray) -> bool {
        self.bvh.as_ref().is_some_and(|bvh| {
            bvh.occluded(ray.o, ray.d, ray.tmax, |id, tmax, any| {
                self.intersect_analytic(id, ray, tmax, any)
            })
        })
    }

    /// [`Scene::occluded`] in a scene whose analytic primitives are all spheres (as
    /// [`Scene::intersect_spheres`]).
    #[inline(never)]
    fn occluded_spheres(&self, ray: &Ray) -> bool {
        self.occluded_own::<false>(
            ray,
            #[inline(always)]
            |id, tmax| sphere_hit(&self.spheres[id as usize], ray, tmax),
        )
    }

    /// [`Scene::occluded`] in a scene whose analytic primitives are all cylinders and disks.
    #[inline(never)]
    fn occluded_quadrics(&self, ray: &Ray) -> bool {
        let held = held_ray(ray);
        self.occluded_own::<true>(
            ray,
            #[inline(always)]
            |id, tmax| quadric_hit(&self.quadrics[id as usize], held, tmax),
        )
    }

    /// [`Scene::occluded`] with the analytic primitives tested by `test` in the loop (as
    /// [`Scene::intersect_own`]); `TWO_LEVEL` as for [`crate::bvh::Bvh::occluded_flat_first`].
    #[inline(always)]
    fn occluded_own<const TWO_LEVEL: bool>(
        &self,
        ray: &Ray,
        test: impl Fn(u32, f32) -> Option<AnalyticHit>,
    ) -> bool {
        self.bvh.as_ref().is_some_and(|bvh| {
            bvh.occluded_flat_first::<TWO_LEVEL, _>(
                ray.o,
                ray.d,
                ray.tmax,
                #[inline(always)]
                |id, tmax, _| test(id, tmax),
            )
        })
    }

    /// [`Scene::occluded`] for up to [`crate::bvh::PACKET`] rays in one traversal: bit k is
    /// set when ray k is blocked (the same answers, ray by ray).
    pub fn occluded_packet(&self, rays: &[Ray]) -> u8 {
        let Some(bvh) = self.bvh.as_ref() else {
            return 0;
        };
        let mut soa = [(Vec3::ZERO, Vec3::ZERO, 0.0f32); crate::bvh::PACKET];
        for (k, r) in rays.iter().enumerate().take(crate::bvh::PACKET) {
            soa[k] = (r.o, r.d, r.tmax);
        }
        let packet = crate::bvh::ShadowPacket::new(&soa[..rays.len().min(crate::bvh::PACKET)]);
        bvh.occluded_packet(&packet, |k, id, tmax| {
            self.intersect_analytic(id, &rays[k], tmax, true).is_some()
        })
    }

    /// The interaction at `hit` on `ray`. Inlined: a hit on a sphere, cylinder or disk found by
    /// [`Scene::intersect_spheres`] or [`Scene::intersect_quadrics`] goes straight to
    /// [`Scene::sphere_interaction`], every other to [`Scene::interaction_general`].
    #[inline]
    pub fn interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction<'_> {
        // One test here: a three-way choice (general, sphere, quadric) in the integrator cost
        // sphere and mesh scenes ~0.2%.
        if hit.own_geom {
            self.sphere_interaction(ray, hit)
        } else {
            self.interaction_general(ray, hit)
        }
    }

    /// [`Scene::interaction`] at a hit on anything but a sphere. A flat triangle's hit reads
    /// its record ([`Instance::flat`]) here; every other goes on to
    /// [`Scene::interaction_read`], a call of its own so that this path saves no registers.
    #[inline(never)]
    fn interaction_general(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction<'_> {
        let inst = &self.instances[hit.instance as usize];
        let Some(flat) = &inst.flat else {
            return self.interaction_read(ray, hit);
        };
        let t = &flat[hit.prim as usize];
        let wi = -ray.d;
        let emitter = inst.emitter.map(|e| &*self.emitters[e as usize]);
        SurfaceInteraction::flat_local(
            &t.geom(hit.uv, Vec2::ZERO),
            wi,
            t.local(wi),
            hit.instance,
            inst.bsdf_ref(),
            emitter,
        )
    }

    /// [`Scene::interaction_general`] at a hit on anything but a flat triangle read from its
    /// record: the shape's geometry, read from its mesh or asked of the shape.
    #[inline(never)]
    fn interaction_read(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction<'_> {
        let inst = &self.instances[hit.instance as usize];
        let emitter = inst.emitter.map(|e| &*self.emitters[e as usize]);
        let g = match inst.placement {
            // A mesh's hit read from it directly (what its `surface` returns), a flat
            // triangle's with its frame.
            None => match &inst.mesh {
                Some(m) => match m.flat_geom_at_reading(hit.prim, hit.uv, inst.reads_uv) {
                    Some(f) => {
                        let wi = -ray.d;
                        return SurfaceInteraction::flat(
                            &f,
                            wi,
                            hit.instance,
                            inst.bsdf_ref(),
                            emitter,
                        );
                    }
                    None => m.geom_at_reading(hit.prim, hit.uv, inst.reads_uv),
                },
                None => {
                    let h = PrimHit {
                        t: hit.t,
                        uv: hit.uv,
                    };
                    if inst.reads_uv {
                        inst.shape.surface(hit.prim, ray, &h)
                    } else {
                        inst.shape.surface_without_uv(hit.prim, ray, &h)
                    }
                }
            },
            Some(k) => {
                let pg = &self.placements[k as usize];
                let member = hit.instance - pg.first;
                pg.placement.surface(member, hit.prim, ray, hit.t, hit.uv)
            }
        };
        SurfaceInteraction::new(&g, -ray.d, hit.instance, inst.bsdf_ref(), emitter)
    }

    /// [`Scene::interaction`] at a hit on a sphere: its geometry and the interaction (which
    /// needs no shading-normal tilt) inlined here, apart from the mesh path it would slow; a hit
    /// on a cylinder or disk goes on to [`Scene::quadric_interaction`].
    #[inline(never)]
    fn sphere_interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction<'_> {
        let inst = &self.instances[hit.instance as usize];
        let Some(s) = &inst.sphere else {
            return self.quadric_interaction(ray, hit);
        };
        let emitter = inst.emitter.map(|e| &*self.emitters[e as usize]);
        let (mut g, local) = s.geom(ray, hit.t);
        if inst.reads_uv {
            g.uv = SphereGeometry::uv(local);
        }
        SurfaceInteraction::untilted(&g, -ray.d, hit.instance, inst.bsdf_ref(), emitter)
    }

    /// [`Scene::interaction`] at a hit on a cylinder or disk, as [`Scene::sphere_interaction`]:
    /// its geometry (ns = ng) and the untilted interaction inlined, no virtual call.
    #[inline(never)]
    fn quadric_interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction<'_> {
        let inst = &self.instances[hit.instance as usize];
        let Some(q) = &inst.quadric else {
            return self.interaction_general(ray, hit);
        };
        let emitter = inst.emitter.map(|e| &*self.emitters[e as usize]);
        let h = PrimHit {
            t: hit.t,
            uv: hit.uv,
        };
        let g = q.surface(ray, &h, inst.reads_uv);
        SurfaceInteraction::untilted(&g, -ray.d, hit.instance, inst.bsdf_ref(), emitter)
    }

    /// Picks an emitter with `u.x` and samples a direction towards it with `u`, its x rescaled
    /// to [0, 1) within the picked emitter's interval (as Mitsuba 3's `Scene::sample_emitter`):
    /// one 2D sample does both, so the samples that pick an emitter are still a stratified set
    /// when `u` comes from one. The sample's pdf and weight include the selection probability.
    /// Visibility is not tested.
    #[inline]
    pub fn sample_emitter(&self, r: &RefPoint, u: Vec2) -> Option<EmitterSample> {
        self.sample_emitter_picked::<true>(r, u).map(|(_, s)| s)
    }

    /// [`Scene::sample_emitter`], also telling which emitter (index into `emitters`) it picked.
    #[inline(always)]
    pub fn sample_emitter_indexed(&self, r: &RefPoint, u: Vec2) -> Option<(u32, EmitterSample)> {
        self.sample_emitter_picked::<false>(r, u)
    }

    /// The two above; `PER_ARM` only chooses how the code is laid out, never a value: the
    /// sample scaled in each arm (diffuse surface, other emitter), so that a diffuse surface's
    /// sample stays in registers (Cornell −1.1%), or once after the arms join, which is
    /// cheaper inside `volpath`'s medium loop (the per-arm form there: fog-shaft +1.5%,
    /// translucent +1.1%, its larger code spilled).
    #[inline(always)]
    fn sample_emitter_picked<const PER_ARM: bool>(
        &self,
        r: &RefPoint,
        u: Vec2,
    ) -> Option<(u32, EmitterSample)> {
        // The pick first, then one sample: the two ways to pick join before the sample is
        // built (joined after it, the sample was copied on the stack twice more).
        let (i, surface, ux, pmf) = if let Some(surface) = &self.selection.single {
            // One emitter, of probability exactly 1: what the general pick computes
            // (`sample_reuse`'s clamp; x · 1 and x / 1 are x), without its loads and tests,
            // and its surface without the index's bounds check.
            (0, surface, u.x.clamp(0.0, BELOW_ONE), 1.0)
        } else {
            if self.emitters.is_empty() {
                return None;
            }
            let (i, ux, pmf) = self.selection.sample_reuse(u.x);
            if !(pmf > 0.0) {
                return None;
            }
            (i, &self.selection.surfaces[i], ux, pmf)
        };
        // Unconditionally: a pmf of 1 (one emitter) changes neither (x · 1 and x / 1 are x),
        // and a test of it after the join was compiled to both operations and a blend.
        let scale = |mut s: EmitterSample| {
            s.pdf *= pmf;
            s.weight /= pmf;
            (crate::simd_math::all_finite(s.weight) && s.pdf > 0.0).then_some((i as u32, s))
        };
        // Emitter `i`'s sample; a diffuse surface is sampled here, with one virtual call (its
        // shape's) instead of two.
        let u = Vec2::new(ux, u.y);
        if PER_ARM {
            match surface {
                Some(surface) => scale(surface.sample_direction(r, u)?),
                None => scale(self.emitters[i].sample_direction(r, u)?),
            }
        } else {
            scale(match surface {
                Some(surface) => surface.sample_direction(r, u)?,
                None => self.emitters[i].sample_direction(r, u)?,
            })
        }
    }

    /// The emitter [`Scene::sample_emitter`] picks when its sample's x is `u_sel`, or `None`
    /// when there is none to pick.
    pub fn pick_emitter(&self, u_sel: f32) -> Option<u32> {
        if self.selection.single.is_some() {
            // One emitter of probability 1: the search below would pick it for every u.
            return Some(0);
        }
        if self.emitters.is_empty() {
            return None;
        }
        let i = self.selection.sample(u_sel);
        (self.selection.pmf[i] > 0.0).then_some(i as u32)
    }

    /// Density of [`Scene::sample_emitter`] producing `hit` on emitter `e`.
    #[inline]
    pub fn emitter_pdf(&self, e: u32, r: &RefPoint, hit: &EmitterHit) -> f32 {
        let pmf = self.selection.pmf[e as usize];
        if pmf > 0.0 {
            let pdf = match &self.selection.surfaces[e as usize] {
                Some(surface) => surface.pdf_direction(r, hit),
                None => self.emitters[e as usize].pdf_direction(r, hit),
            };
            pdf * pmf
        } else {
            0.0
        }
    }

    /// Shadow test for an emitter sample taken at `r`.
    #[inline(always)]
    pub fn unoccluded(&self, r: &RefPoint, s: &EmitterSample) -> bool {
        !self.occluded(&Self::shadow_ray(r, s))
    }

    /// The shadow ray [`Scene::unoccluded`] tests: from `r` to the sampled point (offset from
    /// both surfaces), or towards a light at infinity.
    #[inline]
    pub fn shadow_ray(r: &RefPoint, s: &EmitterSample) -> Ray {
        if s.dist.is_finite() {
            crate::interaction::spawn_ray_between(r.p, r.n, s.p, s.n)
        } else {
            let o = if r.n == Vec3::ZERO {
                r.p
            } else {
                crate::geometry::offset_origin(r.p, r.n, s.d)
            };
            Ray::new(o, s.d)
        }
    }

    pub fn has_environment(&self) -> bool {
        !self.infinite.is_empty()
    }

    /// Radiance from lights at infinity along a ray with direction `d`, and the density with
    /// which emitter sampling at `r` would have produced that direction.
    #[inline]
    pub fn environment(&self, r: &RefPoint, d: Vec3) -> (Rgb, f32) {
        match self.selection.env {
            Environment::Uniform { l, pdf } => (l, pdf),
            Environment::One { e, pmf } => self.environment_one(e, pmf, r, d),
            Environment::General => self.environment_general(r, d),
        }
    }

    /// [`Scene::environment`] with one light at infinity, `e` (selection probability `pmf`):
    /// the sum's operations for one term.
    fn environment_one(&self, e: u32, pmf: f32, r: &RefPoint, d: Vec3) -> (Rgb, f32) {
        let (le, p) = self.emitters[e as usize].eval_infinite_pdf(r, d);
        add_environment_term((Rgb::ZERO, 0.0), le, p, pmf)
    }

    /// [`Scene::environment`] as the sum over the lights at infinity.
    fn environment_general(&self, r: &RefPoint, d: Vec3) -> (Rgb, f32) {
        self.infinite.iter().fold((Rgb::ZERO, 0.0), |acc, &e| {
            let (le, p) = self.emitters[e as usize].eval_infinite_pdf(r, d);
            add_environment_term(acc, le, p, self.selection.pmf[e as usize])
        })
    }

    /// Radiance from lights at infinity along `d` (without the density of
    /// [`Scene::environment`], for rays no MIS weight is needed for).
    #[inline]
    pub fn environment_radiance(&self, d: Vec3) -> Rgb {
        match self.selection.env {
            Environment::Uniform { l, .. } => l,
            Environment::One { e, .. } => self.environment_radiance_one(e, d),
            Environment::General => self.environment_radiance_general(d),
        }
    }

    /// [`Scene::environment_radiance`] of the one light at infinity `e` (the sum's bits).
    fn environment_radiance_one(&self, e: u32, d: Vec3) -> Rgb {
        Rgb::ZERO + self.emitters[e as usize].eval_infinite(d)
    }

    /// [`Scene::environment_radiance`] as the sum over the lights at infinity.
    fn environment_radiance_general(&self, d: Vec3) -> Rgb {
        self.infinite
            .iter()
            .map(|&e| self.emitters[e as usize].eval_infinite(d))
            .sum()
    }
}

/// The largest f32 below 1: where a sample rescaled into an emitter's interval is clamped.
pub(crate) const BELOW_ONE: f32 = 1.0 - f32::EPSILON * 0.5;

/// One light at infinity's term of [`Scene::environment`]'s sum: its radiance `le` added, and
/// its density `p` times its selection probability `pmf` where that is not zero (every form of
/// the sum adds its terms so, for the same bits).
#[inline(always)]
fn add_environment_term((l, pdf): (Rgb, f32), le: Rgb, p: f32, pmf: f32) -> (Rgb, f32) {
    (l + le, if pmf > 0.0 { pdf + p * pmf } else { pdf })
}

/// A discrete distribution over the scene's emitters.
pub(crate) struct EmitterSelection {
    pmf: Vec<f32>,
    /// Running sums of `pmf`; the last entry is exactly 1.
    cdf: Vec<f32>,
    /// The first eight entries of `cdf`, padded with +∞, in two vectors: with up to eight
    /// emitters, the number of entries ≤ u is two compares and two bit counts.
    cdf8: [Vec4; 2],
    /// Per emitter what [`EmitterSelection::sample_reuse`] reads: its cdf interval and pmf.
    pub(crate) intervals: Vec<Interval>,
    /// What escaped rays see, with the densities of this selection.
    env: Environment,
    /// Per emitter, its [`Emitter::diffuse_surface`], which the scene samples itself.
    pub(crate) surfaces: Vec<Option<DiffuseSurface>>,
    /// With one emitter, of probability exactly 1: `Some` of its entry in `surfaces` (read
    /// without an index); `None` otherwise.
    pub(crate) single: Option<Option<DiffuseSurface>>,
}

/// Emitter i's interval [cdf[i − 1], cdf[i]) of the selection (from 0 for the first) as its
/// lower end and its width `cdf[i] − lo` (the subtraction done once), and its pmf.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Interval {
    pub(crate) lo: f32,
    pub(crate) width: f32,
    pub(crate) pmf: f32,
}

/// The scene's lights at infinity as [`Scene::environment`] answers them.
#[derive(Clone, Copy, Debug)]
enum Environment {
    /// One light at infinity (and no other) whose radiance and density are the same in every
    /// direction ([`Emitter::uniform_infinite`]: a `constant` emitter): `l` and the density
    /// times its selection probability, computed as the sum over the lights would (0 + x), so
    /// the answer has the same bits without the loop and its calls.
    Uniform { l: Rgb, pdf: f32 },
    /// One light at infinity (and no other), emitter `e` of selection probability `pmf` (a
    /// map): its one term of the sum, without the loop.
    One { e: u32, pmf: f32 },
    /// Anything else (no light at infinity, several): the sum over the lights.
    General,
}

impl EmitterSelection {
    fn uniform(n: usize) -> Self {
        Self::from_weights(&vec![1.0; n])
    }

    /// This selection with its [`Environment`] and diffuse surfaces made from `emitters` (those
    /// it selects among).
    fn with_environment(mut self, emitters: &[Arc<dyn Emitter>]) -> Self {
        self.surfaces = emitters.iter().map(|e| e.diffuse_surface()).collect();
        self.single = (self.pmf == [1.0]).then(|| self.surfaces[0].clone());
        let mut infinite = emitters
            .iter()
            .zip(&self.pmf)
            .enumerate()
            .filter(|(_, (e, _))| e.flags().contains(crate::emitter::EmitterFlags::INFINITE));
        self.env = match (infinite.next(), infinite.next()) {
            (Some((i, (e, &pmf))), None) => match e.uniform_infinite() {
                Some((le, p)) => {
                    // The same operations as `Scene::environment_general`'s sum.
                    let (l, pdf) = add_environment_term((Rgb::ZERO, 0.0), le, p, pmf);
                    Environment::Uniform { l, pdf }
                }
                None => Environment::One { e: i as u32, pmf },
            },
            _ => Environment::General,
        };
        self
    }

    /// Half uniform, half in proportion to [`Emitter::power`] (defensive mixing: every emitter
    /// keeps at least 1/(2N), so a light whose power says little about what it contributes here —
    /// a small nearby lamp beside the sun — is never starved, and variance is at most twice that
    /// of uniform selection). Lights at infinity have no meaningful power next to finite ones:
    /// they enter the power half with the mean power of the finite lights. Uniform if an
    /// emitter gives no estimate or the estimates are unusable.
    fn by_power(emitters: &[Arc<dyn Emitter>]) -> Self {
        Self::by_power_weights(emitters).with_environment(emitters)
    }

    /// [`EmitterSelection::by_power`]'s distribution.
    fn by_power_weights(emitters: &[Arc<dyn Emitter>]) -> Self {
        let n = emitters.len();
        let w: Option<Vec<f64>> = emitters
            .iter()
            .map(|e| {
                e.power()
                    .filter(|p| p.is_finite() && *p >= 0.0)
                    .map(f64::from)
            })
            .collect();
        let Some(mut w) = w else {
            return Self::uniform(n);
        };
        let infinite: Vec<bool> = emitters
            .iter()
            .map(|e| e.flags().contains(crate::emitter::EmitterFlags::INFINITE))
            .collect();
        let finite: Vec<f64> = w
            .iter()
            .zip(&infinite)
            .filter(|(_, inf)| !**inf)
            .map(|(x, _)| *x)
            .collect();
        let mean_finite = if finite.is_empty() {
            1.0
        } else {
            finite.iter().sum::<f64>() / finite.len() as f64
        };
        for (x, inf) in w.iter_mut().zip(&infinite) {
            if *inf {
                *x = mean_finite;
            }
        }
        let total: f64 = w.iter().sum();
        if !(total > 0.0) {
            return Self::uniform(n);
        }
        let mixed: Vec<f64> = w.iter().map(|x| 0.5 / n as f64 + 0.5 * x / total).collect();
        Self::from_weights(&mixed)
    }

    fn from_weights(w: &[f64]) -> Self {
        let total: f64 = w.iter().sum();
        let mut acc = 0.0;
        let mut cdf: Vec<f32> = w
            .iter()
            .map(|x| {
                acc += x;
                (acc / total) as f32
            })
            .collect();
        if let Some(last) = cdf.last_mut() {
            *last = 1.0;
        }
        let pmf: Vec<f32> = w.iter().map(|x| (x / total) as f32).collect();
        let mut cdf8 = [f32::INFINITY; 8];
        for (c8, &c) in cdf8.iter_mut().zip(&cdf) {
            *c8 = c;
        }
        let intervals = (0..cdf.len())
            .map(|i| {
                let lo = if i == 0 { 0.0 } else { cdf[i - 1] };
                Interval {
                    lo,
                    width: cdf[i] - lo,
                    pmf: pmf[i],
                }
            })
            .collect();
        EmitterSelection {
            single: None,
            pmf,
            cdf,
            cdf8: [Vec4::from_slice(&cdf8[..4]), Vec4::from_slice(&cdf8[4..])],
            intervals,
            env: Environment::General,
            surfaces: Vec::new(),
        }
    }

    /// The index whose cdf interval holds `u` (never one of probability zero): the number of
    /// cdf entries ≤ u (the cdf never decreases), at most the last index.
    #[inline(always)]
    pub(crate) fn sample(&self, u: f32) -> usize {
        let n = self.cdf.len();
        let below = if n <= 8 {
            // The padding's +∞ counts only for u = +∞, which the last index takes anyway.
            let u = Vec4::splat(u);
            let [a, b] = self.cdf8;
            (u.cmpge(a).bitmask().count_ones() + u.cmpge(b).bitmask().count_ones()) as usize
        } else {
            self.cdf.partition_point(|&c| c <= u)
        };
        below.min(n - 1)
    }

    /// [`EmitterSelection::sample`], `u`'s position within the picked interval, in [0, 1), and
    /// the pick's probability.
    #[inline(always)]
    fn sample_reuse(&self, u: f32) -> (usize, f32, f32) {
        let i = self.sample(u);
        let Interval { lo, width, pmf } = self.intervals[i];
        let x = if width > 0.0 { (u - lo) / width } else { 0.0 };
        (i, x.clamp(0.0, BELOW_ONE), pmf)
    }
}

#[cfg(test)]
mod selection_tests {
    use super::EmitterSelection;

    /// The selection never picks an emitter of probability zero for u in [0, 1), and picks
    /// the first whose cdf exceeds u, also with zero-probability runs, at and beside every cdf
    /// value, outside [0, 1) and for NaN (0).
    #[test]
    fn selection_picks_the_first_cdf_above_u() {
        let weights: [&[f64]; 7] = [
            &[1.0, 3.0],
            &[0.0, 2.0, 0.0, 1.0],
            &[1.0, 0.0, 0.0, 5.0, 1e-9, 2.0, 0.0, 4.0],
            &[1.0, 2.0, 0.0, 0.0, 3.0, 1.0, 1.0, 0.5, 0.25],
            &[0.125; 40],
            &[3.0, 1.0, 0.0, 2.0, 1.0, 1.0, 0.5, 2.0],
            &[1.0],
        ];
        let mut checked = 0;
        for w in weights {
            let sel = EmitterSelection::from_weights(w);
            let mut us: Vec<f32> = (0..200).map(|k| k as f32 / 199.0).collect();
            for &c in &sel.cdf {
                us.extend([c, c.next_down(), c.next_up()]);
            }
            us.extend([-0.0, -1.0, 2.0, f32::NAN]);
            for u in us {
                let want = sel
                    .cdf
                    .iter()
                    .position(|&c| !(c <= u))
                    .unwrap_or(sel.cdf.len() - 1);
                assert_eq!(sel.sample(u), want, "u = {u} in {:?}", sel.cdf);
                assert!(u.is_nan() || sel.pmf[want] > 0.0 || !(0.0..1.0).contains(&u));
                // The rescaled sample: u's place in the interval, from the cdf's own entries.
                let (i, x, pmf) = sel.sample_reuse(u);
                let lo = if i == 0 { 0.0 } else { sel.cdf[i - 1] };
                let width = sel.cdf[i] - lo;
                let x_want = if width > 0.0 { (u - lo) / width } else { 0.0 };
                assert_eq!((i, pmf), (want, sel.pmf[want]));
                assert_eq!(x.to_bits(), x_want.clamp(0.0, super::BELOW_ONE).to_bits());
                checked += 1;
            }
        }
        assert!(checked > 1000, "{checked}");
    }
}

/// The scene's participating media and where they are: per-instance interior/exterior media and
/// the camera's medium. Kept apart from [`Instance`] so that surface-only rendering never touches
/// it; only integrators that handle media read it.
#[derive(Default)]
pub struct SceneMedia {
    pub media: Vec<Arc<dyn crate::medium::Medium>>,
    /// Indexed by instance; empty when no shape names a medium.
    pub interfaces: Vec<crate::medium::MediumInterface>,
    /// The medium the sensor sits in.
    pub camera: Option<u32>,
    /// Whether some instance's BSDF can let light straight through (a `null` BSDF or a
    /// `mask`: its flags have the NULL lobe), so shadow rays must look through it.
    pub has_null_surfaces: bool,
    /// Per instance, whether its BSDF has the NULL lobe (empty when none has): the surfaces a
    /// shadow ray may pass ([`Scene::intersect_passable`]).
    pub passable: Vec<bool>,
    /// The scene's primitives in two trees, for [`Scene::shadow_hit`]: made by
    /// [`Scene::set_media`] when the scene has passable surfaces and no placed groups (a
    /// group's members are one primitive of the scene's tree, passable or not).
    pub shadow_trees: Option<ShadowTrees>,
    /// The point-like emitters (delta position: point and spot lights) with a non-zero
    /// selection probability: their positions and those probabilities renormalized over them
    /// (for strategies that aim at them, as `volpath`'s light cones).
    pub point_lights: Vec<(Vec3, f32)>,
    /// Per emitter, its [`Emitter::point_source`](crate::emitter::Emitter::point_source) (read
    /// once here: equiangular sampling asks for it at every medium segment).
    pub point_sources: Vec<Option<crate::emitter::PointSource>>,
    /// When every emitter is a point source shining only into a cone (spot lights), the cones:
    /// (apex, unit axis, cos θmax); empty when some emitter may shine elsewhere.
    pub cones: Vec<(Vec3, Vec3, f32)>,
}

/// The primitives of the instances that stop shadow rays, and of those that they pass, each
/// in a tree of its own with the scene's ids (`None`: no such primitive).
pub struct ShadowTrees {
    pub blockers: Option<Bvh>,
    pub passables: Option<Bvh>,
}

impl SceneMedia {
    /// Whether there is anything for a media-aware integrator to do.
    pub fn is_empty(&self) -> bool {
        self.media.is_empty() && !self.has_null_surfaces
    }

    /// The media interface of `instance` (none set for shapes that name no medium).
    pub fn interface(&self, instance: u32) -> crate::medium::MediumInterface {
        self.interfaces
            .get(instance as usize)
            .copied()
            .unwrap_or_default()
    }
}

impl Scene {
    fn has_null_surfaces(&self) -> bool {
        self.instances
            .iter()
            .any(|i| i.bsdf.flags().intersects(crate::bsdf::BsdfFlags::NULL))
    }

    /// [`SceneMedia::passable`].
    fn passable(&self) -> Vec<bool> {
        if !self.has_null_surfaces() {
            return Vec::new();
        }
        self.instances
            .iter()
            .map(|i| i.bsdf.flags().intersects(crate::bsdf::BsdfFlags::NULL))
            .collect()
    }

    /// Sets the media: `interfaces` is indexed by instance (shorter means none for the rest),
    /// `camera` is the sensor's medium; indices refer to `media`. Call once, before rendering.
    pub fn set_media(
        &mut self,
        media: Vec<Arc<dyn crate::medium::Medium>>,
        mut interfaces: Vec<crate::medium::MediumInterface>,
        camera: Option<u32>,
    ) {
        let n = media.len() as u32;
        assert!(
            camera.is_none_or(|c| c < n)
                && interfaces.iter().all(|m| {
                    m.interior.is_none_or(|c| c < n) && m.exterior.is_none_or(|c| c < n)
                }),
            "medium index out of range"
        );
        interfaces.truncate(self.instances.len());
        let has_null_surfaces = self.has_null_surfaces();
        let passable = self.passable();
        let shadow_trees = self.shadow_trees(&passable);
        self.media = std::sync::OnceLock::new();
        let _ = self.media.set(SceneMedia {
            media,
            interfaces,
            camera,
            has_null_surfaces,
            passable,
            shadow_trees,
            point_lights: self.point_lights(),
            point_sources: self.point_sources(),
            cones: self.cones(),
        });
    }

    /// [`SceneMedia::point_sources`].
    fn point_sources(&self) -> Vec<Option<crate::emitter::PointSource>> {
        self.emitters.iter().map(|e| e.point_source()).collect()
    }

    /// [`SceneMedia::cones`].
    fn cones(&self) -> Vec<(Vec3, Vec3, f32)> {
        let cones: Option<Vec<_>> = self
            .point_sources()
            .into_iter()
            .map(|ps| ps.and_then(|ps| ps.cone.map(|(axis, cos)| (ps.position, axis, cos))))
            .collect();
        cones.unwrap_or_default()
    }

    /// [`SceneMedia::point_lights`].
    fn point_lights(&self) -> Vec<(Vec3, f32)> {
        let mut out: Vec<(Vec3, f32)> = (0..self.emitters.len() as u32)
            .filter_map(|i| {
                let pmf = self.emitter_selection_pmf(i);
                let ps = self.emitters[i as usize].point_source()?;
                (pmf > 0.0).then_some((ps.position, pmf))
            })
            .collect();
        let total: f32 = out.iter().map(|l| l.1).sum();
        for l in &mut out {
            l.1 /= total;
        }
        out
    }

    /// [`SceneMedia::shadow_trees`] for the instances `passable` marks (none: no trees).
    fn shadow_trees(&self, passable: &[bool]) -> Option<ShadowTrees> {
        if passable.is_empty() || !self.placements.is_empty() {
            return None;
        }
        let shapes = &self.instances[..passable.len()];
        let tree = |pass: bool| {
            Bvh::build_from(&ScenePrims::new(
                shapes,
                &[],
                &self.tri_first,
                Some(&|i| passable[i] == pass),
            ))
        };
        Some(ShadowTrees {
            blockers: tree(false),
            passables: tree(true),
        })
    }

    /// The scene's media (none unless [`Scene::set_media`] was called; null surfaces are found
    /// on first use).
    pub fn media(&self) -> &SceneMedia {
        self.media.get_or_init(|| SceneMedia {
            has_null_surfaces: self.has_null_surfaces(),
            passable: self.passable(),
            point_lights: self.point_lights(),
            point_sources: self.point_sources(),
            cones: self.cones(),
            ..SceneMedia::default()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::group::tests::Black;
    use crate::rng::Sampler;
    use crate::shape::Mesh;
    use glam::Mat4;

    /// A bumpy grid of 2n² triangles over [x − 1, x + 1] × [−1, 1] at height `z`.
    fn grid(n: u32, x0: f32, z: f32) -> Mesh {
        let mut p = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                let (x, y) = (
                    i as f32 / n as f32 * 2.0 - 1.0,
                    j as f32 / n as f32 * 2.0 - 1.0,
                );
                p.push(Vec3::new(
                    x0 + x,
                    y,
                    z + 0.1 * (9.0 * x).sin() * (7.0 * y).cos(),
                ));
            }
        }
        let mut t = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let a = j * (n + 1) + i;
                t.push([a, a + 1, a + n + 2]);
                t.push([a, a + n + 2, a + n + 1]);
            }
        }
        Mesh::new(p, None, None, t, &Mat4::IDENTITY, false, false).unwrap()
    }

    /// A scene large enough for the chunked build, read in place from its meshes (three of
    /// them: the triangle ids count across meshes): every hit names the instance and triangle
    /// that brute force finds.
    #[test]
    fn hits_of_a_chunked_scene_name_their_mesh_and_triangle() {
        let meshes: Vec<Arc<Mesh>> = vec![
            Arc::new(grid(4, -2.0, 0.5)),
            Arc::new(grid(260, 0.0, 0.0)),
            Arc::new(grid(7, 2.0, -0.5)),
        ];
        let total: usize = meshes.iter().map(|m| m.triangles.len()).sum();
        assert!(total >= 1 << 17, "{total}");
        let shapes = meshes
            .iter()
            .map(|m| ShapeDesc {
                shape: m.clone(),
                bsdf: Arc::new(Black),
                emitter: None,
            })
            .collect();
        let scene = Scene::new(shapes, Vec::new());
        let mut s = Sampler::new(5, 6);
        let mut per_instance = [0; 3];
        for _ in 0..300 {
            let o = Vec3::new(s.next_1d() * 6.4 - 3.2, s.next_1d() * 2.2 - 1.1, 2.0);
            let d = (Vec3::new(s.next_1d() - 0.5, s.next_1d() - 0.5, -4.0)).normalize();
            let ray = Ray {
                o,
                d,
                tmax: f32::INFINITY,
            };
            let mut want: Option<(f32, u32, u32)> = None;
            for (i, m) in meshes.iter().enumerate() {
                for k in 0..m.prim_count() {
                    if let Some(h) = m.intersect(k, &ray)
                        && want.is_none_or(|w| h.t < w.0)
                    {
                        want = Some((h.t, i as u32, k));
                    }
                }
            }
            let got = scene.intersect(&ray).map(|h| (h.t, h.instance, h.prim));
            assert_eq!(got, want, "o={o} d={d}");
            if let Some(w) = want {
                per_instance[w.1 as usize] += 1;
                let shadow = Ray {
                    tmax: w.0 * 0.999,
                    ..ray
                };
                assert!(!scene.occluded(&shadow));
                assert!(scene.occluded(&Ray {
                    tmax: w.0 * 1.001,
                    ..ray
                }));
            }
        }
        // (The grids overlap where their bumps meet: x = ±1.)
        assert!(per_instance.iter().all(|&c| c > 0), "{per_instance:?}");
    }

    /// A BSDF with the NULL lobe alone (a `null` surface: shadow rays pass it).
    struct Passable;
    impl crate::bsdf::Bsdf for Passable {
        fn flags(&self) -> crate::bsdf::BsdfFlags {
            crate::bsdf::BsdfFlags::NULL
        }
        fn eval(
            &self,
            _: &crate::bsdf::BsdfContext,
            _: &crate::bsdf::ShadingPoint,
            _: Vec3,
            _: Vec3,
        ) -> crate::Rgb {
            crate::Rgb::ZERO
        }
        fn pdf(
            &self,
            _: &crate::bsdf::BsdfContext,
            _: &crate::bsdf::ShadingPoint,
            _: Vec3,
            _: Vec3,
        ) -> f32 {
            0.0
        }
        fn sample(
            &self,
            _: &crate::bsdf::BsdfContext,
            _: &crate::bsdf::ShadingPoint,
            _: Vec3,
            _: f32,
            _: Vec2,
        ) -> Option<crate::bsdf::BsdfSample> {
            None
        }
    }

    /// Shadow queries through the split trees of a scene with media give brute force's
    /// answers: the first query `Blocked` exactly when a stopping surface lies on the ray, and
    /// otherwise (and every later query, whatever stops the ray) the closest passable hit.
    /// Without the split trees the scene's one tree gives the same answers wherever they are
    /// determined (a blocker before every passable hit, or none at all).
    #[test]
    fn shadow_hits_through_split_trees_are_those_of_brute_force() {
        // Four bumpy layers from z = 1.5 down to −1.5, the first and third passable.
        let meshes: Vec<Arc<Mesh>> = [
            (6, 0.0, 1.5),
            (5, 0.3, 0.5),
            (7, -0.2, -0.5),
            (4, 0.1, -1.5),
        ]
        .into_iter()
        .map(|(n, x, z)| Arc::new(grid(n, x, z)))
        .collect();
        let passable = [true, false, true, false];
        let scene = || {
            let shapes = meshes
                .iter()
                .zip(passable)
                .map(|(m, pass)| ShapeDesc {
                    shape: m.clone(),
                    bsdf: if pass {
                        Arc::new(Passable)
                    } else {
                        Arc::new(Black)
                    },
                    emitter: None,
                })
                .collect();
            Scene::new(shapes, Vec::new())
        };
        let one_tree = scene();
        assert!(one_tree.media().shadow_trees.is_none());
        let mut split = scene();
        split.set_media(Vec::new(), Vec::new(), None);
        assert!(split.media().shadow_trees.is_some());
        let mut s = Sampler::new(7, 8);
        let (mut blocked, mut through, mut free) = (0, 0, 0);
        for _ in 0..2000 {
            let o = Vec3::new(s.next_1d() * 2.4 - 1.2, s.next_1d() * 2.4 - 1.2, 2.5);
            let d = Vec3::new(s.next_1d() - 0.5, s.next_1d() - 0.5, -1.0).normalize();
            let ray = Ray {
                o,
                d,
                tmax: 0.5 + 4.5 * s.next_1d(),
            };
            let (mut blocker, mut closest): (Option<f32>, Option<(f32, u32, u32)>) = (None, None);
            for (i, m) in meshes.iter().enumerate() {
                for k in 0..m.prim_count() {
                    let Some(h) = m.intersect(k, &ray) else {
                        continue;
                    };
                    if h.t >= ray.tmax {
                        continue;
                    }
                    if !passable[i] {
                        blocker = Some(blocker.map_or(h.t, |b: f32| b.min(h.t)));
                    } else if closest.is_none_or(|c| h.t < c.0) {
                        closest = Some((h.t, i as u32, k));
                    }
                }
            }
            let answer = |r: Result<Option<Hit>, crate::bvh::Blocked>| {
                r.map(|h| h.map(|h| (h.t, h.instance, h.prim)))
            };
            let (sm1, sm2) = (one_tree.media(), split.media());
            let first = answer(split.shadow_hit(&ray, sm2, true));
            let later = answer(split.shadow_hit(&ray, sm2, false));
            assert_eq!(later, Ok(closest), "o={o} d={d}");
            let one = answer(one_tree.shadow_hit(&ray, sm1, true));
            if blocker.is_some() {
                assert_eq!(first, Err(crate::bvh::Blocked), "o={o} d={d}");
                blocked += 1;
                if closest.is_none_or(|c| blocker.unwrap() < c.0) {
                    assert_eq!(one, Err(crate::bvh::Blocked), "o={o} d={d}");
                }
            } else {
                assert_eq!(first, Ok(closest), "o={o} d={d}");
                assert_eq!(one, Ok(closest), "o={o} d={d}");
                if closest.is_some() {
                    through += 1;
                } else {
                    free += 1;
                }
            }
        }
        // Every kind of answer was checked.
        assert!(
            blocked > 100 && through > 100 && free > 10,
            "{blocked} {through} {free}"
        );
    }
}
