//! The `luz` binary against hostile use: outputs that are inputs, outputs that cannot be
//! written, budgets that a single sample outlasts, SIGTERM, absurd thread counts, overflowing
//! radiance and a BSDF that fails its own checks. Whatever happens luz ends with a correct image
//! or a clear error, in bounded time, and never destroys a file.

use luz_render::image_io::read_exr;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::*;

/// A 16×16 scene: a diffuse square lit by a small area light; `$radiance`, `$es` (emitter
/// samples of the `direct` integrator), `$spp`, `$res` and `$cf` (the film's component format)
/// can be overridden with -D.
const SCENE: &str = r#"<scene version="3.0.0">
<default name="spp" value="4"/>
<default name="radiance" value="20"/>
<default name="es" value="1"/>
<default name="res" value="16"/>
<default name="cf" value="float16"/>
<integrator type="direct"><integer name="emitter_samples" value="$es"/></integrator>
<sensor type="perspective">
<float name="fov" value="60"/>
<transform name="to_world"><lookat origin="0, 0, 4" target="0, 0, 0" up="0, 1, 0"/></transform>
<sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
<film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/>
<string name="component_format" value="$cf"/></film>
</sensor>
<shape type="rectangle"><bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.5, 0.2"/></bsdf></shape>
<shape type="rectangle">
<transform name="to_world"><scale value="0.3"/><rotate x="1" angle="180"/><translate y="0.6" z="1.5"/></transform>
<emitter type="area"><rgb name="radiance" value="$radiance"/></emitter>
</shape>
</scene>
"#;

/// A closed white sphere around the camera, without Russian roulette or a depth limit: every
/// path bounces for ever (only a stop ends a sample).
const ENDLESS_PATHS: &str = r#"<scene version="3.0.0">
<integrator type="path"><integer name="rr_depth" value="2000000000"/></integrator>
<sensor type="perspective">
<sampler type="independent"><integer name="sample_count" value="4"/></sampler>
<film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film>
</sensor>
<shape type="sphere"><float name="radius" value="10"/>
<bsdf type="twosided"><bsdf type="diffuse"><float name="reflectance" value="1"/></bsdf></bsdf></shape>
</scene>
"#;

#[test]
fn a_scene_named_like_the_output_is_refused_and_left_unchanged() {
    let dir = TempDir::new("hostile", "same");
    let scene = dir.write("s.exr", SCENE);
    // The default output of s.exr is s.exr itself.
    let o = luz(&dir, &["render", "-q", "s.exr"]);
    assert_error(&o, &["refusing to write 's.exr'", "input"]);
    // Explicitly, through another spelling, a hard link and a symlink.
    std::fs::hard_link(&scene, dir.path("hard.exr")).unwrap();
    std::os::unix::fs::symlink(&scene, dir.path("soft.exr")).unwrap();
    for out in ["s.exr", "./s.exr", "hard.exr", "soft.exr"] {
        let o = luz(&dir, &["render", "-q", "s.exr", "-o", out]);
        assert_error(&o, &["refusing to write", "input file 's.exr'"]);
    }
    // The PNG preview too: the output t.exr writes t.png, here the scene.
    dir.write("t.xml", SCENE);
    let png_scene = dir.write("t.png", SCENE);
    let o = luz(&dir, &["render", "-q", "t.png", "-o", "t.exr"]);
    assert_error(&o, &["refusing to write 't.png'"]);
    assert_eq!(std::fs::read_to_string(&png_scene).unwrap(), SCENE);
    // A part file over its scene, and a merge over one of its parts.
    let o = luz(
        &dir,
        &["render", "-q", "s.exr", "--part", "0/2", "-o", "hard.exr"],
    );
    assert_error(&o, &["refusing to write 'hard.exr'"]);
    assert_success(&luz(
        &dir,
        &["render", "-q", "t.xml", "--part", "0/1", "-o", "p.exr"],
    ));
    let part = std::fs::read(dir.path("p.exr")).unwrap();
    let o = luz(&dir, &["merge", "p.exr", "-o", "p.exr"]);
    assert_error(&o, &["refusing to write 'p.exr'"]);
    assert_eq!(std::fs::read(dir.path("p.exr")).unwrap(), part);
    assert_eq!(
        std::fs::read_to_string(&scene).unwrap(),
        SCENE,
        "the scene is unchanged"
    );
    dir.assert_no_temporary_files();
}

#[test]
fn a_png_path_that_is_a_directory_leaves_the_old_exr_unchanged() {
    let dir = TempDir::new("hostile", "pngdir");
    dir.write("s.xml", SCENE);
    let old = dir.write("out.exr", "an old image");
    std::fs::create_dir(dir.path("out.png")).unwrap();
    let t = Instant::now();
    let o = luz(&dir, &["render", "-q", "s.xml", "-o", "out.exr"]);
    assert_error(&o, &["cannot write 'out.png'", "is a directory"]);
    assert!(
        t.elapsed() < Duration::from_secs(10),
        "refused before rendering"
    );
    assert_eq!(std::fs::read_to_string(&old).unwrap(), "an old image");
    dir.assert_no_temporary_files();
    // The same for merge.
    assert_success(&luz(
        &dir,
        &["render", "-q", "s.xml", "--part", "0/1", "-o", "p.exr"],
    ));
    let o = luz(&dir, &["merge", "p.exr", "-o", "out.exr"]);
    assert_error(&o, &["cannot write 'out.png'", "is a directory"]);
    assert_eq!(std::fs::read_to_string(&old).unwrap(), "an old image");
    dir.assert_no_temporary_files();
}

#[test]
fn a_write_failing_after_the_render_leaves_no_temporary_file_and_the_old_exr() {
    let dir = TempDir::new("hostile", "late");
    dir.write("s.xml", SCENE);
    let old = dir.write("out.exr", "an old image");
    // The PNG's path becomes a directory while the render runs: the EXR is written to its
    // temporary file first, then the PNG fails; neither good old file may change.
    let child = luz_cmd(
        &dir,
        &[
            "render",
            "-q",
            "s.xml",
            "--time",
            "2s",
            "--threads",
            "1",
            "-o",
            "out.exr",
        ],
    )
    .stdout(Stdio::piped())
    .stderr(Stdio::piped())
    .spawn()
    .expect("start luz");
    std::thread::sleep(Duration::from_millis(700));
    std::fs::create_dir(dir.path("out.png")).unwrap();
    std::fs::write(dir.path("out.png").join("keep"), "x").unwrap();
    let o = child.wait_with_output().unwrap();
    assert_error(
        &o,
        &[
            "cannot write 'out.png'",
            "is a directory",
            "no file was changed",
        ],
    );
    assert_eq!(std::fs::read_to_string(&old).unwrap(), "an old image");
    dir.assert_no_temporary_files();
}

#[test]
fn unwritable_destinations_are_refused_before_rendering() {
    let dir = TempDir::new("hostile", "dest");
    dir.write("s.xml", SCENE);
    let o = luz(&dir, &["render", "-q", "s.xml", "-o", "missing/out.exr"]);
    assert_error(&o, &["cannot write 'missing/out.exr'"]);
    // A name whose temporary sibling is too long for the file system.
    let long = format!("{}.exr", "x".repeat(248));
    let o = luz(&dir, &["render", "-q", "s.xml", "-o", &long]);
    assert_error(&o, &["cannot write"]);
    let o = luz(&dir, &["render", "-q", "."]);
    assert_error(&o, &["is a directory, not a scene file"]);
    dir.assert_no_temporary_files();
    assert_eq!(dir.entries(), ["s.xml"]);
}

/// Runs luz and returns its output and wall time.
fn timed(dir: &TempDir, args: &[&str]) -> (Output, Duration) {
    let t = Instant::now();
    let o = luz(dir, args);
    (o, t.elapsed())
}

#[test]
fn a_time_budget_stops_inside_a_pass_whatever_a_sample_costs() {
    let dir = TempDir::new("hostile", "budget");
    dir.write("s.xml", SCENE);
    dir.write("endless.xml", ENDLESS_PATHS);
    // 300 000 light samples per hit: one pass of 4 spp takes about a minute; 1 s is asked.
    let (o, t) = timed(
        &dir,
        &[
            "render",
            "-q",
            "s.xml",
            "-D",
            "es=300000",
            "--time",
            "1s",
            "-o",
            "slow.exr",
        ],
    );
    assert_error(
        &o,
        &[
            "time budget of 1.000 s ended before the first pass finished",
            "nothing was written",
        ],
    );
    assert!(t < Duration::from_secs(10), "a hang: {t:?}");
    // Paths that never end (before: a hang for ever).
    let (o, t) = timed(&dir, &["render", "-q", "endless.xml", "--time", "1s"]);
    assert_error(&o, &["ended before the first pass finished"]);
    assert!(t < Duration::from_secs(10), "a hang: {t:?}");
    assert!(!dir.path("slow.exr").exists() && !dir.path("endless.exr").exists());
    dir.assert_no_temporary_files();

    // Passes of a few tens of milliseconds: the budget ends inside one, which is dropped; the image holds whole
    // passes and its header says how the render ended.
    let (o, t) = timed(
        &dir,
        &[
            "render", "-q", "s.xml", "-D", "es=300", "--time", "1500ms", "-o", "mid.exr",
        ],
    );
    assert_success(&o);
    assert!(t < Duration::from_secs(10), "{t:?}");
    let out = dir.path("mid.exr");
    let spp: u32 = attr(&out, "luz:spp").parse().unwrap();
    assert!(spp > 0 && spp.is_multiple_of(4), "whole passes: {spp}");
    assert_eq!(attr(&out, "luz:stopped_by"), "time budget");
    assert_eq!(attr(&out, "luz:interrupted"), "false");
    let img = read_exr(&out).unwrap();
    assert!(img.channel_means()[0] > 0.01, "a lit image");
}

#[test]
fn a_budget_beyond_what_a_duration_holds_is_a_clear_error() {
    let dir = TempDir::new("hostile", "huge");
    dir.write("s.xml", SCENE);
    for t in ["1e30s", "1e400s", "inf"] {
        let o = luz(&dir, &["render", "-q", "s.xml", "--time", t]);
        assert_error(&o, &["too long"]);
    }
    let o = luz(&dir, &["render", "-q", "s.xml", "--time=-1s"]);
    assert_error(&o, &["positive"]);
}

/// Starts a long render, sends `signal` after `after`, and returns its output.
fn signalled(dir: &TempDir, args: &[&str], signal: &str, after: Duration) -> Output {
    let child = luz_cmd(dir, args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start luz");
    std::thread::sleep(after);
    let status = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    child.wait_with_output().expect("wait for luz")
}

#[test]
fn sigterm_keeps_the_passes_rendered_as_ctrl_c_does() {
    let dir = TempDir::new("hostile", "sigterm");
    dir.write("s.xml", SCENE);
    // Passes of a fraction of a second, far from the 100 000 spp asked.
    let t = Instant::now();
    let o = signalled(
        &dir,
        &[
            "render", "-q", "s.xml", "-D", "es=100", "-D", "res=32", "--spp", "100000", "-o",
            "term.exr",
        ],
        "-TERM",
        Duration::from_millis(2500),
    );
    assert!(t.elapsed() < Duration::from_secs(15), "{:?}", t.elapsed());
    assert_eq!(o.status.code(), Some(130), "stderr: {}", stderr(&o));
    assert!(stderr(&o).contains("interrupted: wrote"), "{}", stderr(&o));
    let out = dir.path("term.exr");
    let spp: u32 = attr(&out, "luz:spp").parse().unwrap();
    assert!(spp > 0 && spp < 100_000 && spp.is_multiple_of(4), "{spp}");
    assert_eq!(attr(&out, "luz:interrupted"), "true");
    assert_eq!(attr(&out, "luz:stopped_by"), "signal");
    assert!(dir.path("term.png").exists());
    dir.assert_no_temporary_files();

    // A part stopped by SIGTERM holds the samples it says, and merges.
    let o = signalled(
        &dir,
        &[
            "render", "-q", "s.xml", "-D", "es=200", "--spp", "100000", "--part", "0/2", "-o",
            "p0.exr",
        ],
        "-TERM",
        Duration::from_millis(1500),
    );
    assert_eq!(o.status.code(), Some(130), "stderr: {}", stderr(&o));
    let held = attr(&dir.path("p0.exr"), "luz:samples");
    let end: u32 = held
        .strip_prefix("0..")
        .and_then(|e| e.parse().ok())
        .unwrap_or_else(|| panic!("one range from 0: {held}"));
    assert!(end > 0 && end.is_multiple_of(4), "{held}");
    let o = luz(&dir, &["merge", "--partial", "p0.exr", "-o", "m.exr"]);
    assert_success(&o);
    assert_eq!(attr(&dir.path("m.exr"), "luz:spp"), end.to_string());
}

#[test]
fn a_stop_during_a_long_first_pass_says_nothing_was_written() {
    let dir = TempDir::new("hostile", "sigint-first");
    dir.write("s.xml", SCENE);
    let t = Instant::now();
    let o = signalled(
        &dir,
        &["render", "-q", "s.xml", "-D", "es=300000", "-o", "x.exr"],
        "-INT",
        Duration::from_millis(1000),
    );
    assert!(t.elapsed() < Duration::from_secs(10), "{:?}", t.elapsed());
    assert_error(
        &o,
        &[
            "interrupted before the first pass finished",
            "nothing was written",
        ],
    );
    assert!(!dir.path("x.exr").exists());
    dir.assert_no_temporary_files();
}

#[test]
fn thousands_of_threads_are_capped_with_a_warning() {
    let dir = TempDir::new("hostile", "threads");
    dir.write("s.xml", SCENE);
    let (o, t) = timed(&dir, &["render", "-q", "s.xml", "--threads", "10000"]);
    assert_success(&o);
    let err = stderr(&o);
    assert!(
        err.contains("warning: --threads 10000 is more than the") && err.contains("; using "),
        "{err}"
    );
    assert!(t < Duration::from_secs(10), "{t:?}");
    let o = luz(&dir, &["render", "-q", "s.xml", "--threads", "1"]);
    assert_success(&o);
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
}

#[test]
fn infinite_pixels_are_an_error_and_counted_in_the_summary() {
    let dir = TempDir::new("hostile", "inf");
    dir.write("s.xml", SCENE);
    // Reflected radiance far beyond float16's 65504 (the film's default component format).
    let o = luz(
        &dir,
        &[
            "render",
            "-q",
            "s.xml",
            "-D",
            "radiance=1e9",
            "-o",
            "hot.exr",
        ],
    );
    assert_error(
        &o,
        &[
            "pixels of 'hot.exr' are not finite",
            "float16",
            "component_format",
        ],
    );
    let out = String::from_utf8_lossy(&o.stdout);
    let summary_count = out
        .split(", ")
        .find_map(|p| p.strip_suffix(" non-finite pixels -> hot.exr"))
        .unwrap_or_else(|| panic!("no pixel count in the summary: {out}"));
    let n: u64 = summary_count.parse().unwrap();
    let img = read_exr(&dir.path("hot.exr")).expect("written for inspection");
    let infinite = img
        .data
        .chunks(4)
        .filter(|p| p[..3].iter().any(|v| !v.is_finite()))
        .count() as u64;
    assert!(n > 0 && n == infinite, "summary {n}, file {infinite}");
    assert_eq!(
        attr(&dir.path("hot.exr"), "luz:nonfinite_pixels"),
        n.to_string()
    );
    // The same radiance is fine in float32, and an ordinary one in float16.
    for defines in [
        ["cf=float32", "radiance=1e9"],
        ["cf=float16", "radiance=20"],
    ] {
        let o = luz(
            &dir,
            &[
                "render", "-q", "s.xml", "-D", defines[0], "-D", defines[1], "-o", "fine.exr",
            ],
        );
        assert_success(&o);
        assert!(String::from_utf8_lossy(&o.stdout).contains(", 0 non-finite pixels"));
    }
}

#[test]
fn a_bsdf_failing_its_checks_exits_non_zero() {
    let dir = TempDir::new("hostile", "bsdf");
    let o = luz(
        &dir,
        &[
            "bsdf",
            "<bsdf type=\"phong\"><float name=\"exponent\" value=\"1e30\"/></bsdf>",
            "--samples",
            "1000",
        ],
    );
    assert_error(&o, &["checks failed", "chi2 at θi = 0°"]);
    let o = luz(
        &dir,
        &["bsdf", "<bsdf type=\"diffuse\"/>", "--samples", "1000"],
    );
    assert_success(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("all checks passed"));
}

/// An image the scene reads through an `<include>` (a texture) is an input too: rendering to
/// the EXR whose PNG preview has its name is refused, and the texture is left unchanged.
#[test]
fn a_texture_read_through_an_include_is_not_overwritten() {
    let dir = TempDir::new("hostile", "texture");
    dir.write("a.xml", SCENE);
    assert_success(&luz(&dir, &["render", "-q", "a.xml", "-o", "a.exr"]));
    let texture = std::fs::read(dir.path("a.png")).unwrap();
    dir.write(
        "inc.xml",
        r#"<scene version="3.0.0"><shape type="rectangle"><bsdf type="diffuse"><texture type="bitmap" name="reflectance"><string name="filename" value="a.png"/></texture></bsdf></shape></scene>"#,
    );
    let main = SCENE.replace(
        "<shape type=\"rectangle\"><bsdf",
        "<include filename=\"inc.xml\"/>\n<shape type=\"rectangle\"><bsdf",
    );
    dir.write("b.xml", &main);
    let o = luz(&dir, &["render", "-q", "b.xml", "-o", "a.exr"]);
    assert_error(&o, &["refusing to write", "a.png"]);
    assert_eq!(std::fs::read(dir.path("a.png")).unwrap(), texture);
    dir.assert_no_temporary_files();
}

/// Without a budget, a scene whose paths never end (a closed white sphere, roulette pushed out
/// of reach) still finishes: every path stops at 2²⁰ segments (`MAX_PATH_SEGMENTS`).
#[test]
fn endless_paths_end_without_a_budget() {
    let dir = TempDir::new("hostile", "endless");
    let one_pixel = ENDLESS_PATHS.replace("value=\"8\"", "value=\"1\"").replace(
        "name=\"sample_count\" value=\"4\"",
        "name=\"sample_count\" value=\"1\"",
    );
    dir.write("e.xml", &one_pixel);
    let o = luz(&dir, &["render", "-q", "e.xml", "--threads", "1"]);
    assert_success(&o);
    assert_eq!(attr(&dir.path("e.exr"), "luz:spp"), "1");
}
