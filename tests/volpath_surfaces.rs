//! A scene pays only for what it uses: `volpath` on a scene without media and without
//! pass-through surfaces runs the path integrator's estimator (Russian roulette one bounce later,
//! as Mitsuba's volpath counts it), so it renders exactly what `path` renders with rr_depth + 1 —
//! bit for bit, with no media bookkeeping per bounce. (Measured with callgrind on the Cornell
//! box at 1 spp: 867.1 M instructions against path's 863.2 M, the difference being load time;
//! before this, volpath's own loop cost 897.6 M.)

use luz_tests::{render_str, root};

fn with_integrator(xml: &str, integrator: &str) -> String {
    let at = xml.find("<integrator").expect("an integrator");
    let end = at + xml[at..].find("</integrator>").expect("closed") + "</integrator>".len();
    format!("{}{integrator}{}", &xml[..at], &xml[end..])
}

#[test]
fn volpath_without_media_is_path_with_the_same_depths() {
    let xml = std::fs::read_to_string(root().join("scenes/cornell-box.xml")).unwrap();
    let path = with_integrator(
        &xml,
        r#"<integrator type="path"><integer name="max_depth" value="8"/><integer name="rr_depth" value="3"/></integrator>"#,
    );
    let volpath = with_integrator(
        &xml,
        r#"<integrator type="volpath"><integer name="max_depth" value="8"/><integer name="rr_depth" value="2"/></integrator>"#,
    );
    let a = render_str(&path, 2, 7);
    let b = render_str(&volpath, 2, 7);
    assert_eq!(
        a.image.data, b.image.data,
        "volpath must run path's estimator here"
    );
    // The Russian-roulette offset matters: the same rr_depth gives a different image.
    let same_rr = with_integrator(
        &xml,
        r#"<integrator type="volpath"><integer name="max_depth" value="8"/><integer name="rr_depth" value="3"/></integrator>"#,
    );
    assert_ne!(render_str(&same_rr, 2, 7).image.data, a.image.data);
}
