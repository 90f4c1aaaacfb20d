//! Thin layer over roxmltree: positions, element iteration, id lookups.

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
        Ok(Doc { doc, file })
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
