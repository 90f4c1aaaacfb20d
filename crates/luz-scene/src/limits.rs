//! The loader's limits on hostile or broken input: every one is an error at a file:line:col (or
//! naming the file), documented in README `## Limits`. They bound the loader's time, memory and
//! stack whatever a scene file holds.

use luz_core::props::{Error, MAX_XML_BYTES, Result, SrcPos, read_input_file};
use std::path::Path;
use std::sync::Arc;

/// The deepest element nesting of one XML file. The loader recurses once per nested object, so
/// this bounds its stack: a few thousand nested `<bsdf>`s would otherwise overflow it. Real
/// scenes nest a handful of levels (scene › shape › bsdf › bsdf › texture).
pub(crate) const MAX_XML_DEPTH: usize = 256;
/// XML nodes (elements, text, comments) of one file: roxmltree keeps ~80 bytes a node, so a
/// 256 MiB file of empty elements would take gigabytes; 4·10⁶ nodes is ~300 MB, and a scene of
/// 10⁵ shapes has ~10⁶.
pub(crate) const MAX_XML_NODES: u32 = 4_000_000;

/// The deepest nesting of objects, counting `<ref>`s (an object referring to an object nested
/// 64 deep is 65 deep): the renderer recurses through nested BSDFs and textures on every
/// sample, on threads with 2 MiB stacks. Wrappers stack a few levels in practice
/// (`twosided(mask(normalmap(…)))`); 64 leaves ample room and keeps that recursion a few KiB.
pub(crate) const MAX_OBJECT_DEPTH: usize = 64;

/// The most objects in an object's tree, counting each `<ref>` use in full: a `blendbsdf` of
/// two `<ref>`s to the same BSDF, repeated per level, evaluates both children per sample and
/// doubles its work each level (2^64 at the depth limit). 10⁴ is far above real material trees.
pub(crate) const MAX_OBJECT_TREE: u64 = 10_000;

/// The deepest `<include>` chain (the scene file is level 0).
pub(crate) const MAX_INCLUDE_DEPTH: usize = 32;

/// The most `<include>`s read in one load, counting repeats: a file including its child twice
/// per level reads 2^30 files at 30 levels otherwise.
pub(crate) const MAX_INCLUDES: usize = 1000;

/// The longest attribute value after `$name` substitution: defaults that double by
/// substitution (`a1 = "$a0$a0"` …) reach 2^40 bytes in 40 lines otherwise.
pub(crate) const MAX_VALUE_BYTES: usize = 1 << 20;

/// The most bytes all substitutions of one load may produce (a 1 MiB value used many times).
pub(crate) const MAX_SUBSTITUTED_BYTES: usize = 64 << 20;

/// How many characters of a value a message shows.
const SHOWN_CHARS: usize = 100;

/// `s` for a message: whole if short, else its first 100 characters and its length.
pub(crate) fn shorten(s: &str) -> String {
    match s.char_indices().nth(SHOWN_CHARS) {
        None => s.to_string(),
        Some((i, _)) => format!("{}… ({} bytes)", &s[..i], s.len()),
    }
}

/// The longest message the loader gives: a safety net for names (tags, attribute names) that
/// a message quotes without [`shorten`].
const MAX_MESSAGE_BYTES: usize = 4096;

/// `msg`, cut to its first [`MAX_MESSAGE_BYTES`] if longer.
pub(crate) fn cap_message(msg: String) -> String {
    if msg.len() <= MAX_MESSAGE_BYTES {
        return msg;
    }
    let mut end = MAX_MESSAGE_BYTES;
    while !msg.is_char_boundary(end) {
        end -= 1;
    }
    format!("{}… (message of {} bytes cut)", &msg[..end], msg.len())
}

/// Reads an XML file (scene or include): a regular file of at most [`MAX_XML_BYTES`], in UTF-8
/// (else an error at the line:col of the first invalid byte). `what` names it in messages.
pub(crate) fn read_xml(path: &Path, what: &str) -> Result<String> {
    let bytes = read_input_file(path, what, MAX_XML_BYTES).map_err(Error::new)?;
    String::from_utf8(bytes).map_err(|e| {
        let bytes = e.as_bytes();
        let at = e.utf8_error().valid_up_to();
        let (line, col) = line_col(&bytes[..at]);
        Error::at(
            &SrcPos {
                file: Arc::from(path.display().to_string()),
                line,
                col,
            },
            format!(
                "{what} is not valid UTF-8: byte 0x{:02x} at offset {at} (XML scene files are UTF-8 text)",
                bytes[at]
            ),
        )
    })
}

/// The 1-based line and column just after `prefix` (valid UTF-8), columns in characters.
fn line_col(prefix: &[u8]) -> (u32, u32) {
    let text = std::str::from_utf8(prefix).unwrap_or("");
    let line = 1 + text.matches('\n').count();
    let last = text.rfind('\n').map_or(text, |i| &text[i + 1..]);
    (line as u32, 1 + last.chars().count() as u32)
}
