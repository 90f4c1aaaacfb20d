//! Parts of an unbounded (time-budget) render take interleaved whole sample sets (part K of N:
//! sets K, K + N, …); summed, they are the unbounded render of those sets on one machine, to
//! float rounding, for a stratified sampler whose sets are built over the scene's count.

use luz_render::film::Accumulator;
use luz_render::renderer::{Settings, render};
use luz_render::samples::{Order, Ranges, Samples};
use luz_tests::root;
use std::sync::atomic::{AtomicBool, Ordering};

const SCENE: &str = r#"<scene version="3.0.0">
<integrator type="path"><integer name="max_depth" value="4"/></integrator>
<sensor type="perspective">
<float name="fov" value="50"/>
<transform name="to_world"><lookat origin="0, 1.2, 4" target="0, 0.4, 0" up="0, 1, 0"/></transform>
<sampler type="stratified"><integer name="sample_count" value="16"/><integer name="seed" value="3"/></sampler>
<film type="hdrfilm"><integer name="width" value="24"/><integer name="height" value="16"/>
<rfilter type="gaussian"/></film>
</sensor>
<shape type="sphere"><point name="center" value="0, 0.5, 0"/><float name="radius" value="0.5"/></shape>
<shape type="rectangle"><transform name="to_world"><rotate x="1" angle="-90"/><scale value="1.5"/></transform></shape>
<shape type="rectangle"><transform name="to_world"><scale value="0.5"/><rotate x="1" angle="90"/><translate y="2"/></transform>
<emitter type="area"><rgb name="radiance" value="12"/></emitter></shape>
</scene>
"#;

#[test]
fn interleaved_set_parts_sum_to_the_render_of_their_sets() {
    let loaded =
        luz_scene::load_str(SCENE, "sets.xml", &root(), &[]).unwrap_or_else(|e| panic!("{e}"));
    let film = &loaded.sensor.film;
    let pixels = film.crop_width as u64 * film.crop_height as u64;
    let run = |samples: Samples, stop_after: Option<u64>| {
        let cancel = AtomicBool::new(false);
        // Stops a part after `stop_after` samples per pixel (whole sets): the last tile of the
        // pass that completes them raises the flag, and no further pass starts.
        let progress = |done: u64| {
            if stop_after.is_some_and(|n| done >= n * pixels) {
                cancel.store(true, Ordering::Relaxed);
            }
        };
        let settings = Settings {
            samples,
            seed: 3,
            sampler: &loaded.sensor.sampler,
            time_limit: None,
            cancel: Some(&cancel),
            progress: Some(&progress),
            lanes: true,
        };
        render(
            &loaded.scene,
            &*loaded.sensor.camera,
            &*loaded.integrator,
            film,
            &settings,
        )
    };
    // Three parts, two sets of 16 each: sets 0..6 between them.
    let mut sum: Option<Accumulator> = None;
    for k in 0..3u32 {
        let out = run(Samples::part(k, 3, None).unwrap(), Some(32));
        let mut expected = Ranges::new();
        expected.add(16 * k..16 * (k + 1));
        expected.add(16 * (k + 3)..16 * (k + 4));
        assert_eq!(out.rendered, expected, "part {k}/3");
        sum = Some(match sum {
            None => out.film,
            Some(mut s) => {
                for (d, p) in s.data.iter_mut().zip(&out.film.data) {
                    for c in 0..5 {
                        d[c] += p[c];
                    }
                }
                s
            }
        });
    }
    // One process: samples 0..96 of the unbounded render (sets of the scene's 16).
    let single = run(
        Samples {
            total: None,
            order: Order::Range(0..96),
        },
        None,
    );
    assert_eq!(single.spp, 96);
    let merged = sum.unwrap().develop();
    let mut worst = 0.0f64;
    for (&a, &b) in single.image.data.iter().zip(&merged.data) {
        let m = a.abs().max(b.abs()) as f64;
        if m > 0.0 {
            worst = worst.max((a as f64 - b as f64).abs() / m);
        }
    }
    assert!(worst <= 4.0 * f32::EPSILON as f64, "{worst:e}");
    // And not by accident: the parts' sets alone are a different image.
    let first_sets = run(
        Samples {
            total: None,
            order: Order::Range(0..32),
        },
        None,
    );
    assert!(
        first_sets
            .image
            .data
            .iter()
            .zip(&merged.data)
            .any(|(a, b)| (a - b).abs() > 1e-3 * a.abs().max(1e-3))
    );
}
