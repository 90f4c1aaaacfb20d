//! Shading normals must neither leak light through a surface nor leave black pixels where they
//! disagree with the geometric normal.

use luz_tests::{mean_and_stderr, render_str, root};

fn sensor(origin: &str, target: &str, size: u32) -> String {
    format!(
        r#"<sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="{origin}" target="{target}" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="{size}"/><integer name="height" value="{size}"/><rfilter type="box"/></film>
    </sensor>"#
    )
}

/// A 2×2 quad in the z = 0 plane whose vertex normals lean 70° away from +z, in four
/// directions, so that across the quad they disagree strongly with the geometric normal.
fn write_bent_quad(dir: &std::path::Path) -> std::path::PathBuf {
    let (s, c) = (70f32.to_radians().sin(), 70f32.to_radians().cos());
    let ply = format!(
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
         property float nx\nproperty float ny\nproperty float nz\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\
         -1 -1 0 {s} 0 {c}\n1 -1 0 0 {s} {c}\n1 1 0 -{s} 0 {c}\n-1 1 0 0 -{s} {c}\n4 0 1 2 3\n"
    );
    let path = dir.join("bent_quad.ply");
    std::fs::write(&path, ply).unwrap();
    path
}

/// A fresh temporary folder, removed when it drops (also when the test fails).
fn temp_dir(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(&format!("luz-shading-{name}-"))
        .tempdir()
        .unwrap()
}

fn quad_scene(quad: &std::path::Path, light_z: f32, camera: &str) -> String {
    format!(
        r#"<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="2"/></integrator>
    {camera}
    <shape type="ply"><string name="filename" value="{}"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8"/></bsdf></shape>
    <emitter type="point"><point name="position" x="0.2" y="0.1" z="{light_z}"/><rgb name="intensity" value="5"/></emitter>
</scene>"#,
        quad.display()
    )
}

#[test]
fn light_below_a_surface_never_reaches_the_side_above() {
    let dir = temp_dir("leak");
    let quad = write_bent_quad(dir.path());
    let xml = quad_scene(&quad, -1.0, &sensor("0, 0, 4", "0, 0, 0", 24));
    let img = render_str(&xml, 16, 0).image;
    let max = img
        .data
        .chunks(4)
        .map(|p| p[0].max(p[1]).max(p[2]))
        .fold(0.0f32, f32::max);
    assert_eq!(max, 0.0, "light leaked through the surface");
}

#[test]
fn grazing_views_below_the_shading_horizon_are_not_black() {
    let dir = temp_dir("black");
    let quad = write_bent_quad(dir.path());
    // Nearly edge-on: for much of the quad the view direction is below the bent normals' horizon.
    let xml = quad_scene(&quad, 1.5, &sensor("0, -3, 0.6", "0, 0, 0", 32));
    let out = render_str(&xml, 16, 0);
    let img = &out.image;
    // Pixels that see the quad (alpha 1) must all be lit: the light is above every point.
    let (mut seen, mut black) = (0, 0);
    for p in img.data.chunks(4) {
        if p[3] == 1.0 {
            seen += 1;
            if p[0] <= 0.0 {
                black += 1;
            }
        }
    }
    assert!(
        seen > 40,
        "the quad must cover part of the image ({seen} pixels)"
    );
    assert_eq!(black, 0, "{black} of {seen} quad pixels are black");
    assert_eq!(out.stats.nonfinite, 0);
}

#[test]
fn smooth_mesh_in_a_furnace_neither_gains_nor_loses_much_energy() {
    // Diffuse ρ under constant L: the analytic sphere gives exactly ρL (tests/furnace.rs). A
    // faceted sphere with interpolated normals may lose a little where lobes are cut at the
    // geometric horizon, but never gains, and is never black.
    let xml = format!(
        r#"<scene version="3.0.0">
    <integrator type="path"/>
    {}
    <emitter type="constant"><rgb name="radiance" value="1"/></emitter>
    <shape type="obj"><string name="filename" value="scenes/meshes/sphere_smooth.obj"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></shape>
</scene>"#,
        sensor("0, 0, 5", "0, 0, 0", 32)
    );
    let _ = root();
    let images: Vec<_> = (0..8).map(|s| render_str(&xml, 16, s).image).collect();
    let inside = |x: u32, y: u32| {
        let (dx, dy) = (x as f32 + 0.5 - 16.0, y as f32 + 0.5 - 16.0);
        // The unit sphere spans 16/tan(20°)/5 ≈ 8.8 pixels; stay inside its silhouette.
        (dx * dx + dy * dy).sqrt() < 7.5
    };
    let (m, se) = mean_and_stderr(&images, inside, 1);
    assert!(m <= 0.5 + 5.0 * se, "energy gained: {m} ± {se} > 0.5");
    assert!(m > 0.45, "too much energy lost: {m}");
    for img in &images {
        for y in 0..32 {
            for x in 0..32 {
                if inside(x, y) {
                    assert!(img.pixel(x, y)[1] > 0.0, "black pixel at ({x}, {y})");
                }
            }
        }
    }
}
