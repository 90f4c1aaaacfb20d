//! Instancing memory: a shapegroup is built once and every instance of it is one box in the
//! scene's BVH (a two-level BVH), so thousands of instances of a large group cost thousands of
//! transforms, not thousands of copies (1000 instances of a 20k-triangle group used to take
//! more than 6 GB).

use glam::Vec3;
use luz_core::geometry::Ray;
use luz_scene::load_str;
use std::fmt::Write;

/// A flat grid of 2·n² triangles over [−1, 1]² in the plane y = 0, as a text OBJ.
fn grid_obj(n: usize) -> String {
    let mut s = String::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, z) = (
                2.0 * i as f32 / n as f32 - 1.0,
                2.0 * j as f32 / n as f32 - 1.0,
            );
            writeln!(s, "v {x} 0 {z}").unwrap();
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i + 1;
            writeln!(s, "f {} {} {}", a, a + n + 1, a + 1).unwrap();
            writeln!(s, "f {} {} {}", a + 1, a + n + 1, a + n + 2).unwrap();
        }
    }
    s
}

#[test]
fn thousands_of_instances_share_one_group_bvh() {
    let tmp = tempfile::Builder::new()
        .prefix("luz-instances-")
        .tempdir()
        .unwrap();
    let dir = tmp.path();
    std::fs::write(dir.join("grid.obj"), grid_obj(100)).unwrap();
    let (side, count) = (50, 2500);
    let mut xml = String::from(
        r#"<scene version="3.0.0"><sensor type="perspective"/><shape type="shapegroup" id="g"><shape type="obj"><string name="filename" value="grid.obj"/></shape></shape>"#,
    );
    for k in 0..count {
        let (x, z) = ((k % side) as f32 * 3.0, (k / side) as f32 * 3.0);
        let y = k as f32 * 1e-3;
        write!(
            xml,
            r#"<shape type="instance"><ref id="g"/><transform name="to_world"><translate x="{x}" y="{y}" z="{z}"/></transform></shape>"#
        )
        .unwrap();
    }
    xml.push_str("</scene>");
    let l = load_str(&xml, "instances.xml", dir, &[]).unwrap();
    // The scene's own BVH holds one primitive per instance and no triangle.
    let st = l.scene.bvh_stats().unwrap();
    assert_eq!((st.triangles, st.analytic), (0, count), "{st:?}");
    // Each instance is where its transform puts it.
    for k in [0, 1, 777, count - 1] {
        let (x, z) = ((k % side) as f32 * 3.0, (k / side) as f32 * 3.0);
        let y = k as f32 * 1e-3;
        let ray = Ray::new(Vec3::new(x + 0.123, 10.0, z - 0.456), -Vec3::Y);
        let hit = l.scene.intersect(&ray).expect("the instance is hit");
        assert!(
            (hit.t - (10.0 - y)).abs() < 1e-5,
            "instance {k}: t = {}",
            hit.t
        );
    }
    // Between instances there is nothing.
    let ray = Ray::new(Vec3::new(1.5, 10.0, 1.5), -Vec3::Y);
    assert!(l.scene.intersect(&ray).is_none());
}
