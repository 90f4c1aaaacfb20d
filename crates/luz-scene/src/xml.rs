//! Thin layer over roxmltree: positions, element iteration, id lookups.

use crate::limits::MAX_XML_DEPTH;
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
        let doc = roxmltree::Document::parse(text).map_err(|e| {
            let p = e.pos();
            Error::at(
                &SrcPos {
                    file: file.clone(),
                    line: p.row,
                    col: p.col,
                },
                format!("malformed XML: {e}"),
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
