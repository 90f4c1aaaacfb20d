//! Farm renders end to end through the `luz` binary: parts (`--part`, `--samples`, `--time`),
//! `luz merge`, its refusals, and GNU parallel running the parts as local processes.

use luz_render::image_io::{Image, read_exr, read_exr_attributes};
use luz_render::part::read_part;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

/// A fresh directory per test, removed when the test ends.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("luz-farm-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create the test directory");
        TempDir(dir)
    }

    fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn luz(dir: &TempDir, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_luz"))
        .current_dir(&dir.0)
        .args(args)
        .output()
        .expect("run luz")
}

fn text(o: &Output) -> String {
    format!(
        "status {:?}\nstdout: {}\nstderr: {}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[track_caller]
fn ok(o: Output) -> Output {
    assert!(o.status.success(), "luz failed: {}", text(&o));
    o
}

/// Asserts that luz failed cleanly with `needles` on stderr.
#[track_caller]
fn refused(o: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "luz should have failed: {}", text(o));
    assert!(!err.contains("panicked"), "luz panicked: {err}");
    for n in needles {
        assert!(err.contains(n), "expected '{n}' on stderr: {err}");
    }
}

fn attr(file: &Path, key: &str) -> String {
    let attrs = read_exr_attributes(file).unwrap_or_else(|e| panic!("{e}"));
    match attrs.iter().find(|(k, _)| k == key) {
        Some((_, v)) => v.clone(),
        None => panic!("no attribute {key} in {}: {attrs:?}", file.display()),
    }
}

/// A 40×30 scene: a diffuse sphere on a floor under an area light, an escaping background (so
/// alpha varies); the filter, sampler, spp and crop window are `-D` parameters.
const SCENE: &str = r#"<scene version="3.0.0">
<default name="filter" value="gaussian"/>
<default name="sampler" value="stratified"/>
<default name="spp" value="25"/>
<default name="cx" value="0"/>
<default name="cw" value="40"/>
<default name="border" value="false"/>
<integrator type="path"><integer name="max_depth" value="4"/></integrator>
<sensor type="perspective">
<float name="fov" value="50"/>
<transform name="to_world"><lookat origin="0, 1.2, 4" target="0, 0.4, 0" up="0, 1, 0"/></transform>
<sampler type="$sampler"><integer name="sample_count" value="$spp"/><integer name="seed" value="7"/></sampler>
<film type="hdrfilm">
<integer name="width" value="40"/><integer name="height" value="30"/>
<integer name="crop_offset_x" value="$cx"/><integer name="crop_width" value="$cw"/>
<boolean name="sample_border" value="$border"/>
<string name="pixel_format" value="rgba"/><string name="component_format" value="float32"/>
<rfilter type="$filter"/>
</film>
</sensor>
<shape type="sphere"><point name="center" value="0, 0.5, 0"/><float name="radius" value="0.5"/>
<bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.5, 0.3"/></bsdf></shape>
<shape type="rectangle"><transform name="to_world"><rotate x="1" angle="-90"/><scale value="1.5"/></transform>
<bsdf type="diffuse"/></shape>
<shape type="rectangle"><transform name="to_world"><scale value="0.5"/><rotate x="1" angle="90"/><translate y="2"/></transform>
<emitter type="area"><rgb name="radiance" value="12"/></emitter></shape>
</scene>
"#;

/// Writes the test scene into `dir` and returns its name.
fn scene(dir: &TempDir) -> &'static str {
    std::fs::write(dir.path("scene.xml"), SCENE).expect("write the scene");
    "scene.xml"
}

/// The largest |a − b| / max(|a|, |b|) over all pixels and channels (0 where both are 0), and
/// the largest |a − b|.
fn max_diff(a: &Image, b: &Image) -> (f64, f64) {
    assert_eq!(
        (a.width, a.height, a.channels),
        (b.width, b.height, b.channels)
    );
    let (mut rel, mut abs) = (0.0f64, 0.0f64);
    for (&x, &y) in a.data.iter().zip(&b.data) {
        let (x, y) = (x as f64, y as f64);
        let d = (x - y).abs();
        abs = abs.max(d);
        let m = x.abs().max(y.abs());
        if m > 0.0 {
            rel = rel.max(d / m);
        }
    }
    (rel, abs)
}

/// Float32 rounding: parts store float32 sums, each rounded once, and the merge adds them in
/// f64 and divides; a few units in the last place of the single render's pixel.
const F32_ROUNDING: f64 = 4.0 * f32::EPSILON as f64;

fn exr(dir: &TempDir, name: &str) -> Image {
    read_exr(&dir.path(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// Renders `parts` parts and the single render with `options` (`name=value` is a `-D`
/// define, anything else a `luz render` option), merges, and returns the largest relative and
/// absolute differences, and the largest relative difference of naive averaging of the parts'
/// normalized images.
fn merge_vs_single(dir: &TempDir, parts: u32, options: &[&str]) -> (f64, f64, f64) {
    let s = scene(dir);
    let mut d = Vec::new();
    for x in options {
        if x.contains('=') {
            d.push("-D");
        }
        d.push(x);
    }
    let render = |extra: &[&str]| {
        let mut args = vec!["render", "-q", s];
        args.extend(&d);
        args.extend(extra);
        ok(luz(dir, &args));
    };
    render(&["-o", "single.exr"]);
    let mut names = Vec::new();
    for k in 0..parts {
        let name = format!("part-{k}.exr");
        render(&["--part", &format!("{k}/{parts}"), "-o", &name]);
        names.push(name);
    }
    let mut args = vec!["merge"];
    args.extend(names.iter().map(String::as_str));
    args.extend(["-o", "merged.exr"]);
    let out = ok(luz(dir, &args));
    assert!(String::from_utf8_lossy(&out.stdout).contains(&format!("merged {parts} parts")));
    let (single, merged) = (exr(dir, "single.exr"), exr(dir, "merged.exr"));
    let (rel, abs) = max_diff(&single, &merged);
    assert_eq!(
        attr(&dir.path("merged.exr"), "luz:spp"),
        attr(&dir.path("single.exr"), "luz:spp")
    );
    // The wrong way: the mean of the parts' normalized images.
    let mut naive = single.clone();
    naive.data.iter_mut().for_each(|v| *v = 0.0);
    for n in &names {
        let p = read_part(&dir.path(n)).unwrap_or_else(|e| panic!("{e}"));
        let img = p.film.develop();
        for (a, b) in naive.data.iter_mut().zip(&img.data) {
            *a += b / parts as f32;
        }
    }
    let (naive_rel, _) = max_diff(&single, &naive);
    (rel, abs, naive_rel)
}

#[test]
fn merged_parts_equal_the_single_render_to_float_rounding() {
    let cases: &[(u32, &[&str])] = &[
        (1, &["filter=box"]),
        (3, &["filter=box"]),
        (7, &["filter=box"]),
        (1, &["filter=gaussian"]),
        (3, &["filter=gaussian"]),
        (7, &["filter=gaussian"]),
        (3, &["filter=gaussian", "sampler=independent"]),
        (3, &["filter=gaussian", "sampler=multijitter", "spp=18"]),
        // 21 of a stratified set of 25: the parts share the prefix of one set.
        (3, &["filter=gaussian", "--spp", "21"]),
        // A crop window whose border pixels are sampled too (sample_border).
        (3, &["filter=gaussian", "cx=9", "cw=17", "border=true"]),
    ];
    for (i, (parts, options)) in cases.iter().enumerate() {
        let dir = TempDir::new(&format!("exact-{i}"));
        let (rel, abs, naive) = merge_vs_single(&dir, *parts, options);
        println!(
            "{parts} parts {options:?}: max relative difference {rel:.3e}, absolute {abs:.3e}; averaging normalized parts: {naive:.3e}"
        );
        assert!(
            rel <= F32_ROUNDING,
            "{parts} parts {options:?}: merged differs from the single render by {rel:e} (relative)"
        );
        if *parts > 1 && options.contains(&"filter=gaussian") {
            // The test can fail: averaging normalized parts is wrong where the filter spans
            // pixels, by far more than the rounding allowed above.
            assert!(naive > 1e3 * F32_ROUNDING, "{options:?}: {naive:e}");
        }
    }
}

#[test]
fn merge_order_does_not_change_a_bit() {
    let dir = TempDir::new("order");
    merge_vs_single(&dir, 7, &["filter=gaussian"]);
    let orders: [[usize; 7]; 3] = [
        [6, 5, 4, 3, 2, 1, 0],
        [3, 0, 6, 1, 5, 2, 4],
        [1, 2, 3, 4, 5, 6, 0],
    ];
    let reference = exr(&dir, "merged.exr");
    for (i, order) in orders.iter().enumerate() {
        let mut args = vec!["merge".to_string()];
        args.extend(order.iter().map(|k| format!("part-{k}.exr")));
        let out = format!("order-{i}.exr");
        args.extend(["-o".to_string(), out.clone()]);
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        ok(luz(&dir, &a));
        let img = exr(&dir, &out);
        assert!(
            img.data
                .iter()
                .zip(&reference.data)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "order {order:?} changed the image"
        );
    }
}

#[test]
fn missing_duplicated_and_foreign_parts_are_refused() {
    let dir = TempDir::new("refuse");
    let s = scene(&dir);
    for k in 0..3 {
        ok(luz(
            &dir,
            &[
                "render",
                "-q",
                s,
                "--part",
                &format!("{k}/3"),
                "-o",
                &format!("p{k}.exr"),
            ],
        ));
    }
    // A good image the refused merges must leave alone.
    std::fs::write(dir.path("out.exr"), b"a good file").unwrap();
    let untouched = |what: &str| {
        assert_eq!(
            std::fs::read(dir.path("out.exr")).unwrap(),
            b"a good file",
            "{what} wrote over the output"
        );
    };

    let o = luz(&dir, &["merge", "p0.exr", "p2.exr", "-o", "out.exr"]);
    refused(
        &o,
        &[
            "samples 8..16 of 25 per pixel are missing",
            "part 1/3",
            "--partial",
        ],
    );
    untouched("a merge with a missing part");

    let o = luz(
        &dir,
        &[
            "merge", "p0.exr", "p1.exr", "p1.exr", "p2.exr", "-o", "out.exr",
        ],
    );
    refused(&o, &["'p1.exr' is given twice"]);
    std::fs::copy(dir.path("p1.exr"), dir.path("p1-copy.exr")).unwrap();
    let o = luz(
        &dir,
        &[
            "merge",
            "p0.exr",
            "p1.exr",
            "p1-copy.exr",
            "p2.exr",
            "-o",
            "out.exr",
        ],
    );
    refused(
        &o,
        &["'p1.exr' and 'p1-copy.exr' hold the same samples", "8..16"],
    );
    ok(luz(
        &dir,
        &["render", "-q", s, "--part", "1/2", "-o", "half.exr"],
    ));
    let o = luz(
        &dir,
        &["merge", "p0.exr", "p1.exr", "half.exr", "-o", "out.exr"],
    );
    refused(
        &o,
        &[
            "'p1.exr' and 'half.exr' overlap",
            "both hold samples 12..16",
        ],
    );
    untouched("a merge with a duplicate");

    // Foreign parts: another seed, another -D, another scene, a normal image.
    ok(luz(
        &dir,
        &[
            "render", "-q", s, "--part", "1/3", "--seed", "8", "-o", "seed.exr",
        ],
    ));
    let o = luz(
        &dir,
        &["merge", "p0.exr", "seed.exr", "p2.exr", "-o", "out.exr"],
    );
    refused(
        &o,
        &[
            "'seed.exr' does not belong with 'p0.exr'",
            "seed 8 in 'seed.exr', 7 in 'p0.exr'",
        ],
    );
    ok(luz(
        &dir,
        &[
            "render",
            "-q",
            s,
            "--part",
            "1/3",
            "-D",
            "filter=box",
            "-o",
            "box.exr",
        ],
    ));
    let o = luz(
        &dir,
        &["merge", "p0.exr", "box.exr", "p2.exr", "-o", "out.exr"],
    );
    refused(
        &o,
        &[
            "'box.exr' does not belong with 'p0.exr'",
            "-D defines",
            "filter Box",
        ],
    );
    std::fs::write(
        dir.path("other.xml"),
        SCENE.replace("0.7, 0.5, 0.3", "0.3, 0.5, 0.7"),
    )
    .unwrap();
    ok(luz(
        &dir,
        &[
            "render",
            "-q",
            "other.xml",
            "--part",
            "1/3",
            "-o",
            "other.exr",
        ],
    ));
    let o = luz(
        &dir,
        &["merge", "p0.exr", "other.exr", "p2.exr", "-o", "out.exr"],
    );
    refused(
        &o,
        &["'other.exr' does not belong with 'p0.exr'", "scene hash"],
    );
    ok(luz(&dir, &["render", "-q", s, "-o", "image.exr"]));
    let o = luz(&dir, &["merge", "p0.exr", "image.exr", "-o", "out.exr"]);
    refused(&o, &["'image.exr' is not a luz part file"]);
    untouched("a merge with a foreign part");

    // --partial writes the image of the samples present and says which.
    let o = ok(luz(
        &dir,
        &["merge", "p0.exr", "p2.exr", "--partial", "-o", "out.exr"],
    ));
    assert!(String::from_utf8_lossy(&o.stderr).contains("samples 8..16 are missing"));
    let out = dir.path("out.exr");
    assert_eq!(attr(&out, "luz:spp"), "17");
    assert_eq!(attr(&out, "luz:samples"), "0..8,16..25");
    assert_eq!(attr(&out, "luz:missing"), "8..16");
    assert!(dir.path("out.png").exists());
}

#[test]
fn raw_merges_merge_again() {
    let dir = TempDir::new("raw");
    merge_vs_single(&dir, 3, &["filter=gaussian"]);
    ok(luz(
        &dir,
        &[
            "merge",
            "--raw",
            "part-2.exr",
            "part-0.exr",
            "-o",
            "raw.exr",
        ],
    ));
    let raw = dir.path("raw.exr");
    assert_eq!(attr(&raw, "luz:samples"), "0..8,16..25");
    assert!(
        !dir.path("raw.png").exists(),
        "a raw merge is a part, not an image"
    );
    let o = luz(&dir, &["merge", "raw.exr", "-o", "x.exr"]);
    refused(
        &o,
        &["samples 8..16 of 25 per pixel are missing", "part 1/3"],
    );
    ok(luz(
        &dir,
        &["merge", "raw.exr", "part-1.exr", "-o", "again.exr"],
    ));
    let (rel, _) = max_diff(&exr(&dir, "single.exr"), &exr(&dir, "again.exr"));
    assert!(rel <= F32_ROUNDING, "{rel:e}");
}

#[test]
fn an_interrupted_part_merges_as_the_samples_it_holds() {
    let dir = TempDir::new("sigint");
    let s = scene(&dir);
    let total = "1000000";
    let mut child = Command::new(env!("CARGO_BIN_EXE_luz"))
        .current_dir(&dir.0)
        .args(["render", "-q", s, "--spp", total, "--samples", "0..1000000"])
        .args(["-o", "cut.exr"])
        .spawn()
        .expect("start luz");
    std::thread::sleep(Duration::from_millis(1500));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    assert_eq!(child.wait().unwrap().code(), Some(130));
    let cut = dir.path("cut.exr");
    assert_eq!(attr(&cut, "luz:interrupted"), "true");
    let held = attr(&cut, "luz:samples");
    let end: u32 = held
        .strip_prefix("0..")
        .and_then(|e| e.parse().ok())
        .unwrap_or_else(|| panic!("one range from 0: {held}"));
    assert!(
        end > 0 && end < 1_000_000 && end.is_multiple_of(4),
        "whole passes: {held}"
    );
    // The samples it holds and the next 8, against one process rendering both.
    let next = format!("{end}..{}", end + 8);
    let both = format!("0..{}", end + 8);
    ok(luz(
        &dir,
        &[
            "render",
            "-q",
            s,
            "--spp",
            total,
            "--samples",
            &next,
            "-o",
            "next.exr",
        ],
    ));
    ok(luz(
        &dir,
        &[
            "render",
            "-q",
            s,
            "--spp",
            total,
            "--samples",
            &both,
            "-o",
            "both.exr",
        ],
    ));
    let o = ok(luz(
        &dir,
        &[
            "merge",
            "next.exr",
            "cut.exr",
            "--partial",
            "-o",
            "merged.exr",
        ],
    ));
    assert!(String::from_utf8_lossy(&o.stderr).contains("are missing"));
    ok(luz(
        &dir,
        &["merge", "both.exr", "--partial", "-o", "one.exr"],
    ));
    let merged = dir.path("merged.exr");
    assert_eq!(attr(&merged, "luz:samples"), both);
    assert_eq!(attr(&merged, "luz:interrupted"), "true");
    let (rel, _) = max_diff(&exr(&dir, "merged.exr"), &exr(&dir, "one.exr"));
    assert!(rel <= F32_ROUNDING, "{rel:e}");
}

#[test]
fn time_budget_parts_hold_interleaved_sets() {
    let dir = TempDir::new("time");
    let s = scene(&dir);
    // sample_count 16 of a stratified sampler: sets of 16.
    for k in 0..3 {
        ok(luz(
            &dir,
            &[
                "render",
                "-q",
                s,
                "-D",
                "spp=16",
                "--time",
                "400ms",
                "--part",
                &format!("{k}/3"),
                "-o",
                &format!("t{k}.exr"),
            ],
        ));
    }
    let mut spp = 0;
    for k in 0..3u32 {
        let p = read_part(&dir.path(&format!("t{k}.exr"))).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(p.info.total, None);
        assert!(!p.info.interrupted, "a budget is not an interruption");
        let ranges = p.info.samples.ranges();
        assert!(!ranges.is_empty());
        for (j, r) in ranges.iter().enumerate() {
            // Whole sets, each set k mod 3 (adjacent sets of one part never touch); the budget
            // stops a part within a pass, so its last set may be a prefix of whole passes.
            let last = j + 1 == ranges.len();
            assert!(r.start % 16 == 0, "part {k}: {r:?}");
            assert!(
                r.len() == 16 || (last && r.len() < 16 && r.len() % 4 == 0),
                "part {k}: {r:?}"
            );
            assert_eq!((r.start / 16) % 3, k, "part {k}: {r:?}");
        }
        // Sets k, k + 3, … with none skipped.
        for (j, r) in ranges.iter().enumerate() {
            assert_eq!(r.start / 16, k + 3 * j as u32);
        }
        spp += p.info.samples.count();
    }
    ok(luz(
        &dir,
        &["merge", "t1.exr", "t0.exr", "t2.exr", "-o", "all.exr"],
    ));
    assert_eq!(attr(&dir.path("all.exr"), "luz:spp"), spp.to_string());
    assert_eq!(attr(&dir.path("all.exr"), "luz:spp_total"), "unbounded");
    let o = luz(&dir, &["merge", "t0.exr", "t2.exr", "-o", "some.exr"]);
    refused(
        &o,
        &["part 1/3 of the time-budget split is missing", "--partial"],
    );
    ok(luz(
        &dir,
        &["merge", "t0.exr", "t2.exr", "--partial", "-o", "some.exr"],
    ));
    assert_eq!(attr(&dir.path("some.exr"), "luz:missing_parts"), "1/3");
}

#[test]
fn part_options_are_checked() {
    let dir = TempDir::new("options");
    let s = scene(&dir);
    refused(
        &luz(&dir, &["render", "-q", s, "--part", "3/3"]),
        &["part 3/3 does not exist", "0 to N-1"],
    );
    refused(
        &luz(&dir, &["render", "-q", s, "--part", "30/40", "--spp", "20"]),
        &["has no samples", "at most 20 parts"],
    );
    refused(
        &luz(&dir, &["render", "-q", s, "--samples", "8..30"]),
        &["goes past the 25 samples"],
    );
    refused(
        &luz(
            &dir,
            &["render", "-q", s, "--samples", "0..8", "--time", "1s"],
        ),
        &["give --spp"],
    );
    refused(
        &luz(
            &dir,
            &["render", "-q", s, "--samples", "0..8", "--part", "0/2"],
        ),
        &["cannot be used with"],
    );
    // Default names of part files.
    ok(luz(&dir, &["render", "-q", s, "--part", "1/4"]));
    assert!(dir.path("scene.part-1-of-4.exr").exists());
    ok(luz(&dir, &["render", "-q", s, "--samples", "3..9"]));
    assert!(dir.path("scene.samples-3-9.exr").exists());
    assert!(!dir.path("scene.png").exists(), "parts have no preview");
}

/// The repository's `farm/` folder.
fn farm() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../farm")
}

#[test]
fn gnu_parallel_renders_the_parts_as_local_processes() {
    assert!(
        Command::new("parallel")
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success()),
        "GNU parallel is not installed: run farm/install-deps.sh (apt-get install -y parallel)"
    );
    let dir = TempDir::new("parallel");
    let s = scene(&dir);
    ok(luz(
        &dir,
        &["render", "-q", s, "-D", "spp=20", "-o", "single.exr"],
    ));
    // The example script: 4 parts, 2 at a time, then the merge; once on this machine, once
    // through an sshlogin file naming this machine (':' is the local computer to parallel).
    std::fs::write(dir.path("machines"), "2/:\n").unwrap();
    for (out, extra) in [("local", None), ("ssh", Some("machines"))] {
        let mut cmd = Command::new("bash");
        cmd.current_dir(&dir.0)
            .arg(farm().join("parallel/render.sh"))
            .args([s, out, "4", "--", "-D", "spp=20"])
            .env("LUZ", env!("CARGO_BIN_EXE_luz"))
            .env("JOBS", "2");
        if let Some(f) = extra {
            cmd.env("SSHLOGINFILE", f);
        }
        let o = ok(cmd.output().expect("run farm/parallel/render.sh"));
        let log = String::from_utf8_lossy(&o.stdout);
        assert!(log.contains("merged 4 parts"), "{log}");
        let merged = dir.path(&format!("{out}/scene.exr"));
        assert_eq!(attr(&merged, "luz:parts_merged"), "4");
        let (rel, _) = max_diff(&exr(&dir, "single.exr"), &read_exr(&merged).unwrap());
        println!("GNU parallel ({out}): max relative difference to the single render {rel:.3e}");
        assert!(rel <= F32_ROUNDING, "{rel:e}");
    }
    // Frames × parts in one run: the turntable's frames 0-1 (-D frame=F), 3 parts each.
    let turntable = farm().join("example/turntable.xml");
    let o = ok(Command::new("bash")
        .current_dir(&dir.0)
        .arg(farm().join("parallel/render.sh"))
        .arg(&turntable)
        .args(["frames", "3", "--", "--spp", "8"])
        .env("LUZ", env!("CARGO_BIN_EXE_luz"))
        .env("FRAMES", "0-1")
        .env("SSHLOGINFILE", "machines")
        .output()
        .expect("run farm/parallel/render.sh"));
    assert_eq!(
        String::from_utf8_lossy(&o.stdout)
            .matches("merged 3 parts")
            .count(),
        2
    );
    let t = turntable.to_str().unwrap();
    ok(luz(
        &dir,
        &[
            "render",
            "-q",
            t,
            "--spp",
            "8",
            "-D",
            "frame=1",
            "-o",
            "frame-1.exr",
        ],
    ));
    let merged = read_exr(&dir.path("frames/frame-1.exr")).unwrap();
    assert_eq!(
        attr(&dir.path("frames/frame-1.exr"), "luz:defines"),
        "frame=\"1\""
    );
    let (rel, _) = max_diff(&exr(&dir, "frame-1.exr"), &merged);
    assert!(rel <= F32_ROUNDING, "{rel:e}");
}
