//! The tile renderer: passes of a few samples per pixel over 32×32 tiles, in parallel.
//!
//! Determinism: sample k of pixel (x, y) always draws from the PCG32 stream (seed, pixel, k), and
//! each pass's tile blocks are added to the film in tile order, so the image depends on the
//! scene, spp and seed alone, never on the thread count. Interruption (Ctrl-C, a time budget)
//! takes effect between passes: the film holds whole passes only, and `spp` says how many.
//!
//! Stratified samplers (`stratified`, `multijitter`, `orthogonal`, `ldsampler`): a pixel's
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
//! - a `--time` budget: sets of the scene's count, as many as time allows;
//! - an interruption (Ctrl-C, a budget ending mid-set): the samples rendered so far.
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

use crate::film::{Accumulator, Block, FilmSpec};
use crate::image_io::Image;
use crate::integrator::{Counters, Integrator};
use crate::samples::{Order, Ranges, Samples};
use crate::sensor::Camera;
use crate::sensor::SamplerSpec;
use glam::Vec2;
use luz_core::rng::{Pattern, Sampler};
use luz_core::scene::Scene;
use rayon::prelude::*;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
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
    /// Stop starting new passes after this wall time.
    pub time_limit: Option<Duration>,
    pub cancel: Option<&'a AtomicBool>,
    /// Called from worker threads with the number of samples finished so far.
    pub progress: Option<&'a (dyn Fn(u64) + Sync)>,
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
    pub interrupted: bool,
}

struct Tile {
    x0: u32,
    y0: u32,
    w: u32,
    h: u32,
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

#[allow(clippy::too_many_arguments)]
fn render_tile(
    scene: &Scene,
    camera: &dyn Camera,
    integrator: &dyn Integrator,
    film: &FilmSpec,
    tile: &Tile,
    samples: std::ops::Range<u32>,
    seed: u64,
    pattern: Option<&Pattern>,
    stats: &Mutex<Stats>,
) -> Block {
    let border = film.filter.radius().ceil() as i32;
    let mut block = Block::new(
        tile.x0 as i32 - border,
        tile.y0 as i32 - border,
        tile.w + 2 * border as u32,
        tile.h + 2 * border as u32,
    );
    let full = Vec2::new(film.width as f32, film.height as f32);
    let mut counters = Counters::default();
    let mut bad = Vec::new();
    let mut nonfinite = 0;
    for y in tile.y0..tile.y0 + tile.h {
        for x in tile.x0..tile.x0 + tile.w {
            for k in samples.clone() {
                let id = stream(x, y, film.width, k);
                let mut sampler = match pattern {
                    None => Sampler::new(seed, id),
                    Some(p) => Sampler::in_pattern(seed, id, p, id >> 32, k),
                };
                let pos = Vec2::new(x as f32, y as f32) + sampler.next_2d();
                let u_ap = sampler.next_2d();
                let (ray, w) = camera.sample_ray(pos / full, u_ap);
                let (l, alpha) = integrator.li(scene, ray, &mut sampler, &mut counters);
                let l = l * w;
                if !l.is_finite() {
                    nonfinite += 1;
                    if bad.len() < 8 {
                        bad.push(BadSample { x, y, sample: k });
                    }
                    continue;
                }
                block.put(&film.filter, pos, [l.x, l.y, l.z, alpha]);
            }
        }
    }
    let mut s = stats.lock().expect("stats lock");
    s.rays += counters.rays;
    s.samples += (tile.w * tile.h) as u64 * samples.len() as u64;
    s.nonfinite += nonfinite;
    let room = 8usize.saturating_sub(s.first_nonfinite.len());
    s.first_nonfinite.extend(bad.into_iter().take(room));
    block
}

pub fn render(
    scene: &Scene,
    camera: &dyn Camera,
    integrator: &dyn Integrator,
    film: &FilmSpec,
    settings: &Settings,
) -> Output {
    let start = Instant::now();
    let border = if film.sample_border {
        film.filter.radius().ceil() as u32
    } else {
        0
    };
    let tiles = tiles(film, border);
    let mut acc = Accumulator::new(film);
    let stats = Mutex::new(Stats::default());
    let done = AtomicU64::new(0);
    let px_per_tile: Vec<u64> = tiles.iter().map(|t| (t.w * t.h) as u64).collect();
    // The set size of stratified samplers (see the module documentation).
    let planned = settings
        .samples
        .total
        .unwrap_or(settings.sampler.sample_count);
    let pattern = Pattern::new(settings.sampler.kind, planned);
    let set = pattern.map_or(settings.sampler.sample_count, |p| p.count());
    // Passes of PASS_SPP over each range of indices, flagged at the start of a range. Parts of
    // an unbounded render stop at the start of a set only, other renders between passes.
    let whole_sets = matches!(settings.samples.order, Order::Sets { .. });
    let passes = settings.samples.chunks(set).flat_map(|c| {
        (c.start..c.end).step_by(PASS_SPP as usize).map(move |k| {
            let end = k.saturating_add(PASS_SPP).min(c.end);
            (k..end, k == c.start)
        })
    });
    let mut spp_done = 0;
    let mut rendered = Ranges::new();
    let mut interrupted = false;
    let cancelled = || settings.cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    for (range, set_start) in passes {
        let time_over = settings.time_limit.is_some_and(|t| start.elapsed() >= t);
        if cancelled() || (time_over && (set_start || !whole_sets)) {
            interrupted = settings.time_limit.is_none() || cancelled();
            break;
        }
        let n = range.end - range.start;
        let blocks: Vec<Option<Block>> = tiles
            .par_iter()
            .enumerate()
            .map(|(i, t)| {
                if cancelled() {
                    return None;
                }
                let b = render_tile(
                    scene,
                    camera,
                    integrator,
                    film,
                    t,
                    range.clone(),
                    settings.seed,
                    pattern.as_ref(),
                    &stats,
                );
                let total = done.fetch_add(px_per_tile[i] * n as u64, Ordering::Relaxed)
                    + px_per_tile[i] * n as u64;
                if let Some(p) = settings.progress {
                    p(total);
                }
                Some(b)
            })
            .collect();
        if blocks.iter().any(|b| b.is_none()) {
            interrupted = true;
            break;
        }
        for b in blocks.iter().flatten() {
            acc.add(b);
        }
        rendered.add(range);
        spp_done += n;
    }
    let mut stats = stats.into_inner().expect("stats lock");
    stats.wall = start.elapsed();
    Output {
        image: acc.develop(),
        film: acc,
        spp: spp_done,
        rendered,
        stats,
        interrupted,
    }
}
