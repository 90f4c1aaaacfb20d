//! Thin layer over roxmltree: positions, element iteration, id lookups.

use crate::limits::{self, MAX_XML_DEPTH, MAX_XML_NODES};
use luz_core::props::{Error, Result, SrcPos};
use std::sync::Arc;

pub type Node<'a, 'i> = roxmltree::Node<'a, 'i>;

pub struct Doc<'i> {
    doc: roxmltree::Document<'i>,
    file: Arc<str>,
}

impl<'i> Doc<'i> {
    pub fn parse(text: &'i str, file: &str) -> Result<Self> {
        let file: Arc<str> = file.into();
        let options = roxmltree::ParsingOptions {
            nodes_limit: MAX_XML_NODES,
            ..roxmltree::ParsingOptions::default()
        };
        let doc = roxmltree::Document::parse_with_options(text, options).map_err(|e| {
            if let roxmltree::Error::NodesLimitReached = e {
                // roxmltree does not say where: the file as a whole is too large.
                return Error::new(format!(
                    "{file}: the file holds more than {MAX_XML_NODES} XML nodes (elements, text, comments); luz reads at most {MAX_XML_NODES} per file"
                ));
            }
            let p = e.pos();
            let (line, col, msg) = match e {
                // roxmltree places these at 1:1; the problem is where the text ends.
                roxmltree::Error::UnexpectedEndOfStream | roxmltree::Error::UnclosedRootNode => {
                    let (line, col) = end_pos(text);
                    let root = first_tag(text).map_or(String::new(), |t| format!(" <{t}>"));
                    (
                        line,
                        col,
                        format!(
                            "malformed XML: the file ends before the root element{root} is closed (is it truncated?)"
                        ),
                    )
                }
                roxmltree::Error::NoRootNode => {
                    let (line, col) = end_pos(text);
                    (line, col, "malformed XML: the file has no root element".into())
                }
                e => (p.row, p.col, format!("malformed XML: {e}")),
            };
            Error::at(
                &SrcPos {
                    file: file.clone(),
                    line,
                    col,
                },
                limits::cap_message(msg),
            )
        })?;
        let doc = Doc { doc, file };
        doc.check_depth()?;
        Ok(doc)
    }

    /// Refuses elements nested deeper than [`MAX_XML_DEPTH`] (the loader recurses per level),
    /// at the first such element; walks the tree without recursion.
    fn check_depth(&self) -> Result<()> {
        // Nodes come in document order, each after its parent: one pass, no recursion.
        let mut depths: Vec<usize> = Vec::new();
        for n in self.doc.root().descendants() {
            let i = n.id().get() as usize;
            let parent = n.parent().map_or(0, |p| {
                depths.get(p.id().get() as usize).copied().unwrap_or(0)
            });
            let depth = parent + usize::from(n.is_element());
            if depths.len() <= i {
                depths.resize(i + 1, 0);
            }
            depths[i] = depth;
            if depth > MAX_XML_DEPTH {
                return Err(Error::at(
                    &self.pos(n),
                    format!(
                        "<{}> is nested {depth} elements deep; luz reads at most {MAX_XML_DEPTH} levels of nested elements",
                        n.tag_name().name()
                    ),
                ));
            }
        }
        Ok(())
    }

    pub fn root(&self) -> Node<'_, 'i> {
        self.doc.root_element()
    }

    pub fn pos(&self, n: Node) -> SrcPos {
        let p = self.doc.text_pos_at(n.range().start);
        SrcPos {
            file: self.file.clone(),
            line: p.row,
            col: p.col,
        }
    }

    pub fn descendants_with_id<'s>(
        &'s self,
        id: &'s str,
    ) -> impl Iterator<Item = Node<'s, 'i>> + 's {
        self.doc
            .descendants()
            .filter(move |d| d.is_element() && d.attribute("id") == Some(id))
    }

    pub fn precedes(&self, a: Node, b: Node) -> bool {
        a.range().start < b.range().start
    }
}

/// Child elements (comments and text skipped).
pub fn elements<'a, 'i>(n: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    n.children().filter(|c| c.is_element())
}

/// The line and column just after the last character of `text`.
fn end_pos(text: &str) -> (u32, u32) {
    let line = 1 + text.matches('\n').count();
    let last = text.rfind('\n').map_or(text, |i| &text[i + 1..]);
    (line as u32, 1 + last.chars().count() as u32)
}

/// The name of the first element of `text` (skipping `<?…?>`, `<!…>`), for messages.
fn first_tag(text: &str) -> Option<String> {
    let mut rest = text;
    while let Some(i) = rest.find('<') {
        rest = &rest[i + 1..];
        if rest.starts_with('?') || rest.starts_with('!') {
            continue;
        }
        let end = rest
            .find(|c: char| c.is_whitespace() || c == '>' || c == '/')
            .unwrap_or(rest.len());
        return (end > 0).then(|| limits::shorten(&rest[..end]));
    }
    None
}
