//! Symbolic expressions: a hash-consed expression graph, its parser, its printers and a compiled tape.
//!
//! Every coordinate and scalar of a model is an [`ExprId`] in one [`ExprPool`]. The pool folds
//! constants and simple identities as nodes are made (`0*x = 0`, `1*x = x`, `x+0 = x`) and shares
//! equal subexpressions, so the symbolic kinematics of a rover stays small. A [`Tape`] compiles a
//! set of outputs once: every node that depends only on parameters is evaluated at compile time,
//! the rest becomes a flat instruction list evaluated per state.

// Folding rules match on constants with guards (`x == 0.0`), which reads clearer than float
// patterns.
#![allow(clippy::redundant_guards)]

use std::collections::HashMap;
use std::fmt::Write as _;

/// Identifier of a node in an [`ExprPool`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct ExprId(u32);

impl ExprId {
    /// The index of the node in its pool.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// What a symbol stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SymbolKind {
    /// A model parameter: fixed for a compiled model.
    Parameter(usize),
    /// A state variable: changes from one state to the next.
    State(usize),
}

/// Elementary functions understood by the expression language.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Func {
    /// Sine.
    Sin,
    /// Cosine.
    Cos,
    /// Tangent.
    Tan,
    /// Arc sine.
    Asin,
    /// Arc cosine.
    Acos,
    /// Arc tangent.
    Atan,
    /// Square root.
    Sqrt,
    /// Absolute value.
    Abs,
    /// Exponential.
    Exp,
    /// Natural logarithm.
    Ln,
}

impl Func {
    /// All one-argument functions with their names, as written in expressions.
    pub const ALL: [(&'static str, Func); 10] = [
        ("sin", Func::Sin),
        ("cos", Func::Cos),
        ("tan", Func::Tan),
        ("asin", Func::Asin),
        ("acos", Func::Acos),
        ("atan", Func::Atan),
        ("sqrt", Func::Sqrt),
        ("abs", Func::Abs),
        ("exp", Func::Exp),
        ("ln", Func::Ln),
    ];

    fn apply(self, x: f64) -> f64 {
        match self {
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Tan => x.tan(),
            Func::Asin => x.asin(),
            Func::Acos => x.acos(),
            Func::Atan => x.atan(),
            Func::Sqrt => x.sqrt(),
            Func::Abs => x.abs(),
            Func::Exp => x.exp(),
            Func::Ln => x.ln(),
        }
    }

    /// The name used in expressions.
    pub fn name(self) -> &'static str {
        Func::ALL
            .iter()
            .find(|(_, f)| *f == self)
            .map(|(n, _)| *n)
            .unwrap_or("?")
    }
}

/// A node of the expression graph.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Node {
    /// A number.
    Const(f64),
    /// A named parameter or state variable (index into [`ExprPool::symbols`]).
    Symbol(u32),
    /// `-a`.
    Neg(ExprId),
    /// `a + b`.
    Add(ExprId, ExprId),
    /// `a * b`.
    Mul(ExprId, ExprId),
    /// `a / b`.
    Div(ExprId, ExprId),
    /// `a ^ b`.
    Pow(ExprId, ExprId),
    /// `f(a)`.
    Call(Func, ExprId),
    /// `atan2(y, x)`.
    Atan2(ExprId, ExprId),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Key {
    Const(u64),
    Symbol(u32),
    Neg(ExprId),
    Add(ExprId, ExprId),
    Mul(ExprId, ExprId),
    Div(ExprId, ExprId),
    Pow(ExprId, ExprId),
    Call(Func, ExprId),
    Atan2(ExprId, ExprId),
}

/// A named symbol of the pool.
#[derive(Debug, Clone, PartialEq)]
pub struct Symbol {
    /// The name as written in the model file.
    pub name: String,
    /// Parameter or state variable.
    pub kind: SymbolKind,
}

/// A hash-consed expression graph. Children are always made before their parents, so node
/// order is a topological order.
#[derive(Debug, Clone, Default)]
pub struct ExprPool {
    nodes: Vec<Node>,
    lookup: HashMap<Key, ExprId>,
    symbols: Vec<Symbol>,
    state_dependent: Vec<bool>,
}

impl ExprPool {
    /// An empty pool.
    pub fn new() -> Self {
        Self::default()
    }

    /// The node behind an id.
    pub fn node(&self, id: ExprId) -> Node {
        self.nodes[id.index()]
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// True when the pool has no node.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The symbols, in the order they were added.
    pub fn symbols(&self) -> &[Symbol] {
        &self.symbols
    }

    /// True when the value of `id` changes with the state.
    pub fn depends_on_state(&self, id: ExprId) -> bool {
        self.state_dependent[id.index()]
    }

    /// The constant value of `id`, if it is a number.
    pub fn as_const(&self, id: ExprId) -> Option<f64> {
        match self.node(id) {
            Node::Const(v) => Some(v),
            _ => None,
        }
    }

    fn intern(&mut self, node: Node) -> ExprId {
        let key = match node {
            Node::Const(v) => Key::Const(if v == 0.0 { 0 } else { v.to_bits() }),
            Node::Symbol(s) => Key::Symbol(s),
            Node::Neg(a) => Key::Neg(a),
            Node::Add(a, b) => Key::Add(a, b),
            Node::Mul(a, b) => Key::Mul(a, b),
            Node::Div(a, b) => Key::Div(a, b),
            Node::Pow(a, b) => Key::Pow(a, b),
            Node::Call(f, a) => Key::Call(f, a),
            Node::Atan2(a, b) => Key::Atan2(a, b),
        };
        if let Some(&id) = self.lookup.get(&key) {
            return id;
        }
        let dependent = match node {
            Node::Const(_) => false,
            Node::Symbol(s) => matches!(self.symbols[s as usize].kind, SymbolKind::State(_)),
            Node::Neg(a) | Node::Call(_, a) => self.state_dependent[a.index()],
            Node::Add(a, b)
            | Node::Mul(a, b)
            | Node::Div(a, b)
            | Node::Pow(a, b)
            | Node::Atan2(a, b) => {
                self.state_dependent[a.index()] || self.state_dependent[b.index()]
            }
        };
        let id = ExprId(self.nodes.len() as u32);
        self.nodes.push(node);
        self.state_dependent.push(dependent);
        self.lookup.insert(key, id);
        id
    }

    /// A number.
    pub fn constant(&mut self, value: f64) -> ExprId {
        self.intern(Node::Const(value))
    }

    /// The number zero.
    pub fn zero(&mut self) -> ExprId {
        self.constant(0.0)
    }

    /// The number one.
    pub fn one(&mut self) -> ExprId {
        self.constant(1.0)
    }

    /// Adds a symbol and returns its node.
    pub fn symbol(&mut self, name: &str, kind: SymbolKind) -> ExprId {
        let index = self.symbols.len() as u32;
        self.symbols.push(Symbol {
            name: name.to_string(),
            kind,
        });
        self.intern(Node::Symbol(index))
    }

    /// `-a`, folded.
    pub fn neg(&mut self, a: ExprId) -> ExprId {
        match self.node(a) {
            Node::Const(v) => self.constant(-v),
            Node::Neg(inner) => inner,
            _ => self.intern(Node::Neg(a)),
        }
    }

    /// `a + b`, folded.
    pub fn add(&mut self, a: ExprId, b: ExprId) -> ExprId {
        match (self.node(a), self.node(b)) {
            (Node::Const(x), Node::Const(y)) => self.constant(x + y),
            (Node::Const(x), _) if x == 0.0 => b,
            (_, Node::Const(y)) if y == 0.0 => a,
            (_, Node::Neg(nb)) if nb == a => self.zero(),
            (Node::Neg(na), _) if na == b => self.zero(),
            _ => {
                if let Some(combined) = self.combine_sum(a, b) {
                    return combined;
                }
                let (a, b) = if a <= b { (a, b) } else { (b, a) };
                self.intern(Node::Add(a, b))
            }
        }
    }

    /// Collects the terms of a sum as (base, coefficient) pairs and a constant.
    fn sum_terms(
        &self,
        e: ExprId,
        sign: f64,
        terms: &mut Vec<(ExprId, f64)>,
        constant: &mut (f64, usize),
    ) {
        match self.node(e) {
            Node::Add(x, y) => {
                self.sum_terms(x, sign, terms, constant);
                self.sum_terms(y, sign, terms, constant);
            }
            Node::Neg(x) => self.sum_terms(x, -sign, terms, constant),
            Node::Const(v) => {
                constant.0 += sign * v;
                constant.1 += 1;
            }
            Node::Mul(x, y) => match (self.node(x), self.node(y)) {
                (Node::Const(c), _) => terms.push((y, sign * c)),
                (_, Node::Const(c)) => terms.push((x, sign * c)),
                _ => terms.push((e, sign)),
            },
            _ => terms.push((e, sign)),
        }
    }

    /// `a + b` with like terms collected (`c + 1 - c = 1`), when that shortens the sum.
    fn combine_sum(&mut self, a: ExprId, b: ExprId) -> Option<ExprId> {
        let mut terms = Vec::new();
        let mut constant = (0.0, 0);
        self.sum_terms(a, 1.0, &mut terms, &mut constant);
        self.sum_terms(b, 1.0, &mut terms, &mut constant);
        let (constant, constants) = constant;
        let before = terms.len();
        let mut merged: Vec<(ExprId, f64)> = Vec::with_capacity(before);
        for (base, c) in terms {
            match merged.iter_mut().find(|(b, _)| *b == base) {
                Some(slot) => slot.1 += c,
                None => merged.push((base, c)),
            }
        }
        merged.retain(|(_, c)| *c != 0.0);
        if merged.len() == before && constants < 2 {
            return None;
        }
        let mut out = self.constant(constant);
        for (base, c) in merged {
            let term = if c == 1.0 {
                base
            } else if c == -1.0 {
                self.neg(base)
            } else {
                let k = self.constant(c);
                self.mul(k, base)
            };
            out = self.add(out, term);
        }
        Some(out)
    }

    /// `a - b`, folded.
    pub fn sub(&mut self, a: ExprId, b: ExprId) -> ExprId {
        if a == b {
            return self.zero();
        }
        let nb = self.neg(b);
        self.add(a, nb)
    }

    /// `a * b`, folded.
    pub fn mul(&mut self, a: ExprId, b: ExprId) -> ExprId {
        match (self.node(a), self.node(b)) {
            (Node::Const(x), Node::Const(y)) => self.constant(x * y),
            (Node::Const(x), _) | (_, Node::Const(x)) if x == 0.0 => self.zero(),
            (Node::Const(x), _) if x == 1.0 => b,
            (_, Node::Const(y)) if y == 1.0 => a,
            (Node::Const(x), _) if x == -1.0 => self.neg(b),
            (_, Node::Const(y)) if y == -1.0 => self.neg(a),
            (Node::Neg(na), Node::Neg(nb)) => self.mul(na, nb),
            (Node::Neg(na), _) => {
                let p = self.mul(na, b);
                self.neg(p)
            }
            (_, Node::Neg(nb)) => {
                let p = self.mul(a, nb);
                self.neg(p)
            }
            _ => {
                let (a, b) = if a <= b { (a, b) } else { (b, a) };
                self.intern(Node::Mul(a, b))
            }
        }
    }

    /// `a / b`, folded (a division by the constant zero is kept, and evaluates to infinity).
    pub fn div(&mut self, a: ExprId, b: ExprId) -> ExprId {
        match (self.node(a), self.node(b)) {
            (Node::Const(x), Node::Const(y)) if y != 0.0 => self.constant(x / y),
            (Node::Const(x), _) if x == 0.0 => self.zero(),
            (_, Node::Const(y)) if y == 1.0 => a,
            _ => self.intern(Node::Div(a, b)),
        }
    }

    /// `a ^ b`, folded.
    pub fn pow(&mut self, a: ExprId, b: ExprId) -> ExprId {
        match (self.node(a), self.node(b)) {
            (Node::Const(x), Node::Const(y)) => self.constant(x.powf(y)),
            (_, Node::Const(y)) if y == 1.0 => a,
            (_, Node::Const(y)) if y == 0.0 => self.one(),
            _ => self.intern(Node::Pow(a, b)),
        }
    }

    /// `f(a)`, folded when `a` is a number and the result is finite.
    pub fn call(&mut self, f: Func, a: ExprId) -> ExprId {
        if let Node::Const(x) = self.node(a) {
            let v = f.apply(x);
            if v.is_finite() {
                return self.constant(v);
            }
        }
        self.intern(Node::Call(f, a))
    }

    /// `atan2(y, x)`, folded.
    pub fn atan2(&mut self, y: ExprId, x: ExprId) -> ExprId {
        if let (Node::Const(a), Node::Const(b)) = (self.node(y), self.node(x)) {
            return self.constant(a.atan2(b));
        }
        self.intern(Node::Atan2(y, x))
    }

    /// Evaluates `id` directly, with `values[i]` the value of symbol `i`. Meant for checks and
    /// one-off values; use a [`Tape`] for repeated evaluation.
    pub fn eval(&self, id: ExprId, values: &[f64]) -> f64 {
        let mut cache: HashMap<ExprId, f64> = HashMap::new();
        self.eval_cached(id, values, &mut cache)
    }

    fn eval_cached(&self, id: ExprId, values: &[f64], cache: &mut HashMap<ExprId, f64>) -> f64 {
        if let Some(&v) = cache.get(&id) {
            return v;
        }
        let v = match self.node(id) {
            Node::Const(v) => v,
            Node::Symbol(s) => values.get(s as usize).copied().unwrap_or(f64::NAN),
            Node::Neg(a) => -self.eval_cached(a, values, cache),
            Node::Add(a, b) => {
                self.eval_cached(a, values, cache) + self.eval_cached(b, values, cache)
            }
            Node::Mul(a, b) => {
                self.eval_cached(a, values, cache) * self.eval_cached(b, values, cache)
            }
            Node::Div(a, b) => {
                self.eval_cached(a, values, cache) / self.eval_cached(b, values, cache)
            }
            Node::Pow(a, b) => self
                .eval_cached(a, values, cache)
                .powf(self.eval_cached(b, values, cache)),
            Node::Call(f, a) => f.apply(self.eval_cached(a, values, cache)),
            Node::Atan2(a, b) => self
                .eval_cached(a, values, cache)
                .atan2(self.eval_cached(b, values, cache)),
        };
        cache.insert(id, v);
        v
    }

    /// Plain-text form of `id`, with the usual operator precedence.
    pub fn to_text(&self, id: ExprId) -> String {
        let mut out = String::new();
        self.write(id, 0, false, &mut out);
        out
    }

    /// LaTeX form of `id`.
    pub fn to_latex(&self, id: ExprId) -> String {
        let mut out = String::new();
        self.write(id, 0, true, &mut out);
        out
    }

    fn write(&self, id: ExprId, parent_prec: u8, latex: bool, out: &mut String) {
        // Precedences: 1 sum, 2 product, 3 unary minus, 4 power, 5 atom.
        let (prec, body) = match self.node(id) {
            Node::Const(v) => {
                let s = format_number(v);
                (if v < 0.0 { 3 } else { 5 }, s)
            }
            Node::Symbol(s) => {
                let name = &self.symbols[s as usize].name;
                (
                    5,
                    if latex {
                        latex_name(name)
                    } else {
                        name.clone()
                    },
                )
            }
            Node::Neg(a) => {
                let mut s = String::from("-");
                self.write(a, 3, latex, &mut s);
                (3, s)
            }
            Node::Add(a, b) => {
                let mut s = String::new();
                self.write(a, 1, latex, &mut s);
                match self.node(b) {
                    Node::Neg(nb) => {
                        s.push_str(" - ");
                        self.write(nb, 2, latex, &mut s);
                    }
                    Node::Const(v) if v < 0.0 => {
                        let _ = write!(s, " - {}", format_number(-v));
                    }
                    _ => {
                        s.push_str(" + ");
                        self.write(b, 1, latex, &mut s);
                    }
                }
                (1, s)
            }
            Node::Mul(a, b) => {
                let mut s = String::new();
                self.write(a, 2, latex, &mut s);
                s.push_str(if latex { " \\cdot " } else { "*" });
                self.write(b, 3, latex, &mut s);
                (2, s)
            }
            Node::Div(a, b) => {
                let mut s = String::new();
                if latex {
                    let mut num = String::new();
                    let mut den = String::new();
                    self.write(a, 0, latex, &mut num);
                    self.write(b, 0, latex, &mut den);
                    let _ = write!(s, "\\frac{{{num}}}{{{den}}}");
                    (5, s)
                } else {
                    self.write(a, 2, latex, &mut s);
                    s.push('/');
                    self.write(b, 3, latex, &mut s);
                    (2, s)
                }
            }
            Node::Pow(a, b) => {
                let mut s = String::new();
                self.write(a, 5, latex, &mut s);
                if latex {
                    let mut e = String::new();
                    self.write(b, 0, latex, &mut e);
                    let _ = write!(s, "^{{{e}}}");
                } else {
                    s.push('^');
                    self.write(b, 4, latex, &mut s);
                }
                (4, s)
            }
            Node::Call(f, a) => {
                let mut arg = String::new();
                self.write(a, 0, latex, &mut arg);
                let s = if latex {
                    match f {
                        Func::Sqrt => format!("\\sqrt{{{arg}}}"),
                        Func::Abs => format!("\\left|{arg}\\right|"),
                        Func::Asin => format!("\\arcsin\\left({arg}\\right)"),
                        Func::Acos => format!("\\arccos\\left({arg}\\right)"),
                        Func::Atan => format!("\\arctan\\left({arg}\\right)"),
                        _ => format!("\\{}\\left({arg}\\right)", f.name()),
                    }
                } else {
                    format!("{}({arg})", f.name())
                };
                (5, s)
            }
            Node::Atan2(a, b) => {
                let mut y = String::new();
                let mut x = String::new();
                self.write(a, 0, latex, &mut y);
                self.write(b, 0, latex, &mut x);
                let s = if latex {
                    format!("\\operatorname{{atan2}}\\left({y}, {x}\\right)")
                } else {
                    format!("atan2({y}, {x})")
                };
                (5, s)
            }
        };
        if prec < parent_prec || (prec == parent_prec && prec == 3 && parent_prec == 3) {
            out.push_str(if latex { "\\left(" } else { "(" });
            out.push_str(&body);
            out.push_str(if latex { "\\right)" } else { ")" });
        } else {
            out.push_str(&body);
        }
    }
}

/// Shortest round-tripping decimal form of a number.
pub fn format_number(v: f64) -> String {
    if v == v.trunc() && v.abs() < 1e15 {
        return format!("{}", v as i64);
    }
    // Twelve significant digits hide the rounding noise of folded constants (0.15, not
    // 0.14999999999999997); the tape keeps the exact values.
    let short = format!("{:.*e}", 11, v);
    let parsed: f64 = short.parse().unwrap_or(v);
    let plain = format!("{parsed}");
    if plain.len() <= 18 { plain } else { short }
}

fn latex_name(name: &str) -> String {
    const GREEK: [&str; 19] = [
        "alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "theta", "kappa", "lambda",
        "mu", "nu", "xi", "pi", "rho", "sigma", "tau", "phi", "omega",
    ];
    let (head, tail) = match name.split_once('_') {
        Some((h, t)) => (h, Some(t)),
        None => (name, None),
    };
    let head = if GREEK.contains(&head) {
        format!("\\{head}")
    } else if head.len() > 1 {
        format!("\\mathrm{{{head}}}")
    } else {
        head.to_string()
    };
    match tail {
        Some(t) => format!("{head}_{{\\mathrm{{{}}}}}", t.replace('_', "\\_")),
        None => head,
    }
}

/// A syntax or name error inside one expression, at a byte offset of the expression text.
#[derive(Debug, Clone, PartialEq)]
pub struct ExprError {
    /// Byte offset of the offending token in the expression text.
    pub offset: usize,
    /// Length in bytes of the offending token (at least 1).
    pub len: usize,
    /// What is wrong.
    pub message: String,
    /// How to fix it, when there is something to say.
    pub help: Option<String>,
}

/// Parses `text` into `pool`, resolving names through `names`.
///
/// The grammar: numbers, names, `+ - * / ^` with the usual precedence (`^` binds tightest and
/// is right-associative), unary minus, parentheses, the functions of [`Func::ALL`] with one
/// argument, `atan2(y, x)` and the constant `pi`.
pub fn parse(
    text: &str,
    pool: &mut ExprPool,
    names: &HashMap<String, ExprId>,
) -> Result<ExprId, ExprError> {
    let tokens = tokenize(text)?;
    let mut parser = Parser {
        tokens,
        pos: 0,
        pool,
        names,
        text_len: text.len(),
    };
    let e = parser.expr()?;
    if let Some(t) = parser.tokens.get(parser.pos) {
        return Err(ExprError {
            offset: t.offset,
            len: t.len,
            message: format!("unexpected `{}` after a complete expression", t.text),
            help: Some("an operator such as `*` or `+` may be missing".into()),
        });
    }
    Ok(e)
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Name(String),
    Op(char),
}

#[derive(Debug, Clone)]
struct Token {
    tok: Tok,
    offset: usize,
    len: usize,
    text: String,
}

fn tokenize(text: &str) -> Result<Vec<Token>, ExprError> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i] as char;
        if c.is_ascii_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || c == '.' {
            let start = i;
            while i < bytes.len() && ((bytes[i] as char).is_ascii_digit() || bytes[i] == b'.') {
                i += 1;
            }
            if i < bytes.len() && (bytes[i] == b'e' || bytes[i] == b'E') {
                let save = i;
                i += 1;
                if i < bytes.len() && (bytes[i] == b'+' || bytes[i] == b'-') {
                    i += 1;
                }
                if i < bytes.len() && (bytes[i] as char).is_ascii_digit() {
                    while i < bytes.len() && (bytes[i] as char).is_ascii_digit() {
                        i += 1;
                    }
                } else {
                    i = save;
                }
            }
            let s = &text[start..i];
            let v: f64 = s.parse().map_err(|_| ExprError {
                offset: start,
                len: i - start,
                message: format!("`{s}` is not a number"),
                help: None,
            })?;
            out.push(Token {
                tok: Tok::Num(v),
                offset: start,
                len: i - start,
                text: s.to_string(),
            });
        } else if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < bytes.len()
                && ((bytes[i] as char).is_ascii_alphanumeric() || bytes[i] == b'_')
            {
                i += 1;
            }
            let s = &text[start..i];
            out.push(Token {
                tok: Tok::Name(s.to_string()),
                offset: start,
                len: i - start,
                text: s.to_string(),
            });
        } else if "+-*/^(),".contains(c) {
            out.push(Token {
                tok: Tok::Op(c),
                offset: i,
                len: 1,
                text: c.to_string(),
            });
            i += 1;
        } else {
            let ch = text[i..].chars().next().unwrap_or('?');
            return Err(ExprError {
                offset: i,
                len: ch.len_utf8(),
                message: format!("unexpected character `{ch}`"),
                help: Some(
                    "expressions use numbers, names, + - * / ^, parentheses and function calls"
                        .into(),
                ),
            });
        }
    }
    Ok(out)
}

struct Parser<'a> {
    tokens: Vec<Token>,
    pos: usize,
    pool: &'a mut ExprPool,
    names: &'a HashMap<String, ExprId>,
    text_len: usize,
}

impl Parser<'_> {
    fn peek_op(&self) -> Option<char> {
        match self.tokens.get(self.pos) {
            Some(Token {
                tok: Tok::Op(c), ..
            }) => Some(*c),
            _ => None,
        }
    }

    fn end_error(&self, what: &str) -> ExprError {
        match self.tokens.get(self.pos) {
            Some(t) => ExprError {
                offset: t.offset,
                len: t.len,
                message: format!("expected {what}, found `{}`", t.text),
                help: None,
            },
            None => ExprError {
                offset: self.text_len,
                len: 1,
                message: format!("expected {what}, found the end of the expression"),
                help: Some("the expression is incomplete".into()),
            },
        }
    }

    fn expect_op(&mut self, c: char) -> Result<(), ExprError> {
        if self.peek_op() == Some(c) {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.end_error(&format!("`{c}`")))
        }
    }

    fn expr(&mut self) -> Result<ExprId, ExprError> {
        let mut lhs = self.term()?;
        while let Some(op @ ('+' | '-')) = self.peek_op() {
            self.pos += 1;
            let rhs = self.term()?;
            lhs = if op == '+' {
                self.pool.add(lhs, rhs)
            } else {
                self.pool.sub(lhs, rhs)
            };
        }
        Ok(lhs)
    }

    fn term(&mut self) -> Result<ExprId, ExprError> {
        let mut lhs = self.unary()?;
        while let Some(op @ ('*' | '/')) = self.peek_op() {
            self.pos += 1;
            let rhs = self.unary()?;
            lhs = if op == '*' {
                self.pool.mul(lhs, rhs)
            } else {
                self.pool.div(lhs, rhs)
            };
        }
        Ok(lhs)
    }

    fn unary(&mut self) -> Result<ExprId, ExprError> {
        match self.peek_op() {
            Some('-') => {
                self.pos += 1;
                let a = self.unary()?;
                Ok(self.pool.neg(a))
            }
            Some('+') => {
                self.pos += 1;
                self.unary()
            }
            _ => self.power(),
        }
    }

    fn power(&mut self) -> Result<ExprId, ExprError> {
        let base = self.atom()?;
        if self.peek_op() == Some('^') {
            self.pos += 1;
            let exp = self.unary()?;
            return Ok(self.pool.pow(base, exp));
        }
        Ok(base)
    }

    fn atom(&mut self) -> Result<ExprId, ExprError> {
        let Some(token) = self.tokens.get(self.pos).cloned() else {
            return Err(self.end_error("a number, a name or `(`"));
        };
        match token.tok {
            Tok::Num(v) => {
                self.pos += 1;
                Ok(self.pool.constant(v))
            }
            Tok::Op('(') => {
                self.pos += 1;
                let e = self.expr()?;
                self.expect_op(')')?;
                Ok(e)
            }
            Tok::Op(_) => Err(self.end_error("a number, a name or `(`")),
            Tok::Name(name) => {
                self.pos += 1;
                if self.peek_op() == Some('(') {
                    self.pos += 1;
                    let a = self.expr()?;
                    if name == "atan2" {
                        self.expect_op(',')?;
                        let b = self.expr()?;
                        self.expect_op(')')?;
                        return Ok(self.pool.atan2(a, b));
                    }
                    self.expect_op(')')?;
                    let Some(&(_, f)) = Func::ALL.iter().find(|(n, _)| *n == name) else {
                        let mut known: Vec<&str> = Func::ALL.iter().map(|(n, _)| *n).collect();
                        known.push("atan2");
                        return Err(ExprError {
                            offset: token.offset,
                            len: token.len,
                            message: format!("unknown function `{name}`"),
                            help: Some(match did_you_mean(&name, known.iter().copied()) {
                                Some(s) => format!("did you mean `{s}`?"),
                                None => format!("known functions: {}", known.join(", ")),
                            }),
                        });
                    };
                    return Ok(self.pool.call(f, a));
                }
                if let Some(&id) = self.names.get(&name) {
                    return Ok(id);
                }
                if name == "pi" {
                    return Ok(self.pool.constant(std::f64::consts::PI));
                }
                let help = match did_you_mean(&name, self.names.keys().map(String::as_str)) {
                    Some(s) => format!("did you mean `{s}`?"),
                    None => "declare it under `parameters` or `state`".to_string(),
                };
                Err(ExprError {
                    offset: token.offset,
                    len: token.len,
                    message: format!("unknown name `{name}`"),
                    help: Some(help),
                })
            }
        }
    }
}

/// The closest candidate to `name` by edit distance, if it is close enough to be a likely typo.
pub fn did_you_mean<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        let d = edit_distance(name, c);
        let limit = (name.len().max(c.len()) / 3).max(1);
        if d <= limit && best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let cost = usize::from(ca != cb);
            cur[j + 1] = (prev[j] + cost).min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

#[derive(Debug, Clone, Copy)]
enum Instr {
    State(u32, u32),
    Neg(u32, u32),
    Add(u32, u32, u32),
    Mul(u32, u32, u32),
    Div(u32, u32, u32),
    Pow(u32, u32, u32),
    Call(Func, u32, u32),
    Atan2(u32, u32, u32),
}

/// A compiled set of expressions: the parameter-only part is folded at compile time, the
/// state-dependent part is a flat instruction list.
///
/// Evaluation is allocation-free given a scratch buffer from [`Tape::scratch`], and costs one
/// arithmetic operation per state-dependent node.
#[derive(Debug, Clone)]
pub struct Tape {
    init: Vec<f64>,
    instrs: Vec<Instr>,
    outputs: Vec<u32>,
}

impl Tape {
    /// Compiles `outputs` of `pool`. `parameters[i]` is the value of parameter `i`.
    pub fn compile(pool: &ExprPool, outputs: &[ExprId], parameters: &[f64]) -> Tape {
        // Mark the nodes reachable from the outputs.
        let mut needed = vec![false; pool.len()];
        let mut stack: Vec<ExprId> = outputs.to_vec();
        while let Some(id) = stack.pop() {
            if needed[id.index()] {
                continue;
            }
            needed[id.index()] = true;
            match pool.node(id) {
                Node::Neg(a) | Node::Call(_, a) => stack.push(a),
                Node::Add(a, b)
                | Node::Mul(a, b)
                | Node::Div(a, b)
                | Node::Pow(a, b)
                | Node::Atan2(a, b) => {
                    stack.push(a);
                    stack.push(b);
                }
                Node::Const(_) | Node::Symbol(_) => {}
            }
        }
        let mut reg = vec![u32::MAX; pool.len()];
        let mut init = Vec::new();
        let mut instrs = Vec::new();
        let mut values = vec![0.0; pool.len()];
        for i in 0..pool.len() {
            if !needed[i] {
                continue;
            }
            let id = ExprId(i as u32);
            let r = init.len() as u32;
            reg[i] = r;
            let value_of = |e: ExprId| values[e.index()];
            let node = pool.node(id);
            let value = match node {
                Node::Const(v) => v,
                Node::Symbol(s) => match pool.symbols[s as usize].kind {
                    SymbolKind::Parameter(p) => parameters.get(p).copied().unwrap_or(f64::NAN),
                    SymbolKind::State(_) => 0.0,
                },
                Node::Neg(a) => -value_of(a),
                Node::Add(a, b) => value_of(a) + value_of(b),
                Node::Mul(a, b) => value_of(a) * value_of(b),
                Node::Div(a, b) => value_of(a) / value_of(b),
                Node::Pow(a, b) => value_of(a).powf(value_of(b)),
                Node::Call(f, a) => f.apply(value_of(a)),
                Node::Atan2(a, b) => value_of(a).atan2(value_of(b)),
            };
            values[i] = value;
            init.push(value);
            if pool.depends_on_state(id) {
                let g = |e: ExprId| reg[e.index()];
                instrs.push(match node {
                    Node::Symbol(s) => match pool.symbols[s as usize].kind {
                        SymbolKind::State(k) => Instr::State(r, k as u32),
                        SymbolKind::Parameter(_) => continue,
                    },
                    Node::Neg(a) => Instr::Neg(r, g(a)),
                    Node::Add(a, b) => Instr::Add(r, g(a), g(b)),
                    Node::Mul(a, b) => Instr::Mul(r, g(a), g(b)),
                    Node::Div(a, b) => Instr::Div(r, g(a), g(b)),
                    Node::Pow(a, b) => Instr::Pow(r, g(a), g(b)),
                    Node::Call(f, a) => Instr::Call(f, r, g(a)),
                    Node::Atan2(a, b) => Instr::Atan2(r, g(a), g(b)),
                    Node::Const(_) => continue,
                });
            }
        }
        let outputs = outputs.iter().map(|o| reg[o.index()]).collect();
        Tape {
            init,
            instrs,
            outputs,
        }
    }

    /// Number of outputs.
    pub fn len(&self) -> usize {
        self.outputs.len()
    }

    /// True when the tape has no output.
    pub fn is_empty(&self) -> bool {
        self.outputs.is_empty()
    }

    /// Number of instructions run per state.
    pub fn instructions(&self) -> usize {
        self.instrs.len()
    }

    /// A scratch buffer for [`Tape::eval_into`].
    pub fn scratch(&self) -> Vec<f64> {
        self.init.clone()
    }

    /// Evaluates the tape for `state` (values of the state variables in declaration order) and
    /// writes the outputs into `out`, which must have [`Tape::len`] entries.
    pub fn eval_into(&self, state: &[f64], scratch: &mut [f64], out: &mut [f64]) {
        for ins in &self.instrs {
            match *ins {
                Instr::State(d, k) => {
                    scratch[d as usize] = state.get(k as usize).copied().unwrap_or(f64::NAN)
                }
                Instr::Neg(d, a) => scratch[d as usize] = -scratch[a as usize],
                Instr::Add(d, a, b) => {
                    scratch[d as usize] = scratch[a as usize] + scratch[b as usize]
                }
                Instr::Mul(d, a, b) => {
                    scratch[d as usize] = scratch[a as usize] * scratch[b as usize]
                }
                Instr::Div(d, a, b) => {
                    scratch[d as usize] = scratch[a as usize] / scratch[b as usize]
                }
                Instr::Pow(d, a, b) => {
                    scratch[d as usize] = scratch[a as usize].powf(scratch[b as usize])
                }
                Instr::Call(f, d, a) => scratch[d as usize] = f.apply(scratch[a as usize]),
                Instr::Atan2(d, a, b) => {
                    scratch[d as usize] = scratch[a as usize].atan2(scratch[b as usize])
                }
            }
        }
        for (o, &r) in out.iter_mut().zip(&self.outputs) {
            *o = scratch[r as usize];
        }
    }

    /// Evaluates the tape for `state` into a new vector.
    pub fn eval(&self, state: &[f64]) -> Vec<f64> {
        let mut scratch = self.scratch();
        let mut out = vec![0.0; self.outputs.len()];
        self.eval_into(state, &mut scratch, &mut out);
        out
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    fn setup() -> (ExprPool, HashMap<String, ExprId>) {
        let mut pool = ExprPool::new();
        let mut names = HashMap::new();
        names.insert("L".to_string(), pool.symbol("L", SymbolKind::Parameter(0)));
        names.insert("r".to_string(), pool.symbol("r", SymbolKind::Parameter(1)));
        names.insert(
            "delta_front".to_string(),
            pool.symbol("delta_front", SymbolKind::State(0)),
        );
        (pool, names)
    }

    #[test]
    fn parses_and_evaluates_with_precedence() {
        let (mut pool, names) = setup();
        let e = parse("L/2 + r*sin(delta_front) - 2^3^0.5 * -1", &mut pool, &names).unwrap();
        let v = pool.eval(e, &[0.6, 0.1, 0.3]);
        let expected = 0.3 + 0.1 * 0.3f64.sin() + 2f64.powf(3f64.powf(0.5));
        assert!((v - expected).abs() < 1e-12, "{v} vs {expected}");
        let tape = Tape::compile(&pool, &[e], &[0.6, 0.1]);
        assert!((tape.eval(&[0.3])[0] - expected).abs() < 1e-12);
    }

    #[test]
    fn folds_constants_and_identities() {
        let (mut pool, names) = setup();
        let e = parse("0*delta_front + 1*L + 2*3 - pi*0", &mut pool, &names).unwrap();
        assert_eq!(pool.to_text(e), "L + 6");
        let zero = parse("delta_front - delta_front", &mut pool, &names).unwrap();
        assert_eq!(pool.as_const(zero), Some(0.0));
    }

    #[test]
    fn parameter_only_nodes_are_folded_at_compile_time() {
        let (mut pool, names) = setup();
        let e = parse("sin(L)*cos(r) + delta_front", &mut pool, &names).unwrap();
        let tape = Tape::compile(&pool, &[e], &[0.6, 0.1]);
        assert_eq!(
            tape.instructions(),
            2,
            "only the state symbol and the sum run per state"
        );
    }

    #[test]
    fn reports_positions_of_errors() {
        let (mut pool, names) = setup();
        let err = parse("L/2 + rr*2", &mut pool, &names).unwrap_err();
        assert_eq!((err.offset, err.len), (6, 2));
        assert_eq!(err.help.as_deref(), Some("did you mean `r`?"));
        let err = parse("L/2 +", &mut pool, &names).unwrap_err();
        assert_eq!(err.offset, 5);
        let err = parse("sinn(L)", &mut pool, &names).unwrap_err();
        assert!(err.message.contains("unknown function"));
        let err = parse("L $ 2", &mut pool, &names).unwrap_err();
        assert_eq!(err.offset, 2);
        let err = parse("(L", &mut pool, &names).unwrap_err();
        assert!(err.message.contains("`)`"));
    }

    #[test]
    fn prints_text_and_latex() {
        let (mut pool, names) = setup();
        let e = parse("-(L - r)*sin(delta_front)/2", &mut pool, &names).unwrap();
        assert_eq!(pool.to_text(e), "-((L - r)*sin(delta_front))/2");
        assert!(
            pool.to_latex(e)
                .contains("\\sin\\left(\\delta_{\\mathrm{front}}\\right)")
        );
    }
}
