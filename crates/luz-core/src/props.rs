//! Property bags: the parameters of one scene-file element, read by the plugin that owns them.
//!
//! The loader fills a [`Props`] with every `<float>`, `<rgb>`, `<transform>` … of an element and
//! with its already built child objects. A plugin asks for the names it knows; [`Props::finish`]
//! then reports any entry that nobody read as an error at its own file:line:col, listing the
//! parameters the plugin does support (pbrt-v4's `ReportUnused`, Mitsuba 3's unused-property
//! error). The loader therefore never needs to know a plugin's parameters.

use crate::bsdf::Bsdf;
use crate::emitter::Emitter;
use crate::texture::{ConstantTexture, Texture};
use glam::{Mat4, Vec3};
use std::any::Any;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A position in a scene file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SrcPos {
    pub file: Arc<str>,
    pub line: u32,
    pub col: u32,
}

impl fmt::Display for SrcPos {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file, self.line, self.col)
    }
}

/// A scene error: where it is and what is wrong.
#[derive(Clone, Debug)]
pub struct Error {
    pub pos: Option<SrcPos>,
    pub msg: String,
}

impl Error {
    pub fn at(pos: &SrcPos, msg: impl Into<String>) -> Self {
        Error {
            pos: Some(pos.clone()),
            msg: msg.into(),
        }
    }
    pub fn new(msg: impl Into<String>) -> Self {
        Error {
            pos: None,
            msg: msg.into(),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.pos {
            Some(p) => write!(f, "{p}: {}", self.msg),
            None => f.write_str(&self.msg),
        }
    }
}

impl std::error::Error for Error {}

pub type Result<T> = std::result::Result<T, Error>;

/// A built child object of an element.
pub enum ObjectValue {
    Bsdf(Arc<dyn Bsdf>),
    Texture(Arc<dyn Texture>),
    Emitter(Box<dyn Emitter>),
    /// Objects whose interfaces live in other crates (films, samplers, reconstruction filters …).
    Other(Box<dyn Any + Send + Sync>),
}

impl ObjectValue {
    fn kind(&self) -> &'static str {
        match self {
            ObjectValue::Bsdf(_) => "bsdf",
            ObjectValue::Texture(_) => "texture",
            ObjectValue::Emitter(_) => "emitter",
            ObjectValue::Other(_) => "object",
        }
    }
}

/// A child object with the element it came from.
pub struct Object {
    /// Element tag: `bsdf`, `film`, `rfilter` …
    pub tag: String,
    /// Plugin name, the `type` attribute.
    pub plugin: String,
    pub pos: SrcPos,
    pub value: ObjectValue,
}

pub enum Value {
    Float(f64),
    Int(i64),
    Bool(bool),
    Str(String),
    Rgb(Vec3),
    Point(Vec3),
    Vector(Vec3),
    Transform(Mat4),
    Object(Object),
}

impl Value {
    pub fn type_name(&self) -> &'static str {
        match self {
            Value::Float(_) => "float",
            Value::Int(_) => "integer",
            Value::Bool(_) => "boolean",
            Value::Str(_) => "string",
            Value::Rgb(_) => "rgb",
            Value::Point(_) => "point",
            Value::Vector(_) => "vector",
            Value::Transform(_) => "transform",
            Value::Object(o) => o.value.kind(),
        }
    }
}

struct Entry {
    /// `None` for unnamed child objects.
    name: Option<String>,
    value: Option<Value>,
    pos: SrcPos,
    used: bool,
}

/// The parameters and children of one element.
pub struct Props {
    /// Element tag (`bsdf`, `shape` …).
    pub tag: String,
    /// Plugin name (`diffuse`, `obj` …).
    pub plugin: String,
    pub id: Option<String>,
    pub pos: SrcPos,
    /// Directory relative file names are resolved against.
    pub base_dir: PathBuf,
    entries: Vec<Entry>,
    queried: Vec<String>,
    warnings: Vec<String>,
    /// The files [`Props::path`] resolved (meshes, bitmaps …): the loader lists them among the
    /// scene's inputs.
    files: Vec<PathBuf>,
}

impl Props {
    pub fn new(tag: &str, plugin: &str, pos: SrcPos, base_dir: &Path) -> Self {
        Props {
            tag: tag.into(),
            plugin: plugin.into(),
            id: None,
            pos,
            base_dir: base_dir.into(),
            entries: Vec::new(),
            queried: Vec::new(),
            warnings: Vec::new(),
            files: Vec::new(),
        }
    }

    /// `<bsdf type="diffuse">`, for messages.
    pub fn element(&self) -> String {
        format!("<{} type=\"{}\">", self.tag, self.plugin)
    }

    /// Adds a named parameter; a second one of the same name is an error (as in Mitsuba 3).
    pub fn insert(&mut self, name: &str, value: Value, pos: SrcPos) -> Result<()> {
        if let Some(prev) = self
            .entries
            .iter()
            .find(|e| e.name.as_deref() == Some(name))
        {
            return Err(Error::at(
                &pos,
                format!(
                    "parameter '{name}' of {} is given twice (first at {})",
                    self.element(),
                    prev.pos
                ),
            ));
        }
        self.entries.push(Entry {
            name: Some(name.into()),
            value: Some(value),
            pos,
            used: false,
        });
        Ok(())
    }

    /// Adds a child object, named (`<bsdf name="…">`) or not.
    pub fn insert_object(&mut self, name: Option<&str>, obj: Object) -> Result<()> {
        let pos = obj.pos.clone();
        match name {
            Some(n) => self.insert(n, Value::Object(obj), pos),
            None => {
                self.entries.push(Entry {
                    name: None,
                    value: Some(Value::Object(obj)),
                    pos,
                    used: false,
                });
                Ok(())
            }
        }
    }

    pub fn warn(&mut self, msg: impl Into<String>) {
        self.warnings
            .push(format!("{}: {}: {}", self.pos, self.element(), msg.into()));
    }

    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }

    /// The files [`Props::path`] resolved for the plugin, taken.
    pub fn take_files(&mut self) -> Vec<PathBuf> {
        std::mem::take(&mut self.files)
    }

    fn note(&mut self, name: &str) {
        if !self.queried.iter().any(|q| q == name) {
            self.queried.push(name.into());
        }
    }

    fn find(&mut self, name: &str) -> Option<&mut Entry> {
        self.note(name);
        self.entries
            .iter_mut()
            .find(|e| e.name.as_deref() == Some(name))
    }

    /// Error located at the parameter `name` if it was given, else at the element.
    pub fn error(&self, name: &str, msg: impl fmt::Display) -> Error {
        let pos = self
            .entries
            .iter()
            .find(|e| e.name.as_deref() == Some(name))
            .map_or(&self.pos, |e| &e.pos);
        Error::at(pos, format!("{} parameter '{name}': {msg}", self.element()))
    }

    fn mismatch(&self, name: &str, expected: &str, found: &Value) -> Error {
        self.error(
            name,
            format!("expected {expected}, found {}", found.type_name()),
        )
    }

    /// Reads a parameter through `conv`, which returns `None` for a value of the wrong type.
    fn get<T>(
        &mut self,
        name: &str,
        expected: &str,
        conv: impl Fn(&Value) -> Option<T>,
    ) -> Result<Option<T>> {
        let Some(e) = self.find(name) else {
            return Ok(None);
        };
        e.used = true;
        let v = e.value.as_ref().expect("plain values are never taken");
        match conv(v) {
            Some(t) => Ok(Some(t)),
            None => {
                let found = v.type_name();
                Err(self.error(name, format!("expected {expected}, found {found}")))
            }
        }
    }

    pub fn has(&self, name: &str) -> bool {
        self.entries.iter().any(|e| e.name.as_deref() == Some(name))
    }

    pub fn float_opt(&mut self, name: &str) -> Result<Option<f32>> {
        let v = self.get(name, "a float", |v| match v {
            Value::Float(f) => Some(*f),
            Value::Int(i) => Some(*i as f64),
            _ => None,
        })?;
        match v {
            Some(f) => to_f32(f).map(Some).map_err(|m| self.error(name, m)),
            None => Ok(None),
        }
    }

    pub fn float(&mut self, name: &str, default: f32) -> Result<f32> {
        Ok(self.float_opt(name)?.unwrap_or(default))
    }

    pub fn int_opt(&mut self, name: &str) -> Result<Option<i64>> {
        self.get(name, "an integer", |v| match v {
            Value::Int(i) => Some(*i),
            _ => None,
        })
    }

    pub fn int(&mut self, name: &str, default: i64) -> Result<i64> {
        Ok(self.int_opt(name)?.unwrap_or(default))
    }

    /// A non-negative integer that fits in u32.
    pub fn count(&mut self, name: &str, default: u32) -> Result<u32> {
        let v = self.int(name, default as i64)?;
        u32::try_from(v)
            .map_err(|_| self.error(name, format!("must be between 0 and {}, got {v}", u32::MAX)))
    }

    pub fn bool(&mut self, name: &str, default: bool) -> Result<bool> {
        Ok(self
            .get(name, "a boolean", |v| match v {
                Value::Bool(b) => Some(*b),
                _ => None,
            })?
            .unwrap_or(default))
    }

    pub fn string_opt(&mut self, name: &str) -> Result<Option<String>> {
        self.get(name, "a string", |v| match v {
            Value::Str(s) => Some(s.clone()),
            _ => None,
        })
    }

    pub fn string(&mut self, name: &str, default: &str) -> Result<String> {
        Ok(self.string_opt(name)?.unwrap_or_else(|| default.into()))
    }

    /// One of a fixed set of strings.
    pub fn choice(&mut self, name: &str, default: &str, allowed: &[&str]) -> Result<String> {
        let s = self.string(name, default)?;
        if allowed.contains(&s.as_str()) {
            Ok(s)
        } else {
            Err(self.error(
                name,
                format!(
                    "'{s}' is not supported; expected one of: {}",
                    allowed.join(", ")
                ),
            ))
        }
    }

    /// A colour: `<rgb>` or a `<float>` (grey).
    pub fn rgb_opt(&mut self, name: &str) -> Result<Option<Vec3>> {
        let c = self.get(name, "an rgb colour or a float", |v| match v {
            Value::Rgb(c) => Some(Ok(*c)),
            Value::Float(f) => Some(to_f32(*f).map(Vec3::splat)),
            Value::Int(i) => Some(Ok(Vec3::splat(*i as f32))),
            _ => None,
        })?;
        match c {
            Some(Err(m)) => Err(self.error(name, m)),
            Some(Ok(c)) if !c.is_finite() => {
                Err(self.error(name, format!("{c} overflows float32 (not finite)")))
            }
            Some(Ok(c)) => Ok(Some(c)),
            None => Ok(None),
        }
    }

    pub fn rgb(&mut self, name: &str, default: Vec3) -> Result<Vec3> {
        Ok(self.rgb_opt(name)?.unwrap_or(default))
    }

    pub fn point_opt(&mut self, name: &str) -> Result<Option<Vec3>> {
        self.get(name, "a point", |v| match v {
            Value::Point(p) | Value::Vector(p) => Some(*p),
            _ => None,
        })
    }

    pub fn vector_opt(&mut self, name: &str) -> Result<Option<Vec3>> {
        self.get(name, "a vector", |v| match v {
            Value::Vector(p) | Value::Point(p) => Some(*p),
            _ => None,
        })
    }

    pub fn transform(&mut self, name: &str) -> Result<Mat4> {
        Ok(self.transform_opt(name)?.unwrap_or(Mat4::IDENTITY))
    }

    pub fn transform_opt(&mut self, name: &str) -> Result<Option<Mat4>> {
        self.get(name, "a transform", |v| match v {
            Value::Transform(m) => Some(*m),
            _ => None,
        })
    }

    /// A file name parameter resolved against the scene's directory.
    pub fn path(&mut self, name: &str) -> Result<PathBuf> {
        match self.string_opt(name)? {
            Some(s) => {
                let p = self.base_dir.join(s);
                self.files.push(p.clone());
                Ok(p)
            }
            None => Err(Error::at(
                &self.pos,
                format!("{} needs the parameter '{name}'", self.element()),
            )),
        }
    }

    /// A colour texture: a nested `<texture>`, an `<rgb>` or a `<float>`.
    pub fn texture(&mut self, name: &str, default: Vec3) -> Result<Arc<dyn Texture>> {
        Ok(self
            .texture_opt(name)?
            .unwrap_or_else(|| Arc::new(ConstantTexture(default))))
    }

    pub fn texture_opt(&mut self, name: &str) -> Result<Option<Arc<dyn Texture>>> {
        let Some(e) = self.find(name) else {
            return Ok(None);
        };
        e.used = true;
        let tex: Option<Arc<dyn Texture>> = match e.value.as_ref() {
            Some(Value::Object(Object {
                value: ObjectValue::Texture(t),
                ..
            })) => Some(t.clone()),
            Some(Value::Rgb(c)) => Some(Arc::new(ConstantTexture(*c))),
            Some(Value::Float(f)) => {
                let f = *f;
                let v = to_f32(f).map_err(|m| self.error(name, m))?;
                Some(Arc::new(ConstantTexture(Vec3::splat(v))))
            }
            Some(Value::Int(i)) => Some(Arc::new(ConstantTexture(Vec3::splat(*i as f32)))),
            _ => None,
        };
        match tex {
            Some(t) => Ok(Some(t)),
            None => {
                let v = self
                    .entries
                    .iter()
                    .find(|e| e.name.as_deref() == Some(name))
                    .and_then(|e| e.value.as_ref());
                Err(self.mismatch(
                    name,
                    "a texture, an rgb colour or a float",
                    v.expect("present"),
                ))
            }
        }
    }

    /// A scalar texture (roughness …), read by the model with [`Texture::eval_1`]: a `<float>`
    /// (or `<integer>`), a nested `<texture>` or a `<ref>` to one. A plain number becomes a
    /// [`ConstantTexture`], which [`Texture::constant`] reports. An `<rgb>` is refused: a
    /// scalar parameter takes one number (Mitsuba 3 would silently average the channels).
    pub fn float_texture(&mut self, name: &str, default: f32) -> Result<Arc<dyn Texture>> {
        Ok(self
            .float_texture_opt(name)?
            .unwrap_or_else(|| Arc::new(ConstantTexture(Vec3::splat(default)))))
    }

    pub fn float_texture_opt(&mut self, name: &str) -> Result<Option<Arc<dyn Texture>>> {
        let Some(e) = self.find(name) else {
            return Ok(None);
        };
        e.used = true;
        let number = match e.value.as_ref() {
            Some(Value::Object(Object {
                value: ObjectValue::Texture(t),
                ..
            })) => return Ok(Some(t.clone())),
            Some(Value::Float(f)) => *f,
            Some(Value::Int(i)) => *i as f64,
            other => {
                let found = other.map_or("nothing", Value::type_name);
                let hint = if found == "rgb" {
                    " (a scalar parameter takes one number)"
                } else {
                    ""
                };
                return Err(self.error(
                    name,
                    format!("expected a float or a texture, found {found}{hint}"),
                ));
            }
        };
        let number = to_f32(number).map_err(|m| self.error(name, m))?;
        Ok(Some(Arc::new(ConstantTexture(Vec3::splat(number)))))
    }

    /// Whether the parameter `name` was given as a texture object (nested or `<ref>`).
    pub fn is_texture(&self, name: &str) -> bool {
        self.entries.iter().any(|e| {
            e.name.as_deref() == Some(name)
                && matches!(
                    e.value,
                    Some(Value::Object(Object {
                        value: ObjectValue::Texture(_),
                        ..
                    }))
                )
        })
    }

    /// Takes every child object (named or not) with the given tag, in file order.
    pub fn take_objects(&mut self, tag: &str) -> Vec<(Option<String>, Object)> {
        let mut out = Vec::new();
        for e in &mut self.entries {
            if matches!(&e.value, Some(Value::Object(o)) if o.tag == tag) {
                e.used = true;
                if let Some(Value::Object(o)) = e.value.take() {
                    out.push((e.name.clone(), o));
                }
            }
        }
        self.entries
            .retain(|e| e.value.is_some() || !e.used || e.name.is_some());
        out
    }

    /// At most one child object of a tag; more than one is an error.
    pub fn take_object(&mut self, tag: &str) -> Result<Option<Object>> {
        let mut objs = self.take_objects(tag);
        if objs.len() > 1 {
            let second = &objs[1].1;
            return Err(Error::at(
                &second.pos,
                format!("{} takes at most one <{tag}>", self.element()),
            ));
        }
        Ok(objs.pop().map(|(_, o)| o))
    }

    /// The child BSDFs, in file order.
    pub fn bsdfs(&mut self) -> Vec<(Option<String>, SrcPos, Arc<dyn Bsdf>)> {
        self.note("<bsdf>");
        self.take_objects("bsdf")
            .into_iter()
            .filter_map(|(n, o)| match o.value {
                ObjectValue::Bsdf(b) => Some((n, o.pos, b)),
                _ => None,
            })
            .collect()
    }

    /// A child object of another crate's type (film, sampler, rfilter …).
    pub fn take_other<T: Any + Send + Sync>(&mut self, tag: &str) -> Result<Option<(T, SrcPos)>> {
        self.note(&format!("<{tag}>"));
        match self.take_object(tag)? {
            None => Ok(None),
            Some(o) => match o.value {
                ObjectValue::Other(b) => match b.downcast::<T>() {
                    Ok(t) => Ok(Some((*t, o.pos))),
                    Err(_) => Err(Error::at(
                        &o.pos,
                        format!("<{tag}> is not allowed in {}", self.element()),
                    )),
                },
                _ => Err(Error::at(
                    &o.pos,
                    format!("<{tag}> is not allowed in {}", self.element()),
                )),
            },
        }
    }

    pub fn take_emitter(&mut self) -> Result<Option<(Box<dyn Emitter>, SrcPos)>> {
        self.note("<emitter>");
        match self.take_object("emitter")? {
            Some(Object {
                value: ObjectValue::Emitter(e),
                pos,
                ..
            }) => Ok(Some((e, pos))),
            Some(o) => Err(Error::at(&o.pos, "expected an emitter")),
            None => Ok(None),
        }
    }

    /// Fails on the first entry no plugin read: a misspelt or unsupported parameter or child.
    pub fn finish(self) -> Result<()> {
        for e in &self.entries {
            if e.used {
                continue;
            }
            let what = match (&e.name, &e.value) {
                (Some(n), Some(v)) => format!("parameter '{n}' ({})", v.type_name()),
                (None, Some(Value::Object(o))) => {
                    format!("child <{} type=\"{}\">", o.tag, o.plugin)
                }
                _ => "entry".into(),
            };
            let supported = if self.queried.is_empty() {
                "none".to_string()
            } else {
                self.queried.join(", ")
            };
            return Err(Error::at(
                &e.pos,
                format!(
                    "{} does not support the {what}; supported: {supported}",
                    self.element()
                ),
            ));
        }
        Ok(())
    }
}

/// A number of the scene file as the f32 luz computes with: a finite f64 beyond ±3.4e38 would
/// become ±∞ (a radius of 1e39 is finite in f64, infinite in f32), so it is refused.
pub fn to_f32(v: f64) -> std::result::Result<f32, String> {
    if !v.is_finite() {
        return Err(format!("{v} is not a finite number"));
    }
    // Rounding to f32 maps values just above f32::MAX (below the halfway point to 2^128) to
    // f32::MAX; what rounds to infinity is refused.
    let f = v as f32;
    if !f.is_finite() {
        return Err(format!(
            "{v:e} overflows float32 (luz computes in single precision; the largest magnitude is {:e})",
            f32::MAX
        ));
    }
    Ok(f)
}

/// Input files: the most bytes luz reads into memory from one XML file (scene or include).
pub const MAX_XML_BYTES: u64 = 256 << 20;
/// The most bytes of one mesh file (OBJ, PLY): meshes index vertices with u32 anyway.
pub const MAX_MESH_BYTES: u64 = 4 << 30;
/// The most bytes of one image file (EXR, PNG, JPEG) and of one `.spd` spectrum file.
pub const MAX_IMAGE_BYTES: u64 = 4 << 30;
pub const MAX_SPD_BYTES: u64 = 16 << 20;

/// `size` bytes for messages ("12.5 MiB").
pub fn show_bytes(size: u64) -> String {
    if size < 1 << 10 {
        format!("{size} bytes")
    } else if size < 1 << 20 {
        format!("{:.1} KiB", size as f64 / 1024.0)
    } else if size < 1 << 30 {
        format!("{:.1} MiB", size as f64 / (1u64 << 20) as f64)
    } else {
        format!("{:.1} GiB", size as f64 / (1u64 << 30) as f64)
    }
}

/// Checks, before opening it, that `path` is a regular file of at most `max` bytes: a
/// directory, a FIFO (opening would block), a device (`/dev/zero` never ends) or a socket is
/// refused with what it is. `what` names the file in messages ("mesh file"). Returns its size.
pub fn check_input_file(path: &Path, what: &str, max: u64) -> std::result::Result<u64, String> {
    let shown = path.display();
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read {what} '{shown}': {e}"))?;
    let ft = meta.file_type();
    if ft.is_dir() {
        return Err(format!("{what} '{shown}' is a directory, not a file"));
    }
    if !ft.is_file() {
        return Err(format!(
            "{what} '{shown}' is not a regular file ({}); luz reads only regular files",
            file_kind(&ft)
        ));
    }
    if meta.len() > max {
        return Err(format!(
            "{what} '{shown}' is {} ({} bytes); luz reads {what}s of at most {}",
            show_bytes(meta.len()),
            meta.len(),
            show_bytes(max)
        ));
    }
    Ok(meta.len())
}

/// What a file that is neither a regular file nor a directory is, for messages.
fn file_kind(ft: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_fifo() {
            return "a FIFO";
        }
        if ft.is_char_device() {
            return "a character device";
        }
        if ft.is_block_device() {
            return "a block device";
        }
        if ft.is_socket() {
            return "a socket";
        }
    }
    let _ = ft;
    "not a file"
}

/// Reads a file checked by [`check_input_file`]; reads at most `max` bytes even if the file
/// grows after the check.
pub fn read_input_file(path: &Path, what: &str, max: u64) -> std::result::Result<Vec<u8>, String> {
    use std::io::Read;
    let size = check_input_file(path, what, max)?;
    let shown = path.display();
    let file =
        std::fs::File::open(path).map_err(|e| format!("cannot open {what} '{shown}': {e}"))?;
    let mut bytes = Vec::with_capacity(size as usize);
    file.take(max + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("cannot read {what} '{shown}': {e}"))?;
    if bytes.len() as u64 > max {
        return Err(format!(
            "{what} '{shown}' grew beyond {} while it was read",
            show_bytes(max)
        ));
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pos(line: u32) -> SrcPos {
        SrcPos {
            file: "test.xml".into(),
            line,
            col: 3,
        }
    }

    fn props() -> Props {
        Props::new("bsdf", "diffuse", pos(1), Path::new("."))
    }

    #[test]
    fn reads_values_and_reports_unused_with_position() {
        let mut p = props();
        p.insert("reflectance", Value::Rgb(Vec3::new(0.1, 0.2, 0.3)), pos(2))
            .unwrap();
        p.insert("reflectanse", Value::Float(0.5), pos(3)).unwrap();
        assert_eq!(
            p.rgb("reflectance", Vec3::ZERO).unwrap(),
            Vec3::new(0.1, 0.2, 0.3)
        );
        let err = p.finish().unwrap_err().to_string();
        assert!(err.starts_with("test.xml:3:3:"), "{err}");
        assert!(
            err.contains("'reflectanse'") && err.contains("supported: reflectance"),
            "{err}"
        );
    }

    #[test]
    fn type_mismatch_and_duplicates_are_errors() {
        let mut p = props();
        p.insert("alpha", Value::Str("x".into()), pos(4)).unwrap();
        let e = p.float("alpha", 0.1).unwrap_err().to_string();
        assert!(
            e.contains("test.xml:4:3") && e.contains("expected a float, found string"),
            "{e}"
        );
        let e = p
            .insert("alpha", Value::Float(1.0), pos(5))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("given twice") && e.contains("test.xml:4:3"),
            "{e}"
        );
    }

    #[test]
    fn integers_are_floats_but_not_the_reverse() {
        let mut p = props();
        p.insert("a", Value::Int(3), pos(2)).unwrap();
        p.insert("b", Value::Float(3.5), pos(3)).unwrap();
        assert_eq!(p.float("a", 0.0).unwrap(), 3.0);
        assert!(p.int("b", 0).is_err());
    }

    #[test]
    fn float_textures_take_numbers_and_textures_only() {
        struct Ramp;
        impl Texture for Ramp {
            fn eval(&self, uv: glam::Vec2) -> crate::Rgb {
                Vec3::splat(uv.x)
            }
            fn eval_1(&self, uv: glam::Vec2) -> f32 {
                uv.x
            }
            fn mean(&self) -> crate::Rgb {
                Vec3::splat(0.5)
            }
            fn max(&self) -> f32 {
                1.0
            }
        }
        let mut p = props();
        p.insert("a", Value::Float(0.25), pos(2)).unwrap();
        p.insert("b", Value::Int(2), pos(3)).unwrap();
        let obj = Object {
            tag: "texture".into(),
            plugin: "ramp".into(),
            pos: pos(4),
            value: ObjectValue::Texture(Arc::new(Ramp)),
        };
        p.insert_object(Some("c"), obj).unwrap();
        p.insert("d", Value::Rgb(Vec3::new(0.1, 0.2, 0.3)), pos(5))
            .unwrap();
        p.insert("e", Value::Str("0.1".into()), pos(6)).unwrap();
        p.insert("f", Value::Float(f64::INFINITY), pos(7)).unwrap();
        let uv = glam::Vec2::new(0.75, 0.5);
        let a = p.float_texture("a", 0.1).unwrap();
        assert_eq!(
            (a.eval_1(uv), a.constant()),
            (0.25, Some(Vec3::splat(0.25)))
        );
        assert_eq!(p.float_texture("b", 0.1).unwrap().eval_1(uv), 2.0);
        assert!(p.is_texture("c") && !p.is_texture("a") && !p.is_texture("zz"));
        let c = p.float_texture("c", 0.1).unwrap();
        assert_eq!((c.eval_1(uv), c.constant()), (0.75, None));
        assert_eq!(p.float_texture("zz", 0.1).unwrap().eval_1(uv), 0.1);
        for (name, line, found) in [("d", 5, "found rgb"), ("e", 6, "found string")] {
            let e = p.float_texture(name, 0.1).err().unwrap().to_string();
            assert!(
                e.starts_with(&format!("test.xml:{line}:3:"))
                    && e.contains(&format!("expected a float or a texture, {found}")),
                "{e}"
            );
        }
        let e = p.float_texture("f", 0.1).err().unwrap().to_string();
        assert!(
            e.contains("test.xml:7:3") && e.contains("not a finite number"),
            "{e}"
        );
        p.finish().unwrap();
    }

    #[test]
    fn choice_lists_what_is_supported() {
        let mut p = props();
        p.insert("fov_axis", Value::Str("z".into()), pos(2))
            .unwrap();
        let e = p
            .choice("fov_axis", "x", &["x", "y"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("expected one of: x, y"), "{e}");
    }
}
