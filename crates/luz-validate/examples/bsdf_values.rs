//! Reference values of one BSDF for the Python package's tests (crates/luz-py/tests): for `N`
//! random (wi, wo, u1, u2) — directions uniform on the whole sphere (both sides, so back faces
//! and transmission are covered), random numbers from luz's PCG32 streams — one line of 24 f32
//! bit patterns in hex:
//!
//! `wi(3) wo(3) u1 u2(2) | eval(3) pdf | valid wo'(3) weight(3) pdf' eta lobe`
//!
//! where the last 10 are `sample(wi, u1, u2)` (zeros and valid = 0 when it draws nothing;
//! `lobe` as its integer bits). Usage: `bsdf_values '<bsdf …>' N SEED`.

use glam::Vec2;
use luz_core::bsdf::{BsdfContext, ShadingPoint};
use luz_core::rng::Sampler;
use luz_core::sampling::square_to_uniform_sphere;
use std::fmt::Write as _;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(xml), Some(n), Some(seed)) = (
        args.first(),
        args.get(1).and_then(|s| s.parse::<usize>().ok()),
        args.get(2).and_then(|s| s.parse::<u64>().ok()),
    ) else {
        eprintln!("usage: bsdf_values '<bsdf …>' N SEED");
        return ExitCode::from(2);
    };
    let bsdf = match luz_scene::load_bsdf_str(xml) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    let ctx = BsdfContext::default();
    let sp = ShadingPoint::default();
    let mut rng = Sampler::new(seed, 0xb5df);
    let mut out = String::new();
    for _ in 0..n {
        let wi = square_to_uniform_sphere(rng.next_2d());
        let wo = square_to_uniform_sphere(rng.next_2d());
        let u1 = rng.next_1d();
        let u2: Vec2 = rng.next_2d();
        let f = bsdf.eval(&ctx, &sp, wi, wo);
        let p = bsdf.pdf(&ctx, &sp, wi, wo);
        let mut v = vec![
            wi.x, wi.y, wi.z, wo.x, wo.y, wo.z, u1, u2.x, u2.y, f.x, f.y, f.z, p,
        ];
        match bsdf.sample(&ctx, &sp, wi, u1, u2) {
            Some(s) => v.extend([
                1.0,
                s.wo.x,
                s.wo.y,
                s.wo.z,
                s.weight.x,
                s.weight.y,
                s.weight.z,
                s.pdf,
                s.eta,
                f32::from_bits(s.lobe.0),
            ]),
            None => v.extend([0.0; 10]),
        }
        let words: Vec<String> = v.iter().map(|x| format!("{:08x}", x.to_bits())).collect();
        let _ = writeln!(out, "{}", words.join(" "));
    }
    print!("{out}");
    ExitCode::SUCCESS
}
