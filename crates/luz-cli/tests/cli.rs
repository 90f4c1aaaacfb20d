//! The `luz` binary end to end: what it writes, what its options change, and how it fails.

use luz_render::image_io::{read_exr, read_exr_attributes};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

/// A fresh directory per test, removed when the test ends.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("luz-cli-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create the test directory");
        TempDir(dir)
    }

    fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }

    fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.path(name);
        std::fs::write(&p, text).expect("write a test file");
        p
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Runs `luz` in `dir` with the given arguments.
fn luz(dir: &TempDir, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_luz"))
        .current_dir(&dir.0)
        .args(args)
        .output()
        .expect("run luz")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[track_caller]
fn assert_success(o: &Output) {
    assert!(
        o.status.success(),
        "luz failed with {:?}\nstdout: {}\nstderr: {}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        stderr(o)
    );
}

/// Asserts that luz failed cleanly (an error, not a panic) with `needles` on stderr.
#[track_caller]
fn assert_error(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert!(!o.status.success(), "luz should have failed; stderr: {err}");
    assert!(!err.contains("panicked"), "luz panicked: {err}");
    assert!(err.contains("error"), "no error message: {err}");
    for n in needles {
        assert!(err.contains(n), "expected '{n}' on stderr: {err}");
    }
}

/// A 16×16 scene: a diffuse square facing the camera, lit by a small area light between them.
const SCENE: &str = r#"<scene version="3.0.0">
<default name="spp" value="4"/>
<sensor type="perspective">
<float name="fov" value="60"/>
<transform name="to_world"><lookat origin="0, 0, 4" target="0, 0, 0" up="0, 1, 0"/></transform>
<sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
<film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/></film>
</sensor>
<shape type="rectangle"><bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.5, 0.2"/></bsdf></shape>
<shape type="rectangle">
<transform name="to_world"><scale value="0.3"/><rotate x="1" angle="180"/><translate y="0.6" z="1.5"/></transform>
<emitter type="area"><rgb name="radiance" value="20"/></emitter>
</shape>
</scene>
"#;

/// A scene with a negative sphere radius on line 5, column 1.
const BAD_SCENE: &str = r#"<scene version="3.0.0">
<sensor type="perspective"/>
<shape type="sphere">
<transform name="to_world"><translate z="2"/></transform>
<float name="radius" value="-1"/>
</shape>
</scene>
"#;

fn attr(file: &Path, key: &str) -> String {
    let attrs = read_exr_attributes(file).unwrap_or_else(|e| panic!("{e}"));
    match attrs.iter().find(|(k, _)| k == key) {
        Some((_, v)) => v.clone(),
        None => panic!("no attribute {key} in {}: {attrs:?}", file.display()),
    }
}

#[test]
fn renders_a_scene_to_exr_and_png_beside_it() {
    let dir = TempDir::new("render");
    dir.write("tiny.xml", SCENE);
    let o = luz(&dir, &["render", "-q", "tiny.xml"]);
    assert_success(&o);
    let exr = dir.path("tiny.exr");
    let img = read_exr(&exr).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((img.width, img.height), (16, 16));
    let m = img.channel_means();
    assert!(
        m[0] > 0.01 && m[0] > m[1] && m[1] > m[2],
        "a lit orange square: means {m:?}"
    );
    assert!(img.data.iter().all(|v| v.is_finite()));
    let png = std::fs::read(dir.path("tiny.png")).expect("the PNG is written beside the EXR");
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"), "not a PNG");
    assert_eq!(attr(&exr, "luz:spp"), "4");
    assert_eq!(attr(&exr, "luz:spp_requested"), "4");
    assert_eq!(attr(&exr, "luz:seed"), "0");
    assert_eq!(attr(&exr, "luz:interrupted"), "false");
    // The summary names what was written.
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("16x16 at 4 spp") && out.contains("tiny.exr") && out.contains("tiny.png"),
        "{out}"
    );
}

#[test]
fn spp_seed_and_output_options() {
    let dir = TempDir::new("options");
    dir.write("tiny.xml", SCENE);
    std::fs::create_dir(dir.path("out")).unwrap();
    let o = luz(
        &dir,
        &[
            "render",
            "-q",
            "tiny.xml",
            "--spp",
            "3",
            "--seed",
            "7",
            "-o",
            "out/a.exr",
        ],
    );
    assert_success(&o);
    let a = dir.path("out/a.exr");
    assert_eq!(attr(&a, "luz:spp"), "3");
    assert_eq!(attr(&a, "luz:seed"), "7");
    assert!(
        dir.path("out/a.png").exists(),
        "the PNG goes beside the -o EXR"
    );
    assert!(
        !dir.path("tiny.exr").exists(),
        "-o replaces the default output"
    );
    // Another seed gives other noise; the same seed the same image.
    assert_success(&luz(
        &dir,
        &[
            "render", "-q", "tiny.xml", "--spp", "3", "--seed", "8", "-o", "b.exr",
        ],
    ));
    assert_success(&luz(
        &dir,
        &[
            "render", "-q", "tiny.xml", "--spp", "3", "--seed", "7", "-o", "c.exr",
        ],
    ));
    let pixels = |name: &str| read_exr(&dir.path(name)).unwrap().data;
    assert_ne!(pixels("out/a.exr"), pixels("b.exr"));
    assert_eq!(pixels("out/a.exr"), pixels("c.exr"));
    // The output must be an EXR.
    assert_error(
        &luz(&dir, &["render", "-q", "tiny.xml", "-o", "x.png"]),
        &["must end in .exr"],
    );
}

#[test]
fn defines_override_scene_defaults() {
    let dir = TempDir::new("define");
    dir.write("tiny.xml", SCENE);
    assert_success(&luz(&dir, &["render", "-q", "tiny.xml", "-D", "spp=2"]));
    assert_eq!(attr(&dir.path("tiny.exr"), "luz:spp"), "2");
    // --spp wins over the scene's sample_count, however it was set.
    assert_success(&luz(
        &dir,
        &["render", "-q", "tiny.xml", "-D", "spp=2", "--spp", "5"],
    ));
    assert_eq!(attr(&dir.path("tiny.exr"), "luz:spp"), "5");
    // A define the scene does not use is an error.
    assert_error(
        &luz(&dir, &["render", "-q", "tiny.xml", "-D", "sp=2"]),
        &["tiny.xml:1:1:", "-D sp=2", "'$sp'"],
    );
}

#[test]
fn a_scene_error_is_reported_at_its_position_and_nothing_is_overwritten() {
    let dir = TempDir::new("bad");
    dir.write("bad.xml", BAD_SCENE);
    let precious = b"an earlier render".to_vec();
    std::fs::write(dir.path("out.exr"), &precious).unwrap();
    std::fs::write(dir.path("out.png"), &precious).unwrap();
    let o = luz(&dir, &["render", "-q", "bad.xml", "-o", "out.exr"]);
    assert_error(&o, &["error: bad.xml:5:1:", "radius", "must be positive"]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(std::fs::read(dir.path("out.exr")).unwrap(), precious);
    assert_eq!(std::fs::read(dir.path("out.png")).unwrap(), precious);
    assert!(!dir.path("bad.exr").exists());
    // Malformed XML too.
    dir.write(
        "broken.xml",
        "<scene version=\"3.0.0\">\n<shape type=\"sphere\">\n</scene>\n",
    );
    let o = luz(&dir, &["render", "-q", "broken.xml", "-o", "out.exr"]);
    assert_error(&o, &["error: broken.xml:3:", "malformed XML"]);
    assert_eq!(std::fs::read(dir.path("out.exr")).unwrap(), precious);
}

#[test]
fn a_missing_scene_file_is_a_clear_error() {
    let dir = TempDir::new("missing");
    let o = luz(&dir, &["render", "-q", "nothing.xml"]);
    assert_error(&o, &["error: cannot read scene file 'nothing.xml'"]);
    assert!(!dir.path("nothing.exr").exists());
}

#[test]
fn thread_count_does_not_change_the_image() {
    let dir = TempDir::new("threads");
    dir.write("tiny.xml", SCENE);
    for (threads, out) in [("1", "t1.exr"), ("2", "t2.exr")] {
        let o = luz(
            &dir,
            &[
                "render",
                "-q",
                "tiny.xml",
                "--threads",
                threads,
                "--seed",
                "11",
                "-o",
                out,
            ],
        );
        assert_success(&o);
    }
    let (a, b) = (
        read_exr(&dir.path("t1.exr")).unwrap(),
        read_exr(&dir.path("t2.exr")).unwrap(),
    );
    assert_eq!((a.width, a.height), (b.width, b.height));
    let bits = |img: &luz_render::image_io::Image| {
        img.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    };
    assert!(
        bits(&a) == bits(&b),
        "the pixels differ between 1 and 2 threads"
    );
    assert_eq!(
        std::fs::read(dir.path("t1.png")).unwrap(),
        std::fs::read(dir.path("t2.png")).unwrap()
    );
    // The headers differ only in the measured render time.
    let header = |name: &str| {
        let mut a = read_exr_attributes(&dir.path(name)).unwrap();
        a.retain(|(k, _)| k != "luz:render_seconds");
        a.sort();
        a
    };
    assert_eq!(header("t1.exr"), header("t2.exr"));
    assert_error(
        &luz(&dir, &["render", "-q", "tiny.xml", "--threads", "0"]),
        &["--threads must be at least 1"],
    );
}

#[test]
fn a_time_budget_stops_the_render_and_records_the_spp_reached() {
    let dir = TempDir::new("time");
    dir.write("tiny.xml", SCENE);
    let start = Instant::now();
    let o = luz(&dir, &["render", "-q", "tiny.xml", "--time", "1s"]);
    let took = start.elapsed();
    assert_success(&o);
    assert!(took >= Duration::from_secs(1), "stopped after {took:?}");
    assert!(took < Duration::from_secs(60), "ran for {took:?}");
    let exr = dir.path("tiny.exr");
    let spp: u32 = attr(&exr, "luz:spp").parse().expect("a number of samples");
    assert!(spp >= 1, "spp {spp}");
    assert_eq!(attr(&exr, "luz:spp_requested"), "unbounded");
    assert_eq!(attr(&exr, "luz:interrupted"), "false");
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains(&format!("at {spp} spp")), "{out}");
    // With --spp too, whichever comes first.
    let start = Instant::now();
    assert_success(&luz(
        &dir,
        &["render", "-q", "tiny.xml", "--time", "5m", "--spp", "2"],
    ));
    assert!(start.elapsed() < Duration::from_secs(60));
    assert_eq!(attr(&exr, "luz:spp"), "2");
}

#[test]
fn bad_options_are_rejected_with_a_clear_message() {
    let dir = TempDir::new("options-bad");
    dir.write("tiny.xml", SCENE);
    for bad in ["spp", "=2", ""] {
        let o = luz(&dir, &["render", "-q", "tiny.xml", "-D", bad]);
        assert_error(&o, &["-D", "expected name=value"]);
    }
    let cases = [
        ("abc", "is not a duration like 30s"),
        ("5x", "unknown time unit 'x'"),
        ("0s", "must be positive"),
        ("-1s", "must be positive"),
        ("", "is not a duration"),
    ];
    for (time, msg) in cases {
        let o = luz(
            &dir,
            &["render", "-q", "tiny.xml", &format!("--time={time}")],
        );
        assert_error(&o, &["--time", msg]);
    }
    assert_error(
        &luz(&dir, &["render", "-q", "tiny.xml", "--spp", "0"]),
        &["--spp must be at least 1"],
    );
    assert_error(
        &luz(&dir, &["render", "-q", "tiny.xml", "--spp", "many"]),
        &["--spp"],
    );
    assert!(
        !dir.path("tiny.exr").exists(),
        "nothing is rendered after a bad option"
    );
}

