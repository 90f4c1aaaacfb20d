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
//! Sampling: the W × (H − 1) cells between texel centres get probabilities proportional to
//! the mean luminance of their four corners times their solid angle (Δφ·Δcosθ); within a cell,
//! φ and cosθ are uniform, so the solid-angle density is constant on each cell (a 2D
//! piecewise-constant distribution: marginal over rows, conditional over columns; pbrt-v4 §A.5).

use glam::{Mat4, Vec2, Vec3};
use luz_core::emitter::{Emitter, EmitterFlags, EmitterHit, EmitterSample, RefPoint};
use luz_core::geometry::{Aabb, TransformExt};
use luz_core::props::{Error, Props, Result};
use luz_core::{PI, Rgb, luminance};
use luz_textures::image::{RgbImage, load};

/// A discrete distribution with its running sums (last entry exactly 1).
struct Discrete {
    pmf: Vec<f32>,
    cdf: Vec<f32>,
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
        Some(Discrete {
            pmf: w.iter().map(|x| (x / total) as f32).collect(),
            cdf,
        })
    }

    /// The index whose interval holds `u`, and `u` rescaled to [0, 1) within it.
    fn sample(&self, u: f32) -> (usize, f32) {
        let i = self
            .cdf
            .partition_point(|&c| c <= u)
            .min(self.cdf.len() - 1);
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
    /// Per row band j: cos θ at its upper and lower edge ([`band_cos`]), and 1 / its cells'
    /// solid angle (0 for a band of no area), so that sampling and densities take no cosine.
    bands: Vec<(f32, f32)>,
    inv_cell_area: Vec<f32>,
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
        for j in 0..h - 1 {
            let dcos = band_cos(j, h).0 as f64 - band_cos(j, h).1 as f64;
            let cells: Vec<f64> = (0..w)
                .map(|i| {
                    let mean =
                        0.25 * (lum(i, j) + lum(i + 1, j) + lum(i, j + 1) + lum(i + 1, j + 1));
                    mean * dcos.max(0.0)
                })
                .collect();
            let sum: f64 = cells.iter().sum();
            lum_integral += sum * dphi;
            row_w.push(sum);
            cols.push(Discrete::new(&cells));
        }
        let bands: Vec<(f32, f32)> = (0..h - 1).map(|j| band_cos(j, h)).collect();
        let inv_cell_area = bands
            .iter()
            .map(|&(c0, c1)| {
                let area = (2.0 * PI / w as f32) * (c0 - c1);
                if area > 0.0 { 1.0 / area } else { 0.0 }
            })
            .collect();
        EnvMap {
            image,
            scale,
            to_world,
            to_local: to_world.inverse(),
            rows: Discrete::new(&row_w),
            cols,
            bands,
            inv_cell_area,
            lum_integral,
            radius: 0.0,
        }
    }

    fn texel(&self, x: usize, y: usize) -> Rgb {
        let w = self.image.width as usize;
        self.image.data[y * w + x % w]
    }

    /// Continuous cell coordinates of a local direction: x ∈ [0, W), y ∈ [0, H − 1].
    fn cell_coords(&self, local: Vec3) -> Vec2 {
        let (w, h) = (self.image.width as f32, self.image.height as f32);
        let u = local.x.atan2(-local.z) * luz_core::INV_TWO_PI - 0.5 / w;
        let u = u - u.floor();
        let v = local.y.clamp(-1.0, 1.0).acos() * luz_core::INV_PI;
        Vec2::new((u * w).min(w * (1.0 - f32::EPSILON)), v * (h - 1.0))
    }

    fn local(&self, d: Vec3) -> Option<Vec3> {
        let l = self.to_local.vector(d).normalize_or_zero();
        (l != Vec3::ZERO && l.is_finite()).then_some(l)
    }

    /// Unscaled bilinear lookup, as Mitsuba 3.
    fn lookup(&self, local: Vec3) -> Rgb {
        self.lookup_at(self.cell_coords(local))
    }

    /// [`EnvMap::lookup`] at cell coordinates.
    fn lookup_at(&self, s: Vec2) -> Rgb {
        let (w, h) = (self.image.width as usize, self.image.height as usize);
        let i = (s.x.floor() as usize).min(w - 1);
        let j = (s.y.floor() as usize).min(h - 2);
        let fx = (s.x - i as f32).clamp(0.0, 1.0);
        let fy = (s.y - j as f32).clamp(0.0, 1.0);
        let top = self.texel(i, j) * (1.0 - fx) + self.texel(i + 1, j) * fx;
        let bottom = self.texel(i, j + 1) * (1.0 - fx) + self.texel(i + 1, j + 1) * fx;
        (top * (1.0 - fy) + bottom * fy).max(Rgb::ZERO)
    }

    /// Solid-angle density of a local direction.
    fn pdf_local(&self, local: Vec3) -> f32 {
        self.pdf_at(self.cell_coords(local))
    }

    /// [`EnvMap::pdf_local`] at cell coordinates.
    fn pdf_at(&self, s: Vec2) -> f32 {
        let Some(rows) = &self.rows else {
            return 0.0;
        };
        let (w, h) = (self.image.width as usize, self.image.height as usize);
        let i = (s.x.floor() as usize).min(w - 1);
        let j = (s.y.floor() as usize).min(h - 2);
        self.cell_pdf(rows, i, j)
    }

    /// Solid-angle density of cell (i, j): its probability over its solid angle.
    #[inline]
    fn cell_pdf(&self, rows: &Discrete, i: usize, j: usize) -> f32 {
        match &self.cols[j] {
            Some(cols) => rows.pmf[j] * cols.pmf[i] * self.inv_cell_area[j],
            None => 0.0,
        }
    }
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
        let (c0, c1) = self.bands[j];
        let cos_t = (c0 - ty * (c0 - c1)).clamp(-1.0, 1.0);
        let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
        // Cell coordinates of the sample (see `cell_coords`): x = i + tx, y = θ/π·(H − 1).
        let x = i as f32 + tx;
        let (sin_p, cos_p) = (2.0 * PI * (x + 0.5) / w).sin_cos();
        let local = Vec3::new(sin_t * sin_p, cos_t, -sin_t * cos_p);
        let d = self.to_world.vector(local).normalize_or_zero();
        if d == Vec3::ZERO || !d.is_finite() {
            return None;
        }
        // The sampled cell's density: what `pdf_direction` computes from d, except where
        // rounding moves d across a cell border (measure zero).
        let pdf = self.cell_pdf(rows, i, j);
        if !(pdf > 0.0) {
            return None;
        }
        let y = cos_t.acos() * luz_core::INV_PI * (h - 1.0);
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
                let cell = self.cell_coords(l);
                (self.lookup_at(cell) * self.scale, self.pdf_at(cell))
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
