//! Ray queries alone: how many closest-hit and occlusion queries per second luz answers on
//! given rays, for `validation/trace_rate.py` (which times Mitsuba's on the same rays).
//!
//!   cargo run --release -p luz-cli --example trace_rate -- SCENE RAYS THREADS REPEATS
//!
//! RAYS is a file of little-endian f32 rows (ox, oy, oz, dx, dy, dz). Prints one line per
//! query kind: the median rate over REPEATS timed passes (after one untimed pass) and how many
//! rays hit.
use glam::Vec3;
use luz_core::geometry::Ray;
use rayon::prelude::*;
use std::process::ExitCode;
use std::time::Instant;

/// A ray query, answering whether the ray hit.
type Query<'a> = &'a (dyn Fn(&Ray) -> bool + Sync);

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let [_, scene, rays, threads, repeats] = &args[..] else {
        eprintln!("usage: trace_rate SCENE RAYS THREADS REPEATS");
        return ExitCode::FAILURE;
    };
    let (Ok(threads), Ok(repeats)) = (threads.parse::<usize>(), repeats.parse::<usize>()) else {
        eprintln!("THREADS and REPEATS are whole numbers");
        return ExitCode::FAILURE;
    };
    let loaded = match luz_scene::load_file(std::path::Path::new(scene), &[]) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::FAILURE;
        }
    };
    let bytes = match std::fs::read(rays) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("{rays}: {e}");
            return ExitCode::FAILURE;
        }
    };
    let floats: Vec<f32> = bytes
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    let rays: Vec<Ray> = floats
        .chunks_exact(6)
        .map(|r| {
            Ray::new(
                Vec3::new(r[0], r[1], r[2]),
                Vec3::new(r[3], r[4], r[5]).normalize(),
            )
        })
        .filter(|r| r.o.is_finite() && r.d.is_finite())
        .collect();
    let pool = match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(p) => p,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::FAILURE;
        }
    };
    let scene = &loaded.scene;
    let kinds: [(&str, Query); 3] = [
        ("intersect", &|r| scene.intersect(r).is_some()),
        ("occluded", &|r| scene.occluded(r)),
        ("intersect+interaction", &|r| {
            scene
                .intersect(r)
                .is_some_and(|h| scene.interaction(r, &h).p.is_finite())
        }),
    ];
    pool.install(|| {
        for (name, query) in kinds {
            let mut secs = Vec::with_capacity(repeats);
            let mut hits = 0;
            for k in 0..=repeats {
                let t0 = Instant::now();
                hits = rays
                    .par_chunks(4096)
                    .map(|c| c.iter().filter(|r| query(r)).count())
                    .sum::<usize>();
                if k > 0 {
                    secs.push(t0.elapsed().as_secs_f64());
                }
            }
            secs.sort_by(f64::total_cmp);
            let rate = rays.len() as f64 / secs[secs.len() / 2] / 1e6;
            println!("{name} {rate:.3} Mrays/s {hits} of {} hit", rays.len());
        }
    });
    ExitCode::SUCCESS
}
