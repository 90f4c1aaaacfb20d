//! The eight-lane `path` loop (`luz_render::lanes`): which scenes it renders, and that its image
//! is the one-path loop's, bit for bit (pixels, sample and ray counts), whatever the scene's
//! depths, lights and BSDF mix, and that a stop still ends its render within a pass.

use luz_render::lanes::LaneScene;
use luz_render::renderer::{Output, Stop};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

fn load_file(rel: &str) -> luz_scene::LoadedScene {
    luz_scene::load_file(&scenes_dir().join(rel), &[]).unwrap_or_else(|e| panic!("{e}"))
}

fn load_str(xml: &str) -> luz_scene::LoadedScene {
    luz_scene::load_str(xml, "lanes.xml", Path::new("."), &[]).unwrap_or_else(|e| panic!("{e}"))
}

fn in_lanes(l: &luz_scene::LoadedScene) -> bool {
    LaneScene::of(&l.scene, &*l.integrator).is_some()
}

fn render(l: &luz_scene::LoadedScene, spp: u32, lanes: bool) -> Output {
    let mut s = l.render_settings(Some(spp), Some(7), None).unwrap();
    s.lanes = lanes;
    l.render(&s)
}

/// Both loops' renders of `l`: every pixel's bits, the sample and ray counts.
fn assert_same(l: &luz_scene::LoadedScene, spp: u32, what: &str) {
    let (a, b) = (render(l, spp, true), render(l, spp, false));
    assert_eq!(a.stats.samples, b.stats.samples, "{what}: samples");
    assert_eq!(a.stats.rays, b.stats.rays, "{what}: rays");
    assert_eq!(
        a.stats.nonfinite, b.stats.nonfinite,
        "{what}: non-finite samples"
    );
    let (pa, pb) = (&a.image.data, &b.image.data);
    assert_eq!(pa.len(), pb.len());
    let differ = pa
        .iter()
        .zip(pb)
        .filter(|(x, y)| x.to_bits() != y.to_bits())
        .count();
    assert_eq!(differ, 0, "{what}: {differ} of {} values differ", pa.len());
    // Not a blank image: the comparison means something.
    assert!(pa.iter().any(|&v| v > 0.0), "{what}: black image");
}

#[test]
fn the_cornell_box_renders_in_lanes_to_the_one_path_image() {
    let l = load_file("cornell-box.xml");
    assert!(in_lanes(&l));
    assert_same(&l, 4, "cornell-box");
}

#[test]
fn the_edge_on_light_renders_in_lanes_to_the_one_path_image() {
    let l = load_file("stiff/edge-on-light.xml");
    assert!(in_lanes(&l));
    assert_same(&l, 8, "edge-on-light");
}

/// A box of rectangles and a cube with two area lights of different sizes and radiances (one
/// close to a wall, so that some lanes take the spherical-rectangle branch), a two-sided
/// diffuse: `$INTEGRATOR` replaced per case.
const ROOM: &str = r#"<scene version="3.0.0">
$INTEGRATOR
<sensor type="perspective">
  <float name="fov" value="50"/>
  <transform name="to_world"><lookat origin="0, 0, 3.6" target="0, 0, 0" up="0, 1, 0"/></transform>
  <sampler type="independent"><integer name="sample_count" value="4"/></sampler>
  <film type="hdrfilm"><integer name="width" value="48"/><integer name="height" value="40"/>
    <rfilter type="gaussian"/></film>
</sensor>
<bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.8, 0.8, 0.8"/></bsdf>
<bsdf type="diffuse" id="red"><rgb name="reflectance" value="0.7, 0.1, 0.1"/></bsdf>
<bsdf type="twosided" id="green"><bsdf type="diffuse"><rgb name="reflectance" value="0.1, 0.6, 0.1"/></bsdf></bsdf>
<shape type="rectangle"><transform name="to_world"><scale value="1.5"/><translate z="-1.5"/></transform><ref id="white"/></shape>
<shape type="rectangle"><transform name="to_world"><scale value="1.5"/><rotate x="1" angle="-90"/><translate y="-1.5"/></transform><ref id="white"/></shape>
<shape type="rectangle"><transform name="to_world"><scale value="1.5"/><rotate y="1" angle="90"/><translate x="-1.5"/></transform><ref id="red"/></shape>
<shape type="rectangle"><transform name="to_world"><scale value="1.5"/><rotate y="1" angle="-90"/><translate x="1.5"/></transform><ref id="green"/></shape>
<shape type="cube"><transform name="to_world"><scale value="0.4"/><rotate y="1" angle="30"/><translate x="0.3" y="-1.1"/></transform><ref id="white"/></shape>
<shape type="rectangle">
  <transform name="to_world"><scale value="0.3"/><rotate x="1" angle="90"/><translate y="1.49"/></transform>
  <ref id="white"/><emitter type="area"><rgb name="radiance" value="12, 11, 9"/></emitter>
</shape>
<shape type="rectangle">
  <transform name="to_world"><scale x="0.6" y="0.2"/><rotate y="1" angle="90"/><translate x="-1.45" y="0.8"/></transform>
  <ref id="white"/><emitter type="area"><rgb name="radiance" value="2, 3, 5"/></emitter>
</shape>
</scene>
"#;

fn room(integrator: &str) -> luz_scene::LoadedScene {
    load_str(&ROOM.replace("$INTEGRATOR", integrator))
}

#[test]
fn every_depth_limit_and_roulette_gives_the_one_path_image() {
    for integrator in [
        r#"<integrator type="path"/>"#,
        r#"<integrator type="path"><integer name="max_depth" value="1"/></integrator>"#,
        r#"<integrator type="path"><integer name="max_depth" value="2"/></integrator>"#,
        r#"<integrator type="path"><integer name="max_depth" value="4"/><integer name="rr_depth" value="1"/></integrator>"#,
        r#"<integrator type="path"><integer name="rr_depth" value="2"/><boolean name="hide_emitters" value="true"/></integrator>"#,
    ] {
        let l = room(integrator);
        assert!(in_lanes(&l), "{integrator}");
        assert_same(&l, 8, integrator);
    }
}

#[test]
fn spheres_among_meshes_give_the_one_path_image_in_lanes() {
    // The cube becomes a sphere, and two more spheres (one with inward normals) join it: the
    // lanes then mix flat and sphere interactions.
    let xml = ROOM
        .replace("$INTEGRATOR", r#"<integrator type="path"/>"#)
        .replace(r#"<shape type="cube">"#, r#"<shape type="sphere">"#)
        .replace(
            "</scene>",
            r#"<shape type="sphere"><point name="center" x="-0.7" y="0.5" z="-0.6"/><float name="radius" value="0.35"/><ref id="red"/></shape>
<shape type="sphere"><point name="center" x="0.8" y="0.7" z="0.2"/><float name="radius" value="0.3"/><boolean name="flip_normals" value="true"/><ref id="green"/></shape>
</scene>"#,
        );
    let l = load_str(&xml);
    assert!(in_lanes(&l));
    assert_same(&l, 8, "spheres");
}

#[test]
fn a_stratified_sampler_gives_the_one_path_image_in_lanes() {
    let xml = ROOM
        .replace("$INTEGRATOR", r#"<integrator type="path"/>"#)
        .replace(
            r#"<sampler type="independent">"#,
            r#"<sampler type="multijitter">"#,
        );
    let l = load_str(&xml);
    assert!(in_lanes(&l));
    assert_same(&l, 16, "multijitter");
}

#[test]
fn scenes_without_lane_forms_keep_the_one_path_loop() {
    // A textured diffuse, a cylinder, a point light, another integrator, max_depth 0.
    let textured = ROOM
        .replace("$INTEGRATOR", r#"<integrator type="path"/>"#)
        .replace(
            r#"<bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.8, 0.8, 0.8"/></bsdf>"#,
            r#"<bsdf type="diffuse" id="white"><texture type="checkerboard" name="reflectance"/></bsdf>"#,
        );
    let cylinder = ROOM
        .replace("$INTEGRATOR", r#"<integrator type="path"/>"#)
        .replace(r#"<shape type="cube">"#, r#"<shape type="cylinder">"#);
    let point = ROOM.replace(
        "$INTEGRATOR",
        r#"<integrator type="path"/><emitter type="point"><point name="position" x="0" y="1" z="0"/><rgb name="intensity" value="1"/></emitter>"#,
    );
    for (what, xml) in [
        ("textured", textured),
        ("cylinder", cylinder),
        ("point light", point),
        (
            "direct",
            ROOM.replace("$INTEGRATOR", r#"<integrator type="direct"/>"#),
        ),
        (
            "max_depth 0",
            ROOM.replace(
                "$INTEGRATOR",
                r#"<integrator type="path"><integer name="max_depth" value="0"/></integrator>"#,
            ),
        ),
    ] {
        assert!(!in_lanes(&load_str(&xml)), "{what}");
    }
}

#[test]
fn a_time_budget_stops_a_lane_render_within_a_pass() {
    let l = room(r#"<integrator type="path"/>"#);
    let mut s = l
        .render_settings(None, Some(7), Some(Duration::from_millis(60)))
        .unwrap();
    s.lanes = true;
    let t0 = Instant::now();
    let out = l.render(&s);
    assert!(t0.elapsed() < Duration::from_secs(2), "{:?}", t0.elapsed());
    assert_eq!(out.stopped, Stop::Budget);
    // Whole passes only, and they are the one-path loop's samples.
    assert_eq!(out.spp % luz_render::renderer::PASS_SPP, 0);
    assert!(out.spp > 0);
    let (a, b) = (render(&l, out.spp, true), render(&l, out.spp, false));
    assert_eq!(a.image.data.len(), b.image.data.len());
    assert!(
        a.image
            .data
            .iter()
            .zip(&b.image.data)
            .all(|(x, y)| x.to_bits() == y.to_bits())
    );
}
