//! Rays, orthonormal frames, bounding boxes and robust ray origins.

use glam::{Mat4, Vec3, Vec3A};

#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub o: Vec3,
    /// Unit length.
    pub d: Vec3,
    pub tmax: f32,
}

impl Ray {
    pub fn new(o: Vec3, d: Vec3) -> Self {
        Ray {
            o,
            d,
            tmax: f32::INFINITY,
        }
    }
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + t * self.d
    }
}

/// Orthonormal frame; `n` is the local z axis.
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    pub s: Vec3,
    pub t: Vec3,
    pub n: Vec3,
}

impl Frame {
    /// Frame around a unit normal (Duff et al. 2017, "Building an Orthonormal Basis, Revisited").
    pub fn from_normal(n: Vec3) -> Self {
        let sign = 1.0f32.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        let s = Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
        let t = Vec3::new(b, sign + n.y * n.y * a, -n.y);
        Frame { s, t, n }
    }
    /// Frame with `n` as z and `s` made orthogonal to it (Gram–Schmidt); falls back to
    /// [`Frame::from_normal`] when `s` is parallel to `n`.
    pub fn from_normal_tangent(n: Vec3, s: Vec3) -> Self {
        let s = s - n * n.dot(s);
        let len2 = s.length_squared();
        if !(len2 > 1e-12) {
            return Self::from_normal(n);
        }
        let s = s * (1.0 / len2.sqrt());
        Frame {
            s,
            t: n.cross(s),
            n,
        }
    }
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.s), v.dot(self.t), v.dot(self.n))
    }
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        self.s * v.x + self.t * v.y + self.n * v.z
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    pub const EMPTY: Aabb = Aabb {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };
    pub fn from_points(points: &[Vec3]) -> Self {
        points.iter().fold(Self::EMPTY, |b, &p| b.expand(p))
    }
    pub fn expand(self, p: Vec3) -> Self {
        Aabb {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }
    pub fn union(self, o: Aabb) -> Self {
        Aabb {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }
    pub fn is_empty(&self) -> bool {
        !(self.min.x <= self.max.x && self.min.y <= self.max.y && self.min.z <= self.max.z)
    }
    /// Bounding sphere (centre, radius) of the box.
    pub fn bounding_sphere(&self) -> (Vec3, f32) {
        if self.is_empty() {
            return (Vec3::ZERO, 0.0);
        }
        let c = 0.5 * (self.min + self.max);
        (c, (self.max - c).length())
    }
}

/// Relative size of the offset that moves a spawned ray off its surface: 2^-19 of the largest
/// coordinate magnitude, about 16 ulps of f32 at any scale. Hit points are reconstructed from
/// barycentrics or reprojected onto analytic surfaces, so their own error is a few ulps of the
/// coordinates (pbrt-v4 §6.8), and this keeps rays clean far from the origin.
pub(crate) const OFFSET_SCALE: f32 = 1.0 / 524_288.0;

/// Offset distance for a point: proportional to its float magnitude, never below 2^-19.
#[inline]
pub fn offset_distance(p: Vec3) -> f32 {
    offset_of_magnitude(p.abs().max_element())
}

/// The offset distance of a point whose largest coordinate magnitude is `m`.
#[inline(always)]
fn offset_of_magnitude(m: f32) -> f32 {
    (1.0 + m) * OFFSET_SCALE
}

/// Moves `p` off the surface with geometric normal `ng` to the side `d` points into.
#[inline]
pub fn offset_origin(p: Vec3, ng: Vec3, d: Vec3) -> Vec3 {
    let off = offset_distance(p) * ng;
    if d.dot(ng) >= 0.0 { p + off } else { p - off }
}

/// [`offset_origin`] in 16-byte vectors: the same arithmetic lane by lane (so the same bits),
/// in fewer instructions where the caller computes in `Vec3A` too.
#[inline]
pub fn offset_origin_a(p: Vec3A, ng: Vec3A, d: Vec3A) -> Vec3A {
    let off = offset_of_magnitude(p.abs().max_element()) * ng;
    if d.dot(ng) >= 0.0 { p + off } else { p - off }
}

/// Applies an affine transform to a point, a vector and a normal.
pub trait TransformExt {
    fn point(&self, p: Vec3) -> Vec3;
    fn vector(&self, v: Vec3) -> Vec3;
    /// Transforms a normal by the inverse transpose; the result is normalized.
    fn normal(&self, n: Vec3) -> Vec3;
}

impl TransformExt for Mat4 {
    fn point(&self, p: Vec3) -> Vec3 {
        self.transform_point3(p)
    }
    fn vector(&self, v: Vec3) -> Vec3 {
        self.transform_vector3(v)
    }
    fn normal(&self, n: Vec3) -> Vec3 {
        self.inverse().transpose().transform_vector3(n).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_is_orthonormal_for_all_octants() {
        for &n in &[
            Vec3::Z,
            -Vec3::Z,
            Vec3::X,
            Vec3::new(0.3, -0.5, 0.8).normalize(),
            Vec3::new(-1e-8, 0.0, -1.0).normalize(),
        ] {
            let f = Frame::from_normal(n);
            assert!((f.s.length() - 1.0).abs() < 1e-5 && (f.t.length() - 1.0).abs() < 1e-5);
            assert!(
                f.s.dot(f.t).abs() < 1e-5 && f.s.dot(n).abs() < 1e-5 && f.t.dot(n).abs() < 1e-5
            );
            assert!(f.s.cross(f.t).dot(n) > 0.999, "right-handed");
            let v = Vec3::new(0.2, 0.7, -0.1);
            assert!((f.to_world(f.to_local(v)) - v).length() < 1e-5);
        }
    }

    #[test]
    fn offset_scales_with_magnitude() {
        let near = offset_distance(Vec3::ZERO);
        let far = offset_distance(Vec3::new(2e4, 0.0, 0.0));
        assert!(near > 0.0 && far > 1e4 * near * 0.9);
        // Far from the origin the offset still spans several ulps.
        let p = Vec3::new(2e4, 1.0, 0.0);
        let q = offset_origin(p, Vec3::X, Vec3::X);
        assert!(q.x > p.x);
    }
}
