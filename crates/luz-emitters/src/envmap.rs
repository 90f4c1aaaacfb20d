//! `envmap`: radiance at infinity from a latitude-longitude image (Mitsuba 3's `envmap`).
//!
//! | parameter  | type      | default  | meaning                                               |
//! |------------|-----------|----------|-------------------------------------------------------|
//! | `filename` | string    | required | EXR (linear) or PNG/JPEG (sRGB-decoded), at least 1×2 |
//! | `scale`    | float     | 1        | multiplies the radiance                               |
//! | `to_world` | transform | identity | orientation of the map                                |
//!
//! Mitsuba 3's convention, checked against its `eval`: in the map's frame, the direction
//! d = (sinθ sinφ, cosθ, −sinθ cosφ) (y up) has u = φ/2π, v = θ/π; row 0 of the file is the
//! top (+y). Lookups are bilinear between texel centres, which sit at u = (i + ½)/W in u
//! (wrapping around) and at v = j/(H − 1) in v (the first and last rows lie on the poles).
//!
//! Sampling, as Mitsuba 3's (a bilinear `Hierarchical2D` warp over luminance × sin θ): each
//! texel gets the weight w = luminance · sin θ of its row; the W × (H − 1) cells between texel
//! centres are picked in proportion to the mean of their four corner weights (a row, then a cell
//! of the row: pbrt-v4 §A.5's marginal and conditional), and inside the cell the point is drawn
//! from the bilinear interpolant of those weights (its y from the linear marginal, then x from
//! the linear conditional). The density in cell coordinates is then bilinear(w)/Σ cell means,
//! and in solid angle that over sin θ · Δθ · Δφ: proportional to the bilinearly interpolated
//! luminance up to how far sin θ is from linear across a cell, which is what a lookup returns.
//! (A piecewise-constant density per cell, luz's first version, left the bilinear variation
//! inside each cell to the estimator: 1.37× Mitsuba's relMSE on scenes/lights/envmap.xml.)

use glam::{Mat4, Vec2, Vec3};
use luz_core::emitter::{Emitter, EmitterFlags, EmitterHit, EmitterSample, RefPoint};
use luz_core::geometry::Aabb;
use luz_core::props::{Error, Props, Result};
use luz_core::{PI, Rgb, luminance};
use luz_textures::image::{RgbImage, load};

/// A discrete distribution as its running sums (last entry exactly 1).
struct Discrete {
    cdf: Vec<f32>,
    /// Guide table (Chen & Asau 1974, "On generating random variates from an empirical
    /// distribution"): entry k is the first index whose cdf exceeds k/K (K = the table's
    /// length), where the search for a u in [k/K, (k+1)/K) starts; a short scan from there
    /// finds the index a binary search finds.
    guide: Vec<u32>,
}

impl Discrete {
    /// `None` when all weights are zero.
    fn new(w: &[f64]) -> Option<Discrete> {
        let total: f64 = w.iter().sum();
        if !(total > 0.0) {
            return None;
        }
        let mut acc = 0.0;
        let mut cdf: Vec<f32> = w
            .iter()
            .map(|x| {
                acc += x;
                (acc / total) as f32
            })
            .collect();
        *cdf.last_mut().expect("non-empty") = 1.0;
        let k = cdf.len() as f32;
        let guide = (0..cdf.len())
            .map(|j| cdf.partition_point(|&c| c <= j as f32 / k) as u32)
            .collect();
        Some(Discrete { cdf, guide })
    }

    /// The first index whose cdf exceeds `u` (the last one if none does; 0 for NaN):
    /// `partition_point(|c| c <= u)` capped at the last index, from the guide table. The
    /// scan back makes it exact where `u · K` rounds across a table boundary.
    #[inline]
    fn search(&self, u: f32) -> usize {
        let last = self.cdf.len() - 1;
        // Saturating: negative and NaN u to entry 0, u ≥ 1 to the last (through u32: the same
        // index, with a cheaper conversion than to 64 bits).
        let k = ((u * self.guide.len() as f32) as u32 as usize).min(last);
        let mut i = (self.guide[k] as usize).min(last);
        // Every index before the answer has cdf ≤ u (the cdf does not decrease).
        while i > 0 && !(self.cdf[i - 1] <= u) {
            i -= 1;
        }
        while i < last && self.cdf[i] <= u {
            i += 1;
        }
        i
    }

    /// The index whose interval holds `u`, and `u` rescaled to [0, 1) within it.
    fn sample(&self, u: f32) -> (usize, f32) {
        let i = self.search(u);
        let lo = if i == 0 { 0.0 } else { self.cdf[i - 1] };
        let p = self.cdf[i] - lo;
        let t = if p > 0.0 { (u - lo) / p } else { 0.5 };
        (i, t.clamp(0.0, 1.0 - f32::EPSILON))
    }
}

pub struct EnvMap {
    image: RgbImage,
    scale: f32,
    to_world: Mat4,
    to_local: Mat4,
    /// Over the H − 1 rows of cells, then over the W cells of each row.
    rows: Option<Discrete>,
    cols: Vec<Option<Discrete>>,
    /// Texel weights luminance · sin θ (W × H, row-major), the corners of the bilinear patches.
    weights: Vec<f32>,
    /// 1 / (Σ cell means · Δθ · Δφ): bilinear(w) times this over sin θ is the solid-angle
    /// density (0 when the map is black).
    pdf_norm: f32,
    /// ∫ luminance dω of the unscaled map.
    lum_integral: f64,
    /// Radius of the scene's bounding sphere.
    radius: f32,
}

impl EnvMap {
    pub fn new(image: RgbImage, scale: f32, to_world: Mat4) -> EnvMap {
        let (w, h) = (image.width as usize, image.height as usize);
        let lum = |x: usize, y: usize| luminance(image.data[y * w + x % w]) as f64;
        let mut row_w = Vec::with_capacity(h - 1);
        let mut cols = Vec::with_capacity(h - 1);
        let mut lum_integral = 0.0;
        let dphi = 2.0 * std::f64::consts::PI / w as f64;
        let dtheta = std::f64::consts::PI / (h - 1) as f64;
        // The last row is the pole θ = π: sin θ exactly 0 there (and at the first).
        let sin_row = |j: usize| if j == h - 1 { 0.0 } else { (j as f64 * dtheta).sin() };
        let weights: Vec<f32> = (0..h)
            .flat_map(|j| (0..w).map(move |i| (i, j)))
            .map(|(i, j)| (lum(i, j) * sin_row(j)) as f32)
            .collect();
        let wt = |x: usize, y: usize| weights[y * w + x % w] as f64;
        let mut total = 0.0;
        for j in 0..h - 1 {
            let dcos = band_cos(j, h).0 as f64 - band_cos(j, h).1 as f64;
            let mut lum_row = 0.0;
            let cells: Vec<f64> = (0..w)
                .map(|i| {
                    lum_row += 0.25
                        * (lum(i, j) + lum(i + 1, j) + lum(i, j + 1) + lum(i + 1, j + 1))
                        * dcos.max(0.0);
                    0.25 * (wt(i, j) + wt(i + 1, j) + wt(i, j + 1) + wt(i + 1, j + 1))
                })
                .collect();
            let sum: f64 = cells.iter().sum();
            total += sum;
            lum_integral += lum_row * dphi;
            row_w.push(sum);
            cols.push(Discrete::new(&cells));
        }
        let pdf_norm = if total > 0.0 {
            (1.0 / (total * dtheta * dphi)) as f32
        } else {
            0.0
        };
        EnvMap {
            image,
            scale,
            to_world,
            to_local: to_world.inverse(),
            rows: Discrete::new(&row_w),
            cols,
            weights,
            pdf_norm,
            lum_integral,
            radius: 0.0,
        }
    }

    /// Continuous cell coordinates of a local direction: x ∈ [0, W), y ∈ [0, H − 1].
    fn cell_coords(&self, local: Vec3) -> Vec2 {
        let (w, h) = (self.image.width as f32, self.image.height as f32);
        let u = luz_core::simd_math::atan2(local.x, -local.z) * luz_core::INV_TWO_PI - 0.5 / w;
        let u = u - u.floor();
        let v = luz_core::simd_math::acos(local.y.clamp(-1.0, 1.0)) * luz_core::INV_PI;
        Vec2::new((u * w).min(w * (1.0 - f32::EPSILON)), v * (h - 1.0))
    }

    fn local(&self, d: Vec3) -> Option<Vec3> {
        // `transform_vector3` (`TransformExt::vector`'s body) inlined, not an out-of-line call.
        let l = self.to_local.transform_vector3(d).normalize_or_zero();
        (l != Vec3::ZERO && l.is_finite()).then_some(l)
    }

    /// Unscaled bilinear lookup, as Mitsuba 3.
    fn lookup(&self, local: Vec3) -> Rgb {
        self.lookup_at(self.cell_coords(local))
    }

    /// [`EnvMap::lookup`] at cell coordinates.
    fn lookup_at(&self, s: Vec2) -> Rgb {
        self.lookup_cell(self.cell(s))
    }

    /// The cell holding cell coordinates `s` (clamped into the map; NaN to cell 0).
    #[inline]
    fn cell(&self, s: Vec2) -> Cell {
        let (w, h) = (self.image.width as usize, self.image.height as usize);
        // `floor as usize`, clamped, through u32: the same index (negative and NaN to 0, the
        // rest to at most the last column or row) with a cheaper conversion than to 64 bits.
        let i = (s.x.floor().max(0.0) as u32 as usize).min(w - 1);
        let j = (s.y.floor().max(0.0) as u32 as usize).min(h - 2);
        Cell {
            row: j * w,
            i,
            i1: self.next_column(i),
            fx: (s.x - i as f32).clamp(0.0, 1.0),
            fy: (s.y - j as f32).clamp(0.0, 1.0),
        }
    }

    /// The bilinear lookup in cell `c`.
    #[inline]
    fn lookup_cell(&self, c: Cell) -> Rgb {
        let w = self.image.width as usize;
        let (r0, r1) = (&self.image.data[c.row..c.row + w], &self.image.data[c.row + w..c.row + 2 * w]);
        let (fx, fy) = (c.fx, c.fy);
        let top = r0[c.i] * (1.0 - fx) + r0[c.i1] * fx;
        let bottom = r1[c.i] * (1.0 - fx) + r1[c.i1] * fx;
        (top * (1.0 - fy) + bottom * fy).max(Rgb::ZERO)
    }

    /// Solid-angle density of a local direction.
    fn pdf_local(&self, local: Vec3) -> f32 {
        self.pdf_at(self.cell_coords(local))
    }

    /// [`EnvMap::pdf_local`] at cell coordinates.
    fn pdf_at(&self, s: Vec2) -> f32 {
        self.pdf_cell(self.cell(s), s.y)
    }

    /// [`EnvMap::pdf_at`] in cell `c`, which holds cell coordinates (…, `y`).
    #[inline]
    fn pdf_cell(&self, c: Cell, y: f32) -> f32 {
        let h = self.image.height as usize;
        // θ = π·y/(H − 1), as half a turn (the same function as `sample_direction`'s).
        let sin_t = luz_core::simd_math::sin_cos_turns(0.5 * y / (h - 1) as f32).0;
        self.patch_pdf(self.corners_of(c.row, c.i, c.i1), c.fx, c.fy, sin_t)
    }

    /// Column i + 1, wrapped around to column 0 after the last (the map is periodic in φ).
    #[inline]
    fn next_column(&self, i: usize) -> usize {
        if i + 1 == self.image.width as usize { 0 } else { i + 1 }
    }

    /// The four corner weights of cell (i, j): (w00, w10, w01, w11), x then y.
    #[inline]
    fn corners(&self, i: usize, j: usize) -> [f32; 4] {
        let w = self.image.width as usize;
        self.corners_of(j * w, i, self.next_column(i))
    }

    /// [`EnvMap::corners`] of the cell whose top row starts at `row` (j·W), between columns
    /// `i` and `i1` (i + 1, or 0 after the last).
    #[inline]
    fn corners_of(&self, row: usize, i: usize, i1: usize) -> [f32; 4] {
        let w = self.image.width as usize;
        let (r0, r1) = (&self.weights[row..row + w], &self.weights[row + w..row + 2 * w]);
        [r0[i], r0[i1], r1[i], r1[i1]]
    }

    /// Solid-angle density at (fx, fy) in the cell of corner weights `corners`
    /// ([`EnvMap::corners`]), where sin θ = `sin_t`.
    #[inline]
    fn patch_pdf(&self, corners: [f32; 4], fx: f32, fy: f32, sin_t: f32) -> f32 {
        if !(sin_t > 0.0) {
            return 0.0;
        }
        let [w00, w10, w01, w11] = corners;
        let top = w00 + fx * (w10 - w00);
        let bottom = w01 + fx * (w11 - w01);
        let bilinear = (top + fy * (bottom - top)).max(0.0);
        bilinear * self.pdf_norm / sin_t
    }
}

/// A position in the map's grid of cells ([`EnvMap::cell`]).
#[derive(Clone, Copy)]
struct Cell {
    /// Index of the cell's top row's first texel (j·W), its columns (i and i + 1, wrapped), and
    /// the position inside it, each in [0, 1].
    row: usize,
    i: usize,
    i1: usize,
    fx: f32,
    fy: f32,
}

/// A sample of the density on [0, 1] that is linear from `a` at 0 to `b` at 1 (a, b ≥ 0):
/// the inverse of its cdf, in the cancellation-free form of pbrt-v4's `SampleLinear`.
fn sample_linear(u: f32, a: f32, b: f32) -> f32 {
    if !(a + b > 0.0) {
        return u;
    }
    let x = u * (a + b) / (a + (a * a + u * (b * b - a * a)).max(0.0).sqrt());
    if x.is_finite() { x.clamp(0.0, 1.0 - f32::EPSILON) } else { u }
}

/// cos θ at the upper and lower edge of row band `j` (θ = π·j/(H − 1)).
fn band_cos(j: usize, h: usize) -> (f32, f32) {
    let t = |k: usize| (PI * k as f32 / (h - 1) as f32).cos();
    (t(j), if j + 1 == h - 1 { -1.0 } else { t(j + 1) })
}

pub fn create(props: &mut Props) -> Result<Box<dyn Emitter>> {
    let path = props.path("filename")?;
    let scale = props.float("scale", 1.0)?;
    if !(scale >= 0.0 && scale.is_finite()) {
        return Err(props.error("scale", "must be finite and non-negative"));
    }
    let to_world = props.transform_opt("to_world")?.unwrap_or(Mat4::IDENTITY);
    if !(to_world.determinant().abs() > 0.0) {
        return Err(props.error("to_world", "must be invertible"));
    }
    let image = load(&path, false).map_err(|e| Error::at(&props.pos, e))?;
    if image.height < 2 {
        return Err(props.error("filename", "an environment map needs at least 2 rows"));
    }
    // Radiance is texel × scale in f32: finite texels and a finite scale can still overflow.
    let brightest = image.data.iter().fold(0.0f32, |m, c| m.max(c.max_element()));
    if !(brightest * scale).is_finite() {
        return Err(props.error(
            "scale",
            format!(
                "{scale} × the brightest texel ({brightest:e}) overflows float32 (luz computes radiance in single precision)"
            ),
        ));
    }
    let env = EnvMap::new(image, scale, to_world);
    if !((env.lum_integral * scale as f64) as f32).is_finite() {
        return Err(props.error(
            "scale",
            "the map's total emitted power (its luminance integral × scale) overflows float32",
        ));
    }
    Ok(Box::new(env))
}

impl Emitter for EnvMap {
    fn flags(&self) -> EmitterFlags {
        EmitterFlags::INFINITE
    }

    fn set_scene_bounds(&mut self, bounds: Aabb) {
        self.radius = bounds.bounding_sphere().1;
    }

    fn sample_direction(&self, r: &RefPoint, u: Vec2) -> Option<EmitterSample> {
        let rows = self.rows.as_ref()?;
        let (w, h) = (self.image.width as f32, self.image.height as f32);
        let (j, ty) = rows.sample(u.y);
        let (i, tx) = self.cols[j].as_ref()?.sample(u.x);
        // Inside the cell: y from the bilinear patch's linear marginal, x from its conditional.
        let corners = self.corners(i, j);
        let [w00, w10, w01, w11] = corners;
        let fy = sample_linear(ty, w00 + w10, w01 + w11);
        let fx = sample_linear(tx, w00 + fy * (w01 - w00), w10 + fy * (w11 - w10));
        // Cell coordinates (see `cell_coords`): x = i + fx, y = θ/π·(H − 1).
        let (x, y) = (i as f32 + fx, j as f32 + fy);
        // θ = π·y/(H − 1) and φ = 2π(x + ½)/W, in turns.
        let (sin_t, cos_t) = luz_core::simd_math::sin_cos_turns(0.5 * y / (h - 1.0));
        let (sin_p, cos_p) = luz_core::simd_math::sin_cos_turns((x + 0.5) / w);
        let local = Vec3::new(sin_t * sin_p, cos_t, -sin_t * cos_p);
        let d = self.to_world.transform_vector3(local).normalize_or_zero();
        if d == Vec3::ZERO || !d.is_finite() {
            return None;
        }
        // The density at the sampled point: what `pdf_direction` computes from d up to the
        // rounding of the direction.
        let pdf = self.patch_pdf(corners, fx, fy, sin_t);
        if !(pdf > 0.0) || !pdf.is_finite() {
            return None;
        }
        let weight = self.lookup_at(Vec2::new(x, y)) * self.scale / pdf;
        Some(EmitterSample {
            d,
            dist: f32::INFINITY,
            p: r.p,
            n: Vec3::ZERO,
            pdf,
            delta: false,
            weight,
        })
    }

    fn pdf_direction(&self, _r: &RefPoint, hit: &EmitterHit) -> f32 {
        self.local(hit.d).map_or(0.0, |l| self.pdf_local(l))
    }

    fn eval_infinite(&self, d: Vec3) -> Rgb {
        self.local(d)
            .map_or(Rgb::ZERO, |l| self.lookup(l) * self.scale)
    }

    fn eval_infinite_pdf(&self, _r: &RefPoint, d: Vec3) -> (Rgb, f32) {
        match self.local(d) {
            Some(l) => {
                // One cell for both: the lookup and the density share its indices.
                let s = self.cell_coords(l);
                let c = self.cell(s);
                (self.lookup_cell(c) * self.scale, self.pdf_cell(c, s.y))
            }
            None => (Rgb::ZERO, 0.0),
        }
    }

    /// Flux into the scene's bounding sphere: πR²·∫L dω.
    fn power(&self) -> Option<f32> {
        let r = self.radius.max(1e-3) as f64;
        Some((std::f64::consts::PI * r * r * self.lum_integral * self.scale as f64) as f32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 8×4 map with texel (x, y) = (x + 1, y + 1, ½): the values Mitsuba 3.9.1's envmap
    /// returns for these directions are in the asserts.
    fn map() -> EnvMap {
        let mut data = Vec::new();
        for y in 0..4 {
            for x in 0..8 {
                data.push(Vec3::new((x + 1) as f32, (y + 1) as f32, 0.5));
            }
        }
        let image = RgbImage {
            width: 8,
            height: 4,
            data,
        };
        EnvMap::new(image, 1.0, Mat4::IDENTITY)
    }

    /// The lookup and density at cell coordinates `s` written out with 64-bit indices and a
    /// modulo for the wrap-around (the first version's): what the shared [`Cell`] must give,
    /// bit for bit.
    fn reference(m: &EnvMap, s: Vec2) -> (Rgb, f32) {
        let (w, h) = (m.image.width as usize, m.image.height as usize);
        let i = (s.x.floor() as usize).min(w - 1);
        let j = (s.y.floor() as usize).min(h - 2);
        let fx = (s.x - i as f32).clamp(0.0, 1.0);
        let fy = (s.y - j as f32).clamp(0.0, 1.0);
        let texel = |x: usize, y: usize| m.image.data[y * w + x % w];
        let top = texel(i, j) * (1.0 - fx) + texel(i + 1, j) * fx;
        let bottom = texel(i, j + 1) * (1.0 - fx) + texel(i + 1, j + 1) * fx;
        let l = (top * (1.0 - fy) + bottom * fy).max(Rgb::ZERO);
        let at = |x: usize, y: usize| m.weights[y * w + x % w];
        let sin_t = luz_core::simd_math::sin_cos_turns(0.5 * s.y / (h - 1) as f32).0;
        let corners = [at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1)];
        (l, m.patch_pdf(corners, fx, fy, sin_t))
    }

    /// The guide table's search finds what a binary search finds, for distributions with
    /// zero-weight runs (equal cdf entries), at and beside every cdf value, and for u outside
    /// [0, 1) and NaN.
    #[test]
    fn guided_search_is_the_binary_search() {
        let weights: [&[f64]; 5] = [
            &[1.0],
            &[0.0, 0.0, 1.0, 0.0],
            &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 3.0, 1e-9, 2.0],
            &[5.0, 1e-30, 1e-30, 0.0, 7.0, 0.5, 0.25, 0.0],
            &[1e-6; 64],
        ];
        let mut rng = luz_core::rng::Sampler::new(5, 1);
        let mut checked = 0;
        for w in weights {
            let d = Discrete::new(w).expect("some weight");
            let mut us: Vec<f32> = (0..500).map(|_| rng.next_1d()).collect();
            for &c in &d.cdf {
                us.extend([c, c.next_down(), c.next_up()]);
            }
            us.extend([0.0, -0.0, -1.0, 1.0, 2.0, f32::INFINITY, f32::NAN, 1.0 - f32::EPSILON]);
            for u in us {
                let want = d.cdf.partition_point(|&c| c <= u).min(d.cdf.len() - 1);
                assert_eq!(d.search(u), want, "u = {u} in {:?}", d.cdf);
                checked += 1;
            }
        }
        assert!(checked > 2500, "{checked}");
    }

    #[test]
    fn cell_lookups_are_the_reference_bits() {
        let m = map();
        let mut rng = luz_core::rng::Sampler::new(11, 0);
        let mut points: Vec<Vec2> = (0..2000)
            .map(|_| rng.next_2d() * Vec2::new(8.0, 3.0))
            .collect();
        // Edges: the last column (wraps to the first), the poles, outside the grid, NaN.
        points.extend([
            Vec2::new(7.999, 0.0),
            Vec2::new(7.5, 3.0),
            Vec2::new(0.0, 2.9999),
            Vec2::new(-0.5, -1.0),
            Vec2::new(9.0, 4.0),
            Vec2::new(1e20, 1e20),
            Vec2::new(f32::NAN, 1.5),
            Vec2::new(2.5, f32::NAN),
        ]);
        for s in points {
            let (l, pdf) = reference(&m, s);
            let c = m.cell(s);
            assert!(c.i < 8 && c.i1 < 8 && c.row <= 2 * 8, "{s}");
            assert_eq!(m.lookup_cell(c).to_array().map(f32::to_bits), l.to_array().map(f32::to_bits), "{s}");
            assert_eq!(m.pdf_cell(c, s.y).to_bits(), pdf.to_bits(), "{s}");
            assert_eq!(m.pdf_at(s).to_bits(), pdf.to_bits(), "{s}");
        }
    }

    /// A scene whose one light at infinity is a map answers escaped rays from that one
    /// emitter with the bits of the sum over its lights (alone, beside a finite light, and
    /// beside a constant: the sum itself).
    #[test]
    fn a_lone_map_answers_with_the_bits_of_the_sum() {
        use crate::test_lights::{Lamp, summed};
        let r = RefPoint {
            p: Vec3::new(0.5, 1.0, -0.25),
            n: Vec3::Y,
        };
        let mut rng = luz_core::rng::Sampler::new(13, 2);
        let mut checked = 0;
        for k in 0..3 {
            let mut emitters: Vec<Box<dyn Emitter>> = vec![Box::new(map())];
            if k == 1 {
                emitters.insert(0, Box::new(Lamp(2.0)));
            }
            if k == 2 {
                emitters.push(Box::new(crate::constant::Constant::new(Vec3::splat(0.5))));
            }
            let scene = luz_core::scene::Scene::new(Vec::new(), emitters);
            for _ in 0..200 {
                let d = luz_core::sampling::square_to_uniform_sphere(rng.next_2d());
                let (l, pdf) = scene.environment(&r, d);
                let (want_l, want_pdf) = summed(&scene, &r, d);
                assert_eq!(l.to_array().map(f32::to_bits), want_l.to_array().map(f32::to_bits));
                assert_eq!(pdf.to_bits(), want_pdf.to_bits(), "{d}");
                let lr = scene.environment_radiance(d);
                assert_eq!(lr.to_array().map(f32::to_bits), want_l.to_array().map(f32::to_bits));
                assert!(l.max_element() > 0.0 && pdf > 0.0);
                checked += 1;
            }
        }
        assert_eq!(checked, 600);
    }

    #[test]
    fn lookup_matches_mitsuba() {
        let m = map();
        // Directions and Mitsuba 3.9.1 `eval` results (scalar_rgb), from validation/.venv.
        let cases = [
            ([0.0, 1.0, 0.0], [0.0, 1.0]),
            ([0.0, -1.0, 0.0], [0.0, 4.0]),
        ];
        for (d, [_, g]) in cases {
            let v = m.eval_infinite(Vec3::from(d));
            assert!((v.y - g).abs() < 1e-5, "{d:?}: {v}");
        }
        // u = 0 (direction −z) lies midway between the centres of columns 7 and 0 (values 8
        // and 1); on the horizon v = ½, midway between rows 1 and 2 (values 2 and 3).
        let v = m.eval_infinite(Vec3::new(0.0, 0.0, -1.0));
        assert!((v.x - 4.5).abs() < 1e-4 && (v.y - 2.5).abs() < 1e-4, "{v}");
        // +x: u = ¼, so u·W − ½ = 1.5: midway between columns 1 and 2 (values 2 and 3).
        let v = m.eval_infinite(Vec3::new(1.0, 0.0, 0.0));
        assert!((v.x - 2.5).abs() < 1e-4, "{v}");
    }

    #[test]
    fn pdf_integrates_to_one_and_matches_samples() {
        let m = map();
        let r = RefPoint {
            p: Vec3::ZERO,
            n: Vec3::ZERO,
        };
        // Midpoint rule in (cosθ, φ).
        let (nc, np) = (400, 800);
        let mut total = 0.0f64;
        for a in 0..nc {
            for b in 0..np {
                let c = 1.0 - 2.0 * (a as f32 + 0.5) / nc as f32;
                let phi = 2.0 * PI * (b as f32 + 0.5) / np as f32;
                let s = (1.0 - c * c).sqrt();
                let d = Vec3::new(s * phi.cos(), c, s * phi.sin());
                let hit = EmitterHit {
                    d,
                    dist: f32::INFINITY,
                    p: Vec3::ZERO,
                    n: Vec3::ZERO,
                };
                total += m.pdf_direction(&r, &hit) as f64;
            }
        }
        total *= 4.0 * std::f64::consts::PI / (nc * np) as f64;
        assert!((total - 1.0).abs() < 2e-3, "∫pdf = {total}");
        let mut rng = luz_core::rng::Sampler::new(7, 0);
        for _ in 0..10_000 {
            let s = m.sample_direction(&r, rng.next_2d()).expect("a sample");
            let hit = EmitterHit {
                d: s.d,
                dist: s.dist,
                p: s.p,
                n: s.n,
            };
            let p = m.pdf_direction(&r, &hit);
            assert!((p / s.pdf - 1.0).abs() < 1e-3, "{} vs {}", p, s.pdf);
            let l = m.eval_infinite(s.d);
            assert!(((s.weight * s.pdf - l).abs()).max_element() < 1e-3 * l.max_element());
        }
    }
}
