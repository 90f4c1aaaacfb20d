//! The BSDF interface. Models live in `luz-bsdfs`, one file each.
//!
//! Conventions, shared by every model and written down once:
//! - all directions are in the local shading frame (z = shading normal) and point away from the
//!   surface;
//! - `wi` points towards the previous path vertex (the camera side, Mitsuba's `si.wi`, pbrt's
//!   `wo`); `wo` is the other direction, the one a sample produces (towards the light);
//! - [`Bsdf::eval`] returns the BSDF value f(wi, wo) **without** the cosine factor;
//! - [`Bsdf::pdf`] is a density in solid angle over `wo`;
//! - [`BsdfSample::weight`] is f·|cos θo| / pdf (for delta lobes, the lobe's weight);
//! - a model that cannot answer (direction below the surface for a one-sided model, a degenerate
//!   sample) returns zero / `None`, never NaN.

use crate::Rgb;
use glam::{Vec2, Vec3};
use std::ops::BitOr;

/// Which lobes a BSDF has or a sample came from (Mitsuba 3's `BSDFFlags`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct BsdfFlags(pub u32);

impl BsdfFlags {
    pub const NONE: Self = Self(0);
    pub const NULL: Self = Self(1);
    pub const DIFFUSE_REFLECTION: Self = Self(1 << 1);
    pub const DIFFUSE_TRANSMISSION: Self = Self(1 << 2);
    pub const GLOSSY_REFLECTION: Self = Self(1 << 3);
    pub const GLOSSY_TRANSMISSION: Self = Self(1 << 4);
    pub const DELTA_REFLECTION: Self = Self(1 << 5);
    pub const DELTA_TRANSMISSION: Self = Self(1 << 6);
    /// The model responds on both sides of the surface.
    pub const TWO_SIDED: Self = Self(1 << 7);

    pub const REFLECTION: Self =
        Self(Self::DIFFUSE_REFLECTION.0 | Self::GLOSSY_REFLECTION.0 | Self::DELTA_REFLECTION.0);
    pub const TRANSMISSION: Self = Self(
        Self::DIFFUSE_TRANSMISSION.0
            | Self::GLOSSY_TRANSMISSION.0
            | Self::DELTA_TRANSMISSION.0
            | Self::NULL.0,
    );
    pub const DELTA: Self =
        Self(Self::DELTA_REFLECTION.0 | Self::DELTA_TRANSMISSION.0 | Self::NULL.0);
    /// Lobes with a density (everything but delta and null): next-event estimation pays off.
    pub const SMOOTH: Self = Self(
        Self::DIFFUSE_REFLECTION.0
            | Self::DIFFUSE_TRANSMISSION.0
            | Self::GLOSSY_REFLECTION.0
            | Self::GLOSSY_TRANSMISSION.0,
    );

    pub fn intersects(self, other: Self) -> bool {
        self.0 & other.0 != 0
    }
    pub fn has_smooth(self) -> bool {
        self.intersects(Self::SMOOTH)
    }
    pub fn is_delta(self) -> bool {
        self.intersects(Self::DELTA) && !self.has_smooth()
    }
}

impl BitOr for BsdfFlags {
    type Output = Self;
    fn bitor(self, o: Self) -> Self {
        Self(self.0 | o.0)
    }
}

/// Whether a path carries radiance (from the camera) or importance (from a light); refraction
/// scales radiance by 1/η² but not importance (Veach 1997, §5.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TransportMode {
    #[default]
    Radiance,
    Importance,
}

#[derive(Clone, Copy, Debug, Default)]
pub struct BsdfContext {
    pub mode: TransportMode,
}

/// What a model may read about the surface besides the two directions.
#[derive(Clone, Copy, Debug, Default)]
pub struct ShadingPoint {
    pub uv: Vec2,
}

#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    /// Sampled direction, local frame.
    pub wo: Vec3,
    /// f·|cos θo|/pdf; for a delta lobe the lobe's weight.
    pub weight: Rgb,
    /// Solid-angle density of `wo`; for delta lobes the probability of choosing the lobe.
    pub pdf: f32,
    /// Relative index of refraction along the sampled direction (1 for reflection).
    pub eta: f32,
    /// The lobe the sample came from.
    pub lobe: BsdfFlags,
}

/// A sample paired with [`Bsdf::eval_pdf`] at its own direction ([`Bsdf::sample_valued`]).
pub type ValuedSample = (BsdfSample, (Rgb, f32));

pub trait Bsdf: Send + Sync {
    fn flags(&self) -> BsdfFlags;
    /// This BSDF's eight-lane form, if it has one for this instance (e.g. a constant
    /// reflectance, not a texture): a scene whose every BSDF has one renders eight paths at a
    /// time ([`crate::lanes`]). The kernels must give the scalar methods' bits lane by lane.
    fn lanes(&self) -> Option<crate::lanes::LaneBsdf> {
        None
    }
    /// f(wi, wo), no cosine. Zero for delta lobes.
    fn eval(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> Rgb;
    /// Solid-angle pdf of sampling `wo` given `wi`. Zero for delta lobes.
    fn pdf(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> f32;
    /// `(eval, pdf)` in one call, for next-event estimation's MIS weight; models whose two
    /// share work override it (the registry tests check it equals the pair).
    fn eval_pdf(&self, ctx: &BsdfContext, sp: &ShadingPoint, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        (self.eval(ctx, sp, wi, wo), self.pdf(ctx, sp, wi, wo))
    }
    /// Samples `wo`; `u1` picks a lobe, `u2` the direction within it.
    fn sample(
        &self,
        ctx: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> Option<BsdfSample>;

    /// A path vertex's two queries in one call: [`Bsdf::eval_pdf`] at `wo` (next-event
    /// estimation's direction) and [`Bsdf::sample`] with `u1`, `u2`, so that a model sets up
    /// what depends on the point and `wi` alone (texture lookups, lobe probabilities, a
    /// perturbed frame) once. The results are the bits of the two calls (the registry tests
    /// check it); models whose two share work override it.
    fn eval_pdf_sample(
        &self,
        ctx: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        wo: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> ((Rgb, f32), Option<BsdfSample>) {
        (
            self.eval_pdf(ctx, sp, wi, wo),
            self.sample(ctx, sp, wi, u1, u2),
        )
    }

    /// [`Bsdf::sample`] paired with [`Bsdf::eval_pdf`] at the sample's own direction, bit for
    /// bit (not evaluated for a delta lobe: zero). A blend evaluates its chosen model there to
    /// mix the two; a model that evaluated the pair to weight its sample overrides this and
    /// returns that evaluation instead of a second call (the registry tests check the bits).
    fn sample_valued(
        &self,
        ctx: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> Option<ValuedSample> {
        let s = self.sample(ctx, sp, wi, u1, u2)?;
        Some((s, value_at_sample(self, ctx, sp, wi, &s)))
    }

    /// [`Bsdf::eval_pdf_sample`] with its sample paired as in [`Bsdf::sample_valued`].
    fn eval_pdf_sample_valued(
        &self,
        ctx: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        wo: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> ((Rgb, f32), Option<ValuedSample>) {
        let (value, s) = self.eval_pdf_sample(ctx, sp, wi, wo, u1, u2);
        (
            value,
            s.map(|s| (s, value_at_sample(self, ctx, sp, wi, &s))),
        )
    }

    /// The fraction of light that passes straight through without scattering (Mitsuba's
    /// `eval_null_transmission`): 1 for `null`, 1 − α for a `mask`, 0 for ordinary surfaces.
    /// `volpath` lets shadow rays through with this weight, as Mitsuba's `volpath` does.
    fn null_transmission(&self, _sp: &ShadingPoint) -> Rgb {
        if self.flags() == BsdfFlags::NULL {
            Rgb::ONE
        } else {
            Rgb::ZERO
        }
    }
}

/// [`Bsdf::eval_pdf`] at a sample's direction, zero for a delta lobe (the provided
/// [`Bsdf::sample_valued`]'s).
fn value_at_sample<B: Bsdf + ?Sized>(
    bsdf: &B,
    ctx: &BsdfContext,
    sp: &ShadingPoint,
    wi: Vec3,
    s: &BsdfSample,
) -> (Rgb, f32) {
    if s.lobe.is_delta() {
        (Rgb::ZERO, 0.0)
    } else {
        bsdf.eval_pdf(ctx, sp, wi, s.wo)
    }
}

/// Local-frame helpers.
pub mod frame {
    use glam::Vec3;
    pub fn cos_theta(v: Vec3) -> f32 {
        v.z
    }
    /// Both directions strictly in the upper hemisphere.
    pub fn same_upper(a: Vec3, b: Vec3) -> bool {
        a.z > 0.0 && b.z > 0.0
    }
    /// Mirror direction about the normal.
    pub fn reflect(v: Vec3) -> Vec3 {
        Vec3::new(-v.x, -v.y, v.z)
    }
}
