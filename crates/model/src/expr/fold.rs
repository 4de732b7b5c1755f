//! Folding of sums: `add`, `sub` and `sum` collect like terms and constants, without hiding a
//! NaN or an infinity, in time about linear in the number of terms.

use super::{ExprId, ExprPool, Node};
use std::collections::{HashMap, HashSet, VecDeque};

/// How many terms a sum may have for [`ExprPool::sum`] (and the parser) to merge each new item
/// into it as [`ExprPool::add`] does. Merging costs time in the length of the sum, so longer
/// sums collect their remaining items and merge them all at once.
pub const SHORT_SUM: usize = 32;

/// A sum being built one item at a time, by [`ExprPool::sum`] and the parser.
#[derive(Debug, Default)]
pub(super) struct PartialSum {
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
    pub(super) fn push_sum_item(&mut self, partial: &mut PartialSum, item: ExprId, negate: bool) {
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
    pub(super) fn finish_sum(&mut self, partial: PartialSum) -> ExprId {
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
}
