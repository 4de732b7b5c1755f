//! Symbolic expressions: a hash-consed expression graph, its parser, its printers and a compiled tape.
//!
//! Every coordinate and scalar of a model is an [`ExprId`] in one [`ExprPool`]. The pool folds
//! constants and simple identities as nodes are made (`0*x = 0`, `1*x = x`, `x+0 = x`) and shares
//! equal subexpressions, so the symbolic kinematics of a rover stays small. A fold never hides a
//! NaN or an infinity: `0*x = 0` and `x - x = 0` are only applied when `x` is finite whenever its
//! symbols are (see [`ExprPool::stays_finite`]), so `0/0` or `0*sqrt(-1)` still evaluate to NaN.
//! Divisions are only known to be finite when the divisor is a non-zero number, or a quantity
//! the caller checks, such as the length of a vector it normalises
//! ([`ExprPool::assume_nonzero`]).
//! A [`Tape`] compiles a set of outputs once: every node that depends only on parameters is
//! evaluated at compile time, the rest becomes a flat instruction list evaluated per state.
//!
//! This file holds the pool and its folding rules; the folding of sums is in `fold.rs`, the
//! parser in `parse.rs`, the printers in `print.rs`, the tape in `tape.rs` and the unit tests in
//! `tests.rs`.
//!
//! Nothing here recurses on the depth of an expression: the graph is walked with explicit
//! stacks or in id order (children are always made before their parents), and the parser limits
//! the nesting of parentheses and function calls, so a deep expression cannot overflow the stack.

// Folding rules match on constants with guards (`x == 0.0`), which reads clearer than float
// patterns.
#![allow(clippy::redundant_guards)]

use std::collections::HashMap;

mod diff;
mod fold;
mod parse;
mod print;
mod simplify;
mod tape;
pub use tape::{TapeExport, TapeOp};

pub use fold::SHORT_SUM;
pub use parse::{ExprError, MAX_NESTING, did_you_mean, parse};
pub use print::{format_number, short_labels};
pub use simplify::{MAX_TERMS, Simplifier};
pub use tape::Tape;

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

    /// True when the function is finite for every finite argument. The others have domain
    /// errors (`sqrt`, `ln`, `asin`, `acos`), poles (`tan`) or overflow (`exp`).
    fn keeps_finite(self) -> bool {
        matches!(self, Func::Sin | Func::Cos | Func::Atan | Func::Abs)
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
#[derive(Debug, Clone, Copy)]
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

impl Node {
    /// The operands of the node, in order.
    fn children(self) -> impl Iterator<Item = ExprId> {
        let (a, b) = match self {
            Node::Const(_) | Node::Symbol(_) => (None, None),
            Node::Neg(a) | Node::Call(_, a) => (Some(a), None),
            Node::Add(a, b)
            | Node::Mul(a, b)
            | Node::Div(a, b)
            | Node::Pow(a, b)
            | Node::Atan2(a, b) => (Some(a), Some(b)),
        };
        a.into_iter().chain(b)
    }

    /// The value of the node given the values of its operands (`values`, indexed by node) and,
    /// for a symbol, `symbol`.
    fn value(self, values: &[f64], symbol: impl FnOnce(u32) -> f64) -> f64 {
        self.value_by(|e: ExprId| values[e.index()], symbol)
    }

    /// The node's value with its operands' values given by `v`.
    fn value_by(self, v: impl Fn(ExprId) -> f64, symbol: impl FnOnce(u32) -> f64) -> f64 {
        match self {
            Node::Const(c) => c,
            Node::Symbol(s) => symbol(s),
            Node::Neg(a) => -v(a),
            Node::Add(a, b) => v(a) + v(b),
            Node::Mul(a, b) => v(a) * v(b),
            Node::Div(a, b) => v(a) / v(b),
            Node::Pow(a, b) => v(a).powf(v(b)),
            Node::Call(f, a) => f.apply(v(a)),
            Node::Atan2(a, b) => v(a).atan2(v(b)),
        }
    }
}

/// Nodes compare and hash as the pool shares them: numbers by their bit pattern, with `-0.0`
/// the same as `0.0` (so a NaN equals itself), the other nodes by their operands.
impl PartialEq for Node {
    fn eq(&self, other: &Node) -> bool {
        match (*self, *other) {
            (Node::Const(a), Node::Const(b)) => constant_bits(a) == constant_bits(b),
            (Node::Symbol(a), Node::Symbol(b)) => a == b,
            (Node::Neg(a), Node::Neg(b)) => a == b,
            (Node::Call(f, a), Node::Call(g, b)) => (f, a) == (g, b),
            (Node::Add(a, b), Node::Add(c, d))
            | (Node::Mul(a, b), Node::Mul(c, d))
            | (Node::Div(a, b), Node::Div(c, d))
            | (Node::Pow(a, b), Node::Pow(c, d))
            | (Node::Atan2(a, b), Node::Atan2(c, d)) => (a, b) == (c, d),
            _ => false,
        }
    }
}

impl Eq for Node {}

impl std::hash::Hash for Node {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        std::mem::discriminant(self).hash(state);
        match *self {
            Node::Const(v) => constant_bits(v).hash(state),
            Node::Symbol(s) => s.hash(state),
            Node::Neg(a) => a.hash(state),
            Node::Call(f, a) => (f, a).hash(state),
            Node::Add(a, b)
            | Node::Mul(a, b)
            | Node::Div(a, b)
            | Node::Pow(a, b)
            | Node::Atan2(a, b) => (a, b).hash(state),
        }
    }
}

/// The bit pattern that identifies a number in the pool: `-0.0` is shared with `0.0`.
fn constant_bits(v: f64) -> u64 {
    if v == 0.0 { 0 } else { v.to_bits() }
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
    lookup: HashMap<Node, ExprId>,
    symbols: Vec<Symbol>,
    state_dependent: Vec<bool>,
    /// Per node: finite whenever its symbols are (see [`ExprPool::stays_finite`]).
    finite: Vec<bool>,
    /// Per node: known to be finite and non-zero where it is used, on the caller's word (see
    /// [`ExprPool::assume_nonzero`]).
    nonzero: Vec<bool>,
    /// Names the printers use for some nodes instead of their expansion (see
    /// [`ExprPool::set_alias`]).
    aliases: HashMap<ExprId, String>,
    /// The negations of aliased nodes, which print as `-name`.
    negated_aliases: HashMap<ExprId, String>,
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

    /// True when `id` is finite whenever its symbols are (model parameters and state variables
    /// are checked finite where they are given). Only such nodes may be folded away by
    /// `0*x = 0` or `x - x = 0`; the others may be NaN or infinite (a division by anything but
    /// a non-zero number or an [assumed non-zero](ExprPool::assume_nonzero) quantity, a power,
    /// `sqrt`, `ln`, `asin`, `acos`, `tan`, `exp`, or a non-finite number), and folding them
    /// away would hide that.
    pub fn stays_finite(&self, id: ExprId) -> bool {
        self.finite[id.index()]
    }

    /// Records the caller's guarantee that `id` is finite and non-zero wherever the expressions
    /// made from it are evaluated, because the caller checks it: typically the length of a
    /// vector it normalises, which is either checked at every state (a geometric condition) or
    /// follows from a direction checked when the model is loaded. Quotients by `id` made
    /// afterwards [stay finite](ExprPool::stays_finite) when their numerator does, and `0/id`
    /// folds to zero. A vector whose components are all the number zero has the constant
    /// length zero, which this does not affect, so a zero vector still normalises to NaN.
    /// Nodes made before the call keep their flags.
    pub fn assume_nonzero(&mut self, id: ExprId) {
        if self.as_const(id).is_none() {
            self.finite[id.index()] = true;
            self.nonzero[id.index()] = true;
        }
    }

    /// Gives `id` a name that the printers write instead of its expansion, such as `beta_cr`
    /// for the angle of the vertical in a wheel's plane; [`ExprPool::aliases_in`] lists them
    /// with their definitions. Evaluation is unaffected.
    /// Its negation (`-x`, or the `x` of an aliased `-x`) prints as `-name`.
    pub fn set_alias(&mut self, id: ExprId, name: &str) {
        if self.as_const(id).is_none() && !matches!(self.node(id), Node::Symbol(_)) {
            self.aliases.insert(id, name.to_string());
            let negated = self.neg(id);
            if !self.aliases.contains_key(&negated)
                && !matches!(self.node(negated), Node::Symbol(_))
            {
                self.negated_aliases.insert(negated, name.to_string());
            }
        }
    }

    /// The alias of `id`, if it has one.
    pub fn alias(&self, id: ExprId) -> Option<&str> {
        self.aliases.get(&id).map(String::as_str)
    }

    /// True when `id` prints as a name: it has an alias or is the negation of a node that has.
    pub fn is_named(&self, id: ExprId) -> bool {
        self.aliases.contains_key(&id) || self.negated_aliases.contains_key(&id)
    }

    /// The aliased nodes reachable from `roots`, in id order (a definition only uses aliases
    /// listed before it).
    pub fn aliases_in(&self, roots: &[ExprId]) -> Vec<ExprId> {
        if self.aliases.is_empty() {
            return Vec::new();
        }
        let needed = self.reachable(roots);
        let reached = |id: &ExprId| needed.get(id.index()).copied().unwrap_or(false);
        let mut out: Vec<ExprId> = self.aliases.keys().copied().filter(reached).collect();
        // A negation reached names its positive node.
        for (negated, name) in &self.negated_aliases {
            if reached(negated)
                && let Some((&id, _)) = self.aliases.iter().find(|(_, n)| *n == name)
            {
                out.push(id);
            }
        }
        // One definition a name: the first node made with it.
        out.sort();
        let mut names = std::collections::HashSet::new();
        out.retain(|id| names.insert(self.aliases[id].clone()));
        out
    }

    /// The constant value of `id`, if it is a number.
    pub fn as_const(&self, id: ExprId) -> Option<f64> {
        match self.node(id) {
            Node::Const(v) => Some(v),
            _ => None,
        }
    }

    fn intern(&mut self, node: Node) -> ExprId {
        if let Some(&id) = self.lookup.get(&node) {
            return id;
        }
        let dependent = match node {
            Node::Symbol(s) => matches!(self.symbols[s as usize].kind, SymbolKind::State(_)),
            _ => node.children().any(|c| self.state_dependent[c.index()]),
        };
        let finite = match node {
            Node::Const(v) => v.is_finite(),
            Node::Symbol(_) => true,
            Node::Neg(_) | Node::Add(..) | Node::Mul(..) | Node::Atan2(..) => {
                node.children().all(|c| self.finite[c.index()])
            }
            Node::Call(f, a) => f.keeps_finite() && self.finite[a.index()],
            // A quotient is only known to be finite when it divides by a non-zero number, or by
            // something the caller vouches for.
            Node::Div(a, b) => {
                self.finite[a.index()]
                    && (self.nonzero[b.index()]
                        || matches!(self.node(b), Node::Const(c) if c != 0.0 && c.is_finite()))
            }
            // A power with a small natural exponent is a product: finite with its base.
            Node::Pow(a, b) => {
                self.finite[a.index()]
                    && matches!(self.node(b), Node::Const(k) if (0.0..=64.0).contains(&k) && k == k.trunc())
            }
        };
        let id = ExprId(self.nodes.len() as u32);
        self.nodes.push(node);
        self.state_dependent.push(dependent);
        self.finite.push(finite);
        self.nonzero.push(false);
        self.lookup.insert(node, id);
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

    /// `a * b`, folded (`0*x = 0` only when `x` [stays finite](ExprPool::stays_finite)).
    pub fn mul(&mut self, a: ExprId, b: ExprId) -> ExprId {
        match (self.node(a), self.node(b)) {
            (Node::Const(x), Node::Const(y)) => self.constant(x * y),
            (Node::Const(x), _) if x == 0.0 && self.stays_finite(b) => self.zero(),
            (_, Node::Const(y)) if y == 0.0 && self.stays_finite(a) => self.zero(),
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

    /// `a / b`, folded. A quotient of numbers is folded unless it divides by zero (`1/0` and
    /// `0/0` are kept, and evaluate to infinity and NaN); `0/x` is folded to zero only when `x`
    /// is [known to be non-zero](ExprPool::assume_nonzero).
    pub fn div(&mut self, a: ExprId, b: ExprId) -> ExprId {
        match (self.node(a), self.node(b)) {
            (Node::Const(x), Node::Const(y)) if y != 0.0 => self.constant(x / y),
            (Node::Const(x), _) if x == 0.0 && self.nonzero[b.index()] => self.zero(),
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

    /// Marks the nodes reachable from `roots`; the vector covers the nodes up to the largest
    /// root, as children have smaller ids than their parents.
    fn reachable(&self, roots: &[ExprId]) -> Vec<bool> {
        let len = roots.iter().map(|r| r.index() + 1).max().unwrap_or(0);
        let mut needed = vec![false; len];
        let mut stack: Vec<ExprId> = roots.to_vec();
        while let Some(id) = stack.pop() {
            if needed[id.index()] {
                continue;
            }
            needed[id.index()] = true;
            stack.extend(self.node(id).children());
        }
        needed
    }

    /// Evaluates `id` directly, with `values[i]` the value of symbol `i`. Meant for checks and
    /// one-off values; use a [`Tape`] for repeated evaluation.
    pub fn eval(&self, id: ExprId, values: &[f64]) -> f64 {
        // Children have smaller ids than their parents: evaluating the reachable nodes in
        // increasing id order finds every operand already computed, without recursion. Only
        // the reachable nodes are visited, so a check of one expression costs its own size,
        // not the pool's (validation evaluates every expression of a model once).
        let mut needed: Vec<usize> = Vec::new();
        let mut seen = std::collections::HashSet::new();
        let mut stack = vec![id];
        while let Some(e) = stack.pop() {
            if seen.insert(e.index()) {
                needed.push(e.index());
                stack.extend(self.node(e).children());
            }
        }
        needed.sort_unstable();
        let mut computed: Vec<f64> = Vec::with_capacity(needed.len());
        for &i in &needed {
            let value = self.nodes[i].value_by(
                |e| {
                    needed
                        .binary_search(&e.index())
                        .map_or(f64::NAN, |k| computed[k])
                },
                |s| values.get(s as usize).copied().unwrap_or(f64::NAN),
            );
            computed.push(value);
        }
        computed.last().copied().unwrap_or(f64::NAN)
    }
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod simplify_tests;
