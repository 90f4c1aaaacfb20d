//! Shape groups and their instances (Mitsuba's `shapegroup` and `instance`): a group's shapes are
//! built once, in the group's own space, behind a BVH of their own; an instance places the group
//! with a transform, and the scene's BVH holds each instance as one primitive whose test
//! transforms the ray into the group's space and traverses the group's BVH (a two-level BVH).
//! Ten thousand instances of a million-triangle group cost ten thousand transforms, not ten
//! billion triangles.

use crate::bsdf::Bsdf;
use crate::bvh::{AnalyticHit, Bvh};
use crate::geometry::{Aabb, Ray, TransformExt};
use crate::shape::{PrimHit, Shape, SurfaceGeom};
use glam::{Mat3, Mat4, Vec2, Vec3};
use std::sync::Arc;

/// A shape of a group, with its material.
pub struct GroupMember {
    pub shape: Arc<dyn Shape>,
    pub bsdf: Arc<dyn Bsdf>,
}

pub struct ShapeGroup {
    pub members: Vec<GroupMember>,
    /// (member, primitive) of each BVH primitive id.
    owners: Vec<(u32, u32)>,
    bvh: Option<Bvh>,
    bounds: Aabb,
}

/// A group's hit in its own space: the member and its primitive, t along the ray as given
/// (whose direction need not be unit), and the primitive's parameterization.
#[derive(Clone, Copy, Debug)]
pub struct GroupHit {
    pub t: f32,
    pub member: u32,
    pub prim: u32,
    pub uv: Vec2,
}

impl ShapeGroup {
    pub fn new(members: Vec<GroupMember>) -> ShapeGroup {
        let mut prims = Vec::new();
        let mut owners = Vec::new();
        let mut bounds = Aabb::EMPTY;
        for (i, m) in members.iter().enumerate() {
            let own = |prim: u32| {
                owners.push((i as u32, prim));
                owners.len() as u32 - 1
            };
            crate::scene::shape_primitives(&*m.shape, own, &mut prims);
            for k in 0..m.shape.prim_count() {
                bounds = bounds.union(m.shape.prim_bounds(k));
            }
        }
        ShapeGroup {
            bvh: Bvh::build(&prims),
            members,
            owners,
            bounds,
        }
    }

    /// Bounds in the group's space.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Intersects analytic primitive `id` along `o + t·d` (any `d`): analytic shapes expect a
    /// unit direction, so the ray is normalized and t scaled back.
    fn analytic(&self, id: u32, o: Vec3, d: Vec3, tmax: f32) -> Option<AnalyticHit> {
        let (member, prim) = self.owners[id as usize];
        let len = d.length();
        let r = Ray {
            o,
            d: d / len,
            tmax: tmax * len,
        };
        let h = self.members[member as usize].shape.intersect(prim, &r)?;
        let t = h.t / len;
        (t < tmax).then_some(AnalyticHit {
            t,
            u: h.uv.x,
            v: h.uv.y,
            payload: [0; 2],
        })
    }

    /// The closest hit with 0 < t < `tmax` along `o + t·d` (group space).
    pub fn intersect(&self, o: Vec3, d: Vec3, tmax: f32) -> Option<GroupHit> {
        let h = self
            .bvh
            .as_ref()?
            .intersect(o, d, tmax, |id, tmax, _| self.analytic(id, o, d, tmax))?;
        let (member, prim) = self.owners[h.id as usize];
        Some(GroupHit {
            t: h.t,
            member,
            prim,
            uv: Vec2::new(h.u, h.v),
        })
    }

    /// Whether anything of the group lies on `o + t·d` with 0 < t < `tmax`.
    pub fn occluded(&self, o: Vec3, d: Vec3, tmax: f32) -> bool {
        self.bvh
            .as_ref()
            .is_some_and(|b| b.occluded(o, d, tmax, |id, tmax, _| self.analytic(id, o, d, tmax)))
    }
}

/// A group placed in the scene.
#[derive(Clone)]
pub struct Placement {
    pub group: Arc<ShapeGroup>,
    pub to_world: Mat4,
    to_local: Mat4,
    /// The inverse transpose of `to_world`'s linear part, for normals.
    normal_to_world: Mat3,
}

impl Placement {
    /// `None` if `to_world` cannot be inverted.
    pub fn new(group: Arc<ShapeGroup>, to_world: Mat4) -> Option<Placement> {
        let det = to_world.determinant();
        if !(det.abs() > 0.0 && det.is_finite()) {
            return None;
        }
        let to_local = to_world.inverse();
        Some(Placement {
            group,
            to_world,
            to_local,
            normal_to_world: Mat3::from_mat4(to_local).transpose(),
        })
    }

    /// The group's bounds in world space (the eight corners transformed).
    pub fn world_bounds(&self) -> Aabb {
        let b = self.group.bounds();
        if b.is_empty() {
            return b;
        }
        let corners: Vec<Vec3> = (0..8)
            .map(|k| {
                let pick = |bit: u32, lo: f32, hi: f32| if k & bit == 0 { lo } else { hi };
                self.to_world.point(Vec3::new(
                    pick(1, b.min.x, b.max.x),
                    pick(2, b.min.y, b.max.y),
                    pick(4, b.min.z, b.max.z),
                ))
            })
            .collect();
        Aabb::from_points(&corners)
    }

    /// The world ray in the group's space: same t (the direction is not renormalized).
    pub fn local_ray(&self, o: Vec3, d: Vec3) -> (Vec3, Vec3) {
        (
            self.to_local.transform_point3(o),
            self.to_local.transform_vector3(d),
        )
    }

    /// The surface of member `member`'s primitive `prim` hit at `t` along the world ray, in
    /// world space.
    pub fn surface(&self, member: u32, prim: u32, ray: &Ray, t: f32, uv: Vec2) -> SurfaceGeom {
        let (o, d) = self.local_ray(ray.o, ray.d);
        let len = d.length();
        let local = Ray {
            o,
            d: d / len,
            tmax: f32::INFINITY,
        };
        let g = self.group.members[member as usize].shape.surface(
            prim,
            &local,
            &PrimHit { t: t * len, uv },
        );
        let n = |v: Vec3| (self.normal_to_world * v).normalize_or_zero();
        SurfaceGeom {
            p: self.to_world.transform_point3(g.p),
            ng: n(g.ng),
            ns: n(g.ns),
            dpdu: self.to_world.transform_vector3(g.dpdu),
            uv: g.uv,
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::Rgb;
    use crate::bsdf::{BsdfContext, BsdfFlags, BsdfSample, ShadingPoint};
    use crate::rng::Sampler;
    use crate::scene::{Scene, ShapeDesc};
    use crate::shape::Mesh;

    /// A BSDF that reflects nothing, for geometry-only tests (also `scene`'s).
    pub(crate) struct Black;
    impl Bsdf for Black {
        fn flags(&self) -> BsdfFlags {
            BsdfFlags::DIFFUSE_REFLECTION
        }
        fn eval(&self, _: &BsdfContext, _: &ShadingPoint, _: Vec3, _: Vec3) -> Rgb {
            Rgb::ZERO
        }
        fn pdf(&self, _: &BsdfContext, _: &ShadingPoint, _: Vec3, _: Vec3) -> f32 {
            0.0
        }
        fn sample(
            &self,
            _: &BsdfContext,
            _: &ShadingPoint,
            _: Vec3,
            _: f32,
            _: Vec2,
        ) -> Option<BsdfSample> {
            None
        }
    }

    /// A bumpy grid of triangles in [−1, 1]² (two members: the grid and a tilted quad).
    fn members(to_world: &Mat4) -> Vec<Mesh> {
        let n = 12;
        let mut p = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                let (x, y) = (
                    i as f32 / n as f32 * 2.0 - 1.0,
                    j as f32 / n as f32 * 2.0 - 1.0,
                );
                p.push(Vec3::new(x, y, 0.2 * (3.0 * x).sin() * (2.0 * y).cos()));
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
        let quad = vec![
            Vec3::new(-0.5, -0.5, 0.6),
            Vec3::new(0.5, -0.5, 0.8),
            Vec3::new(0.5, 0.5, 0.8),
            Vec3::new(-0.5, 0.5, 0.6),
        ];
        vec![
            Mesh::new(p, None, None, t, to_world, false, false).unwrap(),
            Mesh::new(
                quad,
                None,
                None,
                vec![[0, 1, 2], [0, 2, 3]],
                to_world,
                true,
                false,
            )
            .unwrap(),
        ]
    }

    #[test]
    fn placed_groups_hit_what_transformed_copies_hit() {
        let places = [
            Mat4::from_translation(Vec3::new(3.0, 0.0, 0.0)),
            Mat4::from_scale_rotation_translation(
                Vec3::new(1.5, 0.7, 2.0),
                glam::Quat::from_rotation_y(0.7) * glam::Quat::from_rotation_x(-0.4),
                Vec3::new(-2.5, 1.0, 0.5),
            ),
        ];
        let bsdf: Arc<dyn Bsdf> = Arc::new(Black);
        let group = Arc::new(ShapeGroup::new(
            members(&Mat4::IDENTITY)
                .into_iter()
                .map(|m| GroupMember {
                    shape: Arc::new(m),
                    bsdf: bsdf.clone(),
                })
                .collect(),
        ));
        let placed: Vec<Placement> = places
            .iter()
            .map(|m| Placement::new(group.clone(), *m).unwrap())
            .collect();
        let two_level = Scene::with_groups(Vec::new(), placed, Vec::new());
        let copies: Vec<ShapeDesc> = places
            .iter()
            .flat_map(members)
            .map(|m| ShapeDesc {
                shape: Arc::new(m),
                bsdf: bsdf.clone(),
                emitter: None,
            })
            .collect();
        let flat = Scene::new(copies, Vec::new());
        let mut s = Sampler::new(3, 1);
        let (mut hits, mut occluded) = (0, 0);
        for _ in 0..20_000 {
            let o = Vec3::new(s.next_1d() * 10.0 - 5.0, s.next_1d() * 6.0 - 3.0, 4.0);
            let target = Vec3::new(s.next_1d() * 8.0 - 4.0, s.next_1d() * 4.0 - 1.5, 0.0);
            let ray = Ray::new(o, (target - o).normalize());
            let (a, b) = (two_level.intersect(&ray), flat.intersect(&ray));
            assert_eq!(a.is_some(), b.is_some(), "{ray:?}");
            let (Some(a), Some(b)) = (a, b) else { continue };
            hits += 1;
            // The copies are numbered place by place, member by member, as the placed
            // members' instance entries are.
            assert_eq!((a.instance, a.prim), (b.instance, b.prim), "{ray:?}");
            assert!((a.t - b.t).abs() <= 1e-4 * b.t, "{} vs {}", a.t, b.t);
            let (sa, sb) = (two_level.interaction(&ray, &a), flat.interaction(&ray, &b));
            assert!((sa.p - sb.p).length() < 1e-4, "{} vs {}", sa.p, sb.p);
            assert!((sa.ng - sb.ng).length() < 1e-4, "{} vs {}", sa.ng, sb.ng);
            // Vertex normals of a group are averaged in its own space, then transformed (as
            // Mitsuba does); copies average them after a non-uniform scale, which angle
            // weighting does not commute with. They agree under the rigid placement.
            if a.instance < 2 {
                assert!((sa.frame.n - sb.frame.n).length() < 1e-4);
            }
            let short = Ray {
                tmax: a.t * 0.999,
                ..ray
            };
            let long = Ray {
                tmax: a.t * 1.001,
                ..ray
            };
            assert!(!two_level.occluded(&short) && two_level.occluded(&long));
            occluded += 1;
        }
        assert!(hits > 5_000 && occluded == hits, "{hits} hits");
    }
}
