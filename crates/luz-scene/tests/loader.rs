//! The scene loader end to end: every supported element loads with an observable effect, and
//! every malformed scene gives an error at its file:line:col that says what is wrong.

use glam::{Vec2, Vec3};
use luz_core::bsdf::{BsdfContext, ShadingPoint};
use luz_core::emitter::RefPoint;
use luz_core::geometry::Ray;
use luz_core::rng::Sampler;
use luz_render::film::{ComponentFormat, PixelFormat, Rfilter};
use luz_render::integrator::Counters;
use luz_scene::{LoadedScene, load_file, load_str};
use std::path::{Path, PathBuf};

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

/// −z without negative zeros (see `rays_with_negative_zero_components_hit`).
const DOWN: Vec3 = Vec3::new(0.0, 0.0, -1.0);

/// The mesh fixtures; scenes loaded from strings resolve file names against this folder.
fn meshes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/meshes")
}

fn try_load(xml: &str, defines: &[(&str, &str)]) -> Result<LoadedScene, String> {
    let defines: Vec<(String, String)> = defines
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    load_str(xml, "test.xml", &meshes(), &defines).map_err(|e| e.to_string())
}

#[track_caller]
fn load(xml: &str) -> LoadedScene {
    load_with(xml, &[])
}

#[track_caller]
fn load_with(xml: &str, defines: &[(&str, &str)]) -> LoadedScene {
    match try_load(xml, defines) {
        Ok(l) => l,
        Err(e) => panic!("the scene should load, got: {e}\n{xml}"),
    }
}

/// Loads `xml`, expects an error whose message starts with the position `at` and contains every
/// one of `needles`, and returns the message.
#[track_caller]
fn fails_with(xml: &str, defines: &[(&str, &str)], at: &str, needles: &[&str]) -> String {
    let msg = match try_load(xml, defines) {
        Ok(_) => {
            panic!("the scene loaded; expected an error at {at} mentioning {needles:?}\n{xml}")
        }
        Err(e) => e,
    };
    assert!(
        msg.starts_with(at),
        "expected the error at '{at}', got: {msg}"
    );
    for n in needles {
        assert!(msg.contains(n), "expected '{n}' in the error: {msg}");
    }
    msg
}

#[track_caller]
fn fails(xml: &str, at: &str, needles: &[&str]) -> String {
    fails_with(xml, &[], at, needles)
}

/// A small sensor on one line.
const SENSOR: &str = r#"<sensor type="perspective"><film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film></sensor>"#;

/// A scene with a small sensor on line 2 and `body` from line 3 on.
fn scene(body: &str) -> String {
    format!("<scene version=\"3.0.0\">\n{SENSOR}\n{body}\n</scene>\n")
}

/// A scene whose sensor has `body` as its children, from line 3 on.
fn sensor_scene(body: &str) -> String {
    format!(
        "<scene version=\"3.0.0\">\n<sensor type=\"perspective\">\n{body}\n</sensor>\n</scene>\n"
    )
}

/// A scene whose sensor has a film with `body` as its children, from line 4 on.
fn film_scene(body: &str) -> String {
    format!(
        "<scene version=\"3.0.0\">\n<sensor type=\"perspective\">\n<film type=\"hdrfilm\">\n{body}\n</film>\n</sensor>\n</scene>\n"
    )
}

/// The camera ray through the film position (x, y) in [0, 1]² (y down).
fn camera_ray(l: &LoadedScene, x: f32, y: f32) -> Ray {
    l.sensor.camera.sample_ray(Vec2::new(x, y), Vec2::ZERO).0
}

#[track_caller]
fn assert_close(a: Vec3, b: Vec3, tol: f32) {
    assert!(
        (a - b).abs().max_element() <= tol,
        "{a} differs from {b} by more than {tol}"
    );
}

#[track_caller]
fn assert_near(a: f32, b: f32, tol: f32) {
    assert!(
        (a - b).abs() <= tol,
        "{a} differs from {b} by more than {tol}"
    );
}

/// Distance along the ray to the first surface, if any.
fn hit_t(l: &LoadedScene, o: Vec3, d: Vec3) -> Option<f32> {
    l.scene.intersect(&Ray::new(o, d.normalize())).map(|h| h.t)
}

/// (geometric normal, shading normal) where the ray first meets a surface.
#[track_caller]
fn normals(l: &LoadedScene, o: Vec3, d: Vec3) -> (Vec3, Vec3) {
    let ray = Ray::new(o, d.normalize());
    let hit = l
        .scene
        .intersect(&ray)
        .unwrap_or_else(|| panic!("the ray from {o} along {d} misses"));
    let si = l.scene.interaction(&ray, &hit);
    (si.ng, si.frame.n)
}

/// f(wi, wo) of the BSDF of the surface the ray meets, for world directions (no cosine).
fn bsdf_value(l: &LoadedScene, o: Vec3, d: Vec3, wo: Vec3) -> Vec3 {
    let ray = Ray::new(o, d.normalize());
    let hit = l.scene.intersect(&ray).expect("the ray hits");
    let si = l.scene.interaction(&ray, &hit);
    si.bsdf_eval(&BsdfContext::default(), wo)
}

/// The diffuse reflectance ρ of the first shape, seen head-on from +z.
fn reflectance(l: &LoadedScene) -> Vec3 {
    let b = &l.scene.instances[0].bsdf;
    b.eval(
        &BsdfContext::default(),
        &ShadingPoint::default(),
        Vec3::Z,
        Vec3::Z,
    ) * luz_core::PI
}

/// Mean radiance and total ray count of `n` samples of the integrator along one ray.
fn li_mean(l: &LoadedScene, ray: Ray, n: u32) -> (Vec3, f32, u64) {
    let mut sum = Vec3::ZERO;
    let mut alpha = 0.0;
    let mut counters = Counters::default();
    for k in 0..n {
        let mut sampler = Sampler::new(1, k as u64);
        let (li, a) = l.integrator.li(&l.scene, ray, &mut sampler, &mut counters);
        sum += li;
        alpha += a;
    }
    (sum / n as f32, alpha / n as f32, counters.rays)
}

// ---------------------------------------------------------------------------------------------
// <default>, $name and -D
// ---------------------------------------------------------------------------------------------

const SPP_SCENE: &str = r#"<scene version="3.0.0">
<default name="spp" value="16"/>
<default name="kind" value="independent"/>
<sensor type="perspective">
<sampler type="$kind"><integer name="sample_count" value="$spp"/></sampler>
</sensor>
</scene>"#;

#[test]
fn default_values_are_substituted() {
    let l = load(SPP_SCENE);
    assert_eq!(l.sensor.sampler.sample_count, 16);
}

#[test]
fn a_define_overrides_the_default_and_the_last_one_wins() {
    let l = load_with(SPP_SCENE, &[("spp", "3")]);
    assert_eq!(l.sensor.sampler.sample_count, 3);
    let l = load_with(SPP_SCENE, &[("spp", "3"), ("spp", "5")]);
    assert_eq!(l.sensor.sampler.sample_count, 5);
}

#[test]
fn a_define_without_a_default_is_substituted_inside_a_value() {
    let xml = scene("<shape type=\"sphere\"><float name=\"radius\" value=\"$r.5\"/></shape>");
    let l = load_with(&xml, &[("r", "2")]);
    // Radius 2.5 around the origin: a ray from z = 10 towards it stops at 7.5.
    assert_near(
        hit_t(&l, Vec3::new(0.0, 0.0, 10.0), DOWN).unwrap(),
        7.5,
        1e-4,
    );
}

#[test]
fn an_unused_define_is_an_error() {
    fails_with(
        SPP_SCENE,
        &[("sp", "3")],
        "test.xml:",
        &["-D sp=3", "'$sp'"],
    );
}

#[test]
fn an_undefined_parameter_is_an_error_at_its_element() {
    let xml = sensor_scene(
        r#"<sampler type="independent">
<integer name="sample_count" value="$spp"/>
</sampler>"#,
    );
    fails(
        &xml,
        "test.xml:4:1:",
        &["'$spp' is not defined", "<default name=\"spp\"", "-D spp="],
    );
}

#[test]
fn a_dollar_without_a_name_is_an_error() {
    let xml = scene("<shape type=\"sphere\">\n<float name=\"radius\" value=\"$\"/>\n</shape>");
    fails(
        &xml,
        "test.xml:4:1:",
        &["'$' not followed by a parameter name"],
    );
}

#[test]
fn a_default_given_twice_is_an_error() {
    let xml = "<scene version=\"3.0.0\">\n<default name=\"a\" value=\"1\"/>\n<default name=\"a\" value=\"2\"/>\n</scene>";
    fails(xml, "test.xml:3:1:", &["<default name=\"a\">", "twice"]);
}

// ---------------------------------------------------------------------------------------------
// Integrators
// ---------------------------------------------------------------------------------------------

/// A diffuse square (ρ = 0.5) facing +z at z = 0 under a constant sky of radiance 1.
fn lit_square(integrator: &str) -> String {
    scene(&format!(
        r#"{integrator}
<shape type="rectangle"><bsdf type="diffuse"><float name="reflectance" value="0.5"/></bsdf></shape>
<emitter type="constant"><float name="radiance" value="1"/></emitter>"#
    ))
}

fn down_at_square() -> Ray {
    Ray::new(Vec3::new(0.1, 0.2, 5.0), DOWN)
}

fn up_at_sky() -> Ray {
    Ray::new(Vec3::new(0.0, 0.0, 5.0), Vec3::Z)
}

#[test]
fn path_max_depth_limits_the_path_length() {
    let one = load(&lit_square(
        r#"<integrator type="path"><integer name="max_depth" value="1"/></integrator>"#,
    ));
    let (l, alpha, _) = li_mean(&one, down_at_square(), 64);
    assert_eq!(l, Vec3::ZERO, "max_depth 1 sees emitters only directly");
    assert_eq!(alpha, 1.0);
    // One bounce of a diffuse plane under a unit sky: ρ.
    let two = load(&lit_square(
        r#"<integrator type="path"><integer name="max_depth" value="2"/></integrator>"#,
    ));
    let (l, _, _) = li_mean(&two, down_at_square(), 2000);
    assert_close(l, Vec3::splat(0.5), 0.03);
    let zero = load(&lit_square(
        r#"<integrator type="path"><integer name="max_depth" value="0"/></integrator>"#,
    ));
    assert_eq!(li_mean(&zero, up_at_sky(), 4).0, Vec3::ZERO);
}

#[test]
fn path_hide_emitters_hides_only_directly_seen_emitters() {
    let shown = load(&lit_square(r#"<integrator type="path"/>"#));
    assert_close(li_mean(&shown, up_at_sky(), 4).0, Vec3::ONE, 1e-6);
    let hidden = load(&lit_square(
        r#"<integrator type="path"><boolean name="hide_emitters" value="true"/></integrator>"#,
    ));
    assert_eq!(li_mean(&hidden, up_at_sky(), 4).0, Vec3::ZERO);
    // The square is still lit by the hidden sky.
    assert!(li_mean(&hidden, down_at_square(), 256).0.x > 0.3);
}

#[test]
fn path_rr_depth_sets_where_russian_roulette_starts() {
    // Inside a closed dark box paths only end by roulette or at max_depth.
    let boxed = |rr: u32| {
        scene(&format!(
            r#"<integrator type="path"><integer name="max_depth" value="20"/><integer name="rr_depth" value="{rr}"/></integrator>
<shape type="cube"><boolean name="flip_normals" value="true"/><bsdf type="diffuse"><float name="reflectance" value="0.1"/></bsdf></shape>"#
        ))
    };
    let ray = Ray::new(Vec3::ZERO, Vec3::new(0.3, 0.2, 1.0).normalize());
    let (_, _, early) = li_mean(&load(&boxed(1)), ray, 200);
    let (_, _, late) = li_mean(&load(&boxed(20)), ray, 200);
    assert_eq!(
        late,
        200 * 20,
        "without roulette every path has 20 segments"
    );
    assert!(
        early * 5 < late,
        "roulette from depth 1 should end paths early: {early} rays"
    );
}

#[test]
fn the_default_integrator_is_path() {
    let l = load(&lit_square(""));
    assert_close(
        li_mean(&l, down_at_square(), 2000).0,
        Vec3::splat(0.5),
        0.03,
    );
}

#[test]
fn direct_integrator_loads_with_its_parameters() {
    let l = load(&lit_square(
        r#"<integrator type="direct"><integer name="emitter_samples" value="2"/><integer name="bsdf_samples" value="1"/></integrator>"#,
    ));
    assert_close(
        li_mean(&l, down_at_square(), 1000).0,
        Vec3::splat(0.5),
        0.03,
    );
    assert_close(li_mean(&l, up_at_sky(), 4).0, Vec3::ONE, 1e-6);
    let hidden = load(&lit_square(
        r#"<integrator type="direct"><boolean name="hide_emitters" value="true"/></integrator>"#,
    ));
    assert_eq!(li_mean(&hidden, up_at_sky(), 4).0, Vec3::ZERO);
    // `direct` is not `path`: it has no max_depth.
    let xml = scene(
        "<integrator type=\"direct\">\n<integer name=\"max_depth\" value=\"3\"/>\n</integrator>",
    );
    fails(
        &xml,
        "test.xml:4:1:",
        &["'max_depth'", "supported: shading_samples"],
    );
}

#[test]
fn integrator_parameter_values_are_checked() {
    let xml = scene(
        "<integrator type=\"path\">\n<integer name=\"max_depth\" value=\"-2\"/>\n</integrator>",
    );
    fails(
        &xml,
        "test.xml:4:1:",
        &["max_depth", "-1 (unbounded) or non-negative"],
    );
    let xml = scene(
        "<integrator type=\"path\">\n<integer name=\"rr_depth\" value=\"0\"/>\n</integrator>",
    );
    fails(&xml, "test.xml:4:1:", &["rr_depth", "at least 1"]);
    let xml = scene(
        "<integrator type=\"direct\">\n<integer name=\"shading_samples\" value=\"0\"/>\n</integrator>",
    );
    fails(&xml, "test.xml:4:1:", &["shading_samples", "at least one"]);
    // Counts whose sum overflows are still counts.
    load(&scene(
        r#"<integrator type="direct"><integer name="emitter_samples" value="4294967295"/><integer name="bsdf_samples" value="1"/></integrator>"#,
    ));
    let xml = scene("<integrator type=\"path\"/>\n<integrator type=\"path\"/>");
    fails(&xml, "test.xml:4:1:", &["only one <integrator>"]);
}

// ---------------------------------------------------------------------------------------------
// Sensor, sampler, film
// ---------------------------------------------------------------------------------------------

/// A perspective sensor on a `w`×`h` film with the given extra children.
fn camera(w: u32, h: u32, extra: &str) -> LoadedScene {
    load(&sensor_scene(&format!(
        r#"<film type="hdrfilm"><integer name="width" value="{w}"/><integer name="height" value="{h}"/></film>
{extra}"#
    )))
}

/// tan of the angle between the optical axis (+z) and a ray, along x, along y and in total.
fn tangents(r: &Ray) -> (f32, f32, f32) {
    let d = r.d;
    (d.x / d.z, d.y / d.z, d.truncate().length() / d.z)
}

#[test]
fn fov_is_measured_along_the_fov_axis() {
    // A 2:1 film with a 90° fov: the half-angle's tangent is 1 along the chosen axis.
    let fov = |axis: &str, w: u32, h: u32| {
        camera(
            w,
            h,
            &format!(r#"<float name="fov" value="90"/><string name="fov_axis" value="{axis}"/>"#),
        )
    };
    let edge_x = |l: &LoadedScene| tangents(&camera_ray(l, 0.0, 0.5)).0;
    let edge_y = |l: &LoadedScene| tangents(&camera_ray(l, 0.5, 0.0)).1;
    let corner = |l: &LoadedScene| tangents(&camera_ray(l, 0.0, 0.0)).2;
    let l = fov("x", 16, 8);
    assert_near(edge_x(&l), 1.0, 1e-5);
    assert_near(edge_y(&l), 0.5, 1e-5);
    let l = fov("y", 16, 8);
    assert_near(edge_y(&l), 1.0, 1e-5);
    assert_near(edge_x(&l), 2.0, 1e-5);
    let l = fov("diagonal", 16, 8);
    assert_near(corner(&l), 1.0, 1e-5);
    // On a landscape film the smaller axis is y, the larger x; on a portrait one the reverse.
    assert_near(edge_y(&fov("smaller", 16, 8)), 1.0, 1e-5);
    assert_near(edge_x(&fov("larger", 16, 8)), 1.0, 1e-5);
    assert_near(edge_x(&fov("smaller", 8, 16)), 1.0, 1e-5);
    assert_near(edge_y(&fov("larger", 8, 16)), 1.0, 1e-5);
    // The image's left edge looks along the camera's +x (Mitsuba's convention), its top along +y.
    assert!(camera_ray(&l, 0.0, 0.5).d.x > 0.0 && camera_ray(&l, 0.5, 0.0).d.y > 0.0);
}

#[test]
fn without_fov_the_focal_length_gives_it() {
    // 50 mm on 35 mm film: a diagonal fov of 2·atan(43.27 / 100).
    let l = camera(16, 8, "");
    let diag = (36.0f32 * 36.0 + 24.0 * 24.0).sqrt();
    assert_near(tangents(&camera_ray(&l, 0.0, 0.0)).2, diag / 100.0, 1e-4);
    let l = camera(16, 8, r#"<string name="focal_length" value="25mm"/>"#);
    assert_near(tangents(&camera_ray(&l, 0.0, 0.0)).2, diag / 50.0, 1e-4);
}

#[test]
fn near_and_far_clip_bound_the_camera_ray() {
    let l = camera(
        8,
        8,
        r#"<float name="near_clip" value="0.5"/><float name="far_clip" value="100"/>"#,
    );
    let r = camera_ray(&l, 0.5, 0.5);
    assert_close(r.o, Vec3::new(0.0, 0.0, 0.5), 1e-6);
    assert_close(r.d, Vec3::Z, 1e-6);
    assert_near(r.tmax, 99.5, 1e-4);
    // Default clip range: 0.01 to 10000.
    let r = camera_ray(&camera(8, 8, ""), 0.5, 0.5);
    assert_close(r.o, Vec3::new(0.0, 0.0, 0.01), 1e-6);
    assert_near(r.tmax, 9999.99, 1e-2);
}

fn camera_at(transform: &str) -> LoadedScene {
    camera(
        8,
        8,
        &format!(
            r#"<float name="near_clip" value="0.001"/><transform name="to_world">{transform}</transform>"#
        ),
    )
}

#[test]
fn lookat_places_and_orients_the_camera() {
    let l = camera_at(r#"<lookat origin="1, 2, 3" target="1, 2, -7" up="0, 1, 0"/>"#);
    let c = camera_ray(&l, 0.5, 0.5);
    assert_close(c.d, DOWN, 1e-6);
    assert_close(c.o, Vec3::new(1.0, 2.0, 2.999), 1e-5);
    // Left of the image is the viewer's left (−x when looking down −z with +y up), top is up.
    assert!(camera_ray(&l, 0.0, 0.5).d.x < 0.0);
    assert!(camera_ray(&l, 0.5, 0.0).d.y > 0.0);
    // Without `up` any perpendicular one is used.
    let l = camera_at(r#"<lookat origin="0, 0, 0" target="3, 0, 0"/>"#);
    assert_close(camera_ray(&l, 0.5, 0.5).d, Vec3::X, 1e-6);
}

#[test]
fn translate_rotate_scale_and_matrix_move_the_camera() {
    let l = camera_at(r#"<translate x="1" y="2" z="3"/>"#);
    let c = camera_ray(&l, 0.5, 0.5);
    assert_close(c.o, Vec3::new(1.0, 2.0, 3.001), 1e-5);
    assert_close(c.d, Vec3::Z, 1e-6);
    let l = camera_at(r#"<translate value="1, 2, 3"/>"#);
    assert_close(camera_ray(&l, 0.5, 0.5).o, Vec3::new(1.0, 2.0, 3.001), 1e-5);
    // +90° about +y takes +z to +x.
    let l = camera_at(r#"<rotate y="1" angle="90"/>"#);
    assert_close(camera_ray(&l, 0.5, 0.5).d, Vec3::X, 1e-6);
    let l = camera_at(r#"<rotate value="0, 2, 0" angle="90"/>"#);
    assert_close(camera_ray(&l, 0.5, 0.5).d, Vec3::X, 1e-6);
    // A mirroring scale turns the image over.
    let l = camera_at(r#"<scale x="-1"/>"#);
    assert!(camera_ray(&l, 0.0, 0.5).d.x < 0.0);
    // Row-major 4×4: axes in the columns, the translation in the last one.
    let l = camera_at(r#"<matrix value="0 0 1 1  0 1 0 2  -1 0 0 3  0 0 0 1"/>"#);
    let c = camera_ray(&l, 0.5, 0.5);
    assert_close(c.d, Vec3::X, 1e-6);
    assert_close(c.o, Vec3::new(1.001, 2.0, 3.0), 1e-5);
    // Row-major 3×3.
    let l = camera_at(r#"<matrix value="0 0 1  0 1 0  -1 0 0"/>"#);
    assert_close(camera_ray(&l, 0.5, 0.5).d, Vec3::X, 1e-6);
}

#[test]
fn transform_children_are_left_multiplied_in_order() {
    // translate then rotate = rotate ∘ translate: the origin goes to (1,0,0), then to (0,0,−1).
    let l = camera_at(r#"<translate x="1"/><rotate y="1" angle="90"/>"#);
    let c = camera_ray(&l, 0.5, 0.5);
    assert_close(c.o, Vec3::new(0.001, 0.0, -1.0), 1e-5);
    assert_close(c.d, Vec3::X, 1e-6);
    // rotate then translate = translate ∘ rotate.
    let l = camera_at(r#"<rotate y="1" angle="90"/><translate x="1"/>"#);
    assert_close(camera_ray(&l, 0.5, 0.5).o, Vec3::new(1.001, 0.0, 0.0), 1e-5);
    // lookat then translate: the translation moves the looking camera.
    let l =
        camera_at(r#"<lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/><translate y="2"/>"#);
    let c = camera_ray(&l, 0.5, 0.5);
    assert_close(c.o, Vec3::new(0.0, 2.0, 4.999), 1e-5);
    assert_close(c.d, DOWN, 1e-6);
}

#[test]
fn sampler_sample_count_and_seed() {
    let l = load(&sensor_scene(
        r#"<sampler type="independent"><integer name="sample_count" value="7"/><integer name="seed" value="42"/></sampler>"#,
    ));
    assert_eq!(l.sensor.sampler.sample_count, 7);
    assert_eq!(l.sensor.sampler.seed, 42);
    let l = load(&sensor_scene(""));
    assert_eq!(
        (l.sensor.sampler.sample_count, l.sensor.sampler.seed),
        (4, 0)
    );
}

#[test]
fn film_size_crop_and_formats() {
    let l = load(&film_scene(
        r#"<integer name="width" value="32"/><integer name="height" value="24"/>
<integer name="crop_offset_x" value="4"/><integer name="crop_offset_y" value="2"/>
<integer name="crop_width" value="8"/><integer name="crop_height" value="6"/>
<string name="pixel_format" value="rgb"/><string name="component_format" value="float32"/>"#,
    ));
    let f = &l.sensor.film;
    assert_eq!((f.width, f.height), (32, 24));
    assert_eq!(
        (f.crop_x, f.crop_y, f.crop_width, f.crop_height),
        (4, 2, 8, 6)
    );
    assert_eq!(f.pixel_format, PixelFormat::Rgb);
    assert_eq!(f.component_format, ComponentFormat::Float32);
    // Mitsuba's defaults: 768×576, rgba half floats, a gaussian of σ = 0.5.
    let f = &load(&sensor_scene("")).sensor.film;
    assert_eq!(
        (f.width, f.height, f.crop_width, f.crop_height),
        (768, 576, 768, 576)
    );
    assert_eq!(f.pixel_format, PixelFormat::Rgba);
    assert_eq!(f.component_format, ComponentFormat::Float16);
    assert_eq!(f.filter, Rfilter::Gaussian { stddev: 0.5 });
}

#[test]
fn reconstruction_filters() {
    let filter = |xml: &str| load(&film_scene(xml)).sensor.film.filter;
    assert_eq!(
        filter(r#"<rfilter type="box"/>"#),
        Rfilter::Box { radius: 0.5 }
    );
    assert_eq!(
        filter(r#"<rfilter type="box"><float name="radius" value="1.5"/></rfilter>"#),
        Rfilter::Box { radius: 1.5 }
    );
    assert_eq!(
        filter(r#"<rfilter type="tent"/>"#),
        Rfilter::Tent { radius: 1.0 }
    );
    assert_eq!(
        filter(r#"<rfilter type="tent"><float name="radius" value="2"/></rfilter>"#),
        Rfilter::Tent { radius: 2.0 }
    );
    assert_eq!(
        filter(r#"<rfilter type="gaussian"><float name="stddev" value="0.25"/></rfilter>"#),
        Rfilter::Gaussian { stddev: 0.25 }
    );
    let xml =
        film_scene("<rfilter type=\"tent\">\n<float name=\"radius\" value=\"0\"/>\n</rfilter>");
    fails(&xml, "test.xml:5:1:", &["radius", "(0, 6]"]);
    let xml =
        film_scene("<rfilter type=\"gaussian\">\n<float name=\"radius\" value=\"1\"/>\n</rfilter>");
    fails(&xml, "test.xml:5:1:", &["'radius'", "supported: stddev"]);
}

// ---------------------------------------------------------------------------------------------
// Shapes
// ---------------------------------------------------------------------------------------------

#[test]
fn rectangle_is_placed_by_to_world() {
    // scale then translate = translate ∘ scale: [−2, 2]² at z = 5.
    let l = load(&scene(
        r#"<shape type="rectangle"><transform name="to_world"><scale value="2"/><translate z="5"/></transform></shape>"#,
    ));
    assert_near(
        hit_t(&l, Vec3::new(1.5, -1.5, 0.0), Vec3::Z).unwrap(),
        5.0,
        1e-5,
    );
    assert_eq!(hit_t(&l, Vec3::new(2.5, 0.0, 0.0), Vec3::Z), None);
    let (ng, ns) = normals(&l, Vec3::new(0.5, 0.5, 0.0), Vec3::Z);
    assert_close(ng, Vec3::Z, 1e-6);
    assert_close(ns, ng, 1e-6);
    // The other order scales the translation too: the square is at z = 10.
    let l = load(&scene(
        r#"<shape type="rectangle"><transform name="to_world"><translate z="5"/><scale value="2"/></transform></shape>"#,
    ));
    assert_near(
        hit_t(&l, Vec3::new(1.5, -1.5, 0.0), Vec3::Z).unwrap(),
        10.0,
        1e-5,
    );
}

#[test]
fn rectangle_flip_normals() {
    let l = load(&scene(
        r#"<shape type="rectangle"><boolean name="flip_normals" value="true"/></shape>"#,
    ));
    let (ng, ns) = normals(&l, Vec3::new(0.2, 0.3, 4.0), DOWN);
    assert_close(ng, DOWN, 1e-6);
    assert_close(ns, DOWN, 1e-6);
}

#[test]
fn rectangle_and_cube_accept_face_normals_as_mitsuba() {
    for kind in ["rectangle", "cube"] {
        for v in ["true", "false"] {
            let l = load(&scene(&format!(
                r#"<shape type="{kind}"><boolean name="face_normals" value="{v}"/></shape>"#
            )));
            let (ng, ns) = normals(&l, Vec3::new(0.3, 0.2, 5.0), DOWN);
            assert_close(ng, Vec3::Z, 1e-6);
            assert_close(ns, ng, 1e-6);
        }
    }
}

#[test]
fn cube_is_placed_by_to_world_and_flips() {
    let l = load(&scene(
        r#"<shape type="cube"><transform name="to_world"><scale value="0.5"/><translate x="3"/></transform></shape>"#,
    ));
    assert_near(
        hit_t(&l, Vec3::new(0.0, 0.1, 0.2), Vec3::X).unwrap(),
        2.5,
        1e-5,
    );
    assert_eq!(hit_t(&l, Vec3::new(0.0, 0.6, 0.0), Vec3::X), None);
    assert_close(
        normals(&l, Vec3::new(0.0, 0.1, 0.2), Vec3::X).0,
        -Vec3::X,
        1e-6,
    );
    let l = load(&scene(
        r#"<shape type="cube"><boolean name="flip_normals" value="true"/></shape>"#,
    ));
    let (ng, ns) = normals(&l, Vec3::new(-5.0, 0.1, 0.2), Vec3::X);
    assert_close(ng, Vec3::X, 1e-6);
    assert_close(ns, Vec3::X, 1e-6);
}

#[test]
fn sphere_center_radius_to_world_and_flip() {
    let l = load(&scene(
        r#"<shape type="sphere"><point name="center" x="0" y="0" z="10"/><float name="radius" value="2"/></shape>"#,
    ));
    assert_near(hit_t(&l, Vec3::ZERO, Vec3::Z).unwrap(), 8.0, 1e-4);
    assert_close(normals(&l, Vec3::ZERO, Vec3::Z).0, DOWN, 1e-5);
    // to_world applies after center and radius.
    let l = load(&scene(
        r#"<shape type="sphere"><point name="center" value="0, 0, 1"/><transform name="to_world"><scale value="3"/><translate z="4"/></transform></shape>"#,
    ));
    // Centre 3·(0,0,1) + (0,0,4) = (0,0,7), radius 3.
    assert_near(hit_t(&l, Vec3::ZERO, Vec3::Z).unwrap(), 4.0, 1e-4);
    assert_eq!(hit_t(&l, Vec3::new(3.1, 0.0, 0.0), Vec3::Z), None);
    let l = load(&scene(
        r#"<shape type="sphere"><boolean name="flip_normals" value="true"/></shape>"#,
    ));
    let (ng, ns) = normals(&l, Vec3::new(0.0, 0.0, 5.0), DOWN);
    assert_close(ng, DOWN, 1e-5);
    assert_close(ns, DOWN, 1e-5);
}

#[test]
fn disk_is_placed_by_to_world_and_flips() {
    let l = load(&scene(
        r#"<shape type="disk"><transform name="to_world"><scale value="2"/><translate z="4"/></transform></shape>"#,
    ));
    assert_near(
        hit_t(&l, Vec3::new(1.9, 0.0, 0.0), Vec3::Z).unwrap(),
        4.0,
        1e-5,
    );
    assert_eq!(hit_t(&l, Vec3::new(1.5, 1.5, 0.0), Vec3::Z), None);
    assert_close(
        normals(&l, Vec3::new(0.5, 0.0, 0.0), Vec3::Z).0,
        Vec3::Z,
        1e-6,
    );
    let l = load(&scene(
        r#"<shape type="disk"><boolean name="flip_normals" value="true"/></shape>"#,
    ));
    assert_close(normals(&l, Vec3::new(0.5, 0.0, 3.0), DOWN).0, DOWN, 1e-6);
}

/// A unit mesh sphere from `file`, moved to z = −10, with the given extra parameters.
fn mesh_sphere(kind: &str, file: &str, extra: &str) -> LoadedScene {
    load(&scene(&format!(
        r#"<shape type="{kind}"><string name="filename" value="{file}"/><transform name="to_world"><translate z="-10"/></transform>{extra}</shape>"#
    )))
}

/// Checks a unit mesh sphere at z = −10: where it is, which way its normals point, and whether
/// it is smooth (shading normals differ from the face's) or flat.
#[track_caller]
fn check_mesh_sphere(l: &LoadedScene, smooth: bool, flipped: bool) {
    // (0, 0, 1) is a vertex of the UV sphere.
    assert_near(
        hit_t(l, Vec3::new(0.0, 0.0, 5.0), DOWN).unwrap(),
        14.0,
        1e-4,
    );
    assert_eq!(hit_t(l, Vec3::new(1.01, 0.0, 5.0), DOWN), None);
    let (ng, ns) = normals(l, Vec3::new(0.23, 0.11, 5.0), DOWN);
    let out = if flipped { -1.0 } else { 1.0 };
    assert!(ng.z * out > 0.9, "geometric normal {ng}");
    assert!(ns.z * out > 0.9, "shading normal {ns}");
    if smooth {
        assert!(
            (ns - ng).length() > 1e-3,
            "smooth shading expected: ns {ns} = ng {ng}"
        );
    } else {
        assert_close(ns, ng, 1e-6);
    }
}

#[test]
fn obj_meshes_load_with_to_world_and_normals() {
    check_mesh_sphere(&mesh_sphere("obj", "sphere_smooth.obj", ""), true, false);
    // Without normals in the file, vertex normals are computed unless face_normals is set.
    check_mesh_sphere(&mesh_sphere("obj", "sphere_flat.obj", ""), true, false);
    let face = r#"<boolean name="face_normals" value="true"/>"#;
    check_mesh_sphere(&mesh_sphere("obj", "sphere_smooth.obj", face), false, false);
    check_mesh_sphere(&mesh_sphere("obj", "sphere_flat.obj", face), false, false);
    let flip = r#"<boolean name="flip_normals" value="true"/>"#;
    check_mesh_sphere(&mesh_sphere("obj", "sphere_smooth.obj", flip), true, true);
}

#[test]
fn ply_meshes_load_with_to_world_and_normals() {
    check_mesh_sphere(&mesh_sphere("ply", "sphere_smooth.ply", ""), true, false);
    check_mesh_sphere(&mesh_sphere("ply", "sphere_nonormals.ply", ""), true, false);
    let face = r#"<boolean name="face_normals" value="true"/>"#;
    check_mesh_sphere(&mesh_sphere("ply", "sphere_smooth.ply", face), false, false);
    let flip = r#"<boolean name="flip_normals" value="true"/>"#;
    check_mesh_sphere(
        &mesh_sphere("ply", "sphere_nonormals.ply", flip),
        true,
        true,
    );
    let both = format!("{face}{flip}");
    check_mesh_sphere(&mesh_sphere("ply", "sphere_smooth.ply", &both), false, true);
}

#[test]
fn ply_quad_is_placed_by_to_world() {
    let l = load(&scene(
        r#"<shape type="ply"><string name="filename" value="quad.ply"/><transform name="to_world"><scale value="3"/><rotate x="1" angle="180"/></transform></shape>"#,
    ));
    // [−3, 3]² in z = 0, turned over: facing −z.
    assert_near(
        hit_t(&l, Vec3::new(2.5, -2.5, -1.0), Vec3::Z).unwrap(),
        1.0,
        1e-5,
    );
    assert_eq!(hit_t(&l, Vec3::new(3.5, 0.0, -1.0), Vec3::Z), None);
    assert_close(normals(&l, Vec3::new(1.0, 1.0, 1.0), DOWN).0, DOWN, 1e-5);
}

#[test]
fn load_file_resolves_mesh_names_against_the_scene_directory() {
    let dir = std::env::temp_dir().join(format!("luz-loader-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    std::fs::copy(meshes().join("quad.ply"), dir.join("sub/quad.ply")).unwrap();
    let file = dir.join("scene.xml");
    std::fs::write(
        &file,
        scene(r#"<shape type="ply"><string name="filename" value="sub/quad.ply"/></shape>"#),
    )
    .unwrap();
    let l = load_file(&file, &[]).unwrap_or_else(|e| panic!("{e}"));
    assert_near(
        hit_t(&l, Vec3::new(0.5, 0.5, 2.0), DOWN).unwrap(),
        2.0,
        1e-5,
    );
    // Errors name the file as it was given.
    std::fs::write(
        &file,
        scene("<shape type=\"sphere\">\n<float name=\"radius\" value=\"-1\"/>\n</shape>"),
    )
    .unwrap();
    let e = load_file(&file, &[])
        .err()
        .expect("a negative radius fails")
        .to_string();
    assert!(e.starts_with(&format!("{}:4:1:", file.display())), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn load_file_reports_a_missing_scene() {
    let e = load_file(Path::new("/nonexistent/scene.xml"), &[])
        .err()
        .expect("no file")
        .to_string();
    assert!(
        e.contains("cannot read scene file '/nonexistent/scene.xml'"),
        "{e}"
    );
}

#[test]
fn the_cornell_box_loads() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cornell-box.xml");
    let l = load_file(&file, &[("spp".into(), "3".into())]).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(l.sensor.sampler.sample_count, 3);
    assert_eq!((l.sensor.film.width, l.sensor.film.height), (256, 256));
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
    // The camera at z = 3.9 looks down −z; above the large box it sees the back wall at z = −1.
    assert_close(camera_ray(&l, 0.5, 0.5).d, DOWN, 1e-6);
    let c = camera_ray(&l, 0.5, 0.35);
    let hit = l.scene.intersect(&c).expect("the camera sees the box");
    assert_near(c.at(hit.t).z, -1.0, 1e-3);
}

// ---------------------------------------------------------------------------------------------
// BSDFs, emitters and colours
// ---------------------------------------------------------------------------------------------

#[test]
fn bsdf_inline_by_reference_and_default() {
    let l = load(&scene(
        r#"<bsdf type="diffuse" id="red"><rgb name="reflectance" value="0.8, 0.1, 0.1"/></bsdf>
<shape type="rectangle"><ref id="red"/></shape>
<shape type="rectangle"><transform name="to_world"><translate z="-1"/></transform><ref name="bsdf" id="red"/></shape>
<shape type="rectangle"><transform name="to_world"><translate z="-2"/></transform><bsdf type="lambert"><rgb name="reflectance" value="0.1, 0.2, 0.3"/></bsdf></shape>
<shape type="rectangle"><transform name="to_world"><translate z="-3"/></transform></shape>"#,
    ));
    let inst = &l.scene.instances;
    assert!(
        std::sync::Arc::ptr_eq(&inst[0].bsdf, &inst[1].bsdf),
        "a <ref> shares the BSDF"
    );
    assert_close(reflectance(&l), Vec3::new(0.8, 0.1, 0.1), 1e-6);
    let rho = |k: usize| {
        inst[k].bsdf.eval(
            &BsdfContext::default(),
            &ShadingPoint::default(),
            Vec3::Z,
            Vec3::Z,
        ) * luz_core::PI
    };
    assert_close(rho(2), Vec3::new(0.1, 0.2, 0.3), 1e-6);
    // A shape without a BSDF is diffuse with ρ = 0.5, as in Mitsuba.
    assert_close(rho(3), Vec3::splat(0.5), 1e-6);
}

#[test]
fn diffuse_is_one_sided_and_twosided_makes_it_two_sided() {
    let from_below = |xml: &str| {
        let l = load(&scene(xml));
        bsdf_value(
            &l,
            Vec3::new(0.1, 0.1, -3.0),
            Vec3::Z,
            Vec3::new(0.0, 0.6, -0.8),
        )
    };
    let inv_pi = 1.0 / luz_core::PI;
    assert_eq!(from_below(r#"<shape type="rectangle"/>"#), Vec3::ZERO);
    assert_close(
        from_below(
            r#"<shape type="rectangle"><bsdf type="twosided"><bsdf type="diffuse"/></bsdf></shape>"#,
        ),
        Vec3::splat(0.5 * inv_pi),
        1e-6,
    );
    // Two nested BSDFs: front, then back.
    let two = r#"<shape type="rectangle"><bsdf type="twosided"><bsdf type="diffuse"><float name="reflectance" value="0.2"/></bsdf><bsdf type="diffuse"><float name="reflectance" value="0.8"/></bsdf></bsdf></shape>"#;
    assert_close(from_below(two), Vec3::splat(0.8 * inv_pi), 1e-6);
    let l = load(&scene(two));
    assert_close(
        bsdf_value(&l, Vec3::new(0.1, 0.1, 3.0), DOWN, Vec3::new(0.0, 0.6, 0.8)),
        Vec3::splat(0.2 * inv_pi),
        1e-6,
    );
    let xml = scene("<bsdf type=\"twosided\" id=\"t\">\n</bsdf>");
    fails(&xml, "test.xml:3:1:", &["one or two nested BSDFs, found 0"]);
}

#[test]
fn area_emitter_radiance_on_the_front_side() {
    let l = load(&scene(
        r#"<shape type="rectangle"><emitter type="area"><rgb name="radiance" value="3, 2, 1"/></emitter></shape>"#,
    ));
    let emitted = |o: Vec3, d: Vec3| {
        let ray = Ray::new(o, d);
        let hit = l.scene.intersect(&ray).expect("hit");
        l.scene.interaction(&ray, &hit).emitted()
    };
    assert_close(
        emitted(Vec3::new(0.1, 0.0, 2.0), DOWN),
        Vec3::new(3.0, 2.0, 1.0),
        1e-6,
    );
    assert_eq!(emitted(Vec3::new(0.1, 0.0, -2.0), Vec3::Z), Vec3::ZERO);
    assert_eq!(l.scene.emitters.len(), 1);
}

#[test]
fn point_emitter_position_or_to_world() {
    let sample = |xml: &str| {
        let l = load(&scene(xml));
        assert_eq!(l.scene.emitters.len(), 1);
        let r = RefPoint {
            p: Vec3::ZERO,
            n: Vec3::ZERO,
        };
        let s = l.scene.emitters[0]
            .sample_direction(&r, Vec2::splat(0.5))
            .expect("a sample");
        (s.p, s.weight)
    };
    let (p, w) = sample(
        r#"<emitter type="point"><point name="position" x="1" y="2" z="3"/><rgb name="intensity" value="14, 28, 7"/></emitter>"#,
    );
    assert_close(p, Vec3::new(1.0, 2.0, 3.0), 1e-6);
    // E = I / r², r² = 14.
    assert_close(w, Vec3::new(1.0, 2.0, 0.5), 1e-5);
    let (p, _) = sample(
        r#"<emitter type="point"><transform name="to_world"><translate x="-4" z="2"/></transform><float name="intensity" value="1"/></emitter>"#,
    );
    assert_close(p, Vec3::new(-4.0, 0.0, 2.0), 1e-6);
    let xml = scene(
        "<emitter type=\"point\">\n<point name=\"position\" x=\"1\"/>\n<transform name=\"to_world\"><translate x=\"1\"/></transform>\n<float name=\"intensity\" value=\"1\"/>\n</emitter>",
    );
    fails(&xml, "test.xml:3:1:", &["either 'position' or 'to_world'"]);
}

#[test]
fn constant_emitter_lights_every_direction() {
    let l = load(&scene(
        r#"<emitter type="constant"><rgb name="radiance" value="0.25, 0.5, 1"/></emitter>"#,
    ));
    assert!(l.scene.has_environment());
    let r = RefPoint {
        p: Vec3::ZERO,
        n: Vec3::ZERO,
    };
    assert_close(
        l.scene.environment(&r, Vec3::Y).0,
        Vec3::new(0.25, 0.5, 1.0),
        1e-6,
    );
    assert_close(
        l.scene.environment(&r, -Vec3::X).0,
        Vec3::new(0.25, 0.5, 1.0),
        1e-6,
    );
}

#[test]
fn colours_rgb_with_one_or_three_values_spectrum_and_float() {
    let rho = |value: &str| {
        reflectance(&load(&scene(&format!(
            r#"<shape type="rectangle"><bsdf type="diffuse">{value}</bsdf></shape>"#
        ))))
    };
    assert_close(
        rho(r#"<rgb name="reflectance" value="0.25"/>"#),
        Vec3::splat(0.25),
        1e-6,
    );
    assert_close(
        rho(r#"<rgb name="reflectance" value="0.1, 0.2, 0.3"/>"#),
        Vec3::new(0.1, 0.2, 0.3),
        1e-6,
    );
    assert_close(
        rho(r#"<rgb name="reflectance" value="0.1 0.2 0.3"/>"#),
        Vec3::new(0.1, 0.2, 0.3),
        1e-6,
    );
    assert_close(
        rho(r#"<spectrum name="reflectance" value="0.4"/>"#),
        Vec3::splat(0.4),
        1e-6,
    );
    assert_close(
        rho(r#"<float name="reflectance" value="0.7"/>"#),
        Vec3::splat(0.7),
        1e-6,
    );
}

#[test]
fn a_reflectance_above_one_is_a_warning() {
    let l = load(&scene(
        "<shape type=\"rectangle\">\n<bsdf type=\"diffuse\"><float name=\"reflectance\" value=\"1.5\"/></bsdf>\n</shape>",
    ));
    assert_eq!(l.warnings.len(), 1, "{:?}", l.warnings);
    assert!(
        l.warnings[0].starts_with("test.xml:4:1:") && l.warnings[0].contains("above 1"),
        "{:?}",
        l.warnings
    );
}

// ---------------------------------------------------------------------------------------------
// Errors: the document and its elements
// ---------------------------------------------------------------------------------------------

#[test]
fn malformed_xml_is_reported_at_the_xml_error() {
    let xml = "<scene version=\"3.0.0\">\n<shape type=\"sphere\">\n</shap>\n</scene>";
    fails(xml, "test.xml:3:", &["malformed XML"]);
    let xml = "<scene version=\"3.0.0\">\n<shape type=\"sphere/>\n</scene>";
    fails(xml, "test.xml:", &["malformed XML"]);
    fails("", "test.xml:1:1:", &["malformed XML"]);
}

#[test]
fn the_root_must_be_a_mitsuba_3_scene() {
    fails(
        "<bsdf type=\"diffuse\"/>",
        "test.xml:1:1:",
        &["root element must be <scene>", "<bsdf>"],
    );
    fails(
        "<scene>\n</scene>",
        "test.xml:1:1:",
        &["<scene> needs the attribute 'version'"],
    );
    for v in ["2.0", "2.1.0", "0.6", "0.6.0"] {
        let xml = format!("<scene version=\"{v}\">\n{SENSOR}\n</scene>");
        fails(
            &xml,
            "test.xml:1:1:",
            &[&format!("version '{v}'"), "not supported", "3.0.0"],
        );
    }
    let xml = format!("<scene version=\"3.0.0\" unit=\"m\">\n{SENSOR}\n</scene>");
    fails(&xml, "test.xml:1:1:", &["'unit'", "takes: version"]);
}

#[test]
fn a_scene_needs_exactly_one_sensor() {
    fails(
        "<scene version=\"3.0.0\">\n<shape type=\"sphere\"/>\n</scene>",
        "test.xml:1:1:",
        &["no <sensor>"],
    );
    fails(&scene(SENSOR), "test.xml:3:1:", &["only one <sensor>"]);
}

#[test]
fn an_unknown_element_is_an_error() {
    fails(
        &scene("<shap type=\"sphere\"/>"),
        "test.xml:3:1:",
        &[
            "<shap>",
            "expected one of: default, integrator, sensor, shape",
        ],
    );
    fails(
        &scene("<shape type=\"sphere\">\n<flaot name=\"radius\" value=\"1\"/>\n</shape>"),
        "test.xml:4:1:",
        &["<flaot>", "<shape>", "expected a property (float, integer"],
    );
    fails(
        &scene("<float name=\"radius\" value=\"1\"/>"),
        "test.xml:3:1:",
        &["<float>", "in <scene>"],
    );
    fails(
        &scene("<shape type=\"sphere\">\n<shape type=\"sphere\"/>\n</shape>"),
        "test.xml:4:1:",
        &["<shape> cannot be nested in <shape>"],
    );
    fails(
        &scene(
            "<shape type=\"sphere\"><transform name=\"to_world\">\n<shear value=\"1\"/>\n</transform></shape>",
        ),
        "test.xml:4:1:",
        &[
            "unknown transform <shear>",
            "translate, rotate, scale, matrix or lookat",
        ],
    );
}

#[test]
fn an_unknown_plugin_type_lists_the_supported_ones() {
    let list = |names: Vec<&str>| names.join(", ");
    let cases = [
        (
            "<bsdf type=\"plastik\" id=\"b\"/>".to_string(),
            format!(
                "unknown bsdf type 'plastik'; supported: {}",
                list(luz_bsdfs::names())
            ),
        ),
        (
            "<shape type=\"torus\"/>".to_string(),
            format!(
                "unknown shape type 'torus'; supported: {}",
                list(luz_shapes::names())
            ),
        ),
        (
            "<emitter type=\"laser\"/>".to_string(),
            format!(
                "unknown emitter type 'laser'; supported: {}",
                list(luz_emitters::names())
            ),
        ),
        (
            "<integrator type=\"photonmapper\"/>".to_string(),
            format!(
                "unknown integrator type 'photonmapper'; supported: {}",
                list(luz_render::integrators::names())
            ),
        ),
    ];
    for (body, msg) in &cases {
        assert!(
            msg.contains("diffuse")
                || msg.contains("sphere")
                || msg.contains("point")
                || msg.contains("path")
        );
        fails(&scene(body), "test.xml:3:1:", &[msg.as_str()]);
    }
    fails(
        "<scene version=\"3.0.0\">\n<sensor type=\"fisheye\"/>\n</scene>",
        "test.xml:2:1:",
        &["unknown sensor type 'fisheye'; supported: perspective, orthographic, thinlens"],
    );
    fails(
        &sensor_scene("<film type=\"specfilm\"/>"),
        "test.xml:3:1:",
        &["unknown film type 'specfilm'; supported: hdrfilm"],
    );
    fails(
        &sensor_scene("<sampler type=\"nosuchsampler\"/>"),
        "test.xml:3:1:",
        &["unknown sampler type 'nosuchsampler'; supported: independent"],
    );
    fails(
        &film_scene("<rfilter type=\"nosuchfilter\"/>"),
        "test.xml:4:1:",
        &["unknown rfilter type 'nosuchfilter'; supported: box, tent, gaussian"],
    );
}

#[test]
fn a_missing_type_or_name_attribute_is_an_error() {
    fails(
        &scene("<shape>\n</shape>"),
        "test.xml:3:1:",
        &["<shape> needs the attribute 'type'"],
    );
    fails(
        &scene("<shape type=\"sphere\">\n<float value=\"1\"/>\n</shape>"),
        "test.xml:4:1:",
        &["<float> needs the attribute 'name'"],
    );
    fails(
        &scene("<shape type=\"sphere\">\n<ref/>\n</shape>"),
        "test.xml:4:1:",
        &["<ref> needs the attribute 'id'"],
    );
}

#[test]
fn an_unknown_attribute_is_an_error() {
    fails(
        &scene(
            "<shape type=\"sphere\">\n<float name=\"radius\" value=\"1\" unit=\"m\"/>\n</shape>",
        ),
        "test.xml:4:1:",
        &[
            "<float> does not take the attribute 'unit'",
            "it takes: name, value",
        ],
    );
    fails(
        &scene("<shape type=\"sphere\" kind=\"x\">\n</shape>"),
        "test.xml:3:1:",
        &["'kind'", "it takes: type, id, name"],
    );
    fails(
        &scene(
            "<shape type=\"sphere\"><transform name=\"to_world\">\n<translate x=\"1\" w=\"1\"/>\n</transform></shape>",
        ),
        "test.xml:4:1:",
        &["<translate> does not take the attribute 'w'"],
    );
}

#[test]
fn an_unknown_parameter_lists_the_supported_ones() {
    fails(
        &scene(
            "<bsdf type=\"diffuse\" id=\"b\">\n<rgb name=\"reflectanse\" value=\"0.5\"/>\n</bsdf>",
        ),
        "test.xml:4:1:",
        &[
            "<bsdf type=\"diffuse\">",
            "'reflectanse'",
            "supported: reflectance",
        ],
    );
    fails(
        &scene("<shape type=\"sphere\">\n<float name=\"radios\" value=\"1\"/>\n</shape>"),
        "test.xml:4:1:",
        &[
            "'radios'",
            "supported:",
            "center",
            "radius",
            "to_world",
            "flip_normals",
        ],
    );
    fails(
        &film_scene("<integer name=\"widht\" value=\"8\"/>"),
        "test.xml:4:1:",
        &["'widht'", "width", "height", "crop_offset_x"],
    );
    fails(
        &sensor_scene("<float name=\"fov_x\" value=\"30\"/>"),
        "test.xml:3:1:",
        &[
            "<sensor type=\"perspective\">",
            "'fov_x'",
            "fov_axis",
            "near_clip",
        ],
    );
    // A child object the plugin does not take.
    fails(
        &scene("<bsdf type=\"diffuse\" id=\"b\">\n<rfilter type=\"box\"/>\n</bsdf>"),
        "test.xml:4:1:",
        &["does not support the child <rfilter type=\"box\">"],
    );
}

#[test]
fn a_parameter_of_the_wrong_type_is_an_error() {
    fails(
        &scene("<shape type=\"sphere\">\n<string name=\"radius\" value=\"1\"/>\n</shape>"),
        "test.xml:4:1:",
        &["parameter 'radius'", "expected a float, found string"],
    );
    fails(
        &scene(
            "<integrator type=\"path\">\n<float name=\"max_depth\" value=\"3\"/>\n</integrator>",
        ),
        "test.xml:4:1:",
        &["parameter 'max_depth'", "expected an integer, found float"],
    );
    fails(
        &scene("<shape type=\"rectangle\">\n<rgb name=\"to_world\" value=\"1\"/>\n</shape>"),
        "test.xml:4:1:",
        &["parameter 'to_world'", "expected a transform, found rgb"],
    );
    fails(
        &scene(
            "<shape type=\"rectangle\">\n<integer name=\"flip_normals\" value=\"1\"/>\n</shape>",
        ),
        "test.xml:4:1:",
        &[
            "parameter 'flip_normals'",
            "expected a boolean, found integer",
        ],
    );
    fails(
        &scene(
            "<shape type=\"rectangle\"><bsdf type=\"diffuse\">\n<point name=\"reflectance\" value=\"1, 1, 1\"/>\n</bsdf></shape>",
        ),
        "test.xml:4:1:",
        &["parameter 'reflectance'", "found point"],
    );
}

#[test]
fn malformed_numbers_are_errors() {
    for v in ["1.2.3", "abc", "nan", "NaN", "inf", "-inf", "1e999", "0x10"] {
        let xml = scene(&format!(
            "<shape type=\"sphere\">\n<float name=\"radius\" value=\"{v}\"/>\n</shape>"
        ));
        fails(
            &xml,
            "test.xml:4:1:",
            &[
                "<float name=\"radius\"",
                &format!("'{v}' is not a finite number"),
            ],
        );
    }
    for v in ["", "1 2"] {
        let xml = scene(&format!(
            "<shape type=\"sphere\">\n<float name=\"radius\" value=\"{v}\"/>\n</shape>"
        ));
        fails(
            &xml,
            "test.xml:4:1:",
            &["<float name=\"radius\"", "expected one number"],
        );
    }
    let xml = scene(
        "<shape type=\"rectangle\"><bsdf type=\"diffuse\">\n<rgb name=\"reflectance\" value=\"0.5, nan, 0.5\"/>\n</bsdf></shape>",
    );
    fails(
        &xml,
        "test.xml:4:1:",
        &["reflectance", "'nan' is not a finite number"],
    );
    let xml =
        scene("<shape type=\"sphere\">\n<point name=\"center\" x=\"1\" y=\"abc\"/>\n</shape>");
    fails(
        &xml,
        "test.xml:4:1:",
        &[
            "<point name=\"center\" y=\"abc\">",
            "'abc' is not a finite number",
        ],
    );
    let xml = scene(
        "<shape type=\"sphere\"><transform name=\"to_world\">\n<translate x=\"inf\"/>\n</transform></shape>",
    );
    fails(
        &xml,
        "test.xml:4:1:",
        &["<translate x=\"inf\">", "'inf' is not a finite number"],
    );
}

#[test]
fn malformed_integers_and_booleans_are_errors() {
    for v in ["1.5", "abc", "", "3e2", "99999999999999999999"] {
        let xml = sensor_scene(&format!(
            "<sampler type=\"independent\">\n<integer name=\"sample_count\" value=\"{v}\"/>\n</sampler>"
        ));
        fails(
            &xml,
            "test.xml:4:1:",
            &[
                "<integer name=\"sample_count\"",
                &format!("'{v}' is not an integer"),
            ],
        );
    }
    let xml = film_scene("<integer name=\"width\" value=\"-8\"/>");
    fails(&xml, "test.xml:4:1:", &["'width'", "between 0 and"]);
    for v in ["yes", "1", "on", ""] {
        let xml = scene(&format!(
            "<integrator type=\"path\">\n<boolean name=\"hide_emitters\" value=\"{v}\"/>\n</integrator>"
        ));
        fails(
            &xml,
            "test.xml:4:1:",
            &["<boolean name=\"hide_emitters\"", "expected true or false"],
        );
    }
}

#[test]
fn colours_with_the_wrong_number_of_values_are_errors() {
    let bsdf = |p: &str| {
        scene(&format!(
            "<shape type=\"rectangle\"><bsdf type=\"diffuse\">\n{p}\n</bsdf></shape>"
        ))
    };
    fails(
        &bsdf("<rgb name=\"reflectance\" value=\"0.1, 0.2\"/>"),
        "test.xml:4:1:",
        &[
            "<rgb name=\"reflectance\"",
            "expected 1 or 3 numbers, found 2",
        ],
    );
    fails(
        &bsdf("<rgb name=\"reflectance\" value=\"0.1 0.2 0.3 0.4\"/>"),
        "test.xml:4:1:",
        &["found 4"],
    );
    fails(
        &bsdf("<spectrum name=\"reflectance\" value=\"0.1, 0.2\"/>"),
        "test.xml:4:1:",
        &["'0.1' is not a wavelength:value pair"],
    );
    fails(
        &scene("<shape type=\"sphere\">\n<point name=\"center\" value=\"1, 2\"/>\n</shape>"),
        "test.xml:4:1:",
        &[
            "<point name=\"center\" value=\"1, 2\">",
            "expected 3 numbers, found 2",
        ],
    );
    fails(
        &scene(
            "<shape type=\"sphere\">\n<point name=\"center\" value=\"1, 2, 3\" x=\"1\"/>\n</shape>",
        ),
        "test.xml:4:1:",
        &["either 'value' or x/y/z"],
    );
}

#[test]
fn a_parameter_given_twice_is_an_error() {
    let xml = scene(
        "<shape type=\"sphere\">\n<float name=\"radius\" value=\"1\"/>\n<float name=\"radius\" value=\"2\"/>\n</shape>",
    );
    fails(
        &xml,
        "test.xml:5:1:",
        &["parameter 'radius'", "given twice", "first at test.xml:4:1"],
    );
}

#[test]
fn ids_must_be_unique_and_refs_must_resolve() {
    let xml = scene("<bsdf type=\"diffuse\" id=\"a\"/>\n<bsdf type=\"diffuse\" id=\"a\"/>");
    fails(
        &xml,
        "test.xml:4:1:",
        &["id 'a' is already used at test.xml:3:1"],
    );
    let xml = scene("<shape type=\"sphere\" id=\"a\"/>\n<bsdf type=\"diffuse\" id=\"a\"/>");
    fails(
        &xml,
        "test.xml:4:1:",
        &["id 'a' is already used at test.xml:3:1"],
    );
    let xml = scene("<shape type=\"sphere\">\n<ref id=\"nothing\"/>\n</shape>");
    fails(
        &xml,
        "test.xml:4:1:",
        &["<ref id=\"nothing\">", "no object with this id"],
    );
    // Defined only after the reference.
    let xml = scene(
        "<shape type=\"sphere\">\n<ref id=\"late\"/>\n</shape>\n<bsdf type=\"diffuse\" id=\"late\"/>",
    );
    fails(
        &xml,
        "test.xml:4:1:",
        &["<ref id=\"late\">", "before this point"],
    );
    // An object that exists but cannot be shared.
    let xml = scene(
        "<emitter type=\"point\" id=\"lamp\"><float name=\"intensity\" value=\"1\"/></emitter>\n<shape type=\"sphere\">\n<ref id=\"lamp\"/>\n</shape>",
    );
    fails(
        &xml,
        "test.xml:5:1:",
        &[
            "<ref id=\"lamp\">",
            "<emitter>",
            "at test.xml:3:1",
            "cannot be referenced",
        ],
    );
    let xml = scene("<shape type=\"sphere\">\n<ref id=\"b\" kind=\"x\"/>\n</shape>");
    fails(
        &xml,
        "test.xml:4:1:",
        &["<ref> does not take the attribute 'kind'"],
    );
}

#[test]
fn a_missing_mesh_file_is_an_error_at_the_filename() {
    for kind in ["obj", "ply"] {
        let xml = scene(&format!(
            "<shape type=\"{kind}\">\n<string name=\"filename\" value=\"missing.{kind}\"/>\n</shape>"
        ));
        fails(
            &xml,
            "test.xml:4:1:",
            &[
                "parameter 'filename'",
                "cannot read mesh file",
                &format!("missing.{kind}"),
            ],
        );
        let xml = scene(&format!("<shape type=\"{kind}\">\n</shape>"));
        fails(
            &xml,
            "test.xml:3:1:",
            &[&format!(
                "<shape type=\"{kind}\"> needs the parameter 'filename'"
            )],
        );
    }
    // A file of the wrong format.
    let xml = scene(
        "<shape type=\"ply\">\n<string name=\"filename\" value=\"sphere_flat.obj\"/>\n</shape>",
    );
    fails(&xml, "test.xml:4:1:", &["filename", "sphere_flat.obj"]);
}

// ---------------------------------------------------------------------------------------------
// Errors: values out of range
// ---------------------------------------------------------------------------------------------

#[test]
fn film_size_and_crop_window_are_checked() {
    fails(
        &film_scene("<integer name=\"width\" value=\"0\"/>"),
        "test.xml:4:1:",
        &["parameter 'width'", "at least 1×1"],
    );
    fails(
        &film_scene(
            "<integer name=\"width\" value=\"8\"/>\n<integer name=\"height\" value=\"0\"/>",
        ),
        "test.xml:5:1:",
        &["parameter 'height'", "at least 1×1"],
    );
    fails(
        &film_scene("<integer name=\"height\" value=\"40000\"/>"),
        "test.xml:4:1:",
        &["parameter 'height'", "32768"],
    );
    let film = |crop: &str| {
        film_scene(&format!(
            "<integer name=\"width\" value=\"8\"/><integer name=\"height\" value=\"8\"/>\n{crop}"
        ))
    };
    let inside = ["crop window", "inside the 8×8 film"];
    fails(
        &film(
            "<integer name=\"crop_offset_x\" value=\"6\"/><integer name=\"crop_width\" value=\"4\"/>",
        ),
        "test.xml:5:",
        &inside,
    );
    fails(
        &film("<integer name=\"crop_offset_y\" value=\"8\"/>"),
        "test.xml:5:1:",
        &["parameter 'crop_offset_y'", "inside the 8×8 film"],
    );
    fails(
        &film("<integer name=\"crop_height\" value=\"0\"/>"),
        "test.xml:5:1:",
        &["parameter 'crop_height'", "inside the 8×8 film"],
    );
    // As in Mitsuba the crop size defaults to the film size, not to what the offset leaves.
    fails(
        &film("<integer name=\"crop_offset_x\" value=\"4\"/>"),
        "test.xml:5:1:",
        &["parameter 'crop_offset_x'", "crop window 8×8 at (4, 0)"],
    );
    // Offsets that overflow when added to the size.
    fails(
        &film(
            "<integer name=\"crop_offset_x\" value=\"4294967295\"/><integer name=\"crop_width\" value=\"1\"/>",
        ),
        "test.xml:5:",
        &inside,
    );
    fails(
        &film(
            "<integer name=\"crop_offset_y\" value=\"4294967294\"/><integer name=\"crop_height\" value=\"4\"/>",
        ),
        "test.xml:5:",
        &inside,
    );
}

#[test]
fn shape_values_are_checked() {
    fails(
        &scene("<shape type=\"sphere\">\n<float name=\"radius\" value=\"-1\"/>\n</shape>"),
        "test.xml:4:1:",
        &["parameter 'radius'", "must be positive, got -1"],
    );
    fails(
        &scene("<shape type=\"sphere\">\n<float name=\"radius\" value=\"0\"/>\n</shape>"),
        "test.xml:4:1:",
        &["must be positive"],
    );
    fails(
        &scene(
            "<shape type=\"sphere\">\n<transform name=\"to_world\"><scale x=\"1\" y=\"2\"/></transform>\n</shape>",
        ),
        "test.xml:4:1:",
        &["to_world", "scale uniformly"],
    );
}

#[test]
fn emitter_values_are_checked() {
    let area = |v: &str| {
        scene(&format!(
            "<shape type=\"rectangle\"><emitter type=\"area\">\n<rgb name=\"radiance\" value=\"{v}\"/>\n</emitter></shape>"
        ))
    };
    fails(
        &area("-1"),
        "test.xml:4:1:",
        &["parameter 'radiance'", "non-negative"],
    );
    fails(
        &area("1, -1, 1"),
        "test.xml:4:1:",
        &["parameter 'radiance'", "non-negative"],
    );
    fails(
        &scene("<shape type=\"rectangle\"><emitter type=\"area\">\n</emitter></shape>"),
        "test.xml:3:",
        &["<emitter type=\"area\"> needs the parameter 'radiance'"],
    );
    let point = |v: &str| {
        scene(&format!(
            "<emitter type=\"point\">\n<rgb name=\"intensity\" value=\"{v}\"/>\n</emitter>"
        ))
    };
    fails(
        &point("-1"),
        "test.xml:4:1:",
        &["parameter 'intensity'", "non-negative"],
    );
    fails(
        &point("1, 1, -0.5"),
        "test.xml:4:1:",
        &["parameter 'intensity'", "non-negative"],
    );
    fails(
        &scene("<emitter type=\"point\">\n</emitter>"),
        "test.xml:3:1:",
        &["needs the parameter 'intensity'"],
    );
    fails(
        &scene(
            "<emitter type=\"constant\">\n<rgb name=\"radiance\" value=\"1, -1, 1\"/>\n</emitter>",
        ),
        "test.xml:4:1:",
        &["parameter 'radiance'", "non-negative"],
    );
}

#[test]
fn bsdf_values_are_checked() {
    fails(
        &scene(
            "<bsdf type=\"diffuse\" id=\"b\">\n<rgb name=\"reflectance\" value=\"0.5, -0.1, 0.5\"/>\n</bsdf>",
        ),
        "test.xml:4:1:",
        &["parameter 'reflectance'", "non-negative"],
    );
}

#[test]
fn camera_values_are_checked() {
    for v in ["0", "180", "200", "-10"] {
        let xml = sensor_scene(&format!("<float name=\"fov\" value=\"{v}\"/>"));
        fails(
            &xml,
            "test.xml:3:1:",
            &["parameter 'fov'", "between 0 and 180 degrees"],
        );
    }
    let xml = sensor_scene(
        "<float name=\"near_clip\" value=\"10\"/>\n<float name=\"far_clip\" value=\"10\"/>",
    );
    fails(
        &xml,
        "test.xml:3:1:",
        &["near_clip", "0 < near_clip < far_clip"],
    );
    let xml = sensor_scene(
        "<float name=\"near_clip\" value=\"20\"/>\n<float name=\"far_clip\" value=\"10\"/>",
    );
    fails(
        &xml,
        "test.xml:3:1:",
        &["near_clip", "0 < near_clip < far_clip"],
    );
    let xml = sensor_scene("<float name=\"near_clip\" value=\"0\"/>");
    fails(&xml, "test.xml:3:1:", &["near_clip"]);
    let xml = sensor_scene("<string name=\"fov_axis\" value=\"z\"/>");
    fails(
        &xml,
        "test.xml:3:1:",
        &[
            "fov_axis",
            "'z' is not supported; expected one of: x, y, diagonal, smaller, larger",
        ],
    );
    let xml = sensor_scene(
        "<float name=\"fov\" value=\"30\"/>\n<string name=\"focal_length\" value=\"50mm\"/>",
    );
    fails(&xml, "test.xml:2:1:", &["either 'fov' or 'focal_length'"]);
    let xml = sensor_scene("<string name=\"focal_length\" value=\"long\"/>");
    fails(
        &xml,
        "test.xml:3:1:",
        &["focal_length", "'long' is not a length"],
    );
}

#[test]
fn sampler_values_are_checked() {
    let sampler =
        |p: &str| sensor_scene(&format!("<sampler type=\"independent\">\n{p}\n</sampler>"));
    fails(
        &sampler("<integer name=\"sample_count\" value=\"0\"/>"),
        "test.xml:4:1:",
        &["sample_count", "at least 1"],
    );
    fails(
        &sampler("<integer name=\"seed\" value=\"-1\"/>"),
        "test.xml:4:1:",
        &["parameter 'seed'", "non-negative"],
    );
}

// ---------------------------------------------------------------------------------------------
// Errors: transforms
// ---------------------------------------------------------------------------------------------

/// A rectangle whose to_world (on line 4) has `children`, starting on line 5.
fn transformed(children: &str) -> String {
    scene(&format!(
        "<shape type=\"rectangle\">\n<transform name=\"to_world\">\n{children}\n</transform>\n</shape>"
    ))
}

#[test]
fn a_singular_transform_is_an_error() {
    fails(
        &transformed("<scale value=\"0\"/>"),
        "test.xml:4:1:",
        &["<transform name=\"to_world\">", "transform is singular"],
    );
    fails(
        &transformed("<scale x=\"2\" y=\"0\"/>"),
        "test.xml:4:1:",
        &["transform is singular"],
    );
    fails(
        &transformed("<matrix value=\"1 0 0 0  0 1 0 0  0 0 0 0  0 0 0 1\"/>"),
        "test.xml:4:1:",
        &["singular"],
    );
}

#[test]
fn lookat_needs_distinct_points_and_a_usable_up() {
    fails(
        &transformed("<lookat origin=\"0, 0, 0\" target=\"0, 0, 5\" up=\"0, 0, 1\"/>"),
        "test.xml:5:1:",
        &["<lookat>", "'up' is parallel to the viewing direction"],
    );
    fails(
        &transformed("<lookat origin=\"1, 1, 1\" target=\"1, 1, 1\"/>"),
        "test.xml:5:1:",
        &["<lookat>", "origin and target coincide"],
    );
    fails(
        &transformed("<lookat origin=\"1, 1\" target=\"0, 0, 0\"/>"),
        "test.xml:5:1:",
        &["<lookat origin>", "expected 3 numbers"],
    );
    fails(
        &transformed("<lookat target=\"0, 0, 0\"/>"),
        "test.xml:5:1:",
        &["<lookat> needs the attribute 'origin'"],
    );
}

#[test]
fn rotate_needs_an_axis_and_an_angle() {
    fails(
        &transformed("<rotate angle=\"30\"/>"),
        "test.xml:5:1:",
        &["<rotate> needs a non-zero axis"],
    );
    fails(
        &transformed("<rotate x=\"0\" y=\"0\" z=\"0\" angle=\"30\"/>"),
        "test.xml:5:1:",
        &["non-zero axis"],
    );
    fails(
        &transformed("<rotate x=\"1\"/>"),
        "test.xml:5:1:",
        &["<rotate> needs the attribute 'angle'"],
    );
}

#[test]
fn malformed_transform_children_are_errors() {
    fails(
        &transformed("<matrix value=\"1 0 0 0 1 0\"/>"),
        "test.xml:5:1:",
        &["<matrix>", "16 (or 9) numbers", "found 6"],
    );
    fails(
        &transformed("<translate value=\"1, 2\"/>"),
        "test.xml:5:1:",
        &["<translate value=\"1, 2\">", "expected 3 numbers, found 2"],
    );
    fails(
        &transformed("<translate value=\"1\"/>"),
        "test.xml:5:1:",
        &["expected 3 numbers, found 1"],
    );
}

// ---------------------------------------------------------------------------------------------
// Errors: unsupported features and misplaced objects
// ---------------------------------------------------------------------------------------------

#[test]
fn an_area_emitter_must_be_in_a_shape() {
    let xml = scene("<emitter type=\"area\"><float name=\"radiance\" value=\"1\"/>\n</emitter>");
    fails(
        &xml,
        "test.xml:3:1:",
        &["area emitter must be nested in a <shape>"],
    );
    let xml = scene(
        "<shape type=\"sphere\">\n<emitter type=\"point\"><float name=\"intensity\" value=\"1\"/></emitter>\n</shape>",
    );
    fails(&xml, "test.xml:4:1:", &["cannot be attached to a shape"]);
    let xml = scene(
        "<shape type=\"sphere\">\n<emitter type=\"area\"><float name=\"radiance\" value=\"1\"/></emitter>\n<emitter type=\"area\"><float name=\"radiance\" value=\"1\"/></emitter>\n</shape>",
    );
    fails(&xml, "test.xml:5:1:", &["at most one <emitter>"]);
    let xml = scene(
        "<shape type=\"sphere\">\n<bsdf type=\"diffuse\"/>\n<bsdf type=\"diffuse\"/>\n</shape>",
    );
    fails(&xml, "test.xml:5:1:", &["at most one <bsdf>"]);
}

/// A rough conductor (GGX, a perfect mirror) whose roughness is given by `inner` in its
/// `<bsdf>`, after the scene-level `top`, seen head-on: f(n, n) at the rectangle points
/// x = −½ and x = +½ (y = −½), i.e. uv (0.25, 0.25) and (0.75, 0.25).
fn rough_mirror_at_two_points(top: &str, inner: &str) -> (f32, f32) {
    let l = load(&scene(&format!(
        "{top}<shape type=\"rectangle\"><bsdf type=\"roughconductor\"><string name=\"distribution\" value=\"ggx\"/>{inner}</bsdf></shape>"
    )));
    let f = |x: f32| bsdf_value(&l, Vec3::new(x, -0.5, 3.0), DOWN, Vec3::Z).x;
    (f(-0.5), f(0.5))
}

#[test]
fn roughness_takes_float_textures_nested_or_by_reference() {
    // Mitsuba 3.9.1, roughconductor (ggx, material none) with alpha = checkerboard 0.02 / 0.4,
    // eval at wi = wo = n (cos θo = 1): 0.497359 at uv (0.1, 0.1) and 198.944 at uv (0.6, 0.1),
    // i.e. alpha 0.4 and 0.02: its checkerboard's eval_1 has the patches of eval swapped.
    let board = r#"<texture type="checkerboard" name="alpha"><float name="color0" value="0.02"/><float name="color1" value="0.4"/></texture>"#;
    let (a, b) = rough_mirror_at_two_points("", board);
    assert_near(a, 0.497_359, 1e-5);
    assert_near(b / 198.944, 1.0, 1e-5);
    // The same texture defined at the top level and used by <ref>.
    let top = board.replace(r#"name="alpha""#, r#"id="rough""#);
    let (c, d) = rough_mirror_at_two_points(&top, r#"<ref name="alpha" id="rough"/>"#);
    assert_eq!((c, d), (a, b));
    // A plain float is the same everywhere.
    let (e, f) = rough_mirror_at_two_points("", r#"<float name="alpha" value="0.4"/>"#);
    assert_eq!(e, f);
    assert_near(e, 0.497_359, 1e-5);
}

#[test]
fn roughness_texture_errors_say_where_and_why() {
    let rough = |body: &str| {
        scene(&format!(
            "<shape type=\"rectangle\"><bsdf type=\"roughconductor\">\n{body}\n</bsdf></shape>"
        ))
    };
    let board = r#"<texture type="checkerboard" name="alpha"/>"#;
    // An rgb is not a roughness.
    fails(
        &rough(r#"<rgb name="alpha" value="0.1, 0.2, 0.3"/>"#),
        "test.xml:4:1:",
        &["'alpha'", "expected a float or a texture, found rgb"],
    );
    // Neither is a BSDF, nested or referenced.
    fails(
        &rough(r#"<bsdf type="diffuse" name="alpha"/>"#),
        "test.xml:4:1:",
        &["'alpha'", "found bsdf"],
    );
    fails(
        &scene(
            "<bsdf type=\"diffuse\" id=\"d\"/>\n<shape type=\"rectangle\"><bsdf type=\"roughconductor\">\n<texture type=\"checkerboard\" name=\"alpha_u\"/><ref name=\"alpha_v\" id=\"d\"/>\n</bsdf></shape>",
        ),
        "test.xml:5:",
        &["'alpha_v'", "found bsdf"],
    );
    // The pairing rules of float roughness hold with textures.
    fails(
        &rough(&format!(
            "{board}\n<float name=\"alpha_u\" value=\"0.1\"/>\n<float name=\"alpha_v\" value=\"0.1\"/>"
        )),
        "test.xml:4:1:",
        &["'alpha'", "not both"],
    );
    fails(
        &rough(r#"<texture type="checkerboard" name="alpha_v"/>"#),
        "test.xml:4:1:",
        &["'alpha_u' and 'alpha_v' must be given together"],
    );
    // A float partner of a texture is checked as a float roughness.
    fails(
        &rough(
            "<texture type=\"checkerboard\" name=\"alpha_u\"/>\n<float name=\"alpha_v\" value=\"-0.1\"/>",
        ),
        "test.xml:5:1:",
        &["'alpha_v'", "non-negative"],
    );
    // The texture's own errors carry its position.
    fails(
        &rough(
            r#"<texture type="checkerboard" name="alpha"><float name="colour1" value="0.1"/></texture>"#,
        ),
        "test.xml:4:",
        &["colour1"],
    );
    // roughplastic's alpha is a plain float in Mitsuba 3.9.1 too ("The property "alpha" has the
    // wrong type (expected float, got object)"): a texture there is refused where it stands.
    fails(
        &scene(&format!(
            "<shape type=\"rectangle\"><bsdf type=\"roughplastic\">\n{board}\n</bsdf></shape>"
        )),
        "test.xml:4:1:",
        &[
            "<bsdf type=\"roughplastic\">",
            "'alpha'",
            "expected a float, found texture",
        ],
    );
}

#[test]
fn texture_errors_and_includes() {
    // Textures are plugins now: their own parameter errors carry the position.
    fails(
        &scene("<texture type=\"bitmap\" id=\"t\"/>"),
        "test.xml:3:1:",
        &["<texture type=\"bitmap\">", "filename"],
    );
    fails(
        &scene(
            "<shape type=\"rectangle\"><bsdf type=\"diffuse\">\n<texture type=\"checkerboard\" name=\"reflectance\"><float name=\"colour0\" value=\"1\"/></texture>\n</bsdf></shape>",
        ),
        "test.xml:4:",
        &["colour0"],
    );
    fails(
        &scene("<texture type=\"noise\" id=\"t\"/>"),
        "test.xml:3:1:",
        &["unknown texture type 'noise'", "bitmap", "checkerboard"],
    );
    fails(
        &scene("<include filename=\"other.xml\"/>"),
        "test.xml:3:1:",
        &["<include filename=\"other.xml\">: file not found"],
    );
}

#[test]
fn rays_with_negative_zero_components_hit() {
    let l = load(&scene(r#"<shape type="rectangle"/>"#));
    let o = Vec3::new(0.1, 0.2, 5.0);
    assert_eq!(hit_t(&l, o, Vec3::new(0.0, 0.0, -1.0)), Some(5.0));
    assert_eq!(
        hit_t(&l, o, -Vec3::Z),
        Some(5.0),
        "(-0, -0, -1) should hit like (0, 0, -1)"
    );
}

#[test]
fn the_default_bsdf_is_grey_diffuse_but_black_on_emitters() {
    // Mitsuba 3: a shape without a BSDF gets diffuse 0.5, an emitting one diffuse 0 (its
    // surface reflects nothing).
    let l = load(&scene(
        r#"<shape type="rectangle"/>
<shape type="rectangle"><transform name="to_world"><translate z="-3"/></transform>
    <emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>"#,
    ));
    let (ctx, sp) = (BsdfContext::default(), ShadingPoint::default());
    let f = |i: usize| l.scene.instances[i].bsdf.eval(&ctx, &sp, Vec3::Z, Vec3::Z);
    assert!((f(0).x - 0.5 / std::f32::consts::PI).abs() < 1e-6);
    assert_eq!(f(1), Vec3::ZERO);
}

// ---------------------------------------------------------------------------------------------
// <include>, <alias>, <path> and <spectrum> (Mitsuba 3.9.1's semantics, checked with its parser)
// ---------------------------------------------------------------------------------------------

/// A fresh folder for one test's files, and a writer for files in it.
struct Files(PathBuf);

impl Files {
    fn new(test: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("luz-loader-{}-{test}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Files(dir)
    }
    fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.0.join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, text).unwrap();
        p
    }
    /// `path:line:col:` of a position in one of the files.
    fn at(&self, name: &str, line: u32, col: u32) -> String {
        format!("{}:{line}:{col}:", self.0.join(name).display())
    }
}

impl Drop for Files {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[track_caller]
fn load_path(p: &Path) -> LoadedScene {
    load_file(p, &[]).unwrap_or_else(|e| panic!("the scene should load, got: {e}"))
}

#[track_caller]
fn load_path_fails(p: &Path, at: &str, needles: &[&str]) -> String {
    let msg = match load_file(p, &[]) {
        Ok(_) => panic!("{} loaded; expected an error at {at}", p.display()),
        Err(e) => e.to_string(),
    };
    assert!(
        msg.starts_with(at),
        "expected the error at '{at}', got: {msg}"
    );
    for n in needles {
        assert!(msg.contains(n), "expected '{n}' in the error: {msg}");
    }
    msg
}

/// ρ of the diffuse BSDF of instance `k`, seen head-on.
fn reflectance_of(l: &LoadedScene, k: usize) -> Vec3 {
    l.scene.instances[k].bsdf.eval(
        &BsdfContext::default(),
        &ShadingPoint::default(),
        Vec3::Z,
        Vec3::Z,
    ) * luz_core::PI
}

#[test]
fn include_merges_scenes_and_single_objects_relative_to_the_including_file() {
    let f = Files::new("include");
    f.write(
        "parts/objects.xml",
        r#"<scene version="3.0.0">
    <default name="rho" value="0.25"/>
    <bsdf type="diffuse" id="grey"><float name="reflectance" value="$rho"/></bsdf>
    <include filename="deeper/lamp.xml"/>
</scene>"#,
    );
    // Relative to parts/, the file that includes it.
    f.write(
        "parts/deeper/lamp.xml",
        r#"<shape version="3.0.0" type="rectangle"><transform name="to_world"><translate z="-3"/></transform>
    <emitter type="area"><rgb name="radiance" value="2"/></emitter></shape>"#,
    );
    f.write(
        "parts/inner.xml",
        r#"<bsdf version="3.0.0" type="diffuse"><rgb name="reflectance" value="0.1, 0.2, 0.3"/></bsdf>"#,
    );
    let main = f.write(
        "main.xml",
        &scene(
            r#"<include filename="parts/objects.xml"/>
<shape type="rectangle"><ref id="grey"/></shape>
<shape type="rectangle"><bsdf type="twosided"><include filename="parts/inner.xml"/></bsdf></shape>"#,
        ),
    );
    let l = load_path(&main);
    assert_eq!(l.scene.instances.len(), 3);
    assert_eq!(l.scene.emitters.len(), 1);
    assert_close(reflectance_of(&l, 1), Vec3::splat(0.25), 1e-6);
    assert_close(reflectance_of(&l, 2), Vec3::new(0.1, 0.2, 0.3), 1e-6);
    // The main file's defaults apply in included files; theirs only add new names.
    let main2 = f.write(
        "main2.xml",
        &format!(
            "<scene version=\"3.0.0\">\n<default name=\"rho\" value=\"0.75\"/>\n{SENSOR}\n<include filename=\"parts/objects.xml\"/>\n<shape type=\"rectangle\"><ref id=\"grey\"/></shape>\n</scene>"
        ),
    );
    assert_close(
        reflectance_of(&load_path(&main2), 1),
        Vec3::splat(0.75),
        1e-6,
    );
    // A -D override used only in an included file counts as used.
    let defines = [("rho".to_string(), "0.6".to_string())];
    let l = load_file(&main, &defines).unwrap_or_else(|e| panic!("{e}"));
    assert_close(reflectance_of(&l, 1), Vec3::splat(0.6), 1e-6);
    // A film from an included file inside the sensor.
    f.write(
        "film.xml",
        r#"<film version="3.0.0" type="hdrfilm"><integer name="width" value="6"/><integer name="height" value="4"/></film>"#,
    );
    let main3 = f.write(
        "main3.xml",
        "<scene version=\"3.0.0\"><sensor type=\"orthographic\"><include filename=\"film.xml\"/></sensor></scene>",
    );
    let film = &load_path(&main3).sensor.film;
    assert_eq!((film.width, film.height), (6, 4));
}

#[test]
fn include_errors_are_at_the_included_files_positions() {
    let f = Files::new("include-errors");
    f.write(
        "bad.xml",
        "<scene version=\"3.0.0\">\n<shape type=\"sphere\">\n<float name=\"radius\" value=\"-1\"/>\n</shape>\n</scene>",
    );
    let main = f.write("main.xml", &scene("<include filename=\"bad.xml\"/>"));
    load_path_fails(
        &main,
        &f.at("bad.xml", 3, 1),
        &[
            "radius",
            &format!(
                "included at {}",
                f.at("main.xml", 3, 1).trim_end_matches(':')
            ),
        ],
    );
    // Malformed XML in the included file: its position too.
    f.write(
        "broken.xml",
        "<scene version=\"3.0.0\">\n<shape type=\"sphere\">\n</scene>",
    );
    let main = f.write("main.xml", &scene("<include filename=\"broken.xml\"/>"));
    load_path_fails(&main, &f.at("broken.xml", 3, 1), &["malformed XML"]);
    // The root of an included file needs its version, as in Mitsuba.
    f.write("nover.xml", "<scene>\n</scene>");
    let main = f.write("main.xml", &scene("<include filename=\"nover.xml\"/>"));
    load_path_fails(&main, &f.at("nover.xml", 1, 1), &["'version'"]);
    // A missing file, and a file that is not an object inside an object.
    let main = f.write("main.xml", &scene("<include filename=\"nothere.xml\"/>"));
    load_path_fails(
        &main,
        &f.at("main.xml", 3, 1),
        &["nothere.xml", "file not found"],
    );
    f.write(
        "float.xml",
        "<float version=\"3.0.0\" name=\"x\" value=\"1\"/>",
    );
    let main = f.write(
        "main.xml",
        &scene("<shape type=\"sphere\">\n<include filename=\"float.xml\"/>\n</shape>"),
    );
    load_path_fails(
        &main,
        &f.at("float.xml", 1, 1),
        &["root must be <scene> or an object"],
    );
    let main = f.write(
        "main.xml",
        &scene("<include filename=\"bad.xml\" kind=\"x\"/>"),
    );
    load_path_fails(&main, &f.at("main.xml", 3, 1), &["'kind'"]);
}

#[test]
fn an_include_cycle_is_an_error_at_the_include_that_closes_it() {
    let f = Files::new("include-cycle");
    f.write(
        "a.xml",
        "<scene version=\"3.0.0\">\n  <include filename=\"sub/b.xml\"/>\n</scene>",
    );
    f.write(
        "sub/b.xml",
        "<scene version=\"3.0.0\">\n\n    <include filename=\"../a.xml\"/>\n</scene>",
    );
    let main = f.write("main.xml", &scene("<include filename=\"a.xml\"/>"));
    load_path_fails(
        &main,
        &f.at("sub/b.xml", 3, 5),
        &["include cycle", "a.xml includes", "b.xml"],
    );
    // A file including itself, and the scene file including itself.
    f.write(
        "self.xml",
        "<scene version=\"3.0.0\">\n<include filename=\"self.xml\"/>\n</scene>",
    );
    let main = f.write("main.xml", &scene("<include filename=\"self.xml\"/>"));
    load_path_fails(&main, &f.at("self.xml", 2, 1), &["include cycle"]);
    let main = f.write("main.xml", &scene("<include filename=\"main.xml\"/>"));
    load_path_fails(&main, &f.at("main.xml", 3, 1), &["include cycle"]);
    // The same file twice, not nested, is fine (its ids must differ, though).
    f.write(
        "plain.xml",
        "<scene version=\"3.0.0\"><shape type=\"sphere\"/></scene>",
    );
    let main = f.write(
        "main.xml",
        &scene("<include filename=\"plain.xml\"/>\n<include filename=\"plain.xml\"/>"),
    );
    assert_eq!(load_path(&main).scene.instances.len(), 2);
    f.write(
        "ided.xml",
        "<scene version=\"3.0.0\">\n<bsdf type=\"diffuse\" id=\"m\"/></scene>",
    );
    let main = f.write(
        "main.xml",
        &scene("<include filename=\"ided.xml\"/>\n<include filename=\"ided.xml\"/>"),
    );
    load_path_fails(
        &main,
        &f.at("ided.xml", 2, 1),
        &["id 'm' is already used at"],
    );
}

#[test]
fn alias_gives_an_object_a_second_id() {
    let l = load(&scene(
        r#"<bsdf type="diffuse" id="a"><float name="reflectance" value="0.3"/></bsdf>
<alias id="a" as="b"/>
<shape type="rectangle"><ref id="b"/></shape>
<shape type="rectangle"><bsdf type="twosided"><alias id="b" as="c"/><ref id="c"/></bsdf></shape>"#,
    ));
    assert_close(reflectance_of(&l, 0), Vec3::splat(0.3), 1e-6);
    assert_close(reflectance_of(&l, 1), Vec3::splat(0.3), 1e-6);
    fails(
        &scene("<alias id=\"later\" as=\"x\"/>\n<bsdf type=\"diffuse\" id=\"later\"/>"),
        "test.xml:3:1:",
        &[
            "<alias id=\"later\">",
            "no object with this id is defined before",
        ],
    );
    fails(
        &scene(
            "<bsdf type=\"diffuse\" id=\"a\"/>\n<bsdf type=\"diffuse\" id=\"b\"/>\n<alias id=\"a\" as=\"b\"/>",
        ),
        "test.xml:5:1:",
        &["<alias as=\"b\">", "already used at test.xml:4:1"],
    );
    fails(
        &scene("<bsdf type=\"diffuse\" id=\"a\"/>\n<alias id=\"a\"/>"),
        "test.xml:4:1:",
        &["<alias> needs the attribute 'as'"],
    );
    // An id taken by an alias cannot be given to a later object.
    fails(
        &scene(
            "<bsdf type=\"diffuse\" id=\"a\"/>\n<alias id=\"a\" as=\"b\"/>\n<bsdf type=\"diffuse\" id=\"b\"/>",
        ),
        "test.xml:5:1:",
        &["id 'b' is already used at test.xml:3:1"],
    );
}

#[test]
fn path_adds_a_folder_for_file_names() {
    let f = Files::new("path");
    std::fs::create_dir_all(f.0.join("assets/meshes")).unwrap();
    std::fs::copy(
        meshes().join("quad.ply"),
        f.0.join("assets/meshes/only-here.ply"),
    )
    .unwrap();
    f.write("assets/grey.spd", "400 0.5\n700 0.5\n");
    // Plugins are built after parsing in Mitsuba, so a later <path> serves an earlier mesh;
    // a spectrum file is read while parsing, so only an earlier <path> serves it.
    let main = f.write(
        "main.xml",
        &scene(
            r#"<shape type="ply"><string name="filename" value="only-here.ply"/></shape>
<path value="assets"/>
<path value="meshes"/>
<shape type="rectangle"><bsdf type="diffuse"><spectrum name="reflectance" filename="grey.spd"/></bsdf></shape>"#,
        ),
    );
    let l = load_path(&main);
    assert_near(
        hit_t(&l, Vec3::new(0.5, 0.5, 2.0), DOWN).unwrap(),
        2.0,
        1e-5,
    );
    let rho = reflectance_of(&l, 1);
    assert!(
        (rho - Vec3::splat(0.5)).abs().max_element() < 0.005,
        "{rho}"
    );
    let main = f.write(
        "main.xml",
        &scene(
            "<shape type=\"rectangle\"><bsdf type=\"diffuse\">\n<spectrum name=\"reflectance\" filename=\"grey.spd\"/></bsdf></shape>\n<path value=\"assets\"/>",
        ),
    );
    load_path_fails(
        &main,
        &f.at("main.xml", 4, 1),
        &["grey.spd", "file not found"],
    );
    let main = f.write("main.xml", &scene("<path value=\"nowhere\"/>"));
    load_path_fails(
        &main,
        &f.at("main.xml", 3, 1),
        &["<path value=\"nowhere\">", "no such folder"],
    );
    let main = f.write(
        "main.xml",
        &scene("<shape type=\"sphere\">\n<path value=\"assets\"/>\n</shape>"),
    );
    load_path_fails(
        &main,
        &f.at("main.xml", 4, 1),
        &["only be a child of the root"],
    );
}

#[test]
fn spectra_become_the_colours_of_mitsubas_rgb_variants() {
    // Expected values: Mitsuba 3.9.1 scalar_rgb, mi.traverse of the same elements.
    let l = load(&scene(
        r#"<shape type="rectangle"><bsdf type="diffuse"><spectrum name="reflectance" value="400:0.1, 500:0.5, 600:0.9, 700:0.3"/></bsdf></shape>
<shape type="rectangle"><transform name="to_world"><translate z="-2"/></transform><emitter type="area"><spectrum name="radiance" value="400:0.1, 500:0.5, 600:0.9, 700:0.3"/></emitter></shape>
<shape type="rectangle"><transform name="to_world"><translate z="-4"/></transform><emitter type="area"><spectrum name="radiance" value="2.5"/></emitter></shape>
<shape type="rectangle"><transform name="to_world"><translate z="-6"/></transform><bsdf type="diffuse"><spectrum name="reflectance" value="0.25"/></bsdf></shape>"#,
    ));
    let rel = |a: Vec3, b: Vec3| ((a - b) / b).abs().max_element();
    let rho = reflectance_of(&l, 0);
    assert!(
        rel(rho, Vec3::new(0.854797, 0.68754, 0.265015)) < 2e-5,
        "{rho}"
    );
    let emitted = |z: f32| {
        let ray = Ray::new(Vec3::new(0.1, 0.0, z), DOWN);
        let hit = l.scene.intersect(&ray).expect("hit");
        l.scene.interaction(&ray, &hit).emitted()
    };
    let e = emitted(-1.0);
    assert!(rel(e, Vec3::new(0.999234, 0.6597, 0.229444)) < 2e-5, "{e}");
    // A uniform emitter spectrum is the equal-energy white of sRGB, not grey.
    let e = emitted(-3.0);
    assert!(rel(e, Vec3::new(3.01198, 2.37073, 2.27229)) < 2e-5, "{e}");
    assert_close(reflectance_of(&l, 3), Vec3::splat(0.25), 1e-7);
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);

    // A point light's uniform intensity gets the same colour (2 → (2.40959, 1.89658, 1.81783)).
    let l = load(&scene(
        r#"<emitter type="point"><point name="position" x="0" y="0" z="1"/><spectrum name="intensity" value="2"/></emitter>"#,
    ));
    let r = RefPoint {
        p: Vec3::ZERO,
        n: Vec3::ZERO,
    };
    let s = l.scene.emitters[0]
        .sample_direction(&r, Vec2::splat(0.5))
        .unwrap();
    assert!(
        rel(s.weight, Vec3::new(2.40959, 1.89658, 1.81783)) < 2e-5,
        "{}",
        s.weight
    );

    // The same spectrum from a .spd file (comments, blank lines, CRLF), and out of gamut.
    let f = Files::new("spd");
    f.write(
        "s.spd",
        "# a test spectrum\n400 0.1\n500 0.5   # green\n\n600\t0.9\r\n700 0.3\n",
    );
    let main = f.write(
        "main.xml",
        &scene(
            "<shape type=\"rectangle\"><bsdf type=\"diffuse\"><spectrum name=\"reflectance\" filename=\"s.spd\"/></bsdf></shape>\n<shape type=\"rectangle\"><bsdf type=\"diffuse\">\n<spectrum name=\"reflectance\" value=\"400:1.5, 500:2.5, 600:0.9, 700:3\"/></bsdf></shape>",
        ),
    );
    let l = load_path(&main);
    assert!(rel(reflectance_of(&l, 0), rho) < 1e-6);
    assert!(rel(reflectance_of(&l, 1), Vec3::new(0.923008, 1.0, 1.0)) < 2e-5);
    assert_eq!(l.warnings.len(), 1, "{:?}", l.warnings);
    assert!(
        l.warnings[0].starts_with(&f.at("main.xml", 5, 1)) && l.warnings[0].contains("clipped"),
        "{:?}",
        l.warnings
    );
}

#[test]
fn malformed_spectra_are_errors_at_their_element() {
    let bsdf = |s: &str| {
        scene(&format!(
            "<shape type=\"rectangle\"><bsdf type=\"diffuse\">\n{s}\n</bsdf></shape>"
        ))
    };
    for (s, needle) in [
        (
            r#"<spectrum name="reflectance" value="500:0.5, 400:0.1"/>"#,
            "wavelengths must increase",
        ),
        (
            r#"<spectrum name="reflectance" value="400:0.5, 400:0.1"/>"#,
            "wavelengths must increase",
        ),
        (
            r#"<spectrum name="reflectance" value="500:1"/>"#,
            "at least two",
        ),
        (
            r#"<spectrum name="reflectance" value="400:0.1, 500:x"/>"#,
            "'500:x' is not a wavelength:value pair",
        ),
        (
            r#"<spectrum name="reflectance" value="400:nan, 500:1"/>"#,
            "'400:nan'",
        ),
        (
            r#"<spectrum name="reflectance" value="0.5, 500:1"/>"#,
            "'0.5' is not a wavelength:value pair",
        ),
        (
            r#"<spectrum name="reflectance" value="inf"/>"#,
            "not a finite number",
        ),
        (
            r#"<spectrum name="reflectance" value="1" filename="a.spd"/>"#,
            "either a 'value' or a 'filename'",
        ),
        (
            r#"<spectrum name="reflectance"/>"#,
            "either a 'value' or a 'filename'",
        ),
        (
            r#"<spectrum name="reflectance" filename="none.spd"/>"#,
            "file not found",
        ),
    ] {
        fails(&bsdf(s), "test.xml:4:1:", &[needle]);
    }
    let f = Files::new("spd-errors");
    f.write("bad.spd", "400 0.1\n500 0.5 0.7\n");
    f.write("bad.txt", "400 0.1\n500 0.5\n");
    for (file, needle) in [
        ("bad.spd", "bad.spd:2: expected 'wavelength value'"),
        ("bad.txt", "'.spd'"),
    ] {
        let main = f.write(
            "main.xml",
            &bsdf(&format!(
                "<spectrum name=\"reflectance\" filename=\"{file}\"/>"
            )),
        );
        load_path_fails(&main, &f.at("main.xml", 4, 1), &[needle]);
    }
}

#[test]
fn orthographic_and_thinlens_sensors_load() {
    let l = load(
        "<scene version=\"3.0.0\"><sensor type=\"orthographic\"><transform name=\"to_world\"><scale value=\"2\"/><lookat origin=\"0, 0, 5\" target=\"0, 0, 0\" up=\"0, 1, 0\"/></transform><film type=\"hdrfilm\"><integer name=\"width\" value=\"8\"/><integer name=\"height\" value=\"8\"/></film></sensor></scene>",
    );
    // Film corner (0, 0): local (1, 1) scaled by 2; looking down −z from z = 5 with +x to the
    // image's left means world x = −2.
    let r = camera_ray(&l, 0.0, 0.0);
    assert_close(r.d, DOWN, 1e-6);
    assert_close(r.o, Vec3::new(-2.0, 2.0, 5.0 - 0.02), 1e-5);
    let l = load(
        "<scene version=\"3.0.0\"><sensor type=\"thinlens\"><float name=\"aperture_radius\" value=\"0.5\"/><float name=\"focus_distance\" value=\"4\"/><float name=\"fov\" value=\"45\"/><film type=\"hdrfilm\"><integer name=\"width\" value=\"8\"/><integer name=\"height\" value=\"8\"/></film></sensor></scene>",
    );
    let (a, _) = l
        .sensor
        .camera
        .sample_ray(Vec2::splat(0.5), Vec2::new(0.0, 0.5));
    let (b, _) = l
        .sensor
        .camera
        .sample_ray(Vec2::splat(0.5), Vec2::new(1.0, 0.5));
    // From opposite edges of the lens to the same point on the axis at z = 4.
    assert_close(
        a.o + a.d * ((4.0 - a.o.z) / a.d.z),
        Vec3::new(0.0, 0.0, 4.0),
        1e-5,
    );
    assert_close(
        b.o + b.d * ((4.0 - b.o.z) / b.d.z),
        Vec3::new(0.0, 0.0, 4.0),
        1e-5,
    );
    assert!(
        (a.o.x + 0.5).abs() < 0.01 && (b.o.x - 0.5).abs() < 0.01,
        "{} {}",
        a.o,
        b.o
    );
    fails(
        "<scene version=\"3.0.0\">\n<sensor type=\"thinlens\">\n<float name=\"aperture_radius\" value=\"0.1\"/>\n<float name=\"principal_point_offset_x\" value=\"0.1\"/>\n</sensor>\n</scene>",
        "test.xml:4:1:",
        &["principal_point_offset_x"],
    );
}

#[test]
fn instances_place_a_shapegroups_shapes() {
    let l = load(&scene(
        r#"<shape type="shapegroup" id="g">
    <shape type="rectangle"><bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.4, 0.6"/></bsdf></shape>
    <shape type="ply"><string name="filename" value="quad.ply"/><transform name="to_world"><translate x="3" z="-1"/></transform></shape>
</shape>
<shape type="instance"><ref id="g"/><transform name="to_world"><translate x="10"/></transform></shape>
<shape type="instance"><ref id="g"/><transform name="to_world"><scale value="2"/><translate y="-10"/></transform></shape>"#,
    ));
    // The group alone renders nothing; each instance adds both shapes.
    assert_eq!(l.scene.instances.len(), 4);
    assert_eq!(hit_t(&l, Vec3::new(0.2, 0.2, 5.0), DOWN), None);
    assert_near(
        hit_t(&l, Vec3::new(10.2, 0.2, 5.0), DOWN).unwrap(),
        5.0,
        1e-5,
    );
    // The scaled instance: the rectangle spans ±2, the quad x ∈ [4, 8] at z = −2.
    assert_near(
        hit_t(&l, Vec3::new(1.9, -8.1, 5.0), DOWN).unwrap(),
        5.0,
        1e-5,
    );
    assert_near(
        hit_t(&l, Vec3::new(6.0, -10.0, 5.0), DOWN).unwrap(),
        7.0,
        1e-5,
    );
    assert_near(
        hit_t(&l, Vec3::new(13.0, 0.0, 5.0), DOWN).unwrap(),
        6.0,
        1e-5,
    );
    assert_eq!(hit_t(&l, Vec3::new(3.0, 0.0, 5.0), DOWN), None);
    let rho = bsdf_value(&l, Vec3::new(10.2, 0.2, 5.0), DOWN, Vec3::Z) * luz_core::PI;
    assert_close(rho, Vec3::new(0.2, 0.4, 0.6), 1e-6);

    // Analytic shapes are instanced too: a unit sphere, scaled by 2 and moved to x = 20.
    let l = load(&scene(
        r#"<shape type="shapegroup" id="s"><shape type="sphere"/></shape>
<shape type="instance"><ref id="s"/><transform name="to_world"><scale value="2"/><translate x="20"/></transform></shape>"#,
    ));
    assert_near(
        hit_t(&l, Vec3::new(20.0, 0.0, 5.0), DOWN).unwrap(),
        3.0,
        1e-5,
    );
    assert_near(
        hit_t(&l, Vec3::new(21.0, 0.0, 5.0), DOWN).unwrap(),
        5.0 - 3f32.sqrt(),
        1e-5,
    );
    assert_eq!(hit_t(&l, Vec3::new(22.1, 0.0, 5.0), DOWN), None);
    let (ng, ns) = normals(&l, Vec3::new(21.0, 0.0, 5.0), DOWN);
    let want = Vec3::new(1.0, 0.0, 3f32.sqrt()) / 2.0;
    assert_close(ng, want, 1e-5);
    assert_close(ns, want, 1e-5);

    let group = "<shape type=\"shapegroup\" id=\"g\"><shape type=\"rectangle\"/></shape>";
    for (body, at, needle) in [
        (
            "<shape type=\"shapegroup\" id=\"g\">\n<shape type=\"rectangle\"><emitter type=\"area\"><rgb name=\"radiance\" value=\"1\"/></emitter></shape>\n</shape>".to_string(),
            "test.xml:4:1:",
            "emitters in a shapegroup are not supported",
        ),
        (
            format!("{group}\n<shape type=\"instance\"><ref id=\"g\"/><transform name=\"to_world\"><scale x=\"0\"/></transform></shape>"),
            "test.xml:4:37:",
            "the transform is singular",
        ),
        (
            format!("{group}\n<shape type=\"instance\"><ref id=\"g\"/>\n<bsdf type=\"diffuse\"/></shape>"),
            "test.xml:5:1:",
            "it takes only a <ref> to a shapegroup",
        ),
        (
            "<shape type=\"instance\">\n<ref id=\"nothing\"/></shape>".to_string(),
            "test.xml:4:1:",
            "no shapegroup with this id",
        ),
        (
            "<bsdf type=\"diffuse\" id=\"b\"/>\n<shape type=\"instance\">\n<ref id=\"b\"/></shape>".to_string(),
            "test.xml:5:1:",
            "is not a shapegroup",
        ),
        (
            "<shape type=\"shapegroup\" id=\"g\">\n<shape type=\"shapegroup\" id=\"h\"/>\n</shape>".to_string(),
            "test.xml:4:1:",
            "cannot be nested in a shapegroup",
        ),
        (
            format!("{group}\n<shape type=\"instance\"/>"),
            "test.xml:4:1:",
            "needs a <ref",
        ),
    ] {
        fails(&scene(&body), at, &[needle]);
    }
}

/// A shape reads its hits' uv only if its BSDF or emitter holds a texture that is not constant
/// (nested, by `<ref>` to it or to a BSDF holding one); elsewhere the interaction skips the uv
/// (zero) and everything else is the same bits.
#[test]
fn only_shapes_with_a_varying_texture_read_uv() {
    let board = r#"<texture type="checkerboard" name="reflectance"/>"#;
    let body = format!(
        r#"<texture type="checkerboard" id="board"/>
<bsdf type="diffuse" id="textured">{board}</bsdf>
<bsdf type="diffuse" id="plain"><rgb name="reflectance" value="0.2, 0.4, 0.6"/></bsdf>
<shape type="sphere"><point name="center" x="0" y="0" z="0"/></shape>
<shape type="sphere"><point name="center" x="3" y="0" z="0"/><bsdf type="diffuse">{board}</bsdf></shape>
<shape type="sphere"><point name="center" x="6" y="0" z="0"/><ref id="textured"/></shape>
<shape type="sphere"><point name="center" x="9" y="0" z="0"/><bsdf type="diffuse"><ref id="board" name="reflectance"/></bsdf></shape>
<shape type="sphere"><point name="center" x="12" y="0" z="0"/><emitter type="area"><texture type="checkerboard" name="radiance"/></emitter></shape>
<shape type="sphere"><point name="center" x="15" y="0" z="0"/><ref id="plain"/></shape>
<shape type="rectangle"><bsdf type="diffuse"><float name="reflectance" value="0.3"/></bsdf><emitter type="area"><rgb name="radiance" value="2, 1, 1"/></emitter></shape>"#
    );
    let mut l = load(&scene(&body));
    let reads: Vec<bool> = (0..7).map(|i| l.scene.reads_uv(i)).collect();
    // Colours given as values are constant textures, which read nothing.
    assert_eq!(reads, [false, true, true, true, true, false, false]);
    // Above each sphere's top, down: the uv where it is read, zero elsewhere, and the same
    // position and frame bits as the interaction that computes it.
    let bits = |v: Vec3| v.to_array().map(f32::to_bits);
    for k in 0..6 {
        let ray = Ray::new(Vec3::new(3.0 * k as f32 + 0.3, 0.2, 5.0), DOWN);
        let hit = l.scene.intersect(&ray).expect("the ray hits the sphere");
        let a = l.scene.interaction(&ray, &hit);
        let (p, ng, frame, wi, uv) = (a.p, a.ng, a.frame, a.wi_local, a.uv);
        l.scene.set_reads_uv(k, true);
        let b = l.scene.interaction(&ray, &hit);
        assert!(b.uv != Vec2::ZERO, "sphere {k}: uv {}", b.uv);
        assert_eq!(uv == Vec2::ZERO, !reads[k], "sphere {k}: uv {uv}");
        for (x, y) in [
            (p, b.p),
            (ng, b.ng),
            (frame.s, b.frame.s),
            (frame.t, b.frame.t),
            (frame.n, b.frame.n),
            (wi, b.wi_local),
        ] {
            assert_eq!(bits(x), bits(y), "sphere {k}");
        }
    }
}
