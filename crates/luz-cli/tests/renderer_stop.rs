//! The renderer's stop (`luz_render::renderer::render`): a time budget or `cancel` ends a render
//! within a sample however long a sample is, and the pass it cuts short is discarded whole, so
//! the film holds exactly the samples `Output::rendered` lists.

use luz_core::Rgb;
use luz_core::geometry::Ray;
use luz_core::rng::Sampler;
use luz_core::scene::Scene;
use luz_render::integrator::{Counters, Integrator};
use luz_render::renderer::{Settings, Stop, render};
use luz_render::samples::Samples;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// A 64×64 film (four 32×32 tiles), box filter: each sample lands in its own pixel.
const SCENE: &str = r#"<scene version="3.0.0">
<sensor type="perspective">
<sampler type="independent"><integer name="sample_count" value="4"/></sampler>
<film type="hdrfilm"><integer name="width" value="64"/><integer name="height" value="64"/>
<rfilter type="box"/></film>
</sensor>
<shape type="sphere"/>
</scene>
"#;

/// A sample that never ends unless the render stops.
struct Endless;

impl Integrator for Endless {
    fn li(&self, _: &Scene, _: Ray, _: &mut Sampler, c: &mut Counters) -> (Rgb, f32) {
        while !c.stopped() {
            std::hint::spin_loop();
        }
        (Rgb::splat(f32::NAN), 1.0)
    }
}

/// 0.5 everywhere, a little slowly (so a pass takes a while), and a NaN once the render is
/// stopping: what an integrator cut short may return must never reach the film.
struct Slow;

impl Integrator for Slow {
    fn li(&self, _: &Scene, _: Ray, _: &mut Sampler, c: &mut Counters) -> (Rgb, f32) {
        std::thread::sleep(Duration::from_micros(20));
        if c.stopped() {
            return (Rgb::splat(f32::NAN), 1.0);
        }
        (Rgb::splat(0.5), 1.0)
    }
}

fn loaded() -> luz_scene::LoadedScene {
    luz_scene::load_str(SCENE, "stop.xml", std::path::Path::new("."), &[])
        .unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn a_budget_ends_a_sample_that_would_never_end() {
    let l = loaded();
    let settings = Settings {
        samples: Samples::first(4),
        seed: 0,
        sampler: &l.sensor.sampler,
        time_limit: Some(Duration::from_millis(300)),
        cancel: None,
        progress: None,
        lanes: true,
    };
    let t = Instant::now();
    let out = render(
        &l.scene,
        &*l.sensor.camera,
        &Endless,
        &l.sensor.film,
        &settings,
    );
    assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
    assert_eq!(out.spp, 0);
    assert!(out.rendered.is_empty());
    assert_eq!(out.stopped, Stop::Budget);
    assert!(!out.interrupted, "a budget is not an interruption");
    let d = out.discarded.expect("the first pass was cut short");
    assert_eq!((d.samples, d.tiles_done, d.tiles), (0..4, 0, 4));
    assert_eq!(out.stats.samples, 0);
    assert!(
        out.film.data.iter().all(|p| p[4] == 0.0),
        "nothing splatted"
    );
}

#[test]
fn a_cancel_mid_pass_discards_that_pass_whole() {
    let l = loaded();
    let pixels = 64 * 64u64;
    let cancel = AtomicBool::new(false);
    // Raised when the first tile of the third pass is done.
    let progress = |done: u64| {
        if done > 2 * 4 * pixels {
            cancel.store(true, Ordering::Relaxed);
        }
    };
    let settings = Settings {
        samples: Samples::first(40),
        seed: 0,
        sampler: &l.sensor.sampler,
        time_limit: None,
        cancel: Some(&cancel),
        progress: Some(&progress),
        lanes: true,
    };
    let out = render(
        &l.scene,
        &*l.sensor.camera,
        &Slow,
        &l.sensor.film,
        &settings,
    );
    assert_eq!(out.stopped, Stop::Cancelled);
    assert!(out.interrupted);
    assert_eq!(out.spp, 8, "two whole passes");
    assert_eq!(out.rendered.to_string(), "0..8");
    let d = out.discarded.expect("the third pass was cut short");
    assert_eq!(d.samples, 8..12);
    assert!(d.tiles_done >= 1 && d.tiles_done <= d.tiles, "{d:?}");
    // Only the kept passes count, and every pixel holds their 8 samples of 0.5.
    assert_eq!(out.stats.samples, 8 * pixels);
    assert_eq!(out.stats.nonfinite, 0);
    for p in &out.film.data {
        // Box filter: weight 1 per sample (a sample exactly on a pixel edge counts in both).
        assert!(p[4] >= 8.0, "{p:?}");
    }
    assert!(out.image.data.chunks(4).all(|p| p[..3] == [0.5; 3]));
}
