//! Eight paths at once: the structure-of-arrays types of the lane renderer.
//!
//! The lane renderer (`luz_render::lanes`) runs eight samples of a tile in lock step, one per
//! lane, where a scene's every surface, BSDF and emitter has an eight-lane form. Every lane
//! computes what the one-path loop computes for its sample, operation for operation in the
//! same order, so the same bits: an image rendered in lanes is the image of the scalar loop.
//! A lane's arithmetic is therefore written as the scalar code's, lane by lane (no reassociated
//! sums, no fused multiply-adds where the scalar code has none): each kernel is tested against
//! its scalar counterpart bit for bit.
//!
//! Conventions are the scalar code's (ARCHITECTURE.md): `wi` points towards the previous
//! vertex, `wo` towards the next; BSDF values exclude the cosine; pdfs are per unit solid angle.
//! A lane mask is a `u8`, bit k for lane k; lanes outside a mask hold unspecified (finite or
//! not) values that no caller reads.

use crate::Rgb;
use crate::geometry::Frame;
use glam::Vec3;
use std::ops::{Add, Mul, Neg, Sub};
pub use wide::{f32x8, u32x8};

mod flat;
mod light;
mod sampling;
mod sphere;
mod stream;
pub use flat::*;
pub use light::*;
pub use sampling::*;
pub(crate) use sphere::*;
pub use stream::*;

pub const LANES: usize = 8;

/// Lane mask: bit k set for lane k.
pub type Mask = u8;

/// Every lane.
pub const ALL: Mask = 0xff;

/// Iterates the lanes of a mask, lowest first.
#[inline(always)]
pub fn lanes_of(mut m: Mask) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        if m == 0 {
            return None;
        }
        // (`& 7`: the compiler then knows k < 8, and drops the bounds checks of lane arrays.)
        let k = (m.trailing_zeros() & 7) as usize;
        m &= m - 1;
        Some(k)
    })
}

/// The mask of the lanes whose `f32x8` mask lane is set (all bits, as a comparison gives).
#[inline(always)]
pub fn mask_of(m: f32x8) -> Mask {
    m.to_bitmask() as Mask
}

/// An `f32x8` comparison mask of the lanes in `m`: each lane's bit tested in vector.
#[inline(always)]
pub fn lane_mask(m: Mask) -> f32x8 {
    let bits = u32x8::from([1, 2, 4, 8, 16, 32, 64, 128]);
    f32x8::from_bits((u32x8::splat(m as u32) & bits).simd_eq(bits))
}

/// Lane k of an `f32x8`.
#[inline(always)]
pub fn lane(v: f32x8, k: usize) -> f32 {
    v.to_array()[k]
}

/// Eight 3-vectors, one per lane.
#[derive(Clone, Copy, Debug, Default)]
pub struct V3x8 {
    pub x: f32x8,
    pub y: f32x8,
    pub z: f32x8,
}

/// Eight RGB triples.
pub type Rgb8 = V3x8;

impl V3x8 {
    pub const ZERO: V3x8 = V3x8 {
        x: f32x8::ZERO,
        y: f32x8::ZERO,
        z: f32x8::ZERO,
    };
    pub const ONE: V3x8 = V3x8 {
        x: f32x8::ONE,
        y: f32x8::ONE,
        z: f32x8::ONE,
    };

    #[inline(always)]
    pub fn new(x: f32x8, y: f32x8, z: f32x8) -> Self {
        V3x8 { x, y, z }
    }

    /// `v` in every lane.
    #[inline(always)]
    pub fn splat(v: Vec3) -> Self {
        V3x8::new(f32x8::splat(v.x), f32x8::splat(v.y), f32x8::splat(v.z))
    }

    /// Lane k is `v[k]`.
    #[inline(always)]
    pub fn from_lanes(v: &[Vec3; LANES]) -> Self {
        V3x8::new(
            f32x8::from(std::array::from_fn::<f32, LANES, _>(|k| v[k].x)),
            f32x8::from(std::array::from_fn::<f32, LANES, _>(|k| v[k].y)),
            f32x8::from(std::array::from_fn::<f32, LANES, _>(|k| v[k].z)),
        )
    }

    /// Every lane's vector.
    #[inline(always)]
    pub fn to_lanes(&self) -> [Vec3; LANES] {
        let (x, y, z) = (self.x.to_array(), self.y.to_array(), self.z.to_array());
        std::array::from_fn(|k| Vec3::new(x[k], y[k], z[k]))
    }

    /// Lane k's vector.
    #[inline(always)]
    pub fn lane(&self, k: usize) -> Vec3 {
        Vec3::new(lane(self.x, k), lane(self.y, k), lane(self.z, k))
    }

    /// Sets lane k to `v`.
    #[inline(always)]
    pub fn set_lane(&mut self, k: usize, v: Vec3) {
        let (mut x, mut y, mut z) = (self.x.to_array(), self.y.to_array(), self.z.to_array());
        x[k] = v.x;
        y[k] = v.y;
        z[k] = v.z;
        *self = V3x8::new(x.into(), y.into(), z.into());
    }

    /// Lane by lane, `(x·x' + y·y') + z·z'`: glam's order, so [`Vec3::dot`]'s bits.
    #[inline(always)]
    pub fn dot(self, o: V3x8) -> f32x8 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// [`Vec3::cross`]'s formula lane by lane.
    #[inline(always)]
    pub fn cross(self, o: V3x8) -> V3x8 {
        V3x8::new(
            self.y * o.z - o.y * self.z,
            self.z * o.x - o.z * self.x,
            self.x * o.y - o.x * self.y,
        )
    }

    #[inline(always)]
    pub fn length_squared(self) -> f32x8 {
        self.dot(self)
    }

    /// Lane by lane, `t` where `m` is set, `f` elsewhere.
    #[inline(always)]
    pub fn select(m: f32x8, t: V3x8, f: V3x8) -> V3x8 {
        V3x8::new(m.select(t.x, f.x), m.select(t.y, f.y), m.select(t.z, f.z))
    }

    /// The largest component, lane by lane (`Vec3::max_element`'s: max(max(x, y), z)).
    #[inline(always)]
    pub fn max_element(self) -> f32x8 {
        self.x.max(self.y).max(self.z)
    }
}

impl Add for V3x8 {
    type Output = V3x8;
    #[inline(always)]
    fn add(self, o: V3x8) -> V3x8 {
        V3x8::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl Sub for V3x8 {
    type Output = V3x8;
    #[inline(always)]
    fn sub(self, o: V3x8) -> V3x8 {
        V3x8::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl Mul for V3x8 {
    type Output = V3x8;
    #[inline(always)]
    fn mul(self, o: V3x8) -> V3x8 {
        V3x8::new(self.x * o.x, self.y * o.y, self.z * o.z)
    }
}

impl Mul<f32x8> for V3x8 {
    type Output = V3x8;
    #[inline(always)]
    fn mul(self, s: f32x8) -> V3x8 {
        V3x8::new(self.x * s, self.y * s, self.z * s)
    }
}

impl Mul<V3x8> for f32x8 {
    type Output = V3x8;
    #[inline(always)]
    fn mul(self, v: V3x8) -> V3x8 {
        V3x8::new(self * v.x, self * v.y, self * v.z)
    }
}

impl Neg for V3x8 {
    type Output = V3x8;
    #[inline(always)]
    fn neg(self) -> V3x8 {
        V3x8::new(-self.x, -self.y, -self.z)
    }
}

/// Eight orthonormal frames ([`Frame`] lane by lane).
#[derive(Clone, Copy, Debug, Default)]
pub struct Frame8 {
    pub s: V3x8,
    pub t: V3x8,
    pub n: V3x8,
}

impl Frame8 {
    /// Lane k is `f[k]`.
    #[inline(always)]
    pub fn from_lanes(f: &[Frame; LANES]) -> Self {
        Frame8 {
            s: V3x8::from_lanes(&f.map(|f| f.s)),
            t: V3x8::from_lanes(&f.map(|f| f.t)),
            n: V3x8::from_lanes(&f.map(|f| f.n)),
        }
    }

    /// [`Frame::to_local`] lane by lane.
    #[inline(always)]
    pub fn to_local(&self, v: V3x8) -> V3x8 {
        V3x8::new(v.dot(self.s), v.dot(self.t), v.dot(self.n))
    }

    /// [`Frame::to_world`] lane by lane: `(s·x + t·y) + n·z`.
    #[inline(always)]
    pub fn to_world(&self, v: V3x8) -> V3x8 {
        self.s * v.x + self.t * v.y + self.n * v.z
    }
}

/// A BSDF's eight-lane form ([`crate::bsdf::Bsdf::lanes`]): the model's kernels, shared by all
/// its instances, and this instance's parameters (what the kernels read per lane, e.g. a
/// diffuse surface's constant reflectance in `params[0..3]`).
#[derive(Clone, Copy)]
pub struct LaneBsdf {
    pub kernels: &'static LaneKernels,
    pub params: [f32; 4],
}

/// Eight lanes' parameters: lane k holds the `params` of lane k's [`LaneBsdf`].
#[derive(Clone, Copy, Debug, Default)]
pub struct Params8(pub [f32x8; 4]);

impl Params8 {
    /// Sets lane k's parameters.
    #[inline(always)]
    pub fn set_lane(&mut self, k: usize, p: [f32; 4]) {
        for (c, v) in self.0.iter_mut().zip(p) {
            let mut a = c.to_array();
            a[k] = v;
            *c = a.into();
        }
    }
}

/// A model's sample in the shading frame, lane by lane (a [`crate::bsdf::BsdfSample`] per lane
/// of `valid`; the other lanes' fields are unspecified).
#[derive(Clone, Copy, Debug, Default)]
pub struct BsdfSample8 {
    pub wo: V3x8,
    pub weight: Rgb8,
    pub pdf: f32x8,
    pub eta: f32x8,
    /// The lobe's [`crate::bsdf::BsdfFlags`] bits.
    pub lobe: u32x8,
    /// The lanes whose model returned `Some`.
    pub valid: Mask,
}

/// A kernel's `(f, pdf)` at a given direction, lane by lane.
pub type Value8 = (Rgb8, f32x8);

/// [`LaneKernels::eval_pdf_sample`]'s type.
pub type EvalPdfSample8 = fn(
    params: &Params8,
    wi: V3x8,
    wo: V3x8,
    u1: f32x8,
    u2: (f32x8, f32x8),
    mask: Mask,
) -> (Value8, BsdfSample8);

/// The kernels of a BSDF model over eight lanes of local directions. For each lane k in `mask`
/// a kernel returns the bits of the model's scalar method for lane k's parameters and inputs
/// (`wi`, `wo` local, with `wi.z` the side the interaction puts the viewer on); it may compute
/// the other lanes too, whose results no caller reads.
pub struct LaneKernels {
    /// [`crate::bsdf::Bsdf::eval_pdf_sample`]: `(f, pdf)` at `wo` (zero where the scalar method
    /// gives zero) and the sample for `u1`, `u2`, which must have [`LaneKernels::sample`]'s bits
    /// (the loop calls this one for lanes that need only the sample, too).
    pub eval_pdf_sample: EvalPdfSample8,
    /// [`crate::bsdf::Bsdf::sample`].
    pub sample:
        fn(params: &Params8, wi: V3x8, u1: f32x8, u2: (f32x8, f32x8), mask: Mask) -> BsdfSample8,
}

/// A constant colour as the first three of a [`LaneBsdf`]'s parameters.
pub fn rgb_params(c: Rgb) -> [f32; 4] {
    [c.x, c.y, c.z, 0.0]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lane_vectors_round_trip_and_match_glam() {
        let a: [Vec3; LANES] = std::array::from_fn(|k| {
            Vec3::new(
                k as f32 * 0.37 - 1.1,
                0.3 / (k as f32 + 1.0),
                2.0f32.powi(k as i32 - 3),
            )
        });
        let b: [Vec3; LANES] = std::array::from_fn(|k| {
            Vec3::new(0.9 - k as f32 * 0.21, (k as f32).sin(), -0.7 * k as f32)
        });
        let (va, vb) = (V3x8::from_lanes(&a), V3x8::from_lanes(&b));
        assert_eq!(va.to_lanes(), a);
        let dot = va.dot(vb).to_array();
        let cross = va.cross(vb).to_lanes();
        for k in 0..LANES {
            assert_eq!(dot[k].to_bits(), a[k].dot(b[k]).to_bits());
            assert_eq!(cross[k], a[k].cross(b[k]));
            assert_eq!(va.lane(k), a[k]);
        }
        let f = Frame::from_normal(b[3].normalize());
        let f8 = Frame8::from_lanes(&[f; LANES]);
        let (l, w) = (f8.to_local(va).to_lanes(), f8.to_world(va).to_lanes());
        for k in 0..LANES {
            assert_eq!(l[k], f.to_local(a[k]));
            assert_eq!(w[k], f.to_world(a[k]));
        }
    }

    #[test]
    fn masks_convert_both_ways() {
        for m in [0u8, 1, 0x80, 0xa5, 0xff] {
            assert_eq!(mask_of(lane_mask(m)), m);
            assert_eq!(lanes_of(m).count(), m.count_ones() as usize);
            assert!(lanes_of(m).all(|k| m >> k & 1 == 1));
        }
    }
}
