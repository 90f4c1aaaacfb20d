//! STUB (lead's scratch branch): scalar per lane, replaced by the llight helper's code.

use super::*;
use crate::emitter::RefPoint;
use crate::scene::Scene;
use glam::Vec2;

pub struct EmitterSample8 {
    pub d: V3x8,
    pub dist: f32x8,
    pub p: V3x8,
    pub n: V3x8,
    pub pdf: f32x8,
    pub weight: Rgb8,
    pub valid: Mask,
}

impl Scene {
    pub fn lanes_emitters(&self) -> bool {
        true
    }
    pub fn sample_emitter8(
        &self,
        p: V3x8,
        n: V3x8,
        u: (f32x8, f32x8),
        mask: Mask,
    ) -> EmitterSample8 {
        let z = [Vec3::ZERO; LANES];
        let (mut d, mut pp, mut nn, mut w) = (z, z, z, z);
        let (mut dist, mut pdf) = ([0.0f32; LANES], [0.0f32; LANES]);
        let mut valid = 0u8;
        let (ux, uy) = (u.0.to_array(), u.1.to_array());
        for k in lanes_of(mask) {
            let r = RefPoint {
                p: p.lane(k),
                n: n.lane(k),
            };
            if let Some(s) = self.sample_emitter(&r, Vec2::new(ux[k], uy[k])) {
                d[k] = s.d;
                pp[k] = s.p;
                nn[k] = s.n;
                w[k] = s.weight;
                dist[k] = s.dist;
                pdf[k] = s.pdf;
                valid |= 1 << k;
            }
        }
        EmitterSample8 {
            d: V3x8::from_lanes(&d),
            dist: dist.into(),
            p: V3x8::from_lanes(&pp),
            n: V3x8::from_lanes(&nn),
            pdf: pdf.into(),
            weight: V3x8::from_lanes(&w),
            valid,
        }
    }
}
