//! Plain-text and LaTeX printing of expressions.

use super::{ExprId, ExprPool, Func, Node};

impl ExprPool {
    /// Plain-text form of `id`, with the usual operator precedence; a node with an
    /// [alias](ExprPool::set_alias) prints as its name.
    pub fn to_text(&self, id: ExprId) -> String {
        self.print(id, false, false)
    }

    /// LaTeX form of `id`.
    pub fn to_latex(&self, id: ExprId) -> String {
        self.print(id, true, false)
    }

    /// The definition of an aliased node: `id` expanded once (the aliases inside it print as
    /// their names), as text or LaTeX.
    pub fn definition(&self, id: ExprId, latex: bool) -> String {
        self.print(id, latex, true)
    }

    /// Prints `root` with an explicit stack of pieces, so a deep expression cannot overflow the
    /// call stack: a node is replaced on the stack by its pieces (text and operands, each
    /// operand with the precedence of its context), which are then printed in order.
    fn print(&self, root: ExprId, latex: bool, expand_root: bool) -> String {
        // While a definition is printed, its own name (and its negation's) is not used.
        let expanding = if expand_root { self.alias(root) } else { None };
        let mut out = String::new();
        let mut stack = vec![Piece::Node(root, 0)];
        let mut pieces = Vec::new();
        while let Some(piece) = stack.pop() {
            match piece {
                Piece::Text(s) => out.push_str(s),
                Piece::Number(v) => out.push_str(&format_number(v)),
                Piece::Symbol(s) => {
                    let name = &self.symbols[s as usize].name;
                    if latex {
                        out.push_str(&latex_name(name));
                    } else {
                        out.push_str(name);
                    }
                }
                Piece::Node(id, parent_prec) if self.named(id, expanding).is_some() => {
                    let (name, negated) = self.named(id, expanding).unwrap_or(("", false));
                    let name = if latex {
                        latex_name(name)
                    } else {
                        name.to_string()
                    };
                    // A negated name binds like a unary minus: `k*(-s)`, `-(-s)`.
                    let wrap = negated && parent_prec >= 3;
                    out.push_str(match (wrap, negated) {
                        (true, _) => "(-",
                        (false, true) => "-",
                        _ => "",
                    });
                    out.push_str(&name);
                    if wrap {
                        out.push(')');
                    }
                }
                Piece::Node(id, parent_prec) => {
                    self.pieces(id, parent_prec, latex, expanding, &mut pieces);
                    stack.extend(pieces.drain(..).rev());
                }
            }
        }
        out
    }

    /// The pieces that print `id` in a context of precedence `parent_prec`, parentheses
    /// included. Precedences: 1 sum, 2 product, 3 unary minus, 4 power, 5 atom.
    fn pieces(
        &self,
        id: ExprId,
        parent_prec: u8,
        latex: bool,
        expanding: Option<&str>,
        out: &mut Vec<Piece>,
    ) {
        // A node printed as the negation of a name (while that name is not being defined).
        let negated_name = |e: ExprId| self.named(e, expanding).is_some_and(|(_, neg)| neg);
        let node = self.node(id);
        let prec = match node {
            Node::Const(v) if v < 0.0 => 3,
            Node::Const(_) | Node::Symbol(_) | Node::Call(..) | Node::Atan2(..) => 5,
            Node::Neg(_) => 3,
            Node::Add(..) => 1,
            Node::Mul(..) => 2,
            Node::Div(..) => {
                if latex {
                    5
                } else {
                    2
                }
            }
            Node::Pow(..) => 4,
        };
        // A negation inside a negation or a product's right operand is parenthesised too:
        // `-(-2)`, `a*(-b)`.
        let wrap = prec < parent_prec || (prec == parent_prec && prec == 3);
        if wrap {
            out.push(Piece::Text(if latex { "\\left(" } else { "(" }));
        }
        use Piece::{Node as N, Text as T};
        match node {
            Node::Const(v) => out.push(Piece::Number(v)),
            Node::Symbol(s) => out.push(Piece::Symbol(s)),
            // `-a*b` reads as `-(a*b)`, which it equals; the negation of a name printed as its
            // negation is the name.
            Node::Neg(a) if negated_name(a) => out.push(N(self.named_node(a), prec)),
            Node::Neg(a) if matches!(self.node(a), Node::Mul(..)) => out.extend([T("-"), N(a, 2)]),
            Node::Neg(a) => out.extend([T("-"), N(a, 3)]),
            Node::Add(..) => {
                // A sum is printed flat, its positive terms first: `a + c - b`, never
                // `a + -b` or `-b + a`.
                let mut terms = self.terms(id);
                terms.sort_by_key(|&t| self.is_negative_term(t));
                let times = if latex { " \\cdot " } else { "*" };
                for (i, t) in terms.into_iter().enumerate() {
                    if i == 0 {
                        out.push(N(t, 1));
                        continue;
                    }
                    if !self.is_negative_term(t) {
                        out.extend([T(" + "), N(t, 1)]);
                        continue;
                    }
                    match self.node(t) {
                        // The negation of a named node: `- name`.
                        _ if negated_name(t) => out.extend([T(" - "), N(self.named_node(t), 2)]),
                        Node::Neg(x) => out.extend([T(" - "), N(x, 2)]),
                        Node::Const(v) => out.extend([T(" - "), Piece::Number(-v)]),
                        Node::Mul(..) => {
                            // `- 2*a*b`: the product's leading number printed without its sign.
                            out.push(T(" - "));
                            let factors = self.factors(t);
                            let k = self.as_const(factors[0]).unwrap_or(-1.0);
                            let mut first = true;
                            if k != -1.0 {
                                out.push(Piece::Number(-k));
                                first = false;
                            }
                            for &f in &factors[1..] {
                                if !first {
                                    out.push(T(times));
                                }
                                out.push(N(f, if first { 2 } else { 3 }));
                                first = false;
                            }
                        }
                        _ => out.extend([T(" + "), N(t, 1)]),
                    }
                }
            }
            Node::Mul(..) => {
                // A product is printed flat, in reading order: the number, then the symbols in
                // the order they were declared, then the rest (`2*m*g*sin(a)`).
                let factors = self.factors(id);
                let times = if latex { " \\cdot " } else { "*" };
                for (i, &f) in factors.iter().enumerate() {
                    if i > 0 {
                        out.push(T(times));
                    }
                    out.push(N(f, if i == 0 { 2 } else { 3 }));
                }
            }
            Node::Div(a, b) if latex => {
                out.extend([T("\\frac{"), N(a, 0), T("}{"), N(b, 0), T("}")])
            }
            Node::Div(a, b) => out.extend([N(a, 2), T("/"), N(b, 3)]),
            Node::Pow(a, b) if latex => out.extend([N(a, 5), T("^{"), N(b, 0), T("}")]),
            Node::Pow(a, b) => out.extend([N(a, 5), T("^"), N(b, 4)]),
            Node::Call(f, a) if latex => match f {
                Func::Sqrt => out.extend([T("\\sqrt{"), N(a, 0), T("}")]),
                Func::Abs => out.extend([T("\\left|"), N(a, 0), T("\\right|")]),
                Func::Asin => out.extend([T("\\arcsin\\left("), N(a, 0), T("\\right)")]),
                Func::Acos => out.extend([T("\\arccos\\left("), N(a, 0), T("\\right)")]),
                Func::Atan => out.extend([T("\\arctan\\left("), N(a, 0), T("\\right)")]),
                _ => out.extend([T("\\"), T(f.name()), T("\\left("), N(a, 0), T("\\right)")]),
            },
            Node::Call(f, a) => out.extend([T(f.name()), T("("), N(a, 0), T(")")]),
            Node::Atan2(y, x) if latex => out.extend([
                T("\\operatorname{atan2}\\left("),
                N(y, 0),
                T(", "),
                N(x, 0),
                T("\\right)"),
            ]),
            Node::Atan2(y, x) => out.extend([T("atan2("), N(y, 0), T(", "), N(x, 0), T(")")]),
        }
        if wrap {
            out.push(Piece::Text(if latex { "\\right)" } else { ")" }));
        }
    }
}

impl ExprPool {
    /// The factors of a product, flattened and sorted for reading: numbers, symbols (in
    /// declaration order), then the other factors in their order in the graph.
    fn factors(&self, id: ExprId) -> Vec<ExprId> {
        let mut out = self.flatten(id, true);
        out.sort_by_key(|&f| match self.node(f) {
            Node::Const(_) => (0, 0),
            Node::Symbol(s) => (1, s as usize),
            _ => (2, f.index()),
        });
        out
    }

    /// The terms of a sum, flattened, in order.
    fn terms(&self, id: ExprId) -> Vec<ExprId> {
        self.flatten(id, false)
    }

    /// The terms of `id` as a sum (`id` itself if it is not one), flattened, in the order
    /// they print: the positive ones first.
    pub fn sum_terms(&self, id: ExprId) -> Vec<ExprId> {
        if self.is_named(id) {
            return vec![id];
        }
        let mut terms = self.terms(id);
        terms.sort_by_key(|&t| self.is_negative_term(t));
        terms
    }

    /// The operands of a chain of products (`product`) or of sums, left to right.
    fn flatten(&self, id: ExprId, product: bool) -> Vec<ExprId> {
        let mut out = Vec::new();
        let mut stack = vec![id];
        while let Some(e) = stack.pop() {
            match (self.node(e), product) {
                (Node::Mul(a, b), true) | (Node::Add(a, b), false) => {
                    stack.push(b);
                    stack.push(a);
                }
                _ => out.push(e),
            }
        }
        out
    }

    /// The name `id` prints as, and whether it is the negation of the named node, unless
    /// that name is the one being defined.
    fn named(&self, id: ExprId, expanding: Option<&str>) -> Option<(&str, bool)> {
        let found = match self.aliases.get(&id) {
            Some(name) => Some((name.as_str(), false)),
            None => self.negated_aliases.get(&id).map(|n| (n.as_str(), true)),
        };
        found.filter(|(name, _)| Some(*name) != expanding)
    }

    /// The aliased node whose negation `id` is.
    fn named_node(&self, id: ExprId) -> ExprId {
        let name = self.negated_aliases.get(&id);
        self.aliases
            .iter()
            .filter(|(_, n)| Some(*n) == name)
            .map(|(&node, _)| node)
            .min()
            .unwrap_or(id)
    }

    /// True when a term of a sum prints with a leading minus.
    fn is_negative_term(&self, t: ExprId) -> bool {
        if self.aliases.contains_key(&t) {
            return false;
        }
        if self.negated_aliases.contains_key(&t) {
            return true;
        }
        match self.node(t) {
            Node::Neg(a) => !self.negated_aliases.contains_key(&a),
            Node::Const(v) => v < 0.0,
            Node::Mul(..) => self.negative_product(t),
            _ => false,
        }
    }

    /// True when a product's leading factor, once flattened, is a negative number.
    fn negative_product(&self, id: ExprId) -> bool {
        self.factors(id)
            .first()
            .and_then(|&f| self.as_const(f))
            .is_some_and(|v| v < 0.0)
    }
}

/// One piece of printed output: literal text, a number, a symbol's name, or a node still to be
/// printed in a context of the given precedence.
#[derive(Debug, Clone, Copy)]
enum Piece {
    Text(&'static str),
    Number(f64),
    Symbol(u32),
    Node(ExprId, u8),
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

/// A unique short label for each name: the initials of its `_`-separated words (`axle_front`
/// is `af`), lengthened word by word where two names would share one, the full name as the
/// last resort.
pub fn short_labels(names: &[&str]) -> Vec<String> {
    let words: Vec<Vec<&str>> = names
        .iter()
        .map(|n| n.split('_').filter(|w| !w.is_empty()).collect())
        .collect();
    // Letters taken from each word of each name; a clash lengthens the last word that still
    // has letters left, so `fork_upper_pivot` and `fork_upper_pin` become `fupiv`, `fupin`.
    let mut letters: Vec<Vec<usize>> = words.iter().map(|w| vec![1; w.len()]).collect();
    let label = |i: usize, letters: &[usize]| -> String {
        if words[i].is_empty() {
            return names[i].to_string();
        }
        words[i]
            .iter()
            .zip(letters)
            .map(|(w, &k)| w.chars().take(k).collect::<String>())
            .collect()
    };
    let mut out: Vec<String> = (0..names.len()).map(|i| label(i, &letters[i])).collect();
    loop {
        let mut seen: std::collections::HashMap<&str, Vec<usize>> = Default::default();
        for (i, l) in out.iter().enumerate() {
            seen.entry(l.as_str()).or_default().push(i);
        }
        let clashes: Vec<usize> = seen
            .values()
            .filter(|v| v.len() > 1)
            .flatten()
            .copied()
            .collect();
        if clashes.is_empty() {
            return out;
        }
        for i in clashes {
            let open = (0..words[i].len())
                .rev()
                .find(|&w| letters[i][w] < words[i][w].chars().count());
            out[i] = match open {
                Some(w) => {
                    letters[i][w] += 1;
                    label(i, &letters[i])
                }
                // Names are unique, but `a_b` and `ab` share every abbreviation.
                None => format!("{}{i}", names[i]),
            };
        }
    }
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

#[cfg(test)]
mod label_tests {
    use super::*;

    #[test]
    fn labels_are_initials_made_unique() {
        let l = short_labels(&["axle_front", "contact_front", "fork_pivot", "fork_pin"]);
        assert_eq!(l, ["af", "cf", "fpiv", "fpin"]);
        let l = short_labels(&["a_b", "ab"]);
        assert_ne!(l[0], l[1]);
    }
}
