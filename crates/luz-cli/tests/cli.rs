//! The `luz` binary end to end: what it writes, what its options change, and how it fails.

use luz_render::image_io::{read_exr, read_exr_attributes};
use std::path::Path;
use std::time::{Duration, Instant};

mod common;
use common::*;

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

#[test]
fn renders_a_scene_to_exr_and_png_beside_it() {
    let dir = TempDir::new("cli", "render");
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
    let dir = TempDir::new("cli", "options");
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
    let dir = TempDir::new("cli", "define");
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
    let dir = TempDir::new("cli", "bad");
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
    let dir = TempDir::new("cli", "missing");
    let o = luz(&dir, &["render", "-q", "nothing.xml"]);
    assert_error(&o, &["error: cannot read scene file 'nothing.xml'"]);
    assert!(!dir.path("nothing.exr").exists());
}

#[test]
fn thread_count_does_not_change_the_image() {
    let dir = TempDir::new("cli", "threads");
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
    let dir = TempDir::new("cli", "time");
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
    let dir = TempDir::new("cli", "options-bad");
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

// ---- `luz bsdf` ----

/// The albedo rows of `luz bsdf`'s table: (θi, [mean; 3]).
fn albedo_rows(stdout: &str) -> Vec<(f64, [f64; 3])> {
    stdout
        .lines()
        .filter_map(|l| {
            let t: Vec<&str> = l.split_whitespace().collect();
            if t.len() != 10 || t[2] != "±" {
                return None;
            }
            let n = |i: usize| t[i].parse::<f64>().ok();
            Some((n(0)?, [n(1)?, n(4)?, n(7)?]))
        })
        .collect()
}

/// Width and height from a PNG's IHDR chunk.
fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(b.starts_with(b"\x89PNG\r\n\x1a\n"), "not a PNG");
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

#[test]
fn bsdf_prints_albedo_reciprocity_chi2_and_nan_count() {
    let dir = TempDir::new("cli", "bsdf-table");
    let o = luz(
        &dir,
        &[
            "bsdf",
            r#"<bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.5, 0.2"/></bsdf>"#,
            "--samples",
            "2000",
        ],
    );
    assert_success(&o);
    let out = String::from_utf8_lossy(&o.stdout);
    let rows = albedo_rows(&out);
    let thetas: Vec<f64> = rows.iter().map(|r| r.0).collect();
    assert_eq!(
        thetas,
        [
            0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 85.0, 89.0, 89.9
        ],
        "{out}"
    );
    // Cosine-weighted sampling of a Lambertian surface: every weight is the reflectance.
    for (t, m) in &rows {
        for (c, want) in [0.8, 0.5, 0.2].iter().enumerate() {
            assert!((m[c] - want).abs() < 1e-5, "θi {t}: {m:?}\n{out}");
        }
    }
    assert!(out.contains("reciprocity: max relative"), "{out}");
    assert!(
        out.contains("= 0.000e0 over"),
        "a Lambertian f is symmetric: {out}"
    );
    // Four χ² lines for a one-sided reflector; each p well above α = 0.01/4 (fixed seed).
    let ps: Vec<f64> = out
        .lines()
        .filter(|l| l.starts_with("chi2: θi"))
        .map(|l| {
            let p = l.split("p = ").nth(1).expect("p = …");
            p.split_whitespace().next().unwrap().parse().unwrap()
        })
        .collect();
    assert_eq!(ps.len(), 4, "{out}");
    assert!(ps.iter().all(|&p| p > 0.0025), "{ps:?}");
    assert!(out.contains("NaN/Inf/negative: 0 "), "{out}");
}

#[test]
fn bsdf_writes_lobe_and_albedo_plots() {
    let dir = TempDir::new("cli", "bsdf-plot");
    std::fs::create_dir(dir.path("plots")).unwrap();
    let o = luz(
        &dir,
        &[
            "bsdf",
            r#"<bsdf type="diffuse"/>"#,
            "--samples",
            "500",
            "--plot",
            "plots/d",
            "--theta",
            "30",
        ],
    );
    assert_success(&o);
    assert_eq!(png_size(&dir.path("plots/d_lobe.png")), (650, 626));
    assert_eq!(png_size(&dir.path("plots/d_albedo.png")), (820, 580));
    // A refracting model gets both hemispheres, side by side.
    let o = luz(
        &dir,
        &[
            "bsdf",
            r#"<bsdf type="thindielectric"/>"#,
            "--samples",
            "500",
            "--plot",
            "plots/t",
        ],
    );
    assert_success(&o);
    assert_eq!(png_size(&dir.path("plots/t_lobe.png")), (1110, 626));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("chi2: not applicable"), "{out}");
    // A directory that does not exist is an error, not a panic.
    let o = luz(
        &dir,
        &["bsdf", r#"<bsdf type="diffuse"/>"#, "--plot", "nowhere/x"],
    );
    assert_error(&o, &["cannot write", "nowhere/x_lobe.png"]);
}

const BSDF_SCENE: &str = r#"<scene version="3.0.0">
<default name="r" value="0.3"/>
<bsdf type="diffuse" id="base"><float name="reflectance" value="$r"/></bsdf>
<bsdf type="twosided" id="both"><ref id="base"/></bsdf>
<shape type="sphere" id="ball">
<bsdf type="diffuse" id="inner"><float name="reflectance" value="0.7"/></bsdf>
</shape>
</scene>
"#;

#[test]
fn bsdf_from_a_scene_file_by_id() {
    let dir = TempDir::new("cli", "bsdf-file");
    dir.write("s.xml", BSDF_SCENE);
    let first = |args: &[&str]| -> f64 {
        let o = luz(&dir, args);
        assert_success(&o);
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        albedo_rows(&out)[0].1[0]
    };
    let base = ["bsdf", "--file", "s.xml", "--samples", "100", "--id"];
    let with = |id: &'static str| [&base[..], &[id]].concat();
    // A <ref> to an earlier BSDF and a <default> resolve as in a render.
    assert!((first(&with("both")) - 0.3).abs() < 1e-6);
    assert!((first(&[&with("both")[..], &["-D", "r=0.6"]].concat()) - 0.6).abs() < 1e-6);
    // A BSDF nested in a shape.
    assert!((first(&with("inner")) - 0.7).abs() < 1e-6);
}

#[test]
fn bsdf_errors_are_clear_messages_with_positions() {
    let dir = TempDir::new("cli", "bsdf-errors");
    dir.write("s.xml", BSDF_SCENE);
    let run = |args: &[&str]| {
        let o = luz(&dir, args);
        assert_eq!(o.status.code(), Some(1), "exit code 1: {}", stderr(&o));
        o
    };
    assert_error(
        &run(&["bsdf", r#"<bsdf type="diffuse">"#]),
        &["<bsdf>:1:", "malformed XML"],
    );
    assert_error(
        &run(&["bsdf", r#"<bsdf type="nope"/>"#]),
        &["<bsdf>:1:1", "unknown bsdf type 'nope'", "diffuse"],
    );
    assert_error(
        &run(&[
            "bsdf",
            "<bsdf type=\"diffuse\">\n  <float name=\"reflectanse\" value=\"1\"/>\n</bsdf>",
        ]),
        &["<bsdf>:2:3", "reflectanse"],
    );
    assert_error(
        &run(&["bsdf", r#"<shape type="sphere"/>"#]),
        &["expected a <bsdf> element, found <shape>"],
    );
    assert_error(
        &run(&["bsdf", "--file", "s.xml", "--id", "missing"]),
        &["s.xml", "no element with id 'missing'"],
    );
    assert_error(
        &run(&["bsdf", "--file", "s.xml", "--id", "ball"]),
        &["s.xml:5:1", "found <shape>"],
    );
    assert_error(
        &run(&["bsdf", "--file", "absent.xml", "--id", "x"]),
        &["cannot read scene file 'absent.xml'"],
    );
    assert_error(&run(&["bsdf"]), &["--file SCENE --id NAME"]);
}
