//! Ctrl-C (SIGINT) during a long render writes what was rendered, with the spp reached in the
//! EXR header, and exits with 130.

use luz_render::image_io::{read_exr, read_exr_attributes};
use std::process::Command;
use std::time::Duration;

#[test]
fn sigint_keeps_the_passes_already_rendered() {
    let dir = std::env::temp_dir().join(format!("luz-interrupt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // The Cornell box (a file with no external references) at 64×64: a 4-spp pass takes
    // milliseconds, so the first passes are done by the signal even on a loaded machine (at
    // 256×256 a pass took over 2.5 s there once).
    let box_xml = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/cornell-box.xml");
    let xml = std::fs::read_to_string(box_xml)
        .unwrap()
        .replace(r#"name="width" value="256""#, r#"name="width" value="64""#)
        .replace(
            r#"name="height" value="256""#,
            r#"name="height" value="64""#,
        );
    assert!(
        xml.contains(r#"value="64""#),
        "the box's film size is where this test expects it"
    );
    let scene = dir.join("cornell-box-64.xml");
    std::fs::write(&scene, xml).unwrap();
    let out = dir.join("partial.exr");
    let mut child = Command::new(env!("CARGO_BIN_EXE_luz"))
        .args(["render"])
        .arg(&scene)
        .args(["--spp", "100000", "-q", "-o"])
        .arg(&out)
        .spawn()
        .expect("start luz");
    // Long enough for many 4-spp passes of the 64×64 box, far short of 100000 spp.
    std::thread::sleep(Duration::from_millis(2500));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    let code = child.wait().expect("wait for luz");
    assert_eq!(
        code.code(),
        Some(130),
        "an interrupted render exits with 130"
    );

    let attrs = read_exr_attributes(&out).expect("the partial render was written");
    let get = |k: &str| {
        attrs
            .iter()
            .find(|(a, _)| a == k)
            .map(|(_, v)| v.clone())
            .unwrap()
    };
    let spp: u32 = get("luz:spp").parse().unwrap();
    assert!(
        spp > 0 && spp < 100_000 && spp.is_multiple_of(4),
        "whole passes only: {spp}"
    );
    assert_eq!(get("luz:interrupted"), "true");
    assert_eq!(get("luz:spp_requested"), "100000");
    let img = read_exr(&out).unwrap();
    let m = img.channel_means();
    assert!(
        m[0] > 0.2 && m[0] < 0.28,
        "a real image, not an empty one: {m:?}"
    );
    assert!(dir.join("partial.png").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
