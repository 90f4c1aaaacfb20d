//! File resolution: `<include>`, `<path>` folders, the folders plugin file names resolve in,
//! and `<alias>` (another id for an object), as Mitsuba's parser and `FileResolver` do.

use crate::Loader;
use crate::assembly::Target;
use crate::limits::{MAX_INCLUDE_DEPTH, MAX_INCLUDES, read_xml, shorten};
use crate::objects::{OBJECT_TAGS, PROPERTY_TAGS, share};
use crate::xml::{self, Doc, Node};
use luz_core::props::{Error, MAX_XML_BYTES, Result, SrcPos, check_input_file};
use std::path::{Path, PathBuf};

impl Loader<'_, '_> {
    /// The folder of `<path value="…">`: relative to this file's directory if it exists there,
    /// else found through `resolver` (Mitsuba 3.9.1); it must exist.
    pub(crate) fn path_folder(&mut self, c: Node, resolver: &[PathBuf]) -> Result<PathBuf> {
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

    /// The folders of the scene file's `<path>` elements, where plugin file names resolve
    /// (Mitsuba builds plugins after parsing, so every `<path>` of the scene file counts, the
    /// last one first, then the scene's directory). `<path>`s of included files do not.
    pub(crate) fn plugin_paths(&mut self, root: Node) -> Result<()> {
        let mut resolver = self.st.resolver.clone();
        for c in xml::elements(root).filter(|c| c.tag_name().name() == "path") {
            let dir = self.path_folder(c, &resolver)?;
            resolver.insert(0, dir);
        }
        self.st.plugin_dirs = resolver;
        Ok(())
    }

    /// `<include filename="…" [name="…"]/>`: the file is found relative to the including
    /// file's directory first, then through Mitsuba's resolver. Its root is a `<scene>`, whose
    /// children become children of the element the include is in, or a single object element
    /// (then a child named by the include's `name`). Its positions appear in its errors.
    pub(crate) fn include(&mut self, n: Node, target: Target) -> Result<()> {
        self.check_attrs(n, &["filename", "name"])?;
        let file = self.required(n, "filename")?;
        let name = self.attr(n, "name")?;
        let mut search = vec![self.file_dir.clone()];
        search.extend(self.st.resolver.iter().cloned());
        let Some(path) = resolve(&file, &search) else {
            return Err(self.err(
                n,
                format!(
                    "<include filename=\"{}\">: file not found (looked in {})",
                    shorten(&file),
                    list_dirs(&search)
                ),
            ));
        };
        let shown = shorten(&file);
        check_input_file(&path, "included file", MAX_XML_BYTES)
            .map_err(|m| self.err(n, format!("<include filename=\"{shown}\">: {m}")))?;
        if self.st.includes.len() > MAX_INCLUDE_DEPTH {
            return Err(self.err(
                n,
                format!(
                    "<include filename=\"{shown}\">: includes nested {} deep; luz follows at most {MAX_INCLUDE_DEPTH} levels of <include>",
                    self.st.includes.len()
                ),
            ));
        }
        self.st.include_count += 1;
        if self.st.include_count > MAX_INCLUDES {
            return Err(self.err(
                n,
                format!(
                    "<include filename=\"{shown}\">: include number {} of this load; luz reads at most {MAX_INCLUDES} included files per scene (repeats counted)",
                    self.st.include_count
                ),
            ));
        }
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
        let at = self.pos(n);
        let text = read_xml(&path, "included file").map_err(|e| {
            if e.pos.is_some() {
                included_from(e, &at)
            } else {
                self.err(n, format!("<include filename=\"{shown}\">: {}", e.msg))
            }
        })?;
        self.st.read_file(&canon);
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
    pub(crate) fn included_root(&mut self, name: Option<String>, target: Target) -> Result<()> {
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

    /// `<alias id="a" as="b"/>`: `b` names the object `a` (defined before, in any file) from
    /// here on; `b` must be a new id (Mitsuba 3.9.1).
    pub(crate) fn alias(&mut self, n: Node) -> Result<()> {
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
        if let Some(e) = self.st.extent.get(&id).copied() {
            self.st.extent.insert(to.clone(), e);
        }
        if let Some((p, tag, plugin, v)) = self.st.named.get(&id) {
            let entry = (p.clone(), tag.clone(), plugin.clone(), share(v));
            self.st.named.insert(to.clone(), entry);
        }
        self.st.ids.insert(to, src);
        Ok(())
    }

    /// The folder an element's `<string name="filename">` resolves in: the first of Mitsuba's
    /// plugin folders (`State::plugin_dirs`) holding the file, else the scene's directory.
    pub(crate) fn plugin_dir(&mut self, n: Node) -> Result<PathBuf> {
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
}

/// The directory of a file ("." for a bare file name).
pub(crate) fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Mitsuba's `FileResolver::resolve`: an absolute name as it is, else the first folder of
/// `dirs` in which it exists.
pub(crate) fn resolve(name: &str, dirs: &[PathBuf]) -> Option<PathBuf> {
    let p = Path::new(name);
    if p.is_absolute() {
        return p.exists().then(|| p.to_path_buf());
    }
    dirs.iter().map(|d| d.join(p)).find(|c| c.exists())
}

/// Folders for messages, without repeats.
pub(crate) fn list_dirs(dirs: &[PathBuf]) -> String {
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
pub(crate) fn included_from(mut e: Error, at: &SrcPos) -> Error {
    e.msg
        .push_str(&format!("\n  (in the file included at {at})"));
    e
}
