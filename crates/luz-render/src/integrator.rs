//! The integrator interface.

use glam::Vec3;
use luz_core::Rgb;
use luz_core::emitter::RefPoint;
use luz_core::geometry::Ray;
use luz_core::rng::Sampler;
use luz_core::sampling::power_heuristic;
use luz_core::scene::Scene;
use std::sync::atomic::{AtomicBool, Ordering};

/// Per-thread counters an integrator updates, and the renderer's stop flag.
#[derive(Clone, Copy, Debug, Default)]
pub struct Counters<'a> {
    /// Rays traced (closest-hit and shadow).
    pub rays: u64,
    /// Raised when the render must stop (Ctrl-C, SIGTERM, the time budget). An integrator whose
    /// sample can take long (many light samples per hit, paths without a depth limit) checks it
    /// in its loops and returns at once; the renderer then discards the whole pass, so what it
    /// returns after the flag is up is never used.
    pub stop: Option<&'a AtomicBool>,
}

impl Counters<'_> {
    /// Whether the render is stopping (see [`Counters::stop`]).
    #[inline]
    pub fn stopped(&self) -> bool {
        self.stop.is_some_and(|s| s.load(Ordering::Relaxed))
    }
}

pub trait Integrator: Send + Sync {
    /// Radiance arriving along `ray` at the camera, and the alpha (1 if the ray found anything).
    fn li(
        &self,
        scene: &Scene,
        ray: Ray,
        sampler: &mut Sampler,
        counters: &mut Counters<'_>,
    ) -> (Rgb, f32);

    /// The integrator as one of the built-in types, if it is one: the renderer then compiles its
    /// sample loop for that type (the estimator inlined, no call per sample).
    fn kind(&self) -> IntegratorKind<'_> {
        IntegratorKind::Other
    }
}

/// What [`Integrator::kind`] tells the renderer.
pub enum IntegratorKind<'a> {
    Path(&'a crate::integrators::path::PathIntegrator),
    Volpath(&'a crate::integrators::volpath::VolpathIntegrator),
    /// Any other integrator, called through `dyn Integrator`.
    Other,
}

/// The previous scattering event of a path, for weighting emission found by BSDF (or phase)
/// sampling. Before the first event it stands for the camera, a delta event (no MIS weight).
pub(crate) struct Prev {
    pub r: RefPoint,
    pub pdf: f32,
    pub delta: bool,
}

impl Prev {
    /// The camera, before the first event.
    pub fn camera() -> Prev {
        Prev {
            r: RefPoint {
                p: Vec3::ZERO,
                n: Vec3::ZERO,
            },
            pdf: 0.0,
            delta: true,
        }
    }

    /// What a ray leaving this event in direction `d` and escaping the scene sees: the
    /// environment's radiance and its MIS weight against the event's sample (power heuristic;
    /// 1 after the camera or a delta lobe). Returned apart, for the caller's product order.
    #[inline(always)]
    pub fn environment(&self, scene: &Scene, d: Vec3) -> (Rgb, f32) {
        if !self.delta {
            let (le, pdf_em) = scene.environment(&self.r, d);
            (le, power_heuristic(self.pdf, pdf_em))
        } else {
            (scene.environment_radiance(d), 1.0)
        }
    }
}

/// The longest path any `max_depth` allows (−1 included): 2²⁰ segments. Russian roulette ends
/// real paths far sooner (past `rr_depth` a lossless bounce survives with probability 0.95);
/// only a closed scene with roulette pushed out of reach (`rr_depth` 2·10⁹) gets here, whose
/// paths would otherwise bounce for ever, so that one sample never ended. Throughput lost at
/// 2²⁰ bounces is ρ^(2²⁰): e^−10 of it for an albedo of 0.99999.
pub const MAX_PATH_SEGMENTS: u32 = 1 << 20;

/// Mitsuba's depth parameters: `max_depth` −1 is unbounded (up to [`MAX_PATH_SEGMENTS`]);
/// `rr_depth` is the depth from which Russian roulette runs.
pub fn read_depths(
    props: &mut luz_core::props::Props,
) -> luz_core::props::Result<(Option<u32>, u32)> {
    let max_depth = props.int("max_depth", -1)?;
    let max_depth = match max_depth {
        -1 => Some(MAX_PATH_SEGMENTS),
        d if d >= 0 && d <= u32::MAX as i64 => Some((d as u32).min(MAX_PATH_SEGMENTS)),
        d => {
            return Err(props.error(
                "max_depth",
                format!("must be -1 (unbounded) or non-negative, got {d}"),
            ));
        }
    };
    let rr = props.int("rr_depth", 5)?;
    if rr < 1 || rr > u32::MAX as i64 {
        return Err(props.error("rr_depth", format!("must be at least 1, got {rr}")));
    }
    Ok((max_depth, rr as u32))
}
