//! Emitter plugins. Each emitter is one file; this list is the whole registry.

use luz_core::emitter::Emitter;

luz_core::plugin_registry! { "emitter", Box<dyn Emitter>;
    area => ["area"],
    point => ["point"],
    constant => ["constant"],
    spot => ["spot"],
    directional => ["directional"],
    envmap => ["envmap"],
}

/// Lights and checks shared by the emitters' tests.
#[cfg(test)]
pub(crate) mod test_lights {
    use glam::{Vec2, Vec3};
    use luz_core::Rgb;
    use luz_core::emitter::{
        Emitter, EmitterFlags, EmitterHit, EmitterSample, PointSource, RefPoint,
    };
    use luz_core::scene::Scene;

    /// A finite light of a given power, for a selection probability below 1.
    pub(crate) struct Lamp(pub(crate) f32);

    impl Emitter for Lamp {
        fn flags(&self) -> EmitterFlags {
            EmitterFlags::DELTA_POSITION
        }
        fn sample_direction(&self, _r: &RefPoint, _u: Vec2) -> Option<EmitterSample> {
            None
        }
        fn pdf_direction(&self, _r: &RefPoint, _hit: &EmitterHit) -> f32 {
            0.0
        }
        fn point_source(&self) -> Option<PointSource> {
            Some(PointSource {
                position: Vec3::ZERO,
                cone: None,
            })
        }
        fn power(&self) -> Option<f32> {
            Some(self.0)
        }
    }

    /// What the scene's sum over its lights at infinity gives for `d` at `r`: Σ L and
    /// Σ pdf · pmf over the emitters with `INFINITE` and a non-zero pmf, in their order.
    pub(crate) fn summed(scene: &Scene, r: &RefPoint, d: Vec3) -> (Rgb, f32) {
        let mut l = Rgb::ZERO;
        let mut pdf = 0.0;
        for (e, em) in scene.emitters.iter().enumerate() {
            if em.flags().contains(EmitterFlags::INFINITE) {
                let (le, p) = em.eval_infinite_pdf(r, d);
                l += le;
                let pmf = scene.emitter_selection_pmf(e as u32);
                if pmf > 0.0 {
                    pdf += p * pmf;
                }
            }
        }
        (l, pdf)
    }
}
