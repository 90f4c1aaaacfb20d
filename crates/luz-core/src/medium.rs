//! The participating-medium and phase-function interfaces. Models live in `luz-media`, one file
//! each.
//!
//! Conventions, as for BSDFs (see `bsdf.rs`):
//! - directions are world-space unit vectors; `wi` points towards the previous path vertex (for
//!   a ray with direction `d`, `wi = −d`), `wo` is the sampled direction;
//! - [`PhaseFunction::eval`] returns the phase function value p(wi, wo) (1/sr, it integrates to 1
//!   over `wo`); a phase function is its own sampling density unless its `pdf` says otherwise;
//! - a medium is described by its extinction σt and single-scattering albedo; σs = albedo·σt;
//! - distance sampling is spectral MIS over the RGB channels (Miller et al. 2019, §5, balance
//!   heuristic over channels): the integrator picks one channel per path, free-flight distances
//!   are sampled in that channel, and the path's throughput divides by the average over channels
//!   of the whole path's density. A [`MediumSample`] therefore reports the event's value and its
//!   density for every channel, not a ratio.

use crate::Rgb;
use crate::geometry::Ray;
use glam::{Vec2, Vec3};

/// A sampled phase-function direction.
#[derive(Clone, Copy, Debug)]
pub struct PhaseSample {
    pub wo: Vec3,
    /// p(wi, wo)/pdf(wo): 1 when the phase function is sampled exactly.
    pub weight: f32,
    /// Solid-angle density of `wo`: [`PhaseFunction::pdf`] at `wo`, bit for bit.
    pub pdf: f32,
    /// p(wi, wo): [`PhaseFunction::eval`] at `wo`, bit for bit (so that a caller needing the
    /// value, as a mixture of sampling strategies does, need not evaluate it again).
    pub value: f32,
}

pub trait PhaseFunction: Send + Sync {
    /// p(wi, wo) in 1/sr.
    fn eval(&self, wi: Vec3, wo: Vec3) -> f32;
    /// Solid-angle density of [`PhaseFunction::sample`] producing `wo`.
    fn pdf(&self, wi: Vec3, wo: Vec3) -> f32 {
        self.eval(wi, wo)
    }
    /// ([`PhaseFunction::eval`], [`PhaseFunction::pdf`]) at `wo`, the same bits as the two
    /// calls: a phase function that is its own density computes it once.
    fn eval_pdf(&self, wi: Vec3, wo: Vec3) -> (f32, f32) {
        (self.eval(wi, wo), self.pdf(wi, wo))
    }
    fn sample(&self, wi: Vec3, u: Vec2) -> Option<PhaseSample>;
}

/// The outcome of free-flight sampling along a ray segment.
#[derive(Clone, Copy, Debug)]
pub struct MediumSample {
    /// Distance of the scattering event along the ray; `None` when the segment was crossed.
    pub t: Option<f32>,
    /// The event's value: σs·Tr(t) for a scattering event, Tr(tmax) for a crossing.
    pub value: Rgb,
    /// Per channel, the density (scattering) or probability (crossing) of this event had the
    /// distance been sampled in that channel: σt·Tr(t), or Tr(tmax).
    pub pdf: Rgb,
}

pub trait Medium: Send + Sync {
    fn phase(&self) -> &dyn PhaseFunction;

    /// Whether σt and the albedo are the same everywhere (analytic transmittance and
    /// distance sampling along whole segments).
    fn is_homogeneous(&self) -> bool;

    /// Extinction σt at `p` (1/length).
    fn sigma_t(&self, p: Vec3) -> Rgb;

    /// Scattering coefficient σs = albedo·σt at `p`.
    fn sigma_s(&self, p: Vec3) -> Rgb;

    /// Transmittance exp(−∫σt) along `ray` from its origin to distance `t` (t may be infinite).
    fn transmittance(&self, ray: &Ray, t: f32) -> Rgb;

    /// Samples a scattering distance on (0, tmax) along `ray` in colour channel `channel`
    /// (0..3) with `u`.
    fn sample_distance(&self, ray: &Ray, tmax: f32, channel: usize, u: f32) -> MediumSample;

    /// The scattering event at distance `t` (inside the segment) as [`Medium::sample_distance`]
    /// would report it: σs·Tr(t) and the per-channel densities σt·Tr(t). For MIS with other
    /// distance samplers.
    fn eval_distance(&self, ray: &Ray, t: f32) -> MediumSample;
}

/// The media a shape separates: `interior` on the side opposite its normal, `exterior` on the
/// normal's side (Mitsuba 3's `Shape::target_medium`). Indices into the scene's media.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MediumInterface {
    pub interior: Option<u32>,
    pub exterior: Option<u32>,
}

impl MediumInterface {
    /// Whether crossing the shape changes the medium at all (a shape with neither set keeps
    /// the current one, as in Mitsuba).
    pub fn is_transition(&self) -> bool {
        self.interior.is_some() || self.exterior.is_some()
    }

    /// The medium a ray with direction `d` enters at a surface with geometric normal `ng`.
    pub fn target(&self, ng: Vec3, d: Vec3) -> Option<u32> {
        if d.dot(ng) > 0.0 {
            self.exterior
        } else {
            self.interior
        }
    }
}
