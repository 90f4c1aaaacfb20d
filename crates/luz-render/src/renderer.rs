//! The tile renderer: passes of a few samples per pixel over 32×32 tiles, in parallel.
//!
//! Determinism: sample k of pixel (x, y) is a function of (seed, pixel, k) alone — the PCG32
//! stream (seed, pixel, k) for `independent`, a hash of (seed, pixel, k, dimension) for the
//! stratified samplers — and each pass's tile blocks are added to the film in tile order
//! whichever worker rendered them and when, so the image depends on the scene, spp and seed
//! alone, never on the thread count.
//!
//! Stopping (Ctrl-C, SIGTERM, the time budget) takes effect within a sample, whatever a pass
//! costs: a watcher thread turns `Settings::cancel` and the clock into one stop flag, which each
//! tile checks after every sample and the integrators check in their loops. The pass a stop cuts
//! short is discarded: the film holds whole passes only, so every pixel holds the same sample
//! indices (`Output::rendered`), the image is the unbiased estimate of those samples and a part
//! file's header says exactly what it holds. Keeping the finished tiles of the cut pass would
//! give pixels different sample counts, which neither the `luz:spp` header nor a part's sample
//! ranges can state. The cost is at most one pass (`PASS_SPP` samples per pixel) of work.
//!
//! Stratified samplers (`stratified`, `multijitter`, `orthogonal`, `ldsampler`, and luz's own
//! `sobol`, which does not round its count): a pixel's
//! samples form sets of N, each stratified on its own (`luz_core::rng::Pattern`); sample k is
//! element k mod N of set k / N. N is the sampler's own rounding (as Mitsuba's
//! `set_sample_count`) of the spp the render plans: `Settings::spp`, which is the scene's
//! `sample_count` unless `--spp` overrides it (Mitsuba's `render(spp=…)` re-rounds the same
//! way), or, for an unbounded render (`spp == u32::MAX`, a `--time` budget), the scene's
//! `sample_count`. So:
//! - the scene's spp or an `--spp` override: one set over exactly that count when it is already
//!   of the sampler's form (a square for `stratified`, …); otherwise the set is the rounded-up
//!   count and the render takes its first spp samples (luz renders the spp it is asked for;
//!   Mitsuba would render the rounded count);
//! - a `--time` budget: sets of the scene's count, as many as time allows, the last one a
//!   prefix of whole passes when the budget ends inside it;
//! - an interruption (Ctrl-C, a budget ending mid-set): the passes rendered so far.
//!
//! The samples a render takes are a range of the global indices of a declared total
//! (`Settings::samples`; the ordinary render is 0..spp of spp), or, for a part of an unbounded
//! farm render, interleaved whole sets (see [`crate::samples`]). The sets are built over the
//! declared total whatever the range, so parts that cover 0..total sum to the single render;
//! `Output::rendered` says which indices the film holds.
//!
//! A prefix of a set is still unbiased: which strata it holds is random (the permutations are
//! seeded per pixel and set), so every sample is uniformly distributed; it is only less evenly
//! spread than the whole set. The `independent` sampler is unchanged: one PCG32 stream per
//! sample, no set.

use crate::film::{Accumulator, AnySplat, Block, BoxSplat, FilmSpec, Radius2Splat, Rfilter, Splat};
use crate::image_io::Image;
use crate::integrator::{Counters, Integrator, IntegratorKind};
use crate::lanes::LaneScene;
use crate::samples::{Ranges, Samples};
use crate::sensor::{Camera, CameraKind, SamplerSpec};
use glam::Vec2;
use luz_core::rng::{Pattern, Sampler};
use luz_core::scene::Scene;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

pub const TILE: u32 = 32;
/// Samples per pixel in one pass: small enough that an interruption loses little.
pub const PASS_SPP: u32 = 4;

pub struct Settings<'a> {
    /// Which of the global sample indices to render: `Samples::first(spp)` for the ordinary
    /// render, `Samples::unbounded()` for a time budget, a range or part for a farm.
    pub samples: Samples,
    /// The seed of all streams (the scene's `<sampler>` seed unless overridden; wins over
    /// `sampler.seed`).
    pub seed: u64,
    /// The scene's `<sampler>`: its kind (how samples are stratified) and, for unbounded
    /// renders, the set size.
    pub sampler: &'a SamplerSpec,
    /// The wall-time budget: the render stops when it ends, within a pass (see [`render`]).
    pub time_limit: Option<Duration>,
    pub cancel: Option<&'a AtomicBool>,
    /// Called from worker threads with the number of samples finished so far.
    pub progress: Option<&'a (dyn Fn(u64) + Sync)>,
    /// Trace eight paths at a time where the scene has lane forms throughout
    /// ([`crate::lanes`]): the same image, bit for bit, either way. [`lanes_default`] is what
    /// the CLI passes.
    pub lanes: bool,
}

/// Lanes on unless the environment sets `LUZ_LANES=off` (for comparisons: the image is the
/// same).
pub fn lanes_default() -> bool {
    std::env::var_os("LUZ_LANES").is_none_or(|v| v != "off")
}

/// A non-finite sample, with where it happened so it can be replayed.
#[derive(Clone, Copy, Debug)]
pub struct BadSample {
    pub x: u32,
    pub y: u32,
    pub sample: u32,
}

#[derive(Clone, Debug, Default)]
pub struct Stats {
    pub samples: u64,
    pub rays: u64,
    pub nonfinite: u64,
    pub first_nonfinite: Vec<BadSample>,
    pub wall: Duration,
}

/// Why a render ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// Every sample asked for was rendered.
    Done,
    /// The time budget ended (not an interruption: what a budget render is for).
    Budget,
    /// `Settings::cancel` was raised (Ctrl-C, SIGTERM).
    Cancelled,
}

/// The pass a stop cut short: discarded, so that every pixel holds the same samples.
#[derive(Clone, Debug, PartialEq)]
pub struct Discarded {
    /// Its sample indices.
    pub samples: std::ops::Range<u32>,
    /// Tiles it had finished, of how many.
    pub tiles_done: usize,
    pub tiles: usize,
    /// Its time until the stop.
    pub seconds: f64,
}

pub struct Output {
    /// RGBA, the crop window.
    pub image: Image,
    /// The film's sums (Σw·RGBA, Σw) that `image` normalizes: what a part file stores.
    pub film: Accumulator,
    /// Samples per pixel actually rendered.
    pub spp: u32,
    /// Their indices.
    pub rendered: Ranges,
    pub stats: Stats,
    /// Stopped by `Settings::cancel` (`stopped == Stop::Cancelled`).
    pub interrupted: bool,
    pub stopped: Stop,
    /// The pass a stop cut short, if one did.
    pub discarded: Option<Discarded>,
}

pub(crate) struct Tile {
    pub x0: u32,
    pub y0: u32,
    pub w: u32,
    pub h: u32,
}

/// Renders the tiles `order` lists, each worker of the thread pool taking the next one when it
/// is free (list scheduling: a tile is never queued behind a slow one while a thread idles, as
/// a static split of the list would let it be). Returns the results by tile index, `None` where
/// a stop left a tile unrendered, and each tile's seconds.
fn run_tiles<T: Send>(
    order: &[usize],
    render: &(dyn Fn(usize) -> Option<T> + Sync),
) -> (Vec<Option<T>>, Vec<f64>) {
    let next = AtomicUsize::new(0);
    let per_worker: Vec<Vec<(usize, Option<T>, f64)>> = (0..rayon::current_num_threads())
        .into_par_iter()
        .map(|_| {
            let mut mine = Vec::new();
            while let Some(&i) = order.get(next.fetch_add(1, Ordering::Relaxed)) {
                let t0 = Instant::now();
                let r = render(i);
                mine.push((i, r, t0.elapsed().as_secs_f64()));
            }
            mine
        })
        .collect();
    let mut results: Vec<Option<T>> = (0..order.len()).map(|_| None).collect();
    let mut seconds = vec![0.0; order.len()];
    for (i, r, t) in per_worker.into_iter().flatten() {
        results[i] = r;
        seconds[i] = t;
    }
    (results, seconds)
}

fn tiles(film: &FilmSpec, border: u32) -> Vec<Tile> {
    let (x_lo, y_lo) = (
        film.crop_x.saturating_sub(border),
        film.crop_y.saturating_sub(border),
    );
    let x_hi = (film.crop_x + film.crop_width + border).min(film.width);
    let y_hi = (film.crop_y + film.crop_height + border).min(film.height);
    let mut out = Vec::new();
    for y0 in (y_lo..y_hi).step_by(TILE as usize) {
        for x0 in (x_lo..x_hi).step_by(TILE as usize) {
            out.push(Tile {
                x0,
                y0,
                w: TILE.min(x_hi - x0),
                h: TILE.min(y_hi - y0),
            });
        }
    }
    out
}

/// Stream id of sample `k` of pixel `(x, y)` of a `width`-wide film.
fn stream(x: u32, y: u32, width: u32, k: u32) -> u64 {
    ((y as u64 * width as u64 + x as u64) << 32) | k as u64
}

/// What a tile's render needs besides its camera and splat.
pub(crate) struct TileJob<'a> {
    pub scene: &'a Scene,
    pub integrator: &'a dyn Integrator,
    /// The scene's lane form for a `path` integrator, where it has one and lanes are on.
    pub lanes: Option<&'a LaneScene>,
    pub film: &'a FilmSpec,
    pub tile: &'a Tile,
    pub samples: std::ops::Range<u32>,
    pub seed: u64,
    pub pattern: Option<&'a Pattern>,
    pub stop: &'a AtomicBool,
}

/// Renders samples `samples` of every pixel of `tile`: its block and what it counted, or `None`
/// if `stop` was raised meanwhile (the integrators return early then, so none of the tile's
/// samples may be used).
///
/// The sample loop is compiled for the integrator (`path`'s and `volpath`'s estimators
/// inlined: no call per sample), the camera (a built-in camera's ray inlined) and the filter's splat ([`Splat`]): no
/// dispatch on any of them per sample. A camera that does not read its aperture sample has the
/// sampler skip the request rather than make it.
fn render_tile(camera: &dyn Camera, job: &TileJob) -> Option<(Block, Stats)> {
    let border = job.film.filter.radius().ceil() as i32;
    let block = Block::new(
        job.tile.x0 as i32 - border,
        job.tile.y0 as i32 - border,
        job.tile.w + 2 * border as u32,
        job.tile.h + 2 * border as u32,
    );
    match job.integrator.kind() {
        IntegratorKind::Path(i) => match job.lanes {
            Some(ls) => render_tile_camera(camera, &crate::lanes::Lanes(i, ls), job, block),
            None => render_tile_camera(camera, &OnePath(i), job, block),
        },
        IntegratorKind::Volpath(i) => render_tile_camera(camera, &OnePath(i), job, block),
        IntegratorKind::Other => render_tile_camera(camera, &OnePath(job.integrator), job, block),
    }
}

/// A tile's sample loop, compiled for a camera type and a splat: an integrator's one-path loop
/// ([`OnePath`]) or `path`'s eight-lane loop (`lanes::Lanes`).
pub(crate) trait SampleLoop {
    fn run<C: Camera + ?Sized, S: Splat>(
        &self,
        camera: &C,
        splat: S,
        job: &TileJob,
        block: Block,
    ) -> Option<(Block, Stats)>;

    /// The loop for a camera that is none of the built-in types (called per sample).
    fn run_any_camera(
        &self,
        camera: &dyn Camera,
        job: &TileJob,
        block: Block,
    ) -> Option<(Block, Stats)>;
}

/// [`render_samples`] for integrator type `I`.
struct OnePath<'a, I: ?Sized>(&'a I);

impl<I: Integrator + ?Sized> SampleLoop for OnePath<'_, I> {
    #[inline(always)]
    fn run<C: Camera + ?Sized, S: Splat>(
        &self,
        camera: &C,
        splat: S,
        job: &TileJob,
        block: Block,
    ) -> Option<(Block, Stats)> {
        render_samples(camera, self.0, splat, job, block)
    }

    #[inline(always)]
    fn run_any_camera(
        &self,
        camera: &dyn Camera,
        job: &TileJob,
        block: Block,
    ) -> Option<(Block, Stats)> {
        // Any other camera with any integrator: one loop, both called per sample.
        render_tile_for(camera, &OnePath(job.integrator), job, block)
    }
}

/// [`render_tile`] for sample loop `L`: picks the camera.
#[inline(always)]
fn render_tile_camera<L: SampleLoop>(
    camera: &dyn Camera,
    sample_loop: &L,
    job: &TileJob,
    block: Block,
) -> Option<(Block, Stats)> {
    match camera.kind() {
        CameraKind::Perspective(c) => render_tile_for(c, sample_loop, job, block),
        CameraKind::ThinLens(c) => render_tile_for(c, sample_loop, job, block),
        CameraKind::Orthographic(c) => render_tile_for(c, sample_loop, job, block),
        CameraKind::Other => sample_loop.run_any_camera(camera, job, block),
    }
}

/// [`render_tile`] for camera type `C` and sample loop `L`: picks the splat.
#[inline(always)]
pub(crate) fn render_tile_for<C: Camera + ?Sized, L: SampleLoop>(
    camera: &C,
    sample_loop: &L,
    job: &TileJob,
    block: Block,
) -> Option<(Block, Stats)> {
    let f = job.film.filter;
    if let Rfilter::Box { radius } = f
        && let Some(splat) = BoxSplat::new(radius, &block)
    {
        return sample_loop.run(camera, splat, job, block);
    }
    match Radius2Splat::new(f, &block) {
        Some(splat) => sample_loop.run(camera, splat, job, block),
        None => sample_loop.run(camera, AnySplat(f), job, block),
    }
}

/// What every sample of a tile's loop shares: the film's width and size, and whether the camera
/// reads its aperture sample (read once per tile).
pub(crate) struct FilmFrame {
    pub width: u32,
    pub full: Vec2,
    pub aperture: bool,
}

impl FilmFrame {
    #[inline(always)]
    pub fn new<C: Camera + ?Sized>(camera: &C, film: &FilmSpec) -> Self {
        FilmFrame {
            width: film.width,
            full: Vec2::new(film.width as f32, film.height as f32),
            aperture: camera.reads_aperture(),
        }
    }
}

/// A sample's sampler, film position and camera ray: what the sample loops start a sample with.
pub(crate) struct SampleStart {
    pub sampler: Sampler,
    pub pos: Vec2,
    pub ray: luz_core::geometry::Ray,
    pub w: f32,
}

/// Sample `k` of pixel (x, y): its sampler, its film position and its camera ray, the
/// camera's requests made (both 2D requests in one call where the camera reads its aperture
/// sample; the aperture's skipped otherwise).
#[inline(always)]
pub(crate) fn start_sample<C: Camera + ?Sized>(
    camera: &C,
    job: &TileJob,
    film: &FilmFrame,
    x: u32,
    y: u32,
    k: u32,
) -> SampleStart {
    let id = stream(x, y, film.width, k);
    let mut sampler = match job.pattern {
        None => Sampler::new(job.seed, id),
        Some(p) => Sampler::in_pattern(job.seed, id, p, id >> 32, k),
    };
    let pixel = Vec2::new(x as f32, y as f32);
    let (pos, u_ap) = if film.aperture {
        let (u_film, u_ap) = sampler.next_2d_2d();
        (pixel + u_film, u_ap)
    } else {
        let pos = pixel + sampler.next_2d();
        sampler.skip_2d();
        (pos, Vec2::ZERO)
    };
    let (ray, w) = camera.sample_ray(pos / film.full, u_ap);
    SampleStart {
        sampler,
        pos,
        ray,
        w,
    }
}

/// Splats a finished sample's radiance `l` (camera weight `w`) and alpha at `pos`, or counts it
/// as non-finite.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn finish_sample<S: Splat>(
    splat: &S,
    block: &mut Block,
    stats: &mut Stats,
    x: u32,
    y: u32,
    k: u32,
    pos: Vec2,
    l: luz_core::Rgb,
    w: f32,
    alpha: f32,
) {
    let l = l * w;
    if !luz_core::simd_math::all_finite(l) {
        stats.nonfinite += 1;
        if stats.first_nonfinite.len() < MAX_BAD {
            stats.first_nonfinite.push(BadSample { x, y, sample: k });
        }
        return;
    }
    splat.put(block, pos, [l.x, l.y, l.z, alpha]);
}

/// The sample loop of [`render_tile`], into `block`.
fn render_samples<C: Camera + ?Sized, I: Integrator + ?Sized, S: Splat>(
    camera: &C,
    integrator: &I,
    splat: S,
    job: &TileJob,
    mut block: Block,
) -> Option<(Block, Stats)> {
    let TileJob {
        scene,
        film,
        tile,
        seed,
        pattern,
        stop,
        ..
    } = *job;
    let samples = job.samples.clone();
    let full = Vec2::new(film.width as f32, film.height as f32);
    let mut counters = Counters {
        rays: 0,
        stop: Some(stop),
    };
    let mut stats = Stats::default();
    let aperture = camera.reads_aperture();
    for y in tile.y0..tile.y0 + tile.h {
        for x in tile.x0..tile.x0 + tile.w {
            for k in samples.clone() {
                let id = stream(x, y, film.width, k);
                let mut sampler = match pattern {
                    None => Sampler::new(seed, id),
                    Some(p) => Sampler::in_pattern(seed, id, p, id >> 32, k),
                };
                let pixel = Vec2::new(x as f32, y as f32);
                let (pos, u_ap) = if aperture {
                    // Both 2D requests in one call (a stream's four numbers in one vector).
                    let (u_film, u_ap) = sampler.next_2d_2d();
                    (pixel + u_film, u_ap)
                } else {
                    let pos = pixel + sampler.next_2d();
                    sampler.skip_2d();
                    (pos, Vec2::ZERO)
                };
                let (ray, w) = camera.sample_ray(pos / full, u_ap);
                let (l, alpha) = integrator.li(scene, ray, &mut sampler, &mut counters);
                // After the integrator: if it saw the flag, this load sees it too (the flag is
                // only ever raised), so a sample it cut short is never splatted.
                if stop.load(Ordering::Relaxed) {
                    return None;
                }
                let l = l * w;
                if !luz_core::simd_math::all_finite(l) {
                    stats.nonfinite += 1;
                    if stats.first_nonfinite.len() < MAX_BAD {
                        stats.first_nonfinite.push(BadSample { x, y, sample: k });
                    }
                    continue;
                }
                splat.put(&mut block, pos, [l.x, l.y, l.z, alpha]);
            }
        }
    }
    stats.rays = counters.rays;
    stats.samples = (tile.w * tile.h) as u64 * samples.len() as u64;
    Some((block, stats))
}

/// How many non-finite samples [`Stats::first_nonfinite`] lists.
const MAX_BAD: usize = 8;

impl Stats {
    /// Adds the counts of a tile of a kept pass.
    fn absorb(&mut self, t: Stats) {
        self.samples += t.samples;
        self.rays += t.rays;
        self.nonfinite += t.nonfinite;
        let room = MAX_BAD.saturating_sub(self.first_nonfinite.len());
        self.first_nonfinite
            .extend(t.first_nonfinite.into_iter().take(room));
    }
}

/// How often the stop watcher looks at `Settings::cancel` and the clock.
const POLL: Duration = Duration::from_millis(10);

/// Raises `stop` once `settings.cancel` is raised or the time budget has run out, looking every
/// [`POLL`], until `finished`. One flag for both lets the tiles and integrators check a single
/// atomic, never the clock.
fn watch(settings: &Settings, start: Instant, stop: &AtomicBool, finished: &AtomicBool) {
    while !finished.load(Ordering::Acquire) {
        let cancelled = settings.cancel.is_some_and(|c| c.load(Ordering::Relaxed));
        let left = settings
            .time_limit
            .map(|t| t.saturating_sub(start.elapsed()));
        if cancelled || left.is_some_and(|l| l.is_zero()) {
            stop.store(true, Ordering::Relaxed);
            return;
        }
        std::thread::park_timeout(left.map_or(POLL, |l| l.min(POLL)));
    }
}

/// Renders `settings.samples` of every pixel, in passes of [`PASS_SPP`], until they are done,
/// `settings.cancel` is raised or the time budget ends. A stop takes effect within a sample
/// (each tile checks after every sample, the integrators in their loops), i.e. within a few
/// milliseconds of the flag whatever the pass costs; the pass it cuts short is discarded whole
/// ([`Output::discarded`] says how far it got), so the film holds whole passes only: every pixel
/// has the same samples, those [`Output::rendered`] lists, and the image and a part file's
/// header say exactly what they hold.
pub fn render(
    scene: &Scene,
    camera: &dyn Camera,
    integrator: &dyn Integrator,
    film: &FilmSpec,
    settings: &Settings,
) -> Output {
    let start = Instant::now();
    let stop = AtomicBool::new(false);
    let finished = AtomicBool::new(false);
    std::thread::scope(|s| {
        // Without a watcher (none needed, or the OS refused a thread) the passes still check
        // the flag and the clock between them.
        let watcher = (settings.cancel.is_some() || settings.time_limit.is_some())
            .then(|| {
                std::thread::Builder::new()
                    .name("luz-stop-watch".into())
                    .spawn_scoped(s, || watch(settings, start, &stop, &finished))
                    .ok()
            })
            .flatten();
        // Ends the watcher however render_passes returns (a panic too: the scope joins it).
        let _done = Finished {
            flag: &finished,
            watcher: watcher.as_ref().map(|w| w.thread().clone()),
        };
        render_passes(scene, camera, integrator, film, settings, start, &stop)
    })
}

/// Tells the stop watcher the render is over, when dropped.
struct Finished<'a> {
    flag: &'a AtomicBool,
    watcher: Option<std::thread::Thread>,
}

impl Drop for Finished<'_> {
    fn drop(&mut self) {
        self.flag.store(true, Ordering::Release);
        if let Some(t) = &self.watcher {
            t.unpark();
        }
    }
}

fn render_passes(
    scene: &Scene,
    camera: &dyn Camera,
    integrator: &dyn Integrator,
    film: &FilmSpec,
    settings: &Settings,
    start: Instant,
    stop: &AtomicBool,
) -> Output {
    let border = if film.sample_border {
        film.filter.radius().ceil() as u32
    } else {
        0
    };
    let tiles = tiles(film, border);
    let mut acc = Accumulator::new(film);
    let mut stats = Stats::default();
    let done = AtomicU64::new(0);
    let px_per_tile: Vec<u64> = tiles.iter().map(|t| (t.w * t.h) as u64).collect();
    // The set size of stratified samplers (see the module documentation).
    let planned = settings
        .samples
        .total
        .unwrap_or(settings.sampler.sample_count);
    let pattern = Pattern::new(settings.sampler.kind, planned);
    let set = pattern.map_or(settings.sampler.sample_count, |p| p.count());
    // Passes of PASS_SPP over each range of indices (a range, or the sets of a part).
    let passes = settings.samples.chunks(set).flat_map(|c| {
        (c.start..c.end)
            .step_by(PASS_SPP as usize)
            .map(move |k| k..k.saturating_add(PASS_SPP).min(c.end))
    });
    let mut spp_done = 0;
    let mut rendered = Ranges::new();
    let mut discarded = None;
    let over_budget = || settings.time_limit.is_some_and(|t| start.elapsed() >= t);
    let cancelled = || settings.cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    let mut complete = true;
    // The scene's lane form, where `path` renders it and it has one.
    let lane_scene = settings
        .lanes
        .then(|| LaneScene::of(scene, integrator))
        .flatten();
    // The order the workers take tiles in (results are added in tile order whatever it is).
    let mut order: Vec<usize> = (0..tiles.len()).collect();
    for range in passes {
        if stop.load(Ordering::Relaxed) || over_budget() || cancelled() {
            complete = false;
            break;
        }
        let n = range.end - range.start;
        let pass_start = Instant::now();
        let tiles_done = AtomicUsize::new(0);
        let render_one = |i: usize| -> Option<(Block, Stats)> {
            if stop.load(Ordering::Relaxed) {
                return None;
            }
            let job = TileJob {
                scene,
                integrator,
                lanes: lane_scene.as_ref(),
                film,
                tile: &tiles[i],
                samples: range.clone(),
                seed: settings.seed,
                pattern: pattern.as_ref(),
                stop,
            };
            let r = render_tile(camera, &job)?;
            tiles_done.fetch_add(1, Ordering::Relaxed);
            let total = done.fetch_add(px_per_tile[i] * n as u64, Ordering::Relaxed)
                + px_per_tile[i] * n as u64;
            if let Some(p) = settings.progress {
                p(total);
            }
            Some(r)
        };
        let (results, seconds) = run_tiles(&order, &render_one);
        // The next pass starts with the tiles this one found slowest (longest processing time
        // first: the pass's last tile is then a cheap one, and no thread waits long at its end).
        order.sort_by(|&a, &b| seconds[b].total_cmp(&seconds[a]).then(a.cmp(&b)));
        if results.iter().any(Option::is_none) {
            discarded = Some(Discarded {
                samples: range,
                tiles_done: tiles_done.into_inner(),
                tiles: tiles.len(),
                seconds: pass_start.elapsed().as_secs_f64(),
            });
            complete = false;
            break;
        }
        // In tile order: the same sums whatever the thread count.
        for (b, t) in results.into_iter().flatten() {
            acc.add(&b);
            stats.absorb(t);
        }
        rendered.add(range);
        spp_done += n;
    }
    let stopped = match (complete, cancelled()) {
        (true, _) => Stop::Done,
        (false, true) => Stop::Cancelled,
        (false, false) => Stop::Budget,
    };
    stats.wall = start.elapsed();
    Output {
        image: acc.develop(),
        film: acc,
        spp: spp_done,
        rendered,
        stats,
        interrupted: stopped == Stop::Cancelled,
        stopped,
        discarded,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_tiles_returns_every_result_by_tile_index_whatever_the_order() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let order = [4, 0, 3, 1, 2];
        let (results, seconds) = pool.install(|| run_tiles(&order, &|i| Some(i * 10)));
        assert_eq!(
            results,
            vec![Some(0), Some(10), Some(20), Some(30), Some(40)]
        );
        assert_eq!(seconds.len(), 5);
        assert!(seconds.iter().all(|&s| s >= 0.0));
        // A tile the renderer gives up on (a stop) stays `None`; the others are still there.
        let (results, _) = pool.install(|| run_tiles(&order, &|i| (i != 3).then_some(i)));
        assert_eq!(results, vec![Some(0), Some(1), Some(2), None, Some(4)]);
    }

    #[test]
    fn run_tiles_renders_each_tile_once() {
        let calls: Vec<AtomicUsize> = (0..64).map(|_| AtomicUsize::new(0)).collect();
        let order: Vec<usize> = (0..64).rev().collect();
        run_tiles(&order, &|i| {
            calls[i].fetch_add(1, Ordering::Relaxed);
            Some(())
        });
        assert!(calls.iter().all(|c| c.load(Ordering::Relaxed) == 1));
    }
}
