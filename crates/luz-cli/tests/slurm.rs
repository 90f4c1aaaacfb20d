//! The Slurm scripts of `farm/` on a real single-node Slurm (Debian's slurmctld, slurmd and
//! munge, installed by `farm/slurm/local-cluster.sh` when missing; needs root): one job array
//! renders 2 frames × 4 parts of `farm/example/turntable.xml`, a dependent job array merges
//! each frame, and each merged frame must equal the single render of that frame to float32
//! rounding. The daemons are stopped by their pid files when the self-test ends.

use luz_render::image_io::{read_exr, read_exr_attributes};
use std::path::Path;
use std::process::Command;

#[test]
fn a_slurm_job_array_renders_frames_times_parts_and_merges_them_exactly() {
    let farm = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../farm");
    let dir = std::env::temp_dir().join(format!("luz-slurm-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("out");
    let o = Command::new("bash")
        .arg(farm.join("slurm/selftest.sh"))
        .arg(&out)
        .args(["--spp", "24"])
        .env("LUZ", env!("CARGO_BIN_EXE_luz"))
        .env("LUZ_SLURM_DIR", dir.join("slurm"))
        .output()
        .expect("run farm/slurm/selftest.sh");
    let log = format!(
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    println!("{log}");
    assert!(o.status.success(), "the Slurm self-test failed:\n{log}");
    assert!(log.contains("8 tasks (frames 0-1 × 4 parts"), "{log}");
    assert!(
        log.contains("all 8 render tasks and 2 merge tasks completed"),
        "{log}"
    );
    assert!(
        !dir.join("slurm/slurmctld.pid").exists() && !dir.join("slurm/slurmd.pid").exists(),
        "the daemons were not stopped"
    );
    for frame in 0..2 {
        let merged = out.join(format!("frame-{frame}.exr"));
        let attrs = read_exr_attributes(&merged).unwrap_or_else(|e| panic!("{e}"));
        let get = |k: &str| attrs.iter().find(|(a, _)| a == k).map(|(_, v)| v.as_str());
        assert_eq!(get("luz:parts_merged"), Some("4"));
        assert_eq!(get("luz:samples"), Some("0..24"));
        assert_eq!(
            get("luz:defines"),
            Some(format!("frame=\"{frame}\"").as_str())
        );
        let single = dir.join(format!("single-{frame}.exr"));
        let r = Command::new(env!("CARGO_BIN_EXE_luz"))
            .arg("render")
            .arg(farm.join("example/turntable.xml"))
            .args(["--spp", "24", "-q", "-D", &format!("frame={frame}"), "-o"])
            .arg(&single)
            .output()
            .unwrap();
        assert!(r.status.success());
        let (a, b) = (read_exr(&single).unwrap(), read_exr(&merged).unwrap());
        let mut rel = 0.0f64;
        for (&x, &y) in a.data.iter().zip(&b.data) {
            let m = x.abs().max(y.abs()) as f64;
            if m > 0.0 {
                rel = rel.max((x as f64 - y as f64).abs() / m);
            }
        }
        println!("frame {frame}: merged vs single, max relative difference {rel:.3e}");
        assert!(rel <= 4.0 * f32::EPSILON as f64, "frame {frame}: {rel:e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
