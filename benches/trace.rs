//! Ray-query throughput on scenes from `scenes/` (`cargo bench --bench trace [-- SCENE.xml ...]`).
//!
//! For each scene: camera rays through every pixel, one diffuse bounce ray from each camera hit
//! and one shadow ray from each hit towards a point the scene's emitter sampling picks. The rays
//! are made first; then closest-hit queries (camera and bounce rays) and occlusion queries
//! (shadow rays) are timed separately on one thread, best of 5 runs. Prints Mrays/s per kind
//! and the BVH's size. Instruction counts of the same queries are repeatable under
//! `valgrind --tool=callgrind` whatever the machine's load.

use glam::{Vec2, Vec3};
use luz_core::geometry::Ray;
use luz_core::rng::Sampler;
use luz_core::sampling::square_to_cosine_hemisphere;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let scenes = if args.is_empty() {
        [
            "scenes/cornell-box.xml",
            "scenes/ply-meshes.xml",
            "scenes/glass/diamond.xml",
        ]
        .map(String::from)
        .to_vec()
    } else {
        args
    };
    for f in scenes {
        let path = luz_tests::root().join(&f);
        let loaded = luz_scene::load_file(&path, &[]).unwrap_or_else(|e| panic!("{e}"));
        let scene = &loaded.scene;
        let film = &loaded.sensor.film;
        let (w, h) = (film.width, film.height);
        let full = Vec2::new(w as f32, h as f32);
        let mut s = Sampler::new(7, 0);
        let mut primary = Vec::new();
        let mut bounce = Vec::new();
        let mut shadow = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let pos = Vec2::new(x as f32, y as f32) + s.next_2d();
                let (ray, _) = loaded.sensor.camera.sample_ray(pos / full, s.next_2d());
                primary.push(ray);
                let Some(hit) = scene.intersect(&ray) else {
                    continue;
                };
                let si = scene.interaction(&ray, &hit);
                let local = square_to_cosine_hemisphere(s.next_2d());
                let n = if si.wi.dot(si.ng) >= 0.0 {
                    si.frame.n
                } else {
                    -si.frame.n
                };
                let f = luz_core::geometry::Frame::from_normal(n);
                bounce.push(si.spawn_ray(f.to_world(local)));
                if let Some(es) = scene.sample_emitter(&si.ref_point(), s.next_2d())
                    && es.dist.is_finite()
                {
                    shadow.push(si.spawn_ray_to(es.p, es.n));
                }
            }
        }
        // Shadow rays from the bounce rays' hits: next-event rays of the second vertex, whose
        // origins are anywhere in the scene (the incoherent case for packets).
        let mut shadow2 = Vec::new();
        for ray in &bounce {
            if let Some(hit) = scene.intersect(ray) {
                let si = scene.interaction(ray, &hit);
                if let Some(es) = scene.sample_emitter(&si.ref_point(), s.next_2d())
                    && es.dist.is_finite()
                {
                    shadow2.push(si.spawn_ray_to(es.p, es.n));
                }
            }
        }
        let time = |rays: &[Ray], closest: bool| -> (f64, usize) {
            let mut best = f64::INFINITY;
            let mut found = 0;
            let runs: usize = std::env::var("LUZ_BENCH_RUNS")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(5);
            for _ in 0..runs {
                let t0 = Instant::now();
                found = if closest {
                    rays.iter().filter(|r| scene.intersect(r).is_some()).count()
                } else {
                    rays.iter().filter(|r| scene.occluded(r)).count()
                };
                best = best.min(t0.elapsed().as_secs_f64());
            }
            (rays.len() as f64 / best / 1e6, found)
        };
        // The same occlusion queries as packets of eight consecutive rays (pixel order), with
        // their answers checked against the single-ray queries'.
        let packets = |rays: &[Ray]| -> (f64, usize) {
            let single: Vec<bool> = rays.iter().map(|r| scene.occluded(r)).collect();
            let mut best = f64::INFINITY;
            let mut found = 0;
            for _ in 0..5 {
                let t0 = Instant::now();
                let masks: Vec<u8> = rays
                    .chunks(luz_core::bvh::PACKET)
                    .map(|c| scene.occluded_packet(c))
                    .collect();
                best = best.min(t0.elapsed().as_secs_f64());
                found = masks.iter().map(|m| m.count_ones() as usize).sum();
                for (k, want) in single.iter().enumerate() {
                    let got = masks[k / luz_core::bvh::PACKET] >> (k % luz_core::bvh::PACKET) & 1;
                    assert_eq!(*want, got == 1, "{f}: shadow ray {k} answered differently");
                }
            }
            (rays.len() as f64 / best / 1e6, found)
        };
        let (p, ph) = time(&primary, true);
        let (b, bh) = time(&bounce, true);
        let (o, oh) = time(&shadow, false);
        let (o2, oh2) = time(&shadow2, false);
        let (po, _) = packets(&shadow);
        let (po2, _) = packets(&shadow2);
        println!(
            "{f}: primary {p:.2} Mrays/s ({ph}/{} hit), bounce {b:.2} ({bh}/{} hit), shadow {o:.2} ({oh}/{} occluded), \
             packets of 8 {po:.2}; second-vertex shadow {o2:.2} ({oh2}/{} occluded), packets of 8 {po2:.2}; {:?}",
            primary.len(),
            bounce.len(),
            shadow.len(),
            shadow2.len(),
            scene.bvh_stats()
        );
        let _ = Vec3::ZERO;
    }
}
