//! Hits closer than 1e-4 to the ray origin must be found. obvhs' CWBVH node test clamps t_min to
//! 1e-4 whatever the ray's t_min; `Scene` works around it by tracing in a space scaled by 2^20
//! (see `Scene::bvh_scale`). Before that, a ray leaving the top face of a 1e-4-thin slab missed
//! its bottom face whenever the BVH put that face in a node of its own — which depended on where
//! unrelated geometry was (here: a light 0.50005 below), so thin media leaked and lost energy.

use glam::Vec3;
use luz_core::geometry::Ray;

fn slab(light_z: f64, half: f64, scale: f64) -> luz_scene::LoadedScene {
    let xml = format!(
        r#"<scene version="3.0.0">
    <sensor type="perspective"><film type="hdrfilm"><integer name="width" value="4"/><integer name="height" value="4"/></film></sensor>
    <shape type="rectangle">
        <transform name="to_world"><scale value="{s10}"/><translate z="{light_z}"/></transform>
        <emitter type="area"><rgb name="radiance" value="1"/></emitter>
    </shape>
    <shape type="cube">
        <transform name="to_world"><scale x="{s10}" y="{s10}" z="{half}"/></transform>
        <bsdf type="null"/>
    </shape>
</scene>"#,
        s10 = 10.0 * scale,
    );
    luz_scene::load_str(&xml, "slab.xml", &luz_tests::root(), &[]).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_far_face_of_a_thin_slab_is_hit_wherever_other_geometry_is() {
    for light_z in [-0.50004, -0.50005, -0.50006, -0.25005, -1.00005, -2.00005] {
        let loaded = slab(light_z, 5e-5, 1.0);
        for i in 0..200 {
            let x = (i as f32 / 200.0 - 0.5) * 4.0;
            // From just inside the top face, downwards (a ray spawned off the entry face).
            let o = Vec3::new(x, 0.3 * x, 5e-5 - 3e-6);
            let r = Ray::new(o, Vec3::new(0.01, 0.02, -1.0).normalize());
            let h = loaded.scene.intersect(&r).expect("the slab's far face");
            assert!(
                (h.t - 9.7e-5).abs() < 1e-6,
                "light at z = {light_z}, x = {x}: first hit at t = {} (the far face is at 9.7e-5)",
                h.t
            );
            let shadow = Ray { tmax: 2e-4, ..r };
            assert!(
                loaded.scene.occluded(&shadow),
                "light at z = {light_z}: occlusion missed"
            );
        }
    }
}

#[test]
fn a_micrometre_scene_is_intersected_like_a_metre_one() {
    // The same slab scene scaled by 1e-6 (thickness 1e-10 would be below the ray offset; scale
    // the thickness with it only down to 1e-4 · 1e-3).
    let loaded = slab(-0.5e-3, 5e-8, 1e-3);
    for i in 0..100 {
        let x = (i as f32 / 100.0 - 0.5) * 4e-3;
        let o = Vec3::new(x, 0.3 * x, 1e-3);
        let r = Ray::new(o, Vec3::new(0.01, 0.02, -1.0).normalize());
        let first = loaded.scene.intersect(&r).expect("top face");
        let top = (1e-3 - 5e-8) / -r.d.z;
        assert!((first.t - top).abs() < 1e-8, "t = {} vs {top}", first.t);
        let inside = Ray::new(r.at(first.t) + 1e-9 * r.d, r.d);
        let second = loaded.scene.intersect(&inside).expect("bottom face");
        let across = 1e-7 / -r.d.z - 1e-9;
        assert!(
            (second.t - across).abs() < 2e-9,
            "t = {} vs {across}",
            second.t
        );
    }
}
