//! Stiff scenes checked against closed forms where a reference renderer cannot be trusted.
//!
//! `scenes/stiff/mixed-scales.xml` puts a disk light of radius 2 mm 6 mm above a ground sphere of
//! radius 10⁵ (top at y = 0). Directly below the disk's centre the irradiance from a parallel
//! disk of radiance L is E = πL·r²/(r² + h²) (Lambert's disk formula), so the diffuse ground of
//! albedo ρ leaves radiance ρL·r²/(r² + h²) — here 0.1·ρL. Single bounce (max_depth 2), the
//! distant sun removed, the camera's pixel over that point must show exactly that.

use luz_tests::{mean_and_stderr, render_str, root};

#[test]
fn ground_under_a_millimetre_disk_light_gets_lamberts_irradiance() {
    let xml = std::fs::read_to_string(root().join("scenes/stiff/mixed-scales.xml")).unwrap();
    let xml = xml.replace(
        r#"<integer name="max_depth" value="5"/>"#,
        r#"<integer name="max_depth" value="2"/>"#,
    );
    // Drop the sun (the sphere light 2·10⁵ away).
    let i = xml
        .find(r#"<point name="center" x="100000""#)
        .expect("sun sphere");
    let start = xml[..i].rfind("<shape").unwrap();
    let end = i + xml[i..].find("</shape>").unwrap() + "</shape>".len();
    let xml = format!("{}{}", &xml[..start], &xml[end..])
        .replace("$spp", "16")
        .replace("$res", "96");
    let xml = xml
        .replace(r#"<default name="spp" value="64"/>"#, "")
        .replace(r#"<default name="res" value="96"/>"#, "");
    let images: Vec<_> = (0..8).map(|s| render_str(&xml, 64, s).image).collect();
    // The point (0, 0, 0.003) projects to about pixel (47.5, 68.9) of the 96×96 view.
    let (r, h) = (0.002f64, 0.006f64);
    for (c, rho) in [0.5f64, 0.55, 0.45].into_iter().enumerate() {
        let expected = rho * 8.0 * r * r / (r * r + h * h);
        let (m, se) = mean_and_stderr(
            &images,
            |x, y| (47..=48).contains(&x) && (68..=69).contains(&y),
            c,
        );
        // The irradiance falls off by < 0.5% across these 2×2 pixels; 5σ plus that slack.
        assert!(
            (m - expected).abs() <= 5.0 * se + 0.005 * expected,
            "channel {c}: {m:.5} ± {se:.5}, Lambert's disk gives {expected:.5}"
        );
    }
}
