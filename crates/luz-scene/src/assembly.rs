//! Scene assembly: the root `<scene>`, its children in order (shapes, shapegroups and their
//! instances, emitters, the sensor and integrator), `<default>`s and the media of the scene.

use crate::xml::{self, Node};
use crate::{Group, LoadedScene, Loader, ShapeMedia};
use luz_core::group::{GroupMember, Placement, ShapeGroup};
use luz_core::medium::{Medium, MediumInterface};
use luz_core::props::{ObjectValue, Props, Result, Value};
use luz_core::scene::{Scene, ShapeDesc};
use luz_render::integrator::Integrator;
use luz_render::sensor::SensorDesc;
use std::sync::Arc;

/// Where the children of an included file go.
pub(crate) enum Target<'p> {
    /// Into the scene (an `<include>` among the scene's children).
    Scene(&'p mut Parts),
    /// Into the element being built (an `<include>` nested in an object).
    Object(&'p mut Props),
}

/// The scene's top-level objects, as the elements are read.
#[derive(Default)]
pub(crate) struct Parts {
    shapes: Vec<ShapeDesc>,
    shape_media: Vec<ShapeMedia>,
    /// Whether anything on each shape reads a hit's uv (see [`Loader::shape`]).
    shape_reads_uv: Vec<bool>,
    /// The `instance`s of shapegroups.
    placed: Vec<Placement>,
    emitters: Vec<Box<dyn luz_core::emitter::Emitter>>,
    sensor: Option<SensorDesc>,
    integrator: Option<Box<dyn Integrator>>,
    camera_medium: Option<Arc<dyn Medium>>,
}

/// Hands the media to the scene: each distinct medium (shared `<ref>`s are one) gets an index.
pub(crate) fn set_media(
    scene: &mut Scene,
    shape_media: &[ShapeMedia],
    camera: Option<Arc<dyn Medium>>,
) {
    let mut media: Vec<Arc<dyn Medium>> = Vec::new();
    let mut index = |m: &Option<Arc<dyn Medium>>| -> Option<u32> {
        let m = m.as_ref()?;
        let k = match media.iter().position(|o| Arc::ptr_eq(o, m)) {
            Some(k) => k,
            None => {
                media.push(m.clone());
                media.len() - 1
            }
        };
        Some(k as u32)
    };
    let interfaces: Vec<MediumInterface> = shape_media
        .iter()
        .map(|[i, e]| MediumInterface {
            interior: index(i),
            exterior: index(e),
        })
        .collect();
    let camera = index(&camera);
    scene.set_media(media, interfaces, camera);
}

impl Loader<'_, '_> {
    pub(crate) fn load(&mut self) -> Result<LoadedScene> {
        let root = self.doc.root();
        if root.tag_name().name() != "scene" {
            return Err(self.err(
                root,
                format!(
                    "the root element must be <scene>, found <{}>",
                    root.tag_name().name()
                ),
            ));
        }
        self.check_attrs(root, &["version"])?;
        self.check_version(root)?;
        self.read_defaults(root, true)?;
        self.plugin_paths(root)?;
        let mut parts = Parts::default();
        self.scene_children(root, &mut parts)?;
        if let Some(k) = self.st.used_defines.iter().position(|u| !u) {
            return Err(self.err(
                root,
                format!(
                    "-D {}={}: the scene has no parameter '${}'",
                    self.st.defines[k].0, self.st.defines[k].1, self.st.defines[k].0
                ),
            ));
        }
        let Some(sensor) = parts.sensor else {
            return Err(self.err(root, "the scene has no <sensor>"));
        };
        let integrator = match parts.integrator {
            Some(i) => i,
            None => luz_render::integrators::create(&mut Props::new(
                "integrator",
                "path",
                self.pos(root),
                &self.st.main_dir,
            ))?,
        };
        let t_build = std::time::Instant::now();
        let mut scene = Scene::with_groups(parts.shapes, parts.placed, parts.emitters);
        for (i, &r) in parts.shape_reads_uv.iter().enumerate() {
            scene.set_reads_uv(i, r);
        }
        let build_secs = t_build.elapsed().as_secs_f64();
        let any_media = parts.shape_media.iter().flatten().any(Option::is_some);
        if parts.camera_medium.is_some() || any_media {
            set_media(&mut scene, &parts.shape_media, parts.camera_medium);
        }
        Ok(LoadedScene {
            scene,
            sensor,
            integrator,
            warnings: std::mem::take(&mut self.st.warnings),
            input_files: std::mem::take(&mut self.st.input_files),
            world_shift: None,
            build_secs,
        })
    }

    /// The root's `version`: Mitsuba 3 (any 3.x).
    pub(crate) fn check_version(&mut self, root: Node) -> Result<()> {
        let version = self.required(root, "version")?;
        if version.split('.').next().is_none_or(|m| m != "3") {
            return Err(self.err(root, format!("scene version '{version}' is not supported; luz reads Mitsuba 3 scenes (version=\"3.0.0\")")));
        }
        Ok(())
    }

    /// The `<default>`s among the children of `root`, wherever they are. In the scene file a
    /// name given twice is an error; an included file's defaults only add names not defined
    /// yet (Mitsuba's rule: the first definition, or `-D`, wins).
    pub(crate) fn read_defaults(&mut self, root: Node, main: bool) -> Result<()> {
        for c in xml::elements(root) {
            if c.tag_name().name() == "default" {
                self.check_attrs(c, &["name", "value"])?;
                let name = self.required(c, "name")?;
                let value = self.required(c, "value")?;
                if !main {
                    self.st.defaults.entry(name).or_insert(value);
                } else if self.st.defaults.insert(name.clone(), value).is_some() {
                    return Err(self.err(c, format!("<default name=\"{name}\"> is given twice")));
                }
            }
        }
        Ok(())
    }

    pub(crate) fn scene_children(&mut self, root: Node, parts: &mut Parts) -> Result<()> {
        for c in xml::elements(root) {
            self.scene_child(c, parts)?;
        }
        Ok(())
    }

    /// One child of `<scene>` (or the root element of a file included there).
    pub(crate) fn scene_child(&mut self, c: Node, parts: &mut Parts) -> Result<()> {
        let tag = c.tag_name().name();
        match tag {
            "default" => {}
            "shape" => match self.attr(c, "type")?.as_deref() {
                Some("shapegroup") => self.shapegroup(c)?,
                Some("instance") => {
                    let placement = self.instance(c)?;
                    parts.placed.push(placement);
                }
                _ => {
                    let (sd, media, reads_uv) = self.shape(c)?;
                    parts.shapes.push(sd);
                    parts.shape_media.push(media);
                    parts.shape_reads_uv.push(reads_uv);
                }
            },
            "sensor" => {
                if parts.sensor.is_some() {
                    return Err(self.err(c, "only one <sensor> is supported"));
                }
                let mut props = self.props(c)?;
                parts.camera_medium = luz_render::sensor::take_medium(&mut props)?;
                let s = luz_render::sensors::create(&mut props)?;
                self.finish(props)?;
                parts.sensor = Some(s);
            }
            "integrator" => {
                if parts.integrator.is_some() {
                    return Err(self.err(c, "only one <integrator> is allowed"));
                }
                let mut props = self.props(c)?;
                let i = luz_render::integrators::create(&mut props)?;
                self.finish(props)?;
                parts.integrator = Some(i);
            }
            "emitter" => {
                let obj = self.object(c)?;
                match obj.value {
                    ObjectValue::Emitter(e) => {
                        if e.flags().contains(luz_core::emitter::EmitterFlags::SURFACE) {
                            return Err(self.err(c, "an area emitter must be nested in a <shape>"));
                        }
                        parts.emitters.push(e)
                    }
                    _ => unreachable!("emitter tags build emitters"),
                }
            }
            "bsdf" | "texture" | "medium" | "phase" => {
                let obj = self.object(c)?;
                if c.attribute("id").is_none() {
                    self.st.warnings.push(format!(
                        "{}: <{tag}> at the top level without an id is never used",
                        self.pos(c)
                    ));
                }
                drop(obj);
            }
            "include" => self.include(c, Target::Scene(parts))?,
            "alias" => self.alias(c)?,
            "path" => {
                if c.parent_element() != Some(self.doc.root()) {
                    return Err(self.err(c, "<path> can only be a child of the root <scene>"));
                }
                let resolver = self.st.resolver.clone();
                let dir = self.path_folder(c, &resolver)?;
                self.st.resolver.insert(0, dir);
            }
            _ => {
                return Err(self.err(
                    c,
                    format!(
                        "unexpected <{tag}> in <scene>; expected one of: default, integrator, sensor, shape, bsdf, emitter, texture, medium, include, alias, path"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// `<shape type="shapegroup" id="…">`: shapes (with their BSDFs) that render only through
    /// `instance`s. As in Mitsuba 3, its children are `<shape>`s only, without emitters and not
    /// shapegroups themselves.
    pub(crate) fn shapegroup(&mut self, n: Node) -> Result<()> {
        self.check_attrs(n, &["type", "id", "name"])?;
        let id = self.register_id(n)?;
        let mut members = Vec::new();
        for c in xml::elements(n) {
            let ctag = c.tag_name().name();
            if ctag != "shape" {
                return Err(self.err(
                    c,
                    format!("a shapegroup holds only <shape> elements, found <{ctag}>"),
                ));
            }
            let plugin = self.attr(c, "type")?.unwrap_or_default();
            if plugin == "shapegroup" || plugin == "instance" {
                return Err(self.err(
                    c,
                    format!("a <shape type=\"{plugin}\"> cannot be nested in a shapegroup"),
                ));
            }
            // A placed group's members are read through their own `surface`, uv included.
            let (sd, media, _) = self.shape(c)?;
            if sd.emitter.is_some() {
                return Err(self.err(
                    c,
                    "emitters in a shapegroup are not supported (Mitsuba 3 does not instance emitters)",
                ));
            }
            if media.iter().any(Option::is_some) {
                return Err(self.err(c, "media on the shapes of a shapegroup are not supported"));
            }
            members.push(GroupMember {
                shape: sd.shape,
                bsdf: sd.bsdf,
            });
        }
        match id {
            Some(id) => {
                let group = Arc::new(ShapeGroup::new(members));
                self.st.groups.insert(id, Group { group });
            }
            None => self.st.warnings.push(format!(
                "{}: a shapegroup without an id is never used",
                self.pos(n)
            )),
        }
        Ok(())
    }

    /// `<shape type="instance">` with a `<ref>` to one shapegroup and an optional `to_world`:
    /// the group placed by `to_world`. Every instance shares the group's shapes and BVH (the
    /// scene's BVH holds one box per instance: a two-level BVH), so 10⁴ instances of a large
    /// group cost 10⁴ transforms, not 10⁴ copies.
    pub(crate) fn instance(&mut self, n: Node) -> Result<Placement> {
        self.check_attrs(n, &["type", "id", "name"])?;
        self.register_id(n)?;
        let mut group: Option<(String, Node)> = None;
        let mut to_world = glam::Mat4::IDENTITY;
        for c in xml::elements(n) {
            match c.tag_name().name() {
                "ref" => {
                    self.check_attrs(c, &["id", "name"])?;
                    let id = self.required(c, "id")?;
                    if group.is_some() {
                        return Err(self.err(c, "an instance refers to exactly one shapegroup"));
                    }
                    group = Some((id, c));
                }
                "transform" if c.attribute("name") == Some("to_world") => {
                    let Value::Transform(m) = self.property(c, "shape")? else {
                        unreachable!("<transform> gives a transform")
                    };
                    to_world = m;
                }
                other => {
                    return Err(self.err(
                        c,
                        format!(
                            "<{other}> in an instance: it takes only a <ref> to a shapegroup and <transform name=\"to_world\"> (its shapes keep their shapegroup's BSDFs)"
                        ),
                    ));
                }
            }
        }
        let Some((id, r)) = group else {
            return Err(self.err(n, "an instance needs a <ref id=\"…\"/> to a shapegroup"));
        };
        let Some(g) = self.st.groups.get(&id) else {
            let msg = match self.st.ids.get(&id) {
                Some((at, tag)) => {
                    format!("<ref id=\"{id}\">: the <{tag}> at {at} is not a shapegroup")
                }
                None => format!(
                    "<ref id=\"{id}\">: no shapegroup with this id is defined before this point"
                ),
            };
            return Err(self.err(r, msg));
        };
        let placement = Placement::new(g.group.clone(), to_world).ok_or_else(|| {
            self.err(
                n,
                "the instance's to_world cannot be inverted (a zero or non-finite scale); an instance needs an invertible transform",
            )
        })?;
        crate::recentre::check_bounds(placement.world_bounds(), "instance")
            .map_err(|m| self.err(n, m))?;
        Ok(placement)
    }
}
