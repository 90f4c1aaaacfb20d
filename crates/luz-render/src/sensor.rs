//! The camera interface and what a `<sensor>` element becomes.

use crate::film::FilmSpec;
use glam::Vec2;
use luz_core::geometry::Ray;
use luz_core::props::{Error, Props, Result};

pub trait Camera: Send + Sync {
    /// The primary ray through the film position `film` (in [0, 1]², over the full film, y down)
    /// and its importance weight.
    fn sample_ray(&self, film: Vec2, u_aperture: Vec2) -> (Ray, f32);

    /// The camera as one of the built-in types, if it is one: the renderer then compiles its
    /// sample loop for that type (the ray inlined, no call per sample).
    fn kind(&self) -> CameraKind<'_> {
        CameraKind::Other
    }

    /// Whether `sample_ray` reads its aperture sample: the renderer only advances the sampler
    /// past the request where it does not ([`luz_core::rng::Sampler::skip_2d`], the same later
    /// samples either way).
    fn reads_aperture(&self) -> bool {
        true
    }
}

/// What [`Camera::kind`] tells the renderer.
pub enum CameraKind<'a> {
    Perspective(&'a crate::sensors::perspective::Perspective),
    ThinLens(&'a crate::sensors::thinlens::ThinLens),
    Orthographic(&'a crate::sensors::orthographic::Orthographic),
    /// Any other camera, called through `dyn Camera`.
    Other,
}

/// Mitsuba's `<sampler>`: how many samples per pixel (after the sampler's own rounding, as
/// Mitsuba's `sample_count()`), the seed, and how the samples are stratified.
#[derive(Clone, Debug)]
pub struct SamplerSpec {
    pub sample_count: u32,
    pub seed: u64,
    pub kind: luz_core::rng::Stratification,
}

impl Default for SamplerSpec {
    fn default() -> Self {
        SamplerSpec {
            sample_count: 4,
            seed: 0,
            kind: luz_core::rng::Stratification::Independent,
        }
    }
}

pub struct SensorDesc {
    pub camera: Box<dyn Camera>,
    pub film: FilmSpec,
    pub sampler: SamplerSpec,
}

/// The `<film>` and `<sampler>` nested in a sensor (Mitsuba's defaults when absent: a 768×576
/// `hdrfilm` with a gaussian filter, an `independent` sampler with 4 samples).
pub fn film_and_sampler(props: &mut Props) -> Result<(FilmSpec, SamplerSpec)> {
    let film = match props.take_other::<FilmSpec>("film")? {
        Some((f, _)) => f,
        // The plugin's own defaults, so that no <film> means the same as <film type="hdrfilm"/>.
        None => crate::films::hdrfilm::create(&mut Props::new(
            "film",
            "hdrfilm",
            props.pos.clone(),
            &props.base_dir,
        ))?,
    };
    let sampler = match props.take_other::<SamplerSpec>("sampler")? {
        Some((s, _)) => s,
        None => SamplerSpec::default(),
    };
    if film.crop_width == 0 || film.crop_height == 0 {
        return Err(Error::at(&props.pos, "the film has zero size"));
    }
    Ok((film, sampler))
}

/// The medium a `<sensor>` sits in (Mitsuba 3: a nested `<medium>` or `<ref>` to one), taken
/// from the sensor's properties before the camera plugin reads the rest. The scene loader hands
/// it to `Scene::set_media`; media-aware integrators start camera rays in it.
pub fn take_medium(
    props: &mut Props,
) -> Result<Option<std::sync::Arc<dyn luz_core::medium::Medium>>> {
    Ok(props
        .take_other::<std::sync::Arc<dyn luz_core::medium::Medium>>("medium")?
        .map(|(m, _)| m))
}
