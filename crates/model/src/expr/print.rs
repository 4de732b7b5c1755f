//! Plain-text and LaTeX printing of expressions.

use super::{ExprId, ExprPool, Func, Node};

impl ExprPool {
    /// Plain-text form of `id`, with the usual operator precedence.
    pub fn to_text(&self, id: ExprId) -> String {
        self.print(id, false)
    }

    /// LaTeX form of `id`.
    pub fn to_latex(&self, id: ExprId) -> String {
        self.print(id, true)
    }

    /// Prints `root` with an explicit stack of pieces, so a deep expression cannot overflow the
    /// call stack: a node is replaced on the stack by its pieces (text and operands, each
    /// operand with the precedence of its context), which are then printed in order.
    fn print(&self, root: ExprId, latex: bool) -> String {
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
                Piece::Node(id, parent_prec) => {
                    self.pieces(id, parent_prec, latex, &mut pieces);
                    stack.extend(pieces.drain(..).rev());
                }
            }
        }
        out
    }

    /// The pieces that print `id` in a context of precedence `parent_prec`, parentheses
    /// included. Precedences: 1 sum, 2 product, 3 unary minus, 4 power, 5 atom.
    fn pieces(&self, id: ExprId, parent_prec: u8, latex: bool, out: &mut Vec<Piece>) {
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
            Node::Neg(a) => out.extend([T("-"), N(a, 3)]),
            Node::Add(a, b) => {
                out.push(N(a, 1));
                match self.node(b) {
                    Node::Neg(nb) => out.extend([T(" - "), N(nb, 2)]),
                    Node::Const(v) if v < 0.0 => out.extend([T(" - "), Piece::Number(-v)]),
                    _ => out.extend([T(" + "), N(b, 1)]),
                }
            }
            Node::Mul(a, b) => {
                out.extend([N(a, 2), T(if latex { " \\cdot " } else { "*" }), N(b, 3)])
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
