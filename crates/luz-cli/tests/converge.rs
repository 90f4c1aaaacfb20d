//! `luz converge` end to end: the schedule it writes, that its error falls as Monte Carlo error
//! must (relMSE ∝ 1/spp), that its cumulative snapshots are as good as independent renders of the
//! same spp, and how it fails on a mismatched reference.

use luz_render::image_io::{Image, read_exr};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("luz-converge-{}-{name}", std::process::id()));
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

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "luz failed: {}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A small diffuse scene under a sky and a point light, `$res` pixels square.
const SCENE: &str = r#"<scene version="3.0.0">
    <default name="res" value="32"/>
    <integrator type="path"><integer name="max_depth" value="4"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0, 1, 4" target="0, 0.3, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/></film>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world"><rotate x="1" angle="-90"/><scale value="3"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.6"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="0.5" z="0"/><float name="radius" value="0.5"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.4, 0.2"/></bsdf>
    </shape>
    <emitter type="constant"><rgb name="radiance" value="0.5"/></emitter>
    <emitter type="point"><point name="position" x="1" y="2" z="1"/><rgb name="intensity" value="3"/></emitter>
</scene>"#;

/// relMSE computed here, independently of luz_validate: mean of (x − r)² / (r² + 0.01).
fn rel_mse(a: &Image, r: &Image) -> f64 {
    let mut s = 0.0;
    for y in 0..a.height {
        for x in 0..a.width {
            for c in 0..3 {
                let (p, q) = (a.pixel(x, y)[c] as f64, r.pixel(x, y)[c] as f64);
                s += (p - q).powi(2) / (q * q + 0.01);
            }
        }
    }
    s / (a.width * a.height * 3) as f64
}

fn read_csv(path: &Path) -> Vec<(f64, u32, f64, f64)> {
    let text = std::fs::read_to_string(path).expect("csv written");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("seconds,spp,relMSE,RMSE"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 4, "{l}");
            (
                f[0].parse().unwrap(),
                f[1].parse().unwrap(),
                f[2].parse().unwrap(),
                f[3].parse().unwrap(),
            )
        })
        .collect()
}

fn setup(dir: &TempDir) {
    std::fs::write(dir.path("scene.xml"), SCENE).unwrap();
    // Reference: 1024 spp with a seed none of the converge steps uses.
    ok(&luz(
        dir,
        &[
            "render",
            "scene.xml",
            "--spp",
            "1024",
            "--seed",
            "1000",
            "-o",
            "ref.exr",
            "-q",
        ],
    ));
}

#[test]
fn error_falls_as_one_over_spp_and_matches_independent_renders() {
    let dir = TempDir::new("curve");
    setup(&dir);
    ok(&luz(
        &dir,
        &[
            "converge",
            "scene.xml",
            "--ref",
            "ref.exr",
            "--spp-max",
            "64",
            "--seed",
            "5",
            "-o",
            "c.csv",
            "-q",
        ],
    ));
    let rows = read_csv(&dir.path("c.csv"));
    let spps: Vec<u32> = rows.iter().map(|r| r.1).collect();
    assert_eq!(spps, vec![1, 2, 4, 8, 16, 32, 64]);
    for w in rows.windows(2) {
        assert!(w[1].0 > w[0].0, "cumulative seconds must grow: {rows:?}");
    }
    for r in &rows {
        assert!(r.2.is_finite() && r.2 > 0.0 && r.3.is_finite() && r.3 > 0.0);
    }
    // Pure variance: relMSE(n) ≈ σ²(1/n + 1/1024), so relMSE(64)/relMSE(1) ≈ 0.017. Bounds
    // leave room for noise in the estimate of σ² itself; a snapshot that kept only the last
    // increment (32 spp) or weighted increments wrongly would sit well above 0.04.
    let ratio = rows[6].2 / rows[0].2;
    eprintln!("relMSE(64 spp) / relMSE(1 spp) = {ratio:.4}");
    assert!(ratio > 0.008 && ratio < 0.035, "{ratio}");

    // The 64-spp snapshot against a single independent 64-spp render (its relMSE computed here).
    let reference = read_exr(&dir.path("ref.exr")).unwrap();
    ok(&luz(
        &dir,
        &[
            "render",
            "scene.xml",
            "--spp",
            "64",
            "--seed",
            "77",
            "-o",
            "single.exr",
            "-q",
        ],
    ));
    let single = rel_mse(&read_exr(&dir.path("single.exr")).unwrap(), &reference);
    let ours = rows[6].2;
    eprintln!("relMSE at 64 spp: converge {ours:.4e}, single render {single:.4e}");
    assert!(
        (ours / single - 1.0).abs() < 0.2,
        "cumulative snapshot {ours} vs independent render {single}"
    );

    let png = image::open(dir.path("c.png"))
        .expect("plot written")
        .to_rgb8();
    assert_eq!((png.width(), png.height()), (860, 600));
    assert!(
        png.pixels().any(|p| p.0 == [31, 90, 200]),
        "the curve is drawn"
    );
}

#[test]
fn a_reference_of_another_size_is_refused_unless_the_defines_match() {
    let dir = TempDir::new("defines");
    std::fs::write(dir.path("scene.xml"), SCENE).unwrap();
    ok(&luz(
        &dir,
        &[
            "render",
            "scene.xml",
            "--spp",
            "16",
            "-D",
            "res=16",
            "-o",
            "small.exr",
            "-q",
        ],
    ));
    let out = luz(
        &dir,
        &[
            "converge",
            "scene.xml",
            "--ref",
            "small.exr",
            "--spp-max",
            "2",
            "-q",
        ],
    );
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("32x32") && err.contains("16x16"), "{err}");
    assert!(!dir.path("scene.converge.csv").exists());

    ok(&luz(
        &dir,
        &[
            "converge",
            "scene.xml",
            "--ref",
            "small.exr",
            "--spp-max",
            "3",
            "-D",
            "res=16",
            "-q",
        ],
    ));
    let rows = read_csv(&dir.path("scene.converge.csv"));
    assert_eq!(rows.iter().map(|r| r.1).collect::<Vec<_>>(), vec![1, 2, 3]);

    let out = luz(
        &dir,
        &["converge", "scene.xml", "--ref", "missing.exr", "-q"],
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.exr"));
}

#[test]
fn a_time_budget_ends_the_schedule_before_a_step_that_would_overrun_it() {
    let dir = TempDir::new("time");
    std::fs::write(dir.path("scene.xml"), SCENE).unwrap();
    ok(&luz(
        &dir,
        &["render", "scene.xml", "--spp", "16", "-o", "ref.exr", "-q"],
    ));
    // Without the budget this schedule would run to 2^24 spp (hours).
    ok(&luz(
        &dir,
        &[
            "converge",
            "scene.xml",
            "--ref",
            "ref.exr",
            "--spp-max",
            "16777216",
            "--time",
            "1s",
            "-q",
        ],
    ));
    let rows = read_csv(&dir.path("scene.converge.csv"));
    let last = rows.last().expect("at least the first step");
    assert!(rows.len() >= 2, "{rows:?}");
    assert!(last.1 < 16_777_216, "{rows:?}");
    // The next step would have doubled the time: stopping means the budget was about to be
    // passed (slack for a loaded machine: the per-sample time is measured, not assumed).
    assert!(
        last.0 < 3.0,
        "the schedule overran its 1 s budget: {rows:?}"
    );
    assert!(2.0 * last.0 > 0.25, "stopped far too early: {rows:?}");
}

#[test]
fn with_a_stratified_sampler_every_step_is_a_fresh_render_of_its_spp() {
    // A union of the increments' small sets (1, 1, 2, 4, …) stratifies far worse than one set
    // of spp_k: each step must be the render a user gets by asking for spp_k.
    let dir = TempDir::new("stratified");
    setup(&dir);
    // float32 output: hdrfilm's default float16 would round the single renders' pixels.
    let scene = SCENE
        .replace(
            "<film ",
            r#"<sampler type="multijitter"><integer name="sample_count" value="4"/></sampler><film "#,
        )
        .replace(
            "</film>",
            r#"<string name="component_format" value="float32"/></film>"#,
        );
    std::fs::write(dir.path("mj.xml"), scene).unwrap();
    let seed = 5;
    ok(&luz(
        &dir,
        &[
            "converge",
            "mj.xml",
            "--ref",
            "ref.exr",
            "--spp-max",
            "16",
            "--seed",
            "5",
            "-o",
            "c.csv",
            "-q",
        ],
    ));
    let rows = read_csv(&dir.path("c.csv"));
    assert_eq!(
        rows.iter().map(|r| r.1).collect::<Vec<_>>(),
        [1, 2, 4, 8, 16]
    );
    let reference = read_exr(&dir.path("ref.exr")).unwrap();
    for (k, r) in rows.iter().enumerate() {
        let (spp, s) = (r.1.to_string(), (seed + k).to_string());
        ok(&luz(
            &dir,
            &[
                "render", "mj.xml", "--spp", &spp, "--seed", &s, "-o", "one.exr", "-q",
            ],
        ));
        let single = rel_mse(&read_exr(&dir.path("one.exr")).unwrap(), &reference);
        // The CSV holds 7 significant digits.
        assert!(
            (r.2 / single - 1.0).abs() < 1e-5,
            "step {k} ({spp} spp): converge {} vs `luz render --spp {spp} --seed {s}` {single}",
            r.2
        );
    }
}
