//! xacro: the expansion of a ROS xacro file into plain URDF: properties (values and blocks),
//! macros with parameters (defaults, `*block` and `**blocks`, `^` forwarding), math in `${}`,
//! `xacro:if`/`unless`, `xacro:arg` and `$(arg)`, includes with `$(find pkg)` resolved
//! through a package map (or a `package.xml` near the file), `xacro:element`/`attribute`.

pub mod eval;

use crate::elem::{self, Elem, Node, Pos};
use crate::error::ImportError;
use eval::{Scope, Value};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::rc::Rc;

/// The deepest macro calls and includes nest.
const MAX_DEPTH: usize = 64;
/// The most elements an expansion may produce.
const MAX_ELEMENTS: usize = 2_000_000;

/// What the expansion needs from outside the file.
#[derive(Debug, Clone, Default)]
pub struct XacroSettings {
    /// `xacro:arg` values given by the user (`--arg NAME=VALUE`).
    pub args: BTreeMap<String, String>,
    /// Package directories for `$(find pkg)` (`--package NAME=DIR`).
    pub packages: BTreeMap<String, PathBuf>,
}

#[derive(Debug, Clone)]
enum Prop {
    Text(String),
    Block(Rc<Vec<Node>>),
}

#[derive(Debug)]
struct Param {
    name: String,
    default: Option<String>,
    /// 0: a value, 1: `*block` (one element), 2: `**blocks` (an element's children).
    block: u8,
}

#[derive(Debug)]
struct Macro {
    params: Vec<Param>,
    body: Rc<Vec<Node>>,
}

/// Expands `root`, the root element of the file at `path`.
/// A file expanded, with what its expansion left out: the includes of packages that are not
/// found (a sensor's or a simulator's description, which the mechanism does not need) and the
/// calls of macros that only such an include could define, each with its element and why.
pub struct Expanded {
    /// The expanded robot.
    pub root: Elem,
    /// The elements left out, for the diagnosis.
    pub skipped: Vec<(Elem, String)>,
    /// The packages whose includes were left out.
    pub missing: Vec<String>,
}

/// Expands the xacro file `root` (read from `path`).
pub fn expand(root: &Elem, path: &Path, settings: &XacroSettings) -> Result<Expanded, ImportError> {
    let mut x = Expander {
        scopes: vec![HashMap::new()],
        macros: HashMap::new(),
        args: settings.args.clone().into_iter().collect(),
        // A package directory given relative to the working directory stays so: `$(find
        // pkg)/urdf/x.xacro` in an included file must not be read relative to that file.
        packages: settings
            .packages
            .iter()
            .map(|(name, dir)| {
                let dir = std::path::absolute(dir).unwrap_or_else(|_| dir.clone());
                (name.clone(), dir)
            })
            .collect(),
        depth: 0,
        elements: 0,
        dirs: vec![path.parent().map(Path::to_path_buf).unwrap_or_default()],
        evaluating: 0,
        skipped: Vec::new(),
        missing: Vec::new(),
    };
    let mut children = Vec::new();
    x.nodes(&root.children, &mut children)?;
    let mut out = Elem {
        name: root.name.clone(),
        attrs: Vec::new(),
        children,
        pos: root.pos.clone(),
    };
    for (k, v) in &root.attrs {
        let v = x.subst(v, &root.pos)?;
        out.attrs.push((k.clone(), v));
    }
    let mut missing = x.missing;
    missing.sort();
    missing.dedup();
    Ok(Expanded {
        root: out,
        skipped: x.skipped,
        missing,
    })
}

struct Expander {
    scopes: Vec<HashMap<String, Prop>>,
    macros: HashMap<String, Rc<Macro>>,
    args: HashMap<String, String>,
    packages: BTreeMap<String, PathBuf>,
    depth: usize,
    elements: usize,
    dirs: Vec<PathBuf>,
    evaluating: usize,
    /// Elements left out, with why (see [`Expanded::skipped`]).
    skipped: Vec<(Elem, String)>,
    /// The packages whose includes were left out, for the calls of their macros.
    missing: Vec<String>,
}

struct Lookup<'a>(&'a mut Expander, &'a Pos);

impl Scope for Lookup<'_> {
    fn lookup(&mut self, name: &str) -> Result<Value, String> {
        let prop = self
            .0
            .scopes
            .iter()
            .rev()
            .find_map(|s| s.get(name).cloned());
        match prop {
            Some(Prop::Text(t)) => {
                self.0.evaluating += 1;
                if self.0.evaluating > MAX_DEPTH {
                    return Err(format!("property `{name}` refers to itself"));
                }
                let v = self.0.value(&t, self.1).map_err(|e| match e {
                    ImportError::Invalid { message, .. } => message,
                    other => other.to_string(),
                });
                self.0.evaluating -= 1;
                v
            }
            Some(Prop::Block(_)) => Err(format!("`{name}` is a block, not a value")),
            None => Err(format!("unknown property `{name}`")),
        }
    }
}

impl Expander {
    fn bad(pos: &Pos, message: String, hint: &str) -> ImportError {
        ImportError::at(pos.place(), message, hint)
    }

    /// The value of a text with substitutions: a number or a string.
    fn value(&mut self, text: &str, pos: &Pos) -> Result<Value, ImportError> {
        let t = text.trim();
        if let Some(inner) = t.strip_prefix("${").and_then(|s| s.strip_suffix('}'))
            && !inner.contains('}')
        {
            let inner = self.dollar_parens(inner, pos)?;
            return eval::eval(&inner, &mut Lookup(self, pos)).map_err(|m| {
                Self::bad(
                    pos,
                    format!("in `${{{inner}}}`: {m}"),
                    "fix the expression or define the property it names",
                )
            });
        }
        let s = self.subst(text, pos)?;
        Ok(match s.trim().parse::<f64>() {
            Ok(v) => Value::Num(v),
            Err(_) => Value::Str(s),
        })
    }

    /// Replaces `$(...)` and `${...}` in `text`.
    fn subst(&mut self, text: &str, pos: &Pos) -> Result<String, ImportError> {
        if !text.contains('$') {
            return Ok(text.to_string());
        }
        let text = self.dollar_parens(text, pos)?;
        let mut out = String::new();
        let mut rest = text.as_str();
        while let Some(i) = rest.find("${") {
            if i > 0 && rest.as_bytes()[i - 1] == b'$' {
                out.push_str(&rest[..i - 1]);
                out.push_str("${");
                rest = &rest[i + 2..];
                continue;
            }
            out.push_str(&rest[..i]);
            let end = rest[i..].find('}').ok_or_else(|| {
                Self::bad(
                    pos,
                    format!(
                        "`${{` without `}}` in `{}`",
                        quasistatic_files::source::quote(&text, 60)
                    ),
                    "close the expression with `}`",
                )
            })?;
            let expr = &rest[i + 2..i + end];
            let v = eval::eval(expr, &mut Lookup(self, pos)).map_err(|m| {
                Self::bad(
                    pos,
                    format!("in `${{{expr}}}`: {m}"),
                    "fix the expression or define the property it names",
                )
            })?;
            out.push_str(&v.text());
            rest = &rest[i + end + 1..];
        }
        out.push_str(rest);
        Ok(out)
    }

    /// Replaces the `$(arg x)`, `$(find pkg)`, `$(dirname)`, `$(env X)` and `$(optenv X d)` extensions.
    fn dollar_parens(&mut self, text: &str, pos: &Pos) -> Result<String, ImportError> {
        let mut out = String::new();
        let mut rest = text;
        while let Some(i) = rest.find("$(") {
            out.push_str(&rest[..i]);
            let end = rest[i..].find(')').ok_or_else(|| {
                Self::bad(
                    pos,
                    "`$(` without `)`".into(),
                    "close the substitution with `)`",
                )
            })?;
            let inner = rest[i + 2..i + end].trim();
            let mut words = inner.split_whitespace();
            let (cmd, arg) = (words.next().unwrap_or(""), words.next().unwrap_or(""));
            let value = match cmd {
                "arg" => self.args.get(arg).cloned().ok_or_else(|| {
                    Self::bad(pos, format!("argument `{arg}` is not set"), &format!("give it with `--arg {arg}=VALUE` or declare it with `<xacro:arg name=\"{arg}\" default=\"...\"/>`"))
                })?,
                "find" => self.find_package(arg, pos)?.display().to_string(),
                "dirname" => self.dirs.last().map(|d| d.display().to_string()).unwrap_or_default(),
                "env" | "optenv" => std::env::var(arg)
                    .ok()
                    .or_else(|| (cmd == "optenv").then(|| words.collect::<Vec<_>>().join(" ")))
                    .unwrap_or_default(),
                "eval" => {
                    let v = eval::eval(&inner[4..], &mut Lookup(self, pos))
                        .map_err(|m| Self::bad(pos, format!("in `$(eval ...)`: {m}"), "fix the expression"))?;
                    v.text()
                }
                other => {
                    return Err(Self::bad(pos, format!("unknown substitution `$({other} ...)`"), "use $(arg), $(find), $(dirname), $(env) or $(optenv)"));
                }
            };
            out.push_str(&value);
            rest = &rest[i + end + 1..];
        }
        out.push_str(rest);
        Ok(out)
    }

    /// The directory of ROS package `name`: from the package map, else a `package.xml` naming
    /// it in a directory above the file being expanded or beside one of them.
    fn find_package(&self, name: &str, pos: &Pos) -> Result<PathBuf, ImportError> {
        self.package_dir(name).ok_or_else(|| {
            Self::bad(
                pos,
                format!("package `{name}` is not found"),
                &format!("give its directory with `--package {name}=DIR`"),
            )
        })
    }

    /// The directory of ROS package `name`, if it is found (see [`Expander::find_package`]).
    fn package_dir(&self, name: &str) -> Option<PathBuf> {
        if let Some(dir) = self.packages.get(name) {
            return Some(dir.clone());
        }
        let names = |dir: &Path| -> bool {
            let Ok(text) = elem::read_file(&dir.join("package.xml")) else {
                return false;
            };
            text.contains(&format!("<name>{name}</name>"))
        };
        // A file named without a directory (`rover.xacro`) is in the working directory.
        let start = self
            .dirs
            .first()
            .filter(|d| !d.as_os_str().is_empty())
            .cloned()
            .unwrap_or_else(|| PathBuf::from("."));
        let start = std::fs::canonicalize(&start).unwrap_or(start);
        for dir in start.ancestors().take(5) {
            if names(dir) {
                return Some(dir.to_path_buf());
            }
            if dir.join(name).is_dir() && names(&dir.join(name)) {
                return Some(dir.join(name));
            }
        }
        None
    }

    /// The packages an include's file name refers to (`$(find pkg)`, `package://pkg/`) that
    /// are not found.
    fn missing_packages(&self, file: &str) -> Vec<String> {
        let mut names = Vec::new();
        let mut rest = file;
        while let Some(i) = rest.find("$(find ") {
            let tail = &rest[i + 7..];
            let end = tail.find(')').unwrap_or(tail.len());
            names.push(tail[..end].trim().to_string());
            rest = &tail[end..];
        }
        if let Some(tail) = file.trim().strip_prefix("package://") {
            names.push(tail.split('/').next().unwrap_or(tail).to_string());
        }
        names.retain(|n| self.package_dir(n).is_none());
        names
    }

    fn nodes(&mut self, nodes: &[Node], out: &mut Vec<Node>) -> Result<(), ImportError> {
        for n in nodes {
            match n {
                Node::Text(t) => {
                    let pos = Pos {
                        file: "".into(),
                        line: 0,
                        column: 0,
                    };
                    out.push(Node::Text(self.subst(t, &pos)?));
                }
                Node::Elem(e) => self.element(e, out)?,
            }
        }
        Ok(())
    }

    fn element(&mut self, e: &Elem, out: &mut Vec<Node>) -> Result<(), ImportError> {
        self.elements += 1;
        if self.elements > MAX_ELEMENTS {
            return Err(e.error(
                format!("the expansion makes more than {MAX_ELEMENTS} elements"),
                "check for a macro that calls itself",
            ));
        }
        let Some(directive) = e.name.strip_prefix("xacro:") else {
            let mut attrs = Vec::with_capacity(e.attrs.len());
            for (k, v) in &e.attrs {
                attrs.push((k.clone(), self.subst(v, &e.pos)?));
            }
            let mut children = Vec::new();
            self.nodes(&e.children, &mut children)?;
            out.push(Node::Elem(absorb_attributes(Elem {
                name: e.name.clone(),
                attrs,
                children,
                pos: e.pos.clone(),
            })));
            return Ok(());
        };
        match directive {
            "property" => self.property(e),
            "arg" => {
                let name = self.required(e, "name")?;
                let default = e
                    .attr("default")
                    .map(|d| self.subst(d, &e.pos))
                    .transpose()?;
                if let Some(d) = default {
                    self.args.entry(name).or_insert(d);
                }
                Ok(())
            }
            "macro" => self.define_macro(e),
            "include" => self.include(e, out),
            "if" | "unless" => {
                let value = self.required(e, "value")?;
                let truth = self
                    .value(&value, &e.pos)?
                    .truth()
                    .map_err(|m| e.error(m, "give `value` a boolean: true, false, 1 or 0"))?;
                if truth == (directive == "if") {
                    self.nodes(&e.children, out)?;
                }
                Ok(())
            }
            "insert_block" => {
                let name = self.required(e, "name")?;
                match self.scopes.iter().rev().find_map(|s| s.get(&name).cloned()) {
                    Some(Prop::Block(nodes)) => self.nodes(&nodes, out),
                    _ => Err(e.error(format!("block `{name}` is not defined"), "pass it as a `*block` parameter or define it with <xacro:property name=...> and a body")),
                }
            }
            "element" => {
                let name = e.attr("xacro:name").or(e.attr("name")).unwrap_or("");
                let name = self.subst(name, &e.pos)?;
                let mut inner = e.clone();
                inner.name = name;
                inner
                    .attrs
                    .retain(|(k, _)| k != "xacro:name" && k != "name");
                self.element(&inner, out)
            }
            "attribute" => {
                let name = self.required(e, "name")?;
                let value = e
                    .attr("value")
                    .map(|v| self.subst(v, &e.pos))
                    .transpose()?
                    .unwrap_or_default();
                out.push(Node::Elem(Elem {
                    name: "xacro:attribute".into(),
                    attrs: vec![(name, value)],
                    children: vec![],
                    pos: e.pos.clone(),
                }));
                Ok(())
            }
            "call" => {
                let name = self.required(e, "macro")?;
                let mut call = e.clone();
                call.attrs.retain(|(k, _)| k != "macro");
                self.call(&name, &call, out)
            }
            name => self.call(name, e, out),
        }
    }

    fn required(&mut self, e: &Elem, attr: &str) -> Result<String, ImportError> {
        let v = e.attr(attr).ok_or_else(|| {
            e.error(
                format!("<{}> needs a `{attr}` attribute", e.name),
                format!("add `{attr}=\"...\"`"),
            )
        })?;
        self.subst(v, &e.pos)
    }

    fn property(&mut self, e: &Elem) -> Result<(), ImportError> {
        let name = self.required(e, "name")?;
        let prop = match e.attr("value").or(e.attr("default")) {
            Some(v) => {
                // Properties are evaluated when defined, so that a later redefinition of a
                // name they use does not change them (as xacro does for plain values).
                // A value naming a property defined later is kept as text and evaluated when
                // used (xacro's lazy evaluation).
                match self.value(v, &e.pos) {
                    Ok(Value::Str(s)) => Prop::Text(s),
                    Ok(v) => Prop::Text(v.text()),
                    Err(_) => Prop::Text(v.to_string()),
                }
            }
            None => Prop::Block(Rc::new(e.children.clone())),
        };
        let scope = match e.attr("scope") {
            Some("global") => 0,
            Some("parent") => self.scopes.len().saturating_sub(2),
            _ => self.scopes.len() - 1,
        };
        if e.attr("value").is_none()
            && e.attr("default").is_some()
            && self.scopes[scope].contains_key(&name)
        {
            return Ok(());
        }
        self.scopes[scope].insert(name, prop);
        Ok(())
    }

    fn define_macro(&mut self, e: &Elem) -> Result<(), ImportError> {
        let name = self.required(e, "name")?;
        let mut params = Vec::new();
        for p in e.attr("params").unwrap_or("").split_whitespace() {
            let (block, p) = if let Some(p) = p.strip_prefix("**") {
                (2, p)
            } else if let Some(p) = p.strip_prefix('*') {
                (1, p)
            } else {
                (0, p)
            };
            let (pname, default) = match p.split_once(":=").or_else(|| p.split_once('=')) {
                Some((n, d)) => (
                    n,
                    Some(d.trim_matches(|c| c == '\'' || c == '"').to_string()),
                ),
                None => (p, None),
            };
            params.push(Param {
                name: pname.to_string(),
                default,
                block,
            });
        }
        self.macros.insert(
            name,
            Rc::new(Macro {
                params,
                body: Rc::new(e.children.clone()),
            }),
        );
        Ok(())
    }

    fn include(&mut self, e: &Elem, out: &mut Vec<Node>) -> Result<(), ImportError> {
        // An include of a package that is not found (a sensor's, a simulator's) is left out
        // and named in the diagnosis: the mechanism rarely needs it, and the import should
        // not stop at a package the user does not have.
        let missing = e
            .attr("filename")
            .map(|f| self.missing_packages(f))
            .unwrap_or_default();
        if !missing.is_empty() {
            self.skipped.push((
                e.clone(),
                format!(
                    "the include of `{}` is left out: package {} not found (give its directory with --package NAME=DIR to import it)",
                    e.attr("filename").unwrap_or(""),
                    missing.iter().map(|m| format!("`{m}`")).collect::<Vec<_>>().join(", "),
                ),
            ));
            self.missing.extend(missing);
            return Ok(());
        }
        let file = self.required(e, "filename")?;
        let file = file.strip_prefix("file://").unwrap_or(&file).to_string();
        let path = match file.strip_prefix("package://") {
            Some(rest) => {
                let (pkg, tail) = rest.split_once('/').unwrap_or((rest, ""));
                self.find_package(pkg, &e.pos)?.join(tail)
            }
            None => self.dirs.last().cloned().unwrap_or_default().join(&file),
        };
        if self.depth >= MAX_DEPTH {
            return Err(e.error(
                "includes nest too deeply",
                "check for a file that includes itself",
            ));
        }
        let text = elem::read_file(&path).map_err(|err| e.error(format!("cannot include `{file}`: {err}"), "check the file name; for $(find pkg) give the package's directory with --package pkg=DIR"))?;
        let root = elem::parse(&text, &path.display().to_string())?;
        self.depth += 1;
        self.dirs
            .push(path.parent().map(Path::to_path_buf).unwrap_or_default());
        let r = self.nodes(&root.children, out);
        self.dirs.pop();
        self.depth -= 1;
        r
    }

    fn call(&mut self, name: &str, e: &Elem, out: &mut Vec<Node>) -> Result<(), ImportError> {
        let Some(m) = self.macros.get(name).cloned() else {
            if !self.missing.is_empty() {
                // Most likely a macro of an include left out above: left out too, and named.
                self.skipped.push((
                    e.clone(),
                    format!(
                        "the call of macro `xacro:{name}` is left out: no file read defines it, and it may come from the include of package {} left out",
                        self.missing.iter().map(|m| format!("`{m}`")).collect::<Vec<_>>().join(", "),
                    ),
                ));
                return Ok(());
            }
            return Err(e.error(
                format!("unknown xacro macro or directive `xacro:{name}`"),
                "define the macro before it is used (or include the file that defines it)",
            ));
        };
        if self.depth >= MAX_DEPTH {
            return Err(e.error(
                format!("macro `{name}` nests more than {MAX_DEPTH} calls deep"),
                "check for a macro that calls itself",
            ));
        }
        let mut scope = HashMap::new();
        let mut blocks = e.elems();
        for p in &m.params {
            let prop = match p.block {
                0 => {
                    let given = e.attr(&p.name).map(str::to_string);
                    let text = match (given, &p.default) {
                        (Some(v), _) => self.subst(&v, &e.pos)?,
                        (None, Some(d)) if d.starts_with('^') => {
                            let outer = self
                                .scopes
                                .iter()
                                .rev()
                                .find_map(|s| s.get(&p.name).cloned());
                            match outer {
                                Some(Prop::Text(t)) => t,
                                _ => d
                                    .trim_start_matches('^')
                                    .trim_start_matches('|')
                                    .to_string(),
                            }
                        }
                        (None, Some(d)) => self.subst(d, &e.pos)?,
                        (None, None) => {
                            return Err(e.error(
                                format!("macro `{name}` needs parameter `{}`", p.name),
                                format!("add `{}=\"...\"` to the call", p.name),
                            ));
                        }
                    };
                    Prop::Text(text)
                }
                kind => {
                    let b = blocks.next().ok_or_else(|| {
                        e.error(
                            format!("macro `{name}` needs a block for `{}`", p.name),
                            "give the block as a child element of the call",
                        )
                    })?;
                    let nodes = if kind == 1 {
                        vec![Node::Elem(b.clone())]
                    } else {
                        b.children.clone()
                    };
                    Prop::Block(Rc::new(nodes))
                }
            };
            scope.insert(p.name.clone(), prop);
        }
        self.scopes.push(scope);
        self.depth += 1;
        let r = self.nodes(&m.body, out);
        self.depth -= 1;
        self.scopes.pop();
        r
    }
}

/// Moves `xacro:attribute` children into the element's attributes.
fn absorb_attributes(mut e: Elem) -> Elem {
    let mut kept = Vec::with_capacity(e.children.len());
    for c in std::mem::take(&mut e.children) {
        match c {
            Node::Elem(a) if a.name == "xacro:attribute" => e.attrs.extend(a.attrs),
            other => kept.push(other),
        }
    }
    e.children = kept;
    e
}
