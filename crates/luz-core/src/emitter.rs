//! The emitter interface. Emitters live in `luz-emitters`, one file each.
//!
//! Directions point from the reference point towards the light. Densities are in solid angle at
//! the reference point; delta emitters report `delta` and a pdf of 1.

use crate::Rgb;
use crate::geometry::Aabb;
use crate::shape::{Parallelogram, Shape, SphereLight};
use crate::texture::RgbParam;
use glam::{Vec2, Vec3};
use std::sync::Arc;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct EmitterFlags(pub u32);

impl EmitterFlags {
    pub const NONE: Self = Self(0);
    /// A point in space (point and spot lights).
    pub const DELTA_POSITION: Self = Self(1);
    /// A single direction (directional lights).
    pub const DELTA_DIRECTION: Self = Self(2);
    /// At infinity: seen by rays that leave the scene (constant, envmap).
    pub const INFINITE: Self = Self(4);
    /// Attached to a shape.
    pub const SURFACE: Self = Self(8);

    pub fn contains(self, o: Self) -> bool {
        self.0 & o.0 == o.0
    }
    pub fn is_delta(self) -> bool {
        self.0 & (Self::DELTA_POSITION.0 | Self::DELTA_DIRECTION.0) != 0
    }
}

/// The point a light is sampled from.
#[derive(Clone, Copy, Debug)]
pub struct RefPoint {
    pub p: Vec3,
    /// Geometric normal there, or zero in a medium.
    pub n: Vec3,
}

/// A sampled direction towards an emitter.
#[derive(Clone, Copy, Debug)]
pub struct EmitterSample {
    /// Unit direction from the reference point to the light.
    pub d: Vec3,
    /// Distance to the light point (infinite for lights at infinity).
    pub dist: f32,
    /// Point on the light and its normal (the normal is zero for point lights).
    pub p: Vec3,
    pub n: Vec3,
    /// Solid-angle density at the reference point (1 for delta lights).
    pub pdf: f32,
    pub delta: bool,
    /// Incident radiance divided by pdf (for delta lights: the incident irradiance factor).
    pub weight: Rgb,
}

/// A light at one point (point and spot lights), for samplers that place points relative to it
/// (equiangular sampling in media).
#[derive(Clone, Copy, Debug)]
pub struct PointSource {
    pub position: Vec3,
    /// `(unit axis, cos θmax)` when the light is zero outside the cone w·axis ≥ cos θmax of
    /// directions w from it (a spot light); `None` when it may shine everywhere.
    pub cone: Option<(Vec3, f32)>,
}

/// Where a ray met an emitter, for [`Emitter::pdf_direction`].
#[derive(Clone, Copy, Debug)]
pub struct EmitterHit {
    pub d: Vec3,
    pub dist: f32,
    pub p: Vec3,
    pub n: Vec3,
}

/// A one-sided diffuse emitter on a shape (Mitsuba's `area`): radiance `radiance(uv)` on the
/// side the shape's normal points to, sampled as the shape samples points seen from the
/// reference point. The emitter's own methods call [`DiffuseSurface::sample_direction`] and
/// [`DiffuseSurface::pdf_direction`]; the scene keeps a copy ([`Emitter::diffuse_surface`]) and
/// calls them itself, so a light sample costs one virtual call (the shape's), not two — and
/// none where the shape is a [`Parallelogram`] sampled by area or a [`SphereLight`].
#[derive(Clone)]
pub struct DiffuseSurface {
    pub shape: Arc<dyn Shape>,
    /// How the shape's samples are made.
    sampler: SurfaceSampler,
    pub radiance: RgbParam,
}

/// The shape's sampling as [`DiffuseSurface`] reaches it.
#[derive(Clone, Copy)]
enum SurfaceSampler {
    /// The shape's [`Shape::parallelogram`].
    Flat(Parallelogram),
    /// The shape's [`Shape::sphere_light`].
    Sphere(SphereLight),
    /// Any other shape, through its virtual methods.
    Shape,
}

impl DiffuseSurface {
    pub fn new(shape: Arc<dyn Shape>, radiance: RgbParam) -> Self {
        let sampler = match (shape.parallelogram(), shape.sphere_light()) {
            (Some(f), _) => SurfaceSampler::Flat(f),
            (None, Some(s)) => SurfaceSampler::Sphere(s),
            (None, None) => SurfaceSampler::Shape,
        };
        DiffuseSurface {
            sampler,
            shape,
            radiance,
        }
    }

    /// The shape's [`Parallelogram`], where its area samples are made here (the lanes'
    /// emitter sampling reads it).
    #[inline(always)]
    pub(crate) fn flat(&self) -> Option<&Parallelogram> {
        match &self.sampler {
            SurfaceSampler::Flat(f) => Some(f),
            _ => None,
        }
    }

    /// [`Emitter::sample_direction`] of this emitter.
    #[inline(always)]
    pub fn sample_direction(&self, r: &RefPoint, u: Vec2) -> Option<EmitterSample> {
        // A parallelogram's area samples and a sphere's samples made here, the same operations
        // as the shape's.
        let s = match &self.sampler {
            SurfaceSampler::Flat(f) if !f.worth_spherical(r.p) => f.sample_area(r.p, u)?,
            SurfaceSampler::Flat(_) => self.shape.sample_direction_near(&r.p, u)?,
            SurfaceSampler::Sphere(s) => s.sample_direction(&r.p, u)?,
            SurfaceSampler::Shape => self.shape.sample_direction(&r.p, u)?,
        };
        if !(s.dist > 0.0) || s.n.dot(s.d) >= 0.0 || !(s.pdf > 0.0) {
            return None;
        }
        let weight = self.radiance.eval(s.uv) / s.pdf;
        Some(EmitterSample {
            d: s.d,
            dist: s.dist,
            p: s.p,
            n: s.n,
            pdf: s.pdf,
            delta: false,
            weight,
        })
    }

    /// [`Emitter::pdf_direction`] of this emitter.
    #[inline(always)]
    pub fn pdf_direction(&self, r: &RefPoint, hit: &EmitterHit) -> f32 {
        if hit.n.dot(hit.d) >= 0.0 {
            return 0.0;
        }
        match &self.sampler {
            SurfaceSampler::Flat(f) if !f.worth_spherical(r.p) => f.pdf_area(r.p, hit.p, hit.n),
            SurfaceSampler::Flat(_) => self.shape.pdf_direction_near(r.p, hit.p, hit.n),
            SurfaceSampler::Sphere(s) => s.pdf_direction(r.p, hit.p, hit.n),
            SurfaceSampler::Shape => self.shape.pdf_direction(r.p, hit.p, hit.n),
        }
    }
}

pub trait Emitter: Send + Sync {
    fn flags(&self) -> EmitterFlags;

    /// Called once for an emitter nested in a `<shape>`. Emitters that cannot live on a shape
    /// keep this default.
    fn attach_shape(&mut self, _shape: Arc<dyn Shape>) -> Result<(), String> {
        Err("this emitter cannot be attached to a shape".into())
    }

    /// Called once with the scene bounds, before rendering (lights at infinity need them).
    fn set_scene_bounds(&mut self, _bounds: Aabb) {}

    fn sample_direction(&self, r: &RefPoint, u: Vec2) -> Option<EmitterSample>;

    /// Solid-angle density at `r` of [`Emitter::sample_direction`] producing `hit`.
    fn pdf_direction(&self, r: &RefPoint, hit: &EmitterHit) -> f32;

    /// The emitter as a [`DiffuseSurface`], when it is one (its `sample_direction` and
    /// `pdf_direction` must then be the surface's); `None` (the default) for all others.
    fn diffuse_surface(&self) -> Option<DiffuseSurface> {
        None
    }

    /// Position (and cone) of a `DELTA_POSITION` emitter; `None` for all others.
    fn point_source(&self) -> Option<PointSource> {
        None
    }

    /// Radiance leaving a point of the emitter's surface (normal `n`, parameter `uv`) along `w`.
    fn eval_surface(&self, _n: Vec3, _uv: Vec2, _w: Vec3) -> Rgb {
        Rgb::ZERO
    }

    /// Radiance arriving along a ray with direction `d` that left the scene.
    fn eval_infinite(&self, _d: Vec3) -> Rgb {
        Rgb::ZERO
    }

    /// For a light at infinity whose radiance and density are the same for every direction and
    /// reference point (a `constant` environment): `(eval_infinite, pdf_direction)`, so that the
    /// scene can answer escaped rays with the two numbers instead of calls. `None` (the default)
    /// for every other emitter.
    fn uniform_infinite(&self) -> Option<(Rgb, f32)> {
        None
    }

    /// [`Emitter::eval_infinite`] and [`Emitter::pdf_direction`] of the same escaped direction
    /// `d` seen from `r`, in one call (a map that locates `d` once overrides it).
    fn eval_infinite_pdf(&self, r: &RefPoint, d: Vec3) -> (Rgb, f32) {
        let hit = EmitterHit {
            d,
            dist: f32::INFINITY,
            p: r.p,
            n: Vec3::ZERO,
        };
        (self.eval_infinite(d), self.pdf_direction(r, &hit))
    }

    /// Estimated emitted power (luminance of the RGB flux, W), for choosing emitters in
    /// proportion to it; called after `attach_shape` and `set_scene_bounds`. Lights at
    /// infinity report the flux they send into the scene's bounding sphere. `None` (the
    /// default) makes the scene fall back to uniform selection among all its emitters.
    fn power(&self) -> Option<f32> {
        None
    }
}
