//! The Mitsuba 3 XML scene loader.
//!
//! The loader knows the file format — elements, property tags, transforms, `<default>` and `$`
//! substitution, references — but no plugin's parameters: each element becomes a
//! [`Props`] handed to its plugin's registry, and whatever the plugin did not read is reported at
//! its file:line:col. See `docs` in README for the supported subset.

mod xml;

use glam::DMat4;
use luz_core::medium::{Medium, MediumInterface};
use luz_core::props::{Error, Object, ObjectValue, Props, Result, SrcPos, Value};
use luz_core::scene::{Scene, ShapeDesc};
use luz_render::integrator::Integrator;
use luz_render::sensor::SensorDesc;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use xml::{Doc, Node};

/// Everything a render needs.
pub struct LoadedScene {
    pub scene: Scene,
    pub sensor: SensorDesc,
    pub integrator: Box<dyn Integrator>,
    /// Non-fatal findings (e.g. a reflectance above 1), with their positions.
    pub warnings: Vec<String>,
}

/// Loads a scene file; `defines` override its `<default>`s (the `-D name=value` of the CLI).
pub fn load_file(path: &Path, defines: &[(String, String)]) -> Result<LoadedScene> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::new(format!("cannot read scene file '{}': {e}", path.display())))?;
    let base = path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    load_str(&text, &path.display().to_string(), &base, defines)
}

/// Loads a scene from a string; `file` names it in messages, `base_dir` resolves file names.
pub fn load_str(
    text: &str,
    file: &str,
    base_dir: &Path,
    defines: &[(String, String)],
) -> Result<LoadedScene> {
    let doc = Doc::parse(text, file)?;
    let mut loader = Loader {
        doc: &doc,
        base_dir: base_dir.to_path_buf(),
        defaults: HashMap::new(),
        used_defines: vec![false; defines.len()],
        defines,
        named: HashMap::new(),
        warnings: Vec::new(),
    };
    loader.load()
}

/// Builds one `<bsdf>` element given as text (nested BSDFs and `<ref>`s to ids inside it
/// included); errors carry `<bsdf>:line:col`. For tests and `luz bsdf`.
pub fn load_bsdf_str(xml: &str) -> Result<Arc<dyn luz_core::bsdf::Bsdf>> {
    let doc = Doc::parse(xml, "<bsdf>")?;
    bsdf_of(&doc, doc.root(), Path::new("."), &[])
}

/// Builds the `<bsdf id="id">` of a scene file (top-level or nested); the file's `<default>`s,
/// `defines` and the top-level BSDFs and textures before it (for `<ref>`) apply as in
/// [`load_file`].
pub fn load_bsdf_file(
    path: &Path,
    id: &str,
    defines: &[(String, String)],
) -> Result<Arc<dyn luz_core::bsdf::Bsdf>> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::new(format!("cannot read scene file '{}': {e}", path.display())))?;
    let doc = Doc::parse(&text, &path.display().to_string())?;
    let Some(n) = doc.descendants_with_id(id).next() else {
        return Err(Error::at(
            &doc.pos(doc.root()),
            format!("no element with id '{id}' in this file"),
        ));
    };
    let base = path.parent().unwrap_or(Path::new("."));
    bsdf_of(&doc, n, base, defines)
}

fn bsdf_of(
    doc: &Doc,
    n: Node,
    base_dir: &Path,
    defines: &[(String, String)],
) -> Result<Arc<dyn luz_core::bsdf::Bsdf>> {
    let mut loader = Loader {
        doc,
        base_dir: base_dir.to_path_buf(),
        defaults: HashMap::new(),
        used_defines: vec![false; defines.len()],
        defines,
        named: HashMap::new(),
        warnings: Vec::new(),
    };
    if n.tag_name().name() != "bsdf" {
        return Err(loader.err(
            n,
            format!("expected a <bsdf> element, found <{}>", n.tag_name().name()),
        ));
    }
    let root = doc.root();
    if root != n {
        for c in xml::elements(root).filter(|c| c.tag_name().name() == "default") {
            let name = loader.required(c, "name")?;
            let value = loader.required(c, "value")?;
            loader.defaults.insert(name, value);
        }
        for c in xml::elements(root).filter(|c| matches!(c.tag_name().name(), "bsdf" | "texture")) {
            if doc.precedes(c, n) && !n.ancestors().any(|a| a == c) {
                drop(loader.object(c)?);
            }
        }
    }
    match loader.object(n)?.value {
        ObjectValue::Bsdf(b) => Ok(b),
        _ => unreachable!("<bsdf> elements build BSDFs"),
    }
}

const OBJECT_TAGS: &[&str] = &[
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
const PROPERTY_TAGS: &[&str] = &[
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

struct Loader<'a> {
    doc: &'a Doc<'a>,
    base_dir: PathBuf,
    defaults: HashMap<String, String>,
    defines: &'a [(String, String)],
    used_defines: Vec<bool>,
    /// Objects with an `id`, for `<ref>`: (tag, object) with shareable values only.
    named: HashMap<String, (SrcPos, String, String, ObjectValue)>,
    warnings: Vec<String>,
}

impl<'a> Loader<'a> {
    fn pos(&self, n: Node) -> SrcPos {
        self.doc.pos(n)
    }

    fn err(&self, n: Node, msg: impl Into<String>) -> Error {
        Error::at(&self.pos(n), msg)
    }

    /// An attribute with `$name` substitution applied.
    fn attr(&mut self, n: Node, name: &str) -> Result<Option<String>> {
        let Some(raw) = n.attribute(name) else {
            return Ok(None);
        };
        self.substitute(n, raw).map(Some)
    }

    fn required(&mut self, n: Node, name: &str) -> Result<String> {
        match self.attr(n, name)? {
            Some(v) => Ok(v),
            None => Err(self.err(
                n,
                format!("<{}> needs the attribute '{name}'", n.tag_name().name()),
            )),
        }
    }

    fn substitute(&mut self, n: Node, raw: &str) -> Result<String> {
        if !raw.contains('$') {
            return Ok(raw.to_string());
        }
        let mut out = String::with_capacity(raw.len());
        let mut rest = raw;
        while let Some(i) = rest.find('$') {
            out.push_str(&rest[..i]);
            let after = &rest[i + 1..];
            let len = after
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .unwrap_or(after.len());
            let name = &after[..len];
            if name.is_empty() {
                return Err(self.err(
                    n,
                    format!("'$' not followed by a parameter name in '{raw}'"),
                ));
            }
            let value = if let Some(k) = self.defines.iter().rposition(|(k, _)| k == name) {
                // The last -D of a name wins; the earlier ones are used up too.
                for (used, (d, _)) in self.used_defines.iter_mut().zip(self.defines) {
                    *used |= d == name;
                }
                self.defines[k].1.clone()
            } else if let Some(v) = self.defaults.get(name) {
                v.clone()
            } else {
                return Err(self.err(
                    n,
                    format!("'${name}' is not defined: add <default name=\"{name}\" value=\"…\"/> or pass -D {name}=…"),
                ));
            };
            out.push_str(&value);
            rest = &after[len..];
        }
        out.push_str(rest);
        Ok(out)
    }

    /// Rejects attributes other than `allowed`.
    fn check_attrs(&self, n: Node, allowed: &[&str]) -> Result<()> {
        for a in n.attributes() {
            if !allowed.contains(&a.name()) {
                return Err(self.err(
                    n,
                    format!(
                        "<{}> does not take the attribute '{}'; it takes: {}",
                        n.tag_name().name(),
                        a.name(),
                        allowed.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    fn load(&mut self) -> Result<LoadedScene> {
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
        let version = self.required(root, "version")?;
        if version.split('.').next().is_none_or(|m| m != "3") {
            return Err(self.err(root, format!("scene version '{version}' is not supported; luz reads Mitsuba 3 scenes (version=\"3.0.0\")")));
        }
        // Defaults first, wherever they are among the scene's children.
        for c in xml::elements(root) {
            if c.tag_name().name() == "default" {
                self.check_attrs(c, &["name", "value"])?;
                let name = self.required(c, "name")?;
                let value = self.required(c, "value")?;
                if self.defaults.insert(name.clone(), value).is_some() {
                    return Err(self.err(c, format!("<default name=\"{name}\"> is given twice")));
                }
            }
        }

        let mut shapes = Vec::new();
        let mut emitters = Vec::new();
        let mut sensor: Option<SensorDesc> = None;
        let mut integrator: Option<Box<dyn Integrator>> = None;
        let mut shape_media: Vec<ShapeMedia> = Vec::new();
        let mut camera_medium: Option<Arc<dyn Medium>> = None;
        for c in xml::elements(root) {
            let tag = c.tag_name().name();
            match tag {
                "default" => {}
                "shape" => {
                    let (sd, media) = self.shape(c)?;
                    shapes.push(sd);
                    shape_media.push(media);
                }
                "sensor" => {
                    if sensor.is_some() {
                        return Err(self.err(c, "only one <sensor> is supported"));
                    }
                    let mut props = self.props(c)?;
                    camera_medium = luz_render::sensor::take_medium(&mut props)?;
                    let s = luz_render::sensors::create(&mut props)?;
                    self.finish(props)?;
                    sensor = Some(s);
                }
                "integrator" => {
                    if integrator.is_some() {
                        return Err(self.err(c, "only one <integrator> is allowed"));
                    }
                    let mut props = self.props(c)?;
                    let i = luz_render::integrators::create(&mut props)?;
                    self.finish(props)?;
                    integrator = Some(i);
                }
                "emitter" => {
                    let obj = self.object(c)?;
                    match obj.value {
                        ObjectValue::Emitter(e) => {
                            if e.flags().contains(luz_core::emitter::EmitterFlags::SURFACE) {
                                return Err(
                                    self.err(c, "an area emitter must be nested in a <shape>")
                                );
                            }
                            emitters.push(e)
                        }
                        _ => unreachable!("emitter tags build emitters"),
                    }
                }
                "bsdf" | "texture" | "medium" | "phase" => {
                    let obj = self.object(c)?;
                    if c.attribute("id").is_none() {
                        self.warnings.push(format!(
                            "{}: <{tag}> at the top level without an id is never used",
                            self.pos(c)
                        ));
                    }
                    drop(obj);
                }
                "include" | "alias" | "path" => {
                    return Err(self.err(c, format!("<{tag}> is not supported")));
                }
                _ => {
                    return Err(self.err(
                        c,
                        format!(
                            "unexpected <{tag}> in <scene>; expected one of: default, integrator, sensor, shape, bsdf, emitter, texture"
                        ),
                    ));
                }
            }
        }
        if let Some(k) = self.used_defines.iter().position(|u| !u) {
            return Err(self.err(
                root,
                format!(
                    "-D {}={}: the scene has no parameter '${}'",
                    self.defines[k].0, self.defines[k].1, self.defines[k].0
                ),
            ));
        }
        let Some(sensor) = sensor else {
            return Err(self.err(root, "the scene has no <sensor>"));
        };
        let integrator = match integrator {
            Some(i) => i,
            None => luz_render::integrators::create(&mut Props::new(
                "integrator",
                "path",
                self.pos(root),
                &self.base_dir,
            ))?,
        };
        let mut scene = Scene::new(shapes, emitters);
        if camera_medium.is_some() || shape_media.iter().flatten().any(Option::is_some) {
            set_media(&mut scene, &shape_media, camera_medium);
        }
        Ok(LoadedScene {
            scene,
            sensor,
            integrator,
            warnings: std::mem::take(&mut self.warnings),
        })
    }

    fn finish(&mut self, mut props: Props) -> Result<()> {
        self.warnings.extend(props.take_warnings());
        props.finish()
    }

    /// A `<shape>`: its BSDF and emitter are taken here, the rest goes to the shape plugin.
    fn shape(&mut self, n: Node) -> Result<(ShapeDesc, ShapeMedia)> {
        let mut props = self.props(n)?;
        let mut bsdfs = props.bsdfs();
        if bsdfs.len() > 1 {
            return Err(Error::at(&bsdfs[1].1, "a <shape> takes at most one <bsdf>"));
        }
        let emitter = props.take_emitter()?;
        let bsdf = match bsdfs.pop() {
            Some((_, _, b)) => b,
            // Mitsuba's defaults: a diffuse BSDF of reflectance 0.5, black (0) on an emitter.
            None => {
                let mut p = Props::new("bsdf", "diffuse", self.pos(n), &self.base_dir);
                if emitter.is_some() {
                    p.insert("reflectance", Value::Float(0.0), self.pos(n))?;
                }
                luz_bsdfs::create(&mut p)?
            }
        };
        let media = shape_media(&mut props)?;
        let shape = luz_shapes::create(&mut props)?;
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
        ))
    }

    /// Builds a nested or top-level object element other than shapes, sensors and integrators.
    fn object(&mut self, n: Node) -> Result<Object> {
        let tag = n.tag_name().name().to_string();
        let mut props = self.props(n)?;
        let value = match tag.as_str() {
            "bsdf" => ObjectValue::Bsdf(luz_bsdfs::create(&mut props)?),
            "emitter" => ObjectValue::Emitter(luz_emitters::create(&mut props)?),
            "film" => ObjectValue::Other(Box::new(luz_render::films::create(&mut props)?)),
            "rfilter" => ObjectValue::Other(Box::new(luz_render::rfilters::create(&mut props)?)),
            "sampler" => ObjectValue::Other(Box::new(luz_render::samplers::create(&mut props)?)),
            "texture" => ObjectValue::Texture(luz_textures::create(&mut props)?),
            "medium" => ObjectValue::Other(Box::new(luz_media::media::create(&mut props)?)),
            "phase" => ObjectValue::Other(Box::new(luz_media::phases::create(&mut props)?)),
            _ => return Err(self.err(n, format!("<{tag}> cannot be nested here"))),
        };
        let plugin = props.plugin.clone();
        let id = props.id.clone();
        self.finish(props)?;
        if let Some(id) = id {
            let shareable = match &value {
                ObjectValue::Bsdf(b) => Some(ObjectValue::Bsdf(b.clone())),
                ObjectValue::Texture(t) => Some(ObjectValue::Texture(t.clone())),
                ObjectValue::Other(o) => o
                    .downcast_ref::<Arc<dyn Medium>>()
                    .map(|m| ObjectValue::Other(Box::new(m.clone()))),
                _ => None,
            };
            if let Some(v) = shareable {
                self.named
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

    /// The property bag of an object element: its properties and built children.
    fn props(&mut self, n: Node) -> Result<Props> {
        self.check_attrs(n, &["type", "id", "name"])?;
        let tag = n.tag_name().name();
        let Some(plugin) = self.attr(n, "type")? else {
            return Err(self.err(n, format!("<{tag}> needs the attribute 'type'")));
        };
        let mut props = Props::new(tag, &plugin, self.pos(n), &self.base_dir);
        if let Some(id) = self.attr(n, "id")? {
            if let Some((prev, ..)) = self.named.get(&id) {
                return Err(self.err(n, format!("id '{id}' is already used at {prev}")));
            }
            self.check_unique_id(n, &id)?;
            props.id = Some(id);
        }
        for c in xml::elements(n) {
            let ctag = c.tag_name().name();
            if PROPERTY_TAGS.contains(&ctag) {
                let name = self.required(c, "name")?;
                let value = self.property(c)?;
                props.insert(&name, value, self.pos(c))?;
            } else if ctag == "ref" {
                self.check_attrs(c, &["id", "name"])?;
                let id = self.required(c, "id")?;
                let name = self.attr(c, "name")?;
                let Some((_, rtag, rplugin, v)) = self.named.get(&id) else {
                    if let Some(other) = self
                        .doc
                        .descendants_with_id(&id)
                        .find(|o| o.tag_name().name() != "ref" && self.doc.precedes(*o, c))
                    {
                        return Err(self.err(
                            c,
                            format!(
                                "<ref id=\"{id}\">: the <{}> with this id at {} cannot be referenced; only <bsdf> objects can",
                                other.tag_name().name(),
                                self.pos(other)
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
                let value = match v {
                    ObjectValue::Bsdf(b) => ObjectValue::Bsdf(b.clone()),
                    ObjectValue::Texture(t) => ObjectValue::Texture(t.clone()),
                    ObjectValue::Other(o) => ObjectValue::Other(Box::new(
                        o.downcast_ref::<Arc<dyn Medium>>()
                            .expect("media are the only other objects named")
                            .clone(),
                    )),
                    _ => unreachable!("only shareable objects are named"),
                };
                let obj = Object {
                    tag: rtag.clone(),
                    plugin: rplugin.clone(),
                    pos: self.pos(c),
                    value,
                };
                props.insert_object(name.as_deref(), obj)?;
            } else if OBJECT_TAGS.contains(&ctag) {
                if matches!(ctag, "shape" | "sensor" | "integrator") {
                    return Err(self.err(c, format!("<{ctag}> cannot be nested in <{tag}>")));
                }
                let name = self.attr(c, "name")?;
                let obj = self.object(c)?;
                props.insert_object(name.as_deref(), obj)?;
            } else {
                return Err(self.err(
                    c,
                    format!(
                        "unknown element <{ctag}> in <{tag}>; expected a property ({}), an object ({}) or <ref>",
                        PROPERTY_TAGS.join(", "),
                        OBJECT_TAGS.join(", ")
                    ),
                ));
            }
        }
        Ok(props)
    }

    fn check_unique_id(&self, n: Node, id: &str) -> Result<()> {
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

    fn numbers(&self, n: Node, s: &str, what: &str) -> Result<Vec<f64>> {
        s.split(|c: char| c == ',' || c.is_whitespace())
            .filter(|t| !t.is_empty())
            .map(|t| {
                t.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| self.err(n, format!("{what}: '{t}' is not a finite number")))
            })
            .collect()
    }

    fn number(&mut self, n: Node, attr: &str) -> Result<f64> {
        let s = self.required(n, attr)?;
        let what = describe(n, attr, &s);
        let v = self.numbers(n, &s, &what)?;
        if v.len() != 1 {
            return Err(self.err(n, format!("{what}: expected one number")));
        }
        Ok(v[0])
    }

    /// x/y/z attributes (each defaulting to `default`) or a `value="x, y, z"`.
    fn xyz(&mut self, n: Node, default: f64, allow_scalar: bool) -> Result<[f64; 3]> {
        if let Some(v) = self.attr(n, "value")? {
            if ["x", "y", "z"].iter().any(|a| n.attribute(*a).is_some()) {
                return Err(self.err(n, "give either 'value' or x/y/z, not both"));
            }
            let what = describe(n, "value", &v);
            let v = self.numbers(n, &v, &what)?;
            return match v.len() {
                3 => Ok([v[0], v[1], v[2]]),
                1 if allow_scalar => Ok([v[0]; 3]),
                k => Err(self.err(n, format!("{what}: expected 3 numbers, found {k}"))),
            };
        }
        let mut out = [default; 3];
        for (i, a) in ["x", "y", "z"].iter().enumerate() {
            if n.attribute(*a).is_some() {
                out[i] = self.number(n, a)?;
            }
        }
        Ok(out)
    }

    fn property(&mut self, n: Node) -> Result<Value> {
        let tag = n.tag_name().name();
        let what = |s: &str| {
            format!(
                "<{tag} name=\"{}\" value=\"{s}\">",
                n.attribute("name").unwrap_or("")
            )
        };
        match tag {
            "float" => {
                self.check_attrs(n, &["name", "value"])?;
                Ok(Value::Float(self.number(n, "value")?))
            }
            "integer" => {
                self.check_attrs(n, &["name", "value"])?;
                let s = self.required(n, "value")?;
                s.trim()
                    .parse::<i64>()
                    .map(Value::Int)
                    .map_err(|_| self.err(n, format!("{}: '{s}' is not an integer", what(&s))))
            }
            "boolean" => {
                self.check_attrs(n, &["name", "value"])?;
                let s = self.required(n, "value")?;
                match s.trim().to_ascii_lowercase().as_str() {
                    "true" => Ok(Value::Bool(true)),
                    "false" => Ok(Value::Bool(false)),
                    _ => Err(self.err(n, format!("{}: expected true or false", what(&s)))),
                }
            }
            "string" => {
                self.check_attrs(n, &["name", "value"])?;
                Ok(Value::Str(self.required(n, "value")?))
            }
            "rgb" => {
                self.check_attrs(n, &["name", "value"])?;
                let s = self.required(n, "value")?;
                let v = self.numbers(n, &s, &what(&s))?;
                match v.len() {
                    1 => Ok(Value::Rgb(glam::Vec3::splat(v[0] as f32))),
                    3 => Ok(Value::Rgb(glam::Vec3::new(
                        v[0] as f32,
                        v[1] as f32,
                        v[2] as f32,
                    ))),
                    k => Err(self.err(
                        n,
                        format!("{}: expected 1 or 3 numbers, found {k}", what(&s)),
                    )),
                }
            }
            "spectrum" => {
                self.check_attrs(n, &["name", "value"])?;
                let s = self.required(n, "value")?;
                if s.contains(':') {
                    return Err(self.err(n, format!("{}: wavelength:value spectra are not supported in RGB mode; give a single value or use <rgb>", what(&s))));
                }
                let v = self.numbers(n, &s, &what(&s))?;
                match v.len() {
                    1 => Ok(Value::Rgb(glam::Vec3::splat(v[0] as f32))),
                    k => Err(self.err(
                        n,
                        format!("{}: expected a single value, found {k}", what(&s)),
                    )),
                }
            }
            "point" | "vector" => {
                self.check_attrs(n, &["name", "value", "x", "y", "z"])?;
                let [x, y, z] = self.xyz(n, 0.0, false)?;
                let v = glam::Vec3::new(x as f32, y as f32, z as f32);
                Ok(if tag == "point" {
                    Value::Point(v)
                } else {
                    Value::Vector(v)
                })
            }
            "transform" => {
                self.check_attrs(n, &["name"])?;
                let m = self.transform(n)?;
                let m = m.as_mat4();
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
            _ => unreachable!("property tags are listed"),
        }
    }

    /// Children of `<transform>` in order, each left-multiplied (Mitsuba's convention), in
    /// double precision as Mitsuba's parser.
    fn transform(&mut self, n: Node) -> Result<DMat4> {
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

/// `<float name="radius" value="…">` or `<translate x="…">`: an attribute for messages.
fn describe(n: Node, attr: &str, value: &str) -> String {
    let tag = n.tag_name().name();
    match n.attribute("name") {
        Some(name) => format!("<{tag} name=\"{name}\" {attr}=\"{value}\">"),
        None => format!("<{tag} {attr}=\"{value}\">"),
    }
}

#[allow(dead_code)]
/// A shape's interior and exterior media, in that order.
type ShapeMedia = [Option<Arc<dyn Medium>>; 2];

/// A shape's `interior` and `exterior` media (nested `<medium name="interior" …>` or
/// `<ref name="interior" id="…"/>`), taken before the shape plugin reads the rest.
fn shape_media(props: &mut Props) -> Result<ShapeMedia> {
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

/// Hands the media to the scene: each distinct medium (shared `<ref>`s are one) gets an index.
fn set_media(scene: &mut Scene, shape_media: &[ShapeMedia], camera: Option<Arc<dyn Medium>>) {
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

fn _assert_send(_: Arc<LoadedScene>) {}
