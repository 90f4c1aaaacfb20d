//! The Mitsuba 3 XML scene loader.
//!
//! The loader knows the file format — elements, property tags, transforms, `<default>` and `$`
//! substitution, references — but no plugin's parameters: each element becomes a
//! [`Props`](luz_core::props::Props) handed to its plugin's registry, and whatever the plugin did not read is reported at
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

mod assembly;
mod files;
mod limits;
mod objects;
mod recentre;
pub mod spectrum;
mod transform;
mod values;
mod xml;

use files::parent_dir;
use luz_core::group::ShapeGroup;
use luz_core::medium::Medium;
use luz_core::props::{Error, ObjectValue, Result, SrcPos};
use luz_core::scene::Scene;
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
    /// Every file the load read, canonicalized, without repeats, in the order first read: the
    /// scene file, includes, meshes, bitmaps, spectra, environment maps (so that an output is
    /// never written over an input).
    pub input_files: Vec<PathBuf>,
    /// For a scene far from the origin: the translation c the loader removed (world point p is
    /// at p − c in `scene` and `sensor`), so that its float32 geometry and ray offsets are those
    /// of the same scene at the origin. The image does not change; only ray queries in world
    /// coordinates need it.
    pub world_shift: Option<glam::DVec3>,
    /// Seconds of the load spent assembling the scene from its shapes (the BVH primitives and
    /// the BVH build); the rest is reading the XML and the files it names. For scale reports.
    pub build_secs: f64,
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
            lanes: luz_render::renderer::lanes_default(),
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
    let text = limits::read_xml(path, "scene file")?;
    let base = parent_dir(path);
    let doc = Doc::parse(&text, &path.display().to_string())?;
    load_doc(&doc, &base, defines, Some(path))
}

/// Loads a scene from a string; `file` names it in messages, `base_dir` resolves file names.
pub fn load_str(
    text: &str,
    file: &str,
    base_dir: &Path,
    defines: &[(String, String)],
) -> Result<LoadedScene> {
    let doc = Doc::parse(text, file)?;
    load_doc(&doc, base_dir, defines, None)
}

/// Loads `doc`, and loads it again moved to the origin if it lies far from it
/// ([`recentre`]).
fn load_doc(
    doc: &Doc,
    base: &Path,
    defines: &[(String, String)],
    path: Option<&Path>,
) -> Result<LoadedScene> {
    let once = |shift| {
        let mut st = State::new(base, defines);
        st.shift = shift;
        if let Some(path) = path {
            let canon = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
            st.input_files.push(canon.clone());
            st.includes.push(canon);
        }
        Loader::new(doc, base, &mut st).load()
    };
    let first = once(None)?;
    match recentre::shift_for(first.scene.bounds()) {
        None => Ok(first),
        Some(c) => {
            drop(first);
            let mut l = once(Some(c))?;
            l.world_shift = Some(c);
            Ok(l)
        }
    }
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
    let text = limits::read_xml(path, "scene file")?;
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
    /// How many `<include>`s this load has read (repeats counted; [`limits::MAX_INCLUDES`]).
    include_count: usize,
    /// The bytes `$name` substitution has produced ([`limits::MAX_SUBSTITUTED_BYTES`]).
    substituted: usize,
    /// The files read so far, canonicalized ([`LoadedScene::input_files`]).
    input_files: Vec<PathBuf>,
    /// Depth and tree size of each named object ([`limits::MAX_OBJECT_DEPTH`]), for `<ref>`s.
    extent: HashMap<String, Extent>,
    /// The extents of the children of the objects being built (in any file), innermost last:
    /// an object's own extent is its deepest child's depth plus one and its children's sizes
    /// plus one.
    building: Vec<Extent>,
    /// The translation removed from the scene (see [`recentre`]).
    shift: Option<glam::DVec3>,
    /// How many textures that are not constant were made or used through a `<ref>` (to an
    /// object holding one) so far: a `<shape>` during which this grows reads its hits' uv
    /// ([`luz_core::scene::Scene::set_reads_uv`]).
    textured_uses: u64,
}

/// How deep an object nests and how many objects its tree holds (each `<ref>` use counted).
#[derive(Clone, Copy, Default)]
struct Extent {
    depth: usize,
    size: u64,
    /// The tree holds a texture that is not constant: only such a texture reads a hit's uv
    /// ([`luz_core::scene::Scene::set_reads_uv`]).
    textured: bool,
}

impl Extent {
    /// An object's extent with a child of extent `c`.
    fn add_child(&mut self, c: Extent) {
        self.depth = self.depth.max(c.depth);
        self.size = self.size.saturating_add(c.size);
        self.textured |= c.textured;
    }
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
            include_count: 0,
            substituted: 0,
            input_files: Vec::new(),
            extent: HashMap::new(),
            building: Vec::new(),
            shift: None,
            textured_uses: 0,
        }
    }

    /// Records a file the load read (canonicalized, once).
    fn read_file(&mut self, path: &Path) {
        let p = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
        if !self.input_files.contains(&p) {
            self.input_files.push(p);
        }
    }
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

    /// An error at `n`; a message grown huge by an echoed name is cut (values are shortened
    /// where they are quoted, see [`limits::shorten`]).
    fn err(&self, n: Node, msg: impl Into<String>) -> Error {
        Error::at(&self.pos(n), limits::cap_message(msg.into()))
    }
}

#[allow(dead_code)]
/// A shape's interior and exterior media, in that order.
type ShapeMedia = [Option<Arc<dyn Medium>>; 2];

fn _assert_send(_: Arc<LoadedScene>) {}
