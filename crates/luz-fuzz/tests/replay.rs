//! Replays the committed fuzz corpora through their harnesses: every file under
//! `fuzz/corpus/<target>/` and `fuzz/regressions/<target>/` must be handled without a panic
//! (an `Err` is fine: most corpus inputs are malformed on purpose). The seeds under
//! `fuzz/seeds/<target>/` are valid files and must also be accepted, which shows that the
//! harnesses reach the loaders (a harness that rejected everything would fuzz nothing).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The fuzz project directory at the repository root.
fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz")
}

/// The files directly inside `dir`, sorted (none when it does not exist).
fn files(dir: &Path) -> Vec<PathBuf> {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut v: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    v.sort();
    v
}

/// Runs every file of `dir` through the target's harness; returns the panics (file and message),
/// the rejections (file and error), and how many files ran. Per-input time above `SLOW` is a failure too: a
/// minimized corpus input that takes that long points at a hang the fuzzer cut off.
fn replay(target: &str, dir: &Path) -> (Vec<String>, Vec<String>, usize) {
    const SLOW: Duration = Duration::from_secs(5);
    let harness = luz_fuzz::harness(target).expect("a target of luz_fuzz::TARGETS");
    let mut failures = Vec::new();
    let mut rejected = Vec::new();
    let all = files(dir);
    for path in &all {
        let data = std::fs::read(path).expect("corpus file readable");
        let start = Instant::now();
        match catch_unwind(AssertUnwindSafe(|| harness(&data))) {
            Ok(Ok(())) => {}
            Ok(Err(e)) => rejected.push(format!("{}: {e}", path.display())),
            Err(p) => {
                let msg = p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                failures.push(format!("{}: panic: {msg}", path.display()));
            }
        }
        let took = start.elapsed();
        if took > SLOW {
            failures.push(format!("{}: took {took:?} (> {SLOW:?})", path.display()));
        }
    }
    (failures, rejected, all.len())
}

fn replay_target(target: &str) {
    let dir = fuzz_dir();
    let (mut failures, _, corpus) = replay(target, &dir.join("corpus").join(target));
    assert!(
        corpus > 0,
        "fuzz/corpus/{target}/ is missing or empty: the replay would test nothing"
    );
    let (f, _, regressions) = replay(target, &dir.join("regressions").join(target));
    failures.extend(f);
    let (f, rejected, seeds) = replay(target, &dir.join("seeds").join(target));
    failures.extend(f);
    assert!(seeds > 0, "fuzz/seeds/{target}/ is missing or empty");
    assert!(
        failures.is_empty(),
        "{target}: {} of {} inputs failed:\n{}",
        failures.len(),
        corpus + regressions + seeds,
        failures.join("\n")
    );
    assert!(
        rejected.is_empty(),
        "{target}: valid seeds rejected by the harness:\n{}",
        rejected.join("\n")
    );
}

#[test]
fn replay_scene_xml() {
    replay_target("scene_xml");
}

#[test]
fn replay_obj() {
    replay_target("obj");
}

#[test]
fn replay_ply() {
    replay_target("ply");
}

#[test]
fn replay_texture() {
    replay_target("texture");
}

#[test]
fn replay_cli_args() {
    replay_target("cli_args");
}

/// Every target of the library has a corpus directory, so a new target cannot go unreplayed.
#[test]
fn every_target_has_a_corpus() {
    for (name, _) in luz_fuzz::TARGETS {
        assert!(
            !files(&fuzz_dir().join("corpus").join(name)).is_empty(),
            "no corpus for target {name}"
        );
    }
}
