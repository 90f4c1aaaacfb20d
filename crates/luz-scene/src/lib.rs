//! The Mitsuba 3 XML scene loader.
//!
//! The loader knows the file format — elements, property tags, transforms, `<default>` and `$`
//! substitution, references — but no plugin's parameters: each element becomes a
//! [`Props`] handed to its plugin's registry, and whatever the plugin did not read is reported at
//! its file:line:col. See `docs` in README for the supported subset.
//!
//! Scene-format elements, with Mitsuba 3.9.1's semantics:
//! - `<include filename="…" [name="…"]/>`, anywhere: the file is looked up relative to the
//!   including file first, then through Mitsuba's resolver (`<path>` folders, the scene's
//!   directory). Its root carries a `version`; a `<scene>` root's children join the element
//!   holding the include, any other object root becomes one child (named by `name`). Its
//!   `<default>`s only add names not defined yet. Errors inside it are at its own positions,
//!   followed by the position of the `<include>`; an include cycle is an error.
//! - `<alias id="a" as="b"/>`, anywhere: `b` is another id of the object `a` defined before.
//! - `<path value="…"/>`, a child of a root `<scene>` only: a folder (relative to the file, else
//!   found through the resolver) searched first for later includes and spectrum files; the
//!   scene file's `<path>`s also serve every plugin file name (Mitsuba builds plugins after
//!   parsing), those of included files do not.
//! - `<spectrum name value|filename>`: converted to RGB as Mitsuba's `*_rgb` variants do
//!   ([`spectrum`]).

pub mod spectrum;
mod xml;

use glam::DMat4;
use luz_core::group::{GroupMember, Placement, ShapeGroup};
use luz_core::medium::{Medium, MediumInterface};
use luz_core::props::{Error, Object, ObjectValue, Props, Result, SrcPos, Value};
use luz_core::scene::{Scene, ShapeDesc};
use luz_render::integrator::Integrator;
use luz_render::sensor::SensorDesc;
use spectrum::{SpectrumKind, pairs_to_rgb, uniform_to_rgb};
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

impl LoadedScene {
    /// The settings of a render of this scene (what `luz render` and `luz.render` do with their
    /// `--spp`, `--seed` and `--time`): `spp` and `seed` override the scene's `<sampler>`;
    /// without `spp`, a `time` budget renders until the budget ends (unbounded spp), otherwise
    /// the sampler's `sample_count`. Errors for 0 spp and for a budget that is not a positive,
    /// finite duration.
    pub fn render_settings<'a>(
        &'a self,
        spp: Option<u32>,
        seed: Option<u64>,
        time: Option<std::time::Duration>,
    ) -> std::result::Result<luz_render::renderer::Settings<'a>, String> {
        let sampler = &self.sensor.sampler;
        let spp = spp.unwrap_or(if time.is_some() {
            u32::MAX
        } else {
            sampler.sample_count
        });
        if spp == 0 {
            return Err("spp must be at least 1".into());
        }
        if time.is_some_and(|t| t.is_zero()) {
            return Err("time must be positive".into());
        }
        Ok(luz_render::renderer::Settings {
            samples: if spp == u32::MAX {
                luz_render::samples::Samples::unbounded()
            } else {
                luz_render::samples::Samples::first(spp)
            },
            seed: seed.unwrap_or(sampler.seed),
            sampler,
            time_limit: time,
            cancel: None,
            progress: None,
        })
    }

    /// Renders the scene's sensor with `settings` (see [`luz_render::renderer::render`]).
    pub fn render(
        &self,
        settings: &luz_render::renderer::Settings,
    ) -> luz_render::renderer::Output {
        luz_render::renderer::render(
            &self.scene,
            &*self.sensor.camera,
            &*self.integrator,
            &self.sensor.film,
            settings,
        )
    }
}

/// Loads a scene file; `defines` override its `<default>`s (the `-D name=value` of the CLI).
pub fn load_file(path: &Path, defines: &[(String, String)]) -> Result<LoadedScene> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::new(format!("cannot read scene file '{}': {e}", path.display())))?;
    let base = parent_dir(path);
    let doc = Doc::parse(&text, &path.display().to_string())?;
    let mut st = State::new(&base, defines);
    st.includes
        .push(path.canonicalize().unwrap_or_else(|_| path.to_path_buf()));
    Loader::new(&doc, &base, &mut st).load()
}

/// The directory of a file ("." for a bare file name).
fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Loads a scene from a string; `file` names it in messages, `base_dir` resolves file names.
pub fn load_str(
    text: &str,
    file: &str,
    base_dir: &Path,
    defines: &[(String, String)],
) -> Result<LoadedScene> {
    let doc = Doc::parse(text, file)?;
    let mut st = State::new(base_dir, defines);
    Loader::new(&doc, base_dir, &mut st).load()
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
    bsdf_of(&doc, n, &parent_dir(path), defines)
}

fn bsdf_of(
    doc: &Doc,
    n: Node,
    base_dir: &Path,
    defines: &[(String, String)],
) -> Result<Arc<dyn luz_core::bsdf::Bsdf>> {
    let mut st = State::new(base_dir, defines);
    let mut loader = Loader::new(doc, base_dir, &mut st);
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
            loader.st.defaults.insert(name, value);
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

/// What the loader keeps while it reads the scene file and the files it includes.
struct State<'d> {
    defaults: HashMap<String, String>,
    defines: &'d [(String, String)],
    used_defines: Vec<bool>,
    /// Objects with an `id`, for `<ref>`: (tag, object) with shareable values only.
    named: HashMap<String, (SrcPos, String, String, ObjectValue)>,
    /// Every object id (and alias) seen so far, in any file: where, and the element's tag.
    ids: HashMap<String, (SrcPos, String)>,
    warnings: Vec<String>,
    /// The scene file's directory (or the `base_dir` of a scene given as a string).
    main_dir: PathBuf,
    /// Mitsuba's file resolver while parsing, searched front to back: `<include>` and
    /// `<spectrum filename>` resolve through it. It starts as the scene's directory; `<path>`
    /// prepends a folder, and reading an included file prepends the including file's
    /// directory for as long as the included file is read (Mitsuba 3.9.1's parser).
    resolver: Vec<PathBuf>,
    /// Where the file names of plugins (meshes, bitmaps …) resolve: Mitsuba builds the plugins
    /// after parsing, with the scene file's `<path>` folders (newest first) and its directory.
    plugin_dirs: Vec<PathBuf>,
    /// The files being read, outermost first, canonicalized: an include cycle is an error.
    includes: Vec<PathBuf>,
    /// `<shape type="shapegroup">`s by id.
    groups: HashMap<String, Group>,
}

/// A shapegroup: its shapes and their BVH, built once and shared by every `instance` of it.
struct Group {
    group: Arc<ShapeGroup>,
}

impl<'d> State<'d> {
    fn new(main_dir: &Path, defines: &'d [(String, String)]) -> Self {
        State {
            defaults: HashMap::new(),
            defines,
            used_defines: vec![false; defines.len()],
            named: HashMap::new(),
            ids: HashMap::new(),
            warnings: Vec::new(),
            main_dir: main_dir.to_path_buf(),
            resolver: vec![main_dir.to_path_buf()],
            plugin_dirs: vec![main_dir.to_path_buf()],
            includes: Vec::new(),
            groups: HashMap::new(),
        }
    }
}

/// Where the children of an included file go.
enum Target<'p> {
    /// Into the scene (an `<include>` among the scene's children).
    Scene(&'p mut Parts),
    /// Into the element being built (an `<include>` nested in an object).
    Object(&'p mut Props),
}

/// The scene's top-level objects, as the elements are read.
#[derive(Default)]
struct Parts {
    shapes: Vec<ShapeDesc>,
    shape_media: Vec<ShapeMedia>,
    /// The `instance`s of shapegroups.
    placed: Vec<Placement>,
    emitters: Vec<Box<dyn luz_core::emitter::Emitter>>,
    sensor: Option<SensorDesc>,
    integrator: Option<Box<dyn Integrator>>,
    camera_medium: Option<Arc<dyn Medium>>,
}

/// Reads one file (the scene file or an included one) into the shared [`State`].
struct Loader<'a, 'd> {
    doc: &'a Doc<'a>,
    /// The directory of the file being read.
    file_dir: PathBuf,
    /// Whether this file is included (its root element then carries a `version`).
    included: bool,
    st: &'a mut State<'d>,
}

impl<'a, 'd> Loader<'a, 'd> {
    fn new(doc: &'a Doc<'a>, file_dir: &Path, st: &'a mut State<'d>) -> Self {
        Loader {
            doc,
            file_dir: file_dir.to_path_buf(),
            included: false,
            st,
        }
    }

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
            let value = if let Some(k) = self.st.defines.iter().rposition(|(k, _)| k == name) {
                // The last -D of a name wins; the earlier ones are used up too.
                for (used, (d, _)) in self.st.used_defines.iter_mut().zip(self.st.defines) {
                    *used |= d == name;
                }
                self.st.defines[k].1.clone()
            } else if let Some(v) = self.st.defaults.get(name) {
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
        let mut scene = Scene::with_groups(parts.shapes, parts.placed, parts.emitters);
        let any_media = parts.shape_media.iter().flatten().any(Option::is_some);
        if parts.camera_medium.is_some() || any_media {
            set_media(&mut scene, &parts.shape_media, parts.camera_medium);
        }
        Ok(LoadedScene {
            scene,
            sensor,
            integrator,
            warnings: std::mem::take(&mut self.st.warnings),
        })
    }

    /// The root's `version`: Mitsuba 3 (any 3.x).
    fn check_version(&mut self, root: Node) -> Result<()> {
        let version = self.required(root, "version")?;
        if version.split('.').next().is_none_or(|m| m != "3") {
            return Err(self.err(root, format!("scene version '{version}' is not supported; luz reads Mitsuba 3 scenes (version=\"3.0.0\")")));
        }
        Ok(())
    }

    /// The `<default>`s among the children of `root`, wherever they are. In the scene file a
    /// name given twice is an error; an included file's defaults only add names not defined
    /// yet (Mitsuba's rule: the first definition, or `-D`, wins).
    fn read_defaults(&mut self, root: Node, main: bool) -> Result<()> {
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

    /// The folders of the scene file's `<path>` elements, where plugin file names resolve
    /// (Mitsuba builds plugins after parsing, so every `<path>` of the scene file counts, the
    /// last one first, then the scene's directory). `<path>`s of included files do not.
    fn plugin_paths(&mut self, root: Node) -> Result<()> {
        let mut resolver = self.st.resolver.clone();
        for c in xml::elements(root).filter(|c| c.tag_name().name() == "path") {
            let dir = self.path_folder(c, &resolver)?;
            resolver.insert(0, dir);
        }
        self.st.plugin_dirs = resolver;
        Ok(())
    }

    fn scene_children(&mut self, root: Node, parts: &mut Parts) -> Result<()> {
        for c in xml::elements(root) {
            self.scene_child(c, parts)?;
        }
        Ok(())
    }

    /// One child of `<scene>` (or the root element of a file included there).
    fn scene_child(&mut self, c: Node, parts: &mut Parts) -> Result<()> {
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
                    let (sd, media) = self.shape(c)?;
                    parts.shapes.push(sd);
                    parts.shape_media.push(media);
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

    /// The folder of `<path value="…">`: relative to this file's directory if it exists there,
    /// else found through `resolver` (Mitsuba 3.9.1); it must exist.
    fn path_folder(&mut self, c: Node, resolver: &[PathBuf]) -> Result<PathBuf> {
        self.check_attrs(c, &["value"])?;
        let value = self.required(c, "value")?;
        let mut search = vec![self.file_dir.clone()];
        search.extend(resolver.iter().cloned());
        match resolve(&value, &search) {
            Some(p) if p.is_dir() => Ok(p),
            _ => Err(self.err(
                c,
                format!(
                    "<path value=\"{value}\">: no such folder (looked in {})",
                    list_dirs(&search)
                ),
            )),
        }
    }

    /// `<include filename="…" [name="…"]/>`: the file is found relative to the including
    /// file's directory first, then through Mitsuba's resolver. Its root is a `<scene>`, whose
    /// children become children of the element the include is in, or a single object element
    /// (then a child named by the include's `name`). Its positions appear in its errors.
    fn include(&mut self, n: Node, target: Target) -> Result<()> {
        self.check_attrs(n, &["filename", "name"])?;
        let file = self.required(n, "filename")?;
        let name = self.attr(n, "name")?;
        let mut search = vec![self.file_dir.clone()];
        search.extend(self.st.resolver.iter().cloned());
        let Some(path) = resolve(&file, &search).filter(|p| p.is_file()) else {
            return Err(self.err(
                n,
                format!(
                    "<include filename=\"{file}\">: file not found (looked in {})",
                    list_dirs(&search)
                ),
            ));
        };
        let canon = path.canonicalize().unwrap_or_else(|_| path.clone());
        if let Some(k) = self.st.includes.iter().position(|p| *p == canon) {
            let chain: Vec<String> = self.st.includes[k..]
                .iter()
                .chain([&canon])
                .map(|p| p.display().to_string())
                .collect();
            return Err(self.err(
                n,
                format!(
                    "<include filename=\"{file}\">: include cycle: {}",
                    chain.join(" includes ")
                ),
            ));
        }
        let text = std::fs::read_to_string(&path).map_err(|e| {
            self.err(
                n,
                format!("<include>: cannot read '{}': {e}", path.display()),
            )
        })?;
        let at = self.pos(n);
        let doc =
            Doc::parse(&text, &path.display().to_string()).map_err(|e| included_from(e, &at))?;
        let saved = self.st.resolver.clone();
        self.st.resolver.insert(0, self.file_dir.clone());
        self.st.includes.push(canon);
        let result = {
            let mut sub = Loader {
                doc: &doc,
                file_dir: parent_dir(&path),
                included: true,
                st: &mut *self.st,
            };
            sub.included_root(name, target)
        };
        self.st.includes.pop();
        self.st.resolver = saved;
        result.map_err(|e| included_from(e, &at))
    }

    /// The root element of an included file, into `target`.
    fn included_root(&mut self, name: Option<String>, target: Target) -> Result<()> {
        let root = self.doc.root();
        let tag = root.tag_name().name();
        if root.attribute("version").is_none() {
            return Err(self.err(
                root,
                format!("the root <{tag}> of an included file needs a 'version' attribute"),
            ));
        }
        self.check_version(root)?;
        if tag == "scene" {
            self.check_attrs(root, &["version"])?;
            self.read_defaults(root, false)?;
            return match target {
                Target::Scene(parts) => self.scene_children(root, parts),
                Target::Object(props) => {
                    for c in xml::elements(root) {
                        let ctag = c.tag_name().name();
                        if PROPERTY_TAGS.contains(&ctag) {
                            return Err(self.err(
                                c,
                                format!(
                                    "<{ctag}> in an included <scene> is ignored by Mitsuba when the include is inside {}; give it in the including element",
                                    props.element()
                                ),
                            ));
                        }
                        if ctag != "default" {
                            self.prop_child(c, props)?;
                        }
                    }
                    Ok(())
                }
            };
        }
        match target {
            Target::Scene(parts) => self.scene_child(root, parts),
            Target::Object(props) => {
                if !OBJECT_TAGS.contains(&tag) {
                    return Err(self.err(
                        root,
                        format!(
                            "an included file's root must be <scene> or an object ({}), found <{tag}>",
                            OBJECT_TAGS.join(", ")
                        ),
                    ));
                }
                self.nested_object(root, name, props)
            }
        }
    }

    /// Registers the id of a top-level element that `props` does not build.
    fn register_id(&mut self, n: Node) -> Result<Option<String>> {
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

    /// `<shape type="shapegroup" id="…">`: shapes (with their BSDFs) that render only through
    /// `instance`s. As in Mitsuba 3, its children are `<shape>`s only, without emitters and not
    /// shapegroups themselves.
    fn shapegroup(&mut self, n: Node) -> Result<()> {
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
            let (sd, media) = self.shape(c)?;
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
    fn instance(&mut self, n: Node) -> Result<Placement> {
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
        Placement::new(g.group.clone(), to_world).ok_or_else(|| {
            self.err(
                n,
                "the instance's to_world cannot be inverted (a zero or non-finite scale); an instance needs an invertible transform",
            )
        })
    }

    /// `<alias id="a" as="b"/>`: `b` names the object `a` (defined before, in any file) from
    /// here on; `b` must be a new id (Mitsuba 3.9.1).
    fn alias(&mut self, n: Node) -> Result<()> {
        self.check_attrs(n, &["id", "as"])?;
        let id = self.required(n, "id")?;
        let to = self.required(n, "as")?;
        let Some(src) = self.st.ids.get(&id).cloned() else {
            return Err(self.err(
                n,
                format!("<alias id=\"{id}\">: no object with this id is defined before this point"),
            ));
        };
        if let Some((prev, _)) = self.st.ids.get(&to) {
            return Err(self.err(
                n,
                format!("<alias as=\"{to}\">: id '{to}' is already used at {prev}"),
            ));
        }
        if let Some((p, tag, plugin, v)) = self.st.named.get(&id) {
            let entry = (p.clone(), tag.clone(), plugin.clone(), share(v));
            self.st.named.insert(to.clone(), entry);
        }
        self.st.ids.insert(to, src);
        Ok(())
    }

    fn finish(&mut self, mut props: Props) -> Result<()> {
        self.st.warnings.extend(props.take_warnings());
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
                let mut p = Props::new("bsdf", "diffuse", self.pos(n), &self.st.main_dir);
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

    /// The property bag of an object element: its properties and built children.
    fn props(&mut self, n: Node) -> Result<Props> {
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
        Ok(props)
    }

    /// The folder an element's `<string name="filename">` resolves in: the first of Mitsuba's
    /// plugin folders (`State::plugin_dirs`) holding the file, else the scene's directory.
    fn plugin_dir(&mut self, n: Node) -> Result<PathBuf> {
        let file = xml::elements(n)
            .find(|c| c.tag_name().name() == "string" && c.attribute("name") == Some("filename"));
        if let Some(c) = file
            && self.st.plugin_dirs.len() > 1
            && let Some(value) = self.attr(c, "value")?
            && let Some(d) = self.st.plugin_dirs.iter().find(|d| d.join(&value).exists())
        {
            return Ok(d.clone());
        }
        Ok(self.st.main_dir.clone())
    }

    /// One child element of an object element being built into `props`.
    fn prop_child(&mut self, c: Node, props: &mut Props) -> Result<()> {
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
    fn nested_object(&mut self, c: Node, name: Option<String>, props: &mut Props) -> Result<()> {
        let ctag = c.tag_name().name();
        if matches!(ctag, "shape" | "sensor" | "integrator") {
            return Err(self.err(c, format!("<{ctag}> cannot be nested in <{}>", props.tag)));
        }
        let obj = self.object(c)?;
        props.insert_object(name.as_deref(), obj)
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

    /// A property element of an element with tag `parent`.
    fn property(&mut self, n: Node, parent: &str) -> Result<Value> {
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
            "spectrum" => self.spectrum(n, parent),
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

    /// `<spectrum name value>` (one value, or wavelength:value pairs in nm) or `<spectrum name
    /// filename="….spd">`, as the RGB colour Mitsuba's `*_rgb` variants use (see
    /// [`spectrum`]).
    fn spectrum(&mut self, n: Node, parent: &str) -> Result<Value> {
        self.check_attrs(n, &["name", "value", "filename"])?;
        let name = self.required(n, "name")?;
        let kind = SpectrumKind::of(parent, &name);
        let value = self.attr(n, "value")?;
        let file = self.attr(n, "filename")?;
        let (wavelengths, values) = match (value, file) {
            (Some(v), None) => {
                let what = describe(n, "value", &v);
                let tokens: Vec<&str> = v
                    .split(|c: char| c == ',' || c.is_whitespace())
                    .filter(|t| !t.is_empty())
                    .collect();
                if tokens.len() == 1 && !tokens[0].contains(':') {
                    let x = self.numbers(n, tokens[0], &what)?[0];
                    return Ok(Value::Rgb(uniform_to_rgb(x, kind)));
                }
                let mut pairs = Vec::with_capacity(tokens.len());
                for t in tokens {
                    let pair = t.split_once(':').and_then(|(w, x)| {
                        let w = w.parse::<f64>().ok().filter(|w| w.is_finite())?;
                        let x = x.parse::<f64>().ok().filter(|x| x.is_finite())?;
                        Some((w, x))
                    });
                    match pair {
                        Some(p) => pairs.push(p),
                        None => {
                            return Err(self.err(
                                n,
                                format!(
                                    "{what}: '{t}' is not a wavelength:value pair of finite numbers (give one value, or pairs like \"400:0.1, 700:0.5\")"
                                ),
                            ));
                        }
                    }
                }
                let what = what.clone();
                self.check_spectrum(n, &what, pairs)?
            }
            (None, Some(f)) => {
                let what = describe(n, "filename", &f);
                let Some(path) = resolve(&f, &self.st.resolver).filter(|p| p.is_file()) else {
                    return Err(self.err(
                        n,
                        format!(
                            "{what}: file not found (looked in {})",
                            list_dirs(&self.st.resolver)
                        ),
                    ));
                };
                let pairs = self.spd_file(n, &what, &path)?;
                self.check_spectrum(n, &what, pairs)?
            }
            _ => {
                return Err(self.err(
                    n,
                    "<spectrum> needs either a 'value' or a 'filename' attribute (not both)",
                ));
            }
        };
        let (rgb, unclipped) = pairs_to_rgb(&wavelengths, &values, kind);
        if let Some(u) = unclipped {
            self.st.warnings.push(format!(
                "{}: <spectrum name=\"{name}\">: the colour {u} is outside {}; clipped to {rgb} (as Mitsuba does)",
                self.pos(n),
                if kind == SpectrumKind::Reflectance { "[0, 1]" } else { "the non-negative range" }
            ));
        }
        Ok(Value::Rgb(rgb))
    }

    /// At least two entries with strictly increasing wavelengths, as (wavelengths, values).
    fn check_spectrum(
        &self,
        n: Node,
        what: &str,
        pairs: Vec<(f64, f64)>,
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        if pairs.len() < 2 {
            return Err(self.err(
                n,
                format!("{what}: a spectrum needs at least two wavelength:value pairs"),
            ));
        }
        if let Some(w) = pairs.windows(2).find(|w| w[1].0 <= w[0].0) {
            return Err(self.err(
                n,
                format!(
                    "{what}: wavelengths must increase ({} nm follows {} nm)",
                    w[1].0, w[0].0
                ),
            ));
        }
        Ok(pairs.into_iter().unzip())
    }

    /// A `.spd` file: a "wavelength value" pair per line, `#` starts a comment.
    fn spd_file(&self, n: Node, what: &str, path: &Path) -> Result<Vec<(f64, f64)>> {
        let is_spd = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("spd"));
        if !is_spd {
            return Err(self.err(
                n,
                format!("{what}: spectrum files must be '.spd' text files"),
            ));
        }
        let text = std::fs::read_to_string(path)
            .map_err(|e| self.err(n, format!("{what}: cannot read '{}': {e}", path.display())))?;
        let mut pairs = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let line = line.split('#').next().unwrap_or("");
            let nums: Vec<&str> = line.split_whitespace().collect();
            if nums.is_empty() {
                continue;
            }
            let parsed: Option<Vec<f64>> = nums
                .iter()
                .map(|t| t.parse::<f64>().ok().filter(|v| v.is_finite()))
                .collect();
            match parsed.as_deref() {
                Some([w, v]) => pairs.push((*w, *v)),
                _ => {
                    return Err(self.err(
                        n,
                        format!(
                            "{what}: {}:{}: expected 'wavelength value' (two finite numbers), found '{}'",
                            path.display(),
                            i + 1,
                            line.trim()
                        ),
                    ));
                }
            }
        }
        Ok(pairs)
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

/// Another handle on a shareable object (BSDF, texture or medium) for a `<ref>` or `<alias>`.
fn share(v: &ObjectValue) -> ObjectValue {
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

/// Mitsuba's `FileResolver::resolve`: an absolute name as it is, else the first folder of
/// `dirs` in which it exists.
fn resolve(name: &str, dirs: &[PathBuf]) -> Option<PathBuf> {
    let p = Path::new(name);
    if p.is_absolute() {
        return p.exists().then(|| p.to_path_buf());
    }
    dirs.iter().map(|d| d.join(p)).find(|c| c.exists())
}

/// Folders for messages, without repeats.
fn list_dirs(dirs: &[PathBuf]) -> String {
    let mut out: Vec<String> = Vec::new();
    for d in dirs {
        let s = d.display().to_string();
        if !out.contains(&s) {
            out.push(s);
        }
    }
    out.join(", ")
}

/// An error from an included file, with the position of the `<include>`.
fn included_from(mut e: Error, at: &SrcPos) -> Error {
    e.msg
        .push_str(&format!("\n  (in the file included at {at})"));
    e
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
