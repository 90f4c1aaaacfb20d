//! Object construction: an element's property bag ([`Props`]) from its children, handed to its
//! plugin registry; `<ref>`s, ids and shapes (with their BSDF, emitter and media).

use crate::assembly::Target;
use crate::limits::{MAX_OBJECT_DEPTH, MAX_OBJECT_TREE};
use crate::xml::{self, Node};
use crate::{Extent, Loader, ShapeMedia};
use luz_core::medium::Medium;
use luz_core::props::{Error, Object, ObjectValue, Props, Result, Value};
use luz_core::scene::ShapeDesc;
use std::sync::Arc;

pub(crate) const OBJECT_TAGS: &[&str] = &[
    "bsdf",
    "emitter",
    "shape",
    "sensor",
    "film",
    "sampler",
    "rfilter",
    "integrator",
    "texture",
    "medium",
    "phase",
];

pub(crate) const PROPERTY_TAGS: &[&str] = &[
    "float",
    "integer",
    "boolean",
    "string",
    "rgb",
    "spectrum",
    "point",
    "vector",
    "transform",
];

/// Another handle on a shareable object (BSDF, texture or medium) for a `<ref>` or `<alias>`.
pub(crate) fn share(v: &ObjectValue) -> ObjectValue {
    match v {
        ObjectValue::Bsdf(b) => ObjectValue::Bsdf(b.clone()),
        ObjectValue::Texture(t) => ObjectValue::Texture(t.clone()),
        ObjectValue::Other(o) => ObjectValue::Other(Box::new(
            o.downcast_ref::<Arc<dyn Medium>>()
                .expect("media are the only other objects named")
                .clone(),
        )),
        ObjectValue::Emitter(_) => unreachable!("emitters are not shared"),
    }
}

/// A shape's `interior` and `exterior` media (nested `<medium name="interior" …>` or
/// `<ref name="interior" id="…"/>`), taken before the shape plugin reads the rest.
pub(crate) fn shape_media(props: &mut Props) -> Result<ShapeMedia> {
    let mut out: ShapeMedia = [None, None];
    for (name, obj) in props.take_objects("medium") {
        let k = match name.as_deref() {
            Some("interior") => 0,
            Some("exterior") => 1,
            _ => {
                return Err(Error::at(
                    &obj.pos,
                    "a <medium> in a <shape> needs name=\"interior\" or name=\"exterior\"",
                ));
            }
        };
        if out[k].is_some() {
            return Err(Error::at(&obj.pos, "this medium is given twice"));
        }
        let ObjectValue::Other(b) = obj.value else {
            return Err(Error::at(&obj.pos, "expected a medium"));
        };
        match b.downcast::<Arc<dyn Medium>>() {
            Ok(m) => out[k] = Some(*m),
            Err(_) => return Err(Error::at(&obj.pos, "expected a medium")),
        }
    }
    Ok(out)
}

impl Loader<'_, '_> {
    /// Registers the id of a top-level element that `props` does not build.
    pub(crate) fn register_id(&mut self, n: Node) -> Result<Option<String>> {
        let Some(id) = self.attr(n, "id")? else {
            return Ok(None);
        };
        if let Some((prev, _)) = self.st.ids.get(&id) {
            return Err(self.err(n, format!("id '{id}' is already used at {prev}")));
        }
        self.check_unique_id(n, &id)?;
        self.st
            .ids
            .insert(id.clone(), (self.pos(n), n.tag_name().name().to_string()));
        Ok(Some(id))
    }

    pub(crate) fn finish(&mut self, mut props: Props) -> Result<()> {
        self.st.warnings.extend(props.take_warnings());
        for f in props.take_files() {
            self.st.read_file(&f);
        }
        props.finish()
    }

    /// A `<shape>`: its BSDF and emitter are taken here, the rest goes to the shape plugin.
    /// Also whether anything in it reads a hit's uv (a texture that is not constant, in its
    /// BSDF or emitter, nested or by `<ref>`).
    pub(crate) fn shape(&mut self, n: Node) -> Result<(ShapeDesc, ShapeMedia, bool)> {
        let textured_before = self.st.textured_uses;
        let mut props = self.props(n)?;
        let textured = self.st.textured_uses != textured_before;
        let mut bsdfs = props.bsdfs();
        if bsdfs.len() > 1 {
            return Err(Error::at(&bsdfs[1].1, "a <shape> takes at most one <bsdf>"));
        }
        let emitter = props.take_emitter()?;
        let bsdf = match bsdfs.pop() {
            Some((_, _, b)) => b,
            // Mitsuba's defaults: a diffuse BSDF of reflectance 0.5, black (0) on an emitter.
            None => {
                let mut p = Props::new("bsdf", "diffuse", self.pos(n), &self.st.main_dir);
                if emitter.is_some() {
                    p.insert("reflectance", Value::Float(0.0), self.pos(n))?;
                }
                luz_bsdfs::create(&mut p)?
            }
        };
        let media = shape_media(&mut props)?;
        let shape = luz_shapes::create(&mut props)?;
        crate::recentre::check_extent(&*shape).map_err(|m| self.err(n, m))?;
        self.finish(props)?;
        let emitter = match emitter {
            Some((mut e, pos)) => {
                e.attach_shape(shape.clone())
                    .map_err(|m| Error::at(&pos, m))?;
                Some(e)
            }
            None => None,
        };
        Ok((
            ShapeDesc {
                shape,
                bsdf,
                emitter,
            },
            media,
            textured,
        ))
    }

    /// Builds a nested or top-level object element other than shapes, sensors and integrators.
    pub(crate) fn object(&mut self, n: Node) -> Result<Object> {
        let tag = n.tag_name().name().to_string();
        if self.st.building.len() >= MAX_OBJECT_DEPTH {
            return Err(self.err(
                n,
                format!(
                    "<{tag}> is nested in {} objects; luz supports objects nested at most {MAX_OBJECT_DEPTH} deep",
                    self.st.building.len()
                ),
            ));
        }
        self.st.building.push(Extent::default());
        let built = self.props(n);
        let children = self.st.building.pop().unwrap_or_default();
        let mut props = built?;
        let mut extent = self.check_extent(n, children)?;
        let value = match tag.as_str() {
            "bsdf" => ObjectValue::Bsdf(luz_bsdfs::create(&mut props)?),
            "emitter" => ObjectValue::Emitter(luz_emitters::create(&mut props)?),
            "film" => ObjectValue::Other(Box::new(luz_render::films::create(&mut props)?)),
            "rfilter" => ObjectValue::Other(Box::new(luz_render::rfilters::create(&mut props)?)),
            "sampler" => ObjectValue::Other(Box::new(luz_render::samplers::create(&mut props)?)),
            "texture" => {
                let t = luz_textures::create(&mut props)?;
                if t.constant().is_none() {
                    // (`check_extent` has added this object's extent to its parent's already.)
                    extent.textured = true;
                    if let Some(parent) = self.st.building.last_mut() {
                        parent.textured = true;
                    }
                    self.st.textured_uses += 1;
                }
                ObjectValue::Texture(t)
            }
            "medium" => ObjectValue::Other(Box::new(luz_media::media::create(&mut props)?)),
            "phase" => ObjectValue::Other(Box::new(luz_media::phases::create(&mut props)?)),
            _ => return Err(self.err(n, format!("<{tag}> cannot be nested here"))),
        };
        let plugin = props.plugin.clone();
        let id = props.id.clone();
        self.finish(props)?;
        if let Some(id) = id {
            self.st.extent.insert(id.clone(), extent);
            let shareable = match &value {
                ObjectValue::Bsdf(_) | ObjectValue::Texture(_) => Some(share(&value)),
                ObjectValue::Other(o) if o.is::<Arc<dyn Medium>>() => Some(share(&value)),
                _ => None,
            };
            if let Some(v) = shareable {
                self.st
                    .named
                    .insert(id, (self.pos(n), tag.clone(), plugin.clone(), v));
            }
        }
        Ok(Object {
            tag,
            plugin,
            pos: self.pos(n),
            value,
        })
    }

    /// The extent of the object `n` whose children have the extent `children` (see
    /// [`Extent`]); added to the object being built around it. Too deep (through `<ref>`s) or
    /// too large a tree is an error at `n`.
    fn check_extent(&mut self, n: Node, children: Extent) -> Result<Extent> {
        let extent = Extent {
            depth: children.depth + 1,
            size: children.size.saturating_add(1),
            textured: children.textured,
        };
        let tag = n.tag_name().name();
        if extent.depth > MAX_OBJECT_DEPTH {
            return Err(self.err(
                n,
                format!(
                    "<{tag}> nests objects {} deep through <ref>s; luz supports objects nested at most {MAX_OBJECT_DEPTH} deep",
                    extent.depth
                ),
            ));
        }
        if extent.size > MAX_OBJECT_TREE {
            return Err(self.err(
                n,
                format!(
                    "<{tag}> holds {} objects counting every <ref> use (each is evaluated on its own); luz supports at most {MAX_OBJECT_TREE} objects in one object",
                    extent.size
                ),
            ));
        }
        if let Some(parent) = self.st.building.last_mut() {
            parent.add_child(extent);
        }
        Ok(extent)
    }

    /// The property bag of an object element: its properties and built children.
    pub(crate) fn props(&mut self, n: Node) -> Result<Props> {
        if self.included && n == self.doc.root() {
            self.check_attrs(n, &["type", "id", "name", "version"])?;
        } else {
            self.check_attrs(n, &["type", "id", "name"])?;
        }
        let tag = n.tag_name().name();
        let Some(plugin) = self.attr(n, "type")? else {
            return Err(self.err(n, format!("<{tag}> needs the attribute 'type'")));
        };
        let dir = self.plugin_dir(n)?;
        let mut props = Props::new(tag, &plugin, self.pos(n), &dir);
        if let Some(id) = self.attr(n, "id")? {
            if let Some((prev, _)) = self.st.ids.get(&id) {
                return Err(self.err(n, format!("id '{id}' is already used at {prev}")));
            }
            self.check_unique_id(n, &id)?;
            self.st
                .ids
                .insert(id.clone(), (self.pos(n), tag.to_string()));
            props.id = Some(id);
        }
        for c in xml::elements(n) {
            self.prop_child(c, &mut props)?;
        }
        self.complete_world(n, &mut props)?;
        Ok(props)
    }

    /// One child element of an object element being built into `props`.
    pub(crate) fn prop_child(&mut self, c: Node, props: &mut Props) -> Result<()> {
        let ctag = c.tag_name().name();
        let tag = props.tag.clone();
        if PROPERTY_TAGS.contains(&ctag) {
            let name = self.required(c, "name")?;
            let value = self.property(c, &tag)?;
            props.insert(&name, value, self.pos(c))?;
        } else if ctag == "ref" {
            self.check_attrs(c, &["id", "name"])?;
            let id = self.required(c, "id")?;
            let name = self.attr(c, "name")?;
            let Some((_, rtag, rplugin, v)) = self.st.named.get(&id) else {
                if let Some((at, otag)) = self.st.ids.get(&id) {
                    return Err(self.err(
                        c,
                        format!(
                            "<ref id=\"{id}\">: the <{otag}> with this id at {at} cannot be referenced; only <bsdf>, <texture> and <medium> objects can"
                        ),
                    ));
                }
                return Err(self.err(
                    c,
                    format!(
                        "<ref id=\"{id}\">: no object with this id is defined before this point"
                    ),
                ));
            };
            let obj = Object {
                tag: rtag.clone(),
                plugin: rplugin.clone(),
                pos: self.pos(c),
                value: share(v),
            };
            let extent = self.st.extent.get(&id).copied().unwrap_or_default();
            if extent.textured {
                self.st.textured_uses += 1;
            }
            if let Some(parent) = self.st.building.last_mut() {
                parent.add_child(extent);
            }
            props.insert_object(name.as_deref(), obj)?;
        } else if OBJECT_TAGS.contains(&ctag) {
            let name = self.attr(c, "name")?;
            self.nested_object(c, name, props)?;
        } else if ctag == "include" {
            self.include(c, Target::Object(props))?;
        } else if ctag == "alias" {
            self.alias(c)?;
        } else if ctag == "path" {
            return Err(self.err(c, "<path> can only be a child of the root <scene>"));
        } else {
            return Err(self.err(
                c,
                format!(
                    "unknown element <{ctag}> in <{tag}>; expected a property ({}), an object ({}), <ref>, <include> or <alias>",
                    PROPERTY_TAGS.join(", "),
                    OBJECT_TAGS.join(", ")
                ),
            ));
        }
        Ok(())
    }

    /// An object element `c` nested in the element being built into `props`, as its child
    /// `name`.
    pub(crate) fn nested_object(
        &mut self,
        c: Node,
        name: Option<String>,
        props: &mut Props,
    ) -> Result<()> {
        let ctag = c.tag_name().name();
        if matches!(ctag, "shape" | "sensor" | "integrator") {
            return Err(self.err(c, format!("<{ctag}> cannot be nested in <{}>", props.tag)));
        }
        let obj = self.object(c)?;
        props.insert_object(name.as_deref(), obj)
    }

    pub(crate) fn check_unique_id(&self, n: Node, id: &str) -> Result<()> {
        for other in self.doc.descendants_with_id(id) {
            if other != n && self.doc.precedes(other, n) {
                return Err(self.err(
                    n,
                    format!("id '{id}' is already used at {}", self.pos(other)),
                ));
            }
        }
        Ok(())
    }
}
