//! Films and reconstruction filters, with Mitsuba 3's definitions, and the accumulation buffer.
//!
//! Every sample is splatted into each pixel its filter covers, weighted by the filter at the
//! pixel centre, and each pixel is normalized by its total weight (Mitsuba's `ImageBlock` with
//! `normalize = false`, and `hdrfilm`'s develop, which divides by any non-zero weight).

use wide::f64x4;

/// exp(−r²/2σ²) at the gaussian's radius r = 4σ: exp(−8) whatever σ is (a constant, so that
/// the splat does not depend on the optimizer hoisting a second `exp` out of its loops).
const GAUSSIAN_TAIL: f32 = 3.354_626_3e-4;

/// A separable reconstruction filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rfilter {
    /// 1 within `radius` (default 0.5).
    Box { radius: f32 },
    /// max(0, 1 − |x|/radius) (default radius 1).
    Tent { radius: f32 },
    /// exp(−x²/2σ²) − exp(−r²/2σ²) clamped at 0, r = 4σ (default σ = 0.5).
    Gaussian { stddev: f32 },
    /// Mitchell–Netravali cubic (B, C), radius 2; Catmull–Rom is B = 0, C = ½.
    Mitchell { b: f32, c: f32 },
    /// Lanczos-windowed sinc with `lobes` lobes, radius = lobes.
    Lanczos { lobes: u32 },
}

impl Rfilter {
    pub fn radius(&self) -> f32 {
        match *self {
            Rfilter::Box { radius } | Rfilter::Tent { radius } => radius,
            Rfilter::Gaussian { stddev } => 4.0 * stddev,
            Rfilter::Mitchell { .. } => 2.0,
            Rfilter::Lanczos { lobes } => lobes as f32,
        }
    }

    pub fn eval(&self, x: f32) -> f32 {
        match *self {
            Rfilter::Box { radius } => {
                if x.abs() <= radius {
                    1.0
                } else {
                    0.0
                }
            }
            Rfilter::Tent { radius } => (1.0 - x.abs() / radius).max(0.0),
            Rfilter::Gaussian { stddev } => {
                let a = -0.5 / (stddev * stddev);
                ((a * x * x).exp() - GAUSSIAN_TAIL).max(0.0)
            }
            Rfilter::Mitchell { b, c } => crate::rfilters::mitchell::eval(b, c, x),
            Rfilter::Lanczos { lobes } => crate::rfilters::lanczos::eval(lobes as f32, x),
        }
    }
}

/// Taps a splat evaluates per axis at most.
pub const MAX_TAPS: usize = 16;
const _: () = assert!(MAX_TAPS == 16, "eval_taps writes whole 8-lane chunks");

impl Rfilter {
    /// The filter at the centres of pixels `first, first + 1, …` (`n` ≤ [`MAX_TAPS`] of them)
    /// relative to `p`: `out[k] = eval((first + k) + ½ − p)`. The gaussian's exponentials are
    /// evaluated eight at a time.
    pub fn eval_taps(&self, first: i32, n: usize, p: f32, out: &mut [f64; MAX_TAPS]) {
        let n = n.min(MAX_TAPS);
        let x = |k: usize| (first + k as i32) as f32 + 0.5 - p;
        match *self {
            Rfilter::Gaussian { stddev } => {
                let a = wide::f32x8::splat(-0.5 / (stddev * stddev));
                let lanes = wide::f32x8::from([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
                for c in 0..n.div_ceil(8) {
                    let xs = wide::f32x8::splat(x(8 * c)) + lanes;
                    let w = (luz_core::simd_math::exp(a * xs * xs)
                        - wide::f32x8::splat(GAUSSIAN_TAIL))
                    .fast_max(wide::f32x8::splat(0.0))
                    .to_array();
                    // Whole lanes (`out` holds two vectors' worth); those past n go unused.
                    for (o, w) in out[8 * c..8 * c + 8].iter_mut().zip(w) {
                        *o = w as f64;
                    }
                }
            }
            Rfilter::Mitchell { b, c } => {
                for ch in 0..n.div_ceil(8) {
                    let xs = wide::f32x8::from(std::array::from_fn::<f32, 8, _>(|k| x(8 * ch + k)));
                    let w = crate::rfilters::mitchell::eval8(b, c, xs).to_array();
                    for (o, w) in out[8 * ch..8 * ch + 8].iter_mut().zip(w) {
                        *o = w as f64;
                    }
                }
            }
            _ => {
                for (k, o) in out.iter_mut().enumerate().take(n) {
                    *o = self.eval(x(k)) as f64;
                }
            }
        }
    }

    /// [`Rfilter::eval_taps`] for both axes of a splat whose footprint has at most four pixels
    /// on each (a radius-2 filter: the default gaussian, Mitchell, Catmull-Rom): both in one
    /// eight-lane evaluation, returned as (x taps, y taps), each lane computed as `eval_taps`
    /// computes it (the same bits; lanes past a footprint's width unused). `None` for other
    /// filters or larger footprints.
    #[inline(always)]
    pub fn taps_xy(
        &self,
        (first_x, nx, px): (i32, usize, f32),
        (first_y, ny, py): (i32, usize, f32),
    ) -> Option<(f64x4, f64x4)> {
        if nx > 4 || ny > 4 {
            return None;
        }
        let x = |k: usize| (first_x + k as i32) as f32 + 0.5 - px;
        let y = |k: usize| (first_y + k as i32) as f32 + 0.5 - py;
        let w = match *self {
            Rfilter::Gaussian { stddev } => {
                let a = wide::f32x8::splat(-0.5 / (stddev * stddev));
                let (x0, y0) = (x(0), y(0));
                let xs = wide::f32x8::from([x0, x0, x0, x0, y0, y0, y0, y0])
                    + wide::f32x8::from([0.0, 1.0, 2.0, 3.0, 0.0, 1.0, 2.0, 3.0]);
                (luz_core::simd_math::exp(a * xs * xs) - wide::f32x8::splat(GAUSSIAN_TAIL))
                    .fast_max(wide::f32x8::splat(0.0))
            }
            Rfilter::Mitchell { b, c } => {
                let xs = wide::f32x8::from([x(0), x(1), x(2), x(3), y(0), y(1), y(2), y(3)]);
                crate::rfilters::mitchell::eval8(b, c, xs)
            }
            _ => return None,
        };
        let w = w.to_array().map(f64::from);
        Some((
            f64x4::from([w[0], w[1], w[2], w[3]]),
            f64x4::from([w[4], w[5], w[6], w[7]]),
        ))
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PixelFormat {
    Rgb,
    Rgba,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ComponentFormat {
    Float16,
    Float32,
}

/// Mitsuba's `hdrfilm`.
#[derive(Clone, Debug)]
pub struct FilmSpec {
    pub width: u32,
    pub height: u32,
    pub crop_x: u32,
    pub crop_y: u32,
    pub crop_width: u32,
    pub crop_height: u32,
    pub filter: Rfilter,
    pub pixel_format: PixelFormat,
    pub component_format: ComponentFormat,
    /// Also sample the pixels just outside the crop window that the filter reaches into it.
    pub sample_border: bool,
}

/// Weighted sums for a rectangle of pixels: (Σw·r, Σw·g, Σw·b, Σw·alpha, Σw) each, in f64: no
/// sum of finite float samples can overflow it (f32 values are below 2^128), and long renders add
/// without loss.
///
/// Two planes, row-major: Σw·RGBA as one four-lane vector per pixel and Σw beside it, so that a
/// splat adds a row's taps with whole-vector loads and stores (a row's four weights in one).
#[derive(Clone)]
pub struct Block {
    pub x0: i32,
    pub y0: i32,
    pub width: u32,
    pub height: u32,
    // Plain arrays, loaded into `f64x4` where a splat adds to them.
    rgba: Vec<[f64; 4]>,
    weight: Vec<f64>,
}

impl Block {
    pub fn new(x0: i32, y0: i32, width: u32, height: u32) -> Self {
        let n = (width * height) as usize;
        Block {
            x0,
            y0,
            width,
            height,
            rgba: vec![[0.0; 4]; n],
            weight: vec![0.0; n],
        }
    }

    /// Pixel `i`'s sums (Σw·r, Σw·g, Σw·b, Σw·alpha, Σw), row-major within the block.
    pub fn pixel(&self, i: usize) -> [f64; 5] {
        let [r, g, b, a] = self.rgba[i];
        [r, g, b, a, self.weight[i]]
    }

    /// Splats a sample at continuous film position `pos` (pixel (i, j) is centred at
    /// (i + ½, j + ½)).
    #[inline]
    pub fn put(&mut self, filter: &Rfilter, pos: glam::Vec2, value: [f32; 4]) {
        let r = filter.radius();
        let lo_x = ((pos.x - 0.5 - r).ceil() as i32).max(self.x0);
        let hi_x = ((pos.x - 0.5 + r).floor() as i32).min(self.x0 + self.width as i32 - 1);
        let lo_y = ((pos.y - 0.5 - r).ceil() as i32).max(self.y0);
        let hi_y = ((pos.y - 0.5 + r).floor() as i32).min(self.y0 + self.height as i32 - 1);
        if lo_x > hi_x || lo_y > hi_y {
            return;
        }
        let nx = ((hi_x - lo_x + 1) as usize).min(MAX_TAPS);
        let ny = ((hi_y - lo_y + 1) as usize).min(MAX_TAPS);
        if let Rfilter::Box { radius } = *filter {
            self.put_box(
                radius,
                lo_x..lo_x + nx as i32,
                lo_y..lo_y + ny as i32,
                pos,
                value,
            );
            return;
        }
        self.put_taps(filter, pos, (lo_x, nx), (lo_y, ny), value);
    }

    /// [`Block::put`] for filters other than the box, out of line: inlined, its loops cost the
    /// box filter's splat (most scenes') registers in the render loop (+1% instructions on a
    /// box-filter scene).
    #[inline(never)]
    fn put_taps(
        &mut self,
        filter: &Rfilter,
        pos: glam::Vec2,
        (lo_x, nx): (i32, usize),
        (lo_y, ny): (i32, usize),
        value: [f32; 4],
    ) {
        let v = f64x4::from(value.map(f64::from));
        let first = (lo_x - self.x0) as usize;
        if let Some((wx, wy)) = filter.taps_xy((lo_x, nx, pos.x), (lo_y, ny, pos.y)) {
            let wy = wy.to_array();
            if nx == 4 {
                self.splat_rows4(first, lo_y, wx, &wy[..ny], v);
            } else {
                self.splat_rows(first, lo_y, &wx.to_array()[..nx], &wy[..ny], v);
            }
            return;
        }
        let (mut wx, mut wy) = ([0.0f64; MAX_TAPS], [0.0f64; MAX_TAPS]);
        filter.eval_taps(lo_x, nx, pos.x, &mut wx);
        filter.eval_taps(lo_y, ny, pos.y, &mut wy);
        if nx == 4 {
            let wx = f64x4::from([wx[0], wx[1], wx[2], wx[3]]);
            self.splat_rows4(first, lo_y, wx, &wy[..ny], v);
        } else {
            self.splat_rows(first, lo_y, &wx[..nx], &wy[..ny], v);
        }
    }

    // Both splat loops add v·(wx·wy) to a tap's RGBA and wx·wy to its weight, one rounding
    // each: the same sums whichever runs. No test for zero weights: the value is finite (the
    // renderer drops non-finite samples), so a zero tap adds exact zeros and the sums are the
    // same bits.

    /// The taps of rows `y0, y0 + 1, …` (weights `wy`) four pixels wide from column `first` of
    /// the block (weights `wx`): the radius-2 filters' usual footprint, a row's four weights one
    /// vector.
    #[inline(always)]
    fn splat_rows4(&mut self, first: usize, y0: i32, wx: f64x4, wy: &[f64], v: f64x4) {
        for (y, &wy) in (y0..).zip(wy) {
            let row = ((y - self.y0) as u32 * self.width) as usize + first;
            let w = wx * f64x4::splat(wy);
            let sums: &mut [f64; 4] = (&mut self.weight[row..row + 4])
                .try_into()
                .expect("four taps");
            *sums = (f64x4::from(*sums) + w).to_array();
            for (px, w) in self.rgba[row..row + 4].iter_mut().zip(w.to_array()) {
                *px = (f64x4::from(*px) + v * f64x4::splat(w)).to_array();
            }
        }
    }

    /// [`Block::splat_rows4`] for any footprint width.
    #[inline(always)]
    fn splat_rows(&mut self, first: usize, y0: i32, wx: &[f64], wy: &[f64], v: f64x4) {
        let n = wx.len();
        for (y, &wy) in (y0..).zip(wy) {
            let row = ((y - self.y0) as u32 * self.width) as usize + first;
            let pixels = self.rgba[row..row + n].iter_mut();
            for ((px, sum), &wxk) in pixels.zip(&mut self.weight[row..row + n]).zip(wx) {
                let w = wxk * wy;
                *px = (f64x4::from(*px) + v * f64x4::splat(w)).to_array();
                *sum += w;
            }
        }
    }
}

/// How the render loop splats its samples, decided once per tile from the film's filter: the
/// loop is compiled for each kind, so a sample pays no dispatch on the filter, and the
/// radius-2 filters' splat (most gaussian scenes') is inlined with its constants.
pub trait Splat: Copy {
    /// [`Block::put`], with the same sums.
    fn put(&self, block: &mut Block, pos: glam::Vec2, value: [f32; 4]);
}

/// Any filter, through [`Block::put`].
#[derive(Clone, Copy, Debug)]
pub struct AnySplat(pub Rfilter);

impl Splat for AnySplat {
    #[inline(always)]
    fn put(&self, block: &mut Block, pos: glam::Vec2, value: [f32; 4]) {
        block.put(&self.0, pos, value);
    }
}

/// The box filter on one block ([`Bounds`]): the footprint in one four-lane evaluation and
/// the splat inlined.
#[derive(Clone, Copy, Debug)]
pub struct BoxSplat {
    radius: f32,
    bounds: Bounds,
}

impl BoxSplat {
    /// The splat of a box of `radius` on `block`, if its coordinates are exact in f32.
    pub fn new(radius: f32, block: &Block) -> Option<Self> {
        Some(BoxSplat {
            radius,
            bounds: Bounds::of(block)?,
        })
    }
}

impl Splat for BoxSplat {
    #[inline(always)]
    fn put(&self, block: &mut Block, pos: glam::Vec2, value: [f32; 4]) {
        use wide::f32x4;
        let f = self.bounds.footprint_lanes(self.radius, pos);
        // hi − lo on each axis, in lanes 2 and 3 (small integers: exact).
        let extent = f + f.shuffle_consts::<2, 3, 0, 1>();
        if extent.simd_eq(f32x4::splat(0.0)).to_bitmask() & 0b1100 == 0b1100 {
            // The usual footprint, one pixel (hi_x, hi_y) (a box of radius ½ covers two only
            // from a pixel's edge): the same sums with no loop, `box_covers` on both axes in
            // one evaluation (lanes 2 and 3: the same f32 operations on the same values).
            let d = (f + f32x4::splat(0.5) - f32x4::from([pos.x, pos.y, pos.x, pos.y])).abs();
            if d.simd_le(f32x4::splat(self.radius)).to_bitmask() & 0b1100 == 0b1100 {
                let [.., x, y] = f.fast_trunc_int().to_array();
                block.add_box_tap(block.index(x, y), f64x4::from(value.map(f64::from)));
            }
            return;
        }
        let [lo_x, lo_y, hi_x, hi_y] = Bounds::integers(f);
        if lo_x > hi_x || lo_y > hi_y {
            return;
        }
        let nx = ((hi_x - lo_x + 1) as usize).min(MAX_TAPS) as i32;
        let ny = ((hi_y - lo_y + 1) as usize).min(MAX_TAPS) as i32;
        block.put_box(self.radius, lo_x..lo_x + nx, lo_y..lo_y + ny, pos, value);
    }
}

/// A filter of radius 2 whose taps [`Rfilter::taps_xy`] evaluates (the default gaussian,
/// Mitchell, Catmull-Rom) on one block ([`Bounds`]): the footprint in one four-lane evaluation
/// and the splat inlined.
#[derive(Clone, Copy, Debug)]
pub struct Radius2Splat {
    filter: Rfilter,
    bounds: Bounds,
}

impl Radius2Splat {
    /// The splat for `filter` on `block`, if it is such a filter and the block's coordinates
    /// are exact in f32.
    pub fn new(filter: Rfilter, block: &Block) -> Option<Self> {
        let radius2 = match filter {
            Rfilter::Gaussian { stddev } => 4.0 * stddev == 2.0,
            Rfilter::Mitchell { .. } => true,
            _ => false,
        };
        Some(Radius2Splat {
            filter,
            bounds: Bounds::of(block).filter(|_| radius2)?,
        })
    }
}

impl Splat for Radius2Splat {
    #[inline(always)]
    fn put(&self, block: &mut Block, pos: glam::Vec2, value: [f32; 4]) {
        block.put_radius2(
            &self.filter,
            self.bounds.footprint_lanes(2.0, pos),
            pos,
            value,
        );
    }
}

/// A block's pixel bounds as [`Bounds::footprint_lanes`] clamps with them, set up once per block.
#[derive(Clone, Copy, Debug)]
struct Bounds {
    /// (−x0, −y0, x1, y1): the first and last pixels, the first negated.
    hi: wide::f32x4,
    /// (−(x1 + 1), −(y1 + 1), x0 − 1, y0 − 1): one pixel past them, the last negated.
    lo: wide::f32x4,
}

impl Bounds {
    /// The largest block coordinate the footprint's float arithmetic takes: exact in f32
    /// (films are at most 2^15 wide).
    const COORD_MAX: i64 = 1 << 23;

    fn of(b: &Block) -> Option<Bounds> {
        let (x0, y0) = (b.x0 as i64, b.y0 as i64);
        let (x1, y1) = (x0 + b.width as i64 - 1, y0 + b.height as i64 - 1);
        let exact = [x0, y0, x1, y1].iter().all(|c| c.abs() < Self::COORD_MAX);
        let f = |c: i64| c as f32;
        exact.then(|| Bounds {
            hi: wide::f32x4::from([f(-x0), f(-y0), f(x1), f(y1)]),
            lo: wide::f32x4::from([f(-(x1 + 1)), f(-(y1 + 1)), f(x0 - 1), f(y0 - 1)]),
        })
    }

    /// The pixels a splat of radius `r` at `pos` covers within the block, as
    /// (−lo_x, −lo_y, hi_x, hi_y) in floats (small integers, exact; [`Bounds::integers`] gives
    /// [lo_x, lo_y, hi_x, hi_y], inclusive, empty if lo > hi): [`Block::put`]'s bounds
    /// ceil(p − ½ − r) and floor(p − ½ + r), clamped to the block, in one four-lane evaluation.
    /// ceil(t − r) is computed as −floor(r − t) (round-to-nearest is symmetric: r − t is
    /// exactly −(t − r)), and the clamp before the floor (floor is monotone and keeps the
    /// integer bounds): the same integers where the footprint is not empty. The second clamp,
    /// one pixel beyond the block, keeps every lane a small integer (whatever `pos`) without
    /// making an empty footprint non-empty.
    #[inline(always)]
    fn footprint_lanes(&self, r: f32, pos: glam::Vec2) -> wide::f32x4 {
        use wide::f32x4;
        let t = f32x4::from([pos.x, pos.y, pos.x, pos.y]) - f32x4::splat(0.5);
        let u = t * f32x4::from([-1.0, -1.0, 1.0, 1.0]) + f32x4::splat(r);
        u.fast_min(self.hi).fast_max(self.lo).floor()
    }

    /// [lo_x, lo_y, hi_x, hi_y] from [`Bounds::footprint_lanes`]'s lanes.
    #[inline(always)]
    fn integers(f: wide::f32x4) -> [i32; 4] {
        let [a, b, c, d] = f.fast_trunc_int().to_array();
        [-a, -b, c, d]
    }
}

impl Block {
    /// [`Block::put`] for a [`Radius2Splat`], given its footprint ([`Bounds::footprint_lanes`]):
    /// the same sums.
    #[inline(always)]
    fn put_radius2(&mut self, filter: &Rfilter, f: wide::f32x4, pos: glam::Vec2, value: [f32; 4]) {
        let [lo_x, lo_y, hi_x, hi_y] = Bounds::integers(f);
        // hi − lo on each axis in lanes 2 and 3, tested as one vector (small integers: exact).
        let extent = f + f.shuffle_consts::<2, 3, 0, 1>();
        if extent.simd_eq(wide::f32x4::splat(3.0)).to_bitmask() & 0b1100 != 0b1100 {
            // Not the usual four by four: an empty footprint, one of five on an axis (a sample
            // at an exact half-pixel) or one cut by the block's edge (never, with the
            // renderer's borders). The general splat, with the same sums.
            if lo_x <= hi_x && lo_y <= hi_y {
                let (nx, ny) = ((hi_x - lo_x + 1) as usize, (hi_y - lo_y + 1) as usize);
                let (nx, ny) = (nx.min(MAX_TAPS), ny.min(MAX_TAPS));
                self.put_taps(filter, pos, (lo_x, nx), (lo_y, ny), value);
            }
            return;
        }
        let Some((wx, wy)) = filter.taps_xy((lo_x, 4, pos.x), (lo_y, 4, pos.y)) else {
            return self.put_taps(filter, pos, (lo_x, 4), (lo_y, 4), value);
        };
        let v = f64x4::from(value.map(f64::from));
        // v·(wx·wy) as (v·wx)·wy: v, wx and wy are f32 values, so both inner products are exact
        // in f64 (24 + 24 bits) and each side is the one rounding of v·wx·wy: the same bits as
        // `splat_rows4`, with each column's v·wx formed once rather than per row.
        let vx = lanes(wx).map(|w| v * w);
        let add_row = |sums: &mut [f64], px: &mut [[f64; 4]], wy: f64x4| {
            let sums: &mut [f64; 4] = sums.try_into().expect("four taps");
            *sums = (f64x4::from(*sums) + wx * wy).to_array();
            for (px, vx) in px.iter_mut().zip(&vx) {
                *px = (f64x4::from(*px) + *vx * wy).to_array();
            }
        };
        // Row indices in u32 (the block has fewer than 2^32 pixels), so that `r + 4` cannot
        // overflow; both planes sliced to the same length, so one bound test serves both.
        let n = self.weight.len();
        let (rgba, weight) = (&mut self.rgba[..n], &mut self.weight[..n]);
        let w = self.width as usize;
        let r0 = ((lo_y - self.y0) as u32 * self.width + (lo_x - self.x0) as u32) as usize;
        // The four rows in one window (one bound test), unrolled.
        let span = 3 * w + 4;
        let (rgba, weight) = (&mut rgba[r0..r0 + span], &mut weight[r0..r0 + span]);
        for (k, wy) in lanes(wy).into_iter().enumerate() {
            let r = k * w;
            add_row(&mut weight[r..r + 4], &mut rgba[r..r + 4], wy);
        }
    }
}

/// Each lane of `w` broadcast to a vector, as lane shuffles of `w`: written as
/// `f64x4::splat(w[k])`, the optimizer converts each of the filter's f32 weights to f64 again
/// as a scalar (three instructions a lane instead of one).
#[inline(always)]
fn lanes(w: f64x4) -> [f64x4; 4] {
    [0, 1, 2, 3].map(|k| w.shuffle(wide::u64x4::splat(k)))
}

impl Block {
    /// [`Block::put`] for the box filter, whose taps are 0 or 1: the same sums (a weight of 1
    /// adds the value itself) without evaluating the filter per tap, and usually one pixel.
    /// `xs` and `ys` are the pixels the splat's footprint covers within the block.
    #[inline(always)]
    fn put_box(
        &mut self,
        radius: f32,
        xs: std::ops::Range<i32>,
        ys: std::ops::Range<i32>,
        pos: glam::Vec2,
        value: [f32; 4],
    ) {
        let v = f64x4::from(value.map(f64::from));
        for y in ys {
            if !box_covers(radius, y, pos.y) {
                continue;
            }
            let row = ((y - self.y0) as u32 * self.width) as usize;
            for x in xs.clone() {
                if box_covers(radius, x, pos.x) {
                    self.add_box_tap(row + (x - self.x0) as usize, v);
                }
            }
        }
    }

    /// Pixel (x, y)'s index in the block's planes.
    #[inline(always)]
    fn index(&self, x: i32, y: i32) -> usize {
        ((y - self.y0) as u32 * self.width) as usize + (x - self.x0) as usize
    }

    /// A box tap of weight 1 at pixel `i`: the value itself and 1 added.
    #[inline(always)]
    fn add_box_tap(&mut self, i: usize, v: f64x4) {
        // Both planes sliced to one length: one bound test for the two.
        let n = self.weight.len();
        let (rgba, weight) = (&mut self.rgba[..n], &mut self.weight[..n]);
        rgba[i] = (f64x4::from(rgba[i]) + v).to_array();
        weight[i] += 1.0;
    }
}

/// Whether a box of `radius` at `p` covers the centre of pixel `i` (on one axis).
#[inline(always)]
fn box_covers(radius: f32, i: i32, p: f32) -> bool {
    (i as f32 + 0.5 - p).abs() <= radius
}

/// The film's accumulation buffer over the crop window: the blocks' f64 sums, added in tile
/// order.
pub struct Accumulator {
    pub x0: i32,
    pub y0: i32,
    pub width: u32,
    pub height: u32,
    pub data: Vec<[f64; 5]>,
}

impl Accumulator {
    pub fn new(spec: &FilmSpec) -> Self {
        let (w, h) = (spec.crop_width, spec.crop_height);
        Accumulator {
            x0: spec.crop_x as i32,
            y0: spec.crop_y as i32,
            width: w,
            height: h,
            data: vec![[0.0; 5]; (w * h) as usize],
        }
    }

    pub fn add(&mut self, b: &Block) {
        for by in 0..b.height as i32 {
            let y = b.y0 + by - self.y0;
            if y < 0 || y >= self.height as i32 {
                continue;
            }
            for bx in 0..b.width as i32 {
                let x = b.x0 + bx - self.x0;
                if x < 0 || x >= self.width as i32 {
                    continue;
                }
                let src = b.pixel((by as u32 * b.width + bx as u32) as usize);
                let dst = &mut self.data[(y as u32 * self.width + x as u32) as usize];
                for c in 0..5 {
                    dst[c] += src[c];
                }
            }
        }
    }

    /// Normalized RGBA pixels, row-major.
    pub fn develop(&self) -> crate::image_io::Image {
        let data = self
            .data
            .iter()
            .flat_map(|p| {
                // As Mitsuba's hdrfilm: any non-zero weight divides (filters with negative
                // lobes can leave a pixel a negative total weight at low spp).
                let inv = if p[4] != 0.0 { 1.0 / p[4] } else { 0.0 };
                [
                    (p[0] * inv) as f32,
                    (p[1] * inv) as f32,
                    (p[2] * inv) as f32,
                    (p[3] * inv) as f32,
                ]
            })
            .collect();
        crate::image_io::Image {
            width: self.width,
            height: self.height,
            channels: 4,
            data,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn taps_are_the_filter_at_pixel_centres() {
        let filters = [
            Rfilter::Box { radius: 0.5 },
            Rfilter::Tent { radius: 1.3 },
            Rfilter::Gaussian { stddev: 0.5 },
            Rfilter::Gaussian { stddev: 1.7 },
            Rfilter::Mitchell {
                b: 1.0 / 3.0,
                c: 1.0 / 3.0,
            },
            Rfilter::Lanczos { lobes: 3 },
        ];
        let mut s = luz_core::rng::Sampler::new(5, 0);
        for f in filters {
            for _ in 0..1000 {
                let p = 100.0 * s.next_1d();
                let first = (p - 0.5 - f.radius()).ceil() as i32;
                let n = (2.0 * f.radius()).floor() as usize + 1;
                let mut out = [0.0; MAX_TAPS];
                f.eval_taps(first, n, p, &mut out);
                for k in 0..n.min(MAX_TAPS) {
                    let want = f.eval((first + k as i32) as f32 + 0.5 - p) as f64;
                    // The gaussian's vector exp is within 2 ulp of libm's: the weight minus the
                    // tail within a few 1e-7 of the peak, 1.
                    let tol = if matches!(f, Rfilter::Gaussian { .. }) {
                        4e-7
                    } else {
                        0.0
                    };
                    assert!(
                        (out[k] - want).abs() <= tol,
                        "{f:?} tap {k}: {} vs {want}",
                        out[k]
                    );
                }
            }
        }
    }

    /// The radius-2 filters: the default gaussian, Mitchell–Netravali and Catmull-Rom.
    const RADIUS2: [Rfilter; 3] = [
        Rfilter::Gaussian { stddev: 0.5 },
        Rfilter::Mitchell {
            b: 1.0 / 3.0,
            c: 1.0 / 3.0,
        },
        Rfilter::Mitchell { b: 0.0, c: 0.5 },
    ];

    #[test]
    fn both_axes_in_one_evaluation_give_the_bits_of_one_axis_at_a_time() {
        let radius2 = RADIUS2;
        let mut s = luz_core::rng::Sampler::new(9, 0);
        for f in radius2 {
            for _ in 0..2000 {
                let (px, py) = (300.0 * s.next_1d(), 300.0 * s.next_1d());
                let first = |p: f32| (p - 0.5 - f.radius()).ceil() as i32;
                let last = |p: f32| (p - 0.5 + f.radius()).floor() as i32;
                let n = |p: f32| (last(p) - first(p) + 1) as usize;
                let (fx, fy) = ((first(px), n(px), px), (first(py), n(py), py));
                let (mut ex, mut ey) = ([0.0; MAX_TAPS], [0.0; MAX_TAPS]);
                f.eval_taps(fx.0, fx.1, px, &mut ex);
                f.eval_taps(fy.0, fy.1, py, &mut ey);
                if let Some((wx, wy)) = f.taps_xy(fx, fy) {
                    assert!(fx.1 <= 4 && fy.1 <= 4);
                    assert_eq!(wx.to_array()[..fx.1], ex[..fx.1], "{f:?} x taps at {px}");
                    assert_eq!(wy.to_array()[..fy.1], ey[..fy.1], "{f:?} y taps at {py}");
                } else {
                    assert!(fx.1 > 4 || fy.1 > 4, "{f:?} refused {fx:?} {fy:?}");
                }
            }
        }
        // Other filters and wider footprints are left to `eval_taps`.
        let tent = Rfilter::Tent { radius: 1.0 };
        assert!(tent.taps_xy((0, 2, 0.5), (0, 2, 0.5)).is_none());
        let wide = Rfilter::Gaussian { stddev: 1.7 };
        assert!(wide.taps_xy((0, 7, 3.0), (0, 3, 0.5)).is_none());
    }

    /// Splats the same samples with `Block::put` and with the splat `make` builds for the block:
    /// inside the block's tile, around it (footprints cut by its edge, or outside it) and at
    /// exact half pixels (five taps on an axis); asserts the same sums bit for bit.
    fn same_sums_as_the_general_splat<S: Splat>(f: Rfilter, make: impl Fn(&Block) -> S) {
        let mut s = luz_core::rng::Sampler::new(3, 0);
        // A tile's block (border 2) away from the origin, and one at negative coordinates.
        for (x0, y0) in [(30, 62), (-2, -2)] {
            let mut a = Block::new(x0, y0, 36, 36);
            let mut b = a.clone();
            let splat = make(&b);
            let (x, y) = (x0 as f32, y0 as f32);
            for i in 0..3000 {
                let u = s.next_2d();
                let pos = match i % 3 {
                    0 => glam::Vec2::new(x + 2.0 + 32.0 * u.x, y + 2.0 + 32.0 * u.y),
                    1 => glam::Vec2::new(x - 4.0 + 44.0 * u.x, y - 4.0 + 44.0 * u.y),
                    _ => glam::Vec2::new(x + 0.5 + (36.0 * u.x).floor(), y + 2.0 + 32.0 * u.y),
                };
                let v = s.next_2d();
                let value = [v.x * 3.0, v.y - 0.5, 1e-30 * v.x, 1.0];
                a.put(&f, pos, value);
                splat.put(&mut b, pos, value);
            }
            assert!(a.weight.iter().any(|&w| w != 0.0));
            let bits = |b: &Block| -> Vec<u64> {
                (0..b.weight.len())
                    .flat_map(|i| b.pixel(i).map(f64::to_bits))
                    .collect()
            };
            assert_eq!(bits(&a), bits(&b), "{f:?} at ({x0}, {y0})");
        }
    }

    #[test]
    fn radius2_splat_gives_the_sums_of_the_general_splat_bit_for_bit() {
        let filters = RADIUS2;
        for f in filters {
            same_sums_as_the_general_splat(f, |b| Radius2Splat::new(f, b).expect("radius 2"));
        }
        // Not for other filters, nor for coordinates beyond f32's exact integers.
        let b = Block::new(0, 0, 8, 8);
        assert!(Radius2Splat::new(Rfilter::Gaussian { stddev: 0.7 }, &b).is_none());
        assert!(Radius2Splat::new(Rfilter::Tent { radius: 2.0 }, &b).is_none());
        let far = Block::new(1 << 23, 0, 8, 8);
        assert!(Radius2Splat::new(Rfilter::Gaussian { stddev: 0.5 }, &far).is_none());
    }

    #[test]
    fn box_splat_gives_the_sums_of_the_general_splat_bit_for_bit() {
        for radius in [0.5, 0.3, 1.0, 1.7] {
            let f = Rfilter::Box { radius };
            same_sums_as_the_general_splat(f, |b| BoxSplat::new(radius, b).expect("small"));
        }
        assert!(BoxSplat::new(0.5, &Block::new(0, -(1 << 23), 8, 8)).is_none());
    }

    #[test]
    fn footprint_is_the_general_splats_clamped_bounds() {
        let b = Block::new(-3, 5, 20, 11);
        let bounds = Bounds::of(&b).expect("small coordinates");
        // Empty footprints compare as empty, whatever their bounds.
        let norm = |f: [i32; 4]| (f[0] <= f[2] && f[1] <= f[3]).then_some(f);
        let mut s = luz_core::rng::Sampler::new(4, 0);
        let mut empty = 0;
        for r in [0.5f32, 1.0, 1.5, 2.0, 7.5] {
            for i in 0..5000 {
                let u = s.next_2d();
                let mut pos = glam::Vec2::new(-18.0 + 50.0 * u.x, -10.0 + 40.0 * u.y);
                if i % 4 == 0 {
                    // Exact half pixels, where ceil and floor meet an integer.
                    pos = (pos - 0.5).round() + 0.5;
                }
                if i % 97 == 0 {
                    // Far outside the block: an empty footprint, not an overflow.
                    pos *= 1e9;
                }
                let want = [
                    ((pos.x - 0.5 - r).ceil() as i32).max(b.x0),
                    ((pos.y - 0.5 - r).ceil() as i32).max(b.y0),
                    ((pos.x - 0.5 + r).floor() as i32).min(b.x0 + b.width as i32 - 1),
                    ((pos.y - 0.5 + r).floor() as i32).min(b.y0 + b.height as i32 - 1),
                ];
                let got = Bounds::integers(bounds.footprint_lanes(r, pos));
                assert_eq!(norm(got), norm(want), "r {r} at {pos}: {got:?}, {want:?}");
                empty += norm(want).is_none() as u32;
            }
        }
        assert!(empty > 1000, "{empty} empty footprints tested");
    }

    #[test]
    fn gaussian_tail_is_exp_of_minus_eight() {
        assert_eq!(GAUSSIAN_TAIL, (-8.0f32).exp());
    }

    #[test]
    fn mitsuba_filter_definitions() {
        let g = Rfilter::Gaussian { stddev: 0.5 };
        assert_eq!(g.radius(), 2.0);
        assert!(g.eval(2.0).abs() < 1e-7 && g.eval(2.5) == 0.0);
        let expected = (-2.0f32).exp() - (-8.0f32).exp(); // x = 1: exp(−1/(2·0.25))
        assert!((g.eval(1.0) - expected).abs() < 1e-6);
        assert_eq!(Rfilter::Tent { radius: 1.0 }.eval(0.25), 0.75);
        assert_eq!(Rfilter::Box { radius: 0.5 }.eval(0.6), 0.0);
    }

    #[test]
    fn box_filter_splats_into_one_pixel_and_gaussian_into_many() {
        let mut b = Block::new(0, 0, 8, 8);
        b.put(
            &Rfilter::Box { radius: 0.5 },
            glam::Vec2::new(3.3, 4.7),
            [1.0; 4],
        );
        assert_eq!(b.weight.iter().filter(|&&w| w > 0.0).count(), 1);
        assert!(b.weight[4 * 8 + 3] > 0.0);
        let mut g = Block::new(0, 0, 8, 8);
        g.put(
            &Rfilter::Gaussian { stddev: 0.5 },
            glam::Vec2::new(4.0, 4.0),
            [1.0; 4],
        );
        assert_eq!(g.weight.iter().filter(|&&w| w > 0.0).count(), 16);
    }
}
