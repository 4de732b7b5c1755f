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
//! This file holds the pool and its folding rules; the parser is in `parse.rs`, the printers in
//! `print.rs` and the tape in `tape.rs`.
//!
//! Nothing here recurses on the depth of an expression: the graph is walked with explicit
//! stacks or in id order (children are always made before their parents), and the parser limits
//! the nesting of parentheses and function calls, so a deep expression cannot overflow the stack.

// Folding rules match on constants with guards (`x == 0.0`), which reads clearer than float
// patterns.
#![allow(clippy::redundant_guards)]

use std::collections::{HashMap, HashSet, VecDeque};

mod parse;
mod print;
mod tape;

pub use parse::{ExprError, MAX_NESTING, did_you_mean, parse};
pub use print::format_number;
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
        let v = |e: ExprId| values[e.index()];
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
    /// Per node: finite whenever its symbols are (see [`ExprPool::stays_finite`]).
    finite: Vec<bool>,
    /// Per node: known to be finite and non-zero where it is used, on the caller's word (see
    /// [`ExprPool::assume_nonzero`]).
    nonzero: Vec<bool>,
}

/// How many terms a sum may have for [`ExprPool::sum`] (and the parser) to merge each new item
/// into it as [`ExprPool::add`] does. Merging costs time in the length of the sum, so longer
/// sums collect their remaining items and merge them all at once.
pub const SHORT_SUM: usize = 32;

/// A sum being built one item at a time, by [`ExprPool::sum`] and the parser.
#[derive(Debug, Default)]
struct PartialSum {
    /// The sum of the items so far, as pairwise `add` builds it; `None` before the first item.
    head: Option<ExprId>,
    /// The bases and the number of constants of `head`, to see whether the next item merges.
    bases: HashSet<ExprId>,
    constants: usize,
    /// The items after `head` grew too long to merge into pairwise, to be merged at once.
    tail: Vec<ExprId>,
}

/// The terms of a sum being collected: a constant part and `(base, coefficient)` pairs, like
/// bases merged in the order they are first seen (so the rebuilt sum is deterministic).
#[derive(Debug, Default)]
struct Terms {
    /// Sum of the constants.
    constant: f64,
    /// Number of constants seen.
    constants: usize,
    /// Number of non-constant terms seen, before merging.
    raw: usize,
    /// Merged terms, in first-seen order of their bases.
    entries: Vec<(ExprId, f64)>,
    /// Position of each base in `entries`.
    index: HashMap<ExprId, usize>,
}

impl Terms {
    fn push(&mut self, base: ExprId, coefficient: f64) {
        self.raw += 1;
        match self.index.get(&base) {
            Some(&i) => self.entries[i].1 += coefficient,
            None => {
                self.index.insert(base, self.entries.len());
                self.entries.push((base, coefficient));
            }
        }
    }

    fn push_constant(&mut self, value: f64) {
        self.constant += value;
        self.constants += 1;
    }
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
            Node::Pow(..) => false,
        };
        let id = ExprId(self.nodes.len() as u32);
        self.nodes.push(node);
        self.state_dependent.push(dependent);
        self.finite.push(finite);
        self.nonzero.push(false);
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

    /// `a + b`, folded: constants are summed and like terms collected (`c + 1 - c = 1`). A term
    /// whose coefficient sums to zero is dropped only when its base
    /// [stays finite](ExprPool::stays_finite): `(1/0) - (1/0)` is kept, and evaluates to NaN.
    pub fn add(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.merge_sum(&[a, b])
    }

    /// `items[0] + items[1] + ...`, folded, in time about linear in the number of terms.
    ///
    /// While the sum is short this is exactly the fold of [`ExprPool::add`] over the items.
    /// Once an item would merge into a sum of more than [`SHORT_SUM`] terms, the remaining
    /// items are collected and merged with it at once: like terms are merged, in the order
    /// their bases were first seen, and the constants summed.
    pub fn sum(&mut self, items: &[ExprId]) -> ExprId {
        let mut partial = PartialSum::default();
        for &item in items {
            self.push_sum_item(&mut partial, item, false);
        }
        self.finish_sum(partial)
    }

    /// Adds `item` (negated when `negate`) to the sum being built in `partial`.
    fn push_sum_item(&mut self, partial: &mut PartialSum, item: ExprId, negate: bool) {
        if !partial.tail.is_empty() {
            let item = if negate { self.neg(item) } else { item };
            partial.tail.push(item);
            return;
        }
        let head = match partial.head {
            // `0 + b` is `b`, as in `add`.
            Some(head) if self.as_const(head) != Some(0.0) => head,
            _ => {
                let item = if negate { self.neg(item) } else { item };
                partial.head = Some(item);
                self.index_sum(partial, item);
                return;
            }
        };
        // `x - x` with the same node, as in `sub`.
        if negate && head == item && self.stays_finite(item) {
            partial.head = Some(self.zero());
            partial.bases.clear();
            partial.constants = 0;
            return;
        }
        let item = if negate { self.neg(item) } else { item };
        if self.as_const(item) == Some(0.0) {
            return;
        }
        let mut parts = Terms::default();
        self.collect_terms(item, &mut parts);
        let merges = parts.raw != parts.entries.len()
            || partial.constants + parts.constants >= 2
            || parts.entries.iter().any(|(b, _)| partial.bases.contains(b));
        if !merges {
            partial.head = Some(self.join(head, item));
            partial.bases.extend(parts.entries.iter().map(|&(b, _)| b));
            partial.constants += parts.constants;
        } else if partial.bases.len() <= SHORT_SUM {
            let out = self.add(head, item);
            partial.head = Some(out);
            self.index_sum(partial, out);
        } else {
            partial.tail.push(item);
        }
    }

    /// Records the bases and the number of constants of `head`, the sum built so far.
    fn index_sum(&self, partial: &mut PartialSum, head: ExprId) {
        let mut terms = Terms::default();
        self.collect_terms(head, &mut terms);
        partial.bases = terms.entries.iter().map(|&(b, _)| b).collect();
        partial.constants = terms.constants;
    }

    /// The sum built in `partial`.
    fn finish_sum(&mut self, partial: PartialSum) -> ExprId {
        match partial.head {
            None => self.zero(),
            Some(head) if partial.tail.is_empty() => head,
            Some(head) => {
                let mut items = Vec::with_capacity(partial.tail.len() + 1);
                items.push(head);
                items.extend(partial.tail);
                self.merge_sum(&items)
            }
        }
    }

    /// The sum of `items` with all their terms collected and merged at once (`add` is the case
    /// of two items). When nothing merges the result is the plain sum of the items; otherwise
    /// it is rebuilt from its constant and its terms, in the order their bases were first
    /// seen.
    fn merge_sum(&mut self, items: &[ExprId]) -> ExprId {
        let mut terms = Terms::default();
        for &item in items {
            // `0 + b` is `b`: a zero item is skipped rather than counted as a constant.
            if self.as_const(item) != Some(0.0) {
                self.collect_terms(item, &mut terms);
            }
        }
        let kept = self.kept_terms(&terms);
        if kept.len() == terms.raw && terms.constants < 2 {
            let mut out: Option<ExprId> = None;
            for &item in items {
                out = Some(match out {
                    None => item,
                    Some(o) => self.join(o, item),
                });
            }
            return out.unwrap_or_else(|| self.zero());
        }
        self.rebuild_sum(terms.constant, kept)
    }

    /// Collects the terms of the sum `e` into `terms`, left to right.
    fn collect_terms(&self, e: ExprId, terms: &mut Terms) {
        // An explicit stack (right operand pushed first) visits the terms in the same order as
        // a recursive walk would, without recursing on the depth of the sum.
        let mut stack = vec![(e, 1.0)];
        while let Some((e, sign)) = stack.pop() {
            match self.node(e) {
                Node::Add(x, y) => {
                    stack.push((y, sign));
                    stack.push((x, sign));
                }
                Node::Neg(x) => stack.push((x, -sign)),
                Node::Const(v) => terms.push_constant(sign * v),
                Node::Mul(x, y) => match (self.node(x), self.node(y)) {
                    (Node::Const(c), _) => terms.push(y, sign * c),
                    (_, Node::Const(c)) => terms.push(x, sign * c),
                    _ => terms.push(e, sign),
                },
                _ => terms.push(e, sign),
            }
        }
    }

    /// The merged terms of `terms` that remain: a zero coefficient drops its term only when the
    /// base stays finite, because `0*x` is not zero when `x` is NaN or infinite.
    fn kept_terms(&self, terms: &Terms) -> Vec<(ExprId, f64)> {
        terms
            .entries
            .iter()
            .copied()
            .filter(|&(base, c)| c != 0.0 || !self.stays_finite(base))
            .collect()
    }

    /// `a + b` without collecting like terms, for operands known not to share any.
    fn join(&mut self, a: ExprId, b: ExprId) -> ExprId {
        if self.as_const(a) == Some(0.0) {
            return b;
        }
        if self.as_const(b) == Some(0.0) {
            return a;
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Add(a, b))
    }

    /// `coefficient * base` as a term of a sum.
    fn term_node(&mut self, base: ExprId, coefficient: f64) -> ExprId {
        if coefficient == 1.0 {
            base
        } else if coefficient == -1.0 {
            self.neg(base)
        } else {
            let k = self.constant(coefficient);
            self.mul(k, base)
        }
    }

    /// The sum `constant + terms[0] + terms[1] + ...`, added term by term onto the constant.
    ///
    /// A term made from its base and coefficient may spread into several, which may merge with
    /// the sum built so far: the base of `2*(a + b)` is `a + b`, and with a coefficient of 1
    /// the term is that sum itself. The sum is then collected again, and its merged terms are
    /// added before the remaining ones, as adding the term with [`ExprPool::add`] would. This
    /// is a work queue rather than a recursion, so its depth does not grow with the
    /// expression.
    fn rebuild_sum(&mut self, constant: f64, terms: Vec<(ExprId, f64)>) -> ExprId {
        let mut queue: VecDeque<(ExprId, f64)> = terms.into();
        let mut out = self.constant(constant);
        // The bases and the number of constants in `out`, to see whether the next term merges.
        let mut bases: HashSet<ExprId> = HashSet::new();
        let mut constants = usize::from(constant != 0.0);
        while let Some((base, c)) = queue.pop_front() {
            let term = self.term_node(base, c);
            let mut parts = Terms::default();
            self.collect_terms(term, &mut parts);
            if self.as_const(out) == Some(0.0) {
                out = term;
                bases = parts.entries.iter().map(|&(b, _)| b).collect();
                constants = parts.constants;
                continue;
            }
            let merges = parts.entries.iter().any(|(b, _)| bases.contains(b));
            if !merges && constants + parts.constants < 2 {
                bases.extend(parts.entries.iter().map(|&(b, _)| b));
                constants += parts.constants;
                out = self.join(out, term);
                continue;
            }
            let mut all = Terms::default();
            self.collect_terms(out, &mut all);
            self.collect_terms(term, &mut all);
            let kept = self.kept_terms(&all);
            let rest: Vec<(ExprId, f64)> = queue.drain(..).collect();
            queue.extend(kept);
            queue.extend(rest);
            out = self.constant(all.constant);
            bases.clear();
            constants = usize::from(all.constant != 0.0);
        }
        out
    }

    /// `a - b`, folded.
    pub fn sub(&mut self, a: ExprId, b: ExprId) -> ExprId {
        if a == b && self.stays_finite(a) {
            return self.zero();
        }
        let nb = self.neg(b);
        self.add(a, nb)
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
        // increasing id order finds every operand already computed, without recursion.
        let needed = self.reachable(&[id]);
        let mut computed = vec![0.0; needed.len()];
        for (i, _) in needed.iter().enumerate().filter(|(_, n)| **n) {
            computed[i] = self.nodes[i].value(&computed, |s| {
                values.get(s as usize).copied().unwrap_or(f64::NAN)
            });
        }
        computed[id.index()]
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

    /// Parses `text` and evaluates it both directly and through a compiled tape, with
    /// `L = 0.6`, `r = 0.1` and `delta_front = state`.
    fn both_evals(text: &str, state: f64) -> (f64, f64) {
        let (mut pool, names) = setup();
        let e = parse(text, &mut pool, &names).unwrap();
        let direct = pool.eval(e, &[0.6, 0.1, state]);
        let tape = Tape::compile(&pool, &[e], &[0.6, 0.1]);
        (direct, tape.eval(&[state])[0])
    }

    #[test]
    fn deep_parentheses_are_an_error_not_a_stack_overflow() {
        let (mut pool, names) = setup();
        let n = 20_000;
        let text = format!("{}L{}", "(".repeat(n), ")".repeat(n));
        let err = parse(&text, &mut pool, &names).unwrap_err();
        assert_eq!((err.offset, err.len), (MAX_NESTING, 1), "{err:?}");
        assert_eq!(err.message, "expression nested more than 200 levels deep");
        assert_eq!(err.help.as_deref(), Some("split it into parameters"));
        // Function calls count as nesting too; the error points at the call's `(`.
        let text = format!("{}L{}", "sin(".repeat(n), ")".repeat(n));
        let err = parse(&text, &mut pool, &names).unwrap_err();
        assert_eq!(err.offset, 4 * MAX_NESTING + 3, "{err:?}");
        // Up to the limit, nesting is fine.
        let text = format!("{}L{}", "(".repeat(MAX_NESTING), ")".repeat(MAX_NESTING));
        let e = parse(&text, &mut pool, &names).unwrap();
        assert_eq!(pool.to_text(e), "L");
        let text = format!("{}L{}", "abs(".repeat(MAX_NESTING), ")".repeat(MAX_NESTING));
        assert!(parse(&text, &mut pool, &names).is_ok());
    }

    #[test]
    fn long_runs_of_unary_signs_are_counted() {
        let (mut pool, names) = setup();
        let even = format!("{}delta_front", "- ".repeat(100_000));
        let e = parse(&even, &mut pool, &names).unwrap();
        assert_eq!(pool.to_text(e), "delta_front");
        let odd = format!("{}delta_front", "- + ".repeat(100_001));
        let e = parse(&odd, &mut pool, &names).unwrap();
        assert_eq!(pool.to_text(e), "-delta_front");
        let e = parse("L*-+-2^-2", &mut pool, &names).unwrap();
        assert_eq!(pool.eval(e, &[0.6, 0.1, 0.0]), 0.6 * 0.25);
    }

    #[test]
    fn long_power_chains_parse_print_and_evaluate() {
        let (mut pool, names) = setup();
        let n = 100_000;
        let text = format!("delta_front{}", "^delta_front".repeat(n));
        let e = parse(&text, &mut pool, &names).unwrap();
        assert_eq!(pool.to_text(e), text);
        // `\delta_{\mathrm{front}}` is 23 bytes; each power adds `^{` and `}`.
        assert_eq!(pool.to_latex(e).len(), 23 * (n + 1) + 3 * n);
        assert_eq!(pool.eval(e, &[0.6, 0.1, 1.0]), 1.0);
        let tape = Tape::compile(&pool, &[e], &[0.6, 0.1]);
        assert_eq!(tape.eval(&[1.0])[0], 1.0);
        // Right-associative, with signs on the exponents: 2^-(3^2).
        let e = parse("2^-3^2", &mut pool, &names).unwrap();
        assert_eq!(pool.as_const(e), Some(2f64.powi(-9)));
    }

    #[test]
    fn deep_graphs_print_and_evaluate_without_recursion() {
        let (mut pool, names) = setup();
        let x = names["delta_front"];
        let l = names["L"];
        let one = pool.one();
        let n = 100_000;
        // A chain of products, and one of sines of sums.
        let mut product = x;
        let mut sines = x;
        let mut negations = x;
        for _ in 0..n {
            product = pool.mul(product, x);
            let s = pool.add(sines, l);
            sines = pool.call(Func::Sin, s);
            let a = pool.add(negations, one);
            negations = pool.neg(a);
        }
        let text = pool.to_text(product);
        assert_eq!(text.len(), 11 * (n + 1) + n + 2 * (n - 1));
        assert!(text.starts_with("delta_front*(delta_front*("));
        assert!(pool.to_latex(product).ends_with("\\right)\\right)"));
        assert_eq!(pool.eval(product, &[0.6, 0.1, 1.0]), 1.0);
        let text = pool.to_text(sines);
        assert!(text.starts_with("sin(L + sin(L + "));
        assert!(text.ends_with(&format!("sin(L + delta_front{}", ")".repeat(n))));
        assert!(
            pool.to_latex(sines)
                .starts_with("\\sin\\left(L + \\sin\\left(")
        );
        let mut expected = 0.3;
        for _ in 0..n {
            expected = (expected + 0.6f64).sin();
        }
        assert_eq!(pool.eval(sines, &[0.6, 0.1, 0.3]), expected);
        let tape = Tape::compile(&pool, &[product, sines, negations], &[0.6, 0.1]);
        let v = tape.eval(&[0.3]);
        assert_eq!(v[1], expected);
        assert_eq!(v[2], pool.eval(negations, &[0.6, 0.1, 0.3]));
    }

    #[test]
    fn long_sums_merge_like_terms_in_one_pass() {
        let mut pool = ExprPool::new();
        let mut names = HashMap::new();
        let x = pool.symbol("x", SymbolKind::State(0));
        names.insert("x".to_string(), x);
        let k = 2_500;
        for i in 0..k {
            let name = format!("p{i}");
            names.insert(name.clone(), pool.symbol(&name, SymbolKind::Parameter(i)));
        }
        // 10,000 terms: x, 2*p_i, p_i*x and -1 for each i; the x and the constants merge.
        let mut text = String::new();
        for i in 0..k {
            text.push_str(&format!("x + 2*p{i} + p{i}*x - 1 + "));
        }
        text.push('0');
        let e = parse(&text, &mut pool, &names).unwrap();
        let mut values: Vec<f64> = vec![0.5];
        values.extend((0..k).map(|i| i as f64 / k as f64));
        let p_sum: f64 = values[1..].iter().sum();
        let expected = k as f64 * 0.5 + 2.0 * p_sum + p_sum * 0.5 - k as f64;
        let v = pool.eval(e, &values);
        assert!(
            (v - expected).abs() < 1e-9 * expected.abs(),
            "{v} vs {expected}"
        );
        let tape = Tape::compile(&pool, &[e], &values[1..]);
        assert!((tape.eval(&[0.5])[0] - v).abs() < 1e-9 * expected.abs());
        // One constant, one multiple of x and the 2*k other terms remain.
        let printed = pool.to_text(e);
        assert_eq!(
            printed.matches(" + ").count() + printed.matches(" - ").count(),
            2 * k + 1
        );
        assert!(printed.contains("x*2500") && printed.contains("2500"));
        // Cancelling sums fold away entirely.
        let text = format!("{text} - ({text})");
        let e = parse(&text, &mut pool, &names).unwrap();
        assert_eq!(pool.as_const(e), Some(0.0));
    }

    #[test]
    fn small_sums_fold_as_pairwise_adds() {
        let (mut pool, names) = setup();
        let e = parse("L + r - L", &mut pool, &names).unwrap();
        assert_eq!(pool.to_text(e), "r");
        let e = parse("2 + L + 3", &mut pool, &names).unwrap();
        assert_eq!(pool.to_text(e), "L + 5");
        let e = parse("L*r + 2*L*r + delta_front", &mut pool, &names).unwrap();
        assert_eq!(pool.eval(e, &[0.6, 0.1, 0.3]), 3.0 * 0.6 * 0.1 + 0.3);
        let (l, r) = (names["L"], names["r"]);
        let pairwise = pool.add(l, r);
        assert_eq!(pool.sum(&[l, r]), pairwise);
        let three = pool.sum(&[l, r, l]);
        let two_l = pool.add(l, l);
        assert_eq!(pool.to_text(three), "r + L*2");
        assert_eq!(pool.to_text(two_l), "L*2");
        assert_eq!(pool.sum(&[]), pool.zero());
    }

    #[test]
    fn non_finite_values_survive_folding() {
        for text in [
            "0/0",
            "0*(1/0)",
            "0*sqrt(-1)",
            "(1/0) - (1/0)",
            "0*ln(0)",
            "acos(2)*0 + L",
            "0/(delta_front - 0.3)",
            "0*(1/(delta_front - 0.3))",
            "1/(delta_front - 0.3) - 1/(delta_front - 0.3)",
            "L + 0*ln(delta_front - 0.3) - L",
        ] {
            let (direct, taped) = both_evals(text, 0.3);
            assert!(!direct.is_finite(), "{text} = {direct}");
            assert!(!taped.is_finite(), "{text} = {taped} on the tape");
        }
        let (mut pool, names) = setup();
        let e = parse("0/0", &mut pool, &names).unwrap();
        assert!(!pool.stays_finite(e));
        let e = parse(
            "sin(L)*abs(r) + atan2(delta_front, 2) - cos(L/2)",
            &mut pool,
            &names,
        );
        assert!(pool.stays_finite(e.unwrap()));
    }

    #[test]
    fn finite_terms_still_fold_to_zero() {
        let (mut pool, names) = setup();
        for text in [
            "0*delta_front",
            "delta_front - delta_front",
            "0*sin(L/2)*r",
            "r*atan(delta_front) - atan(delta_front)*r",
            "0/2",
        ] {
            let e = parse(text, &mut pool, &names).unwrap();
            assert_eq!(pool.as_const(e), Some(0.0), "{text}");
        }
        let x = names["delta_front"];
        let zero = pool.zero();
        assert_eq!(pool.mul(zero, x), zero);
        assert_eq!(pool.sub(x, x), zero);
    }

    #[test]
    fn checked_lengths_let_zero_components_fold() {
        let (mut pool, names) = setup();
        let (l, x) = (names["L"], names["delta_front"]);
        let zero = pool.zero();
        // The length of [L*sin(x), 0]: dividing by it is not known to be finite...
        let s = pool.call(Func::Sin, x);
        let c = pool.mul(l, s);
        let cc = pool.mul(c, c);
        let n = pool.call(Func::Sqrt, cc);
        let unchecked = pool.div(zero, n);
        assert_eq!(pool.as_const(unchecked), None);
        assert!(!pool.stays_finite(unchecked));
        // ... until the caller vouches for it.
        pool.assume_nonzero(n);
        assert_eq!(pool.div(zero, n), zero);
        let unit = pool.div(c, n);
        assert!(pool.stays_finite(unit));
        assert_eq!(pool.mul(zero, unit), zero);
        // A constant length speaks for itself: a zero vector still normalises to NaN.
        pool.assume_nonzero(zero);
        let nan = pool.div(zero, zero);
        assert!(pool.eval(nan, &[0.6, 0.1, 0.3]).is_nan());
    }
}
