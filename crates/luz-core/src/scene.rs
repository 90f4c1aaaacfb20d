//! The scene: shape instances and emitters behind one BVH (obvhs' compressed wide BVH8).

use crate::Rgb;
use crate::bsdf::Bsdf;
use crate::emitter::{Emitter, EmitterHit, EmitterSample, RefPoint};
use crate::geometry::{Aabb, Ray};
use crate::interaction::SurfaceInteraction;
use crate::shape::{PrimHit, Shape, intersect_triangle};
use glam::{Vec2, Vec3, Vec3A};
use obvhs::cwbvh::CwBvh;
use std::sync::Arc;

/// A shape with its material and, for area lights, its emitter.
pub struct ShapeDesc {
    pub shape: Arc<dyn Shape>,
    pub bsdf: Arc<dyn Bsdf>,
    pub emitter: Option<Box<dyn Emitter>>,
}

pub struct Instance {
    pub shape: Arc<dyn Shape>,
    pub bsdf: Arc<dyn Bsdf>,
    /// Index into [`Scene::emitters`].
    pub emitter: Option<u32>,
}

/// A BVH primitive, stored in BVH leaf order so that traversal reads it with one access: a
/// flattened mesh triangle (48 bytes), or a marker for an analytic shape's primitive.
#[derive(Clone, Copy)]
struct Tri {
    p0: Vec3,
    e1: Vec3,
    e2: Vec3,
    instance: u32,
    /// Primitive index within the instance; `ANALYTIC` set for non-mesh primitives.
    prim: u32,
}

const ANALYTIC: u32 = 1 << 31;

#[derive(Clone, Copy, Debug)]
pub struct Hit {
    pub t: f32,
    pub instance: u32,
    pub prim: u32,
    pub uv: Vec2,
}

pub struct Scene {
    pub instances: Vec<Instance>,
    pub emitters: Vec<Arc<dyn Emitter>>,
    /// Emitters at infinity (seen by escaping rays).
    infinite: Vec<u32>,
    /// Indexed by BVH primitive id.
    prims: Vec<Tri>,
    bvh: Option<CwBvh>,
    bounds: Aabb,
}

impl Scene {
    pub fn new(shapes: Vec<ShapeDesc>, mut standalone: Vec<Box<dyn Emitter>>) -> Scene {
        let mut instances = Vec::with_capacity(shapes.len());
        let mut pending: Vec<Box<dyn Emitter>> = Vec::new();
        let mut tris = Vec::new();
        let mut analytic = Vec::new();
        let mut bounds = Aabb::EMPTY;
        for (i, sd) in shapes.into_iter().enumerate() {
            let i = i as u32;
            match sd.shape.mesh() {
                Some(m) => {
                    for (k, t) in m.triangles.iter().enumerate() {
                        let [a, b, c] = t.map(|j| m.positions[j as usize]);
                        tris.push(Tri {
                            p0: a,
                            e1: b - a,
                            e2: c - a,
                            instance: i,
                            prim: k as u32,
                        });
                    }
                }
                None => analytic.extend((0..sd.shape.prim_count()).map(|k| {
                    assert!(k < ANALYTIC, "too many primitives in one shape");
                    Tri {
                        p0: Vec3::ZERO,
                        e1: Vec3::ZERO,
                        e2: Vec3::ZERO,
                        instance: i,
                        prim: k | ANALYTIC,
                    }
                })),
            }
            for k in 0..sd.shape.prim_count() {
                bounds = bounds.union(sd.shape.prim_bounds(k));
            }
            let emitter = sd.emitter.map(|e| {
                pending.push(e);
                (pending.len() - 1) as u32
            });
            instances.push(Instance {
                shape: sd.shape,
                bsdf: sd.bsdf,
                emitter,
            });
        }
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

        let mut aabbs: Vec<obvhs::aabb::Aabb> = tris
            .iter()
            .map(|t| {
                let b = Aabb::from_points(&[t.p0, t.p0 + t.e1, t.p0 + t.e2]);
                to_obvhs(b)
            })
            .collect();
        aabbs.extend(analytic.iter().map(|a| {
            to_obvhs(
                instances[a.instance as usize]
                    .shape
                    .prim_bounds(a.prim & !ANALYTIC),
            )
        }));
        tris.append(&mut analytic);
        let (bvh, prims) = if aabbs.is_empty() {
            (None, Vec::new())
        } else {
            let bvh = obvhs::cwbvh::builder::build_cwbvh(
                &aabbs,
                obvhs::BvhBuildParams::fast_build(),
                &mut std::time::Duration::default(),
            );
            let prims = bvh
                .primitive_indices
                .iter()
                .map(|&i| tris[i as usize])
                .collect();
            (Some(bvh), prims)
        };
        Scene {
            instances,
            emitters,
            infinite,
            prims,
            bvh,
            bounds,
        }
    }

    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    fn obvhs_ray(ray: &Ray) -> obvhs::ray::Ray {
        // `+ 0.0` turns −0.0 components into +0.0: obvhs inverts −0.0 to −1/ε while its
        // traversal takes the octant from the sign bit, and such rays (e.g. exactly along an
        // axis) would miss everything.
        let d = ray.d + Vec3::ZERO;
        obvhs::ray::Ray::new(Vec3A::from(ray.o), Vec3A::from(d), 0.0, ray.tmax)
    }

    /// Tests BVH primitive `id`; returns its hit if closer than `tmax`.
    #[inline]
    fn intersect_prim(&self, id: usize, ray: &Ray, tmax: f32) -> Option<(u32, u32, PrimHit)> {
        let t = &self.prims[id];
        if t.prim & ANALYTIC == 0 {
            intersect_triangle(ray.o, ray.d, t.p0, t.e1, t.e2, tmax).map(|(th, b1, b2)| {
                (
                    t.instance,
                    t.prim,
                    PrimHit {
                        t: th,
                        uv: Vec2::new(b1, b2),
                    },
                )
            })
        } else {
            let k = t.prim & !ANALYTIC;
            let r = Ray { tmax, ..*ray };
            self.instances[t.instance as usize]
                .shape
                .intersect(k, &r)
                .map(|h| (t.instance, k, h))
        }
    }

    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let bvh = self.bvh.as_ref()?;
        let mut best: Option<Hit> = None;
        let mut hit = obvhs::ray::RayHit::none();
        bvh.ray_traverse(Self::obvhs_ray(ray), &mut hit, |r, id| {
            match self.intersect_prim(id, ray, r.tmax) {
                Some((instance, prim, h)) => {
                    best = Some(Hit {
                        t: h.t,
                        instance,
                        prim,
                        uv: h.uv,
                    });
                    h.t
                }
                None => f32::INFINITY,
            }
        });
        best
    }

    /// Whether anything lies on the ray before `ray.tmax`.
    pub fn occluded(&self, ray: &Ray) -> bool {
        let Some(bvh) = self.bvh.as_ref() else {
            return false;
        };
        !bvh.ray_traverse_miss(Self::obvhs_ray(ray), |r, id| {
            self.intersect_prim(id, ray, r.tmax)
                .map_or(f32::INFINITY, |h| h.2.t)
        })
    }

    pub fn interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction<'_> {
        let inst = &self.instances[hit.instance as usize];
        let g = inst.shape.surface(
            hit.prim,
            ray,
            &PrimHit {
                t: hit.t,
                uv: hit.uv,
            },
        );
        let emitter = inst.emitter.map(|e| &*self.emitters[e as usize]);
        SurfaceInteraction::new(&g, hit.t, -ray.d, hit.instance, &*inst.bsdf, emitter)
    }

    /// Probability of choosing any one emitter (uniform selection, as Mitsuba 3).
    fn emitter_pmf(&self) -> f32 {
        1.0 / self.emitters.len() as f32
    }

    /// Picks an emitter with `u_sel` and samples a direction towards it; the sample's pdf and
    /// weight include the selection probability. Visibility is not tested.
    pub fn sample_emitter(&self, r: &RefPoint, u_sel: f32, u: Vec2) -> Option<EmitterSample> {
        let n = self.emitters.len();
        if n == 0 {
            return None;
        }
        let i = ((u_sel * n as f32) as usize).min(n - 1);
        let mut s = self.emitters[i].sample_direction(r, u)?;
        let pmf = self.emitter_pmf();
        s.pdf *= pmf;
        s.weight /= pmf;
        (s.weight.is_finite() && s.pdf > 0.0).then_some(s)
    }

    /// Density of [`Scene::sample_emitter`] producing `hit` on emitter `e`.
    pub fn emitter_pdf(&self, e: u32, r: &RefPoint, hit: &EmitterHit) -> f32 {
        self.emitters[e as usize].pdf_direction(r, hit) * self.emitter_pmf()
    }

    /// Shadow test for an emitter sample taken at `r`.
    pub fn unoccluded(&self, r: &RefPoint, s: &EmitterSample) -> bool {
        let ray = if s.dist.is_finite() {
            crate::interaction::spawn_ray_between(r.p, r.n, s.p, s.n)
        } else {
            let o = if r.n == Vec3::ZERO {
                r.p
            } else {
                crate::geometry::offset_origin(r.p, r.n, s.d)
            };
            Ray::new(o, s.d)
        };
        !self.occluded(&ray)
    }

    pub fn has_environment(&self) -> bool {
        !self.infinite.is_empty()
    }

    /// Radiance from lights at infinity along a ray with direction `d`, and the density with
    /// which emitter sampling at `r` would have produced that direction.
    pub fn environment(&self, r: &RefPoint, d: Vec3) -> (Rgb, f32) {
        let mut l = Rgb::ZERO;
        let mut pdf = 0.0;
        let hit = EmitterHit {
            d,
            dist: f32::INFINITY,
            p: r.p,
            n: Vec3::ZERO,
        };
        for &e in &self.infinite {
            l += self.emitters[e as usize].eval_infinite(d);
            pdf += self.emitter_pdf(e, r, &hit);
        }
        (l, pdf)
    }
}

fn to_obvhs(b: Aabb) -> obvhs::aabb::Aabb {
    obvhs::aabb::Aabb::new(Vec3A::from(b.min), Vec3A::from(b.max))
}
