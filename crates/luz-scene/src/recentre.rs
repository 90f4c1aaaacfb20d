//! Scenes far from the origin are loaded again, translated so that their content is centred on
//! the origin before anything is rounded to float32.
//!
//! luz offsets ray origins by about 16 ulps of the hit point's magnitude
//! (`luz_core::geometry::offset_origin`) and stores geometry in float32. A scene 2·10⁴ units from
//! the origin has ulps of 2·10⁻³ there: offsets of 0.03 units, a tenth of a 0.3-radius sphere,
//! which brightens caustics and leaks light. Rendering is translation invariant, so the loader
//! moves the whole scene (camera included) by −c: transforms are composed in double precision
//! (as Mitsuba's parser does), and the translation is applied to each world-space `to_world`
//! before its conversion to float32. Then the far scene's float32 geometry and offsets are the
//! origin scene's.
//!
//! c is chosen after a first load: the centre of the shapes' bounds, rounded to whole units, when
//! it lies more than [`FAR`] times the scene's own size (plus [`MIN_SHIFT`]) from the origin; the
//! second load pays for far scenes only.

use crate::Loader;
use crate::xml::Node;
use glam::{DMat4, DVec3};
use luz_core::geometry::Aabb;
use luz_core::props::{Props, Value};

/// How many times its own half-size a scene's centre must be from the origin to be moved.
const FAR: f32 = 8.0;
/// And at least this far (units): nearer, offsets are below 2⁻¹⁹·(1 + 64) ≈ 1.2·10⁻⁴ anyway.
const MIN_SHIFT: f32 = 64.0;

/// The largest coordinate a shape may reach. Beyond it, the products of float32 ray–triangle
/// arithmetic (edge × edge ≈ coordinate²) overflow and the shape can no longer be hit.
pub(crate) const MAX_COORDINATE: f32 = 1e18;

/// An error if `shape` reaches beyond ±[`MAX_COORDINATE`].
pub(crate) fn check_extent(shape: &dyn luz_core::shape::Shape) -> Result<(), String> {
    let b = luz_core::shape::shape_bounds(shape);
    check_bounds(b, "shape")
}

/// An error if `b`, the bounds of a `what` (shape, instance), reach beyond ±[`MAX_COORDINATE`].
pub(crate) fn check_bounds(b: Aabb, what: &str) -> Result<(), String> {
    let far = b.min.abs().max(b.max.abs()).max_element();
    if b.is_empty() || far <= MAX_COORDINATE {
        return Ok(());
    }
    Err(format!(
        "the {what} reaches coordinate {far:e}, beyond ±{MAX_COORDINATE:e}: float32 ray intersection overflows there (luz supports |x|, |y|, |z| ≤ {MAX_COORDINATE:e}; scale the scene down)"
    ))
}

/// The translation c to remove from a scene whose shapes span `bounds`, or `None` if the scene
/// is near enough to the origin as it is.
pub(crate) fn shift_for(bounds: Aabb) -> Option<DVec3> {
    if bounds.is_empty() || !(bounds.min.is_finite() && bounds.max.is_finite()) {
        return None;
    }
    let centre = (bounds.min + bounds.max) * 0.5;
    let half = ((bounds.max - bounds.min) * 0.5).max_element();
    let far = centre.abs().max_element();
    (far > FAR * half + MIN_SHIFT && std::env::var_os("NO_RECENTRE").is_none())
        .then(|| centre.as_dvec3().round())
}

/// Whether `n`, an object element, is placed in world space by its `to_world`: shapes (not in
/// a shapegroup, whose members live in the group's space), instances, sensors, and the
/// emitters that have a position. Lights at infinity and `area` emitters are left alone.
pub(crate) fn in_world_space(n: Node) -> bool {
    let plugin = n.attribute("type").unwrap_or("");
    let placed = match n.tag_name().name() {
        "shape" => plugin != "shapegroup",
        "sensor" => true,
        "emitter" => matches!(plugin, "point" | "spot"),
        _ => false,
    };
    placed
        && !n
            .ancestors()
            .skip(1)
            .any(|a| a.tag_name().name() == "shape" && a.attribute("type") == Some("shapegroup"))
}

/// `to_world` (in double precision) moved by −`shift`.
pub(crate) fn moved(m: DMat4, shift: DVec3) -> DMat4 {
    DMat4::from_translation(-shift) * m
}

impl Loader<'_, '_> {
    /// The translation this load removes from world-space `to_world`s, if any, for the object
    /// element `obj`.
    fn shift_of(&self, obj: Option<Node>) -> Option<DVec3> {
        self.st.shift.filter(|_| obj.is_some_and(in_world_space))
    }

    /// `<transform name="to_world">` `n` of a world-space object, moved by −c.
    pub(crate) fn world_transform(&self, n: Node, m: DMat4) -> DMat4 {
        match self.shift_of(n.parent_element()) {
            Some(c) if n.attribute("name") == Some("to_world") => moved(m, c),
            _ => m,
        }
    }

    /// `<point name="position">` `n` of a point light, moved by −c.
    pub(crate) fn world_point(&self, n: Node, p: [f64; 3]) -> [f64; 3] {
        let obj = n.parent_element();
        match self.shift_of(obj) {
            Some(c)
                if n.attribute("name") == Some("position")
                    && obj.and_then(|o| o.attribute("type")) == Some("point") =>
            {
                (DVec3::from(p) - c).into()
            }
            _ => p,
        }
    }

    /// For a world-space object element `n` without a `to_world` (and, for a point light,
    /// without a `position`): the translation by −c as its `to_world`.
    pub(crate) fn complete_world(&self, n: Node, props: &mut Props) -> luz_core::props::Result<()> {
        let Some(c) = self.shift_of(Some(n)) else {
            return Ok(());
        };
        if props.has("to_world") || (props.plugin == "point" && props.has("position")) {
            return Ok(());
        }
        let pos = props.pos.clone();
        props.insert(
            "to_world",
            Value::Transform(moved(DMat4::IDENTITY, c).as_mat4()),
            pos,
        )
    }
}
