//! STUB (lead's scratch branch): scalar per lane, replaced by the lgeo helper's code.

use super::*;
use crate::bsdf::BsdfSample;
use crate::geometry::{Frame, Ray};
use crate::scene::{Hit, Scene};
use glam::Vec2;

pub struct Interaction8 {
    pub p: V3x8,
    pub ng: V3x8,
    pub frame: Frame8,
    pub wi: V3x8,
    pub wi_local: V3x8,
    pub wi_ng: f32x8,
    pub instance: [u32; LANES],
}

impl Scene {
    pub fn lanes_flat(&self) -> bool {
        true
    }
    pub fn interactions8(&self, d: &V3x8, hits: &[Hit; LANES], mask: Mask) -> Interaction8 {
        let mut p = [Vec3::ZERO; LANES];
        let mut ng = p;
        let mut wi = p;
        let mut wl = p;
        let mut fr = [Frame {
            s: Vec3::X,
            t: Vec3::Y,
            n: Vec3::Z,
        }; LANES];
        let mut wng = [0.0f32; LANES];
        let mut instance = [0u32; LANES];
        for k in lanes_of(mask) {
            let ray = Ray::new(Vec3::ZERO, d.lane(k));
            let si = self.interaction(&ray, &hits[k]);
            p[k] = si.p;
            ng[k] = si.ng;
            fr[k] = si.frame;
            wi[k] = si.wi;
            wl[k] = si.wi_local;
            wng[k] = si.wi.dot(si.ng);
            instance[k] = si.instance;
        }
        Interaction8 {
            p: V3x8::from_lanes(&p),
            ng: V3x8::from_lanes(&ng),
            frame: Frame8::from_lanes(&fr),
            wi: V3x8::from_lanes(&wi),
            wi_local: V3x8::from_lanes(&wl),
            wi_ng: f32x8::from(wng),
            instance,
        }
    }
}

fn frame_of(f: &Frame8, k: usize) -> Frame {
    Frame {
        s: f.s.lane(k),
        t: f.t.lane(k),
        n: f.n.lane(k),
    }
}

fn sample_of(s: &BsdfSample8, k: usize) -> BsdfSample {
    BsdfSample {
        wo: s.wo.lane(k),
        weight: s.weight.lane(k),
        pdf: lane(s.pdf, k),
        eta: lane(s.eta, k),
        lobe: crate::bsdf::BsdfFlags(s.lobe.to_array()[k]),
    }
}

impl Interaction8 {
    pub fn spawn_origin8(&self, wo: V3x8) -> V3x8 {
        let o: [Vec3; LANES] = std::array::from_fn(|k| {
            crate::geometry::offset_origin(self.p.lane(k), self.ng.lane(k), wo.lane(k))
        });
        V3x8::from_lanes(&o)
    }
    pub fn abs_cos8(&self, wo: V3x8) -> f32x8 {
        f32x8::from(std::array::from_fn::<f32, LANES, _>(|k| {
            wo.lane(k).dot(self.frame.n.lane(k)).abs()
        }))
    }
    fn consistent(&self, k: usize, wo_l: Vec3, wo: Vec3) -> bool {
        let geo = lane(self.wi_ng, k) * wo.dot(self.ng.lane(k));
        let sh = self.wi_local.lane(k).z * wo_l.z;
        geo * sh > 0.0
    }
    pub fn eval_pdf_sample8(
        &self,
        kern: &LaneKernels,
        params: &Params8,
        wo: V3x8,
        u1: f32x8,
        u2: (f32x8, f32x8),
        mask: Mask,
    ) -> (Value8, BsdfSample8) {
        let wo_l = self.frame.to_local(wo);
        let mut ok = 0u8;
        for k in lanes_of(mask) {
            if self.consistent(k, wo_l.lane(k), wo.lane(k)) {
                ok |= 1 << k;
            }
        }
        let ((f, pdf), s) = (kern.eval_pdf_sample)(params, self.wi_local, wo_l, u1, u2, mask);
        let keep = lane_mask(ok);
        (
            (
                V3x8::select(keep, f, V3x8::ZERO),
                keep.select(pdf, f32x8::ZERO),
            ),
            s,
        )
    }
    pub fn sample8(
        &self,
        kern: &LaneKernels,
        params: &Params8,
        u1: f32x8,
        u2: (f32x8, f32x8),
        mask: Mask,
    ) -> BsdfSample8 {
        (kern.sample)(params, self.wi_local, u1, u2, mask)
    }
    pub fn sample_to_world8(&self, s: &BsdfSample8) -> (V3x8, Mask) {
        let mut out = [Vec3::ZERO; LANES];
        let mut kept = 0u8;
        for k in lanes_of(s.valid) {
            let b = sample_of(s, k);
            if !(b.pdf > 0.0) || !crate::simd_math::all_finite(b.weight) {
                continue;
            }
            let wo = frame_of(&self.frame, k).to_world(b.wo);
            if !self.consistent(k, b.wo, wo) {
                continue;
            }
            out[k] = wo;
            kept |= 1 << k;
        }
        (V3x8::from_lanes(&out), kept)
    }
}

pub fn segment8(p: V3x8, n: V3x8, target: V3x8, target_n: V3x8) -> (V3x8, V3x8, f32x8) {
    let mut o = [Vec3::ZERO; LANES];
    let mut d = o;
    let mut t = [0.0f32; LANES];
    for k in 0..LANES {
        let r = crate::interaction::spawn_ray_between(
            p.lane(k),
            n.lane(k),
            target.lane(k),
            target_n.lane(k),
        );
        o[k] = r.o;
        d[k] = r.d;
        t[k] = r.tmax;
    }
    let _ = Vec2::ZERO;
    (V3x8::from_lanes(&o), V3x8::from_lanes(&d), f32x8::from(t))
}
