//! `conductor`: a smooth metal, a delta reflection weighted by the conductor Fresnel term
//! (Mitsuba 3's `conductor`).
//!
//! | parameter              | type              | default | meaning                                      |
//! |------------------------|-------------------|---------|----------------------------------------------|
//! | `material`             | string            | `none`  | a measured metal by name (Mitsuba's presets, reduced to RGB as Mitsuba does); `none` is η = 0, k = 1: a perfect mirror |
//! | `eta`                  | rgb/float         | 0       | real part η of the complex index of refraction (relative to the outside); not with `material` |
//! | `k`                    | rgb/float         | 1       | imaginary part k (absorption); not with `material` |
//! | `specular_reflectance` | rgb/float/texture | 1       | multiplier of the reflectance (not physical)  |
//!
//! One-sided, as Mitsuba's: nothing is reflected when `wi` is below the surface (wrap it in
//! `twosided`). The preset names are those of Mitsuba's `data/ior` (Ag, Al, Au, Cr, Cu, …; see
//! `conductor_presets.rs`); an unknown one is an error that lists them.
//!
//! ```xml
//! <bsdf type="conductor"><string name="material" value="Au"/></bsdf>
//! ```

use crate::conductor_presets::PRESETS;
use crate::fresnel::ConductorIndex;
use glam::{Vec2, Vec3};
use luz_core::Rgb;
use luz_core::bsdf::{Bsdf, BsdfContext, BsdfFlags, BsdfSample, ShadingPoint, frame};
use luz_core::props::{Props, Result};
use luz_core::texture::{RgbParam, Texture};
use std::sync::Arc;

pub struct Conductor {
    /// The complex index of refraction η + ik.
    pub index: ConductorIndex,
    pub specular_reflectance: RgbParam,
}

pub fn create(props: &mut Props) -> Result<Arc<dyn Bsdf>> {
    let (eta, k) = read_ior(props)?;
    let specular_reflectance = read_specular_reflectance(props)?;
    Ok(Arc::new(Conductor {
        index: ConductorIndex::new(eta, k),
        specular_reflectance: specular_reflectance.into(),
    }))
}

/// The complex index of refraction (η, k) from `material` or `eta` + `k`, with Mitsuba 3's
/// rules: `material` defaults to `none` (η = 0, k = 1); `eta`/`k` and a material name exclude
/// each other.
pub(crate) fn read_ior(props: &mut Props) -> Result<(Rgb, Rgb)> {
    let material = props.string("material", "none")?;
    if props.has("eta") || props.has("k") || material == "none" {
        let eta = props.rgb("eta", Rgb::ZERO)?;
        let k = props.rgb("k", Rgb::ONE)?;
        if material != "none" {
            return Err(props.error(
                "material",
                "give either 'material' or 'eta' and 'k', not both",
            ));
        }
        for (name, v) in [("eta", eta), ("k", k)] {
            if !(v.min_element() >= 0.0) {
                return Err(props.error(name, format!("must be non-negative, got {v}")));
            }
        }
        return Ok((eta, k));
    }
    match preset(&material) {
        Some((eta, k)) => Ok((eta, k)),
        None => {
            let names: Vec<&str> = std::iter::once("none")
                .chain(PRESETS.iter().map(|p| p.0))
                .collect();
            Err(props.error(
                "material",
                format!("unknown material '{material}'; known: {}", names.join(", ")),
            ))
        }
    }
}

/// (η, k) of a preset name, case-sensitive like Mitsuba's file names.
pub(crate) fn preset(name: &str) -> Option<(Rgb, Rgb)> {
    PRESETS
        .iter()
        .find(|p| p.0 == name)
        .map(|p| (Rgb::from_array(p.1), Rgb::from_array(p.2)))
}

pub(crate) fn read_specular_reflectance(props: &mut Props) -> Result<Arc<dyn Texture>> {
    let t = props.texture("specular_reflectance", Rgb::ONE)?;
    if !(t.mean().min_element() >= 0.0) {
        return Err(props.error("specular_reflectance", "must be non-negative"));
    }
    if t.max() > 1.0 {
        props.warn("specular_reflectance above 1 reflects more light than it receives");
    }
    Ok(t)
}

impl Bsdf for Conductor {
    fn flags(&self) -> BsdfFlags {
        BsdfFlags::DELTA_REFLECTION
    }

    fn eval(&self, _: &BsdfContext, _: &ShadingPoint, _: Vec3, _: Vec3) -> Rgb {
        Rgb::ZERO
    }

    fn pdf(&self, _: &BsdfContext, _: &ShadingPoint, _: Vec3, _: Vec3) -> f32 {
        0.0
    }

    fn sample(
        &self,
        _: &BsdfContext,
        sp: &ShadingPoint,
        wi: Vec3,
        _u1: f32,
        _u2: Vec2,
    ) -> Option<BsdfSample> {
        if !(wi.z > 0.0) {
            return None;
        }
        let weight =
            self.index.fresnel(wi.z) * self.specular_reflectance.eval(sp.uv);
        Some(BsdfSample {
            wo: frame::reflect(wi),
            weight,
            pdf: 1.0,
            eta: 1.0,
            lobe: BsdfFlags::DELTA_REFLECTION,
        })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use luz_core::props::{SrcPos, Value};
    use std::path::Path;

    pub(crate) fn props(plugin: &str, entries: Vec<(&str, Value)>) -> Props {
        let pos = SrcPos {
            file: "t.xml".into(),
            line: 1,
            col: 1,
        };
        let mut p = Props::new("bsdf", plugin, pos.clone(), Path::new("."));
        for (n, v) in entries {
            p.insert(n, v, pos.clone()).unwrap();
        }
        p
    }

    fn build(entries: Vec<(&str, Value)>) -> Result<Arc<dyn Bsdf>> {
        let mut p = props("conductor", entries);
        let b = create(&mut p)?;
        p.finish()?;
        Ok(b)
    }

    fn weight(b: &dyn Bsdf, wi: Vec3) -> Option<BsdfSample> {
        b.sample(
            &BsdfContext::default(),
            &ShadingPoint::default(),
            wi,
            0.5,
            Vec2::splat(0.5),
        )
    }

    #[test]
    fn preset_table_is_sorted_unique_and_physical() {
        assert!(PRESETS.len() >= 40, "{} presets", PRESETS.len());
        for w in PRESETS.windows(2) {
            assert!(w[0].0 < w[1].0, "{} before {}", w[0].0, w[1].0);
        }
        for (name, eta, k) in PRESETS {
            assert!(
                eta.iter().chain(k).all(|v| v.is_finite() && *v >= 0.0),
                "{name}"
            );
        }
        for name in [
            "Ag",
            "Al",
            "Au",
            "Cr",
            "Cu",
            "Hg",
            "W",
            "a-C",
            "TiO2-e_palik",
        ] {
            assert!(preset(name).is_some(), "{name} missing");
        }
    }

    #[test]
    fn default_is_a_perfect_mirror() {
        let b = build(vec![]).unwrap();
        assert_eq!(b.flags(), BsdfFlags::DELTA_REFLECTION);
        for z in [1.0f32, 0.5, 1e-3, 1e-7] {
            let wi = Vec3::new((1.0 - z * z).sqrt(), 0.0, z);
            let s = weight(&*b, wi).unwrap();
            assert!(
                (s.weight - Rgb::ONE).abs().max_element() < 1e-5,
                "{z}: {}",
                s.weight
            );
            assert_eq!(s.wo, Vec3::new(-wi.x, -wi.y, wi.z));
            assert_eq!(
                (s.pdf, s.eta, s.lobe),
                (1.0, 1.0, BsdfFlags::DELTA_REFLECTION)
            );
        }
        let ctx = BsdfContext::default();
        let sp = ShadingPoint::default();
        let (wi, wo) = (Vec3::new(0.6, 0.0, 0.8), Vec3::new(-0.6, 0.0, 0.8));
        assert_eq!(b.eval(&ctx, &sp, wi, wo), Rgb::ZERO);
        assert_eq!(b.pdf(&ctx, &sp, wi, wo), 0.0);
        assert!(
            weight(&*b, Vec3::new(0.6, 0.0, -0.8)).is_none(),
            "one-sided"
        );
        assert!(weight(&*b, Vec3::X).is_none());
    }

    #[test]
    fn material_equals_its_eta_and_k_and_reflectance_scales() {
        let (eta, k) = preset("Au").unwrap();
        let named = build(vec![("material", Value::Str("Au".into()))]).unwrap();
        let explicit = build(vec![("eta", Value::Rgb(eta)), ("k", Value::Rgb(k))]).unwrap();
        let half = build(vec![
            ("material", Value::Str("Au".into())),
            ("specular_reflectance", Value::Float(0.5)),
        ])
        .unwrap();
        for z in [1.0f32, 0.7, 0.2, 0.01] {
            let wi = Vec3::new(0.0, (1.0 - z * z).sqrt(), z);
            let a = weight(&*named, wi).unwrap().weight;
            assert_eq!(a, weight(&*explicit, wi).unwrap().weight);
            assert!(
                (weight(&*half, wi).unwrap().weight - 0.5 * a)
                    .abs()
                    .max_element()
                    < 1e-6
            );
        }
        // Normal incidence: ((η−1)² + k²)/((η+1)² + k²); gold reflects red more than blue.
        let f0 = ((eta - 1.0) * (eta - 1.0) + k * k) / ((eta + 1.0) * (eta + 1.0) + k * k);
        let w = weight(&*named, Vec3::Z).unwrap().weight;
        assert!((w - f0).abs().max_element() < 1e-5, "{w} vs {f0}");
        assert!(w.x > w.z);
    }

    #[test]
    fn every_preset_reflects_at_most_everything() {
        for (name, ..) in PRESETS {
            let b = build(vec![("material", Value::Str(name.to_string()))]).unwrap();
            for i in 0..=50 {
                let z = (i as f32 / 50.0).max(1e-7);
                let wi = Vec3::new((1.0 - z * z).sqrt(), 0.0, z);
                let w = weight(&*b, wi).unwrap().weight;
                assert!(
                    w.is_finite() && w.min_element() >= 0.0 && w.max_element() <= 1.0,
                    "{name} cos={z}: {w}"
                );
            }
        }
    }

    #[test]
    fn bad_parameters_are_errors() {
        let e = build(vec![("material", Value::Str("Unobtainium".into()))])
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("Unobtainium") && e.contains("none, Ag, Al") && e.contains("Au"),
            "{e}"
        );
        let e = build(vec![
            ("material", Value::Str("Au".into())),
            ("eta", Value::Float(1.2)),
        ])
        .err()
        .unwrap()
        .to_string();
        assert!(e.contains("not both"), "{e}");
        let e = build(vec![
            ("material", Value::Str("Cu".into())),
            ("k", Value::Float(1.2)),
        ])
        .err()
        .unwrap()
        .to_string();
        assert!(e.contains("not both"), "{e}");
        let e = build(vec![("k", Value::Float(-1.0))])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("non-negative"), "{e}");
        let e = build(vec![("alpha", Value::Float(0.1))])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("'alpha'"), "{e}");
    }
}
