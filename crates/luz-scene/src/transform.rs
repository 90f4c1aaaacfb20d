//! `<transform>`: the composition of its translate/rotate/scale/matrix/lookat children (in
//! double precision) and the `Value::Transform` it gives. All of the transform code is here.

use crate::Loader;
use crate::xml::{self, Node};
use glam::DMat4;
use luz_core::props::{Result, Value};

impl Loader<'_, '_> {
    /// A `<transform name="…">` property: its children composed ([`Loader::transform`]), as
    /// the single-precision matrix the plugins take; singular or non-finite ones are errors.
    pub(crate) fn transform_property(&mut self, n: Node) -> Result<Value> {
        self.check_attrs(n, &["name"])?;
        let m = self.transform(n)?;
        let m = self.world_transform(n, m).as_mat4();
        if !m.is_finite() || m.determinant() == 0.0 {
            return Err(self.err(
                n,
                format!(
                    "<transform name=\"{}\">: the transform is singular (e.g. a zero scale) or not finite",
                    n.attribute("name").unwrap_or("")
                ),
            ));
        }
        Ok(Value::Transform(m))
    }

    /// Children of `<transform>` in order, each left-multiplied (Mitsuba's convention), in
    /// double precision as Mitsuba's parser.
    pub(crate) fn transform(&mut self, n: Node) -> Result<DMat4> {
        let mut m = DMat4::IDENTITY;
        for c in xml::elements(n) {
            let t = match c.tag_name().name() {
                "translate" => {
                    self.check_attrs(c, &["value", "x", "y", "z"])?;
                    DMat4::from_translation(self.xyz(c, 0.0, false)?.into())
                }
                "scale" => {
                    self.check_attrs(c, &["value", "x", "y", "z"])?;
                    DMat4::from_scale(self.xyz(c, 1.0, true)?.into())
                }
                "rotate" => {
                    self.check_attrs(c, &["value", "x", "y", "z", "angle"])?;
                    let axis = glam::DVec3::from(self.xyz(c, 0.0, false)?);
                    let angle = self.number(c, "angle")?;
                    if axis.length_squared() == 0.0 {
                        return Err(
                            self.err(c, "<rotate> needs a non-zero axis (x, y, z or value)")
                        );
                    }
                    DMat4::from_axis_angle(axis.normalize(), angle.to_radians())
                }
                "matrix" => {
                    self.check_attrs(c, &["value"])?;
                    let s = self.required(c, "value")?;
                    let v = self.numbers(c, &s, "<matrix>")?;
                    match v.len() {
                        16 => {
                            DMat4::from_cols_array(&std::array::from_fn(|i| v[(i % 4) * 4 + i / 4]))
                        }
                        9 => DMat4::from_mat3(glam::DMat3::from_cols_array(&std::array::from_fn(
                            |i| v[(i % 3) * 3 + i / 3],
                        ))),
                        k => return Err(self.err(
                            c,
                            format!(
                                "<matrix>: expected 16 (or 9) numbers in row-major order, found {k}"
                            ),
                        )),
                    }
                }
                "lookat" => {
                    self.check_attrs(c, &["origin", "target", "up"])?;
                    let get = |me: &mut Self, a: &str| -> Result<glam::DVec3> {
                        let s = me.required(c, a)?;
                        let v = me.numbers(c, &s, &format!("<lookat {a}>"))?;
                        if v.len() != 3 {
                            return Err(me.err(c, format!("<lookat {a}>: expected 3 numbers")));
                        }
                        Ok(glam::DVec3::new(v[0], v[1], v[2]))
                    };
                    let origin = get(self, "origin")?;
                    let target = get(self, "target")?;
                    let dir = (target - origin).normalize_or_zero();
                    if dir == glam::DVec3::ZERO {
                        return Err(self.err(c, "<lookat>: origin and target coincide"));
                    }
                    let up = if c.attribute("up").is_some() {
                        get(self, "up")?
                    } else {
                        dir.any_orthonormal_vector()
                    };
                    let left = up.cross(dir).normalize_or_zero();
                    if left == glam::DVec3::ZERO {
                        return Err(
                            self.err(c, "<lookat>: 'up' is parallel to the viewing direction")
                        );
                    }
                    let new_up = dir.cross(left);
                    DMat4::from_cols(
                        left.extend(0.0),
                        new_up.extend(0.0),
                        dir.extend(0.0),
                        origin.extend(1.0),
                    )
                }
                other => {
                    return Err(self.err(
                        c,
                        format!("unknown transform <{other}>; expected translate, rotate, scale, matrix or lookat"),
                    ));
                }
            };
            m = t * m;
        }
        Ok(m)
    }
}
