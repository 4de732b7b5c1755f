//! A small owned XML element tree that keeps every element's file, line and column, so that
//! the formats' readers can name where something is after xacro has expanded macros and
//! includes; and the bounded reading of a description file into it.

use crate::error::{ImportError, Place};
use std::path::Path;
use std::sync::Arc;

/// The largest description file read, in bytes (64 MiB, as a model file).
pub const MAX_FILE_BYTES: u64 = 64 * 1024 * 1024;

/// The most elements a parsed file may have.
const MAX_NODES: u32 = 4_000_000;

/// Where an element starts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Pos {
    /// The file.
    pub file: Arc<str>,
    /// 1-based line.
    pub line: usize,
    /// 1-based column.
    pub column: usize,
}

impl Pos {
    /// As a [`Place`] for errors and findings.
    pub fn place(&self) -> Place {
        Place {
            file: self.file.to_string(),
            line: self.line,
            column: self.column,
        }
    }
}

/// An element: its name (without namespace prefix, but `xacro:` elements keep a `xacro:`
/// prefix), attributes in order, children and text.
#[derive(Debug, Clone)]
pub struct Elem {
    /// The tag name; `xacro:NAME` for elements of the xacro namespace.
    pub name: String,
    /// Attributes, in file order.
    pub attrs: Vec<(String, String)>,
    /// Child elements and text, in order.
    pub children: Vec<Node>,
    /// Where the element starts.
    pub pos: Pos,
}

/// A child of an element.
#[derive(Debug, Clone)]
pub enum Node {
    /// An element.
    Elem(Elem),
    /// Text (comments are dropped).
    Text(String),
}

impl Elem {
    /// The attribute `name`.
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }

    /// The child elements.
    pub fn elems(&self) -> impl Iterator<Item = &Elem> {
        self.children.iter().filter_map(|c| match c {
            Node::Elem(e) => Some(e),
            Node::Text(_) => None,
        })
    }

    /// The child elements named `name`.
    pub fn all<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Elem> + 'a {
        self.elems().filter(move |e| e.name == name)
    }

    /// The elements whose geometry describes the link: its `<collision>`s, else its
    /// `<visual>`s (URDF and SDF alike).
    pub fn geometry_sources(&self) -> Vec<&Elem> {
        let collisions: Vec<&Elem> = self.all("collision").collect();
        if collisions.is_empty() {
            self.all("visual").collect()
        } else {
            collisions
        }
    }

    /// The first child element named `name`.
    pub fn child(&self, name: &str) -> Option<&Elem> {
        self.elems().find(|e| e.name == name)
    }

    /// The element's text, trimmed (the text of its direct text children).
    pub fn text(&self) -> String {
        let mut s = String::new();
        for c in &self.children {
            if let Node::Text(t) = c {
                s.push_str(t);
            }
        }
        s.trim().to_string()
    }

    /// The text of child `name`, trimmed.
    pub fn child_text(&self, name: &str) -> Option<String> {
        self.child(name).map(Elem::text)
    }

    /// A located error at this element.
    pub fn error(&self, message: impl Into<String>, hint: impl Into<String>) -> ImportError {
        ImportError::at(self.pos.place(), message, hint)
    }
}

/// Reads a description file, bounded, through the project's one reader of input files.
pub fn read_file(path: &Path) -> Result<String, ImportError> {
    quasistatic_files::read_text(path, "a robot description", MAX_FILE_BYTES).map_err(|source| {
        ImportError::Io {
            path: path.display().to_string(),
            source,
        }
    })
}

/// Parses `text` (named `file` in messages) into an element tree.
pub fn parse(text: &str, file: &str) -> Result<Elem, ImportError> {
    let options = roxmltree::ParsingOptions {
        allow_dtd: true,
        nodes_limit: MAX_NODES,
        ..roxmltree::ParsingOptions::default()
    };
    let doc = roxmltree::Document::parse_with_options(text, options).map_err(|e| {
        let p = e.pos();
        ImportError::Xml {
            place: Place {
                file: file.to_string(),
                line: p.row as usize,
                column: p.col as usize,
            },
            message: e.to_string(),
            hint: "fix the XML at this position (an unclosed tag, a stray `<` or `&`, a quote missing around an attribute)".into(),
        }
    })?;
    let file: Arc<str> = Arc::from(file);
    Ok(convert(&doc, doc.root_element(), &file))
}

fn is_xacro(ns: Option<&str>) -> bool {
    ns.is_some_and(|n| n.contains("xacro"))
}

fn convert(doc: &roxmltree::Document, node: roxmltree::Node, file: &Arc<str>) -> Elem {
    let tag = node.tag_name();
    let name = if is_xacro(tag.namespace()) {
        format!("xacro:{}", tag.name())
    } else {
        tag.name().to_string()
    };
    let p = doc.text_pos_at(node.range().start);
    let attrs = node
        .attributes()
        .map(|a| (a.name().to_string(), a.value().to_string()))
        .collect();
    let mut children = Vec::new();
    for c in node.children() {
        if c.is_element() {
            children.push(Node::Elem(convert(doc, c, file)));
        } else if c.is_text()
            && let Some(t) = c.text()
        {
            children.push(Node::Text(t.to_string()));
        }
    }
    Elem {
        name,
        attrs,
        children,
        pos: Pos {
            file: file.clone(),
            line: p.row as usize,
            column: p.col as usize,
        },
    }
}

/// Parses a list of `n` numbers separated by blanks (`xyz="0 0.1 0"`), at `e` for errors.
pub fn numbers(e: &Elem, what: &str, text: &str, n: usize) -> Result<Vec<f64>, ImportError> {
    let values: Result<Vec<f64>, _> = text.split_whitespace().map(str::parse::<f64>).collect();
    match values {
        Ok(v) if v.len() == n && v.iter().all(|x| x.is_finite()) => Ok(v),
        _ => Err(e.error(
            format!(
                "`{what}` of <{}> should be {n} finite numbers, not `{}`",
                e.name,
                quasistatic_files::source::quote(text, 60)
            ),
            format!("write {n} numbers separated by spaces"),
        )),
    }
}

/// Parses one number, at `e` for errors.
pub fn number(e: &Elem, what: &str, text: &str) -> Result<f64, ImportError> {
    numbers(e, what, text, 1).map(|v| v[0])
}

/// The attribute `name` of `e` as one number, if present.
pub fn attr_number(e: &Elem, name: &str) -> Result<Option<f64>, ImportError> {
    e.attr(name).map(|t| number(e, name, t)).transpose()
}
